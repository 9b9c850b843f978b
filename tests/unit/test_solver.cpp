// Unit and conservation tests of the explicit solver on models built in code.
#include "element/block_schedule.h"
#include "solver/explicit_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <set>

#include "energy_audit.h"
#include "model_builder.h"

using namespace fdem;

namespace
{
/// The material state of the elastic element sets here (empty: no failure law).
element::MaterialState no_state;
} // namespace

namespace
{
double max_abs(std::span<const double> v)
{
  double m = 0;
  for (double x : v)
    m = std::max(m, std::abs(x));
  return m;
}
} // namespace

TEST(BlockSchedule, BlocksOfOneColourShareNoNode)
{
  auto mesh = mesh::make_rectangle(10, 3, 80, 24);
  mesh::reorder_for_locality(mesh);
  const auto s = element::make_block_schedule(mesh.cells, 3, mesh.num_nodes(), 64);
  std::vector<int> seen(mesh.num_cells(), 0);
  for (int c = 0; c < s.num_colours(); ++c)
  {
    std::set<std::int32_t> nodes;
    std::size_t count = 0;
    for (int i = s.colour_offsets[c]; i < s.colour_offsets[c + 1]; ++i)
    {
      std::set<std::int32_t> block_nodes;
      const int b = s.blocks[i];
      for (int e = b * 64; e < std::min(mesh.num_cells(), (b + 1) * 64); ++e)
      {
        ++seen[e];
        for (int k = 0; k < 3; ++k)
          block_nodes.insert(mesh.cells[3 * e + k]);
      }
      count += block_nodes.size();
      nodes.insert(block_nodes.begin(), block_nodes.end());
    }
    EXPECT_EQ(nodes.size(), count) << "colour " << c << " has blocks sharing a node";
  }
  for (int v : seen)
    ASSERT_EQ(v, 1);
  EXPECT_LE(s.num_colours(), 8);
}

// Patch test (static): a linear displacement field gives the exact uniform
// (Green-Lagrange) strain and (Cauchy) stress in every element of an
// irregular mesh, and zero internal force at every interior node (to
// round-off: 1e-10 relative).
TEST(PatchTest, UniformStrainIsExactOnIrregularMesh)
{
  auto mesh = mesh::make_rectangle(2, 1, 12, 7);
  test::perturb_interior(mesh, 0.05);
  auto model = test::model_on(mesh, test::t300(), 30.0, 2.0);
  solver::ExplicitSolver s(model);
  const auto& el = s.elements();
  const auto x = s.coordinates();
  const double exx = 1e-3, eyy = -4e-4, gxy = 6e-4;
  std::vector<double> u(x.size());
  for (std::size_t n = 0; n < x.size() / 2; ++n)
  {
    u[2 * n] = exx * x[2 * n] + 0.5 * gxy * x[2 * n + 1];
    u[2 * n + 1] = eyy * x[2 * n + 1] + 0.5 * gxy * x[2 * n];
  }
  std::vector<double> eps(3 * el.size()), sig(3 * el.size()), f(u.size(), 0.0);
  el.strain_stress(u, eps, sig);
  // Expected: H = du/dX is uniform, E = (H + H^T + H^T H) / 2, S = Q E,
  // sigma = F S F^T / J (the element is total Lagrangian).
  const double H[2][2] = {{exx, 0.5 * gxy}, {0.5 * gxy, eyy}};
  double E[2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      E[i][j] = 0.5 * (H[i][j] + H[j][i] + H[0][i] * H[0][j] + H[1][i] * H[1][j]);
  const auto& Q = model.sections[0].Q;
  const double Sv[3] = {Q[0] * E[0][0] + Q[1] * E[1][1] + Q[2] * 2 * E[0][1],
                        Q[3] * E[0][0] + Q[4] * E[1][1] + Q[5] * 2 * E[0][1],
                        Q[6] * E[0][0] + Q[7] * E[1][1] + Q[8] * 2 * E[0][1]};
  const double S[2][2] = {{Sv[0], Sv[2]}, {Sv[2], Sv[1]}};
  const double F[2][2] = {{1 + H[0][0], H[0][1]}, {H[1][0], 1 + H[1][1]}};
  const double J = F[0][0] * F[1][1] - F[0][1] * F[1][0];
  double sg[2][2] = {{0, 0}, {0, 0}};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k)
        for (int l = 0; l < 2; ++l)
          sg[i][j] += F[i][k] * S[k][l] * F[j][l] / J;
  const double smax = std::max({std::abs(sg[0][0]), std::abs(sg[1][1]), std::abs(sg[0][1])});
  for (std::int32_t e = 0; e < el.size(); ++e)
  {
    ASSERT_NEAR(eps[3 * e], E[0][0], 1e-10 * exx);
    ASSERT_NEAR(eps[3 * e + 1], E[1][1], 1e-10 * exx);
    ASSERT_NEAR(eps[3 * e + 2], E[0][1], 1e-10 * exx);
    ASSERT_NEAR(sig[3 * e], sg[0][0], 1e-10 * smax);
    ASSERT_NEAR(sig[3 * e + 1], sg[1][1], 1e-10 * smax);
    ASSERT_NEAR(sig[3 * e + 2], sg[0][1], 1e-10 * smax);
  }
  double e_dummy = 0;
  el.add_internal_forces(no_state, u, f, false, std::span<double>(&e_dummy, 1));
  const double fscale = max_abs(f);
  std::set<std::int32_t> boundary;
  for (const char* g : {"left", "right", "bottom", "top"})
    for (auto n : model.mesh.find_group(g)->nodes)
      boundary.insert(n);
  int interior = 0;
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
    if (!boundary.contains(n))
    {
      ++interior;
      ASSERT_LT(std::abs(f[2 * n]), 1e-10 * fscale) << "node " << n;
      ASSERT_LT(std::abs(f[2 * n + 1]), 1e-10 * fscale) << "node " << n;
    }
  EXPECT_GT(interior, 50);
}

// Patch test (dynamic): with a linear velocity field prescribed on the
// boundary and given initially everywhere, the interior stays on the linear
// field u = t * L x through the time integration (interior forces vanish).
TEST(PatchTest, UniformStrainRateIsReproducedInTime)
{
  auto mesh = mesh::make_rectangle(2, 1, 12, 7);
  test::perturb_interior(mesh, 0.05);
  auto model = test::model_on(mesh, test::isotropic(70000, 0.33, 2.7e-9));
  const double L[2][2] = {{2.0, 0.7}, {0.3, -1.0}}; // velocity gradient, 1/s
  auto vel = [&](double x, double y, int d) { return L[d][0] * x + L[d][1] * y; };
  std::set<std::int32_t> boundary;
  for (const char* g : {"left", "right", "bottom", "top"})
    for (auto n : model.mesh.find_group(g)->nodes)
      boundary.insert(n);
  for (std::int32_t n = 0; n < model.mesh.num_nodes(); ++n)
    for (int d = 0; d < 2; ++d)
    {
      const double v = vel(model.mesh.x[2 * n], model.mesh.x[2 * n + 1], d);
      model.initial_velocity[2 * n + d] = v;
      if (boundary.contains(n))
        model.constraints.push_back({2 * n + d, model::ConstraintKind::velocity, v, 0, "edge"});
    }
  solver::ExplicitSolver s(model);
  test::EnergyAudit audit;
  for (int i = 0; i < 500; ++i)
  {
    s.step();
    audit.sample(s);
  }
  std::vector<double> u(s.displacement().size());
  s.displacement_at_station(u);
  const double t = s.station_time();
  double err = 0, scale = 0;
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
    for (int d = 0; d < 2; ++d)
    {
      const double ex = t * vel(s.coordinates()[2 * n], s.coordinates()[2 * n + 1], d);
      err = std::max(err, std::abs(u[2 * n + d] - ex));
      scale = std::max(scale, std::abs(ex));
    }
  EXPECT_LT(err, 1e-10 * scale);
  // The work of the prescribed motion equals the strain + kinetic energy
  // gained: 2.5e-10 over the run (measured 7.7e-11; the trapezoidal work is
  // exact for a force linear in u, what remains is the Green-Lagrange
  // stress's O(strain) nonlinearity at strains of 1e-5).
  std::printf("dynamic patch test: displacement error %.2e of %.2e; energy error max %.2e (end "
              "%.2e)\n",
              err, scale, audit.max(), s.energies().error());
  EXPECT_LT(audit.max(), 2.5e-10);
}

// The automatic step uses the exact element bound 2 / omega_e, which the
// element eigenvalue inequality proves is below the assembled mesh's limit
// 2 / omega_max. omega_max of the whole mesh by power iteration on M^-1 K.
TEST(StableStep, ElementBoundIsBelowTheMeshLimitAndTight)
{
  for (double angle : {0.0, 45.0})
  {
    auto mesh = mesh::make_rectangle(1, 0.5, 10, 6);
    test::perturb_interior(mesh, 0.02, 7);
    auto model = test::model_on(mesh, test::t300(), angle);
    solver::ExplicitSolver s(model);
    const auto& el = s.elements();
    const auto m = s.nodal_mass();
    std::vector<double> x(m.size()), y(m.size());
    for (std::size_t i = 0; i < x.size(); ++i)
      x[i] = std::sin(1.0 + 7.3 * static_cast<double>(i));
    double lambda = 0;
    for (int it = 0; it < 3000; ++it)
    {
      // K x by a tiny displacement (the element is geometrically nonlinear).
      constexpr double eps = 1e-9;
      std::vector<double> xe(x.size());
      for (std::size_t i = 0; i < x.size(); ++i)
        xe[i] = eps * x[i];
      std::fill(y.begin(), y.end(), 0.0);
      double e = 0;
      el.add_internal_forces(no_state, xe, y, false, std::span<double>(&e, 1));
      for (auto& yi : y)
        yi /= eps;
      double num = 0, den = 0;
      for (std::size_t i = 0; i < x.size(); ++i)
      {
        y[i] /= m[i];
        num += x[i] * m[i] * y[i];
        den += x[i] * m[i] * x[i];
      }
      lambda = num / den;
      const double nrm = std::sqrt(std::inner_product(y.begin(), y.end(), y.begin(), 0.0));
      for (std::size_t i = 0; i < x.size(); ++i)
        x[i] = y[i] / nrm;
    }
    const double dt_mesh = 2 / std::sqrt(lambda);
    const double dt_elem = s.stable_step().dt;
    EXPECT_LE(dt_elem, dt_mesh * (1 + 1e-6)) << "angle " << angle;
    EXPECT_GT(dt_elem, 0.5 * dt_mesh) << "angle " << angle;
    std::printf("angle %g: element bound %.4e s, mesh limit %.4e s (ratio %.3f), classic h/c "
                "estimate %.4e s\n",
                angle, dt_elem, dt_mesh, dt_elem / dt_mesh,
                s.stable_step().min_altitude / s.stable_step().wave_speed);
  }
}

// Results must not depend on the thread count: block colouring fixes the
// order in which every node receives its element contributions.
TEST(Threads, OneAndTwoThreadsGiveTheSameDisplacements)
{
  auto mesh = mesh::make_rectangle(20, 4, 100, 20);
  test::perturb_interior(mesh, 0.05);
  auto model = test::model_on(mesh, test::t300(), 30.0);
  test::fix_group(model, "left", 0);
  test::fix_group(model, "left", 1);
  model.functions.emplace_back("pulse", std::vector<double>{0, 2e-6, 4e-6},
                               std::vector<double>{0, 1, 0});
  for (auto n : model.mesh.find_group("right")->nodes)
    model.loads.push_back({2 * n + 1, -10.0, 1});
  std::vector<std::vector<double>> results;
  for (int threads : {1, 2})
  {
    solver::ExplicitSolver s(model, threads);
    for (int i = 0; i < 400; ++i)
      s.step();
    results.emplace_back(s.displacement().begin(), s.displacement().end());
  }
  const double scale = max_abs(results[0]);
  ASSERT_GT(scale, 0);
  double diff = 0;
  for (std::size_t i = 0; i < results[0].size(); ++i)
    diff = std::max(diff, std::abs(results[0][i] - results[1][i]));
  EXPECT_LE(diff, 1e-12 * scale);
}

// Energy with mass-proportional damping: the free vibration decays and the
// audit K + S + D = E0 closes (the damping loss is booked as dissipated):
// 1e-3 over the run (measured 3.3e-4 at station 100, where the audit
// starts, 1.6e-7 at the end: the damping work is integrated at first order
// in the lagged velocity, so its error is largest while the damping power
// is).
TEST(Damping, DissipationClosesTheEnergyBalance)
{
  auto model = test::model_on(mesh::make_rectangle(10, 1, 40, 4), test::t300());
  test::fix_group(model, "left", 0);
  test::fix_group(model, "left", 1);
  for (std::int32_t n = 0; n < model.mesh.num_nodes(); ++n)
    model.initial_velocity[2 * n + 1] = 1000.0 * model.mesh.x[2 * n] / 10.0;
  model.mass_damping = 2e4; // 1/s
  solver::ExplicitSolver s(model);
  const double e0 = s.energies().initial;
  test::EnergyAudit audit;
  for (int i = 0; i < 20000; ++i)
  {
    s.step();
    audit.sample(s);
  }
  const auto& e = s.energies();
  std::printf("damping: dissipated %.3e of %.3e; energy error max %.2e at %.3e s (end %.2e)\n",
              e.dissipated, e0, audit.max(), audit.at_time(), e.error());
  EXPECT_GT(e.dissipated, 0.5 * e0);
  EXPECT_LT(audit.max(), 1e-3);
}

// A topology change mid-run (one cell split at its centroid) changes the
// stable step; mass is conserved exactly, momentum to round-off, and the
// energy audit stays closed through the change: 1e-3 over the run
// (measured 3.1e-4 at worst, 1.1e-5 at the end).
TEST(VariableStep, SplittingACellMidRunKeepsEnergyAndMomentum)
{
  auto mesh = mesh::make_rectangle(10, 2, 30, 6);
  test::perturb_interior(mesh, 0.05);
  auto model = test::model_on(mesh, test::t300(), 0.0, 1.0);
  // Free flight plus vibration: a non-uniform initial velocity, no supports.
  for (std::int32_t n = 0; n < model.mesh.num_nodes(); ++n)
  {
    model.initial_velocity[2 * n] = 300.0;
    model.initial_velocity[2 * n + 1] = 500.0 * std::sin(model.mesh.x[2 * n] / 3.0);
  }
  solver::ExplicitSolver s(model);
  const double m0 = s.total_mass();
  test::EnergyAudit audit;
  for (int i = 0; i < 2000; ++i)
  {
    s.step();
    audit.sample(s);
  }
  const double dt_before = s.next_dt();
  const auto p_before = s.momentum();
  // Split the element with the largest area several times: each split makes
  // much smaller elements, so the stable step must drop.
  std::int32_t big = 0;
  for (std::int32_t e = 1; e < s.elements().size(); ++e)
    if (s.elements().volume(e) > s.elements().volume(big))
      big = e;
  s.split_cell_at_centroid(big);
  s.split_cell_at_centroid(big);
  s.split_cell_at_centroid(big);
  const auto p_after = s.momentum();
  EXPECT_DOUBLE_EQ(s.total_mass(), m0) << "mass must be conserved exactly";
  EXPECT_NEAR(p_after[0], p_before[0], 1e-12 * std::abs(p_before[0]));
  EXPECT_NEAR(p_after[1], p_before[1], 1e-12 * std::hypot(p_before[0], p_before[1]));
  EXPECT_LT(s.next_dt(), 0.7 * dt_before);
  for (int i = 0; i < 4000; ++i)
  {
    s.step();
    audit.sample(s);
  }
  EXPECT_LT(audit.max(), 1e-3);
  EXPECT_NEAR(s.momentum()[0], p_before[0], 1e-10 * std::abs(p_before[0]));
  std::printf("dt %.4e -> %.4e s; energy error over %ld steps max %.2e at %.3e s (end %.2e); "
              "booked lumping loss %.3e of %.3e\n",
              dt_before, s.next_dt(), s.step_count(), audit.max(), audit.at_time(),
              s.energies().error(), s.energies().topology, s.energies().initial);
}

// External work through a prescribed velocity (reaction work) and loads:
// the audit closes to 3e-4 over the run (measured 8.9e-5 at station 100,
// while the ramps start, 9e-8 at the end).
TEST(EnergyAudit, ReactionAndLoadWorkBalanceTheEnergy)
{
  auto model = test::model_on(mesh::make_rectangle(20, 1, 80, 4), test::t300());
  test::fix_group(model, "left", 0);
  test::fix_group(model, "left", 1);
  model.functions.emplace_back("ramp", std::vector<double>{0, 5e-6, 1e-5},
                               std::vector<double>{0, 1, 1});
  for (auto n : model.mesh.find_group("right")->nodes)
    model.constraints.push_back({2 * n, model::ConstraintKind::velocity, 500.0, 1, "right"});
  for (auto n : model.mesh.find_group("top")->nodes)
    model.loads.push_back({2 * n + 1, -1.0, 1});
  solver::ExplicitSolver s(model);
  test::EnergyAudit audit;
  while (s.station_time() < 3e-5)
  {
    s.step();
    audit.sample(s);
  }
  std::printf("reaction and load work %.4e N mm in %ld steps; energy error max %.2e at %.3e s "
              "(end %.2e)\n",
              s.energies().external_work, s.step_count(), audit.max(), audit.at_time(),
              s.energies().error());
  EXPECT_GT(s.energies().external_work, 0);
  EXPECT_LT(audit.max(), 3e-4);
}

// Objectivity: a rigid rotation by 30 degrees gives no strain and no stress
// with the total Lagrangian ("finite") triangles (to round-off), and a
// spurious stress of order E theta^2 with small-strain kinematics.
TEST(Kinematics, RigidRotationIsStressFreeOnlyWithFiniteKinematics)
{
  for (bool finite : {true, false})
  {
    auto model = test::model_on(mesh::make_rectangle(2, 1, 8, 4), test::t300(), 20.0);
    model.finite_strain = finite;
    solver::ExplicitSolver s(model);
    const auto x = s.coordinates();
    const double th = 30.0 * 3.14159265358979323846 / 180.0;
    std::vector<double> u(x.size());
    for (std::size_t n = 0; n < x.size() / 2; ++n)
    {
      const double X = x[2 * n], Y = x[2 * n + 1];
      u[2 * n] = std::cos(th) * X - std::sin(th) * Y - X;
      u[2 * n + 1] = std::sin(th) * X + std::cos(th) * Y - Y;
    }
    const auto& el = s.elements();
    std::vector<double> eps(3 * el.size()), sig(3 * el.size()), f(u.size(), 0.0);
    el.strain_stress(u, eps, sig);
    double e = 0;
    el.add_internal_forces(no_state, u, f, false, std::span<double>(&e, 1));
    const double smax = max_abs(sig), fmax = max_abs(f);
    const double scale = model.sections[0].Q[0]; // MPa
    if (finite)
    {
      EXPECT_LT(smax, 1e-12 * scale);
      EXPECT_LT(max_abs(eps), 1e-14);
      EXPECT_LT(fmax, 1e-12 * scale);
    }
    else
      EXPECT_GT(smax, 1e-2 * scale); // theta^2 / 2 = 0.137 of strain
  }
}

// The energy error is relative to the energy put in or the largest
// mechanical energy, and never to less than the round-off scale: a model at
// rest (every term round-off) has no error (it was 1e272 at station 0 when
// round-off was divided by a tiny floor, and 1 when it was divided by
// itself).
TEST(EnergyAudit, ErrorOfAModelAtRestIsRelativeToTheRoundoffScale)
{
  solver::Energies e;
  EXPECT_EQ(e.error(), 0.0) << "all terms 0";
  e.roundoff = 1e-8;
  e.strain = 3e-30; // round-off, nothing put in yet
  e.dissipated = 1e-30;
  EXPECT_NEAR(e.error(), 4e-22, 1e-34);
  e.peak = 1e-6; // once there is a peak above it, relative to the peak
  EXPECT_NEAR(e.error(), 4e-24, 1e-36);
  e = {};
  e.roundoff = 1e-8;
  e.external_work = 10, e.kinetic = 6, e.strain = 3.9; // a running model
  EXPECT_NEAR(e.error(), 0.01, 1e-12);
}

// One element set per model, of the model's dimension, behind the
// ElementSet interface: the concrete-type accessors refuse the other
// dimension (they are casts, not a second set), and the interface's
// failure part answers for a set without a failure law.
TEST(ElementSets, TheSolverHoldsOneSetOfTheModelsDimension)
{
  EXPECT_THROW(element::ElementSet::make(1), std::invalid_argument);
  {
    auto model = test::model_on(mesh::make_rectangle(4, 2, 4, 2), test::t300(), 0.0);
    solver::ExplicitSolver s(model);
    EXPECT_EQ(s.element_set().dim(), 2);
    EXPECT_EQ(s.element_set().size(), 16);
    EXPECT_EQ(&s.element_set(), static_cast<const element::ElementSet*>(&s.elements()));
    EXPECT_THROW(s.solids(), std::logic_error);
    EXPECT_FALSE(s.element_set().has_failure());
    EXPECT_EQ(s.element_set().law_name(), nullptr);
  }
  {
    auto model = test::model_on(mesh::make_box(2, 1, 1, 2, 1, 1, mesh::CellType::hexahedron8),
                                test::t300(), 0.0);
    solver::ExplicitSolver s(model);
    EXPECT_EQ(s.element_set().dim(), 3);
    EXPECT_EQ(s.element_set().size(), 2);
    EXPECT_EQ(&s.element_set(), static_cast<const element::ElementSet*>(&s.solids()));
    EXPECT_THROW(s.elements(), std::logic_error);
    double v = 0;
    for (std::int32_t c = 0; c < 2; ++c)
      v += s.element_set().volume(c);
    EXPECT_NEAR(v, 2.0, 1e-12); // the box's volume
  }
}
