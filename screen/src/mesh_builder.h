#pragma once
/// The screen's mesh of the laminate: a structured box (plate) or
/// rectangle (beam section) whose cell layers follow the plies, each ply
/// `cells_per_ply` cells thick, and the ply of every local cell.

#include "case_file.h"

#include <dolfinx/mesh/Mesh.h>

#include <memory>
#include <vector>

namespace fdem::screen
{

struct LaminateMesh
{
  std::shared_ptr<dolfinx::mesh::Mesh> mesh;
  std::vector<int> ply_of_cell; ///< per local cell
  int normal_axis = 2;          ///< the mesh's coordinate along the laminate's z (2; 1 for a beam)
  double cell_size = 0;         ///< in-plane cell size, mm (the largest of the directions)
};

/// Build the mesh on `comm` (distributed by dolfinx's partitioner).
LaminateMesh build_mesh(MPI_Comm comm, const Case& c);

} // namespace fdem::screen
