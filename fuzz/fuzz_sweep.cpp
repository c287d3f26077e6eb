// libFuzzer target: the sweep specification loader with --set overrides (input format:
// fuzz/config_input.hpp). Every input must load or be refused with ConfigError.
//   scripts/fuzz.sh 60          # every target for 60 s, seeded from experiments/configs
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "quadsim/fuzz/sweep_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  quadsim::fuzz::check_sweep_input(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
