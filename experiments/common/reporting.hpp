#pragma once
// What every experiment binary shares: turning errors into exit codes, writing runs
// to a results file, and printing summaries.

#include <CLI/CLI.hpp>

#include <filesystem>
#include <functional>
#include <string>

#include "analysis/metrics.hpp"
#include "engine/simulation.hpp"
#include "io/hdf5_file.hpp"
#include "config/toml.hpp"

namespace quadsim::cli {

// Exit codes of every binary.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRunFailed = 1;  // a run ended with a status other than ok (its file is still written)
inline constexpr int kExitBadInput = 2;   // bad configuration, arguments or output path: nothing written

// Installs the interrupt handlers (experiments/common/interrupts.hpp), parses the
// command line (--help: prints it, exit 0; bad arguments: one line on stderr,
// kExitBadInput), then runs body: ConfigError, ResultsFileError (a bad output path),
// std::invalid_argument -> one line on stderr and kExitBadInput; ResultsIoError (a
// write that failed: a full disk) and any other exception -> one line and
// kExitRunFailed.
int run_main(CLI::App& app, int argc, char** argv, const char* program, const std::function<int()>& body);

// Before any run: the results file may be written (io/output_path.hpp; a missing
// folder is fine when it can be created). Throws ResultsFileError.
void check_output(const std::filesystem::path& path, bool overwrite);
// Creates the missing folders of path, then the results file.
ResultsFile create_results(const std::filesystem::path& path, bool overwrite);

// One line on stderr for a run that did not end ok, also with --quiet.
void report_failure(const char* program, const std::string& name, const RunResult& run);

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


}  // namespace quadsim::cli
