#pragma once
/// Discrete bodies: cells grouped into bodies whose nodes never coincide,
/// and the boundary segments that contact and bonds act on.

#include "mesh/mesh.h"

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace fdem::mesh
{

/// Give every body its own nodes: a node used by cells of k different
/// bodies becomes k nodes at the same position. Cell connectivity is
/// updated; a group's node list gets every copy of its nodes, and a group's
/// facets refer to the copies of the body whose cell has that edge.
/// Returns the body of every node.
std::vector<std::int32_t> separate_bodies(Mesh& mesh, std::span<const std::int32_t> body_of_cell);

/// Boundary segments of a triangle mesh: edges used by exactly one cell,
/// oriented so that the cell lies to their left (counter-clockwise cells):
/// the outward normal of segment (a, b) is (b - a) rotated by -90 degrees.
struct Boundary
{
  std::vector<std::int32_t> segments;     ///< 2 nodes per segment
  std::vector<std::int32_t> segment_cell; ///< the cell of each segment
  std::vector<std::int32_t> nodes;        ///< boundary nodes, sorted
  /// node_segments[node_offsets[i] .. node_offsets[i+1]): the (one or two,
  /// more at a pinch point) segments around boundary node nodes[i]
  std::vector<std::int32_t> node_offsets, node_segments;

  std::int32_t num_segments() const { return static_cast<std::int32_t>(segment_cell.size()); }
};

Boundary extract_boundary(std::span<const std::int32_t> cells, std::int32_t num_nodes);

/// Local faces of a 3D cell type, counter-clockwise seen from outside
/// (gmsh node orders, mesh.h); -1 ends a triangle. Wedge: 0 bottom, 1 top,
/// 2 + k the quadrilateral over the bottom edge from node k to k + 1 mod 3.
struct FaceTable
{
  int count = 0;
  int nodes[6][4] = {};
};
const FaceTable& faces_of(CellType t);

/// A face by its sorted nodes (-1 padded for a triangle), for hash maps.
struct FaceKey
{
  std::array<std::int32_t, 4> n;
  bool operator==(const FaceKey&) const = default;
};
struct FaceKeyHash
{
  std::size_t operator()(const FaceKey& k) const
  {
    std::uint64_t h = 1469598103934665603ULL;
    for (auto v : k.n)
      h = (h ^ static_cast<std::uint32_t>(v)) * 1099511628211ULL;
    return static_cast<std::size_t>(h);
  }
};
/// The key of local face f (of table ft) of the cell whose nodes start at
/// cells[off].
FaceKey face_key(std::span<const std::int32_t> cells, std::int32_t off, const FaceTable& ft, int f);

/// Boundary faces of a 3D mesh: faces used by exactly one cell, their nodes
/// ordered counter-clockwise seen from outside (the right-hand normal points
/// out of the cell). Triangles have face[4 f + 3] = -1.
struct BoundaryFaces
{
  std::vector<std::int32_t> faces;     ///< 4 nodes per face
  std::vector<std::int32_t> face_cell; ///< the cell of each face
  std::vector<std::int32_t> nodes;     ///< boundary nodes, sorted

  std::int32_t num_faces() const { return static_cast<std::int32_t>(face_cell.size()); }
};

BoundaryFaces extract_boundary_faces(std::span<const std::int32_t> cells,
                                     std::span<const std::int32_t> offsets,
                                     std::span<const CellType> types, std::int32_t num_nodes);

/// The boundary of a mesh in either dimension: what contact and bonds are
/// built on, so that their callers need not know the dimension. 2D: the
/// boundary segments (extract_boundary) with the out-of-plane thickness of
/// each segment's cell; 3D: the boundary faces (extract_boundary_faces).
struct Surface
{
  int dim = 2;
  Boundary segments;                     ///< 2D
  std::vector<double> segment_thickness; ///< 2D: per segment, mm
  BoundaryFaces faces;                   ///< 3D
};

/// The surface of a mesh of dimension `dim`: in 2D, cells holds 3 nodes per
/// triangle (offsets and types are not read) and cell_thickness the
/// thickness of every cell; in 3D, cell c has type types[c] and nodes
/// cells[offsets[c] .. offsets[c + 1]) (cell_thickness is not read).
Surface extract_surface(int dim, std::span<const std::int32_t> cells,
                        std::span<const std::int32_t> offsets, std::span<const CellType> types,
                        std::span<const double> cell_thickness, std::int32_t num_nodes);

} // namespace fdem::mesh
