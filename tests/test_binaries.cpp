// paper_reproduction and ivp_testset as a user runs them: results files, exit codes,
// and nothing written on bad input; -q of the four programs of docs/cli.md §3-§6.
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
  EXPECT_EQ(read_dataset_shape(out, "/runs/nominal_sign_event/events")[1], 4u);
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

// -q (docs/cli.md §1): the same file, exit code 0, and nothing on stdout or stderr,
// where without it the program prints its table. run_shell merges both streams.
struct QuietCase {
  std::string program, args, file_member, loud_marker;
};

void PrintTo(const QuietCase& c, std::ostream* os) { *os << c.program << " " << c.args; }

class QuietTest : public BinariesTest, public ::testing::WithParamInterface<QuietCase> {};

TEST_P(QuietTest, PrintsNothingAndWritesTheSameFile) {
  const QuietCase& c = GetParam();
  const fs::path quiet = dir_ / "quiet.h5", loud = dir_ / "loud.h5";
  const auto q = run_binary(c.program, c.args + " -q --out " + quiet.string());
  EXPECT_EQ(q.exit_code, 0) << q.text;
  EXPECT_EQ(q.text, "");
  const auto l = run_binary(c.program, c.args + " --out " + loud.string());
  ASSERT_EQ(l.exit_code, 0) << l.text;
  EXPECT_NE(l.text.find(c.loud_marker), std::string::npos) << l.text;
  EXPECT_NE(l.text.find(loud.string()), std::string::npos) << "the line naming the file: " << l.text;
  ASSERT_TRUE(fs::exists(quiet));
  // The same runs, whatever is printed.
  const std::vector<double> quiet_column = read_column(quiet, c.file_member);
  EXPECT_FALSE(quiet_column.empty());
  EXPECT_EQ(quiet_column, read_column(loud, c.file_member));
}

INSTANTIATE_TEST_SUITE_P(
    Binaries, QuietTest,
    ::testing::Values(
        QuietCase{"paper_reproduction", "--no-plots --threads 1 --set scenario.t_final=1",
                  "/runs/adaptive_integral/steps/t", "adaptive_integral"},
        QuietCase{"paper_reproduction", "--no-plots --threads 2 --set scenario.t_final=1", "/runs/nominal/steps/t",
                  "nominal_sign_event"},
        QuietCase{"integrator_study",
                  "--integrators rk45 --rtols 1e-4 --rk4-steps 1e-3 --set scenario.t_final=1 --no-plots",
                  "/runs/reference/steps/t", "err ang"},
        QuietCase{"integrator_study",
                  "--integrators rk45,rk4 --rtols 1e-4 --rk4-steps 1e-3 --threads 2 --set scenario.t_final=1 "
                  "--no-plots",
                  "/runs/reference/steps/t", "rk4"},
        QuietCase{"chattering_study", "--quick --no-plots", "/summary/steps", "| reaching law |"},
        QuietCase{"ivp_testset", "--problem arenstorf --integrator rk45 --rtol 1e-4 --no-plots",
                  "/problems/arenstorf/rk45/scd", "arenstorf"}),
    [](const ::testing::TestParamInfo<QuietCase>& info) {
      return info.param.program + std::to_string(info.index);
    });

TEST_F(BinariesTest, QuietFailedRunKeepsItsLine) {
  // paper_reproduction reports a run that ended early on stderr, -q or not (exit code 1).
  const auto o = run_binary("paper_reproduction", "--no-plots --no-event-run --set scenario.t_final=1 "
                                                  "--set integrator.max_steps=10 -q --out " +
                                                      (dir_ / "p.h5").string());
  EXPECT_EQ(o.exit_code, 1) << o.text;
  EXPECT_EQ(o.text.find("[1/4]"), std::string::npos) << o.text;
  EXPECT_EQ(o.text.find("rms e_x"), std::string::npos) << "no table: " << o.text;
  std::size_t lines = 0;
  for (const char ch : o.text) lines += ch == '\n';
  EXPECT_EQ(lines, 4u) << o.text;
  EXPECT_NE(o.text.find("paper_reproduction: run 'adaptive_integral' ended early: cvode_bdf: MAX_STEPS"),
            std::string::npos)
      << o.text;
}

}  // namespace
}  // namespace quadsim
