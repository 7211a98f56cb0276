// tasc build-graph end to end on the committed 160x120 fixtures: relations.csv, per-scene
// folders, determinism across thread counts, and bad input (malformed recorded reply, missing
// reply, unreachable server, bad flags): one stderr line, the documented exit code, no output.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <map>

#include "support/test_support.hpp"
#include "tasc/core/csv.hpp"
#include "tasc/scene/scene_io.hpp"

namespace tasc::test {
namespace {

namespace fs = std::filesystem;

const fs::path kFixtures = fs::path(TASC_SOURCE_DIR) / "tests/data/synth";

std::map<std::string, std::string> folder_bytes(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) files[fs::relative(e.path(), root).string()] = slurp(e.path());
  return files;
}

// A copy of one fixture scene that a test may change.
fs::path copy_fixture(const TempDir& dir, const std::string& name) {
  const fs::path to = dir / ("in/" + name);
  fs::create_directories(to.parent_path());
  fs::copy(kFixtures / name, to, fs::copy_options::recursive);
  return to;
}

TEST(CliBuildGraph, OracleOnTheFixtureDatasetScoresEveryScene) {
  TempDir dir;
  const RunResult r = run_tasc({"build-graph", "--dataset", kFixtures.string(), "--out",
                                (dir / "out").string(), "--vlm", "oracle", "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const CsvTable t = read_csv_file(dir / "out/relations.csv");
  ASSERT_EQ(t.rows.size(), 5u);  // 4 scenes + the summary row
  for (const char* scene :
       {"banana-plate-top", "clutter-6", "hammer-peg-exact", "marker-mug-oblique"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / scene / "graph.json")) << scene;
    EXPECT_TRUE(fs::exists(dir / "out" / scene / "grounding.png")) << scene;
  }
  int scenes = 0;
  for (const auto& row : t.rows) {
    if (row.fields[t.column("kind")] != "scene") continue;
    ++scenes;
    const double n = t.number(row, t.column("n_objects")),
                 k = t.number(row, t.column("n_relations_kept"));
    EXPECT_DOUBLE_EQ(t.number(row, t.column("rel_rr")), 1.0 - k / (n * (n - 1)));
    EXPECT_EQ(row.fields[t.column("rel_success")], "1") << row.fields[t.column("scene")];
    EXPECT_EQ(row.fields[t.column("aff_success")], "1") << row.fields[t.column("scene")];
  }
  EXPECT_EQ(scenes, 4);
  const auto& summary = t.rows.back();
  EXPECT_EQ(summary.fields[t.column("kind")], "summary");
  EXPECT_DOUBLE_EQ(t.number(summary, t.column("rel_success")), 1.0);  // Rel-SR
  EXPECT_EQ(summary.fields[t.column("dataset")], "synth");
}

TEST(CliBuildGraph, SameOutputForAnyThreadCount) {
  TempDir dir;
  for (const char* threads : {"1", "2"}) {
    const RunResult r = run_tasc({"build-graph", "--dataset", kFixtures.string(), "--out",
                                  (dir / (std::string("t") + threads)).string(), "--vlm", "oracle",
                                  "--segmentation", "geometric", "--threads", threads});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  auto a = folder_bytes(dir / "t1"), b = folder_bytes(dir / "t2");
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.size(), b.size());
  for (const auto& [name, bytes] : a) {
    if (name.size() > 4 && name.substr(name.size() - 4) == ".png" &&
        name.find("graph.png") != std::string::npos)
      continue;
    if (name.size() >= 8 && name.substr(name.size() - 8) == "run.json") {
      // run.json: identical except the wall-clock stage times (docs/perception.md).
      ASSERT_TRUE(b.count(name)) << name;
      auto ja = nlohmann::json::parse(bytes), jb = nlohmann::json::parse(b[name]);
      ASSERT_TRUE(ja.contains("timings_s")) << name;
      ja.erase("timings_s");
      jb.erase("timings_s");
      EXPECT_EQ(ja, jb) << name;
      continue;
    }
    EXPECT_TRUE(b.count(name) && b[name] == bytes) << name;
  }
}

TEST(CliBuildGraph, NoVlmOnARealStyleCaptureWritesNodesOnly) {
  TempDir dir;
  const fs::path scene = kFixtures / "clutter-6";
  const RunResult r =
      run_tasc({"build-graph", "--scene", scene.string(), "--out", (dir / "out").string(), "--vlm",
                "none", "--segmentation", "geometric"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string graph = slurp(dir / "out/clutter-6/graph.json");
  EXPECT_NE(graph.find("\"id\": \"object_0\""), std::string::npos);
  EXPECT_NE(graph.find("\"edges\": []"), std::string::npos);
}

// run.json and the debug log say which heap policy the times were taken with: the thresholds set,
// or the user's malloc setting kept (docs/architecture.md, "Heap policy").
TEST(CliBuildGraph, RunJsonRecordsTheHeapPolicy) {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const std::string saved = tunables ? tunables : "";
  const auto policy_of_a_run = [](const TempDir& dir, const char* name) {
    const RunResult r = run_tasc({"build-graph", "--scene", (kFixtures / "clutter-6").string(),
                                  "--out", (dir / name).string(), "--vlm", "none", "--segmentation",
                                  "geometric", "--log-level", "debug"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const auto run = nlohmann::json::parse(slurp(dir / name / "clutter-6/run.json"));
    const std::string policy = run.value("heap_policy", std::string("(none)"));
    const std::string pages = run.value("heap_huge_pages", std::string("(none)"));
    EXPECT_NE(r.err.find("heap policy: " + policy + ", huge pages: " + pages), std::string::npos)
        << r.err;
    // Huge pages are advised only with the thresholds applied: a user's malloc setting is kept
    // whole.
    if (policy != "applied") {
      EXPECT_EQ(pages, "not-set");
    }
    return policy;
  };
  TempDir dir;
  ASSERT_EQ(unsetenv("GLIBC_TUNABLES"), 0);
  const std::string plain = policy_of_a_run(dir, "plain");
  const bool malloc_variables = user_set_malloc();  // GLIBC_TUNABLES is unset here
  ASSERT_EQ(setenv("GLIBC_TUNABLES", "glibc.malloc.check=0", 1), 0);
  const std::string user = policy_of_a_run(dir, "user");
  if (tunables)
    setenv("GLIBC_TUNABLES", saved.c_str(), 1);
  else
    unsetenv("GLIBC_TUNABLES");
  EXPECT_EQ(user, "user-tunables");
  if (malloc_variables) GTEST_SKIP() << "a MALLOC_*_ variable is set in the test's environment";
  EXPECT_EQ(plain, kAddressSanitizer ? "rejected" : "applied");
}

TEST(CliBuildGraph, MalformedRecordedReplyIsExit3NamingTheFileAndWritesNothing) {
  TempDir dir;
  const fs::path scene = copy_fixture(dir, "clutter-6");
  spit(scene / "vlm/scene.txt",
       "<output1>\n0-can\n1-bowl\n</output1>\n<output2>\n0-place-7\n</output2>\n");
  const RunResult r =
      run_tasc({"build-graph", "--scene", scene.string(), "--out", (dir / "out").string()});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("vlm/scene.txt"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("target index 7"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out/clutter-6"));
}

TEST(CliBuildGraph, MissingRecordedReplyIsExit3) {
  TempDir dir;
  const fs::path scene = copy_fixture(dir, "clutter-6");
  const RunResult r = run_tasc({"build-graph", "--scene", scene.string(), "--out",
                                (dir / "out").string(), "--vlm", "recorded"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("no recorded VLM reply"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out/clutter-6"));
}

TEST(CliBuildGraph, RecordedRepliesAreMatchedToObjectsByTheirPointHints) {
  // A hand-written reply that names the objects differently from the masks and points at them
  // (Qwen-VL style); the points are the masks' centroids, computed here from the scene itself.
  TempDir dir;
  const fs::path scene = copy_fixture(dir, "marker-mug-oblique");
  const Scene loaded = load_scene(scene);
  auto centroid = [&](const std::string& name) {
    for (const auto& m : loaded.masks) {
      if (m.object != name) continue;
      double su = 0, sv = 0, n = 0;
      for (int v = 0; v < m.height_px; ++v)
        for (int u = 0; u < m.width_px; ++u)
          if (m.mask[static_cast<std::size_t>(v * m.width_px + u)]) su += u, sv += v, n += 1;
      return "[" + std::to_string(static_cast<int>(su / n)) + ", " +
             std::to_string(static_cast<int>(sv / n)) + "]";
    }
    ADD_FAILURE() << "no mask " << name;
    return std::string("[0, 0]");
  };
  spit(scene / "vlm/scene.txt", "<output1>\n0-black felt pen " + centroid("marker") +
                                    "\n1-coffee cup " + centroid("mug") +
                                    "\n</output1>\n<output2>\n0-put into-1\n</output2>\n");
  spit(scene / "vlm/constraints/black_felt_pen__coffee_cup.txt", "<output>[[0, 2, 1]]</output>");
  RunResult r = run_tasc({"build-graph", "--scene", scene.string(), "--out", (dir / "rec").string(),
                          "--vlm", "recorded", "--segmentation", "masks"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string graph = slurp(dir / "rec/marker-mug-oblique/graph.json");
  EXPECT_NE(graph.find("\"actor\": \"black_felt_pen\""), std::string::npos) << graph;
  EXPECT_NE(graph.find("\"action\": \"put into\""), std::string::npos);
  EXPECT_NE(graph.find("\"target\": \"coffee_cup\""), std::string::npos);
  // The recorded pair is the true marker -> mug relation: Rel-SR counts it (names do not matter).
  const CsvTable t = read_csv_file(dir / "rec/relations.csv");
  EXPECT_EQ(t.rows[0].fields[t.column("rel_success")], "1");
  // Without hints and with other names nothing can be grounded: a warning, not an error.
  spit(scene / "vlm/scene.txt",
       "<output1>\n0-black felt pen\n1-coffee cup\n</output1>\n<output2>\n0-put "
       "into-1\n</output2>\n");
  r = run_tasc({"build-graph", "--scene", scene.string(), "--out", (dir / "rec2").string(), "--vlm",
                "recorded", "--segmentation", "masks"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("could not be grounded"), std::string::npos);
}

TEST(CliBuildGraph, UnreachableServerIsExit1AndWritesNothing) {
  TempDir dir;
  const RunResult r =
      run_tasc({"build-graph", "--scene", (kFixtures / "clutter-6").string(), "--out",
                (dir / "out").string(), "--vlm", "openai", "--vlm-base-url",
                "http://127.0.0.1:9/v1", "--vlm-timeout", "0.5", "--vlm-retries", "0"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("127.0.0.1:9"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out/clutter-6"));
  EXPECT_FALSE(fs::exists(kFixtures / "clutter-6/vlm"));  // nothing cached into the fixture
}

TEST(CliBuildGraph, UsageErrorsAreExit2) {
  TempDir dir;
  const std::string out = (dir / "out").string();
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"build-graph", "--out", out},
           {"build-graph", "--scene", (kFixtures / "clutter-6").string(), "--dataset",
            kFixtures.string(), "--out", out},
           {"build-graph", "--scene", (kFixtures / "clutter-6").string(), "--out", out, "--vlm",
            "gpt5"},
           {"build-graph", "--scene", (kFixtures / "clutter-6").string(), "--out", out,
            "--segmentation", "sam"},
           {"build-graph", "--scene", (kFixtures / "clutter-6").string(), "--out", out,
            "--oracle-drop", "1.5"}}) {
    const RunResult r = run_tasc(args);
    EXPECT_EQ(r.exit_code, 2) << args.back() << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir / "out/clutter-6"));
  }
}

TEST(CliBuildGraph, MissingSceneFolderIsExit3) {
  TempDir dir;
  const RunResult r = run_tasc({"build-graph", "--scene", (dir / "nope").string(), "--out",
                                (dir / "out").string(), "--vlm", "oracle"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("nope"), std::string::npos);
}

}  // namespace
}  // namespace tasc::test
