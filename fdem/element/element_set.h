#pragma once
/// The interface the solver drives a set of elements through: one virtual
/// call per operation on the whole set, never per element. Implementations
/// keep their elements in flat arrays and run data-oriented kernels
/// (element/tri3_plane_stress.h in 2D, element/solid3d.h in 3D).

#include "element/material_state.h"
#include "element/section.h"
#include "mesh/mesh.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace fdem::element
{

/// Result of the stable time step search.
struct StableStep
{
  double dt = 0;           ///< smallest 2 / omega_max over the elements
  std::int32_t cell = -1;  ///< element that sets it
  double wave_speed = 0;   ///< largest plane wave speed of that element's section
  double length = 0;       ///< dt * wave_speed: the element's effective length
  double min_altitude = 0; ///< smallest altitude (2D) or height (3D) of that element
};

/// The mesh a set is built on: the solver's arrays. In 2D the cells are
/// 3-node triangles, 3 per cell, and offsets and types are empty; in 3D cell
/// c has type types[c] and nodes cells[offsets[c] .. offsets[c + 1]).
struct CellMesh
{
  int dim = 2;
  std::span<const double> x; ///< reference coordinates, dim per node
  std::span<const std::int32_t> cells;
  std::span<const std::int32_t> offsets;
  std::span<const mesh::CellType> types;
  std::span<const std::int32_t> section_of_cell;
};

/// The solver drives its elements through this interface only (the
/// concrete sets have more, for tests, output and benchmarks). It has two
/// parts: the step (forces, mass, stable step), called every step, and the
/// failure and topology part (cell_failure, set_cracked,
/// inherit_failure_state), called when cracks form or the mesh changes.
class ElementSet
{
public:
  virtual ~ElementSet() = default;

  /// The set for a mesh of dimension dim: element::Tri3PlaneStress (2D) or
  /// element::Solid3D (3D, any mix of tetrahedra, wedges and hexahedra).
  static std::unique_ptr<ElementSet> make(int dim);

  /// (Re)build on a mesh: precompute the element geometry, the section
  /// tables and the failure data. `source` names the mesh in messages.
  /// Throws InputError for an element of non-positive volume (naming it).
  virtual void build(const CellMesh& mesh, std::span<const Section> sections,
                     const std::string& source, bool finite) = 0;

  /// Spatial dimension of the set: 2 or 3 dofs per node.
  virtual int dim() const = 0;
  /// Number of elements (cells of the mesh, in mesh order).
  virtual std::int32_t size() const = 0;

  /// The material history of the set, fresh (material/law.h): what
  /// add_internal_forces advances. Empty without a failure law.
  virtual MaterialState initial_state() const = 0;

  /// f += f_int(u), advancing the material state (from initial_state();
  /// without a failure law it may be empty). Must be called by every thread
  /// of an enclosing OpenMP parallel region (or outside any, then
  /// serially). With `energy`, each thread adds its share of the strain
  /// energy to energy_slot[omp_get_thread_num()]; the energy dissipated by
  /// a failure law goes to dissipation_slot[thread]. An integration point that
  /// fails within this call loses its stress between two steps, faster than
  /// the softening law can follow, so the elastic energy it holds at the
  /// trial state (the strain of u about its old plastic strain) leaves the
  /// strain energy at once: where that is more than the law's dissipation
  /// of the point in this call, the excess goes to release_slot[thread] (if
  /// given), to be booked as dissipated in its own account.
  virtual void add_internal_forces(MaterialState& state, std::span<const double> u,
                                   std::span<double> f, bool energy, std::span<double> energy_slot,
                                   std::span<double> dissipation_slot,
                                   std::span<double> release_slot) const = 0;
  /// Lumped mass: each node gets its share of every element around it.
  virtual void add_lumped_mass(std::span<double> node_mass) const = 0;
  /// Exact element bound of the lumped-mass central-difference limit.
  virtual StableStep stable_time_step(std::span<const double> x) const = 0;
  /// Strain energy at u with the material state (serial; for tests and
  /// output): the energy of add_internal_forces outside a parallel region
  /// (its omp for runs serially on thread 0), on a copy of the state, which
  /// must not advance.
  double strain_energy(const MaterialState& state, std::span<const double> u) const
  {
    std::vector<double> f(u.size(), 0.0);
    double e = 0;
    MaterialState copy = state;
    add_internal_forces(copy, u, f, true, std::span<double>(&e, 1), {}, {});
    return e;
  }
  /// Smallest det F over the elements, and where (cell may be null).
  virtual double min_jacobian(std::span<const double> u, std::int32_t* cell = nullptr) const = 0;
  virtual std::size_t memory_bytes() const = 0;
  /// Volume (2D: area times thickness) of cell c.
  virtual double volume(std::int32_t c) const = 0;
  /// Strain and Cauchy stress per cell, Voigt order (2D: xx, yy, xy; 3D:
  /// xx, yy, zz, xy, yz, xz), tensor components, with the material state.
  virtual void strain_stress(const MaterialState& state, std::span<const double> u,
                             std::span<double> strain, std::span<double> stress) const = 0;

  /// True when some section has a failure law (material/law.h).
  virtual bool has_failure() const = 0;
  /// The name of that law, null without one.
  virtual const char* law_name() const = 0;
  /// Per cell: the softening fraction (0 intact ... 1 failed), failed (0;
  /// 1 no stress; 2 cracked, see set_cracked) and the mode of first onset
  /// (material::FailureMode).
  virtual void cell_failure(const MaterialState& state, std::span<double> softening,
                            std::span<double> failed, std::span<double> mode) const = 0;
  /// The crack through failed cell c has opened: the cell becomes elastic
  /// again, stress-free at this instant (u: the displacement now).
  virtual void set_cracked(MaterialState& state, std::int32_t c,
                           std::span<const double> u) const = 0;
  /// After a rebuild on a changed mesh: cell c of state (this set's
  /// initial_state()) takes the material state of cell parent[c] of old
  /// (the state of the set as it was before the rebuild; -1: fresh), with
  /// the law's history made right for its own band width.
  virtual void inherit_failure_state(MaterialState& state, const MaterialState& old,
                                     std::span<const std::int32_t> parent) const = 0;
};

} // namespace fdem::element
