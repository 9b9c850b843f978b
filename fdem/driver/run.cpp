#include "driver/run.h"

#include "core/error.h"
#include "core/version.h"
#include "driver/cfc_filter.h"
#include "driver/interface_report.h"
#include "io/atomic_file.h"
#include "io/xdmf_writer.h"
#include "solver/explicit_solver.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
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

std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig)
{
  g_signal.store(sig);
}

/// Installs SIGINT/SIGTERM handlers for the duration of a run.
class SignalGuard
{
public:
  SignalGuard()
  {
    g_signal.store(0);
    old_int_ = std::signal(SIGINT, on_signal);
    old_term_ = std::signal(SIGTERM, on_signal);
  }
  ~SignalGuard()
  {
    std::signal(SIGINT, old_int_);
    std::signal(SIGTERM, old_term_);
  }
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

private:
  void (*old_int_)(int) = nullptr;
  void (*old_term_)(int) = nullptr;
};

bool all_finite(std::span<const double> v)
{
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

std::string fmt_duration(double s)
{
  if (s < 120)
    return fmt::format("{:.1f} s", s);
  if (s < 7200)
    return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.1f} h", s / 3600);
}

bool has_field(const model::Model& m, const char* name)
{
  return std::find(m.output.fields.begin(), m.output.fields.end(), name) != m.output.fields.end();
}

/// The CFC-filtered copies of history.csv's channels (SAE J211 / ISO
/// 6487): the raw values are kept per row while the run goes; at the end
/// the committed file is rewritten with a filtered column after the raw
/// ones (named "<column>.CFC<class>"), atomically.
class FilteredChannels
{
public:
  FilteredChannels(double cfc, std::vector<std::string> names) : cfc_(cfc), names_(std::move(names))
  {
  }
  bool enabled() const { return cfc_ > 0 && !names_.empty(); }
  void add_row(double t, std::span<const double> values)
  {
    t_.push_back(t);
    x_.insert(x_.end(), values.begin(), values.end());
  }
  /// Rewrite `path` (complete, committed) with the filtered columns.
  void append_to(const std::filesystem::path& path) const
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

private:
  double cfc_ = 0;
  std::vector<std::string> names_;
  std::vector<double> t_, x_; ///< per row: its time; its values (names_.size() each)
};

/// Steps during which the energy error is not judged: the trapezoidal
/// external work lags the kinetic energy by one step at the start of a
/// load, so the relative error is O(1) for the first two or three steps
/// (1, 0.12, 0.05, ... when a load starts from rest).
constexpr long startup_steps = 5;
/// Consecutive steps above the threshold that count as a blow-up.
constexpr int blowup_persistence = 10;
} // namespace

RunSummary run(const model::Model& model, const RunOptions& options)
{
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(clock::now() - t_start).count(); };
  // The solver first: bad input (an inverted element, a step above the
  // stable limit) must fail before earlier results are touched.
  solver::ExplicitSolver solver(model, options.threads);
  // The bonds as found at t = 0 (topology changes may move them later).
  const auto interfaces = interface_reports(model, solver);
  const auto& bonds = solver.bonds();
  std::filesystem::create_directories(options.out_dir);
  // Remove the results of an earlier run so that nothing stale looks current.
  for (const char* f : {"results.xdmf", "results_bonds.xdmf", "results.h5", "history.csv",
                        "energy.csv", "run.json"})
    std::filesystem::remove(options.out_dir / f);

  SignalGuard signals;
  const double t_end = model.time.end;

  // The CFC filter needs rows at least 10 x CFC a second.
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
  std::vector<std::string> filtered_names;
  for (const auto& p : model.probes)
    for (int d = 0; d < solver.dim(); ++d)
      filtered_names.push_back(fmt::format("{}.a{}", p.name, "xyz"[d]));
  for (const auto& g : model.reaction_groups)
    for (int d = 0; d < solver.dim(); ++d)
      filtered_names.push_back(fmt::format("R.{}.{}", csv_name(g), "xyz"[d]));
  FilteredChannels filtered(model.output.filter_cfc, filtered_names);
  std::vector<double> filtered_row;

  io::XdmfWriter xdmf(options.out_dir);
  io::AtomicTextFile history(options.out_dir / "history.csv");
  io::AtomicTextFile energy(options.out_dir / "energy.csv");
  {
    std::string h = "step,time";
    const bool three_d = solver.dim() == 3;
    for (const auto& p : model.probes)
      for (const char* q : {"u", "v", "a"})
        for (int d = 0; d < solver.dim(); ++d)
          h += fmt::format(",{}.{}{}", p.name, q, "xyz"[d]);
    for (const auto& g : model.reaction_groups)
      h += three_d ? fmt::format(",R.{0}.x,R.{0}.y,R.{0}.z", csv_name(g))
                   : fmt::format(",R.{0}.x,R.{0}.y", csv_name(g));
    if (solver.forms_cracks())
      h += ",fragments,cracks";
    history.write(h + "\n");
    // The columns of the issue first, then the parts of `dissipated`, then
    // the fracture energy of each bonded interface.
    std::string e = "step,time,dt,kinetic,strain,contact,dissipated,external_work,energy_error,"
                    "damping,friction,fracture,topology,plastic,abrupt_release";
    std::vector<std::string> seen;
    for (std::size_t k = 0; k < bonds.num_interfaces(); ++k)
    {
      std::string name = csv_name(bonds.name(k));
      if (std::find(seen.begin(), seen.end(), name) != seen.end())
        name += fmt::format("#{}", k);
      seen.push_back(name);
      e += ",fracture." + name;
    }
    energy.write(e + "\n");
  }

  const bool want_u = has_field(model, "displacement"), want_v = has_field(model, "velocity");
  const bool want_s = has_field(model, "stress"), want_e = has_field(model, "strain");
  std::vector<double> u_n, v_n, eps, sig, cell_a, cell_b, cell_c, cell_t;
  int mesh_id = -1, mesh_version = -1;

  RunSummary sum;
  sum.stable_dt = solver.stable_step().dt;
  sum.dt = solver.next_dt();

  // A frame is written only if its data are finite: a blow-up never puts
  // NaNs into the results.
  auto write_frame = [&]() -> bool
  {
    u_n.resize(solver.displacement().size());
    v_n.resize(u_n.size());
    solver.displacement_at_station(u_n);
    solver.velocity_at_station(v_n);
    if (!all_finite(u_n) || !all_finite(v_n))
      return false;
    if (solver.mesh_version() != mesh_version)
    {
      mesh_id =
          solver.dim() == 2
              ? xdmf.write_mesh(solver.coordinates(), solver.elements().connectivity(),
                                solver.elements().section_of_cell())
              : xdmf.write_mesh(solver.coordinates(), 3, solver.cells(), solver.cell_offsets(),
                                solver.cell_types(), solver.cell_section());
      mesh_version = solver.mesh_version();
    }
    xdmf.begin_frame(solver.station_time(), solver.station_step(), mesh_id);
    if (want_u)
      xdmf.node_vector("displacement", u_n, solver.dim());
    if (want_v)
      xdmf.node_vector("velocity", v_n, solver.dim());
    if ((want_s || want_e) && solver.dim() == 3)
    {
      const auto nc = static_cast<std::size_t>(solver.element_set().size());
      eps.resize(6 * nc);
      sig.resize(6 * nc);
      solver.solids().strain_stress(u_n, eps, sig);
      if (want_s)
        xdmf.cell_tensor6("stress", sig);
      if (want_e)
        xdmf.cell_tensor6("strain", eps);
    }
    else if (want_s || want_e)
    {
      const auto nc = static_cast<std::size_t>(solver.element_set().size());
      eps.resize(3 * nc);
      sig.resize(3 * nc);
      solver.elements().strain_stress(u_n, eps, sig);
      if (want_s)
        xdmf.cell_tensor("stress", sig);
      if (want_e)
        xdmf.cell_tensor("strain", eps);
    }
    if (solver.dim() == 3 && solver.solids().has_failure())
    {
      // The intra-ply failure state per cell: the mean softening of its
      // points, failed when all have failed, the mode of its first yield.
      const auto nc = static_cast<std::size_t>(solver.element_set().size());
      cell_a.assign(nc, 0.0);
      cell_b.assign(nc, 0.0);
      cell_c.assign(nc, 0.0);
      solver.solids().cell_failure(cell_a, cell_b, cell_c);
      xdmf.cell_scalar("softening", cell_a);
      xdmf.cell_scalar("failed", cell_b);
      xdmf.cell_scalar("failure_mode", cell_c);
    }
    if (solver.elements().has_failure())
    {
      // The intra-ply failure state per cell.
      const auto& st = solver.elements().failure_state();
      const auto nc = static_cast<std::size_t>(solver.element_set().size());
      cell_a.assign(nc, 0.0);
      cell_b.assign(nc, 0.0);
      cell_c.assign(nc, 0.0);
      cell_t.assign(3 * nc, 0.0);
      for (std::size_t c = 0; c < nc; ++c)
      {
        cell_a[c] = st.failed[c] ? 1.0 : st.kappa_u[c] > 0 ? st.kappa[c] / st.kappa_u[c] : 0.0;
        cell_b[c] = st.failed[c];
        cell_c[c] = st.mode[c];
        cell_t[3 * c] = st.eps_p[3 * c];
        cell_t[3 * c + 1] = st.eps_p[3 * c + 1];
        cell_t[3 * c + 2] = 0.5 * st.eps_p[3 * c + 2];
      }
      xdmf.cell_scalar("softening", cell_a);
      xdmf.cell_scalar("failed", cell_b);
      xdmf.cell_scalar("failure_mode", cell_c);
      xdmf.cell_tensor("plastic_strain_ply", cell_t);
    }
    if (solver.forms_cracks())
    {
      // The fragment (connected component) of every cell.
      const auto frag = solver.fragment_of_cell();
      cell_a.assign(frag.begin(), frag.end());
      xdmf.cell_scalar("fragment", cell_a);
    }
    if (!bonds.empty())
    {
      // The bond map: every bond at its node's current position.
      const int gd = solver.dim();
      const auto bn = bonds.bond_nodes();
      std::vector<double> xb(gd * bn.size()), iface(bn.size()), mix(bn.size());
      for (std::size_t i = 0; i < bn.size(); ++i)
      {
        for (int d = 0; d < gd; ++d)
          xb[gd * i + d] = solver.coordinates()[gd * bn[i] + d] + u_n[gd * bn[i] + d];
        iface[i] = bonds.bond_interface()[i];
        mix[i] = std::min(bonds.mixity()[i], 1e6);
      }
      xdmf.begin_point_frame(solver.station_time(), solver.station_step(), xb, gd);
      xdmf.point_scalar("damage", bonds.damage());
      xdmf.point_scalar("normal_opening", bonds.normal_opening());
      xdmf.point_scalar("shear_opening", bonds.shear_opening());
      xdmf.point_scalar("mode_mixity", mix);
      xdmf.point_scalar("interface", iface);
    }
    xdmf.end_frame();
    ++sum.frames;
    return true;
  };

  std::vector<double> reaction_sum;
  auto write_rows = [&]
  {
    const auto& e = solver.energies();
    std::string erow = fmt::format(
        "{},{:.12g},{:.6g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.6g},{:.12g},{:.12g},"
        "{:.12g},{:.12g},{:.12g},{:.12g}",
        solver.station_step(), solver.station_time(), solver.last_dt(), e.kinetic, e.strain,
        e.contact, e.dissipated, e.external_work, e.error(), e.damping, e.friction, e.fracture,
        e.topology, e.plastic, e.abrupt_release);
    for (const double d : bonds.dissipated())
      erow += fmt::format(",{:.12g}", d);
    energy.write(erow + "\n");
    std::string row = fmt::format("{},{:.12g}", solver.station_step(), solver.station_time());
    const auto a = solver.acceleration();
    const int gd = solver.dim();
    filtered_row.clear();
    for (const auto& p : model.probes)
    {
      const std::size_t i = gd * static_cast<std::size_t>(solver.current_node(p.node));
      for (int d = 0; d < gd; ++d)
        row += fmt::format(",{:.12g}", solver.displacement_at_station(i + d));
      for (int d = 0; d < gd; ++d)
        row += fmt::format(",{:.12g}", solver.velocity_at_station(i + d));
      for (int d = 0; d < gd; ++d)
      {
        row += fmt::format(",{:.12g}", a[i + d]);
        filtered_row.push_back(a[i + d]);
      }
    }
    if (!model.reaction_groups.empty())
    {
      // Force the supports apply, summed per group (at the station t_n).
      reaction_sum.assign(gd * model.reaction_groups.size(), 0.0);
      // The solver's constraints: the model's and those of node copies
      // made by cracks.
      const auto r = solver.reactions();
      const auto& cons = solver.constraints();
      for (std::size_t i = 0; i < cons.size(); ++i)
        if (const auto g = cons[i].reaction_group; g >= 0)
          reaction_sum[gd * static_cast<std::size_t>(g) + cons[i].dof % gd] += r[i];
      for (const double f : reaction_sum)
        row += fmt::format(",{:.12g}", f);
      filtered_row.insert(filtered_row.end(), reaction_sum.begin(), reaction_sum.end());
    }
    if (filtered.enabled())
      filtered.add_row(solver.station_time(), filtered_row);
    if (solver.forms_cracks())
      row += fmt::format(",{},{}", solver.fragments(), solver.crack_stats().cracks);
    history.write(row + "\n");
    ++sum.history_rows;
  };

  const double eps_t = 1e-9 * t_end;
  double next_history = 0, next_field = 0, next_progress = options.progress_interval;
  int above = 0;
  sum.status = "completed";
  bool done = false;
  // The value a stop condition watches, at the station.
  auto stop_value = [&](const model::StopCondition& sc)
  {
    const int gd = solver.dim();
    auto value = [&](std::int32_t probe)
    {
      const std::size_t i =
          gd * static_cast<std::size_t>(solver.current_node(model.probes[probe].node)) +
          sc.component;
      return sc.velocity ? solver.velocity_at_station(i) : solver.displacement_at_station(i);
    };
    return value(sc.probe) - (sc.minus >= 0 ? value(sc.minus) : 0.0);
  };
  while (!done)
  {
    solver.step(t_end);
    const double ts = solver.station_time();
    bool last = ts >= t_end - eps_t ||
                (model.time.max_steps > 0 && solver.step_count() >= model.time.max_steps);
    for (const auto& sc : model.stops)
    {
      const double v = stop_value(sc);
      if ((sc.has_above && v >= sc.above) || (sc.has_below && v <= sc.below))
      {
        sum.stopped_by = fmt::format("{} ({:.6g} at t = {:.6g} s)", sc.text, v, ts);
        last = true;
        break;
      }
    }
    const auto& e = solver.energies();
    const double err = e.error();
    bool row_written = false, frame_written = false;

    // Divergence: a non-finite energy, or an energy error above the limit for
    // several consecutive steps after the start-up transient.
    const bool finite =
        std::isfinite(e.kinetic) && std::isfinite(e.strain) && std::isfinite(e.external_work);
    if (solver.station_step() >= report_from_step && finite)
      sum.max_energy_error = std::max(sum.max_energy_error, err);
    if (solver.station_step() >= startup_steps && finite)
    {
      above = err > model.checks.abort_energy_error ? above + 1 : 0;
    }
    // A run that ends while its energy error is above the limit has blown up
    // too, however few steps it had.
    if (const auto& why = solver.material_failure(); !why.empty())
    {
      sum.status = "diverged";
      sum.diverged_at_step = solver.station_step();
      sum.message = fmt::format("{}: run stopped at step {} (t = {:.6g} s): {}; results up to the "
                                "last good output were kept",
                                model.file, solver.station_step(), ts, why);
      break;
    }
    if (!finite || above >= blowup_persistence || (last && above > 0))
    {
      sum.status = "diverged";
      sum.diverged_at_step = solver.station_step();
      sum.message = fmt::format(
          "{}: run diverged at step {} (t = {:.6g} s): {}; results up to the last good output "
          "were kept",
          model.file, solver.station_step(), ts,
          finite ? fmt::format("energy_error {:.3g} above checks.abort_energy_error = {:g}", err,
                               model.checks.abort_energy_error)
                 : std::string("non-finite energy (NaN or overflow)"));
      break;
    }

    if (last || ts >= next_history - eps_t || model.output.history_interval <= 0)
    {
      write_rows();
      row_written = true;
      if (model.output.history_interval > 0)
        next_history = (std::floor(ts / model.output.history_interval + 1e-9) + 1) *
                       model.output.history_interval;
    }
    if (last || ts >= next_field - eps_t)
    {
      if (!write_frame())
      {
        sum.status = "diverged";
        sum.diverged_at_step = solver.station_step();
        sum.message = fmt::format("{}: run diverged at step {} (t = {:.6g} s): non-finite "
                                  "displacement or velocity; results up to the last good output "
                                  "were kept",
                                  model.file, solver.station_step(), ts);
        break;
      }
      frame_written = true;
      next_field = model.output.field_interval > 0
                       ? (std::floor(ts / model.output.field_interval + 1e-9) + 1) *
                             model.output.field_interval
                       : t_end;
    }
    if (!options.quiet && elapsed() >= next_progress)
    {
      const double el = elapsed();
      // Time left: to the end time, or to time.max_steps if that comes first.
      double eta = ts > 0 ? el * (t_end - ts) / ts : 0;
      if (model.time.max_steps > 0 && solver.step_count() > 0)
        eta = std::min(eta, el * static_cast<double>(model.time.max_steps - solver.step_count()) /
                                static_cast<double>(solver.step_count()));
      std::fprintf(stderr,
                   "step %ld  t = %.4e s  dt = %.3e s  energy error %.2e  elapsed %s  left %s\n",
                   solver.station_step(), ts, solver.last_dt(), err, fmt_duration(el).c_str(),
                   fmt_duration(eta).c_str());
      next_progress = el + options.progress_interval;
    }
    if (g_signal.load() != 0)
    {
      sum.status = "interrupted";
      sum.message = fmt::format("{}: interrupted by signal {} at step {} (t = {:.6g} s); results "
                                "up to this step were kept",
                                model.file, g_signal.load(), solver.station_step(), ts);
      if (!row_written)
        write_rows();
      if (!frame_written)
        write_frame();
      break;
    }
    done = last;
  }

  history.commit();
  if (filtered.enabled())
    filtered.append_to(options.out_dir / "history.csv");
  energy.commit();
  xdmf.finalize();

  sum.steps = solver.step_count();
  sum.end_time = solver.station_time();
  sum.wall_time = elapsed();
  sum.final_energy_error = solver.energies().error();
  sum.element_updates_per_second =
      sum.wall_time > 0
          ? static_cast<double>(sum.steps) * solver.element_set().size() / sum.wall_time
          : 0;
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
  if (!bonds.empty())
  {
    const auto& b = bonds.stats();
    j["bonds"] = {
        {"total", b.bonds}, {"intact", b.intact}, {"softening", b.softening}, {"failed", b.failed}};
  }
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
    j["interfaces"].push_back(ji);
  }
  if (solver.has_contact())
    j["contact"] = {{"candidates", solver.contact_stats().candidates},
                    {"active", solver.contact_stats().active},
                    {"rebuilds", solver.contact_stats().rebuilds}};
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
  {
    // The accounts of the dissipated energy at the end (N mm). topology and
    // abrupt_release are booked, not integrated: the kinetic energy that
    // mass re-lumping at topology changes removes, and the elastic energy
    // of points that failed within one step.
    const auto& e = solver.energies();
    j["dissipated"] = {{"total", e.dissipated},
                       {"damping", e.damping},
                       {"friction", e.friction},
                       {"fracture", e.fracture},
                       {"plastic", e.plastic},
                       {"topology", e.topology},
                       {"abrupt_release", e.abrupt_release}};
  }
  io::write_file_atomic(options.out_dir / "run.json", j.dump(2) + "\n");
  return sum;
}

} // namespace fdem::driver
