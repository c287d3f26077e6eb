// The sweep binary (docs/sweeps.md): bad specifications, determinism across thread
// counts, crash safety and --resume, SIGINT / SIGTERM, kept trajectories, the CSV, and
// the rows against runs made by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "quadsim/analysis/metrics.hpp"
#include "quadsim/engine/envelope.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/config/sweep.hpp"
#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/run_schema.hpp"
#include "quadsim/io/summary_table.hpp"
#include "run_binary.hpp"
#include "sweep_test_support.hpp"

namespace quadsim::testing {
namespace {

namespace fs = std::filesystem;

class SweepTest : public TempFolderTest {
 protected:
  fs::path spec(const std::string& text, const std::string& name = "spec.toml") {
    const fs::path p = dir_ / name;
    write_text(p, text);
    return p;
  }
  ProgramOutput sweep(const std::string& args) { return run_binary("sweep", args); }
};

// ---- bad specifications: exit 2, one line, no file -----------------------------------

TEST_F(SweepTest, BadSpecificationsExitTwoWithOneLineAndNoFile) {
  struct Case {
    const char* what;
    std::string spec;
    const char* message;
  };
  const std::string base = "[scenario]\nt_final = 1.0\n";
  const Case cases[] = {
      {"unknown key in an axis", base + "[sweep]\n[sweep.grid]\n\"vehicle.mass\" = [0.4, 0.5]\n",
       "unknown key 'vehicle.mass' (did you mean 'vehicle.m'?)"},
      {"unknown key of [sweep]", base + "[sweep]\nsample = 3\n", "unknown key 'sweep.sample' (did you mean 'sweep.samples'?)"},
      {"unknown configuration key", "[scenario]\nt_finale = 1.0\n[sweep]\n", "unknown key 'scenario.t_finale'"},
      {"empty axis", base + "[sweep]\n[sweep.grid]\n\"vehicle.m\" = []\n", "sweep.grid.vehicle.m: an empty list"},
      {"zero count", base + "[sweep]\nsamples = 0\n", "sweep.samples = 0: expected an integer from 1 to 2147483647"},
      {"negative count", base + "[sweep]\nsamples = -4\n", "sweep.samples = -4: expected an integer from 1 to 2147483647"},
      {"count beyond the limit", base + "[sweep]\nsamples = 1000000000000\n",
       "sweep.samples = 1000000000000: expected an integer from 1 to 2147483647"},
      {"enumeration drawn at random",
       base + "[sweep]\n[sweep.random]\n\"controller.switching\" = { distribution = \"uniform\", low = 0, high = 1 }\n",
       "an enumeration cannot be drawn"},
      {"whole array drawn at random",
       base + "[sweep]\n[sweep.random]\n\"controller.c\" = { distribution = \"relative\", spread = 0.1 }\n",
       "drawn one element at a time"},
      {"normal for a mass", base + "[sweep]\nsamples = 3\n[sweep.random]\n\"vehicle.m\" = { distribution = \"normal\", mean = 0.486, std = 0.05 }\n",
       "but vehicle.m expects a number > 0"},
      {"negative mass drawn",
       base + "[sweep]\nsamples = 3\n[sweep.random]\n\"vehicle.m\" = { distribution = \"uniform\", low = -0.1, high = 0.5 }\n",
       "draws can reach -0.1 but vehicle.m expects a number > 0"},
      {"negative mass in a grid", base + "[sweep]\n[sweep.grid]\n\"vehicle.m\" = [0.5, -0.4]\n",
       "vehicle.m = -0.4: expected a finite number > 0"},
      {"draw failing the scenario's validation",
       base + "[sweep]\nsamples = 50\n[sweep.random]\n\"controller.tilt_max_deg\" = { distribution = \"uniform\", low = 30, high = 100 }\n",
       ": expected < 90"},
      {"unknown distribution",
       base + "[sweep]\n[sweep.random]\n\"vehicle.m\" = { distribution = \"gaussian\", mean = 0.5, std = 0.01 }\n",
       "unknown; valid: uniform, normal, relative"},
      {"missing parameter", base + "[sweep]\n[sweep.random]\n\"vehicle.m\" = { distribution = \"uniform\", low = 0.4 }\n",
       "the uniform distribution needs 'high'"},
      {"element out of range", base + "[sweep]\n[sweep.grid]\n\"controller.c[6]\" = [1.0]\n",
       "controller.c has 6 elements, indices 0..5"},
      {"key swept twice",
       base + "[sweep]\n[sweep.grid]\n\"controller.c\" = [[1.0, 1.0, 1.0, 1.0, 1.0, 1.0]]\n[sweep.random]\n"
              "\"controller.c[2]\" = { distribution = \"relative\", spread = 0.1 }\n",
       "is swept by two axes"},
      {"trajectory index out of range", base + "[sweep]\nsamples = 2\nsave_trajectories = [0, 2]\n",
       "run index 2 is outside [0, 1]"},
      {"no [sweep] table", base, "no [sweep] table"},
      {"TOML syntax", base + "[sweep\n", "TOML syntax error"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const fs::path out = dir_ / "out.h5";
    const ProgramOutput o = sweep(spec(c.spec).string() + " --out " + out.string());
    EXPECT_EQ(o.exit_code, 2) << o.text;
    EXPECT_EQ(std::count(o.text.begin(), o.text.end(), '\n'), 1) << o.text;
    EXPECT_EQ(o.text.rfind("sweep: ", 0), 0u) << o.text;
    EXPECT_NE(o.text.find(c.message), std::string::npos) << o.text;
    EXPECT_FALSE(fs::exists(out));
    for (const auto& entry : fs::directory_iterator(dir_))
      EXPECT_EQ(entry.path().extension(), ".toml") << "left behind: " << entry.path();
  }
}

// A --set of a key an axis sets (the axis would win in every run, the --set changing
// nothing without a word) is refused, naming both; a --set of another element is not.
TEST_F(SweepTest, ASetOfASweptKeyIsRefused) {
  const fs::path s = spec(sweep_spec(1, 0.5));
  const std::string out = " --out " + (dir_ / "o.h5").string() + " -q";
  for (const auto& [set, axis] : std::vector<std::pair<std::string, std::string>>{
           {"controller.c[3]=3", "sweep.random.controller.c[3]"},
           {"uncertainty.mass_scale=1.1", "sweep.random.uncertainty.mass_scale"},
           {"scenario.disturbance_amplitude=1", "sweep.grid.scenario.disturbance_amplitude"},
           {"controller.reaching_law=nominal", "sweep.variants"}}) {
    SCOPED_TRACE(set);
    const ProgramOutput o = sweep(s.string() + " --set " + set + out);
    EXPECT_EQ(o.exit_code, 2) << o.text;
    EXPECT_NE(o.text.find("is also set by the sweep's axis " + axis + ", which wins in every run"), std::string::npos)
        << o.text;
  }
  EXPECT_FALSE(fs::exists(dir_ / "o.h5"));
  const ProgramOutput other = sweep(s.string() + " --set controller.c[2]=3" + out);
  EXPECT_EQ(other.exit_code, 0) << other.text;
}

TEST_F(SweepTest, ExistingFileNeedsResumeOrOverwrite) {
  const fs::path s = spec(sweep_spec(1, 0.5));
  const fs::path out = dir_ / "out.h5";
  ASSERT_EQ(sweep(s.string() + " --out " + out.string() + " -q").exit_code, 0);
  const auto before = fs::last_write_time(out);
  ProgramOutput o = sweep(s.string() + " --out " + out.string());
  EXPECT_EQ(o.exit_code, 2) << o.text;
  EXPECT_NE(o.text.find("pass --resume to continue its sweep or --overwrite"), std::string::npos) << o.text;
  // Another specification cannot be resumed into it, and the file stays as it was.
  const fs::path other = spec(sweep_spec(2, 0.5), "other.toml");
  o = sweep(other.string() + " --out " + out.string() + " --resume");
  EXPECT_EQ(o.exit_code, 2) << o.text;
  EXPECT_NE(o.text.find("holds another sweep"), std::string::npos) << o.text;
  EXPECT_EQ(fs::last_write_time(out), before);
  // Resuming a complete sweep does nothing.
  o = sweep(s.string() + " --out " + out.string() + " --resume");
  EXPECT_EQ(o.exit_code, 0) << o.text;
  EXPECT_NE(o.text.find("is complete"), std::string::npos) << o.text;
}

// ---- determinism ----------------------------------------------------------------------

TEST_F(SweepTest, OneAndTwoThreadsGiveTheSameTable) {
  const fs::path s = spec(sweep_spec(4, 2.0));
  const fs::path one = dir_ / "one.h5", two = dir_ / "two.h5";
  ASSERT_EQ(sweep(s.string() + " --out " + one.string() + " --threads 1 -q").exit_code, 0);
  ASSERT_EQ(sweep(s.string() + " --out " + two.string() + " --threads 2 -q").exit_code, 0);
  expect_same_table(one, two);
  const SummaryTableReader t(one);
  EXPECT_EQ(t.rows(), 36u);
  const auto index = t.numbers("index");
  for (std::size_t r = 0; r < index.size(); ++r) EXPECT_EQ(index[r], static_cast<double>(r));  // stored by index
  EXPECT_EQ(read_string_attribute(one, "/", "sweep.state"), "complete");
  EXPECT_EQ(read_string_attribute(one, "/", "program"), "sweep");
}

// ---- crash safety and --resume ----------------------------------------------------------

// A sweep killed with SIGKILL at several moments (at start-up, before the file exists,
// and with more and more rows) keeps a file that opens, whose rows are exactly rows of
// the uninterrupted sweep; --resume then ends with the same table.
TEST_F(SweepTest, KilledSweepKeepsItsRowsAndResumes) {
  // Runs long enough (40 s simulated, about 10 ms of CPU each) that rows reach the file in
  // many flushes (every 0.2 s) before the sweep ends, even on a fast machine: killed at
  // 120 rows, it is still short of 270. (12 s runs were enough until the metrics became
  // cheap: a whole 270-run sweep then took 0.37 s on 2 cores.)
  const fs::path s = spec(sweep_spec(30, 40.0));
  const fs::path ref = dir_ / "ref.h5", out = dir_ / "killed.h5";
  ASSERT_EQ(sweep(s.string() + " --out " + ref.string() + " -q").exit_code, 0);
  const SummaryTableReader reference(ref);
  const auto ref_index = reference.numbers("index");
  const auto ref_rms = reference.numbers("rms_position_error");
  const auto ref_status = reference.strings("status");
  ASSERT_EQ(reference.rows(), 270u);

  const std::vector<std::string> args = {s.string(), "--out", out.string(), "--resume", "-q"};
  std::size_t last_rows = 0;
  for (std::size_t kill_at : {std::size_t{0}, std::size_t{15}, std::size_t{60}, std::size_t{120}}) {
    SCOPED_TRACE("killed at " + std::to_string(kill_at) + " rows");
    const pid_t pid = spawn_sweep(args, dir_ / "log.txt");
    if (kill_at == 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
    else
      wait_for_rows(out, std::max(kill_at, last_rows + 5), pid);
    ::kill(pid, SIGKILL);
    EXPECT_EQ(wait_for(pid), 128 + SIGKILL);
    if (!fs::exists(out)) continue;
    const SummaryTableReader partial(out);  // it opens
    const auto index = partial.numbers("index");
    const auto rms = partial.numbers("rms_position_error");
    const auto status = partial.strings("status");
    EXPECT_GE(index.size(), last_rows);
    EXPECT_EQ(std::set<double>(index.begin(), index.end()).size(), index.size()) << "an index twice";
    for (std::size_t r = 0; r < index.size(); ++r) {
      const auto i = static_cast<std::size_t>(index[r]);
      ASSERT_LT(i, ref_index.size());
      EXPECT_TRUE(same_number(rms[r], ref_rms[i])) << "run " << i;
      EXPECT_EQ(status[r], ref_status[i]) << "run " << i;
    }
    last_rows = index.size();
  }
  EXPECT_GT(last_rows, 0u);
  EXPECT_LT(last_rows, 270u);
  const ProgramOutput o = sweep(s.string() + " --out " + out.string() + " --resume");
  ASSERT_EQ(o.exit_code, 0) << o.text;
  EXPECT_NE(o.text.find(fmt::format("({} in this session", 270 - last_rows)), std::string::npos) << o.text;
  expect_same_table(ref, out);
  // Nothing left behind by the killed writers (a temporary of one killed while creating
  // the file is removed by the next).
  for (const auto& entry : fs::directory_iterator(dir_))
    EXPECT_EQ(entry.path().filename().string().find(".killed.h5."), std::string::npos) << entry.path();
}

// The kept trajectories are the runs that made the rows: written beside the file with
// their rows (so that a sweep killed with SIGKILL keeps them), copied into the final
// file, and never integrated again: each kept run's wall time is its row's. Killed and
// resumed, the file holds the trajectories of an uninterrupted sweep, dataset by dataset.
TEST_F(SweepTest, KeptTrajectoriesAreTheRowsRunsAndSurviveAKill) {
  const fs::path s = spec(sweep_spec(6, 40.0, "save_trajectories = \"all\""));
  const fs::path ref = dir_ / "ref.h5", out = dir_ / "kept.h5";
  ASSERT_EQ(sweep(s.string() + " --out " + ref.string() + " -q").exit_code, 0);
  const SummaryTableReader reference(ref);
  ASSERT_EQ(reference.rows(), 54u);
  const auto wall = reference.numbers("integration_wall_time_s");
  for (std::size_t i = 0; i < reference.rows(); i += 17) {
    const std::string group = "/runs/run_" + fmt::format("{:02d}", i);
    EXPECT_EQ(read_double_attribute(ref, group, "wall_time_s"), wall[i]) << group << ": integrated again";
  }
  EXPECT_FALSE(fs::exists(dir_ / ".ref.h5.kept")) << "the kept files are removed with the final commit";

  const pid_t pid = spawn_sweep({s.string(), "--out", out.string(), "-q"}, dir_ / "log.txt");
  wait_for_rows(out, 15, pid);
  ::kill(pid, SIGKILL);
  EXPECT_EQ(wait_for(pid), 128 + SIGKILL);
  const SummaryTableReader partial(out);
  ASSERT_LT(partial.rows(), 54u) << "the sweep ended before it was killed";
  for (const double i : partial.numbers("index"))  // every row in the file has its run on disk
    EXPECT_TRUE(fs::exists(dir_ / ".kept.h5.kept" / fmt::format("run_{:02d}.h5", static_cast<long>(i)))) << i;
  const ProgramOutput o = sweep(s.string() + " --out " + out.string() + " --resume");
  ASSERT_EQ(o.exit_code, 0) << o.text;
  EXPECT_EQ(o.text.find("integrated again"), std::string::npos) << o.text;
  EXPECT_NE(o.text.find("/runs: 54 trajectories"), std::string::npos) << o.text;
  expect_same_table(ref, out);
  for (const std::size_t i : {std::size_t{0}, std::size_t{29}, std::size_t{53}}) {
    const std::string name = fmt::format("run_{:02d}", i);
    const RunResult a = read_run(ref, name), b = read_run(out, name);
    EXPECT_EQ(a.t, b.t) << name;
    EXPECT_EQ(a.state.data, b.state.data) << name;
    EXPECT_EQ(a.control.data, b.control.data) << name;
    EXPECT_EQ(a.stats.steps, b.stats.steps) << name;
  }
}

// The paper reproduction as a study specification (experiments/configs/paper_study.toml)
// through the sweep: on 1 and 2 threads the same table, whose metric columns are
// paper_reproduction's run attributes value for value, and whose kept runs are its runs
// (the same datasets); killed with SIGKILL and resumed, the same table again.
TEST_F(SweepTest, ThePaperStudySpecificationIsThePaperReproduction) {
  const fs::path study = fs::path(QUADSIM_SOURCE_DIR) / "experiments/configs/paper_study.toml";
  const fs::path paper = dir_ / "paper.h5", one = dir_ / "one.h5", two = dir_ / "two.h5";
  const std::string shorter = " --set scenario.t_final=4";
  ASSERT_EQ(run_binary("paper_reproduction", shorter + " --no-plots --out " + paper.string()).exit_code, 0);
  ASSERT_EQ(sweep(study.string() + shorter + " --threads 1 -q --out " + one.string()).exit_code, 0);
  ASSERT_EQ(sweep(study.string() + shorter + " --threads 2 -q --out " + two.string()).exit_code, 0);
  expect_same_table(one, two);
  const SummaryTableReader table(one);
  const auto variant = table.strings("variant");
  ASSERT_EQ(variant, (std::vector<std::string>{"nominal", "adaptive", "adaptive_offset", "adaptive_integral",
                                               "nominal_sign_event"}));
  int compared = 0;
  for (std::size_t r = 0; r < variant.size(); ++r) {
    const std::string group = "/runs/" + variant[r];
    for (const std::string& column : table.column_names()) {
      if (!Hdf5Reader(paper).has_attribute(group, "metrics." + column)) continue;
      EXPECT_TRUE(same_number(table.numbers(column)[r], read_double_attribute(paper, group, "metrics." + column)))
          << variant[r] << " " << column;
      ++compared;
    }
    EXPECT_EQ(table.numbers("steps")[r], static_cast<double>(read_long_attribute(paper, group, "steps"))) << variant[r];
    const RunResult kept = read_run(one, fmt::format("run_{}", r)), theirs = read_run(paper, variant[r]);
    EXPECT_EQ(kept.t, theirs.t) << variant[r];
    EXPECT_EQ(kept.state.data, theirs.state.data) << variant[r];
    EXPECT_EQ(kept.control.data, theirs.control.data) << variant[r];
  }
  EXPECT_GE(compared, 5 * 20);

  // Long runs (100 s), so that the sweep is killed with rows still to come.
  const std::string longer = " --set scenario.t_final=100";
  const fs::path ref = dir_ / "ref.h5", killed = dir_ / "killed.h5";
  ASSERT_EQ(sweep(study.string() + longer + " --threads 1 -q --out " + ref.string()).exit_code, 0);
  const pid_t pid = spawn_sweep({study.string(), "--set", "scenario.t_final=100", "--threads", "1", "--out",
                                 killed.string(), "-q"},
                                dir_ / "log.txt");
  wait_for_rows(killed, 1, pid);
  ::kill(pid, SIGKILL);
  EXPECT_EQ(wait_for(pid), 128 + SIGKILL);
  EXPECT_LT(rows_in(killed), 5u) << "the sweep ended before it was killed";
  ASSERT_EQ(sweep(study.string() + longer + " --threads 2 --resume -q --out " + killed.string()).exit_code, 0);
  expect_same_table(ref, killed);
  EXPECT_EQ(read_run(ref, "run_4").state.data, read_run(killed, "run_4").state.data);
}

TEST_F(SweepTest, SigintSigtermAndSighupStopAfterFlushing) {
  // Runs long enough that the sweep is still running when the signal comes, even on a
  // fast machine (as in KilledSweepKeepsItsRowsAndResumes).
  const fs::path s = spec(sweep_spec(30, 40.0));
  const fs::path out = dir_ / "out.h5", ref = dir_ / "ref.h5";
  const std::vector<std::string> args = {s.string(), "--out", out.string(), "--resume"};
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) {
    const char* name = signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "SIGHUP";
    SCOPED_TRACE(name);
    const std::size_t before = rows_in(out);
    const pid_t pid = spawn_sweep(args, dir_ / "log.txt");
    wait_for_rows(out, before + 15, pid);
    ::kill(pid, signal);
    EXPECT_EQ(wait_for(pid), 128 + signal);
    std::ifstream log(dir_ / "log.txt");
    const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find(std::string("stopped by ") + name), std::string::npos) << text;
    EXPECT_NE(text.find("--resume"), std::string::npos) << text;
    // Closed cleanly: an ordinary (non-SWMR) open works, and every row counted is there.
    const Hdf5Reader plain(out);
    EXPECT_GE(plain.longs("/sweep/index").size(), before + 15);
  }
  ASSERT_EQ(sweep(s.string() + " --out " + out.string() + " --resume -q").exit_code, 0);
  ASSERT_EQ(sweep(s.string() + " --out " + ref.string() + " -q").exit_code, 0);
  expect_same_table(ref, out);
}

// ---- contents ---------------------------------------------------------------------------

// A row holds what a run made by hand from the same values gives: the expansion puts
// the grid values and draws into the right fields, and the summary computes the
// metrics of that run.
TEST_F(SweepTest, RowsAreTheRunsTheyName) {
  const fs::path s = spec(sweep_spec(3, 3.0, "save_trajectories = \"failed\""));
  const fs::path out = dir_ / "out.h5", csv = dir_ / "out.csv";
  const ProgramOutput o = sweep(s.string() + " --out " + out.string() + " --csv " + csv.string());
  ASSERT_EQ(o.exit_code, 0) << o.text;
  const SummaryTableReader t(out);
  const auto variant = t.strings("variant");
  const auto amplitude = t.numbers("scenario.disturbance_amplitude");
  const auto mass = t.numbers("uncertainty.mass_scale");
  const auto c3 = t.numbers("controller.c[3]");
  const auto code = t.numbers("status_code");
  const auto t_reached = t.numbers("t_reached");
  const auto rms = t.numbers("rms_position_error");
  const auto tv2 = t.numbers("tv_U2");
  const auto peak_tilt = t.numbers("peak_tilt_deg");
  const auto steps = t.numbers("steps");
  const auto sliding_z = t.numbers("sliding_fraction_z");
  ASSERT_EQ(t.rows(), 27u);

  std::size_t failed = 0;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    SCOPED_TRACE("row " + std::to_string(r));
    Scenario sc = paper_scenario();
    sc.t_final = 3.0;
    sc.integrator = "rk45";
    sc.envelope.position_error_max = 2.5;
    if (variant[r] == "adaptive_offset") sc.controller.reaching_law = ReachingLaw::kAdaptiveOffset;
    if (variant[r] == "sign_event") {
      sc.controller.switching = Switching::kSign;
      sc.controller.switching_mode = SwitchingMode::kEvent;
    }
    set_key(sc, "scenario.disturbance_amplitude", amplitude[r]);
    sc.uncertainty.mass_scale = mass[r];
    sc.controller.c[3] = c3[r];
    const RunResult run = simulate(sc);
    EXPECT_EQ(static_cast<double>(static_cast<int>(run.status.code)), code[r]);
    EXPECT_EQ(run.status.t_reached, t_reached[r]);
    EXPECT_EQ(static_cast<double>(run.stats.steps), steps[r]);
    if (run.status.ok()) {
      const Window w = default_window(sc);
      EXPECT_EQ(tracking_metrics(run, w).position.rms, rms[r]);
      EXPECT_EQ(chattering_metrics(run, w).output_grid.control_total_variation_per_s[1], tv2[r]);
      EXPECT_EQ(std::isnan(sliding_z[r]), variant[r] != "sign_event");
    } else {
      ++failed;
      EXPECT_TRUE(std::isnan(rms[r]));
    }
    // The peak tilt over the samples, from the state: acos(cos(phi) cos(theta)).
    double tilt = 0.0;
    for (std::size_t i = 0; i < run.t.size(); ++i)
      tilt = std::max(tilt, std::acos(std::cos(run.state(i, 0)) * std::cos(run.state(i, 2))) * 180.0 / M_PI);
    EXPECT_NEAR(peak_tilt[r], tilt, 1e-12);
    EXPECT_GE(mass[r], 0.8);
    EXPECT_LE(mass[r], 1.2);
    EXPECT_NEAR(c3[r], 2.0, 0.2);
  }
  // The failed runs, and only they, keep their trajectories, which are those of the row.
  EXPECT_GT(failed, 0u);
  const auto runs = read_group_members(out, "/runs");
  EXPECT_EQ(runs.size(), failed);
  for (const std::string& name : runs) {
    const long i = std::stol(name.substr(4));
    const RunResult kept = read_run(out, name);
    EXPECT_NE(code[static_cast<std::size_t>(i)], 0.0) << name;
    EXPECT_EQ(static_cast<double>(static_cast<int>(kept.status.code)), code[static_cast<std::size_t>(i)]) << name;
    EXPECT_EQ(kept.status.t_reached, t_reached[static_cast<std::size_t>(i)]) << name;
  }
  // The CSV has the same values.
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("index,cell,sample,variant,scenario.disturbance_amplitude,", 0), 0u) << header;
  std::size_t lines = 0;
  while (std::getline(in, line)) {
    std::stringstream fields(line);
    std::string index, cell, sample, var, amp, m;
    std::getline(fields, index, ',');
    std::getline(fields, cell, ',');
    std::getline(fields, sample, ',');
    std::getline(fields, var, ',');
    std::getline(fields, amp, ',');
    std::getline(fields, m, ',');
    EXPECT_EQ(std::stod(index), static_cast<double>(lines));
    EXPECT_EQ(var, "\"" + variant[lines] + "\"");
    EXPECT_EQ(std::stod(m), mass[lines]);  // shortest round-trip text
    ++lines;
  }
  EXPECT_EQ(lines, 27u);
}

// The random draws do not depend on the grid cell: every law meets the same vehicles.
TEST_F(SweepTest, EveryCellGetsTheSameDraws) {
  const fs::path s = spec(sweep_spec(4, 0.5));
  const fs::path out = dir_ / "out.h5";
  ASSERT_EQ(sweep(s.string() + " --out " + out.string() + " -q").exit_code, 0);
  const SummaryTableReader t(out);
  const auto sample = t.numbers("sample");
  const auto mass = t.numbers("uncertainty.mass_scale");
  std::map<double, std::set<double>> by_sample;
  for (std::size_t r = 0; r < t.rows(); ++r) by_sample[sample[r]].insert(mass[r]);
  ASSERT_EQ(by_sample.size(), 4u);
  for (const auto& [k, values] : by_sample) EXPECT_EQ(values.size(), 1u) << "sample " << k;
}

TEST_F(SweepTest, ProgressGoesToStderrAsLines) {
  const fs::path s = spec(sweep_spec(2, 0.5));
  const ProgramOutput o = sweep(s.string() + " --out " + (dir_ / "out.h5").string());
  ASSERT_EQ(o.exit_code, 0) << o.text;
  EXPECT_NE(o.text.find("sweep: 18/18 runs (100.0 %), "), std::string::npos) << o.text;
  EXPECT_NE(o.text.find(" runs/s, ETA "), std::string::npos) << o.text;
  EXPECT_EQ(o.text.find('\r'), std::string::npos) << "no refreshed line when stderr is not a terminal";
}

// The shipped robustness study: valid as a whole (every drawn scenario validated), every
// reaching law and the ideal sign in event mode, 0 .. 2.5 q0, the same draws for every law.
TEST(RobustnessStudy, SpecificationCoversEveryLawOnTheSameVehicles) {
  const config::SweepConfig cfg =
      config::load_sweep_file(fs::path(QUADSIM_SOURCE_DIR) / "experiments/configs/robustness.toml", {});
  const SweepSpec& spec = cfg.spec;
  ASSERT_EQ(spec.grid.size(), 2u);
  EXPECT_TRUE(spec.grid[0].variant);
  EXPECT_EQ(spec.grid[0].labels,
            (std::vector<std::string>{"nominal", "adaptive", "adaptive_offset", "adaptive_integral", "sign_event"}));
  std::set<int> laws;
  for (std::size_t l = 0; l < spec.grid[0].levels.size(); ++l) {
    const Scenario sc = expand(spec, static_cast<long>(l * spec.runs() / 5)).scenario;
    laws.insert(static_cast<int>(sc.controller.reaching_law) + 10 * static_cast<int>(sc.controller.switching_mode));
  }
  EXPECT_EQ(laws, (std::set<int>{0, 1, 2, 3, 10}));  // four laws smooth, nominal in event mode
  const Scenario last = expand(spec, spec.runs() - 1).scenario;
  EXPECT_EQ(std::get<double>(get_key(last, "disturbance.x.sinusoid.amplitude")), 2.5 * last.controller.q0);
  EXPECT_EQ(std::get<double>(get_key(expand(spec, 0).scenario, "disturbance.x.sinusoid.amplitude")), 0.0);
  EXPECT_EQ(spec.runs(), 5 * 11 * spec.samples);
  EXPECT_EQ(expand(spec, 7).draws, expand(spec, spec.runs() - spec.samples + 7).draws);
  EXPECT_GT(last.envelope.position_error_max, 0.0);
}

}  // namespace
}  // namespace quadsim::testing
