#include "contact/penalty_contact.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace fdem::contact
{

void PenaltyContact2D::build(const mesh::Boundary& boundary,
                             std::span<const std::int32_t> node_body,
                             std::span<const double> segment_thickness, std::span<const double> x0,
                             int num_bodies, std::vector<ContactLaw> laws,
                             std::vector<std::int32_t> pair_law, std::span<const double> u)
{
  laws_ = std::move(laws);
  pair_law_ = std::move(pair_law);
  num_bodies_ = num_bodies;
  // The contacts in force before a rebuild during the run, by mesh nodes:
  // they go on with their history on the segment that still joins the same
  // two nodes (else a contact would need a new crossing to start again).
  struct Carried
  {
    std::int32_t node, a, b;
    double xi, tau;
  };
  std::vector<Carried> carried;
  if (!u.empty())
    for (std::size_t k = 0; k < cand_node_.size(); ++k)
      if (cand_active_[k])
        carried.push_back({node_[cand_node_[k]], seg_[2 * cand_seg_[k]], seg_[2 * cand_seg_[k] + 1],
                           cand_xi_[k], cand_tau_[k]});
  std::vector<std::uint8_t> takes_part(num_bodies, 0);
  for (int a = 0; a < num_bodies; ++a)
    for (int b = 0; b < num_bodies; ++b)
      if (pair_law_[a * num_bodies + b] >= 0)
        takes_part[a] = takes_part[b] = 1;

  seg_.clear();
  seg_body_.clear();
  std::vector<double> seg_t;
  for (std::int32_t s = 0; s < boundary.num_segments(); ++s)
  {
    const std::int32_t a = boundary.segments[2 * s], b = boundary.segments[2 * s + 1];
    if (!takes_part[node_body[a]])
      continue;
    seg_.insert(seg_.end(), {a, b});
    seg_body_.push_back(node_body[a]);
    seg_t.push_back(segment_thickness[s]);
  }
  const auto ns = static_cast<std::int32_t>(seg_body_.size());
  node_ = seg_;
  std::sort(node_.begin(), node_.end());
  node_.erase(std::unique(node_.begin(), node_.end()), node_.end());
  const auto nb = static_cast<std::int32_t>(node_.size());
  node_body_.resize(nb);
  node_area_.assign(nb, 0.0);
  node_law_alpha_.assign(nb, 0.0);
  node_seg_off_.assign(nb + 1, 0);
  auto index_of = [&](std::int32_t n)
  {
    return static_cast<std::int32_t>(std::lower_bound(node_.begin(), node_.end(), n) -
                                     node_.begin());
  };
  max_seg_ = 0;
  double sum_len = 0;
  for (std::int32_t s = 0; s < ns; ++s)
  {
    const std::int32_t a = seg_[2 * s], b = seg_[2 * s + 1];
    const double len = std::hypot(x0[2 * b] - x0[2 * a], x0[2 * b + 1] - x0[2 * a + 1]);
    max_seg_ = std::max(max_seg_, len);
    sum_len += len;
    for (auto n : {a, b})
    {
      const auto i = index_of(n);
      node_area_[i] += 0.5 * len * seg_t[s];
      ++node_seg_off_[i + 1];
    }
  }
  std::partial_sum(node_seg_off_.begin(), node_seg_off_.end(), node_seg_off_.begin());
  node_seg_.resize(node_seg_off_.back());
  std::vector<std::int32_t> fill(node_seg_off_.begin(), node_seg_off_.end() - 1);
  for (std::int32_t s = 0; s < ns; ++s)
    for (auto n : {seg_[2 * s], seg_[2 * s + 1]})
      node_seg_[fill[index_of(n)]++] = s;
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
  seg_bidx_.resize(seg_.size());
  for (std::size_t e = 0; e < seg_.size(); ++e)
    seg_bidx_[e] = index_of(seg_[e]);
  // The positions of the previous step: the current ones during a run
  // (the crossing test compares with them), the reference ones at the start.
  x_prev_.resize(2 * static_cast<std::size_t>(nb));
  for (std::int32_t j = 0; j < nb; ++j)
    for (int d = 0; d < 2; ++d)
      x_prev_[2 * j + d] = x0[2 * node_[j] + d] + (u.empty() ? 0.0 : u[2 * node_[j] + d]);
  first_call_ = u.empty();
  // The skin: half the mean segment length. The list stays valid while no
  // boundary node has moved more than skin / 2 since it was built.
  skin_ = ns > 0 ? 0.5 * sum_len / ns : 0;
  cand_node_.clear();
  cand_seg_.clear();
  cand_xi_.clear();
  cand_tau_.clear();
  cand_active_.clear();
  if (!carried.empty())
  {
    // As if they were the previous Verlet list: the first rebuild takes
    // over their history (pairs sorted by boundary node, then segment).
    std::unordered_map<std::uint64_t, std::int32_t> seg_of;
    for (std::int32_t e = 0; e < ns; ++e)
      seg_of[(std::uint64_t(std::uint32_t(seg_[2 * e])) << 32) | std::uint32_t(seg_[2 * e + 1])] =
          e;
    std::vector<std::array<double, 4>> pairs; // node index, segment, xi, tau
    for (const auto& c : carried)
    {
      const auto it = seg_of.find((std::uint64_t(std::uint32_t(c.a)) << 32) | std::uint32_t(c.b));
      const auto jt = std::lower_bound(node_.begin(), node_.end(), c.node);
      if (it == seg_of.end() || jt == node_.end() || *jt != c.node)
        continue;
      pairs.push_back({double(jt - node_.begin()), double(it->second), c.xi, c.tau});
    }
    std::sort(pairs.begin(), pairs.end());
    for (const auto& q : pairs)
    {
      cand_node_.push_back(static_cast<std::int32_t>(q[0]));
      cand_seg_.push_back(static_cast<std::int32_t>(q[1]));
      cand_xi_.push_back(q[2]);
      cand_tau_.push_back(q[3]);
      cand_active_.push_back(1);
    }
  }
  built_ = false;
}

void PenaltyContact2D::renumber_nodes(std::span<const std::int32_t> new_node)
{
  for (auto& n : node_)
    n = new_node[n];
  for (auto& n : seg_)
    n = new_node[n];
}

namespace
{
/// Spread the low 32 bits of v over the even bits of the result.
inline std::uint64_t spread_bits(std::uint64_t v)
{
  v &= 0xFFFFFFFFULL;
  v = (v | (v << 16)) & 0x0000FFFF0000FFFFULL;
  v = (v | (v << 8)) & 0x00FF00FF00FF00FFULL;
  v = (v | (v << 4)) & 0x0F0F0F0F0F0F0F0FULL;
  v = (v | (v << 2)) & 0x3333333333333333ULL;
  v = (v | (v << 1)) & 0x5555555555555555ULL;
  return v;
}

/// Bucket of grid cell (ix, iy), counted from the lower-left cell of the
/// boundary's box: the Morton code modulo the table size. Neighbouring
/// cells get neighbouring buckets (the boundary arrays are in Morton order
/// too, so the table is walked nearly sequentially); cells far apart may
/// share a bucket, which only adds candidates that the distance test drops.
inline std::uint64_t cell_hash(std::int64_t ix, std::int64_t iy, std::uint64_t mask)
{
  return (spread_bits(static_cast<std::uint64_t>(ix)) |
          (spread_bits(static_cast<std::uint64_t>(iy)) << 1)) &
         mask;
}

/// Squared distance from p to the segment ab.
inline double point_segment_d2(double px, double py, double ax, double ay, double bx, double by)
{
  const double tx = bx - ax, ty = by - ay;
  const double l2 = tx * tx + ty * ty;
  double xi = l2 > 0 ? ((px - ax) * tx + (py - ay) * ty) / l2 : 0;
  xi = std::clamp(xi, 0.0, 1.0);
  const double dx = px - ax - xi * tx, dy = py - ay - xi * ty;
  return dx * dx + dy * dy;
}
} // namespace

void PenaltyContact2D::rebuild(std::span<const double> x0, std::span<const double> u)
{
  ++stats_.rebuilds;
  const auto nb = static_cast<std::int32_t>(node_.size());
  const auto ns = static_cast<std::int32_t>(seg_body_.size());
  auto X = [&](std::int32_t n, int d) { return x0[2 * n + d] + u[2 * n + d]; };
  x_build_.resize(2 * static_cast<std::size_t>(nb));
  for (std::int32_t i = 0; i < nb; ++i)
    x_build_[2 * i] = X(node_[i], 0), x_build_[2 * i + 1] = X(node_[i], 1);

  // Bin the segments' boxes (grown by the skin) on a grid of cells at least
  // as large as a box, through a hashed table filled by counting sort: the
  // cost is linear in the number of segments and nodes.
  const double h = max_seg_ + 2 * skin_;
  // Cell indices count from the box of the boundary (less one skin), so
  // they are non-negative.
  double x_min = 1e300, y_min = 1e300;
  for (std::int32_t i = 0; i < nb; ++i)
    x_min = std::min(x_min, x_build_[2 * i]), y_min = std::min(y_min, x_build_[2 * i + 1]);
  x_min -= 2 * skin_ + h, y_min -= 2 * skin_ + h;
  // About two buckets per segment: small enough to stay in cache, large
  // enough that collisions rarely add candidates.
  std::size_t table = 16;
  while (table < 2 * static_cast<std::size_t>(ns))
    table *= 2;
  const std::uint64_t mask = table - 1;
  keys_.clear();
  auto& key_seg = scratch_seg_;
  key_seg.clear();
  for (std::int32_t s = 0; s < ns; ++s)
  {
    const std::int32_t a = seg_[2 * s], b = seg_[2 * s + 1];
    const double x_lo = std::min(X(a, 0), X(b, 0)) - skin_,
                 x_hi = std::max(X(a, 0), X(b, 0)) + skin_;
    const double y_lo = std::min(X(a, 1), X(b, 1)) - skin_,
                 y_hi = std::max(X(a, 1), X(b, 1)) + skin_;
    const auto ix0 = static_cast<std::int64_t>(std::floor((x_lo - x_min) / h));
    const auto ix1 = static_cast<std::int64_t>(std::floor((x_hi - x_min) / h));
    const auto iy0 = static_cast<std::int64_t>(std::floor((y_lo - y_min) / h));
    const auto iy1 = static_cast<std::int64_t>(std::floor((y_hi - y_min) / h));
    for (auto ix = ix0; ix <= ix1; ++ix)
      for (auto iy = iy0; iy <= iy1; ++iy)
      {
        keys_.push_back(cell_hash(ix, iy, mask));
        key_seg.push_back(s);
      }
  }
  bucket_off_.assign(table + 1, 0);
  for (auto k : keys_)
    ++bucket_off_[k + 1];
  std::partial_sum(bucket_off_.begin(), bucket_off_.end(), bucket_off_.begin());
  bucket_seg_.resize(keys_.size());
  {
    auto& fill = scratch_fill_;
    fill.assign(bucket_off_.begin(), bucket_off_.end() - 1);
    for (std::size_t e = 0; e < keys_.size(); ++e)
      bucket_seg_[fill[keys_[e]]++] = key_seg[e];
  }

  // Query every node's cell; keep pairs within the skin.
  // The new list goes into scratch arrays that are swapped with the old one
  // afterwards: no allocation once the capacities have grown.
  auto& new_node = new_node_;
  auto& new_seg = new_seg_;
  auto& local = scratch_local_;
  new_node.clear();
  new_seg.clear();
  const double skin2 = skin_ * skin_;
  for (std::int32_t i = 0; i < nb; ++i)
  {
    const double px = x_build_[2 * i], py = x_build_[2 * i + 1];
    const auto key = cell_hash(static_cast<std::int64_t>(std::floor((px - x_min) / h)),
                               static_cast<std::int64_t>(std::floor((py - y_min) / h)), mask);
    local.clear();
    for (std::int32_t k = bucket_off_[key]; k < bucket_off_[key + 1]; ++k)
    {
      const std::int32_t s = bucket_seg_[k];
      if (pair_law_[node_body_[i] * num_bodies_ + seg_body_[s]] < 0)
        continue;
      const std::int32_t a = seg_[2 * s], b = seg_[2 * s + 1];
      if (a == node_[i] || b == node_[i])
        continue;
      if (point_segment_d2(px, py, X(a, 0), X(a, 1), X(b, 0), X(b, 1)) > skin2)
        continue;
      local.push_back(s);
    }
    std::sort(local.begin(), local.end());
    local.erase(std::unique(local.begin(), local.end()), local.end());
    for (auto s : local)
    {
      new_node.push_back(i);
      new_seg.push_back(s);
    }
  }

  // Carry the friction history of pairs that stay in the list.
  auto& new_xi = new_xi_;
  auto& new_tau = new_tau_;
  auto& new_active = new_active_;
  new_xi.assign(new_node.size(), 0.0);
  new_tau.assign(new_node.size(), 0.0);
  new_active.assign(new_node.size(), 0);
  std::size_t o = 0;
  for (std::size_t k = 0; k < new_node.size(); ++k)
  {
    while (o < cand_node_.size() && (cand_node_[o] < new_node[k] ||
                                     (cand_node_[o] == new_node[k] && cand_seg_[o] < new_seg[k])))
      ++o;
    if (o < cand_node_.size() && cand_node_[o] == new_node[k] && cand_seg_[o] == new_seg[k])
    {
      new_xi[k] = cand_xi_[o];
      new_tau[k] = cand_tau_[o];
      new_active[k] = cand_active_[o];
    }
  }
  cand_node_.swap(new_node);
  cand_seg_.swap(new_seg);
  cand_xi_.swap(new_xi);
  cand_tau_.swap(new_tau);
  cand_active_.swap(new_active);
  stats_.candidates = static_cast<std::int64_t>(cand_node_.size());
  built_ = true;
}

double PenaltyContact2D::add_forces(std::span<const double> x0, std::span<const double> u,
                                    std::span<double> f, double& dissipated)
{
  if (seg_.empty())
    return 0;
  const auto nb = static_cast<std::int32_t>(node_.size());
  auto X = [&](std::int32_t n, int d) { return x0[2 * n + d] + u[2 * n + d]; };
  bool stale = !built_;
  if (!stale)
  {
    const double lim2 = 0.25 * skin_ * skin_;
    for (std::int32_t i = 0; i < nb && !stale; ++i)
    {
      const double dx = X(node_[i], 0) - x_build_[2 * i], dy = X(node_[i], 1) - x_build_[2 * i + 1];
      stale = dx * dx + dy * dy > lim2;
    }
  }
  if (stale)
    rebuild(x0, u);

  double energy = 0;
  std::int64_t active = 0;
  const std::size_t nk = cand_node_.size();
  std::size_t k0 = 0;
  while (k0 < nk)
  {
    // The candidates of one contactor node; it contacts at most one segment.
    // Following Figure 5, the node's current and previous positions are
    // projected on the target in its current and previous configurations:
    //  1. a contact of the previous step goes on while the node stays behind
    //     its segment and projects onto it;
    //  2. a node sliding off the end of its segment passes, with its friction
    //     history, to a neighbouring segment it lies behind;
    //  3. a new contact needs the node to have crossed the segment during the
    //     step, with the crossing point on the segment (the first crossed
    //     wins): a node that enters near a corner is pushed back through the
    //     face it crossed, not through a collinear or neighbouring face.
    const std::int32_t i = cand_node_[k0];
    std::size_t k1 = k0;
    while (k1 < nk && cand_node_[k1] == i)
      ++k1;
    const std::int32_t ns_ = node_[i];
    if (static_cast<std::size_t>(ns_) < excluded_.size() && excluded_[ns_])
    {
      for (std::size_t k = k0; k < k1; ++k)
        cand_active_[k] = 0, cand_tau_[k] = 0;
      k0 = k1;
      continue;
    }
    const double xs = X(ns_, 0), ys = X(ns_, 1);
    const double xs_p = x_prev_[2 * i], ys_p = x_prev_[2 * i + 1];
    struct Geo
    {
      double xi, g, len, ux, uy, xi_p, g_p;
    };
    auto geometry = [&](std::size_t k)
    {
      const std::int32_t sk = cand_seg_[k];
      const std::int32_t a = seg_[2 * sk], b = seg_[2 * sk + 1];
      const std::int32_t ia = seg_bidx_[2 * sk], ib = seg_bidx_[2 * sk + 1];
      Geo q{};
      const double xa = X(a, 0), ya = X(a, 1), ex = X(b, 0) - xa, ey = X(b, 1) - ya;
      q.len = std::hypot(ex, ey);
      q.ux = ex / q.len, q.uy = ey / q.len;
      q.xi = ((xs - xa) * q.ux + (ys - ya) * q.uy) / q.len;
      q.g = (xs - xa) * q.uy - (ys - ya) * q.ux; // outward normal (uy, -ux)
      const double pxa = x_prev_[2 * ia], pya = x_prev_[2 * ia + 1];
      const double pex = x_prev_[2 * ib] - pxa, pey = x_prev_[2 * ib + 1] - pya;
      const double pl = std::hypot(pex, pey);
      q.xi_p = ((xs_p - pxa) * pex + (ys_p - pya) * pey) / (pl * pl);
      q.g_p = ((xs_p - pxa) * pey - (ys_p - pya) * pex) / pl;
      return q;
    };
    constexpr double slide_tolerance = 1e-3; // of the segment length
    auto behind = [&](const Geo& q)
    {
      return q.g < -1e-12 * q.len && q.g > -0.5 * q.len && q.xi >= -slide_tolerance &&
             q.xi <= 1 + slide_tolerance;
    };
    std::size_t prev = nk;
    for (std::size_t k = k0; k < k1; ++k)
      if (cand_active_[k])
        prev = k;
    std::size_t best = nk;
    double tau_old = 0;
    [[maybe_unused]] bool persistent = false; // a contact carried over from the previous step
    double xi_start = 0;                      // projection where the slip of this step starts
    Geo q{};
    if (prev != nk)
    {
      const Geo qp = geometry(prev);
      if (behind(qp))
      {
        best = prev, q = qp, tau_old = cand_tau_[prev], persistent = true, xi_start = qp.xi_p;
      }
      else
      {
        // Sliding off the end of the segment: pass on to a neighbouring
        // segment that continues the surface smoothly (normals within 30
        // degrees); at a sharper (convex) corner stay with the segment, its
        // end node taking the force, while the node is still behind it.
        const std::int32_t sp = cand_seg_[prev];
        double best_depth = std::numeric_limits<double>::max();
        for (std::size_t k = k0; k < k1; ++k)
        {
          const std::int32_t sk = cand_seg_[k];
          const bool adjacent =
              sk != sp &&
              (seg_[2 * sk] == seg_[2 * sp] || seg_[2 * sk] == seg_[2 * sp + 1] ||
               seg_[2 * sk + 1] == seg_[2 * sp] || seg_[2 * sk + 1] == seg_[2 * sp + 1]);
          if (!adjacent)
            continue;
          const Geo qk = geometry(k);
          const bool smooth = qk.ux * qp.ux + qk.uy * qp.uy > 0.866;
          if (smooth && behind(qk) && -qk.g < best_depth)
            best = k, q = qk, best_depth = -qk.g;
        }
        if (best == nk && qp.g < -1e-12 * qp.len && qp.g > -0.5 * qp.len && qp.xi > -0.5 &&
            qp.xi < 1.5)
          best = prev, q = qp;
        if (best != nk)
          tau_old = cand_tau_[prev], persistent = true, xi_start = q.xi_p;
      }
    }
    if (best == nk)
    {
      double first = std::numeric_limits<double>::max();
      double best_depth = std::numeric_limits<double>::max();
      for (std::size_t k = k0; k < k1; ++k)
      {
        const Geo qk = geometry(k);
        if (!behind(qk))
          continue;
        if (first_call_)
        {
          // Bodies that start in contact: the least penetrated segment.
          if (-qk.g < best_depth)
            best = k, q = qk, best_depth = -qk.g, xi_start = qk.xi;
          continue;
        }
        // crossed during the step: not behind the segment before, behind now
        if (qk.g_p < -1e-12 * qk.len)
          continue;
        const double t = std::max(qk.g_p, 0.0) / (std::max(qk.g_p, 0.0) - qk.g);
        const double xi_cross = qk.xi_p + t * (qk.xi - qk.xi_p);
        // The slip of the step is measured from the previous projection, as
        // for a persistent contact: the friction force acts over the whole
        // step in the time integration, so its work and the dissipation
        // booked for it agree.
        if (xi_cross >= -1e-9 && xi_cross <= 1 + 1e-9 && t < first)
          best = k, q = qk, first = t, xi_start = qk.xi_p;
      }
    }
    for (std::size_t k = k0; k < k1; ++k)
      if (k != best)
      {
        cand_active_[k] = 0;
        cand_tau_[k] = 0;
      }
    k0 = k1;
    if (best == nk)
      continue;
    const std::size_t k = best;
    const double xi = std::clamp(q.xi, 0.0, 1.0), g = q.g, len = q.len;
    const double tx = q.ux, ty = q.uy, nx = q.uy, ny = -q.ux;
    const std::int32_t s = cand_seg_[k];
    const std::int32_t a = seg_[2 * s], b = seg_[2 * s + 1];
    const ContactLaw& law = laws_[pair_law_[node_body_[i] * num_bodies_ + seg_body_[s]]];
    const double A = node_area_[i];
    const double p = law.normal_penalty * (-g); // normal traction, >= 0
    double tau = 0;
    if (law.tangential_penalty > 0)
    {
      // Slip of the node along the target: its current and previous
      // positions projected on the target's current and previous
      // configurations (Figure 5), also on the step a contact starts.
      const double dgt = (q.xi - xi_start) * len;
      const double trial = tau_old + law.tangential_penalty * dgt;
      const double limit = law.friction * p;
      if (std::abs(trial) > limit)
      {
        tau = std::copysign(limit, trial);
        const double slip = (std::abs(trial) - limit) / law.tangential_penalty;
        dissipated += A * limit * slip;
      }
      else
        tau = trial;
    }
    cand_active_[k] = 1;
    cand_xi_[k] = xi;
    cand_tau_[k] = tau;
    ++active;
    energy += A * 0.5 * p * (-g);
    if (law.tangential_penalty > 0)
      energy += A * 0.5 * tau * tau / law.tangential_penalty;
    // Force on the contactor node: normal push-out, friction against the slip.
    const double Fx = A * (p * nx - tau * tx), Fy = A * (p * ny - tau * ty);
    // Target nodes take -F at the projection point plus a couple lambda n that
    // makes the angular momentum balance exact (x_s - x_p = g n).
    const double lambda = -g * (nx * Fy - ny * Fx) / len;
    const double fax = -(1 - xi) * Fx + lambda * nx, fay = -(1 - xi) * Fy + lambda * ny;
    const double fbx = -xi * Fx - lambda * nx, fby = -xi * Fy - lambda * ny;
    f[2 * ns_] -= Fx;
    f[2 * ns_ + 1] -= Fy;
    f[2 * a] -= fax;
    f[2 * a + 1] -= fay;
    f[2 * b] -= fbx;
    f[2 * b + 1] -= fby;
  }
  stats_.active = active;
  for (std::int32_t j = 0; j < nb; ++j)
    x_prev_[2 * j] = X(node_[j], 0), x_prev_[2 * j + 1] = X(node_[j], 1);
  first_call_ = false;
  return energy;
}

double PenaltyContact2D::max_omega_squared(std::span<const double> node_mass) const
{
  double w2 = 0;
  for (std::size_t i = 0; i < node_.size(); ++i)
    w2 = std::max(w2, 4.0 * node_law_alpha_[i] * node_area_[i] / node_mass[node_[i]]);
  return w2;
}

std::size_t PenaltyContact2D::memory_bytes() const
{
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return b(seg_) + b(seg_body_) + b(node_) + b(node_body_) + b(node_area_) + b(node_seg_off_) +
         b(node_seg_) + b(node_law_alpha_) + b(cand_node_) + b(cand_seg_) + b(cand_xi_) +
         b(cand_tau_) + b(cand_active_) + b(x_build_) + b(keys_) + b(bucket_off_) + b(bucket_seg_) +
         b(scratch_seg_) + b(scratch_fill_) + b(scratch_local_) + b(new_node_) + b(new_seg_) +
         b(new_xi_) + b(new_tau_) + b(new_active_);
}

} // namespace fdem::contact
