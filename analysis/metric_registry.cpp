#include "quadsim/analysis/metric_registry.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace quadsim {
namespace {

constexpr std::array<const char*, 4> kControls = {"U1", "U2", "U3", "U4"};
constexpr std::array<const char*, 6> kSurfaces = {"phi", "theta", "psi", "x", "y", "z"};

template <std::size_t N>
std::vector<MetricColumn> columns(const std::string& prefix, const std::array<const char*, N>& names,
                                  const std::array<const char*, N>& units) {
  std::vector<MetricColumn> out;
  for (std::size_t i = 0; i < N; ++i) out.push_back({prefix + names[i], units[i]});
  return out;
}

template <std::size_t N>
MetricValue from(const std::optional<std::array<double, N>>& a, const std::string& reason) {
  if (!a) return MetricValue::absent(reason);
  return {std::vector<double>(a->begin(), a->end()), {}};
}

MetricValue tracking(const MetricContext& c, double (*get)(const TrackingMetrics&)) {
  const auto& tr = c.summary.tracking;
  return tr ? MetricValue{{get(*tr)}, {}} : MetricValue::absent(c.summary.tracking_reason);
}

MetricValue peak(double value) {
  if (std::isnan(value)) return MetricValue::absent("the run recorded no output sample");
  if (!std::isfinite(value)) return MetricValue::absent("the errors overflow a double (their squares exceed 1.8e308)");
  return MetricValue{{value}, {}};
}

// The summary metrics of docs/model.md §10 and docs/results_format.md §4, in the order
// of the run attributes and the summary columns.
void add_builtin(MetricRegistry& r) {
  const auto window = MetricSpan::kWindow;
  r.add({"rms_position_error", {{"rms_position_error", "m"}}, "RMS of the 3-D position error on the metrics window",
         window, {}, [](const MetricContext& c) { return tracking(c, [](const TrackingMetrics& t) { return t.position.rms; }); }});
  r.add({"max_position_error", {{"max_position_error", "m"}}, "max of the 3-D position error on the metrics window",
         window, {}, [](const MetricContext& c) { return tracking(c, [](const TrackingMetrics& t) { return t.position.max; }); }});
  r.add({"rms_error",
         {{"rms_error_x", "m"}, {"rms_error_y", "m"}, {"rms_error_z", "m"}},
         "RMS of e_x, e_y, e_z on the metrics window",
         window,
         {},
         [](const MetricContext& c) {
           const auto& tr = c.summary.tracking;
           return tr ? MetricValue{{tr->x.rms, tr->y.rms, tr->z.rms}, {}} : MetricValue::absent(c.summary.tracking_reason);
         }});
  r.add({"peak_position_error", {{"peak_position_error", "m"}},
         "max of the 3-D position error over every output sample of the run", MetricSpan::kWholeRun, {},
         [](const MetricContext& c) { return peak(c.run.peaks.position_error); }});
  r.add({"peak_tilt_deg", {{"peak_tilt_deg", "deg"}}, "max tilt from the vertical over every output sample of the run",
         MetricSpan::kWholeRun, {}, [](const MetricContext& c) { return peak(c.run.peaks.tilt_deg); }});
  r.add({"tv_U", columns("tv_", kControls, {"N/s", "N/s", "N/s", "N m/s"}),
         "total variation per second of U1 .. U4 on the output grid, metrics window", window, {},
         [](const MetricContext& c) {
           const auto& ch = c.summary.chattering;
           return ch ? from(std::optional(ch->control_total_variation_per_s), {})
                     : MetricValue::absent(c.summary.chattering_reason);
         }});
  r.add({"zero_crossings_S", columns("zero_crossings_S_", kSurfaces, {"1/s", "1/s", "1/s", "1/s", "1/s", "1/s"}),
         "sign changes per second of S_phi .. S_z on the output grid, metrics window", window, {},
         [](const MetricContext& c) {
           const auto& ch = c.summary.chattering;
           return ch ? from(std::optional(ch->surface_zero_crossings_per_s), {})
                     : MetricValue::absent(c.summary.chattering_reason);
         }});
  r.add({"hf_share_U", columns("hf_share_", kControls, {"", "", "", ""}),
         "share of the spectral energy of U1 .. U4 above 5 Hz, metrics window", window, {},
         [](const MetricContext& c) { return from(c.summary.high_frequency_share, c.summary.high_frequency_reason); }});
  r.add({"sliding_fraction", columns("sliding_fraction_", kSurfaces, {"", "", "", "", "", ""}),
         "event mode: share of the metrics window each channel slides", window,
         [](const Scenario& s) { return s.controller.switching_mode == SwitchingMode::kEvent; },
         [](const MetricContext& c) { return from(c.summary.sliding_time_fraction, c.summary.sliding_reason); }});
}

bool is_identifier(const std::string& s) {
  return !s.empty() && s.front() >= 'a' && s.front() <= 'z' &&
         s.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_ABCDEFGHIJKLMNOPQRSTUVWXYZ") == std::string::npos;
}

}  // namespace

const std::vector<std::string>& reserved_column_names() {
  static const std::vector<std::string> names = {
      "index",   "cell",           "sample",          "variant",        "status",
      "status_code", "t_reached",  "steps",           "rejected_steps", "rhs_evals",
      "jacobian_evals", "nonlinear_iterations", "nonlinear_convergence_failures", "root_evals", "events",
      "integration_wall_time_s", "wall_time_s"};
  return names;
}

void MetricRegistry::add(MetricInfo info) {
  if (!is_identifier(info.name)) throw std::invalid_argument("metric name '" + info.name + "': expected an identifier");
  if (info.columns.empty() || !info.compute)
    throw std::invalid_argument("metric " + info.name + ": expected at least one column and a compute function");
  const auto& reserved = reserved_column_names();
  const std::lock_guard<std::mutex> lock(mutex_);
  for (const MetricColumn& c : info.columns) {
    if (!is_identifier(c.name))
      throw std::invalid_argument("metric " + info.name + ": column '" + c.name + "': expected an identifier");
    if (std::find(reserved.begin(), reserved.end(), c.name) != reserved.end())
      throw std::invalid_argument("metric " + info.name + ": column " + c.name + " is a run fact's or the sweep's name");
    for (const auto& m : metrics_)
      for (const MetricColumn& other : m->columns)
        if (other.name == c.name)
          throw std::invalid_argument("metric " + info.name + ": column " + c.name + " is metric " + m->name + "'s");
  }
  for (const auto& m : metrics_)
    if (m->name == info.name) throw std::invalid_argument("metric " + info.name + " is registered already");
  metrics_.push_back(std::make_unique<const MetricInfo>(std::move(info)));
}

std::vector<const MetricInfo*> MetricRegistry::entries() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<const MetricInfo*> out;
  for (const auto& m : metrics_) out.push_back(m.get());
  return out;
}

const MetricInfo* MetricRegistry::find(const std::string& name) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& m : metrics_)
    if (m->name == name) return m.get();
  return nullptr;
}

std::vector<MetricColumn> MetricRegistry::columns() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<MetricColumn> out;
  for (const auto& m : metrics_) out.insert(out.end(), m->columns.begin(), m->columns.end());
  return out;
}

MetricRegistry& metric_registry() {
  static MetricRegistry& registry = *[] {
    auto* r = new MetricRegistry;  // never destroyed: runs may outlive static destruction
    add_builtin(*r);
    return r;
  }();
  return registry;
}

std::vector<ComputedMetric> compute_metrics(const Scenario& scenario, const RunResult& run) {
  const SummaryMetrics summary = summary_metrics(run, scenario);
  const MetricContext context{scenario, run, summary.window, summary};
  std::vector<ComputedMetric> out;
  for (const MetricInfo* m : metric_registry().entries()) {
    if (m->applies && !m->applies(scenario)) continue;
    MetricValue v = m->compute(context);
    if (!v.values.empty() && v.values.size() != m->columns.size())
      throw std::logic_error("metric " + m->name + " computed " + std::to_string(v.values.size()) + " values for " +
                             std::to_string(m->columns.size()) + " columns");
    out.push_back({m, std::move(v)});
  }
  return out;
}

}  // namespace quadsim
