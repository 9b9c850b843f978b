#include "contact/bonded_interface.h"

#include "contact/bond_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <unordered_map>

namespace fdem::contact
{

void BondTable::clear()
{
  node.clear(), spec.clear(), facet.clear(), w.clear();
  area.clear(), gn0.clear(), state.clear();
}

void BondTable::append_copy(int d, std::size_t i, std::int32_t n, double a)
{
  node.push_back(n);
  spec.push_back(spec[i]);
  for (int l = 0; l < d; ++l)
  {
    const std::int32_t v = facet[d * i + l];
    facet.push_back(v);
  }
  for (int l = 0; l < d - 1; ++l)
  {
    const double v = w[(d - 1) * i + l];
    w.push_back(v);
  }
  area.push_back(a);
  const double g = gn0[i];
  gn0.push_back(g);
  const CohesiveState st = state[i];
  state.push_back(st);
}

std::size_t BondTable::memory_bytes() const
{
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return b(node) + b(spec) + b(facet) + b(w) + b(area) + b(gn0) + b(state);
}

namespace
{

/// Facets binned on a hashed grid of cells of size h (at least a facet's
/// extent plus twice the largest tolerance). Box binning: a facet goes into
/// every cell its box grown by the tolerance overlaps, a node looks into its
/// own cell. Centre binning: a facet goes into the cell of its centre, a
/// node looks into the 3^D cells around its own (the first axis slowest).
template <int D, bool by_box> class FacetGrid
{
public:
  FacetGrid(double h, double tolerance) : h_(h), tol_(tolerance) {}

  void add(std::int32_t t, const double* lo, const double* hi)
  {
    if constexpr (by_box)
    {
      std::int64_t r[D], q[D];
      for (int d = 0; d < D; ++d)
        r[d] = q[d] = cell(lo[d] - tol_);
      // Every cell from cell(lo - tol) to cell(hi + tol), the last axis fastest.
      while (true)
      {
        auto& v = cells_[key(q)];
        if (v.empty() || v.back() != t) // hash collisions of the cells of one facet
          v.push_back(t);
        int d = D - 1;
        for (; d >= 0; --d)
        {
          if (++q[d] <= cell(hi[d] + tol_))
            break;
          q[d] = r[d];
        }
        if (d < 0)
          break;
      }
    }
    else
    {
      std::int64_t c[D];
      for (int d = 0; d < D; ++d)
        c[d] = cell(0.5 * (lo[d] + hi[d]));
      cells_[key(c)].push_back(t);
    }
  }

  /// visit(t) for every facet t binned near point p.
  template <class Visit> void near(const double* p, Visit&& visit) const
  {
    std::int64_t c[D];
    for (int d = 0; d < D; ++d)
      c[d] = cell(p[d]);
    if constexpr (by_box)
      visit_cell(c, visit);
    else
    {
      constexpr int n = D == 2 ? 9 : 27;
      for (int m = 0; m < n; ++m)
      {
        std::int64_t q[D];
        for (int d = D - 1, r = m; d >= 0; --d, r /= 3)
          q[d] = c[d] + r % 3 - 1;
        visit_cell(q, visit);
      }
    }
  }

private:
  std::int64_t cell(double v) const { return static_cast<std::int64_t>(std::floor(v / h_)); }
  static std::uint64_t key(const std::int64_t* c)
  {
    constexpr std::uint64_t prime[3] = {73856093ULL, 19349663ULL, 83492791ULL};
    std::uint64_t k = 0;
    for (int d = 0; d < D; ++d)
      k ^= static_cast<std::uint64_t>(c[d]) * prime[d];
    return k;
  }
  template <class Visit> void visit_cell(const std::int64_t* c, Visit& visit) const
  {
    const auto it = cells_.find(key(c));
    if (it != cells_.end())
      for (const std::int32_t t : it->second)
        visit(t);
  }

  double h_, tol_;
  std::unordered_map<std::uint64_t, std::vector<std::int32_t>> cells_;
};

} // namespace

std::vector<std::int64_t> BondedInterfaces::build(const mesh::Surface& surface,
                                                  std::span<const std::int32_t> node_body,
                                                  std::span<const double> x0,
                                                  std::vector<InterfaceSpec> specs)
{
  dim_ = surface.dim;
  specs_ = std::move(specs);
  return dim_ == 3 ? build_d<3>(surface, node_body, x0) : build_d<2>(surface, node_body, x0);
}

template <int D>
std::vector<std::int64_t> BondedInterfaces::build_d(const mesh::Surface& surface,
                                                    std::span<const std::int32_t> node_body,
                                                    std::span<const double> x0)
{
  using G = bond_geometry::Traits<D>;
  dissipated_.assign(specs_.size(), 0.0);
  bonds_.clear();
  const auto nn = static_cast<std::int32_t>(node_body.size());
  std::vector<std::int64_t> found(specs_.size(), 0);
  initially_cracked_.assign(specs_.size(), 0);
  const bond_geometry::SurfaceFacets sf = G::facets(surface, x0);
  const auto boundary_nodes = sf.nodes;
  const auto nf = static_cast<std::int32_t>(sf.facets.size() / D);
  // Outward normal of every boundary node: a node bonds only to a facet
  // that faces it (normals within 60 degrees of opposite), so that the
  // corner node of a ply does not bond to the side of its neighbour that it
  // touches at the same point.
  const std::vector<double> nrm = G::node_normals(surface, x0, nn);

  double tol_max = 0;
  for (const auto& sp : specs_)
    tol_max = std::max(tol_max, sp.tolerance);
  double ext = 0;
  for (std::int32_t t = 0; t < nf; ++t)
    ext = std::max(ext, G::extent(&sf.facets[D * static_cast<std::size_t>(t)], x0));
  FacetGrid<D, G::bin_by_box> grid(std::max(ext + 2 * tol_max, std::numeric_limits<double>::min()),
                                   tol_max);
  for (std::int32_t t = 0; t < nf; ++t)
  {
    const std::int32_t* fn = &sf.facets[D * static_cast<std::size_t>(t)];
    double lo[D], hi[D];
    for (int d = 0; d < D; ++d)
    {
      lo[d] = hi[d] = x0[D * static_cast<std::size_t>(fn[0]) + d];
      for (int j = 1; j < D; ++j)
      {
        const double v = x0[D * static_cast<std::size_t>(fn[j]) + d];
        lo[d] = std::min(lo[d], v), hi[d] = std::max(hi[d], v);
      }
    }
    grid.add(t, lo, hi);
  }

  // Node n of one body against the facets of body `other` near it: the
  // closest facet within the tolerance, on either side (meshes of
  // neighbouring plies may overlap slightly), becomes its bond.
  auto search = [&](std::size_t k, std::int32_t n, std::int32_t other)
  {
    const auto& sp = specs_[k];
    const double* p = &x0[D * static_cast<std::size_t>(n)];
    const double* nv = &nrm[D * static_cast<std::size_t>(n)];
    double best = std::numeric_limits<double>::max();
    std::int32_t best_facet = -1;
    bond_geometry::Candidate<D> bc;
    grid.near(p,
              [&](std::int32_t t)
              {
                const std::int32_t* fn = &sf.facets[D * static_cast<std::size_t>(t)];
                if (node_body[fn[0]] != other)
                  return;
                const auto c = G::project(x0, p, fn, nv);
                if (!c.ok)
                  return;
                const double d = std::abs(c.gap);
                if (d <= sp.tolerance && d < best)
                  best = d, best_facet = t, bc = c;
              });
    if (best_facet < 0)
      return;
    bonds_.node.push_back(n);
    const std::int32_t* fn = &sf.facets[D * static_cast<std::size_t>(best_facet)];
    bonds_.facet.insert(bonds_.facet.end(), fn, fn + D);
    bonds_.w.insert(bonds_.w.end(), bc.w, bc.w + D - 1);
    bonds_.spec.push_back(static_cast<std::int32_t>(k));
    bonds_.area.push_back(0.0); // set below from the faces on the interface
    bonds_.gn0.push_back(bc.gap);
    CohesiveState st;
    if (std::binary_search(sp.cracked_nodes.begin(), sp.cracked_nodes.end(), n))
    {
      st.damage = 1; // an initial crack: failed from the start, dissipates nothing
      ++initially_cracked_[k];
    }
    bonds_.state.push_back(st);
    ++found[k];
  };

  // Boundary nodes grouped by body (counting sort), for bodies_in_turn.
  std::int32_t num_bodies = 0;
  std::vector<std::int32_t> body_off, body_nodes;
  if constexpr (G::bodies_in_turn)
  {
    for (std::int32_t n = 0; n < nn; ++n)
      num_bodies = std::max(num_bodies, node_body[n] + 1);
    for (const auto& sp : specs_)
      num_bodies = std::max({num_bodies, sp.body_a + 1, sp.body_b + 1});
    body_off.assign(static_cast<std::size_t>(num_bodies) + 1, 0);
    for (const std::int32_t n : boundary_nodes)
      ++body_off[node_body[n] + 1];
    std::partial_sum(body_off.begin(), body_off.end(), body_off.begin());
    body_nodes.resize(boundary_nodes.size());
    std::vector<std::int32_t> fill(body_off.begin(), body_off.end() - 1);
    for (const std::int32_t n : boundary_nodes)
      body_nodes[fill[node_body[n]]++] = n;
  }
  std::vector<std::int32_t> spec_begin(specs_.size() + 1, 0);
  for (std::size_t k = 0; k < specs_.size(); ++k)
  {
    const auto& sp = specs_[k];
    spec_begin[k] = static_cast<std::int32_t>(bonds_.size());
    if constexpr (G::bodies_in_turn)
    {
      for (const std::int32_t bn : {sp.body_a, sp.body_b})
      {
        if (bn == sp.body_b && sp.body_a == sp.body_b)
          break;
        const std::int32_t other = bn == sp.body_a ? sp.body_b : sp.body_a;
        for (std::int32_t j = body_off[bn]; j < body_off[bn + 1]; ++j)
          search(k, body_nodes[j], other);
      }
    }
    else
      for (const std::int32_t n : boundary_nodes)
      {
        const std::int32_t bn = node_body[n];
        if (bn == sp.body_a || bn == sp.body_b)
          search(k, n, bn == sp.body_a ? sp.body_b : sp.body_a);
      }
  }
  spec_begin[specs_.size()] = static_cast<std::int32_t>(bonds_.size());

  // A bond's area: the node's share of the faces whose nodes are all bonded
  // across the same interface (faces that only touch the interface at a
  // corner or along an edge, the sides of a ply, do not count), halved for
  // the two passes.
  {
    constexpr int S = G::face_nodes;
    const std::size_t nfaces = sf.share.size();
    std::vector<std::int32_t> node_face_off(static_cast<std::size_t>(nn) + 1, 0), node_face;
    for (std::size_t f = 0; f < nfaces; ++f)
      for (int j = 0; j < S; ++j)
        if (const std::int32_t n = sf.faces[S * f + j]; n >= 0)
          ++node_face_off[n + 1];
    std::partial_sum(node_face_off.begin(), node_face_off.end(), node_face_off.begin());
    node_face.resize(node_face_off.back());
    std::vector<std::int32_t> fill(node_face_off.begin(), node_face_off.end() - 1);
    for (std::size_t f = 0; f < nfaces; ++f)
      for (int j = 0; j < S; ++j)
        if (const std::int32_t n = sf.faces[S * f + j]; n >= 0)
          node_face[fill[n]++] = static_cast<std::int32_t>(f);
    std::vector<std::int32_t> mark(static_cast<std::size_t>(nn), -1);
    for (std::size_t k = 0; k < specs_.size(); ++k)
    {
      const auto ks = static_cast<std::int32_t>(k);
      for (std::int32_t i = spec_begin[k]; i < spec_begin[k + 1]; ++i)
        mark[bonds_.node[i]] = ks;
      for (std::int32_t i = spec_begin[k]; i < spec_begin[k + 1]; ++i)
      {
        const std::int32_t n = bonds_.node[i];
        double a = 0;
        for (std::int32_t q = node_face_off[n]; q < node_face_off[n + 1]; ++q)
        {
          const std::int32_t* fn = &sf.faces[S * static_cast<std::size_t>(node_face[q])];
          bool all = true;
          for (int j = 0; j < S && all; ++j)
            all = fn[j] < 0 || mark[fn[j]] == ks;
          if (all)
            a += sf.share[node_face[q]];
        }
        bonds_.area[i] = 0.5 * a;
      }
    }
  }
  bonded_.assign(nn, 0);
  bond_count_.assign(nn, 0);
  count_bonded();
  const std::size_t nb = bonds_.size();
  damage_out_.assign(nb, 0.0);
  dn_out_.assign(nb, 0.0);
  dt_out_.assign(nb, 0.0);
  mix_out_.assign(nb, 0.0);
  for (std::size_t i = 0; i < nb; ++i)
    damage_out_[i] = bonds_.state[i].damage;
  stats_ = {};
  stats_.bonds = static_cast<std::int64_t>(nb);
  stats_.failed =
      std::accumulate(initially_cracked_.begin(), initially_cracked_.end(), std::int64_t{0});
  stats_.intact = stats_.bonds - stats_.failed;
  return found;
}

void BondedInterfaces::count_bonded()
{
  std::fill(bond_count_.begin(), bond_count_.end(), 0);
  for (std::size_t i = 0; i < bonds_.size(); ++i)
    if (bonds_.state[i].damage < 1)
      ++bond_count_[bonds_.node[i]];
  for (std::size_t n = 0; n < bonded_.size(); ++n)
    bonded_[n] = bond_count_[n] > 0;
}

double BondedInterfaces::add_forces(std::span<const double> x0, std::span<const double> u,
                                    std::span<double> f, double& dissipated)
{
  return dim_ == 3 ? add_forces_d<3>(x0, u, f, dissipated) : add_forces_d<2>(x0, u, f, dissipated);
}

template <int D>
double BondedInterfaces::add_forces_d(std::span<const double> x0, std::span<const double> u,
                                      std::span<double> f, double& dissipated)
{
  using G = bond_geometry::Traits<D>;
  double energy = 0;
  BondStats st;
  const std::size_t nb = bonds_.size();
  st.bonds = static_cast<std::int64_t>(nb);
  const std::int32_t* node = bonds_.node.data();
  const std::int32_t* spec = bonds_.spec.data();
  const std::int32_t* facet = bonds_.facet.data();
  const double* w = bonds_.w.data();
  const double* area = bonds_.area.data();
  const double* gn0 = bonds_.gn0.data();
  CohesiveState* state = bonds_.state.data();
  for (std::size_t i = 0; i < nb; ++i)
  {
    CohesiveState& cs = state[i];
    damage_out_[i] = cs.damage;
    if (cs.damage >= 1)
    {
      ++st.failed;
      continue;
    }
    const std::int32_t s = node[i];
    const std::int32_t* fn = facet + D * i;
    const auto o = G::open(x0, u, s, fn, w + (D - 1) * i, gn0[i]);
    const double dn = o.dn, dt = o.dt;
    const auto& sp = specs_[spec[i]];
    dn_out_[i] = dn;
    dt_out_[i] = dt;
    mix_out_[i] = dn > 0 ? std::abs(dt) / dn : 1e30;
    double tn = 0, tt = 0;
    if (sp.transition)
    {
      tn = sp.law.penalty * dn;
      tt = sp.law.penalty * dt;
      energy += area[i] * 0.5 * sp.law.penalty * (dn * dn + dt * dt);
      ++st.intact;
    }
    else
    {
      const auto r = cohesive_update(sp.law, cs, dn, dt);
      tn = r.tn, tt = r.tt;
      energy += area[i] * r.stored;
      dissipated += area[i] * r.dissipated;
      dissipated_[spec[i]] += area[i] * r.dissipated;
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
    G::apply(o, area[i], tn, tt, s, fn, f);
    damage_out_[i] = cs.damage;
  }
  stats_ = st;
  return energy;
}

double BondedInterfaces::max_omega_squared(std::span<const double> node_mass) const
{
  double w2 = 0;
  for (std::size_t i = 0; i < bonds_.size(); ++i)
    w2 = std::max(w2, 4.0 * specs_[bonds_.spec[i]].law.penalty * bonds_.area[i] /
                          node_mass[bonds_.node[i]]);
  return w2;
}

void BondedInterfaces::remap(const mesh::Surface& surface, std::span<const double> x0,
                             std::int32_t num_old_nodes,
                             std::span<const mesh::NodeRecipe> new_nodes)
{
  if (dim_ == 3)
    remap_d<3>(surface, x0, num_old_nodes, new_nodes);
  else
    remap_d<2>(surface, x0, num_old_nodes, new_nodes);
}

template <int D>
void BondedInterfaces::remap_d(const mesh::Surface& surface, std::span<const double> x0,
                               std::int32_t num_old_nodes,
                               std::span<const mesh::NodeRecipe> new_nodes)
{
  const auto nn = static_cast<std::size_t>(x0.size() / D);
  bonded_.resize(nn, 0);
  bond_count_.resize(nn, 0);
  if (new_nodes.empty() || empty())
    return;
  const std::size_t nb0 = bonds_.size();
  bond_geometry::Traits<D>::remap(bonds_, surface, x0, num_old_nodes, new_nodes);
  count_bonded();
  for (auto* v : {&damage_out_, &dn_out_, &dt_out_, &mix_out_})
    v->resize(bonds_.size(), 0.0);
  for (std::size_t i = nb0; i < bonds_.size(); ++i)
    damage_out_[i] = bonds_.state[i].damage;
  stats_.bonds = static_cast<std::int64_t>(bonds_.size());
}

void BondedInterfaces::renumber_nodes(std::span<const std::int32_t> new_node)
{
  for (auto* v : {&bonds_.node, &bonds_.facet})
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

std::size_t BondedInterfaces::memory_bytes() const
{
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return bonds_.memory_bytes() + b(bonded_) + b(bond_count_) + b(damage_out_) + b(dn_out_) +
         b(dt_out_) + b(mix_out_);
}

} // namespace fdem::contact
