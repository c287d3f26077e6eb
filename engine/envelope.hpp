#pragma once
// The flight envelope of docs/model.md §13: a run whose vehicle tilts beyond a limit or
// strays too far from its reference ends early with status ENVELOPE, located by root
// finding (the same in every integrator and in event mode).

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/stop_functions.hpp"

namespace quadsim {

class Envelope final : public StopFunctions {
 public:
  explicit Envelope(const Scenario& scenario);

  // Some limit is set (a limit of 0 is none).
  bool active() const { return !limits_.empty(); }

  std::size_t count() const override { return limits_.size(); }
  // Tilt: cos(phi) cos(theta) - cos(tilt_max) (the tilt of the body z axis from the
  // vertical is acos(cos(phi) cos(theta))). Position: e_max^2 - |p_d(t) - p|^2.
  void values(double t, std::span<const double> x, std::span<double> g) const override;
  RunStatus stopped(std::size_t k, double t, std::span<const double> x) const override;

  // The status of a state already outside (or on the boundary of) the envelope.
  std::optional<RunStatus> violation(double t, std::span<const double> x) const;

 private:
  enum class Limit { kTilt, kPositionError };
  std::vector<Limit> limits_;
  double cos_tilt_max_ = -1.0;
  double tilt_max_deg_ = 0.0;
  double position_error_max_ = 0.0;  // m
  std::shared_ptr<const Reference> reference_;
};

// Tilt of the body z axis from the vertical (deg) and the 3-D position error (m) of a
// plant state against the reference at t.
double tilt_deg(std::span<const double> x);
double position_error(const Reference& reference, double t, std::span<const double> x);

}  // namespace quadsim
