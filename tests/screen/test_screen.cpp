// Verification of the screening analysis (issue 6) against closed forms:
// a layered orthotropic cantilever against beam theory with shear
// correction (2D plane stress and 3D), a simply supported cross-ply plate
// under a central patch load against the Navier series, a bar in uniaxial
// tension against the elastoplastic closed form, and the marking rules.

#include "analysis.h"
#include "case_file.h"
#include "core/error.h"
#include "material/elastic_material.h"
#include "material/material_library.h"
#include "material_point.h"
#include "screen_problem.h"

#include <Eigen/Dense>
#include <dolfinx/common/log.h>
#include <gtest/gtest.h>
#include <petscsys.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

using namespace fdem;
using namespace fdem::screen;

namespace
{
Case case_from(const std::string& name, const std::string& text)
{
  const auto dir = std::filesystem::temp_directory_path() / "fdem_screen_test";
  std::filesystem::create_directories(dir);
  const auto p = dir / (name + ".toml");
  std::ofstream(p) << text;
  return read_case(p);
}

ScreenResult run(const Case& c, std::vector<std::array<double, 3>> probes = {})
{
  RunOptions o;
  o.verbose = false;
  o.probes = std::move(probes);
  return run_screen(MPI_COMM_WORLD, c, o);
}

material::ElasticMaterial lib(const std::string& name)
{
  return material::read_material_library(material::default_library_path()).at(name);
}

/// The engineering moduli of a ply in the x-z section: E_x = 1 / S_xx and
/// G_xz = 1 / S_xz,xz of its compliance in global axes.
std::pair<double, double> section_moduli(const material::ElasticMaterial& m, double angle)
{
  const PointLaw law = make_law(m, angle, 0, 0, 6);
  Eigen::Matrix<double, 6, 6, Eigen::RowMajor> C =
      Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(law.C.data());
  const Eigen::Matrix<double, 6, 6, Eigen::RowMajor> S = C.inverse();
  return {1.0 / S(0, 0), 1.0 / S(5, 5)};
}

/// Tip deflection of a layered cantilever of width b, plies (angle,
/// thickness) from the bottom, under an end load V: Euler-Bernoulli plus
/// the shear compliance of the layered section from its shear-stress
/// distribution (Jourawski with E-weighted first moments), by
/// complementary energy: delta = V L^3 / (3 D) + V L c_s,
/// c_s = int Q(z)^2 / (D^2 b G(z)) dz, D = b int E z^2 dz about the
/// E-weighted neutral axis.
double beam_tip(const material::ElasticMaterial& m,
                const std::vector<std::pair<double, double>>& plies, double L, double b, double V)
{
  const int n = 20000;
  double H = 0;
  for (auto& p : plies)
    H += p.second;
  std::vector<double> E(n), G(n), z(n);
  const double dz = H / n;
  for (int i = 0; i < n; ++i)
  {
    z[i] = (i + 0.5) * dz;
    double z0 = 0;
    for (auto& p : plies)
    {
      if (z[i] <= z0 + p.second || &p == &plies.back())
      {
        std::tie(E[i], G[i]) = section_moduli(m, p.first);
        break;
      }
      z0 += p.second;
    }
  }
  double ez = 0, e = 0;
  for (int i = 0; i < n; ++i)
  {
    ez += E[i] * z[i];
    e += E[i];
  }
  const double zn = ez / e;
  double D = 0;
  for (int i = 0; i < n; ++i)
    D += b * E[i] * (z[i] - zn) * (z[i] - zn) * dz;
  double Q = 0, cs = 0;
  for (int i = n - 1; i >= 0; --i) // Q(z) = b int_z^H E (zeta - zn) dzeta
  {
    const double Qhalf = Q + 0.5 * b * E[i] * (z[i] - zn) * dz;
    cs += Qhalf * Qhalf / (D * D * b * G[i]) * dz;
    Q += b * E[i] * (z[i] - zn) * dz;
  }
  return V * L * L * L / (3 * D) + V * L * cs;
}

std::string cantilever_case(const std::string& structure, double size, int cpp)
{
  return R"(
title = "layered cantilever"
[structure]
type = ")" +
         structure + R"("
length = 100.0
width = 10.0
[layup]
material = "T800/P2302-19"
angles = [0, 90, 90, 0]
thickness = 1.0
[[supports]]
face = "x0"
type = "clamped"
[[loads]]
face = "x1"
force = [0.0, 0.0, -10.0]
[screen]
measures = ["hoffman"]
plasticity = false
steps = 1
[screen.mesh]
size = )" +
         std::to_string(size) +
         R"(
cells_per_ply = )" +
         std::to_string(cpp) + "\n";
}
} // namespace

// The [0/90/90/0] T800 cantilever, L/h = 25, under a 10 N end load: the
// tip deflection of the section's mid-line against beam theory with the
// layered shear correction (shear is 4% of the deflection), the 2D
// plane-stress section on three meshes and the 3D narrow beam. The
// residual error is the clamped root's restraint of warping (beam theory
// assumes a free one), which no mesh removes: measured -0.030%, -0.025%,
// -0.022% (2D), -0.42% (3D, 2 mm hexahedra). Limits 3 x those: 0.1% on
// every 2D mesh, 1.25% in 3D (issue 6 asked for 2%).
TEST(ScreenVerification, LayeredCantileverAgainstBeamTheory)
{
  const auto m = lib("T800/P2302-19");
  const std::vector<std::pair<double, double>> plies = {{0, 1}, {90, 1}, {90, 1}, {0, 1}};
  const double want = beam_tip(m, plies, 100.0, 10.0, 10.0);
  const double bending = 10.0 * 1e6 / 3;
  (void)bending;
  std::vector<double> err2;
  for (auto [size, cpp] : std::vector<std::pair<double, int>>{{4.0, 1}, {2.0, 1}, {1.0, 2}})
  {
    const Case c = case_from("cantilever2d", cantilever_case("beam", size, cpp));
    const auto r = run(c, {{100.0, 0.0, 2.0}});
    const double w = -r.steps.back().probe_u[0][2];
    err2.push_back(std::abs(w / want - 1));
    std::printf("2D cell %.1f mm x %d per ply: tip %.6f mm, beam theory %.6f mm, error %.3f%%\n",
                size, cpp, w, want, 100 * (w / want - 1));
    EXPECT_LT(err2.back(), 1e-3) << "cell " << size << " mm";
  }
  const Case c3 = case_from("cantilever3d", cantilever_case("plate", 2.0, 1));
  const auto r3 = run(c3, {{100.0, 5.0, 2.0}});
  const double w3 = -r3.steps.back().probe_u[0][2];
  std::printf("3D cell 2 mm: tip %.6f mm, beam theory %.6f mm, error %.3f%%\n", w3, want,
              100 * (w3 / want - 1));
  EXPECT_LT(std::abs(w3 / want - 1), 0.0125);
}

// A simply supported [0/90/0] T800 plate, 100 x 100 x 1.5 mm (a/h = 67),
// under a 100 N load spread over a central 5 x 5 mm square: the centre
// deflection against the Navier series of classical laminated plate
// theory (D16 = D26 = 0 for the cross-ply; 200 x 200 terms). The 3D solid
// adds transverse shear (about 1% at this a/h, E1/G13 = 27) that the series
// leaves out, so it is more flexible: measured +1.34%; limits 0 below, 4%
// above (3 x; issue 6 asked for 5%). A quarter model with two symmetry
// planes.
TEST(ScreenVerification, SimplySupportedPlateAgainstNavier)
{
  const auto m = lib("T800/P2302-19");
  const double a = 100, h = 1.5, P = 100, c = 2.5;
  // Bending stiffnesses of the laminate from the plies' plane-stress Q.
  const std::vector<std::pair<double, double>> plies = {{0, 0.5}, {90, 0.5}, {0, 0.5}};
  double D11 = 0, D22 = 0, D12 = 0, D66 = 0, z = -h / 2;
  for (auto [ang, t] : plies)
  {
    const auto Q = material::rotate(material::plane_stress_stiffness(m), ang);
    const double w = (std::pow(z + t, 3) - std::pow(z, 3)) / 3;
    D11 += Q[0] * w;
    D12 += Q[1] * w;
    D22 += Q[4] * w;
    D66 += Q[8] * w;
    z += t;
  }
  const double q0 = P / (4 * c * c);
  double w_navier = 0;
  for (int mm = 1; mm < 400; mm += 2)
    for (int nn = 1; nn < 400; nn += 2)
    {
      const double am = mm * M_PI / a, bn = nn * M_PI / a;
      const double qmn = 16 * q0 / (M_PI * M_PI * mm * nn) * std::sin(mm * M_PI / 2) *
                         std::sin(nn * M_PI / 2) * std::sin(am * c) * std::sin(bn * c);
      const double den =
          D11 * std::pow(am, 4) + 2 * (D12 + 2 * D66) * am * am * bn * bn + D22 * std::pow(bn, 4);
      w_navier += qmn / den * std::sin(mm * M_PI / 2) * std::sin(nn * M_PI / 2);
    }
  const Case cs = case_from("navier", R"(
title = "simply supported cross-ply plate, quarter"
[structure]
type = "plate"
length = 50.0
width = 50.0
[layup]
material = "T800/P2302-19"
angles = [0, 90, 0]
thickness = 0.5
[[supports]]
face = "x0"
type = "simply_supported"
[[supports]]
face = "y0"
type = "simply_supported"
[[supports]]
face = "x1"
type = "symmetry"
[[supports]]
face = "y1"
type = "symmetry"
[[loads]]
center = [50.0, 50.0]
half_size = [2.5, 2.5]
force = [0.0, 0.0, -25.0]
[screen]
measures = ["hoffman"]
plasticity = false
steps = 1
[screen.mesh]
size = 2.5
)");
  const auto r = run(cs, {{50.0, 50.0, 0.75}});
  const double w = -r.steps.back().probe_u[0][2];
  std::printf("Navier: centre %.6f mm, series %.6f mm, error %.3f%%\n", w, w_navier,
              100 * (w / w_navier - 1));
  EXPECT_GT(w / w_navier - 1, 0.0);
  EXPECT_LT(w / w_navier - 1, 0.04);
}

namespace
{
std::string bar_case(const std::string& structure, const std::string& material, double angle,
                     double force, int steps, const std::string& plasticity)
{
  const bool plate = structure == "plate";
  return R"(
title = "bar in tension"
[structure]
type = ")" +
         structure + R"("
length = 20.0
width = 4.0
[layup]
material = ")" +
         material + R"("
angles = [)" +
         std::to_string(angle) + R"(]
thickness = 4.0
)" + plasticity +
         R"(
[[supports]]
face = "x0"
type = "symmetry"
[[supports]]
face = "z0"
type = "symmetry"
)" + (plate ? "[[supports]]\nface = \"y0\"\ntype = \"symmetry\"\n" : "") +
         R"(
[[loads]]
face = "x1"
force = [)" +
         std::to_string(force) + R"(, 0.0, 0.0]
[screen]
measures = ["hoffman"]
threshold = 0.99
steps = )" +
         std::to_string(steps) +
         R"(
[screen.mesh]
size = 4.0
)";
}
} // namespace

// A bar in uniaxial tension loaded to 1.5 times its yield load in 14
// steps: it yields at the step where F reaches sigma_y A and its
// elongation follows the uniaxial curve eps = s / E + (s - s_y) / H, to
// 1e-6 (a uniform state: only the Newton tolerance remains). Von Mises
// (aluminium) and Hoffman across the fibres (T800 at 90 deg, yield at Yt),
// in 2D and 3D.
TEST(ScreenVerification, BarInTensionYieldsAtTheExpectedLoad)
{
  struct Setup
  {
    std::string structure, material;
    double angle, yield, E, H;
  };
  const auto al = lib("aluminium");
  const auto t8 = lib("T800/P2302-19");
  const double H = 1500.0;
  for (const Setup& s :
       std::vector<Setup>{{"beam", "aluminium", 0, 100.0, al.E1, H},
                          {"plate", "aluminium", 0, 100.0, al.E1, H},
                          {"beam", "T800/P2302-19", 90, t8.strength.Yt, t8.E2, H},
                          {"plate", "T800/P2302-19", 90, t8.strength.Yt, t8.E2, H}})
  {
    const double A = 4.0 * 4.0, Fy = s.yield * A;
    const std::string pl =
        s.material == "aluminium"
            ? "[[plasticity]]\nmaterial = \"aluminium\"\nyield = 100.0\nhardening = " +
                  std::to_string(s.H) + "\n"
            : "[[plasticity]]\nmaterial = \"T800/P2302-19\"\nhardening = " + std::to_string(s.H) +
                  "\n";
    const Case c = case_from("bar", bar_case(s.structure, s.material, s.angle, 1.5 * Fy, 14, pl));
    const auto r = run(c, {{20.0, 0.0, 0.0}});
    ASSERT_EQ(r.steps.size(), 14u);
    int first_plastic = -1;
    for (std::size_t k = 0; k < r.steps.size(); ++k)
    {
      const double sig = 1.5 * s.yield * r.steps[k].factor;
      const double eps = r.steps[k].probe_u[0][0] / 20.0;
      const double want = sig / s.E + std::max(0.0, sig - s.yield) / s.H;
      EXPECT_NEAR(eps, want, 1e-6 * want) << s.structure << " " << s.material << " step " << k + 1;
      if (first_plastic < 0 && r.steps[k].plastic_volume > 0)
        first_plastic = static_cast<int>(k);
    }
    // F_k = 1.5 k / 14 F_y: step 9 (0.964 F_y) is elastic, step 10 (1.07 F_y) the first plastic.
    EXPECT_EQ(first_plastic + 1, 10) << s.structure << " " << s.material;
    EXPECT_NEAR(r.steps.back().plastic_volume, 20.0 * A, 1e-9 * 20.0 * A);
  }
}

// The implicit dynamic mode (Newmark, average acceleration) against
// d'Alembert: a fixed-free aluminium bar, L = 100 mm, under an end force
// applied suddenly and held. The end moves at a constant speed to twice
// the static elongation at t = 2L/c and back to zero at 4L/c (c =
// sqrt(E / rho), the bar speed). Limits: the peak 2 u_st within 3% (the
// dispersion of the discrete bar rounds the corners of the sawtooth;
// measured -1.4%), its time within 3% (measured +1.2%), the mean over a
// period u_st within 0.4% (measured +0.13%). The recorded work of the
// (constant) force is F u_end (the 2D forms' width scaling) within 6e-3
// (measured -1.8e-3), and at the peak the bar is nearly at rest: kinetic
// energy below 1.6% of the work (measured 0.54%).
TEST(ScreenVerification, NewmarkBarUnderASuddenLoad)
{
  const Case c = case_from("newmark", R"(
title = "bar, suddenly applied end load"
[structure]
type = "beam"
length = 100.0
width = 4.0
[layup]
material = "aluminium"
angles = [0]
thickness = 4.0
[[plasticity]]
material = "aluminium"
yield = 1000.0
[[supports]]
face = "x0"
type = "symmetry"
[[supports]]
face = "z0"
type = "symmetry"
[functions.step]
t = [0.0, 1.0]
f = [1.0, 1.0]
[[loads]]
face = "x1"
force = [1000.0, 0.0, 0.0]
function = "step"
[screen]
measures = ["von_mises"]
mode = "newmark"
time_step = 0.25e-6
end_time = 80e-6
[screen.mesh]
size = 1.0
)");
  const auto al = lib("aluminium");
  const double L = 100, A = 16, F = 1000, E = al.E1;
  const double ust = F * L / (E * A), cbar = std::sqrt(E / al.rho), T = 4 * L / cbar;
  const auto r = run(c, {{100.0, 0.0, 0.0}});
  double umax = 0, tmax = 0, mean = 0, ke_at_max = 0, w_at_max = 0;
  int n = 0;
  for (const auto& s : r.steps)
  {
    const double ue = s.probe_u[0][0];
    if (ue > umax)
    {
      umax = ue;
      tmax = s.time;
      ke_at_max = s.kinetic_energy;
      w_at_max = s.external_work;
    }
    if (s.time <= T)
    {
      mean += ue;
      ++n;
    }
  }
  mean /= n;
  std::printf(
      "Newmark bar: peak %.5f mm (2 u_st %.5f) at %.2f us (2L/c %.2f us), mean %.5f (u_st %.5f); "
      "at the peak: work / (F u) - 1 = %.2e, kinetic / work = %.2e\n",
      umax, 2 * ust, tmax * 1e6, 0.5 * T * 1e6, mean, ust, w_at_max / (F * umax) - 1,
      ke_at_max / w_at_max);
  EXPECT_NEAR(umax / (2 * ust), 1.0, 0.03);
  EXPECT_NEAR(tmax / (0.5 * T), 1.0, 0.03);
  EXPECT_NEAR(mean / ust, 1.0, 4e-3);
  EXPECT_NEAR(w_at_max, F * umax, 6e-3 * F * umax);
  EXPECT_LT(ke_at_max, 0.016 * w_at_max);
}

namespace
{
std::string plate_marking_case(double threshold, double margin)
{
  return R"(
title = "clamped cross-ply plate under a central load"
[structure]
type = "plate"
length = 40.0
width = 40.0
[layup]
material = "T800/P2302-19"
angles = [0, 90, 0]
thickness = 0.5
[[supports]]
face = "x0"
type = "clamped"
[[supports]]
face = "x1"
type = "clamped"
[[supports]]
face = "y0"
type = "clamped"
[[supports]]
face = "y1"
type = "clamped"
[[loads]]
center = [20.0, 20.0]
half_size = [2.0, 2.0]
force = [0.0, 0.0, -200.0]
[interface]
normal_strength = 50.0
shear_strength = 90.0
[screen]
measures = ["hoffman", "chang_springer"]
plasticity = false
steps = 1
threshold = )" +
         std::to_string(threshold) + "\nmargin = " + std::to_string(margin) +
         "\n[screen.mesh]\nsize = 2.0\n";
}
} // namespace

// Marking: a threshold above the peak index marks nothing; the marked set
// grows monotonically (as sets, cell by cell) as the threshold falls; the
// margin grows it further; the peak sits under the load.
TEST(ScreenMarking, ThresholdAndMargin)
{
  const auto r0 = run(case_from("mark0", plate_marking_case(1.0, 0.0)));
  const double peak = std::max(r0.peak_hoffman, r0.peak_chang_springer);
  ASSERT_GT(peak, 0.1);
  const auto above = run(case_from("mark1", plate_marking_case(1.01 * peak, 0.0)));
  EXPECT_EQ(above.cells_marked, 0);
  std::int64_t last = 0;
  std::vector<std::vector<Point2>> last_sets;
  for (double f : {0.9, 0.7, 0.5, 0.3, 0.2})
  {
    const auto r = run(case_from("markf", plate_marking_case(f * peak, 0.0)));
    EXPECT_GE(r.cells_marked, last) << f;
    last = r.cells_marked;
    if (!last_sets.empty())
    {
      for (std::size_t j = 0; j < r.plies.size(); ++j)
      {
        for (const auto& p : last_sets[j])
        {
          const bool kept = std::find_if(r.plies[j].cells.begin(), r.plies[j].cells.end(),
                                         [&](const Point2& q) {
                                           return q.x == p.x && q.y == p.y;
                                         }) != r.plies[j].cells.end();
          EXPECT_TRUE(kept) << "threshold " << f << " ply " << j << " lost cell " << p.x << ", "
                            << p.y;
        }
      }
    }
    last_sets.clear();
    for (const auto& p : r.plies)
      last_sets.push_back(p.cells);
  }
  EXPECT_GT(last, 0);
  const auto base = run(case_from("markm0", plate_marking_case(0.5 * peak, 0.0)));
  const auto grown = run(case_from("markm1", plate_marking_case(0.5 * peak, 4.0)));
  EXPECT_GT(grown.cells_marked, base.cells_marked);
  // The largest Hoffman index sits under the load (4 x 4 mm at the centre),
  // in the bottom ply (transverse tension under bending).
  const auto top =
      std::max_element(r0.plies.begin(), r0.plies.end(),
                       [](const RegionPart& a, const RegionPart& b) { return a.peak < b.peak; });
  EXPECT_EQ(top->index, 0);
  EXPECT_LT(std::hypot(top->where[0] - 20.0, top->where[1] - 20.0), 4.0)
      << top->where[0] << ", " << top->where[1];
}

// The coupling stage marks a solved screen again with another threshold:
// each marking equals that of a fresh run at its threshold (the region
// parts replaced, not appended; the marker and the summary follow).
TEST(ScreenMarking, MarkAgainWithAnotherThreshold)
{
  const Case c = case_from("remark", plate_marking_case(1.0, 2.0));
  RunOptions o;
  o.verbose = false;
  ScreenProblem p(MPI_COMM_WORLD, c, o);
  p.solve();
  p.mark();
  const double peak = std::max(p.result().peak_hoffman, p.result().peak_chang_springer);
  ASSERT_GT(peak, 0.1);
  const auto fresh_hi = run(case_from("remark_hi", plate_marking_case(0.5 * peak, 2.0)));
  const auto fresh_lo = run(case_from("remark_lo", plate_marking_case(0.2 * peak, 2.0)));
  ASSERT_LT(fresh_hi.cells_marked, fresh_lo.cells_marked); // the two markings differ
  for (const auto* fresh : {&fresh_lo, &fresh_hi, &fresh_lo})
  {
    p.mark(fresh == &fresh_hi ? 0.5 * peak : 0.2 * peak);
    const ScreenResult& r = p.result();
    EXPECT_EQ(r.cells_marked, fresh->cells_marked);
    EXPECT_EQ(r.marked_volume, fresh->marked_volume);
    ASSERT_EQ(r.plies.size(), fresh->plies.size());
    ASSERT_EQ(r.interfaces.size(), fresh->interfaces.size());
    for (std::size_t j = 0; j < r.plies.size(); ++j)
    {
      EXPECT_EQ(r.plies[j].seeds, fresh->plies[j].seeds) << j;
      EXPECT_EQ(r.plies[j].cells.size(), fresh->plies[j].cells.size()) << j;
    }
    for (std::size_t k = 0; k < r.interfaces.size(); ++k)
      EXPECT_EQ(r.interfaces[k].marked, fresh->interfaces[k].marked) << k;
    EXPECT_EQ(r.summary.substr(r.summary.find("With threshold")),
              fresh->summary.substr(fresh->summary.find("With threshold")));
  }
}

namespace
{
std::string hole_case(double threshold)
{
  return R"(
title = "plate with a hole in tension, quarter"
[structure]
type = "plate"
length = 100.0
width = 50.0
hole = { center = [0.0, 0.0], radius = 5.0 }
[layup]
material = "aluminium"
angles = [0]
thickness = 2.0
[[plasticity]]
material = "aluminium"
yield = 300.0
[[supports]]
face = "x0"
type = "symmetry"
[[supports]]
face = "y0"
type = "symmetry"
[[supports]]
face = "z0"
type = "symmetry"
[[loads]]
face = "x1"
force = [10000.0, 0.0, 0.0]
[screen]
measures = ["von_mises"]
plasticity = false
steps = 1
threshold = )" +
         std::to_string(threshold) + "\n[screen.mesh]\nsize = 5.0\nhole_size = 0.5\n";
}
} // namespace

// Kirsch: a quarter of a 200 x 100 x 4 mm aluminium plate (its lower
// half: symmetry on z = 0 too) with a 10 mm
// hole (d / W = 0.1) under a 100 MPa remote tension. The stress
// concentration at the hole's edge, on the section across the load, is
// 3 for an infinite plate and 3.03 for this width (Howland; Heywood's
// K_net = 2 + (1 - d/W)^3 over the net section). The peak von Mises
// index (at the quadrature points, 0.5 mm tetrahedra at the edge) must
// give it within 2% (measured 3.011, -0.62%; issue 6 asked for 5%) and sit
// at the edge (within two edge cells) on that section; the first cells
// marked as the threshold falls are there.
TEST(ScreenMarking, PlateWithAHoleMarksTheHoleEdgeFirst)
{
  const auto r = run(case_from("hole", hole_case(1.0)));
  const double scf = r.peak_von_mises * 300.0 / 100.0;
  std::printf("Kirsch: SCF %.4f (Howland 3.03, infinite plate 3)\n", scf);
  EXPECT_NEAR(scf, 3.03, 0.02 * 3.03);
  const auto& w = r.plies[0].where;
  EXPECT_NEAR(std::hypot(w[0], w[1]), 5.0, 1.0) << w[0] << ", " << w[1];
  EXPECT_LT(w[0], 1.0);
  const auto first = run(case_from("hole2", hole_case(0.9 * r.peak_von_mises)));
  ASSERT_GT(first.cells_marked, 0);
  for (const auto& p : first.plies[0].cells)
    EXPECT_LT(std::hypot(p.x, p.y), 5.0 + 1.0) << p.x << ", " << p.y;
}

// The loads' resultant is exact on any mesh: a patch smaller than a cell
// (radius 0.3 mm on 2 mm cells), one cutting cells, and one on whole
// cells all carry the case's force to 1e-12. The small patch sits on the
// node shared by four cells: it loads those four by a quarter each, as the
// 4 x 4 mm patch of the same cells does, and the plate deflects the same.
TEST(ScreenInput, LoadResultantIsExactOnAnyMesh)
{
  double w_small = 0, w_whole = 0;
  for (const std::string patch : {"radius = 0.3", "radius = 3.1", "half_size = [2.0, 2.0]"})
  {
    std::string text = plate_marking_case(0.5, 0.0);
    text.replace(text.find("half_size = [2.0, 2.0]"), 22, patch);
    const Case c = case_from("patch", text);
    const auto r = run(c, {{20.0, 20.0, 0.75}});
    EXPECT_NEAR(r.applied_force[2], -200.0, 1e-12 * 200.0) << patch;
    EXPECT_NEAR(r.applied_force[0], 0.0, 1e-12 * 200.0) << patch;
    const double w = -r.steps.back().probe_u[0][2];
    if (patch == "radius = 0.3")
      w_small = w;
    if (patch[0] == 'h')
      w_whole = w;
  }
  EXPECT_NEAR(w_small, w_whole, 1e-9 * w_whole);
}

// Supports that leave a rigid-body motion free (here the translation in
// z and the rotations of a plate held only on x = 0 by symmetry): a clear
// error, not a solution of a singular system.
TEST(ScreenInput, FreeRigidBodyMotionIsAnError)
{
  std::string text = hole_case(1.0);
  const auto at = text.find("[[supports]]\nface = \"y0\"");
  ASSERT_NE(at, std::string::npos);
  text.erase(at, text.find("[[loads]]") - at);
  try
  {
    run(case_from("free", text));
    FAIL() << "no error";
  }
  catch (const InputError& e)
  {
    EXPECT_NE(std::string(e.what()).find("rigid-body motion"), std::string::npos) << e.what();
  }
}

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  dolfinx::init_logging(argc, argv);
  PetscInitialize(&argc, &argv, nullptr, nullptr);
  const int rc = RUN_ALL_TESTS();
  PetscFinalize();
  return rc;
}
