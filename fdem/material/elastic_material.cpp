#include "material/elastic_material.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace fdem::material
{

Stiffness2D plane_stress_stiffness(const ElasticMaterial& m)
{
  const double nu21 = m.nu12 * m.E2 / m.E1;
  const double den = 1.0 - m.nu12 * nu21;
  return {m.E1 / den,
          m.nu12 * m.E2 / den,
          0.0, //
          m.nu12 * m.E2 / den,
          m.E2 / den,
          0.0, //
          0.0,
          0.0,
          m.G12};
}

Stiffness2D rotate(const Stiffness2D& q, double angle_deg)
{
  const double th = angle_deg * std::numbers::pi / 180.0;
  const double c = std::cos(th), s = std::sin(th);
  // Global engineering strain [exx, eyy, gxy] -> ply axes [e11, e22, g12].
  const std::array<double, 9> t = {c * c,      s * s,     c * s,  //
                                   s * s,      c * c,     -c * s, //
                                   -2 * c * s, 2 * c * s, c * c - s * s};
  Stiffness2D qt{}; // Q T
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        qt[3 * i + j] += q[3 * i + k] * t[3 * k + j];
  Stiffness2D out{}; // T^T (Q T)
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        out[3 * i + j] += t[3 * k + i] * qt[3 * k + j];
  // Symmetrise round-off.
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j)
      out[3 * i + j] = out[3 * j + i] = 0.5 * (out[3 * i + j] + out[3 * j + i]);
  return out;
}

double max_eigenvalue_sym3(const Stiffness2D& a)
{
  const double p1 = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
  const double q = (a[0] + a[4] + a[8]) / 3.0;
  if (p1 <= 1e-30 * (a[0] * a[0] + a[4] * a[4] + a[8] * a[8]))
    return std::max({a[0], a[4], a[8]});
  const double p2 =
      (a[0] - q) * (a[0] - q) + (a[4] - q) * (a[4] - q) + (a[8] - q) * (a[8] - q) + 2.0 * p1;
  const double p = std::sqrt(p2 / 6.0);
  const double b0 = (a[0] - q) / p, b4 = (a[4] - q) / p, b8 = (a[8] - q) / p;
  const double b1 = a[1] / p, b2 = a[2] / p, b5 = a[5] / p;
  const double det = b0 * (b4 * b8 - b5 * b5) - b1 * (b1 * b8 - b5 * b2) + b2 * (b1 * b5 - b4 * b2);
  const double r = std::clamp(det / 2.0, -1.0, 1.0);
  const double phi = std::acos(r) / 3.0;
  return q + 2.0 * p * std::cos(phi);
}

double max_wave_speed(const Stiffness2D& q, double rho)
{
  auto gamma_max = [&](double th)
  {
    const double n1 = std::cos(th), n2 = std::sin(th);
    // Gamma = N^T Q N with N = [[n1,0],[0,n2],[n2,n1]].
    const double N[3][2] = {{n1, 0}, {0, n2}, {n2, n1}};
    double g[2][2] = {{0, 0}, {0, 0}};
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l)
            g[i][j] += N[k][i] * q[3 * k + l] * N[l][j];
    const double tr = g[0][0] + g[1][1];
    const double det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
    return 0.5 * tr + std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  };
  // Sample the half circle, then refine around the best sample.
  constexpr int n = 360;
  double best = 0, best_th = 0;
  for (int i = 0; i < n; ++i)
  {
    const double th = std::numbers::pi * i / n;
    const double g = gamma_max(th);
    if (g > best)
      best = g, best_th = th;
  }
  double lo = best_th - std::numbers::pi / n, hi = best_th + std::numbers::pi / n;
  for (int it = 0; it < 60; ++it) // golden-section search on the bracket
  {
    const double m1 = lo + 0.382 * (hi - lo), m2 = lo + 0.618 * (hi - lo);
    if (gamma_max(m1) < gamma_max(m2))
      lo = m1;
    else
      hi = m2;
  }
  best = std::max(best, gamma_max(0.5 * (lo + hi)));
  return std::sqrt(best / rho);
}

std::string positive_definiteness_problem(const ElasticMaterial& m)
{
  if (!(m.E1 > 0 && m.E2 > 0 && m.E3 > 0))
    return "moduli must be positive";
  if (!(m.G12 > 0 && m.G13 > 0 && m.G23 > 0))
    return "shear moduli must be positive";
  const double nu21 = m.nu12 * m.E2 / m.E1;
  const double nu31 = m.nu13 * m.E3 / m.E1;
  const double nu32 = m.nu23 * m.E3 / m.E2;
  if (!(1 - m.nu12 * nu21 > 0))
    return fmt::format("nu12^2 = {:g} must be below E11/E22 = {:g}", m.nu12 * m.nu12, m.E1 / m.E2);
  if (!(1 - m.nu13 * nu31 > 0))
    return fmt::format("nu13^2 = {:g} must be below E11/E33 = {:g}", m.nu13 * m.nu13, m.E1 / m.E3);
  if (!(1 - m.nu23 * nu32 > 0))
    return fmt::format("nu23^2 = {:g} must be below E22/E33 = {:g}", m.nu23 * m.nu23, m.E2 / m.E3);
  const double det = 1 - m.nu12 * nu21 - m.nu23 * nu32 - m.nu13 * nu31 - 2 * nu21 * nu32 * m.nu13;
  if (!(det > 0))
    return fmt::format("1 - nu12 nu21 - nu23 nu32 - nu13 nu31 - 2 nu21 nu32 nu13 = {:g} must be "
                       "positive",
                       det);
  return {};
}

} // namespace fdem::material
