/// fdem-screen-bench: Google Benchmark programs of the screen (issue 6).
///
///   build-rel/bin/fdem-screen-bench
///   mpirun -n 2 --bind-to none build-rel/bin/fdem-screen-bench --benchmark_filter=case
///
/// BM_return_map: the material point update of the Newton loop (3D,
/// a T800 ply at 30 deg), elastic and plastic trial states: point-updates
/// per second and bytes of state per point.
/// BM_screen_case: the whole screen of a case file (default: the bundled
/// plate case, examples/plate_impact/case.toml; FDEM_SCREEN_CASE picks
/// another), from the mesh to the marked region, without files: wall time,
/// cells per second, resident memory per cell. A fixed iteration count
/// keeps the ranks of an MPI run in step; only rank 0 reports.

#include "analysis.h"
#include "case_file.h"
#include "material/material_library.h"
#include "material_point.h"

#include <benchmark/benchmark.h>
#include <dolfinx/common/log.h>
#include <petscsys.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>

namespace
{
using namespace fdem;
using namespace fdem::screen;

double rss_bytes()
{
  std::ifstream f("/proc/self/status");
  std::string key;
  while (f >> key)
  {
    if (key == "VmHWM:")
    {
      double kb = 0;
      f >> kb;
      return kb * 1024.0;
    }
    std::getline(f, key);
  }
  return 0;
}

/// Arg: 0 elastic trial states (strains of 1e-4), 1 mostly plastic
/// (random strains of 8e-3, about ten times the transverse yield strain;
/// the plastic fraction is reported).
void BM_return_map(benchmark::State& state)
{
  const auto m =
      material::read_material_library(material::default_library_path()).at("T800/P2302-19");
  const PointLaw law = make_law(m, 30.0, 0, 200.0, 6);
  const double scale = state.range(0) == 0 ? 1e-4 : 8e-3;
  const std::size_t n = 4096;
  std::vector<double> eps(6 * n);
  std::mt19937 rng(1);
  std::normal_distribution<double> g(0.0, 1.0);
  for (auto& e : eps)
    e = scale * g(rng);
  std::vector<PointState> st(n), tr(n);
  std::vector<double> sig(6 * n), tan(36 * n);
  std::size_t plastic = 0;
  for (auto _ : state)
  {
    plastic = 0;
    for (std::size_t i = 0; i < n; ++i)
      plastic +=
          return_map(law, &eps[6 * i], st[i], tr[i], &sig[6 * i], &tan[36 * i]).plastic ? 1 : 0;
    benchmark::DoNotOptimize(sig.data());
  }
  state.counters["point_updates/s"] =
      benchmark::Counter(static_cast<double>(n) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
  state.counters["plastic_fraction"] = static_cast<double>(plastic) / static_cast<double>(n);
  // Per point: committed and trial states, stress and tangent.
  state.counters["bytes/point"] = 2.0 * sizeof(PointState) + (6 + 36) * sizeof(double);
}
BENCHMARK(BM_return_map)->ArgName("plastic")->DenseRange(0, 1)->Unit(benchmark::kMicrosecond);

void BM_screen_case(benchmark::State& state)
{
  const char* env = std::getenv("FDEM_SCREEN_CASE");
  const std::string file = env ? env : FDEM_SOURCE_DIR "/examples/plate_impact/case.toml";
  const Case c = read_case(file);
  RunOptions opt;
  opt.verbose = false;
  ScreenResult r;
  for (auto _ : state)
    r = run_screen(MPI_COMM_WORLD, c, opt);
  state.counters["cells"] = static_cast<double>(r.cells);
  state.counters["unknowns"] = static_cast<double>(r.dofs);
  state.counters["ranks"] = r.ranks;
  state.counters["cells/s"] =
      benchmark::Counter(static_cast<double>(r.cells) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  double hwm = rss_bytes(), sum = 0;
  MPI_Allreduce(&hwm, &sum, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  state.counters["peak_rss_MB"] = sum / 1e6; // summed over the ranks
  state.counters["bytes/cell"] = sum / static_cast<double>(r.cells);
}
BENCHMARK(BM_screen_case)->Iterations(3)->UseRealTime()->Unit(benchmark::kSecond);

/// Reports nothing (the ranks other than 0).
class NullReporter : public benchmark::BenchmarkReporter
{
public:
  bool ReportContext(const Context&) override { return true; }
  void ReportRuns(const std::vector<Run>&) override {}
};
} // namespace

int main(int argc, char** argv)
{
  dolfinx::init_logging(argc, argv);
  PetscInitialize(&argc, &argv, nullptr, nullptr);
  benchmark::Initialize(&argc, argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank == 0)
    benchmark::RunSpecifiedBenchmarks();
  else
  {
    NullReporter quiet;
    benchmark::RunSpecifiedBenchmarks(&quiet);
  }
  benchmark::Shutdown();
  PetscFinalize();
  return 0;
}
