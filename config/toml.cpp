#include "quadsim/config/toml.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "quadsim/config/tables.hpp"

namespace quadsim::config {
namespace {

std::string trim(std::string s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

// Every value of a section's table, nested tables walked: the key `prefix.name` of each
// (a table is a value only where a key takes one, which none does).
void collect_entries(const toml::table& table, const std::string& prefix, const std::string& origin,
                     std::vector<PendingValue>& out) {
  for (auto&& [k, v] : table) {
    const std::string name = prefix + "." + std::string(k.str());
    const std::string where = where_of(v, origin);
    if (const auto* inner = v.as_table(); inner != nullptr && find_scenario_key(name) == nullptr) {
      collect_entries(*inner, name, origin, out);
      continue;
    }
    out.push_back({find_key(name, where), input_of(v), where});
  }
}

// The sections' values, the general before the particular (set_values): a TOML table's
// keys come sorted, so that the file's order cannot say which of an alias and its key wins.
void apply_table(const toml::table& root, Scenario& scenario, const std::string& origin,
                 const std::vector<std::string>& skip = {}) {
  std::vector<PendingValue> values;
  for (auto&& [section_key, section_node] : root) {
    const std::string section(section_key.str());
    if (std::find(skip.begin(), skip.end(), section) != skip.end()) continue;
    const std::string where = where_of(section_node, origin);
    check_section(section, where);
    const auto* table = section_node.as_table();
    if (!table) throw ConfigError(fmt::format("{}'{}' must be a table [{}]", where, section, section));
    collect_entries(*table, section, origin, values);
  }
  set_values(scenario, values);
}

// The folder relative file names of a configuration are read from: its file's.
std::filesystem::path folder_of(const std::string& origin) {
  if (origin.empty() || origin.front() == '<') return {};
  return std::filesystem::path(origin).parent_path();
}

}  // namespace

InputValue input_of(const toml::node& node) {
  if (const auto* b = node.as_boolean()) return InputValue::of(b->get());
  if (const auto* i = node.as_integer()) return InputValue::of(static_cast<long long>(i->get()));
  if (const auto* f = node.as_floating_point()) return InputValue::of(f->get());
  if (const auto* s = node.as_string()) return InputValue::of(s->get());
  if (const auto* a = node.as_array()) {
    std::vector<InputValue> items;
    for (const toml::node& item : *a) items.push_back(input_of(item));
    return InputValue::of(std::move(items));
  }
  if (node.is_table()) {
    InputValue v;
    v.kind = InputValue::Kind::kTable;
    return v;
  }
  std::ostringstream os;
  node.visit([&os](const auto& n) { os << n; });  // a date or a time
  return InputValue::other(os.str());
}

std::string node_text(const toml::node& node) { return render(input_of(node)); }

std::string where_of(const toml::node& node, const std::string& origin) {
  const auto& src = node.source();
  if (origin.empty()) return "";
  if (src.begin.line == 0) return origin + ": ";
  return fmt::format("{}:{}: ", origin, src.begin.line);
}

void apply_override(const std::string& text, Scenario& scenario) {
  // One key, one value: a line break (or any other control character) would let the
  // TOML parser read more than the one key shown.
  const auto control = std::find_if(text.begin(), text.end(), [](char c) {
    return (static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f;
  });
  if (control != text.end())
    throw ConfigError(fmt::format("--set {:?}: a control character (code {}) in an override; expected one "
                                  "section.key=value on one line",
                                  text, static_cast<int>(static_cast<unsigned char>(*control))));
  const std::string where = "--set " + text + ": ";
  const auto eq = text.find('=');
  const auto dot = text.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq)
    throw ConfigError(where + "expected section.key=value");
  const std::string key = trim(text.substr(0, eq));
  const std::string value = trim(text.substr(eq + 1));
  const KeyPath path = find_key(key, where);
  // The value is a TOML literal; a bare word (sign, rk4) is taken as a string.
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    parsed = toml::table{{"v", value}};
  }
  if (parsed.size() != 1 || !parsed.contains("v")) throw ConfigError(where + "expected one value");
  set_value(scenario, path, input_of(*parsed.get("v")), where);
}

std::vector<ConfigKeyInfo> config_keys() {
  const Scenario defaults;
  std::vector<ConfigKeyInfo> out, aliases;
  for (const std::string& section : scenario_sections())
    for (const ScenarioKey& k : scenario_keys())
      if (k.section == section) {
        ConfigKeyInfo info{k.full_name(), type_name(k), format_value(k.get(defaults)), k.doc, k.is_alias(), k.alias_of};
        (k.is_alias() ? aliases : out).push_back(std::move(info));
      }
  out.insert(out.end(), aliases.begin(), aliases.end());
  return out;
}

std::string read_config_file(const std::filesystem::path& file) {
  namespace fs = std::filesystem;
  // stat first: opening a FIFO for reading would block until a writer comes.
  std::error_code ec;
  const fs::file_status status = fs::status(file, ec);
  if (!fs::exists(status)) throw ConfigError(fmt::format("{}: no such configuration file", file.string()));
  if (!fs::is_regular_file(status))
    throw ConfigError(fmt::format("{}: not a regular file; expected a TOML configuration file", file.string()));
  const auto size = fs::file_size(file, ec);
  if (!ec && size > kMaxConfigBytes)
    throw ConfigError(fmt::format("{}: {} bytes, expected a configuration file of at most {} bytes", file.string(), size,
                                  kMaxConfigBytes));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(fmt::format("{}: cannot read the configuration file", file.string()));
  std::string text;
  text.resize(kMaxConfigBytes + 1);
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxConfigBytes)
    throw ConfigError(fmt::format("{}: expected a configuration file of at most {} bytes", file.string(), kMaxConfigBytes));
  return text;
}

LoadedConfig load_config(const std::optional<std::filesystem::path>& file, const std::vector<std::string>& overrides,
                         const Scenario& base) {
  if (!file) return load_config_text(std::nullopt, {}, overrides, base);
  return load_config_text(read_config_file(*file), file->string(), overrides, base);
}

LoadedConfig load_config_text(const std::optional<std::string>& text, const std::string& origin,
                              const std::vector<std::string>& overrides, const Scenario& base) {
  toml::table root;  // no file: no table, the overrides alone
  if (text) {
    try {
      root = toml::parse(*text, origin);
    } catch (const toml::parse_error& e) {
      throw ConfigError(fmt::format("{}:{}: TOML syntax error: {}", origin, e.source().begin.line, e.description()));
    }
  }
  return load_config_table(root, text.value_or(""), origin, overrides, {}, base);
}

void apply_config_text(Scenario& scenario, const std::string& toml_text, const std::string& origin) {
  toml::table root;
  try {
    root = toml::parse(toml_text, origin);
  } catch (const toml::parse_error& e) {
    const std::string where = origin.empty() ? "" : fmt::format("{}:{}: ", origin, e.source().begin.line);
    throw ConfigError(fmt::format("{}TOML syntax error: {}", where, e.description()));
  }
  apply_table(root, scenario, origin);
}

LoadedConfig load_config_table(const toml::table& root, const std::string& source_text, const std::string& origin,
                               const std::vector<std::string>& overrides, const std::vector<std::string>& skip,
                               const Scenario& base) {
  LoadedConfig cfg;
  cfg.scenario = base;
  cfg.source_text = source_text;
  apply_table(root, cfg.scenario, origin, skip);
  for (const auto& o : overrides) {
    apply_override(o, cfg.scenario);
    cfg.source_text += "\n# --set " + o;
  }
  read_table_files(cfg.scenario, folder_of(origin));
  validate(cfg.scenario);
  cfg.effective_text = effective_config_text(cfg.scenario);
  return cfg;
}

std::string effective_config_text(const Scenario& scenario) {
  std::string out;
  for (const auto& section : scenario_sections()) {
    out += (out.empty() ? "[" : "\n[") + section + "]\n";
    for (const auto& k : scenario_keys())
      if (k.section == section && k.written(scenario)) out += k.name + " = " + format_value(k.get(scenario)) + "\n";
  }
  return out;
}

}  // namespace quadsim::config
