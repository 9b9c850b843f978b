/// fdem-bench: cost of the explicit elastic step against the targets of the
/// performance issue, measured against a minimal hand-written loop (the
/// yardstick) in the same run:
///   * >= 70 million element-updates/s on one core (100k-element mesh),
///   * 2-thread speed-up >= 90 % of the minimal threaded loop's speed-up,
///   * <= 400 bytes per element,
///   * set-up (element build, block colouring, stable step) small.
/// After the benchmarks the console reporter prints these ratios from the
/// medians (or single runs) of this invocation. See docs/performance.md.

#include "element/block_schedule.h"
#include "element/tri3_plane_stress.h"
#include "material/elastic_material.h"
#include "mesh/mesh.h"
#include "model/model.h"
#include "solver/explicit_solver.h"

#include <benchmark/benchmark.h>
#include <malloc.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

namespace
{
using namespace fdem;

// ---------------------------------------------------------------------------
// Models

/// The 100k mesh (224 x 224 squares, 100,352 triangles) and the paper's beam
/// (95 x 20 squares on an 80 x 2 mm strip, 3,800 triangles).
constexpr std::int64_t big_mesh = 100352;
constexpr std::int64_t beam_mesh = 3800;

struct MeshSize
{
  double lx, ly;
  int nx, ny;
};

MeshSize mesh_size(std::int64_t elements)
{
  if (elements == beam_mesh)
    return {80.0, 2.0, 95, 20};
  return {100.0, 100.0, 224, 224};
}

/// T300-like carbon/epoxy ply (MPa, t/mm^3).
material::ElasticMaterial t300()
{
  material::ElasticMaterial m;
  m.name = "T300-like";
  m.orthotropic = true;
  m.E1 = 146800;
  m.E2 = m.E3 = 11400;
  m.G12 = m.G13 = 6184;
  m.G23 = 3800;
  m.nu12 = m.nu13 = 0.3;
  m.nu23 = 0.5;
  m.rho = 1.55e-9;
  return m;
}

std::int32_t nearest_node(const mesh::Mesh& mesh, const std::vector<std::int32_t>& nodes, double x,
                          double y)
{
  std::int32_t best = nodes.front();
  double dbest = std::numeric_limits<double>::max();
  for (const std::int32_t n : nodes)
  {
    const double d = std::hypot(mesh.x[2 * n] - x, mesh.x[2 * n + 1] - y);
    if (d < dbest)
      dbest = d, best = n;
  }
  return best;
}

/// A cantilever: left edge fixed, -10 N in y at the middle of the right
/// edge, and an initial bending-like velocity so that every dof is active
/// from the first step (no zero or subnormal regions ahead of a wave front).
std::unique_ptr<model::Model> make_model(std::int64_t elements, double angle_deg)
{
  const MeshSize s = mesh_size(elements);
  auto m = std::make_unique<model::Model>();
  m->file = "fdem-bench";
  m->title = "cantilever";
  m->mesh = mesh::make_rectangle(s.lx, s.ly, s.nx, s.ny);
  mesh::reorder_for_locality(m->mesh);
  const auto mat = t300();
  element::Section sec;
  sec.name = "T300";
  sec.Q = material::rotate(material::plane_stress_stiffness(mat), angle_deg);
  sec.rho = mat.rho;
  sec.thickness = 1.0;
  m->sections = {sec};
  m->section_of_cell.assign(static_cast<std::size_t>(m->mesh.num_cells()), 0);
  m->functions = {model::TimeFunction{}};
  for (const std::int32_t n : m->mesh.find_group("left")->nodes)
    for (int d = 0; d < 2; ++d)
    {
      model::DofConstraint c;
      c.dof = 2 * n + d;
      c.kind = model::ConstraintKind::fixed;
      c.origin = "boundary[0] (left)";
      m->constraints.push_back(c);
    }
  const std::int32_t tip =
      nearest_node(m->mesh, m->mesh.find_group("right")->nodes, s.lx, s.ly / 2);
  m->loads.push_back({2 * tip + 1, -10.0, 0});
  const std::int32_t nn = m->mesh.num_nodes();
  m->initial_velocity.resize(2 * static_cast<std::size_t>(nn));
  for (std::int32_t n = 0; n < nn; ++n)
  {
    const double xr = m->mesh.x[2 * n] / s.lx, yr = m->mesh.x[2 * n + 1] / s.ly;
    m->initial_velocity[2 * n] = 100.0 * (yr - 0.5) * std::cos(0.5 * std::numbers::pi * xr);
    m->initial_velocity[2 * n + 1] = -1000.0 * std::sin(0.5 * std::numbers::pi * xr);
  }
  m->time.end = 1.0; // far beyond any benchmark
  m->time.dt = 0;    // automatic: safety_factor * stable limit
  return m;
}

/// Resident set size of this process (bytes).
double rss_bytes()
{
  std::ifstream statm("/proc/self/statm");
  double size = 0, resident = 0;
  statm >> size >> resident;
  return resident * static_cast<double>(sysconf(_SC_PAGESIZE));
}

constexpr int warmup_steps = 10;

// ---------------------------------------------------------------------------
// The fdem step

/// Args: elements (100352 | 3800), ply angle (deg), OpenMP threads.
void BM_elastic_step(benchmark::State& state)
{
  const std::int64_t ne = state.range(0);
  const auto angle = static_cast<double>(state.range(1));
  const auto threads = static_cast<int>(state.range(2));
  const double rss0 = rss_bytes();
  const auto model = make_model(ne, angle);
  const double rss1 = rss_bytes();
  solver::ExplicitSolver s(*model, threads);
  const double rss2 = rss_bytes();
  for (int i = 0; i < warmup_steps; ++i)
    s.step();
  for (auto _ : state)
  {
    s.step();
    benchmark::ClobberMemory();
  }
  const double err = s.energies().error();
  if (!std::isfinite(err) || err > 1e-3)
    state.SkipWithError("energy audit failed: the step is not computing what it should");
  const auto nd = static_cast<double>(ne);
  state.counters["updates/s"] =
      benchmark::Counter(nd * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["B/elem"] = static_cast<double>(s.memory_bytes()) / nd;
  state.counters["RSS_B/elem"] = (rss2 - rss1) / nd;     // the solver's own data
  state.counters["RSS_all_B/elem"] = (rss2 - rss0) / nd; // model (mesh, groups) + solver
  state.counters["colours"] = s.elements().schedule().num_colours();
  state.counters["energy_err"] = err;
}

void elastic_step_args(benchmark::internal::Benchmark* b)
{
  b->ArgNames({"elements", "angle", "omp"});
  for (const std::int64_t ne : {big_mesh, beam_mesh})
    for (const std::int64_t angle : {0, 45})
      for (const std::int64_t threads : {1, 2})
        b->Args({ne, angle, threads});
}
BENCHMARK(BM_elastic_step)->Apply(elastic_step_args)->UseRealTime()->Unit(benchmark::kMicrosecond);

// ---------------------------------------------------------------------------
// The yardstick: a minimal hand-written elastic triangle loop

/// Flat arrays of its own: connectivity, the six shape-function gradients
/// and the volume per element, one stiffness, u, v, 1/m and one force
/// buffer per thread.
struct MinimalLoop
{
  std::int32_t ne = 0;
  std::vector<std::int32_t> conn;        // 3 per element
  std::vector<double> geom;              // 7 per element: b0 b1 b2 c0 c1 c2 V
  std::array<double, 6> q{};             // Q11 Q12 Q16 Q22 Q26 Q66
  std::vector<double> u, v, minv;        // per dof; minv = 0 on fixed dofs
  std::vector<std::vector<double>> fbuf; // one force buffer per thread
  std::int32_t load_dof = 0;
  double load = 0, dt = 0;

  MinimalLoop(const model::Model& m, int threads)
  {
    const auto& x = m.mesh.x;
    conn = m.mesh.cells;
    ne = m.mesh.num_cells();
    const auto nd = x.size();
    const auto& Q = m.sections[0].Q;
    q = {Q[0], Q[1], Q[2], Q[4], Q[5], Q[8]};
    const double rho = m.sections[0].rho, t = m.sections[0].thickness;
    geom.resize(7 * static_cast<std::size_t>(ne));
    std::vector<double> mass(nd, 0.0);
    for (std::int32_t e = 0; e < ne; ++e)
    {
      const std::int32_t n0 = conn[3 * e], n1 = conn[3 * e + 1], n2 = conn[3 * e + 2];
      const double x0 = x[2 * n0], y0 = x[2 * n0 + 1], x1 = x[2 * n1], y1 = x[2 * n1 + 1];
      const double x2 = x[2 * n2], y2 = x[2 * n2 + 1];
      const double two_a = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
      double* g = &geom[7 * static_cast<std::size_t>(e)];
      g[0] = (y1 - y2) / two_a;
      g[1] = (y2 - y0) / two_a;
      g[2] = (y0 - y1) / two_a;
      g[3] = (x2 - x1) / two_a;
      g[4] = (x0 - x2) / two_a;
      g[5] = (x1 - x0) / two_a;
      g[6] = 0.5 * two_a * t;
      for (const std::int32_t n : {n0, n1, n2})
        mass[2 * n] += rho * g[6] / 3, mass[2 * n + 1] += rho * g[6] / 3;
    }
    minv.resize(nd);
    for (std::size_t i = 0; i < nd; ++i)
      minv[i] = 1.0 / mass[i];
    for (const auto& c : m.constraints)
      minv[c.dof] = 0;
    u.assign(nd, 0.0);
    v = m.initial_velocity;
    for (const auto& c : m.constraints)
      v[c.dof] = 0;
    fbuf.assign(static_cast<std::size_t>(threads), std::vector<double>(nd, 0.0));
    load_dof = m.loads[0].dof;
    load = m.loads[0].value;
    element::Tri3PlaneStress els;
    els.build(x, m.mesh.cells, m.section_of_cell, m.sections, "minimal");
    dt = 0.9 * els.stable_time_step(x).dt;
  }
};

/// f += f_int(u) of the elements [e0, e1).
void minimal_forces(std::int32_t e0, std::int32_t e1, const std::int32_t* __restrict conn,
                    const double* __restrict geom, const std::array<double, 6>& qa,
                    const double* __restrict u, double* __restrict f)
{
  const double q11 = qa[0], q12 = qa[1], q16 = qa[2], q22 = qa[3], q26 = qa[4], q66 = qa[5];
  for (std::int32_t e = e0; e < e1; ++e)
  {
    const std::int32_t n0 = conn[3 * e], n1 = conn[3 * e + 1], n2 = conn[3 * e + 2];
    const double* g = geom + 7 * static_cast<std::size_t>(e);
    const double b0 = g[0], b1 = g[1], b2 = g[2], c0 = g[3], c1 = g[4], c2 = g[5], vol = g[6];
    const double ux0 = u[2 * n0], uy0 = u[2 * n0 + 1];
    const double ux1 = u[2 * n1], uy1 = u[2 * n1 + 1];
    const double ux2 = u[2 * n2], uy2 = u[2 * n2 + 1];
    const double exx = b0 * ux0 + b1 * ux1 + b2 * ux2;
    const double eyy = c0 * uy0 + c1 * uy1 + c2 * uy2;
    const double gxy = c0 * ux0 + c1 * ux1 + c2 * ux2 + b0 * uy0 + b1 * uy1 + b2 * uy2;
    const double vx = vol * (q11 * exx + q12 * eyy + q16 * gxy);
    const double vy = vol * (q12 * exx + q22 * eyy + q26 * gxy);
    const double vs = vol * (q16 * exx + q26 * eyy + q66 * gxy);
    f[2 * n0] += b0 * vx + c0 * vs;
    f[2 * n0 + 1] += c0 * vy + b0 * vs;
    f[2 * n1] += b1 * vx + c1 * vs;
    f[2 * n1 + 1] += c1 * vy + b1 * vs;
    f[2 * n2] += b2 * vx + c2 * vs;
    f[2 * n2 + 1] += c2 * vy + b2 * vs;
  }
}

/// One step of the minimal loop: each thread integrates a contiguous share
/// of the elements into its own force buffer, then the node update sums the
/// buffers (and zeroes them) - the simplest correct threaded loop.
void minimal_step(MinimalLoop& m, int threads)
{
  const auto nd = static_cast<std::int64_t>(m.u.size());
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const auto e0 = static_cast<std::int32_t>(static_cast<std::int64_t>(m.ne) * t / nt);
    const auto e1 = static_cast<std::int32_t>(static_cast<std::int64_t>(m.ne) * (t + 1) / nt);
    minimal_forces(e0, e1, m.conn.data(), m.geom.data(), m.q, m.u.data(), m.fbuf[t].data());
    if (t == 0)
      m.fbuf[0][m.load_dof] -= m.load;
#pragma omp barrier
    double* __restrict u = m.u.data();
    double* __restrict v = m.v.data();
    const double* __restrict minv = m.minv.data();
    const double dt = m.dt;
    if (nt == 1)
    {
      double* __restrict f = m.fbuf[0].data();
#pragma omp for schedule(static)
      for (std::int64_t i = 0; i < nd; ++i)
      {
        v[i] -= dt * f[i] * minv[i];
        u[i] += dt * v[i];
        f[i] = 0;
      }
    }
    else
    {
      double* __restrict f0 = m.fbuf[0].data();
      double* __restrict f1 = m.fbuf[1].data();
#pragma omp for schedule(static)
      for (std::int64_t i = 0; i < nd; ++i)
      {
        v[i] -= dt * (f0[i] + f1[i]) * minv[i];
        u[i] += dt * v[i];
        f0[i] = 0;
        f1[i] = 0;
      }
    }
  }
}

/// Args: OpenMP threads (1 or 2), on the 100k mesh, full (45 deg) stiffness.
void BM_minimal_loop(benchmark::State& state)
{
  const auto threads = static_cast<int>(state.range(0));
  const auto model = make_model(big_mesh, 45);
  MinimalLoop m(*model, threads);
  for (int i = 0; i < warmup_steps; ++i)
    minimal_step(m, threads);
  for (auto _ : state)
  {
    minimal_step(m, threads);
    benchmark::ClobberMemory();
  }
  if (!std::all_of(m.u.begin(), m.u.end(), [](double x) { return std::isfinite(x); }))
    state.SkipWithError("minimal loop diverged");
  const auto nd = static_cast<double>(m.ne);
  state.counters["updates/s"] =
      benchmark::Counter(nd * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  const auto bytes =
      m.conn.size() * 4 + (m.geom.size() + 3 * m.u.size()) * 8 + m.fbuf.size() * m.u.size() * 8;
  state.counters["B/elem"] = static_cast<double>(bytes) / nd;
}
BENCHMARK(BM_minimal_loop)
    ->ArgName("omp")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// ---------------------------------------------------------------------------
// Set-up cost (100k elements)

struct SetupData
{
  std::unique_ptr<model::Model> model = make_model(big_mesh, 45);
  const std::vector<double>& x() const { return model->mesh.x; }
  void build(element::Tri3PlaneStress& els) const
  {
    els.build(model->mesh.x, model->mesh.cells, model->section_of_cell, model->sections,
              model->mesh.source);
  }
};

void set_rate(benchmark::State& state, std::int64_t elements)
{
  state.counters["elements/s"] = benchmark::Counter(
      static_cast<double>(elements * state.iterations()), benchmark::Counter::kIsRate);
}

/// Element build (gradients, volumes, block colouring) + stable step.
void BM_build(benchmark::State& state)
{
  const SetupData d;
  element::Tri3PlaneStress els;
  for (auto _ : state)
  {
    d.build(els);
    auto st = els.stable_time_step(d.x());
    benchmark::DoNotOptimize(st);
  }
  set_rate(state, els.size());
}
BENCHMARK(BM_build)->Unit(benchmark::kMillisecond);

/// The block colouring alone.
void BM_block_schedule(benchmark::State& state)
{
  const SetupData d;
  const auto& cells = d.model->mesh.cells;
  for (auto _ : state)
  {
    auto s = element::make_block_schedule(cells, 3, d.model->mesh.num_nodes(),
                                          element::Tri3PlaneStress::default_block_size);
    benchmark::DoNotOptimize(s.blocks.data());
  }
  set_rate(state, d.model->mesh.num_cells());
}
BENCHMARK(BM_block_schedule)->Unit(benchmark::kMillisecond);

/// The exact element bound of the stable step alone.
void BM_stable_dt(benchmark::State& state)
{
  const SetupData d;
  element::Tri3PlaneStress els;
  d.build(els);
  for (auto _ : state)
  {
    auto st = els.stable_time_step(d.x());
    benchmark::DoNotOptimize(st);
  }
  set_rate(state, els.size());
}
BENCHMARK(BM_stable_dt)->Unit(benchmark::kMillisecond);

/// The whole ExplicitSolver constructor (build, lumped mass, stable step).
void BM_solver_setup(benchmark::State& state)
{
  const SetupData d;
  for (auto _ : state)
  {
    solver::ExplicitSolver s(*d.model, 1);
    benchmark::DoNotOptimize(s.next_dt());
  }
  set_rate(state, d.model->mesh.num_cells());
}
BENCHMARK(BM_solver_setup)->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------
// Summary against the targets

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

  void print_summary() const
  {
    auto& out = GetOutputStream();
    auto line = [&out](const std::string& s) { out << s << '\n'; };
    char buf[512];
    const Entry* m1 = find("BM_minimal_loop/omp:1");
    const Entry* m2 = find("BM_minimal_loop/omp:2");
    const auto rate = [](const Entry* e) { return e ? e->counters.at("updates/s") : NAN; };
    line("");
    line("Targets (100,352 elements; medians when repeated):");
    const double min_speedup = rate(m2) / rate(m1);
    std::snprintf(buf, sizeof buf,
                  "  minimal loop: %.1f M/s on 1 thread, %.1f M/s on 2 threads, speed-up %.2f",
                  rate(m1) * 1e-6, rate(m2) * 1e-6, min_speedup);
    line(buf);
    for (const int angle : {0, 45})
    {
      const Entry* f1 = find(step_key(big_mesh, angle, 1));
      const Entry* f2 = find(step_key(big_mesh, angle, 2));
      if (!f1)
        continue;
      const double speedup = rate(f2) / rate(f1);
      std::snprintf(buf, sizeof buf,
                    "  fdem step, angle %2d: 1 thread %.1f M/s = %.2f x target 70 M/s "
                    "(%.0f %% of minimal loop); 2 threads %.1f M/s, speed-up %.2f = %.0f %% of "
                    "minimal's (target >= 90 %%); %.0f bytes/element (target <= 400)",
                    angle, rate(f1) * 1e-6, rate(f1) / 70e6, 100 * rate(f1) / rate(m1),
                    rate(f2) * 1e-6, speedup, 100 * speedup / min_speedup,
                    f1->counters.at("B/elem"));
      line(buf);
    }
    const Entry* step = find(step_key(big_mesh, 45, 1));
    for (const char* name : {"BM_build", "BM_block_schedule", "BM_stable_dt", "BM_solver_setup"})
    {
      const Entry* e = find(std::string(name) + "/");
      if (!e || !step)
        continue;
      std::snprintf(buf, sizeof buf, "  %-18s %8.2f ms = %5.1f single-thread steps", name,
                    e->seconds * 1e3, e->seconds / step->seconds);
      line(buf);
    }
    out.flush();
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
