// rk4: the classical 4th-order Runge-Kutta method (Kutta 1901; HNW I, Table II.1.2),
// fixed step h, the last step shortened to end exactly at t_end. Butcher tableau
//   0   |
//   1/2 | 1/2
//   1/2 | 0    1/2
//   1   | 0    0    1
//   ----+-------------------
//       | 1/6  1/3  1/3  1/6
// 4 RHS evaluations per step: k1 is f at the end of the previous step, which together
// with x_a, x_b, f_b gives the cubic Hermite interpolant used for outputs and roots.

#include <algorithm>
#include <cmath>
#include <vector>

#include "integrators/integrator.hpp"
#include "integrators/root_location.hpp"

namespace quadsim {
namespace {

using State = std::vector<double>;

class Rk4Integrator final : public Integrator {
 public:
  using Integrator::Integrator;
  std::string_view name() const override { return "rk4"; }

 private:
  void do_integrate(const OdeSystem& system, double t0, std::span<const double> x0, double t_end,
                    std::span<const double> output_times, IntegrationResult& result) const override;
};

void Rk4Integrator::do_integrate(const OdeSystem& system, double t0, std::span<const double> x0, double t_end,
                       std::span<const double> output_times, IntegrationResult& result) const {
  const IntegratorOptions& opts = options();
  AcceptedStepHandler handler(name(), system, opts, t0, x0, output_times, result);

  auto rhs = counted_rhs(system, result.stats);

  const std::size_t n = x0.size();
  State x(x0.begin(), x0.end()), dxdt(n), x_new(n), dxdt_new(n), x_stage(n), k2(n), k3(n), k4(n);
  rhs(x, dxdt, t0);
  double t = t0;

  // One step of the tableau above, k1 = dxdt. The stage weights are a_ij dt and the
  // stage times t + c_i dt, and each sum runs in the tableau's order, as Boost.Odeint's
  // generic runge_kutta4 computes them, so the steps are the same to the last bit.
  const auto step = [&](double dt) {
    const double half = 0.5 * dt;  // a21 = a32 = c2 = c3 = 1/2
    const double t_half = t + half;
    for (std::size_t i = 0; i < n; ++i) x_stage[i] = x[i] + half * dxdt[i];
    rhs(x_stage, k2, t_half);
    for (std::size_t i = 0; i < n; ++i) x_stage[i] = x[i] + half * k2[i];
    rhs(x_stage, k3, t_half);
    for (std::size_t i = 0; i < n; ++i) x_stage[i] = x[i] + dt * k3[i];  // a43 = c4 = 1
    rhs(x_stage, k4, t + dt);
    const double sixth = (1.0 / 6.0) * dt, third = (1.0 / 3.0) * dt;  // b = 1/6, 1/3, 1/3, 1/6
    for (std::size_t i = 0; i < n; ++i)
      x_new[i] = x[i] + sixth * dxdt[i] + third * k2[i] + third * k3[i] + sixth * k4[i];
  };

  const double h = opts.h;
  handler.run([&] {
    for (long k = 1; t < t_end; ++k) {
      handler.check_step_budget(t, t_end);
      // Grid t0 + k h (no accumulated round-off); a remainder below 1e-9 h is merged into
      // the last step instead of becoming a step of its own.
      double t_new = t0 + static_cast<double>(k) * h;
      if (t_new >= t_end - 1e-9 * h) t_new = t_end;
      const double dt = t_new - t;

      step(dt);
      rhs(x_new, dxdt_new, t_new);

      // Cubic Hermite on [t, t_new] with s = (tau - t) / dt:
      //   x(s) = h00 x_a + h10 dt f_a + h01 x_b + h11 dt f_b,
      //   h00 = 2s^3 - 3s^2 + 1, h10 = s^3 - 2s^2 + s, h01 = -2s^3 + 3s^2, h11 = s^3 - s^2.
      const auto hermite = [&](double tau, std::span<double> out) {
        const double s = (tau - t) / dt;
        const double s2 = s * s, s3 = s2 * s;
        const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s;
        const double h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
        for (std::size_t i = 0; i < n; ++i) {
          out[i] = h00 * x[i] + h10 * dt * dxdt[i] + h01 * x_new[i] + h11 * dt * dxdt_new[i];
        }
      };
      if (handler.on_accepted_step(t, t_new, x_new, hermite)) return;  // at a root
      x.swap(x_new);
      dxdt.swap(dxdt_new);
      t = t_new;
    }
    handler.finish(t_end, x);
  });
}

}  // namespace

std::unique_ptr<Integrator> make_rk4_integrator(const IntegratorOptions& options) {
  return std::make_unique<Rk4Integrator>(options);
}

}  // namespace quadsim
