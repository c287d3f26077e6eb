#pragma once
// The 12-state quadrotor plant of docs/model.md §3 and the rotor allocation.
// State order (docs/model.md §1): phi, phi_dot, theta, theta_dot, psi, psi_dot, x, x_dot, y, y_dot, z, z_dot.

#include <array>
#include <cmath>

#include "models/quadrotor_params.hpp"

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
double rotor_speed_residual(const RotorSpeeds& omega);

class Quadrotor {
 public:
  explicit Quadrotor(const QuadrotorParams& params = {}, Friction friction = Friction::kSquared);

  const QuadrotorParams& params() const { return params_; }
  const ModelCoefficients& coefficients() const { return c_; }
  Friction friction() const { return friction_; }

  double friction_term(double v) const { return quadsim::friction_term(friction_, v); }

  // dx/dt of docs/model.md §3.1 for applied inputs u, rotor residual omega_residual (rad/s) and
  // disturbance accelerations d (order phi, theta, psi, x, y, z).
  void derivatives(const PlantState& x, const Inputs& u, double omega_residual,
                   const std::array<double, 6>& d, PlantState& dxdt) const;
  // The same with the angles' sines and cosines given (trig of x's phi, theta, psi).
  void derivatives(const PlantState& x, const AttitudeTrig& trig, const Inputs& u, double omega_residual,
                   const std::array<double, 6>& d, PlantState& dxdt) const;

 private:
  QuadrotorParams params_;
  ModelCoefficients c_;
  Friction friction_;
};

}  // namespace quadsim
