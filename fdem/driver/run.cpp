#include "driver/run.h"

#include "driver/interface_report.h"
#include "driver/run_output.h"
#include "solver/explicit_solver.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>

namespace fdem::driver
{

namespace
{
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

std::string fmt_duration(double s)
{
  if (s < 120)
    return fmt::format("{:.1f} s", s);
  if (s < 7200)
    return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.1f} h", s / 3600);
}

/// Wall seconds since construction.
class Stopwatch
{
public:
  double elapsed() const
  {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// Steps during which the energy error is not judged: the trapezoidal
/// external work lags the kinetic energy by one step at the start of a
/// load, so the relative error is O(1) for the first two or three steps
/// (1, 0.12, 0.05, ... when a load starts from rest).
constexpr long startup_steps = 5;
/// Consecutive steps above the threshold that count as a blow-up.
constexpr int blowup_persistence = 10;

/// The run loop: steps the solver to the end time (or time.max_steps, or
/// a [[stop]] condition), writes the rows and frames at their intervals,
/// prints the progress, and ends on divergence or a signal with the
/// outputs written up to the last good station. Fills the summary's
/// status, message and energy errors.
class RunLoop
{
public:
  RunLoop(const model::Model& model, const RunOptions& options, solver::ExplicitSolver& solver,
          RunOutput& out, const Stopwatch& watch, RunSummary& sum)
      : model_(model), options_(options), solver_(solver), out_(out), watch_(watch), sum_(sum),
        t_end_(model.time.end), eps_t_(1e-9 * t_end_), next_progress_(options.progress_interval)
  {
  }

  void run()
  {
    sum_.status = "completed";
    bool done = false;
    while (!done)
    {
      solver_.step(t_end_);
      const double ts = solver_.station_time();
      bool last = ts >= t_end_ - eps_t_ ||
                  (model_.time.max_steps > 0 && solver_.step_count() >= model_.time.max_steps);
      if (stop_reached(ts))
        last = true;
      const double err = solver_.energies().error();
      if (diverged(ts, err, last))
        break;
      bool row_written = false, frame_written = false;
      if (!write_due(ts, last, row_written, frame_written))
        break;
      if (!options_.quiet && watch_.elapsed() >= next_progress_)
        report_progress(ts, err);
      if (g_signal.load() != 0)
      {
        interrupt(ts, row_written, frame_written);
        break;
      }
      done = last;
    }
  }

private:
  /// The value a stop condition watches, at the station.
  double stop_value(const model::StopCondition& sc) const
  {
    const int gd = solver_.dim();
    auto value = [&](std::int32_t probe)
    {
      const std::size_t i =
          gd * static_cast<std::size_t>(solver_.current_node(model_.probes[probe].node)) +
          sc.component;
      return sc.velocity ? solver_.velocity_at_station(i) : solver_.displacement_at_station(i);
    };
    return value(sc.probe) - (sc.minus >= 0 ? value(sc.minus) : 0.0);
  }

  /// Whether a [[stop]] condition holds at the station (the first is
  /// recorded in the summary).
  bool stop_reached(double ts)
  {
    for (const auto& sc : model_.stops)
    {
      const double v = stop_value(sc);
      if ((sc.has_above && v >= sc.above) || (sc.has_below && v <= sc.below))
      {
        sum_.stopped_by = fmt::format("{} ({:.6g} at t = {:.6g} s)", sc.text, v, ts);
        return true;
      }
    }
    return false;
  }

  void set_diverged(std::string message)
  {
    sum_.status = "diverged";
    sum_.diverged_at_step = solver_.station_step();
    sum_.message = std::move(message);
  }

  /// Divergence at the station: a material failure, a non-finite energy,
  /// or an energy error above the limit for several consecutive steps after
  /// the start-up transient. A run that ends while its energy error is
  /// above the limit has blown up too, however few steps it had.
  bool diverged(double ts, double err, bool last)
  {
    const auto& e = solver_.energies();
    const bool finite =
        std::isfinite(e.kinetic) && std::isfinite(e.strain) && std::isfinite(e.external_work);
    if (solver_.station_step() >= report_from_step && finite)
      sum_.max_energy_error = std::max(sum_.max_energy_error, err);
    if (solver_.station_step() >= startup_steps && finite)
      above_ = err > model_.checks.abort_energy_error ? above_ + 1 : 0;
    if (const auto& why = solver_.material_failure(); !why.empty())
    {
      set_diverged(fmt::format("{}: run stopped at step {} (t = {:.6g} s): {}; results up to the "
                               "last good output were kept",
                               model_.file, solver_.station_step(), ts, why));
      return true;
    }
    if (!finite || above_ >= blowup_persistence || (last && above_ > 0))
    {
      set_diverged(fmt::format(
          "{}: run diverged at step {} (t = {:.6g} s): {}; results up to the last good output "
          "were kept",
          model_.file, solver_.station_step(), ts,
          finite ? fmt::format("energy_error {:.3g} above checks.abort_energy_error = {:g}", err,
                               model_.checks.abort_energy_error)
                 : std::string("non-finite energy (NaN or overflow)")));
      return true;
    }
    return false;
  }

  /// The rows and the frame due at the station (all at the last one);
  /// false when the frame's data are not finite (diverged).
  bool write_due(double ts, bool last, bool& row_written, bool& frame_written)
  {
    const auto& o = model_.output;
    if (last || ts >= next_history_ - eps_t_ || o.history_interval <= 0)
    {
      out_.write_rows();
      row_written = true;
      if (o.history_interval > 0)
        next_history_ = (std::floor(ts / o.history_interval + 1e-9) + 1) * o.history_interval;
    }
    if (last || ts >= next_field_ - eps_t_)
    {
      if (!out_.write_frame())
      {
        set_diverged(fmt::format("{}: run diverged at step {} (t = {:.6g} s): non-finite "
                                 "displacement or velocity; results up to the last good output "
                                 "were kept",
                                 model_.file, solver_.station_step(), ts));
        return false;
      }
      frame_written = true;
      next_field_ = o.field_interval > 0
                        ? (std::floor(ts / o.field_interval + 1e-9) + 1) * o.field_interval
                        : t_end_;
    }
    return true;
  }

  /// The progress line on stderr, with the time left: to the end time, or
  /// to time.max_steps if that comes first.
  void report_progress(double ts, double err)
  {
    const double el = watch_.elapsed();
    double eta = ts > 0 ? el * (t_end_ - ts) / ts : 0;
    if (model_.time.max_steps > 0 && solver_.step_count() > 0)
      eta = std::min(eta, el * static_cast<double>(model_.time.max_steps - solver_.step_count()) /
                              static_cast<double>(solver_.step_count()));
    std::fprintf(stderr,
                 "step %ld  t = %.4e s  dt = %.3e s  energy error %.2e  elapsed %s  left %s\n",
                 solver_.station_step(), ts, solver_.last_dt(), err, fmt_duration(el).c_str(),
                 fmt_duration(eta).c_str());
    next_progress_ = el + options_.progress_interval;
  }

  /// A signal arrived: the station's row and frame are written if they
  /// were not yet.
  void interrupt(double ts, bool row_written, bool frame_written)
  {
    sum_.status = "interrupted";
    sum_.message = fmt::format("{}: interrupted by signal {} at step {} (t = {:.6g} s); results "
                               "up to this step were kept",
                               model_.file, g_signal.load(), solver_.station_step(), ts);
    if (!row_written)
      out_.write_rows();
    if (!frame_written)
      out_.write_frame();
  }

  const model::Model& model_;
  const RunOptions& options_;
  solver::ExplicitSolver& solver_;
  RunOutput& out_;
  const Stopwatch& watch_;
  RunSummary& sum_;
  const double t_end_, eps_t_;
  double next_history_ = 0, next_field_ = 0, next_progress_;
  int above_ = 0; ///< consecutive steps with the energy error above the limit
};
} // namespace

RunSummary run(const model::Model& model, const RunOptions& options)
{
  const Stopwatch watch;
  // The solver first: bad input (an inverted element, a step above the
  // stable limit) must fail before earlier results are touched.
  solver::ExplicitSolver solver(model, options.threads);
  // The bonds as found at t = 0 (topology changes may move them later).
  const auto interfaces = interface_reports(model, solver);
  SignalGuard signals;
  RunOutput out(model, solver, options.out_dir);

  RunSummary sum;
  sum.stable_dt = solver.stable_step().dt;
  sum.dt = solver.next_dt();
  RunLoop(model, options, solver, out, watch, sum).run();
  out.close();

  sum.steps = solver.step_count();
  sum.end_time = solver.station_time();
  sum.wall_time = watch.elapsed();
  sum.final_energy_error = solver.energies().error();
  sum.element_updates_per_second =
      sum.wall_time > 0
          ? static_cast<double>(sum.steps) * solver.element_set().size() / sum.wall_time
          : 0;
  sum.frames = out.frames();
  sum.history_rows = out.rows();
  write_run_json(options.out_dir / "run.json", model, solver, sum, interfaces);
  return sum;
}

} // namespace fdem::driver
