// Inputs of the fuzz targets (fuzz/config_input.hpp, fuzz/sweep_input.hpp) as regression
// tests: every file of fuzz/regressions/<target>/ is loaded through the same harness and
// must load (name ending .loads) or be refused with ConfigError (.refused), with no other
// exception and no abort; the seeds must load; the dictionaries name every key.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "quadsim/config/toml.hpp"
#include "quadsim/fuzz/config_input.hpp"
#include "quadsim/fuzz/sweep_input.hpp"

namespace quadsim {
namespace {

namespace fs = std::filesystem;

std::string contents(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

const fs::path kSource = QUADSIM_SOURCE_DIR;

bool is_sweep_specification(const std::string& text) { return text.find("[sweep]") != std::string::npos; }

void expect_recorded_outcomes(const std::string& target, bool (*check)(std::string_view), int at_least) {
  int inputs = 0;
  for (const auto& entry : fs::directory_iterator(kSource / "fuzz/regressions" / target)) {
    const std::string name = entry.path().filename().string();
    const bool loads = entry.path().extension() == ".loads";
    ASSERT_TRUE(loads || entry.path().extension() == ".refused") << name << ": name it .loads or .refused";
    EXPECT_EQ(check(contents(entry.path())), loads) << target << "/" << name;
    ++inputs;
  }
  EXPECT_GE(inputs, at_least) << target;
}

TEST(FuzzRegressions, EveryInputLoadsOrIsRefusedAsRecorded) {
  expect_recorded_outcomes("config", fuzz::check_config_input, 9);
  expect_recorded_outcomes("sweep", fuzz::check_sweep_input, 7);
}

// The seeds of each target: its corpus folder, and the shipped configurations (those
// with a [sweep] table seed the sweep target, the others the configuration target).
TEST(FuzzRegressions, TheSeedsLoad) {
  int config = 0, sweep = 0;
  for (const fs::path& folder : {kSource / "fuzz/corpus/config", kSource / "fuzz/corpus/sweep", kSource / "experiments/configs"})
    for (const auto& entry : fs::directory_iterator(folder)) {
      const std::string text = contents(entry.path());
      const bool for_sweep = folder.filename() == "sweep" || (folder.filename() == "configs" && is_sweep_specification(text));
      EXPECT_TRUE(for_sweep ? fuzz::check_sweep_input(text) : fuzz::check_config_input(text)) << entry.path();
      ++(for_sweep ? sweep : config);
    }
  EXPECT_GE(config, 4);
  EXPECT_GE(sweep, 3);
}

TEST(FuzzRegressions, InputsSplitAtNulBytes) {
  constexpr char kBytes[] = "[scenario]\0a.b=1\0\0c.d=2";
  const fuzz::ConfigInput input = fuzz::split_input(std::string(kBytes, sizeof kBytes - 1));
  EXPECT_EQ(input.file_text, "[scenario]");
  EXPECT_EQ(input.overrides, (std::vector<std::string>{"a.b=1", "", "c.d=2"}));
  EXPECT_FALSE(fuzz::split_input(std::string("\0x.y=1", 6)).file_text);
}

TEST(FuzzRegressions, DictionaryNamesEveryKey) {
  const std::string dict = contents(kSource / "fuzz/config.dict");
  for (const auto& key : config::config_keys()) {
    const std::string short_name = key.name.substr(key.name.find('.') + 1);
    EXPECT_NE(dict.find("\"" + short_name + "\""), std::string::npos) << key.name << " is not in fuzz/config.dict";
  }
  const std::string sweep_dict = contents(kSource / "fuzz/sweep.dict");
  for (const char* key : {"seed", "samples", "save_trajectories", "variants", "grid", "random", "distribution"})
    EXPECT_NE(sweep_dict.find(std::string(1, '"').append(key).append(1, '"')), std::string::npos)
        << key << " is not in fuzz/sweep.dict";
}

}  // namespace
}  // namespace quadsim
