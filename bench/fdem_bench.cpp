/// fdem-bench: cost of the explicit elastic step against the targets of the
/// performance issue, measured against a minimal hand-written loop (the
/// yardstick) in the same run:
///   * >= 70 million element-updates/s on one core (100k-element mesh),
///   * 2-thread speed-up >= 90 % of the minimal threaded loop's speed-up,
///   * <= 400 bytes per element,
///   * set-up (element build, block colouring, stable step) small.
/// After the benchmarks the console reporter prints these ratios from the
/// medians (or single runs) of this invocation. See docs/performance.md.

#include "contact/penalty_contact.h"
#include "element/block_schedule.h"
#include "element/tri3_plane_stress.h"
#include "material/elastic_material.h"
#include "material/hoffman.h"
#include "mesh/bodies.h"
#include "mesh/mesh.h"
#include "model/model.h"
#include "solver/explicit_solver.h"

#include <benchmark/benchmark.h>
#include <malloc.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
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

/// Fix both components of every node of a group.
void clamp(model::Model& m, const std::string& group)
{
  for (const std::int32_t n : m.mesh.find_group(group)->nodes)
    for (int d = 0; d < 2; ++d)
    {
      model::DofConstraint c;
      c.dof = 2 * n + d;
      c.kind = model::ConstraintKind::fixed;
      c.origin = "boundary[0] (" + group + ")";
      m.constraints.push_back(c);
    }
}

/// A cantilever: left edge fixed, -10 N in y at the middle of the right
/// edge, and an initial bending-like velocity so that every dof is active
/// from the first step (no zero or subnormal regions ahead of a wave front).
std::unique_ptr<model::Model> make_model(std::int64_t elements, double angle_deg)
{
  const MeshSize s = mesh_size(elements);
  auto m = std::make_unique<model::Model>();
  m->file = "fdem-bench";
  // The elastic step of the targets (and of the minimal loop) is linear;
  // BM_elastic_step_finite switches to the total Lagrangian kinematics.
  m->finite_strain = false;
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
  clamp(*m, "left");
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

/// Run `step` once per benchmark iteration, timing each step as well: on a
/// machine shared with other processes the median step ("p50") and the
/// fastest step ("best") are far less noisy than the mean rate. Counters
/// are element-updates per second.
template <class Step> void timed_steps(benchmark::State& state, std::int64_t elements, Step&& step)
{
  using clock = std::chrono::steady_clock;
  std::vector<double> t;
  t.reserve(static_cast<std::size_t>(state.max_iterations));
  for (auto _ : state)
  {
    const auto t0 = clock::now();
    step();
    benchmark::ClobberMemory();
    t.push_back(std::chrono::duration<double>(clock::now() - t0).count());
  }
  const auto ne = static_cast<double>(elements);
  state.counters["updates/s"] =
      benchmark::Counter(ne * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  if (t.empty())
    return;
  std::sort(t.begin(), t.end());
  state.counters["p50_updates/s"] = ne / t[t.size() / 2];
  state.counters["best_updates/s"] = ne / t.front();
}

// ---------------------------------------------------------------------------
// The fdem step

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
  const auto model = make_model(ne, angle);
  model->finite_strain = finite;
  const double rss1 = rss_bytes();
  solver::ExplicitSolver s(*model, threads);
  const double rss2 = rss_bytes();
  for (int i = 0; i < warmup_steps; ++i)
    s.step();
  timed_steps(state, ne, [&s] { s.step(); });
  const double err = s.energies().error();
  if (!std::isfinite(err) || err > 0.05)
  {
    const std::string msg = "energy audit error " + std::to_string(err) + " after " +
                            std::to_string(s.step_count()) + " steps";
    state.SkipWithError(msg.c_str());
  }
  const auto nd = static_cast<double>(ne);
  state.counters["B/elem"] = static_cast<double>(s.memory_bytes()) / nd;
  state.counters["RSS_B/elem"] = (rss2 - rss1) / nd;     // the solver's own data
  state.counters["RSS_all_B/elem"] = (rss2 - rss0) / nd; // model (mesh, groups) + solver
  state.counters["colours"] = s.elements().schedule().num_colours();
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
BENCHMARK(BM_elastic_step)->Apply(elastic_step_args)->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_elastic_step_finite)
    ->Apply(elastic_step_args)
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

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
  timed_steps(state, m.ne, [&m, threads] { minimal_step(m, threads); });
  if (!std::all_of(m.u.begin(), m.u.end(), [](double x) { return std::isfinite(x); }))
    state.SkipWithError("minimal loop diverged");
  const auto nd = static_cast<double>(m.ne);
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
// Diagnostics: the parts of the step, and prototypes of faster variants

/// A copy of fdem's element data (same layout and formulas as
/// Tri3PlaneStress::build) and of the solver's node state after warm-up.
struct FdemLike
{
  std::int32_t ne = 0;
  std::vector<std::int32_t> conn, sec;
  std::vector<double> geom; // 5 per element: dN0/dx, dN1/dx, dN0/dy, dN1/dy, V
  std::vector<double> qtab; // 6 per section
  std::array<double, 6> q0{};
  element::BlockSchedule schedule;
  std::vector<double> u, v, a, f, mass, minv;

  explicit FdemLike(const solver::ExplicitSolver& s, const model::Model& m)
  {
    const auto& els = s.elements();
    ne = els.size();
    conn.assign(els.connectivity().begin(), els.connectivity().end());
    sec.assign(els.section_of_cell().begin(), els.section_of_cell().end());
    schedule = els.schedule();
    for (const auto& sc : els.sections())
      qtab.insert(qtab.end(), {sc.Q[0], sc.Q[1], sc.Q[2], sc.Q[4], sc.Q[5], sc.Q[8]});
    std::copy_n(qtab.begin(), 6, q0.begin());
    const auto x = s.coordinates();
    geom.resize(5 * static_cast<std::size_t>(ne));
    for (std::int32_t e = 0; e < ne; ++e)
    {
      const std::int32_t n0 = conn[3 * e], n1 = conn[3 * e + 1], n2 = conn[3 * e + 2];
      const double x0 = x[2 * n0], y0 = x[2 * n0 + 1], x1 = x[2 * n1], y1 = x[2 * n1 + 1];
      const double x2 = x[2 * n2], y2 = x[2 * n2 + 1];
      const double two_a = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
      double* g = &geom[5 * static_cast<std::size_t>(e)];
      g[0] = (y1 - y2) / two_a;
      g[1] = (y2 - y0) / two_a;
      g[2] = (x2 - x1) / two_a;
      g[3] = (x0 - x2) / two_a;
      g[4] = 0.5 * two_a * els.sections()[sec[e]].thickness;
    }
    u.assign(s.displacement().begin(), s.displacement().end());
    v.assign(s.velocity().begin(), s.velocity().end());
    a.assign(s.acceleration().begin(), s.acceleration().end());
    mass.assign(s.nodal_mass().begin(), s.nodal_mass().end());
    minv.resize(mass.size());
    for (std::size_t i = 0; i < mass.size(); ++i)
      minv[i] = 1.0 / mass[i];
    for (const auto& c : m.constraints)
      minv[c.dof] = 0;
    f.assign(u.size(), 0.0);
  }
};

/// fdem's tri3_forces; `Uniform`: the stiffness of section 0 held in
/// registers instead of the per-element section lookup.
template <bool Energy, bool Uniform>
double proto_forces(std::int32_t e0, std::int32_t e1, const std::int32_t* __restrict conn,
                    const double* __restrict geom, const std::int32_t* __restrict sec,
                    const double* __restrict qtab, const std::array<double, 6>& qu,
                    const double* __restrict u, double* __restrict f)
{
  double energy = 0;
  const double u11 = qu[0], u12 = qu[1], u16 = qu[2], u22 = qu[3], u26 = qu[4], u66 = qu[5];
  for (std::int32_t e = e0; e < e1; ++e)
  {
    const std::int32_t n0 = conn[3 * e], n1 = conn[3 * e + 1], n2 = conn[3 * e + 2];
    const double* g = geom + 5 * static_cast<std::size_t>(e);
    const double b0 = g[0], b1 = g[1], b2 = -g[0] - g[1];
    const double c0 = g[2], c1 = g[3], c2 = -g[2] - g[3];
    const double vol = g[4];
    const double ux0 = u[2 * n0], uy0 = u[2 * n0 + 1];
    const double ux1 = u[2 * n1], uy1 = u[2 * n1 + 1];
    const double ux2 = u[2 * n2], uy2 = u[2 * n2 + 1];
    const double exx = b0 * ux0 + b1 * ux1 + b2 * ux2;
    const double eyy = c0 * uy0 + c1 * uy1 + c2 * uy2;
    const double gxy = c0 * ux0 + c1 * ux1 + c2 * ux2 + b0 * uy0 + b1 * uy1 + b2 * uy2;
    double q11 = u11, q12 = u12, q16 = u16, q22 = u22, q26 = u26, q66 = u66;
    if constexpr (!Uniform)
    {
      const double* q = qtab + 6 * sec[e];
      q11 = q[0], q12 = q[1], q16 = q[2], q22 = q[3], q26 = q[4], q66 = q[5];
    }
    const double sxx = q11 * exx + q12 * eyy + q16 * gxy;
    const double syy = q12 * exx + q22 * eyy + q26 * gxy;
    const double sxy = q16 * exx + q26 * eyy + q66 * gxy;
    if constexpr (Energy)
      energy += 0.5 * vol * (sxx * exx + syy * eyy + sxy * gxy);
    const double vx = vol * sxx, vy = vol * syy, vs = vol * sxy;
    f[2 * n0] += b0 * vx + c0 * vs;
    f[2 * n0 + 1] += c0 * vy + b0 * vs;
    f[2 * n1] += b1 * vx + c1 * vs;
    f[2 * n1 + 1] += c1 * vy + b1 * vs;
    f[2 * n2] += b2 * vx + c2 * vs;
    f[2 * n2 + 1] += c2 * vy + b2 * vs;
  }
  return energy;
}

/// The element loop in fdem's colour order (colour after colour, blocks of a
/// colour in parallel) or in natural (element) order.
template <bool Energy, bool Uniform> double proto_element_loop(FdemLike& d, bool colour_order)
{
  const auto& s = d.schedule;
  double energy = 0;
  if (!colour_order)
    return proto_forces<Energy, Uniform>(0, d.ne, d.conn.data(), d.geom.data(), d.sec.data(),
                                         d.qtab.data(), d.q0, d.u.data(), d.f.data());
  for (int c = 0; c < s.num_colours(); ++c)
    for (std::int32_t i = s.colour_offsets[c]; i < s.colour_offsets[c + 1]; ++i)
    {
      const std::int32_t e0 = s.blocks[i] * s.block_size, e1 = std::min(d.ne, e0 + s.block_size);
      energy += proto_forces<Energy, Uniform>(e0, e1, d.conn.data(), d.geom.data(), d.sec.data(),
                                              d.qtab.data(), d.q0, d.u.data(), d.f.data());
    }
  return energy;
}

struct Warmed
{
  std::unique_ptr<model::Model> model = make_model(big_mesh, 45);
  solver::ExplicitSolver solver{*model, 1};
  Warmed()
  {
    for (int i = 0; i < warmup_steps; ++i)
      solver.step();
  }
};

/// The element forces alone, one thread, 100k mesh. impl:
///  0 fdem add_internal_forces with energy (what step() calls)
///  1 fdem add_internal_forces without energy
///  2 prototype copy of fdem's kernel, colour order (checks the copy)
///  3 the same in natural element order
///  4 colour order, uniform stiffness in registers
///  5 natural order, uniform stiffness in registers
///  6 the minimal loop's kernel (7 doubles of geometry, natural order)
///  7 colour order, uniform stiffness, no energy (the recommended kernel)
///  8 natural order, uniform stiffness, no energy
void BM_kernel_forces(benchmark::State& state)
{
  const auto impl = state.range(0);
  const Warmed w;
  FdemLike d(w.solver, *w.model);
  const MinimalLoop m(*w.model, 1);
  std::vector<double> slot(1, 0.0);
  const auto& els = w.solver.elements();
  for (auto _ : state)
  {
    double e = 0;
    switch (impl)
    {
    case 0:
      els.add_internal_forces(d.u, d.f, true, slot);
      break;
    case 1:
      els.add_internal_forces(d.u, d.f, false, slot);
      break;
    case 2:
    case 3:
      e = proto_element_loop<true, false>(d, impl == 2);
      break;
    case 4:
    case 5:
      e = proto_element_loop<true, true>(d, impl == 4);
      break;
    case 7:
    case 8:
      e = proto_element_loop<false, true>(d, impl == 7);
      break;
    default:
      minimal_forces(0, m.ne, m.conn.data(), m.geom.data(), m.q, d.u.data(), d.f.data());
    }
    benchmark::DoNotOptimize(e);
    benchmark::ClobberMemory();
  }
  state.counters["updates/s"] =
      benchmark::Counter(static_cast<double>(d.ne) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_kernel_forces)->ArgName("impl")->DenseRange(0, 8)->Unit(benchmark::kMicrosecond);

/// The node update alone (100k mesh, one thread). impl:
///  0 a copy of fdem's undamped node loop
///  1 the same with the conditional store of a made a select (still not
///    vectorised: the kinetic-energy sum is an ordered reduction)
///  2 1 + the kinetic energy in four partial sums (GCC 12 does not
///    vectorise this either)
///  3 the minimal loop's node update
///  4 the prototype step's node loop: select for a, `omp simd` reduction of
///    the kinetic energy and of u.f (the strain energy)
void BM_kernel_nodes(benchmark::State& state)
{
  const auto impl = state.range(0);
  const Warmed w;
  FdemLike d(w.solver, *w.model);
  const auto nd = static_cast<std::int64_t>(d.u.size());
  double* __restrict u = d.u.data();
  double* __restrict v = d.v.data();
  double* __restrict a = d.a.data();
  double* __restrict f = d.f.data();
  const double* __restrict minv = d.minv.data();
  const double* __restrict mass = d.mass.data();
  const double dt = w.solver.next_dt(), dtbar = dt, wgt = 0.5;
  for (auto _ : state)
  {
    double kin = 0;
    if (impl == 0)
      for (std::int64_t i = 0; i < nd; ++i)
      {
        const double vo = v[i];
        const double acc = -f[i] * minv[i];
        const double vn = vo + dtbar * acc;
        if (minv[i] != 0)
          a[i] = acc;
        const double vm = vo + wgt * (vn - vo);
        kin += 0.5 * mass[i] * vm * vm;
        v[i] = vn;
        u[i] += dt * vn;
        f[i] = 0;
      }
    else if (impl == 1)
      for (std::int64_t i = 0; i < nd; ++i)
      {
        const double vo = v[i];
        const double acc = -f[i] * minv[i];
        const double vn = vo + dtbar * acc;
        a[i] = minv[i] != 0 ? acc : a[i];
        const double vm = vo + wgt * (vn - vo);
        kin += 0.5 * mass[i] * vm * vm;
        v[i] = vn;
        u[i] += dt * vn;
        f[i] = 0;
      }
    else if (impl == 2)
    {
      double k[4] = {0, 0, 0, 0};
      const std::int64_t n4 = nd - nd % 4;
      for (std::int64_t i = 0; i < n4; i += 4)
        for (int j = 0; j < 4; ++j)
        {
          const double vo = v[i + j];
          const double acc = -f[i + j] * minv[i + j];
          const double vn = vo + dtbar * acc;
          a[i + j] = minv[i + j] != 0 ? acc : a[i + j];
          const double vm = vo + wgt * (vn - vo);
          k[j] += 0.5 * mass[i + j] * vm * vm;
          v[i + j] = vn;
          u[i + j] += dt * vn;
          f[i + j] = 0;
        }
      kin = (k[0] + k[1]) + (k[2] + k[3]);
    }
    else if (impl == 4)
    {
      double su = 0;
#pragma omp simd reduction(+ : kin, su)
      for (std::int64_t i = 0; i < nd; ++i)
      {
        const double vo = v[i];
        const double acc = -f[i] * minv[i];
        const double vn = vo + dtbar * acc;
        a[i] = minv[i] != 0 ? acc : a[i];
        const double vm = vo + wgt * (vn - vo);
        kin += 0.5 * mass[i] * vm * vm;
        su += u[i] * f[i];
        v[i] = vn;
        u[i] += dt * vn;
        f[i] = 0;
      }
      kin += su;
    }
    else
      for (std::int64_t i = 0; i < nd; ++i)
      {
        v[i] -= dt * f[i] * minv[i];
        u[i] += dt * v[i];
        f[i] = 0;
      }
    benchmark::DoNotOptimize(kin);
    benchmark::ClobberMemory();
  }
  state.counters["updates/s"] =
      benchmark::Counter(static_cast<double>(d.ne) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_kernel_nodes)->ArgName("impl")->DenseRange(0, 4)->Unit(benchmark::kMicrosecond);

/// Threading without colours, bitwise equal to the serial loop in element
/// order for any number of threads T. The elements (in Morton order) are cut
/// into T contiguous chunks, one per thread. A node belongs to the first
/// chunk that touches it; a thread adds directly into f at the nodes of its
/// chunk and stores its contributions to earlier chunks' nodes ("deferred",
/// a few per interface element) in slots numbered in element order. After
/// one barrier the slots are added in slot order: every node then receives
/// its contributions in increasing element order, exactly as in the serial
/// loop, whatever T.
struct ChunkPlan
{
  int threads = 1;
  std::vector<std::int32_t> bounds;        // T + 1 element bounds
  std::vector<std::int32_t> iface_offsets; // T + 1, into iface
  std::vector<std::int32_t> iface;         // elements with a deferred node, in order
  std::vector<std::int32_t> iface_slot;    // 3 per interface element: slot or -1 (direct)
  std::vector<std::int32_t> slot_dof;      // x dof of each slot's node
  std::vector<double> deferred;            // 2 per slot

  ChunkPlan(const std::vector<std::int32_t>& conn, std::int32_t nn, int t_count) : threads(t_count)
  {
    const auto ne = static_cast<std::int32_t>(conn.size() / 3);
    for (int t = 0; t <= threads; ++t)
      bounds.push_back(static_cast<std::int32_t>(static_cast<std::int64_t>(ne) * t / threads));
    std::vector<std::int32_t> first(static_cast<std::size_t>(nn), -1);
    for (int t = 0; t < threads; ++t)
      for (std::int32_t e = bounds[t]; e < bounds[t + 1]; ++e)
        for (int k = 0; k < 3; ++k)
          if (first[conn[3 * e + k]] < 0)
            first[conn[3 * e + k]] = t;
    iface_offsets.push_back(0);
    for (int t = 0; t < threads; ++t)
    {
      for (std::int32_t e = bounds[t]; e < bounds[t + 1]; ++e)
      {
        std::array<std::int32_t, 3> sl{-1, -1, -1};
        bool any = false;
        for (int k = 0; k < 3; ++k)
          if (const std::int32_t n = conn[3 * e + k]; first[n] < t)
          {
            sl[k] = static_cast<std::int32_t>(slot_dof.size());
            slot_dof.push_back(2 * n);
            any = true;
          }
        if (any)
        {
          iface.push_back(e);
          iface_slot.insert(iface_slot.end(), sl.begin(), sl.end());
        }
      }
      iface_offsets.push_back(static_cast<std::int32_t>(iface.size()));
    }
    deferred.assign(2 * slot_dof.size(), 0.0);
  }
};

/// The six nodal forces of element e (one stiffness), fx0 fy0 fx1 fy1 fx2 fy2.
inline std::array<double, 6> tri3_contrib(std::int32_t e, const std::int32_t* __restrict conn,
                                          const double* __restrict geom,
                                          const std::array<double, 6>& q,
                                          const double* __restrict u)
{
  const std::int32_t n0 = conn[3 * e], n1 = conn[3 * e + 1], n2 = conn[3 * e + 2];
  const double* g = geom + 5 * static_cast<std::size_t>(e);
  const double b0 = g[0], b1 = g[1], b2 = -g[0] - g[1];
  const double c0 = g[2], c1 = g[3], c2 = -g[2] - g[3];
  const double vol = g[4];
  const double ux0 = u[2 * n0], uy0 = u[2 * n0 + 1];
  const double ux1 = u[2 * n1], uy1 = u[2 * n1 + 1];
  const double ux2 = u[2 * n2], uy2 = u[2 * n2 + 1];
  const double exx = b0 * ux0 + b1 * ux1 + b2 * ux2;
  const double eyy = c0 * uy0 + c1 * uy1 + c2 * uy2;
  const double gxy = c0 * ux0 + c1 * ux1 + c2 * ux2 + b0 * uy0 + b1 * uy1 + b2 * uy2;
  const double vx = vol * (q[0] * exx + q[1] * eyy + q[2] * gxy);
  const double vy = vol * (q[1] * exx + q[3] * eyy + q[4] * gxy);
  const double vs = vol * (q[2] * exx + q[4] * eyy + q[5] * gxy);
  return {b0 * vx + c0 * vs, c0 * vy + b0 * vs, b1 * vx + c1 * vs,
          c1 * vy + b1 * vs, b2 * vx + c2 * vs, c2 * vy + b2 * vs};
}

/// f += f_int of the elements [e0, e1) of chunk `t` of `plan`.
void chunk_forces(const ChunkPlan& plan, int t, const std::int32_t* __restrict conn,
                  const double* __restrict geom, const std::array<double, 6>& qa,
                  const double* __restrict u, double* __restrict f, double* __restrict deferred)
{
  const std::array<double, 6> q = qa;
  auto direct = [&](std::int32_t e0, std::int32_t e1)
  {
    for (std::int32_t e = e0; e < e1; ++e)
    {
      const auto c = tri3_contrib(e, conn, geom, q, u);
      for (int k = 0; k < 3; ++k)
      {
        const std::int32_t n = conn[3 * e + k];
        f[2 * n] += c[2 * k];
        f[2 * n + 1] += c[2 * k + 1];
      }
    }
  };
  std::int32_t e = plan.bounds[t];
  for (std::int32_t i = plan.iface_offsets[t]; i < plan.iface_offsets[t + 1]; ++i)
  {
    const std::int32_t ie = plan.iface[i];
    direct(e, ie);
    const auto c = tri3_contrib(ie, conn, geom, q, u);
    for (int k = 0; k < 3; ++k)
    {
      const std::int32_t n = conn[3 * ie + k], sl = plan.iface_slot[3 * i + k];
      if (sl < 0)
      {
        f[2 * n] += c[2 * k];
        f[2 * n + 1] += c[2 * k + 1];
      }
      else
      {
        deferred[2 * sl] = c[2 * k];
        deferred[2 * sl + 1] = c[2 * k + 1];
      }
    }
    e = ie + 1;
  }
  direct(e, plan.bounds[t + 1]);
}

/// A prototype of ExplicitSolver::step() with the recommended changes, same
/// data and the same serial loads/constraints part (for fixed dofs, which
/// is all the benchmark model has):
///  - the element kernel without the strain energy and with the stiffness
///    held in registers (one section);
///  - the strain energy 1/2 u.f_int summed in the node loop instead;
///  - the node loop vectorised: the store of a made a select and the
///    kinetic / strain sums an `omp simd` reduction; no barrier after it.
/// Element orders: fdem's colours, natural (one thread), or the chunks of
/// ChunkPlan (3 synchronisation points per step instead of colours + 3).
enum class Order
{
  colour = 0,
  natural = 1,
  chunks = 2
};

struct ProtoStep
{
  const model::Model& model;
  FdemLike d;
  ChunkPlan plan;
  double dt, dtbar, w = 0.5;
  std::vector<double> slots;
  std::vector<double> load_prev, react_prev;
  double work = 0, strain = 0, kinetic = 0;

  ProtoStep(const model::Model& m, const solver::ExplicitSolver& s, int threads)
      : model(m), d(s, m), plan(d.conn, s.num_nodes(), threads), dt(s.next_dt()),
        dtbar(s.next_dt()), slots(2 * static_cast<std::size_t>(threads), 0.0),
        load_prev(m.loads.size(), 0.0), react_prev(m.constraints.size(), 0.0)
  {
  }

  void step(int threads, Order order)
  {
    const auto nd = static_cast<std::int64_t>(d.u.size());
    const auto& sch = d.schedule;
    const double tn = 0;
    double load_energy = 0, k_correction = 0;
#pragma omp parallel num_threads(threads) if (threads > 1)
    {
      const int tid = omp_get_thread_num(), nt = omp_get_num_threads();
      if (order == Order::natural)
        proto_forces<false, true>(0, d.ne, d.conn.data(), d.geom.data(), d.sec.data(),
                                  d.qtab.data(), d.q0, d.u.data(), d.f.data());
      else if (order == Order::chunks)
      {
        if (nt == plan.threads)
          chunk_forces(plan, tid, d.conn.data(), d.geom.data(), d.q0, d.u.data(), d.f.data(),
                       plan.deferred.data());
#pragma omp barrier
      }
      else
        for (int c = 0; c < sch.num_colours(); ++c)
        {
#pragma omp for schedule(static)
          for (std::int32_t i = sch.colour_offsets[c]; i < sch.colour_offsets[c + 1]; ++i)
          {
            const std::int32_t e0 = sch.blocks[i] * sch.block_size;
            const std::int32_t e1 = std::min(d.ne, e0 + sch.block_size);
            proto_forces<false, true>(e0, e1, d.conn.data(), d.geom.data(), d.sec.data(),
                                      d.qtab.data(), d.q0, d.u.data(), d.f.data());
          }
        }
#pragma omp single
      {
        if (order == Order::chunks)
          for (std::size_t sl = 0; sl < plan.slot_dof.size(); ++sl)
          {
            d.f[plan.slot_dof[sl]] += plan.deferred[2 * sl];
            d.f[plan.slot_dof[sl] + 1] += plan.deferred[2 * sl + 1];
          }
        // As in ExplicitSolver::step(), plus the load term of the strain energy.
        for (std::size_t i = 0; i < model.loads.size(); ++i)
        {
          const auto& l = model.loads[i];
          const double F = l.value * model.functions[l.function](tn);
          d.f[l.dof] -= F;
          load_energy += d.u[l.dof] * F;
          work += 0.5 * dt * d.v[l.dof] * (load_prev[i] + F);
          load_prev[i] = F;
        }
        for (std::size_t i = 0; i < model.constraints.size(); ++i)
        {
          const auto& c = model.constraints[i];
          const double vo = d.v[c.dof];
          const double vn = 0, acc = (vn - vo) / dtbar, m = d.mass[c.dof];
          const double reaction = m * acc + d.f[c.dof];
          work += 0.5 * dt * vo * (react_prev[i] + reaction);
          react_prev[i] = reaction;
          const double vm = vo + w * (vn - vo);
          k_correction += 0.5 * m * (vm * vm - vn * vn);
          d.v[c.dof] = vn;
          d.a[c.dof] = acc;
        }
      }
      // Static split of the dofs in multiples of 8 (whole cache lines).
      const std::int64_t chunk = (nd / nt + 7) / 8 * 8;
      const std::int64_t i0 = std::min(nd, tid * chunk), i1 = std::min(nd, i0 + chunk);
      double* __restrict u = d.u.data();
      double* __restrict v = d.v.data();
      double* __restrict a = d.a.data();
      double* __restrict f = d.f.data();
      const double* __restrict minv = d.minv.data();
      const double* __restrict mass = d.mass.data();
      const double dtl = dt, dtbarl = dtbar, wl = w;
      double kin = 0, su = 0;
#pragma omp simd reduction(+ : kin, su)
      for (std::int64_t i = i0; i < i1; ++i)
      {
        const double vo = v[i];
        const double acc = -f[i] * minv[i];
        const double vn = vo + dtbarl * acc;
        a[i] = minv[i] != 0 ? acc : a[i];
        const double vm = vo + wl * (vn - vo);
        kin += 0.5 * mass[i] * vm * vm;
        su += u[i] * f[i];
        v[i] = vn;
        u[i] += dtl * vn;
        f[i] = 0;
      }
      slots[2 * tid] = kin;
      slots[2 * tid + 1] = su;
    }
    double kin = k_correction, su = load_energy;
    for (std::size_t t = 0; t < slots.size(); t += 2)
      kin += slots[t], su += slots[t + 1];
    kinetic = kin;
    strain = 0.5 * su;
  }
};

/// The prototype step. Args: OpenMP threads; order 0 = fdem's colour order,
/// 1 = natural element order (one thread), 2 = ChunkPlan. For the chunks
/// the counter `bitwise` is 1 if 20 steps on T threads reproduce the serial
/// loop (natural order) bit for bit.
void BM_proto_step(benchmark::State& state)
{
  const auto threads = static_cast<int>(state.range(0));
  const auto order = static_cast<Order>(state.range(1));
  const Warmed w;
  if (order == Order::chunks)
  {
    ProtoStep serial(*w.model, w.solver, 1), par(*w.model, w.solver, threads);
    for (int i = 0; i < 20; ++i)
    {
      serial.step(1, Order::natural);
      par.step(threads, Order::chunks);
    }
    state.counters["bitwise"] = serial.d.u == par.d.u && serial.d.v == par.d.v ? 1 : 0;
    state.counters["iface_elems"] = static_cast<double>(par.plan.iface.size());
    state.counters["slots"] = static_cast<double>(par.plan.slot_dof.size());
  }
  ProtoStep p(*w.model, w.solver, threads);
  timed_steps(state, p.d.ne, [&p, threads, order] { p.step(threads, order); });
  if (!std::isfinite(p.strain + p.kinetic))
    state.SkipWithError("prototype diverged");
}
BENCHMARK(BM_proto_step)
    ->ArgNames({"omp", "order"})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({1, 1})
    ->Args({2, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

/// The prototype step with other block sizes of the colouring (fdem's
/// default is 256). Args: block size, OpenMP threads.
void BM_proto_block_size(benchmark::State& state)
{
  const auto bs = static_cast<std::int32_t>(state.range(0));
  const auto threads = static_cast<int>(state.range(1));
  const Warmed w;
  ProtoStep p(*w.model, w.solver, threads);
  p.d.schedule = element::make_block_schedule(p.d.conn, 3, w.model->mesh.num_nodes(), bs);
  timed_steps(state, p.d.ne, [&p, threads] { p.step(threads, Order::colour); });
  state.counters["colours"] = p.d.schedule.num_colours();
}
BENCHMARK(BM_proto_block_size)
    ->ArgNames({"block", "omp"})
    ->ArgsProduct({{64, 256, 1024, 4096}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

/// The speed-up comparison made robust to other processes: the fdem step,
/// the minimal loop and the prototype step, on 1 and 2 threads, on the 100k
/// mesh (45 deg), run in turns of `turn` steps so that all of them see the
/// same background load; each step is timed and the medians compared.
/// Counters (element-updates/s of the median step): fdem1/2, min1/2, pcol1/2
/// (prototype, colour order), pnat1 (prototype, natural order) and pchk2
/// (prototype, ChunkPlan); the 2-thread speed-ups (_x; pchk_x = pchk2 /
/// pnat1) and their ratios to the minimal loop's (target >= 0.9).
void BM_interleaved(benchmark::State& state)
{
  constexpr int turn = 10;
  const auto model = make_model(big_mesh, 45);
  solver::ExplicitSolver f1(*model, 1), f2(*model, 2);
  MinimalLoop m1(*model, 1), m2(*model, 2);
  for (int i = 0; i < warmup_steps; ++i)
  {
    f1.step();
    f2.step();
    minimal_step(m1, 1);
    minimal_step(m2, 2);
  }
  ProtoStep pc1(*model, f1, 1), pc2(*model, f1, 2), pn1(*model, f1, 1), pk2(*model, f1, 2);
  std::array<std::vector<double>, 8> t;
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
    run(4, [&] { pc1.step(1, Order::colour); });
    run(5, [&] { pc2.step(2, Order::colour); });
    run(6, [&] { pn1.step(1, Order::natural); });
    run(7, [&] { pk2.step(2, Order::chunks); });
  }
  std::array<double, 8> r{};
  for (std::size_t i = 0; i < t.size(); ++i)
  {
    auto& v = t[i];
    std::sort(v.begin(), v.end());
    r[i] = v.empty() ? 0.0 : static_cast<double>(big_mesh) / v[v.size() / 2];
  }
  auto& c = state.counters;
  c["fdem1"] = r[0], c["fdem2"] = r[1], c["min1"] = r[2], c["min2"] = r[3];
  c["pcol1"] = r[4], c["pcol2"] = r[5], c["pnat1"] = r[6], c["pchk2"] = r[7];
  const double min_x = r[3] / r[2];
  c["min_x"] = min_x;
  c["fdem_x"] = r[1] / r[0], c["fdem_x/min_x"] = r[1] / r[0] / min_x;
  c["pcol_x"] = r[5] / r[4], c["pcol_x/min_x"] = r[5] / r[4] / min_x;
  c["pchk_x"] = r[7] / r[6], c["pchk_x/min_x"] = r[7] / r[6] / min_x;
}
BENCHMARK(BM_interleaved)->UseRealTime()->MinTime(2.0)->Unit(benchmark::kMillisecond);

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
    char buf[640];
    auto rate = [](const Entry* e, const char* counter)
    {
      if (!e)
        return std::numeric_limits<double>::quiet_NaN();
      const auto it = e->counters.find(counter);
      return it == e->counters.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
    };
    const Entry* m1 = find("BM_minimal_loop/omp:1");
    const Entry* m2 = find("BM_minimal_loop/omp:2");
    out << "\nTargets, 100,352 elements (medians of the repetitions if repeated). updates/s: "
           "mean over the timed steps;\np50: median step (robust to other processes)\n";
    struct Row
    {
      std::string name;
      const Entry* one;
      const Entry* two;
    };
    std::vector<Row> rows;
    for (const int angle : {0, 45})
      rows.push_back({"fdem step, angle " + std::to_string(angle),
                      find(step_key(big_mesh, angle, 1)), find(step_key(big_mesh, angle, 2))});
    rows.push_back({"prototype, colour order", find("BM_proto_step/omp:1/order:0"),
                    find("BM_proto_step/omp:2/order:0")});
    rows.push_back({"prototype, natural / chunks", find("BM_proto_step/omp:1/order:1"),
                    find("BM_proto_step/omp:2/order:2")});
    for (const char* counter : {"updates/s", "p50_updates/s"})
    {
      if (!m1 || !m2)
        break;
      const double min_speedup = rate(m2, counter) / rate(m1, counter);
      std::snprintf(buf, sizeof buf,
                    "  [%s] minimal loop: 1 thread %.1f M/s, 2 threads %.1f M/s, speed-up %.2f\n",
                    counter, rate(m1, counter) * 1e-6, rate(m2, counter) * 1e-6, min_speedup);
      out << buf;
      for (const auto& r : rows)
      {
        if (!r.one)
          continue;
        const double r1 = rate(r.one, counter), r2 = rate(r.two, counter);
        const double speedup = r2 / r1;
        std::snprintf(buf, sizeof buf,
                      "  [%s] %-30s: 1 thread %6.1f M/s = %.2f x 70 M/s (%3.0f %% of minimal); "
                      "2 threads %6.1f M/s, speed-up %.2f = %3.0f %% of minimal's (target 90 %%)\n",
                      counter, r.name.c_str(), r1 * 1e-6, r1 / 70e6, 100 * r1 / rate(m1, counter),
                      r2 * 1e-6, speedup, 100 * speedup / min_speedup);
        out << buf;
      }
    }
    if (const Entry* e = find("BM_interleaved/"))
    {
      std::snprintf(buf, sizeof buf,
                    "  [interleaved, p50] 1 thread: fdem %.1f, minimal %.1f, prototype colour "
                    "%.1f, natural %.1f M/s\n"
                    "  [interleaved, p50] 2-thread speed-ups: minimal %.2f; fdem %.2f = %.0f %%; "
                    "prototype colour %.2f = %.0f %%; prototype chunks %.2f = %.0f %% of "
                    "minimal's (target 90 %%)\n",
                    rate(e, "fdem1") * 1e-6, rate(e, "min1") * 1e-6, rate(e, "pcol1") * 1e-6,
                    rate(e, "pnat1") * 1e-6, rate(e, "min_x"), rate(e, "fdem_x"),
                    100 * rate(e, "fdem_x/min_x"), rate(e, "pcol_x"), 100 * rate(e, "pcol_x/min_x"),
                    rate(e, "pchk_x"), 100 * rate(e, "pchk_x/min_x"));
      out << buf;
    }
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

  std::map<std::string, Entry> results_;
};

} // namespace

// ---------------------------------------------------------------------------
// Contact detection and narrow phase (discrete bodies)

/// A checkerboard of unit squares (2 triangles each) with small gaps, the
/// squares alternating between body 0 and body 1, contact between the two:
/// 4 boundary nodes per square. Arg: boundary nodes (10k, 100k, 1M).
/// "rebuild": the broad phase and the narrow phase every step (the worst
/// case, nodes moved beyond the skin); otherwise the narrow phase alone on
/// a valid Verlet list. Counter: boundary nodes per second.
void BM_contact(benchmark::State& state)
{
  const std::int64_t nodes = state.range(0);
  const bool rebuild = state.range(1) != 0;
  const auto squares = static_cast<std::int32_t>(nodes / 4);
  const auto side = static_cast<std::int32_t>(std::ceil(std::sqrt(static_cast<double>(squares))));
  const double pitch = 1.05; // gap 0.05 between squares
  std::vector<double> x;
  std::vector<std::int32_t> cells, body;
  // The squares in Morton order, as fdem orders every mesh
  // (mesh::reorder_for_locality): a row-major order would make the rebuild's
  // counting sort scatter across the whole table at 1M nodes.
  std::vector<std::pair<std::uint64_t, std::int32_t>> order;
  for (std::int32_t k = 0; k < squares; ++k)
  {
    std::uint64_t code = 0;
    for (int b = 0; b < 16; ++b)
      code |= ((static_cast<std::uint64_t>(k % side) >> b) & 1U) << (2 * b) |
              ((static_cast<std::uint64_t>(k / side) >> b) & 1U) << (2 * b + 1);
    order.emplace_back(code, k);
  }
  std::sort(order.begin(), order.end());
  for (const auto& [code, k] : order)
  {
    const double x0 = (k % side) * pitch, y0 = (k / side) * pitch;
    const auto n0 = static_cast<std::int32_t>(x.size() / 2);
    x.insert(x.end(), {x0, y0, x0 + 1, y0, x0 + 1, y0 + 1, x0, y0 + 1});
    cells.insert(cells.end(), {n0, n0 + 1, n0 + 2, n0, n0 + 2, n0 + 3});
    const std::int32_t b = ((k % side) + (k / side)) % 2;
    body.insert(body.end(), {b, b});
  }
  const auto nn = static_cast<std::int32_t>(x.size() / 2);
  std::vector<std::int32_t> node_body(nn);
  for (std::size_t c = 0; c < body.size(); ++c)
    for (int j = 0; j < 3; ++j)
      node_body[cells[3 * c + j]] = body[c];
  const std::vector<double> thickness(body.size(), 1.0);
  const auto surface = mesh::extract_surface(2, cells, {}, {}, thickness, nn);
  const auto& boundary = surface.segments;
  contact::PenaltyContact contact;
  contact.build(surface, node_body, x, 2, {{1e5, 1e5, 0.3}}, {-1, 0, 0, -1});
  std::vector<double> u(x.size(), 0.0), f(x.size(), 0.0), shift(x.size(), 0.0);
  // Press the squares of body 1 slightly into their neighbours so that the
  // narrow phase has active pairs (0.06 > the 0.05 gap, along x).
  for (std::int32_t n = 0; n < nn; ++n)
    if (node_body[n] == 1)
      u[2 * n] = 0.06 * ((n / 4) % 2 == 0 ? 1 : -1);
  double diss = 0;
  contact.add_forces(x, u, f, diss);
  std::int64_t toggle = 0;
  for (auto _ : state)
  {
    if (rebuild)
    {
      // Move everything by more than half the skin and back: a rebuild each step.
      const double d = (++toggle % 2) ? 0.3 : 0.0;
      for (std::int32_t n = 0; n < nn; ++n)
        u[2 * n + 1] = d;
    }
    contact.add_forces(x, u, f, diss);
    benchmark::DoNotOptimize(f.data());
  }
  state.counters["boundary_nodes/s"] = benchmark::Counter(
      static_cast<double>(boundary.nodes.size()) * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
  state.counters["pairs"] = static_cast<double>(contact.stats().candidates);
  state.counters["active"] = static_cast<double>(contact.stats().active);
  state.counters["B/node"] =
      static_cast<double>(contact.memory_bytes()) / static_cast<double>(boundary.nodes.size());
}
BENCHMARK(BM_contact)
    ->ArgNames({"boundary_nodes", "rebuild"})
    ->Args({10000, 0})
    ->Args({100000, 0})
    ->Args({1000000, 0})
    ->Args({10000, 1})
    ->Args({100000, 1})
    ->Args({1000000, 1})
    ->Unit(benchmark::kMillisecond);

/// 3D: a checkerboard of unit cubes (one hexahedron each: 6 quadrilateral
/// faces, 12 contact triangles, 8 boundary nodes) with gaps of 0.05, the
/// cubes alternating between two bodies in contact, those of body 1 pressed
/// 0.06 into a neighbour along x. Arg: boundary nodes (10k, 100k, 1M);
/// "rebuild": broad phase and narrow phase every step (nodes moved beyond
/// the skin), else the narrow phase alone. Counter: boundary nodes per second.
void BM_contact_3d(benchmark::State& state)
{
  const std::int64_t nodes = state.range(0);
  const bool rebuild = state.range(1) != 0;
  const auto cubes = static_cast<std::int32_t>(nodes / 8);
  const auto side = static_cast<std::int32_t>(std::ceil(std::cbrt(static_cast<double>(cubes))));
  const double pitch = 1.05;
  std::vector<std::pair<std::uint64_t, std::int32_t>> order;
  for (std::int32_t k = 0; k < cubes; ++k)
  {
    const std::uint64_t i = k % side, j = (k / side) % side, l = k / (side * side);
    std::uint64_t code = 0;
    for (int b = 0; b < 11; ++b)
      code |= ((i >> b) & 1U) << (3 * b) | ((j >> b) & 1U) << (3 * b + 1) |
              ((l >> b) & 1U) << (3 * b + 2);
    order.emplace_back(code, k);
  }
  std::sort(order.begin(), order.end());
  std::vector<double> x;
  std::vector<std::int32_t> cells, body;
  for (const auto& [code, k] : order)
  {
    const std::int32_t i = k % side, j = (k / side) % side, l = k / (side * side);
    const double x0 = i * pitch, y0 = j * pitch, z0 = l * pitch;
    const auto n0 = static_cast<std::int32_t>(x.size() / 3);
    for (int c = 0; c < 8; ++c)
    {
      const int cx = (c == 1 || c == 2 || c == 5 || c == 6) ? 1 : 0;
      const int cy = (c == 2 || c == 3 || c == 6 || c == 7) ? 1 : 0;
      const int cz = c >= 4 ? 1 : 0;
      x.insert(x.end(), {x0 + cx, y0 + cy, z0 + cz});
      cells.push_back(n0 + c);
    }
    body.push_back((i + j + l) % 2);
  }
  const auto nn = static_cast<std::int32_t>(x.size() / 3);
  const auto nc = static_cast<std::int32_t>(body.size());
  std::vector<std::int32_t> offsets(nc + 1), node_body(nn);
  for (std::int32_t c = 0; c <= nc; ++c)
    offsets[c] = 8 * c;
  for (std::int32_t c = 0; c < nc; ++c)
    for (int j = 0; j < 8; ++j)
      node_body[cells[8 * c + j]] = body[c];
  const std::vector<mesh::CellType> types(nc, mesh::CellType::hexahedron8);
  const auto surface = mesh::extract_surface(3, cells, offsets, types, {}, nn);
  const auto& faces = surface.faces;
  contact::PenaltyContact contact;
  contact.build(surface, node_body, x, 2, {{1e5, 1e5, 0.3}}, {-1, 0, 0, -1});
  std::vector<double> u(x.size(), 0.0), f(x.size(), 0.0);
  for (std::int32_t n = 0; n < nn; ++n)
    if (node_body[n] == 1)
      u[3 * n] = 0.06 * ((n / 8) % 2 == 0 ? 1 : -1);
  double diss = 0;
  contact.add_forces(x, u, f, diss);
  std::int64_t toggle = 0;
  auto move = [&]
  {
    const double d = (++toggle % 2) ? 0.3 : 0.0;
    for (std::int32_t n = 0; n < nn; ++n)
      u[3 * n + 1] = d;
  };
  if (rebuild)
    for (int w = 0; w < 2; ++w) // warm: the rebuild's arrays at their full size
    {
      move();
      contact.add_forces(x, u, f, diss);
    }
  for (auto _ : state)
  {
    if (rebuild)
      move();
    contact.add_forces(x, u, f, diss);
    benchmark::DoNotOptimize(f.data());
  }
  state.counters["boundary_nodes/s"] = benchmark::Counter(
      static_cast<double>(faces.nodes.size()) * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
  state.counters["pairs"] = static_cast<double>(contact.stats().candidates);
  state.counters["active"] = static_cast<double>(contact.stats().active);
  state.counters["B/node"] =
      static_cast<double>(contact.memory_bytes()) / static_cast<double>(faces.nodes.size());
}
BENCHMARK(BM_contact_3d)
    ->ArgNames({"boundary_nodes", "rebuild"})
    ->Args({10000, 0})
    ->Args({100000, 0})
    ->Args({1000000, 0})
    ->Args({10000, 1})
    ->Args({100000, 1})
    ->Args({1000000, 1})
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------
// The whole step of a layered model with bonded plies

/// Eight [0/90] plies (1 mm, 4 cells through each), each its own discrete
/// body, non-matching meshes (cells 0.25 and 0.3 mm long alternately),
/// 99,744 triangles on 425 mm; seven bonded interfaces found at t = 0
/// (about 22k bonds, AS4/PEEK-like law, all intact) and, with "contact",
/// frictional contact between neighbouring plies. Cantilever with an
/// initial bending velocity, as BM_elastic_step.
std::unique_ptr<model::Model> make_layered_model(bool contact)
{
  constexpr int plies = 8, layers = 4;
  const double length = 425.0, ply = 1.0;
  auto m = std::make_unique<model::Model>();
  m->file = "fdem-bench";
  m->title = "layered cantilever";
  const auto mat = t300();
  m->bodies.clear();
  for (int p = 0; p < plies; ++p)
  {
    const int nx = p % 2 == 0 ? 1700 : 1417;
    auto ply_mesh = mesh::make_rectangle(length, ply, nx, layers);
    mesh::append(m->mesh, ply_mesh, 0.0, p * ply, "_" + std::to_string(p));
    m->bodies.push_back("ply" + std::to_string(p));
    m->body_of_cell.insert(m->body_of_cell.end(), static_cast<std::size_t>(ply_mesh.num_cells()),
                           p);
    m->section_of_cell.insert(m->section_of_cell.end(),
                              static_cast<std::size_t>(ply_mesh.num_cells()), p % 2);
  }
  // Reordering permutes cells: carry body and section through the cell groups.
  mesh::reorder_for_locality(m->mesh);
  for (int p = 0; p < plies; ++p)
    for (auto c : m->mesh.find_group("domain_" + std::to_string(p))->cells)
    {
      m->body_of_cell[static_cast<std::size_t>(c)] = p;
      m->section_of_cell[static_cast<std::size_t>(c)] = p % 2;
    }
  for (const double angle : {0.0, 90.0})
  {
    element::Section sec;
    sec.name = angle == 0 ? "0" : "90";
    sec.Q = material::rotate(material::plane_stress_stiffness(mat), angle);
    sec.rho = mat.rho;
    sec.thickness = 1.0;
    m->sections.push_back(sec);
  }
  m->functions = {model::TimeFunction{}};
  for (int p = 0; p + 1 < plies; ++p)
  {
    contact::InterfaceSpec sp;
    sp.body_a = p;
    sp.body_b = p + 1;
    sp.tolerance = 1e-6;
    sp.law = {1e5, 80.0, 100.0, 0.969, 1.719, 2.284, contact::MixedMode::benzeggagh_kenane};
    sp.name = "interface" + std::to_string(p);
    m->interfaces.push_back(sp);
    if (contact)
      m->contacts.push_back({p, p + 1, {1e5, 1e5, 0.3}});
  }
  for (int p = 0; p < plies; ++p)
    clamp(*m, "left_" + std::to_string(p));
  const std::int32_t nn = m->mesh.num_nodes();
  const double height = plies * ply;
  m->initial_velocity.resize(2 * static_cast<std::size_t>(nn));
  for (std::int32_t n = 0; n < nn; ++n)
  {
    const double xr = m->mesh.x[2 * n] / length, yr = m->mesh.x[2 * n + 1] / height;
    m->initial_velocity[2 * n] = 10.0 * (yr - 0.5) * std::cos(0.5 * std::numbers::pi * xr);
    m->initial_velocity[2 * n + 1] = -100.0 * std::sin(0.5 * std::numbers::pi * xr);
  }
  m->time.end = 1.0;
  return m;
}

/// Args: finite kinematics (0/1), contact (0/1), OpenMP threads. Counter
/// "updates/s": (elements + bonds) per second, as the issue counts them.
void BM_bonded_step(benchmark::State& state)
{
  const bool finite = state.range(0) != 0, contact = state.range(1) != 0;
  const auto threads = static_cast<int>(state.range(2));
  const auto model = make_layered_model(contact);
  model->finite_strain = finite;
  solver::ExplicitSolver s(*model, threads);
  for (int i = 0; i < warmup_steps; ++i)
    s.step();
  const auto bonds = s.bonds().stats().bonds;
  const std::int64_t ne = s.elements().size();
  timed_steps(state, ne + bonds, [&s] { s.step(); });
  const double err = s.energies().error();
  if (!std::isfinite(err) || err > 0.05 || s.bonds().stats().failed > 0)
  {
    const std::string msg = "energy audit error " + std::to_string(err) + ", failed bonds " +
                            std::to_string(s.bonds().stats().failed);
    state.SkipWithError(msg.c_str());
  }
  state.counters["elements"] = static_cast<double>(ne);
  state.counters["bonds"] = static_cast<double>(bonds);
  state.counters["B/elem"] = static_cast<double>(s.memory_bytes()) / static_cast<double>(ne);
}
BENCHMARK(BM_bonded_step)
    ->ArgNames({"finite", "contact", "omp"})
    ->Args({0, 0, 1})
    ->Args({1, 0, 1})
    ->Args({1, 1, 1})
    ->Args({1, 1, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// ---------------------------------------------------------------------------
// The whole step of a ply with the Hoffman failure model

/// The 100k cantilever of BM_elastic_step (0 deg T300 ply, small strain)
/// with the Hoffman failure model on every element (fracture energies 40
/// and 2 N/mm). Arg "plastic_permille": that many elements per thousand,
/// in a patch at the clamped corner, get strengths so low (Yt = Yc = 0.05,
/// S12 = 0.1, Xt = Xc = 1 MPa, Gf 1e3 N/mm: they soften slowly) that they
/// are plastic in every timed step; the others stay elastic but pay the
/// trial check. Counter updates/s as BM_elastic_step; "plastic" = the
/// elements with kappa > 0 at the end.
void BM_ply_failure_step(benchmark::State& state)
{
  const double permille = static_cast<double>(state.range(0));
  auto model = make_model(big_mesh, 0);
  const auto mat = t300();
  auto failure = [&](double scale, double Gf_f, double Gf_m)
  {
    element::SectionFailure f;
    f.enabled = true;
    f.strengths.Xt = 1730 * scale, f.strengths.Xc = 1380 * scale;
    f.strengths.Yt = 66.5 * scale, f.strengths.Yc = 26.8 * scale, f.strengths.S12 = 133.7 * scale;
    f.Qm = material::plane_stress_stiffness(mat);
    f.E1 = mat.E1, f.E2 = mat.E2, f.G12 = mat.G12;
    f.Gf_fibre = Gf_f, f.Gf_matrix = Gf_m;
    return f;
  };
  model->sections[0].failure = failure(1.0, 40, 2);
  if (permille > 0)
  {
    auto weak = model->sections[0];
    weak.name = "weak";
    weak.failure = failure(7.5e-4, 1e3, 1e3);
    model->sections.push_back(weak);
    // The patch: the cells nearest the clamped corner (0, 0).
    const auto nc = static_cast<std::size_t>(model->mesh.num_cells());
    std::vector<std::pair<double, std::int32_t>> d(nc);
    for (std::size_t c = 0; c < nc; ++c)
    {
      double xc = 0, yc = 0;
      for (int k = 0; k < 3; ++k)
      {
        xc += model->mesh.x[2 * model->mesh.cells[3 * c + k]] / 3;
        yc += model->mesh.x[2 * model->mesh.cells[3 * c + k] + 1] / 3;
      }
      d[c] = {xc * xc + yc * yc, static_cast<std::int32_t>(c)};
    }
    const auto n_weak = static_cast<std::size_t>(permille * 1e-3 * static_cast<double>(nc));
    std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(n_weak), d.end());
    for (std::size_t i = 0; i < n_weak; ++i)
      model->section_of_cell[static_cast<std::size_t>(d[i].second)] = 1;
  }
  solver::ExplicitSolver s(*model, 1);
  for (int i = 0; i < warmup_steps; ++i)
    s.step();
  timed_steps(state, big_mesh, [&s] { s.step(); });
  long plastic = 0, failed = 0;
  for (std::int32_t e = 0; e < s.elements().size(); ++e)
  {
    plastic += s.elements().failure_state().kappa[e] > 0;
    failed += s.elements().failure_state().failed[e];
  }
  if (!s.material_failure().empty())
    state.SkipWithError(s.material_failure().c_str());
  state.counters["plastic"] = static_cast<double>(plastic);
  state.counters["failed"] = static_cast<double>(failed);
  state.counters["B/elem"] = static_cast<double>(s.memory_bytes()) / big_mesh;
}
BENCHMARK(BM_ply_failure_step)
    ->ArgName("plastic_permille")
    ->Arg(0)
    ->Arg(10)
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// ---------------------------------------------------------------------------
// Crack formation (Figure 4): the cost of a topology change, and the steps
// after many of them

/// The 100k-element cantilever as a T300 ply with the failure model
/// (cracks by splitting) and self-contact, finite kinematics.
std::unique_ptr<model::Model> make_crack_model()
{
  auto model = make_model(big_mesh, 0);
  model->finite_strain = true;
  const auto mat = t300();
  auto& f = model->sections[0].failure;
  f.enabled = true;
  f.strengths.Xt = 1730, f.strengths.Xc = 1380, f.strengths.Yt = 66.5, f.strengths.Yc = 26.8;
  f.strengths.S12 = 133.7;
  f.Qm = material::plane_stress_stiffness(mat);
  f.E1 = mat.E1, f.E2 = mat.E2, f.G12 = mat.G12;
  f.Gf_fibre = 40, f.Gf_matrix = 2;
  f.crack = mesh::CrackMethod::split;
  model->contacts.push_back({0, 0, contact::ContactLaw{1e5, 1e5, 0.3}});
  return model;
}

/// The cells met by a vertical line x = x0 from the bottom edge up to
/// height h (one request each, crack direction along y).
std::vector<mesh::CrackRequest> crack_line(const solver::ExplicitSolver& s, double x0, double h)
{
  std::vector<mesh::CrackRequest> r;
  const auto x = s.coordinates();
  const auto cells = s.cells();
  for (std::size_t c = 0; c < cells.size() / 3; ++c)
  {
    double lo = 1e300, hi = -1e300, yc = 0;
    for (int k = 0; k < 3; ++k)
    {
      const std::int32_t n = cells[3 * c + k];
      lo = std::min(lo, x[2 * n]), hi = std::max(hi, x[2 * n]);
      yc += x[2 * n + 1] / 3;
    }
    if (lo < x0 && hi > x0 && yc < h)
      r.push_back({static_cast<std::int32_t>(c), 0.0, 1.0});
  }
  return r;
}

/// One batch of cracks through Arg cells along a vertical line from the
/// free bottom edge (the mesh, masses, schedule, contact and stable step
/// rebuilt once per batch, as after the elements that fail in one step).
/// Time per batch; counters: cracks/s, new nodes and cells per batch.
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
    const auto req = crack_line(*s, 50.0 + 0.3 * h, (cells_per_batch / 2 - 0.01) * h);
    state.ResumeTiming();
    s->form_cracks(req);
    state.PauseTiming();
    cracks += s->crack_stats().cracks;
    ++batches;
    s.reset();
    state.ResumeTiming();
  }
  state.counters["cracks/batch"] = static_cast<double>(cracks) / static_cast<double>(batches);
  state.counters["cracks/s"] =
      benchmark::Counter(static_cast<double>(cracks), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_crack_batch)->Arg(2)->Arg(200)->UseRealTime()->Unit(benchmark::kMillisecond);

/// The step after 10,000 cracks through elements (100 cracks of 100
/// elements from the bottom edge, one batch each), against the same mesh
/// built from the start (mode 1: the cracked solver's cells and nodes as a
/// new model, renumbered for locality like any model read from a file).
/// Counters as BM_elastic_step; "cells" after the cracks.
void BM_step_after_cracks(benchmark::State& state)
{
  const bool rebuilt = state.range(0) != 0;
  const auto model = make_crack_model();
  auto s = std::make_unique<solver::ExplicitSolver>(*model, 1);
  s->step();
  const double h = 100.0 / 224;
  for (int k = 0; k < 100; ++k)
    s->form_cracks(crack_line(*s, 1.0 + 0.98 * k + 0.3 * h, 49.99 * h));
  const long cracks = s->crack_stats().cracks;
  std::unique_ptr<model::Model> fresh;
  if (rebuilt)
  {
    fresh = make_crack_model();
    auto& m = *fresh;
    m.mesh.x.assign(s->coordinates().begin(), s->coordinates().end());
    m.mesh.cells.assign(s->cells().begin(), s->cells().end());
    m.mesh.groups.clear();
    // Renumbered for locality as a mesh read from a file is; then the same
    // clamp (by position) and the same initial velocity field.
    mesh::reorder_for_locality(m.mesh);
    m.section_of_cell.assign(static_cast<std::size_t>(m.mesh.num_cells()), 0);
    m.constraints.clear();
    m.loads.clear();
    m.initial_velocity.assign(m.mesh.x.size(), 0.0);
    for (std::int32_t n = 0; n < m.mesh.num_nodes(); ++n)
    {
      const double xr = m.mesh.x[2 * n] / 100.0, yr = m.mesh.x[2 * n + 1] / 100.0;
      m.initial_velocity[2 * n] = 100.0 * (yr - 0.5) * std::cos(0.5 * std::numbers::pi * xr);
      m.initial_velocity[2 * n + 1] = -1000.0 * std::sin(0.5 * std::numbers::pi * xr);
      if (m.mesh.x[2 * n] < 1e-9)
        for (int d = 0; d < 2; ++d)
          m.constraints.push_back({2 * n + d, model::ConstraintKind::fixed, 0.0, 0, "left"});
    }
    s = std::make_unique<solver::ExplicitSolver>(m, 1);
  }
  for (int i = 0; i < warmup_steps; ++i)
    s->step();
  timed_steps(state, static_cast<std::int64_t>(s->cells().size() / 3), [&s] { s->step(); });
  state.counters["cracks"] = static_cast<double>(cracks);
  state.counters["cells"] = static_cast<double>(s->cells().size() / 3);
  state.counters["B/elem"] =
      static_cast<double>(s->memory_bytes()) / static_cast<double>(s->cells().size() / 3);
}
BENCHMARK(BM_step_after_cracks)
    ->ArgName("rebuilt")
    ->Arg(0)
    ->Arg(1)
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// ---------------------------------------------------------------------------
// 3D: a plate of solid elements

/// A 100 x 100 x 2 mm T300 plate of 160 x 160 x 2 hexahedra: as 102,400
/// wedges (two plies of one layer, the ply mesh of the paper), 51,200
/// hexahedra or 307,200 tetrahedra. Clamped on x = 0, set moving with a
/// bending velocity field.
std::unique_ptr<model::Model> make_plate_3d(mesh::CellType type, double angle_deg, bool finite)
{
  auto m = std::make_unique<model::Model>();
  m->file = "fdem-bench";
  m->finite_strain = finite;
  m->mesh = mesh::make_box(100.0, 100.0, 2.0, 160, 160, 2, type);
  mesh::reorder_for_locality(m->mesh);
  const auto mat = t300();
  element::Section sec;
  sec.name = "T300";
  sec.C = material::rotate_about_z(material::stiffness_3d(mat), angle_deg);
  sec.rho = mat.rho;
  sec.thickness = 1.0;
  m->sections = {sec};
  m->section_of_cell.assign(static_cast<std::size_t>(m->mesh.num_cells()), 0);
  m->functions = {model::TimeFunction{}};
  const std::int32_t nn = m->mesh.num_nodes();
  m->initial_velocity.resize(3 * static_cast<std::size_t>(nn));
  for (std::int32_t n = 0; n < nn; ++n)
  {
    const double xr = m->mesh.x[3 * n] / 100.0;
    m->initial_velocity[3 * n + 2] = -1000.0 * std::sin(0.5 * std::numbers::pi * xr);
    if (m->mesh.x[3 * n] < 1e-9)
      for (int d = 0; d < 3; ++d)
        m->constraints.push_back({3 * n + d, model::ConstraintKind::fixed, 0.0, 0, "left"});
  }
  m->time.end = 1.0;
  return m;
}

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
  const double err = s.energies().error();
  if (!std::isfinite(err) || err > 0.05)
    state.SkipWithError(("energy audit error " + std::to_string(err)).c_str());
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
void BM_solid_forces(benchmark::State& state)
{
  const auto type = static_cast<mesh::CellType>(state.range(0));
  const bool finite = state.range(1) != 0, affine = state.range(2) != 0;
  const auto model = make_plate_3d(type, 30.0, finite);
  const auto& m = model->mesh;
  element::Solid3D el;
  el.build(m.x, m.cells, m.offsets(), m.types(), model->section_of_cell, model->sections, "bench",
           finite, element::Solid3D::default_block_size, affine);
  std::vector<double> u(m.x.size()), f(m.x.size(), 0.0);
  for (std::size_t i = 0; i < u.size(); ++i)
    u[i] = 1e-4 * std::sin(0.37 * static_cast<double>(i));
  double e = 0;
  timed_steps(state, el.size(),
              [&]
              {
                std::fill(f.begin(), f.end(), 0.0);
                el.add_internal_forces(u, f, true, std::span<double>(&e, 1), {});
              });
  state.counters["geom_B/elem"] =
      static_cast<double>(el.memory_bytes()) / static_cast<double>(el.size());
}
BENCHMARK(BM_solid_forces)
    ->ArgNames({"type", "finite", "affine"})
    ->Args({2, 0, 1})
    ->Args({2, 0, 0})
    ->Args({2, 1, 1})
    ->Args({2, 1, 0})
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_solid_step)
    ->ArgNames({"type", "finite", "omp"})
    ->Args({2, 0, 1})
    ->Args({2, 1, 1})
    ->Args({2, 0, 2})
    ->Args({2, 1, 2})
    ->Args({3, 0, 1})
    ->Args({1, 0, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// ---------------------------------------------------------------------------
// The plastic return on its own (Hoffman, plane stress, softening)

/// 4096 material points of a T300 ply, each 0.1% to 2% beyond its softened
/// surface (an explicit step moves a point far less), matrix or fibre law
/// by the mode of the state (Gf 2 and 40 N/mm, l_c 0.5 mm); each iteration
/// returns all of them from the same start. Arg 1: points inside the
/// surface instead (the elastic check alone). Counter: returns per second.
void BM_hoffman_return(benchmark::State& state)
{
  const bool elastic = state.range(0) != 0;
  auto mat = t300();
  material::Strengths st;
  st.Xt = 1730, st.Xc = 1380, st.Yt = 66.5, st.Yc = 26.8, st.S12 = 133.7;
  const auto h = material::hoffman_plane_stress(st);
  const auto Q = material::plane_stress_stiffness(mat);
  const auto matrix = material::softening_for(st.Yt, 2.0, 0.5);
  const auto fibre = material::softening_for(st.Xt, 40.0, 0.5);
  constexpr int n = 4096;
  std::vector<std::array<double, 3>> eps(n);
  std::vector<material::PlasticState> start(n), work(n);
  std::vector<const material::Softening*> law(n);
  std::uint32_t seed = 11;
  auto rnd = [&seed]
  {
    seed = seed * 1664525u + 1013904223u;
    return static_cast<double>(seed >> 8) / static_cast<double>(1u << 24);
  };
  for (int k = 0; k < n; ++k)
  {
    const double d[3] = {0.01 * (rnd() - 0.5), 0.01 * (rnd() - 0.5), 0.02 * (rnd() - 0.5)};
    double sd[3];
    for (int i = 0; i < 3; ++i)
      sd[i] = Q[3 * i] * d[0] + Q[3 * i + 1] * d[1] + Q[3 * i + 2] * d[2];
    law[k] = material::failure_mode(h, sd) == material::FailureMode::fibre ? &fibre : &matrix;
    start[k].kappa = 0.5 * law[k]->kappa_u * rnd();
    const double sb = 1 - start[k].kappa / law[k]->kappa_u;
    double lo = 0, hi = 100;
    for (int it = 0; it < 100; ++it)
    {
      const double mid = 0.5 * (lo + hi);
      const double sg[3] = {mid * sd[0], mid * sd[1], mid * sd[2]};
      (material::hoffman_phi(h, sg, sb) > 0 ? hi : lo) = mid;
    }
    const double over = elastic ? 0.98 : 1.001 + 0.02 * rnd();
    eps[k] = {over * hi * d[0], over * hi * d[1], over * hi * d[2]};
  }
  long failures = 0, iterations = 0, returns = 0;
  for (auto _ : state)
  {
    work = start;
    for (int k = 0; k < n; ++k)
    {
      double sig[3];
      const auto r = material::hoffman_return(h, Q, *law[k], eps[k].data(), work[k], sig);
      failures += !r.converged || r.failed;
      iterations += r.iterations;
      benchmark::DoNotOptimize(sig);
    }
    returns += n;
  }
  if (failures > 0)
    state.SkipWithError("a return failed");
  state.counters["returns/s"] =
      benchmark::Counter(static_cast<double>(returns), benchmark::Counter::kIsRate);
  state.counters["newton_its"] = static_cast<double>(iterations) / static_cast<double>(returns);
}
BENCHMARK(BM_hoffman_return)->ArgName("elastic")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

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
