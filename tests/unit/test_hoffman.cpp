// The Hoffman criterion (paper eq 18) and its plane-stress return mapping
// with fracture-energy softening (eqs 19-21), against the closed forms of
// shared/reference/verification.md.
#include "material/hoffman.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "model_builder.h"

using namespace fdem;
using namespace fdem::material;

namespace
{
Strengths t300_strengths()
{
  Strengths s;
  s.Xt = 1730, s.Xc = 1380, s.Yt = 66.5, s.Yc = 26.8, s.S12 = 133.7;
  return s;
}
Strengths t800_strengths()
{
  Strengths s;
  s.Xt = 2772, s.Xc = 3100, s.Yt = 79.3, s.Yc = 231, s.S12 = 132.8;
  return s;
}

/// Compliance-times-stress: the strain of stress s under Q.
void strain_of(const Stiffness2D& Q, const double s[3], double e[3])
{
  // Solve Q e = s (Cramer).
  const double det = Q[0] * (Q[4] * Q[8] - Q[5] * Q[7]) - Q[1] * (Q[3] * Q[8] - Q[5] * Q[6]) +
                     Q[2] * (Q[3] * Q[7] - Q[4] * Q[6]);
  auto d = [&](int col)
  {
    Stiffness2D a = Q;
    for (int i = 0; i < 3; ++i)
      a[3 * i + col] = s[i];
    return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
           a[2] * (a[3] * a[7] - a[4] * a[6]);
  };
  for (int c = 0; c < 3; ++c)
    e[c] = d(c) / det;
}
} // namespace

// The plane-stress restriction of the 3D P, p equals the closed-form index
// of verification.md for a transversely isotropic ply (Z = Y).
TEST(Hoffman, PlaneStressIndexMatchesClosedForm)
{
  for (const auto& st : {t300_strengths(), t800_strengths()})
  {
    const auto h = hoffman_plane_stress(st);
    const auto h3 = hoffman_3d(st);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j)
        EXPECT_EQ(h3.P[6 * i + j], h3.P[6 * j + i]);
    unsigned seed = 7;
    auto rnd = [&seed]
    {
      seed = seed * 1664525u + 1013904223u;
      return static_cast<double>(seed >> 8) / (1 << 24) - 0.5;
    };
    for (int k = 0; k < 100; ++k)
    {
      const double s[3] = {2000 * rnd(), 200 * rnd(), 200 * rnd()};
      const double XX = st.Xt * st.Xc, YY = st.Yt * st.Yc;
      const double closed = s[0] * s[0] / XX + s[1] * s[1] / YY - s[0] * s[1] / XX +
                            s[2] * s[2] / (st.S12 * st.S12) + (1 / st.Xt - 1 / st.Xc) * s[0] +
                            (1 / st.Yt - 1 / st.Yc) * s[1] - 1;
      EXPECT_NEAR(hoffman_phi(h, s, 1.0), closed, 1e-12 * (1 + std::abs(closed)));
      const std::array<double, 6> s3 = {s[0], s[1], 0, s[2], 0, 0};
      EXPECT_NEAR(hoffman_index_3d(h3, s3), closed, 1e-12 * (1 + std::abs(closed)));
    }
  }
}

TEST(Hoffman, ConvexityAndStrengthChecks)
{
  EXPECT_EQ(hoffman_problem(t300_strengths()), "");
  EXPECT_EQ(hoffman_problem(t800_strengths()), "");
  auto s = t300_strengths();
  s.Zt = s.Zc = 5; // out-of-plane strengths far below the in-plane ones
  EXPECT_NE(hoffman_problem(s).find("not convex"), std::string::npos) << hoffman_problem(s);
  s = t300_strengths();
  s.Yc = 0;
  EXPECT_NE(hoffman_problem(s).find("strength Yc = 0 must be positive"), std::string::npos)
      << hoffman_problem(s);
  s = t300_strengths();
  s.S12 = -1;
  EXPECT_NE(hoffman_problem(s).find("S12"), std::string::npos);
}

// Uniaxial stress along 1 and 2 (both signs) and pure shear first yield at
// Xt, -Xc, Yt, -Yc and S12: found by bisection on the load factor of the
// elastic path, to 1e-10 relative (the criterion is exact; the tolerance
// is the bisection's), and the onset picks the expected failure mode.
TEST(Hoffman, FirstYieldAtTheStrengths)
{
  const auto st = t300_strengths();
  const auto h = hoffman_plane_stress(st);
  const auto Q = plane_stress_stiffness(test::t300());
  const Softening soft{st.Yt, 1.0};
  struct Case
  {
    double dir[3];
    double strength;
    FailureMode mode;
  };
  const Case cases[] = {{{1, 0, 0}, st.Xt, FailureMode::fibre},
                        {{-1, 0, 0}, st.Xc, FailureMode::fibre},
                        {{0, 1, 0}, st.Yt, FailureMode::matrix},
                        {{0, -1, 0}, st.Yc, FailureMode::matrix},
                        {{0, 0, 1}, st.S12, FailureMode::matrix}};
  for (const auto& c : cases)
  {
    double e1[3];
    strain_of(Q, c.dir, e1); // strain of a unit stress along dir
    double lo = 0, hi = 4000;
    for (int it = 0; it < 200; ++it)
    {
      const double mid = 0.5 * (lo + hi);
      const double eps[3] = {mid * e1[0], mid * e1[1], mid * e1[2]};
      PlasticState ps;
      double sig[3];
      ReturnSettings rs;
      rs.tolerance = 0;
      (hoffman_return(h, Q, soft, eps, ps, sig, rs).plastic ? hi : lo) = mid;
    }
    EXPECT_NEAR(hi / c.strength, 1.0, 1e-10) << c.dir[0] << c.dir[1] << c.dir[2];
    const double s[3] = {hi * c.dir[0], hi * c.dir[1], hi * c.dir[2]};
    EXPECT_EQ(failure_mode(h, s), c.mode);
  }
}

// Returns from random trial states 0.1% to 30% beyond the softened surface
// (an explicit step is far below that): the stress lies on the surface to
// 1e-10, is the elastic image of the elastic strain, kappa grows and the
// step dissipates.
TEST(Hoffman, ReturnLandsOnTheSurface)
{
  const auto st = t300_strengths();
  const auto h = hoffman_plane_stress(st);
  const auto Q = plane_stress_stiffness(test::t300());
  // The mode of the state sets the law, as in the element: matrix Yt with
  // Gf 2 N/mm, fibre Xt with Gf 40 N/mm, band width 0.5 mm (2.8 and 7.9
  // times below the snap-back limits of the modes; the matrix limit is
  // set by shear, 2 G12 Gf / S12^2: nearer to it, shear-dominated steps
  // snap back and have no return).
  const auto mat = test::t300();
  const double lc = 0.5;
  ASSERT_GT(max_band_width(mat, st, FailureMode::matrix, 2.0), 2.7 * lc);
  ASSERT_GT(max_band_width(mat, st, FailureMode::fibre, 40.0), 7.8 * lc);
  const auto matrix = softening_for(st.Yt, 2.0, lc), fibre = softening_for(st.Xt, 40.0, lc);
  unsigned seed = 3;
  auto rnd = [&seed]
  {
    seed = seed * 1664525u + 1013904223u;
    return static_cast<double>(seed >> 8) / (1 << 24);
  };
  for (const double max_over : {0.05, 0.3})
  {
    int plastic = 0, failed = 0, max_it = 0;
    for (int k = 0; k < 2000; ++k)
    {
      const double d[3] = {0.01 * (rnd() - 0.5), 0.01 * (rnd() - 0.5), 0.02 * (rnd() - 0.5)};
      double sd[3];
      for (int i = 0; i < 3; ++i)
        sd[i] = Q[3 * i] * d[0] + Q[3 * i + 1] * d[1] + Q[3 * i + 2] * d[2];
      const auto& soft = failure_mode(h, sd) == FailureMode::fibre ? fibre : matrix;
      const double kappa0 = 0.6 * soft.kappa_u * rnd();
      const double sb0 = 1 - kappa0 / soft.kappa_u;
      // Scale t0 of d that reaches the surface (bisection on the trial).
      double lo = 0, hi = 100;
      for (int it = 0; it < 200; ++it)
      {
        const double mid = 0.5 * (lo + hi);
        double sg[3];
        for (int i = 0; i < 3; ++i)
          sg[i] = mid * (Q[3 * i] * d[0] + Q[3 * i + 1] * d[1] + Q[3 * i + 2] * d[2]);
        (hoffman_phi(h, sg, sb0) > 0 ? hi : lo) = mid;
      }
      const double over = 1 + 0.001 + max_over * rnd();
      const double eps[3] = {over * hi * d[0], over * hi * d[1], over * hi * d[2]};
      PlasticState ps;
      ps.kappa = kappa0;
      double sig[3];
      const auto r = hoffman_return(h, Q, soft, eps, ps, sig);
      ASSERT_TRUE(r.converged) << k;
      ASSERT_TRUE(r.plastic) << k;
      max_it = std::max(max_it, r.iterations);
      if (r.failed)
      {
        ++failed;
        continue;
      }
      ++plastic;
      const double sb = 1 - ps.kappa / soft.kappa_u;
      EXPECT_LT(std::abs(hoffman_phi(h, sig, sb)), 1e-10);
      EXPECT_GT(ps.kappa, kappa0);
      for (int i = 0; i < 3; ++i)
      {
        const double se = Q[3 * i] * (eps[0] - ps.eps_p[0]) +
                          Q[3 * i + 1] * (eps[1] - ps.eps_p[1]) +
                          Q[3 * i + 2] * (eps[2] - ps.eps_p[2]);
        EXPECT_NEAR(sig[i], se, 1e-9 * (1 + std::abs(se)));
      }
      EXPECT_GT(r.dissipation, 0);
    }
    std::printf("overshoot up to %.0f%%: %d plastic returns, %d to failure, at most %d Newton "
                "iterations\n",
                100 * max_over, plastic, failed, max_it);
    // Up to 5% beyond the surface (already far more than an explicit step)
    // every return succeeds; beyond, some steps exhaust the softening.
    if (max_over < 0.1)
    {
      EXPECT_EQ(failed, 0);
    }
    EXPECT_GT(plastic, 1500);
  }
}

// Uniaxial tension along 2 to failure in many increments: the stress peaks
// at Yt, softens linearly, and the energy dissipated per unit volume is
// G_f / l_c exactly (the kappa law is integrated exactly).
TEST(Hoffman, SofteningDissipatesGfOverBandWidth)
{
  const auto st = t300_strengths();
  const auto h = hoffman_plane_stress(st);
  const auto Q = plane_stress_stiffness(test::t300());
  const double Gf = 0.25, lc = 0.5;
  const auto soft = softening_for(st.Yt, Gf, lc);
  ASSERT_LT(lc, max_band_width(test::t300().E2, Gf, st.Yt));
  double unit[3];
  const double dir[3] = {0, 1, 0};
  strain_of(Q, dir, unit);
  // Strain-driven uniaxial stress: eps = (e11, e22, 0) with s11 = 0 kept
  // by iterating e11 (a few fixed-point sweeps per increment).
  PlasticState ps;
  double D = 0, peak = 0, e11 = 0;
  bool failed = false;
  const int n = 20000;
  const double e_end = 3 * soft.kappa_u;
  for (int k = 1; k <= n && !failed; ++k)
  {
    const double e22 = e_end * k / n;
    double sig[3];
    PlasticState trial;
    material::ReturnResult r;
    for (int sweep = 0; sweep < 30; ++sweep)
    {
      trial = ps;
      const double eps[3] = {e11, e22, 0};
      r = hoffman_return(h, Q, soft, eps, trial, sig);
      ASSERT_TRUE(r.converged);
      // s11 = Q11 (e11 - ep11) + Q12 (e22 - ep22) = 0 by adjusting e11.
      e11 -= sig[0] / Q[0];
      if (std::abs(sig[0]) < 1e-10 * st.Yt)
        break;
    }
    ps = trial;
    D += r.dissipation;
    peak = std::max(peak, sig[1]);
    failed = r.failed;
  }
  std::printf("peak %.6f MPa (Yt %.1f), dissipated %.9f N/mm^2, Gf / lc %.9f\n", peak, st.Yt, D,
              Gf / lc);
  EXPECT_TRUE(failed);
  EXPECT_NEAR(peak / st.Yt, 1.0, 1e-3);
  EXPECT_NEAR(D / (Gf / lc), 1.0, 1e-9);
}

// The backward-Euler result converges at first order in the increment: a
// mixed strain path into softening, in N = 20 ... 320 increments, against
// N = 40960.
TEST(Hoffman, FirstOrderInTheLoadIncrement)
{
  const auto st = t300_strengths();
  const auto h = hoffman_plane_stress(st);
  const auto Q = plane_stress_stiffness(test::t300());
  const auto soft = softening_for(st.Yt, 2.0, 0.5);
  const double e_end[3] = {0.004, 0.012, 0.02};
  auto run = [&](int n)
  {
    PlasticState ps;
    double sig[3] = {0, 0, 0};
    for (int k = 1; k <= n; ++k)
    {
      const double eps[3] = {e_end[0] * k / n, e_end[1] * k / n, e_end[2] * k / n};
      const auto r = hoffman_return(h, Q, soft, eps, ps, sig);
      EXPECT_TRUE(r.converged);
      EXPECT_FALSE(r.failed);
    }
    return std::array<double, 4>{sig[0], sig[1], sig[2], ps.kappa};
  };
  const auto ref = run(40960);
  std::vector<double> err;
  for (int n = 20; n <= 320; n *= 2)
  {
    const auto a = run(n);
    err.push_back(std::hypot(a[1] - ref[1], a[2] - ref[2]) / std::hypot(ref[1], ref[2]));
    std::printf("N = %4d: stress error %.3e, kappa %.6e (ref %.6e)\n", n, err.back(), a[3], ref[3]);
  }
  for (std::size_t i = 1; i < err.size(); ++i)
  {
    const double rate = std::log2(err[i - 1] / err[i]);
    EXPECT_GT(rate, 0.8) << "step " << i;
    EXPECT_LT(rate, 1.3) << "step " << i;
  }
}

// ---------------------------------------------------------------------------
// The 3D criterion and return (hoffman_phi_3d, failure_mode_3d,
// hoffman_return_3d), against the plane-stress ones, the closed forms of
// uniaxial and shear softening and an independent compliance.

namespace
{

/// The 3D compliance from the engineering constants (independent of
/// stiffness_3d), Voigt [11, 22, 33, 12, 23, 13], engineering shear.
std::array<double, 36> compliance_3d(const material::ElasticMaterial& m)
{
  std::array<double, 36> S{};
  S[0] = 1 / m.E1, S[7] = 1 / m.E2, S[14] = 1 / m.E3;
  S[1] = S[6] = -m.nu12 / m.E1;
  S[2] = S[12] = -m.nu13 / m.E1;
  S[8] = S[13] = -m.nu23 / m.E2;
  S[21] = 1 / m.G12, S[28] = 1 / m.G23, S[35] = 1 / m.G13;
  return S;
}

void mul6(const std::array<double, 36>& A, const double v[6], double out[6])
{
  for (int i = 0; i < 6; ++i)
  {
    out[i] = 0;
    for (int j = 0; j < 6; ++j)
      out[i] += A[6 * i + j] * v[j];
  }
}

/// Phi from the strengths in the pair form of the header (independent of
/// the P, p of hoffman_3d), and its gradient.
struct ClosedForm3D
{
  double c12, c13, c23, S12, S23, S13, p[3];
  explicit ClosedForm3D(const Strengths& in)
  {
    const Strengths s = complete_strengths(in);
    const double x = 1 / (s.Xt * s.Xc), y = 1 / (s.Yt * s.Yc), z = 1 / (s.Zt * s.Zc);
    c12 = 0.5 * (x + y - z), c13 = 0.5 * (x + z - y), c23 = 0.5 * (y + z - x);
    S12 = s.S12, S23 = s.S23, S13 = s.S13;
    p[0] = 1 / s.Xt - 1 / s.Xc, p[1] = 1 / s.Yt - 1 / s.Yc, p[2] = 1 / s.Zt - 1 / s.Zc;
  }
  /// The terms of Phi (value, sum of their magnitudes for a tolerance).
  std::pair<double, double> phi(const double s[6], double sb) const
  {
    const double t[] = {c12 * (s[0] - s[1]) * (s[0] - s[1]),
                        c13 * (s[0] - s[2]) * (s[0] - s[2]),
                        c23 * (s[1] - s[2]) * (s[1] - s[2]),
                        s[3] * s[3] / (S12 * S12),
                        s[4] * s[4] / (S23 * S23),
                        s[5] * s[5] / (S13 * S13),
                        sb * p[0] * s[0],
                        sb * p[1] * s[1],
                        sb * p[2] * s[2],
                        -sb * sb};
    double v = 0, mag = 0;
    for (const double ti : t)
      v += ti, mag += std::abs(ti);
    return {v, mag};
  }
  void gradient(const double s[6], double sb, double g[6]) const
  {
    g[0] = 2 * c12 * (s[0] - s[1]) + 2 * c13 * (s[0] - s[2]) + sb * p[0];
    g[1] = -2 * c12 * (s[0] - s[1]) + 2 * c23 * (s[1] - s[2]) + sb * p[1];
    g[2] = -2 * c13 * (s[0] - s[2]) - 2 * c23 * (s[1] - s[2]) + sb * p[2];
    g[3] = 2 * s[3] / (S12 * S12);
    g[4] = 2 * s[4] / (S23 * S23);
    g[5] = 2 * s[5] / (S13 * S13);
  }
};

/// Gaussian elimination with partial pivoting, n <= 6 (A row-major n x n,
/// overwritten; b overwritten by the solution).
bool solve_small(int n, double* A, double* b)
{
  for (int k = 0; k < n; ++k)
  {
    int piv = k;
    for (int i = k + 1; i < n; ++i)
      if (std::abs(A[n * i + k]) > std::abs(A[n * piv + k]))
        piv = i;
    if (!(std::abs(A[n * piv + k]) > 0))
      return false;
    for (int j = 0; j < n; ++j)
      std::swap(A[n * k + j], A[n * piv + j]);
    std::swap(b[k], b[piv]);
    for (int i = k + 1; i < n; ++i)
    {
      const double f = A[n * i + k] / A[n * k + k];
      for (int j = k; j < n; ++j)
        A[n * i + j] -= f * A[n * k + j];
      b[i] -= f * b[k];
    }
  }
  for (int k = n - 1; k >= 0; --k)
  {
    for (int j = k + 1; j < n; ++j)
      b[k] -= A[n * k + j] * b[j];
    b[k] /= A[n * k + k];
  }
  return true;
}

/// One strain increment of a mixed 3D path: the strains of the components
/// `free` (an initial guess in eps on entry) are found so that their
/// stresses vanish, by Newton on them with a forward-difference Jacobian
/// of the return, every trial from the state st at the start of the step
/// (updated on exit). Returns the return of the converged strain; sets
/// ok = false if the iteration did not reach |s_free| <= tol.
ReturnResult drive_3d(const Hoffman3D& h, const Stiffness3D& C, const Softening& soft,
                      double eps[6], const std::vector<int>& free, PlasticState3D& st,
                      double sig[6], double tol, bool& ok)
{
  const PlasticState3D st0 = st;
  const int nf = static_cast<int>(free.size());
  ok = false;
  ReturnResult r;
  for (int it = 0; it < 60; ++it)
  {
    PlasticState3D t = st0;
    r = hoffman_return_3d(h, C, soft, eps, t, sig);
    if (!r.converged)
      return r;
    double res[6], m = 0;
    for (int a = 0; a < nf; ++a)
      res[a] = sig[free[a]], m = std::max(m, std::abs(res[a]));
    if (r.failed || m <= tol)
    {
      st = t;
      ok = true;
      return r;
    }
    double scale = 1e-4;
    for (int i = 0; i < 6; ++i)
      scale = std::max(scale, std::abs(eps[i] - st0.eps_p[i]));
    const double de = 1e-7 * scale;
    double J[36];
    for (int c = 0; c < nf; ++c)
    {
      eps[free[c]] += de;
      PlasticState3D tp = st0;
      double sp[6];
      hoffman_return_3d(h, C, soft, eps, tp, sp);
      eps[free[c]] -= de;
      for (int a = 0; a < nf; ++a)
        J[nf * a + c] = (sp[free[a]] - res[a]) / de;
    }
    double dx[6];
    for (int a = 0; a < nf; ++a)
      dx[a] = -res[a];
    if (!solve_small(nf, J, dx))
      return r;
    for (int a = 0; a < nf; ++a)
      eps[free[a]] += dx[a];
  }
  return r;
}

unsigned lcg(unsigned& seed)
{
  seed = seed * 1664525u + 1013904223u;
  return seed >> 8;
}
/// Uniform in [0, 1).
double uniform(unsigned& seed)
{
  return static_cast<double>(lcg(seed)) / (1 << 24);
}
} // namespace

// hoffman_phi_3d on plane stresses equals hoffman_phi, to 1e-14 relative to
// the size of the terms (both sum the same terms in the same order; the
// bound leaves room for a compiler contracting them differently); on 3D
// stresses it equals the pair form c_ij (s_i - s_j)^2 + ... computed from
// the strengths, to 1e-14 of the terms' magnitude (a few roundings of
// O(1e-16) each on ten terms, amplified by the cancellation inside the
// quadratic form: the P form sums terms of up to twice the pair form's).
// failure_mode_3d chooses as failure_mode on plane stresses.
TEST(Hoffman3D, PhiRestrictsToPlaneStressAndMatchesThePairForm)
{
  for (const auto& st : {t300_strengths(), t800_strengths()})
  {
    const auto h = hoffman_plane_stress(st);
    const auto h3 = hoffman_3d(st);
    const ClosedForm3D cf(st);
    unsigned seed = 11;
    auto rnd = [&seed] { return uniform(seed) - 0.5; };
    double err2 = 0, err3 = 0;
    int same_mode = 0, modes = 0;
    for (int k = 0; k < 10000; ++k)
    {
      const double sb = uniform(seed);
      const double s[3] = {4000 * rnd(), 400 * rnd(), 400 * rnd()};
      const double s6[6] = {s[0], s[1], 0, s[2], 0, 0};
      const double a = hoffman_phi(h, s, sb), b = hoffman_phi_3d(h3, s6, sb);
      const double mag = cf.phi(s6, sb).second;
      err2 = std::max(err2, std::abs(a - b) / mag);
      EXPECT_LE(std::abs(a - b), 1e-14 * mag) << k;
      if (hoffman_phi(h, s, 1.0) >= 0)
      {
        ++modes;
        same_mode += failure_mode(h, s) == failure_mode_3d(h3, s6);
      }
      const double t[6] = {4000 * rnd(), 400 * rnd(), 400 * rnd(),
                           400 * rnd(),  400 * rnd(), 400 * rnd()};
      const auto [closed, tmag] = cf.phi(t, sb);
      err3 = std::max(err3, std::abs(hoffman_phi_3d(h3, t, sb) - closed) / tmag);
      EXPECT_LE(std::abs(hoffman_phi_3d(h3, t, sb) - closed), 1e-14 * tmag) << k;
      const std::array<double, 6> ta = {t[0], t[1], t[2], t[3], t[4], t[5]};
      const auto [c1, m1] = cf.phi(t, 1.0);
      EXPECT_LE(std::abs(hoffman_index_3d(h3, ta) - c1), 1e-14 * m1) << k;
    }
    std::printf("Xt %.0f: plane-stress restriction max error %.2e, pair form %.2e (relative to "
                "the terms); %d/%d modes alike\n",
                st.Xt, err2, err3, same_mode, modes);
    EXPECT_EQ(same_mode, modes);
    EXPECT_GT(modes, 5000);
  }
}

namespace
{
/// A strain path along one component `dir` to failure in n increments,
/// the other stresses kept zero by drive_3d (normal ones free, shear ones
/// free too unless dir is a shear and they stay zero anyway). The uniaxial
/// or pure shear stress softens along the closed form: on the surface s =
/// X sbar(kappa) (X the strength of the direction); the kappa law gives
/// sbar ft dkappa = s deps_p, so kappa = (X / ft) eps_p and
///   s = X (1 - X eps_p / (ft kappa_u)),   slope ds/deps_p = -X^2 / (ft kappa_u)
/// (= -ft^2 lc / (2 Gf) = -E^p for X = ft), and with eps = s / E + eps_p
///   s(eps) = X (1 - X eps / (ft kappa_u)) / (1 - X^2 / (E ft kappa_u)).
/// Backward Euler reproduces it exactly at every increment (s and the kappa
/// law are both evaluated at the end of the step, and both are linear in
/// eps_p), so s and kappa are checked to the iteration tolerances, 1e-8 +
/// 1e-11 / sbar relative to X and kappa_u: the outer Newton leaves |s_free|
/// <= 1e-10 X, which the plastic flow carries into s and kappa at ~1e-9
/// (its transverse components are up to 17 times the axial one under fibre
/// tension with the T300 strengths); the return stops at |Phi| <= 1e-12,
/// absolute, while Phi scales as sbar^2 on the shrinking surface, which
/// allows a stress error of ~1e-12 X / sbar (the second term, significant
/// in the last 0.1% of the softening only).
struct PathResult
{
  double peak = 0, dissipation = 0, work = 0, max_curve_error = 0, max_kappa_error = 0;
  double max_scaled_error = 0; ///< max of the errors / (1e-8 + 1e-11 / sbar)
  bool failed = false;
};

PathResult soften_along(const Hoffman3D& h, const Stiffness3D& C, const Softening& soft, int dir,
                        double X, double E, int n)
{
  PathResult out;
  std::vector<int> free;
  for (int i = 0; i < 6; ++i)
    if (i != dir)
      free.push_back(i);
  PlasticState3D st;
  double eps[6] = {}, sig_prev = 0, eps_prev = 0;
  const double ku = soft.kappa_u, e_end = 1.2 * soft.ft * ku / X;
  for (int k = 1; k <= n && !out.failed; ++k)
  {
    eps[dir] = e_end * k / n;
    double sig[6];
    bool ok = false;
    const auto r = drive_3d(h, C, soft, eps, free, st, sig, 1e-10 * X, ok);
    EXPECT_TRUE(r.converged && ok) << "increment " << k;
    if (!r.converged || !ok)
      return out;
    const double s = sig[dir];
    out.peak = std::max(out.peak, s);
    out.dissipation += r.dissipation;
    out.work += 0.5 * (s + sig_prev) * (eps[dir] - eps_prev); // trapezoid
    sig_prev = s, eps_prev = eps[dir];
    out.failed = r.failed;
    if (r.plastic && !r.failed)
    {
      const double closed =
          X * (1 - X * eps[dir] / (soft.ft * ku)) / (1 - X * X / (E * soft.ft * ku));
      const double eps_p = eps[dir] - s / E, sb = 1 - st.kappa / ku;
      const double ec =
          std::max(std::abs(s - closed), std::abs(s - X * (1 - X * eps_p / (soft.ft * ku)))) / X;
      const double ek = std::abs(st.kappa - X / soft.ft * eps_p) / ku;
      out.max_curve_error = std::max(out.max_curve_error, ec);
      out.max_kappa_error = std::max(out.max_kappa_error, ek);
      out.max_scaled_error = std::max(out.max_scaled_error, std::max(ec, ek) / (1e-8 + 1e-11 / sb));
    }
  }
  return out;
}
} // namespace

// Uniaxial stress along 1 (fibre: ft = Xt, Gf = 40 N/mm) and along 3 (Zt
// = Yt defaulted; matrix: ft = Yt, Gf = 2 N/mm), band width 0.5 mm, for
// both materials, the transverse strains found so that the other five
// stresses vanish. The stress peaks at the strength, softens on the closed
// form with slope E^p = ft^2 lc / (2 Gf) in eps_p, kappa equals the plastic
// strain, and the energy is Gf / lc: summed from the returns (exact: the
// kappa law is integrated exactly) to 1e-9, and the test's own trapezoidal
// work of s deps to 1e-6 (the kinks at the peak and at failure make its
// error O(increment^2), ~1e-7 here).
TEST(Hoffman3D, UniaxialStressSoftensOnTheClosedForm)
{
  struct Case
  {
    material::ElasticMaterial m;
    Strengths s;
  };
  for (const auto& c : {Case{test::t300(), t300_strengths()}, Case{test::t800(), t800_strengths()}})
  {
    const auto h = hoffman_3d(c.s);
    const auto C = stiffness_3d(c.m);
    const double lc = 0.5;
    const auto fibre = softening_for(c.s.Xt, 40.0, lc), matrix = softening_for(c.s.Yt, 2.0, lc);
    ASSERT_LT(lc, max_band_width(c.m.E1, 40.0, c.s.Xt));
    ASSERT_LT(lc, max_band_width(c.m.E3, 2.0, c.s.Yt));
    for (const int dir : {0, 2})
    {
      const auto& soft = dir == 0 ? fibre : matrix;
      const double X = dir == 0 ? c.s.Xt : c.s.Yt, E = dir == 0 ? c.m.E1 : c.m.E3;
      const auto res = soften_along(h, C, soft, dir, X, E, 4000);
      const double Gf = dir == 0 ? 40.0 : 2.0;
      std::printf("%s along %d: peak %.6f (strength %.1f), curve error %.2e, kappa error %.2e, "
                  "dissipated %.10f, trapezoidal work %.10f, Gf / lc %.10f\n",
                  c.m.name.c_str(), dir + 1, res.peak, X, res.max_curve_error, res.max_kappa_error,
                  res.dissipation, res.work, Gf / lc);
      EXPECT_TRUE(res.failed);
      EXPECT_NEAR(res.peak / X, 1.0, 1e-3); // the peak is between increments
      EXPECT_LT(res.max_scaled_error, 1.0);
      EXPECT_NEAR(res.dissipation / (Gf / lc), 1.0, 1e-9);
      EXPECT_NEAR(res.work / (Gf / lc), 1.0, 1e-6);
    }
  }
}

// Pure shear 12 and 23, the normal strains (and the other shears) free so
// that only the one shear stress remains: first yield at S12 and at S23
// (S23 = S12 defaulted) to 1e-10 relative (bisection on the elastic path,
// the criterion exact), the matrix mode, then softening on the closed form
// to zero with Gf / lc dissipated (tolerances as for uniaxial stress). The
// band width 0.25 mm is below the shear snap-back limits 2 G Gf / S^2 (0.98
// mm for G23 of T300, 0.84 mm for T800).
TEST(Hoffman3D, PureShearYieldsAtTheShearStrengthsAndSoftens)
{
  struct Case
  {
    material::ElasticMaterial m;
    Strengths s;
  };
  for (const auto& c : {Case{test::t300(), t300_strengths()}, Case{test::t800(), t800_strengths()}})
  {
    const auto h = hoffman_3d(c.s);
    const auto C = stiffness_3d(c.m);
    const auto full = complete_strengths(c.s);
    const double Gf = 2.0, lc = 0.25;
    const auto soft = softening_for(c.s.Yt, Gf, lc);
    for (const int dir : {3, 4})
    {
      const double S = dir == 3 ? full.S12 : full.S23, G = dir == 3 ? c.m.G12 : c.m.G23;
      ASSERT_LT(lc, max_band_width(G, Gf, S));
      double lo = 0, hi = 4 * S / G;
      for (int it = 0; it < 200; ++it)
      {
        const double mid = 0.5 * (lo + hi);
        double eps[6] = {}, sig[6];
        eps[dir] = mid;
        PlasticState3D ps;
        ReturnSettings rs;
        rs.tolerance = 0;
        (hoffman_return_3d(h, C, soft, eps, ps, sig, rs).plastic ? hi : lo) = mid;
      }
      EXPECT_NEAR(hi * G / S, 1.0, 1e-10) << dir;
      double s6[6] = {};
      s6[dir] = S;
      EXPECT_EQ(failure_mode_3d(h, s6), FailureMode::matrix);
      const auto res = soften_along(h, C, soft, dir, S, G, 4000);
      std::printf("%s shear %s: first yield %.12f (S %.1f), peak %.6f, curve error %.2e, "
                  "kappa error %.2e, dissipated %.10f, trapezoidal work %.10f, Gf / lc %.10f\n",
                  c.m.name.c_str(), dir == 3 ? "12" : "23", hi * G, S, res.peak,
                  res.max_curve_error, res.max_kappa_error, res.dissipation, res.work, Gf / lc);
      EXPECT_TRUE(res.failed);
      EXPECT_NEAR(res.peak / S, 1.0, 1e-3);
      EXPECT_LT(res.max_scaled_error, 1.0);
      EXPECT_NEAR(res.dissipation / (Gf / lc), 1.0, 1e-9);
      EXPECT_NEAR(res.work / (Gf / lc), 1.0, 1e-6);
    }
  }
}

namespace
{
/// Random trial states for the 3D returns: a stress direction d with all
/// six components of both signs, each scaled by the strength of its
/// component (a share `hydro` of them within 5% of the hydrostatic axis),
/// the scale t0 where t0 d reaches the surface sbar_n (the positive root of
/// a t^2 + b t - sbar^2, a, b from the pair form: independent of P), and a
/// trial stress (1 + over) t0 d. Rays along which the surface is open (the
/// hydrostatic side where Phi is linear and negative) or met beyond 1e5 MPa
/// are skipped.
struct TrialGenerator
{
  ClosedForm3D cf;
  Strengths s;
  unsigned seed;
  double hydro;

  bool next(double sbar, double over, double trial[6], double surface[6])
  {
    const double scale[6] = {s.Xt, s.Yt, s.Zt, s.S12, s.S23, s.S13};
    double d[6];
    if (uniform(seed) < hydro)
    {
      const double sign = uniform(seed) < 0.5 ? -1 : 1;
      for (int i = 0; i < 6; ++i)
        d[i] = (i < 3 ? sign * s.Yt : 0) + 0.05 * s.Yt * (2 * uniform(seed) - 1);
    }
    else
      for (int i = 0; i < 6; ++i)
        d[i] = scale[i] * (2 * uniform(seed) - 1);
    const double a = cf.phi(d, 0).first;
    const double b = sbar * (cf.p[0] * d[0] + cf.p[1] * d[1] + cf.p[2] * d[2]);
    const double disc = b * b + 4 * a * sbar * sbar;
    if (!(b + std::sqrt(disc) > 0))
      return false;
    const double t0 = 2 * sbar * sbar / (b + std::sqrt(disc));
    double norm = 0;
    for (const double di : d)
      norm = std::max(norm, std::abs(di));
    if (!(t0 * norm < 1e5))
      return false;
    for (int i = 0; i < 6; ++i)
      surface[i] = t0 * d[i], trial[i] = (1 + over) * t0 * d[i];
    return true;
  }
};
} // namespace

// After a converged plastic return from random states 0.1% to 30% beyond
// the softened surface (kappa_n up to 0.6 kappa_u, fibre or matrix law by
// the mode), against quantities the test computes itself:
//  - Phi(sig, sbar(kappa)) = 0 to 1e-10 (the Newton stops at 1e-12 on
//    Phi; the pair form's own rounding is ~1e-15);
//  - closest point: delta eps_p = C^-1 (s_trial - sig), with C^-1 from the
//    engineering constants, to 1e-10 of the elastic strain (the Newton
//    stops at 1e-12 of it on this residual);
//  - associative flow: delta eps_p is parallel to the pair-form gradient
//    at (sig, sbar) to 1e-8 in the angle (the return sets it to lambda n
//    exactly: rounding only);
//  - the kappa law (kappa - kappa_n) sbar ft = sig : delta eps_p to 1e-10
//    of ft times the elastic strain (the scale of its residual, which the
//    Newton brings below 1e-12);
//  - the reported dissipation is ft int sbar dkappa over the step (what
//    the plane-stress return reports too) to 1e-12 of ft kappa (it is the
//    difference of two such values).
TEST(Hoffman3D, ReturnIsConsistentAndAssociative)
{
  struct Case
  {
    material::ElasticMaterial m;
    Strengths s;
  };
  for (const auto& c : {Case{test::t300(), t300_strengths()}, Case{test::t800(), t800_strengths()}})
  {
    const auto h = hoffman_3d(c.s);
    const auto C = stiffness_3d(c.m);
    const auto S = compliance_3d(c.m);
    const auto fibre = softening_for(c.s.Xt, 40.0, 0.5), matrix = softening_for(c.s.Yt, 2.0, 0.5);
    TrialGenerator gen{ClosedForm3D(c.s), complete_strengths(c.s), 5, 0.1};
    int plastic = 0, failed = 0, max_it = 0;
    double e_phi = 0, e_cp = 0, e_par = 0, e_kap = 0;
    for (int k = 0; k < 5000; ++k)
    {
      const double u = uniform(gen.seed), v = uniform(gen.seed);
      double trial[6], surf[6];
      if (!gen.next(1.0, 0, trial, surf))
        continue;
      const auto& soft = failure_mode_3d(h, surf) == FailureMode::fibre ? fibre : matrix;
      const double kappa0 = 0.6 * soft.kappa_u * u, sb0 = 1 - kappa0 / soft.kappa_u;
      for (double& x : trial)
        x *= sb0 * (1.001 + 0.3 * v); // the surface sbar is homothetic
      PlasticState3D st;
      st.kappa = kappa0;
      for (double& e : st.eps_p)
        e = 1e-3 * (2 * uniform(gen.seed) - 1);
      const PlasticState3D st0 = st;
      double ee[6], eps[6], sig[6];
      mul6(S, trial, ee);
      for (int i = 0; i < 6; ++i)
        eps[i] = st0.eps_p[i] + ee[i];
      const auto r = hoffman_return_3d(h, C, soft, eps, st, sig);
      ASSERT_TRUE(r.converged) << k;
      ASSERT_TRUE(r.plastic) << k;
      max_it = std::max(max_it, r.iterations);
      if (r.failed)
      {
        ++failed;
        continue;
      }
      ++plastic;
      const double sb = 1 - st.kappa / soft.kappa_u;
      e_phi = std::max(e_phi, std::abs(gen.cf.phi(sig, sb).first));
      double e_scale = 0, sig_e[6], dep[6], g[6], nd = 0, ng = 0, sdep = 0;
      mul6(S, sig, sig_e);
      gen.cf.gradient(sig, sb, g);
      for (int i = 0; i < 6; ++i)
      {
        e_scale = std::max(e_scale, std::abs(ee[i]));
        dep[i] = st.eps_p[i] - st0.eps_p[i];
        nd += dep[i] * dep[i], ng += g[i] * g[i], sdep += sig[i] * dep[i];
      }
      for (int i = 0; i < 6; ++i)
      {
        e_cp = std::max(e_cp, std::abs(dep[i] - (ee[i] - sig_e[i])) / e_scale);
        e_par = std::max(e_par, std::abs(dep[i] / std::sqrt(nd) - g[i] / std::sqrt(ng)));
      }
      const double dk = st.kappa - kappa0;
      e_kap = std::max(e_kap, std::abs(dk * sb * soft.ft - sdep) / (soft.ft * e_scale));
      const double exact =
          soft.ft * (dk - 0.5 * (st.kappa * st.kappa - kappa0 * kappa0) / soft.kappa_u);
      // (the return differences two values of size ft kappa: rounding of that)
      EXPECT_NEAR(r.dissipation, exact, 1e-12 * soft.ft * st.kappa) << k;
      EXPECT_GT(dk, 0);
    }
    std::printf("%s: %d plastic, %d to failure, at most %d iterations; |Phi| %.2e, closest point "
                "%.2e, direction %.2e, kappa law %.2e\n",
                c.m.name.c_str(), plastic, failed, max_it, e_phi, e_cp, e_par, e_kap);
    EXPECT_GT(plastic, 4000);
    EXPECT_LT(e_phi, 1e-10);
    EXPECT_LT(e_cp, 1e-10);
    EXPECT_LT(e_par, 1e-8);
    EXPECT_LT(e_kap, 1e-10);
  }
}

// Robustness: 10,000 random trial states per material and softening law,
// all six components of both signs and 20% near the hydrostatic axis, from
// just beyond the softened surface to 5 times beyond it (along the ray
// from the origin), kappa_n up to 0.6 kappa_u; the laws of the element
// (fibre Gf 40 N/mm, matrix 2 N/mm, lc 0.5 mm: far beyond the surface most
// steps exhaust them, a snap-back within the step) and 100 times more
// ductile ones (which few steps exhaust, so that the Newton iteration
// itself is exercised). Every return converges (converged = true,
// iterations <= max_iterations; iterations = max_iterations marks the
// scalar fallback) and either fails (exhausting the softening) or lands
// on the surface with sig = C (eps - eps_p) (1e-10 of |sig|: one product
// in the test). On the surface: |Phi| <= 1e-10 after the Newton iteration
// (it stops at 1e-12), 1e-9 after the fallback (which accepts 1e-9), or
// 1e-11 of the size of the terms of Phi where that is larger: on the open
// hydrostatic side the surface reaches ~1e4 MPa, where the terms are ~1e3
// and cancel, and the return's convergence test admits its rounding floor.
// Counts, the largest Newton iteration count of the returns that did not
// fail and the iteration histogram are printed.
TEST(Hoffman3D, RandomMultiaxialReturnsConverge)
{
  struct Case
  {
    material::ElasticMaterial m;
    Strengths s;
  };
  for (const auto& c : {Case{test::t300(), t300_strengths()}, Case{test::t800(), t800_strengths()}})
    for (const double ductility : {1.0, 100.0})
    {
      const auto h = hoffman_3d(c.s);
      const auto C = stiffness_3d(c.m);
      const auto S = compliance_3d(c.m);
      const auto fibre = softening_for(c.s.Xt, 40.0 * ductility, 0.5),
                 matrix = softening_for(c.s.Yt, 2.0 * ductility, 0.5);
      TrialGenerator gen{ClosedForm3D(c.s), complete_strengths(c.s), 17, 0.2};
      const ReturnSettings settings;
      int n = 0, skipped = 0, newton = 0, fallback = 0, failed = 0, max_newton = 0;
      std::vector<int> histogram(settings.max_iterations + 1, 0);
      double e_phi = 0;
      while (n < 10000)
      {
        const double u = uniform(gen.seed), v = uniform(gen.seed);
        double trial[6], surf[6];
        if (!gen.next(1.0, 0, trial, surf))
        {
          ++skipped;
          continue;
        }
        ++n;
        const auto& soft = failure_mode_3d(h, surf) == FailureMode::fibre ? fibre : matrix;
        const double kappa0 = 0.6 * soft.kappa_u * u, sb0 = 1 - kappa0 / soft.kappa_u;
        for (double& x : trial)
          x *= sb0 * (1.001 + 4 * v);
        PlasticState3D st;
        st.kappa = kappa0;
        double eps[6], sig[6];
        mul6(S, trial, eps);
        const auto r = hoffman_return_3d(h, C, soft, eps, st, sig, settings);
        ASSERT_TRUE(r.converged) << n;
        ASSERT_TRUE(r.plastic) << n;
        ASSERT_LE(r.iterations, settings.max_iterations);
        ++histogram[r.iterations];
        if (r.failed)
        {
          ++failed;
          continue;
        }
        const bool by_newton = r.iterations < settings.max_iterations;
        ++(by_newton ? newton : fallback);
        if (by_newton)
          max_newton = std::max(max_newton, r.iterations);
        const auto [phi, mag] = gen.cf.phi(sig, 1 - st.kappa / soft.kappa_u);
        const double tol = std::max(by_newton ? 1e-10 : 1e-9, 1e-11 * mag);
        e_phi = std::max(e_phi, std::abs(phi) / tol);
        EXPECT_LE(std::abs(phi), tol) << n;
        double se[6], el[6], smax = 0;
        for (int i = 0; i < 6; ++i)
          el[i] = eps[i] - st.eps_p[i], smax = std::max(smax, std::abs(sig[i]));
        mul6(C, el, se);
        for (int i = 0; i < 6; ++i)
          EXPECT_NEAR(sig[i], se[i], 1e-10 * smax) << n;
      }
      std::printf("%s, Gf x %g: %d states (%d rays skipped): %d on the surface by Newton (at "
                  "most %d iterations), %d by the fallback, %d failed; |Phi| / tolerance <= "
                  "%.2f; iterations:",
                  c.m.name.c_str(), ductility, n, skipped, newton, max_newton, fallback, failed,
                  e_phi);
      for (std::size_t i = 0; i < histogram.size(); ++i)
        if (histogram[i])
          std::printf(" %zu:%d", i, histogram[i]);
      std::printf("\n");
    }
}

// The 3D return constrained to plane stress (eps33, eps23, eps13 found in
// the test so that s33 = s23 = s13 = 0) and the plane-stress return on the
// same in-plane strain paths (into softening, one with compression): the
// two solve the same equations (the plane-stress Q is the Schur complement
// of C, the restricted criterion is the same), so s11, s22, s12, kappa and
// the in-plane plastic strains agree to 1e-8 relative (the outer iteration
// leaves |s_free| <= 1e-10 of the strength; the returns 1e-12).
TEST(Hoffman3D, PlaneStressConstrainedMatchesThePlaneStressReturn)
{
  struct Case
  {
    material::ElasticMaterial m;
    Strengths s;
  };
  for (const auto& c : {Case{test::t300(), t300_strengths()}, Case{test::t800(), t800_strengths()}})
  {
    const auto h2 = hoffman_plane_stress(c.s);
    const auto h3 = hoffman_3d(c.s);
    const auto Q = plane_stress_stiffness(c.m);
    const auto C = stiffness_3d(c.m);
    const auto soft = softening_for(c.s.Yt, 2.0, 0.5);
    const double paths[2][3] = {{0.004, 0.012, 0.02}, {-0.006, -0.03, 0.03}};
    for (const auto& e_end : paths)
    {
      PlasticState ps2;
      PlasticState3D ps3;
      double eps3[6] = {};
      double e_s = 0, e_k = 0, e_p = 0;
      int plastic = 0, failed_at = 0;
      const int n = 200;
      for (int k = 1; k <= n; ++k)
      {
        const double e2[3] = {e_end[0] * k / n, e_end[1] * k / n, e_end[2] * k / n};
        double s2[3], s3[6];
        const auto r2 = hoffman_return(h2, Q, soft, e2, ps2, s2);
        ASSERT_TRUE(r2.converged) << k;
        if (r2.failed)
        {
          // No plane-stress state below kappa_u: nor a 3D one with s33 = 0
          // to find (the 3D return does not fail at every eps33).
          failed_at = k;
          break;
        }
        eps3[0] = e2[0], eps3[1] = e2[1], eps3[3] = e2[2];
        bool ok = false;
        const auto r3 = drive_3d(h3, C, soft, eps3, {2, 4, 5}, ps3, s3, 1e-10 * c.s.Yt, ok);
        ASSERT_TRUE(r3.converged && ok) << k;
        ASSERT_EQ(r2.plastic, r3.plastic) << k;
        ASSERT_EQ(r2.failed, r3.failed) << k;
        plastic += r2.plastic;
        const double smax = std::max({std::abs(s2[0]), std::abs(s2[1]), std::abs(s2[2])});
        const double pmax = std::max(
            {std::abs(ps2.eps_p[0]), std::abs(ps2.eps_p[1]), std::abs(ps2.eps_p[2]), 1e-300});
        const int map[3] = {0, 1, 3};
        for (int i = 0; i < 3; ++i)
        {
          e_s = std::max(e_s, std::abs(s2[i] - s3[map[i]]) / smax);
          e_p = std::max(e_p, std::abs(ps2.eps_p[i] - ps3.eps_p[map[i]]) / pmax);
        }
        if (ps2.kappa > 0)
          e_k = std::max(e_k, std::abs(ps2.kappa - ps3.kappa) / ps2.kappa);
      }
      std::printf("%s path (%g, %g, %g): %d plastic increments, stress %.2e, kappa %.2e, "
                  "plastic strain %.2e (relative), kappa / kappa_u at the end %.6f%s\n",
                  c.m.name.c_str(), e_end[0], e_end[1], e_end[2], plastic, e_s, e_k, e_p,
                  ps3.kappa / soft.kappa_u, failed_at ? ", then plane-stress failure" : "");
      EXPECT_GT(plastic, 30);
      EXPECT_LT(e_s, 1e-8);
      EXPECT_LT(e_k, 1e-8);
      EXPECT_LT(e_p, 1e-8);
    }
  }
}

// A C or P outside the block structure gives converged = false on a
// plastic step (state untouched), an elastic step with such a C its exact
// stress; an exhausted point carries no stress and follows the strain; a
// step far past the strength with little fracture energy fails and
// dissipates the rest of Gf / lc at once.
TEST(Hoffman3D, StructureChecksAndExhaustion)
{
  const auto st = t300_strengths();
  const auto h = hoffman_3d(st);
  const auto C = stiffness_3d(test::t300());
  const auto soft = softening_for(st.Yt, 2.0, 0.5);
  const double big[6] = {0, 0.02, 0, 0, 0, 0}, small[6] = {1e-5, 1e-5, 0, 1e-5, 0, 0};
  for (const auto [i, j] :
       {std::array<int, 2>{0, 3}, std::array<int, 2>{3, 4}, std::array<int, 2>{2, 5}})
  {
    auto Cc = C;
    Cc[6 * i + j] = Cc[6 * j + i] = 100;
    PlasticState3D ps;
    ps.eps_p[1] = 1e-4;
    double sig[6];
    EXPECT_FALSE(hoffman_return_3d(h, Cc, soft, big, ps, sig).converged);
    EXPECT_EQ(ps.eps_p[1], 1e-4);
    EXPECT_EQ(ps.kappa, 0);
    PlasticState3D pe;
    const auto r = hoffman_return_3d(h, Cc, soft, small, pe, sig);
    EXPECT_TRUE(r.converged && !r.plastic);
    double se[6];
    mul6(Cc, small, se);
    for (int k = 0; k < 6; ++k)
      EXPECT_EQ(sig[k], se[k]);
    auto hc = h;
    hc.P[6 * i + j] = hc.P[6 * j + i] = 1e-6;
    PlasticState3D ph;
    EXPECT_FALSE(hoffman_return_3d(hc, C, soft, big, ph, sig).converged);
  }
  {
    PlasticState3D ps;
    ps.kappa = soft.kappa_u;
    double sig[6];
    const auto r = hoffman_return_3d(h, C, soft, big, ps, sig);
    EXPECT_TRUE(r.failed && r.converged && !r.plastic);
    for (int k = 0; k < 6; ++k)
    {
      EXPECT_EQ(sig[k], 0);
      EXPECT_EQ(ps.eps_p[k], big[k]);
    }
  }
  {
    // Transverse tension 100 times the strain at Yt with Gf / lc = 0.004:
    // no state on the surface below kappa_u.
    const auto brittle = softening_for(st.Yt, 0.001, 0.5);
    const double huge[6] = {0, 100 * st.Yt / 11400, 0, 0, 0, 0};
    PlasticState3D ps;
    ps.kappa = 0.25 * brittle.kappa_u;
    double sig[6];
    const auto r = hoffman_return_3d(h, C, brittle, huge, ps, sig);
    EXPECT_TRUE(r.failed && r.converged && r.plastic);
    EXPECT_EQ(ps.kappa, brittle.kappa_u);
    // Gf / lc - ft (k0 - k0^2 / (2 ku)) at k0 = ku / 4: 1 - 7/16 of it.
    EXPECT_NEAR(r.dissipation, 9.0 / 16 * 0.002, 1e-15);
    for (int k = 0; k < 6; ++k)
    {
      EXPECT_EQ(sig[k], 0);
      EXPECT_EQ(ps.eps_p[k], huge[k]);
    }
  }
}
