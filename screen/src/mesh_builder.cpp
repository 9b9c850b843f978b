#include "mesh_builder.h"

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/fem/CoordinateElement.h>
#include <dolfinx/graph/AdjacencyList.h>
#include <dolfinx/mesh/generation.h>
#include <dolfinx/mesh/utils.h>

#include <fmt/format.h>
#include <gmsh.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace fdem::screen
{
namespace
{
/// The plate with a hole, meshed by gmsh on rank 0 (tetrahedra; the plies
/// as fragments of one another so that their faces conform), graded from
/// hole_size at the hole's edge to cell_size at a distance of 4 radii.
/// Returns flat cells (4 nodes each) and coordinates (3 each); empty on
/// the other ranks.
std::pair<std::vector<std::int64_t>, std::vector<double>> gmsh_plate_with_hole(const Case& c)
{
  gmsh::initialize();
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::model::add("screen");
  std::vector<std::pair<int, int>> plies;
  for (const auto& p : c.plies)
    plies.push_back({3, gmsh::model::occ::addBox(0, 0, p.z0, c.length, c.width, p.thickness)});
  const double r = c.hole_radius;
  const int cyl = gmsh::model::occ::addCylinder(c.hole_center[0], c.hole_center[1], -1.0, 0, 0,
                                                c.thickness + 2.0, r);
  std::vector<std::pair<int, int>> cut;
  std::vector<std::vector<std::pair<int, int>>> cut_map;
  gmsh::model::occ::cut(plies, {{3, cyl}}, cut, cut_map);
  if (cut.size() > 1)
  {
    std::vector<std::pair<int, int>> frag;
    std::vector<std::vector<std::pair<int, int>>> frag_map;
    const std::vector<std::pair<int, int>> first(cut.begin(), cut.begin() + 1),
        rest(cut.begin() + 1, cut.end());
    gmsh::model::occ::fragment(first, rest, frag, frag_map);
  }
  gmsh::model::occ::synchronize();
  // The hole's edges: the curves on the cylinder r from its axis.
  std::vector<std::pair<int, int>> curves;
  gmsh::model::getEntities(curves, 1);
  std::vector<double> on_hole;
  for (const auto& [dim, tag] : curves)
  {
    double x0, y0, z0, x1, y1, z1;
    gmsh::model::getBoundingBox(dim, tag, x0, y0, z0, x1, y1, z1);
    auto d = [&](double x, double y)
    { return std::hypot(x - c.hole_center[0], y - c.hole_center[1]); };
    if (std::abs(d(x0, y0) - r) < 1e-6 * r + 1e-9 && std::abs(d(x1, y1) - r) < 1e-6 * r + 1e-9)
      on_hole.push_back(tag);
  }
  const int fd = gmsh::model::mesh::field::add("Distance");
  gmsh::model::mesh::field::setNumbers(fd, "EdgesList", on_hole);
  gmsh::model::mesh::field::setNumber(fd, "NumPointsPerCurve", 100);
  const int ft = gmsh::model::mesh::field::add("Threshold");
  gmsh::model::mesh::field::setNumber(ft, "InField", fd);
  gmsh::model::mesh::field::setNumber(ft, "SizeMin", c.screen.hole_size);
  gmsh::model::mesh::field::setNumber(ft, "SizeMax", c.screen.cell_size);
  gmsh::model::mesh::field::setNumber(ft, "DistMin", 0.0);
  gmsh::model::mesh::field::setNumber(ft, "DistMax", 4 * r);
  gmsh::model::mesh::field::setAsBackgroundMesh(ft);
  gmsh::option::setNumber("Mesh.MeshSizeExtendFromBoundary", 0);
  gmsh::option::setNumber("Mesh.MeshSizeFromPoints", 0);
  gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 0);
  gmsh::model::mesh::generate(3);
  std::vector<std::size_t> ntags;
  std::vector<double> coords, param;
  gmsh::model::mesh::getNodes(ntags, coords, param, -1, -1, false, false);
  std::vector<std::size_t> etags, enodes;
  gmsh::model::mesh::getElementsByType(4, etags, enodes);
  gmsh::finalize();
  std::unordered_map<std::size_t, std::int64_t> index;
  for (std::size_t i = 0; i < ntags.size(); ++i)
    index[ntags[i]] = static_cast<std::int64_t>(i);
  std::vector<std::int64_t> cells(enodes.size());
  for (std::size_t i = 0; i < enodes.size(); ++i)
    cells[i] = index.at(enodes[i]);
  return {std::move(cells), std::move(coords)};
}
} // namespace

LaminateMesh build_mesh(MPI_Comm comm, const Case& c)
{
  namespace dm = dolfinx::mesh;
  const auto& s = c.screen;
  const std::size_t nplies = c.plies.size();
  const std::size_t nt = nplies * static_cast<std::size_t>(s.cells_per_ply);
  const auto nx = static_cast<std::size_t>(std::max(1.0, std::ceil(c.length / s.cell_size - 1e-9)));
  LaminateMesh lm;
  // Built with unit spacing through the thickness (z in [0, nt]), then
  // mapped so that cell layer k of ply j spans its share of that ply.
  if (c.hole_radius > 0)
  {
    int rank = 0;
    MPI_Comm_rank(comm, &rank);
    std::vector<std::int64_t> cells;
    std::vector<double> x;
    if (rank == 0)
    {
      try
      {
        std::tie(cells, x) = gmsh_plate_with_hole(c);
      }
      catch (const std::string& e) // gmsh 4.8 throws its last error message
      {
        gmsh::finalize();
        throw std::runtime_error(
            fmt::format("{}: gmsh could not mesh the plate with its hole: {}", c.file.string(), e));
      }
    }
    const dolfinx::fem::CoordinateElement cmap(dm::CellType::tetrahedron, 1);
    auto adj = dolfinx::graph::regular_adjacency_list(std::move(cells), 4);
    lm.mesh = std::make_shared<dm::Mesh>(
        dm::create_mesh(comm, adj, cmap, x, {x.size() / 3, 3}, dm::GhostMode::none));
    lm.normal_axis = 2;
    lm.cell_size = s.hole_size; // the finest: the marking's reach is set near the hole
  }
  else if (c.structure == Structure::plate)
  {
    const auto ny =
        static_cast<std::size_t>(std::max(1.0, std::ceil(c.width / s.cell_size - 1e-9)));
    const auto ct = s.cell == "tet" ? dm::CellType::tetrahedron : dm::CellType::hexahedron;
    lm.mesh = std::make_shared<dm::Mesh>(
        dm::create_box(comm, {{{0.0, 0.0, 0.0}, {c.length, c.width, static_cast<double>(nt)}}},
                       {nx, ny, nt}, ct, dm::GhostMode::none));
    lm.normal_axis = 2;
    lm.cell_size = std::max(c.length / static_cast<double>(nx), c.width / static_cast<double>(ny));
  }
  else
  {
    const auto ct = s.cell == "tri" ? dm::CellType::triangle : dm::CellType::quadrilateral;
    lm.mesh = std::make_shared<dm::Mesh>(
        dm::create_rectangle(comm, {{{0.0, 0.0}, {c.length, static_cast<double>(nt)}}}, {nx, nt},
                             ct, dm::GhostMode::none));
    lm.normal_axis = 1;
    lm.cell_size = c.length / static_cast<double>(nx);
  }
  // Layer interfaces in z.
  std::vector<double> zl(nt + 1);
  for (std::size_t j = 0; j < nplies; ++j)
    for (int k = 0; k <= s.cells_per_ply; ++k)
      zl[j * static_cast<std::size_t>(s.cells_per_ply) + static_cast<std::size_t>(k)] =
          c.plies[j].z0 + c.plies[j].thickness * k / s.cells_per_ply;
  std::span<double> x = lm.mesh->geometry().x();
  const int ax = lm.normal_axis;
  for (std::size_t i = 0; i < (c.hole_radius > 0 ? 0 : x.size() / 3); ++i)
  {
    double& z = x[3 * i + static_cast<std::size_t>(ax)];
    const double k = std::clamp(z, 0.0, static_cast<double>(nt));
    const auto k0 = std::min(static_cast<std::size_t>(std::floor(k)), nt - 1);
    const double f = k - static_cast<double>(k0);
    z = zl[k0] + f * (zl[k0 + 1] - zl[k0]);
  }
  // Ply of each local cell, from its midpoint.
  const int tdim = lm.mesh->topology().dim();
  const std::int32_t ncells = lm.mesh->topology().index_map(tdim)->size_local();
  std::vector<std::int32_t> cells(static_cast<std::size_t>(ncells));
  for (std::int32_t i = 0; i < ncells; ++i)
    cells[static_cast<std::size_t>(i)] = i;
  const auto mid = dm::compute_midpoints(*lm.mesh, tdim, cells);
  lm.ply_of_cell.resize(cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i)
  {
    const double z = mid[3 * i + static_cast<std::size_t>(ax)];
    std::size_t j = 0;
    while (j + 1 < nplies && z > c.plies[j].z1)
      ++j;
    lm.ply_of_cell[i] = static_cast<int>(j);
  }
  return lm;
}

} // namespace fdem::screen
