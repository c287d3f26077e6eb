#pragma once
// The metrics of a run as a registry (docs/extending.md §6): each metric defined once,
// with its columns (a name and a unit each: one for a scalar, "tv_U1" .. "tv_U4" for the
// total variation of the four controls), its meaning, the span it is taken on (the
// metrics window or the whole run) and the function that computes it. Every output
// takes names, units and values from here, by name: the run attributes
// (`metrics.<column>`), Python's Run.metrics and DataFrames, the sweep's summary columns
// and its CSV (analysis/run_summary.hpp). A metric added with metric_registry().add()
// appears in all of them.

#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "quadsim/analysis/metrics.hpp"
#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/simulation.hpp"

namespace quadsim {

// What a metric is computed from: the scenario, its recorded run, the window of
// docs/model.md §10 and the summary metrics already computed on it.
struct MetricContext {
  const Scenario& scenario;
  const RunResult& run;
  Window window;
  const SummaryMetrics& summary;
};

// The metric's values (one per column), or none and the reason (a run that did not reach
// the window, too few samples): written as NaN with `metrics.<column>.reason`.
struct MetricValue {
  std::vector<double> values;
  std::string reason;
  static MetricValue absent(std::string why) { return {{}, std::move(why)}; }
};

struct MetricColumn {
  std::string name;  // "tv_U1": the attribute metrics.tv_U1, the summary column tv_U1
  std::string unit;  // "N/s"; empty: none
};

// Where a metric looks: the metrics window of docs/model.md §10, or every output sample of
// the run (RunResult::peaks, kept also where a sink took the samples away).
enum class MetricSpan { kWindow, kWholeRun };

struct MetricInfo {
  std::string name;  // "tv_U": the metric; its columns carry the names of the outputs
  std::vector<MetricColumn> columns;
  std::string doc;
  MetricSpan span = MetricSpan::kWindow;
  // Whether the run has the metric at all (sliding fractions: event mode only); where it
  // has not, the attributes leave it out and a summary row holds NaN.
  std::function<bool(const Scenario&)> applies;
  std::function<MetricValue(const MetricContext&)> compute;
};

class MetricRegistry {
 public:
  // Throws std::invalid_argument for a name or a column name taken (columns of every
  // metric and the run facts of analysis/run_summary.hpp share one name space), not a
  // lower-case identifier, no columns or no compute function.
  void add(MetricInfo info);
  std::vector<const MetricInfo*> entries() const;
  const MetricInfo* find(const std::string& name) const;
  // Every column of every metric, in registry order.
  std::vector<MetricColumn> columns() const;

 private:
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<const MetricInfo>> metrics_;
};

// The built-in metrics (analysis/metric_registry.cpp), then those added.
MetricRegistry& metric_registry();

// The names a metric's column may not take: the run facts of a summary row
// (analysis/run_summary.hpp: status_code, steps, ...) and the sweep's own columns (index,
// cell, sample, variant, status, wall_time_s).
const std::vector<std::string>& reserved_column_names();

// Every registered metric that applies to the scenario, computed, in order.
struct ComputedMetric {
  const MetricInfo* info;
  MetricValue value;
};
std::vector<ComputedMetric> compute_metrics(const Scenario& scenario, const RunResult& run);

}  // namespace quadsim
