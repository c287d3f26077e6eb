#pragma once
// Actuator models (docs/model.md §3.4): how commanded inputs become applied inputs and rotor speeds.

#include <algorithm>
#include <array>
#include <span>

#include "quadsim/models/quadrotor.hpp"

namespace quadsim {

// Actuator::apply writes every member (no default values to store first).
struct ActuatorOutput {
  Inputs applied;            // U actually acting on the plant
  RotorSpeeds rotor_speeds;  // rad/s
  double residual;           // Om = Om1 - Om2 + Om3 - Om4 (rad/s)
};

class Actuator {
 public:
  Actuator(const ActuatorParams& params, const QuadrotorParams& vehicle);

  ActuatorKind kind() const { return params_.kind; }
  const ActuatorParams& params() const { return params_; }
  const RotorAllocation& allocation() const { return allocation_; }
  // Number of states the actuator adds to the closed loop (4 for dc_motor).
  int state_count() const { return params_.kind == ActuatorKind::kDcMotor ? 4 : 0; }

  // Applied inputs for commanded u. `rotor_state` holds the rotor speeds for
  // dc_motor (ignored otherwise).
  // K: the configuration choice (RuntimeModelChoice: the kind configured).
  template <class K = RuntimeModelChoice>
  ActuatorOutput apply(const Inputs& commanded, std::span<const double> rotor_state) const;

  // dc_motor only: rotor speed derivatives (eq. 15 per rotor with the speed loop of docs/model.md §3.4).
  void rotor_derivatives(const Inputs& commanded, std::span<const double> rotor_state,
                         std::span<double> d_rotor) const;
  // eq. (15) for one rotor: Om_dot = b V - beta0 - beta1 Om - beta2 Om^2 (rad/s^2).
  double rotor_acceleration(double omega, double voltage) const;
  // Speed-loop voltage for rotor speed omega and set point omega_star (V), clamped.
  double motor_voltage(double omega, double omega_star) const;
  // Steady rotor speed of eq. (15) at constant voltage v (rad/s): the positive root
  // of beta2 Om^2 + beta1 Om + beta0 - b v = 0 (0 if b v <= beta0).
  double steady_speed(double voltage) const;
  // Rotor speeds at hover (U1 = m g, U2 = U3 = U4 = 0).
  RotorSpeeds hover_speeds() const;

 private:
  ActuatorParams params_;
  QuadrotorParams vehicle_;
  RotorAllocation allocation_;
};

// Defined here, as the right-hand side's part (docs/performance.md §9).
template <class K>
inline ActuatorOutput Actuator::apply(const Inputs& commanded, std::span<const double> rotor_state) const {
  ActuatorOutput out;
  switch (K::actuator(params_.kind)) {
    case ActuatorKind::kIdeal:
      out.applied = commanded;
      out.rotor_speeds = allocation_.rotor_speeds(commanded);
      break;
    case ActuatorKind::kSaturated: {
      const RotorSpeeds raw = allocation_.rotor_speeds(commanded);
      std::array<double, 4> squared{};
      for (int i = 0; i < 4; ++i) {
        out.rotor_speeds[i] = std::clamp(raw[i], params_.omega_min, params_.omega_max);
        squared[i] = out.rotor_speeds[i] * out.rotor_speeds[i];
      }
      out.applied = allocation_.inputs_from_squared_speeds(squared);
      break;
    }
    case ActuatorKind::kDcMotor: {
      std::array<double, 4> squared{};
      for (int i = 0; i < 4; ++i) {
        out.rotor_speeds[i] = rotor_state[i];
        squared[i] = rotor_state[i] * rotor_state[i];
      }
      out.applied = allocation_.inputs_from_squared_speeds(squared);
      break;
    }
  }
  out.residual = rotor_speed_residual(out.rotor_speeds);
  return out;
}

}  // namespace quadsim
