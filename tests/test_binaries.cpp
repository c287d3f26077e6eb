// paper_reproduction and ivp_testset as a user runs them: results files, exit codes,
// and nothing written on bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/provenance.hpp"
#include "quadsim/io/run_schema.hpp"
#include "quadsim/tests/run_binary.hpp"

namespace quadsim {
namespace {

namespace fs = std::filesystem;
using testing::run_binary;

class BinariesTest : public quadsim::testing::TempFolderTest {
 protected:
  bool folder_is_empty() const { return fs::is_empty(dir_); }
};

TEST_F(BinariesTest, PaperReproductionWritesEveryLawAndTheEventRun) {
  const fs::path out = dir_ / "paper.h5";
  const auto o = run_binary("paper_reproduction", "--set scenario.t_final=2 --no-plots --out " + out.string());
  ASSERT_EQ(o.exit_code, 0) << o.text;
  EXPECT_EQ(read_group_members(out, "/runs"), (std::vector<std::string>{"adaptive", "adaptive_integral",
                                                                         "adaptive_offset", "nominal",
                                                                         "nominal_sign_event"}));
  EXPECT_EQ(read_string_attribute(out, "/runs/adaptive_integral", "controller.reaching_law"), "adaptive_integral");
  EXPECT_EQ(read_string_attribute(out, "/runs/nominal_sign_event", "controller.switching_mode"), "event");
  EXPECT_EQ(read_dataset_shape(out, "/runs/nominal_sign_event/events")[1], 3u);
  EXPECT_EQ(read_dataset_shape(out, "/runs/adaptive_integral/aux_state"), (std::vector<std::size_t>{201, 10}));
  EXPECT_NE(o.text.find("adaptive_offset"), std::string::npos) << "metrics table";
  EXPECT_EQ(read_string_attribute(out, "/", "program"), "paper_reproduction");
}

TEST_F(BinariesTest, PaperReproductionWithoutEventRun) {
  const fs::path out = dir_ / "paper.h5";
  ASSERT_EQ(run_binary("paper_reproduction", "--set scenario.t_final=1 --no-plots --no-event-run --out " + out.string())
                .exit_code,
            0);
  EXPECT_EQ(read_group_members(out, "/runs").size(), 4u);
}

TEST_F(BinariesTest, PaperReproductionBadInputWritesNothing) {
  const std::string out = " --out " + (dir_ / "p.h5").string();
  const fs::path blocker = dir_ / "blocker";
  std::ofstream(blocker) << "";  // a regular file where a folder would have to be
  for (const std::string& args : {"--set controler.epsilon=1" + out, "--set controller.epsilon=-1" + out,
                                 " --out " + (blocker / "p.h5").string()}) {
    const auto o = run_binary("paper_reproduction", args + " --no-plots");
    EXPECT_EQ(o.exit_code, 2) << args << ": " << o.text;
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1) << args;
  }
}

TEST_F(BinariesTest, IvpTestsetRunsOneProblem) {
  const fs::path out = dir_ / "ivp.h5";
  const auto o = run_binary("ivp_testset", "--problem hires --integrator cvode_bdf --rtol 1e-8 --no-plots --out " +
                                               out.string());
  ASSERT_EQ(o.exit_code, 0) << o.text;
  const std::vector<double> scd = read_column(out, "/problems/hires/cvode_bdf/scd");
  ASSERT_EQ(scd.size(), 1u);
  EXPECT_GE(scd[0], 5.0);  // as in test_ivp_testset, through the binary and the file
  EXPECT_EQ(read_column(out, "/problems/hires/cvode_bdf/rtol"), (std::vector<double>{1e-8}));
  EXPECT_GT(read_column(out, "/problems/hires/cvode_bdf/rhs_evals")[0], 0.0);
}

TEST_F(BinariesTest, IvpTestsetBadInputWritesNothing) {
  for (const std::string args : {"--problem nope", "--integrator rk5", "--rtol 0", "--rtol -1e-6"}) {
    const auto o = run_binary("ivp_testset", args + " --no-plots --out " + (dir_ / "ivp.h5").string());
    EXPECT_EQ(o.exit_code, 2) << args << ": " << o.text;
    EXPECT_TRUE(folder_is_empty()) << args;
  }
  std::ofstream(dir_ / "no") << "";
  const auto o = run_binary("ivp_testset", "--problem hires --no-plots --out " + (dir_ / "no" / "ivp.h5").string());
  EXPECT_EQ(o.exit_code, 2) << o.text;
}

}  // namespace
}  // namespace quadsim
