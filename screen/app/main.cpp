/// fdem-screen: the global pre-analysis that marks where fracture can
/// start (docs/screen.md).
///
///   fdem-screen CASE.toml --out DIR [--quiet]      (mpirun -n N for N ranks)
///   fdem-screen check CASE.toml                     read and check a case
///
/// Exit codes as fdem's: 0 success, 1 runtime error (Newton did not
/// converge, I/O), 2 bad input, 5 out of memory.

#include "analysis.h"
#include "case_file.h"
#include "core/error.h"

#include <CLI/CLI.hpp>
#include <dolfinx/common/log.h>
#include <fmt/format.h>
#include <petscsys.h>

#include <cstdio>
#include <new>

namespace
{
int run(int argc, char** argv)
{
  CLI::App app{"fdem-screen: global elastoplastic pre-analysis of a laminate (docs/screen.md)"};
  app.require_subcommand(0, 1);
  std::string case_file, out_dir;
  bool quiet = false;
  auto* check = app.add_subcommand("check", "read and check a case file, print what it holds");
  std::string check_file;
  check->add_option("case", check_file, "case file (TOML)")->required();
  app.add_option("case", case_file, "case file (TOML)");
  app.add_option("--out", out_dir,
                 "output folder (screen.xdmf/.h5, region.json, summary.txt, screen_history.csv)");
  app.add_flag("--quiet", quiet, "print only the summary");
  try
  {
    app.parse(argc, argv);
  }
  catch (const CLI::ParseError& e)
  {
    return app.exit(e) == 0 ? 0 : 2;
  }
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  try
  {
    if (*check)
    {
      const auto c = fdem::screen::read_case(check_file);
      if (rank == 0)
      {
        fmt::print("{}: {} {} x {} x {} mm, {} plies, {} supports, {} loads; measures", check_file,
                   c.structure == fdem::screen::Structure::plate ? "plate" : "beam", c.length,
                   c.width, c.thickness, c.plies.size(), c.supports.size(), c.loads.size());
        for (auto m : c.screen.measures)
          fmt::print(" {}", fdem::screen::to_string(m));
        fmt::print(", threshold {}, margin {} mm\n", c.screen.threshold, c.screen.margin);
      }
      return 0;
    }
    if (case_file.empty())
    {
      if (rank == 0)
        std::fprintf(stderr, "error: no case file given (fdem-screen CASE.toml --out DIR)\n");
      return 2;
    }
    if (out_dir.empty())
    {
      if (rank == 0)
        std::fprintf(stderr, "error: --out DIR is required\n");
      return 2;
    }
    const auto c = fdem::screen::read_case(case_file);
    fdem::screen::RunOptions opt;
    opt.out_dir = out_dir;
    opt.verbose = !quiet;
    const auto r = fdem::screen::run_screen(MPI_COMM_WORLD, c, opt);
    if (quiet && rank == 0)
      fmt::print("{}\n", r.summary);
    return 0;
  }
  catch (const fdem::InputError& e)
  {
    if (rank == 0)
      std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  catch (const std::bad_alloc&)
  {
    // Only this rank knows: print here and end every rank (the others may
    // wait in a collective call).
    std::fprintf(stderr,
                 "error: out of memory on rank %d (an allocation failed): the case needs "
                 "more memory than this machine or process may use\n",
                 rank);
    int size = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    if (size > 1)
      MPI_Abort(MPI_COMM_WORLD, static_cast<int>(fdem::ExitCode::out_of_memory));
    return static_cast<int>(fdem::ExitCode::out_of_memory);
  }
  catch (const std::exception& e)
  {
    if (rank == 0)
      std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
} // namespace

int main(int argc, char** argv)
{
  dolfinx::init_logging(argc, argv);
  PetscInitialize(&argc, &argv, nullptr, nullptr);
  const int rc = run(argc, argv);
  PetscFinalize();
  return rc;
}
