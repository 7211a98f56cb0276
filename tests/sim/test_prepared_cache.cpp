// The prepared-scene cache (issue 21): a warm entry gives back exactly the scene the cold
// preparation computed (checked against a preparation without any cache, field by field and
// through the trials run on it), a corrupt, truncated or foreign entry is a miss that is
// recomputed and rewritten, and the key follows the scene's files and the options.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "support/test_support.hpp"
#include "tasc/graph/graph_io.hpp"
#include "tasc/scene/scene_io.hpp"
#include "tasc/sim/dataset_scenes.hpp"
#include "tasc/sim/prepared_cache.hpp"
#include "tasc/sim/replay.hpp"
#include "tasc/vlm/provider.hpp"

namespace tasc {
namespace {

namespace fs = std::filesystem;

const fs::path kScene = fs::path(TASC_SOURCE_DIR) / "tests/data/synth/marker-mug-oblique";

std::shared_ptr<VlmProvider> oracle() {
  return make_vlm_provider({tasc::VlmKind::kOracle, {}, {}});
}

SceneSetupOptions masks_setup() {
  SceneSetupOptions o;
  o.graph.grounding.segmentation = Segmentation::kMasks;
  o.seed = 3;
  o.graph.grounding.seed = 3;
  return o;
}

// A copy of the fixture scene, so that the key tests may change its files.
struct SceneCopy {
  test::TempDir dir;
  fs::path folder = dir / "data" / "marker-mug-oblique";
  SceneCopy() {
    fs::create_directories(folder.parent_path());
    fs::copy(kScene, folder, fs::copy_options::recursive);
  }
};

void expect_same_grasp(const GraspCandidate& a, const GraspCandidate& b) {
  EXPECT_TRUE(a.world_from_grasp.matrix() == b.world_from_grasp.matrix());  // bit for bit
  EXPECT_EQ(a.width_m, b.width_m);
  EXPECT_EQ(a.score, b.score);
  EXPECT_EQ(a.object, b.object);
  EXPECT_EQ(a.contact_depth_m, b.contact_depth_m);
  EXPECT_EQ(a.flipped, b.flipped);
}

void expect_same_scene(const ReplayScene& a, const ReplayScene& b) {
  EXPECT_EQ(graph_to_json_text(a.graph), graph_to_json_text(b.graph));
  ASSERT_EQ(a.graph.world_from_cam.has_value(), b.graph.world_from_cam.has_value());
  if (a.graph.world_from_cam) {
    EXPECT_TRUE(a.graph.world_from_cam->matrix() == b.graph.world_from_cam->matrix());
  }
  EXPECT_EQ(a.node_for_object, b.node_for_object);
  ASSERT_EQ(a.context.node_grasps.size(), b.context.node_grasps.size());
  for (std::size_t n = 0; n < a.context.node_grasps.size(); ++n) {
    ASSERT_EQ(a.context.node_grasps[n].size(), b.context.node_grasps[n].size()) << "node " << n;
    for (std::size_t k = 0; k < a.context.node_grasps[n].size(); ++k)
      expect_same_grasp(a.context.node_grasps[n][k], b.context.node_grasps[n][k]);
  }
  ASSERT_EQ(a.grasp_evidence.size(), b.grasp_evidence.size());
  for (std::size_t n = 0; n < a.grasp_evidence.size(); ++n) {
    EXPECT_EQ(a.grasp_evidence[n].candidates, b.grasp_evidence[n].candidates);
    EXPECT_EQ(a.grasp_evidence[n].world_accepts, b.grasp_evidence[n].world_accepts);
  }
  EXPECT_EQ(a.objects.size(), b.objects.size());
}

std::string trials_of(const ReplayScene& scene) {
  std::vector<TrialResult> results;
  ReplayOptions o;
  o.timeout_s = 30.0;
  for (const auto& [method, name] : kMethodNames)
    results.push_back(
        run_closed_loop_trial(scene, {scene.truth.task, method, scene.id, 11}, o, false));
  return format_trials_csv(results);
}

TEST(PreparedCache, WarmEntryGivesBackTheSceneAColdPreparationComputes) {
  SceneCopy copy;
  const Scene scene = load_scene(copy.folder);
  const auto vlm = oracle();
  const auto reference = prepare_replay_scene(scene, vlm, masks_setup());  // no cache at all
  const PreparedSceneCache cache(copy.dir / "cache");
  const auto cold = prepare_replay_scene(scene, vlm, masks_setup(), &cache);
  EXPECT_EQ(cache.hits(), 0u);
  EXPECT_EQ(cache.stores(), 1u);
  const auto warm = prepare_replay_scene(scene, vlm, masks_setup(), &cache);
  EXPECT_EQ(cache.hits(), 1u);
  EXPECT_EQ(cache.stores(), 1u);
  ASSERT_GT(reference->graph.nodes.size(), 1u);
  expect_same_scene(*reference, *cold);
  expect_same_scene(*reference, *warm);
  EXPECT_EQ(trials_of(*reference), trials_of(*warm));
}

// Replay loads only scene.json when it has a cache (load_replay_scene): a miss decodes the images
// then, a hit never does, and both give the scene a fully loaded one gives.
TEST(PreparedCache, ADescriptionOnlySceneIsPreparedAsTheFullSceneOnAMissAndOnAHit) {
  SceneCopy copy;
  const Scene full = load_scene(copy.folder);
  const Scene description = load_replay_scene(copy.folder, /*prepared_cache=*/true);
  ASSERT_TRUE(scene_has_images(full));
  ASSERT_FALSE(scene_has_images(description));
  EXPECT_TRUE(scene_has_images(load_replay_scene(copy.folder, /*prepared_cache=*/false)));
  const auto vlm = oracle();
  const auto reference = prepare_replay_scene(full, vlm, masks_setup());
  const PreparedSceneCache cache(copy.dir / "cache");
  const auto miss = prepare_replay_scene(description, vlm, masks_setup(), &cache);
  EXPECT_EQ(cache.stores(), 1u);
  const auto hit = prepare_replay_scene(description, vlm, masks_setup(), &cache);
  EXPECT_EQ(cache.hits(), 1u);
  expect_same_scene(*reference, *miss);
  expect_same_scene(*reference, *hit);
  EXPECT_EQ(trials_of(*reference), trials_of(*hit));
}

TEST(PreparedCache, CorruptTruncatedOrForeignEntriesAreMissesAndAreRecomputed) {
  SceneCopy copy;
  const Scene scene = load_scene(copy.folder);
  const auto vlm = oracle();
  const auto reference = prepare_replay_scene(scene, vlm, masks_setup());
  const PreparedSceneCache cache(copy.dir / "cache");
  prepare_replay_scene(scene, vlm, masks_setup(), &cache);
  const std::string key =
      prepared_scene_key(prepared_scene_key_material(scene, "oracle", masks_setup()));
  const fs::path entry = cache.entry_path(key);
  ASSERT_TRUE(fs::is_regular_file(entry));
  const std::string good = test::slurp(entry);
  ASSERT_TRUE(cache.load(key, scene.id).has_value());

  // A changed byte of the content checksum (a byte changed elsewhere may leave the content, and
  // so the entry, intact: zstd ignores some bits of its tables).
  std::string flipped = good;
  flipped.back() = static_cast<char>(flipped.back() ^ 0x10);
  const std::string truncated = good.substr(0, good.size() - 7);
  // A valid entry of another key (another seed) under this key's name.
  SceneSetupOptions other = masks_setup();
  other.seed = 4;
  const std::string other_key =
      prepared_scene_key(prepared_scene_key_material(scene, "oracle", other));
  ASSERT_NE(other_key, key);
  PreparedSceneParts parts;
  parts.graph = reference->graph;
  parts.node_grasps = reference->context.node_grasps;
  parts.grounded_index.assign(reference->graph.nodes.size(), 0);
  const std::string foreign = format_prepared_entry(other_key, "{}", scene.id, parts);

  for (const std::string& bad : {flipped, truncated, foreign, std::string("not an entry")}) {
    test::spit(entry, bad);
    EXPECT_FALSE(cache.load(key, scene.id).has_value());
    const std::size_t stores = cache.stores();
    const auto again = prepare_replay_scene(scene, vlm, masks_setup(), &cache);
    expect_same_scene(*reference, *again);
    EXPECT_EQ(cache.stores(), stores + 1);  // recomputed and rewritten
    EXPECT_EQ(test::slurp(entry), good);    // the same bytes as the first store
  }
}

TEST(PreparedCache, KeyFollowsTheSceneFilesAndEveryOptionButNotTheFolderPath) {
  SceneCopy copy;
  const Scene scene = load_scene(copy.folder);
  const auto key_of = [](const Scene& s, const SceneSetupOptions& o,
                         const std::string& vlm = "oracle") {
    return prepared_scene_key(prepared_scene_key_material(s, vlm, o));
  };
  const std::string base = key_of(scene, masks_setup());
  EXPECT_EQ(base.size(), 64u);
  EXPECT_EQ(base, key_of(scene, masks_setup()));
  // The same files elsewhere: the same key (content-addressed).
  test::TempDir elsewhere;
  fs::copy(copy.folder, elsewhere / "marker-mug-oblique", fs::copy_options::recursive);
  EXPECT_EQ(key_of(load_scene(elsewhere / "marker-mug-oblique"), masks_setup()), base);

  std::vector<SceneSetupOptions> changed(6, masks_setup());
  changed[0].seed = 4;
  changed[1].graph.grounding.seed = 4;
  changed[2].graph.grounding.segmentation = Segmentation::kGeometric;
  changed[3].antipodal_attempts = 1999;
  changed[4].graph.grounding.min_object_points = 31;
  changed[5].grasps_per_node = 6;
  for (const SceneSetupOptions& o : changed) EXPECT_NE(key_of(scene, o), base);
  EXPECT_NE(key_of(scene, masks_setup(), "recorded"), base);

  // One byte of one file, or one more file, changes the scene's hash and so the key.
  const std::string before = scene_folder_sha256(copy.folder);
  test::spit(copy.folder / "notes.txt", "x");
  const std::string with_file = scene_folder_sha256(copy.folder);
  EXPECT_NE(with_file, before);
  test::spit(copy.folder / "notes.txt", "y");
  EXPECT_NE(scene_folder_sha256(copy.folder), with_file);
  EXPECT_NE(key_of(load_scene(copy.folder), masks_setup()), base);
  fs::remove(copy.folder / "notes.txt");
  EXPECT_EQ(scene_folder_sha256(copy.folder), before);
  // A cache kept inside the scene folder is not part of it.
  test::spit(copy.folder / ".tasc-cache" / "entry.json.zst", "z");
  EXPECT_EQ(scene_folder_sha256(copy.folder), before);
}

TEST(PreparedCache, FolderHashIsTheDocumentedDigest) {
  // Against sha256sum over the documented byte sequence, built by hand for a two-file folder.
  test::TempDir dir;
  test::spit(dir / "s" / "b.txt", "bee");
  test::spit(dir / "s" / "a" / "c.bin", std::string("\x01\x00\x02", 3));
  const std::string bytes = std::string("a/c.bin") + '\0' + "3" + '\0' +
                            std::string("\x01\x00\x02", 3) + "b.txt" + '\0' + "3" + '\0' + "bee";
  test::spit(dir / "bytes", bytes);
  const std::string cmd = "sha256sum '" + (dir / "bytes").string() + "'";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char out[65] = {0};
  ASSERT_EQ(std::fread(out, 1, 64, pipe), 64u);
  ::pclose(pipe);
  EXPECT_EQ(scene_folder_sha256(dir / "s"), std::string(out));
}

TEST(PreparedCache, DefaultFolderIsBesideTheDataset) {
  EXPECT_EQ(default_prepared_cache_folder("out/datasets/sim-tasks"),
            fs::path("out/datasets/.tasc-cache"));
  EXPECT_EQ(default_prepared_cache_folder("out/datasets/sim-tasks/"),
            fs::path("out/datasets/.tasc-cache"));
  EXPECT_EQ(default_prepared_cache_folder("/data/sim"), fs::path("/data/.tasc-cache"));
}

}  // namespace
}  // namespace tasc
