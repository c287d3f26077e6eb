// The analysis functions on signals with known answers: the building blocks of the
// metrics, the convergence-order fit, and the integrator study's verdict on synthetic
// sweeps whose classification is known by construction.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "quadsim/analysis/integrator_study.hpp"
#include "quadsim/analysis/metrics.hpp"
#include "quadsim/analysis/order_fit.hpp"

namespace quadsim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A square wave of amplitude a and frequency f (Hz), sampled at dt, starting half a
// sample after a transition so that no sample lies on one.
std::vector<double> square_wave(double a, double f, double dt, double duration) {
  std::vector<double> v;
  for (double t = 0.5 * dt; t < duration; t += dt) v.push_back(std::sin(2 * std::numbers::pi * f * t) >= 0 ? a : -a);
  return v;
}

TEST(Analysis, SquareWaveZeroCrossingRateIsTwiceItsFrequency) {
  const double f = 3.0, duration = 10.0;
  const std::vector<double> v = square_wave(1.5, f, 1e-3, duration);
  EXPECT_EQ(zero_crossings(v), static_cast<std::size_t>(2 * f * duration - 1));  // the first half-period has no predecessor
  // Each transition jumps by 2a: total variation = transitions * 2a.
  EXPECT_DOUBLE_EQ(total_variation(v), static_cast<double>(zero_crossings(v)) * 3.0);
  // A band wider than the amplitude sees no sign at all.
  EXPECT_EQ(zero_crossings(v, 2.0), 0u);
}

TEST(Analysis, TotalVariationOfOneSinePeriodIsFourAmplitudes) {
  std::vector<double> v;
  const int n = 4000;
  for (int i = 0; i <= n; ++i) v.push_back(0.7 * std::sin(2 * std::numbers::pi * i / n));
  EXPECT_NEAR(total_variation(v), 4 * 0.7, 1e-12);
}

// The default is the second half of the run, also of a long one (a 1500 s run used to
// report "tracking on [10, 20] s"); metrics.window sets it.
TEST(Analysis, DefaultWindowIsTheSecondHalfOfTheRun) {
  Scenario s;
  EXPECT_EQ(default_window(s).t_a, 10.0);
  EXPECT_EQ(default_window(s).t_b, 20.0);
  s.t_final = 100.0;
  EXPECT_EQ(default_window(s).t_a, 50.0);
  EXPECT_EQ(default_window(s).t_b, 100.0);
  s.t_final = 8.0;
  EXPECT_EQ(default_window(s).t_a, 4.0);
  EXPECT_EQ(default_window(s).t_b, 8.0);
  s.metrics_window = {1.0, 3.5};
  EXPECT_EQ(default_window(s).t_a, 1.0);
  EXPECT_EQ(default_window(s).t_b, 3.5);
}

TEST(OrderFit, RecoversAnExactPowerLaw) {
  const std::vector<double> h = {0.1, 0.05, 0.025, 0.0125};
  std::vector<double> e;
  for (const double hi : h) e.push_back(3.0 * std::pow(hi, 4.0));
  const OrderFit fit = fit_order(h, e);
  EXPECT_NEAR(fit.order, 4.0, 1e-12);
  EXPECT_NEAR(fit.constant, 3.0, 1e-10);
  EXPECT_NEAR(fit.r_squared, 1.0, 1e-12);
  EXPECT_EQ(fit.points, 4u);
  for (const double p : successive_orders(h, e)) EXPECT_NEAR(p, 4.0, 1e-12);
}

TEST(OrderFit, NoisyErrorsGiveTheSlopeWithinTheNoise) {
  // error = h^2 * (1 +- 10 %), alternating: the slope stays within a few hundredths of 2.
  std::vector<double> h, e;
  for (int k = 0; k < 8; ++k) {
    h.push_back(std::pow(0.5, k));
    e.push_back(h.back() * h.back() * (k % 2 == 0 ? 1.1 : 0.9));
  }
  const OrderFit fit = fit_order(h, e);
  EXPECT_NEAR(fit.order, 2.0, 0.05);
  EXPECT_GT(fit.r_squared, 0.99);
  EXPECT_LT(fit.r_squared, 1.0);
}

TEST(OrderFit, SkipsUnusablePointsAndRefusesTooFew) {
  const std::vector<double> h = {0.1, 0.05, 0.025, 0.0};
  const std::vector<double> e = {1e-2, kNaN, 6.25e-4, 1e-9};  // NaN and h = 0 are skipped
  const OrderFit fit = fit_order(h, e);
  EXPECT_EQ(fit.points, 2u);
  EXPECT_NEAR(fit.order, 2.0, 1e-12);
  EXPECT_TRUE(successive_orders(h, e).empty());  // no consecutive usable pair
  EXPECT_THROW(fit_order(std::vector<double>{0.1}, std::vector<double>{1.0}), std::invalid_argument);
  EXPECT_THROW(fit_order(std::vector<double>{0.1, 0.1}, std::vector<double>{1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(fit_order(std::vector<double>{0.1, 0.05}, std::vector<double>{1.0}), std::invalid_argument);
}

// ---- the integrator study's verdict on synthetic sweeps -------------------------

RunResult constant_run(double offset) {
  RunResult run;
  run.t = {0.0, 1.0, 2.0};
  run.state.columns.assign(12, "x");
  run.state.data.assign(3 * 12, offset);
  return run;
}

study::Summary summary(const std::string& integrator, double rtol, double h, double tv_steps, double tv_grid,
                       double error) {
  study::Summary s;
  s.setting = {integrator, rtol, rtol * 1e-2, h, false};
  s.name = study::run_name(s.setting);
  s.status = RunStatus::success(2.0);
  s.accuracy_window = s.tracking_window = s.chattering_window = Window{0.0, 2.0};
  s.tv_steps[study::kShownControl] = tv_steps;
  s.tv_grid[study::kShownControl] = tv_grid;
  s.max_error_angles_positions = error;
  s.rms_position_error_change = 0.0;
  s.stats.steps = 100;
  return s;
}

TEST(IntegratorStudyVerdict, ClassifiesUnchangedInducedAndUnderResolvedSweeps) {
  std::vector<study::Summary> summaries = {
      // cvode_bdf: within 1 % everywhere: the chattering is the controller's.
      summary("cvode_bdf", 1e-4, kNaN, 10.05, 9.9, 1e-3),
      summary("cvode_bdf", 1e-8, kNaN, 10.0, 10.0, 1e-7),
      // rk45: 30 % more variation at the loose end, on the grid too: integrator-induced.
      summary("rk45", 1e-4, kNaN, 13.0, 13.0, 1e-3),
      summary("rk45", 1e-8, kNaN, 10.0, 10.0, 1e-7),
      // rk4: 20 % less on its sparse steps while the grid agrees: under-resolved.
      // Errors 16x smaller per halving of h: measured order 4.
      summary("rk4", kNaN, 4e-3, 8.0, 10.0, 1.6e-3),
      summary("rk4", kNaN, 2e-3, 9.9, 10.0, 1e-4),
  };
  std::vector<RunResult> runs;
  for (std::size_t i = 0; i < summaries.size(); ++i) runs.push_back(constant_run(1e-6 * static_cast<double>(i)));
  study::Summary reference = summary("cvode_bdf", 1e-12, kNaN, 10.0, 10.0, 0.0);
  reference.setting.reference = true;
  const RunResult reference_run = constant_run(0.0);
  Scenario scenario;
  scenario.actuator.kind = ActuatorKind::kSaturated;  // no rotor-clamp statement
  const std::vector<std::string> integrators = {"cvode_bdf", "rk45", "rk4"};
  const study::Verdict v =
      study::verdict({summaries, runs, reference, reference_run, scenario, integrators, false});
  EXPECT_NE(v.text.find("cvode_bdf leaves the chattering figure unchanged"), std::string::npos) << v.text;
  EXPECT_NE(v.text.find("With rk45 it changes by more than 5% over the sweep: integrator-induced"), std::string::npos)
      << v.text;
  EXPECT_NE(v.text.find("rk4 under-resolves it on sparse steps"), std::string::npos) << v.text;
  EXPECT_NE(v.text.find("measured order between successive h 4.00 (the method's order is 4)"), std::string::npos)
      << v.text;
  // The tightest runs are 1e-6 .. 5e-6 apart and as far from the reference: not an outlier.
  EXPECT_FALSE(v.reference_outlier) << v.text;
}

TEST(IntegratorStudyVerdict, FlagsAReferenceFarFromAgreeingTightRuns) {
  std::vector<study::Summary> summaries = {summary("cvode_bdf", 1e-8, kNaN, 10.0, 10.0, 1e-3),
                                           summary("rk45", 1e-8, kNaN, 10.0, 10.0, 1e-3)};
  const std::vector<RunResult> runs = {constant_run(1e-3), constant_run(1e-3 + 1e-9)};
  study::Summary reference = summary("cvode_bdf", 1e-12, kNaN, 10.0, 10.0, 0.0);
  const RunResult reference_run = constant_run(0.0);
  Scenario scenario;
  scenario.actuator.kind = ActuatorKind::kSaturated;
  const std::vector<std::string> integrators = {"cvode_bdf", "rk45"};
  const study::Verdict v =
      study::verdict({summaries, runs, reference, reference_run, scenario, integrators, false});
  EXPECT_TRUE(v.reference_outlier) << v.text;
  EXPECT_NE(v.text.find("The reference is the outlier"), std::string::npos) << v.text;
}

TEST(IntegratorStudy, RunNamesAndLabelsFollowTheRegistry) {
  EXPECT_EQ(study::run_name({"rk4", kNaN, kNaN, 0.00025, false}), "rk4_h0.00025");
  EXPECT_EQ(study::run_name({"cvode_bdf", 1e-6, 1e-8, kNaN, false}), "cvode_bdf_rtol1e-6");
  EXPECT_EQ(study::run_name({"cvode_bdf", 1e-12, 1e-14, kNaN, true}), "reference");
  EXPECT_EQ(study::setting_label({"rk4", kNaN, kNaN, 1e-3, false}), "h 0.001");
  // One notation per quantity, whatever {:g} would pick for the value: tolerances in
  // scientific notation (1e-4 was "0.0001" beside "1e-5"), steps in decimals.
  EXPECT_EQ(study::run_name({"rk45", 1e-4, 1e-6, kNaN, false}), "rk45_rtol1e-4");
  EXPECT_EQ(study::run_name({"rk45", 1e-5, 1e-7, kNaN, false}), "rk45_rtol1e-5");
  EXPECT_EQ(study::run_name({"rk45", 2.5e-4, 2.5e-6, kNaN, false}), "rk45_rtol2.5e-4");
  EXPECT_EQ(study::setting_label({"cvode_adams", 1e-10, 1e-12, kNaN, false}), "rtol 1e-10");
  EXPECT_EQ(study::run_name({"rk4", kNaN, kNaN, 1e-5, false}), "rk4_h0.00001");
  EXPECT_EQ(study::run_name({"rk4", kNaN, kNaN, 0.002, false}), "rk4_h0.002");
  EXPECT_EQ(study::scientific(1e-4 * 1e-2), "1e-6");  // 1.0000000000000002e-06 as computed
  EXPECT_EQ(study::scientific(1e-05), "1e-5");
  EXPECT_EQ(study::scientific(1.0), "1e0");
  EXPECT_EQ(study::decimal(0.00025), "0.00025");
  EXPECT_EQ(study::decimal(2.0), "2");
  EXPECT_EQ(study::percent(0.015), "+1.5%");
  EXPECT_EQ(study::num(kNaN), "-");
}

}  // namespace
}  // namespace quadsim
