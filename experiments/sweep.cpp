// sweep: many runs of one specification (docs/sweeps.md): grid axes x random draws,
// one summary row per run in one HDF5 file, in parallel on threads (and MPI ranks when
// started by mpirun), resumable.
//   sweep SWEEP.toml [--set k=v]... --out FILE.h5 [--threads N] [--resume | --overwrite]
//         [--csv FILE.csv] [--quiet]
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <optional>
#include <fmt/format.h>

#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

#include "quadsim/experiments/common/options.hpp"
#include "quadsim/experiments/common/reporting.hpp"
#include "quadsim/config/sweep.hpp"
#include "quadsim/ensemble/runner.hpp"
#include "quadsim/ensemble/sweep_job.hpp"
#ifdef QUADSIM_WITH_MPI
#include "quadsim/experiments/sweep/mpi_workers.hpp"
#endif

using namespace quadsim;
using namespace quadsim::cli;
using namespace quadsim::ensemble;

namespace {

// SIGINT, SIGTERM and SIGHUP stop the sweep (docs/sweeps.md §6): the handler records the signal,
// the runner polls it (SweepHooks::stop_requested), keeps every finished row and stops;
// the program then says so and exits with 128 + the signal (130, 143, 129).
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int signal) { g_stop_signal = signal; }

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGHUP, &action, nullptr);  // a closed terminal or ssh session: as SIGTERM
}

// The runner's text to stdout and stderr, its stop to the signals.
SweepHooks binary_hooks() {
  SweepHooks hooks;
  hooks.stop_requested = [] { return g_stop_signal != 0; };
  hooks.write = [](const std::string& text) { std::cout << text << std::flush; };
  hooks.write_error = [](const std::string& text) { std::cerr << text << std::flush; };
  hooks.terminal = ::isatty(STDERR_FILENO) == 1;
  return hooks;
}

}  // namespace

int main(int argc, char** argv) {
#ifdef QUADSIM_WITH_MPI
  MpiSession mpi(argc, argv);
#endif
  CLI::App app{"quadsim sweep: grid and Monte Carlo sweeps of a scenario, one summary row per run in one HDF5 file"};
  std::string spec_path, csv_path;
  CommonOptions common;
  int threads = 0;
  bool resume = false;
  app.add_option("spec", spec_path, "sweep specification: a configuration plus a [sweep] table (docs/sweeps.md)")
      ->required()
      ->check(CLI::ExistingFile);
  OptionTexts texts;
  texts.set = "override one configuration key of the base scenario (repeatable)";
  texts.out = "results file (HDF5)";
  texts.overwrite = "replace an existing --out";
  texts.quiet = "print nothing but errors (no progress)";
  add_common_options(app, common, kSet | kOutRequired, texts);
  app.add_option("--threads", threads, "worker threads (default: every core; under mpirun: the cores per rank)");
  app.add_flag("--resume", resume, "continue the sweep in --out, skipping the runs it holds (a new sweep if absent)");
  app.add_option("--csv", csv_path, "also write the summary table as CSV when the sweep is complete");
  add_common_options(app, common, kOverwrite | kQuiet, texts);
#ifdef QUADSIM_WITH_MPI
  // mpirun refuses root before it starts any rank: the binary cannot say it then.
  app.footer(
      "Across MPI ranks: mpirun -np N sweep SWEEP.toml --out FILE.h5 (docs/sweeps.md §5).\n"
      "As root, Open MPI's mpirun also wants --allow-run-as-root (it refuses to start otherwise);\n"
      "with more ranks than cores, --oversubscribe.");
#else
  app.footer("Built without MPI (CMake found none): the runs are shared among threads only (docs/sweeps.md §5).");
#endif

#ifdef QUADSIM_WITH_MPI
  // Only rank 0 reads the command line and the specification; the others get the
  // specification from it and compute what it hands out.
  if (mpi.size() > 1 && mpi.rank() != 0) return mpi.serve_rank();
#endif
  const int code = run_main(app, argc, argv, "sweep", [&] {
    SweepOptions options;
    options.out = common.out;
    options.specification = spec_path;
    if (!csv_path.empty()) options.csv = csv_path;
    options.resume = resume;
    options.overwrite = common.overwrite;
    options.quiet = common.quiet;
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
#ifdef QUADSIM_WITH_MPI
    options.threads = threads != 0 ? threads : std::max(1, cores / mpi.ranks_on_this_node());
#else
    options.threads = threads != 0 ? threads : cores;
#endif
    check_output(options);
    // Millions of runs take seconds to check: a line a second, as the runs' progress.
    const CheckProgress checking = [&](long checked, long total) {
      if (common.quiet) return;
      std::cerr << fmt::format("sweep: checking the runs' configurations: {} of {} ({:.0f} %)\n", checked, total,
                               100.0 * static_cast<double>(checked) / static_cast<double>(total));
    };
    const SweepJob job = make_sweep_job(config::load_sweep_file(spec_path, common.overrides, checking));
    install_stop_handlers();
    const SweepHooks hooks = binary_hooks();
    options.hooks = &hooks;
    RemoteWorkers* remote = nullptr;
#ifdef QUADSIM_WITH_MPI
    std::optional<MpiWorkers> mpi_workers;
    if (mpi.size() > 1) {
      mpi.start(job, threads, options.out);
      remote = &mpi_workers.emplace(mpi, options.threads);
    }
#endif
    try {
      return run_sweep(job, options, remote);
    } catch (const SweepInterrupted& stop) {
      const int signal = g_stop_signal;
      const char* name = signal == SIGINT ? "SIGINT" : signal == SIGHUP ? "SIGHUP" : "SIGTERM";
      if (stop.finalizing)
        std::cerr << fmt::format("sweep: stopped by {} while keeping trajectories; every row is in {}: run the same "
                                 "command with --resume to finish it\n",
                                 name, options.out.string());
      else
        std::cerr << fmt::format("sweep: stopped by {} after {} of {} runs; {} keeps them: run the same command "
                                 "with --resume to continue\n",
                                 name, stop.done, stop.total, options.out.string());
      std::fflush(nullptr);
      // The other ranks were stopped with this one and have finished (run_sweep): all
      // end normally, and mpirun exits with this code.
      return 128 + signal;
    } catch (const std::exception& e) {
      // After the runs were handed out the other ranks wait for rank 0: they end with
      // its exit code (run_main's: 1 for a failed write, 2 for bad input). Before, run_sweep
      // has released them and they have finished: rank 0 ends as without MPI.
      if (remote == nullptr || remote->finished()) throw;
      const bool io_failure = dynamic_cast<const ResultsIoError*>(&e) != nullptr;
      const bool bad_input = !io_failure && (dynamic_cast<const ResultsFileError*>(&e) != nullptr ||
                                             dynamic_cast<const ConfigError*>(&e) != nullptr);
      std::cerr << "sweep: " << e.what() << "\n";
      std::fflush(nullptr);
      remote->abort(bad_input ? kExitBadInput : kExitRunFailed);
      return kExitRunFailed;  // not reached
    }
  });
#ifdef QUADSIM_WITH_MPI
  mpi.cancel(code);  // the other ranks end with the same code if they never started
#endif
  return code;
}
