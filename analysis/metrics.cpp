#include "quadsim/analysis/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "quadsim/analysis/dft.hpp"

namespace quadsim {

namespace {

// Plant state columns of x, y, z (docs/model.md §1) and reference columns of x_d, y_d, z_d (docs/results_format.md §2).
constexpr std::size_t kStatePosition[3] = {6, 8, 10};
constexpr std::size_t kReferencePosition[3] = {3, 4, 5};
constexpr std::size_t kPlantStates = 12;

double window_tolerance(Window w) { return 1e-9 * std::max({1.0, std::abs(w.t_a), std::abs(w.t_b)}); }

void validate_window(const std::vector<double>& t, Window w) {
  if (!std::isfinite(w.t_a) || !std::isfinite(w.t_b) || !(w.t_a < w.t_b))
    throw std::invalid_argument(
        fmt::format("metrics window: need finite t_a < t_b, got t_a = {} s, t_b = {} s", w.t_a, w.t_b));
  if (t.empty())
    throw std::invalid_argument(fmt::format("metrics window [{}, {}] s: the run has no samples", w.t_a, w.t_b));
  const double tol = window_tolerance(w);
  if (w.t_a < t.front() - tol || w.t_b > t.back() + tol)
    throw std::invalid_argument(fmt::format("metrics window [{}, {}] s is outside the run's time span [{}, {}] s",
                                            w.t_a, w.t_b, t.front(), t.back()));
}

struct IndexRange {
  std::size_t begin = 0, end = 0;  // [begin, end)
  std::size_t size() const { return end - begin; }
};

// The samples with t_a <= t <= t_b (within the tolerance); t must be non-decreasing.
IndexRange window_indices(const std::vector<double>& t, Window w) {
  const double tol = window_tolerance(w);
  const auto first = std::lower_bound(t.begin(), t.end(), w.t_a - tol);
  const auto last = std::upper_bound(first, t.end(), w.t_b + tol);
  return {static_cast<std::size_t>(first - t.begin()), static_cast<std::size_t>(last - t.begin())};
}

void require_table(const Table& table, std::size_t min_cols, std::size_t rows, const char* name) {
  if (table.cols() < min_cols || table.rows() != rows || table.data.size() != rows * table.cols())
    throw std::invalid_argument(fmt::format("metrics: table '{}' has {} values in {} columns, expected {} rows x >= {}",
                                            name, table.data.size(), table.cols(), rows, min_cols));
}

std::vector<double> column(const Table& table, std::size_t c, IndexRange r) {
  std::vector<double> values;
  values.reserve(r.size());
  for (std::size_t i = r.begin; i < r.end; ++i) values.push_back(table(i, c));
  return values;
}

ChatteringCounts chattering_counts(const std::vector<double>& t, const Table& control, const Table& surface,
                                   Window w, double zero_band) {
  require_table(control, 4, t.size(), "control");
  require_table(surface, 6, t.size(), "surface");
  const IndexRange r = window_indices(t, w);
  const double duration = w.t_b - w.t_a;
  ChatteringCounts counts;
  counts.samples = r.size();
  for (std::size_t k = 0; k < 4; ++k)
    counts.control_total_variation_per_s[k] = total_variation(column(control, k, r)) / duration;
  for (std::size_t j = 0; j < 6; ++j)
    counts.surface_zero_crossings_per_s[j] =
        static_cast<double>(zero_crossings(column(surface, j, r), zero_band)) / duration;
  return counts;
}

ErrorStatistics error_statistics(const std::vector<double>& e) {
  ErrorStatistics s;
  double sum_squares = 0.0;
  for (const double v : e) {
    sum_squares += v * v;
    s.max = std::max(s.max, std::abs(v));
  }
  s.rms = e.empty() ? 0.0 : std::sqrt(sum_squares / static_cast<double>(e.size()));
  return s;
}

AccuracyMetrics accuracy_over(const RunResult& run, const RunResult& reference, IndexRange r) {
  AccuracyMetrics a;
  a.samples = r.size();
  for (std::size_t i = r.begin; i < r.end; ++i)
    for (std::size_t c = 0; c < kPlantStates; ++c)
      a.max_abs_error[c] = std::max(a.max_abs_error[c], std::abs(run.state(i, c) - reference.state(i, c)));
  const auto worst = std::max_element(a.max_abs_error.begin(), a.max_abs_error.end());
  a.worst_state = static_cast<std::size_t>(worst - a.max_abs_error.begin());
  a.max_abs_error_overall = *worst;
  return a;
}

void require_same_grid(const RunResult& run, const RunResult& reference) {
  if (run.t.size() != reference.t.size())
    throw std::invalid_argument(fmt::format("state_accuracy: the run has {} samples, the reference {}",
                                            run.t.size(), reference.t.size()));
  for (std::size_t i = 0; i < run.t.size(); ++i)
    if (std::abs(run.t[i] - reference.t[i]) > 1e-12 * std::max(1.0, std::abs(reference.t[i])))
      throw std::invalid_argument(fmt::format("state_accuracy: grids differ at sample {}: t = {} s vs {} s", i,
                                              run.t[i], reference.t[i]));
  require_table(run.state, kPlantStates, run.t.size(), "state");
  require_table(reference.state, kPlantStates, reference.t.size(), "state (reference)");
}

}  // namespace

Window default_window(const Scenario& scenario) {
  const std::array<double, 2> w = metrics_window(scenario);
  return Window{w[0], w[1]};
}

double total_variation(std::span<const double> values) {
  double tv = 0.0;
  for (std::size_t i = 1; i < values.size(); ++i) tv += std::abs(values[i] - values[i - 1]);
  return tv;
}

std::size_t zero_crossings(std::span<const double> values, double zero_band) {
  std::size_t crossings = 0;
  int last_sign = 0;  // sign of the latest sample outside the band, 0 before the first
  for (const double v : values) {
    const int sign = v > zero_band ? 1 : (v < -zero_band ? -1 : 0);
    if (sign == 0) continue;
    if (last_sign != 0 && sign != last_sign) ++crossings;
    last_sign = sign;
  }
  return crossings;
}

namespace {

void check_spectral_arguments(double dt, double cutoff_hz) {
  if (!(dt > 0.0) || !(cutoff_hz > 0.0))
    throw std::invalid_argument(
        fmt::format("spectral_share_above: need dt > 0 and cutoff_hz > 0, got dt = {} s, cutoff = {} Hz", dt,
                    cutoff_hz));
}

double mean_of(std::span<const double> values) {
  double mean = 0.0;
  for (const double v : values) mean += v;
  return mean / static_cast<double>(values.size());
}

}  // namespace

double spectral_share_above(std::span<const double> values, double dt, double cutoff_hz) {
  const std::span<const double> one[1] = {values};
  return spectral_shares_above(one, dt, cutoff_hz)[0];
}

std::vector<double> spectral_shares_above(std::span<const std::span<const double>> signals, double dt,
                                          double cutoff_hz) {
  check_spectral_arguments(dt, cutoff_hz);
  std::vector<double> shares(signals.size(), 0.0);
  if (signals.empty()) return shares;
  const std::size_t n = signals[0].size();
  for (const auto& s : signals)
    if (s.size() != n)
      throw std::invalid_argument(
          fmt::format("spectral_shares_above: signals of {} and {} samples: expected equal lengths", n, s.size()));
  if (n < 2) return shares;

  // Two real signals a, b per complex transform of z = a + i b: with Z_k its DFT,
  //   A_k = (Z_k + conj Z_{n-k}) / 2,  B_k = (Z_k - conj Z_{n-k}) / (2i),
  // so |A_k|^2 = |Z_k + conj Z_{n-k}|^2 / 4 and |B_k|^2 = |Z_k - conj Z_{n-k}|^2 / 4
  // (the factor 1/4 cancels in the share). The transform's round-off is relative to
  // the pair's larger signal, so each signal enters scaled to unit RMS (the share does
  // not depend on the scale): both then see the round-off a transform of their own
  // would. A constant signal (zero after removing its mean) has share 0 and takes no
  // part. The transform costs O(n log n) at any n (analysis/dft.hpp).
  std::vector<std::vector<double>> scaled;
  std::vector<std::size_t> index;
  for (std::size_t s = 0; s < signals.size(); ++s) {
    const double mean = mean_of(signals[s]);
    std::vector<double> v(signals[s].begin(), signals[s].end());
    double squares = 0.0;
    for (double& x : v) {
      x -= mean;
      squares += x * x;
    }
    if (!(squares > 0.0)) continue;
    const double scale = 1.0 / std::sqrt(squares / static_cast<double>(n));
    for (double& x : v) x *= scale;
    scaled.push_back(std::move(v));
    index.push_back(s);
  }
  std::vector<std::complex<double>> z(n), spectrum(n);
  const double bin_hz = 1.0 / (static_cast<double>(n) * dt);
  for (std::size_t first = 0; first < scaled.size(); first += 2) {
    const bool pair = first + 1 < scaled.size();
    for (std::size_t i = 0; i < n; ++i) z[i] = {scaled[first][i], pair ? scaled[first + 1][i] : 0.0};
    dft(z, spectrum);
    double total_a = 0.0, above_a = 0.0, total_b = 0.0, above_b = 0.0;
    for (std::size_t k = 1; k < n; ++k) {
      const std::complex<double> mirror = std::conj(spectrum[n - k]);
      const double energy_a = std::norm(spectrum[k] + mirror);
      const double energy_b = std::norm(spectrum[k] - mirror);
      total_a += energy_a;
      total_b += energy_b;
      if (static_cast<double>(std::min(k, n - k)) * bin_hz > cutoff_hz) {
        above_a += energy_a;
        above_b += energy_b;
      }
    }
    shares[index[first]] = total_a > 0.0 ? above_a / total_a : 0.0;
    if (pair) shares[index[first + 1]] = total_b > 0.0 ? above_b / total_b : 0.0;
  }
  return shares;
}

TrackingMetrics tracking_metrics(const RunResult& run, Window window) {
  validate_window(run.t, window);
  require_table(run.state, kPlantStates, run.t.size(), "state");
  require_table(run.reference, 6, run.t.size(), "reference");
  const IndexRange r = window_indices(run.t, window);
  std::vector<double> e[3], norm;
  norm.reserve(r.size());
  for (std::size_t i = r.begin; i < r.end; ++i) {
    double squares = 0.0;
    for (std::size_t a = 0; a < 3; ++a) {
      const double err = run.reference(i, kReferencePosition[a]) - run.state(i, kStatePosition[a]);
      e[a].push_back(err);
      squares += err * err;
    }
    norm.push_back(std::sqrt(squares));
  }
  TrackingMetrics m;
  m.x = error_statistics(e[0]);
  m.y = error_statistics(e[1]);
  m.z = error_statistics(e[2]);
  m.position = error_statistics(norm);
  m.samples = r.size();
  return m;
}

ChatteringMetrics chattering_metrics(const RunResult& run, Window window, double cutoff_hz, double zero_band) {
  validate_window(run.t, window);
  if (!(cutoff_hz > 0.0) || !(zero_band >= 0.0))
    throw std::invalid_argument(fmt::format("chattering_metrics: need cutoff_hz > 0 and zero_band >= 0, got {} Hz, {}",
                                            cutoff_hz, zero_band));
  ChatteringMetrics m;
  m.cutoff_hz = cutoff_hz;
  m.output_grid = chattering_counts(run.t, run.control, run.surface, window, zero_band);
  if (!run.step_t.empty())
    m.accepted_steps = chattering_counts(run.step_t, run.step_control, run.step_surface, window, zero_band);

  IndexRange r = window_indices(run.t, window);
  // The grid t_i = i output_dt ends with t_final: when t_final is not a multiple of
  // output_dt that last interval is shorter, and the spectrum leaves its sample out.
  if (r.size() >= 3) {
    const double step = run.t[r.begin + 1] - run.t[r.begin];
    const double last = run.t[r.end - 1] - run.t[r.end - 2];
    if (last < step * (1.0 - 1e-6)) --r.end;
  }
  if (r.size() >= 2) {
    const double dt = (run.t[r.end - 1] - run.t[r.begin]) / static_cast<double>(r.size() - 1);
    for (std::size_t i = r.begin + 1; i < r.end; ++i)
      if (std::abs(run.t[i] - run.t[i - 1] - dt) > 1e-6 * dt)
        throw std::invalid_argument(fmt::format(
            "chattering_metrics: output grid not uniform in [{}, {}] s: step {} s at t = {} s, mean {} s", window.t_a,
            window.t_b, run.t[i] - run.t[i - 1], run.t[i], dt));
    std::vector<double> controls[4];
    std::span<const double> signals[4];
    for (std::size_t k = 0; k < 4; ++k) signals[k] = controls[k] = column(run.control, k, r);
    const std::vector<double> shares = spectral_shares_above(signals, dt, cutoff_hz);
    std::copy(shares.begin(), shares.end(), m.control_high_frequency_share.begin());
  }
  return m;
}

AccuracyMetrics state_accuracy(const RunResult& run, const RunResult& reference) {
  require_same_grid(run, reference);
  return accuracy_over(run, reference, {0, run.t.size()});
}

AccuracyMetrics state_accuracy(const RunResult& run, const RunResult& reference, Window window) {
  require_same_grid(run, reference);
  validate_window(run.t, window);
  return accuracy_over(run, reference, window_indices(run.t, window));
}

std::array<double, 6> sliding_time_fractions(const RunResult& run, Window window) {
  if (!(window.t_a < window.t_b))
    throw std::invalid_argument("sliding_time_fractions: expected t_a < t_b, got [" + std::to_string(window.t_a) +
                                ", " + std::to_string(window.t_b) + "]");
  std::array<double, 6> fraction{};
  std::array<double, 6> since{};
  std::array<bool, 6> sliding{};
  const double t_end = run.t.empty() ? window.t_b : std::min(window.t_b, run.t.back());
  auto overlap = [&](double a, double b) { return std::max(0.0, std::min(b, t_end) - std::max(a, window.t_a)); };
  for (const SwitchEvent& e : run.events) {
    const int j = e.surface;
    if (j < 0 || j >= 6) continue;
    if (starts_sliding(e.kind) && !sliding[j]) {  // first- or second-order sliding
      sliding[j] = true;
      since[j] = e.t;
    } else if (stops_sliding(e.kind) && sliding[j]) {
      sliding[j] = false;
      fraction[j] += overlap(since[j], e.t);
    }
  }
  for (int j = 0; j < 6; ++j) {
    if (sliding[j]) fraction[j] += overlap(since[j], t_end);
    fraction[j] /= (window.t_b - window.t_a);
  }
  return fraction;
}

SummaryMetrics summary_metrics(const RunResult& run, const Scenario& scenario, double cutoff_hz) {
  SummaryMetrics m;
  m.window = default_window(scenario);
  m.cutoff_hz = cutoff_hz;
  const Window w = m.window;
  const bool event_mode = scenario.controller.switching_mode == SwitchingMode::kEvent;
  const auto absent = [&](const std::string& reason) {
    m.tracking_reason = m.chattering_reason = m.high_frequency_reason = reason;
    if (event_mode) m.sliding_reason = reason;
    return m;
  };
  if (run.t.empty()) return absent("the run recorded no output samples");
  const double tol = window_tolerance(w);
  if (run.t.front() > w.t_a + tol || run.t.back() < w.t_b - tol)
    return absent(fmt::format("the run ended at t = {:g} s, before the end of the metrics window [{:g}, {:g}] s",
                              run.t.back(), w.t_a, w.t_b));

  try {
    m.tracking = tracking_metrics(run, w);
    // Finite errors whose squares overflow a double (a state near 1e300): no number to
    // report, and a reason instead of infinity (docs/results_format.md §4).
    const TrackingMetrics& tr = *m.tracking;
    bool finite = true;
    for (const ErrorStatistics* e : {&tr.x, &tr.y, &tr.z, &tr.position})
      finite = finite && std::isfinite(e->rms) && std::isfinite(e->max);
    if (!finite) {
      m.tracking.reset();
      m.tracking_reason = "the position errors in the metrics window overflow a double (their squares exceed 1.8e308)";
    }
  } catch (const std::exception& e) {
    m.tracking_reason = e.what();
  }
  const IndexRange r = window_indices(run.t, w);
  if (r.size() < 2) {
    m.chattering_reason = m.high_frequency_reason =
        fmt::format("{} output sample(s) in the metrics window [{:g}, {:g}] s (scenario.output_dt = {:g} s): "
                    "at least 2 are needed",
                    r.size(), w.t_a, w.t_b, scenario.output_dt);
  } else {
    try {
      const ChatteringMetrics ch = chattering_metrics(run, w, cutoff_hz);
      m.chattering = ch.output_grid;
      m.accepted_steps = ch.accepted_steps;
      // The samples the spectrum uses (chattering_metrics leaves out a shorter last interval).
      const double dt = run.t[r.begin + 1] - run.t[r.begin];
      std::size_t used = r.size();
      if (used >= 3 && run.t[r.end - 1] - run.t[r.end - 2] < dt * (1.0 - 1e-6)) --used;
      const double span = dt * static_cast<double>(used);
      if (1.0 / (2.0 * dt) <= cutoff_hz)
        m.high_frequency_reason = fmt::format(
            "scenario.output_dt = {:g} s resolves no frequency above {:g} Hz (its Nyquist frequency is {:g} Hz)",
            scenario.output_dt, cutoff_hz, 1.0 / (2.0 * dt));
      else if (span < 1.0 / cutoff_hz * (1.0 - 1e-9))
        m.high_frequency_reason = fmt::format(
            "the metrics window [{:g}, {:g}] s holds {:g} s of uniformly spaced samples, less than one period "
            "({:g} s) at {:g} Hz",
            w.t_a, w.t_b, span, 1.0 / cutoff_hz, cutoff_hz);
      else
        m.high_frequency_share = ch.control_high_frequency_share;
    } catch (const std::exception& e) {
      m.chattering_reason = m.high_frequency_reason = e.what();
    }
  }
  if (event_mode) {
    try {
      m.sliding_time_fraction = sliding_time_fractions(run, w);
    } catch (const std::exception& e) {
      m.sliding_reason = e.what();
    }
  }
  return m;
}

RotorClampUse rotor_clamp_use(const RunResult& run, const Scenario& scenario) {
  RotorClampUse use;
  if (scenario.actuator.kind != ActuatorKind::kIdeal) return use;
  const RotorAllocation allocation(scenario.vehicle);
  bool previous = false;
  for (std::size_t i = 0; i < run.step_t.size(); ++i) {
    const Inputs u{run.step_control(i, 0), run.step_control(i, 1), run.step_control(i, 2), run.step_control(i, 3)};
    const auto squared = allocation.squared_speeds(u);
    const bool clamped = *std::min_element(squared.begin(), squared.end()) < 0.0;
    if (clamped) {
      ++use.steps;
      if (!previous) ++use.intervals;
      if (std::isnan(use.first_t)) use.first_t = run.step_t[i];
    }
    previous = clamped;
  }
  return use;
}

}  // namespace quadsim
