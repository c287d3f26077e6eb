#include "quadsim/engine/scenario_keys.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <mutex>
#include <set>

#include "quadsim/controllers/reaching_law.hpp"
#include "quadsim/integrators/registry.hpp"
#include "quadsim/models/disturbance.hpp"
#include "quadsim/models/reference.hpp"

namespace quadsim {

namespace {

using S = Scenario&;

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// The table: every key once; never shrinks, so that pointers to its entries stay valid.
struct KeyTable {
  std::mutex mutex;
  std::deque<ScenarioKey> keys;
  std::set<std::string> reference_kinds, disturbance_kinds;  // whose keys are in `keys`
  std::size_t reference_version = static_cast<std::size_t>(-1), disturbance_version = static_cast<std::size_t>(-1);
  // Every key (aliases too) by its full name, for find_scenario_key; remade when the
  // table grows (deque elements do not move).
  std::map<std::string, const ScenarioKey*, std::less<>> by_name;
  std::size_t indexed = 0;
};
KeyTable& key_table() {
  static KeyTable* table = new KeyTable;  // never destroyed: keys may be read during static destruction
  return *table;
}

// The adders of the fixed keys, each from an accessor of the field it addresses.
class KeyBuilder {
 public:
  explicit KeyBuilder(std::deque<ScenarioKey>& keys) : keys_(keys) {}

  template <class Accessor>
  void field(std::string section, std::string name, ValueCheck check, std::string doc, Accessor at) {
    using T = std::remove_pointer_t<decltype(at(std::declval<S>()))>;
    ScenarioKey k = base(std::move(section), std::move(name), check, std::move(doc));
    k.type = std::is_same_v<T, long> ? KeyType::kInteger : KeyType::kFloat;
    k.get = [at](const Scenario& s) -> KeyValue { return *at(const_cast<S>(s)); };
    k.set = [at](S s, const KeyValue& v) { *at(s) = std::get<T>(v); };
    keys_.push_back(std::move(k));
  }
  template <class Accessor>
  void array(std::string section, std::string name, ValueCheck check, std::string doc, Accessor at) {
    ScenarioKey k = base(std::move(section), std::move(name), check, std::move(doc));
    k.type = KeyType::kFloats;
    Scenario probe;
    k.size = at(probe).size();
    k.get = [at](const Scenario& s) -> KeyValue {
      const std::span<double> a = at(const_cast<S>(s));
      return std::vector<double>(a.begin(), a.end());
    };
    k.set = [at](S s, const KeyValue& v) {
      const auto& values = std::get<std::vector<double>>(v);
      std::copy(values.begin(), values.end(), at(s).begin());
    };
    keys_.push_back(std::move(k));
  }
  template <std::size_t N, class Accessor>
  void choice(std::string section, std::string name, ValueCheck check, std::string doc,
              const std::array<std::string_view, N>& names, Accessor at) {
    using E = std::remove_pointer_t<decltype(at(std::declval<S>()))>;
    ScenarioKey k = base(std::move(section), std::move(name), check, std::move(doc));
    k.type = KeyType::kChoice;
    std::vector<std::string> list(names.begin(), names.end());
    k.choices = [list] { return list; };
    k.get = [at, list](const Scenario& s) -> KeyValue { return list.at(static_cast<std::size_t>(*at(const_cast<S>(s)))); };
    k.set = [at, list](S s, const KeyValue& v) {
      const auto it = std::find(list.begin(), list.end(), std::get<std::string>(v));
      *at(s) = static_cast<E>(it - list.begin());
    };
    keys_.push_back(std::move(k));
  }
  void integrator_choice(std::string section, std::string name, ValueCheck check, std::string doc) {
    ScenarioKey k = base(std::move(section), std::move(name), check, std::move(doc));
    k.type = KeyType::kChoice;
    k.choices = [] {
      std::vector<std::string> names;
      for (const IntegratorInfo& info : integrator_registry()) names.emplace_back(info.name);
      return names;
    };
    k.get = [](const Scenario& s) -> KeyValue { return s.integrator; };
    k.set = [](S s, const KeyValue& v) { s.integrator = std::get<std::string>(v); };
    keys_.push_back(std::move(k));
  }
  void push(ScenarioKey k) { keys_.push_back(std::move(k)); }

  static ScenarioKey base(std::string section, std::string name, ValueCheck check, std::string doc) {
    ScenarioKey k;
    k.section = std::move(section);
    k.name = std::move(name);
    k.check = check;
    k.doc = std::move(doc);
    return k;
  }

 private:
  std::deque<ScenarioKey>& keys_;
};

KeyType type_of(const ParameterValue& v) {
  switch (v.index()) {
    case 0: return KeyType::kFloat;
    case 1: return KeyType::kInteger;
    case 2: return KeyType::kFloats;
    default: return KeyType::kText;
  }
}

KeyValue to_key_value(const ParameterValue& v) {
  return std::visit([](const auto& x) -> KeyValue { return x; }, v);
}
ParameterValue to_parameter_value(const KeyValue& v) {
  return std::visit([](const auto& x) -> ParameterValue { return x; }, v);
}

// The kind key of one component slot, <section>.<slot>.kind (<section>.kind without a
// slot): one of the registry's names. `choice` finds the slot in a scenario.
template <class C, class Slot>
void add_kind_key(std::deque<ScenarioKey>& keys, const std::string& section, const std::string& slot,
                  const std::string& what, ComponentRegistry<C>& registry, Slot choice) {
  ScenarioKey k = KeyBuilder::base(section, slot.empty() ? "kind" : slot + ".kind", ValueCheck::kFinite,
                                   "the " + what + " (docs/configuration.md)");
  k.type = KeyType::kChoice;
  k.choices = [&registry] { return registry.names(); };
  k.get = [choice](const Scenario& s) -> KeyValue { return choice(const_cast<S>(s)).kind; };
  k.set = [choice](S s, const KeyValue& v) { choice(s).kind = std::get<std::string>(v); };
  keys.push_back(std::move(k));
}

// The parameter keys <section>.<slot>.<kind>.<parameter> of the given kinds.
template <class C, class Slot>
void add_parameter_keys(std::deque<ScenarioKey>& keys, const std::string& section, const std::string& slot,
                        const std::vector<const ComponentInfo<C>*>& kinds, ComponentRegistry<C>& registry,
                        Slot choice) {
  for (const ComponentInfo<C>* info : kinds) {
    for (const ParameterSpec& p : info->parameters) {
      const std::string kind = info->name;
      const std::string param = p.name;
      ScenarioKey k = KeyBuilder::base(section, (slot.empty() ? "" : slot + ".") + kind + "." + param, p.check,
                                       kind + ": " + p.doc);
      k.type = type_of(p.default_value);
      k.size = p.size;
      k.min_size = p.min_size;
      k.get = [choice, &registry, kind, param](const Scenario& s) -> KeyValue {
        const ComponentInfo<C>* i = registry.find(kind);
        return to_key_value(choice(const_cast<S>(s)).value(*i, *i->parameter(param)));
      };
      k.set = [choice, kind, param](S s, const KeyValue& v) {
        choice(s).values[kind + "." + param] = to_parameter_value(v);
      };
      k.in_effect = [choice, kind](const Scenario& s) { return choice(const_cast<S>(s)).kind == kind; };
      keys.push_back(std::move(k));
    }
  }
}

// The registry's kinds whose keys are not in the table yet; marks them as listed.
template <class C>
std::vector<const ComponentInfo<C>*> new_kinds(ComponentRegistry<C>& registry, std::set<std::string>& listed) {
  std::vector<const ComponentInfo<C>*> out;
  for (const ComponentInfo<C>* info : registry.entries())
    if (listed.insert(info->name).second) out.push_back(info);
  return out;
}

// The keys of the kinds the registries gained: the reference's, then every channel's.
void add_component_keys(std::deque<ScenarioKey>& keys, KeyTable& table, bool with_kind_keys) {
  if (with_kind_keys)
    add_kind_key(keys, "reference", "", "reference trajectory", reference_registry(),
                 [](S s) -> ComponentChoice& { return s.reference; });
  add_parameter_keys(keys, "reference", "", new_kinds(reference_registry(), table.reference_kinds),
                     reference_registry(), [](S s) -> ComponentChoice& { return s.reference; });
  const auto disturbances = new_kinds(disturbance_registry(), table.disturbance_kinds);
  for (std::size_t c = 0; c < kDisturbanceChannels.size(); ++c) {
    const std::string channel(kDisturbanceChannels[c]);
    const auto slot = [c](S s) -> ComponentChoice& { return s.disturbance[c]; };
    if (with_kind_keys)
      add_kind_key(keys, "disturbance", channel, "disturbance of the " + channel + " channel", disturbance_registry(),
                   slot);
    add_parameter_keys(keys, "disturbance", channel, disturbances, disturbance_registry(), slot);
  }
}

// The fixed keys, then the components' (in section order).
void add_fixed_and_first_component_keys(std::deque<ScenarioKey>& keys, KeyTable& table) {
  KeyBuilder b(keys);
  const ValueCheck P = ValueCheck::kPositive, N = ValueCheck::kNonNegative, F = ValueCheck::kFinite;
  const auto field = [&b](auto&&... a) { b.field(std::forward<decltype(a)>(a)...); };
  const auto array = [&b](auto&&... a) { b.array(std::forward<decltype(a)>(a)...); };
  const auto choice = [&b](auto&&... a) { b.choice(std::forward<decltype(a)>(a)...); };
  const auto integrator_choice = [&b](auto&&... a) { b.integrator_choice(std::forward<decltype(a)>(a)...); };
  (void)N;
    // [scenario]
    field("scenario", "t_final", P, "end of the simulated interval (s)",
          [](S s) { return &s.t_final; });
    field("scenario", "output_dt", P, "spacing of the output grid (s); samples at i*output_dt and t_final",
          [](S s) { return &s.output_dt; });
    array("scenario", "initial_state", F,
        "plant state at t = 0: phi, phi_dot, theta, theta_dot, psi, psi_dot, x, x_dot, y, y_dot, z, z_dot (SI)",
          [](S s) { return std::span<double>(s.initial_state); });
    field("scenario", "max_output_bytes", P,
        "cap on the estimated size of a run's datasets (bytes, uncompressed); a larger run is refused before it starts",
          [](S s) { return &s.max_output_bytes; });
  // [reference], [disturbance]
  add_component_keys(keys, table, /*with_kind_keys=*/true);
    // [controller]
    {
      ScenarioKey k = KeyBuilder::base("controller", "reaching_law", F,
                                       "reaching-law gain q_j (docs/model.md §4.3, §4.6; a registry: docs/extending.md §4)");
      k.type = KeyType::kChoice;
      k.choices = [] { return reaching_law_registry().names(); };
      k.get = [](const Scenario& s) -> KeyValue {
        const ReachingLawInfo* law = reaching_law_registry().find(s.controller.reaching_law);
        return law != nullptr ? law->name : std::to_string(static_cast<int>(s.controller.reaching_law));
      };
      k.set = [](S s, const KeyValue& v) {
        s.controller.reaching_law = *reaching_law_registry().find(std::get<std::string>(v));
      };
      b.push(std::move(k));
    }
    choice("controller", "switching", F, "switching function sw(S) (docs/model.md §4.2)", kSwitchingNames,
           [](S s) { return &s.controller.switching; });
    field("controller", "epsilon", P, "boundary-layer width of sat and tanh (units of S)",
          [](S s) { return &s.controller.epsilon; });
    choice("controller", "switching_mode", F,
        "smooth: sw inside the RHS; event: sign(S) by root finding with Filippov sliding (docs/event_mode.md)", kSwitchingModeNames,
           [](S s) { return &s.controller.switching_mode; });
    array("controller", "c", P, "surface slopes c_j, order phi, theta, psi, x, y, z (1/s)",
          [](S s) { return std::span<double>(s.controller.c); });
    array("controller", "k", N, "linear reaching gains k_j, order phi, theta, psi, x, y, z (1/s)",
          [](S s) { return std::span<double>(s.controller.k); });
    array("controller", "kbar", N, "adaptive gains kbar_j, order phi, theta, psi, x, y, z",
          [](S s) { return std::span<double>(s.controller.kbar); });
    field("controller", "q0", N, "switching gain q0 of nominal / adaptive_offset / adaptive_integral(0)",
          [](S s) { return &s.controller.q0; });
    field("controller", "st_lipschitz", P,
        "super_twisting: bound L of the disturbance's time derivative; gains of 0 below take Levant's rule "
        "k1 = 1.5 sqrt(L), k2 = 1.1 L (docs/model.md §4.6)",
          [](S s) { return &s.controller.st_lipschitz; });
    array("controller", "st_k1", N,
        "super_twisting: gains k1_j of |S|^(1/2) sw(S), order phi, theta, psi, x, y, z; 0 = Levant's rule",
          [](S s) { return std::span<double>(s.controller.st_k1); });
    array("controller", "st_k2", N,
        "super_twisting: gains k2_j of the integral v_dot = -k2 sw(S), order phi, theta, psi, x, y, z; 0 = Levant's rule",
          [](S s) { return std::span<double>(s.controller.st_k2); });
    field("controller", "tilt_max_deg", P, "clamp of the attitude inversion, 0 < tilt_max_deg < 90 (deg)",
          [](S s) { return &s.controller.tilt_max_deg; });
    field("controller", "filter_wn", P, "command filter natural frequency (rad/s)",
          [](S s) { return &s.controller.filter_wn; });
    field("controller", "filter_zeta", P, "command filter damping ratio",
          [](S s) { return &s.controller.filter_zeta; });
    field("controller", "cos_tilt_floor", P, "cc = max(cos(phi) cos(theta), cos_tilt_floor) in U1, in (0, 1]",
          [](S s) { return &s.controller.cos_tilt_floor; });
    field("controller", "thrust_floor_factor", P, "U1' = max(U1, thrust_floor_factor m g) in Ux, Uy",
          [](S s) { return &s.controller.thrust_floor_factor; });
    field("controller", "sliding_exit_tol", P,
        "event mode: a sliding channel leaves when |equivalent sigma| > 1 + this (above its numerical noise)",
          [](S s) { return &s.switching.exit_tolerance; });
    field("controller", "max_event_rate", P,
        "event mode: the run stops with a status when more events than this occur within 1 s of simulated time",
          [](S s) { return &s.switching.max_events_per_second; });
    field("controller", "sample_rate", N,
        "sampled-data controller: samples per second (Hz), zero-order hold between samples; 0 = continuous "
        "(docs/model.md §15)",
          [](S s) { return &s.controller.sample_rate; });
    field("controller", "delay_samples", N,
        "sampled-data controller: 0, or 1 to apply each computed control one sample late",
          [](S s) { return &s.controller.delay_samples; });
    choice("controller", "discretization", F,
        "sampled-data controller with sign: explicit, sw = sign(S) at the sample; implicit, sw in Sgn(S) one sample "
        "ahead, chattering-free (docs/model.md §15.5)", kDiscretizationNames,
           [](S s) { return &s.controller.discretization; });
    // [integrator]
    integrator_choice("integrator", "name", F, "time integrator (docs/model.md §8)");
    choice("integrator", "jacobian", F,
        "cvode_bdf's Newton Jacobian: difference_quotient (CVODE's) or analytic (the closed loop's df/dx, "
        "docs/model.md §8.1; smooth mode only, event mode keeps difference quotients); no effect on the other "
        "integrators", kJacobianSourceNames,
           [](S s) { return &s.jacobian; });
    field("integrator", "rtol", P, "relative tolerance of the adaptive integrators",
          [](S s) { return &s.integrator_options.rtol; });
    field("integrator", "atol", P, "absolute tolerance, every state component",
          [](S s) { return &s.integrator_options.atol; });
    field("integrator", "h", P, "fixed step of rk4 (s)",
          [](S s) { return &s.integrator_options.h; });
    field("integrator", "max_steps", N,
        "budget of accepted steps of the whole run, the run stops with a status beyond it; 0: max_steps_per_second "
        "x t_final (t_final at least 1 s)",
          [](S s) { return &s.integrator_options.max_steps; });
    field("integrator", "max_steps_per_second", P, "step budget per second of simulated time when max_steps = 0 (1/s)",
          [](S s) { return &s.max_steps_per_second; });
    field("integrator", "h_initial", N, "first trial step (s); 0 lets the method choose",
          [](S s) { return &s.integrator_options.h_initial; });
    field("integrator", "h_max", N, "largest step (s); 0 means unlimited",
          [](S s) { return &s.integrator_options.h_max; });
    field("integrator", "root_time_tol", P, "rk45 / rk4: time tolerance of event location (s)",
          [](S s) { return &s.integrator_options.root_time_tol; });
    // [vehicle]
    choice("vehicle", "actuator", F, "actuator model (docs/model.md §3.4)", kActuatorNames,
           [](S s) { return &s.actuator.kind; });
    choice("vehicle", "friction", F, "squared: a v^2 as in the paper; odd: a v|v| (always opposes motion)", kFrictionNames,
           [](S s) { return &s.friction; });
    field("vehicle", "m", P, "mass (kg)",
          [](S s) { return &s.vehicle.m; });
    field("vehicle", "g", P, "gravity (m/s^2)",
          [](S s) { return &s.vehicle.g; });
    field("vehicle", "l", P, "arm length (m)",
          [](S s) { return &s.vehicle.l; });
    field("vehicle", "Jx", P, "inertia about x (kg m^2)",
          [](S s) { return &s.vehicle.Jx; });
    field("vehicle", "Jy", P, "inertia about y (kg m^2)",
          [](S s) { return &s.vehicle.Jy; });
    field("vehicle", "Jz", P, "inertia about z (kg m^2)",
          [](S s) { return &s.vehicle.Jz; });
    field("vehicle", "Jr", N, "rotor inertia (kg m^2)",
          [](S s) { return &s.vehicle.Jr; });
    field("vehicle", "Kp", P, "thrust factor (N s^2)",
          [](S s) { return &s.vehicle.Kp; });
    field("vehicle", "Kd", P, "rotor drag factor (N m s^2)",
          [](S s) { return &s.vehicle.Kd; });
    field("vehicle", "Kax", N, "aerodynamic friction, roll (N m s^2)",
          [](S s) { return &s.vehicle.Kax; });
    field("vehicle", "Kay", N, "aerodynamic friction, pitch (N m s^2)",
          [](S s) { return &s.vehicle.Kay; });
    field("vehicle", "Kaz", N, "aerodynamic friction, yaw (N m s^2)",
          [](S s) { return &s.vehicle.Kaz; });
    field("vehicle", "Kdx", N, "translational drag, x (N s/m)",
          [](S s) { return &s.vehicle.Kdx; });
    field("vehicle", "Kdy", N, "translational drag, y (N s/m)",
          [](S s) { return &s.vehicle.Kdy; });
    field("vehicle", "Kdz", N, "translational drag, z (N s/m)",
          [](S s) { return &s.vehicle.Kdz; });
    field("vehicle", "omega_min", N, "saturated: lowest rotor speed (rad/s)",
          [](S s) { return &s.actuator.omega_min; });
    field("vehicle", "omega_max", P, "saturated: highest rotor speed (rad/s)",
          [](S s) { return &s.actuator.omega_max; });
    field("vehicle", "motor_b", P, "dc_motor: b of eq. (15) (rad/s^2 per V)",
          [](S s) { return &s.actuator.motor.b; });
    field("vehicle", "motor_beta0", N, "dc_motor: beta0 of eq. (15) (rad/s^2)",
          [](S s) { return &s.actuator.motor.beta0; });
    field("vehicle", "motor_beta1", N, "dc_motor: beta1 of eq. (15) (1/s)",
          [](S s) { return &s.actuator.motor.beta1; });
    field("vehicle", "motor_beta2", P, "dc_motor: beta2 of eq. (15) (1/rad)",
          [](S s) { return &s.actuator.motor.beta2; });
    field("vehicle", "motor_k_m", N, "dc_motor: speed-loop gain k_m (1/s); large values make the loop stiff",
          [](S s) { return &s.actuator.motor.k_m; });
    field("vehicle", "motor_v_min", N, "dc_motor: lowest voltage (V)",
          [](S s) { return &s.actuator.motor.v_min; });
    field("vehicle", "motor_v_max", P, "dc_motor: highest voltage (V)",
          [](S s) { return &s.actuator.motor.v_max; });
    // [uncertainty]
    field("uncertainty", "mass_scale", P, "the plant's mass is this times vehicle.m; the controller uses vehicle.m",
          [](S s) { return &s.uncertainty.mass_scale; });
    field("uncertainty", "Jx_scale", P, "the plant's Jx is this times vehicle.Jx; the controller uses vehicle.Jx",
          [](S s) { return &s.uncertainty.Jx_scale; });
    field("uncertainty", "Jy_scale", P, "the plant's Jy is this times vehicle.Jy; the controller uses vehicle.Jy",
          [](S s) { return &s.uncertainty.Jy_scale; });
    field("uncertainty", "Jz_scale", P, "the plant's Jz is this times vehicle.Jz; the controller uses vehicle.Jz",
          [](S s) { return &s.uncertainty.Jz_scale; });
    // [envelope]
    field("envelope", "tilt_max_deg", N,
        "the run stops (status ENVELOPE) when the tilt from the vertical reaches this (deg, < 180); 0: no limit",
          [](S s) { return &s.envelope.tilt_max_deg; });
    field("envelope", "position_error_max", N,
        "the run stops (status ENVELOPE) when |p_d - p| reaches this (m); 0: no limit",
          [](S s) { return &s.envelope.position_error_max; });
  // [metrics]
  {
    ScenarioKey k = KeyBuilder::base("metrics", "window", F,
                                     "the metrics' window [t_a, t_b] (s, docs/model.md §10); empty: the second half of "
                                     "the run, [t_final / 2, t_final]");
    k.type = KeyType::kFloats;
    k.get = [](const Scenario& s) -> KeyValue { return s.metrics_window; };
    k.set = [](S s, const KeyValue& v) { s.metrics_window = std::get<std::vector<double>>(v); };
    keys.push_back(std::move(k));
  }
}

// Documented aliases: the keys of configurations written before the components existed.
void add_aliases(std::deque<ScenarioKey>& keys) {
  const auto alias = [&keys](const std::string& section, const std::string& name, const std::string& target,
                             const std::string& doc) {
    const ScenarioKey* t = nullptr;
    for (const ScenarioKey& k : keys)
      if (k.full_name() == target) t = &k;
    ScenarioKey a = *t;
    a.section = section;
    a.name = name;
    a.doc = doc;
    a.alias_of = target;
    a.in_effect = {};
    keys.push_back(std::move(a));
  };
  for (const char* p : {"radius", "angular_rate", "climb_rate", "yaw"})
    alias("reference", p, std::string("reference.helix.") + p, std::string("alias of reference.helix.") + p);
  // One value for all six channels.
  const auto all_channels = [&keys](const std::string& section, const std::string& name, const std::string& rest,
                                    const std::string& doc) {
    std::vector<const ScenarioKey*> targets;
    for (const ScenarioKey& k : keys)
      for (const std::string_view ch : kDisturbanceChannels)
        if (k.full_name() == "disturbance." + std::string(ch) + "." + rest) targets.push_back(&k);
    if (targets.size() != kDisturbanceChannels.size()) return;
    ScenarioKey a = *targets.front();
    a.section = section;
    a.name = name;
    a.doc = doc;
    a.alias_of = "disturbance.<each channel>." + rest;
    a.in_effect = {};
    a.set = [targets](S s, const KeyValue& v) {
      for (const ScenarioKey* t : targets) t->set(s, v);
    };
    keys.push_back(std::move(a));
  };
  all_channels("scenario", "disturbance_amplitude", "sinusoid.amplitude",
               "alias of disturbance.all.sinusoid.amplitude: d = A sin(w t) on each of the six channels");
  all_channels("scenario", "disturbance_frequency", "sinusoid.frequency",
               "alias of disturbance.all.sinusoid.frequency: w of the disturbance on each channel (rad/s)");
}

// disturbance.all.<...>: the same key of every channel at once (set only).
void add_all_channel_aliases(std::deque<ScenarioKey>& keys, std::size_t from) {
  std::vector<ScenarioKey> added;
  const std::string first = "disturbance." + std::string(kDisturbanceChannels[0]) + ".";
  // The keys by name, once: a scan of the table per key was a sixth of a short run's
  // whole process.
  std::map<std::string, const ScenarioKey*, std::less<>> by_name;
  for (const ScenarioKey& t : keys)
    if (!t.is_alias()) by_name.emplace(t.full_name(), &t);
  for (std::size_t i = from; i < keys.size(); ++i) {
    const ScenarioKey& k = keys[i];
    if (k.is_alias() || k.full_name().rfind(first, 0) != 0) continue;
    const std::string rest = k.full_name().substr(first.size());
    std::vector<const ScenarioKey*> targets;
    for (const std::string_view ch : kDisturbanceChannels)
      if (const auto it = by_name.find("disturbance." + std::string(ch) + "." + rest); it != by_name.end())
        targets.push_back(it->second);
    ScenarioKey a = k;
    a.name = "all." + rest;
    a.doc = "alias: disturbance.<channel>." + rest + " of all six channels";
    a.alias_of = "disturbance.<each channel>." + rest;
    a.in_effect = {};
    a.set = [targets](S s, const KeyValue& v) {
      for (const ScenarioKey* t : targets) t->set(s, v);
    };
    added.push_back(std::move(a));
  }
  for (ScenarioKey& a : added) keys.push_back(std::move(a));
}

}  // namespace

const std::vector<std::string>& scenario_sections() {
  static const std::vector<std::string> order = {"scenario", "reference", "disturbance", "controller", "integrator",
                                                 "vehicle",  "uncertainty", "envelope", "metrics"};
  return order;
}

const std::deque<ScenarioKey>& scenario_keys() {
  KeyTable& t = key_table();
  const std::lock_guard<std::mutex> lock(t.mutex);
  const std::size_t rv = reference_registry().version(), dv = disturbance_registry().version();
  if (t.keys.empty()) {
    add_fixed_and_first_component_keys(t.keys, t);
    const std::size_t aliases_from = 0;
    add_aliases(t.keys);
    add_all_channel_aliases(t.keys, aliases_from);
  } else if (rv != t.reference_version || dv != t.disturbance_version) {
    // A registry grew: the new kinds' keys (and their all-channel aliases) are added.
    const std::size_t from = t.keys.size();
    add_component_keys(t.keys, t, /*with_kind_keys=*/false);
    add_all_channel_aliases(t.keys, from);
  }
  t.reference_version = rv;
  t.disturbance_version = dv;
  for (; t.indexed < t.keys.size(); ++t.indexed) t.by_name.emplace(t.keys[t.indexed].full_name(), &t.keys[t.indexed]);
  return t.keys;
}

const ScenarioKey* find_scenario_key(const std::string& section, const std::string& name) {
  return find_scenario_key(section + "." + name);
}

const ScenarioKey* find_scenario_key(const std::string& full_name) {
  scenario_keys();  // the table as the registries are now, indexed
  KeyTable& t = key_table();
  const std::lock_guard<std::mutex> lock(t.mutex);
  const auto it = t.by_name.find(full_name);
  return it == t.by_name.end() ? nullptr : it->second;
}

std::string KeyPath::name() const {
  return element < 0 ? key->full_name() : fmt::format("{}[{}]", key->full_name(), element);
}

std::optional<KeyPath> parse_key_path(const std::string& text, const std::string& where) {
  KeyPath path;
  std::string name = text;
  const auto open = text.find('[');
  if (open != std::string::npos) {
    const auto close = text.find(']', open);
    const std::string index = close == std::string::npos ? "" : text.substr(open + 1, close - open - 1);
    if (close != text.size() - 1 || index.empty() || index.find_first_not_of("0123456789") != std::string::npos ||
        index.size() > 9)
      return std::nullopt;
    name = text.substr(0, open);
    path.element = std::stoi(index);
  }
  path.key = find_scenario_key(name);
  if (path.key == nullptr) return std::nullopt;
  if (path.element >= 0) {
    if (path.key->type != KeyType::kFloats)
      throw ConfigError(fmt::format("{}'{}': {} is not an array key", where, text, name));
    const std::size_t size = path.key->size;
    if (size > 0 && static_cast<std::size_t>(path.element) >= size)
      throw ConfigError(fmt::format("{}'{}': {} has {} elements, indices 0..{}", where, text, name, size, size - 1));
    if (size == 0)
      throw ConfigError(fmt::format("{}'{}': {} is an array of any length; set it whole", where, text, name));
  }
  return path;
}

void set_key(Scenario& scenario, const std::string& full_name, const KeyValue& value) {
  const ScenarioKey* key = find_scenario_key(full_name);
  if (key == nullptr) throw ConfigError(fmt::format("set_key: unknown key '{}'", full_name));
  // An integer for a float key, as the front ends take one.
  KeyValue v = value;
  if (key->type == KeyType::kFloat && std::holds_alternative<long>(v)) v = static_cast<double>(std::get<long>(v));
  // A whole number for an integer key (2.0, 1e6), as the front ends take one.
  if (key->type == KeyType::kInteger && std::holds_alternative<double>(v)) {
    const double d = std::get<double>(v);
    if (!(d == std::floor(d) && std::abs(d) <= 9e18))
      throw ConfigError(fmt::format("set_key: {} = {}: expected an integer", full_name, format_double(d)));
    v = static_cast<long>(d);
  }
  const bool matches = (key->type == KeyType::kFloat && std::holds_alternative<double>(v)) ||
                       (key->type == KeyType::kInteger && std::holds_alternative<long>(v)) ||
                       ((key->type == KeyType::kChoice || key->type == KeyType::kText) &&
                        std::holds_alternative<std::string>(v)) ||
                       (key->type == KeyType::kFloats && std::holds_alternative<std::vector<double>>(v));
  if (!matches) throw ConfigError(fmt::format("set_key: {} = {}: expected {}", full_name, format_value(v), type_name(*key)));
  check_key_value(*key, v);
  key->set(scenario, v);
}

KeyValue get_key(const Scenario& scenario, const std::string& full_name) {
  const ScenarioKey* key = find_scenario_key(full_name);
  if (key == nullptr) throw ConfigError(fmt::format("get_key: unknown key '{}'", full_name));
  return key->get(scenario);
}

std::string format_double(double v) {
  std::string s = fmt::format("{}", v);
  if (std::isfinite(v) && s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string format_value(const KeyValue& value) {
  if (auto d = std::get_if<double>(&value)) return format_double(*d);
  if (auto l = std::get_if<long>(&value)) return std::to_string(*l);
  if (auto s = std::get_if<std::string>(&value)) {
    std::string out = "\"";
    for (const char ch : *s) {
      const auto c = static_cast<unsigned char>(ch);
      if (c == '"') out += "\\\"";
      else if (c == '\\') out += "\\\\";
      else if (c < 0x20 || c == 0x7f) out += fmt::format("\\u{:04X}", static_cast<unsigned>(c));
      else out += ch;
    }
    return out + "\"";
  }
  const auto& arr = std::get<std::vector<double>>(value);
  std::string out = "[";
  for (std::size_t i = 0; i < arr.size(); ++i) out += (i ? ", " : "") + format_double(arr[i]);
  return out + "]";
}

std::string type_name(const ScenarioKey& key) {
  switch (key.type) {
    case KeyType::kFloat: return "float";
    case KeyType::kInteger: return "integer";
    case KeyType::kChoice: return "one of " + join(key.choices());
    case KeyType::kText: return "string";
    case KeyType::kFloats:
      if (key.size > 0) return fmt::format("array of {} floats", key.size);
      if (key.min_size > 0) return fmt::format("array of {} or more floats", key.min_size);
      return "array of floats";
  }
  return "";
}

namespace {

// "<where><name> = <value>: expected <...>" unless v passes the key's check.
void check_number(const ScenarioKey& key, double v, bool integer, const std::string& name, const std::string& value,
                  const std::string& where) {
  const bool ok = std::isfinite(v) && (key.check == ValueCheck::kFinite || (key.check == ValueCheck::kPositive && v > 0.0) ||
                                       (key.check == ValueCheck::kNonNegative && v >= 0.0));
  if (ok) return;
  const char* kind = integer ? "an integer" : "a finite number";
  const char* bound = key.check == ValueCheck::kPositive ? " > 0" : key.check == ValueCheck::kNonNegative ? " >= 0" : "";
  throw ConfigError(fmt::format("{}{} = {}: expected {}{}", where, name, value, kind, bound));
}

}  // namespace

void check_value(const ScenarioKey& key, double v, const std::string& where) {
  check_number(key, v, false, key.full_name(), format_double(v), where);
}

void check_value(const ScenarioKey& key, long v, const std::string& where) {
  check_number(key, static_cast<double>(v), true, key.full_name(), std::to_string(v), where);
}

void check_element(const ScenarioKey& key, std::size_t index, double v, const std::string& where) {
  check_number(key, v, false, fmt::format("{}[{}]", key.full_name(), index), format_double(v), where);
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = std::string::npos;
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) best_d = d, best = c;
  }
  return best_d <= std::max<std::size_t>(3, word.size() / 2) ? best : std::string();
}

void check_choice(const ScenarioKey& key, const std::string& value, const std::string& where) {
  const std::vector<std::string> names = key.choices();
  if (std::find(names.begin(), names.end(), value) != names.end()) return;
  const std::string hint = nearest(value, names);
  throw ConfigError(fmt::format("{}{} = \"{}\": unknown value{}; valid values: {}", where, key.full_name(), value,
                                hint.empty() ? "" : " (did you mean \"" + hint + "\"?)", join(names)));
}

void check_key_value(const ScenarioKey& key, const KeyValue& v, const std::string& where) {
  switch (key.type) {
    case KeyType::kFloat: check_value(key, std::get<double>(v), where); break;
    case KeyType::kInteger: check_value(key, std::get<long>(v), where); break;
    case KeyType::kChoice: check_choice(key, std::get<std::string>(v), where); break;
    case KeyType::kText: break;
    case KeyType::kFloats: {
      const auto& a = std::get<std::vector<double>>(v);
      if ((key.size > 0 && a.size() != key.size) || a.size() < key.min_size)
        throw ConfigError(fmt::format("{}{} = {}: expected an array of {} numbers", where, key.full_name(),
                                      format_value(v),
                                      key.size > 0 ? std::to_string(key.size) : fmt::format("{} or more", key.min_size)));
      for (std::size_t i = 0; i < a.size(); ++i) check_element(key, i, a[i], where);
      break;
    }
  }
}

}  // namespace quadsim
