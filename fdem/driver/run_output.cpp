#include "driver/run_output.h"

#include "core/error.h"
#include "core/version.h"
#include "driver/cfc_filter.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>

namespace fdem::driver
{

namespace
{
/// A name usable as a CSV column: commas and double quotes become '_'.
std::string csv_name(std::string name)
{
  std::replace_if(
      name.begin(), name.end(), [](char c) { return c == ',' || c == '"'; }, '_');
  return name;
}

bool all_finite(std::span<const double> v)
{
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

bool has_field(const model::Model& m, const char* name)
{
  return std::find(m.output.fields.begin(), m.output.fields.end(), name) != m.output.fields.end();
}

/// fn(bonds) on the model's bonded interfaces (one set in 2D and 3D).
template <class Fn> decltype(auto) with_bonds(const solver::ExplicitSolver& solver, Fn&& fn)
{
  return fn(solver.bonds());
}

/// The channels history.csv gives filtered copies of: the probes'
/// accelerations and the reactions.
std::vector<std::string> filtered_names(const model::Model& model, int dim)
{
  std::vector<std::string> names;
  for (const auto& p : model.probes)
    for (int d = 0; d < dim; ++d)
      names.push_back(fmt::format("{}.a{}", p.name, "xyz"[d]));
  for (const auto& g : model.reaction_groups)
    for (int d = 0; d < dim; ++d)
      names.push_back(fmt::format("R.{}.{}", csv_name(g), "xyz"[d]));
  return names;
}

/// Remove the results of an earlier run so that nothing stale looks
/// current, and check that the CFC filter has rows at least 10 x CFC a
/// second. Returns out_dir.
const std::filesystem::path& prepare(const std::filesystem::path& out_dir,
                                     const model::Model& model,
                                     const solver::ExplicitSolver& solver)
{
  std::filesystem::create_directories(out_dir);
  for (const char* f : {"results.xdmf", "results_bonds.xdmf", "results.h5", "history.csv",
                        "energy.csv", "run.json"})
    std::filesystem::remove(out_dir / f);
  if (const double cfc = model.output.filter_cfc; cfc > 0)
  {
    const double interval = std::max(model.output.history_interval, solver.next_dt());
    if (1 / interval < cfc_min_sample_rate(cfc))
      throw InputError(fmt::format(
          "{}: output.filter_cfc = {:g}: the history rows are {:.4g} s apart ({:.4g} a second); "
          "SAE J211 needs at least 10 x CFC = {:.4g} a second: set output.history_interval <= "
          "{:.4g} s or choose a class <= {:.4g}",
          model.output.filter_where.empty() ? model.file : model.output.filter_where, cfc, interval,
          1 / interval, cfc_min_sample_rate(cfc), 1 / cfc_min_sample_rate(cfc),
          1 / (10 * interval)));
  }
  return out_dir;
}
} // namespace

FilteredChannels::FilteredChannels(double cfc, std::vector<std::string> names)
    : cfc_(cfc), names_(std::move(names))
{
}

void FilteredChannels::add_row(double t, std::span<const double> values)
{
  t_.push_back(t);
  x_.insert(x_.end(), values.begin(), values.end());
}

void FilteredChannels::append_to(const std::filesystem::path& path) const
{
  const std::size_t nc = names_.size(), nr = t_.size();
  std::vector<std::vector<double>> filtered(nc);
  std::vector<double> col(nr);
  for (std::size_t c = 0; c < nc; ++c)
  {
    for (std::size_t r = 0; r < nr; ++r)
      col[r] = x_[r * nc + c];
    filtered[c] = cfc_filter(t_, col, cfc_);
  }
  std::ifstream in(path);
  io::AtomicTextFile out(path);
  std::string line;
  std::getline(in, line);
  for (const auto& n : names_)
    line += fmt::format(",{}.CFC{:g}", n, cfc_);
  out.write(line + "\n");
  for (std::size_t r = 0; r < nr && std::getline(in, line); ++r)
  {
    for (std::size_t c = 0; c < nc; ++c)
      line += fmt::format(",{:.12g}", filtered[c][r]);
    out.write(line + "\n");
  }
  out.commit();
}

RunOutput::RunOutput(const model::Model& model, const solver::ExplicitSolver& solver,
                     const std::filesystem::path& out_dir)
    : model_(model), solver_(solver), out_dir_(prepare(out_dir, model, solver)),
      filtered_(model.output.filter_cfc, filtered_names(model, solver.dim())), xdmf_(out_dir_),
      history_(out_dir_ / "history.csv"), energy_(out_dir_ / "energy.csv"),
      want_u_(has_field(model, "displacement")), want_v_(has_field(model, "velocity")),
      want_s_(has_field(model, "stress")), want_e_(has_field(model, "strain"))
{
  write_headers();
}

void RunOutput::write_headers()
{
  std::string h = "step,time";
  const bool three_d = solver_.dim() == 3;
  for (const auto& p : model_.probes)
    for (const char* q : {"u", "v", "a"})
      for (int d = 0; d < solver_.dim(); ++d)
        h += fmt::format(",{}.{}{}", p.name, q, "xyz"[d]);
  for (const auto& g : model_.reaction_groups)
    h += three_d ? fmt::format(",R.{0}.x,R.{0}.y,R.{0}.z", csv_name(g))
                 : fmt::format(",R.{0}.x,R.{0}.y", csv_name(g));
  if (solver_.forms_cracks())
    h += ",fragments,cracks";
  history_.write(h + "\n");
  // The columns of the issue first, then the parts of `dissipated`, then
  // the fracture energy of each bonded interface.
  std::string e = "step,time,dt,kinetic,strain,contact,dissipated,external_work,energy_error,"
                  "damping,friction,fracture,topology,plastic,abrupt_release";
  with_bonds(solver_,
             [&](const auto& bonds)
             {
               std::vector<std::string> seen;
               for (std::size_t k = 0; k < bonds.num_interfaces(); ++k)
               {
                 std::string name = csv_name(bonds.name(k));
                 if (std::find(seen.begin(), seen.end(), name) != seen.end())
                   name += fmt::format("#{}", k);
                 seen.push_back(name);
                 e += ",fracture." + name;
               }
             });
  energy_.write(e + "\n");
}

std::string RunOutput::energy_row() const
{
  const auto& e = solver_.energies();
  std::string erow = fmt::format(
      "{},{:.12g},{:.6g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.6g},{:.12g},{:.12g},"
      "{:.12g},{:.12g},{:.12g},{:.12g}",
      solver_.station_step(), solver_.station_time(), solver_.last_dt(), e.kinetic, e.strain,
      e.contact, e.dissipated, e.external_work, e.error(), e.damping, e.friction, e.fracture,
      e.topology, e.plastic, e.abrupt_release);
  with_bonds(solver_,
             [&](const auto& b)
             {
               for (const double d : b.dissipated())
                 erow += fmt::format(",{:.12g}", d);
             });
  return erow;
}

std::string RunOutput::history_row()
{
  std::string row = fmt::format("{},{:.12g}", solver_.station_step(), solver_.station_time());
  const auto a = solver_.acceleration();
  const int gd = solver_.dim();
  filtered_row_.clear();
  for (const auto& p : model_.probes)
  {
    const std::size_t i = gd * static_cast<std::size_t>(solver_.current_node(p.node));
    for (int d = 0; d < gd; ++d)
      row += fmt::format(",{:.12g}", solver_.displacement_at_station(i + d));
    for (int d = 0; d < gd; ++d)
      row += fmt::format(",{:.12g}", solver_.velocity_at_station(i + d));
    for (int d = 0; d < gd; ++d)
    {
      row += fmt::format(",{:.12g}", a[i + d]);
      filtered_row_.push_back(a[i + d]);
    }
  }
  if (!model_.reaction_groups.empty())
  {
    // Force the supports apply, summed per group (at the station t_n).
    reaction_sum_.assign(gd * model_.reaction_groups.size(), 0.0);
    // The solver's constraints: the model's and those of node copies
    // made by cracks.
    const auto r = solver_.reactions();
    const auto& cons = solver_.constraints();
    for (std::size_t i = 0; i < cons.size(); ++i)
      if (const auto g = cons[i].reaction_group; g >= 0)
        reaction_sum_[gd * static_cast<std::size_t>(g) + cons[i].dof % gd] += r[i];
    for (const double f : reaction_sum_)
      row += fmt::format(",{:.12g}", f);
    filtered_row_.insert(filtered_row_.end(), reaction_sum_.begin(), reaction_sum_.end());
  }
  if (solver_.forms_cracks())
    row += fmt::format(",{},{}", solver_.fragments(), solver_.crack_stats().cracks);
  return row;
}

void RunOutput::write_rows()
{
  energy_.write(energy_row() + "\n");
  const std::string row = history_row();
  if (filtered_.enabled())
    filtered_.add_row(solver_.station_time(), filtered_row_);
  history_.write(row + "\n");
  ++rows_;
}

void RunOutput::write_strain_stress()
{
  if (!want_s_ && !want_e_)
    return;
  const bool three_d = solver_.dim() == 3;
  const std::size_t nv = three_d ? 6 : 3; // Voigt components
  const auto nc = static_cast<std::size_t>(solver_.element_set().size());
  eps_.resize(nv * nc);
  sig_.resize(nv * nc);
  solver_.element_set().strain_stress(solver_.material_state(), u_n_, eps_, sig_);
  auto write = [&](const char* name, const std::vector<double>& v)
  {
    if (three_d)
      xdmf_.cell_tensor6(name, v);
    else
      xdmf_.cell_tensor(name, v);
  };
  if (want_s_)
    write("stress", sig_);
  if (want_e_)
    write("strain", eps_);
}

void RunOutput::write_failure()
{
  const auto& set = solver_.element_set();
  if (!set.has_failure())
    return;
  // Per cell: the softening (3D: the mean of its points), failed (3D: when
  // all its points have failed), the mode of its first yield.
  const auto nc = static_cast<std::size_t>(set.size());
  const auto& st = solver_.material_state();
  cell_a_.assign(nc, 0.0);
  cell_b_.assign(nc, 0.0);
  cell_c_.assign(nc, 0.0);
  set.cell_failure(st, cell_a_, cell_b_, cell_c_);
  xdmf_.cell_scalar("softening", cell_a_);
  xdmf_.cell_scalar("failed", cell_b_);
  xdmf_.cell_scalar("failure_mode", cell_c_);
  if (solver_.dim() == 2)
  {
    // One point per triangle: its inelastic strain, tensor components.
    cell_t_.assign(3 * nc, 0.0);
    for (std::size_t c = 0; c < nc; ++c)
    {
      cell_t_[3 * c] = st.strain[3 * c];
      cell_t_[3 * c + 1] = st.strain[3 * c + 1];
      cell_t_[3 * c + 2] = 0.5 * st.strain[3 * c + 2];
    }
    xdmf_.cell_tensor("plastic_strain_ply", cell_t_);
  }
}

void RunOutput::write_bond_map()
{
  with_bonds(solver_,
             [&](const auto& b)
             {
               if (b.empty())
                 return;
               const int gd = solver_.dim();
               const auto bn = b.bond_nodes();
               std::vector<double> xb(gd * bn.size()), iface(bn.size()), mix(bn.size());
               for (std::size_t i = 0; i < bn.size(); ++i)
               {
                 for (int d = 0; d < gd; ++d)
                   xb[gd * i + d] = solver_.coordinates()[gd * bn[i] + d] + u_n_[gd * bn[i] + d];
                 iface[i] = b.bond_interface()[i];
                 mix[i] = std::min(b.mixity()[i], 1e6);
               }
               xdmf_.begin_point_frame(solver_.station_time(), solver_.station_step(), xb, gd);
               xdmf_.point_scalar("damage", b.damage());
               xdmf_.point_scalar("normal_opening", b.normal_opening());
               xdmf_.point_scalar("shear_opening", b.shear_opening());
               xdmf_.point_scalar("mode_mixity", mix);
               xdmf_.point_scalar("interface", iface);
             });
}

bool RunOutput::write_frame()
{
  u_n_.resize(solver_.displacement().size());
  v_n_.resize(u_n_.size());
  solver_.displacement_at_station(u_n_);
  solver_.velocity_at_station(v_n_);
  if (!all_finite(u_n_) || !all_finite(v_n_))
    return false;
  if (solver_.mesh_version() != mesh_version_)
  {
    mesh_id_ =
        solver_.dim() == 2
            ? xdmf_.write_mesh(solver_.coordinates(), solver_.cells(), solver_.cell_section())
            : xdmf_.write_mesh(solver_.coordinates(), 3, solver_.cells(), solver_.cell_offsets(),
                               solver_.cell_types(), solver_.cell_section());
    mesh_version_ = solver_.mesh_version();
  }
  xdmf_.begin_frame(solver_.station_time(), solver_.station_step(), mesh_id_);
  if (want_u_)
    xdmf_.node_vector("displacement", u_n_, solver_.dim());
  if (want_v_)
    xdmf_.node_vector("velocity", v_n_, solver_.dim());
  write_strain_stress();
  write_failure();
  if (solver_.forms_cracks())
  {
    // The fragment (connected component) of every cell.
    const auto frag = solver_.fragment_of_cell();
    cell_a_.assign(frag.begin(), frag.end());
    xdmf_.cell_scalar("fragment", cell_a_);
  }
  write_bond_map();
  xdmf_.end_frame();
  ++frames_;
  return true;
}

void RunOutput::close()
{
  history_.commit();
  if (filtered_.enabled())
    filtered_.append_to(out_dir_ / "history.csv");
  energy_.commit();
  xdmf_.finalize();
}

namespace
{
/// run.json's "interfaces": one entry per [[interfaces]] entry.
nlohmann::json interfaces_json(const std::vector<InterfaceReport>& interfaces)
{
  nlohmann::json list;
  for (const auto& r : interfaces)
  {
    nlohmann::json ji = {{"name", r.name},   {"transition", r.transition},
                         {"bonds", r.bonds}, {"initially_cracked", r.initially_cracked},
                         {"area", r.area},   {"node_spacing", r.spacing}};
    if (!r.transition)
    {
      ji["cohesive_zone_mode_i"] = r.zone_mode_i;
      ji["cohesive_zone_mode_ii"] = r.zone_mode_ii;
      ji["elements_in_zone"] = r.elements_in_zone;
    }
    list.push_back(ji);
  }
  return list;
}

/// run.json's state of the bonds, contact and cracks at the end.
void add_topology_json(nlohmann::json& j, const solver::ExplicitSolver& solver)
{
  with_bonds(solver,
             [&](const auto& bonds)
             {
               if (bonds.empty())
                 return;
               const auto& b = bonds.stats();
               j["bonds"] = {{"total", b.bonds},
                             {"intact", b.intact},
                             {"softening", b.softening},
                             {"failed", b.failed}};
             });
  if (!solver.contact().empty())
    j["contact"] = {{"candidates", solver.contact().stats().candidates},
                    {"active", solver.contact().stats().active},
                    {"rebuilds", solver.contact().stats().rebuilds}};
  if (solver.forms_cracks())
  {
    const auto& c = solver.crack_stats();
    j["fracture"] = {{"fragments", solver.fragments()},
                     {"cracks", c.cracks},
                     {"through_elements", c.splits},
                     {"along_edges", c.along_edges},
                     {"refused", c.refused},
                     {"detached", c.detached},
                     {"opened", c.opened},
                     {"separated_nodes", c.separated_nodes},
                     {"min_jacobian", solver.element_set().min_jacobian(solver.displacement())}};
  }
}

/// run.json's accounts of the dissipated energy at the end (N mm).
/// topology and abrupt_release are booked, not integrated: the kinetic
/// energy that mass re-lumping at topology changes removes, and the
/// elastic energy of points that failed within one step.
nlohmann::json dissipated_json(const solver::Energies& e)
{
  return {{"total", e.dissipated},
          {"damping", e.damping},
          {"friction", e.friction},
          {"fracture", e.fracture},
          {"plastic", e.plastic},
          {"topology", e.topology},
          {"abrupt_release", e.abrupt_release}};
}
} // namespace

void write_run_json(const std::filesystem::path& path, const model::Model& model,
                    const solver::ExplicitSolver& solver, const RunSummary& sum,
                    const std::vector<InterfaceReport>& interfaces)
{
  nlohmann::json j;
  j["version"] = fdem::version;
  j["model"] = model.file;
  j["title"] = model.title;
  j["status"] = sum.status;
  if (!sum.message.empty())
    j["message"] = sum.message;
  if (sum.diverged_at_step >= 0)
    j["diverged_at_step"] = sum.diverged_at_step;
  j["steps"] = sum.steps;
  j["end_time"] = sum.end_time;
  j["wall_time_s"] = sum.wall_time;
  j["element_updates_per_second"] = sum.element_updates_per_second;
  j["final_energy_error"] = std::isfinite(sum.final_energy_error) ? sum.final_energy_error : -1.0;
  j["max_energy_error"] = sum.max_energy_error;
  if (!sum.stopped_by.empty())
    j["stopped_by"] = sum.stopped_by;
  if (model.output.filter_cfc > 0)
    j["filter_cfc"] = model.output.filter_cfc;
  j["kinematics"] = model.kinematics_choice;
  j["stable_dt"] = sum.stable_dt;
  j["dt"] = sum.dt;
  j["nodes"] = solver.num_nodes();
  j["elements"] = solver.element_set().size();
  j["threads"] = solver.threads();
  j["frames"] = sum.frames;
  j["history_rows"] = sum.history_rows;
  j["memory_bytes"] = solver.memory_bytes();
  j["critical_element"] = solver.stable_step().cell;
  add_topology_json(j, solver);
  if (!interfaces.empty())
    j["interfaces"] = interfaces_json(interfaces);
  j["dissipated"] = dissipated_json(solver.energies());
  io::write_file_atomic(path, j.dump(2) + "\n");
}

} // namespace fdem::driver
