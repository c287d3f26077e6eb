#include "quadsim/config/sweep.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

namespace quadsim::config {

namespace {

std::optional<double> number_of(const toml::node& node) {
  if (auto f = node.as_floating_point()) return f->get();
  if (auto i = node.as_integer()) return static_cast<double>(i->get());
  return std::nullopt;
}


// One `section.key = value` of a table whose keys may be written dotted
// (controller.reaching_law = ...), quoted ("controller.c[3]" = ...) or as nested tables.
struct Entry {
  std::string path;
  const toml::node* node;
  toml::source_position position;
};

// "<origin>: ", or nothing for a text without a name (a Python dict): the messages of a
// specification made in memory carry no location, as those of a configuration do.
std::string prefix_of(const std::string& origin) { return origin.empty() ? "" : origin + ": "; }

bool before(const toml::source_position& a, const toml::source_position& b) {
  return a.line != b.line ? a.line < b.line : a.column < b.column;
}

// The entries of a [sweep.*] table: a key (or element) path and its value, the path
// written dotted (controller.reaching_law = ...), quoted ("controller.c[3]" = ...) or as
// nested tables; a table is walked until its path names a key (a random axis's value is
// a table itself).
void flatten(const toml::table& table, const std::string& prefix, const std::string& table_name,
             const std::string& origin, std::vector<Entry>& out) {
  for (auto&& [k, v] : table) {
    const std::string path = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const bool names_a_key = path.find('.') != std::string::npos && parse_key_path(path, where_of(v, origin));
    if (names_a_key || !v.is_table()) {
      if (path.find('.') == std::string::npos)
        throw ConfigError(fmt::format("{}{}.{}: expected \"section.key\" = ... (a configuration key such as "
                                      "controller.q0 or controller.c[3])",
                                      where_of(v, origin), table_name, path));
      out.push_back({path, &v, v.source().begin});
    } else {
      flatten(*v.as_table(), path, table_name, origin, out);
    }
  }
}

// The key a path sets, through an alias to the key it stands for.
const ScenarioKey* target_of(const ScenarioKey* key) {
  if (key == nullptr || !key->is_alias()) return key;
  const std::optional<KeyPath> target = parse_key_path(key->alias_of);
  return target ? target->key : key;
}

// A --set of a key that an axis sets: the axis would win in every run, and the --set
// would change nothing without a word. Refused, naming both.
void refuse_overrides_of_axes(const SweepSpec& spec, const std::vector<std::string>& overrides) {
  for (const std::string& o : overrides) {
    std::string key = o.substr(0, o.find('='));
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t") + 1);
    const std::optional<KeyPath> set = parse_key_path(key);
    if (!set) continue;  // the configuration layer has refused an unknown key already
    const auto overlaps = [&](const KeyPath& axis) {
      return target_of(axis.key) == target_of(set->key) &&
             (axis.element < 0 || set->element < 0 || axis.element == set->element);
    };
    const auto refuse = [&](const std::string& axis) {
      throw ConfigError(fmt::format("--set {}: {} is also set by the sweep's axis {}, which wins in every run; remove "
                                    "the --set or the axis",
                                    o, set->name(), axis));
    };
    for (const GridAxis& g : spec.grid)
      for (const auto& level : g.levels)
        for (const Setting& setting : level)
          if (overlaps(setting.path)) refuse(g.variant ? "sweep.variants" : "sweep.grid." + g.name);
    for (const RandomAxis& r : spec.random)
      if (overlaps(r.path)) refuse("sweep.random." + r.path.name());
  }
}

int integer_of(const toml::node& node, const std::string& name, long min, const std::string& origin) {
  const auto* i = node.as_integer();
  if (!i || i->get() < min || i->get() > std::numeric_limits<int>::max())
    throw ConfigError(fmt::format("{}{} = {}: expected an integer from {} to {}", where_of(node, origin), name,
                                  node_text(node), min, std::numeric_limits<int>::max()));
  return static_cast<int>(i->get());
}

FieldValue value_of(const KeyPath& path, const toml::node& node, const std::string& where) {
  FieldValue v;
  if (path.element >= 0) {
    const auto n = number_of(node);
    if (!n) throw ConfigError(fmt::format("{}{} = {}: expected a number", where, path.name(), node_text(node)));
    check_element(*path.key, static_cast<std::size_t>(path.element), *n, where);
    v.number = *n;
    return v;
  }
  const KeyValue value = key_value(*path.key, input_of(node), where);
  if (auto d = std::get_if<double>(&value)) {
    v.number = *d;
  } else if (auto l = std::get_if<long>(&value)) {
    v.number = static_cast<double>(*l);
  } else if (auto s = std::get_if<std::string>(&value)) {
    v.kind = path.key->type == KeyType::kChoice ? FieldValue::Kind::kEnum : FieldValue::Kind::kText;
    v.text = *s;
    if (path.key->type == KeyType::kChoice) {
      const std::vector<std::string> names = path.key->choices();
      v.enum_index = static_cast<std::size_t>(std::find(names.begin(), names.end(), *s) - names.begin());
    }
  } else {
    v.kind = FieldValue::Kind::kArray;
    v.array = std::get<std::vector<double>>(value);
  }
  return v;
}

GridAxis grid_axis(const Entry& e, const std::string& origin) {
  const std::string where = where_of(*e.node, origin);
  GridAxis axis;
  axis.name = e.path;
  const KeyPath path = find_key(e.path, where);
  axis.name = path.name();
  const auto* list = e.node->as_array();
  if (!list)
    throw ConfigError(fmt::format("{}sweep.grid.{} = {}: expected a list of values, e.g. [1.0, 2.0]", where, e.path,
                                  node_text(*e.node)));
  if (list->empty()) throw ConfigError(fmt::format("{}sweep.grid.{}: an empty list of values", where, e.path));
  for (const toml::node& item : *list) {
    const FieldValue v = value_of(path, item, where);
    axis.levels.push_back({Setting{path, v}});
    axis.labels.push_back(value_label(path, v));
  }
  return axis;
}

RandomAxis random_axis(const Entry& e, const std::string& origin) {
  const std::string where = where_of(*e.node, origin);
  const std::string name = "sweep.random." + e.path;
  RandomAxis axis;
  axis.path = find_key(e.path, where);
  const auto* t = e.node->as_table();
  if (!t)
    throw ConfigError(fmt::format("{}{} = {}: expected a table such as {{ distribution = \"uniform\", low = 0.8, "
                                  "high = 1.2 }}",
                                  where, name, node_text(*e.node)));
  const auto* kind = t->get("distribution");
  if (!kind || !kind->as_string())
    throw ConfigError(fmt::format("{}{}: expected distribution = \"uniform\", \"normal\" or \"relative\"", where, name));
  const std::string k = kind->as_string()->get();
  std::vector<std::string> required, optional;
  Distribution& d = axis.distribution;
  if (k == "uniform") {
    d.kind = Distribution::Kind::kUniform;
    required = {"low", "high"};
  } else if (k == "normal") {
    d.kind = Distribution::Kind::kNormal;
    required = {"mean", "std"};
    optional = {"low", "high"};
  } else if (k == "relative") {
    d.kind = Distribution::Kind::kRelative;
    required = {"spread"};
  } else {
    const std::string hint = nearest(k, {"uniform", "normal", "relative"});
    throw ConfigError(fmt::format("{}{}: distribution = \"{}\": unknown{}; valid: uniform, normal, relative", where,
                                  name, k, hint.empty() ? "" : " (did you mean \"" + hint + "\"?)"));
  }
  std::vector<std::string> valid = required;
  valid.insert(valid.end(), optional.begin(), optional.end());
  for (auto&& [pk, pv] : *t) {
    const std::string p(pk.str());
    if (p == "distribution") continue;
    if (std::find(valid.begin(), valid.end(), p) == valid.end())
      throw ConfigError(fmt::format("{}{}: '{}' is not a parameter of the {} distribution; its parameters: {}",
                                    where_of(pv, origin), name, p, k, fmt::join(valid, ", ")));
    const auto v = number_of(pv);
    if (!v || !std::isfinite(*v))
      throw ConfigError(fmt::format("{}{}.{} = {}: expected a finite number", where_of(pv, origin), name, p,
                                    node_text(pv)));
    if (p == "low") d.low = *v;
    if (p == "high") d.high = *v;
    if (p == "mean") d.mean = *v;
    if (p == "std") d.std = *v;
    if (p == "spread") d.spread = *v;
  }
  for (const auto& r : required)
    if (!t->get(r)) throw ConfigError(fmt::format("{}{}: the {} distribution needs '{}'", where, name, k, r));
  return axis;
}

GridAxis variant_axis(const toml::table& variants, const std::string& origin) {
  struct Variant {
    std::string name;
    const toml::node* node;
  };
  std::vector<Variant> list;
  for (auto&& [k, v] : variants) list.push_back({std::string(k.str()), &v});
  std::sort(list.begin(), list.end(),
            [](const Variant& a, const Variant& b) { return before(a.node->source().begin, b.node->source().begin); });
  GridAxis axis;
  axis.name = "variant";
  axis.variant = true;
  for (const Variant& variant : list) {
    const std::string where = where_of(*variant.node, origin);
    const auto* t = variant.node->as_table();
    if (!t)
      throw ConfigError(fmt::format("{}sweep.variants.{} = {}: expected a table of settings, e.g. "
                                    "{{ \"controller.reaching_law\" = \"adaptive\" }}",
                                    where, variant.name, node_text(*variant.node)));
    std::vector<Entry> entries;
    flatten(*t, "", "sweep.variants." + variant.name, origin, entries);
    std::vector<Setting> settings;
    for (const Entry& e : entries) {
      const std::string w = where_of(*e.node, origin);
      const KeyPath path = find_key(e.path, w);
      settings.push_back(Setting{path, value_of(path, *e.node, w)});
    }
    axis.labels.push_back(variant.name);
    axis.levels.push_back(std::move(settings));
  }
  return axis;
}

TrajectorySelection selection_of(const toml::node& node, const std::string& origin) {
  const std::string where = where_of(node, origin);
  TrajectorySelection sel;
  if (const auto* s = node.as_string()) {
    const std::string v = s->get();
    if (v == "none") return sel;
    if (v == "failed") sel.mode = TrajectorySelection::Mode::kFailed;
    else if (v == "all") sel.mode = TrajectorySelection::Mode::kAll;
    else
      throw ConfigError(fmt::format("{}sweep.save_trajectories = \"{}\": expected \"none\", \"failed\", \"all\" or a "
                                    "list of run indices",
                                    where, v));
    return sel;
  }
  const auto* list = node.as_array();
  if (!list)
    throw ConfigError(fmt::format("{}sweep.save_trajectories = {}: expected \"none\", \"failed\", \"all\" or a list of "
                                  "run indices",
                                  where, node_text(node)));
  sel.mode = TrajectorySelection::Mode::kList;
  for (const toml::node& item : *list) {
    const auto* i = item.as_integer();
    if (!i || i->get() < 0)
      throw ConfigError(fmt::format("{}sweep.save_trajectories: {} is not a run index (an integer >= 0)", where,
                                    node_text(item)));
    sel.indices.push_back(static_cast<long>(i->get()));
  }
  std::sort(sel.indices.begin(), sel.indices.end());
  sel.indices.erase(std::unique(sel.indices.begin(), sel.indices.end()), sel.indices.end());
  return sel;
}

}  // namespace

SweepConfig load_sweep_config(const std::string& text, const std::string& origin,
                              const std::vector<std::string>& overrides, const CheckProgress& progress) {
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    const std::string where = origin.empty() ? "" : fmt::format("{}:{}: ", origin, e.source().begin.line);
    throw ConfigError(fmt::format("{}TOML syntax error: {}", where, e.description()));
  }
  const toml::node* sweep_node = root.get("sweep");
  if (!sweep_node)
    throw ConfigError(fmt::format("{}no [sweep] table: a sweep specification is a configuration plus a [sweep] table "
                                  "(docs/sweeps.md)",
                                  prefix_of(origin)));
  const auto* sweep = sweep_node->as_table();
  if (!sweep) throw ConfigError(fmt::format("{}'sweep' must be a table [sweep]", where_of(*sweep_node, origin)));

  SweepConfig cfg;
  cfg.base = load_config_table(root, text, origin, overrides, {"sweep"});
  cfg.spec_text = cfg.base.source_text;
  cfg.file_text = text;
  cfg.origin = origin;
  cfg.overrides = overrides;
  SweepSpec& spec = cfg.spec;
  spec.base = cfg.base.scenario;

  const std::vector<std::string> keys = {"seed", "samples", "save_trajectories", "variants", "grid", "random"};
  for (auto&& [k, v] : *sweep) {
    const std::string key(k.str());
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      const std::string hint = nearest(key, keys);
      throw ConfigError(fmt::format("{}unknown key 'sweep.{}'{}; valid keys of [sweep]: {}", where_of(v, origin), key,
                                    hint.empty() ? "" : " (did you mean 'sweep." + hint + "'?)", fmt::join(keys, ", ")));
    }
  }
  if (const auto* n = sweep->get("seed")) {
    const auto* i = n->as_integer();
    if (!i || i->get() < 0)
      throw ConfigError(fmt::format("{}sweep.seed = {}: expected an integer >= 0", where_of(*n, origin), node_text(*n)));
    spec.seed = static_cast<std::uint64_t>(i->get());
  }
  if (const auto* n = sweep->get("samples")) spec.samples = integer_of(*n, "sweep.samples", 1, origin);
  if (const auto* n = sweep->get("save_trajectories")) spec.save = selection_of(*n, origin);
  const auto table_of = [&](const char* name) -> const toml::table* {
    const toml::node* n = sweep->get(name);
    if (!n) return nullptr;
    if (!n->as_table())
      throw ConfigError(fmt::format("{}sweep.{} must be a table [sweep.{}]", where_of(*n, origin), name, name));
    return n->as_table();
  };
  if (const auto* variants = table_of("variants"); variants && !variants->empty())
    spec.grid.push_back(variant_axis(*variants, origin));
  if (const auto* grid = table_of("grid")) {
    std::vector<Entry> entries;
    flatten(*grid, "", "sweep.grid", origin, entries);
    std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return before(a.position, b.position); });
    for (const Entry& e : entries) spec.grid.push_back(grid_axis(e, origin));
  }
  if (const auto* random = table_of("random")) {
    std::vector<Entry> entries;
    flatten(*random, "", "sweep.random", origin, entries);
    std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return before(a.position, b.position); });
    for (const Entry& e : entries) spec.random.push_back(random_axis(e, origin));
  }
  refuse_overrides_of_axes(spec, overrides);
  try {
    check(spec, progress);
  } catch (const ConfigError& e) {
    throw ConfigError(fmt::format("{}{}", prefix_of(origin), e.what()));
  }
  return cfg;
}

SweepConfig load_sweep_file(const std::filesystem::path& file, const std::vector<std::string>& overrides,
                            const CheckProgress& progress) {
  std::ifstream in(file);
  if (!in) throw ConfigError(fmt::format("{}: cannot read the sweep specification", file.string()));
  std::stringstream buffer;
  buffer << in.rdbuf();
  return load_sweep_config(buffer.str(), file.string(), overrides, progress);
}

}  // namespace quadsim::config
