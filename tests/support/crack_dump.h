#pragma once
/// A text dump of a cracked mesh, for a look at it when a test fails:
/// written only when the environment variable FDEM_DUMP_CRACKS names a
/// path prefix (file <prefix><name>.txt: a line "nodes cells", then per
/// node "x y ux uy", then per cell "n0 n1 n2 crack-edge-bits failed").
/// For debugging tests, not a result format (results.h5 is).

#include "solver/explicit_solver.h"

#include <cstdio>
#include <cstdlib>
#include <string>

namespace fdem::test
{

inline void dump_cracks(const solver::ExplicitSolver& s, const std::string& name)
{
  const char* prefix = std::getenv("FDEM_DUMP_CRACKS");
  if (!prefix)
    return;
  FILE* f = std::fopen((std::string(prefix) + name + ".txt").c_str(), "w");
  if (!f)
    return;
  const auto x = s.coordinates();
  const auto u = s.displacement();
  const auto cells = s.cells();
  const auto flags = s.crack_edges();
  const auto& st = s.material_state();
  std::fprintf(f, "%d %zu\n", s.num_nodes(), cells.size() / 3);
  for (std::int32_t n = 0; n < s.num_nodes(); ++n)
    std::fprintf(f, "%.17g %.17g %.17g %.17g\n", x[2 * n], x[2 * n + 1], u[2 * n], u[2 * n + 1]);
  for (std::size_t c = 0; c < cells.size() / 3; ++c)
    std::fprintf(f, "%d %d %d %d %d\n", cells[3 * c], cells[3 * c + 1], cells[3 * c + 2], flags[c],
                 st.failed.empty() ? 0 : st.failed[c]);
  std::fclose(f);
}

} // namespace fdem::test
