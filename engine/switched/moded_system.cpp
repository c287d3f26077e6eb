#include "quadsim/engine/switched/moded_system.hpp"

#include "quadsim/engine/switched/filippov.hpp"
#include "quadsim/engine/switched/second_order.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace quadsim {

ModedSystem::ModedSystem(const SwitchedSystem& system, SwitchMode mode, const SwitchingOptions& options,
                         bool difference_jacobian)
    : system_(system),
      mode_(std::move(mode)),
      options_(options),
      any_sliding_(mode_.any_sliding()),
      difference_jacobian_(difference_jacobian) {}

void ModedSystem::set_mode(SwitchMode mode) {
  mode_ = std::move(mode);
  any_sliding_ = mode_.any_sliding();
  memo_valid_ = false;
  warm_ = {};
  warm_samples_ = {};
  fixed_sw_.clear();
}

const std::vector<double>& ModedSystem::solve(double t, std::span<const double> x, std::span<double> dxdt) const {
  if (!(memo_valid_ && t == memo_t_ && std::equal(x.begin(), x.end(), memo_x_.begin(), memo_x_.end()))) {
    memo_sw_.assign(mode_.sigma.begin(), mode_.sigma.end());
    memo_dxdt_.resize(system_.dimension());
    solve_mode_values(system_, t, x, mode_, memo_sw_, options_, extra_evals_, memo_dxdt_, &warm_, nullptr,
                      mode_.any_second_order() ? &memo_held_ : nullptr);
    memo_valid_ = true;
    memo_t_ = t;
    memo_x_.assign(x.begin(), x.end());
  }
  if (!dxdt.empty()) std::copy(memo_dxdt_.begin(), memo_dxdt_.end(), dxdt.begin());
  return memo_sw_;
}

std::vector<double> ModedSystem::switch_values(double t, std::span<const double> x, std::vector<double>* held) const {
  if (!any_sliding_) return mode_.fixed_switch_values();
  if (memo_valid_ && t == memo_t_ && std::equal(x.begin(), x.end(), memo_x_.begin(), memo_x_.end())) {
    if (held != nullptr) *held = memo_held_;
    return memo_sw_;
  }
  std::vector<double> sw = mode_.fixed_switch_values();
  // A sample lies within the last accepted step: the integration's last solves (at that
  // step's stages and end) predict its values better than the previous sample does.
  if (!warm_.channels.empty()) warm_samples_ = warm_;
  solve_mode_values(system_, t, x, mode_, sw, options_, extra_evals_, {}, &warm_samples_, nullptr,
                    mode_.any_second_order() ? held : nullptr);
  return sw;
}

void ModedSystem::rhs(double t, std::span<const double> x, std::span<double> dxdt) const {
  if (!any_sliding_) {
    if (fixed_sw_.empty()) fixed_sw_ = mode_.fixed_switch_values();
    system_.rhs(t, x, fixed_sw_, dxdt);
    return;
  }
  solve(t, x, dxdt);
  // The integrator counts this call as one evaluation, which is either the solve's last
  // or, for a remembered point, none: the total stays the true count.
  --extra_evals_;
}

void ModedSystem::roots(double t, std::span<const double> x, std::span<double> g) const {
  thread_local std::vector<double> S;
  S.resize(system_.surface_count());
  system_.surfaces(t, x, S);
  const std::vector<double>& sw = any_sliding_ ? solve(t, x, {}) : mode_.fixed_switch_values();
  for (std::size_t j = 0; j < S.size(); ++j)
    g[j] = mode_.sliding[j] ? (1.0 + options_.exit_tolerance) - std::abs(sw[j]) : mode_.sigma[j] * S[j] + mode_.offset[j];
}

void ModedSystem::jacobian(double t, std::span<const double> x, std::span<double> jac) const {
  // Forward differences, jac[i * n + j] = (f_i(x + h_j e_j) - f_i(x)) / h_j, with
  // h_j = sqrt(eps) max(|x_j|, 1e-6) and every f from a solve started from sigma.
  const std::size_t n = system_.dimension();
  std::vector<double> xp(x.begin(), x.end()), f0(n), f1(n), sw;
  const auto f = [&](std::span<const double> at, std::vector<double>& out) {
    sw.assign(mode_.sigma.begin(), mode_.sigma.end());
    solve_mode_values(system_, t, at, mode_, sw, options_, extra_evals_, out);
  };
  f(x, f0);
  const double root_eps = std::sqrt(std::numeric_limits<double>::epsilon());
  for (std::size_t j = 0; j < n; ++j) {
    const double h = root_eps * std::max(std::abs(x[j]), 1e-6);
    xp[j] = x[j] + h;
    const double step = xp[j] - x[j];  // the increment as represented
    f(xp, f1);
    for (std::size_t i = 0; i < n; ++i) jac[i * n + j] = (f1[i] - f0[i]) / step;
    xp[j] = x[j];
  }
}

std::vector<int> ModedSystem::root_directions() const {
  // Only falls: a switching channel leaving sigma's side, a sliding one reaching +-1.
  return std::vector<int>(system_.surface_count(), -1);
}

}  // namespace quadsim
