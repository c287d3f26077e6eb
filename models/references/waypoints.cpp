// waypoints: a mission through positions and yaws at given times, as minimum-snap
// polynomial segments (Mellinger and Kumar, "Minimum snap trajectory generation and
// control for quadrotors", ICRA 2011): per axis the interpolating spline of degree 7 that
// minimises the integral of the squared snap, from rest to rest (velocity, acceleration
// and jerk zero at the first and last waypoint; models/spline.hpp). Its derivatives are
// continuous up to the sixth at every waypoint, far beyond the second the controller
// takes. Before the first time and after the last it holds that waypoint.

#include <string>

#include "quadsim/models/references/registry.hpp"
#include "quadsim/models/references/spline_reference.hpp"
#include "quadsim/models/spline.hpp"

namespace quadsim {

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
    constexpr int kSnap = 4;  // minimise the 4th derivative: degree 7
    return make_spline_reference(p, "times", kSnap, InterpolatingSpline::Ends::kClamped);
  };
  return info;
}

}  // namespace quadsim
