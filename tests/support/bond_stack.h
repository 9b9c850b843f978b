#pragma once
/// The two stacked plies of the bonded-interface unit tests
/// (test_bonds_2d.cpp, test_bonds_3d.cpp): two bodies meshed on their own
/// (the cells of group "domain_b" are body 1, the rest body 0), their
/// interface a plane normal to the last axis, and the AS4/PEEK law.

#include "contact/bonded_interface.h"
#include "mesh/bodies.h"
#include "mesh/mesh.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace fdem::test
{

/// AS4/PEEK interface: K = 1e5 N/mm^3, N = 80, S = 100 MPa, GIc = 0.969,
/// GIIc = 1.719 N/mm, eta = 2.284.
inline contact::CohesiveLaw as4_peek()
{
  return {1e5, 80.0, 100.0, 0.969, 1.719, 2.284, contact::MixedMode::benzeggagh_kenane};
}

struct BondStack
{
  mesh::Mesh m;
  std::vector<std::int32_t> node_body;
  mesh::Surface surface;
  double interface = 0; ///< its coordinate along the last axis
  int dim() const { return m.gdim; }
  std::int32_t num_nodes() const { return m.num_nodes(); }
  std::span<const double> x0() const { return m.x; }
  bool on_interface(std::int32_t n) const
  {
    return std::abs(m.x[dim() * n + dim() - 1] - interface) < 1e-12;
  }
};

/// The stack on mesh m (2D: every cell `thickness` thick; 3D: unused).
inline BondStack bond_stack(mesh::Mesh m, double interface, double thickness = 1)
{
  BondStack s;
  s.m = std::move(m);
  s.interface = interface;
  std::vector<std::int32_t> body_of_cell(s.m.num_cells(), 0);
  for (auto c : s.m.find_group("domain_b")->cells)
    body_of_cell[c] = 1;
  s.node_body.assign(s.m.num_nodes(), -1);
  for (std::int32_t c = 0; c < s.m.num_cells(); ++c)
    for (auto n : s.m.cell(c))
      s.node_body[n] = body_of_cell[c];
  if (s.dim() == 2)
  {
    const std::vector<double> cell_t(s.m.num_cells(), thickness);
    s.surface = mesh::extract_surface(2, s.m.cells, {}, {}, cell_t, s.m.num_nodes());
  }
  else
    s.surface =
        mesh::extract_surface(3, s.m.cells, s.m.offsets(), s.m.types(), {}, s.m.num_nodes());
  return s;
}

/// The interface between bodies 0 and 1 with the AS4/PEEK law.
inline contact::InterfaceSpec bond_spec(double tolerance, bool transition = false,
                                        std::vector<std::int32_t> cracked = {})
{
  contact::InterfaceSpec sp;
  sp.body_a = 0, sp.body_b = 1;
  sp.law = as4_peek();
  sp.tolerance = tolerance;
  sp.transition = transition;
  sp.cracked_nodes = std::move(cracked);
  sp.name = "ply 0 / ply 1";
  return sp;
}

/// u = d on the nodes of the top body, 0 below.
template <int D> std::vector<double> move_top(const BondStack& s, const std::array<double, D>& d)
{
  std::vector<double> u(s.m.x.size(), 0.0);
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
    if (s.node_body[n] == 1)
      for (int i = 0; i < D; ++i)
        u[D * n + i] = d[i];
  return u;
}

/// The resultant of the forces the bonds apply to one body (f holds minus
/// the forces).
template <int D>
std::array<double, D> force_on(const BondStack& s, const std::vector<double>& f, std::int32_t body)
{
  std::array<double, D> r{};
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
    if (s.node_body[n] == body)
      for (int i = 0; i < D; ++i)
        r[i] -= f[D * n + i];
  return r;
}

} // namespace fdem::test
