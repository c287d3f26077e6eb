#include "quadsim/models/spline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Sparse>
#include <Eigen/SparseLU>

namespace quadsim {
namespace {

// j! / (j - m)!: the factor of s^(j - m) in the m-th derivative of s^j (0 for j < m).
double falling(int j, int m) {
  if (j < m) return 0.0;
  double f = 1.0;
  for (int i = 0; i < m; ++i) f *= j - i;
  return f;
}

}  // namespace

InterpolatingSpline::InterpolatingSpline(std::vector<double> t, std::span<const double> y, int k, Ends ends)
    : t_(std::move(t)), k_(k) {
  if (k < 2 || k > 5) throw std::invalid_argument("InterpolatingSpline: k = " + std::to_string(k) + ": expected 2 .. 5");
  if (t_.size() < 2) throw std::invalid_argument("InterpolatingSpline: expected at least two knots");
  if (y.size() != t_.size())
    throw std::invalid_argument("InterpolatingSpline: " + std::to_string(y.size()) + " values for " +
                                std::to_string(t_.size()) + " knots");
  for (std::size_t i = 0; i + 1 < t_.size(); ++i)
    if (!(t_[i + 1] > t_[i]) || !std::isfinite(t_[i]) || !std::isfinite(t_[i + 1]))
      throw std::invalid_argument("InterpolatingSpline: knots must be finite and strictly increasing");
  const int n_seg = static_cast<int>(t_.size()) - 1;
  const int m = 2 * k;  // coefficients per segment
  const int n = m * n_seg;
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  int row = 0;
  const auto column = [m](int segment, int j) { return segment * m + j; };
  for (int i = 0; i < n_seg; ++i) {
    // y_i(0) = y_i, y_i(1) = y_(i+1)
    entries.emplace_back(row, column(i, 0), 1.0);
    rhs[row++] = y[i];
    for (int j = 0; j < m; ++j) entries.emplace_back(row, column(i, j), 1.0);
    rhs[row++] = y[i + 1];
  }
  // Derivatives 1 .. 2k-2 continuous at the interior knots, each equation multiplied by
  // T_i^d: sum_j c_ij j!/(j-d)! - (T_i / T_(i+1))^d d! c_(i+1),d = 0.
  for (int i = 0; i + 1 < n_seg; ++i) {
    const double ratio = (t_[i + 1] - t_[i]) / (t_[i + 2] - t_[i + 1]);
    for (int d = 1; d <= 2 * k - 2; ++d) {
      for (int j = d; j < m; ++j) entries.emplace_back(row, column(i, j), falling(j, d));
      entries.emplace_back(row, column(i + 1, d), -std::pow(ratio, d) * falling(d, d));
      ++row;
    }
  }
  // End conditions: derivative d zero at t_0 (d! c_0d = 0) and at t_N.
  const int first = ends == Ends::kClamped ? 1 : k, last = ends == Ends::kClamped ? k - 1 : 2 * k - 2;
  for (int d = first; d <= last; ++d) {
    entries.emplace_back(row++, column(0, d), falling(d, d));
    for (int j = d; j < m; ++j) entries.emplace_back(row, column(n_seg - 1, j), falling(j, d));
    ++row;
  }
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(entries.begin(), entries.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(a);
  if (lu.info() != Eigen::Success) throw std::invalid_argument("InterpolatingSpline: the spline's system is singular");
  const Eigen::VectorXd c = lu.solve(rhs);
  coefficients_.assign(c.data(), c.data() + n);
  y_first_ = y.front();
  y_last_ = y.back();
}

void InterpolatingSpline::evaluate(double t, std::span<double> out) const {
  std::fill(out.begin(), out.end(), 0.0);
  if (out.empty()) return;
  if (!(t >= t_.front())) {  // before the first knot (or NaN): the first value, at rest
    out[0] = y_first_;
    return;
  }
  if (t > t_.back()) {
    out[0] = y_last_;
    return;
  }
  // The segment [t_i, t_(i+1)) that holds t (the last one for t = t_N).
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - t_.begin() - 1, 0)),
                                              t_.size() - 2);
  evaluate_piece(i, t, out);
}

void InterpolatingSpline::evaluate_piece(std::size_t i, double t, std::span<double> out) const {
  std::fill(out.begin(), out.end(), 0.0);
  const double span = t_[i + 1] - t_[i];
  const double s = (t - t_[i]) / span;
  const int m = 2 * k_;
  const double* c = coefficients_.data() + i * static_cast<std::size_t>(m);
  double scale = 1.0;  // 1 / span^d
  for (std::size_t d = 0; d < out.size() && d < static_cast<std::size_t>(m); ++d) {
    // Horner on sum_j c_j j!/(j-d)! s^(j-d)
    double v = 0.0;
    for (int j = m - 1; j >= static_cast<int>(d); --j) v = v * s + c[j] * falling(j, static_cast<int>(d));
    out[d] = v * scale;
    scale /= span;
  }
}

double InterpolatingSpline::value(double t) const {
  double v = 0.0;
  evaluate(t, std::span<double>(&v, 1));
  return v;
}

}  // namespace quadsim
