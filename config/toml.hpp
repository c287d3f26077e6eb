#pragma once
// The TOML back end of the configuration layer (docs/configuration.md): a Scenario read
// from TOML files and `--set section.key=value` overrides (element keys included:
// `--set controller.c[3]=3`), written back as the effective-configuration text of results
// files, and documented by `--list-keys`.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "quadsim/config/value.hpp"
#include "quadsim/engine/scenario.hpp"

namespace quadsim::config {

struct ConfigKeyInfo {
  std::string name;  // "section.key"
  std::string type;  // "float", "integer", "one of a, b", "array of 6 floats", "string", ...
  std::string default_value;
  std::string doc;
  bool alias = false;  // a documented alias (alias_of names its target)
  std::string alias_of;
};

// Every key, in documentation order, with its default (the paper scenario), then the aliases.
std::vector<ConfigKeyInfo> config_keys();

struct LoadedConfig {
  Scenario scenario;
  std::string source_text;     // the file as given (empty without a file) + the overrides
  std::string effective_text;  // every key with its value, as TOML
};

// Starts from `base` (default: the paper scenario), applies the file (if any), then
// each override "section.key=value" in order (value is a TOML literal; a bare word is
// taken as a string; one line, no control characters), reads the table files it names
// (config/tables.hpp; relative to the file's folder) and validates everything
// (quadsim::validate). Throws ConfigError, for any input: a file that is not a regular
// file (a FIFO, a directory) or is larger than kMaxConfigBytes is refused without being
// opened for reading.
LoadedConfig load_config(const std::optional<std::filesystem::path>& file, const std::vector<std::string>& overrides,
                         const Scenario& base = Scenario{});
// The same from the configuration text itself (origin names it in messages).
LoadedConfig load_config_text(const std::optional<std::string>& text, const std::string& origin,
                              const std::vector<std::string>& overrides, const Scenario& base = Scenario{});
// The configuration sections of an already parsed document: every table but those named
// in `skip`, then the overrides; validated. source_text is recorded as given.
LoadedConfig load_config_table(const toml::table& root, const std::string& source_text, const std::string& origin,
                               const std::vector<std::string>& overrides, const std::vector<std::string>& skip,
                               const Scenario& base = Scenario{});

// Applies a TOML document given as text onto scenario, key by key, with the messages
// load_config gives for a file: they start with "<origin>:<line>: " (no location when
// origin is empty). Does not validate the relations between keys (quadsim::validate).
void apply_config_text(Scenario& scenario, const std::string& toml_text, const std::string& origin);
// One override "section.key=value" ("--set <text>: " in messages).
void apply_override(const std::string& text, Scenario& scenario);

inline constexpr std::size_t kMaxConfigBytes = 1 << 20;  // 1 MiB
// The text of a configuration file, with load_config's checks.
std::string read_config_file(const std::filesystem::path& file);

// Every key the scenario's configuration has as TOML text (sections in documentation order).
std::string effective_config_text(const Scenario& scenario);

// A TOML value as an InputValue.
InputValue input_of(const toml::node& node);
// "<origin>:<line>: " for a node read from a file, "<origin>: " otherwise, "" without origin.
std::string where_of(const toml::node& node, const std::string& origin);
// A TOML value as written in messages (render(input_of(node))).
std::string node_text(const toml::node& node);

}  // namespace quadsim::config
