// tasc replay end to end: thread-count and shard invariance of trials.csv, open-loop mode, errors.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "support/test_support.hpp"
#include "tasc/core/formats.hpp"

namespace tasc {
namespace {

using test::run_tasc;
using test::slurp;

const std::string kData = std::string(TASC_SOURCE_DIR) + "/tests/data/synth";
const std::string kHeader = csv_header_line(trials_csv_header()) + "\n";

std::vector<std::string> study(const std::string& out) {
  return {"replay",      "--dataset", kData,    "--users", "3",     "--methods", "teleop,tasc,vosa",
          "--timeout-s", "30",        "--seed", "5",       "--out", out};
}

// With collisions on and off (the default): the contact checks keep the study deterministic.
void expect_thread_and_shard_invariance(const std::string& collisions) {
  SCOPED_TRACE("--collisions " + collisions);
  test::TempDir dir;
  const auto with_flag = [&](const std::string& out) {
    auto args = study(out);
    args.insert(args.end(), {"--collisions", collisions});
    return args;
  };
  const auto one = (dir.path() / "t1").string(), two = (dir.path() / "t2").string();
  auto a = with_flag(one);
  a.insert(a.end(), {"--threads", "1"});
  auto b = with_flag(two);
  b.insert(b.end(), {"--threads", "2"});
  const auto ra = run_tasc(a), rb = run_tasc(b);
  ASSERT_EQ(ra.exit_code, 0) << ra.err;
  ASSERT_EQ(rb.exit_code, 0) << rb.err;
  const std::string t1 = slurp(one + "/trials.csv");
  EXPECT_EQ(t1, slurp(two + "/trials.csv"));
  // 3 tasks (fixtures) x 3 methods x 3 users, plus the header.
  EXPECT_EQ(test::count_lines(t1), 28u);
  EXPECT_EQ(t1.substr(0, kHeader.size()), kHeader);
  // The contact checks are exercised: the fixtures' collision-blind users disturb some scenes.
  EXPECT_EQ(t1.find(",disturbed,") != std::string::npos, collisions == "on");

  for (const std::string i : {"1", "2"}) {
    auto s = with_flag((dir.path() / ("s" + i)).string());
    s.insert(s.end(), {"--shard", i + "/2", "--threads", "2"});
    const auto r = run_tasc(s);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_LT(test::count_lines(slurp((dir.path() / "s1/trials.csv").string())), 28u);
  const auto m = run_tasc({"replay", "--merge", (dir.path() / "s2/trials.csv").string(),
                           (dir.path() / "s1/trials.csv").string(), "--out",
                           (dir.path() / "merged").string()});
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_EQ(slurp((dir.path() / "merged/trials.csv").string()), t1);
  // Merging a shard with itself is an error naming the file, and writes nothing.
  const auto d =
      run_tasc({"replay", "--merge", (dir.path() / "s1/trials.csv").string(),
                (dir.path() / "s1/trials.csv").string(), "--out", (dir.path() / "dup").string()});
  EXPECT_EQ(d.exit_code, 3);
  EXPECT_NE(d.err.find("s1/trials.csv"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "dup"));
}

TEST(CliReplay, TrialsCsvIsIdenticalForAnyThreadCountAndShardSplit) {
  expect_thread_and_shard_invariance("off");
  expect_thread_and_shard_invariance("on");
}

TEST(CliReplay, TheRealRobotTasksAreIdenticalForAnyThreadCountAndShardSplit) {
  // Issue 19: scale-fruits (a sequence of two relations), insert-tube and open-drawer (the
  // articulated front) with joystick users, the three methods of the paper's real study.
  test::TempDir dir;
  const auto data = dir.path() / "real";
  for (const std::string task : {"scale-fruits", "insert-tube", "open-drawer"}) {
    const auto r = run_tasc({"synth", "--task", task, "--seed", "3", "--width", "160", "--height",
                             "120", "--out", (data / (task + "-3")).string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const auto run = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = {"replay",
                                     "--dataset",
                                     data.string(),
                                     "--users",
                                     "2",
                                     "--methods",
                                     "teleop,maxent-ioc,tasc",
                                     "--user-model",
                                     "joystick",
                                     "--timeout-s",
                                     "40",
                                     "--out",
                                     (dir.path() / out).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = run_tasc(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return slurp((dir.path() / out / "trials.csv").string());
  };
  const std::string one = run("t1", {"--threads", "1"});
  EXPECT_EQ(one, run("t2", {"--threads", "2"}));
  EXPECT_EQ(test::count_lines(one), 19u);  // 3 tasks x 3 methods x 2 users + header
  run("s1", {"--shard", "1/2", "--threads", "2"});
  run("s2", {"--shard", "2/2", "--threads", "1"});
  const auto m = run_tasc({"replay", "--merge", (dir.path() / "s2/trials.csv").string(),
                           (dir.path() / "s1/trials.csv").string(), "--out",
                           (dir.path() / "merged").string()});
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_EQ(slurp((dir.path() / "merged/trials.csv").string()), one);
}

TEST(CliReplay, OpenLoopReplaysAWrittenTraceWithItsMethod) {
  test::TempDir dir;
  auto s = std::vector<std::string>{
      "replay", "--dataset", kData,        "--users",  "1",     "--methods",
      "tasc",   "--tasks",   "marker-mug", "--traces", "--out", (dir.path() / "study").string()};
  const auto r = run_tasc(s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::filesystem::path trace;
  for (const auto& e : std::filesystem::directory_iterator(dir.path() / "study/traces"))
    trace = e.path();
  ASSERT_FALSE(trace.empty());
  // No --method: the recorded one (tasc, from the file name) reproduces the path exactly.
  const auto o = run_tasc({"replay", "--trace", trace.string(), "--scene",
                           kData + "/marker-mug-oblique", "--out", (dir.path() / "open").string()});
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_NE(o.out.find("max 0 m"), std::string::npos) << o.out;
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "open/replayed.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "open/replay.json"));
  EXPECT_NE(slurp((dir.path() / "open/replay.json").string()).find("\"method\": \"tasc\""),
            std::string::npos);
  // With another method the same keys give another path, and the deviation says so.
  const auto t =
      run_tasc({"replay", "--trace", trace.string(), "--scene", kData + "/marker-mug-oblique",
                "--method", "teleop", "--out", (dir.path() / "teleop").string()});
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_EQ(t.out.find("max 0 m"), std::string::npos) << t.out;
}

// Issue 16 end to end: a closed-loop trial exported to the authors' format, imported and replayed
// in both modes from the IK start (the export drops the joints).
TEST(CliReplay, ExportedRecordingReplaysInCommandsAndTrackModeFromTheIkStart) {
  test::TempDir dir;
  const auto r =
      run_tasc({"replay", "--dataset", kData, "--users", "1", "--methods", "tasc", "--tasks",
                "marker-mug", "--traces", "--out", (dir.path() / "study").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::filesystem::path trace;
  for (const auto& e : std::filesystem::directory_iterator(dir.path() / "study/traces"))
    trace = e.path();
  const std::string rec = (dir.path() / "rec.csv").string();
  const auto x =
      run_tasc({"export", "--trace", trace.string(), "--format", "tasc-recording", "--out", rec});
  ASSERT_EQ(x.exit_code, 0) << x.err;
  EXPECT_EQ(slurp(rec).rfind("frame_id,time_elapsed,", 0), 0u);
  EXPECT_EQ(slurp(rec).find("q1"), std::string::npos);  // pose only
  // Exporting over an existing file needs --overwrite.
  EXPECT_EQ(run_tasc({"export", "--trace", trace.string(), "--out", rec}).exit_code, 2);

  const auto c = run_tasc({"replay", "--trace", rec, "--replay-mode", "commands", "--method",
                           "tasc", "--scene", kData + "/marker-mug-oblique", "--out",
                           (dir.path() / "commands").string()});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto jc = nlohmann::json::parse(slurp((dir.path() / "commands/replay.json").string()));
  EXPECT_EQ(jc["format"], "tasc-recording");
  EXPECT_EQ(jc["start"]["source"], "ik-of-first-pose");
  EXPECT_LE(jc["max_deviation_m"].get<double>(), 1e-6);
  EXPECT_LE(jc["max_rotation_deviation_rad"].get<double>(), 1e-6);

  const auto t = run_tasc({"replay", "--trace", rec, "--replay-mode", "track", "--out",
                           (dir.path() / "track").string()});
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const auto jt = nlohmann::json::parse(slurp((dir.path() / "track/replay.json").string()));
  EXPECT_LE(jt["track"]["max_position_error_m"].get<double>(), 1e-3);
  EXPECT_EQ(jt["track"]["feasible"], true);
  EXPECT_TRUE(jt["track"]["first_frame_not_followed"].is_null());
  const std::string per_frame = slurp((dir.path() / "track/replayed.csv").string());
  EXPECT_EQ(per_frame.rfind("frame,t_s,log_x,", 0), 0u);
  EXPECT_EQ(test::count_lines(per_frame), test::count_lines(slurp(rec)));
  std::printf("[ measured ] cli round trip: commands %.3g m / %.3g rad; track max %.3g m\n",
              jc["max_deviation_m"].get<double>(), jc["max_rotation_deviation_rad"].get<double>(),
              jt["track"]["max_position_error_m"].get<double>());
}

TEST(CliReplay, BadFlagsAreUsageErrorsAndWriteNothing) {
  test::TempDir dir;
  const auto out = (dir.path() / "x").string();
  for (const auto& extra : std::vector<std::vector<std::string>>{{"--shard", "3/2"},
                                                                 {"--methods", "autopilot"},
                                                                 {"--users", "0"},
                                                                 {"--user-model", "mouse"},
                                                                 {"--collisions", "maybe"},
                                                                 {"--tasks", "juggle"},
                                                                 {"--timeout-s", "-1"}}) {
    auto a = study(out);
    a.insert(a.end(), extra.begin(), extra.end());
    const auto r = run_tasc(a);
    EXPECT_EQ(r.exit_code, 2) << extra[0] << ": " << r.err;
    EXPECT_EQ(test::count_lines(r.err), 1u) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << extra[0];
  }
}

// The prepared-scene cache (issue 21): two processes that start together on an empty cache both
// prepare and store every scene; a third run reads them all; trials.csv and run.json are
// byte-identical across the three and to a run without the cache.
TEST(CliReplay, WarmPreparedCacheGivesTheColdRunsOutputsAndConcurrentWritersAreSafe) {
  test::TempDir dir;
  const std::string cache = (dir.path() / "cache").string();
  const auto args = [&](const std::string& name, bool cached) {
    auto a = study((dir.path() / name).string());
    if (cached)
      a.insert(a.end(), {"--prepared-cache", cache});
    else
      a.push_back("--no-prepared-cache");
    return a;
  };
  // Both cold runs at once, through one shell that starts them in the background and waits.
  std::string both;
  for (const std::string name : {"cold1", "cold2"}) {
    std::string cmd = "'" + test::tasc_binary() + "'";
    for (const std::string& x : args(name, true)) cmd += " '" + x + "'";
    both += "( " + cmd + " 2>'" + (dir.path() / (name + ".err")).string() + "'; echo $? >'" +
            (dir.path() / (name + ".rc")).string() + "' ) & ";
  }
  ASSERT_EQ(std::system((both + "wait").c_str()), 0);
  for (const std::string name : {"cold1", "cold2"})
    ASSERT_EQ(slurp((dir.path() / (name + ".rc")).string()), "0\n")
        << slurp((dir.path() / (name + ".err")).string());
  const auto warm = run_tasc(args("warm", true));
  ASSERT_EQ(warm.exit_code, 0) << warm.err;
  const auto none = run_tasc(args("none", false));
  ASSERT_EQ(none.exit_code, 0) << none.err;
  // Every entry the concurrent writers left is valid: the warm run read all 3 scenes with a task
  // from them.
  EXPECT_NE(warm.err.find("3 of 3 scenes read from it, 0 stored"), std::string::npos) << warm.err;
  std::size_t entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(cache))
    entries += e.path().extension() == ".zst";
  EXPECT_EQ(entries, 3u);  // one per scene, no temporary left behind
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(cache),
                          std::filesystem::directory_iterator()),
            3);
  for (const std::string file : {"/trials.csv", "/run.json"}) {
    const std::string reference = slurp((dir.path() / "none").string() + file);
    ASSERT_FALSE(reference.empty());
    for (const std::string name : {"cold1", "cold2", "warm"})
      EXPECT_EQ(slurp((dir.path() / name).string() + file), reference) << name << file;
  }
  // A corrupted entry: one warning naming it, the scene prepared again, the same outputs.
  const auto first = *std::filesystem::directory_iterator(cache);
  std::string bytes = slurp(first.path());
  bytes.back() = static_cast<char>(bytes.back() ^ 0x5a);  // its content checksum
  test::spit(first.path(), bytes);
  const auto again = run_tasc(args("again", true));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.err.find(first.path().filename().string()), std::string::npos) << again.err;
  EXPECT_NE(again.err.find("2 of 3 scenes read from it, 1 stored"), std::string::npos) << again.err;
  EXPECT_EQ(slurp((dir.path() / "again/trials.csv").string()),
            slurp((dir.path() / "none/trials.csv").string()));
}

}  // namespace
}  // namespace tasc
