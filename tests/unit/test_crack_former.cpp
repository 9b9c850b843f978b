// Crack formation in a triangle mesh (paper Figure 4): splitting a failed
// element, dividing its neighbours, separating the failed nodes, and the
// connected components that become fragments. Topology and geometry only.
#include "mesh/crack_former.h"
#include "mesh/mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <numeric>
#include <string>
#include <vector>

#include "cell_at.h"
#include "model_builder.h"

using namespace fdem;

namespace
{
double signed_area(const std::vector<double>& x, const std::vector<std::int32_t>& cells,
                   std::size_t c)
{
  const double* p0 = &x[2 * cells[3 * c]];
  const double* p1 = &x[2 * cells[3 * c + 1]];
  const double* p2 = &x[2 * cells[3 * c + 2]];
  return 0.5 * ((p1[0] - p0[0]) * (p2[1] - p0[1]) - (p1[1] - p0[1]) * (p2[0] - p0[0]));
}

double total_area(const std::vector<double>& x, const std::vector<std::int32_t>& cells)
{
  double a = 0;
  for (std::size_t c = 0; c < cells.size() / 3; ++c)
    a += signed_area(x, cells, c);
  return a;
}

/// The invariants of a valid cracked mesh: every cell counter-clockwise
/// with at least the minimum quality; an edge is shared by at most two
/// cells, in opposite directions; no node hangs inside an edge that is not
/// a crack face (the neighbours were divided); the flags of a shared edge
/// agree on both sides. Returns the number of problems (and prints them).
int mesh_problems(const std::vector<double>& x, const std::vector<std::int32_t>& cells,
                  const std::vector<std::uint8_t>& flags, double min_quality)
{
  int problems = 0;
  const std::size_t nc = cells.size() / 3;
  std::map<std::pair<std::int32_t, std::int32_t>, std::vector<std::pair<std::size_t, int>>> edges;
  for (std::size_t c = 0; c < nc; ++c)
  {
    const double q = mesh::triangle_quality(&x[2 * cells[3 * c]], &x[2 * cells[3 * c + 1]],
                                            &x[2 * cells[3 * c + 2]]);
    if (!(q >= min_quality))
    {
      ADD_FAILURE() << "cell " << c << " has quality " << q;
      ++problems;
    }
    for (int k = 0; k < 3; ++k)
      edges[{cells[3 * c + k], cells[3 * c + (k + 1) % 3]}].push_back({c, k});
  }
  for (const auto& [e, users] : edges)
  {
    if (users.size() > 1)
    {
      ADD_FAILURE() << "edge " << e.first << "-" << e.second << " used twice in one direction";
      ++problems;
    }
    const auto rev = edges.find({e.second, e.first});
    if (rev != edges.end())
    {
      const bool f1 = flags[users[0].first] >> users[0].second & 1u;
      const bool f2 = flags[rev->second[0].first] >> rev->second[0].second & 1u;
      if (f1 != f2)
      {
        ADD_FAILURE() << "edge " << e.first << "-" << e.second << " flagged on one side only";
        ++problems;
      }
      continue;
    }
    // A boundary edge: no node of the mesh may lie strictly inside it unless
    // it is a crack face (the other face may have been cut separately).
    const auto [c, k] = users[0];
    if (flags[c] >> k & 1u)
      continue;
    const double* a = &x[2 * e.first];
    const double* b = &x[2 * e.second];
    const double ex = b[0] - a[0], ey = b[1] - a[1], l2 = ex * ex + ey * ey;
    for (std::size_t n = 0; n < x.size() / 2; ++n)
    {
      const double t = ((x[2 * n] - a[0]) * ex + (x[2 * n + 1] - a[1]) * ey) / l2;
      const double d =
          std::abs((x[2 * n] - a[0]) * ey - (x[2 * n + 1] - a[1]) * ex) / std::sqrt(l2);
      if (t > 1e-9 && t < 1 - 1e-9 && d < 1e-12)
      {
        ADD_FAILURE() << "node " << n << " hangs on edge " << e.first << "-" << e.second;
        ++problems;
      }
    }
  }
  return problems;
}

/// The cell whose centroid is nearest (px, py).
using test::cell_at;
} // namespace

// A failed element at the free edge: the crack starts at its boundary
// vertex, cuts the opposite edge (a new node there, the neighbour across it
// divided), and opens at once (the boundary vertex separates). Area is
// unchanged and the mesh compatible.
TEST(CrackFormer, SplitOfABoundaryElementKeepsTheMeshCompatible)
{
  auto m = mesh::make_rectangle(3, 3, 3, 3);
  std::vector<std::uint8_t> flags(m.num_cells(), 0);
  const double area = total_area(m.x, m.cells);
  const std::int32_t c = cell_at(m.x, m.cells, 1.6, 0.3);
  const mesh::CrackRequest r{c, 0.3, 1.0};
  const auto ch = mesh::form_cracks(m.x, m.cells, flags, std::span(&r, 1), {});
  EXPECT_EQ(ch.splits, 1);
  EXPECT_EQ(ch.cracked.size(), 1u);
  EXPECT_EQ(ch.separated_nodes, 1);     // the boundary vertex
  EXPECT_EQ(ch.new_nodes.size(), 2u);   // the cut point and that copy
  EXPECT_EQ(m.num_cells(), 18 + 1 + 1); // the cell and its neighbour in two
  EXPECT_NEAR(total_area(m.x, m.cells), area, 1e-12 * area);
  EXPECT_EQ(mesh_problems(m.x, m.cells, flags, 0.05), 0);
  std::vector<std::int32_t> frag;
  EXPECT_EQ(mesh::connected_components(m.cells, m.num_nodes(), frag), 1);
  // Every new cell remembers the old one it lies in.
  for (std::int32_t k = 18; k < m.num_cells(); ++k)
    EXPECT_LT(ch.cell_parent[k], 18);
}

// A failed element inside the body, away from any crack: its crack would
// join nothing and could not open, so it is deferred (the mesh is left as
// it is) until a crack reaches it; then it continues that crack.
TEST(CrackFormer, InteriorFailureWaitsForACrack)
{
  auto m = mesh::make_rectangle(3, 3, 6, 6);
  std::vector<std::uint8_t> flags(m.num_cells(), 0);
  const auto cells_before = m.cells;
  const std::int32_t inner = cell_at(m.x, m.cells, 1.6, 1.4);
  const mesh::CrackRequest r{inner, 1.0, 0.0};
  const auto ch = mesh::form_cracks(m.x, m.cells, flags, std::span(&r, 1), {});
  EXPECT_EQ(ch.deferred, std::vector<std::int32_t>{inner});
  EXPECT_TRUE(ch.cracked.empty());
  EXPECT_EQ(m.cells, cells_before);
  // The cells from the left edge to it fail in one batch (in any order):
  // one crack runs from the edge through all of them.
  std::vector<mesh::CrackRequest> row;
  for (double x = 1.6; x > 0; x -= 0.25)
    row.push_back({cell_at(m.x, m.cells, x, 1.4), 1.0, 0.0});
  std::sort(row.begin(), row.end(), [](auto& a, auto& b) { return a.cell < b.cell; });
  row.erase(std::unique(row.begin(), row.end(), [](auto& a, auto& b) { return a.cell == b.cell; }),
            row.end());
  const auto ch2 = mesh::form_cracks(m.x, m.cells, flags, row, {});
  EXPECT_EQ(ch2.cracked.size(), row.size());
  EXPECT_TRUE(ch2.deferred.empty());
  EXPECT_EQ(mesh_problems(m.x, m.cells, flags, 0.05), 0);
  // It is open from the edge: every node on it but the tip separated.
  EXPECT_GE(ch2.separated_nodes, static_cast<std::int32_t>(row.size()) / 2);
}

// A row of failed elements across a strip, cracked one after the other
// from one free edge: the crack follows its tip, opens from the free edge
// and cuts the strip in two. Both methods.
TEST(CrackFormer, CrackAcrossAStripMakesTwoFragments)
{
  for (const auto method : {mesh::CrackMethod::split, mesh::CrackMethod::separate})
  {
    SCOPED_TRACE(method == mesh::CrackMethod::split ? "split" : "separate");
    auto m = mesh::make_rectangle(4, 2, 8, 4);
    test::perturb_interior(m, 0.08, 3);
    std::vector<std::uint8_t> flags(m.num_cells(), 0);
    const double area = total_area(m.x, m.cells);
    mesh::CrackOptions opt;
    opt.method = method;
    std::vector<std::int32_t> frag;
    // A vertical crack at x ~ 2.1 from the bottom edge up, one element per
    // batch (as elements fail one after the other).
    // Each original element cracks once (as in the solver).
    std::vector<std::int32_t> origin(m.num_cells());
    std::iota(origin.begin(), origin.end(), 0);
    std::vector<std::uint8_t> done(origin.size(), 0);
    int batches = 0;
    // The next element to fail is the one just ahead of the crack tip (the
    // highest point of the crack so far), as the stress concentration there
    // would pick it.
    double tip[2] = {2.1, 0.0};
    while (mesh::connected_components(m.cells, m.num_nodes(), frag) == 1 && batches < 40)
    {
      std::int32_t c = -1;
      for (double ahead = 0.05; c < 0 && ahead < 1.0; ahead += 0.05)
      {
        const std::int32_t k = cell_at(m.x, m.cells, tip[0], tip[1] + ahead);
        if (!done[origin[k]])
          c = k;
      }
      EXPECT_GE(c, 0) << "no element ahead of the tip at " << tip[0] << ", " << tip[1];
      if (c < 0)
        break;
      done[origin[c]] = 1;
      const mesh::CrackRequest r{c, 0.0, 1.0};
      const auto ch = mesh::form_cracks(m.x, m.cells, flags, std::span(&r, 1), opt);
      std::vector<std::int32_t> o(ch.cell_parent.size());
      for (std::size_t k = 0; k < o.size(); ++k)
        o[k] = origin[ch.cell_parent[k]];
      origin = std::move(o);
      ++batches;
      ASSERT_EQ(mesh_problems(m.x, m.cells, flags, opt.min_quality), 0) << "batch " << batches;
      for (std::int32_t e = 0; e < m.num_cells(); ++e)
        for (int k = 0; k < 3; ++k)
          if (flags[e] >> k & 1u)
            for (const std::int32_t n : {m.cells[3 * e + k], m.cells[3 * e + (k + 1) % 3]})
              if (m.x[2 * n + 1] > tip[1])
                tip[0] = m.x[2 * n], tip[1] = m.x[2 * n + 1];
      EXPECT_NEAR(total_area(m.x, m.cells), area, 1e-12 * area);
    }
    if (const char* dump = std::getenv("FDEM_DUMP_CRACKS"))
    {
      // For a look at the cracked mesh: nodes, cells with their flags.
      FILE* f = std::fopen((std::string(dump) +
                            (method == mesh::CrackMethod::split ? "_split.txt" : "_separate.txt"))
                               .c_str(),
                           "w");
      std::fprintf(f, "%d %d\n", m.num_nodes(), m.num_cells());
      for (std::int32_t n = 0; n < m.num_nodes(); ++n)
        std::fprintf(f, "%.17g %.17g\n", m.x[2 * n], m.x[2 * n + 1]);
      for (std::int32_t c = 0; c < m.num_cells(); ++c)
        std::fprintf(f, "%d %d %d %d\n", m.cells[3 * c], m.cells[3 * c + 1], m.cells[3 * c + 2],
                     flags[c]);
      std::fclose(f);
    }
    EXPECT_EQ(mesh::connected_components(m.cells, m.num_nodes(), frag), 2);
    // The two fragments lie left and right of the crack.
    double area_left = 0;
    for (std::size_t c = 0; c < frag.size(); ++c)
      if (frag[c] == frag[cell_at(m.x, m.cells, 0.2, 1.0)])
        area_left += signed_area(m.x, m.cells, c);
    // The crack starts at x = 2.1 and runs up within the column of squares
    // x in [2, 2.5] (its path zigzags along or through their cells).
    EXPECT_GT(area_left / area, 2.0 / 4 - 0.02);
    EXPECT_LT(area_left / area, 2.5 / 4 + 0.02);
  }
}

// Many random cracks in random directions, in batches: whatever the
// sequence, the mesh stays valid (positive, compatible, no slivers) and
// the area is conserved.
TEST(CrackFormer, RandomCracksKeepTheMeshValid)
{
  auto m = mesh::make_rectangle(5, 3, 15, 9);
  test::perturb_interior(m, 0.05, 7);
  std::vector<std::uint8_t> flags(m.num_cells(), 0);
  const double area = total_area(m.x, m.cells);
  unsigned s = 12345;
  auto rnd = [&s]
  {
    s = s * 1664525u + 1013904223u;
    return static_cast<double>(s >> 8) / static_cast<double>(1u << 24);
  };
  long splits = 0, along = 0, refused = 0;
  for (int batch = 0; batch < 40; ++batch)
  {
    std::vector<mesh::CrackRequest> req;
    for (int k = 0; k < 5; ++k)
    {
      const double th = std::numbers::pi * rnd();
      req.push_back({static_cast<std::int32_t>(rnd() * m.num_cells()), std::cos(th), std::sin(th)});
    }
    mesh::CrackOptions opt;
    opt.method = batch % 4 == 3 ? mesh::CrackMethod::separate : mesh::CrackMethod::split;
    const auto ch = mesh::form_cracks(m.x, m.cells, flags, req, opt);
    splits += ch.splits, along += ch.along_edges, refused += ch.refused;
    ASSERT_EQ(mesh_problems(m.x, m.cells, flags, opt.min_quality), 0) << "batch " << batch;
    ASSERT_NEAR(total_area(m.x, m.cells), area, 1e-11 * area);
    ASSERT_EQ(ch.cell_parent.size(), static_cast<std::size_t>(m.num_cells()));
  }
  EXPECT_GT(splits, 30);
  EXPECT_GT(along, 10);
  std::vector<std::int32_t> frag;
  const auto nf = mesh::connected_components(m.cells, m.num_nodes(), frag);
  EXPECT_GE(nf, 1);
  std::printf("random cracks: %ld splits, %ld along edges, %ld refused, %d fragments, %d cells\n",
              splits, along, refused, nf, m.num_cells());
}

// The recipe of every new node reproduces its position, so the caller can
// interpolate u, v and a the same way; copies sit on their original.
TEST(CrackFormer, NodeRecipesReproduceThePositions)
{
  auto m = mesh::make_rectangle(2, 1, 4, 2);
  std::vector<std::uint8_t> flags(m.num_cells(), 0);
  const std::vector<mesh::CrackRequest> req = {{cell_at(m.x, m.cells, 0.3, 0.1), 0.2, 1.0},
                                               {cell_at(m.x, m.cells, 1.6, 0.8), 1.0, 0.3}};
  auto x_before = m.x;
  const auto ch = mesh::form_cracks(m.x, m.cells, flags, req, {});
  ASSERT_FALSE(ch.new_nodes.empty());
  EXPECT_GT(ch.separated_nodes, 0); // both cracks start at a free edge
  // Positions by the recipes, in order (parents precede children).
  for (std::size_t k = 0; k < ch.new_nodes.size(); ++k)
  {
    const auto& r = ch.new_nodes[k];
    for (int d = 0; d < 2; ++d)
      x_before.push_back((1 - r.t) * x_before[2 * r.a + d] + r.t * x_before[2 * r.b + d]);
  }
  ASSERT_EQ(x_before.size(), m.x.size());
  for (std::size_t i = 0; i < m.x.size(); ++i)
    EXPECT_NEAR(x_before[i], m.x[i], 1e-15);
}
