// analysis/dft.hpp: the transform of any length against the O(n^2) sum of its definition
// (long double), for primes, powers of two and mixed factors; and the spectral share of a
// sine, whose energy sits at its frequency, at sample counts of every kind.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include "quadsim/analysis/dft.hpp"
#include "quadsim/analysis/metrics.hpp"

namespace quadsim {
namespace {

std::vector<std::complex<double>> naive(const std::vector<std::complex<double>>& x) {
  const std::size_t n = x.size();
  std::vector<std::complex<double>> out(n);
  for (std::size_t k = 0; k < n; ++k) {
    std::complex<long double> sum = 0.0L;
    for (std::size_t j = 0; j < n; ++j) {
      const long double phase = -2.0L * std::numbers::pi_v<long double> * static_cast<long double>((j * k) % n) /
                                static_cast<long double>(n);
      sum += std::complex<long double>(x[j].real(), x[j].imag()) * std::complex<long double>(std::cos(phase), std::sin(phase));
    }
    out[k] = {static_cast<double>(sum.real()), static_cast<double>(sum.imag())};
  }
  return out;
}

TEST(Dft, MatchesTheDefinitionAtAnyLength) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal;
  for (const std::size_t n : {1u, 2u, 3u, 7u, 16u, 97u, 100u, 101u, 750u, 751u, 752u, 1001u, 1024u}) {
    std::vector<std::complex<double>> x(n), y(n);
    double scale = 0.0;
    for (auto& v : x) {
      v = {normal(rng), normal(rng)};
      scale += std::norm(v);
    }
    dft(x, y);
    const auto expected = naive(x);
    double worst = 0.0;
    for (std::size_t k = 0; k < n; ++k) worst = std::max(worst, std::abs(y[k] - expected[k]));
    // Round-off of O(n log n) operations on values of size sqrt(sum |x|^2).
    EXPECT_LT(worst, 1e-13 * std::sqrt(scale)) << "n = " << n;
  }
}

TEST(Dft, RefusesMismatchedLengths) {
  std::vector<std::complex<double>> x(4), y(3);
  EXPECT_THROW(dft(x, y), std::invalid_argument);
  EXPECT_THROW(dft({}, {}), std::invalid_argument);
}

// A sine of 8 Hz sampled at 100 Hz puts all its energy above a 5 Hz cutoff, one of 2 Hz
// none, whatever the count of samples (a whole number of periods: no leakage).
TEST(Dft, SpectralShareOfSinesAtEverySampleCount) {
  for (const std::size_t n : {750u, 751u, 752u}) {
    const double dt = 0.01;
    std::vector<double> fast(n), slow(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) * dt;
      // frequencies on the DFT's grid: k / (n dt)
      fast[i] = std::sin(2.0 * std::numbers::pi * std::round(8.0 * n * dt) / (n * dt) * t);
      slow[i] = std::sin(2.0 * std::numbers::pi * std::round(2.0 * n * dt) / (n * dt) * t);
    }
    EXPECT_NEAR(spectral_share_above(fast, dt, 5.0), 1.0, 1e-12) << n;
    EXPECT_NEAR(spectral_share_above(slow, dt, 5.0), 0.0, 1e-12) << n;
  }
}

}  // namespace
}  // namespace quadsim
