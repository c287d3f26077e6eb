#pragma once
// The OdeSystem an integrator sees for one discrete mode of a SwitchedSystem
// (docs/event_mode.md §2).

#include <span>
#include <vector>

#include "quadsim/engine/switched/filippov.hpp"
#include "quadsim/engine/switched/switched_system.hpp"
#include "quadsim/integrators/ode_system.hpp"

namespace quadsim {

// Sliding channels' equivalent values are solved inside rhs() and roots(). Root k is
// sigma_k S_k + offset_k for switching channels and (1 + exit_tolerance) - |sigma_eq_k|
// for sliding ones; every root is watched for its fall through zero only.
//
// The last point solved is remembered, so that f and g at the same point cost one solve,
// and every solve starts from the previous one (docs/event_mode.md §3): two or three
// evaluations instead of six or seven. The values then depend on that start at round-off
// level (~1e-13), which a difference quotient of f would amplify into a wrong Jacobian.
// With difference_jacobian (for methods that use a Jacobian) the system therefore offers
// its own Jacobian, forward differences of f with every equivalent value solved from
// scratch (a function of (t, x) alone). This state makes a ModedSystem usable by one
// integrator (one thread) at a time.
class ModedSystem final : public OdeSystem {
 public:
  ModedSystem(const SwitchedSystem& system, SwitchMode mode, const SwitchingOptions& options,
              bool difference_jacobian = false);

  std::size_t dimension() const override { return system_.dimension(); }
  void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override;
  std::size_t root_count() const override { return system_.surface_count(); }
  void roots(double t, std::span<const double> x, std::span<double> g) const override;
  std::vector<int> root_directions() const override;
  bool has_jacobian() const override { return difference_jacobian_ && any_sliding_; }
  void jacobian(double t, std::span<const double> x, std::span<double> jac) const override;

  // The switch values in effect at (t, x): sigma_j, or the equivalent value. For the
  // recorded samples: it leaves the state that rhs() and roots() share untouched, so that
  // sampling outputs during an integration does not change it.
  // With `held`, for channels on their second-order sets (docs/event_mode.md §10), the
  // value u_j that stands for v_j there (others: unchanged).
  std::vector<double> switch_values(double t, std::span<const double> x, std::vector<double>* held = nullptr) const;
  const SwitchMode& mode() const { return mode_; }
  // Another mode, for the integration that restarts at an event: the system then behaves
  // as one newly made in it (nothing of the previous solves is kept), but that
  // equivalent_rhs_evals() goes on counting.
  void set_mode(SwitchMode mode);
  // Number of extra RHS evaluations spent on equivalent values.
  long equivalent_rhs_evals() const { return extra_evals_; }

 private:
  // The switch values at (t, x) (valid until the next solve), and f(t, x, sw) into dxdt
  // when not empty.
  const std::vector<double>& solve(double t, std::span<const double> x, std::span<double> dxdt) const;

  const SwitchedSystem& system_;
  SwitchMode mode_;
  SwitchingOptions options_;
  bool any_sliding_;
  bool difference_jacobian_;
  mutable long extra_evals_ = 0;
  // The last point solved (bitwise) with its switch values and f.
  mutable bool memo_valid_ = false;
  mutable double memo_t_ = 0.0;
  mutable std::vector<double> memo_x_, memo_sw_, memo_dxdt_, memo_held_;
  mutable EquivalentValueWarmStart warm_;  // the last solve's values and Jacobian
  mutable EquivalentValueWarmStart warm_samples_;  // switch_values(): a copy of warm_, then its own
  mutable std::vector<double> fixed_sw_;   // sigma as doubles, without sliding channels
};

}  // namespace quadsim
