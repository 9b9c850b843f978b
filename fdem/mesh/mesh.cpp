#include "mesh/mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

namespace fdem::mesh
{

const PhysicalGroup* Mesh::find_group(const std::string& name) const
{
  for (const auto& g : groups)
    if (g.name == name)
      return &g;
  return nullptr;
}

namespace
{
/// Spread the lower 21 bits of v so that there are two zero bits between
/// each (3D Morton) or one (2D).
std::uint64_t spread2(std::uint64_t v)
{
  v &= 0xffffffffULL;
  v = (v | (v << 16)) & 0x0000ffff0000ffffULL;
  v = (v | (v << 8)) & 0x00ff00ff00ff00ffULL;
  v = (v | (v << 4)) & 0x0f0f0f0f0f0f0f0fULL;
  v = (v | (v << 2)) & 0x3333333333333333ULL;
  v = (v | (v << 1)) & 0x5555555555555555ULL;
  return v;
}
std::uint64_t spread3(std::uint64_t v)
{
  v &= 0x1fffffULL;
  v = (v | (v << 32)) & 0x1f00000000ffffULL;
  v = (v | (v << 16)) & 0x1f0000ff0000ffULL;
  v = (v | (v << 8)) & 0x100f00f00f00f00fULL;
  v = (v | (v << 4)) & 0x10c30c30c30c30c3ULL;
  v = (v | (v << 2)) & 0x1249249249249249ULL;
  return v;
}
} // namespace

LocalityOrder locality_order(std::span<const double> xs, int gd,
                             std::span<const std::int32_t> cells_in, int npc)
{
  LocalityOrder r;
  const auto nc = static_cast<std::int32_t>(cells_in.size() / npc);
  const auto nn = static_cast<std::int32_t>(xs.size() / gd);
  r.order.resize(nc);
  r.new_cell.resize(nc);
  r.new_node.assign(nn, -1);
  if (nc == 0)
  {
    std::iota(r.new_node.begin(), r.new_node.end(), 0);
    return r;
  }
  // Bounding box and centroids.
  std::array<double, 3> lo{}, hi{};
  lo.fill(std::numeric_limits<double>::max());
  hi.fill(std::numeric_limits<double>::lowest());
  for (std::int32_t i = 0; i < nn; ++i)
    for (int d = 0; d < gd; ++d)
    {
      lo[d] = std::min(lo[d], xs[i * gd + d]);
      hi[d] = std::max(hi[d], xs[i * gd + d]);
    }
  const int bits = gd == 2 ? 31 : 21;
  const double scale = std::ldexp(1.0, bits) - 1.0;
  std::vector<std::uint64_t> key(nc);
  for (std::int32_t c = 0; c < nc; ++c)
  {
    std::array<std::uint64_t, 3> q{};
    for (int d = 0; d < gd; ++d)
    {
      double s = 0;
      for (int k = 0; k < npc; ++k)
        s += xs[cells_in[c * npc + k] * gd + d];
      s /= npc;
      const double ext = hi[d] - lo[d];
      const double rr = ext > 0 ? (s - lo[d]) / ext : 0.0;
      q[d] = static_cast<std::uint64_t>(rr * scale);
    }
    key[c] = gd == 2 ? (spread2(q[0]) | (spread2(q[1]) << 1))
                     : (spread3(q[0]) | (spread3(q[1]) << 1) | (spread3(q[2]) << 2));
  }
  std::iota(r.order.begin(), r.order.end(), 0);
  std::stable_sort(r.order.begin(), r.order.end(),
                   [&](std::int32_t a, std::int32_t b) { return key[a] < key[b]; });
  for (std::int32_t i = 0; i < nc; ++i)
    r.new_cell[r.order[i]] = i;
  // Nodes in order of first use; unused nodes keep their relative order at the end.
  std::int32_t next = 0;
  for (std::int32_t i = 0; i < nc; ++i)
    for (int k = 0; k < npc; ++k)
    {
      const std::int32_t n = cells_in[r.order[i] * npc + k];
      if (r.new_node[n] < 0)
        r.new_node[n] = next++;
    }
  for (std::int32_t n = 0; n < nn; ++n)
    if (r.new_node[n] < 0)
      r.new_node[n] = next++;
  return r;
}

void reorder_for_locality(Mesh& mesh)
{
  const int npc = nodes_per_cell(mesh.cell_type);
  const int gd = mesh.gdim;
  const std::int32_t nc = mesh.num_cells();
  const std::int32_t nn = mesh.num_nodes();
  if (nc == 0)
    return;
  const auto lo = locality_order(mesh.x, gd, mesh.cells, npc);
  const auto& order = lo.order;
  const auto& new_cell = lo.new_cell;
  const auto& new_node = lo.new_node;

  std::vector<double> x(mesh.x.size());
  for (std::int32_t n = 0; n < nn; ++n)
    for (int d = 0; d < gd; ++d)
      x[new_node[n] * gd + d] = mesh.x[n * gd + d];
  std::vector<std::int32_t> cells(mesh.cells.size());
  for (std::int32_t i = 0; i < nc; ++i)
    for (int k = 0; k < npc; ++k)
      cells[i * npc + k] = new_node[mesh.cells[order[i] * npc + k]];
  mesh.x = std::move(x);
  mesh.cells = std::move(cells);
  for (auto& g : mesh.groups)
  {
    for (auto& n : g.nodes)
      n = new_node[n];
    std::sort(g.nodes.begin(), g.nodes.end());
    for (auto& c : g.cells)
      c = new_cell[c];
    std::sort(g.cells.begin(), g.cells.end());
    for (auto& n : g.facets)
      n = new_node[n];
  }
}

Mesh make_rectangle(double lx, double ly, int nx, int ny)
{
  Mesh m;
  m.gdim = 2;
  m.cell_type = CellType::triangle3;
  m.source = "rectangle";
  auto id = [nx](int i, int j) { return j * (nx + 1) + i; };
  m.x.reserve(2 * (nx + 1) * (ny + 1));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i)
    {
      m.x.push_back(lx * i / nx);
      m.x.push_back(ly * j / ny);
    }
  m.cells.reserve(6 * nx * ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
    {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if ((i + j) % 2 == 0)
        m.cells.insert(m.cells.end(), {a, b, c, a, c, d});
      else
        m.cells.insert(m.cells.end(), {a, b, d, b, c, d});
    }
  PhysicalGroup dom{"domain", 2, {}, {}, {}};
  dom.cells.resize(2 * nx * ny);
  std::iota(dom.cells.begin(), dom.cells.end(), 0);
  dom.nodes.resize((nx + 1) * (ny + 1));
  std::iota(dom.nodes.begin(), dom.nodes.end(), 0);
  m.groups.push_back(std::move(dom));
  auto edge_group = [&](const char* name, int n, auto node_at)
  {
    PhysicalGroup g{name, 1, {}, {}, {}};
    for (int k = 0; k < n; ++k)
    {
      g.facets.push_back(node_at(k));
      g.facets.push_back(node_at(k + 1));
    }
    for (int k = 0; k <= n; ++k)
      g.nodes.push_back(node_at(k));
    std::sort(g.nodes.begin(), g.nodes.end());
    m.groups.push_back(std::move(g));
  };
  edge_group("bottom", nx, [&](int k) { return id(k, 0); });
  edge_group("top", nx, [&](int k) { return id(k, ny); });
  edge_group("left", ny, [&](int k) { return id(0, k); });
  edge_group("right", ny, [&](int k) { return id(nx, k); });
  return m;
}

void append(Mesh& target, const Mesh& part, double dx, double dy, const std::string& suffix)
{
  const auto n0 = target.num_nodes();
  const auto c0 = target.num_cells();
  for (std::int32_t n = 0; n < part.num_nodes(); ++n)
  {
    target.x.push_back(part.x[2 * n] + dx);
    target.x.push_back(part.x[2 * n + 1] + dy);
  }
  for (auto c : part.cells)
    target.cells.push_back(c + n0);
  for (auto g : part.groups)
  {
    g.name += suffix;
    for (auto& n : g.nodes)
      n += n0;
    for (auto& n : g.facets)
      n += n0;
    for (auto& c : g.cells)
      c += c0;
    target.groups.push_back(std::move(g));
  }
}

} // namespace fdem::mesh
