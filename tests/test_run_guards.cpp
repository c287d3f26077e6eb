// What simulate() guarantees about a run whatever the numbers do: no NaN or infinity in
// any dataset, a fixed step outside rk4's stability region is flagged, the step budget
// grows with the simulated time, and a stop request ends a run with what it reached.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/engine/step_check.hpp"
#include "quadsim/integrators/registry.hpp"

namespace quadsim {
namespace {

bool all_finite(const RunResult& run) {
  const auto finite = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
  };
  bool ok = finite(run.t) && finite(run.step_t);
  for (const Table* t : {&run.state, &run.aux_state, &run.control, &run.surface, &run.gain, &run.reference,
                         &run.step_control, &run.step_surface})
    ok = ok && finite(t->data);
  return ok;
}

// A sink that checks every value it is handed.
struct ChunkCollector final : RunSink {
  std::size_t chunks = 0;
  bool finite = true;
  void begin(const RunResult&) override {}
  void append(const RunResult& chunk) override {
    ++chunks;
    finite = finite && all_finite(chunk);
  }
};

// A disturbance of 1e305 overflows the state within the first step: every integrator,
// smooth and event mode, ends with a status and no non-finite value in the result.
TEST(KeepFinite, ARunThatOverflowsRecordsOnlyFiniteValues) {
  for (const IntegratorInfo& info : integrator_registry()) {
    for (const bool event : {false, true}) {
      Scenario s;
      s.t_final = 1.0;
      s.integrator = std::string(info.name);
      set_key(s, "scenario.disturbance_amplitude", 1e305);
      if (event) {
        s.controller.switching = Switching::kSign;
        s.controller.switching_mode = SwitchingMode::kEvent;
      }
      const RunResult run = simulate(s, RunOptions{.record_steps = true});
      EXPECT_FALSE(run.status.ok()) << info.name << " event " << event;
      EXPECT_TRUE(all_finite(run)) << info.name << " event " << event << ": " << run.status.text();
      // Streamed, every chunk handed on is finite as well, and the run ends the same way.
      ChunkCollector sink;
      const RunResult streamed = simulate(s, RunOptions{.record_steps = true, .sink = &sink, .chunk_rows = 4});
      EXPECT_EQ(streamed.status.code, run.status.code) << info.name << " event " << event;
      EXPECT_GT(sink.chunks, 0u);
      EXPECT_TRUE(sink.finite) << info.name << " event " << event;
    }
  }
}

// The real-axis and imaginary-axis ends of classical RK4's stability region:
// 1 + z + z^2/2 + z^3/6 + z^4/24 = -1 at z = -2.785293563... (Hairer & Wanner II,
// Fig. IV.2.1), |R(iy)| = 1 at y = 2 sqrt(2).
TEST(FixedStepCheck, StabilityRadiusOfRk4) {
  EXPECT_NEAR(rk4_stability_radius(std::numbers::pi), 2.785293563, 1e-8);
  EXPECT_NEAR(rk4_stability_radius(std::numbers::pi / 2), 2.0 * std::numbers::sqrt2, 1e-8);
  EXPECT_GT(rk4_stability_radius(0.75 * std::numbers::pi), 2.0);
}

// With tanh(S / eps) the attitude channels' surface obeys S_dot = -(k + q0 / eps) S in
// the boundary layer: -210 1/s for the paper's k = 10, q0 = 2, eps = 0.01, so rk4 is
// stable up to h = 2.785 / 210 = 0.0133 s. h = 0.1 s is flagged, h = 1e-3 s is not; with
// eps = 1e-4 (rate 20010 1/s) even h = 1e-3 s is outside the region.
TEST(FixedStepCheck, FlagsAStepOutsideTheStabilityRegion) {
  Scenario s;
  s.integrator = "rk4";
  s.integrator_options.h = 0.1;
  RunResult run = simulate(s);
  ASSERT_TRUE(run.fixed_step);
  EXPECT_TRUE(run.status.ok());
  EXPECT_NEAR(run.fixed_step->stable_h, 2.785293563 / 210.0, 0.02 * 2.785293563 / 210.0);
  EXPECT_TRUE(run.fixed_step->unstable());
  ASSERT_EQ(run.warnings.size(), 1u);
  EXPECT_NE(run.warnings[0].find("rk4 step h = 0.1 s is outside the method's stability region"), std::string::npos)
      << run.warnings[0];

  s.integrator_options.h = 1e-3;
  run = simulate(s);
  ASSERT_TRUE(run.fixed_step);
  EXPECT_FALSE(run.fixed_step->unstable()) << run.fixed_step->stable_h;
  EXPECT_TRUE(run.warnings.empty());

  s.controller.epsilon = 1e-4;
  s.t_final = 2.0;
  run = simulate(s);
  ASSERT_TRUE(run.fixed_step);
  EXPECT_NEAR(run.fixed_step->fastest_rate, 10.0 + 2.0 / 1e-4, 0.01 * 2e4);
  EXPECT_EQ(run.warnings.size(), 1u);

  s = Scenario{};  // the adaptive methods control their own step
  EXPECT_FALSE(simulate(s).fixed_step);
}

// The paper scenario for 2100 s with every other value default: about 1.02 million
// cvode_bdf steps, more than the 20 s run's budget of one million, within the budget
// of 50000 per simulated second.
TEST(StepBudget, ALongRunFinishesWithTheDefaults) {
  Scenario s;
  s.t_final = 2100.0;
  s.output_dt = 1.0;
  const RunResult run = simulate(s);
  EXPECT_TRUE(run.status.ok()) << run.status.text();
  EXPECT_GT(run.stats.steps, 1000000);
  EXPECT_EQ(run.t.back(), 2100.0);
}

// RunOptions::stop: a flag set before the run ends it at its first step (the sample at
// t = 0 kept); set by another thread once the run has passed t = 2 s (of 200 s, a few
// tenths of a second of work), it ends the run there with status INTERRUPTED, and the
// samples it kept are the uninterrupted run's first ones, bit for bit.
TEST(StopRequest, EndsTheRunWithWhatItReached) {
  Scenario s;
  s.t_final = 200.0;
  s.output_dt = 0.1;
  std::atomic<bool> stop{true};
  RunResult run = simulate(s, {.stop = &stop});
  EXPECT_EQ(run.status.code, RunStatus::Code::kInterrupted) << run.status.text();
  EXPECT_EQ(status_name(run.status.code), "INTERRUPTED");
  EXPECT_EQ(run.status.t_reached, 0.0);
  EXPECT_EQ(run.t, std::vector<double>{0.0});

  const RunResult full = simulate(s);
  ASSERT_TRUE(full.status.ok());
  stop = false;
  std::atomic<double> t_now{0.0};
  std::atomic<bool> returned{false};
  std::thread watcher([&] {
    while (t_now.load() < 2.0 && !returned.load()) std::this_thread::sleep_for(std::chrono::microseconds(100));
    stop = true;
  });
  run = simulate(s, {.progress = &t_now, .stop = &stop});
  returned = true;
  watcher.join();
  EXPECT_EQ(run.status.code, RunStatus::Code::kInterrupted) << run.status.text();
  EXPECT_NE(run.status.message.find("INTERRUPTED: stopped on request at t = "), std::string::npos) << run.status.message;
  EXPECT_GE(run.status.t_reached, 2.0);
  EXPECT_LT(run.status.t_reached, s.t_final);
  ASSERT_GE(run.t.size(), 21u);
  ASSERT_LT(run.t.size(), full.t.size());
  EXPECT_LE(run.t.back(), run.status.t_reached);
  EXPECT_TRUE(std::equal(run.t.begin(), run.t.end(), full.t.begin()));
  EXPECT_TRUE(std::equal(run.state.data.begin(), run.state.data.end(), full.state.data.begin()));
  EXPECT_TRUE(std::equal(run.control.data.begin(), run.control.data.end(), full.control.data.begin()));
  EXPECT_LT(run.stats.steps, full.stats.steps);
}

}  // namespace
}  // namespace quadsim
