#pragma once
// One run as the named values of a summary row (docs/results_format.md §7): the run's
// facts (status, time reached, the cost statistics of docs/model.md §8) and every column
// of every registered metric (analysis/metric_registry.hpp), by name. Nothing here is
// matched by position: a metric added to the registry is a column of every summary.

#include <string>
#include <utility>
#include <vector>

#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/simulation.hpp"

namespace quadsim {

struct SummaryField {
  std::string name;
  std::string unit;  // empty: none
  bool integer = false;
  std::string doc;
};

// The fields of a row: status_code, t_reached, the metrics' columns, then the statistics
// (steps .. events, integration_wall_time_s). The metrics are the registry's as it is
// now (a metric added later is a field of the rows made after it).
std::vector<SummaryField> run_summary_fields();

// The values of one run, by field name (integers as exact doubles), in the order of
// run_summary_fields(). A metric that does not apply to the run (sliding fractions
// outside event mode) or cannot be computed (a run that did not reach its window) is NaN.
using NamedValues = std::vector<std::pair<std::string, double>>;
NamedValues summarize_run(const Scenario& scenario, const RunResult& run);

// The same fields for a run that threw before it had a result: SOLVER_FAILURE, NaN
// elsewhere.
NamedValues summarize_exception();

}  // namespace quadsim
