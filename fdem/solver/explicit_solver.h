#pragma once
/// Central differences with variable time steps and lumped mass, paper
/// eqs (8)-(13), with the energy audit of every step.

#include "contact/bonded_interface.h"
#include "contact/penalty_contact.h"
#include "element/element_set.h"
#include "element/solid3d.h"
#include "element/tri3_plane_stress.h"
#include "model/model.h"
#include "solver/topology.h"

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace fdem::solver
{

/// Energies at the current time station t_n (N mm = mJ).
struct Energies
{
  double kinetic = 0;    ///< 1/2 v_n.M.v_n with v_n from eq (10)
  double strain = 0;     ///< 1/2 u_n.K.u_n
  double contact = 0;    ///< penalty energy stored in contacts and bonds
  double dissipated = 0; ///< all losses: the six accounts below
  double damping = 0;    ///< by mass-proportional damping
  double friction = 0;   ///< by Coulomb slip in contacts
  double fracture = 0;   ///< by bond damage (per interface: bonds().dissipated())
  double topology = 0;   ///< kinetic energy lost to mass re-lumping at topology changes
  double plastic = 0;    ///< by intra-ply softening (Hoffman plasticity, paper section 6)
  /// Elastic energy of the integration points that failed within a step
  /// beyond the softening law's dissipation in that step (their stress
  /// drops to zero between two steps; see
  /// element::ElementSet::add_internal_forces). Booked as dissipated.
  double abrupt_release = 0;
  double external_work = 0; ///< work of loads and prescribed motions (trapezoidal in u)
  double initial = 0;       ///< E0 = kinetic + contact at t = 0 (the model starts undeformed)
  double peak = 0;          ///< largest kinetic + strain + contact so far
  /// Round-off scale: machine epsilon x the model's strain energy at unit
  /// strain (largest stiffness entry x volume, summed over the cells).
  double roundoff = 0;

  /// |K + S + C + D - W - E0| / max(W + E0, peak K + S + C, roundoff)
  double error() const;
};

/// The most steps a model may need to its end time (time.end over the first
/// step, or time.max_steps if smaller). 1e9 steps of 10^4 elements at 70 M
/// element-updates/s (one core, docs/performance.md) take 40 hours; a
/// larger count is a unit mistake in time.end, a material or a penalty.
inline constexpr double max_expected_steps = 1e9;

class ExplicitSolver
{
public:
  /// Build the element set, lumped mass and stable step of `model`.
  /// Throws InputError for an inverted element or, when the model asks for
  /// a time step, one above the stable limit.
  explicit ExplicitSolver(const model::Model& model, int threads = 1);
  /// The solver keeps a reference to the model: it must outlive the solver.
  ExplicitSolver(model::Model&&, int = 1) = delete;

  /// Advance from t_n to t_{n+1}. The step size is the user's or the
  /// automatic one, shortened to land on `t_stop` if given.
  void step(double t_stop = -1);

  long step_count() const { return step_; }
  double time() const { return t_; }
  double last_dt() const { return dt_prev_; }
  double next_dt() const { return dt_; }
  const element::StableStep& stable_step() const { return stable_; }
  const Energies& energies() const { return energy_; }
  int threads() const { return threads_; }

  /// Spatial dimension: 2 or 3 dofs per node (that of the model's mesh).
  int dim() const { return dim_; }

  /// After step(): u_{n+1}, v_{n+1/2} and a_n per dof (dim() per node).
  std::span<const double> displacement() const { return u_; }
  std::span<const double> velocity() const { return v_; }
  std::span<const double> acceleration() const { return a_; }
  std::span<const double> nodal_mass() const { return mass_; }
  /// Per model constraint: the force the support applies to its dof at the
  /// station t_n (m a_n + f_int - f_ext), N. Sum them over a group for the
  /// reaction of a support or the load of a prescribed motion.
  std::span<const double> reactions() const { return react_prev_; }
  /// The time station t_n that the last step() completed: its energies,
  /// accelerations a_n, and (reconstructed) u_n and v_n of eq (10).
  double station_time() const { return station_time_; }
  long station_step() const { return station_step_; }
  void displacement_at_station(std::span<double> out) const;
  void velocity_at_station(std::span<double> out) const;
  double displacement_at_station(std::size_t dof) const { return u_[dof] - dt_prev_ * v_[dof]; }
  double velocity_at_station(std::size_t dof) const { return v_[dof] - 0.5 * dtbar_ * a_[dof]; }

  /// The element set: every cell of the mesh, driven through the
  /// ElementSet interface (2D: element::Tri3PlaneStress; 3D:
  /// element::Solid3D, which groups its cells by type).
  const element::ElementSet& element_set() const { return *set_; }
  /// The set as its concrete type, for tests and tools that need more than
  /// the interface: the 2D triangles, or the 3D solids (std::logic_error
  /// when the model has the other dimension).
  const element::Tri3PlaneStress& elements() const;
  const element::Solid3D& solids() const;
  /// The material history of the element set (material/law.h).
  const element::MaterialState& material_state() const { return material_; }
  /// Contact between the bodies (empty without [[contact]]), 2D or 3D.
  const contact::PenaltyContact& contact() const { return contact_; }
  /// The bonded interfaces (empty without [[interfaces]]), 2D or 3D.
  const contact::BondedInterfaces& bonds() const { return bonds_; }
  /// Empty, or why a material return mapping failed (element, stress):
  /// the run cannot go on.
  const std::string& material_failure() const
  {
    if (!topology_failure_.empty())
      return topology_failure_;
    return material_.message;
  }
  /// Body of every node.
  std::span<const std::int32_t> node_body() const { return node_body_; }
  std::span<const double> coordinates() const { return x_; }
  std::int32_t num_nodes() const { return static_cast<std::int32_t>(x_.size() / dim_); }
  /// Bumped whenever the mesh (nodes, cells) changes.
  int mesh_version() const { return mesh_version_; }

  /// Split cell `c` into three triangles around a new node at its centroid.
  /// The displacement field is unchanged (the new node takes the linear
  /// interpolant), mass and linear momentum are conserved exactly, the
  /// stable step is recomputed. The kinetic energy of the velocity
  /// fluctuation within the cell that lumping redistributes is booked as
  /// dissipated, so the energy audit stays closed.
  void split_cell_at_centroid(std::int32_t c);

  /// Cracks formed from failed elements so far (solver/topology.h).
  using CrackStats = solver::CrackStats;
  const CrackStats& crack_stats() const { return topology_.stats(); }
  /// True when some section forms cracks (failure model with crack != none).
  bool forms_cracks() const { return topology_.forms_cracks(); }
  /// Connected components of the mesh (cells sharing a node are joined):
  /// the number of fragments and the fragment of every cell.
  std::int32_t fragments() const { return topology_.fragments(); }
  std::span<const std::int32_t> fragment_of_cell() const { return topology_.fragment_of_cell(); }
  /// Current connectivity (3 per cell in 2D; in 3D cell c is cells()[cell_offsets()[c] ..
  /// cell_offsets()[c + 1]) of type cell_types()[c]) and the section and body of every cell.
  std::span<const std::int32_t> cells() const { return cells_; }
  std::span<const std::int32_t> cell_offsets() const { return cell_offsets_; }
  std::span<const mesh::CellType> cell_types() const { return cell_types_; }
  std::span<const std::int32_t> cell_section() const { return section_; }
  std::span<const std::int32_t> cell_body() const { return body_; }
  /// Per cell: bit k set when its edge from local node k to k+1 is a crack
  /// face (2D); in 3D bit f for local face f of mesh::faces_of (type).
  std::span<const std::uint8_t> crack_edges() const { return topology_.crack_edges(); }
  /// The topology-change object: crack state, fragments, counters.
  const Topology& topology() const { return topology_; }
  /// The constraints in force: the model's, then those the topology changes
  /// gave to new nodes (copies of constrained nodes). reactions() follows
  /// this order.
  const std::vector<model::DofConstraint>& constraints() const { return constraints_; }

  /// Form cracks through the given cells now (the same topology change as
  /// for failed elements: mesh::form_cracks, then the state carried over).
  /// For tests, benchmarks and prescribed initial cracks.
  void form_cracks(std::span<const mesh::CrackRequest> requests,
                   mesh::CrackMethod method = mesh::CrackMethod::split);

  /// Renumber cells and nodes for locality (mesh::locality_order) and
  /// permute every per-node and per-cell array, constraint and load: a
  /// pure permutation. Done after cracks once the appended cells make up 2%
  /// of the mesh.
  void renumber_for_locality();

  /// The current index of a node of the model's mesh: cracks renumber the
  /// nodes for locality (a separated node's original keeps the model node).
  std::int32_t current_node(std::int32_t model_node) const { return node_of_model_[model_node]; }
  /// The point loads in force (the model's, on the current node numbers).
  const std::vector<model::DofLoad>& loads() const { return loads_; }

  /// Total linear momentum sum m v_{n-1/2} (z = 0 in 2D).
  std::array<double, 3> momentum() const;
  double total_mass() const;

  std::size_t memory_bytes() const;

private:
  void rebuild_mesh_data();
  /// The mesh arrays, for the topology object.
  MeshRef mesh_ref() { return {dim_, x_, cells_, cell_offsets_, cell_types_}; }
  /// Form the cracks that failed elements ask for (topology_.plan), or the
  /// given ones: the mesh changes, the state is carried over, open cracks
  /// relieve their cells, and the kinetic energy lost to re-lumping is
  /// booked.
  void form_cracks();
  void form_cracks(const CrackPlan& plan);
  /// Carry the solver's state over a change made by topology_.change (x_,
  /// cells_ already changed): new nodes, per-cell arrays, constraints,
  /// masses, contact and bonds, fragments. The element sets' failure state
  /// is carried by the caller.
  void apply_topology_change(const mesh::TopologyChange& change);
  /// No element may come out of a topology change inverted: else
  /// topology_failure_ says which (the run cannot go on).
  void check_inversion();
  double nodal_kinetic_energy() const;

  /// The element bound combined with the contact and bond springs.
  void update_stable_step();
  /// Input errors of the first step: a stable step that is zero, subnormal
  /// or not finite, or more than max_expected_steps steps to the end.
  void check_initial_step() const;
  std::vector<double> node_masses() const;
  /// The boundary of the current mesh (mesh::extract_surface; 2D segments
  /// with their cell's thickness).
  mesh::Surface surface() const;
  /// The next step: the user's (bounded by the stable step when checked) or
  /// the safety factor times the stable step.
  double planned_dt() const;
  void choose_dt();

  const model::Model& model_;
  int threads_ = 1;
  int dim_ = 2;
  std::vector<double> x_;                  ///< reference coordinates, dim per node
  std::vector<std::int32_t> cells_;        ///< 3 per cell (2D), see cell_offsets_ (3D)
  std::vector<std::int32_t> cell_offsets_; ///< 3D: num_cells + 1 offsets into cells_
  std::vector<mesh::CellType> cell_types_; ///< 3D: type per cell
  std::vector<std::int32_t> section_;      ///< per cell
  std::vector<std::int32_t> body_;         ///< body per cell
  std::vector<std::int32_t> node_body_;    ///< body per node
  contact::PenaltyContact contact_;
  contact::BondedInterfaces bonds_;
  double bond_omega2_ = 0;                   ///< squared frequency the bonds add (stable step)
  double contact_omega2_ = 0;                ///< squared frequency contact adds (stable step)
  double element_dt_ = 0;                    ///< the elements' stable step alone
  std::unique_ptr<element::ElementSet> set_; ///< every cell (element_set())
  element::MaterialState material_;          ///< advanced by set_'s force evaluation
  element::StableStep stable_;
  int mesh_version_ = 0;
  std::vector<model::DofConstraint> constraints_;
  std::vector<model::DofLoad> loads_;
  std::vector<std::int32_t> node_of_model_; ///< model node -> current node
  /// Crack state, fragments and their counters.
  Topology topology_;
  std::string topology_failure_;

  // State (flat, per dof)
  std::vector<double> u_, v_, a_, f_;
  std::vector<double> mass_, minv_; ///< per dof; minv = 0 on constrained dofs
  std::vector<double> load_prev_;   ///< F_{n-1} of each load entry
  std::vector<double> react_prev_;  ///< reaction F_{n-1} of each constraint
  std::vector<double> slots_;       ///< per-thread partial sums (2 per thread)

  long step_ = 0;
  double t_ = 0;
  double dt_ = 0;      ///< dt_n to be taken next
  double dt_prev_ = 0; ///< dt_{n-1}
  double dt_user_ = 0;
  double dtbar_ = 0; ///< dtbar_n of the last step
  double station_time_ = 0;
  long station_step_ = 0;
  Energies energy_;
};

} // namespace fdem::solver
