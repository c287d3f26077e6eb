#pragma once
// Runs one of the project's binaries (build/bin/NAME) for the tests that check them
// as a user would: exit code and everything printed; and a fresh folder per test for
// what they write.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace quadsim::testing {

struct ProgramOutput {
  int exit_code = -1;
  std::string text;  // stdout and stderr, interleaved
};

// A shell command line (sh -c), stdout and stderr together; exit_code -1 when it did
// not exit normally (a signal).
inline ProgramOutput run_shell(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  ProgramOutput out;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return out;
  std::array<char, 4096> buffer{};
  while (fgets(buffer.data(), buffer.size(), pipe)) out.text += buffer.data();
  const int status = pclose(pipe);
  out.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

inline ProgramOutput run_binary(const std::string& name, const std::string& args) {
  return run_shell(std::string(QUADSIM_BIN_DIR) + "/" + name + " " + args);
}

// A test fixture with an empty folder of its own (dir_), removed afterwards.
class TempFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("quadsim_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->test_suite_name() + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

}  // namespace quadsim::testing
