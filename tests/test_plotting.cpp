// Where the binaries find their plot scripts: next to an installed executable
// (PREFIX/bin -> PREFIX/share/quadsim/scripts) when present, else in the source tree.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "quadsim/experiments/common/plotting.hpp"
#include "quadsim/tests/run_binary.hpp"

namespace quadsim::cli {
namespace {

namespace fs = std::filesystem;

class PlotScriptPath : public quadsim::testing::TempFolderTest {};

TEST_F(PlotScriptPath, InstalledScriptNextToTheExecutableComesFirst) {
  const fs::path executable = dir_ / "bin" / "simulate";
  fs::create_directories(executable.parent_path());
  std::ofstream(executable) << "";
  const fs::path installed = (executable.parent_path() / QUADSIM_INSTALLED_SCRIPTS / "plot_paper.py").lexically_normal();
  EXPECT_EQ(installed, dir_ / "share" / "quadsim" / "scripts" / "plot_paper.py");
  fs::create_directories(installed.parent_path());
  std::ofstream(installed) << "# installed\n";
  EXPECT_EQ(plot_script_path("plot_paper.py", executable), installed);
}

TEST_F(PlotScriptPath, FallsBackToTheSourceTree) {
  const fs::path source = fs::path(QUADSIM_SOURCE_DIR) / "scripts" / "plot_paper.py";
  EXPECT_TRUE(fs::exists(source));
  fs::create_directories(dir_ / "bin");
  EXPECT_EQ(plot_script_path("plot_paper.py", dir_ / "bin" / "simulate"), source);
  EXPECT_EQ(plot_script_path("plot_paper.py", fs::path(QUADSIM_BIN_DIR) / "simulate"), source);
  EXPECT_EQ(plot_script_path("plot_paper.py", fs::path()), source);
}

}  // namespace
}  // namespace quadsim::cli
