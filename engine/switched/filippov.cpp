#include "quadsim/engine/switched/filippov.hpp"

#include <Eigen/Dense>
#include <boost/math/tools/roots.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>
#include <cstdint>

#include "quadsim/engine/switched/second_order.hpp"
#include "quadsim/engine/switched/warm_steps.hpp"

namespace quadsim {

namespace {

// S_dot of every surface for switch values sw.
void rates_at(const SwitchedSystem& sys, double t, std::span<const double> x, std::span<const double> sw,
              std::vector<double>& dx, std::vector<double>& S_dot) {
  sys.rhs(t, x, sw, dx);
  sys.surface_rates(t, x, dx, S_dot);
}

// The same at a prepared point.
void rates_at(SwitchedSystem::Point& point, std::span<const double> sw, std::vector<double>& dx,
              std::vector<double>& S_dot) {
  point.rhs(sw, dx);
  point.surface_rates(dx, S_dot);
}

}  // namespace

namespace {

// The solve for n = idx.size() sliding channels, with vectors and matrices of type Vec
// and Mat (fixed-capacity ones for the usual few channels: no allocation).
template <class Vec, class Mat>
bool solve_sliding(const SwitchedSystem& sys, double t, std::span<const double> x, const std::vector<int>& idx,
                   std::vector<double>& sw, double tol, long& evals, std::span<double> dxdt_out,
                   EquivalentValueWarmStart* warm) {
  const int n = static_cast<int>(idx.size());
  // Every evaluation of the solve is at this (t, x). Scratch, the Point included, is
  // reused across solves (solves run many times per step): no allocation.
  thread_local std::unique_ptr<SwitchedSystem::Point> point_cache;
  SwitchedSystem::Point* const point = &sys.point_in(point_cache, t, x);
  thread_local std::vector<double> dx, rates, caller_sw;
  dx.resize(sys.dimension());
  rates.resize(sys.surface_count());
  // The last evaluation is at the returned sw: hand its f to the caller.
  struct ReportLast {
    std::vector<double>& dx;
    std::span<double> out;
    ~ReportLast() {
      if (!out.empty()) std::copy(dx.begin(), dx.end(), out.begin());
    }
  } report{dx, dxdt_out};
  // r = S_dot of the sliding channels at the current sw, into n values at r.
  const auto residual_into = [&](double* r) {
    rates_at(*point, sw, dx, rates);
    ++evals;
    for (int k = 0; k < n; ++k) r[k] = rates[idx[k]];
  };
  auto residual = [&](Vec& r) { residual_into(r.data()); };
  Vec r(n), rk(n);
  Mat J(n, n);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  // Chord iterations sw -= step(r) from the current sw (residual r), on to round-off:
  // until |r| <= 64 eps scale or a step gains less than half.
  const auto polish = [&](const auto& step_of, double scale) {
    const double roundoff = 64.0 * std::numeric_limits<double>::epsilon() * scale;
    for (int iter = 0; iter < 6 && r.template lpNorm<Eigen::Infinity>() > roundoff; ++iter) {
      const double before = r.template lpNorm<Eigen::Infinity>();
      const Vec step = step_of(r);
      for (int k = 0; k < n; ++k) sw[idx[k]] -= step[k];
      residual(r);
      if (!(r.template lpNorm<Eigen::Infinity>() <= 0.5 * before)) break;
    }
  };
  const auto remember = [&](const Eigen::PartialPivLU<Mat>& lu, double scale) {
    warm->channels = idx;
    warm->values.resize(n);
    for (int k = 0; k < n; ++k) warm->values[k] = sw[idx[k]];
    warm->inverse.resize(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
    Eigen::Map<RowMajor>(warm->inverse.data(), n, n) = lu.inverse();
    warm->scale = scale;
    warm->t = t;
    warm->earlier_count = 0;
  };

  // Along a trajectory the equivalent values and dS_dot/dsw change slowly: from the last
  // solution, quasi-Newton steps with the last inverse Jacobian H, kept current by
  // Broyden's update H += (s - H y) s^T H / (s^T H y) after every step s with residual
  // change y (Broyden 1965), converge in two or three evaluations.
  caller_sw.assign(sw.begin(), sw.end());
  if (warm != nullptr && warm->channels == idx) {
    // The steps for the usual channel counts with n a constant: the loops over the
    // channels unrolled, the same operations in the same order (docs/event_mode.md §9).
    const auto steps = [&](auto size) {
      return detail::warm_steps(size, t, idx, sw, tol, *warm, residual_into);
    };
    bool converged;
    switch (n) {
      case 1: converged = steps(std::integral_constant<int, 1>{}); break;
      case 2: converged = steps(std::integral_constant<int, 2>{}); break;
      case 3: converged = steps(std::integral_constant<int, 3>{}); break;
      case 4: converged = steps(std::integral_constant<int, 4>{}); break;
      case 5: converged = steps(std::integral_constant<int, 5>{}); break;
      case 6: converged = steps(std::integral_constant<int, 6>{}); break;
      default: converged = steps(n);
    }
    if (converged) return true;
    sw = caller_sw;  // the full solve, from where the caller starts
  }

  residual(r);
  // S_dot is affine in each channel's own switch value (docs/event_mode.md §3) and nearly affine in
  // the others: chord-Newton with a secant Jacobian (unit perturbations), rebuilt with
  // small perturbations where the chord stalls.
  auto build_jacobian = [&](double delta) {
    for (int k = 0; k < n; ++k) {
      const double saved = sw[idx[k]];
      sw[idx[k]] = saved + delta;
      residual(rk);
      sw[idx[k]] = saved;
      J.col(k) = (rk - r) / delta;
    }
  };
  build_jacobian(1.0);
  // Scale of S_dot: the switch authority and the initial residual, so that the
  // tolerance stays above round-off when the terms of S_dot are large.
  const double scale = 1.0 + J.cwiseAbs().maxCoeff() + r.template lpNorm<Eigen::Infinity>();
  const double target = tol * scale;
  thread_local std::vector<double> start;
  start = sw;  // (capacity kept from solve to solve)
  Eigen::PartialPivLU<Mat> lu(J);
  double previous = r.template lpNorm<Eigen::Infinity>();
  for (int iter = 0; iter < 8 && std::isfinite(lu.determinant()) && lu.determinant() != 0.0; ++iter) {
    const Vec step = lu.solve(-r);
    for (int k = 0; k < n; ++k) sw[idx[k]] += step[k];
    residual(r);
    const double now = r.template lpNorm<Eigen::Infinity>();
    if (now <= target) {
      if (warm != nullptr) {  // the next solve starts here: on to round-off first
        polish([&](const Vec& res) { return Vec(lu.solve(res)); }, scale);
        remember(lu, scale);
      }
      return true;
    }
    // The chord is rebuilt at the current point, with small perturbations, where it
    // stalls (less than a factor 4 gained) or where its rate of progress would not reach
    // the target within the iterations left (S_dot curved enough for the secant from the
    // start to be poor; docs/event_mode.md §3).
    const int left = 7 - iter;
    if (now > 0.25 * previous || (left > 0 && now * std::pow(now / previous, left) > target)) {
      build_jacobian(1e-6);
      lu.compute(J);
    }
    previous = now;
  }

  // Newton fails where S_dot has a kink in sigma (a rotor speed leaving its clamp at
  // zero, sqrt(max(Om^2, 0))). S_dot_j is continuous and decreasing in sigma_j:
  // Gauss-Seidel sweeps of bracketed one-dimensional solves (TOMS 748) converge there.
  sw = start;
  const Vec authority = J.diagonal();
  for (int sweep = 0; sweep < 30; ++sweep) {
    for (int k = 0; k < n; ++k) {
      double& value = sw[idx[k]];
      auto f = [&](double v) {
        value = v;
        rates_at(*point, sw, dx, rates);
        ++evals;
        return rates[idx[k]];
      };
      double a = value, fa = f(a);
      if (fa == 0.0) continue;
      // Step towards the root with the secant slope, doubling until the sign changes.
      const double slope = authority[k] < 0.0 ? authority[k] : -1.0;
      double step = std::max(std::abs(fa / slope), 1e-12), b = a, fb = fa;
      for (int expand = 0; expand < 60 && (fb > 0.0) == (fa > 0.0); ++expand, step *= 2.0) {
        a = b;
        fa = fb;
        b = a - std::copysign(step, fa * slope);
        fb = f(b);
      }
      if ((fb > 0.0) == (fa > 0.0)) return false;
      std::uintmax_t max_iter = 60;
      const auto [lo, hi] = boost::math::tools::toms748_solve(
          f, std::min(a, b), std::max(a, b), a < b ? fa : fb, a < b ? fb : fa,
          boost::math::tools::eps_tolerance<double>(48), max_iter);
      value = 0.5 * (lo + hi);
    }
    residual(r);
    if (r.template lpNorm<Eigen::Infinity>() <= target) return true;  // at a kink: no chord, no warm start
  }
  return false;
}

}  // namespace

bool solve_equivalent_values(const SwitchedSystem& sys, double t, std::span<const double> x,
                             const std::vector<bool>& sliding, std::vector<double>& sw, double tol, long& evals,
                             std::span<double> dxdt_out, EquivalentValueWarmStart* warm) {
  thread_local std::vector<int> idx;
  idx.clear();
  for (std::size_t j = 0; j < sliding.size(); ++j)
    if (sliding[j]) idx.push_back(static_cast<int>(j));
  if (idx.empty()) return true;
  constexpr int kFew = 8;
  if (idx.size() <= kFew)
    return solve_sliding<Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kFew, 1>,
                         Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kFew, kFew>>(sys, t, x, idx, sw, tol,
                                                                                               evals, dxdt_out, warm);
  return solve_sliding<Eigen::VectorXd, Eigen::MatrixXd>(sys, t, x, idx, sw, tol, evals, dxdt_out, warm);
}

double FilippovRules::rate_with(double t, std::span<const double> x, const SwitchMode& mode, std::size_t j,
                                double value) {
  SwitchMode others = mode;
  others.sliding[j] = false;
  if (j < others.second_order.size()) others.second_order[j] = false;
  std::vector<double> sw = mode.fixed_switch_values();
  sw[j] = value;
  std::vector<double> dx(sys_.dimension()), rates(sys_.surface_count());
  if (others.any_sliding()) {
    // The solve's last evaluation is f at the returned sw (docs/event_mode.md §3): the
    // same f, bit for bit, as evaluating it again.
    solve_mode_values(sys_, t, x, others, sw, opt_, evals, dx);
    sys_.surface_rates(t, x, dx, rates);
  } else {
    rates_at(sys_, t, x, sw, dx, rates);
    ++evals;
  }
  return rates[j];
}

bool FilippovRules::second_order_values(double t, std::span<const double> x, const SwitchMode& mode,
                                        std::vector<double>& values, std::vector<double>& authority) {
  values = mode.fixed_switch_values();
  return solve_mode_values(sys_, t, x, mode, values, opt_, evals, {}, nullptr, &authority);
}

bool FilippovRules::enter_second_order(double t, std::vector<double>& x, SwitchMode& mode, std::size_t j,
                                       std::vector<SwitchEvent>& events) {
  SwitchMode trial = mode;
  trial.second_order.resize(trial.sliding.size(), false);
  trial.sliding[j] = trial.second_order[j] = true;
  // Nearer the set than the integrator follows the twisting (docs/event_mode.md §10)?
  if (!second_order_approach(sys_, t, x, trial, j, opt_, evals).reached()) return false;
  std::vector<double> projected = x;
  const double size = project_onto_second_order_set(sys_, t, projected, trial, j, opt_, evals);
  if (!std::isfinite(size)) return false;
  std::vector<double> values, authority;
  const bool converged = second_order_values(t, projected, trial, values, authority);
  // The integral must move S_dot_j at once (x and y of the quadrotor: through the attitude
  // loop only, so no) and the switch value that holds the set must lie within its range.
  if (!converged || !(std::abs(authority[j]) > opt_.min_switch_authority) || !(sys_.integral_gain(j) > 0.0) ||
      !(std::abs(values[j]) < 1.0))
    return false;
  for (std::size_t k = 0; k < trial.sliding.size(); ++k)  // those already on their sets stay within theirs
    if (k != j && trial.on_second_order_set(k) && !(std::abs(values[k]) < 1.0 + opt_.exit_tolerance)) return false;
  x = projected;
  mode = trial;
  events.push_back({t, static_cast<int>(j), EventKind::kEnterSecondOrder, size});
  return true;
}

void FilippovRules::leave_second_order(double t, std::span<const double> x, SwitchMode& mode, std::size_t j,
                                       std::vector<SwitchEvent>& events) {
  std::vector<double> values, authority;
  second_order_values(t, x, mode, values, authority);
  leave_second_order(t, mode, j, values[j], authority[j], events);
}

void FilippovRules::leave_second_order(double t, SwitchMode& mode, std::size_t j, double value, double authority,
                                       std::vector<SwitchEvent>& events) {
  mode.sliding[j] = false;
  mode.second_order[j] = false;
  // The control takes the integral v_j again in place of u_j, which v_j has followed within
  // the accuracy of u_j_dot (docs/event_mode.md §10). Setting v_j to u_j here instead, a jump
  // of that size at every exit, measured worse: at rtol 1e-8 the exits and entries near
  // |sw_j| = 1 multiplied (4657 events against 142) and the run departed from the sampled
  // schemes' tau -> 0 limit by 7.7e-3 m instead of 3.8e-5 m.
  // With sw_j held at the bound beyond which its value went, v_j changes slower than u_j
  // would: S_dot_j = dS_dot/du (v_j - u_j) takes the sign of value * dS_dot/du.
  mode.sigma[j] = value * authority > 0.0 ? +1 : -1;
  events.push_back({t, static_cast<int>(j), EventKind::kLeaveSecondOrder});
}

void FilippovRules::decide(double t, std::span<const double> x, SwitchMode& mode, std::size_t j,
                           std::vector<SwitchEvent>& events, double S_now) {
  const double up = rate_with(t, x, mode, j, +1.0);
  const double down = rate_with(t, x, mode, j, -1.0);
  const bool authority = std::abs(up - down) > opt_.min_switch_authority * (1.0 + std::abs(up) + std::abs(down));
  // A surface without first-order sliding mode (docs/event_mode.md §10) that the field points
  // into from both sides has not come nearer its second-order set than the integration
  // resolves (enter_second_order, tried first, said so): it crosses, to the side S is on.
  if (authority && up < 0.0 && down > 0.0 && sys_.first_order_sliding(j)) {
    mode.sliding[j] = true;
    events.push_back({t, static_cast<int>(j), EventKind::kEnterSliding});
    return;
  }
  int side;
  if (up > 0.0 && down >= 0.0)
    side = +1;
  else if (up <= 0.0 && down < 0.0)
    side = -1;
  else  // repelling surface (or no motion): keep the side S is on
    side = S_now > 0.0 ? +1 : (S_now < 0.0 ? -1 : (mode.sigma[j] != 0 ? mode.sigma[j] : +1));
  if (side != mode.sigma[j]) {
    mode.sigma[j] = side;
    events.push_back({t, static_cast<int>(j), EventKind::kCross});
  }
}

void FilippovRules::leave(double t, SwitchMode& mode, std::size_t j, double up, double down,
                          std::vector<SwitchEvent>& events) {
  mode.sliding[j] = false;
  mode.sigma[j] = up + down > 0.0 ? +1 : -1;
  events.push_back({t, static_cast<int>(j), EventKind::kLeaveSliding});
}

void FilippovRules::leave(double t, std::span<const double> x, SwitchMode& mode, std::size_t j,
                          std::vector<SwitchEvent>& events) {
  if (mode.on_second_order_set(j)) {
    leave_second_order(t, x, mode, j, events);
    return;
  }
  const double up = rate_with(t, x, mode, j, +1.0), down = rate_with(t, x, mode, j, -1.0);
  leave(t, mode, j, up, down, events);
}

// With S_dot affine in sigma_j, sigma_eq = (up + down) / (down - up). Solving for
// sigma_eq directly could disagree with the entry test where S_dot has a kink, and flip
// a channel in and out at one instant.
bool FilippovRules::keeps_sliding(double t, std::span<const double> x, const SwitchMode& mode, std::size_t j,
                                  double& up, double& down) {
  up = rate_with(t, x, mode, j, +1.0);
  down = rate_with(t, x, mode, j, -1.0);
  const double band = 0.5 * opt_.exit_tolerance * (down - up);
  return up < band && down > -band;
}

void FilippovRules::check_sliding(double t, std::span<const double> x, SwitchMode& mode,
                                  std::vector<SwitchEvent>& events) {
  std::vector<double> values, authority;  // of the channels on their second-order sets
  for (int pass = 0; pass < 8; ++pass) {
    bool changed = false;
    // One solve gives every channel's value; the pass ends at the first change of mode.
    if (mode.any_second_order()) second_order_values(t, x, mode, values, authority);
    for (std::size_t j = 0; j < mode.sliding.size() && !changed; ++j) {
      double up = 0.0, down = 0.0;
      if (mode.on_second_order_set(j)) {
        if (!(std::abs(values[j]) < 1.0 + opt_.exit_tolerance)) {
          leave_second_order(t, mode, j, values[j], authority[j], events);
          changed = true;
        }
      } else if (mode.sliding[j] && !keeps_sliding(t, x, mode, j, up, down)) {
        leave(t, mode, j, up, down, events);
        changed = true;  // judge the others again without it
      }
    }
    if (!changed) return;
  }
}

void FilippovRules::arm(SwitchMode& mode, std::size_t j, double S_now) const {
  mode.offset[j] = std::max(0.0, -mode.sigma[j] * S_now) + opt_.restart_offset;
}

SwitchMode FilippovRules::initial_mode(double t0, std::vector<double>& x0, std::vector<SwitchEvent>& events) {
  const std::size_t n_surf = sys_.surface_count();
  SwitchMode mode{std::vector<int>(n_surf, 0), std::vector<bool>(n_surf, false), std::vector<double>(n_surf, 0.0),
                  std::vector<bool>(n_surf, false)};
  std::vector<double> S(n_surf);
  sys_.surfaces(t0, x0, S);
  for (std::size_t j = 0; j < n_surf; ++j) mode.sigma[j] = S[j] >= 0.0 ? +1 : -1;
  // Decided twice: the second pass sees the others' modes of the first.
  std::vector<SwitchEvent> first, second;
  for (std::size_t j = 0; j < n_surf; ++j)
    if (S[j] == 0.0) decide(t0, x0, mode, j, first, S[j]);
  SwitchMode settled = mode;
  for (std::size_t j = 0; j < n_surf; ++j)
    if (S[j] == 0.0) {
      settled.sliding[j] = false;
      decide(t0, x0, settled, j, second, S[j]);
    }
  // Channels without first-order sliding that start on their second-order set (S = S_dot =
  // 0 within the integrator's tolerance) are held there from t0 (docs/event_mode.md §10).
  for (std::size_t j = 0; j < n_surf; ++j)
    if (S[j] == 0.0 && !sys_.first_order_sliding(j)) enter_second_order(t0, x0, settled, j, events);
  for (std::size_t j = 0; j < n_surf; ++j) {
    if (S[j] == 0.0 && settled.sliding[j] && !settled.on_second_order_set(j))
      events.push_back({t0, static_cast<int>(j), EventKind::kEnterSliding});
    if (!settled.sliding[j]) arm(settled, j, S[j]);
  }
  return settled;
}

}  // namespace quadsim
