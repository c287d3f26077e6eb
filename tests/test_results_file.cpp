// The HDF5 results file (docs/results_format.md §2): layout, attributes, bitwise round trip, and the
// temporary-file + rename protocol.

#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/output_path.hpp"
#include "quadsim/io/provenance.hpp"
#include "quadsim/io/run_schema.hpp"

#include "quadsim_git_commit.h"
#include "run_comparison.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cerrno>
#include <fstream>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace quadsim {
namespace {

namespace fs = std::filesystem;

Table table(std::vector<std::string> columns, std::vector<std::string> units = {}) {
  Table t;
  t.columns = std::move(columns);
  t.units = std::move(units);
  return t;
}

// Row i, column c of each table is a distinct known function of t_i, so a swapped
// column or a transposed dataset cannot pass the round trip.
void fill(Table& table, const std::vector<double>& t, double offset) {
  for (const double ti : t)
    for (std::size_t c = 0; c < table.cols(); ++c) table.data.push_back(offset + std::sin((c + 1) * ti) + 0.1 * c);
}

RunResult synthetic_run(std::size_t n, bool with_steps) {
  RunResult run;
  for (std::size_t i = 0; i < n; ++i) run.t.push_back(0.01 * static_cast<double>(i));
  run.state = table({"phi", "phi_dot", "theta", "theta_dot", "psi", "psi_dot", "x", "x_dot", "y", "y_dot", "z", "z_dot"},
                    {"rad", "rad/s", "rad", "rad/s", "rad", "rad/s", "m", "m/s", "m", "m/s", "m", "m/s"});
  run.aux_state = table({"phi_f", "phi_f_dot", "theta_f", "theta_f_dot"});
  run.control = table({"U1", "U2", "U3", "U4"}, {"N", "N", "N", "N m"});
  run.surface = table({"S_phi", "S_theta", "S_psi", "S_x", "S_y", "S_z"}, {"rad/s", "rad/s", "rad/s", "m/s", "m/s", "m/s"});
  run.gain = table({"q_phi", "q_theta", "q_psi", "q_x", "q_y", "q_z"});
  run.reference = table({"phi_d", "theta_d", "psi_d", "x_d", "y_d", "z_d"}, {"rad", "rad", "rad", "m", "m", "m"});
  fill(run.state, run.t, 0.0);
  fill(run.aux_state, run.t, 1.0);
  fill(run.control, run.t, 2.0);
  fill(run.surface, run.t, 3.0);
  fill(run.gain, run.t, 4.0);
  fill(run.reference, run.t, 5.0);
  if (with_steps) {
    run.step_control = table(run.control.columns, run.control.units);
    run.step_surface = table(run.surface.columns, run.surface.units);
    for (std::size_t i = 0; i + 1 < 2 * n; ++i) run.step_t.push_back(0.005 * static_cast<double>(i) + 1e-7 * (i % 3));
    fill(run.step_control, run.step_t, 6.0);
    fill(run.step_surface, run.step_t, 7.0);
  }
  run.events = {{0.25, 3, EventKind::kCross}, {0.5, 5, EventKind::kEnterSliding}, {0.75, 0, EventKind::kLeaveSliding}};
  run.status = RunStatus::success(run.t.empty() ? 0.0 : run.t.back());
  run.stats.steps = 101;
  run.stats.rejected_steps = 7;
  run.stats.rhs_evals = 1234;
  run.stats.jacobian_evals = 5;
  run.stats.nonlinear_iterations = 321;
  run.stats.nonlinear_convergence_failures = 2;
  run.stats.root_evals = 4321;
  run.stats.events = 3;
  run.stats.wall_time_s = 0.125;
  return run;
}

using testing::expect_same_recordings;
using testing::expect_same_table;
using testing::same_bits;

class ResultsFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    folder_ = fs::temp_directory_path() /
              ("quadsim_results_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(folder_);
    fs::create_directories(folder_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::permissions(folder_, fs::perms::owner_all, ignored);
    fs::remove_all(folder_, ignored);
  }
  std::vector<std::string> folder_entries() const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(folder_)) names.push_back(entry.path().filename().string());
    return names;
  }
  fs::path path(const std::string& name = "results.h5") const { return folder_ / name; }

  // One run "paper/rk45" with events and steps, committed.
  RunResult write_standard_file() {
    const RunResult run = synthetic_run(101, true);
    ResultsFile file = ResultsFile::create(path(), false);
    file.set_file_attributes(standard_file_attributes("[controller]\nreaching_law = \"nominal\"\n"));
    write_run(file, "rk45", run, {{"integrator", std::string("rk45")}, {"rtol", 1e-6}, {"max_steps", 1000000L},
                                 {"k", std::vector<double>{1.5, 2.5, 3.5}}},
                   true);
    file.commit();
    return run;
  }

  fs::path folder_;
};

TEST_F(ResultsFileTest, RoundTripIsBitwise) {
  const RunResult written = write_standard_file();
  const RunResult read = read_run(path(), "rk45");
  expect_same_recordings(written, read);
  EXPECT_TRUE(read.status.ok());
  EXPECT_EQ(read.status.t_reached, written.status.t_reached);
  EXPECT_EQ(read.stats.steps, written.stats.steps);
  EXPECT_EQ(read.stats.rejected_steps, written.stats.rejected_steps);
  EXPECT_EQ(read.stats.rhs_evals, written.stats.rhs_evals);
  EXPECT_EQ(read.stats.jacobian_evals, written.stats.jacobian_evals);
  EXPECT_EQ(read.stats.nonlinear_iterations, written.stats.nonlinear_iterations);
  EXPECT_EQ(read.stats.nonlinear_convergence_failures, written.stats.nonlinear_convergence_failures);
  EXPECT_EQ(read.stats.root_evals, written.stats.root_evals);
  EXPECT_EQ(read.stats.events, written.stats.events);
  EXPECT_EQ(read.stats.wall_time_s, written.stats.wall_time_s);
}

// An attribute written again replaces the earlier one, whatever its type: in one batch on
// a new group (where no look-up precedes the creates), and in a later batch on a group
// that has attributes.
TEST_F(ResultsFileTest, AttributesWrittenAgainReplaceTheEarlierOnes) {
  {
    ResultsFile file = ResultsFile::create(path(), false);
    file.create_group("/g");
    file.set_attributes("/g", {{"a", 1.0}, {"b", std::string("first")}, {"a", 2.0}, {"c", 7L}});
    file.set_attributes("/g", {{"b", std::string("second")}, {"c", 3.5}, {"d", std::vector<double>{1.0, 2.0}}});
    file.commit();
  }
  const Hdf5Reader reader(path());
  EXPECT_EQ(reader.double_attribute("/g", "a"), 2.0);
  EXPECT_EQ(reader.string_attribute("/g", "b"), "second");
  EXPECT_EQ(reader.double_attribute("/g", "c"), 3.5);
  EXPECT_EQ(reader.double_array_attribute("/g", "d"), (std::vector<double>{1.0, 2.0}));
}

TEST_F(ResultsFileTest, DatasetNamesShapesAndColumnsFollowSpec9) {
  write_standard_file();
  EXPECT_EQ(read_group_members(path(), "/"), std::vector<std::string>{"runs"});
  EXPECT_EQ(read_group_members(path(), "/runs"), std::vector<std::string>{"rk45"});
  const std::string g = "/runs/rk45";
  // With the coordinates of docs/results_format.md §8: each table's column names
  // (NAME_column) and, where it has units, their units (NAME_unit); `event`, the events'
  // row index. (aux_state and gain have no units in this run.)
  EXPECT_EQ(read_group_members(path(), g),
            (std::vector<std::string>{"aux_state", "aux_state_column", "control", "control_column", "control_unit",
                                      "event", "events", "events_column", "events_unit", "gain", "gain_column",
                                      "reference", "reference_column", "reference_unit", "state", "state_column",
                                      "state_unit", "steps", "surface", "surface_column", "surface_unit", "t"}));
  EXPECT_EQ(read_group_members(path(), g + "/steps"),
            (std::vector<std::string>{"control", "control_column", "control_unit", "surface", "surface_column",
                                      "surface_unit", "t"}));

  using Shape = std::vector<std::size_t>;
  EXPECT_EQ(read_dataset_shape(path(), g + "/t"), Shape{101});
  EXPECT_EQ(read_dataset_shape(path(), g + "/state"), (Shape{101, 12}));
  EXPECT_EQ(read_dataset_shape(path(), g + "/aux_state"), (Shape{101, 4}));
  EXPECT_EQ(read_dataset_shape(path(), g + "/control"), (Shape{101, 4}));
  EXPECT_EQ(read_dataset_shape(path(), g + "/surface"), (Shape{101, 6}));
  EXPECT_EQ(read_dataset_shape(path(), g + "/gain"), (Shape{101, 6}));
  EXPECT_EQ(read_dataset_shape(path(), g + "/reference"), (Shape{101, 6}));
  EXPECT_EQ(read_dataset_shape(path(), g + "/events"), (Shape{3, 4}));
  EXPECT_EQ(read_dataset_shape(path(), g + "/steps/t"), Shape{201});
  EXPECT_EQ(read_dataset_shape(path(), g + "/steps/control"), (Shape{201, 4}));
  EXPECT_EQ(read_dataset_shape(path(), g + "/steps/surface"), (Shape{201, 6}));

  EXPECT_EQ(read_string_attribute(path(), g + "/t", "columns"), "t");
  EXPECT_EQ(read_string_attribute(path(), g + "/t", "units"), "s");
  EXPECT_EQ(read_string_attribute(path(), g + "/steps/t", "units"), "s");
  EXPECT_EQ(read_string_attribute(path(), g + "/state", "columns"),
            "phi,phi_dot,theta,theta_dot,psi,psi_dot,x,x_dot,y,y_dot,z,z_dot");
  EXPECT_EQ(read_string_attribute(path(), g + "/state", "units"), "rad,rad/s,rad,rad/s,rad,rad/s,m,m/s,m,m/s,m,m/s");
  EXPECT_EQ(read_string_attribute(path(), g + "/aux_state", "columns"), "phi_f,phi_f_dot,theta_f,theta_f_dot");
  EXPECT_THROW(read_string_attribute(path(), g + "/aux_state", "units"), ResultsFileError);  // none given
  EXPECT_EQ(read_string_attribute(path(), g + "/control", "columns"), "U1,U2,U3,U4");
  EXPECT_EQ(read_string_attribute(path(), g + "/control", "units"), "N,N,N,N m");
  EXPECT_EQ(read_string_attribute(path(), g + "/surface", "columns"), "S_phi,S_theta,S_psi,S_x,S_y,S_z");
  EXPECT_EQ(read_string_attribute(path(), g + "/gain", "columns"), "q_phi,q_theta,q_psi,q_x,q_y,q_z");
  EXPECT_EQ(read_string_attribute(path(), g + "/reference", "columns"), "phi_d,theta_d,psi_d,x_d,y_d,z_d");
  EXPECT_EQ(read_string_attribute(path(), g + "/events", "columns"), "time,channel,kind,projection");
  EXPECT_EQ(read_string_attribute(path(), g + "/events", "kind_codes"), "0=cross,1=enter_sliding,2=leave_sliding,3=enter_second_order,4=leave_second_order");
  EXPECT_EQ(read_string_attribute(path(), g + "/events", "channel_codes"), "0=phi,1=theta,2=psi,3=x,4=y,5=z");
  EXPECT_EQ(read_string_attribute(path(), g + "/steps/control", "columns"), "U1,U2,U3,U4");
}

// docs/results_format.md §8: the rows of every table are labelled by the dimension scale
// t (steps/t under steps/, event for events), its columns by the scale NAME_column
// holding the column names, and their units are the coordinate NAME_unit, named in the
// table's `coordinates` attribute. (Opened with xarray: tests/python/test_xarray.py.)
TEST_F(ResultsFileTest, CoordinatesNameTheRowsTheColumnsAndTheirUnits) {
  const RunResult run = write_standard_file();
  const Hdf5Reader file(path());
  const std::string g = "/runs/rk45";
  for (const std::string scale : {"t", "state_column", "events_column", "event", "steps/t", "steps/control_column"}) {
    EXPECT_EQ(file.string_attribute(g + "/" + scale, "CLASS"), "DIMENSION_SCALE") << scale;
    EXPECT_EQ(file.string_attribute(g + "/" + scale, "NAME"), scale.substr(scale.rfind('/') + 1)) << scale;
  }
  for (const std::string table : {"state", "control", "surface", "reference"}) {
    EXPECT_EQ(file.string_attribute(g + "/" + table, "coordinates"), table + "_unit") << table;
    EXPECT_FALSE(file.has_attribute(g + "/" + table + "_unit", "CLASS")) << table;  // a coordinate, no dimension
  }
  EXPECT_EQ(file.strings(g + "/state_column"), run.state.columns);
  EXPECT_EQ(file.strings(g + "/state_unit"), run.state.units);
  EXPECT_EQ(file.strings(g + "/control_unit"), (std::vector<std::string>{"N", "N", "N", "N m"}));
  EXPECT_EQ(file.strings(g + "/aux_state_column"), run.aux_state.columns);
  EXPECT_FALSE(file.exists(g + "/aux_state_unit"));  // no units given: none written
  EXPECT_FALSE(file.has_attribute(g + "/aux_state", "coordinates"));
  EXPECT_EQ(file.strings(g + "/events_column"), (std::vector<std::string>{"time", "channel", "kind", "projection"}));
  EXPECT_EQ(file.strings(g + "/events_unit"), (std::vector<std::string>{"s", "", "", ""}));
  EXPECT_EQ(file.longs(g + "/event"), (std::vector<long>{0, 1, 2}));
  EXPECT_EQ(file.strings(g + "/steps/surface_column"), run.surface.columns);
  EXPECT_EQ(file.strings(g + "/steps/surface_unit"), run.surface.units);
  EXPECT_EQ(file.string_attribute(g + "/steps/surface", "coordinates"), "surface_unit");
  // The attributes readers had before are all there, with their values.
  EXPECT_EQ(file.string_attribute(g + "/events", "units"), "s,,,");
  EXPECT_EQ(file.string_attribute(g + "/t", "units"), "s");
}

TEST_F(ResultsFileTest, RunAttributesCarryConfigurationStatusAndStatistics) {
  const RunResult run = write_standard_file();
  const std::string g = "/runs/rk45";
  EXPECT_EQ(read_string_attribute(path(), g, "integrator"), "rk45");
  EXPECT_EQ(read_double_attribute(path(), g, "rtol"), 1e-6);
  EXPECT_EQ(read_long_attribute(path(), g, "max_steps"), 1000000L);
  EXPECT_EQ(read_double_array_attribute(path(), g, "k"), (std::vector<double>{1.5, 2.5, 3.5}));
  EXPECT_EQ(read_string_attribute(path(), g, "status"), "ok");
  EXPECT_EQ(read_long_attribute(path(), g, "steps"), run.stats.steps);
  EXPECT_EQ(read_long_attribute(path(), g, "rejected_steps"), run.stats.rejected_steps);
  EXPECT_EQ(read_long_attribute(path(), g, "rhs_evals"), run.stats.rhs_evals);
  EXPECT_EQ(read_long_attribute(path(), g, "jacobian_evals"), run.stats.jacobian_evals);
  EXPECT_EQ(read_long_attribute(path(), g, "nonlinear_iterations"), run.stats.nonlinear_iterations);
  EXPECT_EQ(read_long_attribute(path(), g, "nonlinear_convergence_failures"),
            run.stats.nonlinear_convergence_failures);
  EXPECT_EQ(read_long_attribute(path(), g, "root_evals"), run.stats.root_evals);
  EXPECT_EQ(read_long_attribute(path(), g, "events"), run.stats.events);
  EXPECT_EQ(read_double_attribute(path(), g, "wall_time_s"), run.stats.wall_time_s);
  // Integer attributes are integers in the file (a double is not accepted as one).
  EXPECT_THROW(read_long_attribute(path(), g, "wall_time_s"), ResultsFileError);
  EXPECT_THROW(read_string_attribute(path(), g, "steps"), ResultsFileError);
}

TEST_F(ResultsFileTest, FileAttributesHoldVersionCommitTimeAndConfiguration) {
  write_standard_file();
  EXPECT_EQ(read_string_attribute(path(), "/", "engine_version"), QUADSIM_VERSION);
  EXPECT_EQ(read_string_attribute(path(), "/", "git_commit"), QUADSIM_GIT_COMMIT);
  EXPECT_TRUE(std::regex_match(read_string_attribute(path(), "/", "created_utc"),
                               std::regex(R"(\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}Z)")));
  EXPECT_EQ(read_string_attribute(path(), "/", "configuration"), "[controller]\nreaching_law = \"nominal\"\n");
}

TEST_F(ResultsFileTest, ConfigurationTextAbove64KiBIsStored) {
  std::string config;
  while (config.size() < 200'000) config += "# a long configuration line, UTF-8: \xc3\xa9\xce\xb5\n";
  {
    ResultsFile file = ResultsFile::create(path(), false);
    file.set_file_attributes(standard_file_attributes(config));
    file.commit();
  }
  EXPECT_EQ(read_string_attribute(path(), "/", "configuration"), config);
}

TEST_F(ResultsFileTest, EventsDatasetOnlyWhenRequested) {
  {
    ResultsFile file = ResultsFile::create(path(), false);
    write_run(file, "smooth", synthetic_run(11, false), {}, false);
    RunResult no_events = synthetic_run(11, false);
    no_events.events.clear();
    write_run(file, "event_mode_without_events", no_events, {}, true);
    file.commit();
  }
  EXPECT_EQ(read_group_members(path(), "/runs/smooth"),
            (std::vector<std::string>{"aux_state", "aux_state_column", "control", "control_column", "control_unit",
                                      "gain", "gain_column", "reference", "reference_column", "reference_unit",
                                      "state", "state_column", "state_unit", "surface", "surface_column",
                                      "surface_unit", "t"}));
  EXPECT_EQ(read_dataset_shape(path(), "/runs/event_mode_without_events/events"), (std::vector<std::size_t>{0, 4}));
  EXPECT_EQ(read_string_attribute(path(), "/runs/event_mode_without_events/events", "columns"), "time,channel,kind,projection");
  EXPECT_TRUE(read_run(path(), "event_mode_without_events").events.empty());
}

TEST_F(ResultsFileTest, EmptyRunIsWritten) {
  RunResult failed = synthetic_run(0, false);
  failed.status = {RunStatus::Code::kSolverFailure, 0.0, "CV_TOO_MUCH_WORK at t = 0 s"};
  {
    ResultsFile file = ResultsFile::create(path(), false);
    write_run(file, "failed", failed, {}, true);
    file.commit();
  }
  EXPECT_EQ(read_dataset_shape(path(), "/runs/failed/t"), (std::vector<std::size_t>{0}));
  EXPECT_EQ(read_dataset_shape(path(), "/runs/failed/state"), (std::vector<std::size_t>{0, 12}));
  const RunResult read = read_run(path(), "failed");
  EXPECT_TRUE(read.t.empty());
  EXPECT_EQ(read.state.cols(), 12u);
  EXPECT_EQ(read.state.rows(), 0u);
  EXPECT_EQ(read.status.text(), failed.status.text());
  EXPECT_EQ(read.status.code, failed.status.code);
  EXPECT_EQ(read.status.t_reached, failed.status.t_reached);
  EXPECT_EQ(read_long_attribute(path(), "/runs/failed", "status_code"), 4);
}

TEST_F(ResultsFileTest, RefusesToOverwriteUnlessAsked) {
  write_standard_file();
  try {
    ResultsFile::check_writable(path(), false);
    FAIL() << "an existing file was accepted without overwrite";
  } catch (const ResultsFileError& e) {
    EXPECT_NE(std::string(e.what()).find("exists; pass --overwrite to replace it"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path().string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(ResultsFile::create(path(), false), ResultsFileError);

  ResultsFile::check_writable(path(), true);
  {
    ResultsFile file = ResultsFile::create(path(), true);
    write_run(file, "replacement", synthetic_run(5, false), {});
    file.commit();
  }
  EXPECT_EQ(read_group_members(path(), "/runs"), std::vector<std::string>{"replacement"});
  EXPECT_EQ(folder_entries(), std::vector<std::string>{"results.h5"});  // no probe or temporary left
}

TEST_F(ResultsFileTest, UncommittedFileLeavesNothingBehind) {
  {
    ResultsFile file = ResultsFile::create(path(), false);
    write_run(file, "partial", synthetic_run(50, true), {});
    EXPECT_EQ(file.temporary_path().parent_path(), folder_);
    EXPECT_TRUE(fs::exists(file.temporary_path()));
    EXPECT_FALSE(fs::exists(path()));
  }
  EXPECT_TRUE(folder_entries().empty());
}

TEST_F(ResultsFileTest, UncommittedOverwriteKeepsTheOldFile) {
  write_standard_file();
  {
    ResultsFile file = ResultsFile::create(path(), true);
    write_run(file, "never_committed", synthetic_run(5, false), {});
  }
  EXPECT_EQ(read_group_members(path(), "/runs"), std::vector<std::string>{"rk45"});
  EXPECT_EQ(folder_entries(), std::vector<std::string>{"results.h5"});
}

// A writer killed before its commit leaves its hidden temporary; the next writer of the
// same file removes it, but not a live process's, nor another file's, nor a user's file.
TEST_F(ResultsFileTest, CreateRemovesTemporariesOfDeadWriters) {
  pid_t dead = 0;
  for (pid_t p = 4000000; p > 3000000 && dead == 0; p -= 7919)
    if (::kill(p, 0) != 0 && errno == ESRCH) dead = p;
  ASSERT_NE(dead, 0);
  const std::string d = std::to_string(dead), alive = std::to_string(::getppid());
  const std::vector<std::string> removed = {".results.h5.tmp." + d + ".3", ".results.h5.probe." + d + ".0",
                                            ".results.h5.sweep." + d + ".tmp"};
  const std::vector<std::string> kept = {".results.h5.tmp." + alive + ".3", ".other.h5.tmp." + d + ".1",
                                         ".results.h5.tmp." + d, ".results.h5.backup." + d + ".1",
                                         "results.h5.tmp." + d + ".1"};
  for (const auto& f : removed) std::ofstream(folder_ / f) << "x";
  for (const auto& f : kept) std::ofstream(folder_ / f) << "x";
  {
    ResultsFile file = ResultsFile::create(path(), false);
    file.commit();
  }
  for (const auto& f : removed) EXPECT_FALSE(fs::exists(folder_ / f)) << f;
  for (const auto& f : kept) EXPECT_TRUE(fs::exists(folder_ / f)) << f;
}

TEST_F(ResultsFileTest, MoveTransfersTheTemporaryFile) {
  ResultsFile moved = [&] {
    ResultsFile file = ResultsFile::create(path(), false);
    write_run(file, "a", synthetic_run(3, false), {});
    return file;
  }();
  ResultsFile target = std::move(moved);
  write_run(target, "b", synthetic_run(3, false), {});
  target.commit();
  EXPECT_EQ(read_group_members(path(), "/runs"), (std::vector<std::string>{"a", "b"}));
  EXPECT_THROW(target.commit(), ResultsFileError);
}

TEST_F(ResultsFileTest, MissingFolderIsReportedBeforeWriting) {
  const fs::path missing = folder_ / "no_such_folder" / "results.h5";
  EXPECT_THROW(ResultsFile::check_writable(missing, true), ResultsFileError);
  EXPECT_THROW(ResultsFile::create(missing, true), ResultsFileError);
  EXPECT_THROW(ResultsFile::check_writable(folder_, true), ResultsFileError);  // a directory
}

TEST_F(ResultsFileTest, OnlyARegularFileIsReplaced) {
  fs::create_symlink(folder_ / "absent.h5", path("dangling.h5"));
  ASSERT_EQ(::mkfifo(path("fifo.h5").c_str(), 0600), 0);
  write_standard_file();
  fs::create_symlink(path(), path("link.h5"));
  for (const char* name : {"dangling.h5", "fifo.h5", "link.h5"}) {
    for (const bool overwrite : {false, true}) {
      try {
        ResultsFile::check_writable(path(name), overwrite);
        ADD_FAILURE() << name << " was accepted";
      } catch (const ResultsFileError& e) {
        EXPECT_NE(std::string(e.what()).find("only a regular file is ever replaced"), std::string::npos) << e.what();
      }
    }
  }
  // A link that appears while the file is written is not replaced either.
  ResultsFile file = ResultsFile::create(path("late.h5"), true);
  write_run(file, "a", synthetic_run(3, false), {});
  fs::create_symlink(path(), path("late.h5"));
  EXPECT_THROW(file.commit(), ResultsFileError);
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(path("late.h5"))));
}

// Without overwrite, a file that appears meanwhile is kept (an atomic no-replace rename).
TEST_F(ResultsFileTest, FileAppearingMeanwhileIsKept) {
  ResultsFile file = ResultsFile::create(path(), false);
  write_run(file, "a", synthetic_run(3, false), {});
  std::ofstream(path()) << "someone else's\n";
  EXPECT_THROW(file.commit(), ResultsFileError);
  std::ifstream in(path());
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "someone else's\n");
}

// What a signal handler calls: the temporary of an open file goes, nothing else.
TEST_F(ResultsFileTest, RegisteredTemporariesAreRemovedOnDemand) {
  write_standard_file();
  ResultsFile file = ResultsFile::create(path("open.h5"), false);
  ASSERT_TRUE(fs::exists(file.temporary_path()));
  remove_registered_temporaries();
  EXPECT_EQ(folder_entries(), std::vector<std::string>{"results.h5"});
}

TEST_F(ResultsFileTest, MissingFolderCanBeCheckedForCreation) {
  const fs::path nested = folder_ / "a" / "b" / "results.h5";
  EXPECT_THROW(ResultsFile::check_writable(nested, false), ResultsFileError);
  check_output_file(nested, false, /*create_folders=*/true);
  EXPECT_FALSE(fs::exists(folder_ / "a"));  // checked, not created
  create_output_folders(nested);
  ResultsFile file = ResultsFile::create(nested, false);
  file.commit();
  EXPECT_TRUE(fs::is_regular_file(nested));
  std::ofstream(folder_ / "plain") << "";
  EXPECT_THROW(check_output_file(folder_ / "plain" / "x" / "r.h5", false, true), ResultsFileError);
}

TEST_F(ResultsFileTest, ReadOnlyFolderIsReported) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into read-only folders";
  fs::permissions(folder_, fs::perms::owner_read | fs::perms::owner_exec);
  EXPECT_THROW(ResultsFile::check_writable(path(), false), ResultsFileError);
}

TEST_F(ResultsFileTest, DuplicateRunAndBadTablesAreRejected) {
  ResultsFile file = ResultsFile::create(path(), false);
  write_run(file, "a", synthetic_run(5, false), {});
  EXPECT_THROW(write_run(file, "a", synthetic_run(5, false), {}), ResultsFileError);
  EXPECT_THROW(write_run(file, "x/y", synthetic_run(5, false), {}), ResultsFileError);
  RunResult ragged = synthetic_run(5, false);
  ragged.control.data.pop_back();
  EXPECT_THROW(write_run(file, "ragged", ragged, {}), ResultsFileError);
}

TEST_F(ResultsFileTest, ReadErrorsNameTheCallAndThePath) {
  write_standard_file();
  try {
    read_run(path(), "no_such_run");
    FAIL() << "a missing run was read";
  } catch (const ResultsFileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("H5Gopen2"), std::string::npos) << what;
    EXPECT_NE(what.find(path().string() + ":/runs/no_such_run"), std::string::npos) << what;
  }
  EXPECT_THROW(read_run(folder_ / "absent.h5", "rk45"), ResultsFileError);
}


TEST(ResultsFileColumns, TablesOfNumbersIntegersAndStrings) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("quadsim_columns_" + std::to_string(::getpid()) + ".h5");
  {
    ResultsFile f = ResultsFile::create(path, true);
    f.write_columns("/problems/hires/cvode_bdf",
                    {{"rtol", std::vector<double>{1e-4, 1e-6}},
                     {"rhs_evals", std::vector<long>{120, 4500000000L}},
                     {"status", std::vector<std::string>{"ok", "MAX_STEPS"}}},
                    {{"description", std::string("stiff")}});
    f.write_columns("/problems/hires/rk45", {{"rtol", std::vector<double>{}}}, {});
    EXPECT_THROW(f.write_columns("/problems/hires/rk45", {}, {}), ResultsFileError);
    EXPECT_THROW(f.write_columns("relative", {}, {}), ResultsFileError);
    f.commit();
  }
  EXPECT_EQ(read_group_members(path, "/problems/hires"), (std::vector<std::string>{"cvode_bdf", "rk45"}));
  EXPECT_EQ(read_dataset_shape(path, "/problems/hires/cvode_bdf/rhs_evals"), (std::vector<std::size_t>{2}));
  EXPECT_EQ(read_dataset_shape(path, "/problems/hires/rk45/rtol"), (std::vector<std::size_t>{0}));
  EXPECT_EQ(read_string_attribute(path, "/problems/hires/cvode_bdf", "description"), "stiff");
  std::filesystem::remove(path);
}

// Appendable datasets grow by rows; what was appended in pieces reads back whole, and
// the integer and string columns keep their values.
TEST(ResultsFileAppendable, RowsAppendedInPiecesReadBackWhole) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("quadsim_append_" + std::to_string(::getpid()) + ".h5");
  std::vector<double> all;
  {
    ResultsFile f = ResultsFile::create(path, true);
    f.create_group("/table");
    f.create_appendable("/table/x", ResultsFile::ElementType::kDouble, 3, {{"columns", std::string("a,b,c")}}, 4);
    f.create_appendable("/table/i", ResultsFile::ElementType::kInteger, 0);
    f.create_appendable("/table/s", ResultsFile::ElementType::kString, 0);
    for (int piece = 0; piece < 5; ++piece) {
      std::vector<double> rows;
      for (int r = 0; r < piece + 1; ++r)
        for (int c = 0; c < 3; ++c) rows.push_back(std::sin(1.0 + all.size() + rows.size()));
      f.append("/table/x", rows);
      all.insert(all.end(), rows.begin(), rows.end());
      const std::vector<long> ints = {piece, 10L * piece};
      f.append("/table/i", ints);
      f.append("/table/s", std::vector<std::string>{"run " + std::to_string(piece)});
      f.flush();
    }
    EXPECT_THROW(f.append("/table/x", std::vector<double>{1.0, 2.0}), ResultsFileError);  // not a whole row
    f.commit();
  }
  const Hdf5Reader r(path);
  EXPECT_EQ(r.shape("/table/x"), (std::vector<std::size_t>{15, 3}));
  EXPECT_EQ(r.doubles("/table/x", 2), all);
  EXPECT_EQ(r.longs("/table/i"), (std::vector<long>{0, 0, 1, 10, 2, 20, 3, 30, 4, 40}));
  EXPECT_EQ(r.strings("/table/s"), (std::vector<std::string>{"run 0", "run 1", "run 2", "run 3", "run 4"}));
  EXPECT_EQ(r.string_attribute("/table/x", "columns"), "a,b,c");
  std::filesystem::remove(path);
}

// docs/results_format.md §8: a run's scales are recorded when its writer finishes
// (ResultsFile::finish_group), not only at the commit, and the group's datasets are
// closed then; one appended to afterwards is opened again and keeps its rows.
TEST(ResultsFileDimensionScales, AFinishedGroupHasItsScalesAndReopensForAppends) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("quadsim_finish_group_" + std::to_string(::getpid()) + ".h5");
  const RunResult a = synthetic_run(7, true), b = synthetic_run(4, false);
  {
    ResultsFile f = ResultsFile::create(path, true);
    RunStreamWriter writer(f, "a", true, false);
    writer.begin(a);
    writer.append(a);
    {  // the same process reads the temporary file while it is written
      const Hdf5Reader partial(f.temporary_path());
      EXPECT_FALSE(partial.has_attribute("/runs/a/state", "DIMENSION_LIST"));
      EXPECT_FALSE(partial.has_attribute("/runs/a/t", "REFERENCE_LIST"));
    }
    writer.finish(a, {});
    {
      const Hdf5Reader partial(f.temporary_path());
      for (const std::string dataset : {"state", "state_unit", "gain", "steps/control", "steps/surface_unit"})
        EXPECT_TRUE(partial.has_attribute("/runs/a/" + dataset, "DIMENSION_LIST")) << dataset;
      for (const std::string scale : {"t", "state_column", "steps/t", "steps/surface_column"})
        EXPECT_TRUE(partial.has_attribute("/runs/a/" + scale, "REFERENCE_LIST")) << scale;
    }
    write_run(f, "b", b, {});
    f.create_group("/g");
    f.create_appendable("/g/i", ResultsFile::ElementType::kInteger, 0);
    f.create_appendable("/g/y", ResultsFile::ElementType::kDouble, 0);
    f.make_dimension_scale("/g/i");
    f.attach_dimension_scales("/g/y", {"/g/i"});
    f.append("/g/i", std::vector<long>{0, 1});
    f.append("/g/y", std::vector<double>{0.5, 1.5});
    f.finish_group("/g");
    f.append("/g/i", std::vector<long>{2});  // opened again
    f.append("/g/y", std::vector<double>{2.5});
    f.commit();
  }
  const Hdf5Reader r(path);
  EXPECT_EQ(r.longs("/g/i"), (std::vector<long>{0, 1, 2}));
  EXPECT_EQ(r.doubles("/g/y", 1), (std::vector<double>{0.5, 1.5, 2.5}));
  EXPECT_TRUE(r.has_attribute("/g/y", "DIMENSION_LIST"));
  EXPECT_TRUE(r.has_attribute("/g/i", "REFERENCE_LIST"));
  EXPECT_TRUE(r.has_attribute("/runs/b/control", "DIMENSION_LIST"));
  EXPECT_TRUE(r.has_attribute("/runs/b/t", "REFERENCE_LIST"));
  const RunResult a_read = read_run(path, "a"), b_read = read_run(path, "b");
  EXPECT_EQ(a_read.state.data, a.state.data);
  EXPECT_EQ(a_read.step_surface.data, a.step_surface.data);
  EXPECT_EQ(b_read.t, b.t);
  EXPECT_EQ(b_read.reference.data, b.reference.data);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace quadsim
