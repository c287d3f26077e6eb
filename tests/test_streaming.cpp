// Streamed records (engine/simulation.hpp RunSink, io/run_schema.hpp RunStreamWriter): a
// run written chunk by chunk as it is integrated is the same file, bit for bit in every
// dataset and attribute, as the same run kept whole and written at the end; the run
// simulate() returns keeps only the window asked for, and the run's last sample.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "quadsim/analysis/metric_registry.hpp"
#include "quadsim/analysis/metrics.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/experiments/common/reporting.hpp"
#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/run_schema.hpp"
#include "run_binary.hpp"
#include "run_comparison.hpp"

namespace quadsim::testing {
namespace {

namespace fs = std::filesystem;

class StreamingTest : public TempFolderTest {
 protected:
  // The scenario run twice: kept whole and written by write_run, and streamed in chunks
  // of chunk_rows rows; both files read back and compared.
  void expect_streamed_equals_batch(const Scenario& s, std::size_t chunk_rows) {
    const bool event = s.controller.switching_mode == SwitchingMode::kEvent;
    const fs::path batch_path = dir_ / "batch.h5", stream_path = dir_ / "stream.h5";
    const RunResult whole = simulate(s, RunOptions{.record_steps = true});
    {
      ResultsFile file = ResultsFile::create(batch_path, true);
      write_run(file, "run", whole, ensemble::run_attributes(s, whole), event);
      file.commit();
    }
    RunResult kept;
    {
      ResultsFile file = ResultsFile::create(stream_path, true);
      RunStreamWriter writer(file, "run", true, event);
      const Window w = default_window(s);
      kept = simulate(s, RunOptions{.record_steps = true, .sink = &writer, .chunk_rows = chunk_rows,
                                    .keep_from = w.t_a, .keep_to = w.t_b});
      writer.finish(kept, ensemble::run_attributes(s, kept));
      EXPECT_EQ(writer.rows(), whole.t.size());
      file.commit();
    }
    const RunResult a = read_run(batch_path, "run"), b = read_run(stream_path, "run");
    expect_same_recordings(a, b);
    EXPECT_GT(a.step_t.size(), whole.t.size());  // more accepted steps than samples: many chunks
    // The attributes computed from the kept window (metrics) are those of the whole run.
    const Hdf5Reader fa(batch_path), fb(stream_path);
    // The coordinates (docs/results_format.md §8) too; the events' row index counts on
    // across the appends.
    for (const std::string name : {"state_column", "state_unit", "aux_state_unit", "steps/surface_rate_column",
                                   "steps/surface_rate_unit"})
      EXPECT_EQ(fa.strings("/runs/run/" + name), fb.strings("/runs/run/" + name)) << name;
    if (event) {
      const std::vector<long> index = fb.longs("/runs/run/event");
      ASSERT_EQ(index.size(), a.events.size());
      for (std::size_t i = 0; i < index.size(); ++i) EXPECT_EQ(index[i], static_cast<long>(i));
      EXPECT_GT(index.size(), 0u);
    }
    // Every registered metric, the whole-run peaks among them (taken before the sink takes
    // the rows away).
    int compared = 0;
    for (const MetricColumn& column : metric_registry().columns()) {
      const std::string name = "metrics." + column.name;
      if (!fa.has_attribute("/runs/run", name)) continue;  // not for this run (sliding outside event mode)
      EXPECT_TRUE(same_bits({fa.double_attribute("/runs/run", name)}, {fb.double_attribute("/runs/run", name)})) << name;
      ++compared;
    }
    EXPECT_GE(compared, 21);
    // The peaks are the whole run's, finite, and those the batch run recorded.
    EXPECT_TRUE(std::isfinite(kept.peaks.position_error) && std::isfinite(kept.peaks.tilt_deg));
    EXPECT_EQ(kept.peaks.position_error, whole.peaks.position_error);
    EXPECT_EQ(kept.peaks.tilt_deg, whole.peaks.tilt_deg);
    EXPECT_EQ(fb.double_attribute("/runs/run", "metrics.peak_tilt_deg"), whole.peaks.tilt_deg);
    // What simulate() kept: the window's rows only, then the last sample.
    const Window w = default_window(s);
    ASSERT_FALSE(kept.t.empty());
    EXPECT_GE(kept.t.front(), w.t_a);
    EXPECT_EQ(kept.t.back(), whole.t.back());
    std::size_t in_window = 0;
    for (double t : whole.t) in_window += (t >= w.t_a && t <= w.t_b) ? 1 : 0;
    EXPECT_EQ(kept.t.size(), in_window);
  }
};

TEST_F(StreamingTest, SmoothRunStreamedEqualsTheRunWrittenWhole) {
  Scenario s;
  s.integrator = "rk45";
  expect_streamed_equals_batch(s, 100);  // 2001 samples and ~6000 steps in many chunks
}

TEST_F(StreamingTest, EventModeRunStreamedEqualsTheRunWrittenWhole) {
  Scenario s;
  s.integrator = "rk45";
  s.t_final = 12.0;
  s.controller.switching = Switching::kSign;
  s.controller.switching_mode = SwitchingMode::kEvent;
  expect_streamed_equals_batch(s, 64);
}

// A run that fails before the window keeps its last sample, so that its metrics say
// where it ended, as the whole run's do.
TEST_F(StreamingTest, ARunEndingBeforeTheWindowKeepsItsLastSample) {
  Scenario s;
  s.integrator_options.max_steps = 400;
  struct Discard final : RunSink {
    void begin(const RunResult&) override {}
    void append(const RunResult&) override {}
  } sink;
  const Window w = default_window(s);
  const RunResult whole = simulate(s);
  const RunResult kept = simulate(s, RunOptions{.sink = &sink, .chunk_rows = 50, .keep_from = w.t_a, .keep_to = w.t_b});
  ASSERT_FALSE(whole.status.ok());
  ASSERT_EQ(kept.t.size(), 1u);
  EXPECT_EQ(kept.t.back(), whole.t.back());
  EXPECT_TRUE(same_bits(std::vector<double>(kept.state.data), std::vector<double>(whole.state.row(whole.t.size() - 1).begin(),
                                                                                   whole.state.row(whole.t.size() - 1).end())));
  EXPECT_EQ(kept.status.code, whole.status.code);
}

// A run recorded for its metrics window only (a sweep's row, RunOptions::window_only):
// the window's rows are the whole run's bit for bit, no row outside it, the same status,
// statistics and peaks (over every sample); its metrics are the whole run's. Smooth,
// event mode and sampled.
TEST_F(StreamingTest, WindowOnlyRecordsTheWindowAndThePeaks) {
  for (const std::string mode : {"smooth", "event", "sampled"}) {
    SCOPED_TRACE(mode);
    Scenario s;
    s.t_final = 8.0;
    if (mode == "event") {
      s.controller.switching = Switching::kSign;
      s.controller.switching_mode = SwitchingMode::kEvent;
    } else if (mode == "sampled") {
      s.controller.sample_rate = 1000.0;
      s.integrator = "rk45";
    }
    const Window w = default_window(s);
    const RunResult whole = simulate(s);
    RunOptions o;
    o.keep_from = w.t_a - 1e-9;
    o.keep_to = w.t_b + 1e-9;
    o.window_only = true;
    const RunResult part = simulate(s, o);
    ASSERT_TRUE(whole.status.ok() && part.status.ok());
    ASSERT_FALSE(part.t.empty());
    EXPECT_GE(part.t.front(), w.t_a - 1e-9);
    std::size_t first = 0;
    while (whole.t[first] < part.t.front()) ++first;
    ASSERT_EQ(whole.t.size() - first, part.t.size());
    for (std::size_t i = 0; i < part.t.size(); ++i) {
      ASSERT_EQ(part.t[i], whole.t[first + i]);
      for (const auto& [a, b] : {std::pair{&part.state, &whole.state}, {&part.control, &whole.control},
                                 {&part.surface, &whole.surface}, {&part.reference, &whole.reference}})
        ASSERT_TRUE(same_bits(std::vector<double>(a->row(i).begin(), a->row(i).end()),
                              std::vector<double>(b->row(first + i).begin(), b->row(first + i).end())))
            << "row " << i;
    }
    EXPECT_EQ(part.stats.steps, whole.stats.steps);
    EXPECT_EQ(part.stats.rhs_evals, whole.stats.rhs_evals);
    EXPECT_EQ(part.peaks.position_error, whole.peaks.position_error);
    EXPECT_EQ(part.peaks.tilt_deg, whole.peaks.tilt_deg);
    EXPECT_TRUE(std::isfinite(part.peaks.tilt_deg));
    const SummaryMetrics a = summary_metrics(part, s), b = summary_metrics(whole, s);
    ASSERT_TRUE(a.tracking && b.tracking && a.chattering && b.chattering);
    EXPECT_EQ(a.tracking->position.rms, b.tracking->position.rms);
    EXPECT_EQ(a.chattering->control_total_variation_per_s, b.chattering->control_total_variation_per_s);
    EXPECT_EQ(a.high_frequency_share, b.high_frequency_share);
  }
}

}  // namespace
}  // namespace quadsim::testing
