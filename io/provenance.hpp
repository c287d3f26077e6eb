#pragma once
// Where a results file came from (docs/results_format.md §5).

#include <string>

#include "quadsim/io/hdf5_file.hpp"

namespace quadsim {

// engine_version, git_commit (recorded at every build, "-dirty" for uncommitted
// changes), created_utc (ISO 8601, e.g. "2024-05-01T12:00:00Z") and configuration
// (the full effective configuration text).
Attributes standard_file_attributes(const std::string& config_text);

// The current UTC time as ISO 8601 with seconds.
std::string iso8601_utc_now();

}  // namespace quadsim
