#pragma once
// Six-channel backstepping sliding-mode controller of docs/model.md §4 with the attitude
// inversion and command filter of docs/model.md §4.1. A pure function of its inputs.

#include <array>
#include <optional>

#include "controllers/boundary_layer.hpp"
#include "controllers/smc_params.hpp"
#include "models/quadrotor.hpp"
#include "models/reference.hpp"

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
  const PlantState* plant = nullptr;
  CommandFilterState filter;
  ReferenceSample reference;
  // adaptive_integral: the six q_j states; other laws ignore it.
  std::array<double, kChannelCount> q_state{};
  // super_twisting: the six integral states v_j; other laws ignore it.
  std::array<double, kChannelCount> v_state{};
  // dc_motor: the measured rotor speed residual; otherwise Om_hat is computed from U1, U4.
  std::optional<double> measured_residual;
  // Event mode (docs/event_mode.md): sw(S_j) replaced by these values (sigma_j, or the Filippov
  // equivalent value while sliding). nullptr in smooth mode.
  const std::array<double, kChannelCount>* switch_override = nullptr;
  // Sines and cosines of the plant's angles when the caller has them (the closed loop
  // shares them with the plant); nullptr: computed here.
  const AttitudeTrig* trig = nullptr;
};

// What the control law computes for given switch values (BacksteppingSmc::finish): the
// part every right-hand-side evaluation needs. finish() writes every member, so there are
// no default values to store first (docs/performance.md §7).
struct ControlCommand {
  Inputs u;                                     // commanded U1..U4
  std::array<double, kChannelCount> v_dot;      // super_twisting state derivatives (-k2_j sw_j), else 0
  double ux, uy;                                // position virtual controls (m/s^2 / (U1/m))
  double phi_r, theta_r;                        // raw attitude commands (rad)
  double phi_f_ddot, theta_f_ddot;              // command filter accelerations (rad/s^2)
  double omega_hat;                             // rotor residual used by U2, U3 (rad/s)
};

// Everything compute() reports: the command and the signals it came from.
struct ControllerOutputs : ControlCommand {
  std::array<double, kChannelCount> S{};          // sliding surfaces
  std::array<double, kChannelCount> q{};          // reaching gains in use
  std::array<double, kChannelCount> sw{};         // switching values in use
  std::array<double, kChannelCount> q_dot{};      // adaptive_integral state derivatives
  double phi_d = 0.0, theta_d = 0.0;              // filtered attitude references (rad)
};

// The super-twisting gains of one channel (docs/model.md §4.6).
struct SuperTwistingGains {
  double k1 = 0.0;  // of |S|^(1/2) sw(S) (units of S^(1/2) per s)
  double k2 = 0.0;  // of the integral, v_dot = -k2 sw(S) (units of S per s^2)
};
// Levant's rule for a perturbation of S_dot whose time derivative is bounded by L:
// k1 = 1.5 sqrt(L), k2 = 1.1 L (Levant 1998, 2003).
SuperTwistingGains levant_gains(double lipschitz);

// The second-order command filter of docs/model.md §4.1 advanced over one sample period
// with its input held (exact zero-order-hold discretisation, docs/model.md §15.2):
// [f, f_dot](t_k + T) = Phi [f, f_dot](t_k) + Gamma r_k, Phi = exp(A T),
// Gamma = int_0^T exp(A s) ds B, A = [[0, 1], [-wn^2, -2 zeta wn]], B = [0, wn^2].
class CommandFilterZoh {
 public:
  CommandFilterZoh(double wn, double zeta, double period);
  CommandFilterState step(const CommandFilterState& f, double phi_r, double theta_r) const;
  const std::array<double, 4>& phi() const { return phi_; }     // row-major 2 x 2
  const std::array<double, 2>& gamma() const { return gamma_; }

 private:
  std::array<double, 4> phi_{};
  std::array<double, 2> gamma_{};
};

// What the controller computes from the state alone, before the switch values enter
// (the equivalent-control part of docs/model.md §4, kept apart from the switching part
// so that event mode can try several switch values at one state cheaply).
struct ControllerPreparation {  // prepare() writes every member
  std::array<ChannelSignals, kChannelCount> channel;
  std::array<double, kChannelCount> q;          // reaching gains
  std::array<double, kChannelCount> q_dot;      // adaptive_integral state derivatives, else 0
  // sw(S_j) of the configured switching function; zeros (not computed) when the inputs
  // carry a switch_override.
  std::array<double, kChannelCount> smooth_sw;
  // w_j = -q_j sw_j + base_j (roll and pitch: + the filter acceleration); super_twisting's
  // v_j is part of base_j.
  std::array<double, kChannelCount> base;
  double cc;  // max(cos phi cos theta, cos_tilt_floor)
};

class BacksteppingSmc {
 public:
  BacksteppingSmc(const SmcParams& params, const QuadrotorParams& vehicle, Friction friction);

  const SmcParams& params() const { return params_; }

  // The control for the switch values of in.switch_override, or sw(S) without one.
  ControllerOutputs compute(const ControllerInputs& in) const;
  void compute(const ControllerInputs& in, ControllerOutputs& out) const;
  // compute() in two parts: what does not depend on the switch values, then the command
  // for given switch values sw (the overrides of `in` are not used). The signals S_j, q_j
  // and q_dot_j are prep's.
  void prepare(const ControllerInputs& in, ControllerPreparation& prep) const;
  void finish(const ControllerInputs& in, const ControllerPreparation& prep, const std::array<double, kChannelCount>& sw,
              ControlCommand& out) const;

  // docs/model.md §4.2: sign / sat / tanh of S.
  double switching_function(double S) const;
  // docs/model.md §4.3 for a non-state law; for adaptive_integral returns q_state;
  // for super_twisting k1_j |S|^(1/2).
  double reaching_gain(int channel, double S, double q_state) const;
  // The gains in use on channel j (st_k1 / st_k2, or Levant's rule where those are 0).
  SuperTwistingGains super_twisting_gains(int channel) const { return st_gains_[channel]; }
  // docs/model.md §4.1 attitude inversion of (Ux, Uy) for yaw psi_d: returns {phi_r, theta_r}.
  std::array<double, 2> attitude_command(double ux, double uy, double psi_d) const;
  // The same from sin(psi_d) and cos(psi_d).
  std::array<double, 2> attitude_command(double ux, double uy, double sin_psi_d, double cos_psi_d) const;
  // docs/model.md §4: Om_hat from U1 and U4 alone.
  double residual_from_thrust_and_yaw(double u1, double u4) const;

 private:
  ChannelSignals channel_signals(int channel, double p, double v, const AxisReference& ref) const;
  double friction_term(double v) const;

  SmcParams params_;
  QuadrotorParams vehicle_;
  ModelCoefficients c_;
  Friction friction_;
  double sin_tilt_max_;
  std::array<SuperTwistingGains, kChannelCount> st_gains_{};
};

}  // namespace quadsim
