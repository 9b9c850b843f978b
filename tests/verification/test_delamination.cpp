// Delamination specimens against beam theory (shared/reference/
// verification.md): the DCB (mode I, modified beam theory with Williams'
// root-rotation correction chi) and the ENF (mode II, beam theory with
// shear, and beam theory corrected for the crack-tip deformation, crack
// length a + 0.42 chi h), each made of two non-matching ply meshes (the
// upper ply's cells are 1.2 times longer) bonded by the interface of paper
// section 5 (eq 17 onset, bilinear softening) with the AS4/PEEK parameters.
// Driven at a constant rate after a ramp (DCB: the arm ends open at
// 500 mm/s; ENF: the load point moves at 500 mm/s), with mass damping
// alpha = 2000/s; the kinetic energy at the peak is below 1e-3 of the work.
//
// What is compared, on the load-opening (load-deflection) curve:
// - the initial stiffness (least squares over 20-80% of the critical
//   opening) against the beam-theory compliance;
// - the peak load against P_c;
// - the propagation branch against the beam-theory P(delta);
// - the fracture energy per unit of new crack area while the crack runs
//   (the slope of the audit's fracture account against the crack length,
//   over the width) against Gc;
// - the energy audit: the largest energy_error from station 100 on (the
//   first steps after the load starts carry the trapezoidal work lag, see
//   docs/output.md), and no abrupt release (the plies are elastic).
// The crack advances node by node, so the raw load is a saw-tooth about the
// continuum curve; peak and branch are taken from the load averaged over a
// small opening window (a load cell's filter; DCB +-0.1 mm = 3.7% of the
// critical opening, ENF +-0.05 mm = 1.3%). The saw-tooth amplitude itself
// is reported and shrinks under refinement.
//
// The ENF peak falls under refinement: 1.0007, 0.9694, 0.9575 of simple
// beam theory, 1.0295, 0.9972, 0.9850 of corrected beam theory on 4, 6, 8
// cells. This is the model's physics, not a defect. The compliance-based
// beam method (CBBM, equivalent_crack) finds G_II = GIIc at the peak (1.040,
// 1.003, 0.991): the peak is where the energy release rate of the FE's own
// compliance reaches GIIc. The drift is the arms' bending stiffness (linear
// triangles are stiff in bending: the CBBM flexural modulus E_f is 1.046,
// 1.015, 1.001 E11) and the coarse mesh's overshoot of G at the peak
// converging; what is left is the mode II process zone, which lengthens the
// equivalent crack at the peak by 1.5 mm beyond a0 on every mesh, so that
// the converged peak (Richardson: 0.9665 of corrected beam theory) lies
// below corrected beam theory by a0 + 0.42 chi h over a0 + 0.42 chi h +
// 1.5 mm (0.9626). Changing the penalty (x10), the crack-face contact
// penalty (x10), the loading rate or the damping (x0.5) moves the 6-cell
// peak by less than 0.4%; the shear strength T moves it by -6% (T/2) and
// +3% (2T) with the zone's extension 3.3, 1.5, 0.6 mm (docs/verification.md
// has the table; delamination_study.cpp makes the runs).
//
// Asserted on the finest default mesh (6 cells per arm) and, label "long"
// (ctest -L long -R Fine), on 8 cells: see check_finest for the limits and
// the values they were set from. Convergence: the stiffness error, the
// propagation error and the saw-tooth fall from 4 to 6 cells (default) and
// from 6 to 8 cells (long). ENF: G_II of the CBBM at the peak is GIIc; the
// 6-cell peak against corrected beam theory (default); long: the 8-cell
// peak and the Richardson extrapolation from 4, 6, 8 cells against it, and
// the process zone shortening and the peak rising when T is doubled.
//
// Each run writes its curve (and the theory) as CSV to $FDEM_VERIFICATION_OUT
// (ctest sets it to build/verification); the ctest test
// verification_delamination_plots draws them as PNG.
#include "delamination_support.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>

using namespace fdem::verification;

namespace
{
std::filesystem::path output_dir()
{
  const char* d = std::getenv("FDEM_VERIFICATION_OUT");
  return d ? std::filesystem::path(d)
           : std::filesystem::temp_directory_path() / "fdem_verification";
}

/// One mesh's comparison with the theory.
struct Row
{
  int layers = 0, cells = 0;
  long steps = 0;
  double seconds = 0;     ///< wall time of the run
  double stiffness = 0;   ///< FE / theory initial stiffness
  double peak = 0;        ///< FE (filtered) / theory peak load
  double raw_peak = 0;    ///< FE (unfiltered) / theory peak load
  double branch_mean = 0; ///< mean of FE / theory - 1 on the propagation branch
  double branch_worst = 0;
  double sawtooth = 0;     ///< rms of (raw - filtered) / theory on the branch
  double crack = 0;        ///< crack length, FE / theory (DCB: final; ENF: at a = 0.9 L)
  double G = 0;            ///< fracture energy per new crack area while the crack runs / Gc
  double kinetic = 0;      ///< kinetic energy / external work at the peak
  double energy_error = 0; ///< at the end of the run
  double max_energy_error = 0;
  // ENF only
  double peak_corrected = 0; ///< FE (filtered) / corrected beam theory peak load
  double G_peak = 0;         ///< CBBM G_II at the peak / GIIc
  double a_eq_peak = 0;      ///< CBBM equivalent crack length at the peak, mm
  double Ef = 0;             ///< CBBM flexural modulus / E11
};

/// Fracture energy per unit of new crack area while the crack runs from
/// `from` to `to` (mm, the curve's crack measure): the least-squares slope
/// of the fracture energy against the crack length over the samples in
/// between, divided by the width (the crack measure advances node by node,
/// so a difference of two samples would carry a node spacing of error).
double fracture_rate(const Curve& c, double from, double to, double width)
{
  double n = 0, sa = 0, sd = 0, saa = 0, sad = 0;
  for (std::size_t i = 0; i < c.crack.size(); ++i)
    if (c.crack[i] >= from && c.crack[i] <= to)
    {
      n += 1, sa += c.crack[i], sd += c.fracture[i];
      saa += c.crack[i] * c.crack[i], sad += c.crack[i] * c.fracture[i];
    }
  const double var = saa - sa * sa / std::max(n, 1.0);
  EXPECT_GT(var / std::max(n, 1.0), 1.0) << "the crack must run a few mm";
  return (sad - sa * sd / n) / var / width;
}

template <class Theory>
Row compare(const Curve& c, const Theory& th, double peak_load, double critical_opening,
            double window, double branch_from, double branch_to)
{
  Row r;
  const auto sm = c.smoothed(window);
  const double dc = critical_opening;
  r.stiffness = c.stiffness(0.2 * dc, 0.8 * dc) / (th.load(0.5 * dc) / (0.5 * dc));
  r.peak = sm.peak_load() / peak_load;
  r.raw_peak = c.peak_load() / peak_load;
  const auto ipk =
      static_cast<std::size_t>(std::max_element(sm.load.begin(), sm.load.end()) - sm.load.begin());
  r.kinetic = c.kinetic[ipk] / c.work[ipk];
  int n = 0;
  double saw = 0;
  for (std::size_t i = 0; i < c.delta.size(); ++i)
    if (c.delta[i] >= branch_from && c.delta[i] <= branch_to)
    {
      const double p = th.load(c.delta[i]);
      const double e = sm.load[i] / p - 1;
      r.branch_mean += e;
      r.branch_worst = std::max(r.branch_worst, std::abs(e));
      saw += std::pow((c.load[i] - sm.load[i]) / p, 2);
      ++n;
    }
  EXPECT_GT(n, 20) << "too few samples on the propagation branch";
  r.branch_mean /= std::max(n, 1);
  r.sawtooth = std::sqrt(saw / std::max(n, 1));
  r.energy_error = c.energy_error;
  r.max_energy_error = c.max_energy_error;
  EXPECT_EQ(c.abrupt_release, 0.0) << "elastic plies release nothing abruptly";
  r.steps = c.steps;
  r.cells = c.cells;
  return r;
}

void print_table(const char* title, const std::vector<Row>& rows, bool enf)
{
  std::printf("%s\n", title);
  std::printf(
      "layers  cells   steps  time s  stiffness  peak(filt)  peak(raw)  branch mean  worst  "
      "saw-tooth  crack   G/Gc  KE/W at peak  energy_err last / largest\n");
  for (const auto& r : rows)
    std::printf("%6d %6d %7ld %7.0f  %9.4f  %10.4f  %9.4f  %+11.4f  %.4f  %9.4f  %.4f  %.4f  "
                "%.2e  %.2e / %.2e\n",
                r.layers, r.cells, r.steps, r.seconds, r.stiffness, r.peak, r.raw_peak,
                r.branch_mean, r.branch_worst, r.sawtooth, r.crack, r.G, r.kinetic, r.energy_error,
                r.max_energy_error);
  if (enf)
    for (const auto& r : rows)
      std::printf("layers %d: peak / corrected beam theory %.4f; CBBM: G_II / GIIc at the peak "
                  "%.4f, a_eq %.3f mm, E_f / E11 %.4f\n",
                  r.layers, r.peak_corrected, r.G_peak, r.a_eq_peak, r.Ef);
  std::fflush(stdout);
}

/// Limits on the finest mesh of a study, each about 3 times the largest
/// error measured on the meshes it applies to (6 and 8 cells, written
/// beside it), but not above the 5% for stiffness, peak, branch and
/// crack length.
struct Limits
{
  double stiffness, peak, branch_mean, branch_worst, crack, G, energy, kinetic;
};

// DCB, measured on 6 / 8 cells: stiffness 1.0425 / 1.0108 (the 5%),
// peak 1.0131 / 0.9985, branch mean +1.71% / +0.98% (5%), worst 4.18% /
// 2.87% (5%), final crack 0.9962 / 0.9897, G / GIc 0.9995 / 0.9992, largest
// energy error 4.9e-5 / 3.3e-5, kinetic / work at the peak 1.3e-4 / 6.8e-4.
constexpr Limits dcb_limits{0.05, 0.04, 0.05, 0.05, 0.03, 0.003, 1.5e-4, 2e-3};
// ENF, measured on 6 / 8 cells: stiffness 1.0147 / 1.0008, peak 0.9694 /
// 0.9575 (5%), branch mean +2.16% / +1.63% (5%), worst 2.37% / 1.85% (5%),
// G / GIIc 0.9966 / 0.9978, largest energy error 3.3e-5 / 3.6e-5, kinetic /
// work at the peak 5.2e-4 / 5.2e-4.
constexpr Limits enf_limits{0.045, 0.05, 0.05, 0.05, 0.05, 0.01, 1e-4, 1.5e-3};

/// `crack`: also compare the crack length (the DCB's; the ENF's delta(a) is
/// so flat that a 1% shift in deflection moves the crack by several mm).
void check_finest(const Row& r, const Limits& lim, bool crack)
{
  EXPECT_NEAR(r.stiffness, 1.0, lim.stiffness) << "initial stiffness, " << r.layers << " layers";
  EXPECT_NEAR(r.peak, 1.0, lim.peak) << "peak load, " << r.layers << " layers";
  EXPECT_LT(std::abs(r.branch_mean), lim.branch_mean)
      << "propagation branch, " << r.layers << " layers";
  EXPECT_LT(r.branch_worst, lim.branch_worst) << "propagation branch, " << r.layers << " layers";
  if (crack)
  {
    EXPECT_NEAR(r.crack, 1.0, lim.crack) << "final crack length, " << r.layers << " layers";
  }
  EXPECT_NEAR(r.G, 1.0, lim.G) << "fracture energy per new crack area, " << r.layers << " layers";
  EXPECT_LT(r.max_energy_error, lim.energy) << "largest energy error, " << r.layers << " layers";
  EXPECT_LT(r.kinetic, lim.kinetic) << "kinetic energy at the peak, " << r.layers << " layers";
}

void check_convergence(const std::vector<Row>& rows)
{
  for (std::size_t i = 1; i < rows.size(); ++i)
  {
    EXPECT_LT(std::abs(rows[i].stiffness - 1), std::abs(rows[i - 1].stiffness - 1))
        << "stiffness error must fall under refinement, " << rows[i].layers << " layers";
    EXPECT_LT(std::abs(rows[i].branch_mean), std::abs(rows[i - 1].branch_mean))
        << "propagation error must fall under refinement, " << rows[i].layers << " layers";
    EXPECT_LT(rows[i].sawtooth, rows[i - 1].sawtooth)
        << "saw-tooth must shrink under refinement, " << rows[i].layers << " layers";
  }
}

Row dcb(int layers)
{
  DcbSpec s;
  s.layers = layers;
  s.opening_rate = 500;
  s.damping = 2000;
  const DcbTheory th(s);
  const auto start = std::chrono::steady_clock::now();
  const auto c = run_dcb(s);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  write_curve(output_dir() / fmt::format("dcb_layers{}.csv", layers), c,
              [&](double d) { return th.load(d); });
  Row r = compare(c, th, th.critical_load(), th.critical_opening(), 0.1,
                  1.2 * th.critical_opening(), s.opening - 0.1);
  r.layers = layers;
  r.seconds = seconds;
  r.crack = (c.crack.back()) / th.crack(c.delta.back());
  // From 2 mm of growth (the process zone is then developed and travels
  // with the tip) to the end.
  r.G = fracture_rate(c, s.crack + 2, 1e9, s.width) / th.GIc;
  return r;
}

Row enf(int layers, double shear_strength = 100)
{
  EnfSpec s;
  s.layers = layers;
  s.damping = 2000;
  s.shear_strength = shear_strength;
  const EnfTheory th(s), corrected(s, true);
  const auto start = std::chrono::steady_clock::now();
  const auto c = run_enf(s);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (shear_strength == 100)
    write_curve(
        output_dir() / fmt::format("enf_layers{}.csv", layers), c,
        [&](double d) { return th.load(d); }, [&](double d) { return corrected.load(d); });
  // The branch: from just past the peak to a = 0.9 L (beyond, the crack
  // tip runs into the load point's compression and beam theory fails).
  const double dc = th.compliance(s.crack) * th.critical_load();
  const double a_end = 0.9 * s.half_span;
  const double d_end = th.compliance(a_end) * th.propagation_load(a_end);
  const double window = 0.05;
  Row r = compare(c, th, th.critical_load(), dc, window, 1.02 * dc, d_end);
  r.layers = layers;
  r.seconds = seconds;
  // Crack length where the theory's reaches 0.9 L.
  double a_fe = 0;
  for (std::size_t i = 0; i < c.delta.size(); ++i)
    if (c.delta[i] <= d_end)
      a_fe = c.crack[i];
  r.crack = a_fe / a_end;
  r.G = fracture_rate(c, s.crack + 2, a_end, s.width) / th.GIIc;
  // Corrected beam theory and the compliance-based beam method at the peak.
  const auto sm = c.smoothed(window);
  const auto ipk =
      static_cast<std::size_t>(std::max_element(sm.load.begin(), sm.load.end()) - sm.load.begin());
  r.peak_corrected = sm.load[ipk] / corrected.critical_load();
  const double C0 = 1 / c.stiffness(0.2 * dc, 0.8 * dc);
  const auto eq = equivalent_crack(sm, s, C0);
  r.G_peak = eq.G[ipk] / th.GIIc;
  r.a_eq_peak = eq.a[ipk];
  r.Ef = eq.Ef / th.E11;
  return r;
}

const char* const dcb_title =
    "DCB (AS4/PEEK, 2 x 1.5 mm arms, a0 = 25 mm, b = 25 mm), FE / modified beam theory";
const char* const enf_title =
    "ENF (AS4/PEEK, 2 x 1.5 mm, L = 50 mm, a0 = 37.5 mm, B = 25 mm), FE / beam theory";
} // namespace

#ifndef FDEM_LONG_VERIFICATION

TEST(Delamination, DcbModeIAgainstBeamTheory)
{
  std::vector<Row> rows = {dcb(4), dcb(6)};
  print_table(dcb_title, rows, false);
  check_finest(rows.back(), dcb_limits, true);
  check_convergence(rows);
}

TEST(Delamination, EnfModeIIAgainstBeamTheory)
{
  std::vector<Row> rows = {enf(4), enf(6)};
  print_table(enf_title, rows, true);
  const Row& r = rows.back();
  check_finest(r, enf_limits, false);
  check_convergence(rows);
  // The energy of the peak: G_II of the FE's own compliance (CBBM) reaches
  // GIIc at the peak (measured 1.0033).
  EXPECT_NEAR(r.G_peak, 1.0, 0.01) << "CBBM G_II at the peak";
  // Against corrected beam theory (measured 0.9972; on this mesh the arms'
  // bending stiffness, E_f = 1.015 E11, makes up for most of the process
  // zone's lowering, see the header).
  EXPECT_NEAR(r.peak_corrected, 1.0, 0.01) << "peak against corrected beam theory";
}

#else

// Label "long": the 8-cell mesh, with the 6-cell one for the convergence
// from 6 to 8 cells.
TEST(Delamination, DcbFineMesh)
{
  std::vector<Row> rows = {dcb(6), dcb(8)};
  print_table(dcb_title, rows, false);
  check_finest(rows.back(), dcb_limits, true);
  check_convergence(rows);
}

namespace
{
/// Richardson extrapolation of v(h) = v0 + C h^p from three meshes h1 > h2 >
/// h3 (any ratios): p from the ratio of the differences, by bisection.
/// NaN when the differences change sign (no asymptotic range).
double richardson(double h1, double v1, double h2, double v2, double h3, double v3, double& p)
{
  p = std::numeric_limits<double>::quiet_NaN();
  const double q = (v1 - v2) / (v2 - v3);
  if (!(q > 0))
    return std::numeric_limits<double>::quiet_NaN();
  auto ratio = [&](double e)
  { return (std::pow(h1, e) - std::pow(h2, e)) / (std::pow(h2, e) - std::pow(h3, e)); };
  double lo = 0.05, hi = 10;
  if (!((ratio(lo) - q) * (ratio(hi) - q) < 0))
    return std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 200; ++i)
  {
    const double mid = 0.5 * (lo + hi);
    ((ratio(mid) - q) * (ratio(lo) - q) > 0 ? lo : hi) = mid;
  }
  p = 0.5 * (lo + hi);
  return v3 - (v2 - v3) * std::pow(h3, p) / (std::pow(h2, p) - std::pow(h3, p));
}
} // namespace

TEST(Delamination, EnfFineMesh)
{
  std::vector<Row> rows = {enf(4), enf(6), enf(8)};
  print_table(enf_title, rows, true);
  const Row& r = rows.back();
  check_finest(r, enf_limits, false);
  check_convergence({rows[1], rows[2]});
  EXPECT_NEAR(r.G_peak, 1.0, 0.03) << "CBBM G_II at the peak (measured 0.9907)";
  double p = 0;
  const double extrapolated =
      richardson(1.0 / 4, rows[0].peak_corrected, 1.0 / 6, rows[1].peak_corrected, 1.0 / 8,
                 rows[2].peak_corrected, p);
  // The converged peak against corrected beam theory at the crack length
  // that the process zone adds at the peak: a0 + 0.42 chi h + (a_eq - a0),
  // the CBBM equivalent crack growth from the initial compliance to the
  // peak on the finest mesh (1.50 mm on 8 cells; 1.59, 1.54 on 4, 6).
  EnfSpec s;
  const EnfTheory corrected(s, true);
  const double zone = r.a_eq_peak - s.crack;
  const double expected = (s.crack + corrected.da) / (s.crack + corrected.da + zone);
  std::printf("peak / corrected beam theory: %.4f, %.4f, %.4f on 4, 6, 8 cells; Richardson: %.4f "
              "(order %.2f); with the process zone's %.3f mm: %.4f\n",
              rows[0].peak_corrected, rows[1].peak_corrected, rows[2].peak_corrected, extrapolated,
              p, zone, expected);
  EXPECT_NEAR(r.peak_corrected, 1.0, 0.045)
      << "8-cell peak against corrected beam theory (measured 0.9850)";
  EXPECT_NEAR(extrapolated, expected, 0.015)
      << "extrapolated peak (measured 0.9665) against corrected beam theory with the process "
         "zone (0.9626)";

  // The process zone: doubling the shear strength T shortens the mode II
  // zone, so the equivalent crack at the peak moves toward a0 and the peak
  // rises, while G_II at the peak stays GIIc.
  const Row strong = enf(6, 200);
  print_table("ENF, 6 cells, T = 200 MPa", {strong}, true);
  // Measured: a_eq - a0 = 0.61 mm against 1.54 mm (ratio 0.40), the peak
  // 0.9977 against 0.9694 of simple beam theory, G_II / GIIc 1.0028.
  EXPECT_LT(strong.a_eq_peak - 37.5, 0.6 * (rows[1].a_eq_peak - 37.5))
      << "the equivalent crack extension at the peak must shrink when T is doubled";
  EXPECT_GT(strong.peak, rows[1].peak + 0.015) << "the peak must rise when T is doubled";
  EXPECT_NEAR(strong.G_peak, 1.0, 0.01) << "CBBM G_II at the peak, T = 200 MPa";
}

#endif
