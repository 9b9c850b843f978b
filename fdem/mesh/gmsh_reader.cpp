#include "mesh/gmsh_reader.h"

#include "core/error.h"

#include <fmt/format.h>
#include <gmsh.h>

#include <algorithm>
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
constexpr int gmsh_point = 15;
} // namespace

Mesh read_gmsh(const std::filesystem::path& path)
{
  const std::string file = path.string();
  if (!std::filesystem::exists(path))
    throw InputError(fmt::format("{}: mesh file does not exist", file));
  const auto ext = path.extension().string();
  if (ext != ".msh" && ext != ".geo")
    throw InputError(fmt::format("{}: mesh file must be a gmsh .msh or .geo file", file));

  GmshSession session;
  try
  {
    gmsh::open(file);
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

  if (ext == ".geo")
  {
    gmsh::model::mesh::generate(2);
    if (auto err = GmshSession::first_error(); !err.empty())
      throw InputError(fmt::format("{}: gmsh cannot mesh the geometry: {}", file, err));
  }

  // Only linear triangles are supported in this version: refuse the rest
  // rather than silently dropping cells.
  {
    std::vector<int> types;
    gmsh::model::mesh::getElementTypes(types, 2);
    for (int t : types)
      if (t != gmsh_triangle3)
      {
        std::string name;
        int d = 0, order = 0, nn = 0, npv = 0;
        std::vector<double> lc;
        gmsh::model::mesh::getElementProperties(t, name, d, order, nn, lc, npv);
        throw InputError(fmt::format(
            "{}: element type '{}' is not supported (only 3-node triangles)", file, name));
      }
    gmsh::model::mesh::getElementTypes(types, 3);
    if (!types.empty())
      throw InputError(
          fmt::format("{}: the mesh has 3D cells; only 2D meshes are supported", file));
  }

  Mesh mesh;
  mesh.gdim = 2;
  mesh.cell_type = CellType::triangle3;
  mesh.source = file;

  std::vector<std::size_t> node_tags;
  std::vector<double> coord, param;
  gmsh::model::mesh::getNodes(node_tags, coord, param, -1, -1, false, false);
  // Triangles surface by surface. A surface whose triangles are mostly
  // clockwise was drawn with a reversed orientation: all its triangles are
  // flipped. A clockwise triangle among counter-clockwise ones is tangled and
  // left for the element set to refuse with its number and position.
  std::vector<std::size_t> elem_tags, elem_nodes;
  {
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
    }
  }
  // Keep only nodes used by triangles, in gmsh's order.
  std::unordered_map<std::size_t, std::int32_t> tag_to_index;
  std::unordered_map<std::size_t, std::size_t> tag_to_pos;
  tag_to_pos.reserve(node_tags.size());
  for (std::size_t i = 0; i < node_tags.size(); ++i)
    tag_to_pos[node_tags[i]] = i;
  mesh.cells.reserve(elem_nodes.size());
  for (std::size_t tag : elem_nodes)
  {
    auto [it, inserted] =
        tag_to_index.try_emplace(tag, static_cast<std::int32_t>(tag_to_index.size()));
    if (inserted)
    {
      auto p = tag_to_pos.find(tag);
      if (p == tag_to_pos.end())
        throw InputError(fmt::format("{}: triangle refers to unknown node {}", file, tag));
      mesh.x.push_back(coord[3 * p->second]);
      mesh.x.push_back(coord[3 * p->second + 1]);
    }
    mesh.cells.push_back(it->second);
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
            throw InputError(
                fmt::format("{}: physical group '{}' has node {} that belongs to no triangle", file,
                            g.name, t));
          return it->second;
        };
        if (types[k] == gmsh_triangle3)
        {
          for (std::size_t t : etags[k])
            g.cells.push_back(cell_of_tag.at(t));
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

} // namespace fdem::mesh
