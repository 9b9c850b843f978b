#pragma once
/// Delamination specimens for the verification tests: the double cantilever
/// beam (DCB, mode I) and the end-notched flexure (ENF, mode II), built
/// from two non-matching ply meshes bonded by an interface, and the
/// beam-theory solutions of shared/reference/verification.md.

#include "material/elastic_material.h"
#include "solver/explicit_solver.h"

#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace fdem::verification
{

/// AS4/PEEK (verification.md) from the bundled material library.
material::ElasticMaterial as4_peek();

/// Williams' crack-length correction chi of verification.md for AS4/PEEK,
/// sqrt(E11 / (11 G13) (3 - 2 (Gamma / (1 + Gamma))^2)), Gamma = 1.18
/// sqrt(E11 E22) / G13 (1.709).
double williams_chi();

/// The energy audit is judged from this station on, as the driver's
/// max_energy_error (docs/output.md): in the first steps after a load
/// starts the trapezoidal work lags the kinetic energy by one step, so the
/// relative error is of order 1 by construction and decays like 1/n.
/// (A shared helper for this is planned in verification_support.h.)
constexpr long energy_error_from_station = 100;

/// The largest energy_error of a run from energy_error_from_station on:
/// call update() after every step.
struct EnergyErrorMonitor
{
  double max = 0;
  double time = 0; ///< station time of the largest error, s
  void update(const solver::ExplicitSolver& solver);
};

/// A load-displacement curve sampled during a run.
struct Curve
{
  std::vector<double> t, delta, load, crack;   ///< s, mm, N, mm (crack length)
  std::vector<double> kinetic, work, fracture; ///< N mm: kinetic energy, external work, fracture
  double energy_error = 0;                     ///< energy_error at the end of the run
  double max_energy_error = 0;      ///< largest energy_error from energy_error_from_station on
  double max_energy_error_time = 0; ///< s
  double abrupt_release = 0;        ///< N mm, at the end of the run (0 without softening plies)
  long steps = 0;
  int cells = 0;
  double peak_load() const;
  /// Least-squares slope through the origin of load against opening for
  /// openings in [lo, hi], N/mm.
  double stiffness(double lo, double hi) const;
  /// The load averaged over openings within +-half_window of each sample
  /// (a load cell's filter: the crack advances node by node, so the raw
  /// load is a saw-tooth about the continuum curve).
  Curve smoothed(double half_window) const;
  /// Load at opening `d` (linear interpolation; NaN outside the curve).
  double load_at(double d) const;
};

/// Write `curve` and the theory `theory(delta)` as CSV columns
/// t_s, delta_mm, load_N, crack_mm, fracture_Nmm (the audit's fracture
/// account), load_theory_N (atomically); with
/// `corrected`, a last column load_corrected_N (the ENF's corrected beam
/// theory).
void write_curve(const std::filesystem::path& file, const Curve& c,
                 const std::function<double(double)>& theory,
                 const std::function<double(double)>& corrected = {});

// ---------------------------------------------------------------- DCB

struct DcbSpec
{
  double length = 60, arm = 1.5, crack = 25, width = 25; ///< mm
  int layers = 4;                                        ///< elements through each arm
  double aspect = 1;                                     ///< element height / length (lower arm)
  double upper_dx = 1.2;      ///< upper arm element length / lower arm element length
  double opening_rate = 1000; ///< mm/s (each arm moves at half of it)
  double ramp = 5e-4;         ///< s to reach the opening rate
  double opening = 6;         ///< final opening, mm
  double penalty = 1e5;       ///< interface K, N/mm^3
  double damping = 0;         ///< mass damping alpha, 1/s
};

/// Modified beam theory of verification.md for the DCB.
struct DcbTheory
{
  double E11, I, chiH, a0, GIc, b;
  explicit DcbTheory(const DcbSpec& s);
  double critical_load() const;
  double critical_opening() const;
  /// Load at opening d: the linear branch up to the critical opening, then
  /// the propagation branch P = sqrt(GIc b E11 I) / (a + chi H).
  double load(double d) const;
  /// Crack length on the propagation branch at opening d.
  double crack(double d) const;
};

Curve run_dcb(const DcbSpec& spec);

// ---------------------------------------------------------------- ENF

struct EnfSpec
{
  double half_span = 50, arm = 1.5, crack = 37.5, width = 25, overhang = 2; ///< mm
  int layers = 4;
  double aspect = 1;
  double upper_dx = 1.2;
  double deflection_rate = 500; ///< mm/s at the load point
  double ramp = 1e-3;           ///< s
  double deflection = 4.5;      ///< final load-point deflection, mm
  double penalty = 1e5;         ///< interface K, N/mm^3
  double shear_strength = 100;  ///< interface T, MPa (the mode II onset)
  double contact_penalty = 1e5; ///< crack-face contact, N/mm^3
  double friction = 0;          ///< crack-face Coulomb coefficient
  double damping = 0;
};

/// Beam theory of verification.md for the ENF; `corrected`: the crack
/// length corrected for the crack-tip deformation, a + 0.42 chi h (below).
struct EnfTheory
{
  double E11, G13, h, B, L, a0, GIIc;
  double da = 0; ///< crack length correction, mm (0: simple beam theory)
  explicit EnfTheory(const EnfSpec& s, bool corrected = false);
  double compliance(double a) const;
  double propagation_load(double a) const;
  double critical_load() const { return propagation_load(a0); }
  /// Load at deflection d (linear branch, then the propagation branch for
  /// a0 <= a <= L).
  double load(double d) const;
};

Curve run_enf(const EnfSpec& spec);

/// The compliance-based beam method (CBBM) of the ENF: de Moura and de
/// Morais, Equivalent crack based analyses of ENF and ELS tests, Eng. Fract.
/// Mech. 75 (2008) 2584-2596. The flexural modulus E_f from the measured
/// initial compliance C0 at a0 (the shear term of C(a) removed), then per
/// sample the equivalent crack length a_eq of the measured compliance
/// C = delta / P, a_eq^3 = r a0^3 + 2/3 L^3 (r - 1) with r = (C - C_s) /
/// (C0 - C_s), and G_II = 9 P^2 a_eq^2 / (16 B^2 E_f h^3). The process zone
/// and the arms' bending error then enter through a_eq and E_f, so G_II
/// must equal GIIc at the peak and on the propagation branch whatever the
/// zone's length (a check of the energy of the peak, not of its position).
struct EquivalentCrack
{
  double Ef = 0;            ///< flexural modulus, MPa
  std::vector<double> a, G; ///< per sample: mm, N/mm
};
EquivalentCrack equivalent_crack(const Curve& c, const EnfSpec& s, double C0);

} // namespace fdem::verification
