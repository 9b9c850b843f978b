/// fdem-bench, memory: the bytes per element the solver holds for the model
/// of each subject (2D elastic, failure and bonded models, 3D wedges), and
/// the time to build it. The step benchmarks report the same B/elem
/// counter for their own models; this one has them side by side without
/// stepping. See docs/performance.md.

#include "common.h"

#include <benchmark/benchmark.h>

#include <functional>
#include <memory>

namespace fdem::bench
{
namespace
{

using Builder = std::function<std::unique_ptr<model::Model>()>;

/// Each iteration builds the solver (ExplicitSolver's constructor: element
/// set, masses, contact and bonds, stable step). Counters, after a first
/// solver has taken warmup_steps (contact lists and bond state at their
/// working size): B/elem = memory_bytes() / elements; RSS_B/elem = the
/// resident-set increase across that solver's construction and steps
/// (main() fixes malloc's mmap threshold so that large arrays are mapped on
/// their own); RSS_all_B/elem includes the model (mesh, groups);
/// items_per_second = elements set up per second.
void BM_memory(benchmark::State& state, const Builder& build)
{
  const double rss0 = rss_bytes();
  const auto model = build();
  const double rss1 = rss_bytes();
  auto first = std::make_unique<solver::ExplicitSolver>(*model, 1);
  for (int i = 0; i < warmup_steps; ++i)
    first->step();
  const double rss2 = rss_bytes();
  const auto ne = num_elements(*first);
  const auto bytes = first->memory_bytes();
  first.reset();
  for (auto _ : state)
  {
    solver::ExplicitSolver s(*model, 1);
    benchmark::DoNotOptimize(s.next_dt());
  }
  set_items(state, ne);
  const auto nd = static_cast<double>(ne);
  state.counters["elements"] = nd;
  state.counters["B/elem"] = static_cast<double>(bytes) / nd;
  state.counters["RSS_B/elem"] = (rss2 - rss1) / nd;
  state.counters["RSS_all_B/elem"] = (rss2 - rss0) / nd;
}

BENCHMARK_CAPTURE(BM_memory, elastic_2d, Builder([] { return make_cantilever(big_mesh, 45); }))
    ->Unit(ms);
BENCHMARK_CAPTURE(BM_memory, failure_2d, Builder([] { return make_failure_model(0); }))->Unit(ms);
BENCHMARK_CAPTURE(BM_memory, bonded_2d, Builder([] { return make_layered_model(true); }))->Unit(ms);
BENCHMARK_CAPTURE(BM_memory, wedge_3d,
                  Builder([] { return make_plate_3d(mesh::CellType::wedge6, 30.0, false); }))
    ->Unit(ms);

} // namespace
} // namespace fdem::bench
