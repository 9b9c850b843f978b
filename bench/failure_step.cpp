/// fdem-bench, the failure step: the whole ExplicitSolver::step() of the
/// 100k cantilever with the Hoffman failure model (plane stress, fracture
/// energy softening), and the library's Hoffman return on its own. See
/// docs/performance.md.

#include "common.h"

#include <benchmark/benchmark.h>

namespace fdem::bench
{
namespace
{

/// The 100k cantilever of BM_elastic_step (0 deg T300 ply, small strain)
/// with the Hoffman failure model on every element (make_failure_model).
/// Arg "plastic_permille": that many elements per thousand are plastic in
/// every timed step; the others stay elastic but pay the trial check.
/// Counters as BM_elastic_step; "plastic" = the elements with kappa > 0 at
/// the end, "failed" those failed.
void BM_ply_failure_step(benchmark::State& state)
{
  const auto model = make_failure_model(static_cast<double>(state.range(0)));
  solver::ExplicitSolver s(*model, 1);
  for (int i = 0; i < warmup_steps; ++i)
    s.step();
  timed_steps(state, big_mesh, [&s] { s.step(); });
  const auto counts = plastic_counts(s);
  if (!s.material_failure().empty())
    state.SkipWithError(s.material_failure().c_str());
  state.counters["plastic"] = static_cast<double>(counts.plastic);
  state.counters["failed"] = static_cast<double>(counts.failed);
  state.counters["B/elem"] = static_cast<double>(s.memory_bytes()) / big_mesh;
}
BENCHMARK(BM_ply_failure_step)
    ->ArgName("plastic_permille")
    ->Arg(0)
    ->Arg(10)
    ->UseRealTime()
    ->Unit(us);

/// The plastic return on its own: 4096 material points (HoffmanPoints of
/// common.h), each iteration returns all of them from the same start. Arg
/// 1: points inside the surface instead (the elastic check alone).
/// Counters: returns per second (returns/s = items_per_second), Newton
/// iterations per return.
void BM_hoffman_return(benchmark::State& state)
{
  HoffmanPoints points(state.range(0) != 0, 4096);
  long failures = 0, iterations = 0, returns = 0;
  for (auto _ : state)
  {
    const auto t = points.return_all();
    failures += t.failures;
    iterations += t.iterations;
    returns += points.size();
  }
  if (failures > 0)
    state.SkipWithError("a return failed");
  set_items(state, points.size());
  state.counters["returns/s"] =
      benchmark::Counter(static_cast<double>(returns), benchmark::Counter::kIsRate);
  state.counters["newton_its"] = static_cast<double>(iterations) / static_cast<double>(returns);
}
BENCHMARK(BM_hoffman_return)->ArgName("elastic")->Arg(0)->Arg(1)->Unit(us);

} // namespace
} // namespace fdem::bench
