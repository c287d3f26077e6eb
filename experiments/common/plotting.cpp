#include "quadsim/experiments/common/plotting.hpp"

#include <fmt/format.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "quadsim/experiments/common/interrupts.hpp"

extern char** environ;

namespace quadsim::cli {

namespace {

// What run_program does with the child's stdout and stderr.
enum class Output { kShown, kErrorsOnly, kNone };

// Runs argv (argv[0] looked up on PATH) and returns its exit status, -1 if it did not run.
int run_program(const std::vector<std::string>& argv, Output output) {
  std::fflush(stdout);
  std::fflush(stderr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (output != Output::kShown) posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  if (output == Output::kNone) posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -1;
  set_child_process(pid);  // an interrupt stops the script too
  int status = 0;
  pid_t waited = -1;
  do {
    waited = ::waitpid(pid, &status, 0);
  } while (waited < 0 && errno == EINTR);
  set_child_process(0);
  if (waited != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// /usr/bin/python3 (Debian's, which scripts/install_deps.sh equips) or python3 on
// PATH, whichever imports matplotlib and h5py first; empty if none does.
std::string plotting_python() {
  for (const char* candidate : {"/usr/bin/python3", "python3"})
    if (run_program({candidate, "-c", "import matplotlib, h5py"}, Output::kNone) == 0) return candidate;
  return {};
}

}  // namespace

ScriptSearch find_plot_script(const std::string& script, const std::filesystem::path& executable,
                              const char* scripts_dir) {
  std::error_code ec;
  if (scripts_dir != nullptr && *scripts_dir != '\0') {
    const std::filesystem::path path = std::filesystem::path(scripts_dir) / script;
    if (std::filesystem::is_regular_file(path, ec)) return {path, {}};
    return {{}, fmt::format("QUADSIM_SCRIPTS={} has no {} (set it to the folder of the plot scripts, e.g. a "
                            "checkout's scripts/, or unset it to use the scripts installed beside the binary)",
                            scripts_dir, script)};
  }
  if (executable.empty())
    return {{}, fmt::format("{} not found: the binary's own path is unknown and QUADSIM_SCRIPTS is not set (set it "
                            "to the folder of the plot scripts, e.g. a checkout's scripts/)",
                            script)};
  const std::filesystem::path beside =
      (executable.parent_path() / QUADSIM_INSTALLED_SCRIPTS / script).lexically_normal();
  if (std::filesystem::is_regular_file(beside, ec)) return {beside, {}};
  return {{}, fmt::format("{} not found beside the binary ({}) and QUADSIM_SCRIPTS is not set (set it to the folder "
                          "of the plot scripts, e.g. a checkout's scripts/)",
                          script, beside.string())};
}

PlotOutcome launch_plot(const std::string& script, const std::vector<std::string>& args, bool quiet) {
  std::error_code ec;
  const std::filesystem::path executable = std::filesystem::read_symlink("/proc/self/exe", ec);
  const ScriptSearch found = find_plot_script(script, ec ? std::filesystem::path() : executable,
                                              std::getenv("QUADSIM_SCRIPTS"));
  if (found.path.empty()) {
    if (!quiet) fmt::print("figures skipped: {}\n", found.problem);
    return PlotOutcome::kSkipped;
  }
  static const std::string python = plotting_python();
  if (python.empty()) {
    if (!quiet)
      fmt::print(
          "figures skipped: no python3 with matplotlib and h5py (apt-get install python3-matplotlib python3-h5py)\n");
    return PlotOutcome::kSkipped;
  }
  std::vector<std::string> argv = {python, found.path.string()};
  argv.insert(argv.end(), args.begin(), args.end());
  if (run_program(argv, quiet ? Output::kErrorsOnly : Output::kShown) == 0) return PlotOutcome::kDrawn;
  std::string command;
  for (const std::string& a : argv) command += (command.empty() ? "" : " ") + a;
  fmt::print(stderr, "plotting failed: {}\n", command);
  return PlotOutcome::kFailed;
}

}  // namespace quadsim::cli
