// tasc synth end to end: byte-identical folders for the same arguments (any thread count),
// different for another seed, usage errors (exit 2), bad manifests (exit 3), refusing to
// overwrite (exit 1), manifests generating every scene.
#include <gtest/gtest.h>

#include <algorithm>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace tasc::test {
namespace {

namespace fs = std::filesystem;

std::map<std::string, std::string> folder_bytes(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) files[fs::relative(e.path(), root).string()] = slurp(e.path());
  return files;
}

std::vector<std::string> small(const fs::path& out, const std::string& seed) {
  return {"synth", "--out",   out.string(), "--seed",   seed, "--n-objects",
          "4",     "--width", "96",         "--height", "72"};
}

TEST(CliSynth, SameArgumentsGiveByteIdenticalFiles) {
  TempDir dir;
  auto a = small(dir / "a", "7"), b = small(dir / "b", "7"), c = small(dir / "c", "8");
  a.insert(a.end(), {"--threads", "1"});
  b.insert(b.end(), {"--threads", "2"});
  for (const auto& args : {a, b, c}) {
    const RunResult r = run_tasc(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  // The scene id is the folder name; give b the same name by writing to a sibling "a" folder.
  const RunResult r =
      run_tasc({"synth", "--out", (dir / "again" / "a").string(), "--seed", "7", "--n-objects", "4",
                "--width", "96", "--height", "72", "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto fa = folder_bytes(dir / "a"), fa2 = folder_bytes(dir / "again" / "a"),
             fc = folder_bytes(dir / "c");
  ASSERT_GE(fa.size(), 4u);  // scene.json, rgb.png, depth.png, labels.png
  EXPECT_EQ(fa, fa2);
  // b differs only in the id (its folder name) inside scene.json; the images are identical.
  const auto fb = folder_bytes(dir / "b");
  for (const char* img : {"rgb.png", "depth.png", "labels.png"})
    EXPECT_EQ(fa.at(img), fb.at(img)) << img;
  EXPECT_NE(fa.at("rgb.png"), fc.at("rgb.png"));
  EXPECT_NE(fa.at("depth.png"), fc.at("depth.png"));

  const auto j = nlohmann::json::parse(fa.at("scene.json"));
  const std::string text = j.dump();
  EXPECT_NE(text.find("\"seed\":\"7\""), std::string::npos) << text.substr(0, 400);
  EXPECT_NE(text.find("--n-objects 4"), std::string::npos);
}

TEST(CliSynth, TaskScenesHaveTheSixObjects) {
  TempDir dir;
  const RunResult r =
      run_tasc({"synth", "--out", (dir / "s").string(), "--task", "marker-mug", "--seed", "3",
                "--camera", "oblique", "--width", "80", "--height", "60", "--no-noise"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string text = slurp(dir / "s" / "scene.json");
  for (const char* obj :
       {"\"plate\"", "\"peg_block\"", "\"banana\"", "\"hammer\"", "\"mug\"", "\"marker\""})
    EXPECT_NE(text.find(obj), std::string::npos) << obj;
  EXPECT_NE(text.find("--no-noise"), std::string::npos);
}

TEST(CliSynth, BadFlagsAreUsageErrors) {
  TempDir dir;
  const std::string out = (dir / "x").string();
  const std::vector<std::vector<std::string>> bad = {
      {"synth", "--out", out, "--task", "cook-dinner"},
      {"synth", "--out", out, "--objects", "mug,nail"},
      {"synth", "--out", out, "--objects", "mug,,can"},
      {"synth", "--out", out, "--n-objects", "1"},
      {"synth", "--out", out, "--n-objects", "0"},
      {"synth", "--out", out, "--n-objects", "99"},
      {"synth", "--out", out},
      {"synth", "--out", out, "--task", "marker-mug", "--objects", "mug"},
      {"synth", "--out", out, "--task", "marker-mug", "--camera", "side"},
      {"synth", "--out", out, "--task", "marker-mug", "--width", "0"},
      {"synth", "--out", out, "--task", "marker-mug", "--height", "abc"},
      {"synth", "--out", out, "--task", "marker-mug", "--seed", "-1"},
      {"synth", "--task", "marker-mug"},
  };
  for (const auto& args : bad) {
    const RunResult r = run_tasc(args);
    EXPECT_EQ(r.exit_code, 2) << args.back() << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir / "x")) << args.back();
  }
}

TEST(CliSynth, RefusesToOverwriteUnlessAsked) {
  TempDir dir;
  auto args = small(dir / "s", "1");
  ASSERT_EQ(run_tasc(args).exit_code, 0);
  const RunResult again = run_tasc(args);
  EXPECT_EQ(again.exit_code, 1) << again.err;
  args.push_back("--overwrite");
  EXPECT_EQ(run_tasc(args).exit_code, 0);
}

TEST(CliSynth, ManifestGeneratesEveryScene) {
  TempDir dir;
  spit(dir / "m.json", R"({"name": "tiny", "defaults": {"width": 64, "height": 48},
    "scenes": [{"id": "a", "seed": 1, "task": "banana-plate"},
               {"id": "b", "seed": 2, "n_objects": 3, "camera": "oblique", "noise": false},
               {"id": "c", "seed": 3, "objects": ["can", "bowl"]}]})");
  const RunResult r = run_tasc({"synth", "--manifest", (dir / "m.json").string(), "--out",
                                (dir / "out").string(), "--threads", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* id : {"a", "b", "c"})
    EXPECT_TRUE(fs::exists(dir / "out" / id / "scene.json")) << id;
  EXPECT_NE(r.err.find("[3/3]"), std::string::npos) << r.err;
  EXPECT_NE(slurp(dir / "out" / "b" / "scene.json").find("\"tiny\""), std::string::npos);

  // Same manifest, one thread, elsewhere: byte-identical.
  const RunResult r1 = run_tasc({"synth", "--manifest", (dir / "m.json").string(), "--out",
                                 (dir / "out1").string(), "--threads", "1"});
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  EXPECT_EQ(folder_bytes(dir / "out"), folder_bytes(dir / "out1"));

  // Bad manifests: exit 3 naming the field; per-scene flags with --manifest: exit 2.
  spit(dir / "bad.json",
       R"({"name": "bad", "scenes": [{"id": "a", "seed": -4, "task": "banana-plate"}]})");
  const RunResult b = run_tasc(
      {"synth", "--manifest", (dir / "bad.json").string(), "--out", (dir / "o2").string()});
  EXPECT_EQ(b.exit_code, 3) << b.err;
  EXPECT_NE(b.err.find("/scenes/0/seed"), std::string::npos) << b.err;
  spit(
      dir / "bad2.json",
      R"({"name": "bad", "scenes": [{"id": "a", "seed": 1, "task": "banana-plate", "objects": ["mug"]}]})");
  EXPECT_EQ(run_tasc({"synth", "--manifest", (dir / "bad2.json").string(), "--out",
                      (dir / "o3").string()})
                .exit_code,
            3);
  EXPECT_EQ(run_tasc({"synth", "--manifest", (dir / "m.json").string(), "--out",
                      (dir / "o4").string(), "--seed", "3"})
                .exit_code,
            2);
  EXPECT_EQ(run_tasc({"synth", "--manifest", (dir / "missing.json").string(), "--out",
                      (dir / "o5").string()})
                .exit_code,
            3);
}

TEST(CliSynth, AnUnknownTaskInAManifestIsBadInput) {
  TempDir dir;
  spit(dir / "m.json",
       R"({"name": "bad", "scenes": [{"id": "a", "seed": 1, "task": "open-door"}]})");
  const RunResult r =
      run_tasc({"synth", "--manifest", (dir / "m.json").string(), "--out", (dir / "o").string()});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("/scenes/0/task"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("open-drawer"), std::string::npos) << r.err;  // the known tasks are listed
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o"));
}

TEST(CliSynth, ADrawerWhoseHingeAxisIsNotAUnitVectorIsBadInput) {
  // A written open-drawer scene, its hinge axis scaled by 1.1: replaying it is bad input naming
  // the field.
  TempDir dir;
  const auto scene = dir / "data" / "open-drawer-1";
  const RunResult g = run_tasc({"synth", "--task", "open-drawer", "--seed", "1", "--width", "64",
                                "--height", "48", "--out", scene.string()});
  ASSERT_EQ(g.exit_code, 0) << g.err;
  std::string text = slurp(scene / "scene.json");
  const std::string key = "\"axis_object\": [";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const auto end = text.find(']', at);
  text.replace(at + key.size(), end - at - key.size(), "0.0, 0.0, -1.1");
  spit(scene / "scene.json", text);
  const RunResult r = run_tasc({"replay", "--dataset", (dir / "data").string(), "--users", "1",
                                "--methods", "teleop", "--out", (dir / "study").string()});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("hinge/axis_object"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "study"));
}

TEST(CliSynth, TooManyObjectsFailClearly) {
  TempDir dir;
  std::string plates = "plate";
  for (int i = 0; i < 11; ++i) plates += ",plate";
  const RunResult r = run_tasc({"synth", "--out", (dir / "p").string(), "--objects", plates,
                                "--width", "64", "--height", "48"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("cannot place 12 objects"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "p"));
}

}  // namespace
}  // namespace tasc::test
