#pragma once
/// The material history of an element set: flat arrays per integration
/// point, owned by whoever steps the set (the solver) and advanced by
/// ElementSet::add_internal_forces. Point p is element p in 2D (one point
/// per triangle) and point q of element e of group g, gp_offset(g) + e *
/// ngp + q, in 3D (element/solid3d.h). What the arrays mean is in
/// material/law.h; a set without a failure law has an empty state.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace fdem::element
{

struct MaterialState
{
  int nstrain = 0;  ///< strain components per point: 3 (2D) or 6 (3D)
  int nhistory = 0; ///< the law's own doubles per point
  /// Inelastic strain per point, nstrain each, material axes, engineering
  /// shear: Hoffman's plastic strain; for a damage law eps - C^-1 sigma.
  std::vector<double> strain;
  std::vector<double> history;    ///< the law's own, nhistory per point
  std::vector<std::uint8_t> mode; ///< material::FailureMode chosen at onset
  /// 0: intact or softening; 1: softening exhausted, no stress; 2: its
  /// crack is formed and open, elastic again about its inelastic strain.
  std::vector<std::uint8_t> failed;
  /// 2D, finite kinematics: cracked elements (failed == 2) are elastic
  /// about the configuration in which their crack opened: F_e = F U0^-1,
  /// with U0 the stretch of F at that instant (so that the element is
  /// stress-free then, and its stiffness is not raised by the stretch it
  /// had). crack_slot[e] indexes crack_g (4 per slot: U0^-1 11, 12, 22 and
  /// det U0), -1 for the others.
  std::vector<std::int32_t> crack_slot;
  std::vector<double> crack_g;
  /// Empty, or the first update that did not converge (element, stress)
  /// since it was cleared.
  std::string message;

  std::size_t points() const { return failed.size(); }
  double* strain_of(std::size_t p) { return strain.data() + nstrain * p; }
  const double* strain_of(std::size_t p) const { return strain.data() + nstrain * p; }
  double* history_of(std::size_t p) { return history.data() + nhistory * p; }
  const double* history_of(std::size_t p) const { return history.data() + nhistory * p; }
  std::size_t memory_bytes() const
  {
    return (strain.capacity() + history.capacity() + crack_g.capacity()) * sizeof(double) +
           mode.capacity() + failed.capacity() + crack_slot.capacity() * sizeof(std::int32_t);
  }
};

/// What a block of a law kernel adds up, and its first point that did not
/// converge (element or cell, and its trial stress in material axes).
struct LawTally
{
  double dissipation = 0;
  double released = 0; ///< see ElementSet::add_internal_forces (release_slot)
  std::int32_t bad = -1;
  double bad_stress[6] = {};
};

/// A fresh state of np points.
inline MaterialState fresh_material_state(std::size_t np, int nstrain, int nhistory)
{
  MaterialState s;
  s.nstrain = nstrain;
  s.nhistory = nhistory;
  s.strain.assign(np * static_cast<std::size_t>(nstrain), 0.0);
  s.history.assign(np * static_cast<std::size_t>(nhistory), 0.0);
  s.mode.assign(np, 0);
  s.failed.assign(np, 0);
  return s;
}

} // namespace fdem::element
