#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "tasc/core/error.hpp"
#include "tasc/graph/graph_builder.hpp"
#include "tasc/metrics/relation_metrics.hpp"
#include "tasc/synth/generate.hpp"

namespace {

// The clutter study of the paper at reduced resolution: 3, 6 and 10 objects.
std::vector<tasc::Scene> clutter_scenes() {
  std::vector<tasc::Scene> out;
  for (int n : {3, 6, 10}) {
    for (int k = 0; k < 3; ++k) {
      tasc::SynthOptions o;
      o.seed = static_cast<std::uint64_t>(100 * n + k);
      o.n_objects = n;
      o.camera.width_px = 320;
      o.camera.height_px = 240;
      o.threads = 1;
      out.push_back(
          tasc::generate_synthetic_scene(o, "n" + std::to_string(n) + "-" + std::to_string(k))
              .scene);
    }
  }
  return out;
}

const std::vector<tasc::Scene>& scenes() {
  static const std::vector<tasc::Scene> s = clutter_scenes();
  return s;
}

tasc::RelationScore build_and_score(const tasc::Scene& scene, tasc::VlmProvider& vlm,
                                    const std::string& segmentation) {
  tasc::GraphBuildOptions o;
  o.grounding.segmentation = *tasc::segmentation_from_string(segmentation);
  const auto r = tasc::build_graph(scene, vlm, o);
  return tasc::score_relations(r.graph, *scene.truth);
}

std::string key(const tasc::RelationTruth& r) { return r.actor + "-" + r.action + "-" + r.target; }

}  // namespace

TEST(GraphBuilder, OracleWithoutErrorsRecoversEveryRelation) {
  // The masks path isolates the graph stage; geometric grounding has its own tests (perception)
  // and is measured on the full-resolution datasets by the CLI tests.
  for (const std::string seg : {"masks"}) {
    auto vlm = tasc::make_vlm_provider({tasc::VlmKind::kOracle, {}, {}});
    for (const auto& scene : scenes()) {
      const auto s = build_and_score(scene, *vlm, seg);
      const std::size_t n = scene.truth->objects.size(), k = scene.truth->relations.size();
      EXPECT_TRUE(s.rel_success) << scene.id << " " << seg;
      EXPECT_TRUE(s.aff_success) << scene.id << " " << seg << " error " << s.aff_error_rad;
      EXPECT_EQ(s.n_objects, n) << scene.id << " " << seg;
      EXPECT_EQ(s.n_relations_kept, k) << scene.id << " " << seg;
      EXPECT_DOUBLE_EQ(s.rel_rr, 1.0 - static_cast<double>(k) / static_cast<double>(n * (n - 1)))
          << scene.id;
    }
  }
}

TEST(GraphBuilder, DroppedRelationsLowerRelSrByExactlyWhatWasDropped) {
  tasc::VlmOptions o{tasc::VlmKind::kOracle, {}, {}};
  o.oracle_errors.drop_relation = 0.5;
  o.oracle_errors.seed = 4;
  auto vlm = tasc::make_vlm_provider(o);
  int expected_failures = 0, failures = 0;
  std::size_t before = 0;
  for (const auto& scene : scenes()) {
    const auto s = build_and_score(scene, *vlm, "masks");
    const auto& dropped = vlm->oracle_log()->dropped;
    const std::set<std::string> now(dropped.begin() + static_cast<long>(before), dropped.end());
    before = dropped.size();
    const bool required_dropped =
        now.count(key(scene.truth->relations[scene.truth->required[0]])) > 0;
    EXPECT_EQ(s.rel_success, !required_dropped) << scene.id;
    EXPECT_EQ(s.n_relations_kept, scene.truth->relations.size() - now.size()) << scene.id;
    expected_failures += required_dropped;
    failures += !s.rel_success;
  }
  EXPECT_EQ(failures, expected_failures);
  EXPECT_GT(expected_failures, 0);  // the seed does drop some required relations
  EXPECT_LT(expected_failures, static_cast<int>(scenes().size()));
}

TEST(GraphBuilder, FlippedSignsBreakAffinityNotRelations) {
  tasc::VlmOptions o{tasc::VlmKind::kOracle, {}, {}};
  o.oracle_errors.flip_sign = 1.0;
  auto vlm = tasc::make_vlm_provider(o);
  for (const auto& scene : scenes()) {
    const auto& required = scene.truth->relations[scene.truth->required[0]];
    const auto s = build_and_score(scene, *vlm, "masks");
    EXPECT_TRUE(s.rel_success) << scene.id;
    // A flipped constraint turns the object over: wrong, unless the truth has no constraint.
    EXPECT_EQ(s.aff_success, required.constraints.empty()) << scene.id << " " << key(required);
  }
}

TEST(GraphBuilder, SpuriousRelationLowersRelRr) {
  tasc::VlmOptions o{tasc::VlmKind::kOracle, {}, {}};
  o.oracle_errors.spurious_relation = 1.0;
  auto vlm = tasc::make_vlm_provider(o);
  for (const auto& scene : scenes()) {
    const auto s = build_and_score(scene, *vlm, "masks");
    const std::size_t n = scene.truth->objects.size(), k = scene.truth->relations.size() + 1;
    EXPECT_EQ(s.n_relations_kept, k) << scene.id;
    EXPECT_DOUBLE_EQ(s.rel_rr, 1.0 - static_cast<double>(k) / static_cast<double>(n * (n - 1)));
    EXPECT_TRUE(s.rel_success);
  }
}

TEST(GraphBuilder, NoVlmGivesOneNodePerGroundedObjectAndNoEdges) {
  auto vlm = tasc::make_vlm_provider({tasc::VlmKind::kNone, {}, {}});
  const auto& scene = scenes()[3];  // six objects
  tasc::GraphBuildOptions o;
  o.grounding.segmentation = tasc::Segmentation::kMasks;
  const auto r = tasc::build_graph(scene, *vlm, o);
  EXPECT_EQ(r.graph.nodes.size(), r.grounding.objects.size());
  EXPECT_EQ(r.graph.nodes.size(), scene.truth->objects.size());
  EXPECT_TRUE(r.graph.edges.empty());
  EXPECT_EQ(r.graph.provenance.at("vlm"), "none");
}

TEST(GraphBuilder, OverlaysAreMadeForEveryEdge) {
  auto vlm = tasc::make_vlm_provider({tasc::VlmKind::kOracle, {}, {}});
  const auto& scene = scenes()[0];
  const auto r = tasc::build_graph(scene, *vlm, {});
  ASSERT_EQ(r.overlay_png.size(), r.graph.edges.size());
  for (const auto& png : r.overlay_png) EXPECT_EQ(png.substr(1, 3), "PNG");
}
