#include "delamination_support.h"

#include "io/atomic_file.h"
#include "material/material_library.h"
#include "mesh/mesh.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

#include "model_builder.h"

namespace fdem::verification
{

material::ElasticMaterial as4_peek()
{
  static const auto mat =
      material::read_material_library(material::default_library_path()).at("AS4/PEEK");
  return mat;
}

double williams_chi()
{
  const auto mat = as4_peek();
  const double Gamma = 1.18 * std::sqrt(mat.E1 * mat.E2) / mat.G13;
  const double r = Gamma / (1 + Gamma);
  return std::sqrt(mat.E1 / (11 * mat.G13) * (3 - 2 * r * r));
}

void EnergyErrorMonitor::update(const solver::ExplicitSolver& solver)
{
  if (solver.station_step() < energy_error_from_station)
    return;
  const double e = solver.energies().error();
  if (!(e <= max)) // also a NaN
    max = e, time = solver.station_time();
}

double Curve::peak_load() const
{
  return load.empty() ? 0.0 : *std::max_element(load.begin(), load.end());
}

double Curve::stiffness(double lo, double hi) const
{
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < delta.size(); ++i)
    if (delta[i] >= lo && delta[i] <= hi)
      sxy += delta[i] * load[i], sxx += delta[i] * delta[i];
  return sxx > 0 ? sxy / sxx : std::numeric_limits<double>::quiet_NaN();
}

Curve Curve::smoothed(double half_window) const
{
  Curve c = *this;
  for (std::size_t i = 0; i < delta.size(); ++i)
  {
    double sum = 0;
    int n = 0;
    for (std::size_t j = 0; j < delta.size(); ++j)
      if (std::abs(delta[j] - delta[i]) <= half_window)
        sum += load[j], ++n;
    c.load[i] = sum / n;
  }
  return c;
}

double Curve::load_at(double d) const
{
  for (std::size_t i = 1; i < delta.size(); ++i)
    if ((delta[i - 1] - d) * (delta[i] - d) <= 0 && delta[i] != delta[i - 1])
    {
      const double w = (d - delta[i - 1]) / (delta[i] - delta[i - 1]);
      return load[i - 1] + w * (load[i] - load[i - 1]);
    }
  return std::numeric_limits<double>::quiet_NaN();
}

void write_curve(const std::filesystem::path& file, const Curve& c,
                 const std::function<double(double)>& theory,
                 const std::function<double(double)>& corrected)
{
  std::filesystem::create_directories(file.parent_path());
  io::AtomicTextFile out(file);
  out.write(corrected ? "t_s,delta_mm,load_N,crack_mm,fracture_Nmm,load_theory_N,load_corrected_N\n"
                      : "t_s,delta_mm,load_N,crack_mm,fracture_Nmm,load_theory_N\n");
  for (std::size_t i = 0; i < c.t.size(); ++i)
  {
    out.write(fmt::format(
        "{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}", c.t[i], c.delta[i], c.load[i], c.crack[i],
        i < c.fracture.size() ? c.fracture[i] : std::numeric_limits<double>::quiet_NaN(),
        theory(c.delta[i])));
    out.write(corrected ? fmt::format(",{:.6e}\n", corrected(c.delta[i])) : std::string("\n"));
  }
  out.commit();
}

namespace
{
/// Two ply meshes of the same length: the lower one with `layers` square
/// cells through `arm`, the upper one `upper_dx` times longer cells along
/// x (non-matching). Bodies "a" (lower, y in [0, arm]) and "b" (upper).
model::Model two_plies(double length, double arm, double width, int layers, double aspect,
                       double upper_dx, double x0)
{
  const double dx = arm / layers / aspect;
  const int nx = static_cast<int>(std::lround(length / dx));
  const int nxu = static_cast<int>(std::lround(length / (dx * upper_dx)));
  auto lower = mesh::make_rectangle(length, arm, nx, layers);
  auto upper = mesh::make_rectangle(length, arm, nxu, layers);
  for (std::size_t i = 0; i < lower.x.size(); i += 2)
    lower.x[i] += x0;
  auto m = test::two_bodies(std::move(lower), std::move(upper), x0, arm, as4_peek(), {});
  m.contacts.clear();
  m.sections[0].thickness = width;
  m.finite_strain = false;
  return m;
}

/// Bonds of the two plies' facing faces; nodes with x < crack_tip start failed.
contact::InterfaceSpec ply_interface(const model::Model& m, double crack_tip, double penalty)
{
  contact::InterfaceSpec sp;
  sp.body_a = 0;
  sp.body_b = 1;
  sp.tolerance = 1e-6;
  sp.name = "plies";
  sp.law = {penalty, 80.0, 100.0, 0.969, 1.719, 2.284, contact::MixedMode::benzeggagh_kenane};
  for (const char* g : {"top", "bottom_b"})
    for (auto n : m.mesh.find_group(g)->nodes)
      if (m.mesh.x[2 * n] < crack_tip - 1e-9)
        sp.cracked_nodes.push_back(n);
  std::sort(sp.cracked_nodes.begin(), sp.cracked_nodes.end());
  return sp;
}

std::int32_t nearest_node(const model::Model& m, const char* group, double x, double y)
{
  std::int32_t best = -1;
  double d2 = 1e300;
  for (auto n : m.mesh.find_group(group)->nodes)
  {
    const double dx = m.mesh.x[2 * n] - x, dy = m.mesh.x[2 * n + 1] - y;
    if (dx * dx + dy * dy < d2)
      d2 = dx * dx + dy * dy, best = n;
  }
  return best;
}

/// Crack length: the largest x of a failed bond, from the crack's start x0.
double crack_length(const solver::ExplicitSolver& s, double x0)
{
  const auto& b = s.bonds();
  double tip = x0;
  for (std::size_t i = 0; i < b.bond_nodes().size(); ++i)
    if (b.damage()[i] >= 1)
      tip = std::max(tip, s.coordinates()[2 * b.bond_nodes()[i]]);
  return tip - x0;
}

/// Run `m` to t_end, recording `samples` evenly spaced stations: the time,
/// then whatever `record` adds; the run's energy error, steps and cells.
template <class Record>
Curve sample_run(const model::Model& m, double t_end, int samples, Record record)
{
  solver::ExplicitSolver solver(m);
  const double sample = t_end / samples;
  Curve c;
  EnergyErrorMonitor audit;
  double next = 0;
  while (solver.station_time() < t_end)
  {
    solver.step(t_end);
    audit.update(solver);
    if (solver.station_time() + 1e-15 < next)
      continue;
    next += sample;
    const auto& e = solver.energies();
    c.t.push_back(solver.station_time());
    c.kinetic.push_back(e.kinetic);
    c.work.push_back(e.external_work);
    c.fracture.push_back(e.fracture);
    record(solver, c);
  }
  c.energy_error = solver.energies().error();
  c.max_energy_error = audit.max;
  c.max_energy_error_time = audit.time;
  c.abrupt_release = solver.energies().abrupt_release;
  c.steps = solver.step_count();
  c.cells = solver.elements().size();
  return c;
}
} // namespace

// ---------------------------------------------------------------- DCB

DcbTheory::DcbTheory(const DcbSpec& s)
{
  E11 = as4_peek().E1;
  chiH = williams_chi() * s.arm;
  I = s.width * s.arm * s.arm * s.arm / 12;
  a0 = s.crack;
  GIc = 0.969;
  b = s.width;
}

double DcbTheory::critical_load() const
{
  return std::sqrt(GIc * b * E11 * I) / (a0 + chiH);
}

double DcbTheory::critical_opening() const
{
  const double A = a0 + chiH;
  return 2 * critical_load() * A * A * A / (3 * E11 * I);
}

double DcbTheory::crack(double d) const
{
  // delta = 2 sqrt(GIc b E I) A^2 / (3 E I) on the propagation branch.
  const double K = std::sqrt(GIc * b * E11 * I);
  return std::max(a0, std::sqrt(3 * E11 * I * d / (2 * K)) - chiH);
}

double DcbTheory::load(double d) const
{
  const double A0 = a0 + chiH;
  const double linear = 3 * E11 * I * d / (2 * A0 * A0 * A0);
  const double K = std::sqrt(GIc * b * E11 * I);
  const double A = std::sqrt(3 * E11 * I * std::max(d, 0.0) / (2 * K));
  return A > A0 ? K / A : linear;
}

Curve run_dcb(const DcbSpec& s)
{
  auto m = two_plies(s.length, s.arm, s.width, s.layers, s.aspect, s.upper_dx, 0.0);
  m.interfaces.push_back(ply_interface(m, s.crack, s.penalty));
  // Load blocks: the arm ends move apart in y (x free, so the end sections
  // can rotate as under a hinge); the far corner of the lower arm holds x.
  m.functions.emplace_back("ramp", std::vector<double>{0, s.ramp}, std::vector<double>{0, 1});
  std::vector<std::size_t> upper_load;
  for (auto n : m.mesh.find_group("left")->nodes)
    m.constraints.push_back(
        {2 * n + 1, model::ConstraintKind::velocity, -0.5 * s.opening_rate, 1, "lower arm end"});
  for (auto n : m.mesh.find_group("left_b")->nodes)
  {
    upper_load.push_back(m.constraints.size());
    m.constraints.push_back(
        {2 * n + 1, model::ConstraintKind::velocity, 0.5 * s.opening_rate, 1, "upper arm end"});
  }
  m.constraints.push_back(
      {2 * nearest_node(m, "bottom", s.length, 0), model::ConstraintKind::fixed, 0.0, 0, "corner"});
  m.mass_damping = s.damping;
  const auto lo = nearest_node(m, "left", 0, s.arm / 2);
  const auto up = nearest_node(m, "left_b", 0, 1.5 * s.arm);

  const double t_end = s.opening / s.opening_rate + 0.5 * s.ramp;
  return sample_run(m, t_end, 400,
                    [&](const solver::ExplicitSolver& solver, Curve& c)
                    {
                      double P = 0;
                      for (auto i : upper_load)
                        P += solver.reactions()[i];
                      c.delta.push_back(solver.displacement_at_station(2 * up + 1) -
                                        solver.displacement_at_station(2 * lo + 1));
                      c.load.push_back(P);
                      c.crack.push_back(crack_length(solver, 0.0));
                    });
}

// ---------------------------------------------------------------- ENF

// The corrected crack length a + 0.42 chi h: Wang and Williams, Corrections
// for mode II fracture toughness specimens of composite materials, Compos.
// Sci. Technol. 43 (1992) 251-256, as used for the mode II part of the
// mixed-mode bending test in ASTM D6671/D6671M (section 3.3; the ENF limit
// of its eqs 10-13: C = (3 (a + 0.42 chi h)^3 + 2 L^3) / (8 E11 B h^3),
// G_II = 9 P^2 (a + 0.42 chi h)^2 / (16 B^2 h^3 E11)). chi is the DCB's
// (williams_chi).
EnfTheory::EnfTheory(const EnfSpec& s, bool corrected)
{
  const auto mat = as4_peek();
  E11 = mat.E1;
  G13 = mat.G13;
  h = s.arm;
  B = s.width;
  L = s.half_span;
  a0 = s.crack;
  GIIc = 1.719;
  da = corrected ? 0.42 * williams_chi() * h : 0.0;
}

double EnfTheory::compliance(double a) const
{
  const double ae = a + da;
  return (3 * ae * ae * ae + 2 * L * L * L) / (8 * E11 * B * h * h * h) +
         3 * L / (10 * B * h * G13);
}

double EnfTheory::propagation_load(double a) const
{
  return std::sqrt(16 * B * B * h * h * h * E11 * GIIc) / (3 * (a + da));
}

double EnfTheory::load(double d) const
{
  const double dc = compliance(a0) * critical_load();
  if (d <= dc)
    return d / compliance(a0);
  auto delta = [&](double a) { return compliance(a) * propagation_load(a); };
  if (d > delta(L))
    return std::numeric_limits<double>::quiet_NaN();
  double lo = a0, hi = L;
  for (int i = 0; i < 100; ++i)
  {
    const double mid = 0.5 * (lo + hi);
    (delta(mid) < d ? lo : hi) = mid;
  }
  return propagation_load(0.5 * (lo + hi));
}

EquivalentCrack equivalent_crack(const Curve& c, const EnfSpec& s, double C0)
{
  const EnfTheory th(s);
  const double h = s.arm, B = s.width, L = s.half_span, a0 = s.crack;
  const double Cs = 3 * L / (10 * B * h * th.G13); // shear part of C(a)
  EquivalentCrack e;
  e.Ef = (3 * a0 * a0 * a0 + 2 * L * L * L) / (8 * B * h * h * h) / (C0 - Cs);
  e.a.resize(c.delta.size());
  e.G.resize(c.delta.size());
  for (std::size_t i = 0; i < c.delta.size(); ++i)
  {
    const double P = c.load[i];
    const double r = P > 0 ? (c.delta[i] / P - Cs) / (C0 - Cs) : 1.0;
    e.a[i] = std::cbrt(r * a0 * a0 * a0 + 2.0 / 3.0 * L * L * L * (r - 1));
    e.G[i] = 9 * P * P * e.a[i] * e.a[i] / (16 * B * B * e.Ef * h * h * h);
  }
  return e;
}

Curve run_enf(const EnfSpec& s)
{
  // Supports at x = 0 and 2L under the lower ply, the load at x = L on the
  // upper ply; the crack runs from the specimen's end (x = -overhang) to a0.
  const double length = 2 * s.half_span + 2 * s.overhang;
  auto m = two_plies(length, s.arm, s.width, s.layers, s.aspect, s.upper_dx, -s.overhang);
  m.interfaces.push_back(ply_interface(m, s.crack, s.penalty));
  m.interfaces.back().law.shear_strength = s.shear_strength;
  // Contact of the crack faces (frictionless by default: they are pressed
  // together near the supports and slide).
  m.contacts.push_back(
      {0, 1, {s.contact_penalty, s.friction > 0 ? s.contact_penalty : 0.0, s.friction}});
  m.functions.emplace_back("ramp", std::vector<double>{0, s.ramp}, std::vector<double>{0, 1});
  const auto left = nearest_node(m, "bottom", 0, 0);
  const auto right = nearest_node(m, "bottom", 2 * s.half_span, 0);
  m.constraints.push_back({2 * left + 1, model::ConstraintKind::fixed, 0.0, 0, "support"});
  m.constraints.push_back({2 * right + 1, model::ConstraintKind::fixed, 0.0, 0, "support"});
  m.constraints.push_back({2 * right, model::ConstraintKind::fixed, 0.0, 0, "support"});
  const auto load = nearest_node(m, "top_b", s.half_span, 2 * s.arm);
  const std::size_t load_constraint = m.constraints.size();
  m.constraints.push_back(
      {2 * load + 1, model::ConstraintKind::velocity, -s.deflection_rate, 1, "load"});
  m.mass_damping = s.damping;
  // Deflection of the beam's axis: the mid-plane under the load relative
  // to the mid-plane over the supports (local indentation left out).
  const auto mid = nearest_node(m, "top", s.half_span, s.arm);
  const auto over_left = nearest_node(m, "top", 0, s.arm);
  const auto over_right = nearest_node(m, "top", 2 * s.half_span, s.arm);

  const double t_end = s.deflection / s.deflection_rate + 0.5 * s.ramp;
  // 1500 samples: the propagation branch spans only 6% of the deflection.
  return sample_run(m, t_end, 1500,
                    [&](const solver::ExplicitSolver& solver, Curve& c)
                    {
                      auto uy = [&](std::int32_t n)
                      { return solver.displacement_at_station(2 * n + 1); };
                      c.delta.push_back(0.5 * (uy(over_left) + uy(over_right)) - uy(mid));
                      c.load.push_back(-solver.reactions()[load_constraint]);
                      c.crack.push_back(crack_length(solver, -s.overhang) - s.overhang);
                    });
}

} // namespace fdem::verification
