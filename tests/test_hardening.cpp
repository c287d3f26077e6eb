// The binaries against hostile conditions, as a user meets them: output paths that
// must not be replaced, a disk that fills up, signals, absurd sizes, configuration
// files that are not files, progress on a terminal. Each test runs the real binary in a
// child process (docs/testing.md §1 lists which test checks which promise).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "quadsim/analysis/metric_registry.hpp"
#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/tests/run_binary.hpp"

namespace quadsim {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

struct Completed {
  int exit_code = -1;  // -1 when killed by a signal (or by the deadline)
  int signal = 0;
  bool timed_out = false;
  std::string out, err;
  std::size_t err_lines() const { return static_cast<std::size_t>(std::count(err.begin(), err.end(), '\n')); }
};

std::vector<std::string> split_args(const std::string& args) {
  std::vector<std::string> out;
  std::string word;
  for (const char c : args) {
    if (c == ' ') {
      if (!word.empty()) out.push_back(word);
      word.clear();
    } else {
      word += c;
    }
  }
  if (!word.empty()) out.push_back(word);
  return out;
}

// A binary of build/bin running in a child process, stdout and stderr on pipes.
class Child {
 public:
  Child(const std::string& name, const std::vector<std::string>& args, const std::function<void()>& setup = {}) {
    int out_pipe[2], err_pipe[2];
    if (::pipe(out_pipe) != 0 || ::pipe(err_pipe) != 0) return;
    const std::string path = std::string(QUADSIM_BIN_DIR) + "/" + name;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out_pipe[1], STDOUT_FILENO);
      ::dup2(err_pipe[1], STDERR_FILENO);
      ::close(out_pipe[0]);
      ::close(err_pipe[0]);
      if (setup) setup();
      std::vector<char*> argv{const_cast<char*>(path.c_str())};
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(path.c_str(), argv.data());
      ::_exit(127);
    }
    ::close(out_pipe[1]);
    ::close(err_pipe[1]);
    out_ = out_pipe[0];
    err_ = err_pipe[0];
  }
  ~Child() {
    if (pid_ > 0 && !waited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_ >= 0) ::close(out_);
    if (err_ >= 0) ::close(err_);
  }

  pid_t pid() const { return pid_; }
  void signal(int s) const { ::kill(pid_, s); }

  // Reads both streams to their end and waits; kills the child after `deadline`.
  Completed finish(std::chrono::seconds deadline = 120s) {
    Completed c;
    const auto until = std::chrono::steady_clock::now() + deadline;
    pollfd fds[2] = {{out_, POLLIN, 0}, {err_, POLLIN, 0}};
    std::string* sinks[2] = {&c.out, &c.err};
    int open = 2;
    while (open > 0) {
      if (std::chrono::steady_clock::now() > until) {
        c.timed_out = true;
        ::kill(pid_, SIGKILL);
        break;
      }
      if (::poll(fds, 2, 100) <= 0) continue;
      for (int i = 0; i < 2; ++i) {
        if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP))) continue;
        char buffer[4096];
        const ssize_t n = ::read(fds[i].fd, buffer, sizeof buffer);
        if (n > 0) {
          sinks[i]->append(buffer, static_cast<std::size_t>(n));
        } else {
          fds[i].fd = -1;
          --open;
        }
      }
    }
    int status = 0;
    ::waitpid(pid_, &status, 0);
    waited_ = true;
    if (WIFEXITED(status)) c.exit_code = WEXITSTATUS(status);
    if (WIFSIGNALED(status)) c.signal = WTERMSIG(status);
    return c;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1, err_ = -1;
  bool waited_ = false;
};

Completed run(const std::string& name, const std::string& args, const std::function<void()>& setup = {}) {
  return Child(name, split_args(args), setup).finish();
}

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

bool has_temporary(const fs::path& dir) {
  for (const auto& name : entries(dir))
    if (name.find(".tmp.") != std::string::npos) return true;
  return false;
}

// Waits until pred() holds (polling every ms); false after the deadline.
bool wait_for(const std::function<bool()>& pred, std::chrono::seconds deadline = 60s) {
  const auto until = std::chrono::steady_clock::now() + deadline;
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(1ms);
  }
  return false;
}

// Whether process pid has a handler for signal s (Linux: the SigCgt mask of
// /proc/PID/status), so that a test does not signal it before it is ready.
bool catches(pid_t pid, int s) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("SigCgt:", 0) == 0) return (std::stoull(line.substr(7), nullptr, 16) >> (s - 1)) & 1u;
  return false;
}

// The four binaries with the smallest run that writes a results file.
struct Binary {
  std::string name;
  std::string args;
};
const std::vector<Binary> kBinaries = {
    {"simulate", "--set scenario.t_final=0.1 -q"},
    {"paper_reproduction", "--set scenario.t_final=0.1 --no-plots --no-event-run"},
    {"integrator_study", "--set scenario.t_final=0.1 --integrators rk4 --rk4-steps 1e-2 --reference-rtol 1e-6 --no-plots"},
    {"ivp_testset", "--problem hires --integrator cvode_bdf --rtol 1e-4 --no-plots"},
};

class Hardening : public quadsim::testing::TempFolderTest {
 protected:
  fs::path out() const { return dir_ / "out.h5"; }
  // simulate with these arguments is refused before any run (within 10 s): exit code 2,
  // one line on stderr that holds every one of `words`.
  void expect_refused_at_once(const std::string& args, std::initializer_list<const char*> words) {
    const auto start = std::chrono::steady_clock::now();
    const Completed c = run("simulate", args + " --out " + out().string());
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10)) << args;
    EXPECT_EQ(c.exit_code, 2) << args << ": " << c.err;
    EXPECT_EQ(c.err_lines(), 1u) << c.err;
    for (const char* w : words) EXPECT_NE(c.err.find(w), std::string::npos) << w << ": " << c.err;
  }
};

// ---- output paths ---------------------------------------------------------------

// Only a regular file is ever replaced, only with --overwrite, in every binary; the
// rest is refused with exit code 2 before any run.
TEST_F(Hardening, OnlyARegularFileIsReplacedAndOnlyWithOverwrite) {
  const fs::path target = dir_ / "target.txt";
  std::ofstream(target) << "the user's file\n";
  for (const Binary& b : kBinaries) {
    SCOPED_TRACE(b.name);
    const auto expect_refused = [&](const fs::path& path, const std::string& flags, const std::string& why) {
      const auto before = fs::symlink_status(path).type();
      const Completed c = run(b.name, b.args + " " + flags + " --out " + path.string());
      EXPECT_EQ(c.exit_code, 2) << why << ": " << c.out << c.err;
      EXPECT_EQ(c.err_lines(), 1u) << c.err;
      EXPECT_NE(c.err.find(why), std::string::npos) << c.err;
      EXPECT_EQ(c.out, "") << "ran before refusing";
      EXPECT_EQ(fs::symlink_status(path).type(), before);
      EXPECT_FALSE(has_temporary(dir_));
    };
    fs::create_symlink(dir_ / "nowhere.h5", dir_ / "dangling.h5");
    expect_refused(dir_ / "dangling.h5", "", "is a symbolic link");
    expect_refused(dir_ / "dangling.h5", "--overwrite", "is a symbolic link");
    fs::create_symlink(target, dir_ / "link.h5");
    expect_refused(dir_ / "link.h5", "--overwrite", "is a symbolic link");
    ASSERT_EQ(::mkfifo((dir_ / "fifo.h5").c_str(), 0600), 0);
    expect_refused(dir_ / "fifo.h5", "--overwrite", "is a FIFO");
    fs::create_directory(dir_ / "folder.h5");
    expect_refused(dir_ / "folder.h5", "--overwrite", "is a directory");
    if (::mknod((dir_ / "null.h5").c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0)  // as root: a /dev/null
      expect_refused(dir_ / "null.h5", "--overwrite", "is a character device");
    std::ofstream(dir_ / "existing.h5") << "not yet HDF5\n";
    expect_refused(dir_ / "existing.h5", "", "exists; pass --overwrite to replace it");
    std::ifstream kept(target);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(kept), {}), "the user's file\n");

    const Completed replaced = run(b.name, b.args + " --overwrite --out " + (dir_ / "existing.h5").string());
    EXPECT_EQ(replaced.exit_code, 0) << replaced.out << replaced.err;
    EXPECT_FALSE(read_string_attribute(dir_ / "existing.h5", "/", "program").empty());
    for (const char* name : {"dangling.h5", "link.h5", "fifo.h5", "folder.h5", "null.h5", "existing.h5"})
      fs::remove(dir_ / name);
  }
}

// A --figures folder that cannot be made is refused before the first run.
TEST_F(Hardening, BadFiguresFolderIsRefusedBeforeTheRuns) {
  std::ofstream(dir_ / "file") << "";
  for (const std::string name : {"paper_reproduction", "integrator_study"}) {
    const Binary& b = name == "paper_reproduction" ? kBinaries[1] : kBinaries[2];
    std::string args = b.args;
    args.erase(args.find(" --no-plots"));
    const Completed c = run(name, args + " --figures " + (dir_ / "file" / "figs").string() + " --out " + out().string());
    EXPECT_EQ(c.exit_code, 2) << c.out << c.err;
    EXPECT_NE(c.err.find("is not a directory"), std::string::npos) << c.err;
    EXPECT_EQ(c.out, "") << "ran before refusing";
    EXPECT_EQ(entries(dir_), std::vector<std::string>{"file"});
  }
}

// ---- a finished run is never lost ----------------------------------------------------

// Every class of output grid and metrics window: the run is written, and every summary
// metric is either a number or NaN with its reason (docs/results_format.md §4).
TEST_F(Hardening, EveryGridKeepsTheRunAndExplainsAbsentMetrics) {
  const std::vector<std::string> cases = {
      "--set scenario.output_dt=0.03",                                    // does not divide t_final
      "--set scenario.output_dt=20",                                      // = t_final: two samples
      "--set scenario.t_final=0.3",                                       // window shorter than 1/5 Hz
      "--set scenario.t_final=0.015",                                     // a window of two samples
      "--set scenario.output_dt=0.1",                                     // Nyquist at the cutoff
      "--set scenario.t_final=25 --set scenario.output_dt=0.07",          // window inside a longer run
      "--set scenario.t_final=5 --set scenario.output_dt=0.03 --set controller.switching=sign "
      "--set controller.switching_mode=event",                            // event mode
      "--set scenario.t_final=5 --set scenario.output_dt=0.03 --set integrator.name=rk4 --record-steps",
  };
  int absent = 0;
  for (const std::string& args : cases) {
    SCOPED_TRACE(args);
    fs::remove(out());
    const Completed c = run("simulate", args + " -q --out " + out().string());
    ASSERT_EQ(c.exit_code, 0) << c.err;
    EXPECT_EQ(read_string_attribute(out(), "/runs/run", "status"), "ok");
    // Every column of every metric that applies: a number, or NaN and the reason.
    for (const MetricInfo* metric : metric_registry().entries()) {
      Scenario mode;
      if (args.find("switching_mode=event") != std::string::npos) mode.controller.switching_mode = SwitchingMode::kEvent;
      if (metric->applies && !metric->applies(mode)) continue;  // sliding fractions: event mode only
      for (const MetricColumn& column : metric->columns) {
        const std::string key = "metrics." + column.name;
        const double value = read_double_attribute(out(), "/runs/run", key);
        if (std::isfinite(value)) continue;
        EXPECT_TRUE(std::isnan(value)) << key;
        EXPECT_FALSE(read_string_attribute(out(), "/runs/run", key + ".reason").empty()) << key;
        ++absent;
      }
    }
  }
  EXPECT_GE(absent, 4) << "the coarse and short grids must leave some metrics out";
}

// ---- a full disk -------------------------------------------------------------------

// In the child, before exec: under AddressSanitizer (scripts/sanitize.sh), do not report
// leaks. After a failed H5Fclose HDF5 keeps the file's memory, and freeing it would take
// H5close, which crashes after a failed close (io/hdf5_file.cpp); memory errors are still
// reported.
void keep_hdf5_memory_of_failed_files() {
  const char* options = std::getenv("ASAN_OPTIONS");
  const std::string value = std::string(options ? options : "") + (options && *options ? ":" : "") + "detect_leaks=0";
  ::setenv("ASAN_OPTIONS", value.c_str(), 1);
}

// A write that fails (here: RLIMIT_FSIZE, so that write(2) fails with EFBIG) ends with
// exit code 1, one line naming the results file and the cause, no temporary file, and
// no crash.
TEST_F(Hardening, WriteFailureIsOneLineAndLeavesNothing) {
  const auto limit_file_size = [] {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{16384, 16384};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    keep_hdf5_memory_of_failed_files();
  };
  for (const Binary& b : kBinaries) {
    SCOPED_TRACE(b.name);
    const Completed c = run(b.name, b.args + " --out " + out().string(), limit_file_size);
    EXPECT_EQ(c.signal, 0) << "crashed";
    EXPECT_EQ(c.exit_code, 1) << c.out << c.err;
    EXPECT_EQ(c.err_lines(), 1u) << c.err;
    EXPECT_NE(c.err.find(out().string()), std::string::npos) << c.err;
    EXPECT_NE(c.err.find(std::strerror(EFBIG)), std::string::npos) << c.err;
    EXPECT_TRUE(entries(dir_).empty()) << entries(dir_).front();
  }
}

// The same on a real full file system: a 64 KiB tmpfs in a private mount namespace.
TEST_F(Hardening, FullTmpfsIsOneLineAndLeavesNothing) {
  const fs::path mount_point = dir_ / "small";
  fs::create_directory(mount_point);
  // detect_leaks=0: as keep_hdf5_memory_of_failed_files.
  const std::string script = "mount -t tmpfs -o size=64k tmpfs " + mount_point.string() + " || exit 77; " +
                             "ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0\" " +
                             QUADSIM_BIN_DIR + "/simulate -q --out " + (mount_point / "a.h5").string() +
                             "; echo \"rc=$?\"; ls -A " + mount_point.string();
  const std::string command = "unshare -m --propagation private sh -c '" + script + "' 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string text;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe)) text += buffer;
  const int status = ::pclose(pipe);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || text.find("rc=") == std::string::npos)
    GTEST_SKIP() << "no private tmpfs mount here (needs unshare and mount permission): " << text;
  EXPECT_NE(text.find(std::strerror(ENOSPC)), std::string::npos) << text;
  EXPECT_NE(text.find("a.h5"), std::string::npos) << text;
  // One line from simulate, then the exit code, then an empty listing.
  EXPECT_EQ(text.substr(text.find('\n') + 1), "rc=1\n") << text;
}

// ---- signals ---------------------------------------------------------------------

// SIGINT while simulating: exit code 130, one line, no file.
TEST_F(Hardening, SigintWhileSimulatingExits130AndWritesNothing) {
  Child child("simulate", split_args("--set scenario.t_final=5000 --out " + out().string()));
  ASSERT_TRUE(wait_for([&] { return catches(child.pid(), SIGINT); }));
  std::this_thread::sleep_for(300ms);  // into the run
  child.signal(SIGINT);
  const Completed c = child.finish();
  EXPECT_EQ(c.exit_code, 130) << c.out << c.err;
  EXPECT_EQ(c.err, "simulate: interrupted by SIGINT\n");
  EXPECT_TRUE(entries(dir_).empty());
}

// SIGTERM while the results file is being written: exit code 143, the temporary removed.
TEST_F(Hardening, SigtermWhileWritingRemovesTheTemporary) {
  Child child("simulate", split_args("--set scenario.t_final=100 --set scenario.output_dt=1e-3 --out " + out().string()));
  ASSERT_TRUE(wait_for([&] { return has_temporary(dir_); })) << "never reached the write phase";
  child.signal(SIGTERM);
  const Completed c = child.finish();
  EXPECT_EQ(c.exit_code, 143) << c.out << c.err;
  EXPECT_EQ(c.err, "simulate: interrupted by SIGTERM\n");
  EXPECT_TRUE(entries(dir_).empty());
}

// integrator_study holds its temporary through all of its runs.
TEST_F(Hardening, SigintDuringAStudyRemovesTheTemporary) {
  Child child("integrator_study",
              split_args("--set scenario.t_final=200 --integrators rk4 --rk4-steps 1e-3 --no-plots --out " +
                         out().string()));
  ASSERT_TRUE(wait_for([&] { return has_temporary(dir_); }));
  std::this_thread::sleep_for(200ms);
  child.signal(SIGINT);
  const Completed c = child.finish();
  EXPECT_EQ(c.exit_code, 130) << c.out << c.err;
  EXPECT_EQ(c.err, "integrator_study: interrupted by SIGINT\n");
  EXPECT_TRUE(entries(dir_).empty());
}

TEST_F(Hardening, SigtermStopsIvpTestset) {
  Child child("ivp_testset", split_args("--no-plots --out " + out().string()));
  ASSERT_TRUE(wait_for([&] { return catches(child.pid(), SIGTERM); }));
  std::this_thread::sleep_for(300ms);  // into the runs
  child.signal(SIGTERM);
  const Completed c = child.finish();
  EXPECT_EQ(c.exit_code, 143) << c.err;
  EXPECT_EQ(c.err, "ivp_testset: interrupted by SIGTERM\n");
  EXPECT_TRUE(entries(dir_).empty());
}

// SIGKILL cannot be caught: the next run to the same output removes what it left, and
// only what a dead process left.
TEST_F(Hardening, StaleTemporariesOfDeadProcessesAreRemoved) {
  {
    Child child("simulate", split_args("--set scenario.t_final=100 --set scenario.output_dt=1e-3 --out " + out().string()));
    ASSERT_TRUE(wait_for([&] { return has_temporary(dir_); }));
    child.signal(SIGKILL);
    EXPECT_EQ(child.finish().signal, SIGKILL);
  }
  ASSERT_TRUE(has_temporary(dir_));
  const pid_t dead = [] {
    const pid_t pid = ::fork();
    if (pid == 0) ::_exit(0);
    ::waitpid(pid, nullptr, 0);
    return pid;
  }();
  const std::string alive = std::to_string(::getpid());
  for (const std::string& name : std::vector<std::string>{".out.h5.probe." + std::to_string(dead) + ".3",
                                                           ".out.h5.tmp." + alive + ".0",
                                                           ".other.h5.tmp." + std::to_string(dead) + ".0",
                                                           ".out.h5.tmp.x.0"})
    std::ofstream(dir_ / name) << "";
  const Completed c = run("simulate", "--set scenario.t_final=0.1 -q --out " + out().string());
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_EQ(entries(dir_), (std::vector<std::string>{".other.h5.tmp." + std::to_string(dead) + ".0",
                                                     ".out.h5.tmp." + alive + ".0", ".out.h5.tmp.x.0", "out.h5"}));
}

// ---- input ---------------------------------------------------------------------------

// A FIFO (or any file that is not a regular file) given as the configuration is refused
// at once instead of blocking on open.
TEST_F(Hardening, ConfigurationThatIsNotARegularFileIsRefused) {
  ASSERT_EQ(::mkfifo((dir_ / "config.toml").c_str(), 0600), 0);
  for (const std::string& config : {(dir_ / "config.toml").string(), std::string("/dev/zero")}) {
    Child child("simulate", {config, "--out", out().string()});
    const Completed c = child.finish(30s);
    EXPECT_FALSE(c.timed_out) << config << " blocked";
    EXPECT_EQ(c.exit_code, 2) << c.err;
    EXPECT_NE(c.err.find("not a regular file"), std::string::npos) << c.err;
  }
  EXPECT_EQ(entries(dir_), std::vector<std::string>{"config.toml"});
}

TEST_F(Hardening, OverrideWithALineBreakIsRefused) {
  for (const std::string text : {"scenario.t_final=5\nfoo=1", "scenario.t_final=5\rx", "scenario.t_final=5\x1b[0m"}) {
    Child child("simulate", {"--set", text, "--out", out().string()});
    const Completed c = child.finish();
    EXPECT_EQ(c.exit_code, 2) << c.err;
    EXPECT_EQ(c.err_lines(), 1u) << c.err;
    EXPECT_NE(c.err.find("control character"), std::string::npos) << c.err;
  }
  EXPECT_TRUE(entries(dir_).empty());
}

// Sizes that cannot fit are refused before the run, with the size.
TEST_F(Hardening, AbsurdSizesAreRefusedWithTheSize) {
  for (const std::string args : {"--set scenario.t_final=1e9 --set scenario.output_dt=1e-6",
                                 "--set scenario.t_final=2000 --set scenario.output_dt=1e-5",
                                 "--set scenario.t_final=2100 --record-steps"}) {
    expect_refused_at_once(args, {"bytes, above scenario.max_output_bytes = 2147483648"});
  }
  EXPECT_TRUE(entries(dir_).empty());
}

// A sampling rate the step budget cannot serve (each sample restarts the integration: at
// most ten times the budget's own steps, or integrator.max_steps when given): refused up
// front with the numbers, in every program that reads a configuration.
TEST_F(Hardening, ASampleRateTheStepBudgetCannotServeIsRefused) {
  for (const std::string args : {"--set controller.sample_rate=1e9",
                                 "--set controller.sample_rate=600000 --set scenario.t_final=20",
                                 "--set controller.sample_rate=2000 --set integrator.max_steps=1000"}) {
    expect_refused_at_once(args, {"samples over scenario.t_final", "step budget"});
  }
  const Completed paper = run("paper_reproduction", "--set controller.sample_rate=1e9 --no-plots --out " + out().string());
  EXPECT_EQ(paper.exit_code, 2) << paper.err;
  EXPECT_TRUE(entries(dir_).empty());
}

// A state near the largest double: the run is ok, but the errors' squares overflow. The
// metrics are NaN with a reason, never infinity without one (docs/results_format.md §4).
TEST_F(Hardening, MetricsThatOverflowAreNaNWithAReason) {
  const Completed c =
      run("simulate", "--set scenario.initial_state=[0,0,0,0,0,0,1e300,0,0,0,0,0] -q --out " + out().string());
  ASSERT_EQ(c.exit_code, 0) << c.err;
  for (const std::string key : {"metrics.rms_position_error", "metrics.max_position_error", "metrics.rms_error_x",
                                "metrics.peak_position_error"}) {
    SCOPED_TRACE(key);
    EXPECT_TRUE(std::isnan(read_double_attribute(out(), "/runs/run", key)));
    EXPECT_NE(read_string_attribute(out(), "/runs/run", key + ".reason").find("overflow a double"), std::string::npos);
  }
  EXPECT_TRUE(std::isfinite(read_double_attribute(out(), "/runs/run", "metrics.tv_U1")));
}

TEST_F(Hardening, MeaninglessTolerancesAreRefused) {
  for (const std::string rtol : {"1", "10", "1e300", "1e-300"}) {
    const Completed c = run("simulate", "--set integrator.rtol=" + rtol + " --out " + out().string());
    EXPECT_EQ(c.exit_code, 2) << rtol << ": " << c.err;
    EXPECT_NE(c.err.find("integrator.rtol = "), std::string::npos) << c.err;
  }
  const Completed c = run("simulate", "--set integrator.h_initial=0.1 --set integrator.h_max=0.01 --out " + out().string());
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_NE(c.err.find("integrator.h_initial = 0.1: expected <= integrator.h_max = 0.01"), std::string::npos) << c.err;
  EXPECT_TRUE(entries(dir_).empty());
}

// ---- what the user sees ----------------------------------------------------------------

// A failed run prints one line on stderr, also with -q (and still writes its file).
TEST_F(Hardening, FailureIsVisibleWithQuiet) {
  const Completed c = run("simulate", "-q --set integrator.max_steps=10 --out " + out().string());
  EXPECT_EQ(c.exit_code, 1);
  EXPECT_EQ(c.out, "");
  EXPECT_EQ(c.err_lines(), 1u) << c.err;
  EXPECT_NE(c.err.find("MAX_STEPS"), std::string::npos) << c.err;
  EXPECT_EQ(read_long_attribute(out(), "/runs/run", "status_code"), 1);
}

TEST_F(Hardening, HelpShowsNoFlagDefaults) {
  for (const Binary& b : kBinaries) {
    const Completed c = run(b.name, "--help");
    EXPECT_EQ(c.exit_code, 0) << b.name;
    EXPECT_EQ(c.out.find("{false}"), std::string::npos) << b.name << ":\n" << c.out;
    EXPECT_EQ(c.out.find("{true}"), std::string::npos) << b.name << ":\n" << c.out;
  }
  const Completed paper = run("paper_reproduction", "--help");
  EXPECT_NE(paper.out.find("--overwrite"), std::string::npos);
  EXPECT_EQ(paper.out.find("--no-overwrite"), std::string::npos);
}

// On a terminal a run longer than a second shows its progress on stderr, and erases it
// before anything else is printed; elsewhere nothing of it appears.
// The run must outlast the progress line's 1 s delay with a margin on a fast machine:
// 4000 simulated seconds take about 4 s here (800 s, once enough, now take 0.8 s).
TEST_F(Hardening, ProgressOnATerminalOnly) {
  const std::string bin = std::string(QUADSIM_BIN_DIR) + "/simulate";
  const std::string out_arg = out().string();
  // Where no pseudo-terminal can be opened (no devpts mounted, as in a bare chroot),
  // there is no terminal to test on: skip with the reason rather than fail.
  int probe_master = -1;
  int probe_slave = -1;
  if (::openpty(&probe_master, &probe_slave, nullptr, nullptr, nullptr) != 0) {
    GTEST_SKIP() << "no pseudo-terminal can be opened here (openpty: " << std::strerror(errno) << ")";
  }
  ::close(probe_master);
  ::close(probe_slave);
  int master = -1;
  const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
  ASSERT_GE(pid, 0) << std::strerror(errno);
  if (pid == 0) {
    ::execl(bin.c_str(), bin.c_str(), "--set", "scenario.t_final=4000", "--out", out_arg.c_str(), nullptr);
    ::_exit(127);
  }
  std::string text;
  char buffer[4096];
  for (ssize_t n; (n = ::read(master, buffer, sizeof buffer)) > 0;) text.append(buffer, static_cast<std::size_t>(n));
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(master);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << text;
  const std::size_t progress = text.find("\rsimulate: t = ");
  ASSERT_NE(progress, std::string::npos) << text;
  EXPECT_NE(text.find(" / 4000 s ("), std::string::npos) << text;
  const std::size_t erased = text.rfind("\r\033[K");
  const std::size_t summary = text.find("status: ok");
  ASSERT_NE(summary, std::string::npos);
  EXPECT_LT(progress, erased);
  EXPECT_LT(erased, summary) << "the summary is printed after the progress line is erased";

  fs::remove(out());
  const Completed piped = run("simulate", "--set scenario.t_final=4000 --out " + out().string());
  EXPECT_EQ(piped.exit_code, 0);
  EXPECT_EQ(piped.err, "");
  EXPECT_EQ(piped.out.find('\r'), std::string::npos);
}

}  // namespace
}  // namespace quadsim
