#include "quadsim/ensemble/sweep_job.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>

#include "quadsim/analysis/run_summary.hpp"
#include "quadsim/ensemble/run_file.hpp"
#include "quadsim/engine/sweep/random.hpp"
#include "quadsim/io/provenance.hpp"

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
  job.layout = SummaryLayout(s);

  job.axes_text = describe_axes(spec);
  std::string names;
  for (const auto& c : s) names += c.name + ",";
  job.fingerprint =
      fmt::format("{:016x}", name_hash(job.config.base.effective_text + "\n" + job.axes_text + "\n" + names));
  return job;
}

ComputedRow compute_row(const SweepJob& job, long index) {
  const auto start = std::chrono::steady_clock::now();
  const SweepSpec& spec = job.config.spec;
  SweepRun run = expand(spec, index);
  ComputedRow out;
  out.index = index;
  SummaryLayout::Row row = job.layout.row();
  try {
    // A run that cannot be kept needs the metrics window's samples only (the peaks are
    // taken on all); whether a failed one is kept is known after it.
    const TrajectorySelection& save = spec.save;
    const bool may_keep = save.mode == TrajectorySelection::Mode::kAll ||
                          save.mode == TrajectorySelection::Mode::kFailed ||
                          (save.mode == TrajectorySelection::Mode::kList && save.selects(index, false));
    RunOptions options;
    if (!may_keep) {
      keep_metrics_window(run.scenario, options);
      options.window_only = true;
    }
    RunResult result = simulate(run.scenario, options);
    for (auto& [name, value] : summarize_run(run.scenario, result)) row.set(name, value);
    row.set("status", result.status.text());
    if (may_keep && save.selects(index, !result.status.ok()))
      out.kept = std::make_shared<const KeptRun>(KeptRun{run.scenario, std::move(result)});
  } catch (const std::exception& e) {
    for (auto& [name, value] : summarize_exception()) row.set(name, value);
    row.set("status", std::string("SOLVER_FAILURE: exception: ") + e.what());
  }
  row.set("index", static_cast<double>(index));
  row.set("cell", static_cast<double>(run.cell));
  row.set("sample", static_cast<double>(run.sample));
  for (std::size_t a = 0; a < spec.grid.size(); ++a) {
    const GridAxis& axis = spec.grid[a];
    const auto level = static_cast<std::size_t>(run.levels[a]);
    const std::string& column = axis.variant ? std::string("variant") : axis.name;
    if (is_string_axis(axis)) {
      std::string label = axis.labels[level];
      if (!axis.variant && label.size() >= 2 && label.front() == '"') label = label.substr(1, label.size() - 2);
      row.set(column, std::move(label));
    } else if (axis.levels.front().front().path.is_numeric_scalar()) {
      row.set(column, axis.levels[level].front().value.number);
    } else {
      row.set(column, static_cast<double>(level));
    }
  }
  for (std::size_t r = 0; r < spec.random.size(); ++r) row.set(spec.random[r].path.name(), run.draws[r]);
  row.set("wall_time_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  out.row = row.take();
  return out;
}

RunResult simulate_run(const SweepJob& job, long index, Scenario* scenario) {
  SweepRun run = expand(job.config.spec, index);
  if (scenario) *scenario = run.scenario;
  return simulate(run.scenario);
}

std::size_t number_slot(const SweepJob& job, const std::string& column) { return job.layout.number_slot(column); }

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

std::filesystem::path kept_runs_folder(const std::filesystem::path& out) {
  return out.parent_path() / ("." + out.filename().string() + ".kept");
}

std::filesystem::path kept_run_file(const SweepJob& job, const std::filesystem::path& out, long index) {
  return kept_runs_folder(out) / (run_group_name(job, index) + ".h5");
}

void write_kept_run(const SweepJob& job, const std::filesystem::path& out, long index, const KeptRun& run) {
  std::filesystem::create_directories(kept_runs_folder(out));
  ResultsFile file = ResultsFile::create(kept_run_file(job, out, index), true);
  file.set_compression(1);  // read back once, into the final file: fast rather than small
  write_run(file, run_group_name(job, index), run.scenario, run.result);
  file.commit();
}

}  // namespace quadsim::ensemble
