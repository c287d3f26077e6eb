#include "quadsim/models/references/spline_reference.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace quadsim {

SplineReference::SplineReference(InterpolatingSpline x, InterpolatingSpline y, InterpolatingSpline z,
                                 InterpolatingSpline yaw)
    : x_(std::move(x)), y_(std::move(y)), z_(std::move(z)), yaw_(std::move(yaw)) {}

ReferenceSample SplineReference::sample(double t) const {
  ReferenceSample r;
  const auto axis = [t](const InterpolatingSpline& s, AxisReference& a) {
    double d[3];
    s.evaluate(t, d);
    a = {d[0], d[1], d[2]};
  };
  axis(x_, r.x);
  axis(y_, r.y);
  axis(z_, r.z);
  axis(yaw_, r.psi);
  set_yaw_trig(r);
  return r;
}

std::shared_ptr<const Reference> make_spline_reference(const Parameters& p, std::string_view times, int k,
                                                       InterpolatingSpline::Ends ends, std::string_view file) {
  const std::vector<double>& t = p.times(times, 2, file);
  std::vector<double> yaw = p.numbers("yaw");
  if (yaw.empty()) yaw.assign(t.size(), 0.0);
  for (const char* name : {"x", "y", "z", "yaw"}) {
    const std::size_t n = name == std::string_view("yaw") ? yaw.size() : p.numbers(name).size();
    if (n != t.size())
      throw std::invalid_argument(p.key(name) + ": " + std::to_string(n) + " values for " + std::to_string(t.size()) +
                                  " times (" + p.key(times) + ")" + (name == std::string_view("yaw") ? "; or none for 0" : ""));
  }
  const auto spline = [&](const std::vector<double>& v) { return InterpolatingSpline(t, v, k, ends); };
  return std::make_shared<SplineReference>(spline(p.numbers("x")), spline(p.numbers("y")), spline(p.numbers("z")),
                                           spline(yaw));
}

}  // namespace quadsim
