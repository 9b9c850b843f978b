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
