#include "controllers/backstepping_smc.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>

namespace quadsim {

SuperTwistingGains levant_gains(double lipschitz) { return {1.5 * std::sqrt(lipschitz), 1.1 * lipschitz}; }

CommandFilterZoh::CommandFilterZoh(double wn, double zeta, double period) {
  // exp of the augmented matrix [[A, B], [0, 0]] T holds Phi and Gamma (Van Loan 1978).
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  m(0, 1) = 1.0;
  m(1, 0) = -wn * wn;
  m(1, 1) = -2.0 * zeta * wn;
  m(1, 2) = wn * wn;
  const Eigen::Matrix3d e = (m * period).exp();
  phi_ = {e(0, 0), e(0, 1), e(1, 0), e(1, 1)};
  gamma_ = {e(0, 2), e(1, 2)};
}

CommandFilterState CommandFilterZoh::step(const CommandFilterState& f, double phi_r, double theta_r) const {
  const auto& p = phi_;
  const auto& g = gamma_;
  return {p[0] * f.phi_f + p[1] * f.phi_f_dot + g[0] * phi_r, p[2] * f.phi_f + p[3] * f.phi_f_dot + g[1] * phi_r,
          p[0] * f.theta_f + p[1] * f.theta_f_dot + g[0] * theta_r,
          p[2] * f.theta_f + p[3] * f.theta_f_dot + g[1] * theta_r};
}

BacksteppingSmc::BacksteppingSmc(const SmcParams& params, const QuadrotorParams& vehicle, Friction friction)
    : params_(params),
      vehicle_(vehicle),
      c_(model_coefficients(vehicle)),
      friction_(friction),
      sin_tilt_max_(std::sin(params.tilt_max_deg * std::numbers::pi / 180.0)) {
  const SuperTwistingGains rule = levant_gains(params.st_lipschitz);
  for (int j = 0; j < kChannelCount; ++j)
    st_gains_[j] = {params.st_k1[j] > 0.0 ? params.st_k1[j] : rule.k1, params.st_k2[j] > 0.0 ? params.st_k2[j] : rule.k2};
}

double BacksteppingSmc::friction_term(double v) const {
  // The controller cancels the friction model the plant uses (docs/model.md §3.3).
  return quadsim::friction_term(friction_, v);
}

double BacksteppingSmc::switching_function(double S) const {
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

double BacksteppingSmc::reaching_gain(int j, double S, double q_state) const {
  switch (params_.reaching_law) {
    case ReachingLaw::kNominal:
      return params_.q0;
    case ReachingLaw::kAdaptive:
      return params_.kbar[j] * std::abs(S);
    case ReachingLaw::kAdaptiveOffset:
      return params_.q0 + params_.kbar[j] * std::abs(S);
    case ReachingLaw::kAdaptiveIntegral:
      return q_state;
    case ReachingLaw::kSuperTwisting:
      return st_gains_[j].k1 * std::sqrt(std::abs(S));
  }
  return 0.0;
}

std::array<double, 2> BacksteppingSmc::attitude_command(double ux, double uy, double psi_d) const {
  return attitude_command(ux, uy, std::sin(psi_d), std::cos(psi_d));
}

std::array<double, 2> BacksteppingSmc::attitude_command(double ux, double uy, double spsi, double cpsi) const {
  const double s = sin_tilt_max_;
  const double sin_phi_r = std::clamp(ux * spsi - uy * cpsi, -s, s);
  const double phi_r = std::asin(sin_phi_r);
  // cos(phi_r) = sqrt(1 - sin^2(phi_r)): |phi_r| <= tilt_max < 90 deg.
  const double theta_r = std::asin(std::clamp((ux * cpsi + uy * spsi) / std::sqrt(1.0 - sin_phi_r * sin_phi_r), -s, s));
  return {phi_r, theta_r};
}

double BacksteppingSmc::residual_from_thrust_and_yaw(double u1, double u4) const {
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

ControllerOutputs BacksteppingSmc::compute(const ControllerInputs& in) const {
  ControllerOutputs out;
  compute(in, out);
  return out;
}

void BacksteppingSmc::compute(const ControllerInputs& in, ControllerOutputs& out) const {
  ControllerPreparation prep;
  prepare(in, prep);
  const std::array<double, kChannelCount>& sw = in.switch_override != nullptr ? *in.switch_override : prep.smooth_sw;
  finish(in, prep, sw, out);
  for (int j = 0; j < kChannelCount; ++j) out.S[j] = prep.channel[j].S;
  out.q = prep.q;
  out.sw = sw;
  out.q_dot = prep.q_dot;
  out.phi_d = in.filter.phi_f;
  out.theta_d = in.filter.theta_f;
}

void BacksteppingSmc::prepare(const ControllerInputs& in, ControllerPreparation& prep) const {
  using namespace plant_index;
  const PlantState& x = *in.plant;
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
  // The reaching law (docs/model.md §4.3), chosen once per call rather than per channel.
  prep.q_dot.fill(0.0);
  switch (params_.reaching_law) {
    case ReachingLaw::kNominal:
      prep.q.fill(params_.q0);
      break;
    case ReachingLaw::kAdaptiveIntegral:
      for (int j = 0; j < kChannelCount; ++j) {
        prep.q[j] = in.q_state[j];
        prep.q_dot[j] = params_.kbar[j] * std::abs(prep.channel[j].S);
      }
      break;
    case ReachingLaw::kSuperTwisting:
      for (int j = 0; j < kChannelCount; ++j) {
        prep.q[j] = st_gains_[j].k1 * std::sqrt(std::abs(prep.channel[j].S));
        prep.base[j] += in.v_state[j];  // the integral term of docs/model.md §4.6
      }
      break;
    default:
      for (int j = 0; j < kChannelCount; ++j) prep.q[j] = reaching_gain(j, prep.channel[j].S, in.q_state[j]);
  }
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
  const double cos_phi_cos_theta =
      in.trig != nullptr ? in.trig->cphi * in.trig->cth : std::cos(x[kPhi]) * std::cos(x[kTheta]);
  prep.cc = std::max(cos_phi_cos_theta, params_.cos_tilt_floor);
}

void BacksteppingSmc::finish(const ControllerInputs& in, const ControllerPreparation& prep,
                             const std::array<double, kChannelCount>& sw, ControlCommand& out) const {
  using namespace plant_index;
  const PlantState& x = *in.plant;
  const double m = vehicle_.m, g = vehicle_.g;
  // super_twisting: v_j_dot = -k2_j sw_j, with the switch values in effect.
  if (params_.reaching_law == ReachingLaw::kSuperTwisting)
    for (int j = 0; j < kChannelCount; ++j) out.v_dot[j] = -st_gains_[j].k2 * sw[j];
  else
    out.v_dot.fill(0.0);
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
  const double u4 = (w(channel::kPsi) - c_.a7 * p * q - c_.a8 * friction_term(r)) / c_.b3;

  out.omega_hat = in.measured_residual ? *in.measured_residual : residual_from_thrust_and_yaw(u1, u4);

  // Roll, pitch -> U2, U3; their references' acceleration is the filter's.
  const double wphi = w(channel::kPhi) + out.phi_f_ddot;
  const double wtheta = w(channel::kTheta) + out.theta_f_ddot;
  const double u2 = (wphi - c_.a1 * q * r - c_.a2 * friction_term(p) - c_.a3 * out.omega_hat * q) / c_.b1;
  const double u3 = (wtheta - c_.a4 * p * r - c_.a5 * friction_term(q) - c_.a6 * out.omega_hat * p) / c_.b2;

  out.u = {u1, u2, u3, u4};
}

}  // namespace quadsim
