#pragma once
// The metrics of a run as a registry (docs/extending.md §6): each metric defined once,
// with its name, unit, meaning, number of values and the function that computes it on
// the run's metrics window. The run attributes (`metrics.<name>`, and Python's
// Run.metrics, which reads them) take their names and values from it; a metric added with
// metric_registry().add() appears there.

#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "analysis/metrics.hpp"
#include "engine/scenario.hpp"
#include "engine/simulation.hpp"

namespace quadsim {

// What a metric is computed from: the scenario, its recorded run, the window of
// docs/model.md §10 and the summary metrics already computed on it.
struct MetricContext {
  const Scenario& scenario;
  const RunResult& run;
  Window window;
  const SummaryMetrics& summary;
};

// The metric's values (size() of them), or none and the reason (a run that did not reach
// the window, too few samples): written as NaN with `metrics.<name>.reason`.
struct MetricValue {
  std::vector<double> values;
  std::string reason;
  static MetricValue absent(std::string why) { return {{}, std::move(why)}; }
};

struct MetricInfo {
  std::string name;  // "rms_position_error": the attribute is metrics.<name>
  std::string unit;  // "m"; a vector metric with columns of different units lists them, comma-separated
  std::string doc;
  std::size_t size = 1;  // the number of values
  // Whether the run has the metric at all (sliding fractions: event mode only).
  std::function<bool(const Scenario&)> applies;
  std::function<MetricValue(const MetricContext&)> compute;
};

class MetricRegistry {
 public:
  // Throws std::invalid_argument for a name taken, not a lower-case identifier, a size
  // of 0 or no compute function.
  void add(MetricInfo info);
  std::vector<const MetricInfo*> entries() const;
  const MetricInfo* find(const std::string& name) const;

 private:
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<const MetricInfo>> metrics_;
};

// The built-in metrics (analysis/metric_registry.cpp), then those added.
MetricRegistry& metric_registry();

// Every registered metric that applies to the scenario, computed on its window, in order.
struct ComputedMetric {
  const MetricInfo* info;
  MetricValue value;
};
std::vector<ComputedMetric> compute_metrics(const Scenario& scenario, const RunResult& run);

}  // namespace quadsim
