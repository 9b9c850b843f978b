// The Hoffman failure model inside the triangle element set and the
// solver: rotation to the ply axes, the state update per element, the
// dissipation in the energy audit.
#include "core/error.h"
#include "element/solid3d.h"
#include "element/tri3_plane_stress.h"
#include "material/hoffman_law.h"
#include "mesh/gmsh_reader.h"
#include "mesh/mesh.h"
#include "solver/explicit_solver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <utility>
#include <vector>

#include "crack_dump.h"
#include "energy_audit.h"
#include "model_builder.h"
#include "pulled_strip.h"

using namespace fdem;

namespace
{
material::Strengths t300_strengths()
{
  material::Strengths s;
  s.Xt = 1730, s.Xc = 1380, s.Yt = 66.5, s.Yc = 26.8, s.S12 = 133.7;
  return s;
}

element::Section ply_section(double angle, bool failure, double Gf_matrix = 2.0,
                             bool projected = true)
{
  const auto mat = test::t300();
  element::Section s;
  s.name = "ply";
  s.Q = material::rotate(material::plane_stress_stiffness(mat), angle);
  s.rho = mat.rho;
  s.thickness = 1;
  if (failure)
  {
    s.failure.enabled = true;
    s.failure.strengths = t300_strengths();
    s.failure.angle_deg = angle;
    s.failure.Qm = material::plane_stress_stiffness(mat);
    s.failure.E1 = mat.E1, s.failure.E2 = mat.E2, s.failure.G12 = mat.G12;
    s.failure.Gf_fibre = 40, s.failure.Gf_matrix = Gf_matrix;
    s.failure.projected_band = projected;
  }
  return s;
}

/// u = G x for a 2x2 displacement gradient G.
std::vector<double> linear_field(const mesh::Mesh& m, double gxx, double gxy, double gyx,
                                 double gyy)
{
  std::vector<double> u(m.x.size());
  for (std::int32_t n = 0; n < m.num_nodes(); ++n)
  {
    const double x = m.x[2 * n], y = m.x[2 * n + 1];
    u[2 * n] = gxx * x + gxy * y;
    u[2 * n + 1] = gyx * x + gyy * y;
  }
  return u;
}
} // namespace

// Below first yield the failure section is the elastic section: same
// forces, same stresses, for a 30 degree ply and a general strain (checks
// the rotations to and from the ply axes against Qbar = T^T Q T).
TEST(PlyFailure, ElasticBelowYieldEqualsElasticSection)
{
  const auto mesh = mesh::make_rectangle(2, 1, 4, 2);
  for (const bool finite : {false, true})
  {
    element::Tri3PlaneStress a, b;
    const std::vector<element::Section> sa = {ply_section(30, false)};
    const std::vector<element::Section> sb = {ply_section(30, true)};
    std::vector<std::int32_t> sec(mesh.num_cells(), 0);
    a.build(mesh.x, mesh.cells, sec, sa, "test", finite);
    b.build(mesh.x, mesh.cells, sec, sb, "test", finite);
    ASSERT_TRUE(b.has_failure());
    const auto u = linear_field(mesh, 1e-4, -2e-4, 3e-4, 2e-4);
    std::vector<double> fa(u.size(), 0.0), fb(u.size(), 0.0);
    double ea = 0, eb = 0, d = 0;
    element::MaterialState sta = a.initial_state(), stb = b.initial_state();
    a.add_internal_forces(sta, u, fa, true, std::span<double>(&ea, 1));
    b.add_internal_forces(stb, u, fb, true, std::span<double>(&eb, 1), std::span<double>(&d, 1));
    double scale = 0;
    for (double v : fa)
      scale = std::max(scale, std::abs(v));
    for (std::size_t i = 0; i < fa.size(); ++i)
      EXPECT_NEAR(fa[i], fb[i], 1e-12 * scale) << i;
    EXPECT_NEAR(ea, eb, 1e-12 * ea);
    EXPECT_EQ(d, 0.0);
    std::vector<double> eps(3 * mesh.num_cells()), siga(eps.size()), sigb(eps.size());
    a.strain_stress(u, eps, siga);
    b.strain_stress(stb, u, eps, sigb);
    for (std::size_t i = 0; i < siga.size(); ++i)
      EXPECT_NEAR(siga[i], sigb[i], 1e-10 * (1 + std::abs(siga[i])));
  }
}

// A 90 degree ply stretched homogeneously along x (transverse tension in
// the ply axes) through yield and softening to failure: every element
// follows the material point driven along the same strain path, the
// dissipation is the volume times the point's, and the elements fail
// together when the point does; afterwards they carry no stress. In the
// step in which the point fails, its elastic energy at the trial state
// beyond the return's dissipation goes to the release slot.
TEST(PlyFailure, HomogeneousStretchFollowsTheMaterialPoint)
{
  const auto mesh = mesh::make_rectangle(1, 0.5, 4, 2);
  element::Tri3PlaneStress el;
  const std::vector<element::Section> secs = {ply_section(90, true)};
  std::vector<std::int32_t> sec(mesh.num_cells(), 0);
  el.build(mesh.x, mesh.cells, sec, secs, "test", false);
  ASSERT_TRUE(el.has_failure());
  auto st = el.initial_state();
  const auto mat = test::t300();
  const auto Qm = material::plane_stress_stiffness(mat);
  const auto h = material::hoffman_plane_stress(t300_strengths());
  double volume = 0;
  for (std::int32_t e = 0; e < el.size(); ++e)
    volume += el.volume(e);
  const double lc = el.band_width(0);
  const auto soft = material::softening_for(66.5, 2.0, lc);
  material::PlasticState point;
  double D = 0, R = 0, D_point = 0, R_point = 0;
  bool failed = false;
  const int n = 400;
  const double e_end = 2 * 66.5 / mat.E2 + 1.5 * soft.kappa_u;
  std::vector<double> eps(3 * mesh.num_cells()), sig(eps.size());
  for (int k = 1; k <= n; ++k)
  {
    const double exx = e_end * k / n;
    const auto u = linear_field(mesh, exx, 0, 0, 0);
    std::vector<double> f(u.size(), 0.0);
    double energy = 0;
    el.add_internal_forces(st, u, f, true, std::span<double>(&energy, 1), std::span<double>(&D, 1),
                           std::span<double>(&R, 1));
    // The point: ply axis 2 along x, so eps_22 = exx.
    const double e_mat[3] = {0, exx, 0};
    const double ee[3] = {e_mat[0] - point.eps_p[0], e_mat[1] - point.eps_p[1],
                          e_mat[2] - point.eps_p[2]};
    double psi = 0; // elastic energy at the trial state
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        psi += 0.5 * ee[i] * Qm[3 * i + j] * ee[j];
    double s_point[3];
    const bool was_failed = failed;
    const auto r = material::hoffman_return(h, Qm, soft, e_mat, point, s_point);
    ASSERT_TRUE(r.converged);
    failed = failed || r.failed;
    D_point += r.dissipation;
    if (failed && !was_failed)
      R_point += std::max(0.0, psi - r.dissipation);
    el.strain_stress(st, u, eps, sig);
    for (std::int32_t e = 0; e < el.size(); ++e)
    {
      EXPECT_NEAR(sig[3 * e], s_point[1], 1e-9 * 66.5) << "step " << k << " element " << e;
      EXPECT_NEAR(sig[3 * e + 1], s_point[0], 1e-9 * 66.5);
      EXPECT_EQ(st.failed[e] != 0, failed);
    }
  }
  std::printf("dissipated %.9f + released %.9f N mm, volume x point %.9f + %.9f, Gf/lc x "
              "volume %.9f\n",
              D, R, volume * D_point, volume * R_point, 2.0 / lc * volume);
  EXPECT_TRUE(failed);
  EXPECT_GT(R, 0);
  EXPECT_NEAR(D, volume * D_point, 1e-12 * D);
  EXPECT_NEAR(R, volume * R_point, 1e-12 * D);
  EXPECT_NEAR(D, 2.0 / lc * volume, 1e-9 * D);
  EXPECT_TRUE(st.message.empty());
}

// A band width above the snap-back limit is refused, naming the element,
// its size and the largest allowed.
TEST(PlyFailure, SnapBackRefused)
{
  const auto mesh = mesh::make_rectangle(3, 3, 1, 1); // sqrt(A) = 2.12 mm
  element::Tri3PlaneStress el;
  std::vector<std::int32_t> sec(mesh.num_cells(), 0);
  for (const bool projected : {false, true})
  {
    const std::vector<element::Section> secs = {ply_section(0, true, 0.2, projected)};
    try
    {
      el.build(mesh.x, mesh.cells, sec, secs, "m.msh", false);
      FAIL() << "no error";
    }
    catch (const InputError& e)
    {
      const std::string w = e.what();
      EXPECT_NE(w.find("element 0 (centroid ("), std::string::npos) << w;
      // sqrt(A) of a right triangle of legs 3, or its extent across the
      // fibres (along y): 3.
      EXPECT_NE(w.find(projected ? "has the band width (width across the crack) = 3 mm"
                                 : "has the band width sqrt(A) = 2.121 mm"),
                std::string::npos)
          << w;
      EXPECT_NE(w.find("matrix softening (fracture energy 0.2 N/mm)"), std::string::npos) << w;
    }
  }
}

// Through the solver: a 0 degree strip pulled along y (transverse tension)
// at a constant velocity until an element row fails. The energy audit
// closes with the plastic dissipation in it (6e-4 over the run: measured
// 2.1e-4 at station 100, while the pull starts, 5e-5 at the end). With the
// band width across the crack the band dissipates Gf times the crack area;
// with sqrt(A) (paper eq 20) a band of right triangles dissipates sqrt(2)
// times that. The failed band alone dissipates exactly that (each of its
// points the whole softening law, Gf / l_c per volume), so it is a lower
// bound; without a weaker row the elements next to the band soften a
// little before it localises and add to it: measured +5.5% (across the
// crack) and +4.3% (sqrt(A), 1.474 Gf W t). Limits: 1 - 1e-6 below, 1.17
// above (3 x the excess). The abrupt release of the failing points is
// measured 7.6e-5 and 5.1e-5 of Gf W t: limit 2.5e-4.
TEST(PlyFailure, PulledStripDissipatesInTheAudit)
{
  for (const bool projected : {true, false})
  {
    auto m = test::pulled_strip(4, 8);
    m.sections[0] = ply_section(0, true, 2.0, projected);
    solver::ExplicitSolver s(m);
    test::EnergyAudit audit;
    test::pull_until_failure(s, audit, 3e-4, 2000);
    const long failed = test::failed_points(s);
    std::printf("t %.3e s: %ld failed elements, plastic %.4e N mm (Gf x width x t = %.4e), abrupt "
                "release %.3e N mm, energy error max %.2e at %.3e s (end %.2e)\n",
                s.station_time(), failed, s.energies().plastic, 2.0 * 1.0,
                s.energies().abrupt_release, audit.max(), audit.at_time(), s.energies().error());
    test::dump_cracks(s, projected ? "strip_projected" : "strip_sqrt");
    std::printf(
        "cracks %ld splits %ld along %ld refused %ld opened %ld sep %ld fragments %d cells %zu\n",
        s.crack_stats().cracks, s.crack_stats().splits, s.crack_stats().along_edges,
        s.crack_stats().refused, s.crack_stats().opened, s.crack_stats().separated_nodes,
        s.fragments(), s.cells().size() / 3);
    EXPECT_GT(failed, 0);
    const double ratio = s.energies().plastic / (2.0 * 1.0) / (projected ? 1.0 : std::sqrt(2.0));
    EXPECT_GT(ratio, 1.0 - 1e-6);
    EXPECT_LT(ratio, 1.17);
    EXPECT_LT(s.energies().abrupt_release / (2.0 * 1.0), 2.5e-4);
    EXPECT_LT(audit.max(), 6e-4);
    EXPECT_TRUE(s.material_failure().empty()) << s.material_failure();
  }
}

// Crack direction: a 4 x 4 mm ply pulled across its fibres, with one weaker
// cell at the centre to seed the crack, cracks along the fibres: the band of
// failed elements grows through the plate along the fibre direction (its
// centroids' principal axis within 10 degrees of the fibres) for a 0 and a
// 90 degree ply.
namespace
{
/// The failed cells of a 2D solver's element set: their number, the
/// direction of the principal axis of their centroids (degrees in (-90,
/// 90]) and their spread.
struct Band
{
  double axis_deg = 0;
  int failed = 0;
  double length = 0, width = 0; ///< 2 x the standard deviations along and across the axis, mm
};

Band failed_band(const solver::ExplicitSolver& s)
{
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, n = 0;
  const auto x = s.coordinates();
  const auto conn = s.elements().connectivity();
  for (std::int32_t e = 0; e < s.elements().size(); ++e)
    if (s.material_state().failed[e])
    {
      double xc = 0, yc = 0;
      for (int k = 0; k < 3; ++k)
        xc += x[2 * conn[3 * e + k]] / 3, yc += x[2 * conn[3 * e + k] + 1] / 3;
      sx += xc, sy += yc, sxx += xc * xc, syy += yc * yc, sxy += xc * yc, n += 1;
    }
  Band b;
  b.failed = static_cast<int>(n);
  if (n < 2)
    return b;
  const double cxx = sxx / n - sx * sx / n / n, cyy = syy / n - sy * sy / n / n,
               cxy = sxy / n - sx * sy / n / n;
  b.axis_deg = 0.5 * std::atan2(2 * cxy, cxx - cyy) * 180 / std::numbers::pi;
  const double mean = 0.5 * (cxx + cyy), dev = std::hypot(0.5 * (cxx - cyy), cxy);
  b.length = 2 * std::sqrt(mean + dev), b.width = 2 * std::sqrt(std::max(mean - dev, 0.0));
  return b;
}

/// Angle between two axes (directions modulo 180 degrees), in [0, 90].
double axis_difference(double a, double b)
{
  const double d = std::fmod(std::abs(a - b), 180.0);
  return std::min(d, 180 - d);
}

/// A ply of `angle` degrees with matrix fracture energy 2 N/mm on `m`'s
/// mesh, and a copy of its section 10% weaker in Yt ("seed") on the cells
/// whose centroid (xc, yc) makes `inside` true: where the band starts.
template <class Inside> void seed_weak_cells(model::Model& m, double angle, Inside inside)
{
  m.finite_strain = false;
  m.sections[0] = ply_section(angle, true, 2.0);
  auto weak = m.sections[0];
  weak.name = "seed";
  weak.failure.strengths.Yt *= 0.9;
  m.sections.push_back(weak);
  for (std::int32_t c = 0; c < m.mesh.num_cells(); ++c)
  {
    double xc = 0, yc = 0;
    for (int k = 0; k < 3; ++k)
      xc += m.mesh.x[2 * m.mesh.cells[3 * c + k]] / 3,
          yc += m.mesh.x[2 * m.mesh.cells[3 * c + k] + 1] / 3;
    if (inside(xc, yc))
      m.section_of_cell[c] = 1;
  }
}
} // namespace

TEST(PlyFailure, CrackRunsAlongTheFibres)
{
  for (const double angle : {0.0, 90.0})
  {
    auto mesh = mesh::make_rectangle(4, 4, 16, 16);
    auto m = test::model_on(std::move(mesh), test::t300(), angle);
    seed_weak_cells(m, angle,
                    [](double xc, double yc)
                    { return std::abs(xc - 2) < 0.25 && std::abs(yc - 2) < 0.25; });
    // Pull across the fibres: along y for 0 degrees, along x for 90.
    const int d = angle == 0 ? 1 : 0;
    const char* fixed_edge = d == 1 ? "bottom" : "left";
    const char* pulled_edge = d == 1 ? "top" : "right";
    test::fix_group(m, fixed_edge, d);
    m.constraints.push_back({2 * m.mesh.find_group(fixed_edge)->nodes.front() + (1 - d),
                             model::ConstraintKind::fixed, 0.0, 0, "point"});
    m.functions.emplace_back("ramp", std::vector<double>{0, 2e-5}, std::vector<double>{0, 1});
    for (auto n : m.mesh.find_group(pulled_edge)->nodes)
      m.constraints.push_back({2 * n + d, model::ConstraintKind::velocity, 1000.0, 1, "pull"});
    m.mass_damping = 2e4;
    solver::ExplicitSolver s(m);
    const double t_end = 1.2e-4;
    while (s.station_time() < t_end)
      s.step(t_end);
    // Principal axis of the failed elements' centroids.
    const Band b = failed_band(s);
    ASSERT_GT(b.failed, 8) << "angle " << angle;
    const double diff = axis_difference(b.axis_deg, angle);
    std::printf("ply %.0f deg: %d failed elements, band axis %.1f deg (off the fibres by %.1f), "
                "extent %.2f x %.2f mm\n",
                angle, b.failed, b.axis_deg, diff, b.length, b.width);
    EXPECT_LT(diff, 10.0) << "angle " << angle;
  }
}

namespace
{
/// The failed band of an off-axis tension test: the 4 x 6 mm ply of
/// tests/data/ply_failure/off_axis.geo (an unstructured Delaunay mesh) with
/// its fibres at `angle` degrees, 10% weaker in Yt within 0.35 mm of its
/// centre, held at the bottom edge (u_y) and pulled along y at the top edge
/// until a band fails (1.2e-4 s).
Band off_axis_band(double angle)
{
  auto m = test::model_on(mesh::read_gmsh(FDEM_TEST_DATA_DIR "/ply_failure/off_axis.geo"),
                          test::t300(), angle);
  seed_weak_cells(m, angle, [](double xc, double yc) { return std::hypot(xc - 2, yc - 3) < 0.35; });
  test::fix_group(m, "bottom", 1);
  m.constraints.push_back({2 * m.mesh.find_group("bottom")->nodes.front(),
                           model::ConstraintKind::fixed, 0.0, 0, "point"});
  m.functions.emplace_back("ramp", std::vector<double>{0, 2e-5}, std::vector<double>{0, 1});
  for (auto n : m.mesh.find_group("top")->nodes)
    m.constraints.push_back({2 * n + 1, model::ConstraintKind::velocity, 1000.0, 1, "pull"});
  m.mass_damping = 2e4;
  solver::ExplicitSolver s(m);
  const double t_end = 1.2e-4;
  while (s.station_time() < t_end)
    s.step(t_end);
  return failed_band(s);
}

/// Fraction of the interior edges of a 2D mesh within `tol` degrees of the
/// direction `angle`.
double edges_along(const mesh::Mesh& m, double angle, double tol)
{
  std::vector<std::pair<std::int32_t, std::int32_t>> edges;
  for (std::int32_t c = 0; c < m.num_cells(); ++c)
    for (int k = 0; k < 3; ++k)
    {
      const auto a = m.cells[3 * c + k], b = m.cells[3 * c + (k + 1) % 3];
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  std::size_t interior = 0, along = 0;
  for (std::size_t i = 0; i + 1 < edges.size(); ++i)
    if (edges[i] == edges[i + 1]) // shared by two cells
    {
      const double dx = m.x[2 * edges[i].second] - m.x[2 * edges[i].first],
                   dy = m.x[2 * edges[i].second + 1] - m.x[2 * edges[i].first + 1];
      ++interior;
      along += axis_difference(std::atan2(dy, dx) * 180 / std::numbers::pi, angle) < tol;
      ++i;
    }
  return static_cast<double>(along) / static_cast<double>(interior);
}
} // namespace

// Crack direction where the fibres are not mesh lines: an off-axis tension
// test on an unstructured mesh (tests/data/ply_failure/off_axis.geo: its
// interior edges spread evenly over all directions, 4.4 to 5.9% of them
// within 5 degrees of each fibre angle used, 5.6% if uniform). Plies at 30
// and 45 degrees pulled along y (at 60 and 45 degrees to their fibres): the
// band must run along the fibres within 10 degrees (the issue's), not across
// the load (0 degrees) as an isotropic band would, 30 and 45 degrees away.
// The 0 degree ply (pulled across its fibres) is the reference. Measured
// (docs/verification.md): 1.7, 7.3 and 5.4 degrees off, the off-axis bands
// leaning towards the load's normal (the 30 degree one starts along the
// fibres and turns near the free edges). The test can fail: with
// the material turned by -30 degrees against the angle expected, the bands
// lie 22.9, 31.7 and 33.0 degrees off.
TEST(PlyFailure, CrackRunsAlongOffAxisFibres)
{
  const auto mesh = mesh::read_gmsh(FDEM_TEST_DATA_DIR "/ply_failure/off_axis.geo");
  for (const double angle : {0.0, 30.0, 45.0})
  {
    const double share = edges_along(mesh, angle, 5.0);
    const Band b = off_axis_band(angle);
    const double diff = axis_difference(b.axis_deg, angle);
    std::printf("ply %.0f deg (%.1f%% of the mesh's interior edges within 5 deg of the fibres): "
                "%d failed elements, band axis %.1f deg (off the fibres by %.1f), extent %.2f x "
                "%.2f mm\n",
                angle, 100 * share, b.failed, b.axis_deg, diff, b.length, b.width);
    EXPECT_LT(share, 0.1) << "angle " << angle; // no family of mesh lines along the fibres
    ASSERT_GT(b.failed, 8) << "angle " << angle;
    EXPECT_GT(b.length, 3 * b.width) << "angle " << angle; // a band, not a patch
    EXPECT_LT(diff, 10.0) << "angle " << angle;
  }
}

// Conservation across topology changes with the failure model on: 300
// centroid splits of random cells (200 of them already yielded) during the
// run of a free 90 degree plate stretched across its fibres by an initial
// velocity field (no supports, so momentum must stay). Total mass to
// round-off of its sums (1e-13; measured 2.7e-15), linear momentum to 1e-12
// relative (the issue's; measured 1e-16, round-off), and the children
// inherit their parent's failure state. The energy audit closes to 4e-4
// over the run (measured 1.3e-4 at worst, 7.4e-5 at the end).
TEST(PlyFailure, ManySplitsConserveMassAndMomentum)
{
  auto mesh = mesh::make_rectangle(4, 2, 16, 8);
  auto m = test::model_on(std::move(mesh), test::t300(), 90.0);
  m.finite_strain = false;
  m.sections[0] = ply_section(90, true, 2.0);
  // Stretching along x (across the fibres) at 2e4 /s, plus a drift.
  for (std::int32_t n = 0; n < m.mesh.num_nodes(); ++n)
  {
    m.initial_velocity[2 * n] = 2e4 * (m.mesh.x[2 * n] - 2.0) + 300.0;
    m.initial_velocity[2 * n + 1] = -150.0;
  }
  solver::ExplicitSolver s(m);
  const double mass0 = s.total_mass();
  s.step();
  const auto p0 = s.momentum();
  unsigned seed = 5;
  int splits = 0;
  long yielded_children = 0;
  test::EnergyAudit audit;
  for (int i = 0; i < 3000; ++i)
  {
    s.step();
    audit.sample(s);
    if (i % 10 == 0)
    {
      seed = seed * 1664525u + 1013904223u;
      const auto c = static_cast<std::int32_t>(seed % static_cast<unsigned>(s.elements().size()));
      const double k_parent = s.material_state().history_of(c)[material::HoffmanLaw::kappa];
      s.split_cell_at_centroid(c);
      ++splits;
      const auto& st = s.material_state();
      const auto ne = s.elements().size();
      EXPECT_EQ(st.history_of(ne - 1)[material::HoffmanLaw::kappa], k_parent);
      EXPECT_EQ(st.history_of(ne - 2)[material::HoffmanLaw::kappa], k_parent);
      yielded_children += k_parent > 0;
    }
  }
  const auto p1 = s.momentum();
  long failed = 0, yielded = 0;
  for (std::int32_t e = 0; e < s.elements().size(); ++e)
  {
    failed += s.material_state().failed[e];
    yielded += s.material_state().history_of(e)[material::HoffmanLaw::kappa] > 0;
  }
  const double pscale = mass0 * 2e4 * 2.0;
  std::printf("%d splits (%ld of yielded cells), %d elements, %ld yielded, %ld failed; mass %.3e "
              "relative change; momentum change (%.2e, %.2e) relative; energy error max %.2e at "
              "%.3e s (end %.2e)\n",
              splits, yielded_children, s.elements().size(), yielded, failed,
              s.total_mass() / mass0 - 1, (p1[0] - p0[0]) / pscale, (p1[1] - p0[1]) / pscale,
              audit.max(), audit.at_time(), s.energies().error());
  EXPECT_EQ(splits, 300);
  EXPECT_GT(yielded, 0);
  EXPECT_NEAR(s.total_mass(), mass0, 1e-13 * mass0);
  EXPECT_NEAR(p1[0], p0[0], 1e-12 * pscale);
  EXPECT_NEAR(p1[1], p0[1], 1e-12 * pscale);
  EXPECT_LT(audit.max(), 4e-4);
}

// Renumbering for locality after cracks is a pure permutation: two solvers
// that form the same cracks, one of them renumbered, run on with the same
// energies, momentum, fragments and (through current_node) the same motion
// of a model node, to round-off (the sums run in another order).
TEST(PlyFailure, RenumberingAfterCracksIsAPermutation)
{
  auto mesh = mesh::make_rectangle(4, 2, 16, 8);
  auto m = test::model_on(std::move(mesh), test::t300());
  m.sections[0] = ply_section(0, true, 2.0);
  m.contacts.push_back({0, 0, contact::ContactLaw{1e5, 1e5, 0.3}});
  m.finite_strain = true;
  for (std::int32_t n = 0; n < m.mesh.num_nodes(); ++n)
  {
    m.initial_velocity[2 * n] = 3000.0 * (m.mesh.x[2 * n] - 2.0);
    m.initial_velocity[2 * n + 1] = 500.0 * m.mesh.x[2 * n + 1];
  }
  const std::int32_t probe = m.mesh.find_group("right")->nodes.front();
  solver::ExplicitSolver a(m), b(m);
  for (auto* s : {&a, &b})
  {
    for (int i = 0; i < 20; ++i)
      s->step();
    // A short vertical crack from the bottom edge at x = 2.1 (its new
    // cells stay below the 2% at which the solver renumbers by itself).
    std::vector<mesh::CrackRequest> req;
    const auto x = s->coordinates();
    const auto cells = s->cells();
    for (std::size_t c = 0; c < cells.size() / 3; ++c)
    {
      double lo = 1e300, hi = -1e300, yc = 0;
      for (int k = 0; k < 3; ++k)
      {
        lo = std::min(lo, x[2 * cells[3 * c + k]]), hi = std::max(hi, x[2 * cells[3 * c + k]]);
        yc += x[2 * cells[3 * c + k] + 1] / 3;
      }
      if (lo < 2.1 && hi > 2.1 && yc < 0.3)
        req.push_back({static_cast<std::int32_t>(c), 0.0, 1.0});
    }
    s->form_cracks(req);
  }
  ASSERT_GT(a.crack_stats().cracks, 0);
  const auto cells_before = std::vector<std::int32_t>(b.cells().begin(), b.cells().end());
  b.renumber_for_locality();
  EXPECT_NE(cells_before, std::vector<std::int32_t>(b.cells().begin(), b.cells().end()));
  for (int i = 0; i < 300; ++i)
    a.step(), b.step();
  const auto &ea = a.energies(), &eb = b.energies();
  EXPECT_NEAR(ea.kinetic, eb.kinetic, 1e-10 * ea.kinetic);
  EXPECT_NEAR(ea.strain, eb.strain, 1e-8 * (ea.strain + ea.kinetic));
  EXPECT_NEAR(ea.error(), eb.error(), 1e-9);
  EXPECT_EQ(a.fragments(), b.fragments());
  EXPECT_EQ(a.num_nodes(), b.num_nodes());
  const auto pa = a.momentum(), pb = b.momentum();
  EXPECT_NEAR(pa[0], pb[0], 1e-12 * std::abs(pa[0]) + 1e-15);
  EXPECT_NEAR(pa[1], pb[1], 1e-12 * std::abs(pa[1]) + 1e-15);
  for (int d = 0; d < 2; ++d)
    EXPECT_NEAR(a.displacement()[2 * a.current_node(probe) + d],
                b.displacement()[2 * b.current_node(probe) + d],
                1e-9 * std::abs(a.displacement()[2 * a.current_node(probe) + d]) + 1e-15);
}

// The elastic energy of points that fail within one step leaves the strain
// energy at once; the element sets book it as dissipated: the law's
// dissipation of the step (dissipation slot) plus the excess (release
// slot). Here every point fails within one call, from the elastic state
// and from a partly softened one, under a homogeneous strain (a 30 degree
// ply, so no axis is a mesh line or a fibre direction). The energy each
// point held at the trial state is computed independently: from the
// section's global stiffness (Qbar, C rotated about z) and the strain, or,
// with a plastic strain, by the test's own rotation to the ply axes. The
// booked amount must equal it (measured: round-off, < 1e-15 relative).
TEST(PlyFailure, AbruptFailureBooksTheElasticEnergyItHeld)
{
  const double angle = 30;
  const double c = std::cos(angle * std::numbers::pi / 180),
               s = std::sin(angle * std::numbers::pi / 180);
  // Engineering strain [xx, yy, xy] to the ply axes [11, 22, 12].
  auto to_ply = [&](const double e[3], double out[3])
  {
    out[0] = c * c * e[0] + s * s * e[1] + c * s * e[2];
    out[1] = s * s * e[0] + c * c * e[1] - c * s * e[2];
    out[2] = 2 * c * s * (e[1] - e[0]) + (c * c - s * s) * e[2];
  };
  const auto mesh = mesh::make_rectangle(1, 0.5, 8, 4);
  const auto mat = test::t300();
  const auto Qm = material::plane_stress_stiffness(mat);
  for (const bool softened_first : {false, true})
  {
    element::Tri3PlaneStress el;
    // Gf 0.5 N/mm: below the snap-back limit of these cells.
    const std::vector<element::Section> secs = {ply_section(angle, true, 0.5)};
    std::vector<std::int32_t> sec(mesh.num_cells(), 0);
    el.build(mesh.x, mesh.cells, sec, secs, "test", false);
    auto st = el.initial_state();
    // A strain across the fibres: first to 0.9 (or 1.02) of the strain at
    // yield, then in one call to 50 times it.
    const double ey = 66.5 / mat.E2;
    auto strain_at = [&](double k)
    {
      // Global strain whose ply-axes part is eps_22 = k ey, the rest zero.
      // Inverse rotation of [0, k ey, 0]: xx = s^2, yy = c^2, xy = -2 c s.
      return std::array<double, 3>{s * s * k * ey, c * c * k * ey, -2 * c * s * k * ey};
    };
    auto field = [&](const std::array<double, 3>& e)
    { return linear_field(mesh, e[0], 0.5 * e[2], 0.5 * e[2], e[1]); };
    double energy = 0, D1 = 0, R1 = 0;
    std::vector<double> f(mesh.x.size(), 0.0);
    el.add_internal_forces(st, field(strain_at(softened_first ? 1.02 : 0.9)), f, true,
                           std::span<double>(&energy, 1), std::span<double>(&D1, 1),
                           std::span<double>(&R1, 1));
    EXPECT_EQ(R1, 0.0);
    EXPECT_EQ(D1 > 0, softened_first);
    const auto old = st;
    for (std::int32_t e = 0; e < el.size(); ++e)
      ASSERT_EQ(old.failed[e], 0);
    const auto e2 = strain_at(50.0);
    double D2 = 0, R2 = 0;
    std::fill(f.begin(), f.end(), 0.0);
    el.add_internal_forces(st, field(e2), f, true, std::span<double>(&energy, 1),
                           std::span<double>(&D2, 1), std::span<double>(&R2, 1));
    double held = 0;
    for (std::int32_t e = 0; e < el.size(); ++e)
    {
      ASSERT_EQ(st.failed[e], 1) << "element " << e;
      double em[3];
      to_ply(e2.data(), em);
      const double ee[3] = {em[0] - old.strain[3 * e], em[1] - old.strain[3 * e + 1],
                            em[2] - old.strain[3 * e + 2]};
      double psi = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          psi += 0.5 * ee[i] * Qm[3 * i + j] * ee[j];
      if (!softened_first)
      {
        // Without plastic strain, also from the global stiffness.
        const auto& Q = secs[0].Q;
        double psi_g = 0;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
            psi_g += 0.5 * e2[i] * Q[3 * i + j] * e2[j];
        EXPECT_NEAR(psi, psi_g, 1e-12 * psi_g);
      }
      held += el.volume(e) * psi;
    }
    std::printf("%s: law %.9g + excess %.9g = booked %.12g, held %.12g N mm (rel. diff %.2e)\n",
                softened_first ? "softened first" : "from elastic", D2, R2, D2 + R2, held,
                std::abs(D2 + R2 - held) / held);
    EXPECT_GT(R2, 0);
    double gf_volume = 0; // the law dissipates at most Gf / lc per volume
    for (std::int32_t e = 0; e < el.size(); ++e)
      gf_volume += 0.5 / el.band_width(e) * el.volume(e);
    EXPECT_LE(D2, (1 + 1e-12) * gf_volume);
    EXPECT_NEAR(D2 + R2, held, 1e-12 * held);
    // Failed: no more stress, no more energy booked.
    double D3 = 0, R3 = 0, e3 = 0;
    el.add_internal_forces(st, field(strain_at(60.0)), f, true, std::span<double>(&e3, 1),
                           std::span<double>(&D3, 1), std::span<double>(&R3, 1));
    EXPECT_EQ(D3, 0.0);
    EXPECT_EQ(R3, 0.0);
    EXPECT_EQ(e3, 0.0);
  }
}

// The same in 3D (Solid3D, tetrahedra: one point each, so the cell strain
// is the point's), for the T800/P2302-19 ply of the plate case at 30
// degrees about z, from the elastic state: the booked energy equals
// 1/2 eps:C:eps V with C the section's global stiffness.
TEST(PlyFailure, AbruptFailureBooksTheElasticEnergyItHeld3D)
{
  const double angle = 30;
  const auto mat = test::t800();
  auto mesh = mesh::make_box(1, 1, 1, 4, 4, 4, mesh::CellType::tetrahedron4);
  element::Section sec;
  sec.name = "ply";
  sec.rho = mat.rho;
  sec.thickness = 1;
  sec.Q = material::rotate(material::plane_stress_stiffness(mat), angle);
  sec.C = material::rotate_about_z(material::stiffness_3d(mat), angle);
  auto& f = sec.failure;
  f.enabled = true;
  f.strengths.Xt = 2772, f.strengths.Xc = 3100, f.strengths.Yt = 79.3, f.strengths.Yc = 231,
  f.strengths.S12 = 132.8;
  f.angle_deg = angle;
  f.Qm = material::plane_stress_stiffness(mat);
  f.Cm = material::stiffness_3d(mat);
  f.E1 = mat.E1, f.E2 = mat.E2, f.G12 = mat.G12;
  f.Gf_fibre = 40, f.Gf_matrix = 1.0;
  f.crack = mesh::CrackMethod::none;
  const std::vector<element::Section> secs = {sec};
  std::vector<std::int32_t> sc(mesh.num_cells(), 0);
  element::Solid3D el;
  el.build(mesh.x, mesh.cells, mesh.offsets(), mesh.types(), sc, secs, "test", false);
  ASSERT_TRUE(el.has_failure());
  auto st = el.initial_state();
  // A general strain (tensor components), scaled: first below yield, then
  // in one step to 1000 times the first.
  const double g[3][3] = {{2e-4, 1e-4, -0.5e-4}, {1e-4, 6e-4, 0.8e-4}, {-0.5e-4, 0.8e-4, 1e-4}};
  auto field = [&](double k)
  {
    std::vector<double> u(mesh.x.size());
    for (std::int32_t n = 0; n < mesh.num_nodes(); ++n)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          u[3 * n + i] += k * g[i][j] * mesh.x[3 * n + j];
    return u;
  };
  std::vector<double> force(mesh.x.size(), 0.0);
  double energy = 0, D1 = 0, R1 = 0;
  el.add_internal_forces(st, field(1.0), force, true, std::span<double>(&energy, 1),
                         std::span<double>(&D1, 1), std::span<double>(&R1, 1));
  ASSERT_EQ(D1, 0.0) << "the first strain must be elastic";
  double D2 = 0, R2 = 0;
  const double k2 = 1000.0;
  el.add_internal_forces(st, field(k2), force, true, std::span<double>(&energy, 1),
                         std::span<double>(&D2, 1), std::span<double>(&R2, 1));
  for (const auto failed : st.failed)
    ASSERT_EQ(failed, 1);
  // Voigt [xx, yy, zz, xy, yz, xz], engineering shear.
  const double e[6] = {k2 * g[0][0],     k2 * g[1][1],     k2 * g[2][2],
                       2 * k2 * g[0][1], 2 * k2 * g[1][2], 2 * k2 * g[0][2]};
  double psi = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      psi += 0.5 * e[i] * sec.C[6 * i + j] * e[j];
  double volume = 0;
  for (std::int32_t c = 0; c < el.size(); ++c)
    volume += el.volume(c);
  const double held = psi * volume;
  std::printf("law %.9g + excess %.9g = booked %.12g, held %.12g N mm (rel. diff %.2e)\n", D2, R2,
              D2 + R2, held, std::abs(D2 + R2 - held) / held);
  EXPECT_GT(R2, 0);
  EXPECT_NEAR(D2 + R2, held, 1e-12 * held);
}
