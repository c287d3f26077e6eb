#pragma once
// What the sweep-specification fuzz target checks, for one input: the loader of a
// sweep specification with --set overrides, as the `sweep` binary calls it
// (docs/testing.md §4). The input format is the configuration target's
// (fuzz/config_input.hpp): "<specification>\0<override>\0...".

#include <string_view>

namespace quadsim::fuzz {

// Specifications of more runs than this are not loaded: the loader validates every
// run's scenario before any run starts, a cost linear in the runs that a fuzzer would
// report as a hang for a few-byte input such as samples = 100000000.
inline constexpr double kMaxFuzzedRuns = 10000;

// Loads the input as the sweep binary does (config::load_sweep_config). Returns true when
// it loads, false when it is refused with a ConfigError (or has too many runs to
// check). Any other exception propagates, and an accepted specification whose runs do
// not expand into valid scenarios, or whose description is empty, aborts.
bool check_sweep_input(std::string_view bytes);

}  // namespace quadsim::fuzz
