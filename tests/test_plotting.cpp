// Where the binaries find their plot scripts (experiments/common/plotting.hpp): in the
// folder QUADSIM_SCRIPTS names, else beside the executable (PREFIX/bin ->
// PREFIX/share/quadsim/scripts; build/bin -> build/share/quadsim/scripts), never in the
// source tree the binary was built from.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "quadsim/experiments/common/plotting.hpp"
#include "quadsim/tests/run_binary.hpp"

namespace quadsim::cli {
namespace {

namespace fs = std::filesystem;

std::string contents(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

class PlotScriptPath : public quadsim::testing::TempFolderTest {
 protected:
  // An installed tree in dir_: PREFIX/bin/simulate and, when wanted, the script in
  // PREFIX/share/quadsim/scripts.
  fs::path install(bool with_script) {
    const fs::path executable = dir_ / "bin" / "simulate";
    fs::create_directories(executable.parent_path());
    std::ofstream(executable) << "";
    if (with_script) {
      const fs::path script = dir_ / "share" / "quadsim" / "scripts" / "plot_paper.py";
      fs::create_directories(script.parent_path());
      std::ofstream(script) << "# installed\n";
    }
    return executable;
  }
};

TEST_F(PlotScriptPath, ScriptBesideTheExecutableIsFound) {
  const fs::path executable = install(true);
  const ScriptSearch found = find_plot_script("plot_paper.py", executable, nullptr);
  EXPECT_EQ(found.path, dir_ / "share" / "quadsim" / "scripts" / "plot_paper.py");
  EXPECT_EQ(found.problem, "");
  // An empty QUADSIM_SCRIPTS is no folder: the installed script again.
  EXPECT_EQ(find_plot_script("plot_paper.py", executable, "").path, found.path);
}

TEST_F(PlotScriptPath, EnvironmentVariableWins) {
  const fs::path executable = install(true);
  const fs::path own = dir_ / "checkout" / "scripts";
  fs::create_directories(own);
  std::ofstream(own / "plot_paper.py") << "# edited\n";
  const ScriptSearch found = find_plot_script("plot_paper.py", executable, own.c_str());
  EXPECT_EQ(found.path, own / "plot_paper.py");
  EXPECT_EQ(contents(found.path), "# edited\n");
}

TEST_F(PlotScriptPath, AFolderWithoutTheScriptIsReportedNotPassedOver) {
  const fs::path executable = install(true);
  const fs::path empty = dir_ / "empty";
  fs::create_directories(empty);
  const ScriptSearch found = find_plot_script("plot_paper.py", executable, empty.c_str());
  EXPECT_TRUE(found.path.empty()) << found.path;
  EXPECT_NE(found.problem.find("QUADSIM_SCRIPTS=" + empty.string() + " has no plot_paper.py"), std::string::npos)
      << found.problem;
}

TEST_F(PlotScriptPath, NeitherGivesAClearMessage) {
  const fs::path executable = install(false);
  const ScriptSearch found = find_plot_script("plot_paper.py", executable, nullptr);
  EXPECT_TRUE(found.path.empty()) << found.path;
  const std::string beside = (dir_ / "share" / "quadsim" / "scripts" / "plot_paper.py").string();
  EXPECT_NE(found.problem.find("plot_paper.py not found beside the binary (" + beside + ")"), std::string::npos)
      << found.problem;
  EXPECT_NE(found.problem.find("QUADSIM_SCRIPTS is not set"), std::string::npos) << found.problem;
  // No fallback to the source tree the test was built from.
  EXPECT_TRUE(find_plot_script("plot_paper.py", fs::path(), nullptr).path.empty());
  EXPECT_NE(find_plot_script("plot_paper.py", fs::path(), nullptr).problem.find("QUADSIM_SCRIPTS"), std::string::npos);
}

// The build copies scripts/plot_*.py beside its binaries, in the installed layout, so
// that a build-tree binary draws with the scripts of its last build.
TEST_F(PlotScriptPath, TheBuildTreeHasTheScriptsBesideItsBinaries) {
  for (const char* script : {"plot_run.py", "plot_paper.py", "plot_chattering_study.py", "plot_integrator_study.py",
                             "plot_ivp_testset.py", "plot_robustness.py"}) {
    const ScriptSearch found = find_plot_script(script, fs::path(QUADSIM_BIN_DIR) / "simulate", nullptr);
    ASSERT_FALSE(found.path.empty()) << found.problem;
    EXPECT_EQ(found.path, (fs::path(QUADSIM_BIN_DIR) / ".." / "share" / "quadsim" / "scripts" / script).lexically_normal());
    EXPECT_EQ(contents(found.path), contents(fs::path(QUADSIM_SOURCE_DIR) / "scripts" / script)) << script;
  }
}

// The binary itself: QUADSIM_SCRIPTS wins over the scripts beside it, and a copy of the
// binary with neither says so and still writes its results (exit 0).
TEST_F(PlotScriptPath, SimulateDrawsWithTheScriptOfQuadsimScripts) {
  const fs::path own = dir_ / "scripts";
  fs::create_directories(own);
  // A plot_run.py that records its arguments instead of drawing.
  std::ofstream(own / "plot_run.py") << "import sys\nopen(sys.argv[0] + '.args', 'w').write(' '.join(sys.argv[1:]))\n";
  const fs::path out = dir_ / "results" / "hover.h5";
  const auto o = quadsim::testing::run_shell("QUADSIM_SCRIPTS=" + own.string() + " " + QUADSIM_BIN_DIR +
                                             "/simulate --set scenario.t_final=0.2 --plot --out " + out.string());
  ASSERT_EQ(o.exit_code, 0) << o.text;
  if (o.text.find("no python3 with matplotlib") != std::string::npos) GTEST_SKIP() << o.text;
  EXPECT_EQ(contents(own / "plot_run.py.args"),
            out.string() + " --run run --out " + (dir_ / "results" / "figures" / "hover").string());
}

TEST_F(PlotScriptPath, ABinaryWithoutScriptsSaysWhereItLooked) {
  fs::create_directories(dir_ / "bin");
  fs::copy_file(fs::path(QUADSIM_BIN_DIR) / "simulate", dir_ / "bin" / "simulate");
  const fs::path out = dir_ / "hover.h5";
  const auto o = quadsim::testing::run_shell("env -u QUADSIM_SCRIPTS " + (dir_ / "bin" / "simulate").string() +
                                             " --set scenario.t_final=0.2 --plot --out " + out.string());
  EXPECT_EQ(o.exit_code, 0) << o.text;
  EXPECT_TRUE(fs::is_regular_file(out));
  const std::string beside = (dir_ / "share" / "quadsim" / "scripts" / "plot_run.py").string();
  EXPECT_NE(o.text.find("figures skipped: plot_run.py not found beside the binary (" + beside +
                        ") and QUADSIM_SCRIPTS is not set"),
            std::string::npos)
      << o.text;
}

}  // namespace
}  // namespace quadsim::cli
