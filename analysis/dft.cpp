#include "quadsim/analysis/dft.hpp"

#include <unsupported/Eigen/FFT>

#include <map>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace quadsim {
namespace {

// What a transform of n points reuses: the chirp w_k = exp(-i pi k^2 / n), the transform
// of the convolution kernel b (b_k = conj w_k for |k| < n, wrapped around m), and the FFT
// of m points with its twiddles.
struct Bluestein {
  std::size_t n = 0, m = 0;
  std::vector<std::complex<double>> chirp, kernel_spectrum, a, a_spectrum, product;
  Eigen::FFT<double> fft;

  explicit Bluestein(std::size_t points) : n(points) {
    m = 1;
    while (m < 2 * n - 1) m *= 2;
    chirp.resize(n);
    // k^2 mod 2n keeps the phase exact for large k (k^2 itself would lose its low digits).
    const unsigned long long two_n = 2ULL * n;
    for (std::size_t k = 0; k < n; ++k) {
      const unsigned long long k2 = (static_cast<unsigned long long>(k) * k) % two_n;
      const double phase = -std::numbers::pi * static_cast<double>(k2) / static_cast<double>(n);
      chirp[k] = {std::cos(phase), std::sin(phase)};
    }
    std::vector<std::complex<double>> kernel(m, 0.0);
    kernel[0] = std::conj(chirp[0]);
    for (std::size_t k = 1; k < n; ++k) kernel[k] = kernel[m - k] = std::conj(chirp[k]);
    fft.fwd(kernel_spectrum, kernel);
    a.assign(m, 0.0);
  }

  void transform(std::span<const std::complex<double>> in, std::span<std::complex<double>> out) {
    std::fill(a.begin(), a.end(), std::complex<double>(0.0));
    for (std::size_t k = 0; k < n; ++k) a[k] = in[k] * chirp[k];
    fft.fwd(a_spectrum, a);
    for (std::size_t k = 0; k < m; ++k) a_spectrum[k] *= kernel_spectrum[k];
    fft.inv(product, a_spectrum);  // Eigen's inverse is scaled by 1/m
    for (std::size_t k = 0; k < n; ++k) out[k] = product[k] * chirp[k];
  }
};

}  // namespace

void dft(std::span<const std::complex<double>> in, std::span<std::complex<double>> out) {
  const std::size_t n = in.size();
  if (n == 0 || out.size() != n)
    throw std::invalid_argument("dft: " + std::to_string(n) + " points in, " + std::to_string(out.size()) +
                                " out: expected the same number, at least one");
  if (n == 1) {
    out[0] = in[0];
    return;
  }
  thread_local std::map<std::size_t, Bluestein> plans;
  auto it = plans.find(n);
  if (it == plans.end()) {
    if (plans.size() >= 16) plans.clear();  // a sweep of many grids keeps few
    it = plans.emplace(n, Bluestein(n)).first;
  }
  it->second.transform(in, out);
}

}  // namespace quadsim
