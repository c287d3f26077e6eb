// The super-twisting law (docs/model.md §4.6): on the scalar problem x' = u + d(t),
// |d'| <= L, with a known answer (finite-time convergence within the bound of the
// majorant-curve argument, and v -> -d), Levant's gain rule, the quadrotor's v states, and
// event mode stopping with ZENO at the second-order sliding set instead of hanging.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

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
  void surfaces(double, std::span<const double> x, std::span<double> S) const override { S[0] = x[0]; }
  void surface_rates(double, std::span<const double>, std::span<const double> dx, std::span<double> S_dot) const override {
    S_dot[0] = dx[0];
  }
  bool first_order_sliding(std::size_t) const override { return false; }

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

// Event mode follows first-order sliding only: at the second-order sliding set the run
// stops with ZENO (within the convergence bound), never hangs.
TEST(SuperTwistingScalar, EventModeStopsWithZenoAtTheSecondOrderSet) {
  const Disturbance d;
  const SuperTwistingGains gains{8.0, 2.0};
  double q = 0.0;
  const double bound = convergence_bound(gains, d.lipschitz(), d(0.0), &q);
  const SwitchedScalarTwisting system(gains, d);
  for (const IntegratorInfo& info : integrator_registry()) {
    IntegratorOptions opts;
    opts.h = 1e-4;
    const auto integrator = info.make(opts);
    const auto start = std::chrono::steady_clock::now();
    const SwitchedRunResult r =
        integrate_switched(system, *integrator, 0.0, std::vector<double>{0.0, 0.0}, 3.0, std::vector<double>{0.0, 3.0});
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(r.status.code, RunStatus::Code::kZeno) << info.name << ": " << r.status.text();
    EXPECT_NE(r.status.text().find("second-order sliding set"), std::string::npos) << r.status.text();
    EXPECT_GT(r.status.t_reached, 0.0) << info.name;
    EXPECT_LE(r.status.t_reached, bound) << info.name;
    EXPECT_LT(elapsed, 5.0) << info.name;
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

// The paper scenario starts on the psi surface with S_psi_dot = 0: event mode meets the
// second-order sliding set at once and stops with ZENO, quickly, for every integrator.
TEST(SuperTwistingQuadrotor, EventModeEndsQuicklyWithZeno) {
  for (const IntegratorInfo& info : integrator_registry()) {
    Scenario sc = paper_scenario(ReachingLaw::kSuperTwisting);
    sc.controller.switching = Switching::kSign;
    sc.controller.switching_mode = SwitchingMode::kEvent;
    sc.integrator = std::string(info.name);
    const auto start = std::chrono::steady_clock::now();
    const RunResult run = simulate(sc);
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(run.status.code, RunStatus::Code::kZeno) << info.name << ": " << run.status.text();
    EXPECT_NE(run.status.text().find("super_twisting"), std::string::npos) << run.status.text();
    EXPECT_LT(elapsed, 5.0) << info.name;
  }
}

}  // namespace
}  // namespace quadsim
