// Mesh objectivity of the crack band (paper eqs 19-21): a ply bar pulled
// across its fibres to failure on three meshes (cells 1:2:4) dissipates G_f
// times the crack area on each, and the load-displacement curves agree.
#include "solver/explicit_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "crack_dump.h"
#include "energy_audit.h"
#include "model_builder.h"

using namespace fdem;

namespace
{
struct Result
{
  double plastic = 0, abrupt = 0;                  ///< the law's dissipation, the abrupt release
  double energy_error = 0, final_energy_error = 0; ///< largest over the run, at its end
  long failed = 0, steps = 0;
  std::vector<double> u, load; ///< end displacement, reaction
};

/// A T300 bar 8 x 1 mm, fibres along y (90 deg), pulled along x at its
/// right end; the column of cells just left of x = 4 is 2% weaker, so the
/// crack forms there (a vertical matrix crack, area 1 mm x thickness 1).
/// Cells h x h.
Result pull(double h)
{
  const double L = 8, H = 1, Gf = 2.0, v = 500;
  const int nx = static_cast<int>(std::lround(L / h)), ny = static_cast<int>(std::lround(H / h));
  auto mesh = mesh::make_rectangle(L, H, nx, ny);
  const auto mat = test::t300();
  auto m = test::model_on(std::move(mesh), mat, 90.0);
  m.finite_strain = false;
  auto failure = [&](double scale)
  {
    element::SectionFailure f;
    f.enabled = true;
    f.strengths.Xt = 1730 * scale, f.strengths.Xc = 1380 * scale;
    f.strengths.Yt = 66.5 * scale, f.strengths.Yc = 26.8 * scale, f.strengths.S12 = 133.7 * scale;
    f.angle_deg = 90;
    f.Qm = material::plane_stress_stiffness(mat);
    f.E1 = mat.E1, f.E2 = mat.E2, f.G12 = mat.G12;
    f.Gf_fibre = 40, f.Gf_matrix = Gf;
    return f;
  };
  m.sections[0].failure = failure(1.0);
  auto weak = m.sections[0];
  weak.name = "weak";
  weak.failure = failure(0.98);
  m.sections.push_back(weak);
  for (std::int32_t c = 0; c < m.mesh.num_cells(); ++c)
  {
    double xc = 0;
    for (int k = 0; k < 3; ++k)
      xc += m.mesh.x[2 * m.mesh.cells[3 * c + k]] / 3;
    if (xc > 4 - h && xc < 4)
      m.section_of_cell[c] = 1;
  }
  test::fix_group(m, "left", 0);
  m.constraints.push_back({2 * m.mesh.find_group("left")->nodes.front() + 1,
                           model::ConstraintKind::fixed, 0.0, 0, "left"});
  const double ramp = 2e-5;
  m.functions.emplace_back("ramp", std::vector<double>{0, ramp}, std::vector<double>{0, 1});
  std::vector<std::size_t> right;
  for (auto n : m.mesh.find_group("right")->nodes)
  {
    right.push_back(m.constraints.size());
    m.constraints.push_back({2 * n, model::ConstraintKind::velocity, v, 1, "right"});
  }
  m.mass_damping = 2e4;
  solver::ExplicitSolver s(m);
  const auto probe = m.mesh.find_group("right")->nodes.front();
  Result r;
  const double t_end = 0.14 / v + 0.5 * ramp; // 0.14 mm: past full separation
  double next = 0;
  test::EnergyAudit audit;
  while (s.station_time() < t_end)
  {
    s.step(t_end);
    audit.sample(s);
    if (s.station_time() < next)
      continue;
    next += t_end / 500;
    double P = 0;
    for (auto i : right)
      P += s.reactions()[i];
    r.u.push_back(s.displacement_at_station(2 * static_cast<std::size_t>(s.current_node(probe))));
    r.load.push_back(P);
  }
  test::dump_cracks(s, "crack_band_" + std::to_string(nx));
  std::printf("cracks %ld (split %ld, along edges %ld, refused %ld), opened %ld, %d fragments\n",
              s.crack_stats().cracks, s.crack_stats().splits, s.crack_stats().along_edges,
              s.crack_stats().refused, s.crack_stats().opened, s.fragments());
  r.plastic = s.energies().plastic;
  r.abrupt = s.energies().abrupt_release;
  r.energy_error = audit.max();
  r.final_energy_error = s.energies().error();
  r.steps = s.step_count();
  for (auto f : s.material_state().failed)
    r.failed += f;
  EXPECT_TRUE(s.material_failure().empty()) << s.material_failure();
  return r;
}

double load_at(const Result& r, double u)
{
  for (std::size_t i = 1; i < r.u.size(); ++i)
    if (r.u[i] >= u)
    {
      const double w = (u - r.u[i - 1]) / (r.u[i] - r.u[i - 1]);
      return r.load[i - 1] + w * (r.load[i] - r.load[i - 1]);
    }
  return r.load.back();
}
} // namespace

// Tolerances, 3 x the measured on the worst mesh unless stated:
// - the softening law's dissipation (energies().plastic) within 2e-5 of
//   Gf x crack area on every mesh (measured 1 - 7.3e-6, 1 - 5.7e-7,
//   1 - 6e-9; the issue asked for 5%); what a point that fails within its
//   last step holds beyond the law is booked apart (abrupt_release):
//   below 2e-4 Gf A (measured 6.1e-5, 1.5e-5, 1.2e-6);
// - the load-displacement curves within 5% of the peak load of the finest
//   (the issue's; measured 1.5%) at 0.03 ... 0.06 mm (before the peak, on
//   the softening branch and at separation); after it the halves are
//   apart and ring about zero: |load| below 15% of the peak at 0.07 ...
//   0.12 mm (measured 5.7%);
// - the energy audit over the run below 3 x the measured of each mesh.
TEST(CrackBand, DissipationAndResponseAreMeshObjective)
{
  const double Gf = 2.0, area = 1.0 * 1.0;
  const double measured_energy_error[] = {2.06e-4, 1.22e-4, 7.90e-5};
  std::vector<Result> rs;
  for (const double h : {0.25, 0.125, 0.0625})
  {
    rs.push_back(pull(h));
    const auto& r = rs.back();
    double peak = 0;
    for (double p : r.load)
      peak = std::max(peak, p);
    std::printf("h = %.4f mm: %ld steps, %ld failed elements, plastic %.5f N mm = Gf A (1 %+.2e), "
                "abrupt release %.3e Gf A, peak load %.3f N, energy error max %.2e (end %.2e)\n",
                h, r.steps, r.failed, r.plastic, r.plastic / (Gf * area) - 1,
                r.abrupt / (Gf * area), peak, r.energy_error, r.final_energy_error);
    EXPECT_NEAR(r.plastic / (Gf * area), 1.0, 2e-5) << "h = " << h;
    EXPECT_LT(r.abrupt / (Gf * area), 2e-4) << "h = " << h;
    EXPECT_LT(r.energy_error, 3 * measured_energy_error[rs.size() - 1]) << "h = " << h;
  }
  double peak = 0;
  for (double p : rs.back().load)
    peak = std::max(peak, p);
  double worst_curve = 0, worst_ringing = 0;
  for (int i = 3; i <= 12; ++i)
  {
    const double u = 0.01 * i;
    const double ref = load_at(rs.back(), u);
    std::printf("u = %.3f mm: load %.3f  %.3f  %.3f N\n", u, load_at(rs[0], u), load_at(rs[1], u),
                ref);
    if (i <= 6)
      for (int k = 0; k < 2; ++k)
      {
        worst_curve = std::max(worst_curve, std::abs(load_at(rs[k], u) - ref) / peak);
        EXPECT_NEAR(load_at(rs[k], u), ref, 0.05 * peak) << "u = " << u << ", mesh " << k;
      }
    else
      for (int k = 0; k < 3; ++k)
      {
        worst_ringing = std::max(worst_ringing, std::abs(load_at(rs[k], u)) / peak);
        EXPECT_LT(std::abs(load_at(rs[k], u)), 0.15 * peak) << "u = " << u << ", mesh " << k;
      }
  }
  std::printf("curves: worst difference from the finest %.2f%% of the peak up to 0.06 mm; after "
              "separation |load| up to %.2f%% of the peak\n",
              100 * worst_curve, 100 * worst_ringing);
}
