#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <set>
#include <thread>

#include "support/test_support.hpp"
#include "tasc/core/atomic_file.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/parallel.hpp"
#include "tasc/core/rng.hpp"

namespace fs = std::filesystem;
using tasc::test::TempDir;

TEST(Rng, SameSeedSameSequenceDifferentSeedDifferent) {
  tasc::Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    (void)c;
  }
  tasc::Rng d(42), e(43);
  int equal = 0;
  for (int i = 0; i < 100; ++i) equal += d.next_u64() == e.next_u64();
  EXPECT_EQ(equal, 0);
}

TEST(Rng, UniformAndNormalMoments) {
  // Moments of 200k samples against the closed forms (mean 1/2, var 1/12; N(0,1)).
  tasc::Rng r(7);
  const int n = 200000;
  double su = 0, su2 = 0, sn = 0, sn2 = 0, sn4 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    su2 += u * u;
    const double z = r.normal();
    sn += z;
    sn2 += z * z;
    sn4 += z * z * z * z;
  }
  EXPECT_NEAR(su / n, 0.5, 0.003);
  EXPECT_NEAR(su2 / n - (su / n) * (su / n), 1.0 / 12.0, 0.002);
  EXPECT_NEAR(sn / n, 0.0, 0.01);
  EXPECT_NEAR(sn2 / n, 1.0, 0.01);
  EXPECT_NEAR(sn4 / n, 3.0, 0.06);  // kurtosis of a normal
}

TEST(Rng, UniformIntCoversRangeUnbiased) {
  tasc::Rng r(1);
  int counts[6] = {0};
  for (int i = 0; i < 60000; ++i) {
    const auto v = r.uniform_int(-2, 3);
    ASSERT_GE(v, -2);
    ASSERT_LE(v, 3);
    ++counts[v + 2];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
}

TEST(Rng, ForkedStreamsIndependentOfOrder) {
  tasc::Rng base(99);
  tasc::Rng s3 = base.fork(3), s5 = base.fork(5);
  tasc::Rng s3_again = tasc::Rng(99).fork(3);
  EXPECT_EQ(s3.next_u64(), s3_again.next_u64());
  EXPECT_NE(tasc::Rng(99).fork(3).next_u64(), s5.next_u64());
}

TEST(AtomicFile, CommitWritesAndLeavesNoTemporary) {
  TempDir dir;
  const fs::path p = dir / "sub/out.txt";
  tasc::write_file_atomically(p, "hello\n");
  EXPECT_EQ(tasc::test::slurp(p), "hello\n");
  int entries = 0;
  for (auto& e : fs::directory_iterator(p.parent_path())) (void)e, ++entries;
  EXPECT_EQ(entries, 1);
}

TEST(AtomicFile, AbandonedWriterLeavesNothing) {
  TempDir dir;
  const fs::path p = dir / "out.csv";
  {
    tasc::AtomicFileWriter w(p);
    w.stream() << "partial";
    // no commit: e.g. an exception unwound the writer
  }
  EXPECT_FALSE(fs::exists(p));
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(AtomicFile, ExistingFileSurvivesAbandonedRewrite) {
  TempDir dir;
  const fs::path p = dir / "keep.txt";
  tasc::write_file_atomically(p, "old");
  {
    tasc::AtomicFileWriter w(p);
    w.stream() << "new but unfinished";
  }
  EXPECT_EQ(tasc::test::slurp(p), "old");
}

TEST(AtomicFile, UnwritableFolderIsOutputError) {
  TempDir dir;
  tasc::test::spit(dir / "file", "x");  // a file where a folder is needed
  try {
    tasc::write_file_atomically(dir / "file/out.txt", "x");
    FAIL() << "expected OutputError";
  } catch (const tasc::OutputError& e) {
    EXPECT_EQ(e.exit_code(), tasc::ExitCode::kFailure);
    EXPECT_NE(std::string(e.what()).find("file"), std::string::npos);
  }
}

TEST(NumberFormat, ShortestRoundTrip) {
  for (double v : {0.1, 1.0 / 3.0, -2.5e-300, 6.02214076e23, 0.30689, -0.0}) {
    const std::string s = tasc::format_double(v);
    const auto back = tasc::parse_double(s);
    ASSERT_TRUE(back.has_value()) << s;
    EXPECT_EQ(*back, v == 0.0 ? 0.0 : v) << s;
  }
  EXPECT_EQ(tasc::format_double(0.1), "0.1");
  EXPECT_EQ(tasc::format_double(-0.0), "0");
  EXPECT_EQ(tasc::format_fixed(-0.0001, 2), "0.00");
}

TEST(NumberFormat, StrictParsing) {
  EXPECT_FALSE(tasc::parse_double("1.5x").has_value());
  EXPECT_FALSE(tasc::parse_double("").has_value());
  EXPECT_FALSE(tasc::parse_double("nan").has_value());
  EXPECT_FALSE(tasc::parse_double("inf").has_value());
  EXPECT_TRUE(tasc::parse_double("nan", true).has_value());
  EXPECT_DOUBLE_EQ(*tasc::parse_double(" +2e-3 "), 2e-3);
  EXPECT_EQ(*tasc::parse_int("-17"), -17);
  EXPECT_FALSE(tasc::parse_int("1.0").has_value());
}

TEST(NumberFormat, ListErrorsNameTheElement) {
  EXPECT_EQ(tasc::parse_double_list("1,2,3", "--q", 3), (std::vector<double>{1, 2, 3}));
  try {
    tasc::parse_double_list("1,zz,3", "--q", 3);
    FAIL();
  } catch (const tasc::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--q: element 2 'zz'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(tasc::parse_double_list("1,2", "--q", 3), tasc::UsageError);
  EXPECT_THROW(tasc::parse_double_list("1,nan,2", "--q", 3), tasc::UsageError);
}

TEST(Csv, QuotedFieldsRoundTrip) {
  std::ostringstream out;
  {
    tasc::CsvWriter w(out, {"a", "json", "b"});
    w.cell("x").cell("[1, 2, \"q\"]").cell(0.25).end_row();
    w.cell("line\nbreak").cell("").cell(3).end_row();
  }
  const tasc::CsvTable t = tasc::parse_csv(out.str(), "mem.csv");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0].fields[1], "[1, 2, \"q\"]");
  EXPECT_EQ(t.rows[1].fields[0], "line\nbreak");
  EXPECT_EQ(t.rows[0].line, 2u);
  EXPECT_EQ(t.rows[1].line, 3u);
  EXPECT_DOUBLE_EQ(t.number(t.rows[0], t.column("b")), 0.25);
}

TEST(Csv, WrongColumnCountNamesLine) {
  try {
    tasc::parse_csv("a,b\n1,2\n3\n", "trace.csv");
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.source(), "trace.csv");
    EXPECT_EQ(e.field(), "line 3");
  }
  EXPECT_THROW(tasc::parse_csv("", "empty.csv"), tasc::InputError);
  EXPECT_THROW(tasc::parse_csv("a\n\"open\n", "q.csv"), tasc::InputError);
}

TEST(Csv, NonNumberCellNamesLineAndColumn) {
  const auto t = tasc::parse_csv("t_s,x\r\n0,nan\r\n", "t.csv");
  try {
    t.number(t.rows[0], t.column("x"));
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.field(), "line 2, column 'x'");
  }
  EXPECT_THROW(t.column("y"), tasc::InputError);
}

TEST(Json, ErrorsNameFileAndField) {
  TempDir dir;
  tasc::test::spit(dir / "bad.json", "{\"a\": [1, 2,}");
  try {
    tasc::read_json_file(dir / "bad.json");
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_NE(e.source().find("bad.json"), std::string::npos);
  }
  const tasc::Json j = tasc::Json::parse(R"({"camera": {"K": [[1,0,0],[0,1,0]], "s": "x"}})");
  const auto& cam = tasc::require(j, "camera", "s.json", "");
  try {
    tasc::require_matrix(cam["K"], 3, 3, "s.json", "/camera/K");
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.field(), "/camera/K");
  }
  try {
    tasc::require_number(cam, "s", "s.json", "/camera");
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.field(), "/camera/s");
  }
  EXPECT_THROW(tasc::require(cam, "missing", "s.json", "/camera"), tasc::InputError);
}

TEST(Json, DeepNestingRejectedBeforeParsing) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  EXPECT_THROW(tasc::parse_json(deep, "deep.json"), tasc::InputError);
  EXPECT_NO_THROW(tasc::parse_json("[[[\"[[[[[[\"]]]", "ok.json", 4));
}

TEST(Parallel, EveryIndexOnceAnyThreadCount) {
  for (unsigned threads : {1u, 2u, 5u}) {
    std::vector<std::atomic<int>> hits(1000);
    tasc::parallel_for(hits.size(), threads, [&](std::size_t i) { hits[i]++; });
    for (auto& h : hits) EXPECT_EQ(h.load(), 1);
  }
}

TEST(Parallel, ExceptionPropagates) {
  EXPECT_THROW(tasc::parallel_for(100, 2,
                                  [](std::size_t i) {
                                    if (i == 37) throw tasc::InputError("f", "x", "bad");
                                  }),
               tasc::InputError);
}

#include "tasc/core/staging_folder.hpp"

TEST(StagingFolder, AppearsOnlyOnCommitAndReplacesOnRequest) {
  TempDir dir;
  const fs::path out = dir / "result";
  {
    tasc::StagingFolder s(out, false);
    tasc::write_file_atomically(s.path() / "a.txt", "1");
    EXPECT_FALSE(fs::exists(out));
  }  // abandoned: nothing left
  EXPECT_TRUE(fs::is_empty(dir.path()));
  {
    tasc::StagingFolder s(out, false);
    tasc::write_file_atomically(s.path() / "a.txt", "1");
    s.commit();
  }
  EXPECT_EQ(tasc::test::slurp(out / "a.txt"), "1");
  EXPECT_THROW(tasc::StagingFolder(out, false), tasc::OutputError);
  {
    tasc::StagingFolder s(out, true);
    tasc::write_file_atomically(s.path() / "b.txt", "2");
    // abandoned replacement: the earlier result stays whole
  }
  EXPECT_TRUE(fs::exists(out / "a.txt"));
  {
    tasc::StagingFolder s(out, true);
    tasc::write_file_atomically(s.path() / "b.txt", "2");
    s.commit();
  }
  EXPECT_FALSE(fs::exists(out / "a.txt"));
  EXPECT_EQ(tasc::test::slurp(out / "b.txt"), "2");
  int entries = 0;
  for (auto& e : fs::directory_iterator(dir.path())) (void)e, ++entries;
  EXPECT_EQ(entries, 1);  // no temporaries left behind
}

TEST(Json, NumberOutOfRangeIsBadInput) {
  EXPECT_THROW(tasc::parse_json("{\"a\": 1e999}", "big.json"), tasc::InputError);
}
