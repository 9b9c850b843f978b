/// fdem-bench, topology changes (crack formation, paper Figure 4): the cost
/// of one batch of cracks, and the steps after many of them against the
/// same mesh built from the start (make_crack_model of common.h). See
/// docs/performance.md.

#include "common.h"

#include <benchmark/benchmark.h>

#include <memory>

namespace fdem::bench
{
namespace
{

/// One batch of cracks through Arg cells along a vertical line from the
/// free bottom edge (the mesh, masses, schedule, contact and stable step
/// rebuilt once per batch, as after the elements that fail in one step).
/// Time per batch; counters: cracks/s (= items_per_second), cracks per
/// batch.
void BM_crack_batch(benchmark::State& state)
{
  const auto model = make_crack_model();
  const auto cells_per_batch = static_cast<double>(state.range(0));
  const double h = 100.0 / 224;
  long cracks = 0, batches = 0;
  for (auto _ : state)
  {
    state.PauseTiming();
    auto s = std::make_unique<solver::ExplicitSolver>(*model, 1);
    s->step();
    state.ResumeTiming();
    form_crack_line(*s, 50.0 + 0.3 * h, (cells_per_batch / 2 - 0.01) * h);
    state.PauseTiming();
    cracks += cracks_formed(*s);
    ++batches;
    s.reset();
    state.ResumeTiming();
  }
  state.SetItemsProcessed(cracks);
  state.counters["cracks/batch"] = static_cast<double>(cracks) / static_cast<double>(batches);
  state.counters["cracks/s"] =
      benchmark::Counter(static_cast<double>(cracks), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_crack_batch)->Arg(2)->Arg(200)->UseRealTime()->Unit(ms);

/// The step after 10,000 cracks through elements (100 cracks of 100
/// elements from the bottom edge, one batch each), against the same mesh
/// built from the start (rebuilt 1: make_crack_model_on the cracked
/// solver's cells and nodes). Counters as BM_elastic_step; "cells" after
/// the cracks.
void BM_step_after_cracks(benchmark::State& state)
{
  const bool rebuilt = state.range(0) != 0;
  const auto model = make_crack_model();
  auto s = std::make_unique<solver::ExplicitSolver>(*model, 1);
  s->step();
  const double h = 100.0 / 224;
  for (int k = 0; k < 100; ++k)
    form_crack_line(*s, 1.0 + 0.98 * k + 0.3 * h, 49.99 * h);
  const long cracks = cracks_formed(*s);
  std::unique_ptr<model::Model> fresh;
  if (rebuilt)
  {
    fresh = make_crack_model_on(*s);
    s = std::make_unique<solver::ExplicitSolver>(*fresh, 1);
  }
  for (int i = 0; i < warmup_steps; ++i)
    s->step();
  const auto cells = num_elements(*s);
  timed_steps(state, cells, [&s] { s->step(); });
  state.counters["cracks"] = static_cast<double>(cracks);
  state.counters["cells"] = static_cast<double>(cells);
  state.counters["B/elem"] = static_cast<double>(s->memory_bytes()) / static_cast<double>(cells);
}
BENCHMARK(BM_step_after_cracks)->ArgName("rebuilt")->DenseRange(0, 1)->UseRealTime()->Unit(us);

} // namespace
} // namespace fdem::bench
