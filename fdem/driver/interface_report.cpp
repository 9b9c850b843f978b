#include "driver/interface_report.h"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace fdem::driver
{

namespace
{
/// The smallest Young's modulus along the global axes of a section: the
/// inverse of the largest normal compliance (2D: plane stress; 3D: the
/// full 6 x 6 stiffness).
double smallest_modulus(const element::Section& s, int dim)
{
  if (dim == 2)
  {
    const Eigen::Matrix3d Q =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(s.Q.data());
    const Eigen::Matrix3d S = Q.inverse();
    return 1.0 / std::max(S(0, 0), S(1, 1));
  }
  const Eigen::Matrix<double, 6, 6> C =
      Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(s.C.data());
  const Eigen::Matrix<double, 6, 6> S = C.inverse();
  return 1.0 / std::max({S(0, 0), S(1, 1), S(2, 2)});
}

double median(std::vector<double> v)
{
  if (v.empty())
    return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}
} // namespace

std::vector<InterfaceReport> interface_reports(const model::Model& model,
                                               const solver::ExplicitSolver& solver)
{
  const int dim = solver.dim();
  std::vector<InterfaceReport> out(model.interfaces.size());
  // Smallest modulus and a thickness (2D) per body, from its cells' sections.
  std::vector<double> body_e(model.bodies.size(), std::numeric_limits<double>::infinity());
  std::vector<double> body_t(model.bodies.size(), 1.0);
  const auto sec = solver.cell_section();
  const auto body = solver.cell_body();
  for (std::size_t c = 0; c < sec.size(); ++c)
  {
    const auto& s = model.sections[sec[c]];
    body_e[body[c]] = std::min(body_e[body[c]], smallest_modulus(s, dim));
    body_t[body[c]] = s.thickness;
  }
  {
    const auto& bonds = solver.bonds();
    const auto iface = bonds.bond_interface();
    const auto nodes = bonds.bond_nodes();
    const auto area = bonds.bond_area();
    const auto& cracked = bonds.initially_cracked();
    std::vector<std::vector<double>> spacing(out.size());
    for (std::size_t i = 0; i < iface.size(); ++i)
    {
      auto& r = out[iface[i]];
      ++r.bonds;
      r.area += area[i];
      // Each pass carries half of the node's tributary area.
      const double t = body_t[solver.node_body()[nodes[i]]];
      spacing[iface[i]].push_back(dim == 2 ? 2 * area[i] / t : std::sqrt(2 * area[i]));
    }
    for (std::size_t k = 0; k < out.size(); ++k)
    {
      out[k].initially_cracked = k < cracked.size() ? cracked[k] : 0;
      out[k].spacing = median(spacing[k]);
    }
  }
  for (std::size_t k = 0; k < out.size(); ++k)
  {
    const auto& sp = model.interfaces[k];
    auto& r = out[k];
    r.name = sp.name;
    r.transition = sp.transition;
    if (sp.transition)
      continue;
    const double E = std::min(body_e[sp.body_a], body_e[sp.body_b]);
    const auto& law = sp.law;
    r.zone_mode_i = E * law.GIc / (law.normal_strength * law.normal_strength);
    r.zone_mode_ii = E * law.GIIc / (law.shear_strength * law.shear_strength);
    r.elements_in_zone = r.spacing > 0 ? std::min(r.zone_mode_i, r.zone_mode_ii) / r.spacing : 0.0;
  }
  return out;
}

std::vector<std::string> interface_warnings(const model::Model& model,
                                            const std::vector<InterfaceReport>& reports)
{
  std::vector<std::string> w;
  for (std::size_t k = 0; k < reports.size(); ++k)
  {
    const auto& r = reports[k];
    const auto& sp = model.interfaces[k];
    if (r.bonds > 0 && r.initially_cracked == r.bonds)
      w.push_back(fmt::format("{}: interfaces[{}] ('{}'): the initial crack covers all {} bonds: "
                              "the interface starts fully debonded (contact only)",
                              sp.crack_where.empty() ? model.file : sp.crack_where, k, r.name,
                              r.bonds));
    if (!r.transition && r.bonds > 0 && r.elements_in_zone < min_elements_in_zone)
      w.push_back(fmt::format(
          "{}: interfaces[{}] ('{}'): the cohesive zone (E Gc / strength^2: mode I {:.3g} mm, "
          "mode II {:.3g} mm) spans {:.2g} elements of {:.3g} mm, fewer than {:g}: the crack will "
          "advance in bursts; refine the mesh along the interface to {:.3g} mm or lower the "
          "strengths",
          model.file, k, r.name, r.zone_mode_i, r.zone_mode_ii, r.elements_in_zone, r.spacing,
          min_elements_in_zone, std::min(r.zone_mode_i, r.zone_mode_ii) / min_elements_in_zone));
  }
  return w;
}

} // namespace fdem::driver
