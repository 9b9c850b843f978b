#include "contact/penalty_contact_3d.h"

#include "contact/triangle_geometry.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

namespace fdem::contact
{

namespace
{
using geometry::cross3;
using geometry::dot3;
using geometry::project;
using geometry::TriGeo;

/// Squared distance from p to the triangle abc (closest point by regions,
/// after Ericson, Real-Time Collision Detection, 5.1.5).
double point_triangle_d2(const double* p, const double* a, const double* b, const double* c)
{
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

/// Spread the low 21 bits of v over every third bit (3D Morton code).
inline std::uint64_t spread3(std::uint64_t v)
{
  v &= 0x1fffffULL;
  v = (v | (v << 32)) & 0x1f00000000ffffULL;
  v = (v | (v << 16)) & 0x1f0000ff0000ffULL;
  v = (v | (v << 8)) & 0x100f00f00f00f00fULL;
  v = (v | (v << 4)) & 0x10c30c30c30c30c3ULL;
  v = (v | (v << 2)) & 0x1249249249249249ULL;
  return v;
}

inline std::uint64_t cell_hash(std::int64_t ix, std::int64_t iy, std::int64_t iz,
                               std::uint64_t mask)
{
  return (spread3(static_cast<std::uint64_t>(ix)) | (spread3(static_cast<std::uint64_t>(iy)) << 1) |
          (spread3(static_cast<std::uint64_t>(iz)) << 2)) &
         mask;
}

inline bool inside(double b1, double b2, double tol)
{
  return b1 >= -tol && b2 >= -tol && 1 - b1 - b2 >= -tol;
}
} // namespace

void PenaltyContact3D::build(const mesh::BoundaryFaces& boundary,
                             std::span<const std::int32_t> node_body, std::span<const double> x0,
                             int num_bodies, std::vector<ContactLaw> laws,
                             std::vector<std::int32_t> pair_law, std::span<const double> u)
{
  laws_ = std::move(laws);
  pair_law_ = std::move(pair_law);
  num_bodies_ = num_bodies;
  // Contacts in force (a rebuild during the run): by mesh node and the
  // sorted nodes of their triangle.
  struct Carried
  {
    std::int32_t node;
    std::array<std::int32_t, 3> tri;
    double tau[3];
  };
  std::vector<Carried> carried;
  if (!u.empty())
    for (std::size_t i = 0; i < contact_tri_.size(); ++i)
      if (const std::int32_t t = contact_tri_[i]; t >= 0)
        carried.push_back(
            {node_[i],
             {tri_[3 * t], tri_[3 * t + 1], tri_[3 * t + 2]},
             {contact_tau_[3 * i], contact_tau_[3 * i + 1], contact_tau_[3 * i + 2]}});
  std::vector<std::uint8_t> takes_part(num_bodies, 0);
  for (int a = 0; a < num_bodies; ++a)
    for (int b = 0; b < num_bodies; ++b)
      if (pair_law_[a * num_bodies + b] >= 0)
        takes_part[a] = takes_part[b] = 1;
  auto P = [&](std::int32_t n) { return &x0[3 * static_cast<std::size_t>(n)]; };
  auto dist = [&](std::int32_t a, std::int32_t b)
  {
    double s = 0;
    for (int d = 0; d < 3; ++d)
      s += (P(a)[d] - P(b)[d]) * (P(a)[d] - P(b)[d]);
    return std::sqrt(s);
  };
  tri_.clear();
  tri_body_.clear();
  std::vector<std::int32_t> face_nodes;
  std::vector<double> face_area;
  for (std::int32_t f = 0; f < boundary.num_faces(); ++f)
  {
    const std::int32_t* q = &boundary.faces[4 * static_cast<std::size_t>(f)];
    if (!takes_part[node_body[q[0]]])
      continue;
    const std::int32_t b = node_body[q[0]];
    if (q[3] < 0)
    {
      tri_.insert(tri_.end(), {q[0], q[1], q[2]});
      tri_body_.push_back(b);
    }
    else
    {
      // Two triangles across the shorter diagonal.
      if (dist(q[0], q[2]) <= dist(q[1], q[3]))
        tri_.insert(tri_.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
      else
        tri_.insert(tri_.end(), {q[0], q[1], q[3], q[1], q[2], q[3]});
      tri_body_.insert(tri_body_.end(), {b, b});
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
    cross3(d1, d2, cr);
    const double area = 0.5 * std::sqrt(dot3(cr, cr));
    for (int j = 0; j < nv; ++j)
    {
      face_nodes.push_back(q[j]);
      face_area.push_back(area / nv);
    }
  }
  node_ = tri_;
  std::sort(node_.begin(), node_.end());
  node_.erase(std::unique(node_.begin(), node_.end()), node_.end());
  const auto nb = static_cast<std::int32_t>(node_.size());
  auto index_of = [&](std::int32_t n)
  {
    return static_cast<std::int32_t>(std::lower_bound(node_.begin(), node_.end(), n) -
                                     node_.begin());
  };
  node_body_.resize(nb);
  node_area_.assign(nb, 0.0);
  node_law_alpha_.assign(nb, 0.0);
  for (std::size_t k = 0; k < face_nodes.size(); ++k)
    node_area_[index_of(face_nodes[k])] += face_area[k];
  const auto nt = static_cast<std::int32_t>(tri_body_.size());
  tri_bidx_.resize(tri_.size());
  node_tri_off_.assign(nb + 1, 0);
  max_edge_ = 0;
  double sum_edge = 0;
  for (std::int32_t t = 0; t < nt; ++t)
    for (int j = 0; j < 3; ++j)
    {
      tri_bidx_[3 * t + j] = index_of(tri_[3 * t + j]);
      ++node_tri_off_[tri_bidx_[3 * t + j] + 1];
      const double e = dist(tri_[3 * t + j], tri_[3 * t + (j + 1) % 3]);
      max_edge_ = std::max(max_edge_, e);
      sum_edge += e;
    }
  std::partial_sum(node_tri_off_.begin(), node_tri_off_.end(), node_tri_off_.begin());
  node_tri_.resize(node_tri_off_.back());
  {
    std::vector<std::int32_t> fill(node_tri_off_.begin(), node_tri_off_.end() - 1);
    for (std::int32_t t = 0; t < nt; ++t)
      for (int j = 0; j < 3; ++j)
        node_tri_[fill[tri_bidx_[3 * t + j]]++] = t;
  }
  for (std::int32_t i = 0; i < nb; ++i)
  {
    node_body_[i] = node_body[node_[i]];
    for (int b = 0; b < num_bodies; ++b)
    {
      const std::int32_t l = pair_law_[node_body_[i] * num_bodies + b];
      if (l >= 0)
        node_law_alpha_[i] =
            std::max({node_law_alpha_[i], laws_[l].normal_penalty, laws_[l].tangential_penalty});
    }
  }
  x_prev_.resize(3 * static_cast<std::size_t>(nb));
  for (std::int32_t j = 0; j < nb; ++j)
    for (int d = 0; d < 3; ++d)
      x_prev_[3 * j + d] = x0[3 * node_[j] + d] + (u.empty() ? 0.0 : u[3 * node_[j] + d]);
  first_call_ = u.empty();
  skin_ = nt > 0 ? 0.5 * sum_edge / (3.0 * nt) : 0;
  cand_node_.clear();
  cand_tri_.clear();
  contact_tri_.assign(nb, -1);
  contact_tau_.assign(3 * static_cast<std::size_t>(nb), 0.0);
  if (!carried.empty())
  {
    std::map<std::array<std::int32_t, 3>, std::int32_t> tri_of;
    for (std::int32_t t = 0; t < nt; ++t)
    {
      std::array<std::int32_t, 3> k{tri_[3 * t], tri_[3 * t + 1], tri_[3 * t + 2]};
      std::sort(k.begin(), k.end());
      tri_of[k] = t;
    }
    for (const auto& c : carried)
    {
      auto k = c.tri;
      std::sort(k.begin(), k.end());
      const auto it = tri_of.find(k);
      const auto jt = std::lower_bound(node_.begin(), node_.end(), c.node);
      if (it == tri_of.end() || jt == node_.end() || *jt != c.node)
        continue;
      const auto i = static_cast<std::size_t>(jt - node_.begin());
      contact_tri_[i] = it->second;
      for (int d = 0; d < 3; ++d)
        contact_tau_[3 * i + d] = c.tau[d];
    }
  }
  built_ = false;
}

void PenaltyContact3D::rebuild(std::span<const double> x0, std::span<const double> u)
{
  ++stats_.rebuilds;
  const auto nb = static_cast<std::int32_t>(node_.size());
  const auto nt = static_cast<std::int32_t>(tri_body_.size());
  x_build_.resize(3 * static_cast<std::size_t>(nb));
  for (std::int32_t i = 0; i < nb; ++i)
    for (int d = 0; d < 3; ++d)
      x_build_[3 * i + d] = x0[3 * node_[i] + d] + u[3 * node_[i] + d];
  auto Xb = [&](std::int32_t bidx) { return &x_build_[3 * static_cast<std::size_t>(bidx)]; };
  // Bin the triangles' boxes, grown by the skin, on a hashed grid of cells
  // at least as large as a box (counting sort: linear in the boundary).
  // Cells as large as the largest grown box (so that a box overlaps at
  // most 2 cells along each axis).
  double ext = 0;
  for (std::int32_t t = 0; t < nt; ++t)
    for (int d = 0; d < 3; ++d)
    {
      const double a = Xb(tri_bidx_[3 * t])[d], b = Xb(tri_bidx_[3 * t + 1])[d],
                   c = Xb(tri_bidx_[3 * t + 2])[d];
      ext = std::max(ext, std::max({a, b, c}) - std::min({a, b, c}));
    }
  const double h = ext + 2 * skin_;
  double lo[3] = {1e300, 1e300, 1e300};
  for (std::int32_t i = 0; i < nb; ++i)
    for (int d = 0; d < 3; ++d)
      lo[d] = std::min(lo[d], x_build_[3 * i + d]);
  for (double& v : lo)
    v -= 2 * skin_ + h;
  // About two buckets per boundary node: an occupied cell holds several
  // nodes, so collisions are rare and only add candidates the box test drops.
  std::size_t table = 16;
  while (table < 2 * static_cast<std::size_t>(nb))
    table *= 2;
  const std::uint64_t mask = table - 1;
  auto cell = [&](double v, int d)
  { return static_cast<std::int64_t>(std::floor((v - lo[d]) / h)); };
  // Each triangle's box grown by the skin (6 floats per triangle, rounded
  // outwards below): the cheap test before the exact distance; and the
  // range of grid cells it overlaps (at most 2 per axis).
  box_.resize(6 * static_cast<std::size_t>(nt));
  for (std::int32_t t = 0; t < nt; ++t)
    for (int d = 0; d < 3; ++d)
    {
      double a = 1e300, b = -1e300;
      for (int j = 0; j < 3; ++j)
      {
        const double v = Xb(tri_bidx_[3 * t + j])[d];
        a = std::min(a, v);
        b = std::max(b, v);
      }
      box_[6 * t + d] = std::nextafter(static_cast<float>(a - skin_), -1e30f);
      box_[6 * t + 3 + d] = std::nextafter(static_cast<float>(b + skin_), 1e30f);
    }
  // Counting sort in two passes over the triangles (count, then place): the
  // table holds only triangle indices.
  bucket_off_.assign(table + 1, 0);
  // The cells a triangle's box overlaps, from its stored (float) box: the
  // same in both passes.
  auto for_cells = [&](std::int32_t t, auto&& fn)
  {
    const float* bx = &box_[6 * static_cast<std::size_t>(t)];
    std::int64_t r[6];
    for (int d = 0; d < 3; ++d)
    {
      r[d] = cell(static_cast<double>(bx[d]), d);
      r[3 + d] = cell(static_cast<double>(bx[3 + d]), d);
    }
    for (auto ix = r[0]; ix <= r[3]; ++ix)
      for (auto iy = r[1]; iy <= r[4]; ++iy)
        for (auto iz = r[2]; iz <= r[5]; ++iz)
          fn(cell_hash(ix, iy, iz, mask));
  };
  for (std::int32_t t = 0; t < nt; ++t)
    for_cells(t, [&](std::uint64_t k) { ++bucket_off_[k + 1]; });
  std::partial_sum(bucket_off_.begin(), bucket_off_.end(), bucket_off_.begin());
  bucket_tri_.resize(bucket_off_.back());
  fill_.assign(bucket_off_.begin(), bucket_off_.end() - 1);
  for (std::int32_t t = 0; t < nt; ++t)
    for_cells(t, [&](std::uint64_t k) { bucket_tri_[fill_[k]++] = t; });

  new_node_.clear();
  new_tri_.clear();
  const double skin2 = skin_ * skin_;
  for (std::int32_t i = 0; i < nb; ++i)
  {
    const double* p = Xb(i);
    const auto key = cell_hash(cell(p[0], 0), cell(p[1], 1), cell(p[2], 2), mask);
    local_.clear();
    // The float boxes are rounded outwards (one ulp) and compared with the
    // point in double: a coarse filter that never drops a pair within the skin.
    for (std::int32_t k = bucket_off_[key]; k < bucket_off_[key + 1]; ++k)
    {
      const std::int32_t t = bucket_tri_[k];
      const float* bx = &box_[6 * static_cast<std::size_t>(t)];
      auto D = [](float v) { return static_cast<double>(v); };
      if (p[0] < D(bx[0]) || p[0] > D(bx[3]) || p[1] < D(bx[1]) || p[1] > D(bx[4]) ||
          p[2] < D(bx[2]) || p[2] > D(bx[5]))
        continue;
      if (pair_law_[node_body_[i] * num_bodies_ + tri_body_[t]] < 0)
        continue;
      const std::int32_t* bi = &tri_bidx_[3 * t];
      if (bi[0] == i || bi[1] == i || bi[2] == i)
        continue;
      if (point_triangle_d2(p, Xb(bi[0]), Xb(bi[1]), Xb(bi[2])) > skin2)
        continue;
      local_.push_back(t);
    }
    std::sort(local_.begin(), local_.end());
    local_.erase(std::unique(local_.begin(), local_.end()), local_.end());
    for (auto t : local_)
    {
      new_node_.push_back(i);
      new_tri_.push_back(t);
    }
  }
  cand_node_.swap(new_node_);
  cand_tri_.swap(new_tri_);
  stats_.candidates = static_cast<std::int64_t>(cand_node_.size());
  built_ = true;
}

double PenaltyContact3D::add_forces(std::span<const double> x0, std::span<const double> u,
                                    std::span<double> f, double& dissipated)
{
  if (tri_.empty())
    return 0;
  const auto nb = static_cast<std::int32_t>(node_.size());
  auto Xn = [&](std::int32_t n, double* out)
  {
    for (int d = 0; d < 3; ++d)
      out[d] = x0[3 * static_cast<std::size_t>(n) + d] + u[3 * static_cast<std::size_t>(n) + d];
  };
  bool stale = !built_;
  if (!stale)
  {
    const double lim2 = 0.25 * skin_ * skin_;
    for (std::int32_t i = 0; i < nb && !stale; ++i)
    {
      double p[3], d2 = 0;
      Xn(node_[i], p);
      for (int d = 0; d < 3; ++d)
        d2 += (p[d] - x_build_[3 * i + d]) * (p[d] - x_build_[3 * i + d]);
      stale = d2 > lim2;
    }
  }
  if (stale)
    rebuild(x0, u);

  double energy = 0;
  std::int64_t active = 0;
  const std::size_t nk = cand_node_.size();
  std::size_t k0 = 0;
  // The same rules as in 2D (penalty_contact.cpp): a contact goes on while
  // the node stays behind its triangle and projects onto it; sliding off, it
  // passes to a neighbouring triangle that continues the surface smoothly
  // (normals within 30 degrees); a new contact needs a crossing during the
  // step, inside the triangle (the first crossed wins).
  while (k0 < nk)
  {
    const std::int32_t i = cand_node_[k0];
    std::size_t k1 = k0;
    while (k1 < nk && cand_node_[k1] == i)
      ++k1;
    const std::int32_t ns = node_[i];
    if (static_cast<std::size_t>(ns) < excluded_.size() && excluded_[ns])
    {
      contact_tri_[i] = -1;
      k0 = k1;
      continue;
    }
    double xs[3];
    Xn(ns, xs);
    const double* xs_p = &x_prev_[3 * static_cast<std::size_t>(i)];
    struct Geo
    {
      TriGeo now, prev;
    };
    auto geometry_of = [&](std::int32_t t)
    {
      double a[3], b[3], c[3];
      Xn(tri_[3 * t], a);
      Xn(tri_[3 * t + 1], b);
      Xn(tri_[3 * t + 2], c);
      Geo q;
      q.now = project(xs, a, b, c);
      const std::int32_t* bi = &tri_bidx_[3 * t];
      q.prev = project(xs_p, &x_prev_[3 * static_cast<std::size_t>(bi[0])],
                       &x_prev_[3 * static_cast<std::size_t>(bi[1])],
                       &x_prev_[3 * static_cast<std::size_t>(bi[2])]);
      return q;
    };
    auto geometry = [&](std::size_t k) { return geometry_of(cand_tri_[k]); };
    constexpr double slide_tolerance = 1e-3;
    auto behind = [&](const TriGeo& q) {
      return q.ok && q.g < -1e-12 * q.h && q.g > -0.5 * q.h && inside(q.b1, q.b2, slide_tolerance);
    };
    // The contact of the previous step (its triangle), and the one chosen
    // now: a triangle index, -1 for none.
    const std::int32_t tp = contact_tri_[i];
    std::int32_t best = -1;
    double tau_old[3] = {0, 0, 0};
    double start[2] = {0, 0}; // barycentric coordinates where the slip of this step starts
    Geo q{};
    if (tp >= 0)
    {
      const Geo qp = geometry_of(tp);
      if (behind(qp.now))
        best = tp, q = qp;
      else
      {
        double best_depth = std::numeric_limits<double>::max();
        for (std::size_t k = k0; k < k1; ++k)
        {
          const std::int32_t tk = cand_tri_[k];
          bool adjacent = false;
          for (int a = 0; a < 3 && tk != tp; ++a)
            for (int b = 0; b < 3; ++b)
              adjacent = adjacent || tri_[3 * tk + a] == tri_[3 * tp + b];
          if (!adjacent)
            continue;
          const Geo qk = geometry(k);
          if (qk.now.ok && qp.now.ok && dot3(qk.now.n, qp.now.n) > 0.866 && behind(qk.now) &&
              -qk.now.g < best_depth)
            best = tk, q = qk, best_depth = -qk.now.g;
        }
        if (best < 0 && qp.now.ok && qp.now.g < -1e-12 * qp.now.h && qp.now.g > -0.5 * qp.now.h &&
            inside(qp.now.b1, qp.now.b2, 0.5))
          best = tp, q = qp;
      }
      if (best >= 0)
      {
        for (int d = 0; d < 3; ++d)
          tau_old[d] = contact_tau_[3 * static_cast<std::size_t>(i) + d];
        start[0] = q.prev.b1, start[1] = q.prev.b2;
      }
    }
    if (best < 0)
    {
      double first = std::numeric_limits<double>::max();
      double best_depth = std::numeric_limits<double>::max();
      for (std::size_t k = k0; k < k1; ++k)
      {
        const Geo qk = geometry(k);
        if (!behind(qk.now))
          continue;
        if (first_call_)
        {
          if (-qk.now.g < best_depth)
            best = cand_tri_[k], q = qk, best_depth = -qk.now.g, start[0] = qk.now.b1,
            start[1] = qk.now.b2;
          continue;
        }
        if (!qk.prev.ok || qk.prev.g < -1e-12 * qk.prev.h)
          continue;
        const double gp = std::max(qk.prev.g, 0.0);
        const double t = gp / (gp - qk.now.g);
        const double c1 = qk.prev.b1 + t * (qk.now.b1 - qk.prev.b1);
        const double c2 = qk.prev.b2 + t * (qk.now.b2 - qk.prev.b2);
        if (inside(c1, c2, 1e-9) && t < first)
          best = cand_tri_[k], q = qk, first = t, start[0] = qk.prev.b1, start[1] = qk.prev.b2;
      }
    }
    k0 = k1;
    contact_tri_[i] = best;
    if (best < 0)
    {
      for (int d = 0; d < 3; ++d)
        contact_tau_[3 * static_cast<std::size_t>(i) + d] = 0;
      continue;
    }
    const TriGeo& g = q.now;
    const std::int32_t t = best;
    const ContactLaw& law = laws_[pair_law_[node_body_[i] * num_bodies_ + tri_body_[t]]];
    const double A = node_area_[i];
    const double p = law.normal_penalty * (-g.g);
    double tau[3] = {0, 0, 0};
    if (law.tangential_penalty > 0)
    {
      // The traction of the previous step, turned into the current tangent
      // plane (its magnitude kept), plus the elastic slip of this step: the
      // motion of the projection over the triangle since the start point.
      const double tn = dot3(tau_old, g.n);
      double tq[3], mag_old = std::sqrt(dot3(tau_old, tau_old));
      for (int d = 0; d < 3; ++d)
        tq[d] = tau_old[d] - tn * g.n[d];
      const double mag_p = std::sqrt(dot3(tq, tq));
      if (mag_p > 0)
        for (double& v : tq)
          v *= mag_old / mag_p;
      double trial[3];
      for (int d = 0; d < 3; ++d)
        trial[d] = tq[d] + law.tangential_penalty *
                               ((g.b1 - start[0]) * g.e1[d] + (g.b2 - start[1]) * g.e2[d]);
      const double mag = std::sqrt(dot3(trial, trial));
      const double limit = law.friction * p;
      if (mag > limit)
      {
        for (int d = 0; d < 3; ++d)
          tau[d] = mag > 0 ? trial[d] * limit / mag : 0.0;
        dissipated += A * limit * (mag - limit) / law.tangential_penalty;
      }
      else
        for (int d = 0; d < 3; ++d)
          tau[d] = trial[d];
    }
    for (int d = 0; d < 3; ++d)
      contact_tau_[3 * static_cast<std::size_t>(i) + d] = tau[d];
    ++active;
    energy += A * 0.5 * p * (-g.g);
    if (law.tangential_penalty > 0)
      energy += A * 0.5 * dot3(tau, tau) / law.tangential_penalty;
    // Force on the contactor: push-out along n, friction against the slip.
    double F[3];
    for (int d = 0; d < 3; ++d)
      F[d] = A * (p * g.n[d] - tau[d]);
    // The triangle takes -F at the projection point x_p (its barycentric
    // weights; clamped onto the triangle only when the node lies beyond an
    // edge, at a convex corner) plus normal forces lambda_a n with sum 0 and
    // sum lambda_a x_a = V, chosen so that the pair has no moment: with
    // r = x_s - x_p = g n + r_t, V = g F_t - F_n r_t. Linear momentum is
    // conserved exactly, angular momentum too when x_p is the foot of the
    // normal (r_t = 0, all but the corner case, where the moment r_t x F_t
    // about n is left).
    double w1 = g.b1, w2 = g.b2;
    if (!inside(w1, w2, slide_tolerance))
    {
      w1 = std::clamp(w1, 0.0, 1.0), w2 = std::clamp(w2, 0.0, 1.0);
      if (w1 + w2 > 1)
      {
        const double s12 = w1 + w2;
        w1 /= s12, w2 /= s12;
      }
    }
    const double N[3] = {1 - w1 - w2, w1, w2};
    double rt[3];
    {
      double a0[3];
      Xn(tri_[3 * t], a0);
      for (int d = 0; d < 3; ++d)
        rt[d] = xs[d] - (a0[d] + w1 * g.e1[d] + w2 * g.e2[d]);
      const double rn = dot3(rt, g.n);
      for (int d = 0; d < 3; ++d)
        rt[d] -= rn * g.n[d];
    }
    const double Fn = dot3(F, g.n);
    double V[3];
    for (int d = 0; d < 3; ++d)
      V[d] = g.g * (F[d] - Fn * g.n[d]) - Fn * rt[d];
    const double a11 = dot3(g.e1, g.e1), a12 = dot3(g.e1, g.e2), a22 = dot3(g.e2, g.e2);
    const double r1 = dot3(V, g.e1), r2 = dot3(V, g.e2), det = a11 * a22 - a12 * a12;
    const double l1 = (a22 * r1 - a12 * r2) / det, l2 = (a11 * r2 - a12 * r1) / det;
    const double lam[3] = {-l1 - l2, l1, l2};
    for (int d = 0; d < 3; ++d)
    {
      f[3 * static_cast<std::size_t>(ns) + d] -= F[d];
      for (int j = 0; j < 3; ++j)
        f[3 * static_cast<std::size_t>(tri_[3 * t + j]) + d] -= -N[j] * F[d] + lam[j] * g.n[d];
    }
  }
  stats_.active = active;
  for (std::int32_t j = 0; j < nb; ++j)
    Xn(node_[j], &x_prev_[3 * static_cast<std::size_t>(j)]);
  first_call_ = false;
  return energy;
}

double PenaltyContact3D::max_omega_squared(std::span<const double> node_mass) const
{
  double w2 = 0;
  for (std::size_t i = 0; i < node_.size(); ++i)
    w2 = std::max(w2, 4.0 * node_law_alpha_[i] * node_area_[i] / node_mass[node_[i]]);
  return w2;
}

std::size_t PenaltyContact3D::memory_bytes() const
{
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return b(tri_) + b(tri_bidx_) + b(tri_body_) + b(node_) + b(node_body_) + b(node_area_) +
         b(node_law_alpha_) + b(node_tri_off_) + b(node_tri_) + b(cand_node_) + b(cand_tri_) +
         b(contact_tri_) + b(contact_tau_) + b(x_build_) + b(x_prev_) + b(bucket_off_) +
         b(bucket_tri_) + b(box_) + b(fill_) + b(local_) + b(new_node_) + b(new_tri_);
}

} // namespace fdem::contact
