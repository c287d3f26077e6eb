#pragma once
// Every configuration key of a Scenario, listed once (docs/configuration.md): its
// section.key name, meaning, type, value check and how it reads and writes the scenario.
// The keys of the scenario's components (references, disturbances) follow from their
// registries' declarations (models/component.hpp), so that a component added there has
// its keys everywhere. The front ends (config/: TOML files, --set, the sweep axes, Python
// objects, HDF5 attributes) convert their values to the KeyValue of a key; validate()
// checks them here, so every front end gives the same messages.

#include <cstddef>
#include <deque>
#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "quadsim/engine/scenario.hpp"
#include "quadsim/models/component.hpp"

namespace quadsim {

enum class KeyType {
  kFloat,    // a number
  kInteger,  // an integer
  kChoice,   // one of a set of names (an enum, a registry)
  kFloats,   // an array of numbers (of a fixed length, or any)
  kText,     // a string (a file name)
};

// A key's value as the scenario holds it: double (kFloat), long (kInteger), std::string
// (kChoice, kText), std::vector<double> (kFloats).
using KeyValue = std::variant<double, long, std::string, std::vector<double>>;

struct ScenarioKey {
  std::string section;  // "reference"
  std::string name;     // the rest of the key: "helix.radius"
  std::string doc;
  KeyType type = KeyType::kFloat;
  ValueCheck check = ValueCheck::kFinite;  // of the number, or of every element
  std::size_t size = 0;      // kFloats: the length a value must have; 0: any length, min_size at least
  std::size_t min_size = 0;
  std::function<std::vector<std::string>()> choices;  // kChoice: the valid names
  std::function<KeyValue(const Scenario&)> get;
  // Writes a value of the key's type (checked by the caller: check_key_value).
  std::function<void(Scenario&, const KeyValue&)> set;
  // Whether the key belongs to the scenario's configuration as written (the effective
  // text, the run attributes): the parameters of a component's chosen kind; empty: always.
  std::function<bool(const Scenario&)> in_effect;
  // A documented alias (kept so that configurations written before its target existed
  // load with the same meaning): the key it stands for. An alias only sets; it is never
  // written, listed apart by --list-keys.
  std::string alias_of;

  std::string full_name() const { return section + "." + name; }
  bool is_alias() const { return !alias_of.empty(); }
  bool written(const Scenario& s) const { return !is_alias() && (!in_effect || in_effect(s)); }
};

// Every key and alias, keys in documentation order (section by section, then aliases).
// The entries never move: a pointer to one stays valid, also when a registry grows (its
// new component's keys are added then). Registries grow before the runs that use them,
// not while another thread reads the keys.
const std::deque<ScenarioKey>& scenario_keys();
// The sections in documentation order: scenario, reference, disturbance, controller,
// integrator, vehicle, uncertainty, envelope, metrics.
const std::vector<std::string>& scenario_sections();
// nullptr for an unknown key (aliases included).
const ScenarioKey* find_scenario_key(const std::string& section, const std::string& name);
const ScenarioKey* find_scenario_key(const std::string& full_name);

// A key, or one element of an array key: "controller.c[3]".
struct KeyPath {
  const ScenarioKey* key = nullptr;
  int element = -1;  // -1: the whole key

  std::string name() const;  // "controller.c[3]"
  bool is_array_key() const { return key->type == KeyType::kFloats; }
  bool is_enum() const { return element < 0 && key->type == KeyType::kChoice; }
  bool is_integer() const { return element < 0 && key->type == KeyType::kInteger; }
  bool is_numeric_scalar() const {
    return element >= 0 || key->type == KeyType::kFloat || key->type == KeyType::kInteger;
  }
};
// "section.name" or "section.name[i]"; nullopt when no such key. An index out of range
// of a fixed-length array key throws ConfigError naming it ("<where>").
std::optional<KeyPath> parse_key_path(const std::string& text, const std::string& where = {});

// Throws ConfigError "<where><key> = <v>: expected ..." unless v passes the key's check;
// integer keys print their value as an integer, array elements as "<key>[<index>]".
void check_value(const ScenarioKey& key, double v, const std::string& where = {});
void check_value(const ScenarioKey& key, long v, const std::string& where = {});
void check_element(const ScenarioKey& key, std::size_t index, double v, const std::string& where = {});
// Every check of the key on a value of its type (numbers, lengths, elements, choices).
void check_key_value(const ScenarioKey& key, const KeyValue& v, const std::string& where = {});
// A choice key's value: ConfigError "<where><key> = "x": unknown value (did you mean
// "y"?); valid values: ..." unless it is one of key.choices().
void check_choice(const ScenarioKey& key, const std::string& value, const std::string& where = {});
// The candidate nearest to word (edit distance), for "did you mean" hints; empty if none
// is close.
std::string nearest(const std::string& word, const std::vector<std::string>& candidates);

// Sets the key (an alias too) named `full_name` to a value of its type, with the key's
// checks (ConfigError otherwise): for scenarios built in code ("controller.epsilon",
// "disturbance.x.kind", "scenario.disturbance_amplitude"). Relations are validate()'s.
void set_key(Scenario& scenario, const std::string& full_name, const KeyValue& value);
// The value of the key named `full_name` (ConfigError for an unknown one).
KeyValue get_key(const Scenario& scenario, const std::string& full_name);

// The value as TOML text ("2.0", "\"tanh\"", "[10.0, 10.0]") and the key's type for
// documentation ("float", "integer", "one of a, b", "array of 6 floats", "string").
std::string format_value(const KeyValue& value);
std::string type_name(const ScenarioKey& key);
// A double as TOML writes it: always with a '.' or an exponent ("1.0", "1e-06").
std::string format_double(double v);

}  // namespace quadsim
