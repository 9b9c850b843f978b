#pragma once
/// Penalty contact with Coulomb friction between discrete bodies in 3D
/// (paper section 4, eqs 14-16): node-to-face, every boundary node a
/// contactor against the faces of the bodies it may touch (two-pass), a
/// hashed-grid broad phase with a skin (Verlet list), friction in the
/// tangent plane, and exact conservation of linear and angular momentum.
///
/// Faces are the boundary faces of the mesh (mesh::extract_boundary_faces):
/// triangles, and quadrilaterals taken as two triangles cut along their
/// shorter diagonal (a planar approximation of the bilinear face). The law
/// is that of 2D (ContactLaw): normal traction alpha_n times the
/// penetration, tangential traction from an elastic-slip spring alpha_t
/// capped by mu times the normal traction (return mapping), on the node's
/// tributary area.

#include "contact/penalty_contact.h"
#include "mesh/bodies.h"

#include <cstdint>
#include <span>
#include <vector>

namespace fdem::contact
{

class PenaltyContact3D
{
public:
  /// As PenaltyContact2D::build, on the boundary faces of a 3D mesh. With
  /// `u` (a rebuild during the run) the contacts in force carry over, with
  /// their friction, to the triangle with the same three nodes.
  void build(const mesh::BoundaryFaces& boundary, std::span<const std::int32_t> node_body,
             std::span<const double> x0, int num_bodies, std::vector<ContactLaw> laws,
             std::vector<std::int32_t> pair_law, std::span<const double> u = {});

  bool empty() const { return tri_.empty(); }

  /// f -= contact forces at u (f holds f_int - f_ext). Returns the stored
  /// penalty energy; adds the friction dissipation of this step to
  /// `dissipated`.
  double add_forces(std::span<const double> x0, std::span<const double> u, std::span<double> f,
                    double& dissipated);

  /// Largest squared frequency that a contact spring adds to a node:
  /// 4 alpha A / m, as in 2D.
  double max_omega_squared(std::span<const double> node_mass) const;

  /// Nodes (by mesh index) that take no part as contactors.
  void set_excluded_nodes(std::span<const std::uint8_t> excluded) { excluded_ = excluded; }

  const ContactStats& stats() const { return stats_; }
  std::size_t memory_bytes() const;
  double skin() const { return skin_; }
  std::int32_t num_triangles() const { return static_cast<std::int32_t>(tri_body_.size()); }

private:
  void rebuild(std::span<const double> x0, std::span<const double> u);

  std::vector<ContactLaw> laws_;
  std::vector<std::int32_t> pair_law_;
  int num_bodies_ = 0;
  std::vector<std::int32_t> tri_;      ///< 3 mesh nodes per contact triangle
  std::vector<std::int32_t> tri_bidx_; ///< their boundary-node indices
  std::vector<std::int32_t> tri_body_;
  std::vector<std::int32_t> node_; ///< boundary nodes (mesh indices), sorted
  std::vector<std::int32_t> node_body_;
  std::vector<double> node_area_; ///< tributary area, mm^2
  std::vector<double> node_law_alpha_;
  std::vector<std::int32_t> node_tri_off_, node_tri_; ///< triangles around each node
  // Verlet list (boundary node, triangle), sorted by node then triangle.
  std::vector<std::int32_t> cand_node_, cand_tri_;
  // The contact state per boundary node (a node touches at most one
  // triangle): its triangle (-1: none) and tangential traction.
  std::vector<std::int32_t> contact_tri_;
  std::vector<double> contact_tau_;      ///< 3 per boundary node
  std::vector<double> x_build_, x_prev_; ///< 3 per boundary node
  bool first_call_ = true;
  std::span<const std::uint8_t> excluded_;
  double skin_ = 0, max_edge_ = 0;
  bool built_ = false;
  ContactStats stats_;
  std::vector<std::int32_t> bucket_off_, bucket_tri_, fill_, local_;
  std::vector<float> box_; ///< grown box (lo, hi) per triangle, rounded outwards
  std::vector<std::int32_t> new_node_, new_tri_;
};

} // namespace fdem::contact
