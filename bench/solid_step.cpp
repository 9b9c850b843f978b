/// fdem-bench, 3D solids: the whole ExplicitSolver::step() of a plate of
/// tetrahedra, wedges or hexahedra (make_plate_3d of common.h), and the
/// element forces of the wedges alone (affine and general kernels). See
/// docs/performance.md.

#include "common.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

namespace fdem::bench
{
namespace
{

/// Args: cell type (1 tetrahedron4, 2 wedge6, 3 hexahedron8), finite (0/1),
/// OpenMP threads. The elastic step of a 3D plate: element-updates per
/// second and bytes per element (solver arrays) and the time to build the
/// solver (the exact element stable step is most of it).
void BM_solid_step(benchmark::State& state)
{
  const auto type = static_cast<mesh::CellType>(state.range(0));
  const bool finite = state.range(1) != 0;
  const auto threads = static_cast<int>(state.range(2));
  const auto model = make_plate_3d(type, 30.0, finite);
  const double rss1 = rss_bytes();
  const auto t0 = std::chrono::steady_clock::now();
  solver::ExplicitSolver s(*model, threads);
  const double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rss2 = rss_bytes();
  for (int i = 0; i < warmup_steps; ++i)
    s.step();
  const auto ne = static_cast<std::int64_t>(model->mesh.num_cells());
  timed_steps(state, ne, [&s] { s.step(); });
  const double err = check_energy(state, s);
  const auto nd = static_cast<double>(ne);
  state.counters["cells"] = nd;
  state.counters["B/elem"] = static_cast<double>(s.memory_bytes()) / nd;
  state.counters["RSS_B/elem"] = (rss2 - rss1) / nd;
  state.counters["setup_s"] = setup;
  state.counters["energy_err"] = err;
}

/// The element forces of the 3D plate alone (element set, one thread, with
/// the strain energy as in a step). Args: type (as BM_solid_step), finite,
/// affine (1: extruded wedges take the compact kernel, 0: the general one).
/// Counters as BM_elastic_step; geom_B/elem: the element set's bytes.
void BM_solid_forces(benchmark::State& state)
{
  const auto type = static_cast<mesh::CellType>(state.range(0));
  const bool finite = state.range(1) != 0, affine = state.range(2) != 0;
  const auto model = make_plate_3d(type, 30.0, finite);
  Elements els(*model, affine);
  els.build();
  const auto n = model->mesh.x.size();
  std::vector<double> u(n), f(n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    u[i] = 1e-4 * std::sin(0.37 * static_cast<double>(i));
  timed_steps(state, els.size(),
              [&]
              {
                std::fill(f.begin(), f.end(), 0.0);
                els.add_forces(u, f, true);
              });
  state.counters["geom_B/elem"] =
      static_cast<double>(els.memory_bytes()) / static_cast<double>(els.size());
}
BENCHMARK(BM_solid_forces)
    ->ArgNames({"type", "finite", "affine"})
    ->ArgsProduct({{2}, {0, 1}, {1, 0}})
    ->Unit(ms);

/// Wedges small and finite on 1 and 2 threads; hexahedra and tetrahedra
/// small on 1.
BENCHMARK(BM_solid_step)
    ->ArgNames({"type", "finite", "omp"})
    ->ArgsProduct({{2}, {0, 1}, {1, 2}})
    ->Args({3, 0, 1})
    ->Args({1, 0, 1})
    ->UseRealTime()
    ->Unit(ms);

} // namespace
} // namespace fdem::bench
