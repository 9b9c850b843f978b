#pragma once
/// Through-thickness cracks in a 3D ply mesh by node separation (paper
/// section 2, its simpler option): the topology only, as form_cracks does
/// in 2D. The caller (the solver) carries the nodal state over with the
/// recipe this returns.
///
/// A crack request names a failed wedge and an in-plane direction (the
/// fibres for a matrix crack). The crack runs through the ply's thickness
/// along one of the wedge's three vertical faces (the quadrilaterals over
/// the edges of its triangles): the one most nearly parallel to the
/// direction, or, when that face would start a new crack, a face within
/// `join_angle` of the direction that continues an existing crack or starts
/// at the free boundary (so that cracks grow connected, as in 2D). The face
/// is flagged on both cells beside it. Then every node of a flagged face
/// gets one copy per group of cells around it that are still joined across
/// unflagged faces: a crack opens where it reaches the free boundary or
/// another crack, and stays closed at its tips.
///
/// Only wedges crack; requests on other cells are refused. Cells keep their
/// index and type (no new cells): cell_parent is the identity.

#include "mesh/crack_former.h"
#include "mesh/mesh.h"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace fdem::mesh
{

struct CrackOptions3D
{
  /// Largest angle between the requested direction and a face chosen to
  /// continue a crack instead of the most nearly parallel face, degrees.
  double join_angle = 30;
};

/// Form the requested cracks. `x` holds 3 reference coordinates per node
/// (the copies are appended);
/// `cells` (CSR by `offsets`, with `types`) is updated in place;
/// `crack_faces` holds per cell the bits of its flagged faces (bit f: local
/// face f of faces_of(type)) and is updated with them. A request's (dx, dy)
/// is taken in the plane normal to the wedge's axis (from its bottom to its
/// top triangle), with z the laminate normal.
TopologyChange separate_faces_3d(std::vector<double>& x, std::vector<std::int32_t>& cells,
                                 std::span<const std::int32_t> offsets,
                                 std::span<const CellType> types,
                                 std::vector<std::uint8_t>& crack_faces,
                                 std::span<const CrackRequest> requests,
                                 const CrackOptions3D& options = {});

/// Empty when the wedges of the mesh can be split by split_wedges_3d: every
/// wedge's top triangle lies over its bottom one (node k + 3 the partner of
/// node k) with one partner per node, no node is both a bottom and a top
/// node (plies of one wedge layer) and every bottom triangle is
/// counter-clockwise seen from +z; else the reason, naming a wedge.
std::string split_wedges_problem(std::span<const double> x, std::span<const std::int32_t> cells,
                                 std::span<const std::int32_t> offsets,
                                 std::span<const CellType> types);

/// Cracks through wedges by the 2D splitting scheme (form_cracks with
/// `split`, paper Figure 4) extruded through the ply: the bottom triangles
/// of the wedges form a 2D mesh (their x, y), the crack is formed there
/// (cut lines, new nodes on cut edges, neighbours divided for
/// compatibility, node separation), and every change is extruded: a node
/// inserted on a bottom edge gets its partner on the top edge at the same
/// fraction, a copy its partner's copy, every new triangle its wedge.
/// Preconditions: split_wedges_problem() is empty. `cells`, `offsets`,
/// `types` and `crack_faces` grow by the new cells (appended after the old
/// ones, which keep their index); `x` by the new nodes (in the order of the
/// recipes). Requests on cells other
/// than wedges are refused.
TopologyChange split_wedges_3d(std::vector<double>& x, std::vector<std::int32_t>& cells,
                               std::vector<std::int32_t>& offsets, std::vector<CellType>& types,
                               std::vector<std::uint8_t>& crack_faces,
                               std::span<const CrackRequest> requests,
                               const CrackOptions& options = {});

/// Connected components of a mixed 3D mesh (cells sharing a node are
/// joined): the fragment of every cell, numbered in order of the lowest
/// cell in it; returns the number of fragments.
std::int32_t connected_components(std::span<const std::int32_t> cells,
                                  std::span<const std::int32_t> offsets, std::int32_t num_nodes,
                                  std::vector<std::int32_t>& fragment);

/// The flagged faces of a 3D mesh that are open: no longer shared by two
/// cells (both sides separated). Per cell, the bits of its open crack faces.
std::vector<std::uint8_t> open_crack_faces(std::span<const std::int32_t> cells,
                                           std::span<const std::int32_t> offsets,
                                           std::span<const CellType> types,
                                           std::span<const std::uint8_t> crack_faces);

} // namespace fdem::mesh
