#pragma once
// The table components' files (docs/configuration.md §4): reference.table.file and
// disturbance.<channel>.table.file name a CSV file (a header row naming the columns, then
// one row of numbers per sample) or a dataset of an HDF5 file ("FILE.h5:/dataset"), read
// into the component's arrays when a configuration is loaded, so that the scenario holds
// the samples it runs with (and writes them with its configuration).

#include <filesystem>

#include "quadsim/engine/scenario.hpp"

namespace quadsim::config {

// Reads the file of every table component the scenario chose (whose arrays are still
// empty); a relative name is taken relative to `folder` (the configuration file's).
// Throws ConfigError naming the key, the file and what is wrong with it.
void read_table_files(Scenario& scenario, const std::filesystem::path& folder);
// After `file_key` (reference.table.file, disturbance.<channel>.table.file or
// disturbance.all.table.file) was set anew: the samples of its tables emptied and read
// again from the new file (Config.set in Python, where a file replaces the samples of the
// one before it).
void reread_table_files(Scenario& scenario, const std::string& file_key, const std::filesystem::path& folder);

}  // namespace quadsim::config
