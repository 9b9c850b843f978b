#include "material/hoffman.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace fdem::material
{

Strengths complete_strengths(const Strengths& s)
{
  Strengths c = s;
  if (c.Zt == 0)
    c.Zt = c.Yt;
  if (c.Zc == 0)
    c.Zc = c.Yc;
  if (c.S13 == 0)
    c.S13 = c.S12;
  if (c.S23 == 0)
    c.S23 = c.S12;
  return c;
}

namespace
{
struct PairCoefficients
{
  double c12, c13, c23;
};

PairCoefficients pair_coefficients(const Strengths& s)
{
  const double x = 1 / (s.Xt * s.Xc), y = 1 / (s.Yt * s.Yc), z = 1 / (s.Zt * s.Zc);
  return {0.5 * (x + y - z), 0.5 * (x + z - y), 0.5 * (y + z - x)};
}
} // namespace

std::string hoffman_problem(const Strengths& in)
{
  const Strengths s = complete_strengths(in);
  const std::pair<const char*, double> all[] = {{"Xt", s.Xt},   {"Xc", s.Xc},   {"Yt", s.Yt},
                                                {"Yc", s.Yc},   {"Zt", s.Zt},   {"Zc", s.Zc},
                                                {"S12", s.S12}, {"S13", s.S13}, {"S23", s.S23}};
  for (const auto& [name, v] : all)
    if (!(v > 0) || !std::isfinite(v))
      return fmt::format("strength {} = {:g} must be positive", name, v);
  // The quadratic part of the normal stresses, sum c_ij (s_i - s_j)^2, has
  // the eigenvalue 0 (hydrostatic stress) and two more whose product is
  // 12 M and sum 4 T: it is positive semi-definite iff T >= 0 and M >= 0,
  // and the plane-stress surface is closed (bounded) iff M > 0.
  const auto [c12, c13, c23] = pair_coefficients(s);
  const double T = c12 + c13 + c23, M = c12 * c13 + c12 * c23 + c13 * c23;
  if (!(T > 0) || !(M > 0))
  {
    const double tr = 4 * T, disc = std::sqrt(std::max(0.0, tr * tr - 48 * M));
    return fmt::format("the Hoffman surface is not convex and closed: its quadratic part has the "
                       "eigenvalue {:.4g} (c12 c13 + c12 c23 + c13 c23 = {:.4g} must be positive; "
                       "Zt, Zc default to Yt, Yc)",
                       0.5 * (tr - disc), M);
  }
  return "";
}

Hoffman3D hoffman_3d(const Strengths& in)
{
  const Strengths s = complete_strengths(in);
  const auto [c12, c13, c23] = pair_coefficients(s);
  Hoffman3D h;
  auto P = [&h](int i, int j) -> double& { return h.P[6 * i + j]; };
  P(0, 0) = 2 * (c12 + c13);
  P(1, 1) = 2 * (c12 + c23);
  P(2, 2) = 2 * (c13 + c23);
  P(0, 1) = P(1, 0) = -2 * c12;
  P(0, 2) = P(2, 0) = -2 * c13;
  P(1, 2) = P(2, 1) = -2 * c23;
  P(3, 3) = 2 / (s.S12 * s.S12);
  P(4, 4) = 2 / (s.S23 * s.S23);
  P(5, 5) = 2 / (s.S13 * s.S13);
  h.p = {1 / s.Xt - 1 / s.Xc, 1 / s.Yt - 1 / s.Yc, 1 / s.Zt - 1 / s.Zc, 0, 0, 0};
  return h;
}

double hoffman_index_3d(const Hoffman3D& h, const std::array<double, 6>& s)
{
  double q = 0, l = 0;
  for (int i = 0; i < 6; ++i)
  {
    l += h.p[i] * s[i];
    for (int j = 0; j < 6; ++j)
      q += s[i] * h.P[6 * i + j] * s[j];
  }
  return 0.5 * q + l - 1;
}

HoffmanPlaneStress hoffman_plane_stress(const Strengths& in)
{
  const auto h3 = hoffman_3d(in);
  HoffmanPlaneStress h;
  h.P11 = h3.P[0];
  h.P12 = h3.P[1];
  h.P22 = h3.P[7];
  h.P66 = h3.P[21];
  h.p1 = h3.p[0];
  h.p2 = h3.p[1];
  return h;
}

namespace
{
inline void P_times(const HoffmanPlaneStress& h, const double s[3], double out[3])
{
  out[0] = h.P11 * s[0] + h.P12 * s[1];
  out[1] = h.P12 * s[0] + h.P22 * s[1];
  out[2] = h.P66 * s[2];
}
} // namespace

double max_band_width(const ElasticMaterial& m, const Strengths& s, FailureMode mode, double Gf)
{
  if (mode == FailureMode::fibre)
    return max_band_width(m.E1, Gf, std::max(s.Xt, s.Xc));
  return std::min(max_band_width(m.E2, Gf, std::max(s.Yt, s.Yc)), max_band_width(m.G12, Gf, s.S12));
}

FailureMode failure_mode(const HoffmanPlaneStress& h, const double s[3])
{
  const double total = hoffman_phi(h, s, 1.0) + 1;
  const double fibre = 0.5 * h.P11 * s[0] * s[0] + h.p1 * s[0];
  return fibre >= 0.5 * total ? FailureMode::fibre : FailureMode::matrix;
}

namespace
{
/// Energy dissipated per unit volume from kappa = 0 to kappa (sbar linear).
inline double dissipated_to(const Softening& soft, double kappa)
{
  const double k = std::min(kappa, soft.kappa_u);
  return soft.ft * (k - 0.5 * k * k / soft.kappa_u);
}

/// The stress of the return at multiplier dl for the surface sbar:
/// (C^-1 + dl P) s = C^-1 s_trial - dl sbar p, with C^-1 and P block
/// diagonal (normal 2x2, shear 1x1; Ci row-major 3x3).
void stress_at(const HoffmanPlaneStress& h, const double Ci[9], const double tr[3], double dl,
               double sb, double s[3])
{
  const double a11 = Ci[0] + dl * h.P11, a12 = Ci[1] + dl * h.P12, a22 = Ci[4] + dl * h.P22;
  const double b0 = Ci[0] * tr[0] + Ci[1] * tr[1] - dl * sb * h.p1;
  const double b1 = Ci[3] * tr[0] + Ci[4] * tr[1] - dl * sb * h.p2;
  const double det = a11 * a22 - a12 * a12;
  s[0] = (a22 * b0 - a12 * b1) / det;
  s[1] = (a11 * b1 - a12 * b0) / det;
  s[2] = Ci[8] * tr[2] / (Ci[8] + dl * h.P66);
}

/// For a fixed surface sbar: the multiplier dl >= 0 that returns the trial
/// stress onto it. Phi(s(dl)) falls monotonically from Phi(trial) > 0 to
/// a negative value at the centre of the ellipse: bracket, then
/// bisection-safeguarded secant steps.
double multiplier_for(const HoffmanPlaneStress& h, const double Ci[9], const double tr[3],
                      double sb, double tol, double s[3])
{
  auto phi = [&](double dl)
  {
    stress_at(h, Ci, tr, dl, sb, s);
    return hoffman_phi(h, s, sb);
  };
  double lo = 0, hi = 1e-6, f_lo = phi(0), f_hi = phi(hi);
  while (f_hi > 0 && hi < 1e30)
    lo = hi, f_lo = f_hi, hi *= 4, f_hi = phi(hi);
  double dl = hi;
  for (int it = 0; it < 200; ++it)
  {
    dl = f_lo != f_hi ? lo - f_lo * (hi - lo) / (f_hi - f_lo) : 0.5 * (lo + hi);
    if (!(dl > lo && dl < hi) || it % 3 == 2)
      dl = 0.5 * (lo + hi);
    const double f = phi(dl);
    if (std::abs(f) <= tol || hi - lo <= 1e-15 * hi)
      break;
    (f > 0 ? lo : hi) = dl;
    (f > 0 ? f_lo : f_hi) = f;
  }
  phi(dl);
  return dl;
}
} // namespace

ReturnResult hoffman_return(const HoffmanPlaneStress& h, const Stiffness2D& Q,
                            const Softening& soft, const double eps[3], PlasticState& st,
                            double sig[3], const ReturnSettings& settings)
{
  ReturnResult r;
  const double ku = soft.kappa_u;
  const double ee[3] = {eps[0] - st.eps_p[0], eps[1] - st.eps_p[1], eps[2] - st.eps_p[2]};
  double tr[3];
  for (int i = 0; i < 3; ++i)
    tr[i] = Q[3 * i] * ee[0] + Q[3 * i + 1] * ee[1] + Q[3 * i + 2] * ee[2];
  if (st.kappa >= ku)
  {
    // Exhausted: no stress; all further strain is crack opening.
    r.failed = true;
    for (int i = 0; i < 3; ++i)
      st.eps_p[i] = eps[i], sig[i] = 0;
    return r;
  }
  const double sbar_n = 1 - st.kappa / ku;
  const double phi_tr = hoffman_phi(h, tr, sbar_n);
  if (phi_tr <= settings.tolerance)
  {
    for (int i = 0; i < 3; ++i)
      sig[i] = tr[i];
    r.residual = std::max(0.0, phi_tr);
    return r;
  }
  r.plastic = true;
  // Q in material axes has no normal-shear coupling (orthotropy): the
  // compliance and the return matrices C^-1 + dl P are block diagonal
  // (normal 2x2, shear 1x1).
  const double qdet = Q[0] * Q[4] - Q[1] * Q[3];
  if (Q[2] != 0 || Q[5] != 0 || Q[6] != 0 || Q[7] != 0 || !(qdet > 0) || !(Q[8] > 0))
  {
    r.converged = false;
    return r;
  }
  const double c11 = Q[4] / qdet, c12 = -Q[1] / qdet, c22 = Q[0] / qdet, c66 = 1 / Q[8];
  const double Ci[9] = {c11, c12, 0, c12, c22, 0, 0, 0, c66};
  // Unknowns x = (s11, s22, s12, lambda, kappa); residuals scaled to O(1):
  //   r_s = [C^-1 (s - s_trial) + lambda n] / e_scale     (n = P s + sbar p)
  //   r_f = Phi(s, sbar(kappa))
  //   r_k = [(kappa - kappa_n) sbar ft - lambda s.n] / (ft e_scale)
  const double e_scale = std::max({std::abs(ee[0]), std::abs(ee[1]), std::abs(ee[2]), 1e-300});
  const double pv[3] = {h.p1, h.p2, 0.0};
  const double k_cap = ku * (1 - 1e-9);
  const double inv_e = 1 / e_scale, inv_fe = 1 / (soft.ft * e_scale), inv_ku = 1 / ku;
  auto residual = [&](const double x[5], double res[5])
  {
    const double sb = 1 - x[4] * inv_ku;
    double Ps[3], n[3];
    P_times(h, x, Ps);
    for (int i = 0; i < 3; ++i)
      n[i] = Ps[i] + sb * pv[i];
    const double d0 = x[0] - tr[0], d1 = x[1] - tr[1], d2 = x[2] - tr[2];
    res[0] = (c11 * d0 + c12 * d1 + x[3] * n[0]) * inv_e;
    res[1] = (c12 * d0 + c22 * d1 + x[3] * n[1]) * inv_e;
    res[2] = (c66 * d2 + x[3] * n[2]) * inv_e;
    res[3] = 0.5 * (x[0] * Ps[0] + x[1] * Ps[1] + x[2] * Ps[2]) +
             sb * (x[0] * pv[0] + x[1] * pv[1]) - sb * sb;
    res[4] = ((x[4] - st.kappa) * sb * soft.ft - x[3] * (x[0] * n[0] + x[1] * n[1] + x[2] * n[2])) *
             inv_fe;
    double m = 0;
    for (int i = 0; i < 5; ++i)
      m += res[i] * res[i];
    return m;
  };
  double x[5] = {tr[0], tr[1], tr[2], 0.0, st.kappa};
  double res[5];
  double merit = residual(x, res);
  bool done = false;
  for (int it = 0; it < settings.max_iterations; ++it)
  {
    r.iterations = it;
    r.residual = std::abs(res[3]);
    if (std::max({std::abs(res[0]), std::abs(res[1]), std::abs(res[2]), std::abs(res[3]),
                  std::abs(res[4])}) <= settings.tolerance)
    {
      done = true;
      break;
    }
    const double *s = x, dl = x[3], kappa = x[4];
    const double sb = 1 - kappa / ku, dsb = -1 / ku;
    double Ps[3], n[3];
    P_times(h, s, Ps);
    for (int i = 0; i < 3; ++i)
      n[i] = Ps[i] + sb * pv[i];
    const double sp = s[0] * pv[0] + s[1] * pv[1];
    const double sn = s[0] * n[0] + s[1] * n[1] + s[2] * n[2];
    // The Newton step by elimination of the stress (Schur complement):
    //   A ds + n dl' + c dk = -r_s      A = C^-1 + dl P, c = dl sbar' p
    //   n.ds          + e dk = -r_f      e = sbar' (s.p - 2 sbar)
    //   g.ds + m dl'  + q dk = -r_k      g = -dl (2 P s + sbar p), m = -s.n
    // with ds = -A^-1 (r_s + n dl' + c dk) leaves a 2x2 system in (dl', dk).
    // (Residuals unscaled here: res holds the scaled ones.)
    const double rs[3] = {res[0] * e_scale, res[1] * e_scale, res[2] * e_scale};
    const double rf = res[3], rk = res[4] * soft.ft * e_scale;
    const double a11 = c11 + dl * h.P11, a12 = c12 + dl * h.P12, a22 = c22 + dl * h.P22,
                 a66 = c66 + dl * h.P66, adet = a11 * a22 - a12 * a12;
    if (!(adet > 0) || !(a66 > 0))
      break;
    const double i11 = a22 / adet, i12 = -a12 / adet, i22 = a11 / adet, i66 = 1 / a66;
    auto Ainv = [&](const double* b3, double* out)
    {
      out[0] = i11 * b3[0] + i12 * b3[1];
      out[1] = i12 * b3[0] + i22 * b3[1];
      out[2] = i66 * b3[2];
    };
    const double c[3] = {dl * dsb * pv[0], dl * dsb * pv[1], 0.0};
    const double g[3] = {-dl * (2 * Ps[0] + sb * pv[0]), -dl * (2 * Ps[1] + sb * pv[1]),
                         -dl * 2 * Ps[2]};
    const double e = dsb * (sp - 2 * sb), m = -sn;
    const double q = sb * soft.ft + (kappa - st.kappa) * dsb * soft.ft - dl * dsb * sp;
    double u[3], v[3], w[3];
    Ainv(n, u);
    Ainv(c, v);
    Ainv(rs, w);
    auto dot = [](const double* a3, const double* b3)
    { return a3[0] * b3[0] + a3[1] * b3[1] + a3[2] * b3[2]; };
    const double s11 = dot(n, u), s12 = dot(n, v) - e, s21 = dot(g, u) - m, s22 = dot(g, v) - q;
    const double b1 = rf - dot(n, w), b2 = rk - dot(g, w);
    const double det = s11 * s22 - s12 * s21;
    if (!(std::abs(det) > 0))
      break;
    double dx[5];
    dx[3] = (b1 * s22 - s12 * b2) / det;
    dx[4] = (s11 * b2 - s21 * b1) / det;
    for (int i = 0; i < 3; ++i)
      dx[i] = -(w[i] + u[i] * dx[3] + v[i] * dx[4]);
    // Backtracking on the merit |r|^2, keeping lambda >= 0 and
    // kappa_n <= kappa < kappa_u.
    double alpha = 1;
    bool moved = false;
    for (int ls = 0; ls < 30; ++ls, alpha *= 0.5)
    {
      double xn[5];
      for (int i = 0; i < 5; ++i)
        xn[i] = x[i] + alpha * dx[i];
      xn[3] = std::max(xn[3], 0.0);
      xn[4] = std::clamp(xn[4], st.kappa, k_cap);
      double rn[5];
      const double mn = residual(xn, rn);
      if (mn < (1 - 1e-4 * alpha) * merit || (ls == 29 && mn < merit))
      {
        std::copy(xn, xn + 5, x);
        std::copy(rn, rn + 5, res);
        merit = mn;
        moved = true;
        break;
      }
    }
    if (!moved)
      break;
  }
  if (!done)
  {
    // Fallback, robust for large steps: for a fixed kappa the return is a
    // monotone scalar problem in lambda; the consistency of kappa,
    //   G(kappa) = (kappa - kappa_n) sbar ft - lambda s.n = 0,
    // is negative at kappa_n and again as sbar -> 0: its first root is the
    // return; without one the step exhausts the softening (a snap-back
    // within the step) and the point fails below.
    double sl[3];
    auto G = [&](double k, double& dl_out)
    {
      const double sb = 1 - k / ku;
      dl_out = multiplier_for(h, Ci, tr, sb, settings.tolerance, sl);
      double Ps[3];
      P_times(h, sl, Ps);
      const double sn = sl[0] * (Ps[0] + sb * pv[0]) + sl[1] * (Ps[1] + sb * pv[1]) + sl[2] * Ps[2];
      return ((k - st.kappa) * sb * soft.ft - dl_out * sn) / (soft.ft * e_scale);
    };
    double dl_tmp = 0, a = st.kappa, ga = G(a, dl_tmp), b = a, gb = ga;
    bool bracket = false;
    constexpr int scan = 64;
    for (int i = 1; i <= scan && !bracket; ++i)
    {
      b = st.kappa + (k_cap - st.kappa) * i / scan;
      gb = G(b, dl_tmp);
      if (gb >= 0)
        bracket = true;
      else
        a = b, ga = gb;
    }
    if (bracket)
    {
      for (int it = 0; it < 200; ++it)
      {
        const double m = 0.5 * (a + b);
        const double gm = G(m, dl_tmp);
        (gm < 0 ? a : b) = m;
        (gm < 0 ? ga : gb) = gm;
        if (b - a <= 1e-15 * ku)
          break;
      }
      const double k = 0.5 * (a + b);
      const double dl = [&]
      {
        double d = 0;
        G(k, d);
        return d;
      }();
      x[0] = sl[0], x[1] = sl[1], x[2] = sl[2], x[3] = dl, x[4] = k;
      residual(x, res);
      done = std::abs(res[3]) <= 1e3 * settings.tolerance;
      r.iterations = settings.max_iterations;
    }
    else
      x[4] = ku; // no return with kappa < kappa_u: fails below
  }
  const double kappa = x[4];
  // No state on the surface with kappa < kappa_u (the iterate is pinned at
  // kappa_u), or no convergence within the last 5% of the strength, where
  // the shrinking surface makes the system ill-conditioned: the step
  // exhausts the softening and the point fails (a crack), the rest of its
  // fracture energy dissipated at once.
  if (kappa >= ku * (1 - 1e-6) || (!done && 1 - kappa / ku < 0.05))
  {
    {
      r.failed = true;
      r.converged = true;
      r.dissipation = dissipated_to(soft, ku) - dissipated_to(soft, st.kappa);
      st.kappa = ku;
      for (int i = 0; i < 3; ++i)
        st.eps_p[i] = eps[i], sig[i] = 0;
      return r;
    }
  }
  const double dl = x[3];
  const double* s = x;
  if (!done)
  {
    r.converged = false;
    return r;
  }
  // eps_p += dl n at the converged state.
  {
    const double sb = 1 - kappa / ku;
    double Ps[3];
    P_times(h, s, Ps);
    for (int i = 0; i < 3; ++i)
      st.eps_p[i] += dl * (Ps[i] + sb * pv[i]);
  }
  r.dissipation = dissipated_to(soft, kappa) - dissipated_to(soft, st.kappa);
  st.kappa = kappa;
  for (int i = 0; i < 3; ++i)
    sig[i] = s[i];
  return r;
}

FailureMode failure_mode_3d(const Hoffman3D& h, const double s[6])
{
  const double total = hoffman_phi_3d(h, s, 1.0) + 1;
  const double fibre = 0.5 * h.P[0] * s[0] * s[0] + h.p[0] * s[0];
  return fibre >= 0.5 * total ? FailureMode::fibre : FailureMode::matrix;
}

namespace
{
/// A symmetric 3x3 matrix [[a00, a01, a02], [a01, a11, a12], [a02, a12, a22]].
struct Sym3
{
  double a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0;
};

inline void mul(const Sym3& a, const double v[3], double out[3])
{
  out[0] = a.a00 * v[0] + a.a01 * v[1] + a.a02 * v[2];
  out[1] = a.a01 * v[0] + a.a11 * v[1] + a.a12 * v[2];
  out[2] = a.a02 * v[0] + a.a12 * v[1] + a.a22 * v[2];
}

/// a + t b.
inline Sym3 plus(const Sym3& a, double t, const Sym3& b)
{
  return {a.a00 + t * b.a00, a.a01 + t * b.a01, a.a02 + t * b.a02,
          a.a11 + t * b.a11, a.a12 + t * b.a12, a.a22 + t * b.a22};
}

/// The inverse of a symmetric positive definite 3x3 (cofactors); false,
/// inv untouched, if a is not positive definite (Sylvester's criterion on
/// the leading minors).
inline bool spd_inverse(const Sym3& a, Sym3& inv)
{
  const double m00 = a.a11 * a.a22 - a.a12 * a.a12;
  const double m01 = a.a02 * a.a12 - a.a01 * a.a22;
  const double m02 = a.a01 * a.a12 - a.a02 * a.a11;
  const double minor2 = a.a00 * a.a11 - a.a01 * a.a01;
  const double det = a.a00 * m00 + a.a01 * m01 + a.a02 * m02;
  if (!(a.a00 > 0) || !(minor2 > 0) || !(det > 0))
    return false;
  const double id = 1 / det;
  inv = {m00 * id,
         m01 * id,
         m02 * id,
         (a.a00 * a.a22 - a.a02 * a.a02) * id,
         (a.a01 * a.a02 - a.a00 * a.a12) * id,
         minor2 * id};
  return true;
}

/// The 3D return's data in block form: in material axes P and the
/// compliance C^-1 of an orthotropic material are block diagonal (normal
/// 3x3, shear diagonal [12, 23, 13]) and p has normal entries only. The
/// normal block of P is that of the pair form, 1/2 s^T P s = sum c_ij (s_i
/// - s_j)^2 + shear terms, c_ij = -P_ij / 2 (its rows sum to zero), in which
/// Phi and its gradient are evaluated: without the cancellation of the P
/// form near the hydrostatic axis, where the 3D surface is open and
/// reaches stresses far beyond the strengths.
struct Blocks3D
{
  Sym3 Pn;           ///< normal block of P
  double c[3] = {};  ///< pair coefficients c12, c13, c23
  double Ps[3] = {}; ///< shear diagonal of P
  double p[3] = {};  ///< normal entries of p
  Sym3 Cn;           ///< normal block of C^-1
  double cs[3] = {}; ///< shear compliances 1 / G
};

/// The blocks of h and of C^-1; false if h or C does not have the block
/// structure (any normal-shear or shear-shear coupling, shear entries in
/// p, an unsymmetric normal block, a normal block of P whose rows do not
/// sum to zero) or C is not positive definite.
bool blocks_3d(const Hoffman3D& h, const Stiffness3D& C, Blocks3D& b)
{
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      if ((i < 3) != (j < 3) || (i >= 3 && i != j))
        if (C[6 * i + j] != 0 || h.P[6 * i + j] != 0)
          return false;
  if (h.p[3] != 0 || h.p[4] != 0 || h.p[5] != 0)
    return false;
  for (const auto& [i, j] : {std::pair{0, 1}, std::pair{0, 2}, std::pair{1, 2}})
  {
    const double scale = std::abs(C[7 * i]) + std::abs(C[7 * j]);
    if (!(std::abs(C[6 * i + j] - C[6 * j + i]) <= 1e-12 * scale) ||
        h.P[6 * i + j] != h.P[6 * j + i])
      return false;
  }
  for (int i = 0; i < 3; ++i)
  {
    const double* row = &h.P[6 * i];
    if (!(std::abs(row[0] + row[1] + row[2]) <=
          1e-12 * (std::abs(row[0]) + std::abs(row[1]) + std::abs(row[2]))))
      return false;
  }
  b.Pn = {h.P[0], h.P[1], h.P[2], h.P[7], h.P[8], h.P[14]};
  b.c[0] = -0.5 * h.P[1], b.c[1] = -0.5 * h.P[2], b.c[2] = -0.5 * h.P[8];
  const Sym3 Cnn = {C[0], C[1], C[2], C[7], C[8], C[14]};
  if (!spd_inverse(Cnn, b.Cn))
    return false;
  for (int i = 0; i < 3; ++i)
  {
    const double G = C[21 + 7 * i];
    if (!(G > 0))
      return false;
    b.cs[i] = 1 / G;
    b.Ps[i] = h.P[21 + 7 * i];
    b.p[i] = h.p[i];
  }
  return true;
}

/// The criterion at a 3D stress in the pair form: P s, the gradient n =
/// P s + sbar p, q = 1/2 s^T P s and s.p; Phi = q + sbar s.p - sbar^2 and
/// s.n = 2 q + sbar s.p. mag bounds the terms of Phi for the rounding
/// floor of the convergence test.
struct Criterion3D
{
  double Ps[6], n[6];
  double q, sp, mag;
  double phi(double sb) const { return q + sb * sp - sb * sb; }
  double sn(double sb) const { return 2 * q + sb * sp; }
};

inline Criterion3D criterion_3d(const Blocks3D& b, const double s[6], double sb)
{
  Criterion3D k;
  const double d01 = s[0] - s[1], d02 = s[0] - s[2], d12 = s[1] - s[2];
  const double t01 = b.c[0] * d01, t02 = b.c[1] * d02, t12 = b.c[2] * d12;
  k.Ps[0] = 2 * (t01 + t02);
  k.Ps[1] = 2 * (t12 - t01);
  k.Ps[2] = -2 * (t02 + t12);
  const double qn[3] = {t01 * d01, t02 * d02, t12 * d12};
  k.q = qn[0] + qn[1] + qn[2];
  k.sp = 0;
  k.mag = std::abs(qn[0]) + std::abs(qn[1]) + std::abs(qn[2]) + sb * sb;
  for (int i = 0; i < 3; ++i)
  {
    k.Ps[3 + i] = b.Ps[i] * s[3 + i];
    const double qs = 0.5 * k.Ps[3 + i] * s[3 + i], ps = b.p[i] * s[i];
    k.q += qs;
    k.sp += ps;
    k.mag += qs + sb * std::abs(ps);
    k.n[i] = k.Ps[i] + sb * b.p[i];
    k.n[3 + i] = k.Ps[3 + i];
  }
  return k;
}

/// The rounding floor of Phi in the convergence test: 32 ulp of the
/// magnitude of its terms. On the open part of the surface the terms are
/// large and cancel (q against sbar s.p): there it exceeds the tolerance
/// and replaces it; on the bounded part, as for every plane stress, it is
/// ~1e-14, below the tolerance.
inline double phi_floor(const Criterion3D& k)
{
  return 32 * std::numeric_limits<double>::epsilon() * k.mag;
}

/// The 3D counterpart of stress_at: (C^-1 + dl P) s = C^-1 s_trial -
/// dl sbar p, blockwise (the normal 3x3 by cofactors: C^-1 + dl P is
/// positive definite for dl >= 0 as P is positive semi-definite).
void stress_at_3d(const Blocks3D& b, const double tr[6], double dl, double sb, double s[6])
{
  const Sym3 A = plus(b.Cn, dl, b.Pn);
  double rhs[3];
  mul(b.Cn, tr, rhs);
  for (int i = 0; i < 3; ++i)
    rhs[i] -= dl * sb * b.p[i];
  const double m00 = A.a11 * A.a22 - A.a12 * A.a12;
  const double m01 = A.a02 * A.a12 - A.a01 * A.a22;
  const double m02 = A.a01 * A.a12 - A.a02 * A.a11;
  const double m11 = A.a00 * A.a22 - A.a02 * A.a02;
  const double m12 = A.a01 * A.a02 - A.a00 * A.a12;
  const double m22 = A.a00 * A.a11 - A.a01 * A.a01;
  const double det = A.a00 * m00 + A.a01 * m01 + A.a02 * m02;
  s[0] = (m00 * rhs[0] + m01 * rhs[1] + m02 * rhs[2]) / det;
  s[1] = (m01 * rhs[0] + m11 * rhs[1] + m12 * rhs[2]) / det;
  s[2] = (m02 * rhs[0] + m12 * rhs[1] + m22 * rhs[2]) / det;
  for (int i = 0; i < 3; ++i)
    s[3 + i] = b.cs[i] * tr[3 + i] / (b.cs[i] + dl * b.Ps[i]);
}

/// The 3D counterpart of multiplier_for: for a fixed surface sbar, the
/// multiplier dl >= 0 that returns the trial stress onto it. Phi(s(dl))
/// falls monotonically (dPhi/ddl = -n.(C^-1 + dl P)^-1 n); it becomes
/// negative at a finite dl also where the surface is open (the
/// hydrostatic axis, along which P vanishes and Phi is linear): bracket,
/// then bisection-safeguarded secant steps.
double multiplier_for_3d(const Blocks3D& b, const double tr[6], double sb, double tol, double s[6])
{
  auto phi = [&](double dl)
  {
    stress_at_3d(b, tr, dl, sb, s);
    return criterion_3d(b, s, sb).phi(sb);
  };
  double lo = 0, hi = 1e-6, f_lo = phi(0), f_hi = phi(hi);
  while (f_hi > 0 && hi < 1e30)
    lo = hi, f_lo = f_hi, hi *= 4, f_hi = phi(hi);
  double dl = hi;
  for (int it = 0; it < 200; ++it)
  {
    dl = f_lo != f_hi ? lo - f_lo * (hi - lo) / (f_hi - f_lo) : 0.5 * (lo + hi);
    if (!(dl > lo && dl < hi) || it % 3 == 2)
      dl = 0.5 * (lo + hi);
    const double f = phi(dl);
    if (std::abs(f) <= tol || hi - lo <= 1e-15 * hi)
      break;
    (f > 0 ? lo : hi) = dl;
    (f > 0 ? f_lo : f_hi) = f;
  }
  phi(dl);
  return dl;
}
} // namespace

ReturnResult hoffman_return_3d(const Hoffman3D& h, const Stiffness3D& C, const Softening& soft,
                               const double eps[6], PlasticState3D& st, double sig[6],
                               const ReturnSettings& settings)
{
  ReturnResult r;
  const double ku = soft.kappa_u;
  if (st.kappa >= ku)
  {
    // Exhausted: no stress; all further strain is crack opening.
    r.failed = true;
    for (int i = 0; i < 6; ++i)
      st.eps_p[i] = eps[i], sig[i] = 0;
    return r;
  }
  double ee[6], tr[6];
  for (int i = 0; i < 6; ++i)
    ee[i] = eps[i] - st.eps_p[i];
  // The full product: the elastic result is right for any C.
  for (int i = 0; i < 6; ++i)
  {
    double t = 0;
    for (int j = 0; j < 6; ++j)
      t += C[6 * i + j] * ee[j];
    tr[i] = t;
  }
  const double sbar_n = 1 - st.kappa / ku;
  const double phi_tr = hoffman_phi_3d(h, tr, sbar_n);
  if (phi_tr <= settings.tolerance)
  {
    for (int i = 0; i < 6; ++i)
      sig[i] = tr[i];
    r.residual = std::max(0.0, phi_tr);
    return r;
  }
  r.plastic = true;
  // C^-1 and P are block diagonal in material axes (normal 3x3, shear
  // diagonal), and so is the return matrix C^-1 + dl P.
  Blocks3D b;
  if (!blocks_3d(h, C, b))
  {
    r.converged = false;
    return r;
  }
  // Unknowns x = (s11, s22, s33, s12, s23, s13, lambda, kappa); residuals
  // scaled to O(1) as in plane stress:
  //   r_s = [C^-1 (s - s_trial) + lambda n] / e_scale     (n = P s + sbar p)
  //   r_f = Phi(s, sbar(kappa))
  //   r_k = [(kappa - kappa_n) sbar ft - lambda s.n] / (ft e_scale)
  // Converged when all are below the tolerance, r_f below the larger of
  // the tolerance and its rounding floor (phi_floor).
  double e_scale = 1e-300;
  for (int i = 0; i < 6; ++i)
    e_scale = std::max(e_scale, std::abs(ee[i]));
  const double k_cap = ku * (1 - 1e-9);
  const double inv_e = 1 / e_scale, inv_fe = 1 / (soft.ft * e_scale), inv_ku = 1 / ku;
  auto residual = [&](const double x[8], double res[8], double* fl = nullptr)
  {
    const double sb = 1 - x[7] * inv_ku;
    const Criterion3D k = criterion_3d(b, x, sb);
    double d[6], cd[3];
    for (int i = 0; i < 6; ++i)
      d[i] = x[i] - tr[i];
    mul(b.Cn, d, cd);
    for (int i = 0; i < 3; ++i)
    {
      res[i] = (cd[i] + x[6] * k.n[i]) * inv_e;
      res[3 + i] = (b.cs[i] * d[3 + i] + x[6] * k.n[3 + i]) * inv_e;
    }
    res[6] = k.phi(sb);
    res[7] = ((x[7] - st.kappa) * sb * soft.ft - x[6] * k.sn(sb)) * inv_fe;
    if (fl)
      *fl = phi_floor(k);
    double m = 0;
    for (int i = 0; i < 8; ++i)
      m += res[i] * res[i];
    return m;
  };
  auto dot6 = [](const double* a6, const double* b6)
  {
    double d = 0;
    for (int i = 0; i < 6; ++i)
      d += a6[i] * b6[i];
    return d;
  };
  auto converged_at = [&](const double res[8], double fl)
  {
    double m = std::abs(res[7]);
    for (int i = 0; i < 6; ++i)
      m = std::max(m, std::abs(res[i]));
    return m <= settings.tolerance && std::abs(res[6]) <= std::max(settings.tolerance, fl);
  };
  double x[8] = {tr[0], tr[1], tr[2], tr[3], tr[4], tr[5], 0.0, st.kappa};
  double res[8], floor_f = 0;
  double merit = residual(x, res, &floor_f);
  bool done = false, restarted = false;
  // Restart (once): when the Newton iteration from the trial state stalls,
  // or has not converged in half the iterations (far beyond the surface it
  // can head for the spurious valley of the merit at kappa -> kappa_u),
  // it starts again from the return at fixed kappa = kappa_n (the scalar
  // problem of the fallback), whose stress is on the surface sbar_n.
  auto restart = [&]
  {
    if (restarted)
      return false;
    restarted = true;
    x[6] = multiplier_for_3d(b, tr, sbar_n, settings.tolerance, x);
    x[7] = st.kappa;
    merit = residual(x, res, &floor_f);
    return true;
  };
  for (int it = 0; it < settings.max_iterations; ++it)
  {
    r.iterations = it;
    r.residual = std::abs(res[6]);
    if (converged_at(res, floor_f))
    {
      done = true;
      break;
    }
    if (it == settings.max_iterations / 2 && restart())
      continue;
    const double *s = x, dl = x[6], kappa = x[7];
    const double sb = 1 - kappa / ku, dsb = -1 / ku;
    const Criterion3D k = criterion_3d(b, s, sb);
    const double sp = k.sp, sn = k.sn(sb);
    // The Newton step by elimination of the stress (Schur complement), as
    // in plane stress:
    //   A ds + n dl' + c dk = -r_s      A = C^-1 + dl P, c = dl sbar' p
    //   n.ds          + e dk = -r_f      e = sbar' (s.p - 2 sbar)
    //   g.ds + m dl'  + q dk = -r_k      g = -dl (2 P s + sbar p), m = -s.n
    // with ds = -A^-1 (r_s + n dl' + c dk) leaves a 2x2 system in (dl',
    // dk); A^-1 is a 3x3 inverse and three divisions. (Residuals unscaled
    // here: res holds the scaled ones.)
    double rs[6];
    for (int i = 0; i < 6; ++i)
      rs[i] = res[i] * e_scale;
    const double rf = res[6], rk = res[7] * soft.ft * e_scale;
    Sym3 Ai;
    if (!spd_inverse(plus(b.Cn, dl, b.Pn), Ai))
    {
      if (restart())
        continue;
      break;
    }
    double as[3];
    for (int i = 0; i < 3; ++i)
      as[i] = b.cs[i] + dl * b.Ps[i];
    if (!(as[0] > 0) || !(as[1] > 0) || !(as[2] > 0))
    {
      if (restart())
        continue;
      break;
    }
    auto Ainv = [&](const double* b6, double* out)
    {
      mul(Ai, b6, out);
      for (int i = 0; i < 3; ++i)
        out[3 + i] = b6[3 + i] / as[i];
    };
    const double c[6] = {dl * dsb * b.p[0], dl * dsb * b.p[1], dl * dsb * b.p[2], 0, 0, 0};
    double g[6];
    for (int i = 0; i < 3; ++i)
    {
      g[i] = -dl * (2 * k.Ps[i] + sb * b.p[i]);
      g[3 + i] = -dl * 2 * k.Ps[3 + i];
    }
    const double e = dsb * (sp - 2 * sb), m = -sn;
    const double q = sb * soft.ft + (kappa - st.kappa) * dsb * soft.ft - dl * dsb * sp;
    double u[6], v[6], w[6];
    Ainv(k.n, u);
    Ainv(c, v);
    Ainv(rs, w);
    const double s11 = dot6(k.n, u), s12 = dot6(k.n, v) - e, s21 = dot6(g, u) - m,
                 s22 = dot6(g, v) - q;
    const double b1 = rf - dot6(k.n, w), b2 = rk - dot6(g, w);
    const double det = s11 * s22 - s12 * s21;
    if (!(std::abs(det) > 0))
    {
      if (restart())
        continue;
      break;
    }
    double dx[8];
    dx[6] = (b1 * s22 - s12 * b2) / det;
    dx[7] = (s11 * b2 - s21 * b1) / det;
    for (int i = 0; i < 6; ++i)
      dx[i] = -(w[i] + u[i] * dx[6] + v[i] * dx[7]);
    // Backtracking on the merit |r|^2, keeping lambda >= 0 and
    // kappa_n <= kappa < kappa_u.
    double alpha = 1;
    bool moved = false;
    for (int ls = 0; ls < 30; ++ls, alpha *= 0.5)
    {
      double xn[8];
      for (int i = 0; i < 8; ++i)
        xn[i] = x[i] + alpha * dx[i];
      xn[6] = std::max(xn[6], 0.0);
      xn[7] = std::clamp(xn[7], st.kappa, k_cap);
      double rn[8], fn = 0;
      const double mn = residual(xn, rn, &fn);
      if (mn < (1 - 1e-4 * alpha) * merit || (ls == 29 && mn < merit))
      {
        std::copy(xn, xn + 8, x);
        std::copy(rn, rn + 8, res);
        merit = mn, floor_f = fn;
        moved = true;
        break;
      }
    }
    if (!moved)
    {
      if (restart())
        continue;
      break;
    }
  }
  if (!done)
  {
    // Fallback, as in plane stress: for a fixed kappa the return is a
    // monotone scalar problem in lambda; the consistency of kappa,
    //   G(kappa) = (kappa - kappa_n) sbar ft - lambda s.n = 0,
    // is negative at kappa_n and again as sbar -> 0: its first root is the
    // return; without one the step exhausts the softening (a snap-back
    // within the step) and the point fails below.
    double sl[6];
    auto G = [&](double kap, double& dl_out)
    {
      const double sb = 1 - kap / ku;
      dl_out = multiplier_for_3d(b, tr, sb, settings.tolerance, sl);
      const double sn = criterion_3d(b, sl, sb).sn(sb);
      return ((kap - st.kappa) * sb * soft.ft - dl_out * sn) / (soft.ft * e_scale);
    };
    double dl_tmp = 0, a = st.kappa, bk = a;
    bool bracket = false;
    constexpr int scan = 64;
    for (int i = 1; i <= scan && !bracket; ++i)
    {
      bk = st.kappa + (k_cap - st.kappa) * i / scan;
      if (G(bk, dl_tmp) >= 0)
        bracket = true;
      else
        a = bk;
    }
    if (bracket)
    {
      for (int it = 0; it < 200; ++it)
      {
        const double mid = 0.5 * (a + bk);
        (G(mid, dl_tmp) < 0 ? a : bk) = mid;
        if (bk - a <= 1e-15 * ku)
          break;
      }
      const double kap = 0.5 * (a + bk);
      double dl = 0;
      G(kap, dl);
      for (int i = 0; i < 6; ++i)
        x[i] = sl[i];
      x[6] = dl, x[7] = kap;
      residual(x, res, &floor_f);
      done = std::abs(res[6]) <= 1e3 * std::max(settings.tolerance, floor_f);
      r.iterations = settings.max_iterations;
      r.residual = std::abs(res[6]);
    }
    else
      x[7] = ku; // no return with kappa < kappa_u: fails below
  }
  const double kappa = x[7];
  // No state on the surface with kappa < kappa_u, or no convergence within
  // the last 5% of the strength: the step exhausts the softening and the
  // point fails (a crack), the rest of its fracture energy dissipated at
  // once (as in plane stress).
  if (kappa >= ku * (1 - 1e-6) || (!done && 1 - kappa / ku < 0.05))
  {
    r.failed = true;
    r.converged = true;
    r.dissipation = dissipated_to(soft, ku) - dissipated_to(soft, st.kappa);
    st.kappa = ku;
    for (int i = 0; i < 6; ++i)
      st.eps_p[i] = eps[i], sig[i] = 0;
    return r;
  }
  if (!done)
  {
    r.converged = false;
    return r;
  }
  // eps_p += dl n at the converged state.
  const Criterion3D k = criterion_3d(b, x, 1 - kappa / ku);
  for (int i = 0; i < 6; ++i)
    st.eps_p[i] += x[6] * k.n[i];
  r.dissipation = dissipated_to(soft, kappa) - dissipated_to(soft, st.kappa);
  st.kappa = kappa;
  for (int i = 0; i < 6; ++i)
    sig[i] = x[i];
  return r;
}

} // namespace fdem::material
