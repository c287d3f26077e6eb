#pragma once
// The warm-started quasi-Newton steps of the equivalent-value solves (docs/event_mode.md
// §3): the predictor in time, then steps with a carried inverse Jacobian and Broyden's
// update. Shared by the first-order solve (filippov.cpp) and the second-order one
// (second_order.cpp); internal to engine/switched.

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>
#include <vector>

#include "quadsim/engine/switched/filippov.hpp"

namespace quadsim::detail {

// max |r_k| over k < n; NaN if some r_k is NaN (the iteration then stops, and the test
// fails).
inline double max_abs(const double* r, int n) {
  double m = 0.0;
  for (int k = 0; k < n; ++k) {
    const double a = std::abs(r[k]);
    if (!(a <= m)) m = a;  // NaN stays
  }
  return m;
}

// Scratch vectors of the warm-started steps: on the stack for a constant channel count.
template <class Size>
struct WarmScratch {
  explicit WarmScratch(int) {}
  std::array<double, Size::value> r, rk, step, Hy, sH;
};
template <>
struct WarmScratch<int> {
  explicit WarmScratch(int n) : r(n), rk(n), step(n), Hy(n), sH(n) {}
  std::vector<double> r, rk, step, Hy, sH;
};

// The warm-started solve of docs/event_mode.md §3: the predictor, then quasi-Newton steps
// with the carried inverse Jacobian and Broyden's update. `size` is the channel count,
// an int or a std::integral_constant (the loops over the channels then unroll).
// residual(r) evaluates r at the current sw. Returns true, with the history of `warm`
// advanced, where it met the target; false leaves sw at its last iterate.
template <class Size, class Residual>
bool warm_steps(Size size, double t, const std::vector<int>& idx, std::vector<double>& sw, double tol,
                EquivalentValueWarmStart& warm, Residual&& residual) {
  const int n = size;
  WarmScratch<Size> s(n);
  // Predictor: the solutions at the last three distinct times, extrapolated to t by
  // the parabola through them (the line through the last two while there are only two,
  // or where the three are spaced too unevenly), when
  // t lies within twice the last distance between them (the next stages of a step,
  // the next step); the last solution otherwise. It removes the change of the values
  // between solves to second order, which cuts the first residual by two to three
  // orders of magnitude.
  const double t0 = warm.t, ahead = t - t0;
  const int m = warm.earlier_count;
  const bool extrapolate = m > 0 && ahead != 0.0 && std::abs(ahead) <= 2.0 * (t0 - warm.earlier_t[0]);
  double w0 = 1.0, w1 = 0.0, w2 = 0.0;  // Lagrange weights of values, earlier_values[0], [1]
  // The parabola only where its weights stay moderate (|w| < 20): the earlier distance
  // at least a quarter of the last.
  const bool parabola = m == 2 && warm.earlier_t[0] - warm.earlier_t[1] >= 0.25 * (t0 - warm.earlier_t[0]);
  if (extrapolate && !parabola) {
    w1 = -ahead / (t0 - warm.earlier_t[0]);
    w0 = 1.0 - w1;
  } else if (extrapolate) {
    const double t1 = warm.earlier_t[0], t2 = warm.earlier_t[1];
    w0 = (t - t1) * (t - t2) / ((t0 - t1) * (t0 - t2));
    w1 = (t - t0) * (t - t2) / ((t1 - t0) * (t1 - t2));
    w2 = (t - t0) * (t - t1) / ((t2 - t0) * (t2 - t1));
  }
  for (int k = 0; k < n; ++k) {
    double v = w0 * warm.values[k];
    if (w1 != 0.0) v += w1 * warm.earlier_values[0][k];
    if (w2 != 0.0) v += w2 * warm.earlier_values[1][k];
    sw[idx[k]] = v;
  }
  double* H = warm.inverse.data();  // row-major n x n
  const double target = tol * warm.scale;
  double* r = s.r.data();
  residual(r);
  double norm = max_abs(r, n);
  for (int iter = 0; iter < 8 && norm > target; ++iter) {
    for (int i = 0; i < n; ++i) {
      double v = 0.0;
      for (int k = 0; k < n; ++k) v += H[i * n + k] * r[k];
      s.step[i] = -v;
    }
    for (int k = 0; k < n; ++k) sw[idx[k]] += s.step[k];
    for (int k = 0; k < n; ++k) s.rk[k] = r[k];
    residual(r);
    const double now = max_abs(r, n);
    // y = r - rk; Hy = H y; sH = s^T H; H += (s - Hy) sH / (s . Hy)
    double denominator = 0.0;
    for (int i = 0; i < n; ++i) {
      double hy = 0.0, sh = 0.0;
      for (int k = 0; k < n; ++k) {
        hy += H[i * n + k] * (r[k] - s.rk[k]);
        sh += s.step[k] * H[k * n + i];
      }
      s.Hy[i] = hy;
      s.sH[i] = sh;
    }
    for (int i = 0; i < n; ++i) denominator += s.step[i] * s.Hy[i];
    if (std::abs(denominator) > 1e-300) {
      const double inverse = 1.0 / denominator;
      for (int i = 0; i < n; ++i) {
        const double u = (s.step[i] - s.Hy[i]) * inverse;
        for (int k = 0; k < n; ++k) H[i * n + k] += u * s.sH[k];
      }
    }
    const bool gained = now <= 0.5 * norm;
    norm = now;
    if (!gained) break;
  }
  if (!(norm <= target)) return false;
  if (t > warm.t) {  // a later time: the last solution becomes an earlier one
    std::swap(warm.earlier_values[0], warm.earlier_values[1]);
    warm.earlier_t[1] = warm.earlier_t[0];
    warm.earlier_values[0].swap(warm.values);
    warm.earlier_t[0] = warm.t;
    warm.earlier_count = std::min(warm.earlier_count + 1, 2);
    warm.values.resize(n);
  } else if (t < warm.t) {  // back in time (a rejected step): the history no longer applies
    warm.earlier_count = 0;
  }
  warm.t = t;
  for (int k = 0; k < n; ++k) warm.values[k] = sw[idx[k]];
  return true;
}

}  // namespace quadsim::detail
