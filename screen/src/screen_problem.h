#pragma once
/// The screening analysis as an object (docs/screen.md): set up once (the
/// mesh, spaces, forms, material laws, supports, loads and linear solver),
/// then stepped by static load increments or Newmark steps, its region
/// marked by the failure indices, and its fields and region files written.
/// run_screen (analysis.h) drives it once; the coupling stage can re-run
/// the marking with another threshold, or go on stepping from its state.

#include "analysis.h"
#include "case_file.h"
#include "material_point.h"
#include "mesh_builder.h"
#include "result.h"

#include <dolfinx/fem/DirichletBC.h>
#include <dolfinx/fem/Expression.h>
#include <dolfinx/fem/Form.h>
#include <dolfinx/fem/Function.h>
#include <dolfinx/fem/FunctionSpace.h>
#include <dolfinx/io/XDMFFile.h>
#include <dolfinx/la/Vector.h>
#include <dolfinx/la/petsc.h>
#include <dolfinx/mesh/MeshTags.h>

#include <mpi.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace fdem::screen
{

/// Per local cell: its geometry, and the envelope over the steps of its
/// failure indices (the largest over its points), which the marking reads.
struct CellFields
{
  std::vector<std::array<double, 3>> mid; ///< centroid (mesh axes)
  std::vector<double> vol;                ///< volume (a beam's: area x width)
  std::vector<double> zlo, zhi;           ///< range of the laminate's z
  std::vector<double> hi;                 ///< Hoffman index
  std::vector<double> vmi;                ///< von Mises index
  std::vector<double> csi;                ///< Chang-Springer (interlaminar) index
  std::vector<double> kap;                ///< equivalent plastic strain
};

/// The loads on the mesh (docs/screen.md): the tagged facets, the traction
/// of each load's force per cell (unscaled), the facet each loaded cell
/// carries, and the resultant at the envelope.
struct LoadField
{
  std::vector<std::int32_t> facets;                         ///< sorted, unique
  std::vector<std::vector<std::array<double, 3>>> traction; ///< [load][cell]
  std::vector<std::int32_t> cell_facet;                     ///< -1: no loaded facet
  std::array<double, 3> applied{0, 0, 0};
};

class ScreenProblem
{
public:
  /// Set up the problem on comm (collective). Throws InputError for input
  /// the mesh shows to be wrong (a load patch holding no facet, loads that
  /// give no force); opens the output (a temporary folder in
  /// opt.out_dir) unless opt.out_dir is empty.
  ScreenProblem(MPI_Comm comm, const Case& c, const RunOptions& opt);
  ~ScreenProblem();
  ScreenProblem(const ScreenProblem&) = delete;
  ScreenProblem& operator=(const ScreenProblem&) = delete;

  /// Every step of the case: the static load increments up to the
  /// envelope, or the Newmark steps to the end time from rest.
  void solve();
  /// Static load increment `step` of [screen] steps: the envelope at
  /// factor step / steps, solved by Newton from the committed state.
  void load_increment(int step);
  /// Newmark: the acceleration at rest at t = 0, a_0 = M^-1 (F_ext(0) -
  /// F_int(0)) (nonzero for a load applied suddenly).
  void start_at_rest();
  /// Newmark step `step` of nsteps, to t = step * time_step.
  void newmark_step(int step, int nsteps);
  /// Mark the region from the indices' envelope with this threshold (the
  /// case's [screen] threshold by default): the result's region parts,
  /// volumes, peaks, wall time and summary are replaced.
  void mark();
  void mark(double threshold);
  /// The cell fields and the region tags into the XDMF/HDF5 file, and the
  /// region files; then the files are moved into opt.out_dir (nothing
  /// without an output folder).
  void write_output();

  const ScreenResult& result() const { return res_; }
  const CellFields& cells() const { return cells_; }

private:
  // Set-up, in this order.
  void create_spaces();
  void create_laws();
  void measure_cells();
  void create_supports();
  void create_loads();
  void create_forms();
  void create_linear_solver();
  void set_near_null_space();
  void check_reference_force();
  void locate_probes();
  void open_output();
  void create_newmark();

  /// The traction field for a factor per load.
  void set_traction(const std::vector<double>& factor);
  /// The envelope's factors times k.
  std::vector<double> scaled(double k) const;
  /// The loads' factors at time t of their histories.
  std::vector<double> history_factors(double t) const;
  /// Constitutive update at every point from the committed state.
  void update_points();
  void assemble_residual();
  void assemble_jacobian();
  /// Newmark: b += M a(u) (owned rows), then the supports' rows zero.
  void inertia_residual();
  /// One Newton solve of the current step (traction set); throws when it
  /// does not converge.
  void newton(StepRecord& rec, const std::string& where);
  /// One Newton correction: the tangent reassembled and refactorised
  /// unless it is the elastic one already factorised, u -= K^-1 R.
  void correct(const std::string& where);
  /// The probes' displacements (every rank).
  std::vector<std::array<double, 3>> probe_values() const;
  /// The indices of every cell at the step into their envelope, and the
  /// step's peaks.
  void envelope_indices(StepRecord& rec);
  /// Record a solved step and write its displacement frame.
  void finish_step(StepRecord& rec, int step, double out_time);
  /// A cell field (one value per local cell) into the XDMF file.
  void write_cells(const std::shared_ptr<const dolfinx::fem::FunctionSpace>& D0,
                   const std::string& name, const std::vector<double>& v, double time);

  using Clock = std::chrono::steady_clock;
  const Clock::time_point t_start_ = Clock::now();
  MPI_Comm comm_;
  Case case_; ///< a copy: the marking may change its threshold
  RunOptions opt_;
  int rank_ = 0, nranks_ = 1;
  bool talk_ = false; ///< progress on rank 0's stdout
  bool beam_ = false;
  int nv_ = 6;   ///< Voigt size
  int gdim_ = 3; ///< the mesh's dimension (a beam: 2)
  bool dynamic_ = false;

  // Mesh, spaces, functions
  LaminateMesh lm_;
  std::shared_ptr<dolfinx::mesh::Mesh> mesh_;
  int tdim_ = 3, fdim_ = 2;
  std::shared_ptr<dolfinx::fem::FunctionSpace> V_, Sq_, Tq_, Td_;
  std::shared_ptr<dolfinx::fem::Function<double>> u_, sigma_, tangent_, traction_;
  std::int32_t ncells_ = 0; ///< local cells
  std::size_t nq_ = 0;      ///< quadrature points per cell

  // Laws per ply, committed and trial states per point, stress per point.
  std::vector<PointLaw> laws_;
  std::vector<PointState> state_, trial_;
  std::vector<double> stress_;
  int failed_points_ = 0, plastic_points_ = 0; ///< of the last update_points()

  CellFields cells_;
  double tol_ = 0; ///< geometric tolerance, mm
  std::vector<std::shared_ptr<const dolfinx::fem::DirichletBC<double>>> bcs_;
  LoadField loads_;
  std::shared_ptr<dolfinx::mesh::MeshTags<std::int32_t>> facet_tags_;
  std::vector<double> peak_factor_; ///< the envelope: each load at its history's largest |factor|

  // Forms and the strain expression
  std::shared_ptr<dolfinx::fem::Form<double>> Fform_, Jform_, Wform_, Mform_;
  std::optional<dolfinx::fem::Expression<double>> strain_expr_;
  std::vector<std::int32_t> all_cells_;
  xt::xtensor<double, 2> strain_;

  // Linear algebra
  std::optional<dolfinx::la::petsc::Matrix> A_, M_;
  std::shared_ptr<const dolfinx::common::IndexMap> imap_;
  int bs_ = 1;
  std::optional<dolfinx::la::Vector<double>> b_, du_;
  Vec b_p_ = nullptr, du_p_ = nullptr;
  std::optional<dolfinx::la::petsc::KrylovSolver> ksp_;
  MatNullSpace near_null_ = nullptr;
  double fref_ = 0; ///< |F_ext| at the envelope
  bool elastic_factorised_ = false;
  int factorisations_ = 0;
  double t_points_ = 0, t_residual_ = 0, t_jacobian_ = 0, t_solve_ = 0; ///< wall s

  // Newmark (average acceleration): a(u) = c0 (u - u_n) - c1 v_n - c2 a_n.
  double dt_ = 0, c0_ = 0, c1_ = 0, c2_ = 0;
  std::optional<dolfinx::la::Vector<double>> un_, vn_, an_, acc_, Macc_;
  Vec acc_p_ = nullptr, Macc_p_ = nullptr;

  /// The nearest owned dof block of each probe, and its owner rank.
  struct ProbeAt
  {
    int owner;
    std::int32_t block;
  };
  std::vector<ProbeAt> probes_;

  // Output: a temporary folder renamed into place when complete.
  std::unique_ptr<dolfinx::io::XDMFFile> xdmf_;
  std::filesystem::path tmp_dir_;
  std::shared_ptr<dolfinx::fem::Function<double>> u1_; ///< u on P1, for the XDMF file

  ScreenResult res_;
  std::vector<double> marker_, seed_; ///< per local cell, by mark()
};

} // namespace fdem::screen
