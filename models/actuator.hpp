#pragma once
// Actuator models (docs/model.md §3.4): how commanded inputs become applied inputs and rotor speeds.

#include <array>
#include <span>

#include "models/quadrotor.hpp"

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

}  // namespace quadsim
