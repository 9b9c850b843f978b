#include "element/tri3_plane_stress.h"

#include "core/error.h"
#include "element/failure_band.h"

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
  fdata_.assign(sections_.size(), {});
  has_failure_ = false;
  for (std::size_t k = 0; k < sections_.size(); ++k)
  {
    const auto& sf = sections_[k].failure;
    if (!sf.enabled)
      continue;
    check_failure_model(sections_[k], source);
    auto& d = fdata_[k];
    d.enabled = true;
    d.h = material::hoffman_plane_stress(sf.strengths);
    d.Qm = sf.Qm;
    ply_direction(sf, d.c, d.s);
    {
      // T: global stress (xx, yy, xy) to ply axes (11, 22, 12).
      const double cc = d.c * d.c, ss = d.s * d.s, cs = d.c * d.s;
      const double T[3][3] = {{cc, ss, 2 * cs}, {ss, cc, -2 * cs}, {-cs, cs, cc - ss}};
      const double P[3][3] = {{d.h.P11, d.h.P12, 0}, {d.h.P12, d.h.P22, 0}, {0, 0, d.h.P66}};
      double G[3][3] = {};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          for (int a1 = 0; a1 < 3; ++a1)
            for (int a2 = 0; a2 < 3; ++a2)
              G[i][j] += T[a1][i] * P[a1][a2] * T[a2][j];
      d.Pg[0] = G[0][0], d.Pg[1] = G[0][1], d.Pg[2] = G[0][2];
      d.Pg[3] = G[1][1], d.Pg[4] = G[1][2], d.Pg[5] = G[2][2];
      const double p[3] = {d.h.p1, d.h.p2, 0};
      for (int i = 0; i < 3; ++i)
        d.pg[i] = T[0][i] * p[0] + T[1][i] * p[1] + T[2][i] * p[2];
    }
    d.ft_fibre = sf.strengths.Xt, d.ft_matrix = sf.strengths.Yt;
    d.Gf_fibre = sf.Gf_fibre, d.Gf_matrix = sf.Gf_matrix;
    has_failure_ = true;
  }
  const auto ne = static_cast<std::size_t>(size());
  lc_.clear();
  state_ = {};
  bad_return_.clear();
  if (!has_failure_)
    return;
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
  state_.eps_p.assign(3 * ne, 0.0);
  state_.kappa.assign(ne, 0.0);
  state_.kappa_u.assign(ne, 0.0);
  state_.mode.assign(ne, 0);
  state_.failed.assign(ne, 0);
  state_.crack_slot.assign(ne, -1);
  state_.crack_g.clear();
}

void Tri3PlaneStress::inherit_failure_state(const FailureState& old,
                                            std::span<const std::int32_t> parent)
{
  if (!has_failure_)
    return;
  for (std::size_t e = 0; e < parent.size() && e < state_.kappa.size(); ++e)
  {
    const std::int32_t p = parent[e];
    if (p < 0 || static_cast<std::size_t>(p) >= old.kappa.size())
      continue;
    for (int k = 0; k < 3; ++k)
      state_.eps_p[3 * e + k] = old.eps_p[3 * p + k];
    state_.kappa[e] = old.kappa[p];
    state_.mode[e] = old.mode[p];
    state_.failed[e] = old.failed[p];
    if (!old.crack_slot.empty() && old.crack_slot[p] >= 0)
    {
      // The same deformation as the parent: the same opening configuration.
      state_.crack_slot[e] = static_cast<std::int32_t>(state_.crack_g.size() / 4);
      const double* g = &old.crack_g[4 * static_cast<std::size_t>(old.crack_slot[p])];
      state_.crack_g.insert(state_.crack_g.end(), g, g + 4);
    }
    // kappa_u depends on the band width of the element itself.
    if (old.kappa_u[p] > 0)
    {
      const SectionFailureData& d = fdata_[section_[e]];
      const bool fibre = state_.mode[e] == static_cast<std::uint8_t>(material::FailureMode::fibre);
      state_.kappa_u[e] =
          material::softening_for(fibre ? d.ft_fibre : d.ft_matrix,
                                  fibre ? d.Gf_fibre : d.Gf_matrix, lc_[2 * e + (fibre ? 0 : 1)])
              .kappa_u;
    }
  }
}

namespace
{
/// The kinematics of one element: shape-function gradients, volume,
/// displacement gradient H = du/dX and the strain (Green-Lagrange with
/// Finite, else linear; Voigt with engineering shear).
struct Kinematics
{
  std::int32_t n0, n1, n2;
  double b0, b1, b2, c0, c1, c2, vol;
  double hxx, hxy, hyx, hyy;
  double exx, eyy, gxy;
};

template <bool Finite>
inline Kinematics kinematics(std::int32_t e, const std::int32_t* __restrict conn,
                             const double* __restrict geom, const double* __restrict u)
{
  Kinematics k;
  k.n0 = conn[3 * e], k.n1 = conn[3 * e + 1], k.n2 = conn[3 * e + 2];
  const double* g = geom + 5 * static_cast<std::size_t>(e);
  k.b0 = g[0], k.b1 = g[1], k.b2 = -g[0] - g[1];
  k.c0 = g[2], k.c1 = g[3], k.c2 = -g[2] - g[3];
  k.vol = g[4];
  const double ux0 = u[2 * k.n0], uy0 = u[2 * k.n0 + 1];
  const double ux1 = u[2 * k.n1], uy1 = u[2 * k.n1 + 1];
  const double ux2 = u[2 * k.n2], uy2 = u[2 * k.n2 + 1];
  k.hxx = k.b0 * ux0 + k.b1 * ux1 + k.b2 * ux2, k.hxy = k.c0 * ux0 + k.c1 * ux1 + k.c2 * ux2;
  k.hyx = k.b0 * uy0 + k.b1 * uy1 + k.b2 * uy2, k.hyy = k.c0 * uy0 + k.c1 * uy1 + k.c2 * uy2;
  // E = (H + H^T + H^T H) / 2 (finite), or its linear part (small).
  k.exx = k.hxx, k.eyy = k.hyy, k.gxy = k.hxy + k.hyx;
  if constexpr (Finite)
  {
    k.exx += 0.5 * (k.hxx * k.hxx + k.hyx * k.hyx);
    k.eyy += 0.5 * (k.hxy * k.hxy + k.hyy * k.hyy);
    k.gxy += k.hxx * k.hxy + k.hyx * k.hyy;
  }
  return k;
}

/// f_i += V P grad N_i with P = F S (finite) or S (small).
template <bool Finite>
inline void scatter_forces(const Kinematics& k, double sxx, double syy, double sxy,
                           double* __restrict f)
{
  const double vol = k.vol;
  double pxx = vol * sxx, pxy = vol * sxy, pyx = vol * sxy, pyy = vol * syy;
  if constexpr (Finite)
  {
    pxx = vol * ((1 + k.hxx) * sxx + k.hxy * sxy), pxy = vol * ((1 + k.hxx) * sxy + k.hxy * syy);
    pyx = vol * (k.hyx * sxx + (1 + k.hyy) * sxy), pyy = vol * (k.hyx * sxy + (1 + k.hyy) * syy);
  }
  f[2 * k.n0] += pxx * k.b0 + pxy * k.c0;
  f[2 * k.n0 + 1] += pyx * k.b0 + pyy * k.c0;
  f[2 * k.n1] += pxx * k.b1 + pxy * k.c1;
  f[2 * k.n1 + 1] += pyx * k.b1 + pyy * k.c1;
  f[2 * k.n2] += pxx * k.b2 + pxy * k.c2;
  f[2 * k.n2 + 1] += pyx * k.b2 + pyy * k.c2;
}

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

/// The stress of one element of a section with a failure model: strain to
/// material axes, Hoffman return (first yield picks the mode and its law),
/// stress back to global axes. Returns the elastic strain energy density
/// times the volume (with Energy) and adds the dissipation.
struct FailureContext
{
  const SectionFailureData* fd;
  FailureState* st;
  const double* lc;
  double dissipation = 0;
  double released = 0; ///< see ElementSet::add_internal_forces (release_slot)
  std::int32_t bad = -1;
  double bad_stress[3] = {0, 0, 0};
};

inline void failure_stress(FailureContext& ctx, const SectionFailureData& d, std::int32_t e,
                           double vol, double exx, double eyy, double gxy, double& sxx, double& syy,
                           double& sxy, double& w)
{
  FailureState& st = *ctx.st;
  const double c = d.c, s = d.s, cc = c * c, ss = s * s, cs = c * s;
  const double eps[3] = {cc * exx + ss * eyy + cs * gxy, ss * exx + cc * eyy - cs * gxy,
                         2 * cs * (eyy - exx) + (cc - ss) * gxy};
  double* ep = &st.eps_p[3 * static_cast<std::size_t>(e)];
  double sm[3] = {0, 0, 0};
  if (st.failed[e] == 1)
  {
    ep[0] = eps[0], ep[1] = eps[1], ep[2] = eps[2];
  }
  else if (st.failed[e] == 2)
  {
    // Cracked: the crack is a discontinuity of the mesh now; the element is
    // elastic about the plastic strain it had when its crack opened.
    const auto& Q = d.Qm;
    const double ee[3] = {eps[0] - ep[0], eps[1] - ep[1], eps[2] - ep[2]};
    for (int i = 0; i < 3; ++i)
      sm[i] = Q[3 * i] * ee[0] + Q[3 * i + 1] * ee[1] + Q[3 * i + 2] * ee[2];
  }
  else
  {
    const auto& Q = d.Qm;
    const double ee[3] = {eps[0] - ep[0], eps[1] - ep[1], eps[2] - ep[2]};
    for (int i = 0; i < 3; ++i)
      sm[i] = Q[3 * i] * ee[0] + Q[3 * i + 1] * ee[1] + Q[3 * i + 2] * ee[2];
    if (st.kappa_u[e] == 0 && material::hoffman_phi(d.h, sm, 1.0) > 0)
    {
      // First yield: the mode of this stress sets the softening law.
      const auto mode = material::failure_mode(d.h, sm);
      st.mode[e] = static_cast<std::uint8_t>(mode);
      const bool fibre = mode == material::FailureMode::fibre;
      st.kappa_u[e] =
          material::softening_for(fibre ? d.ft_fibre : d.ft_matrix,
                                  fibre ? d.Gf_fibre : d.Gf_matrix, ctx.lc[2 * e + (fibre ? 0 : 1)])
              .kappa_u;
    }
    if (st.kappa_u[e] > 0)
    {
      const bool fibre = st.mode[e] == static_cast<std::uint8_t>(material::FailureMode::fibre);
      const material::Softening soft{fibre ? d.ft_fibre : d.ft_matrix, st.kappa_u[e]};
      material::PlasticState ps;
      ps.eps_p[0] = ep[0], ps.eps_p[1] = ep[1], ps.eps_p[2] = ep[2];
      ps.kappa = st.kappa[e];
      double sr[3];
      const auto r = material::hoffman_return(d.h, d.Qm, soft, eps, ps, sr);
      if (!r.converged)
      {
        if (ctx.bad < 0)
        {
          ctx.bad = e;
          std::copy(sm, sm + 3, ctx.bad_stress);
        }
      }
      else if (r.plastic)
      {
        ctx.dissipation += vol * r.dissipation;
        if (r.failed)
        {
          // Failure within this step: the stress drops to zero between two
          // steps; the elastic energy at the trial state (sm, about the old
          // plastic strain) beyond the law's dissipation is booked apart
          // (Solid3D does the same).
          const double psi =
              0.5 * vol *
              (sm[0] * (eps[0] - ep[0]) + sm[1] * (eps[1] - ep[1]) + sm[2] * (eps[2] - ep[2]));
          ctx.released += std::max(0.0, psi - vol * r.dissipation);
        }
        ep[0] = ps.eps_p[0], ep[1] = ps.eps_p[1], ep[2] = ps.eps_p[2];
        st.kappa[e] = ps.kappa;
        st.failed[e] = r.failed ? 1 : 0;
        std::copy(sr, sr + 3, sm);
      }
    }
  }
  w = 0.5 * vol * (sm[0] * (eps[0] - ep[0]) + sm[1] * (eps[1] - ep[1]) + sm[2] * (eps[2] - ep[2]));
  sxx = cc * sm[0] + ss * sm[1] - 2 * cs * sm[2];
  syy = ss * sm[0] + cc * sm[1] + 2 * cs * sm[2];
  sxy = cs * (sm[0] - sm[1]) + (cc - ss) * sm[2];
}

/// Second Piola-Kirchhoff stress (global axes, reference configuration)
/// and elastic energy of a cracked element under finite kinematics: elastic
/// about the configuration in which its crack opened (FailureState::crack_slot):
/// F_e = F G with G = U0^-1, E_e = (F_e^T F_e - I) / 2, S_e = Q E_e in ply
/// axes, W = V det U0 S_e:E_e / 2, S = det U0 G S_e G.
inline void cracked_stress(const SectionFailureData& d, const double* g, const Kinematics& k,
                           double& sxx, double& syy, double& sxy, double& w)
{
  const double g11 = g[0], g12 = g[1], g22 = g[2], detU = g[3];
  const double f11 = 1 + k.hxx, f12 = k.hxy, f21 = k.hyx, f22 = 1 + k.hyy;
  const double e11 = f11 * g11 + f12 * g12, e12 = f11 * g12 + f12 * g22;
  const double e21 = f21 * g11 + f22 * g12, e22 = f21 * g12 + f22 * g22;
  const double exx = 0.5 * (e11 * e11 + e21 * e21 - 1), eyy = 0.5 * (e12 * e12 + e22 * e22 - 1);
  const double gxy = e11 * e12 + e21 * e22;
  const double c = d.c, s = d.s, cc = c * c, ss = s * s, cs = c * s;
  const double em[3] = {cc * exx + ss * eyy + cs * gxy, ss * exx + cc * eyy - cs * gxy,
                        2 * cs * (eyy - exx) + (cc - ss) * gxy};
  const auto& Q = d.Qm;
  double sm[3];
  for (int i = 0; i < 3; ++i)
    sm[i] = Q[3 * i] * em[0] + Q[3 * i + 1] * em[1] + Q[3 * i + 2] * em[2];
  w = 0.5 * k.vol * detU * (sm[0] * em[0] + sm[1] * em[1] + sm[2] * em[2]);
  const double ex = cc * sm[0] + ss * sm[1] - 2 * cs * sm[2];
  const double ey = ss * sm[0] + cc * sm[1] + 2 * cs * sm[2];
  const double exy = cs * (sm[0] - sm[1]) + (cc - ss) * sm[2];
  // S = det U0 G S_e G (G symmetric)
  const double a11 = g11 * ex + g12 * exy, a12 = g11 * exy + g12 * ey;
  const double a21 = g12 * ex + g22 * exy, a22 = g12 * exy + g22 * ey;
  sxx = detU * (a11 * g11 + a12 * g12);
  sxy = detU * (a11 * g12 + a12 * g22);
  syy = detU * (a21 * g12 + a22 * g22);
}

/// tri3_forces for element sets with failure models: sections without one
/// are elastic, the others go through failure_stress.
template <bool Energy, bool Finite>
double tri3_forces_failure(std::int32_t e0, std::int32_t e1, const std::int32_t* __restrict conn,
                           const double* __restrict geom, const std::int32_t* __restrict sec,
                           const double* __restrict qtab, const double* __restrict u,
                           double* __restrict f, FailureContext& ctx)
{
  double energy = 0;
  for (std::int32_t e = e0; e < e1; ++e)
  {
    const Kinematics k = kinematics<Finite>(e, conn, geom, u);
    const double* q = qtab + 6 * sec[e];
    double sxx = q[0] * k.exx + q[1] * k.eyy + q[2] * k.gxy;
    double syy = q[1] * k.exx + q[3] * k.eyy + q[4] * k.gxy;
    double sxy = q[2] * k.exx + q[4] * k.eyy + q[5] * k.gxy;
    double w = 0.5 * k.vol * (sxx * k.exx + syy * k.eyy + sxy * k.gxy);
    // An element that never yielded has no plastic strain: its elastic
    // stress is checked against the criterion in global axes; only those
    // beyond it, or with a history, go through the return.
    const SectionFailureData& d = ctx.fd[sec[e]];
    if (Finite && d.enabled && ctx.st->failed[e] == 2)
      cracked_stress(d, &ctx.st->crack_g[4 * static_cast<std::size_t>(ctx.st->crack_slot[e])], k,
                     sxx, syy, sxy, w);
    else if (d.enabled &&
             (ctx.st->kappa_u[e] != 0 ||
              0.5 * (d.Pg[0] * sxx * sxx + 2 * d.Pg[1] * sxx * syy + 2 * d.Pg[2] * sxx * sxy +
                     d.Pg[3] * syy * syy + 2 * d.Pg[4] * syy * sxy + d.Pg[5] * sxy * sxy) +
                      d.pg[0] * sxx + d.pg[1] * syy + d.pg[2] * sxy >
                  1))
      failure_stress(ctx, d, e, k.vol, k.exx, k.eyy, k.gxy, sxx, syy, sxy, w);
    if constexpr (Energy)
      energy += w;
    scatter_forces<Finite>(k, sxx, syy, sxy, f);
  }
  return energy;
}
} // namespace

void Tri3PlaneStress::add_internal_forces(std::span<const double> u, std::span<double> f,
                                          bool energy, std::span<double> energy_slot,
                                          std::span<double> dissipation_slot,
                                          std::span<double> release_slot) const
{
  // The kernel variant is chosen once; every block of every colour runs it.
  using Elastic = double (*)(std::int32_t, std::int32_t, const std::int32_t*, const double*,
                             const std::int32_t*, const double*, const double*, double*);
  using Failure =
      double (*)(std::int32_t, std::int32_t, const std::int32_t*, const double*,
                 const std::int32_t*, const double*, const double*, double*, FailureContext&);
  static constexpr Elastic elastic[8] = {
      tri3_forces<false, false, false>, tri3_forces<false, false, true>,
      tri3_forces<false, true, false>,  tri3_forces<false, true, true>,
      tri3_forces<true, false, false>,  tri3_forces<true, false, true>,
      tri3_forces<true, true, false>,   tri3_forces<true, true, true>};
  static constexpr Failure failure[4] = {
      tri3_forces_failure<false, false>, tri3_forces_failure<false, true>,
      tri3_forces_failure<true, false>, tri3_forces_failure<true, true>};
  const Elastic ek = elastic[(energy ? 4 : 0) + (uniform_ ? 2 : 0) + (finite_ ? 1 : 0)];
  const Failure fk = failure[(energy ? 2 : 0) + (finite_ ? 1 : 0)];
  FailureContext ctx{fdata_.data(), &state_, lc_.data()};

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
      e_local += has_failure_ ? fk(e0, e1, conn_.data(), geom_.data(), section_.data(),
                                   qtab_.data(), u.data(), f.data(), ctx)
                              : ek(e0, e1, conn_.data(), geom_.data(), section_.data(),
                                   qtab_.data(), u.data(), f.data());
    }
  }
  if (energy)
    energy_slot[omp_get_thread_num()] += e_local;
  if (!has_failure_)
    return;
  if (!dissipation_slot.empty())
    dissipation_slot[omp_get_thread_num()] += ctx.dissipation;
  if (!release_slot.empty())
    release_slot[omp_get_thread_num()] += ctx.released;
  if (ctx.bad >= 0)
  {
#pragma omp critical(fdem_failure_message)
    if (bad_return_.empty())
      bad_return_ = fmt::format(
          "element {}: the Hoffman return mapping did not converge (trial stress in material "
          "axes {:.6g}, {:.6g}, {:.6g} MPa)",
          ctx.bad, ctx.bad_stress[0], ctx.bad_stress[1], ctx.bad_stress[2]);
  }
}

double Tri3PlaneStress::strain_energy(std::span<const double> u) const
{
  std::vector<double> f(u.size(), 0.0);
  double e = 0;
  std::span<double> slot(&e, 1);
  // Outside a parallel region the omp for runs serially on thread 0. The
  // failure state must not advance: evaluate on a copy.
  const FailureState saved = state_;
  add_internal_forces(u, f, true, slot);
  state_ = saved;
  return e;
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
    if (has_failure_ && fdata_[section_[e]].enabled)
    {
      // The stress of the current failure state: Qm (eps - eps_p) in
      // material axes (0 once failed), rotated to global axes.
      const auto& d = fdata_[section_[e]];
      const double cc = d.c * d.c, ss = d.s * d.s, cs = d.c * d.s;
      const double* ep = &state_.eps_p[3 * static_cast<std::size_t>(e)];
      const double ee[3] = {cc * exx + ss * eyy + cs * gxy - ep[0],
                            ss * exx + cc * eyy - cs * gxy - ep[1],
                            2 * cs * (eyy - exx) + (cc - ss) * gxy - ep[2]};
      double sm[3] = {0, 0, 0};
      if (state_.failed[e] != 1)
        for (int i = 0; i < 3; ++i)
          sm[i] = d.Qm[3 * i] * ee[0] + d.Qm[3 * i + 1] * ee[1] + d.Qm[3 * i + 2] * ee[2];
      sxx = cc * sm[0] + ss * sm[1] - 2 * cs * sm[2];
      syy = ss * sm[0] + cc * sm[1] + 2 * cs * sm[2];
      sxy = cs * (sm[0] - sm[1]) + (cc - ss) * sm[2];
      if (finite_ && state_.failed[e] == 2)
      {
        double w = 0;
        cracked_stress(d, &state_.crack_g[4 * static_cast<std::size_t>(state_.crack_slot[e])],
                       kinematics<true>(e, conn_.data(), geom_.data(), u.data()), sxx, syy, sxy, w);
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

void Tri3PlaneStress::set_cracked(std::int32_t e, std::span<const double> u)
{
  if (!has_failure_ || state_.failed[e] != 1)
    return;
  state_.failed[e] = 2;
  if (!finite_)
    return; // elastic about the plastic strain it has
  // U0 = sqrt(C) of F now (2x2: (C + sqrt(det C) I) / sqrt(tr C + 2 sqrt(det C))).
  const Kinematics k = kinematics<true>(e, conn_.data(), geom_.data(), u.data());
  const double f11 = 1 + k.hxx, f12 = k.hxy, f21 = k.hyx, f22 = 1 + k.hyy;
  const double c11 = f11 * f11 + f21 * f21, c12 = f11 * f12 + f21 * f22,
               c22 = f12 * f12 + f22 * f22;
  const double sd = std::sqrt(c11 * c22 - c12 * c12), t = std::sqrt(c11 + c22 + 2 * sd);
  const double u11 = (c11 + sd) / t, u12 = c12 / t, u22 = (c22 + sd) / t;
  const double det = u11 * u22 - u12 * u12;
  state_.crack_slot[e] = static_cast<std::int32_t>(state_.crack_g.size() / 4);
  state_.crack_g.insert(state_.crack_g.end(), {u22 / det, -u12 / det, u11 / det, det});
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
         schedule_.memory_bytes() + lc_.capacity() * sizeof(double) +
         (state_.eps_p.capacity() + state_.kappa.capacity() + state_.kappa_u.capacity()) *
             sizeof(double) +
         state_.mode.capacity() + state_.failed.capacity();
}

} // namespace fdem::element
