// The implicit discretisation of the sampled sign (docs/model.md §15.5): the closed-form
// solutions of the one-step inclusions against their definition and a direct root solve;
// scalar sampled problems whose answers are known in closed form (x_dot = u and x_dot =
// u + d, first-order and super-twisting); and on the paper scenario, what the scheme
// is for: chattering-free input at 100 Hz, and |S| at the samples falling as tau^2 when
// the controller's model is the plant.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "quadsim/analysis/metrics.hpp"
#include "quadsim/analysis/order_fit.hpp"
#include "quadsim/controllers/implicit_switching.hpp"
#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/sampled/sample_driver.hpp"
#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/integrators/registry.hpp"

namespace quadsim {
namespace {

double sgn(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

// zeta in Sgn(s): sign(s) for s != 0, anything in [-1, 1] at s = 0.
void expect_in_sgn(double zeta, double s, const std::string& where) {
  EXPECT_LE(std::abs(zeta), 1.0) << where;
  if (s != 0.0) {
    EXPECT_EQ(zeta, sgn(s)) << where;
  }
}

TEST(ImplicitSwitching, FirstOrderValueSolvesItsInclusion) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20000; ++i) {
    const double z = u(rng) * std::pow(10.0, 3.0 * u(rng));
    const double hq = i % 97 == 0 ? 0.0 : std::pow(10.0, 3.0 * u(rng));
    const double sw = implicit_sign(z, hq);
    const double s_next = z - hq * sw;
    const std::string where = fmt::format("z = {}, hq = {}", z, hq);
    expect_in_sgn(sw, std::abs(s_next) <= 1e-15 * std::abs(z) ? 0.0 : s_next, where);
    if (std::abs(z) <= hq) {
      EXPECT_NEAR(s_next, 0.0, 1e-15 * std::abs(z)) << where;
    }
  }
  EXPECT_EQ(implicit_sign(0.0, 0.0), 0.0);
  EXPECT_EQ(implicit_sign(-3.0, 0.0), -1.0);
  EXPECT_EQ(implicit_sign(0.5, 2.0), 0.25);
}

// The super-twisting inclusion s = z - a |s|^(1/2) zeta - b zeta, zeta in Sgn(s), against a
// bisection of g(s) = s + a |s|^(1/2) sign(s) + b sign(s) - z, strictly increasing on each
// side of 0 with a jump of 2b there: for |z| > b the root has the sign of z and lies in
// (0, |z|) in magnitude.
TEST(ImplicitSwitching, SuperTwistingClosedFormAgainstADirectRootSolve) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int interior = 0, outside = 0;
  for (int i = 0; i < 20000; ++i) {
    const double z = u(rng) * std::pow(10.0, 3.0 * u(rng));
    const double a = std::pow(10.0, 3.0 * u(rng) - 1.0);  // T k1
    const double b = std::pow(10.0, 4.0 * u(rng) - 2.0);  // T^2 k2
    const ImplicitTwist r = implicit_super_twisting(z, a, b);
    const std::string where = fmt::format("z = {}, a = {}, b = {}", z, a, b);
    if (std::abs(z) <= b) {
      ++interior;
      EXPECT_EQ(r.s_next, 0.0) << where;
      EXPECT_NEAR(r.zeta * b, z, 1e-15 * std::abs(z)) << where;
      expect_in_sgn(r.zeta, 0.0, where);
      continue;
    }
    ++outside;
    double lo = 0.0, hi = std::abs(z);  // magnitude of the root
    const double s = sgn(z);
    const auto g = [&](double m) { return m + a * std::sqrt(m) + b - std::abs(z); };
    for (int it = 0; it < 200 && hi - lo > 1e-300; ++it) {
      const double mid = 0.5 * (lo + hi);
      (g(mid) > 0.0 ? hi : lo) = mid;
    }
    const double root = s * 0.5 * (lo + hi);
    EXPECT_EQ(r.zeta, s) << where;
    EXPECT_NEAR(r.s_next, root, 1e-12 * std::abs(root) + 1e-300) << where;
    // and the inclusion itself, to a few units of round-off of its terms
    const double root_term = a * std::sqrt(std::abs(r.s_next));
    EXPECT_NEAR(r.s_next, z - root_term * r.zeta - b * r.zeta, 8e-16 * (std::abs(z) + b + root_term)) << where;
  }
  EXPECT_GT(interior, 1000);
  EXPECT_GT(outside, 1000);
}

// x_dot = u + d(t), u = -K sw held over each period T, sw from the one-sample prediction
// S_(k+1) = x_k - T K sw (the controller knows x_dot = u; d is its model error).
class ScalarFirstOrder final : public SampledSystem {
 public:
  ScalarFirstOrder(double gain, double period, double d_amplitude, bool implicit)
      : K_(gain), T_(period), D_(d_amplitude), implicit_(implicit) {}
  std::size_t dimension() const override { return 1; }
  std::size_t held_count() const override { return 1; }
  std::vector<std::size_t> discrete_states() const override { return {}; }
  void rhs(double t, std::span<const double>, std::span<const double> held, std::span<double> dx) const override {
    dx[0] = held[0] + disturbance(t);
  }
  void sample(double, std::span<const double> x, std::span<double> held, std::span<double> next) const override {
    held[0] = -K_ * (implicit_ ? implicit_sign(x[0], T_ * K_) : sgn(x[0]));
    next[0] = x[0];
  }
  double disturbance(double t) const { return D_ * std::sin(3.0 * t + 0.4); }

 private:
  double K_, T_, D_;
  bool implicit_;
};

std::vector<double> sample_instants(double rate, int n) {
  std::vector<double> t;
  for (int k = 0; k < n; ++k) t.push_back(k / rate);
  return t;
}

// Without d: |x_k| > T K loses T K per sample, so x reaches 0 at sample ceil(x0 / (T K))
// (51 for x0 = 1.005, K = 2, T = 0.01) and is 0 from then on: the implicit value is
// x_k / (T K), exactly what one sample can remove. The explicit sign chatters by T K.
TEST(ImplicitScalar, FirstOrderReachesZeroAtTheComputedSampleAndStaysThere) {
  const double K = 2.0, rate = 100.0, T = 1.0 / rate, x0 = 1.005;
  const int reach = static_cast<int>(std::ceil(x0 / (T * K)));
  ASSERT_EQ(reach, 51);
  for (const IntegratorInfo& info : integrator_registry()) {
    IntegratorOptions opts;
    opts.h = 3e-3;
    for (const bool implicit : {true, false}) {
      const ScalarFirstOrder system(K, T, 0.0, implicit);
      const auto integrator = info.make(opts);
      const SampledRunResult r = integrate_sampled(system, *integrator, 0.0, std::vector<double>{x0}, 2.0,
                                                   sample_instants(rate, 201), {rate, 0});
      ASSERT_TRUE(r.status.ok()) << info.name;
      double after = 0.0;
      for (int k = 0; k <= 200; ++k) {
        const double x = r.output.state(static_cast<std::size_t>(k))[0];
        if (k < reach) {
          EXPECT_GT(x, 0.0) << info.name << " sample " << k;
        } else {
          after = std::max(after, std::abs(x));
        }
      }
      if (implicit) {
        EXPECT_LE(after, 1e-14) << info.name;
      } else {
        EXPECT_GT(after, 0.5 * T * K) << info.name;  // the explicit sign's limit cycle
      }
    }
  }
}

// With |d| <= D < K the decrease per sample is at least T (K - D) until |x| <= T K; from
// then on the implicit value removes x_k exactly and x_(k+1) is the integral of d over
// the sample: |x| <= T D, whatever K. The explicit sign stays in a band of width T K.
TEST(ImplicitScalar, FirstOrderStaysWithinOneSampleOfTheDisturbance) {
  const double K = 2.0, D = 0.5, rate = 100.0, T = 1.0 / rate, x0 = -0.8;
  const int reach = static_cast<int>(std::ceil(std::abs(x0) / (T * (K - D))));
  IntegratorOptions opts;
  opts.rtol = 1e-11;
  opts.atol = 1e-13;
  double band[2] = {0.0, 0.0};
  for (const bool implicit : {true, false}) {
    const ScalarFirstOrder system(K, T, D, implicit);
    const auto integrator = make_integrator("rk45", opts);
    const SampledRunResult r = integrate_sampled(system, *integrator, 0.0, std::vector<double>{x0}, 5.0,
                                                 sample_instants(rate, 501), {rate, 0});
    ASSERT_TRUE(r.status.ok());
    for (int k = reach; k <= 500; ++k) band[implicit] = std::max(band[implicit], std::abs(r.output.state(k)[0]));
  }
  EXPECT_LE(band[1], T * D * (1.0 + 1e-8));  // measured 5.0e-3 = T D at the disturbance's peaks
  EXPECT_GT(band[1], 0.9 * T * D);
  EXPECT_GT(band[0], 3.0 * band[1]);
}

// Super-twisting on x_dot = u + d with d constant, as the engine computes it (docs/model.md
// §15.5): the linear part -k x_k explicit, the prediction z = (1 - T k) x_k (the integral
// taken for the estimate of -d, so it adds no drift), u_k = -k x_k - (k1 |S_(k+1)|^(1/2) +
// T k2) zeta + v_k, v_(k+1) = v_k - T k2 zeta. Inside |z| <= T^2 k2, x_(k+1) = T e_k with
// e = v + d, and x_(k+2) = x_(k+1) - (1 - T k) x_k: roots of modulus (1 - T k)^(1/2) < 1,
// so x and e fall geometrically to 0 and v holds -d exactly.
class ScalarTwisting final : public SampledSystem {
 public:
  ScalarTwisting(double k1, double k2, double k, double period, double d)
      : k1_(k1), k2_(k2), k_(k), T_(period), d_(d) {}
  std::size_t dimension() const override { return 2; }
  std::size_t held_count() const override { return 1; }
  std::vector<std::size_t> discrete_states() const override { return {1}; }
  void rhs(double, std::span<const double>, std::span<const double> held, std::span<double> dx) const override {
    dx[0] = held[0] + d_;
    dx[1] = 0.0;
  }
  void sample(double, std::span<const double> x, std::span<double> held, std::span<double> next) const override {
    const ImplicitTwist r = implicit_super_twisting((1.0 - T_ * k_) * x[0], T_ * k1_, T_ * T_ * k2_);
    held[0] = -k_ * x[0] - (k1_ * std::sqrt(std::abs(r.s_next)) + T_ * k2_) * r.zeta + x[1];
    next[0] = x[0];
    next[1] = x[1] - T_ * k2_ * r.zeta;
  }

 private:
  double k1_, k2_, k_, T_, d_;
};

TEST(ImplicitScalar, SuperTwistingConvergesGeometricallyAndItsIntegralHoldsMinusD) {
  const double k1 = 1.5 * std::sqrt(2.0), k2 = 1.1 * 2.0, k = 10.0, d = 0.8;  // Levant's rule for L = 2
  for (const double rate : {100.0, 1000.0}) {
    const double T = 1.0 / rate;
    const ScalarTwisting system(k1, k2, k, T, d);
    IntegratorOptions opts;
    opts.rtol = 1e-12;
    opts.atol = 1e-15;
    const auto integrator = make_integrator("rk45", opts);
    const int n = static_cast<int>(20.0 * rate) + 1;
    const SampledRunResult r = integrate_sampled(system, *integrator, 0.0, std::vector<double>{0.7, 0.0}, 20.0,
                                                 sample_instants(rate, n), {rate, 0});
    ASSERT_TRUE(r.status.ok());
    double x_late = 0.0, e_late = 0.0;
    for (int k_sample = n / 2; k_sample < n; ++k_sample) {
      const auto x = r.output.state(static_cast<std::size_t>(k_sample));
      x_late = std::max(x_late, std::abs(x[0]));
      e_late = std::max(e_late, std::abs(x[1] + d));
    }
    RecordProperty(fmt::format("max_abs_x_10_20s_{}Hz", rate), fmt::format("{:.3e}", x_late));
    RecordProperty(fmt::format("max_abs_v_plus_d_10_20s_{}Hz", rate), fmt::format("{:.3e}", e_late));
    EXPECT_LT(x_late, 1e-12) << rate << " Hz";
    EXPECT_LT(e_late, 1e-10) << rate << " Hz";
  }
}

// ---- the paper scenario ------------------------------------------------------------------

Scenario paper_sampled(ReachingLaw law, double rate, Discretization d) {
  Scenario sc = paper_scenario(law);
  sc.controller.switching = Switching::kSign;
  sc.controller.sample_rate = rate;
  sc.controller.discretization = d;
  sc.integrator = "rk45";
  return sc;
}

// The implicit nominal law at 100 Hz: the total variation of U1 on the accepted steps
// within 2x the event-mode value (the exact continuous-time sign), where the explicit
// scheme's is 60x it; max |S_z| on [10, 20] s no larger than the explicit scheme's.
TEST(ImplicitQuadrotor, NominalAt100HzIsChatteringFree) {
  const Window w{10.0, 20.0};
  Scenario event = paper_scenario();
  event.controller.switching = Switching::kSign;
  event.controller.switching_mode = SwitchingMode::kEvent;
  const RunResult exact = simulate(event, {.record_steps = true});
  ASSERT_TRUE(exact.status.ok()) << exact.status.text();
  const double tv_exact = chattering_metrics(exact, w).accepted_steps->control_total_variation_per_s[0];
  double tv[2], s_z[2];
  for (const Discretization d : {Discretization::kExplicit, Discretization::kImplicit}) {
    const RunResult run = simulate(paper_sampled(ReachingLaw::kNominal, 100.0, d), {.record_steps = true});
    ASSERT_TRUE(run.status.ok()) << run.status.text();
    const int i = static_cast<int>(d);
    tv[i] = chattering_metrics(run, w).accepted_steps->control_total_variation_per_s[0];
    s_z[i] = 0.0;
    for (std::size_t r = 0; r < run.step_t.size(); ++r)
      if (run.step_t[r] >= w.t_a) s_z[i] = std::max(s_z[i], std::abs(run.step_surface(r, channel::kZ)));
  }
  RecordProperty("tv_U1_event", std::to_string(tv_exact));
  RecordProperty("tv_U1_explicit", std::to_string(tv[0]));
  RecordProperty("tv_U1_implicit", std::to_string(tv[1]));
  RecordProperty("max_S_z_explicit", std::to_string(s_z[0]));
  RecordProperty("max_S_z_implicit", std::to_string(s_z[1]));
  EXPECT_LE(tv[1], 2.0 * tv_exact) << "event " << tv_exact << ", explicit " << tv[0];
  EXPECT_GT(tv[0], 20.0 * tv_exact);
  EXPECT_LE(s_z[1], s_z[0]) << "explicit " << s_z[0];
}

// Without disturbance, with the ideal actuator and no uncertainty (the controller's model
// is the plant for z and psi, docs/model.md §15.5), |S| at the samples is the one-step
// prediction error: max |S_z| and |S_psi| on [10, 20] s fall as tau^2 with the implicit
// scheme, as tau with the explicit one.
TEST(ImplicitQuadrotor, SurfaceFallsAsTauSquaredWhenTheModelIsThePlant) {
  std::vector<double> taus, amplitude[2][2];  // [discretisation][z, psi]
  for (const double rate : {100.0, 300.0, 1000.0}) {
    taus.push_back(1.0 / rate);
    for (const Discretization d : {Discretization::kExplicit, Discretization::kImplicit}) {
      Scenario sc = paper_sampled(ReachingLaw::kNominal, rate, d);
      set_key(sc, "disturbance.all.kind", std::string("none"));
      sc.integrator_options.rtol = 1e-10;
      sc.integrator_options.atol = 1e-12;
      const RunResult run = simulate(sc, {.record_steps = true});
      ASSERT_TRUE(run.status.ok()) << run.status.text();
      double m[2] = {0.0, 0.0};
      for (std::size_t r = 0; r < run.step_t.size(); ++r) {
        if (run.step_t[r] < 10.0) continue;
        m[0] = std::max(m[0], std::abs(run.step_surface(r, channel::kZ)));
        m[1] = std::max(m[1], std::abs(run.step_surface(r, channel::kPsi)));
      }
      for (int c = 0; c < 2; ++c) amplitude[static_cast<int>(d)][c].push_back(m[c]);
    }
  }
  const OrderFit explicit_z = fit_order(taus, amplitude[0][0]), implicit_z = fit_order(taus, amplitude[1][0]);
  RecordProperty("order_S_z_explicit", std::to_string(explicit_z.order));
  RecordProperty("order_S_z_implicit", std::to_string(implicit_z.order));
  EXPECT_NEAR(explicit_z.order, 1.0, 0.15);
  EXPECT_NEAR(implicit_z.order, 2.0, 0.2) << amplitude[1][0][0] << ", " << amplitude[1][0][1] << ", "
                                          << amplitude[1][0][2];
  for (std::size_t i = 0; i < taus.size(); ++i) EXPECT_LT(amplitude[1][0][i], amplitude[0][0][i]);
  // psi starts on its surface with a constant yaw reference: what moves it is the change
  // of the cancelled terms (a7 phi_dot theta_dot, friction) over the sample, O(T^2) too.
  const OrderFit explicit_psi = fit_order(taus, amplitude[0][1]), implicit_psi = fit_order(taus, amplitude[1][1]);
  RecordProperty("order_S_psi_explicit", std::to_string(explicit_psi.order));
  RecordProperty("order_S_psi_implicit", std::to_string(implicit_psi.order));
  EXPECT_NEAR(implicit_psi.order, 2.0, 0.2) << amplitude[1][1][0] << ", " << amplitude[1][1][1] << ", "
                                            << amplitude[1][1][2];
  for (std::size_t i = 0; i < taus.size(); ++i) EXPECT_LT(amplitude[1][1][i], amplitude[0][1][i]) << taus[i];
  for (int d = 0; d < 2; ++d)
    for (int c = 0; c < 2; ++c)
      for (std::size_t i = 0; i < taus.size(); ++i)
        RecordProperty(fmt::format("S_{}_{}_{}", c == 0 ? "z" : "psi", d == 0 ? "explicit" : "implicit", i),
                       fmt::format("{:.3e}", amplitude[d][c][i]));
}

TEST(ImplicitQuadrotor, ConfigurationErrorsNameTheKey) {
  const auto message = [](Scenario sc) {
    try {
      validate(sc);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Scenario sc = paper_sampled(ReachingLaw::kNominal, 100.0, Discretization::kImplicit);
  EXPECT_EQ(message(sc), "");
  Scenario continuous = sc;
  continuous.controller.sample_rate = 0.0;
  EXPECT_NE(message(continuous).find("expected controller.sample_rate > 0"), std::string::npos);
  Scenario tanh = sc;
  tanh.controller.switching = Switching::kTanh;
  EXPECT_NE(message(tanh).find("controller.switching = \"tanh\" is single-valued"), std::string::npos);
  Scenario delayed = sc;
  delayed.controller.delay_samples = 1;
  EXPECT_NE(message(delayed).find("controller.delay_samples = 1"), std::string::npos);
  set_key(sc, "controller.discretization", std::string("implicit"));
  EXPECT_EQ(sc.controller.discretization, Discretization::kImplicit);
}

}  // namespace
}  // namespace quadsim
