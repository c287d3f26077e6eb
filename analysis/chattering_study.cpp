#include "quadsim/analysis/chattering_study.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "quadsim/integrators/registry.hpp"

namespace quadsim::chattering {

namespace {

Treatment boundary_layer(Switching sw, double epsilon, const char* label) {
  return {fmt::format("{}_{}", sw == Switching::kSat ? "sat" : "tanh", label), sw, SwitchingMode::kSmooth, epsilon, 0.0};
}

Treatment sampled(double rate, const char* label) {
  return {fmt::format("sampled_{}", label), Switching::kSign, SwitchingMode::kSmooth, kNaN, rate};
}

Treatment sampled_implicit(double rate, const char* label) {
  return {fmt::format("sampled_implicit_{}", label), Switching::kSign, SwitchingMode::kSmooth, kNaN, rate,
          Discretization::kImplicit};
}

template <class T>
std::string names_of(const std::vector<T>& items) {
  std::string out;
  for (const auto& i : items) out += (out.empty() ? "" : ", ") + i.name;
  return out;
}

}  // namespace

std::vector<ReachingLaw> default_laws() {
  return {ReachingLaw::kNominal, ReachingLaw::kAdaptiveIntegral, ReachingLaw::kSuperTwisting};
}

std::vector<Treatment> default_treatments() {
  return {{"sign", Switching::kSign, SwitchingMode::kSmooth, kNaN, 0.0},
          {"sign_event", Switching::kSign, SwitchingMode::kEvent, kNaN, 0.0},
          boundary_layer(Switching::kSat, 1e-1, "1e-1"),
          boundary_layer(Switching::kSat, 1e-2, "1e-2"),
          boundary_layer(Switching::kSat, 1e-3, "1e-3"),
          boundary_layer(Switching::kTanh, 1e-1, "1e-1"),
          boundary_layer(Switching::kTanh, 1e-2, "1e-2"),
          boundary_layer(Switching::kTanh, 1e-3, "1e-3"),
          sampled(100.0, "100Hz"),
          sampled(1000.0, "1kHz"),
          sampled(10000.0, "10kHz"),
          sampled_implicit(100.0, "100Hz"),
          sampled_implicit(1000.0, "1kHz"),
          sampled_implicit(10000.0, "10kHz")};
}

std::vector<IntegratorSetting> default_integrators() {
  return {{"cvode_bdf", "cvode_bdf", 1e-6, 1e-8, kNaN},
          {"cvode_adams", "cvode_adams", 1e-6, 1e-8, kNaN},
          {"rk45", "rk45", 1e-6, 1e-8, kNaN},
          {"rk4_h1e-3", "rk4", kNaN, kNaN, 1e-3},
          {"rk4_h1e-4", "rk4", kNaN, kNaN, 1e-4}};
}

std::vector<ReachingLaw> quick_laws() { return {ReachingLaw::kNominal, ReachingLaw::kSuperTwisting}; }

std::vector<Treatment> quick_treatments() {
  std::vector<Treatment> out;
  for (const Treatment& t : default_treatments())
    if (t.name == "sign" || t.name == "sign_event" || t.name == "tanh_1e-2" || t.name == "sampled_1kHz" ||
        t.name == "sampled_implicit_1kHz")
      out.push_back(t);
  return out;
}

std::vector<IntegratorSetting> quick_integrators() {
  std::vector<IntegratorSetting> out;
  for (const IntegratorSetting& s : default_integrators())
    if (s.name == "rk45" || s.name == "rk4_h1e-3") out.push_back(s);
  return out;
}

ReachingLaw law_by_name(const std::string& name) {
  if (const std::optional<ReachingLaw> law = reaching_law_registry().find(name)) return *law;
  std::string valid;
  for (const auto& n : reaching_law_registry().names()) valid += (valid.empty() ? "" : ", ") + n;
  throw ConfigError(fmt::format("--laws '{}': unknown reaching law (valid values: {})", name, valid));
}

Treatment treatment_by_name(const std::string& name) {
  const auto all = default_treatments();
  for (const Treatment& t : all)
    if (t.name == name) return t;
  throw ConfigError(fmt::format("--treatments '{}': unknown treatment (valid values: {})", name, names_of(all)));
}

IntegratorSetting integrator_by_name(const std::string& name) {
  const auto all = default_integrators();
  for (const IntegratorSetting& s : all)
    if (s.name == name) return s;
  throw ConfigError(fmt::format("--integrators '{}': unknown integrator setting (valid values: {})", name, names_of(all)));
}

Scenario cell_scenario(const Scenario& base, ReachingLaw law, const Treatment& t, const IntegratorSetting& s) {
  Scenario sc = base;
  sc.controller.reaching_law = law;
  sc.controller.switching = t.switching;
  sc.controller.switching_mode = t.mode;
  if (std::isfinite(t.epsilon)) sc.controller.epsilon = t.epsilon;
  sc.controller.sample_rate = t.sample_rate;
  sc.controller.discretization = t.discretization;
  if (t.sample_rate == 0.0 || t.discretization == Discretization::kImplicit) sc.controller.delay_samples = 0;
  sc.integrator = s.integrator;
  if (integrator_info(s.integrator).adaptive) {
    sc.integrator_options.rtol = s.rtol;
    sc.integrator_options.atol = s.atol;
  } else {
    sc.integrator_options.h = s.h;
  }
  return sc;
}

ReferenceRun reference_for(const Scenario& base, ReachingLaw law, const Treatment& t) {
  Treatment ref = t;
  // The ideal sign inside the RHS is an approximation of the discontinuous system, whose
  // exact (Filippov) solution event mode computes.
  if (t.switching == Switching::kSign && t.mode == SwitchingMode::kSmooth && t.sample_rate == 0.0) {
    ref.name = "sign_event";
    ref.mode = SwitchingMode::kEvent;
  }
  IntegratorSetting tight{"", t.sample_rate > 0.0 ? "rk45" : "cvode_bdf", kReferenceRtol, kReferenceAtol, kNaN};
  // Super-twisting in event mode: its second-order sets are entered where the twisting falls
  // below what the integrator resolves (docs/event_mode.md §10). At rtol 1e-12 cvode_bdf
  // exhausts its step budget at t = 1.7 s, and at rtol 1e-10 rk45 departs from the sampled
  // schemes' tau -> 0 limit by 8e-3 m after t = 7.7 s; rk45 at rtol 1e-8 stays within
  // 6.6e-4 m of it (the sampled implicit scheme at 1e5 Hz).
  if (law == ReachingLaw::kSuperTwisting && ref.mode == SwitchingMode::kEvent) tight = {"", "rk45", 1e-8, 1e-12, kNaN};
  Scenario sc = cell_scenario(base, law, ref, tight);
  // Between samples the plant is so smooth that rk45 takes one step per period at any
  // tolerance: four steps at least make the reference's step sequence its own.
  if (t.sample_rate > 0.0) sc.integrator_options.h_max = 0.25 / t.sample_rate;
  return {fmt::format("{}/{}/{}", reaching_law_name(law), ref.name, tight.integrator), ref.name, sc};
}

double max_abs_in_window(const std::vector<double>& t, const Table& table, std::size_t column, Window w) {
  const double tol = 1e-9 * std::max({1.0, std::abs(w.t_a), std::abs(w.t_b)});
  double m = kNaN;
  for (std::size_t i = 0; i < t.size() && i < table.rows(); ++i) {
    if (t[i] < w.t_a - tol || t[i] > w.t_b + tol) continue;
    const double v = std::abs(table(i, column));
    m = std::isnan(m) ? v : std::max(m, v);
  }
  return m;
}

namespace {

bool reaches(const RunResult& run, Window w) {
  return !run.t.empty() && run.t.front() <= w.t_a && run.t.back() >= w.t_b - 1e-9 * std::max(1.0, w.t_b);
}

}  // namespace

CellSummary summarize_cell(const std::string& law, const std::string& treatment, const std::string& integrator,
                           const std::string& reference_name, const Scenario& scenario, const RunResult& run,
                           const RunResult* reference) {
  CellSummary c;
  c.law = law;
  c.treatment = treatment;
  c.integrator = integrator;
  c.reference = reference_name;
  c.status = run.status;
  c.stats = run.stats;
  c.samples = run.samples;
  c.window = default_window(scenario);
  const auto nan4 = [] { return std::array<double, 4>{kNaN, kNaN, kNaN, kNaN}; };
  const auto nan6 = [] { return std::array<double, 6>{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN}; };
  c.tv_grid = c.tv_steps = c.hf_share = nan4();
  c.zc_grid = c.zc_steps = c.s_amplitude = c.s_dot_amplitude = nan6();
  if (reaches(run, c.window)) {
    const ChatteringMetrics ch = chattering_metrics(run, c.window);
    c.tv_grid = ch.output_grid.control_total_variation_per_s;
    c.zc_grid = ch.output_grid.surface_zero_crossings_per_s;
    c.hf_share = ch.control_high_frequency_share;
    if (ch.accepted_steps) {
      c.tv_steps = ch.accepted_steps->control_total_variation_per_s;
      c.zc_steps = ch.accepted_steps->surface_zero_crossings_per_s;
    }
    for (std::size_t j = 0; j < 6; ++j) {
      c.s_amplitude[j] = run.step_t.empty() ? max_abs_in_window(run.t, run.surface, j, c.window)
                                            : max_abs_in_window(run.step_t, run.step_surface, j, c.window);
      if (!run.step_t.empty()) c.s_dot_amplitude[j] = max_abs_in_window(run.step_t, run.step_surface_rate, j, c.window);
    }
    const TrackingMetrics tr = tracking_metrics(run, c.window);
    c.rms_position_error = tr.position.rms;
    c.max_position_error = tr.position.max;
  }
  if (reference != nullptr && reference->status.ok() && run.status.ok()) {
    const AccuracyMetrics acc = state_accuracy(run, *reference);
    c.error_angles_positions = c.error_rates = 0.0;
    for (std::size_t i = 0; i < 12; ++i) {
      double& e = i % 2 == 0 ? c.error_angles_positions : c.error_rates;
      e = std::max(e, acc.max_abs_error[i]);
    }
  }
  return c;
}

Zoom zoom(const RunResult& run, Window w) {
  Zoom z;
  z.control.columns = run.step_control.columns;
  z.control.units = run.step_control.units;
  z.surface.columns = run.step_surface.columns;
  z.surface.units = run.step_surface.units;
  for (std::size_t i = 0; i < run.step_t.size(); ++i) {
    if (run.step_t[i] < w.t_a || run.step_t[i] > w.t_b) continue;
    z.t.push_back(run.step_t[i]);
    z.control.push_row(std::span<const double>(run.step_control.data).subspan(i * 4, 4));
    z.surface.push_row(std::span<const double>(run.step_surface.data).subspan(i * 6, 6));
  }
  return z;
}

Scenario event_reference_scenario(const Scenario& base) {
  const Treatment t{"sign_event", Switching::kSign, SwitchingMode::kEvent, kNaN, 0.0};
  return reference_for(base, ReachingLaw::kSuperTwisting, t).scenario;
}

double position_distance(const RunResult& a, const RunResult& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.t.size() && i < b.t.size(); ++i)
    for (const std::size_t c : {6, 8, 10}) d = std::max(d, std::abs(a.state(i, c) - b.state(i, c)));
  return d;
}

std::vector<double> accuracy_periods() { return {1e-2, 3e-3, 1e-3, 3e-4, 1e-4}; }
std::vector<double> quick_accuracy_periods() { return {1e-2, 3e-3, 1e-3}; }

Scenario accuracy_scenario(const Scenario& base, ReachingLaw law, double tau, Discretization d) {
  const Treatment t{"sampled", Switching::kSign, SwitchingMode::kSmooth, kNaN, 1.0 / tau, d};
  return cell_scenario(base, law, t, {"rk45", "rk45", 1e-10, 1e-12, kNaN});
}

AccuracyPoint accuracy_point(double tau, const Scenario& scenario, const RunResult& run) {
  AccuracyPoint p;
  p.tau = tau;
  const Window w = default_window(scenario);
  if (!run.status.ok() || run.step_t.empty()) return p;
  p.s_z = max_abs_in_window(run.step_t, run.step_surface, channel::kZ, w);
  p.s_psi = max_abs_in_window(run.step_t, run.step_surface, channel::kPsi, w);
  p.s_dot_z = max_abs_in_window(run.step_t, run.step_surface_rate, channel::kZ, w);
  p.s_dot_psi = max_abs_in_window(run.step_t, run.step_surface_rate, channel::kPsi, w);
  return p;
}

std::string accuracy_label(ReachingLaw law, Discretization d) {
  return std::string(reaching_law_name(law)) + (d == Discretization::kImplicit ? "_implicit" : "");
}

AccuracyOrders fit_accuracy_orders(ReachingLaw law, const std::vector<AccuracyPoint>& points, Discretization d) {
  AccuracyOrders o;
  o.law = law;
  o.discretization = d;
  o.points = points;
  std::vector<double> tau, sz, spsi, sdz, sdpsi;
  for (const AccuracyPoint& p : points) {
    tau.push_back(p.tau);
    sz.push_back(p.s_z);
    spsi.push_back(p.s_psi);
    sdz.push_back(p.s_dot_z);
    sdpsi.push_back(p.s_dot_psi);
  }
  o.s_z = fit_order(tau, sz);
  o.s_psi = fit_order(tau, spsi);
  o.s_dot_z = fit_order(tau, sdz);
  o.s_dot_psi = fit_order(tau, sdpsi);
  if (law == ReachingLaw::kSuperTwisting) {
    std::vector<double> distance;
    for (const AccuracyPoint& p : points) distance.push_back(p.distance_to_event);
    o.distance_to_event = fit_order(tau, distance);
  }
  // Levant (1993): r-sliding under sampling with period tau keeps S^(i) within O(tau^(r - i)).
  const bool second_order = law == ReachingLaw::kSuperTwisting;
  o.theory_s = second_order ? 2.0 : 1.0;
  o.theory_s_dot = second_order ? 1.0 : 0.0;
  return o;
}

}  // namespace quadsim::chattering
