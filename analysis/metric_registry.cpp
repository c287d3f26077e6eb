#include "analysis/metric_registry.hpp"

#include <stdexcept>

namespace quadsim {
namespace {

template <std::size_t N>
MetricValue from(const std::optional<std::array<double, N>>& a, const std::string& reason) {
  if (!a) return MetricValue::absent(reason);
  return {std::vector<double>(a->begin(), a->end()), {}};
}

// The summary metrics of docs/model.md §10 and docs/results_format.md §4, in the order
// of the run attributes.
void add_builtin(MetricRegistry& r) {
  r.add({"rms_position_error", "m", "RMS of the 3-D position error on the window", 1, {}, [](const MetricContext& c) {
           const auto& tr = c.summary.tracking;
           return tr ? MetricValue{{tr->position.rms}, {}} : MetricValue::absent(c.summary.tracking_reason);
         }});
  r.add({"max_position_error", "m", "largest 3-D position error on the window", 1, {}, [](const MetricContext& c) {
           const auto& tr = c.summary.tracking;
           return tr ? MetricValue{{tr->position.max}, {}} : MetricValue::absent(c.summary.tracking_reason);
         }});
  r.add({"rms_error_xyz", "m", "RMS of e_x, e_y, e_z on the window", 3, {}, [](const MetricContext& c) {
           const auto& tr = c.summary.tracking;
           return tr ? MetricValue{{tr->x.rms, tr->y.rms, tr->z.rms}, {}} : MetricValue::absent(c.summary.tracking_reason);
         }});
  r.add({"control_total_variation_per_s", "N/s,N/s,N/s,N m/s",
         "total variation of U1..U4 per second on the output grid", 4, {}, [](const MetricContext& c) {
           const auto& ch = c.summary.chattering;
           return ch ? from(std::optional(ch->control_total_variation_per_s), {})
                     : MetricValue::absent(c.summary.chattering_reason);
         }});
  r.add({"surface_zero_crossings_per_s", "1/s", "zero crossings of S_phi .. S_z per second on the output grid", 6, {},
         [](const MetricContext& c) {
           const auto& ch = c.summary.chattering;
           return ch ? from(std::optional(ch->surface_zero_crossings_per_s), {})
                     : MetricValue::absent(c.summary.chattering_reason);
         }});
  r.add({"control_energy_share_above_5Hz", "", "share of the spectral energy of U1..U4 above 5 Hz", 4, {},
         [](const MetricContext& c) { return from(c.summary.high_frequency_share, c.summary.high_frequency_reason); }});
  r.add({"sliding_time_fraction", "", "share of the window each channel slides (event mode)", 6,
         [](const Scenario& s) { return s.controller.switching_mode == SwitchingMode::kEvent; },
         [](const MetricContext& c) { return from(c.summary.sliding_time_fraction, c.summary.sliding_reason); }});
}

}  // namespace

void MetricRegistry::add(MetricInfo info) {
  const bool ok = !info.name.empty() && info.name.front() >= 'a' && info.name.front() <= 'z' &&
                  info.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_ABCDEFGHIJKLMNOPQRSTUVWXYZ") ==
                      std::string::npos;
  if (!ok) throw std::invalid_argument("metric name '" + info.name + "': expected an identifier");
  if (info.size == 0 || !info.compute)
    throw std::invalid_argument("metric " + info.name + ": expected a size > 0 and a compute function");
  const std::lock_guard<std::mutex> lock(mutex_);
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
    if (!v.values.empty() && v.values.size() != m->size)
      throw std::logic_error("metric " + m->name + " computed " + std::to_string(v.values.size()) + " values, declared " +
                             std::to_string(m->size));
    out.push_back({m, std::move(v)});
  }
  return out;
}

}  // namespace quadsim
