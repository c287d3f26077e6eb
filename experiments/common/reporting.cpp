#include "quadsim/experiments/common/reporting.hpp"

#include "quadsim/integrators/registry.hpp"
#include "quadsim/io/run_schema.hpp"
#include "quadsim/analysis/metric_registry.hpp"
#include "quadsim/config/attributes.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <optional>

#include "quadsim/experiments/common/allocator.hpp"
#include "quadsim/experiments/common/interrupts.hpp"
#include "quadsim/experiments/common/options.hpp"
#include "quadsim/io/output_path.hpp"
#include "quadsim/io/provenance.hpp"

namespace quadsim::cli {

int run_main(CLI::App& app, int argc, char** argv, const char* program, const std::function<int()>& body) {
  keep_freed_memory();
  prefault_heap(kPrefaultBytes);
  install_interrupt_handlers(program);
  if (app.get_option_no_throw("--set") != nullptr)
    if (const std::optional<std::string> error = set_argument_error(argc, argv)) {
      std::cerr << program << ": " << *error << "\n";
      return kExitBadInput;
    }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << program << ": " << e.what() << " (see " << program << " --help)\n";
    return kExitBadInput;
  }
  try {
    return body();
  } catch (const ConfigError& e) {
    std::cerr << program << ": " << e.what() << "\n";
  } catch (const ResultsIoError& e) {  // a full disk, a size limit: the input was fine
    std::cerr << program << ": " << e.what() << "\n";
    return kExitRunFailed;
  } catch (const ResultsFileError& e) {
    std::cerr << program << ": " << e.what() << "\n";
  } catch (const std::invalid_argument& e) {
    std::cerr << program << ": " << e.what() << "\n";
  } catch (const std::exception& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
    return kExitRunFailed;
  }
  return kExitBadInput;
}

namespace {

// The output locks a program took when it checked its paths, until it writes them.
std::map<std::filesystem::path, OutputLock>& checked_locks() {
  static std::map<std::filesystem::path, OutputLock> locks;
  return locks;
}

}  // namespace

void check_output(const std::filesystem::path& path, bool overwrite,
                  const std::optional<std::filesystem::path>& configuration) {
  if (configuration) check_not_the_same({"results file", path}, {{"configuration", *configuration}});
  check_output_file(path, overwrite, /*create_folders=*/true);
  // Another writer of the same path is refused now, before any run (a missing folder:
  // when the file is created).
  std::error_code ec;
  if (std::filesystem::is_directory(folder_of(path), ec) && !checked_locks().contains(path))
    checked_locks().emplace(path, OutputLock::acquire(path));
}

ResultsFile create_results(const std::filesystem::path& path, bool overwrite) {
  create_output_folders(path);
  OutputLock lock;
  if (const auto it = checked_locks().find(path); it != checked_locks().end()) {
    lock = std::move(it->second);
    checked_locks().erase(it);
  }
  return ResultsFile::create(path, overwrite, std::move(lock));
}

void report_failure(const char* program, const std::string& name, const RunResult& run) {
  if (run.status.ok()) return;
  std::cerr << fmt::format("{}: run '{}' ended early: {}\n", program, name, run.status.text());
}

}  // namespace quadsim::cli
