// waypoints: a mission through positions and yaws at given times, as minimum-snap
// polynomial segments (Mellinger and Kumar, "Minimum snap trajectory generation and
// control for quadrotors", ICRA 2011): per axis the interpolating spline of degree 7 that
// minimises the integral of the squared snap, from rest to rest (velocity, acceleration
// and jerk zero at the first and last waypoint; models/spline.hpp). Its derivatives are
// continuous up to the sixth at every waypoint, far beyond the second the controller
// takes. Before the first time and after the last it holds that waypoint.

#include <string>

#include "models/references/registry.hpp"
#include "models/spline.hpp"

namespace quadsim {
namespace {

struct WaypointsReference final : Reference {
  WaypointsReference(InterpolatingSpline x_, InterpolatingSpline y_, InterpolatingSpline z_, InterpolatingSpline yaw_)
      : x(std::move(x_)), y(std::move(y_)), z(std::move(z_)), yaw(std::move(yaw_)) {}
  InterpolatingSpline x, y, z, yaw;
  ReferenceSample sample(double t) const override {
    ReferenceSample r;
    double d[3];
    const auto axis = [&](const InterpolatingSpline& s, AxisReference& a) {
      s.evaluate(t, d);
      a = {d[0], d[1], d[2]};
    };
    axis(x, r.x);
    axis(y, r.y);
    axis(z, r.z);
    axis(yaw, r.psi);
    set_yaw_trig(r);
    return r;
  }
};

std::string list(const std::vector<double>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + std::to_string(v[i]);
  return out + "]";
}

}  // namespace

ReferenceInfo waypoints_reference_info() {
  ReferenceInfo info;
  info.name = "waypoints";
  info.doc = "minimum-snap segments through waypoints (positions and yaw at given times), from rest to rest";
  const std::vector<double> times = {0.0, 5.0}, zero = {0.0, 0.0}, climb = {0.0, 1.0};
  info.parameters = {
      {"times", "the waypoints' times, increasing (s); before the first and after the last the first or last "
                "waypoint is held",
       times, ValueCheck::kFinite, 0, 2},
      {"x", "x of each waypoint (m)", zero, ValueCheck::kFinite, 0, 2},
      {"y", "y of each waypoint (m)", zero, ValueCheck::kFinite, 0, 2},
      {"z", "z of each waypoint (m)", climb, ValueCheck::kFinite, 0, 2},
      {"yaw", "psi_d at each waypoint (rad); empty: 0 throughout", std::vector<double>{}},
  };
  info.make = [](const Parameters& p) {
    const std::vector<double>& t = p.numbers("times");
    for (std::size_t i = 1; i < t.size(); ++i)
      if (!(t[i] > t[i - 1]))
        throw std::invalid_argument(p.key("times") + " = " + list(t) + ": expected strictly increasing times");
    std::vector<double> yaw = p.numbers("yaw");
    if (yaw.empty()) yaw.assign(t.size(), 0.0);
    for (const char* name : {"x", "y", "z"})
      if (p.numbers(name).size() != t.size())
        throw std::invalid_argument(p.key(name) + ": " + std::to_string(p.numbers(name).size()) + " values for " +
                                    std::to_string(t.size()) + " waypoint times (" + p.key("times") + ")");
    if (yaw.size() != t.size())
      throw std::invalid_argument(p.key("yaw") + ": " + std::to_string(yaw.size()) + " values for " +
                                  std::to_string(t.size()) + " waypoint times (" + p.key("times") +
                                  "); or none for 0");
    constexpr int kSnap = 4;  // minimise the 4th derivative: degree 7
    const auto spline = [&](const std::vector<double>& v) {
      return InterpolatingSpline(t, v, kSnap, InterpolatingSpline::Ends::kClamped);
    };
    return std::make_shared<WaypointsReference>(spline(p.numbers("x")), spline(p.numbers("y")), spline(p.numbers("z")),
                                        spline(yaw));
  };
  return info;
}

}  // namespace quadsim
