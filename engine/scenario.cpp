#include "quadsim/engine/scenario.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/models/disturbance.hpp"
#include "quadsim/models/reference.hpp"

namespace quadsim {

Scenario paper_scenario(ReachingLaw law) {
  Scenario s;
  s.controller.reaching_law = law;
  return s;
}

QuadrotorParams true_vehicle(const Scenario& s) {
  QuadrotorParams p = s.vehicle;
  p.m *= s.uncertainty.mass_scale;
  p.Jx *= s.uncertainty.Jx_scale;
  p.Jy *= s.uncertainty.Jy_scale;
  p.Jz *= s.uncertainty.Jz_scale;
  return p;
}

namespace {

// The CVODE user guide: rtol "should not be so small that it is comparable to the unit
// roundoff of the machine arithmetic (generally around 1.0E-15)".
constexpr double kMinRtol = 1e-15;

// What a run records per output sample and per recorded step (docs/results_format.md §2).
constexpr double kBytesPerValue = 8.0;
constexpr double kStepColumns = 1 + 4 + 6 + 6;  // steps/t, steps/control, steps/surface, steps/surface_rate

double output_columns(const Scenario& s) {
  const double aux = make_state_layout(s).aux_count();
  return 1 + 12 + aux + 4 + 6 + 6 + 6;  // t, state, aux_state, control, surface, gain, reference
}

}  // namespace

long step_budget(const Scenario& s) {
  if (s.integrator_options.max_steps > 0) return s.integrator_options.max_steps;
  double budget = std::ceil(s.max_steps_per_second * std::max(s.t_final, 1.0));
  // The sampled controller restarts the integrator at every sample: one step more each.
  if (s.controller.sample_rate > 0.0) budget += std::floor(s.t_final * s.controller.sample_rate) + 1.0;
  return budget >= 9e18 ? std::numeric_limits<long>::max() : std::max(1L, static_cast<long>(budget));
}

OutputEstimate estimated_output(const Scenario& s, bool record_steps) {
  OutputEstimate e;
  e.samples = std::floor(s.t_final / s.output_dt + 1e-9) + 2.0;  // i * output_dt, and t_final
  if (record_steps) {
    const bool fixed_step = !integrator_info(s.integrator).adaptive;
    const double budget = static_cast<double>(step_budget(s));
    e.step_rows = 1.0 + (fixed_step ? std::min(budget, std::ceil(s.t_final / s.integrator_options.h)) : budget);
    // The sampled controller records each sample instant twice, and rk4 steps at least
    // once per sample period (docs/model.md §15.3).
    if (s.controller.sample_rate > 0.0) {
      const double samples = std::floor(s.t_final * s.controller.sample_rate) + 1.0;
      e.step_rows += samples + (fixed_step ? std::min(budget, samples) : 0.0);
    }
  }
  e.bytes = kBytesPerValue * (e.samples * output_columns(s) + e.step_rows * kStepColumns);
  return e;
}

void check_output_size(const Scenario& s, bool record_steps) {
  const OutputEstimate e = estimated_output(s, record_steps);
  if (e.bytes <= static_cast<double>(s.max_output_bytes)) return;
  const OutputEstimate grid_only = estimated_output(s, false);
  if (grid_only.bytes > static_cast<double>(s.max_output_bytes))
    throw ConfigError(fmt::format(
        "scenario.t_final = {} with scenario.output_dt = {}: {:.6g} output samples would need {:.3g} bytes, above "
        "scenario.max_output_bytes = {}; use a coarser output_dt or raise the cap",
        format_double(s.t_final), format_double(s.output_dt), e.samples, e.bytes, s.max_output_bytes));
  throw ConfigError(fmt::format(
      "--record-steps: up to {:.6g} recorded steps (the step budget, {}) and the output grid would need {:.3g} bytes, "
      "above scenario.max_output_bytes = {}; set integrator.max_steps to the steps the run needs or raise the cap",
      e.step_rows,
      s.integrator_options.max_steps > 0
          ? fmt::format("integrator.max_steps = {}", s.integrator_options.max_steps)
          : fmt::format("integrator.max_steps_per_second = {} x t_final", format_double(s.max_steps_per_second)),
      e.bytes, s.max_output_bytes));
}

std::shared_ptr<const Reference> make_reference(const Scenario& s) {
  const ReferenceInfo* info = reference_registry().find(s.reference.kind);
  if (info == nullptr)
    throw ConfigError(fmt::format("reference.kind = \"{}\": not a registered reference; valid values: {}",
                                  s.reference.kind, fmt::join(reference_registry().names(), ", ")));
  try {
    return info->make(s.reference.parameters(*info, "reference." + info->name + "."));
  } catch (const ConfigError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw ConfigError(e.what());
  }
}

std::array<std::shared_ptr<const Disturbance>, 6> make_disturbances(const Scenario& s) {
  std::array<std::shared_ptr<const Disturbance>, 6> out;
  for (std::size_t c = 0; c < out.size(); ++c) {
    const std::string channel(kDisturbanceChannels[c]);
    const ComponentChoice& choice = s.disturbance[c];
    const DisturbanceInfo* info = disturbance_registry().find(choice.kind);
    if (info == nullptr)
      throw ConfigError(fmt::format("disturbance.{}.kind = \"{}\": not a registered disturbance; valid values: {}",
                                    channel, choice.kind, fmt::join(disturbance_registry().names(), ", ")));
    try {
      out[c] = info->make(choice.parameters(*info, "disturbance." + channel + "." + info->name + "."));
    } catch (const ConfigError&) {
      throw;
    } catch (const std::invalid_argument& e) {
      throw ConfigError(e.what());
    }
  }
  return out;
}

std::array<double, 2> metrics_window(const Scenario& s) {
  if (s.metrics_window.size() == 2) return {s.metrics_window[0], s.metrics_window[1]};
  return {0.5 * s.t_final, s.t_final};
}

void validate(const Scenario& s) {
  // Per-key checks, for scenarios built in code: every key the scenario's configuration has.
  for (const ScenarioKey& key : scenario_keys())
    if (key.written(s)) check_key_value(key, key.get(s));
  // The components: known kinds, parameters that go together.
  make_reference(s);
  make_disturbances(s);
  if (!s.metrics_window.empty()) {
    const std::vector<double>& w = s.metrics_window;
    if (w.size() != 2)
      throw ConfigError(fmt::format("metrics.window: {} values; expected [t_a, t_b], or [] for the second half of "
                                    "the run",
                                    w.size()));
    if (!(w[0] >= 0.0 && w[0] < w[1] && w[1] <= s.t_final))
      throw ConfigError(fmt::format("metrics.window = [{}, {}]: expected 0 <= t_a < t_b <= scenario.t_final = {}",
                                    format_double(w[0]), format_double(w[1]), format_double(s.t_final)));
  }
  // Relations between keys.
  if (s.output_dt > s.t_final)
    throw ConfigError(fmt::format("scenario.output_dt = {}: expected <= scenario.t_final = {}", format_double(s.output_dt),
                                  format_double(s.t_final)));
  if (s.controller.tilt_max_deg >= 90.0)
    throw ConfigError(fmt::format("controller.tilt_max_deg = {}: expected < 90", format_double(s.controller.tilt_max_deg)));
  if (s.controller.cos_tilt_floor > 1.0)
    throw ConfigError(
        fmt::format("controller.cos_tilt_floor = {}: expected <= 1", format_double(s.controller.cos_tilt_floor)));
  if (s.actuator.omega_min > s.actuator.omega_max)
    throw ConfigError(fmt::format("vehicle.omega_min = {}: expected <= vehicle.omega_max = {}",
                                  format_double(s.actuator.omega_min), format_double(s.actuator.omega_max)));
  if (s.actuator.motor.v_min >= s.actuator.motor.v_max)
    throw ConfigError(fmt::format("vehicle.motor_v_min = {}: expected < vehicle.motor_v_max = {}",
                                  format_double(s.actuator.motor.v_min), format_double(s.actuator.motor.v_max)));
  if (s.controller.switching_mode == SwitchingMode::kEvent && s.controller.switching != Switching::kSign)
    throw ConfigError(fmt::format(
        "controller.switching_mode = \"event\" simulates the ideal sign(S) exactly, but controller.switching = \"{}\"; "
        "set controller.switching = \"sign\" (or use switching_mode = \"smooth\")",
        kSwitchingNames[static_cast<int>(s.controller.switching)]));
  const IntegratorOptions& o = s.integrator_options;
  const bool adaptive = integrator_info(s.integrator).adaptive;
  if (!adaptive && o.h > s.t_final)
    throw ConfigError(fmt::format("integrator.h = {}: expected <= scenario.t_final = {}", format_double(o.h),
                                  format_double(s.t_final)));
  // Tolerances and steps that can work (docs/model.md §8).
  if (o.rtol >= 1.0)
    throw ConfigError(fmt::format("integrator.rtol = {}: expected < 1 (a relative error; 1e-3 .. 1e-12 are usual)",
                                  format_double(o.rtol)));
  if (o.rtol < kMinRtol)
    throw ConfigError(fmt::format("integrator.rtol = {}: expected >= {:g} (smaller tolerances are below the round-off "
                                  "of double precision)",
                                  format_double(o.rtol), kMinRtol));
  if (o.h_initial > 0.0 && o.h_max > 0.0 && o.h_initial > o.h_max)
    throw ConfigError(fmt::format("integrator.h_initial = {}: expected <= integrator.h_max = {}",
                                  format_double(o.h_initial), format_double(o.h_max)));
  if (o.h_initial > s.t_final)
    throw ConfigError(fmt::format("integrator.h_initial = {}: expected <= scenario.t_final = {}",
                                  format_double(o.h_initial), format_double(s.t_final)));
  if (!adaptive && o.h_max > 0.0 && o.h > o.h_max)
    throw ConfigError(fmt::format("integrator.h = {}: expected <= integrator.h_max = {} ({} takes fixed steps of h)",
                                  format_double(o.h), format_double(o.h_max), s.integrator));
  // A step budget the run cannot finish within, whatever happens.
  const long budget = step_budget(s);
  const double shortest = adaptive ? o.h_max : o.h;
  if (shortest > 0.0 && std::ceil(s.t_final / shortest * (1.0 - 1e-12)) > static_cast<double>(budget))
    throw ConfigError(fmt::format(
        "integrator.{} = {}: {} needs at least {:.6g} steps for scenario.t_final = {}, above the step budget of {} "
        "({}); raise the budget or the step",
        adaptive ? "h_max" : "h", format_double(shortest), s.integrator, std::ceil(s.t_final / shortest * (1.0 - 1e-12)),
        format_double(s.t_final), budget,
        o.max_steps > 0 ? "integrator.max_steps"
                        : fmt::format("integrator.max_steps_per_second = {} x t_final", format_double(s.max_steps_per_second))));
  check_output_size(s, false);
  if (s.envelope.tilt_max_deg >= 180.0)
    throw ConfigError(fmt::format("envelope.tilt_max_deg = {}: expected < 180 (0: no tilt limit)",
                                  format_double(s.envelope.tilt_max_deg)));
  const SmcParams& c = s.controller;
  if (c.delay_samples != 0 && c.delay_samples != 1)
    throw ConfigError(fmt::format("controller.delay_samples = {}: expected 0 or 1", c.delay_samples));
  if (c.delay_samples == 1 && c.sample_rate == 0.0)
    throw ConfigError(
        "controller.delay_samples = 1: expected controller.sample_rate > 0 (a delay of one sample needs a sampled "
        "controller)");
  // Each sample restarts the integration (one step at least). The automatic step budget
  // grows by one step per sample (step_budget), up to kSampledBudgetGrowth times its own
  // size: beyond that a rate is a typo or a run of hours (controller.sample_rate = 1e9
  // would budget 1e10 steps), refused with the numbers. A budget given as
  // integrator.max_steps must hold one step per sample.
  if (c.sample_rate > 0.0) {
    constexpr double kSampledBudgetGrowth = 10.0;
    const double samples = std::floor(s.t_final * c.sample_rate) + 1.0;
    const double own = std::ceil(s.max_steps_per_second * std::max(s.t_final, 1.0));
    if (o.max_steps > 0 && samples > static_cast<double>(o.max_steps))
      throw ConfigError(fmt::format(
          "controller.sample_rate = {}: {:.6g} samples over scenario.t_final = {} s, each at least one integrator "
          "step, above the step budget integrator.max_steps = {}; lower the rate or raise the budget",
          format_double(c.sample_rate), samples, format_double(s.t_final), o.max_steps));
    if (o.max_steps == 0 && samples > kSampledBudgetGrowth * own)
      throw ConfigError(fmt::format(
          "controller.sample_rate = {}: {:.6g} samples over scenario.t_final = {} s, each at least one integrator "
          "step; the step budget grows by one step per sample up to {:g} x its own {:.6g} "
          "(integrator.max_steps_per_second = {} x t_final); lower the rate, or set integrator.max_steps to the steps "
          "the run may take",
          format_double(c.sample_rate), samples, format_double(s.t_final), kSampledBudgetGrowth, own,
          format_double(s.max_steps_per_second)));
  }
  if (c.discretization == Discretization::kImplicit) {
    // The implicit scheme chooses a value of the set-valued sign one sample ahead
    // (docs/model.md §15.5): it needs samples, the sign, and the value held over the
    // sample it was predicted for.
    if (c.sample_rate == 0.0)
      throw ConfigError(
          "controller.discretization = \"implicit\": expected controller.sample_rate > 0 (the discretisation of a "
          "sampled controller; the continuous controller has none)");
    if (c.switching != Switching::kSign)
      throw ConfigError(fmt::format(
          "controller.discretization = \"implicit\" chooses sw in Sgn(S), the set-valued sign, but "
          "controller.switching = \"{}\" is single-valued; set controller.switching = \"sign\" (or "
          "discretization = \"explicit\")",
          kSwitchingNames[static_cast<int>(c.switching)]));
    if (c.delay_samples != 0)
      throw ConfigError(
          "controller.discretization = \"implicit\" predicts S over the sample its value is held, but "
          "controller.delay_samples = 1 holds it one sample later; set delay_samples = 0 (or discretization = "
          "\"explicit\")");
    const ReachingLawInfo& law = reaching_law_info(c.reaching_law);
    if (law.state == LawState::kIntegral && c.reaching_law != ReachingLaw::kSuperTwisting)
      throw ConfigError(fmt::format(
          "controller.discretization = \"implicit\": the reaching law \"{}\" has integral states; the implicit "
          "scheme knows the first-order laws and super_twisting (docs/model.md §15.5)",
          law.name));
  }
  if (c.sample_rate > 0.0 && c.switching_mode == SwitchingMode::kEvent)
    throw ConfigError(fmt::format(
        "controller.sample_rate = {}: the sampled controller evaluates sw(S) at the samples and needs no event mode; "
        "set controller.switching_mode = \"smooth\" (or controller.sample_rate = 0)",
        format_double(c.sample_rate)));
}

}  // namespace quadsim
