#pragma once
// The simulator loop (docs/model.md §8.4): one loop over a stepping integrator session
// that owns the output grid, the step budget, the deadline and the run's status. What a
// scenario adds to a plain integration comes in as hooks of this loop: the sampled-data
// controller acts at its sample instants (engine/sampled/), event-mode switching at the
// roots of its switching functions (engine/switched/), the envelope through its stop
// functions (engine/stop_functions.hpp). Generic: it knows nothing about quadrotors.

#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "quadsim/engine/stop_functions.hpp"
#include "quadsim/integrators/integrator.hpp"
#include "quadsim/integrators/run_status.hpp"

namespace quadsim {

// What the loop asks the discrete part of a run. Every hook has a default that does
// nothing, so that a plain integration (with or without stop functions) needs none.
class LoopHooks {
 public:
  virtual ~LoopHooks() = default;

  // Before the integrator starts at (t0, x0): the hook may change x (the start of its
  // discrete states) and the system's behaviour (a mode, held inputs). A status ends the
  // run at t0 (the output times <= t0 are recorded first).
  virtual std::optional<RunStatus> on_start(double /*t0*/, std::vector<double>& /*x*/) { return std::nullopt; }

  // The next instant after t at which on_sample() acts (a controller sample); +inf
  // (or any time past the end) for none. The loop integrates up to it, calls on_sample
  // there, and restarts the integrator.
  virtual double next_sample(double /*t*/) const { return std::numeric_limits<double>::infinity(); }
  // At that instant, with x the state reached: the hook updates x (its discrete states)
  // and what the system holds. A status ends the run there (nothing is sampled).
  virtual std::optional<RunStatus> on_sample(double /*t*/, std::vector<double>& /*x*/) { return std::nullopt; }

  // At a time where the system's right-hand side jumps (a disturbance's step, a
  // breakpoint given to run_loop), before the integrator restarts there: the hook may
  // re-decide its mode (event mode checks every sliding channel). A status ends the run.
  virtual std::optional<RunStatus> on_jump(double /*t*/, std::vector<double>& /*x*/) { return std::nullopt; }

  // A root function of the system itself (not a stop function) crossed zero at (t, x),
  // roots_found[k] != 0 for those that did. The hook changes the system's mode (and may
  // move x within the integrator's tolerance: event mode's projection onto a second-order
  // sliding set) and the integrator restarts at (t, x); or a status ends the run there.
  virtual std::optional<RunStatus> on_root(double t, std::vector<double>& /*x*/,
                                           std::span<const int> /*roots_found*/) {
    return RunStatus{RunStatus::Code::kSolverFailure, t, "a root function of the system fell, and no hook handles it"};
  }

  // Appended to the message of a failure: where the run stood (" (event mode, after 12 events)").
  virtual std::string context() const { return {}; }
  // The hook's own share of the statistics (evaluations it spent, events it counted),
  // added when the run ends. The default leaves events at 0: the stop functions' roots
  // and the session's root count are no switching events.
  virtual void finish(IntegratorStats& stats) const { stats.events = 0; }
};

// Where the loop delivers the output grid and the accepted steps, as they are made.
struct LoopObservers {
  std::function<void(double t, std::span<const double> x)> output;
  std::function<void(double t, std::span<const double> x)> step;
  // true: the state where the integrator restarts after a sample is recorded as a step
  // again (the sampled controller's: once with the values held until then, once with the
  // new ones); a restart after a root is not (its point was recorded as the stop).
  bool record_sample_restarts = false;
};

struct LoopResult {
  RunStatus status;  // ok (t_reached = t_end), or why and where the run ended
  IntegratorStats stats;
};

// Integrates `system` from (t0, x0) to t_end with a session of `integrator` (its options'
// step budget and deadline are the whole run's), calling the hooks. Output times must be
// non-decreasing in [t0, t_end]; an output time equal to a sample instant (or a jump) is
// recorded after the integrator restarts there, one equal to a root before the hook acts.
// `jumps`: increasing times in (t0, t_end) where the right-hand side is discontinuous
// (ClosedLoop::discontinuities): each ends an integration segment, and the integrator
// restarts there. With stop functions, the run ends with their status when one falls
// (the roots after the system's own). Every failure, numerical or a limit, ends the run
// with a status (never a throw); what was reached is delivered.
LoopResult run_loop(const Integrator& integrator, const OdeSystem& system, const StopFunctions* stops, double t0,
                    std::span<const double> x0, double t_end, std::span<const double> output_times, LoopHooks& hooks,
                    const LoopObservers& observers, std::span<const double> jumps = {});

}  // namespace quadsim
