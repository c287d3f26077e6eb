#include "quadsim/integrators/integrator.hpp"
#include "quadsim/integrators/session.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>


namespace quadsim {
namespace {

std::string format_double(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

[[noreturn]] void throw_bad_option(std::string_view option, const std::string& value,
                                   std::string_view expected) {
  throw std::invalid_argument("IntegratorOptions." + std::string(option) + " = " + value +
                              ": expected " + std::string(expected));
}

void require_positive(std::string_view option, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw_bad_option(option, format_double(value), "a finite value > 0");
  }
}

void require_non_negative(std::string_view option, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    throw_bad_option(option, format_double(value), "a finite value >= 0 (0 = method default)");
  }
}

}  // namespace

static void check_start(const std::string& who, const OdeSystem& system, const IntegratorOptions& options, double t0,
                 std::span<const double> x0) {
  if (x0.size() != system.dimension()) {
    throw std::invalid_argument(who + "x0 has size " + std::to_string(x0.size()) +
                                ", the system has dimension " +
                                std::to_string(system.dimension()));
  }
  if (!std::all_of(x0.begin(), x0.end(), [](double v) { return std::isfinite(v); })) {
    throw std::invalid_argument(who + "x0 has a non-finite component");
  }
  const std::size_t atol_size = options.atol_vector.size();
  if (atol_size != 0 && atol_size != system.dimension()) {
    throw std::invalid_argument(who + "IntegratorOptions.atol_vector has " +
                                std::to_string(atol_size) + " entries, the system has dimension " +
                                std::to_string(system.dimension()) +
                                ": expected one per component (or none: scalar atol)");
  }
  if (!std::isfinite(t0)) throw std::invalid_argument(who + "t0 = " + format_double(t0) + ": expected a finite time");
}

IntegratorStats& IntegratorStats::operator+=(const IntegratorStats& other) {
  steps += other.steps;
  rejected_steps += other.rejected_steps;
  rhs_evals += other.rhs_evals;
  jacobian_evals += other.jacobian_evals;
  nonlinear_iterations += other.nonlinear_iterations;
  nonlinear_convergence_failures += other.nonlinear_convergence_failures;
  root_evals += other.root_evals;
  events += other.events;
  wall_time_s += other.wall_time_s;
  return *this;
}

void Trajectory::push(double time, std::span<const double> state) {
  ++pushed_count;
  if (observer) {
    observer(time, state);
    return;
  }
  if (t.empty() && dim == 0) dim = state.size();
  if (state.size() != dim) {
    throw std::invalid_argument("Trajectory::push: state of size " + std::to_string(state.size()) +
                                " into a trajectory of dimension " + std::to_string(dim));
  }
  t.push_back(time);
  x.insert(x.end(), state.begin(), state.end());
}

void Trajectory::append(const Trajectory& other) {
  if (other.t.empty()) return;
  if (t.empty() && dim == 0) dim = other.dim;
  if (other.dim != dim) {
    throw std::invalid_argument("Trajectory::append: dimension " + std::to_string(other.dim) +
                                " onto a trajectory of dimension " + std::to_string(dim));
  }
  t.insert(t.end(), other.t.begin(), other.t.end());
  x.insert(x.end(), other.x.begin(), other.x.end());
}

Integrator::Integrator(const IntegratorOptions& options) : options_(options) {
  require_positive("rtol", options.rtol);
  require_positive("atol", options.atol);
  require_positive("h", options.h);
  require_positive("root_time_tol", options.root_time_tol);
  for (std::size_t i = 0; i < options.atol_vector.size(); ++i) {
    require_positive("atol_vector[" + std::to_string(i) + "]", options.atol_vector[i]);
  }
  require_non_negative("h_initial", options.h_initial);
  require_non_negative("initial_time_scale", options.initial_time_scale);
  require_non_negative("h_max", options.h_max);
  if (options.max_steps <= 0) {
    throw_bad_option("max_steps", std::to_string(options.max_steps), "an integer > 0");
  }
}

std::unique_ptr<IntegratorSession> Integrator::start(const OdeSystem& system, double t0,
                                                     std::span<const double> x0) const {
  const std::string who = std::string(name()) + "::start: ";
  check_start(who, system, options_, t0, x0);
  const auto begin = std::chrono::steady_clock::now();
  std::unique_ptr<IntegratorSession> session = make_session(system, t0, x0);
  session->set_limits(StepLimits(options_.max_steps, options_.deadline, options_.stop));
  session->add_wall_time(std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count());
  return session;
}

namespace {

// Integrator::integrate's observer: the output times sampled on each step's interpolant,
// the accepted steps recorded (and the stop state at a root the integration ends at).
class OneCallRecorder final : public StepObserver {
 public:
  OneCallRecorder(std::span<const double> output_times, bool record_steps, IntegrationResult& result)
      : output_times_(output_times), record_steps_(record_steps), result_(result) {}

  // The output times <= t0 at the start state, and t0 as the first recorded step.
  void start(double t0, std::span<const double> x0) {
    while (next_ < output_times_.size() && output_times_[next_] <= t0) result_.output.push(output_times_[next_++], x0);
    if (record_steps_) result_.steps.push(t0, x0);
  }
  void on_step(const StepView& step) override {
    while (next_ < output_times_.size() && output_times_[next_] <= step.t) {
      const double t_out = output_times_[next_++];
      if (t_out == step.t) {
        result_.output.push(t_out, step.x);
      } else {
        sample_.resize(step.x.size());
        (*step.x_at)(t_out, sample_);
        result_.output.push(t_out, sample_);
      }
    }
    if (record_steps_ && step.step_end) result_.steps.push(step.t, step.x);
  }
  // The integration ends at a root inside a step: the stop state is its last recorded step.
  void stop_at(double t, std::span<const double> x) {
    if (record_steps_) result_.steps.push(t, x);
  }

 private:
  std::span<const double> output_times_;
  bool record_steps_;
  IntegrationResult& result_;
  std::size_t next_ = 0;
  std::vector<double> sample_;
};

}  // namespace

IntegrationResult Integrator::integrate(const OdeSystem& system, double t0,
                                        std::span<const double> x0, double t_end,
                                        std::span<const double> output_times,
                                        const IntegrationObservers& observers) const {
  const std::string who = std::string(name()) + "::integrate: ";
  check_start(who, system, options_, t0, x0);
  if (!(std::isfinite(t0) && std::isfinite(t_end) && t_end > t0)) {
    throw std::invalid_argument(who + "t0 = " + format_double(t0) + ", t_end = " +
                                format_double(t_end) + ": expected finite t_end > t0");
  }
  for (std::size_t i = 0; i < output_times.size(); ++i) {
    const double t = output_times[i];
    if (!(t >= t0 && t <= t_end)) {
      throw std::invalid_argument(who + "output_times[" + std::to_string(i) + "] = " +
                                  format_double(t) + " is outside [t0, t_end] = [" +
                                  format_double(t0) + ", " + format_double(t_end) + "]");
    }
    if (i > 0 && t < output_times[i - 1]) {
      throw std::invalid_argument(who + "output_times[" + std::to_string(i) + "] = " +
                                  format_double(t) + " < output_times[" + std::to_string(i - 1) +
                                  "] = " + format_double(output_times[i - 1]) +
                                  ": expected non-decreasing times");
    }
  }

  const auto begin = std::chrono::steady_clock::now();
  const auto seconds_since_start = [begin] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  };
  IntegrationResult result;
  result.output.observer = observers.output;
  result.steps.observer = observers.step;
  result.output.dim = result.steps.dim = x0.size();
  result.roots_found.assign(system.root_count(), 0);
  OneCallRecorder recorder(output_times, options_.record_steps, result);
  // Sampled after the session has evaluated the system at the start, as a system that
  // remembers its last point (engine/switched/moded_system.hpp) expects.
  std::unique_ptr<IntegratorSession> session = start(system, t0, x0);
  recorder.start(t0, x0);
  session->set_observer(&recorder);
  for (;;) {
    const Advance advance = session->advance_to(t_end);
    if (advance.outcome == Advance::Outcome::kFailed) {
      IntegratorStats stats = session->stats();
      stats.events = static_cast<long>(result.root_events.size());
      stats.wall_time_s = seconds_since_start();
      if (advance.status.code == RunStatus::Code::kMaxSteps) {
        StepBudgetExceeded error(advance.status.message, advance.status.t_reached);
        error.set_partial(std::move(result.output), std::move(result.steps), stats);
        throw error;
      }
      IntegrationError error(advance.status.code, advance.status.message, advance.status.t_reached, advance.flag);
      error.set_partial(std::move(result.output), std::move(result.steps), stats);
      throw error;
    }
    if (advance.outcome == Advance::Outcome::kRoot) {
      result.root_events.push_back({advance.t, std::vector<int>(advance.roots_found.begin(), advance.roots_found.end())});
      if (!options_.stop_at_roots) continue;
      recorder.stop_at(advance.t, advance.x);
      result.roots_found = result.root_events.back().roots_found;
      result.stop = StopReason::kRoot;
    } else {
      result.stop = StopReason::kReachedEnd;
    }
    result.t_stop = advance.t;
    result.x_stop.assign(advance.x.begin(), advance.x.end());
    break;
  }
  result.stats = session->stats();
  result.stats.events = static_cast<long>(result.root_events.size());
  result.stats.wall_time_s = seconds_since_start();
  return result;
}

StepBudgetExceeded step_budget_exceeded(std::string_view who, long steps, long budget, double t_reached,
                                        double t_end, std::string_view context) {
  std::ostringstream message;
  message.precision(17);
  message << who << ": MAX_STEPS: step budget exhausted: " << steps << " accepted steps (max_steps = " << budget
          << ") reached t = " << t_reached << " < t_end = " << t_end << context;
  return StepBudgetExceeded(message.str(), t_reached);
}

IntegrationError time_budget_exceeded(std::string_view who, long steps, double t_reached, double t_end,
                                      std::string_view context) {
  std::ostringstream message;
  message.precision(17);
  message << who << ": TIME_BUDGET: wall-time budget exhausted at t = " << t_reached << " < t_end = " << t_end
          << " after " << steps << " accepted steps" << context;
  return IntegrationError(RunStatus::Code::kTimeBudget, message.str(), t_reached, "TIME_BUDGET");
}

IntegrationError interrupted(std::string_view who, long steps, double t_reached, double t_end,
                             std::string_view context) {
  std::ostringstream message;
  message.precision(17);
  message << who << ": INTERRUPTED: stopped on request at t = " << t_reached << " < t_end = " << t_end << " after "
          << steps << " accepted steps" << context;
  return IntegrationError(RunStatus::Code::kInterrupted, message.str(), t_reached, "INTERRUPTED");
}

IntegrationError non_finite(std::string_view who, std::string_view what, double t, double t_reached,
                            std::string_view detail) {
  std::ostringstream message;
  message.precision(17);
  message << who << ": NON_FINITE " << what << " at t = " << t << detail;
  return IntegrationError(RunStatus::Code::kNonFinite, message.str(), t_reached, "NON_FINITE");
}

}  // namespace quadsim
