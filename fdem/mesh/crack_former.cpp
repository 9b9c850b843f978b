#include "mesh/crack_former.h"
#include "mesh/crack_former_3d.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <numeric>
#include <unordered_map>

namespace fdem::mesh
{

double triangle_quality(const double* p0, const double* p1, const double* p2)
{
  const double ax = p1[0] - p0[0], ay = p1[1] - p0[1];
  const double bx = p2[0] - p0[0], by = p2[1] - p0[1];
  const double cx = p2[0] - p1[0], cy = p2[1] - p1[1];
  const double area2 = ax * by - ay * bx;
  const double l2 = ax * ax + ay * ay + bx * bx + by * by + cx * cx + cy * cy;
  return l2 > 0 ? 2 * std::sqrt(3.0) * area2 / l2 : -1.0;
}

namespace
{
/// Node -> cells: a CSR table of the mesh as it was at the start of the
/// batch, with edited lists for the nodes the batch touched.
class NodeCells
{
public:
  NodeCells(std::span<const std::int32_t> cells, std::int32_t num_nodes) : base_(num_nodes)
  {
    off_.assign(static_cast<std::size_t>(num_nodes) + 1, 0);
    for (auto n : cells)
      ++off_[n + 1];
    std::partial_sum(off_.begin(), off_.end(), off_.begin());
    adj_.resize(cells.size());
    std::vector<std::int32_t> fill(off_.begin(), off_.end() - 1);
    for (std::size_t i = 0; i < cells.size(); ++i)
      adj_[fill[cells[i]]++] = static_cast<std::int32_t>(i / 3);
  }
  std::span<const std::int32_t> of(std::int32_t n) const
  {
    if (auto it = mod_.find(n); it != mod_.end())
      return it->second;
    if (n >= base_)
      return {};
    return {adj_.data() + off_[n], static_cast<std::size_t>(off_[n + 1] - off_[n])};
  }
  void add(std::int32_t n, std::int32_t c) { edit(n).push_back(c); }
  void remove(std::int32_t n, std::int32_t c)
  {
    auto& v = edit(n);
    v.erase(std::remove(v.begin(), v.end(), c), v.end());
  }

private:
  std::vector<std::int32_t>& edit(std::int32_t n)
  {
    auto [it, inserted] = mod_.try_emplace(n);
    if (inserted && n < base_)
      it->second.assign(adj_.begin() + off_[n], adj_.begin() + off_[n + 1]);
    return it->second;
  }
  std::int32_t base_;
  std::vector<std::int32_t> off_, adj_;
  std::unordered_map<std::int32_t, std::vector<std::int32_t>> mod_;
};

class Editor
{
public:
  Editor(std::vector<double>& x, std::vector<std::int32_t>& cells, std::vector<std::uint8_t>& flags,
         TopologyChange& change, const CrackOptions& opt)
      : x_(x), cells_(cells), flags_(flags), ch_(change), opt_(opt),
        nc_(cells, static_cast<std::int32_t>(x.size() / 2))
  {
  }

  std::int32_t node(std::int32_t c, int k) const { return cells_[3 * c + k]; }
  const double* pos(std::int32_t n) const { return x_.data() + 2 * n; }

  /// The point (1 - t) a + t b of edge (a, b).
  std::array<double, 2> point(std::int32_t a, std::int32_t b, double t) const
  {
    return {(1 - t) * pos(a)[0] + t * pos(b)[0], (1 - t) * pos(a)[1] + t * pos(b)[1]};
  }
  /// Twice the area of cell c.
  double area2(std::int32_t c) const
  {
    const double *p0 = pos(node(c, 0)), *p1 = pos(node(c, 1)), *p2 = pos(node(c, 2));
    return (p1[0] - p0[0]) * (p2[1] - p0[1]) - (p1[1] - p0[1]) * (p2[0] - p0[0]);
  }

  /// Local index of node n in cell c, or -1.
  int local(std::int32_t c, std::int32_t n) const
  {
    for (int k = 0; k < 3; ++k)
      if (cells_[3 * c + k] == n)
        return k;
    return -1;
  }

  /// The cells that have both a and b (at most two in a valid mesh).
  std::vector<std::int32_t> cells_with_edge(std::int32_t a, std::int32_t b) const
  {
    std::vector<std::int32_t> r;
    for (auto c : nc_.of(a))
      if (local(c, b) >= 0)
        r.push_back(c);
    return r;
  }

  /// Local edge of c between a and b (edge k runs from node k to k+1), or -1.
  int edge(std::int32_t c, std::int32_t a, std::int32_t b) const
  {
    const int ka = local(c, a), kb = local(c, b);
    if (ka < 0 || kb < 0)
      return -1;
    return (ka + 1) % 3 == kb ? ka : kb;
  }

  /// A node with a flagged edge at it: on a crack (a face or its tip).
  bool on_crack(std::int32_t n) const
  {
    for (auto c : nc_.of(n))
    {
      const int k = local(c, n);
      if (flags_[c] & (1u << k) || flags_[c] & (1u << ((k + 2) % 3)))
        return true;
    }
    return false;
  }

  /// A node on the outer free boundary (not on a crack face).
  bool exterior_node(std::int32_t n) const { return boundary_node(n) && !on_crack(n); }

  /// When n is a crack tip (its flagged edges all run one way), the unit
  /// vector ahead of it: away from the crack.
  bool tip_direction(std::int32_t n, double ahead[2]) const
  {
    int count = 0;
    double dir[2] = {0, 0};
    for (auto c : nc_.of(n))
    {
      const int k = local(c, n);
      for (const int e : {k, (k + 2) % 3})
      {
        if (!(flags_[c] & (1u << e)))
          continue;
        const std::int32_t m = e == k ? node(c, (k + 1) % 3) : node(c, (k + 2) % 3);
        double u[2] = {pos(m)[0] - pos(n)[0], pos(m)[1] - pos(n)[1]};
        const double l = std::hypot(u[0], u[1]);
        u[0] /= l, u[1] /= l;
        if (count == 0)
          dir[0] = u[0], dir[1] = u[1], count = 1;
        else if (u[0] * dir[0] + u[1] * dir[1] < 1 - 1e-9)
          count = 2;
      }
    }
    if (count != 1)
      return false;
    ahead[0] = -dir[0], ahead[1] = -dir[1];
    return true;
  }

  bool flagged(std::int32_t a, std::int32_t b) const
  {
    for (auto c : cells_with_edge(a, b))
      if (flags_[c] & (1u << edge(c, a, b)))
        return true;
    return false;
  }

  void flag_edge(std::int32_t a, std::int32_t b)
  {
    for (auto c : cells_with_edge(a, b))
      flags_[c] |= static_cast<std::uint8_t>(1u << edge(c, a, b));
    touched_.push_back(a);
    touched_.push_back(b);
  }

  /// Insert a node at (1 - t) a + t b on edge (a, b) and divide every cell
  /// with that edge; refused (returns -1) when a child would have a quality
  /// below the limit.
  std::int32_t split_edge(std::int32_t a, std::int32_t b, double t)
  {
    const auto around = cells_with_edge(a, b);
    const auto P = point(a, b, t);
    for (auto c : around)
    {
      const int k = edge(c, a, b);
      const std::int32_t p = node(c, k), q = node(c, (k + 1) % 3), w = node(c, (k + 2) % 3);
      if (triangle_quality(pos(p), P.data(), pos(w)) < opt_.min_quality ||
          triangle_quality(P.data(), pos(q), pos(w)) < opt_.min_quality)
        return -1;
    }
    const auto np = static_cast<std::int32_t>(x_.size() / 2);
    x_.push_back(P[0]);
    x_.push_back(P[1]);
    ch_.new_nodes.push_back({a, b, t});
    for (auto c : around)
    {
      const int k = edge(c, a, b);
      const std::int32_t p = node(c, k), q = node(c, (k + 1) % 3), w = node(c, (k + 2) % 3);
      const unsigned f = flags_[c];
      const unsigned f_pq = (f >> k) & 1u, f_qw = (f >> ((k + 1) % 3)) & 1u,
                     f_wp = (f >> ((k + 2) % 3)) & 1u;
      // c becomes (p, P, w); the new cell is (P, q, w).
      cells_[3 * c] = p, cells_[3 * c + 1] = np, cells_[3 * c + 2] = w;
      flags_[c] = static_cast<std::uint8_t>(f_pq | (f_wp << 2));
      const auto nc = static_cast<std::int32_t>(cells_.size() / 3);
      cells_.insert(cells_.end(), {np, q, w});
      flags_.push_back(static_cast<std::uint8_t>(f_pq | (f_qw << 1)));
      ch_.cell_parent.push_back(ch_.cell_parent[c]);
      if (auto it = pieces_.find(ch_.cell_parent[c]); it != pieces_.end())
        it->second.push_back(nc);
      nc_.add(np, c);
      nc_.add(np, nc);
      nc_.remove(q, c);
      nc_.add(q, nc);
      nc_.add(w, nc);
    }
    return np;
  }

  /// Where the line through o along d meets edge (a, b): the parameter t
  /// on the edge, or NaN when it does not meet it.
  static double cut(const double* o, const double* d, const double* pa, const double* pb)
  {
    const double ex = pb[0] - pa[0], ey = pb[1] - pa[1];
    const double den = d[0] * ey - d[1] * ex;
    if (std::abs(den) < 1e-12 * std::hypot(ex, ey))
      return std::nan("");
    // o + s d = pa + t e  ->  t = cross(o - pa, d) / cross(e, d) ... solved as:
    const double rx = o[0] - pa[0], ry = o[1] - pa[1];
    const double t = (rx * d[1] - ry * d[0]) / (ex * d[1] - ey * d[0]);
    return (t >= -1e-12 && t <= 1 + 1e-12) ? std::clamp(t, 0.0, 1.0) : std::nan("");
  }

  /// A crack from vertex v of the cell to the point t of edge (a, b)
  /// opposite it. Returns false when it is refused.
  bool crack_from_vertex(std::int32_t v, std::int32_t a, std::int32_t b, double t)
  {
    if (t < opt_.snap || t > 1 - opt_.snap)
      return crack_along(v, t < 0.5 ? a : b);
    const std::int32_t P = split_edge(a, b, t);
    if (P < 0)
      return crack_along(v, t < 0.5 ? a : b);
    flag_edge(v, P);
    ++ch_.splits;
    return true;
  }

  bool crack_along(std::int32_t a, std::int32_t b)
  {
    if (flagged(a, b) || cells_with_edge(a, b).size() < 2)
      return false; // a crack already, or the free boundary
    flag_edge(a, b);
    ++ch_.along_edges;
    return true;
  }

  /// Track the pieces of the requested cells (the cells a split divides).
  void track(std::span<const CrackRequest> requests)
  {
    for (const auto& r : requests)
      pieces_.try_emplace(r.cell, std::vector<std::int32_t>{r.cell});
  }
  const std::vector<std::int32_t>& pieces(std::int32_t cell) { return pieces_[cell]; }

  /// A node on the free boundary (some edge at it has one cell).
  bool boundary_node(std::int32_t n) const
  {
    for (auto c : nc_.of(n))
    {
      const int k = local(c, n);
      if (cells_with_edge(n, node(c, (k + 1) % 3)).size() == 1 ||
          cells_with_edge(n, node(c, (k + 2) % 3)).size() == 1)
        return true;
    }
    return false;
  }

  /// Whether a piece of the requested cell has a crack tip or the outer
  /// free boundary at a vertex: a crack formed there joins what exists.
  /// (A vertex on a crack face does not count: a crack started there would
  /// run beside the one that exists.)
  bool near_crack(std::int32_t cell) { return !starts(pieces(cell)).empty(); }

  /// Where a crack may start in a cell: at a crack tip (it must grow
  /// ahead of it) or, failing that, at a vertex on the free boundary.
  struct Start
  {
    std::int32_t node;
    bool tip;
    double ahead[2];
  };
  static const Start* find_start(const std::vector<Start>& st, std::int32_t n)
  {
    const auto it = std::find_if(st.begin(), st.end(), [n](const Start& o) { return o.node == n; });
    return it == st.end() ? nullptr : &*it;
  }

  std::vector<Start> starts(const std::vector<std::int32_t>& ps) const
  {
    std::vector<Start> r;
    // A cell that touches a crack starts none at the free boundary: it
    // would run beside that crack, cutting a sliver.
    bool touches_crack = false;
    for (const std::int32_t c : ps)
      for (int k = 0; k < 3; ++k)
        touches_crack = touches_crack || on_crack(node(c, k));
    for (const bool want_tip : {true, false})
    {
      if (!want_tip && touches_crack)
        break;
      for (const std::int32_t c : ps)
        for (int k = 0; k < 3; ++k)
        {
          Start st{node(c, k), want_tip, {0, 0}};
          const bool ok = want_tip ? tip_direction(st.node, st.ahead) : exterior_node(st.node);
          if (ok && !find_start(r, st.node))
            r.push_back(st);
        }
      if (!r.empty())
        break;
    }
    return r;
  }

  /// Join a crack tip of a piece to a vertex ahead of it (within 60
  /// degrees) that lies on another crack or on the free boundary, along
  /// their edge if it runs within 30 degrees of the crack direction: two crack fronts that pass
  /// each other within one element meet, and a crack one element from the boundary reaches it.
  bool join(const std::vector<std::int32_t>& ps, const double* d)
  {
    std::int32_t ba = -1, bb = -1;
    double bscore = std::cos(std::numbers::pi / 6);
    for (const std::int32_t c : ps)
      for (int k = 0; k < 3; ++k)
      {
        double ahead[2];
        const std::int32_t t = node(c, k);
        if (!tip_direction(t, ahead))
          continue;
        for (const int j : {(k + 1) % 3, (k + 2) % 3})
        {
          // The target: the outer free boundary, or the tip of a crack
          // coming the other way (fronts that meet head-on).
          const std::int32_t b = node(c, j);
          double ahead_b[2];
          const bool tip_b =
              tip_direction(b, ahead_b) && ahead_b[0] * ahead[0] + ahead_b[1] * ahead[1] < 0;
          if (!exterior_node(b) && !tip_b)
            continue;
          if (flagged(t, b) || cells_with_edge(t, b).size() < 2)
            continue;
          const double ex = pos(b)[0] - pos(t)[0], ey = pos(b)[1] - pos(t)[1];
          const double l = std::hypot(ex, ey);
          // Ahead of the tip and along the crack direction.
          if ((ex * ahead[0] + ey * ahead[1]) / l < 0.5)
            continue;
          const double score = std::abs(ex * d[0] + ey * d[1]) / l;
          if (score > bscore)
            bscore = score, ba = t, bb = b;
        }
      }
    return ba >= 0 && crack_along(ba, bb);
  }

  bool split(const CrackRequest& r)
  {
    const double d[2] = {r.dx, r.dy};
    const std::vector<std::int32_t> ps = pieces(r.cell);
    if (join(ps, d))
      return true;
    const auto st = starts(ps);
    // The line from a start vertex along the crack direction that cuts the
    // opposite edge of a piece nearest its middle (ahead of a tip).
    std::int32_t bc = -1;
    int best = -1;
    double best_t = 0, best_score = -1;
    for (const std::int32_t c : ps)
      for (int k = 0; k < 3; ++k)
      {
        const Start* it = find_start(st, node(c, k));
        if (!it)
          continue;
        const std::int32_t v = node(c, k), a = node(c, (k + 1) % 3), b = node(c, (k + 2) % 3);
        const double t = cut(pos(v), d, pos(a), pos(b));
        if (std::isnan(t))
          continue;
        const auto hit = point(a, b, t);
        const double px = hit[0] - pos(v)[0], py = hit[1] - pos(v)[1];
        if (it->tip && px * it->ahead[0] + py * it->ahead[1] <= 0.5 * std::hypot(px, py))
          continue; // it would turn by more than 60 degrees, or run back beside the crack
        const double score = std::min(t, 1 - t);
        if (score > best_score)
          bc = c, best = k, best_t = t, best_score = score;
      }
    if (bc >= 0 && crack_from_vertex(node(bc, best), node(bc, (best + 1) % 3),
                                     node(bc, (best + 2) % 3), best_t))
      return true;
    // The line misses the cell: open an edge of a piece at the start vertex
    // closest to the crack direction (within 45 degrees), so that the crack
    // stays connected.
    if (edge_from_start(ps, st, d, std::cos(std::numbers::pi / 4)))
      return true;
    // Through the centroid of the largest piece.
    const std::int32_t c = *std::max_element(ps.begin(), ps.end(),
                                             [&](std::int32_t p, std::int32_t q)
                                             { return std::abs(area2(p)) < std::abs(area2(q)); });
    return through_centroid(c, r);
  }

  /// Flag the unflagged edge of a piece from a start vertex (ahead of a
  /// tip) most nearly along d, if its |cos| exceeds min_cos.
  bool edge_from_start(const std::vector<std::int32_t>& ps, const std::vector<Start>& st,
                       const double* d, double min_cos)
  {
    std::int32_t ba = -1, bb = -1;
    double bscore = min_cos;
    for (const std::int32_t c : ps)
      for (int k = 0; k < 3; ++k)
      {
        const Start* it = find_start(st, node(c, k));
        if (!it)
          continue;
        for (const int j : {(k + 1) % 3, (k + 2) % 3})
        {
          const std::int32_t a = node(c, k), b = node(c, j);
          if (flagged(a, b) || cells_with_edge(a, b).size() < 2)
            continue;
          const double ex = pos(b)[0] - pos(a)[0], ey = pos(b)[1] - pos(a)[1];
          if (it->tip && ex * it->ahead[0] + ey * it->ahead[1] <= 0.5 * std::hypot(ex, ey))
            continue;
          const double score = std::abs(ex * d[0] + ey * d[1]) / std::hypot(ex, ey);
          if (score > bscore)
            bscore = score, ba = a, bb = b;
        }
      }
    return ba >= 0 && crack_along(ba, bb);
  }

  bool through_centroid(std::int32_t c, const CrackRequest& r)
  {
    const double d[2] = {r.dx, r.dy};
    const std::array<std::int32_t, 3> n{node(c, 0), node(c, 1), node(c, 2)};
    // Through the centroid.
    double g[2] = {0, 0};
    for (auto m : n)
      g[0] += pos(m)[0] / 3, g[1] += pos(m)[1] / 3;
    struct Hit
    {
      int edge;
      double t;
    };
    std::vector<Hit> hits;
    for (int k = 0; k < 3; ++k)
    {
      const double t = cut(g, d, pos(n[k]), pos(n[(k + 1) % 3]));
      if (!std::isnan(t))
        hits.push_back({k, t});
    }
    if (hits.size() < 2)
      return separate({c, r.dx, r.dy});
    if (hits.size() > 2)
    {
      // The line passes through a vertex: keep the two hits farthest apart.
      std::sort(hits.begin(), hits.end(),
                [](const Hit& p, const Hit& q)
                { return std::min(p.t, 1 - p.t) > std::min(q.t, 1 - q.t); });
      hits.resize(2);
    }
    // A hit near a vertex snaps to it.
    auto vertex_of = [&](const Hit& h) -> std::int32_t
    {
      if (h.t < opt_.snap)
        return n[h.edge];
      if (h.t > 1 - opt_.snap)
        return n[(h.edge + 1) % 3];
      return -1;
    };
    const std::int32_t v0 = vertex_of(hits[0]), v1 = vertex_of(hits[1]);
    if (v0 >= 0 && v1 >= 0)
      return v0 != v1 ? crack_along(v0, v1) : separate({c, r.dx, r.dy});
    if (v0 >= 0 || v1 >= 0)
    {
      const std::int32_t v = v0 >= 0 ? v0 : v1;
      const Hit& h = v0 >= 0 ? hits[1] : hits[0];
      const std::int32_t a = n[h.edge], b = n[(h.edge + 1) % 3];
      if (v == a || v == b)
        return separate({c, r.dx, r.dy});
      return crack_from_vertex(v, a, b, h.t);
    }
    // Two cut edges: a triangle at their common vertex and a quadrilateral,
    // cut on its shorter diagonal (chosen by the order of the two splits).
    const int e1 = hits[0].edge, e2 = hits[1].edge;
    const std::int32_t a1 = n[e1], b1 = n[(e1 + 1) % 3], a2 = n[e2], b2 = n[(e2 + 1) % 3];
    const std::int32_t cv = (a1 == a2 || a1 == b2) ? a1 : b1;
    const std::int32_t o1 = a1 == cv ? b1 : a1, o2 = a2 == cv ? b2 : a2;
    const double t1 = hits[0].t, t2 = hits[1].t;
    const auto P = point(a1, b1, t1), Q = point(a2, b2, t2);
    const double dP = std::hypot(P[0] - pos(o2)[0], P[1] - pos(o2)[1]);
    const double dQ = std::hypot(Q[0] - pos(o1)[0], Q[1] - pos(o1)[1]);
    // Split first the edge whose new node ends the shorter diagonal.
    const bool first_is_1 = dP <= dQ;
    const std::int32_t fa = first_is_1 ? a1 : a2, fb = first_is_1 ? b1 : b2;
    const std::int32_t sa = first_is_1 ? a2 : a1, sb = first_is_1 ? b2 : b1;
    const double ft = first_is_1 ? t1 : t2, st = first_is_1 ? t2 : t1;
    const std::int32_t F = split_edge(fa, fb, ft);
    if (F < 0)
      return separate({c, r.dx, r.dy});
    const std::int32_t S = split_edge(sa, sb, st);
    if (S < 0)
    {
      // The second cut would make a sliver: end the crack at the nearer
      // vertex of that edge (an edge of the mesh after the first split).
      const std::int32_t v = st < 0.5 ? sa : sb;
      flag_edge(F, v);
      ++ch_.splits;
      return true;
    }
    flag_edge(F, S);
    ++ch_.splits;
    return true;
  }

  /// Flag every edge of the cell that it shares with another cell.
  bool detach(std::int32_t c)
  {
    bool any = false;
    for (int k = 0; k < 3; ++k)
    {
      const std::int32_t a = node(c, k), b = node(c, (k + 1) % 3);
      if (!(flags_[c] >> k & 1u) && cells_with_edge(a, b).size() == 2)
        flag_edge(a, b), any = true;
    }
    return any;
  }

  /// Node separation: the crack runs along the edge of the cell from a
  /// start vertex (a tip, else the free boundary) most nearly along the
  /// crack direction.
  bool separate(const CrackRequest& r)
  {
    const double d[2] = {r.dx, r.dy};
    const std::vector<std::int32_t> ps{r.cell};
    return join(ps, d) || edge_from_start(ps, starts(ps), d, -1.0);
  }

  /// Separate the failed nodes: one copy of each touched node per group of
  /// its cells still joined across unflagged edges.
  void separate_nodes()
  {
    std::sort(touched_.begin(), touched_.end());
    touched_.erase(std::unique(touched_.begin(), touched_.end()), touched_.end());
    for (const std::int32_t n : touched_)
    {
      const auto fan_span = nc_.of(n);
      std::vector<std::int32_t> fan(fan_span.begin(), fan_span.end());
      std::sort(fan.begin(), fan.end());
      const std::size_t m = fan.size();
      std::vector<std::size_t> root(m);
      std::iota(root.begin(), root.end(), 0);
      auto find = [&](std::size_t i)
      {
        while (root[i] != i)
          i = root[i] = root[root[i]];
        return i;
      };
      for (std::size_t i = 0; i < m; ++i)
        for (std::size_t j = i + 1; j < m; ++j)
        {
          // Joined when they share an edge (n, o) that is flagged in neither.
          const std::int32_t ci = fan[i], cj = fan[j];
          for (int k = 0; k < 3; ++k)
          {
            const std::int32_t o = node(ci, k);
            if (o == n || local(cj, o) < 0)
              continue;
            const bool f =
                (flags_[ci] >> edge(ci, n, o)) & 1u || (flags_[cj] >> edge(cj, n, o)) & 1u;
            if (!f)
              root[find(i)] = find(j);
          }
        }
      // The group of the lowest cell keeps n; each other group gets a copy.
      std::vector<std::int32_t> copy_of_root(m, -1);
      copy_of_root[find(0)] = n;
      for (std::size_t i = 0; i < m; ++i)
      {
        const std::size_t r = find(i);
        if (copy_of_root[r] < 0)
        {
          copy_of_root[r] = static_cast<std::int32_t>(x_.size() / 2);
          x_.push_back(x_[2 * n]);
          x_.push_back(x_[2 * n + 1]);
          ch_.new_nodes.push_back({n, n, 0.0});
          ++ch_.separated_nodes;
        }
        const std::int32_t to = copy_of_root[r];
        if (to != n)
        {
          cells_[3 * fan[i] + local(fan[i], n)] = to;
          nc_.remove(n, fan[i]);
          nc_.add(to, fan[i]);
        }
      }
    }
    touched_.clear();
  }

private:
  std::vector<double>& x_;
  std::vector<std::int32_t>& cells_;
  std::vector<std::uint8_t>& flags_;
  TopologyChange& ch_;
  const CrackOptions& opt_;
  NodeCells nc_;
  std::vector<std::int32_t> touched_;
  std::unordered_map<std::int32_t, std::vector<std::int32_t>> pieces_;
};
} // namespace

TopologyChange form_cracks(std::vector<double>& x, std::vector<std::int32_t>& cells,
                           std::vector<std::uint8_t>& crack_edges,
                           std::span<const CrackRequest> requests, const CrackOptions& options)
{
  TopologyChange ch;
  ch.num_old_nodes = static_cast<std::int32_t>(x.size() / 2);
  ch.num_old_cells = static_cast<std::int32_t>(cells.size() / 3);
  ch.cell_parent.resize(static_cast<std::size_t>(ch.num_old_cells));
  std::iota(ch.cell_parent.begin(), ch.cell_parent.end(), 0);
  crack_edges.resize(static_cast<std::size_t>(ch.num_old_cells), 0);
  if (options.method == CrackMethod::none || requests.empty())
    return ch;
  Editor ed(x, cells, crack_edges, ch, options);
  ed.track(requests);
  // A crack starts at a crack tip or at the free boundary, so that cracks
  // stay connected: requests are taken in the order in which they join
  // what exists (the elements failing in one step may form one crack
  // across the body whatever their numbering); those that join nothing
  // are deferred.
  std::vector<std::uint8_t> pending(requests.size(), 1);
  for (std::size_t i = 0; i < requests.size(); ++i)
    if (requests[i].detach)
    {
      pending[i] = 0;
      if (ed.detach(requests[i].cell))
        ++ch.detached;
    }
  for (std::size_t done = 0; done < requests.size(); ++done)
  {
    if (std::find(pending.begin(), pending.end(), 1) == pending.end())
      break;
    std::size_t pick = requests.size();
    for (std::size_t i = 0; i < requests.size() && pick == requests.size(); ++i)
      if (pending[i] && ed.near_crack(requests[i].cell))
        pick = i;
    if (pick == requests.size())
      break; // the rest lie away from cracks and the free boundary: deferred
    pending[pick] = 0;
    const auto& r = requests[pick];
    const bool ok = options.method == CrackMethod::split ? ed.split(r) : ed.separate(r);
    if (ok)
      ch.cracked.push_back(r.cell);
    else
      ++ch.refused;
  }
  for (std::size_t i = 0; i < requests.size(); ++i)
    if (pending[i])
      ch.deferred.push_back(requests[i].cell);
  ed.separate_nodes();
  return ch;
}

std::int32_t connected_components(std::span<const std::int32_t> cells, std::int32_t num_nodes,
                                  std::vector<std::int32_t>& fragment)
{
  // Triangles: the general (CSR) version with 3 nodes per cell.
  std::vector<std::int32_t> offsets(cells.size() / 3 + 1);
  for (std::size_t c = 0; c < offsets.size(); ++c)
    offsets[c] = static_cast<std::int32_t>(3 * c);
  return connected_components(cells, offsets, num_nodes, fragment);
}

std::vector<std::uint8_t> boundary_edge_bits(std::span<const std::int32_t> cells,
                                             std::int32_t num_nodes)
{
  NodeCells nc(cells, num_nodes);
  const std::size_t ncell = cells.size() / 3;
  std::vector<std::uint8_t> bits(ncell, 0);
  for (std::size_t c = 0; c < ncell; ++c)
    for (int k = 0; k < 3; ++k)
    {
      const std::int32_t a = cells[3 * c + k], b = cells[3 * c + (k + 1) % 3];
      bool shared = false;
      for (auto o : nc.of(a))
        if (static_cast<std::size_t>(o) != c &&
            (cells[3 * o] == b || cells[3 * o + 1] == b || cells[3 * o + 2] == b))
          shared = true;
      if (!shared)
        bits[c] |= static_cast<std::uint8_t>(1u << k);
    }
  return bits;
}

std::vector<double> node_angle_sums(std::span<const double> x, std::span<const std::int32_t> cells)
{
  std::vector<double> sum(x.size() / 2, 0.0);
  for (std::size_t c = 0; c < cells.size() / 3; ++c)
    for (int k = 0; k < 3; ++k)
    {
      const std::int32_t n = cells[3 * c + k], a = cells[3 * c + (k + 1) % 3],
                         b = cells[3 * c + (k + 2) % 3];
      const double ax = x[2 * a] - x[2 * n], ay = x[2 * a + 1] - x[2 * n + 1];
      const double bx = x[2 * b] - x[2 * n], by = x[2 * b + 1] - x[2 * n + 1];
      sum[n] += std::atan2(ax * by - ay * bx, ax * bx + ay * by);
    }
  return sum;
}

} // namespace fdem::mesh
