// The super-twisting law (docs/model.md §4.6): on the scalar problem x' = u + d(t),
// |d'| <= L, with a known answer (finite-time convergence within the bound of the
// majorant-curve argument, and v -> -d), Levant's gain rule, the quadrotor's v states, and
// event mode carrying the law through its second-order sliding set.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>

#include "quadsim/analysis/metrics.hpp"
#include "quadsim/controllers/backstepping_smc.hpp"
#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/sampled/sample_driver.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/engine/switched/event_driver.hpp"
#include "quadsim/integrators/registry.hpp"

namespace quadsim {
namespace {

// d(t) = d0 + a sin(w t): |d'| <= a w = L.
struct Disturbance {
  double d0 = 0.5, a = 1.0, w = 1.0;
  double operator()(double t) const { return d0 + a * std::sin(w * t); }
  double lipschitz() const { return a * w; }
};

// x' = -k1 |x|^(1/2) sign(x_k) + v_k + d(t), v_(k+1) = v_k - T k2 sign(x_k): the
// super-twisting law sampled at 1/T. State (x, v); v held between samples.
class SampledScalarTwisting final : public SampledSystem {
 public:
  SampledScalarTwisting(SuperTwistingGains g, Disturbance d, double period) : g_(g), d_(d), T_(period) {}
  std::size_t dimension() const override { return 2; }
  std::size_t held_count() const override { return 1; }
  std::vector<std::size_t> discrete_states() const override { return {1}; }
  void rhs(double t, std::span<const double>, std::span<const double> held, std::span<double> dx) const override {
    dx[0] = held[0] + d_(t);
    dx[1] = 0.0;
  }
  void sample(double, std::span<const double> x, std::span<double> held, std::span<double> next) const override {
    const double s = x[0] > 0.0 ? 1.0 : (x[0] < 0.0 ? -1.0 : 0.0);
    held[0] = -g_.k1 * std::sqrt(std::abs(x[0])) * s + x[1];
    next[1] = x[1] - T_ * g_.k2 * s;
  }

 private:
  SuperTwistingGains g_;
  Disturbance d_;
  double T_;
};

// The same in continuous time with sw_j the event-mode switch (docs/event_mode.md).
class SwitchedScalarTwisting final : public SwitchedSystem {
 public:
  SwitchedScalarTwisting(SuperTwistingGains g, Disturbance d) : g_(g), d_(d) {}
  std::size_t dimension() const override { return 2; }
  std::size_t surface_count() const override { return 1; }
  void rhs(double t, std::span<const double> x, std::span<const double> sw, std::span<double> dx) const override {
    dx[0] = -g_.k1 * std::sqrt(std::abs(x[0])) * sw[0] + x[1] + d_(t);
    dx[1] = -g_.k2 * sw[0];
  }
  // On the second-order set the switching term's gain is that of x = 0.
  void rhs_on_set(double t, std::span<const double> x, std::span<const double> sw, const std::vector<bool>& on_set,
                  std::span<double> dx) const override {
    const double gain = on_set[0] ? 0.0 : g_.k1 * std::sqrt(std::abs(x[0]));
    dx[0] = -gain * sw[0] + x[1] + d_(t);
    dx[1] = -g_.k2 * sw[0];
  }
  void surfaces(double, std::span<const double> x, std::span<double> S) const override { S[0] = x[0]; }
  void surface_rates(double, std::span<const double>, std::span<const double> dx, std::span<double> S_dot) const override {
    S_dot[0] = dx[0];
  }
  bool first_order_sliding(std::size_t) const override { return false; }
  std::size_t integral_state(std::size_t) const override { return 1; }
  double integral_gain(std::size_t) const override { return g_.k2; }

 private:
  SuperTwistingGains g_;
  Disturbance d_;
};

// Convergence-time bound from the majorant-curve argument (Levant 1993), for a start on
// the axis x = 0 with z = v + d = z0. With z' in -k2 sign(x) + [-L, L]: while x > 0 and
// z > 0, z falls at least at k2 - L, so it reaches 0 within z0 / (k2 - L), x staying below
// x_M = z0^2 / (2 (k2 - L)); then x' <= -k1 x^(1/2) brings x to 0 within 2 x_M^(1/2) / k1,
// while |z| grows at most at k2 + L. Each half turn thus takes at most
// z0 (1 / (k2 - L) + 2^(1/2) / (k1 (k2 - L)^(1/2))) and ends on the axis with |z| at most
// q z0, q = 2^(1/2) (k2 + L) / (k1 (k2 - L)^(1/2)); for q < 1 the turns add up to the bound.
double convergence_bound(SuperTwistingGains g, double L, double z0, double* q_out) {
  const double q = std::sqrt(2.0) * (g.k2 + L) / (g.k1 * std::sqrt(g.k2 - L));
  const double half_turn = 1.0 / (g.k2 - L) + std::sqrt(2.0) / (g.k1 * std::sqrt(g.k2 - L));
  *q_out = q;
  return half_turn * std::abs(z0) / (1.0 - q);
}

TEST(SuperTwistingScalar, ConvergesWithinTheMajorantBoundAndRejectsTheDisturbance) {
  const Disturbance d;
  const double L = d.lipschitz();
  const SuperTwistingGains gains{8.0, 2.0};  // q = 0.53 for L = 1
  double q = 0.0;
  const double bound = convergence_bound(gains, L, d(0.0), &q);
  ASSERT_LT(q, 1.0);
  RecordProperty("bound_s", std::to_string(bound));
  const double rate = 1e5, T = 1.0 / rate, t_end = 3.0;
  const SampledScalarTwisting system(gains, d, T);
  IntegratorOptions opts;
  opts.rtol = 1e-10;
  opts.atol = 1e-13;
  opts.max_steps = 10'000'000;
  const auto integrator = make_integrator("rk45", opts);
  std::vector<double> times;
  for (int i = 0; i <= 3000; ++i) times.push_back(i * 1e-3);
  const SampledRunResult r = integrate_sampled(system, *integrator, 0.0, std::vector<double>{0.0, 0.0}, t_end, times,
                                               {rate, 0});
  ASSERT_TRUE(r.status.ok()) << r.status.text();
  double before = 0.0, after = 0.0, rejection = 0.0, first_small = NAN;
  for (std::size_t i = 0; i < r.output.size(); ++i) {
    const double t = r.output.t[i], x = r.output.state(i)[0], v = r.output.state(i)[1];
    if (std::isnan(first_small) && std::abs(x) < 1e-7 && std::abs(v + d(t)) < 1e-3) first_small = t;
    if (t < bound) before = std::max(before, std::abs(x));
    if (t >= bound) {
      after = std::max(after, std::abs(x));
      rejection = std::max(rejection, std::abs(v + d(t)));
    }
  }
  // Measured: max |x| 3.3e-3 before the bound (1.25 s); the set is reached at 0.48 s; after
  // the bound max |x| 2.2e-9 = 0.22 T^2 and max |v + d| 1.6e-4 = 16 T.
  EXPECT_GT(before, 1e-3) << "the run must start away from the sliding set";
  // Sampled at 1e5 Hz the sliding set is reached to O(T^2) in x and O(T) in v + d.
  EXPECT_LT(after, 20.0 * gains.k2 * T * T) << "bound " << bound << " s";
  EXPECT_LT(rejection, 30.0 * T) << "v -> -d after the bound";
  EXPECT_LE(first_small, bound);
}

// Levant's rule k1 = 1.5 L^(1/2), k2 = 1.1 L (the engine's default gains) is outside the
// range of the majorant bound above (q > 1); it converges here all the same, and the
// integral rejects the disturbance.
TEST(SuperTwistingScalar, LevantsRuleConvergesAndRejectsTheDisturbance) {
  const Disturbance d;
  const SuperTwistingGains gains = levant_gains(d.lipschitz());
  EXPECT_DOUBLE_EQ(gains.k1, 1.5);
  EXPECT_DOUBLE_EQ(gains.k2, 1.1);
  const double rate = 1e5, T = 1.0 / rate;
  const SampledScalarTwisting system(gains, d, T);
  IntegratorOptions opts;
  opts.rtol = 1e-10;
  opts.atol = 1e-13;
  opts.max_steps = 10'000'000;
  const auto integrator = make_integrator("rk45", opts);
  const std::vector<double> times = {8.0, 9.0, 10.0};
  const SampledRunResult r =
      integrate_sampled(system, *integrator, 0.0, std::vector<double>{0.0, 0.0}, 10.0, times, {rate, 0});
  ASSERT_TRUE(r.status.ok()) << r.status.text();
  for (std::size_t i = 0; i < r.output.size(); ++i) {
    EXPECT_LT(std::abs(r.output.state(i)[0]), 20.0 * gains.k2 * T * T) << r.output.t[i];
    EXPECT_LT(std::abs(r.output.state(i)[1] + d(r.output.t[i])), 5.0 * gains.k2 * T) << r.output.t[i];
  }
}

// Event mode carries the twisting through its Zeno point (docs/event_mode.md §10): the
// crossings accumulate, the channel enters its second-order set within the majorant
// bound after a bounded number of crossings, and is held there to the end: x (= S) stays
// at 0 within 1e-9, the recorded v (there the value u that holds S_dot = 0) is -d within
// 1e-9, so x_dot = v + d too.
TEST(SuperTwistingScalar, EventModeCompletesSecondOrderSlidingWithinTheBound) {
  const Disturbance d;
  const SuperTwistingGains gains{8.0, 2.0};
  double q = 0.0;
  const double bound = convergence_bound(gains, d.lipschitz(), d(0.0), &q);
  const SwitchedScalarTwisting system(gains, d);
  std::vector<double> times;
  for (int i = 0; i <= 300; ++i) times.push_back(i * 0.01);
  for (const IntegratorInfo& info : integrator_registry()) {
    IntegratorOptions opts;
    opts.h = 1e-4;
    const auto integrator = info.make(opts);
    const SwitchedRunResult r = integrate_switched(system, *integrator, 0.0, std::vector<double>{0.0, 0.0}, 3.0, times);
    ASSERT_TRUE(r.status.ok()) << info.name << ": " << r.status.text();
    int crossings = 0;
    double entry = NAN, projection = NAN;
    for (const SwitchEvent& e : r.events) {
      if (e.kind == EventKind::kCross && std::isnan(entry)) ++crossings;
      if (e.kind == EventKind::kEnterSecondOrder && std::isnan(entry)) {
        entry = e.t;
        projection = e.projection;
      }
      EXPECT_NE(e.kind, EventKind::kLeaveSecondOrder) << info.name << " at " << e.t;  // |d'| = 1 < k2
    }
    ASSERT_FALSE(std::isnan(entry)) << info.name;
    RecordProperty(std::string(info.name) + "_entry_s", fmt::format("{:.3e}", entry));
    RecordProperty(std::string(info.name) + "_crossings", std::to_string(crossings));
    RecordProperty(std::string(info.name) + "_projection", fmt::format("{:.3e}", projection));
    EXPECT_GT(entry, 0.0) << info.name;
    EXPECT_LE(entry, bound) << info.name;
    EXPECT_LT(crossings, 100) << info.name;
    // The entry's projection: at most the twist the integrator cannot resolve, |S_dot| <=
    // (2 K e_S)^(1/2) with e_S = atol (S = x), K = k2, against v's tolerance rtol |v| + atol.
    const double resolvable = std::sqrt(2.0 * gains.k2 * opts.atol);
    EXPECT_LE(projection, resolvable / opts.atol) << info.name;
    double worst_x = 0.0, worst_v = 0.0;
    for (std::size_t i = 0; i < r.output.size(); ++i) {
      const double t = r.output.t[i], x = r.output.state(i)[0], v = r.output.state(i)[1];
      if (t <= entry) continue;
      worst_x = std::max(worst_x, std::abs(x));
      worst_v = std::max(worst_v, std::abs(v + d(t)));
      EXPECT_LE(std::abs(r.output_sw[i][0]), 1.0) << info.name << " at " << t;
      // On the set sw = -v_dot / k2 = d' / k2 (v = -d).
      EXPECT_NEAR(r.output_sw[i][0], d.a * d.w * std::cos(d.w * t) / gains.k2, 1e-3) << info.name << " at " << t;
    }
    RecordProperty(std::string(info.name) + "_max_x", fmt::format("{:.3e}", worst_x));
    RecordProperty(std::string(info.name) + "_max_x_dot", fmt::format("{:.3e}", worst_v));
    EXPECT_LE(worst_x, 1e-9) << info.name;
    EXPECT_LE(worst_v, 1e-9) << info.name;
  }
}

// The same with Levant's gains (k1 = 1.5, k2 = 1.1 for L = 1): outside the majorant bound's
// range, the twisting takes several turns (each shrinking |x_dot| at the crossings by a
// constant factor, the homogeneity of the algorithm) before the set is entered.
TEST(SuperTwistingScalar, EventModeWithLevantsGainsTwistsGeometricallyIntoTheSet) {
  const Disturbance d;
  const SuperTwistingGains gains = levant_gains(d.lipschitz());
  const SwitchedScalarTwisting system(gains, d);
  std::vector<double> times;
  for (int i = 0; i <= 1000; ++i) times.push_back(i * 0.01);
  for (const IntegratorInfo& info : integrator_registry()) {
    IntegratorOptions opts;
    opts.h = 1e-4;
    const auto integrator = info.make(opts);
    const SwitchedRunResult r = integrate_switched(system, *integrator, 0.0, std::vector<double>{0.0, 0.0}, 10.0, times);
    ASSERT_TRUE(r.status.ok()) << info.name << ": " << r.status.text();
    std::vector<double> crossings;
    double entry = NAN;
    for (const SwitchEvent& e : r.events) {
      if (e.kind == EventKind::kCross && std::isnan(entry)) crossings.push_back(e.t);
      if (e.kind == EventKind::kEnterSecondOrder && std::isnan(entry)) entry = e.t;
    }
    ASSERT_FALSE(std::isnan(entry)) << info.name;
    ASSERT_GE(crossings.size(), 4u) << info.name;
    // The half-turns shrink: each interval between crossings shorter than the one before.
    int shrinking = 0;
    for (std::size_t k = 2; k < crossings.size(); ++k)
      shrinking += crossings[k] - crossings[k - 1] < crossings[k - 1] - crossings[k - 2];
    RecordProperty(std::string(info.name) + "_entry_s", fmt::format("{:.3e}", entry));
    RecordProperty(std::string(info.name) + "_crossings", std::to_string(crossings.size()));
    EXPECT_GE(shrinking, static_cast<int>(crossings.size()) - 3) << info.name;
    EXPECT_LT(crossings.size(), 100u) << info.name;
    double worst_x = 0.0;
    for (std::size_t i = 0; i < r.output.size(); ++i)
      if (r.output.t[i] > entry) worst_x = std::max(worst_x, std::abs(r.output.state(i)[0]));
    EXPECT_LE(worst_x, 1e-9) << info.name;
  }
}

// The quadrotor's z and psi channels are the scalar problem (the controller cancels their
// model terms): with the paper's disturbance 2 sin t the integral states converge to -d.
TEST(SuperTwistingQuadrotor, IntegralStatesRejectTheDisturbance) {
  Scenario sc = paper_scenario(ReachingLaw::kSuperTwisting);
  sc.controller.switching = Switching::kSign;
  sc.controller.sample_rate = 1e4;
  sc.integrator = "rk45";
  sc.t_final = 8.0;
  const RunResult run = simulate(sc);
  ASSERT_TRUE(run.status.ok()) << run.status.text();
  const StateLayout layout = make_state_layout(sc);
  ASSERT_EQ(layout.v_offset, 16);
  EXPECT_EQ(run.aux_state.columns[4], "v_phi");
  EXPECT_EQ(run.aux_state.columns[9], "v_z");
  double worst = 0.0;
  for (std::size_t i = 0; i < run.t.size(); ++i) {
    if (run.t[i] < 4.0) continue;
    const double d = 2.0 * std::sin(run.t[i]);
    for (const int ch : {channel::kPsi, channel::kZ})
      worst = std::max(worst, std::abs(run.aux_state(i, 4 + static_cast<std::size_t>(ch)) + d));
  }
  EXPECT_LT(worst, 1e-2);
}

TEST(SuperTwistingQuadrotor, GainsTakeLevantsRuleWhereNotGiven) {
  Scenario sc = paper_scenario(ReachingLaw::kSuperTwisting);
  sc.controller.st_lipschitz = 4.0;
  sc.controller.st_k1 = {3.0, 0, 0, 0, 0, 0};
  sc.controller.st_k2 = {0, 0, 0, 0, 0, 7.0};
  const ClosedLoop loop(sc);
  EXPECT_EQ(loop.controller().super_twisting_gains(channel::kPhi).k1, 3.0);
  EXPECT_EQ(loop.controller().super_twisting_gains(channel::kPhi).k2, 1.1 * 4.0);
  EXPECT_EQ(loop.controller().super_twisting_gains(channel::kZ).k1, 1.5 * 2.0);
  EXPECT_EQ(loop.controller().super_twisting_gains(channel::kZ).k2, 7.0);
  // Paper default L = 2: k1 = 1.5 sqrt(2), k2 = 2.2.
  const ClosedLoop paper(paper_scenario(ReachingLaw::kSuperTwisting));
  EXPECT_DOUBLE_EQ(paper.controller().super_twisting_gains(channel::kPsi).k1, 1.5 * std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(paper.controller().super_twisting_gains(channel::kPsi).k2, 2.2);
}

// The paper scenario in event mode (docs/event_mode.md §10): psi starts on its second-order
// set (S_psi = S_psi_dot = 0 at t = 0), theta, phi and z reach theirs within 1.1 s; every
// integrator runs the 20 s with status ok, holds |S| <= 1e-9 on those sets over [10, 20] s,
// and the trajectories agree.
TEST(SuperTwistingQuadrotor, EventModeCarriesSecondOrderSlidingWithEveryIntegrator) {
  std::vector<RunResult> runs;
  for (const IntegratorInfo& info : integrator_registry()) {
    Scenario sc = paper_scenario(ReachingLaw::kSuperTwisting);
    sc.controller.switching = Switching::kSign;
    sc.controller.switching_mode = SwitchingMode::kEvent;
    sc.integrator = std::string(info.name);
    RunResult run = simulate(sc, {.record_steps = true});
    ASSERT_TRUE(run.status.ok()) << info.name << ": " << run.status.text();
    std::array<double, 6> entered{NAN, NAN, NAN, NAN, NAN, NAN};
    for (const SwitchEvent& e : run.events)
      if (e.kind == EventKind::kEnterSecondOrder && std::isnan(entered[e.surface])) entered[e.surface] = e.t;
    EXPECT_EQ(entered[channel::kPsi], 0.0) << info.name;
    for (const int ch : {channel::kPhi, channel::kTheta, channel::kZ}) EXPECT_LT(entered[ch], 1.1) << info.name << " " << ch;
    for (const int ch : {channel::kX, channel::kY}) EXPECT_TRUE(std::isnan(entered[ch])) << info.name;  // no authority
    const std::array<double, 6> sliding = sliding_time_fractions(run, Window{10.0, 20.0});
    double worst = 0.0;
    for (std::size_t i = 0; i < run.t.size(); ++i)
      if (run.t[i] >= 10.0)
        for (const int ch : {channel::kPhi, channel::kTheta, channel::kPsi, channel::kZ})
          if (sliding[ch] == 1.0) worst = std::max(worst, std::abs(run.surface(i, static_cast<std::size_t>(ch))));
    RecordProperty(std::string(info.name) + "_max_S_on_set", fmt::format("{:.3e}", worst));
    EXPECT_LE(worst, 1e-9) << info.name;
    // S_dot on the accepted steps, where the channels hold their sets over [10, 20] s.
    double worst_rate = 0.0;
    for (std::size_t i = 0; i < run.step_t.size(); ++i)
      if (run.step_t[i] >= 10.0)
        for (const int ch : {channel::kPsi, channel::kZ})
          worst_rate = std::max(worst_rate, std::abs(run.step_surface_rate(i, static_cast<std::size_t>(ch))));
    RecordProperty(std::string(info.name) + "_max_S_dot_on_set", fmt::format("{:.3e}", worst_rate));
    EXPECT_LE(worst_rate, 1e-9) << info.name;
    EXPECT_EQ(sliding[channel::kPsi], 1.0) << info.name;
    EXPECT_EQ(sliding[channel::kZ], 1.0) << info.name;
    runs.push_back(std::move(run));
  }
  // Agreement of the positions. Between the integrators at their defaults over the whole
  // run (measured at most 5.9e-4 m); with a tight reference (rk45, rtol 1e-10, atol 1e-12)
  // on [0, 7] s (measured at most 4.0e-4 m). Later the x and y limit cycles drift in phase
  // with the decisions at phi's exits (docs/event_mode.md §8), to 8e-3 m at t = 19.2 s.
  Scenario tight = paper_scenario(ReachingLaw::kSuperTwisting);
  tight.controller.switching = Switching::kSign;
  tight.controller.switching_mode = SwitchingMode::kEvent;
  tight.integrator = "rk45";
  tight.integrator_options.rtol = 1e-10;
  tight.integrator_options.atol = 1e-12;
  const RunResult reference = simulate(tight);
  ASSERT_TRUE(reference.status.ok()) << reference.status.text();
  const auto distance = [](const RunResult& a, const RunResult& b, double t_end) {
    double d = 0.0;
    for (std::size_t i = 0; i < a.t.size() && a.t[i] <= t_end; ++i)
      for (const std::size_t c : {6, 8, 10}) d = std::max(d, std::abs(a.state(i, c) - b.state(i, c)));
    return d;
  };
  for (std::size_t k = 0; k < runs.size(); ++k) {
    ASSERT_EQ(runs[k].t.size(), runs[0].t.size());
    const double between = distance(runs[k], runs[0], 20.0), early = distance(runs[k], reference, 7.0);
    RecordProperty("position_difference_to_first_" + std::to_string(k), fmt::format("{:.3e}", between));
    RecordProperty("position_difference_to_tight_0_7s_" + std::to_string(k), fmt::format("{:.3e}", early));
    EXPECT_LT(between, 1e-3) << k;
    EXPECT_LT(early, 1e-3) << k;
  }
}

}  // namespace
}  // namespace quadsim
