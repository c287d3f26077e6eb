#include "analysis/run_summary.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "analysis/metrics.hpp"
#include "engine/envelope.hpp"

namespace quadsim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<SummaryField> make_fields() {
  std::vector<SummaryField> f;
  const auto add = [&f](std::string name, std::string unit, bool integer, std::string doc) {
    f.push_back({std::move(name), std::move(unit), integer, std::move(doc)});
  };
  add("status_code", "", true, "0 ok, else the failure code (docs/results_format.md §4)");
  add("t_reached", "s", false, "simulated time reached");
  add("rms_position_error", "m", false, "RMS of the 3-D position error on the metrics window");
  add("max_position_error", "m", false, "max of the 3-D position error on the metrics window");
  add("rms_error_x", "m", false, "RMS of e_x on the metrics window");
  add("rms_error_y", "m", false, "RMS of e_y on the metrics window");
  add("rms_error_z", "m", false, "RMS of e_z on the metrics window");
  add("peak_position_error", "m", false, "max of the 3-D position error over every sample of the run");
  add("peak_tilt_deg", "deg", false, "max tilt from the vertical over every sample of the run");
  const char* u_units[] = {"N/s", "N/s", "N/s", "N m/s"};
  for (int k = 0; k < 4; ++k)
    add("tv_U" + std::to_string(k + 1), u_units[k], false, "total variation per second of U on the metrics window");
  const char* s_names[] = {"phi", "theta", "psi", "x", "y", "z"};
  for (const char* s : s_names)
    add(std::string("zero_crossings_S_") + s, "1/s", false, "sign changes per second of S on the metrics window");
  for (int k = 0; k < 4; ++k)
    add("hf_share_U" + std::to_string(k + 1), "", false, "share of the spectral energy of U above 5 Hz");
  for (const char* s : s_names)
    add(std::string("sliding_fraction_") + s, "", false, "event mode: share of the metrics window sliding");
  add("steps", "", true, "accepted steps");
  add("rejected_steps", "", true, "error-test failures");
  add("rhs_evals", "", true, "right-hand-side evaluations");
  add("jacobian_evals", "", true, "Jacobian evaluations");
  add("nonlinear_iterations", "", true, "nonlinear solver iterations");
  add("nonlinear_convergence_failures", "", true, "nonlinear solver convergence failures");
  add("root_evals", "", true, "root-function evaluations");
  add("events", "", true, "switching events");
  add("integration_wall_time_s", "s", false, "wall-clock time of the integration");
  return f;
}

bool covers_window(const RunResult& run, const Window& w) {
  return !run.t.empty() && run.t.front() <= w.t_a && run.t.back() >= w.t_b - 1e-9 * std::max(1.0, w.t_b);
}

}  // namespace

const std::vector<SummaryField>& run_summary_fields() {
  static const std::vector<SummaryField> fields = make_fields();
  return fields;
}

std::vector<double> summarize_run(const Scenario& scenario, const RunResult& run) {
  std::vector<double> v;
  v.reserve(run_summary_fields().size());
  v.push_back(static_cast<double>(static_cast<int>(run.status.code)));
  v.push_back(run.status.t_reached);

  const Window w = default_window(scenario);
  const bool covered = covers_window(run, w);
  if (covered) {
    const TrackingMetrics tr = tracking_metrics(run, w);
    v.insert(v.end(), {tr.position.rms, tr.position.max, tr.x.rms, tr.y.rms, tr.z.rms});
  } else {
    v.insert(v.end(), 5, kNaN);
  }
  double peak_error = run.t.empty() ? kNaN : 0.0, peak_tilt = run.t.empty() ? kNaN : 0.0;
  for (std::size_t i = 0; i < run.t.size(); ++i) {
    const std::span<const double> x(run.state.data.data() + i * run.state.cols(), run.state.cols());
    // |p_d - p| from the recorded reference (x_d, y_d, z_d: columns 3..5).
    const double ex = run.reference(i, 3) - x[plant_index::kX], ey = run.reference(i, 4) - x[plant_index::kY],
                 ez = run.reference(i, 5) - x[plant_index::kZ];
    peak_error = std::max(peak_error, std::sqrt(ex * ex + ey * ey + ez * ez));
    peak_tilt = std::max(peak_tilt, tilt_deg(x));
  }
  v.push_back(peak_error);
  v.push_back(peak_tilt);
  if (covered) {
    const ChatteringMetrics ch = chattering_metrics(run, w);
    const auto& tv = ch.output_grid.control_total_variation_per_s;
    const auto& zc = ch.output_grid.surface_zero_crossings_per_s;
    const auto& hf = ch.control_high_frequency_share;
    v.insert(v.end(), tv.begin(), tv.end());
    v.insert(v.end(), zc.begin(), zc.end());
    v.insert(v.end(), hf.begin(), hf.end());
  } else {
    v.insert(v.end(), 14, kNaN);
  }
  if (covered && scenario.controller.switching_mode == SwitchingMode::kEvent) {
    const auto sl = sliding_time_fractions(run, w);
    v.insert(v.end(), sl.begin(), sl.end());
  } else {
    v.insert(v.end(), 6, kNaN);
  }
  const IntegratorStats& st = run.stats;
  for (long n : {st.steps, st.rejected_steps, st.rhs_evals, st.jacobian_evals, st.nonlinear_iterations,
                 st.nonlinear_convergence_failures, st.root_evals, st.events})
    v.push_back(static_cast<double>(n));
  v.push_back(st.wall_time_s);
  return v;
}

}  // namespace quadsim
