#include "quadsim/io/hdf5_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <hdf5.h>
#include <H5DSpublic.h>  // dimension scales: the high-level library, hdf5_hl
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <unordered_set>

#include <fmt/format.h>

#include "quadsim/io/hdf5_handle.hpp"
#include "quadsim/io/output_path.hpp"

namespace quadsim {

namespace fs = std::filesystem;

namespace {

using namespace hdf5;  // the handles (io/hdf5_handle.hpp)

// ---- errors -------------------------------------------------------------------

// After a failed write (a full disk, a file size limit) HDF5 1.10 can close the file
// only once, unsuccessfully: closing it again, as the library's exit handler
// (H5_term_library) does, crashes. Every file is closed explicitly (commit, or the
// destructor, which then removes the temporary), so that exit handler is not installed.
[[maybe_unused]] const bool kNoHdf5ExitHandler = [] { return H5dont_atexit() >= 0; }();

// HDF5 prints its error stack to stderr by default; we report through exceptions.
void silence_hdf5_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

struct ErrorStackText {
  std::string innermost;  // the root cause's description
  std::string os_error;   // "No space left on device", when a system call failed
};

herr_t collect_error(unsigned n, const H5E_error2_t* error, void* data) {
  auto& text = *static_cast<ErrorStackText*>(data);
  if (error->desc == nullptr) return 0;
  const std::string_view desc(error->desc);
  if (n == 0) text.innermost = desc;
  // The file drivers describe a failed read/write as "... errno = 28, error message =
  // 'No space left on device', ...".
  constexpr std::string_view kTag = "error message = '";
  if (const auto at = desc.find(kTag); at != std::string_view::npos && text.os_error.empty()) {
    const auto begin = at + kTag.size();
    text.os_error = desc.substr(begin, desc.find('\'', begin) - begin);
  }
  return 0;
}

// "file:/object/path", the form used in every message.
std::string location(const fs::path& file, std::string_view object) {
  return fmt::format("{}:{}", file.string(), object);
}

std::string child(const std::string& where, std::string_view name) {
  return fmt::format("{}{}{}", where, where.ends_with('/') ? "" : "/", name);
}

// An attribute named in a message, "OBJECT attribute 'NAME'", formatted only when a
// message needs it: a file has over a hundred attributes, and every call names its
// object in case it fails.
struct AttributeWhere {
  const std::string& object;
  const std::string& name;
};

const std::string& describe(const std::string& where) { return where; }
std::string describe(const AttributeWhere& where) { return fmt::format("{} attribute '{}'", where.object, where.name); }

template <typename Where>
[[noreturn]] void fail(std::string_view call, const Where& where) {
  throw ResultsIoError(fmt::format("HDF5 {} failed for {}{}", call, describe(where), hdf5::error_detail()));
}

// hid_t (an identifier) and herr_t / htri_t (a status) are distinct integer types.
template <typename Where = std::string>
hid_t check_id(hid_t id, std::string_view call, const Where& where) {
  if (id < 0) fail(call, where);
  return id;
}

template <typename Where = std::string>
int check_status(int status, std::string_view call, const Where& where) {
  if (status < 0) fail(call, where);
  return status;
}

// ---- attributes -----------------------------------------------------------------

TypeHandle utf8_string_type(const std::string& where) {
  TypeHandle type(check_id(H5Tcopy(H5T_C_S1), "H5Tcopy", where));
  check_status(H5Tset_size(type.get(), H5T_VARIABLE), "H5Tset_size", where);
  check_status(H5Tset_cset(type.get(), H5T_CSET_UTF8), "H5Tset_cset", where);
  return type;
}

// Replaces an attribute of the same name. `had_attributes`: whether the object had any
// before this batch; a new object has none, and the look-up before each create (a search
// of its attribute index) is then skipped unless the create itself finds the name taken.
AttributeHandle create_attribute(hid_t object, const std::string& name, hid_t file_type, hid_t space,
                                 bool had_attributes, const AttributeWhere& where) {
  if (!had_attributes) {
    const hid_t id = H5Acreate2(object, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (id >= 0) return AttributeHandle(id);
  }
  if (check_status(H5Aexists(object, name.c_str()), "H5Aexists", where) > 0)
    check_status(H5Adelete(object, name.c_str()), "H5Adelete", where);
  return AttributeHandle(check_id(H5Acreate2(object, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT),
                                  "H5Acreate2", where));
}

// string_type and scalar_space: the file's one variable-length UTF-8 string type and one
// scalar dataspace for all its attributes (H5Acreate2 copies what it needs from them).
void write_attribute(hid_t object, const std::string& name, const AttributeValue& value, hid_t string_type,
                     hid_t scalar_space, bool had_attributes, const std::string& object_where) {
  const AttributeWhere where{object_where, name};
  if (const auto* s = std::get_if<std::string>(&value)) {
    const hid_t type = string_type;
    const AttributeHandle attr = create_attribute(object, name, type, scalar_space, had_attributes, where);
    const char* text = s->c_str();
    check_status(H5Awrite(attr.get(), type, &text), "H5Awrite", where);
  } else if (const auto* l = std::get_if<long>(&value)) {
    const AttributeHandle attr = create_attribute(object, name, H5T_STD_I64LE, scalar_space, had_attributes, where);
    const long long v = *l;
    check_status(H5Awrite(attr.get(), H5T_NATIVE_LLONG, &v), "H5Awrite", where);
  } else if (const auto* d = std::get_if<double>(&value)) {
    const AttributeHandle attr = create_attribute(object, name, H5T_IEEE_F64LE, scalar_space, had_attributes, where);
    check_status(H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, d), "H5Awrite", where);
  } else {
    const auto& v = std::get<std::vector<double>>(value);
    const hsize_t n = v.size();
    const DataspaceHandle space(v.empty() ? check_id(H5Screate(H5S_NULL), "H5Screate", where)
                                          : check_id(H5Screate_simple(1, &n, nullptr), "H5Screate_simple", where));
    const AttributeHandle attr = create_attribute(object, name, H5T_IEEE_F64LE, space.get(), had_attributes, where);
    if (!v.empty()) check_status(H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, v.data()), "H5Awrite", where);
  }
}

// The string type and the scalar dataspace every attribute of a file is written with,
// made once per file (ResultsFile::Impl::attribute_types).
struct AttributeTypes {
  hid_t string_type;
  hid_t scalar_space;
};

// `fresh`: the object was just created, so it has no attributes to replace.
void write_attributes(hid_t object, const Attributes& attributes, const std::string& where, AttributeTypes types,
                      bool fresh) {
  if (attributes.empty()) return;
  bool had_attributes = false;
  if (!fresh) {
    H5O_info_t info;
    check_status(H5Oget_info2(object, &info, H5O_INFO_NUM_ATTRS), "H5Oget_info2", where);
    had_attributes = info.num_attrs > 0;
  }
  for (const auto& [name, value] : attributes)
    write_attribute(object, name, value, types.string_type, types.scalar_space, had_attributes, where);
}

AttributeHandle open_attribute(hid_t object, const std::string& name, const std::string& where) {
  return AttributeHandle(check_id(H5Aopen(object, name.c_str(), H5P_DEFAULT), "H5Aopen", where));
}

std::string read_string(hid_t object, const std::string& name, const std::string& object_where) {
  const std::string where = fmt::format("{} attribute '{}'", object_where, name);
  const AttributeHandle attr = open_attribute(object, name, where);
  const TypeHandle file_type(check_id(H5Aget_type(attr.get()), "H5Aget_type", where));
  if (H5Tget_class(file_type.get()) != H5T_STRING) throw ResultsFileError("not a string attribute: " + where);
  const DataspaceHandle space(check_id(H5Aget_space(attr.get()), "H5Aget_space", where));
  if (H5Sget_simple_extent_npoints(space.get()) != 1) throw ResultsFileError("not a scalar attribute: " + where);
  const TypeHandle memory_type(check_id(H5Tget_native_type(file_type.get(), H5T_DIR_ASCEND), "H5Tget_native_type", where));
  if (check_status(H5Tis_variable_str(file_type.get()), "H5Tis_variable_str", where) > 0) {
    char* text = nullptr;
    check_status(H5Aread(attr.get(), memory_type.get(), &text), "H5Aread", where);
    std::string result = text != nullptr ? text : "";
    H5free_memory(text);
    return result;
  }
  // Fixed length: null-terminated, null-padded or space-padded.
  std::string buffer(H5Tget_size(file_type.get()), '\0');
  check_status(H5Aread(attr.get(), memory_type.get(), buffer.data()), "H5Aread", where);
  buffer.resize(std::strlen(buffer.c_str()));
  if (H5Tget_strpad(file_type.get()) == H5T_STR_SPACEPAD) buffer.erase(buffer.find_last_not_of(' ') + 1);
  return buffer;
}

// Reads a numeric attribute as memory_type (conversion by HDF5); empty for a null space.
template <typename T>
std::vector<T> read_numbers(hid_t object, const std::string& name, hid_t memory_type, bool integers_only,
                            const std::string& object_where) {
  const std::string where = fmt::format("{} attribute '{}'", object_where, name);
  const AttributeHandle attr = open_attribute(object, name, where);
  const TypeHandle file_type(check_id(H5Aget_type(attr.get()), "H5Aget_type", where));
  const H5T_class_t type_class = H5Tget_class(file_type.get());
  if (type_class != H5T_INTEGER && (integers_only || type_class != H5T_FLOAT))
    throw ResultsFileError(fmt::format("not {} attribute: {}", integers_only ? "an integer" : "a numeric", where));
  const DataspaceHandle space(check_id(H5Aget_space(attr.get()), "H5Aget_space", where));
  if (H5Sget_simple_extent_type(space.get()) == H5S_NULL) return {};
  const auto n = check_id(H5Sget_simple_extent_npoints(space.get()), "H5Sget_simple_extent_npoints", where);
  std::vector<T> values(static_cast<std::size_t>(n));
  if (n > 0) check_status(H5Aread(attr.get(), memory_type, values.data()), "H5Aread", where);
  return values;
}

double read_one_double(hid_t object, const std::string& name, const std::string& where) {
  const auto v = read_numbers<double>(object, name, H5T_NATIVE_DOUBLE, false, where);
  if (v.size() != 1) throw ResultsFileError(fmt::format("attribute '{}' of {} holds {} values, expected 1", name, where, v.size()));
  return v[0];
}

long read_one_long(hid_t object, const std::string& name, const std::string& where) {
  const auto v = read_numbers<long long>(object, name, H5T_NATIVE_LLONG, true, where);
  if (v.size() != 1) throw ResultsFileError(fmt::format("attribute '{}' of {} holds {} values, expected 1", name, where, v.size()));
  return static_cast<long>(v[0]);
}

bool link_exists(hid_t location_id, const std::string& name, const std::string& where) {
  return check_status(H5Lexists(location_id, name.c_str(), H5P_DEFAULT), "H5Lexists", where) > 0;
}

// ---- datasets -------------------------------------------------------------------------

constexpr hsize_t kChunkRows = 1024;

bool deflate_available() {
  if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0) return false;
  unsigned config = 0;
  if (H5Zget_filter_info(H5Z_FILTER_DEFLATE, &config) < 0) return false;
  return (config & H5Z_FILTER_CONFIG_ENCODE_ENABLED) != 0;
}

// Shuffle + deflate at `level` (1-9; 0: none) on a chunked dataset's properties.
void apply_compression(hid_t dcpl, int level, const std::string& where) {
  if (level <= 0 || !deflate_available()) return;
  check_status(H5Pset_shuffle(dcpl), "H5Pset_shuffle", where);
  check_status(H5Pset_deflate(dcpl, static_cast<unsigned>(level)), "H5Pset_deflate", where);
}

// A rank-1 (dims = {N}) or rank-2 (dims = {N, cols}) row-major double dataset.
// Chunked (and compressed at `level`) unless a dimension is zero (chunks must not be empty).
void write_dataset(hid_t group, const std::string& name, const std::vector<hsize_t>& dims, const double* data,
                   const Attributes& attributes, const std::string& group_where, int level, AttributeTypes types) {
  const std::string where = child(group_where, name);
  const int rank = static_cast<int>(dims.size());
  const DataspaceHandle space(check_id(H5Screate_simple(rank, dims.data(), nullptr), "H5Screate_simple", where));
  const PropListHandle dcpl(check_id(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate", where));
  const bool any_zero = std::find(dims.begin(), dims.end(), hsize_t{0}) != dims.end();
  if (!any_zero) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = std::min(dims[0], kChunkRows);
    check_status(H5Pset_chunk(dcpl.get(), rank, chunk.data()), "H5Pset_chunk", where);
    apply_compression(dcpl.get(), level, where);
  }
  const DatasetHandle dataset(check_id(
      H5Dcreate2(group, name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
      "H5Dcreate2", where));
  if (!any_zero)
    check_status(H5Dwrite(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "H5Dwrite", where);
  write_attributes(dataset.get(), attributes, where, types, true);
}

DatasetHandle open_dataset(hid_t group, const std::string& name, const std::string& where) {
  return DatasetHandle(check_id(H5Dopen2(group, name.c_str(), H5P_DEFAULT), "H5Dopen2", where));
}

std::vector<hsize_t> dataset_dims(hid_t dataset, const std::string& where) {
  const DataspaceHandle space(check_id(H5Dget_space(dataset), "H5Dget_space", where));
  const int rank = check_status(H5Sget_simple_extent_ndims(space.get()), "H5Sget_simple_extent_ndims", where);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  check_status(H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr), "H5Sget_simple_extent_dims", where);
  return dims;
}

// The dataset's values (row-major) and its dimensions, checked against rank.
std::vector<double> read_values(hid_t group, const std::string& name, int rank, std::vector<hsize_t>& dims,
                                const std::string& group_where) {
  const std::string where = child(group_where, name);
  const DatasetHandle dataset = open_dataset(group, name, where);
  dims = dataset_dims(dataset.get(), where);
  if (static_cast<int>(dims.size()) != rank)
    throw ResultsFileError(fmt::format("dataset {} has rank {}, expected {}", where, dims.size(), rank));
  hsize_t n = 1;
  for (const hsize_t d : dims) n *= d;
  std::vector<double> values(n);
  if (n > 0)
    check_status(H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), "H5Dread",
                 where);
  return values;
}

// The transfer properties of a write of n variable-length strings: a type-conversion
// buffer of their size. HDF5's default buffer is 1 MiB, allocated and zeroed at every
// write that converts, as every string write does: that cost 50 us per dataset of a
// dozen column names, more than the rest of its creation. (A string takes 16 bytes in
// the file and a pointer in memory; the buffer holds at least one of the larger.)
constexpr std::size_t kStringConversionBytes = 64;

PropListHandle string_transfer(std::size_t n, const std::string& where) {
  PropListHandle transfer(check_id(H5Pcreate(H5P_DATASET_XFER), "H5Pcreate", where));
  check_status(H5Pset_buffer(transfer.get(), std::max<std::size_t>(n, 1) * kStringConversionBytes, nullptr, nullptr),
               "H5Pset_buffer", where);
  return transfer;
}

// A name unique in this process and, through the pid, among concurrent processes.
std::string unique_sibling_name(const fs::path& final_path, std::string_view kind) {
  static std::atomic<unsigned> counter{0};
  return hidden_sibling_name(final_path, kind, static_cast<long>(::getpid()), counter.fetch_add(1));
}

// "/a/b/c" -> ("/a/b", "c"); "/c" -> ("/", "c").
std::pair<std::string, std::string> parent_and_name(const std::string& object_path) {
  const auto slash = object_path.find_last_of('/');
  if (object_path.empty() || object_path.front() != '/' || slash == std::string::npos ||
      slash + 1 == object_path.size())
    throw ResultsFileError(fmt::format("invalid object path '{}' (absolute, not ending in '/')", object_path));
  return {slash == 0 ? std::string("/") : object_path.substr(0, slash), object_path.substr(slash + 1)};
}

// ---- dimension scales ----------------------------------------------------------------

// The attributes of HDF5's dimension scales (docs/results_format.md §8), laid out as the
// high-level library's H5DSset_scale and H5DSattach_scale lay them out (HDF5 1.10), but
// each written once: H5DSattach_scale, per dataset and axis, reads and rewrites the
// dataset's DIMENSION_LIST and reads, deletes and recreates the scale's REFERENCE_LIST
// one entry longer, after checks that open and compare both objects (docs/performance.md
// §11). h5py, xarray and the H5DS functions read them the same.

// A scale's CLASS and NAME: fixed-length ASCII strings, null-terminated, of the text's
// length plus one, scalar (H5LT_set_attribute_string).
void write_fixed_string(hid_t object, const char* name, const std::string& text, hid_t scalar_space,
                        const std::string& object_where) {
  const AttributeWhere where{object_where, name};
  const TypeHandle type(check_id(H5Tcopy(H5T_C_S1), "H5Tcopy", where));
  check_status(H5Tset_size(type.get(), text.size() + 1), "H5Tset_size", where);
  check_status(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), "H5Tset_strpad", where);
  // A scale made again (H5DSset_scale replaces both attributes) finds the names taken.
  const AttributeHandle attr = create_attribute(object, name, type.get(), scalar_space, false, where);
  check_status(H5Awrite(attr.get(), type.get(), text.c_str()), "H5Awrite", where);
}

// An entry of a scale's REFERENCE_LIST: a dataset attached to it and the axis (H5DS's
// ds_list_t; the file type is this struct's, 16 bytes, the axis a native int).
struct ReferenceListEntry {
  hobj_ref_t dataset;
  int axis;
};

hobj_ref_t object_reference(hid_t object, const std::string& where) {
  hobj_ref_t reference = 0;
  check_status(H5Rcreate(&reference, object, ".", H5R_OBJECT, -1), "H5Rcreate", where);
  return reference;
}

// DIMENSION_LIST: one variable-length array of object references per axis, the scales
// attached to it.
void write_dimension_list(hid_t dataset, std::vector<hobj_ref_t> scales, const std::string& dataset_where) {
  const AttributeWhere where{dataset_where, "DIMENSION_LIST"};
  const TypeHandle type(check_id(H5Tvlen_create(H5T_STD_REF_OBJ), "H5Tvlen_create", where));
  const hsize_t rank = scales.size();
  const DataspaceHandle space(check_id(H5Screate_simple(1, &rank, nullptr), "H5Screate_simple", where));
  std::vector<hvl_t> axes(scales.size());
  for (std::size_t axis = 0; axis < scales.size(); ++axis)
    axes[axis] = {1, &scales[axis]};
  const AttributeHandle attr = create_attribute(dataset, "DIMENSION_LIST", type.get(), space.get(), false, where);
  check_status(H5Awrite(attr.get(), type.get(), axes.data()), "H5Awrite", where);
}

// REFERENCE_LIST: the datasets attached to the scale, in the order attached.
void write_reference_list(hid_t scale, const std::vector<ReferenceListEntry>& entries, const std::string& scale_where) {
  const AttributeWhere where{scale_where, "REFERENCE_LIST"};
  const TypeHandle type(check_id(H5Tcreate(H5T_COMPOUND, sizeof(ReferenceListEntry)), "H5Tcreate", where));
  check_status(H5Tinsert(type.get(), "dataset", HOFFSET(ReferenceListEntry, dataset), H5T_STD_REF_OBJ), "H5Tinsert",
               where);
  check_status(H5Tinsert(type.get(), "dimension", HOFFSET(ReferenceListEntry, axis), H5T_NATIVE_INT), "H5Tinsert",
               where);
  const hsize_t n = entries.size();
  const DataspaceHandle space(check_id(H5Screate_simple(1, &n, nullptr), "H5Screate_simple", where));
  const AttributeHandle attr = create_attribute(scale, "REFERENCE_LIST", type.get(), space.get(), false, where);
  check_status(H5Awrite(attr.get(), type.get(), entries.data()), "H5Awrite", where);
}

// Whether every component of an absolute path exists (H5Lexists needs the parents).
bool path_exists(hid_t file, const std::string& object_path, const std::string& where) {
  if (object_path == "/") return true;
  for (std::size_t end = object_path.find('/', 1);; end = object_path.find('/', end + 1)) {
    if (!link_exists(file, object_path.substr(0, end), where)) return false;
    if (end == std::string::npos) return true;
  }
}

}  // namespace

std::string join_names(const std::vector<std::string>& names, const std::string& where) {
  std::string joined;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i].find(',') != std::string::npos)
      throw ResultsFileError(fmt::format("name '{}' of {} contains a comma", names[i], where));
    if (i > 0) joined += ',';
    joined += names[i];
  }
  return joined;
}

std::vector<std::string> split_names(const std::string& joined) {
  std::vector<std::string> names;
  if (joined.empty()) return names;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = joined.find(',', begin);
    names.push_back(joined.substr(begin, comma - begin));
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return names;
}


// ---- ResultsFile -----------------------------------------------------------------------

struct ResultsFile::Impl {
  fs::path final_path;
  fs::path temporary_path;  // set once the temporary file exists
  bool overwrite = false;
  int compression = 0;  // deflate level of numeric datasets, 0 = none
  OutputLock lock;      // final_path's, from create() until commit()
  FileHandle file;
  bool committed = false;
  // Datasets appended to, kept open from their creation (or first append) until commit
  // or finish_group of a group holding them: a run appends to each of its datasets once
  // per chunk, and opening one by its path costs more than writing a chunk of rows
  // (docs/performance.md §8). Also the datasets given dimension scales (Impl::dataset)
  // and the string columns (write_column).
  std::unordered_map<std::string, DatasetHandle> appending;
  // The groups datasets were written into, kept open as the datasets, and the one access
  // property list of the appended datasets: a run creates seven datasets in one group,
  // and each look-up by path or new property list costs HDF5 calls of its own
  // (docs/performance.md §13).
  std::unordered_map<std::string, GroupHandle> parents;
  PropListHandle append_access_list;
  // What every attribute is written with (write_attributes), made at the first; the
  // string type is also that of the file's string datasets and of their rows.
  TypeHandle string_type;
  DataspaceHandle scalar_space;
  // Dimension scales (docs/results_format.md §8): the datasets made scales, those given
  // theirs, and the attachments (a dataset and its scale per axis) whose DIMENSION_LIST
  // and REFERENCE_LIST attributes are not written yet. They are written together at the
  // next flush or the commit (write_dimension_lists), each attribute once.
  std::unordered_set<std::string> scales;
  std::unordered_set<std::string> attached;
  std::vector<std::pair<std::string, std::vector<std::string>>> attachments;
  std::unordered_set<std::string> listed_scales;  // their REFERENCE_LIST written

  AttributeTypes attribute_types() {
    if (!string_type.valid()) {
      const std::string at = where("/");
      string_type = utf8_string_type(at);
      scalar_space = DataspaceHandle(check_id(H5Screate(H5S_SCALAR), "H5Screate", at));
    }
    return {string_type.get(), scalar_space.get()};
  }
  hid_t utf8_type() { return attribute_types().string_type; }

  ~Impl() {
    appending.clear();  // first: HDF5 keeps a file open while any of its objects is open
    parents.clear();
    file.reset();  // after a failed write its close fails too; the id is not touched again
    if (!committed && !temporary_path.empty()) {
      std::error_code ignored;
      fs::remove(temporary_path, ignored);
      unregister_temporary(temporary_path);
    }
  }

  // How a dataset is opened for appending. No chunk cache: without one HDF5 writes the
  // rows of an uncompressed dataset straight to the file instead of copying them into
  // chunk buffers it allocates, fills and frees (docs/performance.md §5); the appends
  // write whole chunks where they can. Compressed chunks are still assembled in a buffer.
  hid_t append_access(const std::string& where) {
    if (!append_access_list.valid()) {
      PropListHandle dapl(check_id(H5Pcreate(H5P_DATASET_ACCESS), "H5Pcreate", where));
      check_status(H5Pset_chunk_cache(dapl.get(), 0, 0, H5D_CHUNK_CACHE_W0_DEFAULT), "H5Pset_chunk_cache", where);
      append_access_list = std::move(dapl);
    }
    return append_access_list.get();
  }

  // The group at group_path, opened once and kept open until commit or finish_group.
  hid_t parent_group(const std::string& group_path) {
    const auto found = parents.find(group_path);
    if (found != parents.end()) return found->second.get();
    GroupHandle group(check_id(H5Gopen2(file.get(), group_path.c_str(), H5P_DEFAULT), "H5Gopen2", where(group_path)));
    const hid_t id = group.get();
    parents.emplace(group_path, std::move(group));
    return id;
  }

  // The dataset at dataset_path, kept open for appending since its creation or its first
  // append.
  hid_t appendable(const std::string& dataset_path, const std::string& where) {
    const auto found = appending.find(dataset_path);
    if (found != appending.end()) return found->second.get();
    DatasetHandle dataset(check_id(H5Dopen2(file.get(), dataset_path.c_str(), append_access(where)), "H5Dopen2", where));
    const hid_t id = dataset.get();
    appending.emplace(dataset_path, std::move(dataset));
    return id;
  }

  // The dataset at dataset_path for its dimension scales: the handle kept for appending
  // or since write_column, else the dataset opened below its parent group and kept open
  // with the others (a table's column names are a scale, the scale of its
  // units, and attached to the table: opened once).
  hid_t dataset(const std::string& dataset_path, const std::string& where) {
    const auto found = appending.find(dataset_path);
    if (found != appending.end()) return found->second.get();
    const auto [parent, name] = parent_and_name(dataset_path);
    DatasetHandle dataset = open_dataset(parent_group(parent), name, where);
    const hid_t id = dataset.get();
    appending.emplace(dataset_path, std::move(dataset));
    return id;
  }

  std::string where(std::string_view object) const { return location(final_path, object); }

  void write_dimension_lists() {
    if (attachments.empty()) return;
    // A scale attached to before the last flush has its REFERENCE_LIST: extended by
    // H5DSattach_scale, which reads it back, as are the lists of the other attachments.
    const bool extends = std::any_of(attachments.begin(), attachments.end(), [&](const auto& attachment) {
      return std::any_of(attachment.second.begin(), attachment.second.end(),
                         [&](const std::string& scale) { return listed_scales.contains(scale); });
    });
    if (extends) {
      for (const auto& [dataset_path, scale_paths] : attachments)
        for (std::size_t axis = 0; axis < scale_paths.size(); ++axis)
          if (H5DSattach_scale(dataset(dataset_path, where(dataset_path)), dataset(scale_paths[axis], where(scale_paths[axis])),
                               static_cast<unsigned>(axis)) < 0)
            fail("H5DSattach_scale", fmt::format("{} (axis {}, scale {})", where(dataset_path), axis, scale_paths[axis]));
    } else {
      // The scales in the order first attached to, each with its datasets in the order
      // attached: H5DSattach_scale's order. Each found by its path through `listed`, so
      // that a sweep's file of thousands of runs, committed at once, costs time linear in
      // its attachments.
      struct ScaleReferences {
        const std::string* path;
        hobj_ref_t reference;
        std::vector<ReferenceListEntry> entries;
      };
      std::vector<ScaleReferences> references;
      std::unordered_map<std::string_view, std::size_t> listed;  // a scale's place in references
      for (const auto& [dataset_path, scale_paths] : attachments) {
        const std::string dataset_where = where(dataset_path);
        const hobj_ref_t dataset_reference = object_reference(dataset(dataset_path, dataset_where), dataset_where);
        std::vector<hobj_ref_t> axes;
        for (std::size_t axis = 0; axis < scale_paths.size(); ++axis) {
          const std::string& scale = scale_paths[axis];
          const auto [found, first] = listed.try_emplace(scale, references.size());
          if (first) {
            const std::string scale_where = where(scale);
            references.push_back({&scale, object_reference(dataset(scale, scale_where), scale_where), {}});
          }
          ScaleReferences& listing = references[found->second];
          axes.push_back(listing.reference);
          listing.entries.push_back({dataset_reference, static_cast<int>(axis)});
        }
        write_dimension_list(dataset(dataset_path, dataset_where), std::move(axes), dataset_where);
      }
      for (const ScaleReferences& scale : references)
        write_reference_list(dataset(*scale.path, where(*scale.path)), scale.entries, where(*scale.path));
    }
    for (const auto& attachment : attachments) listed_scales.insert(attachment.second.begin(), attachment.second.end());
    attachments.clear();
  }

  void require_open(std::string_view operation) const {
    if (committed || !file.valid())
      throw ResultsFileError(fmt::format("{}: results file '{}' is already committed", operation, final_path.string()));
  }
};

ResultsFile::ResultsFile(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ResultsFile::ResultsFile(ResultsFile&& other) noexcept = default;
ResultsFile& ResultsFile::operator=(ResultsFile&& other) noexcept = default;
ResultsFile::~ResultsFile() = default;

void ResultsFile::check_writable(const fs::path& final_path, bool overwrite) {
  check_output_file(final_path, overwrite, /*create_folders=*/false);
}

ResultsFile ResultsFile::create(const fs::path& final_path, bool overwrite, OutputLock lock) {
  check_writable(final_path, overwrite);
  if (!lock.held()) lock = OutputLock::acquire(final_path);
  remove_stale_temporaries(final_path);
  silence_hdf5_errors();
  auto impl = std::make_unique<Impl>();
  impl->lock = std::move(lock);
  impl->final_path = final_path;
  impl->overwrite = overwrite;
  const fs::path temporary = folder_of(final_path) / unique_sibling_name(final_path, "tmp");
  const std::string where = location(final_path, "/");
  const PropListHandle fapl(check_id(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate", where));
  // The 1.8 object format: readable by every HDF5 >= 1.8 (MATLAB, h5py, h5dump) and,
  // unlike the earliest format, allows attributes above 64 KiB (the configuration text).
  check_status(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18), "H5Pset_libver_bounds", where);
  // Registered before it exists, so that a signal arriving at any moment removes it.
  register_temporary(temporary);
  impl->temporary_path = temporary;
  impl->file = FileHandle(
      check_id(H5Fcreate(temporary.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl.get()), "H5Fcreate", where));
  return ResultsFile(std::move(impl));
}

const fs::path& ResultsFile::final_path() const { return impl_->final_path; }
const fs::path& ResultsFile::temporary_path() const { return impl_->temporary_path; }

void ResultsFile::set_file_attributes(const Attributes& attributes) {
  impl_->require_open("set_file_attributes");
  silence_hdf5_errors();
  write_attributes(impl_->file.get(), attributes, impl_->where("/"), impl_->attribute_types(), false);
}

void ResultsFile::set_compression(int level) {
  if (level < 0 || level > 9)
    throw ResultsFileError(fmt::format("compression level {}: expected 0 (none) to 9", level));
  impl_->compression = level;
}

void ResultsFile::set_attributes(const std::string& object_path, const Attributes& attributes) {
  impl_->require_open("set_attributes");
  silence_hdf5_errors();
  const std::string where = impl_->where(object_path);
  const ObjectHandle object(check_id(H5Oopen(impl_->file.get(), object_path.c_str(), H5P_DEFAULT), "H5Oopen", where));
  write_attributes(object.get(), attributes, where, impl_->attribute_types(), false);
}

bool ResultsFile::exists(const std::string& object_path) const {
  impl_->require_open("exists");
  silence_hdf5_errors();
  return path_exists(impl_->file.get(), object_path, impl_->where(object_path));
}

void ResultsFile::create_group(const std::string& group_path) {
  impl_->require_open("create_group");
  silence_hdf5_errors();
  const std::string where = impl_->where(group_path);
  parent_and_name(group_path);  // validates the path
  if (path_exists(impl_->file.get(), group_path, where))
    throw ResultsFileError(fmt::format("group {} already exists", where));
  const PropListHandle lcpl(check_id(H5Pcreate(H5P_LINK_CREATE), "H5Pcreate", where));
  check_status(H5Pset_create_intermediate_group(lcpl.get(), 1), "H5Pset_create_intermediate_group", where);
  GroupHandle(check_id(H5Gcreate2(impl_->file.get(), group_path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                       "H5Gcreate2", where));
}

void ResultsFile::write_doubles(const std::string& dataset_path, std::span<const double> values,
                                const std::vector<std::size_t>& dims, const Attributes& attributes) {
  impl_->require_open("write_doubles");
  silence_hdf5_errors();
  const auto [parent, name] = parent_and_name(dataset_path);
  const std::string parent_where = impl_->where(parent);
  std::size_t count = 1;
  for (const std::size_t d : dims) count *= d;
  if (dims.empty() || dims.size() > 2 || count != values.size())
    throw ResultsFileError(fmt::format("dataset {}: {} values for {} dimensions", impl_->where(dataset_path),
                                       values.size(), dims.size()));
  write_dataset(impl_->parent_group(parent), name, std::vector<hsize_t>(dims.begin(), dims.end()), values.data(), attributes,
                parent_where, impl_->compression, impl_->attribute_types());
}

void ResultsFile::write_column(const std::string& dataset_path, const Column& column, const Attributes& attributes) {
  impl_->require_open("write_column");
  silence_hdf5_errors();
  if (const auto* d = std::get_if<std::vector<double>>(&column)) {
    write_doubles(dataset_path, *d, {d->size()}, attributes);
    return;
  }
  const auto [parent, name] = parent_and_name(dataset_path);
  const std::string where = impl_->where(dataset_path);
  const hid_t group = impl_->parent_group(parent);
  const hsize_t n = std::visit([](const auto& v) { return static_cast<hsize_t>(v.size()); }, column);
  const DataspaceHandle space(check_id(H5Screate_simple(1, &n, nullptr), "H5Screate_simple", where));
  if (const auto* l = std::get_if<std::vector<long>>(&column)) {
    const std::vector<long long> values(l->begin(), l->end());
    const DatasetHandle ds(check_id(
        H5Dcreate2(group, name.c_str(), H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
        "H5Dcreate2", where));
    if (n > 0)
      check_status(H5Dwrite(ds.get(), H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), "H5Dwrite",
                   where);
    write_attributes(ds.get(), attributes, where, impl_->attribute_types(), true);
    return;
  }
  const auto& strings = std::get<std::vector<std::string>>(column);
  std::vector<const char*> pointers;
  for (const std::string& text : strings) pointers.push_back(text.c_str());
  const hid_t type = impl_->utf8_type();
  DatasetHandle ds(check_id(
      H5Dcreate2(group, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      "H5Dcreate2", where));
  if (n > 0)
    check_status(H5Dwrite(ds.get(), type, H5S_ALL, H5S_ALL, string_transfer(strings.size(), where).get(),
                          pointers.data()),
                 "H5Dwrite", where);
  write_attributes(ds.get(), attributes, where, impl_->attribute_types(), true);
  // Kept open with the appended datasets (Impl::dataset): a table's column names and
  // units become its dimension scale and coordinate (docs/results_format.md §8) right after.
  impl_->appending.emplace(dataset_path, std::move(ds));
}

void ResultsFile::create_appendable(const std::string& dataset_path, ElementType type, std::size_t cols,
                                    const Attributes& attributes, std::size_t chunk_rows) {
  impl_->require_open("create_appendable");
  silence_hdf5_errors();
  const auto [parent, name] = parent_and_name(dataset_path);
  const std::string where = impl_->where(dataset_path);
  const hid_t group = impl_->parent_group(parent);
  const int rank = cols == 0 ? 1 : 2;
  const hsize_t dims[2] = {0, cols}, max_dims[2] = {H5S_UNLIMITED, cols};
  const hsize_t chunk[2] = {std::max<hsize_t>(1, chunk_rows), std::max<hsize_t>(1, cols)};
  const DataspaceHandle space(check_id(H5Screate_simple(rank, dims, max_dims), "H5Screate_simple", where));
  const PropListHandle dcpl(check_id(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate", where));
  check_status(H5Pset_chunk(dcpl.get(), rank, chunk), "H5Pset_chunk", where);
  if (type != ElementType::kString) apply_compression(dcpl.get(), impl_->compression, where);
  // Uncompressed numbers: no fill value is written into a new chunk, so that a chunk the
  // appends fill whole goes from the caller's rows to the file without a chunk buffer
  // (append_rows; docs/performance.md §5). Rows past the extent are never read.
  if (type != ElementType::kString && (impl_->compression <= 0 || !deflate_available()))
    check_status(H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER), "H5Pset_fill_time", where);
  hid_t file_type = H5T_IEEE_F64LE;
  if (type == ElementType::kInteger) file_type = H5T_STD_I64LE;
  if (type == ElementType::kString) file_type = impl_->utf8_type();
  DatasetHandle dataset(check_id(
      H5Dcreate2(group, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), impl_->append_access(where)),
      "H5Dcreate2", where));
  write_attributes(dataset.get(), attributes, where, impl_->attribute_types(), true);
  impl_->appending.insert_or_assign(dataset_path, std::move(dataset));  // the appends follow
}

namespace {

// Grows the dataset by values_count / cols rows and writes memory (of memory_type) there.
void append_rows(hid_t dataset, const std::string& where, hid_t memory_type, const void* values,
                 std::size_t values_count, hid_t transfer = H5P_DEFAULT) {
  std::vector<hsize_t> dims = dataset_dims(dataset, where);
  const hsize_t cols = dims.size() == 2 ? dims[1] : 1;
  if (cols == 0 || values_count % cols != 0)
    throw ResultsFileError(fmt::format("append to {}: {} values do not fill rows of {}", where, values_count, cols));
  const hsize_t rows = values_count / cols;
  if (rows == 0) return;
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = dims[0];
  count[0] = rows;
  dims[0] += rows;
  check_status(H5Dset_extent(dataset, dims.data()), "H5Dset_extent", where);
  const DataspaceHandle file_space(check_id(H5Dget_space(dataset), "H5Dget_space", where));
  check_status(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
               "H5Sselect_hyperslab", where);
  const DataspaceHandle memory_space(check_id(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr),
                                              "H5Screate_simple", where));
  check_status(H5Dwrite(dataset, memory_type, memory_space.get(), file_space.get(), transfer, values),
               "H5Dwrite", where);
}

}  // namespace

void ResultsFile::append(const std::string& dataset_path, std::span<const double> values) {
  impl_->require_open("append");
  silence_hdf5_errors();
  const std::string where = impl_->where(dataset_path);
  append_rows(impl_->appendable(dataset_path, where), where, H5T_NATIVE_DOUBLE, values.data(), values.size());
}

void ResultsFile::append(const std::string& dataset_path, std::span<const long> values) {
  impl_->require_open("append");
  silence_hdf5_errors();
  const std::vector<long long> wide(values.begin(), values.end());
  const std::string where = impl_->where(dataset_path);
  append_rows(impl_->appendable(dataset_path, where), where, H5T_NATIVE_LLONG, wide.data(), wide.size());
}

void ResultsFile::append(const std::string& dataset_path, const std::vector<std::string>& values) {
  impl_->require_open("append");
  silence_hdf5_errors();
  const std::string where = impl_->where(dataset_path);
  std::vector<const char*> pointers;
  pointers.reserve(values.size());
  for (const std::string& text : values) pointers.push_back(text.c_str());
  const PropListHandle transfer = string_transfer(values.size(), where);
  append_rows(impl_->appendable(dataset_path, where), where, impl_->utf8_type(), pointers.data(), pointers.size(),
              transfer.get());
}

void ResultsFile::make_dimension_scale(const std::string& dataset_path) {
  impl_->require_open("make_dimension_scale");
  silence_hdf5_errors();
  const std::string where = impl_->where(dataset_path);
  if (impl_->attached.contains(dataset_path))  // as H5DSset_scale: a scale has no scales
    throw ResultsFileError(fmt::format("dataset {} has dimension scales: it cannot be one", where));
  const hid_t dataset = impl_->dataset(dataset_path, where);
  const hid_t scalar = impl_->attribute_types().scalar_space;
  write_fixed_string(dataset, "CLASS", "DIMENSION_SCALE", scalar, where);
  write_fixed_string(dataset, "NAME", parent_and_name(dataset_path).second, scalar, where);
  impl_->scales.insert(dataset_path);
}

void ResultsFile::attach_dimension_scales(const std::string& dataset_path,
                                          const std::vector<std::string>& scale_paths) {
  impl_->require_open("attach_dimension_scales");
  silence_hdf5_errors();
  const std::string where = impl_->where(dataset_path);
  const hid_t dataset = impl_->dataset(dataset_path, where);
  const std::size_t rank = dataset_dims(dataset, where).size();
  if (scale_paths.size() != rank)
    throw ResultsFileError(fmt::format("dataset {} has {} dimensions: {} scales given, expected one per dimension",
                                       where, rank, scale_paths.size()));
  if (impl_->scales.contains(dataset_path))
    throw ResultsFileError(fmt::format("dataset {} is a dimension scale: it cannot have scales", where));
  if (impl_->attached.contains(dataset_path))
    throw ResultsFileError(fmt::format("dataset {} already has its dimension scales", where));
  for (const std::string& scale : scale_paths) {
    impl_->dataset(scale, impl_->where(scale));  // it exists
    if (!impl_->scales.contains(scale))
      throw ResultsFileError(fmt::format("{} (for {}) is not a dimension scale", impl_->where(scale), where));
  }
  // Written with the others at the next flush or the commit (Impl::write_dimension_lists).
  impl_->attachments.emplace_back(dataset_path, scale_paths);
  impl_->attached.insert(dataset_path);
}

void ResultsFile::flush() {
  impl_->require_open("flush");
  silence_hdf5_errors();
  impl_->write_dimension_lists();
  check_status(H5Fflush(impl_->file.get(), H5F_SCOPE_GLOBAL), "H5Fflush", impl_->where("/"));
}

void ResultsFile::finish_group(const std::string& group_path) {
  impl_->require_open("finish_group");
  silence_hdf5_errors();
  impl_->write_dimension_lists();
  // Its handles closed: a sweep's final file holds thousands of runs, each with a few
  // dozen datasets and groups that would otherwise stay open until the commit.
  const std::string prefix = group_path.ends_with('/') ? group_path : group_path + "/";
  std::erase_if(impl_->appending, [&](const auto& entry) { return entry.first.starts_with(prefix); });
  std::erase_if(impl_->parents,
                [&](const auto& entry) { return entry.first == group_path || entry.first.starts_with(prefix); });
}

void ResultsFile::write_columns(const std::string& group_path, const Columns& columns,
                                const Attributes& group_attributes) {
  create_group(group_path);
  for (const auto& [name, column] : columns) write_column(group_path + "/" + name, column);
  set_attributes(group_path, group_attributes);
}

void ResultsFile::commit() {
  impl_->require_open("commit");
  silence_hdf5_errors();
  const std::string where = impl_->where("/");
  impl_->write_dimension_lists();
  // The datasets first: the file closes (and is complete on disk) only with its last object.
  impl_->appending.clear();
  impl_->parents.clear();
  // A failed close (a full disk) leaves the id unusable: it is released, never closed again.
  if (H5Fclose(impl_->file.release()) < 0) fail("H5Fclose", where);
  const fs::path& final_path = impl_->final_path;
  // What may have appeared at the final path meanwhile: only a regular file is replaced.
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(final_path, ec);
  if (fs::exists(status) && !fs::is_regular_file(status))
    throw ResultsFileError(
        fmt::format("results file '{}' appeared as a non-regular file while writing: not replaced", final_path.string()));
  const auto exists_error = [&] {
    return ResultsFileError(fmt::format("results file '{}' exists; pass --overwrite to replace it", final_path.string()));
  };
  int renamed = -1;
  if (!impl_->overwrite) {
    renamed = ::renameat2(AT_FDCWD, impl_->temporary_path.c_str(), AT_FDCWD, final_path.c_str(), RENAME_NOREPLACE);
    if (renamed != 0 && errno == EEXIST) throw exists_error();
    if (renamed != 0 && errno != EINVAL && errno != ENOSYS)  // EINVAL: a file system without RENAME_NOREPLACE
      throw ResultsIoError(fmt::format("cannot rename '{}' to '{}': {}", impl_->temporary_path.string(),
                                       final_path.string(), std::strerror(errno)));
    if (renamed != 0 && fs::exists(fs::symlink_status(final_path, ec))) throw exists_error();
  }
  if (renamed != 0 && ::rename(impl_->temporary_path.c_str(), final_path.c_str()) != 0)
    throw ResultsIoError(fmt::format("cannot rename '{}' to '{}': {}", impl_->temporary_path.string(),
                                     final_path.string(), std::strerror(errno)));
  impl_->committed = true;
  unregister_temporary(impl_->temporary_path);
  impl_->lock.release();
}

// ---- reading ---------------------------------------------------------------------------

struct Hdf5Reader::Impl {
  fs::path path;
  FileHandle file;
  std::string where(const std::string& object) const { return location(path, object); }
  ObjectHandle open(const std::string& object_path) const {
    return ObjectHandle(
        check_id(H5Oopen(file.get(), object_path.c_str(), H5P_DEFAULT), "H5Oopen", where(object_path)));
  }
};

Hdf5Reader::Hdf5Reader(const fs::path& file) : impl_(std::make_unique<Impl>()) {
  silence_hdf5_errors();
  impl_->path = file;
  // A sweep's partial file still marked as written in SWMR mode (its writer running, or
  // killed) opens only for SWMR reading; any other file opens normally.
  hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) id = open_swmr_read(file);
  impl_->file = FileHandle(check_id(id, "H5Fopen", location(file, "/")));
}
Hdf5Reader::Hdf5Reader(Hdf5Reader&& other) noexcept = default;
Hdf5Reader& Hdf5Reader::operator=(Hdf5Reader&& other) noexcept = default;
Hdf5Reader::~Hdf5Reader() = default;

const fs::path& Hdf5Reader::path() const { return impl_->path; }

bool Hdf5Reader::exists(const std::string& object_path) const {
  return path_exists(impl_->file.get(), object_path, impl_->where(object_path));
}

bool Hdf5Reader::has_attribute(const std::string& object_path, const std::string& name) const {
  const ObjectHandle object = impl_->open(object_path);
  return check_status(H5Aexists(object.get(), name.c_str()), "H5Aexists", impl_->where(object_path)) > 0;
}

namespace {
herr_t collect_link_name(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> Hdf5Reader::members(const std::string& group_path) const {
  const std::string where = impl_->where(group_path);
  const GroupHandle group(check_id(H5Gopen2(impl_->file.get(), group_path.c_str(), H5P_DEFAULT), "H5Gopen2", where));
  std::vector<std::string> names;
  check_status(H5Literate(group.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_link_name, &names), "H5Literate",
               where);
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::size_t> Hdf5Reader::shape(const std::string& dataset_path) const {
  const std::string where = impl_->where(dataset_path);
  const DatasetHandle dataset = open_dataset(impl_->file.get(), dataset_path, where);
  const std::vector<hsize_t> dims = dataset_dims(dataset.get(), where);
  return {dims.begin(), dims.end()};
}

std::vector<double> Hdf5Reader::doubles(const std::string& dataset_path, std::size_t rank) const {
  std::vector<hsize_t> dims;
  return read_values(impl_->file.get(), dataset_path, static_cast<int>(rank), dims, impl_->where("/"));
}

std::vector<long> Hdf5Reader::longs(const std::string& dataset_path) const {
  const std::string where = impl_->where(dataset_path);
  const DatasetHandle dataset = open_dataset(impl_->file.get(), dataset_path, where);
  const std::vector<hsize_t> dims = dataset_dims(dataset.get(), where);
  if (dims.size() != 1) throw ResultsFileError(fmt::format("dataset {} has rank {}, expected 1", where, dims.size()));
  std::vector<long long> values(dims[0]);
  if (!values.empty())
    check_status(H5Dread(dataset.get(), H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), "H5Dread",
                 where);
  return {values.begin(), values.end()};
}

std::vector<std::string> Hdf5Reader::strings(const std::string& dataset_path) const {
  const std::string where = impl_->where(dataset_path);
  const DatasetHandle dataset = open_dataset(impl_->file.get(), dataset_path, where);
  const std::vector<hsize_t> dims = dataset_dims(dataset.get(), where);
  if (dims.size() != 1) throw ResultsFileError(fmt::format("dataset {} has rank {}, expected 1", where, dims.size()));
  const TypeHandle type = utf8_string_type(where);
  std::vector<char*> pointers(dims[0], nullptr);
  if (!pointers.empty())
    check_status(H5Dread(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()), "H5Dread",
                 where);
  std::vector<std::string> values;
  values.reserve(pointers.size());
  for (char* p : pointers) {
    values.emplace_back(p != nullptr ? p : "");
    H5free_memory(p);
  }
  return values;
}

std::string Hdf5Reader::string_attribute(const std::string& object_path, const std::string& name) const {
  return read_string(impl_->open(object_path).get(), name, impl_->where(object_path));
}

double Hdf5Reader::double_attribute(const std::string& object_path, const std::string& name) const {
  return read_one_double(impl_->open(object_path).get(), name, impl_->where(object_path));
}

long Hdf5Reader::long_attribute(const std::string& object_path, const std::string& name) const {
  return read_one_long(impl_->open(object_path).get(), name, impl_->where(object_path));
}

std::vector<double> Hdf5Reader::double_array_attribute(const std::string& object_path, const std::string& name) const {
  return read_numbers<double>(impl_->open(object_path).get(), name, H5T_NATIVE_DOUBLE, false,
                              impl_->where(object_path));
}

std::optional<AttributeValue> Hdf5Reader::attribute(const std::string& object_path, const std::string& name) const {
  if (!has_attribute(object_path, name)) return std::nullopt;
  const ObjectHandle object = impl_->open(object_path);
  const std::string where = fmt::format("{} attribute '{}'", impl_->where(object_path), name);
  H5T_class_t type_class = H5T_NO_CLASS;
  bool scalar = false;
  {
    const AttributeHandle attr = open_attribute(object.get(), name, where);
    const TypeHandle file_type(check_id(H5Aget_type(attr.get()), "H5Aget_type", where));
    type_class = H5Tget_class(file_type.get());
    const DataspaceHandle space(check_id(H5Aget_space(attr.get()), "H5Aget_space", where));
    scalar = H5Sget_simple_extent_type(space.get()) == H5S_SCALAR;
  }
  if (type_class == H5T_STRING) return read_string(object.get(), name, impl_->where(object_path));
  if (type_class == H5T_INTEGER && scalar) return read_one_long(object.get(), name, impl_->where(object_path));
  if (type_class == H5T_FLOAT && scalar) return read_one_double(object.get(), name, impl_->where(object_path));
  return read_numbers<double>(object.get(), name, H5T_NATIVE_DOUBLE, false, impl_->where(object_path));
}

std::vector<std::string> read_group_members(const fs::path& file, const std::string& group_path) {
  return Hdf5Reader(file).members(group_path);
}

std::vector<double> read_column(const fs::path& file, const std::string& dataset_path) {
  return Hdf5Reader(file).doubles(dataset_path, 1);
}

std::vector<std::size_t> read_dataset_shape(const fs::path& file, const std::string& dataset_path) {
  return Hdf5Reader(file).shape(dataset_path);
}

std::string read_string_attribute(const fs::path& file, const std::string& object_path, const std::string& name) {
  return Hdf5Reader(file).string_attribute(object_path, name);
}

double read_double_attribute(const fs::path& file, const std::string& object_path, const std::string& name) {
  return Hdf5Reader(file).double_attribute(object_path, name);
}

long read_long_attribute(const fs::path& file, const std::string& object_path, const std::string& name) {
  return Hdf5Reader(file).long_attribute(object_path, name);
}

std::vector<double> read_double_array_attribute(const fs::path& file, const std::string& object_path,
                                                const std::string& name) {
  return Hdf5Reader(file).double_array_attribute(object_path, name);
}

}  // namespace quadsim

namespace quadsim::hdf5 {

hid_t open_swmr_read(const std::filesystem::path& file) {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl < 0) return fapl;
  H5Pset_metadata_read_attempts(fapl, kSwmrMetadataReadAttempts);
  const hid_t id = H5Fopen(file.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl);
  H5Pclose(fapl);
  return id;
}

std::string error_detail() {
  ErrorStackText text;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect_error, &text);
  H5Eclear2(H5E_DEFAULT);
  std::string detail = !text.os_error.empty() ? text.os_error : text.innermost;
  std::replace(detail.begin(), detail.end(), '\n', ' ');
  return detail.empty() ? std::string() : ": " + detail;
}

}  // namespace quadsim::hdf5
