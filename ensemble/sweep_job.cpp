#include "ensemble/sweep_job.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <limits>

#include "analysis/run_summary.hpp"
#include "engine/sweep/random.hpp"
#include "io/provenance.hpp"

namespace quadsim::ensemble {

namespace {

using Type = SummaryColumn::Type;

bool is_string_axis(const GridAxis& axis) {
  return axis.variant || axis.levels.front().front().path.is_enum();
}

}  // namespace

SweepJob make_sweep_job(config::SweepConfig config) {
  SweepJob job;
  job.config = std::move(config);
  const SweepSpec& spec = job.config.spec;
  SummarySchema& s = job.schema;
  s.push_back({"index", Type::kInteger, "", "run index: cell * samples + sample"});
  s.push_back({"cell", Type::kInteger, "", "grid cell (mixed radix over the grid axes, the last fastest)"});
  s.push_back({"sample", Type::kInteger, "", "random sample: the draws of every cell's sample s are the same"});
  for (const GridAxis& axis : spec.grid) {
    if (axis.variant) {
      s.push_back({"variant", Type::kString, "", "the variant's name (sweep.variants)"});
    } else if (is_string_axis(axis)) {
      s.push_back({axis.name, Type::kString, "", "grid axis: the value"});
    } else if (axis.levels.front().front().path.is_numeric_scalar()) {
      s.push_back({axis.name, axis.levels.front().front().path.is_integer() ? Type::kInteger : Type::kFloat, "",
                   "grid axis: the value"});
    } else {
      s.push_back({axis.name, Type::kInteger, "", "grid axis of arrays: the level (0-based) in sweep.axes"});
    }
  }
  for (const RandomAxis& axis : spec.random)
    s.push_back({axis.path.name(), Type::kFloat, "", "random axis: the value drawn"});
  for (const SummaryField& f : run_summary_fields()) {
    s.push_back({f.name, f.integer ? Type::kInteger : Type::kFloat, f.unit, f.doc});
    if (f.name == "status_code") s.push_back({"status", Type::kString, "", "\"ok\" or the failure message"});
  }
  s.push_back({"wall_time_s", Type::kFloat, "s", "wall-clock time of the whole run: set-up, integration, summary"});

  job.axes_text = describe_axes(spec);
  std::string names;
  for (const auto& c : s) names += c.name + ",";
  job.fingerprint =
      fmt::format("{:016x}", name_hash(job.config.base.effective_text + "\n" + job.axes_text + "\n" + names));
  return job;
}

SummaryRow compute_row(const SweepJob& job, long index) {
  const auto start = std::chrono::steady_clock::now();
  const SweepSpec& spec = job.config.spec;
  SweepRun run = expand(spec, index);
  std::vector<double> fields;
  std::string status;
  try {
    const RunResult result = simulate(run.scenario);
    fields = summarize_run(run.scenario, result);
    status = result.status.text();
  } catch (const std::exception& e) {
    fields.assign(run_summary_fields().size(), std::numeric_limits<double>::quiet_NaN());
    fields[0] = static_cast<double>(static_cast<int>(RunStatus::Code::kSolverFailure));
    status = std::string("SOLVER_FAILURE: exception: ") + e.what();
  }

  SummaryRow row;
  row.numbers = {static_cast<double>(index), static_cast<double>(run.cell), static_cast<double>(run.sample)};
  for (std::size_t a = 0; a < spec.grid.size(); ++a) {
    const GridAxis& axis = spec.grid[a];
    const auto level = static_cast<std::size_t>(run.levels[a]);
    if (is_string_axis(axis)) {
      std::string label = axis.labels[level];
      if (!axis.variant && label.size() >= 2 && label.front() == '"') label = label.substr(1, label.size() - 2);
      row.text.push_back(label);
    } else if (axis.levels.front().front().path.is_numeric_scalar()) {
      row.numbers.push_back(axis.levels[level].front().value.number);
    } else {
      row.numbers.push_back(static_cast<double>(level));
    }
  }
  row.numbers.insert(row.numbers.end(), run.draws.begin(), run.draws.end());
  row.numbers.insert(row.numbers.end(), fields.begin(), fields.end());
  row.text.push_back(status);
  row.numbers.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return row;
}

RunResult simulate_run(const SweepJob& job, long index, Scenario* scenario) {
  SweepRun run = expand(job.config.spec, index);
  if (scenario) *scenario = run.scenario;
  return simulate(run.scenario);
}

std::size_t number_slot(const SweepJob& job, const std::string& column) {
  std::size_t slot = 0;
  for (const auto& c : job.schema) {
    if (c.name == column) return slot;
    if (c.type != SummaryColumn::Type::kString) ++slot;
  }
  throw std::invalid_argument("no numeric column " + column);
}

Attributes sweep_file_attributes(const SweepJob& job, bool complete) {
  const SweepSpec& spec = job.config.spec;
  Attributes a = standard_file_attributes(job.config.base.effective_text);
  a.emplace_back("configuration_source", job.config.spec_text);
  a.emplace_back("program", std::string("sweep"));
  a.emplace_back("sweep.spec", job.config.spec_text);
  a.emplace_back("sweep.axes", job.axes_text);
  a.emplace_back("sweep.fingerprint", job.fingerprint);
  a.emplace_back("sweep.runs", spec.runs());
  a.emplace_back("sweep.cells", spec.cells());
  a.emplace_back("sweep.samples", spec.samples);
  a.emplace_back("sweep.seed", static_cast<long>(spec.seed));
  a.emplace_back("sweep.state", std::string(complete ? "complete" : "running"));
  return a;
}

std::string run_group_name(const SweepJob& job, long index) {
  const int width = static_cast<int>(fmt::format("{}", std::max(0L, job.config.spec.runs() - 1)).size());
  return fmt::format("run_{:0{}}", index, width);
}

}  // namespace quadsim::ensemble
