#pragma once
// What the configuration fuzz target checks, for one input: the TOML
// loader with --set overrides, as the binaries call it (docs/testing.md §4).

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace quadsim::fuzz {

// An input is the text of a configuration file, then --set overrides, separated by NUL
// bytes: "<toml>\0<override>\0<override>...". An empty first part means no file; at
// most 16 overrides are taken.
struct ConfigInput {
  std::optional<std::string> file_text;
  std::vector<std::string> overrides;
};
ConfigInput split_input(std::string_view bytes);

// Loads the input as the binaries do (config::load_config_text). Returns true when it
// loads, false when it is refused with a ConfigError. Any other exception propagates,
// and a loaded configuration that does not survive its own round trip (the effective
// text loads back to the same text, the output estimate is finite) aborts: both are
// bugs the fuzzer reports.
bool check_config_input(std::string_view bytes);

}  // namespace quadsim::fuzz
