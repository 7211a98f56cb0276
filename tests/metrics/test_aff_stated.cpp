// Aff-SR on the constraints the graph states (issue 13, item 5): an edge without constraints fails
// even where the rest pose happens to satisfy the truth; aff_success_implied keeps the old meaning.
#include <gtest/gtest.h>

#include "tasc/metrics/relation_metrics.hpp"

namespace {

tasc::SceneTruth place_truth() {
  tasc::SceneTruth t;
  for (const auto& [n, x] :
       std::vector<std::pair<std::string, double>>{{"banana", 0.4}, {"plate", 0.6}}) {
    tasc::ObjectTruth o;
    o.name = o.category = n;
    o.world_from_object =
        tasc::make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(x, 0.0, 0.02));
    t.objects.push_back(o);
  }
  t.relations = {{"banana", "place", "plate", {{2, 2, 1}}}};  // upright: the rest pose satisfies it
  t.required = {0};
  return t;
}

tasc::InteractionGraph graph_with(const std::vector<tasc::AxisConstraint>& constraints) {
  tasc::InteractionGraph g;
  g.scene = "s";
  for (const auto& [n, x] :
       std::vector<std::pair<std::string, double>>{{"banana", 0.4}, {"plate", 0.6}}) {
    tasc::GraphNode node;
    node.id = node.name = n;
    node.centre_world = {x, 0.0, 0.02};
    g.nodes.push_back(node);
  }
  g.edges.push_back({"banana", "place", "plate", constraints, true});
  return g;
}

TEST(AffSr, AnEdgeWithoutConstraintsFailsTheImpliedMeaningKeepsIt) {
  const tasc::RelationScore none = tasc::score_relations(graph_with({}), place_truth());
  EXPECT_TRUE(none.rel_success);
  EXPECT_FALSE(none.aff_success);
  EXPECT_TRUE(none.aff_success_implied);  // identity alignment happens to satisfy [2, 2, 1]
  const tasc::RelationScore stated = tasc::score_relations(graph_with({{2, 2, 1}}), place_truth());
  EXPECT_TRUE(stated.aff_success);
  EXPECT_TRUE(stated.aff_success_implied);
  const tasc::RelationScore wrong = tasc::score_relations(graph_with({{2, 2, -1}}), place_truth());
  EXPECT_FALSE(wrong.aff_success);
  EXPECT_FALSE(wrong.aff_success_implied);
}

}  // namespace
