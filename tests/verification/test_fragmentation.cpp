// Fragmentation of an expanding ring (the Mott problem): a unidirectional
// T300/1034-C ring given a uniform radial velocity stretches in hoop
// tension, cracks where the hoop stress runs across its fibres, and breaks
// into fragments that fly apart and may touch again (self-contact with
// friction). Checks: no element inverts, mass and momentum are conserved
// through every topology change, the energy audit closes, several
// fragments form; the fragment count is compared with Grady's
// energy-balance estimate, which holds for a ring cracking everywhere
// (here only the arcs whose hoop direction lies across the fibres can
// crack in the time of the run).
#include "solver/explicit_solver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <vector>

#include "crack_dump.h"
#include "model_builder.h"

using namespace fdem;

namespace
{
/// An annulus of nt x nr quadrilaterals, each cut in two triangles
/// (alternating diagonals), closed around.
mesh::Mesh ring_mesh(double r_in, double r_out, int nt, int nr)
{
  mesh::Mesh m;
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j <= nr; ++j)
    {
      const double th = 2 * std::numbers::pi * i / nt;
      const double r = r_in + (r_out - r_in) * j / nr;
      m.x.push_back(r * std::cos(th));
      m.x.push_back(r * std::sin(th));
    }
  auto id = [&](int i, int j) { return static_cast<std::int32_t>((i % nt) * (nr + 1) + j); };
  mesh::PhysicalGroup domain{"domain", 2, {}, {}, {}};
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < nr; ++j)
    {
      const auto a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      // Counter-clockwise: a -> d runs outwards, a -> b around.
      if ((i + j) % 2 == 0)
        m.cells.insert(m.cells.end(), {a, c, b, a, d, c});
      else
        m.cells.insert(m.cells.end(), {a, d, b, b, d, c});
      domain.cells.push_back(static_cast<std::int32_t>(m.cells.size() / 3 - 2));
      domain.cells.push_back(static_cast<std::int32_t>(m.cells.size() / 3 - 1));
    }
  m.groups.push_back(domain);
  m.source = "ring";
  return m;
}
} // namespace

// Tolerances: mass to round-off (1e-12 relative: sums of ~10^4 terms);
// momentum 1e-12 of sum m |v| (the issue's); energy error below 2% (the
// issue's; the penalty contact of the fragments adds a part in 10^3);
// det F > 0 everywhere, at every output station.
TEST(Fragmentation, ExpandingRingBreaksIntoFragments)
{
  const double r_in = 18, r_out = 20, v0 = 5e4; // mm, mm/s (50 m/s)
  const int nt = 240, nr = 4;                   // 0.5 mm cells
  const double Gf_matrix = 1.5, Gf_fibre = 40;  // N/mm
  const auto mat = test::t300();
  auto m = test::model_on(ring_mesh(r_in, r_out, nt, nr), mat, 0.0);
  auto& f = m.sections[0].failure;
  f.enabled = true;
  f.strengths.Xt = 1730, f.strengths.Xc = 1380, f.strengths.Yt = 66.5, f.strengths.Yc = 26.8;
  f.strengths.S12 = 133.7;
  f.angle_deg = 0;
  f.Qm = material::plane_stress_stiffness(mat);
  f.E1 = mat.E1, f.E2 = mat.E2, f.G12 = mat.G12;
  f.Gf_fibre = Gf_fibre, f.Gf_matrix = Gf_matrix;
  f.crack = mesh::CrackMethod::split;
  m.contacts.push_back({0, 0, contact::ContactLaw{5e4, 5e4, 0.3}});
  m.finite_strain = true;
  for (std::int32_t n = 0; n < m.mesh.num_nodes(); ++n)
  {
    const double x = m.mesh.x[2 * n], y = m.mesh.x[2 * n + 1], r = std::hypot(x, y);
    m.initial_velocity[2 * n] = v0 * x / r;
    m.initial_velocity[2 * n + 1] = v0 * y / r;
  }
  solver::ExplicitSolver s(m);
  const double mass0 = s.total_mass();
  const double t_end = 30e-6;
  double worst_p = 0, worst_mass = 0, min_J = 1e300;
  std::vector<std::array<double, 3>> history; // t, fragments, cracks
  double next = 0;
  while (s.station_time() < t_end)
  {
    s.step(t_end);
    if (!s.material_failure().empty())
      test::dump_cracks(s, "ring_failed");
    ASSERT_TRUE(s.material_failure().empty()) << s.material_failure();
    if (s.station_time() < next)
      continue;
    next += t_end / 100;
    // Momentum relative to sum m |v| (the total is zero by symmetry).
    const auto p = s.momentum();
    double scale = 0;
    for (std::size_t i = 0; i < s.velocity().size(); ++i)
      scale += s.nodal_mass()[i] * std::abs(s.velocity()[i]);
    worst_p = std::max(worst_p, std::hypot(p[0], p[1]) / scale);
    worst_mass = std::max(worst_mass, std::abs(s.total_mass() - mass0) / mass0);
    min_J = std::min(min_J, s.elements().min_jacobian(s.displacement()));
    history.push_back({s.station_time(), double(s.fragments()), double(s.crack_stats().cracks)});
  }
  test::dump_cracks(s, "ring");
  const auto& cs = s.crack_stats();
  // Fragments holding at least 1% of the mass (the rest is debris: cells
  // cut free when deformed beyond use, and small chips).
  std::vector<double> frag_volume(static_cast<std::size_t>(s.fragments()), 0.0);
  double volume = 0;
  for (std::int32_t c = 0; c < s.elements().size(); ++c)
  {
    frag_volume[s.fragment_of_cell()[c]] += s.elements().volume(c);
    volume += s.elements().volume(c);
  }
  const auto large = std::count_if(frag_volume.begin(), frag_volume.end(),
                                   [&](double v) { return v > 0.01 * volume; });
  // Grady (1982): fragment size (24 Gf / (rho edot^2))^(1/3) at the strain
  // rate edot = v0 / R of the mean radius.
  const double R = 0.5 * (r_in + r_out), edot = v0 / R;
  const double s_grady = std::cbrt(24 * Gf_matrix / (mat.rho * edot * edot));
  const double n_grady = 2 * std::numbers::pi * R / s_grady;
  std::printf("expanding ring: %d fragments, %ld with more than 1%% of the mass (Grady estimate "
              "for a ring cracking all round: %.1f); %ld cracks (%ld through elements, %ld along "
              "edges, %ld refused), %ld elements detached, %ld opened (%ld in a crack's wake), %ld "
              "separated nodes; %zu cells\n",
              s.fragments(), static_cast<long>(large), n_grady, cs.cracks, cs.splits,
              cs.along_edges, cs.refused, cs.detached, cs.opened, cs.wake, cs.separated_nodes,
              s.cells().size() / 3);
  const auto& e = s.energies();
  std::printf("energy: initial %.4g, kinetic %.4g, strain %.4g, contact %.4g, plastic %.4g, "
              "friction %.4g, topology %.4g mJ; error %.2e; momentum %.1e, mass %.1e, min det F "
              "%.3f\n",
              e.initial, e.kinetic, e.strain, e.contact, e.plastic, e.friction, e.topology,
              e.error(), worst_p, worst_mass, min_J);
  EXPECT_GE(large, 4);
  EXPECT_GT(min_J, 0.0);
  EXPECT_LT(e.error(), 0.02);
  EXPECT_LT(worst_p, 1e-12);
  EXPECT_LT(worst_mass, 1e-12);
  EXPECT_EQ(cs.refused, 0);
  // The fragment history, for a look (build/verification/ring_fragments.csv).
  if (const char* out = std::getenv("FDEM_VERIFICATION_OUT"))
  {
    std::filesystem::create_directories(out);
    std::ofstream csv(std::filesystem::path(out) / "ring_fragments.csv");
    csv << "time,fragments,cracks\n";
    for (const auto& h : history)
      csv << h[0] << "," << h[1] << "," << h[2] << "\n";
  }
}
