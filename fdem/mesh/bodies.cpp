#include "mesh/bodies.h"

#include <algorithm>
#include <array>
#include <map>
#include <numeric>
#include <unordered_map>

namespace fdem::mesh
{

std::vector<std::int32_t> separate_bodies(Mesh& mesh, std::span<const std::int32_t> body_of_cell)
{
  const std::int32_t nn = mesh.num_nodes();
  const std::int32_t nc = mesh.num_cells();
  const int gd = mesh.gdim;
  const auto off = mesh.offsets();
  // (old node, body) -> new node; the first body seen keeps the old index.
  std::vector<std::int32_t> first_body(nn, -1);
  std::map<std::pair<std::int32_t, std::int32_t>, std::int32_t> copies;
  std::vector<std::int32_t> node_body;
  std::vector<std::vector<std::int32_t>> copies_of(nn);
  for (std::int32_t c = 0; c < nc; ++c)
    for (std::int32_t k = off[c]; k < off[c + 1]; ++k)
    {
      const std::int32_t n = mesh.cells[k];
      if (first_body[n] < 0)
        first_body[n] = body_of_cell[c];
    }
  node_body.assign(first_body.begin(), first_body.end());
  for (std::int32_t n = 0; n < nn; ++n)
    copies_of[n].push_back(n);
  for (std::int32_t c = 0; c < nc; ++c)
    for (std::int32_t k = off[c]; k < off[c + 1]; ++k)
    {
      std::int32_t& n = mesh.cells[k];
      const std::int32_t b = body_of_cell[c];
      const std::int32_t orig = n;
      if (orig >= nn || first_body[orig] == b)
        continue;
      auto [it, inserted] = copies.try_emplace({orig, b}, mesh.num_nodes());
      if (inserted)
      {
        for (int d = 0; d < gd; ++d)
          mesh.x.push_back(mesh.x[orig * gd + d]);
        node_body.push_back(b);
        copies_of[orig].push_back(it->second);
      }
      n = it->second;
    }
  if (copies.empty())
    return node_body;

  // Edge -> cell in the new numbering, to route facets to the right copies.
  auto body_copy = [&](std::int32_t orig, std::int32_t b)
  {
    if (first_body[orig] == b)
      return orig;
    auto it = copies.find({orig, b});
    return it == copies.end() ? orig : it->second;
  };
  for (auto& g : mesh.groups)
  {
    std::vector<std::int32_t> nodes;
    for (auto n : g.nodes)
      nodes.insert(nodes.end(), copies_of[n].begin(), copies_of[n].end());
    std::sort(nodes.begin(), nodes.end());
    g.nodes = std::move(nodes);
    if (g.facets.empty())
      continue;
    // The body of a facet: the first body (in copy order of its first
    // node) that has a copy of all its nodes.
    const int fs = facet_stride(gd);
    std::vector<std::int32_t> facets;
    for (std::size_t f = 0; f + fs <= g.facets.size(); f += fs)
    {
      const std::int32_t a = g.facets[f];
      std::int32_t body = -1;
      for (auto ca : copies_of[a])
      {
        bool all = true;
        for (int j = 1; j < fs && all; ++j)
        {
          const std::int32_t b = g.facets[f + j];
          if (b < 0)
            continue;
          all = std::any_of(copies_of[b].begin(), copies_of[b].end(),
                            [&](std::int32_t cb) { return node_body[cb] == node_body[ca]; });
        }
        if (all)
        {
          body = node_body[ca];
          break;
        }
      }
      if (body < 0)
        body = first_body[a];
      for (int j = 0; j < fs; ++j)
        facets.push_back(g.facets[f + j] < 0 ? -1 : body_copy(g.facets[f + j], body));
    }
    g.facets = std::move(facets);
  }
  return node_body;
}

Boundary extract_boundary(std::span<const std::int32_t> cells, std::int32_t num_nodes)
{
  const auto nc = static_cast<std::int32_t>(cells.size() / 3);
  // Directed edges keyed by (min, max): count and keep the directed copy.
  std::unordered_map<std::uint64_t, std::pair<std::int32_t, std::int32_t>>
      edges; // key -> (count, cell*3+k)
  edges.reserve(static_cast<std::size_t>(3 * nc));
  for (std::int32_t c = 0; c < nc; ++c)
    for (int k = 0; k < 3; ++k)
    {
      const std::int32_t a = cells[3 * c + k], b = cells[3 * c + (k + 1) % 3];
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
                                static_cast<std::uint32_t>(std::max(a, b));
      auto [it, inserted] = edges.try_emplace(key, 0, 3 * c + k);
      ++it->second.first;
    }
  Boundary bd;
  std::vector<std::int32_t> order;
  for (const auto& [key, v] : edges)
    if (v.first == 1)
      order.push_back(v.second);
  std::sort(order.begin(), order.end()); // deterministic: by cell, then edge
  for (auto ck : order)
  {
    const std::int32_t c = ck / 3, k = ck % 3;
    bd.segments.push_back(cells[3 * c + k]);
    bd.segments.push_back(cells[3 * c + (k + 1) % 3]);
    bd.segment_cell.push_back(c);
  }
  bd.nodes = bd.segments;
  std::sort(bd.nodes.begin(), bd.nodes.end());
  bd.nodes.erase(std::unique(bd.nodes.begin(), bd.nodes.end()), bd.nodes.end());
  std::vector<std::int32_t> index(num_nodes, -1);
  for (std::size_t i = 0; i < bd.nodes.size(); ++i)
    index[bd.nodes[i]] = static_cast<std::int32_t>(i);
  bd.node_offsets.assign(bd.nodes.size() + 1, 0);
  for (auto n : bd.segments)
    ++bd.node_offsets[index[n] + 1];
  std::partial_sum(bd.node_offsets.begin(), bd.node_offsets.end(), bd.node_offsets.begin());
  bd.node_segments.resize(bd.segments.size());
  std::vector<std::int32_t> fill(bd.node_offsets.begin(), bd.node_offsets.end() - 1);
  for (std::size_t s = 0; s < bd.segments.size(); ++s)
    bd.node_segments[fill[index[bd.segments[s]]]++] = static_cast<std::int32_t>(s / 2);
  return bd;
}

const FaceTable& faces_of(CellType t)
{
  static const FaceTable tet{4, {{0, 2, 1, -1}, {0, 1, 3, -1}, {1, 2, 3, -1}, {0, 3, 2, -1}}};
  static const FaceTable wedge{
      5, {{0, 2, 1, -1}, {3, 4, 5, -1}, {0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}}};
  static const FaceTable hex{
      6, {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}}};
  return t == CellType::tetrahedron4 ? tet : t == CellType::wedge6 ? wedge : hex;
}

FaceKey face_key(std::span<const std::int32_t> cells, std::int32_t off, const FaceTable& ft, int f)
{
  FaceKey k{{-1, -1, -1, -1}};
  for (int j = 0; j < 4; ++j)
    k.n[j] = ft.nodes[f][j] < 0 ? -1 : cells[off + ft.nodes[f][j]];
  std::sort(k.n.begin(), k.n.end());
  return k;
}

BoundaryFaces extract_boundary_faces(std::span<const std::int32_t> cells,
                                     std::span<const std::int32_t> offsets,
                                     std::span<const CellType> types, std::int32_t num_nodes)
{
  // Faces keyed by their sorted nodes; a face seen twice is interior.
  std::unordered_map<FaceKey, std::pair<std::int32_t, std::int64_t>, FaceKeyHash>
      seen; // count, cell*8+face
  const auto nc = static_cast<std::int32_t>(types.size());
  seen.reserve(static_cast<std::size_t>(nc) * 3);
  for (std::int32_t c = 0; c < nc; ++c)
  {
    const auto& ft = faces_of(types[c]);
    for (int f = 0; f < ft.count; ++f)
    {
      auto [it, inserted] =
          seen.try_emplace(face_key(cells, offsets[c], ft, f), 0, std::int64_t{8} * c + f);
      ++it->second.first;
    }
  }
  std::vector<std::int64_t> order;
  for (const auto& [k, v] : seen)
    if (v.first == 1)
      order.push_back(v.second);
  std::sort(order.begin(), order.end()); // deterministic: by cell, then face
  BoundaryFaces bf;
  for (const auto cf : order)
  {
    const auto c = static_cast<std::int32_t>(cf / 8);
    const int f = static_cast<int>(cf % 8);
    const auto& ft = faces_of(types[c]);
    for (int j = 0; j < 4; ++j)
      bf.faces.push_back(ft.nodes[f][j] < 0 ? -1 : cells[offsets[c] + ft.nodes[f][j]]);
    bf.face_cell.push_back(c);
  }
  std::vector<std::uint8_t> on(num_nodes, 0);
  for (auto n : bf.faces)
    if (n >= 0)
      on[n] = 1;
  for (std::int32_t n = 0; n < num_nodes; ++n)
    if (on[n])
      bf.nodes.push_back(n);
  return bf;
}

Surface extract_surface(int dim, std::span<const std::int32_t> cells,
                        std::span<const std::int32_t> offsets, std::span<const CellType> types,
                        std::span<const double> cell_thickness, std::int32_t num_nodes)
{
  Surface s;
  s.dim = dim;
  if (dim == 3)
  {
    s.faces = extract_boundary_faces(cells, offsets, types, num_nodes);
    return s;
  }
  s.segments = extract_boundary(cells, num_nodes);
  s.segment_thickness.resize(s.segments.segment_cell.size());
  for (std::size_t k = 0; k < s.segment_thickness.size(); ++k)
    s.segment_thickness[k] = cell_thickness[s.segments.segment_cell[k]];
  return s;
}

} // namespace fdem::mesh
