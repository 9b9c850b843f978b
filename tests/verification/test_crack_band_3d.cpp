// Mesh objectivity of the crack band in 3D (paper eqs 19-21, the 3D
// Hoffman criterion at every integration point of the wedges): a ply bar
// pulled across its fibres to failure on three meshes (cells 1:2:4)
// dissipates G_f times the crack area on each, and the load-displacement
// curves agree. The counterpart of test_crack_band.cpp (2D), with the crack
// left smeared (crack formation in 3D comes later).
#include "solver/explicit_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "energy_audit.h"
#include "model_builder.h"

using namespace fdem;

namespace
{
struct Result
{
  double plastic = 0, abrupt = 0;                  ///< the law's dissipation, the abrupt release
  double energy_error = 0, final_energy_error = 0; ///< largest over the run, at its end
  long failed = 0, steps = 0, cracks = 0, opened = 0, splits = 0;
  std::int32_t fragments = 1;
  std::vector<double> u, load;
};

/// A T800/P2302-19 bar 8 x 1 x 1 mm of wedges (a ply extruded through its thickness
/// in one layer), fibres along y (90 deg), pulled along x at its right end;
/// the column of cells just left of x = 4 is 2% weaker, so the band forms
/// there: a through-thickness matrix crack of area 1 x 1 mm.
Result pull(double h, mesh::CrackMethod crack = mesh::CrackMethod::none)
{
  const double L = 8, W = 1, T = 1, Gf = 3.0, v = 500;
  const int nx = static_cast<int>(std::lround(L / h)), ny = static_cast<int>(std::lround(W / h));
  auto mesh = mesh::make_box(L, W, T, nx, ny, 1, mesh::CellType::wedge6);
  const auto mat = test::t800();
  const double angle = 90.0;
  auto m = test::model_on(std::move(mesh), mat, angle);
  m.finite_strain = false;
  auto failure = [&](double scale)
  {
    element::SectionFailure f;
    f.enabled = true;
    f.strengths.Xt = 2772 * scale, f.strengths.Xc = 3100 * scale;
    f.strengths.Yt = 79.3 * scale, f.strengths.Yc = 231 * scale, f.strengths.S12 = 132.8 * scale;
    f.angle_deg = angle;
    f.Qm = material::plane_stress_stiffness(mat);
    f.Cm = material::stiffness_3d(mat);
    f.E1 = mat.E1, f.E2 = mat.E2, f.G12 = mat.G12;
    f.Gf_fibre = 40, f.Gf_matrix = Gf;
    f.crack = crack;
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
    for (auto n : m.mesh.cell(c))
      xc += m.mesh.x[3 * n] / 6;
    if (xc > 4 - h && xc < 4)
      m.section_of_cell[c] = 1;
  }
  // Left face: u_x = 0; one corner also in y and z, another in z (no rigid motion).
  for (auto n : m.mesh.find_group("xmin")->nodes)
  {
    m.constraints.push_back({3 * n, model::ConstraintKind::fixed, 0.0, 0, "xmin"});
    const double y = m.mesh.x[3 * n + 1], z = m.mesh.x[3 * n + 2];
    if (z < 1e-12 && (y < 1e-12 || y > W - 1e-12))
    {
      m.constraints.push_back({3 * n + 2, model::ConstraintKind::fixed, 0.0, 0, "xmin"});
      if (y < 1e-12)
        m.constraints.push_back({3 * n + 1, model::ConstraintKind::fixed, 0.0, 0, "xmin"});
    }
  }
  const double ramp = 2e-5;
  m.functions.emplace_back("ramp", std::vector<double>{0, ramp}, std::vector<double>{0, 1});
  std::vector<std::size_t> right;
  for (auto n : m.mesh.find_group("xmax")->nodes)
  {
    right.push_back(m.constraints.size());
    m.constraints.push_back({3 * n, model::ConstraintKind::velocity, v, 1, "xmax"});
  }
  m.mass_damping = 2e4;
  solver::ExplicitSolver s(m, 1);
  const auto probe = m.mesh.find_group("xmax")->nodes.front();
  Result r;
  const double t_end = 0.16 / v + 0.5 * ramp; // 0.16 mm: past full separation (0.08 mm)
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
    r.u.push_back(s.displacement_at_station(3 * static_cast<std::size_t>(probe)));
    r.load.push_back(P);
  }
  r.plastic = s.energies().plastic;
  r.abrupt = s.energies().abrupt_release;
  r.energy_error = audit.max();
  r.final_energy_error = s.energies().error();
  r.steps = s.step_count();
  const auto ncell = s.cell_section().size(); // cracks may add cells
  std::vector<double> soft(ncell), failed(ncell), mode(ncell);
  s.solids().cell_failure(s.material_state(), soft, failed, mode);
  for (double f : failed)
    r.failed += f > 0 ? 1 : 0;
  r.fragments = s.fragments();
  r.cracks = s.crack_stats().cracks;
  r.splits = s.crack_stats().splits;
  r.opened = s.crack_stats().opened;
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
/// The worst difference of two load curves, relative to `peak`, at
/// u = 0.03, 0.04, ... mm up to `u_end`, and the largest |load| / peak of
/// `r` from the next station to 0.13 mm.
struct CurveComparison
{
  double worst = 0, ringing = 0;
};
CurveComparison compare(const Result& r, const Result& ref, double peak, double u_end)
{
  CurveComparison c;
  for (int i = 3; i <= 13; ++i)
  {
    const double u = 0.01 * i;
    if (u <= u_end + 1e-9)
      c.worst = std::max(c.worst, std::abs(load_at(r, u) - load_at(ref, u)) / peak);
    else
      c.ringing = std::max(c.ringing, std::abs(load_at(r, u)) / peak);
  }
  return c;
}
} // namespace

// Tolerances, 3 x the measured on the worst mesh unless stated:
// - the softening law's dissipation (energies().plastic) is Gf x crack area
//   to round-off on every mesh (limit 1e-12, measured 1e-14: every point of
//   the band runs through the whole law, Gf / l_c per volume, and nothing
//   else yields; the issue asked for 5%); what a point
//   that fails within its last step holds beyond the law is booked apart
//   (abrupt_release): below 3e-4 Gf A (measured 9.7e-5, 4.6e-5, 1.2e-5);
// - the load-displacement curves within 3% of the peak load of the finest
//   at 0.03 ... 0.08 mm (up to the end of the softening branch, where the
//   finest mesh's load has fallen below 5% of its peak; measured 0.87%, at
//   0.08 mm; the issue asked for 5%); beyond it, up to 0.13 mm, the bar is
//   in two pieces and the load is the ringing of the driven one: below 10%
//   of the peak on every mesh (measured 4.3%);
// - the energy audit over the run below 3 x the measured of each mesh.
//
// The material is the plate case's T800/P2302-19 (paper Table 2, Yc > Yt).
// Gf = 3 N/mm keeps the bar below the structural snap-back length 2 E2 Gf /
// Yt^2 = 10.2 mm (at Gf = 2 it is 6.8 mm < L: the bar's stored energy at
// the peak exceeds Gf A and the load drops dynamically). With the T300
// strengths of Table 1 (Yc = 26.8 < Yt = 66.5) the band does not localise
// in 3D (docs/verification.md, "3D crack band").
TEST(CrackBand3D, DissipationAndResponseAreMeshObjective)
{
  const double Gf = 3.0, area = 1.0 * 1.0;
  const double measured_energy_error[] = {3.42e-4, 2.00e-4, 1.19e-4};
  std::vector<Result> rs;
  for (const double h : {0.5, 0.25, 0.125})
  {
    rs.push_back(pull(h));
    const auto& r = rs.back();
    double peak = 0;
    for (double p : r.load)
      peak = std::max(peak, p);
    std::printf("h = %.4f mm: %ld steps, %ld failed cells, plastic %.5f N mm = Gf A (1 %+.2e), "
                "abrupt release %.3e Gf A, peak load %.3f N, energy error max %.2e (end %.2e)\n",
                h, r.steps, r.failed, r.plastic, r.plastic / (Gf * area) - 1,
                r.abrupt / (Gf * area), peak, r.energy_error, r.final_energy_error);
    EXPECT_NEAR(r.plastic / (Gf * area), 1.0, 1e-12) << "h = " << h;
    EXPECT_LT(r.abrupt / (Gf * area), 3e-4) << "h = " << h;
    EXPECT_LT(r.energy_error, 3 * measured_energy_error[rs.size() - 1]) << "h = " << h;
  }
  double peak = 0;
  for (double p : rs.back().load)
    peak = std::max(peak, p);
  for (int i = 3; i <= 13; ++i)
  {
    const double u = 0.01 * i;
    std::printf("u = %.3f mm: load %.3f  %.3f  %.3f N\n", u, load_at(rs[0], u), load_at(rs[1], u),
                load_at(rs[2], u));
  }
  double worst = 0, ringing = compare(rs.back(), rs.back(), peak, 0.0805).ringing;
  for (int k = 0; k < 2; ++k)
  {
    const auto c = compare(rs[k], rs.back(), peak, 0.0805);
    worst = std::max(worst, c.worst), ringing = std::max(ringing, c.ringing);
  }
  std::printf("curves: worst difference from the finest %.2f%% of the peak up to 0.08 mm; after "
              "separation |load| up to %.2f%% of the peak\n",
              100 * worst, 100 * ringing);
  EXPECT_LT(worst, 0.03);
  EXPECT_LT(ringing, 0.10);
}

// With crack = "separate" the failed column becomes a through-thickness
// crack by node separation: the bar falls in two fragments, the crack
// faces open, and the dissipation, the abrupt release and the energy audit
// are those of the smeared band (same limits; measured the same: plastic
// Gf A to 9e-16, release 4.6e-5 Gf A, energy error 2.0e-4 at worst). The
// load curve up to separation within 4% of the peak of the smeared band's
// (measured 1.28%).
TEST(CrackBand3D, NodeSeparationSplitsTheBarWithTheSameDissipation)
{
  const double Gf = 3.0, area = 1.0 * 1.0;
  const auto smeared = pull(0.25);
  const auto r = pull(0.25, mesh::CrackMethod::separate);
  double peak = 0;
  for (double p : r.load)
    peak = std::max(peak, p);
  const auto c = compare(r, smeared, peak, 0.0805);
  std::printf("separate: %ld cracks, %ld cells opened, %d fragments, plastic Gf A (1 %+.2e; "
              "smeared 1 %+.2e), abrupt release %.3e Gf A, energy error max %.2e (end %.2e); "
              "curve off the smeared band's by %.2f%% of the peak up to 0.08 mm\n",
              r.cracks, r.opened, r.fragments, r.plastic / (Gf * area) - 1,
              smeared.plastic / (Gf * area) - 1, r.abrupt / (Gf * area), r.energy_error,
              r.final_energy_error, 100 * c.worst);
  EXPECT_EQ(r.fragments, 2);
  EXPECT_GT(r.cracks, 0);
  EXPECT_EQ(r.opened, r.failed);
  EXPECT_NEAR(r.plastic / (Gf * area), 1.0, 1e-12);
  EXPECT_LT(r.abrupt / (Gf * area), 3e-4);
  EXPECT_LT(r.energy_error, 6e-4);
  EXPECT_LT(c.worst, 0.04);
}

// With crack = "split" the 2D splitting scheme runs through the wedges
// (extruded through the ply): the same dissipation, release and energy
// audit as the smeared band (same limits; measured the same as the
// smeared band's), the load curve within 1.5% of the smeared band's peak
// up to separation (measured 0.37%) and below 10% of it after (measured
// 3.3%).
// The crack segments meet at failed cells without stress (tips, as in 2D,
// where this bar also stays one fragment), so the bar is cut mechanically,
// not topologically.
TEST(CrackBand3D, SplittingWedgesSplitsTheBarWithTheSameDissipation)
{
  const double Gf = 3.0, area = 1.0 * 1.0;
  const auto smeared = pull(0.25);
  const auto r = pull(0.25, mesh::CrackMethod::split);
  double peak = 0;
  for (double p : r.load)
    peak = std::max(peak, p);
  const auto c = compare(r, smeared, peak, 0.0805);
  std::printf("split: %ld cracks (%ld through cells), %ld cells opened, %d fragments, plastic Gf "
              "A (1 %+.2e; smeared 1 %+.2e), abrupt release %.3e Gf A, energy error max %.2e (end "
              "%.2e); curve off the smeared band's by %.2f%% of the peak up to 0.08 mm, |load| up "
              "to %.2f%% after\n",
              r.cracks, r.splits, r.opened, r.fragments, r.plastic / (Gf * area) - 1,
              smeared.plastic / (Gf * area) - 1, r.abrupt / (Gf * area), r.energy_error,
              r.final_energy_error, 100 * c.worst, 100 * c.ringing);
  EXPECT_GT(r.splits, 0);
  EXPECT_NEAR(r.plastic / (Gf * area), 1.0, 1e-12);
  EXPECT_LT(r.abrupt / (Gf * area), 3e-4);
  EXPECT_LT(r.energy_error, 6e-4);
  EXPECT_LT(c.worst, 0.015);
  EXPECT_LT(c.ringing, 0.10);
}
