#include "quadsim/engine/sweep/random.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace quadsim {

std::uint64_t name_hash(std::string_view name) {
  std::uint64_t h = 0xCBF29CE484222325ull;  // FNV-1a offset basis
  for (unsigned char c : name) {
    h ^= c;
    h *= 0x100000001B3ull;  // FNV prime
  }
  return h;
}

namespace {

// SplitMix64's output function as a mixer of one word.
std::uint64_t mix(std::uint64_t z) { return SplitMix64(z).next(); }

}  // namespace

// The three words are mixed in turn, so that (seed, sample, axis) and any permutation of
// them give unrelated streams.
DrawStream::DrawStream(std::uint64_t seed, std::uint64_t sample, std::uint64_t axis)
    : gen_(mix(mix(mix(seed) ^ sample) ^ axis)) {}

double DrawStream::uniform() {
  const std::uint64_t k = gen_.next() >> 11;  // 53 bits
  return (static_cast<double>(k) + 0.5) * 0x1.0p-53;
}

double DrawStream::normal() {
  const double u1 = uniform(), u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

double draw(const Distribution& d, double base, DrawStream& stream) {
  switch (d.kind) {
    case Distribution::Kind::kUniform:
      return d.low + (d.high - d.low) * stream.uniform();
    case Distribution::Kind::kRelative:
      return base * (1.0 + d.spread * (2.0 * stream.uniform() - 1.0));
    case Distribution::Kind::kNormal:
      break;
  }
  // Rejection from the full normal: exact for any bounds, and cheap when the bounds
  // keep at least kMinTruncatedMass of the mass (checked with the specification).
  for (long tries = 0; tries < 100'000'000; ++tries) {
    const double v = d.mean + d.std * stream.normal();
    if (v >= d.low && v <= d.high) return v;
  }
  throw std::runtime_error("truncated normal: no draw inside the bounds in 1e8 tries");
}

Interval support(const Distribution& d, double base) {
  switch (d.kind) {
    case Distribution::Kind::kUniform:
    case Distribution::Kind::kNormal:
      return {d.low, d.high};
    case Distribution::Kind::kRelative: {
      const double a = base * (1.0 - d.spread), b = base * (1.0 + d.spread);
      return {std::min(a, b), std::max(a, b)};
    }
  }
  return {d.low, d.high};
}

double normal_mass(double mean, double std, double low, double high) {
  // Phi(z) = erfc(-z / sqrt 2) / 2 and its upper tail Q(z) = erfc(z / sqrt 2) / 2: the
  // difference is taken in the tail the interval lies in, so that it does not cancel.
  const auto z = [&](double v) { return (v - mean) / (std * std::numbers::sqrt2); };
  if (low > mean) return 0.5 * (std::erfc(z(low)) - std::erfc(z(high)));
  return 0.5 * (std::erfc(-z(high)) - std::erfc(-z(low)));
}

}  // namespace quadsim
