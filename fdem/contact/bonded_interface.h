#pragma once
/// Bonded interfaces between discrete bodies (paper sections 2, 5, 7): node
/// to segment bonds found at t = 0 by proximity (no interface elements, no
/// matching nodes), the cohesive law of cohesive_law.h on the bond opening,
/// no rebonding. Transition interfaces are bonds that never fail.

#include "contact/cohesive_law.h"
#include "contact/interface_spec.h"
#include "mesh/bodies.h"
#include "mesh/crack_former.h"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace fdem::contact
{

struct BondStats
{
  std::int64_t bonds = 0, intact = 0, softening = 0, failed = 0;
};

class BondedInterfaces2D
{
public:
  /// Find the bonds: every boundary node of either body within `tolerance`
  /// of a boundary segment of the other body (projection on the segment)
  /// bonds to its closest such segment; each side gets half the node's
  /// tributary area, so the pair of passes carries the interface traction
  /// once. Returns, per interface, the number of bonds found.
  std::vector<std::int64_t> build(const mesh::Boundary& boundary,
                                  std::span<const std::int32_t> node_body,
                                  std::span<const double> segment_thickness,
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

  /// After a topology change (mesh/crack_former.h): a bond whose segment
  /// was cut, or whose segment end was separated, moves to the boundary
  /// segment of the new mesh that holds its bond point (new xi); per-node
  /// arrays grow for the new nodes (which hold no bond). The bonded node
  /// itself keeps its bond when it is separated (its copies are free).
  void remap(const mesh::Boundary& boundary, std::span<const double> x0, std::int32_t num_old_nodes,
             std::span<const mesh::NodeRecipe> new_nodes);

  /// The mesh nodes were renumbered (new_node[old]).
  void renumber_nodes(std::span<const std::int32_t> new_node);

  /// Largest squared frequency a bond spring adds to a node (2 K A / m).
  double max_omega_squared(std::span<const double> node_mass) const;

  const BondStats& stats() const { return stats_; }
  /// Per interface: the energy its bonds' damage has dissipated so far, N mm.
  std::span<const double> dissipated() const { return dissipated_; }
  /// Per interface: its name (InterfaceSpec::name).
  const std::string& name(std::size_t interface) const { return specs_[interface].name; }
  std::size_t num_interfaces() const { return specs_.size(); }
  /// Per bond, for output: the bonded node, its interface, and the damage,
  /// normal and shear opening (mm) and mode mixity of the last update.
  std::span<const std::int32_t> bond_nodes() const { return node_; }
  std::span<const std::int32_t> bond_interface() const { return spec_; }
  /// Per bond: its share of the interface area (thickness x length), mm^2.
  std::span<const double> bond_area() const { return area_; }
  std::span<const double> damage() const { return damage_out_; }
  std::span<const double> normal_opening() const { return dn_out_; }
  std::span<const double> shear_opening() const { return dt_out_; }
  std::span<const double> mixity() const { return mix_out_; }
  std::size_t memory_bytes() const;

private:
  std::vector<InterfaceSpec> specs_;
  // Bonds (flat arrays)
  std::vector<std::int32_t> node_, seg_a_, seg_b_, spec_;
  std::vector<double> xi_, area_, gn0_; ///< projection, area, initial normal gap
  std::vector<CohesiveState> state_;
  std::vector<std::uint8_t> bonded_;     ///< per mesh node
  std::vector<std::int32_t> bond_count_; ///< intact bonds per mesh node
  std::vector<double> damage_out_, dn_out_, dt_out_, mix_out_;
  BondStats stats_;
  std::vector<double> dissipated_; ///< per interface, cumulative
  std::vector<std::int64_t> initially_cracked_;
};

} // namespace fdem::contact
