#pragma once
// Second-order sliding in event mode (docs/event_mode.md §10): a surface whose switching
// gain vanishes on S_j = 0 (super-twisting) reaches S_j = S_dot_j = 0 through crossings that
// accumulate in finite time. There the channel is held on that set: S = S_dot = 0 as
// constraints, its switch value the one that keeps S_ddot = 0, in [-1, 1].

#include <cmath>
#include <span>
#include <vector>

#include "quadsim/engine/switched/filippov.hpp"
#include "quadsim/engine/switched/switched_system.hpp"

namespace quadsim {

// The switch values of the sliding channels of `mode` at (t, x), the others fixed in sw
// (sigma_j). A first-order sliding channel's keeps S_dot_j = 0 (docs/event_mode.md §3).
// For one on its second-order set (§6) v_j is replaced by u_j, the value that holds
// S_dot_j = 0 (f taken on those sets, SwitchedSystem::rhs_on_set); v_j follows it,
// v_j_dot = u_j_dot + a (u_j - v_j), and sw_j = -v_j_dot / k_j. The unknowns are solved
// together; without second-order channels this is solve_equivalent_values. dxdt, when not
// empty, receives f there (with that v_j_dot); warm as there. With `authority`, a full
// solve's dS_dot_j/du_j (or dS_dot_j/dsw_j) per sliding channel goes there (0 for the
// others); with `held`, u_j per channel on its set. Returns false where it did not converge.
bool solve_mode_values(const SwitchedSystem& system, double t, std::span<const double> x, const SwitchMode& mode,
                       std::vector<double>& sw, const SwitchingOptions& options, long& evals,
                       std::span<double> dxdt = {}, EquivalentValueWarmStart* warm = nullptr,
                       std::vector<double>* authority = nullptr, std::vector<double>* held = nullptr);

// How near channel j is to its second-order set at a crossing (docs/event_mode.md §10).
// The integrator resolves S_j only to `resolution`, its tolerance carried through S_j's
// gradient, sum_i |dS_j/dx_i| (rtol |x_i| + atol_i), and the event logic to its restart
// offset: `resolution` is their sum. With K = `authority` = k_j |dS_dot_j/dv_j| (the
// switch's authority over S_ddot_j), |S_ddot_j| < 2 K near a set that can be held, so a
// twist that leaves the surface with |S_dot_j| = z reaches |S_j| >= z^2 / (4 K): twists with
// z <= `bound` = (4 K resolution)^(1/2) may lie within what the integrator resolves, and
// their crossings be its noise. The channel has then reached its set, as far as the
// integration can tell.
struct SecondOrderApproach {
  double S = 0.0, S_dot = 0.0;
  double resolution = 0.0, authority = 0.0, bound = 0.0;
  bool reached() const { return authority > 0.0 && std::abs(S) <= resolution && std::abs(S_dot) <= bound; }
};
SecondOrderApproach second_order_approach(const SwitchedSystem& system, double t, std::span<const double> x,
                                          const SwitchMode& mode, std::size_t j, const SwitchingOptions& options,
                                          long& evals);

// The least change of x, in the integrator's norm (|dx_i| / (rtol |x_i| + atol_i)), that
// puts channel `entering` at S_j = 0 and S_dot_j = 0 at time t and leaves S and S_dot of the
// other channels on their second-order sets in `mode` as they are (Gauss-Newton on the
// constraints, a Jacobian by forward differences). x receives the
// projected state where the constraints were met to round-off; the return value is the
// change's size in that norm (+inf, and x unchanged, where they were not).
double project_onto_second_order_set(const SwitchedSystem& system, double t, std::vector<double>& x,
                                     const SwitchMode& mode, std::size_t entering, const SwitchingOptions& options,
                                     long& evals);

}  // namespace quadsim
