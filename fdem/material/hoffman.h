#pragma once
/// The orthotropic Hoffman criterion of paper eq (18) with fracture-energy
/// softening (eqs 19-21), and its plane-stress and 3D return mappings.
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

/// Phi(s, kappa) of the 3D criterion for sbar given, s a 3D stress (Voigt
/// [11, 22, 33, 12, 23, 13], material axes). Inline: the 3D element kernel
/// checks every trial stress with it. Evaluated in the pair form of the
/// quadratic part, c_ij (s_i - s_j)^2 with c_ij = -P_ij / 2, plus the
/// shear terms: exact near the hydrostatic axis, where the P form cancels
/// (the 3D surface is open along it). It relies on the structure of the P,
/// p that hoffman_3d builds (a normal block whose rows sum to zero, no
/// normal-shear coupling, diagonal shear block, no shear entries in p) and
/// reads only P12, P13, P23, the shear diagonal and p1..p3. On a plane
/// stress it agrees with hoffman_phi to rounding.
inline double hoffman_phi_3d(const Hoffman3D& h, const double s[6], double sbar)
{
  const auto& P = h.P;
  const double d01 = s[0] - s[1], d02 = s[0] - s[2], d12 = s[1] - s[2];
  const double q = P[21] * s[3] * s[3] + P[28] * s[4] * s[4] + P[35] * s[5] * s[5] -
                   (P[1] * d01 * d01 + P[2] * d02 * d02 + P[8] * d12 * d12);
  return 0.5 * q + sbar * (h.p[0] * s[0] + h.p[1] * s[1] + h.p[2] * s[2]) - sbar * sbar;
}

/// Which mode the 3D stress s (on or beyond the initial surface) loads:
/// the rule of failure_mode, "fibre" when the terms in s1 alone,
/// s1^2 / (Xt Xc) + (1/Xt - 1/Xc) s1, make at least half of Phi + 1 at
/// sbar = 1, else "matrix". On a plane stress it gives failure_mode's
/// answer.
FailureMode failure_mode_3d(const Hoffman3D& h, const double s[6]);

/// State of one 3D material point, material axes.
struct PlasticState3D
{
  double eps_p[6] = {}; ///< plastic strain [11, 22, 33, 12, 23, 13] (engineering shear)
  double kappa = 0;
};

/// Backward-Euler closest-point return in 3D, material axes: the same
/// algorithm as hoffman_return (one implementation in hoffman.cpp, generic
/// in the number of stress components, of which the plane-stress return is
/// the instance without restart and rounding floor), with the same
/// softening, work-conjugate kappa, tolerances, safeguards (backtracking
/// line search, lambda >= 0, kappa_n <= kappa <= kappa_u (1 - 1e-9), the
/// scalar fallback, failure on exhaustion or on no convergence in the last
/// 5% of the strength) and ReturnResult semantics. h from hoffman_3d (a P
/// or p outside its structure gives converged = false), C the 3D stiffness
/// in material axes (Voigt [11, 22, 33, 12, 23, 13], engineering shear;
/// an orthotropic material has no normal-shear coupling and a diagonal
/// shear block there, which the return uses: a C with coupling, an
/// unsymmetric one or one not positive definite gives converged = false
/// on a plastic step; the trial stress is the full product, right for any
/// C), eps the total strain, st the state at the start of the step
/// (updated on success), sig the stress out. Associative flow eps_p' =
/// lambda dPhi/ds, kappa from sbar ft dkappa = s : deps_p, Newton-Raphson
/// on the eight unknowns (s, lambda, kappa) with the residuals scaled as in
/// plane stress, the stress eliminated blockwise (3x3 normal, three scalar
/// shears) to a 2x2 system per iteration. Beyond plane stress:
///  - Phi and its gradient are evaluated in the pair form (see
///    hoffman_phi_3d), and |Phi| converges to the larger of the tolerance
///    and its rounding floor (32 ulp of the size of its terms), which
///    matters only on the open, hydrostatic part of the surface far beyond
///    the strengths;
///  - a Newton iteration that stalls, or has not converged in half of
///    max_iterations, restarts once from the return at fixed kappa_n.
/// iterations counts the Newton iterations of both starts (max_iterations:
/// the fallback decided); residual is |Phi| at the end, also after the
/// fallback. Allocation-free; an elastic step costs the trial stress and
/// one hoffman_phi_3d.
ReturnResult hoffman_return_3d(const Hoffman3D& h, const Stiffness3D& C, const Softening& soft,
                               const double eps[6], PlasticState3D& st, double sig[6],
                               const ReturnSettings& settings = {});

} // namespace fdem::material
