// build-graph over a dataset in shards (issue 17, docs/cluster.md): the scenes split by
// --shard i/n (or the Slurm array variables, --shard auto), their relations.csv files merged
// with --merge, give the same graphs and the same relations.csv as one unsharded build.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>

#include "support/test_support.hpp"

namespace tasc {
namespace {

namespace fs = std::filesystem;
using test::run_tasc;
using test::slurp;

const std::string kData = std::string(TASC_SOURCE_DIR) + "/tests/data/synth";

std::vector<std::string> build(const fs::path& out, std::vector<std::string> more = {}) {
  std::vector<std::string> a = {"build-graph",    "--dataset", kData,   "--vlm",     "oracle",
                                "--segmentation", "masks",     "--out", out.string()};
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

TEST(CliShardGraphs, ShardedBuildAndMergeEqualOneBuild) {
  test::TempDir dir;
  const auto all = run_tasc(build(dir / "all"));
  ASSERT_EQ(all.exit_code, 0) << all.err;
  const std::string whole = slurp(dir / "all/relations.csv");
  ASSERT_GT(test::count_lines(whole), 2);  // scene rows and the summary row

  ASSERT_EQ(run_tasc(build(dir / "sh", {"--shard", "1/2"})).exit_code, 0);
  // Shard 2/2 from the Slurm array variables: task 8 of --array=7-8.
  ::setenv("SLURM_ARRAY_TASK_ID", "8", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "7", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "2", 1);
  const auto second = run_tasc(build(dir / "sh", {"--shard", "auto"}));
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_MIN");
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  ASSERT_EQ(second.exit_code, 0) << second.err;
  const fs::path s1 = dir / "sh/relations.shard-1-of-2.csv",
                 s2 = dir / "sh/relations.shard-2-of-2.csv";
  ASSERT_TRUE(fs::exists(s1) && fs::exists(s2));
  EXPECT_FALSE(fs::exists(dir / "sh/relations.csv"));
  // Every scene in exactly one shard: the shards' scene rows add up to the whole's.
  EXPECT_EQ(test::count_lines(slurp(s1)) + test::count_lines(slurp(s2)) - 4,
            test::count_lines(whole) - 2);

  const auto m = run_tasc(
      {"build-graph", "--merge", s2.string(), s1.string(), "--out", (dir / "sh").string()});
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_EQ(slurp(dir / "sh/relations.csv"), whole);
  for (const auto& e : fs::directory_iterator(dir / "all"))
    if (e.is_directory()) {
      EXPECT_EQ(slurp(dir / "sh" / e.path().filename() / "graph.json"),
                slurp(e.path() / "graph.json"));
    }

  // A scene in two files is bad input naming both; --shard needs --dataset.
  const auto twice = run_tasc(
      {"build-graph", "--merge", s1.string(), s1.string(), "--out", (dir / "dup").string()});
  EXPECT_EQ(twice.exit_code, 3);
  EXPECT_NE(twice.err.find("also in " + s1.string()), std::string::npos) << twice.err;
  EXPECT_FALSE(fs::exists(dir / "dup/relations.csv"));
  const auto no_dataset =
      run_tasc({"build-graph", "--scene", kData + "/marker-mug-oblique", "--vlm", "oracle",
                "--shard", "1/2", "--out", (dir / "x").string()});
  EXPECT_EQ(no_dataset.exit_code, 2);
  EXPECT_NE(no_dataset.err.find("--shard"), std::string::npos) << no_dataset.err;
}

}  // namespace
}  // namespace tasc
