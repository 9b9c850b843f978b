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

} // namespace

Model read_model(const std::filesystem::path& path)
{
  const std::string file = path.string();
  const toml::table root = io::parse_toml_file(file);
  const TableReader top(root, file, "");
  const auto dir = path.parent_path();
  auto resolve = [&](const std::string& p)
  { return std::filesystem::path(p).is_absolute() ? std::filesystem::path(p) : dir / p; };

  Model model;
  model.file = file;
  model.title = top.string("title", path.stem().string());
  const std::string kinematics = top.string("kinematics", "auto");
  if (kinematics != "auto" && kinematics != "finite" && kinematics != "small")
    top.fail("kinematics", "must be \"auto\", \"finite\" (total Lagrangian) or \"small\" "
                           "(linear)");

  // Mesh
  {
    const std::string mesh_file = top.string("mesh");
    const auto mp = resolve(mesh_file);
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
  const std::int32_t nc = model.mesh.num_cells();
  const int gd = model.mesh.gdim;
  const double extent = mesh_extent(model.mesh);

  // Materials: the library, then the model's own.
  material::MaterialLibrary lib = material::read_file_materials(top, dir);

  // Functions
  model.functions.emplace_back();
  std::map<std::string, std::int32_t> named;
  if (auto fns = top.optional_table("functions"))
    for (const auto& name : fns->keys())
    {
      named[name] = static_cast<std::int32_t>(model.functions.size());
      model.functions.push_back(parse_time_function(fns->table(name), name));
    }

  // Parts: sections and bodies. Bodies are separated (their own nodes) and
  // the mesh renumbered before anything refers to node numbers.
  const auto parts = top.tables("parts");
  if (parts.empty())
    top.fail("parts", "at least one [[parts]] entry is needed");
  struct PartRef
  {
    std::string group;
    std::int32_t section, body;
  };
  std::vector<PartRef> part_refs;
  struct CrackPart
  {
    std::string group, body, where;
  };
  std::vector<CrackPart> crack_parts; ///< parts that form cracks: need self-contact
  model.bodies.clear();
  auto body_index = [&](const std::string& name)
  {
    for (std::size_t i = 0; i < model.bodies.size(); ++i)
      if (model.bodies[i] == name)
        return static_cast<std::int32_t>(i);
    model.bodies.push_back(name);
    return static_cast<std::int32_t>(model.bodies.size() - 1);
  };
  {
    std::vector<std::int32_t> owner(nc, -1);
    for (const auto& p : parts)
    {
      const auto& g = group_ref(p, model);
      if (g.dim != gd || g.cells.empty())
        p.fail("group", gd == 3 ? "a part must be a volume physical group with cells (the mesh "
                                  "is 3D)"
                                : "a part must be a surface physical group with triangles");
      const std::string mname = p.string("material");
      auto it = lib.find(mname);
      if (it == lib.end())
      {
        std::string known;
        for (const auto& [k, v] : lib)
          known += (known.empty() ? "" : ", ") + k;
        p.fail("material", fmt::format("unknown material (known: {})", known));
      }
      element::Section s;
      s.name = g.name;
      s.rho = it->second.rho;
      if (gd == 2)
      {
        s.thickness = p.positive("thickness");
        if (s.thickness > max_thickness_ratio * extent)
          p.fail("thickness",
                 fmt::format("must be at most {:g} times the extent of the mesh ({:g} mm), "
                             "{:g} mm: a thicker section is not in plane stress",
                             max_thickness_ratio, extent, max_thickness_ratio * extent));
      }
      else if (p.has("thickness"))
        p.fail("thickness", "is for 2D meshes; a 3D part's thickness is that of its mesh");
      else
        s.thickness = 1.0;
      const double angle = material::read_angle(p, "angle", 0.0);
      s.Q = material::rotate(material::plane_stress_stiffness(it->second), angle);
      s.C = material::rotate_about_z(material::stiffness_3d(it->second), angle);
      const std::string body = p.string("body", "continuum");
      if (body.empty())
        p.fail("body", "a body name must not be empty");
      if (auto f = p.optional_table("failure"))
      {
        // Intra-ply failure: a law of the registry (element/law_registry.h),
        // e.g. the Hoffman criterion with fracture-energy softening (paper
        // section 6), from the material's strengths and the law's keys.
        const std::string fm = f->string("model");
        const element::LawEntry* law = element::find_law(fm);
        if (!law)
          f->fail("model",
                  fmt::format("must be {} (the intra-ply failure laws)", element::law_names()));
        auto& sf = s.failure;
        sf.enabled = true;
        sf.law = fm;
        sf.strengths = it->second.strength;
        sf.angle_deg = angle;
        sf.Qm = material::plane_stress_stiffness(it->second);
        sf.Cm = material::stiffness_3d(it->second);
        sf.E1 = it->second.E1, sf.E2 = it->second.E2, sf.G12 = it->second.G12;
        law->read(*f, sf);
        if (const auto why = law->problem(sf); !why.empty())
          f->fail_table(fmt::format("material '{}': {}", mname, why));
        const std::string bw = f->string("band_width", "across_crack");
        if (gd == 2 && bw != "across_crack" && bw != "sqrt_area")
          f->fail("band_width", "must be 'across_crack' (the element's width across the crack) "
                                "or 'sqrt_area' (sqrt(A), paper eq 20)");
        if (gd == 3 && bw != "across_crack" && bw != "cbrt_volume")
          f->fail("band_width", "must be 'across_crack' (the element's width across the crack) "
                                "or 'cbrt_volume' (the cube root of the element's volume)");
        sf.projected_band = bw == "across_crack";
        // 3D: the default is none (the failed band stays smeared).
        const std::string crack = f->string("crack", gd == 3 ? "none" : "split");
        if (crack == "split")
          sf.crack = mesh::CrackMethod::split;
        else if (crack == "separate")
          sf.crack = mesh::CrackMethod::separate;
        else if (crack == "none")
          sf.crack = mesh::CrackMethod::none;
        else
          f->fail("crack", "must be 'split' (through the failed element, paper Figure 4), "
                           "'separate' (along an existing edge) or 'none'");
        if (sf.crack != mesh::CrackMethod::none)
          crack_parts.push_back(
              {g.name, body,
               io::location(file, f->has("crack") ? f->node("crack") : f->node("model"))});
        f->finish();
      }
      p.finish();
      const auto sid = static_cast<std::int32_t>(model.sections.size());
      for (auto c : g.cells)
      {
        if (owner[c] == sid)
          p.fail("group", fmt::format("the group lists cell {} twice (a duplicate element in {})",
                                      c, model.mesh.source));
        if (owner[c] >= 0)
          p.fail("group", fmt::format("cell {} already belongs to part '{}'", c,
                                      model.sections[owner[c]].name));
        owner[c] = sid;
      }
      model.sections.push_back(std::move(s));
      part_refs.push_back({g.name, sid, body_index(body)});
    }
    for (std::int32_t c = 0; c < nc; ++c)
      if (owner[c] < 0)
      {
        const auto n = model.mesh.cell(c);
        top.fail("parts", fmt::format("cell {} of {} (near {}) belongs to no part", c,
                                      model.mesh.source, point_text(model.mesh, n[0])));
      }
  }
  auto assign_cells = [&]
  {
    model.section_of_cell.assign(model.mesh.num_cells(), -1);
    model.body_of_cell.assign(model.mesh.num_cells(), 0);
    for (const auto& r : part_refs)
      for (auto c : model.mesh.find_group(r.group)->cells)
      {
        model.section_of_cell[c] = r.section;
        model.body_of_cell[c] = r.body;
      }
  };
  assign_cells();
  if (model.bodies.size() > 1)
  {
    mesh::separate_bodies(model.mesh, model.body_of_cell);
    mesh::reorder_for_locality(model.mesh);
    assign_cells();
  }
  const std::int32_t nn = model.mesh.num_nodes();

  // Boundary conditions
  const double tol = 1e-9 * extent;
  const double h_max = largest_cell_diameter(model.mesh); // point loads and probes
  ConstraintSet constraints(gd);
  const std::vector<std::string> all_components =
      gd == 3 ? std::vector<std::string>{"x", "y", "z"} : std::vector<std::string>{"x", "y"};
  const auto bcs = top.tables("boundary");
  for (std::size_t i = 0; i < bcs.size(); ++i)
  {
    const auto& b = bcs[i];
    const auto& g = group_ref(b, model);
    const std::string origin = fmt::format("{} ('{}')", b.path(), g.name);
    auto rg = std::find(model.reaction_groups.begin(), model.reaction_groups.end(), g.name);
    if (rg == model.reaction_groups.end())
      rg = model.reaction_groups.insert(rg, g.name);
    const auto reaction_group = static_cast<std::int32_t>(rg - model.reaction_groups.begin());
    const std::string type = b.string("type");
    if (type == "fixed")
    {
      std::vector<std::string> comps =
          b.has("components") ? b.strings("components") : all_components;
      for (const auto& c : comps)
      {
        const int k = component_index(b, "components", c, gd);
        for (auto n : g.nodes)
          constraints.add(b, {gd * n + k, ConstraintKind::fixed, 0.0, 0, origin, reaction_group});
      }
    }
    else if (type == "symmetry")
    {
      // The symmetry line (2D) or plane (3D) must be normal to a coordinate axis.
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
        constraints.add(b, {gd * n + k, ConstraintKind::fixed, 0.0, 0, origin, reaction_group});
    }
    else if (type == "velocity" || type == "displacement")
    {
      const auto kind =
          type == "velocity" ? ConstraintKind::velocity : ConstraintKind::displacement;
      const std::int32_t fn = function_ref(b, named);
      bool any = false;
      for (int k = 0; k < 3; ++k)
      {
        const char* c = component_name(k);
        if (!b.has(c))
          continue;
        if (k >= gd)
          b.fail(c, "the mesh is 2D");
        any = true;
        const double v = b.number(c);
        for (auto n : g.nodes)
          constraints.add(b, {gd * n + k, kind, v, fn, origin, reaction_group});
      }
      if (!any)
        b.fail_table(fmt::format("a {} condition needs a value for {}", type,
                                 gd == 3 ? "x, y and/or z" : "x and/or y"));
    }
    else
      b.fail("type", "must be \"fixed\", \"symmetry\", \"velocity\" or \"displacement\"");
    if (g.nodes.empty())
      b.fail("group", "the group has no nodes");
    b.finish();
  }
  model.constraints = constraints.take();

  // Loads
  const auto loads = top.tables("loads");
  for (const auto& l : loads)
  {
    const std::string type = l.string("type");
    const std::int32_t fn = function_ref(l, named);
    if (type == "point")
    {
      const auto at = l.numbers("at", gd);
      const auto force = l.numbers("force", gd);
      double dist = 0;
      const std::int32_t n = nearest_node(l, "at", model.mesh, at, h_max, dist);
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
    {
      const auto& g = group_ref(l, model);
      if (g.facets.empty())
        l.fail("group", "a traction needs a group of surfaces (faces)");
      const auto tr = l.numbers("traction", 3);
      // Consistent nodal forces f_a = t * integral of N_a over the face:
      // a third of the area per node of a triangle; 2x2 Gauss on a
      // bilinear quadrilateral.
      std::map<std::int32_t, double> share;
      const auto& X = model.mesh.x;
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
      for (int k = 0; k < 3; ++k)
        if (tr[k] != 0)
          for (auto [n, a] : share)
            model.loads.push_back({3 * n + k, a * tr[k], fn});
    }
    else if (type == "traction")
    {
      const auto& g = group_ref(l, model);
      if (g.facets.empty())
        l.fail("group", "a traction needs a group of curves (edges)");
      const auto tr = l.numbers("traction", 2);
      // Thickness from the cell that owns each edge.
      std::map<std::pair<std::int32_t, std::int32_t>, std::int32_t> edge_cell;
      for (std::int32_t c = 0; c < nc; ++c)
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
    else
      l.fail("type", "must be \"point\", \"nodal\" or \"traction\"");
    l.finish();
  }

  // Initial velocities
  model.initial_velocity.assign(gd * static_cast<std::size_t>(nn), 0.0);
  for (const auto& iv : top.tables("initial_velocity"))
  {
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
    // Optional profile: a piecewise-linear multiplier along x or y.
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
    for (auto n : nodes)
    {
      const double s = along >= 0 ? profile(model.mesh.x[gd * n + along]) : 1.0;
      for (int d = 0; d < gd; ++d)
        model.initial_velocity[gd * n + d] = s * v[d];
    }
    iv.finish();
  }

  // Probes
  for (const auto& p : top.tables("probes"))
  {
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
      pr.node = nearest_node(p, "at", model.mesh, at, h_max, pr.distance, &in_body);
    }
    else
    {
      p.accept("body");
      pr.node = nearest_node(p, "at", model.mesh, at, h_max, pr.distance);
    }
    p.finish();
    model.probes.push_back(std::move(pr));
  }

  // Stop conditions on probes
  {
    const auto stops = top.tables("stop");
    for (std::size_t i = 0; i < stops.size(); ++i)
    {
      const auto& st = stops[i];
      StopCondition sc;
      auto probe_index = [&](std::string_view key)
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
      };
      sc.probe = probe_index("probe");
      if (st.has("minus"))
        sc.minus = probe_index("minus");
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
      model.stops.push_back(std::move(sc));
    }
  }

  // Contact between bodies
  for (const auto& c : top.tables("contact"))
  {
    const auto names = c.strings("bodies");
    if (names.size() != 2)
      c.fail("bodies", "must name two bodies (the same twice for self-contact)");
    model::ContactPair pair;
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
    model.contacts.push_back(pair);
  }
  // Crack faces and fragments of a body touch each other: a body that forms
  // cracks needs a contact law with itself.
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

  // Bonded interfaces between bodies
  {
    const auto ifs = top.tables("interfaces");
    for (std::size_t k = 0; k < ifs.size(); ++k)
    {
      const auto& t = ifs[k];
      contact::InterfaceSpec sp;
      const auto names = t.strings("bodies");
      if (names.size() != 2 || names[0] == names[1])
        t.fail("bodies", "must name two different bodies");
      sp.body_a = body_ref(t, "bodies", model, names[0]);
      sp.body_b = body_ref(t, "bodies", model, names[1]);
      sp.name = fmt::format("{}-{}", names[0], names[1]);
      sp.tolerance = t.positive("tolerance");
      if (sp.tolerance > extent)
        t.fail("tolerance",
               fmt::format("must be at most the extent of the mesh ({:g} mm): the largest gap "
                           "between the faces of a bond",
                           extent));
      sp.transition = t.boolean("transition", false);
      sp.law.penalty = t.positive("penalty");
      if (sp.transition)
      {
        // Never fails: strengths and energies are not used.
        sp.law.normal_strength = sp.law.shear_strength = 1e300;
        sp.law.GIc = sp.law.GIIc = 1e300;
      }
      else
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
      if (t.has("initial_crack"))
      {
        if (sp.transition)
          t.fail("initial_crack", "a transition interface cannot have an initial crack");
        // Nodes of the crack that belong to one of the interface's bodies:
        // those of a physical group, or those in a box of coordinate ranges
        // (initial_crack = { x = [x0, x1], ... }), so that no geometry has
        // to be split at the crack tip.
        std::vector<std::int32_t> node_body(model.mesh.num_nodes(), -1);
        for (std::int32_t c = 0; c < model.mesh.num_cells(); ++c)
          for (auto cn : model.mesh.cell(c))
            node_body[cn] = model.body_of_cell[c];
        auto on_interface = [&](std::int32_t n)
        { return node_body[n] == sp.body_a || node_body[n] == sp.body_b; };
        if (t.node("initial_crack")->is_table())
        {
          const auto box = t.optional_table("initial_crack");
          double lo[3] = {-inf, -inf, -inf}, hi[3] = {inf, inf, inf};
          bool any = false;
          for (int d = 0; d < 3; ++d)
          {
            const char* c = component_name(d);
            if (!box->has(c))
              continue;
            if (d >= gd)
              box->fail(c, "the mesh is 2D");
            const auto r = box->numbers(c, 2);
            if (!(r[0] <= r[1]))
              box->fail(c, "must be [min, max] with min <= max");
            lo[d] = r[0], hi[d] = r[1];
            any = true;
          }
          if (!any)
            box->fail_table(gd == 3
                                ? "give the crack's coordinate ranges: x, y and/or z = [min, "
                                  "max]"
                                : "give the crack's coordinate ranges: x and/or y = [min, max]");
          box->finish();
          // Inclusive, up to round-off of the coordinates.
          for (std::int32_t n = 0; n < nn; ++n)
          {
            bool in = on_interface(n);
            for (int d = 0; d < gd && in; ++d)
              in = model.mesh.x[gd * n + d] >= lo[d] - tol &&
                   model.mesh.x[gd * n + d] <= hi[d] + tol;
            if (in)
              sp.cracked_nodes.push_back(n);
          }
          if (sp.cracked_nodes.empty())
            t.fail("initial_crack", fmt::format("the box holds no node of bodies '{}' and '{}'",
                                                names[0], names[1]));
        }
        else
        {
          const auto& g = group_ref(t, model, "initial_crack");
          for (auto n : g.nodes)
            if (on_interface(n))
              sp.cracked_nodes.push_back(n);
          if (sp.cracked_nodes.empty())
            t.fail("initial_crack", fmt::format("the group lies on no node of bodies '{}' and '{}'",
                                                names[0], names[1]));
        }
        std::sort(sp.cracked_nodes.begin(), sp.cracked_nodes.end());
        sp.crack_where = io::location(file, t.node("initial_crack"));
      }
      t.finish();
      model.interfaces.push_back(std::move(sp));
    }
  }

  // Kinematics: "auto" is finite (total Lagrangian) as soon as bodies can
  // move apart and rotate (more than one body, or any contact), else small.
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

  // Time
  {
    const auto t = top.table("time");
    model.time.end = t.positive("end");
    model.time.dt = t.positive("dt", 0.0);
    model.time.dt_where = io::location(file, t.node("dt"));
    model.time.end_where = io::location(file, t.node("end"));
    model.time.safety_factor = t.number("safety_factor", 0.9);
    if (!(model.time.safety_factor > 0 && model.time.safety_factor <= 1))
      t.fail("safety_factor", "must lie in (0, 1]");
    model.time.check_stability = t.boolean("check_stability", true);
    model.time.max_steps = t.integer("max_steps", 0);
    if (model.time.max_steps < 0)
      t.fail("max_steps", "must be >= 0");
    t.finish();
  }

  // Output
  if (auto o = top.optional_table("output"))
  {
    model.output.field_interval = o->number("field_interval", 0.0);
    if (model.output.field_interval < 0)
      o->fail("field_interval", "must be >= 0");
    model.output.history_interval = o->number("history_interval", 0.0);
    if (model.output.history_interval < 0)
      o->fail("history_interval", "must be >= 0");
    if (o->has("filter_cfc"))
    {
      model.output.filter_cfc = o->positive("filter_cfc");
      model.output.filter_where = io::location(file, o->node("filter_cfc"));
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
  top.finish();
  return model;
}

} // namespace fdem::model
