#pragma once
// The signals the controller's parts pass each other (docs/model.md §4): its inputs, what
// prepare() computes from the state alone, and the command finish() computes for given
// switch values. Shared by the controller and the reaching laws (controllers/reaching_law.hpp).

#include <array>
#include <optional>

#include "quadsim/controllers/smc_params.hpp"
#include "quadsim/models/quadrotor.hpp"
#include "quadsim/models/reference.hpp"

namespace quadsim {

// States of the second-order command filter (docs/model.md §4.1).
struct CommandFilterState {
  double phi_f = 0.0, phi_f_dot = 0.0, theta_f = 0.0, theta_f_dot = 0.0;
};

// One channel's sliding-surface quantities (docs/model.md §4).
// Filled by the controller; no default values, since a right-hand side builds six of
// them per evaluation (docs/performance.md §7).
struct ChannelSignals {
  double e;      // p_d - p
  double e_dot;  // p_d_dot - v
  double S;      // v - p_d_dot - c e
};

struct ControllerInputs {
  // The 12 plant states (the order of plant_index), where the caller keeps them.
  const double* plant = nullptr;
  CommandFilterState filter;
  ReferenceSample reference;
  // A reaching law with gain states (LawState::kGain, adaptive_integral): the six q_j.
  std::array<double, kChannelCount> q_state{};
  // A reaching law with integral states (LawState::kIntegral, super_twisting): the six v_j.
  std::array<double, kChannelCount> v_state{};
  // dc_motor: the measured rotor speed residual; otherwise Om_hat is computed from U1, U4.
  std::optional<double> measured_residual;
  // Event mode (docs/event_mode.md): sw(S_j) replaced by these values (sigma_j, or the Filippov
  // equivalent value while sliding). nullptr in smooth mode.
  const std::array<double, kChannelCount>* switch_override = nullptr;
  // Sines and cosines of the plant's angles (the closed loop shares them with the plant).
  AttitudeTrig trig;
};

// What the control law computes for given switch values (BacksteppingSmc::finish): the
// part every right-hand-side evaluation needs. finish() writes every member, so there are
// no default values to store first (docs/performance.md §7).
struct ControlCommand {
  Inputs u;                                     // commanded U1..U4
  std::array<double, kChannelCount> v_dot;      // integral states' derivatives (super_twisting: -k2_j sw_j), else 0
  double ux, uy;                                // position virtual controls (m/s^2 / (U1/m))
  double phi_r, theta_r;                        // raw attitude commands (rad)
  double phi_f_ddot, theta_f_ddot;              // command filter accelerations (rad/s^2)
  double omega_hat;                             // rotor residual used by U2, U3 (rad/s)
};

// The super-twisting gains of one channel (docs/model.md §4.6).
struct SuperTwistingGains {
  double k1 = 0.0;  // of |S|^(1/2) sw(S) (units of S^(1/2) per s)
  double k2 = 0.0;  // of the integral, v_dot = -k2 sw(S) (units of S per s^2)
};

// What the controller computes from the state alone, before the switch values enter
// (the equivalent-control part of docs/model.md §4, kept apart from the switching part
// so that event mode can try several switch values at one state cheaply).
struct ControllerPreparation {  // prepare() writes every member
  std::array<ChannelSignals, kChannelCount> channel;
  std::array<double, kChannelCount> q;          // reaching gains
  std::array<double, kChannelCount> q_dot;      // gain states' derivatives (adaptive_integral), else 0
  // sw(S_j) of the configured switching function; zeros (not computed) when the inputs
  // carry a switch_override.
  std::array<double, kChannelCount> smooth_sw;
  // w_j = -q_j sw_j + base_j (roll and pitch: + the filter acceleration); super_twisting's
  // v_j is part of base_j.
  std::array<double, kChannelCount> base;
  double cc;  // max(cos phi cos theta, cos_tilt_floor)
};

}  // namespace quadsim
