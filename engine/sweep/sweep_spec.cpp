#include "quadsim/engine/sweep/sweep_spec.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

namespace quadsim {

namespace {

// The name of a choice value.
std::string choice_name(const KeyPath& path, const FieldValue& v) {
  return v.text.empty() ? path.key->choices().at(v.enum_index) : v.text;
}

std::string value_text(const KeyPath& path, const FieldValue& v) {
  switch (v.kind) {
    case FieldValue::Kind::kNumber:
      return path.is_integer() ? fmt::format("{}", static_cast<long>(v.number)) : format_double(v.number);
    case FieldValue::Kind::kEnum:
      return format_value(choice_name(path, v));
    case FieldValue::Kind::kText:
      return format_value(v.text);
    case FieldValue::Kind::kArray:
      return format_value(v.array);
  }
  return {};
}

std::string distribution_text(const Distribution& d) {
  switch (d.kind) {
    case Distribution::Kind::kUniform:
      return fmt::format("{{ distribution = \"uniform\", low = {}, high = {} }}", format_double(d.low),
                         format_double(d.high));
    case Distribution::Kind::kRelative:
      return fmt::format("{{ distribution = \"relative\", spread = {} }}", format_double(d.spread));
    case Distribution::Kind::kNormal: {
      std::string out = fmt::format("{{ distribution = \"normal\", mean = {}, std = {}", format_double(d.mean),
                                    format_double(d.std));
      if (std::isfinite(d.low)) out += ", low = " + format_double(d.low);
      if (std::isfinite(d.high)) out += ", high = " + format_double(d.high);
      return out + " }";
    }
  }
  return {};
}

[[noreturn]] void bad_axis(const std::string& axis, const std::string& what) {
  throw ConfigError(fmt::format("sweep.random.{}: {}", axis, what));
}

void check_distribution(const RandomAxis& axis, const Scenario& base) {
  const std::string name = axis.path.name();
  if (axis.path.is_enum()) bad_axis(name, "an enumeration cannot be drawn at random; sweep it in [sweep.grid]");
  if (axis.path.is_integer()) bad_axis(name, "an integer key cannot be drawn at random; sweep it in [sweep.grid]");
  if (!axis.path.is_numeric_scalar())
    bad_axis(name, fmt::format("an array key is drawn one element at a time, e.g. {}[0]", name));
  const Distribution& d = axis.distribution;
  Scenario copy = base;
  const double base_value = numeric_value(axis.path, copy);
  switch (d.kind) {
    case Distribution::Kind::kUniform:
      if (!(std::isfinite(d.low) && std::isfinite(d.high) && d.low < d.high))
        bad_axis(name, fmt::format("uniform needs finite low < high, got low = {}, high = {}", format_double(d.low),
                                   format_double(d.high)));
      break;
    case Distribution::Kind::kNormal: {
      if (!(std::isfinite(d.mean) && std::isfinite(d.std) && d.std > 0.0))
        bad_axis(name, fmt::format("normal needs a finite mean and std > 0, got mean = {}, std = {}",
                                   format_double(d.mean), format_double(d.std)));
      if (!(d.low < d.high))
        bad_axis(name, fmt::format("normal truncation needs low < high, got low = {}, high = {}", format_double(d.low),
                                   format_double(d.high)));
      const double mass = normal_mass(d.mean, d.std, d.low, d.high);
      if (!(mass >= kMinTruncatedMass))
        bad_axis(name, fmt::format("the truncation [{}, {}] keeps {:.3g} of the normal's mass (at least {:g} needed)",
                                   format_double(d.low), format_double(d.high), mass, kMinTruncatedMass));
      break;
    }
    case Distribution::Kind::kRelative:
      if (!(std::isfinite(d.spread) && d.spread > 0.0))
        bad_axis(name, fmt::format("relative needs a finite spread > 0, got {}", format_double(d.spread)));
      if (base_value == 0.0)
        bad_axis(name, "a relative perturbation of a base value of 0 is always 0; use uniform or normal");
      break;
  }
  // The draws must be values the key accepts (its check in the key table).
  const Interval range = support(d, base_value);
  const ValueCheck c = axis.path.key->check;
  const bool ok = c == ValueCheck::kFinite || (c == ValueCheck::kPositive && range.lo > 0.0) ||
                  (c == ValueCheck::kNonNegative && range.lo >= 0.0);
  if (!ok)
    bad_axis(name, fmt::format("draws can reach {} but {} expects a number {}; bound the distribution (low)",
                               format_double(range.lo), axis.path.key->full_name(),
                               c == ValueCheck::kPositive ? "> 0" : ">= 0"));
}

}  // namespace

void apply(const Setting& s, Scenario& scenario) {
  const ScenarioKey& key = *s.path.key;
  switch (s.value.kind) {
    case FieldValue::Kind::kNumber:
      if (s.path.element >= 0) {
        std::vector<double> a = std::get<std::vector<double>>(key.get(scenario));
        a.at(static_cast<std::size_t>(s.path.element)) = s.value.number;
        key.set(scenario, a);
      } else if (key.type == KeyType::kInteger) {
        key.set(scenario, static_cast<long>(s.value.number));
      } else {
        key.set(scenario, s.value.number);
      }
      break;
    case FieldValue::Kind::kEnum:
      key.set(scenario, choice_name(s.path, s.value));
      break;
    case FieldValue::Kind::kText:
      key.set(scenario, s.value.text);
      break;
    case FieldValue::Kind::kArray:
      key.set(scenario, s.value.array);
      break;
  }
}

double numeric_value(const KeyPath& path, Scenario& scenario) {
  const KeyValue v = path.key->get(scenario);
  if (auto d = std::get_if<double>(&v)) return *d;
  if (auto l = std::get_if<long>(&v)) return static_cast<double>(*l);
  return std::get<std::vector<double>>(v).at(static_cast<std::size_t>(path.element));
}

bool TrajectorySelection::selects(long index, bool failed) const {
  switch (mode) {
    case Mode::kNone:
      return false;
    case Mode::kFailed:
      return failed;
    case Mode::kAll:
      return true;
    case Mode::kList:
      return std::binary_search(indices.begin(), indices.end(), index);
  }
  return false;
}

long SweepSpec::cells() const {
  long n = 1;
  for (const auto& axis : grid) n *= static_cast<long>(axis.levels.size());
  return n;
}

long SweepSpec::runs() const { return cells() * samples; }

SweepRun expand(const SweepSpec& spec, long index) {
  SweepRun run;
  run.index = index;
  run.cell = index / spec.samples;
  run.sample = index % spec.samples;
  run.scenario = spec.base;
  run.levels.assign(spec.grid.size(), 0);
  long rest = run.cell;
  for (std::size_t a = spec.grid.size(); a-- > 0;) {
    const long n = static_cast<long>(spec.grid[a].levels.size());
    run.levels[a] = rest % n;
    rest /= n;
  }
  for (std::size_t a = 0; a < spec.grid.size(); ++a)
    for (const Setting& s : spec.grid[a].levels[static_cast<std::size_t>(run.levels[a])]) apply(s, run.scenario);
  run.draws.reserve(spec.random.size());
  for (const RandomAxis& axis : spec.random) {
    DrawStream stream(spec.seed, static_cast<std::uint64_t>(run.sample), name_hash(axis.path.name()));
    const double v = draw(axis.distribution, numeric_value(axis.path, run.scenario), stream);
    run.draws.push_back(v);
    apply(Setting{axis.path, FieldValue{FieldValue::Kind::kNumber, v, 0, {}}}, run.scenario);
  }
  return run;
}

void check(const SweepSpec& spec, const CheckProgress& progress) {
  if (spec.samples <= 0)
    throw ConfigError(fmt::format("sweep.samples = {}: expected an integer > 0", spec.samples));
  double runs = static_cast<double>(spec.samples);
  for (const GridAxis& axis : spec.grid) {
    if (axis.levels.empty()) throw ConfigError(fmt::format("sweep.grid.{}: an empty list of values", axis.name));
    runs *= static_cast<double>(axis.levels.size());
  }
  if (runs > 1e12) throw ConfigError(fmt::format("the sweep has {:.3g} runs: expected at most 1e12", runs));

  // Every key is swept by one axis at most: a whole array and one of its elements count
  // as the same key.
  struct Swept {
    std::string key, axis;
    int element;
  };
  std::vector<Swept> swept;
  const auto claim = [&swept](const KeyPath& p, const std::string& axis) {
    for (const Swept& s : swept) {
      if (s.key != p.key->full_name() || s.axis == axis) continue;
      if (s.element < 0 || p.element < 0 || s.element == p.element)
        throw ConfigError(fmt::format("{} is swept by two axes ({} and {}): sweep each key once", p.name(), s.axis,
                                      axis));
    }
    swept.push_back({p.key->full_name(), axis, p.element});
  };
  for (const GridAxis& axis : spec.grid)
    for (const auto& level : axis.levels)
      for (const Setting& s : level) claim(s.path, "sweep.grid." + axis.name);
  for (const RandomAxis& axis : spec.random) {
    claim(axis.path, "sweep.random." + axis.path.name());
    check_distribution(axis, spec.base);
  }

  const long total = spec.runs();
  for (long i : spec.save.indices)
    if (i < 0 || i >= total)
      throw ConfigError(fmt::format("sweep.save_trajectories: run index {} is outside [0, {}]", i, total - 1));

  // Every run's scenario, validated before any run starts.
  using Clock = std::chrono::steady_clock;
  auto next_report = Clock::now() + std::chrono::seconds(1);
  for (long i = 0; i < total; ++i) {
    if (progress && i % 4096 == 0 && Clock::now() >= next_report) {
      progress(i, total);
      next_report = Clock::now() + std::chrono::seconds(1);
    }
    const SweepRun run = expand(spec, i);
    try {
      validate(run.scenario);
    } catch (const ConfigError& e) {
      std::string where = fmt::format("sweep run {} (cell {}, sample {}", i, run.cell, run.sample);
      for (std::size_t a = 0; a < spec.grid.size(); ++a)
        where += fmt::format(", {} = {}", spec.grid[a].name, spec.grid[a].labels[static_cast<std::size_t>(run.levels[a])]);
      throw ConfigError(where + "): " + e.what());
    }
  }
}

std::string describe_axes(const SweepSpec& spec) {
  std::string out = fmt::format("seed = {}\nsamples = {}\ncells = {}\nruns = {}\n", spec.seed, spec.samples, spec.cells(),
                                spec.runs());
  out += "\n[grid]\n";
  for (const GridAxis& axis : spec.grid) {
    std::string list;
    for (std::size_t l = 0; l < axis.levels.size(); ++l) {
      list += (l ? ", " : "");
      list += axis.variant ? "\"" + axis.labels[l] + "\"" : axis.labels[l];
    }
    out += fmt::format("\"{}\" = [{}]\n", axis.name, list);
    if (!axis.variant) continue;
    for (std::size_t l = 0; l < axis.levels.size(); ++l) {
      std::string settings;
      for (const Setting& s : axis.levels[l])
        settings += fmt::format("{}\"{}\" = {}", settings.empty() ? "" : ", ", s.path.name(), value_text(s.path, s.value));
      out += fmt::format("# variant {}: {{ {} }}\n", axis.labels[l], settings);
    }
  }
  out += "\n[random]\n";
  for (const RandomAxis& axis : spec.random)
    out += fmt::format("\"{}\" = {}\n", axis.path.name(), distribution_text(axis.distribution));
  return out;
}

std::string value_label(const KeyPath& path, const FieldValue& value) { return value_text(path, value); }

}  // namespace quadsim
