#pragma once
/// Crack formation in a triangle mesh (paper section 2, Figure 4): the
/// topology and geometry only. The caller (the solver) carries the nodal
/// and per-cell state over with the recipe this returns.
///
/// Two methods:
/// A crack starts at a crack tip or at the free boundary (a vertex of the
/// failed cell), so cracks stay connected and open: a failed cell that
/// touches neither is deferred until a crack reaches it (it stays a smeared
/// crack, carrying no stress, in the meantime). Requests of one batch are
/// taken in the order in which they join what exists.
///
/// - `split`: the crack line runs through the failed cell from its start
///   vertex in the requested direction (or, when that line misses the cell,
///   along its edge nearest that direction, else through its centroid). The
///   cell is split along the line (a triangle and a quadrilateral cut on its
///   shorter diagonal, or two triangles when the line starts at a vertex),
///   the new nodes on the cut edges are created, and the uncracked
///   neighbours across those edges are divided at the new nodes so the mesh
///   stays compatible. A cut point within `snap` of a vertex moves to the
///   vertex (no slivers); when both ends of the line snap, the crack runs
///   along an existing edge.
/// - `separate`: the crack runs along the cell's edge from its start vertex
///   most nearly parallel to the requested direction.
///
/// Either way the crack segment is flagged on both cells beside it, and
/// the failed nodes are separated: every node on a flagged edge gets one
/// copy per group of cells around it that is still joined across unflagged
/// edges. A crack therefore opens where it reaches a free boundary or meets
/// another crack, and stays closed (flagged, not separated) at a tip.

#include "mesh/crack_method.h"

#include <cstdint>
#include <span>
#include <vector>

namespace fdem::mesh
{

/// A crack to form through `cell` (reference configuration), along the
/// unit direction (dx, dy).
struct CrackRequest
{
  std::int32_t cell = 0;
  double dx = 1, dy = 0;
  /// Detach the cell instead: all its edges shared with other cells become
  /// cracks (for a failed cell deformed beyond use, see the solver).
  bool detach = false;
};

/// How a node created by the change gets its values: x = (1 - t) x_a + t x_b
/// (and so for u, v, a). A copy made by separation has a == b, t == 0.
struct NodeRecipe
{
  std::int32_t a = 0, b = 0;
  double t = 0;
  bool copy() const { return a == b; }
};

/// What a batch of cracks changed. Old nodes keep their index (a separated
/// node keeps it for one of its groups of cells); new nodes follow in the
/// order of `new_nodes`. Cells: the first num_old_cells keep their index
/// (their nodes may change), the new ones follow.
struct TopologyChange
{
  std::int32_t num_old_nodes = 0, num_old_cells = 0;
  std::vector<NodeRecipe> new_nodes;
  std::vector<std::int32_t> cell_parent; ///< per cell after the change: the old cell it lies in
  std::vector<std::int32_t> cracked;     ///< requests that formed a crack (their cells)
  /// Requests not taken: no piece of the cell has a crack tip or the free
  /// boundary at a vertex, so a crack there would join nothing. Ask again
  /// when the cracks have grown.
  std::vector<std::int32_t> deferred;
  std::int32_t splits = 0;      ///< cracks through a cell (new nodes on its edges)
  std::int32_t along_edges = 0; ///< cracks along an existing edge
  std::int32_t refused = 0;     ///< requests for which no crack of acceptable quality exists
  std::int32_t separated_nodes = 0;
  std::int32_t detached = 0; ///< cells cut free by detach requests
  bool empty() const
  {
    return new_nodes.empty() && cell_parent.size() == std::size_t(num_old_cells);
  }
};

struct CrackOptions
{
  CrackMethod method = CrackMethod::split;
  /// A cut point closer than snap * edge length to a vertex moves to it.
  double snap = 0.2;
  /// Smallest quality 4 sqrt(3) A / (sum of squared edge lengths) (1 for
  /// an equilateral triangle) a split may create; below it the crack runs
  /// along an existing edge instead.
  double min_quality = 0.05;
};

/// Quality 4 sqrt(3) A / sum |edge|^2 of triangle (p0, p1, p2); negative
/// for a clockwise triangle.
double triangle_quality(const double* p0, const double* p1, const double* p2);

/// Form the requested cracks. `x` (2 per node, reference positions) and
/// `cells` (3 per cell, counter-clockwise) are updated in place;
/// `crack_edges` holds per cell the bits of its flagged edges (bit k: the
/// edge from local node k to node k+1 mod 3) and is updated with them.
TopologyChange form_cracks(std::vector<double>& x, std::vector<std::int32_t>& cells,
                           std::vector<std::uint8_t>& crack_edges,
                           std::span<const CrackRequest> requests, const CrackOptions& options);

/// Connected components of the cells (cells sharing a node are joined):
/// the fragment of every cell, numbered by the lowest cell in it; returns
/// the number of fragments.
std::int32_t connected_components(std::span<const std::int32_t> cells, std::int32_t num_nodes,
                                  std::vector<std::int32_t>& fragment);

/// Per node: the sum of the angles of its cells at it (2 pi for a node
/// inside the mesh or at a crack tip, less on the boundary or a separated
/// crack face).
std::vector<double> node_angle_sums(std::span<const double> x, std::span<const std::int32_t> cells);

/// Per cell: bit k set when edge k is shared with no other cell (a
/// boundary edge of the mesh).
std::vector<std::uint8_t> boundary_edge_bits(std::span<const std::int32_t> cells,
                                             std::int32_t num_nodes);

} // namespace fdem::mesh
