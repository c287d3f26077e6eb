// Configuration (TOML + --set) and the experiment binaries: clear errors, exit code 2
// and nothing written for bad input; the results file of a good run.
#include <gtest/gtest.h>

#include "quadsim/tests/run_binary.hpp"
#include <sys/resource.h>
#include <sys/wait.h>

#include <cstdlib>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <array>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/provenance.hpp"
#include "quadsim/io/run_schema.hpp"
#include "quadsim/experiments/common/allocator.hpp"
#include "quadsim/config/attributes.hpp"
#include "quadsim/config/toml.hpp"
#include "quadsim/tests/run_comparison.hpp"

namespace quadsim::cli {
namespace {

namespace fs = std::filesystem;

using Output = quadsim::testing::ProgramOutput;

Output run(const std::string& args) { return quadsim::testing::run_binary("simulate", args); }

class CliTest : public quadsim::testing::TempFolderTest {
 protected:
  std::string out_file() const { return (dir_ / "out.h5").string(); }
  std::string write_config(const std::string& text) const {
    const fs::path p = dir_ / "config.toml";
    std::ofstream(p) << text;
    return p.string();
  }
  // Bad input: exit code 2, one line on stderr naming the problem, no file written.
  void expect_bad_input(const std::string& args, const std::string& expected_text) {
    const Output o = run(args + " --out " + out_file());
    EXPECT_EQ(o.exit_code, 2) << o.text;
    EXPECT_NE(o.text.find(expected_text), std::string::npos) << "output: " << o.text;
    EXPECT_EQ(std::count(o.text.begin(), o.text.end(), '\n'), 1) << o.text;
    EXPECT_FALSE(fs::exists(out_file()));
    for (const auto& entry : fs::directory_iterator(dir_))
      EXPECT_EQ(entry.path().extension(), ".toml") << "left behind: " << entry.path();
  }
};

TEST_F(CliTest, UnknownKeySuggestsNearest) {
  expect_bad_input("--set controller.swiching=sign", "did you mean 'controller.switching'");
}

TEST_F(CliTest, UnknownSectionSuggestsNearest) {
  expect_bad_input(write_config("[controler]\nepsilon = 0.1\n"), "did you mean [controller]");
}

TEST_F(CliTest, UnknownKeyInFileNamesTheLine) {
  expect_bad_input(write_config("[scenario]\nt_final = 5.0\n\n[integrator]\nrtool = 1e-8\n"),
                   "config.toml:5: unknown key 'integrator.rtool' (did you mean 'integrator.rtol'?)");
}

TEST_F(CliTest, WrongTypeNamesKeyValueAndExpectation) {
  expect_bad_input(write_config("[integrator]\nrtol = \"tight\"\n"), "integrator.rtol = \"tight\": expected a number");
  expect_bad_input("--set integrator.max_steps=2.5", "integrator.max_steps = 2.5: expected an integer");
  expect_bad_input("--set controller.c=[1,2,3]", "expected an array of 6 numbers");
}

TEST_F(CliTest, UnknownEnumValueListsValidOnes) {
  expect_bad_input("--set integrator.name=rk5", "valid values: cvode_bdf, cvode_adams, rk45, rk4");
  expect_bad_input("--set controller.reaching_law=adaptve", "did you mean \"adaptive\"");
  expect_bad_input("--set vehicle.actuator=servo", "valid values: ideal, saturated, dc_motor");
}

TEST_F(CliTest, NonPositiveOrNonFiniteNumbersAreRejected) {
  for (const std::string key : {"integrator.rtol", "integrator.atol", "integrator.h", "controller.epsilon",
                                "scenario.t_final", "scenario.output_dt"}) {
    expect_bad_input("--set " + key + "=0", key + " = 0.0: expected a finite number > 0");
    expect_bad_input("--set " + key + "=-1e-3", key + " = -0.001: expected a finite number > 0");
    expect_bad_input("--set " + key + "=nan", key + " = nan: expected a finite number > 0");
    expect_bad_input("--set " + key + "=inf", key + " = inf: expected a finite number > 0");
  }
}

TEST_F(CliTest, EventModeWantsTheSignFunction) {
  expect_bad_input("--set controller.switching_mode=event", "set controller.switching = \"sign\"");
}

TEST_F(CliTest, TomlSyntaxErrorNamesTheLine) {
  expect_bad_input(write_config("[scenario]\nt_final = = 3\n"), "config.toml:2: TOML syntax error");
}

TEST_F(CliTest, MissingOutputFolderIsCreated) {
  const fs::path out = dir_ / "new" / "sub" / "r.h5";
  const Output o = run("--set scenario.t_final=0.5 -q --out " + out.string());
  EXPECT_EQ(o.exit_code, 0) << o.text;
  EXPECT_EQ(read_string_attribute(out, "/runs/run", "status"), "ok");
}

TEST_F(CliTest, UncreatableOrUnwritableOutputFolderIsCheckedBeforeSimulating) {
  std::ofstream(dir_ / "plain.toml") << "";  // a regular file where a folder would have to be
  const Output o = run("--out " + (dir_ / "plain.toml" / "sub" / "r.h5").string());
  EXPECT_EQ(o.exit_code, 2) << o.text;
  EXPECT_NE(o.text.find("plain.toml' is not a directory"), std::string::npos) << o.text;
  EXPECT_EQ(o.text.find("status"), std::string::npos) << "simulated before checking: " << o.text;
  // A folder nobody may create files in, root included.
  const Output proc = run("--out /proc/quadsim_results.h5");
  EXPECT_EQ(proc.exit_code, 2) << proc.text;
  EXPECT_NE(proc.text.find("not writable"), std::string::npos) << proc.text;
  if (::geteuid() != 0) {  // root writes into read-only folders
    fs::create_directories(dir_ / "ro");
    fs::permissions(dir_ / "ro", fs::perms::owner_read | fs::perms::owner_exec);
    const Output ro = run("--out " + (dir_ / "ro" / "r.h5").string());
    EXPECT_EQ(ro.exit_code, 2) << ro.text;
    fs::permissions(dir_ / "ro", fs::perms::owner_all);
  }
}

TEST_F(CliTest, ExistingFileNeedsOverwrite) {
  ASSERT_EQ(run("--set scenario.t_final=1 -q --out " + out_file()).exit_code, 0);
  const auto written = fs::last_write_time(out_file());
  const Output again = run("--set scenario.t_final=1 --out " + out_file());
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.text.find("--overwrite"), std::string::npos) << again.text;
  EXPECT_EQ(fs::last_write_time(out_file()), written);
  EXPECT_EQ(run("--set scenario.t_final=1 -q --overwrite --out " + out_file()).exit_code, 0);
}

// --compression: 0-9, else bad input; a compressed file holds the same values, in less
// space.
TEST_F(CliTest, CompressionKeepsTheValuesInASmallerFile) {
  expect_bad_input("--set scenario.t_final=1 --compression 10", "--compression");
  const std::string plain = (dir_ / "plain.h5").string(), packed = (dir_ / "packed.h5").string();
  ASSERT_EQ(run("--set scenario.t_final=2 --record-steps -q --out " + plain).exit_code, 0);
  ASSERT_EQ(run("--set scenario.t_final=2 --record-steps -q --compression 4 --out " + packed).exit_code, 0);
  RunResult a = read_run(plain, "run"), b = read_run(packed, "run");
  b.stats.wall_time_s = a.stats.wall_time_s;  // the runs' own times differ
  quadsim::testing::expect_same_recordings(a, b);
  EXPECT_LT(fs::file_size(packed), fs::file_size(plain));
}

TEST_F(CliTest, GoodRunWritesSpec9LayoutWithConfiguration) {
  const Output o = run("--set scenario.t_final=2 --set integrator.name=rk45 --run-name helix --out " + out_file());
  ASSERT_EQ(o.exit_code, 0) << o.text;
  EXPECT_NE(o.text.find("status: ok"), std::string::npos);
  const RunResult r = read_run(out_file(), "helix");
  EXPECT_EQ(r.t.size(), 201u);
  EXPECT_EQ(r.state.cols(), 12u);
  EXPECT_EQ(r.aux_state.cols(), 4u);
  EXPECT_EQ(read_string_attribute(out_file(), "/runs/helix", "integrator.name"), "rk45");
  // the plain names of docs/results_format.md §4 of the headline values.
  EXPECT_EQ(read_string_attribute(out_file(), "/runs/helix", "integrator"), "rk45");
  EXPECT_EQ(read_string_attribute(out_file(), "/runs/helix", "reaching_law"), "nominal");
  EXPECT_EQ(read_string_attribute(out_file(), "/runs/helix", "switching"), "tanh");
  EXPECT_EQ(read_string_attribute(out_file(), "/runs/helix", "controller"), "backstepping_smc");
  EXPECT_EQ(read_double_attribute(out_file(), "/runs/helix", "epsilon"), 0.01);
  EXPECT_EQ(read_double_attribute(out_file(), "/runs/helix", "rtol"), 1e-6);
  EXPECT_EQ(read_double_attribute(out_file(), "/runs/helix", "t_final"), 2.0);
  EXPECT_EQ(read_double_attribute(out_file(), "/runs/helix", "scenario.t_final"), 2.0);
  EXPECT_EQ(read_string_attribute(out_file(), "/runs/helix", "status"), "ok");
  EXPECT_GT(read_long_attribute(out_file(), "/runs/helix", "rhs_evals"), 0);
  const std::string config = read_string_attribute(out_file(), "/", "configuration");
  EXPECT_NE(config.find("name = \"rk45\""), std::string::npos) << config;
  EXPECT_NE(config.find("t_final = 2.0"), std::string::npos) << config;
  EXPECT_FALSE(read_string_attribute(out_file(), "/", "git_commit").empty());
}

TEST_F(CliTest, EventModeRunWritesEvents) {
  const Output o = run(
      "--set scenario.t_final=1 --set controller.switching=sign --set controller.switching_mode=event --out " +
      out_file());
  ASSERT_EQ(o.exit_code, 0) << o.text;
  const auto shape = read_dataset_shape(out_file(), "/runs/run/events");
  ASSERT_EQ(shape.size(), 2u);
  EXPECT_GE(shape[0], 3u);  // phi, theta, psi enter sliding at t = 0
  EXPECT_EQ(shape[1], 4u);  // time, channel, kind, projection
}

TEST_F(CliTest, ListKeysDocumentsEveryKey) {
  const Output o = run("--list-keys");
  EXPECT_EQ(o.exit_code, 0);
  for (const auto& key : config::config_keys()) EXPECT_NE(o.text.find(key.name), std::string::npos) << key.name;
}

// The four columns start at the same offsets on every line, whatever the width of a
// type ("one of nominal, adaptive, ...") or default (the 12 zeros of the initial state):
// a long one continues on the lines below, in its column, and reads back whole.
TEST_F(CliTest, ListKeysColumnsLineUp) {
  const Output o = run("--list-keys");
  ASSERT_EQ(o.exit_code, 0) << o.text;
  std::vector<std::string> lines;
  for (std::size_t start = 0; start < o.text.size();) {
    const std::size_t end = o.text.find('\n', start);
    lines.push_back(o.text.substr(start, end - start));
    start = end + 1;
  }
  const auto keys = config::config_keys();
  ASSERT_FALSE(keys.empty());
  // The offsets, from the first key's line: type after the name's blanks, then
  // "default ", then the meaning at the end.
  const std::size_t type_at = lines[0].find_first_not_of(' ', keys[0].name.size());
  const std::size_t default_at = lines[0].find("default ", type_at) + 8;
  const std::size_t doc_at = lines[0].size() - keys[0].doc.size();
  ASSERT_LT(default_at, doc_at) << lines[0];
  const auto trim = [](std::string s) {
    s.erase(0, s.find_first_not_of(' '));
    s.erase(s.find_last_not_of(' ') + 1);
    return s;
  };
  const auto column = [&](const std::string& line, std::size_t from, std::size_t to) {
    if (from >= line.size()) return std::string();
    EXPECT_TRUE(from == 0 || line[from - 1] == ' ') << "a column runs into the next at " << from << ":\n" << line;
    return trim(line.substr(from, to - from));
  };
  std::size_t next = 0, continued = 0;
  for (const auto& key : keys) {
    SCOPED_TRACE(key.name);
    ASSERT_LT(next, lines.size());
    const std::string& first = lines[next];
    EXPECT_EQ(column(first, 0, type_at), key.name) << first;
    EXPECT_EQ(first.substr(default_at - 8, 8), "default ") << first;
    ASSERT_GE(first.size(), doc_at) << first;
    EXPECT_EQ(first.substr(doc_at), key.doc) << first;
    std::string type = column(first, type_at, default_at - 8), value = column(first, default_at, doc_at);
    for (++next; next < lines.size() && lines[next].starts_with(' '); ++next, ++continued) {
      const std::string& line = lines[next];
      EXPECT_EQ(column(line, 0, type_at), "") << line;
      EXPECT_LE(line.size(), doc_at) << "a continuation line reaches the meaning's column:\n" << line;
      for (auto [part, text] : {std::pair{&type, column(line, type_at, default_at - 8)},
                                std::pair{&value, column(line, default_at, doc_at)}})
        if (!text.empty()) *part += " " + text;
    }
    EXPECT_EQ(type, key.type);
    EXPECT_EQ(value, key.default_value);
  }
  EXPECT_EQ(next, lines.size()) << "lines after the last key";
  EXPECT_GT(continued, 0u) << "no type or default was long enough to continue: the test checks no wrapping";
}

// The summary's first line names the run once ("run: ..."; it read "run run: ...") and
// gives the boundary layer's eps only where the switching function has one.
TEST_F(CliTest, SummaryHeaderNamesTheRunOnceAndEpsWhereItApplies) {
  const auto header = [&](const std::string& args) {
    const Output o = run("--set scenario.t_final=0.3 --overwrite --out " + out_file() + " " + args);
    EXPECT_EQ(o.exit_code, 0) << o.text;
    // The spectral metric is a share of the energy (it read "control energy above 5 Hz").
    EXPECT_NE(o.text.find("\n  share of control energy above 5 Hz: "), std::string::npos) << o.text;
    return o.text.substr(0, o.text.find('\n'));
  };
  EXPECT_EQ(header(""),
            "run: nominal / tanh (eps 0.01) / smooth mode, ideal actuator, integrator cvode_bdf (rtol 1e-06, atol "
            "1e-08)");
  EXPECT_EQ(header("--run-name helix --set controller.switching=sat --set controller.epsilon=0.05 --set "
                   "integrator.name=rk4 --set integrator.h=1e-3"),
            "helix: nominal / sat (eps 0.05) / smooth mode, ideal actuator, integrator rk4 (rtol 1e-06, atol 1e-08, "
            "h 0.001)");
  EXPECT_EQ(header("--set controller.switching=sign --set integrator.name=rk4 --set integrator.h=1e-3"),
            "run: nominal / sign / smooth mode, ideal actuator, integrator rk4 (rtol 1e-06, atol 1e-08, h 0.001)");
  EXPECT_EQ(header("--set controller.switching=sign --set controller.switching_mode=event --set "
                   "controller.reaching_law=adaptive"),
            "run: adaptive / sign / event mode, ideal actuator, integrator cvode_bdf (rtol 1e-06, atol 1e-08)");
}

// A KEY=VALUE the shell split (a blank instead of '='): the message says how to write it,
// where CLI11 alone took the value for the configuration file ("File does not exist: rk45").
TEST_F(CliTest, SplitSetSaysHowToWriteIt) {
  const std::string config = write_config("[scenario]\nt_final = 0.5\n");
  const std::string one_argument = "--set takes KEY=VALUE as one argument: write ";
  expect_bad_input("--set integrator.name rk45",
                   one_argument + "--set integrator.name=rk45, not --set integrator.name rk45");
  expect_bad_input(config + " --set integrator.name rk45", one_argument + "--set integrator.name=rk45,");
  expect_bad_input("--set integrator.rtol = 1e-7", one_argument + "--set integrator.rtol=1e-7, not --set "
                   "integrator.rtol = 1e-7");
  expect_bad_input("--set integrator.rtol= 1e-7", one_argument + "--set integrator.rtol=1e-7,");
  expect_bad_input("--set integrator.rtol =1e-7", one_argument + "--set integrator.rtol=1e-7,");
  expect_bad_input("--set=controller.epsilon 0.05", one_argument + "--set controller.epsilon=0.05, not "
                   "--set=controller.epsilon 0.05");
  expect_bad_input("--set controller.epsilon -0.5", one_argument + "--set controller.epsilon=-0.5,");
  expect_bad_input("--set controller.c '[1, 2, 3, 4, 5, 6]'", one_argument + "--set 'controller.c=[1, 2, 3, 4, 5, 6]',");
  // No value to join: the configuration file, or an option, follows.
  expect_bad_input("--set integrator.name " + config,
                   "--set takes KEY=VALUE: write --set integrator.name=VALUE, not --set integrator.name");
  expect_bad_input("--set integrator.name", "--set takes KEY=VALUE: write --set integrator.name=VALUE");
  expect_bad_input("--set rk45", "--set takes KEY=VALUE (e.g. --set integrator.name=rk45), not --set rk45");
  // Written as one argument, each still runs.
  EXPECT_EQ(run("--set integrator.name=rk45 --set 'integrator.rtol = 1e-7' --set=scenario.t_final=0.2 -q --out " +
                out_file()).exit_code, 0);
  EXPECT_EQ(read_string_attribute(out_file(), "/runs/run", "integrator.name"), "rk45");
  EXPECT_EQ(read_double_attribute(out_file(), "/runs/run", "integrator.rtol"), 1e-7);
}

// ---- configuration, in process ----------------------------------------------

TEST(Config, ShippedPaperTomlIsTheBuiltInDefault) {
  const config::LoadedConfig from_file = config::load_config(fs::path(QUADSIM_SOURCE_DIR) / "experiments/configs/paper.toml", {});
  const config::LoadedConfig defaults = config::load_config(std::nullopt, {});
  EXPECT_EQ(from_file.effective_text, defaults.effective_text);
}

TEST(Config, OverridesApplyInOrderAndRoundTrip) {
  const config::LoadedConfig cfg = config::load_config(std::nullopt, {"integrator.rtol=1e-9", "integrator.rtol = 1e-7",
                                                      "controller.c=[1, 2, 3, 4, 5, 6]", "vehicle.friction=odd",
                                                      "scenario.t_final=3"});
  EXPECT_EQ(cfg.scenario.integrator_options.rtol, 1e-7);
  EXPECT_EQ(cfg.scenario.controller.c[5], 6.0);
  EXPECT_EQ(cfg.scenario.friction, Friction::kOdd);
  EXPECT_EQ(cfg.scenario.t_final, 3.0);  // an integer literal for a float key
  // The effective text read back gives the same scenario.
  const fs::path p = fs::temp_directory_path() / ("quadsim_roundtrip_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(p) << cfg.effective_text;
  EXPECT_EQ(config::load_config(p, {}).effective_text, cfg.effective_text);
  fs::remove(p);
}

TEST(Config, RunAttributesNameEveryKey) {
  // Every key of the scenario's configuration (the chosen components' parameters among
  // them), in the table's order; no alias.
  const Attributes attrs = config::scenario_attributes(Scenario{});
  std::vector<std::string> written;
  for (const ScenarioKey& k : scenario_keys())
    if (k.written(Scenario{})) written.push_back(k.full_name());
  ASSERT_EQ(attrs.size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) EXPECT_EQ(attrs[i].first, written[i]);
  for (const auto& key : config::config_keys())
    if (key.alias) {
      EXPECT_EQ(std::count_if(attrs.begin(), attrs.end(), [&](const auto& a) { return a.first == key.name; }), 0);
    }
  for (const auto& [name, value] : attrs) {
    if (name == "integrator.name") { EXPECT_EQ(std::get<std::string>(value), "cvode_bdf"); }
    if (name == "vehicle.m") { EXPECT_EQ(std::get<double>(value), 0.486); }
    if (name == "integrator.max_steps") { EXPECT_EQ(std::get<long>(value), 0); }  // automatic
    if (name == "scenario.max_output_bytes") { EXPECT_EQ(std::get<long>(value), 2147483648L); }
    if (name == "controller.kbar") { EXPECT_EQ(std::get<std::vector<double>>(value).size(), 6u); }
  }
}

TEST(Config, RelationsBetweenKeysAreChecked) {
  EXPECT_THROW(config::load_config(std::nullopt, {"scenario.t_final=1", "scenario.output_dt=2"}), ConfigError);
  EXPECT_THROW(config::load_config(std::nullopt, {"vehicle.omega_min=500"}), ConfigError);
  EXPECT_THROW(config::load_config(std::nullopt, {"controller.tilt_max_deg=95"}), ConfigError);
  EXPECT_THROW(config::load_config(std::nullopt, {"badformat"}), ConfigError);
}

}  // namespace
}  // namespace quadsim::cli

namespace quadsim::cli {
namespace {

// Every configuration key is documented in the configuration table of
// docs/configuration.md §5 (the README links it): either in its own row
// (`section.key`), in a grouped row whose first cell starts with `section.` and names
// the key, or, for a disturbance channel's key, in the row of `disturbance.<channel>...`.
TEST(Readme, DocumentsEveryConfigurationKey) {
  std::ifstream in(std::filesystem::path(QUADSIM_SOURCE_DIR) / "docs/configuration.md");
  ASSERT_TRUE(in.good());
  std::vector<std::string> first_cells;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    first_cells.push_back(line.substr(2, line.find(" |", 2) - 2));
  }
  for (const auto& key : config::config_keys()) {
    const std::string section = key.name.substr(0, key.name.find('.'));
    const std::string short_name = key.name.substr(key.name.find('.') + 1);
    // disturbance.x.step.value is documented as disturbance.<channel>.step.value.
    std::string generic = key.name;
    for (const char* channel : {"phi", "theta", "psi", "x", "y", "z", "all"})
      if (key.name.rfind(std::string("disturbance.") + channel + ".", 0) == 0)
        generic = "disturbance.<channel>." + key.name.substr(std::string("disturbance.").size() + std::strlen(channel) + 1);
    bool found = false;
    for (const auto& cell : first_cells) {
      if (cell.find("`" + key.name + "`") != std::string::npos) found = true;
      if (cell.find("`" + generic + "`") != std::string::npos) found = true;
      if (cell.rfind("`" + section + ".", 0) == 0 && cell.find(", `" + short_name + "`") != std::string::npos)
        found = true;
    }
    EXPECT_TRUE(found) << key.name << " is not in the configuration table of docs/configuration.md";
  }
}

}  // namespace
}  // namespace quadsim::cli

namespace quadsim::cli {
namespace {

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define QUADSIM_TEST_OWN_ALLOCATOR 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define QUADSIM_TEST_OWN_ALLOCATOR 1
#endif

// keep_freed_memory (docs/performance.md §5): a block far above glibc's default mmap
// threshold (128 KiB) comes from the heap, not from a mapping of its own, and freeing
// it leaves the heap as large as it was, so that the next run reuses those pages.
TEST(Allocator, FreedBlocksStayInTheHeapForTheNextRun) {
#if !defined(__GLIBC__) || defined(QUADSIM_TEST_OWN_ALLOCATOR)
  GTEST_SKIP() << "glibc's allocator is not the one in use";
#else
  ASSERT_TRUE(keep_freed_memory());
  constexpr std::size_t kBytes = 8u << 20;
  static_assert(kBytes < static_cast<std::size_t>(kMmapThresholdBytes));
  const struct mallinfo2 before = mallinfo2();
  auto* block = static_cast<char*>(std::malloc(kBytes));
  ASSERT_NE(block, nullptr);
  for (std::size_t i = 0; i < kBytes; i += 4096) block[i] = 1;
  const struct mallinfo2 during = mallinfo2();
  EXPECT_EQ(during.hblks, before.hblks) << "the block got a mapping of its own";
  EXPECT_GE(during.arena, kBytes);
  std::free(block);
  const struct mallinfo2 after = mallinfo2();
  EXPECT_EQ(after.arena, during.arena) << "the heap was trimmed";
  EXPECT_GE(after.fordblks, kBytes);  // free, in the heap, for the next allocation
#endif
}


long minor_faults() {
  struct rusage usage {};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// prefault_heap (docs/performance.md §5): the pages of a block allocated from the
// prefaulted heap are present, so touching them takes no page faults; a block beyond
// it (the control, same measurement) takes one fault per page, or per folio of a few
// pages where the kernel maps anonymous memory in larger pieces.
TEST(Allocator, PrefaultedHeapServesAllocationsWithoutPageFaults) {
#if !defined(__GLIBC__) || defined(QUADSIM_TEST_OWN_ALLOCATOR)
  GTEST_SKIP() << "glibc's allocator is not the one in use";
#else
  ASSERT_TRUE(keep_freed_memory());
  constexpr std::size_t kPage = 4096, kBlock = 1u << 20, kPrefault = 4u << 20;
  if (!prefault_heap(kPrefault)) GTEST_SKIP() << "this kernel has no MADV_POPULATE_WRITE (Linux < 5.14)";
  auto* block = static_cast<char*>(std::malloc(kBlock));
  ASSERT_NE(block, nullptr);
  long before = minor_faults();
  for (std::size_t i = 0; i < kBlock; i += kPage) block[i] = 1;
  const long prefaulted = minor_faults() - before;
  // The control: far past the prefaulted part of the heap.
  auto* beyond = static_cast<char*>(std::malloc(2 * kPrefault));
  ASSERT_NE(beyond, nullptr);
  before = minor_faults();
  for (std::size_t i = kPrefault; i < 2 * kPrefault; i += kPage) beyond[i] = 1;
  const long fresh = minor_faults() - before;
  std::free(beyond);
  std::free(block);
  EXPECT_LT(prefaulted, 16) << "of " << kBlock / kPage << " pages";
  EXPECT_GT(fresh, 4 * prefaulted + 32) << "of " << kPrefault / kPage << " pages";
#endif
}

}  // namespace
}  // namespace quadsim::cli
