// The scenario's components (docs/model.md §5.1, §5.2): every registered reference's
// derivatives against central differences at seeded random times; the waypoint
// mission's minimum-snap segments interpolate, rest at the ends and join with continuous
// derivatives up to the sixth; the table reference's quintic spline; every reaching law
// flies the shipped waypoint mission and figure eight within a bound derived from the
// surface dynamics; each disturbance moves only its own channel; a step's time is
// located by every integrator; a sum of sines is the same gust for the same seed and has
// the RMS it was given.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "quadsim/config/toml.hpp"
#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/models/disturbance.hpp"
#include "quadsim/models/reference.hpp"
#include "quadsim/models/spline.hpp"

namespace quadsim {
namespace {

const std::string kConfigs = std::string(QUADSIM_SOURCE_DIR) + "/experiments/configs/";

// A scenario with the reference set by "key=value" overrides (the TOML front end).
Scenario with(const std::vector<std::string>& overrides) { return config::load_config(std::nullopt, overrides).scenario; }

// Every built-in reference with parameters that exercise it (a yaw that turns, a mission
// with yaw, samples of a smooth curve).
std::vector<std::pair<std::string, Scenario>> reference_cases() {
  std::vector<std::pair<std::string, Scenario>> cases;
  cases.emplace_back("helix", with({"reference.helix.radius=1.5", "reference.helix.angular_rate=0.7",
                                    "reference.helix.yaw_rate=0.3"}));
  cases.emplace_back("hover", with({"reference.kind=hover", "reference.hover.position=[1, -2, 3]",
                                    "reference.hover.yaw_rate=-0.2"}));
  cases.emplace_back("lemniscate", with({"reference.kind=lemniscate", "reference.lemniscate.size=1.5",
                                         "reference.lemniscate.angular_rate=0.8", "reference.lemniscate.yaw=0.4",
                                         "reference.lemniscate.yaw_rate=0.1"}));
  cases.emplace_back("waypoints", config::load_config(kConfigs + "waypoints.toml", {"reference.waypoints.yaw=[0, 0, "
                                                                                    "0.5, 1, 1.5, 1, 0, 0]"})
                                      .scenario);
  std::vector<double> t, x, y, z, yaw;
  for (int i = 0; i <= 200; ++i) {
    const double ti = 0.1 * i;
    t.push_back(ti);
    x.push_back(std::sin(0.6 * ti));
    y.push_back(std::cos(0.4 * ti) - 1.0);
    z.push_back(0.05 * ti * ti / (1.0 + 0.05 * ti));
    yaw.push_back(0.2 * std::sin(0.3 * ti));
  }
  Scenario table;
  set_key(table, "reference.kind", std::string("table"));
  set_key(table, "reference.table.t", t);
  set_key(table, "reference.table.x", x);
  set_key(table, "reference.table.y", y);
  set_key(table, "reference.table.z", z);
  set_key(table, "reference.table.yaw", yaw);
  cases.emplace_back("table", table);
  return cases;
}

TEST(References, EveryBuiltinKindIsCovered) {
  std::vector<std::string> covered;
  for (const auto& [name, s] : reference_cases()) covered.push_back(name);
  for (const ReferenceInfo* info : reference_registry().entries())
    if (std::find(covered.begin(), covered.end(), info->name) == covered.end() && info->name.find("test") == std::string::npos)
      ADD_FAILURE() << info->name << " has no case in reference_cases()";
}

// Central differences with h = 1e-4 s: truncation h^2 |p'''| / 6 (below 1e-8 for these
// curves) plus rounding 1e-16 |p| / h; tolerance 1e-6 (1 + |value|).
TEST(References, DerivativesMatchFiniteDifferences) {
  std::mt19937_64 rng(20261224u);
  std::uniform_real_distribution<double> time(0.05, 19.95);
  constexpr double h = 1e-4;
  for (const auto& [name, scenario] : reference_cases()) {
    const auto ref = make_reference(scenario);
    double worst = 0.0;
    for (int trial = 0; trial < 200; ++trial) {
      const double t = time(rng);
      const ReferenceSample r = ref->sample(t), plus = ref->sample(t + h), minus = ref->sample(t - h);
      const AxisReference ReferenceSample::*axes[] = {&ReferenceSample::x, &ReferenceSample::y, &ReferenceSample::z,
                                                      &ReferenceSample::psi};
      for (const auto axis : axes) {
        const double dp = ((plus.*axis).p - (minus.*axis).p) / (2 * h);
        const double dv = ((plus.*axis).v - (minus.*axis).v) / (2 * h);
        EXPECT_NEAR((r.*axis).v, dp, 1e-6 * (1 + std::abs(dp))) << name << " rate at t = " << t;
        EXPECT_NEAR((r.*axis).a, dv, 1e-6 * (1 + std::abs(dv))) << name << " acceleration at t = " << t;
        worst = std::max({worst, std::abs((r.*axis).v - dp), std::abs((r.*axis).a - dv)});
      }
      EXPECT_NEAR(r.sin_psi, std::sin(r.psi.p), 1e-15) << name;
      EXPECT_NEAR(r.cos_psi, std::cos(r.psi.p), 1e-15) << name;
    }
    std::printf("%-11s largest |derivative - central difference| %.2e\n", name.c_str(), worst);
  }
}

// The mission's spline per axis: through every waypoint, at rest (velocity, acceleration,
// jerk 0) at the first and last, and joining with equal derivatives 0..6 at every interior
// waypoint (the minimiser of the squared snap's integral is C^6, docs/model.md §5.1).
TEST(Waypoints, MinimumSnapSegmentsInterpolateRestAndJoinSmoothly) {
  const std::vector<double> t = {0.0, 4.0, 8.0, 12.0, 16.0, 20.0, 24.0, 28.0};
  const std::vector<double> x = {0.0, 0.0, 2.0, 2.0, 0.0, 0.0, 0.0, 0.0};
  const InterpolatingSpline s(t, x, 4, InterpolatingSpline::Ends::kClamped);
  EXPECT_EQ(s.degree(), 7);
  double d[7], left[7], right[7];
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(s.value(t[i]), x[i], 1e-12) << i;
  for (const double end : {t.front(), t.back()}) {
    s.evaluate(end, d);
    for (int k = 1; k <= 3; ++k) EXPECT_NEAR(d[k], 0.0, 1e-12) << "derivative " << k << " at " << end;
  }
  for (std::size_t i = 1; i + 1 < t.size(); ++i) {
    s.evaluate_piece(i - 1, t[i], left);
    s.evaluate_piece(i, t[i], right);
    for (int k = 0; k <= 6; ++k)
      EXPECT_NEAR(left[k], right[k], 1e-9 * (1 + std::abs(left[k]))) << "derivative " << k << " at waypoint " << i;
  }
  // Held at rest outside the mission.
  s.evaluate(-1.0, d);
  EXPECT_EQ(d[0], 0.0);
  EXPECT_EQ(d[1], 0.0);
  s.evaluate(30.0, d);
  EXPECT_EQ(d[0], 0.0);
}

// The table's quintic spline with natural ends: samples of sin every 0.1 s reproduce sin
// between them to 1e-8 (the interpolation error of a quintic spline falls as h^6;
// (0.1)^6 |sin^(6)| / 720 ~ 1.4e-9 away from the ends), derivatives 0..4 are continuous.
TEST(TableReference, QuinticSplineIsAccurateAndSmooth) {
  std::vector<double> t, y;
  for (int i = 0; i <= 100; ++i) {
    t.push_back(0.1 * i);
    y.push_back(std::sin(t.back()));
  }
  const InterpolatingSpline s(t, y, 3, InterpolatingSpline::Ends::kNatural);
  double worst = 0.0;
  for (double ti = 1.0; ti <= 9.0; ti += 0.0137) worst = std::max(worst, std::abs(s.value(ti) - std::sin(ti)));
  EXPECT_LT(worst, 1e-8);
  double left[5], right[5];
  for (std::size_t i = 1; i + 1 < t.size(); ++i) {
    s.evaluate_piece(i - 1, t[i], left);
    s.evaluate_piece(i, t[i], right);
    for (int k = 0; k <= 4; ++k) EXPECT_NEAR(left[k], right[k], 1e-8 * (1 + std::abs(left[k]))) << k << " at " << i;
  }
}

// What the spline references refuse, in one line that names the key: times that do not
// increase, arrays of another length than the times (yaw may be empty: 0 throughout).
TEST(SplineReferences, BadSamplesAreNamed) {
  const auto message = [](const std::vector<std::string>& overrides) -> std::string {
    try {
      validate(with(overrides));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(accepted)";
  };
  EXPECT_EQ(message({"reference.kind=waypoints", "reference.waypoints.times=[0, 2, 2]",
                     "reference.waypoints.x=[0, 1, 2]", "reference.waypoints.y=[0, 0, 0]",
                     "reference.waypoints.z=[0, 1, 1]"}),
            "reference.waypoints.times[2] = 2: expected strictly increasing times (reference.waypoints.times[1] = 2)");
  EXPECT_EQ(message({"reference.kind=waypoints", "reference.waypoints.times=[0, 2, 4]",
                     "reference.waypoints.x=[0, 1]", "reference.waypoints.y=[0, 0, 0]",
                     "reference.waypoints.z=[0, 1, 1]"}),
            "reference.waypoints.x: 2 values for 3 times (reference.waypoints.times)");
  EXPECT_EQ(message({"reference.kind=table", "reference.table.t=[0, 1, 2]", "reference.table.x=[0, 1, 2]",
                     "reference.table.y=[0, 0, 0]", "reference.table.z=[0, 1, 1]", "reference.table.yaw=[0, 1]"}),
            "reference.table.yaw: 2 values for 3 times (reference.table.t); or none for 0");
  EXPECT_EQ(message({"reference.kind=table", "reference.table.t=[0, 1, 2]", "reference.table.x=[0, 1, 2]",
                     "reference.table.y=[0, 0, 0]", "reference.table.z=[0, 1, 1]"}),
            "(accepted)");
}

// ---- missions -------------------------------------------------------------------------

// The bound on a mission's tracking error (stated in docs/model.md §5.1). The surface of
// a position channel obeys S_dot = -q(S) sw(S) - k S + delta(t) (docs/model.md §4 with
// exact cancellation), delta the channel's disturbance and, for x and y, the error of the
// attitude that realises the commanded acceleration. Two parts:
// - forced: with |delta| <= Delta the surface ends within |S| <= S*, the root of
//   q(S*) sw(S*) + k S* = Delta, and e (e_dot + c e = -S) within S* / c. Delta: the
//   disturbance's bound D, plus, for x and y, the command filter's lag T = 2 zeta / wn
//   (0.1 s) times the rate of the acceleration it must realise, |p_d^(3)| + |d_dot|; the
//   attitude inversion couples x and y, so the lateral Delta sums both axes';
// - the limit cycle: inside the layer the loop gain G = q / eps + k meets the command
//   filter's lag, and with G > 2 wn (Routh on s (s + wn)^2 + G wn^2) the layer oscillates
//   at the filter's phase crossover w = wn (zeta = 1: |H(j wn)| = 1/2), where the
//   describing function of q tanh(S / eps), 4 q / (pi A), closes the loop: A = 2 q /
//   (pi wn) in S, A / sqrt(wn^2 + c^2) in e (q: the largest gain of the window; for
//   super_twisting q = k1 |S|^(1/2) with N(A) ~ k1 / A^(1/2): A = (k1 / wn)^2; for
//   adaptive, G(0) = k < 2 wn: none). z has no filter lag: no cycle.
// The check allows three times the sum (the describing function's amplitude is an
// approximation, and the two parts are added although they interact), plus 1e-5 m for
// the integration's own error. Measured against these bounds: docs/model.md §5.1.
double surface_bound(const Scenario& s, int j, double delta) {
  const SmcParams& c = s.controller;
  const double eps = c.epsilon, k = c.k[j];
  const auto g = [&](double S) {
    double q = 0.0;
    switch (s.controller.reaching_law) {
      case ReachingLaw::kNominal: q = c.q0; break;
      case ReachingLaw::kAdaptive: q = c.kbar[j] * S; break;
      case ReachingLaw::kAdaptiveOffset: q = c.q0 + c.kbar[j] * S; break;
      case ReachingLaw::kAdaptiveIntegral: q = c.q0; break;  // q_j(t) >= q0: the bound for q0 holds
      case ReachingLaw::kSuperTwisting: q = 1.5 * std::sqrt(c.st_lipschitz) * std::sqrt(S); break;
      default: break;
    }
    return q * std::tanh(S / eps) + k * S;
  };
  if (!(delta > 0.0)) return 0.0;
  double lo = 0.0, hi = 1.0;
  while (g(hi) < delta) hi *= 2.0;
  for (int i = 0; i < 200; ++i) (g(0.5 * (lo + hi)) < delta ? lo : hi) = 0.5 * (lo + hi);
  return hi;
}

double limit_cycle(const Scenario& s, int j, double q_max) {
  const SmcParams& c = s.controller;
  const double wn = c.filter_wn, cj = c.c[j];
  double A = 0.0;  // in S
  switch (s.controller.reaching_law) {
    case ReachingLaw::kAdaptive: return 0.0;
    case ReachingLaw::kSuperTwisting: {
      const double k1 = 1.5 * std::sqrt(c.st_lipschitz);
      A = (k1 / wn) * (k1 / wn);
      break;
    }
    default:
      if (q_max / c.epsilon + c.k[j] <= 2.0 * wn) return 0.0;
      A = 2.0 * q_max / (std::numbers::pi * wn);
  }
  return A / std::sqrt(wn * wn + cj * cj);
}

struct AxisBound {
  double delta = 0.0;  // m/s^2
  double e_max = 0.0;  // m: three times forced + cycle, plus the integration's 1e-5 m
};

std::array<AxisBound, 3> mission_bounds(const Scenario& s, const RunResult& run) {
  const auto ref = make_reference(s);
  const auto dist = make_disturbances(s);
  constexpr double h = 1e-3;
  const double lag = 2.0 * s.controller.filter_zeta / s.controller.filter_wn;  // s
  const auto [t_a, t_b] = metrics_window(s);
  std::array<double, 3> D{}, rate{};
  for (int axis = 0; axis < 3; ++axis) {
    const AxisReference ReferenceSample::*a = axis == 0 ? &ReferenceSample::x : axis == 1 ? &ReferenceSample::y
                                                                                          : &ReferenceSample::z;
    double jerk = 0.0, d_rate = 0.0;
    for (double t = 0.0; t <= t_b; t += h) {  // the run up to the window's end
      const Disturbance& d = *dist[3 + axis];
      D[axis] = std::max(D[axis], std::abs(d.value(t)));
      d_rate = std::max(d_rate, std::abs(d.value(t + h) - d.value(t)) / h);
      jerk = std::max(jerk, std::abs((ref->sample(t + h).*a).a - (ref->sample(t).*a).a) / h);
    }
    rate[axis] = jerk + d_rate;
  }
  std::array<AxisBound, 3> out;
  for (int axis = 0; axis < 3; ++axis) {
    const int j = 3 + axis;
    double q_max = 0.0;
    for (std::size_t i = 0; i < run.t.size(); ++i)
      if (run.t[i] >= t_a && run.t[i] <= t_b) q_max = std::max(q_max, run.gain(i, j));
    const double delta = axis < 2 ? D[0] + D[1] + lag * (rate[0] + rate[1]) : D[2];
    const double cycle = axis < 2 ? limit_cycle(s, j, q_max) : 0.0;
    out[axis] = {delta, 3.0 * (surface_bound(s, j, delta) / s.controller.c[j] + cycle) + 1e-5};
  }
  return out;
}

// Every law, on each mission as shipped and with no disturbance at all (where the bound
// is the limit cycle's and the filter's lag alone, and a wrong reference derivative would
// stand out).
TEST(Missions, EveryLawFliesTheWaypointsAndTheFigureEightWithinTheBound) {
  for (const char* file : {"waypoints.toml", "figure_eight.toml"}) {
    for (const bool disturbed : {true, false}) {
      for (std::size_t law = 0; law < kReachingLawNames.size(); ++law) {
        Scenario s = config::load_config(kConfigs + file, {}).scenario;
        if (!disturbed) set_key(s, "disturbance.all.kind", std::string("none"));
        s.controller.reaching_law = static_cast<ReachingLaw>(law);
        const RunResult run = simulate(s);
        ASSERT_TRUE(run.status.ok()) << file << " " << kReachingLawNames[law] << ": " << run.status.text();
        const auto bounds = mission_bounds(s, run);
        const auto [t_a, t_b] = metrics_window(s);
        std::array<double, 3> worst{};
        double rms = 0.0;
        int n = 0;
        for (std::size_t i = 0; i < run.t.size(); ++i) {
          if (run.t[i] < t_a || run.t[i] > t_b) continue;
          double e2 = 0.0;
          for (int axis = 0; axis < 3; ++axis) {
            const double e = run.reference(i, 3 + axis) - run.state(i, 6 + 2 * axis);
            worst[axis] = std::max(worst[axis], std::abs(e));
            e2 += e * e;
          }
          rms += e2;
          ++n;
        }
        rms = std::sqrt(rms / n);
        for (int axis = 0; axis < 3; ++axis)
          EXPECT_LE(worst[axis], bounds[axis].e_max)
              << file << (disturbed ? "" : " (no disturbance)") << " " << kReachingLawNames[law] << " axis "
              << "xyz"[axis] << ": Delta " << bounds[axis].delta;
        std::printf("%-18s %-8s %-18s RMS |e| %.2e m; max |e_x|, |e_y|, |e_z| %.2e %.2e %.2e m; bounds %.2e %.2e %.2e\n",
                    file, disturbed ? "as is" : "no dist", std::string(kReachingLawNames[law]).c_str(), rms, worst[0],
                    worst[1], worst[2], bounds[0].e_max, bounds[1].e_max, bounds[2].e_max);
      }
    }
  }
}

// ---- disturbances ---------------------------------------------------------------------

// A step on one channel, none on the others: the closed loop's derivatives differ from
// those without any disturbance in that channel's acceleration row only, by the step.
TEST(Disturbances, EachMovesOnlyItsChannel) {
  constexpr int kRow[6] = {1, 3, 5, 7, 9, 11};  // phi_ddot, theta_ddot, psi_ddot, x_ddot, y_ddot, z_ddot
  Scenario none;
  set_key(none, "disturbance.all.kind", std::string("none"));
  const ClosedLoop quiet(none);
  std::vector<double> x = quiet.initial_state();
  for (std::size_t i = 0; i < 12; ++i) x[i] = 0.05 * static_cast<double>(i + 1);
  std::vector<double> f0(x.size()), f1(x.size());
  quiet.rhs(7.0, x, f0);
  for (std::size_t c = 0; c < 6; ++c) {
    Scenario s = none;
    const std::string channel(kDisturbanceChannels[c]);
    set_key(s, "disturbance." + channel + ".kind", std::string("step"));
    set_key(s, "disturbance." + channel + ".step.value", 0.75);
    set_key(s, "disturbance." + channel + ".step.time", 5.0);
    const ClosedLoop loop(s);
    loop.rhs(7.0, x, f1);
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (static_cast<int>(i) == kRow[c])
        EXPECT_NEAR(f1[i] - f0[i], 0.75, 1e-12) << channel;
      else
        EXPECT_EQ(f1[i], f0[i]) << channel << " row " << i;
    }
  }
}

// A step of z's disturbance at t = 5.0037 s: every integrator ends an accepted step on the
// step's time exactly (the loop restarts there), the rows after it see the new level,
// and the runs agree with each other to their tolerance.
TEST(Disturbances, EveryIntegratorLocatesTheStep) {
  constexpr double kStep = 5.0037;
  std::vector<RunResult> runs;
  for (const IntegratorInfo& info : integrator_registry()) {
    if (info.name.find("test") != std::string_view::npos) continue;
    Scenario s = with({"disturbance.all.kind=none", "disturbance.z.kind=step", "disturbance.z.step.value=3.0",
                       "disturbance.z.step.time=5.0037", "scenario.t_final=8", "integrator.rtol=1e-9",
                       "integrator.atol=1e-11", "integrator.h=1e-4"});
    s.integrator = std::string(info.name);
    RunOptions o;
    o.record_steps = true;
    const RunResult run = simulate(s, o);
    ASSERT_TRUE(run.status.ok()) << info.name << ": " << run.status.text();
    // A segment ends one ulp before the step and the next starts at it.
    const auto at = std::find(run.step_t.begin(), run.step_t.end(), kStep);
    ASSERT_NE(at, run.step_t.end()) << info.name << ": no segment starts at the step";
    ASSERT_NE(at, run.step_t.begin());
    EXPECT_EQ(*(at - 1), std::nextafter(kStep, 0.0)) << info.name;
    runs.push_back(run);
  }
  // The stepped channel, z and z_dot, to 1e-7 (rtol 1e-9, rk4's h = 1e-4 s); the other
  // states, which the x and y loops' limit cycle makes far more sensitive (docs/model.md
  // §11), to 1e-3.
  for (std::size_t r = 1; r < runs.size(); ++r)
    for (std::size_t i = 0; i < runs[0].state.data.size(); ++i)
      ASSERT_NEAR(runs[r].state.data[i], runs[0].state.data[i], i % 12 >= 10 ? 1e-7 : 1e-3)
          << "integrator " << r << ", t = " << runs[0].t[i / 12] << ", state " << i % 12;
}

// A step at a sample instant of the sampled controller (5.0 s = sample 5000 at 1 kHz) is
// a jump too: the segment before it ends one ulp before it, so no stage of that segment
// sees the new level, and the sample is taken at the step. Against the same step 1e-9 s
// later (the sample first, then the step): the runs agree to what 1e-9 s of the step
// moves (3 m/s^2 x 1e-9 s on z_dot), where a last step that saw the new level would move
// z_dot by h / 6 x 3 m/s^2 = 5e-4 m/s (rk4, h = 1e-3 s).
TEST(Disturbances, AStepAtASampleIsAJump) {
  for (const char* integrator : {"rk4", "rk45", "cvode_bdf"}) {
    const auto run = [integrator](const std::string& time) {
      Scenario s = with({"disturbance.all.kind=none", "disturbance.z.kind=step", "disturbance.z.step.value=3.0",
                         "disturbance.z.step.time=" + time, "scenario.t_final=6", "controller.sample_rate=1000",
                         "integrator.rtol=1e-10", "integrator.atol=1e-12", "integrator.h=1e-3"});
      s.integrator = integrator;
      RunOptions o;
      o.record_steps = true;
      return simulate(s, o);
    };
    const RunResult at = run("5.0"), after = run("5.000000001");
    ASSERT_TRUE(at.status.ok()) << integrator << ": " << at.status.text();
    ASSERT_TRUE(after.status.ok()) << integrator << ": " << after.status.text();
    const auto restart = std::find(at.step_t.begin(), at.step_t.end(), 5.0);
    ASSERT_NE(restart, at.step_t.end()) << integrator;
    EXPECT_EQ(*(restart - 1), std::nextafter(5.0, 0.0)) << integrator;
    for (std::size_t i = 0; i < at.t.size(); ++i) {
      EXPECT_NEAR(at.state(i, 11), after.state(i, 11), 1e-7) << integrator << ", z_dot at t = " << at.t[i];
      EXPECT_NEAR(at.state(i, 10), after.state(i, 10), 1e-7) << integrator << ", z at t = " << at.t[i];
    }
  }
}

// The same seed, the same gust; another seed, another; its mean square over 2000 s is
// rms^2 to 2 % (the cross terms of different frequencies average out as 1 / (T dw)).
TEST(Disturbances, SumOfSinesIsRepeatableAndHasItsRms) {
  const auto gust = [](long seed) {
    Scenario s;
    set_key(s, "disturbance.x.kind", std::string("sum_of_sines"));
    set_key(s, "disturbance.x.sum_of_sines.rms", 0.7);
    set_key(s, "disturbance.x.sum_of_sines.seed", seed);
    return make_disturbances(s)[3];
  };
  const auto a = gust(11), b = gust(11), c = gust(12);
  double differs = 0.0, mean_square = 0.0;
  int n = 0;
  for (double t = 0.0; t < 2000.0; t += 0.01, ++n) {
    EXPECT_EQ(a->value(t), b->value(t));
    differs = std::max(differs, std::abs(a->value(t) - c->value(t)));
    mean_square += a->value(t) * a->value(t);
  }
  EXPECT_GT(differs, 0.1);
  EXPECT_NEAR(std::sqrt(mean_square / n), 0.7, 0.02 * 0.7);
}

}  // namespace
}  // namespace quadsim
