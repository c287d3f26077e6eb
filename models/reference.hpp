#pragma once
// The desired trajectory the controller tracks (docs/model.md §5): x, y, z and yaw,
// each with its first and second time derivative (the controller takes no more), from a
// reference chosen by name in the reference registry (docs/extending.md §2).

#include <cmath>
#include <memory>

#include "quadsim/models/component.hpp"

namespace quadsim {

// Desired position, rate and acceleration of one axis.
struct AxisReference {
  double p = 0.0, v = 0.0, a = 0.0;
};

// One sample of the outer reference: x, y, z (m) and yaw psi (rad), with sin and cos of
// psi_d (the attitude inversion needs them, docs/model.md §4.1).
struct ReferenceSample {
  AxisReference x, y, z, psi;
  double sin_psi = 0.0, cos_psi = 1.0;
};

// A reference trajectory: a pure function of t, shared by the threads of a run.
class Reference {
 public:
  virtual ~Reference() = default;
  virtual ReferenceSample sample(double t) const = 0;
};

using ReferenceInfo = ComponentInfo<Reference>;
// Every reference (docs/model.md §5.1): helix (the default), hover, lemniscate, waypoints,
// table, and those added by add().
ComponentRegistry<Reference>& reference_registry();

// A yaw that varies linearly, psi_d = yaw + yaw_rate t: the yaw of the analytic references.
inline AxisReference linear_yaw(double yaw, double yaw_rate, double t) { return {yaw + yaw_rate * t, yaw_rate, 0.0}; }
// The sample's sin and cos of psi_d from its psi.
inline void set_yaw_trig(ReferenceSample& r) {
  r.sin_psi = std::sin(r.psi.p);
  r.cos_psi = std::cos(r.psi.p);
}

}  // namespace quadsim
