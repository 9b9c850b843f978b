// The screen's core without dolfinx: the material point (elasticity in
// global axes, the Hoffman / von Mises return mapping against the uniaxial
// closed form, its consistent tangent against finite differences), the
// failure indices, the marking geometry and the case file's errors.

#include "case_file.h"
#include "core/error.h"
#include "material/material_library.h"
#include "material_point.h"
#include "region.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

using namespace fdem;
using namespace fdem::screen;

namespace
{
material::ElasticMaterial lib(const std::string& name)
{
  return material::read_material_library(material::default_library_path()).at(name);
}

/// Uniaxial stress along global x with the other stresses zero: the
/// lateral strains solved by Newton with the law's own tangent. Returns
/// sigma_xx for eps_xx and updates the state.
double uniaxial(const PointLaw& law, double exx, PointState& st, double lateral[5])
{
  const int n = law.n;
  double eps[6] = {exx, 0, 0, 0, 0, 0};
  for (int k = 1; k < n; ++k)
    eps[k] = lateral[k - 1];
  double sig[6], tan[36];
  PointState trial;
  for (int it = 0; it < 50; ++it)
  {
    return_map(law, eps, st, trial, sig, tan);
    double r = 0;
    for (int k = 1; k < n; ++k)
      r = std::max(r, std::abs(sig[k]));
    if (r < 1e-10)
      break;
    // Solve tan[1:, 1:] d = -sig[1:]
    Eigen::MatrixXd K(n - 1, n - 1);
    Eigen::VectorXd rhs(n - 1);
    for (int a = 1; a < n; ++a)
    {
      rhs(a - 1) = -sig[a];
      for (int b = 1; b < n; ++b)
        K(a - 1, b - 1) = tan[a * n + b];
    }
    const Eigen::VectorXd d = K.lu().solve(rhs);
    for (int a = 1; a < n; ++a)
      eps[a] += d(a - 1);
  }
  for (int k = 1; k < n; ++k)
    lateral[k - 1] = eps[k];
  st = trial;
  return sig[0];
}

/// Strain-driven uniaxial stress up to `reach` times the yield strain in
/// `steps` steps: sigma against the bilinear closed form sigma = E eps,
/// then Y + E H / (E + H) (eps - Y / E), to `tol` Y.
void expect_uniaxial_curve(const PointLaw& law, double E, double Y, double H, double reach,
                           int steps, double tol)
{
  PointState st;
  double lat[5] = {0, 0, 0, 0, 0};
  for (int i = 1; i <= steps; ++i)
  {
    const double e = reach * Y / E * i / steps;
    const double s = uniaxial(law, e, st, lat);
    const double want = e <= Y / E ? E * e : Y + E * H / (E + H) * (e - Y / E);
    EXPECT_NEAR(s, want, tol * Y) << "n " << law.n << " eps " << e;
  }
}

std::filesystem::path write_case(const std::string& name, const std::string& text)
{
  const auto dir = std::filesystem::temp_directory_path() / "fdem_screen_core";
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p;
}

const char* kBase = R"(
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
[[loads]]
center = [20.0, 20.0]
radius = 2.0
force = [0.0, 0.0, -100.0]
[interface]
normal_strength = 50.0
shear_strength = 90.0
)";

std::string error_of(const std::string& text)
{
  try
  {
    read_case(write_case("bad.toml", text));
  }
  catch (const InputError& e)
  {
    return e.what();
  }
  return "";
}
} // namespace

// The law's stiffness is the material's in global axes: C(0 deg) is the
// material's, C(90 deg) swaps 1 and 2; the plane-stress section of an
// isotropic material is E / (1 - nu^2) [[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]].
TEST(ScreenMaterialPoint, ElasticStiffnessInGlobalAxes)
{
  const auto t800 = lib("T800/P2302-19");
  const auto cm = material::stiffness_3d(t800);
  const PointLaw l0 = make_law(t800, 0.0, 0, 0, 6);
  const PointLaw l90 = make_law(t800, 90.0, 0, 0, 6);
  for (int k = 0; k < 36; ++k)
    EXPECT_NEAR(l0.C[k], cm[k], 1e-9 * cm[0]);
  EXPECT_NEAR(l90.C[0], cm[7], 1e-9 * cm[0]);   // C_xx = C_22
  EXPECT_NEAR(l90.C[7], cm[0], 1e-9 * cm[0]);   // C_yy = C_11
  EXPECT_NEAR(l90.C[35], cm[28], 1e-9 * cm[0]); // C_xz = C_23 (shear 23 <-> xz)
  const auto steel = lib("steel");
  const PointLaw ps = make_law(steel, 0.0, 250.0, 0, 3);
  const double E = steel.E1, nu = steel.nu12, f = E / (1 - nu * nu);
  const double want[9] = {f, f * nu, 0, f * nu, f, 0, 0, 0, f * (1 - nu) / 2};
  for (int k = 0; k < 9; ++k)
    EXPECT_NEAR(ps.C[k], want[k], 1e-9 * E) << k;
}

// Von Mises with linear hardening in uniaxial stress: yield at sigma_y,
// then sigma = sigma_y + E H / (E + H) (eps - sigma_y / E), to 1e-8 (the
// return is solved to 1e-11; the lateral equilibrium to 1e-10 MPa).
TEST(ScreenMaterialPoint, VonMisesUniaxialCurve)
{
  const auto al = lib("aluminium");
  const double sy = 100.0, H = 2000.0, E = al.E1;
  for (int n : {6, 3})
    expect_uniaxial_curve(make_law(al, 0.0, sy, H, n), E, sy, H, 4.0, 40, 1e-8);
}

// An orthotropic ply loaded across its fibres (90 deg ply, stress along
// x = the ply's 2 axis) yields at Yt and hardens as Yt + H eps_p.
TEST(ScreenMaterialPoint, HoffmanTransverseUniaxialCurve)
{
  const auto t800 = lib("T800/P2302-19");
  const double Yt = t800.strength.Yt, H = 1000.0;
  // The transverse modulus in uniaxial stress (plane-stress or 3D): E2.
  for (int n : {6, 3})
    expect_uniaxial_curve(make_law(t800, 90.0, 0, H, n), t800.E2, Yt, H, 3.0, 30, 1e-7);
}

// The consistent tangent is the derivative of the returned stress:
// central differences on random plastic states, relative error 1e-5
// (differences of step 1e-7 of the strain scale). Strains of 0.005 are
// about six times the transverse yield strain: well beyond what a load
// step of the screen asks of a point.
TEST(ScreenMaterialPoint, ConsistentTangentMatchesFiniteDifferences)
{
  const auto t800 = lib("T800/P2302-19");
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int n : {6, 3})
    for (double H : {0.0, 500.0})
    {
      const PointLaw law = make_law(t800, 30.0, 0, H, n);
      int plastic = 0;
      for (int trial_no = 0; trial_no < 100; ++trial_no)
      {
        double eps[6];
        for (int k = 0; k < n; ++k)
          eps[k] = 0.005 * g(rng);
        PointState st, tr;
        double sig[6], tan[36];
        const auto r = return_map(law, eps, st, tr, sig, tan);
        ASSERT_TRUE(r.converged);
        if (!r.plastic)
          continue;
        ++plastic;
        double scale = 0;
        for (int k = 0; k < n * n; ++k)
          scale = std::max(scale, std::abs(tan[k]));
        for (int j = 0; j < n; ++j)
        {
          const double h = 1e-7 * 0.005;
          double ep[6], em[6], sp[6], sm[6], tp[36];
          std::copy(eps, eps + n, ep);
          std::copy(eps, eps + n, em);
          ep[j] += h;
          em[j] -= h;
          PointState t2;
          return_map(law, ep, st, t2, sp, tp);
          return_map(law, em, st, t2, sm, tp);
          for (int i = 0; i < n; ++i)
            EXPECT_NEAR((sp[i] - sm[i]) / (2 * h), tan[i * n + j], 1e-5 * scale) << i << "," << j;
        }
      }
      EXPECT_GT(plastic, 10);
    }
}

// The returned stress lies on the surface (index sbar) and the Hoffman
// index is 1 on the initial surface, homogeneous of degree one.
TEST(ScreenMaterialPoint, FailureIndexIsTheRadialStrengthRatio)
{
  const auto t800 = lib("T800/P2302-19");
  const PointLaw law = make_law(t800, 45.0, 0, 0, 6);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int k = 0; k < 200; ++k)
  {
    double s[6], s2[6];
    for (int i = 0; i < 6; ++i)
      s[i] = 50 * g(rng);
    const double fi = failure_index(law, s);
    if (fi == 0)
      continue;
    for (int i = 0; i < 6; ++i)
      s2[i] = s[i] / fi; // on the surface
    double q = 0, l = 0;
    for (int i = 0; i < 6; ++i)
    {
      l += law.p[i] * s2[i];
      for (int j = 0; j < 6; ++j)
        q += s2[i] * law.P[i * 6 + j] * s2[j];
    }
    EXPECT_NEAR(0.5 * q + l, 1.0, 1e-10);
    for (int i = 0; i < 6; ++i)
      s2[i] = 3 * s[i];
    EXPECT_NEAR(failure_index(law, s2), 3 * fi, 1e-10 * fi);
  }
  // Uniaxial along the fibres (0 deg ply): Xt in tension, Xc in compression.
  const PointLaw l0 = make_law(t800, 0.0, 0, 0, 6);
  const double st[6] = {t800.strength.Xt, 0, 0, 0, 0, 0},
               sc[6] = {-t800.strength.Xc, 0, 0, 0, 0, 0};
  EXPECT_NEAR(failure_index(l0, st), 1.0, 1e-12);
  EXPECT_NEAR(failure_index(l0, sc), 1.0, 1e-12);
  // Von Mises: sigma_vm / yield.
  const PointLaw vm = make_law(lib("steel"), 0.0, 250.0, 0, 6);
  const double s3[6] = {100, -50, 20, 30, 10, -40};
  EXPECT_NEAR(failure_index(vm, s3), von_mises(6, s3) / 250.0, 1e-12);
}

TEST(ScreenMaterialPoint, ChangSpringerIndex)
{
  const double s[6] = {0, 0, 30, 0, 40, 30}; // s_zz, s_yz, s_xz
  EXPECT_NEAR(chang_springer_index(6, s, 50, 100), std::sqrt(0.36 + 0.25), 1e-14);
  const double c[6] = {0, 0, -30, 0, 0, 50}; // compression does not count
  EXPECT_NEAR(chang_springer_index(6, c, 50, 100), 0.5, 1e-14);
  const double p[3] = {10, 25, 50}; // plane stress [xx, zz, xz]
  EXPECT_NEAR(chang_springer_index(3, p, 50, 100), std::sqrt(0.25 + 0.25), 1e-14);
}

TEST(ScreenRegion, WithinReachAndClusters)
{
  std::vector<Point2> cells;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 10; ++j)
      cells.push_back({i + 0.5, j + 0.5});
  const std::vector<Point2> seeds = {{3.5, 3.5}, {15.5, 5.5}};
  const auto in0 = within_reach(cells, seeds, 0.5);
  EXPECT_EQ(std::count(in0.begin(), in0.end(), 1), 2);
  const auto in1 = within_reach(cells, seeds, 1.5); // the 3x3 around each
  EXPECT_EQ(std::count(in1.begin(), in1.end(), 1), 18);
  const auto in2 = within_reach(cells, seeds, 2.01); // + the four at distance 2
  EXPECT_EQ(std::count(in2.begin(), in2.end(), 1), 26);
  std::vector<Point2> marked;
  for (std::size_t k = 0; k < cells.size(); ++k)
    if (in1[k])
      marked.push_back(cells[k]);
  const auto boxes = cluster_boxes(marked, 1.5, 0.5);
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_EQ(boxes[0].cells, 9);
  EXPECT_DOUBLE_EQ(boxes[0].x0, 2.0);
  EXPECT_DOUBLE_EQ(boxes[0].x1, 5.0);
  EXPECT_DOUBLE_EQ(boxes[1].x0, 14.0);
  EXPECT_DOUBLE_EQ(boxes[1].y1, 7.0);
}

TEST(ScreenCaseFile, ReadsTheLayupAndDefaults)
{
  const Case c = read_case(write_case("ok.toml", kBase));
  ASSERT_EQ(c.plies.size(), 3u);
  EXPECT_DOUBLE_EQ(c.thickness, 1.5);
  EXPECT_DOUBLE_EQ(c.plies[1].z0, 0.5);
  EXPECT_DOUBLE_EQ(c.plies[1].angle, 90.0);
  EXPECT_EQ(c.screen.cell, "hex");
  EXPECT_TRUE(c.supports[0].fixed[0] && c.supports[0].fixed[1] && c.supports[0].fixed[2]);
  EXPECT_DOUBLE_EQ(c.peak_force(c.loads[0])[2], -100.0);
}

// The bad inputs of issue 6: each a one-line error naming file, key and value.
TEST(ScreenCaseFile, BadInputNamesTheKey)
{
  std::string base = kBase;
  auto with = [&](const std::string& from, const std::string& to)
  {
    std::string s = base;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  auto e = error_of(with("material = \"T800/P2302-19\"", "material = \"unobtainium\""));
  EXPECT_NE(e.find("layup.material"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown material 'unobtainium'"), std::string::npos) << e;
  EXPECT_NE(e.find("bad.toml"), std::string::npos) << e;
  e = error_of(with("thickness = 0.5", "thickness = [0.5, 0.0, 0.5]"));
  EXPECT_NE(e.find("layup.thickness"), std::string::npos) << e;
  EXPECT_NE(e.find("ply 2 has thickness 0"), std::string::npos) << e;
  for (const std::string t : {"0.0", "-1.0", "inf", "nan"})
  {
    e = error_of(base + "[screen]\nthreshold = " + t + "\n");
    EXPECT_NE(e.find("screen.threshold"), std::string::npos) << t << ": " << e;
    EXPECT_TRUE(e.find("(0, inf)") != std::string::npos || e.find("finite") != std::string::npos)
        << e;
  }
  e = error_of(with("center = [20.0, 20.0]", "center = [90.0, 20.0]"));
  EXPECT_NE(e.find("loads[0].center"), std::string::npos) << e;
  EXPECT_NE(e.find("loads no boundary"), std::string::npos) << e;
  e = error_of(with("face = \"x0\"", "face = \"w0\""));
  EXPECT_NE(e.find("supports"), std::string::npos) << e;
  e = error_of(with("normal_strength = 50.0", "normal_strength = -5.0"));
  EXPECT_NE(e.find("interface.normal_strength"), std::string::npos) << e;
  e = error_of(base + "[screen]\nmode = \"explicit\"\n");
  EXPECT_NE(e.find("screen.mode"), std::string::npos) << e;
  e = error_of(base + "[screen]\nmode = \"newmark\"\n");
  EXPECT_NE(e.find("screen.time_step: required"), std::string::npos) << e;
  e = error_of(base + "[screen]\nmode = \"newmark\"\ntime_step = 1e-7\n");
  EXPECT_NE(e.find("end_time"), std::string::npos) << e; // no history to take it from
  e = error_of(base + "[screen]\ntime_step = 1e-7\n");
  EXPECT_NE(e.find("is for mode = \"newmark\""), std::string::npos) << e;
  e = error_of(base + "[screen]\nmeasures = [\"tsai_wu\"]\n");
  EXPECT_NE(e.find("unknown measure 'tsai_wu'"), std::string::npos) << e;
}
