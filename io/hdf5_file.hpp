#pragma once
// HDF5 files, thinly wrapped (docs/results_format.md §1). io/ is the only code of the
// engine and its programs that includes hdf5.h (the benchmark's reference writer,
// bench/bare_hdf5/, aside), and only in its .cpp files: this header exposes no HDF5 types.
// Objects are named by absolute paths ("/runs/nominal/state"; "/" is the file).
//
// 2-D datasets are row-major double, chunked; compressed (shuffle + deflate) on request:
// compression quadruples the cost of writing a run while saving a third of its size
// (docs/results_format.md §1).
// Strings are scalar variable-length UTF-8 attributes: h5py 3 decodes those to str
// (fixed-length ones come back as bytes), h5dump and MATLAB's h5readatt read them.
//
// The HDF5 library used here is the serial, non-thread-safe build: use these
// functions from one thread at a time.

#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "quadsim/io/output_lock.hpp"

namespace quadsim {

using AttributeValue = std::variant<double, long, std::string, std::vector<double>>;
using Attributes = std::vector<std::pair<std::string, AttributeValue>>;

// A 1-D dataset: doubles, 64-bit integers or UTF-8 strings.
using Column = std::variant<std::vector<double>, std::vector<long>, std::vector<std::string>>;
using Columns = std::vector<std::pair<std::string, Column>>;

// Any failure to check, create, write, commit or read a file. The message names the
// HDF5 call (or file system operation) and the file / object path. Thrown as such for
// an output path that may not be written (the binaries: bad input, exit code 2).
class ResultsFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A failing HDF5 call or file system operation on a path that passed the checks: a
// full disk, a file size limit, an I/O error, a file that is not HDF5. The message is
// one line with the operating system's reason when there is one (the binaries: exit
// code 1).
class ResultsIoError : public ResultsFileError {
 public:
  using ResultsFileError::ResultsFileError;
};

// A results file being written. Data go to a hidden temporary file in the final
// file's folder (".NAME.tmp.<pid>.<n>"); commit() closes it and renames it onto the
// final path (atomic on POSIX). Destroying an uncommitted ResultsFile removes the
// temporary, so a failed or interrupted run never leaves a file that looks complete.
class ResultsFile {
 public:
  // Throws ResultsFileError unless final_path may be written: nothing or a regular
  // file is there (a regular file only with overwrite: "... exists; pass --overwrite to
  // replace it"; a symbolic link, directory, FIFO or device never), and its folder
  // exists and is writable (checked by creating and removing a probe file). Call it
  // before simulating, so that a long run is not lost to a bad output path
  // (io/output_path.hpp has the variant that accepts a folder still to be created).
  static void check_writable(const std::filesystem::path& final_path, bool overwrite);

  // check_writable, takes final_path's output lock (io/output_lock.hpp: refused while
  // another writer holds it) unless `lock` is a share of it already, removes stale
  // temporaries of final_path left by dead processes, then creates the temporary file
  // (registered for removal by a signal handler, io/output_path.hpp). The lock is held
  // until commit() or destruction.
  static ResultsFile create(const std::filesystem::path& final_path, bool overwrite, OutputLock lock = {});

  ResultsFile(ResultsFile&& other) noexcept;
  ResultsFile& operator=(ResultsFile&& other) noexcept;
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;
  ~ResultsFile();

  // Shuffle + deflate at this level (1-9) for the numeric datasets written from now on;
  // 0 (the default): none. Throws ResultsFileError outside 0-9.
  void set_compression(int level);

  // Attributes of the root group; an attribute of the same name is replaced.
  void set_file_attributes(const Attributes& attributes);
  // Attributes of any existing group or dataset.
  void set_attributes(const std::string& object_path, const Attributes& attributes);

  bool exists(const std::string& object_path) const;
  // Creates the group (and missing parents). Throws if it exists.
  void create_group(const std::string& group_path);
  // A double dataset in an existing group with dimensions dims ({N} or {N, cols};
  // row-major values, as many as the dimensions hold). Chunked, and compressed at the
  // set_compression level, unless empty.
  void write_doubles(const std::string& dataset_path, std::span<const double> values,
                     const std::vector<std::size_t>& dims, const Attributes& attributes = {});
  // A 1-D dataset of any Column type in an existing group.
  void write_column(const std::string& dataset_path, const Column& column, const Attributes& attributes = {});

  // Extendible datasets, grown row by row as results arrive (streamed trajectories,
  // summary tables): rank 1 when cols == 0, else N x cols; chunked by chunk_rows rows,
  // numbers shuffled and deflated. Created empty, in an existing group.
  enum class ElementType { kDouble, kInteger, kString };
  void create_appendable(const std::string& dataset_path, ElementType type, std::size_t cols,
                         const Attributes& attributes = {}, std::size_t chunk_rows = 1024);
  // Appends whole rows (values.size() a multiple of the dataset's columns).
  void append(const std::string& dataset_path, std::span<const double> values);
  void append(const std::string& dataset_path, std::span<const long> values);
  void append(const std::string& dataset_path, const std::vector<std::string>& values);
  // Writes what the library buffers to the file (H5Fflush).
  void flush();

  // Dimension scales (HDF5's H5DS, the convention of netCDF-4 that xarray's h5netcdf
  // engine reads; docs/results_format.md §8). make_dimension_scale: an existing 1-D
  // dataset becomes the scale of the dimension named after it (its last path component).
  // attach_dimension_scales: scale_paths[i] (a scale) labels axis i of the dataset, one
  // per axis, once per dataset. The attributes recording the attachments are written
  // together at the next flush() or the commit(), each once.
  void make_dimension_scale(const std::string& dataset_path);
  void attach_dimension_scales(const std::string& dataset_path, const std::vector<std::string>& scale_paths);
  // The datasets under group_path are written (a run's, when its writer finished): the
  // attributes of the attachments so far are written, as at a flush(), and the handles
  // kept open for appending to the group's datasets are closed, so that a file of many
  // runs does not hold every run's open until the commit. Appending to one of them
  // afterwards opens it again.
  void finish_group(const std::string& group_path);

  // For tools whose results are tables (ivp_testset): the group at group_path (e.g.
  // "/problems/hires/cvode_bdf"; parents are created, the group itself must be new)
  // with one 1-D dataset per column and the given group attributes.
  void write_columns(const std::string& group_path, const Columns& columns, const Attributes& group_attributes);

  // Closes the file and renames it onto the final path. Throws if the final path
  // appeared meanwhile and !overwrite, or is no longer a regular file. No other member
  // may be called afterwards.
  void commit();

  const std::filesystem::path& final_path() const;
  const std::filesystem::path& temporary_path() const;

 private:
  struct Impl;
  explicit ResultsFile(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// A file opened for reading.
class Hdf5Reader {
 public:
  explicit Hdf5Reader(const std::filesystem::path& file);
  Hdf5Reader(Hdf5Reader&& other) noexcept;
  Hdf5Reader& operator=(Hdf5Reader&& other) noexcept;
  ~Hdf5Reader();

  const std::filesystem::path& path() const;
  bool exists(const std::string& object_path) const;
  bool has_attribute(const std::string& object_path, const std::string& name) const;
  // Names of the links in a group, sorted.
  std::vector<std::string> members(const std::string& group_path) const;
  // The dimensions of a dataset ({N} or {N, cols}).
  std::vector<std::size_t> shape(const std::string& dataset_path) const;
  // A numeric dataset as doubles (row-major), checked to have the given rank.
  std::vector<double> doubles(const std::string& dataset_path, std::size_t rank) const;
  // A 1-D dataset of integers or strings.
  std::vector<long> longs(const std::string& dataset_path) const;
  std::vector<std::string> strings(const std::string& dataset_path) const;

  // The string reader requires a scalar string, the long reader a scalar integer; the
  // double reader accepts any numeric attribute holding one value.
  std::string string_attribute(const std::string& object_path, const std::string& name) const;
  double double_attribute(const std::string& object_path, const std::string& name) const;
  long long_attribute(const std::string& object_path, const std::string& name) const;
  // A 1-D numeric attribute (empty for a null dataspace).
  std::vector<double> double_array_attribute(const std::string& object_path, const std::string& name) const;
  // Any attribute as the writer's value types: a string, an integer (scalar), a number
  // (scalar), or an array of numbers (1-D or a null dataspace); nullopt when absent.
  std::optional<AttributeValue> attribute(const std::string& object_path, const std::string& name) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---- one-call readers (tests and tools) -----------------------------------------

std::vector<std::string> read_group_members(const std::filesystem::path& file, const std::string& group_path);
// A 1-D numeric dataset (e.g. "/problems/hires/cvode_bdf/scd") as doubles.
std::vector<double> read_column(const std::filesystem::path& file, const std::string& dataset_path);
std::vector<std::size_t> read_dataset_shape(const std::filesystem::path& file, const std::string& dataset_path);
std::string read_string_attribute(const std::filesystem::path& file, const std::string& object_path,
                                  const std::string& name);
double read_double_attribute(const std::filesystem::path& file, const std::string& object_path,
                             const std::string& name);
long read_long_attribute(const std::filesystem::path& file, const std::string& object_path, const std::string& name);
std::vector<double> read_double_array_attribute(const std::filesystem::path& file, const std::string& object_path,
                                                const std::string& name);

// "a,b,c" <-> {"a", "b", "c"}: the `columns` and `units` attributes. join throws
// ResultsFileError naming `where` if a name contains a comma.
std::string join_names(const std::vector<std::string>& names, const std::string& where);
std::vector<std::string> split_names(const std::string& joined);

}  // namespace quadsim
