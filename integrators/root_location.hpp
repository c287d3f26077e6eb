#pragma once
// Shared by the explicit Runge-Kutta backends (rk45, rk4): what happens after every
// accepted step [t_a, t_b] — locate root-function crossings on the step's interpolant,
// report the step to the session's observer. CVODE does all of this itself
// (CVodeRootInit, CVodeGetDky).

#include <concepts>
#include <type_traits>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "quadsim/integrators/integrator.hpp"
#include "quadsim/integrators/ode_system.hpp"
#include "quadsim/integrators/session.hpp"

namespace quadsim {

// The system as odeint's callable sys(x, dxdt, t), counting evaluations in
// stats.rhs_evals (rk45, rk4); x and dxdt are any contiguous containers of doubles
// (std::vector, std::array).
inline auto counted_rhs(const OdeSystem& system, IntegratorStats& stats) {
  return [&system, &stats](const auto& x, auto& dxdt, double t) {
    ++stats.rhs_evals;
    system.rhs(t, std::span<const double>(x), std::span<double>(dxdt));
  };
}

// Brackets sign changes of g(t, x) between the ends of each accepted step and locates
// them with TOMS 748 (Alefeld, Potra, Shi 1995) on g(t, x_of_t(t)). A non-finite g
// value, at a step end or while locating, throws IntegrationError "NON_FINITE".
class RootLocator {
 public:
  // Evaluates g(t0, x0). A function exactly zero there stays inactive until it is
  // non-zero at the end of some step. Every g evaluation increments root_evals.
  RootLocator(std::string_view integrator_name, const OdeSystem& system, double time_tol,
              double t0, std::span<const double> x0, long& root_evals);

  bool empty() const { return g_lo_.empty(); }

  // The earliest crossing in (t_a, t_b] that respects root_directions(), at a time on
  // the far side of the sign change; every function whose crossing lies within
  // time_tol of it is reported. Without a crossing, the end values become the start
  // values of the next step.
  std::optional<RootEvent> check_step(double t_a, double t_b, std::span<const double> x_b,
                                      const StepInterpolant& x_of_t);

  // After check_step (or next_crossing) returned a crossing at t_r: the earliest one in
  // (t_r, t_b] of the same step, for integration that goes on past roots. A function
  // reported at t_r is not reported again until it has left zero on its new side.
  std::optional<RootEvent> next_crossing(const StepInterpolant& x_of_t);

 private:
  std::optional<RootEvent> search(const StepInterpolant& x_of_t);
  void evaluate(double t, std::span<const double> x, std::vector<double>& g) const;

  std::string_view name_;
  const OdeSystem& system_;
  double time_tol_;  // s
  std::vector<int> directions_;
  // The part (t_lo_, t_hi_] of the current step still to be searched, g at its ends.
  double t_lo_ = 0.0;  // s
  double t_hi_ = 0.0;  // s
  std::vector<double> g_lo_;
  std::vector<double> g_hi_;
  std::vector<bool> active_;
  std::optional<RootEvent> last_crossing_;  // returned by the last search, if any
  long& root_evals_;
  // Work space (search() runs after every step: no allocation there).
  std::vector<double> g_trial_;
  std::vector<double> x_trial_;
  std::vector<double> t_root_;
  std::vector<int> direction_;
};

// The part of the explicit Runge-Kutta sessions (rk45, rk4) that follows every accepted
// step [t_a, t_b]: the end state checked, the step counted, root-function crossings
// located on the step's interpolant, the step reported to the observer (up to the root
// where the session stops). CVODE does the same itself (CVodeRootInit, CVodeGetDky).
class ExplicitStepSession : public IntegratorSession {
 protected:
  // Evaluates the root functions at (t0, x0).
  ExplicitStepSession(std::string_view name, const OdeSystem& system, const IntegratorOptions& options, double t0,
                      std::span<const double> x0);

  // Before every step: the session's limits (StepLimits) at t.
  void check_step(double t, double t_boundary) const { check_limits(stats_.steps, t, t_boundary); }

  // After an accepted step [t_a, t_b] ending at x_b (which must stay where it is until
  // the next step): throws IntegrationError "NON_FINITE" for a non-finite x_b, counts the
  // step, locates the earliest root. Without one, reports the step and returns false.
  // With one, reports the step up to it, stands at the root (roots_found() set) and
  // returns true: the step's rest is handled by resume_step() at the next advance.
  bool accept_step(double t_a, double t_b, std::span<const double> x_b, const StepInterpolant& x_of_t);

  // The session stopped at a root inside its last step.
  bool inside_step() const { return inside_step_; }
  double committed_to() const override { return inside_step_ ? t_b_ : t(); }
  // Goes on inside that step: the next root in its rest (stands there, true), or the rest
  // reported up to the step's end (false: the caller completes the step).
  bool resume_step(const StepInterpolant& x_of_t);

  // reset(): the root functions evaluated at the new start (t, x).
  void restart_roots(double t, std::span<const double> x);

  IntegratorStats stats_;  // counted by the backend (steps, rejections, evaluations) and here

 private:
  IntegratorStats do_stats() const override { return stats_; }
  // Stands at the crossing's time, the state there from x_b or the interpolant.
  void stop_at(const RootEvent& crossing, double t_a, const StepInterpolant& x_of_t);

  std::optional<RootLocator> roots_;
  bool inside_step_ = false;
  double t_b_ = 0.0;  // s, of the step stopped inside
  std::span<const double> x_b_;
  std::vector<double> x_root_;
};

}  // namespace quadsim
