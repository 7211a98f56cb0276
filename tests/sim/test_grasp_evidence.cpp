// Graspable from evidence (issue 13, item 2): on every scene of the study's datasets, as the
// manifests make them, every actor of a ground-truth relation has at least one grasp candidate
// that the world's attach rule accepts, and the candidate generators produce what they promise.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <mutex>

#include "tasc/core/math_constants.hpp"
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

// Points on the outline of a footprint (top view of an upright object), rotated by yaw about the
// node's centre, for the side grasps.
Eigen::Matrix3Xd outline_points(const GraphNode& n, const std::vector<Eigen::Vector2d>& outline,
                                double yaw) {
  Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(outline.size()));
  const Eigen::Rotation2Dd R(yaw);
  for (std::size_t i = 0; i < outline.size(); ++i) {
    const Eigen::Vector2d q = R * outline[i];
    p.col(static_cast<Eigen::Index>(i)) = n.centre_world + Eigen::Vector3d(q.x(), q.y(), 0.0);
  }
  return p;
}
std::vector<Eigen::Vector2d> rectangle(double lx, double ly) {  // a dense grid over it
  std::vector<Eigen::Vector2d> out;
  for (double x = -lx / 2; x <= lx / 2 + 1e-9; x += 0.002)
    for (double y = -ly / 2; y <= ly / 2 + 1e-9; y += 0.002) out.emplace_back(x, y);
  return out;
}

TEST(GraspEvidence, SideGraspsOnlyWhereTheHandSpansTheObjectAndThePalmClearsIt) {
  const FrankaHandModel hand;
  const double yaw = 0.4;
  const auto with_axes = [&](GraphNode n) {
    n.axes_world = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return n;
  };
  // A can, 6 cm across: every one of the 12 approaches spans 6 cm (< 8 cm) and has 3 cm on the
  // palm's side (< 5.4 cm fingers).
  std::vector<Eigen::Vector2d> circle;
  for (int k = 0; k < 360; ++k)
    for (const double r : {0.01, 0.02, 0.03})
      circle.emplace_back(r * std::cos(k * kPi / 180), r * std::sin(k * kPi / 180));
  const GraphNode can = with_axes(node({0.06, 0.06, 0.12}));
  EXPECT_EQ(side_grasps(can, outline_points(can, circle, yaw), hand).size(), 12u);
  // A box 6 x 3 cm: its diagonal (6.7 cm) fits across, its half-diagonal (3.4 cm) between the
  // fingers, so every approach.
  const GraphNode small = with_axes(node({0.06, 0.03, 0.1}));
  EXPECT_EQ(side_grasps(small, outline_points(small, rectangle(0.06, 0.03), yaw), hand).size(),
            12u);
  // A drawer front seen from above (30 cm wide, 6 cm deep with its handle): across its depth the
  // jaws would close on 30 cm, along its width the TCP at the centre leaves 15 cm on the palm's
  // side; at 30 degrees and beyond the span exceeds 8 cm. None.
  const GraphNode front = with_axes(node({0.30, 0.06, 0.2}));
  EXPECT_TRUE(side_grasps(front, outline_points(front, rectangle(0.30, 0.06), yaw), hand).empty());
  // A 14 x 4 cm box: along its length 7 cm on the palm's side (> 5.4 cm), across it 14 cm; the
  // 30-degree approach spans 14 sin 30 + 4 cos 30 = 10.5 cm, the 60-degree one 14.1 cm. None.
  const GraphNode bar = with_axes(node({0.14, 0.04, 0.1}));
  EXPECT_TRUE(side_grasps(bar, outline_points(bar, rectangle(0.14, 0.04), yaw), hand).empty());
  // Too low to be upright: none, whatever its outline.
  const GraphNode low = with_axes(node({0.06, 0.06, 0.04}));
  EXPECT_TRUE(side_grasps(low, outline_points(low, circle, yaw), hand).empty());
  // Every can candidate approaches horizontally through the axis, the jaws horizontal.
  for (const GraspCandidate& c : side_grasps(can, outline_points(can, circle, yaw), hand)) {
    EXPECT_NEAR(c.world_from_grasp.linear().col(2).z(), 0.0, 1e-12);
    EXPECT_NEAR(c.world_from_grasp.linear().col(1).z(), 0.0, 1e-12);
    EXPECT_NEAR((c.world_from_grasp.translation() - can.centre_world).norm(), 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace tasc
