// The sampled-data controller (docs/model.md §15): the driver on scalar problems with
// closed-form answers, the exact zero-order-hold command filter, sample counts for every
// integrator and output grid, the held control on the accepted steps, convergence to
// the continuous controller as the sample rate grows, the delay, and the wall-time budget.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include "quadsim/analysis/order_fit.hpp"
#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/sampled/sample_driver.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/integrators/registry.hpp"

namespace quadsim {
namespace {

// x' = u with u_k = -a (x(t_k) + c_k) held, and an integral state c_(k+1) = c_k + T x(t_k).
// Between samples x is linear in t, so every integrator is exact: the samples follow
// x_(k+1) = x_k + T u_k, the recursion computed below.
class HeldIntegrator final : public SampledSystem {
 public:
  HeldIntegrator(double gain, double period) : a_(gain), period_(period) {}
  std::size_t dimension() const override { return 2; }
  std::size_t held_count() const override { return 1; }
  std::vector<std::size_t> discrete_states() const override { return {1}; }
  void rhs(double, std::span<const double>, std::span<const double> held, std::span<double> dx) const override {
    dx[0] = held[0];
    dx[1] = 0.0;
  }
  void sample(double, std::span<const double> x, std::span<double> held, std::span<double> next) const override {
    held[0] = -a_ * (x[0] + x[1]);
    next[1] = x[1] + period_ * x[0];
  }

 private:
  double a_, period_;
};

// The recursion of HeldIntegrator with the output delayed by `delay` samples (the first
// value held until its successor is out).
std::vector<double> held_integrator_samples(double a, double T, int delay, int n, double x0) {
  std::vector<double> x = {x0};
  double c = 0.0, previous = 0.0;
  for (int k = 0; k + 1 < n; ++k) {
    const double u = -a * (x[k] + c);
    const double applied = (delay == 1 && k > 0) ? previous : u;
    previous = u;
    c += T * x[k];
    x.push_back(x[k] + T * applied);
  }
  return x;
}

TEST(SampledDriver, ZeroOrderHoldAndDelayMatchTheRecursion) {
  const double rate = 50.0, T = 1.0 / rate;
  const HeldIntegrator system(3.0, T);
  for (const IntegratorInfo& info : integrator_registry()) {
    for (const int delay : {0, 1}) {
      IntegratorOptions opts;
      opts.h = 7e-3;  // rk4: steps that do not divide the period
      const auto integrator = info.make(opts);
      std::vector<double> times;  // the sample instants themselves
      for (int k = 0; k <= 50; ++k) times.push_back(k * T);
      const SampledRunResult r = integrate_sampled(system, *integrator, 0.0, std::vector<double>{1.0, 0.0}, 1.0,
                                                   times, {rate, delay});
      ASSERT_TRUE(r.status.ok()) << info.name << ": " << r.status.text();
      EXPECT_EQ(r.samples, 51) << info.name;
      const std::vector<double> expected = held_integrator_samples(3.0, T, delay, 51, 1.0);
      ASSERT_EQ(r.output.size(), expected.size());
      for (std::size_t k = 0; k < expected.size(); ++k)
        EXPECT_NEAR(r.output.state(k)[0], expected[k], 1e-12) << info.name << " delay " << delay << " sample " << k;
    }
  }
}

TEST(SampledDriver, SampleInstantsAreCountedFromTheirIndex) {
  EXPECT_EQ(sample_count(0.0, 20.0, 100.0), 2001);
  EXPECT_EQ(sample_count(0.0, 20.0, 1.0 / 3e-3), 6667);  // floor(6666.67) + 1
  EXPECT_EQ(sample_count(0.0, 0.29, 100.0), 30);          // 0.29 * 100 = 28.999999999999996 in doubles
  EXPECT_EQ(sample_count(0.0, 0.5, 3.0), 2);
  EXPECT_EQ(sample_time(0.0, 20.0, 1e4, 123457), 123457 / 1e4);
  EXPECT_EQ(sample_time(0.0, 0.29, 100.0, 29), 0.29);  // clipped to the end
}

// x' = 1.
class Ramp final : public OdeSystem {
 public:
  std::size_t dimension() const override { return 1; }
  void rhs(double, std::span<const double>, std::span<double> dx) const override { dx[0] = 1.0; }
};

// Segments between samples are short and end where the step estimate nearly lands:
// rk45 must end on t_end without a step of a few ulps, also when h_max divides the
// segment (the references of the chattering study).
TEST(SampledDriver, Rk45EndsOnShortSegments) {
  const Ramp ramp;
  struct Case {
    double t0, t_end, h_initial, h_max;
  };
  for (const Case c : {Case{0.0, 1e-4, 1e-4 * (1 - 1e-15), 0.0}, Case{0.3, 0.3 + 1e-4, 0.0, 2.5e-5},
                       Case{12.0, 12.0 + 1e-4, 0.0, 1e-4 / 3.0}}) {
    IntegratorOptions opts;
    opts.h_initial = c.h_initial;
    opts.h_max = c.h_max;
    opts.deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);  // a loop would end here
    const IntegrationResult r = make_integrator("rk45", opts)->integrate(ramp, c.t0, std::vector<double>{0.0}, c.t_end, {});
    EXPECT_EQ(r.t_stop, c.t_end);
    EXPECT_NEAR(r.x_stop[0], c.t_end - c.t0, 8 * std::numeric_limits<double>::epsilon() * c.t_end);
    EXPECT_LE(r.stats.steps, c.h_max > 0.0 ? 5 : 1) << c.t0;
  }
}

// A short paper-scenario run under the sampled controller with `sign`.
Scenario sampled_scenario(double rate, const std::string& integrator, double t_final, double output_dt) {
  Scenario sc = paper_scenario();
  sc.controller.switching = Switching::kSign;
  sc.controller.sample_rate = rate;
  sc.integrator = integrator;
  sc.t_final = t_final;
  sc.output_dt = output_dt;
  return sc;
}

// Every sample instant t_k = k / f_s in [0, T] is taken once (floor(T f_s) + 1 of them) and
// appears in the accepted-step recording as the end of one hold interval and the start of
// the next; the recorded control is constant within each interval, whatever the integrator
// (rk4 steps longer or shorter than the period) and output grid.
TEST(SampledController, EverySampleOnceAndTheControlHeldBetween) {
  struct Grid {
    double rate, t_final, output_dt;
  };
  for (const Grid g : {Grid{250.0, 0.5, 0.01}, Grid{1000.0 / 3.0, 0.37, 0.007}, Grid{100.0, 0.29, 0.1}}) {
    for (const IntegratorInfo& info : integrator_registry()) {
      for (const double h : {1e-3, 5e-3}) {
        if (info.adaptive && h != 1e-3) continue;
        Scenario sc = sampled_scenario(g.rate, std::string(info.name), g.t_final, g.output_dt);
        sc.integrator_options.h = h;
        const RunResult run = simulate(sc, {.record_steps = true});
        const std::string where = fmt::format("{} h {} at {} Hz over {} s", info.name, h, g.rate, g.t_final);
        ASSERT_TRUE(run.status.ok()) << where << ": " << run.status.text();
        const long expected = static_cast<long>(std::floor(g.t_final * g.rate + 1e-9)) + 1;
        EXPECT_EQ(run.samples, expected) << where;
        EXPECT_EQ(run.t, output_grid(g.t_final, g.output_dt)) << where;
        // The rows at each sample instant: one at t = 0, two (end and start of an interval)
        // at every later one.
        std::vector<int> rows_at(static_cast<std::size_t>(expected), 0);
        long interval = 0;  // hold interval of the current row
        std::size_t first_row = 0;
        for (std::size_t i = 0; i < run.step_t.size(); ++i) {
          const double t = run.step_t[i];
          const long k = static_cast<long>(std::floor(t * g.rate * (1 + 1e-12)));
          const bool at_instant = k < expected && t == sample_time(0.0, g.t_final, g.rate, k);
          if (at_instant) ++rows_at[k];
          // A row at an instant opens interval k when it is the second row there (or t = 0).
          if (at_instant && (k == 0 || (i > 0 && run.step_t[i - 1] == t))) {
            interval = k;
            first_row = i;
          }
          ASSERT_GE(t, sample_time(0.0, g.t_final, g.rate, interval)) << where;
          for (std::size_t c = 0; c < 4; ++c)
            ASSERT_EQ(run.step_control(i, c), run.step_control(first_row, c))
                << where << ": U" << c + 1 << " at t = " << t << " in the interval from sample " << interval;
        }
        for (long k = 0; k < expected; ++k) ASSERT_EQ(rows_at[k], k == 0 ? 1 : 2) << where << ": sample " << k;
        // The grid's control at t is the one held from the last sample <= t.
        for (std::size_t i = 0; i < run.t.size(); ++i) {
          const auto it = std::upper_bound(run.step_t.begin(), run.step_t.end(), run.t[i]);
          const std::size_t row = static_cast<std::size_t>(it - run.step_t.begin()) - 1;
          EXPECT_EQ(run.control(i, 0), run.step_control(row, 0)) << where << " at t = " << run.t[i];
        }
      }
    }
  }
}

// The ZOH discretisation of the command filter against the filter's closed-form step
// responses: critically damped, r (1 - (1 + wn t) e^(-wn t)), and underdamped.
TEST(CommandFilterZoh, MatchesTheContinuousFilterUnderAHeldInput) {
  const double wn = 20.0, T = 1e-3, r = 0.3;
  const CommandFilterZoh critical(wn, 1.0, T);
  CommandFilterState f;
  for (int k = 1; k <= 200; ++k) {
    f = critical.step(f, r, -r);
    const double t = k * T;
    EXPECT_NEAR(f.phi_f, r * (1.0 - (1.0 + wn * t) * std::exp(-wn * t)), 1e-14) << t;
    EXPECT_NEAR(f.phi_f_dot, r * wn * wn * t * std::exp(-wn * t), 1e-12) << t;
    EXPECT_NEAR(f.theta_f, -f.phi_f, 1e-15);
  }
  const double zeta = 0.3, wd = wn * std::sqrt(1.0 - zeta * zeta);
  const CommandFilterZoh under(wn, zeta, T);
  f = {};
  for (int k = 1; k <= 300; ++k) {
    f = under.step(f, r, 0.0);
    const double t = k * T, e = std::exp(-zeta * wn * t);
    EXPECT_NEAR(f.phi_f, r * (1.0 - e * (std::cos(wd * t) + zeta * wn / wd * std::sin(wd * t))), 1e-13) << t;
    EXPECT_NEAR(f.phi_f_dot, r * e * wn * wn / wd * std::sin(wd * t), 1e-11) << t;
  }
}

// As f_s grows the sampled controller tends to the continuous one, the difference falling
// as 1/f_s (zero-order hold and forward Euler are first order). A smooth switching function
// (tanh, eps = 0.05), so that the continuous limit is a smooth ODE; both with rk45 at
// rtol 1e-10, far below the differences measured.
TEST(SampledController, ConvergesToTheContinuousControllerAsOneOverTheRate) {
  for (const ReachingLaw law : {ReachingLaw::kNominal, ReachingLaw::kAdaptiveIntegral, ReachingLaw::kSuperTwisting}) {
    for (const ActuatorKind actuator : {ActuatorKind::kIdeal, ActuatorKind::kDcMotor}) {
      if (actuator == ActuatorKind::kDcMotor && law != ReachingLaw::kNominal) continue;
      Scenario sc = paper_scenario(law);
      sc.controller.epsilon = 0.05;
      sc.actuator.kind = actuator;
      sc.t_final = 1.0;
      sc.integrator = "rk45";
      sc.integrator_options.rtol = 1e-10;
      sc.integrator_options.atol = 1e-12;
      const RunResult continuous = simulate(sc);
      ASSERT_TRUE(continuous.status.ok());
      std::vector<double> periods, differences;
      for (const double rate : {1e3, 1e4, 1e5}) {
        Scenario s = sc;
        s.controller.sample_rate = rate;
        const RunResult sampled = simulate(s);
        ASSERT_TRUE(sampled.status.ok()) << sampled.status.text();
        double diff = 0.0;
        for (std::size_t i = 0; i < sampled.t.size(); ++i)
          for (std::size_t c = 0; c < 12; c += 2) diff = std::max(diff, std::abs(sampled.state(i, c) - continuous.state(i, c)));
        periods.push_back(1.0 / rate);
        differences.push_back(diff);
      }
      const OrderFit fit = fit_order(periods, differences);
      RecordProperty(std::string(kReachingLawNames[static_cast<int>(law)]) + "_order", std::to_string(fit.order));
      EXPECT_NEAR(fit.order, 1.0, 0.1) << kReachingLawNames[static_cast<int>(law)] << ": differences " << differences[0]
                                       << ", " << differences[1] << ", " << differences[2];
      EXPECT_LT(differences.back(), 2e-4);  // measured 2.0e-5 (nominal) .. 1.3e-4 (dc_motor) at 100 kHz
    }
  }
}

// With the delay, the control acting on [t_k, t_(k+1)) is the one computed at t_(k-1):
// the controls recorded at the sample instants are the undelayed sequence shifted by one,
// as long as the two runs have not yet drifted apart (a delay changes the trajectory).
TEST(SampledController, DelayAppliesEachControlOneSampleLate) {
  Scenario sc = sampled_scenario(200.0, "rk45", 0.1, 0.005);
  sc.controller.switching = Switching::kTanh;
  const RunResult undelayed = simulate(sc, {.record_steps = true});
  sc.controller.delay_samples = 1;
  const RunResult delayed = simulate(sc, {.record_steps = true});
  ASSERT_TRUE(delayed.status.ok());
  EXPECT_EQ(delayed.samples, 21);
  // Sample 0 holds its own value, sample 1 still the value of sample 0. The last row at a
  // sample instant holds the value from that instant on.
  const auto at = [](const RunResult& r, double t) {
    const auto last = std::find(r.step_t.rbegin(), r.step_t.rend(), t);
    EXPECT_NE(last, r.step_t.rend()) << t;
    return static_cast<std::size_t>(r.step_t.rend() - last) - 1;
  };
  for (std::size_t c = 0; c < 4; ++c) {
    EXPECT_EQ(delayed.step_control(at(delayed, 0.0), c), undelayed.step_control(at(undelayed, 0.0), c));
    EXPECT_EQ(delayed.step_control(at(delayed, 1.0 / 200.0), c), undelayed.step_control(at(undelayed, 0.0), c));
  }
  // Sample 2 acts with the value computed at sample 1, from the delayed run's own state:
  // different from the undelayed run's sample-2 value.
  EXPECT_NE(delayed.step_control(at(delayed, 2.0 / 200.0), 1), undelayed.step_control(at(undelayed, 2.0 / 200.0), 1));
}

TEST(SampledController, InvalidCombinationsAreConfigErrors) {
  Scenario sc = sampled_scenario(100.0, "rk45", 1.0, 0.01);
  sc.controller.switching_mode = SwitchingMode::kEvent;
  EXPECT_THROW(simulate(sc), ConfigError);
  sc = paper_scenario();
  sc.controller.delay_samples = 1;  // without sampling
  EXPECT_THROW(simulate(sc), ConfigError);
  sc.controller.sample_rate = 100.0;
  sc.controller.delay_samples = 2;
  EXPECT_THROW(simulate(sc), ConfigError);
  sc.controller.delay_samples = 0;
  sc.controller.sample_rate = -1.0;
  EXPECT_THROW(simulate(sc), ConfigError);
}

// A hopeless run (the ideal sign inside an adaptive integrator's RHS) ends at its wall-time
// budget with status TIME_BUDGET and what it reached; so does a sampled run.
TEST(WallTimeBudget, EndsAHopelessRunWithItsStatus) {
  Scenario sc = paper_scenario();
  sc.controller.switching = Switching::kSign;
  for (const bool sampled : {false, true}) {
    Scenario s = sc;
    if (sampled) s.controller.sample_rate = 1e5;
    const auto start = std::chrono::steady_clock::now();
    const RunResult run = simulate(s, {.record_steps = false, .wall_time_budget_s = 0.2});
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(run.status.code, RunStatus::Code::kTimeBudget) << run.status.text();
    EXPECT_EQ(status_name(run.status.code), "TIME_BUDGET");
    EXPECT_LT(run.status.t_reached, s.t_final);
    EXPECT_GT(run.stats.steps, 0);
    EXPECT_LT(elapsed, 3.0);
  }
}

// Collects the chunks simulate() hands to a sink.
class CollectingSink final : public RunSink {
 public:
  void begin(const RunResult& layout) override { all = layout; }
  void append(const RunResult& chunk) override {
    ++chunks;
    all.t.insert(all.t.end(), chunk.t.begin(), chunk.t.end());
    all.step_t.insert(all.step_t.end(), chunk.step_t.begin(), chunk.step_t.end());
    for (auto [to, from] : {std::pair{&all.state, &chunk.state}, {&all.aux_state, &chunk.aux_state},
                            {&all.control, &chunk.control}, {&all.step_control, &chunk.step_control},
                            {&all.step_surface, &chunk.step_surface}, {&all.step_surface_rate, &chunk.step_surface_rate}})
      to->data.insert(to->data.end(), from->data.begin(), from->data.end());
  }
  RunResult all;
  int chunks = 0;
};

// A streamed sampled run (records handed on in chunks as they are made) holds exactly the
// rows of the same run recorded whole, and the kept window its part of them.
TEST(SampledController, StreamedRunHoldsTheSameRows) {
  const Scenario sc = sampled_scenario(250.0, "rk45", 0.3, 0.01);
  const RunResult whole = simulate(sc, {.record_steps = true});
  ASSERT_TRUE(whole.status.ok());
  CollectingSink sink;
  RunOptions streamed{.record_steps = true};
  streamed.sink = &sink;
  streamed.chunk_rows = 7;
  streamed.keep_from = 0.1;
  streamed.keep_to = 0.2;
  const RunResult kept = simulate(sc, streamed);
  EXPECT_GT(sink.chunks, 10);
  EXPECT_EQ(sink.all.t, whole.t);
  EXPECT_EQ(sink.all.state.data, whole.state.data);
  EXPECT_EQ(sink.all.aux_state.data, whole.aux_state.data);
  EXPECT_EQ(sink.all.control.data, whole.control.data);
  EXPECT_EQ(sink.all.step_t, whole.step_t);
  EXPECT_EQ(sink.all.step_control.data, whole.step_control.data);
  EXPECT_EQ(sink.all.step_surface_rate.data, whole.step_surface_rate.data);
  EXPECT_EQ(kept.samples, whole.samples);
  // The window's rows, and the run's last row (where it ended).
  ASSERT_GE(kept.t.size(), 2u);
  EXPECT_GE(kept.t.front(), 0.1);
  EXPECT_LE(kept.t[kept.t.size() - 2], 0.2);
  EXPECT_EQ(kept.t.back(), whole.t.back());
}

// The envelope ends a sampled run where the same run without it first leaves it: between
// the last 1 ms grid sample inside and the first outside.
TEST(SampledController, EnvelopeStopsTheSampledRun) {
  Scenario sc = sampled_scenario(500.0, "rk45", 1.0, 1e-3);
  sc.controller.switching = Switching::kTanh;
  const double limit_deg = 3.0;
  const RunResult free = simulate(sc);
  ASSERT_TRUE(free.status.ok());
  const auto tilt_deg = [&](std::size_t i) {
    return std::acos(std::cos(free.state(i, 0)) * std::cos(free.state(i, 2))) * 180.0 / std::numbers::pi;
  };
  std::size_t first_out = 0;
  while (first_out < free.t.size() && tilt_deg(first_out) < limit_deg) ++first_out;
  ASSERT_LT(first_out, free.t.size()) << "the free run never tilts beyond the limit";
  ASSERT_GT(first_out, 0u);
  sc.envelope.tilt_max_deg = limit_deg;
  const RunResult stopped = simulate(sc);
  EXPECT_EQ(stopped.status.code, RunStatus::Code::kEnvelope) << stopped.status.text();
  EXPECT_GT(stopped.status.t_reached, free.t[first_out - 1]);
  EXPECT_LE(stopped.status.t_reached, free.t[first_out]);
  // Up to the stop, the run is the free one.
  for (std::size_t i = 0; i < stopped.t.size(); ++i)
    for (std::size_t c = 0; c < 12; ++c) EXPECT_EQ(stopped.state(i, c), free.state(i, c)) << i << " " << c;
}

}  // namespace
}  // namespace quadsim
