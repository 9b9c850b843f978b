#pragma once
/// What a part of the model is made of, in global axes: the description the
/// model file gives and every element set takes (2D triangles, 3D solids).
/// No element implementation here, so that the input description
/// (model/model.h) depends on none.

#include "material/elastic_material.h"
#include "mesh/crack_method.h"

#include <array>
#include <string>

namespace fdem::element
{

/// Intra-ply failure of a section: a material law of the registry
/// (element/law_registry.h; material/law.h), e.g. the Hoffman criterion
/// with fracture-energy softening (paper section 6, material/hoffman_law.h)
/// or Hashin's criteria with damage softening (material/hashin.h), in the
/// ply's material axes.
struct SectionFailure
{
  bool enabled = false;
  std::string law = "hoffman";        ///< its name in the registry
  std::array<double, 4> parameters{}; ///< the law's own keys (HashinLaw: alpha)
  material::Strengths strengths;
  double angle_deg = 0;               ///< fibre direction from the global x axis
  material::Stiffness2D Qm{};         ///< plane-stress stiffness in material axes
  material::Stiffness3D Cm{};         ///< 3D stiffness in material axes (3D models)
  double E1 = 0, E2 = 0, G12 = 0;     ///< for the snap-back limits
  double Gf_fibre = 0, Gf_matrix = 0; ///< fracture energies, N/mm
  /// Band width l_c of the crack-band scaling: false, sqrt(A) (paper eq
  /// 20); true, the element's width across the crack of the mode (matrix:
  /// across the fibres; fibre: along them), which makes the dissipated
  /// energy Gf times the crack area for a band of any element shape.
  bool projected_band = true;
  /// How a failed element's crack is formed (mesh/crack_former.h).
  mesh::CrackMethod crack = mesh::CrackMethod::split;
};

/// Section: stiffness in global axes, density, thickness, failure model.
struct Section
{
  std::string name;
  material::Stiffness2D Q{}; ///< global-axes plane-stress stiffness (2D)
  material::Stiffness3D C{}; ///< global-axes 3D stiffness (3D)
  double rho = 0;
  double thickness = 0;
  SectionFailure failure;
};

} // namespace fdem::element
