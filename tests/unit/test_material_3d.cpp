// Unit checks of the 3D orthotropic elasticity (stiffness, rotation about the
// laminate normal, largest wave speed) against facts derived independently in
// the tests: the compliance from the engineering constants, the Lame form,
// the plane-stress stiffness, tensor rotation of strain and a brute-force
// acoustic-tensor search with its own (Jacobi) eigenvalue solver.
#include "material/elastic_material.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

using namespace fdem;

namespace
{

using Mat6 = std::array<double, 36>;

/// T300/1034-C-like ply, MPa and t/mm^3 (G23 = E2 / (2 (1 + nu23))).
material::ElasticMaterial t300_3d()
{
  material::ElasticMaterial m;
  m.name = "T300/1034-C";
  m.orthotropic = true;
  m.E1 = 146.8e3;
  m.E2 = m.E3 = 11.4e3;
  m.G12 = m.G13 = 6.1e3;
  m.G23 = 3.8e3;
  m.nu12 = m.nu13 = 0.3;
  m.nu23 = 0.5;
  m.rho = 1.6e-9;
  return m;
}

material::ElasticMaterial isotropic_3d(double E, double nu, double rho)
{
  material::ElasticMaterial m;
  m.name = "iso";
  m.E1 = m.E2 = m.E3 = E;
  m.nu12 = m.nu13 = m.nu23 = nu;
  m.G12 = m.G13 = m.G23 = E / (2 * (1 + nu));
  m.rho = rho;
  return m;
}

/// Compliance [11, 22, 33, 12, 23, 13] written from the engineering
/// constants, with the symmetric reciprocal terms nu21 / E2 = nu12 / E1.
Mat6 compliance(const material::ElasticMaterial& m)
{
  Mat6 s{};
  s[0] = 1 / m.E1;
  s[7] = 1 / m.E2;
  s[14] = 1 / m.E3;
  s[1] = s[6] = -m.nu12 / m.E1;
  s[2] = s[12] = -m.nu13 / m.E1;
  s[8] = s[13] = -m.nu23 / m.E2;
  s[21] = 1 / m.G12;
  s[28] = 1 / m.G23;
  s[35] = 1 / m.G13;
  return s;
}

double max_abs(const std::vector<double>& a)
{
  double r = 0;
  for (double x : a)
    r = std::max(r, std::abs(x));
  return r;
}

double max_abs(const Mat6& a)
{
  return max_abs(std::vector<double>(a.begin(), a.end()));
}

/// Max |a - b| / max |b| over the entries.
double rel_diff(const Mat6& a, const Mat6& b)
{
  double d = 0;
  for (int i = 0; i < 36; ++i)
    d = std::max(d, std::abs(a[i] - b[i]));
  return d / max_abs(b);
}

/// Solves the n x n system A x = b (row-major) by Gaussian elimination with
/// partial pivoting.
std::vector<double> solve(std::vector<double> a, std::vector<double> b)
{
  const int n = static_cast<int>(b.size());
  for (int k = 0; k < n; ++k)
  {
    int p = k;
    for (int i = k + 1; i < n; ++i)
      if (std::abs(a[n * i + k]) > std::abs(a[n * p + k]))
        p = i;
    for (int j = 0; j < n; ++j)
      std::swap(a[n * k + j], a[n * p + j]);
    std::swap(b[k], b[p]);
    for (int i = k + 1; i < n; ++i)
    {
      const double f = a[n * i + k] / a[n * k + k];
      for (int j = k; j < n; ++j)
        a[n * i + j] -= f * a[n * k + j];
      b[i] -= f * b[k];
    }
  }
  std::vector<double> x(n);
  for (int i = n - 1; i >= 0; --i)
  {
    double s = b[i];
    for (int j = i + 1; j < n; ++j)
      s -= a[n * i + j] * x[j];
    x[i] = s / a[n * i + i];
  }
  return x;
}

/// Largest eigenvalue of a symmetric 3x3 (row-major) by cyclic Jacobi
/// rotations: independent of the closed form in the library.
double jacobi_max_eigenvalue(std::array<double, 9> a)
{
  for (int sweep = 0; sweep < 50; ++sweep)
  {
    const double off = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
    const double diag = a[0] * a[0] + a[4] * a[4] + a[8] * a[8];
    if (off <= 1e-32 * diag)
      break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q)
      {
        const double apq = a[3 * p + q];
        if (apq == 0)
          continue;
        const double theta = (a[3 * q + q] - a[3 * p + p]) / (2 * apq);
        const double t = (theta >= 0 ? 1 : -1) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        // A <- J^T A J with J the rotation in the (p, q) plane.
        for (int k = 0; k < 3; ++k)
        {
          const double akp = a[3 * k + p], akq = a[3 * k + q];
          a[3 * k + p] = c * akp - s * akq;
          a[3 * k + q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k)
        {
          const double apk = a[3 * p + k], aqk = a[3 * q + k];
          a[3 * p + k] = c * apk - s * aqk;
          a[3 * q + k] = s * apk + c * aqk;
        }
      }
  }
  return std::max({a[0], a[4], a[8]});
}

/// Acoustic tensor Gamma_ik = C_ijkl n_j n_l written from the 4th-order
/// tensor (Voigt index of the pair (i, j), shear entries taken as they are
/// since C_ijkl = C_IJ for the engineering-strain Voigt form).
std::array<double, 9> acoustic_tensor(const Mat6& c, const std::array<double, 3>& n)
{
  // Voigt order [xx, yy, zz, xy, yz, xz].
  const int voigt[3][3] = {{0, 3, 5}, {3, 1, 4}, {5, 4, 2}};
  std::array<double, 9> g{};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j)
        for (int l = 0; l < 3; ++l)
          g[3 * i + k] += c[6 * voigt[i][j] + voigt[k][l]] * n[j] * n[l];
  return g;
}

/// Brute force max of lambda_max(Gamma(n)) over a regular (theta, phi) grid
/// of the half sphere, with the Jacobi solver.
double brute_force_max_gamma(const Mat6& c, int n_theta, int n_phi)
{
  double best = 0;
  for (int i = 0; i <= n_theta; ++i)
  {
    const double theta = 0.5 * std::numbers::pi * i / n_theta;
    for (int j = 0; j < n_phi; ++j)
    {
      const double phi = 2 * std::numbers::pi * j / n_phi;
      const std::array<double, 3> n = {std::sin(theta) * std::cos(phi),
                                       std::sin(theta) * std::sin(phi), std::cos(theta)};
      best = std::max(best, jacobi_max_eigenvalue(acoustic_tensor(c, n)));
    }
  }
  return best;
}

void report(const char* what, double value)
{
  std::printf("  [measured] %s: %.3e\n", what, value);
}

} // namespace

TEST(Material3D, StiffnessTimesComplianceIsIdentity)
{
  // C S = I with S written independently from the engineering constants;
  // tolerance 1e-12 absolute on the (dimensionless) entries of C S.
  const auto m = t300_3d();
  ASSERT_EQ(material::positive_definiteness_problem(m), "");
  const auto c = material::stiffness_3d(m);
  const auto s = compliance(m);
  double err = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
    {
      double cs = 0;
      for (int k = 0; k < 6; ++k)
        cs += c[6 * i + k] * s[6 * k + j];
      err = std::max(err, std::abs(cs - (i == j ? 1.0 : 0.0)));
    }
  report("max |C S - I|", err);
  EXPECT_LT(err, 1e-12);
  // Symmetric, as a stiffness must be.
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      EXPECT_EQ(c[6 * i + j], c[6 * j + i]);
}

TEST(Material3D, UniaxialStressAlongFibreGivesPoissonContraction)
{
  // Solving C eps = sigma for sigma = (s, 0, 0, 0, 0, 0) gives
  // eps = (s / E1, -nu12 s / E1, -nu13 s / E1, 0, 0, 0) (definition of E1,
  // nu12, nu13). Tolerance: 1e-12 relative to s / E1.
  const auto m = t300_3d();
  const auto c = material::stiffness_3d(m);
  const double s = 100;
  const auto eps =
      solve(std::vector<double>(c.begin(), c.end()), std::vector<double>{s, 0, 0, 0, 0, 0});
  const std::array<double, 6> expected = {s / m.E1, -m.nu12 * s / m.E1, -m.nu13 * s / m.E1, 0, 0,
                                          0};
  double err = 0;
  for (int i = 0; i < 6; ++i)
    err = std::max(err, std::abs(eps[i] - expected[i]));
  err /= s / m.E1;
  report("uniaxial strain error / (s / E1)", err);
  EXPECT_LT(err, 1e-12);
}

TEST(Material3D, IsotropicIsLameFormRotationInvariantWithDilatationalSpeed)
{
  const double E = 210e3, nu = 0.3, rho = 7.85e-9;
  const auto c = material::stiffness_3d(isotropic_3d(E, nu, rho));
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu));
  const double mu = E / (2 * (1 + nu));
  Mat6 lame{};
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
      lame[6 * i + j] = lambda + (i == j ? 2 * mu : 0.0);
    lame[6 * (i + 3) + (i + 3)] = mu;
  }
  // C_ij = lambda delta_ij + 2 mu (normal), mu (shear): 1e-12 relative to max |C|.
  const double lame_err = rel_diff(c, lame);
  report("isotropic C vs Lame form (relative)", lame_err);
  EXPECT_LT(lame_err, 1e-12);

  // Rotation about z leaves an isotropic stiffness unchanged: 1e-12 relative.
  double rot_err = 0;
  for (double th : {17.0, 30.0, 45.0, 90.0, -60.0, 133.3})
    rot_err = std::max(rot_err, rel_diff(material::rotate_about_z(c, th), c));
  report("isotropic rotate_about_z change (relative)", rot_err);
  EXPECT_LT(rot_err, 1e-12);

  // The fastest plane wave is the dilatational one: sqrt((lambda + 2 mu) / rho), 1e-9 relative.
  const double expected = std::sqrt((lambda + 2 * mu) / rho);
  const double speed_err = std::abs(material::max_wave_speed_3d(c, rho) / expected - 1);
  report("isotropic max_wave_speed_3d (relative)", speed_err);
  EXPECT_LT(speed_err, 1e-9);
}

TEST(Material3D, RotationBy90SwapsAxes)
{
  // At 90 deg the fibre lies along y: global (xx, yy, zz, xy, yz, xz) are the
  // ply (22, 11, 33, 12, 13, 23), so C'_IJ = C_P(I)P(J). Tolerance 1e-12 of max |C|.
  const auto c = material::stiffness_3d(t300_3d());
  const auto r = material::rotate_about_z(c, 90);
  const int p[6] = {1, 0, 2, 3, 5, 4};
  Mat6 expected{};
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      expected[6 * i + j] = c[6 * p[i] + p[j]];
  const double err = rel_diff(r, expected);
  report("rotate 90 vs axis swap (relative)", err);
  EXPECT_LT(err, 1e-12);
}

TEST(Material3D, RotationThereAndBackIsIdentity)
{
  // rotate(rotate(C, 30), -30) = C: 1e-12 relative to max |C|.
  const auto c = material::stiffness_3d(t300_3d());
  const double err = rel_diff(material::rotate_about_z(material::rotate_about_z(c, 30), -30), c);
  report("rotate 30 then -30 (relative)", err);
  EXPECT_LT(err, 1e-12);
}

TEST(Material3D, PlaneStressCondensationMatchesRotated2D)
{
  // Q = C_pp - C_po C_oo^-1 C_op (p = xx, yy, xy; o = zz, yz, xz: sigma_o = 0)
  // of the rotated 3D stiffness equals the 2D rotate(plane_stress_stiffness):
  // 1e-10 relative to max |Q|.
  const auto m = t300_3d();
  const auto c3 = material::stiffness_3d(m);
  const auto q2 = material::plane_stress_stiffness(m);
  const int ip[3] = {0, 1, 3}, io[3] = {2, 4, 5};
  double worst = 0;
  for (double th : {0.0, 30.0, 45.0, 90.0, -60.0})
  {
    const auto c = material::rotate_about_z(c3, th);
    std::vector<double> coo(9);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        coo[3 * a + b] = c[6 * io[a] + io[b]];
    std::array<double, 9> q{};
    for (int j = 0; j < 3; ++j)
    {
      // x = C_oo^-1 C_op column j.
      std::vector<double> rhs(3);
      for (int a = 0; a < 3; ++a)
        rhs[a] = c[6 * io[a] + ip[j]];
      const auto x = solve(coo, rhs);
      for (int i = 0; i < 3; ++i)
      {
        double cx = 0;
        for (int a = 0; a < 3; ++a)
          cx += c[6 * ip[i] + io[a]] * x[a];
        q[3 * i + j] = c[6 * ip[i] + ip[j]] - cx;
      }
    }
    const auto expected = material::rotate(q2, th);
    double d = 0, scale = 0;
    for (int i = 0; i < 9; ++i)
    {
      d = std::max(d, std::abs(q[i] - expected[i]));
      scale = std::max(scale, std::abs(expected[i]));
    }
    worst = std::max(worst, d / scale);
    EXPECT_LT(d / scale, 1e-10) << "angle " << th;
  }
  report("plane-stress condensation vs 2D rotate (relative, worst angle)", worst);
}

TEST(Material3D, StrainEnergyIsInvariantUnderTensorRotation)
{
  // e^T C_global e = e'^T C e' with e' the ply-axes strain obtained by rotating
  // the 3x3 strain tensor, E' = R E R^T (R rows: ply axes (c, s, 0), (-s, c, 0),
  // (0, 0, 1)). Tolerance 1e-12 relative to the energy.
  const auto c = material::stiffness_3d(t300_3d());
  std::mt19937 gen(12345);
  std::uniform_real_distribution<double> u(-1, 1), angle(-180, 180);
  double worst = 0;
  for (int trial = 0; trial < 50; ++trial)
  {
    const double th = angle(gen);
    std::array<double, 6> e{}; // [exx, eyy, ezz, gxy, gyz, gxz]
    for (double& x : e)
      x = 1e-3 * u(gen);
    const auto cg = material::rotate_about_z(c, th);
    double w_global = 0;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j)
        w_global += e[i] * cg[6 * i + j] * e[j];

    const double t = th * std::numbers::pi / 180, co = std::cos(t), s = std::sin(t);
    const double R[3][3] = {{co, s, 0}, {-s, co, 0}, {0, 0, 1}};
    const double E[3][3] = {
        {e[0], e[3] / 2, e[5] / 2}, {e[3] / 2, e[1], e[4] / 2}, {e[5] / 2, e[4] / 2, e[2]}};
    double Ep[3][3] = {};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l)
            Ep[i][j] += R[i][k] * E[k][l] * R[j][l];
    const std::array<double, 6> ep = {Ep[0][0],     Ep[1][1],     Ep[2][2],
                                      2 * Ep[0][1], 2 * Ep[1][2], 2 * Ep[0][2]};
    double w_ply = 0;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j)
        w_ply += ep[i] * c[6 * i + j] * ep[j];
    const double rel = std::abs(w_global - w_ply) / std::abs(w_ply);
    worst = std::max(worst, rel);
    EXPECT_LT(rel, 1e-12) << "trial " << trial << " angle " << th;
  }
  report("strain energy global vs tensor-rotated (relative, worst of 50)", worst);
}

TEST(Material3D, OrthotropicMaxWaveSpeedIsAlongTheFibre)
{
  const auto m = t300_3d();
  const auto c = material::stiffness_3d(m);
  // Along the fibre Gamma = diag(C11, G12, G13): the longitudinal wave, C11.
  const double c11 = c[0];
  EXPECT_EQ(jacobi_max_eigenvalue(acoustic_tensor(c, {1, 0, 0})), c11);
  // C11 is the global maximum of lambda_max(Gamma(n)): a brute-force search of
  // a 0.25 deg grid of the half sphere (Jacobi eigenvalues) finds nothing above it.
  const double brute = brute_force_max_gamma(c, 360, 1440);
  report("brute force max Gamma / C11 - 1", brute / c11 - 1);
  EXPECT_LE(brute, c11 * (1 + 1e-12));
  // Hence the speed sqrt(C11 / rho), within 1e-6 relative, at 0 deg and, by
  // rotation invariance, at 30 deg (fastest direction (cos 30, sin 30, 0),
  // neither a coordinate axis nor a lattice point).
  const double expected = std::sqrt(c11 / m.rho);
  for (double th : {0.0, 30.0})
  {
    const double v = material::max_wave_speed_3d(material::rotate_about_z(c, th), m.rho);
    const double err = std::abs(v / expected - 1);
    std::printf("  [measured] T300 max_wave_speed_3d at %g deg vs sqrt(C11/rho) (relative): %.3e\n",
                th, err);
    EXPECT_LT(err, 1e-6) << "angle " << th;
  }
}

TEST(Material3D, CubicMaxWaveSpeedIsAlongTheBodyDiagonal)
{
  // Copper (GPa, Zener ratio 2 C44 / (C11 - C12) = 3.2 > 1): the fastest
  // wave is longitudinal along [111] with rho v^2 = (C11 + 2 C12 + 4 C44) / 3
  // (e.g. Auld, Acoustic Fields and Waves in Solids, vol. 1, ch. 7). The
  // maximum is off the axes and off the lattice, so this checks the local
  // refinement. Tolerance 1e-6 relative on the speed; the brute-force grid
  // (0.25 deg) must not beat the search.
  const double c11 = 168.4e3, c12 = 121.4e3, c44 = 75.4e3, rho = 8.96e-9;
  Mat6 c{};
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
      c[6 * i + j] = i == j ? c11 : c12;
    c[6 * (i + 3) + (i + 3)] = c44;
  }
  const double expected = std::sqrt((c11 + 2 * c12 + 4 * c44) / 3 / rho);
  const double brute = brute_force_max_gamma(c, 360, 1440);
  for (double th : {0.0, 30.0})
  {
    const double v = material::max_wave_speed_3d(material::rotate_about_z(c, th), rho);
    const double err = std::abs(v / expected - 1);
    std::printf("  [measured] cubic max_wave_speed_3d at %g deg vs [111] (relative): %.3e\n", th,
                err);
    EXPECT_LT(err, 1e-6) << "angle " << th;
    EXPECT_GE(v * v * rho, brute * (1 - 1e-12));
  }
}

TEST(Material3D, SixArgumentMaxEigenvalueMatchesJacobi)
{
  // Random symmetric 3x3 matrices: closed form vs Jacobi, 1e-12 relative to
  // the largest |entry|.
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-1, 1);
  double worst = 0;
  for (int trial = 0; trial < 200; ++trial)
  {
    const double a11 = u(gen), a12 = u(gen), a13 = u(gen), a22 = u(gen), a23 = u(gen), a33 = u(gen);
    const double closed = material::max_eigenvalue_sym3(a11, a12, a13, a22, a23, a33);
    const double jac = jacobi_max_eigenvalue({a11, a12, a13, a12, a22, a23, a13, a23, a33});
    const double scale = max_abs(std::vector<double>{a11, a12, a13, a22, a23, a33});
    worst = std::max(worst, std::abs(closed - jac) / scale);
  }
  report("max_eigenvalue_sym3 (6 args) vs Jacobi (relative, worst of 200)", worst);
  EXPECT_LT(worst, 1e-12);
}
