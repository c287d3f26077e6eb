#pragma once
// What every experiment binary shares: turning errors into exit codes, writing runs
// to a results file, and printing summaries.

#include <CLI/CLI.hpp>

#include <filesystem>
#include <optional>
#include <functional>
#include <string>

#include "quadsim/analysis/metrics.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/ensemble/run_file.hpp"
#include "quadsim/config/toml.hpp"

namespace quadsim::cli {

// Exit codes of every binary.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRunFailed = 1;  // a run ended with a status other than ok (its file is still written)
inline constexpr int kExitBadInput = 2;   // bad configuration, arguments or output path: nothing written

// Installs the interrupt handlers (experiments/common/interrupts.hpp), parses the
// command line (--help: prints it, exit 0; bad arguments, a --set split into several
// arguments among them: one line on stderr, kExitBadInput), then runs body:
// ConfigError, ResultsFileError (a bad output path), std::invalid_argument -> one line
// on stderr and kExitBadInput; ResultsIoError (a write that failed: a full disk) and
// any other exception -> one line and kExitRunFailed.
int run_main(CLI::App& app, int argc, char** argv, const char* program, const std::function<int()>& body);

// Before any run: the results file may be written (io/output_path.hpp; a missing
// folder is fine when it can be created), it is not the configuration the program read,
// and no other writer holds it (io/output_lock.hpp: the lock is kept for
// create_results). Throws ResultsFileError.
void check_output(const std::filesystem::path& path, bool overwrite,
                  const std::optional<std::filesystem::path>& configuration = std::nullopt);
// Creates the missing folders of path, then the results file.
ResultsFile create_results(const std::filesystem::path& path, bool overwrite);

// One line on stderr for a run that did not end ok, also with --quiet.
void report_failure(const char* program, const std::string& name, const RunResult& run);

}  // namespace quadsim::cli
