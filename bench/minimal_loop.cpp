/// The yardstick (see minimal_loop.h): a minimal hand-written elastic
/// triangle loop, the reference the library's step is measured against. It
/// is kept on purpose; it is not a prototype of library code.

#include "minimal_loop.h"

#include "common.h"

#include <benchmark/benchmark.h>
#include <omp.h>

namespace fdem::bench
{

MinimalLoop::MinimalLoop(const model::Model& m, int threads)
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
  Elements els(m);
  els.build();
  dt = 0.9 * els.stable_dt();
}

std::size_t MinimalLoop::memory_bytes() const
{
  return conn.size() * 4 + (geom.size() + 3 * u.size()) * 8 + fbuf.size() * u.size() * 8;
}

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

namespace
{

/// Args: OpenMP threads (1 or 2), on the 100k cantilever, full (45 deg)
/// stiffness. Counters as BM_elastic_step.
void BM_minimal_loop(benchmark::State& state)
{
  const auto threads = static_cast<int>(state.range(0));
  const auto model = make_cantilever(big_mesh, 45);
  MinimalLoop m(*model, threads);
  for (int i = 0; i < warmup_steps; ++i)
    minimal_step(m, threads);
  timed_steps(state, m.ne, [&m, threads] { minimal_step(m, threads); });
  if (!std::all_of(m.u.begin(), m.u.end(), [](double x) { return std::isfinite(x); }))
    state.SkipWithError("minimal loop diverged");
  state.counters["B/elem"] = static_cast<double>(m.memory_bytes()) / static_cast<double>(m.ne);
}
BENCHMARK(BM_minimal_loop)->ArgName("omp")->DenseRange(1, 2)->UseRealTime()->Unit(us);

} // namespace

} // namespace fdem::bench
