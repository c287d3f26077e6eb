// paper_reproduction: the paper's section IV. The paper scenario (docs/model.md §5) for the
// nominal controller and every adaptive reaching law, one HDF5 file, a metrics table,
// and the figures (Fig. 1-7 equivalents) drawn by scripts/plot_paper.py.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <iostream>
#include <mutex>
#include <thread>

#include "quadsim/config/toml.hpp"
#include "quadsim/ensemble/runner.hpp"
#include "quadsim/experiments/common/options.hpp"
#include "quadsim/experiments/common/plotting.hpp"
#include "quadsim/experiments/common/progress.hpp"
#include "quadsim/experiments/common/reporting.hpp"
#include "quadsim/io/output_path.hpp"
#include "quadsim/io/run_schema.hpp"

using namespace quadsim;
using namespace quadsim::cli;

namespace {

struct NamedRun {
  std::string name;
  Scenario scenario;
  RunResult result;
};

void print_table(const std::vector<NamedRun>& runs, std::ostream& os) {
  os << fmt::format("\n{:<26} {:>10} {:>10} {:>10} {:>10} {:>10} | {:>9} {:>9} {:>9} {:>9} | {:>8} {:>8} | {:>7} {:>8}\n",
                    "run", "rms e_x", "rms e_y", "rms e_z", "rms |e|", "max |e|", "TV U1", "TV U2", "TV U3", "TV U4",
                    "HF U2", "HF U3", "steps", "RHS");
  os << fmt::format("{:<26} {:>10} {:>10} {:>10} {:>10} {:>10} | {:>9} {:>9} {:>9} {:>9} | {:>8} {:>8} | {:>7} {:>8}\n", "",
                    "m", "m", "m", "m", "m", "N/s", "N/s", "N/s", "N m/s", ">5 Hz", ">5 Hz", "", "evals");
  const auto cell = [](const auto& value, bool present, const char* spec, int width) {
    return present ? fmt::format(fmt::runtime(spec), value) : fmt::format("{:>{}}", "-", width);
  };
  for (const auto& r : runs) {
    if (!r.result.status.ok()) {
      os << fmt::format("{:<26} failed: {}\n", r.name, r.result.status.text());
      continue;
    }
    // A figure that cannot be computed on this grid is shown as "-" (the file says why).
    const SummaryMetrics m = summary_metrics(r.result, r.scenario);
    const bool tr = m.tracking.has_value(), ch = m.chattering.has_value(), hf = m.high_frequency_share.has_value();
    const TrackingMetrics t = m.tracking.value_or(TrackingMetrics{});
    const auto tv = ch ? m.chattering->control_total_variation_per_s : std::array<double, 4>{};
    const auto share = m.high_frequency_share.value_or(std::array<double, 4>{});
    os << fmt::format("{:<26} {} {} {} {} {} | {} {} {} {} | {} {} | {:>7} {:>8}\n", r.name,
                      cell(t.x.rms, tr, "{:>10.3e}", 10), cell(t.y.rms, tr, "{:>10.3e}", 10),
                      cell(t.z.rms, tr, "{:>10.3e}", 10), cell(t.position.rms, tr, "{:>10.3e}", 10),
                      cell(t.position.max, tr, "{:>10.3e}", 10), cell(tv[0], ch, "{:>9.3g}", 9),
                      cell(tv[1], ch, "{:>9.3g}", 9), cell(tv[2], ch, "{:>9.3g}", 9), cell(tv[3], ch, "{:>9.3g}", 9),
                      cell(share[1], hf, "{:>8.3f}", 8), cell(share[2], hf, "{:>8.3f}", 8), r.result.stats.steps,
                      r.result.stats.rhs_evals);
  }
  const Window w = runs.empty() ? Window{} : default_window(runs.front().scenario);
  os << fmt::format(
      "\nmetrics on [{:g}, {:g}] s of the 0.01 s output grid (docs/model.md §10): e = reference - position; TV = total variation "
      "per second; HF = share of the spectral energy above 5 Hz.\n",
      w.t_a, w.t_b);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "quadsim paper_reproduction: the paper scenario for the nominal controller and every adaptive reaching law "
      "(docs/model.md §4.3, §5), one HDF5 file, a metrics table and the figures"};
  CommonOptions common;
  common.out = "results/paper.h5";
  bool no_event_run = false;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  OptionTexts texts;
  texts.config = "TOML configuration applied to every run (default: the paper scenario)";
  texts.set = "override one key for every run, e.g. --set integrator.rtol=1e-8 (repeatable)";
  texts.out = "results file (default results/paper.h5; missing folders are created)";
  add_common_options(app, common,
                     kConfigFile | kSet | kOut | kFigures | kOverwrite | kCompression | kNoPlots | kQuiet, texts);
  app.add_option("--threads", threads, "runs at once (default: the available cores; 1: one after the other, with a "
                                       "progress line on a terminal)")
      ->check(positive_number());
  app.add_flag("--no-event-run", no_event_run,
               "skip the extra run of the ideal sign controller in event mode (nominal_sign_event)");
  return run_main(app, argc, argv, "paper_reproduction", [&] {
    const config::LoadedConfig base = config::load_config(common.config_file(), common.overrides);
    const std::filesystem::path out(common.out);
    const std::filesystem::path figures = common.figures_folder();
    // Every path is checked before the first run, so that no run is lost to a bad one.
    check_output(out, common.overwrite, common.config_file());
    if (!common.no_plots) check_output_folder(figures);

    std::vector<NamedRun> runs;
    // The paper's laws (docs/model.md §4.3); super_twisting is not the paper's.
    for (const ReachingLaw law : {ReachingLaw::kNominal, ReachingLaw::kAdaptive, ReachingLaw::kAdaptiveOffset,
                                  ReachingLaw::kAdaptiveIntegral}) {
      Scenario sc = base.scenario;
      sc.controller.reaching_law = law;
      runs.push_back({std::string(reaching_law_name(law)), sc, {}});
    }
    if (!no_event_run) {
      Scenario sc = base.scenario;
      sc.controller.reaching_law = ReachingLaw::kNominal;
      sc.controller.switching = Switching::kSign;
      sc.controller.switching_mode = SwitchingMode::kEvent;
      runs.push_back({"nominal_sign_event", sc, {}});
    }

    bool all_ok = true;
    if (threads == 1) {
      const bool show_progress = progress_wanted(common.quiet);
      for (std::size_t i = 0; i < runs.size(); ++i) {
        auto& r = runs[i];
        const std::string label = fmt::format("[{}/{}] {}", i + 1, runs.size(), r.name);
        // On a terminal the progress line shows the run while it goes; elsewhere (a log)
        // its name comes first, so that a long run is seen to be under way.
        if (!show_progress && !common.quiet) {
          fmt::print("{} ... ", label);
          std::fflush(stdout);
        }
        {
          ProgressLine progress(label, r.scenario.t_final, show_progress);
          // Accepted steps recorded: the control zoom is drawn from them, not the 0.01 s grid.
          r.result = simulate(r.scenario, RunOptions{.record_steps = true, .progress = progress.clock()});
        }
        if (common.quiet) continue;
        fmt::print("{}{} ({} steps, {:.2f} s)\n", show_progress ? label + " ... " : std::string(),
                   r.result.status.text(), r.result.stats.steps, r.result.stats.wall_time_s);
        for (const std::string& w : r.result.warnings) fmt::print("  warning: {}\n", w);
      }
    } else {
      // The runs at once on the pool of every many-run computation (ensemble/runner.hpp),
      // each line as its run finishes; the file and the table keep the runs' order.
      std::mutex print;
      std::size_t finished = 0;
      ensemble::for_each_index(runs.size(), threads, [&](std::size_t i) {
        auto& r = runs[i];
        r.result = simulate(r.scenario, RunOptions{.record_steps = true});
        if (common.quiet) return;
        const std::lock_guard lock(print);
        fmt::print("[{}/{}] {} ... {} ({} steps, {:.2f} s)\n", ++finished, runs.size(), r.name, r.result.status.text(),
                   r.result.stats.steps, r.result.stats.wall_time_s);
        for (const std::string& w : r.result.warnings) fmt::print("  warning: {}\n", w);
        std::fflush(stdout);
      });
    }
    for (const auto& r : runs) all_ok = all_ok && r.result.status.ok();

    ResultsFile results = create_results(out, common.overwrite);
    results.set_compression(common.compression);
    Attributes file_attrs = ensemble::program_file_attributes(base, "paper_reproduction");
    results.set_file_attributes(file_attrs);
    for (const auto& r : runs) ensemble::write_run(results, r.name, r.scenario, r.result);
    results.commit();
    if (!common.quiet) {
      print_table(runs, std::cout);
      fmt::print("wrote {} (runs: /runs/<name> above)\n", out.string());
    }
    for (const auto& r : runs) report_failure("paper_reproduction", r.name, r.result);

    if (!common.no_plots &&
        launch_plot("plot_paper.py", {out.string(), "--out", figures.string()}, common.quiet) == PlotOutcome::kFailed)
      return kExitRunFailed;
    return all_ok ? kExitOk : kExitRunFailed;
  });
}
