#include "quadsim/io/summary_table.hpp"

#include <fmt/format.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <numeric>
#include <system_error>
#include <utility>

#include "quadsim/io/hdf5_handle.hpp"
#include "quadsim/io/output_path.hpp"

namespace quadsim {

namespace {

using namespace hdf5;  // the handles (io/hdf5_handle.hpp)

// A failed HDF5 call: a write (a full disk) or a read (a damaged file), with the
// operating system's or HDF5's reason. ResultsIoError: the input was fine (exit code 1);
// the sweep says which files are damaged inputs (ensemble/runner.cpp).
[[noreturn]] void fail(std::string_view call, const std::string& where) {
  throw ResultsIoError(fmt::format("HDF5 {} failed for {}{}", call, where, hdf5::error_detail()));
}
hid_t check_id(hid_t id, std::string_view call, const std::string& where) {
  if (id < 0) fail(call, where);
  return id;
}
void check_status(herr_t status, std::string_view call, const std::string& where) {
  if (status < 0) fail(call, where);
}
// The name of the HDF5 function in a call as written: "H5Dread(ds.get(), ...)" -> "H5Dread".
constexpr std::string_view function_of(std::string_view call) { return call.substr(0, call.find('(')); }
// The failing HDF5 function goes into the message (not the C++ call).
#define QUADSIM_H5_CHECK(call, where) check_status((call), function_of(#call), (where))

void quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

constexpr hsize_t kPartialChunkRows = 512;
constexpr hsize_t kFinalChunkRows = 4096;
constexpr unsigned kDeflateLevel = 4;

TypeHandle variable_string_type(const std::string& where) {
  TypeHandle t(check_id(H5Tcopy(H5T_C_S1), "H5Tcopy", where));
  QUADSIM_H5_CHECK(H5Tset_size(t.get(), H5T_VARIABLE), where);
  QUADSIM_H5_CHECK(H5Tset_cset(t.get(), H5T_CSET_UTF8), where);
  return t;
}

TypeHandle fixed_string_type(const std::string& where) {
  TypeHandle t(check_id(H5Tcopy(H5T_C_S1), "H5Tcopy", where));
  QUADSIM_H5_CHECK(H5Tset_size(t.get(), kPartialStringBytes), where);
  QUADSIM_H5_CHECK(H5Tset_strpad(t.get(), H5T_STR_NULLPAD), where);
  QUADSIM_H5_CHECK(H5Tset_cset(t.get(), H5T_CSET_UTF8), where);
  return t;
}

void write_string_attribute(hid_t object, const std::string& name, const std::string& value, const std::string& where) {
  const TypeHandle type = variable_string_type(where);
  const DataspaceHandle space(check_id(H5Screate(H5S_SCALAR), "H5Screate", where));
  const AttributeHandle attr(check_id(H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                         "H5Acreate2", where + " @" + name));
  const char* p = value.c_str();
  QUADSIM_H5_CHECK(H5Awrite(attr.get(), type.get(), &p), where);
}

void write_attributes(hid_t object, const Attributes& attributes, const std::string& where) {
  for (const auto& [name, value] : attributes) {
    const std::string w = where + " @" + name;
    if (const auto* s = std::get_if<std::string>(&value)) {
      write_string_attribute(object, name, *s, where);
    } else if (const auto* d = std::get_if<double>(&value)) {
      const DataspaceHandle space(check_id(H5Screate(H5S_SCALAR), "H5Screate", w));
      const AttributeHandle a(check_id(H5Acreate2(object, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                          "H5Acreate2", w));
      QUADSIM_H5_CHECK(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, d), w);
    } else if (const auto* l = std::get_if<long>(&value)) {
      const long long v = *l;
      const DataspaceHandle space(check_id(H5Screate(H5S_SCALAR), "H5Screate", w));
      const AttributeHandle a(check_id(H5Acreate2(object, name.c_str(), H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                          "H5Acreate2", w));
      QUADSIM_H5_CHECK(H5Awrite(a.get(), H5T_NATIVE_LLONG, &v), w);
    } else {
      const auto& v = std::get<std::vector<double>>(value);
      const hsize_t n = v.size();
      const DataspaceHandle space(check_id(v.empty() ? H5Screate(H5S_NULL) : H5Screate_simple(1, &n, nullptr), "H5Screate", w));
      const AttributeHandle a(check_id(H5Acreate2(object, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                          "H5Acreate2", w));
      if (!v.empty()) QUADSIM_H5_CHECK(H5Awrite(a.get(), H5T_NATIVE_DOUBLE, v.data()), w);
    }
  }
}

std::string joined_names(const SummarySchema& schema) {
  std::vector<std::string> names;
  for (const auto& c : schema) names.push_back(c.name);
  return join_names(names, "/sweep columns");
}

hsize_t extent(hid_t dataset, const std::string& where) {
  const DataspaceHandle space(check_id(H5Dget_space(dataset), "H5Dget_space", where));
  hsize_t dims[1] = {0};
  if (H5Sget_simple_extent_ndims(space.get()) != 1) throw ResultsFileError("not a 1-D column: " + where);
  QUADSIM_H5_CHECK(H5Sget_simple_extent_dims(space.get(), dims, nullptr), where);
  return dims[0];
}

// Grows a 1-D dataset from `at` to at + n rows and writes n elements of memory_type.
void write_rows(hid_t dataset, hsize_t at, hsize_t n, hid_t memory_type, const void* data, const std::string& where) {
  if (n == 0) return;
  const hsize_t new_size = at + n;
  QUADSIM_H5_CHECK(H5Dset_extent(dataset, &new_size), where);
  const DataspaceHandle file_space(check_id(H5Dget_space(dataset), "H5Dget_space", where));
  QUADSIM_H5_CHECK(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &at, nullptr, &n, nullptr), where);
  const DataspaceHandle memory_space(check_id(H5Screate_simple(1, &n, nullptr), "H5Screate_simple", where));
  QUADSIM_H5_CHECK(H5Dwrite(dataset, memory_type, memory_space.get(), file_space.get(), H5P_DEFAULT, data), where);
}

std::string cut(const std::string& s) {
  if (s.size() <= kPartialStringBytes) return s;
  std::size_t keep = kPartialStringBytes - 3;
  while (keep > 0 && (static_cast<unsigned char>(s[keep]) & 0xC0) == 0x80) --keep;  // whole UTF-8 characters
  return s.substr(0, keep) + "...";
}

}  // namespace

// ---- writer ----------------------------------------------------------------------

struct SummaryTableWriter::Impl {
  std::filesystem::path path;
  SummarySchema schema;
  FileHandle file;
  std::vector<DatasetHandle> columns;
  std::vector<std::size_t> slot;  // per column: index into numbers or text
  std::vector<SummaryRow> buffer;
  hsize_t written = 0;
  TypeHandle fixed_string;

  std::string where(const std::string& object) const { return path.string() + ":" + object; }

  void write_buffer_column(std::size_t c) {
    const std::string w = where("/sweep/" + schema[c].name);
    const hsize_t n = buffer.size();
    if (schema[c].type == SummaryColumn::Type::kString) {
      std::vector<char> bytes(n * kPartialStringBytes, '\0');
      for (hsize_t r = 0; r < n; ++r) {
        const std::string s = cut(buffer[r].text[slot[c]]);
        std::memcpy(bytes.data() + r * kPartialStringBytes, s.data(), s.size());
      }
      write_rows(columns[c].get(), written, n, fixed_string.get(), bytes.data(), w);
    } else if (schema[c].type == SummaryColumn::Type::kInteger) {
      std::vector<long long> v(n);
      for (hsize_t r = 0; r < n; ++r) v[r] = static_cast<long long>(buffer[r].numbers[slot[c]]);
      write_rows(columns[c].get(), written, n, H5T_NATIVE_LLONG, v.data(), w);
    } else {
      std::vector<double> v(n);
      for (hsize_t r = 0; r < n; ++r) v[r] = buffer[r].numbers[slot[c]];
      write_rows(columns[c].get(), written, n, H5T_NATIVE_DOUBLE, v.data(), w);
    }
    QUADSIM_H5_CHECK(H5Dflush(columns[c].get()), w);
  }

  void copy_rows(const SummaryTableReader& source);
};

void SummaryTableWriter::Impl::copy_rows(const SummaryTableReader& source) {
  std::vector<std::string> names;
  for (const auto& c : schema) names.push_back(c.name);
  if (source.column_names() != names)
    throw ResultsFileError(fmt::format("{}: its summary table has other columns than this sweep's", where("/sweep")));
  const std::size_t n = source.rows();
  if (n == 0) return;
  const auto write_column = [&](std::size_t c) {
    const SummaryColumn& col = schema[c];
    const std::string w = where("/sweep/" + col.name);
    if (col.type == SummaryColumn::Type::kString) {
      const std::vector<std::string> v = source.strings(col.name);
      std::vector<char> bytes(n * kPartialStringBytes, '\0');
      for (std::size_t r = 0; r < n; ++r) {
        const std::string s = cut(v[r]);
        std::memcpy(bytes.data() + r * kPartialStringBytes, s.data(), s.size());
      }
      write_rows(columns[c].get(), written, n, fixed_string.get(), bytes.data(), w);
    } else {
      const std::vector<double> v = source.numbers(col.name);
      if (col.type == SummaryColumn::Type::kInteger) {
        std::vector<long long> l(v.begin(), v.end());
        write_rows(columns[c].get(), written, n, H5T_NATIVE_LLONG, l.data(), w);
      } else {
        write_rows(columns[c].get(), written, n, H5T_NATIVE_DOUBLE, v.data(), w);
      }
    }
    QUADSIM_H5_CHECK(H5Dflush(columns[c].get()), w);
  };
  for (std::size_t c = 1; c < schema.size(); ++c) write_column(c);
  write_column(0);
  written += n;
}

SummaryTableWriter::SummaryTableWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SummaryTableWriter::SummaryTableWriter(SummaryTableWriter&& other) noexcept = default;
SummaryTableWriter& SummaryTableWriter::operator=(SummaryTableWriter&& other) noexcept = default;

SummaryTableWriter::~SummaryTableWriter() {
  if (!impl_ || !impl_->file.valid()) return;
  try {
    close();
  } catch (...) {
    // A destructor must not throw; the rows flushed before are in the file.
  }
}

SummaryTableWriter SummaryTableWriter::create(const std::filesystem::path& final_path, const SummarySchema& schema,
                                              const Attributes& file_attributes, const SummaryTableReader* copy_from) {
  quiet();
  if (schema.empty() || schema[0].name != "index" || schema[0].type != SummaryColumn::Type::kInteger)
    throw ResultsFileError("summary table: column 0 must be the integer column 'index'");
  auto impl = std::make_unique<Impl>();
  impl->schema = schema;
  const std::filesystem::path folder = final_path.has_parent_path() ? final_path.parent_path() : ".";
  remove_stale_temporaries(final_path);
  const std::filesystem::path temporary =
      folder / fmt::format(".{}.sweep.{}.tmp", final_path.filename().string(), static_cast<long>(::getpid()));
  impl->path = temporary;
  std::size_t numbers = 0, texts = 0;
  for (const auto& c : schema) impl->slot.push_back(c.type == SummaryColumn::Type::kString ? texts++ : numbers++);

  try {
    const PropListHandle fapl(check_id(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate", impl->where("/")));
    QUADSIM_H5_CHECK(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST), impl->where("/"));
    impl->file = FileHandle(check_id(H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), "H5Fcreate",
                             impl->where("/")));
    write_attributes(impl->file.get(), file_attributes, impl->where("/"));
    const GroupHandle group(check_id(H5Gcreate2(impl->file.get(), "sweep", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                             "H5Gcreate2", impl->where("/sweep")));
    write_string_attribute(group.get(), "columns", joined_names(schema), impl->where("/sweep"));
    write_string_attribute(group.get(), "committed_by", "index", impl->where("/sweep"));
    impl->fixed_string = fixed_string_type(impl->where("/sweep"));
    for (const auto& c : schema) {
      const std::string w = impl->where("/sweep/" + c.name);
      const hsize_t zero = 0, unlimited = H5S_UNLIMITED, chunk = kPartialChunkRows;
      const DataspaceHandle space(check_id(H5Screate_simple(1, &zero, &unlimited), "H5Screate_simple", w));
      const PropListHandle dcpl(check_id(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate", w));
      QUADSIM_H5_CHECK(H5Pset_chunk(dcpl.get(), 1, &chunk), w);
      hid_t type = c.type == SummaryColumn::Type::kFloat ? H5T_IEEE_F64LE : H5T_STD_I64LE;
      if (c.type == SummaryColumn::Type::kString) {
        type = impl->fixed_string.get();
        // Mostly padding: deflated, a 256-byte "ok" takes a few bytes.
        if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) {
          QUADSIM_H5_CHECK(H5Pset_shuffle(dcpl.get()), w);
          QUADSIM_H5_CHECK(H5Pset_deflate(dcpl.get(), kDeflateLevel), w);
        }
      }
      // A checksum per chunk (Fletcher-32): a row overwritten on disk after a kill is
      // found when --resume reads it back (H5Dread fails: the file is damaged) instead of
      // being carried into the final table (docs/results_format.md §7.3).
      if (H5Zfilter_avail(H5Z_FILTER_FLETCHER32) > 0) QUADSIM_H5_CHECK(H5Pset_fletcher32(dcpl.get()), w);
      DatasetHandle ds(check_id(H5Dcreate2(group.get(), c.name.c_str(), type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                        "H5Dcreate2", w));
      Attributes attrs = {{"units", c.unit}, {"doc", c.doc}};
      write_attributes(ds.get(), attrs, w);
      impl->columns.push_back(std::move(ds));
    }
    QUADSIM_H5_CHECK(H5Fstart_swmr_write(impl->file.get()), impl->where("/"));
    if (copy_from) impl->copy_rows(*copy_from);
    std::error_code ec;
    std::filesystem::rename(temporary, final_path, ec);
    if (ec) throw ResultsFileError(fmt::format("rename {} -> {}: {}", temporary.string(), final_path.string(), ec.message()));
    impl->path = final_path;
  } catch (...) {
    impl->columns.clear();
    impl->file.reset();
    std::error_code ec;
    std::filesystem::remove(temporary, ec);
    throw;
  }
  return SummaryTableWriter(std::move(impl));
}

void SummaryTableWriter::append(const SummaryRow& row) {
  std::size_t numbers = 0, texts = 0;
  for (const auto& c : impl_->schema) (c.type == SummaryColumn::Type::kString ? texts : numbers)++;
  if (row.numbers.size() != numbers || row.text.size() != texts)
    throw ResultsFileError(fmt::format("summary row of {} numbers and {} strings for a table of {} and {}",
                                       row.numbers.size(), row.text.size(), numbers, texts));
  impl_->buffer.push_back(row);
}

void SummaryTableWriter::flush() {
  if (impl_->buffer.empty()) return;
  quiet();
  for (std::size_t c = 1; c < impl_->schema.size(); ++c) impl_->write_buffer_column(c);
  impl_->write_buffer_column(0);  // the commit: rows below index's length are complete
  impl_->written += impl_->buffer.size();
  impl_->buffer.clear();
}

std::size_t SummaryTableWriter::rows() const { return impl_->written; }
std::size_t SummaryTableWriter::buffered() const { return impl_->buffer.size(); }

void SummaryTableWriter::close() {
  flush();
  impl_->columns.clear();
  const std::string w = impl_->where("/");
  if (H5Fclose(impl_->file.release()) < 0) fail("H5Fclose", w);
}

// ---- reader ----------------------------------------------------------------------

struct SummaryTableReader::Impl {
  std::filesystem::path path;
  FileHandle file;
  std::size_t rows = 0;
  std::string where(const std::string& object) const { return path.string() + ":" + object; }
  DatasetHandle open(const std::string& column) const {
    const std::string name = "/sweep/" + column;
    return DatasetHandle(check_id(H5Dopen2(file.get(), name.c_str(), H5P_DEFAULT), "H5Dopen2", where(name)));
  }
  // A selection of the first `rows` elements of a column.
  DataspaceHandle first_rows(hid_t dataset, const std::string& w) const {
    if (extent(dataset, w) < rows) throw ResultsFileError(fmt::format("{} has fewer rows than /sweep/index", w));
    DataspaceHandle space(check_id(H5Dget_space(dataset), "H5Dget_space", w));
    const hsize_t start = 0, count = rows;
    if (rows > 0) QUADSIM_H5_CHECK(H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, &start, nullptr, &count, nullptr), w);
    return space;
  }
};

SummaryTableReader::SummaryTableReader(const std::filesystem::path& file) : impl_(std::make_unique<Impl>()) {
  quiet();
  impl_->path = file;
  // A partial file still marked as written in SWMR mode (its writer was killed) opens
  // only for SWMR reading; any other file opens normally.
  hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) id = open_swmr_read(file);
  if (id < 0) throw ResultsFileError(fmt::format("{}: cannot open as an HDF5 file", file.string()));
  impl_->file = FileHandle(id);
  if (H5Lexists(id, "sweep", H5P_DEFAULT) <= 0 || H5Lexists(id, "/sweep/index", H5P_DEFAULT) <= 0)
    throw ResultsFileError(fmt::format("{}: no sweep summary table (/sweep/index)", file.string()));
  const DatasetHandle index = impl_->open("index");
  impl_->rows = extent(index.get(), impl_->where("/sweep/index"));
}

SummaryTableReader::SummaryTableReader(SummaryTableReader&& other) noexcept = default;
SummaryTableReader& SummaryTableReader::operator=(SummaryTableReader&& other) noexcept = default;
SummaryTableReader::~SummaryTableReader() = default;

std::size_t SummaryTableReader::rows() const { return impl_->rows; }

std::vector<std::string> SummaryTableReader::column_names() const {
  const GroupHandle group(check_id(H5Gopen2(impl_->file.get(), "sweep", H5P_DEFAULT), "H5Gopen2", impl_->where("/sweep")));
  const std::string w = impl_->where("/sweep @columns");
  const AttributeHandle attr(check_id(H5Aopen(group.get(), "columns", H5P_DEFAULT), "H5Aopen", w));
  const TypeHandle type(check_id(H5Aget_type(attr.get()), "H5Aget_type", w));
  if (H5Tis_variable_str(type.get()) <= 0) throw ResultsFileError("not a variable-length string: " + w);
  char* p = nullptr;
  QUADSIM_H5_CHECK(H5Aread(attr.get(), type.get(), &p), w);
  std::string s = p ? p : "";
  H5free_memory(p);
  return split_names(s);
}

std::vector<double> SummaryTableReader::numbers(const std::string& column) const {
  quiet();
  const std::string w = impl_->where("/sweep/" + column);
  const DatasetHandle ds = impl_->open(column);
  const DataspaceHandle file_space = impl_->first_rows(ds.get(), w);
  std::vector<double> v(impl_->rows);
  if (v.empty()) return v;
  const hsize_t n = v.size();
  const DataspaceHandle memory(check_id(H5Screate_simple(1, &n, nullptr), "H5Screate_simple", w));
  QUADSIM_H5_CHECK(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, memory.get(), file_space.get(), H5P_DEFAULT, v.data()), w);
  return v;
}

bool SummaryTableReader::is_string_column(const std::string& column) const {
  const DatasetHandle ds = impl_->open(column);
  const TypeHandle type(check_id(H5Dget_type(ds.get()), "H5Dget_type", impl_->where("/sweep/" + column)));
  return H5Tget_class(type.get()) == H5T_STRING;
}

SummarySchema SummaryTableReader::schema() const {
  quiet();
  SummarySchema out;
  for (const std::string& name : column_names()) {
    const std::string w = impl_->where("/sweep/" + name);
    const DatasetHandle ds = impl_->open(name);
    const TypeHandle type(check_id(H5Dget_type(ds.get()), "H5Dget_type", w));
    SummaryColumn c;
    c.name = name;
    const H5T_class_t cls = H5Tget_class(type.get());
    c.type = cls == H5T_STRING ? SummaryColumn::Type::kString
             : cls == H5T_INTEGER ? SummaryColumn::Type::kInteger
                                  : SummaryColumn::Type::kFloat;
    const auto text = [&](const char* attribute) -> std::string {
      if (H5Aexists(ds.get(), attribute) <= 0) return {};
      const std::string aw = w + " @" + attribute;
      const AttributeHandle attr(check_id(H5Aopen(ds.get(), attribute, H5P_DEFAULT), "H5Aopen", aw));
      const TypeHandle t(check_id(H5Aget_type(attr.get()), "H5Aget_type", aw));
      if (H5Tget_class(t.get()) != H5T_STRING || H5Tis_variable_str(t.get()) <= 0) return {};
      char* p = nullptr;
      QUADSIM_H5_CHECK(H5Aread(attr.get(), t.get(), &p), aw);
      std::string v = p ? p : "";
      H5free_memory(p);
      return v;
    };
    c.unit = text("units");
    c.doc = text("doc");
    out.push_back(std::move(c));
  }
  return out;
}

std::vector<std::string> SummaryTableReader::strings(const std::string& column) const {
  quiet();
  const std::string w = impl_->where("/sweep/" + column);
  const DatasetHandle ds = impl_->open(column);
  const DataspaceHandle file_space = impl_->first_rows(ds.get(), w);
  const TypeHandle file_type(check_id(H5Dget_type(ds.get()), "H5Dget_type", w));
  if (H5Tget_class(file_type.get()) != H5T_STRING) throw ResultsFileError("not a string column: " + w);
  std::vector<std::string> out;
  const hsize_t n = impl_->rows;
  if (n == 0) return out;
  const DataspaceHandle memory(check_id(H5Screate_simple(1, &n, nullptr), "H5Screate_simple", w));
  if (H5Tis_variable_str(file_type.get()) > 0) {
    const TypeHandle type = variable_string_type(w);
    std::vector<char*> p(n, nullptr);
    QUADSIM_H5_CHECK(H5Dread(ds.get(), type.get(), memory.get(), file_space.get(), H5P_DEFAULT, p.data()), w);
    for (char* s : p) out.emplace_back(s ? s : "");
    QUADSIM_H5_CHECK(H5Dvlen_reclaim(type.get(), memory.get(), H5P_DEFAULT, p.data()), w);
  } else {
    const std::size_t width = H5Tget_size(file_type.get());
    std::vector<char> bytes(n * width);
    QUADSIM_H5_CHECK(H5Dread(ds.get(), file_type.get(), memory.get(), file_space.get(), H5P_DEFAULT, bytes.data()), w);
    for (hsize_t r = 0; r < n; ++r) {
      const char* b = bytes.data() + r * width;
      out.emplace_back(b, strnlen(b, width));
    }
  }
  return out;
}

bool SummaryTableReader::has_file_attribute(const std::string& name) const {
  return H5Aexists(impl_->file.get(), name.c_str()) > 0;
}

std::string SummaryTableReader::string_file_attribute(const std::string& name) const {
  quiet();
  const std::string w = impl_->where("/ @" + name);
  const AttributeHandle attr(check_id(H5Aopen(impl_->file.get(), name.c_str(), H5P_DEFAULT), "H5Aopen", w));
  const TypeHandle type(check_id(H5Aget_type(attr.get()), "H5Aget_type", w));
  if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) <= 0)
    throw ResultsFileError("not a variable-length string attribute: " + w);
  char* p = nullptr;
  QUADSIM_H5_CHECK(H5Aread(attr.get(), type.get(), &p), w);
  std::string s = p ? p : "";
  H5free_memory(p);
  return s;
}

// ---- final table -------------------------------------------------------------------

std::size_t write_summary_table(ResultsFile& file, const SummarySchema& schema, const SummaryTableReader& source,
                                const Attributes& table_attributes) {
  // Rows in index order, the first of repeated indices kept.
  const std::vector<double> index = source.numbers("index");
  std::vector<std::size_t> order(index.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return index[a] < index[b]; });
  order.erase(std::unique(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return index[a] == index[b]; }),
              order.end());

  if (!file.exists("/sweep")) file.create_group("/sweep");
  Attributes group_attrs = {{"columns", joined_names(schema)}};
  group_attrs.insert(group_attrs.end(), table_attributes.begin(), table_attributes.end());
  file.set_attributes("/sweep", group_attrs);
  const std::size_t chunk = std::clamp<std::size_t>(order.size(), 1, kFinalChunkRows);
  for (const SummaryColumn& col : schema) {
    const std::string path = "/sweep/" + col.name;
    const Attributes attrs = {{"units", col.unit}, {"doc", col.doc}};
    if (col.type == SummaryColumn::Type::kString) {
      const std::vector<std::string> v = source.strings(col.name);
      std::vector<std::string> sorted;
      sorted.reserve(order.size());
      for (std::size_t r : order) sorted.push_back(v[r]);
      file.create_appendable(path, ResultsFile::ElementType::kString, 0, attrs, chunk);
      file.append(path, sorted);
    } else {
      const std::vector<double> v = source.numbers(col.name);
      if (col.type == SummaryColumn::Type::kInteger) {
        std::vector<long> sorted;
        sorted.reserve(order.size());
        for (std::size_t r : order) sorted.push_back(static_cast<long>(v[r]));
        file.create_appendable(path, ResultsFile::ElementType::kInteger, 0, attrs, chunk);
        file.append(path, std::span<const long>(sorted));
      } else {
        std::vector<double> sorted;
        sorted.reserve(order.size());
        for (std::size_t r : order) sorted.push_back(v[r]);
        file.create_appendable(path, ResultsFile::ElementType::kDouble, 0, attrs, chunk);
        file.append(path, std::span<const double>(sorted));
      }
    }
    // The rows' dimension is `index` (docs/results_format.md §8): xarray opens /sweep as
    // one variable per column along it.
    if (&col == &schema.front())
      file.make_dimension_scale(path);
    else
      file.attach_dimension_scales(path, {"/sweep/" + schema.front().name});
  }
  return order.size();
}

#undef QUADSIM_H5_CHECK

SummaryLayout::SummaryLayout(const SummarySchema& schema) {
  for (const SummaryColumn& c : schema) {
    const bool text = c.type == SummaryColumn::Type::kString;
    slots_.push_back({c.name, {text, text ? texts_++ : numbers_++}});
  }
  std::sort(slots_.begin(), slots_.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t i = 1; i < slots_.size(); ++i)
    if (slots_[i].first == slots_[i - 1].first)
      throw std::logic_error("summary schema: column " + slots_[i].first + " twice");
}

const SummaryLayout::Slot& SummaryLayout::slot(const std::string& column) const {
  const auto it = std::lower_bound(slots_.begin(), slots_.end(), column,
                                   [](const auto& s, const std::string& name) { return s.first < name; });
  if (it == slots_.end() || it->first != column) throw std::logic_error("summary row: no column " + column);
  return it->second;
}

std::size_t SummaryLayout::number_slot(const std::string& column) const {
  const Slot& s = slot(column);
  if (s.text) throw std::logic_error("summary row: " + column + " is a string column");
  return s.index;
}

SummaryLayout::Row::Row(const SummaryLayout& layout) : layout_(&layout) {
  row_.numbers.assign(layout.numbers_, std::numeric_limits<double>::quiet_NaN());
  row_.text.assign(layout.texts_, std::string());
}

void SummaryLayout::Row::set(const std::string& column, double value) {
  row_.numbers[layout_->number_slot(column)] = value;
}

void SummaryLayout::Row::set(const std::string& column, std::string value) {
  const Slot& s = layout_->slot(column);
  if (!s.text) throw std::logic_error("summary row: " + column + " is a numeric column");
  row_.text[s.index] = std::move(value);
}

}  // namespace quadsim
