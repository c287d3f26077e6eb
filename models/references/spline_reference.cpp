#include "models/references/spline_reference.hpp"

#include <cstdio>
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

namespace {

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

}  // namespace

std::shared_ptr<const Reference> make_spline_reference(const Parameters& p, std::string_view times, int k,
                                                       InterpolatingSpline::Ends ends) {
  const std::vector<double>& t = p.numbers(times);
  for (std::size_t i = 1; i < t.size(); ++i)
    if (!(t[i] > t[i - 1]))
      throw std::invalid_argument(p.key(times) + "[" + std::to_string(i) + "] = " + number(t[i]) +
                                  ": expected strictly increasing times (" + p.key(times) + "[" +
                                  std::to_string(i - 1) + "] = " + number(t[i - 1]) + ")");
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
