#include "quadsim/io/run_schema.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string_view>

#include "quadsim/controllers/smc_params.hpp"

namespace quadsim {

const StatsField kStatsCounters[8] = {
    {"steps", &IntegratorStats::steps},
    {"rejected_steps", &IntegratorStats::rejected_steps},
    {"rhs_evals", &IntegratorStats::rhs_evals},
    {"jacobian_evals", &IntegratorStats::jacobian_evals},
    {"nonlinear_iterations", &IntegratorStats::nonlinear_iterations},
    {"nonlinear_convergence_failures", &IntegratorStats::nonlinear_convergence_failures},
    {"root_evals", &IntegratorStats::root_evals},
    {"events", &IntegratorStats::events},
};

namespace {

constexpr const char* kWallTimeName = "wall_time_s";
constexpr const char* kSamplesName = "samples";  // controller samples (sampled-data control, else 0)

std::string codes_text(auto names) {
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i) text += fmt::format("{}{}={}", i ? "," : "", i, names[i]);
  return text;
}

Table layout_of(std::vector<std::string> columns, std::vector<std::string> units) {
  Table table;
  table.columns = std::move(columns);
  table.units = std::move(units);
  return table;
}

const Attributes& time_attributes() {
  static const Attributes attributes = table_attributes(time_columns(), "t");
  return attributes;
}

void check_rows(const Table& table, std::size_t rows, const std::string& where) {
  if (table.data.size() != rows * table.cols())
    throw ResultsFileError(fmt::format("table {} holds {} values, expected {} rows x {} columns", where,
                                       table.data.size(), rows, table.cols()));
}

// Rows of a stream are appended in chunks of this many rows: one HDF5 chunk each.
constexpr std::size_t kChunkRows = 1024;

Table read_table(const Hdf5Reader& file, const std::string& path) {
  const std::string where = fmt::format("{}:{}", file.path().string(), path);
  Table table;
  table.data = file.doubles(path, 2);
  const std::vector<std::size_t> dims = file.shape(path);
  table.columns = split_names(file.string_attribute(path, "columns"));
  if (table.columns.size() != dims[1])
    throw ResultsFileError(fmt::format("dataset {} has {} columns but its columns attribute names {}", where, dims[1],
                                       table.columns.size()));
  if (file.has_attribute(path, "units")) table.units = split_names(file.string_attribute(path, "units"));
  return table;
}

}  // namespace

namespace {

// Well-formed UTF-8 (no overlong forms, surrogates or code points above U+10FFFF): HDF5
// stores the names as UTF-8 and every reader (h5py, quadsim.load) decodes them.
bool valid_utf8(std::string_view s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto lead = static_cast<unsigned char>(s[i]);
    std::size_t n = 0;  // continuation bytes
    unsigned long cp = 0;
    if (lead < 0x80) {
      ++i;
      continue;
    }
    if ((lead & 0xE0) == 0xC0) {
      n = 1;
      cp = lead & 0x1Fu;
    } else if ((lead & 0xF0) == 0xE0) {
      n = 2;
      cp = lead & 0x0Fu;
    } else if ((lead & 0xF8) == 0xF0) {
      n = 3;
      cp = lead & 0x07u;
    } else {
      return false;
    }
    if (i + n >= s.size()) return false;
    for (std::size_t k = 1; k <= n; ++k) {
      const auto c = static_cast<unsigned char>(s[i + k]);
      if ((c & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (c & 0x3Fu);
    }
    constexpr unsigned long kSmallest[] = {0, 0x80, 0x800, 0x10000};  // by continuation bytes
    if (cp < kSmallest[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return false;
    i += n + 1;
  }
  return true;
}

}  // namespace

void check_run_name(const std::string& run_name) {
  const bool control = std::any_of(run_name.begin(), run_name.end(),
                                   [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7F; });
  const bool printable = !control && valid_utf8(run_name);
  if (run_name.empty() || run_name.find('/') != std::string::npos || run_name == "." || run_name == ".." || !printable)
    throw ResultsFileError(fmt::format(
        "invalid run name {}: expected a non-empty UTF-8 name without '/', NUL or other control characters, other "
        "than '.' and '..'",
        printable ? "'" + run_name + "'"
                  : fmt::format("of {} bytes with {}", run_name.size(), control ? "a control character" : "bytes that are not UTF-8")));
}

const Table& time_columns() {
  static const Table table = layout_of({"t"}, {"s"});
  return table;
}

const Table& event_columns() {
  // projection: an entry into second-order sliding's projection onto S = S_dot = 0, in
  // units of the integrator's tolerance; 0 for the other kinds (docs/event_mode.md §10).
  static const Table table = layout_of({"time", "channel", "kind", "projection"}, {"s", "", "", ""});
  return table;
}

const Attributes& event_code_attributes() {
  static const Attributes attributes = {{"kind_codes", codes_text(kEventKindNames)},
                                        {"channel_codes", codes_text(kChannelNames)}};
  return attributes;
}

std::string column_dimension(const std::string& table) { return table + "_column"; }
std::string unit_coordinate(const std::string& table) { return table + "_unit"; }

RunStreamWriter::RunStreamWriter(ResultsFile& file, std::string run_name, bool with_steps, bool write_events)
    : file_(file), group_("/runs/" + run_name), with_steps_(with_steps), write_events_(write_events) {
  check_run_name(run_name);
  if (file.exists(group_))
    throw ResultsFileError(fmt::format("run '{}' already exists in {}:{}", run_name, file.final_path().string(), group_));
}

// docs/results_format.md §8: the time datasets are the scales of the rows, each table's
// column names the scale of its columns; its units a coordinate along them, named in
// its `coordinates` attribute (the CF convention by which xarray makes it one).
void RunStreamWriter::create_table(const std::string& group, const std::string& name, const Table& table,
                                   const std::string& rows, const Attributes& more) {
  const std::string path = group + "/" + name, columns = group + "/" + column_dimension(name);
  Attributes attributes = table_attributes(table, fmt::format("{}:{}", file_.final_path().string(), path));
  attributes.insert(attributes.end(), more.begin(), more.end());
  file_.write_column(columns, table.columns);
  file_.make_dimension_scale(columns);
  if (!table.units.empty()) {
    const std::string units = group + "/" + unit_coordinate(name);
    file_.write_column(units, table.units);
    file_.attach_dimension_scales(units, {columns});
    attributes.emplace_back("coordinates", unit_coordinate(name));
  }
  file_.create_appendable(path, ResultsFile::ElementType::kDouble, table.cols(), attributes, kChunkRows);
  file_.attach_dimension_scales(path, {rows, columns});
}

void RunStreamWriter::begin(const RunResult& layout) {
  file_.create_group(group_);
  using Type = ResultsFile::ElementType;
  const std::string t = group_ + "/t";
  file_.create_appendable(t, Type::kDouble, 0, time_attributes(), kChunkRows);
  file_.make_dimension_scale(t);
  for (const auto& [name, table] : kGridTables) {
    create_table(group_, name, layout.*table, t);
    grid_tables_.emplace_back(group_ + "/" + name, (layout.*table).cols());
  }
  if (write_events_) {
    const std::string rows = group_ + "/" + kEventDimension;
    file_.create_appendable(rows, Type::kInteger, 0, {}, kChunkRows);
    file_.make_dimension_scale(rows);
    create_table(group_, "events", event_columns(), rows, event_code_attributes());
  }
  if (with_steps_) {
    const std::string steps = group_ + "/steps", step_t = steps + "/t";
    file_.create_group(steps);
    file_.create_appendable(step_t, Type::kDouble, 0, time_attributes(), kChunkRows);
    file_.make_dimension_scale(step_t);
    for (const auto& [name, table] : kStepTables) {
      if ((layout.*table).cols() == 0) continue;  // surface_rate: absent from files written before it
      create_table(steps, name, layout.*table, step_t);
      step_tables_.emplace_back(steps + "/" + name, (layout.*table).cols());
    }
  }
}

void RunStreamWriter::append(const RunResult& chunk) {
  const auto where = [&](const std::string& path) { return fmt::format("{}:{}", file_.final_path().string(), path); };
  const std::size_t n = chunk.t.size();
  const auto grid = [&](std::size_t k) -> const Table& { return chunk.*kGridTables[k].table; };
  for (std::size_t k = 0; k < grid_tables_.size(); ++k) check_rows(grid(k), n, where(grid_tables_[k].first));
  file_.append(group_ + "/t", chunk.t);
  for (std::size_t k = 0; k < grid_tables_.size(); ++k) file_.append(grid_tables_[k].first, grid(k).data);
  if (n > 0) {
    if (grid_rows_ == 0) first_t_ = chunk.t.front();
    last_t_ = chunk.t.back();
  }
  grid_rows_ += n;
  if (!chunk.step_t.empty()) {
    if (!with_steps_) throw ResultsFileError(fmt::format("{}: accepted steps, but no steps group", where(group_)));
    const std::size_t m = chunk.step_t.size();
    // step_tables_ leaves out only the last, surface_rate, when it is absent.
    const auto steps = [&](std::size_t k) -> const Table& { return chunk.*kStepTables[k].table; };
    for (std::size_t k = 0; k < step_tables_.size(); ++k) check_rows(steps(k), m, where(step_tables_[k].first));
    file_.append(group_ + "/steps/t", chunk.step_t);
    for (std::size_t k = 0; k < step_tables_.size(); ++k) file_.append(step_tables_[k].first, steps(k).data);
    step_rows_ += m;
  }
  if (write_events_ && !chunk.events.empty()) {
    std::vector<double> rows;
    rows.reserve(4 * chunk.events.size());
    for (const SwitchEvent& e : chunk.events) {
      rows.push_back(e.t);
      rows.push_back(static_cast<double>(e.surface));
      rows.push_back(static_cast<double>(static_cast<int>(e.kind)));
      rows.push_back(e.projection);
    }
    file_.append(group_ + "/events", rows);
    std::vector<long> index(chunk.events.size());
    for (std::size_t i = 0; i < index.size(); ++i) index[i] = static_cast<long>(event_rows_ + i);
    file_.append(group_ + "/" + kEventDimension, std::span<const long>(index));
    event_rows_ += index.size();
  }
}

Attributes run_group_attributes(const RunResult& run, const Attributes& run_attributes) {
  Attributes attributes = run_attributes;
  attributes.emplace_back("status", run.status.text());
  attributes.emplace_back("status_code", static_cast<long>(run.status.code));
  attributes.emplace_back("t_reached", run.status.t_reached);
  for (const auto& [name, member] : kStatsCounters) attributes.emplace_back(name, run.stats.*member);
  attributes.emplace_back(kWallTimeName, run.stats.wall_time_s);
  attributes.emplace_back(kSamplesName, run.samples);
  return attributes;
}

Attributes table_attributes(const Table& table, const std::string& where) {
  if (!table.units.empty() && table.units.size() != table.cols())
    throw ResultsFileError(fmt::format("table {} has {} units for {} columns", where, table.units.size(), table.cols()));
  Attributes attributes{{"columns", join_names(table.columns, where)}};
  if (!table.units.empty()) attributes.emplace_back("units", join_names(table.units, where));
  return attributes;
}

void RunStreamWriter::finish(const RunResult& run, const Attributes& run_attributes) {
  file_.set_attributes(group_, run_group_attributes(run, run_attributes));
  file_.finish_group(group_);  // its scales' attributes written, its datasets closed
}

void write_run(ResultsFile& file, const std::string& run_name, const RunResult& run, const Attributes& run_attributes,
               bool write_events) {
  RunStreamWriter writer(file, run_name, !run.step_t.empty(), write_events);
  writer.begin(run);
  writer.append(run);
  writer.finish(run, run_attributes);
}

RunResult read_run(const std::filesystem::path& path, const std::string& run_name) {
  const Hdf5Reader file(path);
  const std::string group = "/runs/" + run_name;
  const std::string where = fmt::format("{}:{}", path.string(), group);
  file.members(group);  // a missing run fails here, naming H5Gopen2 and the path

  RunResult run;
  run.t = file.doubles(group + "/t", 1);
  run.state = read_table(file, group + "/state");
  run.aux_state = read_table(file, group + "/aux_state");
  run.control = read_table(file, group + "/control");
  run.surface = read_table(file, group + "/surface");
  run.gain = read_table(file, group + "/gain");
  run.reference = read_table(file, group + "/reference");
  if (file.exists(group + "/events")) {
    const std::vector<std::size_t> dims = file.shape(group + "/events");
    // M x 4; files written before the projection column have M x 3.
    if (dims.size() != 2 || (dims[1] != 3 && dims[1] != 4))
      throw ResultsFileError(fmt::format("dataset {}/events is not M x 4 (or M x 3)", where));
    const std::vector<double> rows = file.doubles(group + "/events", 2);
    const std::size_t w = dims[1];
    for (std::size_t i = 0; i < dims[0]; ++i)
      run.events.push_back({rows[w * i], static_cast<int>(rows[w * i + 1]),
                            static_cast<EventKind>(static_cast<int>(rows[w * i + 2])), w == 4 ? rows[w * i + 3] : 0.0});
  }
  if (file.exists(group + "/steps")) {
    run.step_t = file.doubles(group + "/steps/t", 1);
    run.step_control = read_table(file, group + "/steps/control");
    run.step_surface = read_table(file, group + "/steps/surface");
    if (file.exists(group + "/steps/surface_rate")) run.step_surface_rate = read_table(file, group + "/steps/surface_rate");
  }
  const std::string status = file.string_attribute(group, "status");
  run.status.code = static_cast<RunStatus::Code>(file.long_attribute(group, "status_code"));
  run.status.t_reached = file.double_attribute(group, "t_reached");
  run.status.message = run.status.ok() ? std::string() : status;
  for (const auto& [name, member] : kStatsCounters) run.stats.*member = file.long_attribute(group, name);
  run.stats.wall_time_s = file.double_attribute(group, kWallTimeName);
  if (file.has_attribute(group, kSamplesName)) run.samples = file.long_attribute(group, kSamplesName);
  // What simulate() concluded about the run, as the binaries wrote it.
  if (file.has_attribute(group, "fixed_step.stable_h")) {
    FixedStepCheck check;
    check.h = file.double_attribute(group, "h");
    check.stable_h = file.double_attribute(group, "fixed_step.stable_h");
    check.fastest_rate = file.double_attribute(group, "fixed_step.fastest_rate");
    run.fixed_step = check;
  }
  if (file.has_attribute(group, "warnings")) {
    const std::string text = file.string_attribute(group, "warnings");
    for (std::size_t begin = 0; begin < text.size();) {
      const std::size_t end = std::min(text.find('\n', begin), text.size());
      run.warnings.push_back(text.substr(begin, end - begin));
      begin = end + 1;
    }
  }
  run.peaks = peaks_over(run);  // the recorded output samples: every one of the run
  return run;
}

}  // namespace quadsim
