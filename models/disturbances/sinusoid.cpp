// sinusoid: d = amplitude sin(frequency t + phase) (the paper's, docs/model.md §5).

#include "quadsim/models/disturbances/registry.hpp"

namespace quadsim {

DisturbanceInfo sinusoid_disturbance_info() {
  DisturbanceInfo info;
  info.name = "sinusoid";
  info.doc = "d = amplitude sin(frequency t + phase); the paper's: amplitude 2, frequency 1 on every channel";
  info.parameters = {
      {"amplitude", "A (m/s^2 on x, y, z; rad/s^2 on phi, theta, psi)", 2.0},
      {"frequency", "w (rad/s)", 1.0},
      {"phase", "phase at t = 0 (rad)", 0.0},
  };
  info.make = [](const Parameters& p) {
    auto d = std::make_shared<SinusoidalDisturbance>();
    d->amplitude = p.number("amplitude");
    d->frequency = p.number("frequency");
    d->phase = p.number("phase");
    return d;
  };
  return info;
}

}  // namespace quadsim
