#pragma once
/// Unstructured mesh in flat arrays, independent of the file it came from.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace fdem::mesh
{

/// Cell types known to the solver. The element sets decide which they can
/// integrate; the mesh only stores connectivity.
enum class CellType : std::uint8_t
{
  triangle3
};

/// Number of nodes of a cell type.
constexpr int nodes_per_cell(CellType t)
{
  switch (t)
  {
  case CellType::triangle3:
    return 3;
  }
  return 0;
}

/// A named physical group of the mesh file, resolved to mesh indices.
struct PhysicalGroup
{
  std::string name;
  int dim = 0;                     ///< topological dimension of the group's entities
  std::vector<std::int32_t> nodes; ///< every node of the group, sorted, unique
  std::vector<std::int32_t> cells; ///< cells of the group (dim == mesh dim)
  std::vector<std::int32_t>
      facets; ///< facets as node tuples (dim == mesh dim - 1), 2 per edge in 2D
};

/// Node coordinates and cell connectivity of one cell type, plus groups.
struct Mesh
{
  int gdim = 2; ///< geometric dimension
  CellType cell_type = CellType::triangle3;
  std::vector<double> x;           ///< coordinates, gdim per node
  std::vector<std::int32_t> cells; ///< connectivity, nodes_per_cell per cell
  std::vector<PhysicalGroup> groups;
  std::string source; ///< file the mesh was read from (for messages)

  std::int32_t num_nodes() const { return static_cast<std::int32_t>(x.size() / gdim); }
  std::int32_t num_cells() const
  {
    return static_cast<std::int32_t>(cells.size() / nodes_per_cell(cell_type));
  }
  std::span<const std::int32_t> cell(std::int32_t c) const
  {
    const int n = nodes_per_cell(cell_type);
    return {cells.data() + static_cast<std::size_t>(c) * n, static_cast<std::size_t>(n)};
  }
  /// The group of that name, or nullptr.
  const PhysicalGroup* find_group(const std::string& name) const;
};

/// Renumber cells along a Morton (Z-order) curve of their centroids and
/// nodes in order of first use by the cells, so that the element loop walks
/// memory almost sequentially whatever order the mesh generator chose.
/// Groups are renumbered consistently.
void reorder_for_locality(Mesh& mesh);

/// The permutation reorder_for_locality applies: order[i] is the old cell
/// that becomes cell i; new_cell and new_node map old indices to new ones.
struct LocalityOrder
{
  std::vector<std::int32_t> order, new_cell, new_node;
};
LocalityOrder locality_order(std::span<const double> x, int gdim,
                             std::span<const std::int32_t> cells, int nodes_per_cell);

/// A rectangle [0,lx]x[0,ly] of nx*ny squares, each split into two
/// triangles (alternating diagonals). Groups: "domain" (cells), "left",
/// "right", "bottom", "top" (edges). Used by benchmarks and unit tests that
/// need no gmsh.
Mesh make_rectangle(double lx, double ly, int nx, int ny);

/// Append `part` (same cell type, 2D) to `target`: its nodes shifted by
/// (dx, dy), its cells, and its groups renamed NAME + suffix. The nodes are
/// new ones, not merged with target's: the two meshes stay disconnected
/// (as plies of separate bodies, built in code by tests and benchmarks).
void append(Mesh& target, const Mesh& part, double dx, double dy, const std::string& suffix);

} // namespace fdem::mesh
