// The stepping integrator session (integrators/session.hpp, docs/model.md §8.4), every
// backend through the same checks:
//   - reset(t, x) is a new session started at (t, x): the same steps and states bit for
//     bit (CVODE's CVodeReInit included), and the statistics of the two segments add up;
//   - after a root the session goes on without a restart along the steps of a run without
//     root functions, or restarts (a bouncing ball) exactly as a new session would;
//   - the step budget counts the steps of every segment; kKeepStep (the sampled
//     controller's restart) keeps rk45's step and stays within the tolerance.
// Test problems:
//   Forced     x' = -x + u(t) with a constant u held per segment (the sampled controller's
//              shape: a jump of the right-hand side, the state continuous)
//   Ball       h' = v, v' = -g, root h = 0 (falling): h(t) = h0 - g t^2 / 2 until h0 = 0
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "quadsim/integrators/integrator.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/integrators/session.hpp"

namespace quadsim {
namespace {

class Forced final : public OdeSystem {
 public:
  std::size_t dimension() const override { return 2; }
  void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override {
    dxdt[0] = -x[0] + u + std::sin(3.0 * t);
    dxdt[1] = x[0] - 0.5 * x[1];
  }
  double u = 0.0;  // the held input of the current segment
};

class Ball final : public OdeSystem {
 public:
  static constexpr double kG = 9.81;  // m/s^2
  std::size_t dimension() const override { return 2; }
  void rhs(double, std::span<const double> x, std::span<double> dxdt) const override {
    dxdt[0] = x[1];
    dxdt[1] = -kG;
  }
  std::size_t root_count() const override { return with_root ? 1 : 0; }
  void roots(double, std::span<const double> x, std::span<double> g) const override { g[0] = x[0]; }
  std::vector<int> root_directions() const override { return std::vector<int>(root_count(), -1); }
  bool with_root = true;
};

// Records every reported step.
struct StepLog final : StepObserver {
  std::vector<double> t, x;
  std::vector<bool> step_end;
  void on_step(const StepView& v) override {
    t.push_back(v.t);
    x.insert(x.end(), v.x.begin(), v.x.end());
    step_end.push_back(v.step_end);
  }
};

// The counters that count work (wall time is the clock's).
void expect_counters_equal(const IntegratorStats& a, const IntegratorStats& b, const std::string& what) {
  EXPECT_EQ(a.steps, b.steps) << what;
  EXPECT_EQ(a.rejected_steps, b.rejected_steps) << what;
  EXPECT_EQ(a.rhs_evals, b.rhs_evals) << what;
  EXPECT_EQ(a.jacobian_evals, b.jacobian_evals) << what;
  EXPECT_EQ(a.nonlinear_iterations, b.nonlinear_iterations) << what;
  EXPECT_EQ(a.nonlinear_convergence_failures, b.nonlinear_convergence_failures) << what;
  EXPECT_EQ(a.root_evals, b.root_evals) << what;
}

class EveryIntegratorSession : public ::testing::TestWithParam<std::string_view> {
 protected:
  IntegratorOptions options() const {
    IntegratorOptions o;
    o.rtol = 1e-8;
    o.atol = 1e-10;
    o.h = 1e-3;
    return o;
  }
  std::unique_ptr<Integrator> integrator() const { return make_integrator(GetParam(), options()); }
};

// Five segments with a new held input each: one session with resets against a new session
// per segment, started where the previous one ended.
TEST_P(EveryIntegratorSession, ResetIsANewSessionAtThatPoint) {
  const auto method = integrator();
  Forced resetting, fresh;
  std::vector<double> x0 = {1.0, 0.0};
  resetting.u = std::cos(0.0);  // the first segment's input, before the start evaluates f
  auto session = method->start(resetting, 0.0, x0);
  StepLog log_reset;
  session->set_observer(&log_reset);
  IntegratorStats sum;
  std::vector<double> x = x0;
  for (int k = 0; k < 5; ++k) {
    const double t_k = 0.4 * k, t_next = 0.4 * (k + 1);
    resetting.u = fresh.u = std::cos(1.7 * k);  // a jump of the right-hand side at t_k
    if (k > 0) session->reset(t_k, x);
    StepLog log_fresh;
    auto segment = method->start(fresh, t_k, x);
    segment->set_observer(&log_fresh);
    const std::size_t before = log_reset.t.size();
    const Advance a = session->advance_to(t_next);
    const Advance b = segment->advance_to(t_next);
    ASSERT_EQ(a.outcome, Advance::Outcome::kReached);
    ASSERT_EQ(b.outcome, Advance::Outcome::kReached);
    EXPECT_EQ(a.t, t_next);
    EXPECT_EQ(std::vector<double>(a.x.begin(), a.x.end()), std::vector<double>(b.x.begin(), b.x.end()))
        << "segment " << k;
    // The same steps, reported alike.
    EXPECT_EQ(std::vector<double>(log_reset.t.begin() + static_cast<long>(before), log_reset.t.end()), log_fresh.t)
        << "segment " << k;
    sum += segment->stats();
    x.assign(a.x.begin(), a.x.end());
  }
  expect_counters_equal(session->stats(), sum, "the resetting session against the sum of five new ones");
  EXPECT_GT(session->stats().steps, 5);
}

// Reset after a root: the ball bounces (v -> -0.8 v at h = 0) three times.
TEST_P(EveryIntegratorSession, ResetAfterARootIsANewSessionThere) {
  const auto method = integrator();
  Ball ball;
  std::vector<double> x = {1.0, 0.0};
  auto session = method->start(ball, 0.0, x);
  IntegratorStats sum;
  double t = 0.0;
  for (int bounce = 0; bounce < 3; ++bounce) {
    auto fresh = method->start(ball, t, x);
    const Advance a = session->advance_to(5.0);
    const Advance b = fresh->advance_to(5.0);
    ASSERT_EQ(a.outcome, Advance::Outcome::kRoot) << bounce;
    ASSERT_EQ(b.outcome, Advance::Outcome::kRoot) << bounce;
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.roots_found[0], -1);
    EXPECT_EQ(std::vector<double>(a.x.begin(), a.x.end()), std::vector<double>(b.x.begin(), b.x.end()));
    // The fall from rest or from the last bounce: h = 0 where the kinematics say.
    const double v0 = x[1], h0 = x[0];
    const double t_hit = t + (v0 + std::sqrt(v0 * v0 + 2.0 * Ball::kG * h0)) / Ball::kG;
    EXPECT_NEAR(a.t, t_hit, 1e-6) << bounce;
    sum += fresh->stats();
    t = a.t;
    x = {0.0, -0.8 * a.x[1]};
    if (bounce < 2) session->reset(t, x);
  }
  IntegratorStats counted = session->stats();
  expect_counters_equal(counted, sum, "three bounces");
}

// Called again after a root, the session goes on from it: the steps are those of the same
// system without its root function, and every root is found.
TEST_P(EveryIntegratorSession, GoesOnAfterARootWithoutRestart) {
  const auto method = integrator();
  Forced plain;
  class ForcedWithRoots final : public OdeSystem {
   public:
    explicit ForcedWithRoots(const Forced& f) : f_(f) {}
    std::size_t dimension() const override { return 2; }
    void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override { f_.rhs(t, x, dxdt); }
    std::size_t root_count() const override { return 1; }
    void roots(double t, std::span<const double>, std::span<double> g) const override { g[0] = std::sin(5.0 * t); }
    const Forced& f_;
  } rooted(plain);
  const std::vector<double> x0 = {1.0, 0.0};
  StepLog without, with;
  auto a = method->start(plain, 0.0, x0);
  a->set_observer(&without);
  ASSERT_EQ(a->advance_to(3.0).outcome, Advance::Outcome::kReached);
  auto b = method->start(rooted, 0.0, x0);
  b->set_observer(&with);
  std::vector<double> roots;
  for (;;) {
    const Advance r = b->advance_to(3.0);
    if (r.outcome == Advance::Outcome::kReached) break;
    ASSERT_EQ(r.outcome, Advance::Outcome::kRoot);
    roots.push_back(r.t);
  }
  // sin(5 t) = 0 at t = k pi / 5, k = 1 .. 4 in (0, 3].
  ASSERT_EQ(roots.size(), 4u);
  for (std::size_t k = 0; k < roots.size(); ++k) EXPECT_NEAR(roots[k], (k + 1) * M_PI / 5.0, 1e-6);
  std::vector<double> step_ends;
  for (std::size_t i = 0; i < with.t.size(); ++i)
    if (with.step_end[i]) step_ends.push_back(with.t[i]);
  EXPECT_EQ(step_ends, without.t);
  EXPECT_EQ(std::vector<double>(a->x().begin(), a->x().end()), std::vector<double>(b->x().begin(), b->x().end()));
  EXPECT_EQ(a->stats().steps, b->stats().steps);
}

// The step budget is the session's, over every segment.
TEST_P(EveryIntegratorSession, StepBudgetCountsEverySegment) {
  const auto method = integrator();
  Forced system;
  const std::vector<double> x0 = {1.0, 0.0};
  auto probe = method->start(system, 0.0, x0);
  ASSERT_EQ(probe->advance_to(1.0).outcome, Advance::Outcome::kReached);
  const long one_segment = probe->stats().steps;
  auto session = method->start(system, 0.0, x0);
  session->set_limits(StepLimits(one_segment + one_segment / 2, std::nullopt));
  ASSERT_EQ(session->advance_to(1.0).outcome, Advance::Outcome::kReached);
  session->reset(0.0, x0);
  const Advance second = session->advance_to(1.0);
  ASSERT_EQ(second.outcome, Advance::Outcome::kFailed);
  EXPECT_EQ(second.status.code, RunStatus::Code::kMaxSteps);
  EXPECT_EQ(second.flag, "MAX_STEPS");
  EXPECT_EQ(session->stats().steps, one_segment + one_segment / 2);
  EXPECT_THROW(session->advance_to(1.0), std::logic_error);  // after a failure: reset first
  session->reset(0.0, x0);
  session->set_limits({});
  EXPECT_EQ(session->advance_to(1.0).outcome, Advance::Outcome::kReached);
}

// A limit of the session (deadline, stop flag) that ended an advance from 0.5 to 1.0: it
// stopped at the first step check past 0.5, and without the limit a reset goes on to 1.0.
void expect_stopped_at_the_first_check_then_resumes(IntegratorSession& session, const Advance& ended,
                                                     long steps_before, const std::vector<double>& x0) {
  EXPECT_GE(ended.t, 0.5);
  EXPECT_LT(ended.t, 1.0);
  EXPECT_LE(session.stats().steps, steps_before + 1);
  session.set_limits({});
  session.reset(0.0, x0);
  EXPECT_EQ(session.advance_to(1.0).outcome, Advance::Outcome::kReached);
}

// The wall-time deadline is the session's too: past it, advance_to fails with TIME_BUDGET
// at the first step check, keeps the point it reached, and a reset without it goes on.
TEST_P(EveryIntegratorSession, DeadlineEndsTheAdvance) {
  const auto method = integrator();
  Forced system;
  const std::vector<double> x0 = {1.0, 0.0};
  auto session = method->start(system, 0.0, x0);
  ASSERT_EQ(session->advance_to(0.5).outcome, Advance::Outcome::kReached);
  const long steps_before = session->stats().steps;
  session->set_limits(StepLimits(0, std::chrono::steady_clock::now() - std::chrono::seconds(1)));
  const Advance late = session->advance_to(1.0);
  ASSERT_EQ(late.outcome, Advance::Outcome::kFailed);
  EXPECT_EQ(late.status.code, RunStatus::Code::kTimeBudget);
  EXPECT_EQ(late.flag, "TIME_BUDGET");
  expect_stopped_at_the_first_check_then_resumes(*session, late, steps_before, x0);
}

// A stop request is the session's too: with the flag false the advance is the same as
// without it; once true, advance_to fails with INTERRUPTED at the next step check and
// keeps the point it reached, and a reset without it goes on.
TEST_P(EveryIntegratorSession, StopFlagEndsTheAdvance) {
  const auto method = integrator();
  Forced system;
  const std::vector<double> x0 = {1.0, 0.0};
  std::atomic<bool> stop{false};
  auto plain = method->start(system, 0.0, x0);
  auto session = method->start(system, 0.0, x0);
  session->set_limits(StepLimits(0, std::nullopt, &stop));
  ASSERT_EQ(plain->advance_to(0.5).outcome, Advance::Outcome::kReached);
  ASSERT_EQ(session->advance_to(0.5).outcome, Advance::Outcome::kReached);
  EXPECT_EQ(session->stats().steps, plain->stats().steps);
  EXPECT_EQ(std::vector<double>(session->x().begin(), session->x().end()),
            std::vector<double>(plain->x().begin(), plain->x().end()));
  const long steps_before = session->stats().steps;
  stop.store(true);
  const Advance stopped = session->advance_to(1.0);
  ASSERT_EQ(stopped.outcome, Advance::Outcome::kFailed);
  EXPECT_EQ(stopped.status.code, RunStatus::Code::kInterrupted);
  EXPECT_EQ(stopped.flag, "INTERRUPTED");
  EXPECT_NE(stopped.status.message.find("INTERRUPTED: stopped on request at t = "), std::string::npos)
      << stopped.status.message;
  expect_stopped_at_the_first_check_then_resumes(*session, stopped, steps_before, x0);
}

// After a root the method has integrated to the end of the step it found the root in: a
// boundary before that end is refused with the reason (reset there first), the end itself
// or later goes on.
TEST_P(EveryIntegratorSession, ABoundaryInsideTheRootsStepIsRefused) {
  const auto method = integrator();
  Ball ball;
  auto session = method->start(ball, 0.0, std::vector<double>{1.0, 0.0});
  ASSERT_EQ(session->advance_to(5.0).outcome, Advance::Outcome::kRoot);
  const double t_root = session->t(), committed = session->committed_to();
  ASSERT_GT(committed, t_root);  // the fall ends inside a step of every method here
  try {
    session->advance_to(0.5 * (t_root + committed));
    ADD_FAILURE() << "a boundary inside the root's step was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("reset() at the root first"), std::string::npos) << e.what();
  }
  const Advance on = session->advance_to(committed + 1e-3);
  EXPECT_NE(on.outcome, Advance::Outcome::kFailed);
  EXPECT_LE(on.t, committed + 1e-3);
}

// rk4 advanced to boundaries off its grid without a reset: a shorter step ends at each,
// and the grid t0 + k h goes on, so that no step is longer than h (docs/model.md §8.3).
TEST(SessionRk4, BoundariesOffTheGridKeepIt) {
  IntegratorOptions o;
  o.h = 0.1;
  const auto method = make_integrator("rk4", o);
  Forced system;
  auto session = method->start(system, 0.0, std::vector<double>{1.0, 0.0});
  StepLog log;
  session->set_observer(&log);
  for (const double b : {0.55, 0.57, 1.0}) ASSERT_EQ(session->advance_to(b).outcome, Advance::Outcome::kReached);
  const std::vector<double> expected = {0.1, 0.2, 0.3, 0.4, 0.5, 0.55, 0.57, 0.6, 0.7, 0.8, 0.9, 1.0};
  ASSERT_EQ(log.t.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(log.t[i], expected[i], 1e-12) << i;
}

TEST_P(EveryIntegratorSession, BadArgumentsAreNamed) {
  const auto method = integrator();
  Forced system;
  auto session = method->start(system, 0.0, std::vector<double>{1.0, 0.0});
  EXPECT_THROW(session->advance_to(-1.0), std::invalid_argument);
  EXPECT_THROW(session->reset(0.0, std::vector<double>{1.0}), std::invalid_argument);
  EXPECT_THROW(session->reset(0.0, std::vector<double>{NAN, 0.0}), std::invalid_argument);
  EXPECT_THROW(method->start(system, 0.0, std::vector<double>{1.0}), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(AllIntegrators, EveryIntegratorSession,
                         ::testing::Values("cvode_bdf", "cvode_adams", "rk45", "rk4"),
                         [](const auto& info) { return std::string(info.param); });

// rk45 restarted with the step it had reached (the sampled controller's restart): within
// the tolerance of the restart that estimates its first step, with fewer evaluations.
TEST(SessionRestart, Rk45KeepsItsStepWithinTheTolerance) {
  IntegratorOptions options;
  options.rtol = 1e-8;
  options.atol = 1e-10;
  const auto method = make_integrator("rk45", options);
  Forced system;
  const std::vector<double> x0 = {1.0, 0.0};
  std::vector<double> ends[2];
  long evals[2] = {0, 0};
  for (int keep = 0; keep < 2; ++keep) {
    auto session = method->start(system, 0.0, x0);
    for (int k = 0; k < 200; ++k) {
      system.u = std::cos(1.7 * k);
      if (k > 0)
        session->reset(0.01 * k, session->x(),
                       keep ? IntegratorSession::Restart::kKeepStep : IntegratorSession::Restart::kEstimate);
      ASSERT_EQ(session->advance_to(0.01 * (k + 1)).outcome, Advance::Outcome::kReached);
    }
    ends[keep].assign(session->x().begin(), session->x().end());
    evals[keep] = session->stats().rhs_evals;
  }
  for (std::size_t i = 0; i < 2; ++i) EXPECT_NEAR(ends[0][i], ends[1][i], 1e-7) << i;
  EXPECT_LT(evals[1], evals[0]);
}

// rk45 keeps the closed loop's states in std::array (16, 20, 22, 26 of them) and any other
// dimension in std::vector (integrators/rk45_integrator.cpp): the same operations, so the
// same numbers. Sixteen coupled, forced states against the same sixteen plus one that stays
// exactly 0 (its error and its derivative are 0, so the steps are the same), with the first
// step given (the starting-step estimate averages over the dimension): every step end and
// every dense-output value bit for bit.
TEST(SessionRk45, FixedSizeStatesGiveTheDynamicOnesNumbers) {
  class Chain final : public OdeSystem {
   public:
    explicit Chain(std::size_t n) : n_(n) {}
    std::size_t dimension() const override { return n_; }
    void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override {
      for (std::size_t i = 0; i < 16; ++i)
        dxdt[i] = -0.5 * x[i] + 0.8 * x[(i + 1) % 16] + std::sin(t + 0.3 * static_cast<double>(i));
      for (std::size_t i = 16; i < n_; ++i) dxdt[i] = -x[i];
    }

   private:
    std::size_t n_;
  };
  struct DenseLog final : StepObserver {
    std::vector<double> t, x;
    void on_step(const StepView& v) override {
      t.push_back(v.t);
      x.insert(x.end(), v.x.begin(), v.x.begin() + 16);
      std::vector<double> mid(v.x.size());
      (*v.x_at)(0.5 * (v.t_start + v.t), mid);
      x.insert(x.end(), mid.begin(), mid.begin() + 16);
    }
  };
  IntegratorOptions options;
  options.rtol = 1e-7;
  options.atol = 1e-9;
  options.h_initial = 1e-3;
  const auto method = make_integrator("rk45", options);
  DenseLog logs[2];
  IntegratorStats stats[2];
  for (int padded = 0; padded < 2; ++padded) {
    const Chain system(padded ? 17 : 16);
    std::vector<double> x0(system.dimension(), 0.0);
    for (std::size_t i = 0; i < 16; ++i) x0[i] = std::cos(static_cast<double>(i));
    auto session = method->start(system, 0.0, x0);
    session->set_observer(&logs[padded]);
    ASSERT_EQ(session->advance_to(20.0).outcome, Advance::Outcome::kReached);
    stats[padded] = session->stats();
  }
  ASSERT_GT(logs[0].t.size(), 90u);  // 98 steps
  EXPECT_EQ(logs[0].t, logs[1].t);
  EXPECT_EQ(logs[0].x, logs[1].x);
  expect_counters_equal(stats[0], stats[1], "16 and 17 states");
}

}  // namespace
}  // namespace quadsim
