#pragma once
/// Penalty contact with Coulomb friction between discrete bodies in 2D
/// (paper section 4, eqs 14-16): node-to-segment, two-pass, a binned broad
/// phase with a skin (Verlet list), and exact conservation of linear and
/// angular momentum.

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
  std::int64_t candidates = 0; ///< node-segment pairs in the Verlet list
  std::int64_t active = 0;     ///< pairs in contact
  std::int64_t rebuilds = 0;   ///< broad-phase rebuilds so far
};

class PenaltyContact2D
{
public:
  /// Contact between the bodies of the laws' table: pair_law[a * num_bodies
  /// + b] is an index into `laws` or -1 (symmetric; a == b is self-contact).
  /// `segment_thickness` is the out-of-plane thickness of each boundary
  /// segment's cell. Only the boundary of bodies that take part is kept.
  /// During a run (after a topology change) `u` is the current displacement:
  /// new contacts then need a crossing from the current positions, and the
  /// contacts in force go on (with their friction history) on the segments
  /// that still join the same two nodes; at the
  /// start (u empty) bodies that touch are found in contact.
  void build(const mesh::Boundary& boundary, std::span<const std::int32_t> node_body,
             std::span<const double> segment_thickness, std::span<const double> x0, int num_bodies,
             std::vector<ContactLaw> laws, std::vector<std::int32_t> pair_law,
             std::span<const double> u = {});

  bool empty() const { return seg_.empty(); }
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

private:
  void rebuild(std::span<const double> x0, std::span<const double> u);

  std::vector<ContactLaw> laws_;
  std::vector<std::int32_t> pair_law_;
  int num_bodies_ = 0;
  // Boundary of the bodies in contact.
  std::vector<std::int32_t> seg_;      ///< 2 nodes per segment
  std::vector<std::int32_t> seg_body_; ///< body per segment
  std::vector<std::int32_t> node_;     ///< boundary nodes
  std::vector<std::int32_t> node_body_;
  std::vector<double> node_area_;                     ///< tributary length * thickness, mm^2
  std::vector<std::int32_t> node_seg_off_, node_seg_; ///< segments around each node
  std::vector<double> node_law_alpha_;                ///< largest penalty acting on the node
  // Verlet list of candidate pairs (boundary node index, segment) with
  // friction history, sorted by (node, segment).
  std::vector<std::int32_t> cand_node_, cand_seg_;
  std::vector<double> cand_xi_, cand_tau_; ///< previous projection, tangential traction
  std::vector<std::uint8_t> cand_active_;
  std::vector<double> x_build_;        ///< boundary node positions at the last rebuild
  std::vector<double> x_prev_;         ///< boundary node positions at the previous step
  std::vector<std::int32_t> seg_bidx_; ///< boundary-node indices of the segment ends
  bool first_call_ = true;
  std::span<const std::uint8_t> excluded_;
  double skin_ = 0, max_seg_ = 0;
  bool built_ = false;
  ContactStats stats_;
  // scratch of the broad phase
  std::vector<std::uint64_t> keys_;
  std::vector<std::int32_t> bucket_off_, bucket_seg_;
  // Rebuild scratch, kept to reuse its capacity.
  std::vector<std::int32_t> scratch_seg_, scratch_fill_, scratch_local_;
  std::vector<std::int32_t> new_node_, new_seg_;
  std::vector<double> new_xi_, new_tau_;
  std::vector<std::uint8_t> new_active_;
};

} // namespace fdem::contact
