#include "quadsim/fuzz/config_input.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "quadsim/config/attributes.hpp"
#include "quadsim/config/toml.hpp"

namespace quadsim::fuzz {

namespace {

constexpr std::size_t kMaxOverrides = 16;

[[noreturn]] void bug(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_config: %s\n%s\n", what, detail.c_str());
  std::abort();
}

}  // namespace

ConfigInput split_input(std::string_view bytes) {
  ConfigInput input;
  std::size_t begin = 0;
  for (std::size_t part = 0; begin <= bytes.size() && input.overrides.size() < kMaxOverrides; ++part) {
    const std::size_t end = std::min(bytes.find('\0', begin), bytes.size());
    const std::string text(bytes.substr(begin, end - begin));
    if (part == 0) {
      if (!text.empty()) input.file_text = text;
    } else {
      input.overrides.push_back(text);
    }
    if (end == bytes.size()) break;
    begin = end + 1;
  }
  return input;
}

bool check_config_input(std::string_view bytes) {
  const ConfigInput input = split_input(bytes);
  config::LoadedConfig cfg;
  try {
    cfg = config::load_config_text(input.file_text, "fuzz.toml", input.overrides);
  } catch (const ConfigError&) {
    return false;
  }
  // What was accepted is a configuration the binaries can run and write back.
  config::LoadedConfig again;
  try {
    again = config::load_config_text(cfg.effective_text, "effective.toml", {});
  } catch (const ConfigError& e) {
    bug("the effective configuration of an accepted input is refused", std::string(e.what()) + "\n" + cfg.effective_text);
  }
  if (again.effective_text != cfg.effective_text)
    bug("the effective configuration does not load back to itself", cfg.effective_text + "\n---\n" + again.effective_text);
  const OutputEstimate estimate = estimated_output(cfg.scenario, true);
  if (!(std::isfinite(estimate.bytes) && estimate.bytes > 0.0) || step_budget(cfg.scenario) <= 0)
    bug("an accepted configuration has no finite size or budget", cfg.effective_text);
  (void)config::scenario_attributes(cfg.scenario);
  return true;
}

}  // namespace quadsim::fuzz
