#pragma once
/// The dimension-specific geometry of penalty contact (private to
/// contact/penalty_contact.cpp): a facet is a boundary segment in 2D and a
/// boundary triangle in 3D. FacetTraits<D> holds what depends on the
/// dimension and nothing else: the facets and tributary areas of a surface,
/// the projection of a point on a facet (gap, normal, parametric
/// coordinates, now and at the previous step), the inside tests, the
/// point-facet distance of the broad phase, the grid hash, and the few
/// pieces of the friction and force arithmetic whose rounding differs
/// between the scalar (2D) and vector (3D) tangential traction. The rules
/// that use them are written once in penalty_contact.cpp.
///
/// Each function keeps the arithmetic of the former PenaltyContact2D /
/// PenaltyContact3D to the letter, so that results are bit-identical.

#include "contact/triangle_geometry.h"
#include "mesh/bodies.h"
#include "mesh/morton.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace fdem::contact::detail
{

/// The facets of the bodies that take part, and each facet's share of the
/// tributary area of its nodes (in the order they are added up).
struct FacetList
{
  std::vector<std::int32_t> nodes; ///< FacetTraits<D>::nodes mesh nodes per facet
  std::vector<std::int32_t> body;  ///< body per facet
  std::vector<std::int32_t> share_node;
  std::vector<double> share_area; ///< mm^2
};

using mesh::spread_bits_2;
using mesh::spread_bits_3;

/// A node projecting within this (parametric) distance of a facet's edges
/// still lies behind the facet.
inline constexpr double slide_tolerance = 1e-3;

template <int D> struct FacetTraits;

/// 2D: node-to-segment. A segment (a, b) has the outward normal
/// (b - a) / |b - a| rotated by -90 degrees, the parametric coordinate xi
/// (0 at a, 1 at b), and a scalar tangential traction along (b - a).
template <> struct FacetTraits<2>
{
  static constexpr int nodes = 2;    ///< per facet
  static constexpr int edges = 1;    ///< per facet (the skin is half the mean edge)
  static constexpr int tau_size = 1; ///< tangential traction: along the segment
  /// A contact ends at a rebuild whose Verlet list no longer holds its pair
  /// (the 2D history lived in the list). See FacetTraits<3>.
  static constexpr bool contact_needs_candidate = true;
  using Coords = std::array<double, 1>;
  using Tau = std::array<double, 1>;

  /// The node against a segment now (xi, g, len, unit tangent) and at the
  /// previous step (xi_p, g_p).
  struct Geo
  {
    double xi, g, len, ux, uy, xi_p, g_p;
  };

  static FacetList facets(const mesh::Surface& s, std::span<const std::int32_t> node_body,
                          std::span<const double> x0, std::span<const std::uint8_t> takes_part)
  {
    FacetList fl;
    const auto& bd = s.segments;
    for (std::int32_t k = 0; k < bd.num_segments(); ++k)
    {
      const std::int32_t a = bd.segments[2 * k], b = bd.segments[2 * k + 1];
      if (!takes_part[node_body[a]])
        continue;
      fl.nodes.insert(fl.nodes.end(), {a, b});
      fl.body.push_back(node_body[a]);
      // Half the segment's length times its cell's thickness to each end.
      const double share = 0.5 * edge_length(x0, a, b) * s.segment_thickness[k];
      fl.share_node.insert(fl.share_node.end(), {a, b});
      fl.share_area.insert(fl.share_area.end(), {share, share});
    }
    return fl;
  }

  static double edge_length(std::span<const double> x0, std::int32_t a, std::int32_t b)
  {
    return std::hypot(x0[2 * b] - x0[2 * a], x0[2 * b + 1] - x0[2 * a + 1]);
  }

  /// now[j] / prev[j]: the segment's node j now and at the previous step;
  /// xs, xs_p: the contactor now and at the previous step.
  static Geo project(const double* xs, const double* xs_p, const double (*now)[2],
                     const double* const* prev)
  {
    Geo q{};
    const double xa = now[0][0], ya = now[0][1], ex = now[1][0] - xa, ey = now[1][1] - ya;
    q.len = std::hypot(ex, ey);
    q.ux = ex / q.len, q.uy = ey / q.len;
    q.xi = ((xs[0] - xa) * q.ux + (xs[1] - ya) * q.uy) / q.len;
    q.g = (xs[0] - xa) * q.uy - (xs[1] - ya) * q.ux; // outward normal (uy, -ux)
    const double pxa = prev[0][0], pya = prev[0][1];
    const double pex = prev[1][0] - pxa, pey = prev[1][1] - pya;
    const double pl = std::hypot(pex, pey);
    q.xi_p = ((xs_p[0] - pxa) * pex + (xs_p[1] - pya) * pey) / (pl * pl);
    q.g_p = ((xs_p[0] - pxa) * pey - (xs_p[1] - pya) * pex) / pl;
    return q;
  }

  static bool ok(const Geo&) { return true; }
  static double gap(const Geo& q) { return q.g; }
  static double size(const Geo& q) { return q.len; }
  static Coords coords(const Geo& q) { return {q.xi}; }
  /// The previous configuration: the gap is measured against the current
  /// length (as the 2D code always did).
  static bool ok_prev(const Geo&) { return true; }
  static double gap_prev(const Geo& q) { return q.g_p; }
  static double size_prev(const Geo& q) { return q.len; }
  static Coords coords_prev(const Geo& q) { return {q.xi_p}; }
  static std::array<double, 2> normal(const Geo& q) { return {q.uy, -q.ux}; }
  /// Cosine between the normals of two segments.
  static double normal_cos(const Geo& a, const Geo& b) { return a.ux * b.ux + a.uy * b.uy; }

  static bool inside(const Coords& c, double tol) { return c[0] >= -tol && c[0] <= 1 + tol; }
  /// Within half a segment of it: how far a contact may follow its
  /// segment past a convex corner.
  static bool within_reach(const Coords& c) { return c[0] > -0.5 && c[0] < 1.5; }

  /// The elastic predictor of the tangential traction: the old traction
  /// plus alpha_t times the slip of the projection since `start`.
  static Tau trial(const Tau& tau_old, const Geo& q, const Coords& start, double kt)
  {
    const double dgt = (q.xi - start[0]) * q.len;
    return {tau_old[0] + kt * dgt};
  }
  static double norm(const Tau& t) { return std::abs(t[0]); }
  /// The traction returned to the Coulomb limit.
  static Tau cap(const Tau& trial, double, double limit)
  {
    return {std::copysign(limit, trial[0])};
  }
  /// The work of the friction force over the slip of the return.
  static double slip_work(double A, double limit, double mag, double kt)
  {
    const double slip = (mag - limit) / kt;
    return A * limit * slip;
  }
  /// The energy stored in the tangential spring.
  static double spring_energy(double A, const Tau& tau, double kt)
  {
    return A * 0.5 * tau[0] * tau[0] / kt;
  }
  /// The tangential traction as a vector (along the segment).
  static std::array<double, 2> traction(const Tau& tau, const Geo& q)
  {
    return {tau[0] * q.ux, tau[0] * q.uy};
  }

  /// How the segment takes -F: weights N of its nodes at the projection
  /// point and a couple lam_j n (lam_0 + lam_1 = 0) that makes the moment
  /// balance exact (x_s - x_p = g n).
  static void distribute(const Geo& q, const double*, const double (*)[2], const double* F,
                         double* N, double* lam)
  {
    const double xi = std::clamp(q.xi, 0.0, 1.0);
    const double nx = q.uy, ny = -q.ux;
    const double lambda = -q.g * (nx * F[1] - ny * F[0]) / q.len;
    N[0] = 1 - xi, N[1] = xi;
    lam[0] = lambda, lam[1] = -lambda;
  }

  /// Squared distance from p to the segment ab.
  static double distance2(const double* p, const double* a, const double* b, const double*)
  {
    const double tx = b[0] - a[0], ty = b[1] - a[1];
    const double l2 = tx * tx + ty * ty;
    double xi = l2 > 0 ? ((p[0] - a[0]) * tx + (p[1] - a[1]) * ty) / l2 : 0;
    xi = std::clamp(xi, 0.0, 1.0);
    const double dx = p[0] - a[0] - xi * tx, dy = p[1] - a[1] - xi * ty;
    return dx * dx + dy * dy;
  }

  /// The bucket of grid cell c: its Morton code modulo the table size.
  /// Neighbouring cells get neighbouring buckets (the boundary arrays are
  /// in Morton order too, so the table is walked nearly sequentially);
  /// cells far apart may share a bucket, which only adds candidates that
  /// the distance test drops.
  static std::uint64_t cell_hash(const std::int64_t* c, std::uint64_t mask)
  {
    return (spread_bits_2(static_cast<std::uint64_t>(c[0])) |
            (spread_bits_2(static_cast<std::uint64_t>(c[1])) << 1)) &
           mask;
  }
};

/// 3D: node-to-face on triangles; quadrilateral faces are cut into two
/// triangles along their shorter diagonal (a planar approximation of the
/// bilinear face). The projection gives the unit normal n (right-hand,
/// outward), the barycentric coordinates (b1, b2) and a length scale
/// h = sqrt(2 area); the tangential traction is a 3-vector in the tangent
/// plane.
template <> struct FacetTraits<3>
{
  static constexpr int nodes = 3;
  static constexpr int edges = 3;
  static constexpr int tau_size = 3;
  /// A contact goes on over a rebuild even when its triangle has left the
  /// node's Verlet list (the 3D history lived per node): kept as it was, so
  /// that results stay bit-identical; the 2D rule would end it.
  static constexpr bool contact_needs_candidate = false;
  using Coords = std::array<double, 2>;
  using Tau = std::array<double, 3>;

  struct Geo
  {
    geometry::TriGeo now, prev;
  };

  static double edge_length(std::span<const double> x0, std::int32_t a, std::int32_t b)
  {
    double s = 0;
    for (int d = 0; d < 3; ++d)
      s += (x0[3 * a + d] - x0[3 * b + d]) * (x0[3 * a + d] - x0[3 * b + d]);
    return std::sqrt(s);
  }

  static FacetList facets(const mesh::Surface& s, std::span<const std::int32_t> node_body,
                          std::span<const double> x0, std::span<const std::uint8_t> takes_part)
  {
    FacetList fl;
    const auto& bf = s.faces;
    auto P = [&](std::int32_t n) { return &x0[3 * static_cast<std::size_t>(n)]; };
    for (std::int32_t f = 0; f < bf.num_faces(); ++f)
    {
      const std::int32_t* q = &bf.faces[4 * static_cast<std::size_t>(f)];
      if (!takes_part[node_body[q[0]]])
        continue;
      const std::int32_t b = node_body[q[0]];
      if (q[3] < 0)
      {
        fl.nodes.insert(fl.nodes.end(), {q[0], q[1], q[2]});
        fl.body.push_back(b);
      }
      else
      {
        // Two triangles across the shorter diagonal.
        if (edge_length(x0, q[0], q[2]) <= edge_length(x0, q[1], q[3]))
          fl.nodes.insert(fl.nodes.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
        else
          fl.nodes.insert(fl.nodes.end(), {q[0], q[1], q[3], q[1], q[2], q[3]});
        fl.body.insert(fl.body.end(), {b, b});
      }
      // Tributary areas from the face itself: a third of a triangle, a
      // quarter of a quadrilateral (by its diagonals' cross product) per node.
      double d1[3], d2[3], cr[3];
      const int nv = q[3] < 0 ? 3 : 4;
      for (int d = 0; d < 3; ++d)
      {
        d1[d] = P(q[2])[d] - P(q[0])[d];
        d2[d] = (nv == 3 ? P(q[1])[d] - P(q[0])[d] : P(q[3])[d] - P(q[1])[d]);
      }
      geometry::cross3(d1, d2, cr);
      const double area = 0.5 * std::sqrt(geometry::dot3(cr, cr));
      for (int j = 0; j < nv; ++j)
      {
        fl.share_node.push_back(q[j]);
        fl.share_area.push_back(area / nv);
      }
    }
    return fl;
  }

  static Geo project(const double* xs, const double* xs_p, const double (*now)[3],
                     const double* const* prev)
  {
    Geo q;
    q.now = geometry::project(xs, now[0], now[1], now[2]);
    q.prev = geometry::project(xs_p, prev[0], prev[1], prev[2]);
    return q;
  }

  static bool ok(const Geo& q) { return q.now.ok; }
  static double gap(const Geo& q) { return q.now.g; }
  static double size(const Geo& q) { return q.now.h; }
  static Coords coords(const Geo& q) { return {q.now.b1, q.now.b2}; }
  static bool ok_prev(const Geo& q) { return q.prev.ok; }
  static double gap_prev(const Geo& q) { return q.prev.g; }
  static double size_prev(const Geo& q) { return q.prev.h; }
  static Coords coords_prev(const Geo& q) { return {q.prev.b1, q.prev.b2}; }
  static std::array<double, 3> normal(const Geo& q) { return {q.now.n[0], q.now.n[1], q.now.n[2]}; }
  static double normal_cos(const Geo& a, const Geo& b) { return geometry::dot3(a.now.n, b.now.n); }

  static bool inside(const Coords& c, double tol)
  {
    return c[0] >= -tol && c[1] >= -tol && 1 - c[0] - c[1] >= -tol;
  }
  static bool within_reach(const Coords& c) { return inside(c, 0.5); }

  /// The traction of the previous step, turned into the current tangent
  /// plane (its magnitude kept), plus the elastic slip of this step: the
  /// motion of the projection over the triangle since the start point.
  static Tau trial(const Tau& tau_old, const Geo& q, const Coords& start, double kt)
  {
    const auto& g = q.now;
    const double tn = geometry::dot3(tau_old.data(), g.n);
    double tq[3], mag_old = std::sqrt(geometry::dot3(tau_old.data(), tau_old.data()));
    for (int d = 0; d < 3; ++d)
      tq[d] = tau_old[d] - tn * g.n[d];
    const double mag_p = std::sqrt(geometry::dot3(tq, tq));
    if (mag_p > 0)
      for (double& v : tq)
        v *= mag_old / mag_p;
    Tau t;
    for (int d = 0; d < 3; ++d)
      t[d] = tq[d] + kt * ((g.b1 - start[0]) * g.e1[d] + (g.b2 - start[1]) * g.e2[d]);
    return t;
  }
  static double norm(const Tau& t) { return std::sqrt(geometry::dot3(t.data(), t.data())); }
  static Tau cap(const Tau& trial, double mag, double limit)
  {
    Tau t;
    for (int d = 0; d < 3; ++d)
      t[d] = mag > 0 ? trial[d] * limit / mag : 0.0;
    return t;
  }
  static double slip_work(double A, double limit, double mag, double kt)
  {
    return A * limit * (mag - limit) / kt;
  }
  static double spring_energy(double A, const Tau& tau, double kt)
  {
    return A * 0.5 * geometry::dot3(tau.data(), tau.data()) / kt;
  }
  static std::array<double, 3> traction(const Tau& tau, const Geo&) { return tau; }

  /// The triangle takes -F at the projection point x_p (its barycentric
  /// weights N; clamped onto the triangle only when the node lies beyond an
  /// edge, at a convex corner) plus normal forces lam_j n with sum 0 and
  /// sum lam_j x_j = V, chosen so that the pair has no moment: with
  /// r = x_s - x_p = g n + r_t, V = g F_t - F_n r_t. Linear momentum is
  /// conserved exactly, angular momentum too when x_p is the foot of the
  /// normal (r_t = 0, all but the corner case, where the moment r_t x F_t
  /// about n is left).
  static void distribute(const Geo& q, const double* xs, const double (*now)[3], const double* F,
                         double* N, double* lam)
  {
    const auto& g = q.now;
    double w1 = g.b1, w2 = g.b2;
    if (!inside({w1, w2}, slide_tolerance))
    {
      w1 = std::clamp(w1, 0.0, 1.0), w2 = std::clamp(w2, 0.0, 1.0);
      if (w1 + w2 > 1)
      {
        const double s12 = w1 + w2;
        w1 /= s12, w2 /= s12;
      }
    }
    N[0] = 1 - w1 - w2, N[1] = w1, N[2] = w2;
    double rt[3];
    for (int d = 0; d < 3; ++d)
      rt[d] = xs[d] - (now[0][d] + w1 * g.e1[d] + w2 * g.e2[d]);
    const double rn = geometry::dot3(rt, g.n);
    for (int d = 0; d < 3; ++d)
      rt[d] -= rn * g.n[d];
    const double Fn = geometry::dot3(F, g.n);
    double V[3];
    for (int d = 0; d < 3; ++d)
      V[d] = g.g * (F[d] - Fn * g.n[d]) - Fn * rt[d];
    const double a11 = geometry::dot3(g.e1, g.e1), a12 = geometry::dot3(g.e1, g.e2),
                 a22 = geometry::dot3(g.e2, g.e2);
    const double r1 = geometry::dot3(V, g.e1), r2 = geometry::dot3(V, g.e2),
                 det = a11 * a22 - a12 * a12;
    const double l1 = (a22 * r1 - a12 * r2) / det, l2 = (a11 * r2 - a12 * r1) / det;
    lam[0] = -l1 - l2, lam[1] = l1, lam[2] = l2;
  }

  /// Squared distance from p to the triangle abc (closest point by regions,
  /// after Ericson, Real-Time Collision Detection, 5.1.5).
  static double distance2(const double* p, const double* a, const double* b, const double* c)
  {
    using geometry::dot3;
    double ab[3], ac[3], ap[3], q[3];
    for (int d = 0; d < 3; ++d)
      ab[d] = b[d] - a[d], ac[d] = c[d] - a[d], ap[d] = p[d] - a[d];
    auto dist2 = [&](const double* x)
    {
      double s = 0;
      for (int d = 0; d < 3; ++d)
        s += (p[d] - x[d]) * (p[d] - x[d]);
      return s;
    };
    const double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
    if (d1 <= 0 && d2 <= 0)
      return dist2(a);
    double bp[3];
    for (int d = 0; d < 3; ++d)
      bp[d] = p[d] - b[d];
    const double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
    if (d3 >= 0 && d4 <= d3)
      return dist2(b);
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0)
    {
      const double v = d1 / (d1 - d3);
      for (int d = 0; d < 3; ++d)
        q[d] = a[d] + v * ab[d];
      return dist2(q);
    }
    double cp[3];
    for (int d = 0; d < 3; ++d)
      cp[d] = p[d] - c[d];
    const double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
    if (d6 >= 0 && d5 <= d6)
      return dist2(c);
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0)
    {
      const double w = d2 / (d2 - d6);
      for (int d = 0; d < 3; ++d)
        q[d] = a[d] + w * ac[d];
      return dist2(q);
    }
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    {
      const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
      for (int d = 0; d < 3; ++d)
        q[d] = b[d] + w * (c[d] - b[d]);
      return dist2(q);
    }
    const double den = 1 / (va + vb + vc);
    const double v = vb * den, w = vc * den;
    for (int d = 0; d < 3; ++d)
      q[d] = a[d] + ab[d] * v + ac[d] * w;
    return dist2(q);
  }

  static std::uint64_t cell_hash(const std::int64_t* c, std::uint64_t mask)
  {
    return (spread_bits_3(static_cast<std::uint64_t>(c[0])) |
            (spread_bits_3(static_cast<std::uint64_t>(c[1])) << 1) |
            (spread_bits_3(static_cast<std::uint64_t>(c[2])) << 2)) &
           mask;
  }
};

} // namespace fdem::contact::detail
