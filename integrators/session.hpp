#pragma once
// A stepping integrator (docs/model.md §8.4): begun at (t0, x0), advanced to one boundary
// after another, stopped at root-function crossings, restarted with reset(t, x) at a
// discontinuity (a sample of a digital controller, a switching event) without being
// built again. Every accepted step goes to a StepObserver with its interpolant, so that
// the caller samples its own output grid. One interface for all four integrators.

#include <atomic>
#include <chrono>
#include <concepts>
#include <algorithm>
#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "quadsim/integrators/integrator.hpp"
#include "quadsim/integrators/ode_system.hpp"
#include "quadsim/integrators/run_status.hpp"

namespace quadsim {

// x(t) for t in the step being reported (dense output, CVodeGetDky, the Hermite cubic):
// a reference to the integrator's callable f(t, x), valid while the step is handled (it
// is never stored). Not a std::function, which would allocate for every step whose
// callable captures more than two pointers.
class StepInterpolant {
 public:
  template <class F>
    requires(!std::is_same_v<std::remove_cv_t<F>, StepInterpolant> && std::invocable<F&, double, std::span<double>>)
  StepInterpolant(F& f)  // implicit, as the callable is passed where one is expected
      : object_(&f), call_([](const void* object, double t, std::span<double> x) {
          (*static_cast<F*>(const_cast<void*>(object)))(t, x);
        }) {}
  void operator()(double t, std::span<double> x) const { call_(object_, t, x); }

 private:
  const void* object_;
  void (*call_)(const void*, double, std::span<double>);
};

// One accepted step as a session reports it, or its part up to the root where the
// session stopped: the state x at t, and x(s) for s in [t_start, t] from x_at.
struct StepView {
  double t_start = 0.0;          // s
  double t = 0.0;                // s
  std::span<const double> x;     // at t
  bool step_end = true;          // t ends an accepted step; false: a root inside the step
  const StepInterpolant* x_at = nullptr;  // valid during the call only
};

// Sees every step a session takes, in order (odeint's observer, Drake's publish).
class StepObserver {
 public:
  virtual ~StepObserver() = default;
  virtual void on_step(const StepView& step) = 0;
};

// The limits every session checks before each step (odeint's max_step_checker, with a
// wall-clock deadline and a stop request): the accepted steps of the whole session,
// resets included, the deadline and the stop flag. Unset (the defaults), no limit is
// checked, no clock and no flag read.
class StepLimits {
 public:
  StepLimits() = default;
  StepLimits(long max_steps, std::optional<std::chrono::steady_clock::time_point> deadline,
             const std::atomic<bool>* stop = nullptr)
      : max_steps_(max_steps), deadline_(deadline), stop_(stop) {}
  long max_steps() const { return max_steps_; }
  const std::optional<std::chrono::steady_clock::time_point>& deadline() const { return deadline_; }
  const std::atomic<bool>* stop() const { return stop_; }
  // Whether any limit is set (a backend that must ask for each step to check them).
  bool any() const { return max_steps_ > 0 || deadline_ || stop_ != nullptr; }
  // Throws interrupted once the stop flag is true, time_budget_exceeded past the deadline
  // and step_budget_exceeded when `steps` accepted steps have used up max_steps (messages
  // of integrators/integrator.hpp).
  void check(std::string_view who, long steps, double t, double t_end) const;

 private:
  long max_steps_ = 0;  // 0: no budget
  std::optional<std::chrono::steady_clock::time_point> deadline_;
  const std::atomic<bool>* stop_ = nullptr;
};

// What advance_to() ended with.
struct Advance {
  enum class Outcome {
    kReached,  // t_boundary reached
    kRoot,     // a root function crossed zero at t (roots_found says which, and how)
    kFailed,   // a numerical failure or a limit: status says why, flag names it
  };
  Outcome outcome = Outcome::kReached;
  double t = 0.0;                  // s: where the session stands
  std::span<const double> x;       // the state there (the session's, valid until its next call)
  std::span<const int> roots_found;  // kRoot: per root function +1 rising, -1 falling, 0 none
  RunStatus status;                // kFailed: code, t_reached and message
  std::string flag;                // kFailed: the integrator's flag (e.g. "CV_CONV_FAILURE", "MAX_STEPS")
};

// A session integrates one OdeSystem, which must outlive it. Not copyable; one thread at
// a time. Public calls forward to the backend's private hooks, so that the rules below
// are written once:
// - advance_to(t_b) takes steps until t_b (kReached; the last step lands on t_b), a root
//   (kRoot: the session stands at the located crossing, inside the last step), or a
//   failure (kFailed). Called again after a root, it goes on from there without a
//   restart; root functions exactly zero at a start or a reported root stay quiet until
//   they have left zero.
// - reset(t, x) restarts the method at (t, x) (CVodeReInit; the Runge-Kutta steppers
//   start anew): the same as a new session started there, but that the statistics go on
//   adding up and nothing is allocated again. The system may have changed its behaviour
//   (a new mode, new held inputs) but not its dimension or root count.
// - After kFailed, only reset() (or destruction) is allowed.
class IntegratorSession {
 public:
  virtual ~IntegratorSession() = default;
  IntegratorSession(const IntegratorSession&) = delete;
  IntegratorSession& operator=(const IntegratorSession&) = delete;

  std::string_view name() const { return name_; }
  const OdeSystem& system() const { return system_; }
  const IntegratorOptions& options() const { return options_; }
  double t() const { return t_; }
  std::span<const double> x() const { return x_; }
  // Every segment's statistics added up; wall_time_s is the time spent in the session's calls.
  IntegratorStats stats() const;

  void set_observer(StepObserver* observer) { observer_ = observer; }
  void set_limits(const StepLimits& limits) { limits_ = limits; }
  const StepLimits& limits() const { return limits_; }

  // Throws std::invalid_argument for a boundary before t() or not finite, or, after a
  // root, inside the rest of the step the root was found in (before committed_to():
  // reset() at the root first, or advance to a later boundary).
  Advance advance_to(double t_boundary);
  // How far the method has integrated: t(), or after a root the end of the step it was
  // found in (the Runge-Kutta step stopped inside, CVODE's internal time).
  virtual double committed_to() const { return t_; }
  // How the method restarts: its first step estimated anew (as a new session would), or
  // the step size it had reached (a restart at a discontinuity of the right-hand side
  // only, such as a sample of a digital controller: the solution is continuous and its
  // scale unchanged, and the error test still rejects a step too long for the restart).
  // kKeepStep applies to the one-step methods (rk45; rk4's step is h anyway). CVODE
  // restarts at order 1, whatever it was before, and there its own estimate suits
  // better than the step of a higher order (docs/model.md §8.4): it estimates again.
  enum class Restart { kEstimate, kKeepStep };
  // Throws std::invalid_argument for a state of the wrong size or not finite.
  void reset(double t, std::span<const double> x, Restart restart = Restart::kEstimate);

 protected:
  IntegratorSession(std::string_view name, const OdeSystem& system, const IntegratorOptions& options, double t0,
                    std::span<const double> x0);

  // For the backends: hand a step to the observer; check the limits before a step;
  // record where the session stands; the roots found at a kRoot stop.
  void report(const StepView& step) const {
    if (observer_ != nullptr) observer_->on_step(step);
  }
  void check_limits(long steps, double t, double t_boundary) const { limits_.check(name_, steps, t, t_boundary); }
  void stand_at(double t, std::span<const double> x);
  std::vector<int>& roots_found() { return roots_found_; }

 private:
  friend class Integrator;  // adds the time its start() spent building the session
  void add_wall_time(double seconds) { wall_time_s_ += seconds; }
  virtual Advance::Outcome do_advance(double t_boundary) = 0;
  virtual void do_reset(double t, std::span<const double> x, Restart restart) = 0;
  virtual IntegratorStats do_stats() const = 0;

  std::string name_;
  const OdeSystem& system_;
  IntegratorOptions options_;
  StepObserver* observer_ = nullptr;
  StepLimits limits_;
  double t_ = 0.0;
  std::vector<double> x_;
  std::vector<int> roots_found_;
  bool failed_ = false;
  double wall_time_s_ = 0.0;  // spent in the constructor, advance_to and reset
};

// The sessions of the backends (integrators/{cvode,rk45,rk4}_integrator.cpp). Prefer
// Integrator::start (integrators/integrator.hpp), which checks its arguments.
std::unique_ptr<IntegratorSession> make_rk45_session(const OdeSystem& system, const IntegratorOptions& options,
                                                     double t0, std::span<const double> x0);
std::unique_ptr<IntegratorSession> make_rk4_session(const OdeSystem& system, const IntegratorOptions& options,
                                                    double t0, std::span<const double> x0);

}  // namespace quadsim
