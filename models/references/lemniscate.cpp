// lemniscate: a figure eight (Gerono's lemniscate) at constant height,
//   x_d = x0 + a sin(w t),  y_d = y0 + (a/2) sin(2 w t),  z_d = z0,  psi_d = yaw + yaw_rate t,
// derivatives analytic. It starts at its centre and crosses it every pi / w seconds.

#include <cmath>

#include "quadsim/models/references/registry.hpp"

namespace quadsim {
namespace {

struct LemniscateReference final : Reference {
  double a = 1.0, w = 0.5;                 // m, rad/s
  double x0 = 0.0, y0 = 0.0, z0 = 1.0;     // m
  double yaw = 0.0, yaw_rate = 0.0;        // rad, rad/s
  ReferenceSample sample(double t) const override {
    const double s1 = std::sin(w * t), c1 = std::cos(w * t);
    const double s2 = std::sin(2.0 * w * t), c2 = std::cos(2.0 * w * t);
    ReferenceSample r;
    r.x = {x0 + a * s1, a * w * c1, -a * w * w * s1};
    // (a/2) sin(2 w t): rate a w cos(2 w t), acceleration -2 a w^2 sin(2 w t)
    r.y = {y0 + 0.5 * a * s2, a * w * c2, -2.0 * a * w * w * s2};
    r.z = {z0, 0.0, 0.0};
    r.psi = linear_yaw(yaw, yaw_rate, t);
    set_yaw_trig(r);
    return r;
  }
};

}  // namespace

ReferenceInfo lemniscate_reference_info() {
  ReferenceInfo info;
  info.name = "lemniscate";
  info.doc = "a figure eight: x = x0 + size sin(w t), y = y0 + (size/2) sin(2 w t), z = z0";
  info.parameters = {
      {"size", "half-width of the eight along x (m); its half-height along y is size / 2", 1.0, ValueCheck::kPositive},
      {"angular_rate", "w: one eight takes 2 pi / w seconds (rad/s)", 0.5, ValueCheck::kPositive},
      {"center", "the centre x0, y0, z0 (m)", std::vector<double>{0.0, 0.0, 1.0}, ValueCheck::kFinite, 3},
      {"yaw", "psi_d at t = 0 (rad)", 0.0},
      {"yaw_rate", "psi_d = yaw + yaw_rate t (rad/s)", 0.0},
  };
  info.make = [](const Parameters& p) {
    auto l = std::make_shared<LemniscateReference>();
    l->a = p.number("size");
    l->w = p.number("angular_rate");
    const std::vector<double>& c = p.numbers("center");
    l->x0 = c[0];
    l->y0 = c[1];
    l->z0 = c[2];
    l->yaw = p.number("yaw");
    l->yaw_rate = p.number("yaw_rate");
    return l;
  };
  return info;
}

}  // namespace quadsim
