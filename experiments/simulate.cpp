// simulate: one run of a scenario, written to HDF5 (docs/results_format.md).
//   simulate [CONFIG.toml] [--set section.key=value]... --out FILE.h5 [--run-name NAME] [--overwrite]
//            [--plot [--figures DIR]]
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "quadsim/config/toml.hpp"
#include "quadsim/experiments/common/options.hpp"
#include "quadsim/experiments/common/plotting.hpp"
#include "quadsim/experiments/common/progress.hpp"
#include "quadsim/experiments/common/reporting.hpp"
#include "quadsim/io/output_path.hpp"
#include "quadsim/io/run_schema.hpp"

using namespace quadsim;
using namespace quadsim::cli;

namespace {

// text in lines of at most width characters, broken at blanks (a longer word is a line).
std::vector<std::string> wrap(const std::string& text, std::size_t width) {
  std::vector<std::string> lines(1);
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = std::min(text.find(' ', start), text.size());
    const std::string word = text.substr(start, end - start);
    if (!lines.back().empty() && lines.back().size() + 1 + word.size() > width) lines.emplace_back();
    lines.back() += (lines.back().empty() ? "" : " ") + word;
    start = end + 1;
  }
  return lines;
}

// --list-keys: one key a line in four columns, name, type, default and meaning, each
// starting at the same offset on every line. The name column is as wide as the longest
// name; a type or default longer than its column continues on the lines below, in its
// column (the meaning, the last column, is left whole).
std::string key_table(const std::vector<config::ConfigKeyInfo>& keys) {
  constexpr std::size_t kTypeWidth = 26, kDefaultWidth = 24;
  constexpr const char* kGap = "  ";
  std::size_t name_width = 0;
  for (const auto& k : keys) name_width = std::max(name_width, k.name.size());
  std::vector<std::vector<std::string>> types, defaults;
  std::size_t type_width = kTypeWidth, default_width = kDefaultWidth;
  for (const auto& k : keys) {
    types.push_back(wrap(k.type, kTypeWidth));
    defaults.push_back(wrap(k.default_value, kDefaultWidth));
    for (const std::string& line : types.back()) type_width = std::max(type_width, line.size());
    for (const std::string& line : defaults.back()) default_width = std::max(default_width, line.size());
  }
  std::string out;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::size_t lines = std::max(types[i].size(), defaults[i].size());
    for (std::size_t l = 0; l < lines; ++l) {
      const auto part = [&](const std::vector<std::string>& column) { return l < column.size() ? column[l] : ""; };
      std::string line = fmt::format("{:<{}}{}{:<{}}{}{}{:<{}}", l == 0 ? keys[i].name : "", name_width, kGap,
                                     part(types[i]), type_width, kGap, l == 0 ? "default " : "        ",
                                     part(defaults[i]), default_width);
      if (l == 0) line += kGap + keys[i].doc;
      line.erase(line.find_last_not_of(' ') + 1);
      out += line + "\n";
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"quadsim simulate: one closed-loop run of a scenario (default: the paper scenario), written to HDF5"};
  CommonOptions common;
  std::string run_name = "run";
  bool record_steps = false, list_keys = false, plot = false;
  OptionTexts texts;
  texts.config = "TOML configuration file (default: the built-in paper scenario)";
  texts.out = "results file to write (HDF5; missing folders are created)";
  add_common_options(app, common, kConfigFile | kSet | kOut | kOverwrite | kCompression | kQuiet, texts);
  app.add_option("--run-name", run_name, "group name under /runs/ (default: run)");
  app.add_flag("--record-steps", record_steps,
               "also record U and S at every accepted integrator step (HDF5 group steps/)");
  app.add_flag("--list-keys", list_keys, "print every configuration key with its type, default and meaning");
  app.add_flag("--plot", plot, "draw the run's figures (scripts/plot_run.py) into --figures");
  app.add_option("--figures", common.figures,
                 "folder for the figures of --plot (implies --plot; default: <out folder>/figures/<out file's stem>)");
  return run_main(app, argc, argv, "simulate", [&] {
    if (list_keys) {
      fmt::print("{}", key_table(config::config_keys()));
      return kExitOk;
    }
    if (common.out.empty()) throw ConfigError("--out FILE.h5 is required");
    const config::LoadedConfig cfg = config::load_config(common.config_file(), common.overrides);
    check_output_size(cfg.scenario, record_steps);
    check_output(common.out, common.overwrite, common.config_file());
    // The other binaries' figures folder, with a folder per results file: plot_run.py's
    // names (controls.png, ...) are the same for every run.
    plot = plot || !common.figures.empty();
    const std::filesystem::path figures =
        common.figures.empty() ? common.figures_folder() / std::filesystem::path(common.out).stem()
                               : std::filesystem::path(common.figures);
    if (plot) check_output_folder(figures);

    // The records go to the file as the run makes them (memory independent of the
    // horizon); the run keeps only the metrics window, for the summary and attributes.
    ResultsFile results = create_results(common.out, common.overwrite);
    results.set_compression(common.compression);
    Attributes file_attrs = ensemble::program_file_attributes(cfg, "simulate");
    results.set_file_attributes(file_attrs);
    RunStreamWriter writer(results, run_name, record_steps,
                           cfg.scenario.controller.switching_mode == SwitchingMode::kEvent);
    RunOptions options;
    options.record_steps = record_steps;
    options.sink = &writer;
    ensemble::keep_metrics_window(cfg.scenario, options);
    RunResult run;
    {
      ProgressLine progress("simulate", cfg.scenario.t_final, progress_wanted(common.quiet));
      options.progress = progress.clock();
      run = simulate(cfg.scenario, options);
    }
    writer.finish(run, ensemble::run_attributes(cfg.scenario, run));
    results.commit();

    if (!common.quiet) {
      const ensemble::RecordExtent extent{writer.rows(), writer.first_t(), writer.last_t()};
      std::cout << ensemble::run_summary(run_name, cfg.scenario, run, &extent);
      std::cout << "  wrote " << common.out << " (/runs/" << run_name << ")" << std::endl;
    }
    // A failed run is drawn too: its figures show where it went wrong.
    const bool drawn_or_skipped =
        !plot || launch_plot("plot_run.py", {common.out, "--run", run_name, "--out", figures.string()},
                             common.quiet) != PlotOutcome::kFailed;
    report_failure("simulate", run_name, run);
    return run.status.ok() && drawn_or_skipped ? kExitOk : kExitRunFailed;
  });
}
