/// The shared set-up of fdem-bench (see common.h): models, meshes, and the
/// library calls of every subject other than the solver's step.

#include "common.h"

#include "contact/penalty_contact.h"
#include "element/block_schedule.h"
#include "element/solid3d.h"
#include "element/tri3_plane_stress.h"
#include "material/elastic_material.h"
#include "material/hoffman.h"
#include "mesh/bodies.h"
#include "mesh/crack_former.h"
#include "mesh/mesh.h"

#include <malloc.h>
#include <unistd.h>

#include <array>
#include <fstream>
#include <limits>
#include <numbers>
#include <utility>

namespace fdem::bench
{
namespace
{

struct MeshSize
{
  double lx, ly;
  int nx, ny;
};

MeshSize mesh_size(std::int64_t elements)
{
  if (elements == beam_mesh)
    return {80.0, 2.0, 95, 20};
  return {100.0, 100.0, 224, 224};
}

/// T300-like carbon/epoxy ply (MPa, t/mm^3).
material::ElasticMaterial t300()
{
  material::ElasticMaterial m;
  m.name = "T300-like", m.orthotropic = true;
  m.E1 = 146800, m.E2 = m.E3 = 11400, m.G12 = m.G13 = 6184, m.G23 = 3800;
  m.nu12 = m.nu13 = 0.3, m.nu23 = 0.5, m.rho = 1.55e-9;
  return m;
}

/// The Hoffman failure model of a T300 ply, its strengths scaled by
/// `scale`, with fracture energies Gf_f (fibre) and Gf_m (matrix), N/mm.
element::SectionFailure t300_failure(double scale, double Gf_f, double Gf_m)
{
  const auto mat = t300();
  element::SectionFailure f;
  f.enabled = true;
  f.strengths.Xt = 1730 * scale, f.strengths.Xc = 1380 * scale;
  f.strengths.Yt = 66.5 * scale, f.strengths.Yc = 26.8 * scale, f.strengths.S12 = 133.7 * scale;
  f.Qm = material::plane_stress_stiffness(mat);
  f.E1 = mat.E1, f.E2 = mat.E2, f.G12 = mat.G12;
  f.Gf_fibre = Gf_f, f.Gf_matrix = Gf_m;
  return f;
}

/// A section of the T300 ply with its fibres at angle_deg from x: the
/// plane-stress stiffness (dim 2) or the 3D stiffness rotated about z.
element::Section t300_section(const std::string& name, double angle_deg, int dim)
{
  const auto mat = t300();
  element::Section sec;
  sec.name = name;
  if (dim == 3)
    sec.C = material::rotate_about_z(material::stiffness_3d(mat), angle_deg);
  else
    sec.Q = material::rotate(material::plane_stress_stiffness(mat), angle_deg);
  sec.rho = mat.rho;
  sec.thickness = 1.0;
  return sec;
}

/// A model of one T300 section on `mesh` (renumbered for locality), the
/// constant time function, no loads or constraints yet.
std::unique_ptr<model::Model> t300_model(mesh::Mesh mesh, double angle_deg, bool finite)
{
  auto m = std::make_unique<model::Model>();
  m->file = "fdem-bench";
  m->finite_strain = finite;
  m->mesh = std::move(mesh);
  mesh::reorder_for_locality(m->mesh);
  m->sections = {t300_section("T300", angle_deg, m->mesh.gdim)};
  m->section_of_cell.assign(static_cast<std::size_t>(m->mesh.num_cells()), 0);
  m->functions = {model::TimeFunction{}};
  m->time.end = 1.0; // far beyond any benchmark
  return m;
}

std::int32_t nearest_node(const mesh::Mesh& mesh, const std::vector<std::int32_t>& nodes, double x,
                          double y)
{
  std::int32_t best = nodes.front();
  double dbest = std::numeric_limits<double>::max();
  for (const std::int32_t n : nodes)
  {
    const double d = std::hypot(mesh.x[2 * n] - x, mesh.x[2 * n + 1] - y);
    if (d < dbest)
      dbest = d, best = n;
  }
  return best;
}

/// Fix both components of every node of a group.
void clamp(model::Model& m, const std::string& group)
{
  for (const std::int32_t n : m.mesh.find_group(group)->nodes)
    for (int d = 0; d < 2; ++d)
    {
      model::DofConstraint c;
      c.dof = 2 * n + d;
      c.kind = model::ConstraintKind::fixed;
      c.origin = "boundary[0] (" + group + ")";
      m.constraints.push_back(c);
    }
}

/// The bending-like initial velocity of the 2D cantilevers on an lx x ly
/// strip: amplitudes vx (along x) and vy (across).
void bending_velocity(model::Model& m, double lx, double ly, double vx, double vy)
{
  const std::int32_t nn = m.mesh.num_nodes();
  m.initial_velocity.assign(2 * static_cast<std::size_t>(nn), 0.0);
  for (std::int32_t n = 0; n < nn; ++n)
  {
    const double xr = m.mesh.x[2 * n] / lx, yr = m.mesh.x[2 * n + 1] / ly;
    m.initial_velocity[2 * n] = vx * (yr - 0.5) * std::cos(0.5 * std::numbers::pi * xr);
    m.initial_velocity[2 * n + 1] = -vy * std::sin(0.5 * std::numbers::pi * xr);
  }
}

/// The cells met by a vertical line x = x0 from the bottom edge up to
/// height h (one request each, crack direction along y).
std::vector<mesh::CrackRequest> crack_line(const solver::ExplicitSolver& s, double x0, double h)
{
  std::vector<mesh::CrackRequest> r;
  const auto x = s.coordinates();
  const auto cells = s.cells();
  for (std::size_t c = 0; c < cells.size() / 3; ++c)
  {
    double lo = 1e300, hi = -1e300, yc = 0;
    for (int k = 0; k < 3; ++k)
    {
      const std::int32_t n = cells[3 * c + k];
      lo = std::min(lo, x[2 * n]), hi = std::max(hi, x[2 * n]);
      yc += x[2 * n + 1] / 3;
    }
    if (lo < x0 && hi > x0 && yc < h)
      r.push_back({static_cast<std::int32_t>(c), 0.0, 1.0});
  }
  return r;
}

/// The Morton code of cell (i, j[, l]) of a grid: `dim` bits interleaved.
std::uint64_t morton(int dim, std::uint64_t i, std::uint64_t j, std::uint64_t l)
{
  std::uint64_t code = 0;
  const int bits = dim == 2 ? 16 : 11;
  for (int b = 0; b < bits; ++b)
  {
    code |= ((i >> b) & 1U) << (dim * b) | ((j >> b) & 1U) << (dim * b + 1);
    if (dim == 3)
      code |= ((l >> b) & 1U) << (3 * b + 2);
  }
  return code;
}

} // namespace

// ---------------------------------------------------------------------------
// Models

std::unique_ptr<model::Model> make_cantilever(std::int64_t elements, double angle_deg)
{
  const MeshSize s = mesh_size(elements);
  // The elastic step of the targets (and of the minimal loop) is linear;
  // BM_elastic_step_finite switches to the total Lagrangian kinematics.
  auto m = t300_model(mesh::make_rectangle(s.lx, s.ly, s.nx, s.ny), angle_deg, false);
  m->title = "cantilever";
  clamp(*m, "left");
  const std::int32_t tip =
      nearest_node(m->mesh, m->mesh.find_group("right")->nodes, s.lx, s.ly / 2);
  m->loads.push_back({2 * tip + 1, -10.0, 0});
  bending_velocity(*m, s.lx, s.ly, 100.0, 1000.0);
  m->time.dt = 0; // automatic: safety_factor * stable limit
  return m;
}

std::unique_ptr<model::Model> make_failure_model(double plastic_permille)
{
  auto model = make_cantilever(big_mesh, 0);
  model->sections[0].failure = t300_failure(1.0, 40, 2);
  if (plastic_permille <= 0)
    return model;
  auto weak = model->sections[0];
  weak.name = "weak";
  weak.failure = t300_failure(7.5e-4, 1e3, 1e3);
  model->sections.push_back(weak);
  // The patch: the cells nearest the clamped corner (0, 0).
  const auto nc = static_cast<std::size_t>(model->mesh.num_cells());
  std::vector<std::pair<double, std::int32_t>> d(nc);
  for (std::size_t c = 0; c < nc; ++c)
  {
    double xc = 0, yc = 0;
    for (int k = 0; k < 3; ++k)
    {
      xc += model->mesh.x[2 * model->mesh.cells[3 * c + k]] / 3;
      yc += model->mesh.x[2 * model->mesh.cells[3 * c + k] + 1] / 3;
    }
    d[c] = {xc * xc + yc * yc, static_cast<std::int32_t>(c)};
  }
  const auto n_weak = static_cast<std::size_t>(plastic_permille * 1e-3 * static_cast<double>(nc));
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(n_weak), d.end());
  for (std::size_t i = 0; i < n_weak; ++i)
    model->section_of_cell[static_cast<std::size_t>(d[i].second)] = 1;
  return model;
}

std::unique_ptr<model::Model> make_layered_model(bool contact)
{
  constexpr int plies = 8, layers = 4;
  const double length = 425.0, ply = 1.0;
  auto m = std::make_unique<model::Model>();
  m->file = "fdem-bench";
  m->title = "layered cantilever";
  m->bodies.clear();
  for (int p = 0; p < plies; ++p)
  {
    const int nx = p % 2 == 0 ? 1700 : 1417;
    auto ply_mesh = mesh::make_rectangle(length, ply, nx, layers);
    mesh::append(m->mesh, ply_mesh, 0.0, p * ply, "_" + std::to_string(p));
    m->bodies.push_back("ply" + std::to_string(p));
    m->body_of_cell.insert(m->body_of_cell.end(), static_cast<std::size_t>(ply_mesh.num_cells()),
                           p);
    m->section_of_cell.insert(m->section_of_cell.end(),
                              static_cast<std::size_t>(ply_mesh.num_cells()), p % 2);
  }
  // Reordering permutes cells: carry body and section through the cell groups.
  mesh::reorder_for_locality(m->mesh);
  for (int p = 0; p < plies; ++p)
    for (auto c : m->mesh.find_group("domain_" + std::to_string(p))->cells)
    {
      m->body_of_cell[static_cast<std::size_t>(c)] = p;
      m->section_of_cell[static_cast<std::size_t>(c)] = p % 2;
    }
  m->sections = {t300_section("0", 0.0, 2), t300_section("90", 90.0, 2)};
  m->functions = {model::TimeFunction{}};
  for (int p = 0; p + 1 < plies; ++p)
  {
    contact::InterfaceSpec sp;
    sp.body_a = p;
    sp.body_b = p + 1;
    sp.tolerance = 1e-6;
    sp.law = {1e5, 80.0, 100.0, 0.969, 1.719, 2.284, contact::MixedMode::benzeggagh_kenane};
    sp.name = "interface" + std::to_string(p);
    m->interfaces.push_back(sp);
    if (contact)
      m->contacts.push_back({p, p + 1, {1e5, 1e5, 0.3}});
  }
  for (int p = 0; p < plies; ++p)
    clamp(*m, "left_" + std::to_string(p));
  bending_velocity(*m, length, plies * ply, 10.0, 100.0);
  m->time.end = 1.0;
  return m;
}

std::unique_ptr<model::Model> make_crack_model()
{
  auto model = make_cantilever(big_mesh, 0);
  model->finite_strain = true;
  model->sections[0].failure = t300_failure(1.0, 40, 2);
  model->sections[0].failure.crack = mesh::CrackMethod::split;
  model->contacts.push_back({0, 0, contact::ContactLaw{1e5, 1e5, 0.3}});
  return model;
}

std::unique_ptr<model::Model> make_crack_model_on(const solver::ExplicitSolver& cracked)
{
  auto fresh = make_crack_model();
  auto& m = *fresh;
  m.mesh.x.assign(cracked.coordinates().begin(), cracked.coordinates().end());
  m.mesh.cells.assign(cracked.cells().begin(), cracked.cells().end());
  m.mesh.groups.clear();
  // Renumbered for locality as a mesh read from a file is; then the same
  // clamp (by position) and the same initial velocity field.
  mesh::reorder_for_locality(m.mesh);
  m.section_of_cell.assign(static_cast<std::size_t>(m.mesh.num_cells()), 0);
  m.constraints.clear();
  m.loads.clear();
  bending_velocity(m, 100.0, 100.0, 100.0, 1000.0);
  for (std::int32_t n = 0; n < m.mesh.num_nodes(); ++n)
    if (m.mesh.x[2 * n] < 1e-9)
      for (int d = 0; d < 2; ++d)
        m.constraints.push_back({2 * n + d, model::ConstraintKind::fixed, 0.0, 0, "left"});
  return fresh;
}

std::unique_ptr<model::Model> make_plate_3d(mesh::CellType type, double angle_deg, bool finite)
{
  auto m = t300_model(mesh::make_box(100.0, 100.0, 2.0, 160, 160, 2, type), angle_deg, finite);
  const std::int32_t nn = m->mesh.num_nodes();
  m->initial_velocity.resize(3 * static_cast<std::size_t>(nn));
  for (std::int32_t n = 0; n < nn; ++n)
  {
    const double xr = m->mesh.x[3 * n] / 100.0;
    m->initial_velocity[3 * n + 2] = -1000.0 * std::sin(0.5 * std::numbers::pi * xr);
    if (m->mesh.x[3 * n] < 1e-9)
      for (int d = 0; d < 3; ++d)
        m->constraints.push_back({3 * n + d, model::ConstraintKind::fixed, 0.0, 0, "left"});
  }
  return m;
}

WarmCantilever::WarmCantilever()
{
  for (int i = 0; i < warmup_steps; ++i)
    solver.step();
}

// ---------------------------------------------------------------------------
// What the solver holds

std::int64_t num_elements(const solver::ExplicitSolver& s)
{
  if (s.dim() == 2)
    return static_cast<std::int64_t>(s.cells().size() / 3);
  return static_cast<std::int64_t>(s.cell_offsets().size()) - 1;
}

int num_colours(const solver::ExplicitSolver& s)
{
  return s.elements().schedule().num_colours();
}

BondCounts bond_counts(const solver::ExplicitSolver& s)
{
  return {s.bonds().stats().bonds, s.bonds().stats().failed};
}

PlasticCounts plastic_counts(const solver::ExplicitSolver& s)
{
  PlasticCounts c;
  const auto& state = s.material_state();
  for (std::int32_t e = 0; e < s.elements().size(); ++e)
  {
    c.plastic += state.history_of(e)[0] > 0; // kappa (HoffmanLaw)
    c.failed += state.failed[e];
  }
  return c;
}

// ---------------------------------------------------------------------------
// Element sets on their own

struct Elements::Impl
{
  const model::Model& model;
  bool affine_wedges = true;
  element::Tri3PlaneStress triangles;
  element::Solid3D solids;
  element::MaterialState state; ///< the set's material state
  const element::ElementSet& set() const
  {
    return model.mesh.gdim == 3 ? static_cast<const element::ElementSet&>(solids) : triangles;
  }
};

Elements::Elements(const model::Model& model, bool affine_wedges)
    : impl_(new Impl{model, affine_wedges, {}, {}, {}})
{
}
Elements::~Elements() = default;

void Elements::build()
{
  const auto& m = impl_->model;
  const auto& mesh = m.mesh;
  if (mesh.gdim == 3)
    impl_->solids.build(mesh.x, mesh.cells, mesh.offsets(), mesh.types(), m.section_of_cell,
                        m.sections, "bench", m.finite_strain, element::Solid3D::default_block_size,
                        impl_->affine_wedges);
  else
    impl_->triangles.build(mesh.x, mesh.cells, m.section_of_cell, m.sections, mesh.source,
                           m.finite_strain);
  impl_->state = impl_->set().initial_state();
}

double Elements::stable_dt() const
{
  return impl_->set().stable_time_step(impl_->model.mesh.x).dt;
}

void Elements::add_forces(std::span<const double> u, std::span<double> f, bool energy)
{
  double slot = 0;
  impl_->set().add_internal_forces(impl_->state, u, f, energy, std::span<double>(&slot, 1), {}, {});
}

std::int32_t Elements::size() const
{
  return impl_->set().size();
}

std::size_t Elements::memory_bytes() const
{
  return impl_->set().memory_bytes();
}

std::size_t colour_blocks(const model::Model& model)
{
  const auto s = element::make_block_schedule(model.mesh.cells, 3, model.mesh.num_nodes(),
                                              element::Tri3PlaneStress::default_block_size);
  return s.blocks.size();
}

// ---------------------------------------------------------------------------
// Contact on its own

struct ContactCheckerboard::Impl
{
  int dim = 2;
  std::vector<double> x, u, f;
  std::vector<std::int32_t> node_body;
  std::int64_t boundary_nodes = 0;
  contact::PenaltyContact contact;
  double dissipated = 0;
  std::int64_t toggle = 0;

  const contact::ContactStats& stats() const { return contact.stats(); }
};

ContactCheckerboard::ContactCheckerboard(int dim, std::int64_t boundary_nodes) : impl_(new Impl)
{
  auto& d = *impl_;
  d.dim = dim;
  const int corners = dim == 2 ? 4 : 8; // boundary nodes per square or cube
  const auto count = static_cast<std::int32_t>(boundary_nodes / corners);
  const double root =
      dim == 2 ? std::sqrt(static_cast<double>(count)) : std::cbrt(static_cast<double>(count));
  const auto side = static_cast<std::int32_t>(std::ceil(root));
  const double pitch = 1.05; // gap 0.05 between squares or cubes
  std::vector<std::pair<std::uint64_t, std::int32_t>> order;
  for (std::int32_t k = 0; k < count; ++k)
    order.emplace_back(morton(dim, k % side, (k / side) % side, k / (side * side)), k);
  std::sort(order.begin(), order.end());
  std::vector<std::int32_t> cells, offsets{0}, body;
  for (const auto& [code, k] : order)
  {
    const std::int32_t i = k % side, j = (k / side) % side, l = dim == 2 ? 0 : k / (side * side);
    const auto n0 = static_cast<std::int32_t>(d.x.size() / dim);
    const std::int32_t b = (i + j + l) % 2;
    for (int c = 0; c < corners; ++c) // counter-clockwise, bottom then top
    {
      const int cx = (c % 4 == 1 || c % 4 == 2) ? 1 : 0, cy = c % 4 >= 2 ? 1 : 0;
      d.x.insert(d.x.end(), {i * pitch + cx, j * pitch + cy});
      if (dim == 3)
        d.x.push_back(l * pitch + (c >= 4 ? 1 : 0));
    }
    if (dim == 2) // two triangles
    {
      cells.insert(cells.end(), {n0, n0 + 1, n0 + 2, n0, n0 + 2, n0 + 3});
      body.insert(body.end(), {b, b});
    }
    else // one hexahedron
    {
      for (int c = 0; c < 8; ++c)
        cells.push_back(n0 + c);
      offsets.push_back(offsets.back() + 8);
      body.push_back(b);
    }
  }
  const auto nn = static_cast<std::int32_t>(d.x.size() / dim);
  const int npc = dim == 2 ? 3 : 8;
  d.node_body.resize(nn);
  for (std::size_t c = 0; c < body.size(); ++c)
    for (int j = 0; j < npc; ++j)
      d.node_body[cells[npc * c + j]] = body[c];
  const std::vector<mesh::CellType> types(dim == 2 ? 0 : body.size(), mesh::CellType::hexahedron8);
  const std::vector<double> thickness(body.size(), 1.0);
  const auto surface = mesh::extract_surface(dim, cells, offsets, types, thickness, nn);
  const std::vector<contact::ContactLaw> laws = {{1e5, 1e5, 0.3}};
  const std::vector<std::int32_t> pairs = {-1, 0, 0, -1};
  d.contact.build(surface, d.node_body, d.x, 2, laws, pairs);
  d.boundary_nodes = static_cast<std::int64_t>(dim == 2 ? surface.segments.nodes.size()
                                                        : surface.faces.nodes.size());
  d.u.assign(d.x.size(), 0.0);
  d.f.assign(d.x.size(), 0.0);
  // Press the squares or cubes of body 1 into their neighbours so that the
  // narrow phase has active pairs (0.06 > the 0.05 gap, along x).
  for (std::int32_t n = 0; n < nn; ++n)
    if (d.node_body[n] == 1)
      d.u[dim * n] = 0.06 * ((n / corners) % 2 == 0 ? 1 : -1);
  step();
}

ContactCheckerboard::~ContactCheckerboard() = default;

void ContactCheckerboard::move()
{
  auto& d = *impl_;
  const double shift = (++d.toggle % 2) ? 0.3 : 0.0;
  for (std::size_t n = 0; n < d.node_body.size(); ++n)
    d.u[d.dim * n + 1] = shift;
}

void ContactCheckerboard::step()
{
  auto& d = *impl_;
  d.contact.add_forces(d.x, d.u, d.f, d.dissipated);
  benchmark::DoNotOptimize(d.f.data());
}

std::int64_t ContactCheckerboard::boundary_nodes() const
{
  return impl_->boundary_nodes;
}

std::int64_t ContactCheckerboard::candidates() const
{
  return impl_->stats().candidates;
}

std::int64_t ContactCheckerboard::active() const
{
  return impl_->stats().active;
}

std::size_t ContactCheckerboard::memory_bytes() const
{
  return impl_->contact.memory_bytes();
}

// ---------------------------------------------------------------------------
// The plane-stress Hoffman return on its own

struct HoffmanPoints::Impl
{
  material::HoffmanPlaneStress h;
  material::Stiffness2D Q{};
  material::Softening matrix, fibre;
  std::vector<std::array<double, 3>> eps;
  std::vector<material::PlasticState> start, work;
  std::vector<const material::Softening*> law;
};

HoffmanPoints::HoffmanPoints(bool elastic, int n) : impl_(new Impl)
{
  auto& d = *impl_;
  const auto mat = t300();
  material::Strengths st;
  st.Xt = 1730, st.Xc = 1380, st.Yt = 66.5, st.Yc = 26.8, st.S12 = 133.7;
  d.h = material::hoffman_plane_stress(st);
  d.Q = material::plane_stress_stiffness(mat);
  d.matrix = material::softening_for(st.Yt, 2.0, 0.5);
  d.fibre = material::softening_for(st.Xt, 40.0, 0.5);
  const auto un = static_cast<std::size_t>(n);
  d.eps.resize(un), d.start.resize(un), d.work.resize(un), d.law.resize(un);
  std::uint32_t seed = 11;
  auto rnd = [&seed]
  {
    seed = seed * 1664525u + 1013904223u;
    return static_cast<double>(seed >> 8) / static_cast<double>(1u << 24);
  };
  const auto& Q = d.Q;
  for (std::size_t k = 0; k < un; ++k)
  {
    const double e[3] = {0.01 * (rnd() - 0.5), 0.01 * (rnd() - 0.5), 0.02 * (rnd() - 0.5)};
    double se[3];
    for (int i = 0; i < 3; ++i)
      se[i] = Q[3 * i] * e[0] + Q[3 * i + 1] * e[1] + Q[3 * i + 2] * e[2];
    d.law[k] =
        material::failure_mode(d.h, se) == material::FailureMode::fibre ? &d.fibre : &d.matrix;
    d.start[k].kappa = 0.5 * d.law[k]->kappa_u * rnd();
    const double sb = 1 - d.start[k].kappa / d.law[k]->kappa_u;
    double lo = 0, hi = 100;
    for (int it = 0; it < 100; ++it)
    {
      const double mid = 0.5 * (lo + hi);
      const double sg[3] = {mid * se[0], mid * se[1], mid * se[2]};
      (material::hoffman_phi(d.h, sg, sb) > 0 ? hi : lo) = mid;
    }
    const double over = elastic ? 0.98 : 1.001 + 0.02 * rnd();
    d.eps[k] = {over * hi * e[0], over * hi * e[1], over * hi * e[2]};
  }
}

HoffmanPoints::~HoffmanPoints() = default;

HoffmanPoints::Totals HoffmanPoints::return_all()
{
  auto& d = *impl_;
  Totals t;
  d.work = d.start;
  for (std::size_t k = 0; k < d.eps.size(); ++k)
  {
    double sig[3];
    const auto r = material::hoffman_return(d.h, d.Q, *d.law[k], d.eps[k].data(), d.work[k], sig);
    t.failures += !r.converged || r.failed;
    t.iterations += r.iterations;
    benchmark::DoNotOptimize(sig);
  }
  return t;
}

int HoffmanPoints::size() const
{
  return static_cast<int>(impl_->eps.size());
}

// ---------------------------------------------------------------------------
// Topology changes

void form_crack_line(solver::ExplicitSolver& s, double x0, double h)
{
  s.form_cracks(crack_line(s, x0, h));
}

long cracks_formed(const solver::ExplicitSolver& s)
{
  return s.crack_stats().cracks;
}

// ---------------------------------------------------------------------------
// Measuring

double rss_bytes()
{
  // Freed memory back to the system first: else pages freed by an earlier
  // benchmark (the crack batches leave many) are reused without a page
  // fault and a constructor's RSS increase reads 0.
  malloc_trim(0);
  std::ifstream statm("/proc/self/statm");
  double size = 0, resident = 0;
  statm >> size >> resident;
  return resident * static_cast<double>(sysconf(_SC_PAGESIZE));
}

double check_energy(benchmark::State& state, const solver::ExplicitSolver& s, double limit)
{
  const double err = s.energies().error();
  if (!std::isfinite(err) || err > limit)
  {
    const std::string msg = "energy audit error " + std::to_string(err) + " after " +
                            std::to_string(s.step_count()) + " steps";
    state.SkipWithError(msg.c_str());
  }
  return err;
}

} // namespace fdem::bench
