#include "quadsim/fuzz/sweep_input.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/sweep/sweep_spec.hpp"
#include "quadsim/config/sweep.hpp"
#include "quadsim/fuzz/config_input.hpp"

namespace quadsim::fuzz {

namespace {

[[noreturn]] void bug(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_sweep: %s\n%s\n", what, detail.c_str());
  std::abort();
}

// An upper bound of the runs the text asks for (samples x the grid's level counts),
// read before the loader checks them; 0 when the text is not TOML (the loader then
// reports the syntax error).
double runs_asked(const std::string& text) {
  toml::table root;
  try {
    root = toml::parse(text);
  } catch (const toml::parse_error&) {
    return 0.0;
  }
  const toml::table* sweep = root["sweep"].as_table();
  if (sweep == nullptr) return 0.0;
  double runs = 1.0;
  if (const auto* samples = sweep->get("samples"))
    if (const auto* n = samples->as_integer()) runs = std::max(1.0, static_cast<double>(n->get()));
  const auto levels = [&runs](const toml::node* axes) {
    if (const toml::table* t = axes ? axes->as_table() : nullptr)
      for (auto&& [name, axis] : *t) {
        if (const auto* list = axis.as_array()) runs *= std::max<double>(1.0, static_cast<double>(list->size()));
        if (const auto* table = axis.as_table()) runs *= std::max<double>(1.0, static_cast<double>(table->size()));
      }
  };
  levels(sweep->get("grid"));
  if (const toml::table* variants = sweep->get("variants") ? sweep->get("variants")->as_table() : nullptr)
    runs *= std::max<double>(1.0, static_cast<double>(variants->size()));
  return runs;
}

}  // namespace

bool check_sweep_input(std::string_view bytes) {
  const ConfigInput input = split_input(bytes);
  const std::string text = input.file_text.value_or("");
  if (runs_asked(text) > kMaxFuzzedRuns) return false;
  config::SweepConfig cfg;
  try {
    cfg = config::load_sweep_config(text, "fuzz.toml", input.overrides);
  } catch (const ConfigError&) {
    return false;
  }
  // What was accepted runs: the first, last and a middle run expand into scenarios
  // that pass validation, and the specification describes itself.
  const long total = cfg.spec.runs();
  if (total <= 0) bug("an accepted specification has no runs", text);
  for (const long i : {0L, total / 2, total - 1}) {
    const SweepRun run = expand(cfg.spec, i);
    try {
      validate(run.scenario);
    } catch (const ConfigError& e) {
      bug("a run of an accepted specification does not validate", std::string(e.what()) + "\n" + text);
    }
  }
  if (describe_axes(cfg.spec).empty()) bug("an accepted specification describes nothing", text);
  return true;
}

}  // namespace quadsim::fuzz
