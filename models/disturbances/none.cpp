// none: d = 0.

#include "quadsim/models/disturbances/registry.hpp"

namespace quadsim {
namespace {

struct NoDisturbance final : Disturbance {
  double value(double) const override { return 0.0; }
};

}  // namespace

DisturbanceInfo none_disturbance_info() {
  DisturbanceInfo info;
  info.name = "none";
  info.doc = "no disturbance: d = 0";
  info.make = [](const Parameters&) { return std::make_shared<NoDisturbance>(); };
  return info;
}

}  // namespace quadsim
