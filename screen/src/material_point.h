#pragma once
/// The screen's constitutive law at one quadrature point: layered
/// orthotropic elasticity with Hoffman plasticity (von Mises for isotropic
/// materials, as Hoffman's special case), linear hardening, backward-Euler
/// closest-point return and its consistent tangent.
///
/// Everything is in global axes, Voigt order with engineering shear
/// strains: N = 6 in 3D [xx, yy, zz, xy, yz, xz]; N = 3 for the plane
/// stress section of a beam in the x-z plane, [xx, zz, xz] (the mesh's
/// [xx, yy, xy]).
///
/// Yield function (homogeneous in the stress, shrinking or growing with
/// sbar):
///   Phi(s, kappa) = 1/2 s^T P s + sbar s^T p - sbar^2,  sbar = 1 + h kappa,
/// with P, p of the Hoffman criterion (paper eq 18) rotated to global axes
/// (P_g = T^T P T, p_g = T^T p, T the stress rotation to ply axes) and
/// restricted to the plane-stress components in 2D. Associative flow
/// deps_p = dlambda dPhi/ds; kappa is work-conjugate with the reference
/// strength f: sbar f dkappa = s : deps_p. In uniaxial stress along a
/// direction of strength X this gives s = X sbar and dkappa = X deps_p / f,
/// so along the reference direction (f = Yt for a ply, the yield stress
/// for von Mises) s = f + H eps_p with H = h f.

#include "material/elastic_material.h"

#include <array>
#include <span>
#include <vector>

namespace fdem::screen
{

/// The constants of one ply (or isotropic part) in global axes.
struct PointLaw
{
  int n = 6;                  ///< Voigt size: 6 (3D) or 3 (plane stress)
  std::array<double, 36> C{}; ///< stiffness, n x n row-major
  std::array<double, 36> S{}; ///< compliance C^-1 (for the plastic return)
  std::array<double, 36> P{}; ///< Hoffman quadratic part, n x n
  std::array<double, 6> p{};  ///< Hoffman linear part
  double f_ref = 1;           ///< reference strength, MPa
  double h = 0;               ///< hardening H / f_ref (dimensionless)
  bool plastic = true;        ///< false: elastic only
};

/// The 6x6 rotation of stresses (Voigt [11, 22, 33, 12, 23, 13]) from
/// global axes to the axes of a ply whose fibres lie at `angle_deg` from
/// x, rotated about z.
std::array<double, 36> stress_rotation_about_z(double angle_deg);

/// The law of a ply: material m at angle_deg; H the hardening modulus
/// (MPa); n = 6 (3D) or 3 (the plane-stress x-z section). For an
/// orthotropic material P, p come from its strengths (material::hoffman_3d,
/// f_ref = Yt); for an isotropic one from the yield stress (von Mises,
/// f_ref = yield).
PointLaw make_law(const material::ElasticMaterial& m, double angle_deg, double yield, double H,
                  int n);

struct PointState
{
  std::array<double, 6> eps_p{};
  double kappa = 0;
};

struct PointResult
{
  bool plastic = false;
  bool converged = true;
  int iterations = 0;
};

/// Stress and consistent tangent for total strain eps from the committed
/// state st (not changed): the trial state goes to `trial`. sig has n
/// entries, tangent n x n.
PointResult return_map(const PointLaw& law, const double* eps, const PointState& st,
                       PointState& trial, double* sig, double* tangent);

/// The Hoffman failure index of a stress: the factor by which the stress
/// lies beyond (> 1) or inside (< 1) the initial surface along its own
/// ray, FI = (l + sqrt(l^2 + 2 q)) / 2 with q = s^T P s, l = s^T p; 0 for
/// a stress that never fails along its ray. Homogeneous of degree one in
/// the stress; for von Mises it is sigma_vm / yield.
double failure_index(const PointLaw& law, const double* sig);

/// The Chang-Springer index of eq (17), d = sqrt(<s_zz>^2 / N^2 + (s_xz^2
/// + s_yz^2) / T^2), normal stress in tension only; n = 6 or 3 (the x-z
/// section: s_zz, s_xz are entries 1 and 2).
double chang_springer_index(int n, const double* sig, double N, double T);

/// sigma_vm (n = 6, or the plane stress [xx, zz, xz]).
double von_mises(int n, const double* sig);

} // namespace fdem::screen
