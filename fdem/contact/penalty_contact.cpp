#include "contact/penalty_contact.h"

#include "contact/contact_geometry.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace fdem::contact
{

using detail::FacetTraits;
using detail::slide_tolerance;

void PenaltyContact::build(const mesh::Surface& surface, std::span<const std::int32_t> node_body,
                           std::span<const double> x0, int num_bodies, std::vector<ContactLaw> laws,
                           std::vector<std::int32_t> pair_law, std::span<const double> u)
{
  if (surface.dim != 2 && surface.dim != 3)
    throw std::invalid_argument("PenaltyContact::build: a surface of dimension 2 or 3");
  laws_ = std::move(laws);
  pair_law_ = std::move(pair_law);
  num_bodies_ = num_bodies;
  if (surface.dim == 3)
    build_dim<3>(surface, node_body, x0, u);
  else
    build_dim<2>(surface, node_body, x0, u);
}

template <int D>
void PenaltyContact::build_dim(const mesh::Surface& surface,
                               std::span<const std::int32_t> node_body, std::span<const double> x0,
                               std::span<const double> u)
{
  using T = FacetTraits<D>;
  constexpr int P = T::nodes, S = T::tau_size;
  // The contacts in force before a rebuild during the run, by mesh node and
  // the sorted nodes of their facet: they go on with their history on the
  // facet with the same nodes (else a contact would need a new crossing to
  // start again).
  struct Carried
  {
    std::int32_t node;
    std::array<std::int32_t, P> facet;
    std::array<double, S> tau;
  };
  auto key_of = [](const std::int32_t* n)
  {
    std::array<std::int32_t, P> k;
    std::copy(n, n + P, k.begin());
    std::sort(k.begin(), k.end());
    return k;
  };
  std::vector<Carried> carried;
  if (!u.empty() && dim_ == D)
    for (std::size_t i = 0; i < contact_facet_.size(); ++i)
      if (const std::int32_t t = contact_facet_[i]; t >= 0)
      {
        Carried c{node_[i], key_of(&facet_[P * static_cast<std::size_t>(t)]), {}};
        std::copy_n(&contact_tau_[S * i], S, c.tau.begin());
        carried.push_back(c);
      }
  dim_ = D;
  std::vector<std::uint8_t> takes_part(num_bodies_, 0);
  for (int a = 0; a < num_bodies_; ++a)
    for (int b = 0; b < num_bodies_; ++b)
      if (pair_law_[a * num_bodies_ + b] >= 0)
        takes_part[a] = takes_part[b] = 1;

  auto fl = T::facets(surface, node_body, x0, takes_part);
  facet_ = std::move(fl.nodes);
  facet_body_ = std::move(fl.body);
  const auto nf = static_cast<std::int32_t>(facet_body_.size());
  node_ = facet_;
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
  for (std::size_t k = 0; k < fl.share_node.size(); ++k)
    node_area_[index_of(fl.share_node[k])] += fl.share_area[k];
  facet_bidx_.resize(facet_.size());
  for (std::size_t e = 0; e < facet_.size(); ++e)
    facet_bidx_[e] = index_of(facet_[e]);
  for (std::int32_t i = 0; i < nb; ++i)
  {
    node_body_[i] = node_body[node_[i]];
    for (int b = 0; b < num_bodies_; ++b)
    {
      const std::int32_t l = pair_law_[node_body_[i] * num_bodies_ + b];
      if (l >= 0)
        node_law_alpha_[i] =
            std::max({node_law_alpha_[i], laws_[l].normal_penalty, laws_[l].tangential_penalty});
    }
  }
  // The positions of the previous step: the current ones during a run
  // (the crossing test compares with them), the reference ones at the start.
  x_prev_.resize(D * static_cast<std::size_t>(nb));
  for (std::int32_t j = 0; j < nb; ++j)
    for (int d = 0; d < D; ++d)
      x_prev_[D * j + d] = x0[D * node_[j] + d] + (u.empty() ? 0.0 : u[D * node_[j] + d]);
  first_call_ = u.empty();
  // The skin: half the mean edge length of the facets. The list stays valid
  // while no boundary node has moved more than skin / 2 since it was built.
  double sum_edge = 0;
  for (std::int32_t t = 0; t < nf; ++t)
    for (int j = 0; j < T::edges; ++j)
      sum_edge += T::edge_length(x0, facet_[P * t + j], facet_[P * t + (j + 1) % P]);
  skin_ = nf > 0 ? 0.5 * sum_edge / (T::edges * static_cast<double>(nf)) : 0;
  cand_node_.clear();
  cand_facet_.clear();
  contact_facet_.assign(nb, -1);
  contact_tau_.assign(S * static_cast<std::size_t>(nb), 0.0);
  if (!carried.empty())
  {
    std::vector<std::pair<std::array<std::int32_t, P>, std::int32_t>> facet_of(nf);
    for (std::int32_t t = 0; t < nf; ++t)
      facet_of[t] = {key_of(&facet_[P * static_cast<std::size_t>(t)]), t};
    std::sort(facet_of.begin(), facet_of.end());
    for (const auto& c : carried)
    {
      const auto it =
          std::lower_bound(facet_of.begin(), facet_of.end(), std::pair{c.facet, std::int32_t{-1}});
      const auto jt = std::lower_bound(node_.begin(), node_.end(), c.node);
      if (it == facet_of.end() || it->first != c.facet || jt == node_.end() || *jt != c.node)
        continue;
      const auto i = static_cast<std::size_t>(jt - node_.begin());
      contact_facet_[i] = it->second;
      std::copy(c.tau.begin(), c.tau.end(), &contact_tau_[S * i]);
    }
  }
  built_ = false;
}

void PenaltyContact::renumber_nodes(std::span<const std::int32_t> new_node)
{
  for (auto& n : node_)
    n = new_node[n];
  for (auto& n : facet_)
    n = new_node[n];
}

namespace
{
/// Whether facet f (P nodes) has node n.
template <int P> bool has_node(const std::int32_t* f, std::int32_t n)
{
  bool found = false;
  for (int j = 0; j < P; ++j)
    found = found || f[j] == n;
  return found;
}

/// The hashed grid of the broad phase: cells of size h counted from lo
/// (non-negative indices), hashed into a table of mask + 1 buckets.
template <int D> struct Grid
{
  double lo[D] = {};
  double h = 0;
  std::uint64_t mask = 0;

  std::int64_t cell(double v, int d) const
  {
    return static_cast<std::int64_t>(std::floor((v - lo[d]) / h));
  }
  std::uint64_t bucket(const double* p) const
  {
    std::int64_t c[D];
    for (int d = 0; d < D; ++d)
      c[d] = cell(p[d], d);
    return FacetTraits<D>::cell_hash(c, mask);
  }
  /// fn(bucket) for every cell that the box (lo[D], hi[D]) overlaps.
  template <class Fn> void for_cells(const float* box, Fn&& fn) const
  {
    std::int64_t r0[D], r1[D], c[D];
    for (int d = 0; d < D; ++d)
    {
      r0[d] = cell(static_cast<double>(box[d]), d);
      r1[d] = cell(static_cast<double>(box[D + d]), d);
    }
    std::copy(r0, r0 + D, c);
    while (true)
    {
      fn(FacetTraits<D>::cell_hash(c, mask));
      int d = D - 1;
      while (d >= 0 && c[d] == r1[d])
        c[d] = r0[d], --d;
      if (d < 0)
        break;
      ++c[d];
    }
  }
};

/// Each facet's box grown by the skin (2 D floats per facet, rounded
/// outwards: the cheap test before the exact distance), binned on a hashed
/// grid of cells as large as the largest grown box (so that a box overlaps
/// at most 2 cells along each axis) by a two-pass counting sort: the
/// facets of bucket k are bucket_facet[bucket_off[k] .. bucket_off[k + 1]).
/// The cost is linear in the number of facets and nodes. x: the boundary
/// nodes' positions, facet_bidx: the facets' boundary-node indices.
template <int D>
Grid<D> bin_facets(std::span<const double> x, std::span<const std::int32_t> facet_bidx, double skin,
                   std::vector<float>& box, std::vector<std::int32_t>& bucket_off,
                   std::vector<std::int32_t>& bucket_facet, std::vector<std::int32_t>& fill)
{
  constexpr int P = FacetTraits<D>::nodes;
  const auto nb = static_cast<std::int32_t>(x.size() / D);
  const auto nf = static_cast<std::int32_t>(facet_bidx.size() / P);
  box.resize(2 * D * static_cast<std::size_t>(nf));
  double ext = 0;
  for (std::int32_t t = 0; t < nf; ++t)
    for (int d = 0; d < D; ++d)
    {
      double a = 1e300, b = -1e300;
      for (int j = 0; j < P; ++j)
      {
        const double v = x[D * static_cast<std::size_t>(facet_bidx[P * t + j]) + d];
        a = std::min(a, v);
        b = std::max(b, v);
      }
      ext = std::max(ext, b - a);
      box[2 * D * t + d] = std::nextafter(static_cast<float>(a - skin), -1e30f);
      box[2 * D * t + D + d] = std::nextafter(static_cast<float>(b + skin), 1e30f);
    }
  Grid<D> grid;
  grid.h = ext + 2 * skin;
  // Cell indices count from the box of the boundary less one skin and one
  // cell, so they are non-negative.
  std::fill(grid.lo, grid.lo + D, 1e300);
  for (std::int32_t i = 0; i < nb; ++i)
    for (int d = 0; d < D; ++d)
      grid.lo[d] = std::min(grid.lo[d], x[D * i + d]);
  for (double& v : grid.lo)
    v -= 2 * skin + grid.h;
  // About two buckets per boundary node: an occupied cell holds several
  // nodes, so collisions are rare and only add candidates the box test drops.
  std::size_t table = 16;
  while (table < 2 * static_cast<std::size_t>(nb))
    table *= 2;
  grid.mask = table - 1;
  // The cells of a facet come from its stored (float) box: the same in
  // both passes.
  auto box_of = [&](std::int32_t t) { return &box[2 * D * static_cast<std::size_t>(t)]; };
  bucket_off.assign(table + 1, 0);
  for (std::int32_t t = 0; t < nf; ++t)
    grid.for_cells(box_of(t), [&](std::uint64_t k) { ++bucket_off[k + 1]; });
  std::partial_sum(bucket_off.begin(), bucket_off.end(), bucket_off.begin());
  bucket_facet.resize(bucket_off.back());
  fill.assign(bucket_off.begin(), bucket_off.end() - 1);
  for (std::int32_t t = 0; t < nf; ++t)
    grid.for_cells(box_of(t), [&](std::uint64_t k) { bucket_facet[fill[k]++] = t; });
  return grid;
}
} // namespace

template <int D> void PenaltyContact::rebuild(std::span<const double> x0, std::span<const double> u)
{
  using T = FacetTraits<D>;
  constexpr int P = T::nodes;
  ++stats_.rebuilds;
  const auto nb = static_cast<std::int32_t>(node_.size());
  x_build_.resize(D * static_cast<std::size_t>(nb));
  for (std::int32_t i = 0; i < nb; ++i)
    for (int d = 0; d < D; ++d)
      x_build_[D * i + d] = x0[D * node_[i] + d] + u[D * node_[i] + d];
  auto Xb = [&](std::int32_t bidx) { return &x_build_[D * static_cast<std::size_t>(bidx)]; };
  const auto grid =
      bin_facets<D>(x_build_, facet_bidx_, skin_, box_, bucket_off_, bucket_facet_, fill_);

  // Query every node's cell; keep pairs within the skin. The new list goes
  // into scratch arrays that are swapped with the old one afterwards: no
  // allocation once the capacities have grown.
  new_node_.clear();
  new_facet_.clear();
  const double skin2 = skin_ * skin_;
  for (std::int32_t i = 0; i < nb; ++i)
  {
    const double* p = Xb(i);
    const auto key = grid.bucket(p);
    local_.clear();
    // The float boxes are rounded outwards (one ulp) and compared with the
    // point in double: a coarse filter that never drops a pair within the skin.
    for (std::int32_t k = bucket_off_[key]; k < bucket_off_[key + 1]; ++k)
    {
      const std::int32_t t = bucket_facet_[k];
      const float* bx = &box_[2 * D * static_cast<std::size_t>(t)];
      bool out = false;
      for (int d = 0; d < D; ++d)
        out = out || p[d] < static_cast<double>(bx[d]) || p[d] > static_cast<double>(bx[D + d]);
      if (out)
        continue;
      if (pair_law_[node_body_[i] * num_bodies_ + facet_body_[t]] < 0)
        continue;
      const std::int32_t* bi = &facet_bidx_[P * static_cast<std::size_t>(t)];
      if (has_node<P>(bi, i))
        continue;
      if (T::distance2(p, Xb(bi[0]), Xb(bi[1]), Xb(bi[P - 1])) > skin2)
        continue;
      local_.push_back(t);
    }
    std::sort(local_.begin(), local_.end());
    local_.erase(std::unique(local_.begin(), local_.end()), local_.end());
    for (auto t : local_)
    {
      new_node_.push_back(i);
      new_facet_.push_back(t);
    }
  }
  cand_node_.swap(new_node_);
  cand_facet_.swap(new_facet_);
  if constexpr (T::contact_needs_candidate)
  {
    // A contact whose pair left the list ends, with its friction history.
    keep_.assign(nb, 0);
    for (std::size_t k = 0; k < cand_node_.size(); ++k)
      if (contact_facet_[cand_node_[k]] == cand_facet_[k])
        keep_[cand_node_[k]] = 1;
    for (std::int32_t i = 0; i < nb; ++i)
      if (contact_facet_[i] >= 0 && !keep_[i])
      {
        contact_facet_[i] = -1;
        std::fill_n(&contact_tau_[T::tau_size * static_cast<std::size_t>(i)], T::tau_size, 0.0);
      }
  }
  stats_.candidates = static_cast<std::int64_t>(cand_node_.size());
  built_ = true;
}

double PenaltyContact::add_forces(std::span<const double> x0, std::span<const double> u,
                                  std::span<double> f, double& dissipated)
{
  if (facet_body_.empty())
    return 0;
  return dim_ == 3 ? add_forces_dim<3>(x0, u, f, dissipated)
                   : add_forces_dim<2>(x0, u, f, dissipated);
}

namespace
{
/// Whether facets a and b (P nodes each) share a node.
template <int P> bool share_a_node(const std::int32_t* a, const std::int32_t* b)
{
  return std::any_of(a, a + P, [b](std::int32_t n) { return has_node<P>(b, n); });
}

/// The law on a contact: normal traction alpha_n times the penetration,
/// the Coulomb stick/slip return of the tangential traction (the elastic
/// predictor from tau_old and the slip since `start`, capped at mu p; the
/// new traction stored in tau_out, the work of the slip added to
/// `dissipated`), the stored energy added to `energy`, and the forces on
/// the tributary area A: f -= F on the contactor node, f -= -N_j F +
/// lam_j n on the facet's nodes (the weights of the projection point and a
/// couple that makes the pair free of moment). now[j]: the current
/// positions of the facet's nodes.
template <int D>
void apply_law(const typename FacetTraits<D>::Geo& q, const typename FacetTraits<D>::Tau& tau_old,
               const typename FacetTraits<D>::Coords& start, const ContactLaw& law, double A,
               std::int32_t contactor, const double* xs, const std::int32_t* facet,
               const double (*now)[D], std::span<double> f, double* tau_out, double& energy,
               double& dissipated)
{
  using T = FacetTraits<D>;
  constexpr int P = T::nodes;
  const double g = T::gap(q);
  const double p = law.normal_penalty * (-g); // normal traction, >= 0
  typename T::Tau tau{};
  if (law.tangential_penalty > 0)
  {
    const auto trial = T::trial(tau_old, q, start, law.tangential_penalty);
    const double mag = T::norm(trial);
    const double limit = law.friction * p;
    if (mag > limit)
    {
      tau = T::cap(trial, mag, limit);
      dissipated += T::slip_work(A, limit, mag, law.tangential_penalty);
    }
    else
      tau = trial;
  }
  std::copy(tau.begin(), tau.end(), tau_out);
  energy += A * 0.5 * p * (-g);
  if (law.tangential_penalty > 0)
    energy += T::spring_energy(A, tau, law.tangential_penalty);
  // Force on the contactor node: normal push-out, friction against the slip.
  const auto n = T::normal(q);
  const auto tv = T::traction(tau, q);
  double F[D], N[P], lam[P];
  for (int d = 0; d < D; ++d)
    F[d] = A * (p * n[d] - tv[d]);
  T::distribute(q, xs, now, F, N, lam);
  for (int d = 0; d < D; ++d)
  {
    f[D * static_cast<std::size_t>(contactor) + d] -= F[d];
    for (int j = 0; j < P; ++j)
      f[D * static_cast<std::size_t>(facet[j]) + d] -= -N[j] * F[d] + lam[j] * n[d];
  }
}
} // namespace

template <int D>
double PenaltyContact::add_forces_dim(std::span<const double> x0, std::span<const double> u,
                                      std::span<double> f, double& dissipated)
{
  using T = FacetTraits<D>;
  using Geo = typename T::Geo;
  using Coords = typename T::Coords;
  using Tau = typename T::Tau;
  constexpr int P = T::nodes, S = T::tau_size;
  const auto nb = static_cast<std::int32_t>(node_.size());
  auto X = [&](std::int32_t n, double* out)
  {
    for (int d = 0; d < D; ++d)
      out[d] = x0[D * static_cast<std::size_t>(n) + d] + u[D * static_cast<std::size_t>(n) + d];
  };
  bool stale = !built_;
  if (!stale)
  {
    const double lim2 = 0.25 * skin_ * skin_;
    for (std::int32_t i = 0; i < nb && !stale; ++i)
    {
      double p[D], d2 = 0;
      X(node_[i], p);
      for (int d = 0; d < D; ++d)
        d2 += (p[d] - x_build_[D * i + d]) * (p[d] - x_build_[D * i + d]);
      stale = d2 > lim2;
    }
  }
  if (stale)
    rebuild<D>(x0, u);

  double energy = 0;
  std::int64_t active = 0;
  const std::size_t nk = cand_node_.size();
  std::size_t k0 = 0;
  // A node lies behind a facet: penetrating it (by less than half its size)
  // and projecting onto it, within the slide tolerance.
  auto penetrates = [](const Geo& q)
  { return T::ok(q) && T::gap(q) < -1e-12 * T::size(q) && T::gap(q) > -0.5 * T::size(q); };
  auto behind = [&](const Geo& q)
  { return penetrates(q) && T::inside(T::coords(q), slide_tolerance); };
  while (k0 < nk)
  {
    // The candidates of one contactor node; it contacts at most one facet.
    // Following Figure 5, the node's current and previous positions are
    // projected on the target in its current and previous configurations:
    //  1. a contact of the previous step goes on while the node stays behind
    //     its facet and projects onto it;
    //  2. a node sliding off the edge of its facet passes, with its friction
    //     history, to a neighbouring facet it lies behind;
    //  3. a new contact needs the node to have crossed the facet during the
    //     step, with the crossing point on the facet (the first crossed
    //     wins): a node that enters near a corner is pushed back through the
    //     face it crossed, not through a coplanar or neighbouring face.
    // (One function for the loop body: split into functions, the rules ran
    // 10-20% slower in BM_contact.)
    const std::int32_t i = cand_node_[k0];
    std::size_t k1 = k0;
    while (k1 < nk && cand_node_[k1] == i)
      ++k1;
    const std::int32_t ns = node_[i];
    double* tau_i = &contact_tau_[S * static_cast<std::size_t>(i)];
    if (static_cast<std::size_t>(ns) < excluded_.size() && excluded_[ns])
    {
      contact_facet_[i] = -1;
      std::fill_n(tau_i, S, 0.0);
      k0 = k1;
      continue;
    }
    double xs[D];
    X(ns, xs);
    const double* xs_p = &x_prev_[D * static_cast<std::size_t>(i)];
    auto geometry_of = [&](std::int32_t t)
    {
      double now[P][D];
      const double* prev[P];
      for (int j = 0; j < P; ++j)
      {
        X(facet_[P * static_cast<std::size_t>(t) + j], now[j]);
        prev[j] = &x_prev_[D * static_cast<std::size_t>(facet_bidx_[P * t + j])];
      }
      return T::project(xs, xs_p, now, prev);
    };
    // The contact of the previous step (its facet), and the one chosen
    // now: a facet index, -1 for none.
    const std::int32_t tp = contact_facet_[i];
    std::int32_t best = -1;
    Tau tau_old{};
    Coords start{}; // where the slip of this step starts
    Geo q{};
    if (tp >= 0)
    {
      const Geo qp = geometry_of(tp);
      if (behind(qp))
        best = tp, q = qp;
      else
      {
        // Sliding off the edge of the facet: pass on to a neighbouring
        // facet that continues the surface smoothly (normals within 30
        // degrees); at a sharper (convex) corner stay with the facet, its
        // edge nodes taking the force, while the node is still behind it.
        double best_depth = std::numeric_limits<double>::max();
        const std::int32_t* fp = &facet_[P * static_cast<std::size_t>(tp)];
        for (std::size_t k = k0; k < k1; ++k)
        {
          const std::int32_t tk = cand_facet_[k];
          if (tk == tp || !share_a_node<P>(&facet_[P * static_cast<std::size_t>(tk)], fp))
            continue;
          const Geo qk = geometry_of(tk);
          if (T::ok(qk) && T::ok(qp) && T::normal_cos(qk, qp) > 0.866 && behind(qk) &&
              -T::gap(qk) < best_depth)
            best = tk, q = qk, best_depth = -T::gap(qk);
        }
        if (best < 0 && penetrates(qp) && T::within_reach(T::coords(qp)))
          best = tp, q = qp;
      }
      if (best >= 0)
      {
        std::copy_n(tau_i, S, tau_old.begin());
        start = T::coords_prev(q);
      }
    }
    if (best < 0)
    {
      double first = std::numeric_limits<double>::max();
      double best_depth = std::numeric_limits<double>::max();
      for (std::size_t k = k0; k < k1; ++k)
      {
        const Geo qk = geometry_of(cand_facet_[k]);
        if (!behind(qk))
          continue;
        if (first_call_)
        {
          // Bodies that start in contact: the least penetrated facet.
          if (-T::gap(qk) < best_depth)
            best = cand_facet_[k], q = qk, best_depth = -T::gap(qk), start = T::coords(qk);
          continue;
        }
        // crossed during the step: not behind the facet before, behind now
        if (!T::ok_prev(qk) || T::gap_prev(qk) < -1e-12 * T::size_prev(qk))
          continue;
        const double gp = std::max(T::gap_prev(qk), 0.0);
        const double t = gp / (gp - T::gap(qk));
        const Coords cn = T::coords(qk), cp = T::coords_prev(qk);
        Coords cross;
        for (std::size_t c = 0; c < cross.size(); ++c)
          cross[c] = cp[c] + t * (cn[c] - cp[c]);
        // The slip of the step is measured from the previous projection, as
        // for a persistent contact: the friction force acts over the whole
        // step in the time integration, so its work and the dissipation
        // booked for it agree.
        if (T::inside(cross, 1e-9) && t < first)
          best = cand_facet_[k], q = qk, first = t, start = cp;
      }
    }
    k0 = k1;
    contact_facet_[i] = best;
    if (best < 0)
    {
      std::fill_n(tau_i, S, 0.0);
      continue;
    }
    const std::int32_t* ft = &facet_[P * static_cast<std::size_t>(best)];
    double now[P][D];
    for (int j = 0; j < P; ++j)
      X(ft[j], now[j]);
    const ContactLaw& law = laws_[pair_law_[node_body_[i] * num_bodies_ + facet_body_[best]]];
    apply_law<D>(q, tau_old, start, law, node_area_[i], ns, xs, ft, now, f, tau_i, energy,
                 dissipated);
    ++active;
  }
  stats_.active = active;
  for (std::int32_t j = 0; j < nb; ++j)
    X(node_[j], &x_prev_[D * static_cast<std::size_t>(j)]);
  first_call_ = false;
  return energy;
}

double PenaltyContact::max_omega_squared(std::span<const double> node_mass) const
{
  double w2 = 0;
  for (std::size_t i = 0; i < node_.size(); ++i)
    w2 = std::max(w2, 4.0 * node_law_alpha_[i] * node_area_[i] / node_mass[node_[i]]);
  return w2;
}

std::size_t PenaltyContact::memory_bytes() const
{
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return b(facet_) + b(facet_bidx_) + b(facet_body_) + b(node_) + b(node_body_) + b(node_area_) +
         b(node_law_alpha_) + b(cand_node_) + b(cand_facet_) + b(contact_facet_) + b(contact_tau_) +
         b(x_build_) + b(x_prev_) + b(box_) + b(bucket_off_) + b(bucket_facet_) + b(fill_) +
         b(local_) + b(new_node_) + b(new_facet_) + b(keep_);
}

} // namespace fdem::contact
