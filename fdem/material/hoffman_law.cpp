#include "material/hoffman_law.h"

#include "material/material_library.h"

#include <Eigen/Dense>

namespace fdem::material
{

void HoffmanLaw::read(const io::TableReader& f, element::SectionFailure& sf)
{
  sf.Gf_fibre = read_fracture_energy(f, "fracture_energy_fibre");
  sf.Gf_matrix = read_fracture_energy(f, "fracture_energy_matrix");
}

std::string HoffmanLaw::problem(const element::SectionFailure& sf)
{
  return hoffman_problem(sf.strengths);
}

HoffmanLaw::Modes HoffmanLaw::modes(const element::SectionFailure& sf)
{
  return {sf.strengths.Xt, sf.strengths.Yt, sf.Gf_fibre, sf.Gf_matrix};
}

HoffmanLaw::PlaneStress::Data HoffmanLaw::PlaneStress::make(const element::SectionFailure& sf,
                                                            const PlyAxes2D& ax)
{
  Data d;
  d.h = hoffman_plane_stress(sf.strengths);
  d.m = modes(sf);
  // T: global stress (xx, yy, xy) to ply axes (11, 22, 12).
  const double cc = ax.c * ax.c, ss = ax.s * ax.s, cs = ax.c * ax.s;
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
  return d;
}

HoffmanLaw::Solid::Data HoffmanLaw::Solid::make(const element::SectionFailure& sf,
                                                const PlyAxes3D& ax)
{
  Data d;
  d.h = hoffman_3d(sf.strengths);
  d.m = modes(sf);
  // The stress in ply axes is Ts sigma_g with Ts = T^-T.
  Eigen::Matrix<double, 6, 6> Tm;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      Tm(i, j) = ax.T[6 * i + j];
  const Eigen::Matrix<double, 6, 6> Ts = Tm.inverse().transpose();
  Eigen::Matrix<double, 6, 6> P;
  Eigen::Matrix<double, 6, 1> pv;
  for (int i = 0; i < 6; ++i)
  {
    pv(i) = d.h.p[i];
    for (int j = 0; j < 6; ++j)
      P(i, j) = d.h.P[6 * i + j];
  }
  const Eigen::Matrix<double, 6, 6> Pg = Ts.transpose() * P * Ts;
  const Eigen::Matrix<double, 6, 1> pg = Ts.transpose() * pv;
  for (int i = 0; i < 6; ++i)
  {
    d.pg[i] = pg(i);
    for (int j = 0; j < 6; ++j)
      d.Pg[6 * i + j] = Pg(i, j);
  }
  return d;
}

} // namespace fdem::material
