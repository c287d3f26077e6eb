#pragma once
// External disturbance accelerations acting on the plant (docs/model.md §5.2): one
// component per acceleration channel, each chosen by name from the disturbance registry
// with its own parameters (docs/extending.md §3).

#include <array>
#include <cmath>
#include <string_view>
#include <vector>

#include "quadsim/models/component.hpp"

namespace quadsim {

// Disturbance accelerations, order phi, theta, psi (rad/s^2), x, y, z (m/s^2).
using DisturbanceSample = std::array<double, 6>;
inline constexpr std::array<std::string_view, 6> kDisturbanceChannels = {"phi", "theta", "psi", "x", "y", "z"};

// One channel's d(t): a pure function of t, shared by the threads of a run.
class Disturbance {
 public:
  virtual ~Disturbance() = default;
  virtual double value(double t) const = 0;
  // The times in (t0, t1] where value() jumps (a step): the simulator loop ends an
  // integration segment there and restarts the integrator, so that no step straddles it.
  virtual std::vector<double> discontinuities(double /*t0*/, double /*t1*/) const { return {}; }
};

using DisturbanceInfo = ComponentInfo<Disturbance>;
// Every disturbance: none, sinusoid (the default), step, sum_of_sines, table, and those
// added by add().
ComponentRegistry<Disturbance>& disturbance_registry();

// d = amplitude sin(frequency t + phase): the paper's, with amplitude 2 and frequency 1 on
// every channel.
struct SinusoidalDisturbance final : Disturbance {
  double amplitude = 2.0;  // m/s^2 on x, y, z; rad/s^2 on phi, theta, psi
  double frequency = 1.0;  // rad/s
  double phase = 0.0;      // rad

  double value(double t) const override { return amplitude * std::sin(frequency * t + phase); }
};

}  // namespace quadsim
