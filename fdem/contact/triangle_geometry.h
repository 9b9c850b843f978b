#pragma once
/// Small 3-vector helpers and the projection of a point on a triangle,
/// shared by 3D contact and 3D bonds.

#include <cmath>

namespace fdem::contact::geometry
{

inline double dot3(const double* a, const double* b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

inline void cross3(const double* a, const double* b, double* c)
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

/// A point against a triangle abc: unit normal n (right-hand, outward for
/// boundary faces), the signed distance g along it, the barycentric
/// coordinates (b1, b2) of the projection (weights of b and c), the edges
/// e1 = b - a, e2 = c - a, and a length scale h = sqrt(2 area). ok is false
/// for a degenerate triangle.
struct TriGeo
{
  double n[3], e1[3], e2[3];
  double g = 0, b1 = 0, b2 = 0, h = 0;
  bool ok = false;
};

inline TriGeo project(const double* p, const double* a, const double* b, const double* c)
{
  TriGeo t;
  for (int d = 0; d < 3; ++d)
    t.e1[d] = b[d] - a[d], t.e2[d] = c[d] - a[d];
  cross3(t.e1, t.e2, t.n);
  const double two_area = std::sqrt(dot3(t.n, t.n));
  if (!(two_area > 0))
    return t;
  for (double& v : t.n)
    v /= two_area;
  t.h = std::sqrt(two_area);
  double dp[3];
  for (int d = 0; d < 3; ++d)
    dp[d] = p[d] - a[d];
  t.g = dot3(dp, t.n);
  const double a11 = dot3(t.e1, t.e1), a12 = dot3(t.e1, t.e2), a22 = dot3(t.e2, t.e2);
  const double r1 = dot3(dp, t.e1), r2 = dot3(dp, t.e2);
  const double det = a11 * a22 - a12 * a12;
  t.b1 = (a22 * r1 - a12 * r2) / det;
  t.b2 = (a11 * r2 - a12 * r1) / det;
  t.ok = true;
  return t;
}

} // namespace fdem::contact::geometry
