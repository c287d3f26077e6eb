#include "quadsim/models/references/helix.hpp"

namespace quadsim {

ReferenceInfo helix_reference_info() {
  ReferenceInfo info;
  info.name = "helix";
  info.doc = "the paper's helix: x = radius sin(w t), y = radius cos(w t), z = climb_rate t (docs/model.md §5)";
  info.parameters = {
      {"radius", "x_d = radius sin(w t), y_d = radius cos(w t) (m)", 1.0},
      {"angular_rate", "w (rad/s)", 1.0},
      {"climb_rate", "z_d = climb_rate t (m/s)", 0.1},
      {"yaw", "psi_d at t = 0 (rad)", 0.0},
      {"yaw_rate", "psi_d = yaw + yaw_rate t (rad/s)", 0.0},
  };
  info.make = [](const Parameters& p) {
    auto h = std::make_shared<HelixReference>();
    h->radius = p.number("radius");
    h->angular_rate = p.number("angular_rate");
    h->climb_rate = p.number("climb_rate");
    h->yaw = p.number("yaw");
    h->yaw_rate = p.number("yaw_rate");
    return h;
  };
  return info;
}

}  // namespace quadsim
