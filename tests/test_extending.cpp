// docs/extending.md, done from outside the library: a reference, a disturbance, a
// reaching law, an integrator and a metric, each defined in this file and added to its
// registry, then configured by key (the TOML front end), run, and checked against
// something independent:
//   circle (reference)       x_d = R cos(w t), y_d = R sin(w t): the controller tracks it
//   pulse (disturbance)      d = value on [start, end): its two jumps are integration
//                            boundaries, and z's acceleration follows it exactly
//   quadratic (reaching law) q_j = q0 + kbar_j S_j^2, through the right-hand side that
//                            reads the law's functions; a copy of `nominal` added the same
//                            way gives the compiled nominal kernel's results bit for bit
//   heun (integrator)        the explicit trapezoidal rule, fixed step: measured order 2
//   peak_tilt_deg (metric)   the largest tilt on the window, in the run attributes
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "quadsim/analysis/metric_registry.hpp"
#include "quadsim/config/toml.hpp"
#include "quadsim/controllers/reaching_laws/builtin.hpp"
#include "quadsim/engine/envelope.hpp"
#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/config/sweep.hpp"
#include "quadsim/ensemble/run_file.hpp"
#include "quadsim/ensemble/sweep_job.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/integrators/root_location.hpp"
#include "quadsim/models/disturbance.hpp"
#include "quadsim/models/reference.hpp"

namespace quadsim {
namespace {

// ---- the five additions ---------------------------------------------------------------

struct Circle final : Reference {
  double r = 1.0, w = 1.0, h = 1.0;
  ReferenceSample sample(double t) const override {
    const double c = std::cos(w * t), s = std::sin(w * t);
    ReferenceSample ref;
    ref.x = {r * c, -r * w * s, -r * w * w * c};
    ref.y = {r * s, r * w * c, -r * w * w * s};
    ref.z = {h, 0.0, 0.0};
    ref.psi = {0.0, 0.0, 0.0};
    set_yaw_trig(ref);
    return ref;
  }
};

ReferenceInfo circle_info() {
  ReferenceInfo info{"test_circle", "a circle at constant height", {}, {}};
  info.parameters = {{"radius", "R (m)", 1.0, ValueCheck::kPositive},
                     {"angular_rate", "w (rad/s)", 1.0},
                     {"height", "h (m)", 1.0}};
  info.make = [](const Parameters& p) {
    auto c = std::make_shared<Circle>();
    c->r = p.number("radius");
    c->w = p.number("angular_rate");
    c->h = p.number("height");
    return c;
  };
  return info;
}

struct Pulse final : Disturbance {
  double level = 0.0, start = 0.0, end = 0.0;
  double value(double t) const override { return t >= start && t < end ? level : 0.0; }
  std::vector<double> discontinuities(double t0, double t1) const override {
    std::vector<double> out;
    for (const double t : {start, end})
      if (t > t0 && t <= t1) out.push_back(t);
    return out;
  }
};

DisturbanceInfo pulse_info() {
  DisturbanceInfo info{"test_pulse", "d = value on [start, end), 0 elsewhere", {}, {}};
  info.parameters = {{"value", "the level (m/s^2, rad/s^2)", 1.0}, {"start", "s", 1.0}, {"end", "s", 2.0}};
  info.make = [](const Parameters& p) {
    if (!(p.number("end") > p.number("start")))
      throw std::invalid_argument(p.key("end") + ": expected > " + p.key("start"));
    auto d = std::make_shared<Pulse>();
    d->level = p.number("value");
    d->start = p.number("start");
    d->end = p.number("end");
    return d;
  };
  return info;
}

struct QuadraticLaw {
  static constexpr std::string_view kName = "test_quadratic";
  static constexpr std::string_view kDoc = "q_j = q0 + kbar_j S_j^2";
  static constexpr LawState kState = LawState::kNone;
  static constexpr bool kFirstOrderSliding = true;
  static double gain(const LawContext& c, int j, double S, double) { return c.params.q0 + c.params.kbar[j] * S * S; }
  static void prepare(const LawContext& c, const ControllerInputs&, ControllerPreparation& prep) {
    for (int j = 0; j < kChannelCount; ++j) prep.q[j] = gain(c, j, prep.channel[j].S, 0.0);
  }
  static void rates(const LawContext&, const std::array<double, kChannelCount>&, std::array<double, kChannelCount>& v) {
    v.fill(0.0);
  }
};

// The explicit trapezoidal rule (Heun): k1 = f(t, x), k2 = f(t + h, x + h k1),
// x_new = x + h (k1 + k2) / 2; order 2. Outputs and roots on the cubic Hermite of the step.
class HeunSession final : public ExplicitStepSession {
 public:
  HeunSession(const OdeSystem& system, const IntegratorOptions& o, double t0, std::span<const double> x0)
      : ExplicitStepSession("test_heun", system, o, t0, x0), x_(x0.size()), f_(x0.size()), stage_(x0.size()),
        k2_(x0.size()), x_new_(x0.size()), f_new_(x0.size()) {
    start(t0, x0);
  }

 private:
  struct Hermite {
    HeunSession* s;
    void operator()(double tau, std::span<double> out) const {
      const double dt = s->t_new_ - s->t_, u = (tau - s->t_) / dt, u2 = u * u, u3 = u2 * u;
      for (std::size_t i = 0; i < s->x_.size(); ++i)
        out[i] = (2 * u3 - 3 * u2 + 1) * s->x_[i] + (u3 - 2 * u2 + u) * dt * s->f_[i] + (-2 * u3 + 3 * u2) * s->x_new_[i] +
                 (u3 - u2) * dt * s->f_new_[i];
    }
  };
  void start(double t, std::span<const double> x) {
    t_ = t_grid_ = t;
    k_ = 1;
    std::copy(x.begin(), x.end(), x_.begin());
    ++stats_.rhs_evals;
    system().rhs(t_, x_, f_);
  }
  void do_reset(double t, std::span<const double> x, Restart) override {
    restart_roots(t, x);
    start(t, x);
  }
  Advance::Outcome do_advance(double t_end) override {
    const StepInterpolant x_of_t(hermite_);
    if (inside_step()) {
      if (resume_step(x_of_t)) return Advance::Outcome::kRoot;
      x_.swap(x_new_);
      f_.swap(f_new_);
      t_ = t_new_;
    }
    const double h = options().h;
    while (t_ < t_end) {
      check_step(t_, t_end);
      t_new_ = t_grid_ + static_cast<double>(k_++) * h;
      if (t_new_ >= t_end - 1e-9 * h) t_new_ = t_end;
      const double dt = t_new_ - t_;
      for (std::size_t i = 0; i < x_.size(); ++i) stage_[i] = x_[i] + dt * f_[i];
      system().rhs(t_new_, stage_, k2_);
      for (std::size_t i = 0; i < x_.size(); ++i) x_new_[i] = x_[i] + 0.5 * dt * (f_[i] + k2_[i]);
      system().rhs(t_new_, x_new_, f_new_);
      stats_.rhs_evals += 2;
      if (accept_step(t_, t_new_, x_new_, x_of_t)) return Advance::Outcome::kRoot;
      x_.swap(x_new_);
      f_.swap(f_new_);
      t_ = t_new_;
    }
    stand_at(t_, x_);
    return Advance::Outcome::kReached;
  }
  std::vector<double> x_, f_, stage_, k2_, x_new_, f_new_;
  double t_ = 0.0, t_new_ = 0.0, t_grid_ = 0.0;
  long k_ = 1;
  Hermite hermite_{this};
};

class HeunIntegrator final : public Integrator {
 public:
  using Integrator::Integrator;
  std::string_view name() const override { return "test_heun"; }

 private:
  std::unique_ptr<IntegratorSession> make_session(const OdeSystem& system, double t0,
                                                  std::span<const double> x0) const override {
    return std::make_unique<HeunSession>(system, options(), t0, x0);
  }
};

MetricInfo peak_tilt_info() {
  return {"test_peak_tilt_deg", {{"test_peak_tilt_deg", "deg"}},
          "the largest tilt of the body z axis from the vertical on the window", MetricSpan::kWindow, {},
          [](const MetricContext& c) {
            double peak = 0.0;
            for (std::size_t i = 0; i < c.run.t.size(); ++i)
              if (c.run.t[i] >= c.window.t_a && c.run.t[i] <= c.window.t_b) peak = std::max(peak, tilt_deg(c.run.state.row(i)));
            return MetricValue{{peak}, {}};
          }};
}

// Adds the five, once for the whole test program.
class Extended : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    static const bool added = [] {
      reference_registry().add(circle_info());
      disturbance_registry().add(pulse_info());
      reaching_law_registry().add(reaching_law_info_of<QuadraticLaw>());
      ReachingLawInfo copy = reaching_law_info_of<NominalLaw>();
      copy.name = "test_nominal_at_run_time";
      reaching_law_registry().add(copy);
      add_integrator({"test_heun", "explicit trapezoidal rule, fixed step h", "tests/test_extending.cpp", false, 2, false,
                      false, [](const IntegratorOptions& o) -> std::unique_ptr<Integrator> {
                        return std::make_unique<HeunIntegrator>(o);
                      }});
      metric_registry().add(peak_tilt_info());
      return true;
    }();
    (void)added;
  }
  static Scenario load(const std::vector<std::string>& overrides) {
    return config::load_config(std::nullopt, overrides).scenario;
  }
};

// ---- what each addition gets -----------------------------------------------------------

TEST_F(Extended, KeysAppearWithTheirChecks) {
  std::vector<std::string> names;
  for (const auto& k : config::config_keys()) names.push_back(k.name);
  for (const char* key : {"reference.test_circle.radius", "disturbance.z.test_pulse.value", "disturbance.all.test_pulse.end"})
    EXPECT_NE(std::find(names.begin(), names.end(), key), names.end()) << key;
  try {
    load({"reference.test_circle.radius=-1"});
    FAIL() << "a negative radius loaded";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("reference.test_circle.radius = -1.0: expected a finite number > 0"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(load({"disturbance.x.kind=test_pulse", "disturbance.x.test_pulse.end=0.5"}), ConfigError);
  const Scenario s = load({"controller.reaching_law=test_quadratic", "integrator.name=test_heun"});
  EXPECT_EQ(std::get<std::string>(get_key(s, "controller.reaching_law")), "test_quadratic");
  EXPECT_NE(config::effective_config_text(s).find("reaching_law = \"test_quadratic\""), std::string::npos);
}

// The circle, flown by the nominal law: after the first 10 s the position error stays
// within the x-y limit cycle's amplitude of docs/model.md §5.1 (~6.5e-3 m) with margin.
TEST_F(Extended, ReferenceIsTracked) {
  const Scenario s = load({"reference.kind=test_circle", "reference.test_circle.radius=1.5",
                           "reference.test_circle.angular_rate=0.5", "disturbance.all.kind=none"});
  const RunResult run = simulate(s);
  ASSERT_TRUE(run.status.ok()) << run.status.text();
  double worst = 0.0;
  for (std::size_t i = 0; i < run.t.size(); ++i) {
    if (run.t[i] < 10.0) continue;
    EXPECT_NEAR(run.reference(i, 3), 1.5 * std::cos(0.5 * run.t[i]), 1e-12);
    for (int axis = 0; axis < 3; ++axis)
      worst = std::max(worst, std::abs(run.reference(i, 3 + axis) - run.state(i, 6 + 2 * axis)));
  }
  EXPECT_LT(worst, 2e-2);
}

// The pulse on z: its start and end are segment boundaries, and while the vehicle holds
// its altitude the surface of z is the same as the disturbance-free run's except inside
// the pulse (z_ddot gains the level there, nothing else changes before it).
TEST_F(Extended, DisturbanceJumpsAreBoundaries) {
  const Scenario quiet = load({"disturbance.all.kind=none", "scenario.t_final=4", "integrator.name=rk45"});
  Scenario pulsed = quiet;
  set_key(pulsed, "disturbance.z.kind", std::string("test_pulse"));
  set_key(pulsed, "disturbance.z.test_pulse.start", 1.25);
  set_key(pulsed, "disturbance.z.test_pulse.end", 2.5);
  set_key(pulsed, "disturbance.z.test_pulse.value", 2.0);
  RunOptions o;
  o.record_steps = true;
  const RunResult a = simulate(quiet, o), b = simulate(pulsed, o);
  ASSERT_TRUE(a.status.ok() && b.status.ok());
  for (const double jump : {1.25, 2.5})
    EXPECT_NE(std::find(b.step_t.begin(), b.step_t.end(), jump), b.step_t.end()) << jump;
  for (std::size_t i = 0; i < a.t.size() && a.t[i] < 1.25; ++i)
    EXPECT_EQ(a.state.row(i)[10], b.state.row(i)[10]) << a.t[i];  // before the pulse: the same run
  // z's S_dot = -q0 sw - k S + d (docs/model.md §4): inside the pulse the surface moves.
  double moved = 0.0;
  for (std::size_t i = 0; i < a.t.size(); ++i)
    if (a.t[i] > 1.3 && a.t[i] < 2.5) moved = std::max(moved, std::abs(a.surface(i, 5) - b.surface(i, 5)));
  EXPECT_GT(moved, 1e-4);
}

// The law added at run time goes through the right-hand side that reads its functions;
// a copy of nominal added the same way equals the compiled nominal kernel bit for bit.
TEST_F(Extended, ReachingLawRunsThroughTheRuntimeKernel) {
  Scenario compiled = load({"scenario.t_final=5"});
  Scenario runtime = compiled;
  runtime.controller.reaching_law = *reaching_law_registry().find("test_nominal_at_run_time");
  const RunResult a = simulate(compiled), b = simulate(runtime);
  ASSERT_TRUE(a.status.ok() && b.status.ok());
  EXPECT_EQ(a.state.data, b.state.data);
  EXPECT_EQ(a.control.data, b.control.data);
  EXPECT_EQ(a.stats.rhs_evals, b.stats.rhs_evals);
  // The quadratic law: q_j = q0 + kbar_j S_j^2 at every recorded sample.
  Scenario quadratic = compiled;
  quadratic.controller.reaching_law = *reaching_law_registry().find("test_quadratic");
  const RunResult q = simulate(quadratic);
  ASSERT_TRUE(q.status.ok()) << q.status.text();
  for (std::size_t i = 0; i < q.t.size(); i += 50)
    for (int j = 0; j < kChannelCount; ++j)
      EXPECT_DOUBLE_EQ(q.gain(i, j), 2.0 + quadratic.controller.kbar[j] * q.surface(i, j) * q.surface(i, j));
}

// The implicit discretisation (docs/model.md §15.5) reads a law's gains only: the run-time
// copy of nominal gives the built-in law's implicit run bit for bit. A run-time law with
// integral states has no known inclusion and is refused.
TEST_F(Extended, ReachingLawTakesTheImplicitDiscretisation) {
  Scenario compiled = load({"scenario.t_final=5", "controller.switching=sign", "controller.sample_rate=100",
                            "controller.discretization=implicit", "integrator.name=rk45"});
  Scenario runtime = compiled;
  runtime.controller.reaching_law = *reaching_law_registry().find("test_nominal_at_run_time");
  const RunResult a = simulate(compiled), b = simulate(runtime);
  ASSERT_TRUE(a.status.ok() && b.status.ok()) << a.status.text() << "; " << b.status.text();
  EXPECT_EQ(a.state.data, b.state.data);
  EXPECT_EQ(a.control.data, b.control.data);
  static const ReachingLaw twisting_copy = [] {
    ReachingLawInfo copy = reaching_law_info_of<SuperTwistingLaw>();
    copy.name = "test_twisting_at_run_time";
    return reaching_law_registry().add(copy);
  }();
  Scenario integral = compiled;
  integral.controller.reaching_law = twisting_copy;
  try {
    validate(integral);
    ADD_FAILURE() << "a run-time law with integral states was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("the reaching law \"test_twisting_at_run_time\" has integral states"),
              std::string::npos)
        << e.what();
  }
}

// Heun's method through the registry: on x' = -x its error at t = 1 falls as h^2
// (measured order within 0.05 of 2), and it flies the paper scenario.
TEST_F(Extended, IntegratorHasItsOrder) {
  class Decay final : public OdeSystem {
   public:
    std::size_t dimension() const override { return 1; }
    void rhs(double, std::span<const double> x, std::span<double> f) const override { f[0] = -x[0]; }
  } decay;
  std::vector<double> error;
  for (const double h : {0.02, 0.01, 0.005}) {
    IntegratorOptions o;
    o.h = h;
    const auto heun = make_integrator("test_heun", o);
    const IntegrationResult r = heun->integrate(decay, 0.0, std::vector<double>{1.0}, 1.0, {});
    error.push_back(std::abs(r.x_stop[0] - std::exp(-1.0)));
  }
  EXPECT_NEAR(std::log2(error[0] / error[1]), 2.0, 0.05);
  EXPECT_NEAR(std::log2(error[1] / error[2]), 2.0, 0.05);
  const RunResult run = simulate(load({"integrator.name=test_heun", "integrator.h=1e-4", "scenario.t_final=3"}));
  EXPECT_TRUE(run.status.ok()) << run.status.text();
  EXPECT_EQ(run.stats.steps, 30000);
}

// The metric is in the run attributes, with the value computed from the recorded states.
TEST_F(Extended, MetricIsInTheRunAttributes) {
  const Scenario s = load({"scenario.t_final=6"});
  const RunResult run = simulate(s);
  const Attributes attrs = ensemble::run_attributes(s, run);
  const auto it = std::find_if(attrs.begin(), attrs.end(), [](const auto& a) { return a.first == "metrics.test_peak_tilt_deg"; });
  ASSERT_NE(it, attrs.end());
  double peak = 0.0;
  for (std::size_t i = 0; i < run.t.size(); ++i)
    if (run.t[i] >= 3.0 - 1e-9) {
      const double c = std::cos(run.state(i, 0)) * std::cos(run.state(i, 2));
      peak = std::max(peak, std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / std::numbers::pi);
    }
  EXPECT_NEAR(std::get<double>(it->second), peak, 1e-12);
  EXPECT_GT(peak, 0.0);
  // and a column of a sweep's summary, with the same value: one registry entry, every output.
  const ensemble::SweepJob job =
      ensemble::make_sweep_job(config::load_sweep_config("[scenario]\nt_final = 6.0\n[sweep]\nsamples = 1\n", "<test>", {}));
  const SummaryRow row = ensemble::compute_row(job, 0).row;
  EXPECT_EQ(row.numbers[job.layout.number_slot("test_peak_tilt_deg")], std::get<double>(it->second));
  EXPECT_EQ(row.numbers[job.layout.number_slot("rms_position_error")],
            std::get<double>(std::find_if(attrs.begin(), attrs.end(), [](const auto& a) {
                               return a.first == "metrics.rms_position_error";
                             })->second));
}

}  // namespace
}  // namespace quadsim
