#pragma once
// The metrics of docs/model.md §10: pure functions over the recorded signals of a RunResult.
// Cost (docs/model.md §10 "cost") is RunResult::stats itself (IntegratorStats, docs/model.md §8).
//
// A window [t_a, t_b] holds the samples with t_a <= t <= t_b, both ends included,
// with a tolerance of 1e-9 * max(1, |t_b|) s so that grid rounding (t_i = i * dt)
// does not drop an end point. Every function taking a Window throws
// std::invalid_argument, naming the values, unless t_a < t_b (both finite) and the
// window lies inside the run's output time span.

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/simulation.hpp"

namespace quadsim {

struct Window {
  double t_a = 10.0;  // s
  double t_b = 20.0;  // s
};

// The metrics window of a scenario (docs/model.md §10): metrics.window, by default the
// second half of the run ([10, 20] s for the paper's 20 s).
Window default_window(const Scenario& scenario);

struct ErrorStatistics {
  double rms = 0.0;  // sqrt(mean(e^2)) over the window's samples (m)
  double max = 0.0;  // max |e| (m)
};

// e_x = x_d - x, e_y = y_d - y, e_z = z_d - z (reference columns 3..5 minus state
// columns 6, 8, 10); position is the 3-D norm |(e_x, e_y, e_z)|.
struct TrackingMetrics {
  ErrorStatistics x, y, z;
  ErrorStatistics position;
  std::size_t samples = 0;  // in the window
};

TrackingMetrics tracking_metrics(const RunResult& run, Window window = {});

// Chattering figures of one sampling of the signals (output grid or accepted steps).
struct ChatteringCounts {
  // sum_i |U_k(i+1) - U_k(i)| / (t_b - t_a), k = U1..U4 (N/s for U1..U3, N m/s for U4).
  std::array<double, 4> control_total_variation_per_s{};
  // Sign changes of S_j per second (1/s), j = phi, theta, psi, x, y, z; see zero_crossings.
  std::array<double, 6> surface_zero_crossings_per_s{};
  std::size_t samples = 0;  // in the window
};

struct ChatteringMetrics {
  ChatteringCounts output_grid;
  // The same figures on every accepted integrator step (docs/model.md §10), when the run has
  // step recordings (RunResult::step_t not empty); the window is the same, the step
  // times inside it are used as they are.
  std::optional<ChatteringCounts> accepted_steps;
  // Share of the spectral energy of U_k above cutoff_hz, on the output grid (which
  // must be uniform over the window, but for a shorter last interval ending at
  // t_final, whose sample is then left out); in [0, 1], 0 for a constant signal.
  std::array<double, 4> control_high_frequency_share{};
  double cutoff_hz = 5.0;
};

// zero_band: samples with |S_j| <= zero_band count as zero (default: exact zero
// only), e.g. to ignore round-off around a sliding surface.
ChatteringMetrics chattering_metrics(const RunResult& run, Window window = {}, double cutoff_hz = 5.0,
                                     double zero_band = 0.0);

// Max over the grid of |x - x_ref| for the 12 plant states (docs/model.md §1 order and units).
struct AccuracyMetrics {
  std::array<double, 12> max_abs_error{};
  double max_abs_error_overall = 0.0;  // max of the 12 (mixed units: use with care)
  std::size_t worst_state = 0;         // index of the state that gives the overall max
  std::size_t samples = 0;
};

// Throws std::invalid_argument unless both runs have the same output times (to
// 1e-12 * max(1, |t|) s) and at least 12 state columns.
AccuracyMetrics state_accuracy(const RunResult& run, const RunResult& reference);
// Restricted to the samples in window (e.g. [0, 5] s for event mode).
AccuracyMetrics state_accuracy(const RunResult& run, const RunResult& reference, Window window);

// Event mode: share of [t_a, t_b] each channel spends sliding (phi, theta, psi, x, y,
// z), from the recorded enter/leave events (a channel still sliding at the end of
// the run slides to its end). All zeros for a run without events.
std::array<double, 6> sliding_time_fractions(const RunResult& run, Window window);

// Where the recorded accepted steps ask the ideal actuator for a negative squared
// rotor speed, clamped to 0 (docs/model.md §3.2) (Om_i = sqrt(max(Om_i^2, 0))): points where the
// closed loop is not smooth, so a method need not show its nominal order. Zero
// counts for other actuators or a run without step recordings.
struct RotorClampUse {
  long steps = 0;      // accepted steps with a clamped rotor
  long intervals = 0;  // runs of consecutive such steps
  double first_t = std::numeric_limits<double>::quiet_NaN();  // s
};
RotorClampUse rotor_clamp_use(const RunResult& run, const Scenario& scenario);

// ---- the summary of a run ----------------------------------------------------

// The metrics every binary reports for a run (docs/results_format.md §4), on the default
// window: each one computed, or absent with the reason. Never throws, whatever the
// run, its grid or its window: a finished run is never lost to a metric.
struct SummaryMetrics {
  Window window;
  std::optional<TrackingMetrics> tracking;
  std::string tracking_reason;
  // Total variation and zero crossings on the output grid (and on accepted steps when
  // the run recorded them).
  std::optional<ChatteringCounts> chattering;
  std::optional<ChatteringCounts> accepted_steps;
  std::string chattering_reason;
  // Spectral share above cutoff_hz of U1..U4: needs at least two uniformly spaced
  // samples, a Nyquist frequency 1 / (2 output_dt) above the cutoff and a window
  // of at least one period of it.
  std::optional<std::array<double, 4>> high_frequency_share;
  std::string high_frequency_reason;
  double cutoff_hz = 5.0;
  // Event mode only.
  std::optional<std::array<double, 6>> sliding_time_fraction;
  std::string sliding_reason;
};

SummaryMetrics summary_metrics(const RunResult& run, const Scenario& scenario, double cutoff_hz = 5.0);

// ---- the building blocks, on plain sample sequences --------------------------

// sum_i |v(i+1) - v(i)|.
double total_variation(std::span<const double> values);

// Sign changes between consecutive signed samples. A sample with |v| <= zero_band has
// no sign and is skipped: passing through zero (+, 0, -) is one crossing, touching
// zero and returning (+, 0, +) is none.
std::size_t zero_crossings(std::span<const double> values, double zero_band = 0.0);

// Share of the energy of the mean-removed DFT of values (uniform spacing dt, s) in
// the bins whose frequency min(k, n - k) / (n dt) exceeds cutoff_hz, relative to all
// bins except DC. 0 for a constant signal.
double spectral_share_above(std::span<const double> values, double dt, double cutoff_hz);

// spectral_share_above of each of several signals of one length, two per complex
// transform (half the transforms of one call per signal; the same shares to round-off).
std::vector<double> spectral_shares_above(std::span<const std::span<const double>> signals, double dt,
                                          double cutoff_hz);

}  // namespace quadsim
