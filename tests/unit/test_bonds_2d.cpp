// Bonded interfaces in 2D (contact/bonded_interface.h): node-to-segment
// bonds between two stacked plies with non-matching meshes (5 x 2 squares
// below, 4 x 2 above), found at t = 0; conservation laws, stress transfer
// and the fracture energy dissipated to failure, as test_bonds_3d.cpp does
// for node-to-face bonds. No solver: the displacements are prescribed.
#include "contact/bonded_interface.h"
#include "mesh/bodies.h"
#include "mesh/mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "bond_stack.h"

using namespace fdem;

namespace
{
constexpr double lx = 2.0, hb = 0.5, ht = 0.6; // interface at y = hb
constexpr double thickness = 1.5, tolerance = 1e-3;

using Stack = test::BondStack;
using test::as4_peek;

/// Two plies stacked along y: 5 x 2 squares below, body 0, and 4 x 2
/// above, body 1, with their own nodes; every cell 1.5 mm thick.
Stack make_stack()
{
  auto m = mesh::make_rectangle(lx, hb, 5, 2);
  mesh::append(m, mesh::make_rectangle(lx, ht, 4, 2), 0, hb, "_b");
  return test::bond_stack(std::move(m), hb, thickness);
}

contact::InterfaceSpec spec(bool transition = false)
{
  return test::bond_spec(tolerance, transition);
}

/// u = the rigid motion x -> R(angle) x + c.
std::vector<double> rigid_motion(const Stack& s, double angle, const std::array<double, 2>& c)
{
  const double co = std::cos(angle), si = std::sin(angle);
  std::vector<double> u(s.m.x.size());
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
  {
    const double x = s.m.x[2 * n], y = s.m.x[2 * n + 1];
    u[2 * n] = co * x - si * y + c[0] - x;
    u[2 * n + 1] = si * x + co * y + c[1] - y;
  }
  return u;
}

std::vector<double> move_top(const Stack& s, const std::array<double, 2>& d)
{
  return test::move_top<2>(s, d);
}

std::array<double, 2> force_on(const Stack& s, const std::vector<double>& f, std::int32_t body)
{
  return test::force_on<2>(s, f, body);
}
} // namespace

// Every node of both interface edges is bonded, once, to a segment of the
// other body, and no other node (not the sides of the plies); the bond
// areas add up to the interface area (half of it from each side).
TEST(BondedInterfaces2D, FindsEveryNodeOfANonMatchingInterface)
{
  const auto s = make_stack();
  contact::BondedInterfaces b;
  const auto found = b.build(s.surface, s.node_body, s.x0(), {spec()});
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0], 6 + 5);
  EXPECT_EQ(b.dim(), 2);
  const auto nodes = b.bond_nodes();
  ASSERT_EQ(nodes.size(), 11u);
  ASSERT_EQ(b.bond_facets().size(), 2 * nodes.size());
  std::vector<int> times(s.num_nodes(), 0);
  double area[2] = {0, 0};
  for (std::size_t i = 0; i < nodes.size(); ++i)
  {
    const std::int32_t n = nodes[i];
    ++times[n];
    EXPECT_TRUE(s.on_interface(n)) << "node " << n;
    for (int j = 0; j < 2; ++j)
    {
      const std::int32_t t = b.bond_facets()[2 * i + j];
      EXPECT_NE(s.node_body[t], s.node_body[n]);
      EXPECT_TRUE(s.on_interface(t));
    }
    area[s.node_body[n]] += b.bond_area()[i];
  }
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
  {
    EXPECT_EQ(times[n], s.on_interface(n) ? 1 : 0) << "node " << n;
    EXPECT_EQ(b.bonded_nodes()[n], s.on_interface(n) ? 1 : 0) << "node " << n;
  }
  const double A = lx * thickness;
  EXPECT_NEAR(area[0], 0.5 * A, 1e-12 * A);
  EXPECT_NEAR(area[1], 0.5 * A, 1e-12 * A);
  std::printf("bonded area error: %.3e, %.3e relative\n", std::abs(2 * area[0] / A - 1),
              std::abs(2 * area[1] / A - 1));
  EXPECT_EQ(b.stats().bonds, 11);
  EXPECT_EQ(b.stats().intact, 11);
  EXPECT_EQ(b.stats().failed, 0);
  const std::vector<double> mass(s.num_nodes(), 1.0);
  const double amax = *std::max_element(b.bond_area().begin(), b.bond_area().end());
  EXPECT_DOUBLE_EQ(b.max_omega_squared(mass), 4 * as4_peek().penalty * amax);
}

// A rigid translation and a finite rigid rotation open no bond.
TEST(BondedInterfaces2D, RigidMotionsLoadNoBond)
{
  const auto s = make_stack();
  const auto law = as4_peek();
  const double f_ref = law.normal_strength * lx * thickness;
  for (const double angle : {0.0, 0.7, 2.5})
  {
    contact::BondedInterfaces b;
    b.build(s.surface, s.node_body, s.x0(), {spec()});
    const auto u = rigid_motion(s, angle, {0.3, -0.2});
    std::vector<double> f(s.m.x.size(), 0.0);
    double dissipated = 0;
    const double e = b.add_forces(s.x0(), u, f, dissipated);
    double fmax = 0;
    for (double v : f)
      fmax = std::max(fmax, std::abs(v));
    // Round-off of the gaps (measured 6.8e-14 of N A and 2.7e-27 N mm).
    EXPECT_LE(fmax, 2e-13 * f_ref) << "angle " << angle;
    EXPECT_LE(e, 1e-20 * law.GIc * lx * thickness) << "angle " << angle;
    EXPECT_EQ(dissipated, 0.0);
    EXPECT_EQ(b.stats().intact, 11);
    for (std::size_t i = 0; i < b.bond_nodes().size(); ++i)
    {
      EXPECT_LE(std::abs(b.normal_opening()[i]), 1e-12);
      EXPECT_LE(std::abs(b.shear_opening()[i]), 1e-12);
    }
    std::printf("angle %.1f: largest force %.3e of N A, energy %.3e N mm\n", angle, fmax / f_ref,
                e);
  }
}

// Random displacements, small on a cohesive interface and large on a
// transition interface: zero resultant and zero moment at the current
// positions.
TEST(BondedInterfaces2D, ConservesLinearAndAngularMomentum)
{
  const auto s = make_stack();
  std::mt19937 rng(12345);
  struct Case
  {
    const char* name;
    bool transition;
    double amplitude, angle;
  } cases[] = {{"cohesive, small", false, 4e-4, 0.0},
               {"cohesive, softening", false, 2e-3, 0.0},
               {"transition, large", true, 0.05, 0.0},
               {"transition, rotated", true, 0.05, 1.1}};
  for (const auto& c : cases)
  {
    contact::BondedInterfaces b;
    b.build(s.surface, s.node_body, s.x0(), {spec(c.transition)});
    auto u = rigid_motion(s, c.angle, {0.1, 0.2});
    std::uniform_real_distribution<double> dist(-c.amplitude, c.amplitude);
    for (double& v : u)
      v += dist(rng);
    std::vector<double> f(s.m.x.size(), 0.0);
    double dissipated = 0;
    b.add_forces(s.x0(), u, f, dissipated);
    double F[2] = {0, 0}, M = 0, fabs_sum = 0, mabs_sum = 0;
    for (std::int32_t n = 0; n < s.num_nodes(); ++n)
    {
      const double x = s.m.x[2 * n] + u[2 * n], y = s.m.x[2 * n + 1] + u[2 * n + 1];
      const double gx = f[2 * n], gy = f[2 * n + 1];
      F[0] += gx, F[1] += gy;
      M += x * gy - y * gx;
      fabs_sum += std::hypot(gx, gy);
      mabs_sum += std::hypot(x, y) * std::hypot(gx, gy);
    }
    ASSERT_GT(fabs_sum, 0) << c.name;
    const double ef = std::hypot(F[0], F[1]) / fabs_sum, em = std::abs(M) / mabs_sum;
    // Round-off (measured 6.2e-17 and 4.6e-17 at most).
    EXPECT_LE(ef, 5e-16) << c.name;
    EXPECT_LE(em, 5e-16) << c.name;
    std::printf("%s: |sum f| %.3e, |sum x x f| %.3e relative (softening %lld, failed %lld)\n",
                c.name, ef, em, static_cast<long long>(b.stats().softening),
                static_cast<long long>(b.stats().failed));
  }
}

// A uniform normal or shear opening of the top ply (below the onset): the
// traction K delta on every bond, K delta times the area on the interface;
// the shear opening is signed along the segment.
TEST(BondedInterfaces2D, TransfersAUniformStress)
{
  const auto s = make_stack();
  const auto law = as4_peek();
  const double A = lx * thickness;
  const double delta = 0.5 * std::min(law.normal_strength, law.shear_strength) / law.penalty;
  for (const std::array<double, 2> d : {std::array<double, 2>{0, delta}, {delta, 0}, {-delta, 0}})
  {
    contact::BondedInterfaces b;
    b.build(s.surface, s.node_body, s.x0(), {spec()});
    const auto u = move_top(s, d);
    std::vector<double> f(s.m.x.size(), 0.0);
    double dissipated = 0;
    const double e = b.add_forces(s.x0(), u, f, dissipated);
    for (std::size_t i = 0; i < b.bond_nodes().size(); ++i)
    {
      EXPECT_NEAR(b.normal_opening()[i], d[1], 1e-12 * delta) << "bond " << i;
      EXPECT_NEAR(std::abs(b.shear_opening()[i]), std::abs(d[0]), 1e-12 * delta) << "bond " << i;
    }
    const auto top = force_on(s, f, 1), bottom = force_on(s, f, 0);
    const double ref = law.penalty * delta * A;
    double err = 0;
    for (int i = 0; i < 2; ++i)
    {
      const double expect = -law.penalty * d[i] * A;
      err = std::max({err, std::abs(top[i] - expect), std::abs(bottom[i] + expect)});
    }
    EXPECT_LE(err, 4e-13 * ref); // measured 1.1e-13 at most
    EXPECT_NEAR(e, 0.5 * law.penalty * delta * delta * A, 1e-12 * 0.5 * ref * delta);
    EXPECT_EQ(dissipated, 0.0);
    std::printf("opening (%g, %g): force error %.3e relative\n", d[0], d[1], err / ref);
  }
}

// Quasi-static opening to failure in mode I and mode II: every bond fails
// and the interface dissipates G_c times its area to round-off.
TEST(BondedInterfaces2D, DissipatesTheFractureEnergyToFailure)
{
  const auto s = make_stack();
  const auto law = as4_peek();
  const double A = lx * thickness;
  for (const double beta : {0.0, 1e30, 1.0})
  {
    const auto m = contact::mixed_mode_openings(law, beta);
    const double phi = beta >= 1e29 ? 0.5 * std::numbers::pi : std::atan(beta);
    contact::BondedInterfaces b;
    b.build(s.surface, s.node_body, s.x0(), {spec()});
    const int steps = 200;
    const double to = 1.05 * m.final;
    double dissipated = 0, e = 0;
    for (int j = 1; j <= steps; ++j)
    {
      const double d = to * j / steps;
      const auto u = move_top(s, {d * std::sin(phi), d * std::cos(phi)});
      std::vector<double> f(s.m.x.size(), 0.0);
      e = b.add_forces(s.x0(), u, f, dissipated);
    }
    EXPECT_EQ(b.stats().failed, b.stats().bonds) << beta;
    // A failed bond has dissipated G_c in all (measured 9.5e-15 at most).
    EXPECT_NEAR(dissipated, m.Gc * A, 3e-14 * m.Gc * A) << beta;
    EXPECT_NEAR(b.dissipated()[0], m.Gc * A, 3e-14 * m.Gc * A) << beta;
    EXPECT_EQ(e, 0.0) << beta;
    for (std::int32_t n = 0; n < s.num_nodes(); ++n)
      EXPECT_EQ(b.bonded_nodes()[n], 0);
    std::printf("beta %g: Gc %.4f, dissipated error %.3e relative\n", beta, m.Gc,
                std::abs(dissipated / (m.Gc * A) - 1));
  }
}
