#include "quadsim/io/provenance.hpp"

#include "quadsim_git_commit.h"

#include <chrono>
#include <ctime>

namespace quadsim {

std::string iso8601_utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

Attributes standard_file_attributes(const std::string& config_text) {
  return {{"engine_version", std::string(QUADSIM_VERSION)},
          {"git_commit", std::string(QUADSIM_GIT_COMMIT)},
          {"created_utc", iso8601_utc_now()},
          {"configuration", config_text}};
}

}  // namespace quadsim
