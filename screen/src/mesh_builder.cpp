#include "mesh_builder.h"

#include <dolfinx/common/IndexMap.h>
#include <dolfinx/mesh/generation.h>
#include <dolfinx/mesh/utils.h>

#include <algorithm>
#include <cmath>

namespace fdem::screen
{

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
  if (c.structure == Structure::plate)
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
  for (std::size_t i = 0; i < x.size() / 3; ++i)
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
