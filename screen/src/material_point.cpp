#include "material_point.h"

#include "material/hoffman.h"

#include <Eigen/Dense>

#include <cmath>

namespace fdem::screen
{
namespace
{
constexpr int kPair[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {1, 2}, {0, 2}};
constexpr int kPlane[3] = {0, 2, 5}; // [xx, zz, xz] in the 6-vector

using M6 = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;

M6 to_m6(const std::array<double, 36>& a)
{
  return Eigen::Map<const M6>(a.data());
}

template <int N>
PointResult return_map_n(const PointLaw& law, const double* eps_in, const PointState& st,
                         PointState& trial, double* sig_out, double* tan_out)
{
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N, Eigen::RowMajor>;
  using VecX = Eigen::Matrix<double, N + 2, 1>;
  using MatX = Eigen::Matrix<double, N + 2, N + 2>;
  const Mat C = Eigen::Map<const Mat>(law.C.data());
  const Vec eps = Eigen::Map<const Vec>(eps_in);
  const Vec ep_n = Eigen::Map<const Vec>(st.eps_p.data());
  const Vec s_tr = C * (eps - ep_n);
  trial = st;
  PointResult res;
  auto write = [&](const Vec& s, const Mat& Ct)
  {
    Eigen::Map<Vec> so(sig_out);
    so = s;
    Eigen::Map<Mat> to(tan_out);
    to = Ct;
  };
  if (!law.plastic)
  {
    write(s_tr, C);
    return res;
  }
  const Mat P = Eigen::Map<const Mat>(law.P.data());
  const Vec p = Eigen::Map<const Vec>(law.p.data());
  const double h = law.h, f = law.f_ref;
  auto phi = [&](const Vec& s, double sbar)
  { return 0.5 * s.dot(P * s) + sbar * s.dot(p) - sbar * sbar; };
  const double sbar_n = 1 + h * st.kappa;
  if (phi(s_tr, sbar_n) <= 0)
  {
    write(s_tr, C);
    return res;
  }
  res.plastic = true;
  const Mat S = Eigen::Map<const Mat>(law.S.data());
  const Vec e_el_tr = eps - ep_n;
  // Unknowns x = [s, dlambda, kappa]; residuals
  //   r1 = S s - (eps - eps_p,n) + dl n,   n = P s + sbar p
  //   r2 = Phi(s, kappa)
  //   r3 = kappa - kappa_n - dl s.n / (sbar f)
  Vec s = s_tr;
  double dl = 0, kappa = st.kappa;
  const double escale = std::max(e_el_tr.norm(), 1e-300);
  MatX J;
  auto residual = [&](const Vec& sv, double dlv, double kv, VecX& r)
  {
    const double sbar = 1 + h * kv;
    const Vec n = P * sv + sbar * p;
    r.template head<N>() = (S * sv - e_el_tr + dlv * n) / escale;
    r(N) = phi(sv, sbar);
    r(N + 1) = (kv - st.kappa - dlv * sv.dot(n) / (sbar * f)) / escale;
  };
  VecX r;
  residual(s, dl, kappa, r);
  bool converged = false;
  for (int it = 0; it < 50; ++it)
  {
    res.iterations = it + 1;
    const double sbar = 1 + h * kappa;
    const Vec n = P * s + sbar * p;
    const Vec Ps = P * s;
    J.setZero();
    J.template topLeftCorner<N, N>() = (S + dl * P) / escale;
    J.template block<N, 1>(0, N) = n / escale;
    J.template block<N, 1>(0, N + 1) = dl * h * p / escale;
    J.template block<1, N>(N, 0) = n.transpose();
    J(N, N + 1) = h * (s.dot(p) - 2 * sbar);
    J.template block<1, N>(N + 1, 0) = -dl / (sbar * f) * (n + Ps).transpose() / escale;
    J(N + 1, N) = -s.dot(n) / (sbar * f) / escale;
    J(N + 1, N + 1) = (1 + dl * h * s.dot(Ps) / (sbar * sbar * f)) / escale;
    const VecX dx = J.partialPivLu().solve(-r);
    // Backtracking on |r|: the Hoffman surface is open along the
    // hydrostatic axis, so a full step from far away can overshoot.
    double step = 1;
    const double r0 = r.norm();
    Vec s1;
    double dl1 = 0, k1 = 0;
    VecX r1;
    for (int ls = 0; ls < 30; ++ls)
    {
      s1 = s + step * dx.template head<N>();
      dl1 = std::max(0.0, dl + step * dx(N));
      k1 = std::max(st.kappa, kappa + step * dx(N + 1));
      residual(s1, dl1, k1, r1);
      if (r1.norm() < (1 - 1e-4 * step) * r0 || r0 < 1e-13)
        break;
      step *= 0.5;
    }
    s = s1;
    dl = dl1;
    kappa = k1;
    r = r1;
    if (r.norm() < 1e-11)
    {
      converged = true;
      break;
    }
  }
  if (!converged)
  {
    // Fallback, bracketed and therefore robust:
    //  - at a fixed sbar the return is perfectly plastic: s(dl) = (S + dl
    //    P)^-1 (eps - eps_p,n - dl sbar p), and Phi(s(dl), sbar) falls
    //    monotonically along dl (convex surface): bisection with secant
    //    steps on dl;
    //  - kappa solves r(kappa) = kappa - kappa_n - dl s.n / (sbar f) = 0,
    //    negative at kappa_n and positive where the grown surface holds the
    //    trial stress (sbar = its failure index): bisection on kappa.
    auto solve_dl = [&](double sbar, Vec& sv)
    {
      auto g = [&](double dlv)
      {
        sv = (S + dlv * P).partialPivLu().solve(e_el_tr - dlv * sbar * p);
        return phi(sv, sbar);
      };
      double lo = 0, glo = g(0.0);
      if (glo <= 0)
        return 0.0;
      double hi = 1e-9 / std::max(P.norm() * C.norm(), 1e-300), ghi = g(hi);
      for (int k = 0; k < 400 && ghi > 0; ++k)
      {
        lo = hi;
        glo = ghi;
        hi *= 2;
        ghi = g(hi);
      }
      for (int k = 0; k < 200 && hi - lo > 1e-15 * hi; ++k)
      {
        double mid = lo - glo * (hi - lo) / (ghi - glo);
        if (!(mid > lo && mid < hi) || k % 3 == 2)
          mid = 0.5 * (lo + hi);
        const double gm = g(mid);
        if (gm > 0)
        {
          lo = mid;
          glo = gm;
        }
        else
        {
          hi = mid;
          ghi = gm;
        }
        if (std::abs(gm) < 1e-13)
          break;
      }
      const double d = 0.5 * (lo + hi);
      g(d);
      return d;
    };
    Vec sv;
    if (h == 0)
    {
      dl = solve_dl(1.0, sv);
      s = sv;
      kappa = st.kappa + dl * s.dot(P * s + p) / f;
    }
    else
    {
      auto r_of = [&](double kv, double& dlv)
      {
        const double sbar = 1 + h * kv;
        dlv = solve_dl(sbar, sv);
        return kv - st.kappa - dlv * sv.dot(P * sv + sbar * p) / (sbar * f);
      };
      // The failure index of the trial stress at sbar = 1.
      const double q = s_tr.dot(P * s_tr), l = s_tr.dot(p);
      const double fi = 0.5 * (l + std::sqrt(l * l + 2 * std::max(q, 0.0)));
      double klo = st.kappa, khi = std::max(st.kappa, (fi - 1) / h), dlv = 0;
      for (int k = 0; k < 200 && khi - klo > 1e-14 * std::max(1.0, khi); ++k)
      {
        const double km = 0.5 * (klo + khi);
        if (r_of(km, dlv) < 0)
          klo = km;
        else
          khi = km;
      }
      kappa = 0.5 * (klo + khi);
      r_of(kappa, dl);
      s = sv;
    }
    VecX rf;
    residual(s, dl, kappa, rf);
    converged = rf.norm() < 1e-8;
    res.iterations += 1000;
  }
  res.converged = converged;
  if (!converged)
  {
    write(s_tr, C);
    return res;
  }
  // Consistent tangent: d r / d eps = [-I / escale; 0; 0], so
  // d s / d eps = (J^-1)_{ss} / escale.
  {
    const double sbar = 1 + h * kappa;
    const Vec n = P * s + sbar * p;
    const Vec Ps = P * s;
    J.setZero();
    J.template topLeftCorner<N, N>() = S + dl * P;
    J.template block<N, 1>(0, N) = n;
    J.template block<N, 1>(0, N + 1) = dl * h * p;
    J.template block<1, N>(N, 0) = n.transpose();
    J(N, N + 1) = h * (s.dot(p) - 2 * sbar);
    J.template block<1, N>(N + 1, 0) = -dl / (sbar * f) * (n + Ps).transpose();
    J(N + 1, N) = -s.dot(n) / (sbar * f);
    J(N + 1, N + 1) = 1 + dl * h * s.dot(Ps) / (sbar * sbar * f);
    const MatX Jinv = J.inverse();
    Mat Ct = Jinv.template topLeftCorner<N, N>();
    Ct = 0.5 * (Ct + Ct.transpose()).eval(); // symmetric up to rounding for h = 0
    write(s, Ct);
    const Vec ep = ep_n + dl * n;
    for (int i = 0; i < N; ++i)
      trial.eps_p[static_cast<std::size_t>(i)] = ep(i);
    trial.kappa = kappa;
  }
  return res;
}

} // namespace

std::array<double, 36> stress_rotation_about_z(double angle_deg)
{
  const double a = angle_deg * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  const double R[3][3] = {{c, s, 0}, {-s, c, 0}, {0, 0, 1}};
  std::array<double, 36> T{};
  for (int A = 0; A < 6; ++A)
    for (int B = 0; B < 6; ++B)
    {
      const int I = kPair[A][0], J = kPair[A][1], k = kPair[B][0], l = kPair[B][1];
      double v = R[I][k] * R[J][l];
      if (k != l)
        v += R[I][l] * R[J][k];
      T[static_cast<std::size_t>(A * 6 + B)] = v;
    }
  return T;
}

PointLaw make_law(const material::ElasticMaterial& m, double angle_deg, double yield, double H,
                  int n)
{
  PointLaw law;
  law.n = n;
  const M6 Ts = to_m6(stress_rotation_about_z(angle_deg));
  const M6 Te = Ts.inverse().transpose(); // strain rotation to ply axes
  const M6 Cm = to_m6(material::stiffness_3d(m));
  const M6 Cg = Te.transpose() * Cm * Te;
  material::Strengths str;
  if (m.orthotropic)
  {
    str = m.strength;
    law.f_ref = material::complete_strengths(str).Yt;
  }
  else
  {
    str.Xt = str.Xc = str.Yt = str.Yc = str.Zt = str.Zc = yield;
    str.S12 = str.S13 = str.S23 = yield / std::sqrt(3.0);
    law.f_ref = yield;
  }
  const material::Hoffman3D hf = material::hoffman_3d(str);
  const M6 Pg = Ts.transpose() * to_m6(hf.P) * Ts;
  const Eigen::Matrix<double, 6, 1> pg =
      Ts.transpose() * Eigen::Map<const Eigen::Matrix<double, 6, 1>>(hf.p.data());
  law.h = H / law.f_ref;
  if (n == 6)
  {
    Eigen::Map<M6>(law.C.data()) = Cg;
    Eigen::Map<M6>(law.P.data()) = Pg;
    for (int i = 0; i < 6; ++i)
      law.p[static_cast<std::size_t>(i)] = pg(i);
  }
  else
  {
    const M6 Sg = Cg.inverse();
    Eigen::Matrix3d S3, P3;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
      {
        S3(i, j) = Sg(kPlane[i], kPlane[j]);
        P3(i, j) = Pg(kPlane[i], kPlane[j]);
      }
    const Eigen::Matrix3d C3 = S3.inverse();
    for (int i = 0; i < 3; ++i)
    {
      law.p[static_cast<std::size_t>(i)] = pg(kPlane[i]);
      for (int j = 0; j < 3; ++j)
      {
        law.C[static_cast<std::size_t>(i * 3 + j)] = C3(i, j);
        law.P[static_cast<std::size_t>(i * 3 + j)] = P3(i, j);
      }
    }
  }
  // The compliance, once per law rather than once per plastic return.
  if (n == 6)
    Eigen::Map<M6>(law.S.data()) = Eigen::Map<const M6>(law.C.data()).inverse();
  else
  {
    using M3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
    Eigen::Map<M3>(law.S.data()) = Eigen::Map<const M3>(law.C.data()).inverse();
  }
  return law;
}

PointResult return_map(const PointLaw& law, const double* eps, const PointState& st,
                       PointState& trial, double* sig, double* tangent)
{
  if (law.n == 6)
    return return_map_n<6>(law, eps, st, trial, sig, tangent);
  return return_map_n<3>(law, eps, st, trial, sig, tangent);
}

double failure_index(const PointLaw& law, const double* sig)
{
  const int n = law.n;
  double q = 0, l = 0;
  for (int i = 0; i < n; ++i)
  {
    l += law.p[static_cast<std::size_t>(i)] * sig[i];
    for (int j = 0; j < n; ++j)
      q += sig[i] * law.P[static_cast<std::size_t>(i * n + j)] * sig[j];
  }
  q = std::max(q, 0.0);
  const double fi = 0.5 * (l + std::sqrt(l * l + 2 * q));
  return std::max(fi, 0.0);
}

double chang_springer_index(int n, const double* sig, double N, double T)
{
  double sz, t2;
  if (n == 6)
  {
    sz = sig[2];
    t2 = sig[4] * sig[4] + sig[5] * sig[5];
  }
  else
  {
    sz = sig[1];
    t2 = sig[2] * sig[2];
  }
  sz = std::max(sz, 0.0);
  return std::sqrt(sz * sz / (N * N) + t2 / (T * T));
}

double von_mises(int n, const double* s)
{
  if (n == 6)
  {
    const double d01 = s[0] - s[1], d12 = s[1] - s[2], d02 = s[0] - s[2];
    return std::sqrt(0.5 * (d01 * d01 + d12 * d12 + d02 * d02) +
                     3 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5]));
  }
  return std::sqrt(s[0] * s[0] - s[0] * s[1] + s[1] * s[1] + 3 * s[2] * s[2]);
}

} // namespace fdem::screen
