#pragma once
// The summary table of a sweep (docs/results_format.md §7): one row per run under
// /sweep, one column dataset per field.
//
// While a sweep runs, its rows go to a *partial* file: HDF5 1.10 format, written in
// single-writer/multiple-reader (SWMR) mode, whose metadata is written in an order that
// keeps the file readable at every instant, so that a writer killed at any moment
// (SIGKILL included) leaves a file that opens. Rows are appended as runs complete; at
// each flush every column is written and flushed before the `index` column, so the
// length of `index` is the number of complete rows. A finished sweep is rewritten once,
// rows sorted by index, into an ordinary results file (write_summary_table).
//
// Like the rest of io/, this uses the serial HDF5 library: one thread at a time.

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "quadsim/io/hdf5_file.hpp"

namespace quadsim {

struct SummaryColumn {
  enum class Type { kFloat, kInteger, kString };
  std::string name;
  Type type = Type::kFloat;
  std::string unit;  // empty: none
  std::string doc;
};

// Column 0 must be the integer column "index": the run index, and the commit marker.
using SummarySchema = std::vector<SummaryColumn>;

// One row: the float and integer columns in schema order (integers as exact doubles),
// and the string columns in schema order.
struct SummaryRow {
  std::vector<double> numbers;
  std::vector<std::string> text;
};

// Where each column of a schema goes in a SummaryRow, so that rows are filled by column
// name in any order (no counting of positions): a column not set is NaN (a number) or
// empty (a string).
class SummaryLayout {
 public:
  SummaryLayout() = default;
  explicit SummaryLayout(const SummarySchema& schema);
  class Row {
   public:
    // Throw std::logic_error for a column the schema does not have, or of the other kind.
    void set(const std::string& column, double value);
    void set(const std::string& column, std::string value);
    SummaryRow take() { return std::move(row_); }

   private:
    friend class SummaryLayout;
    explicit Row(const SummaryLayout& layout);
    const SummaryLayout* layout_;
    SummaryRow row_;
  };
  Row row() const { return Row(*this); }
  // The slot of a numeric column among SummaryRow::numbers; std::logic_error otherwise.
  std::size_t number_slot(const std::string& column) const;
  // A column's place: among the strings (text) or the numbers of a row.
  struct Slot {
    bool text;
    std::size_t index;
  };
  Slot slot_of(const std::string& column) const { return slot(column); }

 private:
  const Slot& slot(const std::string& column) const;
  std::vector<std::pair<std::string, Slot>> slots_;  // sorted by name
  std::size_t numbers_ = 0, texts_ = 0;
};

// Strings of a partial file are fixed-length (SWMR cannot append variable-length
// data); longer ones are cut to this many bytes, ending in "...".
inline constexpr std::size_t kPartialStringBytes = 256;

class SummaryTableReader;

class SummaryTableWriter {
 public:
  // Writes a new partial file under a hidden temporary name in final_path's folder
  // (".NAME.sweep.<pid>.tmp"): the file attributes, group /sweep with one empty column
  // per schema entry (attributes `units`, `doc`; the group's `columns`), switches it to
  // SWMR writing and renames it onto final_path (replacing what was there). With
  // copy_from (a summary table with the same columns: --resume), its complete rows are
  // copied and flushed before the rename, so that the final path never holds fewer
  // rows than before. Throws ResultsFileError.
  static SummaryTableWriter create(const std::filesystem::path& final_path, const SummarySchema& schema,
                                   const Attributes& file_attributes, const SummaryTableReader* copy_from = nullptr);

  SummaryTableWriter(SummaryTableWriter&& other) noexcept;
  SummaryTableWriter& operator=(SummaryTableWriter&& other) noexcept;
  ~SummaryTableWriter();  // closes the file (flushing what is buffered)

  // Buffers a row (checked against the schema).
  void append(const SummaryRow& row);
  // Writes the buffered rows: every column, each flushed, then `index`, flushed.
  void flush();
  // Rows written and flushed.
  std::size_t rows() const;
  std::size_t buffered() const;
  // Flushes and closes; no other member may be called afterwards.
  void close();

 private:
  struct Impl;
  explicit SummaryTableWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// A summary table, partial (also one left by a killed writer) or final.
class SummaryTableReader {
 public:
  explicit SummaryTableReader(const std::filesystem::path& file);
  SummaryTableReader(SummaryTableReader&& other) noexcept;
  SummaryTableReader& operator=(SummaryTableReader&& other) noexcept;
  ~SummaryTableReader();

  // Complete rows: the length of `index`.
  std::size_t rows() const;
  // Column names in order (the /sweep `columns` attribute).
  std::vector<std::string> column_names() const;
  // The first rows() values of a numeric column, of a string column.
  std::vector<double> numbers(const std::string& column) const;
  std::vector<std::string> strings(const std::string& column) const;
  bool is_string_column(const std::string& column) const;
  // The columns as written: name, type (from the dataset's type), units and doc (from its
  // attributes; empty where absent).
  SummarySchema schema() const;

  bool has_file_attribute(const std::string& name) const;
  std::string string_file_attribute(const std::string& name) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Writes the table of `source` into group /sweep of `file`, rows sorted by index (the
// first of repeated indices kept), as extendible chunked columns: integers int64,
// floats float64, strings variable-length UTF-8; `units` and `doc` on every column and
// `table_attributes` on the group. Returns the number of rows written.
std::size_t write_summary_table(ResultsFile& file, const SummarySchema& schema, const SummaryTableReader& source,
                                const Attributes& table_attributes);

}  // namespace quadsim
