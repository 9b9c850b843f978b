/// fdem-bench, the elastic step of 2D triangles: the whole
/// ExplicitSolver::step() (small and finite strain, 1 and 2 threads), the
/// element forces alone, the ratios to the minimal loop measured in turns,
/// and the set-up (element build, block colouring, stable step). The
/// targets of the performance issue, for the 100k-element mesh:
///   * >= 70 million element-updates/s on one core,
///   * 2-thread speed-up >= 90 % of the minimal threaded loop's,
///   * <= 400 bytes per element,
///   * set-up small.
/// See docs/performance.md.

#include "common.h"
#include "minimal_loop.h"

#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <string>
#include <vector>

namespace fdem::bench
{
namespace
{

/// Args: elements (100352 | 3800), ply angle (deg), OpenMP threads.
/// BM_elastic_step: small-strain (linear) kinematics, the elastic step of
/// the targets; BM_elastic_step_finite: the default total Lagrangian
/// (St. Venant-Kirchhoff) kinematics.
void elastic_step(benchmark::State& state, bool finite)
{
  const std::int64_t ne = state.range(0);
  const auto angle = static_cast<double>(state.range(1));
  const auto threads = static_cast<int>(state.range(2));
  const double rss0 = rss_bytes();
  const auto model = make_cantilever(ne, angle);
  model->finite_strain = finite;
  const double rss1 = rss_bytes();
  solver::ExplicitSolver s(*model, threads);
  const double rss2 = rss_bytes();
  for (int i = 0; i < warmup_steps; ++i)
    s.step();
  timed_steps(state, ne, [&s] { s.step(); });
  const double err = check_energy(state, s);
  const auto nd = static_cast<double>(ne);
  state.counters["B/elem"] = static_cast<double>(s.memory_bytes()) / nd;
  state.counters["RSS_B/elem"] = (rss2 - rss1) / nd;     // the solver's own data
  state.counters["RSS_all_B/elem"] = (rss2 - rss0) / nd; // model (mesh, groups) + solver
  state.counters["colours"] = num_colours(s);
  state.counters["energy_err"] = err;
}
void BM_elastic_step(benchmark::State& state)
{
  elastic_step(state, false);
}
void BM_elastic_step_finite(benchmark::State& state)
{
  elastic_step(state, true);
}

void elastic_step_args(benchmark::internal::Benchmark* b)
{
  b->ArgNames({"elements", "angle", "omp"});
  for (const std::int64_t ne : {big_mesh, beam_mesh})
    for (const std::int64_t angle : {0, 45})
      for (const std::int64_t threads : {1, 2})
        b->Args({ne, angle, threads});
}
BENCHMARK(BM_elastic_step)->Apply(elastic_step_args)->UseRealTime()->Unit(us);
BENCHMARK(BM_elastic_step_finite)->Apply(elastic_step_args)->UseRealTime()->Unit(us);

/// The element forces alone, one thread, on the warmed 100k cantilever.
/// impl (numbers kept from the earlier diagnostics, whose prototype
/// variants 2-5, 7, 8 were removed):
///  0 fdem's add_internal_forces with the strain energy (what step() calls)
///  1 fdem's add_internal_forces without the strain energy
///  6 the minimal loop's kernel (7 doubles of geometry, natural order)
void BM_kernel_forces(benchmark::State& state)
{
  const auto impl = state.range(0);
  const WarmCantilever w;
  const MinimalLoop m(*w.model, 1);
  Elements els(*w.model); // as the solver's: elastic, no state
  els.build();
  const auto disp = w.solver.displacement();
  const std::vector<double> u(disp.begin(), disp.end());
  std::vector<double> f(u.size(), 0.0);
  for (auto _ : state)
  {
    if (impl == 6)
      minimal_forces(0, m.ne, m.conn.data(), m.geom.data(), m.q, u.data(), f.data());
    else
      els.add_forces(u, f, impl == 0);
    benchmark::ClobberMemory();
  }
  set_items(state, m.ne);
  state.counters["updates/s"] =
      benchmark::Counter(static_cast<double>(m.ne) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_kernel_forces)->ArgName("impl")->Arg(0)->Arg(1)->Arg(6)->Unit(us);

/// The speed-up comparison made robust to other processes: the fdem step
/// and the minimal loop, on 1 and 2 threads, on the 100k mesh (45 deg), run
/// in turns of `turn` steps so that all of them see the same background
/// load; each step is timed and the medians compared. Counters
/// (element-updates/s of the median step): fdem1/2, min1/2; the 2-thread
/// speed-ups (_x) and fdem's ratio to the minimal loop's (target >= 0.9);
/// fdem1/min1, the 1-thread ratio. items_per_second: all the element
/// updates of the run.
void BM_interleaved(benchmark::State& state)
{
  constexpr int turn = 10;
  const auto model = make_cantilever(big_mesh, 45);
  solver::ExplicitSolver f1(*model, 1), f2(*model, 2);
  MinimalLoop m1(*model, 1), m2(*model, 2);
  for (int i = 0; i < warmup_steps; ++i)
  {
    f1.step();
    f2.step();
    minimal_step(m1, 1);
    minimal_step(m2, 2);
  }
  std::array<std::vector<double>, 4> t;
  auto run = [&t](std::size_t i, auto&& step)
  {
    using clock = std::chrono::steady_clock;
    for (int k = 0; k < turn; ++k)
    {
      const auto t0 = clock::now();
      step();
      benchmark::ClobberMemory();
      t[i].push_back(std::chrono::duration<double>(clock::now() - t0).count());
    }
  };
  for (auto _ : state)
  {
    run(0, [&] { f1.step(); });
    run(1, [&] { f2.step(); });
    run(2, [&] { minimal_step(m1, 1); });
    run(3, [&] { minimal_step(m2, 2); });
  }
  set_items(state, static_cast<std::int64_t>(t.size()) * turn * big_mesh);
  std::array<double, 4> r{};
  for (std::size_t i = 0; i < t.size(); ++i)
  {
    auto& v = t[i];
    std::sort(v.begin(), v.end());
    r[i] = v.empty() ? 0.0 : static_cast<double>(big_mesh) / v[v.size() / 2];
  }
  auto& c = state.counters;
  c["fdem1"] = r[0], c["fdem2"] = r[1], c["min1"] = r[2], c["min2"] = r[3];
  const double min_x = r[3] / r[2];
  c["min_x"] = min_x;
  c["fdem_x"] = r[1] / r[0], c["fdem_x/min_x"] = r[1] / r[0] / min_x;
  c["fdem1/min1"] = r[0] / r[2];
}
BENCHMARK(BM_interleaved)->UseRealTime()->MinTime(2.0)->Unit(ms);

// ---------------------------------------------------------------------------
// Set-up cost (100k elements). Counters: elements/s (= items_per_second).

void set_rate(benchmark::State& state, std::int64_t elements)
{
  set_items(state, elements);
  state.counters["elements/s"] = benchmark::Counter(
      static_cast<double>(elements * state.iterations()), benchmark::Counter::kIsRate);
}

/// BM_build: the element build (gradients, volumes, block colouring) and
/// the stable step; BM_stable_dt: the exact element bound of the stable
/// step alone.
void triangles_setup(benchmark::State& state, bool build)
{
  const auto model = make_cantilever(big_mesh, 45);
  Elements els(*model);
  els.build();
  for (auto _ : state)
  {
    if (build)
      els.build();
    benchmark::DoNotOptimize(els.stable_dt());
  }
  set_rate(state, els.size());
}
void BM_build(benchmark::State& state)
{
  triangles_setup(state, true);
}
BENCHMARK(BM_build)->Unit(ms);
void BM_stable_dt(benchmark::State& state)
{
  triangles_setup(state, false);
}
BENCHMARK(BM_stable_dt)->Unit(ms);

/// The block colouring alone.
void BM_block_schedule(benchmark::State& state)
{
  const auto model = make_cantilever(big_mesh, 45);
  for (auto _ : state)
    benchmark::DoNotOptimize(colour_blocks(*model));
  set_rate(state, model->mesh.num_cells());
}
BENCHMARK(BM_block_schedule)->Unit(ms);

/// The whole ExplicitSolver constructor (build, lumped mass, stable step).
void BM_solver_setup(benchmark::State& state)
{
  const auto model = make_cantilever(big_mesh, 45);
  for (auto _ : state)
  {
    solver::ExplicitSolver s(*model, 1);
    benchmark::DoNotOptimize(s.next_dt());
  }
  set_rate(state, model->mesh.num_cells());
}
BENCHMARK(BM_solver_setup)->Unit(ms);

} // namespace
} // namespace fdem::bench
