#pragma once
/// The dispersion of central differences on the lumped 1D chain: the Airy
/// front a step wave develops, and the v0/2 arrival time it predicts
/// (shared by the 2D and 3D wave-bar verifications).

#include <cmath>

namespace fdem::verification
{

/// Airy function Ai and its antiderivative P(z) = int_0^z Ai(s) ds by their
/// Maclaurin series (accurate to round-off for |z| <= 3, all we need).
constexpr double ai0 = 0.355028053887817239;  // Ai(0)
constexpr double aip0 = 0.258819403792806798; // -Ai'(0)

inline double airy_ai(double z)
{
  double f = 0, g = 0, a = 1, b = z;
  for (int k = 0; k < 40; ++k)
  {
    f += a;
    g += b;
    const double z3 = z * z * z;
    a *= z3 / ((3.0 * k + 2) * (3.0 * k + 3));
    b *= z3 / ((3.0 * k + 3) * (3.0 * k + 4));
  }
  return ai0 * f - aip0 * g;
}

inline double airy_ai_integral(double z)
{
  double F = 0, G = 0, a = z, b = z * z;
  for (int k = 0; k < 40; ++k)
  {
    F += a / (3.0 * k + 1);
    G += b / (3.0 * k + 2);
    const double z3 = z * z * z;
    a *= z3 / ((3.0 * k + 2) * (3.0 * k + 3));
    b *= z3 / ((3.0 * k + 3) * (3.0 * k + 4));
  }
  return ai0 * F - aip0 * G;
}

/// z at which the Airy step int_z^inf Ai = 1/3 - P(z) equals 1/2.
inline double airy_step_half_point()
{
  double lo = -2, hi = 0; // 1/3 - P(z) - 1/2 is decreasing in z on this bracket
  for (int it = 0; it < 200; ++it)
  {
    const double mid = 0.5 * (lo + hi);
    if (1.0 / 3.0 - airy_ai_integral(mid) > 0.5)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

/// Predicted v0/2 arrival time of the discrete step front at x. Central
/// differences on the lumped chain (Courant number r = c dt / dx) have the
/// dispersion relation sin(omega dt / 2) = r sin(k dx / 2), i.e. for long
/// waves omega = c k - beta k^3 with beta = c dx^2 (1 - r^2) / 24. A step
/// then travels as v / v0 = int_z^inf Ai(s) ds with
/// z = (x - c t) / (3 beta t)^(1/3): the half point lags x / c by
/// -z_half (3 beta t)^(1/3) / c.
inline double predicted_arrival(double x, double c, double dx, double dt)
{
  const double r = c * dt / dx;
  const double beta = c * dx * dx * (1 - r * r) / 24;
  const double zh = airy_step_half_point();
  double t = x / c;
  for (int it = 0; it < 20; ++it) // fixed point: the width depends on t
    t = (x - zh * std::cbrt(3 * beta * t)) / c;
  return t;
}

} // namespace fdem::verification
