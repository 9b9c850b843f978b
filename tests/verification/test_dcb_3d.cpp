// Verification (3D): the double cantilever beam (DCB, mode I) of
// test_delamination.cpp as a 3D model with non-matching ply meshes, through
// the model-file path (a gmsh .geo and a .toml written into a scratch folder,
// model::read_model, the solver), against the modified beam theory of
// shared/reference/verification.md (the 2D test's DcbTheory).
//
// Specimen: the 2D test's, AS4/PEEK, 60 mm long, two 1.5 mm arms,
// a0 = 25 mm, but narrow: width b = 0.5 mm, one element across it, free
// sides (the bending modulus is then E11, as in plane stress). Each arm is a
// discrete body, a transfinite x-y surface of triangles extruded through the
// arm's thickness in layers of wedges (cells twice as long as the layers are
// thick: the two-point wedge does not lock in bending, so the layers can be
// few while the cells along the interface resolve the cohesive zone). The
// upper arm's cells are 1.2 times longer than the lower's, so the interface
// nodes do not match (they coincide at x = 0 and x = L only, as in 2D). Each
// arm's surface is split at its last node before a0 so that the initial
// crack is a physical surface group (the [[interfaces]] initial_crack): the
// bonds of the nodes with x < a0 start failed, as in 2D. One [[interfaces]]
// entry bonds the arms with the 2D law: K = 1e5 N/mm^3, N = 80, T = 100 MPa,
// GIc = 0.969, GIIc = 1.719 N/mm, B-K eta = 2.284. The loaded end faces
// (x = 0) of the arms move apart in z at 250 mm/s each after a 0.5 ms ramp
// (x and y free: the end sections rotate as under a hinge), to an opening of
// 6 mm; the far bottom edge of the lower arm holds x and y. Mass damping
// 2000/s and small-strain kinematics, as in 2D.
//
// Measured as in 2D: the load is the z reaction of the upper arm's loaded
// face, the opening the z displacement of the upper end relative to the
// lower. Compared: the initial stiffness (least squares over 20-80% of the
// critical opening) with the beam-theory compliance; the peak of the load
// averaged over +-0.1 mm of opening (the 2D test's load-cell filter) with
// P_c = sqrt(GIc b E11 I) / (a0 + chi h); the filtered propagation branch
// with P(delta); the final crack length. Energy: the fracture energy per
// unit of new crack area while the crack runs,
// (D(t_end) - D(t_1)) / (A(t_end) - A(t_1)) from the first sample with 2 mm
// of growth (the process zone is then developed and travels with the tip),
// against GIc; the largest energy_error from station 100 on (the first
// steps after the load starts carry the trapezoidal work lag, see
// docs/output.md), and no abrupt release. Tolerances (check): about 3 times
// the largest error measured on 2, 3 and 4 layers, but not above the
// issue's 5%: stiffness 4.5%, peak 5%, branch mean 2%, worst 5%, crack 5%,
// G 2%, energy error 2e-4.
//
// Label "verification": 3 layers per arm (cells 0.25 mm long, the 2D test's
// finest default spacing along the interface), 160-170 s on the idle
// machine (360-420 s while other jobs ran). Label
// "long": 2, 3 and 4 layers. The curves are written as CSV (the columns of
// write_curve) to $FDEM_VERIFICATION_OUT, else the temp folder, as
// dcb3d_layers<N>_nx<cells along the lower arm>.csv.
#include "delamination_support.h"
#include "verification_support.h"

#include "model/model_file.h"
#include "solver/explicit_solver.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace fdem::verification
{
namespace
{

std::filesystem::path output_dir()
{
  const char* d = std::getenv("FDEM_VERIFICATION_OUT");
  return d ? std::filesystem::path(d)
           : std::filesystem::temp_directory_path() / "fdem_verification";
}

struct Dcb3dSpec
{
  double length = 60, arm = 1.5, crack = 25, width = 0.5; ///< mm
  int layers = 3;                                         ///< wedges through each arm (z)
  double aspect = 2;         ///< layer thickness / cell length along x (lower arm)
  int width_cells = 1;       ///< elements across the width (y)
  double upper_dx = 1.2;     ///< upper arm cell length / lower arm cell length
  double opening_rate = 500; ///< mm/s (each arm moves at half of it)
  double ramp = 5e-4;        ///< s to reach the opening rate
  double opening = 6;        ///< final opening, mm
  double penalty = 1e5;      ///< interface K, N/mm^3
  double damping = 2000;     ///< mass damping alpha, 1/s
  double GIc = 0.969;        ///< N/mm (DcbTheory uses the same)
};

/// Cells along the length of each arm (uniform), and the index of the last
/// node before the crack tip, where the arm's surface is split so that the
/// initial crack (the nodes x < a0, as in 2D) is a physical group.
struct ArmCells
{
  int nx = 0, split = 0;
};
struct Divisions
{
  ArmCells lower, upper;
};

Divisions divisions(const Dcb3dSpec& s)
{
  auto arm = [&](double cell)
  {
    const int nx = static_cast<int>(std::lround(s.length / cell));
    return ArmCells{nx, static_cast<int>(std::ceil(s.crack * nx / s.length - 1e-9)) - 1};
  };
  const double dx = s.arm / s.layers / s.aspect;
  return {arm(dx), arm(dx * s.upper_dx)};
}

/// The .geo of the two arms. Each arm's x-y surface is two transfinite
/// surfaces split at xs, the last node before a0, extruded along z in layers
/// of wedges. The upper arm is built 100 mm higher and translated down with
/// Geometry.AutoCoherence off, so that its bottom face stays a separate
/// entity from the lower arm's top face (independent, non-matching meshes).
std::string dcb_geo(const Dcb3dSpec& s, const Divisions& d)
{
  const double xs =
      std::max(s.length * d.lower.split / d.lower.nx, s.length * d.upper.split / d.upper.nx);
  return fmt::format(
      R"(// 3D DCB: two arms {L} x {b} x {h} mm, independently meshed.
L = {L:.17g}; b = {b:.17g}; h = {h:.17g}; nz = {nz}; ny = {ny}; lift = 100;
Macro Arm
  // Surfaces [0, xs] and [xs, L] (x) by [0, b] (y) at z = z0, ns and nx - ns
  // cells along x, ny across; extruded to z0 + h in nz layers of wedges.
  xs = L * ns / nx;
  p = newp; Point(p) = {{0, 0, z0}}; Point(p + 1) = {{xs, 0, z0}};
  Point(p + 2) = {{L, 0, z0}}; Point(p + 3) = {{L, b, z0}};
  Point(p + 4) = {{xs, b, z0}}; Point(p + 5) = {{0, b, z0}};
  l = newl;
  For k In {{0 : 5}}
    Line(l + k) = {{p + k, p + (k + 1) % 6}};
  EndFor
  Line(l + 6) = {{p + 1, p + 4}};
  c = newll; Curve Loop(c) = {{l, l + 6, l + 4, l + 5}};
  s1 = news; Plane Surface(s1) = {{c}};
  Curve Loop(c + 1) = {{l + 1, l + 2, l + 3, -(l + 6)}};
  s2 = news; Plane Surface(s2) = {{c + 1}};
  Transfinite Curve{{l, l + 4}} = ns + 1; Transfinite Curve{{l + 1, l + 3}} = nx - ns + 1;
  Transfinite Curve{{l + 2, l + 5, l + 6}} = ny + 1;
  Transfinite Surface{{s1}} Alternate; Transfinite Surface{{s2}} Alternate;
  arm[] = Extrude {{0, 0, h}} {{ Surface{{s1, s2}}; Layers{{nz}}; Recombine; }};
Return
z0 = 0; nx = {nx1}; ns = {ns1}; Call Arm;
lower[] = arm[];
z0 = h + lift; nx = {nx2}; ns = {ns2}; Call Arm;
upper[] = arm[];
Geometry.AutoCoherence = 0;
Translate {{0, 0, -lift}} {{ Volume{{upper[1], upper[7]}}; }}
e = 1e-6;
Physical Volume("lower") = Volume In BoundingBox{{-e, -e, -e, L + e, b + e, h + e}};
Physical Volume("upper") = Volume In BoundingBox{{-e, -e, h - e, L + e, b + e, 2 * h + e}};
Physical Surface("load_lower") = Surface In BoundingBox{{-e, -e, -e, e, b + e, h + e}};
Physical Surface("load_upper") = Surface In BoundingBox{{-e, -e, h - e, e, b + e, 2 * h + e}};
// The initial crack: both arms' interface faces [0, xs].
Physical Surface("crack") = Surface In BoundingBox{{-e, -e, h - e, {xs:.17g} + e, b + e, h + e}};
Physical Curve("hold") = Curve In BoundingBox{{L - e, -e, -e, L + e, b + e, e}};
)",
      fmt::arg("L", s.length), fmt::arg("b", s.width), fmt::arg("h", s.arm),
      fmt::arg("nz", s.layers), fmt::arg("ny", s.width_cells), fmt::arg("nx1", d.lower.nx),
      fmt::arg("ns1", d.lower.split), fmt::arg("nx2", d.upper.nx), fmt::arg("ns2", d.upper.split),
      fmt::arg("xs", xs));
}

std::string dcb_toml(const Dcb3dSpec& s, double t_end)
{
  return fmt::format(R"(title = "3D DCB, {nz} layers of wedges per arm, non-matching arms"
mesh = "dcb.geo"
kinematics = "small"

[functions.ramp]
t = [0.0, {ramp:.17g}]
f = [0.0, 1.0]

[[parts]]
group = "lower"
material = "AS4/PEEK"
body = "lower"
[[parts]]
group = "upper"
material = "AS4/PEEK"
body = "upper"

[[boundary]]
group = "load_lower"
type = "velocity"
z = {vlo:.17g}
function = "ramp"
[[boundary]]
group = "load_upper"
type = "velocity"
z = {vup:.17g}
function = "ramp"
[[boundary]]
group = "hold"
type = "fixed"
components = ["x", "y"]

[[interfaces]]
bodies = ["lower", "upper"]
tolerance = 1e-6
penalty = {K:.17g}
normal_strength = 80.0
shear_strength = 100.0
GIc = {GIc:.17g}
GIIc = 1.719
eta = 2.284
initial_crack = "crack"

[[probes]]
name = "lower_end"
at = [0.0, 0.0, {zlo:.17g}]
body = "lower"
[[probes]]
name = "upper_end"
at = [0.0, 0.0, {zup:.17g}]
body = "upper"

[damping]
mass_proportional = {alpha:.17g}

[time]
end = {t_end:.17g}
)",
                     fmt::arg("nz", s.layers), fmt::arg("ramp", s.ramp),
                     fmt::arg("vlo", -0.5 * s.opening_rate), fmt::arg("vup", 0.5 * s.opening_rate),
                     fmt::arg("K", s.penalty), fmt::arg("GIc", s.GIc), fmt::arg("zlo", 0.5 * s.arm),
                     fmt::arg("zup", 1.5 * s.arm), fmt::arg("alpha", s.damping),
                     fmt::arg("t_end", t_end));
}

/// One run: the load-opening curve and the fracture bookkeeping per sample.
struct Run3d
{
  Curve curve;
  std::vector<double> fracture; ///< energy dissipated by the bonds so far, N mm
  std::vector<double> new_area; ///< area of the bonds failed since t = 0, mm^2
  std::int64_t bonds = 0, initially_cracked = 0;
  double bond_area = 0; ///< total area of the bonds (the interface once), mm^2
  double seconds = 0;   ///< wall time of the run
  Divisions div;
};

Run3d run_dcb_3d(const Dcb3dSpec& s)
{
  Run3d r;
  r.div = divisions(s);
  ScratchDir dir(fmt::format("dcb_3d_{}_{}", s.layers, r.div.lower.nx));
  const double t_end = s.opening / s.opening_rate + 0.5 * s.ramp;
  write_text(dir / "dcb.geo", dcb_geo(s, r.div));
  write_text(dir / "dcb.toml", dcb_toml(s, t_end));
  const model::Model model = model::read_model(dir / "dcb.toml");

  const auto group = std::find(model.reaction_groups.begin(), model.reaction_groups.end(),
                               std::string("load_upper")) -
                     model.reaction_groups.begin();
  std::vector<std::size_t> load_constraints;
  for (std::size_t i = 0; i < model.constraints.size(); ++i)
    if (model.constraints[i].reaction_group == group && model.constraints[i].dof % 3 == 2)
      load_constraints.push_back(i);
  EXPECT_FALSE(load_constraints.empty());

  const auto start = std::chrono::steady_clock::now();
  solver::ExplicitSolver solver(model, 1);
  const auto& bonds = solver.bonds();
  r.bonds = static_cast<std::int64_t>(bonds.bond_nodes().size());
  r.initially_cracked = bonds.initially_cracked().at(0);
  std::vector<std::uint8_t> cracked_at_start(bonds.bond_nodes().size());
  for (std::size_t i = 0; i < cracked_at_start.size(); ++i)
  {
    r.bond_area += bonds.bond_area()[i];
    cracked_at_start[i] = bonds.damage()[i] >= 1;
  }
  // The opening: z of the probes on the loaded ends (every node of an end
  // face moves with it).
  const std::size_t lo =
      3 * static_cast<std::size_t>(solver.current_node(model.probes.at(0).node)) + 2;
  const std::size_t up =
      3 * static_cast<std::size_t>(solver.current_node(model.probes.at(1).node)) + 2;

  const int samples = 400;
  const double sample = t_end / samples;
  double next = 0;
  Curve& c = r.curve;
  EnergyErrorMonitor audit;
  while (solver.station_time() < t_end)
  {
    solver.step(t_end);
    audit.update(solver);
    if (solver.station_time() + 1e-15 < next)
      continue;
    next += sample;
    c.t.push_back(solver.station_time());
    double P = 0;
    for (auto i : load_constraints)
      P += solver.reactions()[i];
    c.load.push_back(P);
    c.delta.push_back(solver.displacement_at_station(up) - solver.displacement_at_station(lo));
    // Crack length: the largest x of a failed bond; failed area since t = 0.
    double tip = 0, area = 0;
    for (std::size_t i = 0; i < bonds.bond_nodes().size(); ++i)
      if (bonds.damage()[i] >= 1)
      {
        tip = std::max(tip,
                       solver.coordinates()[3 * static_cast<std::size_t>(bonds.bond_nodes()[i])]);
        if (!cracked_at_start[i])
          area += bonds.bond_area()[i];
      }
    c.crack.push_back(tip);
    r.fracture.push_back(solver.energies().fracture);
    c.fracture.push_back(solver.energies().fracture);
    r.new_area.push_back(area);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  c.energy_error = solver.energies().error();
  c.max_energy_error = audit.max;
  c.max_energy_error_time = audit.time;
  c.abrupt_release = solver.energies().abrupt_release;
  c.steps = solver.step_count();
  c.cells = static_cast<int>(model.mesh.num_cells());
  return r;
}

/// One mesh's comparison with the theory (the 2D test's measures).
struct Row
{
  int layers = 0, cells = 0, nx_lower = 0, nx_upper = 0;
  double dx = 0; ///< lower arm cell length, mm
  long steps = 0;
  double seconds = 0;
  double stiffness = 0;   ///< FE / theory initial stiffness
  double peak = 0;        ///< FE (filtered) / theory peak load
  double raw_peak = 0;    ///< FE (unfiltered) / theory peak load
  double branch_mean = 0; ///< mean of FE / theory - 1 on the propagation branch
  double branch_worst = 0;
  double sawtooth = 0;         ///< rms of (raw - filtered) / theory on the branch
  double crack = 0;            ///< final crack length, FE / theory
  double G = 0;                ///< fracture energy per new crack area during propagation / GIc
  double G_total = 0;          ///< all fracture energy / all new crack area (process zone in) / GIc
  double energy_error = 0;     ///< at the end of the run
  double max_energy_error = 0; ///< largest from station 100 on
  double abrupt_release = 0;   ///< N mm
  double bond_area = 0;        ///< total bond area / (L b)
  double peak_load = 0;        ///< N, filtered
  double theory_peak = 0;      ///< N
};

Row dcb_3d(int layers)
{
  Dcb3dSpec s;
  s.layers = layers;
  DcbSpec ts; // the 2D specimen's theory with the 3D dimensions
  ts.length = s.length;
  ts.arm = s.arm;
  ts.crack = s.crack;
  ts.width = s.width;
  const DcbTheory th(ts);
  const Run3d run = run_dcb_3d(s);
  const Curve& c = run.curve;
  write_curve(output_dir() / fmt::format("dcb3d_layers{}_nx{}.csv", layers, run.div.lower.nx), c,
              [&](double d) { return th.load(d); });

  Row r;
  r.layers = layers;
  r.dx = s.arm / s.layers / s.aspect;
  r.cells = c.cells;
  r.nx_lower = run.div.lower.nx;
  r.nx_upper = run.div.upper.nx;
  r.steps = c.steps;
  r.seconds = run.seconds;
  r.energy_error = c.energy_error;
  r.max_energy_error = c.max_energy_error;
  r.abrupt_release = c.abrupt_release;
  r.bond_area = run.bond_area / (s.length * s.width);
  EXPECT_EQ(run.bonds, (s.width_cells + 1) * (r.nx_lower + r.nx_upper + 2))
      << "every interface node of either arm bonds";
  EXPECT_EQ(run.initially_cracked,
            (s.width_cells + 1) * (run.div.lower.split + run.div.upper.split + 2))
      << "the bonds of the nodes x < a0 start failed";

  const double window = 0.1, dc = th.critical_opening();
  const auto sm = c.smoothed(window);
  r.stiffness = c.stiffness(0.2 * dc, 0.8 * dc) / (th.load(0.5 * dc) / (0.5 * dc));
  r.peak_load = sm.peak_load();
  r.theory_peak = th.critical_load();
  r.peak = r.peak_load / r.theory_peak;
  r.raw_peak = c.peak_load() / r.theory_peak;
  const double branch_from = 1.2 * dc, branch_to = s.opening - window;
  int n = 0;
  double saw = 0;
  for (std::size_t i = 0; i < c.delta.size(); ++i)
    if (c.delta[i] >= branch_from && c.delta[i] <= branch_to)
    {
      const double p = th.load(c.delta[i]);
      const double e = sm.load[i] / p - 1;
      r.branch_mean += e;
      r.branch_worst = std::max(r.branch_worst, std::abs(e));
      saw += std::pow((c.load[i] - sm.load[i]) / p, 2);
      ++n;
    }
  EXPECT_GT(n, 20) << "too few samples on the propagation branch";
  r.branch_mean /= std::max(n, 1);
  r.sawtooth = std::sqrt(saw / std::max(n, 1));
  r.crack = c.crack.back() / th.crack(c.delta.back());

  // Fracture energy per unit of new crack area while the crack runs.
  std::size_t i1 = 0;
  while (i1 + 1 < c.crack.size() && c.crack[i1] < s.crack + 2.0)
    ++i1;
  const double dA = run.new_area.back() - run.new_area[i1];
  EXPECT_GT(dA, 2.0 * s.width) << "the crack must run more than 2 mm beyond the first 2 mm";
  r.G = (run.fracture.back() - run.fracture[i1]) / dA / s.GIc;
  r.G_total = run.fracture.back() / run.new_area.back() / s.GIc;
  return r;
}

void print_table(const char* title, const std::vector<Row>& rows)
{
  std::printf("%s\n", title);
  std::printf("layers  dx mm  nx lo/up  cells   steps   time s  stiffness  peak(filt)  peak(raw)  "
              "branch mean  worst  saw-tooth  crack  G/GIc  G_all/GIc  energy_err last / largest  "
              "bond area\n");
  for (const auto& r : rows)
    std::printf(
        "%6d  %5.3f  %4d/%-4d %6d %7ld %8.1f  %9.4f  %10.4f  %9.4f  %+11.4f  %.4f  %9.4f  %.4f  "
        "%.4f  %9.4f  %.2e / %.2e  %9.6f\n",
        r.layers, r.dx, r.nx_lower, r.nx_upper, r.cells, r.steps, r.seconds, r.stiffness, r.peak,
        r.raw_peak, r.branch_mean, r.branch_worst, r.sawtooth, r.crack, r.G, r.G_total,
        r.energy_error, r.max_energy_error, r.bond_area);
  for (const auto& r : rows)
    std::printf("layers %d: peak %.4f N (filtered) against P_c = %.4f N\n", r.layers, r.peak_load,
                r.theory_peak);
  std::fflush(stdout);
}

/// Limits on every mesh of the study, about 3 times the largest error
/// measured on 2, 3 and 4 layers (beside each), but not above the issue's
/// 5%.
void check(const Row& r)
{
  EXPECT_NEAR(r.bond_area, 1.0, 1e-9) << "the bonds cover the interface once";
  // 1.0037, 0.9973, 0.9859
  EXPECT_NEAR(r.stiffness, 1.0, 0.045) << "initial stiffness, " << r.layers << " layers";
  // 0.9913, 0.9919, 0.9756
  EXPECT_NEAR(r.peak, 1.0, 0.05) << "peak load, " << r.layers << " layers";
  // +0.55%, +0.07%, +0.29%
  EXPECT_LT(std::abs(r.branch_mean), 0.02) << "propagation branch, " << r.layers << " layers";
  // 4.7%, 4.4%, 2.0%
  EXPECT_LT(r.branch_worst, 0.05) << "propagation branch, " << r.layers << " layers";
  // 0.9805, 0.9897, 0.9848
  EXPECT_NEAR(r.crack, 1.0, 0.05) << "final crack length, " << r.layers << " layers";
  // 0.9934, 1.0037, 0.9986
  EXPECT_NEAR(r.G, 1.0, 0.02) << "fracture energy per new crack area, " << r.layers << " layers";
  // 7.1e-5, 5.3e-5, 3.6e-5 (from station 100 on)
  EXPECT_LT(r.max_energy_error, 2e-4) << "largest energy error, " << r.layers << " layers";
  EXPECT_EQ(r.abrupt_release, 0.0) << "elastic arms release nothing abruptly";
}

const char* const title = "3D DCB (AS4/PEEK, wedges, non-matching arms 2 x 1.5 mm, a0 = 25 mm, "
                          "b = 0.5 mm), FE / modified beam theory";

} // namespace

#ifndef FDEM_LONG_VERIFICATION

// The middle mesh of the study below: 3 layers of wedges per arm, cells
// 0.25 mm long (lower arm) and 0.3 mm (upper), as the 2D test's finest
// default mesh along the interface.
TEST(VerificationDcb3D, ModeIAgainstBeamTheory)
{
  const Row r = dcb_3d(3);
  print_table(title, {r});
  check(r);
}

#else

// Label "long": 2, 3 and 4 layers of wedges per arm (cells 0.375, 0.25 and
// 0.1875 mm long in the lower arm, 0.45, 0.3 and 0.225 mm in the upper).
// Every mesh must meet every bound, and the saw-tooth and the worst branch
// error must fall under refinement.
TEST(VerificationDcb3D, MeshConvergence)
{
  const std::vector<Row> rows = {dcb_3d(2), dcb_3d(3), dcb_3d(4)};
  print_table(title, rows);
  for (std::size_t i = 0; i < rows.size(); ++i)
  {
    check(rows[i]);
    if (i == 0)
      continue;
    EXPECT_LT(rows[i].sawtooth, rows[i - 1].sawtooth) << "saw-tooth must shrink under refinement";
    EXPECT_LT(rows[i].branch_worst, rows[i - 1].branch_worst)
        << "worst branch error must fall under refinement";
  }
}

#endif

} // namespace fdem::verification
