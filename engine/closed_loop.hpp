#pragma once
// The one closed-loop right-hand side of docs/model.md §6: plant + actuator + controller +
// reference + disturbance, composed into an OdeSystem.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "quadsim/controllers/backstepping_smc.hpp"
#include "quadsim/engine/sampled/sampled_system.hpp"
#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/switched/switched_system.hpp"
#include "quadsim/integrators/ode_system.hpp"
#include "quadsim/models/actuator.hpp"
#include "quadsim/models/quadrotor.hpp"
#include "quadsim/models/references/helix.hpp"

namespace quadsim {

using SwitchValues = std::array<double, kChannelCount>;

// docs/model.md §6: [12 plant] + [4 command filter] + [6 q_j if adaptive_integral, or 6 v_j if
// super_twisting] + [4 rotors if dc_motor].
struct StateLayout {
  static constexpr int kPlant = 0;
  static constexpr int kFilter = 12;
  int q_offset = -1;      // -1 when absent
  int v_offset = -1;      // -1 when absent
  int rotor_offset = -1;  // -1 when absent
  int size = 16;
  // The largest size: plant, filter, six q_j or v_j, four rotors.
  static constexpr int kMaxSize = 12 + 4 + 6 + 4;
  int aux_count() const { return size - 12; }
  // Names of the aux columns (docs/results_format.md §2 `aux_state`).
  std::vector<std::string> aux_columns() const;
  std::vector<std::string> aux_units() const;
};

StateLayout make_state_layout(const Scenario& scenario);

// Units of q_j (those of S_j per second), channel order.
const std::vector<std::string>& gain_units();

// Whether diagnostics include S_dot, which costs the right-hand side's derivatives: the
// step records have it, the output grid's rows do not (docs/results_format.md §2).
enum class Rates { kWith, kWithout };

// Everything a run records at one point, recomputed from (t, x) (never cached
// from trial stages).
struct Diagnostics {
  Inputs applied{};                       // U acting on the plant
  Inputs commanded{};                     // U the controller asked for
  std::array<double, kChannelCount> S{};  // phi, theta, psi, x, y, z
  std::array<double, kChannelCount> q{};
  std::array<double, kChannelCount> sw{};
  std::array<double, kChannelCount> S_dot{};  // dS_j/dt along the right-hand side at the point (zero without Rates::kWith)
  std::array<double, 6> reference{};      // phi_d, theta_d, psi_d, x_d, y_d, z_d
  RotorSpeeds rotor_speeds{};
  double rotor_residual = 0.0;
};

// Whether the analytic Jacobian (docs/model.md §8.1) was derived for this configuration:
// smooth switching mode with one of the reaching laws, switching functions, actuators and
// friction forms listed there. Otherwise ClosedLoop::has_jacobian() is false and
// cvode_bdf keeps CVODE's difference quotients.
bool analytic_jacobian_covers(const Scenario& scenario);

class ClosedLoop final : public OdeSystem {
 public:
  explicit ClosedLoop(const Scenario& scenario);

  std::size_t dimension() const override { return static_cast<std::size_t>(layout_.size); }
  // Smooth mode: sw(S) of the configured switching function.
  void rhs(double t, std::span<const double> x, std::span<double> dxdt) const override;

  // integrator.jacobian = "analytic" on a covered configuration (analytic_jacobian_covers).
  bool has_jacobian() const override { return analytic_jacobian_; }
  // df/dx of rhs() by the chain rule, row-major jac[i * n + j] = d f_i / d x_j
  // (docs/model.md §8.1; engine/closed_loop_jacobian.cpp). At a kink (max, clamp, |S|,
  // sqrt(max(s, 0))) the derivative of the branch rhs() takes. Throws std::logic_error
  // for a configuration it does not cover.
  void jacobian(double t, std::span<const double> x, std::span<double> jac) const override;

  // The RHS with sw(S_j) replaced by the given values (event mode, docs/event_mode.md).
  void rhs_with_switch(double t, std::span<const double> x, std::span<double> dxdt, const SwitchValues* sw) const {
    (this->*kernels_->rhs)(t, x, dxdt, sw);
  }
  // rhs_with_switch with the reaching law, actuator and friction form read from the
  // scenario at every call: the general code each configuration's right-hand side is
  // compiled from (docs/performance.md §10), which gives the same doubles (tested).
  void rhs_reading_configuration(double t, std::span<const double> x, std::span<double> dxdt,
                                 const SwitchValues* sw) const;
  // on_set: channels on their second-order sliding sets in event mode, whose switching
  // term is taken on S_j = 0 (SwitchedClosedLoop::rhs_on_set; docs/event_mode.md §10).
  Diagnostics diagnostics(double t, std::span<const double> x, const SwitchValues* sw = nullptr,
                          Rates rates = Rates::kWith, const std::vector<bool>* on_set = nullptr) const;

  // S_j (order phi, theta, psi, x, y, z), and their time derivatives along dxdt.
  // Every S_j is affine in the state: S = v - p_d_dot - c (p_d - p).
  void surfaces(double t, std::span<const double> x, std::span<double> S) const;
  void surface_rates(double t, std::span<const double> x, std::span<const double> dxdt, std::span<double> S_dot) const;
  // The same with the reference at t given.
  void surface_rates(const ReferenceSample& reference, std::span<const double> x, std::span<const double> dxdt,
                     std::span<double> S_dot) const;

  // Closed-loop initial state: scenario initial state, zero filter, q_j = q0, rotors at hover.
  std::vector<double> initial_state() const;

  // The reference trajectory the controller tracks (the scenario's component).
  const Reference& reference() const { return *reference_; }
  // x_d, y_d, z_d at t: the reference row's position as diagnostics() records it, for the
  // price of the reference alone.
  std::array<double, 3> reference_position(double t) const {
    const ReferenceSample r = reference_and_disturbance(t, nullptr);
    return {r.x.p, r.y.p, r.z.p};
  }
  // The times in (t0, t1] where a disturbance jumps (a step), in order: the right-hand
  // side is discontinuous there, and the simulator restarts the integrator at each.
  std::vector<double> discontinuities(double t0, double t1) const;

  const StateLayout& layout() const { return layout_; }
  const Scenario& scenario() const { return scenario_; }
  const BacksteppingSmc& controller() const { return controller_; }
  const Quadrotor& plant() const { return plant_; }
  const Actuator& actuator() const { return actuator_; }

  // The part of an evaluation at (t, x) that does not depend on the switch values
  // (trigonometry, reference, disturbance, surfaces and gains), for several evaluations
  // at one point (event mode's equivalent-value solves). It points at the state x it was
  // prepared from, which must stay where it is while the Prepared is used: not copyable.
  struct Prepared {
    Prepared() = default;
    Prepared(const Prepared&) = delete;
    Prepared& operator=(const Prepared&) = delete;
    DisturbanceSample disturbance;
    ControllerInputs inputs;
    ControllerPreparation control;
    std::span<const double> rotors;  // dc_motor rotor states, else empty
  };
  void prepare(double t, std::span<const double> x, Prepared& p) const { (this->*kernels_->prepare)(t, x, p); }
  // rhs_with_switch(t, x, dxdt, &sw) bit for bit, for the (t, x) p was prepared at.
  void rhs_prepared(const Prepared& p, std::span<const double> x, const SwitchValues& sw,
                    std::span<double> dxdt) const {
    (this->*kernels_->rhs_prepared)(p, x, sw, dxdt);
  }

  // Sampled-data control (docs/model.md §15). What the controller holds between samples:
  // the commanded U1..U4, then the gains q_j and switch values sw_j it used.
  static constexpr int kHeldCount = 4 + 2 * kChannelCount;
  using Held = std::array<double, kHeldCount>;
  // The plant and actuator with the commanded input held at held[0..3]; the controller's
  // states (filter, q_j, v_j) do not move between samples (their derivatives are 0).
  void rhs_held(double t, std::span<const double> x, const Held& held, std::span<double> dxdt) const;
  // d(rhs_held)/dx, row-major (engine/closed_loop_jacobian.cpp): the plant's Jacobian with
  // the input held, the rotors' for dc_motor; rows and columns of the controller's states 0.
  void jacobian_held(double t, std::span<const double> x, const Held& held, std::span<double> jac) const;
  // The controller at a sample (t, x) of a controller sampling with period T: what it
  // holds, and the raw attitude commands and the derivatives of its own states there (for
  // their discrete update). With controller.discretization = "implicit" the switch values
  // solve the one-step inclusions of docs/model.md §15.5 (T enters there only); q_j
  // then holds the gain in effect (super_twisting: k1 |S_(k+1)|^(1/2) + T k2).
  struct Sample {
    Held held{};
    double phi_r = 0.0, theta_r = 0.0;          // rad
    std::array<double, kChannelCount> q_dot{};  // adaptive_integral
    std::array<double, kChannelCount> v_dot{};  // super_twisting
  };
  void sample(double t, std::span<const double> x, double period, Sample& s) const;
  Diagnostics diagnostics_held(double t, std::span<const double> x, const Held& held,
                               Rates rates = Rates::kWith) const;

 private:
  // The rest of one evaluation: control and actuator for the switch values.
  struct Evaluation {
    ControlCommand control;
    ActuatorOutput actuator;
  };
  // K: the configuration choice (controllers/backstepping_smc.hpp); RuntimeChoice reads
  // the scenario's, a FixedChoice is the scenario's fixed at compile time.
  template <class K = RuntimeChoice>
  void prepare_as(double t, std::span<const double> x, Prepared& p) const;
  template <class K = RuntimeChoice>
  void finish(const Prepared& p, const SwitchValues* sw, Evaluation& e) const;
  template <class K = RuntimeChoice>
  void derivatives(const Prepared& p, const Evaluation& e, std::span<const double> x, std::span<double> dxdt) const;
  template <class K>
  void rhs_as(double t, std::span<const double> x, std::span<double> dxdt, const SwitchValues* sw) const;
  template <class K>
  void rhs_prepared_as(const Prepared& p, std::span<const double> x, const SwitchValues& sw,
                       std::span<double> dxdt) const;
  // The right-hand side's entry points compiled for one configuration (reaching law,
  // actuator, friction form), chosen at construction (docs/performance.md §10).
  struct Kernels {
    void (ClosedLoop::*prepare)(double, std::span<const double>, Prepared&) const;
    void (ClosedLoop::*rhs)(double, std::span<const double>, std::span<double>, const SwitchValues*) const;
    void (ClosedLoop::*rhs_prepared)(const Prepared&, std::span<const double>, const SwitchValues&,
                                     std::span<double>) const;
  };
  template <std::size_t... I>
  static constexpr std::array<Kernels, sizeof...(I)> kernel_table(std::index_sequence<I...>);
  static const Kernels& kernels_for(const Scenario& scenario);
  // The reference at t, and the disturbance into *d unless d is null.
  ReferenceSample reference_and_disturbance(double t, DisturbanceSample* d) const;
  void disturbance(double t, DisturbanceSample& d) const;

  Scenario scenario_;
  StateLayout layout_;
  Quadrotor plant_;
  Actuator actuator_;
  BacksteppingSmc controller_;
  // The scenario's components (models/reference.hpp, models/disturbance.hpp), chosen once.
  std::shared_ptr<const Reference> reference_;
  std::array<std::shared_ptr<const Disturbance>, 6> disturbances_;
  // The channels' distinct disturbances, each evaluated once per call, and which one each
  // channel takes (the paper's six equal sinusoids are one).
  std::vector<const Disturbance*> distinct_disturbances_;
  std::array<std::uint8_t, 6> disturbance_of_channel_{};
  // The paper's signals, on the path an evaluation waits on (docs/performance.md §12): a
  // helix with a constant yaw (helix_, with sin_yaw_ and cos_yaw_ of its yaw), and one
  // sinusoid on all six channels (paper_disturbance_), which shares the helix's sin(w t)
  // when its frequency is w. Null: the components are asked (Reference::sample,
  // Disturbance::value).
  const HelixReference* helix_ = nullptr;
  const SinusoidalDisturbance* paper_disturbance_ = nullptr;
  double sin_yaw_ = 0.0, cos_yaw_ = 1.0;
  LawState law_state_;        // the states of the reaching law
  bool analytic_jacobian_;    // has_jacobian()
  const Kernels* kernels_;    // of this scenario's configuration
};

// The closed loop with sw(S_j) given from outside: the event-mode view (docs/event_mode.md).
class SwitchedClosedLoop final : public SwitchedSystem {
 public:
  explicit SwitchedClosedLoop(const ClosedLoop& loop) : loop_(loop) {}
  std::size_t dimension() const override { return loop_.dimension(); }
  std::size_t surface_count() const override { return kChannelCount; }
  void rhs(double t, std::span<const double> x, std::span<const double> sw, std::span<double> dxdt) const override;
  void surfaces(double t, std::span<const double> x, std::span<double> S) const override { loop_.surfaces(t, x, S); }
  void surface_rates(double t, std::span<const double> x, std::span<const double> dxdt,
                     std::span<double> S_dot) const override {
    loop_.surface_rates(t, x, dxdt, S_dot);
  }
  std::unique_ptr<Point> point(double t, std::span<const double> x) const override;
  // super_twisting's form (docs/event_mode.md §10): on a channel's second-order sliding set
  // its gain k1 |S_j|^(1/2) is that of S_j = 0, 0; v_j is state 16 + j, k_j its k2.
  void rhs_on_set(double t, std::span<const double> x, std::span<const double> sw, const std::vector<bool>& on_set,
                  std::span<double> dxdt) const override;
  std::size_t integral_state(std::size_t surface) const override;
  double integral_gain(std::size_t surface) const override;
  // super_twisting has no first-order sliding mode (docs/model.md §4.6): its law says so.
  bool first_order_sliding(std::size_t) const override {
    return reaching_law_info(loop_.scenario().controller.reaching_law).first_order_sliding;
  }

 private:
  const ClosedLoop& loop_;
};

// The closed loop under a digital controller sampling at 1 / period (docs/model.md §15):
// the controller's states advance at the samples, the command filter by its exact
// zero-order-hold discretisation, q_j and v_j by forward Euler.
class SampledClosedLoop final : public SampledSystem {
 public:
  SampledClosedLoop(const ClosedLoop& loop, double period);
  std::size_t dimension() const override { return loop_.dimension(); }
  std::size_t held_count() const override { return ClosedLoop::kHeldCount; }
  std::vector<std::size_t> discrete_states() const override;
  void rhs(double t, std::span<const double> x, std::span<const double> held, std::span<double> dxdt) const override;
  void sample(double t, std::span<const double> x, std::span<double> held, std::span<double> next) const override;
  // With integrator.jacobian = "analytic": ClosedLoop::jacobian_held.
  bool has_jacobian() const override { return loop_.scenario().jacobian == JacobianSource::kAnalytic; }
  void jacobian(double t, std::span<const double> x, std::span<const double> held, std::span<double> jac) const override;

 private:
  const ClosedLoop& loop_;
  double period_;  // s
  CommandFilterZoh filter_;
};

}  // namespace quadsim
