/// fdem-bench: Google Benchmark program of the solver's cost by subject,
/// one source file each: elastic_step.cpp (2D triangles, set-up),
/// minimal_loop.cpp (the yardstick), bonded_step.cpp, contact.cpp,
/// failure_step.cpp (Hoffman), solid_step.cpp (3D), topology.cpp (cracks),
/// memory.cpp; the shared set-up in common.h. After the benchmarks the
/// console reporter prints the targets of the performance issue and each
/// step's ratio to the minimal loop, from the medians (or single runs) of
/// this invocation. See docs/performance.md.

#include "common.h"

#include <benchmark/benchmark.h>
#include <malloc.h>
#include <unistd.h>

#include <cstdio>
#include <limits>
#include <map>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace
{

using fdem::bench::beam_mesh;
using fdem::bench::big_mesh;

class SummaryReporter : public benchmark::ConsoleReporter
{
public:
  using benchmark::ConsoleReporter::ConsoleReporter;

  void ReportRuns(const std::vector<Run>& runs) override
  {
    benchmark::ConsoleReporter::ReportRuns(runs);
    for (const auto& r : runs)
    {
      if (r.error_occurred)
        continue;
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (!median && r.run_type != Run::RT_Iteration)
        continue;
      auto& e = results_[r.run_name.function_name + "/" + r.run_name.args];
      if (!median && e.from_median)
        continue;
      e.from_median = median;
      e.seconds = r.real_accumulated_time / static_cast<double>(r.iterations);
      for (const auto& [name, c] : r.counters)
        e.counters[name] = c.value;
    }
  }

  void Finalize() override
  {
    print_summary();
    benchmark::ConsoleReporter::Finalize();
  }

private:
  struct Entry
  {
    bool from_median = false;
    double seconds = 0; // real time per iteration
    std::map<std::string, double> counters;
  };

  const Entry* find(const std::string& key) const
  {
    const auto it = results_.find(key);
    return it == results_.end() ? nullptr : &it->second;
  }

  static std::string step_key(std::int64_t ne, int angle, int threads)
  {
    return "BM_elastic_step/elements:" + std::to_string(ne) + "/angle:" + std::to_string(angle) +
           "/omp:" + std::to_string(threads);
  }

  static double rate(const Entry* e, const char* counter)
  {
    if (!e)
      return std::numeric_limits<double>::quiet_NaN();
    const auto it = e->counters.find(counter);
    return it == e->counters.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
  }

  void print_summary() const
  {
    auto& out = GetOutputStream();
    char buf[640];
    const Entry* m1 = find("BM_minimal_loop/omp:1");
    const Entry* m2 = find("BM_minimal_loop/omp:2");
    out << "\nTargets, 100,352 elements (medians of the repetitions if repeated). updates/s: "
           "mean over the timed steps;\np50: median step (robust to other processes)\n";
    for (const char* counter : {"updates/s", "p50_updates/s"})
    {
      if (!m1 || !m2)
        break;
      const double min_speedup = rate(m2, counter) / rate(m1, counter);
      std::snprintf(buf, sizeof buf,
                    "  [%s] minimal loop: 1 thread %.1f M/s, 2 threads %.1f M/s, speed-up %.2f\n",
                    counter, rate(m1, counter) * 1e-6, rate(m2, counter) * 1e-6, min_speedup);
      out << buf;
      for (const int angle : {0, 45})
      {
        const Entry* one = find(step_key(big_mesh, angle, 1));
        const Entry* two = find(step_key(big_mesh, angle, 2));
        if (!one)
          continue;
        const double r1 = rate(one, counter), r2 = rate(two, counter);
        const double speedup = r2 / r1;
        std::snprintf(
            buf, sizeof buf,
            "  [%s] fdem step, angle %-2d: 1 thread %6.1f M/s = %.2f x 70 M/s (%3.0f %% of "
            "minimal); 2 threads %6.1f M/s, speed-up %.2f = %3.0f %% of minimal's "
            "(target 90 %%)\n",
            counter, angle, r1 * 1e-6, r1 / 70e6, 100 * r1 / rate(m1, counter), r2 * 1e-6, speedup,
            100 * speedup / min_speedup);
        out << buf;
      }
    }
    if (const Entry* e = find("BM_interleaved/"))
    {
      std::snprintf(buf, sizeof buf,
                    "  [interleaved, p50] 1 thread: fdem %.1f, minimal %.1f M/s (%.0f %%); "
                    "2-thread speed-ups: minimal %.2f, fdem %.2f = %.0f %% of minimal's "
                    "(target 90 %%)\n",
                    rate(e, "fdem1") * 1e-6, rate(e, "min1") * 1e-6, 100 * rate(e, "fdem1/min1"),
                    rate(e, "min_x"), rate(e, "fdem_x"), 100 * rate(e, "fdem_x/min_x"));
      out << buf;
    }
    print_ratios(out, m1);
    for (const int angle : {0, 45})
      for (const std::int64_t ne : {big_mesh, beam_mesh})
        if (const Entry* e = find(step_key(ne, angle, 1)))
        {
          std::snprintf(buf, sizeof buf,
                        "  memory, %6lld elements, angle %2d: %.0f bytes/element "
                        "(RSS increase %.0f), target <= 400\n",
                        static_cast<long long>(ne), angle, rate(e, "B/elem"),
                        rate(e, "RSS_B/elem"));
          out << buf;
        }
    const Entry* step = find(step_key(big_mesh, 45, 1));
    for (const char* name : {"BM_build", "BM_block_schedule", "BM_stable_dt", "BM_solver_setup"})
    {
      const Entry* e = find(std::string(name) + "/");
      if (!e || !step)
        continue;
      std::snprintf(buf, sizeof buf, "  set-up %-18s %8.2f ms = %5.1f single-thread steps\n", name,
                    e->seconds * 1e3, e->seconds / step->seconds);
      out << buf;
    }
    out.flush();
  }

  /// The steps of the acceptance (elastic, bonded, failure, wedge) against
  /// the minimal loop of the same run, one thread, p50.
  void print_ratios(std::ostream& out, const Entry* m1) const
  {
    if (!m1)
      return;
    struct Row
    {
      const char* what;
      std::string key;
    };
    const Row rows[] = {
        {"elastic step, 100k, 0 deg", step_key(big_mesh, 0, 1)},
        {"elastic step, 100k, 45 deg", step_key(big_mesh, 45, 1)},
        {"bonded step, finite, contact", "BM_bonded_step/finite:1/contact:1/omp:1"},
        {"failure step, 1% plastic", "BM_ply_failure_step/plastic_permille:10"},
        {"wedge step, small strain", "BM_solid_step/type:2/finite:0/omp:1"},
    };
    char buf[256];
    const double ref = rate(m1, "p50_updates/s");
    for (const auto& r : rows)
      if (const Entry* e = find(r.key))
      {
        const double p50 = rate(e, "p50_updates/s");
        std::snprintf(buf, sizeof buf,
                      "  [p50, 1 thread] %-30s %7.1f M/s = %5.3f x the minimal loop (%.1f M/s)\n",
                      r.what, p50 * 1e-6, p50 / ref, ref * 1e-6);
        out << buf;
      }
  }

  std::map<std::string, Entry> results_;
};

} // namespace

int main(int argc, char** argv)
{
  // A fixed mmap threshold: large arrays are mapped and unmapped on their
  // own, so the RSS increase across a constructor is the memory it keeps.
  mallopt(M_MMAP_THRESHOLD, 128 * 1024);
  bool console = true;
  for (int i = 1; i < argc; ++i)
  {
    const std::string_view a = argv[i];
    if (a.starts_with("--benchmark_format=") && a != "--benchmark_format=console")
      console = false;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv))
    return 1;
  if (console)
  {
    SummaryReporter reporter(isatty(STDOUT_FILENO) ? benchmark::ConsoleReporter::OO_ColorTabular
                                                   : benchmark::ConsoleReporter::OO_Tabular);
    benchmark::RunSpecifiedBenchmarks(&reporter);
  }
  else
    benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
