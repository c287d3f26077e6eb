// The closed loop's Jacobian df/dx (docs/model.md §8.1): the evaluation of
// ClosedLoop::rhs (docs/model.md §4.5's order) repeated with the chain rule, each
// intermediate quantity carried with its gradient with respect to the closed-loop state.
// Derived by hand from docs/model.md §3-§6; tests/test_jacobian.cpp checks it against
// central differences of rhs() for every configuration it covers.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <Eigen/Core>

#include "quadsim/engine/closed_loop.hpp"

namespace quadsim {
namespace {

constexpr int kMaxStates = 26;  // docs/model.md §6: 12 + 4 + 6 (q_j) + 4 (rotors)

// d(quantity)/dx: one row, on the stack; entries n and up stay zero (fixed size: the
// compiler unrolls and vectorises every operation).
using Grad = Eigen::Matrix<double, 1, kMaxStates>;

// Branch of clamp(v, lo, hi) that std::clamp takes: v itself unless v < lo or hi < v.
bool inside(double v, double lo, double hi) { return !(v < lo) && !(hi < v); }

// F'(v) of the friction term (docs/model.md §3.3): 2 v for v^2, 2 |v| for v |v|.
double friction_slope(Friction friction, double v) { return friction == Friction::kOdd ? 2.0 * std::abs(v) : 2.0 * v; }

}  // namespace

bool analytic_jacobian_covers(const Scenario& s) {
  const SmcParams& c = s.controller;
  const bool law = c.reaching_law == ReachingLaw::kNominal || c.reaching_law == ReachingLaw::kAdaptive ||
                   c.reaching_law == ReachingLaw::kAdaptiveOffset || c.reaching_law == ReachingLaw::kAdaptiveIntegral;
  const bool switching = c.switching == Switching::kSign || c.switching == Switching::kSat ||
                         c.switching == Switching::kTanh;
  const ActuatorKind a = s.actuator.kind;
  const bool actuator = a == ActuatorKind::kIdeal || a == ActuatorKind::kSaturated || a == ActuatorKind::kDcMotor;
  const bool friction = s.friction == Friction::kSquared || s.friction == Friction::kOdd;
  return law && switching && actuator && friction && c.switching_mode == SwitchingMode::kSmooth &&
         make_state_layout(s).size <= kMaxStates;
}

void ClosedLoop::jacobian(double t, std::span<const double> x, std::span<double> jac) const {
  if (!analytic_jacobian_covers(scenario_))
    throw std::logic_error("ClosedLoop::jacobian: configuration not covered by the analytic Jacobian");
  using namespace plant_index;
  const int n = layout_.size;
  const SmcParams& cp = scenario_.controller;
  const ModelCoefficients& a = plant_.coefficients();
  const double m = scenario_.vehicle.m, g = scenario_.vehicle.g;
  const Friction friction = scenario_.friction;
  const ReferenceSample ref = reference_and_disturbance(t, nullptr);
  const AttitudeTrig tr = attitude_trig(x[kPhi], x[kTheta], x[kPsi]);
  const double p = x[kPhiDot], q = x[kThetaDot], r = x[kPsiDot];
  // A gradient's unit entries are added where they are (x_i's own derivative is e_i).

  // ---- Channels (docs/model.md §4): S_j, w_j and their gradients. The attitude
  // channels' p_d, p_d_dot are the filter states 12-15.
  struct Channel {
    int p, v, pd, vd;  // state indices of p, v and (roll, pitch) of p_d, p_d_dot; -1: a function of t
    AxisReference ref;
  };
  const std::array<Channel, kChannelCount> channels = {{{kPhi, kPhiDot, 12, 13, {x[12], x[13], 0.0}},
                                                        {kTheta, kThetaDot, 14, 15, {x[14], x[15], 0.0}},
                                                        {kPsi, kPsiDot, -1, -1, ref.psi},
                                                        {kX, kXDot, -1, -1, ref.x},
                                                        {kY, kYDot, -1, -1, ref.y},
                                                        {kZ, kZDot, -1, -1, ref.z}}};
  std::array<double, kChannelCount> w{};
  std::array<Grad, kChannelCount> dw;
  std::array<double, kChannelCount> q_dot_slope{};  // adaptive_integral: d q_j_dot / dS_j
  for (int j = 0; j < kChannelCount; ++j) {
    const Channel& ch = channels[j];
    const double c = cp.c[j], k = cp.k[j], kbar = cp.kbar[j];
    const double e_p = ch.ref.p - x[ch.p], e_v = ch.ref.v - x[ch.v];
    const double S = x[ch.v] - ch.ref.v - c * e_p;  // S = v - p_d_dot - c e
    const double sign_S = S < 0.0 ? -1.0 : 1.0;     // d|S|/dS, the branch S >= 0 at S = 0
    // Reaching gain q_j (docs/model.md §4.3) and dq_j/dS_j.
    double q_j = 0.0, dq_dS = 0.0;
    switch (cp.reaching_law) {
      case ReachingLaw::kNominal:
        q_j = cp.q0;
        break;
      case ReachingLaw::kAdaptive:
        q_j = kbar * std::abs(S);
        dq_dS = kbar * sign_S;
        break;
      case ReachingLaw::kAdaptiveOffset:
        q_j = cp.q0 + kbar * std::abs(S);
        dq_dS = kbar * sign_S;
        break;
      case ReachingLaw::kAdaptiveIntegral:  // a state: dq_j = e_(q_offset + j)
        q_j = x[layout_.q_offset + j];
        q_dot_slope[j] = kbar * sign_S;  // q_j_dot = kbar_j |S_j|
        break;
      default:  // excluded by analytic_jacobian_covers
        break;
    }
    // Switching function (docs/model.md §4.2) and dsw/dS.
    double sw = 0.0, dsw_dS = 0.0;
    const double eps = cp.epsilon;
    switch (cp.switching) {
      case Switching::kSign:  // constant away from S = 0
        sw = S > 0.0 ? 1.0 : (S < 0.0 ? -1.0 : 0.0);
        break;
      case Switching::kSat:
        sw = std::clamp(S / eps, -1.0, 1.0);
        if (inside(S / eps, -1.0, 1.0)) dsw_dS = 1.0 / eps;
        break;
      case Switching::kTanh:
        sw = boundary_layer_tanh(S / eps);
        dsw_dS = (1.0 - sw * sw) / eps;
        break;
    }
    // w_j = -q_j sw_j - k_j S_j + p_d_ddot_j + c_j e_dot_j (roll, pitch: p_d_ddot from the
    // filter, added below): dw = (-sw dq/dS - q dsw/dS - k) dS + c de_dot, with
    // dS = e_v + c e_p (- c e_pd - e_vd) and de_dot = -e_v (+ e_vd).
    w[j] = -q_j * sw - k * S + ch.ref.a + c * e_v;
    const double dw_dS = -sw * dq_dS - q_j * dsw_dS - k;
    Grad& d = dw[j];
    d.setZero();
    d[ch.v] = dw_dS - c;
    d[ch.p] = dw_dS * c;
    if (ch.pd >= 0) {
      d[ch.pd] = -dw_dS * c;
      d[ch.vd] = -dw_dS + c;
    }
    if (layout_.q_offset >= 0) d[layout_.q_offset + j] = -sw;
  }

  // ---- Altitude -> U1 (cc floor, U1 >= 0).
  const double cos_prod = tr.cphi * tr.cth;
  const double cc = std::max(cos_prod, cp.cos_tilt_floor);
  const bool cc_free = !(cos_prod < cp.cos_tilt_floor);
  const double W = w[channel::kZ] - a.a11 * x[kZDot] + g;
  const double u1_raw = m / cc * W;
  const double u1 = std::max(u1_raw, 0.0);
  Grad du1 = Grad::Zero();
  if (!(u1_raw < 0.0)) {
    // dU1 = m/cc dW - m W / cc^2 dcc, dW = dw_z - a11 e_z_dot, dcc = d(cos phi cos theta)
    du1 = (m / cc) * dw[channel::kZ];
    du1[kZDot] -= m / cc * a.a11;
    if (cc_free) {
      const double f = m * W / (cc * cc);
      du1[kPhi] += f * tr.sphi * tr.cth;
      du1[kTheta] += f * tr.cphi * tr.sth;
    }
  }

  // ---- Horizontal position -> Ux, Uy through U1' = max(U1, floor).
  const double thrust_floor = cp.thrust_floor_factor * m * g;
  const double u1f = std::max(u1, thrust_floor);
  const bool u1f_free = !(u1 < thrust_floor);
  const double X = w[channel::kX] - a.a9 * x[kXDot], Y = w[channel::kY] - a.a10 * x[kYDot];
  const double ux = m / u1f * X, uy = m / u1f * Y;
  Grad dux = (m / u1f) * dw[channel::kX], duy = (m / u1f) * dw[channel::kY];
  dux[kXDot] -= m / u1f * a.a9;
  duy[kYDot] -= m / u1f * a.a10;
  if (u1f_free) {
    dux -= (ux / u1f) * du1;  // d(m X / U1') = m/U1' dX - (m X / U1'^2) dU1'
    duy -= (uy / u1f) * du1;
  }

  // ---- Attitude command (docs/model.md §4.1) and the command filter.
  const double s_max = std::sin(cp.tilt_max_deg * std::numbers::pi / 180.0);
  const double spd = ref.sin_psi, cpd = ref.cos_psi;
  const double sin_phi_raw = ux * spd - uy * cpd;
  const double sin_phi_r = std::clamp(sin_phi_raw, -s_max, s_max);
  const bool phi_free = inside(sin_phi_raw, -s_max, s_max);
  const double cos_phi_r = std::sqrt(1.0 - sin_phi_r * sin_phi_r);
  const double arg = (ux * cpd + uy * spd) / cos_phi_r;
  const double sin_theta_r = std::clamp(arg, -s_max, s_max);
  const bool theta_free = inside(arg, -s_max, s_max);
  const double cos_theta_r = std::sqrt(1.0 - sin_theta_r * sin_theta_r);
  Grad dphi_r = Grad::Zero(), dtheta_r = Grad::Zero();
  if (phi_free) dphi_r = (spd * dux - cpd * duy) / cos_phi_r;  // d asin(s) = ds / sqrt(1 - s^2)
  if (theta_free) {
    // arg = (Ux c + Uy s) / cos(phi_r), d cos(phi_r) = -sin(phi_r) dphi_r
    dtheta_r = ((cpd * dux + spd * duy) / cos_phi_r + (arg * sin_phi_r / cos_phi_r) * dphi_r) / cos_theta_r;
  }
  const double wn2 = cp.filter_wn * cp.filter_wn, damping = 2.0 * cp.filter_zeta * cp.filter_wn;
  // f_ddot = wn^2 (r - f) - 2 zeta wn f_dot
  const double phi_f_ddot = wn2 * (std::asin(sin_phi_r) - x[12]) - damping * x[13];
  const double theta_f_ddot = wn2 * (std::asin(sin_theta_r) - x[14]) - damping * x[15];
  Grad dphi_f_ddot = wn2 * dphi_r, dtheta_f_ddot = wn2 * dtheta_r;
  dphi_f_ddot[12] -= wn2;
  dphi_f_ddot[13] -= damping;
  dtheta_f_ddot[14] -= wn2;
  dtheta_f_ddot[15] -= damping;

  // ---- Yaw -> U4 = (w_psi - a7 p q - a8 F(r)) / b3.
  const double u4 = (w[channel::kPsi] - a.a7 * p * q - a.a8 * friction_term(friction, r)) / a.b3;
  Grad du4 = dw[channel::kPsi] / a.b3;
  du4[kPhiDot] -= a.a7 * q / a.b3;
  du4[kThetaDot] -= a.a7 * p / a.b3;
  du4[kPsiDot] -= a.a8 * friction_slope(friction, r) / a.b3;

  // ---- Om_hat: measured (dc_motor) or from U1 and U4 (docs/model.md §4.5).
  const bool motor = layout_.rotor_offset >= 0;
  const int ro = layout_.rotor_offset;
  double om_hat = 0.0;
  Grad dom_hat = Grad::Zero();
  if (motor) {
    om_hat = x[ro] - x[ro + 1] + x[ro + 2] - x[ro + 3];
    dom_hat[ro] = dom_hat[ro + 2] = 1.0;
    dom_hat[ro + 1] = dom_hat[ro + 3] = -1.0;
  } else {
    // 2 (sqrt(max(T + Y, 0)) - sqrt(max(T - Y, 0))), T = U1/(4 Kp), Y = U4/(4 Kd)
    const QuadrotorParams& v = scenario_.vehicle;
    const double tp = u1 / (4.0 * v.Kp), yp = u4 / (4.0 * v.Kd);
    const double plus = tp + yp, minus = tp - yp;
    const double root_plus = plus > 0.0 ? std::sqrt(plus) : 0.0, root_minus = minus > 0.0 ? std::sqrt(minus) : 0.0;
    om_hat = 2.0 * (root_plus - root_minus);
    // d sqrt(s) = ds / (2 sqrt(s)) where s > 0
    const double gp = plus > 0.0 ? 1.0 / root_plus : 0.0, gm = minus > 0.0 ? 1.0 / root_minus : 0.0;
    dom_hat = ((gp - gm) / (4.0 * v.Kp)) * du1 + ((gp + gm) / (4.0 * v.Kd)) * du4;
  }

  // ---- Roll, pitch -> U2, U3 (references' acceleration from the filter).
  //   U2 = (w_phi + phi_f_ddot - a1 q r - a2 F(p) - a3 Om_hat q) / b1
  //   U3 = (w_theta + theta_f_ddot - a4 p r - a5 F(q) - a6 Om_hat p) / b2
  const double u2 = (w[channel::kPhi] + phi_f_ddot - a.a1 * q * r - a.a2 * friction_term(friction, p) -
                     a.a3 * om_hat * q) / a.b1;
  const double u3 = (w[channel::kTheta] + theta_f_ddot - a.a4 * p * r - a.a5 * friction_term(friction, q) -
                     a.a6 * om_hat * p) / a.b2;
  Grad du2 = (dw[channel::kPhi] + dphi_f_ddot - (a.a3 * q) * dom_hat) / a.b1;
  du2[kThetaDot] -= (a.a1 * r + a.a3 * om_hat) / a.b1;
  du2[kPsiDot] -= a.a1 * q / a.b1;
  du2[kPhiDot] -= a.a2 * friction_slope(friction, p) / a.b1;
  Grad du3 = (dw[channel::kTheta] + dtheta_f_ddot - (a.a6 * p) * dom_hat) / a.b2;
  du3[kPhiDot] -= (a.a4 * r + a.a6 * om_hat) / a.b2;
  du3[kPsiDot] -= a.a4 * p / a.b2;
  du3[kThetaDot] -= a.a5 * friction_slope(friction, q) / a.b2;
  const std::array<double, 4> u_cmd = {u1, u2, u3, u4};
  const std::array<const Grad*, 4> du_cmd = {&du1, &du2, &du3, &du4};

  // ---- Actuator (docs/model.md §3.4): applied U and residual Om for the plant.
  const RotorAllocation& alloc = actuator_.allocation();
  const auto& A = alloc.matrix();
  const auto& A_inv = alloc.inverse();
  // Rotor speeds asked by the commanded U: sqrt(max(s_i, 0)), s = A^-1 U; their gradients.
  std::array<double, 4> speed_cmd{};
  std::array<Grad, 4> dspeed_cmd;
  for (int i = 0; i < 4; ++i) {
    double s = 0.0;
    for (int k = 0; k < 4; ++k) s += A_inv[i][k] * u_cmd[k];
    dspeed_cmd[i].setZero();
    if (s > 0.0) {
      speed_cmd[i] = std::sqrt(s);
      for (int k = 0; k < 4; ++k)
        if (A_inv[i][k] != 0.0) dspeed_cmd[i] += (A_inv[i][k] / (2.0 * speed_cmd[i])) * *du_cmd[k];
    }
  }
  std::array<double, 4> omega{};  // rotor speeds acting on the plant
  std::array<Grad, 4> domega;
  std::array<double, 4> u_applied{};
  std::array<const Grad*, 4> du_applied = du_cmd;
  std::array<Grad, 4> du_from_speeds;
  if (actuator_.kind() == ActuatorKind::kIdeal) {
    omega = speed_cmd;
    domega = dspeed_cmd;
    u_applied = u_cmd;
  } else {
    const double lo = scenario_.actuator.omega_min, hi = scenario_.actuator.omega_max;
    for (int i = 0; i < 4; ++i) {
      if (motor) {
        omega[i] = x[ro + i];
        domega[i].setZero();
        domega[i][ro + i] = 1.0;
      } else {  // saturated: clamp(speed, omega_min, omega_max)
        omega[i] = std::clamp(speed_cmd[i], lo, hi);
        if (inside(speed_cmd[i], lo, hi)) {
          domega[i] = dspeed_cmd[i];
        } else {
          domega[i].setZero();
        }
      }
    }
    // U = A (Om_1^2 .. Om_4^2): dU_k = sum_i 2 A_ki Om_i dOm_i
    for (int k = 0; k < 4; ++k) {
      du_from_speeds[k].setZero();
      for (int i = 0; i < 4; ++i) {
        u_applied[k] += A[k][i] * omega[i] * omega[i];
        if (A[k][i] != 0.0) du_from_speeds[k] += (2.0 * A[k][i] * omega[i]) * domega[i];
      }
      du_applied[k] = &du_from_speeds[k];
    }
  }
  const double om = omega[0] - omega[1] + omega[2] - omega[3];
  const Grad dom = domega[0] - domega[1] + domega[2] - domega[3];
  const double thrust_acc = u_applied[0] / m;

  // ---- Rows. Start from zero; every nonzero row is written below.
  std::fill(jac.begin(), jac.begin() + static_cast<std::ptrdiff_t>(n) * n, 0.0);
  const auto row = [&](int i) { return jac.subspan(static_cast<std::size_t>(i) * n, static_cast<std::size_t>(n)); };
  const auto set_row = [&](int i, const Grad& d) {
    const std::span<double> out = row(i);
    for (int j = 0; j < n; ++j) out[j] = d[j];
  };
  // Kinematic rows: d(angle)/dt = rate, d(position)/dt = velocity; the filter likewise.
  for (int i : {kPhi, kTheta, kPsi, kX, kY, kZ, 12, 14}) row(i)[i + 1] = 1.0;
  // docs/model.md §3.1
  {
    Grad d = a.b1 * *du_applied[1] + (a.a3 * q) * dom;  // phi_ddot
    d[kThetaDot] += a.a1 * r + a.a3 * om;
    d[kPsiDot] += a.a1 * q;
    d[kPhiDot] += a.a2 * friction_slope(friction, p);
    set_row(kPhiDot, d);
  }
  {
    Grad d = a.b2 * *du_applied[2] + (a.a6 * p) * dom;  // theta_ddot
    d[kPhiDot] += a.a4 * r + a.a6 * om;
    d[kPsiDot] += a.a4 * p;
    d[kThetaDot] += a.a5 * friction_slope(friction, q);
    set_row(kThetaDot, d);
  }
  {
    Grad d = a.b3 * *du_applied[3];  // psi_ddot
    d[kPhiDot] += a.a7 * q;
    d[kThetaDot] += a.a7 * p;
    d[kPsiDot] += a.a8 * friction_slope(friction, r);
    set_row(kPsiDot, d);
  }
  // Translational rows: a_i v + c_i(phi, theta, psi) U1/m, with the direction cosines c_i.
  const double cphi = tr.cphi, sphi = tr.sphi, cth = tr.cth, sth = tr.sth, cpsi = tr.cpsi, spsi = tr.spsi;
  const auto translational = [&](int i, int v, double a_v, double c, double dc_phi, double dc_theta, double dc_psi) {
    Grad d = (c / m) * *du_applied[0];
    d[v] += a_v;
    d[kPhi] += thrust_acc * dc_phi;
    d[kTheta] += thrust_acc * dc_theta;
    d[kPsi] += thrust_acc * dc_psi;
    set_row(i, d);
  };
  translational(kXDot, kXDot, a.a9, cphi * sth * cpsi + sphi * spsi, -sphi * sth * cpsi + cphi * spsi,
                cphi * cth * cpsi, -cphi * sth * spsi + sphi * cpsi);
  translational(kYDot, kYDot, a.a10, cphi * sth * spsi - sphi * cpsi, -sphi * sth * spsi - cphi * cpsi,
                cphi * cth * spsi, cphi * sth * cpsi + sphi * spsi);
  translational(kZDot, kZDot, a.a11, cphi * cth, -sphi * cth, -cphi * sth, 0.0);
  // Command filter accelerations (docs/model.md §4.1).
  set_row(13, dphi_f_ddot);
  set_row(15, dtheta_f_ddot);
  // adaptive_integral: q_j_dot = kbar_j |S_j|, d = kbar_j sign(S_j) dS_j.
  if (layout_.q_offset >= 0) {
    for (int j = 0; j < kChannelCount; ++j) {
      const Channel& ch = channels[j];
      const std::span<double> out = row(layout_.q_offset + j);
      const double c = cp.c[j], f = q_dot_slope[j];
      out[ch.v] = f;
      out[ch.p] = f * c;
      if (ch.pd >= 0) {
        out[ch.pd] = -f * c;
        out[ch.vd] = -f;
      }
    }
  }
  // dc_motor (docs/model.md §3.4): Om_i_dot = b V_i - beta0 - beta1 Om_i - beta2 Om_i^2 with
  // V_i = clamp((beta0 + beta1 Om_i* + beta2 Om_i*^2 + k_m (Om_i* - Om_i)) / b, v_min, v_max).
  if (motor) {
    const DcMotorParams& mp = scenario_.actuator.motor;
    for (int i = 0; i < 4; ++i) {
      const double target = speed_cmd[i];
      const double v_raw =
          (mp.beta0 + mp.beta1 * target + mp.beta2 * target * target + mp.k_m * (target - omega[i])) / mp.b;
      Grad d = Grad::Zero();
      if (inside(v_raw, mp.v_min, mp.v_max)) {  // b dV = (beta1 + 2 beta2 Om* + k_m) dOm* - k_m dOm
        d = (mp.beta1 + 2.0 * mp.beta2 * target + mp.k_m) * dspeed_cmd[i];
        d[ro + i] -= mp.k_m;
      }
      d[ro + i] -= mp.beta1 + 2.0 * mp.beta2 * omega[i];
      set_row(ro + i, d);
    }
  }
}

void ClosedLoop::jacobian_held(double /*t*/, std::span<const double> x, const Held& held,
                               std::span<double> jac) const {
  // The plant (and rotors) between two samples (docs/model.md §15): rhs_held with the
  // commanded input fixed, so that only the plant's own terms and, for dc_motor, the
  // rotor states move the derivatives. The controller's states have derivative 0.
  using namespace plant_index;
  const int n = layout_.size;
  const ModelCoefficients& a = plant_.coefficients();
  const double m = plant_.params().m;
  const Friction friction = scenario_.friction;
  const AttitudeTrig tr = attitude_trig(x[kPhi], x[kTheta], x[kPsi]);
  const double p = x[kPhiDot], q = x[kThetaDot], r = x[kPsiDot];
  const Inputs commanded = {held[0], held[1], held[2], held[3]};
  const bool motor = layout_.rotor_offset >= 0;
  const int ro = layout_.rotor_offset;
  const std::span<const double> rotors = motor ? x.subspan(ro, 4) : std::span<const double>{};
  const ActuatorOutput act = actuator_.apply(commanded, rotors);
  // dU_k/dOm_i = 2 A_ki Om_i and dOm/dOm_i = +-1 for the rotor states; nothing else moves U.
  const auto& A = actuator_.allocation().matrix();
  const auto du = [&](int k, int i) { return motor ? 2.0 * A[k][i] * rotors[i] : 0.0; };
  constexpr std::array<double, 4> kResidualSign = {1.0, -1.0, 1.0, -1.0};

  std::fill(jac.begin(), jac.begin() + static_cast<std::ptrdiff_t>(n) * n, 0.0);
  const auto at = [&](int i, int j) -> double& { return jac[static_cast<std::size_t>(i) * n + j]; };
  for (int i : {kPhi, kTheta, kPsi, kX, kY, kZ}) at(i, i + 1) = 1.0;
  // phi_ddot = a1 q r + a2 F(p) + a3 Om q + b1 U2 + d_phi (docs/model.md §3.1)
  at(kPhiDot, kPhiDot) = a.a2 * friction_slope(friction, p);
  at(kPhiDot, kThetaDot) = a.a1 * r + a.a3 * act.residual;
  at(kPhiDot, kPsiDot) = a.a1 * q;
  // theta_ddot = a4 p r + a5 F(q) + a6 Om p + b2 U3 + d_theta
  at(kThetaDot, kPhiDot) = a.a4 * r + a.a6 * act.residual;
  at(kThetaDot, kThetaDot) = a.a5 * friction_slope(friction, q);
  at(kThetaDot, kPsiDot) = a.a4 * p;
  // psi_ddot = a7 p q + a8 F(r) + b3 U4 + d_psi
  at(kPsiDot, kPhiDot) = a.a7 * q;
  at(kPsiDot, kThetaDot) = a.a7 * p;
  at(kPsiDot, kPsiDot) = a.a8 * friction_slope(friction, r);
  // Translational: a_v v + c(phi, theta, psi) U1/m, with the direction cosines c.
  const double cphi = tr.cphi, sphi = tr.sphi, cth = tr.cth, sth = tr.sth, cpsi = tr.cpsi, spsi = tr.spsi;
  const double thrust_acc = act.applied[0] / m;
  struct Row {
    int i, v;
    double a_v, c, dc_phi, dc_theta, dc_psi;
  };
  const std::array<Row, 3> rows = {{
      {kXDot, kXDot, a.a9, cphi * sth * cpsi + sphi * spsi, -sphi * sth * cpsi + cphi * spsi, cphi * cth * cpsi,
       -cphi * sth * spsi + sphi * cpsi},
      {kYDot, kYDot, a.a10, cphi * sth * spsi - sphi * cpsi, -sphi * sth * spsi - cphi * cpsi, cphi * cth * spsi,
       cphi * sth * cpsi + sphi * spsi},
      {kZDot, kZDot, a.a11, cphi * cth, -sphi * cth, -cphi * sth, 0.0},
  }};
  for (const Row& row : rows) {
    at(row.i, row.v) = row.a_v;
    at(row.i, kPhi) = thrust_acc * row.dc_phi;
    at(row.i, kTheta) = thrust_acc * row.dc_theta;
    at(row.i, kPsi) = thrust_acc * row.dc_psi;
  }
  if (!motor) return;
  for (int i = 0; i < 4; ++i) {
    const int om_i = ro + i;
    at(kPhiDot, om_i) = a.b1 * du(1, i) + a.a3 * q * kResidualSign[i];
    at(kThetaDot, om_i) = a.b2 * du(2, i) + a.a6 * p * kResidualSign[i];
    at(kPsiDot, om_i) = a.b3 * du(3, i);
    for (const Row& row : rows) at(row.i, om_i) = row.c / m * du(0, i);
  }
  // Om_i_dot = b V_i - beta0 - beta1 Om_i - beta2 Om_i^2, V_i = clamp((beta0 + beta1 Om_i* +
  // beta2 Om_i*^2 + k_m (Om_i* - Om_i)) / b, v_min, v_max), Om_i* from the held command.
  const DcMotorParams& mp = scenario_.actuator.motor;
  const RotorSpeeds target = actuator_.allocation().rotor_speeds(commanded);
  for (int i = 0; i < 4; ++i) {
    const double om = rotors[i], star = target[i];
    const double v_raw = (mp.beta0 + mp.beta1 * star + mp.beta2 * star * star + mp.k_m * (star - om)) / mp.b;
    double d = -(mp.beta1 + 2.0 * mp.beta2 * om);
    if (inside(v_raw, mp.v_min, mp.v_max)) d -= mp.k_m;
    at(ro + i, ro + i) = d;
  }
}

}  // namespace quadsim
