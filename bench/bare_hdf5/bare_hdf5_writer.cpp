#include "quadsim/bench/bare_hdf5/bare_hdf5_writer.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <variant>

#include "quadsim/io/run_schema.hpp"

namespace quadsim::bench {
namespace {

constexpr hsize_t kChunkRows = 1024;  // the run datasets' chunk (docs/results_format.md §1)

hid_t checked(hid_t id, const char* call) {
  if (id < 0) throw std::runtime_error(std::string("HDF5 ") + call + " failed");
  return id;
}

void write_attributes(hid_t object, const Attributes& attributes, hid_t string_type, hid_t scalar) {
  for (const auto& [name, value] : attributes) {
    const std::vector<double>* array = std::get_if<std::vector<double>>(&value);
    const hsize_t n = array != nullptr ? array->size() : 1;
    hid_t space = scalar;
    if (array != nullptr) space = checked(n > 0 ? H5Screate_simple(1, &n, nullptr) : H5Screate(H5S_NULL), "H5Screate");
    const hid_t file_type = std::holds_alternative<std::string>(value) ? string_type
                            : std::holds_alternative<long>(value)      ? H5T_STD_I64LE
                                                                       : H5T_IEEE_F64LE;
    const hid_t attribute = H5Acreate2(object, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (space != scalar) H5Sclose(space);
    checked(attribute, "H5Acreate2");
    herr_t status = 0;
    if (const auto* s = std::get_if<std::string>(&value)) {
      const char* text = s->c_str();
      status = H5Awrite(attribute, string_type, &text);
    } else if (const auto* l = std::get_if<long>(&value)) {
      const long long v = *l;
      status = H5Awrite(attribute, H5T_NATIVE_LLONG, &v);
    } else if (const auto* d = std::get_if<double>(&value)) {
      status = H5Awrite(attribute, H5T_NATIVE_DOUBLE, d);
    } else if (n > 0) {
      status = H5Awrite(attribute, H5T_NATIVE_DOUBLE, array->data());
    }
    H5Aclose(attribute);
    checked(status, "H5Awrite");
  }
}

// The dimension scales' attributes (docs/results_format.md §8) written as ResultsFile
// writes them, each once, laid out as HDF5's H5DSset_scale and H5DSattach_scale do
// (docs/performance.md §11). CLASS and NAME: null-terminated fixed-length ASCII strings.
void write_fixed_string(hid_t object, const char* name, const char* text, hid_t scalar) {
  const hid_t type = checked(H5Tcopy(H5T_C_S1), "H5Tcopy");
  H5Tset_size(type, std::strlen(text) + 1);
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  const hid_t attribute = H5Acreate2(object, name, type, scalar, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t status = attribute >= 0 ? H5Awrite(attribute, type, text) : -1;
  if (attribute >= 0) H5Aclose(attribute);
  H5Tclose(type);
  checked(status, "H5Awrite");
}

void set_scale(hid_t dataset, const char* name, hid_t scalar) {
  write_fixed_string(dataset, "CLASS", "DIMENSION_SCALE", scalar);
  write_fixed_string(dataset, "NAME", name, scalar);
}

hobj_ref_t reference(hid_t object) {
  hobj_ref_t ref = 0;
  checked(H5Rcreate(&ref, object, ".", H5R_OBJECT, -1), "H5Rcreate");
  return ref;
}

// DIMENSION_LIST: per axis, the scales attached to it (variable-length, object references).
// A one-dimensional attribute of count elements of type (closed here) on object.
void write_vector_attribute(hid_t object, const char* name, hid_t type, hsize_t count, const void* data) {
  const hid_t space = H5Screate_simple(1, &count, nullptr);
  const hid_t attribute = space >= 0 ? H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT) : -1;
  const herr_t status = attribute >= 0 ? H5Awrite(attribute, type, data) : -1;
  if (attribute >= 0) H5Aclose(attribute);
  if (space >= 0) H5Sclose(space);
  H5Tclose(type);
  checked(space, "H5Screate_simple");
  checked(status, "H5Awrite");
}

void write_dimension_list(hid_t dataset, std::vector<hobj_ref_t> scales) {
  std::vector<hvl_t> axes;
  for (hobj_ref_t& scale : scales) axes.push_back({1, &scale});
  write_vector_attribute(dataset, "DIMENSION_LIST", checked(H5Tvlen_create(H5T_STD_REF_OBJ), "H5Tvlen_create"),
                         axes.size(), axes.data());
}

// REFERENCE_LIST: the datasets attached to the scale and their axes (H5DS's ds_list_t).
struct ReferenceListEntry {
  hobj_ref_t dataset;
  int axis;
};

void write_reference_list(hid_t scale, const std::vector<ReferenceListEntry>& entries) {
  const hid_t type = checked(H5Tcreate(H5T_COMPOUND, sizeof(ReferenceListEntry)), "H5Tcreate");
  H5Tinsert(type, "dataset", HOFFSET(ReferenceListEntry, dataset), H5T_STD_REF_OBJ);
  H5Tinsert(type, "dimension", HOFFSET(ReferenceListEntry, axis), H5T_NATIVE_INT);
  write_vector_attribute(scale, "REFERENCE_LIST", type, entries.size(), entries.data());
}

}  // namespace

BareHdf5Writer::BareHdf5Writer(std::filesystem::path final_path, std::string run_name, Attributes file_attributes)
    : final_path_(std::move(final_path)), run_name_(std::move(run_name)), file_attributes_(std::move(file_attributes)) {
  std::string name = final_path_.filename().string();
  name.insert(0, 1, '.');
  temporary_path_ = final_path_.parent_path() / (name + ".bare.tmp");
}

BareHdf5Writer::~BareHdf5Writer() {
  close_all();
  if (!temporary_path_.empty()) std::remove(temporary_path_.c_str());
}

void BareHdf5Writer::close_all() noexcept {
  for (const std::int64_t d : datasets_) H5Dclose(d);
  datasets_.clear();
  if (run_ >= 0) H5Gclose(run_);
  if (runs_ >= 0) H5Gclose(runs_);
  if (scalar_ >= 0) H5Sclose(scalar_);
  if (string_type_ >= 0) H5Tclose(string_type_);
  if (file_ >= 0) H5Fclose(file_);
  run_ = runs_ = scalar_ = string_type_ = file_ = -1;
}

void BareHdf5Writer::begin(const RunResult& layout) {
  const hid_t fapl = checked(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate");
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18);  // the format of docs/results_format.md §1
  file_ = H5Fcreate(temporary_path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  checked(file_, "H5Fcreate");
  string_type_ = checked(H5Tcopy(H5T_C_S1), "H5Tcopy");
  H5Tset_size(string_type_, H5T_VARIABLE);
  H5Tset_cset(string_type_, H5T_CSET_UTF8);
  scalar_ = checked(H5Screate(H5S_SCALAR), "H5Screate");
  write_attributes(file_, file_attributes_, string_type_, scalar_);
  runs_ = checked(H5Gcreate2(file_, "runs", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Gcreate2");
  run_ = checked(H5Gcreate2(runs_, run_name_.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "H5Gcreate2");

  const hid_t dcpl = checked(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate");
  H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER);
  const hid_t dapl = checked(H5Pcreate(H5P_DATASET_ACCESS), "H5Pcreate");
  H5Pset_chunk_cache(dapl, 0, 0, 1.0);
  const auto create = [&](const char* name, std::size_t cols, const Attributes& attributes) {
    const int rank = cols == 0 ? 1 : 2;
    const hsize_t dims[2] = {0, cols}, max_dims[2] = {H5S_UNLIMITED, cols}, chunk[2] = {kChunkRows, cols};
    H5Pset_chunk(dcpl, rank, chunk);
    const hid_t space = checked(H5Screate_simple(rank, dims, max_dims), "H5Screate_simple");
    const hid_t dataset = H5Dcreate2(run_, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, dapl);
    H5Sclose(space);
    datasets_.push_back(checked(dataset, "H5Dcreate2"));
    cols_.push_back(cols);
    write_attributes(dataset, attributes, string_type_, scalar_);
  };
  // The coordinates of docs/results_format.md §8: a 1-D string dataset (contiguous).
  const auto strings = [&](const std::string& name, const std::vector<std::string>& values) {
    const hsize_t n = values.size();
    const hid_t space = checked(H5Screate_simple(1, &n, nullptr), "H5Screate_simple");
    const hid_t dataset = H5Dcreate2(run_, name.c_str(), string_type_, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Sclose(space);
    checked(dataset, "H5Dcreate2");
    std::vector<const char*> text;
    for (const std::string& v : values) text.push_back(v.c_str());
    // A conversion buffer of the strings' size, not HDF5's default 1 MiB (zeroed at every write).
    const hid_t transfer = checked(H5Pcreate(H5P_DATASET_XFER), "H5Pcreate");
    H5Pset_buffer(transfer, std::max<hsize_t>(n, 1) * 64, nullptr, nullptr);
    if (n > 0) checked(H5Dwrite(dataset, string_type_, H5S_ALL, H5S_ALL, transfer, text.data()), "H5Dwrite");
    H5Pclose(transfer);
    return dataset;
  };
  create("t", 0, table_attributes(time_columns(), "t"));
  set_scale(datasets_[0], "t", scalar_);
  const hobj_ref_t t = reference(datasets_[0]);
  std::vector<ReferenceListEntry> t_references;
  for (const auto& [name, table] : kGridTables) {
    const Table& columns = layout.*table;
    const std::string column_name = column_dimension(name);
    const hid_t column = strings(column_name, columns.columns);
    set_scale(column, column_name.c_str(), scalar_);
    const hobj_ref_t column_reference = reference(column);
    std::vector<ReferenceListEntry> column_references;
    Attributes attributes = table_attributes(columns, name);
    if (!columns.units.empty()) {
      const hid_t units = strings(unit_coordinate(name), columns.units);
      column_references.push_back({reference(units), 0});
      write_dimension_list(units, {column_reference});
      H5Dclose(units);
      attributes.emplace_back("coordinates", unit_coordinate(name));
    }
    create(name, columns.cols(), attributes);
    const hobj_ref_t table_reference = reference(datasets_.back());
    write_dimension_list(datasets_.back(), {t, column_reference});
    t_references.push_back({table_reference, 0});
    column_references.push_back({table_reference, 1});
    write_reference_list(column, column_references);
    H5Dclose(column);
  }
  write_reference_list(datasets_[0], t_references);
  H5Pclose(dapl);
  H5Pclose(dcpl);
}

void BareHdf5Writer::append(const RunResult& chunk) {
  const hsize_t n = chunk.t.size();
  if (n == 0) return;
  const double* values[] = {chunk.t.data(),           chunk.state.data.data(), chunk.aux_state.data.data(),
                            chunk.control.data.data(), chunk.surface.data.data(), chunk.gain.data.data(),
                            chunk.reference.data.data()};
  for (std::size_t k = 0; k < datasets_.size(); ++k) {
    const int rank = cols_[k] == 0 ? 1 : 2;
    const hsize_t extent[2] = {rows_ + n, cols_[k]}, start[2] = {rows_, 0}, count[2] = {n, cols_[k]};
    checked(H5Dset_extent(datasets_[k], extent), "H5Dset_extent");
    const hid_t file_space = checked(H5Dget_space(datasets_[k]), "H5Dget_space");
    H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr);
    const hid_t memory_space = H5Screate_simple(rank, count, nullptr);
    const herr_t status = H5Dwrite(datasets_[k], H5T_NATIVE_DOUBLE, memory_space, file_space, H5P_DEFAULT, values[k]);
    H5Sclose(memory_space);
    H5Sclose(file_space);
    checked(status, "H5Dwrite");
  }
  rows_ += n;
}

void BareHdf5Writer::finish(const Attributes& run_group_attributes) {
  write_attributes(run_, run_group_attributes, string_type_, scalar_);
  for (const std::int64_t d : datasets_) H5Dclose(d);
  datasets_.clear();
  H5Gclose(run_);
  H5Gclose(runs_);
  H5Sclose(scalar_);
  H5Tclose(string_type_);
  run_ = runs_ = scalar_ = string_type_ = -1;
  const herr_t closed = H5Fclose(file_);
  file_ = -1;
  checked(closed, "H5Fclose");
  if (std::rename(temporary_path_.c_str(), final_path_.c_str()) != 0) throw std::runtime_error("rename failed");
  temporary_path_.clear();
}

}  // namespace quadsim::bench
