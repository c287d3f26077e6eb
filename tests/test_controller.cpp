// Backstepping sliding-mode controller (docs/model.md §4): formulas and closed-loop convergence.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "quadsim/controllers/backstepping_smc.hpp"
#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/simulation.hpp"

namespace quadsim {
namespace {

BacksteppingSmc make_controller(ReachingLaw law, Switching sw = Switching::kTanh) {
  SmcParams p;
  p.reaching_law = law;
  p.switching = sw;
  return BacksteppingSmc(p, QuadrotorParams{}, Friction::kSquared);
}

// Error of v against tanh(x) in units of the double spacing at the result, the reference
// taken in long double (64-bit significand).
double tanh_error_ulps(double x, double v) {
  const long double exact = tanhl(static_cast<long double>(x));
  const double rounded = static_cast<double>(exact);
  const double ulp = std::nextafter(std::abs(rounded), HUGE_VAL) - std::abs(rounded);
  return rounded == 0.0 ? std::abs(v) : static_cast<double>(fabsl(static_cast<long double>(v) - exact) / ulp);
}

// The boundary layer's tanh (controllers/boundary_layer.cpp) is within 2.5 ulp of the exact
// value over the whole range: the branch at |x| = 0.55, the reduction steps of
// expm1(2|x|) at multiples of ln 2 / 2, and the cap at 19.5. libm's tanh itself is off by
// up to 2.2 ulp on the same points, so the two may differ by 4.
TEST(BoundaryLayerTanh, WithinTwoAndAHalfUlpOfTheExactValue) {
  double worst = 0.0, worst_libm = 0.0;
  for (int i = -400000; i <= 400000; ++i) {
    const double x = i * 6.25e-5;  // [-25, 25]
    worst = std::max(worst, tanh_error_ulps(x, boundary_layer_tanh(x)));
    const double libm = std::tanh(x);
    const double ulp = std::nextafter(std::abs(libm), HUGE_VAL) - std::abs(libm);
    worst_libm = std::max(worst_libm, libm == 0.0 ? 0.0 : std::abs(boundary_layer_tanh(x) - libm) / ulp);
  }
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < 400000; ++i) {
    const double x = unit(rng) * std::pow(10.0, 4.0 * unit(rng) - 2.0);  // 1e-6 .. 100, both signs
    worst = std::max(worst, tanh_error_ulps(x, boundary_layer_tanh(x)));
  }
  EXPECT_LE(worst, 2.5);
  EXPECT_GT(worst, 0.5);  // not correctly rounded: the bound is a measured one
  EXPECT_LE(worst_libm, 4.0);
  EXPECT_EQ(boundary_layer_tanh(0.0), 0.0);
  EXPECT_TRUE(std::signbit(boundary_layer_tanh(-0.0)));
  EXPECT_EQ(boundary_layer_tanh(30.0), 1.0);
  EXPECT_EQ(boundary_layer_tanh(-19.5), -1.0);
  EXPECT_EQ(boundary_layer_tanh(-19.5), std::tanh(-19.5));
  EXPECT_EQ(boundary_layer_tanh(HUGE_VAL), 1.0);
  EXPECT_EQ(boundary_layer_tanh(-HUGE_VAL), -1.0);
  EXPECT_TRUE(std::isnan(boundary_layer_tanh(std::nan(""))));
}

// The six-channel form (two SSE2 lanes at a time) gives the very doubles of the scalar
// form, so a value does not depend on the path that computed it; it is odd exactly.
TEST(BoundaryLayerTanh, SixAtOnceAreTheScalarValuesBitForBit) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  long mismatches = 0, asymmetric = 0;
  for (int i = 0; i < 100000; ++i) {
    std::array<double, 6> x, y;
    for (double& v : x) v = unit(rng) * std::pow(10.0, 4.0 * unit(rng) - 2.0);
    if (i == 0) x = {0.0, -0.0, 0.55, -0.55, 19.5, -1e300};
    if (i == 1) x = {0.0, -20.0, 19.5, -0.0, 1e300, -19.5};  // pairs the kernel skips
    if (i == 2) x = {0.0, 0.3, -19.5, 19.4, -0.0, -0.0};
    boundary_layer_tanh(x, y);
    for (int j = 0; j < 6; ++j) {
      const double one = boundary_layer_tanh(x[j]);
      if (std::memcmp(&one, &y[j], sizeof one) != 0) ++mismatches;
      if (boundary_layer_tanh(-x[j]) != -one) ++asymmetric;
    }
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_EQ(asymmetric, 0);
  std::array<double, 6> y;
  boundary_layer_tanh({std::nan(""), 1.0, -HUGE_VAL, HUGE_VAL, 0.1, std::nan("")}, y);
  EXPECT_TRUE(std::isnan(y[0]));
  EXPECT_TRUE(std::isnan(y[5]));
  EXPECT_EQ(y[1], boundary_layer_tanh(1.0));
  EXPECT_EQ(y[2], -1.0);
  EXPECT_EQ(y[3], 1.0);
  EXPECT_EQ(y[4], boundary_layer_tanh(0.1));
}

TEST(ReachingLaw, FormulasOfSpec43) {
  const double S = -0.3;
  EXPECT_DOUBLE_EQ(make_controller(ReachingLaw::kNominal).reaching_gain(channel::kX, S, 7.0), 2.0);
  EXPECT_DOUBLE_EQ(make_controller(ReachingLaw::kAdaptive).reaching_gain(channel::kX, S, 7.0), 1.5 * 0.3);
  EXPECT_DOUBLE_EQ(make_controller(ReachingLaw::kAdaptive).reaching_gain(channel::kPhi, S, 7.0), 2.0 * 0.3);
  EXPECT_DOUBLE_EQ(make_controller(ReachingLaw::kAdaptiveOffset).reaching_gain(channel::kZ, S, 7.0),
                   2.0 + 1.5 * 0.3);
  EXPECT_DOUBLE_EQ(make_controller(ReachingLaw::kAdaptiveIntegral).reaching_gain(channel::kZ, S, 7.0), 7.0);
}

TEST(ReachingLaw, IntegralLawStateDerivativeIsKbarAbsS) {
  Scenario sc = paper_scenario(ReachingLaw::kAdaptiveIntegral);
  const ClosedLoop loop(sc);
  ASSERT_EQ(loop.dimension(), 22u);
  std::vector<double> x = loop.initial_state();
  for (int j = 0; j < 6; ++j) EXPECT_DOUBLE_EQ(x[16 + j], 2.0);
  x[plant_index::kX] = 0.4;
  x[plant_index::kZDot] = -0.2;
  std::vector<double> dx(x.size());
  loop.rhs(1.0, x, dx);
  const Diagnostics d = loop.diagnostics(1.0, x);
  for (int j = 0; j < 6; ++j) EXPECT_DOUBLE_EQ(dx[16 + j], sc.controller.kbar[j] * std::abs(d.S[j])) << j;
}

TEST(SwitchingFunction, SignSatTanh) {
  const auto sign = make_controller(ReachingLaw::kNominal, Switching::kSign);
  const auto sat = make_controller(ReachingLaw::kNominal, Switching::kSat);
  const auto th = make_controller(ReachingLaw::kNominal, Switching::kTanh);
  EXPECT_EQ(sign.switching_function(-1e-9), -1.0);
  EXPECT_EQ(sign.switching_function(0.0), 0.0);
  EXPECT_EQ(sign.switching_function(3.0), 1.0);
  EXPECT_DOUBLE_EQ(sat.switching_function(0.004), 0.4);
  EXPECT_DOUBLE_EQ(sat.switching_function(-0.5), -1.0);
  EXPECT_DOUBLE_EQ(th.switching_function(0.005), std::tanh(0.5));
}

TEST(AttitudeInversion, ReproducesVirtualControlsWhenNotClamped) {
  const auto ctl = make_controller(ReachingLaw::kNominal);
  for (double psi : {0.0, 0.4, -1.2, 2.5}) {
    for (auto [ux, uy] : {std::pair{0.1, -0.2}, std::pair{-0.3, 0.05}, std::pair{0.0, 0.35}}) {
      const auto [phi, theta] = ctl.attitude_command(ux, uy, psi);
      // x and y rows of the rotation: the plant's force directions (docs/model.md §3.1).
      const double fx = std::cos(phi) * std::sin(theta) * std::cos(psi) + std::sin(phi) * std::sin(psi);
      const double fy = std::cos(phi) * std::sin(theta) * std::sin(psi) - std::sin(phi) * std::cos(psi);
      EXPECT_NEAR(fx, ux, 1e-14);
      EXPECT_NEAR(fy, uy, 1e-14);
    }
  }
}

TEST(AttitudeInversion, ClampsAtTiltMax) {
  const auto ctl = make_controller(ReachingLaw::kNominal);
  const auto [phi, theta] = ctl.attitude_command(5.0, -5.0, 0.0);
  EXPECT_NEAR(phi, 35.0 * M_PI / 180.0, 1e-14);
  EXPECT_NEAR(theta, 35.0 * M_PI / 180.0, 1e-14);
}

TEST(RotorResidual, FromThrustAndYawMatchesAllocation) {
  const QuadrotorParams p;
  const auto ctl = make_controller(ReachingLaw::kNominal);
  const RotorAllocation alloc{p};
  const double u1 = 5.2, u4 = 0.003;
  EXPECT_NEAR(ctl.residual_from_thrust_and_yaw(u1, u4), rotor_speed_residual(alloc.rotor_speeds({u1, 0, 0, u4})),
              1e-10);
}

TEST(Controller, SurfaceDefinitionAndCancellationAtRest) {
  // At hover on a constant reference the controller must command U1 = m g / cc with
  // the S-dependent terms only (docs/model.md §4 formulas checked by hand).
  Scenario sc = paper_scenario();
  set_key(sc, "reference.helix.angular_rate", 0.0);  // x_d = 0, y_d = radius
  set_key(sc, "reference.helix.climb_rate", 0.0);
  set_key(sc, "scenario.disturbance_amplitude", 0.0);
  const ClosedLoop loop(sc);
  std::vector<double> x = loop.initial_state();
  x[plant_index::kZ] = -0.1;  // e_z = 0.1, S_z = -c e = -0.2
  const Diagnostics d = loop.diagnostics(0.0, x);
  const double Sz = -2.0 * 0.1;
  EXPECT_NEAR(d.S[channel::kZ], Sz, 1e-15);
  const double wz = -2.0 * std::tanh(Sz / 0.01) - 2.0 * Sz;  // e_dot = 0, z_d_ddot = 0
  EXPECT_NEAR(d.applied[0], 0.486 * (wz + 9.81), 1e-12);
  EXPECT_NEAR(d.S[channel::kY], -2.0 * 1.0, 1e-15);  // y_d = 1
}

// With no disturbance and a constant reference every reaching law with tanh drives
// the tracking errors and the surfaces to zero. The boundary layer is widened to
// epsilon = 0.5: with the default epsilon = 0.01 (docs/model.md §11) the x and y loops' gain near S = 0,
// q0/epsilon + k = 202 1/s, lies far beyond the 20 rad/s attitude command filter and
// they settle into a limit cycle of ~2e-3 m (ConvergenceTest.PaperEpsilonLimitCycle).
class ConvergenceTest : public ::testing::TestWithParam<ReachingLaw> {};

TEST_P(ConvergenceTest, ErrorsAndSurfacesDecay) {
  Scenario sc = paper_scenario(GetParam());
  set_key(sc, "scenario.disturbance_amplitude", 0.0);
  // x_d = 0, y_d = 0.5: the helix standing still, at yaw 0.3 rad
  set_key(sc, "reference.helix.radius", 0.5);
  set_key(sc, "reference.helix.angular_rate", 0.0);
  set_key(sc, "reference.helix.climb_rate", 0.0);
  set_key(sc, "reference.helix.yaw", 0.3);
  sc.initial_state[plant_index::kX] = 0.4;
  sc.initial_state[plant_index::kZ] = -0.6;
  sc.controller.epsilon = 0.5;
  sc.integrator_options.rtol = 1e-10;
  sc.integrator_options.atol = 1e-12;
  const RunResult run = simulate(sc);
  ASSERT_TRUE(run.status.ok()) << run.status.text();
  const std::size_t last = run.t.size() - 1;
  EXPECT_DOUBLE_EQ(run.t[last], 20.0);
  // Initial errors are O(1): they must fall below 1e-6.
  EXPECT_GT(std::abs(run.reference(0, 4) - run.state(0, 8)), 0.4);
  for (int axis = 0; axis < 3; ++axis) {
    const double e = run.reference(last, 3 + axis) - run.state(last, 6 + 2 * axis);
    EXPECT_LT(std::abs(e), 1e-6) << "position axis " << axis;
  }
  EXPECT_LT(std::abs(0.3 - run.state(last, 4)), 1e-6) << "yaw";
  for (int j = 0; j < 6; ++j) EXPECT_LT(std::abs(run.surface(last, j)), 1e-6) << "S_" << kChannelNames[j];
}

// The limit cycle itself, so that the note above stays true: with epsilon = 0.01 the
// nominal law leaves x, y oscillating with an amplitude of millimetres while z and yaw
// converge.
TEST(ConvergenceTest, PaperEpsilonLimitCycle) {
  Scenario sc = paper_scenario(ReachingLaw::kNominal);
  set_key(sc, "scenario.disturbance_amplitude", 0.0);
  set_key(sc, "reference.helix.radius", 0.5);
  set_key(sc, "reference.helix.angular_rate", 0.0);
  set_key(sc, "reference.helix.climb_rate", 0.0);
  set_key(sc, "reference.helix.yaw", 0.3);
  sc.initial_state[plant_index::kX] = 0.4;
  sc.initial_state[plant_index::kZ] = -0.6;
  sc.integrator_options.rtol = 1e-10;
  sc.integrator_options.atol = 1e-12;
  const RunResult run = simulate(sc);
  ASSERT_TRUE(run.status.ok()) << run.status.text();
  double amplitude = 0.0;
  for (std::size_t i = 1500; i < run.t.size(); ++i)
    amplitude = std::max(amplitude, std::abs(run.reference(i, 3) - run.state(i, 6)));
  EXPECT_GT(amplitude, 1e-4);
  EXPECT_LT(amplitude, 1e-2);
  const std::size_t last = run.t.size() - 1;
  EXPECT_LT(std::abs(run.reference(last, 5) - run.state(last, 10)), 1e-6);
  EXPECT_LT(std::abs(0.3 - run.state(last, 4)), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(AllLaws, ConvergenceTest,
                         ::testing::Values(ReachingLaw::kNominal, ReachingLaw::kAdaptive, ReachingLaw::kAdaptiveOffset,
                                           ReachingLaw::kAdaptiveIntegral),
                         [](const auto& info) { return std::string(kReachingLawNames[static_cast<int>(info.param)]); });

}  // namespace
}  // namespace quadsim
