#include "element/solid3d.h"

#include "core/error.h"
#include "element/failure_band.h"
#include "element/law_registry.h"
#include "element/law_set.h"
#include "element/solid3d_kernel.h"

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace fdem::element
{

namespace
{

using mesh::CellType;

/// Reference element: integration points, weights, shape functions and
/// their derivatives there.
struct Reference
{
  int npc = 0, ngp = 0;
  std::array<double, 8> w{};
  std::array<std::array<double, 8>, 8> N{};   ///< [gp][node]
  std::array<std::array<double, 24>, 8> dN{}; ///< [gp][3 * node + k]: dN/dxi_k
};

Reference reference(CellType t)
{
  Reference r;
  const double g = 1.0 / std::sqrt(3.0);
  if (t == CellType::tetrahedron4)
  {
    r.npc = 4;
    r.ngp = 1;
    r.w[0] = 1.0 / 6.0;
    r.N[0] = {0.25, 0.25, 0.25, 0.25};
    const double d[4][3] = {{-1, -1, -1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (int a = 0; a < 4; ++a)
      for (int k = 0; k < 3; ++k)
        r.dN[0][3 * a + k] = d[a][k];
  }
  else if (t == CellType::wedge6)
  {
    r.npc = 6;
    r.ngp = 2;
    const double xi = 1.0 / 3.0, eta = 1.0 / 3.0;
    const double L[3] = {1 - xi - eta, xi, eta};
    const double dL[3][2] = {{-1, -1}, {1, 0}, {0, 1}};
    for (int q = 0; q < 2; ++q)
    {
      const double z = q == 0 ? -g : g;
      r.w[q] = 0.5; // triangle area 1/2 times the Gauss weight 1
      for (int a = 0; a < 3; ++a)
        for (int top = 0; top < 2; ++top)
        {
          const double h = top ? 0.5 * (1 + z) : 0.5 * (1 - z);
          const double dh = top ? 0.5 : -0.5;
          const int n = a + 3 * top;
          r.N[q][n] = L[a] * h;
          r.dN[q][3 * n] = dL[a][0] * h;
          r.dN[q][3 * n + 1] = dL[a][1] * h;
          r.dN[q][3 * n + 2] = L[a] * dh;
        }
    }
  }
  else if (t == CellType::hexahedron8)
  {
    r.npc = 8;
    r.ngp = 8;
    const double c[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                            {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
    for (int q = 0; q < 8; ++q)
    {
      const double p[3] = {c[q][0] * g, c[q][1] * g, c[q][2] * g};
      r.w[q] = 1.0;
      for (int a = 0; a < 8; ++a)
      {
        const double f0 = 1 + c[a][0] * p[0], f1 = 1 + c[a][1] * p[1], f2 = 1 + c[a][2] * p[2];
        r.N[q][a] = 0.125 * f0 * f1 * f2;
        r.dN[q][3 * a] = 0.125 * c[a][0] * f1 * f2;
        r.dN[q][3 * a + 1] = 0.125 * f0 * c[a][1] * f2;
        r.dN[q][3 * a + 2] = 0.125 * f0 * f1 * c[a][2];
      }
    }
  }
  return r;
}

const Reference& reference_of(CellType t)
{
  static const Reference tet = reference(CellType::tetrahedron4);
  static const Reference wedge = reference(CellType::wedge6);
  static const Reference hex = reference(CellType::hexahedron8);
  return t == CellType::tetrahedron4 ? tet : t == CellType::wedge6 ? wedge : hex;
}

using solid::add_point_forces;
using solid::first_piola;
using solid::point_gradient;
using solid::strain_from;
using solid::stress_from;

/// Forces of affine wedges (top triangle = bottom triangle translated, so
/// that the Jacobian is constant): per element only grad xi, grad eta,
/// grad zeta and the point weight are stored. With m_a, d_a the mean and
/// half difference of the displacements of the node pair (a, a + 3), the
/// gradient at zeta_q is H_q = H_m + zeta_q H_d, H_m = sum m_a (x) grad L_a
/// + delta (x) grad zeta (delta = mean d_a / ... see docs/design.md) and
/// H_d = sum d_a (x) grad L_a; the nodal forces are assembled from P_+ +
/// P_- and P_+ - P_-. The same two-point rule as the general kernel, in
/// about half the operations and a third of the memory.
template <bool FINITE, bool ENERGY, bool ZALIGNED>
double affine_wedge_forces(std::int32_t e0, std::int32_t e1, const std::int32_t* __restrict conn,
                           const double* __restrict geom, const std::int32_t* __restrict section,
                           const double* __restrict ctab, const double* __restrict u,
                           double* __restrict f)
{
  const double g = 1.0 / std::sqrt(3.0);
  double energy = 0;
  for (std::int32_t e = e0; e < e1; ++e)
  {
    const std::int32_t* n = conn + static_cast<std::size_t>(e) * 6;
    const double* Gp = geom + static_cast<std::size_t>(e) * 10;
    // ZALIGNED: triangles in planes z = const, translated along z (a ply
    // extruded through its thickness): the zero entries are known.
    const double G[10] = {Gp[0],
                          Gp[1],
                          ZALIGNED ? 0.0 : Gp[2],
                          Gp[3],
                          Gp[4],
                          ZALIGNED ? 0.0 : Gp[5],
                          ZALIGNED ? 0.0 : Gp[6],
                          ZALIGNED ? 0.0 : Gp[7],
                          Gp[8],
                          Gp[9]};
    const double* c = ctab + 13 * section[e];
    double m[3][3], d[3][3];
    for (int a = 0; a < 3; ++a)
      for (int i = 0; i < 3; ++i)
      {
        const double ub = u[3 * static_cast<std::size_t>(n[a]) + i];
        const double ut = u[3 * static_cast<std::size_t>(n[a + 3]) + i];
        m[a][i] = 0.5 * (ut + ub);
        d[a][i] = 0.5 * (ut - ub);
      }
    double Hm[3][3], Hd[3][3];
    for (int i = 0; i < 3; ++i)
    {
      const double m1 = m[1][i] - m[0][i], m2 = m[2][i] - m[0][i];
      const double d1 = d[1][i] - d[0][i], d2 = d[2][i] - d[0][i];
      const double dl = (d[0][i] + d[1][i] + d[2][i]) * (1.0 / 3.0);
      if constexpr (ZALIGNED)
      {
        // The known zeros written out (IEEE arithmetic does not let the
        // compiler drop x * 0.0).
        Hm[i][0] = m1 * G[0] + m2 * G[3];
        Hm[i][1] = m1 * G[1] + m2 * G[4];
        Hm[i][2] = dl * G[8];
        Hd[i][0] = d1 * G[0] + d2 * G[3];
        Hd[i][1] = d1 * G[1] + d2 * G[4];
        Hd[i][2] = 0.0;
      }
      else
        for (int j = 0; j < 3; ++j)
        {
          Hm[i][j] = m1 * G[j] + m2 * G[3 + j] + dl * G[6 + j];
          Hd[i][j] = d1 * G[j] + d2 * G[3 + j];
        }
    }
    // A = w (S/2 - g D/2), B = w (S/2 + g D/2) and S with S = P_+ + P_-,
    // D = P_+ - P_- (P at zeta = +g and -g).
    double A[3][3], B[3][3], S2[3][3];
    const double w = G[9];
    if constexpr (!FINITE)
    {
      // Linear: sigma_+- = C (eps_m +- g eps_d), so S = 2 sigma_m and
      // D = 2 g sigma_d; the energy is w (sigma_m : eps_m + g^2 sigma_d : eps_d).
      const double em[6] = {
          Hm[0][0],           Hm[1][1], Hm[2][2], Hm[0][1] + Hm[1][0], Hm[1][2] + Hm[2][1],
          Hm[0][2] + Hm[2][0]};
      const double ed[6] = {
          Hd[0][0],           Hd[1][1], Hd[2][2], Hd[0][1] + Hd[1][0], Hd[1][2] + Hd[2][1],
          Hd[0][2] + Hd[2][0]};
      double sm[6], sd[6];
      stress_from(c, em, sm);
      stress_from(c, ed, sd);
      if constexpr (ENERGY)
      {
        double a = 0, b = 0;
        for (int k = 0; k < 6; ++k)
          a += sm[k] * em[k], b += sd[k] * ed[k];
        energy += w * (a + g * g * b);
      }
      const double Sm[3][3] = {{sm[0], sm[3], sm[5]}, {sm[3], sm[1], sm[4]}, {sm[5], sm[4], sm[2]}};
      const double Sd[3][3] = {{sd[0], sd[3], sd[5]}, {sd[3], sd[1], sd[4]}, {sd[5], sd[4], sd[2]}};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
        {
          A[i][j] = w * (Sm[i][j] - g * g * Sd[i][j]);
          B[i][j] = w * (Sm[i][j] + g * g * Sd[i][j]);
          S2[i][j] = 2 * Sm[i][j];
        }
    }
    else
    {
      double Pq[2][3][3];
      for (int q = 0; q < 2; ++q)
      {
        const double z = q == 0 ? g : -g;
        double H[3][3];
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
            H[i][j] = Hm[i][j] + z * Hd[i][j];
        double E[6];
        strain_from<true>(H, E);
        double S[6];
        stress_from(c, E, S);
        if constexpr (ENERGY)
          energy +=
              0.5 * w *
              (S[0] * E[0] + S[1] * E[1] + S[2] * E[2] + S[3] * E[3] + S[4] * E[4] + S[5] * E[5]);
        first_piola<true>(H, S, 1.0, Pq[q]);
      }
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
        {
          const double Sij = Pq[0][i][j] + Pq[1][i][j], Dij = Pq[0][i][j] - Pq[1][i][j];
          A[i][j] = w * (0.5 * Sij - 0.5 * g * Dij);
          B[i][j] = w * (0.5 * Sij + 0.5 * g * Dij);
          S2[i][j] = Sij;
        }
    }
    // f_bot_a = A grad L_a - w S grad zeta / 6, f_top_a = B grad L_a + w S grad zeta / 6.
    for (int i = 0; i < 3; ++i)
    {
      double cz, Ax, Ay, Bx, By;
      if constexpr (ZALIGNED)
      {
        cz = w * (1.0 / 6.0) * S2[i][2] * G[8];
        Ax = A[i][0] * G[0] + A[i][1] * G[1];
        Ay = A[i][0] * G[3] + A[i][1] * G[4];
        Bx = B[i][0] * G[0] + B[i][1] * G[1];
        By = B[i][0] * G[3] + B[i][1] * G[4];
      }
      else
      {
        cz = w * (1.0 / 6.0) * (S2[i][0] * G[6] + S2[i][1] * G[7] + S2[i][2] * G[8]);
        Ax = A[i][0] * G[0] + A[i][1] * G[1] + A[i][2] * G[2];
        Ay = A[i][0] * G[3] + A[i][1] * G[4] + A[i][2] * G[5];
        Bx = B[i][0] * G[0] + B[i][1] * G[1] + B[i][2] * G[2];
        By = B[i][0] * G[3] + B[i][1] * G[4] + B[i][2] * G[5];
      }
      f[3 * static_cast<std::size_t>(n[0]) + i] += -Ax - Ay - cz;
      f[3 * static_cast<std::size_t>(n[1]) + i] += Ax - cz;
      f[3 * static_cast<std::size_t>(n[2]) + i] += Ay - cz;
      f[3 * static_cast<std::size_t>(n[3]) + i] += -Bx - By + cz;
      f[3 * static_cast<std::size_t>(n[4]) + i] += Bx + cz;
      f[3 * static_cast<std::size_t>(n[5]) + i] += By + cz;
    }
  }
  return energy;
}

using Kernel = double (*)(std::int32_t, std::int32_t, const std::int32_t*, const double*,
                          const std::int32_t*, const double*, const double*, double*);

/// The general kernel without a failure law.
template <int NPC, int NGP, bool FINITE, bool ENERGY>
double solid_forces(std::int32_t e0, std::int32_t e1, const std::int32_t* __restrict conn,
                    const double* __restrict geom, const std::int32_t* __restrict section,
                    const double* __restrict ctab, const double* __restrict u, double* __restrict f)
{
  return solid::solid_forces<NPC, NGP, FINITE, ENERGY>(e0, e1, conn, geom, section, ctab, u, f);
}

template <int NPC, int NGP> Kernel pick(bool finite, bool energy)
{
  if (finite)
    return energy ? solid_forces<NPC, NGP, true, true> : solid_forces<NPC, NGP, true, false>;
  return energy ? solid_forces<NPC, NGP, false, true> : solid_forces<NPC, NGP, false, false>;
}

template <bool Z> Kernel pick_affine(bool finite, bool energy)
{
  if (finite)
    return energy ? affine_wedge_forces<true, true, Z> : affine_wedge_forces<true, false, Z>;
  return energy ? affine_wedge_forces<false, true, Z> : affine_wedge_forces<false, false, Z>;
}

Kernel kernel_for(CellType t, bool affine, bool zaligned, bool finite, bool energy)
{
  if (affine)
    return zaligned ? pick_affine<true>(finite, energy) : pick_affine<false>(finite, energy);
  switch (t)
  {
  case CellType::tetrahedron4:
    return pick<4, 1>(finite, energy);
  case CellType::wedge6:
    return pick<6, 2>(finite, energy);
  default:
    return pick<8, 8>(finite, energy);
  }
}

double det3(const double m[3][3])
{
  return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
         m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
         m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

/// dN/dx, dN/dy, dN/dz (npc each) and the weight at point q of element e,
/// for any storage of the group.
void point_gradients(const Solid3D::Group& grp, std::size_t e, int q, double* g)
{
  const int npc = grp.npc;
  if (!grp.affine)
  {
    const double* s = &grp.geom[(e * grp.ngp + q) * (3 * npc + 1)];
    std::copy(s, s + 3 * npc + 1, g);
    return;
  }
  const double* G = &grp.geom[e * 10];
  const double z = q == 0 ? -1.0 / std::sqrt(3.0) : 1.0 / std::sqrt(3.0);
  for (int j = 0; j < 3; ++j)
  {
    const double gl[3] = {-G[j] - G[3 + j], G[j], G[3 + j]};
    for (int a = 0; a < 3; ++a)
    {
      g[j * npc + a] = 0.5 * (1 - z) * gl[a] - G[6 + j] / 6.0;
      g[j * npc + a + 3] = 0.5 * (1 + z) * gl[a] + G[6 + j] / 6.0;
    }
  }
  g[3 * npc] = G[9];
}

/// Gradient H = du/dX at integration point q of element e of a group.
void gradient(const Solid3D::Group& grp, std::int32_t e, int q, std::span<const double> u,
              double H[3][3])
{
  const int npc = grp.npc;
  double g[25];
  point_gradients(grp, static_cast<std::size_t>(e), q, g);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
    {
      double s = 0;
      for (int a = 0; a < npc; ++a)
        s += u[3 * static_cast<std::size_t>(grp.conn[e * npc + a]) + i] * g[j * npc + a];
      H[i][j] = s;
    }
}

} // namespace

void Solid3D::build(std::span<const double> x, std::span<const std::int32_t> cells,
                    std::span<const std::int32_t> offsets, std::span<const mesh::CellType> types,
                    std::span<const std::int32_t> section_of_cell,
                    std::span<const Section> sections, const std::string& source, bool finite,
                    std::int32_t block_size, bool affine_wedges)
{
  finite_ = finite;
  num_cells_ = static_cast<std::int32_t>(types.size());
  num_nodes_ = static_cast<std::int32_t>(x.size() / 3);
  sections_.assign(sections.begin(), sections.end());
  ctab_.clear();
  for (std::size_t s = 0; s < sections_.size(); ++s)
  {
    const auto& C = sections_[s].C;
    double cmax = 0;
    for (double v : C)
      cmax = std::max(cmax, std::abs(v));
    for (int i : {0, 1, 2, 3})
      for (int j : {4, 5})
        if (std::abs(C[6 * i + j]) > 1e-12 * cmax || std::abs(C[6 * j + i]) > 1e-12 * cmax)
          throw InputError(fmt::format("{}: section '{}': the 3D stiffness couples normal and "
                                       "transverse shear strains (C[{}][{}] = {:.6g}); only "
                                       "plies rotated about z are supported",
                                       source, sections_[s].name, i, j, C[6 * i + j]));
    if (!(cmax > 0))
      throw InputError(
          fmt::format("{}: section '{}' has no 3D stiffness", source, sections_[s].name));
    ctab_.insert(ctab_.end(), {C[0], C[1], C[2], C[3], C[7], C[8], C[9], C[14], C[15], C[21], C[28],
                               C[29], C[35]});
  }
  // Sections with a failure model use the general kernels (with state per
  // integration point).
  const bool any_failure = std::any_of(sections_.begin(), sections_.end(),
                                       [](const Section& sec) { return sec.failure.enabled; });
  // Group the cells by type. The old groups are kept to carry the
  // elements' stable steps over a rebuild that left their geometry as it
  // was (node separation: the same cells, their nodes renamed).
  std::vector<Group> old_groups;
  old_groups.swap(groups_);
  std::vector<double> old_dt;
  old_dt.swap(element_dt_);
  volume_.assign(num_cells_, 0.0);
  for (const CellType t : {CellType::tetrahedron4, CellType::wedge6, CellType::hexahedron8})
  {
    Group grp;
    grp.type = t;
    const Reference& ref = reference_of(t);
    grp.npc = ref.npc;
    grp.ngp = ref.ngp;
    for (std::int32_t c = 0; c < num_cells_; ++c)
      if (types[c] == t)
        grp.cell.push_back(c);
    if (grp.cell.empty())
      continue;
    const int npc = grp.npc, ngp = grp.ngp, G = 3 * npc + 1;
    grp.conn.resize(grp.cell.size() * npc);
    grp.section.resize(grp.cell.size());
    grp.geom.resize(grp.cell.size() * ngp * G);
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
    {
      const std::int32_t c = grp.cell[e];
      if (offsets[c + 1] - offsets[c] != npc)
        throw InputError(fmt::format("{}: cell {} ({}) has {} nodes", source, c,
                                     mesh::cell_type_name(t), offsets[c + 1] - offsets[c]));
      const std::int32_t s = section_of_cell[c];
      if (s < 0 || s >= static_cast<std::int32_t>(sections_.size()))
        throw InputError(fmt::format("{}: element {} has no section", source, c));
      grp.section[e] = s;
      double X[8][3];
      for (int a = 0; a < npc; ++a)
      {
        grp.conn[e * npc + a] = cells[offsets[c] + a];
        for (int d = 0; d < 3; ++d)
          X[a][d] = x[3 * static_cast<std::size_t>(cells[offsets[c] + a]) + d];
      }
      for (int q = 0; q < ngp; ++q)
      {
        // J_ij = dx_i / dxi_j
        double J[3][3] = {};
        for (int a = 0; a < npc; ++a)
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
              J[i][j] += X[a][i] * ref.dN[q][3 * a + j];
        const double det = det3(J);
        double scale = 0;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
            scale = std::max(scale, std::abs(J[i][j]));
        if (!(det > 1e-12 * scale * scale * scale))
        {
          double cx[3] = {0, 0, 0};
          for (int a = 0; a < npc; ++a)
            for (int d = 0; d < 3; ++d)
              cx[d] += X[a][d] / npc;
          throw InputError(fmt::format(
              "{}: element {} ({}, centroid ({:.6g}, {:.6g}, {:.6g})) is inverted or degenerate: "
              "Jacobian determinant {:.6g} at integration point {}",
              source, c, mesh::cell_type_name(t), cx[0], cx[1], cx[2], det, q));
        }
        // inv(J)
        double Ji[3][3];
        Ji[0][0] = (J[1][1] * J[2][2] - J[1][2] * J[2][1]) / det;
        Ji[0][1] = (J[0][2] * J[2][1] - J[0][1] * J[2][2]) / det;
        Ji[0][2] = (J[0][1] * J[1][2] - J[0][2] * J[1][1]) / det;
        Ji[1][0] = (J[1][2] * J[2][0] - J[1][0] * J[2][2]) / det;
        Ji[1][1] = (J[0][0] * J[2][2] - J[0][2] * J[2][0]) / det;
        Ji[1][2] = (J[0][2] * J[1][0] - J[0][0] * J[1][2]) / det;
        Ji[2][0] = (J[1][0] * J[2][1] - J[1][1] * J[2][0]) / det;
        Ji[2][1] = (J[0][1] * J[2][0] - J[0][0] * J[2][1]) / det;
        Ji[2][2] = (J[0][0] * J[1][1] - J[0][1] * J[1][0]) / det;
        double* g = &grp.geom[(e * ngp + q) * G];
        for (int a = 0; a < npc; ++a)
          for (int j = 0; j < 3; ++j)
          {
            // dN/dx_j = sum_k dN/dxi_k dxi_k/dx_j
            double dn = 0;
            for (int k = 0; k < 3; ++k)
              dn += ref.dN[q][3 * a + k] * Ji[k][j];
            g[j * npc + a] = dn;
          }
        g[3 * npc] = ref.w[q] * det;
        volume_[c] += ref.w[q] * det;
      }
    }
    if (t == CellType::wedge6)
    {
      // Affine wedges (top triangle = bottom translated: every wedge of an
      // extruded ply mesh) go to a group of their own with the compact
      // storage and kernel of affine_wedge_forces.
      Group aff, gen;
      aff.type = gen.type = t;
      aff.npc = gen.npc = npc;
      aff.ngp = gen.ngp = ngp;
      aff.affine = true;
      for (std::size_t e = 0; e < grp.cell.size(); ++e)
      {
        const std::int32_t* n = &grp.conn[e * npc];
        auto X = [&](int k, int d) { return x[3 * static_cast<std::size_t>(n[k]) + d]; };
        double size = 0, dev = 0;
        for (int d = 0; d < 3; ++d)
        {
          const double v0 = X(3, d) - X(0, d);
          size = std::max(
              {size, std::abs(X(1, d) - X(0, d)), std::abs(X(2, d) - X(0, d)), std::abs(v0)});
          dev = std::max({dev, std::abs(X(4, d) - X(1, d) - v0), std::abs(X(5, d) - X(2, d) - v0)});
        }
        Group& to = affine_wedges && !any_failure && dev <= 1e-10 * size ? aff : gen;
        to.cell.push_back(grp.cell[e]);
        to.section.push_back(grp.section[e]);
        to.conn.insert(to.conn.end(), n, n + npc);
        if (&to == &gen)
        {
          const auto* gsrc = &grp.geom[e * ngp * G];
          gen.geom.insert(gen.geom.end(), gsrc, gsrc + ngp * G);
          continue;
        }
        // Constant Jacobian: columns x1 - x0, x2 - x0, (x3 - x0) / 2; its
        // inverse's rows are grad xi, grad eta, grad zeta.
        double J[3][3];
        for (int d = 0; d < 3; ++d)
        {
          J[d][0] = X(1, d) - X(0, d);
          J[d][1] = X(2, d) - X(0, d);
          J[d][2] = 0.5 * (X(3, d) - X(0, d));
        }
        const double det = det3(J);
        const double Ji[3][3] = {{(J[1][1] * J[2][2] - J[1][2] * J[2][1]) / det,
                                  (J[0][2] * J[2][1] - J[0][1] * J[2][2]) / det,
                                  (J[0][1] * J[1][2] - J[0][2] * J[1][1]) / det},
                                 {(J[1][2] * J[2][0] - J[1][0] * J[2][2]) / det,
                                  (J[0][0] * J[2][2] - J[0][2] * J[2][0]) / det,
                                  (J[0][2] * J[1][0] - J[0][0] * J[1][2]) / det},
                                 {(J[1][0] * J[2][1] - J[1][1] * J[2][0]) / det,
                                  (J[0][1] * J[2][0] - J[0][0] * J[2][1]) / det,
                                  (J[0][0] * J[1][1] - J[0][1] * J[1][0]) / det}};
        for (int r = 0; r < 3; ++r)
          for (int d = 0; d < 3; ++d)
            aff.geom.push_back(Ji[r][d]);
        aff.geom.push_back(0.5 * det);
      }
      // Every affine wedge aligned with z (zero in-plane components of grad
      // zeta and zero z components of grad xi, grad eta): the kernel drops them.
      aff.zaligned = true;
      for (std::size_t e = 0; e < aff.cell.size() && aff.zaligned; ++e)
      {
        const double* ge = &aff.geom[10 * e];
        const double scale = std::max(
            {std::abs(ge[0]), std::abs(ge[1]), std::abs(ge[3]), std::abs(ge[4]), std::abs(ge[8])});
        for (int k : {2, 5, 6, 7})
          aff.zaligned = aff.zaligned && std::abs(ge[k]) <= 1e-14 * scale;
      }
      if (aff.zaligned)
        for (std::size_t e = 0; e < aff.cell.size(); ++e)
          for (int k : {2, 5, 6, 7})
            aff.geom[10 * e + k] = 0.0;
      for (Group* gp : {&aff, &gen})
        if (!gp->cell.empty())
        {
          gp->schedule = make_block_schedule(gp->conn, npc, num_nodes_, block_size);
          groups_.push_back(std::move(*gp));
        }
      continue;
    }
    grp.schedule = make_block_schedule(grp.conn, npc, num_nodes_, block_size);
    groups_.push_back(std::move(grp));
  }
  std::int32_t counted = 0;
  std::int64_t gp = 0;
  for (auto& g : groups_)
  {
    counted += static_cast<std::int32_t>(g.cell.size());
    g.gp_offset = gp;
    gp += static_cast<std::int64_t>(g.cell.size()) * g.ngp;
  }
  if (counted != num_cells_)
    throw InputError(fmt::format("{}: {} cells are not 3D cells (tetrahedra, wedges, hexahedra)",
                                 source, num_cells_ - counted));
  build_failure(x, source);
  // An element's stable step depends on its geometry, section and group
  // kind only: carry it over where all three are unchanged (NaN: compute).
  element_dt_.assign(static_cast<std::size_t>(num_cells_),
                     std::numeric_limits<double>::quiet_NaN());
  if (old_dt.size() == element_dt_.size() && old_groups.size() == groups_.size())
    for (std::size_t g = 0; g < groups_.size(); ++g)
    {
      const Group &a = old_groups[g], &b = groups_[g];
      if (a.type != b.type || a.affine != b.affine || a.cell != b.cell || a.section != b.section ||
          a.geom.size() != b.geom.size())
        continue;
      const std::size_t per = b.geom.size() / std::max<std::size_t>(1, b.cell.size());
      for (std::size_t e = 0; e < b.cell.size(); ++e)
        if (std::equal(b.geom.begin() + e * per, b.geom.begin() + (e + 1) * per,
                       a.geom.begin() + e * per))
          element_dt_[b.cell[e]] = old_dt[b.cell[e]];
    }
}

void Solid3D::build_failure(std::span<const double> x, const std::string& source)
{
  axes_.assign(sections_.size(), {});
  law_.reset();
  lc_.clear();
  const LawEntry* law = law_of_sections(sections_, source);
  has_failure_ = law != nullptr;
  for (std::size_t k = 0; k < sections_.size(); ++k)
  {
    const auto& sf = sections_[k].failure;
    if (!sf.enabled)
      continue;
    auto& d = axes_[k];
    d.enabled = true;
    d.Cm = sf.Cm;
    // T: engineering strain [xx, yy, zz, xy, yz, xz] to the ply axes, a
    // rotation by the ply angle about z.
    double cs = 1, sn = 0;
    ply_direction(sf, cs, sn);
    const double T[6][6] = {{cs * cs, sn * sn, 0, cs * sn, 0, 0},
                            {sn * sn, cs * cs, 0, -cs * sn, 0, 0},
                            {0, 0, 1, 0, 0, 0},
                            {-2 * cs * sn, 2 * cs * sn, 0, cs * cs - sn * sn, 0, 0},
                            {0, 0, 0, 0, cs, -sn},
                            {0, 0, 0, 0, sn, cs}};
    Eigen::Matrix<double, 6, 6> Tm, Cm;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j)
      {
        Tm(i, j) = T[i][j];
        d.T[6 * i + j] = T[i][j];
        Cm(i, j) = d.Cm[6 * i + j];
      }
    // The section's global stiffness must be T^T Cm T (the same rotation).
    const Eigen::Matrix<double, 6, 6> Cg = Tm.transpose() * Cm * Tm;
    double err = 0, scale = 0;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j)
      {
        err = std::max(err, std::abs(Cg(i, j) - sections_[k].C[6 * i + j]));
        scale = std::max(scale, std::abs(Cg(i, j)));
      }
    if (err > 1e-9 * scale)
      throw std::logic_error(fmt::format("section '{}': the failure model's stiffness and ply "
                                         "angle do not give the section's stiffness",
                                         sections_[k].name));
  }
  if (!has_failure_)
    return;
  law_ = law->solid(sections_, axes_);
  // Band widths: the cell's extent along the crack normal of each mode
  // (fibre: the fibre direction; matrix: normal to the fibres in the ply
  // plane), the through-thickness cracks of a ply; or the cube root of its
  // volume (band_width = "cbrt_volume").
  lc_.assign(2 * static_cast<std::size_t>(num_cells_), 0.0);
  for (const auto& grp : groups_)
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
    {
      const std::int32_t c = grp.cell[e];
      const auto& sec = sections_[grp.section[e]];
      lc_[2 * c] = lc_[2 * c + 1] = std::cbrt(volume_[c]);
      if (!sec.failure.enabled)
        continue;
      const std::span<const std::int32_t> nodes(&grp.conn[e * grp.npc], grp.npc);
      band_widths(sec.failure, x, 3, nodes, lc_[2 * c], &lc_[2 * c]);
      // The local softening law must not snap back in this element.
      check_band(sec, c, &lc_[2 * c], x, 3, nodes, source, "cbrt(V)");
    }
}

const char* Solid3D::law_name() const
{
  return law_ ? law_->name() : nullptr;
}

MaterialState Solid3D::initial_state() const
{
  if (!has_failure_)
    return {};
  return fresh_material_state(state_points(), 6, law_->history());
}

void Solid3D::cell_failure(const MaterialState& st, std::span<double> softening,
                           std::span<double> failed, std::span<double> mode) const
{
  clear_cell_failure(softening, failed, mode);
  if (!has_failure_)
    return;
  std::vector<std::int32_t> section(st.points());
  for (const auto& grp : groups_)
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
      for (int q = 0; q < grp.ngp; ++q)
        section[static_cast<std::size_t>(grp.gp_offset) + e * grp.ngp + q] = grp.section[e];
  std::vector<double> point_softening(st.points());
  law_->softening(st, section, point_softening);
  for (const auto& grp : groups_)
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
    {
      const std::int32_t c = grp.cell[e];
      int nf = 0;
      bool cracked = false;
      double sum = 0;
      for (int q = 0; q < grp.ngp; ++q)
      {
        const auto p = static_cast<std::size_t>(grp.gp_offset) + e * grp.ngp + q;
        nf += st.failed[p] ? 1 : 0;
        cracked = cracked || st.failed[p] == 2;
        sum += st.failed[p] ? 1.0 : point_softening[p];
        mode[c] = std::max(mode[c], static_cast<double>(st.mode[p]));
      }
      softening[c] = sum / grp.ngp;
      failed[c] = cracked ? 2.0 : nf == grp.ngp ? 1.0 : 0.0;
    }
}

void Solid3D::set_cracked(MaterialState& st, std::int32_t c) const
{
  if (!has_failure_)
    return;
  for (const auto& grp : groups_)
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
      if (grp.cell[e] == c)
        for (int q = 0; q < grp.ngp; ++q)
        {
          const auto p = static_cast<std::size_t>(grp.gp_offset) + e * grp.ngp + q;
          if (st.failed[p] == 1)
            st.failed[p] = 2;
        }
}

std::vector<std::int64_t> Solid3D::first_points() const
{
  std::vector<std::int64_t> first(static_cast<std::size_t>(num_cells_), -1);
  for (const auto& grp : groups_)
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
      first[grp.cell[e]] = grp.gp_offset + static_cast<std::int64_t>(e) * grp.ngp;
  return first;
}

void Solid3D::inherit_failure_state(MaterialState& st, const MaterialState& old,
                                    std::span<const std::int64_t> old_first,
                                    std::span<const std::int32_t> parent) const
{
  if (!has_failure_)
    return;
  const int nh = st.nhistory;
  std::vector<std::int64_t> points;
  std::vector<std::int32_t> secs;
  std::vector<double> lcs;
  for (const auto& grp : groups_)
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
    {
      const std::int32_t c = grp.cell[e];
      const std::int32_t pc = parent[c];
      if (pc < 0 || static_cast<std::size_t>(pc) >= old_first.size() || old_first[pc] < 0)
        continue;
      const Section& sec = sections_[grp.section[e]];
      for (int q = 0; q < grp.ngp; ++q)
      {
        const auto p = static_cast<std::size_t>(grp.gp_offset) + e * grp.ngp + q;
        const auto o = static_cast<std::size_t>(old_first[pc]) + q;
        std::copy_n(old.strain_of(o), 6, st.strain_of(p));
        std::copy_n(old.history_of(o), nh, st.history_of(p));
        st.mode[p] = old.mode[o];
        st.failed[p] = old.failed[o];
        // The law's history depends on the band width of the element itself.
        if (old.mode[o] != 0 && sec.failure.enabled)
        {
          points.push_back(static_cast<std::int64_t>(p));
          secs.push_back(grp.section[e]);
          lcs.insert(lcs.end(), {lc_[2 * static_cast<std::size_t>(c)],
                                 lc_[2 * static_cast<std::size_t>(c) + 1]});
        }
      }
    }
  law_->rebanded(st, points, secs, lcs);
}

void Solid3D::inherit_failure_state(MaterialState& st, const MaterialState& old) const
{
  if (!has_failure_)
    return;
  if (old.points() != st.points())
    throw std::logic_error("Solid3D::inherit_failure_state: the rebuild changed the cells");
  st = old;
}

void Solid3D::add_internal_forces(MaterialState& state, std::span<const double> u,
                                  std::span<double> f, bool energy, std::span<double> energy_slot,
                                  std::span<double> dissipation_slot,
                                  std::span<double> release_slot) const
{
  if (has_failure_ && state.points() != state_points())
    throw std::logic_error("Solid3D::add_internal_forces: the material state is not this set's "
                           "(initial_state())");
  double e_local = 0;
  LawTally tally;
  // Every block of every colour of a group runs the group's kernel.
  auto run_blocks = [&](const Group& grp, auto&& kernel)
  {
    const auto ne = static_cast<std::int32_t>(grp.cell.size());
    const std::int32_t bs = grp.schedule.block_size;
    for (int c = 0; c < grp.schedule.num_colours(); ++c)
    {
      const std::int32_t b0 = grp.schedule.colour_offsets[c],
                         b1 = grp.schedule.colour_offsets[c + 1];
#pragma omp for schedule(static)
      for (std::int32_t i = b0; i < b1; ++i)
      {
        const std::int32_t e0 = grp.schedule.blocks[i] * bs;
        e_local += kernel(e0, std::min(ne, e0 + bs));
      }
    }
  };
  for (const auto& grp : groups_)
  {
    if (has_failure_)
    {
      const SolidLaw::Kernel fk = law_->kernel(grp.type, finite_, energy);
      const solid::LawContext ctx{axes_.data(),    law_->data(),  lc_.data(),
                                  grp.cell.data(), grp.gp_offset, &state};
      run_blocks(grp,
                 [&](std::int32_t e0, std::int32_t e1)
                 {
                   return fk(e0, e1, grp.conn.data(), grp.geom.data(), grp.section.data(),
                             ctab_.data(), u.data(), f.data(), &ctx, &tally);
                 });
      continue;
    }
    const Kernel k = kernel_for(grp.type, grp.affine, grp.zaligned, finite_, energy);
    run_blocks(grp,
               [&](std::int32_t e0, std::int32_t e1)
               {
                 return k(e0, e1, grp.conn.data(), grp.geom.data(), grp.section.data(),
                          ctab_.data(), u.data(), f.data());
               });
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
    const double* b = tally.bad_stress;
#pragma omp critical(fdem_failure_message_3d)
    if (state.message.empty())
      state.message = fmt::format(
          "element {}: the 3D {} return mapping did not converge (trial stress in material "
          "axes {:.6g}, {:.6g}, {:.6g}, {:.6g}, {:.6g}, {:.6g} MPa)",
          tally.bad, law_title(law_->name()), b[0], b[1], b[2], b[3], b[4], b[5]);
  }
}

std::size_t Solid3D::state_points() const
{
  std::size_t points = 0;
  for (const auto& g : groups_)
    points += g.cell.size() * static_cast<std::size_t>(g.ngp);
  return points;
}

void Solid3D::add_lumped_mass(std::span<double> node_mass) const
{
  for (const auto& grp : groups_)
  {
    const Reference& ref = reference_of(grp.type);
    const int npc = grp.npc, ngp = grp.ngp;
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
    {
      const double rho = sections_[grp.section[e]].rho;
      for (int q = 0; q < ngp; ++q)
      {
        double g[25];
        point_gradients(grp, e, q, g);
        const double w = g[3 * npc];
        for (int a = 0; a < npc; ++a)
          node_mass[grp.conn[e * npc + a]] += rho * w * ref.N[q][a];
      }
    }
  }
}

void Solid3D::element_stiffness(std::int32_t c, std::vector<double>& k,
                                std::vector<std::int32_t>& nodes) const
{
  for (const auto& grp : groups_)
  {
    auto it = std::lower_bound(grp.cell.begin(), grp.cell.end(), c);
    if (it == grp.cell.end() || *it != c)
      continue;
    const auto e = static_cast<std::size_t>(it - grp.cell.begin());
    const int npc = grp.npc, ngp = grp.ngp, nd = 3 * npc;
    nodes.assign(grp.conn.begin() + e * npc, grp.conn.begin() + (e + 1) * npc);
    k.assign(static_cast<std::size_t>(nd) * nd, 0.0);
    const double* ct = &ctab_[13 * grp.section[e]];
    for (int q = 0; q < ngp; ++q)
    {
      double g[25];
      point_gradients(grp, e, q, g);
      const double w = g[3 * npc];
      // B (6 x nd) in Voigt order with engineering shear.
      std::vector<double> B(6 * nd, 0.0);
      for (int a = 0; a < npc; ++a)
      {
        const double gx = g[a], gy = g[npc + a], gz = g[2 * npc + a];
        B[0 * nd + 3 * a] = gx;
        B[1 * nd + 3 * a + 1] = gy;
        B[2 * nd + 3 * a + 2] = gz;
        B[3 * nd + 3 * a] = gy;
        B[3 * nd + 3 * a + 1] = gx;
        B[4 * nd + 3 * a + 1] = gz;
        B[4 * nd + 3 * a + 2] = gy;
        B[5 * nd + 3 * a] = gz;
        B[5 * nd + 3 * a + 2] = gx;
      }
      for (int col = 0; col < nd; ++col)
      {
        double e6[6], s6[6];
        for (int r = 0; r < 6; ++r)
          e6[r] = B[r * nd + col];
        stress_from(ct, e6, s6);
        for (int row = 0; row < nd; ++row)
        {
          double v = 0;
          for (int r = 0; r < 6; ++r)
            v += B[r * nd + row] * s6[r];
          k[static_cast<std::size_t>(row) * nd + col] += w * v;
        }
      }
    }
    return;
  }
  throw std::out_of_range(fmt::format("element_stiffness: no cell {}", c));
}

StableStep Solid3D::stable_time_step(std::span<const double> x) const
{
  StableStep best;
  best.dt = std::numeric_limits<double>::infinity();
  std::vector<double> speed(sections_.size());
  for (std::size_t s = 0; s < sections_.size(); ++s)
    speed[s] = material::max_wave_speed_3d(sections_[s].C, sections_[s].rho);
  std::vector<double> k;
  std::vector<std::int32_t> nodes;
  for (const auto& grp : groups_)
  {
    const Reference& ref = reference_of(grp.type);
    const int npc = grp.npc, ngp = grp.ngp, nd = 3 * npc;
    Eigen::MatrixXd A(nd, nd);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(nd);
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
    {
      const std::int32_t c = grp.cell[e];
      double dt = element_dt_[c];
      if (std::isnan(dt))
      {
        element_stiffness(c, k, nodes);
        const double rho = sections_[grp.section[e]].rho;
        double m[8] = {};
        for (int q = 0; q < ngp; ++q)
          for (int a = 0; a < npc; ++a)
          {
            double g[25];
            point_gradients(grp, e, q, g);
            m[a] += rho * g[3 * npc] * ref.N[q][a];
          }
        for (int i = 0; i < nd; ++i)
          for (int j = 0; j < nd; ++j)
            A(i, j) = k[static_cast<std::size_t>(i) * nd + j] / std::sqrt(m[i / 3] * m[j / 3]);
        eig.compute(A, Eigen::EigenvaluesOnly);
        const double lmax = eig.eigenvalues().maxCoeff();
        dt = element_dt_[c] = 2.0 / std::sqrt(lmax);
      }
      if (dt < best.dt)
      {
        best.dt = dt;
        best.cell = c;
        best.wave_speed = speed[grp.section[e]];
      }
    }
  }
  best.length = best.dt * best.wave_speed;
  // The height of the critical element: its volume over its largest face
  // (the faces' areas from the node positions; quadrilaterals by their
  // diagonals' cross product).
  if (best.cell >= 0)
  {
    for (const auto& grp : groups_)
    {
      auto it = std::lower_bound(grp.cell.begin(), grp.cell.end(), best.cell);
      if (it == grp.cell.end() || *it != best.cell)
        continue;
      const auto e = static_cast<std::size_t>(it - grp.cell.begin());
      const std::int32_t* n = &grp.conn[e * grp.npc];
      auto P = [&](int a, int d) { return x[3 * static_cast<std::size_t>(n[a]) + d]; };
      auto area = [&](int a, int b, int c, int d)
      {
        // d < 0: triangle a b c; else quadrilateral a b c d
        double p[3], q[3];
        for (int i = 0; i < 3; ++i)
        {
          p[i] = P(c, i) - P(a, i);
          q[i] = (d < 0 ? P(b, i) - P(a, i) : P(d, i) - P(b, i));
        }
        const double cx = p[1] * q[2] - p[2] * q[1], cy = p[2] * q[0] - p[0] * q[2],
                     cz = p[0] * q[1] - p[1] * q[0];
        return 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
      };
      double amax = 0;
      if (grp.type == CellType::tetrahedron4)
        amax =
            std::max({area(0, 1, 2, -1), area(0, 1, 3, -1), area(1, 2, 3, -1), area(0, 2, 3, -1)});
      else if (grp.type == CellType::wedge6)
        amax = std::max({area(0, 1, 2, -1), area(3, 4, 5, -1), area(0, 1, 4, 3), area(1, 2, 5, 4),
                         area(2, 0, 3, 5)});
      else
        amax = std::max({area(0, 1, 2, 3), area(4, 5, 6, 7), area(0, 1, 5, 4), area(1, 2, 6, 5),
                         area(2, 3, 7, 6), area(3, 0, 4, 7)});
      best.min_altitude =
          (grp.type == CellType::tetrahedron4 ? 3.0 : 1.0) * volume_[best.cell] / amax;
    }
  }
  return best;
}

double Solid3D::min_jacobian(std::span<const double> u, std::int32_t* cell) const
{
  double jmin = std::numeric_limits<double>::infinity();
  std::int32_t where = -1;
  for (const auto& grp : groups_)
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
      for (int q = 0; q < grp.ngp; ++q)
      {
        double H[3][3];
        gradient(grp, static_cast<std::int32_t>(e), q, u, H);
        for (int i = 0; i < 3; ++i)
          H[i][i] += 1.0;
        const double j = det3(H);
        if (j < jmin)
        {
          jmin = j;
          where = grp.cell[e];
        }
      }
  if (cell)
    *cell = where;
  return jmin;
}

void Solid3D::strain_stress(std::span<const double> u, std::span<double> strain,
                            std::span<double> stress) const
{
  strain_stress(nullptr, u, strain, stress);
}

void Solid3D::strain_stress(const MaterialState& st, std::span<const double> u,
                            std::span<double> strain, std::span<double> stress) const
{
  strain_stress(has_failure_ ? &st : nullptr, u, strain, stress);
}

void Solid3D::strain_stress(const MaterialState* st, std::span<const double> u,
                            std::span<double> strain, std::span<double> stress) const
{
  if (st && st->points() != state_points())
    throw std::logic_error("Solid3D::strain_stress: the material state is not this set's");
  for (const auto& grp : groups_)
  {
    const int npc = grp.npc, ngp = grp.ngp;
    for (std::size_t e = 0; e < grp.cell.size(); ++e)
    {
      const std::int32_t c = grp.cell[e];
      const double* ct = &ctab_[13 * grp.section[e]];
      double es[6] = {}, ss[6] = {}, wsum = 0;
      for (int q = 0; q < ngp; ++q)
      {
        double H[3][3];
        gradient(grp, static_cast<std::int32_t>(e), q, u, H);
        double E[3][3];
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
          {
            E[i][j] = 0.5 * (H[i][j] + H[j][i]);
            if (finite_)
              E[i][j] += 0.5 * (H[0][i] * H[0][j] + H[1][i] * H[1][j] + H[2][i] * H[2][j]);
          }
        const double ev[6] = {E[0][0], E[1][1], E[2][2], 2 * E[0][1], 2 * E[1][2], 2 * E[0][2]};
        double S[6];
        stress_from(ct, ev, S);
        if (st && axes_[grp.section[e]].enabled)
        {
          const auto p =
              static_cast<std::size_t>(grp.gp_offset) + e * static_cast<std::size_t>(ngp) + q;
          if (st->failed[p] == 1)
            std::fill(S, S + 6, 0.0);
          else if (st->mode[p] != 0 || st->failed[p] == 2)
          {
            // The point's stress about its inelastic strain, material axes.
            const auto& ax = axes_[grp.section[e]];
            const double* ep = st->strain_of(p);
            double em[6], sm[6];
            solid::mul6(ax.T, ev, em);
            for (int i = 0; i < 6; ++i)
              em[i] -= ep[i];
            solid::mul6(ax.Cm.data(), em, sm);
            solid::mul6t(ax.T, sm, S);
          }
        }
        double sig[3][3] = {{S[0], S[3], S[5]}, {S[3], S[1], S[4]}, {S[5], S[4], S[2]}};
        if (finite_)
        {
          // Cauchy: F S F^T / det F.
          double F[3][3], FS[3][3], s2[3][3];
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
              F[i][j] = H[i][j] + (i == j ? 1.0 : 0.0);
          const double J = det3(F);
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
              FS[i][j] = F[i][0] * sig[0][j] + F[i][1] * sig[1][j] + F[i][2] * sig[2][j];
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
              s2[i][j] = (FS[i][0] * F[j][0] + FS[i][1] * F[j][1] + FS[i][2] * F[j][2]) / J;
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
              sig[i][j] = s2[i][j];
        }
        double gq[25];
        point_gradients(grp, e, q, gq);
        const double w = gq[3 * npc];
        wsum += w;
        const double ec[6] = {E[0][0], E[1][1], E[2][2], E[0][1], E[1][2], E[0][2]};
        const double sc[6] = {sig[0][0], sig[1][1], sig[2][2], sig[0][1], sig[1][2], sig[0][2]};
        for (int k = 0; k < 6; ++k)
        {
          es[k] += w * ec[k];
          ss[k] += w * sc[k];
        }
      }
      for (int k = 0; k < 6; ++k)
      {
        strain[6 * static_cast<std::size_t>(c) + k] = es[k] / wsum;
        stress[6 * static_cast<std::size_t>(c) + k] = ss[k] / wsum;
      }
    }
  }
}

std::size_t Solid3D::memory_bytes() const
{
  std::size_t b = ctab_.capacity() * sizeof(double) + volume_.capacity() * sizeof(double) +
                  prev_first_.capacity() * sizeof(std::int64_t);
  for (const auto& g : groups_)
    b += (g.cell.capacity() + g.conn.capacity() + g.section.capacity()) * sizeof(std::int32_t) +
         g.geom.capacity() * sizeof(double) + g.schedule.memory_bytes();
  return b;
}

} // namespace fdem::element
