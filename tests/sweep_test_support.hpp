#pragma once
// Shared by the sweep tests: specifications, starting and killing the binary, and
// comparing summary tables.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "quadsim/io/summary_table.hpp"

namespace quadsim::testing {

// Three controllers x three disturbance amplitudes x `samples` draws of mass and one
// gain, with an envelope that the largest disturbance leaves.
inline std::string sweep_spec(int samples, double t_final, const std::string& extra = "") {
  return "[scenario]\nt_final = " + std::to_string(t_final) +
         "\n[integrator]\nname = \"rk45\"\n[envelope]\nposition_error_max = 2.5\n\n"
         "[sweep]\nseed = 11\nsamples = " +
         std::to_string(samples) + "\n" + extra +
         "\n[sweep.variants]\n"
         "nominal = { \"controller.reaching_law\" = \"nominal\" }\n"
         "adaptive_offset = { \"controller.reaching_law\" = \"adaptive_offset\" }\n"
         "sign_event = { \"controller.switching\" = \"sign\", \"controller.switching_mode\" = \"event\" }\n"
         "[sweep.grid]\n\"scenario.disturbance_amplitude\" = [0.0, 3.0, 6.0]\n"
         "[sweep.random]\n"
         "\"uncertainty.mass_scale\" = { distribution = \"uniform\", low = 0.8, high = 1.2 }\n"
         "\"controller.c[3]\" = { distribution = \"relative\", spread = 0.1 }\n";
}

inline void write_text(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

// Starts build/bin/NAME with args (stdout and stderr to log); returns its pid.
inline pid_t spawn_binary(const std::string& name, const std::vector<std::string>& args,
                          const std::filesystem::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string bin = std::string(QUADSIM_BIN_DIR) + "/" + name;
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(bin.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    FILE* out = std::fopen(log.c_str(), "w");
    if (out) {
      ::dup2(fileno(out), STDOUT_FILENO);
      ::dup2(fileno(out), STDERR_FILENO);
    }
    ::execv(bin.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

inline pid_t spawn_sweep(const std::vector<std::string>& args, const std::filesystem::path& log) {
  return spawn_binary("sweep", args, log);
}

// The exit code, or 128 + the signal that ended the process.
inline int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

// Complete rows of a sweep file, 0 while it does not exist or cannot be read yet.
inline std::size_t rows_in(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) return 0;
  try {
    return SummaryTableReader(file).rows();
  } catch (const std::exception&) {
    return 0;
  }
}

// Waits until the file holds at least `rows` rows (or the process has ended, or 60 s).
inline void wait_for_rows(const std::filesystem::path& file, std::size_t rows, pid_t pid) {
  const auto start = std::chrono::steady_clock::now();
  while (rows_in(file) < rows && std::chrono::steady_clock::now() - start < std::chrono::seconds(60)) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      ADD_FAILURE() << "the sweep ended before " << rows << " rows";
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

inline bool same_number(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

inline bool is_wall_time(const std::string& column) {
  return column == "wall_time_s" || column == "integration_wall_time_s";
}

// Every column but the wall times, value for value, in file order.
inline void expect_same_table(const std::filesystem::path& a, const std::filesystem::path& b) {
  const SummaryTableReader ta(a), tb(b);
  ASSERT_EQ(ta.rows(), tb.rows());
  ASSERT_EQ(ta.column_names(), tb.column_names());
  for (const std::string& c : ta.column_names()) {
    if (is_wall_time(c)) continue;
    if (ta.is_string_column(c)) {
      EXPECT_EQ(ta.strings(c), tb.strings(c)) << c;
      continue;
    }
    const auto va = ta.numbers(c), vb = tb.numbers(c);
    std::size_t differ = 0;
    for (std::size_t r = 0; r < va.size(); ++r) differ += same_number(va[r], vb[r]) ? 0 : 1;
    EXPECT_EQ(differ, 0u) << "column " << c << ": " << differ << " of " << va.size() << " rows differ";
  }
}

}  // namespace quadsim::testing
