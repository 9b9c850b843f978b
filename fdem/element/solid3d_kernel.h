#pragma once
/// The inner pieces of the 3D solid kernels (element/solid3d.h): strain,
/// stress and forces at an integration point, and the force kernel of a
/// group of cells generic over a material law (material/law.h; NoLaw: the
/// elastic kernel), instantiated once per law by element/law_registry.cpp.
/// Internal to the element sets.

#include "element/material_state.h"
#include "material/law.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace fdem::element::solid
{

using Tally = LawTally;

/// S = C E for the orthotropic-about-z stiffness (13 entries, see ctab_),
/// Voigt [xx, yy, zz, xy, yz, xz], engineering shear in E.
inline void stress_from(const double* c, const double e[6], double s[6])
{
  s[0] = c[0] * e[0] + c[1] * e[1] + c[2] * e[2] + c[3] * e[3];
  s[1] = c[1] * e[0] + c[4] * e[1] + c[5] * e[2] + c[6] * e[3];
  s[2] = c[2] * e[0] + c[5] * e[1] + c[7] * e[2] + c[8] * e[3];
  s[3] = c[3] * e[0] + c[6] * e[1] + c[8] * e[2] + c[9] * e[3];
  s[4] = c[10] * e[4] + c[11] * e[5];
  s[5] = c[11] * e[4] + c[12] * e[5];
}

/// Green-Lagrange (FINITE) or small strain of the displacement gradient H,
/// Voigt [xx, yy, zz, xy, yz, xz] with engineering shear:
/// E = 1/2 (H + H^T + H^T H).
template <bool FINITE> inline void strain_from(const double H[3][3], double E[6])
{
  E[0] = H[0][0], E[1] = H[1][1], E[2] = H[2][2];
  E[3] = H[0][1] + H[1][0], E[4] = H[1][2] + H[2][1], E[5] = H[0][2] + H[2][0];
  if constexpr (FINITE)
  {
    double HtH[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = i; j < 3; ++j)
        HtH[i][j] = H[0][i] * H[0][j] + H[1][i] * H[1][j] + H[2][i] * H[2][j];
    E[0] += 0.5 * HtH[0][0];
    E[1] += 0.5 * HtH[1][1];
    E[2] += 0.5 * HtH[2][2];
    E[3] += HtH[0][1];
    E[4] += HtH[1][2];
    E[5] += HtH[0][2];
  }
}

/// H = du/dX at a point: H_ij = sum_a u_ia dN_a/dx_j, g holding dN/dx,
/// dN/dy, dN/dz (NPC each).
template <int NPC>
inline void point_gradient(const double (&ue)[3][NPC], const double* g, double H[3][3])
{
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
    {
      double sum = 0;
      for (int a = 0; a < NPC; ++a)
        sum += ue[i][a] * g[j * NPC + a];
      H[i][j] = sum;
    }
}

/// w P: the first Piola-Kirchhoff stress (I + H) S (FINITE) or S, times w.
template <bool FINITE>
inline void first_piola(const double H[3][3], const double S[6], double w, double P[3][3])
{
  const double St[3][3] = {{S[0], S[3], S[5]}, {S[3], S[1], S[4]}, {S[5], S[4], S[2]}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
    {
      double pv = St[i][j];
      if constexpr (FINITE)
        pv += H[i][0] * St[0][j] + H[i][1] * St[1][j] + H[i][2] * St[2][j];
      P[i][j] = w * pv;
    }
}

/// fe_ia += sum_j P_ij dN_a/dx_j at a point.
template <int NPC>
inline void add_point_forces(const double P[3][3], const double* g, double (&fe)[3][NPC])
{
  for (int i = 0; i < 3; ++i)
    for (int a = 0; a < NPC; ++a)
      fe[i][a] += P[i][0] * g[a] + P[i][1] * g[NPC + a] + P[i][2] * g[2 * NPC + a];
}

/// out = M v, M row-major 6 x 6 (ply-axes rotations and stiffnesses), or
/// with Transposed M^T v (a stress from the ply axes back to global axes by
/// T^T).
template <bool Transposed = false>
inline void mul6(const double* __restrict M, const double* __restrict v, double* __restrict out)
{
  for (int i = 0; i < 6; ++i)
  {
    double t = 0;
    for (int j = 0; j < 6; ++j)
      t += (Transposed ? M[6 * j + i] : M[6 * i + j]) * v[j];
    out[i] = t;
  }
}

inline void mul6t(const double* __restrict M, const double* __restrict v, double* __restrict out)
{
  mul6<true>(M, v, out);
}

/// No failure law: the elastic kernel.
struct NoLaw
{
};

/// What the law kernel needs besides the geometry: per section the ply
/// axes and the law's data (L::Data, type-erased), per cell its band
/// widths, the group's cells and first point, and the state.
struct LawContext
{
  const material::PlyAxes3D* axes = nullptr;
  const void* data = nullptr;
  const double* lc = nullptr;         ///< per cell, fibre and matrix
  const std::int32_t* cell = nullptr; ///< global cell of each element of the group
  std::int64_t gp0 = 0;               ///< the group's first point
  MaterialState* st = nullptr;
};

/// One integration point of a section with the failure law L (see
/// solid_forces): E the strain and w the weight of point q of element e;
/// S and we (its stress and elastic energy times w) in and out.
template <class L>
inline void law_point(const LawContext& ctx, Tally& t, const material::PlyAxes3D& ax,
                      std::int32_t sec, std::int32_t e, int q, int ngp, const double E[6], double w,
                      double S[6], double& we)
{
  auto& st = *ctx.st;
  const auto p = static_cast<std::size_t>(ctx.gp0 + static_cast<std::int64_t>(e) * ngp + q);
  double* ep = &st.strain[6 * p];
  if (st.failed[p] == 2)
  {
    // Cracked: elastic about the frozen inelastic strain (material axes).
    double em[6], sm[6];
    mul6(ax.T, E, em);
    for (int i = 0; i < 6; ++i)
      em[i] -= ep[i];
    mul6(ax.Cm.data(), em, sm);
    mul6t(ax.T, sm, S);
    double ee = 0;
    for (int i = 0; i < 6; ++i)
      ee += sm[i] * em[i];
    we = 0.5 * w * ee;
    return;
  }
  if (st.failed[p] == 1)
  {
    // Exhausted: no stress; all further strain is crack opening.
    mul6(ax.T, E, ep);
    for (int i = 0; i < 6; ++i)
      S[i] = 0.0;
    we = 0.0;
    return;
  }
  const auto* data = static_cast<const typename L::Data*>(ctx.data);
  if (st.mode[p] == 0 && !L::may_onset(data[sec], S))
    return;
  // Material axes.
  double em[6], sm[6];
  mul6(ax.T, E, em);
  const material::PointState ps{ep, st.history.data() + L::history * p, st.mode[p]};
  const auto r =
      L::update(data[sec], ax, ctx.lc + 2 * static_cast<std::size_t>(ctx.cell[e]), em, ps, sm);
  if (!r.converged)
  {
    if (t.bad < 0)
    {
      t.bad = ctx.cell[e];
      std::copy_n(sm, 6, t.bad_stress);
    }
    return;
  }
  if (r.failed && r.trial_energy > r.dissipation)
  {
    // Failure within this step: the point's stress drops to zero between
    // two steps, faster than the softening law can follow, so the elastic
    // energy it holds at the trial state (the strain of u_n about its old
    // inelastic strain) leaves the strain energy at once. Where that is
    // more than the law's dissipation in the step, the excess is booked
    // apart, so that the energy audit holds (as the eroded energy of
    // element-deletion codes).
    t.released += w * (r.trial_energy - r.dissipation);
  }
  if (r.failed)
    st.failed[p] = 1;
  t.dissipation += w * r.dissipation;
  mul6t(ax.T, sm, S);
  we = w * r.energy;
}

/// Forces of elements [e0, e1) of one group. NPC nodes, NGP points. With a
/// law L, every integration point of a section with a failure law goes
/// through it: points that never reached onset are checked in global axes
/// (L::may_onset); the others, and those beyond it, are updated in material
/// axes (the Green-Lagrange or small strain rotated by T about z, the
/// stress rotated back by T^T). Failed and cracked points are the same for
/// every law.
template <int NPC, int NGP, bool FINITE, bool ENERGY, class L = NoLaw>
double solid_forces(std::int32_t e0, std::int32_t e1, const std::int32_t* __restrict conn,
                    const double* __restrict geom, const std::int32_t* __restrict section,
                    const double* __restrict ctab, const double* __restrict u, double* __restrict f,
                    const LawContext* ctx = nullptr, Tally* tally = nullptr)
{
  constexpr bool with_law = !std::is_same_v<L, NoLaw>;
  constexpr int G = 3 * NPC + 1;
  double energy = 0;
  for (std::int32_t e = e0; e < e1; ++e)
  {
    const std::int32_t* n = conn + static_cast<std::size_t>(e) * NPC;
    double ue[3][NPC];
    for (int a = 0; a < NPC; ++a)
      for (int i = 0; i < 3; ++i)
        ue[i][a] = u[3 * static_cast<std::size_t>(n[a]) + i];
    const double* c = ctab + 13 * section[e];
    double fe[3][NPC] = {};
    for (int q = 0; q < NGP; ++q)
    {
      const double* g = geom + (static_cast<std::size_t>(e) * NGP + q) * G;
      double H[3][3];
      point_gradient<NPC>(ue, g, H);
      double E[6];
      strain_from<FINITE>(H, E);
      double S[6];
      stress_from(c, E, S);
      const double w = g[3 * NPC];
      double we =
          0.5 * w *
          (S[0] * E[0] + S[1] * E[1] + S[2] * E[2] + S[3] * E[3] + S[4] * E[4] + S[5] * E[5]);
      if constexpr (with_law)
      {
        const material::PlyAxes3D& ax = ctx->axes[section[e]];
        if (ax.enabled)
          law_point<L>(*ctx, *tally, ax, section[e], e, q, NGP, E, w, S, we);
      }
      if constexpr (ENERGY)
        energy += we;
      // w P = w F S (first Piola-Kirchhoff), assembled into the element forces.
      double P[3][3];
      first_piola<FINITE>(H, S, w, P);
      add_point_forces<NPC>(P, g, fe);
    }
    for (int a = 0; a < NPC; ++a)
      for (int i = 0; i < 3; ++i)
        f[3 * static_cast<std::size_t>(n[a]) + i] += fe[i][a];
  }
  return energy;
}

} // namespace fdem::element::solid
