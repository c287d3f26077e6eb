#pragma once
// The helix of the paper scenario (docs/model.md §5), derivatives analytic:
//   x_d = radius sin(w t),  y_d = radius cos(w t),  z_d = climb_rate t,  psi_d = yaw + yaw_rate t.

#include <cmath>

#include "quadsim/models/reference.hpp"

namespace quadsim {

struct HelixReference final : Reference {
  double radius = 1.0;        // m
  double angular_rate = 1.0;  // w (rad/s)
  double climb_rate = 0.1;    // m/s
  double yaw = 0.0;           // rad
  double yaw_rate = 0.0;      // rad/s

  ReferenceSample sample(double t) const override {
    const double psi = yaw + yaw_rate * t;
    ReferenceSample r = sample(t, std::sin(angular_rate * t), std::cos(angular_rate * t), std::sin(psi), std::cos(psi));
    r.psi = linear_yaw(yaw, yaw_rate, t);
    return r;
  }
  // The same from sin(w t), cos(w t) and the yaw's sin and cos the caller has already, for
  // a constant yaw (the closed loop shares sin(w t) with the paper's disturbance and keeps
  // the yaw's sine and cosine).
  ReferenceSample sample(double t, double sin_wt, double cos_wt, double sin_yaw, double cos_yaw) const {
    const double w = angular_rate, r = radius, s = sin_wt, c = cos_wt;
    ReferenceSample ref;
    ref.x = {r * s, r * w * c, -r * w * w * s};
    ref.y = {r * c, -r * w * s, -r * w * w * c};
    ref.z = {climb_rate * t, climb_rate, 0.0};
    ref.psi = {yaw, 0.0, 0.0};
    ref.sin_psi = sin_yaw;
    ref.cos_psi = cos_yaw;
    return ref;
  }
};


}  // namespace quadsim
