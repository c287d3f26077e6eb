#pragma once
// The one-step inclusions of the implicit (backward-Euler, set-valued) discretisation of
// the sign in a sampled sliding-mode controller (docs/model.md §15.5; Acary and Brogliato,
// Systems & Control Letters 59 (2010); Brogliato, Polyakov and Efimov, IEEE TAC 65(8)
// (2020)). Pure functions of scalars, one channel each: the closed loop calls them per
// channel at every sample, the tests against direct root solves.

#include <algorithm>
#include <cmath>

namespace quadsim {

// First-order laws. With S_next = z - hq * zeta the one-sample prediction (z: what the
// explicit part brings S to, hq = T q >= 0: the switching part's reach over one sample),
// the unique zeta in Sgn(S_next): z / hq when |z| <= hq (and then S_next = 0), else
// sign(z). hq = 0 gives sign(z) (0 at z = 0).
inline double implicit_sign(double z, double hq) {
  if (std::abs(z) <= hq) return hq > 0.0 ? z / hq : 0.0;
  return z > 0.0 ? 1.0 : -1.0;
}

// Super-twisting. The inclusion
//     S_next = z - a * |S_next|^(1/2) * zeta - b * zeta,   zeta in Sgn(S_next),
// with a = T k1 >= 0 and b = T^2 k2 >= 0 (z: S_k plus the explicit part, plus T v_k), has
// the unique solution: |z| <= b gives S_next = 0 and zeta = z / b; otherwise zeta =
// sign(z) and r = |S_next|^(1/2) is the positive root of r^2 + a r - (|z| - b) = 0.
struct ImplicitTwist {
  double zeta = 0.0;    // the switching value in [-1, 1]
  double s_next = 0.0;  // the predicted S at the next sample
};
inline ImplicitTwist implicit_super_twisting(double z, double a, double b) {
  const double excess = std::abs(z) - b;
  if (excess <= 0.0) return {b > 0.0 ? z / b : 0.0, 0.0};
  // r = (-a + sqrt(a^2 + 4 excess)) / 2, written without the cancellation of a >> excess.
  const double r = 2.0 * excess / (a + std::sqrt(a * a + 4.0 * excess));
  const double zeta = z > 0.0 ? 1.0 : -1.0;
  return {zeta, zeta * r * r};
}

}  // namespace quadsim
