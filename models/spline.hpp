#pragma once
// The interpolating spline of odd degree 2k - 1 through (t_i, y_i), i = 0 .. N, that
// minimises the integral of its k-th derivative squared (de Boor, A Practical Guide to
// Splines, ch. XIII; for k = 4 the minimum-snap trajectory of Mellinger and Kumar, ICRA
// 2011, through fixed waypoint times). Its pieces are polynomials of degree 2k - 1, with
// continuous derivatives up to order 2k - 2 at the interior knots. End conditions:
//   kClamped  derivatives 1 .. k-1 zero at both ends (a mission from rest to rest);
//   kNatural  derivatives k .. 2k-2 zero at both ends (the variational natural ends).
// Outside [t_0, t_N] the spline holds its end value, with derivatives 0.

#include <cstddef>
#include <span>
#include <vector>

namespace quadsim {

class InterpolatingSpline {
 public:
  enum class Ends { kClamped, kNatural };

  // t strictly increasing, at least two knots; y one value per knot; 2 <= k <= 5.
  // Throws std::invalid_argument otherwise.
  InterpolatingSpline(std::vector<double> t, std::span<const double> y, int k, Ends ends);

  // out[m] = d^m y / dt^m at t for m < out.size() (at most 2k - 1 derivatives).
  void evaluate(double t, std::span<double> out) const;
  double value(double t) const;
  // The polynomial of segment i (of knots().size() - 1) and its derivatives at t, also
  // outside the segment: for checking the joins.
  void evaluate_piece(std::size_t i, double t, std::span<double> out) const;

  int degree() const { return 2 * k_ - 1; }
  const std::vector<double>& knots() const { return t_; }

 private:
  std::vector<double> t_;
  int k_;
  // Segment i: y(t) = sum_j c[i * 2k + j] s^j with s = (t - t_i) / (t_(i+1) - t_i).
  std::vector<double> coefficients_;
  double y_first_ = 0.0, y_last_ = 0.0;
};

}  // namespace quadsim
