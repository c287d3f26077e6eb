#include "quadsim/analysis/order_fit.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace quadsim {

namespace {

bool usable(double h, double e) { return std::isfinite(h) && h > 0.0 && std::isfinite(e) && e > 0.0; }

}  // namespace

OrderFit fit_order(std::span<const double> h, std::span<const double> error) {
  if (h.size() != error.size())
    throw std::invalid_argument(fmt::format("fit_order: {} steps but {} errors", h.size(), error.size()));
  std::vector<double> lx, ly;
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (!usable(h[i], error[i])) continue;
    lx.push_back(std::log(h[i]));
    ly.push_back(std::log(error[i]));
  }
  const auto n = static_cast<double>(lx.size());
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < lx.size(); ++i) mx += lx[i] / n, my += ly[i] / n;
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < lx.size(); ++i) {
    sxx += (lx[i] - mx) * (lx[i] - mx);
    sxy += (lx[i] - mx) * (ly[i] - my);
    syy += (ly[i] - my) * (ly[i] - my);
  }
  if (lx.size() < 2 || !(sxx > 0.0))
    throw std::invalid_argument(
        fmt::format("fit_order: need two points with distinct steps and positive errors, got {}", lx.size()));
  OrderFit fit;
  fit.order = sxy / sxx;
  fit.constant = std::exp(my - fit.order * mx);
  fit.r_squared = syy > 0.0 ? (sxy * sxy) / (sxx * syy) : 1.0;
  fit.points = lx.size();
  return fit;
}

std::vector<double> successive_orders(std::span<const double> h, std::span<const double> error) {
  if (h.size() != error.size())
    throw std::invalid_argument(fmt::format("successive_orders: {} steps but {} errors", h.size(), error.size()));
  std::vector<double> orders;
  for (std::size_t i = 0; i + 1 < h.size(); ++i) {
    if (!usable(h[i], error[i]) || !usable(h[i + 1], error[i + 1]) || h[i] == h[i + 1]) continue;
    orders.push_back(std::log(error[i] / error[i + 1]) / std::log(h[i] / h[i + 1]));
  }
  return orders;
}

}  // namespace quadsim
