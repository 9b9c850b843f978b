#pragma once
/// The files of a run (docs/output.md): the XDMF/HDF5 time series,
/// history.csv (with its CFC-filtered columns) and energy.csv, written a
/// station at a time and committed atomically at the end, and run.json.

#include "driver/interface_report.h"
#include "driver/run.h"
#include "io/atomic_file.h"
#include "io/xdmf_writer.h"
#include "model/model.h"
#include "solver/explicit_solver.h"

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace fdem::driver
{

/// The CFC-filtered copies of history.csv's channels (SAE J211 / ISO
/// 6487): the raw values are kept per row while the run goes; at the end
/// the committed file is rewritten with a filtered column after the raw
/// ones (named "<column>.CFC<class>"), atomically.
class FilteredChannels
{
public:
  FilteredChannels(double cfc, std::vector<std::string> names);
  bool enabled() const { return cfc_ > 0 && !names_.empty(); }
  void add_row(double t, std::span<const double> values);
  /// Rewrite `path` (complete, committed) with the filtered columns.
  void append_to(const std::filesystem::path& path) const;

private:
  double cfc_ = 0;
  std::vector<std::string> names_;
  std::vector<double> t_, x_; ///< per row: its time; its values (names_.size() each)
};

/// The time series of a run: opened (after an earlier run's results are
/// removed) with their headers, a row or a frame written at the solver's
/// station, committed by close(). Until then nothing of them is in place,
/// so an aborted run leaves no partial file.
class RunOutput
{
public:
  /// Remove the results of an earlier run from out_dir, refuse a CFC
  /// class that the history rows are too far apart for (InputError), open
  /// the files and write the CSV headers.
  RunOutput(const model::Model& model, const solver::ExplicitSolver& solver,
            const std::filesystem::path& out_dir);

  /// The rows of energy.csv and history.csv at the station.
  void write_rows();
  /// An XDMF frame at the station. A frame is written only if its data are
  /// finite (false if not): a blow-up never puts NaNs into the results.
  bool write_frame();
  /// Commit history.csv (then add its filtered columns) and energy.csv,
  /// finalise the XDMF file.
  void close();

  int frames() const { return frames_; }
  long rows() const { return rows_; }

private:
  void write_headers();
  /// The energy.csv row at the station.
  std::string energy_row() const;
  /// The history.csv row at the station (and its filtered channels in
  /// filtered_row_).
  std::string history_row();
  /// The cell tensors asked for (stress, strain) of the displacement u_n_.
  void write_strain_stress();
  /// The intra-ply failure state per cell.
  void write_failure();
  /// The bond map: every bond at its node's current position.
  void write_bond_map();

  const model::Model& model_;
  const solver::ExplicitSolver& solver_;
  std::filesystem::path out_dir_;
  FilteredChannels filtered_;
  io::XdmfWriter xdmf_;
  io::AtomicTextFile history_, energy_;
  bool want_u_, want_v_, want_s_, want_e_; ///< the fields of [output] fields
  int mesh_id_ = -1, mesh_version_ = -1;   ///< the XDMF mesh of the solver's mesh version
  int frames_ = 0;
  long rows_ = 0;
  /// Scratch of the rows and frames.
  std::vector<double> u_n_, v_n_, eps_, sig_, cell_a_, cell_b_, cell_c_, cell_t_;
  std::vector<double> reaction_sum_, filtered_row_;
};

/// Write run.json (atomically): the summary, the model's sizes, and the
/// bonds, interfaces, contact, fracture and dissipation accounts at the end.
void write_run_json(const std::filesystem::path& path, const model::Model& model,
                    const solver::ExplicitSolver& solver, const RunSummary& sum,
                    const std::vector<InterfaceReport>& interfaces);

} // namespace fdem::driver
