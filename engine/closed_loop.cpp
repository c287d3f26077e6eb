#include "quadsim/engine/closed_loop.hpp"

#include "quadsim/controllers/implicit_switching.hpp"
#include "quadsim/controllers/reaching_laws/builtin.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace quadsim {

namespace {

// The same component with the same parameters in effect (values set for other kinds aside).
bool same_component(const ComponentChoice& a, const ComponentChoice& b) {
  if (a.kind != b.kind) return false;
  const DisturbanceInfo* info = disturbance_registry().find(a.kind);
  for (const ParameterSpec& p : info->parameters)
    if (a.value(*info, p) != b.value(*info, p)) return false;
  return true;
}

}  // namespace

std::vector<std::string> StateLayout::aux_columns() const {
  std::vector<std::string> names = {"phi_f", "phi_f_dot", "theta_f", "theta_f_dot"};
  if (q_offset >= 0)
    for (auto ch : kChannelNames) names.push_back("q_" + std::string(ch));
  if (v_offset >= 0)
    for (auto ch : kChannelNames) names.push_back("v_" + std::string(ch));
  if (rotor_offset >= 0)
    for (int i = 1; i <= 4; ++i) names.push_back("Om" + std::to_string(i));
  return names;
}

const std::vector<std::string>& gain_units() {
  static const std::vector<std::string> units = {"rad/s^2", "rad/s^2", "rad/s^2", "m/s^2", "m/s^2", "m/s^2"};
  return units;
}

std::vector<std::string> StateLayout::aux_units() const {
  std::vector<std::string> units = {"rad", "rad/s", "rad", "rad/s"};
  if (q_offset >= 0) units.insert(units.end(), gain_units().begin(), gain_units().end());
  // v_j enters w_j beside q_j sw_j: the same units.
  if (v_offset >= 0) units.insert(units.end(), gain_units().begin(), gain_units().end());
  if (rotor_offset >= 0) units.insert(units.end(), 4, "rad/s");
  return units;
}

StateLayout make_state_layout(const Scenario& scenario) {
  StateLayout layout;
  int n = 16;
  const LawState law_state = reaching_law_info(scenario.controller.reaching_law).state;
  if (law_state == LawState::kGain) {
    layout.q_offset = n;
    n += kChannelCount;
  }
  if (law_state == LawState::kIntegral) {
    layout.v_offset = n;
    n += kChannelCount;
  }
  if (scenario.actuator.kind == ActuatorKind::kDcMotor) {
    layout.rotor_offset = n;
    n += 4;
  }
  layout.size = n;
  return layout;
}

ClosedLoop::ClosedLoop(const Scenario& scenario)
    : scenario_(scenario),
      layout_(make_state_layout(scenario)),
      plant_(true_vehicle(scenario), scenario.friction),
      actuator_(scenario.actuator, scenario.vehicle),
      controller_(scenario.controller, scenario.vehicle, scenario.friction),
      reference_(make_reference(scenario)),
      disturbances_(make_disturbances(scenario)),
      law_state_(reaching_law_info(scenario.controller.reaching_law).state),
      analytic_jacobian_(scenario.jacobian == JacobianSource::kAnalytic && analytic_jacobian_covers(scenario)),
      kernels_(&kernels_for(scenario)) {
  // Channels whose disturbances are the same component with the same parameters share one.
  std::vector<std::size_t> first_of;  // per distinct disturbance: the channel that has it
  for (std::size_t c = 0; c < disturbances_.size(); ++c) {
    std::size_t k = 0;
    while (k < first_of.size() && !same_component(scenario.disturbance[first_of[k]], scenario.disturbance[c])) ++k;
    if (k == first_of.size()) {
      first_of.push_back(c);
      distinct_disturbances_.push_back(disturbances_[c].get());
    }
    disturbance_of_channel_[c] = static_cast<std::uint8_t>(k);
  }
  // The paper's signals (see closed_loop.hpp).
  if (const auto* helix = dynamic_cast<const HelixReference*>(reference_.get()); helix && helix->yaw_rate == 0.0) {
    helix_ = helix;
    sin_yaw_ = std::sin(helix->yaw);
    cos_yaw_ = std::cos(helix->yaw);
  }
  if (const auto* sine = dynamic_cast<const SinusoidalDisturbance*>(distinct_disturbances_.front());
      distinct_disturbances_.size() == 1 && sine && sine->phase == 0.0)
    paper_disturbance_ = sine;
}

std::vector<double> ClosedLoop::discontinuities(double t0, double t1) const {
  std::vector<double> times;
  for (const Disturbance* d : distinct_disturbances_) {
    const std::vector<double> jumps = d->discontinuities(t0, t1);
    times.insert(times.end(), jumps.begin(), jumps.end());
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  return times;
}

void ClosedLoop::disturbance(double t, DisturbanceSample& d) const {
  std::array<double, 6> value;
  for (std::size_t k = 0; k < distinct_disturbances_.size(); ++k) value[k] = distinct_disturbances_[k]->value(t);
  for (std::size_t c = 0; c < d.size(); ++c) d[c] = value[disturbance_of_channel_[c]];
}

std::vector<double> ClosedLoop::initial_state() const {
  std::vector<double> x0(dimension(), 0.0);
  for (int i = 0; i < 12; ++i) x0[i] = scenario_.initial_state[i];
  if (layout_.q_offset >= 0)
    for (int j = 0; j < kChannelCount; ++j) x0[layout_.q_offset + j] = scenario_.controller.q0;
  if (layout_.rotor_offset >= 0) {
    const RotorSpeeds hover = actuator_.hover_speeds();
    for (int i = 0; i < 4; ++i) x0[layout_.rotor_offset + i] = hover[i];
  }
  return x0;
}

ReferenceSample ClosedLoop::reference_and_disturbance(double t, DisturbanceSample* d) const {
  if (helix_ == nullptr) {  // the components, asked
    if (d != nullptr) {
      if (paper_disturbance_ != nullptr)
        d->fill(paper_disturbance_->value(t));
      else
        disturbance(t, *d);
    }
    return reference_->sample(t);
  }
  // sin(w t), cos(w t) once; the paper's disturbance has the reference's frequency, and
  // shares its sine (the same double: the same product and the same sin call).
  const HelixReference& ref = *helix_;
  const double wt = ref.angular_rate * t;
  const double s = std::sin(wt), c = std::cos(wt);
  if (d != nullptr) {
    if (paper_disturbance_ != nullptr) {
      const SinusoidalDisturbance& dist = *paper_disturbance_;
      d->fill(dist.amplitude * (dist.frequency == ref.angular_rate ? s : std::sin(dist.frequency * t)));
    } else {
      disturbance(t, *d);
    }
  }
  return ref.sample(t, s, c, sin_yaw_, cos_yaw_);
}

template <class K>
void ClosedLoop::prepare_as(double t, std::span<const double> x, Prepared& p) const {
  using namespace plant_index;
  // The states the layout adds (make_state_layout): q_j for adaptive_integral, v_j for
  // super_twisting, the rotor speeds for dc_motor.
  const LawState law = K::law_state(law_state_);
  ControllerInputs& in = p.inputs;
  in.plant = x.data();
  // The order is that of the path an evaluation's time waits on (docs/performance.md
  // §12): sin(w t) and cos(w t) feed the references, the surfaces, their tanh and U1,
  // on which the rest of the control waits; then the roll and pitch angles' sines and
  // cosines (U1's cos phi cos theta). The yaw angle's, which only the plant's
  // derivatives read, come last, while the processor still waits on the control. Each
  // angle is read once, where its sine and cosine are wanted: p may share memory with x
  // for all the compiler knows, and the sine and cosine of one value read are one sincos
  // call, which the compiler places at the read.
  in.reference = reference_and_disturbance(t, &p.disturbance);
  const double phi = x[kPhi], theta = x[kTheta];
  in.trig.sphi = std::sin(phi);
  in.trig.cphi = std::cos(phi);
  in.trig.sth = std::sin(theta);
  in.trig.cth = std::cos(theta);
  in.filter = {x[12], x[13], x[14], x[15]};
  if (law == LawState::kGain)
    for (int j = 0; j < kChannelCount; ++j) in.q_state[j] = x[layout_.q_offset + j];
  if (law == LawState::kIntegral)
    for (int j = 0; j < kChannelCount; ++j) in.v_state[j] = x[layout_.v_offset + j];
  p.rotors = {};
  if (K::actuator(scenario_.actuator.kind) == ActuatorKind::kDcMotor) {
    p.rotors = x.subspan(layout_.rotor_offset, 4);
    in.measured_residual = rotor_speed_residual({p.rotors[0], p.rotors[1], p.rotors[2], p.rotors[3]});
  }
  controller_.prepare<K>(in, p.control);
  const double psi = x[kPsi];
  in.trig.spsi = std::sin(psi);
  in.trig.cpsi = std::cos(psi);
}

template <class K>
void ClosedLoop::finish(const Prepared& p, const SwitchValues* sw, Evaluation& e) const {
  controller_.finish<K>(p.inputs, p.control, sw != nullptr ? *sw : p.control.smooth_sw, e.control);
  e.actuator = actuator_.apply<K>(e.control.u, p.rotors);
}

template <class K>
void ClosedLoop::derivatives(const Prepared& p, const Evaluation& e, std::span<const double> x,
                             std::span<double> dxdt) const {
  const ControlCommand& ctl = e.control;
  const LawState law = K::law_state(law_state_);
  plant_.derivatives<K>(x, p.inputs.trig, e.actuator.applied, e.actuator.residual, p.disturbance, dxdt);

  // Command filter (docs/model.md §4.1).
  dxdt[12] = x[13];
  dxdt[13] = ctl.phi_f_ddot;
  dxdt[14] = x[15];
  dxdt[15] = ctl.theta_f_ddot;

  if (law == LawState::kGain)
    for (int j = 0; j < kChannelCount; ++j) dxdt[layout_.q_offset + j] = p.control.q_dot[j];
  if (law == LawState::kIntegral)
    for (int j = 0; j < kChannelCount; ++j) dxdt[layout_.v_offset + j] = ctl.v_dot[j];
  if (K::actuator(scenario_.actuator.kind) == ActuatorKind::kDcMotor)
    actuator_.rotor_derivatives(ctl.u, p.rotors, dxdt.subspan(layout_.rotor_offset, 4));
}

void ClosedLoop::rhs(double t, std::span<const double> x, std::span<double> dxdt) const {
  rhs_with_switch(t, x, dxdt, nullptr);
}

// One function: every call below is inlined, down to the controller's, the actuator's
// and the plant's parts (their headers define them), so that Prepared and Evaluation live
// in registers rather than in memory between the parts (docs/performance.md §9); and
// one per configuration, in which the choices of reaching law, actuator and friction
// form are constants (§10).
template <class K>
[[gnu::flatten]] void ClosedLoop::rhs_as(double t, std::span<const double> x, std::span<double> dxdt,
                                         const SwitchValues* sw) const {
  Prepared p;
  prepare_as<K>(t, x, p);
  Evaluation e;
  finish<K>(p, sw, e);
  derivatives<K>(p, e, x, dxdt);
}

template <class K>
[[gnu::flatten]] void ClosedLoop::rhs_prepared_as(const Prepared& p, std::span<const double> x,
                                                  const SwitchValues& sw, std::span<double> dxdt) const {
  Evaluation e;
  finish<K>(p, &sw, e);
  derivatives<K>(p, e, x, dxdt);
}

void ClosedLoop::rhs_reading_configuration(double t, std::span<const double> x, std::span<double> dxdt,
                                           const SwitchValues* sw) const {
  rhs_as<RuntimeChoice>(t, x, dxdt, sw);
}

namespace {

constexpr std::size_t kActuatorCount = kActuatorNames.size(), kFrictionCount = kFrictionNames.size();
constexpr std::size_t kConfigurationCount = BuiltinReachingLaws::size * kActuatorCount * kFrictionCount;

// The I-th law of a list.
template <std::size_t I, class List>
struct LawAt;
template <std::size_t I, class First, class... Rest>
struct LawAt<I, ReachingLawList<First, Rest...>> : LawAt<I - 1, ReachingLawList<Rest...>> {};
template <class First, class... Rest>
struct LawAt<0, ReachingLawList<First, Rest...>> {
  using type = First;
};

// Configuration i: built-in law i / 6, actuator (i / 2) % 3, friction i % 2.
template <std::size_t I>
using ChoiceAt = FixedChoice<typename LawAt<I / (kActuatorCount * kFrictionCount), BuiltinReachingLaws>::type,
                             static_cast<ActuatorKind>(I / kFrictionCount % kActuatorCount),
                             static_cast<Friction>(I % kFrictionCount)>;

}  // namespace

template <std::size_t... I>
constexpr std::array<ClosedLoop::Kernels, sizeof...(I)> ClosedLoop::kernel_table(std::index_sequence<I...>) {
  return {{Kernels{&ClosedLoop::prepare_as<ChoiceAt<I>>, &ClosedLoop::rhs_as<ChoiceAt<I>>,
                   &ClosedLoop::rhs_prepared_as<ChoiceAt<I>>}...}};
}

const ClosedLoop::Kernels& ClosedLoop::kernels_for(const Scenario& scenario) {
  static constexpr std::array<Kernels, kConfigurationCount> table =
      kernel_table(std::make_index_sequence<kConfigurationCount>{});
  // A law added at run time: the right-hand side that reads the configuration.
  static constexpr Kernels runtime{&ClosedLoop::prepare_as<RuntimeChoice>, &ClosedLoop::rhs_as<RuntimeChoice>,
                                   &ClosedLoop::rhs_prepared_as<RuntimeChoice>};
  const auto law = static_cast<std::size_t>(scenario.controller.reaching_law);
  const auto actuator = static_cast<std::size_t>(scenario.actuator.kind);
  const auto friction = static_cast<std::size_t>(scenario.friction);
  if (actuator >= kActuatorCount || friction >= kFrictionCount || reaching_law_registry().find(scenario.controller.reaching_law) == nullptr)
    throw std::invalid_argument("ClosedLoop: reaching law, actuator or friction form out of range");
  if (law >= BuiltinReachingLaws::size) return runtime;
  return table[(law * kActuatorCount + actuator) * kFrictionCount + friction];
}

namespace {

// Position-like state index, rate index and desired (p, v, a) of each channel.
struct ChannelView {
  int p, v;
  AxisReference ref;
};

std::array<ChannelView, kChannelCount> channel_views(const ReferenceSample& r, std::span<const double> x,
                                                     std::span<const double> dx) {
  using namespace plant_index;
  // Attitude references are the command filter states (docs/model.md §4.1); their
  // acceleration is the filter's, read from dxdt when given.
  const double phi_f_ddot = dx.empty() ? 0.0 : dx[13];
  const double theta_f_ddot = dx.empty() ? 0.0 : dx[15];
  return {{{kPhi, kPhiDot, {x[12], x[13], phi_f_ddot}},
           {kTheta, kThetaDot, {x[14], x[15], theta_f_ddot}},
           {kPsi, kPsiDot, r.psi},
           {kX, kXDot, r.x},
           {kY, kYDot, r.y},
           {kZ, kZDot, r.z}}};
}

}  // namespace

void ClosedLoop::surfaces(double t, std::span<const double> x, std::span<double> S) const {
  const auto views = channel_views(reference_and_disturbance(t, nullptr), x, {});
  for (int j = 0; j < kChannelCount; ++j) {
    const ChannelView& c = views[j];
    S[j] = x[c.v] - c.ref.v - scenario_.controller.c[j] * (c.ref.p - x[c.p]);
  }
}

void ClosedLoop::surface_rates(double t, std::span<const double> x, std::span<const double> dxdt,
                               std::span<double> S_dot) const {
  surface_rates(reference_and_disturbance(t, nullptr), x, dxdt, S_dot);
}

void ClosedLoop::surface_rates(const ReferenceSample& reference, std::span<const double> x,
                               std::span<const double> dxdt, std::span<double> S_dot) const {
  const auto views = channel_views(reference, x, dxdt);
  for (int j = 0; j < kChannelCount; ++j) {
    const ChannelView& c = views[j];
    // d/dt [v - p_d_dot - c (p_d - p)] = v_dot - p_d_ddot - c (p_d_dot - p_dot)
    S_dot[j] = dxdt[c.v] - c.ref.a - scenario_.controller.c[j] * (c.ref.v - dxdt[c.p]);
  }
}

void SwitchedClosedLoop::rhs(double t, std::span<const double> x, std::span<const double> sw,
                             std::span<double> dxdt) const {
  SwitchValues values;
  std::copy_n(sw.begin(), kChannelCount, values.begin());
  loop_.rhs_with_switch(t, x, dxdt, &values);
}

namespace {

// The closed loop at one (t, x): the work that does not depend on the switch values is
// done once.
class ClosedLoopPoint final : public SwitchedSystem::Point {
 public:
  ClosedLoopPoint(const SwitchedClosedLoop& owner, const ClosedLoop& loop, double t, std::span<const double> x)
      : owner_id_(owner.id()), loop_(loop), x_(x) {
    loop.prepare(t, x, prepared_);
  }
  bool move_to(const SwitchedSystem& system, double t, std::span<const double> x) override {
    if (system.id() != owner_id_) return false;  // (then loop_ is still the owner's loop)
    x_ = x;
    loop_.prepare(t, x, prepared_);
    return true;
  }
  void rhs(std::span<const double> sw, std::span<double> dxdt) override {
    SwitchValues values;
    std::copy_n(sw.begin(), kChannelCount, values.begin());
    loop_.rhs_prepared(prepared_, x_, values, dxdt);
  }
  void surface_rates(std::span<const double> dxdt, std::span<double> S_dot) override {
    loop_.surface_rates(prepared_.inputs.reference, x_, dxdt, S_dot);
  }

 private:
  std::uint64_t owner_id_;  // SwitchedSystem::id() of the system that made it
  const ClosedLoop& loop_;
  std::span<const double> x_;
  ClosedLoop::Prepared prepared_;
};

}  // namespace

void SwitchedClosedLoop::rhs_on_set(double t, std::span<const double> x, std::span<const double> sw,
                                    const std::vector<bool>& on_set, std::span<double> dxdt) const {
  thread_local ClosedLoop::Prepared p;
  loop_.prepare(t, x, p);
  for (int j = 0; j < kChannelCount; ++j)
    if (static_cast<std::size_t>(j) < on_set.size() && on_set[j]) p.control.q[j] = 0.0;
  SwitchValues values;
  std::copy_n(sw.begin(), kChannelCount, values.begin());
  loop_.rhs_prepared(p, x, values, dxdt);
}

std::size_t SwitchedClosedLoop::integral_state(std::size_t surface) const {
  const int v = loop_.layout().v_offset;
  return v < 0 ? dimension() : static_cast<std::size_t>(v) + surface;
}

double SwitchedClosedLoop::integral_gain(std::size_t surface) const {
  return loop_.layout().v_offset < 0 ? 0.0 : loop_.controller().super_twisting_gains(static_cast<int>(surface)).k2;
}

std::unique_ptr<SwitchedSystem::Point> SwitchedClosedLoop::point(double t, std::span<const double> x) const {
  return std::make_unique<ClosedLoopPoint>(*this, loop_, t, x);
}

Diagnostics ClosedLoop::diagnostics(double t, std::span<const double> x, const SwitchValues* sw,
                                    Rates rates, const std::vector<bool>* on_set) const {
  Prepared p;
  prepare(t, x, p);
  if (on_set != nullptr)
    for (int j = 0; j < kChannelCount; ++j)
      if (static_cast<std::size_t>(j) < on_set->size() && (*on_set)[j]) p.control.q[j] = 0.0;
  Evaluation e;
  finish(p, sw, e);
  const ControlCommand& ctl = e.control;
  Diagnostics d;
  if (rates == Rates::kWith) {
    std::array<double, StateLayout::kMaxSize> storage{};  // no allocation per recorded sample
    const std::span<double> dxdt(storage.data(), dimension());
    derivatives(p, e, x, dxdt);
    surface_rates(p.inputs.reference, x, dxdt, d.S_dot);
  }
  d.applied = e.actuator.applied;
  d.commanded = ctl.u;
  for (int j = 0; j < kChannelCount; ++j) d.S[j] = p.control.channel[j].S;
  d.q = p.control.q;
  d.sw = sw != nullptr ? *sw : p.control.smooth_sw;
  const ReferenceSample& r = p.inputs.reference;
  d.reference = {p.inputs.filter.phi_f, p.inputs.filter.theta_f, r.psi.p, r.x.p, r.y.p, r.z.p};
  d.rotor_speeds = e.actuator.rotor_speeds;
  d.rotor_residual = e.actuator.residual;
  return d;
}

void ClosedLoop::rhs_held(double t, std::span<const double> x, const Held& held, std::span<double> dxdt) const {
  using namespace plant_index;
  PlantState plant;
  std::copy_n(x.begin(), 12, plant.begin());
  const AttitudeTrig trig = attitude_trig(x[kPhi], x[kTheta], x[kPsi]);
  DisturbanceSample disturbance;
  reference_and_disturbance(t, &disturbance);
  const Inputs commanded = {held[0], held[1], held[2], held[3]};
  const std::span<const double> rotors =
      layout_.rotor_offset >= 0 ? x.subspan(layout_.rotor_offset, 4) : std::span<const double>{};
  const ActuatorOutput a = actuator_.apply(commanded, rotors);
  PlantState d_plant;
  plant_.derivatives(plant, trig, a.applied, a.residual, disturbance, d_plant);
  std::copy(d_plant.begin(), d_plant.end(), dxdt.begin());
  // The controller's states move only at the samples (docs/model.md §15).
  std::fill(dxdt.begin() + 12, dxdt.end(), 0.0);
  if (layout_.rotor_offset >= 0) actuator_.rotor_derivatives(commanded, rotors, dxdt.subspan(layout_.rotor_offset, 4));
}

void ClosedLoop::sample(double t, std::span<const double> x, double period, Sample& s) const {
  Prepared p;
  prepare(t, x, p);
  Evaluation e;
  if (scenario_.controller.discretization == Discretization::kImplicit) {
    // docs/model.md §15.5. In the controller's model each channel obeys its reaching
    // condition, S_dot = -q sw - k S (super_twisting: -k1 |S|^(1/2) sw + v - k S + d with
    // d estimated by -v): the equivalent part base_j cancels the rest. The linear part is
    // taken at S_k (explicit), the switching part at S_(k+1) (implicit): six independent
    // scalar inclusions. The values go where finish() reads the configured function's:
    // they are the ones in effect, and the ones recorded.
    const SmcParams& c = scenario_.controller;
    SwitchValues& sw = p.control.smooth_sw;
    for (int j = 0; j < kChannelCount; ++j) {
      const double S = p.control.channel[j].S;
      const double z = S - period * c.k[j] * S;
      if (layout_.v_offset >= 0) {  // super_twisting (the only law with integral states allowed)
        // Its model takes the integral for the estimate of the disturbance it cancels,
        // d_hat = -v_k, so v_k + d_hat adds no drift over the sample; v's change, -T k2
        // zeta, enters implicitly (docs/model.md §15.5).
        const SuperTwistingGains g = controller_.super_twisting_gains(j);
        const ImplicitTwist r = implicit_super_twisting(z, period * g.k1, period * period * g.k2);
        sw[j] = r.zeta;
        // -q sw + base, base holding v_k: -(k1 |S_(k+1)|^(1/2) + T k2) zeta + v_k
        //   = -k1 |S_(k+1)|^(1/2) zeta + v_(k+1).
        p.control.q[j] = g.k1 * std::sqrt(std::abs(r.s_next)) + period * g.k2;
      } else {
        sw[j] = implicit_sign(z, period * p.control.q[j]);
      }
    }
  }
  finish(p, nullptr, e);  // p.control.smooth_sw: sw(S) of the configured function (sign included), or the implicit values
  const ControlCommand& ctl = e.control;
  std::copy(ctl.u.begin(), ctl.u.end(), s.held.begin());
  std::copy(p.control.q.begin(), p.control.q.end(), s.held.begin() + 4);
  std::copy(p.control.smooth_sw.begin(), p.control.smooth_sw.end(), s.held.begin() + 4 + kChannelCount);
  s.phi_r = ctl.phi_r;
  s.theta_r = ctl.theta_r;
  s.q_dot = p.control.q_dot;
  s.v_dot = ctl.v_dot;
}

Diagnostics ClosedLoop::diagnostics_held(double t, std::span<const double> x, const Held& held, Rates rates) const {
  Diagnostics d;
  std::copy_n(held.begin(), 4, d.commanded.begin());
  std::copy_n(held.begin() + 4, kChannelCount, d.q.begin());
  std::copy_n(held.begin() + 4 + kChannelCount, kChannelCount, d.sw.begin());
  const std::span<const double> rotors =
      layout_.rotor_offset >= 0 ? x.subspan(layout_.rotor_offset, 4) : std::span<const double>{};
  const ActuatorOutput a = actuator_.apply(d.commanded, rotors);
  d.applied = a.applied;
  d.rotor_speeds = a.rotor_speeds;
  d.rotor_residual = a.residual;
  const ReferenceSample r = reference_and_disturbance(t, nullptr);
  surfaces(t, x, d.S);
  if (rates == Rates::kWith) {
    std::array<double, StateLayout::kMaxSize> storage{};
    const std::span<double> dxdt(storage.data(), dimension());
    rhs_held(t, x, held, dxdt);
    surface_rates(r, x, dxdt, d.S_dot);
  }
  // The roll and pitch references are the filter states in effect (held).
  d.reference = {x[12], x[14], r.psi.p, r.x.p, r.y.p, r.z.p};
  return d;
}

SampledClosedLoop::SampledClosedLoop(const ClosedLoop& loop, double period)
    : loop_(loop),
      period_(period),
      filter_(loop.scenario().controller.filter_wn, loop.scenario().controller.filter_zeta, period) {}

std::vector<std::size_t> SampledClosedLoop::discrete_states() const {
  const StateLayout& l = loop_.layout();
  std::vector<std::size_t> idx = {12, 13, 14, 15};
  for (const int offset : {l.q_offset, l.v_offset})
    if (offset >= 0)
      for (int j = 0; j < kChannelCount; ++j) idx.push_back(static_cast<std::size_t>(offset + j));
  return idx;
}

void SampledClosedLoop::rhs(double t, std::span<const double> x, std::span<const double> held,
                            std::span<double> dxdt) const {
  ClosedLoop::Held h;
  std::copy_n(held.begin(), ClosedLoop::kHeldCount, h.begin());
  loop_.rhs_held(t, x, h, dxdt);
}

void SampledClosedLoop::jacobian(double t, std::span<const double> x, std::span<const double> held,
                                 std::span<double> jac) const {
  ClosedLoop::Held h;
  std::copy_n(held.begin(), ClosedLoop::kHeldCount, h.begin());
  loop_.jacobian_held(t, x, h, jac);
}

void SampledClosedLoop::sample(double t, std::span<const double> x, std::span<double> held,
                               std::span<double> next) const {
  ClosedLoop::Sample s;
  loop_.sample(t, x, period_, s);
  std::copy(s.held.begin(), s.held.end(), held.begin());
  std::copy(x.begin(), x.end(), next.begin());
  // The command filter with the raw commands held over the period: exact.
  const CommandFilterState f = filter_.step({x[12], x[13], x[14], x[15]}, s.phi_r, s.theta_r);
  next[12] = f.phi_f;
  next[13] = f.phi_f_dot;
  next[14] = f.theta_f;
  next[15] = f.theta_f_dot;
  // q_(k+1) = q_k + T kbar |S_k|;  v_(k+1) = v_k - T k2 sw(S_k)  (forward Euler).
  const StateLayout& l = loop_.layout();
  if (l.q_offset >= 0)
    for (int j = 0; j < kChannelCount; ++j) next[l.q_offset + j] = x[l.q_offset + j] + period_ * s.q_dot[j];
  if (l.v_offset >= 0)
    for (int j = 0; j < kChannelCount; ++j) next[l.v_offset + j] = x[l.v_offset + j] + period_ * s.v_dot[j];
}

}  // namespace quadsim
