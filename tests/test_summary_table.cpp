// The sweep summary table files (docs/results_format.md §7): partial files written row
// by row, read back, and rewritten sorted.
#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <fstream>
#include <limits>

#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/summary_table.hpp"
#include "run_binary.hpp"

namespace quadsim::testing {
namespace {

const SummarySchema kSchema = {{"index", SummaryColumn::Type::kInteger, "", "run"},
                               {"x", SummaryColumn::Type::kFloat, "m", "a length"},
                               {"status", SummaryColumn::Type::kString, "", "text"},
                               {"steps", SummaryColumn::Type::kInteger, "", "a count"}};

SummaryRow row(long index, double x, std::string text, long steps) {
  return SummaryRow{{static_cast<double>(index), x, static_cast<double>(steps)}, {std::move(text)}};
}

class SummaryTableTest : public TempFolderTest {};

TEST_F(SummaryTableTest, RowsFlushedAsTheyComeAndRewrittenSorted) {
  const auto path = dir_ / "s.h5";
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // A message longer than the partial file's fixed strings, ending in a 2-byte character
  // that must not be cut in half.
  std::string long_text(kPartialStringBytes - 4, 'a');
  long_text += "\xC3\xA9\xC3\xA9 and more";
  {
    SummaryTableWriter w = SummaryTableWriter::create(path, kSchema, {{"program", std::string("test")}});
    w.append(row(2, 0.5, "ok", 10));
    w.append(row(0, nan, long_text, 20));
    w.flush();
    EXPECT_EQ(w.rows(), 2u);
    w.append(row(1, -1.25, "ENVELOPE: tilt", 30));
    w.append(row(2, 9.0, "a repeated index", 40));
    EXPECT_EQ(w.buffered(), 2u);
  }  // the destructor flushes and closes
  {
    const SummaryTableReader r(path);
    EXPECT_EQ(r.rows(), 4u);
    EXPECT_EQ(r.column_names(), (std::vector<std::string>{"index", "x", "status", "steps"}));
    EXPECT_EQ(r.numbers("index"), (std::vector<double>{2, 0, 1, 2}));
    const auto text = r.strings("status");
    EXPECT_EQ(text[0], "ok");
    EXPECT_LE(text[1].size(), kPartialStringBytes);
    EXPECT_EQ(text[1].substr(text[1].size() - 3), "...");
    EXPECT_EQ(text[1].substr(0, kPartialStringBytes - 4), long_text.substr(0, kPartialStringBytes - 4));
    EXPECT_EQ(text[1].find("\xC3..."), std::string::npos) << "a UTF-8 character cut in half";
    EXPECT_EQ(r.string_file_attribute("program"), "test");
  }
  // The final file: sorted by index, the first of a repeated index kept.
  const auto final_path = dir_ / "final.h5";
  {
    const SummaryTableReader r(path);
    ResultsFile f = ResultsFile::create(final_path, false);
    EXPECT_EQ(write_summary_table(f, kSchema, r, {{"rows", 3L}}), 3u);
    f.commit();
  }
  const Hdf5Reader f(final_path);
  EXPECT_EQ(f.longs("/sweep/index"), (std::vector<long>{0, 1, 2}));
  EXPECT_EQ(f.longs("/sweep/steps"), (std::vector<long>{20, 30, 10}));
  const auto x = f.doubles("/sweep/x", 1);
  EXPECT_TRUE(std::isnan(x[0]));
  EXPECT_EQ(x[1], -1.25);
  EXPECT_EQ(x[2], 0.5);
  EXPECT_EQ(f.strings("/sweep/status")[1], "ENVELOPE: tilt");
  EXPECT_EQ(f.string_attribute("/sweep/x", "units"), "m");
  EXPECT_EQ(f.string_attribute("/sweep", "columns"), "index,x,status,steps");
  // The final file reads through the same reader.
  EXPECT_EQ(SummaryTableReader(final_path).rows(), 3u);
}

// --resume copies a table into a new partial file before it replaces the old one.
TEST_F(SummaryTableTest, CopiesAnotherTableBeforeTakingItsPlace) {
  const auto path = dir_ / "s.h5";
  {
    SummaryTableWriter w = SummaryTableWriter::create(path, kSchema, {});
    for (long i = 0; i < 700; ++i) w.append(row(i, 0.1 * i, i % 2 ? "ok" : "MAX_STEPS", i));  // > one chunk
  }
  const SummaryTableReader old(path);
  {
    SummaryTableWriter w = SummaryTableWriter::create(path, kSchema, {}, &old);
    EXPECT_EQ(w.rows(), 700u);
    w.append(row(700, 70.0, "ok", 700));
  }
  const SummaryTableReader r(path);
  EXPECT_EQ(r.rows(), 701u);
  EXPECT_EQ(r.numbers("x")[699], 0.1 * 699);
  EXPECT_EQ(r.strings("status")[698], "MAX_STEPS");
  // Other columns: refused, and the file is left as it was.
  SummarySchema other = kSchema;
  other[1].name = "y";
  EXPECT_THROW(SummaryTableWriter::create(path, other, {}, &r), ResultsFileError);
  EXPECT_EQ(SummaryTableReader(path).rows(), 701u);
  EXPECT_THROW(SummaryTableWriter::create(path, {{"x", SummaryColumn::Type::kFloat, "", ""}}, {}), ResultsFileError);
}

// A writer killed before renaming its new file leaves ".NAME.sweep.<pid>.tmp"; the next
// writer of NAME removes it, and leaves alone those of processes that still run.
TEST_F(SummaryTableTest, RemovesTemporariesOfDeadWriters) {
  const auto path = dir_ / "s.h5";
  pid_t dead = 0;
  for (pid_t p = 4000000; p > 3000000 && dead == 0; p -= 7919)
    if (::kill(p, 0) != 0 && errno == ESRCH) dead = p;
  ASSERT_NE(dead, 0);
  const auto stale = dir_ / (".s.h5.sweep." + std::to_string(dead) + ".tmp");
  const auto alive = dir_ / (".s.h5.sweep." + std::to_string(::getppid()) + ".tmp");
  const auto other = dir_ / (".t.h5.sweep." + std::to_string(dead) + ".tmp");
  for (const auto& f : {stale, alive, other}) std::ofstream(f) << "x";
  { SummaryTableWriter::create(path, kSchema, {}); }
  EXPECT_FALSE(std::filesystem::exists(stale));
  EXPECT_TRUE(std::filesystem::exists(alive));
  EXPECT_TRUE(std::filesystem::exists(other));
}

}  // namespace
}  // namespace quadsim::testing
