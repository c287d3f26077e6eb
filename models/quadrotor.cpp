#include "quadsim/models/quadrotor.hpp"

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


Quadrotor::Quadrotor(const QuadrotorParams& params, Friction friction)
    : params_(params), c_(model_coefficients(params)), friction_(friction) {}

void Quadrotor::derivatives(const PlantState& s, const Inputs& u, double om,
                            const std::array<double, 6>& d, PlantState& dx) const {
  using namespace plant_index;
  derivatives(s, attitude_trig(s[kPhi], s[kTheta], s[kPsi]), u, om, d, dx);
}

}  // namespace quadsim
