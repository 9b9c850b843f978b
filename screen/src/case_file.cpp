#include "case_file.h"

#include "core/error.h"
#include "io/toml_reader.h"
#include "material/hoffman.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include <unistd.h>

namespace fdem::screen
{
namespace
{
using io::TableReader;

std::string known_names(const material::MaterialLibrary& lib)
{
  std::string s;
  for (const auto& [name, m] : lib)
    s += (s.empty() ? "" : ", ") + name;
  return s;
}

/// A length of the case (mm) under `key`: within [min_length, max_length].
double read_length(const TableReader& t, std::string_view key)
{
  const double v = t.positive(key);
  if (v < min_length || v > max_length)
    t.fail(key, fmt::format("a length must lie in [{:g}, {:g}] mm (1 nm to 1 km)", min_length,
                            max_length));
  return v;
}

double read_length(const TableReader& t, std::string_view key, double fallback)
{
  return t.has(key) ? read_length(t, key) : (t.accept(key), fallback);
}

Measure parse_measure(const TableReader& t, const std::string& s)
{
  if (s == "hoffman")
    return Measure::hoffman;
  if (s == "chang_springer")
    return Measure::chang_springer;
  if (s == "von_mises")
    return Measure::von_mises;
  t.fail("measures",
         fmt::format("unknown measure '{}' (known: hoffman, chang_springer, von_mises)", s));
}

void read_layup(const TableReader& t, const material::MaterialLibrary& lib, Case& c)
{
  const std::string fallback = t.string("material", "");
  auto check_material = [&](const TableReader& r, std::string_view key, const std::string& name)
  {
    if (name.empty())
      r.fail(key, "no material: give layup.material or one per ply");
    if (!lib.count(name))
      r.fail(key, fmt::format("unknown material '{}' (known: {})", name, known_names(lib)));
  };
  auto plies = t.tables("plies");
  if (!plies.empty())
  {
    if (t.has("angles") || t.has("thickness"))
      t.fail(t.has("angles") ? "angles" : "thickness",
             "give either [[layup.plies]] or angles + thickness, not both");
    for (auto& p : plies)
    {
      Ply ply;
      ply.material = p.string("material", fallback);
      check_material(p, "material", ply.material);
      ply.angle = p.number("angle");
      if (std::abs(ply.angle) > material::max_angle)
        p.fail("angle", fmt::format("must lie in [{:g}, {:g}]: a fibre angle in degrees",
                                    -material::max_angle, material::max_angle));
      ply.thickness = read_length(p, "thickness");
      p.finish();
      c.plies.push_back(ply);
    }
  }
  else
  {
    const auto angles = t.numbers("angles");
    for (std::size_t i = 0; i < angles.size(); ++i)
      if (std::abs(angles[i]) > material::max_angle)
        t.fail("angles", fmt::format("ply {} has the angle {:g}: a fibre angle in degrees must lie "
                                     "in [{:g}, {:g}]",
                                     i + 1, angles[i], -material::max_angle, material::max_angle));
    std::vector<double> th;
    const toml::node* n = t.node("thickness");
    if (!n)
      t.fail("thickness", "required: the ply thickness in mm (a number, or one per ply)");
    if (n->is_array())
    {
      th = t.numbers("thickness", angles.size());
    }
    else
    {
      th.assign(angles.size(), t.number("thickness"));
    }
    for (std::size_t i = 0; i < th.size(); ++i)
      if (!(th[i] > 0) || !std::isfinite(th[i]))
        t.fail("thickness", fmt::format("ply {} has thickness {}: every ply must be thicker than 0",
                                        i + 1, th[i]));
      else if (th[i] < min_length || th[i] > max_length)
        t.fail("thickness",
               fmt::format("ply {} has thickness {}: a length must lie in [{:g}, {:g}] "
                           "mm (1 nm to 1 km)",
                           i + 1, th[i], min_length, max_length));
    check_material(t, "material", fallback);
    for (std::size_t i = 0; i < angles.size(); ++i)
      c.plies.push_back(Ply{fallback, angles[i], th[i], 0, 0});
  }
  t.finish();
  double z = 0;
  for (auto& p : c.plies)
  {
    p.z0 = z;
    z += p.thickness;
    p.z1 = z;
  }
  c.thickness = z;
}

/// A face name of the box, checked: x0 x1 y0 y1 z0 z1 (a beam: x0 x1 z0 z1).
std::string read_face(const TableReader& t, bool beam, const std::string& fallback = "")
{
  const std::string face = fallback.empty() ? t.string("face") : t.string("face", fallback);
  const std::vector<std::string> faces =
      beam ? std::vector<std::string>{"x0", "x1", "z0", "z1"}
           : std::vector<std::string>{"x0", "x1", "y0", "y1", "z0", "z1"};
  if (std::find(faces.begin(), faces.end(), face) == faces.end())
    t.fail("face", beam ? "a beam's faces are x0, x1 (its ends), z0, z1 (bottom, top)"
                        : "a plate's faces are x0, x1, y0, y1, z0, z1");
  return face;
}

Support read_support(const TableReader& t, Structure s)
{
  Support sp;
  const bool beam = s == Structure::beam;
  sp.face = read_face(t, beam);
  const int normal = sp.face[0] - 'x'; // 0, 1, 2
  sp.type = t.string("type");
  if (sp.type == "clamped")
    sp.fixed = {true, true, true};
  else if (sp.type == "symmetry")
    sp.fixed[static_cast<std::size_t>(normal)] = true;
  else if (sp.type == "simply_supported")
  {
    if (normal == 2)
      t.fail("type", "simply_supported is for the edge faces (x0, x1, y0, y1)");
    // w = 0 and the tangential in-plane displacement = 0 on the face: the
    // support of the Navier solution.
    sp.fixed[2] = true;
    if (!beam)
      sp.fixed[normal == 0 ? 1 : 0] = true;
  }
  else if (sp.type == "fixed")
  {
    for (const auto& comp : t.strings("components"))
    {
      if (comp != "x" && comp != "y" && comp != "z")
        t.fail("components", fmt::format("unknown component '{}' (x, y, z)", comp));
      if (beam && comp == "y")
        t.fail("components", "a beam has components x and z");
      sp.fixed[static_cast<std::size_t>(comp[0] - 'x')] = true;
    }
  }
  else
    t.fail("type", "unknown support (clamped, symmetry, simply_supported, fixed)");
  t.finish();
  return sp;
}

} // namespace

std::string to_string(Measure m)
{
  switch (m)
  {
  case Measure::hoffman:
    return "hoffman";
  case Measure::chang_springer:
    return "chang_springer";
  case Measure::von_mises:
    return "von_mises";
  }
  return "?";
}

bool Load::contains(double a, double b, bool beam) const
{
  if (whole_face())
    return true;
  if (radius > 0)
    return beam ? std::abs(a - center[0]) <= radius
                : std::hypot(a - center[0], b - center[1]) <= radius;
  return std::abs(a - center[0]) <= half_size[0] &&
         (beam || std::abs(b - center[1]) <= half_size[1]);
}

std::array<double, 3> Case::peak_force(const Load& l) const
{
  double peak = 0;
  const auto& f = l.history.values();
  if (f.empty())
    peak = 1.0;
  for (double v : f)
    peak = std::max(peak, std::abs(v));
  return {l.force[0] * peak, l.force[1] * peak, l.force[2] * peak};
}

const PlasticityOf* Case::plasticity_of(const std::string& material) const
{
  for (const auto& p : plasticity)
    if (p.material == material)
      return &p;
  return nullptr;
}

double physical_memory()
{
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
}

MeshEstimate estimate_mesh(const Case& c)
{
  const auto& s = c.screen;
  const double layers = static_cast<double>(c.plies.size()) * s.cells_per_ply;
  auto count = [](double extent, double h) { return std::max(1.0, std::ceil(extent / h - 1e-9)); };
  const double nx = count(c.length, s.cell_size);
  MeshEstimate e;
  const bool direct = s.linear_solver == "direct";
  if (c.structure == Structure::beam)
  {
    const bool tri = s.cell == "tri";
    e.cells = nx * layers * (tri ? 2 : 1);
    e.bytes = nx * layers * screen_bytes_per_quad;
    e.shape = fmt::format("{:.3g} x {:.3g} {} of the {:g} mm beam", nx, layers,
                          tri ? "x 2 triangles" : "quadrilaterals", c.length);
    return e;
  }
  const double per_hex = direct ? screen_bytes_per_hex_direct : screen_bytes_per_hex_iterative;
  if (c.hole_radius > 0)
  {
    // gmsh grades from hole_size within about 4 radii of the hole's edge to
    // size elsewhere, and puts at least one cell through each ply: count
    // hexahedron-sized volumes of either size, about 6 tetrahedra each.
    const double r = c.hole_radius;
    const double near = std::min(c.length * c.width, 3.14159265358979 * 25 * r * r);
    double hexes = 0;
    for (const auto& p : c.plies)
      hexes += near / (s.hole_size * s.hole_size) * count(p.thickness, s.hole_size) +
               c.length * c.width / (s.cell_size * s.cell_size) * count(p.thickness, s.cell_size);
    e.cells = 6 * hexes;
    e.bytes = hexes * per_hex;
    e.shape = fmt::format("about {:.3g} tetrahedra (gmsh, graded from hole_size {:g} mm)", e.cells,
                          s.hole_size);
    return e;
  }
  const double ny = count(c.width, s.cell_size);
  const bool tet = s.cell == "tet";
  e.cells = nx * ny * layers * (tet ? 6 : 1);
  e.bytes = nx * ny * layers * per_hex;
  e.shape = fmt::format("{:.3g} x {:.3g} x {:.3g} {} of the {:g} x {:g} mm plate", nx, ny, layers,
                        tet ? "x 6 tetrahedra" : "hexahedra", c.length, c.width);
  return e;
}

Case read_case(const std::filesystem::path& file)
{
  const std::string fname = file.string();
  const toml::table root = io::parse_toml_file(fname);
  const TableReader top(root, fname, "");
  Case c;
  c.file = file;
  c.title = top.string("title", "");
  // Materials: the bundled library (or the case's), then the case's own.
  const material::MaterialLibrary lib = material::read_file_materials(top, file.parent_path());

  // Structure
  const auto st = top.table("structure");
  const std::string type = st.string("type");
  if (type == "plate")
    c.structure = Structure::plate;
  else if (type == "beam")
    c.structure = Structure::beam;
  else
    st.fail("type", "unknown structure (plate: a 3D solid; beam: a 2D plane-stress section)");
  c.length = read_length(st, "length");
  c.width = read_length(st, "width");
  if (auto hole = st.optional_table("hole"))
  {
    if (c.structure != Structure::plate)
      st.fail("hole", "a hole is for plates (the 3D solid)");
    const auto ctr = hole->numbers("center", 2);
    c.hole_center = {ctr[0], ctr[1]};
    c.hole_radius = read_length(*hole, "radius");
    const double px = std::clamp(ctr[0], 0.0, c.length), py = std::clamp(ctr[1], 0.0, c.width);
    if (std::hypot(px - ctr[0], py - ctr[1]) >= c.hole_radius)
      hole->fail("center", "the hole lies off the plate");
    if (c.hole_radius >= 0.5 * std::max(c.length, c.width) && ctr[0] > 0 && ctr[1] > 0)
      hole->fail("radius", "the hole takes the whole plate");
    hole->finish();
  }
  st.finish();

  read_layup(top.table("layup"), lib, c);
  for (const auto& p : c.plies)
    c.materials[p.material] = lib.at(p.material);

  for (const auto& s : top.tables("supports"))
    c.supports.push_back(read_support(s, c.structure));
  if (c.supports.empty())
    top.fail_table("no [[supports]]: the structure would be free to move as a rigid body");

  // Functions and loads
  std::map<std::string, model::TimeFunction> functions;
  if (auto fns = top.optional_table("functions"))
    for (const auto& name : fns->keys())
      functions[name] = model::parse_time_function(fns->table(name), name);
  const auto loads = top.tables("loads");
  if (loads.empty())
    top.fail_table("no [[loads]]");
  for (std::size_t i = 0; i < loads.size(); ++i)
  {
    const auto& t = loads[i];
    Load l;
    l.key = fmt::format("loads[{}]", i);
    const bool beam = c.structure == Structure::beam;
    l.face = read_face(t, beam, "z1");
    // The face's extent in its own coordinates.
    const int normal = l.face[0] - 'x';
    const double ext[3] = {c.length, beam ? 0.0 : c.width, c.thickness};
    int axes[2] = {0, 1};
    if (beam)
      axes[0] = normal == 0 ? 2 : 0;
    else
    {
      int k = 0;
      for (int a = 0; a < 3; ++a)
        if (a != normal)
          axes[k++] = a;
    }
    const int ncoord = beam ? 1 : 2;
    if (t.has("radius") && t.has("half_size"))
      t.fail("radius", "give the patch as radius (a circle) or half_size (a rectangle), not both");
    if (t.has("radius") || t.has("half_size"))
    {
      const auto ctr = t.numbers("center");
      if (ctr.size() != static_cast<std::size_t>(ncoord))
        t.fail("center", fmt::format("needs {} coordinate(s) on face {}", ncoord, l.face));
      l.center = {ctr[0], ncoord == 2 ? ctr[1] : 0.0};
      if (t.has("radius"))
        l.radius = t.positive("radius");
      else
      {
        const auto hs = t.numbers("half_size", static_cast<std::size_t>(ncoord));
        for (double v : hs)
          if (!(v > 0) || !std::isfinite(v))
            t.fail("half_size", "every half size must be > 0");
        l.half_size = {hs[0], ncoord == 2 ? hs[1] : 1.0};
      }
      // The patch must meet the face.
      const double qa = std::clamp(l.center[0], 0.0, ext[axes[0]]);
      const double qb = ncoord == 2 ? std::clamp(l.center[1], 0.0, ext[axes[1]]) : l.center[1];
      const bool meets = l.contains(qa, qb, beam);
      if (!meets)
        t.fail("center",
               fmt::format("the load patch lies off face {} ([0, {}]{}): it loads no boundary",
                           l.face, ext[axes[0]],
                           ncoord == 2 ? fmt::format(" x [0, {}]", ext[axes[1]]) : ""));
    }
    else if (t.has("center"))
      t.fail("center",
             "a center needs a radius or half_size (without them the whole face is loaded)");
    const auto f = t.numbers("force", 3);
    for (double v : f)
      if (std::abs(v) > max_force)
        t.fail("force",
               fmt::format("a component of {:g} N is beyond the limit {:g} N", v, max_force));
    l.force = {f[0], f[1], f[2]};
    if (f[0] == 0 && f[1] == 0 && f[2] == 0)
      t.fail("force", "the force is zero");
    if (beam && f[1] != 0)
      t.fail("force", "a beam's loads lie in the x-z plane: the y component must be 0");
    if (t.has("function"))
    {
      const std::string fn = t.string("function");
      auto it = functions.find(fn);
      if (it == functions.end())
        t.fail("function", "no such function in [functions]");
      l.history = it->second;
    }
    t.finish();
    c.loads.push_back(l);
  }

  if (auto it = top.optional_table("interface"))
  {
    c.interface.normal = material::read_strength(*it, "normal_strength");
    c.interface.shear = material::read_strength(*it, "shear_strength");
    it->finish();
  }
  for (const auto& t : top.tables("plasticity"))
  {
    PlasticityOf p;
    p.material = t.string("material");
    if (!c.materials.count(p.material))
      t.fail("material", "no ply is of this material");
    p.yield = material::read_strength(t, "yield", 0.0);
    p.hardening = t.number("hardening", 0.0);
    if (!(p.hardening >= 0) || !std::isfinite(p.hardening))
      t.fail("hardening", "must be >= 0 (MPa)");
    t.finish();
    c.plasticity.push_back(p);
  }

  // Screening settings
  auto& s = c.screen;
  std::optional<TableReader> mesh_table;
  if (auto sc = top.optional_table("screen"))
  {
    if (sc->has("measures"))
    {
      s.measures.clear();
      for (const auto& m : sc->strings("measures"))
        s.measures.push_back(parse_measure(*sc, m));
    }
    if (sc->has("threshold"))
    {
      s.threshold = sc->number("threshold");
      if (!(s.threshold > 0) || !std::isfinite(s.threshold))
        sc->fail("threshold", "must lie in (0, inf): the index at which a cell counts as critical");
    }
    s.margin = sc->number("margin", 0.0);
    if (!(s.margin >= 0) || !std::isfinite(s.margin))
      sc->fail("margin", "must be >= 0 (mm)");
    s.steps = static_cast<int>(sc->integer("steps", s.steps, 1, 10000));
    s.tolerance = sc->positive("tolerance", s.tolerance);
    s.max_iterations =
        static_cast<int>(sc->integer("max_iterations", s.max_iterations, 1, max_newton_iterations));
    s.mode = sc->string("mode", s.mode);
    if (s.mode != "static" && s.mode != "newmark")
      sc->fail("mode", "static (the load envelope, quasi-static) or newmark (implicit dynamics "
                       "over the load histories)");
    if (s.mode == "newmark")
    {
      s.time_step = sc->positive("time_step");
      double last = 0;
      for (const auto& l : c.loads)
        if (!l.history.times().empty())
          last = std::max(last, l.history.times().back());
      s.end_time = sc->positive("end_time", last > 0 ? last : 0.0);
      if (!(s.end_time > 0))
        sc->fail("mode",
                 "newmark needs [screen] end_time, or loads with a function to take it from");
      if (s.end_time / s.time_step > 1e6)
        sc->fail("time_step", fmt::format("{:.3g} steps to end_time {:g}: too many",
                                          s.end_time / s.time_step, s.end_time));
    }
    else if (sc->has("time_step") || sc->has("end_time"))
      sc->fail(sc->has("time_step") ? "time_step" : "end_time", "is for mode = \"newmark\"");
    s.linear_solver = sc->string("linear_solver", s.linear_solver);
    if (s.linear_solver != "direct" && s.linear_solver != "iterative")
      sc->fail("linear_solver", "direct (MUMPS LU) or iterative (CG + GAMG)");
    s.plasticity = sc->boolean("plasticity", s.plasticity);
    if (auto m = sc->optional_table("mesh"))
    {
      s.cell_size = read_length(*m, "size", s.cell_size);
      s.cells_per_ply = static_cast<int>(m->integer("cells_per_ply", s.cells_per_ply, 1, 64));
      const bool beam = c.structure == Structure::beam;
      s.cell = m->string("cell", beam ? "quad" : (c.hole_radius > 0 ? "tet" : "hex"));
      if (c.hole_radius > 0 && s.cell != "tet")
        m->fail("cell", "a plate with a hole is meshed with tetrahedra (cell = \"tet\")");
      s.hole_size = read_length(*m, "hole_size", 0.25 * s.cell_size);
      if (beam ? (s.cell != "quad" && s.cell != "tri") : (s.cell != "hex" && s.cell != "tet"))
        m->fail("cell",
                beam ? "a beam is meshed with quad or tri" : "a plate is meshed with hex or tet");
      m->finish();
      mesh_table = m;
    }
    else
    {
      s.cell = c.structure == Structure::beam ? "quad" : (c.hole_radius > 0 ? "tet" : "hex");
      s.hole_size = 0.25 * s.cell_size;
    }
    sc->finish();
  }
  else
  {
    s.cell = c.structure == Structure::beam ? "quad" : (c.hole_radius > 0 ? "tet" : "hex");
    s.hole_size = 0.25 * s.cell_size;
  }

  // The size of the mesh, before anything allocates it.
  {
    const MeshEstimate e = estimate_mesh(c);
    const double memory = physical_memory();
    const bool too_many = !(e.cells <= max_screen_cells);
    if (too_many || (memory > 0 && !(e.bytes <= memory)))
    {
      const std::string why =
          too_many
              ? fmt::format("more than the limit of {:.0f} cells (dolfinx's 32-bit cell "
                            "numbers)",
                            max_screen_cells)
              : fmt::format("more than the machine's physical memory of {:.3g} GB", memory / 1e9);
      const std::string msg = fmt::format(
          "the mesh would have {:.3g} cells ({}) and need about {:.3g} GB ({:.0f} kB a {} with "
          "the {} solver, measured), {}: use a coarser mesh",
          e.cells, e.shape, e.bytes / 1e9,
          (c.structure == Structure::beam ? screen_bytes_per_quad
           : s.linear_solver == "direct"  ? screen_bytes_per_hex_direct
                                          : screen_bytes_per_hex_iterative) /
              1e3,
          c.structure == Structure::beam ? "quadrilateral" : "hexahedron", s.linear_solver, why);
      if (mesh_table && mesh_table->has("size"))
        mesh_table->fail("size", msg);
      if (mesh_table && mesh_table->has("cells_per_ply"))
        mesh_table->fail("cells_per_ply", msg);
      st.fail("length", msg);
    }
  }

  // What the measures and the plasticity need of the materials.
  const bool wants_cs =
      std::find(s.measures.begin(), s.measures.end(), Measure::chang_springer) != s.measures.end();
  if (wants_cs && c.plies.size() < 2)
    top.fail_table("the chang_springer measure needs at least two plies (it is evaluated at their "
                   "interfaces)");
  if (wants_cs && c.interface.normal == 0)
    top.fail_table(
        "the chang_springer measure needs [interface] normal_strength and shear_strength");
  for (const auto& [name, m] : c.materials)
  {
    const PlasticityOf* p = c.plasticity_of(name);
    if (m.orthotropic)
    {
      if (p && p->yield > 0)
        top.fail_table(
            fmt::format("[[plasticity]] material '{}': yield is for isotropic (von Mises) "
                        "materials; an orthotropic ply yields on its Hoffman strengths",
                        name));
      if (const auto why = material::hoffman_problem(m.strength); !why.empty())
        top.fail_table(fmt::format(
            "material '{}': {} (the screen's Hoffman index and plasticity need its strengths)",
            name, why));
    }
    else if (!p || !(p->yield > 0))
      top.fail_table(
          fmt::format("isotropic material '{}' needs a [[plasticity]] entry with its yield stress "
                      "(the von Mises yield surface and index)",
                      name));
  }
  top.accept("functions");
  top.finish();
  return c;
}

} // namespace fdem::screen
