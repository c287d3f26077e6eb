// rk45: Dormand-Prince 5(4) (Dormand & Prince 1980; Hairer, Norsett, Wanner, Solving
// ODEs I, 2nd ed., Table II.5.2), FSAL, 6 RHS evaluations per step attempt, local
// extrapolation (the 5th-order solution is propagated). Error control by odeint's
// controlled_runge_kutta: a step is accepted when
//   max_i |err_i| / (atol_i + rtol * (|x_i| + dt * |dxdt_i|)) <= 1,
// outputs from the 4th-order continuous extension (HNW I, II.6, eq. 6.12) through
// runge_kutta_dopri5::calc_state.

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include <boost/numeric/odeint/stepper/controlled_runge_kutta.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>

#include "integrators/integrator.hpp"
#include "integrators/root_location.hpp"

namespace quadsim {
namespace {

namespace odeint = boost::numeric::odeint;
using State = std::vector<double>;
using Dopri5 = odeint::runge_kutta_dopri5<State>;

// odeint's default_error_checker (a_x = a_dxdt = 1) with one atol per component.
// controlled_runge_kutta takes the checker as its ErrorChecker template parameter and
// calls error(algebra, x_old, dxdt_old, x_err, dt), rejecting the step when the result
// exceeds 1 (boost/numeric/odeint/stepper/controlled_runge_kutta.hpp reference). This
// keeps the user's variables, where integrating y = x / w with w_i = atol_i / min(atol)
// and eps_abs = min(atol) would give the same test but round every state, output and
// root-function argument through the scaling. For equal atol_i the arithmetic, and so
// every step, is that of default_error_checker.
class PerComponentErrorChecker {
 public:
  using value_type = double;
  using algebra_type = Dopri5::algebra_type;
  using operations_type = Dopri5::operations_type;

  PerComponentErrorChecker(std::vector<double> atol, double rtol)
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
  std::vector<double> atol_;
  double rtol_;
};

using ErrorChecker = PerComponentErrorChecker;
using StepAdjuster = odeint::default_step_adjuster<double, double>;
using ControlledDopri5 = odeint::controlled_runge_kutta<Dopri5, ErrorChecker, StepAdjuster>;

// RMS norm of v_i / scale_i.
double scaled_rms(const State& v, const State& scale) {
  double sum = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) sum += (v[i] / scale[i]) * (v[i] / scale[i]);
  return v.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(v.size()));
}

// Starting step of HNW I, II.4 (the "hinit" of DOPRI5); costs one RHS evaluation.
// horizon (s): the length of the integration the step is estimated for.
template <class System>
double initial_step(System& rhs, double t0, const State& x0, const State& dxdt0, double horizon,
                    const State& atol, double rtol) {
  constexpr int kOrder = 5;
  State scale(x0.size());
  for (std::size_t i = 0; i < x0.size(); ++i) scale[i] = atol[i] + rtol * std::abs(x0[i]);
  const double d0 = scaled_rms(x0, scale);
  const double d1 = scaled_rms(dxdt0, scale);
  double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  h0 = std::min(h0, horizon);

  State x1(x0.size()), dxdt1(x0.size());
  for (std::size_t i = 0; i < x0.size(); ++i) x1[i] = x0[i] + h0 * dxdt0[i];  // explicit Euler
  rhs(x1, dxdt1, t0 + h0);
  for (std::size_t i = 0; i < x0.size(); ++i) dxdt1[i] -= dxdt0[i];
  const double d2 = scaled_rms(dxdt1, scale) / h0;  // estimate of |x''|

  const double d12 = std::max(d1, d2);
  const double h1 = d12 <= 1e-15 ? std::max(1e-6, h0 * 1e-3) : std::pow(0.01 / d12, 1.0 / kOrder);
  return std::min(100.0 * h0, h1);
}

class Rk45Integrator final : public Integrator {
 public:
  using Integrator::Integrator;
  std::string_view name() const override { return "rk45"; }

 private:
  void do_integrate(const OdeSystem& system, double t0, std::span<const double> x0, double t_end,
                    std::span<const double> output_times, IntegrationResult& result) const override;
};

void Rk45Integrator::do_integrate(const OdeSystem& system, double t0, std::span<const double> x0, double t_end,
                       std::span<const double> output_times, IntegrationResult& result) const {
  const IntegratorOptions& opts = options();
  AcceptedStepHandler handler(name(), system, opts, t0, x0, output_times, result);

  auto rhs = counted_rhs(system, result.stats);

  const std::size_t n = x0.size();
  const State atol = opts.atol_vector.empty() ? State(n, opts.atol) : opts.atol_vector;
  ControlledDopri5 controlled(ErrorChecker(atol, opts.rtol), StepAdjuster(opts.h_max));
  State x(x0.begin(), x0.end()), dxdt(n), x_new(n), dxdt_new(n), x_interp(n);
  rhs(x, dxdt, t0);

  double t = t0;
  const double horizon =
      opts.initial_time_scale > 0.0 ? std::min(opts.initial_time_scale, t_end - t0) : t_end - t0;
  double dt = opts.h_initial > 0.0
                  ? opts.h_initial
                  : std::min(horizon, initial_step(rhs, t0, x, dxdt, horizon, atol, opts.rtol));
  handler.run([&] {
    while (t < t_end) {
      handler.check_step_budget(t, t_end);
      double t_new = 0.0;
      for (;;) {
        if (opts.h_max > 0.0) dt = std::min(dt, opts.h_max);
        // A remainder of a few ulps after this step would be a step the method cannot
        // take: such a step is stretched to t_end.
        const double tiny = std::max(1e-9 * dt, 16.0 * std::numeric_limits<double>::epsilon() * std::abs(t_end));
        bool last_step = t + dt >= t_end - tiny;
        if (last_step && opts.h_max > 0.0 && t_end - t > opts.h_max) {
          dt = 0.5 * (t_end - t);  // stretched beyond h_max: two steps instead
          last_step = false;
        } else if (last_step) {
          dt = t_end - t;
        }
        if (!(dt > 0.0) || t + dt == t ||
            dt < 4.0 * std::numeric_limits<double>::epsilon() * std::abs(t)) {
          std::ostringstream message;
          message.precision(17);
          message << "rk45: STEP_SIZE_UNDERFLOW: dt = " << dt << " at t = " << t
                  << " after " << result.stats.rejected_steps << " rejected steps";
          throw IntegrationError(RunStatus::Code::kStepUnderflow, message.str(), t, "STEP_SIZE_UNDERFLOW");
        }
        double t_try = t;
        const auto outcome = controlled.try_step(rhs, x, dxdt, t_try, x_new, dxdt_new, dt);
        if (outcome == odeint::success) {
          t_new = last_step ? t_end : t_try;  // land exactly on t_end
          break;
        }
        ++result.stats.rejected_steps;  // dt has been reduced by the step adjuster
      }

      const Dopri5& dopri5 = controlled.stepper();  // holds the stages of the accepted step
      const auto dense_output = [&](double s, std::span<double> out) {
        dopri5.calc_state(s, x_interp, x, dxdt, t, x_new, dxdt_new, t_new);
        std::copy(x_interp.begin(), x_interp.end(), out.begin());
      };
      if (handler.on_accepted_step(t, t_new, x_new, dense_output)) return;  // at a root
      x.swap(x_new);
      dxdt.swap(dxdt_new);
      t = t_new;
    }
    handler.finish(t_end, x);
  });
}

}  // namespace

std::unique_ptr<Integrator> make_rk45_integrator(const IntegratorOptions& options) {
  return std::make_unique<Rk45Integrator>(options);
}

}  // namespace quadsim
