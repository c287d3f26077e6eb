// sum_of_sines: a repeatable gust, d = sum_k a sin(w_k t + phi_k) over `count` frequencies
// spread evenly over the band [w_min, w_max], with phases drawn from the seed and
// amplitudes a = rms sqrt(2 / count), so that the mean square of d is rms^2. The phases
// come from std::mt19937_64 (its sequence is fixed by the C++ standard) and are formed
// from its raw output, not through a library distribution, so that the same seed gives
// the same gust everywhere.

#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "quadsim/models/disturbances/registry.hpp"

namespace quadsim {
namespace {

struct SumOfSines final : Disturbance {
  std::vector<double> frequency, phase;  // rad/s, rad
  double amplitude = 0.0;
  double value(double t) const override {
    double d = 0.0;
    for (std::size_t k = 0; k < frequency.size(); ++k) d += std::sin(frequency[k] * t + phase[k]);
    return amplitude * d;
  }
};

}  // namespace

DisturbanceInfo sum_of_sines_disturbance_info() {
  DisturbanceInfo info;
  info.name = "sum_of_sines";
  info.doc = "a repeatable gust: count sines over a frequency band with seeded random phases, of a given RMS";
  info.parameters = {
      {"rms", "root mean square of d (m/s^2 on x, y, z; rad/s^2 on phi, theta, psi)", 1.0, ValueCheck::kNonNegative},
      {"band", "the lowest and highest angular frequency w_min, w_max (rad/s)", std::vector<double>{0.5, 5.0},
       ValueCheck::kPositive, 2},
      {"count", "the number of sines (1 .. 1000)", 8L, ValueCheck::kPositive},
      {"seed", "seed of the phases: the same seed, the same gust", 1L, ValueCheck::kNonNegative},
  };
  info.make = [](const Parameters& p) {
    const std::vector<double>& band = p.numbers("band");
    if (!(band[1] >= band[0]))
      throw std::invalid_argument(p.key("band") + " = [" + std::to_string(band[0]) + ", " + std::to_string(band[1]) +
                                  "]: expected w_min <= w_max");
    const long count = p.integer("count");
    if (count > 1000)
      throw std::invalid_argument(p.key("count") + " = " + std::to_string(count) + ": expected at most 1000");
    auto d = std::make_shared<SumOfSines>();
    std::mt19937_64 rng(static_cast<std::uint64_t>(p.integer("seed")));
    for (long k = 0; k < count; ++k) {
      const double f = count == 1 ? 0.5 * (band[0] + band[1])
                                  : band[0] + (band[1] - band[0]) * static_cast<double>(k) / static_cast<double>(count - 1);
      d->frequency.push_back(f);
      // A uniform double in [0, 1) from the top 53 bits, times 2 pi.
      d->phase.push_back(2.0 * std::numbers::pi * static_cast<double>(rng() >> 11) * 0x1.0p-53);
    }
    d->amplitude = p.number("rms") * std::sqrt(2.0 / static_cast<double>(count));
    return d;
  };
  return info;
}

}  // namespace quadsim
