#pragma once
/// The orthotropic Hoffman criterion of paper eq (18) with fracture-energy
/// softening (eqs 19-21), and its plane-stress return mapping.
///
/// Criterion (normalised by the strengths, Voigt order [11, 22, 33, 12, 23,
/// 13] in the ply's material axes):
///   Phi(sigma, kappa) = 1/2 s^T P s + sbar(kappa) s^T p - sbar(kappa)^2
/// with P, p from the nine strengths (shared/reference/verification.md):
///   p = [1/Xt - 1/Xc, 1/Yt - 1/Yc, 1/Zt - 1/Zc, 0, 0, 0],
///   1/2 s^T P s = c12 (s1 - s2)^2 + c13 (s1 - s3)^2 + c23 (s2 - s3)^2
///                 + s12^2 / S12^2 + s23^2 / S23^2 + s13^2 / S13^2,
///   c12 = 1/2 (1/(Xt Xc) + 1/(Yt Yc) - 1/(Zt Zc)) and likewise.
/// At sbar = 1 this is eq (18) with the normalised yield strength 1. The
/// softening parameter kappa shrinks the surface homothetically towards
/// the origin, sbar(kappa) = max(0, 1 - kappa / kappa_u), so that every
/// strength softens in proportion and the surface vanishes when the
/// softening is exhausted. kappa is work-conjugate: sbar f_t dkappa =
/// sigma : deps_p, so the energy dissipated per unit volume up to
/// exhaustion is 1/2 f_t kappa_u = G_f / l_c whatever the stress state
/// (eq 19), and in uniaxial tension kappa is the plastic strain and the
/// softening modulus is E^p = f_t / kappa_u = f_t^2 l_c / (2 G_f) (eq 21).
///
/// Failure mode: the mode of an element is chosen when it first yields:
/// "fibre" when the fibre terms of the criterion (those in s1 alone:
/// s1^2 / (Xt Xc) + (1/Xt - 1/Xc) s1) make at least half of it, else
/// "matrix". The mode sets f_t (Xt or Yt) and G_f (fibre or matrix) and so
/// kappa_u = 2 G_f / (f_t l_c).

#include "material/elastic_material.h"

#include <array>
#include <cstdint>
#include <string>

namespace fdem::material
{

/// P (6x6, row-major) and p of the 3D criterion.
struct Hoffman3D
{
  std::array<double, 36> P{};
  std::array<double, 6> p{};
};

/// The strengths with defaults filled in: Zt, Zc = Yt, Yc (transversely
/// isotropic ply) and S13 = S12, S23 = S12 when not given (0).
Strengths complete_strengths(const Strengths& s);

/// Empty if the (completed) strengths define a convex Hoffman surface,
/// else the reason: a non-positive strength (naming it) or a quadratic
/// part that is not positive semi-definite (naming its smallest
/// eigenvalue).
std::string hoffman_problem(const Strengths& s);

Hoffman3D hoffman_3d(const Strengths& s);

/// Phi at sbar = 1 for a 3D stress (Voigt [11, 22, 33, 12, 23, 13]).
double hoffman_index_3d(const Hoffman3D& h, const std::array<double, 6>& s);

/// The plane-stress restriction (s33 = s23 = s13 = 0), stress [s11, s22,
/// s12] in material axes: 1/2 s^T P s with P = [[P11, P12, 0], [P12, P22,
/// 0], [0, 0, P66]].
struct HoffmanPlaneStress
{
  double P11 = 0, P12 = 0, P22 = 0, P66 = 0;
  double p1 = 0, p2 = 0;
};

HoffmanPlaneStress hoffman_plane_stress(const Strengths& s);

/// Phi(s, kappa) for sbar given (inline: the element kernel checks every
/// trial stress with it).
inline double hoffman_phi(const HoffmanPlaneStress& h, const double s[3], double sbar)
{
  const double q =
      h.P11 * s[0] * s[0] + 2 * h.P12 * s[0] * s[1] + h.P22 * s[1] * s[1] + h.P66 * s[2] * s[2];
  return 0.5 * q + sbar * (h.p1 * s[0] + h.p2 * s[1]) - sbar * sbar;
}

enum class FailureMode : std::uint8_t
{
  none = 0,
  fibre = 1,
  matrix = 2
};

/// Which mode the stress s (on or beyond the initial surface) loads.
FailureMode failure_mode(const HoffmanPlaneStress& h, const double s[3]);

/// Softening of one material point: sbar(kappa) = max(0, 1 - kappa /
/// kappa_u), and the tensile strength f_t of its mode.
struct Softening
{
  double ft = 0;
  double kappa_u = 0;
};

/// kappa_u for band width lc: 2 Gf / (ft lc).
inline Softening softening_for(double ft, double Gf, double lc)
{
  return {ft, 2 * Gf / (ft * lc)};
}

/// Largest band width without snap-back of the local law: the softening
/// modulus E^p = ft^2 lc / (2 Gf) must stay below E: lc < 2 E Gf / ft^2.
inline double max_band_width(double E, double Gf, double ft)
{
  return 2 * E * Gf / (ft * ft);
}

/// The same for a mode, over the directions it softens in: a stress path
/// to failure along a direction of strength X and modulus E dissipates
/// Gf / lc with the slope X^2 lc / (2 Gf), which must stay below E. Fibre:
/// E1 with max(Xt, Xc); matrix: E2 with max(Yt, Yc), and G12 with S12.
double max_band_width(const ElasticMaterial& m, const Strengths& s, FailureMode mode, double Gf);

/// State of one plane-stress material point, material axes.
struct PlasticState
{
  double eps_p[3] = {0, 0, 0}; ///< plastic strain [11, 22, 12 (engineering)]
  double kappa = 0;
};

struct ReturnResult
{
  bool plastic = false;   ///< the step yielded
  bool failed = false;    ///< the softening is exhausted (sbar = 0): the point carries no stress
  bool converged = true;  ///< false: the Newton iteration did not converge (state untouched)
  int iterations = 0;     ///< Newton iterations
  double dissipation = 0; ///< sigma : delta eps_p of the step, per unit volume
  double residual = 0;    ///< |Phi| at the end
};

struct ReturnSettings
{
  double tolerance = 1e-12; ///< on |Phi| (dimensionless) and on the strain residual / eps scale
  int max_iterations = 25;
};

/// Backward-Euler closest-point return for plane stress in material axes:
/// Q the plane-stress stiffness (material axes, engineering shear; an
/// orthotropic ply has no normal-shear coupling there, which the return
/// uses: a Q with coupling gives converged = false), eps the
/// total strain, st the state at the start of the step (updated on
/// success), sig the stress out. Associative flow eps_p' = lambda dPhi/ds,
/// kappa from sbar ft dkappa = s : deps_p, Newton-Raphson on the five
/// unknowns (s, lambda, kappa). s33 = 0 holds exactly: the plane-stress
/// stiffness and the restricted criterion are used throughout (the
/// out-of-plane strain follows from them, it is not an unknown).
ReturnResult hoffman_return(const HoffmanPlaneStress& h, const Stiffness2D& Q,
                            const Softening& soft, const double eps[3], PlasticState& st,
                            double sig[3], const ReturnSettings& settings = {});

} // namespace fdem::material
