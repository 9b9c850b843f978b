// A consumer of the installed fdem: reads the installed material library
// (fdem_DATA_DIR of the CMake package), reads a model file (its mesh read
// by gmsh, the library's link-only dependency), steps the explicit solver
// and prints what the test compares: the library's path and E1 of
// T300/1034-C, the steps and the energy error.
#include "core/version.h"
#include "material/material_library.h"
#include "model/model_file.h"
#include "solver/explicit_solver.h"

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>

int main(int argc, char** argv)
{
  if (argc != 3)
  {
    std::fprintf(stderr, "usage: consumer MODEL STEPS\n");
    return 2;
  }
  try
  {
    const auto file = std::filesystem::path(CONSUMER_DATA_DIR) / "materials.toml";
    const auto lib = fdem::material::read_material_library(file);
    const auto it = lib.find("T300/1034-C");
    if (it == lib.end())
    {
      std::fprintf(stderr, "consumer: no T300/1034-C in %s\n", file.c_str());
      return 1;
    }
    std::printf("fdem %s\n", fdem::version);
    std::printf("library %s: %zu materials, T300/1034-C E1 = %g MPa\n", file.c_str(), lib.size(),
                it->second.E1);

    const auto model = fdem::model::read_model(argv[1]);
    fdem::solver::ExplicitSolver solver(model, 1);
    const long steps = std::atol(argv[2]);
    for (long n = 0; n < steps; ++n)
      solver.step();
    const auto& e = solver.energies();
    std::printf("stepped %ld steps to t = %g s: kinetic %g, external work %g N mm, energy error "
                "%.3e\n",
                solver.step_count(), solver.time(), e.kinetic, e.external_work, e.error());
    return 0;
  }
  catch (const std::exception& ex)
  {
    std::fprintf(stderr, "consumer: %s\n", ex.what());
    return 1;
  }
}
