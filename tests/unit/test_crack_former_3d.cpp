// Through-thickness cracks in wedge plies by node separation
// (mesh::separate_faces_3d): the face chosen for a direction, cracks that
// stay closed at their tips and open where they reach the free boundary,
// a crack across a strip that makes two fragments, and the mesh left valid
// (every cell's nodes distinct, the volume unchanged, no node left without
// cells). Topology only.
#include "mesh/bodies.h"
#include "mesh/crack_former_3d.h"
#include "mesh/mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

using namespace fdem;

namespace
{
struct Ply
{
  std::vector<double> x;
  std::vector<std::int32_t> cells, offsets;
  std::vector<mesh::CellType> types;
  std::vector<std::uint8_t> flags;
};

Ply ply(int nx, int ny, int nz = 1)
{
  const auto m = mesh::make_box(4, 2, 0.5, nx, ny, nz, mesh::CellType::wedge6);
  Ply p;
  p.x = m.x;
  p.cells = m.cells;
  p.offsets = m.offsets();
  p.types = m.types();
  p.flags.assign(p.types.size(), 0);
  return p;
}

double centroid(const Ply& p, std::int32_t c, int d)
{
  double s = 0;
  for (std::int32_t i = p.offsets[c]; i < p.offsets[c + 1]; ++i)
    s += p.x[3 * static_cast<std::size_t>(p.cells[i]) + d];
  return s / (p.offsets[c + 1] - p.offsets[c]);
}

/// Volume of a wedge by the divergence theorem over its boundary faces.
double volume(const Ply& p)
{
  const auto bf = mesh::extract_boundary_faces(p.cells, p.offsets, p.types,
                                               static_cast<std::int32_t>(p.x.size() / 3));
  double v = 0;
  for (std::int32_t f = 0; f < bf.num_faces(); ++f)
  {
    const std::int32_t* q = &bf.faces[4 * static_cast<std::size_t>(f)];
    const int nv = q[3] < 0 ? 3 : 4;
    for (int k = 1; k + 1 < nv; ++k)
    {
      const double* a = &p.x[3 * static_cast<std::size_t>(q[0])];
      const double* b = &p.x[3 * static_cast<std::size_t>(q[k])];
      const double* c = &p.x[3 * static_cast<std::size_t>(q[k + 1])];
      v += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
            a[2] * (b[0] * c[1] - b[1] * c[0])) /
           6;
    }
  }
  return v;
}

/// The cells whose centroid lies in the column x in (x0, x0 + h).
std::vector<mesh::CrackRequest> column(const Ply& p, double x0, double h, double dx, double dy)
{
  std::vector<mesh::CrackRequest> r;
  for (std::int32_t c = 0; c < static_cast<std::int32_t>(p.types.size()); ++c)
  {
    const double xc = centroid(p, c, 0);
    if (xc > x0 && xc < x0 + h)
      r.push_back({c, dx, dy});
  }
  return r;
}

void expect_valid(const Ply& p, double v0)
{
  const auto nn = p.x.size() / 3;
  std::vector<int> used(nn, 0);
  for (std::size_t c = 0; c < p.types.size(); ++c)
  {
    std::set<std::int32_t> s(p.cells.begin() + p.offsets[c], p.cells.begin() + p.offsets[c + 1]);
    EXPECT_EQ(s.size(), 6u) << "cell " << c;
    for (auto n : s)
      ++used[n];
  }
  for (std::size_t n = 0; n < nn; ++n)
    EXPECT_GT(used[n], 0) << "node " << n;
  EXPECT_NEAR(volume(p), v0, 1e-12 * v0);
}
} // namespace

TEST(CrackFormer3D, CrackAcrossAStripOpensAndMakesTwoFragments)
{
  // 8 x 4 rectangles of two wedges; a crack along y (a 90 degree ply's
  // fibres) through the column of cells just left of x = 2.
  auto p = ply(8, 4);
  const double v0 = volume(p);
  const auto nn0 = static_cast<std::int32_t>(p.x.size() / 3);
  const auto req = column(p, 1.5, 0.5, 0, 1);
  ASSERT_EQ(req.size(), 8u);
  const auto ch =
      mesh::separate_faces_3d(p.x, p.cells, p.offsets, p.types, p.flags, std::span(req));
  // One crack line: half the cells flag their face along y, the others lie
  // beside it (relieved, returned as deferred).
  EXPECT_EQ(ch.cracked.size(), 4u);
  EXPECT_EQ(ch.deferred.size(), 4u);
  EXPECT_EQ(ch.refused, 0);
  std::set<long> lines;
  const auto& ft = mesh::faces_of(mesh::CellType::wedge6);
  for (std::int32_t c = 0; c < static_cast<std::int32_t>(p.types.size()); ++c)
    for (int f = 2; f < 5; ++f)
      if (p.flags[c] >> f & 1u)
      {
        double xf = 0;
        for (int j = 0; j < 4; ++j)
          xf += p.x[3 * static_cast<std::size_t>(p.cells[p.offsets[c] + ft.nodes[f][j]])] / 4;
        lines.insert(std::lround(xf * 1000));
        // Flagged faces run along y: all four nodes at the same x.
        for (int j = 0; j < 4; ++j)
          EXPECT_NEAR(p.x[3 * static_cast<std::size_t>(p.cells[p.offsets[c] + ft.nodes[f][j]])], xf,
                      1e-12);
      }
  EXPECT_EQ(lines.size(), 1u);
  std::vector<std::int32_t> frag;
  const auto nn = static_cast<std::int32_t>(p.x.size() / 3);
  EXPECT_EQ(mesh::connected_components(p.cells, p.offsets, nn, frag), 2);
  // Crossing the strip along one line separates its 2 x 5 nodes.
  EXPECT_EQ(nn - nn0, 10);
  expect_valid(p, v0);
  // Every flagged face is open (both sides separated).
  const auto open = mesh::open_crack_faces(p.cells, p.offsets, p.types, p.flags);
  for (std::size_t c = 0; c < p.types.size(); ++c)
    EXPECT_EQ(open[c], p.flags[c] & 0x1c) << "cell " << c;
}

TEST(CrackFormer3D, InteriorCrackStaysClosedAtItsTips)
{
  // Two failed cells in the middle of a plate, along x: the crack starts
  // inside (a through-thickness crack reaches the ply's top and bottom),
  // opens only at its interior vertical edge; the tips stay shared.
  auto p = ply(8, 4);
  const double v0 = volume(p);
  const auto nn0 = static_cast<std::int32_t>(p.x.size() / 3);
  std::vector<mesh::CrackRequest> req;
  for (std::int32_t c = 0; c < static_cast<std::int32_t>(p.types.size()); ++c)
  {
    const double xc = centroid(p, c, 0), yc = centroid(p, c, 1);
    // The cells just below y = 1 with a face on it, for x in (1.5, 2.5).
    if (xc > 1.5 && xc < 2.5 && yc > 0.75 && yc < 1.0)
      req.push_back({c, 1, 0});
  }
  ASSERT_EQ(req.size(), 2u);
  const auto ch =
      mesh::separate_faces_3d(p.x, p.cells, p.offsets, p.types, p.flags, std::span(req));
  EXPECT_EQ(ch.refused, 0);
  // The crack along y = 1 from x = 1.5 to 2.5 (two faces): its middle
  // vertical edge separates, its ends stay shared.
  const auto nn = static_cast<std::int32_t>(p.x.size() / 3);
  EXPECT_EQ(nn - nn0, 2) << "one vertical edge (2 nodes) separated";
  std::vector<std::int32_t> frag;
  EXPECT_EQ(mesh::connected_components(p.cells, p.offsets, nn, frag), 1);
  expect_valid(p, v0);
}

TEST(CrackFormer3D, DirectionPicksTheFaceAndOtherCellsAreRefused)
{
  auto p = ply(2, 2);
  // A 45 degree request picks the diagonal face of its cell.
  std::vector<mesh::CrackRequest> req{{0, std::sqrt(0.5), std::sqrt(0.5)}};
  // Not a cell.
  req.push_back({1000, 1, 0});
  const auto ch =
      mesh::separate_faces_3d(p.x, p.cells, p.offsets, p.types, p.flags, std::span(req));
  EXPECT_EQ(ch.refused, 1);
  ASSERT_EQ(ch.cracked.size(), 1u);
  const auto& ft = mesh::faces_of(mesh::CellType::wedge6);
  int flagged = -1;
  for (int f = 2; f < 5; ++f)
    if (p.flags[0] >> f & 1u)
      flagged = f;
  ASSERT_GE(flagged, 0);
  const double* a = &p.x[3 * static_cast<std::size_t>(p.cells[ft.nodes[flagged][0]])];
  const double* b = &p.x[3 * static_cast<std::size_t>(p.cells[ft.nodes[flagged][1]])];
  EXPECT_GT(std::abs(b[0] - a[0]), 1e-9);
  EXPECT_GT(std::abs(b[1] - a[1]), 1e-9) << "the diagonal face";
  // Hexahedra do not crack.
  auto m = mesh::make_box(1, 1, 1, 1, 1, 1, mesh::CellType::hexahedron8);
  std::vector<std::int32_t> cells = m.cells;
  std::vector<std::uint8_t> flags(1, 0);
  const auto off = m.offsets();
  const auto ty = m.types();
  const std::vector<mesh::CrackRequest> rh{{0, 1, 0}};
  const auto ch2 = mesh::separate_faces_3d(m.x, cells, off, ty, flags, std::span(rh));
  EXPECT_EQ(ch2.refused, 1);
  EXPECT_TRUE(ch2.new_nodes.empty());
}

TEST(CrackFormer3D, MultiLayerPlySeparatesThroughItsThickness)
{
  // Two wedge layers through the ply: a crack along y through both layers
  // across the strip separates the nodes of all three levels.
  auto p = ply(8, 4, 2);
  const double v0 = volume(p);
  const auto req = column(p, 1.5, 0.5, 0, 1);
  ASSERT_EQ(req.size(), 16u);
  mesh::separate_faces_3d(p.x, p.cells, p.offsets, p.types, p.flags, std::span(req));
  std::vector<std::int32_t> frag;
  const auto nn = static_cast<std::int32_t>(p.x.size() / 3);
  EXPECT_GE(mesh::connected_components(p.cells, p.offsets, nn, frag), 2);
  expect_valid(p, v0);
}

TEST(CrackFormer3D, SplitThroughWedgesExtrudesThe2DScheme)
{
  // The 2D splitting scheme on the bottom triangles, extruded: oblique
  // cracks (30 degrees from y) through a band of failed cells cut wedges
  // (new nodes on their edges, bottom and top at the same fraction) and
  // divide the neighbours exactly as form_cracks does on the 2D mesh of the
  // bottom triangles (compared: cells, nodes, splits, fragments); every
  // wedge stays a prism over its bottom triangle, counter-clockwise, and
  // the volume is unchanged.
  auto p = ply(8, 4);
  ASSERT_EQ(mesh::split_wedges_problem(p.x, p.cells, p.offsets, p.types), "");
  const double v0 = volume(p);
  const double th = (90.0 - 30.0) * std::acos(-1.0) / 180;
  const auto req = column(p, 1.0, 2.5, std::cos(th), std::sin(th));
  // The same on the 2D mesh of the bottom triangles (nodes at z = 0).
  std::vector<double> x2;
  std::vector<std::int32_t> cells2, index(p.x.size() / 3, -1);
  for (std::size_t c = 0; c < p.types.size(); ++c)
    for (int k = 0; k < 3; ++k)
    {
      const std::int32_t n = p.cells[p.offsets[c] + k];
      if (index[n] < 0)
      {
        index[n] = static_cast<std::int32_t>(x2.size() / 2);
        x2.push_back(p.x[3 * static_cast<std::size_t>(n)]);
        x2.push_back(p.x[3 * static_cast<std::size_t>(n) + 1]);
      }
      cells2.push_back(index[n]);
    }
  std::vector<std::uint8_t> flags2(p.types.size(), 0);
  mesh::CrackOptions opt;
  const auto c2 = mesh::form_cracks(x2, cells2, flags2, std::span(req), opt);
  const auto nc0 = p.types.size();
  const auto cs = mesh::split_wedges_3d(p.x, p.cells, p.offsets, p.types, p.flags, std::span(req));
  EXPECT_GT(cs.splits, 0);
  EXPECT_EQ(cs.splits, c2.splits);
  EXPECT_EQ(cs.cracked.size(), c2.cracked.size());
  EXPECT_EQ(p.types.size(), cells2.size() / 3);
  EXPECT_GT(p.types.size(), nc0) << "cut cells and divided neighbours add wedges";
  EXPECT_EQ(cs.new_nodes.size(), 2 * c2.new_nodes.size());
  EXPECT_EQ(cs.cell_parent, c2.cell_parent);
  EXPECT_EQ(p.offsets.size(), p.types.size() + 1);
  EXPECT_EQ(p.flags.size(), p.types.size());
  expect_valid(p, v0);
  for (std::size_t c = 0; c < p.types.size(); ++c)
  {
    const std::int32_t* n = &p.cells[p.offsets[c]];
    auto X = [&](int a, int d) { return p.x[3 * static_cast<std::size_t>(n[a]) + d]; };
    for (int k = 0; k < 3; ++k)
    {
      EXPECT_NEAR(X(k + 3, 0), X(k, 0), 1e-12);
      EXPECT_NEAR(X(k + 3, 1), X(k, 1), 1e-12);
      EXPECT_NEAR(X(k + 3, 2) - X(k, 2), 0.5, 1e-12);
      // The same 2D triangle under it, and the flags of its vertical faces.
      EXPECT_NEAR(X(k, 0), x2[2 * static_cast<std::size_t>(cells2[3 * c + k])], 1e-12);
      EXPECT_NEAR(X(k, 1), x2[2 * static_cast<std::size_t>(cells2[3 * c + k]) + 1], 1e-12);
    }
    EXPECT_EQ(p.flags[c] >> 2, flags2[c]) << "cell " << c;
    EXPECT_GT((X(1, 0) - X(0, 0)) * (X(2, 1) - X(0, 1)) - (X(1, 1) - X(0, 1)) * (X(2, 0) - X(0, 0)),
              0.0)
        << "cell " << c;
  }
  std::vector<std::int32_t> f3, f2;
  const auto nn = static_cast<std::int32_t>(p.x.size() / 3);
  const auto nf3 = mesh::connected_components(p.cells, p.offsets, nn, f3);
  const auto nf2 = mesh::connected_components(cells2, static_cast<std::int32_t>(x2.size() / 2), f2);
  EXPECT_EQ(nf3, nf2);
  EXPECT_GT(nf3, 1);
  // The recipes: bottom and top nodes in pairs, interpolated at the same t.
  ASSERT_EQ(cs.new_nodes.size() % 2, 0u);
  for (std::size_t k = 0; k < cs.new_nodes.size(); k += 2)
    EXPECT_EQ(cs.new_nodes[k].t, cs.new_nodes[k + 1].t);
  // A two-layer ply cannot be split this way (its middle nodes are both).
  auto q = ply(4, 2, 2);
  EXPECT_NE(mesh::split_wedges_problem(q.x, q.cells, q.offsets, q.types).find("more than one"),
            std::string::npos);
}
