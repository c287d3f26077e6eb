// integrator_study: how much of what a run shows is the controller and how much the
// integrator. One scenario (config + --set, default the paper scenario of docs/model.md §5) is run
// with every integrator over a tolerance sweep (rk4: a sweep of the fixed step h), and
// every run is compared with a reference run of the same scenario (cvode_bdf, rtol 1e-12,
// atol 1e-14; docs/model.md §10):
//   - accuracy: max |x - x_ref| over the grid, angles + positions (even state columns) and
//     rates (odd columns) apart, since the rates are ~100x more sensitive (docs/model.md §11);
//     event mode too over the whole run, with the tracking metrics;
//   - chattering (docs/model.md §10) on the output grid and on every accepted step;
//   - cost: the statistics of docs/model.md §8.
// Prints a table as it goes and a verdict computed from it; writes every run (docs/results_format.md §2,
// plus `study.*` attributes) to HDF5 and draws scripts/plot_integrator_study.py.
//
//   integrator_study [CONFIG.toml] [--set k=v]... [--integrators a,b] [--rtols r1,r2]
//                    [--rk4-steps h1,h2] [--reference-rtol r] [--out FILE.h5]
//                    [--figures DIR] [--overwrite] [--no-plots] [-q]
// The configuration's integrator.name, rtol, atol and h are replaced run by run; its
// other integrator keys (max_steps, h_max, ...) apply to every run.
#include <CLI/CLI.hpp>

#include <mutex>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "quadsim/config/toml.hpp"
#include "quadsim/ensemble/runner.hpp"
#include "quadsim/experiments/common/options.hpp"
#include "quadsim/experiments/common/plotting.hpp"
#include "quadsim/experiments/common/progress.hpp"
#include "quadsim/experiments/common/reporting.hpp"
#include "quadsim/io/output_path.hpp"
#include "quadsim/io/run_schema.hpp"
#include "quadsim/analysis/integrator_study.hpp"
#include "quadsim/integrators/registry.hpp"

using namespace quadsim;
using namespace quadsim::cli;
using namespace quadsim::study;

namespace {

const std::vector<double> kDefaultRtols = {1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10};
const std::vector<double> kDefaultRk4Steps = {4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4};  // s

template <std::size_t N>
std::vector<double> to_vector(const std::array<double, N>& a) {
  return {a.begin(), a.end()};
}

Attributes study_attributes(const Summary& s) {
  return {
      {"study.integrator", s.setting.integrator},
      {"study.is_reference", static_cast<long>(s.setting.reference)},
      {"study.rtol", s.setting.rtol},
      {"study.atol", s.setting.atol},
      {"study.h", s.setting.h},
      {"study.accuracy_window", std::vector<double>{s.accuracy_window.t_a, s.accuracy_window.t_b}},
      {"study.max_error_per_state", to_vector(s.max_error)},
      {"study.max_error_angles_positions", s.max_error_angles_positions},
      {"study.max_error_rates", s.max_error_rates},
      {"study.tracking_window", std::vector<double>{s.tracking_window.t_a, s.tracking_window.t_b}},
      {"study.rms_position_error", s.rms_position_error},
      {"study.max_position_error", s.max_position_error},
      {"study.rms_position_error_change", s.rms_position_error_change},
      {"study.chattering_window", std::vector<double>{s.chattering_window.t_a, s.chattering_window.t_b}},
      {"study.tv_U_grid", to_vector(s.tv_grid)},
      {"study.tv_U_steps", to_vector(s.tv_steps)},
      {"study.zero_crossings_S_grid", to_vector(s.zc_grid)},
      {"study.zero_crossings_S_steps", to_vector(s.zc_steps)},
      {"study.hf_share_U", to_vector(s.hf_share)},
      {"study.events", event_count(s)},
      {"study.events_by_kind", std::vector<double>(s.events_by_kind.begin(), s.events_by_kind.end())},
  };
}

// ---- the table ------------------------------------------------------------------

void print_header(bool event) {
  fmt::print("{:<22} {:>9} {:>9} {:>8} | {:>8} {:>8} {:>6} {:>7} {:>7}{} | {:>7} {:>6} {:>8} {:>6} {:>7}  {}\n", "run",
             "err ang", "err rate", "rms|e|", "TV U2", "TV U2", "HF U2", "ZC S_x", "ZC S_x",
             event ? fmt::format(" {:>6}", "events") : "", "steps", "rej", "RHS", "Jac", "wall", "status");
  fmt::print("{:<22} {:>9} {:>9} {:>8} | {:>8} {:>8} {:>6} {:>7} {:>7}{} | {:>7} {:>6} {:>8} {:>6} {:>7}\n", "",
             "pos", "", "vs ref", "grid", "steps", ">5 Hz", "grid", "steps", event ? fmt::format(" {:>6}", "") : "",
             "", "", "evals", "evals", "s");
}

void print_row(const Summary& s, bool event) {
  const std::string status = s.status.text().substr(0, 60);
  fmt::print("{:<22} {:>9} {:>9} {:>8} | {:>8} {:>8} {:>6} {:>7} {:>7}{} | {:>7} {:>6} {:>8} {:>6} {:>7.3f}  {}\n",
             s.name, num(s.max_error_angles_positions), num(s.max_error_rates), percent(s.rms_position_error_change),
             num(s.tv_grid[kShownControl], "{:.4g}"), num(s.tv_steps[kShownControl], "{:.4g}"),
             num(s.hf_share[kShownControl], "{:.4f}"), num(s.zc_grid[3], "{:.3g}"), num(s.zc_steps[3], "{:.3g}"),
             event ? fmt::format(" {:>6}", event_count(s)) : "", s.stats.steps, s.stats.rejected_steps, s.stats.rhs_evals,
             s.stats.jacobian_evals, s.stats.wall_time_s, status);
  std::fflush(stdout);
}

void print_legend(const Summary& reference, bool event) {
  const study::Setting& rs = reference.setting;
  const auto& aw = reference.accuracy_window;
  const auto& cw = reference.chattering_window;
  fmt::print(
      "\nerr ang pos / err rate: max over [{:g}, {:g}] s of |x - x_ref| in the angles and positions (rad, m) / in the "
      "rates (rad/s, m/s),\n  against the reference (cvode_bdf, rtol {}, atol {}){}.\n"
      "rms|e| vs ref: RMS 3-D position tracking error over the whole run [0, {:g}] s, relative to the reference's "
      "({:.4e} m).\n"
      "TV U2: total variation of U2 per second (N/s) on [{:g}, {:g}] s, on the output grid and on every accepted "
      "step; HF U2: share of U2's\n  spectral energy above 5 Hz (grid); ZC S_x: zero crossings of S_x per second. "
      "Every U_k and S_j is in the HDF5 file (study.* attributes).\n"
      "adaptive runs: atol = rtol * {:g}.\n",
      aw.t_a, aw.t_b, study::scientific(rs.rtol), study::scientific(rs.atol),
      event ? "; event mode: the ideal sign in Filippov sliding, reproducible over the whole run" : "",
      reference.tracking_window.t_b, reference.rms_position_error, cw.t_a, cw.t_b, kAtolPerRtol);
}

// ---- command line -----------------------------------------------------------------

std::vector<study::Setting> sweep_settings(const std::vector<std::string>& integrators, const std::vector<double>& rtols,
                                    const std::vector<double>& rk4_steps, double t_final) {
  if (integrators.empty()) throw ConfigError("--integrators: expected at least one integrator");
  for (const auto& name : integrators)
    if (!find_integrator(name))
      throw ConfigError(
          fmt::format("--integrators '{}': unknown integrator (valid values: {})", name, integrator_names()));
  for (const double r : rtols)
    if (!(std::isfinite(r) && r > 0.0 && r < 1.0))
      throw ConfigError(fmt::format("--rtols {}: expected a finite tolerance with 0 < rtol < 1", r));
  for (const double h : rk4_steps)
    if (!(std::isfinite(h) && h > 0.0 && h < t_final))
      throw ConfigError(
          fmt::format("--rk4-steps {}: expected a finite step with 0 < h < scenario.t_final = {:g} s", h, t_final));

  std::vector<study::Setting> settings;
  for (const auto& name : integrators) {
    if (!integrator_info(name).adaptive) {
      if (rk4_steps.empty()) throw ConfigError("--rk4-steps: expected at least one step for " + name);
      for (const double h : rk4_steps) settings.push_back({name, kNaN, kNaN, h, false});
    } else {
      if (rtols.empty()) throw ConfigError("--rtols: expected at least one tolerance for " + name);
      for (const double r : rtols) settings.push_back({name, r, r * kAtolPerRtol, kNaN, false});
    }
  }
  std::set<std::string> names;
  for (const auto& s : settings)
    if (!names.insert(run_name(s)).second)
      throw ConfigError(fmt::format("run '{}' appears twice: remove the duplicate from --integrators / --rtols / "
                                    "--rk4-steps",
                                    run_name(s)));
  return settings;
}

Scenario with_setting(Scenario scenario, const study::Setting& s) {
  scenario.integrator = s.integrator;
  if (!integrator_info(s.integrator).adaptive) {
    scenario.integrator_options.h = s.h;
  } else {
    scenario.integrator_options.rtol = s.rtol;
    scenario.integrator_options.atol = s.atol;
  }
  return scenario;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "quadsim integrator_study: one scenario (default: the paper scenario) with every integrator over a tolerance "
      "sweep (rk4: a step sweep), against a cvode_bdf reference at rtol 1e-12: accuracy, chattering (output grid "
      "and accepted steps) and cost, a verdict, HDF5 and plots. The configuration's integrator name, rtol, atol and "
      "h are replaced run by run."};
  const std::string default_out = "results/integrator_study.h5";
  CommonOptions common;
  common.out = default_out;
  std::vector<std::string> integrators;
  for (const IntegratorInfo& info : integrator_registry()) integrators.emplace_back(info.name);
  std::vector<double> rtols = kDefaultRtols, rk4_steps = kDefaultRk4Steps;
  double reference_rtol = kReferenceRtol;
  int threads = 1;
  OptionTexts texts;
  texts.set = "override one key for every run, e.g. --set controller.epsilon=0.05 (repeatable)";
  texts.out = "results file (default results/integrator_study.h5; missing folders are created)";
  texts.quiet = kStudyQuiet;
  add_common_options(app, common, kConfigFile | kSet, texts);
  app.add_option("--integrators", integrators, "comma-separated integrators (default: cvode_bdf,cvode_adams,rk45,rk4)")
      ->delimiter(',');
  app.add_option("--rtols", rtols,
                 "comma-separated relative tolerances of the adaptive integrators, atol = rtol * 1e-2 "
                 "(default: 1e-4,1e-5,...,1e-10)")
      ->delimiter(',');
  app.add_option("--rk4-steps", rk4_steps, "comma-separated fixed steps of rk4 in s (default: 4e-3,2e-3,...,1.25e-4)")
      ->delimiter(',');
  app.add_option("--reference-rtol", reference_rtol,
                 "rtol of the cvode_bdf reference run, atol = rtol * 1e-2 (default 1e-12, docs/model.md §10)");
  app.add_option("--threads", threads,
                 "runs at once (default 1: each run's wall time, part of the cost it reports, measured alone)")
      ->check(positive_number());
  add_common_options(app, common, kOut | kFigures | kOverwrite | kCompression | kNoPlots | kQuiet, texts);
  return run_main(app, argc, argv, "integrator_study", [&] {
    const config::LoadedConfig base = config::load_config(common.config_file(), common.overrides);
    const std::vector<study::Setting> settings = sweep_settings(integrators, rtols, rk4_steps, base.scenario.t_final);
    if (!(std::isfinite(reference_rtol) && reference_rtol > 0.0 && reference_rtol < 1.0))
      throw ConfigError(fmt::format("--reference-rtol {}: expected a finite tolerance with 0 < rtol < 1", reference_rtol));
    const study::Setting ref_setting{"cvode_bdf", reference_rtol, reference_rtol * kAtolPerRtol, kNaN, true};
    // Every run of the sweep (steps recorded) is checked before the first one.
    std::vector<study::Setting> all_settings = settings;
    all_settings.push_back(ref_setting);
    for (const study::Setting& setting : all_settings) {
      const Scenario sc = with_setting(base.scenario, setting);
      validate(sc);
      check_output_size(sc, /*record_steps=*/true);
    }
    const bool event = base.scenario.controller.switching_mode == SwitchingMode::kEvent;
    const std::filesystem::path out(common.out);
    const std::filesystem::path figures = common.figures_folder();
    check_output(out, common.overwrite, common.config_file());
    if (!common.no_plots) check_output_folder(figures);

    ResultsFile results = create_results(out, common.overwrite);
    results.set_compression(common.compression);
    const bool show_progress = progress_wanted(common.quiet);
    const auto run_with_progress = [&](const std::string& name, const Scenario& sc) {
      RunOptions run_options{.record_steps = true};
      ProgressLine progress(name, sc.t_final, show_progress);
      run_options.progress = progress.clock();
      return simulate(sc, run_options);
    };
    const Scenario ref_scenario = with_setting(base.scenario, ref_setting);

    // -q: nothing but errors; a run that ends early is a result (its row, its status in the file).
    if (!common.quiet) {
      fmt::print("integrator study: {} runs + reference, {} mode, t = 0 .. {:g} s\n\n", settings.size(),
                 event ? "event" : "smooth", base.scenario.t_final);
      print_header(event);
    }
    const RunResult ref_run = run_with_progress("reference", ref_scenario);
    const Summary ref = summarize(ref_setting, ref_scenario, ref_run, nullptr, nullptr);
    Summary ref_row = ref;  // the reference against itself: zero error by definition
    ref_row.max_error.fill(0.0);
    ref_row.max_error_angles_positions = ref_row.max_error_rates = 0.0;
    ref_row.rms_position_error_change = 0.0;
    if (!common.quiet) print_row(ref_row, event);
    if (!ref.ok()) throw std::runtime_error("the reference run failed (" + ref.status.text() + "): no accuracy to report");
    {
      Attributes attrs = ensemble::run_attributes(ref_scenario, ref_run);
      for (auto& a : study_attributes(ref_row)) attrs.push_back(std::move(a));
      write_run(results, "reference", ref_run, attrs, event);
    }

    std::vector<Summary> summaries;
    std::vector<RunResult> runs;  // kept for the verdict without their accepted-step recordings
    // With --threads > 1 the runs go at once on the pool of every many-run computation
    // (ensemble/runner.hpp), then are summarised and written in order; one at a time (the
    // default) each wall time is measured alone.
    std::vector<RunResult> computed;
    if (threads > 1) {
      computed.resize(settings.size());
      std::mutex print;
      std::size_t finished = 0;
      ensemble::for_each_index(settings.size(), threads, [&](std::size_t i) {
        computed[i] = simulate(with_setting(base.scenario, settings[i]), RunOptions{.record_steps = true});
        if (common.quiet) return;
        const std::lock_guard lock(print);
        fmt::print(stderr, "[{}/{}] {}: {}\n", ++finished, settings.size(), run_name(settings[i]),
                   computed[i].status.text());
      });
    }
    for (std::size_t k = 0; k < settings.size(); ++k) {
      const study::Setting& setting = settings[k];
      const Scenario sc = with_setting(base.scenario, setting);
      RunResult run = threads > 1 ? std::move(computed[k]) : run_with_progress(run_name(setting), sc);
      summaries.push_back(summarize(setting, sc, run, &ref_run, &ref));
      if (!common.quiet) print_row(summaries.back(), event);
      Attributes attrs = ensemble::run_attributes(sc, run);
      for (auto& a : study_attributes(summaries.back())) attrs.push_back(std::move(a));
      write_run(results, summaries.back().name, run, attrs, event);
      run.step_t = {};
      run.step_control = Table{};
      run.step_surface = Table{};
      runs.push_back(std::move(run));
    }
    const Verdict conclusion = verdict({summaries, runs, ref, ref_run, ref_scenario, integrators, event});
    if (!common.quiet) {
      print_legend(ref, event);
      fmt::print("\n{}", conclusion.text);
    }

    Attributes file_attrs = ensemble::program_file_attributes(base, "integrator_study");
    file_attrs.emplace_back("study.integrators", fmt::format("{}", fmt::join(integrators, ",")));
    file_attrs.emplace_back("study.rtols", rtols);
    file_attrs.emplace_back("study.rk4_steps", rk4_steps);
    file_attrs.emplace_back("study.atol_per_rtol", kAtolPerRtol);
    file_attrs.emplace_back("study.reference",
                            fmt::format("cvode_bdf rtol {} atol {}", study::scientific(ref_setting.rtol),
                                        study::scientific(ref_setting.atol)));
    file_attrs.emplace_back("study.switching_mode", std::string(event ? "event" : "smooth"));
    file_attrs.emplace_back("study.verdict", conclusion.text);
    file_attrs.emplace_back("study.reference_outlier", static_cast<long>(conclusion.reference_outlier));
    results.set_file_attributes(file_attrs);
    results.commit();
    if (!common.quiet) fmt::print("\nwrote {} (/runs/reference and /runs/<run> above)\n", out.string());

    if (!common.no_plots && launch_plot("plot_integrator_study.py", {out.string(), "--out", figures.string()},
                                        common.quiet) == PlotOutcome::kFailed)
      return kExitRunFailed;
    return kExitOk;
  });
}
