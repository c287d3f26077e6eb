#include "quadsim/config/tables.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "quadsim/config/value.hpp"
#include "quadsim/io/hdf5_file.hpp"

namespace quadsim::config {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) out.push_back(trim(cell));
  return out;
}

// A table of named columns, in the file's order.
using Columns = std::vector<std::pair<std::string, std::vector<double>>>;

const std::vector<double>* find_column(const Columns& columns, const std::string& name) {
  for (const auto& [n, v] : columns)
    if (n == name) return &v;
  return nullptr;
}

Columns read_csv(const std::filesystem::path& path, const std::string& key) {
  std::ifstream in(path);
  if (!in) throw ConfigError(fmt::format("{} = \"{}\": cannot read the file", key, path.string()));
  std::vector<std::string> header;
  std::vector<std::vector<double>> columns;
  std::string line;
  for (long number = 1; std::getline(in, line); ++number) {
    const std::string t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    const std::vector<std::string> cells = split(t);
    if (header.empty()) {
      header = cells;
      columns.resize(header.size());
      continue;
    }
    if (cells.size() != header.size())
      throw ConfigError(fmt::format("{} = \"{}\": line {} has {} values, the header names {} columns", key,
                                    path.string(), number, cells.size(), header.size()));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      const double v = std::strtod(cells[c].c_str(), &end);
      if (cells[c].empty() || end != cells[c].c_str() + cells[c].size() || !std::isfinite(v))
        throw ConfigError(fmt::format("{} = \"{}\": line {}, column {}: '{}' is not a finite number", key,
                                      path.string(), number, header[c], cells[c]));
      columns[c].push_back(v);
    }
  }
  if (header.empty()) throw ConfigError(fmt::format("{} = \"{}\": an empty file (expected a header row)", key, path.string()));
  Columns out;
  for (std::size_t c = 0; c < header.size(); ++c) out.emplace_back(header[c], std::move(columns[c]));
  return out;
}

// FILE.h5:/dataset, N x names.size() (or N x more, when optional names follow).
Columns read_hdf5(const std::string& spec, const std::filesystem::path& folder, const std::string& key,
                  const std::vector<std::string>& names, std::size_t required) {
  const auto colon = spec.rfind(":/");
  if (colon == std::string::npos)
    throw ConfigError(fmt::format("{} = \"{}\": expected FILE.h5:/dataset (an HDF5 file names its dataset)", key, spec));
  std::filesystem::path path = spec.substr(0, colon);
  if (path.is_relative() && !folder.empty()) path = folder / path;
  const std::string dataset = spec.substr(colon + 1);
  try {
    const Hdf5Reader file(path);
    const std::vector<std::size_t> shape = file.shape(dataset);
    if (shape.size() != 2 || shape[1] < required || shape[1] > names.size())
      throw ConfigError(fmt::format("{} = \"{}\": the dataset is {}, expected N x {} ({})", key, spec,
                                    shape.size() == 2 ? fmt::format("{} x {}", shape[0], shape[1]) : "not 2-D",
                                    required == names.size() ? std::to_string(required)
                                                             : fmt::format("{} or {}", required, names.size()),
                                    fmt::format("{}", fmt::join(names, ", "))));
    const std::vector<double> values = file.doubles(dataset, 2);
    Columns out(shape[1]);
    for (std::size_t c = 0; c < shape[1]; ++c) {
      out[c].first = names[c];
      for (std::size_t r = 0; r < shape[0]; ++r) out[c].second.push_back(values[r * shape[1] + c]);
    }
    return out;
  } catch (const ResultsFileError& e) {
    throw ConfigError(fmt::format("{} = \"{}\": {}", key, spec, e.what()));
  }
}

bool is_hdf5(const std::string& spec) {
  const auto colon = spec.rfind(":/");
  const std::string file = colon == std::string::npos ? spec : spec.substr(0, colon);
  for (const char* ext : {".h5", ".hdf5", ".hdf"})
    if (file.size() > std::string(ext).size() && file.compare(file.size() - std::string(ext).size(), std::string::npos, ext) == 0)
      return true;
  return false;
}

Columns read_file(const std::string& spec, const std::filesystem::path& folder, const std::string& key,
                  const std::vector<std::string>& names, std::size_t required) {
  if (is_hdf5(spec)) return read_hdf5(spec, folder, key, names, required);
  std::filesystem::path path = spec;
  if (path.is_relative() && !folder.empty()) path = folder / path;
  return read_csv(path, key);
}

const std::vector<double>& column(const Columns& columns, const std::string& name, const std::string& key,
                                  const std::string& file) {
  if (const std::vector<double>* v = find_column(columns, name)) return *v;
  std::vector<std::string> have;
  for (const auto& [n, v] : columns) have.push_back(n);
  throw ConfigError(fmt::format("{} = \"{}\": no column '{}' (the file has {})", key, file, name, fmt::join(have, ", ")));
}

void set(Scenario& s, const std::string& key, const std::vector<double>& values) {
  find_scenario_key(key)->set(s, values);
}

}  // namespace

void read_table_files(Scenario& s, const std::filesystem::path& folder) {
  if (s.reference.kind == "table") {
    const std::string file = std::get<std::string>(find_scenario_key("reference.table.file")->get(s));
    const bool has_samples = !std::get<std::vector<double>>(find_scenario_key("reference.table.t")->get(s)).empty();
    if (!file.empty() && !has_samples) {
      const std::string key = "reference.table.file";
      const Columns c = read_file(file, folder, key, {"t", "x", "y", "z", "yaw"}, 4);
      for (const char* name : {"t", "x", "y", "z"}) set(s, std::string("reference.table.") + name, column(c, name, key, file));
      if (const std::vector<double>* yaw = find_column(c, "yaw")) set(s, "reference.table.yaw", *yaw);
    }
  }
  for (std::size_t ch = 0; ch < s.disturbance.size(); ++ch) {
    if (s.disturbance[ch].kind != "table") continue;
    const std::string prefix = "disturbance." + std::string(kDisturbanceChannels[ch]) + ".table.";
    const std::string file = std::get<std::string>(find_scenario_key(prefix + "file")->get(s));
    const bool has_samples = !std::get<std::vector<double>>(find_scenario_key(prefix + "t")->get(s)).empty();
    if (file.empty() || has_samples) continue;
    const std::string key = prefix + "file";
    const Columns c = read_file(file, folder, key, {"t", "values"}, 2);
    std::string name = std::get<std::string>(find_scenario_key(prefix + "column")->get(s));
    if (name.empty()) {
      name = std::string(kDisturbanceChannels[ch]);
      if (find_column(c, name) == nullptr) {  // else the second column: the first that is not t
        for (const auto& [n, v] : c)
          if (n != "t") {
            name = n;
            break;
          }
      }
    }
    set(s, prefix + "t", column(c, "t", key, file));
    set(s, prefix + "values", column(c, name, key, file));
  }
}

void reread_table_files(Scenario& s, const std::string& file_key, const std::filesystem::path& folder) {
  const auto empty = [&s](const std::string& prefix, std::initializer_list<const char*> arrays) {
    for (const char* a : arrays) set(s, prefix + a, {});
  };
  if (file_key == "reference.table.file") empty("reference.table.", {"t", "x", "y", "z", "yaw"});
  for (const std::string_view ch : kDisturbanceChannels)
    if (file_key == "disturbance.all.table.file" || file_key == "disturbance." + std::string(ch) + ".table.file")
      empty("disturbance." + std::string(ch) + ".table.", {"t", "values"});
  read_table_files(s, folder);
}

}  // namespace quadsim::config
