#pragma once
// What every process of a sweep shares (docs/sweeps.md): the specification, the summary
// table's columns, and the function that turns a run index into a row.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "quadsim/engine/simulation.hpp"
#include "quadsim/config/sweep.hpp"
#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/summary_table.hpp"

namespace quadsim::ensemble {

struct SweepJob {
  config::SweepConfig config;
  SummarySchema schema;
  SummaryLayout layout;     // of schema: rows are filled by column name
  std::string axes_text;    // describe_axes(spec)
  std::string fingerprint;  // identifies the rows this specification produces (for --resume)
};

// Builds the columns (docs/results_format.md §7.1) and the fingerprint.
SweepJob make_sweep_job(config::SweepConfig config);

// A run whose trajectory the sweep keeps (sweep.save_trajectories): the very run that
// made its row.
struct KeptRun {
  Scenario scenario;
  RunResult result;
};

struct ComputedRow {
  long index = 0;
  SummaryRow row;
  std::shared_ptr<const KeptRun> kept;  // set when the sweep keeps this run's trajectory
};

// Expands, simulates and summarises run `index`. A run the sweep cannot keep records its
// metrics window only (RunOptions::window_only); one it may keep records everything, and
// comes with its row when kept. Never throws for a run that fails: an exception inside
// the run becomes a row with status SOLVER_FAILURE.
ComputedRow compute_row(const SweepJob& job, long index);

// The same run's full result, integrated again: for a kept run whose file is missing (a
// sweep resumed from a file of an earlier version).
RunResult simulate_run(const SweepJob& job, long index, Scenario* scenario = nullptr);

// Where kept runs wait for the final file: one results file per run,
// "<run group name>.h5", in a hidden folder beside the results file (".NAME.kept"),
// each written (atomically) before its row goes to the partial file, so that a row in
// the file means its trajectory is on disk; removed once the final file is committed.
// Under MPI every rank writes the runs it made: the folder must be on a file system they
// share.
std::filesystem::path kept_runs_folder(const std::filesystem::path& out);
std::filesystem::path kept_run_file(const SweepJob& job, const std::filesystem::path& out, long index);
void write_kept_run(const SweepJob& job, const std::filesystem::path& out, long index, const KeptRun& run);

// The position in SummaryRow::numbers of a numeric column.
std::size_t number_slot(const SweepJob& job, const std::string& column);

// Root attributes of the sweep's files; `sweep.state` is "running" in the partial file,
// "complete" in the final one.
Attributes sweep_file_attributes(const SweepJob& job, bool complete);

// "run_000042": the group name under /runs of a kept trajectory (zero-padded to the
// width of the largest index).
std::string run_group_name(const SweepJob& job, long index);

}  // namespace quadsim::ensemble
