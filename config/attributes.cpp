#include "quadsim/config/attributes.hpp"

#include <fmt/format.h>

namespace quadsim::config {

Attributes scenario_attributes(const Scenario& scenario) {
  Attributes attrs;
  for (const ScenarioKey& k : scenario_keys()) {
    if (!k.written(scenario)) continue;
    KeyValue v = k.get(scenario);
    // The metrics window as the window in effect ([t_final / 2, t_final] for the default,
    // an empty metrics.window): the attribute says on what the run's metrics.* were taken,
    // and reads back as the same window for this run.
    if (k.full_name() == "metrics.window") {
      const std::array<double, 2> w = metrics_window(scenario);
      v = std::vector<double>{w[0], w[1]};
    }
    attrs.emplace_back(k.full_name(), std::visit([](const auto& x) -> AttributeValue { return x; }, v));
  }
  return attrs;
}

Scenario scenario_from_attributes(const Hdf5Reader& file, const std::string& group) {
  Scenario s;
  std::vector<PendingValue> values;
  for (const ScenarioKey& k : scenario_keys()) {
    const std::string name = k.full_name();
    const std::optional<AttributeValue> value = file.attribute(group, name);
    if (!value) continue;
    InputValue input = std::visit([](const auto& x) { return input_of(KeyValue(x)); }, *value);
    // A number written as an array of one (h5py writes np.array([x]) so) is that number.
    if ((k.type == KeyType::kFloat || k.type == KeyType::kInteger) && input.kind == InputValue::Kind::kArray &&
        input.items.size() == 1)
    {
      InputValue number = input.items.front();
      input = std::move(number);
    }
    values.push_back({KeyPath{&k, -1}, std::move(input), fmt::format("{}:{}: attribute ", file.path().string(), group)});
  }
  // Old files have aliases beside nothing; a key written beside its alias wins.
  try {
    set_values(s, values);
  } catch (const ConfigError& e) {
    throw ResultsFileError(e.what());
  }
  // The default window was written as the window in effect (scenario_attributes): it reads
  // back as the default, so that the configuration follows t_final as before.
  if (const std::array<double, 2> half = {0.5 * s.t_final, s.t_final};
      s.metrics_window == std::vector<double>{half[0], half[1]})
    s.metrics_window.clear();
  return s;
}

}  // namespace quadsim::config
