// ivp_testset: every standard IVP test problem (integrators/testset) x every
// integrator, over a range of tolerances (rk4: a sequence of fixed steps). Prints a
// table as it goes and writes it to HDF5:
//
//   /problems/<problem>/<integrator>/{rtol, h, scd, mescd, rhs_evals, jacobian_evals,
//                                     steps, rejected_steps, wall_time_s, status}
//   (1-D, one entry per run; rtol is NaN for rk4, h is NaN for adaptive methods;
//    problems with documented roots also get root_digits and roots_found, the
//    number of roots recorded in the one run to t_end)
//   /problems/<problem> attributes: description, source, stiff, t0, t_end, y0,
//   reference, atol_per_rtol, initial_time_scale
//   file attributes: the standard ones (the selection of problems, integrators and
//   tolerances as the configuration text), program, command_line, max_steps
//
// through ResultsFile (engine/results_file.hpp), then draws work-precision plots with
// scripts/plot_ivp_testset.py.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "quadsim/experiments/common/allocator.hpp"
#include "quadsim/experiments/common/interrupts.hpp"
#include "quadsim/experiments/common/options.hpp"
#include "quadsim/experiments/common/plotting.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/output_path.hpp"
#include "quadsim/io/provenance.hpp"
#include "quadsim/integrators/testset/problems.hpp"

namespace {

namespace fs = std::filesystem;
using quadsim::testset::TestProblem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A command-line value that is not acceptable: one line on stderr, exit code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// ---- the runs ---------------------------------------------------------------

struct RunRecord {
  double rtol = kNaN;  // adaptive methods
  double h = kNaN;     // rk4 (s)
  std::string status;
  double scd = kNaN;
  double mescd = kNaN;
  long rhs_evals = 0;
  long jacobian_evals = 0;
  long steps = 0;
  long rejected_steps = 0;
  double wall_time_s = 0.0;
  double root_digits = kNaN;  // -log10(max relative error of the documented root times)
  long roots_found = 0;
  std::vector<double> y_end;  // the computed state at t_end (NaN for a failed run)
};

// Digits to which the recorded roots agree with the documented ones (NaN if their
// number or root functions differ).
double root_digits(const TestProblem& problem, const quadsim::testset::SolveResult& run) {
  if (run.root_times.size() != problem.roots.size()) return kNaN;
  double max_error = 0.0;
  for (std::size_t k = 0; k < problem.roots.size(); ++k) {
    const auto& documented = problem.roots[k];
    if (run.roots_found[k].at(documented.function) != documented.direction) return kNaN;
    max_error = std::max(max_error, std::abs(run.root_times[k] - documented.t) / documented.t);
  }
  return -std::log10(std::max(max_error, 1e-16));
}

RunRecord run_one(const TestProblem& problem, std::string_view integrator, double rtol, double h,
                  long max_steps) {
  quadsim::IntegratorOptions options;
  options.max_steps = max_steps;
  if (std::isnan(h)) {
    options.rtol = rtol;
  } else {
    options.h = h;
    options.rtol = 1e-6;  // unused by rk4; keeps atol = atol_per_rtol * rtol valid
  }
  quadsim::testset::SolveResult run = quadsim::testset::solve(problem, integrator, options);
  // Wall time: the fastest of a few repeats for runs under 50 ms (timer and cache noise
  // would dominate a single one); the runs are deterministic, so only the time differs.
  double wall_time_s = run.wall_time_s;
  for (int repeat = 1; repeat < 10 && wall_time_s * repeat < 0.05; ++repeat) {
    wall_time_s = std::min(wall_time_s, quadsim::testset::solve(problem, integrator, options).wall_time_s);
  }
  run.wall_time_s = wall_time_s;

  RunRecord record;
  record.rtol = rtol;
  record.h = h;
  record.status = run.status_text();
  if (run.ok()) {
    const auto accuracy = quadsim::testset::accuracy(problem, run.y_end, options.rtol);
    record.scd = accuracy.scd;
    record.mescd = std::isnan(h) ? accuracy.mescd : kNaN;
  }
  record.rhs_evals = run.stats.rhs_evals;
  record.jacobian_evals = run.stats.jacobian_evals;
  record.steps = run.stats.steps;
  record.rejected_steps = run.ok() ? run.stats.rejected_steps : -1;
  record.wall_time_s = run.wall_time_s;
  record.roots_found = static_cast<long>(run.root_times.size());
  record.y_end = run.ok() ? run.y_end : std::vector<double>(problem.y0.size(), kNaN);
  if (!problem.roots.empty() && run.ok()) record.root_digits = root_digits(problem, run);
  return record;
}

// ---- the results file -------------------------------------------------------

using Results = std::map<const TestProblem*, std::map<std::string, std::vector<RunRecord>>>;

// One 1-D column of a RunRecord member over the runs.
template <typename T>
std::vector<T> column(const std::vector<RunRecord>& runs, T RunRecord::*member) {
  std::vector<T> values;
  values.reserve(runs.size());
  for (const RunRecord& r : runs) values.push_back(r.*member);
  return values;
}

quadsim::Columns run_columns(const TestProblem& problem, const std::vector<RunRecord>& runs) {
  quadsim::Columns columns = {
      {"rtol", column(runs, &RunRecord::rtol)},
      {"h", column(runs, &RunRecord::h)},
      {"scd", column(runs, &RunRecord::scd)},
      {"mescd", column(runs, &RunRecord::mescd)},
      {"rhs_evals", column(runs, &RunRecord::rhs_evals)},
      {"jacobian_evals", column(runs, &RunRecord::jacobian_evals)},
      {"steps", column(runs, &RunRecord::steps)},
      {"rejected_steps", column(runs, &RunRecord::rejected_steps)},
      {"wall_time_s", column(runs, &RunRecord::wall_time_s)},
      {"status", column(runs, &RunRecord::status)},
  };
  if (!problem.roots.empty()) {
    columns.emplace_back("root_digits", column(runs, &RunRecord::root_digits));
    columns.emplace_back("roots_found", column(runs, &RunRecord::roots_found));
  }
  return columns;
}

quadsim::Attributes problem_attributes(const TestProblem& problem) {
  return {{"description", problem.description},
          {"source", problem.source},
          {"stiff", static_cast<long>(problem.stiff)},
          {"t0", problem.t0},
          {"t_end", problem.t_end},
          {"y0", problem.y0},
          {"reference", problem.reference},
          {"atol_per_rtol", problem.atol_per_rtol},
          {"initial_time_scale", problem.initial_time_scale}};
}

// Writes the file at path (temporary file, then an atomic rename; missing folders are
// created).
void write_results(const fs::path& path, bool overwrite, const Results& results, const std::string& configuration,
                   long max_steps, const std::string& command_line) {
  quadsim::create_output_folders(path);
  quadsim::ResultsFile file = quadsim::ResultsFile::create(path, overwrite);
  quadsim::Attributes file_attributes = quadsim::standard_file_attributes(configuration);
  file_attributes.emplace_back("program", std::string("ivp_testset"));
  file_attributes.emplace_back("command_line", command_line);
  file_attributes.emplace_back("max_steps", max_steps);
  file.set_file_attributes(file_attributes);
  for (const auto& [problem, by_integrator] : results) {
    const std::string problem_group = "/problems/" + problem->name;
    file.write_columns(problem_group, {}, problem_attributes(*problem));
    for (const auto& [integrator, runs] : by_integrator) {
      const std::string group = problem_group + "/" + integrator;
      file.write_columns(group, run_columns(*problem, runs), {});
      // Each run's end state beside the problem's reference (its `reference` attribute).
      std::vector<double> end_states;
      for (const RunRecord& r : runs) end_states.insert(end_states.end(), r.y_end.begin(), r.y_end.end());
      std::vector<std::string> names;
      for (std::size_t i = 0; i < problem->y0.size(); ++i) names.push_back(fmt::format("y{}", i + 1));
      file.write_doubles(group + "/end_state", end_states, {runs.size(), problem->y0.size()},
                         {{"columns", quadsim::join_names(names, group)}});
    }
  }
  file.commit();
}

// The selection that shaped the runs, as TOML: the file's configuration text.
std::string selection_text(const std::vector<const TestProblem*>& problems,
                           const std::vector<std::string>& integrators, const std::vector<double>& rtols,
                           int rk4_k_min, int rk4_k_max, long max_steps, const std::string& command_line) {
  std::vector<std::string> problem_names, integrator_names;
  for (const TestProblem* p : problems) problem_names.push_back(fmt::format("\"{}\"", p->name));
  for (const std::string& i : integrators) integrator_names.push_back(fmt::format("\"{}\"", i));
  return fmt::format(
      "# {}\n"
      "problems = [{}]\n"
      "integrators = [{}]\n"
      "rtols = [{}]  # adaptive methods; atol = atol_per_rtol * rtol of each problem\n"
      "rk4_k_min = {}  # rk4: h = (t_end - t0) / 2^k, k = rk4_k_min .. rk4_k_max\n"
      "rk4_k_max = {}\n"
      "max_steps = {}\n",
      command_line, fmt::join(problem_names, ", "), fmt::join(integrator_names, ", "), fmt::join(rtols, ", "),
      rk4_k_min, rk4_k_max, max_steps);
}

// ---- plots ----------------------------------------------------------------------

void draw_plots(const fs::path& h5_file, const fs::path& plot_dir, bool quiet) {
  const quadsim::cli::PlotOutcome outcome =
      quadsim::cli::launch_plot("plot_ivp_testset.py", {h5_file.string(), "--out", plot_dir.string()}, quiet);
  if (outcome == quadsim::cli::PlotOutcome::kDrawn && !quiet) fmt::print("plots: {}\n", plot_dir.string());
}

// ---- main -------------------------------------------------------------------------

std::string format_status(const std::string& status) {
  return status.substr(0, status.find(':'));  // the flag; the message goes to HDF5
}

std::string format_or_dash(double value, const char* format) {
  return std::isnan(value) ? std::string("-") : fmt::format(fmt::runtime(format), value);
}

std::string format_count(long value) { return value < 0 ? std::string("-") : std::to_string(value); }

int run(int argc, char** argv) {
  CLI::App app{"Standard IVP test problems (Test Set for IVP Solvers, HNW I, SUNDIALS) x every "
               "integrator: significant correct digits against work, as a table and HDF5."};
  std::string problem_name;
  std::string integrator_name;
  std::optional<double> rtol_option;
  quadsim::cli::CommonOptions common;
  common.out = "results/ivp_testset.h5";
  long max_steps = 600'000;  // rk4 on arenstorf needs 2^19 steps for 6 digits
  int rk4_k_min = 6;
  int rk4_k_max = 19;
  app.add_option("--problem", problem_name, "one problem: " + quadsim::testset::problem_names());
  app.add_option("--integrator", integrator_name, "one integrator: cvode_bdf, cvode_adams, rk45, rk4");
  app.add_option("--rtol", rtol_option, "one relative tolerance (default 1e-4, 1e-5 .. 1e-10); rk4 ignores it");
  quadsim::cli::OptionTexts texts;
  texts.out = "HDF5 output file (default results/ivp_testset.h5; missing folders are created)";
  texts.overwrite = "replace an existing output file";
  texts.no_plots = "do not draw the work-precision plots";
  texts.quiet = quadsim::cli::kStudyQuiet;
  using namespace quadsim::cli;
  add_common_options(app, common, kOut | kOverwrite | kNoPlots | kQuiet, texts);
  app.add_option("--max-steps", max_steps, "step budget of one run (explicit methods on stiff problems exhaust it)")
      ->capture_default_str();
  app.add_option("--rk4-k-min", rk4_k_min, "rk4 steps h = (t_end - t0) / 2^k from this k")->capture_default_str();
  app.add_option("--rk4-k-max", rk4_k_max, "... to this k")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    throw UsageError(e.what());
  }

  std::vector<const TestProblem*> problems = quadsim::testset::all_problems();
  if (!problem_name.empty()) {
    const TestProblem* p = quadsim::testset::find_problem(problem_name);
    if (p == nullptr) {
      throw UsageError("--problem '" + problem_name + "': expected one of " + quadsim::testset::problem_names());
    }
    problems = {p};
  }
  std::vector<std::string> integrators;
  for (const quadsim::IntegratorInfo& info : quadsim::integrator_registry()) integrators.emplace_back(info.name);
  if (!integrator_name.empty()) {
    try {
      quadsim::make_integrator(integrator_name, quadsim::IntegratorOptions{});
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--integrator: ") + e.what());
    }
    integrators = {integrator_name};
  }
  std::vector<double> rtols = {1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10};
  if (rtol_option) {
    if (!(std::isfinite(*rtol_option) && *rtol_option > 0.0)) {
      throw UsageError(fmt::format("--rtol {}: expected a finite value > 0", *rtol_option));
    }
    rtols = {*rtol_option};
  }
  if (max_steps <= 0) throw UsageError(fmt::format("--max-steps {}: expected an integer > 0", max_steps));
  if (!(0 <= rk4_k_min && rk4_k_min <= rk4_k_max && rk4_k_max <= 40)) {
    throw UsageError(fmt::format("--rk4-k-min {} --rk4-k-max {}: expected 0 <= min <= max <= 40", rk4_k_min,
                                 rk4_k_max));
  }

  const fs::path out_path(common.out);
  const fs::path plot_dir = quadsim::folder_of(out_path) / out_path.stem();
  try {  // before any run
    quadsim::check_output_file(out_path, common.overwrite, /*create_folders=*/true);
    if (!common.no_plots) quadsim::check_output_folder(plot_dir);
  } catch (const quadsim::ResultsFileError& e) {
    throw UsageError(std::string("--out: ") + e.what());
  }

  std::string command_line;
  for (int i = 0; i < argc; ++i) command_line += (i ? " " : "") + std::string(argv[i]);
  const std::string configuration =
      selection_text(problems, integrators, rtols, rk4_k_min, rk4_k_max, max_steps, command_line);

  const auto start = std::chrono::steady_clock::now();
  const std::string header = fmt::format("{:<10} {:<11} {:>9} {:>9} {:<16} {:>6} {:>6} {:>9} {:>6} {:>8} {:>9}",
                                         "problem", "integrator", "rtol", "h", "status", "scd", "mescd",
                                         "rhs", "jac", "steps", "wall_s");
  if (!common.quiet) {
    fmt::print("{}\n{}\n", header, std::string(header.size(), '-'));
    std::fflush(stdout);
  }

  Results results;
  for (const TestProblem* problem : problems) {
    for (const std::string& integrator : integrators) {
      std::vector<std::pair<double, double>> settings;  // (rtol, h)
      if (!quadsim::integrator_info(integrator).adaptive) {
        for (int k = rk4_k_min; k <= rk4_k_max; ++k) {
          settings.emplace_back(kNaN, (problem->t_end - problem->t0) / std::ldexp(1.0, k));
        }
      } else {
        for (double rtol : rtols) settings.emplace_back(rtol, kNaN);
      }
      for (const auto& [rtol, h] : settings) {
        const RunRecord r = run_one(*problem, integrator, rtol, h, max_steps);
        results[problem][integrator].push_back(r);
        if (common.quiet) continue;
        fmt::print("{:<10} {:<11} {:>9} {:>9} {:<16} {:>6} {:>6} {:>9} {:>6} {:>8} {:>9.3g}\n", problem->name,
                   integrator, format_or_dash(r.rtol, "{:.1e}"), format_or_dash(r.h, "{:.2e}"),
                   format_status(r.status), format_or_dash(r.scd, "{:.2f}"), format_or_dash(r.mescd, "{:.2f}"),
                   r.rhs_evals, r.jacobian_evals, format_count(r.steps), r.wall_time_s);
        std::fflush(stdout);
      }
    }
  }
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;

  write_results(out_path, common.overwrite, results, configuration, max_steps, command_line);
  if (!common.quiet)
    fmt::print("\n{} runs in {:.1f} s; results: {}\n", [&] {
      std::size_t n = 0;
      for (const auto& [p, m] : results)
        for (const auto& [i, runs] : m) n += runs.size();
      return n;
    }(), elapsed.count(), out_path.string());
  if (!common.no_plots) draw_plots(out_path, plot_dir, common.quiet);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  quadsim::cli::keep_freed_memory();
  quadsim::cli::prefault_heap(quadsim::cli::kPrefaultBytes);
  quadsim::cli::install_interrupt_handlers("ivp_testset");
  try {
    return run(argc, argv);
  } catch (const UsageError& e) {
    fmt::print(stderr, "ivp_testset: {}\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {  // bad configuration (IntegratorOptions)
    fmt::print(stderr, "ivp_testset: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "ivp_testset: {}\n", e.what());
    return 1;
  }
}
