#pragma once
// What every process of a sweep shares (docs/sweeps.md): the specification, the summary
// table's columns, and the function that turns a run index into a row.

#include <cstdint>
#include <string>

#include "engine/simulation.hpp"
#include "config/sweep.hpp"
#include "io/hdf5_file.hpp"
#include "io/summary_table.hpp"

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

// Expands, simulates and summarises run `index`. Never throws for a run that fails: an
// exception inside the run becomes a row with status SOLVER_FAILURE.
SummaryRow compute_row(const SweepJob& job, long index);

// The same run's full result, for the runs whose trajectories are kept.
RunResult simulate_run(const SweepJob& job, long index, Scenario* scenario = nullptr);

// The position in SummaryRow::numbers of a numeric column.
std::size_t number_slot(const SweepJob& job, const std::string& column);

// Root attributes of the sweep's files; `sweep.state` is "running" in the partial file,
// "complete" in the final one.
Attributes sweep_file_attributes(const SweepJob& job, bool complete);

// "run_000042": the group name under /runs of a kept trajectory (zero-padded to the
// width of the largest index).
std::string run_group_name(const SweepJob& job, long index);

}  // namespace quadsim::ensemble
