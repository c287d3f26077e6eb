// One writer per output path and the output rule (docs/results_format.md §1):
//   - two sweeps onto the same --out, started together and 0.5 s apart (--overwrite or --resume):
//     never does a process exit 0 over a file whose rows are not its sweep.runs, and the
//     second is refused with the first one's process id;
//   - two simulate processes onto the same --out likewise;
//   - the lock is the writer's, not the process's: two writers in one process exclude
//     each other too, and a lock left by a killed process does not block.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/output_lock.hpp"
#include "quadsim/io/summary_table.hpp"
#include "run_binary.hpp"
#include "sweep_test_support.hpp"

namespace quadsim::testing {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A paper-scenario sweep of a few seconds on one thread.
constexpr const char* kSlowSpec = "[integrator]\nname = \"rk45\"\n[sweep]\nsamples = 250\n";

class Writers : public TempFolderTest {};

// The repro of the hardening report: `sweep slow.toml --out two.h5 --overwrite & sleep
// GAP; sweep slow.toml --out two.h5 --overwrite`, and the same with --resume.
TEST_F(Writers, TwoSweepsOntoOneFileNeverBothSucceed) {
  const fs::path spec = dir_ / "slow.toml";
  write_text(spec, kSlowSpec);
  for (const char* mode : {"--overwrite", "--resume"}) {
    for (const double gap : {0.0, 0.5}) {
      SCOPED_TRACE(std::string(mode) + " " + std::to_string(gap) + " s apart");
      const fs::path out = dir_ / "two.h5";
      fs::remove(out);
      const std::vector<std::string> args = {spec.string(), "--out", out.string(), mode, "--threads", "1", "-q"};
      const pid_t first = spawn_binary("sweep", args, dir_ / "first.txt");
      std::this_thread::sleep_for(std::chrono::duration<double>(gap));
      const pid_t second = spawn_binary("sweep", args, dir_ / "second.txt");
      const int code_second = wait_for(second), code_first = wait_for(first);
      const std::string logs[2] = {read_text(dir_ / "first.txt"), read_text(dir_ / "second.txt")};
      const pid_t pids[2] = {first, second};
      const int codes[2] = {code_first, code_second};
      // Each either succeeded or was refused at once, naming the other (which of the two
      // gets the path when they start together is the scheduler's choice; a first one
      // that finished before the second started leaves it a complete file to replace or
      // to find complete).
      int successes = 0;
      for (int k = 0; k < 2; ++k) {
        if (codes[k] == 0) {
          ++successes;
          continue;
        }
        EXPECT_EQ(codes[k], 2) << logs[k];
        EXPECT_NE(logs[k].find("is being written by process " + std::to_string(pids[1 - k])), std::string::npos)
            << logs[k];
      }
      EXPECT_GE(successes, 1);
      // Whoever reported success left every row its sweep.runs says.
      const SummaryTableReader table(out);
      EXPECT_EQ(table.string_file_attribute("sweep.state"), "complete");
      EXPECT_EQ(static_cast<long>(table.rows()), 250);
      EXPECT_FALSE(fs::exists(dir_ / ".two.h5.lock")) << "the lock file goes with the lock";
    }
  }
}

TEST_F(Writers, TwoSimulatesOntoOneFileNeverBothSucceed) {
  const fs::path out = dir_ / "run.h5";
  const std::vector<std::string> args = {"--set", "scenario.t_final=200", "--out", out.string(), "--overwrite", "-q"};
  const pid_t first = spawn_binary("simulate", args, dir_ / "first.txt");
  // The first holds the lock from its output check on, before it simulates.
  for (int i = 0; i < 3000 && !fs::exists(dir_ / ".run.h5.lock"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(fs::exists(dir_ / ".run.h5.lock")) << "the first simulate took no lock within 30 s";
  const ProgramOutput second = run_binary("simulate", "--out " + out.string() + " --overwrite -q");
  EXPECT_EQ(second.exit_code, 2) << second.text;
  EXPECT_NE(second.text.find("is being written by process " + std::to_string(first)), std::string::npos)
      << second.text;
  EXPECT_EQ(wait_for(first), 0) << read_text(dir_ / "first.txt");
  const Hdf5Reader file(out);
  EXPECT_TRUE(file.exists("/runs/run"));
}

// Within one process: two ResultsFile writers of one path (Python's save from two
// threads) exclude each other; a share of a held lock (the sweep's final file) does not.
TEST_F(Writers, TheLockIsTheWritersNotTheProcesss) {
  const fs::path out = dir_ / "a.h5";
  ResultsFile first = ResultsFile::create(out, false);
  try {
    ResultsFile second = ResultsFile::create(out, true);
    FAIL() << "a second writer of the same path in the same process was let in";
  } catch (const ResultsFileError& e) {
    EXPECT_NE(std::string(e.what()).find("is being written by this process"), std::string::npos) << e.what();
  }
  first.commit();
  ResultsFile again = ResultsFile::create(out, true);  // committed: free again
  again.commit();

  const OutputLock held = OutputLock::acquire(dir_ / "b.h5");
  ResultsFile shared = ResultsFile::create(dir_ / "b.h5", false, held);
  shared.commit();
  EXPECT_THROW(ResultsFile::create(dir_ / "b.h5", true), ResultsFileError) << "the holder's share is still held";
}

// SIGKILL leaves the lock file behind, with a dead process's id; the kernel has dropped
// the lock, and the next writer takes it.
TEST_F(Writers, ALockLeftByAKilledProcessDoesNotBlock) {
  const fs::path spec = dir_ / "slow.toml";
  write_text(spec, kSlowSpec);
  const fs::path out = dir_ / "k.h5";
  const pid_t pid = spawn_binary("sweep", {spec.string(), "--out", out.string(), "--threads", "1", "-q"}, dir_ / "log.txt");
  for (int i = 0; i < 3000 && !fs::exists(dir_ / ".k.h5.lock"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(fs::exists(dir_ / ".k.h5.lock"));
  ::kill(pid, SIGKILL);
  EXPECT_EQ(wait_for(pid), 128 + SIGKILL);
  EXPECT_TRUE(fs::exists(dir_ / ".k.h5.lock"));
  const ProgramOutput resumed = run_binary("sweep", spec.string() + " --out " + out.string() + " --resume -q");
  EXPECT_EQ(resumed.exit_code, 0) << resumed.text;
  EXPECT_EQ(SummaryTableReader(out).rows(), 250u);
  EXPECT_FALSE(fs::exists(dir_ / ".k.h5.lock"));
}

// The output rule for every file a command writes: only a regular file is replaced, only
// with --overwrite, and never an input of the same command nor its other output,
// compared as files (a hard link or another spelling of the path is the same file).
TEST_F(Writers, NoOutputReplacesAFileWithoutOverwriteOrAnInput) {
  const fs::path spec = dir_ / "s.toml";
  write_text(spec, "[integrator]\nname = \"rk45\"\n[scenario]\nt_final = 1.0\n[sweep]\nsamples = 2\n");
  const std::string s = spec.string(), d = dir_.string();
  const ProgramOutput first = run_binary("sweep", s + " --out " + d + "/o.h5 --csv " + d + "/o.csv -q");
  ASSERT_EQ(first.exit_code, 0) << first.text;
  const std::string csv_before = read_text(dir_ / "o.csv");
  struct Case {
    const char* program;
    std::string args, message;
  };
  const fs::path config = dir_ / "cfg.toml", hard = dir_ / "hard.toml";
  write_text(config, "[scenario]\nt_final = 1.0\n");
  fs::create_hard_link(config, hard);
  const std::string cfg = config.string();
  const std::vector<Case> cases = {
      {"sweep", s + " --out " + d + "/o2.h5 --csv " + d + "/o.csv -q", "exists; pass --overwrite"},
      {"sweep", s + " --out " + d + "/o.h5 --resume --csv " + d + "/o.csv -q", "--resume replaces no file"},
      {"sweep", s + " --out " + d + "/o3.h5 --csv " + d + "/o3.h5 -q", "is also the results file of this command"},
      {"sweep", s + " --out " + d + "/o4.h5 --csv " + s + " --overwrite -q", "is also the specification of this command"},
      {"sweep", s + " --out " + d + "/./s.toml --overwrite -q", "is also the specification of this command"},
      {"simulate", hard.string() + " --out " + cfg + " --overwrite -q", "is also the configuration of this command"},
      {"paper_reproduction", cfg + " --out " + d + "/../" + dir_.filename().string() + "/cfg.toml --overwrite --no-plots",
       "is also the configuration of this command"},
      {"integrator_study", cfg + " --out " + cfg + " --overwrite --no-plots", "is also the configuration of this command"},
      {"chattering_study", cfg + " --out " + cfg + " --overwrite --no-plots --quick",
       "is also the configuration of this command"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.program) + " " + c.args);
    const ProgramOutput o = run_binary(c.program, c.args);
    EXPECT_EQ(o.exit_code, 2) << o.text;
    EXPECT_NE(o.text.find(c.message), std::string::npos) << o.text;
  }
  EXPECT_EQ(read_text(dir_ / "o.csv"), csv_before);
  EXPECT_NE(read_text(spec).find("[sweep]"), std::string::npos) << "the specification is intact";
  EXPECT_EQ(read_text(config), "[scenario]\nt_final = 1.0\n") << "the configuration is intact";
  EXPECT_FALSE(fs::exists(dir_ / "o3.h5"));
  const ProgramOutput replaced = run_binary("sweep", s + " --out " + d + "/o.h5 --csv " + d + "/o.csv --overwrite -q");
  EXPECT_EQ(replaced.exit_code, 0) << replaced.text;
}

// --resume of a killed partial that was damaged afterwards (truncated, or 64 bytes
// overwritten in its metadata or in its rows): exit 2 within seconds (HDF5's metadata
// retries would sleep for minutes), one line that says the file is damaged and what to
// do, no C++ call text.
TEST_F(Writers, ResumeOfADamagedPartialEndsAtOnceWithOneLine) {
  const fs::path spec = dir_ / "k.toml";
  write_text(spec, "[integrator]\nname = \"rk45\"\n[scenario]\nt_final = 40\n[sweep]\nsamples = 400\n");
  const fs::path partial = dir_ / "p.h5";
  const pid_t pid = spawn_binary("sweep", {spec.string(), "--out", partial.string(), "--threads", "1", "-q"}, dir_ / "log.txt");
  wait_for_rows(partial, 40, pid);
  ::kill(pid, SIGKILL);
  ASSERT_EQ(wait_for(pid), 128 + SIGKILL);
  const auto size = static_cast<std::uintmax_t>(fs::file_size(partial));
  ASSERT_GT(size, 20000u);
  struct Damage {
    std::string name;
    std::function<void(const fs::path&)> apply;
  };
  const auto poke = [](std::uintmax_t offset) {
    return [offset](const fs::path& f) {
      std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
      io.seekp(static_cast<std::streamoff>(offset));
      for (int i = 0; i < 64; ++i) io.put(static_cast<char>(0xA5 ^ (i * 37)));
    };
  };
  const std::vector<Damage> damages = {
      {"truncated to 100 B", [](const fs::path& f) { fs::resize_file(f, 100); }},
      {"truncated to 5000 B", [](const fs::path& f) { fs::resize_file(f, 5000); }},
      {"truncated near its end", [size](const fs::path& f) { fs::resize_file(f, size - 1000); }},
      {"64 bytes overwritten at 1000", poke(1000)},
      {"64 bytes overwritten at a third", poke(size / 3)},
      {"64 bytes overwritten in the middle", poke(size / 2)},
      {"64 bytes overwritten near the end", poke(size - 3000)},
  };
  for (const Damage& d : damages) {
    SCOPED_TRACE(d.name);
    const fs::path f = dir_ / "d.h5";
    fs::copy_file(partial, f, fs::copy_options::overwrite_existing);
    d.apply(f);
    const auto start = std::chrono::steady_clock::now();
    // Bounded from outside: a hang is a failure in a minute, not the suite's timeout.
    // detect_leaks=0 under AddressSanitizer (scripts/sanitize.sh): HDF5 keeps the memory
    // of a file it failed to open (its free lists), which the sweep cannot free; memory
    // errors are still reported.
    const ProgramOutput o = run_shell(
        "ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0\" timeout -s KILL 60 " +
        std::string(QUADSIM_BIN_DIR) + "/sweep " + spec.string() + " --out " + f.string() + " --resume -q");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(seconds, 20.0);
    // Also damage inside the rows' raw data: each chunk of a partial file has a
    // checksum (docs/results_format.md §7.3).
    EXPECT_EQ(o.exit_code, 2) << o.text;
    EXPECT_EQ(std::count(o.text.begin(), o.text.end(), '\n'), 1) << o.text;
    EXPECT_TRUE(o.text.find("damaged") != std::string::npos) << o.text;
    EXPECT_NE(o.text.find("remove it or run without --resume"), std::string::npos) << o.text;
    EXPECT_EQ(o.text.find(".get()"), std::string::npos) << o.text;
  }
}

// A full disk during a sweep: exit 1 (the input was fine), the operating system's
// reason, the rows kept and the resume hint; with room made, --resume completes it.
TEST_F(Writers, AFullDiskDuringASweepKeepsTheRowsAndSaysResume) {
  const fs::path mount_point = dir_ / "small", spec = dir_ / "s.toml";
  fs::create_directory(mount_point);
  write_text(spec, "[integrator]\nname = \"rk45\"\n[scenario]\nt_final = 2\n[sweep]\nsamples = 3000\n");
  const std::string out = (mount_point / "o.h5").string(), sweep = std::string(QUADSIM_BIN_DIR) + "/sweep ";
  // detect_leaks=0: HDF5 keeps the memory of a file whose close failed.
  const std::string script =
      "mount -t tmpfs -o size=600k tmpfs " + mount_point.string() + " || exit 77; " +
      "export ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0\"; " + sweep + spec.string() +
      " --out " + out + " --threads 2 -q; echo \"rc=$?\"; mount -o remount,size=64m " + mount_point.string() +
      "; " + sweep + spec.string() + " --out " + out + " --resume -q; echo \"resumed=$?\"; " +
      "cp " + out + " " + (dir_ / "done.h5").string();
  const ProgramOutput shell = run_shell("unshare -m --propagation private sh -c '" + script + "'");
  const std::string& text = shell.text;
  if (shell.exit_code != 0 || text.find("rc=") == std::string::npos)
    GTEST_SKIP() << "no private tmpfs mount here (needs unshare and mount permission): " << text;
  EXPECT_NE(text.find("rc=1\n"), std::string::npos) << text;
  EXPECT_NE(text.find(std::strerror(ENOSPC)), std::string::npos) << text;
  EXPECT_NE(text.find("rows written before it: make room and run the same command with --resume"), std::string::npos)
      << text;
  EXPECT_EQ(text.find("keeps the 0 rows"), std::string::npos) << "room for a few flushes: " << text;
  EXPECT_EQ(text.find(".get()"), std::string::npos) << text;
  EXPECT_NE(text.find("resumed=0"), std::string::npos) << text;
  EXPECT_EQ(SummaryTableReader(dir_ / "done.h5").rows(), 3000u);
}

// Counts and budgets that must be positive are refused in one short line (CLI11's own
// check printed its range with the largest double in 309 digits); a run name readers
// could not decode (a control character, bytes that are not UTF-8) is refused before the
// run; --threads agrees between sweep and Python (0: every core; tests/python).
TEST_F(Writers, BadCountsAndNamesAreOneShortLine) {
  const std::string out = " --out " + (dir_ / "x.h5").string();
  struct Case {
    const char* program;
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"chattering_study", "--threads 0", "--threads: expected a number > 0, got 0"},
      {"chattering_study", "--max-steps 0", "--max-steps: expected a number > 0, got 0"},
      {"chattering_study", "--cell-time-budget -1", "--cell-time-budget: expected a number > 0, got -1"},
      {"paper_reproduction", "--threads 0", "--threads: expected a number > 0, got 0"},
      {"integrator_study", "--threads 0", "--threads: expected a number > 0, got 0"},
      {"simulate", "--run-name $'a\\tb'" + out, "invalid run name of 3 bytes with a control character"},
      {"simulate", "--run-name $'\\xff\\xfe'" + out, "invalid run name of 2 bytes with bytes that are not UTF-8"},
      {"sweep", "/dev/null --threads -1" + out, "--threads -1: expected an integer >= 1, or 0 for every core"},
      {"simulate", "--out " + (dir_ / (std::string(240, 'a') + ".h5")).string(),
       "is 243 bytes long: at most 223 (the hidden temporary"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(std::string(c.program) + " " + c.args);
    // bash for the $'...' quoting of the bytes
    const ProgramOutput o = run_shell("bash -c \"" + std::string(QUADSIM_BIN_DIR) + "/" + c.program + " " + c.args + "\"");
    const std::string& text = o.text;
    EXPECT_EQ(o.exit_code, 2) << text;
    EXPECT_NE(text.find(c.message), std::string::npos) << text;
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
    EXPECT_LT(text.size(), 220u) << text;
  }
  EXPECT_FALSE(fs::exists(dir_ / "x.h5"));
}

// Every program with --set (experiments/common/options.hpp) says how to write a KEY=VALUE
// the shell split, before anything else: CLI11 alone took "rk45" for the configuration
// file ("File does not exist: rk45") or, after sweep's specification, for a stray argument.
TEST_F(Writers, ASplitSetSaysHowToWriteItInEveryProgram) {
  const std::string out = " --out " + (dir_ / "x.h5").string();
  const std::string expected =
      "--set takes KEY=VALUE as one argument: write --set integrator.name=rk45, not --set integrator.name rk45";
  for (const std::string program : {"simulate", "paper_reproduction", "integrator_study", "chattering_study", "sweep"}) {
    for (const std::string& args : {"--set integrator.name rk45" + out, "/dev/null --set integrator.name rk45" + out}) {
      if (program != "sweep" && args.starts_with("/dev/null")) continue;  // sweep's specification first
      SCOPED_TRACE(program + " " + args);
      const ProgramOutput o = run_binary(program, args);
      EXPECT_EQ(o.exit_code, 2) << o.text;
      EXPECT_EQ(o.text, program + ": " + expected + "\n");
    }
  }
  EXPECT_TRUE(fs::is_empty(dir_));
}

}  // namespace
}  // namespace quadsim::testing
