#pragma once
// Event-detected switching (docs/event_mode.md): integrating x' = f(t, x, sw) with
// sw_j = sign(S_j(t, x)) exactly, by root finding on the surfaces S_j = 0 and Filippov
// sliding on them. Generic: the quadrotor closed loop is one SwitchedSystem, the
// analytic relay test problems are others.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

namespace quadsim {

// x' = f(t, x, sw), where sw_j replaces sign(S_j). S_j must be affine in x' so that
// its time derivative along f is surface_rates(t, x, f) (docs/event_mode.md §1).
class SwitchedSystem {
 public:
  virtual ~SwitchedSystem() = default;
  // Different for every system object the process makes, copies included: a Point kept
  // from solve to solve (point_in) recognises its system by it, never by an address,
  // which a later system may reuse.
  std::uint64_t id() const { return id_; }
  virtual std::size_t dimension() const = 0;
  virtual std::size_t surface_count() const = 0;
  virtual void rhs(double t, std::span<const double> x, std::span<const double> sw, std::span<double> dxdt) const = 0;
  virtual void surfaces(double t, std::span<const double> x, std::span<double> S) const = 0;
  // dS_j/dt along the trajectory, given dxdt = f(t, x, sw).
  virtual void surface_rates(double t, std::span<const double> x, std::span<const double> dxdt,
                             std::span<double> S_dot) const = 0;

  // f at one (t, x) for several switch values, as the equivalent-value solve needs it
  // (docs/event_mode.md §3). A system may do the work that does not depend on sw once,
  // when the Point is made; Point::rhs(sw) must equal rhs(t, x, sw) bit for bit. The
  // Point refers to x and to the system: both must outlive it.
  class Point {
   public:
    virtual ~Point() = default;
    virtual void rhs(std::span<const double> sw, std::span<double> dxdt) = 0;
    // surface_rates(t, x, dxdt, S_dot) at the point, bit for bit.
    virtual void surface_rates(std::span<const double> dxdt, std::span<double> S_dot) = 0;
    // Makes this the Point of `system` at (t, x), as system.point(t, x) would, and returns
    // true; false (and unchanged) when this Point was not made by `system` (by its id()).
    virtual bool move_to(const SwitchedSystem& system, double t, std::span<const double> x) = 0;
  };
  // Default: a Point that calls rhs(t, x, sw).
  virtual std::unique_ptr<Point> point(double t, std::span<const double> x) const;
  // A Point at (t, x) held in `cache`: the one there, moved to (t, x) when it serves this
  // system, else a new one. Solves at one point after another allocate nothing.
  Point& point_in(std::unique_ptr<Point>& cache, double t, std::span<const double> x) const {
    if (!cache || !cache->move_to(*this, t, x)) cache = point(t, x);
    return *cache;
  }

  // Whether S_j = 0 can carry a first-order sliding mode: the switch moves S_dot_j with a
  // gain that does not vanish on the surface. false for a second-order algorithm such as
  // super-twisting, whose switching term k1 |S|^(1/2) sw vanishes there: its crossings
  // accumulate at the second-order set S = S_dot = 0, which event mode then holds
  // (docs/event_mode.md §10).
  virtual bool first_order_sliding(std::size_t /*surface*/) const { return true; }

  // Second-order sliding (docs/event_mode.md §10). A surface without first-order sliding
  // has the super-twisting form S_dot_j = -g_j(S_j) sw_j + v_j + a_j(t, x), v_j_dot =
  // -k_j sw_j, with g_j(0) = 0 and v_j = x[integral_state(j)], k_j = integral_gain(j).
  // rhs_on_set is f on the second-order sets of the channels flagged in on_set: their
  // gains g_j taken at S_j = 0, that is 0. (Event mode replaces v_j there by the value that
  // holds S_dot_j = 0, and sets v_j_dot itself.) The defaults serve systems whose surfaces
  // all carry first-order sliding, which are never asked.
  virtual void rhs_on_set(double t, std::span<const double> x, std::span<const double> sw,
                          const std::vector<bool>& /*on_set*/, std::span<double> dxdt) const {
    rhs(t, x, sw, dxdt);
  }
  virtual std::size_t integral_state(std::size_t /*surface*/) const { return dimension(); }  // none
  virtual double integral_gain(std::size_t /*surface*/) const { return 0.0; }

 protected:
  SwitchedSystem() : id_(next_id()) {}
  SwitchedSystem(const SwitchedSystem&) : id_(next_id()) {}
  SwitchedSystem& operator=(const SwitchedSystem&) { return *this; }  // keeps its own id

 private:
  static std::uint64_t next_id();
  std::uint64_t id_;
};

// What happened to a surface at an event; the values are the codes written to files
// (docs/results_format.md §3).
enum class EventKind { kCross = 0, kEnterSliding = 1, kLeaveSliding = 2, kEnterSecondOrder = 3, kLeaveSecondOrder = 4 };
inline constexpr std::array<std::string_view, 5> kEventKindNames = {"cross", "enter_sliding", "leave_sliding",
                                                                    "enter_second_order", "leave_second_order"};
// Whether a channel slides (first or second order) from this event on, or stops sliding.
inline bool starts_sliding(EventKind k) { return k == EventKind::kEnterSliding || k == EventKind::kEnterSecondOrder; }
inline bool stops_sliding(EventKind k) { return k == EventKind::kLeaveSliding || k == EventKind::kLeaveSecondOrder; }

struct SwitchEvent {
  double t = 0.0;   // s
  int surface = 0;  // index of S_j (the quadrotor's channel: 0..5 = phi, theta, psi, x, y, z)
  EventKind kind = EventKind::kCross;
  // enter_second_order: the size of the projection onto S = S_dot = 0, in units of the
  // integrator's tolerance (max over the state of |dx_i| / (rtol |x_i| + atol_i), at most
  // 1); 0 for the other kinds (docs/event_mode.md §10).
  double projection = 0.0;
};

// Options of event mode (docs/event_mode.md §7).
struct SwitchingOptions {
  // A sliding channel leaves its surface when its equivalent value exceeds 1 + this
  // in magnitude. Must be above the numerical noise of the equivalent value, so that
  // a value that touches +-1 without crossing (the paper's marginal case) is not
  // taken for an exit.
  double exit_tolerance = 1e-6;
  // The run stops with a status when more events than this happen within one
  // unit of simulated time (runaway cascade / Zeno guard).
  double max_events_per_second = 20000.0;
  // A switching channel's root function is sigma_j S_j + offset_j, watched for its
  // fall through zero. At every restart the offset is set so that the function starts
  // at this value (units of S) above zero, whatever side of S_j = 0 the located root
  // left the state on: a return to the surface is then seen even when S_j never got
  // clearly onto sigma_j's side (a short excursion after a sliding exit).
  double restart_offset = 1e-10;
  // Equivalent values are solved to |S_dot| <= this (scaled, docs/event_mode.md §3).
  double sliding_rate_tol = 1e-11;
  // A channel counts as able to slide when its own sigma moves its S_dot by more
  // than this between sigma = -1 and +1 (x, y of the quadrotor: exactly 0).
  double min_switch_authority = 1e-9;

  // Second-order sliding (docs/event_mode.md §10). On the set v_j is replaced by u_j, the
  // value that holds S_dot_j = 0 (solved to sliding_rate_tol like an equivalent value), and
  // the integral follows it, v_j_dot = u_j_dot + a (u_j - v_j) with a = second_order_rate
  // (1/s); u_j_dot by central differences along f over +-second_order_delta (s). The
  // switch value is sw_j = -v_j_dot / k_j.
  double second_order_rate = 100.0;
  double second_order_delta = 3e-5;
  // The integrator's tolerances, which bound the projection onto S = S_dot = 0 at an
  // entry (set from the integrator's options: with_integrator_tolerances).
  double rtol = 1e-6;
  std::vector<double> atol = {1e-8};  // one value for every component, or one per component
};

// The discrete mode: sigma_j in {-1, +1} for switching channels; sliding channels
// use the Filippov equivalent value instead (docs/event_mode.md §1).
struct SwitchMode {
  std::vector<int> sigma;
  std::vector<bool> sliding;   // first- or second-order sliding
  std::vector<double> offset;  // root offsets of switching channels (see restart_offset)
  // Of the sliding channels, those on their second-order sliding set S = S_dot = 0
  // (docs/event_mode.md §10); empty or all false without.
  std::vector<bool> second_order = {};

  bool any_sliding() const;
  bool any_second_order() const;
  bool on_second_order_set(std::size_t j) const { return j < second_order.size() && second_order[j]; }
  // sigma_j as doubles: the switch values before the sliding channels are solved for.
  std::vector<double> fixed_switch_values() const;
};

}  // namespace quadsim
