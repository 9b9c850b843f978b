#pragma once
/// Bonded interfaces between discrete bodies (paper sections 2, 5, 7), in 2D
/// and 3D: every boundary node of one body near a boundary facet of the
/// other (a segment in 2D, a face triangle in 3D) is bonded at t = 0 to the
/// facet's material point below it, by proximity (no interface elements, no
/// matching nodes). The cohesive law of cohesive_law.h (Chang-Springer
/// onset, linear softening with the mixed-mode fracture energy) acts on the
/// normal opening and on the tangential opening (signed in 2D, the magnitude
/// of the in-plane vector in 3D); no rebonding; transition interfaces never
/// fail. The forces conserve linear and angular momentum exactly.
///
/// Design: one class for both dimensions, the dimension as data (dim(), set
/// by build() from the mesh::Surface). The per-bond work (the force loop,
/// the search, the remap) is a template on D in bonded_interface.cpp,
/// instantiated for 2 and 3 and chosen once per call: no run-time dimension
/// branch and no virtual call inside a loop. What differs by dimension lives
/// in one traits struct per D (contact/bond_geometry.h, private): the facet
/// a node bonds to (segment with its coordinate xi; triangle with
/// barycentric weights, quadrilateral faces cut along their shorter
/// diagonal), the node normals, the projection, the opening and the moment
/// couple that balances the pair, each face's tributary share, and the
/// remap over a topology change. Everything else is written once here: the
/// proximity search on a hashed grid, the onset and softening, mixed mode,
/// transition interfaces, initial cracks, per-interface dissipation, stats,
/// per-bond outputs, the bonded nodes that contact leaves alone, omega^2 for
/// the stable step, renumbering and memory.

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

/// The bonds of a BondedInterfaces, one entry per bond in flat arrays (the
/// dimension-specific rules of bond_geometry.h work on it).
struct BondTable
{
  std::vector<std::int32_t> node;  ///< the bonded node
  std::vector<std::int32_t> spec;  ///< its interface
  std::vector<std::int32_t> facet; ///< D nodes per bond: the segment or triangle it bonds to
  /// D - 1 per bond: the weights of the facet's nodes 1 .. D - 1 at the
  /// bonded point (2D: xi along the segment; 3D: barycentric), node 0 has
  /// the rest
  std::vector<double> w;
  std::vector<double> area; ///< its share of the interface area, mm^2
  std::vector<double> gn0;  ///< the normal gap at t = 0, mm
  std::vector<CohesiveState> state;

  std::size_t size() const { return node.size(); }
  void clear();
  /// Append bond i again, for node n with area a (same facet, state and
  /// history); d is the dimension.
  void append_copy(int d, std::size_t i, std::int32_t n, double a);
  std::size_t memory_bytes() const;
};

class BondedInterfaces
{
public:
  /// Find the bonds on the surface of the mesh at t = 0 (its dimension
  /// becomes dim()): every boundary node of either body of an interface
  /// within `tolerance` of a boundary facet of the other body (its
  /// projection on the facet, the facet facing the node: outward normals
  /// within 60 degrees of opposite) bonds to its closest such facet. Each
  /// side gets half the node's tributary area over the faces whose nodes
  /// are all bonded across the same interface (half a segment times its
  /// thickness in 2D; a third of a triangle, a quarter of a quadrilateral in
  /// 3D), so the pair of passes carries the interface traction once. x0
  /// holds dim() coordinates per node. Returns, per interface, the number
  /// of bonds found.
  std::vector<std::int64_t> build(const mesh::Surface& surface,
                                  std::span<const std::int32_t> node_body,
                                  std::span<const double> x0, std::vector<InterfaceSpec> specs);

  int dim() const { return dim_; }
  bool empty() const { return bonds_.node.empty(); }
  /// Per interface: bonds that start failed (on its initial crack).
  const std::vector<std::int64_t>& initially_cracked() const { return initially_cracked_; }

  /// f -= bond forces at u; returns the stored energy; adds the energy
  /// dissipated by damage growth in this step to `dissipated`.
  double add_forces(std::span<const double> x0, std::span<const double> u, std::span<double> f,
                    double& dissipated);

  /// Nodes that still hold an intact (not failed) bond: contact leaves them
  /// to the bond.
  std::span<const std::uint8_t> bonded_nodes() const { return bonded_; }

  /// After a topology change (mesh/crack_former.h, crack_former_3d.h): the
  /// surface of the new mesh, reference positions x0, the nodes made
  /// (new_nodes, after num_old_nodes); per-node arrays grow for them. 2D: a
  /// bond whose segment was cut, or whose segment end was separated, moves
  /// to the boundary segment of the new mesh that holds its bond point (new
  /// xi); the bonded node keeps its bond when it is separated (its copies
  /// are free). 3D: a bonded triangle whose nodes were separated moves to
  /// the boundary triangle of the same origin (a cut one to the descendant
  /// that holds its bonded point); a bonded node with copies shares its bond
  /// with them, each with the part of its area that the faces it keeps on
  /// the interface side carry, so that the total is unchanged.
  void remap(const mesh::Surface& surface, std::span<const double> x0, std::int32_t num_old_nodes,
             std::span<const mesh::NodeRecipe> new_nodes);

  /// The mesh nodes were renumbered (new_node[old]).
  void renumber_nodes(std::span<const std::int32_t> new_node);

  /// Largest squared frequency a bond spring adds to a node (4 K A / m).
  double max_omega_squared(std::span<const double> node_mass) const;

  const BondStats& stats() const { return stats_; }
  /// Per interface: the energy its bonds' damage has dissipated so far, N mm.
  std::span<const double> dissipated() const { return dissipated_; }
  /// Per interface: its name (InterfaceSpec::name).
  const std::string& name(std::size_t interface) const { return specs_[interface].name; }
  std::size_t num_interfaces() const { return specs_.size(); }
  /// Per bond, for output: the bonded node, its interface, and the damage,
  /// normal and tangential opening (mm; 2D signed, 3D the magnitude) and
  /// mode mixity of the last update.
  std::span<const std::int32_t> bond_nodes() const { return bonds_.node; }
  std::span<const std::int32_t> bond_interface() const { return bonds_.spec; }
  /// Per bond: the dim() nodes of the facet it bonds to (segment, triangle).
  std::span<const std::int32_t> bond_facets() const { return bonds_.facet; }
  /// Per bond: its share of the interface area (half the node's tributary
  /// area), mm^2.
  std::span<const double> bond_area() const { return bonds_.area; }
  std::span<const double> damage() const { return damage_out_; }
  std::span<const double> normal_opening() const { return dn_out_; }
  std::span<const double> shear_opening() const { return dt_out_; }
  std::span<const double> mixity() const { return mix_out_; }
  std::size_t memory_bytes() const;

private:
  template <int D>
  std::vector<std::int64_t> build_d(const mesh::Surface& surface,
                                    std::span<const std::int32_t> node_body,
                                    std::span<const double> x0);
  template <int D>
  double add_forces_d(std::span<const double> x0, std::span<const double> u, std::span<double> f,
                      double& dissipated);
  template <int D>
  void remap_d(const mesh::Surface& surface, std::span<const double> x0, std::int32_t num_old_nodes,
               std::span<const mesh::NodeRecipe> new_nodes);
  /// bond_count_ and bonded_ from the bonds' states.
  void count_bonded();

  int dim_ = 2;
  std::vector<InterfaceSpec> specs_;
  BondTable bonds_;
  std::vector<std::uint8_t> bonded_;     ///< per mesh node
  std::vector<std::int32_t> bond_count_; ///< intact bonds per mesh node
  std::vector<double> damage_out_, dn_out_, dt_out_, mix_out_;
  BondStats stats_;
  std::vector<double> dissipated_; ///< per interface, cumulative
  std::vector<std::int64_t> initially_cracked_;
};

} // namespace fdem::contact
