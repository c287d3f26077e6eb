// Metrics of docs/model.md §10 against closed forms of sampled sinusoids.

#include "quadsim/analysis/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace quadsim {
namespace {

constexpr double kPi = std::numbers::pi;

Table zeros(std::size_t rows, std::size_t cols, const char* prefix) {
  Table t;
  for (std::size_t c = 0; c < cols; ++c) {
    std::string name = prefix;
    name += std::to_string(c);
    t.columns.push_back(name);
  }
  t.data.assign(rows * cols, 0.0);
  return t;
}

// A run on t_i = i * dt, i = 0..round(t_final / dt), with every signal zero.
RunResult zero_run(double t_final, double dt) {
  RunResult run;
  const auto n = static_cast<std::size_t>(std::lround(t_final / dt)) + 1;
  for (std::size_t i = 0; i < n; ++i) run.t.push_back(static_cast<double>(i) * dt);
  run.state = zeros(n, 12, "x");
  run.aux_state = zeros(n, 4, "a");
  run.control = zeros(n, 4, "U");
  run.surface = zeros(n, 6, "S");
  run.gain = zeros(n, 6, "q");
  run.reference = zeros(n, 6, "r");
  return run;
}

void set_column(Table& table, const std::vector<double>& t, std::size_t c, const std::function<double(double)>& f) {
  for (std::size_t i = 0; i < t.size(); ++i) table.data[i * table.cols() + c] = f(t[i]);
}

TEST(TrackingMetrics, RmsAndMaxOfASinusoidalError) {
  RunResult run = zero_run(20.0, 1e-3);
  const double a = 0.3, f = 0.5;  // m, Hz: 5 whole periods in [10, 20]
  set_column(run.reference, run.t, 3, [&](double t) { return a * std::sin(2 * kPi * f * t); });  // x_d
  set_column(run.state, run.t, 8, [](double) { return 0.2; });                                    // y: e_y = -0.2
  set_column(run.state, run.t, 10, [](double t) { return t; });                                   // z
  set_column(run.reference, run.t, 5, [](double t) { return t; });                               // z_d: e_z = 0

  const TrackingMetrics m = tracking_metrics(run, {10.0, 20.0});
  EXPECT_EQ(m.samples, 10001u);
  EXPECT_NEAR(m.x.rms, a / std::sqrt(2.0), 1e-3 * a / std::sqrt(2.0));
  EXPECT_NEAR(m.x.max, a, 1e-12);
  EXPECT_NEAR(m.y.rms, 0.2, 1e-12);
  EXPECT_NEAR(m.y.max, 0.2, 1e-12);
  EXPECT_EQ(m.z.rms, 0.0);
  EXPECT_EQ(m.z.max, 0.0);
  // |e|^2 = a^2 sin^2 + 0.04: mean a^2 / 2 + 0.04, max a^2 + 0.04.
  const double rms_norm = std::sqrt(a * a / 2 + 0.04);
  EXPECT_NEAR(m.position.rms, rms_norm, 1e-3 * rms_norm);
  EXPECT_NEAR(m.position.max, std::sqrt(a * a + 0.04), 1e-12);
}

TEST(TrackingMetrics, WindowIncludesBothEndsOfTheOutputGrid) {
  const RunResult run = zero_run(20.0, 0.01);
  EXPECT_EQ(tracking_metrics(run).samples, 1001u);  // default [10, 20] s
  EXPECT_EQ(tracking_metrics(run, {0.0, 20.0}).samples, 2001u);
  EXPECT_EQ(tracking_metrics(run, {0.005, 0.025}).samples, 2u);  // t = 0.01, 0.02
}

TEST(Metrics, WindowOutsideTheRunOrReversedThrows) {
  const RunResult run = zero_run(20.0, 0.01);
  EXPECT_THROW(tracking_metrics(run, {10.0, 10.0}), std::invalid_argument);
  EXPECT_THROW(tracking_metrics(run, {12.0, 11.0}), std::invalid_argument);
  EXPECT_THROW(tracking_metrics(run, {10.0, 25.0}), std::invalid_argument);
  EXPECT_THROW(tracking_metrics(run, {-1.0, 5.0}), std::invalid_argument);
  EXPECT_THROW(chattering_metrics(run, {std::nan(""), 5.0}), std::invalid_argument);
  EXPECT_THROW(state_accuracy(run, run, {15.0, 21.0}), std::invalid_argument);
  try {
    tracking_metrics(run, {10.0, 25.0});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("25"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("20"), std::string::npos) << e.what();
  }
}

TEST(ChatteringMetrics, TotalVariationOfASineOverWholePeriods) {
  RunResult run = zero_run(20.0, 1e-3);  // the grid hits every extremum of a 2 Hz sine
  const double f = 2.0;
  const double amplitudes[4] = {1.0, 0.5, 2.0, 0.1};
  for (std::size_t k = 0; k < 4; ++k)
    set_column(run.control, run.t, k, [&](double t) { return amplitudes[k] * std::sin(2 * kPi * f * t) + 3.0; });
  const ChatteringMetrics m = chattering_metrics(run, {10.0, 20.0});
  const double periods = f * 10.0;
  for (std::size_t k = 0; k < 4; ++k)
    EXPECT_NEAR(m.output_grid.control_total_variation_per_s[k], 4 * amplitudes[k] * periods / 10.0,
                1e-9 * amplitudes[k]);
  EXPECT_FALSE(m.accepted_steps.has_value());
}

TEST(ChatteringMetrics, ZeroCrossingsOfCosinesAreTwiceTheFrequency) {
  RunResult run = zero_run(20.0, 1e-3);
  // cos(2 pi f t) is 1 at t = 10 and 20 s for these f, so no zero sits on a window end.
  const double f[6] = {0.5, 1.0, 2.0, 3.0, 5.0, 7.5};
  for (std::size_t j = 0; j < 6; ++j)
    set_column(run.surface, run.t, j, [&](double t) { return std::cos(2 * kPi * f[j] * t); });
  const ChatteringMetrics m = chattering_metrics(run, {10.0, 20.0});
  for (std::size_t j = 0; j < 6; ++j) EXPECT_DOUBLE_EQ(m.output_grid.surface_zero_crossings_per_s[j], 2 * f[j]);
}

TEST(ChatteringMetrics, ZeroCrossingConventionAtExactZeros) {
  EXPECT_EQ(zero_crossings(std::vector<double>{1, 0, -1}), 1u);           // through zero
  EXPECT_EQ(zero_crossings(std::vector<double>{1, 0, 0, 1}), 0u);         // touch
  EXPECT_EQ(zero_crossings(std::vector<double>{0, 0, -1, 2}), 1u);        // leading zeros
  EXPECT_EQ(zero_crossings(std::vector<double>{1, -1, 0, -2, 0, 3}), 2u);
  EXPECT_EQ(zero_crossings(std::vector<double>{1e-12, -1e-12, 1}), 2u);
  EXPECT_EQ(zero_crossings(std::vector<double>{1e-12, -1e-12, 1}, 1e-9), 0u);  // in the band
  EXPECT_EQ(zero_crossings(std::vector<double>{}), 0u);
  EXPECT_EQ(total_variation(std::vector<double>{1, 3, 2, 2, -1}), 6.0);
}

TEST(ChatteringMetrics, AcceptedStepRecordingsOnANonUniformGrid) {
  RunResult run = zero_run(20.0, 0.01);
  // Accepted steps alternate 0.7 ms and 1.3 ms; the grid misses the extrema by at
  // most 1.3 ms, so the total variation is low by at most ~(2 pi f 1.3e-3)^2 / 2.
  double t = 0.0;
  for (int i = 0; t <= 20.0; ++i, t += (i % 2 ? 0.7e-3 : 1.3e-3)) run.step_t.push_back(t);
  run.step_control = zeros(run.step_t.size(), 4, "U");
  run.step_surface = zeros(run.step_t.size(), 6, "S");
  const double f = 2.0, a = 1.5;
  set_column(run.step_control, run.step_t, 0, [&](double s) { return a * std::sin(2 * kPi * f * s); });
  set_column(run.step_surface, run.step_t, 4, [&](double s) { return std::cos(2 * kPi * f * s); });
  const ChatteringMetrics m = chattering_metrics(run, {10.0, 20.0});
  ASSERT_TRUE(m.accepted_steps.has_value());
  EXPECT_NEAR(m.accepted_steps->control_total_variation_per_s[0], 4 * a * f, 1e-3 * 4 * a * f);
  EXPECT_EQ(m.accepted_steps->control_total_variation_per_s[1], 0.0);
  EXPECT_DOUBLE_EQ(m.accepted_steps->surface_zero_crossings_per_s[4], 2 * f);
  EXPECT_GT(m.accepted_steps->samples, 9000u);
  EXPECT_EQ(m.output_grid.control_total_variation_per_s[0], 0.0);  // the output grid is all zero
}

TEST(ChatteringMetrics, SpectralShareAboveCutoffOfTwoSinusoids) {
  RunResult run = zero_run(20.0, 0.01);  // docs/model.md §5 grid: 1001 samples in [10, 20]
  const double a = 1.0, b = 0.3;
  set_column(run.control, run.t, 0,
             [&](double t) { return 5.0 + a * std::sin(2 * kPi * t) + b * std::sin(2 * kPi * 20 * t); });
  set_column(run.control, run.t, 1, [](double) { return 7.0; });
  set_column(run.control, run.t, 2, [&](double t) { return a * std::sin(2 * kPi * t); });
  set_column(run.control, run.t, 3, [&](double t) { return b * std::cos(2 * kPi * 20 * t); });
  const ChatteringMetrics m = chattering_metrics(run, {10.0, 20.0}, 5.0);
  EXPECT_EQ(m.cutoff_hz, 5.0);
  EXPECT_NEAR(m.control_high_frequency_share[0], b * b / (a * a + b * b), 1e-3);
  EXPECT_EQ(m.control_high_frequency_share[1], 0.0);  // constant
  EXPECT_NEAR(m.control_high_frequency_share[2], 0.0, 1e-3);
  EXPECT_NEAR(m.control_high_frequency_share[3], 1.0, 1e-3);
  // Above 25 Hz nothing is left of either component.
  EXPECT_NEAR(chattering_metrics(run, {10.0, 20.0}, 25.0).control_high_frequency_share[0], 0.0, 1e-3);
}

// A plain O(n^2) DFT, independent of the FFT library used by the metric.
double naive_share_above(const std::vector<double>& v, double dt, double cutoff_hz) {
  const std::size_t n = v.size();
  double mean = 0.0;
  for (const double x : v) mean += x / static_cast<double>(n);
  double total = 0.0, above = 0.0;
  for (std::size_t k = 1; k < n; ++k) {
    std::complex<double> X = 0.0;
    for (std::size_t i = 0; i < n; ++i) X += (v[i] - mean) * std::polar(1.0, -2 * kPi * double(k * i % n) / double(n));
    const double freq = static_cast<double>(std::min(k, n - k)) / (static_cast<double>(n) * dt);
    total += std::norm(X);
    if (freq > cutoff_hz) above += std::norm(X);
  }
  return above / total;
}

TEST(ChatteringMetrics, SpectralShareMatchesAPlainDft) {
  std::mt19937 rng(20240501);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (const std::size_t n : {1000u, 1001u, 257u}) {
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = std::sin(0.05 * i) + 0.3 * noise(rng);
    EXPECT_NEAR(spectral_share_above(v, 0.01, 5.0), naive_share_above(v, 0.01, 5.0), 1e-12) << "n = " << n;
  }
}

TEST(ChatteringMetrics, SpectralSharesOfSeveralSignalsMatchAPlainDftEach) {
  // Two signals per complex transform: each share as the plain DFT of that signal alone,
  // for an even and an odd count of signals (the last one then has no partner).
  std::mt19937 rng(20261220);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (const std::size_t count : {1u, 2u, 3u, 4u}) {
    const std::size_t n = 1001;
    std::vector<std::vector<double>> values(count, std::vector<double>(n));
    std::vector<std::span<const double>> signals;
    for (std::size_t s = 0; s < count; ++s) {
      // Different frequencies, offsets and noise levels, so that a mixed-up pair shows.
      for (std::size_t i = 0; i < n; ++i)
        values[s][i] = 3.0 * s + std::sin((0.02 + 0.2 * s) * i) + (0.1 + 0.4 * s) * noise(rng);
      signals.push_back(values[s]);
    }
    const std::vector<double> shares = spectral_shares_above(signals, 0.01, 5.0);
    ASSERT_EQ(shares.size(), count);
    for (std::size_t s = 0; s < count; ++s)
      EXPECT_NEAR(shares[s], naive_share_above(values[s], 0.01, 5.0), 1e-12) << count << " signals, #" << s;
  }
  // A constant partner has share 0 and leaves the other one's share as it is.
  std::vector<double> wave(500), flat(500, 4.0);
  for (std::size_t i = 0; i < wave.size(); ++i) wave[i] = std::sin(2.0 * i);
  const std::span<const double> pair[2] = {wave, flat};
  const std::vector<double> shares = spectral_shares_above(pair, 0.01, 5.0);
  EXPECT_NEAR(shares[0], naive_share_above(wave, 0.01, 5.0), 1e-12);
  EXPECT_EQ(shares[1], 0.0);
  // A partner 1e10 times smaller: its share as if it had a transform of its own.
  std::vector<double> tiny(500);
  for (std::size_t i = 0; i < tiny.size(); ++i) tiny[i] = 1e-10 * (std::sin(0.3 * i) + 0.5 * noise(rng));
  const std::span<const double> unequal_scale[2] = {wave, tiny};
  EXPECT_NEAR(spectral_shares_above(unequal_scale, 0.01, 5.0)[1], naive_share_above(tiny, 0.01, 5.0), 1e-12);
  const std::vector<double> short_one(499, 1.0);
  const std::span<const double> unequal[2] = {wave, short_one};
  EXPECT_THROW(spectral_shares_above(unequal, 0.01, 5.0), std::invalid_argument);
}

TEST(StateAccuracy, KnownOffsetsPerState) {
  RunResult reference = zero_run(20.0, 0.01);
  for (std::size_t c = 0; c < 12; ++c)
    set_column(reference.state, reference.t, c, [&](double t) { return std::sin(t + c); });
  RunResult run = reference;
  for (std::size_t c = 0; c < 12; ++c)
    for (std::size_t i = 0; i < run.t.size(); ++i) run.state.data[i * 12 + c] += (c % 2 ? -1.0 : 1.0) * 1e-3 * (c + 1);
  run.state.data[700 * 12 + 3] += 0.5;  // one spike in theta_dot at t = 7 s

  const AccuracyMetrics all = state_accuracy(run, reference);
  for (std::size_t c = 0; c < 12; ++c) {
    if (c == 3) continue;
    EXPECT_NEAR(all.max_abs_error[c], 1e-3 * (c + 1), 1e-15) << "state " << c;
  }
  EXPECT_NEAR(all.max_abs_error[3], 0.5 - 4e-3, 1e-15);
  EXPECT_EQ(all.worst_state, 3u);
  EXPECT_EQ(all.max_abs_error_overall, all.max_abs_error[3]);
  EXPECT_EQ(all.samples, 2001u);

  const AccuracyMetrics early = state_accuracy(run, reference, {0.0, 5.0});
  EXPECT_NEAR(early.max_abs_error[3], 4e-3, 1e-15);
  EXPECT_EQ(early.worst_state, 11u);
  EXPECT_EQ(early.samples, 501u);

  EXPECT_EQ(state_accuracy(reference, reference).max_abs_error_overall, 0.0);
}

TEST(StateAccuracy, DifferentGridsThrow) {
  const RunResult reference = zero_run(20.0, 0.01);
  EXPECT_THROW(state_accuracy(zero_run(19.0, 0.01), reference), std::invalid_argument);
  RunResult shifted = reference;
  shifted.t[1000] += 1e-6;
  EXPECT_THROW(state_accuracy(shifted, reference), std::invalid_argument);
}

}  // namespace
}  // namespace quadsim

namespace quadsim {
namespace {

TEST(SlidingTimeFractions, FromEnterAndLeaveEvents) {
  RunResult run;
  for (int i = 0; i <= 100; ++i) run.t.push_back(0.1 * i);  // [0, 10] s
  run.events = {{0.0, 0, EventKind::kEnterSliding}, {2.5, 0, EventKind::kLeaveSliding},
                {4.0, 0, EventKind::kEnterSliding}, {3.0, 3, EventKind::kCross},
                {6.0, 5, EventKind::kEnterSliding}};  // z slides to the end
  const auto all = sliding_time_fractions(run, Window{0.0, 10.0});
  EXPECT_NEAR(all[0], (2.5 + 6.0) / 10.0, 1e-12);
  EXPECT_EQ(all[3], 0.0);
  EXPECT_NEAR(all[5], 0.4, 1e-12);
  const auto late = sliding_time_fractions(run, Window{5.0, 10.0});
  EXPECT_NEAR(late[0], 1.0, 1e-12);
  EXPECT_NEAR(late[5], 0.8, 1e-12);
}

}  // namespace
}  // namespace quadsim

namespace quadsim {
namespace {

TEST(RotorClampUse, CountsStepsAndIntervalsWithANegativeSquaredSpeed) {
  const Scenario sc = paper_scenario();
  RunResult run;
  run.step_control.columns = {"U1", "U2", "U3", "U4"};
  const double hover = sc.vehicle.m * sc.vehicle.g;
  // U2 = U1 makes Om_1^2 = U1/(4 Kp) - U2/(2 Kp) negative.
  const std::vector<std::array<double, 4>> u = {
      {hover, 0, 0, 0}, {hover, hover, 0, 0}, {hover, 0, -hover, 0}, {hover, 0, 0, 0}, {hover, 0, 0, 0.1}, {hover, 0, 0, 0}};
  for (std::size_t i = 0; i < u.size(); ++i) {
    run.step_t.push_back(0.1 * static_cast<double>(i));
    run.step_control.push_row(u[i]);
  }
  const RotorClampUse use = rotor_clamp_use(run, sc);
  EXPECT_EQ(use.steps, 3);  // U4 = 0.1 N m: Om^2 = U1/(4 Kp) - U4/(4 Kd) < 0 for rotors 2, 4
  EXPECT_EQ(use.intervals, 2);
  EXPECT_DOUBLE_EQ(use.first_t, 0.1);
  Scenario dc = sc;
  dc.actuator.kind = ActuatorKind::kDcMotor;
  EXPECT_EQ(rotor_clamp_use(run, dc).steps, 0);
}

// ---- summary_metrics: every grid gives a result, never a throw --------------------

// A run on the engine's own output grid (t_i = i dt and t_final) with U2 = sin(2 pi 8 t)
// and U3 = sin(2 pi t) (N).
RunResult grid_run(double t_final, double dt) {
  RunResult run = zero_run(t_final, t_final);  // tables of the right width
  run.t = output_grid(t_final, dt);
  for (Table* table : {&run.state, &run.aux_state, &run.control, &run.surface, &run.gain, &run.reference})
    table->data.assign(run.t.size() * table->cols(), 0.0);
  set_column(run.control, run.t, 1, [](double t) { return std::sin(2 * kPi * 8.0 * t); });
  set_column(run.control, run.t, 2, [](double t) { return std::sin(2 * kPi * 1.0 * t); });
  return run;
}

Scenario scenario_for(double t_final, double dt) {
  Scenario s;
  s.t_final = t_final;
  s.output_dt = dt;
  return s;
}

// output_dt = 0.03 does not divide 20 s: the last interval is 0.02 s. Total variation of
// A sin(2 pi f t) is 4 A f per second; all of an 8 Hz sine lies above 5 Hz, (almost)
// none of a 1 Hz one (the window is not a whole number of periods: leakage).
TEST(SummaryMetrics, OutputDtNotDividingTFinal) {
  const RunResult run = grid_run(20.0, 0.03);
  ASSERT_NEAR(run.t.back() - run.t[run.t.size() - 2], 0.02, 1e-12);
  const SummaryMetrics m = summary_metrics(run, scenario_for(20.0, 0.03));
  ASSERT_TRUE(m.tracking && m.chattering && m.high_frequency_share) << m.chattering_reason << m.high_frequency_reason;
  EXPECT_NEAR(m.chattering->control_total_variation_per_s[2], 4.0, 0.02 * 4.0);
  EXPECT_GT((*m.high_frequency_share)[1], 0.99);
  EXPECT_LT((*m.high_frequency_share)[2], 0.01);
  EXPECT_FALSE(m.sliding_time_fraction);  // smooth mode
}

TEST(SummaryMetrics, TooFewSamplesInTheWindow) {
  const SummaryMetrics m = summary_metrics(grid_run(20.0, 20.0), scenario_for(20.0, 20.0));  // t = 0, 20
  ASSERT_TRUE(m.tracking);
  EXPECT_EQ(m.tracking->samples, 1u);
  EXPECT_FALSE(m.chattering);
  EXPECT_NE(m.chattering_reason.find("1 output sample(s) in the metrics window [10, 20] s"), std::string::npos)
      << m.chattering_reason;
  EXPECT_FALSE(m.high_frequency_share);
  EXPECT_FALSE(m.high_frequency_reason.empty());
}

TEST(SummaryMetrics, WindowShorterThanOnePeriodOfTheCutoff) {
  const SummaryMetrics m = summary_metrics(grid_run(0.3, 0.01), scenario_for(0.3, 0.01));  // window [0.15, 0.3] s
  EXPECT_TRUE(m.tracking && m.chattering);
  EXPECT_FALSE(m.high_frequency_share);
  EXPECT_NE(m.high_frequency_reason.find("less than one period (0.2 s) at 5 Hz"), std::string::npos)
      << m.high_frequency_reason;
  // Half a second of window is enough.
  EXPECT_TRUE(summary_metrics(grid_run(1.0, 0.01), scenario_for(1.0, 0.01)).high_frequency_share);
}

TEST(SummaryMetrics, GridTooCoarseForTheCutoff) {
  const SummaryMetrics m = summary_metrics(grid_run(20.0, 0.1), scenario_for(20.0, 0.1));  // Nyquist 5 Hz
  EXPECT_TRUE(m.chattering);
  EXPECT_FALSE(m.high_frequency_share);
  EXPECT_NE(m.high_frequency_reason.find("Nyquist frequency is 5 Hz"), std::string::npos) << m.high_frequency_reason;
}

TEST(SummaryMetrics, RunThatEndedEarlyOrRecordedNothing) {
  RunResult run = grid_run(20.0, 0.01);
  run.t.resize(1500);  // ended at 14.99 s
  for (Table* table : {&run.state, &run.aux_state, &run.control, &run.surface, &run.gain, &run.reference})
    table->data.resize(1500 * table->cols());
  Scenario event = scenario_for(20.0, 0.01);
  event.controller.switching = Switching::kSign;
  event.controller.switching_mode = SwitchingMode::kEvent;
  SummaryMetrics m = summary_metrics(run, event);
  EXPECT_FALSE(m.tracking || m.chattering || m.high_frequency_share || m.sliding_time_fraction);
  EXPECT_NE(m.tracking_reason.find("the run ended at t = 14.99 s, before the end of the metrics window"),
            std::string::npos)
      << m.tracking_reason;
  EXPECT_EQ(m.sliding_reason, m.tracking_reason);
  m = summary_metrics(RunResult{}, event);
  EXPECT_EQ(m.tracking_reason, "the run recorded no output samples");
  // The complete run in event mode has its sliding fractions (no events: zero).
  const SummaryMetrics whole = summary_metrics(grid_run(20.0, 0.01), event);
  ASSERT_TRUE(whole.sliding_time_fraction);
  EXPECT_EQ((*whole.sliding_time_fraction)[0], 0.0);
}

}  // namespace
}  // namespace quadsim
