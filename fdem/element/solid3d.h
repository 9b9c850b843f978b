#pragma once
/// The set of 3D solid elements of a model: linear tetrahedra, wedges
/// (pentahedra) and hexahedra, mixed in one mesh, with precomputed geometry
/// in flat arrays and one data-oriented kernel per cell type.
///
/// Integration (docs/design.md, "3D elements"):
/// - tetrahedron4: one point (exact: constant strain);
/// - wedge6: two points, at the triangle's centroid and zeta = +-1/sqrt(3)
///   through the thickness (the rule of Abaqus' C3D6). The through-thickness
///   variation of the in-plane strains (ply bending) is integrated exactly
///   for a right prism; the transverse shear is sampled at the centroid, so
///   a wedge does not lock in bending. Its one zero-energy mode (a relative
///   twist of its two triangles about their centroid axis) cannot propagate
///   between elements that share an edge: a mesh has only the six rigid
///   body modes (tested by counting the zero eigenvalues of an assembled
///   stiffness);
/// - hexahedron8: 2x2x2 Gauss (full integration; stiff in bending with one
///   element through the thickness: meant for the FE remainder).
/// No hourglass control is needed by any of them.
///
/// Kinematics as in 2D: "finite" is total Lagrangian (St. Venant-Kirchhoff,
/// S = C E with E the Green-Lagrange strain, forces from P = F S), exact for
/// large rotations; "small" is linear elasticity. The stiffness of every
/// section is orthotropic with the ply angle about the z axis (the laminate
/// normal): its Voigt form has no coupling between [xx, yy, zz, xy] and
/// [yz, xz], which the kernel uses.

#include "element/block_schedule.h"
#include "element/element_set.h"
#include "element/material_state.h"
#include "element/section.h"
#include "material/law.h"
#include "mesh/mesh.h"

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace fdem::element
{

class SolidLaw;

class Solid3D final : public ElementSet
{
public:
  static constexpr std::int32_t default_block_size = 256;

  /// Precompute shape-function gradients and weights at the integration
  /// points. Cell c has type types[c] and nodes cells[offsets[c] ..
  /// offsets[c + 1]). Throws InputError for an element with a
  /// non-positive Jacobian at an integration point (naming the cell, its
  /// centroid and the Jacobian), a cell type that is not 3D, or a section
  /// stiffness not of the orthotropic-about-z form. `affine_wedges` false
  /// keeps every wedge in the general storage and kernel (for tests and
  /// benchmarks of the affine one).
  void build(std::span<const double> x, std::span<const std::int32_t> cells,
             std::span<const std::int32_t> offsets, std::span<const mesh::CellType> types,
             std::span<const std::int32_t> section_of_cell, std::span<const Section> sections,
             const std::string& source, bool finite = true,
             std::int32_t block_size = default_block_size, bool affine_wedges = true);
  /// The same through the ElementSet interface (mesh.dim == 3). It keeps
  /// the point layout of the build before (first_points()) for
  /// inherit_failure_state.
  void build(const CellMesh& mesh, std::span<const Section> sections, const std::string& source,
             bool finite) override;
  bool finite() const { return finite_; }

  int dim() const override { return 3; }
  std::int32_t size() const override { return num_cells_; }
  std::int32_t num_nodes() const { return num_nodes_; }
  const std::vector<Section>& sections() const { return sections_; }
  /// Volume of cell c (sum of the integration weights).
  double volume(std::int32_t c) const override { return volume_[c]; }

  /// The material state per integration point (see below): point q of
  /// element e of group g is gp_offset(g) + e * ngp + q; the inelastic
  /// strain has 6 components (engineering shear, ply axes).
  MaterialState initial_state() const override;
  void add_internal_forces(MaterialState& state, std::span<const double> u, std::span<double> f,
                           bool energy, std::span<double> energy_slot,
                           std::span<double> dissipation_slot = {},
                           std::span<double> release_slot = {}) const override;
  /// Row-sum lumping with the element's own rule: node a gets
  /// rho sum_q w_q N_a(xi_q) (rho V / n for undistorted elements).
  void add_lumped_mass(std::span<double> node_mass) const override;
  /// dt_e = 2 / sqrt(lambda_max(M_e^-1 K_e)) per element, the eigenvalue of
  /// the element's small-strain stiffness and lumped mass computed exactly
  /// (a symmetric 12, 18 or 24 square eigenproblem): the global limit is at
  /// least the smallest of these.
  StableStep stable_time_step(std::span<const double> x) const override;
  double min_jacobian(std::span<const double> u, std::int32_t* cell = nullptr) const override;
  /// Green-Lagrange (finite) or small strain, tensor components xx, yy, zz,
  /// xy, yz, xz, and the Cauchy stress in the same order, per cell (the
  /// weighted mean over its integration points).
  void strain_stress(std::span<const double> u, std::span<double> strain,
                     std::span<double> stress) const;
  /// The same with the material state (a set with a failure law): a point
  /// that has yielded carries Cm (T E - eps_i) in material axes (eps_i its
  /// inelastic strain: Hoffman's plastic strain, Hashin's eps - C0^-1
  /// sigma at its last update), rotated back; a failed point (failed = 1)
  /// none; points that never yielded, and sets without a law, the elastic
  /// stress as above.
  void strain_stress(const MaterialState& st, std::span<const double> u, std::span<double> strain,
                     std::span<double> stress) const override;
  /// Element stiffness (small strain) of cell c, (3n)^2 row-major with dofs
  /// node-major (x, y, z of node 0, then node 1, ...), and its nodes.
  void element_stiffness(std::int32_t c, std::vector<double>& k,
                         std::vector<std::int32_t>& nodes) const;
  std::size_t memory_bytes() const override;

  /// True when some section has a failure model (material/law.h).
  bool has_failure() const override { return has_failure_; }
  /// The name of the failure law, null without one.
  const char* law_name() const override;
  /// Per cell: 0 intact, else the fraction of its points that yielded
  /// (softening) ... 1 when every point has failed; failed: 1 when every
  /// point has failed (no stress), 2 when the cell is cracked (set_cracked);
  /// and the mode of its first onset.
  void cell_failure(const MaterialState& st, std::span<double> softening, std::span<double> failed,
                    std::span<double> mode) const override;
  /// The crack through failed cell c is open (its faces separated): its
  /// points become elastic again about the inelastic strain they have now
  /// (frozen: the cell is stress-free at this instant), failed = 2.
  void set_cracked(MaterialState& st, std::int32_t c) const;
  void set_cracked(MaterialState& st, std::int32_t c, std::span<const double>) const override
  {
    set_cracked(st, c);
  }
  /// Carry the material state over a rebuild that kept every cell (node
  /// separation: the same cells, types and order): st = old.
  void inherit_failure_state(MaterialState& st, const MaterialState& old) const;
  /// Per cell: the index of its first integration point in the material
  /// state (its points follow).
  std::vector<std::int64_t> first_points() const;
  /// Carry the material state over a rebuild that cut cells (split
  /// wedges): cell c of st (this set's initial_state()) takes the state of
  /// the points of its parent[c] in old (old_first: first_points() before
  /// the rebuild; the same cell type, so the same number of points), with
  /// the law's history made right for its own band width.
  void inherit_failure_state(MaterialState& st, const MaterialState& old,
                             std::span<const std::int64_t> old_first,
                             std::span<const std::int32_t> parent) const;
  /// The ElementSet form: with an identity parent over the same cells (node
  /// separation) a copy, else the form above with the point layout of the
  /// previous build(CellMesh).
  void inherit_failure_state(MaterialState& st, const MaterialState& old,
                             std::span<const std::int32_t> parent) const override;
  /// Band width l_c of cell c for a mode (see docs/design.md), mm.
  double band_width(std::int32_t c, material::FailureMode mode) const
  {
    return lc_[2 * static_cast<std::size_t>(c) + (mode == material::FailureMode::fibre ? 0 : 1)];
  }

  /// One cell type's elements: their cells, connectivity, geometry.
  struct Group
  {
    mesh::CellType type = mesh::CellType::wedge6;
    int npc = 0, ngp = 0;
    /// Affine wedges (top triangle = bottom translated): geom holds grad xi,
    /// grad eta, grad zeta and the point weight, 10 doubles per element.
    bool affine = false;
    /// Affine and aligned with z (plies in z = const planes, extruded along
    /// z): the kernel skips the known zeros.
    bool zaligned = false;
    std::vector<std::int32_t> cell;    ///< global cell of each element
    std::vector<std::int32_t> conn;    ///< npc per element
    std::vector<std::int32_t> section; ///< per element
    /// Per element and integration point: dN/dx (npc), dN/dy (npc), dN/dz
    /// (npc), then the weight w detJ: 3 npc + 1 doubles (affine: see above).
    std::vector<double> geom;
    BlockSchedule schedule;
    std::int64_t gp_offset = 0; ///< its first point in the material state
  };
  const std::vector<Group>& groups() const { return groups_; }

private:
  void build_failure(std::span<const double> x, const std::string& source);
  void strain_stress(const MaterialState* st, std::span<const double> u, std::span<double> strain,
                     std::span<double> stress) const;
  /// Integration points of all groups.
  std::size_t state_points() const;

  bool has_failure_ = false;
  /// first_points() of the build before the last build(CellMesh) (with a
  /// failure law), for inherit_failure_state after a topology change.
  std::vector<std::int64_t> prev_first_;
  std::vector<material::PlyAxes3D> axes_; ///< per section
  std::shared_ptr<const SolidLaw> law_;   ///< the sections' failure law
  std::vector<double> lc_;                ///< per cell, fibre and matrix
  /// Per cell: its element stable step, NaN until computed (kept over
  /// rebuilds that leave the element's geometry unchanged).
  mutable std::vector<double> element_dt_;
  std::int32_t num_cells_ = 0, num_nodes_ = 0;
  bool finite_ = true;
  std::vector<Section> sections_;
  /// 13 per section: the [xx, yy, zz, xy] block (upper triangle, 10) and the
  /// [yz, xz] block (3).
  std::vector<double> ctab_;
  std::vector<Group> groups_;
  std::vector<double> volume_; ///< per cell
};

} // namespace fdem::element
