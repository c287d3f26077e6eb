#include "quadsim/engine/switched/second_order.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

#include "quadsim/engine/switched/warm_steps.hpp"

namespace quadsim {

namespace {

// The unknowns of a mode with channels on their second-order sets, z_j per sliding
// channel: u_j (in place of v_j) for one on its set, sw_j for a first-order one. The
// residuals are S_dot_j of every sliding channel (docs/event_mode.md §10).
class OnSetResidual {
 public:
  OnSetResidual(const SwitchedSystem& sys, const SwitchMode& mode, const std::vector<int>& idx,
                std::span<const double> sw, long& evals)
      : sys_(sys), idx_(idx), evals_(evals), sw_(sw.begin(), sw.end()) {
    const std::size_t m = sys.surface_count();
    on_set_ = mode.second_order;
    on_set_.resize(m, false);
    rates_.resize(m);
    f_.resize(sys.dimension());
    for (const int j : idx)
      if (on_set_[j]) sw_[j] = 0.0;  // its gain is 0 there, and v_j_dot is set apart
  }
  bool on_set(int j) const { return on_set_[j]; }
  // S_dot of the sliding channels into r, at (t, x) with z applied; f stays in f().
  void at(double t, std::span<const double> x, const std::vector<double>& z, double* r) {
    xs_.assign(x.begin(), x.end());
    for (const int j : idx_) {
      if (on_set_[j])
        xs_[sys_.integral_state(j)] = z[j];
      else
        sw_[j] = z[j];
    }
    sys_.rhs_on_set(t, xs_, sw_, on_set_, f_);
    sys_.surface_rates(t, xs_, f_, rates_);
    ++evals_;
    for (std::size_t k = 0; k < idx_.size(); ++k) r[k] = rates_[idx_[k]];
  }
  const std::vector<double>& f() const { return f_; }

 private:
  const SwitchedSystem& sys_;
  const std::vector<int>& idx_;
  long& evals_;
  std::vector<double> sw_, rates_, f_, xs_;
  std::vector<bool> on_set_;
};

// The integrator's tolerance on component i at x: rtol |x_i| + atol_i.
double weight_of(const SwitchingOptions& opt, std::span<const double> x, std::size_t i) {
  return opt.rtol * std::abs(x[i]) + (opt.atol.size() == x.size() ? opt.atol[i] : opt.atol.front());
}

}  // namespace

bool solve_mode_values(const SwitchedSystem& sys, double t, std::span<const double> x, const SwitchMode& mode,
                       std::vector<double>& sw, const SwitchingOptions& opt, long& evals, std::span<double> dxdt,
                       EquivalentValueWarmStart* warm, std::vector<double>* authority,
                       std::vector<double>* held) {
  if (authority != nullptr) authority->assign(sys.surface_count(), 0.0);
  if (!mode.any_second_order() && (authority == nullptr || !mode.any_sliding()))
    return solve_equivalent_values(sys, t, x, mode.sliding, sw, opt.sliding_rate_tol, evals, dxdt, warm);
  std::vector<int> idx;
  for (std::size_t j = 0; j < mode.sliding.size(); ++j)
    if (mode.sliding[j]) idx.push_back(static_cast<int>(j));
  if (idx.empty()) return true;
  const int n = static_cast<int>(idx.size());
  OnSetResidual residual(sys, mode, idx, sw, evals);
  // z: sw for the first-order channels, v_j (the integral, close to u_j) to start the others.
  std::vector<double> z = sw;
  for (const int j : idx)
    if (residual.on_set(j)) z[j] = x[sys.integral_state(j)];
  const auto eval = [&](double* r) { residual.at(t, x, z, r); };

  bool converged = false;
  Eigen::MatrixXd H(n, n);  // the inverse of dS_dot/dz
  const std::vector<double> start = z;
  if (warm != nullptr && warm->channels == idx && authority == nullptr) {
    converged = detail::warm_steps(n, t, idx, z, opt.sliding_rate_tol, *warm, eval);
    if (converged)
      H = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(warm->inverse.data(),
                                                                                                 n, n);
    else
      z = start;
  }
  if (!converged) {
    // S_dot is affine in v_j where f is (super-twisting: v_j enters the control it adds to)
    // and in a first-order channel's sw_j: Newton with unit secants, rebuilt with small
    // ones where it stalls.
    Eigen::VectorXd r(n), rk(n);
    Eigen::MatrixXd J(n, n);
    const auto build = [&](double delta) {
      for (int k = 0; k < n; ++k) {
        const double saved = z[idx[k]];
        z[idx[k]] = saved + delta;
        eval(rk.data());
        z[idx[k]] = saved;
        J.col(k) = (rk - r) / delta;
      }
    };
    eval(r.data());
    build(1.0);
    if (authority != nullptr)
      for (int k = 0; k < n; ++k) (*authority)[idx[k]] = J(k, k);
    const double scale = 1.0 + J.cwiseAbs().maxCoeff() + r.lpNorm<Eigen::Infinity>();
    const double target = opt.sliding_rate_tol * scale;
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(J);
    double previous = r.lpNorm<Eigen::Infinity>();
    for (int iter = 0; iter < 8 && std::isfinite(lu.determinant()) && lu.determinant() != 0.0; ++iter) {
      const Eigen::VectorXd step = lu.solve(-r);
      for (int k = 0; k < n; ++k) z[idx[k]] += step[k];
      eval(r.data());
      const double now = r.lpNorm<Eigen::Infinity>();
      if (now <= target) {
        converged = true;
        break;
      }
      if (now > 0.25 * previous) {
        build(1e-6);
        lu.compute(J);
      }
      previous = now;
    }
    // At the solution, the Jacobian from small perturbations: the unit secants span the
    // whole range of the values, and u_j_dot below takes it, as the next solves do.
    if (converged) {
      build(1e-6);
      lu.compute(J);
      eval(r.data());  // f at the solution again
    }
    if (std::isfinite(lu.determinant()) && lu.determinant() != 0.0) H = lu.inverse();
    else H.setZero();
    if (converged && warm != nullptr) {
      warm->channels = idx;
      warm->values.resize(n);
      for (int k = 0; k < n; ++k) warm->values[k] = z[idx[k]];
      warm->inverse.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(warm->inverse.data(), n, n) = H;
      warm->scale = scale;
      warm->t = t;
      warm->earlier_count = 0;
    }
  }
  // f at the solution, the first-order channels' values.
  std::vector<double> f = residual.f();
  for (const int j : idx)
    if (!residual.on_set(j)) sw[j] = z[j];
  if (held != nullptr) held->assign(z.begin(), z.end());
  if (!mode.any_second_order()) {  // first-order channels only: no u_j
    if (!dxdt.empty()) std::copy(f.begin(), f.end(), dxdt.begin());
    return converged;
  }
  // u_j_dot: u at t +- d along f, each one Newton step from z with H (S_dot is affine in
  // u, and off the solution by d S_ddot there).
  const double d = opt.second_order_delta, tp = t + d, tm = t - d;
  std::vector<double> xp(x.size()), xm(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    xp[i] = x[i] + (tp - t) * f[i];
    xm[i] = x[i] - (t - tm) * f[i];
  }
  Eigen::VectorXd rp(n), rm(n);
  residual.at(tp, xp, z, rp.data());
  residual.at(tm, xm, z, rm.data());
  const Eigen::VectorXd up = -H * rp, um = -H * rm;  // the changes of z there
  for (int k = 0; k < n; ++k) {
    const int j = idx[k];
    if (!residual.on_set(j)) continue;
    const std::size_t v = sys.integral_state(j);
    const double u_dot = (up[k] - um[k]) / (tp - tm);
    const double v_dot = u_dot + opt.second_order_rate * (z[j] - x[v]);
    f[v] = v_dot;
    sw[j] = -v_dot / sys.integral_gain(j);
  }
  if (!dxdt.empty()) std::copy(f.begin(), f.end(), dxdt.begin());
  return converged;
}

double project_onto_second_order_set(const SwitchedSystem& sys, double t, std::vector<double>& x,
                                     const SwitchMode& mode, std::size_t entering, const SwitchingOptions& opt,
                                     long& evals) {
  const std::size_t n = sys.dimension(), m = sys.surface_count();
  std::vector<int> on;
  for (std::size_t j = 0; j < m; ++j)
    if (mode.on_second_order_set(j)) on.push_back(static_cast<int>(j));
  const int c_count = 2 * static_cast<int>(on.size());
  if (c_count == 0) return 0.0;
  std::vector<bool> on_set = mode.second_order;
  on_set.resize(m, false);
  const std::vector<double> sw = mode.fixed_switch_values();  // those on the set do not move S_dot
  std::vector<double> f(n), S(m), S_dot(m);
  // c = (S_j, S_dot_j) of the channels on their sets.
  const auto constraints = [&](std::span<const double> at, Eigen::VectorXd& c) {
    sys.surfaces(t, at, S);
    sys.rhs_on_set(t, at, sw, on_set, f);
    sys.surface_rates(t, at, f, S_dot);
    ++evals;
    for (std::size_t k = 0; k < on.size(); ++k) {
      c[2 * k] = S[on[k]];
      c[2 * k + 1] = S_dot[on[k]];
    }
  };
  const std::vector<double> x0 = x;
  Eigen::VectorXd weight(n);
  for (std::size_t i = 0; i < n; ++i) weight[static_cast<Eigen::Index>(i)] = weight_of(opt, x0, i);
  Eigen::VectorXd c(c_count), cp(c_count);
  constraints(x0, c);
  // The channels already on their sets keep their (S, S_dot); the one entering goes to
  // (0, 0).
  const Eigen::VectorXd kept = c;
  const auto offset = [&](Eigen::VectorXd& values) {
    for (std::size_t k = 0; k < on.size(); ++k)
      if (static_cast<std::size_t>(on[k]) != entering)
        values.segment(2 * static_cast<Eigen::Index>(k), 2) -= kept.segment(2 * static_cast<Eigen::Index>(k), 2);
  };
  offset(c);
  Eigen::MatrixXd G(c_count, n);
  std::vector<double> xp = x0;
  const double root_eps = std::sqrt(std::numeric_limits<double>::epsilon());
  for (std::size_t i = 0; i < n; ++i) {
    xp[i] = x0[i] + root_eps * std::max(std::abs(x0[i]), 1.0);
    const double step = xp[i] - x0[i];
    constraints(xp, cp);
    offset(cp);
    G.col(static_cast<Eigen::Index>(i)) = (cp - c) / step;
    xp[i] = x0[i];
  }
  // dx = -W^2 G^T (G W^2 G^T)^-1 c: the least change in the weighted norm.
  const Eigen::MatrixXd GW2 = G * weight.cwiseAbs2().asDiagonal();
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(GW2 * G.transpose());
  if (lu.rank() < c_count) return std::numeric_limits<double>::infinity();
  std::vector<double> y = x0;
  double norm = c.lpNorm<Eigen::Infinity>();
  // Met where |S|, |S_dot| are a thousandth of the 1e-9 the set is held to
  // (docs/event_mode.md §10).
  const double target = 1e-12 * (1.0 + norm);
  for (int iter = 0; iter < 40 && norm > target; ++iter) {
    const Eigen::VectorXd dx = -GW2.transpose() * lu.solve(c);
    for (std::size_t i = 0; i < n; ++i) y[i] += dx[static_cast<Eigen::Index>(i)];
    constraints(y, c);
    offset(c);
    const double now = c.lpNorm<Eigen::Infinity>();
    if (!(now < norm)) {
      norm = now;
      break;
    }
    norm = now;
  }
  if (!(norm <= target)) return std::numeric_limits<double>::infinity();
  double size = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    size = std::max(size, std::abs(y[i] - x0[i]) / weight[static_cast<Eigen::Index>(i)]);
  x = y;
  return size;
}

SecondOrderApproach second_order_approach(const SwitchedSystem& sys, double t, std::span<const double> x,
                                          const SwitchMode& mode, std::size_t j, const SwitchingOptions& opt,
                                          long& evals) {
  const std::size_t n = sys.dimension(), m = sys.surface_count();
  SecondOrderApproach a;
  std::vector<double> S(m), Sp(m), f(n), rates(m), xp(x.begin(), x.end());
  std::vector<bool> on_set = mode.second_order;
  on_set.resize(m, false);
  const std::vector<double> sw = mode.fixed_switch_values();
  sys.surfaces(t, x, S);
  a.S = S[j];
  // The integrator's resolution of S_j: its tolerance carried through S_j's gradient (S is
  // affine in x, so the differences are exact but for round-off).
  const double root_eps = std::sqrt(std::numeric_limits<double>::epsilon());
  for (std::size_t i = 0; i < n; ++i) {
    xp[i] = x[i] + root_eps * std::max(std::abs(x[i]), 1.0);
    sys.surfaces(t, xp, Sp);
    a.resolution += std::abs((Sp[j] - S[j]) / (xp[i] - x[i])) * weight_of(opt, x, i);
    xp[i] = x[i];
  }
  // Nor does the event logic resolve S below the root offset it restarts with (§5): the
  // crossings of a twist smaller than that are its hysteresis.
  a.resolution += opt.restart_offset;
  sys.rhs_on_set(t, x, sw, on_set, f);
  sys.surface_rates(t, x, f, rates);
  a.S_dot = rates[j];
  // The switch's authority over S_ddot_j: k_j times the integral's over S_dot_j.
  const std::size_t v = sys.integral_state(j);
  if (v < n) {
    const double h = 1e-6 * std::max(std::abs(x[v]), 1.0);
    xp[v] = x[v] + h;
    std::vector<double> g(n), rates_p(m);
    sys.rhs_on_set(t, xp, sw, on_set, g);
    sys.surface_rates(t, xp, g, rates_p);
    a.authority = sys.integral_gain(j) * std::abs((rates_p[j] - rates[j]) / (xp[v] - x[v]));
  }
  evals += 2;
  // While it twists, S_ddot_j = -K sw_j + p with |p| < K where the set can be held, so
  // |S_ddot_j| < 2 K: a twist of |S_dot_j| = z reaches |S_j| >= z^2 / (4 K).
  a.bound = std::sqrt(4.0 * a.authority * a.resolution);
  return a;
}

}  // namespace quadsim
