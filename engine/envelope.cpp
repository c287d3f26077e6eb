#include "quadsim/engine/envelope.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "quadsim/models/quadrotor.hpp"

namespace quadsim {

namespace {

double squared_position_error(const Reference& reference, double t, std::span<const double> x) {
  using namespace plant_index;
  const ReferenceSample r = reference.sample(t);
  const double ex = r.x.p - x[kX], ey = r.y.p - x[kY], ez = r.z.p - x[kZ];
  return ex * ex + ey * ey + ez * ez;
}

}  // namespace

double tilt_deg(std::span<const double> x) {
  using namespace plant_index;
  const double c = std::clamp(std::cos(x[kPhi]) * std::cos(x[kTheta]), -1.0, 1.0);
  return std::acos(c) * 180.0 / std::numbers::pi;
}

double position_error(const Reference& reference, double t, std::span<const double> x) {
  return std::sqrt(squared_position_error(reference, t, x));
}

Envelope::Envelope(const Scenario& scenario)
    : tilt_max_deg_(scenario.envelope.tilt_max_deg),
      position_error_max_(scenario.envelope.position_error_max),
      reference_(make_reference(scenario)) {
  if (tilt_max_deg_ > 0.0) {
    limits_.push_back(Limit::kTilt);
    cos_tilt_max_ = std::cos(tilt_max_deg_ * std::numbers::pi / 180.0);
  }
  if (position_error_max_ > 0.0) limits_.push_back(Limit::kPositionError);
}

void Envelope::values(double t, std::span<const double> x, std::span<double> g) const {
  using namespace plant_index;
  for (std::size_t k = 0; k < limits_.size(); ++k) {
    if (limits_[k] == Limit::kTilt)
      g[k] = std::cos(x[kPhi]) * std::cos(x[kTheta]) - cos_tilt_max_;
    else
      g[k] = position_error_max_ * position_error_max_ - squared_position_error(*reference_, t, x);
  }
}

RunStatus Envelope::stopped(std::size_t k, double t, std::span<const double> x) const {
  if (limits_.at(k) == Limit::kTilt)
    return {RunStatus::Code::kEnvelope, t,
            fmt::format("ENVELOPE: tilt {:.4g} deg reached envelope.tilt_max_deg = {:g} at t = {:.9g} s", tilt_deg(x),
                        tilt_max_deg_, t)};
  return {RunStatus::Code::kEnvelope, t,
          fmt::format("ENVELOPE: position error {:.4g} m reached envelope.position_error_max = {:g} at t = {:.9g} s",
                      position_error(*reference_, t, x), position_error_max_, t)};
}

std::optional<RunStatus> Envelope::violation(double t, std::span<const double> x) const {
  std::vector<double> g(limits_.size());
  values(t, x, g);
  for (std::size_t k = 0; k < g.size(); ++k)
    if (!(g[k] > 0.0)) return stopped(k, t, x);
  return std::nullopt;
}

}  // namespace quadsim
