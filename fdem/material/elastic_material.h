#pragma once
/// Linear elastic materials (isotropic and orthotropic) and their plane
/// stress stiffness in ply and global axes.

#include <array>
#include <string>

namespace fdem::material
{

/// Strengths of a ply in its material axes, MPa (0: not given). Read and
/// kept for the failure models (Hoffman, Chang-Springer) of later versions.
struct Strengths
{
  double Xt = 0, Xc = 0, Yt = 0, Yc = 0, Zt = 0, Zc = 0, S12 = 0, S13 = 0, S23 = 0;
};

/// Engineering constants in the material axes (1 = fibre direction).
/// Units: MPa for moduli, t/mm^3 for density (the N-mm-s-t system).
/// An isotropic material has E1 = E2 = E3 = E and G = E / (2 (1 + nu)).
struct ElasticMaterial
{
  std::string name;
  bool orthotropic = false;
  double E1 = 0, E2 = 0, E3 = 0;
  double G12 = 0, G13 = 0, G23 = 0;
  double nu12 = 0, nu13 = 0, nu23 = 0;
  double rho = 0;
  Strengths strength;
  std::string source; ///< where the numbers come from (documentation only)
};

/// Symmetric 3x3 plane-stress stiffness, row-major, Voigt order
/// [xx, yy, xy] with engineering shear strain.
using Stiffness2D = std::array<double, 9>;

/// Plane-stress stiffness Q in material axes.
Stiffness2D plane_stress_stiffness(const ElasticMaterial& m);

/// Stiffness in global axes for a ply whose fibre direction is at
/// `angle_deg` degrees from the global x axis (counter-clockwise):
/// Qbar = T^T Q T with T the engineering-strain rotation to ply axes.
Stiffness2D rotate(const Stiffness2D& q, double angle_deg);

/// Largest eigenvalue of a symmetric 3x3 matrix (closed form).
double max_eigenvalue_sym3(const Stiffness2D& a);

/// Largest plane wave speed sqrt(lambda_max(Gamma(n)) / rho) over all
/// propagation directions n, Gamma being the acoustic tensor of q. For an
/// isotropic material this is the plane-stress dilatational speed
/// sqrt(E / ((1 - nu^2) rho)).
double max_wave_speed(const Stiffness2D& q, double rho);

/// Empty string if the constants give a positive definite 3D compliance
/// (and hence plane-stress stiffness), else the reason.
std::string positive_definiteness_problem(const ElasticMaterial& m);

/// Largest eigenvalue of the symmetric 3x3 matrix with upper triangle
/// (a11, a12, a13, a22, a23, a33); the closed form of max_eigenvalue_sym3.
double max_eigenvalue_sym3(double a11, double a12, double a13, double a22, double a23, double a33);

/// Symmetric 6x6 stiffness, row-major, Voigt order [xx, yy, zz, xy, yz, xz]
/// with engineering shear strains (the order of material::Hoffman3D).
using Stiffness3D = std::array<double, 36>;

/// 3D stiffness C in material axes [11, 22, 33, 12, 23, 13]: the exact
/// inverse of the orthotropic compliance (S11 = 1/E1, S22 = 1/E2,
/// S33 = 1/E3, S12 = -nu12/E1, S13 = -nu13/E1, S23 = -nu23/E2,
/// S44 = 1/G12, S55 = 1/G23, S66 = 1/G13). The constants are assumed valid
/// (see positive_definiteness_problem).
Stiffness3D stiffness_3d(const ElasticMaterial& m);

/// Stiffness in global axes of a ply whose fibre direction is at
/// `angle_deg` degrees from the global x axis, rotated about the global z
/// axis (the laminate normal), counter-clockwise: C_global = T^T C T with T
/// the engineering-strain rotation from global to ply axes. Agrees with the
/// 2D `rotate` on the in-plane entries (xx, yy, xy).
Stiffness3D rotate_about_z(const Stiffness3D& c, double angle_deg);

/// Largest plane wave speed sqrt(lambda_max(Gamma(n)) / rho) over all
/// propagation directions n, Gamma_ik = C_ijkl n_j n_l being the acoustic
/// tensor of c. For an isotropic material this is the dilatational speed
/// sqrt((lambda + 2 mu) / rho). Found by sampling a Fibonacci lattice of
/// 2000 directions on the half sphere (plus the coordinate axes), then a
/// pattern search on the sphere from the best few samples, converged to a
/// step of 1e-10 rad.
double max_wave_speed_3d(const Stiffness3D& c, double rho);

} // namespace fdem::material
