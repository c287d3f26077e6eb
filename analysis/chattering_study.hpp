#pragma once
// The chattering study (docs/model.md §16): where the chattering of a sliding-mode run
// comes from. A grid over reaching law x switching treatment (ideal sign in the RHS or in
// event mode, boundary layers, a sampled controller) x integrator on one scenario, each
// cell measured against a tight reference of the same controller; and Levant's accuracy
// orders measured under sampling. The grid, the scenarios it makes and the summaries of
// recorded runs; running and writing are the binary's.

#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "quadsim/analysis/metrics.hpp"
#include "quadsim/analysis/order_fit.hpp"
#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/simulation.hpp"

namespace quadsim::chattering {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// How the switching is treated (docs/model.md §7, §15).
struct Treatment {
  std::string name;  // "sign", "sign_event", "sat_1e-2", "tanh_1e-3", "sampled_1kHz", ...
  Switching switching = Switching::kSign;
  SwitchingMode mode = SwitchingMode::kSmooth;
  double epsilon = kNaN;      // boundary layer (sat, tanh)
  double sample_rate = 0.0;   // Hz; > 0: the sampled controller with sign
  Discretization discretization = Discretization::kExplicit;  // of the sampled sign (docs/model.md §15.5)
};

// One integrator setting of the grid.
struct IntegratorSetting {
  std::string name;        // "cvode_bdf", "rk45", "rk4_h1e-3", ...
  std::string integrator;  // registry name
  double rtol = kNaN, atol = kNaN, h = kNaN;
};

// The default grid: nominal, adaptive_integral, super_twisting; sign, sign_event,
// sat and tanh at 1e-1, 1e-2, 1e-3, sampled at 100 Hz, 1 kHz, 10 kHz with the explicit and
// the implicit discretisation (sampled_..., sampled_implicit_...); cvode_bdf,
// cvode_adams, rk45 (rtol 1e-6, atol 1e-8), rk4 at h 1e-3 and 1e-4.
std::vector<ReachingLaw> default_laws();
std::vector<Treatment> default_treatments();
std::vector<IntegratorSetting> default_integrators();
// The --quick grid: nominal and super_twisting; sign, sign_event, tanh_1e-2, sampled_1kHz,
// sampled_implicit_1kHz; rk45 and rk4_h1e-3.
std::vector<ReachingLaw> quick_laws();
std::vector<Treatment> quick_treatments();
std::vector<IntegratorSetting> quick_integrators();

// Look-ups by name; throw ConfigError listing the valid names.
ReachingLaw law_by_name(const std::string& name);
Treatment treatment_by_name(const std::string& name);
IntegratorSetting integrator_by_name(const std::string& name);

// The scenario of one cell: base with the law, the treatment and the integrator setting.
Scenario cell_scenario(const Scenario& base, ReachingLaw law, const Treatment& t, const IntegratorSetting& s);

// The tight reference of a (law, treatment): the same controller with cvode_bdf at rtol
// 1e-12, atol 1e-14; the sampled controller with rk45 at the same tolerances and at least
// four steps per period (every sample restarts the integrator, where a one-step method
// loses nothing); the ideal sign in the RHS against the exact solution of the
// discontinuous system, event mode's.
struct ReferenceRun {
  std::string name;  // "<law>/<treatment of the reference>/<integrator>"
  std::string treatment;
  Scenario scenario;
};
ReferenceRun reference_for(const Scenario& base, ReachingLaw law, const Treatment& t);
inline constexpr double kReferenceRtol = 1e-12;
inline constexpr double kReferenceAtol = 1e-14;

// What a cell shows: everything the summary table, the Markdown table and the heat maps
// hold. NaN where the run did not reach the figure's window.
struct CellSummary {
  std::string law, treatment, integrator, reference;
  RunStatus status;
  IntegratorStats stats;
  long samples = 0;
  Window window;                                     // chattering, tracking, amplitudes
  std::array<double, 4> tv_grid{}, tv_steps{};       // total variation of U1..U4 per second
  std::array<double, 6> zc_grid{}, zc_steps{};       // zero crossings of S_j per second
  std::array<double, 4> hf_share{};                  // spectral share of U_k above 5 Hz (grid)
  std::array<double, 6> s_amplitude{};               // max |S_j| on the window, accepted steps
  std::array<double, 6> s_dot_amplitude{};           // max |S_j_dot| on the window, accepted steps
  double rms_position_error = kNaN, max_position_error = kNaN;  // on the window (m)
  // max |x - x_ref| over the whole run: angles and positions (even state columns), rates.
  double error_angles_positions = kNaN, error_rates = kNaN;
  std::string name() const { return law + "/" + treatment + "/" + integrator; }
};

// reference: the reference run's grid (nullptr or a failed reference: no error figures).
CellSummary summarize_cell(const std::string& law, const std::string& treatment, const std::string& integrator,
                           const std::string& reference_name, const Scenario& scenario, const RunResult& run,
                           const RunResult* reference);

// max |column| of table over the rows whose time lies in window (NaN if none).
double max_abs_in_window(const std::vector<double>& t, const Table& table, std::size_t column, Window window);

// The accepted-step rows of a run in [t_a, t_b]: the zoomed control signals.
struct Zoom {
  std::vector<double> t;
  Table control, surface;
};
Zoom zoom(const RunResult& run, Window window);

// ---- Levant's accuracy orders (docs/model.md §16.3) ----------------------------------

// Sampling periods tau of the measurement (s), and the --quick subset.
std::vector<double> accuracy_periods();
std::vector<double> quick_accuracy_periods();

// The run of one point: the paper scenario (base) with law, sign sampled at 1/tau with the
// discretisation d, rk45 at rtol 1e-10, atol 1e-12.
Scenario accuracy_scenario(const Scenario& base, ReachingLaw law, double tau,
                           Discretization d = Discretization::kExplicit);

// The measured amplitudes of one run on the steady-state window.
struct AccuracyPoint {
  double tau = kNaN;
  double s_z = kNaN, s_psi = kNaN, s_dot_z = kNaN, s_dot_psi = kNaN;  // max |S|, max |S_dot|
  // super_twisting: max over the whole run of |p - p_event| (m), p the position and
  // p_event that of the event-mode run (event_reference_scenario); NaN for the others.
  double distance_to_event = kNaN;
};

// The event-mode run of super-twisting the sampled schemes are measured against as tau -> 0
// (docs/event_mode.md §10): rk45 at rtol 1e-8, atol 1e-12, the reference of the grid's
// super_twisting/sign_event cells.
Scenario event_reference_scenario(const Scenario& base);
// max_i max_c |a.state(i, c) - b.state(i, c)| over the position columns x, y, z, on the
// output samples both runs have.
double position_distance(const RunResult& a, const RunResult& b);
AccuracyPoint accuracy_point(double tau, const Scenario& scenario, const RunResult& run);

// Fitted slopes against tau, with Levant's: sign 1 (S), 0 (S_dot); super-twisting 2, 1.
struct AccuracyOrders {
  ReachingLaw law;
  Discretization discretization = Discretization::kExplicit;
  std::vector<AccuracyPoint> points;
  OrderFit s_z, s_psi, s_dot_z, s_dot_psi;
  OrderFit distance_to_event;  // super_twisting only
  double theory_s = kNaN, theory_s_dot = kNaN;
};
// The theory columns are Levant's orders of the law, for either discretisation: the
// implicit first-order law keeps S within T sup |d| (order 1, half the explicit constant)
// and does better than Levant's S_dot order (1 against 0); implicit super-twisting keeps
// 2 and 1 with smaller constants (docs/model.md §15.5, §16.3).
AccuracyOrders fit_accuracy_orders(ReachingLaw law, const std::vector<AccuracyPoint>& points,
                                   Discretization d = Discretization::kExplicit);
// "nominal", "super_twisting", "nominal_implicit", "super_twisting_implicit": the group of
// /accuracy_orders/ and the table's label.
std::string accuracy_label(ReachingLaw law, Discretization d);

}  // namespace quadsim::chattering
