#pragma once
// The sampled-data controller as hooks of the simulator loop (docs/model.md §15): the
// controller acts at its sample instants, the plant is integrated with its values held
// between them, the integrator restarted (reset) at every sample.

#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "quadsim/engine/sampled/sampled_system.hpp"
#include "quadsim/engine/simulator.hpp"
#include "quadsim/engine/stop_functions.hpp"
#include "quadsim/integrators/integrator.hpp"

namespace quadsim {

// The plant between two samples: an ordinary ODE with the held values fixed (a view of
// values the hooks change at every sample).
class HeldInputSystem final : public OdeSystem {
 public:
  HeldInputSystem(const SampledSystem& system, std::span<const double> held) : system_(system), held_(held) {}
  std::size_t dimension() const override { return system_.dimension(); }
  void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override {
    system_.rhs(t, x, held_, dxdt);
  }
  bool has_jacobian() const override { return system_.has_jacobian(); }
  void jacobian(double t, std::span<const double> x, std::span<double> jac) const override {
    system_.jacobian(t, x, held_, jac);
  }

 private:
  const SampledSystem& system_;
  std::span<const double> held_;
};

// The loop's hooks for a sampled-data controller: the samples at t_k = t0 + k / rate
// (sample_time), the last one at t_end when the interval holds a whole number of
// periods. system() is what the loop integrates: the plant with the held values.
class SamplingHooks final : public LoopHooks {
 public:
  // Throws std::invalid_argument for a delay other than 0 or 1 samples.
  SamplingHooks(const SampledSystem& system, const SampledOptions& options, double t0, double t_end);

  const OdeSystem& system() const { return held_system_; }
  // The values held now (changed at every sample; the span stays valid).
  std::span<const double> held() const { return held_; }
  long samples() const { return samples_; }

  std::optional<RunStatus> on_start(double t0, std::vector<double>& x) override;
  double next_sample(double t) const override;
  std::optional<RunStatus> on_sample(double t, std::vector<double>& x) override;
  std::string context() const override;

 private:
  double instant(long k) const;
  void sample(double t_k, std::vector<double>& x);

  const SampledSystem& system_;
  SampledOptions options_;
  double t0_, t_end_;       // s
  long count_;              // samples in [t0, t_end]
  double snap_;             // s: a sample this close to t_end is at t_end
  std::vector<std::size_t> discrete_;
  long k_ = 0;              // the next sample's index
  long samples_ = 0;        // samples taken
  std::vector<double> next_, computed_, previous_, held_;
  HeldInputSystem held_system_;
};

// Where integrate_sampled delivers output samples and accepted steps, with the values
// held there, instead of SampledRunResult::output / steps.
struct SampledObservers {
  std::function<void(double t, std::span<const double> x, std::span<const double> held)> output;
  std::function<void(double t, std::span<const double> x, std::span<const double> held)> step;
};

struct SampledRunResult {
  Trajectory output;                // samples on the output grid
  std::vector<double> output_held;  // the held values in force at each output sample (row-major)
  Trajectory steps;                 // the sample instants and every accepted step, when record_steps
  std::vector<double> steps_held;
  long samples = 0;                 // controller samples taken
  IntegratorStats stats;
  RunStatus status;                 // t_reached: the end time, or the last point reached
};

// Integrates from (t0, x0) to t_end. At every sample t_k the controller is evaluated and
// the integrator restarted from t_k with the held values (its history is not carried
// over); each segment [t_k, t_(k+1)] is integrated by the integrator's method and
// options, with what is left of its step budget. An output time equal to a sample
// instant records the state there with the values held from that sample on. Recorded
// steps: each segment's first point and accepted steps, its end included, so that a
// sample instant inside the run appears twice, first with the values held until then,
// then with those held from then on. Numerical failures and the wall-time deadline end
// the run with a status (never a throw); what was reached is kept. When a stop function (if
// given) falls through zero, the run ends there with its status. With observers, the
// samples and steps go to them as they are made and the result's output, output_held,
// steps and steps_held stay empty.
SampledRunResult integrate_sampled(const SampledSystem& system, const Integrator& integrator, double t0,
                                   std::span<const double> x0, double t_end, std::span<const double> output_times,
                                   const SampledOptions& options, const StopFunctions* stops = nullptr,
                                   const SampledObservers* observers = nullptr);

}  // namespace quadsim
