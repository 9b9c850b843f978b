// 3D solid elements (element/solid3d.h): patch test, rigid motions, zero
// energy modes, lumped mass, the element bound of the stable step.

#include "element/solid3d.h"
#include "model_builder.h"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

using namespace fdem;

namespace
{
/// The material state of the elastic element sets here (empty: no failure law).
element::MaterialState no_state;
} // namespace
using mesh::CellType;

namespace
{

/// A box of hexahedra whose cells with i < nx / 2 are cut into two wedges
/// each: wedges and hexahedra meet on vertical quadrilateral faces, where
/// both are bilinear (conforming).
mesh::Mesh mixed_box(double lx, double ly, double lz, int nx, int ny, int nz)
{
  mesh::Mesh hex = mesh::make_box(lx, ly, lz, nx, ny, nz, CellType::hexahedron8);
  mesh::Mesh m;
  m.gdim = 3;
  m.x = hex.x;
  m.source = "mixed box";
  for (std::int32_t c = 0; c < hex.num_cells(); ++c)
  {
    const auto h = hex.cell(c);
    double xc = 0;
    for (int k = 0; k < 8; ++k)
      xc += hex.x[3 * h[k]] / 8;
    if (xc < 0.5 * lx)
    {
      const std::int32_t w0[6] = {h[0], h[1], h[2], h[4], h[5], h[6]};
      const std::int32_t w1[6] = {h[0], h[2], h[3], h[4], h[6], h[7]};
      m.add_cell(CellType::wedge6, w0);
      m.add_cell(CellType::wedge6, w1);
    }
    else
      m.add_cell(CellType::hexahedron8, h);
  }
  return m;
}

struct Set
{
  model::Model model;
  element::Solid3D elements;
};

std::unique_ptr<Set> build(mesh::Mesh mesh, const material::ElasticMaterial& mat, double angle,
                           bool finite)
{
  auto s = std::make_unique<Set>();
  s->model = test::model_on(std::move(mesh), mat, angle);
  const auto& m = s->model.mesh;
  s->elements.build(m.x, m.cells, m.offsets(), m.types(), s->model.section_of_cell,
                    s->model.sections, "test", finite);
  return s;
}

std::vector<mesh::Mesh> meshes()
{
  std::vector<mesh::Mesh> out;
  for (auto t : {CellType::tetrahedron4, CellType::wedge6, CellType::hexahedron8})
    out.push_back(mesh::make_box(2.0, 1.5, 1.0, 4, 3, 3, t));
  out.push_back(mixed_box(2.0, 1.5, 1.0, 4, 3, 3));
  for (auto& m : out)
    test::perturb_interior_3d(m, 0.15);
  return out;
}

/// True for nodes on the boundary of the box [0,2]x[0,1.5]x[0,1].
bool on_box_boundary(const double* p)
{
  const double tol = 1e-12;
  return p[0] < tol || p[0] > 2 - tol || p[1] < tol || p[1] > 1.5 - tol || p[2] < tol ||
         p[2] > 1 - tol;
}

} // namespace

// Patch test: a linear displacement field u = A x is reproduced exactly by
// every element shape (isoparametric), and the integration rules integrate
// dN/dx detJ exactly (tetrahedron: constant; wedge: linear in the triangle,
// cubic through the thickness, within the two-point rule; hexahedron:
// 2x2x2 Gauss), so the internal forces at interior nodes vanish and every
// element has the same strain. Tolerance 1e-10 of the force scale: round-off
// of sums of ~100 terms of that scale.
TEST(Solid3D, PatchTestOnDistortedMeshesOfEveryType)
{
  const double A[3][3] = {{1e-3, 2e-4, -3e-4}, {-1e-4, -5e-4, 4e-4}, {2.5e-4, 1e-4, 7e-4}};
  for (bool finite : {false, true})
    for (auto& mesh : meshes())
    {
      const std::string what =
          std::string(mesh.cell_type == CellType::mixed ? "mixed"
                                                        : cell_type_name(mesh.cell_type)) +
          (finite ? " finite" : " small");
      auto s = build(mesh, test::t300(), 30.0, finite);
      const auto& x = s->model.mesh.x;
      const std::size_t nd = x.size();
      std::vector<double> u(nd), f(nd, 0.0);
      for (std::size_t n = 0; n < nd / 3; ++n)
        for (int i = 0; i < 3; ++i)
          u[3 * n + i] = A[i][0] * x[3 * n] + A[i][1] * x[3 * n + 1] + A[i][2] * x[3 * n + 2];
      double e = 0;
      s->elements.add_internal_forces(no_state, u, f, true, std::span(&e, 1), {});
      double fmax = 0, finner = 0;
      for (std::size_t n = 0; n < nd / 3; ++n)
        for (int i = 0; i < 3; ++i)
        {
          fmax = std::max(fmax, std::abs(f[3 * n + i]));
          if (!on_box_boundary(&x[3 * n]))
            finner = std::max(finner, std::abs(f[3 * n + i]));
        }
      EXPECT_GT(fmax, 0) << what;
      EXPECT_LT(finner, 1e-10 * fmax) << what;
      // Uniform strain in every element.
      const auto nc = static_cast<std::size_t>(s->elements.size());
      std::vector<double> strain(6 * nc), stress(6 * nc);
      s->elements.strain_stress(u, strain, stress);
      for (std::size_t c = 1; c < nc; ++c)
        for (int k = 0; k < 6; ++k)
          ASSERT_NEAR(strain[6 * c + k], strain[k], 1e-12) << what << " cell " << c;
      EXPECT_NEAR(strain[0],
                  A[0][0] + (finite
                                 ? 0.5 * (A[0][0] * A[0][0] + A[1][0] * A[1][0] + A[2][0] * A[2][0])
                                 : 0.0),
                  1e-15)
          << what;
      // Strain energy = volume * 1/2 S:E.
      double vol = 0;
      for (std::int32_t c = 0; c < s->elements.size(); ++c)
        vol += s->elements.volume(c);
      EXPECT_NEAR(vol, 3.0, 1e-12) << what;
      EXPECT_GT(e, 0) << what;
    }
}

// A finite rotation (40 degrees about an oblique axis) is stress-free under
// finite kinematics: forces vanish to round-off (1e-9 of the force of a
// 1e-3 strain, as the rotation is O(1)).
TEST(Solid3D, RigidRotationIsStressFree)
{
  for (auto& mesh : meshes())
  {
    auto s = build(mesh, test::t300(), 45.0, true);
    const auto& x = s->model.mesh.x;
    const double th = 40.0 * std::numbers::pi / 180.0;
    double k[3] = {1, 2, 2};
    const double kn = std::sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
    for (double& v : k)
      v /= kn;
    // Rodrigues: R = I cos + sin [k]x + (1 - cos) k k^T
    double R[3][3];
    const double c = std::cos(th), sn = std::sin(th);
    const double K[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        R[i][j] = (i == j ? c : 0.0) + sn * K[i][j] + (1 - c) * k[i] * k[j];
    std::vector<double> u(x.size()), f(x.size(), 0.0), u1(x.size()), f1(x.size(), 0.0);
    for (std::size_t n = 0; n < x.size() / 3; ++n)
      for (int i = 0; i < 3; ++i)
      {
        u[3 * n + i] =
            R[i][0] * x[3 * n] + R[i][1] * x[3 * n + 1] + R[i][2] * x[3 * n + 2] - x[3 * n + i];
        u1[3 * n + i] = (i == 0 ? 1e-3 : 0.0) * x[3 * n];
      }
    double e = 0, e1 = 0;
    s->elements.add_internal_forces(no_state, u, f, true, std::span(&e, 1), {});
    s->elements.add_internal_forces(no_state, u1, f1, true, std::span(&e1, 1), {});
    double fm = 0, f1m = 0;
    for (std::size_t i = 0; i < f.size(); ++i)
      fm = std::max(fm, std::abs(f[i])), f1m = std::max(f1m, std::abs(f1[i]));
    EXPECT_LT(fm, 1e-9 * f1m);
    EXPECT_LT(std::abs(e), 1e-9 * e1);
    EXPECT_NEAR(s->elements.min_jacobian(u), 1.0, 1e-12);
  }
}

namespace
{
/// Eigenvalues of the assembled small-strain stiffness of a mesh.
Eigen::VectorXd stiffness_eigenvalues(const element::Solid3D& el, std::int32_t nn)
{
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(3 * nn, 3 * nn);
  std::vector<double> k;
  std::vector<std::int32_t> nodes;
  for (std::int32_t c = 0; c < el.size(); ++c)
  {
    el.element_stiffness(c, k, nodes);
    const auto nd = static_cast<int>(3 * nodes.size());
    for (int i = 0; i < nd; ++i)
      for (int j = 0; j < nd; ++j)
        K(3 * nodes[i / 3] + i % 3, 3 * nodes[j / 3] + j % 3) += k[i * nd + j];
  }
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(K, Eigen::EigenvaluesOnly).eigenvalues();
}

int zero_modes(const Eigen::VectorXd& ev)
{
  int n = 0;
  for (int i = 0; i < ev.size(); ++i)
    n += std::abs(ev[i]) < 1e-9 * ev.maxCoeff() ? 1 : 0;
  return n;
}
} // namespace

// Zero-energy modes: a free mesh has exactly the six rigid body modes, for
// every element type (no spurious mechanism, so no hourglass control is
// needed). A single wedge has one more: the relative twist of its two
// triangles about their centroid axis, which the two-point rule does not
// see; it is not shared by two wedges with a common edge, so it is absent
// from a mesh (here 2x2x2 hexahedra cut into 16 wedges, distorted).
TEST(Solid3D, OnlyRigidBodyModesHaveZeroEnergy)
{
  for (auto t : {CellType::tetrahedron4, CellType::wedge6, CellType::hexahedron8})
  {
    auto mesh = mesh::make_box(1.0, 1.0, 1.0, 2, 2, 2, t);
    test::perturb_interior_3d(mesh, 0.1);
    auto s = build(mesh, test::t300(), 30.0, false);
    EXPECT_EQ(zero_modes(stiffness_eigenvalues(s->elements, s->model.mesh.num_nodes())), 6)
        << cell_type_name(t);
  }
  {
    auto mesh = mixed_box(2.0, 1.0, 1.0, 2, 1, 2);
    auto s = build(mesh, test::t300(), 0.0, false);
    EXPECT_EQ(zero_modes(stiffness_eigenvalues(s->elements, s->model.mesh.num_nodes())), 6);
  }
  // One wedge: six rigid modes and the twist.
  mesh::Mesh one;
  one.gdim = 3;
  one.x = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0.5, 1, 0, 0.5, 0, 1, 0.5};
  const std::int32_t w[6] = {0, 1, 2, 3, 4, 5};
  one.add_cell(CellType::wedge6, w);
  auto s = build(one, test::t300(), 0.0, false);
  EXPECT_EQ(zero_modes(stiffness_eigenvalues(s->elements, 6)), 7);
}

// Lumped mass: the total is rho times the volume (exact), every node gets a
// positive share, and an undistorted wedge gives rho V / 6 to each node.
TEST(Solid3D, LumpedMassIsPositiveAndTotalsRhoV)
{
  for (auto& mesh : meshes())
  {
    auto s = build(mesh, test::t300(), 0.0, true);
    std::vector<double> m(s->model.mesh.num_nodes(), 0.0);
    s->elements.add_lumped_mass(m);
    double total = 0;
    for (double v : m)
    {
      EXPECT_GT(v, 0);
      total += v;
    }
    EXPECT_NEAR(total, test::t300().rho * 3.0, 1e-12 * test::t300().rho * 3.0);
  }
  auto s = build(mesh::make_box(1, 1, 1, 1, 1, 1, CellType::wedge6), test::t300(), 0.0, true);
  std::vector<double> m(8, 0.0);
  s->elements.add_lumped_mass(m);
  // Nodes 0 and 2... of the cube: corners 0 and 2 (on the cut) get two wedges' shares.
  const double share = test::t300().rho * 0.5 / 6;
  EXPECT_NEAR(m[0], 2 * share, 1e-12 * share);
  EXPECT_NEAR(m[1], share, 1e-12 * share);
}

// The element bound of the stable step is a lower bound of the true
// central-difference limit 2 / sqrt(lambda_max(M^-1 K)) of the assembled
// mesh (the element eigenvalue inequality), and a tight one (within a
// factor 2: the bound is what sets the time step of every run).
TEST(Solid3D, ElementStableStepBoundsTheAssembledLimit)
{
  for (auto& mesh : meshes())
  {
    auto s = build(mesh, test::t300(), 30.0, false);
    const auto nn = s->model.mesh.num_nodes();
    const auto bound = s->elements.stable_time_step(s->model.mesh.x);
    std::vector<double> m(nn, 0.0);
    s->elements.add_lumped_mass(m);
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(3 * nn, 3 * nn);
    std::vector<double> k;
    std::vector<std::int32_t> nodes;
    for (std::int32_t c = 0; c < s->elements.size(); ++c)
    {
      s->elements.element_stiffness(c, k, nodes);
      const auto nd = static_cast<int>(3 * nodes.size());
      for (int i = 0; i < nd; ++i)
        for (int j = 0; j < nd; ++j)
          K(3 * nodes[i / 3] + i % 3, 3 * nodes[j / 3] + j % 3) +=
              k[i * nd + j] / std::sqrt(m[nodes[i / 3]] * m[nodes[j / 3]]);
    }
    const double lmax = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(K, Eigen::EigenvaluesOnly)
                            .eigenvalues()
                            .maxCoeff();
    const double dt_true = 2 / std::sqrt(lmax);
    EXPECT_LE(bound.dt, dt_true * (1 + 1e-12));
    EXPECT_GT(bound.dt, 0.5 * dt_true);
    EXPECT_GT(bound.min_altitude, 0);
    std::printf("%s: element bound %.4g s, assembled limit %.4g s (ratio %.3f)\n",
                mesh.cell_type == CellType::mixed ? "mixed" : cell_type_name(mesh.cell_type),
                bound.dt, dt_true, bound.dt / dt_true);
  }
}

// Small-strain forces are K u, and the strain energy is 1/2 u.K.u.
TEST(Solid3D, SmallStrainForcesAreStiffnessTimesDisplacement)
{
  for (auto& mesh : meshes())
  {
    auto s = build(mesh, test::t300(), -20.0, false);
    const auto nd = s->model.mesh.x.size();
    std::vector<double> u(nd), f(nd, 0.0), ku(nd, 0.0);
    unsigned seed = 7;
    for (auto& v : u)
    {
      seed = seed * 1664525u + 1013904223u;
      v = 1e-3 * (static_cast<double>(seed >> 8) / (1u << 24) - 0.5);
    }
    double e = 0;
    s->elements.add_internal_forces(no_state, u, f, true, std::span(&e, 1), {});
    std::vector<double> k;
    std::vector<std::int32_t> nodes;
    for (std::int32_t c = 0; c < s->elements.size(); ++c)
    {
      s->elements.element_stiffness(c, k, nodes);
      const auto n = static_cast<int>(3 * nodes.size());
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          ku[3 * nodes[i / 3] + i % 3] += k[i * n + j] * u[3 * nodes[j / 3] + j % 3];
    }
    double fm = 0, err = 0, uku = 0;
    for (std::size_t i = 0; i < nd; ++i)
    {
      fm = std::max(fm, std::abs(ku[i]));
      err = std::max(err, std::abs(ku[i] - f[i]));
      uku += u[i] * ku[i];
    }
    EXPECT_LT(err, 1e-12 * fm);
    EXPECT_NEAR(e, 0.5 * uku, 1e-12 * std::abs(uku));
  }
}

// The compact kernel of affine wedges (top = bottom translated, the wedges
// of extruded ply meshes) computes the same forces and energy as the
// general two-point kernel, small and finite strain, on a mesh of oblique
// (sheared) prisms with a ply at 30 degrees: to round-off (1e-12).
TEST(Solid3D, AffineWedgeKernelAgreesWithTheGeneralOne)
{
  for (const bool sheared : {true, false})
    for (bool finite : {false, true})
    {
      auto mesh = mesh::make_box(2.0, 1.5, 1.0, 4, 3, 2, CellType::wedge6);
      for (std::int32_t n = 0; n < mesh.num_nodes(); ++n)
      {
        const double x = mesh.x[3 * n], y = mesh.x[3 * n + 1], z = mesh.x[3 * n + 2];
        // A non-uniform in-plane map, the same on every layer; sheared: the
        // layers also slide (oblique prisms) and tilt.
        const double s = sheared ? 1.0 : 0.0;
        mesh.x[3 * n] = x + s * 0.3 * z + 0.1 * y * y;
        mesh.x[3 * n + 1] = y + s * 0.2 * z + 0.05 * x * y;
        mesh.x[3 * n + 2] = z + s * 0.1 * x;
      }
      auto m = test::model_on(mesh, test::t300(), 30.0);
      element::Solid3D a, b;
      const auto& mm = m.mesh;
      a.build(mm.x, mm.cells, mm.offsets(), mm.types(), m.section_of_cell, m.sections, "t", finite,
              256, true);
      b.build(mm.x, mm.cells, mm.offsets(), mm.types(), m.section_of_cell, m.sections, "t", finite,
              256, false);
      ASSERT_EQ(a.groups().size(), 1u);
      EXPECT_TRUE(a.groups()[0].affine);
      EXPECT_EQ(a.groups()[0].zaligned, !sheared);
      EXPECT_FALSE(b.groups()[0].affine);
      std::vector<double> u(mm.x.size()), fa(u.size(), 0.0), fb(u.size(), 0.0);
      unsigned seed = 3;
      for (auto& v : u)
      {
        seed = seed * 1664525u + 1013904223u;
        v = 2e-2 * (static_cast<double>(seed >> 8) / (1u << 24) - 0.5);
      }
      double ea = 0, eb = 0;
      a.add_internal_forces(no_state, u, fa, true, std::span(&ea, 1), {});
      b.add_internal_forces(no_state, u, fb, true, std::span(&eb, 1), {});
      double fm = 0, err = 0;
      for (std::size_t i = 0; i < u.size(); ++i)
        fm = std::max(fm, std::abs(fb[i])), err = std::max(err, std::abs(fa[i] - fb[i]));
      EXPECT_LT(err, 1e-12 * fm) << (finite ? "finite" : "small");
      EXPECT_NEAR(ea, eb, 1e-12 * eb);
      EXPECT_NEAR(a.stable_time_step(mm.x).dt, b.stable_time_step(mm.x).dt, 1e-12);
      EXPECT_LT(a.memory_bytes(), b.memory_bytes());
    }
}
