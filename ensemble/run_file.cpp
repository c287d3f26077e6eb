#include "quadsim/ensemble/run_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <optional>

#include "quadsim/analysis/metric_registry.hpp"
#include "quadsim/config/attributes.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/io/provenance.hpp"
#include "quadsim/io/run_schema.hpp"

namespace quadsim::ensemble {

namespace {

// metrics.<column> for each of the metric's columns, or NaN and metrics.<column>.reason.
void add_metric(Attributes& attrs, const MetricInfo& info, const MetricValue& value) {
  for (std::size_t c = 0; c < info.columns.size(); ++c) {
    const std::string key = "metrics." + info.columns[c].name;
    if (!value.values.empty()) {
      attrs.emplace_back(key, value.values[c]);
      continue;
    }
    attrs.emplace_back(key, std::numeric_limits<double>::quiet_NaN());
    attrs.emplace_back(key + ".reason", value.reason);
  }
}

}  // namespace

Attributes run_attributes(const Scenario& scenario, const RunResult& run) {
  // The headline values under plain names first (docs/results_format.md §4), then
  // every key under its section.key name.
  const auto& c = scenario.controller;
  Attributes attrs = {
      {"controller", std::string("backstepping_smc")},
      {"reaching_law", std::string(reaching_law_name(c.reaching_law))},
      {"switching", std::string(kSwitchingNames[static_cast<int>(c.switching)])},
      {"switching_mode", std::string(kSwitchingModeNames[static_cast<int>(c.switching_mode)])},
      {"epsilon", c.epsilon},
      {"integrator", scenario.integrator},
      {"rtol", scenario.integrator_options.rtol},
      {"atol", scenario.integrator_options.atol},
      {"h", scenario.integrator_options.h},
      {"t_final", scenario.t_final},
  };
  const Attributes keys = config::scenario_attributes(scenario);
  attrs.insert(attrs.end(), keys.begin(), keys.end());
  attrs.emplace_back("step_budget", step_budget(scenario));

  // metrics.window, the window the metrics are taken on, is among the configuration's
  // keys; the metrics are the registry's (analysis/metric_registry.hpp).
  for (const ComputedMetric& m : compute_metrics(scenario, run)) add_metric(attrs, *m.info, m.value);

  if (run.fixed_step) {
    attrs.emplace_back("fixed_step.stable_h", run.fixed_step->stable_h);
    attrs.emplace_back("fixed_step.fastest_rate", run.fixed_step->fastest_rate);
  }
  std::string warnings;
  for (const std::string& w : run.warnings) warnings += (warnings.empty() ? "" : "\n") + w;
  attrs.emplace_back("warnings", warnings);
  return attrs;
}

Attributes program_file_attributes(const config::LoadedConfig& config, const std::string& program) {
  Attributes attrs = standard_file_attributes(config.effective_text);
  attrs.emplace_back("configuration_source", config.source_text);
  attrs.emplace_back("program", program);
  return attrs;
}

void keep_metrics_window(const Scenario& scenario, RunOptions& options) {
  const Window window = default_window(scenario);
  const double tolerance = 1e-9 * std::max(1.0, window.t_b);  // the window's own (analysis/metrics.hpp)
  options.keep_from = window.t_a - tolerance;
  options.keep_to = window.t_b + tolerance;
}

void write_run(ResultsFile& file, const std::string& name, const Scenario& scenario, const RunResult& run) {
  quadsim::write_run(file, name, run, run_attributes(scenario, run),
                     scenario.controller.switching_mode == SwitchingMode::kEvent);
}

std::string run_summary(const std::string& name, const Scenario& scenario, const RunResult& run,
                        const RecordExtent* extent) {
  const RecordExtent whole = extent != nullptr ? *extent
                                               : RecordExtent{run.t.size(), run.t.empty() ? 0.0 : run.t.front(),
                                                              run.t.empty() ? 0.0 : run.t.back()};
  const auto& s = scenario;
  std::string out;
  // The boundary-layer width only where the switching function has one (sat, tanh:
  // docs/model.md §4.2); sign, and event mode (sign by root finding), have none.
  const bool boundary_layer = s.controller.switching != Switching::kSign;
  out += fmt::format("{}: {} / {}{} / {} mode, {} actuator, integrator {} (rtol {:g}, atol {:g}{})\n", name,
                     reaching_law_name(s.controller.reaching_law),
                     kSwitchingNames[static_cast<int>(s.controller.switching)],
                     boundary_layer ? fmt::format(" (eps {:g})", s.controller.epsilon) : "",
                     kSwitchingModeNames[static_cast<int>(s.controller.switching_mode)],
                     kActuatorNames[static_cast<int>(s.actuator.kind)], s.integrator, s.integrator_options.rtol,
                     s.integrator_options.atol,
                     integrator_info(s.integrator).adaptive ? "" : fmt::format(", h {:g}", s.integrator_options.h));
  out += fmt::format("  status: {}\n", run.status.text());
  if (s.controller.sample_rate > 0.0)
    out += fmt::format("  controller: sampled at {:g} Hz{}{}, {} samples taken (docs/model.md §15)\n",
                       s.controller.sample_rate,
                       s.controller.discretization == Discretization::kImplicit ? ", implicit sign" : "",
                       s.controller.delay_samples == 1 ? ", one sample late" : "", run.samples);
  out += fmt::format("  samples: {} (t = {:g} .. {:g} s)\n", whole.samples, whole.t_first, whole.t_last);
  const IntegratorStats& st = run.stats;
  out += fmt::format(
      "  cost: {} steps, {} rejected, {} RHS evals, {} Jacobian evals, {} nonlinear iters, {} conv fails, "
      "{} root evals, {} events, {:.3f} s wall\n",
      st.steps, st.rejected_steps, st.rhs_evals, st.jacobian_evals, st.nonlinear_iterations,
      st.nonlinear_convergence_failures, st.root_evals, st.events, st.wall_time_s);
  for (const std::string& warning : run.warnings) out += "  warning: " + warning + "\n";
  const SummaryMetrics m = summary_metrics(run, s);
  const Window w = m.window;
  if (m.tracking) {
    const TrackingMetrics& tr = *m.tracking;
    out += fmt::format(
        "  tracking on [{:g}, {:g}] s:  RMS e_x {:.3e}  e_y {:.3e}  e_z {:.3e}  |e| {:.3e} m;  max |e| {:.3e} m\n", w.t_a,
        w.t_b, tr.x.rms, tr.y.rms, tr.z.rms, tr.position.rms, tr.position.max);
  } else {
    out += fmt::format("  tracking: not computed ({})\n", m.tracking_reason);
  }
  if (m.chattering) {
    const auto& tv = m.chattering->control_total_variation_per_s;
    out += fmt::format(
        "  control total variation per s: U1 {:.3g} N/s  U2 {:.3g} N/s  U3 {:.3g} N/s  U4 {:.3g} N m/s\n", tv[0], tv[1],
        tv[2], tv[3]);
  } else if (m.tracking) {
    out += fmt::format("  chattering: not computed ({})\n", m.chattering_reason);
  }
  if (m.high_frequency_share) {
    const auto& hf = *m.high_frequency_share;
    out += fmt::format("  share of control energy above {:g} Hz: U1 {:.3g}  U2 {:.3g}  U3 {:.3g}  U4 {:.3g}\n",
                       m.cutoff_hz, hf[0], hf[1], hf[2], hf[3]);
  } else if (m.chattering) {
    out += fmt::format("  share of control energy above {:g} Hz: not computed ({})\n", m.cutoff_hz,
                       m.high_frequency_reason);
  }
  if (m.chattering) {
    const auto& zc = m.chattering->surface_zero_crossings_per_s;
    out += fmt::format(
        "  surface zero crossings per s: phi {:.3g} theta {:.3g} psi {:.3g} x {:.3g} y {:.3g} z {:.3g}\n", zc[0], zc[1],
        zc[2], zc[3], zc[4], zc[5]);
  }
  if (m.accepted_steps) {
    const auto& a = *m.accepted_steps;
    out += fmt::format("  on accepted steps ({}): U total variation per s {:.3g} {:.3g} {:.3g} {:.3g}\n", a.samples,
                       a.control_total_variation_per_s[0], a.control_total_variation_per_s[1],
                       a.control_total_variation_per_s[2], a.control_total_variation_per_s[3]);
  }
  if (!run.events.empty() && !run.t.empty()) {
    std::array<int, kEventKindNames.size()> kinds{};
    for (const auto& e : run.events) ++kinds[static_cast<int>(e.kind)];
    out += fmt::format("  events: {} crossings, {} sliding entries, {} sliding exits", kinds[0], kinds[1], kinds[2]);
    if (kinds[3] + kinds[4] > 0)  // super-twisting (docs/event_mode.md §10)
      out += fmt::format(", {} second-order entries, {} second-order exits", kinds[3], kinds[4]);
    out += "\n";
    auto percent = [](const std::array<double, 6>& f) {
      return fmt::format("phi {:.1f}%  theta {:.1f}%  psi {:.1f}%  x {:.1f}%  y {:.1f}%  z {:.1f}%", 100 * f[0],
                         100 * f[1], 100 * f[2], 100 * f[3], 100 * f[4], 100 * f[5]);
    };
    if (whole.t_last > whole.t_first)  // from the events: also when only a window was kept
      out += fmt::format("  time sliding, whole run: {}\n",
                         percent(sliding_time_fractions(run, Window{whole.t_first, whole.t_last})));
    if (m.sliding_time_fraction)
      out += fmt::format("  time sliding on [{:g}, {:g}] s: {}\n", w.t_a, w.t_b, percent(*m.sliding_time_fraction));
  }
  return out;
}

}  // namespace quadsim::ensemble
