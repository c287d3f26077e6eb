// The closed loop's analytic Jacobian (docs/model.md §8.1, integrator.jacobian = "analytic"):
// against central differences of ClosedLoop::rhs at random seeded states for every reaching
// law, switching function, actuator and friction form; cvode_bdf runs with it against runs
// with CVODE's difference quotients; and CVODE's counters showing which one it used.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/integrators/registry.hpp"

namespace quadsim {
namespace {

using Combination = std::tuple<ReachingLaw, Switching, ActuatorKind, Friction>;

Scenario scenario_for(const Combination& c) {
  Scenario sc = paper_scenario(std::get<0>(c));
  sc.controller.switching = std::get<1>(c);
  sc.actuator.kind = std::get<2>(c);
  sc.friction = std::get<3>(c);
  // Rotor limits the random states run into from both sides (the defaults 0 and 400 rad/s
  // put the lower one on top of the clamp of the squared speed at 0).
  sc.actuator.omega_min = 100.0;
  sc.actuator.omega_max = 300.0;
  // A boundary layer as wide as the random surfaces, so that both the layer and its
  // outside are sampled (the default 0.01 would leave sat and tanh saturated nearly always).
  sc.controller.epsilon = 0.5;
  sc.jacobian = JacobianSource::kAnalytic;
  return sc;
}

// The kinks of the right-hand side (docs/model.md §8.1) as signed offsets z - z_kink of
// the RHS's own intermediate values (ClosedLoop::prepare and the controller), with the
// kind of branch each one selects. The same list, in the same order, at every state.
enum class Kink { kPlain, kLayer, kTilt, kRotor };
struct KinkOffsets {
  std::vector<double> offset;
  std::vector<Kink> kind;
  std::vector<int> clamp;  // offsets of one clamp (lower and upper limit) share the number
  // `limit_of_previous`: the other limit of the clamp just added.
  void add(double value, Kink k = Kink::kPlain, bool limit_of_previous = false) {
    clamp.push_back(limit_of_previous ? clamp.back() : static_cast<int>(clamp.size()));
    offset.push_back(value);
    kind.push_back(k);
  }
};

KinkOffsets kink_offsets(const ClosedLoop& loop, double t, std::span<const double> x) {
  const Scenario& sc = loop.scenario();
  const SmcParams& cp = sc.controller;
  ClosedLoop::Prepared p;
  loop.prepare(t, x, p);
  ControlCommand out;
  loop.controller().finish(p.inputs, p.control, p.control.smooth_sw, out);
  KinkOffsets k;
  for (int j = 0; j < kChannelCount; ++j) {
    const double S = p.control.channel[j].S;
    k.add(S);                                                              // |S| of the adaptive laws, sign
    if (cp.switching == Switching::kSat) k.add(std::abs(S) - cp.epsilon, Kink::kLayer);  // > 0: clamped
  }
  const QuadrotorParams& v = sc.vehicle;
  const ModelCoefficients a = model_coefficients(v);
  const double m = v.m, g = v.g;
  k.add(std::cos(x[plant_index::kPhi]) * std::cos(x[plant_index::kTheta]) - cp.cos_tilt_floor);
  const double w_z = -p.control.q[channel::kZ] * p.control.smooth_sw[channel::kZ] + p.control.base[channel::kZ];
  const double u1_raw = m / p.control.cc * (w_z - a.a11 * x[plant_index::kZDot] + g);
  k.add(u1_raw);
  k.add(u1_raw - cp.thrust_floor_factor * m * g);
  const double s_max = std::sin(cp.tilt_max_deg * std::numbers::pi / 180.0);
  const double sp = p.inputs.reference.sin_psi, cps = p.inputs.reference.cos_psi;
  k.add(std::abs(out.ux * sp - out.uy * cps) - s_max, Kink::kTilt);                          // > 0: clamped
  k.add(std::abs((out.ux * cps + out.uy * sp) / std::cos(out.phi_r)) - s_max, Kink::kTilt);
  const Actuator& act = loop.actuator();
  if (act.kind() != ActuatorKind::kDcMotor) {  // Om_hat's two roots
    k.add(out.u[0] / (4.0 * v.Kp) + out.u[3] / (4.0 * v.Kd));
    k.add(out.u[0] / (4.0 * v.Kp) - out.u[3] / (4.0 * v.Kd));
  }
  const std::array<double, 4> s_cmd = act.allocation().squared_speeds(out.u);
  for (int i = 0; i < 4; ++i) {
    const double speed = std::sqrt(std::max(s_cmd[i], 0.0));
    switch (act.kind()) {
      case ActuatorKind::kIdeal:
        k.add(-s_cmd[i], Kink::kRotor);  // > 0: squared speed clamped at 0
        break;
      case ActuatorKind::kSaturated:
        k.add(s_cmd[i]);
        k.add(sc.actuator.omega_min - speed, Kink::kRotor);
        k.add(speed - sc.actuator.omega_max, Kink::kRotor, true);
        break;
      case ActuatorKind::kDcMotor: {
        k.add(s_cmd[i]);
        const DcMotorParams& mp = sc.actuator.motor;
        const double om = x[loop.layout().rotor_offset + i];
        const double v_raw = (mp.beta0 + mp.beta1 * speed + mp.beta2 * speed * speed + mp.k_m * (speed - om)) / mp.b;
        k.add(mp.v_min - v_raw, Kink::kRotor);  // > 0: voltage clamped
        k.add(v_raw - mp.v_max, Kink::kRotor, true);
        break;
      }
    }
  }
  return k;
}

// Which side of the clamps the accepted samples lay on, so that a test over random states
// can show that it saw both branches of each kind: clamped (some offset of a clamp > 0)
// and free (every offset of a clamp < 0).
struct Branches {
  std::array<bool, 4> clamped{}, free{};  // by Kink
  void record(const KinkOffsets& k) {
    std::vector<bool> clamp_active(k.offset.size(), false);
    for (std::size_t i = 0; i < k.offset.size(); ++i)
      if (k.offset[i] > 0.0) clamp_active[k.clamp[i]] = true;
    for (std::size_t i = 0; i < k.offset.size(); ++i)
      (clamp_active[k.clamp[i]] ? clamped : free)[static_cast<int>(k.kind[i])] = true;
  }
  bool both(Kink kind) const { return clamped[static_cast<int>(kind)] && free[static_cast<int>(kind)]; }
};

// A random closed-loop state: angles within 0.6 rad, rates within 3 rad/s, positions
// within 1.5 m of the helix, velocities within 2 m/s; filter states, gains q_j in
// [0.5, 6], rotor speeds in [0, 400] rad/s.
std::vector<double> random_state(const ClosedLoop& loop, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> x(loop.dimension());
  for (int i = 0; i < 12; ++i) x[i] = (i % 2 == 0 ? (i < 6 ? 0.6 : 1.5) : (i < 6 ? 3.0 : 2.0)) * u(rng);
  x[12] = 0.5 * u(rng);
  x[13] = 3.0 * u(rng);
  x[14] = 0.5 * u(rng);
  x[15] = 3.0 * u(rng);
  const StateLayout& l = loop.layout();
  if (l.q_offset >= 0)
    for (int j = 0; j < kChannelCount; ++j) x[l.q_offset + j] = 3.25 + 2.75 * u(rng);
  if (l.rotor_offset >= 0)
    for (int i = 0; i < 4; ++i) x[l.rotor_offset + i] = 200.0 + 200.0 * u(rng);
  return x;
}

class JacobianAgainstDifferences : public ::testing::TestWithParam<Combination> {};

// Central differences with h_j = 1e-6 max(1, |x_j|), at states where no kink of the RHS
// lies within 1000 times the change of its offset across any difference step (a kink
// inside the step, or the curvature of sqrt near its clamp, would spoil the difference).
// The error of a central difference is the truncation h^2 f'''/6 plus the rounding of the
// terms of f_i, about 1e-16 |f_i| / h_j for terms of the size of f_i. The tolerance: 1e-6
// relative, plus 1e-6 of the row's largest scaled entry R_i = max_k |J_ik| max(1, |x_k|)
// and 1e-8 (1 + |f_i|) (a hundred times that rounding), both per unit of x_j's scale.
TEST_P(JacobianAgainstDifferences, AtRandomStates) {
  const Scenario sc = scenario_for(GetParam());
  const ClosedLoop loop(sc);
  ASSERT_TRUE(loop.has_jacobian());
  const std::size_t n = loop.dimension();
  const auto [law, switching, actuator, friction] = GetParam();
  std::mt19937_64 rng(20261215u + 97u * static_cast<unsigned>(law) + 13u * static_cast<unsigned>(switching) +
                      5u * static_cast<unsigned>(actuator) + static_cast<unsigned>(friction));
  std::uniform_real_distribution<double> time(0.0, 20.0);
  std::vector<double> jac(n * n), fd(n * n), f0(n), fp(n), fm(n);
  Branches seen;
  int accepted = 0, tried = 0;
  double worst = 0.0;  // largest error / tolerance
  while (accepted < 60 && tried < 3000) {
    ++tried;
    const double t = time(rng);
    const std::vector<double> x = random_state(loop, rng);
    const KinkOffsets k0 = kink_offsets(loop, t, x);
    std::vector<double> change(k0.offset.size(), 0.0);
    for (std::size_t j = 0; j < n; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(x[j]));
      std::vector<double> xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      loop.rhs(t, xp, fp);
      loop.rhs(t, xm, fm);
      for (std::size_t i = 0; i < n; ++i) fd[i * n + j] = (fp[i] - fm[i]) / (xp[j] - xm[j]);
      const KinkOffsets kp = kink_offsets(loop, t, xp), km = kink_offsets(loop, t, xm);
      for (std::size_t c = 0; c < change.size(); ++c)
        change[c] = std::max(change[c], std::abs(kp.offset[c] - km.offset[c]));
    }
    bool near_kink = false;
    for (std::size_t c = 0; c < change.size(); ++c) near_kink |= !(std::abs(k0.offset[c]) > 1e3 * change[c]);
    if (near_kink) continue;
    ++accepted;
    seen.record(k0);
    loop.rhs(t, x, f0);
    loop.jacobian(t, x, jac);
    for (std::size_t i = 0; i < n; ++i) {
      double row_scale = 0.0;
      for (std::size_t c = 0; c < n; ++c)
        row_scale = std::max(row_scale, std::abs(jac[i * n + c]) * std::max(1.0, std::abs(x[c])));
      for (std::size_t j = 0; j < n; ++j) {
        const double analytic = jac[i * n + j], difference = fd[i * n + j];
        const double tol = 1e-6 * std::abs(analytic) +
                           (1e-6 * row_scale + 1e-8 * (1.0 + std::abs(f0[i]))) / std::max(1.0, std::abs(x[j]));
        const double error = std::abs(analytic - difference);
        worst = std::max(worst, error / tol);
        ASSERT_LE(error, tol) << "d f_" << i << " / d x_" << j << " at t = " << t << ": analytic " << analytic
                              << ", central difference " << difference;
      }
    }
  }
  EXPECT_EQ(accepted, 60) << "too many samples near a kink (" << tried << " tried)";
  std::printf("worst error / tolerance %.3g over %d states (%d tried)\n", worst, accepted, tried);
  // The random states reach both sides of the clamps that matter for this combination.
  EXPECT_TRUE(seen.both(Kink::kTilt));
  EXPECT_TRUE(seen.both(Kink::kRotor));
  if (switching == Switching::kSat) {
    EXPECT_TRUE(seen.both(Kink::kLayer));
  }
}

std::string combination_name(const ::testing::TestParamInfo<Combination>& info) {
  const auto& [law, switching, actuator, friction] = info.param;
  return std::string(kReachingLawNames[static_cast<int>(law)]) + "_" +
         std::string(kSwitchingNames[static_cast<int>(switching)]) + "_" +
         std::string(kActuatorNames[static_cast<int>(actuator)]) + "_" +
         std::string(kFrictionNames[static_cast<int>(friction)]);
}

INSTANTIATE_TEST_SUITE_P(
    EveryConfiguration, JacobianAgainstDifferences,
    ::testing::Combine(::testing::Values(ReachingLaw::kNominal, ReachingLaw::kAdaptive, ReachingLaw::kAdaptiveOffset,
                                         ReachingLaw::kAdaptiveIntegral),
                       ::testing::Values(Switching::kSign, Switching::kSat, Switching::kTanh),
                       ::testing::Values(ActuatorKind::kIdeal, ActuatorKind::kSaturated, ActuatorKind::kDcMotor),
                       ::testing::Values(Friction::kSquared, Friction::kOdd)),
    combination_name);


// Two cvode_bdf runs of one configuration, at rtol 1e-10 and atol 1e-12, with the analytic
// Jacobian and with CVODE's difference quotients: the Newton matrix changes only how the
// corrector converges, so they must agree as closely as two correct runs at these
// tolerances do (docs/model.md §11: 3e-6 in angles and positions, 1.2e-4 rad/s in rates,
// over the whole 0-20 s grid).
void expect_runs_agree(Scenario sc) {
  sc.integrator = "cvode_bdf";
  sc.integrator_options.rtol = 1e-10;
  sc.integrator_options.atol = 1e-12;
  sc.jacobian = JacobianSource::kDifferenceQuotient;
  const RunResult quotients = simulate(sc);
  sc.jacobian = JacobianSource::kAnalytic;
  const RunResult analytic = simulate(sc);
  ASSERT_TRUE(quotients.status.ok()) << quotients.status.text();
  ASSERT_TRUE(analytic.status.ok()) << analytic.status.text();
  ASSERT_EQ(analytic.t.size(), quotients.t.size());
  double angles_positions = 0.0, rates = 0.0;
  for (std::size_t r = 0; r < analytic.t.size(); ++r)
    for (std::size_t c = 0; c < 12; ++c) {
      const double d = std::abs(analytic.state(r, c) - quotients.state(r, c));
      (c % 2 == 0 ? angles_positions : rates) = std::max(c % 2 == 0 ? angles_positions : rates, d);
    }
  std::printf("analytic vs difference quotients: max |d| %.2e (angles, positions), %.2e (rates); RHS evals %ld vs %ld\n",
              angles_positions, rates, analytic.stats.rhs_evals, quotients.stats.rhs_evals);
  EXPECT_LE(angles_positions, 3e-6);
  EXPECT_LE(rates, 1.2e-4);
  EXPECT_GT(analytic.stats.jacobian_evals, 0);
}

TEST(AnalyticJacobianRun, AgreesWithDifferenceQuotientsNominalTanh) { expect_runs_agree(paper_scenario()); }

// The most sensitive configuration of docs/model.md §11.
TEST(AnalyticJacobianRun, AgreesWithDifferenceQuotientsAdaptiveIntegralSat) {
  Scenario sc = paper_scenario(ReachingLaw::kAdaptiveIntegral);
  sc.controller.switching = Switching::kSat;
  expect_runs_agree(sc);
}

// The stiff case of docs/model.md §3.4 (k_m = 5000 1/s, rtol 1e-8), on [0, 2] s.
Scenario stiff_dc_motor(JacobianSource jacobian) {
  Scenario sc = paper_scenario();
  sc.actuator.kind = ActuatorKind::kDcMotor;
  sc.actuator.motor.k_m = 5000.0;
  sc.integrator_options.rtol = 1e-8;
  sc.integrator_options.atol = 1e-10;
  sc.t_final = 2.0;
  sc.jacobian = jacobian;
  return sc;
}

// CVODE's counters show which Jacobian it used. Each nonlinear iteration costs one RHS
// evaluation, plus a fixed few at the start; a difference-quotient Jacobian costs n more
// per Jacobian evaluation (n = 20 states here). With the analytic one there are none.
TEST(AnalyticJacobianRun, CvodeEvaluatesNoDifferenceQuotients) {
  const RunResult quotients = simulate(stiff_dc_motor(JacobianSource::kDifferenceQuotient));
  const RunResult analytic = simulate(stiff_dc_motor(JacobianSource::kAnalytic));
  ASSERT_TRUE(quotients.status.ok() && analytic.status.ok());
  const long n = 20;
  ASSERT_GT(quotients.stats.jacobian_evals, 0);
  ASSERT_GT(analytic.stats.jacobian_evals, 0);
  const long start_quotients =
      quotients.stats.rhs_evals - quotients.stats.nonlinear_iterations - n * quotients.stats.jacobian_evals;
  const long start_analytic = analytic.stats.rhs_evals - analytic.stats.nonlinear_iterations;
  std::printf("difference quotients: %ld RHS = %ld iterations + %ld x %ld + %ld; analytic: %ld RHS = %ld + %ld\n",
              quotients.stats.rhs_evals, quotients.stats.nonlinear_iterations, n, quotients.stats.jacobian_evals,
              start_quotients, analytic.stats.rhs_evals, analytic.stats.nonlinear_iterations, start_analytic);
  EXPECT_EQ(start_analytic, start_quotients);
  EXPECT_GE(start_analytic, 0);
  EXPECT_LE(start_analytic, 5);
}

// Every Jacobian CVODE counts is a call of ClosedLoop::jacobian, and every RHS evaluation
// it counts is a call of ClosedLoop::rhs.
class CountingSystem final : public OdeSystem {
 public:
  explicit CountingSystem(const ClosedLoop& loop) : loop_(loop) {}
  std::size_t dimension() const override { return loop_.dimension(); }
  void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override {
    ++rhs_calls;
    loop_.rhs(t, x, dxdt);
  }
  bool has_jacobian() const override { return loop_.has_jacobian(); }
  void jacobian(double t, std::span<const double> x, std::span<double> jac) const override {
    ++jacobian_calls;
    loop_.jacobian(t, x, jac);
  }
  mutable long rhs_calls = 0, jacobian_calls = 0;

 private:
  const ClosedLoop& loop_;
};

TEST(AnalyticJacobianRun, CvodeCallsTheClosedLoopsJacobian) {
  const Scenario sc = stiff_dc_motor(JacobianSource::kAnalytic);
  const ClosedLoop loop(sc);
  ASSERT_TRUE(loop.has_jacobian());
  const CountingSystem counting(loop);
  IntegratorOptions options = sc.integrator_options;
  options.max_steps = step_budget(sc);
  const auto cvode = make_integrator("cvode_bdf", options);
  const std::vector<double> grid = output_grid(sc.t_final, sc.output_dt);
  const IntegrationResult res = cvode->integrate(counting, 0.0, loop.initial_state(), sc.t_final, grid);
  EXPECT_GT(res.stats.jacobian_evals, 0);
  EXPECT_EQ(counting.jacobian_calls, res.stats.jacobian_evals);
  EXPECT_EQ(counting.rhs_calls, res.stats.rhs_evals);
}

// The default is CVODE's difference quotients, so that default results stay as they were;
// the key changes nothing for the integrators that use no Jacobian, nor in event mode
// (which keeps its difference-quotient Jacobian, docs/model.md §8.1).
TEST(AnalyticJacobianRun, OnlyWhereItApplies) {
  EXPECT_EQ(paper_scenario().jacobian, JacobianSource::kDifferenceQuotient);
  EXPECT_FALSE(ClosedLoop(paper_scenario()).has_jacobian());
  for (const IntegratorInfo& info : integrator_registry()) {
    if (info.uses_jacobian) continue;
    Scenario sc = paper_scenario();
    sc.integrator = std::string(info.name);
    sc.t_final = 5.0;
    const RunResult quotients = simulate(sc);
    sc.jacobian = JacobianSource::kAnalytic;
    const RunResult analytic = simulate(sc);
    EXPECT_EQ(analytic.state.data, quotients.state.data) << info.name;
    EXPECT_EQ(analytic.stats.rhs_evals, quotients.stats.rhs_evals) << info.name;
  }
  Scenario event = paper_scenario();
  event.controller.switching = Switching::kSign;
  event.controller.switching_mode = SwitchingMode::kEvent;
  event.t_final = 2.0;
  event.jacobian = JacobianSource::kAnalytic;
  EXPECT_FALSE(analytic_jacobian_covers(event));
  EXPECT_FALSE(ClosedLoop(event).has_jacobian());
  const RunResult analytic = simulate(event);
  event.jacobian = JacobianSource::kDifferenceQuotient;
  const RunResult quotients = simulate(event);
  EXPECT_EQ(analytic.state.data, quotients.state.data);
  EXPECT_EQ(analytic.stats.rhs_evals, quotients.stats.rhs_evals);
}

// The sampled controller's plant between samples (docs/model.md §15, ClosedLoop::jacobian_held):
// against central differences of rhs_held at random seeded states and held inputs, for
// every actuator and friction form. rhs_held is smooth in x away from the rotor clamps
// (saturated: the clamp acts on the held command, not on x; dc_motor: the voltage clamp),
// so every state is compared; dc_motor states near the voltage clamp are skipped.
TEST(HeldJacobian, AgainstCentralDifferences) {
  for (const ActuatorKind actuator : {ActuatorKind::kIdeal, ActuatorKind::kSaturated, ActuatorKind::kDcMotor}) {
    for (const Friction friction : {Friction::kSquared, Friction::kOdd}) {
      Scenario sc = scenario_for({ReachingLaw::kAdaptiveIntegral, Switching::kTanh, actuator, friction});
      const ClosedLoop loop(sc);
      const std::size_t n = loop.dimension();
      std::mt19937_64 rng(20261224u + 7u * static_cast<unsigned>(actuator) + static_cast<unsigned>(friction));
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      std::vector<double> jac(n * n), fp(n), fm(n);
      int compared = 0;
      for (int trial = 0; trial < 200 && compared < 40; ++trial) {
        const double t = 10.0 + 10.0 * u(rng);
        const std::vector<double> x = random_state(loop, rng);
        // Held U: thrust around hover, torques of either sign; gains and switch values.
        ClosedLoop::Held held{};
        held[0] = sc.vehicle.m * sc.vehicle.g * (1.0 + 0.5 * u(rng));
        for (int k = 1; k < 4; ++k) held[k] = 0.05 * u(rng);
        for (int k = 4; k < ClosedLoop::kHeldCount; ++k) held[k] = u(rng);
        // dc_motor: the speed loop's voltage clamp is a kink in x; a state whose voltage lies
        // within 1e-3 V of it (a difference step moves it by k_m h / b < 1e-4 V) is skipped.
        if (actuator == ActuatorKind::kDcMotor) {
          const DcMotorParams& mp = sc.actuator.motor;
          const RotorSpeeds star = loop.actuator().allocation().rotor_speeds({held[0], held[1], held[2], held[3]});
          bool near_clamp = false;
          for (int i = 0; i < 4; ++i) {
            const double om = x[loop.layout().rotor_offset + i];
            const double v = (mp.beta0 + mp.beta1 * star[i] + mp.beta2 * star[i] * star[i] + mp.k_m * (star[i] - om)) / mp.b;
            near_clamp |= std::abs(v - mp.v_min) < 1e-3 || std::abs(v - mp.v_max) < 1e-3;
          }
          if (near_clamp) continue;
        }
        loop.jacobian_held(t, x, held, jac);
        for (std::size_t j = 0; j < n; ++j) {
          const double h = 1e-6 * std::max(1.0, std::abs(x[j]));
          std::vector<double> xp = x, xm = x;
          xp[j] += h;
          xm[j] -= h;
          loop.rhs_held(t, xp, held, fp);
          loop.rhs_held(t, xm, held, fm);
          for (std::size_t i = 0; i < n; ++i) {
            const double difference = (fp[i] - fm[i]) / (xp[j] - xm[j]);
            const double analytic = jac[i * n + j];
            const double tol = 1e-6 * std::abs(analytic) + 1e-6 * (1.0 + std::abs(fp[i])) / std::max(1.0, std::abs(x[j]));
            ASSERT_LE(std::abs(analytic - difference), tol)
                << kActuatorNames[static_cast<int>(actuator)] << " d f_" << i << " / d x_" << j << ": analytic "
                << analytic << ", central difference " << difference;
          }
        }
        ++compared;
      }
      EXPECT_EQ(compared, 40) << kActuatorNames[static_cast<int>(actuator)];
    }
  }
}

// A sampled run with the held Jacobian (integrator.jacobian = "analytic") takes CVODE's
// steps with the Jacobian's evaluations instead of difference quotients: no RHS evaluations
// for it, and the same trajectory within the integration tolerance.
TEST(HeldJacobian, SampledRunUsesIt) {
  Scenario sc = paper_scenario();
  sc.controller.sample_rate = 1000.0;
  sc.t_final = 2.0;
  const RunResult quotients = simulate(sc);
  sc.jacobian = JacobianSource::kAnalytic;
  const RunResult analytic = simulate(sc);
  ASSERT_TRUE(quotients.status.ok() && analytic.status.ok());
  // Every Jacobian by difference quotients costs one evaluation per state.
  const long n = static_cast<long>(make_state_layout(sc).size);
  EXPECT_GT(quotients.stats.jacobian_evals, 0);
  EXPECT_LE(analytic.stats.rhs_evals, quotients.stats.rhs_evals - n * quotients.stats.jacobian_evals +
                                          analytic.stats.rhs_evals / 10);
  double largest = 0.0;
  for (std::size_t i = 0; i < analytic.state.data.size(); ++i)
    largest = std::max(largest, std::abs(analytic.state.data[i] - quotients.state.data[i]));
  EXPECT_LT(largest, 1e-6);  // rtol 1e-6, atol 1e-8 on states of order 1
}

}  // namespace
}  // namespace quadsim
