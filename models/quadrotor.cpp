#include "models/quadrotor.hpp"

#include <algorithm>
#include <cmath>

namespace quadsim {

ModelCoefficients model_coefficients(const QuadrotorParams& p) {
  ModelCoefficients c{};
  c.a1 = (p.Jy - p.Jz) / p.Jx;
  c.a2 = -p.Kax / p.Jx;
  c.a3 = -p.Jr / p.Jx;
  c.a4 = (p.Jz - p.Jx) / p.Jy;
  c.a5 = -p.Kay / p.Jy;
  c.a6 = +p.Jr / p.Jy;  // docs/model.md §2: opposite sign to a3 (the paper's -Jr/Jy is a typo)
  c.a7 = (p.Jx - p.Jy) / p.Jz;
  c.a8 = -p.Kaz / p.Jz;
  c.a9 = -p.Kdx / p.m;
  c.a10 = -p.Kdy / p.m;
  c.a11 = -p.Kdz / p.m;
  c.b1 = p.l / p.Jx;
  c.b2 = p.l / p.Jy;
  c.b3 = 1.0 / p.Jz;
  return c;
}

RotorAllocation::RotorAllocation(const QuadrotorParams& p) {
  const double kp = p.Kp, kd = p.Kd;
  a_ = {{{kp, kp, kp, kp}, {-kp, 0.0, kp, 0.0}, {0.0, -kp, 0.0, kp}, {kd, -kd, kd, -kd}}};
  // Closed-form inverse of A: with s = Om^2,
  //   s1 = U1/(4Kp) - U2/(2Kp) + U4/(4Kd),  s2 = U1/(4Kp) - U3/(2Kp) - U4/(4Kd),
  //   s3 = U1/(4Kp) + U2/(2Kp) + U4/(4Kd),  s4 = U1/(4Kp) + U3/(2Kp) - U4/(4Kd).
  p4_ = 1.0 / (4.0 * kp);
  p2_ = 1.0 / (2.0 * kp);
  d4_ = 1.0 / (4.0 * kd);
  a_inv_ = {{{p4_, -p2_, 0.0, d4_}, {p4_, 0.0, -p2_, -d4_}, {p4_, p2_, 0.0, d4_}, {p4_, 0.0, p2_, -d4_}}};
}

Inputs RotorAllocation::inputs_from_squared_speeds(const std::array<double, 4>& s) const {
  Inputs u{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) u[i] += a_[i][j] * s[j];
  return u;
}

std::array<double, 4> RotorAllocation::squared_speeds(const Inputs& u) const {
  // The rows of A^-1 written out (each row has one zero), summed in the order of the
  // matrix product.
  return {p4_ * u[0] - p2_ * u[1] + d4_ * u[3], p4_ * u[0] - p2_ * u[2] - d4_ * u[3],
          p4_ * u[0] + p2_ * u[1] + d4_ * u[3], p4_ * u[0] + p2_ * u[2] - d4_ * u[3]};
}

RotorSpeeds RotorAllocation::rotor_speeds(const Inputs& u) const {
  const auto s = squared_speeds(u);
  return {std::sqrt(std::max(s[0], 0.0)), std::sqrt(std::max(s[1], 0.0)), std::sqrt(std::max(s[2], 0.0)),
          std::sqrt(std::max(s[3], 0.0))};
}

double rotor_speed_residual(const RotorSpeeds& omega) { return omega[0] - omega[1] + omega[2] - omega[3]; }

Quadrotor::Quadrotor(const QuadrotorParams& params, Friction friction)
    : params_(params), c_(model_coefficients(params)), friction_(friction) {}

void Quadrotor::derivatives(const PlantState& s, const Inputs& u, double om,
                            const std::array<double, 6>& d, PlantState& dx) const {
  using namespace plant_index;
  derivatives(s, attitude_trig(s[kPhi], s[kTheta], s[kPsi]), u, om, d, dx);
}

void Quadrotor::derivatives(const PlantState& s, const AttitudeTrig& trig, const Inputs& u, double om,
                            const std::array<double, 6>& d, PlantState& dx) const {
  using namespace plant_index;
  const double p = s[kPhiDot], q = s[kThetaDot], r = s[kPsiDot];
  const double cphi = trig.cphi, sphi = trig.sphi, cth = trig.cth, sth = trig.sth, cpsi = trig.cpsi, spsi = trig.spsi;
  const double thrust_acc = u[0] / params_.m;  // U1/m (m/s^2)

  dx[kPhi] = p;
  dx[kPhiDot] = c_.a1 * q * r + c_.a2 * friction_term(p) + c_.a3 * om * q + c_.b1 * u[1] + d[0];
  dx[kTheta] = q;
  dx[kThetaDot] = c_.a4 * p * r + c_.a5 * friction_term(q) + c_.a6 * om * p + c_.b2 * u[2] + d[1];
  dx[kPsi] = r;
  dx[kPsiDot] = c_.a7 * p * q + c_.a8 * friction_term(r) + c_.b3 * u[3] + d[2];
  dx[kX] = s[kXDot];
  dx[kXDot] = c_.a9 * s[kXDot] + (cphi * sth * cpsi + sphi * spsi) * thrust_acc + d[3];
  dx[kY] = s[kYDot];
  dx[kYDot] = c_.a10 * s[kYDot] + (cphi * sth * spsi - sphi * cpsi) * thrust_acc + d[4];
  dx[kZ] = s[kZDot];
  dx[kZDot] = c_.a11 * s[kZDot] + cphi * cth * thrust_acc - params_.g + d[5];
}

}  // namespace quadsim
