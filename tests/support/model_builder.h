#pragma once
/// Building small models in code for unit tests (no files involved).

#include "material/elastic_material.h"
#include "mesh/mesh.h"
#include "model/model.h"

#include <algorithm>
#include <cstdint>
#include <utility>

namespace fdem::test
{

inline material::ElasticMaterial isotropic(double E, double nu, double rho)
{
  material::ElasticMaterial m;
  m.name = "iso";
  m.E1 = m.E2 = m.E3 = E;
  m.nu12 = m.nu13 = m.nu23 = nu;
  m.G12 = m.G13 = m.G23 = E / (2 * (1 + nu));
  m.rho = rho;
  return m;
}

inline material::ElasticMaterial t300()
{
  material::ElasticMaterial m;
  m.name = "T300";
  m.orthotropic = true;
  m.E1 = 146800;
  m.E2 = m.E3 = 11400;
  m.G12 = m.G13 = 6184;
  m.G23 = 4380;
  m.nu12 = m.nu13 = m.nu23 = 0.3;
  m.rho = 1.55e-9;
  return m;
}

/// T800/P2302-19 (paper Table 2, with the library's assumed G12, G23, nu23).
inline material::ElasticMaterial t800()
{
  material::ElasticMaterial m;
  m.name = "T800/P2302-19";
  m.orthotropic = true;
  m.E1 = 152400;
  m.E2 = m.E3 = 10700;
  m.G12 = m.G13 = 5600;
  m.G23 = 3700;
  m.nu12 = m.nu13 = 0.35;
  m.nu23 = 0.45;
  m.rho = 1.55e-9;
  return m;
}

/// A model on a given mesh, one section, no loads or constraints.
inline model::Model model_on(mesh::Mesh mesh, const material::ElasticMaterial& mat,
                             double angle = 0, double thickness = 1)
{
  model::Model m;
  m.file = "test";
  m.mesh = std::move(mesh);
  mesh::reorder_for_locality(m.mesh);
  element::Section s;
  s.name = "domain";
  s.Q = material::rotate(material::plane_stress_stiffness(mat), angle);
  s.C = material::rotate_about_z(material::stiffness_3d(mat), angle);
  s.rho = mat.rho;
  s.thickness = thickness;
  m.sections = {s};
  m.section_of_cell.assign(m.mesh.num_cells(), 0);
  m.functions = {model::TimeFunction()};
  m.initial_velocity.assign(m.mesh.x.size(), 0.0);
  m.time.end = 1.0;
  return m;
}

/// Perturb the interior nodes of a 3D mesh (those strictly inside its
/// bounding box) by up to amplitude / 2 in each direction.
inline void perturb_interior_3d(mesh::Mesh& m, double amplitude, unsigned seed = 1)
{
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::int32_t n = 0; n < m.num_nodes(); ++n)
    for (int d = 0; d < 3; ++d)
      lo[d] = std::min(lo[d], m.x[3 * n + d]), hi[d] = std::max(hi[d], m.x[3 * n + d]);
  unsigned s = seed;
  auto rnd = [&s]
  {
    s = s * 1664525u + 1013904223u;
    return static_cast<double>(s >> 8) / static_cast<double>(1u << 24) - 0.5;
  };
  for (std::int32_t n = 0; n < m.num_nodes(); ++n)
  {
    bool inside = true;
    for (int d = 0; d < 3; ++d)
    {
      const double tol = 1e-12 * (hi[d] - lo[d]);
      inside = inside && m.x[3 * n + d] - lo[d] > tol && hi[d] - m.x[3 * n + d] > tol;
    }
    if (inside)
      for (int d = 0; d < 3; ++d)
        m.x[3 * n + d] += amplitude * rnd();
  }
}

/// Perturb interior nodes of a structured rectangle mesh so that it is irregular.
inline void perturb_interior(mesh::Mesh& m, double amplitude, unsigned seed = 1)
{
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (std::int32_t n = 0; n < m.num_nodes(); ++n)
    for (int d = 0; d < 2; ++d)
      lo[d] = std::min(lo[d], m.x[2 * n + d]), hi[d] = std::max(hi[d], m.x[2 * n + d]);
  unsigned s = seed;
  auto rnd = [&s]
  {
    s = s * 1664525u + 1013904223u;
    return static_cast<double>(s >> 8) / static_cast<double>(1u << 24) - 0.5;
  };
  for (std::int32_t n = 0; n < m.num_nodes(); ++n)
  {
    const double x = m.x[2 * n], y = m.x[2 * n + 1];
    const double tol = 1e-12 * (hi[0] - lo[0]);
    if (x - lo[0] > tol && hi[0] - x > tol && y - lo[1] > tol && hi[1] - y > tol)
    {
      m.x[2 * n] += amplitude * rnd();
      m.x[2 * n + 1] += amplitude * rnd();
    }
  }
}

inline void fix_group(model::Model& m, const char* group, int component)
{
  for (auto n : m.mesh.find_group(group)->nodes)
    m.constraints.push_back({2 * n + component, model::ConstraintKind::fixed, 0.0, 0, group});
}

/// Two rectangles as two discrete bodies of one model; b is shifted by
/// (dx, dy). Groups of b are renamed "<name>_b".
inline model::Model two_bodies(mesh::Mesh a, mesh::Mesh b, double dx, double dy,
                               const material::ElasticMaterial& mat, contact::ContactLaw law)
{
  mesh::append(a, b, dx, dy, "_b");
  auto m = test::model_on(std::move(a), mat);
  m.bodies = {"a", "b"};
  m.body_of_cell.assign(m.mesh.num_cells(), 0);
  for (auto c : m.mesh.find_group("domain_b")->cells)
    m.body_of_cell[c] = 1;
  m.contacts.push_back({0, 1, law});
  return m;
}

} // namespace fdem::test
