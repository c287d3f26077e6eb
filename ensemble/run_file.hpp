#pragma once
// What a results file holds of one run (docs/results_format.md §2-§5), for every program
// and Python alike: the run-group attributes (every configuration value, the step
// budget, the metrics of the metric registry, the fixed-step check, the warnings), the
// root attributes, the run's datasets, and its one-screen summary as text.

#include <cstddef>
#include <string>

#include "quadsim/config/toml.hpp"
#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/io/hdf5_file.hpp"

namespace quadsim::ensemble {

// Run-group attributes: every configuration value, the step budget, the summary
// metrics (NaN with a `.reason` where one cannot be computed), the fixed-step check and
// the warnings (docs/results_format.md §4).
Attributes run_attributes(const Scenario& scenario, const RunResult& run);

// The root attributes every binary writes (docs/results_format.md §1): provenance and
// the effective configuration (io/provenance.hpp), the configuration as given
// (`configuration_source`) and the program's name (`program`).
Attributes program_file_attributes(const config::LoadedConfig& config, const std::string& program);

// What a streamed run keeps in memory besides what it streams: the samples of the
// metrics window (analysis/metrics.hpp default_window), widened by the window's own
// tolerance, for the summary and the run attributes.
void keep_metrics_window(const Scenario& scenario, RunOptions& options);

// Writes the run into an open results file.
void write_run(ResultsFile& file, const std::string& name, const Scenario& scenario, const RunResult& run);

// One-screen summary of a run: status, statistics, tracking and chattering metrics.
// What was recorded of a run whose RunResult holds only part of it (streamed to a file,
// simulate()'s RunOptions::sink): the number of output samples and their time span.
struct RecordExtent {
  std::size_t samples = 0;
  double t_first = 0.0, t_last = 0.0;  // s
};
std::string run_summary(const std::string& name, const Scenario& scenario, const RunResult& run,
                        const RecordExtent* extent = nullptr);


}  // namespace quadsim::ensemble
