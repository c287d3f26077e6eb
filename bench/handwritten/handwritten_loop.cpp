// The paper scenario's closed loop by hand (docs/model.md §2-§6), and its integration
// with the three integrators the engine's speed targets name.

#include "quadsim/bench/handwritten/handwritten_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <boost/numeric/odeint/stepper/controlled_runge_kutta.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_newton.h>

namespace handwritten {
namespace {

// ---- Vehicle, docs/model.md §2 (Bouadi et al. 2007) ------------------------------------
constexpr double m = 0.486;                                   // mass (kg)
constexpr double g = 9.81;                                    // gravity (m/s^2)
constexpr double l = 0.25;                                    // arm length (m)
constexpr double Jx = 3.8278e-3, Jy = 3.8288e-3, Jz = 7.6566e-3;  // inertias (kg m^2)
constexpr double Jr = 2.8385e-5;                              // rotor inertia (kg m^2)
constexpr double Kp = 2.9842e-5;                              // thrust factor (N s^2)
constexpr double Kd = 3.2320e-7;                              // drag factor (N m s^2)
constexpr double Kax = 5.5670e-4, Kay = 5.5670e-4, Kaz = 6.3540e-4;  // N m s^2
constexpr double Kdx = 5.5670e-4, Kdy = 5.5670e-4, Kdz = 6.3540e-4;  // N s/m

constexpr double a1 = (Jy - Jz) / Jx, a2 = -Kax / Jx, a3 = -Jr / Jx;
constexpr double a4 = (Jz - Jx) / Jy, a5 = -Kay / Jy, a6 = Jr / Jy;  // a6 sign: §2
constexpr double a7 = (Jx - Jy) / Jz, a8 = -Kaz / Jz;
constexpr double a9 = -Kdx / m, a10 = -Kdy / m, a11 = -Kdz / m;
constexpr double b1 = l / Jx, b2 = l / Jy, b3 = 1.0 / Jz;

// ---- Controller, docs/model.md §4 (channel order phi, theta, psi, x, y, z) -------------
constexpr std::array<double, 6> c = {10, 10, 10, 2, 2, 2};  // surface slopes (1/s)
constexpr std::array<double, 6> k = {10, 10, 10, 2, 2, 2};  // linear gains (1/s)
constexpr double q0 = 2.0;                                  // nominal reaching gain
constexpr double epsilon = 0.01;                            // tanh boundary layer
constexpr double wn = 20.0, zeta = 1.0;                     // command filter
constexpr double cos_tilt_floor = 0.1;
constexpr double thrust_floor = 0.1 * m * g;                // N
const double sin_tilt_max = std::sin(35.0 * std::numbers::pi / 180.0);  // tilt_max = 35 deg

// ---- Reference and disturbance, docs/model.md §5 ---------------------------------------
constexpr double R = 1.0, w = 1.0, v_z = 0.1;  // helix (m, rad/s, m/s); psi_d = 0
constexpr double A_d = 2.0;                     // d = A_d sin(w t): w_d = w = 1 rad/s

struct Channel {
  double S, w;
};
// S = v - p_d_dot - c e, w = -q0 tanh(S/eps) - k S + p_d_ddot + c e_dot (§4).
inline Channel channel(int j, double p, double v, double pd, double pd_dot, double pd_ddot) {
  const double e = pd - p, e_dot = pd_dot - v;
  const double S = v - pd_dot - c[j] * e;
  return {S, -q0 * std::tanh(S / epsilon) - k[j] * S + pd_ddot + c[j] * e_dot};
}

// One evaluation of the closed loop, in the order of docs/model.md §4.5. Writes dxdt
// unless null, the sample's signals unless null.
inline void evaluate(double t, const double* x, double* dxdt, Signals* out) {
  const double phi = x[0], p = x[1], theta = x[2], q = x[3], psi = x[4], r = x[5];
  const double X = x[6], Xd = x[7], Y = x[8], Yd = x[9], Z = x[10], Zd = x[11];
  const double phi_f = x[12], phi_f_dot = x[13], theta_f = x[14], theta_f_dot = x[15];

  const double st = std::sin(w * t), ct = std::cos(w * t);  // reference and disturbance
  const double xd = R * st, xd_dot = R * w * ct, xd_ddot = -R * w * w * st;
  const double yd = R * ct, yd_dot = -R * w * st, yd_ddot = -R * w * w * ct;
  const double zd = v_z * t, zd_dot = v_z;
  const double d = A_d * st;

  const double sphi = std::sin(phi), cphi = std::cos(phi);
  const double sth = std::sin(theta), cth = std::cos(theta);

  // 1. altitude -> U1
  const Channel cz = channel(5, Z, Zd, zd, zd_dot, 0.0);
  const double cc = std::max(cphi * cth, cos_tilt_floor);
  const double U1 = std::max(m / cc * (cz.w - a11 * Zd + g), 0.0);
  // 2. x, y -> Ux, Uy (thrust floored)
  const double U1f = std::max(U1, thrust_floor);
  const Channel cx = channel(3, X, Xd, xd, xd_dot, xd_ddot);
  const Channel cy = channel(4, Y, Yd, yd, yd_dot, yd_ddot);
  const double Ux = m / U1f * (cx.w - a9 * Xd);
  const double Uy = m / U1f * (cy.w - a10 * Yd);
  // 3. attitude command (psi_d = 0: s(psi_d) = 0, c(psi_d) = 1) and filter
  const double sphi_r = std::clamp(-Uy, -sin_tilt_max, sin_tilt_max);
  const double phi_r = std::asin(sphi_r);
  const double theta_r = std::asin(std::clamp(Ux / std::sqrt(1.0 - sphi_r * sphi_r), -sin_tilt_max, sin_tilt_max));
  const double phi_f_ddot = wn * wn * (phi_r - phi_f) - 2.0 * zeta * wn * phi_f_dot;
  const double theta_f_ddot = wn * wn * (theta_r - theta_f) - 2.0 * zeta * wn * theta_f_dot;
  // 4. yaw -> U4
  const Channel cyaw = channel(2, psi, r, 0.0, 0.0, 0.0);
  const double U4 = (cyaw.w - a7 * p * q - a8 * (r * r)) / b3;
  // 5. rotor residual estimate from U1 and U4 (U2 = U3 = 0)
  const double u1 = U1 / (4.0 * Kp), u4 = U4 / (4.0 * Kd);
  const double Om_hat = 2.0 * (std::sqrt(std::max(u1 + u4, 0.0)) - std::sqrt(std::max(u1 - u4, 0.0)));
  // 6. roll, pitch -> U2, U3
  const Channel cphi_ch = channel(0, phi, p, phi_f, phi_f_dot, phi_f_ddot);
  const Channel cth_ch = channel(1, theta, q, theta_f, theta_f_dot, theta_f_ddot);
  const double U2 = (cphi_ch.w - a1 * q * r - a2 * (p * p) - a3 * Om_hat * q) / b1;
  const double U3 = (cth_ch.w - a4 * p * r - a5 * (q * q) - a6 * Om_hat * p) / b2;

  if (out != nullptr) {
    *out = {U1,      U2,     U3,     U4,                                              // applied U
            cphi_ch.S, cth_ch.S, cyaw.S, cx.S, cy.S, cz.S,                            // S_j
            q0,      q0,     q0,     q0, q0, q0,                                      // q_j
            phi_f,   theta_f, 0.0,   xd, yd, zd};                                     // reference
  }
  if (dxdt == nullptr) return;

  // Ideal actuator (§3.2, §3.4): U as commanded, Om from the rotor speeds it asks.
  const double u2 = U2 / (2.0 * Kp), u3 = U3 / (2.0 * Kp);
  const double Om = std::sqrt(std::max(u1 - u2 + u4, 0.0)) - std::sqrt(std::max(u1 - u3 - u4, 0.0)) +
                    std::sqrt(std::max(u1 + u2 + u4, 0.0)) - std::sqrt(std::max(u1 + u3 - u4, 0.0));
  const double spsi = std::sin(psi), cpsi = std::cos(psi);

  // Plant (§3.1), squared friction F(v) = v^2.
  dxdt[0] = p;
  dxdt[1] = a1 * q * r + a2 * (p * p) + a3 * Om * q + b1 * U2 + d;
  dxdt[2] = q;
  dxdt[3] = a4 * p * r + a5 * (q * q) + a6 * Om * p + b2 * U3 + d;
  dxdt[4] = r;
  dxdt[5] = a7 * p * q + a8 * (r * r) + b3 * U4 + d;
  dxdt[6] = Xd;
  dxdt[7] = a9 * Xd + (cphi * sth * cpsi + sphi * spsi) * U1 / m + d;
  dxdt[8] = Yd;
  dxdt[9] = a10 * Yd + (cphi * sth * spsi - sphi * cpsi) * U1 / m + d;
  dxdt[10] = Zd;
  dxdt[11] = a11 * Zd + cphi * cth * U1 / m - g + d;
  // Command filter (§4.1).
  dxdt[12] = phi_f_dot;
  dxdt[13] = phi_f_ddot;
  dxdt[14] = theta_f_dot;
  dxdt[15] = theta_f_ddot;
}

// The output grid of docs/model.md §9 for [0, kTFinal].
std::vector<double> output_grid() {
  const auto last = static_cast<long>(std::floor(kTFinal / kOutputDt + 1e-9));
  std::vector<double> grid;
  grid.reserve(static_cast<std::size_t>(last) + 2);
  for (long i = 0; i <= last; ++i) grid.push_back(std::min(static_cast<double>(i) * kOutputDt, kTFinal));
  if (kTFinal - grid.back() > 1e-9 * kOutputDt) grid.push_back(kTFinal);
  return grid;
}

// A run's records, filled sample by sample.
class Recorder {
 public:
  Recorder() : grid_(output_grid()) {
    run_.t.reserve(grid_.size());
    run_.state.reserve(grid_.size());
    run_.signal.reserve(grid_.size());
  }
  bool pending() const { return next_ < grid_.size(); }
  double next_time() const { return grid_[next_]; }
  void record(const State& x) {
    const double t = grid_[next_++];
    Signals s;
    evaluate(t, x.data(), nullptr, &s);
    run_.t.push_back(t);
    run_.state.push_back(x);
    run_.signal.push_back(s);
  }
  Run& run() { return run_; }

 private:
  std::vector<double> grid_;
  std::size_t next_ = 0;
  Run run_;
};

namespace odeint = boost::numeric::odeint;

// Starting step of Hairer, Norsett & Wanner, Solving ODEs I, II.4, for order 5 and the
// scale atol + rtol |x0|; one RHS evaluation.
template <class System>
double starting_step(System& f, double t0, const State& x0, const State& f0, double horizon, double rtol,
                     double atol) {
  const auto rms = [&](const State& v) {
    double sum = 0.0;
    for (std::size_t i = 0; i < kStateSize; ++i) {
      const double s = v[i] / (atol + rtol * std::abs(x0[i]));
      sum += s * s;
    }
    return std::sqrt(sum / kStateSize);
  };
  const double d0 = rms(x0), d1 = rms(f0);
  const double h0 = std::min((d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1, horizon);
  State x1, f1;
  for (std::size_t i = 0; i < kStateSize; ++i) x1[i] = x0[i] + h0 * f0[i];
  f(x1, f1, t0 + h0);
  for (std::size_t i = 0; i < kStateSize; ++i) f1[i] -= f0[i];
  const double d2 = rms(f1) / h0;
  const double d12 = std::max(d1, d2);
  const double h1 = d12 <= 1e-15 ? std::max(1e-6, h0 * 1e-3) : std::pow(0.01 / d12, 1.0 / 5.0);
  return std::min(100.0 * h0, h1);
}

}  // namespace

void rhs(double t, const State& x, State& dxdt) { evaluate(t, x.data(), dxdt.data(), nullptr); }
void signals(double t, const State& x, Signals& out) { evaluate(t, x.data(), nullptr, &out); }

Run run_rk45(double rtol, double atol) {
  using Dopri5 = odeint::runge_kutta_dopri5<State>;
  using Checker = odeint::default_error_checker<double, Dopri5::algebra_type, Dopri5::operations_type>;
  using Controlled = odeint::controlled_runge_kutta<Dopri5, Checker>;
  Recorder rec;
  long evals = 0;
  const auto f = [&evals](const State& x, State& dxdt, double t) {
    ++evals;
    evaluate(t, x.data(), dxdt.data(), nullptr);
  };
  Controlled controlled{Checker(atol, rtol)};
  State x{}, dxdt{}, x_new{}, dxdt_new{}, x_out{};
  double t = 0.0;
  f(x, dxdt, t);
  rec.record(x);
  double dt = std::min(kTFinal, starting_step(f, t, x, dxdt, kTFinal, rtol, atol));
  long steps = 0;
  while (t < kTFinal) {
    double t_new = 0.0;
    for (;;) {
      const bool last = t + dt >= kTFinal;
      if (last) dt = kTFinal - t;
      if (!(dt > 0.0) || t + dt == t) throw std::runtime_error("rk45: step size underflow");
      double t_try = t;
      if (controlled.try_step(f, x, dxdt, t_try, x_new, dxdt_new, dt) == odeint::success) {
        t_new = last ? kTFinal : t_try;
        break;
      }
    }
    ++steps;
    while (rec.pending() && rec.next_time() <= t_new) {
      const double t_out = rec.next_time();
      if (t_out == t_new) {
        rec.record(x_new);
      } else {
        controlled.stepper().calc_state(t_out, x_out, x, dxdt, t, x_new, dxdt_new, t_new);
        rec.record(x_out);
      }
    }
    x = x_new;
    dxdt = dxdt_new;
    t = t_new;
  }
  rec.run().steps = steps;
  rec.run().rhs_evals = evals;
  return std::move(rec.run());
}

Run run_rk4(double h) {
  Recorder rec;
  long evals = 0;
  const auto f = [&evals](const State& x, State& dxdt, double t) {
    ++evals;
    evaluate(t, x.data(), dxdt.data(), nullptr);
  };
  odeint::runge_kutta4<State> stepper;
  State x{}, dxdt{}, x_new{}, dxdt_new{}, x_out{};
  double t = 0.0;
  f(x, dxdt, t);
  rec.record(x);
  long steps = 0;
  for (long i = 1; t < kTFinal; ++i) {
    double t_new = static_cast<double>(i) * h;  // grid i h; a remainder below 1e-9 h joins the last step
    if (t_new >= kTFinal - 1e-9 * h) t_new = kTFinal;
    const double dt = t_new - t;
    stepper.do_step(f, x, dxdt, t, x_new, dt);
    f(x_new, dxdt_new, t_new);
    ++steps;
    while (rec.pending() && rec.next_time() <= t_new) {
      // Cubic Hermite on [t, t_new] from x, dxdt, x_new, dxdt_new.
      const double s = (rec.next_time() - t) / dt, s2 = s * s, s3 = s2 * s;
      const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
      for (std::size_t j = 0; j < kStateSize; ++j)
        x_out[j] = h00 * x[j] + h10 * dt * dxdt[j] + h01 * x_new[j] + h11 * dt * dxdt_new[j];
      rec.record(x_out);
    }
    x = x_new;
    dxdt = dxdt_new;
    t = t_new;
  }
  rec.run().steps = steps;
  rec.run().rhs_evals = evals;
  return std::move(rec.run());
}

namespace {

void check(int flag, const char* call) {
  if (flag < 0) throw std::runtime_error(std::string("cvode_bdf: ") + call + " failed, flag " + std::to_string(flag));
}

int cvode_rhs(realtype t, N_Vector y, N_Vector ydot, void* user_data) {
  ++*static_cast<long*>(user_data);
  evaluate(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), nullptr);
  return 0;
}

// The SUNDIALS objects of one integration, freed in reverse order of creation.
struct Cvode {
  SUNContext context = nullptr;
  N_Vector y = nullptr, y_out = nullptr;
  SUNMatrix matrix = nullptr;
  SUNLinearSolver linear_solver = nullptr;
  SUNNonlinearSolver newton = nullptr;
  void* mem = nullptr;
  ~Cvode() {
    CVodeFree(&mem);
    if (newton) SUNNonlinSolFree(newton);
    if (linear_solver) SUNLinSolFree(linear_solver);
    if (matrix) SUNMatDestroy(matrix);
    if (y_out) N_VDestroy(y_out);
    if (y) N_VDestroy(y);
    if (context) SUNContext_Free(&context);
  }
};

}  // namespace

Run run_cvode_bdf(double rtol, double atol) {
  Recorder rec;
  long evals = 0;
  Cvode cv;
  check(SUNContext_Create(nullptr, &cv.context), "SUNContext_Create");
  constexpr auto n = static_cast<sunindextype>(kStateSize);
  cv.y = N_VNew_Serial(n, cv.context);
  cv.y_out = N_VNew_Serial(n, cv.context);
  if (cv.y == nullptr || cv.y_out == nullptr) throw std::runtime_error("cvode_bdf: N_VNew_Serial failed");
  N_VConst(0.0, cv.y);  // the paper scenario starts at rest, filter at zero
  cv.mem = CVodeCreate(CV_BDF, cv.context);
  if (cv.mem == nullptr) throw std::runtime_error("cvode_bdf: CVodeCreate failed");
  check(CVodeInit(cv.mem, cvode_rhs, 0.0, cv.y), "CVodeInit");
  check(CVodeSetUserData(cv.mem, &evals), "CVodeSetUserData");
  check(CVodeSStolerances(cv.mem, rtol, atol), "CVodeSStolerances");
  cv.matrix = SUNDenseMatrix(n, n, cv.context);
  cv.linear_solver = SUNLinSol_Dense(cv.y, cv.matrix, cv.context);
  check(CVodeSetLinearSolver(cv.mem, cv.linear_solver, cv.matrix), "CVodeSetLinearSolver");
  cv.newton = SUNNonlinSol_Newton(cv.y, cv.context);
  check(CVodeSetNonlinearSolver(cv.mem, cv.newton), "CVodeSetNonlinearSolver");
  check(CVodeSetMaxNumSteps(cv.mem, std::numeric_limits<long>::max()), "CVodeSetMaxNumSteps");
  check(CVodeSetStopTime(cv.mem, kTFinal), "CVodeSetStopTime");

  State x{};
  rec.record(x);
  for (;;) {
    realtype t = 0.0;
    const int flag = CVode(cv.mem, kTFinal, cv.y, &t, CV_ONE_STEP);  // tout: the initial-step scale
    check(flag, "CVode");
    const double* y = N_VGetArrayPointer(cv.y);
    while (rec.pending() && rec.next_time() <= t) {
      const double t_out = rec.next_time();
      if (t_out == t) {
        std::copy(y, y + kStateSize, x.begin());
      } else {
        check(CVodeGetDky(cv.mem, t_out, 0, cv.y_out), "CVodeGetDky");
        const double* yo = N_VGetArrayPointer(cv.y_out);
        std::copy(yo, yo + kStateSize, x.begin());
      }
      rec.record(x);
    }
    if (flag == CV_TSTOP_RETURN || t >= kTFinal) break;
  }
  long steps = 0;
  check(CVodeGetNumSteps(cv.mem, &steps), "CVodeGetNumSteps");
  rec.run().steps = steps;
  rec.run().rhs_evals = evals;
  return std::move(rec.run());
}

}  // namespace handwritten
