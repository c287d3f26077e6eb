// The configuration layer (docs/configuration.md): every key round-trips through the TOML
// and the HDF5 back ends bit for bit (each key set to a value other than its default, its
// component's kind chosen where it is a component's parameter); element keys work in
// every front end; the files written before the components existed load as the same
// scenario; an unknown key names the nearest one at its level.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "quadsim/config/attributes.hpp"
#include "quadsim/config/sweep.hpp"
#include "quadsim/config/toml.hpp"
#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/models/disturbance.hpp"

namespace quadsim {
namespace {

namespace fs = std::filesystem;

// A value of the key's type other than its default that passes the key's checks.
KeyValue other_value(const ScenarioKey& key, const KeyValue& current) {
  const auto shift = [&](double v) {
    switch (key.check) {
      case ValueCheck::kPositive: return v > 0.0 ? v * 1.3 + 0.1 : 0.7;
      case ValueCheck::kNonNegative: return v + 0.1;
      default: return v + 0.3;
    }
  };
  switch (key.type) {
    case KeyType::kFloat: return shift(std::get<double>(current));
    case KeyType::kInteger: return std::get<long>(current) + 3;
    case KeyType::kText: return std::string("some/file.csv");
    case KeyType::kChoice: {
      const std::vector<std::string> names = key.choices();
      const std::string now = std::get<std::string>(current);
      for (const std::string& n : names)
        if (n != now) return n;
      return now;
    }
    case KeyType::kFloats: {
      if (key.full_name() == "metrics.window") return std::vector<double>{1.5, 3.25};  // empty or [t_a, t_b]
      std::vector<double> v = std::get<std::vector<double>>(current);
      if (v.empty()) v = std::vector<double>(std::max<std::size_t>(key.min_size, 3), 0.0);
      for (std::size_t i = 0; i < v.size(); ++i) v[i] = shift(v[i]) + 0.01 * static_cast<double>(i);
      return v;
    }
  }
  return current;
}

// The scenario with the key at another value: a component's parameter with its kind
// chosen (reference.<kind>.p, disturbance.<channel>.<kind>.p).
Scenario with_other_value(const ScenarioKey& key, KeyValue& value) {
  Scenario s;
  const std::string name = key.full_name();
  const auto dot = [&](std::size_t from) { return name.find('.', from); };
  if (key.section == "reference" && key.name != "kind") {
    set_key(s, "reference.kind", key.name.substr(0, key.name.find('.')));
  } else if (key.section == "disturbance" && key.name.find(".kind") == std::string::npos) {
    const std::size_t a = dot(0) + 1, b = dot(a) + 1, c = dot(b);
    set_key(s, name.substr(0, b) + "kind", name.substr(b, c - b));
  }
  value = other_value(key, key.get(s));
  key.set(s, value);
  return s;
}

std::vector<const ScenarioKey*> keys_of_the_configuration() {
  std::vector<const ScenarioKey*> keys;
  for (const ScenarioKey& k : scenario_keys())
    if (!k.is_alias()) keys.push_back(&k);
  return keys;
}

TEST(ConfigLayer, EveryKeyRoundTripsThroughToml) {
  int checked = 0;
  for (const ScenarioKey* key : keys_of_the_configuration()) {
    KeyValue value;
    const Scenario s = with_other_value(*key, value);
    ASSERT_TRUE(key->written(s)) << key->full_name();
    Scenario back;
    config::apply_config_text(back, config::effective_config_text(s), "effective.toml");
    EXPECT_EQ(key->get(back), value) << key->full_name();
    EXPECT_EQ(config::effective_config_text(back), config::effective_config_text(s)) << key->full_name();
    ++checked;
  }
  EXPECT_GT(checked, 150);
}

TEST(ConfigLayer, EveryKeyRoundTripsThroughHdf5Attributes) {
  const fs::path path = fs::temp_directory_path() / ("quadsim_attributes_" + std::to_string(::getpid()) + ".h5");
  fs::remove(path);
  std::vector<std::pair<const ScenarioKey*, KeyValue>> cases;
  {
    ResultsFile file = ResultsFile::create(path, false);
    file.create_group("/runs");
    for (const ScenarioKey* key : keys_of_the_configuration()) {
      KeyValue value;
      const Scenario s = with_other_value(*key, value);
      const std::string group = "/runs/k" + std::to_string(cases.size());
      file.create_group(group);
      file.set_attributes(group, config::scenario_attributes(s));
      cases.emplace_back(key, value);
    }
    file.commit();
  }
  const Hdf5Reader reader(path);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto& [key, value] = cases[i];
    const Scenario back = config::scenario_from_attributes(reader, "/runs/k" + std::to_string(i));
    EXPECT_EQ(key->get(back), value) << key->full_name();
  }
  fs::remove(path);
}

// The element key "controller.c[3]" in TOML (quoted), --set, and the key table.
TEST(ConfigLayer, ElementKeysWorkEverywhere) {
  const config::LoadedConfig by_set = config::load_config(std::nullopt, {"controller.c[3]=3"});
  EXPECT_EQ(by_set.scenario.controller.c[3], 3.0);
  EXPECT_EQ(by_set.scenario.controller.c[2], 10.0);
  Scenario by_file;
  config::apply_config_text(by_file, "[controller]\n\"c[3]\" = 3\n", "f.toml");
  EXPECT_EQ(by_file.controller.c, by_set.scenario.controller.c);
  try {
    config::load_config(std::nullopt, {"controller.c[6]=1"});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.c has 6 elements, indices 0..5"), std::string::npos) << e.what();
  }
  EXPECT_THROW(config::load_config(std::nullopt, {"controller.epsilon[0]=1"}), ConfigError);  // not an array
}

// Files written before the components existed (tests/data/configs_before_components:
// the shipped paper.toml and robustness.toml of that time, with reference.radius,
// scenario.disturbance_amplitude, ...) load as the same scenarios as today's.
TEST(ConfigLayer, FilesWrittenBeforeTheComponentsLoadTheSame) {
  const fs::path old_dir = fs::path(QUADSIM_SOURCE_DIR) / "tests/data/configs_before_components";
  const fs::path new_dir = fs::path(QUADSIM_SOURCE_DIR) / "experiments/configs";
  EXPECT_EQ(config::load_config(old_dir / "paper.toml", {}).effective_text,
            config::load_config(new_dir / "paper.toml", {}).effective_text);
  const config::SweepConfig old_sweep = config::load_sweep_file(old_dir / "robustness.toml", {});
  const config::SweepConfig new_sweep = config::load_sweep_file(new_dir / "robustness.toml", {});
  EXPECT_EQ(old_sweep.base.effective_text, new_sweep.base.effective_text);
  EXPECT_EQ(describe_axes(old_sweep.spec), describe_axes(new_sweep.spec));
  for (const long run : {0L, 7L, old_sweep.spec.runs() - 1})
    EXPECT_EQ(config::effective_config_text(expand(old_sweep.spec, run).scenario),
              config::effective_config_text(expand(new_sweep.spec, run).scenario))
        << run;
  // The old keys set what they always set: the helix's, and all six sinusoids'.
  const Scenario s = config::load_config(std::nullopt, {"reference.radius=2.5", "scenario.disturbance_amplitude=0.5",
                                                        "scenario.disturbance_frequency=3"})
                         .scenario;
  EXPECT_EQ(std::get<double>(get_key(s, "reference.helix.radius")), 2.5);
  for (const std::string_view ch : kDisturbanceChannels) {
    EXPECT_EQ(std::get<double>(get_key(s, "disturbance." + std::string(ch) + ".sinusoid.amplitude")), 0.5) << ch;
    EXPECT_EQ(std::get<double>(get_key(s, "disturbance." + std::string(ch) + ".sinusoid.frequency")), 3.0) << ch;
  }
  // and are not written: results files carry the keys themselves.
  EXPECT_EQ(config::effective_config_text(s).find("disturbance_amplitude"), std::string::npos);
}

// The particular wins over the general whatever the order of a file (a TOML table's keys
// come sorted: reference.radius after reference.helix, [scenario] after [disturbance]):
// a key over its alias, one channel over all of them, an element over its array.
TEST(ConfigLayer, KeysWinOverTheirAliasesInAnyOrder) {
  Scenario s;
  config::apply_config_text(s,
                            "[reference]\nhelix.radius = 2.0\nradius = 3.0\n"
                            "[disturbance]\nx.sinusoid.amplitude = 0.25\nall.sinusoid.frequency = 2.0\n"
                            "[scenario]\ndisturbance_amplitude = 1.5\ndisturbance_frequency = 4.0\n"
                            "[controller]\n\"c[1]\" = 7.0\nc = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]\n",
                            "order.toml");
  EXPECT_EQ(std::get<double>(get_key(s, "reference.helix.radius")), 2.0);
  EXPECT_EQ(std::get<double>(get_key(s, "disturbance.x.sinusoid.amplitude")), 0.25);
  EXPECT_EQ(std::get<double>(get_key(s, "disturbance.y.sinusoid.amplitude")), 1.5);
  // disturbance.all.* is the newer spelling of the all-channel alias: it wins over scenario.*
  EXPECT_EQ(std::get<double>(get_key(s, "disturbance.z.sinusoid.frequency")), 2.0);
  EXPECT_EQ(s.controller.c, (std::array<double, 6>{1.0, 7.0, 3.0, 4.0, 5.0, 6.0}));
}

// A number stored as an array of one value (h5py writes np.array([x]) so) reads as that
// number; an array of two is an error that names the file, the group and the key.
TEST(ConfigLayer, AttributeArraysOfOneAreNumbers) {
  const fs::path path = fs::temp_directory_path() / ("quadsim_attribute_one_" + std::to_string(::getpid()) + ".h5");
  fs::remove(path);
  {
    ResultsFile file = ResultsFile::create(path, false);
    file.create_group("/runs");
    file.create_group("/runs/one");
    file.set_attributes("/runs/one", {{"scenario.t_final", std::vector<double>{12.5}},
                                      {"integrator.max_steps", std::vector<double>{4000.0}}});
    file.create_group("/runs/two");
    file.set_attributes("/runs/two", {{"scenario.t_final", std::vector<double>{12.5, 13.0}}});
    file.commit();
  }
  const Hdf5Reader reader(path);
  const Scenario one = config::scenario_from_attributes(reader, "/runs/one");
  EXPECT_EQ(one.t_final, 12.5);
  EXPECT_EQ(one.integrator_options.max_steps, 4000);
  try {
    config::scenario_from_attributes(reader, "/runs/two");
    ADD_FAILURE() << "an array of two read as a number";
  } catch (const ResultsFileError& e) {
    EXPECT_NE(std::string(e.what()).find(":/runs/two: attribute scenario.t_final = [12.5, 13.0]: expected a number"),
              std::string::npos)
        << e.what();
  }
  fs::remove(path);
}

TEST(ConfigLayer, UnknownKeysNameTheNearestAtTheirLevel) {
  const auto message = [](const std::string& set) {
    try {
      config::load_config(std::nullopt, {set});
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message("reference.waypoints.timez=[0, 1]").find("did you mean 'reference.waypoints.times'?"),
            std::string::npos);
  EXPECT_NE(message("reference.waypoints.timez=[0, 1]").find("valid keys of [reference.waypoints]: times, x, y, z, yaw"),
            std::string::npos);
  EXPECT_NE(message("disturbance.x.sinusiod.amplitude=1").find("did you mean 'disturbance.x.sinusoid.amplitude'?"),
            std::string::npos);
  EXPECT_NE(message("disturbance.w.kind=none").find("valid keys of [disturbance]: phi, theta, psi, x, y, z, all"),
            std::string::npos);
}

}  // namespace
}  // namespace quadsim
