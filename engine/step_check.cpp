#include "quadsim/engine/step_check.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "quadsim/engine/closed_loop.hpp"
#include "quadsim/engine/simulation.hpp"

namespace quadsim {

namespace {

// |R(r e^{i theta})|^2 - 1 of classical RK4 as a real polynomial in r: with
// R(z) = sum_k z^k / k! (k = 0..4),
//   |R|^2 = sum_{j,k} r^{j+k} cos((j - k) theta) / (j! k!),
// so the coefficient of r^m (m = 1..8) sums cos((j - k) theta) / (j! k!) over j + k = m.
// Real arithmetic only: the walk below evaluates it a few hundred times per eigenvalue,
// where complex products and an abs (hypot) each time cost a millisecond of a paper run.
class Rk4AmplificationSquared {
 public:
  explicit Rk4AmplificationSquared(double theta) {
    constexpr double kInverseFactorial[5] = {1.0, 1.0, 1.0 / 2.0, 1.0 / 6.0, 1.0 / 24.0};
    double cos_d[5];
    for (int d = 0; d < 5; ++d) cos_d[d] = std::cos(d * theta);
    for (int m = 1; m <= 8; ++m) {
      double c = 0.0;
      for (int j = std::max(0, m - 4); j <= std::min(4, m); ++j)
        c += cos_d[std::abs(2 * j - m)] * kInverseFactorial[j] * kInverseFactorial[m - j];
      coefficient_[m - 1] = c;
    }
  }
  // |R(r e^{i theta})|^2 - 1
  double excess(double r) const {
    double p = coefficient_[7];
    for (int m = 6; m >= 0; --m) p = p * r + coefficient_[m];
    return p * r;
  }

 private:
  double coefficient_[8];
};

}  // namespace

double rk4_stability_radius(double theta) {
  const Rk4AmplificationSquared amplification(theta);
  // Walk out until |R| exceeds 1, then bisect the crossing.
  double inside = 0.0, outside = 0.0;
  for (double r = 0.01; r <= 4.0; r += 0.01) {
    if (amplification.excess(r) > 0.0) {
      outside = r;
      break;
    }
    inside = r;
  }
  if (outside == 0.0) return inside;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (inside + outside);
    (amplification.excess(mid) > 0.0 ? outside : inside) = mid;
  }
  return inside;
}

std::string FixedStepCheck::warning() const {
  if (!unstable()) return {};
  return fmt::format(
      "rk4 step h = {:g} s is outside the method's stability region for the fastest decaying closed-loop mode "
      "(|lambda| = {:.4g} 1/s at t = {:g} s): stable up to h = {:.3g} s; the results show the integrator, not the "
      "model (use a smaller h or an adaptive integrator)",
      h, fastest_rate, fastest_t, stable_h);
}

FixedStepCheck check_fixed_step(const ClosedLoop& loop, double h, std::span<const StateSample> samples) {
  FixedStepCheck check;
  check.h = h;
  const std::size_t n = loop.dimension();
  const bool event_mode = loop.scenario().controller.switching_mode == SwitchingMode::kEvent;

  std::vector<double> x(n), x_step(n), f0(n), f1(n);
  Eigen::MatrixXd jacobian(n, n);
  const auto linearise = [&](double t, const SwitchValues* sw) {
    loop.rhs_with_switch(t, x, f0, sw);
    for (std::size_t j = 0; j < n; ++j) {
      x_step = x;
      const double delta = 1e-7 * std::max(1.0, std::abs(x[j]));
      x_step[j] += delta;
      loop.rhs_with_switch(t, x_step, f1, sw);
      for (std::size_t i = 0; i < n; ++i) jacobian(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          (f1[i] - f0[i]) / delta;
    }
    if (!jacobian.allFinite()) return;
    ++check.points;
    const Eigen::EigenSolver<Eigen::MatrixXd> solver(jacobian, /*computeEigenvectors=*/false);
    if (solver.info() != Eigen::Success) return;
    for (const std::complex<double>& lambda : solver.eigenvalues()) {
      if (!(lambda.real() < 0.0)) continue;  // only decaying modes: growth is the model's
      const double limit = rk4_stability_radius(std::arg(lambda)) / std::abs(lambda);
      if (limit < check.stable_h) {
        check.stable_h = limit;
        check.fastest_rate = std::abs(lambda);
        check.fastest_t = t;
      }
    }
  };

  x = loop.initial_state();
  if (samples.empty()) linearise(0.0, nullptr);  // a run that recorded nothing: its start
  for (const StateSample& sample : samples) {
    if (sample.x.size() != n) break;
    x = sample.x;
    if (!event_mode) {
      linearise(sample.t, nullptr);
      continue;
    }
    SwitchValues sw{};  // the mode of the sample, frozen: sign(S_j)
    for (int j = 0; j < kChannelCount; ++j) {
      const double S = sample.S[static_cast<std::size_t>(j)];
      sw[static_cast<std::size_t>(j)] = S > 0.0 ? 1.0 : (S < 0.0 ? -1.0 : 0.0);
    }
    linearise(sample.t, &sw);
  }
  return check;
}

}  // namespace quadsim
