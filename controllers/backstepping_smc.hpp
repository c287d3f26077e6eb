#pragma once
// Six-channel backstepping sliding-mode controller of docs/model.md §4 with the attitude
// inversion and command filter of docs/model.md §4.1. A pure function of its inputs.

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "quadsim/controllers/boundary_layer.hpp"
#include "quadsim/controllers/controller_signals.hpp"
#include "quadsim/controllers/reaching_law.hpp"
#include "quadsim/controllers/reaching_laws/builtin.hpp"
#include "quadsim/controllers/smc_params.hpp"
#include "quadsim/models/quadrotor.hpp"
#include "quadsim/models/reference.hpp"

namespace quadsim {

// The configuration a right-hand side evaluates (docs/performance.md §10): the
// parameters' reaching law, friction form and actuator as read at run time (the law's
// functions called through its registry entry) ...
struct RuntimeChoice : RuntimeModelChoice {
  static LawState law_state(LawState configured) { return configured; }
  static void law_prepare(const LawContext& c, const ControllerInputs& in, ControllerPreparation& prep) {
    c.law->prepare(c, in, prep);
  }
  static void law_rates(const LawContext& c, const std::array<double, kChannelCount>& sw,
                        std::array<double, kChannelCount>& v_dot) {
    c.law->rates(c, sw, v_dot);
  }
  static double law_gain(const LawContext& c, int j, double S, double state) { return c.law->gain(c, j, S, state); }
  // Whether the controller's inputs carry the measured rotor residual (dc_motor).
  static bool measured_residual(const std::optional<double>& residual) { return residual.has_value(); }
};
// ... or fixed at compile time: the closed loop evaluates its right-hand side through
// the instance of its configuration, in which the choices fold away and the law's
// functions are inlined. The configured values are ignored; the closed loop picks the
// instance that matches them.
template <class Law, ActuatorKind A, Friction F>
struct FixedChoice {
  static constexpr LawState law_state(LawState) { return Law::kState; }
  static void law_prepare(const LawContext& c, const ControllerInputs& in, ControllerPreparation& prep) {
    Law::prepare(c, in, prep);
  }
  static void law_rates(const LawContext& c, const std::array<double, kChannelCount>& sw,
                        std::array<double, kChannelCount>& v_dot) {
    Law::rates(c, sw, v_dot);
  }
  static double law_gain(const LawContext& c, int j, double S, double state) { return Law::gain(c, j, S, state); }
  static constexpr Friction friction(Friction) { return F; }
  static constexpr ActuatorKind actuator(ActuatorKind) { return A; }
  static constexpr bool measured_residual(const std::optional<double>&) { return A == ActuatorKind::kDcMotor; }
};

// Everything compute() reports: the command and the signals it came from.
struct ControllerOutputs : ControlCommand {
  std::array<double, kChannelCount> S{};          // sliding surfaces
  std::array<double, kChannelCount> q{};          // reaching gains in use
  std::array<double, kChannelCount> sw{};         // switching values in use
  std::array<double, kChannelCount> q_dot{};      // adaptive_integral state derivatives
  double phi_d = 0.0, theta_d = 0.0;              // filtered attitude references (rad)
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

class BacksteppingSmc {
 public:
  BacksteppingSmc(const SmcParams& params, const QuadrotorParams& vehicle, Friction friction);

  const SmcParams& params() const { return params_; }

  // The control for the switch values of in.switch_override, or sw(S) without one.
  ControllerOutputs compute(const ControllerInputs& in) const;
  void compute(const ControllerInputs& in, ControllerOutputs& out) const;
  // compute() in two parts: what does not depend on the switch values, then the command
  // for given switch values sw (the overrides of `in` are not used). The signals S_j, q_j
  // and q_dot_j are prep's. K: the configuration choice (RuntimeChoice: the configured
  // one; a FixedChoice must match it, and its measured residual be given exactly for
  // dc_motor).
  template <class K = RuntimeChoice>
  void prepare(const ControllerInputs& in, ControllerPreparation& prep) const;
  template <class K = RuntimeChoice>
  void finish(const ControllerInputs& in, const ControllerPreparation& prep, const std::array<double, kChannelCount>& sw,
              ControlCommand& out) const;

  // docs/model.md §4.2: sign / sat / tanh of S.
  double switching_function(double S) const;
  // docs/model.md §4.3 for a non-state law; for adaptive_integral returns q_state;
  // for super_twisting k1_j |S|^(1/2).
  template <class K = RuntimeChoice>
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
  template <class K = RuntimeChoice>
  double friction_term(double v) const;

  LawContext law_context() const { return {params_, st_gains_, law_}; }

  SmcParams params_;
  const ReachingLawInfo* law_;  // the entry of params_.reaching_law
  QuadrotorParams vehicle_;
  ModelCoefficients c_;
  Friction friction_;
  double sin_tilt_max_;
  std::array<SuperTwistingGains, kChannelCount> st_gains_{};
};

// ---- the right-hand side's part, defined here ---------------------------------------
// The members every closed-loop evaluation calls are defined in this header, so that
// the closed loop (engine/closed_loop.cpp) compiles the controller, the actuator and the
// plant into its right-hand side as one function: the intermediate structs can then stay
// in registers instead of being stored by one function and loaded by the next
// (docs/performance.md §9).

template <class K>
inline double BacksteppingSmc::friction_term(double v) const {
  // The controller cancels the friction model the plant uses (docs/model.md §3.3).
  return quadsim::friction_term(K::friction(friction_), v);
}

inline double BacksteppingSmc::switching_function(double S) const {
  switch (params_.switching) {
    case Switching::kSign:
      return S > 0.0 ? 1.0 : (S < 0.0 ? -1.0 : 0.0);
    case Switching::kSat:
      return std::clamp(S / params_.epsilon, -1.0, 1.0);
    case Switching::kTanh:
      return boundary_layer_tanh(S / params_.epsilon);
  }
  return 0.0;
}

template <class K>
inline double BacksteppingSmc::reaching_gain(int j, double S, double q_state) const {
  return K::law_gain(law_context(), j, S, q_state);
}

inline std::array<double, 2> BacksteppingSmc::attitude_command(double ux, double uy, double spsi, double cpsi) const {
  const double s = sin_tilt_max_;
  const double sin_phi_r = std::clamp(ux * spsi - uy * cpsi, -s, s);
  const double phi_r = std::asin(sin_phi_r);
  // cos(phi_r) = sqrt(1 - sin^2(phi_r)): |phi_r| <= tilt_max < 90 deg.
  const double theta_r = std::asin(std::clamp((ux * cpsi + uy * spsi) / std::sqrt(1.0 - sin_phi_r * sin_phi_r), -s, s));
  return {phi_r, theta_r};
}

inline double BacksteppingSmc::residual_from_thrust_and_yaw(double u1, double u4) const {
  const double thrust_part = u1 / (4.0 * vehicle_.Kp);
  const double yaw_part = u4 / (4.0 * vehicle_.Kd);
  return 2.0 * (std::sqrt(std::max(thrust_part + yaw_part, 0.0)) -
                std::sqrt(std::max(thrust_part - yaw_part, 0.0)));
}

inline ChannelSignals BacksteppingSmc::channel_signals(int j, double p, double v, const AxisReference& ref) const {
  ChannelSignals s;
  s.e = ref.p - p;
  s.e_dot = ref.v - v;
  s.S = v - ref.v - params_.c[j] * s.e;  // = -(e_dot + c e)
  return s;
}

template <class K>
inline void BacksteppingSmc::prepare(const ControllerInputs& in, ControllerPreparation& prep) const {
  using namespace plant_index;
  const double* x = in.plant;
  const CommandFilterState& f = in.filter;
  // Surfaces of docs/model.md §4; the attitude channels track the command filter states.
  prep.channel[channel::kPhi] = channel_signals(channel::kPhi, x[kPhi], x[kPhiDot], {f.phi_f, f.phi_f_dot, 0.0});
  prep.channel[channel::kTheta] =
      channel_signals(channel::kTheta, x[kTheta], x[kThetaDot], {f.theta_f, f.theta_f_dot, 0.0});
  prep.channel[channel::kPsi] = channel_signals(channel::kPsi, x[kPsi], x[kPsiDot], in.reference.psi);
  prep.channel[channel::kX] = channel_signals(channel::kX, x[kX], x[kXDot], in.reference.x);
  prep.channel[channel::kY] = channel_signals(channel::kY, x[kY], x[kYDot], in.reference.y);
  prep.channel[channel::kZ] = channel_signals(channel::kZ, x[kZ], x[kZDot], in.reference.z);
  const std::array<double, kChannelCount> p_d_ddot = {0.0, 0.0, in.reference.psi.a, in.reference.x.a, in.reference.y.a,
                                                      in.reference.z.a};
  for (int j = 0; j < kChannelCount; ++j) {
    const ChannelSignals& c = prep.channel[j];
    // w_j = -q_j sw_j + (-k_j S_j + p_d_ddot_j + c_j e_dot_j); roll and pitch add the
    // filter acceleration, which depends on the switch values of x, y, z.
    prep.base[j] = -params_.k[j] * c.S + p_d_ddot[j] + params_.c[j] * c.e_dot;
  }
  // The reaching law (docs/model.md §4.3): its part, for all channels at once.
  prep.q_dot.fill(0.0);
  K::law_prepare(law_context(), in, prep);
  // Event mode replaces sw(S) (in.switch_override): the switching function is not needed.
  if (in.switch_override == nullptr) {
    if (params_.switching == Switching::kTanh) {  // six at once
      std::array<double, kChannelCount> z;
      for (int j = 0; j < kChannelCount; ++j) z[j] = prep.channel[j].S / params_.epsilon;
      boundary_layer_tanh(z, prep.smooth_sw);
    } else {
      for (int j = 0; j < kChannelCount; ++j) prep.smooth_sw[j] = switching_function(prep.channel[j].S);
    }
  } else {
    prep.smooth_sw.fill(0.0);
  }
  prep.cc = std::max(in.trig.cphi * in.trig.cth, params_.cos_tilt_floor);
}

template <class K>
inline void BacksteppingSmc::finish(const ControllerInputs& in, const ControllerPreparation& prep,
                             const std::array<double, kChannelCount>& sw, ControlCommand& out) const {
  using namespace plant_index;
  const double* x = in.plant;
  const double m = vehicle_.m, g = vehicle_.g;
  // The reaching law's integral states (super_twisting: v_j_dot = -k2_j sw_j), with the
  // switch values in effect.
  K::law_rates(law_context(), sw, out.v_dot);
  const auto w = [&](int j) { return -prep.q[j] * sw[j] + prep.base[j]; };

  // Altitude -> U1.
  const double u1 = std::max(m / prep.cc * (w(channel::kZ) - c_.a11 * x[kZDot] + g), 0.0);

  // Horizontal position -> Ux, Uy.
  const double u1_floor = std::max(u1, params_.thrust_floor_factor * m * g);
  out.ux = m / u1_floor * (w(channel::kX) - c_.a9 * x[kXDot]);
  out.uy = m / u1_floor * (w(channel::kY) - c_.a10 * x[kYDot]);

  // Attitude command (docs/model.md §4.1) through the command filter.
  const auto [phi_r, theta_r] = attitude_command(out.ux, out.uy, in.reference.sin_psi, in.reference.cos_psi);
  out.phi_r = phi_r;
  out.theta_r = theta_r;
  const double wn = params_.filter_wn, zeta = params_.filter_zeta;
  const CommandFilterState& f = in.filter;
  // f_ddot = wn^2 (r - f) - 2 zeta wn f_dot
  out.phi_f_ddot = wn * wn * (phi_r - f.phi_f) - 2.0 * zeta * wn * f.phi_f_dot;
  out.theta_f_ddot = wn * wn * (theta_r - f.theta_f) - 2.0 * zeta * wn * f.theta_f_dot;

  // Yaw -> U4 (needs no rotor residual).
  const double p = x[kPhiDot], q = x[kThetaDot], r = x[kPsiDot];
  const double u4 = (w(channel::kPsi) - c_.a7 * p * q - c_.a8 * friction_term<K>(r)) / c_.b3;

  out.omega_hat = K::measured_residual(in.measured_residual) ? *in.measured_residual
                                                              : residual_from_thrust_and_yaw(u1, u4);

  // Roll, pitch -> U2, U3; their references' acceleration is the filter's.
  const double wphi = w(channel::kPhi) + out.phi_f_ddot;
  const double wtheta = w(channel::kTheta) + out.theta_f_ddot;
  const double u2 = (wphi - c_.a1 * q * r - c_.a2 * friction_term<K>(p) - c_.a3 * out.omega_hat * q) / c_.b1;
  const double u3 = (wtheta - c_.a4 * p * r - c_.a5 * friction_term<K>(q) - c_.a6 * out.omega_hat * p) / c_.b2;

  out.u = {u1, u2, u3, u4};
}

}  // namespace quadsim
