#pragma once
/// Topology changes of a running model (paper section 2): crack formation
/// from failed elements, node separation, fragments, and the renumbering
/// that keeps the element loop local. The object owns the crack state
/// (flagged crack faces, crack groups, deferred cells, separated nodes,
/// fragments, counters) and works on the solver's mesh arrays through a
/// narrow interface:
///
///   1. plan(): which failed cells ask for a crack now (and how);
///   2. change(): form the cracks; the mesh arrays (x, cells) change and
///      the returned mesh::TopologyChange says what moved: the recipe of
///      every new node (interpolated between two old ones, or a copy) and
///      the parent of every cell;
///   3. the solver carries its own state over that record (nodal values,
///      constraints, masses, element and material state, contact, bonds);
///   4. opened(): which failed cells have an open crack now (they become
///      elastic again; the crack carries the opening).
///
/// The coupling's growth step (issue 16) is meant to use the same record:
/// a region replaced by a new mesh is a TopologyChange whose new nodes are
/// interpolated in the old cells and whose new cells name the old cell they
/// lie in, carried over by step 3 unchanged (see docs/design.md, "Topology
/// changes").

#include "element/material_state.h"
#include "mesh/crack_former.h"
#include "mesh/crack_former_3d.h"
#include "mesh/mesh.h"
#include "model/model.h"

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace fdem::element
{
class ElementSet;
class Tri3PlaneStress;
class Solid3D;
} // namespace fdem::element

namespace fdem::solver
{

/// The solver's mesh arrays that a topology change rewrites (references to
/// arrays it owns). 2D: 3 nodes per cell in `cells` (offsets and types
/// unused); 3D: cell c has type types[c] and nodes cells[offsets[c] ..
/// offsets[c + 1]).
struct MeshRef
{
  int dim = 2;
  std::vector<double>& x; ///< reference coordinates, dim per node
  std::vector<std::int32_t>& cells;
  std::vector<std::int32_t>& offsets;
  std::vector<mesh::CellType>& types;

  std::int32_t num_nodes() const { return static_cast<std::int32_t>(x.size() / dim); }
  std::int32_t num_cells() const
  {
    return static_cast<std::int32_t>(dim == 2 ? cells.size() / 3 : offsets.size() - 1);
  }
};

/// Cracks formed from failed elements (mesh/crack_former.h) so far.
struct CrackStats
{
  long batches = 0;         ///< steps in which cracks were formed
  long cracks = 0;          ///< failed elements whose crack was formed
  long splits = 0;          ///< of them, through the element (new nodes)
  long along_edges = 0;     ///< of them, along an existing edge
  long refused = 0;         ///< failed elements with no crack of acceptable quality
  long separated_nodes = 0; ///< node copies made by separation
  long opened = 0;          ///< failed elements made elastic again by an open crack
  long wake = 0;            ///< of them, without a crack of their own (beside a crack face)
  long detached = 0;        ///< failed elements deformed beyond use, cut free
};

/// The cracks that failed cells ask for, by method.
struct CrackPlan
{
  std::vector<mesh::CrackRequest> split, separate;
  bool empty() const { return split.empty() && separate.empty(); }
};

class Topology
{
public:
  /// Principal stretches outside [min, max] cut a failed element free (2D).
  static constexpr double detach_stretch_min = 0.5, detach_stretch_max = 2.0;

  /// Read how the model's parts form cracks and size the crack state for
  /// the mesh. Throws InputError for a 3D model that mixes crack methods,
  /// or splits plies that are not one wedge layer each.
  void init(const model::Model& model, const MeshRef& mesh);

  /// True when some section forms cracks (failure model with crack != none).
  bool forms_cracks() const { return forms_cracks_; }

  /// The cracks the failed cells of the element set ask for: matrix cracks
  /// along the fibres, fibre cracks across the principal plastic strain,
  /// and (2D, finite strain) failed cells deformed beyond use cut free.
  /// Empty when there is nothing new: no failed cell without a crack, or
  /// the same all-deferred cells as at the last attempt on an unchanged
  /// mesh (mesh_version). The crack formers are the dimension's own
  /// (mesh/crack_former.h: edges of triangles; mesh/crack_former_3d.h:
  /// faces of wedge plies, one method per model), so this dispatches once
  /// on the set's type to the 2D or the 3D planner.
  CrackPlan plan(const element::ElementSet& set, const element::MaterialState& st,
                 std::span<const std::int32_t> section, std::span<const double> u,
                 int mesh_version);

  /// Form the planned cracks: the mesh arrays change and the crack state
  /// follows. Returns what moved, or nothing when every request was
  /// deferred (the mesh is unchanged; they are not asked again until it
  /// changes).
  std::optional<mesh::TopologyChange> change(const MeshRef& mesh, const CrackPlan& plan,
                                             int mesh_version);

  /// After the solver has carried its state over `change`: the failed
  /// cells (failed[c] == 1 per cell of the new mesh, from the element set's
  /// failure state; empty without a failure model) whose crack is open
  /// now, to be made elastic again (their stress is carried by the crack),
  /// counted in the statistics.
  std::vector<std::int32_t> opened(const MeshRef& mesh, const mesh::TopologyChange& change,
                                   std::span<const std::uint8_t> failed);

  /// The cells appended since the last renumbering make up more than 2% of
  /// the mesh (2D): renumber for locality.
  bool wants_renumber(std::int32_t num_cells) const
  {
    return static_cast<double>(num_cells - cells_at_renumber_) > 0.02 * num_cells;
  }
  /// The cells were renumbered (cell i is old cell order[i]): permute the
  /// per-cell crack state.
  void renumbered(std::span<const std::int32_t> order);

  /// Cell c was split at its centroid into c (edge 0) and two cells
  /// appended (edges 1 and 2): they keep its crack faces, group, fragment.
  void split_at_centroid(std::int32_t c);

  /// Recount the connected components of the mesh (cells sharing a node).
  void count_fragments(const MeshRef& mesh);

  const CrackStats& stats() const { return stats_; }
  std::int32_t fragments() const { return fragments_; }
  std::span<const std::int32_t> fragment_of_cell() const { return fragment_; }
  /// Per cell: bit k set when its edge from local node k to k+1 is a crack
  /// face (2D); in 3D bit f for local face f of mesh::faces_of (type).
  std::span<const std::uint8_t> crack_edges() const { return crack_edges_; }
  /// Per cell: its crack group (the pieces of one failed element share
  /// it), -1 for a cell without a crack.
  std::span<const std::int32_t> crack_group() const { return crack_group_; }
  std::size_t memory_bytes() const;

private:
  CrackPlan plan_cells(const element::Tri3PlaneStress& elements, const element::MaterialState& st,
                       std::span<const std::int32_t> section, std::span<const double> u,
                       int mesh_version);
  CrackPlan plan_cells(const element::Solid3D& solids, const element::MaterialState& st,
                       std::span<const std::int32_t> section, int mesh_version);
  std::optional<mesh::TopologyChange> change_2d(const MeshRef& mesh, const CrackPlan& plan,
                                                int mesh_version);
  std::optional<mesh::TopologyChange> change_3d(const MeshRef& mesh, const CrackPlan& plan,
                                                int mesh_version);
  std::vector<std::int32_t> opened_2d(const MeshRef& mesh, const mesh::TopologyChange& change,
                                      std::span<const std::uint8_t> failed);
  std::vector<std::int32_t> opened_3d(const MeshRef& mesh, const mesh::TopologyChange& change,
                                      std::span<const std::uint8_t> failed);
  /// The plan is the same set of cells that was all deferred last time, on
  /// the same mesh.
  bool same_as_deferred(const CrackPlan& plan, int mesh_version) const;
  void defer(std::vector<std::int32_t> cells, int mesh_version);
  void count_batch(const mesh::TopologyChange& change);

  const model::Model* model_ = nullptr;
  int dim_ = 2;
  bool forms_cracks_ = false;
  mesh::CrackMethod method_3d_ = mesh::CrackMethod::none; ///< the 3D model's one method
  bool split_3d_ = false; ///< the last 3D change split wedges (else separated nodes)
  std::vector<std::uint8_t> crack_edges_;
  /// The crack of every cracked cell (pieces of one failed element share
  /// it; -1: none).
  std::vector<std::int32_t> crack_group_;
  std::int32_t next_crack_group_ = 0;
  /// 2D: per cell of the last change's old mesh, 1 when it asked for a
  /// crack, 2 when for detaching.
  std::vector<std::int32_t> requested_;
  /// 3D, per node: separated by a crack (it has copies, or is one).
  std::vector<std::uint8_t> node_separated_;
  /// 3D: per-cell softening, failed and mode, reused by plan().
  std::array<std::vector<double>, 3> cell_scratch_;
  /// Failed cells whose cracks were all deferred at mesh version
  /// deferred_version_ (not asked again until the mesh changes).
  std::vector<std::int32_t> deferred_cells_;
  int deferred_version_ = -1;
  std::int32_t cells_at_renumber_ = 0;
  std::vector<std::int32_t> fragment_;
  std::int32_t fragments_ = 1;
  CrackStats stats_;
};

} // namespace fdem::solver
