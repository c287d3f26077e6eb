// The Python module quadsim (pybind11). A thin layer: configurations go through the
// binaries' TOML code (experiments/common/config.hpp), runs through quadsim::simulate,
// files through io/ and the binaries' run attributes, so that keys, messages, values
// and datasets are those of the command line (docs/python.md).
//
// Threads: simulate() and sweep() release the GIL while they integrate. The HDF5 library
// is the serial, non-thread-safe build, so every HDF5 call is made with the GIL held
// (load(), save(), and sweep()'s file through the runner's lock).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <future>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "quadsim/analysis/metrics.hpp"
#include "quadsim/engine/scenario.hpp"
#include "quadsim/engine/scenario_keys.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/config/attributes.hpp"
#include "quadsim/config/sweep.hpp"
#include "quadsim/config/tables.hpp"
#include "quadsim/config/toml.hpp"
#include "quadsim/ensemble/run_file.hpp"
#include "quadsim/ensemble/runner.hpp"
#include "quadsim/ensemble/sweep_job.hpp"
#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/output_path.hpp"
#include "quadsim/io/provenance.hpp"
#include "quadsim/io/run_schema.hpp"

namespace py = pybind11;
using namespace quadsim;

namespace {

// ---- configuration ------------------------------------------------------------------

struct Config {
  Scenario scenario;
  std::string source;  // the configuration_source attribute of files written from it
};

std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"')
      out += "\\\"";
    else if (c == '\\')
      out += "\\\\";
    else if (c < 0x20 || c == 0x7f)
      out += fmt::format("\\u{:04X}", static_cast<unsigned>(c));
    else
      out += ch;
  }
  return out + "\"";
}

// A TOML key: bare when it may be, else quoted.
std::string toml_key(const std::string& key) {
  const bool bare = !key.empty() && std::all_of(key.begin(), key.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
  return bare ? key : toml_string(key);
}

std::string repr_of(py::handle value) { return py::repr(value).cast<std::string>(); }

constexpr int kMaxValueDepth = 64;  // arrays in arrays in ...; a key needs at most 1

// Tracks the containers being walked (cycles) and the depth.
struct Walk {
  std::vector<PyObject*> open;
  void enter(py::handle container, const std::string& key) {
    if (std::find(open.begin(), open.end(), container.ptr()) != open.end())
      throw ConfigError(fmt::format("{}: the value contains itself (a cyclic {})", key.empty() ? "configuration" : key,
                                    Py_TYPE(container.ptr())->tp_name));
    if (open.size() >= kMaxValueDepth)
      throw ConfigError(fmt::format("{}: nested more than {} levels deep", key.empty() ? "configuration" : key,
                                    kMaxValueDepth));
    open.push_back(container.ptr());
  }
  void leave() { open.pop_back(); }
};

// A Python value as the TOML literal the command line would be given: numbers, strings,
// booleans, lists, inline tables (and numpy arrays and scalars), for a sweep
// specification given as a dict (its reader is the sweep binary's TOML reader,
// config/sweep.hpp). The value is then checked by the same code as a file's.
std::string toml_literal(py::handle value, const std::string& key, Walk& walk) {
  PyObject* o = value.ptr();
  const std::string type = Py_TYPE(o)->tp_name;
  if (PyBool_Check(o) || type == "numpy.bool_") return PyObject_IsTrue(o) ? "true" : "false";
  if (PyUnicode_Check(o)) return toml_string(value.cast<std::string>());
  if (py::isinstance<py::array>(value)) {
    walk.enter(value, key);
    std::string out = toml_literal(value.attr("tolist")(), key, walk);
    walk.leave();
    return out;
  }
  if (PyIndex_Check(o)) {
    const auto index = py::reinterpret_steal<py::object>(PyNumber_Index(o));
    if (!index) throw py::error_already_set();
    int overflow = 0;
    const long long v = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
    if (overflow == 0) return std::to_string(v);
    const double d = PyLong_AsDouble(index.ptr());
    if (d == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      return overflow > 0 ? "inf" : "-inf";
    }
    return format_double(d);
  }
  if (PyFloat_Check(o) || (Py_TYPE(o)->tp_as_number && Py_TYPE(o)->tp_as_number->nb_float))
    {
    const auto number = py::reinterpret_steal<py::object>(PyNumber_Float(o));
    if (!number) throw py::error_already_set();
    return format_double(PyFloat_AsDouble(number.ptr()));
  }
  if (PyDict_Check(o)) {
    walk.enter(value, key);
    std::string out = "{";
    for (auto [k, v] : value.cast<py::dict>()) {
      const std::string name = py::str(k).cast<std::string>();
      out += (out.size() > 1 ? ", " : " ") + toml_key(name) + " = " + toml_literal(v, key + "." + name, walk);
    }
    walk.leave();
    return out + (out.size() > 1 ? " }" : "}");
  }
  if ((PyList_Check(o) || PyTuple_Check(o) || PySequence_Check(o)) && !PyBytes_Check(o) && !PyByteArray_Check(o)) {
    walk.enter(value, key);
    std::string out = "[";
    bool first = true;
    for (auto item : value) {
      out += (first ? "" : ", ") + toml_literal(item, key, walk);
      first = false;
    }
    walk.leave();
    return out + "]";
  }
  throw ConfigError(fmt::format("{} = {}: expected a number, a string or a list (a Python {} has no TOML form)", key,
                                repr_of(value), type));
}

std::string key_text(py::handle key) {
  if (!PyUnicode_Check(key.ptr()))
    throw ConfigError(fmt::format("configuration key {}: expected a string such as \"controller\" or "
                                  "\"controller.epsilon\"",
                                  repr_of(key)));
  return key.cast<std::string>();
}

// "sweep.grid" as the header of a nested table: every dot separates a level.
std::string toml_table_path(const std::string& name) {
  std::string out;
  std::size_t start = 0;
  while (true) {
    const auto dot = name.find('.', start);
    if (!out.empty()) out += '.';
    out += toml_key(name.substr(start, dot == std::string::npos ? dot : dot - start));
    if (dot == std::string::npos) return out;
    start = dot + 1;
  }
}

// {"controller": {"epsilon": 1e-3}, "integrator.name": "rk45"} as TOML text: sections
// become tables ({"sweep.grid": {...}} the nested table [sweep.grid]), "section.key"
// entries join their section, dicts inside a section are inline tables.
std::string dict_to_toml(const py::dict& d) {
  Walk walk;
  walk.enter(d, "");
  std::vector<std::pair<std::string, std::vector<std::string>>> sections;
  std::string top;
  auto section_lines = [&sections](const std::string& name) -> std::vector<std::string>& {
    for (auto& [s, lines] : sections)
      if (s == name) return lines;
    return sections.emplace_back(name, std::vector<std::string>{}).second;
  };
  for (auto [k, v] : d) {
    const std::string key = key_text(k);
    const auto dot = key.find('.');
    if (PyDict_Check(v.ptr())) {
      auto& lines = section_lines(key);
      for (auto [ik, iv] : v.cast<py::dict>()) {
        const std::string name = key_text(ik);
        lines.push_back(toml_key(name) + " = " + toml_literal(iv, key + "." + name, walk));
      }
    } else if (dot != std::string::npos) {
      section_lines(key.substr(0, dot))
          .push_back(toml_key(key.substr(dot + 1)) + " = " + toml_literal(v, key, walk));
    } else {
      top += toml_key(key) + " = " + toml_literal(v, key, walk) + "\n";  // not a table: reported as such
    }
  }
  std::string text = top;
  for (const auto& [section, lines] : sections) {
    text += (text.empty() ? "[" : "\n[") + toml_table_path(section) + "]\n";
    for (const auto& line : lines) text += line + "\n";
  }
  return text;
}

// ---- Python objects as configuration values: the configuration layer's Python back end.
// A value becomes a config::InputValue directly (no TOML text in between) and is set
// through the key table with the checks and messages of every front end
// (config/value.hpp). Nested containers are walked with a depth limit and a check for
// cycles, so that no input can exhaust the C++ stack.

config::InputValue input_of(py::handle value, const std::string& key, Walk& walk) {
  using config::InputValue;
  PyObject* o = value.ptr();
  const std::string type = Py_TYPE(o)->tp_name;
  if (PyBool_Check(o) || type == "numpy.bool_") return InputValue::of(PyObject_IsTrue(o) != 0);
  if (PyUnicode_Check(o)) return InputValue::of(value.cast<std::string>());
  if (py::isinstance<py::array>(value)) {
    walk.enter(value, key);
    const InputValue v = input_of(value.attr("tolist")(), key, walk);
    walk.leave();
    return v;
  }
  if (PyIndex_Check(o)) {
    const auto index = py::reinterpret_steal<py::object>(PyNumber_Index(o));
    if (!index) throw py::error_already_set();
    int overflow = 0;
    const long long v = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
    if (overflow == 0) return InputValue::of(v);
    const double d = PyLong_AsDouble(index.ptr());  // beyond 64 bits: a number, for the message
    if (d == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      return InputValue::of(overflow > 0 ? HUGE_VAL : -HUGE_VAL);
    }
    return InputValue::of(d);
  }
  if (PyFloat_Check(o) || (Py_TYPE(o)->tp_as_number && Py_TYPE(o)->tp_as_number->nb_float)) {
    const auto number = py::reinterpret_steal<py::object>(PyNumber_Float(o));
    if (!number) throw py::error_already_set();
    return InputValue::of(PyFloat_AsDouble(number.ptr()));
  }
  if (PyDict_Check(o)) return InputValue::other(repr_of(value));
  if ((PyList_Check(o) || PyTuple_Check(o) || PySequence_Check(o)) && !PyBytes_Check(o) && !PyByteArray_Check(o)) {
    walk.enter(value, key);
    std::vector<InputValue> items;
    for (auto item : value) items.push_back(input_of(item, key, walk));
    walk.leave();
    return InputValue::of(std::move(items));
  }
  return InputValue::other(repr_of(value));
}

config::InputValue input_of(py::handle value, const std::string& key) {
  Walk walk;
  return input_of(value, key, walk);
}


// A dict of settings onto the scenario: {"section": {"key": value}}, "section.key": value,
// and any nesting of the dotted key's parts ({"reference": {"waypoints": {"times": [...]}}}).
// Each setting is recorded in `record` ("key = value" lines: the configuration_source).
void collect_dict(const py::dict& d, const std::string& prefix, Walk& walk, std::vector<config::PendingValue>& out,
                  std::string& record) {
  walk.enter(d, prefix);
  for (auto [k, v] : d) {
    const std::string part = key_text(k);
    const std::string name = prefix.empty() ? part : prefix + "." + part;
    if (PyDict_Check(v.ptr()) && find_scenario_key(name) == nullptr) {
      if (prefix.empty()) config::check_section(part, "");
      collect_dict(v.cast<py::dict>(), name, walk, out, record);
      continue;
    }
    if (prefix.empty() && name.find('.') == std::string::npos) {
      config::check_section(name, "");
      throw ConfigError(fmt::format("'{}' must be a table [{}]", name, name));
    }
    const KeyPath path = config::find_key(name, "");
    config::InputValue value = input_of(v, name, walk);
    record += name + " = " + config::render(value) + "\n";
    out.push_back({path, std::move(value), ""});
  }
  walk.leave();
}

// A nested dict's values, the general before the particular as in a TOML file
// (config::set_values).
void apply_dict(Scenario& scenario, const py::dict& d, Walk& walk, std::string& record) {
  std::vector<config::PendingValue> values;
  collect_dict(d, "", walk, values, record);
  config::set_values(scenario, values);
}

Config config_from_file(const std::filesystem::path& path) {
  const config::LoadedConfig loaded = config::load_config(path, {});
  return {loaded.scenario, loaded.source_text};
}

Config config_from_toml(const std::string& text) {
  Config c;
  config::apply_config_text(c.scenario, text, "<string>");
  config::read_table_files(c.scenario, {});
  validate(c.scenario);
  c.source = text;
  return c;
}

Config config_from_dict(const py::dict& d) {
  Config c;
  Walk walk;
  apply_dict(c.scenario, d, walk, c.source);
  config::read_table_files(c.scenario, {});
  validate(c.scenario);
  return c;
}

void config_set(Config& c, const std::string& key, py::handle value) {
  const KeyPath path = config::find_key(key, "");
  const config::InputValue v = input_of(value, key);
  Scenario changed = c.scenario;
  config::set_value(changed, path, v, "");
  // A table's file: its samples are read now, as a file's or a dict's are when loaded.
  if (path.key->full_name().ends_with(".table.file"))
    config::reread_table_files(changed, path.key->full_name(), {});
  else if (path.key->full_name().ends_with(".kind"))
    config::read_table_files(changed, {});
  c.scenario = std::move(changed);
  c.source += (c.source.empty() || c.source.back() == '\n' ? "" : "\n") +
              fmt::format("# set {} = {}\n", key, config::render(v));
}

KeyPath key_or_throw(const std::string& key) {
  std::optional<KeyPath> path;
  try {
    path = parse_key_path(key);
  } catch (const ConfigError& e) {
    throw py::key_error(e.what());
  }
  if (!path) throw py::key_error(fmt::format("unknown configuration key '{}' (quadsim.list_keys() lists them)", key));
  return *path;
}

py::object python_value(const KeyValue& v) {
  if (auto d = std::get_if<double>(&v)) return py::float_(*d);
  if (auto l = std::get_if<long>(&v)) return py::int_(*l);
  if (auto s = std::get_if<std::string>(&v)) return py::str(*s);
  py::list out;
  for (double x : std::get<std::vector<double>>(v)) out.append(x);
  return out;
}

py::object config_get(const Config& c, const std::string& key) {
  const KeyPath path = key_or_throw(key);
  const KeyValue v = path.key->get(c.scenario);
  if (path.element >= 0) return py::float_(std::get<std::vector<double>>(v).at(static_cast<std::size_t>(path.element)));
  return python_value(v);
}

// The dict of a dotted name's parts under `root`, made as needed.
py::dict nested(py::dict root, const std::vector<std::string>& parts) {
  py::dict d = root;
  for (const std::string& p : parts) {
    if (!d.contains(p)) d[py::str(p)] = py::dict();
    d = d[py::str(p)].cast<py::dict>();
  }
  return d;
}

// Every key of the configuration as a nested dict {section: {key: value}}, a dotted key
// nested by its parts ({"reference": {"kind": "helix", "helix": {"radius": 1.0}}}).
py::dict config_to_dict(const Config& c) {
  py::dict out;
  for (const auto& section : scenario_sections()) {
    py::dict table;
    for (const auto& k : scenario_keys()) {
      if (k.section != section || !k.written(c.scenario)) continue;
      std::vector<std::string> parts;
      std::string name = k.name;
      for (std::size_t dot; (dot = name.find('.')) != std::string::npos; name = name.substr(dot + 1))
        parts.push_back(name.substr(0, dot));
      nested(table, parts)[py::str(name)] = python_value(k.get(c.scenario));
    }
    out[py::str(section)] = table;
  }
  return out;
}

// quadsim.Config({'section.key': value, ...}) with the keys that differ from the defaults.
std::string config_repr(const Config& c) {
  const Scenario defaults;
  py::dict changed;
  for (const auto& k : scenario_keys())
    if (k.written(c.scenario) && (!k.written(defaults) || format_value(k.get(c.scenario)) != format_value(k.get(defaults))))
      changed[py::str(k.full_name())] = python_value(k.get(c.scenario));
  return changed.empty() ? "quadsim.Config()" : "quadsim.Config(" + repr_of(changed) + ")";
}

// ---- runs -----------------------------------------------------------------------------

// One run, immutable once made; numpy arrays view its buffers and keep it alive.
struct RunData {
  Scenario scenario;
  std::string config_source;
  std::string name;  // the group it was loaded from; empty for a run simulated here
  RunResult result;
  std::vector<double> events;  // M x 4: time, channel, kind, projection (docs/results_format.md §3)
  Attributes attributes;       // the run attributes the binaries write (metrics.* among them)
};
using RunPtr = std::shared_ptr<const RunData>;

struct Run {
  RunPtr data;
};

RunPtr finish(std::shared_ptr<RunData> d) {
  d->events.clear();
  for (const SwitchEvent& e : d->result.events) {
    d->events.push_back(e.t);
    d->events.push_back(static_cast<double>(e.surface));
    d->events.push_back(static_cast<double>(static_cast<int>(e.kind)));
    d->events.push_back(e.projection);
  }
  d->attributes = ensemble::run_attributes(d->scenario, d->result);
  return d;
}


// The output-grid tables by dataset name, those of the writer (io/run_schema.hpp).
constexpr const auto& kTables = kGridTables;

// A read-only numpy view of values owned by the run (no copy).
py::array view(const RunPtr& run, const std::vector<double>& values, std::vector<py::ssize_t> shape) {
  auto* owner = new RunPtr(run);
  py::capsule base(owner, [](void* p) { delete static_cast<RunPtr*>(p); });
  py::array a(py::dtype::of<double>(), std::move(shape), std::vector<py::ssize_t>{}, values.empty() ? nullptr : values.data(), base);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

py::array table_view(const RunPtr& run, const Table& table) {
  return view(run, table.data, {static_cast<py::ssize_t>(table.rows()), static_cast<py::ssize_t>(table.cols())});
}

py::array times_view(const RunPtr& run, const std::vector<double>& t) {
  return view(run, t, {static_cast<py::ssize_t>(t.size())});
}

py::array events_view(const RunPtr& run) {
  return view(run, run->events, {static_cast<py::ssize_t>(run->events.size() / 4), 4});
}

py::object steps_of(const RunPtr& run) {
  const RunResult& r = run->result;
  if (r.step_t.empty()) return py::none();
  py::dict steps;
  steps["t"] = times_view(run, r.step_t);
  for (const auto& f : kStepTables)
    if ((r.*(f.table)).cols() > 0) steps[f.name] = table_view(run, r.*(f.table));
  return steps;
}

py::list names(const std::vector<std::string>& v) {
  py::list out;
  for (const auto& s : v) out.append(s);
  return out;
}

// Per dataset: columns (what == 0) or units (what == 1), as in the file.
py::dict dataset_names(const RunPtr& run, int what) {
  const RunResult& r = run->result;
  const auto of = [&](const Table& t) { return names(what == 0 ? t.columns : t.units); };
  py::dict out;
  out["t"] = of(time_columns());
  for (const auto& f : kTables) out[f.name] = of(r.*(f.table));
  out["events"] = of(event_columns());
  if (!r.step_t.empty()) {
    out["steps/t"] = of(time_columns());
    for (const auto& f : kStepTables)
      if ((r.*(f.table)).cols() > 0) out[py::str(std::string("steps/") + f.name)] = of(r.*(f.table));
  }
  return out;
}

// {column: unit} of a table ('' where it has none), for DataFrame.attrs["units"].
py::dict units_of(const Table& t) {
  py::dict out;
  for (std::size_t c = 0; c < t.cols(); ++c) out[py::str(t.columns[c])] = c < t.units.size() ? t.units[c] : "";
  return out;
}

py::object attribute_value(const AttributeValue& v) {
  if (auto d = std::get_if<double>(&v)) return py::float_(*d);
  if (auto l = std::get_if<long>(&v)) return py::int_(*l);
  if (auto s = std::get_if<std::string>(&v)) return py::str(*s);
  const auto& a = std::get<std::vector<double>>(v);
  return py::array_t<double>(static_cast<py::ssize_t>(a.size()), a.data());
}

// The run's metrics.<column> attributes as {column: value}: the registry's column names,
// the same as a sweep's summary columns (analysis/metric_registry.hpp); reasons: the
// metrics.<column>.reason attributes of the NaN ones. The metrics window is
// run.config["metrics.window"], the configuration key.
py::dict metrics_of(const RunPtr& run, bool reasons) {
  static const std::string prefix = "metrics.", reason = ".reason";
  py::dict out;
  for (const auto& [name, value] : run->attributes) {
    if (name.rfind(prefix, 0) != 0 || name == "metrics.window") continue;
    const bool is_reason = name.size() > reason.size() && name.ends_with(reason);
    if (is_reason != reasons) continue;
    const std::string column = name.substr(prefix.size(), name.size() - prefix.size() - (is_reason ? reason.size() : 0));
    out[py::str(column)] = attribute_value(value);
  }
  return out;
}

py::dict stats_of(const RunPtr& run) {
  py::dict out;
  for (const auto& [name, member] : kStatsCounters) out[name] = run->result.stats.*member;
  out["wall_time_s"] = run->result.stats.wall_time_s;
  return out;
}

std::string run_label(const RunPtr& run) { return run->name.empty() ? "run" : run->name; }

std::string run_repr(const RunPtr& run) {
  const RunResult& r = run->result;
  const auto& c = run->scenario.controller;
  return fmt::format("<quadsim.Run '{}': {}, {} samples, t = {:g} .. {:g} s; {} / {} / {}, {}>", run_label(run),
                     status_name(r.status.code), r.t.size(), r.t.empty() ? 0.0 : r.t.front(),
                     r.t.empty() ? 0.0 : r.t.back(), reaching_law_name(c.reaching_law),
                     kSwitchingNames[static_cast<int>(c.switching)],
                     kSwitchingModeNames[static_cast<int>(c.switching_mode)], run->scenario.integrator);
}

// A dataset as a DataFrame indexed by t (steps/*: steps/t), the units of its columns in
// attrs["units"] ({column: unit}).
py::object dataframe(const RunPtr& run, const std::string& dataset) {
  const py::module_ pandas = py::module_::import("pandas");
  const RunResult& r = run->result;
  const auto frame = [&](const Table& t, const std::vector<double>& times) {
    py::object df = pandas.attr("DataFrame")(table_view(run, t),
                                             py::arg("index") = pandas.attr("Index")(times_view(run, times),
                                                                                     py::arg("name") = "t"),
                                             py::arg("columns") = names(t.columns));
    df.attr("attrs")["units"] = units_of(t);
    return df;
  };
  for (const auto& f : kTables)
    if (dataset == f.name) return frame(r.*(f.table), r.t);
  if (dataset == "events") {
    py::object df = pandas.attr("DataFrame")(events_view(run), py::arg("columns") = names(event_columns().columns));
    df["channel"] = df["channel"].attr("astype")("int64");
    df["kind"] = df["kind"].attr("astype")("int64");
    df.attr("attrs")["units"] = units_of(event_columns());
    return df;
  }
  std::string valid;
  for (const auto& f : kTables) valid += std::string(f.name) + ", ";
  valid += "events";
  if (!r.step_t.empty())
    for (const auto& f : kStepTables) {
      if ((r.*(f.table)).cols() == 0) continue;
      if (dataset == std::string("steps/") + f.name) return frame(r.*(f.table), r.step_t);
      valid += fmt::format(", steps/{}", f.name);
    }
  throw py::value_error(fmt::format("no dataset '{}' to tabulate; valid: {}", dataset, valid));
}

// A run attribute as h5py reads it from the file (numpy scalars and arrays), so that
// Run.to_xarray() has the attributes of the file opened with xarray.
py::object file_attribute_value(const py::module_& np, const AttributeValue& v) {
  if (auto d = std::get_if<double>(&v)) return np.attr("float64")(*d);
  if (auto l = std::get_if<long>(&v)) return np.attr("int64")(*l);
  return attribute_value(v);
}

// The run as xarray opens its group in a results file (docs/results_format.md §8):
// xr.open_dataset(path, group="runs/<name>", engine="h5netcdf"), or with steps its
// group steps/ (group="runs/<name>/steps"). The same variables, dimensions,
// coordinates and attributes; the data are read-only views of the run's.
py::object to_xarray(const RunPtr& run, bool steps) {
  py::module_ xr;
  try {
    xr = py::module_::import("xarray");
  } catch (py::error_already_set& e) {
    if (!e.matches(PyExc_ImportError)) throw;
    throw py::import_error(fmt::format("Run.to_xarray needs the xarray package ({}): install python3-xarray "
                                       "(Debian) or xarray (pip)",
                                       e.what()));
  }
  const py::module_ np = py::module_::import("numpy");
  const RunResult& r = run->result;
  if (steps && r.step_t.empty())
    throw py::value_error(fmt::format("to_xarray(steps=True): run '{}' has no accepted-step records (simulate "
                                      "with record_steps=True)",
                                      run_label(run)));
  const auto variable = [&](const py::tuple& dims, const py::object& values, const Attributes& attributes) {
    py::dict attrs;
    for (const auto& [name, value] : attributes) attrs[py::str(name)] = file_attribute_value(np, value);
    return xr.attr("Variable")(dims, values, attrs);
  };
  const auto strings = [&](const std::vector<std::string>& v) {
    return np.attr("array")(names(v), py::arg("dtype") = "object");
  };
  py::dict coords, variables;
  const auto add_table = [&](const std::string& name, const Table& t, const char* rows, const py::object& values,
                             const Attributes& more) {
    const std::string columns = column_dimension(name);
    coords[py::str(columns)] = variable(py::make_tuple(columns), strings(t.columns), {});
    if (!t.units.empty()) coords[py::str(unit_coordinate(name))] = variable(py::make_tuple(columns), strings(t.units), {});
    Attributes attributes = table_attributes(t, name);
    attributes.insert(attributes.end(), more.begin(), more.end());
    variables[py::str(name)] = variable(py::make_tuple(rows, columns), values, attributes);
  };
  coords["t"] = variable(py::make_tuple("t"), times_view(run, steps ? r.step_t : r.t), table_attributes(time_columns(), "t"));
  if (steps) {
    for (const auto& f : kStepTables)
      if ((r.*(f.table)).cols() > 0) add_table(f.name, r.*(f.table), "t", table_view(run, r.*(f.table)), {});
    return xr.attr("Dataset")(variables, coords);
  }
  for (const auto& f : kTables) add_table(f.name, r.*(f.table), "t", table_view(run, r.*(f.table)), {});
  // Event-mode runs have events, as ensemble::write_run writes them.
  if (run->scenario.controller.switching_mode == SwitchingMode::kEvent) {
    const py::ssize_t m = static_cast<py::ssize_t>(r.events.size());
    coords[kEventDimension] = variable(py::make_tuple(kEventDimension), np.attr("arange")(m, py::arg("dtype") = "int64"), {});
    add_table("events", event_columns(), kEventDimension, events_view(run), event_code_attributes());
  }
  py::dict attrs;
  for (const auto& [name, value] : run_group_attributes(r, run->attributes)) attrs[py::str(name)] = file_attribute_value(np, value);
  return xr.attr("Dataset")(variables, coords, attrs);
}

// ---- named quantities of a run (docs/model.md §1 state order, §9 reference columns) ----

// A read-only numpy view of columns of `table` (no copy): from column `first`, shape
// `shape`, `strides` in elements (a row is table.cols() elements).
py::array table_columns(const RunPtr& run, const Table& table, std::size_t first, std::vector<py::ssize_t> shape,
                        std::vector<py::ssize_t> strides) {
  for (py::ssize_t& s : strides) s *= static_cast<py::ssize_t>(sizeof(double));
  auto* owner = new RunPtr(run);
  py::capsule base(owner, [](void* p) { delete static_cast<RunPtr*>(p); });
  py::array a(py::dtype::of<double>(), std::move(shape), std::move(strides),
              table.rows() == 0 ? nullptr : table.data.data() + first, base);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

// Three columns, `first`, `first + step`, `first + 2 step` (state columns 6, 8, 10:
// first 6, step 2), N x 3.
py::array three_columns(const RunPtr& run, const Table& table, std::size_t first, std::size_t step) {
  return table_columns(run, table, first, {static_cast<py::ssize_t>(table.rows()), 3},
                       {static_cast<py::ssize_t>(table.cols()), static_cast<py::ssize_t>(step)});
}

// e = (x_d - x, y_d - y, z_d - z) at every output sample, N x 3 (m): reference columns
// 3..5 minus state columns 6, 8, 10, as the tracking metrics take it (docs/model.md §10).
py::array position_error(const RunPtr& run) {
  const RunResult& r = run->result;
  const std::size_t n = r.t.size();
  py::array_t<double> out({static_cast<py::ssize_t>(n), py::ssize_t{3}});
  auto e = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < 3; ++k)
      e(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(k)) = r.reference(i, 3 + k) - r.state(i, 6 + 2 * k);
  return out;
}

// |e| at every output sample, N (m).
py::array error_norm(const RunPtr& run) {
  const RunResult& r = run->result;
  const std::size_t n = r.t.size();
  py::array_t<double> out(static_cast<py::ssize_t>(n));
  auto e = out.mutable_unchecked<1>();
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0;
    for (std::size_t k = 0; k < 3; ++k) {
      const double d = r.reference(i, 3 + k) - r.state(i, 6 + 2 * k);
      sum += d * d;
    }
    e(static_cast<py::ssize_t>(i)) = std::sqrt(sum);
  }
  return out;
}

// The RMS of |e| over a window (s): the tracking metric (analysis/metrics.hpp), by default
// on the run's metrics window, so that it equals metrics["rms_position_error"].
double rms_position_error(const RunPtr& run, const std::optional<std::pair<double, double>>& window) {
  const Window w = window ? Window{window->first, window->second} : default_window(run->scenario);
  try {
    return tracking_metrics(run->result, w).position.rms;
  } catch (const std::invalid_argument& e) {
    throw py::value_error(fmt::format("rms_position_error: {}", e.what()));
  }
}

// One column by name, a read-only view (N): the first dataset holding it in the order
// state, control, surface, gain, reference, aux_state ("q_phi" is the gain in use), or
// "dataset/column" ("aux_state/q_phi").
py::array signal(const RunPtr& run, const std::string& name) {
  static constexpr const char* kOrder[] = {"state", "control", "surface", "gain", "reference", "aux_state"};
  const RunResult& r = run->result;
  const auto table_of = [&](const std::string& dataset) -> const Table* {
    for (const auto& f : kTables)
      if (dataset == f.name) return &(r.*(f.table));
    return nullptr;
  };
  const auto slash = name.find('/');
  const std::string dataset = slash == std::string::npos ? "" : name.substr(0, slash);
  const std::string column = slash == std::string::npos ? name : name.substr(slash + 1);
  std::vector<std::string> known;
  for (const char* d : kOrder) {
    const Table& t = *table_of(d);
    for (std::size_t c = 0; c < t.cols(); ++c) {
      if ((dataset.empty() || dataset == d) && t.columns[c] == column)
        return table_columns(run, t, c, {static_cast<py::ssize_t>(t.rows())}, {static_cast<py::ssize_t>(t.cols())});
      known.push_back(t.columns[c]);
    }
  }
  if (!dataset.empty() && table_of(dataset) == nullptr)
    throw py::key_error(fmt::format("signal '{}': no dataset '{}'; valid: state, control, surface, gain, reference, "
                                    "aux_state",
                                    name, dataset));
  const std::string hint = nearest(column, known);
  std::string valid;
  for (const char* d : kOrder) {
    valid += fmt::format("{}{}: ", valid.empty() ? "" : "; ", d);
    const Table& t = *table_of(d);
    for (std::size_t c = 0; c < t.cols(); ++c) valid += (c ? ", " : "") + t.columns[c];
  }
  throw py::key_error(fmt::format("no signal '{}'{} in this run; the columns are {}", name,
                                  hint.empty() ? "" : fmt::format(" (did you mean '{}'?)", hint), valid));
}

// ---- simulate(): what a configuration may be, overrides, progress and Ctrl-C ------------

[[noreturn]] void raise(PyObject* type, const std::string& message);

// simulate()'s first argument: a Config (copied), a dict (as Config(dict)), TOML text (a
// str with a line break, as Config.from_toml) or a TOML file (os.PathLike, or a str
// without a line break, as Config(path)): the forms sweep() takes its specification in.
Config config_of(const py::handle& config) {
  if (py::isinstance<Config>(config)) return config.cast<Config>();
  if (PyDict_Check(config.ptr())) return config_from_dict(config.cast<py::dict>());
  if (PyUnicode_Check(config.ptr())) {
    const std::string s = config.cast<std::string>();
    return s.find('\n') == std::string::npos ? config_from_file(s) : config_from_toml(s);
  }
  if (py::hasattr(config, "__fspath__"))
    return config_from_file(py::module_::import("os").attr("fspath")(config).cast<std::string>());
  throw py::type_error(fmt::format("simulate({}): expected a quadsim.Config, a dict {{\"section\": {{\"key\": value}}}}, "
                                   "a TOML file path or TOML text (a str with a line break)",
                                   repr_of(config)));
}

// overrides: {"section.key": value} (or nested, as Config(dict)) set on top of the
// configuration, each key checked as Config.set checks it, the general before the
// particular as in a TOML file; each recorded as a "# set" line of the source.
void apply_overrides(Config& c, const py::handle& overrides) {
  if (!PyDict_Check(overrides.ptr()))
    throw py::type_error(fmt::format("simulate: overrides = {}: expected a dict {{\"section.key\": value}}, e.g. "
                                     "{{\"scenario.t_final\": 5.0}}",
                                     repr_of(overrides)));
  std::vector<config::PendingValue> values;
  std::string record;
  Walk walk;
  collect_dict(overrides.cast<py::dict>(), "", walk, values, record);
  Scenario changed = c.scenario;
  config::set_values(changed, values);
  for (const config::PendingValue& v : values)
    if (v.path.key->full_name().ends_with(".table.file"))
      config::reread_table_files(changed, v.path.key->full_name(), {});
  config::read_table_files(changed, {});  // the tables of a kind just chosen
  c.scenario = std::move(changed);
  if (!c.source.empty() && c.source.back() != '\n') c.source += '\n';
  std::size_t start = 0;
  for (std::size_t end; (end = record.find('\n', start)) != std::string::npos; start = end + 1)
    c.source += fmt::format("# set {}\n", std::string_view(record).substr(start, end - start));
}

// What simulate(progress=...) reports to: nothing (None, False), a tqdm bar (True) or a
// callable progress(t, t_final). Used with the GIL held.
class ProgressReport {
 public:
  ProgressReport(const py::object& progress, double t_final) : t_final_(t_final) {
    if (progress.is_none() || (PyBool_Check(progress.ptr()) && !PyObject_IsTrue(progress.ptr()))) return;
    if (PyBool_Check(progress.ptr())) {
      py::module_ tqdm;
      try {
        tqdm = py::module_::import("tqdm");
      } catch (py::error_already_set& e) {
        if (!e.matches(PyExc_ImportError)) throw;
        raise(PyExc_ModuleNotFoundError,
              "simulate(progress=True) draws a tqdm bar, and the module tqdm is not installed (Debian: apt install "
              "python3-tqdm; else pip install tqdm); or pass a callable progress(t, t_final)");
      }
      bar_ = tqdm.attr("tqdm")(py::arg("total") = t_final, py::arg("unit") = "s", py::arg("desc") = "quadsim.simulate",
                               py::arg("bar_format") = "{l_bar}{bar}| t = {n:.4g} / {total:.4g} s [{elapsed}<{remaining}]");
      return;
    }
    if (!PyCallable_Check(progress.ptr()))
      throw py::type_error(fmt::format("simulate: progress = {}: expected None, True (a tqdm bar) or a callable "
                                       "progress(t, t_final)",
                                       repr_of(progress)));
    callback_ = progress;
  }
  ProgressReport(const ProgressReport&) = delete;
  ProgressReport& operator=(const ProgressReport&) = delete;
  ~ProgressReport() {
    if (!bar_) return;
    try {
      bar_.attr("close")();
    } catch (py::error_already_set& e) {
      e.discard_as_unraisable("quadsim.simulate: closing the progress bar");
    }
  }

  bool active() const { return bool(callback_) || bool(bar_); }
  // t: the simulated time reached (s).
  void report(double t) {
    if (callback_) callback_(t, t_final_);
    if (bar_) {
      bar_.attr("update")(t - bar_.attr("n").cast<double>());
    }
  }

 private:
  double t_final_;
  py::object callback_, bar_;
};

// Integrates with the GIL released. On Python's main thread, or with a progress report,
// the run goes to a worker thread while this one checks for Ctrl-C every 50 ms and
// reports every 250 ms (with the GIL, briefly): the engine itself only reads a flag and
// writes the time reached (RunOptions::stop, ::progress). A KeyboardInterrupt (or an
// exception of the progress callable) stops the run at its next step; `error` holds it.
RunResult run_watched(const Scenario& scenario, bool record_steps, ProgressReport& report, bool watch,
                      std::optional<py::error_already_set>& error) {
  RunOptions options;
  options.record_steps = record_steps;
  const py::gil_scoped_release release;
  if (!watch) return simulate(scenario, options);
  std::atomic<bool> stop{false};
  std::atomic<double> t_now{0.0};
  options.stop = &stop;
  options.progress = &t_now;
  auto run = std::async(std::launch::async, [&] { return simulate(scenario, options); });
  // Leaving by an exception (a C++ one from reporting, say) stops the run at its next step:
  // the future's destructor, which waits for the worker, then waits a step, not the run.
  // Destroyed before `run`.
  struct StopOnUnwind {
    std::atomic<bool>& stop;
    int exceptions = std::uncaught_exceptions();
    ~StopOnUnwind() {
      if (std::uncaught_exceptions() > exceptions) stop = true;
    }
  } stop_on_unwind{stop};
  using clock = std::chrono::steady_clock;
  auto last_report = clock::now();
  while (run.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
    if (error) continue;  // stopped: the run ends at its next step
    const py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      error.emplace();  // fetches the KeyboardInterrupt (or what a signal handler raised)
      stop = true;
      continue;
    }
    if (report.active() && clock::now() - last_report >= std::chrono::milliseconds(250)) {
      last_report = clock::now();
      try {
        report.report(t_now.load(std::memory_order_relaxed));
      } catch (py::error_already_set& e) {
        error.emplace(std::move(e));
        stop = true;
      }
    }
  }
  return run.get();
}

// quadsim.simulate(config, overrides=None, *, record_steps=False, progress=None).
Run simulate_python(const py::object& config, py::object overrides, bool record_steps, const py::object& progress) {
  // simulate(config, True): the earlier positional record_steps.
  if (PyBool_Check(overrides.ptr())) {
    record_steps = record_steps || PyObject_IsTrue(overrides.ptr()) != 0;
    overrides = py::none();
  }
  Config c = config_of(config);
  if (!overrides.is_none()) apply_overrides(c, overrides);
  auto d = std::make_shared<RunData>();
  d->scenario = std::move(c.scenario);
  d->config_source = std::move(c.source);
  validate(d->scenario);
  ProgressReport report(progress, d->scenario.t_final);
  const py::module_ threading = py::module_::import("threading");
  const bool main_thread = threading.attr("current_thread")().is(threading.attr("main_thread")());
  std::optional<py::error_already_set> error;
  d->result = run_watched(d->scenario, record_steps, report, main_thread || report.active(), error);
  RunPtr run;
  {
    const py::gil_scoped_release release;
    run = finish(std::move(d));
  }
  const RunResult& r = run->result;
  if (report.active() && !error) {
    try {
      report.report(r.t.empty() ? 0.0 : r.t.back());
    } catch (py::error_already_set& e) {
      error.emplace(std::move(e));
    }
  }
  if (!error) return {run};
  // The run so far goes with the exception, as its attribute run.
  // An exception that refuses the attribute (its own __setattr__, a read-only run) is
  // raised as it is, without the run: the caller's exception is never replaced.
  try {
    py::setattr(error->value(), "run", py::cast(Run{run}));
  } catch (py::error_already_set& refused) {
    refused.discard_as_unraisable("quadsim.simulate: attaching the run so far to the exception as .run");
  }
  if (error->matches(PyExc_KeyboardInterrupt)) {
    const py::object stream = py::module_::import("sys").attr("stderr");
    if (!stream.is_none())
      stream.attr("write")(fmt::format("quadsim.simulate: stopped at t = {:.6g} of {:g} s; the run so far (status {}) "
                                       "is the exception's .run\n",
                                       r.t.empty() ? 0.0 : r.t.back(), run->scenario.t_final, status_name(r.status.code)));
  }
  throw *error;
}

// ---- files ----------------------------------------------------------------------------

[[noreturn]] void raise(PyObject* type, const std::string& message) {
  PyErr_SetString(type, message.c_str());
  throw py::error_already_set();
}

void save_runs(const std::filesystem::path& path, const std::vector<std::pair<std::string, RunPtr>>& runs,
               bool overwrite) {
  if (runs.empty()) throw py::value_error("save: no runs to write");
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    raise(PyExc_IsADirectoryError, fmt::format("{} is a directory: give a file name in it", path.string()));
  if (!overwrite && std::filesystem::exists(path, ec))
    raise(PyExc_FileExistsError, fmt::format("{} exists; pass overwrite=True to replace it", path.string()));
  for (const auto& [name, run] : runs) check_run_name(name);
  // Missing folders are made, as every binary makes them (a writable ancestor needed).
  check_output_file(path, overwrite, /*create_folders=*/true);
  create_output_folders(path);
  ResultsFile file = ResultsFile::create(path, overwrite);
  // The file's configuration is the first run's (docs/results_format.md §5); every run
  // carries its own under its section.key attributes.
  const RunData& first = *runs.front().second;
  Attributes file_attrs = standard_file_attributes(config::effective_config_text(first.scenario));
  file_attrs.emplace_back("configuration_source", first.config_source);
  file_attrs.emplace_back("program", std::string("python"));
  file.set_file_attributes(file_attrs);
  for (const auto& [name, run] : runs) ensemble::write_run(file, name, run->scenario, run->result);
  file.commit();
}

py::dict load_runs(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    raise(PyExc_IsADirectoryError, fmt::format("{} is a directory, not a results file", path.string()));
  if (!std::filesystem::is_regular_file(path, ec))
    raise(PyExc_FileNotFoundError, fmt::format("{}: no such results file", path.string()));
  const Hdf5Reader file(path);
  if (!file.exists("/runs"))
    throw ResultsFileError(fmt::format("{}: no /runs group (not a file of simulate, paper_reproduction, "
                                       "integrator_study or quadsim.save{})",
                                       path.string(),
                                       file.exists("/sweep") ? "; a sweep file keeps runs only with "
                                                               "sweep.save_trajectories, its table: quadsim.read_sweep"
                                                             : ""));
  const std::string source =
      file.has_attribute("/", "configuration_source") ? file.string_attribute("/", "configuration_source") : "";
  py::dict out;
  for (const std::string& name : file.members("/runs")) {
    auto d = std::make_shared<RunData>();
    d->name = name;
    d->scenario = config::scenario_from_attributes(file, "/runs/" + name);
    d->config_source = source;
    d->result = read_run(path, name);
    out[py::str(name)] = Run{finish(std::move(d))};
  }
  return out;
}

// ---- sweeps (docs/sweeps.md) ----------------------------------------------------------------

// The specification as the sweep binary reads it: a path (os.PathLike, or a str without a
// line break) is read as the binary reads its file, so that messages name it the same way;
// TOML text is named "<string>"; a dict is turned into TOML and its messages carry no
// location, as those of Config(dict).
// The file a specification names: a path-like object, or a str without a line break.
std::optional<std::string> specification_file(const py::object& spec) {
  if (py::hasattr(spec, "__fspath__") && !PyUnicode_Check(spec.ptr()))
    return py::module_::import("os").attr("fspath")(spec).cast<std::string>();
  if (PyUnicode_Check(spec.ptr())) {
    std::string s = spec.cast<std::string>();
    if (s.find('\n') == std::string::npos) return s;
  }
  return std::nullopt;
}

config::SweepConfig sweep_config_of(const py::object& spec) {
  std::optional<std::string> path, text;
  std::string origin;
  if (PyDict_Check(spec.ptr())) {
    text = dict_to_toml(spec.cast<py::dict>());
  } else if (const std::optional<std::string> file = specification_file(spec)) {
    path = file;
  } else if (PyUnicode_Check(spec.ptr())) {
    text = spec.cast<std::string>();
    origin = "<string>";
  } else {
    throw py::type_error(fmt::format("sweep({}): expected a TOML file path, TOML text (a str with a line break) or "
                                     "a dict with a 'sweep' table",
                                     repr_of(spec)));
  }
  py::gil_scoped_release release;  // check() expands and validates every run
  if (path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(*path, ec))
      throw ConfigError(fmt::format("{}: cannot read the sweep specification (a str without a line break is a file "
                                    "path; TOML text has at least one line break)",
                                    *path));
    return config::load_sweep_file(*path, {});
  }
  return config::load_sweep_config(*text, origin, {});
}

// What sweep() plugs into the runner: Ctrl-C (Python's signal handlers) stops it, its
// text goes to sys.stderr, and its file is used with the GIL held.
struct PythonSweepHooks {
  ensemble::SweepHooks hooks;
  std::optional<py::error_already_set> error;  // what the signal handler raised
  std::chrono::steady_clock::time_point last_check;

  PythonSweepHooks() {
    const py::object stderr_stream = py::module_::import("sys").attr("stderr");
    try {
      hooks.terminal = !stderr_stream.is_none() && stderr_stream.attr("isatty")().cast<bool>();
    } catch (const py::error_already_set&) {
      hooks.terminal = false;
    }
    hooks.stop_requested = [this] {
      const auto now = std::chrono::steady_clock::now();
      if (error) return true;
      if (now - last_check < std::chrono::milliseconds(40)) return false;
      last_check = now;
      const py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) error.emplace();  // fetches the exception
      return error.has_value();
    };
    hooks.write = [](const std::string& text) {
      const py::gil_scoped_acquire gil;
      try {
        const py::object stream = py::module_::import("sys").attr("stderr");
        if (stream.is_none()) return;
        stream.attr("write")(text);
        stream.attr("flush")();
      } catch (py::error_already_set& e) {
        e.discard_as_unraisable("quadsim.sweep: writing to sys.stderr");
      }
    };
    hooks.lock_files = [] { return std::shared_ptr<void>(std::make_shared<py::gil_scoped_acquire>()); };
  }
};

// A summary column as the file stores it: int64 (no value: the smallest int64), float64
// or str.
py::object column_array(const SummaryColumn& column, const std::vector<double>& numbers,
                        const std::vector<std::string>& text) {
  if (column.type == SummaryColumn::Type::kString) {
    py::list out(text.size());
    for (std::size_t r = 0; r < text.size(); ++r) out[r] = py::str(text[r]);
    return py::module_::import("numpy").attr("array")(out, py::arg("dtype") = "object");
  }
  if (column.type == SummaryColumn::Type::kInteger) {
    py::array_t<std::int64_t> out(static_cast<py::ssize_t>(numbers.size()));
    auto v = out.mutable_unchecked<1>();
    for (std::size_t r = 0; r < numbers.size(); ++r)
      v(static_cast<py::ssize_t>(r)) = std::isfinite(numbers[r]) ? static_cast<std::int64_t>(numbers[r])
                                                                  : std::numeric_limits<std::int64_t>::min();
    return out;
  }
  return py::array_t<double>(static_cast<py::ssize_t>(numbers.size()), numbers.data());
}

// The summary table as a DataFrame: the columns of docs/results_format.md §7.1 in order,
// one row per run by index; units and docs of the columns and `attrs` (the sweep's sizes
// and axes) in DataFrame.attrs. get(c, numbers, text) fills schema column c.
template <class Get>
py::object summary_frame(const SummarySchema& schema, const py::dict& sweep_attrs, Get get) {
  py::dict columns, units, docs;
  std::vector<double> numbers;
  std::vector<std::string> text;
  for (std::size_t c = 0; c < schema.size(); ++c) {
    const SummaryColumn& column = schema[c];
    numbers.clear();
    text.clear();
    get(c, numbers, text);
    columns[py::str(column.name)] = column_array(column, numbers, text);
    units[py::str(column.name)] = column.unit;
    docs[py::str(column.name)] = column.doc;
  }
  py::object frame = py::module_::import("pandas").attr("DataFrame")(columns);
  py::dict attrs = frame.attr("attrs");
  attrs["units"] = units;
  attrs["doc"] = docs;
  for (auto [k, v] : sweep_attrs) attrs[k] = v;
  return frame;
}

py::dict job_attrs(const ensemble::SweepJob& job) {
  const SweepSpec& spec = job.config.spec;
  py::dict attrs;
  attrs["sweep.axes"] = job.axes_text;
  attrs["sweep.fingerprint"] = job.fingerprint;
  attrs["sweep.runs"] = spec.runs();
  attrs["sweep.cells"] = spec.cells();
  attrs["sweep.samples"] = spec.samples;
  attrs["sweep.seed"] = spec.seed;
  return attrs;
}

// A sweep file's table (final, or partial while its sweep runs or after it was killed):
// its complete rows, the columns' types, units and docs as written, and the file's sweep.*
// attributes.
py::object read_sweep(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) raise(PyExc_FileNotFoundError, path.string() + ": no such file");
  const SummaryTableReader table(path);
  const SummarySchema schema = table.schema();
  py::dict attrs;
  const Hdf5Reader file(path);
  for (const char* name : {"sweep.axes", "sweep.fingerprint", "sweep.runs", "sweep.cells", "sweep.samples", "sweep.seed",
                           "sweep.state", "sweep.spec"})
    if (const std::optional<AttributeValue> v = file.attribute("/", name)) attrs[name] = attribute_value(*v);
  return summary_frame(schema, attrs, [&](std::size_t c, std::vector<double>& numbers, std::vector<std::string>& text) {
    if (schema[c].type == SummaryColumn::Type::kString)
      text = table.strings(schema[c].name);
    else
      numbers = table.numbers(schema[c].name);
  });
}

py::object sweep_specification(const py::object& spec, std::optional<long> threads,
                               const std::optional<std::filesystem::path>& out, bool progress, bool overwrite,
                               bool resume) {
  // The checks of the sweep binary, in its order: output, then the specification.
  // As the sweep binary's --threads: 0 (or None) is every core.
  if (threads && *threads < 0)
    throw ConfigError(fmt::format("threads = {}: expected an integer >= 1, or 0 (or None) for every core", *threads));
  if (threads && *threads == 0) threads.reset();
  if (!out && resume) throw ConfigError("resume=True continues the sweep of a file: give it as out=");
  if (out) {
    if (resume && overwrite)
      throw ConfigError("resume=True continues the sweep in out, overwrite=True replaces it: give one of them");
    std::error_code ec;
    if (std::filesystem::exists(*out, ec) && !resume && !overwrite)
      raise(PyExc_FileExistsError, fmt::format("{} exists; pass resume=True to continue its sweep or overwrite=True "
                                               "to replace it",
                                               out->string()));
    ResultsFile::check_writable(*out, true);
    if (const std::optional<std::string> file = specification_file(spec))
      check_not_the_same({"results file", *out}, {{"specification", *file}});
  }
  const ensemble::SweepJob job = ensemble::make_sweep_job(sweep_config_of(spec));
  const int workers = static_cast<int>(threads ? *threads : std::max(1u, std::thread::hardware_concurrency()));

  PythonSweepHooks python;
  std::vector<SummaryRow> rows;
  try {
    const py::gil_scoped_release release;
    if (out) {
      ensemble::SweepOptions options;
      options.out = *out;
      options.threads = workers;
      options.resume = resume;
      options.overwrite = overwrite;
      options.quiet = !progress;
      options.hooks = &python.hooks;
      ensemble::run_sweep(job, options);
    } else {
      rows = ensemble::compute_sweep_rows(job, workers, progress, &python.hooks);
    }
  } catch (const ensemble::SweepInterrupted& stop) {
    const std::string where =
        !out ? std::string("no file was written")
             : fmt::format("{} keeps them: call quadsim.sweep again with resume=True to {}", out->string(),
                           stop.finalizing ? "finish it" : "continue");
    python.hooks.write(fmt::format("quadsim.sweep: stopped after {} of {} runs{}; {}\n", stop.done, stop.total,
                                   stop.finalizing ? " (while keeping trajectories)" : "", where));
    if (python.error) throw *python.error;
    throw std::runtime_error("quadsim.sweep: stopped");
  }

  if (out) {
    const SummaryTableReader table(*out);
    return summary_frame(job.schema, job_attrs(job),
                         [&](std::size_t c, std::vector<double>& numbers, std::vector<std::string>& text) {
                           const SummaryColumn& column = job.schema[c];
                           if (column.type == SummaryColumn::Type::kString)
                             text = table.strings(column.name);
                           else
                             numbers = table.numbers(column.name);
                         });
  }
  return summary_frame(job.schema, job_attrs(job), [&](std::size_t c, std::vector<double>& numbers, std::vector<std::string>& text) {
    const SummaryLayout::Slot slot = job.layout.slot_of(job.schema[c].name);
    for (const SummaryRow& row : rows) {
      if (slot.text)
        text.push_back(row.text[slot.index]);
      else
        numbers.push_back(row.numbers[slot.index]);
    }
  });
}

// ---- plot(): the figures of scripts/plot_run.py -------------------------------------------

// scripts/plot_run.py as a module, found as the binaries find their scripts
// (experiments/common/plotting.hpp): in $QUADSIM_SCRIPTS when set, else beside the
// module: installed, PREFIX/share/quadsim/scripts; in the build tree, the copy in
// build/share/quadsim/scripts (made when the module is built); never in the source tree
// it was built from. Imported once per path (sys.modules["quadsim_plot_run"]). Its draw()
// makes figures of its own, never pyplot's: the caller's backend (a notebook's inline one)
// and open figures are left alone (switching the backend back and forth would close them).
py::object plot_run_module() {
  namespace fs = std::filesystem;
  const py::module_ os = py::module_::import("os");
  const fs::path module_dir = fs::path(py::module_::import("quadsim").attr("__file__").cast<std::string>()).parent_path();
  std::vector<std::pair<std::string, fs::path>> places;
  const py::object from_env = os.attr("environ").attr("get")("QUADSIM_SCRIPTS");
  if (!from_env.is_none() && !from_env.cast<std::string>().empty()) {
    const fs::path folder = from_env.cast<std::string>();
    std::error_code ec;
    if (!fs::is_regular_file(folder / "plot_run.py", ec))
      raise(PyExc_FileNotFoundError, fmt::format("quadsim.plot: QUADSIM_SCRIPTS={} has no plot_run.py (set it to the "
                                                 "folder of the plot scripts, e.g. a checkout's scripts/, or unset it "
                                                 "to use the scripts installed beside the module)",
                                                 folder.string()));
    places.emplace_back("QUADSIM_SCRIPTS", folder);
  } else {
    places.emplace_back("installed", module_dir / QUADSIM_SCRIPTS_FROM_MODULE);
    places.emplace_back("build tree", module_dir / ".." / "share" / "quadsim" / "scripts");
  }
  std::optional<fs::path> script;
  std::string searched;
  for (const auto& [what, folder] : places) {
    std::error_code ec;
    if (fs::is_regular_file(folder / "plot_run.py", ec)) {
      script = fs::weakly_canonical(folder / "plot_run.py", ec);
      break;
    }
    searched += fmt::format("{}{} ({})", searched.empty() ? "" : ", ", folder.lexically_normal().string(), what);
  }
  if (!script)
    raise(PyExc_FileNotFoundError, fmt::format("quadsim.plot: plot_run.py not found beside the module ({}) and "
                                               "QUADSIM_SCRIPTS is not set (set it to the folder of the plot scripts, "
                                               "e.g. a checkout's scripts/)",
                                               searched));
  const py::dict modules = py::module_::import("sys").attr("modules");
  if (modules.contains("quadsim_plot_run")) {
    py::object cached = modules["quadsim_plot_run"];
    if (py::hasattr(cached, "__file__") && cached.attr("__file__").cast<std::string>() == script->string()) return cached;
  }
  const py::module_ util = py::module_::import("importlib.util");
  const py::object spec = util.attr("spec_from_file_location")("quadsim_plot_run", script->string());
  py::object module = util.attr("module_from_spec")(spec);
  spec.attr("loader").attr("exec_module")(module);
  modules["quadsim_plot_run"] = module;
  return module;
}

// quadsim.plot(source, out=None, *, run_name=None): plot_run.draw's figure paths.
py::object plot_figures(const py::object& source, const py::object& out, const py::object& run_name) {
  const py::module_ pathlib = py::module_::import("pathlib");
  const bool is_path = PyUnicode_Check(source.ptr()) || py::hasattr(source, "__fspath__");
  if (!is_path && !py::isinstance<Run>(source) && !(py::hasattr(source, "t") && py::hasattr(source, "state")))
    throw py::type_error(fmt::format("quadsim.plot({}): expected a quadsim.Run (or an object with its attributes) or "
                                     "the path of a results file",
                                     repr_of(source)));
  py::object folder = out;
  if (folder.is_none()) {
    // As the binaries' --plot: <results folder>/figures/<file stem>; a Run's under results/.
    if (is_path) {
      const py::object file = pathlib.attr("Path")(source);
      folder = py::object(file.attr("parent")) / py::str("figures") / py::object(file.attr("stem"));
    } else {
      py::object name = run_name.is_none() ? py::getattr(source, "name", py::none()) : run_name;
      folder = pathlib.attr("Path")("results") / py::str("figures") / (name.is_none() ? py::str("run") : py::str(name));
    }
  }
  const py::object drawn = plot_run_module().attr("draw")(source, folder, run_name);
  py::list paths;
  for (auto p : drawn) paths.append(pathlib.attr("Path")(p));
  return paths;
}

// ---- pickling (process pools) -----------------------------------------------------------

// A Config pickles as its keys' values ({"section.key": value} of every key its
// configuration has) and its source, and unpickles through the same setters.
py::tuple config_state(const Config& c) {
  py::dict values;
  for (const ScenarioKey& k : scenario_keys())
    if (k.written(c.scenario)) values[py::str(k.full_name())] = python_value(k.get(c.scenario));
  return py::make_tuple(values, c.source);
}

Config config_from_state(const py::tuple& state) {
  Config c;
  Walk walk;
  std::string record;
  apply_dict(c.scenario, state[0].cast<py::dict>(), walk, record);
  c.source = state[1].cast<std::string>();
  return c;
}

py::tuple table_state(const Table& t) {
  return py::make_tuple(t.columns, t.units, py::array_t<double>(static_cast<py::ssize_t>(t.data.size()), t.data.data()));
}

Table table_from_state(const py::tuple& s) {
  Table t;
  t.columns = s[0].cast<std::vector<std::string>>();
  t.units = s[1].cast<std::vector<std::string>>();
  t.data = s[2].cast<std::vector<double>>();
  return t;
}

py::tuple run_state(const RunPtr& run) {
  const RunResult& r = run->result;
  py::list tables;
  for (const auto& f : kTables) tables.append(table_state(r.*(f.table)));
  py::list stats;
  for (const auto& [name, member] : kStatsCounters) stats.append(r.stats.*member);
  stats.append(r.stats.wall_time_s);
  return py::make_tuple(config_state(Config{run->scenario, run->config_source}), run->name, r.t, tables, run->events,
                        r.step_t, table_state(r.step_control), table_state(r.step_surface),
                        py::make_tuple(static_cast<int>(r.status.code), r.status.t_reached, r.status.message), stats,
                        table_state(r.step_surface_rate), r.samples);
}

Run run_from_state(const py::tuple& s) {
  auto d = std::make_shared<RunData>();
  const Config c = config_from_state(s[0].cast<py::tuple>());
  d->scenario = c.scenario;
  d->config_source = c.source;
  d->name = s[1].cast<std::string>();
  RunResult& r = d->result;
  r.t = s[2].cast<std::vector<double>>();
  const auto tables = s[3].cast<py::list>();
  for (std::size_t i = 0; i < std::size(kTables); ++i) r.*(kTables[i].table) = table_from_state(tables[i].cast<py::tuple>());
  const auto events = s[4].cast<std::vector<double>>();
  for (std::size_t i = 0; i + 3 < events.size(); i += 4)
    r.events.push_back({events[i], static_cast<int>(events[i + 1]),
                        static_cast<EventKind>(static_cast<int>(events[i + 2])), events[i + 3]});
  r.step_t = s[5].cast<std::vector<double>>();
  r.step_control = table_from_state(s[6].cast<py::tuple>());
  r.step_surface = table_from_state(s[7].cast<py::tuple>());
  const auto status = s[8].cast<py::tuple>();
  r.status = {static_cast<RunStatus::Code>(status[0].cast<int>()), status[1].cast<double>(),
              status[2].cast<std::string>()};
  const auto stats = s[9].cast<py::list>();
  std::size_t i = 0;
  for (const auto& [name, member] : kStatsCounters) r.stats.*member = stats[i++].cast<long>();
  r.stats.wall_time_s = stats[i].cast<double>();
  r.step_surface_rate = table_from_state(s[10].cast<py::tuple>());
  r.samples = s[11].cast<long>();
  return {finish(std::move(d))};
}

}  // namespace

PYBIND11_MODULE(quadsim, m) {
  m.doc() = R"doc(quadsim: the closed-loop quadrotor simulation engine from Python.

    config = quadsim.Config({"controller": {"reaching_law": "adaptive_integral"}})
    config.set("integrator.name", "rk45")
    run = quadsim.simulate(config)
    run.t, run.state, run.control          # numpy arrays (read-only views)
    run.status.name, run.metrics["rms_position_error"]
    run.save("results/run.h5", name="ai")  # the layout of the simulate binary's files
    runs = quadsim.load("results/paper.h5")
    table = quadsim.sweep("study.toml")  # a sweep's summary table as a pandas DataFrame

Configuration keys, types, defaults and messages are those of the command line
(quadsim.list_keys(); docs/model.md). Bad input raises quadsim.ConfigError, a
ValueError, with the command line's one-line message.)doc";
  m.attr("__version__") = QUADSIM_VERSION;

  // Bad configuration (the binaries' exit code 2) and file errors, as Python exceptions.
  py::register_exception<ConfigError>(m, "ConfigError", PyExc_ValueError);
  py::register_exception<ResultsFileError>(m, "ResultsFileError", PyExc_OSError);
  m.attr("ConfigError").attr("__doc__") =
      "Bad configuration (a ValueError): the message names the key, the value and what was expected.";
  m.attr("ResultsFileError").attr("__doc__") =
      "A results file could not be checked, written, committed or read (an OSError).";

  py::tuple channels(kChannelNames.size()), kinds(kEventKindNames.size()), statuses(kRunStatusNames.size());
  for (std::size_t i = 0; i < kChannelNames.size(); ++i) channels[i] = std::string(kChannelNames[i]);
  for (std::size_t i = 0; i < kEventKindNames.size(); ++i) kinds[i] = std::string(kEventKindNames[i]);
  for (std::size_t i = 0; i < kRunStatusNames.size(); ++i) statuses[i] = std::string(kRunStatusNames[i]);
  m.attr("CHANNELS") = channels;
  m.attr("EVENT_KINDS") = kinds;
  m.attr("STATUS_NAMES") = statuses;

  py::class_<config::ConfigKeyInfo>(m, "KeyInfo", "One configuration key: name (section.key), type, default, doc.")
      .def_readonly("name", &config::ConfigKeyInfo::name, "section.key")
      .def_readonly("type", &config::ConfigKeyInfo::type, "float, integer, one of ..., array of N floats")
      .def_readonly("default", &config::ConfigKeyInfo::default_value, "the default as TOML text")
      .def_readonly("doc", &config::ConfigKeyInfo::doc, "what the key means, with its unit")
      .def_readonly("alias", &config::ConfigKeyInfo::alias,
                    "a documented alias (sets the key alias_of names; never written)")
      .def_readonly("alias_of", &config::ConfigKeyInfo::alias_of, "the key an alias sets")
      .def("__repr__", [](const config::ConfigKeyInfo& k) {
        return fmt::format("<quadsim.KeyInfo {} ({}, default {})>", k.name, k.type, k.default_value);
      });

  m.def("list_keys", &config::config_keys,
        "Every configuration key in documentation order, as simulate --list-keys prints them.");

  py::class_<Config>(m, "Config", R"doc(A scenario configuration: the keys of the command line's TOML files.

Config()                 the paper scenario (the defaults)
Config("run.toml")       a TOML file (a str or os.PathLike is a path)
Config({...})            a nested dict {"section": {"key": value}}; "section.key": value too
Config.from_toml(text)   a TOML document

Each raises ConfigError (a ValueError) with the command line's message for an unknown
section or key, a wrong type, a bad enum value, a non-finite or out-of-range number, or
keys inconsistent with each other.)doc")
      .def(py::init<>())
      .def(py::init([](py::object source) {
             if (source.is_none()) return Config{};
             if (PyDict_Check(source.ptr())) return config_from_dict(source.cast<py::dict>());
             if (PyUnicode_Check(source.ptr()) || py::hasattr(source, "__fspath__"))
               return config_from_file(py::module_::import("os").attr("fspath")(source).cast<std::string>());
             throw py::type_error(fmt::format("Config({}): expected a TOML file path, a dict or None; for TOML text "
                                              "use Config.from_toml",
                                              repr_of(source)));
           }),
           py::arg("source"))
      .def_static("from_file", &config_from_file, py::arg("path"), "Reads a TOML file, as simulate CONFIG.toml does.")
      .def_static("from_toml", &config_from_toml, py::arg("text"),
                  "Parses a TOML document; messages locate errors as '<string>:LINE: ...'.")
      .def_static("from_dict", &config_from_dict, py::arg("values"),
                  "From a nested dict {\"section\": {\"key\": value}} (or \"section.key\": value).")
      .def("set", &config_set, py::arg("key"), py::arg("value"),
           R"doc(Sets one key, e.g. config.set("controller.epsilon", 1e-3), checked as --set checks it.

The key's own check applies at once; checks between keys (output_dt <= t_final, event
mode needs sign, ...) at validate() and simulate(), so keys can be changed in any order.
A failed set leaves the configuration unchanged.)doc")
      .def("get", &config_get, py::arg("key"), "The value of one key (float, int, str or list of floats).")
      .def("__getitem__", &config_get, py::arg("key"))
      .def("__setitem__", &config_set, py::arg("key"), py::arg("value"))
      .def("validate", [](const Config& c) { validate(c.scenario); },
           "Raises ConfigError unless every key and every relation between keys is valid.")
      .def("to_toml", [](const Config& c) { return config::effective_config_text(c.scenario); },
           "Every key with its value as TOML text: the configuration attribute of results files.")
      .def("to_dict", &config_to_dict, "Every key as a nested dict {section: {key: value}}.")
      .def_property_readonly("source", [](const Config& c) { return c.source; },
                             "What the configuration was made from (the configuration_source attribute).")
      .def("copy", [](const Config& c) { return c; }, "An independent copy.")
      .def("__copy__", [](const Config& c) { return c; })
      .def("__deepcopy__", [](const Config& c, py::dict) { return c; }, py::arg("memo"))
      .def("__eq__", [](const Config& a, const Config& b) {
        return config::effective_config_text(a.scenario) == config::effective_config_text(b.scenario);
      })
      .def("__repr__", &config_repr)
      .def(py::pickle([](const Config& c) { return config_state(c); },
                      [](const py::tuple& state) { return config_from_state(state); }));

  py::class_<RunStatus>(m, "Status", "How a run ended (docs/results_format.md §4 lists the codes).")
      .def_property_readonly("code", [](const RunStatus& s) { return static_cast<int>(s.code); },
                             "the status_code attribute: 0 ok, 1 MAX_STEPS, ...")
      .def_property_readonly("name", [](const RunStatus& s) { return std::string(status_name(s.code)); },
                             "\"ok\", \"MAX_STEPS\", ...")
      .def_readonly("message", &RunStatus::message, "the failure message; empty when ok")
      .def_readonly("t_reached", &RunStatus::t_reached, "simulated time reached (s)")
      .def_property_readonly("ok", &RunStatus::ok, "True when the run reached t_final")
      .def("__repr__", [](const RunStatus& s) {
        return fmt::format("<quadsim.Status {} (code {}), t_reached = {:g} s{}>", status_name(s.code),
                           static_cast<int>(s.code), s.t_reached, s.ok() ? "" : ": " + s.message);
      });

  py::class_<Run>(m, "Run", R"doc(The recorded signals of one run (docs/results_format.md §2).

Arrays are read-only numpy views of the engine's buffers (no copies): t (N), state
(N x 12), aux_state (N x n_aux), control (N x 4), surface (N x 6), gain (N x 6),
reference (N x 6), events (M x 4: time, channel, kind, projection; empty outside event mode).
A failed run keeps its samples up to the failure; status says why.)doc")
      .def_property_readonly("t", [](const Run& r) { return times_view(r.data, r.data->result.t); }, "output times (s)")
      .def_property_readonly("state", [](const Run& r) { return table_view(r.data, r.data->result.state); },
                             "plant state, N x 12: phi, phi_dot, theta, theta_dot, psi, psi_dot, x, x_dot, y, y_dot, z, z_dot")
      .def_property_readonly("aux_state", [](const Run& r) { return table_view(r.data, r.data->result.aux_state); },
                             "appended states, N x n_aux (command filter, q_j, rotor speeds)")
      .def_property_readonly("control", [](const Run& r) { return table_view(r.data, r.data->result.control); },
                             "applied U1..U4, N x 4 (N, N, N, N m)")
      .def_property_readonly("surface", [](const Run& r) { return table_view(r.data, r.data->result.surface); },
                             "sliding surfaces S_j, N x 6, order phi, theta, psi, x, y, z")
      .def_property_readonly("gain", [](const Run& r) { return table_view(r.data, r.data->result.gain); },
                             "switching gains q_j, N x 6")
      .def_property_readonly("reference", [](const Run& r) { return table_view(r.data, r.data->result.reference); },
                             "phi_d, theta_d, psi_d, x_d, y_d, z_d, N x 6")
      .def_property_readonly("events", [](const Run& r) { return events_view(r.data); },
                             "M x 4: time (s), channel (0..5 = quadsim.CHANNELS), kind (quadsim.EVENT_KINDS), projection (an entry into "
                             "second-order sliding's, in units of the integrator's tolerance)")
      .def_property_readonly("steps", [](const Run& r) { return steps_of(r.data); },
                             "None, or {'t', 'control', 'surface'} at every accepted step (record_steps=True)")
      .def_property_readonly("columns", [](const Run& r) { return dataset_names(r.data, 0); },
                             "column names per dataset, as the files' columns attributes")
      .def_property_readonly("units", [](const Run& r) { return dataset_names(r.data, 1); },
                             "units per dataset ('' where none), as the files' units attributes")
      .def_property_readonly("status", [](const Run& r) { return r.data->result.status; },
                             "how the run ended: code, name, message, t_reached, ok")
      .def_property_readonly("stats", [](const Run& r) { return stats_of(r.data); },
                             "integrator statistics under the attribute names (steps, rhs_evals, ..., wall_time_s)")
      .def_property_readonly("metrics", [](const Run& r) { return metrics_of(r.data, false); },
                             "the run's metrics, {column: value}: the metrics.<column> attributes of the results "
                             "files and a sweep's summary columns, by the same names (docs/results_format.md §4)")
      .def_property_readonly("metric_reasons", [](const Run& r) { return metrics_of(r.data, true); },
                             "why a metric is NaN, {column: reason} (the metrics.<column>.reason attributes)")
      .def_property_readonly("config", [](const Run& r) { return Config{r.data->scenario, r.data->config_source}; },
                             "the configuration of the run (a copy)")
      .def_property_readonly("name", [](const Run& r) -> py::object {
        if (r.data->name.empty()) return py::none();
        return py::str(r.data->name);
      }, "the run's group name when loaded from a file, else None")
      .def("summary", [](const Run& r) { return ensemble::run_summary(run_label(r.data), r.data->scenario, r.data->result); },
           "The one-screen summary simulate prints.")
      .def("to_xarray", [](const Run& r, bool steps) { return to_xarray(r.data, steps); }, py::arg("steps") = false,
           R"doc(The run as an xarray.Dataset: what xr.open_dataset(path, group="runs/<name>", engine="h5netcdf")
gives for its saved file (docs/results_format.md §8), with steps=True its steps/ group. Variables state,
aux_state, control, surface, gain, reference (dims t and <name>_column), events in event mode (dims event and
events_column); coordinates t, <name>_column (column names) and <name>_unit (their units); the run attributes.
Needs xarray (python3-xarray).)doc")
      .def("dataframe", [](const Run& r, const std::string& dataset) { return dataframe(r.data, dataset); },
           py::arg("dataset") = "state",
           "One dataset as a pandas DataFrame indexed by t (steps/...: steps/t), with its column names; "
           "attrs['units'] is {column: unit} ('' where none).")
      .def("position", [](const Run& r) { return three_columns(r.data, r.data->result.state, 6, 2); },
           "x, y, z (m), N x 3: state columns 6, 8, 10 (a read-only view).")
      .def("velocity", [](const Run& r) { return three_columns(r.data, r.data->result.state, 7, 2); },
           "x_dot, y_dot, z_dot (m/s), N x 3: state columns 7, 9, 11 (a read-only view).")
      .def("attitude", [](const Run& r) { return three_columns(r.data, r.data->result.state, 0, 2); },
           "phi, theta, psi (rad), N x 3: state columns 0, 2, 4 (a read-only view).")
      .def("reference_position", [](const Run& r) { return three_columns(r.data, r.data->result.reference, 3, 1); },
           "x_d, y_d, z_d (m), N x 3: reference columns 3..5 (a read-only view).")
      .def("position_error", [](const Run& r) { return position_error(r.data); },
           "e = reference_position() - position(), N x 3 (m), columns e_x, e_y, e_z (a new array).")
      .def("error_norm", [](const Run& r) { return error_norm(r.data); },
           "|e| = sqrt(e_x^2 + e_y^2 + e_z^2) at every output sample, N (m).")
      .def("rms_position_error",
           [](const Run& r, std::optional<std::pair<double, double>> window) { return rms_position_error(r.data, window); },
           py::arg("window") = py::none(),
           R"doc(The RMS of |e| (m) over the samples of window = (t_a, t_b) (s), both ends included
(docs/model.md §10); by default the run's metrics window, so that it equals
metrics["rms_position_error"]. ValueError for a window outside the run.)doc")
      .def("signal", [](const Run& r, const std::string& name) { return signal(r.data, name); }, py::arg("name"),
           R"doc(One recorded column by name, N values (a read-only view): "x", "U2", "S_z", "q_phi",
"x_d", "phi_f", ... from the first dataset that has it in the order state, control,
surface, gain, reference, aux_state; "dataset/column" names one ("aux_state/q_phi").
KeyError for an unknown name, with the valid ones.)doc")
      .def("__getitem__", [](const Run& r, const std::string& name) { return signal(r.data, name); }, py::arg("name"),
           "run[\"U2\"] is run.signal(\"U2\").")
      .def("save",
           [](const Run& r, const std::filesystem::path& path, std::optional<std::string> name, bool overwrite) {
             save_runs(path, {{name ? *name : run_label(r.data), r.data}}, overwrite);
           },
           py::arg("path"), py::arg("name") = py::none(), py::arg("overwrite") = false,
           R"doc(Writes the run to an HDF5 file as simulate writes it (docs/results_format.md), under
/runs/<name> (default: the loaded name, else "run"). The file is written under a temporary
name and renamed when complete. An existing file is replaced only with overwrite=True.)doc")
      .def("__repr__", [](const Run& r) { return run_repr(r.data); })
      .def(py::pickle([](const Run& r) { return run_state(r.data); },
                      [](const py::tuple& state) { return run_from_state(state); }));

  m.def("simulate", &simulate_python, py::arg("config"), py::arg("overrides") = py::none(), py::kw_only(),
        py::arg("record_steps") = false, py::arg("progress") = py::none(),
        R"doc(Runs one scenario and returns its Run.

config     a Config, a dict {"section": {"key": value}} (or "section.key": value, as
           Config(dict)), a TOML file path (os.PathLike, or a str without a line break) or
           TOML text (a str with a line break)
overrides  {"section.key": value} set on top, e.g. {"scenario.t_final": 5.0}, each
           checked as Config.set checks it (the config itself is not changed)
record_steps  also record U and S at every accepted step (Run.steps)
progress   None; a callable progress(t, t_final) (s), called about 4 times a second of
           wall time while the run integrates and once when it ends; or True for a tqdm
           progress bar (needs the tqdm module)

Raises ConfigError for an invalid configuration or override, before the run; a
numerical failure does not raise: the Run keeps the samples reached and its status says
why. The GIL is released while integrating, so threads run simulations in parallel.
Ctrl-C stops the run at its next step and raises KeyboardInterrupt; the run so far
(status INTERRUPTED) is the exception's attribute run, as is the run of an exception
raised by the progress callable.)doc");

  m.def(
      "load",
      [](const std::filesystem::path& path) -> py::object {
        std::error_code ec;
        if (std::filesystem::is_regular_file(path, ec) && Hdf5Reader(path).exists("/sweep")) return read_sweep(path);
        return load_runs(path);
      },
      py::arg("path"),
      "A results file: the runs of a file of simulate, paper_reproduction, integrator_study or save as {name: Run}; "
      "the summary table of a sweep file as a DataFrame (as read_sweep; its kept trajectories: read_runs).");
  m.def("read_runs", &load_runs, py::arg("path"),
        "The runs under /runs of any results file as {name: Run}: those of simulate, paper_reproduction, "
        "integrator_study or save, and the trajectories a sweep kept (sweep.save_trajectories).");
  m.def("read_sweep", &read_sweep, py::arg("path"),
        R"doc(The summary table of a sweep file as a pandas DataFrame: one row per complete run (a partial file
of a running or killed sweep gives the rows it holds), the columns as written (int64, float64, str; the
names of Run.metrics for the metrics), units and docs in frame.attrs["units"] and ["doc"], the file's
sweep.* attributes (axes, fingerprint, runs, cells, samples, seed, state, spec) in frame.attrs.)doc");

  m.def(
      "save",
      [](const std::filesystem::path& path, py::object runs, bool overwrite) {
        // Each item a Run, each key a str: a TypeError that names the item otherwise.
        const auto run_of = [](const py::handle& v, const std::string& where) {
          if (!py::isinstance<Run>(v))
            throw py::type_error(fmt::format("quadsim.save: {} is {}, not a quadsim.Run", where,
                                             py::str(py::type::handle_of(v).attr("__name__")).cast<std::string>()));
          return v.cast<Run>().data;
        };
        std::vector<std::pair<std::string, RunPtr>> list;
        if (PyDict_Check(runs.ptr())) {
          for (auto [k, v] : runs.cast<py::dict>()) {
            if (!PyUnicode_Check(k.ptr()))
              throw py::type_error(fmt::format("quadsim.save: the run names are str; got {}",
                                               py::repr(k).cast<std::string>()));
            const std::string name = k.cast<std::string>();
            list.emplace_back(name, run_of(v, fmt::format("runs['{}']", name)));
          }
        } else if (py::isinstance<py::iterable>(runs) && !py::isinstance<Run>(runs)) {
          std::size_t i = 0;
          for (auto v : runs) {
            const RunPtr run = run_of(v, fmt::format("runs[{}]", i++));
            list.emplace_back(run_label(run), run);
          }
        } else {
          throw py::type_error("quadsim.save: runs is {name: Run} or a list of Runs (one Run: Run.save)");
        }
        save_runs(path, list, overwrite);
      },
      py::arg("path"), py::arg("runs"), py::arg("overwrite") = false,
      R"doc(Writes several runs into one file: runs is {name: Run} or a list of Runs (each under its
loaded name, or "run"). The file's configuration attributes are the first run's.)doc");

  m.def("plot", &plot_figures, py::arg("run"), py::arg("out") = py::none(), py::kw_only(),
        py::arg("run_name") = py::none(),
        R"doc(Draws the figures of one run with scripts/plot_run.py (trajectory_3d, position, errors,
controls, surfaces; controls_zoom with record_steps, events in event mode) as PNG files
with an index.txt, and returns their paths (a list of pathlib.Path).

run       a Run (or an object with its attributes), or the path of a results file
out       the folder (made when missing); default: for a Run results/figures/<name>
          ("run" when it has none), for a file <its folder>/figures/<its stem>, as the
          binaries' --plot
run_name  a file's run to draw (default: its one run, or each into out/<name>/); for a
          Run the name in the titles

The script is found as the binaries find theirs: in $QUADSIM_SCRIPTS when set, else in
PREFIX/share/quadsim/scripts beside the installed module (build/share/quadsim/scripts in
the build tree); it needs matplotlib and h5py. The caller's matplotlib backend and open
figures are left as they are (the figures are not pyplot's).)doc");

  m.def("sweep", &sweep_specification, py::arg("spec"), py::arg("threads") = py::none(), py::arg("out") = py::none(),
        py::arg("progress") = false, py::arg("overwrite") = false, py::arg("resume") = false,
        R"doc(Runs a sweep (docs/sweeps.md) as the sweep binary does and returns its summary table as a
pandas DataFrame: one row per run, row i is run i, the columns of the file's /sweep table
(index, cell, sample, variant and swept values, status_code, status, t_reached, metrics,
cost, wall times) as int64, float64 or str; units and docs in DataFrame.attrs.

spec     a TOML file path (os.PathLike, or a str without a line break), TOML text (a str
         with a line break) or a nested dict {"scenario": {...}, "sweep": {"samples": 4,
         "grid": {"scenario.disturbance_amplitude": [0.0, 2.0]}, "random": {...}}}
threads  worker threads (None or 0: every core, as the binary's --threads 0)
out      also write the sweep binary's HDF5 file there (rows flushed as runs complete);
         the DataFrame is then read back from it
progress print the binary's progress and summary lines on sys.stderr
overwrite, resume   as the binary's --overwrite and --resume (an existing out needs one)

A bad specification raises ConfigError (a ValueError) with the binary's one-line message
before any run. The GIL is released while the runs are computed. Ctrl-C stops the sweep
after the runs in progress; with out= the file keeps every finished row, and
resume=True continues it.)doc");
}
