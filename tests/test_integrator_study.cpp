// The integrator_study binary on a short, smooth scenario: every run lands in the
// results file with its study.* attributes; the accuracy against the reference
// behaves as the methods' orders say (rk45 converges with its tolerance, rk4 with
// order 4 when h halves); bad arguments exit with code 2 and write nothing.
//
// The scenario: the paper scenario on [0, 2] s, started on the reference (x = 0,
// x_dot = 1, y = 1, z_dot = 0.1: zero initial tracking error) with the tanh boundary
// layer widened to epsilon = 0.05. From the paper's zero initial state (or with
// epsilon = 0.01) the controller asks for negative squared rotor speeds, which the
// plant clamps at 0 (docs/model.md §3), and rk4's measured order drops to ~1-3: the closed loop is
// then not smooth. Here no rotor clamps, and rk4's error falls by 2^4 from h = 2e-3 to
// 1e-3 (measured 15.8), well above the reference's own error (~1e-11).
#include <gtest/gtest.h>

#include "quadsim/tests/run_binary.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/provenance.hpp"
#include "quadsim/io/run_schema.hpp"

namespace quadsim {
namespace {

namespace fs = std::filesystem;

using Output = quadsim::testing::ProgramOutput;

Output run_study(const std::string& args) { return quadsim::testing::run_binary("integrator_study", args); }

const std::string kScenario =
    "--set scenario.t_final=2 --set 'scenario.initial_state=[0,0,0,0,0,0,0,1,1,0,0,0.1]' "
    "--set controller.epsilon=0.05";

class IntegratorStudyTest : public quadsim::testing::TempFolderTest {
 protected:
  std::string out_file() const { return (dir_ / "study.h5").string(); }
  double attribute(const std::string& run, const std::string& name) const {
    return read_double_attribute(out_file(), "/runs/" + run, name);
  }
  // Exit code 2, one line on stderr naming the problem, nothing written.
  void expect_bad_input(const std::string& args, const std::string& expected_text) {
    const Output o = run_study(kScenario + " " + args + " --no-plots --out " + out_file());
    EXPECT_EQ(o.exit_code, 2) << o.text;
    EXPECT_NE(o.text.find(expected_text), std::string::npos) << "output: " << o.text;
    EXPECT_EQ(std::count(o.text.begin(), o.text.end(), '\n'), 1) << o.text;
    EXPECT_TRUE(fs::is_empty(dir_)) << "something was written into " << dir_;
  }
};

TEST_F(IntegratorStudyTest, ShortSmoothStudy) {
  const Output o = run_study(kScenario +
                             " --integrators rk45,rk4 --rtols 1e-5,1e-8 --rk4-steps 2e-3,1e-3 --no-plots --out " +
                             out_file());
  ASSERT_EQ(o.exit_code, 0) << o.text;
  EXPECT_NE(o.text.find("Overall:"), std::string::npos) << o.text;

  const auto runs = read_group_members(out_file(), "/runs");
  for (const std::string name : {"reference", "rk45_rtol1e-5", "rk45_rtol1e-8", "rk4_h0.002", "rk4_h0.001"}) {
    ASSERT_NE(std::find(runs.begin(), runs.end(), name), runs.end()) << name << " missing; output:\n" << o.text;
    EXPECT_EQ(read_string_attribute(out_file(), "/runs/" + name, "status"), "ok") << name;
    EXPECT_EQ(read_dataset_shape(out_file(), "/runs/" + name + "/state"), (std::vector<std::size_t>{201, 12}));
    // Chattering was measured on the accepted steps too.
    EXPECT_GT(read_dataset_shape(out_file(), "/runs/" + name + "/steps/t").at(0), 100u) << name;
    const auto tv = read_double_array_attribute(out_file(), "/runs/" + name, "study.tv_U_steps");
    ASSERT_EQ(tv.size(), 4u);
    EXPECT_GT(tv[1], 0.0);
  }
  EXPECT_EQ(runs.size(), 5u);
  EXPECT_EQ(attribute("reference", "study.max_error_angles_positions"), 0.0);
  EXPECT_EQ(attribute("reference", "integrator.rtol"), 1e-12);

  // rk45: tolerance 1e-5 -> 1e-8 buys at least a factor 10 in every state group.
  for (const std::string group : {"study.max_error_angles_positions", "study.max_error_rates"}) {
    const double loose = attribute("rk45_rtol1e-5", group), tight = attribute("rk45_rtol1e-8", group);
    EXPECT_GT(tight, 0.0) << group;
    EXPECT_GE(loose / tight, 10.0) << group << ": " << loose << " -> " << tight;
  }
  // rk4: order 4 on the closed loop, error / 2^4 when h halves.
  for (const std::string group : {"study.max_error_angles_positions", "study.max_error_rates"}) {
    const double coarse = attribute("rk4_h0.002", group), fine = attribute("rk4_h0.001", group);
    ASSERT_GT(fine, 0.0) << group;
    EXPECT_GT(coarse / fine, 10.0) << group << ": " << coarse << " -> " << fine;
    EXPECT_LT(coarse / fine, 22.0) << group << ": " << coarse << " -> " << fine;
  }
}

TEST_F(IntegratorStudyTest, UnknownIntegratorIsRejected) {
  expect_bad_input("--integrators rk45,rk5", "--integrators 'rk5': unknown integrator");
}

TEST_F(IntegratorStudyTest, NonPositiveToleranceIsRejected) {
  expect_bad_input("--integrators rk45 --rtols 1e-5,0", "--rtols 0: expected a finite tolerance");
  expect_bad_input("--integrators rk45 --rtols -1e-6", "--rtols -1e-06: expected a finite tolerance");
}

TEST_F(IntegratorStudyTest, NonPositiveStepIsRejected) {
  expect_bad_input("--integrators rk4 --rk4-steps 1e-3,0", "--rk4-steps 0: expected a finite step");
}

TEST_F(IntegratorStudyTest, ExistingFileNeedsOverwrite) {
  const std::string args = kScenario + " --integrators rk4 --rk4-steps 1e-3 --no-plots --out " + out_file();
  ASSERT_EQ(run_study(args).exit_code, 0);
  const auto before = fs::last_write_time(out_file());
  const Output again = run_study(args);
  EXPECT_EQ(again.exit_code, 2) << again.text;
  EXPECT_NE(again.text.find("--overwrite"), std::string::npos) << again.text;
  EXPECT_EQ(fs::last_write_time(out_file()), before);
  EXPECT_EQ(run_study(args + " --overwrite").exit_code, 0);
}

}  // namespace
}  // namespace quadsim
