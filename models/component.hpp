#pragma once
// Scenario components chosen by name from a registry (docs/extending.md): references and
// disturbances. A component declares its parameters (name, meaning, type, default, check);
// the configuration keys, their checks and messages follow from the declaration, and
// make() builds the component from the values. Adding one is one file and one entry in
// its registry (models/references/registry.cpp, models/disturbances/registry.cpp), or a
// call of add() from any code before the first run.

#include <cstddef>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace quadsim {

// What a numeric value must be (on top of finite): the check of a configuration key.
enum class ValueCheck { kFinite, kPositive, kNonNegative };

// A parameter's value: a number, an integer, an array of numbers, or a text (a file name).
using ParameterValue = std::variant<double, long, std::vector<double>, std::string>;

struct ParameterSpec {
  std::string name;  // "radius": the key is <slot>.<kind>.<name>, e.g. reference.helix.radius
  std::string doc;   // meaning and unit
  ParameterValue default_value;
  ValueCheck check = ValueCheck::kFinite;  // numbers: of the value, arrays: of every element
  // Arrays: the length the value must have; 0: any length (min_size at least).
  std::size_t size = 0;
  std::size_t min_size = 0;
};

// The values of a component's parameters, every declared one present; `prefix` names the
// component in messages ("reference.waypoints.").
class Parameters {
 public:
  Parameters(std::string prefix, std::map<std::string, ParameterValue, std::less<>> values)
      : prefix_(std::move(prefix)), values_(std::move(values)) {}
  double number(std::string_view name) const { return get<double>(name); }
  long integer(std::string_view name) const { return get<long>(name); }
  const std::vector<double>& numbers(std::string_view name) const { return get<std::vector<double>>(name); }
  const std::string& text(std::string_view name) const { return get<std::string>(name); }
  // "reference.waypoints.times": the key of a parameter, for messages.
  std::string key(std::string_view name) const { return prefix_ + std::string(name); }
  // The array parameter `name` as sample times: at least `at_least` of them, strictly
  // increasing. Throws std::invalid_argument naming the key and the first offending
  // element otherwise; `file`, the parameter of a file they are read from, if any, is
  // named when the array is empty.
  const std::vector<double>& times(std::string_view name, std::size_t at_least, std::string_view file = {}) const;

 private:
  template <class T>
  const T& get(std::string_view name) const {
    const auto it = values_.find(name);
    if (it == values_.end() || !std::holds_alternative<T>(it->second))
      throw std::logic_error("component parameter " + key(name) + " is not declared with this type");
    return std::get<T>(it->second);
  }
  std::string prefix_;
  std::map<std::string, ParameterValue, std::less<>> values_;
};

inline const std::vector<double>& Parameters::times(std::string_view name, std::size_t at_least,
                                                    std::string_view file) const {
  const std::vector<double>& t = numbers(name);
  const auto text = [](double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.17g", v);
    return std::string(buffer);
  };
  if (t.empty() && !file.empty() && !this->text(file).empty())
    throw std::invalid_argument(key(file) + " = \"" + this->text(file) +
                                "\" has not been read (the configuration layer reads it when it loads the "
                                "configuration: config::read_table_files)");
  if (t.size() < at_least)
    throw std::invalid_argument(key(name) + ": " + std::to_string(t.size()) + " times: expected at least " +
                                std::to_string(at_least) + (file.empty() ? "" : " (or " + key(file) + ")"));
  for (std::size_t i = 1; i < t.size(); ++i)
    if (!(t[i] > t[i - 1]))
      throw std::invalid_argument(key(name) + "[" + std::to_string(i) + "] = " + text(t[i]) +
                                  ": expected strictly increasing times (" + key(name) + "[" + std::to_string(i - 1) +
                                  "] = " + text(t[i - 1]) + ")");
  return t;
}

// A component of type C in a registry: its name (the configuration value of the slot's
// `kind` key), a line of documentation, its parameters and how to build it. make() throws
// std::invalid_argument, naming the key (Parameters::key), for values that do not go
// together (times that do not increase, a file that cannot be read).
template <class C>
struct ComponentInfo {
  std::string name;
  std::string doc;
  std::vector<ParameterSpec> parameters;
  std::function<std::shared_ptr<const C>(const Parameters&)> make;

  const ParameterSpec* parameter(std::string_view p) const {
    for (const ParameterSpec& s : parameters)
      if (s.name == p) return &s;
    return nullptr;
  }
};

// The registry of one kind of component. Entries are added before the runs that use them
// (at start-up, or in a test before it builds its scenarios); they are never removed, so
// that pointers to them stay valid. Lookups may run in any thread; add() takes a lock.
template <class C>
class ComponentRegistry {
 public:
  using Info = ComponentInfo<C>;
  // Throws std::invalid_argument for a name already taken, not a lower-case identifier,
  // or a parameter declared twice.
  void add(Info info) {
    check_name(info.name, "component");
    for (std::size_t i = 0; i < info.parameters.size(); ++i) {
      check_name(info.parameters[i].name, "parameter of " + info.name);
      for (std::size_t j = 0; j < i; ++j)
        if (info.parameters[j].name == info.parameters[i].name)
          throw std::invalid_argument(info.name + ": parameter " + info.parameters[i].name + " declared twice");
    }
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& e : entries_)
      if (e->name == info.name) throw std::invalid_argument(info.name + " is registered already");
    entries_.push_back(std::make_unique<const Info>(std::move(info)));
    ++version_;
  }
  // nullptr for an unknown name.
  const Info* find(std::string_view name) const {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& e : entries_)
      if (e->name == name) return e.get();
    return nullptr;
  }
  // The entries in registration order (built-ins first).
  std::vector<const Info*> entries() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    std::vector<const Info*> out;
    for (const auto& e : entries_) out.push_back(e.get());
    return out;
  }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const Info* e : entries()) out.push_back(e->name);
    return out;
  }
  // Grows with every add(): the configuration keys are rebuilt from it when it changes.
  std::size_t version() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return version_;
  }

 private:
  static void check_name(const std::string& name, const std::string& what) {
    const bool ok = !name.empty() && name.front() >= 'a' && name.front() <= 'z' &&
                    name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") == std::string::npos;
    if (!ok) throw std::invalid_argument(what + " name '" + name + "': expected a lower-case identifier");
  }
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<const Info>> entries_;
  std::size_t version_ = 0;
};

// A scenario's choice of one component: the kind, and the parameter values set for it
// (by name; the others take the registry's defaults). Values set for other kinds are
// kept, unused, so that a configuration may name them in any order.
struct ComponentChoice {
  std::string kind;
  std::map<std::string, ParameterValue, std::less<>> values;  // "<kind>.<parameter>"

  // The value in effect for parameter p of the chosen kind (info: the kind's entry).
  template <class C>
  ParameterValue value(const ComponentInfo<C>& info, const ParameterSpec& p) const {
    const auto it = values.find(info.name + "." + p.name);
    return it == values.end() ? p.default_value : it->second;
  }
  // Every parameter of the chosen kind, for make(); prefix as in Parameters.
  template <class C>
  Parameters parameters(const ComponentInfo<C>& info, std::string prefix) const {
    std::map<std::string, ParameterValue, std::less<>> all;
    for (const ParameterSpec& p : info.parameters) all.emplace(p.name, value(info, p));
    return Parameters(std::move(prefix), std::move(all));
  }
  bool operator==(const ComponentChoice&) const = default;
};

}  // namespace quadsim
