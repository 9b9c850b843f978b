// The Hashin law (material/hashin.h): onset at the strengths, the energy
// dissipated to failure per unit band area in each mode (plane stress and
// 3D), irreversibility, the element sets and the solver with it, and the
// mesh objectivity of the dissipated energy.
#include "core/error.h"
#include "element/law_registry.h"
#include "element/solid3d.h"
#include "element/tri3_plane_stress.h"
#include "material/hashin.h"
#include "mesh/mesh.h"
#include "solver/explicit_solver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "energy_audit.h"
#include "model_builder.h"
#include "pulled_strip.h"

using namespace fdem;
using material::HashinLaw;

namespace
{
material::Strengths t300_strengths()
{
  material::Strengths s;
  s.Xt = 1730, s.Xc = 1380, s.Yt = 66.5, s.Yc = 26.8, s.S12 = 133.7;
  return s;
}

element::SectionFailure hashin_failure(double angle, double Gf_fibre = 40, double Gf_matrix = 2)
{
  const auto mat = test::t300();
  element::SectionFailure f;
  f.enabled = true;
  f.law = "hashin";
  f.strengths = t300_strengths();
  f.strengths.S23 = 60; // a transverse shear strength of its own (S12 by default)
  f.angle_deg = angle;
  f.Qm = material::plane_stress_stiffness(mat);
  f.Cm = material::stiffness_3d(mat);
  f.E1 = mat.E1, f.E2 = mat.E2, f.G12 = mat.G12;
  f.Gf_fibre = Gf_fibre, f.Gf_matrix = Gf_matrix;
  return f;
}

HashinLaw::Data<3> data_2d(const element::SectionFailure& f)
{
  material::PlyAxes2D ax;
  ax.enabled = true;
  ax.Qm = f.Qm;
  return HashinLaw::PlaneStress::make(f, ax);
}

HashinLaw::Data<6> data_3d(const element::SectionFailure& f)
{
  material::PlyAxes3D ax;
  ax.enabled = true;
  for (int i = 0; i < 6; ++i)
    ax.T[7 * i] = 1;
  ax.Cm = f.Cm;
  return HashinLaw::Solid::make(f, ax);
}

/// One material point: its state and what the element kernels do with a
/// failed one (no stress).
template <int N> struct Point
{
  std::array<double, N> strain{};
  std::array<double, HashinLaw::modes_history + N> h{};
  std::uint8_t mode = 0;
  bool failed = false;

  material::PointUpdate step(const HashinLaw::Data<N>& d, const double lc[2], const double* eps,
                             double* sig)
  {
    if (failed)
    {
      std::fill(sig, sig + N, 0.0);
      return {};
    }
    const material::PointState p{strain.data(), h.data(), mode};
    const auto r = HashinLaw::update<N>(d, lc, eps, p, sig);
    failed = r.failed;
    return r;
  }
  double damage() const { return HashinLaw::softening(h.data()); }
};

constexpr int normals(int N)
{
  return N == 3 ? 2 : 3;
}

/// One step of a uniaxial stress test: strain component `comp` set to e,
/// the other normal strains solved (Newton, finite-difference Jacobian on
/// copies of the point) so that their stresses vanish; the shear strains
/// stay zero (no normal-shear coupling in material axes). Returns the
/// stress of `comp` and the point's update.
template <int N>
double uniaxial_step(Point<N>& pt, const HashinLaw::Data<N>& d, const double lc[2], int comp,
                     double e, std::array<double, N>& eps, material::PointUpdate& r)
{
  eps[comp] = e;
  std::vector<int> lat;
  if (comp < normals(N))
    for (int j = 0; j < normals(N); ++j)
      if (j != comp)
        lat.push_back(j);
  double sig[N];
  const auto n = lat.size();
  for (int it = 0; it < 30 && n > 0; ++it)
  {
    Point<N> trial = pt;
    trial.step(d, lc, eps.data(), sig);
    double res = 0;
    for (const int j : lat)
      res = std::max(res, std::abs(sig[j]));
    if (res < 1e-11 * std::max(1.0, std::abs(sig[comp])))
      break;
    double J[2][2] = {}, s0[2] = {};
    for (std::size_t a = 0; a < n; ++a)
      s0[a] = sig[lat[a]];
    for (std::size_t b = 0; b < n; ++b)
    {
      auto pe = eps;
      const double h = 1e-7 * std::abs(e) + 1e-14;
      pe[lat[b]] += h;
      Point<N> t2 = pt;
      double s2[N];
      t2.step(d, lc, pe.data(), s2);
      for (std::size_t a = 0; a < n; ++a)
        J[a][b] = (s2[lat[a]] - s0[a]) / h;
    }
    double dx[2];
    if (n == 1)
      dx[0] = -s0[0] / J[0][0];
    else
    {
      const double det = J[0][0] * J[1][1] - J[0][1] * J[1][0];
      dx[0] = -(J[1][1] * s0[0] - J[0][1] * s0[1]) / det;
      dx[1] = -(J[0][0] * s0[1] - J[1][0] * s0[0]) / det;
    }
    for (std::size_t a = 0; a < n; ++a)
      eps[lat[a]] += dx[a];
  }
  r = pt.step(d, lc, eps.data(), sig);
  return sig[comp];
}

struct Case
{
  const char* name;
  int comp;    ///< the loaded component
  double sign; ///< tension +1, compression -1
  double X;    ///< its strength
  bool fibre;  ///< the mode's kind
  double Gf;   ///< its fracture energy
};

/// The strain of a uniaxial stress s along comp, undamaged: S0 s.
template <int N> std::array<double, N> strain_of(const HashinLaw::Data<N>& d, int comp, double s)
{
  std::array<double, N> e{};
  for (int i = 0; i < N; ++i)
    e[i] = d.S0[N * i + comp] * s;
  return e;
}

template <int N> void check_onset(const HashinLaw::Data<N>& d, const Case& c, const double lc[2])
{
  // Just below the strength: nothing; just above: onset in the mode, its
  // onset energy X^2 / E (the uniaxial stress on the surface), and the
  // ray scaling 1 at the strength to round-off.
  for (const double k : {1 - 1e-12, 1 + 1e-12})
  {
    Point<N> pt;
    auto e = strain_of(d, c.comp, c.sign * c.X * k);
    double sig[N];
    const auto r = pt.step(d, lc, e.data(), sig);
    EXPECT_FALSE(r.failed);
    if (k < 1)
    {
      EXPECT_EQ(pt.mode, 0) << c.name;
      for (int m = 0; m < HashinLaw::modes_history; ++m)
        EXPECT_EQ(pt.h[m], 0.0) << c.name;
      continue;
    }
    ASSERT_EQ(pt.mode, static_cast<std::uint8_t>(c.fibre ? material::FailureMode::fibre
                                                         : material::FailureMode::matrix))
        << c.name;
    double e0 = 0;
    for (int m = 0; m < 4; ++m)
      e0 = std::max(e0, pt.h[2 * m]);
    const double X = std::sqrt(e0 / d.S0[N * c.comp + c.comp]);
    // Measured: 1 ulp in plane stress, 1.1e-13 in 3D (the strain from the
    // inverse of the 6 x 6 stiffness); limit 4e-13.
    EXPECT_NEAR(X, c.X, 4e-13 * c.X) << c.name;
  }
}

template <int N> std::vector<Case> cases(const HashinLaw::Data<N>& d)
{
  std::vector<Case> v = {{"fibre tension", 0, 1, d.Xt, true, d.Gf_fibre},
                         {"fibre compression", 0, -1, d.Xc, true, d.Gf_fibre},
                         {"matrix tension 22", 1, 1, d.Yt, false, d.Gf_matrix},
                         {"matrix compression 22", 1, -1, d.Yc, false, d.Gf_matrix}};
  if constexpr (N == 3)
    v.push_back({"in-plane shear 12", 2, 1, d.S12, false, d.Gf_matrix});
  else
  {
    v.push_back({"matrix tension 33", 2, 1, d.Yt, false, d.Gf_matrix});
    v.push_back({"matrix compression 33", 2, -1, d.Yc, false, d.Gf_matrix});
    v.push_back({"shear 12", 3, 1, d.S12, false, d.Gf_matrix});
    v.push_back({"shear 23", 4, 1, d.S23, false, d.Gf_matrix});
    v.push_back({"shear 13", 5, 1, d.S13, false, d.Gf_matrix});
  }
  return v;
}

/// Drives a uniaxial stress along c to failure in n steps; the work of the
/// loaded stress (trapezoidal) and the law's dissipation, per unit volume.
template <int N>
void to_failure(const HashinLaw::Data<N>& d, const Case& c, const double lc[2], int n, double& work,
                double& dissipated, double& peak)
{
  const double E = 1 / d.S0[N * c.comp + c.comp];
  const double ef = 2 * c.Gf / (c.X * lc[c.fibre ? 0 : 1]); // final strain of the 1D law
  const double e_end = 1.1 * ef;
  Point<N> pt;
  std::array<double, N> eps{};
  double s_prev = 0, e_prev = 0;
  work = dissipated = peak = 0;
  for (int k = 1; k <= n; ++k)
  {
    const double e = c.sign * e_end * k / n;
    material::PointUpdate r;
    const double s = uniaxial_step<N>(pt, d, lc, c.comp, e, eps, r);
    work += 0.5 * (s + s_prev) * (e - e_prev);
    dissipated += r.dissipation;
    peak = std::max(peak, std::abs(s));
    s_prev = s, e_prev = e;
  }
  EXPECT_TRUE(pt.failed) << c.name;
  (void)E;
}
} // namespace

TEST(Hashin, OnsetAtTheStrengthsPlaneStress)
{
  const auto d = data_2d(hashin_failure(0));
  const double lc[2] = {0.5, 0.5};
  for (const auto& c : cases(d))
    check_onset(d, c, lc);
}

TEST(Hashin, OnsetAtTheStrengths3D)
{
  const auto d = data_3d(hashin_failure(0));
  const double lc[2] = {0.5, 0.5};
  for (const auto& c : cases(d))
    check_onset(d, c, lc);
}

// Hashin's own check: uniaxial compression across the fibres at -Yc and
// the in-plane shear S12 are on the matrix compression and tension
// surfaces whatever S23 (the linear term of matrix compression).
TEST(Hashin, IndicesAreOneOnTheStrengths)
{
  for (const double S23 : {10.0, 60.0, 133.7})
  {
    auto f = hashin_failure(0);
    f.strengths.S23 = S23;
    const auto d = data_2d(f);
    const double yc[3] = {0, -d.Yc, 0}, s12[3] = {0, 0, d.S12};
    EXPECT_NEAR(HashinLaw::index<3>(d, HashinLaw::matrix_compression, yc), 1.0, 1e-15);
    EXPECT_NEAR(HashinLaw::index<3>(d, HashinLaw::matrix_tension, s12), 1.0, 1e-15);
    // Homogeneous of degree one: twice the stress, twice the index.
    const double yc2[3] = {0, -2 * d.Yc, 0};
    EXPECT_NEAR(HashinLaw::index<3>(d, HashinLaw::matrix_compression, yc2), 2.0, 1e-14);
  }
}

// Each mode driven to failure in uniaxial stress with the band width l_c
// dissipates G_f / l_c per unit volume (G_f per unit band area): the work
// of the stress and the law's booked dissipation. The work is the area of
// the bilinear law (exact on its two lines, the error from the steps
// across the onset and the failure; measured <= 4.2e-6 with 4000 steps,
// limit 1.3e-5); the booking, the energy the stiffness loss releases by
// the trapezoidal rule in the strain, is second order in the step
// (measured <= 2.0e-5, matrix compression, 3D; limit 6e-5). The peak
// stress is the strength less one softening step (measured <= 2.4e-4 below
// it; limit 7e-4), never above it.
template <int N> void check_dissipation(const HashinLaw::Data<N>& d)
{
  const double lc[2] = {0.5, 0.25};
  double worst_w = 0, worst_d = 0, worst_p = 0;
  for (const auto& c : cases(d))
  {
    double W = 0, D = 0, peak = 0;
    to_failure(d, c, lc, 4000, W, D, peak);
    const double expected = c.Gf / lc[c.fibre ? 0 : 1];
    const double ew = std::abs(W / expected - 1), ed = std::abs(D / expected - 1);
    const double ep = std::abs(peak / c.X - 1);
    std::printf("%dD %-22s work %.9g, booked %.9g, Gf/lc %.9g: errors %.2e %.2e, peak %.6g "
                "(X %.6g)\n",
                N == 3 ? 2 : 3, c.name, W, D, expected, ew, ed, peak, c.X);
    EXPECT_LT(ew, 1.3e-5) << c.name;
    EXPECT_LT(ed, 6e-5) << c.name;
    EXPECT_LT(ep, 7e-4) << c.name;
    EXPECT_LE(peak, c.X * (1 + 1e-12)) << c.name;
    worst_w = std::max(worst_w, ew), worst_d = std::max(worst_d, ed),
    worst_p = std::max(worst_p, ep);
  }
  std::printf("largest errors: work %.2e, booked %.2e, peak %.2e\n", worst_w, worst_d, worst_p);
}

TEST(Hashin, DissipatesGfPerBandAreaPlaneStress)
{
  check_dissipation(data_2d(hashin_failure(0)));
}

TEST(Hashin, DissipatesGfPerBandArea3D)
{
  check_dissipation(data_3d(hashin_failure(0)));
}

// Damage is irreversible: unloading from the softening branch follows the
// secant (sigma / eps constant, nothing dissipated), reloading is elastic
// with the damaged stiffness up to the largest strain reached and then
// goes on along the softening line of a monotonic load; compression after
// tension damage is undamaged in the matrix (the crack closes: the
// unilateral stiffness, material/hashin.h), and books nothing.
TEST(Hashin, IrreversibleUnloadingAndReloading)
{
  const auto d = data_2d(hashin_failure(0));
  const double lc[2] = {0.5, 0.5};
  const Case c{"matrix tension 22", 1, 1, d.Yt, false, d.Gf_matrix};
  const double e0 = d.Yt * d.S0[4];
  const double ef = 2 * c.Gf / (c.X * lc[1]);
  const double e_max = e0 + 0.5 * (ef - e0);
  Point<3> pt, mono;
  std::array<double, 3> eps{}, eps_m{};
  material::PointUpdate r;
  const int n = 400;
  for (int k = 1; k <= n; ++k)
    uniaxial_step<3>(pt, d, lc, 1, e_max * k / n, eps, r);
  const double d_max = pt.damage();
  ASSERT_GT(d_max, 0.3);
  ASSERT_LT(d_max, 0.99);
  const double secant = uniaxial_step<3>(pt, d, lc, 1, e_max, eps, r) / e_max;
  // Unload to zero, on into compression (to half the strain of Yc, below
  // the matrix compression onset), and reload to e_max.
  const double e_c = 0.5 * d.Yc * d.S0[4];
  auto strain = [&](int k) { return k >= 0 ? e_max * k / n : e_c * k / n; };
  for (int k = n; k >= -n; --k)
  {
    const double e = strain(k);
    const double s = uniaxial_step<3>(pt, d, lc, 1, e, eps, r);
    EXPECT_EQ(r.dissipation, 0.0) << k;
    EXPECT_EQ(pt.damage(), d_max) << k;
    if (k > 0)
    {
      EXPECT_NEAR(s / e, secant, 1e-9 * secant) << k;
    }
    else if (k < 0)
    {
      EXPECT_NEAR(s / e, 1 / d.S0[4], 1e-9 / d.S0[4]) << "compression: closed, " << k;
    }
  }
  for (int k = -n; k <= n; ++k)
  {
    const double e = strain(k);
    uniaxial_step<3>(pt, d, lc, 1, e, eps, r);
    EXPECT_EQ(r.dissipation, 0.0) << k;
    EXPECT_EQ(pt.damage(), d_max);
  }
  // Beyond: the monotonic curve.
  for (int k = 1; k <= 2 * n; ++k)
    uniaxial_step<3>(mono, d, lc, 1, 1.4 * e_max * k / (2 * n), eps_m, r);
  double s = 0;
  for (int k = 1; k <= n; ++k)
    s = uniaxial_step<3>(pt, d, lc, 1, e_max + 0.4 * e_max * k / n, eps, r);
  EXPECT_GT(pt.damage(), d_max);
  const double s_mono = uniaxial_step<3>(mono, d, lc, 1, 1.4 * e_max, eps_m, r);
  EXPECT_NEAR(s, s_mono, 1e-9 * d.Yt);
  EXPECT_NEAR(pt.damage(), mono.damage(), 1e-12);
}

// Closure: a point damaged in matrix tension (uniaxial s22 on the
// softening branch, d_mt > 0.3) has the undamaged E2 in uniaxial
// compression along 22 (and in 3D the undamaged E3 along 33), and the
// damaged secant again in tension; nothing is booked. The max rule of
// the previous law (d_m = max(d_mt, d_mc) whatever the sign) fails the
// compression checks (its compressive modulus is the tension secant).
template <int N> void check_closure(const HashinLaw::Data<N>& d)
{
  const double lc[2] = {0.5, 0.5};
  const double e0 = d.Yt * d.S0[N + 1];
  const double ef = 2 * d.Gf_matrix / (d.Yt * lc[1]);
  const double e_max = e0 + 0.5 * (ef - e0);
  Point<N> pt;
  std::array<double, N> eps{};
  material::PointUpdate r;
  for (int k = 1; k <= 400; ++k)
    uniaxial_step<N>(pt, d, lc, 1, e_max * k / 400, eps, r);
  ASSERT_GT(pt.h[2 * HashinLaw::matrix_tension + 1], 0.3);
  const double d_mt = pt.h[2 * HashinLaw::matrix_tension + 1];
  const double secant = uniaxial_step<N>(pt, d, lc, 1, e_max, eps, r) / e_max;
  EXPECT_LT(secant, 0.75 / d.S0[N + 1]);
  for (int comp = 1; comp < normals(N); ++comp)
  {
    const double E = 1 / d.S0[N * comp + comp];
    const double e_c = -0.5 * d.Yc / E; // below the matrix compression onset
    std::array<double, N> e{};
    const double s = uniaxial_step<N>(pt, d, lc, comp, e_c, e, r);
    EXPECT_NEAR(s / e_c, E, 1e-9 * E) << N << " components: compression along " << comp;
    EXPECT_EQ(r.dissipation, 0.0);
  }
  std::array<double, N> e{};
  const double s = uniaxial_step<N>(pt, d, lc, 1, e_max, e, r);
  EXPECT_NEAR(s / e_max, secant, 1e-9 * secant);
  EXPECT_EQ(r.dissipation, 0.0);
  EXPECT_EQ(pt.h[2 * HashinLaw::matrix_tension + 1], d_mt);
}

TEST(Hashin, MatrixTensionCrackClosesInCompression)
{
  check_closure<3>(data_2d(hashin_failure(0)));
  check_closure<6>(data_3d(hashin_failure(0)));
}

namespace
{
/// The T800 ply of examples/plate_impact (its strengths and fracture
/// energies), 0 degrees.
element::SectionFailure t800_hashin()
{
  const auto mat = test::t800();
  element::SectionFailure f;
  f.enabled = true;
  f.law = "hashin";
  f.strengths.Xt = 2772, f.strengths.Xc = 3100, f.strengths.Yt = 79.3, f.strengths.Yc = 231,
  f.strengths.S12 = 132.8;
  f.angle_deg = 0;
  f.Qm = material::plane_stress_stiffness(mat);
  f.Cm = material::stiffness_3d(mat);
  f.E1 = mat.E1, f.E2 = mat.E2, f.G12 = mat.G12;
  f.Gf_fibre = 90, f.Gf_matrix = 4;
  return f;
}

/// The energy account of one point along a piecewise-linear strain path.
struct PathEnergy
{
  double work = 0;       ///< sum of sigma_mid . d eps (the solver's trapezoidal work)
  double stored = 0;     ///< the law's elastic energy at the end (0 if failed)
  double booked = 0;     ///< the law's dissipation, summed over the steps
  double min_step = 0;   ///< the smallest dissipation of one step
  double damage[4] = {}; ///< d_ft, d_fc, d_mt, d_mc at the end
  bool failed = false;
  double error() const { return (work - stored - booked) / work; }
};

/// Drives a point through the corners (material axes), nsub steps per leg.
template <int N>
PathEnergy along(const HashinLaw::Data<N>& d, const double lc[2],
                 const std::vector<std::array<double, N>>& corners, int nsub)
{
  Point<N> pt;
  PathEnergy r;
  std::array<double, N> e_prev = corners[0], s_prev{};
  for (std::size_t k = 1; k < corners.size(); ++k)
    for (int i = 1; i <= nsub; ++i)
    {
      std::array<double, N> e{}, s{};
      for (int c = 0; c < N; ++c)
        e[c] = corners[k - 1][c] + (corners[k][c] - corners[k - 1][c]) * i / nsub;
      const auto u = pt.step(d, lc, e.data(), s.data());
      r.booked += u.dissipation;
      r.min_step = std::min(r.min_step, u.dissipation);
      r.stored = pt.failed ? 0 : u.energy;
      for (int c = 0; c < N; ++c)
        r.work += 0.5 * (s_prev[c] + s[c]) * (e[c] - e_prev[c]);
      e_prev = e, s_prev = s;
    }
  for (int m = 0; m < 4; ++m)
    r.damage[m] = pt.h[2 * m + 1];
  r.failed = pt.failed;
  return r;
}

/// The N-component strain of the 3D components e (plane stress: 11, 22, 12).
template <int N> std::array<double, N> strain(std::array<double, 6> e)
{
  if constexpr (N == 3)
    return {e[0], e[1], e[3]};
  else
    return e;
}

/// The two paths: (matrix) e22 to 1.6 times the matrix tension onset
/// strain and back into compression with a strain held (3D: e33, plane
/// stress: e11 = -0.004: the path ends on the compression side of the
/// matrix), then all to zero; (fibre) e11 to 1.3 times the fibre tension
/// onset and on to 1.3 times the compression onset (both fibre modes
/// damage), the transverse strains following, then all to zero.
template <int N> std::vector<std::array<double, N>> damage_path(bool fibre)
{
  const double ey = 79.3 / 10700, ext = 2772 / 152400.0, exc = 3100 / 152400.0;
  std::array<double, 6> z{}, a{}, b{}, c{};
  if (fibre)
  {
    // The transverse strains: the Poisson contraction of a uniaxial s11
    // plus 0.3 of the matrix onset strain in e22 (the matrix stays intact).
    auto at = [&](double e11)
    {
      std::array<double, 6> e{};
      e[0] = e11;
      for (int j = 1; j < (N == 3 ? 2 : 3); ++j)
        e[j] = -0.35 * e11 + (j == 1 ? 0.3 * ey : 0.0);
      return e;
    };
    a = at(0), b = at(1.3 * ext), c = at(-1.3 * exc);
  }
  else
  {
    const int held = N == 3 ? 0 : 2;
    a[held] = b[held] = c[held] = -0.004;
    b[1] = 1.6 * ey, c[1] = -1.0 * ey;
  }
  return {strain<N>(z), strain<N>(a), strain<N>(b), strain<N>(c), strain<N>(a), strain<N>(z)};
}

template <int N> HashinLaw::Data<N> t800_data()
{
  if constexpr (N == 3)
    return data_2d(t800_hashin());
  else
    return data_3d(t800_hashin());
}

// Energy consistency: on a fixed damage the unilateral stress (each normal
// compliance switched on the sign of its own stress component) derives
// from a C1 convex complementary energy, so the work done on a point along
// any strain path is its stored energy plus the dissipation the law books
// (the energy its stiffness loss releases, trapezoidal in the strain):
// nothing is created when a damaged point changes from tension to
// compression. The paths of damage_path, 1000 steps per leg: measured
// |work - stored - booked| / work <= 2.05e-6 (matrix, 3D; limit 6e-6);
// the max rule of commit 5f09508 gave <= 3.5e-6; Abaqus' switch of E2
// and E3 together on the sign of s22 + s33 gave -0.232 on the 3D matrix
// path (23% of the work created). Every step's booking is >= 0.
template <int N> void check_energy_consistency()
{
  const auto d = t800_data<N>();
  const double lc[2] = {1.0, 1.0};
  for (const bool fibre : {false, true})
  {
    const auto r = along<N>(d, lc, damage_path<N>(fibre), 1000);
    std::printf("%dD %s path: work %.9g, stored %.3g, booked %.9g, error %.2e; d %.3f %.3f %.3f "
                "%.3f, failed %d\n",
                N == 3 ? 2 : 3, fibre ? "fibre" : "matrix", r.work, r.stored, r.booked, r.error(),
                r.damage[0], r.damage[1], r.damage[2], r.damage[3], int(r.failed));
    EXPECT_FALSE(r.failed);
    if (fibre)
    {
      EXPECT_GT(r.damage[HashinLaw::fibre_tension], 0.1);
      EXPECT_GT(r.damage[HashinLaw::fibre_compression], 0.1);
    }
    else
    {
      EXPECT_GT(r.damage[HashinLaw::matrix_tension], 0.3);
    }
    EXPECT_LT(std::abs(r.error()), 6e-6) << (fibre ? "fibre" : "matrix");
    EXPECT_GE(r.min_step, 0.0);
  }
}

// On a fixed damage the point is elastic: after the damage of a path,
// unloading to zero, on through the change of sign of the active mode and
// back stores and returns the work exactly (work = stored energy change
// at every step, to round-off: measured <= 1.73e-15 of the largest stored
// energy; limit 5e-15), books nothing and keeps its damage. The loop
// passes the switch of the stiffness at step ends (see below).
template <int N> void check_fixed_damage()
{
  const auto d = t800_data<N>();
  const double lc[2] = {1.0, 1.0};
  for (const bool fibre : {false, true})
  {
    auto path = damage_path<N>(fibre);
    const auto peak = path[2];
    path.resize(3);
    Point<N> pt;
    std::array<double, N> s{};
    for (std::size_t k = 1; k < path.size(); ++k)
      for (int i = 1; i <= 200; ++i)
      {
        std::array<double, N> e{};
        for (int c = 0; c < N; ++c)
          e[c] = path[k - 1][c] + (path[k][c] - path[k - 1][c]) * i / 200;
        pt.step(d, lc, e.data(), s.data());
      }
    ASSERT_GT(pt.damage(), 0.1);
    // From the peak to zero, to -0.5 of it (the other sign; no onset of
    // the other mode), back to zero and to 0.999 of the peak (the peak
    // itself is one rounding away from a damage increment). The loop is
    // radial, so every stress component changes sign at zero strain, a
    // step end: each step lies within one branch of the unilateral
    // stiffness, on which the trapezoidal work is exact. (A step across
    // the switch, sigma_i = 0 inside it, errs by the kink of the stiffness:
    // without the extra zero, measured 1.4e-6 to 7.0e-6 of the energy.)
    std::vector<std::array<double, N>> loop = {peak, {}, {}, {}, {}};
    for (int c = 0; c < N; ++c)
      loop[2][c] = -0.5 * peak[c], loop[4][c] = 0.999 * peak[c];
    double W = 0, psi0 = 0, scale = 0, worst = 0;
    std::array<double, N> e_prev = peak, s_prev = s;
    {
      std::array<double, N> t{};
      psi0 = pt.step(d, lc, peak.data(), t.data()).energy;
      s_prev = t;
    }
    const auto h0 = pt.h;
    for (std::size_t k = 1; k < loop.size(); ++k)
      for (int i = 1; i <= 200; ++i)
      {
        std::array<double, N> e{};
        for (int c = 0; c < N; ++c)
          e[c] = loop[k - 1][c] + (loop[k][c] - loop[k - 1][c]) * i / 200;
        const auto u = pt.step(d, lc, e.data(), s.data());
        ASSERT_FALSE(u.inelastic) << (fibre ? "fibre " : "matrix ") << k << " " << i;
        EXPECT_EQ(u.dissipation, 0.0);
        for (int c = 0; c < N; ++c)
          W += 0.5 * (s_prev[c] + s[c]) * (e[c] - e_prev[c]);
        e_prev = e, s_prev = s;
        scale = std::max(scale, std::abs(u.energy));
        worst = std::max(worst, std::abs(W - (u.energy - psi0)));
      }
    for (int m = 0; m < HashinLaw::modes_history; ++m)
      EXPECT_EQ(pt.h[m], h0[m]);
    std::printf("%dD %s: on the fixed damage %.3f, |work - stored change| <= %.2e of %.3g\n",
                N == 3 ? 2 : 3, fibre ? "fibre" : "matrix", pt.damage(), worst / scale, scale);
    EXPECT_LT(worst, 5e-15 * scale);
  }
}
} // namespace

TEST(Hashin, EnergyConsistentOnAnyPathPlaneStress)
{
  check_energy_consistency<3>();
}

TEST(Hashin, EnergyConsistentOnAnyPath3D)
{
  check_energy_consistency<6>();
}

TEST(Hashin, ElasticOnAFixedDamagePlaneStress)
{
  check_fixed_damage<3>();
}

TEST(Hashin, ElasticOnAFixedDamage3D)
{
  check_fixed_damage<6>();
}

// The law in the element sets: a 30 degree ply (2D triangles) and a
// 30 degree ply of tetrahedra (3D), stretched homogeneously across the
// fibres to failure: every element follows the point driven along the same
// material-axes strain; the dissipation is the volume times the point's;
// all fail together and carry no stress afterwards; the softening fraction
// is the point's damage.
TEST(Hashin, ElementSetsFollowThePoint)
{
  const double angle = 30, a = angle * M_PI / 180, c = std::cos(a), s = std::sin(a);
  // A global strain whose ply-axes part is eps_22 = k, the rest zero.
  auto global = [&](double k) {
    return std::array<double, 3>{s * s * k, c * c * k, -2 * c * s * k};
  };
  const auto f = hashin_failure(angle, 40, 2.0);
  const auto mat = test::t300();
  {
    const auto mesh = mesh::make_rectangle(1, 0.5, 4, 2);
    element::Section sec;
    sec.name = "ply";
    sec.Q = material::rotate(material::plane_stress_stiffness(mat), angle);
    sec.rho = mat.rho;
    sec.thickness = 1;
    sec.failure = f;
    element::Tri3PlaneStress el;
    std::vector<std::int32_t> sc(mesh.num_cells(), 0);
    el.build(mesh.x, mesh.cells, sc, std::vector<element::Section>{sec}, "test", false);
    ASSERT_STREQ(el.law_name(), "hashin");
    auto st = el.initial_state();
    ASSERT_EQ(st.nhistory, HashinLaw::PlaneStress::history);
    const auto d = data_2d(f);
    // One point per element: its own band widths.
    std::vector<Point<3>> pts(static_cast<std::size_t>(el.size()));
    double D = 0, R = 0, D_points = 0, lc_min = 1e300;
    for (std::int32_t e = 0; e < el.size(); ++e)
      lc_min = std::min(lc_min, el.band_width(e));
    const double e_end = 1.5 * 2 * 2.0 / (d.Yt * lc_min);
    std::vector<double> soft(el.size()), failed(el.size()), mode(el.size());
    for (int k = 1; k <= 200; ++k)
    {
      const auto g = global(e_end * k / 200);
      std::vector<double> u(mesh.x.size());
      for (std::int32_t n = 0; n < mesh.num_nodes(); ++n)
      {
        const double x = mesh.x[2 * n], y = mesh.x[2 * n + 1];
        u[2 * n] = g[0] * x + 0.5 * g[2] * y;
        u[2 * n + 1] = 0.5 * g[2] * x + g[1] * y;
      }
      std::vector<double> force(u.size(), 0.0);
      double energy = 0;
      el.add_internal_forces(st, u, force, true, std::span<double>(&energy, 1),
                             std::span<double>(&D, 1), std::span<double>(&R, 1));
      const double em[3] = {0, e_end * k / 200, 0};
      el.cell_failure(st, soft, failed, mode);
      for (std::int32_t e = 0; e < el.size(); ++e)
      {
        const double lc[2] = {el.band_width(e, material::FailureMode::fibre), el.band_width(e)};
        double sp[3];
        D_points += el.volume(e) * pts[e].step(d, lc, em, sp).dissipation;
        EXPECT_EQ(st.failed[e] != 0, pts[e].failed) << k;
        EXPECT_NEAR(soft[e], pts[e].failed ? 1.0 : pts[e].damage(), 1e-9) << k;
      }
    }
    for (const auto& pt : pts)
      EXPECT_TRUE(pt.failed);
    EXPECT_NEAR(D, D_points, 1e-9 * D);
    std::printf("2D: dissipated %.9g N mm, sum of volume x point %.9g, release %.3g\n", D, D_points,
                R);
    EXPECT_TRUE(st.message.empty());
  }
  {
    auto mesh = mesh::make_box(1, 1, 0.5, 2, 2, 1, mesh::CellType::tetrahedron4);
    element::Section sec;
    sec.name = "ply";
    sec.C = material::rotate_about_z(material::stiffness_3d(mat), angle);
    sec.rho = mat.rho;
    sec.thickness = 1;
    sec.failure = f;
    element::Solid3D el;
    std::vector<std::int32_t> sc(mesh.num_cells(), 0);
    el.build(mesh.x, mesh.cells, mesh.offsets(), mesh.types(), sc,
             std::vector<element::Section>{sec}, "test", false);
    ASSERT_STREQ(el.law_name(), "hashin");
    auto st = el.initial_state();
    material::PlyAxes3D ax;
    ax.enabled = true;
    for (int i = 0; i < 6; ++i)
      ax.T[7 * i] = 1;
    ax.Cm = f.Cm;
    const auto d = HashinLaw::Solid::make(f, ax);
    double D = 0, R = 0;
    std::vector<double> soft(el.size()), failed(el.size()), mode(el.size());
    const double lcm = el.band_width(0, material::FailureMode::matrix);
    const double e_end = 1.5 * 2 * 2.0 / (d.Yt * lcm);
    bool all_failed = false;
    for (int k = 1; k <= 200; ++k)
    {
      // Only eps_22 in ply axes: the 3D strain [xx, yy, zz, xy, yz, xz].
      const auto g = global(e_end * k / 200);
      std::vector<double> u(mesh.x.size());
      for (std::int32_t n = 0; n < mesh.num_nodes(); ++n)
      {
        const double x = mesh.x[3 * n], y = mesh.x[3 * n + 1];
        u[3 * n] = g[0] * x + 0.5 * g[2] * y;
        u[3 * n + 1] = 0.5 * g[2] * x + g[1] * y;
      }
      std::vector<double> force(u.size(), 0.0);
      double energy = 0;
      el.add_internal_forces(st, u, force, true, std::span<double>(&energy, 1),
                             std::span<double>(&D, 1), std::span<double>(&R, 1));
      el.cell_failure(st, soft, failed, mode);
      all_failed = std::all_of(failed.begin(), failed.end(), [](double v) { return v == 1; });
    }
    EXPECT_TRUE(all_failed);
    for (double m : mode)
      EXPECT_EQ(m, static_cast<double>(material::FailureMode::matrix));
    EXPECT_TRUE(st.message.empty());
    std::printf("3D: dissipated %.6g N mm\n", D);
    EXPECT_GT(D, 0);
  }
}

// A model with the law: through the solver, a 0 degree strip pulled across
// its fibres at a constant velocity until an element row fails and cracks
// (as PlyFailure.PulledStripDissipatesInTheAudit does with Hoffman), on
// two meshes (h = 0.25 and 0.125 mm): the energy dissipated per unit crack
// area is G_f on both (mesh objectivity): the failed band dissipates G_f
// times the crack area exactly, its neighbours soften a little before it
// localises: measured +2.7% and +4.0% (limit +12%, 3 x), the two within
// 1.35% of each other (limit 4%). The audit closes (largest energy error
// measured 2.1e-4 and 3.4e-4, limit 1e-3) and nothing is released
// abruptly (the law's dissipation holds the energy of a failing point).
TEST(Hashin, PulledStripIsMeshObjective)
{
  double per_area[2] = {0, 0};
  for (int level = 0; level < 2; ++level)
  {
    const int nx = 4 << level;
    auto m = test::pulled_strip(nx, 8 << level);
    m.sections[0].failure = hashin_failure(0, 40, 2.0);
    solver::ExplicitSolver s(m);
    test::EnergyAudit audit;
    const long failed = test::pull_until_failure(s, audit, 3e-4, 2000 << level);
    per_area[level] = s.energies().plastic / (1.0 * 1.0); // width 1 mm, thickness 1 mm
    std::printf("h = %.4g mm: dissipated %.6g N mm per mm^2 of crack (Gf 2), abrupt release "
                "%.3g, energy error max %.2e, cracks %ld, fragments %d\n",
                1.0 / nx, per_area[level], s.energies().abrupt_release, audit.max(),
                s.crack_stats().cracks, s.fragments());
    EXPECT_GT(failed, 0);
    EXPECT_GT(per_area[level] / 2.0, 1.0 - 1e-6);
    EXPECT_LT(per_area[level] / 2.0, 1.12);
    EXPECT_LT(audit.max(), 1e-3);
    EXPECT_LT(s.energies().abrupt_release, 1e-4);
    EXPECT_TRUE(s.material_failure().empty()) << s.material_failure();
  }
  EXPECT_NEAR(per_area[1] / per_area[0], 1.0, 0.04);
}

// The registry knows the law by its model-file name, and its validator
// refuses what it cannot take.
TEST(Hashin, Registered)
{
  const auto* law = element::find_law("hashin");
  ASSERT_NE(law, nullptr);
  auto f = hashin_failure(0);
  EXPECT_EQ(law->problem(f), "");
  f.strengths.Zt = 2 * f.strengths.Yt;
  EXPECT_NE(law->problem(f).find("transversely isotropic"), std::string::npos);
  f = hashin_failure(0);
  f.strengths.Yc = 0;
  EXPECT_NE(law->problem(f).find("strength Yc = 0 must be positive"), std::string::npos);
  EXPECT_NE(element::law_names().find("'hoffman' or 'hashin'"), std::string::npos);
  // One law per model: a Hoffman part beside a Hashin part is refused,
  // naming both.
  const auto mesh = mesh::make_rectangle(2, 1, 2, 1);
  const auto mat = test::t300();
  std::vector<element::Section> secs(2);
  for (int k = 0; k < 2; ++k)
  {
    secs[k].name = k == 0 ? "a" : "b";
    secs[k].Q = material::plane_stress_stiffness(mat);
    secs[k].rho = mat.rho;
    secs[k].thickness = 1;
    secs[k].failure = hashin_failure(0);
  }
  secs[0].failure.law = "hoffman";
  std::vector<std::int32_t> sc(mesh.num_cells(), 0);
  sc[0] = 1;
  element::Tri3PlaneStress el;
  try
  {
    el.build(mesh.x, mesh.cells, sc, secs, "m.msh", false);
    FAIL() << "no error";
  }
  catch (const InputError& e)
  {
    EXPECT_NE(std::string(e.what()).find("part 'b': failure model 'hashin', but part 'a' has "
                                         "'hoffman': the parts of a model share one"),
              std::string::npos)
        << e.what();
  }
}

// The 3D stress output follows the material state: a 30 degree ply of
// tetrahedra stretched across its fibres past onset (softening) gives, per
// cell, a stress whose energy 1/2 sigma . eps is the set's strain energy
// (the law's secant energy, checked independently of the output's rotation
// to material axes and back), below the elastic stress of the same strain;
// before onset the output is the elastic one, bit for bit; once every
// point has failed it is zero. (The output ignored the state before:
// failed cells showed the elastic stress of their total strain.)
TEST(Hashin, Solid3DStressOutputFollowsTheMaterialState)
{
  const double angle = 30, a = angle * M_PI / 180, c = std::cos(a), s = std::sin(a);
  const auto f = hashin_failure(angle, 40, 2.0);
  const auto mat = test::t300();
  auto mesh = mesh::make_box(1, 1, 0.5, 2, 2, 1, mesh::CellType::tetrahedron4);
  element::Section sec;
  sec.name = "ply";
  sec.C = material::rotate_about_z(material::stiffness_3d(mat), angle);
  sec.rho = mat.rho;
  sec.thickness = 1;
  sec.failure = f;
  element::Solid3D el;
  std::vector<std::int32_t> sc(mesh.num_cells(), 0);
  el.build(mesh.x, mesh.cells, mesh.offsets(), mesh.types(), sc, std::vector<element::Section>{sec},
           "test", false);
  auto st = el.initial_state();
  const auto nc = static_cast<std::size_t>(el.size());
  const double e22_onset = f.strengths.Yt / f.E2; // about: the point is not in uniaxial stress
  auto displacement = [&](double k)
  {
    // eps_22 = k in ply axes: global xx, yy, xy (tensor) = s^2 k, c^2 k, -c s k.
    std::vector<double> u(mesh.x.size());
    for (std::int32_t n = 0; n < mesh.num_nodes(); ++n)
    {
      const double x = mesh.x[3 * n], y = mesh.x[3 * n + 1];
      u[3 * n] = s * s * k * x - c * s * k * y;
      u[3 * n + 1] = -c * s * k * x + c * c * k * y;
    }
    return u;
  };
  std::vector<double> eps(6 * nc), sig(6 * nc), eps0(6 * nc), sig0(6 * nc);
  auto step_to = [&](double k)
  {
    const auto u = displacement(k);
    std::vector<double> force(u.size(), 0.0);
    double energy = 0, D = 0, R = 0;
    el.add_internal_forces(st, u, force, true, std::span<double>(&energy, 1),
                           std::span<double>(&D, 1), std::span<double>(&R, 1));
    el.strain_stress(st, u, eps, sig);
    el.strain_stress(u, eps0, sig0);
    return u;
  };
  auto output_energy = [&]
  {
    double w = 0;
    for (std::size_t k = 0; k < nc; ++k)
      for (int i = 0; i < 6; ++i)
        w += 0.5 * el.volume(static_cast<std::int32_t>(k)) * sig[6 * k + i] * eps[6 * k + i] *
             (i < 3 ? 1.0 : 2.0);
    return w;
  };
  // Before onset: the elastic stress.
  step_to(0.5 * e22_onset);
  for (std::size_t i = 0; i < sig.size(); ++i)
    ASSERT_EQ(sig[i], sig0[i]);
  // Softening: the output's energy is the set's, below the elastic one.
  double k = 0.5 * e22_onset;
  bool softening = false;
  for (int n = 0; n < 400 && !softening; ++n)
  {
    k += 0.01 * e22_onset;
    step_to(k);
    std::vector<double> soft(nc), failed(nc), mode(nc);
    el.cell_failure(st, soft, failed, mode);
    softening = *std::min_element(soft.begin(), soft.end()) > 0.3 &&
                *std::max_element(failed.begin(), failed.end()) == 0;
  }
  ASSERT_TRUE(softening);
  const auto u = displacement(k);
  const double w_set = el.strain_energy(st, u), w_out = output_energy();
  double w_elastic = 0;
  for (std::size_t c2 = 0; c2 < nc; ++c2)
    for (int i = 0; i < 6; ++i)
      w_elastic += 0.5 * el.volume(static_cast<std::int32_t>(c2)) * sig0[6 * c2 + i] *
                   eps0[6 * c2 + i] * (i < 3 ? 1.0 : 2.0);
  std::printf("softening at eps22 = %.3f x onset: energy of the output %.9g, of the set %.9g, "
              "elastic %.9g N mm\n",
              k / e22_onset, w_out, w_set, w_elastic);
  EXPECT_NEAR(w_out, w_set, 1e-9 * w_set);
  EXPECT_LT(w_out, 0.8 * w_elastic);
  // Failed: no stress.
  for (int n = 0; n < 4000; ++n)
  {
    k += 0.01 * e22_onset;
    step_to(k);
    if (std::all_of(st.failed.begin(), st.failed.end(), [](auto v) { return v == 1; }))
      break;
  }
  ASSERT_TRUE(std::all_of(st.failed.begin(), st.failed.end(), [](auto v) { return v == 1; }));
  for (std::size_t i = 0; i < sig.size(); ++i)
    EXPECT_EQ(sig[i], 0.0) << i;
  EXPECT_GT(*std::max_element(sig0.begin(), sig0.end()), 0.0);
}
