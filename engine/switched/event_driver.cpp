#include "quadsim/engine/switched/event_driver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

#include "quadsim/engine/simulator.hpp"
#include "quadsim/engine/switched/filippov.hpp"
#include "quadsim/engine/switched/moded_system.hpp"
#include "quadsim/integrators/registry.hpp"

namespace quadsim {

SwitchingHooks::SwitchingHooks(const SwitchedSystem& system, const SwitchingOptions& options, bool difference_jacobian)
    : system_(system),
      options_(options),
      rules_(system, options),
      moded_(system, SwitchMode{}, options, difference_jacobian) {}

SwitchingOptions with_integrator_tolerances(SwitchingOptions options, const IntegratorOptions& integrator) {
  options.rtol = integrator.rtol;
  options.atol = integrator.atol_vector.empty() ? std::vector<double>{integrator.atol} : integrator.atol_vector;
  return options;
}

std::optional<RunStatus> SwitchingHooks::on_start(double t0, std::vector<double>& x) {
  mode_ = rules_.initial_mode(t0, x, events_);
  moded_.set_mode(mode_);
  last_restart_t_ = t0;
  return std::nullopt;
}

std::optional<RunStatus> SwitchingHooks::on_root(double t, std::vector<double>& x, std::span<const int> roots_found) {
  // An event: update the mode at the located point; the loop restarts there.
  const std::size_t n_surf = system_.surface_count();
  const double t_prev = last_restart_t_;
  last_restart_t_ = t;
  const std::size_t before = events_.size();
  std::vector<double> S(n_surf);
  system_.surfaces(t, x, S);
  const SwitchMode before_mode = mode_;
  bool projected = false;
  for (std::size_t j = 0; j < n_surf; ++j) {
    if (roots_found[j] == 0) continue;
    if (mode_.sliding[j])  // its exit function fell through zero: |sigma_eq| reached 1 + exit tolerance
      rules_.leave(t, x, mode_, j, events_);
    else if (!system_.first_order_sliding(j) && rules_.enter_second_order(t, x, mode_, j, events_))
      projected = true;  // on its second-order set, x projected onto it (docs/event_mode.md §10)
    else
      rules_.decide(t, x, mode_, j, events_, S[j]);
  }
  if (projected) system_.surfaces(t, x, S);
  // Exits, and any sliding channel pushed past +-1 by the event of another.
  rules_.check_sliding(t, x, mode_, events_);
  // Re-arm every switching channel that stopped the integrator or changed mode; all of
  // them where x was projected (their S moved, by less than the integrator's tolerance).
  for (std::size_t j = 0; j < n_surf; ++j) {
    const bool changed = mode_.sigma[j] != before_mode.sigma[j] || mode_.sliding[j] != before_mode.sliding[j];
    if (!mode_.sliding[j] && (changed || projected || roots_found[j] != 0)) rules_.arm(mode_, j, S[j]);
  }

  for (std::size_t e = before; e < events_.size(); ++e) recent_events_.push_back(t);
  while (!recent_events_.empty() && recent_events_.front() < t - 1.0) recent_events_.pop_front();
  if (static_cast<double>(recent_events_.size()) > options_.max_events_per_second)
    return RunStatus{RunStatus::Code::kEventRate, t,
                     fmt::format("EVENT_RATE: event rate limit: {} events within one second of simulated time before t = "
                                 "{:.9g} s (controller.max_event_rate = {}); the switching chatters faster than the "
                                 "event logic can resolve",
                                 recent_events_.size(), t, options_.max_events_per_second)};
  stalls_ = (t - t_prev <= 4.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t))) ? stalls_ + 1 : 0;
  if (stalls_ > 100)
    return RunStatus{RunStatus::Code::kZeno, t,
                     fmt::format("ZENO: more than 100 consecutive events at t = {:.17g} s without progress", t)};
  moded_.set_mode(mode_);
  return std::nullopt;
}

std::optional<RunStatus> SwitchingHooks::on_jump(double t, std::vector<double>& x) {
  // The right-hand side jumped: a sliding channel's equivalent value may now lie beyond
  // +-1 (it leaves), and every switching channel restarts on its side.
  const std::size_t n_surf = system_.surface_count();
  std::vector<double> S(n_surf);
  rules_.check_sliding(t, x, mode_, events_);
  system_.surfaces(t, x, S);
  for (std::size_t j = 0; j < n_surf; ++j)
    if (!mode_.sliding[j]) rules_.arm(mode_, j, S[j]);
  last_restart_t_ = t;
  moded_.set_mode(mode_);
  return std::nullopt;
}

std::string SwitchingHooks::context() const { return fmt::format(" (event mode, after {} events)", events_.size()); }

void SwitchingHooks::finish(IntegratorStats& stats) const {
  stats.rhs_evals += moded_.equivalent_rhs_evals() + rules_.evals;
  stats.events = static_cast<long>(events_.size());
}

std::vector<double> SwitchingHooks::switch_values(double t, std::span<const double> x) const {
  return moded_.switch_values(t, x);
}

std::vector<double> SwitchingHooks::recorded_state(double t, std::span<const double> x, std::vector<double>& sw) const {
  std::vector<double> state(x.begin(), x.end());
  if (!mode_.any_second_order()) {
    sw = moded_.switch_values(t, x);
    return state;
  }
  std::vector<double> held;
  sw = moded_.switch_values(t, x, &held);
  for (std::size_t j = 0; j < held.size(); ++j)
    if (mode_.on_second_order_set(j)) state[system_.integral_state(j)] = held[j];
  return state;
}

SwitchedRunResult integrate_switched(const SwitchedSystem& system, const Integrator& integrator, double t0,
                                     std::span<const double> x0, double t_end, std::span<const double> output_times,
                                     const SwitchingOptions& options, const StopFunctions* stops,
                                     const SwitchedObservers* observers) {
  SwitchedRunResult out;
  out.output.dim = out.steps.dim = system.dimension();
  // Methods that use a Jacobian get the moded system's own (ModedSystem).
  SwitchingHooks hooks(system, with_integrator_tolerances(options, integrator.options()),
                       integrator_info(integrator.name()).uses_jacobian);
  // Samples and steps to the caller's observers, or into `out`, with the switch values
  // in effect there.
  const auto deliver = [&](double time, std::span<const double> state, bool step) {
    const auto& observer = observers == nullptr ? nullptr : (step ? &observers->step : &observers->output);
    std::vector<double> sw;
    const std::vector<double> recorded = hooks.recorded_state(time, state, sw);
    if (observer != nullptr && *observer) {
      (*observer)(time, recorded, sw);
    } else if (step) {
      out.steps.push(time, recorded);
      out.steps_sw.push_back(sw);
    } else {
      out.output.push(time, recorded);
      out.output_sw.push_back(sw);
    }
  };
  LoopObservers loop_observers;
  loop_observers.output = [&](double time, std::span<const double> state) { deliver(time, state, false); };
  if (integrator.options().record_steps)
    loop_observers.step = [&](double time, std::span<const double> state) { deliver(time, state, true); };
  const LoopResult result =
      run_loop(integrator, hooks.system(), stops, t0, x0, t_end, output_times, hooks, loop_observers);
  out.status = result.status;
  out.stats = result.stats;
  out.events = hooks.events();
  out.final_mode = hooks.mode();
  return out;
}

}  // namespace quadsim
