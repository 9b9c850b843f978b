// The topology-change object on its own, without a solver: what a caller
// (the solver today, the coupling's growth step later) sees through its
// interface. plan -> change -> (caller carries its state over) -> opened.
#include "solver/topology.h"

#include "mesh/crack_former.h"
#include "mesh/mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <set>
#include <vector>

#include "cell_at.h"
#include "model_builder.h"

using namespace fdem;

namespace
{
using test::cell_at;

/// A strip with a failure model that forms cracks by `method`.
model::Model strip(mesh::CrackMethod method)
{
  auto m = mesh::make_rectangle(4, 2, 8, 4);
  test::perturb_interior(m, 0.08, 3);
  auto model = test::model_on(std::move(m), test::isotropic(70e3, 0.3, 2.7e-9));
  model.sections[0].failure.enabled = true;
  model.sections[0].failure.crack = method;
  return model;
}
} // namespace

// A failed cell inside the body joins nothing: change() leaves the mesh
// alone and says so (no record), and nothing is counted.
TEST(Topology, AnInteriorRequestIsDeferredAndTheMeshUntouched)
{
  auto model = strip(mesh::CrackMethod::split);
  std::vector<std::int32_t> offsets;
  std::vector<mesh::CellType> types;
  solver::MeshRef mesh{2, model.mesh.x, model.mesh.cells, offsets, types};
  solver::Topology topo;
  topo.init(model, mesh);
  EXPECT_TRUE(topo.forms_cracks());
  EXPECT_EQ(topo.fragments(), 1);
  const auto cells_before = model.mesh.cells;
  solver::CrackPlan plan;
  plan.split.push_back({cell_at(model.mesh.x, model.mesh.cells, 2.1, 1.0), 0.0, 1.0});
  EXPECT_FALSE(topo.change(mesh, plan, 0).has_value());
  EXPECT_EQ(model.mesh.cells, cells_before);
  EXPECT_EQ(topo.stats().batches, 0);
  EXPECT_EQ(std::count(topo.crack_group().begin(), topo.crack_group().end(), -1),
            static_cast<long>(cells_before.size() / 3));
}

// A crack grown element by element from the bottom edge across the strip.
// The record of each change describes the new mesh (every cell has a
// parent, every new node a recipe); the pieces of a failed element share
// its crack group; opened() relieves no element while its crack segment
// ends at a tip, and every one of them once the crack has cut the strip in
// two fragments. Both methods.
TEST(Topology, ACrackAcrossAStripIsRecordedGroupedAndOpened)
{
  for (const auto method : {mesh::CrackMethod::split, mesh::CrackMethod::separate})
  {
    SCOPED_TRACE(method == mesh::CrackMethod::split ? "split" : "separate");
    auto model = strip(method);
    auto& x = model.mesh.x;
    auto& cells = model.mesh.cells;
    std::vector<std::int32_t> offsets;
    std::vector<mesh::CellType> types;
    solver::MeshRef mesh{2, x, cells, offsets, types};
    solver::Topology topo;
    topo.init(model, mesh);
    // The caller's per-cell state: the element each cell comes from, and
    // failed (1) / relieved (2) per cell, carried over by cell_parent.
    std::vector<std::int32_t> origin(cells.size() / 3);
    std::iota(origin.begin(), origin.end(), 0);
    std::vector<std::uint8_t> failed(origin.size(), 0);
    double tip[2] = {2.1, 0.0};
    int batches = 0;
    long relieved_before_cut = 0;
    while (topo.fragments() == 1 && batches < 40)
    {
      std::int32_t c = -1;
      for (double ahead = 0.05; c < 0 && ahead < 1.0; ahead += 0.05)
      {
        const std::int32_t k = cell_at(x, cells, tip[0], tip[1] + ahead);
        if (topo.crack_group()[k] < 0)
          c = k;
      }
      ASSERT_GE(c, 0);
      failed[c] = 1;
      solver::CrackPlan plan;
      (method == mesh::CrackMethod::split ? plan.split : plan.separate).push_back({c, 0.0, 1.0});
      const auto nodes_before = static_cast<std::int32_t>(x.size() / 2);
      const auto change = topo.change(mesh, plan, batches);
      ASSERT_TRUE(change.has_value()) << "batch " << batches;
      ++batches;
      // The record: the new mesh's cells all have a parent among the old
      // ones, the new nodes follow the old, each with its recipe.
      ASSERT_EQ(change->cell_parent.size(), cells.size() / 3);
      EXPECT_EQ(change->num_old_nodes, nodes_before);
      EXPECT_EQ(static_cast<std::size_t>(change->num_old_nodes) + change->new_nodes.size(),
                x.size() / 2);
      for (const auto p : change->cell_parent)
        ASSERT_TRUE(p >= 0 && p < change->num_old_cells);
      for (std::size_t k = 0; k < change->new_nodes.size(); ++k)
      {
        const auto& r = change->new_nodes[k];
        const auto n = change->num_old_nodes + k;
        for (int d = 0; d < 2; ++d)
          EXPECT_NEAR(x[2 * n + d], (1 - r.t) * x[2 * r.a + d] + r.t * x[2 * r.b + d], 1e-12);
      }
      // The caller carries its state over.
      std::vector<std::int32_t> o(change->cell_parent.size());
      std::vector<std::uint8_t> f(o.size());
      for (std::size_t k = 0; k < o.size(); ++k)
        o[k] = origin[change->cell_parent[k]], f[k] = failed[change->cell_parent[k]];
      origin.swap(o);
      failed.swap(f);
      topo.count_fragments(mesh);
      // The pieces of the failed element share one group, and only they.
      std::set<std::int32_t> groups;
      for (std::size_t k = 0; k < origin.size(); ++k)
        if (origin[k] == origin[c])
          groups.insert(topo.crack_group()[k]);
      EXPECT_EQ(groups.size(), 1u);
      EXPECT_GE(*groups.begin(), 0);
      for (const auto e : topo.opened(mesh, *change, failed))
      {
        EXPECT_EQ(failed[e], 1);
        failed[e] = 2;
        if (topo.fragments() == 1)
          ++relieved_before_cut;
      }
      for (std::int32_t e = 0; e < static_cast<std::int32_t>(cells.size() / 3); ++e)
        for (int k = 0; k < 3; ++k)
          if (topo.crack_edges()[e] >> k & 1u)
            for (const std::int32_t n : {cells[3 * e + k], cells[3 * e + (k + 1) % 3]})
              if (x[2 * n + 1] > tip[1])
                tip[0] = x[2 * n], tip[1] = x[2 * n + 1];
    }
    EXPECT_EQ(topo.fragments(), 2);
    EXPECT_EQ(topo.stats().batches, batches);
    EXPECT_EQ(topo.stats().cracks, batches);
    // Once the strip is cut, no failed cell is left carrying a closed crack.
    EXPECT_EQ(std::count(failed.begin(), failed.end(), std::uint8_t{1}), 0);
    EXPECT_EQ(topo.stats().opened, std::count(failed.begin(), failed.end(), std::uint8_t{2}));
    // A crack open from the free edge relieves the elements behind its tip
    // before it cuts the strip (the tip element waits).
    EXPECT_GT(relieved_before_cut, 0);
    std::printf("%d batches, %ld relieved before the cut, %ld opened\n", batches,
                relieved_before_cut, topo.stats().opened);
    // Renumbering: the crack state follows the cells.
    const std::vector<std::uint8_t> edges(topo.crack_edges().begin(), topo.crack_edges().end());
    std::vector<std::int32_t> order(edges.size());
    std::iota(order.rbegin(), order.rend(), 0);
    topo.renumbered(order);
    for (std::size_t i = 0; i < order.size(); ++i)
      ASSERT_EQ(topo.crack_edges()[i], edges[order[i]]);
  }
}
