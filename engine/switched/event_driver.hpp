#pragma once
// Event mode as hooks of the simulator loop (docs/event_mode.md §5-§6): a SwitchedSystem
// integrated in one discrete mode after another, the integrator restarted at every event.

#include <deque>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "quadsim/engine/simulator.hpp"
#include "quadsim/engine/stop_functions.hpp"
#include "quadsim/engine/switched/filippov.hpp"
#include "quadsim/engine/switched/moded_system.hpp"
#include "quadsim/engine/switched/switched_system.hpp"
#include "quadsim/integrators/integrator.hpp"

namespace quadsim {

// The loop's hooks for event mode: the modes at t0, the Filippov rules at every root of
// a switching function, the event-rate and Zeno guards. system() is what the loop
// integrates: the switched system in the current mode (ModedSystem).
class SwitchingHooks final : public LoopHooks {
 public:
  // difference_jacobian: for methods that use a Jacobian (ModedSystem).
  SwitchingHooks(const SwitchedSystem& system, const SwitchingOptions& options, bool difference_jacobian);

  const OdeSystem& system() const { return moded_; }
  const std::vector<SwitchEvent>& events() const { return events_; }
  const SwitchMode& mode() const { return mode_; }
  // The switch values in effect at (t, x): sigma_j, or the sliding channels' equivalent values.
  std::vector<double> switch_values(double t, std::span<const double> x) const;
  // The state and switch values a run records at (t, x): on a second-order set v_j is the
  // value u_j the control takes in its place (docs/event_mode.md §10); elsewhere x itself.
  std::vector<double> recorded_state(double t, std::span<const double> x, std::vector<double>& sw) const;

  std::optional<RunStatus> on_start(double t0, std::vector<double>& x) override;
  std::optional<RunStatus> on_root(double t, std::vector<double>& x, std::span<const int> roots_found) override;
  std::optional<RunStatus> on_jump(double t, std::vector<double>& x) override;
  std::string context() const override;
  void finish(IntegratorStats& stats) const override;

 private:
  const SwitchedSystem& system_;
  SwitchingOptions options_;
  FilippovRules rules_;
  ModedSystem moded_;
  SwitchMode mode_;
  std::vector<SwitchEvent> events_;
  std::deque<double> recent_events_;  // s, the events of the last second
  int stalls_ = 0;                    // consecutive events without progress in time
  double last_restart_t_ = 0.0;       // s
};

// `options` with the integrator's tolerances, which bound the projection at an entry into
// second-order sliding (docs/event_mode.md §10).
SwitchingOptions with_integrator_tolerances(SwitchingOptions options, const IntegratorOptions& integrator);

// Where integrate_switched delivers output samples and accepted steps, with the switch
// values in effect there, instead of SwitchedRunResult::output / steps.
struct SwitchedObservers {
  std::function<void(double t, std::span<const double> x, std::span<const double> sw)> output;
  std::function<void(double t, std::span<const double> x, std::span<const double> sw)> step;
};

struct SwitchedRunResult {
  Trajectory output;                           // samples on the output grid
  std::vector<std::vector<double>> output_sw;  // switch values at each output sample
  Trajectory steps;                            // accepted steps when record_steps
  std::vector<std::vector<double>> steps_sw;
  std::vector<SwitchEvent> events;
  IntegratorStats stats;
  RunStatus status;  // t_reached: the end time, or the last point reached
  SwitchMode final_mode;
};

// Integrates from (t0, x0) to t_end with the integrator's method and options,
// restarting it at every event. Modes at t0: sigma_j = sign(S_j); channels with S_j = 0
// are decided as at an event. Numerical failures and the event-rate and Zeno guards end
// the run with a status (never a throw); the output reached so far is kept. When a stop
// function (if given) falls through zero, the run ends there with its status. With
// observers, the samples and steps go to them as they are made and the result's output,
// output_sw, steps and steps_sw stay empty.
SwitchedRunResult integrate_switched(const SwitchedSystem& system, const Integrator& integrator, double t0,
                                     std::span<const double> x0, double t_end, std::span<const double> output_times,
                                     const SwitchingOptions& options = {}, const StopFunctions* stops = nullptr,
                                     const SwitchedObservers* observers = nullptr);

}  // namespace quadsim
