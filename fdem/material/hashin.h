#pragma once
/// Hashin's ply failure criteria with fracture-energy damage softening, a
/// material law of the element sets (material/law.h), in the style of
/// Abaqus' Hashin damage (Lapczyk and Hurtado 2007), in plane stress and 3D.
///
/// Onset (Hashin 1980, Hashin and Rotem 1973), in the effective stress
/// s = M sigma (sigma / (1 - d) per component, material axes [11, 22, 33,
/// 12, 23, 13]; plane stress: s33 = s23 = s13 = 0):
///   fibre tension (s11 >= 0):      (s11/Xt)^2 + alpha (s12^2/S12^2 + s13^2/S13^2)
///   fibre compression (s11 < 0):   (s11/Xc)^2
///   matrix tension (s22+s33 >= 0): ((s22+s33)/Yt)^2 + (s23^2 - s22 s33)/S23^2
///                                  + s12^2/S12^2 + s13^2/S13^2
///   matrix compression:            ((s22+s33)/(2 S23))^2 + ((Yc/(2 S23))^2 - 1)(s22+s33)/Yc
///                                  + (s23^2 - s22 s33)/S23^2 + s12^2/S12^2 + s13^2/S13^2
/// (alpha in [0, 1], 0 by default as in Abaqus: Hashin-Rotem's fibre
/// tension; 1: Hashin 1980). Which of the two fibre and two matrix modes is
/// active is decided by the signs of the undamaged stress C0 eps. Each
/// mode's index is measured by its ray scaling f: the factor by which the
/// stress lies beyond the surface along its ray (f = sqrt(index) for the
/// homogeneous ones), so that f = 1 at onset and f is linear in the strain
/// for a fixed damage.
///
/// Softening: linear in f from the onset to f_f = 2 G_f / (l_c e0), e0 the
/// mode's elastic energy product at onset (the sum of s_c^2 / E_c over its
/// components: fibre 11 and, with alpha, 12 and 13; matrix 22, 33 and the
/// shears), l_c the element's band width of the mode (the Hoffman law's)
/// and G_f the fibre or matrix fracture energy: d = f_f (f - 1) / (f (f_f -
/// 1)), irreversible (the largest reached). In each pure mode this is the
/// bilinear law sigma = (1 - d) E eps of strength X and final strain 2 G_f
/// / (X l_c): the energy dissipated per unit band area to failure is G_f
/// (tests/unit/test_hashin.cpp). The damaged stiffness is unilateral, a
/// compliance with the Poisson terms kept and each normal compliance
/// switched on the sign of its own component of the (damaged) stress:
/// 1/E1 divided by 1 - d_ft when sigma11 >= 0, else by 1 - d_fc; 1/E2 by
/// 1 - d_mt when sigma22 >= 0, else 1 - d_mc; in 3D 1/E3 likewise on
/// sigma33, separately from E2; the shear moduli times (1 - d_s), d_s = 1 -
/// (1 - d_ft)(1 - d_fc)(1 - d_mt)(1 - d_mc). So a crack opened in matrix
/// tension closes in compression (E2 back) and the other way round. On a
/// fixed damage the strain is then the gradient of the complementary
/// energy W*(sigma) = 1/2 sigma . S0 sigma + sum_i c_i(sign sigma_i)
/// sigma_i^2 / 2, c_i = (1 / (1 - d_i) - 1) / E_i >= 0: convex, and C1
/// across each switching surface sigma_i = 0 (the switching term and its
/// derivative vanish there; the Poisson terms do not switch), so the
/// stress is a single-valued, continuous function of the strain deriving
/// from the stored energy W = 1/2 sigma . eps, and no strain path creates
/// energy (test_hashin EnergyConsistentOnAnyPath*, ElasticOnAFixedDamage*).
/// The signs are those of the stress that results (the unique consistent
/// choice, W* being strictly convex): from the signs of the undamaged
/// stress, the components whose sign disagrees are flipped and the stress
/// recomputed (all 2^n choices tried should the flips cycle). Abaqus' form
/// switches E2 and E3 together on the sign of s22 + s33, which is not C1: a
/// point damaged in matrix tension that turns compressive with s22 and s33
/// of opposite signs gets E2, E3 back at a non-zero strain and its energy
/// jumps (one 3D point, e33 = -0.004 held, e22 to 1.6 times its onset
/// strain and back into compression: 23% of the work done on it created).
/// The onset and growth of damage stay those of the active modes of the
/// criteria (matrix mode by the sign of s22 + s33 in 3D), each mode with
/// its own variable and G_f; the effective stress divides each normal
/// component by 1 - the damage of its own sign. The effective stress is
/// taken with the step's own damage (a fixed point), so that a uniaxial
/// stress follows its bilinear law whatever the step. The dissipation the
/// law books is the energy its stiffness loss releases, W(d_old, eps) -
/// W(d_new, eps), by the trapezoidal rule over the step's strain path (the
/// mean of that loss at the previous and the current strain; the step of
/// the onset takes its current strain alone): non-negative, since W*
/// only grows with the damage, so W(d, eps) only decreases, and second
/// order in the step like the work the solver books (test_hashin
/// EnergyConsistentOnAnyPath*: work = stored + booked to 2.1e-6 of the
/// work). In a pure mode it sums to G_f / l_c to failure
/// (the area of the bilinear law); after damage of another mode it is less
/// (the stiffness that mode took is not released twice).
///
/// Crack formation (as with Hoffman): the mode of the point is that of its
/// first onset (fibre or matrix; the larger f when both start in one step,
/// matrix on a tie); the point fails (no stress, MaterialState::failed = 1)
/// when the damage of a mode reaches 1; its inelastic strain is eps - C0^-1
/// sigma; its softening fraction is its largest damage. Per point the
/// history holds, per mode (ft, fc, mt, mc), e0 (0 before onset) and d.

#include "element/section.h"
#include "io/toml_reader.h"
#include "material/law.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace fdem::material
{

struct HashinLaw
{
  static constexpr const char* name = "hashin";
  /// The modes, in the order of the history.
  enum Mode : int
  {
    fibre_tension = 0,
    fibre_compression = 1,
    matrix_tension = 2,
    matrix_compression = 3
  };
  /// History slots of mode m: e0 at 2 m, d at 2 m + 1; then the strain of
  /// the previous update (N components, for the dissipation).
  static constexpr int modes_history = 8;

  /// fracture_energy_fibre, fracture_energy_matrix (as Hoffman) and alpha
  /// (0 to 1, default 0) into sf.parameters[0].
  static void read(const io::TableReader& f, element::SectionFailure& sf);
  /// Positive strengths (Zt, Zc absent or equal to Yt, Yc: the matrix
  /// modes take a transversely isotropic ply), alpha in [0, 1].
  static std::string problem(const element::SectionFailure& sf);

  /// A section's data for N stress components (3: plane stress [11, 22,
  /// 12]; 6: 3D [11, 22, 33, 12, 23, 13]), material axes.
  template <int N> struct Data
  {
    double Xt = 0, Xc = 0, Yt = 0, Yc = 0, S12 = 0, S23 = 0, S13 = 0, alpha = 0;
    double Gf_fibre = 0, Gf_matrix = 0;
    double C0[N * N] = {}; ///< undamaged stiffness
    double S0[N * N] = {}; ///< its inverse
    double R[N * N] = {};  ///< a global-axes stress to material axes
  };

  /// The ray scaling f of mode m at the effective stress s (N components).
  template <int N> static double index(const Data<N>& d, Mode m, const double* s);
  /// The damaged stress sigma = C_d eps of fixed normal damages dn (one
  /// per normal component: 1/E_i divided by 1 - dn[i]) and shear damage ds.
  template <int N>
  static void damaged_stress(const Data<N>& d, const double* dn, double ds, const double* eps,
                             double* sig);
  /// The unilateral damaged stress of the mode damages dm[4] (ft, fc, mt,
  /// mc): each normal component takes the damage of the sign of its own
  /// component of the resulting stress (the consistent signs).
  template <int N>
  static void unilateral_stress(const Data<N>& d, const double* dm, const double* eps, double* sig);
  /// One step of a point (see material/law.h).
  template <int N>
  static PointUpdate update(const Data<N>& d, const double lc[2], const double* eps, PointState p,
                            double* sig);
  template <int N> static bool may_onset(const Data<N>& d, const double* s_global);
  static double softening(const double* h);

  /// The law in N stress components with the ply axes Axes (material/law.h).
  template <int N, class Axes> struct Dim
  {
    using Data = HashinLaw::Data<N>;
    static constexpr int history = modes_history + N;
    static Data make(const element::SectionFailure& sf, const Axes& ax);
    static bool may_onset(const Data& d, const double* s) { return HashinLaw::may_onset(d, s); }
    static PointUpdate update(const Data& d, const Axes&, const double lc[2], const double* eps,
                              PointState p, double* sig)
    {
      return HashinLaw::update(d, lc, eps, p, sig);
    }
    static double softening(const Data&, const double* h) { return HashinLaw::softening(h); }
    /// The damage is kept (the band width enters the next steps).
    static void rebanded(const Data&, const double*, std::uint8_t, double*) {}
  };
  using PlaneStress = Dim<3, PlyAxes2D>;
  using Solid = Dim<6, PlyAxes3D>;
};

template <>
HashinLaw::PlaneStress::Data HashinLaw::PlaneStress::make(const element::SectionFailure& sf,
                                                          const PlyAxes2D& ax);
template <>
HashinLaw::Solid::Data HashinLaw::Solid::make(const element::SectionFailure& sf,
                                              const PlyAxes3D& ax);

// ---------------------------------------------------------------------------
// Implementation (inline: the element kernels call it at every point).
// ---------------------------------------------------------------------------
namespace hashin_detail
{
/// The components of a stress of N components, 3D order.
struct Components
{
  double s11, s22, s33, s12, s23, s13;
};
template <int N> inline Components components(const double* s)
{
  if constexpr (N == 3)
    return {s[0], s[1], 0.0, s[2], 0.0, 0.0};
  else
    return {s[0], s[1], s[2], s[3], s[4], s[5]};
}
/// The number of normal components.
template <int N> constexpr int normals = N == 3 ? 2 : 3;
/// out = M v, M row-major N x N.
template <int N> inline void mul(const double* M, const double* v, double* out)
{
  for (int i = 0; i < N; ++i)
  {
    double t = 0;
    for (int j = 0; j < N; ++j)
      t += M[N * i + j] * v[j];
    out[i] = t;
  }
}
/// The active fibre and matrix modes of a stress: by their signs.
template <int N> inline void active_modes(const double* s, int& fibre, int& matrix)
{
  fibre = s[0] >= 0 ? 0 : 1;
  matrix = (normals<N> == 3 ? s[1] + s[2] : s[1]) >= 0 ? 2 : 3;
}
} // namespace hashin_detail

template <int N> inline double HashinLaw::index(const Data<N>& d, Mode m, const double* s)
{
  const auto c = hashin_detail::components<N>(s);
  const double shear_l = c.s12 * c.s12 / (d.S12 * d.S12) + c.s13 * c.s13 / (d.S13 * d.S13);
  const double tr = c.s22 + c.s33;
  const double shear_t = (c.s23 * c.s23 - c.s22 * c.s33) / (d.S23 * d.S23);
  double q = 0, l = 0;
  switch (m)
  {
  case fibre_tension:
    q = c.s11 * c.s11 / (d.Xt * d.Xt) + d.alpha * shear_l;
    break;
  case fibre_compression:
    q = c.s11 * c.s11 / (d.Xc * d.Xc);
    break;
  case matrix_tension:
    q = tr * tr / (d.Yt * d.Yt) + shear_t + shear_l;
    break;
  case matrix_compression:
  {
    const double r = d.Yc / (2 * d.S23);
    q = tr * tr / (4 * d.S23 * d.S23) + shear_t + shear_l;
    l = (r * r - 1) * tr / d.Yc;
    break;
  }
  }
  // f with f^2 q' ... : the root of q t^2 + l t = 1 is t = 1 / f,
  // f = (l + sqrt(l^2 + 4 q)) / 2 (no real root: no onset on this ray).
  const double disc = l * l + 4 * q;
  if (!(disc > 0))
    return 0.0;
  const double sq = std::sqrt(disc);
  const double f = l >= 0 ? 0.5 * (l + sq) : 2 * q / (sq - l);
  return f > 0 ? f : 0.0;
}

template <int N>
inline void HashinLaw::damaged_stress(const Data<N>& d, const double* dn, double ds,
                                      const double* eps, double* sig)
{
  constexpr int NN = hashin_detail::normals<N>;
  // Normal block: (Sdiag + A Soff) sigma_n = A eps_n, A = diag(1 - dn):
  // the compliance with its diagonal divided by A.
  double a[NN], M[NN][NN], b[NN];
  for (int i = 0; i < NN; ++i)
    a[i] = 1 - dn[i];
  for (int i = 0; i < NN; ++i)
  {
    for (int j = 0; j < NN; ++j)
      M[i][j] = i == j ? d.S0[N * i + j] : a[i] * d.S0[N * i + j];
    b[i] = a[i] * eps[i];
  }
  if constexpr (NN == 2)
  {
    const double det = M[0][0] * M[1][1] - M[0][1] * M[1][0];
    sig[0] = (M[1][1] * b[0] - M[0][1] * b[1]) / det;
    sig[1] = (M[0][0] * b[1] - M[1][0] * b[0]) / det;
  }
  else
  {
    const double c00 = M[1][1] * M[2][2] - M[1][2] * M[2][1];
    const double c01 = M[1][2] * M[2][0] - M[1][0] * M[2][2];
    const double c02 = M[1][0] * M[2][1] - M[1][1] * M[2][0];
    const double det = M[0][0] * c00 + M[0][1] * c01 + M[0][2] * c02;
    const double c10 = M[0][2] * M[2][1] - M[0][1] * M[2][2];
    const double c11 = M[0][0] * M[2][2] - M[0][2] * M[2][0];
    const double c12 = M[0][1] * M[2][0] - M[0][0] * M[2][1];
    const double c20 = M[0][1] * M[1][2] - M[0][2] * M[1][1];
    const double c21 = M[0][2] * M[1][0] - M[0][0] * M[1][2];
    const double c22 = M[0][0] * M[1][1] - M[0][1] * M[1][0];
    sig[0] = (c00 * b[0] + c10 * b[1] + c20 * b[2]) / det;
    sig[1] = (c01 * b[0] + c11 * b[1] + c21 * b[2]) / det;
    sig[2] = (c02 * b[0] + c12 * b[1] + c22 * b[2]) / det;
  }
  for (int i = NN; i < N; ++i)
    sig[i] = (1 - ds) * d.C0[N * i + i] * eps[i];
}

template <int N>
inline void HashinLaw::unilateral_stress(const Data<N>& d, const double* dm, const double* eps,
                                         double* sig)
{
  constexpr int NN = hashin_detail::normals<N>;
  const double ds = 1 - (1 - dm[0]) * (1 - dm[1]) * (1 - dm[2]) * (1 - dm[3]);
  // Component i's damages in tension and compression.
  double dt[NN], dc[NN];
  for (int i = 0; i < NN; ++i)
    dt[i] = i == 0 ? dm[fibre_tension] : dm[matrix_tension],
    dc[i] = i == 0 ? dm[fibre_compression] : dm[matrix_compression];
  // The signs: a guess from the undamaged stress, then the components whose
  // sign disagrees with the stress that results are flipped. The stress is
  // the gradient of a strictly convex complementary energy, so exactly one
  // consistent choice exists (up to components at zero, where both give
  // the same stress); should the flips cycle, all choices are tried.
  double s0[N];
  hashin_detail::mul<N>(d.C0, eps, s0);
  bool tension[NN];
  for (int i = 0; i < NN; ++i)
    tension[i] = s0[i] >= 0;
  auto solve = [&](const bool* t, double* out)
  {
    double dn[NN];
    for (int i = 0; i < NN; ++i)
      dn[i] = t[i] ? dt[i] : dc[i];
    damaged_stress<N>(d, dn, ds, eps, out);
    // The violation of the choice (0: consistent).
    double v = 0;
    for (int i = 0; i < NN; ++i)
      if (dt[i] != dc[i] && (t[i] ? out[i] < 0 : out[i] > 0))
        v += std::abs(out[i]);
    return v;
  };
  for (int it = 0; it <= NN; ++it)
  {
    if (solve(tension, sig) == 0)
      return;
    for (int i = 0; i < NN; ++i)
      if (dt[i] != dc[i])
        tension[i] = sig[i] >= 0;
  }
  double best = -1, trial[N];
  bool t[NN], t_best[NN] = {};
  for (int c = 0; c < (1 << NN); ++c)
  {
    for (int i = 0; i < NN; ++i)
      t[i] = (c >> i) & 1;
    const double v = solve(t, trial);
    if (best < 0 || v < best)
      best = v, std::copy(t, t + NN, t_best);
    if (v == 0)
      break;
  }
  solve(t_best, sig);
}

template <int N>
inline PointUpdate HashinLaw::update(const Data<N>& d, const double lc[2], const double* eps,
                                     PointState p, double* sig)
{
  constexpr int NN = hashin_detail::normals<N>;
  PointUpdate u;
  double* h = p.history;
  // The active modes: by the signs of the undamaged stress.
  double s0[N];
  hashin_detail::mul<N>(d.C0, eps, s0);
  int af = 0, am = 0;
  hashin_detail::active_modes<N>(s0, af, am);
  const Mode mf = static_cast<Mode>(af), mm = static_cast<Mode>(am);
  const Mode active[2] = {mf, mm};
  // The stress at the strain e for damages dm[4] (all zero: the
  // undamaged C0 e): unilateral, each normal component with the damage of
  // the sign of its own stress component.
  auto stress_at = [&](const double* dm, const double* e, double* out)
  {
    if (dm[0] == 0 && dm[1] == 0 && dm[2] == 0 && dm[3] == 0)
    {
      hashin_detail::mul<N>(d.C0, e, out);
      return;
    }
    unilateral_stress<N>(d, dm, e, out);
  };
  auto stress = [&](const double* dm, double* out) { stress_at(dm, eps, out); };
  auto energy = [&](const double* s, const double* e)
  {
    double w = 0;
    for (int i = 0; i < N; ++i)
      w += 0.5 * s[i] * e[i];
    return w;
  };
  const double d_old[4] = {h[1], h[3], h[5], h[7]};
  double s_old[N];
  stress(d_old, s_old);
  const double psi_old = energy(s_old, eps);
  // The damage of the step: d = max(d_old, g(f(s_eff(d)))), the effective
  // stress taken with the step's own damage (a fixed point, reached in a
  // few iterations: the damage moves the effective stress only through
  // the Poisson terms), so that a uniaxial stress meets its strength and
  // its softening line exactly whatever the step. Onset: e0, the mode's
  // energy product on the surface along this ray.
  double dn[4] = {d_old[0], d_old[1], d_old[2], d_old[3]}, e0[4] = {h[0], h[2], h[4], h[6]};
  double f_onset[2] = {0, 0};
  double s_it[N];
  std::copy(s_old, s_old + N, s_it);
  for (int it = 0; it < 30; ++it)
  {
    // The effective stress: each normal component divided by 1 - the
    // damage of its own sign (that of its stiffness), the shears by 1 - d_s.
    const double ds = 1 - (1 - dn[0]) * (1 - dn[1]) * (1 - dn[2]) * (1 - dn[3]);
    double se[N];
    for (int i = 0; i < N; ++i)
    {
      const double di = i >= NN  ? ds
                        : i == 0 ? (s_it[i] >= 0 ? dn[fibre_tension] : dn[fibre_compression])
                                 : (s_it[i] >= 0 ? dn[matrix_tension] : dn[matrix_compression]);
      se[i] = s_it[i] / (1 - di);
    }
    double next[4] = {dn[0], dn[1], dn[2], dn[3]};
    for (int k = 0; k < 2; ++k)
    {
      const Mode m = active[k];
      const bool fibre = k == 0;
      const double f = index<N>(d, m, se);
      if (h[2 * m] == 0)
      {
        f_onset[k] = 0;
        if (!(f >= 1))
        {
          e0[m] = 0;
          next[m] = 0;
          continue;
        }
        // The mode's energy product on the surface (this ray).
        double e = 0;
        for (int i = 0; i < N; ++i)
        {
          const bool in_mode =
              fibre ? i == 0 || (i >= NN && i != (N == 6 ? 4 : -1) && d.alpha > 0) : i != 0;
          if (in_mode)
            e += (fibre && i >= NN ? d.alpha : 1.0) * se[i] * se[i] * d.S0[N * i + i];
        }
        e0[m] = e / (f * f) > 0 ? e / (f * f) : 1e-300;
        f_onset[k] = f;
      }
      const double ff = 2 * (fibre ? d.Gf_fibre : d.Gf_matrix) / (lc[fibre ? 0 : 1] * e0[m]);
      double g = 0;
      if (!(ff > 1) || f >= ff)
        g = 1; // beyond the final strain (or a band too wide: no softening branch)
      else if (f > 1)
        g = ff * (f - 1) / (f * (ff - 1));
      next[m] = std::max(d_old[m], g);
    }
    const bool same = next[0] == dn[0] && next[1] == dn[1] && next[2] == dn[2] && next[3] == dn[3];
    std::copy(next, next + 4, dn);
    if (same || dn[mf] >= 1 || dn[mm] >= 1)
      break; // (only an active mode grows: it is the one that reaches 1)
    stress(dn, s_it);
  }
  for (int m = 0; m < 4; ++m)
  {
    h[2 * m] = e0[m];
    h[2 * m + 1] = dn[m];
  }
  const bool onset_step = p.mode == 0;
  if (p.mode == 0 && (f_onset[0] > 0 || f_onset[1] > 0))
    p.mode = static_cast<std::uint8_t>(f_onset[0] > f_onset[1] ? FailureMode::fibre
                                                               : FailureMode::matrix);
  const bool grew = dn[0] > d_old[0] || dn[1] > d_old[1] || dn[2] > d_old[2] || dn[3] > d_old[3];
  u.inelastic = grew;
  // The dissipation: the energy the stiffness loss releases, by the
  // trapezoidal rule over the step's strain path (the previous strain in
  // the history; the step of the onset takes its final strain): second
  // order in the step, as the work the solver books.
  const bool failed = dn[mf] >= 1 || dn[mm] >= 1;
  double* e_prev = h + modes_history;
  double diss = 0;
  if (grew)
  {
    double s_new[N];
    if (failed)
      std::fill(s_new, s_new + N, 0.0);
    else
      stress(dn, s_new);
    diss = psi_old - energy(s_new, eps);
    if (!onset_step)
    {
      // The same loss at the previous strain.
      double sp_old[N], sp_new[N];
      stress_at(d_old, e_prev, sp_old);
      if (failed)
        std::fill(sp_new, sp_new + N, 0.0);
      else
        stress_at(dn, e_prev, sp_new);
      diss = 0.5 * diss + 0.5 * (energy(sp_old, e_prev) - energy(sp_new, e_prev));
    }
    diss = std::max(0.0, diss);
  }
  std::copy(eps, eps + N, e_prev);
  if (failed)
  {
    // Failed: the point carries no stress; the dissipation holds the energy
    // it had (nothing is released beyond it).
    u.failed = true;
    u.dissipation = diss;
    u.trial_energy = diss;
    for (int i = 0; i < N; ++i)
      sig[i] = 0, p.strain[i] = eps[i];
    return u;
  }
  if (grew)
    stress(dn, sig);
  else
    std::copy(s_old, s_old + N, sig);
  const double psi = energy(sig, eps);
  u.energy = psi;
  u.dissipation = diss;
  // The inelastic strain eps - C0^-1 sigma.
  const bool virgin = dn[0] == 0 && dn[1] == 0 && dn[2] == 0 && dn[3] == 0;
  double elastic[N];
  hashin_detail::mul<N>(d.S0, sig, elastic);
  for (int i = 0; i < N; ++i)
    p.strain[i] = virgin ? 0.0 : eps[i] - elastic[i];
  return u;
}

template <int N> inline bool HashinLaw::may_onset(const Data<N>& d, const double* sg)
{
  double s[N];
  hashin_detail::mul<N>(d.R, sg, s);
  int af = 0, am = 0;
  hashin_detail::active_modes<N>(s, af, am);
  const Mode mf = static_cast<Mode>(af), mm = static_cast<Mode>(am);
  return index<N>(d, mf, s) >= 1 || index<N>(d, mm, s) >= 1;
}

inline double HashinLaw::softening(const double* h)
{
  return std::max(std::max(h[1], h[3]), std::max(h[5], h[7]));
}

} // namespace fdem::material
