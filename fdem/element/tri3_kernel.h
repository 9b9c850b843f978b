#pragma once
/// The inner pieces of the 2D triangle kernels (element/tri3_plane_stress.h):
/// the kinematics of one element, the scatter of its forces, and the force
/// kernel generic over a material law (material/law.h), instantiated once
/// per law by element/law_registry.cpp. Internal to the element sets.

#include "element/material_state.h"
#include "material/law.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>

namespace fdem::element::tri3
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

/// Second Piola-Kirchhoff stress (global axes, reference configuration)
/// and elastic energy of a cracked element under finite kinematics: elastic
/// about the configuration in which its crack opened (MaterialState::crack_slot):
/// F_e = F G with G = U0^-1, E_e = (F_e^T F_e - I) / 2, S_e = Q E_e in ply
/// axes, W = V det U0 S_e:E_e / 2, S = det U0 G S_e G.
inline void cracked_stress(const material::PlyAxes2D& d, const double* g, const Kinematics& k,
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

using Tally = LawTally;

/// What the law kernel needs besides the geometry: per section the ply
/// axes and the law's data, per element its band widths, and the state.
struct LawContext
{
  const material::PlyAxes2D* axes = nullptr;
  const void* data = nullptr; ///< L::Data per section
  const double* lc = nullptr; ///< 2 per element: fibre, matrix
  MaterialState* st = nullptr;
};

/// The stress of one element of a section with a failure law L: strain to
/// material axes, the law's update (failed and cracked elements are the
/// same for every law), stress back to global axes. w: the elastic energy
/// (times the volume).
template <class L>
inline void law_stress(const typename L::Data& d, const material::PlyAxes2D& ax,
                       const LawContext& a, Tally& t, std::int32_t e, double vol, double exx,
                       double eyy, double gxy, double& sxx, double& syy, double& sxy, double& w)
{
  MaterialState& st = *a.st;
  const double c = ax.c, s = ax.s, cc = c * c, ss = s * s, cs = c * s;
  const double eps[3] = {cc * exx + ss * eyy + cs * gxy, ss * exx + cc * eyy - cs * gxy,
                         2 * cs * (eyy - exx) + (cc - ss) * gxy};
  double* ep = &st.strain[3 * static_cast<std::size_t>(e)];
  double sm[3] = {0, 0, 0};
  if (st.failed[e] == 1)
  {
    // Exhausted: no stress; all further strain is crack opening.
    ep[0] = eps[0], ep[1] = eps[1], ep[2] = eps[2];
    w = 0.5 * vol *
        (sm[0] * (eps[0] - ep[0]) + sm[1] * (eps[1] - ep[1]) + sm[2] * (eps[2] - ep[2]));
  }
  else if (st.failed[e] == 2)
  {
    // Cracked: the crack is a discontinuity of the mesh now; the element is
    // elastic about the inelastic strain it had when its crack opened.
    const auto& Q = ax.Qm;
    const double ee[3] = {eps[0] - ep[0], eps[1] - ep[1], eps[2] - ep[2]};
    for (int i = 0; i < 3; ++i)
      sm[i] = Q[3 * i] * ee[0] + Q[3 * i + 1] * ee[1] + Q[3 * i + 2] * ee[2];
    w = 0.5 * vol *
        (sm[0] * (eps[0] - ep[0]) + sm[1] * (eps[1] - ep[1]) + sm[2] * (eps[2] - ep[2]));
  }
  else
  {
    const material::PointState p{ep, st.history.data() + L::history * static_cast<std::size_t>(e),
                                 st.mode[e]};
    const auto r = L::update(d, ax, a.lc + 2 * static_cast<std::size_t>(e), eps, p, sm);
    if (!r.converged)
    {
      if (t.bad < 0)
      {
        t.bad = e;
        std::copy(sm, sm + 3, t.bad_stress);
      }
    }
    else if (r.inelastic)
    {
      t.dissipation += vol * r.dissipation;
      // Failure within this step: the stress drops to zero between two
      // steps; the elastic energy at the trial state beyond the law's
      // dissipation is booked apart (the 3D kernel does the same).
      if (r.failed)
        t.released += std::max(0.0, vol * r.trial_energy - vol * r.dissipation);
      st.failed[e] = r.failed ? 1 : 0;
    }
    w = vol * r.energy;
  }
  sxx = cc * sm[0] + ss * sm[1] - 2 * cs * sm[2];
  syy = ss * sm[0] + cc * sm[1] + 2 * cs * sm[2];
  sxy = cs * (sm[0] - sm[1]) + (cc - ss) * sm[2];
}

/// Forces of the elements [e0, e1) of a set whose failure sections have
/// the law L: sections without one are elastic; an element that never
/// reached onset has no inelastic strain, and its elastic stress is checked
/// in global axes (L::may_onset); only those beyond it, or with a history,
/// go through the law.
template <class L, bool Energy, bool Finite>
double law_forces(std::int32_t e0, std::int32_t e1, const std::int32_t* __restrict conn,
                  const double* __restrict geom, const std::int32_t* __restrict sec,
                  const double* __restrict qtab, const double* __restrict u, double* __restrict f,
                  const LawContext& a, Tally& t)
{
  double energy = 0;
  const MaterialState& st = *a.st;
  const auto* data = static_cast<const typename L::Data*>(a.data);
  for (std::int32_t e = e0; e < e1; ++e)
  {
    const Kinematics k = kinematics<Finite>(e, conn, geom, u);
    const double* q = qtab + 6 * sec[e];
    double sxx = q[0] * k.exx + q[1] * k.eyy + q[2] * k.gxy;
    double syy = q[1] * k.exx + q[3] * k.eyy + q[4] * k.gxy;
    double sxy = q[2] * k.exx + q[4] * k.eyy + q[5] * k.gxy;
    double w = 0.5 * k.vol * (sxx * k.exx + syy * k.eyy + sxy * k.gxy);
    const material::PlyAxes2D& ax = a.axes[sec[e]];
    if (Finite && ax.enabled && st.failed[e] == 2)
      cracked_stress(ax, &st.crack_g[4 * static_cast<std::size_t>(st.crack_slot[e])], k, sxx, syy,
                     sxy, w);
    else if (ax.enabled)
    {
      const double sg[3] = {sxx, syy, sxy};
      if (st.mode[e] != 0 || L::may_onset(data[sec[e]], sg))
        law_stress<L>(data[sec[e]], ax, a, t, e, k.vol, k.exx, k.eyy, k.gxy, sxx, syy, sxy, w);
    }
    if constexpr (Energy)
      energy += w;
    scatter_forces<Finite>(k, sxx, syy, sxy, f);
  }
  return energy;
}

} // namespace fdem::element::tri3
