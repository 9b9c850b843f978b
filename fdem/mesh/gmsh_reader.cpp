#include "mesh/gmsh_reader.h"

#include "core/error.h"
#include "mesh/geo_scan.h"
#include "mesh/isolated_reader.h"
#include "mesh/mesh_codec.h"

#include <fmt/format.h>
#include <gmsh.h>
#include <unistd.h>

#include <algorithm>
#include <new>
#include <stdexcept>
#include <unordered_map>

namespace fdem::mesh
{

namespace
{
/// gmsh keeps global state: this guard initialises it for one read and
/// finalises it afterwards, also when an exception leaves the reader.
class GmshSession
{
public:
  GmshSession()
  {
    gmsh::initialize(0, nullptr, false);
    gmsh::option::setNumber("General.Terminal", 0);
    gmsh::option::setNumber("General.Verbosity", 1);
    gmsh::option::setNumber("General.NoPopup", 1);
    gmsh::logger::start();
  }
  ~GmshSession()
  {
    try
    {
      gmsh::logger::stop();
      gmsh::finalize();
    }
    catch (...)
    {
    }
  }
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;

  /// The first error gmsh logged, or empty.
  static std::string first_error()
  {
    std::vector<std::string> log;
    gmsh::logger::get(log);
    for (const auto& line : log)
      if (line.rfind("Error", 0) == 0)
        return line;
    return {};
  }
};

// gmsh element type numbers (see gmsh's documentation of the MSH format).
constexpr int gmsh_line2 = 1;
constexpr int gmsh_triangle3 = 2;
constexpr int gmsh_quad4 = 3;
constexpr int gmsh_tet4 = 4;
constexpr int gmsh_hex8 = 5;
constexpr int gmsh_prism6 = 6;
constexpr int gmsh_point = 15;

std::string type_name(int t)
{
  std::string name;
  int d = 0, order = 0, nn = 0, npv = 0;
  std::vector<double> lc;
  gmsh::model::mesh::getElementProperties(t, name, d, order, nn, lc, npv);
  return name;
}

/// det(dx/dxi) at the cell's reference centre: the sign of its orientation.
double centre_jacobian(CellType t, const double* const* p)
{
  double j[3][3] = {};
  auto col = [&](int c, const double* a, const double* b, double w)
  {
    for (int d = 0; d < 3; ++d)
      j[d][c] += w * (b[d] - a[d]);
  };
  if (t == CellType::tetrahedron4)
  {
    for (int c = 0; c < 3; ++c)
      col(c, p[0], p[c + 1], 1.0);
  }
  else if (t == CellType::wedge6)
  {
    // dN/dxi at (1/3, 1/3, 0): the mean of the two triangles' edges, and
    // half the mean vertical edge.
    for (int c = 0; c < 2; ++c)
    {
      col(c, p[0], p[c + 1], 0.5);
      col(c, p[3], p[c + 4], 0.5);
    }
    for (int a = 0; a < 3; ++a)
      col(2, p[a], p[a + 3], 1.0 / 6.0);
  }
  else
  {
    // Hexahedron at the centre: one eighth of the sums of the edges along xi, eta, zeta.
    const int ex[4][2] = {{0, 1}, {3, 2}, {4, 5}, {7, 6}};
    const int ey[4][2] = {{0, 3}, {1, 2}, {4, 7}, {5, 6}};
    const int ez[4][2] = {{0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (int k = 0; k < 4; ++k)
    {
      col(0, p[ex[k][0]], p[ex[k][1]], 0.125);
      col(1, p[ey[k][0]], p[ey[k][1]], 0.125);
      col(2, p[ez[k][0]], p[ez[k][1]], 0.125);
    }
  }
  return j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1]) -
         j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0]) +
         j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
}

/// The mesh of `file` as gmsh reads (and, for a .geo, meshes) it, in this
/// process: run it in a child (read_gmsh). gmsh's state lives only during
/// the call.
Mesh read_with_gmsh(const std::string& file, bool geo)
{
  GmshSession session;
  try
  {
    gmsh::open(file);
  }
  catch (const std::bad_alloc&)
  {
    throw;
  }
  catch (const std::exception& e)
  {
    throw InputError(fmt::format("{}: gmsh cannot read the file: {}", file, e.what()));
  }
  catch (...)
  {
    throw InputError(
        fmt::format("{}: gmsh cannot read the file: {}", file, GmshSession::first_error()));
  }
  if (auto err = GmshSession::first_error(); !err.empty())
    throw InputError(fmt::format("{}: gmsh cannot read the file: {}", file, err));

  if (geo)
  {
    // One thread: OpenMP's thread pool of the process this one was forked
    // from does not exist here, and a team of more than one thread would
    // wait for it for ever.
    for (const char* o : {"General.NumThreads", "Mesh.MaxNumThreads1D", "Mesh.MaxNumThreads2D",
                          "Mesh.MaxNumThreads3D"})
      gmsh::option::setNumber(o, 1);
    gmsh::vectorpair vols;
    gmsh::model::getEntities(vols, 3);
    try
    {
      gmsh::model::mesh::generate(vols.empty() ? 2 : 3);
    }
    catch (const std::string&)
    {
      // gmsh's error, also in its log (below)
    }
    if (auto err = GmshSession::first_error(); !err.empty())
      throw InputError(fmt::format("{}: gmsh cannot mesh the geometry: {}", file, err));
  }

  // 2D meshes: linear triangles. 3D meshes: linear tetrahedra, wedges
  // (prisms) and hexahedra, mixed. Refuse the rest rather than silently
  // dropping cells.
  std::vector<int> types3;
  gmsh::model::mesh::getElementTypes(types3, 3);
  const bool three_d = !types3.empty();
  if (three_d)
  {
    for (int t : types3)
      if (t != gmsh_tet4 && t != gmsh_prism6 && t != gmsh_hex8)
        throw InputError(fmt::format("{}: element type '{}' is not supported (3D meshes: 4-node "
                                     "tetrahedra, 6-node wedges, 8-node hexahedra)",
                                     file, type_name(t)));
  }
  else
  {
    std::vector<int> types;
    gmsh::model::mesh::getElementTypes(types, 2);
    for (int t : types)
      if (t != gmsh_triangle3)
        throw InputError(fmt::format(
            "{}: element type '{}' is not supported (only 3-node triangles)", file, type_name(t)));
  }

  Mesh mesh;
  mesh.gdim = three_d ? 3 : 2;
  mesh.cell_type = three_d ? CellType::mixed : CellType::triangle3;
  mesh.source = file;

  std::vector<std::size_t> node_tags;
  std::vector<double> coord, param;
  gmsh::model::mesh::getNodes(node_tags, coord, param, -1, -1, false, false);
  std::vector<std::size_t> elem_tags, elem_nodes;
  std::vector<CellType> elem_types;
  if (three_d)
  {
    // Volume cells, volume by volume, in gmsh's node order; an inverted
    // cell is refused with its tag.
    std::unordered_map<std::size_t, std::size_t> pos;
    pos.reserve(node_tags.size());
    for (std::size_t i = 0; i < node_tags.size(); ++i)
      pos[node_tags[i]] = i;
    gmsh::vectorpair volumes;
    gmsh::model::getEntities(volumes, 3);
    for (auto [dim, tag] : volumes)
      for (const auto& [gt, ct] :
           {std::pair{gmsh_tet4, CellType::tetrahedron4}, std::pair{gmsh_prism6, CellType::wedge6},
            std::pair{gmsh_hex8, CellType::hexahedron8}})
      {
        std::vector<std::size_t> et, en;
        gmsh::model::mesh::getElementsByType(gt, et, en, tag);
        const int npc = nodes_per_cell(ct);
        for (std::size_t e = 0; e < et.size(); ++e)
        {
          const double* p[8];
          for (int k = 0; k < npc; ++k)
            p[k] = &coord[3 * pos.at(en[npc * e + k])];
          const double det = centre_jacobian(ct, p);
          if (!(det > 0))
            throw InputError(fmt::format("{}: {} {} of volume {} is inverted or degenerate "
                                         "(Jacobian determinant {:.6g} at its centre)",
                                         file, cell_type_name(ct), et[e], tag, det));
          elem_types.push_back(ct);
        }
        elem_tags.insert(elem_tags.end(), et.begin(), et.end());
        elem_nodes.insert(elem_nodes.end(), en.begin(), en.end());
      }
  }
  else
  {
    // Triangles surface by surface. A surface whose triangles are mostly
    // clockwise was drawn with a reversed orientation: all its triangles are
    // flipped. A clockwise triangle among counter-clockwise ones is tangled and
    // left for the element set to refuse with its number and position.
    std::unordered_map<std::size_t, std::size_t> pos;
    pos.reserve(node_tags.size());
    for (std::size_t i = 0; i < node_tags.size(); ++i)
      pos[node_tags[i]] = i;
    gmsh::vectorpair surfaces;
    gmsh::model::getEntities(surfaces, 2);
    for (auto [dim, tag] : surfaces)
    {
      std::vector<std::size_t> et, en;
      gmsh::model::mesh::getElementsByType(gmsh_triangle3, et, en, tag);
      long cw = 0;
      for (std::size_t e = 0; e < et.size(); ++e)
      {
        const double* p0 = &coord[3 * pos.at(en[3 * e])];
        const double* p1 = &coord[3 * pos.at(en[3 * e + 1])];
        const double* p2 = &coord[3 * pos.at(en[3 * e + 2])];
        const double a = (p1[0] - p0[0]) * (p2[1] - p0[1]) - (p2[0] - p0[0]) * (p1[1] - p0[1]);
        cw += a < 0 ? 1 : 0;
      }
      const bool flip = 2 * cw > static_cast<long>(et.size());
      for (std::size_t e = 0; e < et.size(); ++e)
      {
        if (flip)
          std::swap(en[3 * e + 1], en[3 * e + 2]);
        const double* p0 = &coord[3 * pos.at(en[3 * e])];
        const double* p1 = &coord[3 * pos.at(en[3 * e + 1])];
        const double* p2 = &coord[3 * pos.at(en[3 * e + 2])];
        const double a = (p1[0] - p0[0]) * (p2[1] - p0[1]) - (p2[0] - p0[0]) * (p1[1] - p0[1]);
        if (!(a > 0))
          throw InputError(fmt::format(
              "{}: triangle {} (nodes {} {} {}) of surface {} is inverted or degenerate (signed "
              "area {:.6g}, the surface's other triangles have the opposite orientation)",
              file, et[e], en[3 * e], en[3 * e + 1], en[3 * e + 2], tag, (flip ? -0.5 : 0.5) * a));
      }
      elem_tags.insert(elem_tags.end(), et.begin(), et.end());
      elem_nodes.insert(elem_nodes.end(), en.begin(), en.end());
      elem_types.insert(elem_types.end(), et.size(), CellType::triangle3);
    }
  }
  // Keep only nodes used by triangles, in gmsh's order.
  std::unordered_map<std::size_t, std::int32_t> tag_to_index;
  std::unordered_map<std::size_t, std::size_t> tag_to_pos;
  tag_to_pos.reserve(node_tags.size());
  for (std::size_t i = 0; i < node_tags.size(); ++i)
    tag_to_pos[node_tags[i]] = i;
  mesh.cells.reserve(elem_nodes.size());
  const int gd = mesh.gdim;
  for (std::size_t tag : elem_nodes)
  {
    auto [it, inserted] =
        tag_to_index.try_emplace(tag, static_cast<std::int32_t>(tag_to_index.size()));
    if (inserted)
    {
      auto p = tag_to_pos.find(tag);
      if (p == tag_to_pos.end())
        throw InputError(fmt::format("{}: a cell refers to unknown node {}", file, tag));
      for (int d = 0; d < gd; ++d)
        mesh.x.push_back(coord[3 * p->second + d]);
    }
    mesh.cells.push_back(it->second);
  }
  if (three_d)
  {
    mesh.cell_types = elem_types;
    mesh.cell_offsets.assign(1, 0);
    for (auto t : elem_types)
      mesh.cell_offsets.push_back(mesh.cell_offsets.back() + nodes_per_cell(t));
    // One type only: a uniform mesh.
    if (!elem_types.empty() && std::all_of(elem_types.begin(), elem_types.end(),
                                           [&](CellType t) { return t == elem_types[0]; }))
    {
      mesh.cell_type = elem_types[0];
      mesh.cell_types.clear();
      mesh.cell_offsets.clear();
    }
  }
  std::unordered_map<std::size_t, std::int32_t> cell_of_tag;
  cell_of_tag.reserve(elem_tags.size());
  for (std::size_t i = 0; i < elem_tags.size(); ++i)
    cell_of_tag[elem_tags[i]] = static_cast<std::int32_t>(i);

  gmsh::vectorpair groups;
  gmsh::model::getPhysicalGroups(groups);
  for (auto [dim, tag] : groups)
  {
    PhysicalGroup g;
    g.dim = dim;
    gmsh::model::getPhysicalName(dim, tag, g.name);
    if (g.name.empty())
      g.name = fmt::format("group_{}_{}", dim, tag);
    std::vector<int> entities;
    gmsh::model::getEntitiesForPhysicalGroup(dim, tag, entities);
    for (int ent : entities)
    {
      std::vector<int> types;
      std::vector<std::vector<std::size_t>> etags, enodes;
      gmsh::model::mesh::getElements(types, etags, enodes, dim, ent);
      for (std::size_t k = 0; k < types.size(); ++k)
      {
        auto node_index = [&](std::size_t t) -> std::int32_t
        {
          auto it = tag_to_index.find(t);
          if (it == tag_to_index.end())
            throw InputError(fmt::format(
                "{}: physical group '{}' has node {} that belongs to no cell", file, g.name, t));
          return it->second;
        };
        const bool cell_type =
            three_d ? (types[k] == gmsh_tet4 || types[k] == gmsh_prism6 || types[k] == gmsh_hex8)
                    : types[k] == gmsh_triangle3;
        if (cell_type)
        {
          for (std::size_t t : etags[k])
            g.cells.push_back(cell_of_tag.at(t));
          for (std::size_t t : enodes[k])
            g.nodes.push_back(node_index(t));
        }
        else if (three_d && (types[k] == gmsh_triangle3 || types[k] == gmsh_quad4))
        {
          const int n = types[k] == gmsh_triangle3 ? 3 : 4;
          for (std::size_t f = 0; f < enodes[k].size(); f += n)
          {
            for (int j = 0; j < 4; ++j)
              g.facets.push_back(j < n ? node_index(enodes[k][f + j]) : -1);
            for (int j = 0; j < n; ++j)
              g.nodes.push_back(node_index(enodes[k][f + j]));
          }
        }
        else if (three_d && types[k] == gmsh_line2)
        {
          for (std::size_t t : enodes[k])
            g.nodes.push_back(node_index(t));
        }
        else if (types[k] == gmsh_line2)
        {
          for (std::size_t t : enodes[k])
          {
            g.facets.push_back(node_index(t));
            g.nodes.push_back(g.facets.back());
          }
        }
        else if (types[k] == gmsh_point)
        {
          for (std::size_t t : enodes[k])
            g.nodes.push_back(node_index(t));
        }
        else
          throw InputError(
              fmt::format("{}: physical group '{}' has elements of unsupported gmsh type {}", file,
                          g.name, types[k]));
      }
    }
    std::sort(g.nodes.begin(), g.nodes.end());
    g.nodes.erase(std::unique(g.nodes.begin(), g.nodes.end()), g.nodes.end());
    std::sort(g.cells.begin(), g.cells.end());
    for (const auto& other : mesh.groups)
      if (other.name == g.name)
        throw InputError(fmt::format("{}: two physical groups are named '{}'", file, g.name));
    mesh.groups.push_back(std::move(g));
  }
  return mesh;
}

/// read_with_gmsh in a child process under the limits of `options`; how the
/// child failed as an InputError.
Mesh read_isolated(const std::string& file, bool geo, const ReadOptions& options)
{
  ChildLimits limits;
  limits.wall_seconds = options.time_limit;
  limits.memory_bytes = options.memory_limit > 0 ? options.memory_limit : default_memory_limit();
  limits.allow_exec = options.allow_commands;
  auto work = [&]
  {
    try
    {
      return encode_mesh(read_with_gmsh(file, geo));
    }
    catch (const std::string& e) // what gmsh throws on an error
    {
      throw InputError(fmt::format("{}: gmsh cannot read the file: {}", file, e));
    }
  };
  const ChildResult r = run_isolated(work, limits);
  const char* doing = geo ? "meshing the geometry" : "reading the mesh";
  const char* cause = geo ? "gmsh cannot read or mesh this geometry"
                          : "the file is corrupt or not a mesh gmsh can read";
  using S = ChildResult::Status;
  switch (r.status)
  {
  case S::ok:
    try
    {
      return decode_mesh(r.data);
    }
    catch (const std::exception& e)
    {
      throw std::runtime_error(fmt::format("{}: the mesh from gmsh's process: {}", file, e.what()));
    }
  case S::input_error:
    // gmsh's SystemCall says "Could not find /bin/sh: aborting system call"
    // when it cannot start the shell: say why.
    if (!options.allow_commands && r.data.find("system call") != std::string::npos)
      throw InputError(r.data + " (gmsh cannot start programs unless the model allows it: "
                                "meshing.allow_commands = true)");
    throw InputError(r.data);
  case S::failure:
    throw std::runtime_error(fmt::format("{}: {}", file, r.data));
  case S::out_of_memory:
    throw InputError(fmt::format("{}: gmsh ran out of memory while {} (the limit is {:.0f} MiB, "
                                 "meshing.memory_limit)",
                                 file, doing, static_cast<double>(limits.memory_bytes) / 1048576));
  case S::crashed:
    throw InputError(fmt::format("{}: gmsh crashed while {} (signal {}): {}", file, doing,
                                 signal_name(r.signal), cause));
  case S::exited:
    throw InputError(fmt::format("{}: gmsh ended while {} without a result (exit status {}): {}",
                                 file, doing, r.exit_status,
                                 geo ? "the script calls Exit, or gmsh cannot mesh it"
                                     : "the file is corrupt or not a mesh gmsh can read"));
  case S::timed_out:
    break;
  }
  throw InputError(fmt::format("{}: {} took longer than the limit of {:g} s (meshing.time_limit); "
                               "the file may make gmsh loop for ever, or need a longer limit",
                               file, doing, options.time_limit));
}
} // namespace

std::uint64_t default_memory_limit()
{
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0)
    return 0;
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) / 2;
}

Mesh read_gmsh(const std::filesystem::path& path, const ReadOptions& options)
{
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw InputError(ec ? fmt::format("{}: cannot access the mesh file: {}", file, ec.message())
                        : fmt::format("{}: mesh file does not exist", file));
  const auto ext = path.extension().string();
  if (ext != ".msh" && ext != ".geo")
    throw InputError(fmt::format("{}: mesh file must be a gmsh .msh or .geo file", file));
  const bool geo = ext == ".geo";
  if (!geo)
    check_msh_header(path);
  else if (!options.allow_commands)
    check_geo_commands(path);
  return read_isolated(file, geo, options);
}

} // namespace fdem::mesh
