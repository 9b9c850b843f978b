#pragma once
/// The screening analysis (docs/screen.md): the laminate under the
/// envelope of its loads, solved incrementally by Newton with the
/// consistent tangent of the Hoffman / von Mises return mapping, then the
/// failure indices at the quadrature points and the marked region.

#include "case_file.h"
#include "result.h"

#include <mpi.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace fdem::screen
{

struct RunOptions
{
  std::filesystem::path out_dir; ///< empty: write nothing
  std::vector<std::array<double, 3>>
      probes;          ///< points whose displacement is recorded (x, y, z; a beam: x, z)
  bool verbose = true; ///< progress on rank 0's stdout
};

/// Run the screen on comm (collective). Throws InputError for input the
/// mesh shows to be wrong (a load patch holding no facet) and
/// std::runtime_error when Newton does not converge.
ScreenResult run_screen(MPI_Comm comm, const Case& c, const RunOptions& opt);

} // namespace fdem::screen
