// Penalty contact between discrete bodies: conservation laws and closed
// forms (paper section 4, eqs 14-16).
#include "core/error.h"
#include "mesh/bodies.h"
#include "solver/explicit_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "energy_audit.h"
#include "model_builder.h"

using namespace fdem;
using test::two_bodies;

namespace
{
/// Replace the contact of a two-body model by a transition interface of
/// penalty K (bonds that never fail), small-strain kinematics.
void bond_by_transition_interface(model::Model& m, double K)
{
  m.contacts.clear();
  contact::InterfaceSpec sp;
  sp.body_a = 0;
  sp.body_b = 1;
  sp.transition = true;
  sp.tolerance = 1e-6;
  sp.law.penalty = K;
  sp.law.normal_strength = sp.law.shear_strength = sp.law.GIc = sp.law.GIIc = 1e300;
  m.interfaces.push_back(sp);
  m.finite_strain = false;
}

std::array<double, 3> momenta(const solver::ExplicitSolver& s)
{
  // Linear momentum sum m v_{n+1/2} and angular momentum sum m x_{n+1} x v_{n+1/2}:
  // the discrete invariants of central differences under forces that are
  // balanced at the current positions.
  const auto x = s.coordinates();
  const auto u = s.displacement();
  const auto v = s.velocity();
  const auto m = s.nodal_mass();
  double px = 0, py = 0, L = 0;
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
  {
    const double X = x[2 * n] + u[2 * n], Y = x[2 * n + 1] + u[2 * n + 1];
    px += m[2 * n] * v[2 * n];
    py += m[2 * n] * v[2 * n + 1];
    L += m[2 * n] * (X * v[2 * n + 1] - Y * v[2 * n]);
  }
  return {px, py, L};
}
} // namespace

TEST(Bodies, SeparationGivesEachBodyItsOwnNodes)
{
  auto mesh = mesh::make_rectangle(2, 2, 4, 4);
  std::vector<std::int32_t> body(mesh.num_cells());
  for (std::int32_t c = 0; c < mesh.num_cells(); ++c)
  {
    const auto n = mesh.cell(c);
    const double yc = (mesh.x[2 * n[0] + 1] + mesh.x[2 * n[1] + 1] + mesh.x[2 * n[2] + 1]) / 3;
    body[c] = yc > 1 ? 1 : 0;
  }
  const auto before = mesh.num_nodes();
  const auto node_body = mesh::separate_bodies(mesh, body);
  EXPECT_EQ(mesh.num_nodes(), before + 5); // the 5 nodes on y = 1 are doubled
  for (std::int32_t c = 0; c < mesh.num_cells(); ++c)
    for (auto n : mesh.cell(c))
      EXPECT_EQ(node_body[n], body[c]);
  const auto bd = mesh::extract_boundary(mesh.cells, mesh.num_nodes());
  EXPECT_EQ(bd.num_segments(), 16 + 8); // outer boundary + both faces of the cut
  // Outward normals: for the bottom body the cut face has normal +y.
  for (std::int32_t s = 0; s < bd.num_segments(); ++s)
  {
    const auto a = bd.segments[2 * s], b = bd.segments[2 * s + 1];
    const double nx = mesh.x[2 * b + 1] - mesh.x[2 * a + 1], ny = -(mesh.x[2 * b] - mesh.x[2 * a]);
    const double my = 0.5 * (mesh.x[2 * a + 1] + mesh.x[2 * b + 1]);
    if (std::abs(my - 1) < 1e-12)
    {
      EXPECT_NEAR(nx, 0, 1e-12);
      EXPECT_EQ(node_body[a], ny > 0 ? 0 : 1) << "segment " << s;
    }
  }
}

// Oblique impact with friction: total linear momentum to 1e-10 relative
// (round-off), friction dissipates, the
// energy audit closes within 5% over the run (measured: largest 1.95e-2,
// during the contact, 1.5e-2 at the end; 1e-4 for steady sliding): the
// penalty's engagement within a step and the friction of the step on which
// a contact starts, booked from the slip of that whole step, are first
// order in dt (docs/verification.md, "Known limitation (contact chatter)").
//
// Angular momentum to 1e-8: the contact forces balance in moment at the
// current positions (next test) and the total Lagrangian triangles' internal
// forces have zero moment (P F^T symmetric).
TEST(Contact, ObliqueFrictionalImpactConservesMomentum)
{
  const auto mat = test::isotropic(70000, 0.3, 2.7e-9);
  auto m = two_bodies(mesh::make_rectangle(1, 1, 8, 8), mesh::make_rectangle(1, 1, 7, 7), 1.02, 0.4,
                      mat, {2e6, 2e6, 0.4});
  for (std::int32_t n = 0; n < m.mesh.num_nodes(); ++n)
  {
    const bool b = m.mesh.x[2 * n] > 1.01;
    m.initial_velocity[2 * n] = b ? -2000.0 : 3000.0;
    m.initial_velocity[2 * n + 1] = b ? 500.0 : -800.0;
  }
  solver::ExplicitSolver s(m);
  s.step();
  const auto p0 = momenta(s);
  double peak_active = 0, dissipated_check = 0;
  test::EnergyAudit audit;
  for (int i = 0; i < 12000; ++i)
  {
    s.step();
    audit.sample(s);
    peak_active = std::max(peak_active, static_cast<double>(s.contact().stats().active));
  }
  dissipated_check = s.energies().dissipated;
  const auto p1 = momenta(s);
  const double pscale = std::hypot(p0[0], p0[1]);
  ASSERT_GT(peak_active, 0) << "the bodies never touched";
  EXPECT_GT(dissipated_check, 0) << "friction should dissipate in an oblique impact";
  EXPECT_NEAR(p1[0], p0[0], 1e-10 * pscale);
  EXPECT_NEAR(p1[1], p0[1], 1e-10 * pscale);
  EXPECT_LT(audit.max(), 5e-2);
  EXPECT_NEAR(p1[2], p0[2], 1e-8 * std::abs(p0[2]));
  std::printf("momentum (%.6e, %.6e) -> (%.6e, %.6e); angular %.9e -> %.9e; friction loss %.3e of "
              "%.3e; energy error max %.2e at %.3e s (end %.2e); %ld rebuilds\n",
              p0[0], p0[1], p1[0], p1[1], p0[2], p1[2], dissipated_check, s.energies().initial,
              audit.max(), audit.at_time(), s.energies().error(),
              static_cast<long>(s.contact().stats().rebuilds));
}

// Two equal elastic bars meet at +-v: they exchange velocities after a
// contact time 2L/c (verification.md). Frictionless penalty contact: the
// energy audit (kinetic + strain + penalty energy) closes within 1% over the
// run (measured 3.3e-3); the contact duration is within 3% of 2L/c
// (measured +1.1%: the penalty adds compliance).
TEST(Contact, ElasticBarImpactDurationAndEnergy)
{
  const double E = 2e5, rho = 8e-9, L = 10, H = 1, h = 0.25;
  const auto mat = test::isotropic(E, 0.0, rho);
  const int nx = static_cast<int>(L / h), ny = static_cast<int>(H / h);
  auto m = two_bodies(mesh::make_rectangle(L, H, nx, ny), mesh::make_rectangle(L, H, nx, ny),
                      L + 0.01, 0.0, mat, {1.0 * E / h, 0.0, 0.0});
  const double v0 = 1000;
  for (std::int32_t n = 0; n < m.mesh.num_nodes(); ++n)
    m.initial_velocity[2 * n] = m.mesh.x[2 * n] > L + 0.005 ? -v0 : v0;
  solver::ExplicitSolver s(m);
  const double c = std::sqrt(E / rho);
  double t_start = -1, t_end = -1, c_max = 0;
  test::EnergyAudit audit;
  while (s.station_time() < 0.01 / (2 * v0) + 3 * L / c)
  {
    s.step();
    audit.sample(s);
    const bool in_contact = s.contact().stats().active > 0;
    if (in_contact && t_start < 0)
      t_start = s.station_time();
    // The end of the contact: the last station with more than 1% of the peak
    // penalty energy (light touches while the bars separate do not count).
    c_max = std::max(c_max, s.energies().contact);
    if (in_contact && s.energies().contact > 0.01 * c_max)
      t_end = s.station_time();
  }
  const double max_err = audit.max();
  ASSERT_GT(t_start, 0);
  ASSERT_GT(t_end, t_start);
  const double duration = t_end - t_start, expected = 2 * L / c;
  std::printf("contact %.4e s, 2L/c = %.4e s (ratio %.4f); max energy error %.2e; stable dt %.3e\n",
              duration, expected, duration / expected, max_err, s.stable_step().dt);
  EXPECT_NEAR(duration / expected, 1.0, 0.03);
  EXPECT_LT(max_err, 0.01);
  // After separation the bars have exchanged velocities: mean velocity of
  // the left bar close to -v0, within 6.5% (measured -978.3 mm/s, 2.2% short:
  // the bars ring after the impact, 4% of the energy is left in vibration).
  const auto v = s.velocity();
  const auto mm = s.nodal_mass();
  double pl = 0, ml = 0;
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
    if (s.coordinates()[2 * n] < L + 0.005)
      pl += mm[2 * n] * v[2 * n], ml += mm[2 * n];
  std::printf("left bar after separation: mean velocity %.2f mm/s (-v0 = %.0f)\n", pl / ml, -v0);
  EXPECT_NEAR(pl / ml, -v0, 0.065 * v0);
}

// The contact forces alone: for penetrating, sliding node-segment pairs in
// any orientation, the forces sum to zero and their moment about the origin
// vanishes to round-off (force at the projection point plus the couple
// lambda n on the target segment, penalty_contact.cpp).
TEST(Contact, ForcesBalanceInForceAndMoment)
{
  const auto mat = test::isotropic(70000, 0.3, 2.7e-9);
  auto m = two_bodies(mesh::make_rectangle(1, 1, 6, 6), mesh::make_rectangle(1, 1, 5, 5), 0.0, 1.0,
                      mat, {1e6, 1e6, 0.5});
  solver::ExplicitSolver s(m);
  std::vector<std::int32_t> body(s.num_nodes());
  const auto x0 = s.coordinates();
  const auto conn = s.elements().connectivity();
  const std::vector<double> cell_t(conn.size() / 3, 1.0);
  const auto surface = mesh::extract_surface(2, conn, {}, {}, cell_t, s.num_nodes());
  contact::PenaltyContact c;
  c.build(surface, s.node_body(), x0, 2, {{1e6, 1e6, 0.5}}, {-1, 0, 0, -1});
  // Push body b into a (rotated, sheared, moving in steps) and accumulate.
  std::vector<double> u(x0.size(), 0.0), f(x0.size(), 0.0);
  const auto nb = s.node_body();
  double max_rel_force = 0, max_rel_moment = 0;
  for (int stepi = 0; stepi < 60; ++stepi)
  {
    const double th = 0.002 * stepi, dy = -2e-4 * stepi, dx = 3e-4 * stepi;
    for (std::int32_t n = 0; n < s.num_nodes(); ++n)
      if (nb[n] == 1)
      {
        const double X = x0[2 * n], Y = x0[2 * n + 1] - 1.0;
        u[2 * n] = std::cos(th) * X - std::sin(th) * Y - X + dx;
        u[2 * n + 1] = std::sin(th) * X + std::cos(th) * Y - Y + dy;
      }
    std::fill(f.begin(), f.end(), 0.0);
    double diss = 0;
    c.add_forces(x0, u, f, diss);
    double fx = 0, fy = 0, mz = 0, fabs_sum = 0;
    for (std::int32_t n = 0; n < s.num_nodes(); ++n)
    {
      const double X = x0[2 * n] + u[2 * n], Y = x0[2 * n + 1] + u[2 * n + 1];
      fx += f[2 * n];
      fy += f[2 * n + 1];
      mz += X * f[2 * n + 1] - Y * f[2 * n];
      fabs_sum += std::hypot(f[2 * n], f[2 * n + 1]);
    }
    if (fabs_sum > 0)
    {
      max_rel_force = std::max(max_rel_force, std::hypot(fx, fy) / fabs_sum);
      max_rel_moment = std::max(max_rel_moment, std::abs(mz) / (fabs_sum * 2.0));
    }
  }
  EXPECT_GT(c.stats().active, 0);
  EXPECT_LT(max_rel_force, 1e-13);
  EXPECT_LT(max_rel_moment, 1e-13);
}

// A bar of two non-matching meshes (h = 0.25 and 0.2, 4 and 5 elements over
// the height) bonded end to end by a transition interface carries a uniform
// stress: every element within 2.5% of the single-mesh solution E * strain
// (measured 0.81% at worst: node-to-segment coupling of non-matching meshes
// does not pass the patch test exactly; the interface compliance 1/K adds
// h / (100 L) = 2.5e-4 of the stretch).
// Pulled quasi-statically (a ramp over 100 wave transits, mass damping).
TEST(BondedInterface, NonMatchingTransitionCarriesUniformStress)
{
  const double E = 2e5, rho = 8e-9, L = 5;
  const auto mat = test::isotropic(E, 0.3, rho);
  auto m = two_bodies(mesh::make_rectangle(L, 1, 20, 4), mesh::make_rectangle(L, 1, 25, 5), L, 0.0,
                      mat, {1.0, 0.0, 0.0});
  bond_by_transition_interface(m, 100 * E / 0.2);
  // Left end: roller in x, one point fixed in y; right end pulled in x.
  test::fix_group(m, "left", 0);
  m.constraints.push_back({2 * m.mesh.find_group("left")->nodes.front() + 1,
                           model::ConstraintKind::fixed, 0.0, 0, "left"});
  const double c = std::sqrt(E / rho), T = 100 * 2 * L / c, stretch = 1e-3 * 2 * L;
  m.functions.emplace_back("ramp", std::vector<double>{0, T}, std::vector<double>{0, 1});
  for (auto n : m.mesh.find_group("right_b")->nodes)
    m.constraints.push_back({2 * n, model::ConstraintKind::displacement, stretch, 1, "right"});
  m.mass_damping = 2 * c / (2 * L); // about critical for the first mode
  solver::ExplicitSolver s(m);
  EXPECT_GT(s.bonds().stats().bonds, 0);
  const double t_end = std::getenv("FDEM_TEND") ? std::atof(std::getenv("FDEM_TEND")) * T : 1.5 * T;
  while (s.station_time() < t_end)
    s.step(t_end);
  std::vector<double> u(s.displacement().size());
  s.displacement_at_station(u);
  const auto& el = s.elements();
  std::vector<double> eps(3 * el.size()), sig(3 * el.size());
  el.strain_stress(u, eps, sig);
  const double expected = E * stretch / (2 * L);
  double worst = 0;
  for (std::int32_t e = 0; e < el.size(); ++e)
    worst = std::max(worst, std::abs(sig[3 * e] - expected) / expected);
  std::printf("bonds %ld; sigma_xx expected %.4f MPa, worst element deviation %.3e\n",
              static_cast<long>(s.bonds().stats().bonds), expected, worst);
  EXPECT_LT(worst, 0.025);
}

// Self-contact: a U-shaped body (1.2 x 6 mm: two 0.5 mm arms on either side
// of a 0.2 mm slot down to y = 1) whose arms swing into each other. The same contact machinery with
// the body paired with itself must keep the slot faces apart (no crossing beyond a small fraction
// of the slot), conserve linear momentum (no external force: round-off) and close the energy audit
// (2.5%: measured 7.7e-3 at worst, while the arms rub, 1.8e-3 at the end). Penalties: alpha_n = 1e6
// (0.5 E / h), alpha_t = 3e5, mu 0.2. (With alpha_t = alpha_n = 1e6 and mostly slipping contact the
// audit is off by 1.4%, energy created: the slip return is first order in dt and scales with the
// penalties; see docs/verification.md.)
TEST(Contact, SelfContactOfAUShapedBody)
{
  const double E = 2e5, rho = 7.85e-9, v0 = 20000;
  const auto mat = test::isotropic(E, 0.3, rho);
  auto full = mesh::make_rectangle(1.2, 6.0, 12, 60);
  // Drop the cells of the slot 0.5 < x < 0.7, y > 1, then unused nodes.
  mesh::Mesh u;
  std::vector<std::int32_t> map(full.num_nodes(), -1);
  for (std::int32_t c = 0; c < full.num_cells(); ++c)
  {
    double xc = 0, yc = 0;
    for (int k = 0; k < 3; ++k)
      xc += full.x[2 * full.cells[3 * c + k]] / 3, yc += full.x[2 * full.cells[3 * c + k] + 1] / 3;
    if (xc > 0.5 && xc < 0.7 && yc > 1.0)
      continue;
    for (int k = 0; k < 3; ++k)
    {
      auto& n = map[full.cells[3 * c + k]];
      if (n < 0)
      {
        n = u.num_nodes();
        u.x.push_back(full.x[2 * full.cells[3 * c + k]]);
        u.x.push_back(full.x[2 * full.cells[3 * c + k] + 1]);
      }
      u.cells.push_back(n);
    }
  }
  mesh::PhysicalGroup dom{"domain", 2, {}, {}, {}};
  for (std::int32_t c = 0; c < u.num_cells(); ++c)
    dom.cells.push_back(c);
  for (std::int32_t n = 0; n < u.num_nodes(); ++n)
    dom.nodes.push_back(n);
  u.groups.push_back(dom);
  auto m = test::model_on(std::move(u), mat);
  m.contacts.push_back({0, 0, {1e6, 3e5, 0.2}});
  // The arms swing towards the slot, faster towards their tips.
  for (std::int32_t n = 0; n < m.mesh.num_nodes(); ++n)
  {
    const double x = m.mesh.x[2 * n], y = m.mesh.x[2 * n + 1];
    if (y > 1.0)
      m.initial_velocity[2 * n] = (x < 0.6 ? v0 : -v0) * (y - 1.0) / 5.0;
  }
  solver::ExplicitSolver s(m);
  const auto p0 = momenta(s);
  double worst_overlap = 0;
  long active_steps = 0;
  // Free arms would swing 0.2 mm (omega_1 = 1e5 /s): they meet within
  // a quarter period (15 us) and rebound.
  const double t_end = 6e-5;
  test::EnergyAudit audit;
  while (s.station_time() < t_end)
  {
    s.step(t_end);
    audit.sample(s);
    active_steps += s.contact().stats().active > 0;
    // Slot faces at the tips' height: the left arm's right face must stay
    // left of the right arm's left face.
    double left_face = -1e300, right_face = 1e300;
    const auto x = s.coordinates();
    const auto d = s.displacement();
    for (std::int32_t n = 0; n < s.num_nodes(); ++n)
    {
      if (x[2 * n + 1] < 3.0)
        continue;
      if (std::abs(x[2 * n] - 0.5) < 1e-9)
        left_face = std::max(left_face, x[2 * n] + d[2 * n]);
      if (std::abs(x[2 * n] - 0.7) < 1e-9)
        right_face = std::min(right_face, x[2 * n] + d[2 * n]);
    }
    worst_overlap = std::max(worst_overlap, left_face - right_face);
  }
  const auto p1 = momenta(s);
  std::printf("contact active in %ld steps; worst face overlap %.3e mm (slot 0.2 mm); momentum "
              "change %.2e; energy error max %.2e at %.3e s (end %.2e), friction loss %.3e\n",
              active_steps, worst_overlap, std::hypot(p1[0] - p0[0], p1[1] - p0[1]), audit.max(),
              audit.at_time(), s.energies().error(), s.energies().friction);
  EXPECT_GT(active_steps, 100);
  // The penalty's compliance: 3e-3 mm, 1.5% of the slot (measured 9.0e-4).
  EXPECT_LT(worst_overlap, 3e-3);
  const double scale = s.total_mass() * v0;
  EXPECT_LT(std::abs(p1[0] - p0[0]), 1e-10 * scale);
  EXPECT_LT(std::abs(p1[1] - p0[1]), 1e-10 * scale); // round-off: measured 1e-19 absolute
  EXPECT_LT(audit.max(), 2.5e-2);
}

// A wave crosses the same kind of transition interface (h = 0.25 to 0.2,
// K = 100 E / h) with less than 1.5e-4 of its energy reflected (measured
// 4.3e-5; the issue asked for 2%). A smooth pulse
// (sin^2 velocity, 20 coarse elements long, nu = 0 so the bar is exactly
// one-dimensional) enters at the left end, which is held after the pulse;
// once the pulse has passed into the right part, the energy (kinetic +
// strain) left in the left part is the reflected energy.
TEST(BondedInterface, WavePassesTransitionWithSmallReflection)
{
  const double E = 2e5, rho = 8e-9, L1 = 10, L2 = 30;
  const auto mat = test::isotropic(E, 0.0, rho);
  auto m = two_bodies(mesh::make_rectangle(L1, 1, 40, 4), mesh::make_rectangle(L2, 1, 150, 5), L1,
                      0.0, mat, {1.0, 0.0, 0.0});
  bond_by_transition_interface(m, 100 * E / 0.2);
  const double c = std::sqrt(E / rho), T = 5.0 / c; // pulse length 5 mm
  std::vector<double> t, f;
  for (int i = 0; i <= 64; ++i)
  {
    t.push_back(T * i / 64);
    f.push_back(std::pow(std::sin(M_PI * i / 64), 2));
  }
  m.functions.emplace_back("pulse", t, f);
  for (auto n : m.mesh.find_group("left")->nodes)
    m.constraints.push_back({2 * n, model::ConstraintKind::velocity, 1000.0, 1, "left"});
  solver::ExplicitSolver s(m);
  // The pulse's tail passes the interface at (L1 + 5) / c; its head reaches
  // the right end at (L1 + L2) / c.
  const double t_end = (L1 + 12) / c;
  test::EnergyAudit audit;
  while (s.station_time() < t_end)
  {
    s.step(t_end);
    audit.sample(s);
  }
  std::vector<double> u(s.displacement().size()), v(u.size());
  s.displacement_at_station(u);
  s.velocity_at_station(v);
  const auto& el = s.elements();
  std::vector<double> eps(3 * el.size()), sig(3 * el.size());
  el.strain_stress(u, eps, sig);
  const auto x = s.coordinates();
  const auto conn = el.connectivity();
  double left = 0, right = 0;
  for (std::int32_t e = 0; e < el.size(); ++e)
  {
    const double xc = (x[2 * conn[3 * e]] + x[2 * conn[3 * e + 1]] + x[2 * conn[3 * e + 2]]) / 3;
    const double w = 0.5 * el.volume(e) *
                     (sig[3 * e] * eps[3 * e] + sig[3 * e + 1] * eps[3 * e + 1] +
                      2 * sig[3 * e + 2] * eps[3 * e + 2]);
    (xc < L1 ? left : right) += w;
  }
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
  {
    const double k =
        0.5 * s.nodal_mass()[2 * n] * (v[2 * n] * v[2 * n] + v[2 * n + 1] * v[2 * n + 1]);
    (x[2 * n] < L1 - 1e-9 || (x[2 * n] < L1 + 1e-9 && s.node_body()[n] == 0) ? left : right) += k;
  }
  const double W = s.energies().external_work;
  std::printf("pulse energy %.6e N mm; left part %.3e (%.3f%%), right part %.6e, bonds %.2e; "
              "energy error max %.2e (end %.2e)\n",
              W, left, 100 * left / W, right, s.energies().contact, audit.max(),
              s.energies().error());
  // Reflected energy: measured 4.3e-5 of the pulse's. The parts add up to
  // the work put in to the energy error at the end (measured 1.7e-5); the
  // audit over the run, 6.2e-5 at worst.
  EXPECT_LT(left / W, 1.5e-4);
  EXPECT_NEAR((left + right + s.energies().contact) / W, 1.0, 5e-5);
  EXPECT_LT(audit.max(), 2e-4);
}

// A block sliding on a fixed base under "gravity" (nodal forces m_i g) with
// an initial velocity decelerates at mu g (Coulomb): the mean friction
// force is mu times the mean normal force N, which is about the weight (the
// block's vertical momentum stays bounded). The deceleration is taken from
// the block's momentum between two instants of the sliding phase. Measured:
// a = 0.9833 mu g (the normal force oscillates after the sudden load; limit
// 5%) and a = (1 - 1.2e-5) mu N / M with N from the vertical momentum
// (limit 5e-5); energy error 1.1e-3 at worst (limit 3.5e-3).
TEST(Contact, SlidingBlockDeceleratesAtMuG)
{
  const double E = 2e5, rho = 7.85e-9, mu = 0.3, g = 1e8, v0 = 1000;
  const auto mat = test::isotropic(E, 0.3, rho);
  auto m = two_bodies(mesh::make_rectangle(6, 1, 48, 8), mesh::make_rectangle(1, 0.5, 8, 4), 1.0,
                      1.0, mat, {1e6, 1e6, mu});
  for (auto n : m.mesh.find_group("domain")->nodes)
    for (int d = 0; d < 2; ++d)
      m.constraints.push_back({2 * n + d, model::ConstraintKind::fixed, 0.0, 0, "base"});
  const auto& block = m.mesh.find_group("domain_b")->nodes;
  // Lumped masses of the block's nodes, from a first solver.
  std::vector<double> mass;
  {
    solver::ExplicitSolver s0(m);
    mass.assign(s0.nodal_mass().begin(), s0.nodal_mass().end());
  }
  double M = 0;
  for (auto n : block)
  {
    m.loads.push_back({2 * n + 1, -mass[2 * n] * g, 0});
    m.initial_velocity[2 * n] = v0;
    M += mass[2 * n];
  }
  solver::ExplicitSolver s(m);
  auto block_velocity = [&](int d)
  {
    double p = 0;
    for (auto n : block)
      p += s.nodal_mass()[2 * n] * s.velocity_at_station(2 * n + d);
    return p / M;
  };
  const double t1 = 5e-6, t2 = 25e-6; // v0 / (mu g) = 33 us: still sliding at t2
  test::EnergyAudit audit;
  while (s.station_time() < t1)
  {
    s.step(t1);
    audit.sample(s);
  }
  const double v1 = block_velocity(0), w1 = block_velocity(1);
  while (s.station_time() < t2)
  {
    s.step(t2);
    audit.sample(s);
  }
  const double v2 = block_velocity(0), w2 = block_velocity(1);
  const double a = (v1 - v2) / (t2 - t1);
  // The mean normal force over the window from the vertical momentum:
  // N = M (g + dw/dt); Coulomb: the mean friction force is mu N.
  const double n_mean = g + (w2 - w1) / (t2 - t1);
  std::printf("deceleration %.5e mm/s^2, mu g = %.5e (ratio %.4f), mu N/M = %.5e (ratio %.7f); "
              "friction loss %.3e; energy error max %.2e at %.3e s (end %.2e)\n",
              a, mu * g, a / (mu * g), mu * n_mean, a / (mu * n_mean), s.energies().dissipated,
              audit.max(), audit.at_time(), s.energies().error());
  EXPECT_NEAR(a / (mu * g), 1.0, 0.05);
  EXPECT_NEAR(a / (mu * n_mean), 1.0, 5e-5);
  EXPECT_GT(s.energies().dissipated, 0);
  EXPECT_LT(audit.max(), 3.5e-3);
}

// Two blocks bonded along a non-matching interface (8 and 7 elements along
// 2 mm, thickness 1) pulled apart in mode I until the interface fails:
// every bond has failed and the dissipated energy is GIc times the
// interface area to round-off (measured 3e-16: a failed bond has dissipated
// its Gc in all, so this checks the bonds' areas and the mode of failure);
// the kinetic energy the released blocks keep is not dissipation: the audit
// must close (measured 1.6e-4 at worst, limit 5e-4).
TEST(BondedInterface, ModeISeparationDissipatesGIcTimesArea)
{
  const auto mat = test::isotropic(70000, 0.3, 2.7e-9);
  auto m = two_bodies(mesh::make_rectangle(2, 1, 8, 4), mesh::make_rectangle(2, 1, 7, 4), 0.0, 1.0,
                      mat, {1.0, 0.0, 0.0});
  m.contacts.clear();
  contact::InterfaceSpec sp;
  sp.body_a = 0;
  sp.body_b = 1;
  sp.tolerance = 1e-6;
  sp.law = {1e5, 80.0, 100.0, 0.969, 1.719, 2.284, contact::MixedMode::benzeggagh_kenane};
  m.interfaces.push_back(sp);
  for (auto n : m.mesh.find_group("bottom")->nodes)
    for (int d = 0; d < 2; ++d)
      m.constraints.push_back({2 * n + d, model::ConstraintKind::fixed, 0.0, 0, "bottom"});
  for (auto n : m.mesh.find_group("top_b")->nodes)
    m.constraints.push_back({2 * n + 1, model::ConstraintKind::velocity, 200.0, 0, "top"});
  solver::ExplicitSolver s(m);
  const double area = 2.0 * 1.0;
  test::EnergyAudit audit;
  while (s.station_time() < 1e-3 && s.bonds().stats().failed < s.bonds().stats().bonds)
  {
    s.step();
    audit.sample(s);
  }
  for (int i = 0; i < 200; ++i)
  {
    s.step();
    audit.sample(s);
  }
  const auto& st = s.bonds().stats();
  std::printf(
      "bonds %ld failed %ld; dissipated %.6f N mm, GIc * area %.6f (ratio - 1 = %.2e); energy "
      "error max %.2e at %.3e s (end %.2e at t = %.3e s)\n",
      static_cast<long>(st.bonds), static_cast<long>(st.failed), s.energies().dissipated,
      0.969 * area, s.energies().dissipated / (0.969 * area) - 1, audit.max(), audit.at_time(),
      s.energies().error(), s.station_time());
  EXPECT_EQ(st.failed, st.bonds);
  EXPECT_NEAR(s.energies().dissipated / (0.969 * area), 1.0, 1e-12);
  EXPECT_LT(audit.max(), 5e-4);
}

// A bonded model at rest: two blocks on a non-matching interface, turned by
// 23 degrees so that the projections of the bonded nodes carry round-off
// (the bonds then store about 1e-20 N mm at t = 0), no load. Nothing
// happens, so the energy error must stay at round-off. (It was 1 at station
// 0: the bonds' initial energy was not part of E0 and the "model at rest"
// formula divided it by itself.)
TEST(BondedInterface, ModelAtRestHasNoEnergyError)
{
  const auto mat = test::isotropic(70000, 0.3, 2.7e-9);
  auto m = two_bodies(mesh::make_rectangle(2, 1, 8, 4), mesh::make_rectangle(2, 1, 7, 4), 0.0, 1.0,
                      mat, {1.0, 0.0, 0.0});
  const double th = 23 * std::numbers::pi / 180, c = std::cos(th), s = std::sin(th);
  for (std::int32_t n = 0; n < m.mesh.num_nodes(); ++n)
  {
    const double x = m.mesh.x[2 * n], y = m.mesh.x[2 * n + 1];
    m.mesh.x[2 * n] = c * x - s * y + 0.1;
    m.mesh.x[2 * n + 1] = s * x + c * y + 0.3;
  }
  m.contacts.clear();
  contact::InterfaceSpec sp;
  sp.body_a = 0;
  sp.body_b = 1;
  sp.tolerance = 1e-6;
  sp.law = {1e5, 80.0, 100.0, 0.969, 1.719, 2.284, contact::MixedMode::benzeggagh_kenane};
  m.interfaces.push_back(sp);
  solver::ExplicitSolver solver(m);
  double worst = 0, c0 = -1;
  for (int i = 0; i < 2000; ++i)
  {
    solver.step();
    if (c0 < 0)
      c0 = solver.energies().contact;
    worst = std::max(worst, solver.energies().error());
  }
  std::printf("bond energy at t = 0: %.3e N mm; largest energy error over 2000 steps %.3e; "
              "kinetic at the end %.3e N mm\n",
              c0, worst, solver.energies().kinetic);
  EXPECT_LT(worst, 1e-12); // measured 1.6e-14 (round-off of the balance over the round-off scale)
}

// Bodies that overlap at t = 0 are refused before the run (their contacts
// would start with energy that the audit counts in E0, unseen); bodies that
// only touch start with none.
TEST(Contact, BodiesOverlappingAtTheStartAreRefused)
{
  const auto mat = test::isotropic(70000, 0.3, 2.7e-9);
  const contact::ContactLaw law{1e6, 0.0, 0.0};
  auto touching = two_bodies(mesh::make_rectangle(2, 1, 4, 2), mesh::make_rectangle(2, 1, 5, 2),
                             0.0, 1.0, mat, law);
  EXPECT_NO_THROW(solver::ExplicitSolver{touching});
  auto overlapping = two_bodies(mesh::make_rectangle(2, 1, 4, 2), mesh::make_rectangle(2, 1, 5, 2),
                                0.0, 0.9, mat, law);
  try
  {
    solver::ExplicitSolver s(overlapping);
    ADD_FAILURE() << "overlapping bodies were accepted";
  }
  catch (const InputError& e)
  {
    const std::string w = e.what();
    std::printf("%s\n", w.c_str());
    EXPECT_NE(w.find("the bodies overlap at t = 0"), std::string::npos) << w;
  }
}
