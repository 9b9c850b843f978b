#include "contact/bonded_interface_3d.h"

#include "contact/triangle_geometry.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace fdem::contact
{

namespace
{
using geometry::cross3;
using geometry::dot3;
using geometry::project;
using geometry::TriGeo;

inline std::uint64_t cell_key(std::int64_t i, std::int64_t j, std::int64_t k)
{
  return (static_cast<std::uint64_t>(i) * 73856093ULL) ^
         (static_cast<std::uint64_t>(j) * 19349663ULL) ^
         (static_cast<std::uint64_t>(k) * 83492791ULL);
}
} // namespace

std::vector<std::int64_t> BondedInterfaces3D::build(const mesh::BoundaryFaces& boundary,
                                                    std::span<const std::int32_t> node_body,
                                                    std::span<const double> x0,
                                                    std::vector<InterfaceSpec> specs)
{
  specs_ = std::move(specs);
  dissipated_.assign(specs_.size(), 0.0);
  node_.clear(), spec_.clear(), tri_.clear(), w_.clear();
  area_.clear(), gn0_.clear(), state_.clear();
  const auto nn = static_cast<std::int32_t>(node_body.size());
  bonded_.assign(nn, 0);
  bond_count_.assign(nn, 0);
  std::vector<std::int64_t> found(specs_.size(), 0);
  initially_cracked_.assign(specs_.size(), 0);
  auto P = [&](std::int32_t n) { return &x0[3 * static_cast<std::size_t>(n)]; };
  auto dist = [&](std::int32_t a, std::int32_t b)
  {
    double s = 0;
    for (int d = 0; d < 3; ++d)
      s += (P(a)[d] - P(b)[d]) * (P(a)[d] - P(b)[d]);
    return std::sqrt(s);
  };

  // Bodies that take part in an interface.
  std::int32_t num_bodies = 0;
  for (std::int32_t n = 0; n < nn; ++n)
    num_bodies = std::max(num_bodies, node_body[n] + 1);
  for (const auto& sp : specs_)
    num_bodies = std::max({num_bodies, sp.body_a + 1, sp.body_b + 1});
  std::vector<std::uint8_t> takes_part(static_cast<std::size_t>(num_bodies), 0);
  double tol_max = 0;
  for (const auto& sp : specs_)
  {
    takes_part[sp.body_a] = takes_part[sp.body_b] = 1;
    tol_max = std::max(tol_max, sp.tolerance);
  }

  // The faces of those bodies: their triangles (quadrilaterals cut along the
  // shorter diagonal, as in contact), each node's share of the face area (a
  // third of a triangle, a quarter of a quadrilateral by its diagonals) and
  // the angle-weighted outward normal of every boundary node.
  std::vector<std::int32_t> tris, faces;
  std::vector<double> face_share;
  std::vector<double> nrm(3 * static_cast<std::size_t>(nn), 0.0);
  for (std::int32_t f = 0; f < boundary.num_faces(); ++f)
  {
    const std::int32_t* q = &boundary.faces[4 * static_cast<std::size_t>(f)];
    if (!takes_part[node_body[q[0]]])
      continue;
    const int nv = q[3] < 0 ? 3 : 4;
    if (nv == 3)
      tris.insert(tris.end(), {q[0], q[1], q[2]});
    else if (dist(q[0], q[2]) <= dist(q[1], q[3]))
      tris.insert(tris.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
    else
      tris.insert(tris.end(), {q[0], q[1], q[3], q[1], q[2], q[3]});
    double d1[3], d2[3], cr[3];
    for (int d = 0; d < 3; ++d)
    {
      d1[d] = P(q[nv == 3 ? 1 : 2])[d] - P(q[0])[d];
      d2[d] = nv == 3 ? P(q[2])[d] - P(q[0])[d] : P(q[3])[d] - P(q[1])[d];
    }
    cross3(d1, d2, cr);
    faces.push_back(f);
    face_share.push_back(0.5 * std::sqrt(dot3(cr, cr)) / nv);
    for (int j = 0; j < nv; ++j)
    {
      const std::int32_t c = q[j], next = q[(j + 1) % nv], prev = q[(j + nv - 1) % nv];
      double en[3], ep[3], cn[3];
      for (int d = 0; d < 3; ++d)
        en[d] = P(next)[d] - P(c)[d], ep[d] = P(prev)[d] - P(c)[d];
      cross3(en, ep, cn);
      const double s = std::sqrt(dot3(cn, cn));
      if (!(s > 0))
        continue;
      const double angle = std::atan2(s, dot3(en, ep));
      for (int d = 0; d < 3; ++d)
        nrm[3 * static_cast<std::size_t>(c) + d] += angle * cn[d] / s;
    }
  }
  for (const std::int32_t n : boundary.nodes)
  {
    double* v = &nrm[3 * static_cast<std::size_t>(n)];
    const double l = std::sqrt(dot3(v, v));
    if (l > 0)
      for (int d = 0; d < 3; ++d)
        v[d] /= l;
  }
  const auto nt = static_cast<std::int32_t>(tris.size() / 3);

  // Triangles binned on a hashed grid of cells at least as large as a
  // triangle's box grown by the tolerance: a triangle goes into the (at most
  // 2 x 2 x 2) cells its grown box overlaps, a node looks into its own cell.
  double ext = 0;
  for (std::int32_t t = 0; t < nt; ++t)
    for (int d = 0; d < 3; ++d)
    {
      const double a = P(tris[3 * t])[d], b = P(tris[3 * t + 1])[d], c = P(tris[3 * t + 2])[d];
      ext = std::max(ext, std::max({a, b, c}) - std::min({a, b, c}));
    }
  const double h = std::max(ext + 2 * tol_max, std::numeric_limits<double>::min());
  auto cell = [&](double v) { return static_cast<std::int64_t>(std::floor(v / h)); };
  std::unordered_map<std::uint64_t, std::vector<std::int32_t>> grid;
  for (std::int32_t t = 0; t < nt; ++t)
  {
    std::int64_t r[6];
    for (int d = 0; d < 3; ++d)
    {
      const double a = P(tris[3 * t])[d], b = P(tris[3 * t + 1])[d], c = P(tris[3 * t + 2])[d];
      r[d] = cell(std::min({a, b, c}) - tol_max);
      r[3 + d] = cell(std::max({a, b, c}) + tol_max);
    }
    for (auto ix = r[0]; ix <= r[3]; ++ix)
      for (auto iy = r[1]; iy <= r[4]; ++iy)
        for (auto iz = r[2]; iz <= r[5]; ++iz)
        {
          auto& v = grid[cell_key(ix, iy, iz)];
          if (v.empty() || v.back() != t) // hash collisions of the cells of one triangle
            v.push_back(t);
        }
  }

  // Boundary nodes grouped by body (counting sort).
  std::vector<std::int32_t> body_off(static_cast<std::size_t>(num_bodies) + 1, 0), body_nodes;
  for (const std::int32_t n : boundary.nodes)
    ++body_off[node_body[n] + 1];
  std::partial_sum(body_off.begin(), body_off.end(), body_off.begin());
  body_nodes.resize(boundary.nodes.size());
  {
    std::vector<std::int32_t> fill(body_off.begin(), body_off.end() - 1);
    for (const std::int32_t n : boundary.nodes)
      body_nodes[fill[node_body[n]]++] = n;
  }

  // Relative tolerance on the barycentric coordinates: a node on an edge of
  // the other mesh (non-matching meshes) still projects inside.
  constexpr double inside_tolerance = 1e-6;
  std::vector<std::int32_t> spec_begin(specs_.size() + 1, 0);
  for (std::size_t k = 0; k < specs_.size(); ++k)
  {
    const auto& sp = specs_[k];
    spec_begin[k] = static_cast<std::int32_t>(node_.size());
    for (const std::int32_t bn : {sp.body_a, sp.body_b})
    {
      if (bn == sp.body_b && sp.body_a == sp.body_b)
        break;
      const std::int32_t other = bn == sp.body_a ? sp.body_b : sp.body_a;
      for (std::int32_t j = body_off[bn]; j < body_off[bn + 1]; ++j)
      {
        const std::int32_t n = body_nodes[j];
        const double* p = P(n);
        const double* nv = &nrm[3 * static_cast<std::size_t>(n)];
        const auto it = grid.find(cell_key(cell(p[0]), cell(p[1]), cell(p[2])));
        if (it == grid.end())
          continue;
        double best = std::numeric_limits<double>::max(), best_w1 = 0, best_w2 = 0, best_g = 0;
        std::int32_t best_tri = -1;
        for (const std::int32_t t : it->second)
        {
          const std::int32_t* tn = &tris[3 * static_cast<std::size_t>(t)];
          if (node_body[tn[0]] != other)
            continue;
          const TriGeo g = project(p, P(tn[0]), P(tn[1]), P(tn[2]));
          if (!g.ok)
            continue;
          if (!(g.b1 >= -inside_tolerance && g.b2 >= -inside_tolerance &&
                1 - g.b1 - g.b2 >= -inside_tolerance))
            continue;
          // Only a triangle that faces the node (normals within 60 degrees
          // of opposite): not the side of a neighbour that a ply's edge
          // node touches.
          if (dot3(g.n, nv) > -0.5)
            continue;
          // Within the tolerance, on either side (meshes of neighbouring
          // plies may overlap slightly).
          const double d = std::abs(g.g);
          if (d <= sp.tolerance && d < best)
            best = d, best_tri = t, best_w1 = g.b1, best_w2 = g.b2, best_g = g.g;
        }
        if (best_tri < 0)
          continue;
        node_.push_back(n);
        tri_.insert(tri_.end(), {tris[3 * static_cast<std::size_t>(best_tri)],
                                 tris[3 * static_cast<std::size_t>(best_tri) + 1],
                                 tris[3 * static_cast<std::size_t>(best_tri) + 2]});
        // The weights as found (not clamped onto the triangle): the bonded
        // point is the foot of the normal at t = 0, so that a rigid motion
        // leaves no tangential opening.
        w_.insert(w_.end(), {best_w1, best_w2});
        spec_.push_back(static_cast<std::int32_t>(k));
        area_.push_back(0.0); // set below from the faces on the interface
        gn0_.push_back(best_g);
        CohesiveState st;
        if (std::binary_search(sp.cracked_nodes.begin(), sp.cracked_nodes.end(), n))
        {
          st.damage = 1; // an initial crack: failed from the start, dissipates nothing
          ++initially_cracked_[k];
        }
        state_.push_back(st);
        ++found[k];
      }
    }
  }
  spec_begin[specs_.size()] = static_cast<std::int32_t>(node_.size());

  // A bond's area: the node's share of the faces whose nodes are all bonded
  // across the same interface (faces that only touch the interface along an
  // edge, the sides of a ply, do not count), halved for the two passes.
  {
    std::vector<std::int32_t> node_face_off(static_cast<std::size_t>(nn) + 1, 0), node_face;
    for (const std::int32_t f : faces)
      for (int j = 0; j < 4; ++j)
        if (const std::int32_t n = boundary.faces[4 * static_cast<std::size_t>(f) + j]; n >= 0)
          ++node_face_off[n + 1];
    std::partial_sum(node_face_off.begin(), node_face_off.end(), node_face_off.begin());
    node_face.resize(node_face_off.back());
    std::vector<std::int32_t> fill(node_face_off.begin(), node_face_off.end() - 1);
    for (std::size_t i = 0; i < faces.size(); ++i)
      for (int j = 0; j < 4; ++j)
        if (const std::int32_t n = boundary.faces[4 * static_cast<std::size_t>(faces[i]) + j];
            n >= 0)
          node_face[fill[n]++] = static_cast<std::int32_t>(i);
    std::vector<std::int32_t> mark(static_cast<std::size_t>(nn), -1);
    for (std::size_t k = 0; k < specs_.size(); ++k)
    {
      const auto ks = static_cast<std::int32_t>(k);
      for (std::int32_t i = spec_begin[k]; i < spec_begin[k + 1]; ++i)
        mark[node_[i]] = ks;
      for (std::int32_t i = spec_begin[k]; i < spec_begin[k + 1]; ++i)
      {
        const std::int32_t n = node_[i];
        double a = 0;
        for (std::int32_t q = node_face_off[n]; q < node_face_off[n + 1]; ++q)
        {
          const std::int32_t fi = node_face[q];
          const std::int32_t* fn = &boundary.faces[4 * static_cast<std::size_t>(faces[fi])];
          bool all = true;
          for (int j = 0; j < 4 && all; ++j)
            all = fn[j] < 0 || mark[fn[j]] == ks;
          if (all)
            a += face_share[fi];
        }
        area_[i] = 0.5 * a;
      }
    }
  }
  for (std::size_t i = 0; i < node_.size(); ++i)
    if (state_[i].damage < 1)
      ++bond_count_[node_[i]];
  for (std::int32_t n = 0; n < nn; ++n)
    bonded_[n] = bond_count_[n] > 0;
  damage_out_.assign(node_.size(), 0.0);
  dn_out_.assign(node_.size(), 0.0);
  dt_out_.assign(node_.size(), 0.0);
  mix_out_.assign(node_.size(), 0.0);
  for (std::size_t i = 0; i < node_.size(); ++i)
    damage_out_[i] = state_[i].damage;
  stats_ = {};
  stats_.bonds = static_cast<std::int64_t>(node_.size());
  stats_.failed =
      std::accumulate(initially_cracked_.begin(), initially_cracked_.end(), std::int64_t{0});
  stats_.intact = stats_.bonds - stats_.failed;
  return found;
}

double BondedInterfaces3D::add_forces(std::span<const double> x0, std::span<const double> u,
                                      std::span<double> f, double& dissipated)
{
  auto Xn = [&](std::int32_t n, double* out)
  {
    for (int d = 0; d < 3; ++d)
      out[d] = x0[3 * static_cast<std::size_t>(n) + d] + u[3 * static_cast<std::size_t>(n) + d];
  };
  double energy = 0;
  BondStats st;
  st.bonds = static_cast<std::int64_t>(node_.size());
  for (std::size_t i = 0; i < node_.size(); ++i)
  {
    CohesiveState& cs = state_[i];
    damage_out_[i] = cs.damage;
    if (cs.damage >= 1)
    {
      ++st.failed;
      continue;
    }
    const std::int32_t s = node_[i];
    const std::int32_t* tn = &tri_[3 * i];
    double xs[3], xa[3], xb[3], xc[3];
    Xn(s, xs);
    Xn(tn[0], xa);
    Xn(tn[1], xb);
    Xn(tn[2], xc);
    double e1[3], e2[3], n[3];
    for (int d = 0; d < 3; ++d)
      e1[d] = xb[d] - xa[d], e2[d] = xc[d] - xa[d];
    cross3(e1, e2, n);
    const double two_area = std::sqrt(dot3(n, n));
    for (double& v : n)
      v /= two_area;
    const double w1 = w_[2 * i], w2 = w_[2 * i + 1];
    const double N[3] = {1 - w1 - w2, w1, w2};
    // The opening: the node against the bonded material point of the
    // triangle, split along the current normal and in its plane.
    double r[3];
    for (int d = 0; d < 3; ++d)
      r[d] = xs[d] - (xa[d] + w1 * e1[d] + w2 * e2[d]);
    const double rn = dot3(r, n);
    double rt[3];
    for (int d = 0; d < 3; ++d)
      rt[d] = r[d] - rn * n[d];
    const double dn = rn - gn0_[i];
    const double dt = std::sqrt(dot3(rt, rt));
    const auto& sp = specs_[spec_[i]];
    dn_out_[i] = dn;
    dt_out_[i] = dt;
    mix_out_[i] = dn > 0 ? dt / dn : 1e30;
    double tnrm = 0, ttan = 0;
    if (sp.transition)
    {
      tnrm = sp.law.penalty * dn;
      ttan = sp.law.penalty * dt;
      energy += area_[i] * 0.5 * sp.law.penalty * (dn * dn + dt * dt);
      ++st.intact;
    }
    else
    {
      const auto res = cohesive_update(sp.law, cs, dn, dt);
      tnrm = res.tn, ttan = res.tt;
      energy += area_[i] * res.stored;
      dissipated += area_[i] * res.dissipated;
      dissipated_[spec_[i]] += area_[i] * res.dissipated;
      if (res.failed)
      {
        ++st.failed;
        if (--bond_count_[s] == 0)
          bonded_[s] = 0; // handed to frictional contact; no rebonding
        damage_out_[i] = 1;
        continue;
      }
      (cs.damage > 0 ? st.softening : st.intact) += 1;
    }
    // Force on the node: the traction pulls it back to the bonded point,
    // the shear part along the tangential opening (none when it is zero).
    const double A = area_[i];
    const double ts = dt > 0 ? ttan / dt : 0.0;
    double F[3];
    for (int d = 0; d < 3; ++d)
      F[d] = -A * (tnrm * n[d] + ts * rt[d]);
    // The triangle takes -F at the bonded point (weights N) plus normal
    // forces lambda_a n with sum 0 and sum lambda_a x_a = V = rn F_t - F_n r_t,
    // which cancel the moment of the pair about the in-plane axes. The
    // moment about n, r_t x F_t, is zero: F_t is parallel to r_t. So linear
    // and angular momentum are conserved exactly.
    const double Fn = dot3(F, n);
    double V[3];
    for (int d = 0; d < 3; ++d)
      V[d] = rn * (F[d] - Fn * n[d]) - Fn * rt[d];
    const double a11 = dot3(e1, e1), a12 = dot3(e1, e2), a22 = dot3(e2, e2);
    const double r1 = dot3(V, e1), r2 = dot3(V, e2), det = a11 * a22 - a12 * a12;
    const double l1 = (a22 * r1 - a12 * r2) / det, l2 = (a11 * r2 - a12 * r1) / det;
    const double lam[3] = {-l1 - l2, l1, l2};
    for (int d = 0; d < 3; ++d)
    {
      f[3 * static_cast<std::size_t>(s) + d] -= F[d];
      for (int j = 0; j < 3; ++j)
        f[3 * static_cast<std::size_t>(tn[j]) + d] -= -N[j] * F[d] + lam[j] * n[d];
    }
    damage_out_[i] = cs.damage;
  }
  stats_ = st;
  return energy;
}

double BondedInterfaces3D::max_omega_squared(std::span<const double> node_mass) const
{
  double w2 = 0;
  for (std::size_t i = 0; i < node_.size(); ++i)
    w2 = std::max(w2, 4.0 * specs_[spec_[i]].law.penalty * area_[i] / node_mass[node_[i]]);
  return w2;
}

void BondedInterfaces3D::remap(const mesh::BoundaryFaces& boundary, std::span<const double> x0,
                               std::int32_t num_old_nodes,
                               std::span<const mesh::NodeRecipe> new_nodes)
{
  const auto nn = static_cast<std::int32_t>(x0.size() / 3);
  bonded_.resize(static_cast<std::size_t>(nn), 0);
  bond_count_.resize(static_cast<std::size_t>(nn), 0);
  if (new_nodes.empty() || node_.empty())
    return;
  auto P = [&](std::int32_t n) { return &x0[3 * static_cast<std::size_t>(n)]; };
  std::vector<std::int32_t> origin(static_cast<std::size_t>(nn));
  std::iota(origin.begin(), origin.begin() + num_old_nodes, 0);
  // A copy's origin is its node's; a node inserted on an edge is its own.
  for (std::size_t k = 0; k < new_nodes.size(); ++k)
    origin[num_old_nodes + k] =
        new_nodes[k].copy() ? origin[new_nodes[k].a] : num_old_nodes + static_cast<std::int32_t>(k);
  auto dist = [&](std::int32_t a, std::int32_t b)
  {
    double s = 0;
    for (int d = 0; d < 3; ++d)
      s += (P(a)[d] - P(b)[d]) * (P(a)[d] - P(b)[d]);
    return std::sqrt(s);
  };
  auto normal = [&](const std::int32_t* t, double* n)
  {
    double e1[3], e2[3];
    for (int d = 0; d < 3; ++d)
      e1[d] = P(t[1])[d] - P(t[0])[d], e2[d] = P(t[2])[d] - P(t[0])[d];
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
  for (std::int32_t f = 0; f < boundary.num_faces(); ++f)
  {
    const std::int32_t* q = &boundary.faces[4 * static_cast<std::size_t>(f)];
    if (q[3] < 0)
      all.push_back({{q[0], q[1], q[2]}});
    else if (dist(q[0], q[2]) <= dist(q[1], q[3]))
      all.push_back({{q[0], q[1], q[2]}}), all.push_back({{q[0], q[2], q[3]}});
    else
      all.push_back({{q[0], q[1], q[3]}}), all.push_back({{q[1], q[2], q[3]}});
  }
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
  // Descendants of a set of old nodes: copies and nodes inserted between
  // two of them (recipes come after their parents).
  std::vector<std::uint8_t> in(static_cast<std::size_t>(nn), 0);
  std::vector<std::int32_t> members;
  // Bonded triangles whose nodes changed.
  for (std::size_t i = 0; i < node_.size(); ++i)
  {
    std::int32_t* tn = &tri_[3 * i];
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
      for (std::size_t k = 0; k < new_nodes.size(); ++k)
        if (in[new_nodes[k].a] && in[new_nodes[k].b])
        {
          const auto m = num_old_nodes + static_cast<std::int32_t>(k);
          in[m] = 1;
          members.push_back(m);
        }
      const double w1 = w_[2 * i], w2 = w_[2 * i + 1];
      double pt[3];
      for (int d = 0; d < 3; ++d)
        pt[d] = (1 - w1 - w2) * P(tn[0])[d] + w1 * P(tn[1])[d] + w2 * P(tn[2])[d];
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
          const TriGeo g = project(pt, P(t.n[0]), P(t.n[1]), P(t.n[2]));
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
        w_[2 * i] = bw1, w_[2 * i + 1] = bw2;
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
      copies_of[origin[num_old_nodes + k]].push_back(num_old_nodes + static_cast<std::int32_t>(k));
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
  const std::size_t nb0 = node_.size();
  for (std::size_t i = 0; i < nb0; ++i)
  {
    const std::int32_t n = node_[i];
    if (n >= num_old_nodes || copies_of[n].empty())
      continue;
    double facing[3];
    normal(&tri_[3 * i], facing);
    double total = share(n, facing);
    std::vector<double> part;
    for (auto m : copies_of[n])
      part.push_back(share(m, facing)), total += part.back();
    if (!(total > 0))
      continue;
    const double a0 = area_[i];
    area_[i] = a0 * share(n, facing) / total;
    for (std::size_t j = 0; j < copies_of[n].size(); ++j)
    {
      if (!(part[j] > 0))
        continue;
      node_.push_back(copies_of[n][j]);
      spec_.push_back(spec_[i]);
      for (int l = 0; l < 3; ++l)
        tri_.push_back(tri_[3 * i + l]);
      w_.push_back(w_[2 * i]);
      w_.push_back(w_[2 * i + 1]);
      area_.push_back(a0 * part[j] / total);
      gn0_.push_back(gn0_[i]);
      state_.push_back(state_[i]);
    }
  }
  std::fill(bond_count_.begin(), bond_count_.end(), 0);
  for (std::size_t i = 0; i < node_.size(); ++i)
    if (state_[i].damage < 1)
      ++bond_count_[node_[i]];
  for (std::int32_t n = 0; n < nn; ++n)
    bonded_[n] = bond_count_[n] > 0;
  for (auto* v : {&damage_out_, &dn_out_, &dt_out_, &mix_out_})
    v->resize(node_.size(), 0.0);
  for (std::size_t i = nb0; i < node_.size(); ++i)
    damage_out_[i] = state_[i].damage;
  stats_.bonds = static_cast<std::int64_t>(node_.size());
}

void BondedInterfaces3D::renumber_nodes(std::span<const std::int32_t> new_node)
{
  for (auto* v : {&node_, &tri_})
    for (auto& n : *v)
      n = new_node[n];
  std::vector<std::uint8_t> bonded(bonded_.size());
  std::vector<std::int32_t> count(bond_count_.size());
  for (std::size_t n = 0; n < bonded_.size(); ++n)
  {
    bonded[new_node[n]] = bonded_[n];
    count[new_node[n]] = bond_count_[n];
  }
  bonded_.swap(bonded);
  bond_count_.swap(count);
}

std::size_t BondedInterfaces3D::memory_bytes() const
{
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return b(node_) + b(spec_) + b(tri_) + b(w_) + b(area_) + b(gn0_) + b(state_) + b(bonded_) +
         b(bond_count_) + b(damage_out_) + b(dn_out_) + b(dt_out_) + b(mix_out_);
}

} // namespace fdem::contact
