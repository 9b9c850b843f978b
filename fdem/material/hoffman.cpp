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

FailureMode failure_mode_3d(const Hoffman3D& h, const double s[6])
{
  const double total = hoffman_phi_3d(h, s, 1.0) + 1;
  const double fibre = 0.5 * h.P[0] * s[0] * s[0] + h.p[0] * s[0];
  return fibre >= 0.5 * total ? FailureMode::fibre : FailureMode::matrix;
}

// ---------------------------------------------------------------------------
// The return mapping, written once: closest_point_return below is the
// algorithm (residuals and their scaling, Newton by a Schur complement,
// backtracking, the scalar fallback, the safeguards and the failure rules);
// a "space" supplies what depends on the dimension: the criterion and its
// gradient at a stress, the compliance, the inverse of the return matrix
// C^-1 + dl P (block diagonal in material axes) and the stress of the
// return at a multiplier. PlaneStressSpace (3 stresses, 2 normal) and
// SolidSpace (6 stresses, 3 normal) are the two; the plane-stress return is
// the instance of the 3D one with s33 = s23 = s13 = 0, no restart (its
// surface is closed) and no rounding floor.
// ---------------------------------------------------------------------------
namespace
{
/// Energy dissipated per unit volume from kappa = 0 to kappa (sbar linear).
inline double dissipated_to(const Softening& soft, double kappa)
{
  const double k = std::min(kappa, soft.kappa_u);
  return soft.ft * (k - 0.5 * k * k / soft.kappa_u);
}

/// The root of a function phi(dl) that falls monotonically from phi(0) > 0
/// (the criterion along the return path of a fixed surface): bracket by
/// steps x4 from 1e-6, then bisection-safeguarded secant steps (every third
/// a bisection) until |phi| <= tol or the bracket closes. phi is evaluated
/// last at the root returned (its side effect, the stress, is the root's).
template <class Phi> double falling_root(Phi&& phi, double tol)
{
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

/// The first root of g on [k0, k_cap], g(k0) < 0: a scan of 64 equal steps
/// for the first g >= 0, then bisection to 1e-15 ku. False without a sign
/// change.
template <class G> bool first_root(G&& g, double k0, double k_cap, double ku, double& k)
{
  double a = k0, b = a;
  bool bracket = false;
  constexpr int scan = 64;
  for (int i = 1; i <= scan && !bracket; ++i)
  {
    b = k0 + (k_cap - k0) * i / scan;
    if (g(b) >= 0)
      bracket = true;
    else
      a = b;
  }
  if (!bracket)
    return false;
  for (int it = 0; it < 200; ++it)
  {
    const double m = 0.5 * (a + b);
    (g(m) < 0 ? a : b) = m;
    if (b - a <= 1e-15 * ku)
      break;
  }
  k = 0.5 * (a + b);
  return true;
}

/// The criterion at a stress s for the surface sbar, as the return uses it:
/// P s, the gradient n = P s + sbar p, s.p, Phi and s.n, and the rounding
/// floor of Phi in the convergence test.
template <int N> struct Criterion
{
  double Ps[N], n[N];
  double sp, phi, sn, floor;
};

/// Plane stress [s11, s22, s12]: P and C^-1 block diagonal (normal 2x2,
/// shear 1x1).
struct PlaneStressSpace
{
  static constexpr int N = 3, NN = 2;
  static constexpr bool restarts = false;
  HoffmanPlaneStress h;
  double Ci[9] = {}; ///< C^-1, row-major
  double p[NN] = {};

  static void trial(const Stiffness2D& Q, const double ee[3], double tr[3])
  {
    for (int i = 0; i < 3; ++i)
      tr[i] = Q[3 * i] * ee[0] + Q[3 * i + 1] * ee[1] + Q[3 * i + 2] * ee[2];
  }
  static double phi(const HoffmanPlaneStress& h, const double s[3], double sb)
  {
    return hoffman_phi(h, s, sb);
  }
  /// False if Q has normal-shear coupling or is not positive definite.
  static bool make(const HoffmanPlaneStress& h, const Stiffness2D& Q, PlaneStressSpace& out)
  {
    const double qdet = Q[0] * Q[4] - Q[1] * Q[3];
    if (Q[2] != 0 || Q[5] != 0 || Q[6] != 0 || Q[7] != 0 || !(qdet > 0) || !(Q[8] > 0))
      return false;
    const double c11 = Q[4] / qdet, c12 = -Q[1] / qdet, c22 = Q[0] / qdet, c66 = 1 / Q[8];
    out = PlaneStressSpace{h, {c11, c12, 0, c12, c22, 0, 0, 0, c66}, {h.p1, h.p2}};
    return true;
  }

  Criterion<3> criterion(const double s[3], double sb) const
  {
    Criterion<3> k;
    k.Ps[0] = h.P11 * s[0] + h.P12 * s[1];
    k.Ps[1] = h.P12 * s[0] + h.P22 * s[1];
    k.Ps[2] = h.P66 * s[2];
    const double pv[3] = {p[0], p[1], 0.0};
    for (int i = 0; i < 3; ++i)
      k.n[i] = k.Ps[i] + sb * pv[i];
    k.sp = s[0] * pv[0] + s[1] * pv[1];
    k.phi = 0.5 * (s[0] * k.Ps[0] + s[1] * k.Ps[1] + s[2] * k.Ps[2]) + sb * k.sp - sb * sb;
    k.sn = s[0] * k.n[0] + s[1] * k.n[1] + s[2] * k.n[2];
    k.floor = 0;
    return k;
  }
  void compliance_times(const double d[3], double out[3]) const
  {
    out[0] = Ci[0] * d[0] + Ci[1] * d[1];
    out[1] = Ci[1] * d[0] + Ci[4] * d[1];
    out[2] = Ci[8] * d[2];
  }
  static double dot(const double* a, const double* b)
  {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  }
  /// (C^-1 + dl P)^-1.
  struct Inverse
  {
    double i11, i12, i22, i66;
  };
  bool inverse(double dl, Inverse& ai) const
  {
    const double a11 = Ci[0] + dl * h.P11, a12 = Ci[1] + dl * h.P12, a22 = Ci[4] + dl * h.P22,
                 a66 = Ci[8] + dl * h.P66, adet = a11 * a22 - a12 * a12;
    if (!(adet > 0) || !(a66 > 0))
      return false;
    ai = {a22 / adet, -a12 / adet, a11 / adet, 1 / a66};
    return true;
  }
  static void apply(const Inverse& ai, const double* b, double* out)
  {
    out[0] = ai.i11 * b[0] + ai.i12 * b[1];
    out[1] = ai.i12 * b[0] + ai.i22 * b[1];
    out[2] = ai.i66 * b[2];
  }
  /// The stress of the return at multiplier dl for the surface sbar:
  /// (C^-1 + dl P) s = C^-1 s_trial - dl sbar p.
  void stress_at(const double tr[3], double dl, double sb, double s[3]) const
  {
    const double a11 = Ci[0] + dl * h.P11, a12 = Ci[1] + dl * h.P12, a22 = Ci[4] + dl * h.P22;
    const double b0 = Ci[0] * tr[0] + Ci[1] * tr[1] - dl * sb * h.p1;
    const double b1 = Ci[3] * tr[0] + Ci[4] * tr[1] - dl * sb * h.p2;
    const double det = a11 * a22 - a12 * a12;
    s[0] = (a22 * b0 - a12 * b1) / det;
    s[1] = (a11 * b1 - a12 * b0) / det;
    s[2] = Ci[8] * tr[2] / (Ci[8] + dl * h.P66);
  }
  double surface(const double s[3], double sb) const { return hoffman_phi(h, s, sb); }
};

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

/// 3D [s11, s22, s33, s12, s23, s13] in block form: in material axes P
/// and the compliance C^-1 of an orthotropic material are block diagonal
/// (normal 3x3, shear diagonal [12, 23, 13]) and p has normal entries only.
/// The normal block of P is that of the pair form, 1/2 s^T P s = sum c_ij
/// (s_i - s_j)^2 + shear terms, c_ij = -P_ij / 2 (its rows sum to zero), in
/// which Phi and its gradient are evaluated: without the cancellation of
/// the P form near the hydrostatic axis, where the 3D surface is open and
/// reaches stresses far beyond the strengths. A stalled Newton iteration
/// restarts there (see hoffman_return_3d), and |Phi| converges to its
/// rounding floor where that exceeds the tolerance.
struct SolidSpace
{
  static constexpr int N = 6, NN = 3;
  static constexpr bool restarts = true;
  Sym3 Pn;           ///< normal block of P
  double c[3] = {};  ///< pair coefficients c12, c13, c23
  double Ps[3] = {}; ///< shear diagonal of P
  double p[3] = {};  ///< normal entries of p
  Sym3 Cn;           ///< normal block of C^-1
  double cs[3] = {}; ///< shear compliances 1 / G

  static void trial(const Stiffness3D& C, const double ee[6], double tr[6])
  {
    // The full product: the elastic result is right for any C.
    for (int i = 0; i < 6; ++i)
    {
      double t = 0;
      for (int j = 0; j < 6; ++j)
        t += C[6 * i + j] * ee[j];
      tr[i] = t;
    }
  }
  static double phi(const Hoffman3D& h, const double s[6], double sb)
  {
    return hoffman_phi_3d(h, s, sb);
  }
  /// The blocks of h and of C^-1; false if h or C does not have the block
  /// structure (any normal-shear or shear-shear coupling, shear entries in
  /// p, an unsymmetric normal block, a normal block of P whose rows do not
  /// sum to zero) or C is not positive definite.
  static bool make(const Hoffman3D& h, const Stiffness3D& C, SolidSpace& b)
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

  /// The pair form; Phi = q + sbar s.p - sbar^2, s.n = 2 q + sbar s.p, and
  /// the floor 32 ulp of the magnitude of the terms of Phi: on the open
  /// part of the surface the terms are large and cancel (q against sbar
  /// s.p), there it exceeds the tolerance and replaces it; on the bounded
  /// part, as for every plane stress, it is ~1e-14, below the tolerance.
  Criterion<6> criterion(const double s[6], double sb) const
  {
    Criterion<6> k;
    const double d01 = s[0] - s[1], d02 = s[0] - s[2], d12 = s[1] - s[2];
    const double t01 = c[0] * d01, t02 = c[1] * d02, t12 = c[2] * d12;
    k.Ps[0] = 2 * (t01 + t02);
    k.Ps[1] = 2 * (t12 - t01);
    k.Ps[2] = -2 * (t02 + t12);
    const double qn[3] = {t01 * d01, t02 * d02, t12 * d12};
    double q = qn[0] + qn[1] + qn[2];
    k.sp = 0;
    double mag = std::abs(qn[0]) + std::abs(qn[1]) + std::abs(qn[2]) + sb * sb;
    for (int i = 0; i < 3; ++i)
    {
      k.Ps[3 + i] = Ps[i] * s[3 + i];
      const double qs = 0.5 * k.Ps[3 + i] * s[3 + i], ps = p[i] * s[i];
      q += qs;
      k.sp += ps;
      mag += qs + sb * std::abs(ps);
      k.n[i] = k.Ps[i] + sb * p[i];
      k.n[3 + i] = k.Ps[3 + i];
    }
    k.phi = q + sb * k.sp - sb * sb;
    k.sn = 2 * q + sb * k.sp;
    k.floor = 32 * std::numeric_limits<double>::epsilon() * mag;
    return k;
  }
  void compliance_times(const double d[6], double out[6]) const
  {
    mul(Cn, d, out);
    for (int i = 0; i < 3; ++i)
      out[3 + i] = cs[i] * d[3 + i];
  }
  static double dot(const double* a, const double* b)
  {
    double d = 0;
    for (int i = 0; i < 6; ++i)
      d += a[i] * b[i];
    return d;
  }
  /// (C^-1 + dl P)^-1: a 3x3 inverse and three divisions.
  struct Inverse
  {
    Sym3 Ai;
    double as[3];
  };
  bool inverse(double dl, Inverse& ai) const
  {
    if (!spd_inverse(plus(Cn, dl, Pn), ai.Ai))
      return false;
    for (int i = 0; i < 3; ++i)
      ai.as[i] = cs[i] + dl * Ps[i];
    return ai.as[0] > 0 && ai.as[1] > 0 && ai.as[2] > 0;
  }
  static void apply(const Inverse& ai, const double* b, double* out)
  {
    mul(ai.Ai, b, out);
    for (int i = 0; i < 3; ++i)
      out[3 + i] = b[3 + i] / ai.as[i];
  }
  /// (C^-1 + dl P) s = C^-1 s_trial - dl sbar p, blockwise (the normal 3x3
  /// by cofactors: C^-1 + dl P is positive definite for dl >= 0 as P is
  /// positive semi-definite).
  void stress_at(const double tr[6], double dl, double sb, double s[6]) const
  {
    const Sym3 A = plus(Cn, dl, Pn);
    double rhs[3];
    mul(Cn, tr, rhs);
    for (int i = 0; i < 3; ++i)
      rhs[i] -= dl * sb * p[i];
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
      s[3 + i] = cs[i] * tr[3 + i] / (cs[i] + dl * Ps[i]);
  }
  /// Phi(s(dl)) falls monotonically (dPhi/ddl = -n.(C^-1 + dl P)^-1 n); it
  /// becomes negative at a finite dl also where the surface is open (the
  /// hydrostatic axis, along which P vanishes and Phi is linear).
  double surface(const double s[6], double sb) const { return criterion(s, sb).phi; }
};

/// The backward-Euler closest-point return of one material point in the
/// space S (see hoffman.h for the method): eps the total strain, eps_p and
/// kappa the state (updated on success), sig the stress out.
template <class S, class H, class C>
ReturnResult closest_point_return(const H& h, const C& stiffness, const Softening& soft,
                                  const double* eps, double* eps_p, double& kappa_n, double* sig,
                                  const ReturnSettings& settings)
{
  constexpr int N = S::N, NN = S::NN;
  ReturnResult r;
  const double ku = soft.kappa_u;
  if (kappa_n >= ku)
  {
    // Exhausted: no stress; all further strain is crack opening.
    r.failed = true;
    for (int i = 0; i < N; ++i)
      eps_p[i] = eps[i], sig[i] = 0;
    return r;
  }
  double ee[N], tr[N];
  for (int i = 0; i < N; ++i)
    ee[i] = eps[i] - eps_p[i];
  S::trial(stiffness, ee, tr);
  const double sbar_n = 1 - kappa_n / ku;
  const double phi_tr = S::phi(h, tr, sbar_n);
  if (phi_tr <= settings.tolerance)
  {
    for (int i = 0; i < N; ++i)
      sig[i] = tr[i];
    r.residual = std::max(0.0, phi_tr);
    return r;
  }
  r.plastic = true;
  // In material axes an orthotropic stiffness has no normal-shear coupling:
  // the compliance and the return matrices C^-1 + dl P are block diagonal.
  S sp;
  if (!S::make(h, stiffness, sp))
  {
    r.converged = false;
    return r;
  }
  const double* p = sp.p;
  // Unknowns x = (s, lambda, kappa); residuals scaled to O(1):
  //   r_s = [C^-1 (s - s_trial) + lambda n] / e_scale     (n = P s + sbar p)
  //   r_f = Phi(s, sbar(kappa))
  //   r_k = [(kappa - kappa_n) sbar ft - lambda s.n] / (ft e_scale)
  // Converged when all are below the tolerance, r_f below the larger of
  // the tolerance and its rounding floor (Criterion::floor).
  double e_scale = 1e-300;
  for (int i = 0; i < N; ++i)
    e_scale = std::max(e_scale, std::abs(ee[i]));
  const double k_cap = ku * (1 - 1e-9);
  const double inv_e = 1 / e_scale, inv_fe = 1 / (soft.ft * e_scale), inv_ku = 1 / ku;
  const double kn = kappa_n;
  auto residual = [&](const double x[N + 2], double res[N + 2], double& fl)
  {
    const double sb = 1 - x[N + 1] * inv_ku;
    const Criterion<N> k = sp.criterion(x, sb);
    double d[N], cd[N];
    for (int i = 0; i < N; ++i)
      d[i] = x[i] - tr[i];
    sp.compliance_times(d, cd);
    for (int i = 0; i < N; ++i)
      res[i] = (cd[i] + x[N] * k.n[i]) * inv_e;
    res[N] = k.phi;
    res[N + 1] = ((x[N + 1] - kn) * sb * soft.ft - x[N] * k.sn) * inv_fe;
    fl = k.floor;
    double m = 0;
    for (int i = 0; i < N + 2; ++i)
      m += res[i] * res[i];
    return m;
  };
  auto converged_at = [&](const double res[N + 2], double fl)
  {
    double m = std::abs(res[N + 1]);
    for (int i = 0; i < N; ++i)
      m = std::max(m, std::abs(res[i]));
    return m <= settings.tolerance && std::abs(res[N]) <= std::max(settings.tolerance, fl);
  };
  // For a fixed surface sbar: the multiplier dl >= 0 that returns the
  // trial stress onto it, and that stress in s.
  auto multiplier_for = [&](double sb, double* s)
  {
    return falling_root(
        [&](double dl)
        {
          sp.stress_at(tr, dl, sb, s);
          return sp.surface(s, sb);
        },
        settings.tolerance);
  };
  double x[N + 2];
  for (int i = 0; i < N; ++i)
    x[i] = tr[i];
  x[N] = 0.0, x[N + 1] = kn;
  double res[N + 2], floor_f = 0;
  double merit = residual(x, res, floor_f);
  bool done = false, restarted = false;
  // Restart (once, 3D): when the Newton iteration from the trial state
  // stalls, or has not converged in half the iterations (far beyond the
  // surface it can head for the spurious valley of the merit at kappa ->
  // kappa_u), it starts again from the return at fixed kappa = kappa_n (the
  // scalar problem of the fallback), whose stress is on the surface sbar_n.
  auto restart = [&]
  {
    if (!S::restarts || restarted)
      return false;
    restarted = true;
    x[N] = multiplier_for(sbar_n, x);
    x[N + 1] = kn;
    merit = residual(x, res, floor_f);
    return true;
  };
  for (int it = 0; it < settings.max_iterations; ++it)
  {
    r.iterations = it;
    r.residual = std::abs(res[N]);
    if (converged_at(res, floor_f))
    {
      done = true;
      break;
    }
    if (it == settings.max_iterations / 2 && restart())
      continue;
    const double *s = x, dl = x[N], kappa = x[N + 1];
    const double sb = 1 - kappa / ku, dsb = -1 / ku;
    const Criterion<N> k = sp.criterion(s, sb);
    // The Newton step by elimination of the stress (Schur complement):
    //   A ds + n dl' + c dk = -r_s      A = C^-1 + dl P, c = dl sbar' p
    //   n.ds          + e dk = -r_f      e = sbar' (s.p - 2 sbar)
    //   g.ds + m dl'  + q dk = -r_k      g = -dl (2 P s + sbar p), m = -s.n
    // with ds = -A^-1 (r_s + n dl' + c dk) leaves a 2x2 system in (dl',
    // dk). (Residuals unscaled here: res holds the scaled ones.)
    double rs[N];
    for (int i = 0; i < N; ++i)
      rs[i] = res[i] * e_scale;
    const double rf = res[N], rk = res[N + 1] * soft.ft * e_scale;
    typename S::Inverse ai;
    if (!sp.inverse(dl, ai))
    {
      if (restart())
        continue;
      break;
    }
    double c[N], g[N];
    for (int i = 0; i < N; ++i)
    {
      c[i] = i < NN ? dl * dsb * p[i] : 0.0;
      g[i] = i < NN ? -dl * (2 * k.Ps[i] + sb * p[i]) : -dl * 2 * k.Ps[i];
    }
    const double e = dsb * (k.sp - 2 * sb), m = -k.sn;
    const double q = sb * soft.ft + (kappa - kn) * dsb * soft.ft - dl * dsb * k.sp;
    double u[N], v[N], w[N];
    S::apply(ai, k.n, u);
    S::apply(ai, c, v);
    S::apply(ai, rs, w);
    const double s11 = S::dot(k.n, u), s12 = S::dot(k.n, v) - e, s21 = S::dot(g, u) - m,
                 s22 = S::dot(g, v) - q;
    const double b1 = rf - S::dot(k.n, w), b2 = rk - S::dot(g, w);
    const double det = s11 * s22 - s12 * s21;
    if (!(std::abs(det) > 0))
    {
      if (restart())
        continue;
      break;
    }
    double dx[N + 2];
    dx[N] = (b1 * s22 - s12 * b2) / det;
    dx[N + 1] = (s11 * b2 - s21 * b1) / det;
    for (int i = 0; i < N; ++i)
      dx[i] = -(w[i] + u[i] * dx[N] + v[i] * dx[N + 1]);
    // Backtracking on the merit |r|^2, keeping lambda >= 0 and
    // kappa_n <= kappa < kappa_u.
    double alpha = 1;
    bool moved = false;
    for (int ls = 0; ls < 30; ++ls, alpha *= 0.5)
    {
      double xn[N + 2];
      for (int i = 0; i < N + 2; ++i)
        xn[i] = x[i] + alpha * dx[i];
      xn[N] = std::max(xn[N], 0.0);
      xn[N + 1] = std::clamp(xn[N + 1], kn, k_cap);
      double rn[N + 2], fn = 0;
      const double mn = residual(xn, rn, fn);
      if (mn < (1 - 1e-4 * alpha) * merit || (ls == 29 && mn < merit))
      {
        std::copy(xn, xn + N + 2, x);
        std::copy(rn, rn + N + 2, res);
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
    // Fallback, robust for large steps: for a fixed kappa the return is a
    // monotone scalar problem in lambda; the consistency of kappa,
    //   G(kappa) = (kappa - kappa_n) sbar ft - lambda s.n = 0,
    // is negative at kappa_n and again as sbar -> 0: its first root is the
    // return; without one the step exhausts the softening (a snap-back
    // within the step) and the point fails below.
    double sl[N], dl = 0;
    auto G = [&](double kap)
    {
      const double sb = 1 - kap / ku;
      dl = multiplier_for(sb, sl);
      const double sn = sp.criterion(sl, sb).sn;
      return ((kap - kn) * sb * soft.ft - dl * sn) / (soft.ft * e_scale);
    };
    double kap = 0;
    if (first_root(G, kn, k_cap, ku, kap))
    {
      G(kap);
      for (int i = 0; i < N; ++i)
        x[i] = sl[i];
      x[N] = dl, x[N + 1] = kap;
      residual(x, res, floor_f);
      done = std::abs(res[N]) <= 1e3 * std::max(settings.tolerance, floor_f);
      r.iterations = settings.max_iterations;
      r.residual = std::abs(res[N]);
    }
    else
      x[N + 1] = ku; // no return with kappa < kappa_u: fails below
  }
  const double kappa = x[N + 1];
  // No state on the surface with kappa < kappa_u (the iterate is pinned at
  // kappa_u), or no convergence within the last 5% of the strength, where
  // the shrinking surface makes the system ill-conditioned: the step
  // exhausts the softening and the point fails (a crack), the rest of its
  // fracture energy dissipated at once.
  if (kappa >= ku * (1 - 1e-6) || (!done && 1 - kappa / ku < 0.05))
  {
    r.failed = true;
    r.converged = true;
    r.dissipation = dissipated_to(soft, ku) - dissipated_to(soft, kn);
    kappa_n = ku;
    for (int i = 0; i < N; ++i)
      eps_p[i] = eps[i], sig[i] = 0;
    return r;
  }
  if (!done)
  {
    r.converged = false;
    return r;
  }
  // eps_p += dl n at the converged state.
  const Criterion<N> k = sp.criterion(x, 1 - kappa / ku);
  for (int i = 0; i < N; ++i)
    eps_p[i] += x[N] * k.n[i];
  r.dissipation = dissipated_to(soft, kappa) - dissipated_to(soft, kn);
  kappa_n = kappa;
  for (int i = 0; i < N; ++i)
    sig[i] = x[i];
  return r;
}
} // namespace

ReturnResult hoffman_return(const HoffmanPlaneStress& h, const Stiffness2D& Q,
                            const Softening& soft, const double eps[3], PlasticState& st,
                            double sig[3], const ReturnSettings& settings)
{
  return closest_point_return<PlaneStressSpace>(h, Q, soft, eps, st.eps_p, st.kappa, sig, settings);
}

ReturnResult hoffman_return_3d(const Hoffman3D& h, const Stiffness3D& C, const Softening& soft,
                               const double eps[6], PlasticState3D& st, double sig[6],
                               const ReturnSettings& settings)
{
  return closest_point_return<SolidSpace>(h, C, soft, eps, st.eps_p, st.kappa, sig, settings);
}

} // namespace fdem::material
