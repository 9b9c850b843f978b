/// fdem-bench, the bonded step: the whole ExplicitSolver::step() of a
/// layered model of eight plies joined by bonded interfaces (and optionally
/// contact between them), make_layered_model of common.h. See
/// docs/performance.md.

#include "common.h"

#include <benchmark/benchmark.h>

#include <string>

namespace fdem::bench
{
namespace
{

/// Args: finite kinematics (0/1), contact (0/1), OpenMP threads. Counter
/// "updates/s" (and items_per_second): (elements + bonds) per second, as
/// the issue counts them; B/elem: solver bytes per element.
void BM_bonded_step(benchmark::State& state)
{
  const bool finite = state.range(0) != 0, contact = state.range(1) != 0;
  const auto threads = static_cast<int>(state.range(2));
  const auto model = make_layered_model(contact);
  model->finite_strain = finite;
  solver::ExplicitSolver s(*model, threads);
  for (int i = 0; i < warmup_steps; ++i)
    s.step();
  const auto bonds = bond_counts(s).bonds;
  const std::int64_t ne = num_elements(s);
  timed_steps(state, ne + bonds, [&s] { s.step(); });
  check_energy(state, s);
  if (const auto failed = bond_counts(s).failed; failed > 0)
    state.SkipWithError(("failed bonds " + std::to_string(failed)).c_str());
  state.counters["elements"] = static_cast<double>(ne);
  state.counters["bonds"] = static_cast<double>(bonds);
  state.counters["B/elem"] = static_cast<double>(s.memory_bytes()) / static_cast<double>(ne);
}
/// Small strain; finite; finite with contact, on 1 and 2 threads.
BENCHMARK(BM_bonded_step)
    ->ArgNames({"finite", "contact", "omp"})
    ->Args({0, 0, 1})
    ->Args({1, 0, 1})
    ->ArgsProduct({{1}, {1}, {1, 2}})
    ->UseRealTime()
    ->Unit(us);

} // namespace
} // namespace fdem::bench
