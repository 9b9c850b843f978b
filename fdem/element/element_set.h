#pragma once
/// The interface the solver drives a set of elements through: one virtual
/// call per operation on the whole set, never per element. Implementations
/// keep their elements in flat arrays and run data-oriented kernels
/// (element/tri3_plane_stress.h in 2D, element/solid3d.h in 3D).

#include "element/material_state.h"

#include <cstddef>
#include <cstdint>
#include <span>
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

class ElementSet
{
public:
  virtual ~ElementSet() = default;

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
};

} // namespace fdem::element
