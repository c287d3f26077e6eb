#include "quadsim/engine/sampled/sample_driver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "quadsim/engine/simulator.hpp"

namespace quadsim {

long sample_count(double t0, double t_end, double rate) {
  if (!(std::isfinite(rate) && rate > 0.0) || !(t_end >= t0))
    throw std::invalid_argument(fmt::format("sample_count: rate = {}, [t0, t_end] = [{}, {}]", rate, t0, t_end));
  return static_cast<long>(std::floor((t_end - t0) * rate * (1.0 + 1e-12))) + 1;
}

double sample_time(double t0, double t_end, double rate, long k) {
  return std::min(t0 + static_cast<double>(k) / rate, t_end);
}

SamplingHooks::SamplingHooks(const SampledSystem& system, const SampledOptions& options, double t0, double t_end)
    : system_(system),
      options_(options),
      t0_(t0),
      t_end_(t_end),
      count_(sample_count(t0, t_end, options.rate)),
      snap_(1e-12 * std::max(1.0, std::abs(t_end))),
      discrete_(system.discrete_states()),
      next_(system.dimension()),
      computed_(system.held_count()),
      previous_(system.held_count()),
      held_(system.held_count()),
      held_system_(system, held_) {
  if (options.delay_samples != 0 && options.delay_samples != 1)
    throw std::invalid_argument(fmt::format("integrate_sampled: delay_samples = {}: expected 0 or 1", options.delay_samples));
}

double SamplingHooks::instant(long k) const {
  // A last sample within round-off of t_end is the sample at t_end.
  const double t_k = sample_time(t0_, t_end_, options_.rate, k);
  return t_end_ - t_k <= snap_ ? t_end_ : t_k;
}

void SamplingHooks::sample(double t_k, std::vector<double>& x) {
  if (k_ > 0)
    for (const std::size_t i : discrete_) x[i] = next_[i];
  system_.sample(t_k, x, computed_, next_);
  ++samples_;
  // delay_samples = 1: the value computed at t_(k-1) acts on [t_k, t_(k+1)); before the
  // first sample's value is out, the output register holds that first value.
  // (Copied into place: held_system_ views held_.)
  const std::vector<double>& acting = (options_.delay_samples == 1 && k_ > 0) ? previous_ : computed_;
  std::copy(acting.begin(), acting.end(), held_.begin());
  std::copy(computed_.begin(), computed_.end(), previous_.begin());
  ++k_;
}

std::optional<RunStatus> SamplingHooks::on_start(double t0, std::vector<double>& x) {
  sample(t0, x);
  return std::nullopt;
}

double SamplingHooks::next_sample(double /*t*/) const {
  if (k_ >= count_) return std::numeric_limits<double>::infinity();
  return instant(k_);
}

std::optional<RunStatus> SamplingHooks::on_sample(double t, std::vector<double>& x) {
  sample(t, x);
  return std::nullopt;
}

std::string SamplingHooks::context() const {
  return fmt::format(" (sampled at {:g} Hz, after {} samples)", options_.rate, samples_);
}

SampledRunResult integrate_sampled(const SampledSystem& system, const Integrator& integrator, double t0,
                                   std::span<const double> x0, double t_end, std::span<const double> output_times,
                                   const SampledOptions& options, const StopFunctions* stops,
                                   const SampledObservers* observers) {
  SampledRunResult out;
  out.output.dim = out.steps.dim = system.dimension();
  SamplingHooks hooks(system, options, t0, t_end);
  const std::span<const double> held = hooks.held();
  LoopObservers loop_observers;
  loop_observers.record_sample_restarts = true;
  loop_observers.output = [&](double t, std::span<const double> state) {
    if (observers != nullptr && observers->output) {
      observers->output(t, state, held);
      return;
    }
    out.output.push(t, state);
    out.output_held.insert(out.output_held.end(), held.begin(), held.end());
  };
  if (integrator.options().record_steps)
    loop_observers.step = [&](double t, std::span<const double> state) {
      if (observers != nullptr && observers->step) {
        observers->step(t, state, held);
        return;
      }
      out.steps.push(t, state);
      out.steps_held.insert(out.steps_held.end(), held.begin(), held.end());
    };
  const LoopResult result =
      run_loop(integrator, hooks.system(), stops, t0, x0, t_end, output_times, hooks, loop_observers);
  out.status = result.status;
  out.stats = result.stats;
  out.samples = hooks.samples();
  return out;
}

}  // namespace quadsim
