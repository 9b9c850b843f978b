#pragma once
/// The pulled strip of the ply-failure tests (test_ply_failure.cpp for
/// Hoffman, test_hashin.cpp for Hashin): a 1 mm x 2 mm strip of nx x ny
/// squares (two triangles each), small strain, its bottom edge fixed and
/// its top edge pulled at 2000 mm/s, mass damping 1e5 /s. The caller sets
/// the section's failure law.

#include "mesh/mesh.h"
#include "solver/explicit_solver.h"

#include "energy_audit.h"
#include "model_builder.h"

namespace fdem::test
{

inline model::Model pulled_strip(int nx, int ny)
{
  auto m = model_on(mesh::make_rectangle(1, 2, nx, ny), t300());
  m.finite_strain = false;
  fix_group(m, "bottom", 0);
  fix_group(m, "bottom", 1);
  for (auto n : m.mesh.find_group("top")->nodes)
    m.constraints.push_back({2 * n + 1, model::ConstraintKind::velocity, 2000.0, 0, "top"});
  m.mass_damping = 1e5;
  return m;
}

/// Failed integration points of the solver's material state.
inline long failed_points(const solver::ExplicitSolver& s)
{
  long failed = 0;
  for (auto v : s.material_state().failed)
    failed += v;
  return failed;
}

/// Step (sampling the audit) until a point has failed or the station time
/// reaches t_end, then `steps_after` steps more. Returns the failed points
/// at the end of the first phase.
inline long pull_until_failure(solver::ExplicitSolver& s, EnergyAudit& audit, double t_end,
                               int steps_after)
{
  long failed = 0;
  while (s.station_time() < t_end && failed == 0)
  {
    s.step();
    audit.sample(s);
    failed = failed_points(s);
  }
  for (int i = 0; i < steps_after; ++i)
  {
    s.step();
    audit.sample(s);
  }
  return failed;
}

} // namespace fdem::test
