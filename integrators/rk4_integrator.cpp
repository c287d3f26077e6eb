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

#include "quadsim/integrators/integrator.hpp"
#include "quadsim/integrators/root_location.hpp"

namespace quadsim {
namespace {

using State = std::vector<double>;

// The stepping session: steps on the grid t0 + k h from its (re)start t0.
class Rk4Session final : public ExplicitStepSession {
 public:
  Rk4Session(const OdeSystem& system, const IntegratorOptions& options, double t0, std::span<const double> x0)
      : ExplicitStepSession("rk4", system, options, t0, x0),
        n_(x0.size()), x_(n_), dxdt_(n_), x_new_(n_), dxdt_new_(n_), x_stage_(n_), k2_(n_), k3_(n_), k4_(n_) {
    start_at(t0, x0);
  }

 private:
  // Cubic Hermite on [t_, t_new_] with s = (tau - t_) / dt:
  //   x(s) = h00 x_a + h10 dt f_a + h01 x_b + h11 dt f_b,
  //   h00 = 2s^3 - 3s^2 + 1, h10 = s^3 - 2s^2 + s, h01 = -2s^3 + 3s^2, h11 = s^3 - s^2.
  struct Hermite {
    Rk4Session* session;
    void operator()(double tau, std::span<double> out) const {
      const Rk4Session& r = *session;
      const double dt = r.t_new_ - r.t_;
      const double s = (tau - r.t_) / dt;
      const double s2 = s * s, s3 = s2 * s;
      const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s;
      const double h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
      for (std::size_t i = 0; i < r.n_; ++i) {
        out[i] = h00 * r.x_[i] + h10 * dt * r.dxdt_[i] + h01 * r.x_new_[i] + h11 * dt * r.dxdt_new_[i];
      }
    }
  };

  void start_at(double t0, std::span<const double> x0) {
    std::copy(x0.begin(), x0.end(), x_.begin());
    t_ = t0;
    t_grid_ = t0;
    k_ = 1;
    auto rhs = counted_rhs(system(), stats_);
    rhs(x_, dxdt_, t_);
  }
  void do_reset(double t, std::span<const double> x, Restart /*restart: the step is h*/) override {
    restart_roots(t, x);
    start_at(t, x);
  }
  Advance::Outcome do_advance(double t_end) override;

  // One step of the tableau above, k1 = dxdt_. The stage weights are a_ij dt and the
  // stage times t + c_i dt, and each sum runs in the tableau's order, as Boost.Odeint's
  // generic runge_kutta4 computes them, so that the steps are the same to the last bit.
  template <class Rhs>
  void step(Rhs& rhs, double dt) {
    const std::size_t n = n_;
    const double half = 0.5 * dt;  // a21 = a32 = c2 = c3 = 1/2
    const double t_half = t_ + half;
    for (std::size_t i = 0; i < n; ++i) x_stage_[i] = x_[i] + half * dxdt_[i];
    rhs(x_stage_, k2_, t_half);
    for (std::size_t i = 0; i < n; ++i) x_stage_[i] = x_[i] + half * k2_[i];
    rhs(x_stage_, k3_, t_half);
    for (std::size_t i = 0; i < n; ++i) x_stage_[i] = x_[i] + dt * k3_[i];  // a43 = c4 = 1
    rhs(x_stage_, k4_, t_ + dt);
    const double sixth = (1.0 / 6.0) * dt, third = (1.0 / 3.0) * dt;  // b = 1/6, 1/3, 1/3, 1/6
    for (std::size_t i = 0; i < n; ++i)
      x_new_[i] = x_[i] + sixth * dxdt_[i] + third * k2_[i] + third * k3_[i] + sixth * k4_[i];
  }

  std::size_t n_;
  State x_, dxdt_, x_new_, dxdt_new_, x_stage_, k2_, k3_, k4_;
  double t_ = 0.0, t_new_ = 0.0;  // s
  double t_grid_ = 0.0;           // s: the grid's origin, the last (re)start
  long k_ = 1;                    // the next step ends at t_grid_ + k_ h
  Hermite hermite_{this};
};

Advance::Outcome Rk4Session::do_advance(double t_end) {
  const StepInterpolant x_of_t(hermite_);
  if (inside_step()) {  // stopped at a root inside the last step: its rest first
    if (resume_step(x_of_t)) return Advance::Outcome::kRoot;
    x_.swap(x_new_);
    dxdt_.swap(dxdt_new_);
    t_ = t_new_;
  }
  auto rhs = counted_rhs(system(), stats_);
  const double h = options().h;
  while (t_ < t_end) {
    check_step(t_, t_end);
    // Grid t0 + k h (no accumulated round-off); a remainder below 1e-9 h is merged into
    // the last step instead of becoming a step of its own.
    // A boundary between two grid points ends a shorter step there; the grid goes on
    // from the same point at the next advance.
    const double grid = t_grid_ + static_cast<double>(k_) * h;
    t_new_ = grid >= t_end - 1e-9 * h ? t_end : grid;
    if (grid <= t_end + 1e-9 * h) ++k_;
    step(rhs, t_new_ - t_);
    rhs(x_new_, dxdt_new_, t_new_);
    if (accept_step(t_, t_new_, x_new_, x_of_t)) return Advance::Outcome::kRoot;
    x_.swap(x_new_);
    dxdt_.swap(dxdt_new_);
    t_ = t_new_;
  }
  stand_at(t_, x_);
  return Advance::Outcome::kReached;
}

class Rk4Integrator final : public Integrator {
 public:
  using Integrator::Integrator;
  std::string_view name() const override { return "rk4"; }

 private:
  std::unique_ptr<IntegratorSession> make_session(const OdeSystem& system, double t0,
                                                  std::span<const double> x0) const override {
    return std::make_unique<Rk4Session>(system, options(), t0, x0);
  }
};

}  // namespace

std::unique_ptr<Integrator> make_rk4_integrator(const IntegratorOptions& options) {
  return std::make_unique<Rk4Integrator>(options);
}

std::unique_ptr<IntegratorSession> make_rk4_session(const OdeSystem& system, const IntegratorOptions& options,
                                                    double t0, std::span<const double> x0) {
  return std::make_unique<Rk4Session>(system, options, t0, x0);
}

}  // namespace quadsim
