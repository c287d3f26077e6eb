// The flight envelope (docs/model.md §13) and the model uncertainty of the plant
// (docs/model.md §14).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <optional>

#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/envelope.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/integrators/registry.hpp"

namespace quadsim {
namespace {

Scenario event_mode(Scenario s) {
  s.controller.switching = Switching::kSign;
  s.controller.switching_mode = SwitchingMode::kEvent;
  return s;
}

// The first time a sampled function g falls through zero, by linear interpolation
// between the samples that bracket the fall.
std::optional<double> first_fall(const RunResult& run, const std::function<double(std::size_t)>& g) {
  for (std::size_t i = 1; i < run.t.size(); ++i) {
    const double a = g(i - 1), b = g(i);
    if (a > 0.0 && b <= 0.0) return run.t[i - 1] + (run.t[i] - run.t[i - 1]) * a / (a - b);
  }
  return std::nullopt;
}

std::span<const double> state_row(const RunResult& run, std::size_t i) {
  return {run.state.data.data() + i * run.state.cols(), run.state.cols()};
}

// A limit that is never reached adds root functions but must not change a single step:
// the paper scenario gives bit-identical samples and the same statistics.
TEST(Envelope, UnreachedLimitsChangeNothing) {
  for (const IntegratorInfo& info : integrator_registry()) {
    for (bool event : {false, true}) {
      Scenario s = paper_scenario();
      s.t_final = 6.0;
      s.integrator = std::string(info.name);
      if (event) s = event_mode(s);
      const RunResult free = simulate(s);
      s.envelope.tilt_max_deg = 80.0;
      s.envelope.position_error_max = 5.0;
      const RunResult guarded = simulate(s);
      SCOPED_TRACE(std::string(info.name) + (event ? " event" : " smooth"));
      ASSERT_TRUE(free.status.ok());
      ASSERT_TRUE(guarded.status.ok());
      EXPECT_EQ(free.state.data, guarded.state.data);
      EXPECT_EQ(free.control.data, guarded.control.data);
      EXPECT_EQ(free.stats.steps, guarded.stats.steps);
      EXPECT_EQ(free.stats.rhs_evals, guarded.stats.rhs_evals);
      EXPECT_EQ(free.stats.events, guarded.stats.events);
      // Root functions are evaluated together: smooth mode gains them, event mode has
      // its surfaces' already.
      if (!event) {
        EXPECT_GT(guarded.stats.root_evals, 0);
      }
    }
  }
}

// The run stops where the unconstrained run crosses the limit. The crossing time of the
// free run comes from its samples on a 1 ms grid (linear interpolation of the limit
// function between samples: error ~ h^2 g''/(8 g'), below 1e-6 s here).
TEST(Envelope, StopsWhereTheFreeRunLeavesIt) {
  struct Case {
    const char* integrator;
    bool event;
    double tilt_max_deg, position_error_max;
  };
  const Case cases[] = {{"cvode_bdf", false, 40.0, 0.0}, {"cvode_adams", false, 0.0, 2.5},
                        {"rk45", false, 40.0, 0.0},      {"rk4", false, 0.0, 2.5},
                        {"rk45", true, 40.0, 0.0},       {"cvode_bdf", true, 0.0, 2.5}};
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.integrator) + (c.event ? " event" : " smooth"));
    Scenario s = paper_scenario();
    set_key(s, "scenario.disturbance_amplitude", 5.0);  // 2.5 q0: the position error grows to metres
    s.t_final = 4.0;
    s.output_dt = 1e-3;
    s.integrator = c.integrator;
    s.integrator_options.rtol = 1e-9;
    s.integrator_options.atol = 1e-11;
    s.integrator_options.h = 1e-4;
    if (c.event) s = event_mode(s);
    const RunResult free = simulate(s);
    ASSERT_TRUE(free.status.ok()) << free.status.text();
    std::optional<double> crossing;
    if (c.tilt_max_deg > 0.0)
      crossing = first_fall(free, [&](std::size_t i) { return c.tilt_max_deg - tilt_deg(state_row(free, i)); });
    else
      crossing = first_fall(free, [&](std::size_t i) {
        return c.position_error_max - position_error(*make_reference(s), free.t[i], state_row(free, i));
      });
    ASSERT_TRUE(crossing.has_value());

    s.envelope.tilt_max_deg = c.tilt_max_deg;
    s.envelope.position_error_max = c.position_error_max;
    const RunResult stopped = simulate(s);
    EXPECT_EQ(stopped.status.code, RunStatus::Code::kEnvelope) << stopped.status.text();
    EXPECT_NEAR(stopped.status.t_reached, *crossing, 1e-5);
    ASSERT_FALSE(stopped.t.empty());
    EXPECT_LE(stopped.t.back(), stopped.status.t_reached);
    EXPECT_GT(stopped.t.back(), stopped.status.t_reached - s.output_dt * 1.000001);
    // The samples before the stop are the free run's.
    const std::size_t n = stopped.t.size();
    for (std::size_t k = 0; k < stopped.state.cols(); ++k)
      EXPECT_NEAR(stopped.state(n - 1, k), free.state(n - 1, k), 1e-7) << "state " << k;
    EXPECT_EQ(stopped.stats.events, c.event ? static_cast<long>(stopped.events.size()) : 0);
  }
}

// The paper scenario starts 1 m from its reference (y_d(0) = 1): a tighter limit stops
// the run at t = 0 with the initial sample only.
TEST(Envelope, StartingOutsideStopsAtOnce) {
  Scenario s = paper_scenario();
  s.envelope.position_error_max = 0.5;
  const RunResult run = simulate(s);
  EXPECT_EQ(run.status.code, RunStatus::Code::kEnvelope);
  EXPECT_EQ(run.status.t_reached, 0.0);
  EXPECT_EQ(run.t.size(), 1u);
  EXPECT_NE(run.status.message.find("envelope.position_error_max"), std::string::npos);
  EXPECT_EQ(status_name(run.status.code), "ENVELOPE");
}

TEST(Envelope, LimitsAreValidated) {
  Scenario s = paper_scenario();
  s.envelope.tilt_max_deg = 180.0;
  EXPECT_THROW(validate(s), ConfigError);
  s.envelope.tilt_max_deg = -1.0;
  EXPECT_THROW(validate(s), ConfigError);
  s.envelope.tilt_max_deg = 0.0;
  s.envelope.position_error_max = std::nan("");
  EXPECT_THROW(validate(s), ConfigError);
}

// A heavier plant than the controller's model: with the disturbance off, a reference at
// rest and a boundary layer wide enough to stay linear (sat, eps = 10), the altitude loop
// settles where w_z/s + g (1/s - 1) = 0 with w_z = -(q0/eps + k_z) S_z and S_z = -c_z e_z:
//   e_z = g (s - 1) / (c_z (q0/eps + k_z)),  s = uncertainty.mass_scale.
TEST(ModelUncertainty, HeavierPlantSettlesBelowTheReference) {
  for (double s_mass : {1.0, 1.2, 0.85}) {
    Scenario s = paper_scenario();
    set_key(s, "scenario.disturbance_amplitude", 0.0);
    set_key(s, "reference.helix.radius", 0.0);
    set_key(s, "reference.helix.climb_rate", 0.0);
    s.controller.switching = Switching::kSat;
    s.controller.epsilon = 10.0;
    s.uncertainty.mass_scale = s_mass;
    s.t_final = 40.0;
    s.output_dt = 0.5;
    s.integrator_options.rtol = 1e-10;
    s.integrator_options.atol = 1e-12;
    const RunResult run = simulate(s);
    ASSERT_TRUE(run.status.ok());
    const auto& c = s.controller;
    const double expected = s.vehicle.g * (s_mass - 1.0) / (c.c[5] * (c.q0 / c.epsilon + c.k[5]));
    const std::size_t last = run.t.size() - 1;
    const double e_z = run.reference(last, 5) - run.state(last, plant_index::kZ);
    EXPECT_NEAR(e_z, expected, 1e-7) << "mass_scale " << s_mass;
  }
}

// The plant integrates the scaled inertias and the controller keeps the model's: the
// roll, pitch and yaw accelerations are those of a Quadrotor with the true vehicle under
// the inputs the (nominal) controller applies.
TEST(ModelUncertainty, PlantUsesTheScaledVehicle) {
  Scenario s = paper_scenario();
  s.uncertainty = {1.1, 0.8, 1.25, 0.9};
  const ClosedLoop loop(s);
  std::vector<double> x = loop.initial_state(), dx(x.size());
  x[plant_index::kPhi] = 0.05;
  x[plant_index::kThetaDot] = 0.3;
  x[plant_index::kPsiDot] = -0.2;
  const double t = 0.9;
  loop.rhs(t, x, dx);
  const Diagnostics d = loop.diagnostics(t, x);

  const Quadrotor truth(true_vehicle(s), s.friction);
  EXPECT_DOUBLE_EQ(truth.params().m, 1.1 * s.vehicle.m);
  EXPECT_DOUBLE_EQ(truth.params().Jz, 0.9 * s.vehicle.Jz);
  PlantState plant, d_plant;
  std::copy_n(x.begin(), 12, plant.begin());
    const auto disturbances = make_disturbances(s);
  DisturbanceSample disturbance;
  for (std::size_t c = 0; c < disturbance.size(); ++c) disturbance[c] = disturbances[c]->value(t);
  truth.derivatives(plant, d.applied, d.rotor_residual, disturbance, d_plant);
  for (int i = 0; i < 12; ++i) EXPECT_DOUBLE_EQ(dx[i], d_plant[i]) << "state " << i;

  // The controller's inputs are those of the unperturbed loop at the same state.
  Scenario nominal = s;
  nominal.uncertainty = {};
  const Diagnostics d0 = ClosedLoop(nominal).diagnostics(t, x);
  for (int k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(d.commanded[k], d0.commanded[k]);
}

}  // namespace
}  // namespace quadsim
