#pragma once
// Everything that defines one run: plain data. The defaults are the paper scenario
// (docs/model.md §5); validate() is the one place that decides what is legal, for
// every front end.

#include <array>
#include <memory>
#include <stdexcept>
#include <vector>
#include <string>
#include <string_view>

#include "quadsim/controllers/smc_params.hpp"
#include "quadsim/engine/switched/switched_system.hpp"
#include "quadsim/integrators/integrator.hpp"
#include "quadsim/models/disturbance.hpp"
#include "quadsim/models/quadrotor.hpp"
#include "quadsim/models/quadrotor_params.hpp"
#include "quadsim/models/reference.hpp"
#include "quadsim/models/component.hpp"

namespace quadsim {

// `integrator.jacobian` (docs/model.md §8): where cvode_bdf's Newton matrix comes from.
// kDifferenceQuotient: CVODE's own difference quotients of the right-hand side;
// kAnalytic: the closed loop's df/dx by the chain rule (docs/model.md §8.1).
enum class JacobianSource { kDifferenceQuotient, kAnalytic };
inline constexpr std::array<std::string_view, 2> kJacobianSourceNames = {"difference_quotient", "analytic"};

// The flight envelope (docs/model.md §13). A limit of 0 is no limit: by default a run is
// never stopped for leaving it.
struct EnvelopeLimits {
  double tilt_max_deg = 0.0;        // tilt of the body z axis from the vertical (deg)
  double position_error_max = 0.0;  // |p_d - p| (m)
};

// The true vehicle against the controller's model of it (docs/model.md §14): the plant
// uses these multiples of `vehicle`, the controller `vehicle` itself.
struct ModelUncertainty {
  double mass_scale = 1.0;
  double Jx_scale = 1.0;
  double Jy_scale = 1.0;
  double Jz_scale = 1.0;
};

// The paper's disturbance on every channel (docs/model.md §5.2): the sinusoid with its
// registry defaults, d = 2 sin(t).
inline std::array<ComponentChoice, 6> paper_disturbances() {
  std::array<ComponentChoice, 6> d;
  for (ComponentChoice& c : d) c.kind = "sinusoid";
  return d;
}

struct Scenario {
  QuadrotorParams vehicle;
  Friction friction = Friction::kSquared;
  ActuatorParams actuator;
  SmcParams controller;
  // The reference trajectory (docs/model.md §5.1), from reference_registry(): the helix
  // with its defaults is the paper's.
  ComponentChoice reference{"helix", {}};
  // The disturbance of each acceleration channel, order phi, theta, psi, x, y, z
  // (docs/model.md §5.2), from disturbance_registry().
  std::array<ComponentChoice, 6> disturbance = paper_disturbances();
  PlantState initial_state{};  // all zero in the paper scenario

  // The metrics' window [t_a, t_b] (docs/model.md §10): empty, the second half of the run
  // ([10, 20] s for the paper's 20 s); else two times within [0, t_final].
  std::vector<double> metrics_window;

  double t_final = 20.0;    // s
  double output_dt = 0.01;  // s (2001 samples on [0, 20])
  // Cap on the estimated size of a run's datasets (bytes, estimated_output_bytes): a
  // run above it is refused before it starts.
  long max_output_bytes = 2147483648;  // 2 GiB

  SwitchingOptions switching;  // event mode (docs/event_mode.md §7)

  std::string integrator = "cvode_bdf";  // a name of integrator_registry()
  // max_steps = 0: the step budget follows from max_steps_per_second (step_budget).
  IntegratorOptions integrator_options{.max_steps = 0};
  double max_steps_per_second = 50000.0;  // accepted steps per simulated second (1/s)
  JacobianSource jacobian = JacobianSource::kDifferenceQuotient;  // integrator.jacobian

  ModelUncertainty uncertainty;
  EnvelopeLimits envelope;
};

// The vehicle the plant integrates: `vehicle` with the uncertainty scales applied.
QuadrotorParams true_vehicle(const Scenario& scenario);

// The reference and the six disturbances the scenario chose, built from their registries.
// Throws ConfigError for an unknown kind or parameters that do not go together.
std::shared_ptr<const Reference> make_reference(const Scenario& scenario);
std::array<std::shared_ptr<const Disturbance>, 6> make_disturbances(const Scenario& scenario);

// The metrics window in effect: scenario.metrics_window, or [t_final / 2, t_final].
std::array<double, 2> metrics_window(const Scenario& scenario);

// The paper scenario (the defaults above), for one reaching law.
Scenario paper_scenario(ReachingLaw law = ReachingLaw::kNominal);

// Bad configuration: the message names the key (section.key), the value and what was
// expected. The binaries turn it into exit code 2 and one line on stderr.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Throws ConfigError unless every key passes its check (engine/scenario_keys.hpp), the
// keys are consistent with each other (tolerances and steps that can work, an output
// within scenario.max_output_bytes) . simulate() calls it.
void validate(const Scenario& scenario);

// The accepted-step budget of the whole run (docs/model.md §8): integrator.max_steps
// when it is > 0, else ceil(max_steps_per_second * max(t_final, 1 s)).
long step_budget(const Scenario& scenario);

// Bytes of the datasets a run records, uncompressed (docs/results_format.md §2): the
// output grid's samples of t, state, aux_state, control, surface, gain and reference,
// and with record_steps the accepted-step recordings (rk4: its steps, exactly; the
// adaptive methods: at most the step budget). Events are not counted (the event-rate
// guard bounds them). A run holds about twice this in memory while it runs.
struct OutputEstimate {
  double samples = 0.0;     // output grid
  double step_rows = 0.0;   // recorded steps (0 without record_steps)
  double bytes = 0.0;
};
OutputEstimate estimated_output(const Scenario& scenario, bool record_steps);

// Throws ConfigError, giving the size, when estimated_output exceeds
// scenario.max_output_bytes. validate() checks the output grid; simulate() checks again
// with record_steps.
void check_output_size(const Scenario& scenario, bool record_steps);

}  // namespace quadsim
