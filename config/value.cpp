#include "quadsim/config/value.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace quadsim::config {
namespace {

std::vector<std::string> split_dots(const std::string& s) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = s.find('.', start);
    parts.push_back(s.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return parts;
}

// The names that follow `prefix.` among the keys (each once, in table order).
std::vector<std::string> children_of(const std::string& prefix) {
  std::vector<std::string> out;
  std::set<std::string> seen;
  const std::string start = prefix + ".";
  for (const ScenarioKey& k : scenario_keys()) {
    const std::string name = k.full_name();
    if (name.rfind(start, 0) != 0) continue;
    const std::string rest = name.substr(start.size());
    const std::string child = rest.substr(0, rest.find('.'));
    if (seen.insert(child).second) out.push_back(child);
  }
  return out;
}

std::optional<double> number_of(const InputValue& v) {
  if (v.kind == InputValue::Kind::kFloat) return v.number;
  if (v.kind == InputValue::Kind::kInteger) return static_cast<double>(v.integer);
  return std::nullopt;
}

}  // namespace

InputValue InputValue::of(bool b) {
  InputValue v;
  v.kind = Kind::kBoolean;
  v.boolean = b;
  return v;
}
InputValue InputValue::of(long long i) {
  InputValue v;
  v.kind = Kind::kInteger;
  v.integer = i;
  return v;
}
InputValue InputValue::of(double d) {
  InputValue v;
  v.kind = Kind::kFloat;
  v.number = d;
  return v;
}
InputValue InputValue::of(std::string s) {
  InputValue v;
  v.kind = Kind::kString;
  v.string = std::move(s);
  return v;
}
InputValue InputValue::of(std::vector<InputValue> items) {
  InputValue v;
  v.kind = Kind::kArray;
  v.items = std::move(items);
  return v;
}
InputValue InputValue::other(std::string text) {
  InputValue v;
  v.kind = Kind::kOther;
  v.text = std::move(text);
  return v;
}

std::string render(const InputValue& v) {
  switch (v.kind) {
    case InputValue::Kind::kBoolean: return v.boolean ? "true" : "false";
    case InputValue::Kind::kInteger: return std::to_string(v.integer);
    case InputValue::Kind::kFloat: return format_double(v.number);
    case InputValue::Kind::kString: return format_value(KeyValue(v.string));
    case InputValue::Kind::kArray: {
      std::string out = "[";
      for (std::size_t i = 0; i < v.items.size(); ++i) out += (i ? ", " : "") + render(v.items[i]);
      return out + "]";
    }
    case InputValue::Kind::kTable: return "{...}";
    case InputValue::Kind::kOther: return v.text;
  }
  return v.text;
}

InputValue input_of(const KeyValue& v) {
  if (auto d = std::get_if<double>(&v)) return InputValue::of(*d);
  if (auto l = std::get_if<long>(&v)) return InputValue::of(static_cast<long long>(*l));
  if (auto s = std::get_if<std::string>(&v)) return InputValue::of(*s);
  std::vector<InputValue> items;
  for (double x : std::get<std::vector<double>>(v)) items.push_back(InputValue::of(x));
  return InputValue::of(std::move(items));
}

void check_section(const std::string& section, const std::string& where) {
  const auto& sections = scenario_sections();
  if (std::find(sections.begin(), sections.end(), section) != sections.end()) return;
  const std::string hint = nearest(section, sections);
  throw ConfigError(fmt::format("{}unknown section [{}]{}; valid sections: {}", where, section,
                                hint.empty() ? "" : " (did you mean [" + hint + "]?)", fmt::join(sections, ", ")));
}

KeyPath find_key(const std::string& full_name, const std::string& where) {
  if (std::optional<KeyPath> path = parse_key_path(full_name, where)) return *path;
  const auto dot = full_name.find('.');
  if (dot == std::string::npos)
    throw ConfigError(fmt::format("{}'{}': expected section.key (e.g. vehicle.m, controller.c[3])", where, full_name));
  const std::string section = full_name.substr(0, dot);
  check_section(section, where);
  std::string name = full_name.substr(dot + 1);
  if (const auto open = name.find('['); open != std::string::npos) {
    const std::string base = section + "." + name.substr(0, open);
    if (find_scenario_key(base) != nullptr)
      throw ConfigError(fmt::format("{}'{}': expected an element index such as {}[3]", where, full_name, base));
    name = name.substr(0, open);
  }
  // The deepest level that exists, and the nearest name at it.
  const std::vector<std::string> parts = split_dots(name);
  for (std::size_t depth = parts.size(); depth-- > 0;) {
    std::string prefix = section;
    for (std::size_t i = 0; i < depth; ++i) prefix += "." + parts[i];
    const std::vector<std::string> children = children_of(prefix);
    if (children.empty()) continue;
    std::string suggestion;
    if (const std::string hint = nearest(parts[depth], children); !hint.empty()) {
      std::string completed = prefix + "." + hint;
      for (std::size_t i = depth + 1; i < parts.size(); ++i) completed += "." + parts[i];
      suggestion = find_scenario_key(completed) != nullptr ? completed : prefix + "." + hint;
    }
    throw ConfigError(fmt::format("{}unknown key '{}'{}; valid keys of [{}]: {}", where, full_name,
                                  suggestion.empty() ? "" : " (did you mean '" + suggestion + "'?)", prefix,
                                  fmt::join(children, ", ")));
  }
  throw ConfigError(fmt::format("{}unknown key '{}'", where, full_name));
}

KeyValue key_value(const ScenarioKey& key, const InputValue& v, const std::string& where) {
  const std::string got = render(v);
  const std::string name = key.full_name();
  switch (key.type) {
    case KeyType::kFloat: {
      const auto n = number_of(v);
      if (!n) throw ConfigError(fmt::format("{}{} = {}: expected a number", where, name, got));
      check_value(key, *n, where);
      return *n;
    }
    case KeyType::kInteger: {
      long value = 0;
      if (v.kind == InputValue::Kind::kInteger) {
        if (v.integer > std::numeric_limits<long>::max() || v.integer < std::numeric_limits<long>::min())
          throw ConfigError(fmt::format("{}{} = {}: expected an integer", where, name, got));
        value = static_cast<long>(v.integer);
      } else {
        const auto n = number_of(v);  // 1e6 and 2.0 are integers too
        if (!n || *n != std::floor(*n) || std::abs(*n) > 9e18)
          throw ConfigError(fmt::format("{}{} = {}: expected an integer", where, name, got));
        value = static_cast<long>(*n);
      }
      check_value(key, value, where);
      return value;
    }
    case KeyType::kChoice: {
      const std::vector<std::string> names = key.choices();
      if (v.kind != InputValue::Kind::kString)
        throw ConfigError(fmt::format("{}{} = {}: expected one of {}", where, name, got, fmt::join(names, ", ")));
      check_choice(key, v.string, where);
      return v.string;
    }
    case KeyType::kText:
      if (v.kind != InputValue::Kind::kString)
        throw ConfigError(fmt::format("{}{} = {}: expected a string", where, name, got));
      return v.string;
    case KeyType::kFloats: {
      const std::string length = key.size > 0       ? fmt::format("an array of {} numbers", key.size)
                                 : key.min_size > 0 ? fmt::format("an array of {} or more numbers", key.min_size)
                                                    : std::string("an array of numbers");
      if (v.kind != InputValue::Kind::kArray || (key.size > 0 && v.items.size() != key.size) ||
          v.items.size() < key.min_size)
        throw ConfigError(fmt::format("{}{} = {}: expected {}", where, name, got, length));
      std::vector<double> out;
      out.reserve(v.items.size());
      for (std::size_t i = 0; i < v.items.size(); ++i) {
        const auto n = number_of(v.items[i]);
        if (!n) throw ConfigError(fmt::format("{}{}[{}] = {}: expected a number", where, name, i, render(v.items[i])));
        check_element(key, i, *n, where);
        out.push_back(*n);
      }
      return out;
    }
  }
  return {};
}

void set_value(Scenario& scenario, const KeyPath& path, const InputValue& v, const std::string& where) {
  const ScenarioKey& key = *path.key;
  if (path.element < 0) {
    key.set(scenario, key_value(key, v, where));
    return;
  }
  const auto n = number_of(v);
  if (!n) throw ConfigError(fmt::format("{}{} = {}: expected a number", where, path.name(), render(v)));
  check_element(key, static_cast<std::size_t>(path.element), *n, where);
  std::vector<double> values = std::get<std::vector<double>>(key.get(scenario));
  values.at(static_cast<std::size_t>(path.element)) = *n;
  key.set(scenario, values);
}

namespace {

int precedence(const KeyPath& path) {
  const ScenarioKey& key = *path.key;
  if (path.element >= 0) return 4;
  if (!key.is_alias()) return 3;
  if (key.alias_of.find("<each channel>") == std::string::npos) return 2;
  return key.section == "disturbance" ? 1 : 0;
}

}  // namespace

void set_values(Scenario& scenario, const std::vector<PendingValue>& values) {
  std::vector<const PendingValue*> order;
  order.reserve(values.size());
  for (const PendingValue& v : values) order.push_back(&v);
  std::stable_sort(order.begin(), order.end(), [](const PendingValue* a, const PendingValue* b) {
    return precedence(a->path) < precedence(b->path);
  });
  for (const PendingValue* v : order) set_value(scenario, v->path, v->value, v->where);
}

}  // namespace quadsim::config
