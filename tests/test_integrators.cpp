// Integrators of docs/model.md §8 against analytic solutions, measured orders and each other.
//
// Test problems (all non-stiff except StiffLinear):
//   ForcedDecay   x' = -x + sin t, x(0) = x0:  x = (x0 + 1/2) e^-t + (sin t - cos t) / 2
//   Oscillator    x' = v, v' = -x, (x, v)(0) = (1, 0):  x = cos t, v = -sin t
//   StiffLinear   x1' = -x1, x2' = -1e4 (x2 - cos t) - sin t, x(0) = (1, 2):
//                 x1 = e^-t, x2 = cos t + e^(-1e4 t); eigenvalues -1, -1e4 (stiff)
// Accuracy is measured as max_i |x_i - x_exact_i| / (atol + rtol |x_exact|_inf) for the
// adaptive methods and against h^4 for rk4 (see scaled_error).

#include <gtest/gtest.h>

#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadsim/integrators/integrator.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/integrators/testset/problems.hpp"

namespace quadsim {
namespace {

using std::numbers::pi;

// Every integrator of the registry, by name.
const std::vector<std::string_view> kIntegratorNames = [] {
  std::vector<std::string_view> names;
  for (const IntegratorInfo& info : integrator_registry()) names.push_back(info.name);
  return names;
}();

// ---- test problems ------------------------------------------------------------------

class ForcedDecay final : public OdeSystem {
 public:
  std::size_t dimension() const override { return 1; }
  void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override {
    dxdt[0] = -x[0] + std::sin(t);
  }
  static double exact(double t, double x0) {
    return (x0 + 0.5) * std::exp(-t) + 0.5 * (std::sin(t) - std::cos(t));
  }
};

// Root functions are given as lambdas of (t, x).
using RootFunction = std::function<double(double, std::span<const double>)>;

class Oscillator final : public OdeSystem {
 public:
  Oscillator() = default;
  Oscillator(std::vector<RootFunction> roots, std::vector<int> directions)
      : roots_(std::move(roots)), directions_(std::move(directions)) {}

  std::size_t dimension() const override { return 2; }
  void rhs(double /*t*/, std::span<const double> x, std::span<double> dxdt) const override {
    dxdt[0] = x[1];
    dxdt[1] = -x[0];
  }
  std::size_t root_count() const override { return roots_.size(); }
  void roots(double t, std::span<const double> x, std::span<double> g) const override {
    for (std::size_t k = 0; k < roots_.size(); ++k) g[k] = roots_[k](t, x);
  }
  std::vector<int> root_directions() const override { return directions_; }

  static std::vector<double> exact(double t) { return {std::cos(t), -std::sin(t)}; }

 private:
  std::vector<RootFunction> roots_;
  std::vector<int> directions_;
};

class StiffLinear final : public OdeSystem {
 public:
  static constexpr double kFastRate = 1e4;  // 1/s

  explicit StiffLinear(bool analytic_jacobian) : analytic_jacobian_(analytic_jacobian) {}
  std::size_t dimension() const override { return 2; }
  void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override {
    dxdt[0] = -x[0];
    dxdt[1] = -kFastRate * (x[1] - std::cos(t)) - std::sin(t);
  }
  bool has_jacobian() const override { return analytic_jacobian_; }
  void jacobian(double, std::span<const double>, std::span<double> jac) const override {
    ++jacobian_calls;
    jac[0] = -1.0;  // d f1 / d x1
    jac[1] = 0.0;
    jac[2] = 0.0;
    jac[3] = -kFastRate;  // d f2 / d x2
  }
  static std::vector<double> exact(double t) {
    return {std::exp(-t), std::cos(t) + std::exp(-kFastRate * t)};
  }

  mutable long jacobian_calls = 0;  // test instrumentation only

 private:
  bool analytic_jacobian_;
};

// Two uncoupled oscillators, the second `small` times the size of the first and ten
// times as fast: (x, v) = (cos t, -sin t), (y, u) = small (cos 10 t, -sin 10 t).
class TwoScaleOscillators final : public OdeSystem {
 public:
  static constexpr double kFast = 10.0;  // rad/s

  explicit TwoScaleOscillators(double small) : small_(small) {}
  std::size_t dimension() const override { return 4; }
  void rhs(double, std::span<const double> x, std::span<double> dxdt) const override {
    dxdt[0] = x[1];
    dxdt[1] = -x[0];
    dxdt[2] = kFast * x[3];
    dxdt[3] = -kFast * x[2];
  }
  std::vector<double> exact(double t) const {
    return {std::cos(t), -std::sin(t), small_ * std::cos(kFast * t), -small_ * std::sin(kFast * t)};
  }
  std::vector<double> scale() const { return {1.0, 1.0, small_, small_}; }  // amplitudes

 private:
  double small_;
};

// x' = 1 until t_bad, then the RHS is NaN (or throws).
class BreaksAtTime final : public OdeSystem {
 public:
  BreaksAtTime(double t_bad, bool throws) : t_bad_(t_bad), throws_(throws) {}
  std::size_t dimension() const override { return 1; }
  void rhs(double t, std::span<const double>, std::span<double> dxdt) const override {
    if (t <= t_bad_) {
      dxdt[0] = 1.0;
    } else if (throws_) {
      throw std::domain_error("rhs undefined past t_bad");
    } else {
      dxdt[0] = std::numeric_limits<double>::quiet_NaN();
    }
  }

 private:
  double t_bad_;
  bool throws_;
};

// x' = x^2, x(0) = 1: x = 1 / (1 - t), a pole at t = 1. Perturbations grow as
// d' = 2 x d, i.e. by (x(t) / x(s))^2: relative to x, by up to x(t).
class BlowsUp final : public OdeSystem {
 public:
  std::size_t dimension() const override { return 1; }
  void rhs(double, std::span<const double> x, std::span<double> dxdt) const override {
    dxdt[0] = x[0] * x[0];
  }
  static double exact(double t) { return 1.0 / (1.0 - t); }
};

// ---- helpers ------------------------------------------------------------------------

bool is_adaptive(std::string_view name) { return name != "rk4"; }

// Options for a requested accuracy `eps`: rtol = eps, atol = eps / 100 for the adaptive
// methods; h = eps^(1/4) for rk4, whose global error is O(h^4).
IntegratorOptions options_for(std::string_view name, double eps) {
  IntegratorOptions options;
  options.rtol = eps;
  options.atol = eps * 1e-2;
  if (!is_adaptive(name)) options.h = std::pow(eps, 0.25);
  return options;
}

// Scaled error max_i |x_i - exact_i| / (atol + rtol |exact|_inf): 1 means "exactly at the
// requested accuracy" relative to the size of the state (a component passing through
// zero inherits the error of the others). For rk4, h^4 / 100 stands for both tolerances,
// so that the bound below is |error| < h^4 (one order lost would exceed it by 1/h).
double scaled_error(std::span<const double> x, std::span<const double> exact,
                    const IntegratorOptions& options, std::string_view name) {
  const double rtol = is_adaptive(name) ? options.rtol : 1e-2 * std::pow(options.h, 4);
  const double atol = is_adaptive(name) ? options.atol : 1e-2 * std::pow(options.h, 4);
  double size = 0.0, worst = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    size = std::max(size, std::abs(exact[i]));
    worst = std::max(worst, std::abs(x[i] - exact[i]));
  }
  return worst / (atol + rtol * size);
}

// Global error may exceed the local tolerance by this factor (error accumulation over
// O(10) time units); losing an order of accuracy exceeds it by far.
constexpr double kGlobalErrorFactor = 100.0;

std::vector<double> linspace(double a, double b, std::size_t count) {
  std::vector<double> t(count);
  for (std::size_t i = 0; i < count; ++i) {
    t[i] = a + (b - a) * static_cast<double>(i) / static_cast<double>(count - 1);
  }
  t.back() = b;
  return t;
}

IntegrationResult run(std::string_view name, const IntegratorOptions& options,
                      const OdeSystem& system, double t0, std::vector<double> x0, double t_end,
                      const std::vector<double>& output_times = {}) {
  return make_integrator(name, options)->integrate(system, t0, x0, t_end, output_times);
}

// ---- one suite for every integrator -------------------------------------------------

class EveryIntegrator : public ::testing::TestWithParam<std::string_view> {
 protected:
  std::string_view name() const { return GetParam(); }
};

TEST_P(EveryIntegrator, ReachesEndWithAnalyticSolution) {
  const IntegratorOptions options = options_for(name(), 1e-8);
  const IntegrationResult result = run(name(), options, ForcedDecay{}, 0.0, {2.0}, 10.0);
  EXPECT_EQ(result.stop, StopReason::kReachedEnd);
  EXPECT_EQ(result.t_stop, 10.0);
  ASSERT_EQ(result.x_stop.size(), 1u);
  const double exact = ForcedDecay::exact(10.0, 2.0);
  EXPECT_LT(scaled_error(result.x_stop, std::vector{exact}, options, name()), kGlobalErrorFactor);
}

TEST_P(EveryIntegrator, NonZeroInitialTime) {
  // Oscillator started on its exact solution at t0 = 3.
  const IntegratorOptions options = options_for(name(), 1e-8);
  const IntegrationResult result = run(name(), options, Oscillator{}, 3.0, Oscillator::exact(3.0), 8.0);
  EXPECT_LT(scaled_error(result.x_stop, Oscillator::exact(8.0), options, name()),
            kGlobalErrorFactor);
}

TEST_P(EveryIntegrator, StatisticsAreConsistent) {
  IntegratorOptions options = options_for(name(), 1e-6);
  const IntegrationResult result = run(name(), options, Oscillator{}, 0.0, {1.0, 0.0}, 10.0);
  const IntegratorStats& s = result.stats;
  EXPECT_GT(s.steps, 0);
  EXPECT_GE(s.rhs_evals, s.steps);
  EXPECT_GE(s.rejected_steps, 0);
  EXPECT_EQ(s.root_evals, 0);  // no root functions
  EXPECT_EQ(s.events, 0);
  EXPECT_GT(s.wall_time_s, 0.0);
  if (name() == "rk4") {
    EXPECT_EQ(s.steps, std::lround(std::ceil(10.0 / options.h - 1e-9)));
    EXPECT_EQ(s.rhs_evals, 4 * s.steps + 1);  // k1 reused from the previous step's end
    EXPECT_EQ(s.rejected_steps, 0);
  }
  if (name() == "rk45") {
    // FSAL: 6 evaluations per attempt, plus f(t0) and the starting-step estimate.
    EXPECT_EQ(s.rhs_evals, 6 * (s.steps + s.rejected_steps) + 2);
  }
  if (name() == "cvode_bdf" || name() == "cvode_adams") {
    EXPECT_GT(s.nonlinear_iterations, 0);
    EXPECT_GE(s.nonlinear_iterations, s.steps);
  }
  if (name() == "cvode_bdf") {
    EXPECT_GT(s.jacobian_evals, 0);
  }
}

TEST_P(EveryIntegrator, RecordsEveryAcceptedStep) {
  IntegratorOptions options = options_for(name(), 1e-6);
  options.record_steps = true;
  const IntegrationResult result = run(name(), options, ForcedDecay{}, 0.0, {1.0}, 5.0);
  const Trajectory& steps = result.steps;
  ASSERT_EQ(static_cast<long>(steps.size()), result.stats.steps + 1);
  EXPECT_EQ(steps.t.front(), 0.0);
  EXPECT_EQ(steps.state(0)[0], 1.0);
  EXPECT_EQ(steps.t.back(), 5.0);
  EXPECT_TRUE(std::is_sorted(steps.t.begin(), steps.t.end()));
  EXPECT_EQ(std::adjacent_find(steps.t.begin(), steps.t.end()), steps.t.end());  // strictly
  EXPECT_EQ(steps.state(steps.size() - 1)[0], result.x_stop[0]);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const double exact = ForcedDecay::exact(steps.t[i], 1.0);
    EXPECT_LT(scaled_error(steps.state(i), std::vector{exact}, options, name()), kGlobalErrorFactor)
        << "t = " << steps.t[i];
  }
  // Without the option nothing is recorded.
  options.record_steps = false;
  EXPECT_EQ(run(name(), options, ForcedDecay{}, 0.0, {1.0}, 5.0).steps.size(), 0u);
}

TEST_P(EveryIntegrator, OutputGridIsInterpolatedNotStepped) {
  IntegratorOptions options = options_for(name(), 1e-8);
  if (name() == "rk4") options.h = 0.0123;  // incommensurate with the 0.01 grid
  const std::vector<double> grid = linspace(0.0, 10.0, 1001);
  const IntegrationResult result = run(name(), options, Oscillator{}, 0.0, {1.0, 0.0}, 10.0, grid);
  ASSERT_EQ(result.output.size(), grid.size());
  ASSERT_EQ(result.output.dim, 2u);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    ASSERT_EQ(result.output.t[i], grid[i]);  // exactly the requested times
    EXPECT_LT(scaled_error(result.output.state(i), Oscillator::exact(grid[i]), options, name()),
              kGlobalErrorFactor)
        << "t = " << grid[i];
  }
  // The grid does not drive the step size.
  if (name() == "rk4") {
    EXPECT_EQ(result.stats.steps, std::lround(std::ceil(10.0 / 0.0123)));
  } else {
    EXPECT_LT(result.stats.steps, 500) << "1000 output intervals";
    const IntegrationResult no_grid = run(name(), options, Oscillator{}, 0.0, {1.0, 0.0}, 10.0);
    EXPECT_EQ(result.stats.steps, no_grid.stats.steps);
    EXPECT_EQ(result.x_stop, no_grid.x_stop);
  }
}

TEST_P(EveryIntegrator, OutputAtInitialAndRepeatedTimes) {
  const IntegratorOptions options = options_for(name(), 1e-8);
  const std::vector<double> times = {0.0, 0.0, 2.5, 2.5, 10.0};
  const IntegrationResult result = run(name(), options, Oscillator{}, 0.0, {1.0, 0.0}, 10.0, times);
  ASSERT_EQ(result.output.t, times);
  EXPECT_EQ(result.output.state(0)[0], 1.0);
  EXPECT_EQ(result.output.state(1)[1], 0.0);
  EXPECT_EQ(result.output.state(2)[0], result.output.state(3)[0]);
  EXPECT_EQ(result.output.state(4)[0], result.x_stop[0]);
}

TEST_P(EveryIntegrator, StepBudgetRaisesMaxSteps) {
  IntegratorOptions options = options_for(name(), 1e-8);
  options.max_steps = 20;
  try {
    run(name(), options, Oscillator{}, 0.0, {1.0, 0.0}, 100.0);
    FAIL() << "expected StepBudgetExceeded";
  } catch (const StepBudgetExceeded& e) {
    EXPECT_EQ(e.flag(), "MAX_STEPS");
    EXPECT_GT(e.t_reached(), 0.0);
    EXPECT_LT(e.t_reached(), 100.0);
    EXPECT_NE(std::string(e.what()).find("20"), std::string::npos) << e.what();
  }
  // A budget that suffices is not an error.
  options.max_steps = 1'000'000;
  EXPECT_NO_THROW(run(name(), options, Oscillator{}, 0.0, {1.0, 0.0}, 100.0));
}

TEST_P(EveryIntegrator, StepBudgetKeepsTheOutputReached) {
  IntegratorOptions options = options_for(name(), 1e-8);
  options.max_steps = 100;
  options.record_steps = true;
  const std::vector<double> grid = linspace(0.0, 100.0, 10001);
  try {
    run(name(), options, Oscillator{}, 0.0, {1.0, 0.0}, 100.0, grid);
    FAIL() << "expected StepBudgetExceeded";
  } catch (const StepBudgetExceeded& e) {
    const Trajectory& output = e.output();
    // Every grid time up to the point reached, and nothing beyond it.
    const auto reached = static_cast<std::size_t>(
        std::upper_bound(grid.begin(), grid.end(), e.t_reached()) - grid.begin());
    ASSERT_GT(reached, 10u) << "t_reached = " << e.t_reached();
    ASSERT_EQ(output.size(), reached);
    ASSERT_EQ(output.dim, 2u);
    for (std::size_t i = 0; i < output.size(); ++i) {
      ASSERT_EQ(output.t[i], grid[i]);
      EXPECT_LT(scaled_error(output.state(i), Oscillator::exact(grid[i]), options, name()),
                kGlobalErrorFactor)
          << "t = " << grid[i];
    }
    EXPECT_EQ(e.stats().steps, 100);
    EXPECT_GE(e.stats().rhs_evals, e.stats().steps);
    EXPECT_GT(e.stats().wall_time_s, 0.0);
    ASSERT_EQ(e.steps().size(), 101u);  // t0 and the 100 steps
    EXPECT_EQ(e.steps().t.front(), 0.0);
    EXPECT_EQ(e.steps().t.back(), e.t_reached());
  }
}

// x' = x^2 blows up at t = 1: the error keeps the samples before the pole, accurate to
// the requested tolerance times the problem's growth of errors. That growth is x(t)
// for the error-controlled methods (see BlowsUp). For rk4 at fixed h the local error
// grows with the derivatives, x^(k) = k! x^(k+1): about h^5 x^6 per step, which the
// growth (x(t) / x(s))^2 sums to about h^4 x(t)^5, i.e. x(t)^4 beyond the
// relative-accuracy scale of scaled_error.
TEST_P(EveryIntegrator, FailureKeepsTheOutputBeforeTheBlowUp) {
  IntegratorOptions options = options_for(name(), 1e-8);
  options.record_steps = true;
  const std::vector<double> grid = linspace(0.0, 2.0, 21);
  try {
    run(name(), options, BlowsUp{}, 0.0, {1.0}, 2.0, grid);
    FAIL() << "expected IntegrationError";
  } catch (const IntegrationError& e) {
    const Trajectory& output = e.output();
    ASSERT_GE(output.size(), 10u) << e.what();
    ASSERT_EQ(output.dim, 1u);
    for (std::size_t i = 0; i < 10; ++i) {
      const double t = grid[i];  // 0, 0.1, ..., 0.9
      ASSERT_EQ(output.t[i], t);
      const double exact = BlowsUp::exact(t);
      const double growth = is_adaptive(name()) ? exact : std::pow(exact, 4);
      EXPECT_LT(scaled_error(output.state(i), std::vector{exact}, options, name()) / growth,
                kGlobalErrorFactor)
          << "t = " << t << ": " << output.state(i)[0] << " vs " << exact;
    }
    // An explicit method may step across the pole before its state overflows; it
    // cannot tell, and then also samples t = 1 (with a meaningless value). No sample
    // lies beyond the point reached.
    EXPECT_LE(output.size(), 11u) << e.what();
    EXPECT_LE(output.t.back(), e.t_reached());
    EXPECT_LT(e.t_reached(), 1.1) << e.what();

    const IntegratorStats& stats = e.stats();
    EXPECT_GT(stats.steps, 0);
    EXPECT_GE(stats.rhs_evals, stats.steps);
    EXPECT_GT(stats.wall_time_s, 0.0);
    const Trajectory& steps = e.steps();
    ASSERT_GE(steps.size(), 2u);
    EXPECT_EQ(steps.t.front(), 0.0);
    EXPECT_TRUE(std::is_sorted(steps.t.begin(), steps.t.end()));
    EXPECT_LE(steps.t.back(), e.t_reached());
    EXPECT_GE(steps.t.back(), output.t.back());
    // One recorded state per accepted step (CVODE also counts a last step that made no
    // progress in t).
    EXPECT_NEAR(static_cast<double>(steps.size()), static_cast<double>(stats.steps + 1), 1.0);
  }
}

TEST_P(EveryIntegrator, NonFiniteRhsIsAnIntegrationError) {
  const IntegratorOptions options = options_for(name(), 1e-6);
  try {
    run(name(), options, BreaksAtTime(1.0, /*throws=*/false), 0.0, {0.0}, 2.0);
    FAIL() << "expected IntegrationError";
  } catch (const IntegrationError& e) {
    EXPECT_FALSE(e.flag().empty());
    EXPECT_NE(std::string(e.what()).find(e.flag()), std::string::npos) << e.what();
    EXPECT_GE(e.t_reached(), 0.0);
    EXPECT_LE(e.t_reached(), 1.0 + 1e-6);
  }
}

TEST_P(EveryIntegrator, ExceptionFromRhsPropagates) {
  const IntegratorOptions options = options_for(name(), 1e-6);
  EXPECT_THROW(run(name(), options, BreaksAtTime(1.0, /*throws=*/true), 0.0, {0.0}, 2.0),
               std::domain_error);
}

// Root tests on the oscillator: x = cos t falls through 0 at pi/2, rises at 3 pi/2.
class EveryIntegratorRoots : public EveryIntegrator {
 protected:
  // Root time accuracy: 100 rtol at rtol 1e-10 for the adaptive methods; 10 h^4 at
  // h = 1e-3 for rk4 (global error and Hermite interpolation error h^4 / 384 are both
  // O(h^4); a root located on a linear interpolant would be off by ~h^2 / 8).
  IntegratorOptions root_options() const {
    IntegratorOptions options = options_for(name(), 1e-10);
    if (name() == "rk4") options.h = 1e-3;
    return options;
  }
  double root_time_tolerance() const {
    return is_adaptive(name()) ? 100 * root_options().rtol : 10 * std::pow(root_options().h, 4);
  }

  static RootFunction position() {
    return [](double, std::span<const double> x) { return x[0]; };
  }
};

TEST_P(EveryIntegratorRoots, StopsAtFirstCrossingEitherDirection) {
  const Oscillator system({position()}, {0});
  const std::vector<double> grid = linspace(0.0, 10.0, 101);
  const IntegrationResult result = run(name(), root_options(), system, 0.0, {1.0, 0.0}, 10.0, grid);
  ASSERT_EQ(result.stop, StopReason::kRoot);
  EXPECT_NEAR(result.t_stop, pi / 2, root_time_tolerance());
  EXPECT_EQ(result.roots_found, std::vector<int>{-1});
  ASSERT_EQ(result.x_stop.size(), 2u);
  EXPECT_NEAR(result.x_stop[0], 0.0, root_time_tolerance());
  EXPECT_NEAR(result.x_stop[1], -1.0, root_time_tolerance());
  EXPECT_EQ(result.stats.events, 1);
  ASSERT_EQ(result.root_events.size(), 1u);  // the stop is the one recorded root
  EXPECT_EQ(result.root_events[0].t, result.t_stop);
  EXPECT_EQ(result.root_events[0].roots_found, result.roots_found);
  EXPECT_GT(result.stats.root_evals, 0);
  // Only outputs up to the stop: 0, 0.1, ..., 1.5.
  ASSERT_EQ(result.output.size(), 16u);
  EXPECT_LE(result.output.t.back(), result.t_stop);
}

TEST_P(EveryIntegratorRoots, RisingDirectionFilterSkipsFallingCrossing) {
  const Oscillator system({position()}, {+1});
  const IntegrationResult result = run(name(), root_options(), system, 0.0, {1.0, 0.0}, 10.0);
  ASSERT_EQ(result.stop, StopReason::kRoot);
  EXPECT_NEAR(result.t_stop, 3 * pi / 2, root_time_tolerance());
  EXPECT_EQ(result.roots_found, std::vector<int>{+1});
  EXPECT_NEAR(result.x_stop[1], 1.0, root_time_tolerance());
}

TEST_P(EveryIntegratorRoots, FallingDirectionFilterSkipsRisingCrossing) {
  // From t0 = pi the first crossing (3 pi / 2) rises; the first falling one is 5 pi / 2.
  const Oscillator system({position()}, {-1});
  const IntegrationResult result =
      run(name(), root_options(), system, pi, Oscillator::exact(pi), 10.0);
  ASSERT_EQ(result.stop, StopReason::kRoot);
  EXPECT_NEAR(result.t_stop, 5 * pi / 2, root_time_tolerance());
  EXPECT_EQ(result.roots_found, std::vector<int>{-1});
}

TEST_P(EveryIntegratorRoots, ZeroAtInitialTimeIsNotAReport) {
  // v = -sin t is exactly 0 at t0 = 0; its first crossing is the rise at pi.
  const Oscillator system({[](double, std::span<const double> x) { return x[1]; }}, {0});
  const IntegrationResult result = run(name(), root_options(), system, 0.0, {1.0, 0.0}, 10.0);
  ASSERT_EQ(result.stop, StopReason::kRoot);
  EXPECT_NEAR(result.t_stop, pi, root_time_tolerance());
  EXPECT_EQ(result.roots_found, std::vector<int>{+1});
}

TEST_P(EveryIntegratorRoots, EarliestOfSeveralRootFunctions) {
  // g0 = x crosses at pi/2, g1 = t - 1 at t = 1, g2 = t - 20 never.
  const Oscillator system({position(), [](double t, std::span<const double>) { return t - 1.0; },
                           [](double t, std::span<const double>) { return t - 20.0; }},
                          {0, 0, 0});
  const IntegrationResult result = run(name(), root_options(), system, 0.0, {1.0, 0.0}, 10.0);
  ASSERT_EQ(result.stop, StopReason::kRoot);
  EXPECT_NEAR(result.t_stop, 1.0, 1e-10);
  EXPECT_EQ(result.roots_found, (std::vector<int>{0, +1, 0}));
  const std::vector<double> exact = Oscillator::exact(result.t_stop);
  EXPECT_LT(scaled_error(result.x_stop, exact, root_options(), name()), kGlobalErrorFactor);
}

TEST_P(EveryIntegratorRoots, SimultaneousCrossingsAreAllReported) {
  const Oscillator system(
      {position(), [](double, std::span<const double> x) { return -x[0]; }}, {0, 0});
  const IntegrationResult result = run(name(), root_options(), system, 0.0, {1.0, 0.0}, 10.0);
  ASSERT_EQ(result.stop, StopReason::kRoot);
  EXPECT_NEAR(result.t_stop, pi / 2, root_time_tolerance());
  EXPECT_EQ(result.roots_found, (std::vector<int>{-1, +1}));
}

TEST_P(EveryIntegratorRoots, RecordedStepsEndAtTheRoot) {
  IntegratorOptions options = root_options();
  options.record_steps = true;
  const Oscillator system({position()}, {0});
  const IntegrationResult result = run(name(), options, system, 0.0, {1.0, 0.0}, 10.0);
  ASSERT_EQ(result.stop, StopReason::kRoot);
  EXPECT_EQ(result.steps.t.back(), result.t_stop);
  EXPECT_EQ(result.steps.state(result.steps.size() - 1)[0], result.x_stop[0]);
}

// ---- non-finite root functions ---------------------------------------------------------

// g0 = t - 100 (never zero), g1 = 0.5 - t, NaN on (0.25, 0.75) and from t = 1 on. rk4
// with h = 1: the first step [0, 1] has finite g1 at both ends (0.5, -0.5), so the NaN
// is met while locating the crossing inside it; the adaptive methods meet it at a step
// end or while locating, whichever comes first.
TEST_P(EveryIntegratorRoots, NonFiniteRootFunctionIsAnIntegrationError) {
  const Oscillator system({[](double t, std::span<const double>) { return t - 100.0; },
                           [](double t, std::span<const double>) {
                             const bool undefined = (t > 0.25 && t < 0.75) || t > 1.0;
                             return undefined ? std::numeric_limits<double>::quiet_NaN() : 0.5 - t;
                           }},
                          {0, 0});
  IntegratorOptions options = root_options();
  if (name() == "rk4") options.h = 1.0;
  for (const bool stop_at_roots : {true, false}) {
    options.stop_at_roots = stop_at_roots;
    try {
      run(name(), options, system, 0.0, {1.0, 0.0}, 3.0);
      ADD_FAILURE() << "expected IntegrationError NON_FINITE";
    } catch (const IntegrationError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.flag(), "NON_FINITE") << what;
      EXPECT_NE(what.find(std::string(name()) + ": NON_FINITE root function g[1] = nan at t = "),
                std::string::npos)
          << what;
      EXPECT_GE(e.t_reached(), 0.0) << what;
      EXPECT_LE(e.t_reached(), 1.0) << what;
      if (name() == "rk4") {
        EXPECT_EQ(e.t_reached(), 0.0) << what;  // inside the first step
        EXPECT_NE(what.find("(step [0, 1])"), std::string::npos) << what;
      }
    }
  }
}

// ---- recording roots without stopping ----------------------------------------------------

// x = cos t on [0, 20] crosses zero at (k + 1/2) pi, k = 0..5, falling for even k.
std::vector<double> cos_roots(int direction) {
  std::vector<double> t;
  for (int k = 0; k <= 5; ++k) {
    const int crossing = k % 2 == 0 ? -1 : +1;
    if (direction == 0 || direction == crossing) t.push_back((k + 0.5) * pi);
  }
  return t;
}

class EveryIntegratorRootEvents : public EveryIntegratorRoots {
 protected:
  IntegratorOptions continuing_options() const {
    IntegratorOptions options = root_options();
    options.stop_at_roots = false;
    return options;
  }
};

TEST_P(EveryIntegratorRootEvents, RecordsEveryCrossingAndReachesTEnd) {
  for (const int direction : {0, +1, -1}) {
    SCOPED_TRACE("direction " + std::to_string(direction));
    const Oscillator system({position()}, {direction});
    const std::vector<double> grid = linspace(0.0, 20.0, 201);
    const IntegrationResult result =
        run(name(), continuing_options(), system, 0.0, {1.0, 0.0}, 20.0, grid);
    EXPECT_EQ(result.stop, StopReason::kReachedEnd);
    EXPECT_EQ(result.t_stop, 20.0);
    EXPECT_EQ(result.roots_found, std::vector<int>{0});  // no stop
    const std::vector<double> expected = cos_roots(direction);
    ASSERT_EQ(result.root_events.size(), expected.size());
    EXPECT_EQ(result.stats.events, static_cast<long>(expected.size()));
    for (std::size_t i = 0; i < expected.size(); ++i) {
      EXPECT_NEAR(result.root_events[i].t, expected[i], root_time_tolerance()) << "root " << i;
      const int falling_or_rising = std::lround(expected[i] / pi - 0.5) % 2 == 0 ? -1 : +1;
      EXPECT_EQ(result.root_events[i].roots_found, std::vector<int>{falling_or_rising}) << "root " << i;
    }
    EXPECT_EQ(result.output.t, grid);  // every output, up to t_end
    EXPECT_LT(scaled_error(result.x_stop, Oscillator::exact(20.0), root_options(), name()),
              kGlobalErrorFactor);
  }
}

// Recording roots does not restart the integration: the steps, and so the end state,
// are those of the same run without root functions.
TEST_P(EveryIntegratorRootEvents, StepsAreThoseOfARunWithoutRoots) {
  IntegratorOptions options = continuing_options();
  options.record_steps = true;
  const Oscillator with_roots({position()}, {0});
  const IntegrationResult result = run(name(), options, with_roots, 0.0, {1.0, 0.0}, 20.0);
  const IntegrationResult plain = run(name(), options, Oscillator{}, 0.0, {1.0, 0.0}, 20.0);
  ASSERT_EQ(result.root_events.size(), 6u);
  EXPECT_EQ(result.stats.steps, plain.stats.steps);
  EXPECT_EQ(result.steps.t, plain.steps.t);
  EXPECT_EQ(result.x_stop, plain.x_stop);
  EXPECT_EQ(static_cast<long>(result.steps.size()), result.stats.steps + 1);
}

// Roots of two functions inside one step (rk4 with h = 0.8: the step [0.8, 1.6] holds
// cos t = 1/2 at pi/3 and cos t = 0 at pi/2), in time order, each once.
TEST_P(EveryIntegratorRootEvents, SeveralRootsInOneStepAreAllRecorded) {
  const Oscillator system({position(), [](double, std::span<const double> x) { return x[0] - 0.5; }},
                          {0, 0});
  IntegratorOptions options = continuing_options();
  double tolerance = root_time_tolerance();
  if (name() == "rk4") {
    options.h = 0.8;
    tolerance = 0.025 * std::pow(options.h, 4);  // O(h^4); measured 1.3e-3 and 4.3e-3
  }
  const IntegrationResult result = run(name(), options, system, 0.0, {1.0, 0.0}, 2.0);
  ASSERT_EQ(result.root_events.size(), 2u);
  EXPECT_NEAR(result.root_events[0].t, pi / 3, tolerance);
  EXPECT_EQ(result.root_events[0].roots_found, (std::vector<int>{0, -1}));
  EXPECT_NEAR(result.root_events[1].t, pi / 2, tolerance);
  EXPECT_EQ(result.root_events[1].roots_found, (std::vector<int>{-1, 0}));
  EXPECT_EQ(result.stop, StopReason::kReachedEnd);
}

// Simultaneous crossings are one event; a root in the last step or exactly at t_end
// is recorded and the run still ends at t_end.
TEST_P(EveryIntegratorRootEvents, RootsNearAndAtTEnd) {
  const double t_end = 2.0;
  const Oscillator system({position(), [](double, std::span<const double> x) { return -x[0]; },
                           [=](double t, std::span<const double>) { return t - (t_end - 1e-6); },
                           [=](double t, std::span<const double>) { return t - t_end; }},
                          {0, 0, 0, 0});
  const std::vector<double> grid = {0.0, 1.0, t_end};
  IntegratorOptions options = continuing_options();
  options.record_steps = true;
  const IntegrationResult result = run(name(), options, system, 0.0, {1.0, 0.0}, t_end, grid);
  EXPECT_EQ(result.stop, StopReason::kReachedEnd);
  EXPECT_EQ(result.t_stop, t_end);
  EXPECT_EQ(result.output.t, grid);
  EXPECT_EQ(static_cast<long>(result.steps.size()), result.stats.steps + 1);
  EXPECT_EQ(result.steps.t.back(), t_end);
  ASSERT_EQ(result.root_events.size(), 3u);
  EXPECT_NEAR(result.root_events[0].t, pi / 2, root_time_tolerance());
  EXPECT_EQ(result.root_events[0].roots_found, (std::vector<int>{-1, +1, 0, 0}));
  EXPECT_NEAR(result.root_events[1].t, t_end - 1e-6, 1e-9);
  EXPECT_EQ(result.root_events[1].roots_found, (std::vector<int>{0, 0, +1, 0}));
  EXPECT_NEAR(result.root_events[2].t, t_end, 1e-9);
  EXPECT_EQ(result.root_events[2].roots_found, (std::vector<int>{0, 0, 0, +1}));
}

TEST_P(EveryIntegratorRootEvents, ZeroAtInitialTimeIsNotARecord) {
  // v = -sin t is 0 at t0 = 0: recorded are its crossings at pi, 2 pi, 3 pi only.
  const Oscillator system({[](double, std::span<const double> x) { return x[1]; }}, {0});
  const IntegrationResult result = run(name(), continuing_options(), system, 0.0, {1.0, 0.0}, 10.0);
  ASSERT_EQ(result.root_events.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(result.root_events[i].t, (i + 1.0) * pi, root_time_tolerance());
    EXPECT_EQ(result.root_events[i].roots_found, std::vector<int>{i % 2 == 0 ? +1 : -1});
  }
}

INSTANTIATE_TEST_SUITE_P(AllIntegrators, EveryIntegrator, ::testing::ValuesIn(kIntegratorNames),
                         [](const auto& info) { return std::string(info.param); });
INSTANTIATE_TEST_SUITE_P(AllIntegrators, EveryIntegratorRoots,
                         ::testing::ValuesIn(kIntegratorNames),
                         [](const auto& info) { return std::string(info.param); });
INSTANTIATE_TEST_SUITE_P(AllIntegrators, EveryIntegratorRootEvents,
                         ::testing::ValuesIn(kIntegratorNames),
                         [](const auto& info) { return std::string(info.param); });

// ---- method-specific checks ---------------------------------------------------------

double rk4_error(double h, double t_end) {
  IntegratorOptions options;
  options.h = h;
  const IntegrationResult result = run("rk4", options, ForcedDecay{}, 0.0, {1.0}, t_end);
  return std::abs(result.x_stop[0] - ForcedDecay::exact(t_end, 1.0));
}

TEST(Rk4, MeasuredOrderIsFour) {
  // e(h) / e(h/2) -> 2^4 = 16 for a 4th-order method.
  const double ratio = rk4_error(0.02, 2.0) / rk4_error(0.01, 2.0);
  RecordProperty("order_ratio", std::to_string(ratio));
  EXPECT_GE(ratio, 14.0);
  EXPECT_LE(ratio, 18.0);

  const double oscillator_error_h = std::abs(
      run("rk4", IntegratorOptions{.h = 0.04}, Oscillator{}, 0.0, {1.0, 0.0}, 4.0).x_stop[0] -
      std::cos(4.0));
  const double oscillator_error_h2 = std::abs(
      run("rk4", IntegratorOptions{.h = 0.02}, Oscillator{}, 0.0, {1.0, 0.0}, 4.0).x_stop[0] -
      std::cos(4.0));
  EXPECT_GE(oscillator_error_h / oscillator_error_h2, 14.0);
  EXPECT_LE(oscillator_error_h / oscillator_error_h2, 18.0);
}

// A forced Van der Pol oscillator: nonlinear and time-dependent, so that every stage's
// state and time enter the result.
class ForcedVanDerPol final : public OdeSystem {
 public:
  std::size_t dimension() const override { return 2; }
  void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override {
    dxdt[0] = x[1];
    dxdt[1] = 1.5 * (1.0 - x[0] * x[0]) * x[1] - x[0] + std::sin(3.0 * t);
  }
};

TEST(Rk4, StepsAreThoseOfBoostOdeintsRunge_kutta4BitForBit) {
  // The engine's rk4 writes the classical tableau out; Boost.Odeint's runge_kutta4 on the
  // same grid t0 + k h is the independent implementation it must equal, bit for bit.
  const double t0 = 0.3, h = 0.01;
  const int steps = 500;
  const double t_end = t0 + steps * h;
  const ForcedVanDerPol system;
  const IntegrationResult result = run("rk4", IntegratorOptions{.h = h}, system, t0, {2.0, -0.5}, t_end);

  using State = std::vector<double>;
  const auto sys = [&](const State& x, State& dxdt, double t) { system.rhs(t, x, dxdt); };
  boost::numeric::odeint::runge_kutta4<State> stepper;
  State x = {2.0, -0.5}, dxdt(2), x_new(2);
  double t = t0;
  for (int k = 1; k <= steps; ++k) {
    const double t_new = k == steps ? t_end : t0 + k * h;
    sys(x, dxdt, t);
    stepper.do_step(sys, x, dxdt, t, x_new, t_new - t);
    x = x_new;
    t = t_new;
  }
  ASSERT_EQ(result.stop, StopReason::kReachedEnd);
  ASSERT_EQ(result.x_stop.size(), 2u);
  EXPECT_EQ(result.x_stop[0], x[0]);
  EXPECT_EQ(result.x_stop[1], x[1]);
  EXPECT_EQ(result.stats.rhs_evals, 4 * steps + 1);
}

TEST(Rk4, HermiteOutputIsFourthOrderToo) {
  // Outputs between steps come from the cubic Hermite interpolant, O(h^4) as well.
  auto output_error = [](double h) {
    IntegratorOptions options;
    options.h = h;
    const std::vector<double> grid = linspace(0.0, 2.0, 77);
    const IntegrationResult r = run("rk4", options, Oscillator{}, 0.0, {1.0, 0.0}, 2.0, grid);
    double worst = 0.0;
    for (std::size_t i = 0; i < grid.size(); ++i) {
      worst = std::max(worst, std::abs(r.output.state(i)[0] - std::cos(grid[i])));
    }
    return worst;
  };
  const double ratio = output_error(0.04) / output_error(0.02);
  EXPECT_GE(ratio, 12.0);
  EXPECT_LE(ratio, 20.0);
}

TEST(Rk4, LastStepIsShortenedToHitTEnd) {
  IntegratorOptions options;
  options.h = 0.3;
  options.record_steps = true;
  const IntegrationResult r = run("rk4", options, ForcedDecay{}, 0.0, {1.0}, 1.0);
  EXPECT_EQ(r.steps.t, (std::vector<double>{0.0, 0.3, 2 * 0.3, 3 * 0.3, 1.0}));  // grid t0 + k h
  EXPECT_EQ(r.stats.steps, 4);
}

class AdaptiveConvergence : public ::testing::TestWithParam<std::string_view> {};

TEST_P(AdaptiveConvergence, ErrorFallsWithRtol) {
  const std::string_view name = GetParam();
  double previous = std::numeric_limits<double>::infinity();
  double error_at_tightest = 0.0;
  for (const double rtol : {1e-4, 1e-6, 1e-8, 1e-10}) {
    const IntegratorOptions options = options_for(name, rtol);
    const IntegrationResult result = run(name, options, Oscillator{}, 0.0, {1.0, 0.0}, 10.0);
    const std::vector<double> exact = Oscillator::exact(10.0);
    const double error = std::max(std::abs(result.x_stop[0] - exact[0]),
                                  std::abs(result.x_stop[1] - exact[1]));
    // Falls by at least 20x per 100x tolerance, and stays within the scaled bound.
    EXPECT_LT(error, previous / 20.0) << "rtol = " << rtol;
    EXPECT_LT(scaled_error(result.x_stop, exact, options, name), kGlobalErrorFactor)
        << "rtol = " << rtol;
    previous = error;
    error_at_tightest = error;
  }
  EXPECT_LT(error_at_tightest, 1e-7);
}

INSTANTIATE_TEST_SUITE_P(Adaptive, AdaptiveConvergence,
                         ::testing::Values("rk45", "cvode_bdf", "cvode_adams"),
                         [](const auto& info) { return std::string(info.param); });

// ---- per-component absolute tolerance -------------------------------------------------

class VectorAtol : public ::testing::TestWithParam<std::string_view> {};

// Components 1e6 apart in size. atol_i = 1e-2 rtol scale_i asks each for the relative
// accuracy rtol, which is what the same oscillators at equal size (small = 1) get from
// the scalar atol 1e-2 rtol: each component's error relative to its size must be that
// of the equal-size run (the weighted norms are the same; rounding alone differs). A
// scalar atol sized for the large components leaves the small, fast oscillator to the
// absolute tolerance alone: it comes out far less accurate.
TEST_P(VectorAtol, EveryComponentGetsItsOwnAccuracy) {
  const std::string_view name = GetParam();
  const double rtol = 1e-8;
  const double t_end = 3.0;
  IntegratorOptions options;
  options.rtol = rtol;
  options.atol = 1e-2 * rtol;

  auto relative_errors = [&](const TwoScaleOscillators& system, const IntegratorOptions& o) {
    const IntegrationResult r = run(name, o, system, 0.0, system.exact(0.0), t_end);
    const std::vector<double> exact = system.exact(t_end);
    const std::vector<double> scale = system.scale();
    std::vector<double> errors;
    for (std::size_t i = 0; i < 4; ++i) errors.push_back(std::abs(r.x_stop[i] - exact[i]) / scale[i]);
    return errors;
  };
  const std::vector<double> equal_size = relative_errors(TwoScaleOscillators(1.0), options);

  const TwoScaleOscillators system(1e-6);
  IntegratorOptions vector_options = options;
  for (const double s : system.scale()) vector_options.atol_vector.push_back(1e-2 * rtol * s);
  const std::vector<double> with_vector = relative_errors(system, vector_options);
  const std::vector<double> with_scalar = relative_errors(system, options);
  for (std::size_t i = 0; i < 4; ++i) {
    SCOPED_TRACE("component " + std::to_string(i));
    EXPECT_LE(with_vector[i], 1.2 * equal_size[i] + 1e3 * std::numeric_limits<double>::epsilon());
    EXPECT_LT(equal_size[i], 1e3 * rtol);  // BDF on the fast oscillator: ~1e2 rtol
  }
  std::printf("%s: error / size of y, u: vector atol %.2e %.2e, equal sizes %.2e %.2e, "
              "scalar atol %.2e %.2e\n",
              std::string(name).c_str(), with_vector[2], with_vector[3], equal_size[2], equal_size[3],
              with_scalar[2], with_scalar[3]);
  EXPECT_GT(std::max(with_scalar[2], with_scalar[3]), 100 * std::max(with_vector[2], with_vector[3]));
}

INSTANTIATE_TEST_SUITE_P(Adaptive, VectorAtol, ::testing::Values("cvode_bdf", "cvode_adams", "rk45"),
                         [](const auto& info) { return std::string(info.param); });

// rk45: equal entries in atol_vector are the scalar atol, step for step.
TEST(Rk45, UniformAtolVectorIsTheScalarAtol) {
  IntegratorOptions options = options_for("rk45", 1e-8);
  const IntegrationResult scalar = run("rk45", options, Oscillator{}, 0.0, {1.0, 0.0}, 10.0);
  options.atol_vector = {options.atol, options.atol};
  const IntegrationResult vector = run("rk45", options, Oscillator{}, 0.0, {1.0, 0.0}, 10.0);
  EXPECT_EQ(vector.stats.steps, scalar.stats.steps);
  EXPECT_EQ(vector.stats.rejected_steps, scalar.stats.rejected_steps);
  EXPECT_EQ(vector.x_stop, scalar.x_stop);
}

// ---- initial_time_scale -----------------------------------------------------------------

// The first step is estimated for [t0, t0 + initial_time_scale]: CVODE keeps it below a
// tenth of that interval (cvHin), rk45 within it.
TEST(InitialTimeScale, BoundsTheFirstStepOfTheAdaptiveMethods) {
  for (const std::string_view name : {"cvode_bdf", "cvode_adams", "rk45"}) {
    IntegratorOptions options = options_for(name, 1e-6);
    options.record_steps = true;
    const IntegrationResult free = run(name, options, ForcedDecay{}, 0.0, {1.0}, 10.0);
    options.initial_time_scale = 1e-6;
    const IntegrationResult scaled = run(name, options, ForcedDecay{}, 0.0, {1.0}, 10.0);
    const double bound = name == "rk45" ? 1e-6 : 1e-7;
    EXPECT_GT(free.steps.t[1], 10 * bound) << name;  // else the test shows nothing
    EXPECT_LE(scaled.steps.t[1], bound * (1 + 1e-12)) << name;
    EXPECT_NEAR(scaled.x_stop[0], ForcedDecay::exact(10.0, 1.0), 1e-4) << name;
  }
}

class StiffProblem : public ::testing::TestWithParam<bool> {};

TEST_P(StiffProblem, BdfNeedsFarFewerRhsEvaluationsThanRk45) {
  const bool analytic_jacobian = GetParam();
  const StiffLinear system(analytic_jacobian);
  IntegratorOptions options;
  options.rtol = 1e-6;
  options.atol = 1e-8;
  const std::vector<double> x0 = {1.0, 2.0};
  const std::vector<double> exact = StiffLinear::exact(10.0);

  const IntegrationResult bdf = run("cvode_bdf", options, system, 0.0, x0, 10.0);
  const IntegrationResult rk45 = run("rk45", options, system, 0.0, x0, 10.0);
  RecordProperty("bdf_rhs_evals", std::to_string(bdf.stats.rhs_evals));
  RecordProperty("rk45_rhs_evals", std::to_string(rk45.stats.rhs_evals));
  std::printf("stiff (analytic Jacobian: %d): cvode_bdf rhs_evals = %ld (steps %ld, jac %ld), "
              "rk45 rhs_evals = %ld (steps %ld, rejected %ld)\n",
              analytic_jacobian, bdf.stats.rhs_evals, bdf.stats.steps, bdf.stats.jacobian_evals,
              rk45.stats.rhs_evals, rk45.stats.steps, rk45.stats.rejected_steps);

  EXPECT_LE(10 * bdf.stats.rhs_evals, rk45.stats.rhs_evals);
  EXPECT_LT(scaled_error(bdf.x_stop, exact, options, "cvode_bdf"), kGlobalErrorFactor);
  EXPECT_LT(scaled_error(rk45.x_stop, exact, options, "rk45"), kGlobalErrorFactor);
  EXPECT_GT(bdf.stats.jacobian_evals, 0);
  if (analytic_jacobian) {
    EXPECT_EQ(system.jacobian_calls, bdf.stats.jacobian_evals);
  } else {
    EXPECT_EQ(system.jacobian_calls, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Jacobian, StiffProblem, ::testing::Bool(),
                         [](const auto& info) {
                           return info.param ? "Analytic" : "DifferenceQuotient";
                         });

TEST(Cvode, ErrorCarriesFlagNameAndTime) {
  IntegratorOptions options = options_for("cvode_bdf", 1e-6);
  options.rtol = options.atol = 1e-300;  // below round-off: CVODE refuses (CV_TOO_MUCH_ACC)
  try {
    run("cvode_bdf", options, ForcedDecay{}, 0.0, {1.0}, 2.0);
    FAIL() << "expected IntegrationError";
  } catch (const IntegrationError& e) {
    EXPECT_EQ(e.flag().rfind("CV_", 0), 0u) << e.flag();
    const std::string what = e.what();
    EXPECT_NE(what.find("cvode_bdf"), std::string::npos) << what;
    EXPECT_NE(what.find("at t = "), std::string::npos) << what;
    EXPECT_NE(what.find("CVODE"), std::string::npos) << "CVODE's own message: " << what;
  }
}

// y' = -50 (y - cos t) - sin t, y(0) = 1: y = cos t. The RHS is NaN more than 0.1 away
// from that solution, which the true solution never is but a first trial step of 1 s
// is (y(0) + h y'(0) = 1 against cos 1 = 0.54). CVODE is told the failure is
// recoverable and retries with a smaller step: the run ends ok, on the solution.
class NanAwayFromCosine final : public OdeSystem {
 public:
  std::size_t dimension() const override { return 1; }
  void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override {
    dxdt[0] = std::abs(x[0] - std::cos(t)) > 0.1 ? std::numeric_limits<double>::quiet_NaN()
                                                   : -50.0 * (x[0] - std::cos(t)) - std::sin(t);
  }
};

TEST(Cvode, NonFiniteRhsIsRecoverable) {
  for (const std::string_view name : {"cvode_bdf", "cvode_adams"}) {
    IntegratorOptions options = options_for(name, 1e-8);
    options.h_initial = 1.0;
    const IntegrationResult r = run(name, options, NanAwayFromCosine{}, 0.0, {1.0}, 3.0, {3.0});
    ASSERT_EQ(r.output.size(), 1u) << name;
    EXPECT_NEAR(r.output.x[0], std::cos(3.0), 1e-6) << name;
  }
}

// A RHS that stays NaN past t = 1 ends the run with NON_FINITE, not a bare CVODE flag.
TEST(Cvode, PersistentNonFiniteRhsEndsNonFinite) {
  for (const std::string_view name : {"cvode_bdf", "cvode_adams"}) {
    try {
      run(name, options_for(name, 1e-6), BreaksAtTime(1.0, false), 0.0, {0.0}, 2.0, {0.5, 1.0, 1.5});
      FAIL() << name << ": expected IntegrationError";
    } catch (const IntegrationError& e) {
      EXPECT_EQ(e.code(), RunStatus::Code::kNonFinite) << e.what();
      EXPECT_EQ(e.flag(), "NON_FINITE") << e.what();
      EXPECT_NE(std::string(e.what()).find("right-hand side"), std::string::npos) << e.what();
      EXPECT_NEAR(e.t_reached(), 1.0, 1e-6) << e.what();
      ASSERT_EQ(e.output().size(), 2u) << name;  // 0.5 and 1.0, both finite
      EXPECT_NEAR(e.output().x[1], 1.0, 1e-6);
    }
  }
}

TEST(Cvode, HMaxIsHonoured) {
  IntegratorOptions options = options_for("cvode_adams", 1e-6);
  options.h_max = 0.01;
  options.record_steps = true;
  const IntegrationResult r = run("cvode_adams", options, ForcedDecay{}, 0.0, {1.0}, 1.0);
  EXPECT_GE(r.stats.steps, 100);
  for (std::size_t i = 1; i < r.steps.size(); ++i) {
    EXPECT_LE(r.steps.t[i] - r.steps.t[i - 1], 0.01 * (1 + 1e-12));
  }
}

TEST(Rk45, HMaxAndHInitialAreHonoured) {
  IntegratorOptions options = options_for("rk45", 1e-6);
  options.h_max = 0.01;
  options.h_initial = 1e-4;
  options.record_steps = true;
  const IntegrationResult r = run("rk45", options, ForcedDecay{}, 0.0, {1.0}, 1.0);
  ASSERT_GE(r.steps.size(), 2u);
  EXPECT_DOUBLE_EQ(r.steps.t[1], 1e-4);
  for (std::size_t i = 1; i < r.steps.size(); ++i) {
    EXPECT_LE(r.steps.t[i] - r.steps.t[i - 1], 0.01 * (1 + 1e-12));
  }
}

// ---- configuration and argument errors ----------------------------------------------

std::string invalid_argument_message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no std::invalid_argument>";
}

TEST(MakeIntegrator, KnowsTheFourNames) {
  for (std::string_view name : kIntegratorNames) {
    EXPECT_EQ(make_integrator(name, {})->name(), name);
  }
}

TEST(MakeIntegrator, UnknownNameListsTheValidOnes) {
  const std::string message = invalid_argument_message([] { make_integrator("euler", {}); });
  EXPECT_NE(message.find("euler"), std::string::npos) << message;
  for (std::string_view name : kIntegratorNames) {
    EXPECT_NE(message.find(name), std::string::npos) << message;
  }
}

// The registry's facts are true to the integrators' behaviour: a fixed-step method
// ignores rtol and shows its order on halving h; an adaptive one follows rtol; only the
// methods that use a Jacobian evaluate one.
TEST(IntegratorRegistry, FactsMatchBehaviour) {
  const ForcedDecay system;
  const std::vector<double> x0 = {1.0};
  const double t_end = 2.0, exact = ForcedDecay::exact(t_end, 1.0);
  for (const IntegratorInfo& info : integrator_registry()) {
    EXPECT_EQ(&integrator_info(info.name), &info);
    EXPECT_EQ(find_integrator(info.name), &info);
    const auto error_at = [&](double rtol, double h) {
      IntegratorOptions o;
      o.rtol = rtol;
      o.atol = rtol * 1e-2;
      o.h = h;
      return std::abs(make_integrator(info.name, o)->integrate(system, 0.0, x0, t_end, {}).x_stop[0] - exact);
    };
    if (info.adaptive) {
      EXPECT_LT(error_at(1e-10, 1e-2), 1e-3 * error_at(1e-4, 1e-2)) << info.name;
    } else {
      EXPECT_EQ(error_at(1e-10, 0.1), error_at(1e-4, 0.1)) << info.name;
      const double order = std::log2(error_at(1e-6, 0.02) / error_at(1e-6, 0.01));
      EXPECT_NEAR(order, info.order, 0.2) << info.name;
    }
  }
  EXPECT_EQ(find_integrator("euler"), nullptr);
  EXPECT_EQ(integrator_names(), "cvode_bdf, cvode_adams, rk45, rk4");

  // HIRES has an analytic Jacobian: only the methods that use one evaluate it.
  const testset::TestProblem& hires = *testset::find_problem("hires");
  for (const IntegratorInfo& info : integrator_registry()) {
    IntegratorOptions o;
    o.rtol = 1e-4;
    o.h = 1e-3;
    const IntegrationResult r = make_integrator(info.name, o)->integrate(*hires.system, 0.0, hires.y0, 1.0, {});
    EXPECT_EQ(r.stats.jacobian_evals > 0, info.uses_jacobian) << info.name;
  }
}

TEST(IntegratorOptions, InvalidValuesAreNamed) {
  struct Case {
    std::function<void(IntegratorOptions&)> set;
    std::string key;
    std::string value;
  };
  const std::vector<Case> cases = {
      {[](IntegratorOptions& o) { o.rtol = -1e-6; }, "rtol", "-9.99"},  // printed with 17 digits
      {[](IntegratorOptions& o) { o.atol = 0.0; }, "atol", "0"},
      {[](IntegratorOptions& o) { o.h = std::numeric_limits<double>::quiet_NaN(); }, "h", "nan"},
      {[](IntegratorOptions& o) { o.max_steps = 0; }, "max_steps", "0"},
      {[](IntegratorOptions& o) { o.h_max = -1.0; }, "h_max", "-1"},
      {[](IntegratorOptions& o) { o.root_time_tol = 0.0; }, "root_time_tol", "0"},
      {[](IntegratorOptions& o) { o.atol_vector = {1e-8, -1e-6}; }, "atol_vector[1]", "-9.99"},
      {[](IntegratorOptions& o) { o.atol_vector = {0.0}; }, "atol_vector[0]", "0"},
      {[](IntegratorOptions& o) { o.atol_vector = {HUGE_VAL}; }, "atol_vector[0]", "inf"},
  };
  for (const Case& c : cases) {
    IntegratorOptions options;
    c.set(options);
    for (std::string_view name : kIntegratorNames) {
      const std::string message = invalid_argument_message([&] { make_integrator(name, options); });
      EXPECT_NE(message.find(c.key + " = " + c.value), std::string::npos)
          << name << ": " << message;
    }
  }
}

TEST(Integrate, InvalidArgumentsAreNamed) {
  const auto integrator = make_integrator("rk45", {});
  const ForcedDecay system;
  const std::vector<double> x0 = {1.0};
  EXPECT_NE(invalid_argument_message([&] {
              integrator->integrate(system, 0.0, std::vector{1.0, 2.0}, 1.0, {});
            }).find("x0 has size 2"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([&] { integrator->integrate(system, 1.0, x0, 1.0, {}); })
                .find("t_end > t0"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([&] {
              integrator->integrate(system, 0.0, x0, 1.0, std::vector{0.5, 0.2});
            }).find("non-decreasing"),
            std::string::npos);
  EXPECT_NE(invalid_argument_message([&] {
              integrator->integrate(system, 0.0, x0, 1.0, std::vector{0.5, 1.5});
            }).find("output_times[1] = 1.5"),
            std::string::npos);
  IntegratorOptions two_atols;
  two_atols.atol_vector = {1e-8, 1e-8};
  for (std::string_view name : kIntegratorNames) {
    const std::string message = invalid_argument_message(
        [&] { make_integrator(name, two_atols)->integrate(system, 0.0, x0, 1.0, {}); });
    EXPECT_NE(message.find(std::string(name) +
                           "::integrate: IntegratorOptions.atol_vector has 2 entries, the "
                           "system has dimension 1"),
              std::string::npos)
        << message;
  }
}

// ---- plain data types ---------------------------------------------------------------

TEST(IntegratorStats, SumsEveryField) {
  IntegratorStats a{1, 2, 3, 4, 5, 6, 7, 8, 0.5};
  const IntegratorStats b{10, 20, 30, 40, 50, 60, 70, 80, 0.25};
  a += b;
  EXPECT_EQ(a.steps, 11);
  EXPECT_EQ(a.rejected_steps, 22);
  EXPECT_EQ(a.rhs_evals, 33);
  EXPECT_EQ(a.jacobian_evals, 44);
  EXPECT_EQ(a.nonlinear_iterations, 55);
  EXPECT_EQ(a.nonlinear_convergence_failures, 66);
  EXPECT_EQ(a.root_evals, 77);
  EXPECT_EQ(a.events, 88);
  EXPECT_DOUBLE_EQ(a.wall_time_s, 0.75);
}

TEST(Trajectory, PushAndAppend) {
  Trajectory a;
  a.push(0.0, std::vector{1.0, 2.0});
  a.push(1.0, std::vector{3.0, 4.0});
  EXPECT_EQ(a.dim, 2u);
  EXPECT_THROW(a.push(2.0, std::vector{1.0}), std::invalid_argument);

  Trajectory b;
  b.push(2.0, std::vector{5.0, 6.0});
  a.append(b);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a.t, (std::vector{0.0, 1.0, 2.0}));
  EXPECT_EQ(a.state(2)[1], 6.0);

  Trajectory wrong;
  wrong.push(3.0, std::vector{1.0});
  EXPECT_THROW(a.append(wrong), std::invalid_argument);
}

}  // namespace
}  // namespace quadsim
