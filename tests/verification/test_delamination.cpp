// Delamination specimens against beam theory (shared/reference/
// verification.md): the DCB (mode I, modified beam theory with Williams'
// root-rotation correction chi) and the ENF (mode II, beam theory with
// shear), each made of two non-matching ply meshes (the upper ply's cells
// are 1.2 times longer) bonded by the interface of paper section 5 (eq 17
// onset, bilinear softening) with the AS4/PEEK parameters. Driven at a
// constant rate after a ramp, slowly against the arms' first periods, with
// light mass damping (about 5% of critical for the first mode).
//
// What is compared, on the load-opening (load-deflection) curve:
// - the initial stiffness (least squares over 20-80% of the critical
//   opening) against the beam-theory compliance;
// - the peak load against P_c;
// - the propagation branch against the beam-theory P(delta).
// The crack advances node by node, so the raw load is a saw-tooth about the
// continuum curve; peak and branch are taken from the load averaged over a
// small opening window (a load cell's filter; DCB +-0.1 mm = 3.7% of the
// critical opening, ENF +-0.05 mm = 1.3%). The saw-tooth amplitude itself
// is reported and shrinks under refinement.
//
// Tolerances: 5% (the issue's) on the finest mesh of the default suite
// (6 cells through each arm); convergence: the stiffness error, the
// propagation error and the saw-tooth fall monotonically from 4 to 6 (and
// 8, label "long") cells. CST triangles are stiff in bending: the initial
// stiffness error falls as (1/layers)^2 (DCB 10.9%, 4.3%, 1.3% measured).
//
// Each run writes its curve (and the theory) as CSV to $FDEM_VERIFICATION_OUT
// (ctest sets it to build/verification); the ctest test
// verification_delamination_plots draws them as PNG.
#include "delamination_support.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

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
  double stiffness = 0;   ///< FE / theory initial stiffness
  double peak = 0;        ///< FE (filtered) / theory peak load
  double raw_peak = 0;    ///< FE (unfiltered) / theory peak load
  double branch_mean = 0; ///< mean of FE / theory - 1 on the propagation branch
  double branch_worst = 0;
  double sawtooth = 0; ///< rms of (raw - filtered) / theory on the branch
  double crack = 0;    ///< final crack length, FE / theory
  double energy_error = 0;
};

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
  r.steps = c.steps;
  r.cells = c.cells;
  return r;
}

void print_table(const char* title, const std::vector<Row>& rows)
{
  std::printf("%s\n", title);
  std::printf("layers  cells   steps  stiffness  peak(filt)  peak(raw)  branch mean  worst  "
              "saw-tooth  crack  energy_err\n");
  for (const auto& r : rows)
    std::printf("%6d %6d %7ld  %9.4f  %10.4f  %9.4f  %+11.4f  %.4f  %9.4f  %.4f  %.2e\n", r.layers,
                r.cells, r.steps, r.stiffness, r.peak, r.raw_peak, r.branch_mean, r.branch_worst,
                r.sawtooth, r.crack, r.energy_error);
}

/// `crack`: also compare the crack length (the DCB's; the ENF's delta(a) is
/// so flat that a 1% shift in deflection moves the crack by several mm).
void check_finest(const Row& r, bool crack)
{
  EXPECT_NEAR(r.stiffness, 1.0, 0.05) << "initial stiffness, " << r.layers << " layers";
  EXPECT_NEAR(r.peak, 1.0, 0.05) << "peak load, " << r.layers << " layers";
  EXPECT_LT(std::abs(r.branch_mean), 0.05) << "propagation branch, " << r.layers << " layers";
  EXPECT_LT(r.branch_worst, 0.05) << "propagation branch, " << r.layers << " layers";
  if (crack)
  {
    EXPECT_NEAR(r.crack, 1.0, 0.05) << "final crack length, " << r.layers << " layers";
  }
  EXPECT_LT(r.energy_error, 0.01);
}

[[maybe_unused]] void check_convergence(const std::vector<Row>& rows)
{
  for (std::size_t i = 1; i < rows.size(); ++i)
  {
    EXPECT_LT(std::abs(rows[i].stiffness - 1), std::abs(rows[i - 1].stiffness - 1))
        << "stiffness error must fall under refinement";
    EXPECT_LT(std::abs(rows[i].branch_mean), std::abs(rows[i - 1].branch_mean))
        << "propagation error must fall under refinement";
    EXPECT_LT(rows[i].sawtooth, rows[i - 1].sawtooth) << "saw-tooth must shrink under refinement";
  }
}

Row dcb(int layers)
{
  DcbSpec s;
  s.layers = layers;
  s.opening_rate = 500;
  s.damping = 2000;
  const DcbTheory th(s);
  const auto c = run_dcb(s);
  write_curve(output_dir() / fmt::format("dcb_layers{}.csv", layers), c,
              [&](double d) { return th.load(d); });
  Row r = compare(c, th, th.critical_load(), th.critical_opening(), 0.1,
                  1.2 * th.critical_opening(), s.opening - 0.1);
  r.layers = layers;
  r.crack = (c.crack.back()) / th.crack(c.delta.back());
  return r;
}

Row enf(int layers)
{
  EnfSpec s;
  s.layers = layers;
  s.damping = 2000;
  const EnfTheory th(s);
  const auto c = run_enf(s);
  write_curve(output_dir() / fmt::format("enf_layers{}.csv", layers), c,
              [&](double d) { return th.load(d); });
  // The branch: from just past the peak to a = 0.9 L (beyond, the crack
  // tip runs into the load point's compression and beam theory fails).
  const double dc = th.compliance(s.crack) * th.critical_load();
  const double a_end = 0.9 * s.half_span;
  const double d_end = th.compliance(a_end) * th.propagation_load(a_end);
  Row r = compare(c, th, th.critical_load(), dc, 0.05, 1.02 * dc, d_end);
  r.layers = layers;
  // Crack length where the theory's reaches 0.9 L.
  double a_fe = 0;
  for (std::size_t i = 0; i < c.delta.size(); ++i)
    if (c.delta[i] <= d_end)
      a_fe = c.crack[i];
  r.crack = a_fe / a_end;
  return r;
}
} // namespace

#ifndef FDEM_LONG_VERIFICATION

TEST(Delamination, DcbModeIAgainstBeamTheory)
{
  std::vector<Row> rows = {dcb(4), dcb(6)};
  print_table("DCB (AS4/PEEK, 2 x 1.5 mm arms, a0 = 25 mm, b = 25 mm), FE / modified beam theory",
              rows);
  check_finest(rows.back(), true);
  check_convergence(rows);
}

TEST(Delamination, EnfModeIIAgainstBeamTheory)
{
  std::vector<Row> rows = {enf(4), enf(6)};
  print_table("ENF (AS4/PEEK, 2 x 1.5 mm, L = 50 mm, a0 = 37.5 mm, B = 25 mm), FE / beam theory",
              rows);
  check_finest(rows.back(), false);
  check_convergence(rows);
}

#else

// The third mesh of each study (label "long"): 8 cells through each arm.
TEST(Delamination, DcbFineMesh)
{
  const auto r = dcb(8);
  print_table("DCB, 8 layers", {r});
  check_finest(r, true);
}

TEST(Delamination, EnfFineMesh)
{
  const auto r = enf(8);
  print_table("ENF, 8 layers", {r});
  check_finest(r, false);
}

#endif
