// The hand-written closed loop computes what the engine computes, so that timing one
// against the other compares equal work: the right-hand sides agree at random states,
// and runs on the paper scenario end in the same state after the same number of
// right-hand-side evaluations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include "quadsim/bench/handwritten/handwritten_loop.hpp"
#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/simulation.hpp"

namespace {

using quadsim::ClosedLoop;
using quadsim::ReachingLaw;
using quadsim::RunResult;
using quadsim::Scenario;

// Largest |a_i - b_i| / |b_i| over the components (b_i = 0 needs a_i = 0).
double max_relative_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double diff = std::abs(a[i] - b[i]);
    worst = std::max(worst, b[i] == 0.0 ? (diff == 0.0 ? 0.0 : HUGE_VAL) : diff / std::abs(b[i]));
  }
  return worst;
}

TEST(HandwrittenLoop, RhsEqualsTheEnginesAtRandomStates) {
  const ClosedLoop loop(quadsim::paper_scenario(ReachingLaw::kNominal));
  ASSERT_EQ(loop.dimension(), handwritten::kStateSize);
  std::mt19937_64 rng(20261215);
  // Angles within the 35 deg command clamp and beyond it, rates, positions and velocities
  // around the helix, filter states like the angles, t over the whole horizon.
  std::uniform_real_distribution<double> angle(-0.8, 0.8), rate(-3.0, 3.0), position(-2.0, 2.0), time(0.0, 20.0);
  double worst = 0.0; long differing = 0;
  for (int sample = 0; sample < 1000; ++sample) {
    handwritten::State x;
    for (std::size_t i = 0; i < 12; ++i) x[i] = (i < 6 ? (i % 2 == 0 ? angle(rng) : rate(rng)) : position(rng));
    for (std::size_t i = 12; i < 16; ++i) x[i] = i % 2 == 0 ? angle(rng) : rate(rng);
    const double t = time(rng);
    handwritten::State dx;
    handwritten::rhs(t, x, dx);
    std::vector<double> engine_dx(16);
    loop.rhs(t, std::vector<double>(x.begin(), x.end()), engine_dx);
    const double d = max_relative_difference(std::vector<double>(dx.begin(), dx.end()), engine_dx);
    EXPECT_LE(d, 1e-12) << "sample " << sample << " at t = " << t;
    worst = std::max(worst, d);
    for (std::size_t i = 0; i < 16; ++i) differing += dx[i] != engine_dx[i];
  }
  std::cout << "largest relative RHS difference over 1000 states: " << worst << "; components not bit-identical: " << differing << " of 16000\n";
}

struct Pair {
  RunResult engine;
  handwritten::Run hand;
};
Pair run_both(const char* integrator, double rtol = 1e-6, double atol = 1e-8) {
  Scenario sc = quadsim::paper_scenario(ReachingLaw::kNominal);
  sc.integrator = integrator;
  sc.integrator_options.rtol = rtol;
  sc.integrator_options.atol = atol;
  Pair p{quadsim::simulate(sc), {}};
  const std::string name = integrator;
  if (name == "rk45") p.hand = handwritten::run_rk45(rtol, atol);
  if (name == "rk4") p.hand = handwritten::run_rk4(sc.integrator_options.h);
  if (name == "cvode_bdf") p.hand = handwritten::run_cvode_bdf(rtol, atol);
  std::cout << integrator << " rtol " << rtol << ": RHS evaluations engine " << p.engine.stats.rhs_evals
            << ", hand-written " << p.hand.rhs_evals << "; steps " << p.engine.stats.steps << ", " << p.hand.steps
            << "\n";
  return p;
}

// Largest difference of the plant states at t_final, and of the closed-loop states and
// the applied U (relative above 1) over every recorded sample.
struct Differences {
  double final_state = 0.0, samples = 0.0;
};
Differences differences(const Pair& p) {
  EXPECT_TRUE(p.engine.status.ok());
  EXPECT_EQ(p.engine.t.size(), p.hand.t.size());
  Differences d;
  const std::size_t rows = std::min(p.engine.t.size(), p.hand.t.size());
  if (rows == 0) return d;
  for (std::size_t r = 0; r < rows; ++r) {
    EXPECT_EQ(p.engine.t[r], p.hand.t[r]);
    for (std::size_t i = 0; i < 16; ++i) {
      const double engine = i < 12 ? p.engine.state(r, i) : p.engine.aux_state(r, i - 12);
      d.samples = std::max(d.samples, std::abs(engine - p.hand.state[r][i]));
    }
    for (std::size_t j = 0; j < 4; ++j)
      d.samples = std::max(d.samples, std::abs(p.engine.control(r, j) - p.hand.signal[r][j]) /
                                          std::max(1.0, std::abs(p.engine.control(r, j))));
  }
  for (std::size_t i = 0; i < 12; ++i)
    d.final_state = std::max(d.final_state, std::abs(p.engine.state(rows - 1, i) - p.hand.state[rows - 1][i]));
  std::cout << "  final-state difference " << d.final_state << ", largest sample difference " << d.samples << "\n";
  return d;
}

// Fixed steps: the same steps on the same function, so the runs agree to round-off and
// take the same number of right-hand sides.
TEST(HandwrittenLoop, Rk4RunIsTheEnginesRun) {
  const Pair p = run_both("rk4");
  const Differences d = differences(p);
  EXPECT_LE(d.final_state, 1e-9);
  EXPECT_LE(d.samples, 1e-9);
  EXPECT_EQ(p.engine.stats.rhs_evals, p.hand.rhs_evals);
  EXPECT_EQ(p.engine.stats.steps, p.hand.steps);
}

// Adaptive steps. The two right-hand sides differ in the last bits (the test above), and
// the step-size sequence is not a continuous function of them: the error estimate is a
// difference of two solutions, so a rejected step turns a 1e-13 difference of the step
// times into 1e-10 (measured: at the rejection near t = 0.096 s), and some hundred steps
// later an accept/reject decision goes the other way. From there on the two runs are two
// correct solutions at the same tolerance and differ by about their own errors:
// measured 2.3e-5 (rk45) and 8.1e-5 (cvode_bdf) at rtol 1e-6, 7.8e-9 for both at
// rtol 1e-10 (atol 1e-12), against the 3e-7 by which the paper scenario's runs at rtol
// 1e-10 and 1e-12 differ (docs/model.md §11). The difference falls with the tolerance as
// an integration error does; a model error would not (g = 9.8 instead of 9.81 moves the
// states by 2e-3, §11). The bounds: 2e-4 at rtol 1e-6 (rk45 at that tolerance is ~1e-5
// from the true solution in angles and positions and ~1e-4 in rates), 5e-8 at 1e-10.
// The right-hand-side counts differ by the decisions that went the other way, which
// depend on the last bits of either code: within 3 % (measured 0.5 % for rk45, 1.1 % for
// cvode_bdf).
void expect_same_work(const char* integrator, double count_share) {
  const Pair p = run_both(integrator);
  EXPECT_LE(differences(p).final_state, 2e-4);
  EXPECT_NEAR(static_cast<double>(p.hand.rhs_evals), static_cast<double>(p.engine.stats.rhs_evals),
              count_share * static_cast<double>(p.engine.stats.rhs_evals));
  EXPECT_LE(differences(run_both(integrator, 1e-10, 1e-12)).final_state, 5e-8);
}
TEST(HandwrittenLoop, Rk45RunDoesTheEnginesWork) { expect_same_work("rk45", 0.03); }
TEST(HandwrittenLoop, CvodeBdfRunDoesTheEnginesWork) { expect_same_work("cvode_bdf", 0.03); }

}  // namespace
