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

/// A load-displacement curve sampled during a run.
struct Curve
{
  std::vector<double> t, delta, load, crack; ///< s, mm, N, mm (crack length)
  double energy_error = 0;                   ///< energy_error at the end of the run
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
/// t_s, delta_mm, load_N, crack_mm, load_theory_N (atomically).
void write_curve(const std::filesystem::path& file, const Curve& c,
                 const std::function<double(double)>& theory);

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
  double penalty = 1e5;
  double damping = 0;
};

/// Beam theory of verification.md for the ENF.
struct EnfTheory
{
  double E11, G13, h, B, L, a0, GIIc;
  explicit EnfTheory(const EnfSpec& s);
  double compliance(double a) const;
  double propagation_load(double a) const;
  double critical_load() const { return propagation_load(a0); }
  /// Load at deflection d (linear branch, then the propagation branch for
  /// a0 <= a <= L).
  double load(double d) const;
};

Curve run_enf(const EnfSpec& spec);

} // namespace fdem::verification
