#include "quadsim/controllers/backstepping_smc.hpp"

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
      law_(&reaching_law_info(params.reaching_law)),
      vehicle_(vehicle),
      c_(model_coefficients(vehicle)),
      friction_(friction),
      sin_tilt_max_(std::sin(params.tilt_max_deg * std::numbers::pi / 180.0)) {
  const SuperTwistingGains rule = levant_gains(params.st_lipschitz);
  for (int j = 0; j < kChannelCount; ++j)
    st_gains_[j] = {params.st_k1[j] > 0.0 ? params.st_k1[j] : rule.k1, params.st_k2[j] > 0.0 ? params.st_k2[j] : rule.k2};
}

std::array<double, 2> BacksteppingSmc::attitude_command(double ux, double uy, double psi_d) const {
  return attitude_command(ux, uy, std::sin(psi_d), std::cos(psi_d));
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

}  // namespace quadsim
