// Bonded interfaces in 3D (contact/bonded_interface.h): node-to-face
// bonds between two stacked boxes with non-matching meshes (wedges below,
// hexahedra above), found at t = 0; conservation laws, stress transfer and
// the fracture energy dissipated to failure. No solver: the displacements
// are prescribed.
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
using mesh::CellType;

namespace
{
constexpr double lx = 2.0, ly = 1.5, hb = 0.5, ht = 0.6; // interface at z = hb
constexpr double tolerance = 1e-3;

using Stack = test::BondStack;
using test::as4_peek;

/// Two boxes stacked along z: 5 x 5 x 2 (as wedges) below, body 0, and
/// 4 x 4 x 2 hexahedra above, body 1, with their own nodes.
Stack make_stack()
{
  auto m = mesh::make_box(lx, ly, hb, 5, 5, 2, CellType::wedge6);
  mesh::append(m, mesh::make_box(lx, ly, ht, 4, 4, 2, CellType::hexahedron8), 0, 0, "_b", hb);
  return test::bond_stack(std::move(m), hb);
}

contact::InterfaceSpec spec(bool transition = false, std::vector<std::int32_t> cracked = {})
{
  return test::bond_spec(tolerance, transition, std::move(cracked));
}

/// u = the rigid motion x -> R x + c.
std::vector<double> rigid_motion(const Stack& s, const std::array<double, 3>& axis, double angle,
                                 const std::array<double, 3>& c)
{
  const double l = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  const double k[3] = {axis[0] / l, axis[1] / l, axis[2] / l};
  const double co = std::cos(angle), si = std::sin(angle);
  double R[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      R[i][j] = (i == j ? co : 0.0) + (1 - co) * k[i] * k[j];
  R[0][1] -= si * k[2], R[0][2] += si * k[1];
  R[1][0] += si * k[2], R[1][2] -= si * k[0];
  R[2][0] -= si * k[1], R[2][1] += si * k[0];
  std::vector<double> u(s.m.x.size());
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
    for (int i = 0; i < 3; ++i)
    {
      double y = c[i];
      for (int j = 0; j < 3; ++j)
        y += R[i][j] * s.m.x[3 * n + j];
      u[3 * n + i] = y - s.m.x[3 * n + i];
    }
  return u;
}

std::vector<double> move_top(const Stack& s, const std::array<double, 3>& d)
{
  return test::move_top<3>(s, d);
}

std::array<double, 3> force_on(const Stack& s, const std::vector<double>& f, std::int32_t body)
{
  return test::force_on<3>(s, f, body);
}

double total_area(const contact::BondedInterfaces& b)
{
  double a = 0;
  for (double v : b.bond_area())
    a += v;
  return a;
}
} // namespace

// Every node of both interface faces is bonded, once, to a triangle of the
// other body, and no other node; the bond areas add up to the interface
// area (half of it from each side).
TEST(BondedInterfaces3D, FindsEveryNodeOfANonMatchingInterface)
{
  const auto s = make_stack();
  contact::BondedInterfaces b;
  const auto found = b.build(s.surface, s.node_body, s.x0(), {spec()});
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0], 6 * 6 + 5 * 5);
  EXPECT_EQ(b.dim(), 3);
  EXPECT_EQ(b.num_interfaces(), 1u);
  EXPECT_EQ(b.name(0), "ply 0 / ply 1");
  EXPECT_EQ(b.initially_cracked(), std::vector<std::int64_t>{0});
  EXPECT_FALSE(b.empty());
  const auto nodes = b.bond_nodes();
  ASSERT_EQ(nodes.size(), 61u);
  std::vector<int> times(s.num_nodes(), 0);
  double area[2] = {0, 0};
  for (std::size_t i = 0; i < nodes.size(); ++i)
  {
    const std::int32_t n = nodes[i];
    ++times[n];
    EXPECT_TRUE(s.on_interface(n)) << "node " << n;
    for (int j = 0; j < 3; ++j)
    {
      const std::int32_t t = b.bond_facets()[3 * i + j];
      EXPECT_NE(s.node_body[t], s.node_body[n]);
      EXPECT_TRUE(s.on_interface(t));
    }
    EXPECT_EQ(b.bond_interface()[i], 0);
    area[s.node_body[n]] += b.bond_area()[i];
  }
  int count[2] = {0, 0};
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
  {
    EXPECT_EQ(times[n], s.on_interface(n) ? 1 : 0) << "node " << n;
    EXPECT_EQ(b.bonded_nodes()[n], s.on_interface(n) ? 1 : 0) << "node " << n;
    if (s.on_interface(n))
      ++count[s.node_body[n]];
  }
  EXPECT_EQ(count[0], 36);
  EXPECT_EQ(count[1], 25);
  const double A = lx * ly;
  EXPECT_NEAR(area[0], 0.5 * A, 1e-12 * A);
  EXPECT_NEAR(area[1], 0.5 * A, 1e-12 * A);
  EXPECT_NEAR(total_area(b), A, 1e-12 * A);
  std::printf("bonded area error: %.3e relative\n", std::abs(total_area(b) - A) / A);
  EXPECT_EQ(b.stats().bonds, 61);
  EXPECT_EQ(b.stats().failed, 0);
  // 4 K A / m with unit masses: the largest bond area.
  const std::vector<double> mass(s.num_nodes(), 1.0);
  const double amax = *std::max_element(b.bond_area().begin(), b.bond_area().end());
  EXPECT_DOUBLE_EQ(b.max_omega_squared(mass), 4 * as4_peek().penalty * amax);
  EXPECT_GT(b.memory_bytes(), 61u * (sizeof(double) * 4));
}

// A rigid translation and a finite rigid rotation of both bodies together
// open no bond: no force, no energy.
TEST(BondedInterfaces3D, RigidMotionsLoadNoBond)
{
  const auto s = make_stack();
  const auto law = as4_peek();
  const double f_ref = law.normal_strength * lx * ly; // the strength force of the interface
  const std::vector<std::vector<double>> motions = {
      rigid_motion(s, {0, 0, 1}, 0.0, {0.3, -0.2, 0.5}),
      rigid_motion(s, {1, 2, 3}, 0.7, {0.3, -0.2, 0.5}),
      rigid_motion(s, {-1, 0.5, 0.2}, 2.5, {0, 0, 0})};
  for (std::size_t k = 0; k < motions.size(); ++k)
  {
    contact::BondedInterfaces b;
    b.build(s.surface, s.node_body, s.x0(), {spec()});
    std::vector<double> f(s.m.x.size(), 0.0);
    double dissipated = 0;
    const double e = b.add_forces(s.x0(), motions[k], f, dissipated);
    double fmax = 0;
    for (double v : f)
      fmax = std::max(fmax, std::abs(v));
    EXPECT_LE(fmax, 1e-9 * f_ref) << "motion " << k;
    EXPECT_LE(e, 1e-9 * law.GIc * lx * ly) << "motion " << k;
    EXPECT_EQ(dissipated, 0.0);
    EXPECT_EQ(b.stats().intact, 61);
    for (std::size_t i = 0; i < b.bond_nodes().size(); ++i)
    {
      EXPECT_LE(std::abs(b.normal_opening()[i]), 1e-12);
      EXPECT_LE(b.shear_opening()[i], 1e-12);
      EXPECT_EQ(b.damage()[i], 0.0);
    }
    std::printf("motion %zu: largest force %.3e of N A, energy %.3e N mm\n", k, fmax / f_ref, e);
  }
}

// Random displacements (small ones on a cohesive interface, large ones that
// distort the triangles on a transition interface, and the latter after a
// finite rotation): the bond forces have zero resultant and zero moment
// about the origin at the current positions.
TEST(BondedInterfaces3D, ConservesLinearAndAngularMomentum)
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
    auto u = rigid_motion(s, {0.3, -1, 0.4}, c.angle, {0.1, 0.2, -0.3});
    std::uniform_real_distribution<double> dist(-c.amplitude, c.amplitude);
    for (double& v : u)
      v += dist(rng);
    std::vector<double> f(s.m.x.size(), 0.0);
    double dissipated = 0;
    b.add_forces(s.x0(), u, f, dissipated);
    double F[3] = {0, 0, 0}, M[3] = {0, 0, 0}, fabs_sum = 0, mabs_sum = 0;
    for (std::int32_t n = 0; n < s.num_nodes(); ++n)
    {
      double x[3], g[3];
      for (int i = 0; i < 3; ++i)
        x[i] = s.m.x[3 * n + i] + u[3 * n + i], g[i] = f[3 * n + i];
      const double gl = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
      const double xl = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
      for (int i = 0; i < 3; ++i)
        F[i] += g[i];
      M[0] += x[1] * g[2] - x[2] * g[1];
      M[1] += x[2] * g[0] - x[0] * g[2];
      M[2] += x[0] * g[1] - x[1] * g[0];
      fabs_sum += gl;
      mabs_sum += xl * gl;
    }
    ASSERT_GT(fabs_sum, 0) << c.name;
    const double ef = std::sqrt(F[0] * F[0] + F[1] * F[1] + F[2] * F[2]) / fabs_sum;
    const double em = std::sqrt(M[0] * M[0] + M[1] * M[1] + M[2] * M[2]) / mabs_sum;
    EXPECT_LE(ef, 1e-12) << c.name;
    EXPECT_LE(em, 1e-12) << c.name;
    std::printf("%s: |sum f| %.3e, |sum x x f| %.3e relative (softening %lld, failed %lld)\n",
                c.name, ef, em, static_cast<long long>(b.stats().softening),
                static_cast<long long>(b.stats().failed));
  }
}

// A uniform normal opening of the top body (below the onset) gives the
// traction K delta on every bond, and the interface carries K delta times
// its area; a uniform shear opening in an oblique in-plane direction the
// same along that direction.
TEST(BondedInterfaces3D, TransfersAUniformStress)
{
  const auto s = make_stack();
  const auto law = as4_peek();
  const double A = lx * ly;
  const double delta = 0.5 * std::min(law.normal_strength, law.shear_strength) / law.penalty;
  const double th = 0.6, c = std::cos(th), si = std::sin(th);
  struct Case
  {
    const char* name;
    std::array<double, 3> d;
    double dn, dt;
  } cases[] = {{"normal", {0, 0, delta}, delta, 0},
               {"shear", {delta * c, delta * si, 0}, 0, delta}};
  for (const auto& k : cases)
  {
    contact::BondedInterfaces b;
    b.build(s.surface, s.node_body, s.x0(), {spec()});
    const auto u = move_top(s, k.d);
    std::vector<double> f(s.m.x.size(), 0.0);
    double dissipated = 0;
    const double e = b.add_forces(s.x0(), u, f, dissipated);
    for (std::size_t i = 0; i < b.bond_nodes().size(); ++i)
    {
      EXPECT_NEAR(b.normal_opening()[i], k.dn, 1e-12 * delta) << k.name << " bond " << i;
      EXPECT_NEAR(b.shear_opening()[i], k.dt, 1e-12 * delta) << k.name << " bond " << i;
      EXPECT_EQ(b.damage()[i], 0.0);
    }
    const auto top = force_on(s, f, 1), bottom = force_on(s, f, 0);
    const double ref = law.penalty * delta * A;
    double err = 0;
    for (int i = 0; i < 3; ++i)
    {
      // The top body is pulled back by K delta A along its displacement.
      const double expect = -law.penalty * k.d[i] * A;
      err = std::max({err, std::abs(top[i] - expect), std::abs(bottom[i] + expect)});
    }
    EXPECT_LE(err, 1e-12 * ref) << k.name;
    EXPECT_NEAR(e, 0.5 * law.penalty * delta * delta * A, 1e-12 * 0.5 * ref * delta) << k.name;
    EXPECT_EQ(dissipated, 0.0);
    std::printf("%s: force error %.3e relative, energy error %.3e relative\n", k.name, err / ref,
                std::abs(e / (0.5 * ref * delta) - 1));
  }
}

// Quasi-static opening to failure at a fixed mixity (mode I, mode II, and
// beta = 1 and 0.5): every bond fails and the interface dissipates G_c of
// that mixity times its area to round-off (a failed bond has dissipated
// G_c in all: measured 6e-15 to 3.8e-14, limit 1e-12); nothing is left
// bonded. The work of the load path, trapezoidal in 200 steps, is G_c A
// within 7e-4 (measured 1.7e-4 to 2.4e-4: the kink at the onset).
TEST(BondedInterfaces3D, DissipatesTheFractureEnergyToFailure)
{
  const auto s = make_stack();
  const auto law = as4_peek();
  const double A = lx * ly;
  const double th = 0.6;
  struct Case
  {
    const char* name;
    double beta; // shear / normal opening; 1e30: pure shear
  } cases[] = {
      {"mode I", 0.0}, {"mode II", 1e30}, {"mixed, beta = 1", 1.0}, {"mixed, beta = 0.5", 0.5}};
  for (const auto& k : cases)
  {
    const auto m = contact::mixed_mode_openings(law, k.beta);
    const double phi = k.beta >= 1e29 ? 0.5 * std::numbers::pi : std::atan(k.beta);
    const std::array<double, 3> dir = {std::sin(phi) * std::cos(th), std::sin(phi) * std::sin(th),
                                       std::cos(phi)};
    contact::BondedInterfaces b;
    b.build(s.surface, s.node_body, s.x0(), {spec()});
    const int steps = 200;
    const double to = 1.05 * m.final;
    double dissipated = 0, work = 0, e = 0, fprev = 0;
    for (int j = 1; j <= steps; ++j)
    {
      const double d = to * j / steps;
      const auto u = move_top(s, {d * dir[0], d * dir[1], d * dir[2]});
      std::vector<double> f(s.m.x.size(), 0.0);
      e = b.add_forces(s.x0(), u, f, dissipated);
      const auto top = force_on(s, f, 1);
      const double fd = -(top[0] * dir[0] + top[1] * dir[1] + top[2] * dir[2]);
      work += 0.5 * (fprev + fd) * (to / steps);
      fprev = fd;
    }
    EXPECT_EQ(b.stats().failed, b.stats().bonds) << k.name;
    EXPECT_NEAR(dissipated, m.Gc * A, 1e-12 * m.Gc * A) << k.name;
    EXPECT_NEAR(b.dissipated()[0], m.Gc * A, 1e-12 * m.Gc * A) << k.name;
    EXPECT_EQ(e, 0.0) << k.name;
    for (std::int32_t n = 0; n < s.num_nodes(); ++n)
      EXPECT_EQ(b.bonded_nodes()[n], 0);
    for (double v : b.damage())
      EXPECT_EQ(v, 1.0);
    // The work of the (trapezoidal) load path: the kink at the onset costs
    // a little with 200 steps.
    EXPECT_NEAR(work, m.Gc * A, 7e-4 * m.Gc * A) << k.name;
    std::printf("%s: Gc %.4f, dissipated error %.3e relative, path work error %.3e relative\n",
                k.name, m.Gc, std::abs(dissipated / (m.Gc * A) - 1),
                std::abs(work / (m.Gc * A) - 1));
  }
}

// The nodes of an initial crack start failed and carry nothing: with half
// the interface cracked, only the other half transfers the stress; with all
// of it cracked, no force at all.
TEST(BondedInterfaces3D, InitialCrackCarriesNothing)
{
  const auto s = make_stack();
  const auto law = as4_peek();
  const double delta = 0.5 * law.normal_strength / law.penalty;
  for (const double x_crack : {0.5 * lx + 1e-9, 2 * lx})
  {
    std::vector<std::int32_t> cracked;
    for (std::int32_t n = 0; n < s.num_nodes(); ++n)
      if (s.on_interface(n) && s.m.x[3 * n] < x_crack)
        cracked.push_back(n);
    contact::BondedInterfaces b;
    b.build(s.surface, s.node_body, s.x0(), {spec(false, cracked)});
    EXPECT_EQ(b.initially_cracked()[0], static_cast<std::int64_t>(cracked.size()));
    double intact_area = 0;
    for (std::size_t i = 0; i < b.bond_nodes().size(); ++i)
    {
      const std::int32_t n = b.bond_nodes()[i];
      const bool is_cracked = std::binary_search(cracked.begin(), cracked.end(), n);
      EXPECT_EQ(b.damage()[i], is_cracked ? 1.0 : 0.0);
      EXPECT_EQ(b.bonded_nodes()[n], is_cracked ? 0 : 1);
      if (!is_cracked)
        intact_area += b.bond_area()[i];
    }
    const auto u = move_top(s, {0, 0, delta});
    std::vector<double> f(s.m.x.size(), 0.0);
    double dissipated = 0;
    const double e = b.add_forces(s.x0(), u, f, dissipated);
    EXPECT_EQ(b.stats().failed, static_cast<std::int64_t>(cracked.size()));
    EXPECT_EQ(b.stats().intact, b.stats().bonds - b.stats().failed);
    const auto top = force_on(s, f, 1);
    const double ref = law.penalty * delta * lx * ly;
    EXPECT_NEAR(top[2], -law.penalty * delta * intact_area, 1e-12 * ref);
    EXPECT_NEAR(top[0], 0.0, 1e-12 * ref);
    EXPECT_NEAR(top[1], 0.0, 1e-12 * ref);
    EXPECT_NEAR(e, 0.5 * law.penalty * delta * delta * intact_area, 1e-12 * ref * delta);
    EXPECT_EQ(dissipated, 0.0);
    if (x_crack > lx)
    {
      EXPECT_EQ(intact_area, 0.0);
      for (double v : f)
        EXPECT_EQ(v, 0.0);
      EXPECT_EQ(e, 0.0);
    }
    else
      EXPECT_NEAR(intact_area, 0.5 * lx * ly, 0.2 * lx * ly); // about half
  }
}

// Renumbered nodes: the same forces on the same (renumbered) nodes.
TEST(BondedInterfaces3D, RenumberNodesKeepsTheForces)
{
  const auto s = make_stack();
  const std::int32_t nn = s.num_nodes();
  contact::BondedInterfaces b;
  b.build(s.surface, s.node_body, s.x0(), {spec()});
  std::vector<double> u(s.m.x.size());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> dist(-3e-4, 3e-4);
  for (double& v : u)
    v = dist(rng);
  contact::BondedInterfaces b2 = b;
  std::vector<double> f(u.size(), 0.0);
  double dissipated = 0;
  const double e = b.add_forces(s.x0(), u, f, dissipated);
  // new_node[old] = nn - 1 - old
  std::vector<std::int32_t> new_node(nn);
  for (std::int32_t n = 0; n < nn; ++n)
    new_node[n] = nn - 1 - n;
  b2.renumber_nodes(new_node);
  std::vector<double> x2(u.size()), u2(u.size()), f2(u.size(), 0.0);
  for (std::int32_t n = 0; n < nn; ++n)
    for (int i = 0; i < 3; ++i)
    {
      x2[3 * new_node[n] + i] = s.m.x[3 * n + i];
      u2[3 * new_node[n] + i] = u[3 * n + i];
    }
  double dissipated2 = 0;
  const double e2 = b2.add_forces(x2, u2, f2, dissipated2);
  EXPECT_EQ(e, e2);
  for (std::int32_t n = 0; n < nn; ++n)
  {
    EXPECT_EQ(b2.bonded_nodes()[new_node[n]], b.bonded_nodes()[n]);
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(f2[3 * new_node[n] + i], f[3 * n + i]);
  }
}
