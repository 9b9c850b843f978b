#include "model/model_file.h"

#include "core/error.h"
#include "element/law_registry.h"
#include "io/toml_reader.h"
#include "material/material_library.h"
#include "mesh/bodies.h"
#include "mesh/gmsh_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace fdem::model
{

namespace
{

using io::TableReader;
constexpr double inf = std::numeric_limits<double>::infinity();

int component_index(const TableReader& t, std::string_view key, const std::string& c, int gd)
{
  if (c == "x")
    return 0;
  if (c == "y")
    return 1;
  if (c == "z" && gd == 3)
    return 2;
  t.fail(key, gd == 3 ? "components are \"x\", \"y\" or \"z\""
                      : "components are \"x\" or \"y\" (the mesh is 2D)");
}

const char* component_name(int k)
{
  return k == 0 ? "x" : k == 1 ? "y" : "z";
}

/// Whether component k's key (x, y or z) is given in t; z in a 2D mesh
/// (gd = 2) is an error.
bool component_given(const TableReader& t, int k, int gd)
{
  const char* c = component_name(k);
  if (!t.has(c))
    return false;
  if (k >= gd)
    t.fail(c, "the mesh is 2D");
  return true;
}

double distance(const mesh::Mesh& m, std::int32_t n, std::span<const double> at)
{
  double d2 = 0;
  for (int d = 0; d < m.gdim; ++d)
    d2 += (m.x[m.gdim * n + d] - at[d]) * (m.x[m.gdim * n + d] - at[d]);
  return std::sqrt(d2);
}

std::string point_text(const mesh::Mesh& m, std::int32_t n)
{
  return m.gdim == 3
             ? fmt::format("({:.6g}, {:.6g}, {:.6g})", m.x[3 * n], m.x[3 * n + 1], m.x[3 * n + 2])
             : fmt::format("({:.6g}, {:.6g})", m.x[2 * n], m.x[2 * n + 1]);
}

/// The function named (or given inline) under `key`, as an index into
/// model.functions; 0 (constant 1) when absent.
std::int32_t function_ref(const TableReader& t, const std::map<std::string, std::int32_t>& named)
{
  const toml::node* n = t.node("function");
  if (!n)
    return 0;
  if (auto s = n->as_string())
  {
    auto it = named.find(s->get());
    if (it == named.end())
      t.fail("function", "no such function in [functions]");
    return it->second;
  }
  t.fail("function", "must name a table of [functions]");
}

const mesh::PhysicalGroup& group_ref(const TableReader& t, const Model& model,
                                     std::string_view key = "group")
{
  const std::string name = t.string(key);
  const auto* g = model.mesh.find_group(name);
  if (!g)
  {
    std::string known;
    for (const auto& gg : model.mesh.groups)
      known += (known.empty() ? "" : ", ") + gg.name;
    t.fail(key, fmt::format("mesh {} has no physical group of that name (it has: {})",
                            model.mesh.source, known.empty() ? "none" : known));
  }
  return *g;
}

/// The index of a body by name, or an error under `key` listing the bodies.
std::int32_t body_ref(const TableReader& t, std::string_view key, const Model& model,
                      const std::string& name)
{
  for (std::size_t i = 0; i < model.bodies.size(); ++i)
    if (model.bodies[i] == name)
      return static_cast<std::int32_t>(i);
  std::string known;
  for (const auto& b : model.bodies)
    known += (known.empty() ? "" : ", ") + b;
  t.fail(key, fmt::format("no body named '{}' (bodies: {})", name, known));
}

/// The largest cell diameter of the mesh (the largest distance between two
/// nodes of one cell): every point of the mesh lies within it of a node.
double largest_cell_diameter(const mesh::Mesh& m)
{
  double h = 0;
  for (std::int32_t c = 0; c < m.num_cells(); ++c)
  {
    const auto n = m.cell(c);
    for (std::size_t a = 0; a < n.size(); ++a)
      for (std::size_t b = a + 1; b < n.size(); ++b)
        h = std::max(h, distance(m, n[a], std::span<const double>(&m.x[m.gdim * n[b]], m.gdim)));
  }
  return h;
}

/// The node nearest to `at` (among the nodes with in_set[n] != 0 if in_set
/// is given), for a point load or probe under `key`. A point further than
/// the largest cell diameter h from every node lies outside the mesh: an
/// input error that prints the distance and the limit.
std::int32_t nearest_node(const TableReader& t, std::string_view key, const mesh::Mesh& m,
                          std::span<const double> at, double h, double& dist,
                          const std::vector<std::uint8_t>* in_set = nullptr)
{
  std::int32_t best = -1;
  double bd = std::numeric_limits<double>::infinity();
  for (std::int32_t n = 0; n < m.num_nodes(); ++n)
    if (!in_set || (*in_set)[n])
    {
      const double d = distance(m, n, at);
      if (d < bd || best < 0)
        bd = d, best = n;
    }
  if (best < 0 || !(bd <= h))
    t.fail(key, fmt::format("lies off the mesh: {:.6g} mm from the nearest node{}{}, more than "
                            "the limit {:.6g} mm (the largest element size of {}: every point "
                            "of the mesh lies within it of a node)",
                            bd, in_set ? " of the body" : "",
                            best < 0 ? "" : fmt::format(" {}", point_text(m, best)), h, m.source));
  dist = bd;
  return best;
}

/// The largest Coulomb friction coefficient a [[contact]] accepts.
constexpr double max_friction = 10;
/// The largest 2D (plane-stress) thickness, relative to the mesh's extent.
constexpr double max_thickness_ratio = 1000;

/// Characteristic mesh size, for geometric tolerances.
double mesh_extent(const mesh::Mesh& m)
{
  const int gd = m.gdim;
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::int32_t n = 0; n < m.num_nodes(); ++n)
    for (int d = 0; d < gd; ++d)
      lo[d] = std::min(lo[d], m.x[gd * n + d]), hi[d] = std::max(hi[d], m.x[gd * n + d]);
  double e = 0;
  for (int d = 0; d < gd; ++d)
    e = std::max(e, hi[d] - lo[d]);
  return e;
}

class ConstraintSet
{
public:
  explicit ConstraintSet(int gd) : gd_(gd) {}
  void add(const TableReader& t, DofConstraint c)
  {
    auto [it, inserted] = index_.try_emplace(c.dof, list_.size());
    if (inserted)
    {
      list_.push_back(std::move(c));
      return;
    }
    const DofConstraint& o = list_[it->second];
    if (o.kind != c.kind || o.value != c.value || o.function != c.function)
      t.fail_table(fmt::format("node {} component {} is constrained differently by {} and {}",
                               c.dof / gd_, component_name(c.dof % gd_), o.origin, c.origin));
  }
  std::vector<DofConstraint> take() { return std::move(list_); }

private:
  int gd_ = 2;
  std::map<std::int32_t, std::size_t> index_;
  std::vector<DofConstraint> list_;
};

/// The [meshing] table: what gmsh may do, and for how long, while it reads
/// the mesh.
mesh::ReadOptions meshing_options(const TableReader& top)
{
  mesh::ReadOptions o;
  if (auto m = top.optional_table("meshing"))
  {
    o.allow_commands = m->boolean("allow_commands", false);
    o.time_limit = m->positive("time_limit", o.time_limit);
    if (m->has("memory_limit"))
    {
      const double mib = m->positive("memory_limit");
      if (mib > 1e9)
        m->fail("memory_limit", "must be at most 1e9 (MiB)");
      o.memory_limit = static_cast<std::uint64_t>(mib * 1048576.0);
    }
    m->finish();
  }
  return o;
}

/// A part that forms cracks: its body needs contact with itself.
struct CrackPart
{
  std::string group, body, where;
};

/// What the section readers share besides the model: the file, the named
/// functions, the mesh's scales, and the parts that form cracks.
struct ReadContext
{
  ReadContext(std::string model_file, std::filesystem::path folder)
      : file(std::move(model_file)), dir(std::move(folder))
  {
  }
  std::string file;                              ///< the model file, for locations
  std::filesystem::path dir;                     ///< its folder: relative paths start there
  std::map<std::string, std::int32_t> functions; ///< [functions] by name
  double extent = 0;                             ///< mesh_extent, for geometric limits
  double tol = 0;   ///< coordinates equal up to round-off (1e-9 extent)
  double h_max = 0; ///< the largest cell diameter: point loads and probes
  std::vector<CrackPart> crack_parts;
};

/// A part's cells, with their section and body.
struct PartRef
{
  std::string group;
  std::int32_t section, body;
};

/// kinematics = "auto", "finite" or "small".
std::string read_kinematics(const TableReader& top)
{
  const std::string kinematics = top.string("kinematics", "auto");
  if (kinematics != "auto" && kinematics != "finite" && kinematics != "small")
    top.fail("kinematics", "must be \"auto\", \"finite\" (total Lagrangian) or \"small\" "
                           "(linear)");
  return kinematics;
}

/// mesh = "file.msh" (relative to the model file) with the [meshing] table,
/// reordered for locality.
void read_mesh(const TableReader& top, const ReadContext& ctx, Model& model)
{
  const std::string mesh_file = top.string("mesh");
  const auto mp = std::filesystem::path(mesh_file).is_absolute() ? std::filesystem::path(mesh_file)
                                                                 : ctx.dir / mesh_file;
  // The non-throwing test: a name the system refuses (too long, say) is
  // an input error like a missing file.
  std::error_code ec;
  if (!std::filesystem::exists(mp, ec))
    top.fail("mesh",
             ec ? fmt::format("cannot access the mesh file {}: {}", mp.string(), ec.message())
                : fmt::format("mesh file {} does not exist", mp.string()));
  model.mesh = mesh::read_gmsh(mp, meshing_options(top));
  mesh::reorder_for_locality(model.mesh);
}

/// [functions]: model.functions[0] is the constant 1; returns the index of
/// every named function.
std::map<std::string, std::int32_t> read_functions(const TableReader& top, Model& model)
{
  model.functions.emplace_back();
  std::map<std::string, std::int32_t> named;
  if (auto fns = top.optional_table("functions"))
    for (const auto& name : fns->keys())
    {
      named[name] = static_cast<std::int32_t>(model.functions.size());
      model.functions.push_back(parse_time_function(fns->table(name), name));
    }
  return named;
}

/// The index of a body by name, added if new.
std::int32_t add_body(Model& model, const std::string& name)
{
  for (std::size_t i = 0; i < model.bodies.size(); ++i)
    if (model.bodies[i] == name)
      return static_cast<std::int32_t>(i);
  model.bodies.push_back(name);
  return static_cast<std::int32_t>(model.bodies.size() - 1);
}

/// The material a part names, or an error listing the known ones.
const material::ElasticMaterial&
part_material(const TableReader& p, const material::MaterialLibrary& lib, const std::string& name)
{
  auto it = lib.find(name);
  if (it == lib.end())
  {
    std::string known;
    for (const auto& [k, v] : lib)
      known += (known.empty() ? "" : ", ") + k;
    p.fail("material", fmt::format("unknown material (known: {})", known));
  }
  return it->second;
}

/// A part's thickness: given in 2D (plane stress), that of the mesh in 3D.
double read_thickness(const TableReader& p, int gd, double extent)
{
  if (gd == 2)
  {
    const double thickness = p.positive("thickness");
    if (thickness > max_thickness_ratio * extent)
      p.fail("thickness", fmt::format("must be at most {:g} times the extent of the mesh ({:g} "
                                      "mm), {:g} mm: a thicker section is not in plane stress",
                                      max_thickness_ratio, extent, max_thickness_ratio * extent));
    return thickness;
  }
  if (p.has("thickness"))
    p.fail("thickness", "is for 2D meshes; a 3D part's thickness is that of its mesh");
  return 1.0;
}

/// A part's [parts.failure] table: the intra-ply failure model of its
/// section s, from the material m (named `material` in messages) at the
/// ply angle (degrees), in a mesh of dimension gd.
void read_section_failure(const TableReader& f, const std::string& material,
                          const material::ElasticMaterial& m, double angle, int gd,
                          element::Section& s)
{
  // Intra-ply failure: a law of the registry (element/law_registry.h),
  // e.g. the Hoffman criterion with fracture-energy softening (paper
  // section 6), from the material's strengths and the law's keys.
  const std::string fm = f.string("model");
  const element::LawEntry* law = element::find_law(fm);
  if (!law)
    f.fail("model", fmt::format("must be {} (the intra-ply failure laws)", element::law_names()));
  auto& sf = s.failure;
  sf.enabled = true;
  sf.law = fm;
  sf.strengths = m.strength;
  sf.angle_deg = angle;
  sf.Qm = material::plane_stress_stiffness(m);
  sf.Cm = material::stiffness_3d(m);
  sf.E1 = m.E1, sf.E2 = m.E2, sf.G12 = m.G12;
  law->read(f, sf);
  if (const auto why = law->problem(sf); !why.empty())
    f.fail_table(fmt::format("material '{}': {}", material, why));
  const std::string bw = f.string("band_width", "across_crack");
  if (gd == 2 && bw != "across_crack" && bw != "sqrt_area")
    f.fail("band_width", "must be 'across_crack' (the element's width across the crack) "
                         "or 'sqrt_area' (sqrt(A), paper eq 20)");
  if (gd == 3 && bw != "across_crack" && bw != "cbrt_volume")
    f.fail("band_width", "must be 'across_crack' (the element's width across the crack) "
                         "or 'cbrt_volume' (the cube root of the element's volume)");
  sf.projected_band = bw == "across_crack";
  // 3D: the default is none (the failed band stays smeared).
  const std::string crack = f.string("crack", gd == 3 ? "none" : "split");
  if (crack == "split")
    sf.crack = mesh::CrackMethod::split;
  else if (crack == "separate")
    sf.crack = mesh::CrackMethod::separate;
  else if (crack == "none")
    sf.crack = mesh::CrackMethod::none;
  else
    f.fail("crack", "must be 'split' (through the failed element, paper Figure 4), "
                    "'separate' (along an existing edge) or 'none'");
  f.finish();
}

/// Give the cells of group g to section sid (owner: the section of every
/// cell so far, -1 for none): a cell of two parts is an error.
void claim_cells(const TableReader& p, const mesh::PhysicalGroup& g, std::int32_t sid,
                 std::vector<std::int32_t>& owner, const Model& model)
{
  for (auto c : g.cells)
  {
    if (owner[c] == sid)
      p.fail("group", fmt::format("the group lists cell {} twice (a duplicate element in {})", c,
                                  model.mesh.source));
    if (owner[c] >= 0)
      p.fail("group",
             fmt::format("cell {} already belongs to part '{}'", c, model.sections[owner[c]].name));
    owner[c] = sid;
  }
}

/// One [[parts]] entry: its section (added to model.sections) and body.
PartRef read_part(const TableReader& p, const material::MaterialLibrary& lib, ReadContext& ctx,
                  std::vector<std::int32_t>& owner, Model& model)
{
  const int gd = model.mesh.gdim;
  const auto& g = group_ref(p, model);
  if (g.dim != gd || g.cells.empty())
    p.fail("group", gd == 3 ? "a part must be a volume physical group with cells (the mesh "
                              "is 3D)"
                            : "a part must be a surface physical group with triangles");
  const std::string mname = p.string("material");
  const auto& mat = part_material(p, lib, mname);
  element::Section s;
  s.name = g.name;
  s.rho = mat.rho;
  s.thickness = read_thickness(p, gd, ctx.extent);
  const double angle = material::read_angle(p, "angle", 0.0);
  s.Q = material::rotate(material::plane_stress_stiffness(mat), angle);
  s.C = material::rotate_about_z(material::stiffness_3d(mat), angle);
  const std::string body = p.string("body", "continuum");
  if (body.empty())
    p.fail("body", "a body name must not be empty");
  if (auto f = p.optional_table("failure"))
  {
    read_section_failure(*f, mname, mat, angle, gd, s);
    if (s.failure.crack != mesh::CrackMethod::none)
      ctx.crack_parts.push_back(
          {g.name, body,
           io::location(ctx.file, f->has("crack") ? f->node("crack") : f->node("model"))});
  }
  p.finish();
  const auto sid = static_cast<std::int32_t>(model.sections.size());
  claim_cells(p, g, sid, owner, model);
  model.sections.push_back(std::move(s));
  return {g.name, sid, add_body(model, body)};
}

/// [[parts]]: sections and bodies; every cell belongs to one part.
std::vector<PartRef> read_parts(const TableReader& top, const material::MaterialLibrary& lib,
                                ReadContext& ctx, Model& model)
{
  const auto parts = top.tables("parts");
  if (parts.empty())
    top.fail("parts", "at least one [[parts]] entry is needed");
  model.bodies.clear();
  const std::int32_t nc = model.mesh.num_cells();
  std::vector<PartRef> refs;
  std::vector<std::int32_t> owner(nc, -1);
  for (const auto& p : parts)
    refs.push_back(read_part(p, lib, ctx, owner, model));
  for (std::int32_t c = 0; c < nc; ++c)
    if (owner[c] < 0)
    {
      const auto n = model.mesh.cell(c);
      top.fail("parts", fmt::format("cell {} of {} (near {}) belongs to no part", c,
                                    model.mesh.source, point_text(model.mesh, n[0])));
    }
  return refs;
}

/// The section and body of every cell. Bodies are separated (their own
/// nodes) and the mesh renumbered before anything refers to node numbers.
void assign_cells(const std::vector<PartRef>& parts, Model& model)
{
  auto assign = [&]
  {
    model.section_of_cell.assign(model.mesh.num_cells(), -1);
    model.body_of_cell.assign(model.mesh.num_cells(), 0);
    for (const auto& r : parts)
      for (auto c : model.mesh.find_group(r.group)->cells)
      {
        model.section_of_cell[c] = r.section;
        model.body_of_cell[c] = r.body;
      }
  };
  assign();
  if (model.bodies.size() > 1)
  {
    mesh::separate_bodies(model.mesh, model.body_of_cell);
    mesh::reorder_for_locality(model.mesh);
    assign();
  }
}

/// The index of a physical group in model.reaction_groups, added if new.
std::int32_t reaction_group(Model& model, const std::string& name)
{
  auto rg = std::find(model.reaction_groups.begin(), model.reaction_groups.end(), name);
  if (rg == model.reaction_groups.end())
    rg = model.reaction_groups.insert(rg, name);
  return static_cast<std::int32_t>(rg - model.reaction_groups.begin());
}

/// Where a [[boundary]] entry's constraints come from: the messages'
/// origin and the reaction group they add to.
struct BoundarySource
{
  std::string origin;
  std::int32_t reaction_group;
};

/// type = "fixed": the components given (all by default) held at 0.
void add_fixed(const TableReader& b, const mesh::PhysicalGroup& g, const BoundarySource& src,
               int gd, ConstraintSet& constraints)
{
  const std::vector<std::string> all_components =
      gd == 3 ? std::vector<std::string>{"x", "y", "z"} : std::vector<std::string>{"x", "y"};
  std::vector<std::string> comps = b.has("components") ? b.strings("components") : all_components;
  for (const auto& c : comps)
  {
    const int k = component_index(b, "components", c, gd);
    for (auto n : g.nodes)
      constraints.add(b,
                      {gd * n + k, ConstraintKind::fixed, 0.0, 0, src.origin, src.reaction_group});
  }
}

/// type = "symmetry": the component normal to the group's line (2D) or
/// plane (3D), which must be normal to a coordinate axis, held at 0.
void add_symmetry(const TableReader& b, const mesh::PhysicalGroup& g, const BoundarySource& src,
                  const Model& model, double tol, ConstraintSet& constraints)
{
  const int gd = model.mesh.gdim;
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (auto n : g.nodes)
    for (int d = 0; d < gd; ++d)
      lo[d] = std::min(lo[d], model.mesh.x[gd * n + d]),
      hi[d] = std::max(hi[d], model.mesh.x[gd * n + d]);
  int k = -1;
  for (int d = 0; d < gd && k < 0; ++d)
    if (hi[d] - lo[d] <= tol)
      k = d;
  if (k < 0)
    b.fail("group", gd == 3 ? "a symmetry group must lie on a plane x, y or z = const"
                            : "a symmetry group must lie on a line x = const or y = const");
  for (auto n : g.nodes)
    constraints.add(b, {gd * n + k, ConstraintKind::fixed, 0.0, 0, src.origin, src.reaction_group});
}

/// type = "velocity" or "displacement": the components given, each a
/// value times the entry's function of time.
void add_prescribed(const TableReader& b, const mesh::PhysicalGroup& g, const BoundarySource& src,
                    const std::string& type, const ReadContext& ctx, int gd,
                    ConstraintSet& constraints)
{
  const auto kind = type == "velocity" ? ConstraintKind::velocity : ConstraintKind::displacement;
  const std::int32_t fn = function_ref(b, ctx.functions);
  bool any = false;
  for (int k = 0; k < 3; ++k)
  {
    if (!component_given(b, k, gd))
      continue;
    any = true;
    const double v = b.number(component_name(k));
    for (auto n : g.nodes)
      constraints.add(b, {gd * n + k, kind, v, fn, src.origin, src.reaction_group});
  }
  if (!any)
    b.fail_table(fmt::format("a {} condition needs a value for {}", type,
                             gd == 3 ? "x, y and/or z" : "x and/or y"));
}

/// One [[boundary]] entry.
void read_boundary(const TableReader& b, const ReadContext& ctx, ConstraintSet& constraints,
                   Model& model)
{
  const int gd = model.mesh.gdim;
  const auto& g = group_ref(b, model);
  const BoundarySource src{fmt::format("{} ('{}')", b.path(), g.name),
                           reaction_group(model, g.name)};
  const std::string type = b.string("type");
  if (type == "fixed")
    add_fixed(b, g, src, gd, constraints);
  else if (type == "symmetry")
    add_symmetry(b, g, src, model, ctx.tol, constraints);
  else if (type == "velocity" || type == "displacement")
    add_prescribed(b, g, src, type, ctx, gd, constraints);
  else
    b.fail("type", "must be \"fixed\", \"symmetry\", \"velocity\" or \"displacement\"");
  if (g.nodes.empty())
    b.fail("group", "the group has no nodes");
  b.finish();
}

/// [[boundary]]: the constraints, each dof constrained once.
void read_boundaries(const TableReader& top, const ReadContext& ctx, Model& model)
{
  ConstraintSet constraints(model.mesh.gdim);
  for (const auto& b : top.tables("boundary"))
    read_boundary(b, ctx, constraints, model);
  model.constraints = constraints.take();
}

/// The consistent nodal areas of a group's faces (3D), integral of N_a
/// over each face: a third of the area per node of a triangle; 2x2 Gauss
/// on a bilinear quadrilateral.
std::map<std::int32_t, double> face_node_areas(const mesh::PhysicalGroup& g, const mesh::Mesh& m)
{
  std::map<std::int32_t, double> share;
  const auto& X = m.x;
  auto P = [&](std::int32_t n, int d) { return X[3 * static_cast<std::size_t>(n) + d]; };
  for (std::size_t f = 0; f + 4 <= g.facets.size(); f += 4)
  {
    const std::int32_t* q = &g.facets[f];
    if (q[3] < 0)
    {
      double e1[3], e2[3];
      for (int d = 0; d < 3; ++d)
        e1[d] = P(q[1], d) - P(q[0], d), e2[d] = P(q[2], d) - P(q[0], d);
      const double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2],
                   cz = e1[0] * e2[1] - e1[1] * e2[0];
      const double a = 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
      for (int k = 0; k < 3; ++k)
        share[q[k]] += a / 3;
    }
    else
    {
      const double g1 = 1 / std::sqrt(3.0);
      const double sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
      for (int gp = 0; gp < 4; ++gp)
      {
        const double xi = sx[gp] * g1, eta = sy[gp] * g1;
        double dxi[3] = {0, 0, 0}, deta[3] = {0, 0, 0}, N[4];
        for (int a = 0; a < 4; ++a)
        {
          N[a] = 0.25 * (1 + sx[a] * xi) * (1 + sy[a] * eta);
          for (int d = 0; d < 3; ++d)
          {
            dxi[d] += 0.25 * sx[a] * (1 + sy[a] * eta) * P(q[a], d);
            deta[d] += 0.25 * sy[a] * (1 + sx[a] * xi) * P(q[a], d);
          }
        }
        const double cx = dxi[1] * deta[2] - dxi[2] * deta[1],
                     cy = dxi[2] * deta[0] - dxi[0] * deta[2],
                     cz = dxi[0] * deta[1] - dxi[1] * deta[0];
        const double j = std::sqrt(cx * cx + cy * cy + cz * cz);
        for (int a = 0; a < 4; ++a)
          share[q[a]] += N[a] * j;
      }
    }
  }
  return share;
}

/// type = "traction" on a 3D mesh: consistent nodal forces f_a = t *
/// integral of N_a over the group's faces.
void add_face_traction(const TableReader& l, std::int32_t fn, Model& model)
{
  const auto& g = group_ref(l, model);
  if (g.facets.empty())
    l.fail("group", "a traction needs a group of surfaces (faces)");
  const auto tr = l.numbers("traction", 3);
  const auto share = face_node_areas(g, model.mesh);
  for (int k = 0; k < 3; ++k)
    if (tr[k] != 0)
      for (auto [n, a] : share)
        model.loads.push_back({3 * n + k, a * tr[k], fn});
}

/// type = "traction" on a 2D mesh: half of each edge's force (length x
/// thickness x traction) on each of its nodes, with the thickness of the
/// cell that owns the edge.
void add_edge_traction(const TableReader& l, std::int32_t fn, Model& model)
{
  const auto& g = group_ref(l, model);
  if (g.facets.empty())
    l.fail("group", "a traction needs a group of curves (edges)");
  const auto tr = l.numbers("traction", 2);
  // Thickness from the cell that owns each edge.
  std::map<std::pair<std::int32_t, std::int32_t>, std::int32_t> edge_cell;
  for (std::int32_t c = 0; c < model.mesh.num_cells(); ++c)
  {
    const auto cn = model.mesh.cell(c);
    for (int k = 0; k < 3; ++k)
    {
      auto a = cn[k], bnode = cn[(k + 1) % 3];
      edge_cell[{std::min(a, bnode), std::max(a, bnode)}] = c;
    }
  }
  std::map<std::int32_t, double> fx, fy;
  for (std::size_t e = 0; e + 1 < g.facets.size(); e += 2)
  {
    const auto a = g.facets[e], bnode = g.facets[e + 1];
    auto it = edge_cell.find({std::min(a, bnode), std::max(a, bnode)});
    if (it == edge_cell.end())
      l.fail("group", fmt::format("edge {}-{} is not an edge of any triangle", a, bnode));
    const double h = model.sections[model.section_of_cell[it->second]].thickness;
    const double len = std::hypot(model.mesh.x[2 * a] - model.mesh.x[2 * bnode],
                                  model.mesh.x[2 * a + 1] - model.mesh.x[2 * bnode + 1]);
    for (auto n : {a, bnode})
    {
      fx[n] += 0.5 * len * h * tr[0];
      fy[n] += 0.5 * len * h * tr[1];
    }
  }
  for (auto [n, v] : fx)
    if (v != 0)
      model.loads.push_back({2 * n, v, fn});
  for (auto [n, v] : fy)
    if (v != 0)
      model.loads.push_back({2 * n + 1, v, fn});
}

/// One [[loads]] entry: a point, nodal or traction load.
void read_load(const TableReader& l, const ReadContext& ctx, Model& model)
{
  const int gd = model.mesh.gdim;
  const std::string type = l.string("type");
  const std::int32_t fn = function_ref(l, ctx.functions);
  if (type == "point")
  {
    const auto at = l.numbers("at", gd);
    const auto force = l.numbers("force", gd);
    double dist = 0;
    const std::int32_t n = nearest_node(l, "at", model.mesh, at, ctx.h_max, dist);
    for (int k = 0; k < gd; ++k)
      if (force[k] != 0)
        model.loads.push_back({gd * n + k, force[k], fn});
  }
  else if (type == "nodal")
  {
    const auto& g = group_ref(l, model);
    const auto force = l.numbers("force", gd);
    if (g.nodes.empty())
      l.fail("group", "the group has no nodes");
    for (auto n : g.nodes)
      for (int k = 0; k < gd; ++k)
        if (force[k] != 0)
          model.loads.push_back({gd * n + k, force[k], fn});
  }
  else if (type == "traction" && gd == 3)
    add_face_traction(l, fn, model);
  else if (type == "traction")
    add_edge_traction(l, fn, model);
  else
    l.fail("type", "must be \"point\", \"nodal\" or \"traction\"");
  l.finish();
}

/// [[loads]]
void read_loads(const TableReader& top, const ReadContext& ctx, Model& model)
{
  for (const auto& l : top.tables("loads"))
    read_load(l, ctx, model);
}

/// An initial velocity's optional profile: a piecewise-linear multiplier
/// along x or y. Returns the axis (-1: none) and the multiplier.
std::pair<int, TimeFunction> read_profile(const TableReader& iv, int gd)
{
  int along = -1;
  TimeFunction profile;
  if (auto pr = iv.optional_table("profile"))
  {
    const std::string a = pr->string("along");
    along = component_index(*pr, "along", a, gd);
    auto xs = pr->numbers("coordinate");
    auto fs = pr->numbers("factor");
    if (xs.size() != fs.size())
      pr->fail("factor", "must have as many entries as coordinate");
    for (std::size_t i = 1; i < xs.size(); ++i)
      if (!(xs[i] > xs[i - 1]))
        pr->fail("coordinate", "must be strictly increasing");
    pr->finish();
    profile = TimeFunction("profile", std::move(xs), std::move(fs));
  }
  return {along, std::move(profile)};
}

/// One [[initial_velocity]] entry: a velocity on a group's nodes (or all).
void read_initial_velocity(const TableReader& iv, Model& model)
{
  const int gd = model.mesh.gdim;
  const std::int32_t nn = model.mesh.num_nodes();
  const auto v = iv.numbers("velocity", gd);
  std::vector<std::int32_t> nodes;
  const std::string gname = iv.string("group", "all");
  if (gname == "all")
  {
    nodes.resize(nn);
    for (std::int32_t n = 0; n < nn; ++n)
      nodes[n] = n;
  }
  else
    nodes = group_ref(iv, model).nodes;
  const auto [along, profile] = read_profile(iv, gd);
  for (auto n : nodes)
  {
    const double s = along >= 0 ? profile(model.mesh.x[gd * n + along]) : 1.0;
    for (int d = 0; d < gd; ++d)
      model.initial_velocity[gd * n + d] = s * v[d];
  }
  iv.finish();
}

/// [[initial_velocity]]: at rest unless given.
void read_initial_velocities(const TableReader& top, Model& model)
{
  model.initial_velocity.assign(model.mesh.gdim * static_cast<std::size_t>(model.mesh.num_nodes()),
                                0.0);
  for (const auto& iv : top.tables("initial_velocity"))
    read_initial_velocity(iv, model);
}

/// One [[probes]] entry: the node nearest to a point (of one body if given).
Probe read_probe(const TableReader& p, const ReadContext& ctx, const Model& model)
{
  const int gd = model.mesh.gdim;
  Probe pr;
  pr.name = p.string("name");
  if (pr.name.empty() || pr.name.find_first_of(", \"") != std::string::npos)
    p.fail("name", "probe names must be non-empty without commas, spaces or quotes");
  for (const auto& o : model.probes)
    if (o.name == pr.name)
      p.fail("name", "two probes have this name");
  const auto at = p.numbers("at", gd);
  pr.x = at[0];
  pr.y = at[1];
  pr.z = gd == 3 ? at[2] : 0.0;
  if (p.has("body"))
  {
    // The nearest node of one body (nodes of different bodies can coincide,
    // as on the two faces of a crack).
    const std::int32_t bid = body_ref(p, "body", model, p.string("body"));
    std::vector<std::uint8_t> in_body(model.mesh.num_nodes(), 0);
    for (std::int32_t c = 0; c < model.mesh.num_cells(); ++c)
      if (model.body_of_cell[c] == bid)
        for (auto n : model.mesh.cell(c))
          in_body[n] = 1;
    pr.node = nearest_node(p, "at", model.mesh, at, ctx.h_max, pr.distance, &in_body);
  }
  else
  {
    p.accept("body");
    pr.node = nearest_node(p, "at", model.mesh, at, ctx.h_max, pr.distance);
  }
  p.finish();
  return pr;
}

/// [[probes]]
void read_probes(const TableReader& top, const ReadContext& ctx, Model& model)
{
  for (const auto& p : top.tables("probes"))
    model.probes.push_back(read_probe(p, ctx, model));
}

/// The index of the probe named under `key` of a [[stop]] entry.
std::int32_t probe_index(const TableReader& st, std::string_view key, const Model& model)
{
  const std::string name = st.string(key);
  for (std::size_t k = 0; k < model.probes.size(); ++k)
    if (model.probes[k].name == name)
      return static_cast<std::int32_t>(k);
  std::string known;
  for (const auto& p : model.probes)
    known += (known.empty() ? "" : ", ") + p.name;
  st.fail(key, fmt::format("no [[probes]] entry of that name (probes: {})",
                           known.empty() ? "none" : known));
}

/// The i-th [[stop]] entry: a probe's quantity (or two probes'
/// difference) above or below a value.
StopCondition read_stop(const TableReader& st, std::size_t i, const Model& model)
{
  const int gd = model.mesh.gdim;
  StopCondition sc;
  sc.probe = probe_index(st, "probe", model);
  if (st.has("minus"))
    sc.minus = probe_index(st, "minus", model);
  const std::string q = st.string("quantity");
  if (q.size() != 2 || (q[0] != 'u' && q[0] != 'v') || (q[1] < 'x' || q[1] > 'z') ||
      (gd == 2 && q[1] == 'z'))
    st.fail("quantity", gd == 3 ? "must be ux, uy, uz (displacement) or vx, vy, vz (velocity)"
                                : "must be ux, uy (displacement) or vx, vy (velocity)");
  sc.velocity = q[0] == 'v';
  sc.component = q[1] - 'x';
  sc.has_above = st.has("above");
  sc.has_below = st.has("below");
  if (sc.has_above == sc.has_below)
    st.fail_table("give one of above = value (stop once the value reaches it from below) or "
                  "below = value");
  if (sc.has_above)
    sc.above = st.number("above");
  else
    sc.below = st.number("below");
  if (!std::isfinite(sc.has_above ? sc.above : sc.below))
    st.fail(sc.has_above ? "above" : "below", "must be a finite number");
  st.finish();
  const std::string value = sc.minus >= 0
                                ? fmt::format("{}.{} - {}.{}", model.probes[sc.probe].name, q,
                                              model.probes[sc.minus].name, q)
                                : fmt::format("{}.{}", model.probes[sc.probe].name, q);
  sc.text = fmt::format("stop[{}]: {} {} {:g}", i, value,
                        sc.has_above ? ">=" : "<=", sc.has_above ? sc.above : sc.below);
  return sc;
}

/// [[stop]]: conditions on probes that end the run.
void read_stops(const TableReader& top, Model& model)
{
  const auto stops = top.tables("stop");
  for (std::size_t i = 0; i < stops.size(); ++i)
    model.stops.push_back(read_stop(stops[i], i, model));
}

/// One [[contact]] entry: the penalty law between two bodies (or a body
/// and itself).
ContactPair read_contact(const TableReader& c, const Model& model)
{
  const auto names = c.strings("bodies");
  if (names.size() != 2)
    c.fail("bodies", "must name two bodies (the same twice for self-contact)");
  ContactPair pair;
  pair.body_a = body_ref(c, "bodies", model, names[0]);
  pair.body_b = body_ref(c, "bodies", model, names[1]);
  pair.law.normal_penalty = c.positive("normal_penalty");
  pair.law.tangential_penalty = c.has("tangential_penalty")
                                    ? c.number("tangential_penalty")
                                    : (c.accept("tangential_penalty"), pair.law.normal_penalty);
  if (pair.law.tangential_penalty < 0)
    c.fail("tangential_penalty", "must be >= 0 (0: frictionless)");
  pair.law.friction = c.number("friction", 0.0);
  if (pair.law.friction < 0)
    c.fail("friction", "must be >= 0");
  if (pair.law.friction > max_friction)
    c.fail("friction", fmt::format("must be at most {:g} (measured Coulomb coefficients of "
                                   "solids are below about 2)",
                                   max_friction));
  for (const auto& o : model.contacts)
    if ((o.body_a == pair.body_a && o.body_b == pair.body_b) ||
        (o.body_a == pair.body_b && o.body_b == pair.body_a))
      c.fail("bodies", "this pair of bodies already has a [[contact]] entry");
  c.finish();
  return pair;
}

/// [[contact]] between bodies.
void read_contacts(const TableReader& top, Model& model)
{
  for (const auto& c : top.tables("contact"))
    model.contacts.push_back(read_contact(c, model));
}

/// Crack faces and fragments of a body touch each other: a body that forms
/// cracks needs a contact law with itself.
void require_self_contact(const std::vector<CrackPart>& crack_parts, const Model& model)
{
  for (const auto& cp : crack_parts)
  {
    const auto b = static_cast<std::int32_t>(
        std::find(model.bodies.begin(), model.bodies.end(), cp.body) - model.bodies.begin());
    const bool self =
        std::any_of(model.contacts.begin(), model.contacts.end(),
                    [&](const ContactPair& p) { return p.body_a == b && p.body_b == b; });
    if (!self)
      throw InputError(fmt::format(
          "{}: part '{}': failure.crack forms cracks, so body '{}' needs a [[contact]] with "
          "itself (bodies = [\"{}\", \"{}\"]) for its crack faces and fragments; add one or set "
          "crack = \"none\"",
          cp.where, cp.group, cp.body, cp.body, cp.body));
  }
}

/// The cohesive law of a bonded interface that can fail: strengths,
/// fracture energies and the mixed-mode rule.
void read_cohesive_law(const TableReader& t, contact::InterfaceSpec& sp)
{
  sp.law.normal_strength = material::read_strength(t, "normal_strength");
  sp.law.shear_strength = material::read_strength(t, "shear_strength");
  sp.law.GIc = material::read_fracture_energy(t, "GIc");
  sp.law.GIIc = material::read_fracture_energy(t, "GIIc");
  // Measured Benzeggagh-Kenane and power-law exponents lie in about
  // [0.5, 5]; beyond 100 the mixed-mode terms over- or underflow.
  sp.law.eta = t.bounded("eta", 1.0, 1e-3, 100, "a mixed-mode exponent");
  const std::string mm = t.string("mixed_mode", "benzeggagh-kenane");
  if (mm == "benzeggagh-kenane")
    sp.law.mixed_mode = contact::MixedMode::benzeggagh_kenane;
  else if (mm == "power")
    sp.law.mixed_mode = contact::MixedMode::power_law;
  else
    t.fail("mixed_mode", "must be \"benzeggagh-kenane\" or \"power\"");
  if (const std::string why = contact::cohesive_law_problem(sp.law); !why.empty())
    t.fail_table(fmt::format("interface '{}': {}", sp.name, why));
}

/// The nodes of an interface's bodies (on_interface(n)) inside the box
/// initial_crack = { x = [x0, x1], ... } (inclusive, up to round-off of the
/// coordinates).
template <class OnInterface>
std::vector<std::int32_t> crack_box_nodes(const TableReader& box, const ReadContext& ctx,
                                          const Model& model, OnInterface on_interface)
{
  const int gd = model.mesh.gdim;
  double lo[3] = {-inf, -inf, -inf}, hi[3] = {inf, inf, inf};
  bool any = false;
  for (int d = 0; d < 3; ++d)
  {
    if (!component_given(box, d, gd))
      continue;
    const char* c = component_name(d);
    const auto r = box.numbers(c, 2);
    if (!(r[0] <= r[1]))
      box.fail(c, "must be [min, max] with min <= max");
    lo[d] = r[0], hi[d] = r[1];
    any = true;
  }
  if (!any)
    box.fail_table(gd == 3 ? "give the crack's coordinate ranges: x, y and/or z = [min, "
                             "max]"
                           : "give the crack's coordinate ranges: x and/or y = [min, max]");
  box.finish();
  // Inclusive, up to round-off of the coordinates.
  std::vector<std::int32_t> nodes;
  for (std::int32_t n = 0; n < model.mesh.num_nodes(); ++n)
  {
    bool in = on_interface(n);
    for (int d = 0; d < gd && in; ++d)
      in = model.mesh.x[gd * n + d] >= lo[d] - ctx.tol &&
           model.mesh.x[gd * n + d] <= hi[d] + ctx.tol;
    if (in)
      nodes.push_back(n);
  }
  return nodes;
}

/// An interface's initial_crack: the nodes of the crack that belong to one
/// of the interface's bodies, those of a physical group or those in a box
/// of coordinate ranges (so that no geometry has to be split at the crack
/// tip).
void read_initial_crack(const TableReader& t, const std::vector<std::string>& names,
                        const ReadContext& ctx, const Model& model, contact::InterfaceSpec& sp)
{
  if (sp.transition)
    t.fail("initial_crack", "a transition interface cannot have an initial crack");
  std::vector<std::int32_t> node_body(model.mesh.num_nodes(), -1);
  for (std::int32_t c = 0; c < model.mesh.num_cells(); ++c)
    for (auto cn : model.mesh.cell(c))
      node_body[cn] = model.body_of_cell[c];
  auto on_interface = [&](std::int32_t n)
  { return node_body[n] == sp.body_a || node_body[n] == sp.body_b; };
  if (t.node("initial_crack")->is_table())
  {
    sp.cracked_nodes =
        crack_box_nodes(*t.optional_table("initial_crack"), ctx, model, on_interface);
    if (sp.cracked_nodes.empty())
      t.fail("initial_crack",
             fmt::format("the box holds no node of bodies '{}' and '{}'", names[0], names[1]));
  }
  else
  {
    const auto& g = group_ref(t, model, "initial_crack");
    for (auto n : g.nodes)
      if (on_interface(n))
        sp.cracked_nodes.push_back(n);
    if (sp.cracked_nodes.empty())
      t.fail("initial_crack",
             fmt::format("the group lies on no node of bodies '{}' and '{}'", names[0], names[1]));
  }
  std::sort(sp.cracked_nodes.begin(), sp.cracked_nodes.end());
  sp.crack_where = io::location(ctx.file, t.node("initial_crack"));
}

/// One [[interfaces]] entry: a bonded interface between two bodies.
contact::InterfaceSpec read_interface(const TableReader& t, const ReadContext& ctx,
                                      const Model& model)
{
  contact::InterfaceSpec sp;
  const auto names = t.strings("bodies");
  if (names.size() != 2 || names[0] == names[1])
    t.fail("bodies", "must name two different bodies");
  sp.body_a = body_ref(t, "bodies", model, names[0]);
  sp.body_b = body_ref(t, "bodies", model, names[1]);
  sp.name = fmt::format("{}-{}", names[0], names[1]);
  sp.tolerance = t.positive("tolerance");
  if (sp.tolerance > ctx.extent)
    t.fail("tolerance", fmt::format("must be at most the extent of the mesh ({:g} mm): the "
                                    "largest gap between the faces of a bond",
                                    ctx.extent));
  sp.transition = t.boolean("transition", false);
  sp.law.penalty = t.positive("penalty");
  if (sp.transition)
  {
    // Never fails: strengths and energies are not used.
    sp.law.normal_strength = sp.law.shear_strength = 1e300;
    sp.law.GIc = sp.law.GIIc = 1e300;
  }
  else
    read_cohesive_law(t, sp);
  if (t.has("initial_crack"))
    read_initial_crack(t, names, ctx, model, sp);
  t.finish();
  return sp;
}

/// [[interfaces]]: bonded interfaces between bodies.
void read_interfaces(const TableReader& top, const ReadContext& ctx, Model& model)
{
  for (const auto& t : top.tables("interfaces"))
    model.interfaces.push_back(read_interface(t, ctx, model));
}

/// The kinematics: "auto" is finite (total Lagrangian) as soon as bodies
/// can move apart and rotate (more than one body, or any contact), else
/// small.
void choose_kinematics(const std::string& kinematics, Model& model)
{
  model.finite_strain =
      kinematics == "finite" ||
      (kinematics == "auto" && (model.bodies.size() > 1 || !model.contacts.empty()));
  if (kinematics != "auto")
    model.kinematics_choice = kinematics + " (given)";
  else if (model.bodies.size() > 1)
    model.kinematics_choice = fmt::format("finite (auto: {} bodies)", model.bodies.size());
  else if (!model.contacts.empty())
    model.kinematics_choice = "finite (auto: contact)";
  else
    model.kinematics_choice = "small (auto: one body, no contact)";
}

/// [time]
void read_time(const TableReader& top, const ReadContext& ctx, Model& model)
{
  const auto t = top.table("time");
  model.time.end = t.positive("end");
  model.time.dt = t.positive("dt", 0.0);
  model.time.dt_where = io::location(ctx.file, t.node("dt"));
  model.time.end_where = io::location(ctx.file, t.node("end"));
  model.time.safety_factor = t.number("safety_factor", 0.9);
  if (!(model.time.safety_factor > 0 && model.time.safety_factor <= 1))
    t.fail("safety_factor", "must lie in (0, 1]");
  model.time.check_stability = t.boolean("check_stability", true);
  model.time.max_steps = t.integer("max_steps", 0);
  if (model.time.max_steps < 0)
    t.fail("max_steps", "must be >= 0");
  t.finish();
}

/// [output]
void read_output(const TableReader& top, const ReadContext& ctx, Model& model)
{
  auto o = top.optional_table("output");
  if (!o)
    return;
  model.output.field_interval = o->number("field_interval", 0.0);
  if (model.output.field_interval < 0)
    o->fail("field_interval", "must be >= 0");
  model.output.history_interval = o->number("history_interval", 0.0);
  if (model.output.history_interval < 0)
    o->fail("history_interval", "must be >= 0");
  if (o->has("filter_cfc"))
  {
    model.output.filter_cfc = o->positive("filter_cfc");
    model.output.filter_where = io::location(ctx.file, o->node("filter_cfc"));
  }
  if (o->has("fields"))
  {
    model.output.fields = o->strings("fields");
    for (const auto& f : model.output.fields)
      if (f != "displacement" && f != "velocity" && f != "stress" && f != "strain")
        o->fail("fields", fmt::format("unknown field '{}' (known: displacement, velocity, "
                                      "stress, strain)",
                                      f));
  }
  o->finish();
}

/// [damping] and [checks]
void read_damping_and_checks(const TableReader& top, Model& model)
{
  if (auto d = top.optional_table("damping"))
  {
    model.mass_damping = d->number("mass_proportional", 0.0);
    if (model.mass_damping < 0)
      d->fail("mass_proportional", "must be >= 0");
    d->finish();
  }
  if (auto c = top.optional_table("checks"))
  {
    model.checks.abort_energy_error = c->positive("abort_energy_error", 0.5);
    c->finish();
  }
}

} // namespace

Model read_model(const std::filesystem::path& path)
{
  const std::string file = path.string();
  const toml::table root = io::parse_toml_file(file);
  const TableReader top(root, file, "");
  ReadContext ctx(file, path.parent_path());

  Model model;
  model.file = file;
  model.title = top.string("title", path.stem().string());
  const std::string kinematics = read_kinematics(top);
  read_mesh(top, ctx, model);
  ctx.extent = mesh_extent(model.mesh);
  // Materials: the library, then the model's own.
  const material::MaterialLibrary lib = material::read_file_materials(top, ctx.dir);
  ctx.functions = read_functions(top, model);
  assign_cells(read_parts(top, lib, ctx, model), model);
  ctx.tol = 1e-9 * ctx.extent;
  ctx.h_max = largest_cell_diameter(model.mesh);
  read_boundaries(top, ctx, model);
  read_loads(top, ctx, model);
  read_initial_velocities(top, model);
  read_probes(top, ctx, model);
  read_stops(top, model);
  read_contacts(top, model);
  require_self_contact(ctx.crack_parts, model);
  read_interfaces(top, ctx, model);
  choose_kinematics(kinematics, model);
  read_time(top, ctx, model);
  read_output(top, ctx, model);
  read_damping_and_checks(top, model);
  top.finish();
  return model;
}

} // namespace fdem::model
