// Unit checks of the elastic material functions against hand-derived values.
#include "material/elastic_material.h"
#include "model/time_function.h"

#include <gtest/gtest.h>

#include <cmath>

#include "model_builder.h"

using namespace fdem;

TEST(Material, OrthotropicPlaneStressStiffness)
{
  const auto m = test::t300();
  const auto q = material::plane_stress_stiffness(m);
  const double nu21 = 0.3 * 11400 / 146800.0;
  const double den = 1 - 0.3 * nu21;
  EXPECT_NEAR(q[0], 146800 / den, 1e-9 * q[0]);
  EXPECT_NEAR(q[4], 11400 / den, 1e-9 * q[4]);
  EXPECT_NEAR(q[1], 0.3 * 11400 / den, 1e-9 * q[1]);
  EXPECT_EQ(q[1], q[3]);
  EXPECT_EQ(q[8], 6184);
}

TEST(Material, RotationBy90SwapsAxesAnd180IsIdentity)
{
  const auto q = material::plane_stress_stiffness(test::t300());
  const auto r90 = material::rotate(q, 90);
  EXPECT_NEAR(r90[0], q[4], 1e-9 * q[0]);
  EXPECT_NEAR(r90[4], q[0], 1e-9 * q[0]);
  EXPECT_NEAR(r90[8], q[8], 1e-9 * q[0]);
  EXPECT_NEAR(r90[2], 0, 1e-9 * q[0]);
  const auto r180 = material::rotate(q, 180);
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(r180[i], q[i], 1e-9 * q[0]);
}

TEST(Material, RotationAt45MatchesClassicalLaminationFormulas)
{
  // Qbar11 at 45 deg = (Q11 + Q22 + 2 Q12 + 4 Q66) / 4 (Jones, Mechanics of
  // Composite Materials, eq. 2.85 with m = n = 1/sqrt 2), Qbar16 = (Q11 - Q22) / 4.
  const auto q = material::plane_stress_stiffness(test::t300());
  const auto r = material::rotate(q, 45);
  EXPECT_NEAR(r[0], (q[0] + q[4] + 2 * q[1] + 4 * q[8]) / 4, 1e-9 * q[0]);
  EXPECT_NEAR(std::abs(r[2]), std::abs(q[0] - q[4]) / 4, 1e-9 * q[0]);
  EXPECT_NEAR(r[1], (q[0] + q[4] - 4 * q[8]) / 4 + q[1] / 2, 1e-9 * q[0]);
}

TEST(Material, IsotropicIsRotationInvariant)
{
  const auto q = material::plane_stress_stiffness(test::isotropic(210000, 0.3, 7.85e-9));
  const auto r = material::rotate(q, 33.3);
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(r[i], q[i], 1e-9 * q[0]);
}

TEST(Material, WaveSpeed)
{
  // Isotropic plane stress: c = sqrt(E / ((1 - nu^2) rho)).
  const auto iso = test::isotropic(210000, 0.3, 7.85e-9);
  const auto q = material::plane_stress_stiffness(iso);
  EXPECT_NEAR(material::max_wave_speed(q, iso.rho), std::sqrt(210000 / ((1 - 0.09) * 7.85e-9)),
              1e-8 * 5e6);
  // Orthotropic, any ply angle: the fastest wave runs along the fibres with
  // speed sqrt(Q11 / rho) (for T300, Q11 dominates every other direction).
  const auto t = test::t300();
  const auto qt = material::plane_stress_stiffness(t);
  for (double a : {0.0, 30.0, 90.0})
    EXPECT_NEAR(material::max_wave_speed(material::rotate(qt, a), t.rho), std::sqrt(qt[0] / t.rho),
                1e-6 * std::sqrt(qt[0] / t.rho));
}

TEST(Material, MaxEigenvalueSym3)
{
  const material::Stiffness2D a = {4, 1, 0.5, 1, 3, 0.25, 0.5, 0.25, 2};
  // Reference from the characteristic polynomial by bisection.
  auto det = [&](double l)
  {
    const double b0 = a[0] - l, b4 = a[4] - l, b8 = a[8] - l;
    return b0 * (b4 * b8 - a[5] * a[7]) - a[1] * (a[3] * b8 - a[5] * a[6]) +
           a[2] * (a[3] * a[7] - b4 * a[6]);
  };
  double lo = 4, hi = 10;
  for (int i = 0; i < 200; ++i)
  {
    const double m = 0.5 * (lo + hi);
    (det(m) > 0 ? lo : hi) = m; // det(A - l I) < 0 above the largest root, > 0 just below
  }
  EXPECT_NEAR(material::max_eigenvalue_sym3(a), 0.5 * (lo + hi), 1e-12);
  EXPECT_DOUBLE_EQ(material::max_eigenvalue_sym3({1, 0, 0, 0, 5, 0, 0, 0, 2}), 5);
}

TEST(Material, PositiveDefiniteness)
{
  auto m = test::t300();
  EXPECT_TRUE(material::positive_definiteness_problem(m).empty());
  m.nu12 = 4.0; // nu12^2 = 16 > E11/E22 = 12.9
  EXPECT_FALSE(material::positive_definiteness_problem(m).empty());
  m = test::t300();
  m.nu23 = 1.0;
  EXPECT_FALSE(material::positive_definiteness_problem(m).empty());
}

TEST(TimeFunction, PiecewiseLinearWithHeldEnds)
{
  model::TimeFunction f("pulse", {0, 1, 3}, {0, 2, 0});
  EXPECT_DOUBLE_EQ(f(-1), 0);
  EXPECT_DOUBLE_EQ(f(0.5), 1);
  EXPECT_DOUBLE_EQ(f(1), 2);
  EXPECT_DOUBLE_EQ(f(2), 1);
  EXPECT_DOUBLE_EQ(f(5), 0);
  EXPECT_DOUBLE_EQ(model::TimeFunction()(123.0), 1);
}
