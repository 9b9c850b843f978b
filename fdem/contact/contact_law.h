#pragma once
/// The contact law of a pair of bodies, as the model file gives it (2D and
/// 3D contact take it alike).

namespace fdem::contact
{

/// The contact law of one pair of bodies (eq 15): tractions alpha * gap.
struct ContactLaw
{
  double normal_penalty = 0;     ///< alpha_n, N/mm^3 (traction per unit gap)
  double tangential_penalty = 0; ///< alpha_t, N/mm^3
  double friction = 0;           ///< Coulomb coefficient mu
};

} // namespace fdem::contact
