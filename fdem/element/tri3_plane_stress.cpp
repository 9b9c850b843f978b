#include "element/tri3_plane_stress.h"

#include "core/error.h"
#include "element/failure_band.h"
#include "element/law_registry.h"
#include "element/law_set.h"
#include "element/tri3_kernel.h"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace fdem::element
{

void Tri3PlaneStress::build(std::span<const double> x, std::span<const std::int32_t> conn,
                            std::span<const std::int32_t> section_of_cell,
                            std::span<const Section> sections, const std::string& source,
                            bool finite, std::int32_t block_size)
{
  finite_ = finite;
  const auto ne = static_cast<std::int32_t>(conn.size() / 3);
  num_nodes_ = static_cast<std::int32_t>(x.size() / 2);
  sections_.assign(sections.begin(), sections.end());
  qtab_.clear();
  for (const auto& s : sections_)
  {
    const auto& q = s.Q;
    qtab_.insert(qtab_.end(), {q[0], q[1], q[2], q[4], q[5], q[8]});
  }
  conn_.assign(conn.begin(), conn.end());
  section_.assign(section_of_cell.begin(), section_of_cell.end());
  geom_.resize(5 * static_cast<std::size_t>(ne));
  for (std::int32_t e = 0; e < ne; ++e)
  {
    const std::int32_t n0 = conn_[3 * e], n1 = conn_[3 * e + 1], n2 = conn_[3 * e + 2];
    const double x0 = x[2 * n0], y0 = x[2 * n0 + 1];
    const double x1 = x[2 * n1], y1 = x[2 * n1 + 1];
    const double x2 = x[2 * n2], y2 = x[2 * n2 + 1];
    const double two_a = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    const double scale = std::max({std::abs(x1 - x0), std::abs(x2 - x0), std::abs(y1 - y0),
                                   std::abs(y2 - y0), std::numeric_limits<double>::min()});
    if (!(two_a > 1e-12 * scale * scale))
      throw InputError(fmt::format(
          "{}: element {} (nodes {} {} {}, centroid ({:.6g}, {:.6g})) is inverted or degenerate: "
          "signed area {:.6g}",
          source, e, n0, n1, n2, (x0 + x1 + x2) / 3, (y0 + y1 + y2) / 3, 0.5 * two_a));
    const double s = section_[e];
    if (s < 0 || s >= static_cast<double>(sections_.size()))
      throw InputError(fmt::format("{}: element {} has no section", source, e));
    double* g = &geom_[5 * static_cast<std::size_t>(e)];
    g[0] = (y1 - y2) / two_a; // dN0/dx
    g[1] = (y2 - y0) / two_a; // dN1/dx
    g[2] = (x2 - x1) / two_a; // dN0/dy
    g[3] = (x0 - x2) / two_a; // dN1/dy
    g[4] = 0.5 * two_a * sections_[section_[e]].thickness;
  }
  uniform_ = std::all_of(section_.begin(), section_.end(), [](std::int32_t v) { return v == 0; });
  schedule_ = make_block_schedule(conn_, 3, num_nodes_, block_size);
  build_failure(x, source);
}

void Tri3PlaneStress::build_failure(std::span<const double> x, const std::string& source)
{
  axes_.assign(sections_.size(), {});
  law_.reset();
  const LawEntry* law = law_of_sections(sections_, source);
  has_failure_ = law != nullptr;
  for (std::size_t k = 0; k < sections_.size(); ++k)
  {
    const auto& sf = sections_[k].failure;
    if (!sf.enabled)
      continue;
    auto& d = axes_[k];
    d.enabled = true;
    d.Qm = sf.Qm;
    ply_direction(sf, d.c, d.s);
  }
  const auto ne = static_cast<std::size_t>(size());
  lc_.clear();
  if (!has_failure_)
    return;
  law_ = law->plane_stress(sections_, axes_);
  lc_.resize(2 * ne);
  for (std::size_t e = 0; e < ne; ++e)
  {
    const auto& sec = sections_[section_[e]];
    const double sqrt_area = std::sqrt(geom_[5 * e + 4] / sec.thickness); // eq (20)
    lc_[2 * e] = lc_[2 * e + 1] = sqrt_area;
    if (!sec.failure.enabled)
      continue;
    const std::span<const std::int32_t> nodes(&conn_[3 * e], 3);
    band_widths(sec.failure, x, 2, nodes, sqrt_area, &lc_[2 * e]);
    // The local softening law must not snap back in this element.
    check_band(sec, static_cast<std::int32_t>(e), &lc_[2 * e], x, 2, nodes, source, "sqrt(A)");
  }
}

const char* Tri3PlaneStress::law_name() const
{
  return law_ ? law_->name() : nullptr;
}

MaterialState Tri3PlaneStress::initial_state() const
{
  if (!has_failure_)
    return {};
  const auto ne = static_cast<std::size_t>(size());
  MaterialState st = fresh_material_state(ne, 3, law_->history());
  st.crack_slot.assign(ne, -1);
  return st;
}

void Tri3PlaneStress::inherit_failure_state(MaterialState& st, const MaterialState& old,
                                            std::span<const std::int32_t> parent) const
{
  if (!has_failure_)
    return;
  const int nh = st.nhistory;
  std::vector<std::int64_t> points;
  std::vector<std::int32_t> secs;
  std::vector<double> lcs;
  for (std::size_t e = 0; e < parent.size() && e < st.points(); ++e)
  {
    const std::int32_t p = parent[e];
    if (p < 0 || static_cast<std::size_t>(p) >= old.points())
      continue;
    for (int k = 0; k < 3; ++k)
      st.strain[3 * e + k] = old.strain[3 * p + k];
    std::copy_n(old.history_of(p), nh, st.history_of(e));
    st.mode[e] = old.mode[p];
    st.failed[e] = old.failed[p];
    if (!old.crack_slot.empty() && old.crack_slot[p] >= 0)
    {
      // The same deformation as the parent: the same opening configuration.
      st.crack_slot[e] = static_cast<std::int32_t>(st.crack_g.size() / 4);
      const double* g = &old.crack_g[4 * static_cast<std::size_t>(old.crack_slot[p])];
      st.crack_g.insert(st.crack_g.end(), g, g + 4);
    }
    // The law's history depends on the band width of the element itself.
    if (old.mode[p] != 0)
    {
      points.push_back(static_cast<std::int64_t>(e));
      secs.push_back(section_[e]);
      lcs.insert(lcs.end(), {lc_[2 * e], lc_[2 * e + 1]});
    }
  }
  law_->rebanded(st, points, secs, lcs);
}

void Tri3PlaneStress::cell_failure(const MaterialState& st, std::span<double> softening,
                                   std::span<double> failed, std::span<double> mode) const
{
  clear_cell_failure(softening, failed, mode);
  if (!has_failure_)
    return;
  law_->softening(st, section_, softening);
  for (std::size_t c = 0; c < st.points(); ++c)
  {
    if (st.failed[c])
      softening[c] = 1.0;
    failed[c] = st.failed[c];
    mode[c] = st.mode[c];
  }
}

namespace
{
using tri3::Kinematics;
using tri3::kinematics;
using tri3::scatter_forces;

/// Internal forces of the elements [e0, e1): gather, compute, scatter.
/// With `Uniform`, every element has section 0 and its stiffness stays in
/// registers instead of being looked up per element.
template <bool Energy, bool Uniform, bool Finite>
double tri3_forces(std::int32_t e0, std::int32_t e1, const std::int32_t* __restrict conn,
                   const double* __restrict geom, const std::int32_t* __restrict sec,
                   const double* __restrict qtab, const double* __restrict u, double* __restrict f)
{
  double energy = 0;
  const double q0 = qtab[0], q1 = qtab[1], q2 = qtab[2], q3 = qtab[3], q4 = qtab[4], q5 = qtab[5];
  for (std::int32_t e = e0; e < e1; ++e)
  {
    const Kinematics k = kinematics<Finite>(e, conn, geom, u);
    double Q11 = q0, Q12 = q1, Q16 = q2, Q22 = q3, Q26 = q4, Q66 = q5;
    if constexpr (!Uniform)
    {
      const double* q = qtab + 6 * sec[e];
      Q11 = q[0], Q12 = q[1], Q16 = q[2], Q22 = q[3], Q26 = q[4], Q66 = q[5];
    }
    // Second Piola-Kirchhoff stress S = Q E, first Piola-Kirchhoff P = F S.
    const double sxx = Q11 * k.exx + Q12 * k.eyy + Q16 * k.gxy;
    const double syy = Q12 * k.exx + Q22 * k.eyy + Q26 * k.gxy;
    const double sxy = Q16 * k.exx + Q26 * k.eyy + Q66 * k.gxy;
    if constexpr (Energy)
      energy += 0.5 * k.vol * (sxx * k.exx + syy * k.eyy + sxy * k.gxy);
    scatter_forces<Finite>(k, sxx, syy, sxy, f);
  }
  return energy;
}

} // namespace

void Tri3PlaneStress::add_internal_forces(MaterialState& state, std::span<const double> u,
                                          std::span<double> f, bool energy,
                                          std::span<double> energy_slot,
                                          std::span<double> dissipation_slot,
                                          std::span<double> release_slot) const
{
  // The kernel variant is chosen once; every block of every colour runs it.
  using Elastic = double (*)(std::int32_t, std::int32_t, const std::int32_t*, const double*,
                             const std::int32_t*, const double*, const double*, double*);
  static constexpr Elastic elastic[8] = {
      tri3_forces<false, false, false>, tri3_forces<false, false, true>,
      tri3_forces<false, true, false>,  tri3_forces<false, true, true>,
      tri3_forces<true, false, false>,  tri3_forces<true, false, true>,
      tri3_forces<true, true, false>,   tri3_forces<true, true, true>};
  const Elastic ek = elastic[(energy ? 4 : 0) + (uniform_ ? 2 : 0) + (finite_ ? 1 : 0)];
  PlaneStressLaw::Kernel fk = nullptr;
  tri3::LawContext ctx;
  if (has_failure_)
  {
    if (state.points() != static_cast<std::size_t>(size()))
      throw std::logic_error("Tri3PlaneStress::add_internal_forces: the material state is not "
                             "this set's (initial_state())");
    fk = law_->kernel(energy, finite_);
    ctx = {axes_.data(), law_->data(), lc_.data(), &state};
  }
  LawTally tally;

  const std::int32_t ne = size();
  const std::int32_t bs = schedule_.block_size;
  const int ncol = schedule_.num_colours();
  double e_local = 0;
  for (int c = 0; c < ncol; ++c)
  {
    const std::int32_t b0 = schedule_.colour_offsets[c], b1 = schedule_.colour_offsets[c + 1];
#pragma omp for schedule(static)
    for (std::int32_t i = b0; i < b1; ++i)
    {
      const std::int32_t blk = schedule_.blocks[i];
      const std::int32_t e0 = blk * bs, e1 = std::min(ne, e0 + bs);
      e_local += fk ? fk(e0, e1, conn_.data(), geom_.data(), section_.data(), qtab_.data(),
                         u.data(), f.data(), ctx, tally)
                    : ek(e0, e1, conn_.data(), geom_.data(), section_.data(), qtab_.data(),
                         u.data(), f.data());
    }
  }
  if (energy)
    energy_slot[omp_get_thread_num()] += e_local;
  if (!has_failure_)
    return;
  if (!dissipation_slot.empty())
    dissipation_slot[omp_get_thread_num()] += tally.dissipation;
  if (!release_slot.empty())
    release_slot[omp_get_thread_num()] += tally.released;
  if (tally.bad >= 0)
  {
#pragma omp critical(fdem_failure_message)
    if (state.message.empty())
      state.message = fmt::format(
          "element {}: the {} return mapping did not converge (trial stress in material "
          "axes {:.6g}, {:.6g}, {:.6g} MPa)",
          tally.bad, law_title(law_->name()), tally.bad_stress[0], tally.bad_stress[1],
          tally.bad_stress[2]);
  }
}

void Tri3PlaneStress::add_lumped_mass(std::span<double> node_mass) const
{
  for (std::int32_t e = 0; e < size(); ++e)
  {
    const double m = sections_[section_[e]].rho * volume(e) / 3.0;
    for (int k = 0; k < 3; ++k)
      node_mass[conn_[3 * e + k]] += m;
  }
}

StableStep Tri3PlaneStress::stable_time_step(std::span<const double> x) const
{
  // For one element K_e = V B^T D B and M_e = (rho V / 3) I, so
  // lambda_max(M_e^-1 K_e) = 3/rho lambda_max(B^T D B) = 3/rho lambda_max(R^T (B B^T) R)
  // with D = R R^T (Cholesky): a 3x3 symmetric eigenvalue in closed form.
  std::vector<material::Stiffness2D> chol(sections_.size());
  std::vector<double> speed(sections_.size());
  for (std::size_t s = 0; s < sections_.size(); ++s)
  {
    const auto& d = sections_[s].Q;
    auto& r = chol[s]; // lower triangular
    r = {};
    r[0] = std::sqrt(d[0]);
    r[3] = d[3] / r[0];
    r[6] = d[6] / r[0];
    r[4] = std::sqrt(d[4] - r[3] * r[3]);
    r[7] = (d[7] - r[6] * r[3]) / r[4];
    r[8] = std::sqrt(d[8] - r[6] * r[6] - r[7] * r[7]);
    speed[s] = material::max_wave_speed(d, sections_[s].rho);
  }
  StableStep best;
  best.dt = std::numeric_limits<double>::infinity();
  for (std::int32_t e = 0; e < size(); ++e)
  {
    const double* g = &geom_[5 * static_cast<std::size_t>(e)];
    const double b[3] = {g[0], g[1], -g[0] - g[1]};
    const double c[3] = {g[2], g[3], -g[2] - g[3]};
    double bb = 0, cc = 0, bc = 0;
    for (int i = 0; i < 3; ++i)
      bb += b[i] * b[i], cc += c[i] * c[i], bc += b[i] * c[i];
    const material::Stiffness2D G = {bb, 0, bc, 0, cc, bc, bc, bc, bb + cc};
    const auto& r = chol[section_[e]];
    material::Stiffness2D gr{}, s{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          gr[3 * i + j] += G[3 * i + k] * r[3 * k + j];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k)
          s[3 * i + j] += r[3 * k + i] * gr[3 * k + j];
    const double lam = material::max_eigenvalue_sym3(s);
    const double omega2 = 3.0 * lam / sections_[section_[e]].rho;
    const double dt = 2.0 / std::sqrt(omega2);
    if (dt < best.dt)
    {
      best.dt = dt;
      best.cell = e;
    }
  }
  if (best.cell >= 0)
  {
    const std::int32_t e = best.cell;
    best.wave_speed = speed[section_[e]];
    best.length = best.dt * best.wave_speed;
    double lmax = 0;
    for (int k = 0; k < 3; ++k)
    {
      const std::int32_t a = conn_[3 * e + k], b = conn_[3 * e + (k + 1) % 3];
      lmax = std::max(lmax, std::hypot(x[2 * a] - x[2 * b], x[2 * a + 1] - x[2 * b + 1]));
    }
    best.min_altitude = 2.0 * volume(e) / sections_[section_[e]].thickness / lmax;
  }
  return best;
}

void Tri3PlaneStress::strain_stress(std::span<const double> u, std::span<double> strain,
                                    std::span<double> stress) const
{
  if (has_failure_)
    throw std::logic_error("Tri3PlaneStress::strain_stress: a set with a failure law needs its "
                           "material state");
  strain_stress(MaterialState{}, u, strain, stress);
}

void Tri3PlaneStress::strain_stress(const MaterialState& state, std::span<const double> u,
                                    std::span<double> strain, std::span<double> stress) const
{
  for (std::int32_t e = 0; e < size(); ++e)
  {
    const std::int32_t n[3] = {conn_[3 * e], conn_[3 * e + 1], conn_[3 * e + 2]};
    const double* g = &geom_[5 * static_cast<std::size_t>(e)];
    const double b[3] = {g[0], g[1], -g[0] - g[1]};
    const double c[3] = {g[2], g[3], -g[2] - g[3]};
    double hxx = 0, hxy = 0, hyx = 0, hyy = 0;
    for (int k = 0; k < 3; ++k)
    {
      hxx += b[k] * u[2 * n[k]];
      hxy += c[k] * u[2 * n[k]];
      hyx += b[k] * u[2 * n[k] + 1];
      hyy += c[k] * u[2 * n[k] + 1];
    }
    // Small strain: E is the linear strain and sigma = Q eps (F = I below).
    const double exx = hxx + (finite_ ? 0.5 * (hxx * hxx + hyx * hyx) : 0.0);
    const double eyy = hyy + (finite_ ? 0.5 * (hxy * hxy + hyy * hyy) : 0.0);
    const double gxy = hxy + hyx + (finite_ ? hxx * hxy + hyx * hyy : 0.0);
    const double* q = &qtab_[6 * section_[e]];
    double sxx = q[0] * exx + q[1] * eyy + q[2] * gxy;
    double syy = q[1] * exx + q[3] * eyy + q[4] * gxy;
    double sxy = q[2] * exx + q[4] * eyy + q[5] * gxy;
    if (has_failure_ && axes_[section_[e]].enabled)
    {
      // The stress of the current material state: Qm (eps - eps_i) in
      // material axes (0 once failed), rotated to global axes.
      const auto& d = axes_[section_[e]];
      const double cc = d.c * d.c, ss = d.s * d.s, cs = d.c * d.s;
      const double* ep = state.strain_of(static_cast<std::size_t>(e));
      const double ee[3] = {cc * exx + ss * eyy + cs * gxy - ep[0],
                            ss * exx + cc * eyy - cs * gxy - ep[1],
                            2 * cs * (eyy - exx) + (cc - ss) * gxy - ep[2]};
      double sm[3] = {0, 0, 0};
      if (state.failed[e] != 1)
        for (int i = 0; i < 3; ++i)
          sm[i] = d.Qm[3 * i] * ee[0] + d.Qm[3 * i + 1] * ee[1] + d.Qm[3 * i + 2] * ee[2];
      sxx = cc * sm[0] + ss * sm[1] - 2 * cs * sm[2];
      syy = ss * sm[0] + cc * sm[1] + 2 * cs * sm[2];
      sxy = cs * (sm[0] - sm[1]) + (cc - ss) * sm[2];
      if (finite_ && state.failed[e] == 2)
      {
        double w = 0;
        tri3::cracked_stress(d, &state.crack_g[4 * static_cast<std::size_t>(state.crack_slot[e])],
                             kinematics<true>(e, conn_.data(), geom_.data(), u.data()), sxx, syy,
                             sxy, w);
      }
    }
    // Cauchy stress sigma = F S F^T / J.
    const double F[2][2] = {{finite_ ? 1 + hxx : 1.0, finite_ ? hxy : 0.0},
                            {finite_ ? hyx : 0.0, finite_ ? 1 + hyy : 1.0}};
    const double J = F[0][0] * F[1][1] - F[0][1] * F[1][0];
    const double S[2][2] = {{sxx, sxy}, {sxy, syy}};
    double sig[2][2] = {{0, 0}, {0, 0}};
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k)
          for (int l = 0; l < 2; ++l)
            sig[i][j] += F[i][k] * S[k][l] * F[j][l] / J;
    strain[3 * e] = exx;
    strain[3 * e + 1] = eyy;
    strain[3 * e + 2] = 0.5 * gxy;
    stress[3 * e] = sig[0][0];
    stress[3 * e + 1] = sig[1][1];
    stress[3 * e + 2] = sig[0][1];
  }
}

void Tri3PlaneStress::set_cracked(MaterialState& state, std::int32_t e,
                                  std::span<const double> u) const
{
  if (!has_failure_ || state.failed[e] != 1)
    return;
  state.failed[e] = 2;
  if (!finite_)
    return; // elastic about the inelastic strain it has
  // U0 = sqrt(C) of F now (2x2: (C + sqrt(det C) I) / sqrt(tr C + 2 sqrt(det C))).
  const Kinematics k = kinematics<true>(e, conn_.data(), geom_.data(), u.data());
  const double f11 = 1 + k.hxx, f12 = k.hxy, f21 = k.hyx, f22 = 1 + k.hyy;
  const double c11 = f11 * f11 + f21 * f21, c12 = f11 * f12 + f21 * f22,
               c22 = f12 * f12 + f22 * f22;
  const double sd = std::sqrt(c11 * c22 - c12 * c12), t = std::sqrt(c11 + c22 + 2 * sd);
  const double u11 = (c11 + sd) / t, u12 = c12 / t, u22 = (c22 + sd) / t;
  const double det = u11 * u22 - u12 * u12;
  state.crack_slot[e] = static_cast<std::int32_t>(state.crack_g.size() / 4);
  state.crack_g.insert(state.crack_g.end(), {u22 / det, -u12 / det, u11 / det, det});
}

double Tri3PlaneStress::min_jacobian(std::span<const double> u, std::int32_t* cell) const
{
  double jmin = std::numeric_limits<double>::infinity();
  std::int32_t where = -1;
  for (std::int32_t e = 0; e < size(); ++e)
  {
    const Kinematics k = kinematics<true>(e, conn_.data(), geom_.data(), u.data());
    const double J = (1 + k.hxx) * (1 + k.hyy) - k.hxy * k.hyx;
    if (J < jmin)
      jmin = J, where = e;
  }
  if (cell)
    *cell = where;
  return jmin;
}

void Tri3PlaneStress::principal_stretches(std::int32_t e, std::span<const double> u, double& lmin,
                                          double& lmax) const
{
  const Kinematics k = kinematics<true>(e, conn_.data(), geom_.data(), u.data());
  const double f11 = 1 + k.hxx, f12 = k.hxy, f21 = k.hyx, f22 = 1 + k.hyy;
  const double c11 = f11 * f11 + f21 * f21, c12 = f11 * f12 + f21 * f22,
               c22 = f12 * f12 + f22 * f22;
  const double m = 0.5 * (c11 + c22), r = std::hypot(0.5 * (c11 - c22), c12);
  lmin = std::sqrt(std::max(m - r, 0.0)) * (f11 * f22 - f12 * f21 < 0 ? -1 : 1);
  lmax = std::sqrt(m + r);
}

std::size_t Tri3PlaneStress::memory_bytes() const
{
  return conn_.capacity() * sizeof(std::int32_t) + geom_.capacity() * sizeof(double) +
         section_.capacity() * sizeof(std::int32_t) + qtab_.capacity() * sizeof(double) +
         schedule_.memory_bytes() + lc_.capacity() * sizeof(double);
}

} // namespace fdem::element
