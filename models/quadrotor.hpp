#pragma once
// The 12-state quadrotor plant of docs/model.md §3 and the rotor allocation.
// State order (docs/model.md §1): phi, phi_dot, theta, theta_dot, psi, psi_dot, x, x_dot, y, y_dot, z, z_dot.

#include <algorithm>
#include <array>
#include <cmath>

#include "quadsim/models/quadrotor_params.hpp"

namespace quadsim {

using PlantState = std::array<double, 12>;
using Inputs = std::array<double, 4>;       // U1 (N), U2 (N), U3 (N), U4 (N m)
using RotorSpeeds = std::array<double, 4>;  // Om_1..Om_4 (rad/s)

namespace plant_index {
inline constexpr int kPhi = 0, kPhiDot = 1, kTheta = 2, kThetaDot = 3, kPsi = 4, kPsiDot = 5;
inline constexpr int kX = 6, kXDot = 7, kY = 8, kYDot = 9, kZ = 10, kZDot = 11;
}  // namespace plant_index

// The allocation U = A * (Om_1^2 .. Om_4^2) of docs/model.md §3.2 and its inverse.
class RotorAllocation {
 public:
  explicit RotorAllocation(const QuadrotorParams& p);
  // U from squared rotor speeds.
  Inputs inputs_from_squared_speeds(const std::array<double, 4>& omega_squared) const;
  // A^-1 U, unclamped.
  std::array<double, 4> squared_speeds(const Inputs& u) const;
  // sqrt(max(A^-1 U, 0)).
  RotorSpeeds rotor_speeds(const Inputs& u) const;
  const std::array<std::array<double, 4>, 4>& matrix() const { return a_; }
  const std::array<std::array<double, 4>, 4>& inverse() const { return a_inv_; }

 private:
  std::array<std::array<double, 4>, 4> a_;
  std::array<std::array<double, 4>, 4> a_inv_;
  double p4_, p2_, d4_;  // 1/(4 Kp), 1/(2 Kp), 1/(4 Kd): the entries of a_inv_
};

// Sines and cosines of the Euler angles phi, theta, psi: computed once per right-hand
// side and shared by the plant and the controller.
struct AttitudeTrig {
  double sphi = 0.0, cphi = 1.0, sth = 0.0, cth = 1.0, spsi = 0.0, cpsi = 1.0;
};
inline AttitudeTrig attitude_trig(double phi, double theta, double psi) {
  return {std::sin(phi), std::cos(phi), std::sin(theta), std::cos(theta), std::sin(psi), std::cos(psi)};
}

// The quadratic friction term (docs/model.md §3.3): v^2 (the paper's) or v|v| (`odd`).
inline double friction_term(Friction friction, double v) { return friction == Friction::kOdd ? v * (v < 0 ? -v : v) : v * v; }

// Om = Om1 - Om2 + Om3 - Om4, the rotor speed residual of the gyroscopic term.
inline double rotor_speed_residual(const RotorSpeeds& omega) { return omega[0] - omega[1] + omega[2] - omega[3]; }

class Quadrotor {
 public:
  explicit Quadrotor(const QuadrotorParams& params = {}, Friction friction = Friction::kSquared);

  const QuadrotorParams& params() const { return params_; }
  const ModelCoefficients& coefficients() const { return c_; }
  Friction friction() const { return friction_; }

  template <class K = RuntimeModelChoice>
  double friction_term(double v) const {
    return quadsim::friction_term(K::friction(friction_), v);
  }

  // dx/dt of docs/model.md §3.1 for applied inputs u, rotor residual omega_residual (rad/s) and
  // disturbance accelerations d (order phi, theta, psi, x, y, z).
  void derivatives(const PlantState& x, const Inputs& u, double omega_residual,
                   const std::array<double, 6>& d, PlantState& dxdt) const;
  // The same with the angles' sines and cosines given (trig of x's phi, theta, psi), for
  // the configuration choice K (RuntimeModelChoice: the friction form configured), into
  // the first 12 entries of dxdt (a PlantState, or the closed loop's span), from the
  // first 12 entries of x (a PlantState, or the closed loop's state where it is kept).
  template <class K = RuntimeModelChoice, class In = PlantState, class Out = PlantState>
  void derivatives(const In& x, const AttitudeTrig& trig, const Inputs& u, double omega_residual,
                   const std::array<double, 6>& d, Out& dxdt) const;

 private:
  QuadrotorParams params_;
  ModelCoefficients c_;
  Friction friction_;
};

// Defined here, as the right-hand side's part (docs/performance.md §9).
inline Inputs RotorAllocation::inputs_from_squared_speeds(const std::array<double, 4>& s) const {
  Inputs u{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) u[i] += a_[i][j] * s[j];
  return u;
}

inline std::array<double, 4> RotorAllocation::squared_speeds(const Inputs& u) const {
  // The rows of A^-1 written out (each row has one zero), summed in the order of the
  // matrix product.
  return {p4_ * u[0] - p2_ * u[1] + d4_ * u[3], p4_ * u[0] - p2_ * u[2] - d4_ * u[3],
          p4_ * u[0] + p2_ * u[1] + d4_ * u[3], p4_ * u[0] + p2_ * u[2] - d4_ * u[3]};
}

inline RotorSpeeds RotorAllocation::rotor_speeds(const Inputs& u) const {
  const auto s = squared_speeds(u);
  return {std::sqrt(std::max(s[0], 0.0)), std::sqrt(std::max(s[1], 0.0)), std::sqrt(std::max(s[2], 0.0)),
          std::sqrt(std::max(s[3], 0.0))};
}

template <class K, class In, class Out>
inline void Quadrotor::derivatives(const In& s, const AttitudeTrig& trig, const Inputs& u, double om,
                                   const std::array<double, 6>& d, Out& dx) const {
  using namespace plant_index;
  const double p = s[kPhiDot], q = s[kThetaDot], r = s[kPsiDot];
  const double cphi = trig.cphi, sphi = trig.sphi, cth = trig.cth, sth = trig.sth, cpsi = trig.cpsi, spsi = trig.spsi;
  const double thrust_acc = u[0] / params_.m;  // U1/m (m/s^2)

  dx[kPhi] = p;
  dx[kPhiDot] = c_.a1 * q * r + c_.a2 * friction_term<K>(p) + c_.a3 * om * q + c_.b1 * u[1] + d[0];
  dx[kTheta] = q;
  dx[kThetaDot] = c_.a4 * p * r + c_.a5 * friction_term<K>(q) + c_.a6 * om * p + c_.b2 * u[2] + d[1];
  dx[kPsi] = r;
  dx[kPsiDot] = c_.a7 * p * q + c_.a8 * friction_term<K>(r) + c_.b3 * u[3] + d[2];
  dx[kX] = s[kXDot];
  dx[kXDot] = c_.a9 * s[kXDot] + (cphi * sth * cpsi + sphi * spsi) * thrust_acc + d[3];
  dx[kY] = s[kYDot];
  dx[kYDot] = c_.a10 * s[kYDot] + (cphi * sth * spsi - sphi * cpsi) * thrust_acc + d[4];
  dx[kZ] = s[kZDot];
  dx[kZDot] = c_.a11 * s[kZDot] + cphi * cth * thrust_acc - params_.g + d[5];
}

}  // namespace quadsim
