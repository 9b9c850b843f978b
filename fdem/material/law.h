#pragma once
/// What a material law of the element sets is (docs/design.md, "Material
/// laws"). A law is a type with one nested type per dimension, PlaneStress
/// (the 2D triangles) and Solid (the 3D solids), each a set of static
/// functions the element kernels call inline at every integration point:
///
///   struct SomeLaw
///   {
///     static constexpr const char* name = "some";   // [parts.failure] model
///     /// Reads the law's keys of a [parts.failure] table into sf (InputError
///     /// naming file:line, key and value, through io::TableReader).
///     static void read(const io::TableReader& f, element::SectionFailure& sf);
///     /// Empty, or why the law refuses sf (strengths, parameters).
///     static std::string problem(const element::SectionFailure& sf);
///     struct PlaneStress   // and Solid: the same with N = 6, PlyAxes3D
///     {
///       using Data = ...;                 // per section, precomputed
///       static constexpr int history = 2; // the law's own doubles per point
///       static Data make(const element::SectionFailure&, const PlyAxes2D&);
///       /// A point without onset (mode none): may its stress in global
///       /// axes (elastic) start the law? False skips the update.
///       static bool may_onset(const Data&, const double s_global[N]);
///       /// One step of a point: eps the total strain in material axes, p
///       /// its state (updated), sig the stress out (material axes).
///       static PointUpdate update(const Data&, const PlyAxes2D&,
///                                 const double lc[2], const double eps[N],
///                                 PointState p, double sig[N]);
///       /// 0 .. 1: how far the point is along its softening (output).
///       static double softening(const Data&, const double* history);
///       /// After a topology change: the history copied from the parent
///       /// point, made right for the child's band widths lc.
///       static void rebanded(const Data&, const double lc[2],
///                            std::uint8_t mode, double* history);
///     };
///   };
///
/// What every law shares is kept by the element set, not by the law: the
/// ply axes (rotation and stiffness in material axes), the band widths l_c
/// per mode (element/failure_band.h), and three per-point values of
/// element::MaterialState that crack formation reads: `failed` (1: the
/// softening is exhausted and the point carries no stress; 2: its crack is
/// open and it is elastic again about its inelastic strain), `mode` (the
/// FailureMode at onset) and the inelastic strain (what the point does not
/// carry elastically, eps - C^-1 sigma; the direction of a fibre crack is
/// read from it). The laws: HoffmanLaw (material/hoffman_law.h, plasticity
/// with fracture-energy softening, paper section 6) and HashinLaw
/// (material/hashin.h, Hashin's four modes with damage softening); a
/// section without a failure model is elastic (the kernels' fast paths).
/// They are registered by name in element/law_registry.cpp.

#include "material/elastic_material.h"

#include <cstdint>

namespace fdem::material
{

/// The failure mode of a point, chosen at its onset: it selects the
/// fracture energy (fibre or matrix) and the direction of its crack (a
/// matrix crack runs along the fibres, a fibre crack across the largest
/// in-plane inelastic strain).
enum class FailureMode : std::uint8_t
{
  none = 0,
  fibre = 1,
  matrix = 2
};

/// The outcome of one update of a material point.
struct PointUpdate
{
  bool inelastic = false; ///< the step yielded or damaged the point
  bool failed = false;    ///< the softening is exhausted: no stress from now on
  bool converged = true;  ///< false: no update (state untouched, sig the trial stress)
  double dissipation = 0; ///< energy dissipated in the step, per unit volume
  double energy = 0;      ///< elastic energy density at the end of the step
  /// With failed: the elastic energy density the point held at the step's
  /// trial state; what exceeds the dissipation left the strain energy at
  /// once (element::ElementSet::add_internal_forces, release_slot).
  double trial_energy = 0;
};

/// The state of one point as a law sees it (views into
/// element::MaterialState).
struct PointState
{
  double* strain;     ///< inelastic strain, N components in material axes (engineering shear)
  double* history;    ///< the law's own doubles
  std::uint8_t& mode; ///< FailureMode at onset (none before)
};

/// A section's ply axes in 2D: cos, sin of the fibre angle from x and the
/// plane-stress stiffness in material axes.
struct PlyAxes2D
{
  bool enabled = false; ///< the section has a failure law
  double c = 1, s = 0;
  Stiffness2D Qm{};
};

/// A section's ply axes in 3D: T takes an engineering strain [xx, yy, zz,
/// xy, yz, xz] to the ply axes (a rotation about z; a stress goes back by
/// T^T), Cm the stiffness in material axes.
struct PlyAxes3D
{
  bool enabled = false;
  double T[36] = {};
  Stiffness3D Cm{};
};

} // namespace fdem::material
