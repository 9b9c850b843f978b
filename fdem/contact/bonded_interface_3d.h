#pragma once
/// Bonded interfaces between discrete bodies in 3D: the node-to-face
/// counterpart of BondedInterfaces2D (bonded_interface.h). Bonds are found
/// at t = 0 by proximity between a boundary node of one body and a boundary
/// face triangle of the other (faces of mesh::extract_boundary_faces,
/// quadrilaterals cut along their shorter diagonal as in PenaltyContact3D),
/// no interface elements and no matching nodes. The cohesive law of
/// cohesive_law.h acts on the normal opening and on the magnitude of the
/// tangential opening vector; no rebonding; transition interfaces never fail.
/// Forces conserve linear and angular momentum exactly.

#include "contact/bonded_interface.h"
#include "contact/cohesive_law.h"
#include "mesh/bodies.h"
#include "mesh/crack_former.h"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace fdem::contact
{

class BondedInterfaces3D
{
public:
  /// Find the bonds: every boundary node of either body of an interface
  /// within `tolerance` of a boundary face triangle of the other body (its
  /// projection inside the triangle, the triangle facing the node) bonds to
  /// its closest such triangle. Each side gets half the node's tributary
  /// area (a third of a triangle, a quarter of a quadrilateral, over the
  /// faces whose nodes are all bonded across the same interface), so the
  /// pair of passes carries the interface traction once. x0 holds 3
  /// coordinates per node. Returns, per interface, the number of bonds.
  std::vector<std::int64_t> build(const mesh::BoundaryFaces& boundary,
                                  std::span<const std::int32_t> node_body,
                                  std::span<const double> x0, std::vector<InterfaceSpec> specs);

  bool empty() const { return node_.empty(); }
  /// Per interface: bonds that start failed (on its initial crack).
  const std::vector<std::int64_t>& initially_cracked() const { return initially_cracked_; }

  /// f -= bond forces at u; returns the stored energy; adds the energy
  /// dissipated by damage growth in this step to `dissipated`.
  double add_forces(std::span<const double> x0, std::span<const double> u, std::span<double> f,
                    double& dissipated);

  /// Nodes that still hold an intact (not failed) bond: contact leaves them
  /// to the bond.
  std::span<const std::uint8_t> bonded_nodes() const { return bonded_; }

  /// Carry the bonds over a node separation (mesh::separate_faces_3d): the
  /// mesh's boundary faces after it, reference positions x0 (3 per node),
  /// the copies made (new_nodes, after num_old_nodes). A bonded triangle
  /// whose nodes were separated moves to the boundary triangle of the same
  /// origin. A bonded node with copies shares its bond with them: each gets
  /// the bond (same point, state and history) with the part of its area
  /// that the faces it keeps on the interface side carry, so that the total
  /// is unchanged.
  void remap(const mesh::BoundaryFaces& boundary, std::span<const double> x0,
             std::int32_t num_old_nodes, std::span<const mesh::NodeRecipe> new_nodes);

  /// The mesh nodes were renumbered (new_node[old]).
  void renumber_nodes(std::span<const std::int32_t> new_node);

  /// Largest squared frequency a bond spring adds to a node (4 K A / m, as
  /// in 2D).
  double max_omega_squared(std::span<const double> node_mass) const;

  const BondStats& stats() const { return stats_; }
  /// Per interface: the energy its bonds' damage has dissipated so far, N mm.
  std::span<const double> dissipated() const { return dissipated_; }
  /// Per interface: its name (InterfaceSpec::name).
  const std::string& name(std::size_t interface) const { return specs_[interface].name; }
  std::size_t num_interfaces() const { return specs_.size(); }
  /// Per bond, for output: the bonded node, its interface, and the damage,
  /// normal opening, magnitude of the tangential opening (mm) and mode
  /// mixity of the last update.
  std::span<const std::int32_t> bond_nodes() const { return node_; }
  std::span<const std::int32_t> bond_interface() const { return spec_; }
  /// Per bond: its area (mm^2, half the node's tributary area) and the three
  /// nodes of its triangle.
  std::span<const double> bond_area() const { return area_; }
  std::span<const std::int32_t> bond_triangles() const { return tri_; }
  std::span<const double> damage() const { return damage_out_; }
  std::span<const double> normal_opening() const { return dn_out_; }
  std::span<const double> shear_opening() const { return dt_out_; }
  std::span<const double> mixity() const { return mix_out_; }
  std::size_t memory_bytes() const;

private:
  std::vector<InterfaceSpec> specs_;
  // Bonds (flat arrays)
  std::vector<std::int32_t> node_, spec_;
  std::vector<std::int32_t> tri_;  ///< 3 nodes of the bonded triangle per bond
  std::vector<double> w_;          ///< barycentric weights of its nodes 1 and 2, per bond
  std::vector<double> area_, gn0_; ///< area, initial normal gap
  std::vector<CohesiveState> state_;
  std::vector<std::uint8_t> bonded_;     ///< per mesh node
  std::vector<std::int32_t> bond_count_; ///< intact bonds per mesh node
  std::vector<double> damage_out_, dn_out_, dt_out_, mix_out_;
  BondStats stats_;
  std::vector<double> dissipated_; ///< per interface, cumulative
  std::vector<std::int64_t> initially_cracked_;
};

} // namespace fdem::contact
