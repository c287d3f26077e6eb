// Closed loop on the paper scenario (docs/model.md §5, §6): layout, and agreement of every
// integrator with a tight cvode_bdf reference.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <random>

#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/simulation.hpp"

namespace quadsim {
namespace {

TEST(StateLayout, MatchesSpec6) {
  Scenario sc = paper_scenario();
  EXPECT_EQ(make_state_layout(sc).size, 16);
  sc.controller.reaching_law = ReachingLaw::kAdaptiveIntegral;
  EXPECT_EQ(make_state_layout(sc).size, 22);
  sc.actuator.kind = ActuatorKind::kDcMotor;
  const StateLayout l = make_state_layout(sc);
  EXPECT_EQ(l.size, 26);
  EXPECT_EQ(l.q_offset, 16);
  EXPECT_EQ(l.rotor_offset, 22);
  const auto cols = l.aux_columns();
  ASSERT_EQ(cols.size(), 14u);
  EXPECT_EQ(cols[0], "phi_f");
  EXPECT_EQ(cols[4], "q_phi");
  EXPECT_EQ(cols[13], "Om4");
}

TEST(OutputGrid, PaperGridHas2001Samples) {
  const auto grid = output_grid(20.0, 0.01);
  ASSERT_EQ(grid.size(), 2001u);
  EXPECT_EQ(grid.front(), 0.0);
  EXPECT_EQ(grid.back(), 20.0);
  EXPECT_DOUBLE_EQ(grid[1234], 12.34);
  EXPECT_EQ(output_grid(1.0, 0.3).back(), 1.0);  // the end is always a sample
  EXPECT_EQ(output_grid(1.0, 0.3).size(), 5u);
}

TEST(ClosedLoop, HelixReferenceDerivativesAreConsistent) {
  const HelixReference p;
  const double t = 1.3, h = 1e-6;
  const auto r0 = p.sample(t - h), r1 = p.sample(t), r2 = p.sample(t + h);
  EXPECT_NEAR((r2.x.p - r0.x.p) / (2 * h), r1.x.v, 1e-8);
  EXPECT_NEAR((r2.y.v - r0.y.v) / (2 * h), r1.y.a, 1e-8);
  EXPECT_NEAR(r1.z.p, 0.13, 1e-15);
  EXPECT_DOUBLE_EQ(r1.x.p, std::sin(t));
  EXPECT_DOUBLE_EQ(r1.y.p, std::cos(t));
}

// The right-hand side of each configuration is compiled with its reaching law, actuator
// and friction form fixed (docs/performance.md §10). For all 30 configurations, at random
// states (rates of both signs, rotor commands beyond the saturated actuator's limits,
// rotor states off their set points) and with smooth and given switch values, it gives
// the doubles of the general code that reads the configuration at every call; and the
// configurations differ from each other there, so a wrong choice would show.
TEST(ClosedLoop, EachConfigurationsRightHandSideIsTheGeneralCodeBitForBit) {
  std::mt19937_64 rng(20261220);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::map<std::vector<double>, int> distinct;  // f at the first state -> configuration
  int configurations = 0;
  for (std::size_t law = 0; law < kReachingLawNames.size(); ++law)
    for (std::size_t actuator = 0; actuator < kActuatorNames.size(); ++actuator)
      for (std::size_t friction = 0; friction < kFrictionNames.size(); ++friction) {
        Scenario sc = paper_scenario(static_cast<ReachingLaw>(law));
        sc.actuator.kind = static_cast<ActuatorKind>(actuator);
        sc.friction = static_cast<Friction>(friction);
        const ClosedLoop loop(sc);
        const SwitchedClosedLoop switched(loop);
        const std::size_t n = loop.dimension();
        std::vector<double> first_f;
        for (int k = 0; k < 200; ++k) {
          std::vector<double> x = loop.initial_state();
          for (int i = 0; i < 12; ++i) x[i] = (i % 2 == 0 ? 0.3 : 2.0) * unit(rng);
          for (std::size_t i = 12; i < n; ++i) x[i] += 0.2 * unit(rng) * (x[i] == 0.0 ? 1.0 : x[i]);
          const double t = 10.0 * (unit(rng) + 1.0);
          SwitchValues sw;
          for (double& v : sw) v = unit(rng);
          std::vector<double> fast(n), general(n), prepared(n);
          loop.rhs(t, x, fast);
          loop.rhs_reading_configuration(t, x, general, nullptr);
          for (std::size_t i = 0; i < n; ++i)
            ASSERT_EQ(std::bit_cast<std::uint64_t>(fast[i]), std::bit_cast<std::uint64_t>(general[i]))
                << "law " << law << " actuator " << actuator << " friction " << friction << " row " << i;
          loop.rhs_with_switch(t, x, fast, &sw);
          loop.rhs_reading_configuration(t, x, general, &sw);
          const std::unique_ptr<SwitchedSystem::Point> point = switched.point(t, x);
          point->rhs(sw, prepared);
          for (std::size_t i = 0; i < n; ++i) {
            ASSERT_EQ(std::bit_cast<std::uint64_t>(fast[i]), std::bit_cast<std::uint64_t>(general[i])) << i;
            ASSERT_EQ(std::bit_cast<std::uint64_t>(prepared[i]), std::bit_cast<std::uint64_t>(general[i])) << i;
          }
          if (k == 0) first_f = general;
        }
        ++configurations;
        distinct.emplace(first_f, configurations);
      }
  EXPECT_EQ(configurations, 30);
  EXPECT_EQ(distinct.size(), 30u);  // every configuration's f differs from every other's
}

TEST(ClosedLoop, DisturbanceEntersEveryAccelerationChannel) {
  Scenario sc = paper_scenario();
  const ClosedLoop with(sc);
  set_key(sc, "scenario.disturbance_amplitude", 0.0);
  const ClosedLoop without(sc);
  std::vector<double> x = with.initial_state(), d1(16), d0(16);
  x[plant_index::kPhi] = 0.01;
  const double t = 0.7;
  with.rhs(t, x, d1);
  without.rhs(t, x, d0);
  for (int i = 1; i < 12; i += 2) EXPECT_NEAR(d1[i] - d0[i], 2.0 * std::sin(t), 1e-9) << "state " << i;
  for (int i = 0; i < 12; i += 2) EXPECT_DOUBLE_EQ(d1[i], d0[i]);
}

struct AgreementCase {
  ReachingLaw law;
  std::string integrator;
};

class IntegratorAgreement : public ::testing::TestWithParam<AgreementCase> {
 protected:
  static const RunResult& reference(ReachingLaw law) {
    static std::map<ReachingLaw, RunResult> cache;
    auto it = cache.find(law);
    if (it == cache.end()) {
      Scenario sc = paper_scenario(law);
      sc.integrator = "cvode_bdf";
      sc.integrator_options.rtol = 1e-12;
      sc.integrator_options.atol = 1e-14;
      it = cache.emplace(law, simulate(sc)).first;
    }
    return it->second;
  }
};

// docs/model.md §11: rtol 1e-10 runs of smooth switching agree with tighter ones to ~3e-6 in
// angles and positions, and rates are ~100x more sensitive. Angles and positions are
// held to 1e-5, rates to 1e-4 (rk4 at h = 1e-4
// on adaptive_integral: 1.4e-5 rad/s in theta_dot, its truncation error).
TEST_P(IntegratorAgreement, PlantStateAtFinalTime) {
  const auto& [law, integrator] = GetParam();
  const RunResult& ref = reference(law);
  ASSERT_TRUE(ref.status.ok()) << ref.status.text();
  Scenario sc = paper_scenario(law);
  sc.integrator = integrator;
  sc.integrator_options.rtol = 1e-10;
  sc.integrator_options.atol = 1e-12;
  sc.integrator_options.h = 1e-4;
  const RunResult run = simulate(sc);
  ASSERT_TRUE(run.status.ok()) << run.status.text();
  ASSERT_EQ(run.t.size(), 2001u);
  const std::size_t last = 2000;
  double worst_angle_pos = 0.0, worst_rate = 0.0;
  for (int i = 0; i < 12; ++i) {
    const double diff = std::abs(run.state(last, i) - ref.state(last, i));
    (i % 2 == 0 ? worst_angle_pos : worst_rate) = std::max(i % 2 == 0 ? worst_angle_pos : worst_rate, diff);
    const double tol = i % 2 == 0 ? 1e-5 : 1e-4;
    EXPECT_NEAR(run.state(last, i), ref.state(last, i), tol) << integrator << " state " << run.state.columns[i];
  }
  std::printf("%s %s: max |diff| at t = 20 s: angles/positions %.3g, rates %.3g\n",
              std::string(kReachingLawNames[static_cast<int>(law)]).c_str(), integrator.c_str(), worst_angle_pos, worst_rate);
}

INSTANTIATE_TEST_SUITE_P(
    PaperScenario, IntegratorAgreement,
    ::testing::Values(AgreementCase{ReachingLaw::kNominal, "cvode_bdf"}, AgreementCase{ReachingLaw::kNominal, "cvode_adams"},
                      AgreementCase{ReachingLaw::kNominal, "rk45"}, AgreementCase{ReachingLaw::kNominal, "rk4"},
                      AgreementCase{ReachingLaw::kAdaptiveIntegral, "cvode_bdf"},
                      AgreementCase{ReachingLaw::kAdaptiveIntegral, "cvode_adams"},
                      AgreementCase{ReachingLaw::kAdaptiveIntegral, "rk45"},
                      AgreementCase{ReachingLaw::kAdaptiveIntegral, "rk4"}),
    [](const auto& info) {
      return std::string(kReachingLawNames[static_cast<int>(info.param.law)]) + "_" + info.param.integrator;
    });

}  // namespace
}  // namespace quadsim

namespace quadsim {
namespace {

// The agreement tolerances above are meaningful only if a model error is far
// larger: g = 9.8 instead of 9.81 moves angles and positions by ~2e-3 (docs/model.md §11).
TEST(ClosedLoopSensitivity, ModelErrorDwarfsIntegratorDifferences) {
  Scenario sc = paper_scenario();
  sc.integrator_options.rtol = 1e-10;
  sc.integrator_options.atol = 1e-12;
  const RunResult a = simulate(sc);
  sc.vehicle.g = 9.8;
  const RunResult b = simulate(sc);
  ASSERT_TRUE(a.status.ok()) << a.status.text();
  ASSERT_TRUE(b.status.ok()) << b.status.text();
  double worst = 0.0;
  for (std::size_t r = 0; r < a.t.size(); ++r)
    for (int i = 0; i < 12; i += 2) worst = std::max(worst, std::abs(a.state(r, i) - b.state(r, i)));
  EXPECT_GT(worst, 1.5e-3);
  EXPECT_LT(worst, 3e-3);
}

}  // namespace
}  // namespace quadsim

namespace quadsim {
namespace {

// docs/results_format.md §2: a run that fails numerically is still recorded, with status saying why, and
// with its samples up to the failure. Until the budget runs out the cut run takes the
// same steps as an unconstrained one, so its samples are those of the full run.
void expect_prefix_of(const RunResult& cut, const RunResult& full) {
  ASSERT_LE(cut.t.size(), full.t.size());
  ASSERT_EQ(cut.state.rows(), cut.t.size());
  ASSERT_EQ(cut.control.rows(), cut.t.size());
  ASSERT_EQ(cut.surface.rows(), cut.t.size());
  double worst = 0.0;
  for (std::size_t r = 0; r < cut.t.size(); ++r) {
    ASSERT_EQ(cut.t[r], full.t[r]);
    for (std::size_t i = 0; i < cut.state.cols(); ++i) {
      EXPECT_NEAR(cut.state(r, i), full.state(r, i), 1e-6) << "t = " << cut.t[r] << " " << cut.state.columns[i];
      worst = std::max(worst, std::abs(cut.state(r, i) - full.state(r, i)));
    }
  }
  std::printf("cut at t = %.4g s (%zu samples, %ld steps): max |state - full run| %.3g\n", cut.t.back(),
              cut.t.size(), cut.stats.steps, worst);
}

TEST(FailedRun, StepBudgetKeepsTheSamplesReached) {
  Scenario sc = paper_scenario();
  const RunResult full = simulate(sc);
  ASSERT_TRUE(full.status.ok()) << full.status.text();
  ASSERT_GT(full.stats.steps, 2000) << "the budget must cut the run";
  sc.integrator_options.max_steps = 2000;
  const RunResult cut = simulate(sc);
  EXPECT_EQ(cut.status.code, RunStatus::Code::kMaxSteps) << cut.status.text();
  EXPECT_NE(cut.status.text().find("MAX_STEPS"), std::string::npos) << cut.status.text();
  ASSERT_FALSE(cut.t.empty());
  EXPECT_LT(cut.t.back(), 20.0);
  EXPECT_EQ(cut.stats.steps, 2000);
  EXPECT_GT(cut.stats.rhs_evals, cut.stats.steps);
  expect_prefix_of(cut, full);
}

// The event-mode driver keeps the samples of the segment that failed too. A segment
// starts at an event; the budget is the first from 2500 steps up whose failure falls in
// a segment that has passed output times (where exactly depends on the step sequence).
TEST(FailedRun, StepBudgetInEventModeKeepsTheSamplesReached) {
  Scenario sc = paper_scenario(ReachingLaw::kNominal);
  sc.controller.switching = Switching::kSign;
  sc.controller.switching_mode = SwitchingMode::kEvent;
  const RunResult full = simulate(sc);
  ASSERT_TRUE(full.status.ok()) << full.status.text();
  RunResult cut;
  long budget = 2500;
  for (; budget < 3500; budget += 25) {
    ASSERT_GT(full.stats.steps, budget) << "the budget must cut the run";
    sc.integrator_options.max_steps = budget;
    cut = simulate(sc);
    ASSERT_FALSE(cut.t.empty());
    ASSERT_FALSE(cut.events.empty());
    if (cut.t.back() > cut.events.back().t + 0.01) break;
  }
  ASSERT_LT(budget, 3500) << "no budget between 2500 and 3500 ends in a segment with samples";
  EXPECT_EQ(cut.status.code, RunStatus::Code::kMaxSteps) << cut.status.text();
  EXPECT_NE(cut.status.text().find("MAX_STEPS"), std::string::npos) << cut.status.text();
  EXPECT_NE(cut.status.text().find("event mode"), std::string::npos) << cut.status.text();
  EXPECT_LT(cut.t.back(), 20.0);
  EXPECT_EQ(cut.stats.steps, budget);  // the failed segment's steps are counted
  expect_prefix_of(cut, full);
  ASSERT_LE(cut.events.size(), full.events.size());
  for (std::size_t k = 0; k < cut.events.size(); ++k) EXPECT_EQ(cut.events[k].t, full.events[k].t);
}

}  // namespace
}  // namespace quadsim

namespace quadsim {
namespace {

// The DC-motor actuator with a fast speed loop is the stiff case of docs/model.md §3.4: the
// rotor eigenvalues are about -(k_m + beta1 + 2 beta2 Om) = -5000 1/s. Both methods
// must agree; the implicit one must need far fewer right-hand sides.
TEST(DcMotorActuator, StiffSpeedLoopFavoursBdf) {
  Scenario sc = paper_scenario();
  sc.actuator.kind = ActuatorKind::kDcMotor;
  sc.actuator.motor.k_m = 5000.0;
  sc.integrator_options.rtol = 1e-8;
  sc.integrator_options.atol = 1e-10;
  sc.integrator = "cvode_bdf";
  const RunResult bdf = simulate(sc);
  sc.integrator = "rk45";
  const RunResult rk45 = simulate(sc);
  ASSERT_TRUE(bdf.status.ok()) << bdf.status.text();
  ASSERT_TRUE(rk45.status.ok()) << rk45.status.text();
  EXPECT_EQ(bdf.aux_state.cols(), 8u);  // filter + four rotor speeds
  for (int i = 0; i < 12; i += 2) EXPECT_NEAR(bdf.state(2000, i), rk45.state(2000, i), 1e-5) << i;
  std::printf("dc_motor k_m = 5000: RHS evals cvode_bdf %ld, rk45 %ld\n", bdf.stats.rhs_evals, rk45.stats.rhs_evals);
  EXPECT_LT(3 * bdf.stats.rhs_evals, rk45.stats.rhs_evals);
  // The rotors hold the hover speed on average: U1 stays near m g.
  double mean_u1 = 0.0;
  for (std::size_t r = 1000; r < bdf.t.size(); ++r) mean_u1 += bdf.control(r, 0);
  mean_u1 /= static_cast<double>(bdf.t.size() - 1000);
  EXPECT_NEAR(mean_u1, sc.vehicle.m * sc.vehicle.g, 0.1 * sc.vehicle.m * sc.vehicle.g);
}

}  // namespace
}  // namespace quadsim
