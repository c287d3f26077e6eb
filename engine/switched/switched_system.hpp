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
  // super-twisting, whose switching term k1 |S|^(1/2) sw vanishes there: where the field
  // points into S_j = 0 from both sides the trajectory has reached S = S_dot = 0, and its
  // crossings accumulate (docs/event_mode.md §6).
  virtual bool first_order_sliding(std::size_t /*surface*/) const { return true; }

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
enum class EventKind { kCross = 0, kEnterSliding = 1, kLeaveSliding = 2 };
inline constexpr std::array<std::string_view, 3> kEventKindNames = {"cross", "enter_sliding", "leave_sliding"};

struct SwitchEvent {
  double t = 0.0;   // s
  int surface = 0;  // index of S_j (the quadrotor's channel: 0..5 = phi, theta, psi, x, y, z)
  EventKind kind = EventKind::kCross;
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
};

// The discrete mode: sigma_j in {-1, +1} for switching channels; sliding channels
// use the Filippov equivalent value instead (docs/event_mode.md §1).
struct SwitchMode {
  std::vector<int> sigma;
  std::vector<bool> sliding;
  std::vector<double> offset;  // root offsets of switching channels (see restart_offset)

  bool any_sliding() const;
  // sigma_j as doubles: the switch values before the sliding channels are solved for.
  std::vector<double> fixed_switch_values() const;
};

}  // namespace quadsim
