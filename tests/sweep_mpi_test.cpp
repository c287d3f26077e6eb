// The sweep across MPI ranks (docs/sweeps.md §5): `mpirun -np 2 sweep` writes the same
// summary table, row for row, as one thread. Built and registered when CMake finds MPI.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>

#include "quadsim/io/run_schema.hpp"
#include "run_binary.hpp"
#include "sweep_test_support.hpp"

namespace quadsim::testing {
namespace {

namespace fs = std::filesystem;

class SweepMpiTest : public TempFolderTest {};

std::string output_of(const std::string& cmd) {
  std::string text;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return text;
  char buffer[4096];
  while (fgets(buffer, sizeof buffer, pipe)) text += buffer;
  pclose(pipe);
  return text;
}

std::string mpirun(int ranks) {
  std::string cmd = std::string(QUADSIM_MPIEXEC) + " " + QUADSIM_MPIEXEC_NUMPROC_FLAG + " " + std::to_string(ranks);
  const std::string version = output_of(std::string(QUADSIM_MPIEXEC) + " --version 2>&1");
  if (version.find("Open MPI") != std::string::npos || version.find("OpenRTE") != std::string::npos) {
    // More ranks than cores, CI containers that run as root, and containers that forbid
    // the shared-memory transport's cross-process copies (ptrace restrictions).
    cmd += " --oversubscribe --mca btl_vader_single_copy_mechanism none";
    if (::geteuid() == 0) cmd += " --allow-run-as-root";
  }
  return cmd + " " + QUADSIM_BIN_DIR + "/sweep ";
}

TEST_F(SweepMpiTest, TwoRanksGiveTheSameTableAsOneThread) {
  const fs::path spec = dir_ / "spec.toml";
  write_text(spec, sweep_spec(6, 2.0, "save_trajectories = [1, 40]"));
  const fs::path one = dir_ / "one.h5", two = dir_ / "two.h5";
  const ProgramOutput a = run_binary("sweep", spec.string() + " --out " + one.string() + " --threads 1 -q");
  ASSERT_EQ(a.exit_code, 0) << a.text;
  const std::string cmd = mpirun(2) + spec.string() + " --out " + two.string() + " --threads 1 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string text;
  char buffer[4096];
  while (fgets(buffer, sizeof buffer, pipe)) text += buffer;
  const int status = pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd << "\n" << text;
  EXPECT_NE(text.find("+ 1 on other ranks"), std::string::npos) << text;
  expect_same_table(one, two);
  EXPECT_EQ(read_group_members(two, "/runs"), (std::vector<std::string>{"run_01", "run_40"}));
}

// A study specification (the paper reproduction, experiments/configs/paper_study.toml)
// on two ranks: the same table and kept runs as on one thread; the kept runs were
// written by the ranks that made them.
TEST_F(SweepMpiTest, TheStudySpecificationOnTwoRanks) {
  const fs::path study = fs::path(QUADSIM_SOURCE_DIR) / "experiments/configs/paper_study.toml";
  const fs::path one = dir_ / "one.h5", two = dir_ / "two.h5";
  const ProgramOutput a =
      run_binary("sweep", study.string() + " --set scenario.t_final=3 --out " + one.string() + " --threads 1 -q");
  ASSERT_EQ(a.exit_code, 0) << a.text;
  const std::string cmd =
      mpirun(2) + study.string() + " --set scenario.t_final=3 --out " + two.string() + " --threads 1 2>&1";
  const std::string text = output_of(cmd);
  EXPECT_NE(text.find("+ 1 on other ranks"), std::string::npos) << text;
  expect_same_table(one, two);
  EXPECT_EQ(read_group_members(two, "/runs").size(), 5u);
  EXPECT_EQ(read_run(one, "run_4").state.data, read_run(two, "run_4").state.data);
  EXPECT_FALSE(fs::exists(dir_ / ".two.h5.kept"));
}

// A sweep that ends before it hands out a run (complete already; a damaged file; a path
// another writer holds) releases the other ranks: mpirun ends within seconds, with rank
// 0's exit code, instead of the ranks waiting for batches for ever.
TEST_F(SweepMpiTest, ASweepThatEndsBeforeItsRunsReleasesTheRanks) {
  const fs::path spec = dir_ / "spec.toml";
  write_text(spec, sweep_spec(2, 1.0));
  const fs::path out = dir_ / "out.h5", damaged = dir_ / "damaged.h5";
  const ProgramOutput a = run_binary("sweep", spec.string() + " --out " + out.string() + " --threads 1 -q");
  ASSERT_EQ(a.exit_code, 0) << a.text;
  fs::copy_file(out, damaged);
  fs::resize_file(damaged, 300);
  struct Case {
    std::string args;
    int code;
    std::string message;
  };
  for (const Case& c : {Case{"--out " + out.string() + " --resume", 0, "nothing to do"},
                        Case{"--out " + damaged.string() + " --resume", 2, "is damaged"}}) {
    SCOPED_TRACE(c.args);
    const auto start = std::chrono::steady_clock::now();
    const ProgramOutput o = run_shell("timeout -s KILL 60 " + mpirun(2) + spec.string() + " " + c.args + " --threads 1");
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 30.0);
    EXPECT_EQ(o.exit_code, c.code) << o.text;
    EXPECT_NE(o.text.find(c.message), std::string::npos) << o.text;
  }
}

TEST_F(SweepMpiTest, BadSpecificationEndsEveryRankWithExitTwo) {
  const fs::path spec = dir_ / "bad.toml";
  write_text(spec, "[sweep]\nsamples = 0\n");
  const std::string cmd = mpirun(2) + spec.string() + " --out " + (dir_ / "x.h5").string() + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string text;
  char buffer[4096];
  while (fgets(buffer, sizeof buffer, pipe)) text += buffer;
  const int status = pclose(pipe);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << text;
  EXPECT_NE(text.find("sweep.samples = 0"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(dir_ / "x.h5"));
}

// As root, Open MPI's mpirun refuses to start any rank without --allow-run-as-root: sweep
// never runs to say so, and its --help names the option (docs/sweeps.md §1, §5).
TEST_F(SweepMpiTest, HelpNamesWhatMpirunWantsAsRoot) {
  const ProgramOutput help = run_binary("sweep", "--help");
  EXPECT_EQ(help.exit_code, 0) << help.text;
  EXPECT_NE(help.text.find("mpirun -np N sweep SWEEP.toml --out FILE.h5"), std::string::npos) << help.text;
  EXPECT_NE(help.text.find("As root, Open MPI's mpirun also wants --allow-run-as-root"), std::string::npos)
      << help.text;
  const std::string version = output_of(std::string(QUADSIM_MPIEXEC) + " --version 2>&1");
  if (::geteuid() != 0 || version.find("Open MPI") == std::string::npos || std::getenv("OMPI_ALLOW_RUN_AS_ROOT"))
    return;  // the rule the help names is Open MPI's, for root
  const ProgramOutput refused = run_shell(std::string(QUADSIM_MPIEXEC) + " " + QUADSIM_MPIEXEC_NUMPROC_FLAG + " 1 " +
                                          QUADSIM_BIN_DIR + "/sweep --help");
  EXPECT_NE(refused.exit_code, 0) << refused.text;
  EXPECT_NE(refused.text.find("--allow-run-as-root"), std::string::npos) << refused.text;
  EXPECT_EQ(refused.text.find("quadsim sweep"), std::string::npos) << "a rank ran: " << refused.text;
}

}  // namespace
}  // namespace quadsim::testing
