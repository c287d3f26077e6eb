// sweep: many runs of one specification (docs/sweeps.md): grid axes x random draws,
// one summary row per run in one HDF5 file, in parallel on threads (and MPI ranks when
// started by mpirun), resumable.
//   sweep SWEEP.toml [--set k=v]... --out FILE.h5 [--threads N] [--resume | --overwrite]
//         [--csv FILE.csv] [--quiet]
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <iostream>
#include <thread>

#include "experiments/common/reporting.hpp"
#include "config/sweep.hpp"
#include "experiments/sweep/runner.hpp"
#include "experiments/sweep/sweep_job.hpp"
#ifdef QUADSIM_WITH_MPI
#include "experiments/sweep/mpi_workers.hpp"
#endif

using namespace quadsim;
using namespace quadsim::cli;

int main(int argc, char** argv) {
#ifdef QUADSIM_WITH_MPI
  MpiSession mpi(argc, argv);
#endif
  CLI::App app{"quadsim sweep: grid and Monte Carlo sweeps of a scenario, one summary row per run in one HDF5 file"};
  std::string spec_path, out_path, csv_path;
  std::vector<std::string> overrides;
  int threads = 0;
  bool resume = false, overwrite = false, quiet = false;
  app.add_option("spec", spec_path, "sweep specification: a configuration plus a [sweep] table (docs/sweeps.md)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--set", overrides, "override one configuration key of the base scenario (repeatable)")
      ->take_all()
      ->allow_extra_args(false);
  app.add_option("--out", out_path, "results file (HDF5)")->required();
  app.add_option("--threads", threads, "worker threads (default: every core; under mpirun: the cores per rank)");
  app.add_flag("--resume", resume, "continue the sweep in --out, skipping the runs it holds (a new sweep if absent)");
  app.add_flag("--overwrite", overwrite, "replace an existing --out");
  app.add_option("--csv", csv_path, "also write the summary table as CSV when the sweep is complete");
  app.add_flag("-q,--quiet", quiet, "print nothing but errors (no progress)");

#ifdef QUADSIM_WITH_MPI
  // Only rank 0 reads the command line and the specification; the others get the
  // specification from it and compute what it hands out.
  if (mpi.size() > 1 && mpi.rank() != 0) return mpi.serve_rank();
#endif
  const int code = run_main(app, argc, argv, "sweep", [&] {
    SweepOptions options;
    options.out = out_path;
    if (!csv_path.empty()) options.csv = csv_path;
    options.resume = resume;
    options.overwrite = overwrite;
    options.quiet = quiet;
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
#ifdef QUADSIM_WITH_MPI
    options.threads = threads != 0 ? threads : std::max(1, cores / mpi.ranks_on_this_node());
#else
    options.threads = threads != 0 ? threads : cores;
#endif
    check_output(options);
    const SweepJob job = make_sweep_job(config::load_sweep_file(spec_path, overrides));
    install_stop_handlers();
#ifdef QUADSIM_WITH_MPI
    if (mpi.size() > 1) {
      mpi.start(job, threads);
      MpiWorkers remote(mpi, options.threads);
      return run_sweep(job, options, &remote);
    }
#endif
    return run_sweep(job, options);
  });
#ifdef QUADSIM_WITH_MPI
  mpi.cancel(code);  // the other ranks end with the same code if they never started
#endif
  return code;
}
