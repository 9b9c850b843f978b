#pragma once
/// The mixed-mode bilinear cohesive law of bonded ply interfaces (paper
/// section 5, eq 17, and section 7.1): a penalty K until the quadratic
/// (Chang-Springer) initiation criterion, then linear softening whose area
/// is the fracture energy G_c of the current mode mixity (Benzeggagh-Kenane,
/// or the linear power law), irreversible damage, no damage in compression.

#include <string>

namespace fdem::contact
{

enum class MixedMode
{
  benzeggagh_kenane, ///< Gc = GIc + (GIIc - GIc) (beta^2 / (1 + beta^2))^eta
  power_law          ///< GI / GIc + GII / GIIc = 1
};

struct CohesiveLaw
{
  double penalty = 0;         ///< K, N/mm^3 (traction per unit opening)
  double normal_strength = 0; ///< N, MPa (eq 17)
  double shear_strength = 0;  ///< T, MPa (eq 17)
  double GIc = 0, GIIc = 0;   ///< fracture energies, N/mm
  double eta = 1;             ///< B-K exponent
  MixedMode mixed_mode = MixedMode::benzeggagh_kenane;
};

/// History of one bond.
struct CohesiveState
{
  double max_opening = 0; ///< largest effective opening delta_m reached, mm
  double damage = 0;      ///< 0 intact ... 1 failed
  double dissipated = 0;  ///< energy dissipated per unit area so far, N/mm
};

struct CohesiveResponse
{
  double tn = 0, tt = 0; ///< normal and shear traction, MPa
  double stored = 0;     ///< elastic energy per unit area, N/mm
  double dissipated = 0; ///< dissipated in this update, per unit area, N/mm
  double mixity = 0;     ///< beta = shear / normal opening (inf in pure shear: 1e30)
  bool initiated = false;
  bool failed = false;
};

/// Onset and final effective openings for a mode mixity beta (>= 0).
struct MixedModeOpenings
{
  double onset = 0, final = 0, Gc = 0;
};
MixedModeOpenings mixed_mode_openings(const CohesiveLaw& law, double beta);

/// Update a bond for the openings dn (normal, > 0 opening) and dt (shear).
/// Damage only grows; the energy dissipated between the previous and the
/// new largest opening is that of the bilinear law, so opening a bond to
/// failure at fixed mixity dissipates exactly Gc (per unit area).
CohesiveResponse cohesive_update(const CohesiveLaw& law, CohesiveState& state, double dn,
                                 double dt);

/// Empty string if the law is usable, else the reason with the limit it
/// breaks (for input checks).
std::string cohesive_law_problem(const CohesiveLaw& law);

} // namespace fdem::contact
