#pragma once
// Shared by the explicit Runge-Kutta backends (rk45, rk4): what happens after every
// accepted step [t_a, t_b] — locate root-function crossings on the step's interpolant,
// sample the requested output times on it, record the step. CVODE does all of this
// itself (CVodeRootInit, CVodeGetDky).

#include <concepts>
#include <type_traits>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "integrators/integrator.hpp"
#include "integrators/ode_system.hpp"

namespace quadsim {

// x(t) for t in the current accepted step [t_a, t_b] (dense output / Hermite cubic): a
// reference to the integrator's callable f(t, x), valid while the step is handled (it is
// never stored). Not a std::function, which would allocate for every step whose callable
// captures more than two pointers.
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

// The system as odeint's callable sys(x, dxdt, t), counting evaluations in
// stats.rhs_evals (rk45, rk4).
inline auto counted_rhs(const OdeSystem& system, IntegratorStats& stats) {
  return [&system, &stats](const std::vector<double>& x, std::vector<double>& dxdt, double t) {
    ++stats.rhs_evals;
    system.rhs(t, x, dxdt);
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

// Post-processing of the accepted steps of an explicit one-step method; fills result.
class AcceptedStepHandler {
 public:
  // Samples the output times equal to t0 (with x0), records t0 if options.record_steps.
  AcceptedStepHandler(std::string_view integrator_name, const OdeSystem& system,
                      const IntegratorOptions& options, double t0, std::span<const double> x0,
                      std::span<const double> output_times, IntegrationResult& result);

  // Throws StepBudgetExceeded ("MAX_STEPS") if options.max_steps steps are used up at t,
  // and IntegrationError "TIME_BUDGET" past options.deadline.
  void check_step_budget(double t, double t_end) const;

  // Checks x_b is finite (IntegrationError "NON_FINITE"), counts the step, locates roots,
  // samples outputs <= min(t_b, t_root). Returns true when stopped at a root; with
  // options.stop_at_roots == false records every root of the step and returns false.
  bool on_accepted_step(double t_a, double t_b, std::span<const double> x_b,
                        const StepInterpolant& x_of_t);

  // Marks the run as having reached t_end with state x_end.
  void finish(double t_end, std::span<const double> x_end);

  // Runs the integrator's step loop `steps()`; an IntegrationError thrown from it (by
  // this handler, the root locator or the integrator) leaves with the outputs, steps
  // and statistics accumulated so far.
  template <class StepLoop>
  void run(StepLoop&& steps) {
    try {
      steps();
    } catch (IntegrationError& error) {
      keep_partial_result(error);
      throw;
    }
  }

 private:
  void keep_partial_result(IntegrationError& error);
  void sample_outputs_until(double t, double t_b, std::span<const double> x_b,
                            const StepInterpolant& x_of_t);

  std::string_view name_;
  const IntegratorOptions& options_;
  std::span<const double> output_times_;
  std::size_t next_output_ = 0;
  IntegrationResult& result_;
  RootLocator roots_;
  std::vector<double> x_sample_;
};

}  // namespace quadsim
