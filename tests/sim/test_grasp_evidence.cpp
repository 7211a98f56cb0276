// Graspable from evidence (issue 13, item 2): on every scene of the study's datasets, as the
// manifests make them, every actor of a ground-truth relation has at least one grasp candidate
// that the world's attach rule accepts, and the candidate generators produce what they promise.
#include <gtest/gtest.h>

#include <mutex>

#include "tasc/core/parallel.hpp"
#include "tasc/sim/replay.hpp"
#include "tasc/synth/generate.hpp"
#include "tasc/vlm/provider.hpp"

namespace tasc {
namespace {

void every_actor_has_an_accepted_candidate(const std::string& manifest) {
  const SynthManifest m =
      read_synth_manifest(std::filesystem::path(TASC_SOURCE_DIR) / "datasets" / manifest);
  const std::shared_ptr<VlmProvider> vlm = make_vlm_provider({tasc::VlmKind::kOracle, {}, {}});
  std::mutex mutex;
  std::vector<std::string> failures;
  std::size_t actors = 0;
  parallel_for(m.scenes.size(), 0, [&](std::size_t i) {
    SynthOptions o = m.scenes[i].options;
    o.threads = 1;
    const GeneratedScene g = generate_synthetic_scene(o, m.scenes[i].id);
    SceneSetupOptions setup;
    setup.graph.grounding.segmentation = tasc::Segmentation::kMasks;
    const auto scene = prepare_replay_scene(g.scene, vlm, setup);
    for (const RelationTruth& r : scene->truth.relations) {
      std::size_t accepted = 0;
      bool found = false;
      for (std::size_t o2 = 0; o2 < scene->truth.objects.size(); ++o2)
        if (scene->truth.objects[o2].name == r.actor)
          for (const NodeGraspEvidence& ev : scene->grasp_evidence)
            if (ev.node == scene->node_for_object[o2] && !ev.node.empty()) {
              accepted = ev.world_accepts;
              found = true;
            }
      std::lock_guard<std::mutex> lock(mutex);
      ++actors;
      if (!found || accepted == 0)
        failures.push_back(scene->id + ": " + r.actor + (found ? "" : " (no node)"));
    }
  });
  EXPECT_GT(actors, m.scenes.size());
  std::string list;
  for (const auto& f : failures) list += f + "; ";
  EXPECT_TRUE(failures.empty()) << list;
}

TEST(GraspEvidence, EveryActorOfTheSimTasksHasACandidateTheWorldAccepts) {
  every_actor_has_an_accepted_candidate("sim-tasks.json");
}

TEST(GraspEvidence, EveryActorOfTheRobustnessScenesHasACandidateTheWorldAccepts) {
  every_actor_has_an_accepted_candidate("robustness.json");
}

GraphNode node(const Eigen::Vector3d& extents) {
  GraphNode n;
  n.id = n.name = "thing";
  n.centre_world = {0.5, 0.0, 0.5 * extents.z()};
  n.extents_m = extents;
  return n;
}

TEST(GraspEvidence, RimPinchesOfAPlateAndWhatIsNotGraspable) {
  // A plate: 25 cm across, 2 cm high. Pinches on its rim: TCP half a pad inside the edge, the
  // approach horizontal toward the centre, the jaws closing vertically.
  const GraphNode plate = node({0.25, 0.25, 0.02});
  const auto pinches = rim_pinch_grasps(plate, 8);
  ASSERT_EQ(pinches.size(), 8u);
  const FrankaHandModel hand;
  for (const GraspCandidate& c : pinches) {
    const Eigen::Vector3d radial = c.world_from_grasp.translation() - plate.centre_world;
    EXPECT_NEAR(radial.head<2>().norm(), 0.125 - 0.5 * hand.pad_length_m, 1e-12);
    Eigen::Vector3d inward = -radial;
    inward.z() = 0.0;
    EXPECT_NEAR(c.world_from_grasp.linear().col(2).dot(inward.normalized()), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(c.world_from_grasp.linear().col(1).z()), 1.0, 1e-12);
  }
  // Narrow enough for a top-down grasp across it: no pinch needed; too tall to pinch: none, and
  // the reason says why.
  EXPECT_TRUE(rim_pinch_grasps(node({0.2, 0.05, 0.02}), 8).empty());
  EXPECT_TRUE(rim_pinch_grasps(node({0.3, 0.2, 0.15}), 8).empty());
  EXPECT_EQ(ungraspable_reason(node({0.2, 0.05, 0.02})), "");
  EXPECT_NE(ungraspable_reason(node({0.3, 0.2, 0.15})).find("taller"), std::string::npos);
}

}  // namespace
}  // namespace tasc
