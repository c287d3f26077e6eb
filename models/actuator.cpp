#include "quadsim/models/actuator.hpp"

#include <algorithm>
#include <cmath>

namespace quadsim {

Actuator::Actuator(const ActuatorParams& params, const QuadrotorParams& vehicle)
    : params_(params), vehicle_(vehicle), allocation_(vehicle) {}

double Actuator::motor_voltage(double omega, double omega_star) const {
  const DcMotorParams& mp = params_.motor;
  // V = (beta0 + beta1 Om* + beta2 Om*^2 + k_m (Om* - Om)) / b: feed-forward of the
  // steady state at Om* plus a proportional speed loop.
  const double v = (mp.beta0 + mp.beta1 * omega_star + mp.beta2 * omega_star * omega_star +
                    mp.k_m * (omega_star - omega)) / mp.b;
  return std::clamp(v, mp.v_min, mp.v_max);
}

void Actuator::rotor_derivatives(const Inputs& commanded, std::span<const double> rotor_state,
                                 std::span<double> d_rotor) const {
  const RotorSpeeds target = allocation_.rotor_speeds(commanded);
  for (int i = 0; i < 4; ++i) {
    const double om = rotor_state[i];
    const double v = motor_voltage(om, target[i]);
    d_rotor[i] = rotor_acceleration(om, v);
  }
}

double Actuator::rotor_acceleration(double omega, double voltage) const {
  const DcMotorParams& mp = params_.motor;
  return mp.b * voltage - mp.beta0 - mp.beta1 * omega - mp.beta2 * omega * omega;
}

double Actuator::steady_speed(double voltage) const {
  const DcMotorParams& mp = params_.motor;
  const double c = mp.beta0 - mp.b * voltage;
  if (c >= 0.0) return 0.0;
  return (-mp.beta1 + std::sqrt(mp.beta1 * mp.beta1 - 4.0 * mp.beta2 * c)) / (2.0 * mp.beta2);
}

RotorSpeeds Actuator::hover_speeds() const {
  return allocation_.rotor_speeds({vehicle_.m * vehicle_.g, 0.0, 0.0, 0.0});
}

}  // namespace quadsim
