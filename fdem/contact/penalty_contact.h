#pragma once
/// Penalty contact with Coulomb friction between discrete bodies (paper
/// section 4, eqs 14-16), one implementation for 2D and 3D: every boundary
/// node a contactor against the facets of the bodies it may touch
/// (two-pass), a hashed-grid broad phase with a skin (Verlet list), and
/// exact conservation of linear and angular momentum.
///
/// Facets are boundary segments in 2D (node-to-segment, mesh::Boundary) and
/// boundary triangles in 3D (node-to-face, mesh::BoundaryFaces:
/// quadrilaterals cut into two triangles along their shorter diagonal).
/// The law (ContactLaw) is the same in both: normal traction alpha_n times
/// the penetration, tangential traction from an elastic-slip spring alpha_t
/// capped by mu times the normal traction (return mapping), on the node's
/// tributary area.
///
/// Design: the dimension is data (dim(), taken from the mesh::Surface at
/// build()); each public call dispatches once to a kernel templated on D
/// (2 or 3, both instantiated in penalty_contact.cpp), so no loop branches
/// on the dimension and nothing is virtual. Written once in those kernels:
/// the broad phase (float boxes of the facets grown by the skin, binned on a
/// hashed grid by a two-pass counting sort, the exact point-facet distance
/// after), the rebuild criterion, the crossing rules, the normal penalty,
/// the friction return mapping with its dissipation, the force scatter with
/// the moment couple, excluded nodes, the stable step, the carrying of the
/// contacts in force over build() and renumber_nodes(). What depends on the
/// dimension is in contact/contact_geometry.h (FacetTraits<D>): the facets
/// and tributary areas of a surface, the projection of a point on a facet,
/// the inside tests, the point-facet distance, the grid hash, and the few
/// lines of friction and couple arithmetic whose rounding differs between
/// a scalar (2D) and a vector (3D) tangential traction.
///
/// The contact state is per boundary node (a node touches at most one
/// facet): its facet and tangential traction (1 value in 2D, 3 in 3D). The
/// former 2D code kept it per Verlet pair; the two agree exactly, except
/// that a 2D contact ended when a rebuild dropped its pair from the list
/// while a 3D one went on: FacetTraits<D>::contact_needs_candidate keeps
/// each dimension's rule.

#include "contact/contact_law.h"
#include "mesh/bodies.h"

#include <cstdint>
#include <span>
#include <vector>

namespace fdem::contact
{

/// Counters of the last step.
struct ContactStats
{
  std::int64_t candidates = 0; ///< node-facet pairs in the Verlet list
  std::int64_t active = 0;     ///< pairs in contact
  std::int64_t rebuilds = 0;   ///< broad-phase rebuilds so far
};

class PenaltyContact
{
public:
  /// Contact between the bodies of the laws' table: pair_law[a * num_bodies
  /// + b] is an index into `laws` or -1 (symmetric; a == b is self-contact),
  /// on the surface of the mesh (mesh::extract_surface; its dimension is
  /// the contact's). Only the facets of bodies that take part are kept.
  /// During a run (after a topology change) `u` is the current displacement:
  /// new contacts then need a crossing from the current positions, and the
  /// contacts in force go on (with their friction history) on the facet
  /// with the same nodes; at the start (u empty) bodies that touch are found
  /// in contact.
  void build(const mesh::Surface& surface, std::span<const std::int32_t> node_body,
             std::span<const double> x0, int num_bodies, std::vector<ContactLaw> laws,
             std::vector<std::int32_t> pair_law, std::span<const double> u = {});

  /// 2 or 3: that of the surface of the last build().
  int dim() const { return dim_; }
  bool empty() const { return facet_body_.empty(); }
  /// The mesh nodes were renumbered (new_node[old]): keep the contacts in
  /// force for the next build().
  void renumber_nodes(std::span<const std::int32_t> new_node);

  /// f -= contact forces at u (f holds f_int - f_ext). Returns the stored
  /// penalty energy; adds the friction dissipation of this step to
  /// `dissipated`.
  double add_forces(std::span<const double> x0, std::span<const double> u, std::span<double> f,
                    double& dissipated);

  /// Largest squared frequency that a contact spring adds to a node:
  /// 4 alpha A / m (two passes, equal masses on both sides), for the
  /// stable step.
  double max_omega_squared(std::span<const double> node_mass) const;

  /// Nodes (by mesh index) that take no part as contactors, such as nodes
  /// held by an intact bond; the span must outlive the contact set.
  void set_excluded_nodes(std::span<const std::uint8_t> excluded) { excluded_ = excluded; }

  const ContactStats& stats() const { return stats_; }
  std::size_t memory_bytes() const;
  double skin() const { return skin_; }
  /// Segments (2D) or triangles (3D) of the bodies in contact.
  std::int32_t num_facets() const { return static_cast<std::int32_t>(facet_body_.size()); }
  /// Boundary nodes of the bodies in contact.
  std::int32_t num_nodes() const { return static_cast<std::int32_t>(node_.size()); }

private:
  template <int D>
  void build_dim(const mesh::Surface& surface, std::span<const std::int32_t> node_body,
                 std::span<const double> x0, std::span<const double> u);
  template <int D> void rebuild(std::span<const double> x0, std::span<const double> u);
  template <int D>
  double add_forces_dim(std::span<const double> x0, std::span<const double> u, std::span<double> f,
                        double& dissipated);

  int dim_ = 2;
  std::vector<ContactLaw> laws_;
  std::vector<std::int32_t> pair_law_;
  int num_bodies_ = 0;
  // Surface of the bodies in contact.
  std::vector<std::int32_t> facet_;      ///< dim() mesh nodes per facet
  std::vector<std::int32_t> facet_bidx_; ///< their boundary-node indices
  std::vector<std::int32_t> facet_body_; ///< body per facet
  std::vector<std::int32_t> node_;       ///< boundary nodes (mesh indices), sorted at build()
  std::vector<std::int32_t> node_body_;
  std::vector<double> node_area_;      ///< tributary area, mm^2 (2D: length * thickness)
  std::vector<double> node_law_alpha_; ///< largest penalty acting on the node
  // Verlet list (boundary node, facet), sorted by node then facet.
  std::vector<std::int32_t> cand_node_, cand_facet_;
  // The contact state per boundary node: its facet (-1: none) and
  // tangential traction (1 value in 2D, 3 in 3D).
  std::vector<std::int32_t> contact_facet_;
  std::vector<double> contact_tau_;
  std::vector<double> x_build_; ///< boundary node positions at the last rebuild
  std::vector<double> x_prev_;  ///< boundary node positions at the previous step
  bool first_call_ = true;
  std::span<const std::uint8_t> excluded_;
  double skin_ = 0;
  bool built_ = false;
  ContactStats stats_;
  // Rebuild scratch, kept to reuse its capacity.
  std::vector<float> box_; ///< grown box (lo, hi) per facet, rounded outwards
  std::vector<std::int32_t> bucket_off_, bucket_facet_, fill_, local_;
  std::vector<std::int32_t> new_node_, new_facet_;
  std::vector<std::uint8_t> keep_;
};

} // namespace fdem::contact
