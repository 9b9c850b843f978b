#pragma once
/// Reading meshes through the gmsh C++ API.

#include "mesh/mesh.h"

#include <filesystem>

namespace fdem::mesh
{

/// Read a gmsh mesh (`.msh`, format 4, ASCII or binary) or a geometry
/// (`.geo`, meshed here in 2D with gmsh's defaults and the file's options).
/// Nodes of the triangles and all named physical groups are taken over;
/// groups without a name are named by their tag ("group_<dim>_<tag>").
/// Throws InputError naming the file on a missing file, a parse error or an
/// unsupported element type.
Mesh read_gmsh(const std::filesystem::path& path);

} // namespace fdem::mesh
