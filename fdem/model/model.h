#pragma once
/// A model resolved to mesh indices: what the solver needs, nothing of the
/// file it came from except names for messages and output.

#include "contact/contact_law.h"
#include "contact/interface_spec.h"
#include "element/section.h"
#include "mesh/mesh.h"
#include "model/time_function.h"

#include <cstdint>
#include <string>
#include <vector>

namespace fdem::model
{

/// f_ext[dof](t) = value * functions[function](t)
struct DofLoad
{
  std::int32_t dof = 0;
  double value = 0;
  std::int32_t function = 0;
};

enum class ConstraintKind : std::uint8_t
{
  fixed,       ///< u = 0 (also symmetry planes: the normal component)
  velocity,    ///< v = value * f(t)
  displacement ///< u = value * f(t)
};

struct DofConstraint
{
  std::int32_t dof = 0;
  ConstraintKind kind = ConstraintKind::fixed;
  double value = 0;
  std::int32_t function = 0;
  std::string origin; ///< "boundary[i] (group)" for messages
  /// Index into Model::reaction_groups whose reaction this dof adds to
  /// (-1: none).
  std::int32_t reaction_group = -1;
};

/// A named point whose nearest node is recorded.
struct Probe
{
  std::string name;
  std::int32_t node = 0;
  double x = 0, y = 0, z = 0; ///< requested position (z = 0 in 2D)
  double distance = 0;        ///< from the requested position to the node
};

struct TimeSettings
{
  double end = 0;              ///< end time, s
  double dt = 0;               ///< user time step, 0: automatic
  std::string dt_where;        ///< "file:line:col" of time.dt, for messages
  std::string end_where;       ///< "file:line:col" of time.end, for messages
  double safety_factor = 0.9;  ///< automatic dt = safety_factor * stable limit
  bool check_stability = true; ///< refuse a user dt above the stable limit
  long max_steps = 0;          ///< 0: no limit
};

struct OutputSettings
{
  double field_interval = 0;   ///< s between XDMF frames (0: first and last only)
  double history_interval = 0; ///< s between history/energy rows (0: every step)
  std::vector<std::string> fields = {"displacement", "velocity", "stress", "strain"};
  /// Channel frequency class (SAE J211-1 / ISO 6487) of the filtered copies
  /// of the reaction and probe acceleration columns of history.csv, Hz; 0:
  /// none.
  double filter_cfc = 0;
  std::string filter_where; ///< "file:line:col" of output.filter_cfc, for messages
};

/// Stop the run (status completed) once a probe's displacement or velocity
/// component, or the difference of two probes' (an opening), reaches a
/// value.
struct StopCondition
{
  std::string text;        ///< "stop[0]: upper.uy - lower.uy >= 0.5", for messages
  std::int32_t probe = 0;  ///< index into Model::probes
  std::int32_t minus = -1; ///< index of a probe whose value is subtracted, -1: none
  bool velocity = false;   ///< v instead of u
  int component = 0;       ///< x, y, z
  double above = 0;        ///< stop when the value >= above (if has_above)
  double below = 0;        ///< stop when the value <= below (if has_below)
  bool has_above = false, has_below = false;
};

struct CheckSettings
{
  double abort_energy_error = 0.5; ///< energy_error that counts as a blow-up
};

/// Contact between two discrete bodies (or a body with itself).
struct ContactPair
{
  std::int32_t body_a = 0, body_b = 0;
  contact::ContactLaw law;
};

struct Model
{
  std::string file; ///< model file, for messages
  std::string title;
  mesh::Mesh mesh; ///< reordered for locality
  std::vector<element::Section> sections;
  std::vector<std::int32_t> section_of_cell;
  /// Discrete bodies: names, and the body of every cell. Nodes of different
  /// bodies never coincide (the reader separates them). Parts that name no
  /// body form the body "continuum".
  std::vector<std::string> bodies = {"continuum"};
  std::vector<std::int32_t> body_of_cell;
  std::vector<ContactPair> contacts;
  /// Bonded interfaces between bodies (found at t = 0 by proximity).
  std::vector<contact::InterfaceSpec> interfaces;
  std::vector<TimeFunction> functions; ///< functions[0] is the constant 1
  std::vector<DofLoad> loads;
  std::vector<DofConstraint> constraints;
  /// Physical groups of the [[boundary]] entries: history.csv records the
  /// summed reaction of each (R.<group>.x, R.<group>.y, R.<group>.z in 3D).
  std::vector<std::string> reaction_groups;
  std::vector<double> initial_velocity; ///< gdim per node
  std::vector<Probe> probes;
  TimeSettings time;
  OutputSettings output;
  CheckSettings checks;
  double mass_damping = 0; ///< alpha of f_damp = -alpha M v, 1/s
  /// Element kinematics: true "finite" (total Lagrangian, exact for large
  /// rotations), false "small" (linear elasticity). The model file's
  /// default "auto" is finite when the model has discrete bodies or contact.
  bool finite_strain = true;
  /// How the kinematics was chosen, for the model summary ("finite (auto:
  /// 3 bodies)", "small (given)", ...).
  std::string kinematics_choice;
  std::vector<StopCondition> stops;
};

} // namespace fdem::model
