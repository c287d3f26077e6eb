#include "quadsim/engine/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <initializer_list>
#include <stdexcept>

#include <fmt/format.h>

#include "quadsim/engine/envelope.hpp"
#include "quadsim/engine/sampled/sample_driver.hpp"
#include "quadsim/engine/simulator.hpp"
#include "quadsim/engine/switched/event_driver.hpp"
#include "quadsim/integrators/registry.hpp"

namespace quadsim {

namespace {

// States kept over a fixed-step run for the stability check of its step.
constexpr std::size_t kFixedStepProbes = 8;

Table make_table(std::vector<std::string> columns, std::vector<std::string> units = {}) {
  Table t;
  t.columns = std::move(columns);
  t.units = std::move(units);
  return t;
}

// Records the datasets of docs/results_format.md §2 from (t, x) at the output times and
// accepted steps; with a sink, hands them on in chunks and keeps only a window.
class Recorder {
 public:
  Recorder(const ClosedLoop& loop, const RunOptions& options) : loop_(loop), options_(options) {
    init(rows_);
    if (options_.sink != nullptr) {
      init(kept_);
      options_.sink->begin(rows_);
    }
  }

  // on_set: event mode's channels on their second-order sliding sets.
  void record(double t, std::span<const double> x, const SwitchValues* sw, const std::vector<bool>* on_set = nullptr) {
    record_with(t, x, [&] { return loop_.diagnostics(t, x, sw, Rates::kWithout, on_set); });  // the grid has no S_dot
  }
  void record_step(double t, std::span<const double> x, const SwitchValues* sw,
                   const std::vector<bool>* on_set = nullptr) {
    record_step_with(t, [&] { return loop_.diagnostics(t, x, sw, Rates::kWith, on_set); });
  }

  // The same with the diagnostics computed by `diagnose` (the sampled controller's come
  // from the values it holds), only when the row is recorded.
  template <class Diagnose>
  void record_with(double t, std::span<const double> x, Diagnose&& diagnose) {
    if (options_.progress != nullptr) options_.progress->store(t, std::memory_order_relaxed);
    if (grid_cut_) return;
    if (options_.window_only && options_.sink == nullptr && !kept(t)) {
      const std::array<double, 3> position = loop_.reference_position(t);
      const std::array<double, 6> reference = {0.0, 0.0, 0.0, position[0], position[1], position[2]};
      if (const char* bad = first_non_finite(t, {{"state", x.first(12)}, {"aux_state", x.subspan(12)},
                                                 {"reference", reference}})) {
        grid_cut_ = true;
        non_finite(bad, t, last_t_);
        return;
      }
      last_t_ = t;
      note_peaks(x, reference);
      return;
    }
    const Diagnostics d = diagnose();
    // No NaN or infinity reaches a dataset: the first such row ends the grid's records
    // and, on a run that was going well, the run's status (docs/results_format.md §4).
    if (const char* bad = first_non_finite(t, {{"state", x.first(12)}, {"aux_state", x.subspan(12)},
                                               {"control", d.applied}, {"surface", d.S}, {"gain", d.q},
                                               {"reference", d.reference}})) {
      grid_cut_ = true;
      non_finite(bad, t, last_t_);
      return;
    }
    last_t_ = t;
    if (probe_every_ > 0) {  // fixed-step runs only
      if (grid_rows_++ % probe_every_ == 0) probes_.push_back(probe(t, x, d));
      last_probe_.t = t;  // its storage reused: no allocation per sample
      last_probe_.x.assign(x.begin(), x.end());
      std::copy(d.S.begin(), d.S.end(), last_probe_.S.begin());
    }
    note_peaks(x, d.reference);
    rows_.t.push_back(t);
    rows_.state.push_row(x.first(12));
    rows_.aux_state.push_row(x.subspan(12));
    rows_.control.push_row(d.applied);
    rows_.surface.push_row(d.S);
    rows_.gain.push_row(d.q);
    rows_.reference.push_row(d.reference);
    if (rows_.t.size() >= options_.chunk_rows) flush();
  }

  template <class Diagnose>
  void record_step_with(double t, Diagnose&& diagnose) {
    if (steps_cut_) return;
    const Diagnostics d = diagnose();
    if (const char* bad = first_non_finite(
            t, {{"steps/control", d.applied}, {"steps/surface", d.S}, {"steps/surface_rate", d.S_dot}})) {
      steps_cut_ = true;
      non_finite(bad, t, last_step_t_);
      return;
    }
    last_step_t_ = t;
    rows_.step_t.push_back(t);
    rows_.step_control.push_row(d.applied);
    rows_.step_surface.push_row(d.S);
    rows_.step_surface_rate.push_row(d.S_dot);
    if (rows_.step_t.size() >= options_.chunk_rows) flush();
  }

  // The run: everything recorded, or with a sink the last chunk handed on (with the
  // events, status and statistics) and the kept window returned.
  RunResult finish(std::vector<SwitchEvent> events, const RunStatus& integration_status, const IntegratorStats& stats,
                   long samples = 0) {
    const RunStatus& status = integration_status.ok() && !non_finite_.ok() ? non_finite_ : integration_status;
    rows_.events = std::move(events);
    rows_.status = status;
    rows_.stats = stats;
    rows_.samples = samples;
    rows_.peaks = peaks_;
    if (options_.sink == nullptr) return std::move(rows_);
    flush();
    // The run's last sample too, so that a run that ended before (or after) the window
    // says where it ended, as the whole run would.
    if (!last_row_.t.empty() && (kept_.t.empty() || kept_.t.back() < last_row_.t.back())) append_row(kept_, last_row_, 0);
    kept_.events = std::move(rows_.events);
    kept_.status = status;
    kept_.stats = stats;
    kept_.samples = samples;
    kept_.peaks = peaks_;
    return std::move(kept_);
  }

  // Fixed-step runs: keep about `count` states spread over the grid of `grid_size`
  // samples (and the last), for the step's stability check (engine/step_check.hpp).
  void keep_probes(std::size_t grid_size, std::size_t count) {
    probe_every_ = std::max<std::size_t>(1, (grid_size + count - 1) / std::max<std::size_t>(1, count));
  }
  // The states kept by keep_probes, the last recorded sample included.
  std::vector<StateSample> probes() const {
    std::vector<StateSample> all = probes_;
    if (!last_probe_.x.empty() && (all.empty() || all.back().t != last_probe_.t)) all.push_back(last_probe_);
    return all;
  }

 private:
  using Named = std::pair<const char*, std::span<const double>>;
  // The name ("<table>", or "t") of the first of t and values holding a NaN or an
  // infinity; nullptr when all are finite.
  static const char* first_non_finite(double t, std::initializer_list<Named> values) {
    if (!std::isfinite(t)) return "t";
    for (const auto& [name, v] : values)
      if (!std::all_of(v.begin(), v.end(), [](double y) { return std::isfinite(y); })) return name;
    return nullptr;
  }

  void non_finite(const char* what, double t_bad, double t_last) {
    if (!non_finite_.ok()) return;  // the first one found is the cause
    non_finite_ = {RunStatus::Code::kNonFinite, t_last,
                   fmt::format("NON_FINITE {} at t = {:.17g} s: the datasets end before it", what, t_bad)};
  }

  StateSample probe(double t, std::span<const double> x, const Diagnostics& d) const {
    StateSample p;
    p.t = t;
    p.x.assign(x.begin(), x.end());
    std::copy(d.S.begin(), d.S.end(), p.S.begin());
    return p;
  }

  void init(RunResult& run) const {
    run.state = make_table({"phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot", "x", "x_dot", "y", "y_dot",
                            "z", "z_dot"},
                           {"rad", "rad/s", "rad", "rad/s", "rad", "rad/s", "m", "m/s", "m", "m/s", "m", "m/s"});
    run.aux_state = make_table(loop_.layout().aux_columns(), loop_.layout().aux_units());
    run.control = make_table({"U1", "U2", "U3", "U4"}, {"N", "N", "N", "N m"});
    run.surface = make_table({"S_phi", "S_theta", "S_psi", "S_x", "S_y", "S_z"},
                             {"rad/s", "rad/s", "rad/s", "m/s", "m/s", "m/s"});
    run.gain = make_table({"q_phi", "q_theta", "q_psi", "q_x", "q_y", "q_z"}, gain_units());
    run.reference = make_table({"phi_d", "theta_d", "psi_d", "x_d", "y_d", "z_d"}, {"rad", "rad", "rad", "m", "m", "m"});
    run.step_control = make_table(run.control.columns, run.control.units);
    run.step_surface = make_table(run.surface.columns, run.surface.units);
    run.step_surface_rate = make_table({"S_phi_dot", "S_theta_dot", "S_psi_dot", "S_x_dot", "S_y_dot", "S_z_dot"},
                                       {"rad/s^2", "rad/s^2", "rad/s^2", "m/s^2", "m/s^2", "m/s^2"});
  }

  bool kept(double t) const { return t >= options_.keep_from && t <= options_.keep_to; }

  // RunResult::peaks over every output sample, before a sink takes the rows away.
  void note_peaks(std::span<const double> x, std::span<const double> reference) {
    quadsim::note_peaks(peaks_, x, reference);
  }

  // Row i of from's output-grid tables, appended to to's.
  static void append_row(RunResult& to, const RunResult& from, std::size_t i) {
    to.t.push_back(from.t[i]);
    for (auto [table, source] : {std::pair{&to.state, &from.state}, {&to.aux_state, &from.aux_state},
                                 {&to.control, &from.control}, {&to.surface, &from.surface},
                                 {&to.gain, &from.gain}, {&to.reference, &from.reference}})
      table->push_row(source->row(i));
  }

  // Hands the rows to the sink, keeps those in the window, clears them.
  void flush() {
    if (options_.sink == nullptr) return;
    options_.sink->append(rows_);
    for (std::size_t i = 0; i < rows_.t.size(); ++i)
      if (kept(rows_.t[i])) append_row(kept_, rows_, i);
    if (!rows_.t.empty()) {
      if (last_row_.t.empty()) init(last_row_);
      last_row_.t.clear();
      for (Table* table : {&last_row_.state, &last_row_.aux_state, &last_row_.control, &last_row_.surface,
                           &last_row_.gain, &last_row_.reference})
        table->clear_rows();
      append_row(last_row_, rows_, rows_.t.size() - 1);
    }
    for (std::size_t i = 0; i < rows_.step_t.size(); ++i) {
      if (!kept(rows_.step_t[i])) continue;
      kept_.step_t.push_back(rows_.step_t[i]);
      kept_.step_control.push_row(rows_.step_control.row(i));
      kept_.step_surface.push_row(rows_.step_surface.row(i));
      kept_.step_surface_rate.push_row(rows_.step_surface_rate.row(i));
    }
    rows_.t.clear();
    rows_.step_t.clear();
    for (Table* table : {&rows_.state, &rows_.aux_state, &rows_.control, &rows_.surface, &rows_.gain,
                         &rows_.reference, &rows_.step_control, &rows_.step_surface, &rows_.step_surface_rate})
      table->clear_rows();
  }

 public:
  // Room for the samples the tables will hold (a chunk with a sink, and the samples of
  // the kept window; else every output sample), so that recording never moves them:
  // many short runs in a sweep would spend a tenth of their time there, and each page a
  // growing table moves to is new memory, which costs more to touch than to fill
  // (docs/performance.md §5).
  void reserve(const std::vector<double>& grid) {
    const auto reserve_grid = [](RunResult& r, std::size_t samples) {
      r.t.reserve(samples);
      for (Table* t : {&r.state, &r.aux_state, &r.control, &r.surface, &r.gain, &r.reference})
        t->data.reserve(samples * t->cols());
    };
    if (options_.sink == nullptr) {
      reserve_grid(rows_, options_.window_only ? static_cast<std::size_t>(std::count_if(
                                                     grid.begin(), grid.end(), [&](double t) { return kept(t); }))
                                               : grid.size());
      return;
    }
    reserve_grid(rows_, std::min(grid.size(), options_.chunk_rows));
    reserve_grid(kept_, static_cast<std::size_t>(std::count_if(grid.begin(), grid.end(), [&](double t) { return kept(t); })) + 1);
  }

 private:
  const ClosedLoop& loop_;
  RunOptions options_;
  RunResult rows_;  // the rows not yet handed on (all of them without a sink)
  RunResult kept_;  // with a sink: the rows in [keep_from, keep_to]
  RunResult last_row_;  // with a sink: the last output row handed on
  RunResult::Peaks peaks_;
  bool grid_cut_ = false, steps_cut_ = false;  // a non-finite row ended their records
  double last_t_ = 0.0, last_step_t_ = 0.0;    // of the last row recorded
  RunStatus non_finite_ = RunStatus::success(0.0);
  std::size_t probe_every_ = 0, grid_rows_ = 0;
  std::vector<StateSample> probes_;
  StateSample last_probe_;  // the last sample recorded (x empty before the first)
};

SwitchValues to_values(std::span<const double> sw) {
  SwitchValues v;
  std::copy_n(sw.begin(), kChannelCount, v.begin());
  return v;
}

}  // namespace

void note_peaks(RunResult::Peaks& p, std::span<const double> x, std::span<const double> reference) {
  using namespace plant_index;
  const double ex = reference[3] - x[kX], ey = reference[4] - x[kY], ez = reference[5] - x[kZ];
  const double error = std::sqrt(ex * ex + ey * ey + ez * ez), tilt = tilt_deg(x);
  p.position_error = std::isnan(p.position_error) ? error : std::max(p.position_error, error);
  p.tilt_deg = std::isnan(p.tilt_deg) ? tilt : std::max(p.tilt_deg, tilt);
}

RunResult::Peaks peaks_over(const RunResult& run) {
  RunResult::Peaks p;
  for (std::size_t i = 0; i < run.t.size(); ++i) note_peaks(p, run.state.row(i), run.reference.row(i));
  return p;
}

std::vector<double> output_grid(double t_final, double output_dt) {
  if (!(t_final > 0.0) || !(output_dt > 0.0) || !std::isfinite(t_final) || !std::isfinite(output_dt))
    throw std::invalid_argument("output_grid: t_final and output_dt must be finite and positive");
  const auto n = static_cast<long>(std::floor(t_final / output_dt + 1e-9));
  std::vector<double> grid;
  grid.reserve(n + 2);
  for (long i = 0; i <= n; ++i) grid.push_back(std::min(i * output_dt, t_final));
  if (t_final - grid.back() > 1e-9 * output_dt) grid.push_back(t_final);
  grid.back() = t_final;
  return grid;
}

namespace {

RunResult integrate_scenario(const Scenario& scenario, const ClosedLoop& loop, Recorder& recorder,
                             const RunOptions& options) {

  const std::vector<double> grid = output_grid(scenario.t_final, scenario.output_dt);
  recorder.reserve(grid);
  const bool sampled = scenario.controller.sample_rate > 0.0;
  if (!integrator_info(scenario.integrator).adaptive && !sampled) recorder.keep_probes(grid.size(), kFixedStepProbes);
  IntegratorOptions opts = scenario.integrator_options;
  opts.max_steps = step_budget(scenario);
  opts.record_steps = options.record_steps;
  opts.stop = options.stop;
  if (options.wall_time_budget_s > 0.0)
    opts.deadline = std::chrono::steady_clock::now() +
                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(options.wall_time_budget_s));
  const auto integrator = make_integrator(scenario.integrator, opts);
  const std::vector<double> x0 = loop.initial_state();

  // The envelope (docs/model.md §13): root functions appended to the system's, only
  // when a limit is set, so that runs without one integrate exactly as before.
  const Envelope envelope(scenario);
  if (envelope.active()) {
    if (auto outside = envelope.violation(0.0, x0)) {
      recorder.record(0.0, x0, nullptr);
      return recorder.finish({}, *outside, {});
    }
  }
  const StopFunctions* stops = envelope.active() ? &envelope : nullptr;
  LoopObservers observers;
  // Where a disturbance jumps (a step): the loop restarts the integrator there.
  const std::vector<double> jumps = loop.discontinuities(0.0, scenario.t_final);

  if (sampled) {
    const SampledClosedLoop sampled_loop(loop, 1.0 / scenario.controller.sample_rate);
    SamplingHooks hooks(sampled_loop,
                        {scenario.controller.sample_rate, static_cast<int>(scenario.controller.delay_samples)}, 0.0,
                        scenario.t_final);
    const auto held_values = [&hooks] {
      ClosedLoop::Held h;
      std::copy_n(hooks.held().begin(), ClosedLoop::kHeldCount, h.begin());
      return h;
    };
    observers.record_sample_restarts = true;
    observers.output = [&](double t, std::span<const double> x) {
      recorder.record_with(t, x, [&] { return loop.diagnostics_held(t, x, held_values(), Rates::kWithout); });
    };
    if (options.record_steps)
      observers.step = [&](double t, std::span<const double> x) {
        recorder.record_step_with(t, [&] { return loop.diagnostics_held(t, x, held_values()); });
      };
    const LoopResult res =
        run_loop(*integrator, hooks.system(), stops, 0.0, x0, scenario.t_final, grid, hooks, observers, jumps);
    return recorder.finish({}, res.status, res.stats, hooks.samples());
  }

  if (scenario.controller.switching_mode == SwitchingMode::kEvent) {
    const SwitchedClosedLoop switched(loop);
    SwitchingHooks hooks(switched, with_integrator_tolerances(scenario.switching, scenario.integrator_options),
                         integrator_info(scenario.integrator).uses_jacobian);
    // The samples of a segment come before the event that ends it: the mode in effect is
    // the segment's.
    // On a second-order set the recorded v_j is the value u_j the control takes in its
    // place (docs/event_mode.md §10).
    observers.output = [&](double t, std::span<const double> x) {
      std::vector<double> sw;
      const std::vector<double> state = hooks.recorded_state(t, x, sw);
      const SwitchValues values = to_values(sw);
      recorder.record(t, state, &values, &hooks.mode().second_order);
    };
    if (options.record_steps)
      observers.step = [&](double t, std::span<const double> x) {
        std::vector<double> sw;
        const std::vector<double> state = hooks.recorded_state(t, x, sw);
        const SwitchValues values = to_values(sw);
        recorder.record_step(t, state, &values, &hooks.mode().second_order);
      };
    const LoopResult res =
        run_loop(*integrator, hooks.system(), stops, 0.0, x0, scenario.t_final, grid, hooks, observers, jumps);
    return recorder.finish(hooks.events(), res.status, res.stats);
  }

  // The samples go to the recorder as the integrator makes them; on a failure those up
  // to it are what a user debugging the blow-up needs.
  LoopHooks plain;
  observers.output = [&](double t, std::span<const double> x) { recorder.record(t, x, nullptr); };
  if (options.record_steps)
    observers.step = [&](double t, std::span<const double> x) { recorder.record_step(t, x, nullptr); };
  const LoopResult res = run_loop(*integrator, loop, stops, 0.0, x0, scenario.t_final, grid, plain, observers, jumps);
  return recorder.finish({}, res.status, res.stats);
}

}  // namespace

RunResult simulate(const Scenario& scenario, const RunOptions& options) {
  validate(scenario);
  check_output_size(scenario, options.record_steps);
  const ClosedLoop loop(scenario);
  Recorder recorder(loop, options);
  RunResult run = integrate_scenario(scenario, loop, recorder, options);
  // The step check is made on the continuous closed loop; under the sampled controller rk4
  // integrates the plant with a held input instead, which it does not describe.
  if (!integrator_info(scenario.integrator).adaptive && scenario.controller.sample_rate == 0.0) {
    run.fixed_step = check_fixed_step(loop, scenario.integrator_options.h, recorder.probes());
    if (run.fixed_step->unstable()) run.warnings.push_back(run.fixed_step->warning());
  }
  return run;
}

}  // namespace quadsim
