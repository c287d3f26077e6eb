// rk45: Dormand-Prince 5(4) (Dormand & Prince 1980; Hairer, Norsett, Wanner, Solving
// ODEs I, 2nd ed., Table II.5.2), FSAL, 6 RHS evaluations per step attempt, local
// extrapolation (the 5th-order solution is propagated). Error control by odeint's
// controlled_runge_kutta: a step is accepted when
//   max_i |err_i| / (atol_i + rtol * (|x_i| + dt * |dxdt_i|)) <= 1,
// outputs from the 4th-order continuous extension (HNW I, II.6, eq. 6.12) through
// runge_kutta_dopri5::calc_state.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include <boost/numeric/odeint/stepper/controlled_runge_kutta.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>

#include "quadsim/integrators/integrator.hpp"
#include "quadsim/integrators/root_location.hpp"

namespace quadsim {
namespace {

namespace odeint = boost::numeric::odeint;

// The session's state type: std::vector for any dimension, std::array for the closed
// loop's sizes (docs/model.md §6: 16 plant and filter, 20 with rotors, 22 with the six
// gains or integral states, 26 with both), where odeint's element loops have a
// compile-time length: the same operations in the same order, so the same numbers, at
// fewer instructions per step (docs/performance.md §16).
using DynamicState = std::vector<double>;
template <std::size_t N>
using FixedState = std::array<double, N>;

template <class State>
State make_state(std::size_t n, double value = 0.0) {
  if constexpr (std::is_same_v<State, DynamicState>) {
    return State(n, value);
  } else {
    State s;
    s.fill(value);
    return s;
  }
}

template <class State>
State state_from(std::span<const double> v) {
  State s = make_state<State>(v.size());
  std::copy(v.begin(), v.end(), s.begin());
  return s;
}

// odeint's default_error_checker (a_x = a_dxdt = 1) with one atol per component.
// controlled_runge_kutta takes the checker as its ErrorChecker template parameter and
// calls error(algebra, x_old, dxdt_old, x_err, dt), rejecting the step when the result
// exceeds 1 (boost/numeric/odeint/stepper/controlled_runge_kutta.hpp reference). This
// keeps the user's variables, where integrating y = x / w with w_i = atol_i / min(atol)
// and eps_abs = min(atol) would give the same test but round every state, output and
// root-function argument through the scaling. For equal atol_i the arithmetic, and so
// every step, is that of default_error_checker.
template <class State>
class PerComponentErrorChecker {
 public:
  using value_type = double;
  using algebra_type = typename odeint::runge_kutta_dopri5<State>::algebra_type;
  using operations_type = typename odeint::runge_kutta_dopri5<State>::operations_type;

  PerComponentErrorChecker(State atol, double rtol)
      : atol_(std::move(atol)), rtol_(rtol) {}

  // max_i |err_i| / (atol_i + rtol (|x_old_i| + |dt| |dxdt_old_i|))
  double error(algebra_type& /*algebra*/, const State& x_old, const State& dxdt_old,
               State& x_err, double dt) const {
    double worst = 0.0;
    for (std::size_t i = 0; i < x_err.size(); ++i) {
      x_err[i] = std::abs(x_err[i]) /
                 (atol_[i] + rtol_ * (std::abs(x_old[i]) + std::abs(dt) * std::abs(dxdt_old[i])));
      worst = std::max(worst, x_err[i]);
    }
    return worst;
  }

 private:
  State atol_;
  double rtol_;
};

using StepAdjuster = odeint::default_step_adjuster<double, double>;

// RMS norm of v_i / scale_i.
template <class State>
double scaled_rms(const State& v, const State& scale) {
  double sum = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) sum += (v[i] / scale[i]) * (v[i] / scale[i]);
  return v.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(v.size()));
}

// Starting step of HNW I, II.4 (the "hinit" of DOPRI5); costs one RHS evaluation.
// horizon (s): the length of the integration the step is estimated for.
template <class State, class System>
double initial_step(System& rhs, double t0, const State& x0, const State& dxdt0, double horizon,
                    const State& atol, double rtol) {
  constexpr int kOrder = 5;
  State scale = make_state<State>(x0.size());
  for (std::size_t i = 0; i < x0.size(); ++i) scale[i] = atol[i] + rtol * std::abs(x0[i]);
  const double d0 = scaled_rms(x0, scale);
  const double d1 = scaled_rms(dxdt0, scale);
  double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  h0 = std::min(h0, horizon);

  State x1 = make_state<State>(x0.size()), dxdt1 = make_state<State>(x0.size());
  for (std::size_t i = 0; i < x0.size(); ++i) x1[i] = x0[i] + h0 * dxdt0[i];  // explicit Euler
  rhs(x1, dxdt1, t0 + h0);
  for (std::size_t i = 0; i < x0.size(); ++i) dxdt1[i] -= dxdt0[i];
  const double d2 = scaled_rms(dxdt1, scale) / h0;  // estimate of |x''|

  const double d12 = std::max(d1, d2);
  const double h1 = d12 <= 1e-15 ? std::max(1e-6, h0 * 1e-3) : std::pow(0.01 / d12, 1.0 / kOrder);
  return std::min(100.0 * h0, h1);
}

// The stepping session: the Dormand-Prince stepper with its state between calls.
template <class State>
class Rk45Session final : public ExplicitStepSession {
  using Dopri5 = odeint::runge_kutta_dopri5<State>;
  using ErrorChecker = PerComponentErrorChecker<State>;
  using ControlledDopri5 = odeint::controlled_runge_kutta<Dopri5, ErrorChecker, StepAdjuster>;

 public:
  Rk45Session(const OdeSystem& system, const IntegratorOptions& options, double t0, std::span<const double> x0)
      : ExplicitStepSession("rk45", system, options, t0, x0),
        atol_(options.atol_vector.empty() ? make_state<State>(x0.size(), options.atol)
                                          : state_from<State>(options.atol_vector)),
        controlled_(ErrorChecker(atol_, options.rtol), StepAdjuster(options.h_max)),
        x_(make_state<State>(x0.size())), dxdt_(make_state<State>(x0.size())),
        x_new_(make_state<State>(x0.size())), dxdt_new_(make_state<State>(x0.size())),
        x_interp_(make_state<State>(x0.size())) {
    start_at(t0, x0);
  }

 private:
  // x(s) on the accepted step [t_, t_new_], the 4th-order continuous extension.
  struct DenseOutput {
    Rk45Session* session;
    void operator()(double s, std::span<double> out) const {
      Rk45Session& r = *session;
      const Dopri5& dopri5 = r.controlled_.stepper();  // holds the stages of the accepted step
      dopri5.calc_state(s, r.x_interp_, r.x_, r.dxdt_, r.t_, r.x_new_, r.dxdt_new_, r.t_new_);
      std::copy(r.x_interp_.begin(), r.x_interp_.end(), out.begin());
    }
  };

  // f at the start; the first step is estimated at the first advance, for its boundary.
  void start_at(double t0, std::span<const double> x0) {
    std::copy(x0.begin(), x0.end(), x_.begin());
    t_ = t0;
    auto rhs = counted_rhs(system(), stats_);
    rhs(x_, dxdt_, t_);
    first_step_pending_ = true;
  }
  void do_reset(double t, std::span<const double> x, Restart restart) override {
    restart_roots(t, x);
    start_at(t, x);
    // dt_ holds the step the controller proposed after the last accepted one.
    if (restart == Restart::kKeepStep && dt_ > 0.0) first_step_pending_ = false;
  }
  Advance::Outcome do_advance(double t_end) override;

  State atol_;
  ControlledDopri5 controlled_;
  State x_, dxdt_, x_new_, dxdt_new_, x_interp_;
  double t_ = 0.0, t_new_ = 0.0, dt_ = 0.0;  // s
  bool first_step_pending_ = true;
  DenseOutput dense_output_{this};
};

template <class State>
Advance::Outcome Rk45Session<State>::do_advance(double t_end) {
  const IntegratorOptions& opts = options();
  const StepInterpolant x_of_t(dense_output_);
  if (inside_step()) {  // stopped at a root inside the last step: its rest first
    if (resume_step(x_of_t)) return Advance::Outcome::kRoot;
    x_.swap(x_new_);
    dxdt_.swap(dxdt_new_);
    t_ = t_new_;
  }
  auto rhs = counted_rhs(system(), stats_);
  if (first_step_pending_ && t_ < t_end) {
    first_step_pending_ = false;
    const double horizon =
        opts.initial_time_scale > 0.0 ? std::min(opts.initial_time_scale, t_end - t_) : t_end - t_;
    dt_ = opts.h_initial > 0.0 ? opts.h_initial
                               : std::min(horizon, initial_step(rhs, t_, x_, dxdt_, horizon, atol_, opts.rtol));
  }
  while (t_ < t_end) {
    check_step(t_, t_end);
    for (;;) {
      if (opts.h_max > 0.0) dt_ = std::min(dt_, opts.h_max);
      // A remainder of a few ulps after this step would be a step the method cannot
      // take: such a step is stretched to t_end.
      const double tiny = std::max(1e-9 * dt_, 16.0 * std::numeric_limits<double>::epsilon() * std::abs(t_end));
      bool last_step = t_ + dt_ >= t_end - tiny;
      if (last_step && opts.h_max > 0.0 && t_end - t_ > opts.h_max) {
        dt_ = 0.5 * (t_end - t_);  // stretched beyond h_max: two steps instead
        last_step = false;
      } else if (last_step) {
        dt_ = t_end - t_;
      }
      if (!(dt_ > 0.0) || t_ + dt_ == t_ || dt_ < 4.0 * std::numeric_limits<double>::epsilon() * std::abs(t_)) {
        std::ostringstream message;
        message.precision(17);
        message << "rk45: STEP_SIZE_UNDERFLOW: dt = " << dt_ << " at t = " << t_ << " after " << stats_.rejected_steps
                << " rejected steps";
        throw IntegrationError(RunStatus::Code::kStepUnderflow, message.str(), t_, "STEP_SIZE_UNDERFLOW");
      }
      double t_try = t_;
      const auto outcome = controlled_.try_step(rhs, x_, dxdt_, t_try, x_new_, dxdt_new_, dt_);
      if (outcome == odeint::success) {
        t_new_ = last_step ? t_end : t_try;  // land exactly on t_end
        break;
      }
      ++stats_.rejected_steps;  // dt has been reduced by the step adjuster
    }
    if (accept_step(t_, t_new_, x_new_, x_of_t)) return Advance::Outcome::kRoot;
    x_.swap(x_new_);
    dxdt_.swap(dxdt_new_);
    t_ = t_new_;
  }
  stand_at(t_, x_);
  return Advance::Outcome::kReached;
}

class Rk45Integrator final : public Integrator {
 public:
  using Integrator::Integrator;
  std::string_view name() const override { return "rk45"; }

 private:
  std::unique_ptr<IntegratorSession> make_session(const OdeSystem& system, double t0,
                                                  std::span<const double> x0) const override {
    return make_rk45_session(system, options(), t0, x0);
  }
};

}  // namespace

std::unique_ptr<Integrator> make_rk45_integrator(const IntegratorOptions& options) {
  return std::make_unique<Rk45Integrator>(options);
}

std::unique_ptr<IntegratorSession> make_rk45_session(const OdeSystem& system, const IntegratorOptions& options,
                                                     double t0, std::span<const double> x0) {
  switch (system.dimension()) {
    case 16: return std::make_unique<Rk45Session<FixedState<16>>>(system, options, t0, x0);
    case 20: return std::make_unique<Rk45Session<FixedState<20>>>(system, options, t0, x0);
    case 22: return std::make_unique<Rk45Session<FixedState<22>>>(system, options, t0, x0);
    case 26: return std::make_unique<Rk45Session<FixedState<26>>>(system, options, t0, x0);
    default: break;
  }
  return std::make_unique<Rk45Session<DynamicState>>(system, options, t0, x0);
}

}  // namespace quadsim
