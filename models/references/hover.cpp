// hover: a set point, x_d = position (constant), psi_d = yaw + yaw_rate t.

#include "quadsim/models/references/registry.hpp"

namespace quadsim {
namespace {

struct HoverReference final : Reference {
  double x = 0.0, y = 0.0, z = 0.0;  // m
  double yaw = 0.0, yaw_rate = 0.0;  // rad, rad/s
  ReferenceSample sample(double t) const override {
    ReferenceSample r;
    r.x = {x, 0.0, 0.0};
    r.y = {y, 0.0, 0.0};
    r.z = {z, 0.0, 0.0};
    r.psi = linear_yaw(yaw, yaw_rate, t);
    set_yaw_trig(r);
    return r;
  }
};

}  // namespace

ReferenceInfo hover_reference_info() {
  ReferenceInfo info;
  info.name = "hover";
  info.doc = "a set point: hold position [x, y, z], psi_d = yaw + yaw_rate t";
  info.parameters = {
      {"position", "the set point x, y, z (m)", std::vector<double>{0.0, 0.0, 1.0}, ValueCheck::kFinite, 3},
      {"yaw", "psi_d at t = 0 (rad)", 0.0},
      {"yaw_rate", "psi_d = yaw + yaw_rate t (rad/s)", 0.0},
  };
  info.make = [](const Parameters& p) {
    auto h = std::make_shared<HoverReference>();
    const std::vector<double>& pos = p.numbers("position");
    h->x = pos[0];
    h->y = pos[1];
    h->z = pos[2];
    h->yaw = p.number("yaw");
    h->yaw_rate = p.number("yaw_rate");
    return h;
  };
  return info;
}

}  // namespace quadsim
