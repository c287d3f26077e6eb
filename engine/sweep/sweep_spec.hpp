#pragma once
// A sweep (docs/sweeps.md): a base Scenario, grid axes (full factorial), random axes
// drawn per sample, and which runs keep their trajectories. Run i is a pure function of
// the specification and i: cell = i / samples, sample = i % samples; every grid cell
// gets the same draws, so that cells are compared on the same perturbed vehicles.
// Text is parsed elsewhere (the command line's TOML); this is plain data.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/engine/sweep/random.hpp"

namespace quadsim {

// A value for a key path: a number (float or integer keys, array elements), a choice
// (by its index among the key's choices, or by name in `text`), a whole array, or a text.
struct FieldValue {
  enum class Kind { kNumber, kEnum, kArray, kText };
  Kind kind = Kind::kNumber;
  double number = 0.0;
  std::size_t enum_index = 0;
  std::vector<double> array;
  std::string text;  // kEnum: the choice's name (empty: the one at enum_index); kText: the value
};

struct Setting {
  KeyPath path;
  FieldValue value;
};

// The value as TOML text ("0.5", "\"nominal\"", "[1.0, 2.0]"): the label of a grid level.
std::string value_label(const KeyPath& path, const FieldValue& value);

// Writes the value into the scenario (no checks: validate() the result).
void apply(const Setting& setting, Scenario& scenario);
// The current value at a numeric scalar path.
double numeric_value(const KeyPath& path, Scenario& scenario);

// One grid axis. A key axis has one setting per level; a variant axis (name "variant")
// sets several keys together at each level, e.g. a reaching law in event mode.
struct GridAxis {
  std::string name;                           // the key path's name, or "variant"
  bool variant = false;
  std::vector<std::string> labels;            // per level: the value as text, or the variant's name
  std::vector<std::vector<Setting>> levels;   // per level: the settings it applies
};

struct RandomAxis {
  KeyPath path;  // a numeric scalar
  Distribution distribution;
};

// Which runs keep their full trajectories (the /runs/<name> layout of one run).
struct TrajectorySelection {
  enum class Mode { kNone, kFailed, kAll, kList };
  Mode mode = Mode::kNone;
  std::vector<long> indices;  // kList: sorted, distinct
  bool selects(long index, bool failed) const;
};

struct SweepSpec {
  Scenario base;
  std::vector<GridAxis> grid;
  std::vector<RandomAxis> random;
  std::uint64_t seed = 0;
  long samples = 1;
  TrajectorySelection save;

  long cells() const;  // product of the grid axes' level counts (1 without grid)
  long runs() const;   // cells() * samples
};

struct SweepRun {
  long index = 0, cell = 0, sample = 0;
  std::vector<long> levels;   // per grid axis
  std::vector<double> draws;  // per random axis: the value set
  Scenario scenario;
};

// Cell c has levels in mixed radix, the last grid axis varying fastest (nested loops in
// the order the axes are listed). The random axes of sample s draw from
// DrawStream(seed, s, name_hash(path name)).
SweepRun expand(const SweepSpec& spec, long index);

// Throws ConfigError, naming the axis and value, when the specification cannot be run:
// no runs or too many, an empty axis, a key swept twice (also through a variant), a
// distribution the key cannot take (an enum or integer key, a whole array, bounds in
// the wrong order, a support outside what the key accepts, a truncated normal keeping
// less than kMinTruncatedMass of its mass), trajectory indices out of range; then
// expands every run and validates its scenario, naming the first run that fails.
// `progress` (optional) hears (runs checked, runs) about every second while the runs are
// validated, from the first second on: a specification of millions of runs takes seconds.
using CheckProgress = std::function<void(long checked, long total)>;
void check(const SweepSpec& spec, const CheckProgress& progress = {});

// The axes and their values as text (the `sweep.axes` attribute of docs/results_format.md §7).
std::string describe_axes(const SweepSpec& spec);

}  // namespace quadsim
