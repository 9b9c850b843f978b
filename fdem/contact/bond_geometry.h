#pragma once
/// Private to bonded_interface.cpp: what the bonds of BondedInterfaces do
/// differently in 2D and 3D, one traits struct per dimension D. The facet
/// a node bonds to is a boundary segment (D = 2, its nodes a and b, the
/// weight xi of b) or a boundary face triangle (D = 3, quadrilaterals cut
/// along their shorter diagonal, the barycentric weights of its nodes 1 and
/// 2). Each traits struct gives:
/// - facets(): the facets of a mesh::Surface, its faces (what tributary
///   areas are made of: segments, or triangles and quadrilaterals), the
///   share of a face that each of its nodes carries and the boundary nodes;
/// - extent(): a facet's size, for the search grid; bin_by_box: whether a
///   facet goes into every grid cell its box (grown by the tolerance)
///   overlaps and a node looks into its own cell (3D), or a facet into the
///   cell of its centre and a node into the 3^D cells around it (2D);
///   bodies_in_turn: whether the bonds of an interface are searched body by
///   body (3D) or in node order (2D). Either choice would do in either
///   dimension; these keep each dimension's bonds, their order and the
///   choice among equally distant facets as they were, so results are
///   bit-identical to the former twin classes;
/// - node_normals(): the outward normal of every boundary node;
/// - project(): a node against a facet (inside, facing, gap, weights);
/// - open() and apply(): the opening of a bond at the current positions and
///   the forces of its traction on the node and the facet, with the couple
///   that conserves angular momentum;
/// - remap(): the rules that carry the bonds over a topology change.

#include "contact/bonded_interface.h"
#include "contact/triangle_geometry.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <span>
#include <unordered_map>
#include <vector>

namespace fdem::contact::bond_geometry
{

/// The boundary as the bonds see it.
struct SurfaceFacets
{
  std::vector<std::int32_t> facets;    ///< D nodes per facet
  std::vector<std::int32_t> faces;     ///< face_nodes per face, -1 padded
  std::vector<double> share;           ///< per face: the area each of its nodes carries, mm^2
  std::span<const std::int32_t> nodes; ///< the boundary nodes, sorted
};

/// A node against a facet: ok if its projection lies on the facet and the
/// facet faces it; the signed gap along the facet's normal and the weights
/// of the facet's nodes 1 .. D - 1 at the projection.
template <int D> struct Candidate
{
  bool ok = false;
  double gap = 0;
  double w[D - 1] = {};
};

/// The nodes that descend from the old nodes in `members` (marked in `in`):
/// their copies and the nodes inserted between two of them (recipes come
/// after their parents) are marked and appended.
inline void add_descendants(std::vector<std::uint8_t>& in, std::vector<std::int32_t>& members,
                            std::int32_t num_old_nodes, std::span<const mesh::NodeRecipe> new_nodes)
{
  for (std::size_t k = 0; k < new_nodes.size(); ++k)
    if (in[new_nodes[k].a] && in[new_nodes[k].b])
    {
      const auto n = num_old_nodes + static_cast<std::int32_t>(k);
      in[n] = 1;
      members.push_back(n);
    }
}

template <int D> struct Traits;

// ---------------------------------------------------------------------------
// 2D: node to segment

template <> struct Traits<2>
{
  static constexpr int face_nodes = 2;
  static constexpr bool bin_by_box = false;
  static constexpr bool bodies_in_turn = false;

  /// The facets and the faces are the boundary segments (oriented with the
  /// cell to their left); each end carries half the segment's length times
  /// its thickness.
  static SurfaceFacets facets(const mesh::Surface& s, std::span<const double> x0)
  {
    SurfaceFacets sf;
    sf.nodes = s.segments.nodes;
    sf.facets = s.segments.segments;
    sf.faces = s.segments.segments;
    sf.share.resize(s.segment_thickness.size());
    for (std::size_t k = 0; k < sf.share.size(); ++k)
    {
      const std::int32_t a = sf.faces[2 * k], b = sf.faces[2 * k + 1];
      sf.share[k] = 0.5 * std::hypot(x0[2 * b] - x0[2 * a], x0[2 * b + 1] - x0[2 * a + 1]) *
                    s.segment_thickness[k];
    }
    return sf;
  }

  static double extent(const std::int32_t* f, std::span<const double> x0)
  {
    return std::hypot(x0[2 * f[1]] - x0[2 * f[0]], x0[2 * f[1] + 1] - x0[2 * f[0] + 1]);
  }

  /// Per node: the mean of its segments' outward normals.
  static std::vector<double> node_normals(const mesh::Surface& s, std::span<const double> x0,
                                          std::int32_t nn)
  {
    const auto& bd = s.segments;
    std::vector<double> nrm(2 * static_cast<std::size_t>(nn), 0.0);
    for (std::int32_t k = 0; k < bd.num_segments(); ++k)
    {
      const std::int32_t a = bd.segments[2 * k], b = bd.segments[2 * k + 1];
      const double ex = x0[2 * b] - x0[2 * a], ey = x0[2 * b + 1] - x0[2 * a + 1];
      const double l = std::hypot(ex, ey);
      for (auto n : {a, b})
        nrm[2 * n] += ey / l, nrm[2 * n + 1] += -ex / l;
    }
    for (const std::int32_t n : bd.nodes)
    {
      const double l = std::hypot(nrm[2 * n], nrm[2 * n + 1]);
      if (l > 0)
        nrm[2 * n] /= l, nrm[2 * n + 1] /= l;
    }
    return nrm;
  }

  /// The node p against segment f: xi on [0, 1] (within 1e-9), facing.
  static Candidate<2> project(std::span<const double> x0, const double* p, const std::int32_t* f,
                              const double* nrm)
  {
    const std::int32_t a = f[0], b = f[1];
    const double px = p[0], py = p[1];
    const double ex = x0[2 * b] - x0[2 * a], ey = x0[2 * b + 1] - x0[2 * a + 1];
    const double l2 = ex * ex + ey * ey, l = std::sqrt(l2);
    const double xi = ((px - x0[2 * a]) * ex + (py - x0[2 * a + 1]) * ey) / l2;
    if (xi < -1e-9 || xi > 1 + 1e-9)
      return {};
    const double gn = ((px - x0[2 * a]) * ey - (py - x0[2 * a + 1]) * ex) / l;
    if ((ey * nrm[0] - ex * nrm[1]) / l > -0.5)
      return {}; // the segment does not face the node
    return {true, gn, {std::clamp(xi, 0.0, 1.0)}};
  }

  /// A bond at the current positions: the node s against the bonded point
  /// of segment (a, b), along the segment's normal n and tangent t.
  struct Opening
  {
    double dn, dt; ///< normal opening, sliding along the segment
    double nx, ny, tx, ty, rx, ry, len, w;
  };

  static Opening open(std::span<const double> x0, std::span<const double> u, std::int32_t s,
                      const std::int32_t* f, const double* wt, double gn0)
  {
    auto X = [&](std::int32_t n, int d) { return x0[2 * n + d] + u[2 * n + d]; };
    const std::int32_t a = f[0], b = f[1];
    const double xa = X(a, 0), ya = X(a, 1), xb = X(b, 0), yb = X(b, 1);
    const double ex = xb - xa, ey = yb - ya, len = std::hypot(ex, ey);
    const double tx = ex / len, ty = ey / len, nx = ty, ny = -tx;
    const double w = wt[0];
    const double px = (1 - w) * xa + w * xb, py = (1 - w) * ya + w * yb; // bonded material point
    const double rx = X(s, 0) - px, ry = X(s, 1) - py;
    Opening o;
    o.dn = rx * nx + ry * ny - gn0; // opening along the target's normal
    o.dt = rx * tx + ry * ty;       // sliding along the target
    o.nx = nx, o.ny = ny, o.tx = tx, o.ty = ty, o.rx = rx, o.ry = ry, o.len = len, o.w = w;
    return o;
  }

  /// f -= the forces of the tractions tn, tt on area A.
  static void apply(const Opening& o, double A, double tn, double tt, std::int32_t s,
                    const std::int32_t* f, std::span<double> fo)
  {
    const std::int32_t a = f[0], b = f[1];
    const double w = o.w, nx = o.nx, ny = o.ny;
    // Force on the node: the traction pulls it back to the bonded point.
    const double Fx = -A * (tn * nx + tt * o.tx), Fy = -A * (tn * ny + tt * o.ty);
    // Target: -(1 - xi) F, -xi F and the couple lambda n that balances the
    // moment of the pair exactly.
    const double lambda = -(o.rx * Fy - o.ry * Fx) / o.len;
    fo[2 * s] -= Fx;
    fo[2 * s + 1] -= Fy;
    fo[2 * a] -= -(1 - w) * Fx + lambda * nx;
    fo[2 * a + 1] -= -(1 - w) * Fy + lambda * ny;
    fo[2 * b] -= -w * Fx - lambda * nx;
    fo[2 * b + 1] -= -w * Fy - lambda * ny;
  }

  /// A bond whose segment was cut, or whose segment end was separated,
  /// moves to the boundary segment among the descendants of its ends that
  /// is closest to its bond point (new xi). The bonded node keeps its bond
  /// when it is separated (its copies are free).
  static void remap(BondTable& bt, const mesh::Surface& s, std::span<const double> x0,
                    std::int32_t num_old_nodes, std::span<const mesh::NodeRecipe> new_nodes)
  {
    const auto& boundary = s.segments;
    const auto nn = static_cast<std::int32_t>(x0.size() / 2);
    auto bindex = [&](std::int32_t n) -> std::int32_t
    {
      const auto it = std::lower_bound(boundary.nodes.begin(), boundary.nodes.end(), n);
      return it != boundary.nodes.end() && *it == n
                 ? static_cast<std::int32_t>(it - boundary.nodes.begin())
                 : -1;
    };
    auto is_segment = [&](std::int32_t a, std::int32_t b)
    {
      const std::int32_t i = bindex(a);
      if (i < 0)
        return false;
      for (std::int32_t k = boundary.node_offsets[i]; k < boundary.node_offsets[i + 1]; ++k)
      {
        const std::int32_t sg = boundary.node_segments[k];
        if (boundary.segments[2 * sg] == a && boundary.segments[2 * sg + 1] == b)
          return true;
      }
      return false;
    };
    std::vector<std::uint8_t> in(static_cast<std::size_t>(nn), 0);
    std::vector<std::int32_t> members;
    for (std::size_t i = 0; i < bt.size(); ++i)
    {
      std::int32_t* seg = &bt.facet[2 * i];
      const std::int32_t a = seg[0], b = seg[1];
      if (is_segment(a, b))
        continue;
      members = {a, b};
      in[a] = in[b] = 1;
      add_descendants(in, members, num_old_nodes, new_nodes);
      double& xi = bt.w[i];
      const double px = (1 - xi) * x0[2 * a] + xi * x0[2 * b];
      const double py = (1 - xi) * x0[2 * a + 1] + xi * x0[2 * b + 1];
      double best = std::numeric_limits<double>::infinity();
      for (const std::int32_t m : members)
      {
        const std::int32_t bi = bindex(m);
        if (bi < 0)
          continue;
        for (std::int32_t k = boundary.node_offsets[bi]; k < boundary.node_offsets[bi + 1]; ++k)
        {
          const std::int32_t sg = boundary.node_segments[k];
          const std::int32_t sa = boundary.segments[2 * sg], sb = boundary.segments[2 * sg + 1];
          if (!in[sa] || !in[sb])
            continue;
          const double ex = x0[2 * sb] - x0[2 * sa], ey = x0[2 * sb + 1] - x0[2 * sa + 1];
          const double l2 = ex * ex + ey * ey;
          const double t =
              std::clamp(((px - x0[2 * sa]) * ex + (py - x0[2 * sa + 1]) * ey) / l2, 0.0, 1.0);
          const double d = std::hypot(x0[2 * sa] + t * ex - px, x0[2 * sa + 1] + t * ey - py);
          if (d < best)
            best = d, seg[0] = sa, seg[1] = sb, xi = t;
        }
      }
      for (const std::int32_t m : members)
        in[m] = 0;
    }
  }
};

// ---------------------------------------------------------------------------
// 3D: node to face triangle

template <> struct Traits<3>
{
  static constexpr int face_nodes = 4;
  static constexpr bool bin_by_box = true;
  static constexpr bool bodies_in_turn = true;

  static const double* P(std::span<const double> x0, std::int32_t n)
  {
    return &x0[3 * static_cast<std::size_t>(n)];
  }
  static double dist(std::span<const double> x0, std::int32_t a, std::int32_t b)
  {
    double s = 0;
    for (int d = 0; d < 3; ++d)
      s += (P(x0, a)[d] - P(x0, b)[d]) * (P(x0, a)[d] - P(x0, b)[d]);
    return std::sqrt(s);
  }
  /// The triangles of boundary face q (4 nodes, -1 ends a triangle): a
  /// quadrilateral is cut along its shorter diagonal, as in contact.
  template <class Out>
  static void triangulate(std::span<const double> x0, const std::int32_t* q, Out&& out)
  {
    if (q[3] < 0)
      out(q[0], q[1], q[2]);
    else if (dist(x0, q[0], q[2]) <= dist(x0, q[1], q[3]))
      out(q[0], q[1], q[2]), out(q[0], q[2], q[3]);
    else
      out(q[0], q[1], q[3]), out(q[1], q[2], q[3]);
  }

  /// The face triangles; the faces with each node's share (a third of a
  /// triangle, a quarter of a quadrilateral by its diagonals).
  static SurfaceFacets facets(const mesh::Surface& s, std::span<const double> x0)
  {
    using geometry::cross3, geometry::dot3;
    const auto& bd = s.faces;
    SurfaceFacets sf;
    sf.nodes = bd.nodes;
    sf.faces = bd.faces;
    sf.share.resize(static_cast<std::size_t>(bd.num_faces()));
    for (std::int32_t f = 0; f < bd.num_faces(); ++f)
    {
      const std::int32_t* q = &bd.faces[4 * static_cast<std::size_t>(f)];
      triangulate(x0, q,
                  [&](std::int32_t a, std::int32_t b, std::int32_t c) {
                    sf.facets.insert(sf.facets.end(), {a, b, c});
                  });
      const int nv = q[3] < 0 ? 3 : 4;
      double d1[3], d2[3], cr[3];
      for (int d = 0; d < 3; ++d)
      {
        d1[d] = P(x0, q[nv == 3 ? 1 : 2])[d] - P(x0, q[0])[d];
        d2[d] = nv == 3 ? P(x0, q[2])[d] - P(x0, q[0])[d] : P(x0, q[3])[d] - P(x0, q[1])[d];
      }
      cross3(d1, d2, cr);
      sf.share[f] = 0.5 * std::sqrt(dot3(cr, cr)) / nv;
    }
    return sf;
  }

  static double extent(const std::int32_t* t, std::span<const double> x0)
  {
    double ext = 0;
    for (int d = 0; d < 3; ++d)
    {
      const double a = P(x0, t[0])[d], b = P(x0, t[1])[d], c = P(x0, t[2])[d];
      ext = std::max(ext, std::max({a, b, c}) - std::min({a, b, c}));
    }
    return ext;
  }

  /// Per node: the angle-weighted mean of its faces' outward normals.
  static std::vector<double> node_normals(const mesh::Surface& s, std::span<const double> x0,
                                          std::int32_t nn)
  {
    using geometry::cross3, geometry::dot3;
    const auto& bd = s.faces;
    std::vector<double> nrm(3 * static_cast<std::size_t>(nn), 0.0);
    for (std::int32_t f = 0; f < bd.num_faces(); ++f)
    {
      const std::int32_t* q = &bd.faces[4 * static_cast<std::size_t>(f)];
      const int nv = q[3] < 0 ? 3 : 4;
      for (int j = 0; j < nv; ++j)
      {
        const std::int32_t c = q[j], next = q[(j + 1) % nv], prev = q[(j + nv - 1) % nv];
        double en[3], ep[3], cn[3];
        for (int d = 0; d < 3; ++d)
          en[d] = P(x0, next)[d] - P(x0, c)[d], ep[d] = P(x0, prev)[d] - P(x0, c)[d];
        cross3(en, ep, cn);
        const double sn = std::sqrt(dot3(cn, cn));
        if (!(sn > 0))
          continue;
        const double angle = std::atan2(sn, dot3(en, ep));
        for (int d = 0; d < 3; ++d)
          nrm[3 * static_cast<std::size_t>(c) + d] += angle * cn[d] / sn;
      }
    }
    for (const std::int32_t n : bd.nodes)
    {
      double* v = &nrm[3 * static_cast<std::size_t>(n)];
      const double l = std::sqrt(dot3(v, v));
      if (l > 0)
        for (int d = 0; d < 3; ++d)
          v[d] /= l;
    }
    return nrm;
  }

  /// The node p against triangle t: its projection inside (barycentric
  /// coordinates within a relative 1e-6, so that a node on an edge of the
  /// other mesh still projects inside), facing. The weights as found (not
  /// clamped onto the triangle): the bonded point is the foot of the normal
  /// at t = 0, so that a rigid motion leaves no tangential opening.
  static Candidate<3> project(std::span<const double> x0, const double* p, const std::int32_t* t,
                              const double* nrm)
  {
    constexpr double inside_tolerance = 1e-6;
    const geometry::TriGeo g = geometry::project(p, P(x0, t[0]), P(x0, t[1]), P(x0, t[2]));
    if (!g.ok)
      return {};
    if (!(g.b1 >= -inside_tolerance && g.b2 >= -inside_tolerance &&
          1 - g.b1 - g.b2 >= -inside_tolerance))
      return {};
    if (geometry::dot3(g.n, nrm) > -0.5)
      return {}; // the triangle does not face the node
    return {true, g.g, {g.b1, g.b2}};
  }

  /// A bond at the current positions: the node against the bonded material
  /// point of the triangle, split along the current normal n and in its
  /// plane (rt).
  struct Opening
  {
    double dn, dt; ///< normal opening, magnitude of the tangential opening
    double n[3], e1[3], e2[3], rt[3], rn, w1, w2;
  };

  static Opening open(std::span<const double> x0, std::span<const double> u, std::int32_t s,
                      const std::int32_t* tn, const double* wt, double gn0)
  {
    using geometry::cross3, geometry::dot3;
    auto Xn = [&](std::int32_t n, double* out)
    {
      for (int d = 0; d < 3; ++d)
        out[d] = x0[3 * static_cast<std::size_t>(n) + d] + u[3 * static_cast<std::size_t>(n) + d];
    };
    Opening o;
    double xs[3], xa[3], xb[3], xc[3];
    Xn(s, xs);
    Xn(tn[0], xa);
    Xn(tn[1], xb);
    Xn(tn[2], xc);
    for (int d = 0; d < 3; ++d)
      o.e1[d] = xb[d] - xa[d], o.e2[d] = xc[d] - xa[d];
    cross3(o.e1, o.e2, o.n);
    const double two_area = std::sqrt(dot3(o.n, o.n));
    for (double& v : o.n)
      v /= two_area;
    o.w1 = wt[0], o.w2 = wt[1];
    double r[3];
    for (int d = 0; d < 3; ++d)
      r[d] = xs[d] - (xa[d] + o.w1 * o.e1[d] + o.w2 * o.e2[d]);
    o.rn = dot3(r, o.n);
    for (int d = 0; d < 3; ++d)
      o.rt[d] = r[d] - o.rn * o.n[d];
    o.dn = o.rn - gn0;
    o.dt = std::sqrt(dot3(o.rt, o.rt));
    return o;
  }

  static void apply(const Opening& o, double A, double tnrm, double ttan, std::int32_t s,
                    const std::int32_t* tn, std::span<double> f)
  {
    using geometry::dot3;
    const double* n = o.n;
    const double N[3] = {1 - o.w1 - o.w2, o.w1, o.w2};
    // Force on the node: the traction pulls it back to the bonded point,
    // the shear part along the tangential opening (none when it is zero).
    const double ts = o.dt > 0 ? ttan / o.dt : 0.0;
    double F[3];
    for (int d = 0; d < 3; ++d)
      F[d] = -A * (tnrm * n[d] + ts * o.rt[d]);
    // The triangle takes -F at the bonded point (weights N) plus normal
    // forces lambda_a n with sum 0 and sum lambda_a x_a = V = rn F_t - F_n r_t,
    // which cancel the moment of the pair about the in-plane axes. The
    // moment about n, r_t x F_t, is zero: F_t is parallel to r_t. So linear
    // and angular momentum are conserved exactly.
    const double Fn = dot3(F, n);
    double V[3];
    for (int d = 0; d < 3; ++d)
      V[d] = o.rn * (F[d] - Fn * n[d]) - Fn * o.rt[d];
    const double a11 = dot3(o.e1, o.e1), a12 = dot3(o.e1, o.e2), a22 = dot3(o.e2, o.e2);
    const double r1 = dot3(V, o.e1), r2 = dot3(V, o.e2), det = a11 * a22 - a12 * a12;
    const double l1 = (a22 * r1 - a12 * r2) / det, l2 = (a11 * r2 - a12 * r1) / det;
    const double lam[3] = {-l1 - l2, l1, l2};
    for (int d = 0; d < 3; ++d)
    {
      f[3 * static_cast<std::size_t>(s) + d] -= F[d];
      for (int j = 0; j < 3; ++j)
        f[3 * static_cast<std::size_t>(tn[j]) + d] -= -N[j] * F[d] + lam[j] * n[d];
    }
  }

  /// A bonded triangle whose nodes were separated moves to the boundary
  /// triangle of the same origin (a cut one to the descendant that holds
  /// its bonded point); a bonded node with copies shares its bond with them
  /// by the area of the faces each keeps on the interface side.
  static void remap(BondTable& bt, const mesh::Surface& s, std::span<const double> x0,
                    std::int32_t num_old_nodes, std::span<const mesh::NodeRecipe> new_nodes)
  {
    using geometry::cross3, geometry::dot3, geometry::TriGeo;
    const auto nn = static_cast<std::int32_t>(x0.size() / 3);
    std::vector<std::int32_t> origin(static_cast<std::size_t>(nn));
    std::iota(origin.begin(), origin.begin() + num_old_nodes, 0);
    // A copy's origin is its node's; a node inserted on an edge is its own.
    for (std::size_t k = 0; k < new_nodes.size(); ++k)
      origin[num_old_nodes + k] = new_nodes[k].copy()
                                      ? origin[new_nodes[k].a]
                                      : num_old_nodes + static_cast<std::int32_t>(k);
    auto normal = [&](const std::int32_t* t, double* n)
    {
      double e1[3], e2[3];
      for (int d = 0; d < 3; ++d)
        e1[d] = P(x0, t[1])[d] - P(x0, t[0])[d], e2[d] = P(x0, t[2])[d] - P(x0, t[0])[d];
      cross3(e1, e2, n);
      const double l = std::sqrt(dot3(n, n));
      for (int d = 0; d < 3; ++d)
        n[d] /= l;
      return 0.5 * l;
    };
    // The boundary triangles (as build cuts them) by the sorted origins of
    // their nodes; per node, its share of the boundary triangles (a third of
    // the triangle's area) with their normals.
    struct Tri
    {
      std::int32_t n[3];
    };
    auto key = [&](const std::int32_t* t)
    {
      std::array<std::int32_t, 3> k{origin[t[0]], origin[t[1]], origin[t[2]]};
      std::sort(k.begin(), k.end());
      return (static_cast<std::uint64_t>(k[0]) * 2654435761ULL) ^
             (static_cast<std::uint64_t>(k[1]) * 40503ULL << 20) ^ static_cast<std::uint64_t>(k[2]);
    };
    std::unordered_multimap<std::uint64_t, Tri> by_origin;
    std::vector<Tri> all;
    for (std::int32_t f = 0; f < s.faces.num_faces(); ++f)
      triangulate(x0, &s.faces.faces[4 * static_cast<std::size_t>(f)],
                  [&](std::int32_t a, std::int32_t b, std::int32_t c) {
                    all.push_back({{a, b, c}});
                  });
    for (const auto& t : all)
      by_origin.emplace(key(t.n), t);
    // Boundary triangles by node (CSR).
    std::vector<std::int32_t> tri_off(static_cast<std::size_t>(nn) + 1, 0), tri_of;
    for (const auto& t : all)
      for (auto n : t.n)
        ++tri_off[n + 1];
    std::partial_sum(tri_off.begin(), tri_off.end(), tri_off.begin());
    tri_of.resize(tri_off.back());
    {
      std::vector<std::int32_t> fill(tri_off.begin(), tri_off.end() - 1);
      for (std::size_t t = 0; t < all.size(); ++t)
        for (auto n : all[t].n)
          tri_of[fill[n]++] = static_cast<std::int32_t>(t);
    }
    std::vector<std::uint8_t> in(static_cast<std::size_t>(nn), 0);
    std::vector<std::int32_t> members;
    // Bonded triangles whose nodes changed.
    for (std::size_t i = 0; i < bt.size(); ++i)
    {
      std::int32_t* tn = &bt.facet[3 * i];
      double n0[3];
      normal(tn, n0);
      const auto range = by_origin.equal_range(key(tn));
      bool same = false;
      const Tri* pick = nullptr;
      for (auto it = range.first; it != range.second; ++it)
      {
        const auto& t = it->second;
        const std::int32_t ot[3] = {origin[t.n[0]], origin[t.n[1]], origin[t.n[2]]};
        const std::int32_t on[3] = {origin[tn[0]], origin[tn[1]], origin[tn[2]]};
        if (!std::is_permutation(ot, ot + 3, on))
          continue; // a collision of the key
        double n1[3];
        normal(t.n, n1);
        if (dot3(n0, n1) < 0.5)
          continue;
        same = same || (std::is_permutation(t.n, t.n + 3, tn));
        if (!pick)
          pick = &t;
      }
      if (same)
        continue;
      if (!pick)
      {
        // The triangle was cut (split wedges): the bond goes to the boundary
        // triangle among its descendants that holds its bonded point, with
        // the weights of that point there.
        members.assign(tn, tn + 3);
        for (const std::int32_t m : members)
          in[m] = 1;
        add_descendants(in, members, num_old_nodes, new_nodes);
        const double w1 = bt.w[2 * i], w2 = bt.w[2 * i + 1];
        double pt[3];
        for (int d = 0; d < 3; ++d)
          pt[d] = (1 - w1 - w2) * P(x0, tn[0])[d] + w1 * P(x0, tn[1])[d] + w2 * P(x0, tn[2])[d];
        double best = std::numeric_limits<double>::infinity();
        std::int32_t best_t = -1;
        double bw1 = 0, bw2 = 0;
        for (const std::int32_t m : members)
          for (std::int32_t q = tri_off[m]; q < tri_off[m + 1]; ++q)
          {
            const auto& t = all[tri_of[q]];
            if (!in[t.n[0]] || !in[t.n[1]] || !in[t.n[2]])
              continue;
            double n1[3];
            normal(t.n, n1);
            if (dot3(n0, n1) < 0.5)
              continue;
            const TriGeo g = geometry::project(pt, P(x0, t.n[0]), P(x0, t.n[1]), P(x0, t.n[2]));
            if (!g.ok)
              continue;
            // Outside by how much (0 inside), then the distance off the plane.
            const double out = std::max({0.0, -g.b1, -g.b2, g.b1 + g.b2 - 1});
            const double score = out + 1e-3 * std::abs(g.g);
            if (score < best)
              best = score, best_t = tri_of[q], bw1 = g.b1, bw2 = g.b2;
          }
        for (const std::int32_t m : members)
          in[m] = 0;
        if (best_t >= 0)
        {
          std::copy(all[best_t].n, all[best_t].n + 3, tn);
          bt.w[2 * i] = bw1, bt.w[2 * i + 1] = bw2;
        }
        continue;
      }
      // Same orientation: the node of each origin in turn (weights unchanged).
      std::int32_t out[3];
      for (int j = 0; j < 3; ++j)
        for (int l = 0; l < 3; ++l)
          if (origin[pick->n[l]] == origin[tn[j]])
            out[j] = pick->n[l];
      std::copy(out, out + 3, tn);
    }
    // Bonded nodes with copies: the bond shared by tributary area on the
    // interface side (boundary triangles facing the bonded triangle).
    std::vector<std::vector<std::int32_t>> copies_of(static_cast<std::size_t>(num_old_nodes));
    bool any = false;
    for (std::size_t k = 0; k < new_nodes.size(); ++k)
      if (origin[num_old_nodes + k] < num_old_nodes)
      {
        copies_of[origin[num_old_nodes + k]].push_back(num_old_nodes +
                                                       static_cast<std::int32_t>(k));
        any = true;
      }
    if (!any)
      return;
    auto share = [&](std::int32_t m, const double* facing)
    {
      double a = 0;
      for (std::int32_t q = tri_off[m]; q < tri_off[m + 1]; ++q)
      {
        double nt[3];
        const double area = normal(all[tri_of[q]].n, nt);
        if (dot3(nt, facing) < -0.5)
          a += area / 3;
      }
      return a;
    };
    const std::size_t nb0 = bt.size();
    for (std::size_t i = 0; i < nb0; ++i)
    {
      const std::int32_t n = bt.node[i];
      if (n >= num_old_nodes || copies_of[n].empty())
        continue;
      double facing[3];
      normal(&bt.facet[3 * i], facing);
      double total = share(n, facing);
      std::vector<double> part;
      for (auto m : copies_of[n])
        part.push_back(share(m, facing)), total += part.back();
      if (!(total > 0))
        continue;
      const double a0 = bt.area[i];
      bt.area[i] = a0 * share(n, facing) / total;
      for (std::size_t j = 0; j < copies_of[n].size(); ++j)
        if (part[j] > 0)
          bt.append_copy(3, i, copies_of[n][j], a0 * part[j] / total);
    }
  }
};

} // namespace fdem::contact::bond_geometry
