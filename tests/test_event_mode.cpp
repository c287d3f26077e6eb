// Event-detected switching (docs/event_mode.md) on systems with known answers, then on the paper
// scenario. Every integrator goes through the same checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <vector>

#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/analysis/metrics.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/engine/switched/event_driver.hpp"
#include "quadsim/engine/switched/filippov.hpp"
#include "quadsim/engine/switched/moded_system.hpp"

namespace quadsim {
namespace {

// Bisection on [lo, hi] for a sign change of f: independent of the engine's toms748.
template <class F>
double bisect(F f, double lo, double hi) {
  double flo = f(lo);
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double fm = f(mid);
    if ((fm > 0) == (flo > 0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

// x' = -sign(x) + a sin t.
class Relay final : public SwitchedSystem {
 public:
  explicit Relay(double a) : a_(a) {}
  std::size_t dimension() const override { return 1; }
  std::size_t surface_count() const override { return 1; }
  void rhs(double t, std::span<const double>, std::span<const double> sw, std::span<double> dx) const override {
    dx[0] = -sw[0] + a_ * std::sin(t);
  }
  void surfaces(double, std::span<const double> x, std::span<double> S) const override { S[0] = x[0]; }
  void surface_rates(double, std::span<const double>, std::span<const double> dx, std::span<double> Sd) const override {
    Sd[0] = dx[0];
  }

 private:
  double a_;
};

// Coulomb friction oscillator: x' = v, v' = -x - mu sign(v). Surface S = v.
class CoulombOscillator final : public SwitchedSystem {
 public:
  explicit CoulombOscillator(double mu) : mu_(mu) {}
  std::size_t dimension() const override { return 2; }
  std::size_t surface_count() const override { return 1; }
  void rhs(double, std::span<const double> x, std::span<const double> sw, std::span<double> dx) const override {
    dx[0] = x[1];
    dx[1] = -x[0] - mu_ * sw[0];
  }
  void surfaces(double, std::span<const double> x, std::span<double> S) const override { S[0] = x[1]; }
  void surface_rates(double, std::span<const double>, std::span<const double> dx, std::span<double> Sd) const override {
    Sd[0] = dx[1];
  }

 private:
  double mu_;
};

IntegratorOptions tight_options(const std::string& name) {
  IntegratorOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  o.h = name == "rk4" ? 1e-3 : o.h;
  return o;
}

// n coupled channels, all sliding: S_j = x_j, S_dot_j = dx_j = sum_k A_jk sw_k + b_j(t, x)
// + eps sw_j^2. A is diagonally dominant (-(2 + j) on the diagonal, off-diagonal entries
// of 0.3 / (1 + |j - k|), their sum below 2), so the equivalent values exist and are
// unique near zero. With eps = 0 S_dot is affine in sw and the equivalent values are
// A^-1 (-b), solved here independently of the engine by Gaussian elimination.
class CoupledChannels final : public SwitchedSystem {
 public:
  CoupledChannels(int n, double eps) : n_(n), eps_(eps) {}
  std::size_t dimension() const override { return static_cast<std::size_t>(n_); }
  std::size_t surface_count() const override { return static_cast<std::size_t>(n_); }
  double a(int j, int k) const { return j == k ? -(2.0 + j) : 0.3 / (1.0 + std::abs(j - k)); }
  double b(int j, double t, std::span<const double> x) const { return 0.5 * std::sin(t + j) + 0.1 * x[j]; }
  void rhs(double t, std::span<const double> x, std::span<const double> sw, std::span<double> dx) const override {
    for (int j = 0; j < n_; ++j) {
      double v = b(j, t, x) + eps_ * sw[j] * sw[j];
      for (int k = 0; k < n_; ++k) v += a(j, k) * sw[k];
      dx[j] = v;
    }
  }
  void surfaces(double, std::span<const double> x, std::span<double> S) const override {
    std::copy_n(x.begin(), n_, S.begin());
  }
  void surface_rates(double, std::span<const double>, std::span<const double> dx, std::span<double> Sd) const override {
    std::copy_n(dx.begin(), n_, Sd.begin());
  }
  // The affine case's equivalent values: A sw = -b, by elimination without pivoting (A is
  // diagonally dominant).
  std::vector<double> affine_solution(double t, std::span<const double> x) const {
    std::vector<std::vector<double>> m(n_, std::vector<double>(n_ + 1));
    for (int j = 0; j < n_; ++j) {
      for (int k = 0; k < n_; ++k) m[j][k] = a(j, k);
      m[j][n_] = -b(j, t, x);
    }
    for (int p = 0; p < n_; ++p)
      for (int j = p + 1; j < n_; ++j) {
        const double f = m[j][p] / m[p][p];
        for (int k = p; k <= n_; ++k) m[j][k] -= f * m[p][k];
      }
    std::vector<double> sw(n_);
    for (int j = n_ - 1; j >= 0; --j) {
      double v = m[j][n_];
      for (int k = j + 1; k < n_; ++k) v -= m[j][k] * sw[k];
      sw[j] = v / m[j][j];
    }
    return sw;
  }

 private:
  int n_;
  double eps_;
};

// The warm-started solve of docs/event_mode.md §3 along a trajectory, for every count of
// sliding channels: 1 to 6 take the steps compiled for that count, 7 and 8 the steps for
// a count known only at run time. Solves come as an rk4 step's do: two at each new time,
// the second at another state. Affine S_dot: every solve meets the affine solution, and
// after the full solve that starts the sequence (whose inverse Jacobian is exact) no solve
// takes more than two evaluations. With a quadratic term (eps) the inverse Jacobian is
// only Broyden's, and with eps = 0.05 the full solve's unit secants are too poor for its
// chord to converge unless it is rebuilt (docs/event_mode.md §3, step 4); every solve
// must still leave |S_dot| at the tolerance, none falling back to a full solve.
class WarmStartedSolve : public ::testing::TestWithParam<int> {};

TEST_P(WarmStartedSolve, MeetsTheSolutionForEveryChannelCount) {
  const int n = GetParam();
  for (const double eps : {0.0, 0.002, 0.05}) {
    SCOPED_TRACE(eps);
    const CoupledChannels sys(n, eps);
    const std::vector<bool> sliding(n, true);
    EquivalentValueWarmStart warm;
    std::vector<double> x(n), dx(n), rates(n);
    long worst_warm_evals = 0;
    for (int i = 0; i <= 60; ++i) {
      const double t = 1e-3 * (i / 2);
      for (int j = 0; j < n; ++j) x[j] = 1e-3 * std::cos(t * (j + 1)) + (i % 2 == 1 ? 1e-6 * (j + 1) : 0.0);
      std::vector<double> sw(n, 1.0);
      long evals = 0;
      ASSERT_TRUE(solve_equivalent_values(sys, t, x, sliding, sw, 1e-11, evals, dx, &warm)) << "solve " << i;
      // The f handed back is the one at the returned values.
      std::vector<double> expected(n);
      sys.rhs(t, x, sw, expected);
      for (int j = 0; j < n; ++j) EXPECT_EQ(dx[j], expected[j]) << "solve " << i << ", channel " << j;
      sys.surface_rates(t, x, dx, rates);
      for (int j = 0; j < n; ++j) EXPECT_LE(std::abs(rates[j]), 1e-9) << "solve " << i << ", channel " << j;
      if (eps == 0.0) {
        const std::vector<double> exact = sys.affine_solution(t, x);
        for (int j = 0; j < n; ++j) EXPECT_NEAR(sw[j], exact[j], 1e-9) << "solve " << i << ", channel " << j;
      }
      if (i > 0) worst_warm_evals = std::max(worst_warm_evals, evals);
    }
    // A warm start that failed would have cost its first evaluation, a step and the full
    // solve after it (1 + n unit secants + a chord step): at least n + 4.
    EXPECT_LE(worst_warm_evals, eps == 0.0 ? 2 : 4);
    // The last solves were warm-started ones that met the test: a full solve would have
    // cleared the history of solution times.
    EXPECT_EQ(warm.earlier_count, 2);
  }
}

INSTANTIATE_TEST_SUITE_P(Counts, WarmStartedSolve, ::testing::Range(1, 9));

class EveryIntegratorEvents : public ::testing::TestWithParam<std::string> {};

// Reaching time from 1 - t + a (1 - cos t) = 0, then sliding on x = 0 for good
// (|a sin t| < 1: the equivalent value never reaches +-1).
// A Point kept from solve to solve (SwitchedSystem::point_in) serves only the system that
// made it, recognised by id(): not another system, not a copy, not a later system at the
// same address. Moved, it evaluates as a new Point at the new (t, x) would.
TEST(SwitchedSystemPoint, KeptPointServesOnlyItsOwnSystem) {
  std::unique_ptr<SwitchedSystem::Point> cache;
  const Relay a(0.5), b(0.25);
  const std::vector<double> x0 = {0.1}, x1 = {-0.2};
  const std::vector<double> sw = {0.3};
  std::vector<double> dx(1), expected(1);
  SwitchedSystem::Point* const first = &a.point_in(cache, 1.0, x0);
  EXPECT_EQ(&a.point_in(cache, 2.0, x1), first);  // moved, not made again
  first->rhs(sw, dx);
  a.rhs(2.0, x1, sw, expected);
  EXPECT_EQ(dx[0], expected[0]);
  b.point_in(cache, 2.0, x1).rhs(sw, dx);  // another system: a Point of its own
  b.rhs(2.0, x1, sw, expected);
  EXPECT_EQ(dx[0], expected[0]);
  const Relay copy = a;
  EXPECT_NE(copy.id(), a.id());
  // A system made where an earlier one was gets a new id.
  std::optional<Relay> slot;
  slot.emplace(0.5);
  const std::uint64_t earlier = slot->id();
  slot.reset();
  slot.emplace(0.75);
  EXPECT_NE(slot->id(), earlier);
}

TEST_P(EveryIntegratorEvents, RelayReachesAndSlides) {
  const double a = 0.5;
  const Relay relay(a);
  const double t_star = bisect([a](double t) { return 1.0 - t + a * (1.0 - std::cos(t)); }, 0.5, 3.0);
  const auto integrator = make_integrator(GetParam(), tight_options(GetParam()));
  std::vector<double> times;
  for (int i = 0; i <= 100; ++i) times.push_back(0.1 * i);
  const std::vector<double> x0{1.0};
  const SwitchedRunResult res = integrate_switched(relay, *integrator, 0.0, x0, 10.0, times);
  ASSERT_TRUE(res.status.ok()) << res.status.text();
  ASSERT_EQ(res.output.size(), times.size());
  ASSERT_EQ(res.events.size(), 1u) << "one event only: entering sliding";
  EXPECT_EQ(res.events[0].kind, EventKind::kEnterSliding);
  EXPECT_NEAR(res.events[0].t, t_star, 1e-8);
  EXPECT_TRUE(res.final_mode.sliding[0]);
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    const double expected = t < t_star ? 1.0 - t + a * (1.0 - std::cos(t)) : 0.0;
    EXPECT_NEAR(res.output.state(i)[0], expected, 1e-8) << "t = " << t;
    if (t > t_star) {
      EXPECT_NEAR(res.output_sw[i][0], a * std::sin(t), 1e-8) << "equivalent value at t = " << t;
    }
  }
}

// Crossings at t = k pi (the half periods of the oscillator about x = -+mu), the
// amplitude shrinking by 2 mu each time; at 5 pi the mass stops at x = 0 and sticks.
TEST_P(EveryIntegratorEvents, CoulombOscillatorCrossesThenSticks) {
  const double mu = 0.2;
  const CoulombOscillator osc(mu);
  const auto integrator = make_integrator(GetParam(), tight_options(GetParam()));
  const std::vector<double> x0{2.0, 0.0};
  const double pi = std::numbers::pi;
  const std::vector<double> times{pi / 2, 1.5 * pi, 2.5 * pi, 6 * pi};
  const SwitchedRunResult res = integrate_switched(osc, *integrator, 0.0, x0, 6 * pi, times);
  ASSERT_TRUE(res.status.ok()) << res.status.text();
  ASSERT_EQ(res.events.size(), 5u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(res.events[k].kind, EventKind::kCross) << k;
    EXPECT_NEAR(res.events[k].t, (k + 1) * pi, 1e-7) << k;
  }
  EXPECT_EQ(res.events[4].kind, EventKind::kEnterSliding);
  EXPECT_NEAR(res.events[4].t, 5 * pi, 1e-6);
  // x(pi/2) = mu + (2 - mu) cos(pi/2) = mu on the first half period (v < 0).
  EXPECT_NEAR(res.output.state(0)[0], mu, 1e-7);
  EXPECT_NEAR(res.output.state(0)[1], -(2 - mu), 1e-7);
  // Second half period about -mu, starting from x = -1.6: x(1.5 pi) = -mu, v = 1.4.
  EXPECT_NEAR(res.output.state(1)[0], -mu, 1e-7);
  EXPECT_NEAR(res.output.state(1)[1], 1.4, 1e-7);
  EXPECT_NEAR(res.output.state(2)[1], -1.0, 1e-7);
  EXPECT_NEAR(res.output.state(3)[0], 0.0, 1e-6);
  EXPECT_NEAR(res.output.state(3)[1], 0.0, 1e-8);
}

// x' = -sign(x) + 1.5 sin t, x(0) = 0.3: reaches x = 0 at t*, slides while
// |1.5 sin t| <= 1 and leaves at t_exit = asin(2/3), then
// x(t) = -(t - t_exit) + 1.5 (cos t_exit - cos t).
TEST_P(EveryIntegratorEvents, RelayEntersAndLeavesSliding) {
  const double a = 1.5;
  const Relay relay(a);
  const double t_star = bisect([a](double t) { return 0.3 - t + a * (1.0 - std::cos(t)); }, 0.1, 0.7);
  const double t_exit = std::asin(1.0 / a);
  ASSERT_LT(t_star, t_exit);
  const auto integrator = make_integrator(GetParam(), tight_options(GetParam()));
  const std::vector<double> x0{0.3};
  const std::vector<double> times{0.5 * (t_star + t_exit), 1.5, 2.0};
  const SwitchedRunResult res = integrate_switched(relay, *integrator, 0.0, x0, 2.0, times);
  ASSERT_TRUE(res.status.ok()) << res.status.text();
  ASSERT_EQ(res.events.size(), 2u);
  EXPECT_EQ(res.events[0].kind, EventKind::kEnterSliding);
  EXPECT_NEAR(res.events[0].t, t_star, 1e-8);
  EXPECT_EQ(res.events[1].kind, EventKind::kLeaveSliding);
  // The exit is taken at |sigma_eq| = 1 + exit_tolerance (1e-6): later than t_exit by
  // about 1e-6 / (a cos t_exit) = 6e-7 s.
  const double exit_delay = SwitchingOptions{}.exit_tolerance / (a * std::cos(t_exit));
  EXPECT_NEAR(res.events[1].t, t_exit + exit_delay, 1e-8);
  EXPECT_NEAR(res.output.state(0)[0], 0.0, 1e-9);
  for (int i = 1; i < 3; ++i) {
    const double t = times[i];
    EXPECT_NEAR(res.output.state(i)[0], -(t - t_exit) + a * (std::cos(t_exit) - std::cos(t)), 1e-6) << t;
  }
}

TEST_P(EveryIntegratorEvents, EventRateGuardStopsWithAStatus) {
  const CoulombOscillator osc(0.2);
  const auto integrator = make_integrator(GetParam(), tight_options(GetParam()));
  SwitchingOptions opts;
  opts.max_events_per_second = 0.5;  // the oscillator crosses every pi s
  const std::vector<double> x0{2.0, 0.0}, times{1.0};
  const SwitchedRunResult res = integrate_switched(osc, *integrator, 0.0, x0, 20.0, times, opts);
  EXPECT_EQ(res.status.code, RunStatus::Code::kEventRate) << res.status.text();
  EXPECT_NE(res.status.text().find("event rate limit"), std::string::npos) << res.status.text();
  EXPECT_LT(res.status.t_reached, 20.0);
  EXPECT_EQ(res.output.size(), 1u);  // what was reached is kept
}

INSTANTIATE_TEST_SUITE_P(All, EveryIntegratorEvents, ::testing::Values("cvode_bdf", "cvode_adams", "rk45", "rk4"));

// ---- the paper scenario, nominal controller with the ideal sign ---------------------

Scenario event_scenario(const std::string& integrator, double rtol) {
  Scenario sc = paper_scenario(ReachingLaw::kNominal);
  sc.controller.switching = Switching::kSign;
  sc.controller.switching_mode = SwitchingMode::kEvent;
  sc.integrator = integrator;
  sc.integrator_options.rtol = rtol;
  sc.integrator_options.atol = rtol * 1e-2;
  sc.integrator_options.h = 5e-5;
  return sc;
}

const RunResult& event_reference() {
  static const RunResult ref = simulate(event_scenario("cvode_bdf", 1e-11));
  return ref;
}

class PaperEventMode : public ::testing::TestWithParam<std::string> {};

// Event-mode runs were long compared on [0, 5] s only (a single
// different decision at a grazing point later makes them drift apart); over the
// whole horizon the tracking metrics are compared. With the robust equivalent-value
// solve and re-armed root functions every integrator here takes the same decisions
// as the reference up to the first grazing sliding exit (t = 17.28 s; cvode_bdf, rk45
// and rk4 all the way) and also agrees at t = 20 s (measured: <= 2.2e-6, rk4), as
// docs/model.md §11 states: checked too, for angles and positions.
TEST_P(PaperEventMode, CompletesAndAgreesWithTightReference) {
  const RunResult& ref = event_reference();
  ASSERT_TRUE(ref.status.ok()) << ref.status.text();
  const RunResult run = simulate(event_scenario(GetParam(), 1e-10));
  ASSERT_TRUE(run.status.ok()) << run.status.text();
  ASSERT_EQ(run.t.size(), 2001u);
  const AccuracyMetrics acc = state_accuracy(run, ref, Window{0.0, 5.0});
  for (int i = 0; i < 12; ++i) EXPECT_LT(acc.max_abs_error[i], 1e-5) << GetParam() << " " << ref.state.columns[i];
  for (int i = 0; i < 12; i += 2) EXPECT_NEAR(run.state(2000, i), ref.state(2000, i), 1e-5) << "t = 20 s " << i;
  const TrackingMetrics a = tracking_metrics(run), b = tracking_metrics(ref);
  EXPECT_NEAR(a.position.rms, b.position.rms, 0.1 * b.position.rms);
  EXPECT_NEAR(a.position.max, b.position.max, 0.2 * b.position.max);
  // Yaw and altitude slide from the start (z after its reaching phase) and never
  // leave: their equivalent value is sin t, which touches +-1 without crossing.
  int yaw_z_events = 0;
  for (const auto& e : run.events)
    if (e.surface == channel::kPsi || e.surface == channel::kZ) ++yaw_z_events;
  EXPECT_EQ(yaw_z_events, 2) << "psi enters at 0, z once after reaching";
  // The same decisions as the reference on [0, 16.7] s (332 events; the reference has
  // none within 0.17 s of the end): every event, in order, on the same surface, of the
  // same kind, at nearly the same time (measured <= 3e-6 s, rk4). Later, a sliding exit
  // whose equivalent value only just reaches 1 + exit tolerance (t = 17.28 s, 18.46 s)
  // can go either way at rtol 1e-10: cvode_adams may part there.
  constexpr double kDecisionWindow = 16.7;  // s
  std::size_t same = 0;
  double max_dt = 0.0;
  for (; same < std::min(run.events.size(), ref.events.size()); ++same) {
    const SwitchEvent &a = run.events[same], &b = ref.events[same];
    if (a.surface != b.surface || a.kind != b.kind) break;
    if (b.t <= kDecisionWindow) max_dt = std::max(max_dt, std::abs(a.t - b.t));
  }
  std::size_t in_window = 0;
  for (const auto& e : ref.events) in_window += e.t <= kDecisionWindow ? 1 : 0;
  ASSERT_GT(in_window, 300u);
  EXPECT_GE(same, in_window) << GetParam() << ": first different decision at event " << same;
  EXPECT_LT(max_dt, 1e-5) << GetParam();
  std::printf("%s: the reference's decisions for %zu of its %zu events, max |dt| %.2e s on [0, %.1f] s\n",
              GetParam().c_str(), same, ref.events.size(), max_dt, kDecisionWindow);
  std::printf("%s: %zu events, max |dx| on [0, 5] s %.2e, rms |e| %.4e (reference %.4e)\n", GetParam().c_str(),
              run.events.size(), acc.max_abs_error_overall, a.position.rms, b.position.rms);
}

INSTANTIATE_TEST_SUITE_P(All, PaperEventMode, ::testing::Values("cvode_bdf", "cvode_adams", "rk45", "rk4"));

// At each integrator's default options (rk4 with h = 1e-3 s, the others at rtol 1e-6: the
// runs the benchmarks time) the decisions are the tight reference's over [0, 10] s: the
// same events in the same order, on the same surfaces, of the same kinds, at times within
// the integrators' own error (measured: <= 5.8e-4 s, rk45). Later on a grazing
// decision (a channel whose equivalent value just reaches +-1) may go the other way at
// these tolerances, and the runs part.
class PaperEventModeDefaults : public ::testing::TestWithParam<std::string> {};

TEST_P(PaperEventModeDefaults, TakeTheDecisionsOfTheTightReference) {
  const RunResult& ref = event_reference();
  ASSERT_TRUE(ref.status.ok()) << ref.status.text();
  Scenario sc = paper_scenario(ReachingLaw::kNominal);
  sc.controller.switching = Switching::kSign;
  sc.controller.switching_mode = SwitchingMode::kEvent;
  sc.integrator = GetParam();
  const RunResult run = simulate(sc);
  ASSERT_TRUE(run.status.ok()) << run.status.text();
  constexpr double kWindow = 10.0;  // s; the reference has no event within 0.1 s of it
  std::vector<SwitchEvent> a, b;
  for (const auto& e : run.events)
    if (e.t <= kWindow) a.push_back(e);
  for (const auto& e : ref.events)
    if (e.t <= kWindow) b.push_back(e);
  ASSERT_GT(b.size(), 100u);
  ASSERT_EQ(a.size(), b.size()) << GetParam();
  double max_dt = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    ASSERT_EQ(a[i].surface, b[i].surface) << GetParam() << " event " << i << " at t = " << b[i].t;
    ASSERT_EQ(a[i].kind, b[i].kind) << GetParam() << " event " << i << " at t = " << b[i].t;
    max_dt = std::max(max_dt, std::abs(a[i].t - b[i].t));
  }
  EXPECT_LT(max_dt, 1e-3) << GetParam();
  std::printf("%s (defaults): %zu events on [0, %.0f] s as the reference, max |dt| %.2e s\n", GetParam().c_str(),
              a.size(), kWindow, max_dt);
}

INSTANTIATE_TEST_SUITE_P(All, PaperEventModeDefaults, ::testing::Values("cvode_bdf", "cvode_adams", "rk45", "rk4"));

// At loose tolerances a rotor speed leaving its clamp at zero puts a kink into S_dot
// as a function of sigma; the decisions to enter and to stay must agree there, or a
// channel flips in and out of sliding at one instant (seen once: 2580 events at
// rtol 1e-5 instead of ~390).
TEST(PaperEventMode, NoChannelEntersAndLeavesAtOneInstant) {
  for (const char* integrator : {"cvode_bdf", "cvode_adams"}) {
    for (double rtol : {1e-4, 1e-5, 1e-6}) {
      const RunResult run = simulate(event_scenario(integrator, rtol));
      ASSERT_TRUE(run.status.ok()) << run.status.text() << integrator << " " << rtol;
      EXPECT_LT(run.events.size(), 450u) << integrator << " rtol " << rtol;
      for (std::size_t i = 1; i < run.events.size(); ++i) {
        const auto &a = run.events[i - 1], &b = run.events[i];
        EXPECT_FALSE(a.surface == b.surface && a.t == b.t && a.kind == EventKind::kEnterSliding &&
                     b.kind == EventKind::kLeaveSliding)
            << integrator << " rtol " << rtol << ": channel " << a.surface << " at t = " << a.t;
      }
    }
  }
}

TEST(PaperEventMode, SlidingStartsAtTimeZeroForAttitude) {
  const RunResult& ref = event_reference();
  ASSERT_GE(ref.events.size(), 3u);
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(ref.events[j].t, 0.0);
    EXPECT_EQ(ref.events[j].surface, j);
    EXPECT_EQ(ref.events[j].kind, EventKind::kEnterSliding);
  }
  // psi slides on S_psi = 0 exactly: the surface stays at round-off.
  double max_s_psi = 0.0;
  for (std::size_t i = 0; i < ref.t.size(); ++i) max_s_psi = std::max(max_s_psi, std::abs(ref.surface(i, 2)));
  EXPECT_LT(max_s_psi, 1e-8);
}

// The boundary layer tanh(S / eps) approaches the ideal sign as eps -> 0: the
// distance to the event-mode solution falls monotonically (compared on [0, 5] s).
TEST(PaperEventMode, TanhBoundaryLayerConvergesToEventSolution) {
  const RunResult& ref = event_reference();
  double previous = 1e300;
  for (double eps : {1e-2, 1e-3, 1e-4}) {
    Scenario sc = paper_scenario(ReachingLaw::kNominal);
    sc.controller.epsilon = eps;
    sc.integrator_options.rtol = 1e-10;
    sc.integrator_options.atol = 1e-12;
    const RunResult run = simulate(sc);
    ASSERT_TRUE(run.status.ok()) << run.status.text();
    const AccuracyMetrics acc = state_accuracy(run, ref, Window{0.0, 5.0});
    double err = 0.0, rate_err = 0.0;  // angles and positions; rates
    for (int i = 0; i < 12; ++i) (i % 2 == 0 ? err : rate_err) = std::max(i % 2 == 0 ? err : rate_err, acc.max_abs_error[i]);
    std::printf("tanh eps %.0e: max |x - x_event| on [0, 5] s: angles/positions %.3e, rates %.3e\n", eps, err,
                rate_err);
    EXPECT_LT(err, previous) << "eps = " << eps;
    previous = err;
  }
}

}  // namespace
}  // namespace quadsim
