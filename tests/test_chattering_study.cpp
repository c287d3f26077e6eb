// chattering_study as a user runs it (docs/model.md §16): the --quick grid's file structure
// and a few numbers that follow from the engine's other tests, results independent of the
// number of threads, and Levant's accuracy orders from --accuracy-orders --quick.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/tests/run_binary.hpp"

namespace quadsim {
namespace {

namespace fs = std::filesystem;
using testing::run_binary;

class ChatteringStudyTest : public quadsim::testing::TempFolderTest {};

std::size_t row_of(const std::vector<std::string>& cells, const std::string& name) {
  const auto it = std::find(cells.begin(), cells.end(), name);
  EXPECT_NE(it, cells.end()) << name;
  return static_cast<std::size_t>(it - cells.begin());
}

TEST_F(ChatteringStudyTest, QuickGridStructureAndNumbers) {
  const fs::path one = dir_ / "one.h5", two = dir_ / "two.h5";
  const auto o = run_binary("chattering_study", "--quick --no-plots --threads 2 --out " + two.string());
  ASSERT_EQ(o.exit_code, 0) << o.text;
  // The Markdown table (stdout) and the progress lines (stderr).
  EXPECT_NE(o.text.find("| reaching law | treatment | integrator | status |"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("| nominal | sampled_1kHz | rk45 | ok |"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("[ 20/20] cell"), std::string::npos) << o.text;

  const Hdf5Reader f(two);
  EXPECT_EQ(f.string_attribute("/", "program"), "chattering_study");
  EXPECT_EQ(f.string_attribute("/", "study.laws"), "nominal,super_twisting");
  EXPECT_EQ(f.string_attribute("/", "study.treatments"), "sign,sign_event,tanh_1e-2,sampled_1kHz,sampled_implicit_1kHz");
  EXPECT_EQ(f.string_attribute("/", "study.integrators"), "rk45,rk4_h1e-3");
  const std::vector<std::string> cells = f.strings("/summary/cell");
  ASSERT_EQ(cells.size(), 20u);
  EXPECT_EQ(cells.front(), "nominal/sign/rk45");
  EXPECT_EQ(f.shape("/summary/tv_U_steps"), (std::vector<std::size_t>{20, 4}));
  EXPECT_EQ(f.shape("/summary/S_amplitude"), (std::vector<std::size_t>{20, 6}));
  EXPECT_EQ(f.strings("/references/name").size(), 8u);
  EXPECT_TRUE(f.exists("/zoom/nominal/sampled_1kHz/rk45/control"));

  const std::vector<long> codes = f.longs("/summary/status_code"), samples = f.longs("/summary/samples"),
                          steps = f.longs("/summary/steps");
  const std::vector<double> error = f.doubles("/summary/error_angles_positions", 1);
  const std::vector<double> tv_grid = f.doubles("/summary/tv_U_grid", 2), tv_steps = f.doubles("/summary/tv_U_steps", 2);
  const std::vector<double> amplitude = f.doubles("/summary/S_amplitude", 2);
  // The ideal sign inside an adaptive method's RHS exhausts the quick 20000-step budget.
  const std::size_t sign = row_of(cells, "nominal/sign/rk45");
  EXPECT_EQ(codes[sign], 1) << "MAX_STEPS";
  EXPECT_EQ(steps[sign], 20000);
  EXPECT_TRUE(std::isnan(error[sign]));
  // Super-twisting in event mode, carried through its second-order sliding sets
  // (docs/event_mode.md §10): ok, with the TV U1 of the sampled implicit scheme within 1.5x.
  const std::size_t st_event = row_of(cells, "super_twisting/sign_event/rk45");
  EXPECT_EQ(codes[st_event], 0);
  // The sampled controller: floor(4 s * 1 kHz) + 1 samples; the output grid sees a small
  // part of the chattering the accepted steps see; sign keeps S_z within O(T) = 4e-3
  // (docs/model.md §16.3: max abs S_z = 4.0e-3 at 1 kHz), super-twisting within O(T^2).
  const std::size_t sampled = row_of(cells, "nominal/sampled_1kHz/rk45");
  EXPECT_EQ(codes[sampled], 0);
  EXPECT_EQ(samples[sampled], 4001);
  EXPECT_LT(tv_grid[sampled * 4 + 1], 0.2 * tv_steps[sampled * 4 + 1]);  // U2: 42 against 360 N/s
  EXPECT_NEAR(amplitude[sampled * 6 + 5], 4e-3, 1e-3);
  const std::size_t twisting = row_of(cells, "super_twisting/sampled_1kHz/rk45");
  EXPECT_LT(amplitude[twisting * 6 + 5], 1e-4);
  EXPECT_LT(tv_steps[twisting * 4 + 0], 0.01 * tv_steps[sampled * 4 + 0]);
  // The implicit sign at 1 kHz (docs/model.md §15.5): the input as calm as event mode's
  // (TV U1 1.36 against 721 N/s explicit on 20 s; here 4 s), S_z within T sup|d| = 2e-3.
  const std::size_t implicit = row_of(cells, "nominal/sampled_implicit_1kHz/rk45");
  EXPECT_EQ(codes[implicit], 0);
  EXPECT_EQ(samples[implicit], 4001);
  EXPECT_LT(tv_steps[implicit * 4 + 0], 0.02 * tv_steps[sampled * 4 + 0]);
  EXPECT_LT(amplitude[implicit * 6 + 5], 0.6 * amplitude[sampled * 6 + 5]);
  const std::size_t implicit_twisting = row_of(cells, "super_twisting/sampled_implicit_1kHz/rk45");
  EXPECT_EQ(codes[implicit_twisting], 0);
  EXPECT_LT(amplitude[implicit_twisting * 6 + 5], amplitude[twisting * 6 + 5]);
  // Its TV U1 within 1.5x of the continuous-time value, event mode's (0.705-0.743 against
  // 0.741 N/s on 20 s); event mode within 1e-3 of its reference (rk45 at rtol 1e-8) and S on
  // the sets within 1e-9.
  RecordProperty("tv_U1_super_twisting_event", std::to_string(tv_steps[st_event * 4]));
  RecordProperty("tv_U1_super_twisting_implicit_1kHz", std::to_string(tv_steps[implicit_twisting * 4]));
  EXPECT_LT(tv_steps[implicit_twisting * 4], 1.5 * tv_steps[st_event * 4]);
  EXPECT_GT(tv_steps[implicit_twisting * 4], tv_steps[st_event * 4] / 1.5);
  EXPECT_LT(error[st_event], 1e-3);
  EXPECT_LT(amplitude[st_event * 6 + 5], 1e-9);
  // A smooth law with rk45 at rtol 1e-6 against its cvode_bdf reference at 1e-12: the
  // accuracy of docs/model.md §11 (~1e-5 at rtol 1e-6).
  const std::size_t smooth = row_of(cells, "nominal/tanh_1e-2/rk45");
  EXPECT_EQ(codes[smooth], 0);
  EXPECT_LT(error[smooth], 1e-4);
  EXPECT_GT(error[smooth], 1e-9);
  for (std::size_t i = 0; i < cells.size(); ++i) EXPECT_EQ(samples[i] > 0, cells[i].find("sampled") != std::string::npos);

  // One thread gives the same results (the wall times apart).
  ASSERT_EQ(run_binary("chattering_study", "--quick --no-plots --threads 1 --out " + one.string()).exit_code, 0);
  const Hdf5Reader g(one);
  EXPECT_EQ(g.strings("/summary/cell"), cells);
  EXPECT_EQ(g.longs("/summary/steps"), steps);
  EXPECT_EQ(g.longs("/summary/rhs_evals"), f.longs("/summary/rhs_evals"));
  EXPECT_EQ(g.strings("/summary/status"), f.strings("/summary/status"));
  const std::vector<double> tv_one = g.doubles("/summary/tv_U_steps", 2), err_one = g.doubles("/summary/error_angles_positions", 1);
  for (std::size_t i = 0; i < tv_one.size(); ++i)
    EXPECT_TRUE(tv_one[i] == tv_steps[i] || (std::isnan(tv_one[i]) && std::isnan(tv_steps[i]))) << i;
  for (std::size_t i = 0; i < err_one.size(); ++i)
    EXPECT_TRUE(err_one[i] == error[i] || (std::isnan(err_one[i]) && std::isnan(error[i]))) << i;
}

// Levant (1993): under sampling with period tau the sign law keeps S within O(tau), super-
// twisting S within O(tau^2) and S_dot within O(tau). --quick fits the three longest
// periods of real 20 s runs.
TEST_F(ChatteringStudyTest, AccuracyOrdersMatchLevant) {
  const fs::path out = dir_ / "orders.h5";
  const auto o = run_binary("chattering_study", "--accuracy-orders --quick --no-plots --out " + out.string());
  ASSERT_EQ(o.exit_code, 0) << o.text;
  EXPECT_NE(o.text.find("| super_twisting | max abs S_z |"), std::string::npos) << o.text;
  const Hdf5Reader f(out);
  EXPECT_EQ(f.doubles("/accuracy_orders/nominal/tau", 1), (std::vector<double>{1e-2, 3e-3, 1e-3}));
  const auto order = [&](const std::string& law, const std::string& what) {
    const double v = f.double_attribute("/accuracy_orders/" + law, "order_" + what);
    RecordProperty(law + "_" + what, std::to_string(v));
    return v;
  };
  EXPECT_NEAR(order("nominal", "S_z"), 1.0, 0.25);
  EXPECT_NEAR(order("nominal", "S_psi"), 1.0, 0.25);
  EXPECT_NEAR(order("super_twisting", "S_z"), 2.0, 0.25);
  EXPECT_NEAR(order("super_twisting", "S_psi"), 2.0, 0.25);
  EXPECT_NEAR(order("super_twisting", "S_z_dot"), 1.0, 0.25);
  EXPECT_NEAR(order("super_twisting", "S_psi_dot"), 1.0, 0.25);
  EXPECT_EQ(f.double_attribute("/accuracy_orders/super_twisting", "theory_S"), 2.0);
  // The implicit schemes (docs/model.md §15.5): the first-order law keeps S within T sup|d|
  // (order 1, half the explicit amplitude) and S_dot falls with tau instead of staying at
  // 2 q0; super-twisting keeps its orders 2 and 1.
  EXPECT_NEAR(order("nominal_implicit", "S_z"), 1.0, 0.25);
  EXPECT_NEAR(order("nominal_implicit", "S_z_dot"), 1.0, 0.25);
  EXPECT_NEAR(order("super_twisting_implicit", "S_z"), 2.0, 0.25);
  EXPECT_NEAR(order("super_twisting_implicit", "S_z_dot"), 1.0, 0.25);
  EXPECT_EQ(f.string_attribute("/accuracy_orders/nominal_implicit", "discretization"), "implicit");
  // Super-twisting's sampled schemes converge to its event-mode run (docs/event_mode.md §10):
  // the largest position difference falls with tau (1.28e-2, 8.0e-3, 3.4e-3 m explicit).
  for (const std::string law : {"super_twisting", "super_twisting_implicit"}) {
    const std::vector<double> d = f.doubles("/accuracy_orders/" + law + "/distance_to_event", 1);
    ASSERT_EQ(d.size(), 3u) << law;
    EXPECT_GT(d[0], d[1]) << law;
    EXPECT_GT(d[1], d[2]) << law;
    EXPECT_LT(d[2], 5e-3) << law;
    EXPECT_GT(order(law, "distance_to_event"), 0.4) << law;
  }
  EXPECT_FALSE(f.exists("/accuracy_orders/nominal/distance_to_event"));
}

TEST_F(ChatteringStudyTest, BadInputWritesNothing) {
  for (const std::string args : {"--laws nope", "--treatments sat_1e-4", "--integrators rk5", "--threads 0",
                                 "--set controller.epsilon=-1"}) {
    const auto o = run_binary("chattering_study", args + " --quick --no-plots --out " + (dir_ / "c.h5").string());
    EXPECT_EQ(o.exit_code, 2) << args << ": " << o.text;
    EXPECT_TRUE(fs::is_empty(dir_)) << args;
  }
}

}  // namespace
}  // namespace quadsim
