#pragma once
// A sweep specification file (docs/sweeps.md §2), the configuration layer's: a
// configuration (every section and key of `simulate`, the same checks and messages) plus
// a [sweep] table of grid axes,
// variants, random axes, seed, sample count and trajectory selection.

#include <filesystem>
#include <string>
#include <vector>

#include "quadsim/engine/sweep/sweep_spec.hpp"
#include "quadsim/config/toml.hpp"

namespace quadsim::config {

struct SweepConfig {
  SweepSpec spec;
  LoadedConfig base;      // the configuration part: base scenario, its texts
  std::string spec_text;  // the file as given, then one "# --set KEY=VALUE" line per override
  // What it was read from: the file's text, its name, the overrides in order.
  std::string file_text;
  std::string origin;
  std::vector<std::string> overrides;
};

// Parses and checks a whole specification (engine's check(): every run validated).
// Throws ConfigError naming the file, line, key and value; with an empty origin (a
// specification made in memory) the messages carry no location.
SweepConfig load_sweep_config(const std::string& text, const std::string& origin,
                              const std::vector<std::string>& overrides, const CheckProgress& progress = {});
SweepConfig load_sweep_file(const std::filesystem::path& file, const std::vector<std::string>& overrides,
                            const CheckProgress& progress = {});

}  // namespace quadsim::config
