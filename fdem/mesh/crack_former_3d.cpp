#include "mesh/crack_former_3d.h"

#include "mesh/bodies.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <numeric>
#include <unordered_map>

namespace fdem::mesh
{

namespace
{
/// Per cell face (8 c + f): the cell face on the other side (8 c' + f'), or
/// -1 (a boundary face).
std::vector<std::int64_t> face_neighbours(std::span<const std::int32_t> cells,
                                          std::span<const std::int32_t> offsets,
                                          std::span<const CellType> types)
{
  const auto nc = static_cast<std::int32_t>(types.size());
  std::vector<std::int64_t> nb(8 * static_cast<std::size_t>(nc), -1);
  std::unordered_map<FaceKey, std::int64_t, FaceKeyHash> seen;
  seen.reserve(static_cast<std::size_t>(nc) * 3);
  for (std::int32_t c = 0; c < nc; ++c)
  {
    const auto& ft = faces_of(types[c]);
    for (int f = 0; f < ft.count; ++f)
    {
      const std::int64_t cf = std::int64_t{8} * c + f;
      auto [it, inserted] = seen.try_emplace(face_key(cells, offsets[c], ft, f), cf);
      if (!inserted)
      {
        nb[cf] = it->second;
        nb[it->second] = cf;
      }
    }
  }
  return nb;
}

/// A change that keeps every node and cell (filled in as cracks form).
TopologyChange no_change(std::int32_t num_nodes, std::int32_t num_cells)
{
  TopologyChange ch;
  ch.num_old_nodes = num_nodes;
  ch.num_old_cells = num_cells;
  ch.cell_parent.resize(static_cast<std::size_t>(num_cells));
  std::iota(ch.cell_parent.begin(), ch.cell_parent.end(), 0);
  return ch;
}

bool face_has(std::span<const std::int32_t> cells, std::int32_t off, const FaceTable& ft, int f,
              std::int32_t n)
{
  for (int j = 0; j < 4; ++j)
    if (ft.nodes[f][j] >= 0 && cells[off + ft.nodes[f][j]] == n)
      return true;
  return false;
}
} // namespace

TopologyChange separate_faces_3d(std::vector<double>& x, std::vector<std::int32_t>& cells,
                                 std::span<const std::int32_t> offsets,
                                 std::span<const CellType> types,
                                 std::vector<std::uint8_t>& crack_faces,
                                 std::span<const CrackRequest> requests,
                                 const CrackOptions3D& options)
{
  const auto nc = static_cast<std::int32_t>(types.size());
  const auto nn = static_cast<std::int32_t>(x.size() / 3);
  TopologyChange ch = no_change(nn, nc);
  if (requests.empty())
    return ch;
  const auto nb = face_neighbours(cells, offsets, types);

  // Nodes on a crack face, and on the free boundary (a face with no
  // neighbour): where a new crack face may start.
  std::vector<std::uint8_t> on_crack(static_cast<std::size_t>(nn), 0),
      on_boundary(static_cast<std::size_t>(nn), 0);
  for (std::int32_t c = 0; c < nc; ++c)
  {
    const auto& ft = faces_of(types[c]);
    for (int f = 0; f < ft.count; ++f)
    {
      const bool crack = crack_faces[c] >> f & 1u;
      const bool free = nb[8 * static_cast<std::size_t>(c) + f] < 0 && !crack;
      // Only the vertical faces of wedges count as a boundary a crack can
      // start from; the triangles are the ply's top and bottom.
      const bool side = types[c] != CellType::wedge6 || f >= 2;
      for (int j = 0; j < 4; ++j)
        if (ft.nodes[f][j] >= 0)
        {
          const std::int32_t n = cells[offsets[c] + ft.nodes[f][j]];
          if (crack)
            on_crack[n] = 1;
          if (free && side)
            on_boundary[n] = 1;
        }
    }
  }

  // Cells around each node (CSR).
  std::vector<std::int32_t> node_off(static_cast<std::size_t>(nn) + 1, 0);
  for (std::int32_t c = 0; c < nc; ++c)
    for (std::int32_t i = offsets[c]; i < offsets[c + 1]; ++i)
      ++node_off[cells[i] + 1];
  std::partial_sum(node_off.begin(), node_off.end(), node_off.begin());
  std::vector<std::int32_t> node_cells(static_cast<std::size_t>(node_off.back()));
  {
    std::vector<std::int32_t> fill(node_off.begin(), node_off.end() - 1);
    for (std::int32_t c = 0; c < nc; ++c)
      for (std::int32_t i = offsets[c]; i < offsets[c + 1]; ++i)
        node_cells[fill[cells[i]]++] = c;
  }

  const double cos_join = std::cos(options.join_angle * std::numbers::pi / 180);
  std::vector<std::int32_t> touched; // nodes of faces flagged now
  const FaceTable& wft = faces_of(CellType::wedge6);
  // The choice for one request: the face to flag (-1: none usable), how
  // it joins what exists (2: a crack, 1: the free boundary, 0: neither),
  // or relieved: the cell already has a vertical edge on a crack face
  // within join_angle of the direction (the crack beside it carries its
  // opening, as the wake of a crack in 2D; it cracks no further line).
  struct Choice
  {
    int face = -1, joins = 0;
    bool relieved = false;
  };
  auto choose = [&](const CrackRequest& r)
  {
    Choice ch_out;
    const std::int32_t c = r.cell;
    const std::int32_t* n = &cells[offsets[c]];
    auto X = [&](int a) { return &x[3 * static_cast<std::size_t>(n[a])]; };
    // The wedge's axis, and the requested direction in the plane normal to it.
    double ax[3];
    for (int d = 0; d < 3; ++d)
      ax[d] = (X(3)[d] + X(4)[d] + X(5)[d] - X(0)[d] - X(1)[d] - X(2)[d]) / 3;
    const double la2 = ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2];
    auto in_plane = [&](double* v)
    {
      const double s = (v[0] * ax[0] + v[1] * ax[1] + v[2] * ax[2]) / la2;
      double l = 0;
      for (int d = 0; d < 3; ++d)
        v[d] -= s * ax[d], l += v[d] * v[d];
      l = std::sqrt(l);
      for (int d = 0; d < 3; ++d)
        v[d] = l > 0 ? v[d] / l : 0;
    };
    auto cos_to = [&](const double* p, const double* q, const double* dir)
    {
      double e[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
      in_plane(e);
      return std::abs(e[0] * dir[0] + e[1] * dir[1] + e[2] * dir[2]);
    };
    double dir[3] = {r.dx, r.dy, 0};
    in_plane(dir);
    double centroid[3] = {0, 0, 0};
    for (int a = 0; a < 6; ++a)
      for (int d = 0; d < 3; ++d)
        centroid[d] += X(a)[d] / 6;
    // The vertical faces: |cos| of the angle to the direction, whether they
    // can be flagged (shared with a neighbour, not yet a crack), how they
    // join.
    double cosk[3];
    bool usable[3];
    int joins[3];
    for (int k = 0; k < 3; ++k)
    {
      const int f = 2 + k;
      cosk[k] = cos_to(X(k), X((k + 1) % 3), dir);
      usable[k] = !(crack_faces[c] >> f & 1u) && nb[8 * static_cast<std::size_t>(c) + f] >= 0;
      int j = 0;
      for (int q = 0; q < 4; ++q)
      {
        const std::int32_t m = n[wft.nodes[f][q]];
        j = std::max(j, on_crack[m] ? 2 : on_boundary[m] ? 1 : 0);
      }
      joins[k] = j;
    }
    // Relieved: a vertical edge of the cell (bottom node k) on a crack face
    // of any cell around it that runs within join_angle of the direction.
    for (int k = 0; k < 3 && !ch_out.relieved; ++k)
    {
      const std::int32_t m = n[k];
      if (!on_crack[m])
        continue;
      for (std::int32_t i = node_off[m]; i < node_off[m + 1] && !ch_out.relieved; ++i)
      {
        const std::int32_t c2 = node_cells[i];
        if (types[c2] != CellType::wedge6 || !(crack_faces[c2] & 0x1c))
          continue;
        const std::int32_t* n2 = &cells[offsets[c2]];
        for (int f = 2; f < 5; ++f)
        {
          const double* p = &x[3 * static_cast<std::size_t>(n2[wft.nodes[f][0]])];
          const double* q = &x[3 * static_cast<std::size_t>(n2[wft.nodes[f][1]])];
          if (!(crack_faces[c2] >> f & 1u) ||
              (n2[wft.nodes[f][0]] != m && n2[wft.nodes[f][1]] != m) ||
              cos_to(p, q, dir) < cos_join)
            continue;
          // Beside the crack face (the cell's centroid projects within its
          // extent), not ahead of its tip, where the crack goes on.
          double t = 0, l2 = 0;
          for (int d = 0; d < 3; ++d)
          {
            const double e = q[d] - p[d];
            t += (centroid[d] - p[d]) * e;
            l2 += e * e;
          }
          ch_out.relieved = ch_out.relieved || (t > 0 && t < l2);
        }
      }
    }
    if (ch_out.relieved)
      return ch_out;
    int best = -1;
    for (int k = 0; k < 3; ++k)
      if (usable[k] && (best < 0 || cosk[k] > cosk[best]))
        best = k;
    if (best < 0)
      return ch_out;
    // A face within join_angle that joins better wins over the most
    // nearly parallel one.
    for (int k = 0; k < 3; ++k)
      if (usable[k] && cosk[k] >= cos_join && joins[k] > joins[best])
        best = k;
    ch_out.face = 2 + best;
    ch_out.joins = joins[best];
    return ch_out;
  };

  // Requests are taken one at a time, the one that joins an existing crack
  // first, else one that starts at the free boundary, else the first: a
  // row of failed cells becomes one crack grown from one end.
  std::vector<CrackRequest> pending;
  for (const auto& r : requests)
  {
    if (r.cell < 0 || r.cell >= nc || types[r.cell] != CellType::wedge6)
      ++ch.refused;
    else
      pending.push_back(r);
  }
  while (!pending.empty())
  {
    std::size_t pick = 0;
    Choice best;
    bool have = false;
    for (std::size_t i = 0; i < pending.size(); ++i)
    {
      const Choice c = choose(pending[i]);
      if (!have || c.relieved || (c.face >= 0 && (best.face < 0 || c.joins > best.joins)))
      {
        pick = i, best = c, have = true;
        if (c.relieved || c.joins == 2)
          break;
      }
    }
    const CrackRequest r = pending[pick];
    pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(pick));
    if (best.relieved)
    {
      ch.deferred.push_back(r.cell);
      continue;
    }
    if (best.face < 0)
    {
      ++ch.refused;
      continue;
    }
    const std::int32_t c = r.cell;
    const std::int32_t* n = &cells[offsets[c]];
    const int f = best.face;
    const std::int64_t other = nb[8 * static_cast<std::size_t>(c) + f];
    crack_faces[c] |= static_cast<std::uint8_t>(1u << f);
    crack_faces[other / 8] |= static_cast<std::uint8_t>(1u << (other % 8));
    for (int q = 0; q < 4; ++q)
    {
      const std::int32_t m = n[wft.nodes[f][q]];
      on_crack[m] = 1;
      touched.push_back(m);
    }
    ch.cracked.push_back(c);
    ++ch.along_edges;
  }
  if (touched.empty())
    return ch;

  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  // Separation: the cells around a node, joined across the unflagged faces
  // through it that they share; one node per group. The neighbour table
  // stays valid for this: a face not flagged keeps its nodes shared.
  std::vector<std::int32_t> local, root;
  for (const std::int32_t m : touched)
  {
    local.assign(node_cells.begin() + node_off[m], node_cells.begin() + node_off[m + 1]);
    const auto k = local.size();
    root.resize(k);
    std::iota(root.begin(), root.end(), 0);
    auto find = [&](std::size_t i)
    {
      while (root[i] != static_cast<std::int32_t>(i))
        i = static_cast<std::size_t>(root[i] = root[root[i]]);
      return i;
    };
    for (std::size_t i = 0; i < k; ++i)
    {
      const std::int32_t c = local[i];
      const auto& ft = faces_of(types[c]);
      for (int f = 0; f < ft.count; ++f)
      {
        const std::int64_t o = nb[8 * static_cast<std::size_t>(c) + f];
        if (o < 0 || (crack_faces[c] >> f & 1u) || !face_has(cells, offsets[c], ft, f, m))
          continue;
        const auto it = std::find(local.begin(), local.end(), static_cast<std::int32_t>(o / 8));
        if (it == local.end())
          continue;
        const std::size_t a = find(i), b = find(static_cast<std::size_t>(it - local.begin()));
        if (a != b)
          root[std::max(a, b)] = static_cast<std::int32_t>(std::min(a, b));
      }
    }
    // The group of the first cell keeps the node; each other group gets a copy.
    std::vector<std::int32_t> copy_of(k, -1);
    bool separated = false;
    for (std::size_t i = 0; i < k; ++i)
    {
      const std::size_t g = find(i);
      if (g == find(0))
        continue;
      if (copy_of[g] < 0)
      {
        copy_of[g] = nn + static_cast<std::int32_t>(ch.new_nodes.size());
        ch.new_nodes.push_back({m, m, 0.0});
        separated = true;
      }
      const std::int32_t c = local[i];
      for (std::int32_t j = offsets[c]; j < offsets[c + 1]; ++j)
        if (cells[j] == m)
          cells[j] = copy_of[g];
    }
    if (separated)
      ++ch.separated_nodes;
  }
  x.reserve(x.size() + 3 * ch.new_nodes.size());
  for (const auto& r : ch.new_nodes)
    for (int d = 0; d < 3; ++d)
      x.push_back(x[3 * static_cast<std::size_t>(r.a) + d]);
  return ch;
}

namespace
{
/// The 2D shadow of the wedges: their bottom triangles as a 2D mesh.
struct Shadow
{
  std::vector<std::int32_t> wedge;    ///< 3D cell of each 2D cell
  std::vector<std::int32_t> bot, top; ///< 3D bottom and top node of each 2D node
  std::vector<std::int32_t> index;    ///< per 3D node: its 2D node (bottom nodes), else -1
  std::string problem;
};

Shadow shadow_of(std::span<const double> x, std::span<const std::int32_t> cells,
                 std::span<const std::int32_t> offsets, std::span<const CellType> types)
{
  Shadow sh;
  const auto nn = x.size() / 3;
  sh.index.assign(nn, -1);
  std::vector<std::uint8_t> is_top(nn, 0);
  for (std::size_t c = 0; c < types.size(); ++c)
  {
    if (types[c] != CellType::wedge6)
      continue;
    const std::int32_t* n = &cells[offsets[c]];
    for (int k = 0; k < 3; ++k)
      is_top[n[k + 3]] = 1;
  }
  for (std::size_t c = 0; c < types.size() && sh.problem.empty(); ++c)
  {
    if (types[c] != CellType::wedge6)
      continue;
    const std::int32_t* n = &cells[offsets[c]];
    auto X = [&](int a, int d) { return x[3 * static_cast<std::size_t>(n[a]) + d]; };
    const double area2 =
        (X(1, 0) - X(0, 0)) * (X(2, 1) - X(0, 1)) - (X(1, 1) - X(0, 1)) * (X(2, 0) - X(0, 0));
    if (!(area2 > 0))
    {
      sh.problem =
          fmt::format("wedge {}: its bottom triangle is not counter-clockwise seen from +z", c);
      break;
    }
    for (int k = 0; k < 3; ++k)
    {
      const std::int32_t b = n[k], t = n[k + 3];
      if (is_top[b])
      {
        sh.problem = fmt::format("wedge {}: node {} is a bottom node of it and a top node of "
                                 "another wedge (a ply of more than one wedge layer)",
                                 c, b);
        break;
      }
      if (sh.index[b] < 0)
      {
        sh.index[b] = static_cast<std::int32_t>(sh.bot.size());
        sh.bot.push_back(b);
        sh.top.push_back(t);
      }
      else if (sh.top[sh.index[b]] != t)
      {
        sh.problem = fmt::format("wedge {}: its bottom node {} has two top nodes", c, b);
        break;
      }
    }
    sh.wedge.push_back(static_cast<std::int32_t>(c));
  }
  return sh;
}
} // namespace

std::string split_wedges_problem(std::span<const double> x, std::span<const std::int32_t> cells,
                                 std::span<const std::int32_t> offsets,
                                 std::span<const CellType> types)
{
  return shadow_of(x, cells, offsets, types).problem;
}

TopologyChange split_wedges_3d(std::vector<double>& x, std::vector<std::int32_t>& cells,
                               std::vector<std::int32_t>& offsets, std::vector<CellType>& types,
                               std::vector<std::uint8_t>& crack_faces,
                               std::span<const CrackRequest> requests, const CrackOptions& options)
{
  const auto nc = static_cast<std::int32_t>(types.size());
  const auto nn = static_cast<std::int32_t>(x.size() / 3);
  TopologyChange ch = no_change(nn, nc);
  if (requests.empty())
    return ch;
  Shadow sh = shadow_of(x, cells, offsets, types);
  if (!sh.problem.empty())
  {
    ch.refused = static_cast<std::int32_t>(requests.size());
    return ch;
  }
  const auto nw = static_cast<std::int32_t>(sh.wedge.size());
  std::vector<std::int32_t> w_of(static_cast<std::size_t>(nc), -1);
  for (std::int32_t i = 0; i < nw; ++i)
    w_of[sh.wedge[i]] = i;
  // The 2D mesh: x, y of the bottom nodes; bottom triangles; the flags of
  // the vertical faces (face 2 + k over edge k).
  std::vector<double> x2(2 * sh.bot.size());
  for (std::size_t i = 0; i < sh.bot.size(); ++i)
    for (int d = 0; d < 2; ++d)
      x2[2 * i + d] = x[3 * static_cast<std::size_t>(sh.bot[i]) + d];
  std::vector<std::int32_t> cells2(3 * static_cast<std::size_t>(nw));
  std::vector<std::uint8_t> flags2(static_cast<std::size_t>(nw));
  for (std::int32_t i = 0; i < nw; ++i)
  {
    const std::int32_t* n = &cells[offsets[sh.wedge[i]]];
    for (int k = 0; k < 3; ++k)
      cells2[3 * i + k] = sh.index[n[k]];
    flags2[i] = static_cast<std::uint8_t>((crack_faces[sh.wedge[i]] >> 2) & 7u);
  }
  std::vector<CrackRequest> req2;
  for (const auto& r : requests)
  {
    if (r.cell < 0 || r.cell >= nc || w_of[r.cell] < 0)
    {
      ++ch.refused;
      continue;
    }
    CrackRequest q = r;
    q.cell = w_of[r.cell];
    req2.push_back(q);
  }
  CrackOptions opt = options;
  opt.method = CrackMethod::split;
  const auto nn2 = static_cast<std::int32_t>(sh.bot.size());
  const TopologyChange ch2 = form_cracks(x2, cells2, flags2, req2, opt);
  // New nodes: each 2D node makes a bottom and a top node, in that order.
  for (const auto& r : ch2.new_nodes)
  {
    const std::int32_t b = static_cast<std::int32_t>(x.size() / 3);
    for (const auto* side : {&sh.bot, &sh.top})
    {
      const std::int32_t a3 = (*side)[r.a], b3 = (*side)[r.b];
      for (int d = 0; d < 3; ++d)
        x.push_back((1 - r.t) * x[3 * static_cast<std::size_t>(a3) + d] +
                    r.t * x[3 * static_cast<std::size_t>(b3) + d]);
      ch.new_nodes.push_back({a3, b3, r.t});
    }
    sh.bot.push_back(b);
    sh.top.push_back(b + 1);
  }
  (void)nn2;
  // Cells: the old wedges get their new nodes, the new triangles become
  // wedges appended after the old cells.
  const auto nc2 = static_cast<std::int32_t>(ch2.cell_parent.size());
  for (std::int32_t i = 0; i < nc2; ++i)
  {
    std::int32_t c3;
    if (i < nw)
      c3 = sh.wedge[i];
    else
    {
      c3 = static_cast<std::int32_t>(types.size());
      types.push_back(CellType::wedge6);
      cells.resize(cells.size() + 6);
      offsets.push_back(static_cast<std::int32_t>(cells.size()));
      crack_faces.push_back(0);
      ch.cell_parent.push_back(sh.wedge[ch2.cell_parent[i]]);
    }
    std::int32_t* n = &cells[offsets[c3]];
    for (int k = 0; k < 3; ++k)
    {
      n[k] = sh.bot[cells2[3 * i + k]];
      n[k + 3] = sh.top[cells2[3 * i + k]];
    }
    crack_faces[c3] = static_cast<std::uint8_t>((crack_faces[c3] & 3u) | ((flags2[i] & 7u) << 2));
  }
  for (const auto c : ch2.cracked)
    ch.cracked.push_back(sh.wedge[c]);
  for (const auto c : ch2.deferred)
    ch.deferred.push_back(sh.wedge[c]);
  ch.splits = ch2.splits;
  ch.along_edges = ch2.along_edges;
  ch.refused += ch2.refused;
  ch.separated_nodes = 2 * ch2.separated_nodes;
  ch.detached = ch2.detached;
  return ch;
}

std::int32_t connected_components(std::span<const std::int32_t> cells,
                                  std::span<const std::int32_t> offsets, std::int32_t num_nodes,
                                  std::vector<std::int32_t>& fragment)
{
  std::vector<std::int32_t> root(static_cast<std::size_t>(num_nodes));
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](std::int32_t i)
  {
    while (root[i] != i)
      i = root[i] = root[root[i]];
    return i;
  };
  const std::size_t nc = offsets.size() - 1;
  for (std::size_t c = 0; c < nc; ++c)
  {
    const std::int32_t r0 = find(cells[offsets[c]]);
    for (std::int32_t i = offsets[c] + 1; i < offsets[c + 1]; ++i)
    {
      const std::int32_t r = find(cells[i]);
      if (r != r0)
        root[r] = r0;
    }
  }
  fragment.assign(nc, -1);
  std::vector<std::int32_t> label(static_cast<std::size_t>(num_nodes), -1);
  std::int32_t count = 0;
  for (std::size_t c = 0; c < nc; ++c)
  {
    auto& l = label[find(cells[offsets[c]])];
    if (l < 0)
      l = count++;
    fragment[c] = l;
  }
  return count;
}

std::vector<std::uint8_t> open_crack_faces(std::span<const std::int32_t> cells,
                                           std::span<const std::int32_t> offsets,
                                           std::span<const CellType> types,
                                           std::span<const std::uint8_t> crack_faces)
{
  const auto nb = face_neighbours(cells, offsets, types);
  std::vector<std::uint8_t> open(types.size(), 0);
  for (std::size_t c = 0; c < types.size(); ++c)
    for (int f = 0; f < faces_of(types[c]).count; ++f)
      if ((crack_faces[c] >> f & 1u) && nb[8 * c + f] < 0)
        open[c] |= static_cast<std::uint8_t>(1u << f);
  return open;
}

} // namespace fdem::mesh
