#include "mesh/mesh.h"
#include "mesh/morton.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

namespace fdem::mesh
{

const char* cell_type_name(CellType t)
{
  switch (t)
  {
  case CellType::triangle3:
    return "triangle3";
  case CellType::tetrahedron4:
    return "tetrahedron4";
  case CellType::wedge6:
    return "wedge6";
  case CellType::hexahedron8:
    return "hexahedron8";
  case CellType::mixed:
    return "mixed";
  }
  return "?";
}

void Mesh::add_cell(CellType t, std::span<const std::int32_t> nodes)
{
  if (num_cells() == 0 && cell_type != CellType::mixed)
    cell_type = t;
  if (cell_type != CellType::mixed && t != cell_type)
  {
    cell_offsets = offsets();
    cell_types = types();
    cell_type = CellType::mixed;
  }
  cells.insert(cells.end(), nodes.begin(), nodes.end());
  if (cell_type == CellType::mixed)
  {
    if (cell_offsets.empty())
      cell_offsets.push_back(0);
    cell_types.push_back(t);
    cell_offsets.push_back(static_cast<std::int32_t>(cells.size()));
  }
}

std::vector<std::int32_t> Mesh::offsets() const
{
  if (cell_type == CellType::mixed)
    return cell_offsets;
  const int n = nodes_per_cell(cell_type);
  std::vector<std::int32_t> o(num_cells() + 1);
  for (std::size_t c = 0; c < o.size(); ++c)
    o[c] = static_cast<std::int32_t>(c) * n;
  return o;
}

std::vector<CellType> Mesh::types() const
{
  if (cell_type == CellType::mixed)
    return cell_types;
  return std::vector<CellType>(num_cells(), cell_type);
}

const PhysicalGroup* Mesh::find_group(const std::string& name) const
{
  for (const auto& g : groups)
    if (g.name == name)
      return &g;
  return nullptr;
}

LocalityOrder locality_order(std::span<const double> xs, int gd,
                             std::span<const std::int32_t> cells_in, int npc)
{
  std::vector<std::int32_t> off(cells_in.size() / npc + 1);
  for (std::size_t c = 0; c < off.size(); ++c)
    off[c] = static_cast<std::int32_t>(c) * npc;
  return locality_order(xs, gd, cells_in, off);
}

LocalityOrder locality_order(std::span<const double> xs, int gd,
                             std::span<const std::int32_t> cells_in,
                             std::span<const std::int32_t> off)
{
  LocalityOrder r;
  const auto nc = static_cast<std::int32_t>(off.size()) - 1;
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
      for (std::int32_t k = off[c]; k < off[c + 1]; ++k)
        s += xs[cells_in[k] * gd + d];
      s /= off[c + 1] - off[c];
      const double ext = hi[d] - lo[d];
      const double rr = ext > 0 ? (s - lo[d]) / ext : 0.0;
      q[d] = static_cast<std::uint64_t>(rr * scale);
    }
    key[c] = gd == 2
                 ? (spread_bits_2(q[0]) | (spread_bits_2(q[1]) << 1))
                 : (spread_bits_3(q[0]) | (spread_bits_3(q[1]) << 1) | (spread_bits_3(q[2]) << 2));
  }
  std::iota(r.order.begin(), r.order.end(), 0);
  std::stable_sort(r.order.begin(), r.order.end(),
                   [&](std::int32_t a, std::int32_t b) { return key[a] < key[b]; });
  for (std::int32_t i = 0; i < nc; ++i)
    r.new_cell[r.order[i]] = i;
  // Nodes in order of first use; unused nodes keep their relative order at the end.
  std::int32_t next = 0;
  for (std::int32_t i = 0; i < nc; ++i)
    for (std::int32_t k = off[r.order[i]]; k < off[r.order[i] + 1]; ++k)
    {
      const std::int32_t n = cells_in[k];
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
  const int gd = mesh.gdim;
  const std::int32_t nc = mesh.num_cells();
  const std::int32_t nn = mesh.num_nodes();
  if (nc == 0)
    return;
  const auto off = mesh.offsets();
  const auto lo = locality_order(mesh.x, gd, mesh.cells, off);
  const auto& order = lo.order;
  const auto& new_cell = lo.new_cell;
  const auto& new_node = lo.new_node;

  std::vector<double> x(mesh.x.size());
  for (std::int32_t n = 0; n < nn; ++n)
    for (int d = 0; d < gd; ++d)
      x[new_node[n] * gd + d] = mesh.x[n * gd + d];
  std::vector<std::int32_t> cells;
  cells.reserve(mesh.cells.size());
  std::vector<std::int32_t> new_off;
  std::vector<CellType> new_types;
  if (mesh.cell_type == CellType::mixed)
    new_off.push_back(0);
  for (std::int32_t i = 0; i < nc; ++i)
  {
    for (std::int32_t k = off[order[i]]; k < off[order[i] + 1]; ++k)
      cells.push_back(new_node[mesh.cells[k]]);
    if (mesh.cell_type == CellType::mixed)
    {
      new_types.push_back(mesh.cell_types[order[i]]);
      new_off.push_back(static_cast<std::int32_t>(cells.size()));
    }
  }
  mesh.x = std::move(x);
  mesh.cells = std::move(cells);
  if (mesh.cell_type == CellType::mixed)
  {
    mesh.cell_offsets = std::move(new_off);
    mesh.cell_types = std::move(new_types);
  }
  for (auto& g : mesh.groups)
  {
    for (auto& n : g.nodes)
      n = new_node[n];
    std::sort(g.nodes.begin(), g.nodes.end());
    for (auto& c : g.cells)
      c = new_cell[c];
    std::sort(g.cells.begin(), g.cells.end());
    for (auto& n : g.facets)
      if (n >= 0)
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

Mesh make_box(double lx, double ly, double lz, int nx, int ny, int nz, CellType type)
{
  Mesh m;
  m.gdim = 3;
  m.cell_type = type;
  m.source = "box";
  auto id = [&](int i, int j, int k) { return (k * (ny + 1) + j) * (nx + 1) + i; };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        m.x.insert(m.x.end(), {lx * i / nx, ly * j / ny, lz * k / nz});
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
      {
        // Hexahedron corners, bottom 0-3 counter-clockwise, top 4-7.
        const std::int32_t h[8] = {
            id(i, j, k),     id(i + 1, j, k),     id(i + 1, j + 1, k),     id(i, j + 1, k),
            id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
        if (type == CellType::hexahedron8)
          m.cells.insert(m.cells.end(), h, h + 8);
        else if (type == CellType::wedge6)
        {
          // Cut by the diagonal 0-2 or 1-3 of the bottom face, alternating.
          if ((i + j) % 2 == 0)
            m.cells.insert(m.cells.end(), {h[0], h[1], h[2], h[4], h[5], h[6], h[0], h[2], h[3],
                                           h[4], h[6], h[7]});
          else
            m.cells.insert(m.cells.end(), {h[0], h[1], h[3], h[4], h[5], h[7], h[1], h[2], h[3],
                                           h[5], h[6], h[7]});
        }
        else if (type == CellType::tetrahedron4)
        {
          // Kuhn's six tetrahedra around the diagonal 0-6: conforming on
          // every face of the structured grid.
          const int path[6][2] = {{1, 5}, {1, 2}, {3, 2}, {3, 7}, {4, 7}, {4, 5}};
          for (const auto& p : path)
          {
            std::int32_t t[4] = {h[0], h[p[0]], h[p[1]], h[6]};
            // Orient positively.
            auto X = [&](int a, int d) { return m.x[3 * t[a] + d]; };
            double e[3][3];
            for (int a = 0; a < 3; ++a)
              for (int d = 0; d < 3; ++d)
                e[a][d] = X(a + 1, d) - X(0, d);
            const double det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                               e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                               e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
            if (det < 0)
              std::swap(t[1], t[2]);
            m.cells.insert(m.cells.end(), t, t + 4);
          }
        }
      }
  PhysicalGroup dom{"domain", 3, {}, {}, {}};
  dom.cells.resize(m.num_cells());
  std::iota(dom.cells.begin(), dom.cells.end(), 0);
  dom.nodes.resize(m.num_nodes());
  std::iota(dom.nodes.begin(), dom.nodes.end(), 0);
  m.groups.push_back(std::move(dom));
  // Faces as quadrilaterals (wedge and tetrahedron meshes: their triangles).
  auto face_group = [&](const char* name, int axis, int at)
  {
    PhysicalGroup g{name, 2, {}, {}, {}};
    const int n[3] = {nx, ny, nz};
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    auto node = [&](int p, int q)
    {
      int ijk[3];
      ijk[axis] = at;
      ijk[a] = p;
      ijk[b] = q;
      return id(ijk[0], ijk[1], ijk[2]);
    };
    for (int q = 0; q < n[b]; ++q)
      for (int p = 0; p < n[a]; ++p)
      {
        const std::int32_t c[4] = {node(p, q), node(p + 1, q), node(p + 1, q + 1), node(p, q + 1)};
        if (type == CellType::hexahedron8 || (type == CellType::wedge6 && axis != 2))
          g.facets.insert(g.facets.end(), c, c + 4);
        else
        {
          // The cut of the cells on this face: wedges alternate their bottom
          // diagonal; Kuhn tetrahedra cut every face along the diagonal
          // through the lowest and highest grid corners (node(p,q)-node(p+1,q+1)).
          const bool diag02 = type == CellType::tetrahedron4 || (p + q) % 2 == 0;
          if (diag02)
            g.facets.insert(g.facets.end(), {c[0], c[1], c[2], -1, c[0], c[2], c[3], -1});
          else
            g.facets.insert(g.facets.end(), {c[0], c[1], c[3], -1, c[1], c[2], c[3], -1});
        }
        g.nodes.insert(g.nodes.end(), c, c + 4);
      }
    std::sort(g.nodes.begin(), g.nodes.end());
    g.nodes.erase(std::unique(g.nodes.begin(), g.nodes.end()), g.nodes.end());
    m.groups.push_back(std::move(g));
  };
  face_group("xmin", 0, 0);
  face_group("xmax", 0, nx);
  face_group("ymin", 1, 0);
  face_group("ymax", 1, ny);
  face_group("zmin", 2, 0);
  face_group("zmax", 2, nz);
  return m;
}

void append(Mesh& target, const Mesh& part, double dx, double dy, const std::string& suffix,
            double dz)
{
  const auto n0 = target.num_nodes();
  const auto c0 = target.num_cells();
  const int gd = part.gdim;
  const double shift[3] = {dx, dy, dz};
  for (std::int32_t n = 0; n < part.num_nodes(); ++n)
    for (int d = 0; d < gd; ++d)
      target.x.push_back(part.x[gd * n + d] + shift[d]);
  if (c0 == 0 && target.cell_type != CellType::mixed)
    target.cell_type = part.cell_type;
  if (target.cell_type == part.cell_type && part.cell_type != CellType::mixed)
    for (auto c : part.cells)
      target.cells.push_back(c + n0);
  else
    for (std::int32_t c = 0; c < part.num_cells(); ++c)
    {
      std::vector<std::int32_t> nodes(part.cell(c).begin(), part.cell(c).end());
      for (auto& n : nodes)
        n += n0;
      target.add_cell(part.type_of(c), nodes);
    }
  for (auto g : part.groups)
  {
    g.name += suffix;
    for (auto& n : g.nodes)
      n += n0;
    for (auto& n : g.facets)
      if (n >= 0)
        n += n0;
    for (auto& c : g.cells)
      c += c0;
    target.groups.push_back(std::move(g));
  }
}

} // namespace fdem::mesh
