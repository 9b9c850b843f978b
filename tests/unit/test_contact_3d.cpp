// Penalty contact with friction in 3D (contact/penalty_contact.h):
// boundary faces, conservation laws, Coulomb sliding.
#include "contact/penalty_contact.h"
#include "mesh/bodies.h"
#include "solver/explicit_solver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <span>

#include "energy_audit.h"
#include "model_builder.h"

using namespace fdem;
using mesh::CellType;

namespace
{
/// Two bodies of 3D meshes, b shifted by (dx, dy, dz), one contact law.
model::Model two_bodies_3d(mesh::Mesh a, const mesh::Mesh& b, double dx, double dy, double dz,
                           const material::ElasticMaterial& mat, contact::ContactLaw law)
{
  mesh::append(a, b, dx, dy, "_b", dz);
  auto m = test::model_on(std::move(a), mat);
  m.bodies = {"a", "b"};
  m.body_of_cell.assign(m.mesh.num_cells(), 0);
  for (auto c : m.mesh.find_group("domain_b")->cells)
    m.body_of_cell[c] = 1;
  m.contacts.push_back({0, 1, law});
  return m;
}

/// Linear momentum sum m v_{n+1/2} and angular momentum sum m x_{n+1} x
/// v_{n+1/2} (the discrete invariants of central differences).
std::array<double, 6> momenta(const solver::ExplicitSolver& s)
{
  const auto x = s.coordinates();
  const auto u = s.displacement();
  const auto v = s.velocity();
  const auto m = s.nodal_mass();
  std::array<double, 6> p{};
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
  {
    double X[3], V[3];
    for (int d = 0; d < 3; ++d)
    {
      X[d] = x[3 * n + d] + u[3 * n + d];
      V[d] = v[3 * n + d];
      p[d] += m[3 * n] * V[d];
    }
    p[3] += m[3 * n] * (X[1] * V[2] - X[2] * V[1]);
    p[4] += m[3 * n] * (X[2] * V[0] - X[0] * V[2]);
    p[5] += m[3 * n] * (X[0] * V[1] - X[1] * V[0]);
  }
  return p;
}

/// Two bodies in contact, built without a solver: a (1 x 1 [x 1]) below and
/// a smaller b (0.6 x 0.5 [x 0.6]) touching its top (y = 1 in 2D, z = 1 in
/// 3D), inset by 0.2 from its sides.
struct TouchingBodies
{
  int dim = 2;
  mesh::Mesh mesh;
  std::vector<std::int32_t> node_body;
};

TouchingBodies touching_bodies(int dim)
{
  TouchingBodies t;
  t.dim = dim;
  mesh::Mesh b;
  if (dim == 2)
  {
    t.mesh = mesh::make_rectangle(1, 1, 6, 6);
    b = mesh::make_rectangle(0.6, 0.5, 5, 4);
  }
  else
  {
    t.mesh = mesh::make_box(1, 1, 1, 4, 4, 4, CellType::wedge6);
    b = mesh::make_box(0.6, 0.6, 0.5, 3, 3, 2, CellType::hexahedron8);
  }
  mesh::append(t.mesh, b, 0.2, dim == 2 ? 1.0 : 0.2, "_b", dim == 3 ? 1.0 : 0.0);
  t.node_body.assign(t.mesh.num_nodes(), 0);
  for (auto n : t.mesh.find_group("domain_b")->nodes)
    t.node_body[n] = 1;
  return t;
}

mesh::Surface surface_of(const mesh::Mesh& m)
{
  const std::vector<double> cell_t(m.num_cells(), 1.0);
  return mesh::extract_surface(m.gdim, m.cells, m.offsets(), m.types(), cell_t, m.num_nodes());
}

/// The displacement of step k: body b pressed into a (2e-4 per step),
/// sliding (3e-4 per step) and turning (2e-3 rad per step, in the plane in
/// 2D, about the vertical in 3D) about the middle of its base.
void press_and_slide(const TouchingBodies& t, int k, std::span<double> u)
{
  const int D = t.dim;
  const double th = 0.002 * k, slide = 3e-4 * k, press = -2e-4 * k;
  for (std::int32_t n = 0; n < t.mesh.num_nodes(); ++n)
  {
    if (t.node_body[n] != 1)
      continue;
    const double* x = &t.mesh.x[D * n];
    if (D == 2)
    {
      const double X = x[0] - 0.5, Y = x[1] - 1.0;
      u[2 * n] = std::cos(th) * X - std::sin(th) * Y - X + slide;
      u[2 * n + 1] = std::sin(th) * X + std::cos(th) * Y - Y + press;
    }
    else
    {
      const double X = x[0] - 0.5, Y = x[1] - 0.5;
      u[3 * n] = std::cos(th) * X - std::sin(th) * Y - X + slide;
      u[3 * n + 1] = std::sin(th) * X + std::cos(th) * Y - Y + 0.5 * slide;
      u[3 * n + 2] = press;
    }
  }
}

contact::PenaltyContact contact_of(const TouchingBodies& t)
{
  contact::PenaltyContact c;
  c.build(surface_of(t.mesh), t.node_body, t.mesh.x, 2, {{1e6, 1e6, 0.3}}, {-1, 0, 0, -1});
  return c;
}
} // namespace

// Boundary faces: a box of any cell type has exactly its outer faces, with
// outward normals (the divergence theorem: sum of n A = 0 and sum of
// x.n A / 3 = V for a closed surface), and a mixed wedge-hexahedron box too.
TEST(BoundaryFaces, OuterFacesOfBoxesAreClosedAndOutward)
{
  for (auto t : {CellType::tetrahedron4, CellType::wedge6, CellType::hexahedron8})
  {
    auto m = mesh::make_box(2.0, 1.5, 1.0, 4, 3, 2, t);
    const auto bf = mesh::extract_boundary_faces(m.cells, m.offsets(), m.types(), m.num_nodes());
    double nA[3] = {0, 0, 0}, vol = 0;
    for (std::int32_t f = 0; f < bf.num_faces(); ++f)
    {
      const std::int32_t* q = &bf.faces[4 * f];
      const int nv = q[3] < 0 ? 3 : 4;
      // Fan triangulation from node 0 (planar faces here).
      for (int j = 1; j + 1 < nv; ++j)
      {
        const double* a = &m.x[3 * q[0]];
        const double* b = &m.x[3 * q[j]];
        const double* c = &m.x[3 * q[j + 1]];
        const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        const double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        const double cr[3] = {0.5 * (e1[1] * e2[2] - e1[2] * e2[1]),
                              0.5 * (e1[2] * e2[0] - e1[0] * e2[2]),
                              0.5 * (e1[0] * e2[1] - e1[1] * e2[0])};
        for (int d = 0; d < 3; ++d)
          nA[d] += cr[d];
        vol += (a[0] * cr[0] + a[1] * cr[1] + a[2] * cr[2]) / 3.0;
      }
    }
    const int per_quad = t == CellType::hexahedron8 ? 1 : 2;
    const int expected_faces =
        t == CellType::wedge6 ? 2 * (4 * 3) * 2 + 2 * (4 * 2 + 3 * 2) : per_quad * 2 * (12 + 8 + 6);
    EXPECT_EQ(bf.num_faces(), expected_faces) << cell_type_name(t);
    for (double v : nA)
      EXPECT_NEAR(v, 0.0, 1e-12);
    EXPECT_NEAR(vol, 3.0, 1e-12) << cell_type_name(t);
  }
}

// Oblique impact of two boxes of wedges with friction: linear momentum to
// 1e-10 (round-off: measured 4e-15), angular momentum to 1e-8 (measured
// 5e-16: the contact forces are balanced in moment at the current
// positions, the total Lagrangian elements have none), friction
// dissipates, the energy audit closes within 4% over the run (measured
// 1.27e-2 at worst, 1.24e-2 at the end; as in 2D, the penalty's engagement
// within a step and the friction of the step on which a contact starts are
// first order in dt).
TEST(Contact3D, ObliqueFrictionalImpactConservesMomentum)
{
  const auto mat = test::isotropic(70000, 0.3, 2.7e-9);
  const auto a = mesh::make_box(1, 1, 1, 5, 5, 5, CellType::wedge6);
  const auto b = mesh::make_box(1, 1, 1, 4, 4, 4, CellType::wedge6);
  auto m = two_bodies_3d(a, b, 0.3, 0.2, 1.02, mat, {2e6, 2e6, 0.4});
  m.finite_strain = true;
  for (std::int32_t n = 0; n < m.mesh.num_nodes(); ++n)
  {
    const bool top = m.mesh.x[3 * n + 2] > 1.01;
    m.initial_velocity[3 * n] = top ? -1500.0 : 1000.0;
    m.initial_velocity[3 * n + 1] = top ? 700.0 : -300.0;
    m.initial_velocity[3 * n + 2] = top ? -3000.0 : 2000.0;
  }
  solver::ExplicitSolver s(m);
  s.step();
  const auto p0 = momenta(s);
  double peak_active = 0;
  test::EnergyAudit audit;
  for (int i = 0; i < 4000; ++i)
  {
    s.step();
    audit.sample(s);
    peak_active = std::max(peak_active, static_cast<double>(s.contact().stats().active));
  }
  const auto p1 = momenta(s);
  const double pscale = std::hypot(p0[0], p0[1], p0[2]);
  const double lscale = std::hypot(p0[3], p0[4], p0[5]);
  ASSERT_GT(peak_active, 0) << "the bodies never touched";
  EXPECT_GT(s.energies().friction, 0);
  for (int d = 0; d < 3; ++d)
  {
    EXPECT_NEAR(p1[d], p0[d], 1e-10 * pscale) << d;
    EXPECT_NEAR(p1[3 + d], p0[3 + d], 1e-8 * lscale) << d;
  }
  EXPECT_LT(audit.max(), 4e-2);
  std::printf("3D oblique impact: peak active %g, friction loss %.3e of %.3e, energy error max "
              "%.2e at %.3e s (end %.2e), %ld rebuilds, |dp|/|p| %.1e, |dL|/|L| %.1e\n",
              peak_active, s.energies().friction, s.energies().initial, audit.max(),
              audit.at_time(), s.energies().error(),
              static_cast<long>(s.contact().stats().rebuilds),
              std::hypot(p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]) / pscale,
              std::hypot(p1[3] - p0[3], p1[4] - p0[4], p1[5] - p0[5]) / lscale);
}

// A block sliding on a fixed base under a body force g (normal to the base)
// decelerates at mu g (Coulomb), in a direction oblique to the mesh lines:
// within 1.5% (measured 0.45% below mu g, 0.65% below mu N / M with N from
// the vertical momentum), and the energy audit closes within 2% over the
// run (measured 6.8e-3 at worst, 6.1e-3 at the end).
TEST(Contact3D, SlidingBlockDeceleratesAtMuG)
{
  const double E = 2e5, rho = 7.85e-9, mu = 0.3, g = 1e8, v0 = 1000;
  const auto mat = test::isotropic(E, 0.3, rho);
  auto m = two_bodies_3d(mesh::make_box(6, 6, 1, 12, 12, 2, CellType::hexahedron8),
                         mesh::make_box(1, 1, 0.5, 4, 4, 2, CellType::wedge6), 1.0, 1.0, 1.0, mat,
                         {1e6, 1e6, mu});
  m.finite_strain = true;
  for (auto n : m.mesh.find_group("domain")->nodes)
    for (int d = 0; d < 3; ++d)
      m.constraints.push_back({3 * n + d, model::ConstraintKind::fixed, 0.0, 0, "base"});
  const auto& block = m.mesh.find_group("domain_b")->nodes;
  std::vector<double> mass;
  {
    solver::ExplicitSolver s0(m);
    mass.assign(s0.nodal_mass().begin(), s0.nodal_mass().end());
  }
  const double dir[2] = {0.8, 0.6};
  double M = 0;
  for (auto n : block)
  {
    m.loads.push_back({3 * n + 2, -mass[3 * n] * g, 0});
    m.initial_velocity[3 * n] = v0 * dir[0];
    m.initial_velocity[3 * n + 1] = v0 * dir[1];
    M += mass[3 * n];
  }
  solver::ExplicitSolver s(m);
  auto block_velocity = [&](int d)
  {
    double p = 0;
    for (auto n : block)
      p += s.nodal_mass()[3 * n] * s.velocity_at_station(3 * n + d);
    return p / M;
  };
  const double t1 = 5e-6, t2 = 25e-6;
  test::EnergyAudit audit;
  while (s.station_time() < t1)
  {
    s.step(t1);
    audit.sample(s);
  }
  const double v1 = dir[0] * block_velocity(0) + dir[1] * block_velocity(1), w1 = block_velocity(2);
  while (s.station_time() < t2)
  {
    s.step(t2);
    audit.sample(s);
  }
  const double v2 = dir[0] * block_velocity(0) + dir[1] * block_velocity(1), w2 = block_velocity(2);
  const double a = (v1 - v2) / (t2 - t1);
  const double n_mean = g + (w2 - w1) / (t2 - t1);
  std::printf("3D sliding: deceleration %.5e mm/s^2, mu g = %.5e (ratio %.5f), mu N/M ratio "
              "%.5f; friction loss %.3e; energy error max %.2e at %.3e s (end %.2e)\n",
              a, mu * g, a / (mu * g), a / (mu * n_mean), s.energies().friction, audit.max(),
              audit.at_time(), s.energies().error());
  EXPECT_NEAR(a / (mu * g), 1.0, 0.015);
  EXPECT_NEAR(a / (mu * n_mean), 1.0, 0.02);
  EXPECT_LT(audit.max(), 2e-2);
}

// The contact forces alone in 3D: for a body pressed, turned and sliding on
// another, the forces sum to zero to round-off (at most 1.0e-16 of the sum
// of their magnitudes measured, limit 1e-15) and so does their moment about
// the origin (at most 6.2e-17 measured, limit 1e-15: force at the projection
// point plus the normal forces lambda_j n on the triangle).
TEST(Contact3D, ForcesBalanceInForceAndMoment)
{
  const auto t = touching_bodies(3);
  auto c = contact_of(t);
  std::vector<double> u(t.mesh.x.size(), 0.0), f(u.size(), 0.0);
  double max_rel_force = 0, max_rel_moment = 0;
  std::int64_t peak_active = 0;
  for (int k = 0; k < 60; ++k)
  {
    press_and_slide(t, k, u);
    std::fill(f.begin(), f.end(), 0.0);
    double diss = 0;
    c.add_forces(t.mesh.x, u, f, diss);
    peak_active = std::max(peak_active, c.stats().active);
    double F[3] = {0, 0, 0}, M[3] = {0, 0, 0}, fabs_sum = 0;
    for (std::int32_t n = 0; n < t.mesh.num_nodes(); ++n)
    {
      double X[3];
      for (int d = 0; d < 3; ++d)
      {
        X[d] = t.mesh.x[3 * n + d] + u[3 * n + d];
        F[d] += f[3 * n + d];
      }
      const double* fn = &f[3 * n];
      M[0] += X[1] * fn[2] - X[2] * fn[1];
      M[1] += X[2] * fn[0] - X[0] * fn[2];
      M[2] += X[0] * fn[1] - X[1] * fn[0];
      fabs_sum += std::hypot(fn[0], fn[1], fn[2]);
    }
    if (fabs_sum > 0)
    {
      max_rel_force = std::max(max_rel_force, std::hypot(F[0], F[1], F[2]) / fabs_sum);
      max_rel_moment = std::max(max_rel_moment, std::hypot(M[0], M[1], M[2]) / (fabs_sum * 2.0));
    }
  }
  std::printf("3D contact forces: peak active %ld, |sum F| / sum |F| %.2e, |sum M| / (2 sum |F|) "
              "%.2e\n",
              static_cast<long>(peak_active), max_rel_force, max_rel_moment);
  EXPECT_GT(peak_active, 20);
  EXPECT_LT(max_rel_force, 1e-15);
  EXPECT_LT(max_rel_moment, 1e-15);
}

// Renumbering the mesh nodes (renumber_nodes, then build() on the
// renumbered surface with the current displacement, as the solver does)
// keeps the contacts in force with their friction history, in 2D and 3D:
// the forces afterwards are those of the same contact rebuilt without
// renumbering, to round-off (the boundary nodes are visited in another
// order: measured 1.9e-16 in 2D and 1.6e-16 in 3D of the largest force,
// limit 1e-15).
// Without renumber_nodes the contacts are lost (the forces differ by
// O(1) of the largest: the check can fail).
TEST(Contact, RenumberedNodesKeepTheContactsInForce)
{
  for (int D : {2, 3})
  {
    const auto t = touching_bodies(D);
    const std::int32_t nn = t.mesh.num_nodes();
    auto c = contact_of(t);
    std::vector<double> u(t.mesh.x.size(), 0.0), f(u.size(), 0.0);
    double diss = 0;
    int k = 0;
    for (; k < 40; ++k)
    {
      press_and_slide(t, k, u);
      c.add_forces(t.mesh.x, u, f, diss);
    }
    ASSERT_GT(c.stats().active, D == 2 ? 4 : 10) << D;
    // The same bodies with their nodes numbered backwards.
    std::vector<std::int32_t> new_node(nn);
    for (std::int32_t n = 0; n < nn; ++n)
      new_node[n] = nn - 1 - n;
    TouchingBodies r = t;
    for (auto& n : r.mesh.cells)
      n = new_node[n];
    for (std::int32_t n = 0; n < nn; ++n)
    {
      r.node_body[new_node[n]] = t.node_body[n];
      for (int d = 0; d < D; ++d)
        r.mesh.x[D * new_node[n] + d] = t.mesh.x[D * n + d];
    }
    auto permuted = [&](const std::vector<double>& v)
    {
      std::vector<double> w(v.size());
      for (std::int32_t n = 0; n < nn; ++n)
        for (int d = 0; d < D; ++d)
          w[D * new_node[n] + d] = v[D * n + d];
      return w;
    };
    const std::vector<std::int32_t> body_law = {-1, 0, 0, -1};
    contact::PenaltyContact renumbered = c, forgetful = c;
    renumbered.renumber_nodes(new_node);
    renumbered.build(surface_of(r.mesh), r.node_body, r.mesh.x, 2, {{1e6, 1e6, 0.3}}, body_law,
                     permuted(u));
    forgetful.build(surface_of(r.mesh), r.node_body, r.mesh.x, 2, {{1e6, 1e6, 0.3}}, body_law,
                    permuted(u));
    c.build(surface_of(t.mesh), t.node_body, t.mesh.x, 2, {{1e6, 1e6, 0.3}}, body_law, u);
    double max_diff = 0, max_lost = 0, max_f = 0;
    for (; k < 50; ++k)
    {
      press_and_slide(t, k, u);
      const auto ur = permuted(u);
      std::vector<double> fr(u.size(), 0.0), fl(u.size(), 0.0);
      std::fill(f.begin(), f.end(), 0.0);
      double d0 = 0, d1 = 0, d2 = 0;
      const double e0 = c.add_forces(t.mesh.x, u, f, d0);
      const double e1 = renumbered.add_forces(r.mesh.x, ur, fr, d1);
      forgetful.add_forces(r.mesh.x, ur, fl, d2);
      EXPECT_NEAR(e1, e0, 1e-12 * e0) << D;
      EXPECT_NEAR(d1, d0, 1e-12 * d0 + 1e-300) << D;
      EXPECT_EQ(renumbered.stats().active, c.stats().active) << D;
      const auto fp = permuted(f);
      for (std::size_t i = 0; i < f.size(); ++i)
      {
        max_f = std::max(max_f, std::abs(f[i]));
        max_diff = std::max(max_diff, std::abs(fr[i] - fp[i]));
        max_lost = std::max(max_lost, std::abs(fl[i] - fp[i]));
      }
    }
    std::printf("%dD renumbering: max force %.3e, difference %.2e, without renumber_nodes %.2e\n",
                D, max_f, max_diff / max_f, max_lost / max_f);
    EXPECT_GT(max_f, 0) << D;
    EXPECT_LE(max_diff, 1e-15 * max_f) << D;
    EXPECT_GT(max_lost, 0.1 * max_f) << D;
  }
}
