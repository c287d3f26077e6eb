#pragma once
// One interface for every time integrator (docs/model.md §8). Integrators know nothing
// about quadrotors: they integrate any OdeSystem.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "quadsim/integrators/ode_system.hpp"
#include "quadsim/integrators/run_status.hpp"

namespace quadsim {

struct IntegratorOptions {
  double rtol = 1e-6;           // relative tolerance (adaptive methods)
  double atol = 1e-8;           // absolute tolerance, every component (adaptive methods)
  // Absolute tolerance per component (adaptive methods); empty: atol for every
  // component. Otherwise one finite entry > 0 per state component, and atol is unused.
  std::vector<double> atol_vector = {};
  double h = 1e-3;              // fixed step of rk4 (s)
  long max_steps = 1'000'000;   // budget of accepted steps of one session (one integrate() call)
  double h_initial = 0.0;       // first trial step (s); 0 lets the method choose
  // With h_initial = 0, the adaptive methods estimate their first step for an
  // integration over [t0, t0 + initial_time_scale] (s); 0 means [t0, t_end]. CVODE
  // takes t0 + initial_time_scale as the tout of its first call (CV_ONE_STEP reads
  // tout only there; its estimate stays below a tenth of the interval), rk45 keeps
  // its starting step within the interval. The output times never set it: they do
  // not drive the steps.
  double initial_time_scale = 0.0;
  double h_max = 0.0;           // largest step (s); 0 means unlimited
  bool record_steps = false;    // keep the state at every accepted step
  // rk45 / rk4: roots are bracketed on the step's interpolant and located to this
  // absolute time tolerance (s). CVODE uses its own (about 100 * unit roundoff * |t|).
  double root_time_tol = 1e-12;
  // true: integrate() stops at the first root (StopReason::kRoot). false: every root
  // crossing is recorded in IntegrationResult::root_events and the integration goes on
  // to t_end, from the step that contained the root (no restart).
  bool stop_at_roots = true;
  // Wall-clock deadline of the integration (not a configuration key: simulate() sets it
  // from RunOptions::wall_time_budget_s). Checked before every step; past it the
  // integration ends with IntegrationError TIME_BUDGET. Unset, no clock is read and the
  // result depends on nothing but the inputs.
  std::optional<std::chrono::steady_clock::time_point> deadline = std::nullopt;
  // A stop request (not a configuration key: simulate() sets it from RunOptions::stop),
  // read (relaxed) before every step; once it holds true the integration ends with
  // IntegrationError INTERRUPTED. Unset, nothing is read.
  const std::atomic<bool>* stop = nullptr;
};

// The statistics of every run (docs/model.md §8), under the names of the HDF5 attributes.
struct IntegratorStats {
  long steps = 0;                           // accepted steps
  long rejected_steps = 0;                  // error-test failures
  long rhs_evals = 0;                       // f evaluations (incl. Jacobian difference quotients)
  long jacobian_evals = 0;
  long nonlinear_iterations = 0;            // CVODE only
  long nonlinear_convergence_failures = 0;  // CVODE only
  long root_evals = 0;                      // g evaluations
  long events = 0;                          // roots located (= root_events.size())
  double wall_time_s = 0.0;

  IntegratorStats& operator+=(const IntegratorStats& other);
};

// Receives one sample (t, x) as an integration produces it.
using SampleObserver = std::function<void(double t, std::span<const double> x)>;

// Row-major samples of a trajectory: t[i] and x[i * dim .. i * dim + dim). With an
// observer, push() hands every sample to it instead of storing it (streamed output:
// memory independent of the horizon); pushed() counts the samples either way.
struct Trajectory {
  std::size_t dim = 0;
  std::vector<double> t;
  std::vector<double> x;
  SampleObserver observer;
  std::size_t pushed_count = 0;

  std::size_t size() const { return t.size(); }
  std::size_t pushed() const { return pushed_count; }
  std::span<const double> state(std::size_t i) const { return {x.data() + i * dim, dim}; }
  void push(double time, std::span<const double> state);
  void append(const Trajectory& other);
};

// Where integrate() delivers the output samples and accepted steps: observers instead
// of IntegrationResult::output / steps (which then stay empty).
struct IntegrationObservers {
  SampleObserver output;
  SampleObserver step;
};

enum class StopReason {
  kReachedEnd,  // t_end reached
  kRoot,        // a root function crossed zero at t_stop
};

// A located root: every root function whose crossing lies at t (within the
// integrator's root-location accuracy).
struct RootEvent {
  double t = 0.0;                // s
  std::vector<int> roots_found;  // per root function: +1 rising, -1 falling, 0 none
};

struct IntegrationResult {
  StopReason stop = StopReason::kReachedEnd;
  double t_stop = 0.0;
  std::vector<double> x_stop;
  // Per root function, at t_stop when stop == kRoot: +1 rising, -1 falling, 0 none.
  std::vector<int> roots_found;
  // Every root located, in time order: the one stop when options.stop_at_roots, all
  // crossings up to t_end otherwise.
  std::vector<RootEvent> root_events;
  Trajectory output;  // the requested output times that are <= t_stop
  Trajectory steps;   // t0 and every accepted step, when options.record_steps
  IntegratorStats stats;
};

// A numerical failure (CVODE error flag, non-finite state, step size underflow). It
// carries a RunStatus code, the integrator's flag name (e.g. "CV_CONV_FAILURE",
// "MAX_STEPS") and what the integration had produced before the failure: the samples
// at the requested output times it had passed, the accepted steps (when
// options.record_steps) and the statistics up to the failure, so that a failed run can
// still be recorded up to its blow-up.
class IntegrationError : public std::runtime_error {
 public:
  IntegrationError(RunStatus::Code code, const std::string& what, double t_reached, std::string flag)
      : std::runtime_error(what),
        code_(code),
        t_reached_(t_reached),
        flag_(std::move(flag)),
        partial_(std::make_shared<Partial>()) {}
  RunStatus::Code code() const { return code_; }
  double t_reached() const { return t_reached_; }
  const std::string& flag() const { return flag_; }  // e.g. "CV_TOO_MUCH_WORK"
  RunStatus status() const { return {code_, t_reached_, what()}; }

  // The output times <= the last point reached before the failure (all finite).
  const Trajectory& output() const { return partial_->output; }
  // t0 and every accepted step before the failure, when options.record_steps.
  const Trajectory& steps() const { return partial_->steps; }
  const IntegratorStats& stats() const { return partial_->stats; }

  // Set by the integrator that failed, before the error leaves Integrator::integrate.
  void set_partial(Trajectory output, Trajectory steps, const IntegratorStats& stats) {
    partial_->output = std::move(output);
    partial_->steps = std::move(steps);
    partial_->stats = stats;
  }
  void set_wall_time(double wall_time_s) { partial_->stats.wall_time_s = wall_time_s; }

 private:
  struct Partial {
    Trajectory output;
    Trajectory steps;
    IntegratorStats stats;
  };
  RunStatus::Code code_;
  double t_reached_;
  std::string flag_;
  // Shared, so that copying the exception (as throw and std::exception_ptr may) stays
  // cheap and cannot throw; copies see the same partial result.
  std::shared_ptr<Partial> partial_;
};

// options.max_steps accepted steps were taken before t_end (code kMaxSteps, flag
// "MAX_STEPS").
class StepBudgetExceeded : public IntegrationError {
 public:
  StepBudgetExceeded(const std::string& what, double t_reached)
      : IntegrationError(RunStatus::Code::kMaxSteps, what, t_reached, "MAX_STEPS") {}
};

// The messages of the common failures, built here only.
//   "<who>: MAX_STEPS: step budget exhausted: <steps> accepted steps (max_steps = <budget>)
//    reached t = <t> < t_end = <t_end><context>"
StepBudgetExceeded step_budget_exceeded(std::string_view who, long steps, long budget, double t_reached,
                                        double t_end, std::string_view context = {});
//   "<who>: TIME_BUDGET: wall-time budget exhausted at t = <t> < t_end = <t_end> after <steps>
//    accepted steps<context>" (code kTimeBudget, flag "TIME_BUDGET").
IntegrationError time_budget_exceeded(std::string_view who, long steps, double t_reached, double t_end,
                                      std::string_view context = {});
//   "<who>: INTERRUPTED: stopped on request at t = <t> < t_end = <t_end> after <steps>
//    accepted steps<context>" (code kInterrupted, flag "INTERRUPTED").
IntegrationError interrupted(std::string_view who, long steps, double t_reached, double t_end,
                             std::string_view context = {});
//   "<who>: NON_FINITE <what> at t = <t><detail>"; t_reached: the last point known finite.
IntegrationError non_finite(std::string_view who, std::string_view what, double t, double t_reached,
                            std::string_view detail = {});

class IntegratorSession;

class Integrator {
 public:
  explicit Integrator(const IntegratorOptions& options);
  virtual ~Integrator() = default;

  virtual std::string_view name() const = 0;
  const IntegratorOptions& options() const { return options_; }

  // A stepping session of this method on `system` from (t0, x0) (integrators/session.hpp),
  // with the step budget options.max_steps and options.deadline as its limits. Throws
  // std::invalid_argument for a state of the wrong size or not finite, and for
  // options.atol_vector of the wrong size. The system must outlive the session.
  std::unique_ptr<IntegratorSession> start(const OdeSystem& system, double t0, std::span<const double> x0) const;

  // Integrates system from (t0, x0) towards t_end > t0 in one call, over a session.
  // output_times must be non-decreasing and inside [t0, t_end]; the samples are
  // interpolated (dense output / CVodeGetDky / Hermite), never obtained by forcing steps
  // onto the grid.
  // If the system has root functions, integration stops at the first accepted
  // crossing (respecting root_directions()), or with options.stop_at_roots == false
  // records every crossing and continues; a root function that is exactly zero at t0
  // (or at a recorded root) is not reported until it has become non-zero. Output times
  // <= t_stop are returned. Throws std::invalid_argument for bad arguments (including
  // options.atol_vector of the wrong size), IntegrationError / StepBudgetExceeded on
  // failure, and IntegrationError "NON_FINITE" for a non-finite state or root function;
  // the error holds the output samples, steps and statistics reached before the failure.
  // The system must outlive the call; the Integrator keeps no reference to it.
  // With observers, the output samples and accepted steps go to them as they are made
  // and IntegrationResult::output / steps (and the partial result of an error) stay empty.
  IntegrationResult integrate(const OdeSystem& system, double t0, std::span<const double> x0,
                              double t_end, std::span<const double> output_times,
                              const IntegrationObservers& observers = {}) const;

 private:
  // The backend's session, its arguments checked.
  virtual std::unique_ptr<IntegratorSession> make_session(const OdeSystem& system, double t0,
                                                          std::span<const double> x0) const = 0;
  IntegratorOptions options_;
};

// The explicit Runge-Kutta backends (integrators/rk45_integrator.cpp, rk4_integrator.cpp);
// the CVODE backend is declared in integrators/cvode_integrator.hpp. Prefer
// make_integrator (integrators/registry.hpp).
std::unique_ptr<Integrator> make_rk45_integrator(const IntegratorOptions& options);
std::unique_ptr<Integrator> make_rk4_integrator(const IntegratorOptions& options);

}  // namespace quadsim
