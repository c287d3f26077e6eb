#pragma once
// The options the programs share (docs/cli.md §1), declared once: the
// configuration file, --set, --out, --overwrite, --compression, --figures, --no-plots,
// -q. Each program picks the ones it has and says what they mean for it.

#include <CLI/CLI.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace quadsim::cli {

struct CommonOptions {
  std::string config_path;             // positional: a TOML configuration (or a sweep specification)
  std::vector<std::string> overrides;  // --set section.key=value, in order
  std::string out;                     // --out
  bool overwrite = false;              // --overwrite
  int compression = 0;                 // --compression 0-9
  std::string figures;                 // --figures
  bool no_plots = false;               // --no-plots
  bool quiet = false;                  // -q, --quiet

  // The configuration file, when one was given.
  std::optional<std::filesystem::path> config_file() const;
  // --figures, or the figures folder beside the results file.
  std::filesystem::path figures_folder() const;
};

enum CommonOption : unsigned {
  kConfigFile = 1u << 0,
  kSet = 1u << 1,
  kOut = 1u << 2,
  kOutRequired = 1u << 3,
  kOverwrite = 1u << 4,
  kCompression = 1u << 5,
  kFigures = 1u << 6,
  kNoPlots = 1u << 7,
  kQuiet = 1u << 8,
};

// What the options mean for one program.
struct OptionTexts {
  std::string config = "TOML configuration (default: the built-in paper scenario)";
  std::string set = "override one key, e.g. --set integrator.name=rk45 (repeatable)";
  std::string out = "results file (HDF5; missing folders are created)";
  std::string overwrite = "replace an existing results file";
  std::string no_plots = "do not draw the figures";
  std::string quiet = "print nothing but errors (a run that fails still gets one line on stderr)";
};

// -q of the studies (integrator_study, chattering_study, ivp_testset), whose runs that end
// early are results and not failures (docs/cli.md §1).
inline constexpr const char* kStudyQuiet =
    "print nothing but errors (a run that ends early is a result: its status is in the file)";

// Adds the chosen options to the program's command line, into `options`; `out` keeps the
// value it has as the default.
void add_common_options(CLI::App& app, CommonOptions& options, unsigned which, const OptionTexts& texts = {});

// A --set whose KEY=VALUE was split into several arguments (--set integrator.name rk45,
// --set integrator.rtol = 1e-7) or lacks its '=': the message saying how to write it
// (CLI11 alone would take the value for the configuration file or a stray argument).
// Empty when every --set is one KEY=VALUE argument.
std::optional<std::string> set_argument_error(int argc, const char* const* argv);

// The check of a count or budget that must be > 0, with a message of one short line
// ("expected a number > 0, got 0"): CLI::PositiveNumber's names its range, whose upper
// end is the largest double written out in 309 digits.
CLI::Validator positive_number();

}  // namespace quadsim::cli
