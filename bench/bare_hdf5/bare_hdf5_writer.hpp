#pragma once
// The floor of writing a run in the layout of docs/results_format.md: the file `simulate
// --out` writes, made with bare HDF5 calls in the fewest the layout allows (one type and
// one scalar dataspace for all attributes, the datasets' handles kept, no look-ups, no
// messages beyond the failing call's name). What ResultsFile adds to it (the output
// path's checks, the probe, stale temporaries, messages naming the object) is left out:
// the benchmark BM_PaperScenarioOutput/bare_hdf5 against .../hdf5 is its cost, and
// BM_PaperScenarioOutput/bare_hdf5 against .../discarded the cost of the layout itself
// (docs/performance.md §11).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "quadsim/engine/simulation.hpp"
#include "quadsim/io/hdf5_file.hpp"

namespace quadsim::bench {

// A RunSink: begin creates the file under a hidden temporary name next to `final_path`,
// with `file_attributes` on its root, the group /runs/<run_name> and the seven grid
// datasets (extendible, chunks of 1024 rows, no fill value, no chunk cache) with their
// coordinates and dimension scales (docs/results_format.md §8); append
// extends them by each chunk; finish writes the run group's attributes, closes
// everything and renames the file onto final_path. Grid rows only (no events dataset,
// no steps group): `simulate`'s smooth-mode file. Throws std::runtime_error naming the
// HDF5 call that failed.
class BareHdf5Writer final : public RunSink {
 public:
  BareHdf5Writer(std::filesystem::path final_path, std::string run_name, Attributes file_attributes);
  ~BareHdf5Writer() override;
  BareHdf5Writer(const BareHdf5Writer&) = delete;
  BareHdf5Writer& operator=(const BareHdf5Writer&) = delete;

  void begin(const RunResult& layout) override;
  void append(const RunResult& chunk) override;
  void finish(const Attributes& run_group_attributes);

 private:
  void close_all() noexcept;

  std::filesystem::path final_path_, temporary_path_;
  std::string run_name_;
  Attributes file_attributes_;
  std::int64_t file_ = -1, runs_ = -1, run_ = -1, string_type_ = -1, scalar_ = -1;
  std::vector<std::int64_t> datasets_;  // t, state, aux_state, control, surface, gain, reference
  std::vector<std::size_t> cols_;       // 0 for t (rank 1)
  std::size_t rows_ = 0;
};

}  // namespace quadsim::bench
