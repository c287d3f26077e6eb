#pragma once
// The integrator study (how much of a run's chattering is the controller's and how
// much the integrator's): what one run of the sweep shows against the reference, and
// the verdict over the whole sweep. Pure functions of recorded runs.

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "quadsim/analysis/metrics.hpp"
#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/simulation.hpp"

namespace quadsim::study {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The reference run of docs/model.md §10: cvode_bdf at rtol 1e-12, atol 1e-14 (= rtol * kAtolPerRtol).
inline constexpr double kReferenceRtol = 1e-12;
// atol = rtol * kAtolPerRtol for every adaptive run, the reference included.
inline constexpr double kAtolPerRtol = 1e-2;
// A chattering figure that stays within this share of the integrator's tightest run at
// every setting of its sweep is reported as not changed by that integrator.
inline constexpr double kAgreementShare = 0.05;
// Control channel shown in the table and the verdict: U2, the roll input (N).
inline constexpr std::size_t kShownControl = 1;

// One setting of the sweep.
struct Setting {
  std::string integrator;
  double rtol = kNaN;  // adaptive methods
  double atol = kNaN;
  double h = kNaN;  // fixed-step methods (s)
  bool reference = false;
};

// The numbers in names of runs and table labels, one notation for each quantity:
// tolerances always in scientific notation, 1e-4 -> "1e-4", 2.5e-5 -> "2.5e-5"; steps
// always in decimals, 1e-5 -> "0.00001", 0.00025 -> "0.00025"; six significant digits,
// as {:g}.
std::string scientific(double v);
std::string decimal(double v);
// "reference", "rk4_h0.001", "cvode_bdf_rtol1e-4", "cvode_bdf_rtol1e-6".
std::string run_name(const Setting& s);
// "h 0.001" or "rtol 1e-6".
std::string setting_label(const Setting& s);

// Everything the table, the verdict and the `study.*` attributes need from one run.
struct Summary {
  Setting setting;
  std::string name;
  RunStatus status;
  Window accuracy_window;
  std::array<double, 12> max_error{};        // per plant state, on accuracy_window
  double max_error_angles_positions = kNaN;  // max over even columns (rad and m mixed)
  double max_error_rates = kNaN;             // max over odd columns (rad/s and m/s)
  Window tracking_window;                    // the whole run
  double rms_position_error = kNaN;          // on tracking_window (m)
  double max_position_error = kNaN;          // (m)
  double rms_position_error_change = kNaN;   // relative to the reference's
  Window chattering_window;
  std::array<double, 4> tv_grid{}, tv_steps{};
  std::array<double, 6> zc_grid{}, zc_steps{};
  std::array<double, 4> hf_share{};
  std::array<long, 5> events_by_kind{};  // cross, enter / leave sliding, enter / leave second-order sliding
  IntegratorStats stats;

  bool ok() const { return status.ok(); }
};

long event_count(const Summary& s);

// One run against the reference (nullptr: the reference itself, no accuracy).
Summary summarize(const Setting& setting, const Scenario& scenario, const RunResult& run,
                  const RunResult* reference, const Summary* reference_summary);

struct StudyData {
  const std::vector<Summary>& summaries;
  const std::vector<RunResult>& runs;  // grid signals of every run, same order
  const Summary& reference;
  const RunResult& reference_run;
  const Scenario& reference_scenario;
  const std::vector<std::string>& integrators;
  bool event = false;
};

struct Verdict {
  std::string text;
  // The tightest runs agree with each other far better than with the reference.
  bool reference_outlier = false;
};

// Statements about what the numbers show: per integrator, the change of the chattering
// figure over its sweep (against its own tightest run) and of the state error (with
// the measured order of fixed-step methods); then the tightest runs of all
// integrators against each other and the reference.
Verdict verdict(const StudyData& d);

// Number formatting of the study's tables: "-" for a non-finite value.
std::string num(double v, const char* spec = "{:.2e}");
std::string percent(double share);  // "+1.5%"

}  // namespace quadsim::study
