#include "material/elastic_material.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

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

double max_eigenvalue_sym3(double a11, double a12, double a13, double a22, double a23, double a33)
{
  return max_eigenvalue_sym3(Stiffness2D{a11, a12, a13, a12, a22, a23, a13, a23, a33});
}

Stiffness3D stiffness_3d(const ElasticMaterial& m)
{
  // Normal block of the compliance, inverted through its adjugate.
  const double s11 = 1 / m.E1, s22 = 1 / m.E2, s33 = 1 / m.E3;
  const double s12 = -m.nu12 / m.E1, s13 = -m.nu13 / m.E1, s23 = -m.nu23 / m.E2;
  const double a11 = s22 * s33 - s23 * s23;
  const double a12 = s13 * s23 - s12 * s33;
  const double a13 = s12 * s23 - s13 * s22;
  const double a22 = s11 * s33 - s13 * s13;
  const double a23 = s12 * s13 - s11 * s23;
  const double a33 = s11 * s22 - s12 * s12;
  const double det = s11 * a11 + s12 * a12 + s13 * a13;
  Stiffness3D c{};
  c[0] = a11 / det;
  c[1] = c[6] = a12 / det;
  c[2] = c[12] = a13 / det;
  c[7] = a22 / det;
  c[8] = c[13] = a23 / det;
  c[14] = a33 / det;
  c[21] = m.G12; // xy
  c[28] = m.G23; // yz
  c[35] = m.G13; // xz
  return c;
}

Stiffness3D rotate_about_z(const Stiffness3D& c, double angle_deg)
{
  const double th = angle_deg * std::numbers::pi / 180.0;
  const double co = std::cos(th), s = std::sin(th);
  // Global engineering strain [exx, eyy, ezz, gxy, gyz, gxz] -> ply axes
  // [e11, e22, e33, g12, g23, g13]; ply axes 1 = (c, s, 0), 2 = (-s, c, 0), 3 = z.
  // clang-format off
  const std::array<double, 36> t = {
      co * co,     s * s,      0, co * s,          0,  0,
      s * s,       co * co,    0, -co * s,         0,  0,
      0,           0,          1, 0,               0,  0,
      -2 * co * s, 2 * co * s, 0, co * co - s * s, 0,  0,
      0,           0,          0, 0,               co, -s,
      0,           0,          0, 0,               s,  co};
  // clang-format on
  Stiffness3D ct{}; // C T
  for (int i = 0; i < 6; ++i)
    for (int k = 0; k < 6; ++k)
      for (int j = 0; j < 6; ++j)
        ct[6 * i + j] += c[6 * i + k] * t[6 * k + j];
  Stiffness3D out{}; // T^T (C T)
  for (int k = 0; k < 6; ++k)
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j)
        out[6 * i + j] += t[6 * k + i] * ct[6 * k + j];
  // Symmetrise round-off.
  for (int i = 0; i < 6; ++i)
    for (int j = i + 1; j < 6; ++j)
      out[6 * i + j] = out[6 * j + i] = 0.5 * (out[6 * i + j] + out[6 * j + i]);
  return out;
}

namespace
{

using Vec3 = std::array<double, 3>;

/// lambda_max of the acoustic tensor Gamma = N^T C N, N (6x3) mapping a
/// polarisation to the Voigt strain of a plane wave along n.
double acoustic_max_eigenvalue(const Stiffness3D& c, const Vec3& n)
{
  const double N[6][3] = {{n[0], 0, 0},    {0, n[1], 0},    {0, 0, n[2]},
                          {n[1], n[0], 0}, {0, n[2], n[1]}, {n[2], 0, n[0]}};
  double cn[6][3] = {}; // C N
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b)
      for (int k = 0; k < 3; ++k)
        cn[a][k] += c[6 * a + b] * N[b][k];
  double g[3][3] = {};
  for (int i = 0; i < 3; ++i)
    for (int k = i; k < 3; ++k)
      for (int a = 0; a < 6; ++a)
        g[i][k] += N[a][i] * cn[a][k];
  return max_eigenvalue_sym3(g[0][0], g[0][1], g[0][2], g[1][1], g[1][2], g[2][2]);
}

Vec3 normalised(const Vec3& v)
{
  const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / l, v[1] / l, v[2] / l};
}

Vec3 cross(const Vec3& a, const Vec3& b)
{
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

/// Pattern search for a local maximum of f on the unit sphere from n: steps
/// of angle h along 8 tangent directions, h halved when none improves.
double refine_on_sphere(const Stiffness3D& c, Vec3 n, double f)
{
  double h = 0.05;
  for (int it = 0; it < 2000 && h > 1e-10; ++it)
  {
    // Tangent basis at n: t1 orthogonal to n and to its smallest component axis.
    const int k = std::abs(n[0]) <= std::abs(n[1]) ? (std::abs(n[0]) <= std::abs(n[2]) ? 0 : 2)
                                                   : (std::abs(n[1]) <= std::abs(n[2]) ? 1 : 2);
    Vec3 e{0, 0, 0};
    e[k] = 1;
    const Vec3 t1 = normalised(cross(n, e));
    const Vec3 t2 = cross(n, t1);
    double best = f;
    Vec3 best_n = n;
    for (int d = 0; d < 8; ++d)
    {
      const double a = d * std::numbers::pi / 4;
      const double u = std::cos(a) * std::sin(h), v = std::sin(a) * std::sin(h);
      const double w = std::cos(h);
      const Vec3 m = normalised({w * n[0] + u * t1[0] + v * t2[0], w * n[1] + u * t1[1] + v * t2[1],
                                 w * n[2] + u * t1[2] + v * t2[2]});
      const double fm = acoustic_max_eigenvalue(c, m);
      if (fm > best)
        best = fm, best_n = m;
    }
    if (best > f)
      f = best, n = best_n;
    else
      h *= 0.5;
  }
  return f;
}

} // namespace

double max_wave_speed_3d(const Stiffness3D& c, double rho)
{
  // Gamma(-n) = Gamma(n): sample the half sphere z >= 0 with a Fibonacci
  // lattice (spacing about 3 degrees), plus the coordinate axes.
  constexpr int n_lattice = 2000;
  constexpr int n_refined = 8;
  struct Sample
  {
    double f;
    Vec3 n;
  };
  std::vector<Sample> samples;
  samples.reserve(n_lattice + 3);
  const double golden_angle = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n_lattice; ++i)
  {
    const double z = (i + 0.5) / n_lattice;
    const double r = std::sqrt(1 - z * z);
    const double phi = golden_angle * i;
    const Vec3 n{r * std::cos(phi), r * std::sin(phi), z};
    samples.push_back({acoustic_max_eigenvalue(c, n), n});
  }
  for (int k = 0; k < 3; ++k)
  {
    Vec3 n{0, 0, 0};
    n[k] = 1;
    samples.push_back({acoustic_max_eigenvalue(c, n), n});
  }
  std::partial_sort(samples.begin(), samples.begin() + n_refined, samples.end(),
                    [](const Sample& a, const Sample& b) { return a.f > b.f; });
  double best = samples.front().f;
  for (int i = 0; i < n_refined; ++i)
    best = std::max(best, refine_on_sphere(c, samples[i].n, samples[i].f));
  return std::sqrt(best / rho);
}

} // namespace fdem::material
