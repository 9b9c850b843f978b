/// fdem-bench, contact on its own: detection (broad phase) and the narrow
/// phase of the library's penalty contact, 2D (node to segment) and 3D
/// (node to face), on the checkerboards of common.h. See
/// docs/performance.md.

#include "common.h"

#include <benchmark/benchmark.h>

namespace fdem::bench
{
namespace
{

/// Args: boundary nodes (10k, 100k, 1M); "rebuild": the broad phase and the
/// narrow phase every step (the worst case, nodes moved beyond the skin),
/// else the narrow phase alone on a valid Verlet list. Counters: boundary
/// nodes per second (boundary_nodes/s = items_per_second), candidate pairs,
/// active pairs, contact bytes per boundary node.
void contact_step(benchmark::State& state, int dim)
{
  const bool rebuild = state.range(1) != 0;
  ContactCheckerboard board(dim, state.range(0));
  if (rebuild)
    for (int w = 0; w < 2; ++w) // warm: the rebuild's arrays at their full size
    {
      board.move();
      board.step();
    }
  for (auto _ : state)
  {
    if (rebuild)
      board.move();
    board.step();
  }
  const auto nodes = static_cast<double>(board.boundary_nodes());
  set_items(state, board.boundary_nodes());
  state.counters["boundary_nodes/s"] = benchmark::Counter(
      nodes * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["pairs"] = static_cast<double>(board.candidates());
  state.counters["active"] = static_cast<double>(board.active());
  state.counters["B/node"] = static_cast<double>(board.memory_bytes()) / nodes;
}

void contact_args(benchmark::internal::Benchmark* b)
{
  b->ArgNames({"boundary_nodes", "rebuild"});
  for (const std::int64_t rebuild : {0, 1})
    for (const std::int64_t nodes : {10000, 100000, 1000000})
      b->Args({nodes, rebuild});
}

/// 2D: unit squares of two triangles (4 boundary nodes each).
void BM_contact(benchmark::State& state)
{
  contact_step(state, 2);
}
BENCHMARK(BM_contact)->Apply(contact_args)->Unit(ms);

/// 3D: unit cubes of one hexahedron (12 contact triangles, 8 boundary nodes
/// each).
void BM_contact_3d(benchmark::State& state)
{
  contact_step(state, 3);
}
BENCHMARK(BM_contact_3d)->Apply(contact_args)->Unit(ms);

} // namespace
} // namespace fdem::bench
