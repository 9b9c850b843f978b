/// fdem: the explicit FE/DE solver's command-line program.
///
///   fdem run MODEL.toml --out DIR [--threads N] [--quiet]
///   fdem check MODEL.toml          read and check a model, print its summary
///   fdem materials                 list the bundled material library
///
/// Exit codes: 0 success, 1 runtime error, 2 bad input, 3 diverged run,
/// 4 interrupted, 5 out of memory (see docs/cli.md).

#include "core/error.h"
#include "core/version.h"
#include "driver/interface_report.h"
#include "driver/run.h"
#include "material/material_library.h"
#include "model/model_file.h"
#include "solver/explicit_solver.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>

#include <cstdio>
#include <new>

namespace
{
int code(fdem::ExitCode c)
{
  return static_cast<int>(c);
}

void print_model_summary(const fdem::model::Model& m, const fdem::solver::ExplicitSolver& s)
{
  const auto& st = s.stable_step();
  // 2D: "N triangles"; 3D: the count of each cell type ("N wedge6, M hexahedron8").
  std::string cells = std::to_string(m.mesh.num_cells()) + " triangles";
  if (m.mesh.gdim == 3)
  {
    cells.clear();
    for (const auto t : {fdem::mesh::CellType::tetrahedron4, fdem::mesh::CellType::wedge6,
                         fdem::mesh::CellType::hexahedron8})
    {
      std::int32_t n = 0;
      for (std::int32_t c = 0; c < m.mesh.num_cells(); ++c)
        n += m.mesh.type_of(c) == t ? 1 : 0;
      if (n > 0)
        cells +=
            (cells.empty() ? "" : ", ") + std::to_string(n) + " " + fdem::mesh::cell_type_name(t);
    }
  }
  std::fprintf(stderr,
               "fdem %s: %s\n  mesh %s: %d nodes, %s, %zu parts\n"
               "  stable dt %.4g s (element %d, effective length %.4g mm, wave speed %.4g mm/s); "
               "dt used %.4g s\n  end time %.4g s: about %.0f steps\n",
               fdem::version, m.title.c_str(), m.mesh.source.c_str(), m.mesh.num_nodes(),
               cells.c_str(), m.sections.size(), st.dt, st.cell, st.length, st.wave_speed,
               s.next_dt(), m.time.end, std::ceil(m.time.end / s.next_dt()));
  std::fprintf(stderr, "  kinematics %s; %zu bodies, %zu contact pairs\n",
               m.kinematics_choice.c_str(), m.bodies.size(), m.contacts.size());
  const auto reports = fdem::driver::interface_reports(m, s);
  for (const auto& r : reports)
  {
    if (r.transition)
      std::fprintf(stderr, "  interface %s (transition): %lld bonds, area %.4g mm^2\n",
                   r.name.c_str(), static_cast<long long>(r.bonds), r.area);
    else
      std::fprintf(stderr,
                   "  interface %s: %lld bonds (%lld on the initial crack), area %.4g mm^2, "
                   "node spacing %.3g mm; cohesive zone mode I %.3g mm, mode II %.3g mm: %.3g "
                   "elements\n",
                   r.name.c_str(), static_cast<long long>(r.bonds),
                   static_cast<long long>(r.initially_cracked), r.area, r.spacing, r.zone_mode_i,
                   r.zone_mode_ii, r.elements_in_zone);
  }
  for (const auto& stop : m.stops)
    std::fprintf(stderr, "  %s\n", stop.text.c_str());
}

/// Warnings about the model (printed also with --quiet).
void print_model_warnings(const fdem::model::Model& m, const fdem::solver::ExplicitSolver& s)
{
  for (const auto& w : fdem::driver::interface_warnings(m, fdem::driver::interface_reports(m, s)))
    std::fprintf(stderr, "warning: %s\n", w.c_str());
}
} // namespace

int main(int argc, char** argv)
{
  CLI::App app{"fdem: combined finite/discrete element analysis of impact damage in composite "
               "laminates"};
  app.set_version_flag("--version", std::string(fdem::version));
  app.require_subcommand(1);

  std::string model_file, out_dir = "results";
  int threads = 0;
  bool quiet = false;
  auto* run = app.add_subcommand("run", "run a model and write results to a folder");
  run->add_option("model", model_file, "model file (TOML)")->required();
  run->add_option("--out,-o", out_dir, "output folder (created if missing)");
  run->add_option("--threads,-t", threads,
                  "OpenMP threads (default: OMP_NUM_THREADS or the number of cores)")
      ->check(CLI::Range(0, 4096));
  run->add_flag("--quiet,-q", quiet, "no progress line");

  auto* check = app.add_subcommand("check", "read and check a model without running it");
  check->add_option("model", model_file, "model file (TOML)")->required();

  auto* mats = app.add_subcommand("materials", "list the bundled material library");

  try
  {
    app.parse(argc, argv);
  }
  catch (const CLI::ParseError& e)
  {
    return app.exit(e) == 0 ? 0 : code(fdem::ExitCode::input_error);
  }

  try
  {
    if (*mats)
    {
      const auto path = fdem::material::default_library_path();
      const auto lib = fdem::material::read_material_library(path);
      std::printf("material library %s (%zu materials)\n", path.c_str(), lib.size());
      for (const auto& [name, m] : lib)
        std::printf("%-16s %-11s E11 %9.6g  E22 %9.6g  G12 %8.6g  nu12 %5.3g  rho %.4g  (%s)\n",
                    name.c_str(), m.orthotropic ? "orthotropic" : "isotropic", m.E1, m.E2, m.G12,
                    m.nu12, m.rho, m.source.c_str());
      return 0;
    }
    const auto model = fdem::model::read_model(model_file);
    if (*check)
    {
      fdem::solver::ExplicitSolver s(model, 1);
      print_model_summary(model, s);
      print_model_warnings(model, s);
      return 0;
    }
    fdem::driver::RunOptions opt;
    opt.out_dir = out_dir;
    opt.quiet = quiet;
    opt.threads = threads > 0 ? threads : omp_get_max_threads();
    {
      fdem::solver::ExplicitSolver s(model, 1);
      if (!quiet)
        print_model_summary(model, s);
      print_model_warnings(model, s);
    }
    const auto sum = fdem::driver::run(model, opt);
    if (sum.status == "diverged")
    {
      std::fprintf(stderr, "error: %s\n", sum.message.c_str());
      return code(fdem::ExitCode::diverged);
    }
    if (sum.status == "interrupted")
    {
      std::fprintf(stderr, "%s\n", sum.message.c_str());
      return code(fdem::ExitCode::interrupted);
    }
    if (!quiet)
    {
      if (!sum.stopped_by.empty())
        std::fprintf(stderr, "stopped by %s\n", sum.stopped_by.c_str());
      const std::string largest =
          sum.steps > fdem::driver::report_from_step
              ? fmt::format(", largest {:.2e} (from station {})", sum.max_energy_error,
                            fdem::driver::report_from_step)
              : std::string();
      std::fprintf(stderr,
                   "done: %ld steps in %.2f s (%.3g element-updates/s), final energy error "
                   "%.2e%s; results in %s\n",
                   sum.steps, sum.wall_time, sum.element_updates_per_second, sum.final_energy_error,
                   largest.c_str(), out_dir.c_str());
    }
    return 0;
  }
  catch (const fdem::InputError& e)
  {
    std::fprintf(stderr, "error: %s\n", e.what());
    return code(fdem::ExitCode::input_error);
  }
  catch (const std::bad_alloc&)
  {
    std::fprintf(stderr, "error: out of memory (an allocation failed): the model needs more "
                         "memory than this machine or process may use\n");
    return code(fdem::ExitCode::out_of_memory);
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "error: %s\n", e.what());
    return code(fdem::ExitCode::runtime_error);
  }
}
