#include "quadsim/engine/simulator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "quadsim/integrators/session.hpp"

namespace quadsim {
namespace {

// Hands the session's steps on: the output times inside each step from its interpolant,
// the accepted steps as they are.
class LoopRecorder final : public StepObserver {
 public:
  LoopRecorder(std::span<const double> output_times, const LoopObservers& observers)
      : times_(output_times), observers_(observers) {}

  // Output times up to t (inclusive) at the state x.
  void outputs_at(double t, std::span<const double> x) {
    for (; next_ < times_.size() && times_[next_] <= t; ++next_)
      if (observers_.output) observers_.output(times_[next_], x);
  }
  void step(double t, std::span<const double> x) const {
    if (observers_.step) observers_.step(t, x);
  }
  // The segment under way ends at a sample instant: output times there wait for it.
  void set_sample_boundary(std::optional<double> boundary) { sample_boundary_ = boundary; }

  void on_step(const StepView& view) override {
    for (; next_ < times_.size() && times_[next_] <= view.t; ++next_) {
      const double t_out = times_[next_];
      if (sample_boundary_ && t_out >= *sample_boundary_) break;
      if (!observers_.output) continue;
      if (t_out == view.t) {
        observers_.output(t_out, view.x);
      } else {
        sample_.resize(view.x.size());
        (*view.x_at)(t_out, sample_);
        observers_.output(t_out, sample_);
      }
    }
    if (view.step_end) step(view.t, view.x);
  }

 private:
  std::span<const double> times_;
  const LoopObservers& observers_;
  std::size_t next_ = 0;
  std::optional<double> sample_boundary_;
  std::vector<double> sample_;
};

// A failure's status as the run reports it: the budget, the deadline and a stop request
// against the whole run (the session may have been advancing to a sample), every message
// with the hooks' context.
RunStatus run_failure(const Integrator& integrator, const Advance& advance, const IntegratorStats& stats, double t_end,
                      const LoopHooks& hooks) {
  const RunStatus& s = advance.status;
  switch (s.code) {
    case RunStatus::Code::kMaxSteps:
      return step_budget_exceeded(integrator.name(), stats.steps, integrator.options().max_steps, s.t_reached, t_end,
                                  hooks.context())
          .status();
    case RunStatus::Code::kTimeBudget:
      return time_budget_exceeded(integrator.name(), stats.steps, s.t_reached, t_end, hooks.context()).status();
    case RunStatus::Code::kInterrupted:
      return interrupted(integrator.name(), stats.steps, s.t_reached, t_end, hooks.context()).status();
    default:
      return {s.code, s.t_reached, s.message + hooks.context()};
  }
}

}  // namespace

LoopResult run_loop(const Integrator& integrator, const OdeSystem& system, const StopFunctions* stops, double t0,
                    std::span<const double> x0, double t_end, std::span<const double> output_times, LoopHooks& hooks,
                    const LoopObservers& observers, std::span<const double> jumps) {
  std::optional<StoppableSystem> stoppable;
  if (stops != nullptr) stoppable.emplace(system, *stops);
  const OdeSystem& integrated = stops != nullptr ? static_cast<const OdeSystem&>(*stoppable) : system;
  const std::size_t own_roots = system.root_count();

  LoopResult result;
  LoopRecorder recorder(output_times, observers);
  std::vector<double> x(x0.begin(), x0.end());
  double t = t0;
  const auto end = [&](const RunStatus& status, const IntegratorStats& stats) {
    result.status = status;
    result.stats = stats;
    hooks.finish(result.stats);
    return result;
  };
  if (std::optional<RunStatus> status = hooks.on_start(t, x)) {
    recorder.outputs_at(t, x);
    return end(*status, {});
  }
  if (!std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); }))
    return end({RunStatus::Code::kNonFinite, t, fmt::format("NON_FINITE state at the start, t = {:.17g} s{}", t, hooks.context())},
               {});

  std::unique_ptr<IntegratorSession> session;
  try {
    session = integrator.start(integrated, t, x);
  } catch (const IntegrationError& e) {  // the backend could not be built
    return end(e.status(), {});
  }
  session->set_observer(&recorder);
  // Sampled after the session has evaluated the system at the start, as a system that
  // remembers its last point (engine/switched/moded_system.hpp) expects.
  recorder.outputs_at(t, x);
  recorder.step(t, x);

  std::size_t next_jump = 0;
  for (;;) {
    while (next_jump < jumps.size() && jumps[next_jump] <= t) ++next_jump;
    const double sample = hooks.next_sample(t);
    const double jump = next_jump < jumps.size() && jumps[next_jump] < t_end ? jumps[next_jump]
                                                                              : std::numeric_limits<double>::infinity();
    // A jump at a sample instant is both: the segment ends one ulp before it as at any
    // jump, and the sample is taken at the jump, with the value from the jump on.
    const bool at_sample = sample <= t_end && sample <= jump;
    const bool at_jump = jump < t_end && jump <= sample;
    const double boundary = at_jump ? jump : at_sample ? sample : t_end;
    recorder.set_sample_boundary(at_sample || at_jump ? std::optional<double>(boundary) : std::nullopt);
    // A segment that ends at a jump ends one ulp before it, so that no evaluation of it
    // sees the value from the jump on (a step disturbance is right-continuous); the next
    // segment starts at the jump itself, from that state (the gap moves it by |f| ulp(t)).
    const Advance advance = session->advance_to(at_jump ? std::nextafter(boundary, -HUGE_VAL) : boundary);
    if (advance.outcome == Advance::Outcome::kFailed)
      return end(run_failure(integrator, advance, session->stats(), t_end, hooks), session->stats());
    t = advance.t;
    x.assign(advance.x.begin(), advance.x.end());

    if (advance.outcome == Advance::Outcome::kRoot) {
      recorder.step(t, x);  // the recorded trajectory ends at the stop, or restarts there
      for (std::size_t k = own_roots; k < advance.roots_found.size(); ++k)
        if (advance.roots_found[k] != 0) return end(stops->stopped(k - own_roots, t, x), session->stats());
      if (std::optional<RunStatus> status = hooks.on_root(t, x, advance.roots_found.first(own_roots)))
        return end(*status, session->stats());
      session->reset(t, x);
      continue;
    }

    if (at_jump) {  // the right-hand side jumps here: the integrator restarts
      t = boundary;
      if (std::optional<RunStatus> status = hooks.on_jump(t, x)) return end(*status, session->stats());
      if (!at_sample) {
        session->reset(t, x, IntegratorSession::Restart::kKeepStep);
        recorder.outputs_at(t, x);
        recorder.step(t, x);  // the new segment's start, one ulp after the last one's end
        continue;
      }
    }
    if (!at_sample) return end(RunStatus::success(t), session->stats());
    // The deadline, before the sample is taken (a run of many short segments spends its
    // time there too).
    if (const auto& deadline = integrator.options().deadline; deadline && std::chrono::steady_clock::now() > *deadline)
      return end(time_budget_exceeded(integrator.name(), session->stats().steps, t, t_end, hooks.context()).status(),
                 session->stats());
    if (std::optional<RunStatus> status = hooks.on_sample(t, x)) return end(*status, session->stats());
    if (!std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); }))
      return end({RunStatus::Code::kNonFinite, t,
                  fmt::format("NON_FINITE state after the sample at t = {:.17g} s{}", t, hooks.context())},
                 session->stats());
    if (t >= t_end) {  // the last sample, at t_end: nothing left to integrate
      recorder.outputs_at(t, x);
      if (observers.record_sample_restarts) recorder.step(t, x);
      return end(RunStatus::success(t), session->stats());
    }
    session->reset(t, x, IntegratorSession::Restart::kKeepStep);
    recorder.outputs_at(t, x);
    if (observers.record_sample_restarts || at_jump) recorder.step(t, x);
  }
}

}  // namespace quadsim
