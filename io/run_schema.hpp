#pragma once
// The results layout of one run (docs/results_format.md §2-§4): /runs/<run_name> with
// its datasets and attributes, written from and read back into a RunResult.

#include <filesystem>
#include <string>

#include "quadsim/engine/simulation.hpp"
#include "quadsim/io/hdf5_file.hpp"

namespace quadsim {

// The tables of a run group by dataset name (docs/results_format.md §2): on the output
// grid (rows: `t`) and on the accepted steps (under `steps/`, rows: `steps/t`).
struct RunTableField {
  const char* name;
  Table RunResult::*table;
};
inline constexpr RunTableField kGridTables[] = {{"state", &RunResult::state},     {"aux_state", &RunResult::aux_state},
                                                {"control", &RunResult::control}, {"surface", &RunResult::surface},
                                                {"gain", &RunResult::gain},       {"reference", &RunResult::reference}};
inline constexpr RunTableField kStepTables[] = {{"control", &RunResult::step_control},
                                                {"surface", &RunResult::step_surface},
                                                {"surface_rate", &RunResult::step_surface_rate}};

// The columns and units of the datasets that are no Table of a RunResult: `t` and
// `steps/t` (t, s), and `events` (time, channel, kind; s and no unit for the codes).
// The Tables carry their own (engine/simulation.cpp records them with their units).
const Table& time_columns();
const Table& event_columns();
// The other attributes of `events`: kind_codes and channel_codes (docs/results_format.md §3).
const Attributes& event_code_attributes();

// The coordinates of a table's dataset NAME (docs/results_format.md §8): the dimension
// of its columns, NAME_column (a dimension scale holding the column names), and
// NAME_unit (the unit of each column, along NAME_column; written when the table has
// units). The rows of `events` are the dimension `event` (the row index).
std::string column_dimension(const std::string& table);
std::string unit_coordinate(const std::string& table);
inline constexpr const char* kEventDimension = "event";

// Writes group /runs/<run_name> (throws if it exists or the name contains '/').
// Run-group attributes: run_attributes, then `status` (text), `status_code`,
// `t_reached` and every IntegratorStats field under its member name (these replace
// caller attributes of the same name). `events` is written iff write_events (event
// mode), even when the run has none; steps/* iff the run has accepted-step
// recordings (run.step_t not empty), steps/surface_rate among them when recorded.
// `samples` is the number of controller samples (0 unless sampled).
void write_run(ResultsFile& file, const std::string& run_name, const RunResult& run, const Attributes& run_attributes,
               bool write_events = false);

// A run's group name: non-empty well-formed UTF-8, no '/', NUL or other control
// character, not "." or "..". Throws ResultsFileError otherwise (the writers check it
// before they write anything).
void check_run_name(const std::string& run_name);

// Writes one run as it is recorded (a RunSink for simulate(): streamed results). The
// datasets are extendible and grow by chunks; the file holds the same values as
// write_run writes at the end (write_run is this writer given the whole run at once).
// The run-group attributes come last, in finish(), once the run's status is known.
class RunStreamWriter final : public RunSink {
 public:
  // with_steps: the steps/ group (accepted-step recordings); write_events: the events
  // dataset (event mode), even when the run has no events.
  RunStreamWriter(ResultsFile& file, std::string run_name, bool with_steps, bool write_events);
  void begin(const RunResult& layout) override;
  void append(const RunResult& chunk) override;
  // Writes the run-group attributes: run_attributes, then `status`, `status_code`,
  // `t_reached` and the statistics of `run`; then the group is finished
  // (ResultsFile::finish_group: its scales' attributes written, its datasets closed).
  void finish(const RunResult& run, const Attributes& run_attributes);

  // What has been written of the output grid: rows, first and last time (s).
  std::size_t rows() const { return grid_rows_; }
  double first_t() const { return first_t_; }
  double last_t() const { return last_t_; }

 private:
  // The appendable dataset group/name of a table's rows (attributes: its columns and
  // units, then `more`) with its coordinates (its column scale, its units), its rows
  // labelled by the scale `rows`.
  void create_table(const std::string& group, const std::string& name, const Table& table, const std::string& rows,
                    const Attributes& more = {});

  ResultsFile& file_;
  std::string group_;
  bool with_steps_, write_events_;
  std::size_t grid_rows_ = 0, step_rows_ = 0, event_rows_ = 0;
  double first_t_ = 0.0, last_t_ = 0.0;
  std::vector<std::pair<std::string, std::size_t>> grid_tables_, step_tables_;  // path, columns
};

// The attributes of a run's group as RunStreamWriter::finish writes them: run_attributes,
// then `status`, `status_code`, `t_reached` and the statistics of `run`
// (docs/results_format.md §4).
Attributes run_group_attributes(const RunResult& run, const Attributes& run_attributes);

// The `columns` and `units` attributes of a table's dataset (docs/results_format.md §2);
// `where` names the dataset in messages.
Attributes table_attributes(const Table& table, const std::string& where);

// The run as written: every Table with its columns and units, events, accepted-step
// recordings when present, status and statistics; its peaks (RunResult::peaks) over the
// recorded output samples.
RunResult read_run(const std::filesystem::path& file, const std::string& run_name);

// The IntegratorStats counters under their attribute names (docs/results_format.md §4).
struct StatsField {
  const char* name;
  long IntegratorStats::*member;
};
extern const StatsField kStatsCounters[8];

}  // namespace quadsim
