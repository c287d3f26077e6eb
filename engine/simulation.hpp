#pragma once
// One run of a Scenario: integrate the closed loop on the output grid and record
// the datasets of docs/results_format.md §2.

#include <atomic>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/step_check.hpp"
#include "quadsim/integrators/integrator.hpp"

namespace quadsim {

// A row-major N x cols table with column names (and an optional unit per column).
struct Table {
  std::vector<std::string> columns;
  std::vector<std::string> units;  // empty, or one per column
  std::vector<double> data;        // row-major
  std::size_t rows() const { return columns.empty() ? 0 : data.size() / columns.size(); }
  std::size_t cols() const { return columns.size(); }
  double operator()(std::size_t r, std::size_t c) const { return data[r * columns.size() + c]; }
  std::span<const double> row(std::size_t r) const { return {data.data() + r * columns.size(), columns.size()}; }
  void push_row(std::span<const double> row) { data.insert(data.end(), row.begin(), row.end()); }
  void clear_rows() { data.clear(); }
};

// The recorded signals of one run (docs/results_format.md §2), plus status and statistics.
struct RunResult {
  std::vector<double> t;  // output times (s)
  Table state;            // N x 12 plant state
  Table aux_state;        // N x n_aux
  Table control;          // N x 4 applied U1..U4
  Table surface;          // N x 6 S_j
  Table gain;             // N x 6 q_j
  Table reference;        // N x 6 phi_d, theta_d, psi_d, x_d, y_d, z_d
  std::vector<SwitchEvent> events;  // event mode only; surface = channel 0..5 (phi .. z)
  // Optional: the same signals on every accepted integrator step (docs/model.md §10
  // chattering "on every accepted step"), when record_steps was requested.
  std::vector<double> step_t;
  Table step_control;
  Table step_surface;
  Table step_surface_rate;  // dS_j/dt at every accepted step (the sliding accuracy of S_dot)
  // Sampled-data control (docs/model.md §15): the controller samples taken; 0 otherwise.
  long samples = 0;
  // Over every output sample of the run, also those a sink took away (the whole-run
  // metrics, analysis/metric_registry.hpp): the largest 3-D position error |p_d - p|
  // (m) and the largest tilt of the body z axis from the vertical (deg); NaN without
  // samples.
  struct Peaks {
    double position_error = std::numeric_limits<double>::quiet_NaN();
    double tilt_deg = std::numeric_limits<double>::quiet_NaN();
  } peaks;

  RunStatus status;  // ok, or why the run ended early (the samples reached are kept)
  IntegratorStats stats;
  // Fixed-step integrators only: the stability check of the step (engine/step_check.hpp).
  std::optional<FixedStepCheck> fixed_step;
  // What the user should know about a run whose status is ok (one line each).
  std::vector<std::string> warnings;
};

// RunResult::peaks with one more output sample (x: its state, reference: its reference
// row), and over every output row of a recorded run (a run read back from a file).
void note_peaks(RunResult::Peaks& peaks, std::span<const double> x, std::span<const double> reference);
RunResult::Peaks peaks_over(const RunResult& run);

// Receives a run's records in chunks while it runs (streamed results: the memory a run
// needs does not grow with its horizon; io::RunStreamWriter writes them to a file).
class RunSink {
 public:
  virtual ~RunSink() = default;
  // Once, before any rows: every table's columns and units, no rows.
  virtual void begin(const RunResult& layout) = 0;
  // The rows recorded since the previous call (output grid and accepted steps), in
  // order; the last call also carries the events, the status and the statistics.
  virtual void append(const RunResult& chunk) = 0;
};

struct RunOptions {
  bool record_steps = false;  // also record control and surfaces at every accepted step
  // Wall-clock budget of the run (s); 0: none. Past it the run ends with status
  // TIME_BUDGET, keeping what it reached. Only then does the result depend on the clock.
  double wall_time_budget_s = 0.0;
  // With a sink the records go to it every chunk_rows rows, and the RunResult simulate()
  // returns holds only the rows with keep_from <= t <= keep_to (e.g. the metrics window)
  // and the last output row (where the run ended), with all events, the status and the
  // statistics.
  RunSink* sink = nullptr;
  // 1024 rows: one chunk of the results file (docs/results_format.md), so that with the
  // writer of io/run_schema.hpp every chunk but the last is written whole, once.
  std::size_t chunk_rows = 1024;
  double keep_from = 0.0, keep_to = 0.0;  // s
  // Without a sink: record the output grid only for keep_from <= t <= keep_to, for a
  // summary that needs the metrics window alone (a sweep's row). The samples outside it
  // cost no diagnostics: only their state's finiteness is checked and RunResult::peaks
  // taken (from the reference's position). A non-finite control or surface there is not
  // seen as a recorded row's would be (the integrator sees the state it makes).
  bool window_only = false;
  // When set, every output sample stores its time t here (relaxed), for a progress
  // display running in another thread.
  std::atomic<double>* progress = nullptr;
  // When set, read (relaxed) before every integrator step: once another thread stores
  // true, the run ends at the next step with status INTERRUPTED, keeping what it
  // reached (Ctrl-C in Python's quadsim.simulate). Results depend on it only then.
  const std::atomic<bool>* stop = nullptr;
};

// The output grid of docs/model.md §5: t_i = i * output_dt, the last point exactly t_final.
std::vector<double> output_grid(double t_final, double output_dt);

// Validates the scenario (throws ConfigError, engine/scenario.hpp; also when the
// accepted-step recording would exceed scenario.max_output_bytes) and integrates it
// with its configured integrator, within step_budget(scenario) accepted steps:
// smoothly, in event mode (docs/event_mode.md), or under the sampled-data controller
// (controller.sample_rate > 0, docs/model.md §15). A numerical failure does not throw:
// the samples reached so far are kept (or streamed) and `status` says why. No dataset of
// the result holds a NaN or an infinity: the first row holding one ends the records of
// its kind (output grid or accepted steps), and a run that was ok gets status NON_FINITE
// (t_reached: the last finite sample).
RunResult simulate(const Scenario& scenario, const RunOptions& options = {});

}  // namespace quadsim
