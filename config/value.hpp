#pragma once
// The configuration layer's core (docs/configuration.md §1): a value as a front end hands
// it over (a TOML node, a Python object, an HDF5 attribute), checked against a key of the
// scenario's key table (engine/scenario_keys.hpp) and set, with one set of messages for
// every front end. The back ends only convert their values to an InputValue: TOML
// (config/toml.hpp), HDF5 run attributes (config/attributes.hpp), Python objects
// (python/quadsim_module.cpp).

#include <string>
#include <vector>

#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/scenario_keys.hpp"

namespace quadsim::config {

using quadsim::ConfigError;

// A value before it is a key's: the shapes TOML and Python share. `kOther` is anything
// else (a Python None or object): its `text` says what it was.
struct InputValue {
  enum class Kind { kBoolean, kInteger, kFloat, kString, kArray, kTable, kOther };
  Kind kind = Kind::kOther;
  bool boolean = false;
  long long integer = 0;
  double number = 0.0;
  std::string string;
  std::vector<InputValue> items;  // kArray
  std::string text;               // kOther: how it reads in a message ("None")

  static InputValue of(bool b);
  static InputValue of(long long i);
  static InputValue of(double d);
  static InputValue of(std::string s);
  static InputValue of(std::vector<InputValue> items);
  static InputValue other(std::string text);
};

// The value as it reads in a message, the same for every front end: 2, 2.0, 1e-08,
// "tanh", true, [1.0, 2.0] (TOML's literals).
std::string render(const InputValue& v);
// A key's value as an InputValue (for the back ends that read typed values, HDF5).
InputValue input_of(const KeyValue& v);

// The key (or the element of an array key, "controller.c[3]") named `full_name`.
// Throws ConfigError "<where>unknown section [x] (did you mean [y]?); valid sections: ..."
// or "<where>unknown key 'a.b' (did you mean 'a.c'?); valid keys of [a]: ...".
KeyPath find_key(const std::string& full_name, const std::string& where);
// Throws the unknown-section message unless `section` is one of scenario_sections().
void check_section(const std::string& section, const std::string& where);

// The key's value from v, with the key's type and checks: ConfigError
// "<where><key> = <v>: expected ..." otherwise.
KeyValue key_value(const ScenarioKey& key, const InputValue& v, const std::string& where);
// Sets the key, or one element of an array key, to v (checked first; on an error the
// scenario is unchanged). The relations between keys are validate()'s.
void set_value(Scenario& scenario, const KeyPath& path, const InputValue& v, const std::string& where);

// One value of a configuration source, its key found, not yet set.
struct PendingValue {
  KeyPath path;
  InputValue value;
  std::string where;
};
// Sets the values of one source (a file, a dict, a results file's attributes) so that the
// particular wins over the general whatever their order there (a TOML table's keys come
// sorted, not in the file's order): first the aliases of every channel
// (scenario.disturbance_*, then disturbance.all.*), then the other aliases
// (reference.radius), then the keys, then the elements of array keys; within each rank,
// in the source's order.
void set_values(Scenario& scenario, const std::vector<PendingValue>& values);

// nearest(word, candidates): engine/scenario_keys.hpp.
using quadsim::nearest;

}  // namespace quadsim::config
