// Sweep specifications (docs/sweeps.md): the random draws against their distributions,
// the expansion of run indices, and the checks that refuse a specification up front.
#include <gtest/gtest.h>

#include <chrono>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <vector>

#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/engine/sweep/random.hpp"
#include "quadsim/engine/sweep/sweep_spec.hpp"

namespace quadsim {
namespace {

constexpr int kDraws = 200000;

KeyPath path(const char* section, const char* name, int element = -1) {
  const ScenarioKey* key = find_scenario_key(section, name);
  EXPECT_NE(key, nullptr) << section << "." << name;
  return KeyPath{key, element};
}

// A random axis drawing the key uniformly from [low, high].
RandomAxis uniform_axis(const KeyPath& key, double low, double high) {
  RandomAxis axis{key, {}};
  axis.distribution.kind = Distribution::Kind::kUniform;
  axis.distribution.low = low;
  axis.distribution.high = high;
  return axis;
}

std::vector<double> draws(const Distribution& d, double base, std::uint64_t seed = 7, std::uint64_t axis = 11) {
  std::vector<double> v;
  v.reserve(kDraws);
  for (int i = 0; i < kDraws; ++i) {
    DrawStream stream(seed, static_cast<std::uint64_t>(i), axis);
    v.push_back(draw(d, base, stream));
  }
  return v;
}

double mean_of(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }
double variance_of(const std::vector<double>& v) {
  const double m = mean_of(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return s / (v.size() - 1);
}

// Kolmogorov-Smirnov distance between the sample and a CDF. For n draws from that CDF,
// P(D > 1.95/sqrt(n)) is about 0.001.
double ks_distance(std::vector<double> v, const std::function<double(double)>& cdf) {
  std::sort(v.begin(), v.end());
  const double n = static_cast<double>(v.size());
  double d = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double f = cdf(v[i]);
    d = std::max({d, (i + 1) / n - f, f - i / n});
  }
  return d;
}

double phi(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi); }
double Phi(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

const double kKsLimit = 1.95 / std::sqrt(static_cast<double>(kDraws));

TEST(RandomDraws, UniformMatchesItsDistribution) {
  Distribution d;
  d.kind = Distribution::Kind::kUniform;
  d.low = -2.0;
  d.high = 3.0;
  const auto v = draws(d, 0.0);
  const double w = d.high - d.low, n = kDraws;
  EXPECT_NEAR(mean_of(v), 0.5, 5.0 * w / std::sqrt(12.0 * n));
  // The sample variance's standard error: sqrt((mu4 - sigma^4) / n), mu4 = w^4/80.
  EXPECT_NEAR(variance_of(v), w * w / 12.0, 5.0 * w * w * std::sqrt((1.0 / 80 - 1.0 / 144) / n));
  EXPECT_LT(ks_distance(v, [&](double x) { return (x - d.low) / w; }), kKsLimit);
  EXPECT_GT(*std::min_element(v.begin(), v.end()), d.low);
  EXPECT_LT(*std::max_element(v.begin(), v.end()), d.high);
}

TEST(RandomDraws, NormalMatchesItsDistribution) {
  Distribution d;
  d.kind = Distribution::Kind::kNormal;
  d.mean = 1.5;
  d.std = 0.25;
  const auto v = draws(d, 0.0);
  const double n = kDraws;
  EXPECT_NEAR(mean_of(v), d.mean, 5.0 * d.std / std::sqrt(n));
  // Normal: SE(s^2) = sigma^2 sqrt(2 / (n - 1)).
  EXPECT_NEAR(variance_of(v), d.std * d.std, 5.0 * d.std * d.std * std::sqrt(2.0 / n));
  EXPECT_LT(ks_distance(v, [&](double x) { return Phi((x - d.mean) / d.std); }), kKsLimit);
}

// Mean and variance of a normal truncated to [a, b] (alpha, beta the standardised bounds,
// Z = Phi(beta) - Phi(alpha)): mu + sigma (phi(alpha) - phi(beta)) / Z and
// sigma^2 [1 + (alpha phi(alpha) - beta phi(beta)) / Z - ((phi(alpha) - phi(beta)) / Z)^2].
TEST(RandomDraws, TruncatedNormalMatchesItsDistribution) {
  Distribution d;
  d.kind = Distribution::Kind::kNormal;
  d.mean = 0.0;
  d.std = 1.0;
  d.low = -0.5;
  d.high = 2.0;
  const auto v = draws(d, 0.0);
  const double a = d.low, b = d.high, Z = Phi(b) - Phi(a);
  EXPECT_NEAR(normal_mass(d.mean, d.std, a, b), Z, 1e-15);
  const double mean = (phi(a) - phi(b)) / Z;
  const double var = 1.0 + (a * phi(a) - b * phi(b)) / Z - mean * mean;
  EXPECT_NEAR(mean_of(v), mean, 5.0 * std::sqrt(var / kDraws));
  EXPECT_NEAR(variance_of(v), var, 5.0 * var * std::sqrt(2.0 / kDraws));
  EXPECT_GE(*std::min_element(v.begin(), v.end()), a);
  EXPECT_LE(*std::max_element(v.begin(), v.end()), b);
  EXPECT_LT(ks_distance(v, [&](double x) { return (Phi(x) - Phi(a)) / Z; }), kKsLimit);
  // The mass of a far tail, where the difference of two CDFs near 1 would cancel,
  // against the asymptotic series Q(x) = phi(x)/x (1 - 1/x^2 + 3/x^4 - 15/x^6 + 105/x^8 ...).
  const auto tail = [](double x) {
    const double x2 = x * x;
    return phi(x) / x * (1.0 - 1.0 / x2 + 3.0 / (x2 * x2) - 15.0 / (x2 * x2 * x2) + 105.0 / (x2 * x2 * x2 * x2));
  };
  EXPECT_NEAR(normal_mass(0.0, 1.0, 6.0, 7.0) / (tail(6.0) - tail(7.0)), 1.0, 1e-4);
  EXPECT_NEAR(normal_mass(0.0, 1.0, -7.0, -6.0) / (tail(6.0) - tail(7.0)), 1.0, 1e-4);
}

TEST(RandomDraws, RelativePerturbationIsUniformAroundTheBase) {
  Distribution d;
  d.kind = Distribution::Kind::kRelative;
  d.spread = 0.2;
  const double base = 0.486;
  const auto v = draws(d, base);
  EXPECT_NEAR(mean_of(v), base, 5.0 * 2 * 0.2 * base / std::sqrt(12.0 * kDraws));
  EXPECT_GT(*std::min_element(v.begin(), v.end()), 0.8 * base);
  EXPECT_LT(*std::max_element(v.begin(), v.end()), 1.2 * base);
  EXPECT_LT(ks_distance(v, [&](double x) { return (x - 0.8 * base) / (0.4 * base); }), kKsLimit);
}

// Streams of different axes, seeds or samples are unrelated: their correlation over
// many samples is within sampling noise of 0, and no two draws coincide.
TEST(RandomDraws, StreamsOfAxesAndSeedsAreUncorrelated) {
  Distribution d;
  d.kind = Distribution::Kind::kUniform;
  d.low = 0.0;
  d.high = 1.0;
  const auto a = draws(d, 0.0, 7, name_hash("vehicle.m"));
  const auto b = draws(d, 0.0, 7, name_hash("vehicle.Jx"));
  const auto c = draws(d, 0.0, 8, name_hash("vehicle.m"));
  const auto corr = [](const std::vector<double>& x, const std::vector<double>& y) {
    const double mx = mean_of(x), my = mean_of(y);
    double sxy = 0, sxx = 0, syy = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      sxy += (x[i] - mx) * (y[i] - my);
      sxx += (x[i] - mx) * (x[i] - mx);
      syy += (y[i] - my) * (y[i] - my);
    }
    return sxy / std::sqrt(sxx * syy);
  };
  EXPECT_LT(std::abs(corr(a, b)), 5.0 / std::sqrt(kDraws));
  EXPECT_LT(std::abs(corr(a, c)), 5.0 / std::sqrt(kDraws));
  // Lag-1 correlation within one axis (successive samples).
  std::vector<double> a0(a.begin(), a.end() - 1), a1(a.begin() + 1, a.end());
  EXPECT_LT(std::abs(corr(a0, a1)), 5.0 / std::sqrt(kDraws));
}

// The stream is specified exactly: SplitMix64 from state 0 gives Vigna's published
// first output, and a draw depends on nothing but (seed, sample, axis).
TEST(RandomDraws, GeneratorIsTheReferenceSplitMix64) {
  SplitMix64 g(0);
  EXPECT_EQ(g.next(), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(name_hash(""), 0xCBF29CE484222325ull);
  EXPECT_EQ(name_hash("a"), 0xAF63DC4C8601EC8Cull);  // FNV-1a test vector
  DrawStream s1(3, 4, 5), s2(3, 4, 5), s3(3, 5, 4);
  EXPECT_EQ(s1.uniform(), s2.uniform());
  EXPECT_NE(DrawStream(3, 4, 5).uniform(), s3.uniform());
}

// ---- expansion -----------------------------------------------------------------

SweepSpec two_axis_spec() {
  SweepSpec spec;
  GridAxis law;
  law.name = "controller.reaching_law";
  for (std::size_t i : {0u, 3u}) {
    law.levels.push_back({Setting{path("controller", "reaching_law"), FieldValue{FieldValue::Kind::kEnum, 0, i, {}}}});
    law.labels.push_back(i == 0 ? "\"nominal\"" : "\"adaptive_integral\"");
  }
  GridAxis amp;
  amp.name = "scenario.disturbance_amplitude";
  for (double a : {0.0, 1.0, 2.0}) {
    amp.levels.push_back({Setting{path("scenario", "disturbance_amplitude"), FieldValue{FieldValue::Kind::kNumber, a, 0, {}}}});
    amp.labels.push_back(format_double(a));
  }
  spec.grid = {law, amp};
  const RandomAxis m = uniform_axis(path("uncertainty", "mass_scale"), 0.8, 1.2);
  RandomAxis c3{path("controller", "c", 3), {}};
  c3.distribution.kind = Distribution::Kind::kRelative;
  c3.distribution.spread = 0.1;
  spec.random = {m, c3};
  spec.samples = 5;
  spec.seed = 42;
  return spec;
}

TEST(SweepExpansion, LastGridAxisVariesFastestAndCellsShareTheDraws) {
  const SweepSpec spec = two_axis_spec();
  EXPECT_EQ(spec.cells(), 6);
  EXPECT_EQ(spec.runs(), 30);
  const SweepRun r = expand(spec, 17);  // cell 3 = (law 1, amplitude 0), sample 2
  EXPECT_EQ(r.cell, 3);
  EXPECT_EQ(r.sample, 2);
  EXPECT_EQ(r.levels, (std::vector<long>{1, 0}));
  EXPECT_EQ(r.scenario.controller.reaching_law, ReachingLaw::kAdaptiveIntegral);
  EXPECT_EQ(std::get<double>(get_key(r.scenario, "disturbance.x.sinusoid.amplitude")), 0.0);
  EXPECT_EQ(std::get<double>(get_key(expand(spec, 5 * 1 + 2).scenario, "disturbance.x.sinusoid.amplitude")), 1.0);
  for (long cell = 0; cell < spec.cells(); ++cell) {
    const SweepRun other = expand(spec, cell * spec.samples + 2);
    EXPECT_EQ(other.draws, r.draws) << "cell " << cell;
    EXPECT_EQ(other.scenario.uncertainty.mass_scale, r.scenario.uncertainty.mass_scale);
  }
  EXPECT_NE(expand(spec, 18).draws, r.draws);
  // Removing one random axis leaves the other's draws as they were.
  SweepSpec fewer = spec;
  fewer.random.erase(fewer.random.begin());
  EXPECT_EQ(expand(fewer, 17).draws.at(0), r.draws.at(1));
  // Another seed, other draws.
  SweepSpec reseeded = spec;
  reseeded.seed = 43;
  EXPECT_NE(expand(reseeded, 17).draws, r.draws);
}

// A relative perturbation of controller.c[3] changes that element and nothing else.
TEST(SweepExpansion, PerturbingOneArrayElementChangesOnlyIt) {
  SweepSpec spec;
  RandomAxis c3{path("controller", "c", 3), {}};
  c3.distribution.kind = Distribution::Kind::kRelative;
  c3.distribution.spread = 0.3;
  spec.random = {c3};
  spec.samples = 50;
  Scenario base_copy = spec.base;
  for (long i = 0; i < spec.runs(); ++i) {
    SweepRun run = expand(spec, i);
    for (const ScenarioKey& key : scenario_keys()) {
      if (key.full_name() == "controller.c") continue;
      EXPECT_EQ(format_value(key.get(run.scenario)), format_value(key.get(base_copy))) << key.full_name();
    }
    for (int j = 0; j < 6; ++j) {
      if (j == 3) {
        EXPECT_NE(run.scenario.controller.c[j], spec.base.controller.c[j]);
        EXPECT_NEAR(run.scenario.controller.c[j], spec.base.controller.c[j], 0.3 * spec.base.controller.c[j]);
        EXPECT_EQ(run.scenario.controller.c[j], run.draws[0]);
      } else {
        EXPECT_EQ(run.scenario.controller.c[j], spec.base.controller.c[j]);
      }
    }
  }
}

// ---- checks ----------------------------------------------------------------------

void expect_refused(const SweepSpec& spec, const std::string& fragment) {
  try {
    check(spec);
    ADD_FAILURE() << "accepted; expected a ConfigError containing: " << fragment;
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(SweepCheck, AcceptsAGoodSpecification) { EXPECT_NO_THROW(check(two_axis_spec())); }

TEST(SweepCheck, RefusesWhatCannotRun) {
  SweepSpec s = two_axis_spec();
  s.samples = 0;
  expect_refused(s, "sweep.samples = 0");

  s = two_axis_spec();
  s.grid[1].levels.clear();
  s.grid[1].labels.clear();
  expect_refused(s, "sweep.grid.scenario.disturbance_amplitude: an empty list");

  s = two_axis_spec();  // controller.c swept whole by the grid and element 3 at random
  GridAxis c;
  c.name = "controller.c";
  c.levels = {{Setting{path("controller", "c"), FieldValue{FieldValue::Kind::kArray, 0, 0, {1, 1, 1, 1, 1, 1}}}}};
  c.labels = {"[1.0, 1.0, 1.0, 1.0, 1.0, 1.0]"};
  s.grid.push_back(c);
  expect_refused(s, "controller.c[3] is swept by two axes");

  // Distributions the key cannot take.
  s = two_axis_spec();
  s.random[0].path = path("controller", "switching");
  expect_refused(s, "an enumeration cannot be drawn");
  s.random[0].path = path("integrator", "max_steps");
  expect_refused(s, "an integer key cannot be drawn");
  s.random[0].path = path("controller", "k");
  expect_refused(s, "drawn one element at a time");
  s.random[0].path = path("vehicle", "m");  // uniform 0.8 .. 1.2 is fine for a mass
  EXPECT_NO_THROW(check(s));
  s.random[0].distribution.low = -0.1;
  expect_refused(s, "draws can reach -0.1 but vehicle.m expects a number > 0");
  s.random[0].distribution = Distribution{Distribution::Kind::kNormal, -1e300, 1e300, 0.486, 0.05, 0.0};
  expect_refused(s, "draws can reach -1e+300");
  s.random[0].distribution.low = 0.4;
  s.random[0].distribution.high = 0.3;
  expect_refused(s, "needs low < high");
  s.random[0].distribution.low = 1.0;  // 10 standard deviations out
  s.random[0].distribution.high = 2.0;
  expect_refused(s, "of the normal's mass");
  s.random[0].path = path("reference", "yaw");
  s.random[0].distribution = Distribution{Distribution::Kind::kRelative, 0, 0, 0, 1, 0.1};
  expect_refused(s, "base value of 0");

  s = two_axis_spec();
  s.save.mode = TrajectorySelection::Mode::kList;
  s.save.indices = {3, 30};
  expect_refused(s, "run index 30 is outside [0, 29]");
}

// A draw that passes the key's own check can still fail the scenario's validation
// (tilt_max_deg < 90): the check names the first such run.
TEST(SweepCheck, ValidatesEveryDrawBeforeAnyRun) {
  SweepSpec s;
  s.random = {uniform_axis(path("controller", "tilt_max_deg"), 30.0, 95.0)};
  s.samples = 200;
  expect_refused(s, "controller.tilt_max_deg = ");
  expect_refused(s, ": expected < 90");
  expect_refused(s, "sweep run ");
}

// A check that takes more than a second reports its progress about every second, in
// increasing counts below the total; one that takes less reports nothing.
TEST(SweepCheck, ReportsProgressWhileItChecksManyRuns) {
  SweepSpec s;
  s.random = {uniform_axis(path("uncertainty", "mass_scale"), 0.8, 1.2)};
  s.samples = 60000;  // about 1.5 s here
  std::vector<std::pair<long, long>> reports;
  const auto start = std::chrono::steady_clock::now();
  check(s, [&](long checked, long total) { reports.emplace_back(checked, total); });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (seconds < 1.0) {
    EXPECT_TRUE(reports.empty()) << seconds << " s";
    return;
  }
  // The clock is read every 4096 runs (a few hundredths of a second here): a check that
  // ended within half a second of the first report's time may have had none.
  if (seconds > 1.5) ASSERT_FALSE(reports.empty()) << seconds << " s without a report";
  EXPECT_LE(static_cast<double>(reports.size()), seconds + 1.0);
  long last = 0;
  for (const auto& [checked, total] : reports) {
    EXPECT_EQ(total, 60000);
    EXPECT_GT(checked, last);
    EXPECT_LT(checked, total);
    last = checked;
  }
}

}  // namespace
}  // namespace quadsim
