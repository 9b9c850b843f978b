#pragma once
/// The shared set-up of fdem-bench: the models and meshes every subject
/// benchmarks, the timing of steps, and every call into the library's
/// element sets, contact, bonds, material laws and topology changes. Those
/// are reached from common.cpp only, so that a change of their interfaces
/// is fixed there and nowhere else in bench/; the benchmark files use the
/// model description, the solver's constructor and step(), and its
/// read-outs (memory_bytes(), displacement(), next_dt(), material_failure()).

#include "model/model.h"
#include "solver/explicit_solver.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace fdem::bench
{

// ---------------------------------------------------------------------------
// Models

/// The 100k mesh (224 x 224 squares, 100,352 triangles) and the paper's beam
/// (95 x 20 squares on an 80 x 2 mm strip, 3,800 triangles).
constexpr std::int64_t big_mesh = 100352;
constexpr std::int64_t beam_mesh = 3800;

/// Steps taken before any timing.
constexpr int warmup_steps = 10;

/// A cantilever of a T300-like ply (`elements` = big_mesh or beam_mesh):
/// left edge fixed, -10 N in y at the middle of the right edge, and an
/// initial bending-like velocity so that every dof is active from the first
/// step (no zero or subnormal regions ahead of a wave front). Small-strain
/// (linear) kinematics, the elastic step of the targets.
std::unique_ptr<model::Model> make_cantilever(std::int64_t elements, double angle_deg);

/// The 100k cantilever (0 deg, small strain) with the Hoffman failure
/// model on every element (fracture energies 40 and 2 N/mm). That many
/// elements per thousand, in a patch at the clamped corner, get strengths
/// so low (Yt = Yc = 0.05, S12 = 0.1, Xt = Xc = 1 MPa, Gf 1e3 N/mm: they
/// soften slowly) that they are plastic in every timed step.
std::unique_ptr<model::Model> make_failure_model(double plastic_permille);

/// Eight [0/90] plies (1 mm, 4 cells through each), each its own discrete
/// body, non-matching meshes (cells 0.25 and 0.3 mm long alternately),
/// 99,744 triangles on 425 mm; seven bonded interfaces found at t = 0
/// (about 22k bonds, AS4/PEEK-like law, all intact) and, with `contact`,
/// frictional contact between neighbouring plies. Cantilever with an
/// initial bending velocity, as make_cantilever.
std::unique_ptr<model::Model> make_layered_model(bool contact);

/// The 100k cantilever as a T300 ply with the failure model (cracks by
/// splitting) and self-contact, finite kinematics.
std::unique_ptr<model::Model> make_crack_model();

/// The crack model on the current mesh of `cracked` (its cells and nodes
/// as a new model, renumbered for locality like any model read from a
/// file), with the same clamp (by position) and initial velocity field.
std::unique_ptr<model::Model> make_crack_model_on(const solver::ExplicitSolver& cracked);

/// A 100 x 100 x 2 mm T300 plate of 160 x 160 x 2 hexahedra: as 102,400
/// wedges (two plies of one layer, the ply mesh of the paper), 51,200
/// hexahedra or 307,200 tetrahedra. Clamped on x = 0, set moving with a
/// bending velocity field.
std::unique_ptr<model::Model> make_plate_3d(mesh::CellType type, double angle_deg, bool finite);

/// The 100k cantilever (45 deg) and its 1-thread solver after warmup_steps.
struct WarmCantilever
{
  std::unique_ptr<model::Model> model = make_cantilever(big_mesh, 45);
  solver::ExplicitSolver solver{*model, 1};
  WarmCantilever();
};

// ---------------------------------------------------------------------------
// What the solver holds (counts read through the library's interfaces)

/// Cells of the solver's mesh (2D or 3D).
std::int64_t num_elements(const solver::ExplicitSolver& s);
/// Colours of the 2D element set's block schedule.
int num_colours(const solver::ExplicitSolver& s);
/// Bonds of the 2D bonded interfaces, and how many have failed.
struct BondCounts
{
  std::int64_t bonds = 0, failed = 0;
};
BondCounts bond_counts(const solver::ExplicitSolver& s);
/// 2D elements with plastic strain (kappa > 0) and failed ones.
struct PlasticCounts
{
  std::int64_t plastic = 0, failed = 0;
};
PlasticCounts plastic_counts(const solver::ExplicitSolver& s);

// ---------------------------------------------------------------------------
// Element sets on their own

/// The element set of `model` on its own: its 2D triangles or its 3D solids
/// (`affine_wedges` false: every wedge in the general storage and kernel),
/// with the model's kinematics.
class Elements
{
public:
  explicit Elements(const model::Model& model, bool affine_wedges = true);
  ~Elements();
  /// (Re)build: gradients, volumes, block colouring (default block size).
  void build();
  /// The exact element stable step of the built set, seconds.
  double stable_dt() const;
  /// f += f_int(u), one thread, with or without the strain energy.
  void add_forces(std::span<const double> u, std::span<double> f, bool energy);
  std::int32_t size() const;
  std::size_t memory_bytes() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The block colouring of the cells of `model` alone (2D, default block
/// size); returns the number of blocks.
std::size_t colour_blocks(const model::Model& model);

// ---------------------------------------------------------------------------
// Contact on its own

/// A checkerboard of unit squares (dim 2: two triangles each, 4 boundary
/// nodes) or unit cubes (dim 3: one hexahedron each, 12 contact triangles,
/// 8 boundary nodes) with gaps of 0.05, alternating between two bodies in
/// contact, those of body 1 pressed 0.06 into a neighbour along x (about
/// half of the boundary nodes in contact in 2D, 17 candidate pairs per node
/// in 3D: a dense worst case). Generated in Morton order, as fdem orders
/// every mesh (mesh::reorder_for_locality): a row-major order would make
/// the rebuild's counting sort scatter across the whole table at 1M nodes.
class ContactCheckerboard
{
public:
  ContactCheckerboard(int dim, std::int64_t boundary_nodes);
  ~ContactCheckerboard();
  /// Move every node by more than half the skin (or back): the next step
  /// rebuilds the broad phase.
  void move();
  /// One contact force evaluation (with a rebuild if the nodes moved).
  void step();
  std::int64_t boundary_nodes() const;
  std::int64_t candidates() const;
  std::int64_t active() const;
  std::size_t memory_bytes() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------
// The plane-stress Hoffman return on its own

/// `n` material points of a T300 ply, each 0.1% to 2% beyond its softened
/// surface (an explicit step moves a point far less), matrix or fibre law
/// by the mode of the state (Gf 2 and 40 N/mm, l_c 0.5 mm), or, with
/// `elastic`, inside the surface (the elastic check alone).
class HoffmanPoints
{
public:
  HoffmanPoints(bool elastic, int n);
  ~HoffmanPoints();
  struct Totals
  {
    long failures = 0, iterations = 0;
  };
  /// Return every point from the same start.
  Totals return_all();
  int size() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------
// Topology changes

/// Form cracks through the cells met by a vertical line x = x0 from the
/// bottom edge up to height h (crack direction along y), in one batch.
void form_crack_line(solver::ExplicitSolver& s, double x0, double h);
/// Cracks the solver has formed so far.
long cracks_formed(const solver::ExplicitSolver& s);

// ---------------------------------------------------------------------------
// Measuring

/// Resident set size of this process (bytes), after malloc_trim.
double rss_bytes();

/// items_per_second = `items` x iterations (elements built, boundary nodes
/// checked, ... per second).
inline void set_items(benchmark::State& state, std::int64_t items)
{
  state.SetItemsProcessed(items * static_cast<std::int64_t>(state.iterations()));
}

/// Run `step` once per benchmark iteration, timing each step as well: on a
/// machine shared with other processes the median step ("p50") and the
/// fastest step ("best") are far less noisy than the mean rate. Counters
/// are element-updates per second: items_per_second and updates/s (the
/// mean rate), p50_updates/s, best_updates/s.
template <class Step> void timed_steps(benchmark::State& state, std::int64_t elements, Step&& step)
{
  using clock = std::chrono::steady_clock;
  std::vector<double> t;
  t.reserve(static_cast<std::size_t>(state.max_iterations));
  for (auto _ : state)
  {
    const auto t0 = clock::now();
    step();
    benchmark::ClobberMemory();
    t.push_back(std::chrono::duration<double>(clock::now() - t0).count());
  }
  const auto ne = static_cast<double>(elements);
  set_items(state, elements);
  state.counters["updates/s"] =
      benchmark::Counter(ne * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  if (t.empty())
    return;
  std::sort(t.begin(), t.end());
  state.counters["p50_updates/s"] = ne / t[t.size() / 2];
  state.counters["best_updates/s"] = ne / t.front();
}

/// Fail the benchmark if the solver's energy audit error is not finite or
/// above `limit` (a sanity check of the stepped model); returns the error.
double check_energy(benchmark::State& state, const solver::ExplicitSolver& s, double limit = 0.05);

/// Time units of the benchmarks: steps in microseconds, set-up and contact
/// in milliseconds.
constexpr auto us = benchmark::kMicrosecond;
constexpr auto ms = benchmark::kMillisecond;

} // namespace fdem::bench
