#include "quadsim/analysis/run_summary.hpp"

#include <limits>

#include "quadsim/analysis/metric_registry.hpp"

namespace quadsim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The run's facts after the metrics: name, unit, doc and the value.
struct Fact {
  const char* name;
  const char* unit;
  bool integer;
  const char* doc;
  double (*value)(const RunResult&);
};

constexpr Fact kHeadFacts[] = {
    {"status_code", "", true, "0 ok, else the failure code (docs/results_format.md §4)",
     [](const RunResult& r) { return static_cast<double>(static_cast<int>(r.status.code)); }},
    {"t_reached", "s", false, "simulated time reached", [](const RunResult& r) { return r.status.t_reached; }},
};

constexpr Fact kTailFacts[] = {
    {"steps", "", true, "accepted steps", [](const RunResult& r) { return static_cast<double>(r.stats.steps); }},
    {"rejected_steps", "", true, "error-test failures",
     [](const RunResult& r) { return static_cast<double>(r.stats.rejected_steps); }},
    {"rhs_evals", "", true, "right-hand-side evaluations",
     [](const RunResult& r) { return static_cast<double>(r.stats.rhs_evals); }},
    {"jacobian_evals", "", true, "Jacobian evaluations",
     [](const RunResult& r) { return static_cast<double>(r.stats.jacobian_evals); }},
    {"nonlinear_iterations", "", true, "nonlinear solver iterations",
     [](const RunResult& r) { return static_cast<double>(r.stats.nonlinear_iterations); }},
    {"nonlinear_convergence_failures", "", true, "nonlinear solver convergence failures",
     [](const RunResult& r) { return static_cast<double>(r.stats.nonlinear_convergence_failures); }},
    {"root_evals", "", true, "root-function evaluations",
     [](const RunResult& r) { return static_cast<double>(r.stats.root_evals); }},
    {"events", "", true, "switching events", [](const RunResult& r) { return static_cast<double>(r.stats.events); }},
    {"integration_wall_time_s", "s", false, "wall-clock time of the integration",
     [](const RunResult& r) { return r.stats.wall_time_s; }},
};

SummaryField field_of(const Fact& f) { return {f.name, f.unit, f.integer, f.doc}; }

}  // namespace

std::vector<SummaryField> run_summary_fields() {
  std::vector<SummaryField> out;
  for (const Fact& f : kHeadFacts) out.push_back(field_of(f));
  for (const MetricInfo* m : metric_registry().entries())
    for (const MetricColumn& c : m->columns) out.push_back({c.name, c.unit, false, m->doc});
  for (const Fact& f : kTailFacts) out.push_back(field_of(f));
  return out;
}

NamedValues summarize_run(const Scenario& scenario, const RunResult& run) {
  NamedValues v;
  for (const Fact& f : kHeadFacts) v.emplace_back(f.name, f.value(run));
  const std::vector<ComputedMetric> computed = compute_metrics(scenario, run);
  std::size_t next = 0;
  for (const MetricInfo* m : metric_registry().entries()) {
    const MetricValue* value = next < computed.size() && computed[next].info == m ? &computed[next++].value : nullptr;
    for (std::size_t c = 0; c < m->columns.size(); ++c)
      v.emplace_back(m->columns[c].name, value != nullptr && !value->values.empty() ? value->values[c] : kNaN);
  }
  for (const Fact& f : kTailFacts) v.emplace_back(f.name, f.value(run));
  return v;
}

NamedValues summarize_exception() {
  NamedValues v;
  for (const SummaryField& f : run_summary_fields()) v.emplace_back(f.name, kNaN);
  v.front().second = static_cast<double>(static_cast<int>(RunStatus::Code::kSolverFailure));
  return v;
}

}  // namespace quadsim
