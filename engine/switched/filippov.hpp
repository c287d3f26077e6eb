#pragma once
// Filippov sliding (docs/event_mode.md §3-§5): the equivalent switch values that keep
// sliding surfaces at S_dot = 0, and the rules that decide at an event whether a
// channel crosses, enters sliding, stays or leaves.

#include <array>
#include <optional>
#include <span>
#include <vector>

#include "quadsim/engine/switched/switched_system.hpp"

namespace quadsim {

// What one solve leaves for the next along a trajectory (docs/event_mode.md §3): the
// sliding channels' equivalent values, the Jacobian dS_dot/dsw over them and the
// tolerance scale, for one set of sliding channels.
struct EquivalentValueWarmStart {
  std::vector<int> channels;    // the sliding channels the values belong to
  std::vector<double> values;   // their equivalent values, in that order
  std::vector<double> inverse;  // of the Jacobian dS_dot/dsw, row-major n x n
  double scale = 0.0;           // of the convergence test
  double t = 0.0;               // s, where `values` were solved
  // For the predictor: the last solutions at the two latest earlier times,
  // earlier_t[0] > earlier_t[1] (earlier_count of them valid).
  std::array<std::vector<double>, 2> earlier_values;
  std::array<double, 2> earlier_t{};  // s
  int earlier_count = 0;
};

// Solves S_dot_j = 0 for the sliding channels' switch values (the others fixed in
// sw), docs/event_mode.md §3. Returns false if it did not converge (sw then holds the
// last iterate). `evals` counts RHS evaluations. When some channel slides and dxdt is
// given, it receives f(t, x, sw) at the returned sw (the solve's last evaluation).
// Without `warm` the result is a function of (t, x) alone. With `warm` (from a solve for
// the same sliding channels) the solve starts from that solution with that (inverse)
// Jacobian, updated by Broyden's formula, which along a trajectory takes two or three
// evaluations instead of six or seven; the result then depends on where it started
// within the tolerance. Where that iteration does not converge it falls back to the
// full solve. `warm` receives what this solve found.
bool solve_equivalent_values(const SwitchedSystem& system, double t, std::span<const double> x,
                             const std::vector<bool>& sliding, std::vector<double>& sw, double tol, long& evals,
                             std::span<double> dxdt = {}, EquivalentValueWarmStart* warm = nullptr);

// The enter / stay / leave rules of docs/event_mode.md §4-§5, applied to a mode at one
// instant. Counts the RHS evaluations it spends in `evals`.
class FilippovRules {
 public:
  FilippovRules(const SwitchedSystem& system, const SwitchingOptions& options) : sys_(system), opt_(options) {}

  // S_dot_j for sw_j = value, the other sliding channels re-solved.
  double rate_with(double t, std::span<const double> x, const SwitchMode& mode, std::size_t j, double value);

  // Channel j is on its surface: slide, or cross to the side the field points to.
  // Appends the event, if any.
  void decide(double t, std::span<const double> x, SwitchMode& mode, std::size_t j, std::vector<SwitchEvent>& events,
              double S_now);

  // Channel j leaves sliding, to the side its equivalent value points to (up, down:
  // S_dot at sw_j = +1 and -1).
  void leave(double t, SwitchMode& mode, std::size_t j, double up, double down, std::vector<SwitchEvent>& events);
  // The same, computing up and down at (t, x); a channel on its second-order set leaves it
  // (leave_second_order).
  void leave(double t, std::span<const double> x, SwitchMode& mode, std::size_t j, std::vector<SwitchEvent>& events);

  // A sliding channel stays while its equivalent value lies within +-(1 + exit
  // tolerance), judged from S_dot at sigma_j = +-1 (the test that let it enter).
  bool keeps_sliding(double t, std::span<const double> x, const SwitchMode& mode, std::size_t j, double& up,
                     double& down);

  // After an event: every sliding channel pushed past +-(1 + tol) by it leaves.
  void check_sliding(double t, std::span<const double> x, SwitchMode& mode, std::vector<SwitchEvent>& events);

  // Channel j, a surface without first-order sliding that has just reached S_j = 0, enters
  // its second-order set S = S_dot = 0 (docs/event_mode.md §10) where the projection of x onto
  // it is within the integrator's tolerance and the switch value that holds it lies within
  // (-1, 1): x is projected, the mode changed and the event appended, and true returned.
  bool enter_second_order(double t, std::vector<double>& x, SwitchMode& mode, std::size_t j,
                          std::vector<SwitchEvent>& events);
  // Channel j leaves its second-order set, to the side its switch value, held at the bound,
  // pushes S; from (t, x), or from its value and authority solved there.
  void leave_second_order(double t, std::span<const double> x, SwitchMode& mode, std::size_t j,
                          std::vector<SwitchEvent>& events);
  void leave_second_order(double t, SwitchMode& mode, std::size_t j, double value, double authority,
                          std::vector<SwitchEvent>& events);
  // The switch values that hold the channels of `mode` on their sets, per channel, from one
  // full solve at (t, x), with each channel's authority dS_dot_j/du_j (solve_mode_values).
  // Returns whether the solve converged.
  bool second_order_values(double t, std::span<const double> x, const SwitchMode& mode, std::vector<double>& values,
                           std::vector<double>& authority);

  // Channel j (switching) restarts at S_now: its root function starts at
  // restart_offset above zero.
  void arm(SwitchMode& mode, std::size_t j, double S_now) const;

  // The mode at t0: sigma_j = sign(S_j); channels exactly on their surface are decided
  // as at an event (twice, so that each decision sees the others' final modes), then those
  // without first-order sliding tried for their second-order sets (which may project x0).
  SwitchMode initial_mode(double t0, std::vector<double>& x0, std::vector<SwitchEvent>& events);

  long evals = 0;  // RHS evaluations spent by the rules

 private:
  const SwitchedSystem& sys_;
  SwitchingOptions opt_;
};

}  // namespace quadsim
