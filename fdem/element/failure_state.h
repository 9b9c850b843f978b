#pragma once
/// The state of the failure model per element (flat arrays, material axes)
/// and a section's failure model precomputed for the 2D kernel.

#include "material/elastic_material.h"
#include "material/hoffman.h"

#include <cstdint>
#include <vector>

namespace fdem::element
{

/// Per-element state of the failure model (flat arrays, material axes).
struct FailureState
{
  std::vector<double> eps_p;      ///< plastic strain, 3 per element (11, 22, 12 engineering)
  std::vector<double> kappa;      ///< softening parameter
  std::vector<double> kappa_u;    ///< its final value (0 until the element first yields)
  std::vector<std::uint8_t> mode; ///< material::FailureMode chosen at first yield
  /// 0: intact or softening; 1: softening exhausted, no stress; 2: its
  /// crack is formed and open, elastic again about its plastic strain.
  std::vector<std::uint8_t> failed;
  /// Cracked elements under finite kinematics (failed == 2) are elastic
  /// about the configuration in which their crack opened: F_e = F U0^-1,
  /// with U0 the stretch of F at that instant (so that the element is
  /// stress-free then, and its stiffness is not raised by the stretch it
  /// had). crack_slot[e] indexes crack_g (4 per slot: U0^-1 11, 12, 22 and
  /// det U0), -1 for the others.
  std::vector<std::int32_t> crack_slot;
  std::vector<double> crack_g;
};

/// A section's failure model, precomputed for the kernel (material axes).
struct SectionFailureData
{
  bool enabled = false;
  material::HoffmanPlaneStress h;
  material::Stiffness2D Qm{};
  double c = 1, s = 0; ///< cos, sin of the ply angle
  double ft_fibre = 0, ft_matrix = 0, Gf_fibre = 0, Gf_matrix = 0;
  /// The criterion at sbar = 1 in global axes (T^T P T, T^T p; T the
  /// stress rotation to the ply axes): the check of elements that never
  /// yielded, without rotating their stress.
  double Pg[6] = {0, 0, 0, 0, 0, 0}; ///< 11 12 16 22 26 66
  double pg[3] = {0, 0, 0};
};

} // namespace fdem::element
