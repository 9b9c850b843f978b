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
/// Node orders are gmsh's (docs/model-file.md): the tetrahedron's nodes 0,
/// 1, 2 counter-clockwise seen from node 3; the wedge's bottom triangle 0, 1,
/// 2 counter-clockwise seen from its top triangle 3, 4, 5 (3 above 0); the
/// hexahedron's bottom quadrilateral 0-3 counter-clockwise seen from its top
/// 4-7. `mixed`: a mesh whose cells have several types (Mesh::cell_types).
enum class CellType : std::uint8_t
{
  triangle3,
  tetrahedron4,
  wedge6,
  hexahedron8,
  mixed
};

/// Number of nodes of a cell type (0 for mixed).
constexpr int nodes_per_cell(CellType t)
{
  switch (t)
  {
  case CellType::triangle3:
    return 3;
  case CellType::tetrahedron4:
    return 4;
  case CellType::wedge6:
    return 6;
  case CellType::hexahedron8:
    return 8;
  case CellType::mixed:
    return 0;
  }
  return 0;
}

/// Topological dimension of a cell type.
constexpr int cell_dim(CellType t)
{
  return t == CellType::triangle3 ? 2 : 3;
}

/// Name of a cell type for messages ("triangle3", "wedge6", ...).
const char* cell_type_name(CellType t);

/// Facets of physical groups are stored with a fixed stride: 2 nodes per
/// edge in 2D, 4 per face in 3D (a triangle's 4th entry is -1).
constexpr int facet_stride(int gdim)
{
  return gdim == 2 ? 2 : 4;
}

/// A named physical group of the mesh file, resolved to mesh indices.
struct PhysicalGroup
{
  std::string name;
  int dim = 0;                     ///< topological dimension of the group's entities
  std::vector<std::int32_t> nodes; ///< every node of the group, sorted, unique
  std::vector<std::int32_t> cells; ///< cells of the group (dim == mesh dim)
  std::vector<std::int32_t>
      facets; ///< facets (dim == mesh dim - 1), facet_stride(gdim) entries each
};

/// Node coordinates and cell connectivity, plus groups. The cells have one
/// type (cell_type, nodes_per_cell(cell_type) entries each in `cells`) or,
/// when cell_type is mixed, the type of each is in cell_types and its nodes
/// are cells[cell_offsets[c] .. cell_offsets[c + 1]).
struct Mesh
{
  int gdim = 2; ///< geometric dimension
  CellType cell_type = CellType::triangle3;
  std::vector<double> x;                  ///< coordinates, gdim per node
  std::vector<std::int32_t> cells;        ///< connectivity, concatenated
  std::vector<CellType> cell_types;       ///< mixed meshes only: type per cell
  std::vector<std::int32_t> cell_offsets; ///< mixed meshes only: num_cells() + 1
  std::vector<PhysicalGroup> groups;
  std::string source; ///< file the mesh was read from (for messages)

  std::int32_t num_nodes() const { return static_cast<std::int32_t>(x.size() / gdim); }
  std::int32_t num_cells() const
  {
    return cell_type == CellType::mixed
               ? static_cast<std::int32_t>(cell_types.size())
               : static_cast<std::int32_t>(cells.size() / nodes_per_cell(cell_type));
  }
  CellType type_of(std::int32_t c) const
  {
    return cell_type == CellType::mixed ? cell_types[c] : cell_type;
  }
  std::span<const std::int32_t> cell(std::int32_t c) const
  {
    if (cell_type == CellType::mixed)
      return {cells.data() + cell_offsets[c],
              static_cast<std::size_t>(cell_offsets[c + 1] - cell_offsets[c])};
    const int n = nodes_per_cell(cell_type);
    return {cells.data() + static_cast<std::size_t>(c) * n, static_cast<std::size_t>(n)};
  }
  /// Append a cell (the mesh becomes mixed when its type differs from the
  /// cells' so far).
  void add_cell(CellType t, std::span<const std::int32_t> nodes);
  /// Offsets of every cell into `cells` (num_cells() + 1), for any mesh.
  std::vector<std::int32_t> offsets() const;
  /// The type of every cell, for any mesh.
  std::vector<CellType> types() const;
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
/// The same for cells of any size: cell c is cells[offsets[c] .. offsets[c + 1]).
LocalityOrder locality_order(std::span<const double> x, int gdim,
                             std::span<const std::int32_t> cells,
                             std::span<const std::int32_t> offsets);

/// A rectangle [0,lx]x[0,ly] of nx*ny squares, each split into two
/// triangles (alternating diagonals). Groups: "domain" (cells), "left",
/// "right", "bottom", "top" (edges). Used by benchmarks and unit tests that
/// need no gmsh.
Mesh make_rectangle(double lx, double ly, int nx, int ny);

/// A box [0,lx]x[0,ly]x[0,lz] of nx*ny*nz hexahedra, as hexahedra, or
/// each cut into two wedges (by a vertical diagonal plane, alternating) or
/// six tetrahedra (conforming). Groups: "domain" (cells), "xmin", "xmax",
/// "ymin", "ymax", "zmin", "zmax" (faces).
Mesh make_box(double lx, double ly, double lz, int nx, int ny, int nz, CellType type);

/// Append `part` (same dimension) to `target`: its nodes shifted by
/// (dx, dy[, dz]), its cells, and its groups renamed NAME + suffix. The nodes are
/// new ones, not merged with target's: the two meshes stay disconnected
/// (as plies of separate bodies, built in code by tests and benchmarks).
void append(Mesh& target, const Mesh& part, double dx, double dy, const std::string& suffix,
            double dz = 0);

} // namespace fdem::mesh
