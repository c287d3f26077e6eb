#pragma once
// A reference given per axis by an interpolating spline (models/spline.hpp): x, y, z and
// yaw, each with its value, rate and acceleration from the spline's derivatives. The
// waypoint and table references are this with their own splines (docs/model.md §5.1).

#include <memory>
#include <string_view>

#include "quadsim/models/component.hpp"
#include "quadsim/models/reference.hpp"
#include "quadsim/models/spline.hpp"

namespace quadsim {

class SplineReference final : public Reference {
 public:
  SplineReference(InterpolatingSpline x, InterpolatingSpline y, InterpolatingSpline z, InterpolatingSpline yaw);
  ReferenceSample sample(double t) const override;

 private:
  InterpolatingSpline x_, y_, z_, yaw_;
};

// The spline reference of a component's parameters: the times (parameter `times`, at
// least two), and x, y, z and yaw (none: 0 throughout) with one value per time, through
// splines of degree 2k - 1 with the given ends. Throws std::invalid_argument naming the
// key for too few times, times that do not increase, arrays of another length, and a
// table file (parameter `file`, if given) that was not read.
std::shared_ptr<const Reference> make_spline_reference(const Parameters& p, std::string_view times, int k,
                                                       InterpolatingSpline::Ends ends, std::string_view file = {});

}  // namespace quadsim
