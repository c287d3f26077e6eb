// validate() is the engine's one gate for every front end: a scenario built in code gets
// the same messages as the command line, and simulate() refuses an invalid one before
// integrating.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/config/toml.hpp"

namespace quadsim {
namespace {

std::string validation_message(const Scenario& s) {
  try {
    validate(s);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<valid>";
}

TEST(Validate, ThePaperScenarioIsValid) { EXPECT_EQ(validation_message(paper_scenario()), "<valid>"); }

TEST(Validate, NamesTheKeyTheValueAndWhatWasExpected) {
  Scenario s;
  s.controller.epsilon = -1.0;
  EXPECT_EQ(validation_message(s), "controller.epsilon = -1.0: expected a finite number > 0");
  s = {};
  s.vehicle.m = std::nan("");
  EXPECT_EQ(validation_message(s), "vehicle.m = nan: expected a finite number > 0");
  s = {};
  s.controller.k[4] = -2.0;  // an array element is named
  EXPECT_EQ(validation_message(s), "controller.k[4] = -2.0: expected a finite number >= 0");
  s = {};
  s.integrator_options.max_steps = -5;  // an integer key prints as an integer
  EXPECT_EQ(validation_message(s), "integrator.max_steps = -5: expected an integer >= 0");
  s = {};
  s.max_output_bytes = 0;
  EXPECT_EQ(validation_message(s), "scenario.max_output_bytes = 0: expected an integer > 0");
  s = {};
  s.integrator = "euler";
  EXPECT_EQ(validation_message(s), "integrator.name = \"euler\": unknown value; valid values: cvode_bdf, cvode_adams, rk45, rk4");
}

TEST(Validate, RelationsBetweenKeys) {
  Scenario s;
  s.output_dt = 30.0;
  EXPECT_EQ(validation_message(s), "scenario.output_dt = 30.0: expected <= scenario.t_final = 20.0");
  s = {};
  s.controller.switching_mode = SwitchingMode::kEvent;
  EXPECT_NE(validation_message(s).find("set controller.switching = \"sign\""), std::string::npos);
  s = {};
  s.integrator = "rk4";
  s.integrator_options.h = 25.0;
  EXPECT_EQ(validation_message(s), "integrator.h = 25.0: expected <= scenario.t_final = 20.0");
  s.integrator = "rk45";  // h is rk4's only
  EXPECT_EQ(validation_message(s), "<valid>");
}

// Tolerances and steps that cannot work are refused with the values in the message.
TEST(Validate, MeaninglessTolerancesAndSteps) {
  Scenario s;
  for (const double rtol : {1.0, 10.0, 1e300}) {
    s.integrator_options.rtol = rtol;
    EXPECT_EQ(validation_message(s).rfind("integrator.rtol = " + format_double(rtol) + ": expected < 1", 0), 0u)
        << validation_message(s);
  }
  s.integrator_options.rtol = 1e-16;
  EXPECT_EQ(validation_message(s).rfind("integrator.rtol = 1e-16: expected >= 1e-15", 0), 0u) << validation_message(s);
  s = {};
  s.integrator_options.h_initial = 0.1;
  s.integrator_options.h_max = 0.01;
  EXPECT_EQ(validation_message(s), "integrator.h_initial = 0.1: expected <= integrator.h_max = 0.01");
  s.integrator_options.h_max = 0.0;  // unlimited
  EXPECT_EQ(validation_message(s), "<valid>");
  s.integrator_options.h_initial = 30.0;
  EXPECT_EQ(validation_message(s), "integrator.h_initial = 30.0: expected <= scenario.t_final = 20.0");
  s = {};
  s.integrator = "rk4";
  s.integrator_options.h_max = 1e-4;  // rk4 steps with h = 1e-3
  EXPECT_EQ(validation_message(s).rfind("integrator.h = 0.001: expected <= integrator.h_max = 0.0001", 0), 0u)
      << validation_message(s);
  // A step budget that no run can finish within.
  s = {};
  s.integrator_options.h_max = 1e-6;  // at least 2e7 steps
  EXPECT_NE(validation_message(s).find("needs at least 2e+07 steps for scenario.t_final = 20.0, above the step budget "
                                       "of 1000000"),
            std::string::npos)
      << validation_message(s);
  s = {};
  s.integrator = "rk4";
  s.integrator_options.h = 1e-3;
  s.integrator_options.max_steps = 19999;  // 20000 steps of 1 ms
  EXPECT_NE(validation_message(s).find("needs at least 20000 steps"), std::string::npos) << validation_message(s);
  s.integrator_options.max_steps = 20000;
  EXPECT_EQ(validation_message(s), "<valid>");
}

// max_steps = 0: the budget grows with the simulated time; an explicit one is absolute.
TEST(StepBudget, PerSecondOfSimulatedTimeUnlessGiven) {
  Scenario s;
  EXPECT_EQ(step_budget(s), 1000000);  // 20 s of the paper scenario
  s.t_final = 2100.0;
  EXPECT_EQ(step_budget(s), 105000000);
  s.t_final = 0.05;
  EXPECT_EQ(step_budget(s), 50000);  // counted as 1 s: a start-up takes steps too
  s.max_steps_per_second = 10.0;
  EXPECT_EQ(step_budget(s), 10);
  s.integrator_options.max_steps = 1234;
  EXPECT_EQ(step_budget(s), 1234);
}

// The size estimate is what a run records: rows x columns x 8 bytes of every dataset.
TEST(OutputEstimate, IsTheSizeOfTheRecordedDatasets) {
  for (const bool adaptive : {false, true}) {
    Scenario s;
    s.t_final = 2.0;
    s.output_dt = 0.03;  // 68 samples, the last after 0.02 s
    s.integrator = adaptive ? "rk45" : "rk4";
    s.integrator_options.h = 0.01;
    s.integrator_options.max_steps = adaptive ? 400 : 0;
    s.controller.reaching_law = ReachingLaw::kAdaptiveIntegral;  // 10 aux columns
    const RunResult run = simulate(s, RunOptions{.record_steps = true});
    ASSERT_TRUE(run.status.ok()) << run.status.text();
    double bytes = 8.0 * static_cast<double>(run.t.size());
    for (const Table* table : {&run.state, &run.aux_state, &run.control, &run.surface, &run.gain, &run.reference})
      bytes += 8.0 * static_cast<double>(table->data.size());
    const double step_bytes =
        8.0 * static_cast<double>(run.step_t.size() + run.step_control.data.size() + run.step_surface.data.size() +
                                  run.step_surface_rate.data.size());
    const OutputEstimate grid = estimated_output(s, false), with_steps = estimated_output(s, true);
    EXPECT_EQ(grid.samples, static_cast<double>(run.t.size()));
    EXPECT_EQ(grid.bytes, bytes);
    if (adaptive) {  // bounded by the budget: 400 steps and the initial point
      EXPECT_EQ(with_steps.step_rows, 401.0);
      EXPECT_LE(step_bytes, with_steps.bytes - grid.bytes);
    } else {  // rk4: exactly its 200 steps and the initial point
      EXPECT_EQ(with_steps.step_rows, static_cast<double>(run.step_t.size()));
      EXPECT_EQ(with_steps.bytes, bytes + step_bytes);
    }
    s.max_output_bytes = static_cast<long>(with_steps.bytes) - 1;  // one byte short
    EXPECT_EQ(validation_message(s), "<valid>");                   // the grid fits
    EXPECT_THROW(simulate(s, RunOptions{.record_steps = true}), ConfigError);
  }
}

// The command line and the engine give one message for the same bad value.
TEST(Validate, SameMessageAsTheCommandLine) {
  std::string cli_message;
  try {
    config::load_config(std::nullopt, {"controller.q0=-3"});
  } catch (const ConfigError& e) {
    cli_message = e.what();
  }
  Scenario s;
  s.controller.q0 = -3.0;
  EXPECT_NE(cli_message.find(validation_message(s)), std::string::npos) << cli_message;
}

TEST(Validate, SimulateRefusesAnInvalidScenarioBeforeIntegrating) {
  Scenario s;
  s.t_final = -1.0;
  EXPECT_THROW(simulate(s), ConfigError);
}

TEST(ScenarioKeys, EveryKeyAddressesAFieldOfItsSection) {
  Scenario s;
  for (const ScenarioKey& key : scenario_keys()) {
    EXPECT_EQ(find_scenario_key(key.section, key.name), &key);
    EXPECT_FALSE(key.doc.empty()) << key.full_name();
    EXPECT_FALSE(format_value(key.get(s)).empty()) << key.full_name();
  }
  EXPECT_EQ(find_scenario_key("vehicle", "mass"), nullptr);
  EXPECT_EQ(scenario_sections().size(), 9u);  // ... vehicle, uncertainty, envelope, metrics
}

// set_key, for scenarios built in code: a whole number sets an integer key, anything else
// is refused as the front ends refuse it (0.5 was once truncated to 0, and NaN undefined).
TEST(ScenarioKeys, SetKeyTakesWholeNumbersForIntegers) {
  Scenario s;
  set_key(s, "integrator.max_steps", 2.0e5);
  EXPECT_EQ(s.integrator_options.max_steps, 200000);
  const auto message = [&s](double v) -> std::string {
    try {
      set_key(s, "controller.delay_samples", v);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(accepted)";
  };
  EXPECT_EQ(message(0.5), "set_key: controller.delay_samples = 0.5: expected an integer");
  EXPECT_EQ(message(NAN), "set_key: controller.delay_samples = nan: expected an integer");
  EXPECT_EQ(message(1e30), "set_key: controller.delay_samples = 1e+30: expected an integer");
  EXPECT_EQ(message(1.0), "(accepted)");
  EXPECT_EQ(s.controller.delay_samples, 1);
  // A choice names the value and the nearest valid one, as the configuration files do.
  try {
    set_key(s, "controller.switching", std::string("sgn"));
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "controller.switching = \"sgn\": unknown value (did you mean \"sign\"?); valid values: sign, sat, tanh");
  }
}

}  // namespace
}  // namespace quadsim
