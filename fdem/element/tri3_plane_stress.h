#pragma once
/// The set of 3-node plane-stress triangles of a model: precomputed
/// geometry in flat arrays and the data-oriented internal force kernel.
///
/// Kinematics, chosen per model: "finite" (the default) is total Lagrangian
/// (St. Venant-Kirchhoff): Green-Lagrange strain E from F = I + du/dX,
/// S = Q E, nodal forces V P grad N with P = F S. Small strains with large
/// rotations are then exact: a rigid rotation gives no stress, and internal
/// forces conserve angular momentum (P F^T is symmetric). "small" is linear
/// elasticity (about 1.5x faster): exact only for small displacements and
/// rotations.

#include "element/block_schedule.h"
#include "element/element_set.h"
#include "element/material_state.h"
#include "element/section.h"
#include "material/elastic_material.h"
#include "material/law.h"
#include "mesh/crack_former.h"

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace fdem::element
{

class PlaneStressLaw;

class Tri3PlaneStress final : public ElementSet
{
public:
  /// Block size of the threading schedule (elements per block).
  static constexpr std::int32_t default_block_size = 256;

  /// Precompute shape-function gradients and volumes. `source` names the
  /// mesh in messages. Throws InputError for an element of non-positive
  /// area (naming the cell, its centroid and its signed area).
  void build(std::span<const double> x, std::span<const std::int32_t> conn,
             std::span<const std::int32_t> section_of_cell, std::span<const Section> sections,
             const std::string& source, bool finite = true,
             std::int32_t block_size = default_block_size);
  /// The same through the ElementSet interface (mesh.dim == 2).
  void build(const CellMesh& mesh, std::span<const Section> sections, const std::string& source,
             bool finite) override;
  bool finite() const { return finite_; }

  int dim() const override { return 2; }
  std::int32_t size() const override { return static_cast<std::int32_t>(section_.size()); }
  std::int32_t num_nodes() const { return num_nodes_; }
  std::span<const std::int32_t> connectivity() const { return conn_; }
  std::span<const std::int32_t> section_of_cell() const { return section_; }
  const std::vector<Section>& sections() const { return sections_; }
  const BlockSchedule& schedule() const { return schedule_; }
  double volume(std::int32_t e) const override { return geom_[5 * e + 4]; }

  /// One point per element: material::FailureMode, the inelastic strain
  /// [11, 22, 12] in ply axes and the law's history (material/law.h).
  MaterialState initial_state() const override;

  /// f += f_int(u) (nonlinear in u, see above). Must be called by every thread of an enclosing
  /// OpenMP parallel region (or outside any, then serially). With `energy`, each thread adds its
  /// share of the strain energy 1/2 u.K.u to energy_slot[omp_get_thread_num()].
  /// With a failure law the stress update advances the material state (call it once per step)
  /// and each thread adds the energy it dissipates to dissipation_slot[thread].
  void add_internal_forces(MaterialState& state, std::span<const double> u, std::span<double> f,
                           bool energy, std::span<double> energy_slot,
                           std::span<double> dissipation_slot = {},
                           std::span<double> release_slot = {}) const override;

  /// True when some section has a failure model.
  bool has_failure() const override { return has_failure_; }
  /// The name of the failure law (material/law.h), null without one.
  const char* law_name() const override;
  /// Band width l_c of element e for a mode (see SectionFailure), mm.
  double band_width(std::int32_t e,
                    material::FailureMode mode = material::FailureMode::matrix) const
  {
    return lc_[2 * e + (mode == material::FailureMode::fibre ? 0 : 1)];
  }
  /// After a topology change: element e of st (this set's initial_state())
  /// takes the state of element parent[e] of old (-1: a fresh state), with
  /// the law's history made right for its own band width.
  void inherit_failure_state(MaterialState& st, const MaterialState& old,
                             std::span<const std::int32_t> parent) const override;
  /// Per cell, as Solid3D::cell_failure: the softening fraction (1 once
  /// failed), failed (0, 1, 2) and the mode.
  void cell_failure(const MaterialState& st, std::span<double> softening, std::span<double> failed,
                    std::span<double> mode) const override;

  /// A failed element whose crack has opened (mesh/crack_former.h) becomes
  /// elastic again, stress-free at that instant: about its inelastic strain
  /// (small strain) or about its configuration at that instant (finite
  /// strain, see MaterialState::crack_slot). The crack now carries the opening.
  void set_cracked(MaterialState& st, std::int32_t e, std::span<const double> u) const override;

  /// Smallest det F = det(I + du/dX) over the elements, and where (cell may
  /// be null): an element is inverted when it is <= 0.
  double min_jacobian(std::span<const double> u, std::int32_t* cell = nullptr) const override;
  /// Smallest and largest principal stretch of element e (finite F).
  void principal_stretches(std::int32_t e, std::span<const double> u, double& lmin,
                           double& lmax) const;

  /// Lumped mass: each node gets rho V / 3 of every element around it.
  void add_lumped_mass(std::span<double> node_mass) const override;

  /// Exact element bound of the lumped-mass central-difference limit:
  /// dt_e = 2 / sqrt(lambda_max(M_e^-1 K_e)); the global limit is at least
  /// the smallest of these (the element eigenvalue inequality).
  StableStep stable_time_step(std::span<const double> x) const override;

  /// Green-Lagrange strain (tensor components xx, yy, xy) and Cauchy
  /// stress (xx, yy, xy) per cell, with the material state (a failure law).
  /// (Without a failure law the state is not used.)
  void strain_stress(const MaterialState& st, std::span<const double> u, std::span<double> strain,
                     std::span<double> stress) const override;
  /// The same for a set without a failure law.
  void strain_stress(std::span<const double> u, std::span<double> strain,
                     std::span<double> stress) const;

  std::size_t memory_bytes() const override;

private:
  void build_failure(std::span<const double> x, const std::string& source);

  std::int32_t num_nodes_ = 0;
  std::vector<std::int32_t> conn_;    ///< 3 per element
  std::vector<double> geom_;          ///< 5 per element: dN0/dx, dN1/dx, dN0/dy, dN1/dy, V
  std::vector<std::int32_t> section_; ///< section per element
  std::vector<double> qtab_;          ///< 6 per section: Q11 Q12 Q16 Q22 Q26 Q66
  std::vector<Section> sections_;
  BlockSchedule schedule_;
  bool uniform_ = false; ///< every element has section 0 (kernel fast path)
  bool has_failure_ = false;
  std::vector<double> lc_;                    ///< band width per element and mode (fibre, matrix)
  std::vector<material::PlyAxes2D> axes_;     ///< per section
  std::shared_ptr<const PlaneStressLaw> law_; ///< the sections' failure law
  bool finite_ = true;                        ///< total Lagrangian kinematics (else small strain)
};

} // namespace fdem::element
