// step: d = value from t = time on, 0 before; the simulator restarts the integrator at
// the step (Disturbance::discontinuities), so that its time is located exactly.

#include "quadsim/models/disturbances/registry.hpp"

namespace quadsim {
namespace {

struct StepDisturbance final : Disturbance {
  double level = 0.0, time = 0.0;
  double value(double t) const override { return t >= time ? level : 0.0; }
  std::vector<double> discontinuities(double t0, double t1) const override {
    if (time > t0 && time <= t1 && level != 0.0) return {time};
    return {};
  }
};

}  // namespace

DisturbanceInfo step_disturbance_info() {
  DisturbanceInfo info;
  info.name = "step";
  info.doc = "d = value for t >= time, 0 before (a gust front, a payload dropped)";
  info.parameters = {
      {"value", "the level after the step (m/s^2 on x, y, z; rad/s^2 on phi, theta, psi)", 1.0},
      {"time", "when the step happens (s)", 5.0},
  };
  info.make = [](const Parameters& p) {
    auto d = std::make_shared<StepDisturbance>();
    d->level = p.number("value");
    d->time = p.number("time");
    return d;
  };
  return info;
}

}  // namespace quadsim
