#include "material/hashin.h"

#include "material/hoffman.h"
#include "material/material_library.h"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <utility>

namespace fdem::material
{

void HashinLaw::read(const io::TableReader& f, element::SectionFailure& sf)
{
  sf.Gf_fibre = read_fracture_energy(f, "fracture_energy_fibre");
  sf.Gf_matrix = read_fracture_energy(f, "fracture_energy_matrix");
  sf.parameters[0] =
      f.bounded("alpha", 0.0, 0.0, 1.0, "the weight of the shear in the fibre tension criterion");
}

std::string HashinLaw::problem(const element::SectionFailure& sf)
{
  const Strengths& s = sf.strengths;
  const Strengths c = complete_strengths(s);
  const std::pair<const char*, double> all[] = {{"Xt", c.Xt},  {"Xc", c.Xc},   {"Yt", c.Yt},
                                                {"Yc", c.Yc},  {"S12", c.S12}, {"S13", c.S13},
                                                {"S23", c.S23}};
  for (const auto& [n, v] : all)
    if (!(v > 0) || !std::isfinite(v))
      return fmt::format("strength {} = {:g} must be positive", n, v);
  if ((s.Zt != 0 && s.Zt != s.Yt) || (s.Zc != 0 && s.Zc != s.Yc))
    return fmt::format("Hashin's matrix modes take a transversely isotropic ply: Zt, Zc = {:g}, "
                       "{:g} must equal Yt, Yc = {:g}, {:g} (or be left out)",
                       s.Zt, s.Zc, s.Yt, s.Yc);
  if (!(sf.parameters[0] >= 0 && sf.parameters[0] <= 1))
    return fmt::format("alpha = {:g} must be in [0, 1]", sf.parameters[0]);
  return "";
}

namespace
{
template <int N> HashinLaw::Data<N> common(const element::SectionFailure& sf)
{
  HashinLaw::Data<N> d;
  const Strengths c = complete_strengths(sf.strengths);
  d.Xt = c.Xt, d.Xc = c.Xc, d.Yt = c.Yt, d.Yc = c.Yc;
  d.S12 = c.S12, d.S23 = c.S23, d.S13 = c.S13;
  d.alpha = sf.parameters[0];
  d.Gf_fibre = sf.Gf_fibre, d.Gf_matrix = sf.Gf_matrix;
  return d;
}

template <int N> void set_stiffness(HashinLaw::Data<N>& d, const double* C)
{
  Eigen::Matrix<double, N, N> Cm;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      Cm(i, j) = d.C0[N * i + j] = C[N * i + j];
  const Eigen::Matrix<double, N, N> S = Cm.inverse();
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      d.S0[N * i + j] = S(i, j);
}
} // namespace

template <>
HashinLaw::PlaneStress::Data HashinLaw::PlaneStress::make(const element::SectionFailure& sf,
                                                          const PlyAxes2D& ax)
{
  Data d = common<3>(sf);
  set_stiffness<3>(d, ax.Qm.data());
  // A global stress (xx, yy, xy) to ply axes (11, 22, 12).
  const double cc = ax.c * ax.c, ss = ax.s * ax.s, cs = ax.c * ax.s;
  const double T[9] = {cc, ss, 2 * cs, ss, cc, -2 * cs, -cs, cs, cc - ss};
  std::copy(T, T + 9, d.R);
  return d;
}

template <>
HashinLaw::Solid::Data HashinLaw::Solid::make(const element::SectionFailure& sf,
                                              const PlyAxes3D& ax)
{
  Data d = common<6>(sf);
  set_stiffness<6>(d, ax.Cm.data());
  // The stress in ply axes is Ts sigma_g with Ts = T^-T.
  Eigen::Matrix<double, 6, 6> Tm;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      Tm(i, j) = ax.T[6 * i + j];
  const Eigen::Matrix<double, 6, 6> Ts = Tm.inverse().transpose();
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      d.R[6 * i + j] = Ts(i, j);
  return d;
}

} // namespace fdem::material
