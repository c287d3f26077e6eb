#pragma once
// Drawing figures with the project's matplotlib scripts (scripts/plot_*.py), the same
// way for every binary.

#include <filesystem>
#include <string>
#include <vector>

namespace quadsim::cli {

enum class PlotOutcome {
  kDrawn,     // the script ran and exited 0
  kSkipped,   // no python3 with matplotlib and h5py, or no script found (a message was printed)
  kFailed,    // the script ran and failed (a message was printed on stderr)
};

// Where a binary finds the plot script <script> (docs/cli.md §8), never in a source tree:
//   1. with QUADSIM_SCRIPTS=DIR in the environment (scripts_dir: its value, nullptr when
//      unset; an empty value counts as unset), DIR/<script>, and only there;
//   2. else next to the executable, <executable's folder>/QUADSIM_INSTALLED_SCRIPTS/<script>:
//      PREFIX/share/quadsim/scripts installed, build/share/quadsim/scripts in the build tree
//      (the build copies scripts/plot_*.py there).
struct ScriptSearch {
  std::filesystem::path path;  // the script found; empty when none was
  std::string problem;         // when none was: where it looked and what to do, one line
};
ScriptSearch find_plot_script(const std::string& script, const std::filesystem::path& executable,
                              const char* scripts_dir);

// Runs find_plot_script(script, this executable, $QUADSIM_SCRIPTS) with args under Debian's
// /usr/bin/python3 (or python3 on PATH) when that interpreter imports matplotlib and h5py;
// no shell is involved, so arguments need no quoting. stdout and stderr are flushed first,
// so the script's lines follow the caller's. quiet: the script's stdout and the skip
// messages are dropped (its stderr is kept: errors).
PlotOutcome launch_plot(const std::string& script, const std::vector<std::string>& args, bool quiet = false);

}  // namespace quadsim::cli
