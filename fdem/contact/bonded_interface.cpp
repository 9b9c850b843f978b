#include "contact/bonded_interface.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace fdem::contact
{

std::vector<std::int64_t> BondedInterfaces2D::build(const mesh::Boundary& boundary,
                                                    std::span<const std::int32_t> node_body,
                                                    std::span<const double> segment_thickness,
                                                    std::span<const double> x0,
                                                    std::vector<InterfaceSpec> specs)
{
  specs_ = std::move(specs);
  dissipated_.assign(specs_.size(), 0.0);
  node_.clear(), seg_a_.clear(), seg_b_.clear(), spec_.clear();
  xi_.clear(), area_.clear(), gn0_.clear(), state_.clear();
  const auto nn = static_cast<std::int32_t>(node_body.size());
  bonded_.assign(nn, 0);
  bond_count_.assign(nn, 0);
  std::vector<std::int64_t> found(specs_.size(), 0);
  initially_cracked_.assign(specs_.size(), 0);
  const std::int32_t ns = boundary.num_segments();

  double hmax = 0;
  for (std::int32_t s = 0; s < ns; ++s)
  {
    const std::int32_t a = boundary.segments[2 * s], b = boundary.segments[2 * s + 1];
    const double len = std::hypot(x0[2 * b] - x0[2 * a], x0[2 * b + 1] - x0[2 * a + 1]);
    hmax = std::max(hmax, len);
  }

  // Segments binned on a grid of cells of size >= the longest segment plus
  // the largest tolerance: a node's candidates are in its 3x3 cells.
  double tol_max = 0;
  for (const auto& sp : specs_)
    tol_max = std::max(tol_max, sp.tolerance);
  const double h = hmax + 2 * tol_max;
  std::unordered_map<std::int64_t, std::vector<std::int32_t>> grid;
  auto key = [](std::int64_t i, std::int64_t j) { return i * 73856093LL ^ j * 19349663LL; };
  for (std::int32_t s = 0; s < ns; ++s)
  {
    const std::int32_t a = boundary.segments[2 * s], b = boundary.segments[2 * s + 1];
    const double cx = 0.5 * (x0[2 * a] + x0[2 * b]), cy = 0.5 * (x0[2 * a + 1] + x0[2 * b + 1]);
    grid[key(static_cast<std::int64_t>(std::floor(cx / h)),
             static_cast<std::int64_t>(std::floor(cy / h)))]
        .push_back(s);
  }

  // Outward normal of every boundary node (mean of its segments' normals):
  // a node bonds only to a segment that faces it (normals within 60 degrees
  // of opposite), so that the corner node of a ply does not bond to the
  // side of its neighbour that it touches at the same point.
  std::vector<double> nrm(2 * static_cast<std::size_t>(nn), 0.0);
  for (std::int32_t s = 0; s < ns; ++s)
  {
    const std::int32_t a = boundary.segments[2 * s], b = boundary.segments[2 * s + 1];
    const double ex = x0[2 * b] - x0[2 * a], ey = x0[2 * b + 1] - x0[2 * a + 1];
    const double l = std::hypot(ex, ey);
    for (auto n : {a, b})
      nrm[2 * n] += ey / l, nrm[2 * n + 1] += -ex / l;
  }
  for (const std::int32_t n : boundary.nodes)
  {
    const double l = std::hypot(nrm[2 * n], nrm[2 * n + 1]);
    if (l > 0)
      nrm[2 * n] /= l, nrm[2 * n + 1] /= l;
  }

  for (std::size_t k = 0; k < specs_.size(); ++k)
  {
    const auto& sp = specs_[k];
    for (const std::int32_t n : boundary.nodes)
    {
      const std::int32_t bn = node_body[n];
      if (bn != sp.body_a && bn != sp.body_b)
        continue;
      const std::int32_t other = bn == sp.body_a ? sp.body_b : sp.body_a;
      const double px = x0[2 * n], py = x0[2 * n + 1];
      const auto ix = static_cast<std::int64_t>(std::floor(px / h));
      const auto iy = static_cast<std::int64_t>(std::floor(py / h));
      double best = std::numeric_limits<double>::max(), best_xi = 0, best_gn = 0;
      std::int32_t best_seg = -1;
      for (std::int64_t di = -1; di <= 1; ++di)
        for (std::int64_t dj = -1; dj <= 1; ++dj)
        {
          auto it = grid.find(key(ix + di, iy + dj));
          if (it == grid.end())
            continue;
          for (const std::int32_t s : it->second)
          {
            const std::int32_t a = boundary.segments[2 * s], b = boundary.segments[2 * s + 1];
            if (node_body[a] != other)
              continue;
            const double ex = x0[2 * b] - x0[2 * a], ey = x0[2 * b + 1] - x0[2 * a + 1];
            const double l2 = ex * ex + ey * ey, l = std::sqrt(l2);
            const double xi = ((px - x0[2 * a]) * ex + (py - x0[2 * a + 1]) * ey) / l2;
            if (xi < -1e-9 || xi > 1 + 1e-9)
              continue;
            const double gn = ((px - x0[2 * a]) * ey - (py - x0[2 * a + 1]) * ex) / l;
            if ((ey * nrm[2 * n] - ex * nrm[2 * n + 1]) / l > -0.5)
              continue; // the segment does not face the node
            // Facing boundaries: within the tolerance, on either side
            // (meshes of neighbouring plies may overlap slightly).
            const double d = std::abs(gn);
            if (d <= sp.tolerance && d < best)
              best = d, best_seg = s, best_xi = std::clamp(xi, 0.0, 1.0), best_gn = gn;
          }
        }
      if (best_seg < 0)
        continue;
      node_.push_back(n);
      seg_a_.push_back(boundary.segments[2 * best_seg]);
      seg_b_.push_back(boundary.segments[2 * best_seg + 1]);
      spec_.push_back(static_cast<std::int32_t>(k));
      xi_.push_back(best_xi);
      area_.push_back(0.0); // set below from the facing segments
      gn0_.push_back(best_gn);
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
  // A bond's area: half the tributary length along the boundary segments
  // that face the interface (both ends bonded across the same interface),
  // times the thickness, halved for the two passes. Segments that only touch
  // the interface at a corner (the sides of a ply) do not count.
  {
    std::vector<std::int32_t> bidx(nn, -1);
    for (std::size_t i = 0; i < boundary.nodes.size(); ++i)
      bidx[boundary.nodes[i]] = static_cast<std::int32_t>(i);
    std::vector<std::int32_t> bond_spec(nn, -1);
    for (std::size_t i = 0; i < node_.size(); ++i)
      bond_spec[node_[i]] = spec_[i];
    for (std::size_t i = 0; i < node_.size(); ++i)
    {
      const std::int32_t n = node_[i], j = bidx[n];
      double a = 0;
      for (std::int32_t q = boundary.node_offsets[j]; q < boundary.node_offsets[j + 1]; ++q)
      {
        const std::int32_t sg = boundary.node_segments[q];
        const std::int32_t e0 = boundary.segments[2 * sg], e1 = boundary.segments[2 * sg + 1];
        const std::int32_t other = e0 == n ? e1 : e0;
        if (bond_spec[other] != spec_[i])
          continue;
        a += 0.5 * std::hypot(x0[2 * e1] - x0[2 * e0], x0[2 * e1 + 1] - x0[2 * e0 + 1]) *
             segment_thickness[sg];
      }
      area_[i] = 0.5 * a;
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
  return found;
}

double BondedInterfaces2D::add_forces(std::span<const double> x0, std::span<const double> u,
                                      std::span<double> f, double& dissipated)
{
  auto X = [&](std::int32_t n, int d) { return x0[2 * n + d] + u[2 * n + d]; };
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
    const std::int32_t s = node_[i], a = seg_a_[i], b = seg_b_[i];
    const double xa = X(a, 0), ya = X(a, 1), xb = X(b, 0), yb = X(b, 1);
    const double ex = xb - xa, ey = yb - ya, len = std::hypot(ex, ey);
    const double tx = ex / len, ty = ey / len, nx = ty, ny = -tx;
    const double w = xi_[i];
    const double px = (1 - w) * xa + w * xb, py = (1 - w) * ya + w * yb; // bonded material point
    const double rx = X(s, 0) - px, ry = X(s, 1) - py;
    const double dn = rx * nx + ry * ny - gn0_[i]; // opening along the target's normal
    const double dt = rx * tx + ry * ty;           // sliding along the target
    const auto& sp = specs_[spec_[i]];
    dn_out_[i] = dn;
    dt_out_[i] = dt;
    mix_out_[i] = dn > 0 ? std::abs(dt) / dn : 1e30;
    double tn = 0, tt = 0;
    if (sp.transition)
    {
      tn = sp.law.penalty * dn;
      tt = sp.law.penalty * dt;
      energy += area_[i] * 0.5 * sp.law.penalty * (dn * dn + dt * dt);
      ++st.intact;
    }
    else
    {
      const auto r = cohesive_update(sp.law, cs, dn, dt);
      tn = r.tn, tt = r.tt;
      energy += area_[i] * r.stored;
      dissipated += area_[i] * r.dissipated;
      dissipated_[spec_[i]] += area_[i] * r.dissipated;
      if (r.failed)
      {
        ++st.failed;
        if (--bond_count_[s] == 0)
          bonded_[s] = 0; // handed to frictional contact; no rebonding
        damage_out_[i] = 1;
        continue;
      }
      (cs.damage > 0 ? st.softening : st.intact) += 1;
    }
    // Force on the node: the traction pulls it back to the bonded point.
    const double Fx = -area_[i] * (tn * nx + tt * tx), Fy = -area_[i] * (tn * ny + tt * ty);
    // Target: -(1 - xi) F, -xi F and the couple lambda n that balances the
    // moment of the pair exactly.
    const double lambda = -(rx * Fy - ry * Fx) / len;
    f[2 * s] -= Fx;
    f[2 * s + 1] -= Fy;
    f[2 * a] -= -(1 - w) * Fx + lambda * nx;
    f[2 * a + 1] -= -(1 - w) * Fy + lambda * ny;
    f[2 * b] -= -w * Fx - lambda * nx;
    f[2 * b + 1] -= -w * Fy - lambda * ny;
    damage_out_[i] = cs.damage;
  }
  stats_ = st;
  return energy;
}

double BondedInterfaces2D::max_omega_squared(std::span<const double> node_mass) const
{
  double w2 = 0;
  for (std::size_t i = 0; i < node_.size(); ++i)
    w2 = std::max(w2, 4.0 * specs_[spec_[i]].law.penalty * area_[i] / node_mass[node_[i]]);
  return w2;
}

void BondedInterfaces2D::remap(const mesh::Boundary& boundary, std::span<const double> x0,
                               std::int32_t num_old_nodes,
                               std::span<const mesh::NodeRecipe> new_nodes)
{
  const auto nn = static_cast<std::int32_t>(x0.size() / 2);
  bonded_.resize(static_cast<std::size_t>(nn), 0);
  bond_count_.resize(static_cast<std::size_t>(nn), 0);
  if (new_nodes.empty() || node_.empty())
    return;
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
      const std::int32_t s = boundary.node_segments[k];
      if (boundary.segments[2 * s] == a && boundary.segments[2 * s + 1] == b)
        return true;
    }
    return false;
  };
  std::vector<std::uint8_t> in(static_cast<std::size_t>(nn), 0);
  std::vector<std::int32_t> members;
  for (std::size_t i = 0; i < node_.size(); ++i)
  {
    const std::int32_t a = seg_a_[i], b = seg_b_[i];
    if (is_segment(a, b))
      continue;
    // The nodes that descend from a and b: their copies and the nodes
    // inserted between them (recipes come after their parents).
    members = {a, b};
    in[a] = in[b] = 1;
    for (std::size_t k = 0; k < new_nodes.size(); ++k)
    {
      const auto& r = new_nodes[k];
      if (in[r.a] && in[r.b])
      {
        const auto n = static_cast<std::int32_t>(num_old_nodes + k);
        in[n] = 1;
        members.push_back(n);
      }
    }
    const double px = (1 - xi_[i]) * x0[2 * a] + xi_[i] * x0[2 * b];
    const double py = (1 - xi_[i]) * x0[2 * a + 1] + xi_[i] * x0[2 * b + 1];
    double best = std::numeric_limits<double>::infinity();
    for (const std::int32_t m : members)
    {
      const std::int32_t bi = bindex(m);
      if (bi < 0)
        continue;
      for (std::int32_t k = boundary.node_offsets[bi]; k < boundary.node_offsets[bi + 1]; ++k)
      {
        const std::int32_t s = boundary.node_segments[k];
        const std::int32_t sa = boundary.segments[2 * s], sb = boundary.segments[2 * s + 1];
        if (!in[sa] || !in[sb])
          continue;
        const double ex = x0[2 * sb] - x0[2 * sa], ey = x0[2 * sb + 1] - x0[2 * sa + 1];
        const double l2 = ex * ex + ey * ey;
        const double t =
            std::clamp(((px - x0[2 * sa]) * ex + (py - x0[2 * sa + 1]) * ey) / l2, 0.0, 1.0);
        const double d = std::hypot(x0[2 * sa] + t * ex - px, x0[2 * sa + 1] + t * ey - py);
        if (d < best)
          best = d, seg_a_[i] = sa, seg_b_[i] = sb, xi_[i] = t;
      }
    }
    for (const std::int32_t m : members)
      in[m] = 0;
  }
}

void BondedInterfaces2D::renumber_nodes(std::span<const std::int32_t> new_node)
{
  for (auto* v : {&node_, &seg_a_, &seg_b_})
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

std::size_t BondedInterfaces2D::memory_bytes() const
{
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return b(node_) + b(seg_a_) + b(seg_b_) + b(spec_) + b(xi_) + b(area_) + b(gn0_) + b(state_) +
         b(bonded_) + b(bond_count_) + b(damage_out_) + b(dn_out_) + b(dt_out_) + b(mix_out_);
}

} // namespace fdem::contact
