// chattering_study: where the chattering of a sliding-mode run comes from (docs/model.md
// §16). A grid over reaching law x switching treatment (the ideal sign in the RHS or in
// event mode, sat and tanh boundary layers, a sampled controller) x integrator on one
// scenario (default the paper scenario); every cell against a tight reference of the same
// controller: chattering on the output grid and on every accepted step, the steady-state
// amplitude of each S_j, tracking, error, cost. Cells run in parallel (each an independent
// simulate(), results identical to a serial run), each within a step and a wall-time
// budget. One HDF5 file, a Markdown table on stdout, progress on stderr, heat maps and
// zoomed controls drawn by scripts/plot_chattering_study.py.
//
//   chattering_study [CONFIG.toml] [--set k=v]... [--out FILE.h5] [--quick] [--accuracy-orders]
//                    [--laws a,b] [--treatments a,b] [--integrators a,b] [--threads N]
//                    [--max-steps N] [--cell-time-budget S] [--figures DIR] [--overwrite] [--no-plots] [-q]
//
// --accuracy-orders measures Levant's accuracy orders instead (docs/model.md §16.3).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "quadsim/analysis/chattering_study.hpp"
#include "quadsim/config/toml.hpp"
#include "quadsim/ensemble/runner.hpp"
#include "quadsim/experiments/common/options.hpp"
#include "quadsim/experiments/common/plotting.hpp"
#include "quadsim/experiments/common/reporting.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/io/output_path.hpp"

using namespace quadsim;
using namespace quadsim::cli;
using namespace quadsim::chattering;

namespace {

// The study's runs on the pool of every many-run computation (ensemble/runner.hpp).
template <class Task>
void parallel_for(std::size_t n, unsigned threads, Task&& task) {
  ensemble::for_each_index(n, static_cast<int>(threads), task);
}

// One line per finished run on stderr, in completion order; none when quiet (-q: a cell
// that ends early is a result, its status in the file).
class Progress {
 public:
  Progress(std::size_t total, const char* what, bool quiet) : total_(total), what_(what), quiet_(quiet) {}
  void done(const std::string& name, const RunResult& run) {
    const std::lock_guard lock(mutex_);
    ++done_;
    if (quiet_) return;
    fmt::print(stderr, "[{:>3}/{}] {} {}: {} at t = {:.4g} s, {} steps, {:.2f} s\n", done_, total_, what_, name,
               status_name(run.status.code), run.status.t_reached, run.stats.steps, run.stats.wall_time_s);
    std::fflush(stderr);
  }

 private:
  std::mutex mutex_;
  std::size_t total_, done_ = 0;
  const char* what_;
  bool quiet_;
};

std::string law_name(ReachingLaw law) { return std::string(reaching_law_name(law)); }

std::string num(double v, const char* spec = "{:.3g}") { return std::isfinite(v) ? fmt::format(fmt::runtime(spec), v) : "-"; }

template <std::size_t N>
std::vector<double> flatten(const std::vector<CellSummary>& cells, std::array<double, N> CellSummary::*member) {
  std::vector<double> out;
  for (const CellSummary& c : cells) out.insert(out.end(), (c.*member).begin(), (c.*member).end());
  return out;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ",") + s;
  return out;
}

// ---- the grid ------------------------------------------------------------------------

struct Cell {
  ReachingLaw law;
  Treatment treatment;
  IntegratorSetting setting;
  std::size_t reference;  // index into the references
};

void write_summary(ResultsFile& file, const std::vector<CellSummary>& cells) {
  Columns cols;
  const auto strings = [&](const char* name, auto get) {
    std::vector<std::string> v;
    for (const CellSummary& c : cells) v.push_back(get(c));
    cols.emplace_back(name, v);
  };
  const auto longs = [&](const char* name, auto get) {
    std::vector<long> v;
    for (const CellSummary& c : cells) v.push_back(get(c));
    cols.emplace_back(name, v);
  };
  const auto doubles = [&](const char* name, auto get) {
    std::vector<double> v;
    for (const CellSummary& c : cells) v.push_back(get(c));
    cols.emplace_back(name, v);
  };
  strings("cell", [](const CellSummary& c) { return c.name(); });
  strings("reaching_law", [](const CellSummary& c) { return c.law; });
  strings("treatment", [](const CellSummary& c) { return c.treatment; });
  strings("integrator", [](const CellSummary& c) { return c.integrator; });
  strings("reference", [](const CellSummary& c) { return c.reference; });
  strings("status", [](const CellSummary& c) { return c.status.text(); });
  longs("status_code", [](const CellSummary& c) { return static_cast<long>(c.status.code); });
  doubles("t_reached", [](const CellSummary& c) { return c.status.t_reached; });
  longs("steps", [](const CellSummary& c) { return c.stats.steps; });
  longs("rejected_steps", [](const CellSummary& c) { return c.stats.rejected_steps; });
  longs("rhs_evals", [](const CellSummary& c) { return c.stats.rhs_evals; });
  longs("jacobian_evals", [](const CellSummary& c) { return c.stats.jacobian_evals; });
  longs("root_evals", [](const CellSummary& c) { return c.stats.root_evals; });
  longs("events", [](const CellSummary& c) { return c.stats.events; });
  longs("samples", [](const CellSummary& c) { return c.samples; });
  doubles("wall_time_s", [](const CellSummary& c) { return c.stats.wall_time_s; });
  doubles("rms_position_error", [](const CellSummary& c) { return c.rms_position_error; });
  doubles("max_position_error", [](const CellSummary& c) { return c.max_position_error; });
  doubles("error_angles_positions", [](const CellSummary& c) { return c.error_angles_positions; });
  doubles("error_rates", [](const CellSummary& c) { return c.error_rates; });
  file.write_columns("/summary", cols, {{"rows", static_cast<long>(cells.size())}});
  const std::size_t n = cells.size();
  const std::string U = "U1,U2,U3,U4", S = "S_phi,S_theta,S_psi,S_x,S_y,S_z";
  const std::string S_units = "rad/s,rad/s,rad/s,m/s,m/s,m/s", Sdot_units = "rad/s^2,rad/s^2,rad/s^2,m/s^2,m/s^2,m/s^2";
  file.write_doubles("/summary/tv_U_grid", flatten(cells, &CellSummary::tv_grid), {n, 4},
                     {{"columns", U}, {"units", std::string("N/s,N/s,N/s,N m/s")}});
  file.write_doubles("/summary/tv_U_steps", flatten(cells, &CellSummary::tv_steps), {n, 4},
                     {{"columns", U}, {"units", std::string("N/s,N/s,N/s,N m/s")}});
  file.write_doubles("/summary/zc_S_grid", flatten(cells, &CellSummary::zc_grid), {n, 6},
                     {{"columns", S}, {"units", std::string("1/s,1/s,1/s,1/s,1/s,1/s")}});
  file.write_doubles("/summary/zc_S_steps", flatten(cells, &CellSummary::zc_steps), {n, 6},
                     {{"columns", S}, {"units", std::string("1/s,1/s,1/s,1/s,1/s,1/s")}});
  file.write_doubles("/summary/hf_share_U", flatten(cells, &CellSummary::hf_share), {n, 4}, {{"columns", U}});
  file.write_doubles("/summary/S_amplitude", flatten(cells, &CellSummary::s_amplitude), {n, 6},
                     {{"columns", S}, {"units", S_units}});
  file.write_doubles("/summary/S_dot_amplitude", flatten(cells, &CellSummary::s_dot_amplitude), {n, 6},
                     {{"columns", S}, {"units", Sdot_units}});
  std::vector<double> windows;
  for (const CellSummary& c : cells) windows.insert(windows.end(), {c.window.t_a, c.window.t_b});
  file.write_doubles("/summary/window", windows, {n, 2}, {{"columns", std::string("t_a,t_b")}, {"units", std::string("s,s")}});
}

void write_zoom(ResultsFile& file, const std::string& group, const Zoom& z) {
  file.create_group(group);
  file.write_doubles(group + "/t", z.t, {z.t.size()}, {{"columns", std::string("t")}, {"units", std::string("s")}});
  file.write_doubles(group + "/control", z.control.data, {z.t.size(), 4},
                     {{"columns", std::string("U1,U2,U3,U4")}, {"units", std::string("N,N,N,N m")}});
  file.write_doubles(group + "/surface", z.surface.data, {z.t.size(), 6},
                     {{"columns", std::string("S_phi,S_theta,S_psi,S_x,S_y,S_z")},
                      {"units", std::string("rad/s,rad/s,rad/s,m/s,m/s,m/s")}});
}

void print_markdown(const std::vector<CellSummary>& cells) {
  const Window w = cells.empty() ? Window{} : cells.front().window;
  fmt::print(
      "\n| reaching law | treatment | integrator | status | TV U1 steps (N/s) | TV U2 grid (N/s) | TV U2 steps (N/s) | "
      "max abs S_z (m/s) | max abs S_phi (rad/s) | RMS abs e (m) | error vs reference | steps | RHS evals | wall (s) |\n");
  fmt::print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const CellSummary& c : cells)
    fmt::print("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2f} |\n", c.law, c.treatment,
               c.integrator, status_name(c.status.code), num(c.tv_steps[0]), num(c.tv_grid[1]), num(c.tv_steps[1]),
               num(c.s_amplitude[5], "{:.2e}"), num(c.s_amplitude[0], "{:.2e}"), num(c.rms_position_error, "{:.3e}"),
               num(c.error_angles_positions, "{:.1e}"), c.stats.steps, c.stats.rhs_evals, c.stats.wall_time_s);
  fmt::print(
      "\nTV: total variation per second on [{:g}, {:g}] s, on the output grid and on every accepted step; max abs S: "
      "steady-state amplitude on the same window (accepted steps); RMS abs e: 3-D position tracking error there; error "
      "vs reference: max over the whole run of abs(x - x_ref) in the angles and positions, against the same controller "
      "at rtol {:g} (docs/model.md §16); '-': not reached (see status).\n",
      w.t_a, w.t_b, kReferenceRtol);
}

// ---- Levant's accuracy orders ------------------------------------------------------

int accuracy_orders(const config::LoadedConfig& base, bool quick, unsigned threads, const std::filesystem::path& out,
                    bool overwrite, int compression, const std::string& figures, bool plots, bool quiet) {
  const std::vector<double> periods = quick ? quick_accuracy_periods() : accuracy_periods();
  // Each law with the explicit and the implicit discretisation (docs/model.md §15.5).
  struct Series {
    ReachingLaw law;
    Discretization discretization;
  };
  const std::vector<Series> series = {{ReachingLaw::kNominal, Discretization::kExplicit},
                                      {ReachingLaw::kSuperTwisting, Discretization::kExplicit},
                                      {ReachingLaw::kNominal, Discretization::kImplicit},
                                      {ReachingLaw::kSuperTwisting, Discretization::kImplicit}};
  struct Job {
    Series series;
    double tau;
  };
  std::vector<Job> jobs;
  for (const Series& sr : series)
    for (const double tau : periods) jobs.push_back({sr, tau});
  check_output(out, overwrite);
  if (plots) check_output_folder(figures);
  if (!quiet)
    fmt::print("accuracy orders: {} runs (nominal and super_twisting with sign, explicit and implicit, sampled at "
               "tau = {}), t = 0 .. {:g} s\n",
               jobs.size(), fmt::join(periods, ", "), base.scenario.t_final);
  std::vector<AccuracyPoint> points(jobs.size());
  // Super-twisting's sampled schemes against its event-mode run as tau -> 0 (docs/event_mode.md §10).
  const RunResult event_run = simulate(event_reference_scenario(base.scenario));
  if (!event_run.status.ok())
    throw std::runtime_error("the event-mode reference of super_twisting ended early: " + event_run.status.text());
  Progress progress(jobs.size(), "tau", quiet);
  parallel_for(jobs.size(), threads, [&](std::size_t i) {
    const Series& sr = jobs[i].series;
    const Scenario sc = accuracy_scenario(base.scenario, sr.law, jobs[i].tau, sr.discretization);
    const RunResult run = simulate(sc, {.record_steps = true});
    points[i] = accuracy_point(jobs[i].tau, sc, run);
    if (sr.law == ReachingLaw::kSuperTwisting && run.status.ok())
      points[i].distance_to_event = position_distance(run, event_run);
    progress.done(fmt::format("{:g} s {}", jobs[i].tau, accuracy_label(sr.law, sr.discretization)), run);
  });

  ResultsFile file = create_results(out, overwrite);
  file.set_compression(compression);
  Attributes attrs = ensemble::program_file_attributes(base, "chattering_study");
  attrs.emplace_back("study.mode", std::string("accuracy_orders"));
  attrs.emplace_back("study.quick", static_cast<long>(quick));
  file.set_file_attributes(attrs);
  const Window w = default_window(base.scenario);
  std::string separator;
  for (std::size_t i = 0; i < periods.size(); ++i) separator += "---|";
  if (!quiet) {
    fmt::print("\nsteady-state amplitudes on [{:g}, {:g}] s (accepted steps), fitted slopes against tau:\n\n", w.t_a,
               w.t_b);
    fmt::print("| reaching law | quantity | slope | Levant | tau = {} |\n", fmt::join(periods, " | "));
    fmt::print("|---|---|---|---|{}\n", separator);
  }
  for (std::size_t l = 0; l < series.size(); ++l) {
    const std::vector<AccuracyPoint> pts(points.begin() + static_cast<long>(l * periods.size()),
                                         points.begin() + static_cast<long>((l + 1) * periods.size()));
    const AccuracyOrders o = fit_accuracy_orders(series[l].law, pts, series[l].discretization);
    const std::string label = accuracy_label(series[l].law, series[l].discretization);
    const auto row = [&](const char* what, const OrderFit& f, double theory, double AccuracyPoint::*m) {
      std::string values;
      for (const AccuracyPoint& p : pts) values += fmt::format(" {:.3e} |", p.*m);
      if (!quiet)
        fmt::print("| {} | {} | {:.3f} | {} |{}\n", label, what, f.order,
                   std::isnan(theory) ? std::string("-") : fmt::format("{:g}", theory), values);
    };
    row("max abs S_z", o.s_z, o.theory_s, &AccuracyPoint::s_z);
    row("max abs S_psi", o.s_psi, o.theory_s, &AccuracyPoint::s_psi);
    row("max abs S_z_dot", o.s_dot_z, o.theory_s_dot, &AccuracyPoint::s_dot_z);
    row("max abs S_psi_dot", o.s_dot_psi, o.theory_s_dot, &AccuracyPoint::s_dot_psi);
    const bool st = series[l].law == ReachingLaw::kSuperTwisting;
    if (st) row("max abs (p - p_event)", o.distance_to_event, kNaN, &AccuracyPoint::distance_to_event);
    Columns cols;
    const auto column = [&](const char* name, double AccuracyPoint::*m) {
      std::vector<double> v;
      for (const AccuracyPoint& p : pts) v.push_back(p.*m);
      cols.emplace_back(name, v);
    };
    column("tau", &AccuracyPoint::tau);
    column("S_z", &AccuracyPoint::s_z);
    column("S_psi", &AccuracyPoint::s_psi);
    column("S_z_dot", &AccuracyPoint::s_dot_z);
    column("S_psi_dot", &AccuracyPoint::s_dot_psi);
    if (st) column("distance_to_event", &AccuracyPoint::distance_to_event);
    Attributes extra;
    if (st)
      extra = {{"order_distance_to_event", o.distance_to_event.order},
               {"event_reference", std::string("rk45 rtol 1e-8 atol 1e-12")}};
    Attributes attributes = {{"order_S_z", o.s_z.order},
                        {"order_S_psi", o.s_psi.order},
                        {"order_S_z_dot", o.s_dot_z.order},
                        {"order_S_psi_dot", o.s_dot_psi.order},
                        {"r_squared", std::vector<double>{o.s_z.r_squared, o.s_psi.r_squared, o.s_dot_z.r_squared,
                                                          o.s_dot_psi.r_squared}},
                        {"theory_S", o.theory_s},
                        {"theory_S_dot", o.theory_s_dot},
                        {"window", std::vector<double>{w.t_a, w.t_b}},
                        {"integrator", std::string("rk45 rtol 1e-10 atol 1e-12")},
                        {"reaching_law", law_name(series[l].law)},
                        {"discretization", std::string(kDiscretizationNames[static_cast<int>(series[l].discretization)])}};
    attributes.insert(attributes.end(), extra.begin(), extra.end());
    file.write_columns("/accuracy_orders/" + label, cols, attributes);
  }
  if (!quiet)
    fmt::print(
        "\nslope: least-squares fit of log(max abs) against log(tau); Levant: the order of r-sliding under sampling, "
        "S ~ tau^r, S_dot ~ tau^(r-1) (r = 1: sign, r = 2: super-twisting).\n");
  file.commit();
  if (!quiet) fmt::print("wrote {}\n", out.string());
  if (plots && launch_plot("plot_chattering_study.py", {out.string(), "--out", figures}, quiet) == PlotOutcome::kFailed)
    return kExitRunFailed;
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "quadsim chattering_study: where the chattering comes from. A grid over reaching law x switching treatment "
      "(sign in the RHS, sign in event mode, sat and tanh boundary layers, a sampled controller) x integrator against "
      "tight references; cells in parallel, each within a step and a wall-time budget; HDF5, a Markdown table, heat "
      "maps and zoomed controls. --accuracy-orders measures Levant's accuracy orders under sampling instead."};
  const std::string default_out = "results/chattering_study.h5";
  CommonOptions common;
  common.out = default_out;
  std::vector<std::string> laws_arg, treatments_arg, integrators_arg;
  bool quick = false, orders = false;
  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  long max_steps = 0;
  double cell_budget = 120.0;
  OptionTexts texts;
  texts.set = "override one key for every run, e.g. --set scenario.t_final=10 (repeatable)";
  texts.out = "results file (default results/chattering_study.h5; missing folders are created)";
  texts.quiet = kStudyQuiet;
  add_common_options(app, common,
                     kConfigFile | kSet | kOut | kFigures | kOverwrite | kCompression | kNoPlots | kQuiet, texts);
  app.add_flag("--quick", quick,
               "a small grid (nominal, super_twisting; sign, sign_event, tanh_1e-2, sampled_1kHz, sampled_implicit_1kHz; rk45, "
               "rk4_h1e-3) on "
               "t = 0 .. 4 s with a 20000-step budget; with --accuracy-orders: tau = 1e-2, 3e-3, 1e-3");
  app.add_flag("--accuracy-orders", orders,
               "measure Levant's accuracy orders: max abs S and S_dot against the sampling period, explicit and implicit "
               "sign (docs/model.md §16.3)");
  app.add_option("--laws", laws_arg, "comma-separated reaching laws (default nominal,adaptive_integral,super_twisting)")
      ->delimiter(',');
  app.add_option("--treatments", treatments_arg,
                 "comma-separated treatments (default sign,sign_event,sat_1e-1,sat_1e-2,sat_1e-3,tanh_1e-1,tanh_1e-2,"
                 "tanh_1e-3,sampled_100Hz,sampled_1kHz,sampled_10kHz,sampled_implicit_100Hz,sampled_implicit_1kHz,"
                 "sampled_implicit_10kHz)")
      ->delimiter(',');
  app.add_option("--integrators", integrators_arg,
                 "comma-separated integrator settings (default cvode_bdf,cvode_adams,rk45,rk4_h1e-3,rk4_h1e-4)")
      ->delimiter(',');
  app.add_option("--threads", threads, "cells run at once (default: the available cores)")->check(positive_number());
  app.add_option("--max-steps", max_steps,
                 "accepted-step budget of every cell (default: the configuration's step budget, which the references keep; 20000 "
                 "with --quick)")
      ->check(positive_number());
  app.add_option("--cell-time-budget", cell_budget,
                 "wall-time budget of every cell and reference in s (default 120); beyond it the run ends with status "
                 "TIME_BUDGET")
      ->check(positive_number());
  return run_main(app, argc, argv, "chattering_study", [&] {
    Scenario start;
    if (quick && !orders) start.t_final = 4.0;
    const config::LoadedConfig base = config::load_config(common.config_file(), common.overrides, start);
    const std::filesystem::path out(common.out);
    const std::string figures = common.figures_folder().string();
    if (orders)
      return accuracy_orders(base, quick, threads, out, common.overwrite, common.compression, figures, !common.no_plots,
                             common.quiet);

    std::vector<ReachingLaw> laws = quick ? quick_laws() : default_laws();
    std::vector<Treatment> treatments = quick ? quick_treatments() : default_treatments();
    std::vector<IntegratorSetting> settings = quick ? quick_integrators() : default_integrators();
    if (!laws_arg.empty()) {
      laws.clear();
      for (const auto& n : laws_arg) laws.push_back(law_by_name(n));
    }
    if (!treatments_arg.empty()) {
      treatments.clear();
      for (const auto& n : treatments_arg) treatments.push_back(treatment_by_name(n));
    }
    if (!integrators_arg.empty()) {
      settings.clear();
      for (const auto& n : integrators_arg) settings.push_back(integrator_by_name(n));
    }
    // The cells' step budget; the references keep the configuration's.
    const long cell_steps = max_steps > 0 ? max_steps : (quick ? 20000 : step_budget(base.scenario));
    const Scenario& scenario = base.scenario;
    check_output(out, common.overwrite, common.config_file());
    if (!common.no_plots) check_output_folder(figures);

    // The references (one per law and reference treatment), then the cells.
    std::vector<ReferenceRun> references;
    std::map<std::string, std::size_t> reference_index;
    std::vector<Cell> cells;
    for (const ReachingLaw law : laws)
      for (const Treatment& t : treatments) {
        ReferenceRun ref = reference_for(scenario, law, t);
        const auto [it, fresh] = reference_index.emplace(ref.name, references.size());
        if (fresh) references.push_back(std::move(ref));
        for (const IntegratorSetting& s : settings) cells.push_back({law, t, s, it->second});
      }
    for (const Cell& c : cells) {
      Scenario sc = cell_scenario(scenario, c.law, c.treatment, c.setting);
      sc.integrator_options.max_steps = cell_steps;
      validate(sc);
      check_output_size(sc, /*record_steps=*/true);
    }
    if (!common.quiet) {
      fmt::print("chattering study: {} cells ({} laws x {} treatments x {} integrators) and {} references, t = 0 .. "
                 "{:g} s, {} threads\n",
                 cells.size(), laws.size(), treatments.size(), settings.size(), references.size(), scenario.t_final,
                 threads);
      std::fflush(stdout);
    }
    const RunOptions ref_options{.record_steps = false, .wall_time_budget_s = cell_budget};
    const RunOptions cell_options{.record_steps = true, .wall_time_budget_s = cell_budget};

    std::vector<RunResult> reference_runs(references.size());
    Progress ref_progress(references.size(), "reference", common.quiet);
    parallel_for(references.size(), threads, [&](std::size_t i) {
      reference_runs[i] = simulate(references[i].scenario, ref_options);
      ref_progress.done(references[i].name, reference_runs[i]);
    });

    std::vector<CellSummary> summaries(cells.size());
    std::vector<Zoom> zooms(cells.size());
    Progress progress(cells.size(), "cell", common.quiet);
    parallel_for(cells.size(), threads, [&](std::size_t i) {
      const Cell& c = cells[i];
      Scenario sc = cell_scenario(scenario, c.law, c.treatment, c.setting);
      sc.integrator_options.max_steps = cell_steps;
      const RunResult run = simulate(sc, cell_options);
      summaries[i] = summarize_cell(law_name(c.law), c.treatment.name, c.setting.name, references[c.reference].name, sc,
                                    run, &reference_runs[c.reference]);
      const Window w = default_window(sc);
      zooms[i] = zoom(run, {w.t_a, w.t_a + 0.05});
      progress.done(summaries[i].name(), run);
    });

    ResultsFile results = create_results(out, common.overwrite);
    results.set_compression(common.compression);
    Attributes attrs = ensemble::program_file_attributes(base, "chattering_study");
    attrs.emplace_back("study.mode", std::string("grid"));
    attrs.emplace_back("study.quick", static_cast<long>(quick));
    std::vector<std::string> law_names, treatment_names, setting_names;
    for (const ReachingLaw l : laws) law_names.push_back(law_name(l));
    for (const Treatment& t : treatments) treatment_names.push_back(t.name);
    for (const IntegratorSetting& s : settings) setting_names.push_back(s.name);
    attrs.emplace_back("study.laws", join(law_names));
    attrs.emplace_back("study.treatments", join(treatment_names));
    attrs.emplace_back("study.integrators", join(setting_names));
    attrs.emplace_back("study.max_steps", cell_steps);
    attrs.emplace_back("study.reference_max_steps", step_budget(scenario));
    attrs.emplace_back("study.cell_time_budget_s", cell_budget);
    attrs.emplace_back("study.reference_rtol", kReferenceRtol);
    attrs.emplace_back("study.reference_atol", kReferenceAtol);
    const Window w = default_window(scenario);
    attrs.emplace_back("study.window", std::vector<double>{w.t_a, w.t_b});
    attrs.emplace_back("study.zoom_window", std::vector<double>{w.t_a, w.t_a + 0.05});
    results.set_file_attributes(attrs);
    write_summary(results, summaries);
    {
      Columns cols;
      std::vector<std::string> names, law_col, treatment_col, integrator_col, status;
      std::vector<long> codes, steps, rhs;
      std::vector<double> t_reached, wall;
      for (std::size_t i = 0; i < references.size(); ++i) {
        names.push_back(references[i].name);
        law_col.push_back(law_name(references[i].scenario.controller.reaching_law));
        treatment_col.push_back(references[i].treatment);
        integrator_col.push_back(references[i].scenario.integrator);
        status.push_back(reference_runs[i].status.text());
        codes.push_back(static_cast<long>(reference_runs[i].status.code));
        t_reached.push_back(reference_runs[i].status.t_reached);
        steps.push_back(reference_runs[i].stats.steps);
        rhs.push_back(reference_runs[i].stats.rhs_evals);
        wall.push_back(reference_runs[i].stats.wall_time_s);
      }
      cols = {{"name", names},           {"reaching_law", law_col}, {"treatment", treatment_col},
              {"integrator", integrator_col}, {"status", status},       {"status_code", codes},
              {"t_reached", t_reached},  {"steps", steps},          {"rhs_evals", rhs},
              {"wall_time_s", wall}};
      results.write_columns("/references", cols, {{"rtol", kReferenceRtol}, {"atol", kReferenceAtol}});
    }
    for (std::size_t i = 0; i < cells.size(); ++i)
      write_zoom(results, "/zoom/" + summaries[i].law + "/" + summaries[i].treatment + "/" + summaries[i].integrator,
                 zooms[i]);
    results.commit();
    if (!common.quiet) {
      print_markdown(summaries);
      fmt::print("\nwrote {} (/summary, /references, /zoom/<law>/<treatment>/<integrator>)\n", out.string());
    }
    if (!common.no_plots &&
        launch_plot("plot_chattering_study.py", {out.string(), "--out", figures}, common.quiet) == PlotOutcome::kFailed)
      return kExitRunFailed;
    return kExitOk;
  });
}
