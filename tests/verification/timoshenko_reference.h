#pragma once
/// Natural frequencies of a clamped-free Timoshenko beam by a shooting
/// method, independent of the solver (the reference of the cantilever
/// vibration test).
///
/// Free vibration w(x) e^{i omega t}, psi(x) e^{i omega t}:
///   kappa G A (w'' - psi') + rho A omega^2 w = 0
///   E I psi'' + kappa G A (w' - psi) + rho I omega^2 psi = 0
/// clamped at x = 0 (w = psi = 0), free at x = L (moment E I psi' = 0 and
/// shear force kappa G A (w' - psi) = 0).
///
/// The state y = (w, w', psi, psi') is integrated by RK4 from x = 0 for the
/// two solutions that satisfy the clamped conditions (w'(0) = 1 and
/// psi'(0) = 1); omega is an eigenfrequency when the 2 x 2 matrix of the
/// free-end conditions of these two solutions is singular. For slender
/// beams the system has a stiff pair of exponential solutions
/// exp(+-x sqrt(kappa G A / E I)) that would swamp the oscillatory one in
/// floating point, so the two solutions are re-orthonormalised (Gram-Schmidt)
/// after every step. That replaces Y by Y R^-1 with R upper triangular and
/// positive on the diagonal: it leaves the spanned space, and the sign of the
/// determinant, unchanged. The first sign change of the determinant along a
/// scan in omega is refined by bisection.

#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace fdem::verification
{

struct TimoshenkoBeam
{
  double E = 0; ///< bending modulus, MPa
  double G = 0; ///< transverse shear modulus, MPa
  double kappa = 5.0 / 6.0;
  double rho = 0;    ///< t/mm^3
  double A = 0;      ///< mm^2
  double I = 0;      ///< mm^4
  double L = 0;      ///< mm
  int steps = 20000; ///< RK4 steps along the length
};

/// Euler-Bernoulli first clamped-free circular frequency, rad/s:
/// (beta1 L)^2 sqrt(E I / (rho A L^4)), beta1 L = 1.87510407 (root of
/// cos(x) cosh(x) = -1).
inline double euler_bernoulli_cantilever_omega1(const TimoshenkoBeam& b)
{
  const double bl = 1.8751040687119611;
  return bl * bl * std::sqrt(b.E * b.I / (b.rho * b.A * std::pow(b.L, 4)));
}

/// Sign-faithful determinant of the free-end condition matrix at omega.
inline double timoshenko_clamped_free_determinant(const TimoshenkoBeam& b, double omega)
{
  using State = std::array<double, 4>;
  const double kga = b.kappa * b.G * b.A;
  const double w2 = omega * omega;
  auto rhs = [&](const State& y)
  {
    const double w = y[0], dw = y[1], psi = y[2], dpsi = y[3];
    return State{dw, dpsi - b.rho * b.A * w2 * w / kga, dpsi,
                 -(kga * (dw - psi) + b.rho * b.I * w2 * psi) / (b.E * b.I)};
  };
  // Scale the state so that its components are of the same size:
  // w and psi * L, w' and psi' * L in units of the length.
  std::array<State, 2> Y = {State{0, 1, 0, 0}, State{0, 0, 0, 1.0 / b.L}};
  const double h = b.L / b.steps;
  auto axpy = [](const State& y, double a, const State& k)
  {
    State r;
    for (int i = 0; i < 4; ++i)
      r[i] = y[i] + a * k[i];
    return r;
  };
  auto dot = [&](const State& p, const State& q)
  {
    const double l2 = b.L * b.L;
    return p[0] * q[0] / l2 + p[1] * q[1] + p[2] * q[2] + p[3] * q[3] * l2;
  };
  for (int s = 0; s < b.steps; ++s)
  {
    for (auto& y : Y)
    {
      const State k1 = rhs(y);
      const State k2 = rhs(axpy(y, 0.5 * h, k1));
      const State k3 = rhs(axpy(y, 0.5 * h, k2));
      const State k4 = rhs(axpy(y, h, k3));
      for (int i = 0; i < 4; ++i)
        y[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
    // Gram-Schmidt: Y0 <- Y0 / |Y0|, Y1 <- (Y1 - (Y1.Y0) Y0) / |...|.
    const double n0 = std::sqrt(dot(Y[0], Y[0]));
    for (auto& c : Y[0])
      c /= n0;
    const double p = dot(Y[1], Y[0]);
    for (int i = 0; i < 4; ++i)
      Y[1][i] -= p * Y[0][i];
    const double n1 = std::sqrt(dot(Y[1], Y[1]));
    for (auto& c : Y[1])
      c /= n1;
  }
  // Rows: moment ~ psi', shear ~ w' - psi (constant factors dropped).
  const double m0 = Y[0][3] * b.L, m1 = Y[1][3] * b.L;
  const double q0 = Y[0][1] - Y[0][2], q1 = Y[1][1] - Y[1][2];
  return m0 * q1 - m1 * q0;
}

/// First clamped-free circular frequency of the Timoshenko beam, rad/s.
/// Returns NaN if no root is found below 1.01 times the Euler-Bernoulli
/// value (shear and rotary inertia only lower the frequency).
inline double timoshenko_cantilever_omega1(const TimoshenkoBeam& b)
{
  const double web = euler_bernoulli_cantilever_omega1(b);
  const int scan = 100;
  double lo = 0.01 * web;
  double dlo = timoshenko_clamped_free_determinant(b, lo);
  for (int i = 1; i <= scan; ++i)
  {
    const double hi = web * (0.01 + 1.0 * i / scan);
    const double dhi = timoshenko_clamped_free_determinant(b, hi);
    if ((dlo < 0) != (dhi < 0))
    {
      double a = lo, z = hi;
      const bool neg_lo = dlo < 0;
      for (int it = 0; it < 200 && (z - a) > 1e-14 * z; ++it)
      {
        const double mid = 0.5 * (a + z);
        if ((timoshenko_clamped_free_determinant(b, mid) < 0) == neg_lo)
          a = mid;
        else
          z = mid;
      }
      return 0.5 * (a + z);
    }
    lo = hi;
    dlo = dhi;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

} // namespace fdem::verification
