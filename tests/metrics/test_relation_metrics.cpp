#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "tasc/core/assignment.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/metrics/relation_metrics.hpp"

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

tasc::SceneTruth truth_marker_mug() {
  tasc::SceneTruth t;
  auto add = [&](const char* name, Vector3d p, double yaw) {
    tasc::ObjectTruth o;
    o.name = name;
    o.world_from_object = tasc::make_pose(tasc::so3_exp(Vector3d(0, 0, yaw)), p);
    t.objects.push_back(o);
  };
  add("marker", Vector3d(0.4, 0.1, 0.01), 0.3);
  add("mug", Vector3d(0.5, -0.1, 0.05), -0.2);
  add("plate", Vector3d(0.6, 0.2, 0.01), 0.0);
  t.relations = {{"marker", "insert", "mug", {{0, 2, 1}}}, {"mug", "place", "plate", {{2, 2, 1}}}};
  t.required = {0};
  return t;
}

// A graph that perceived the truth exactly (optionally with other axis conventions).
tasc::InteractionGraph perceived(const tasc::SceneTruth& t) {
  tasc::InteractionGraph g;
  g.scene = "s";
  for (const auto& o : t.objects) {
    tasc::GraphNode n;
    n.id = "node_" + o.name;
    n.name = o.name;
    n.centre_world = o.world_from_object.translation() + Vector3d(0.004, -0.003, 0.002);
    n.axes_world = o.axes_world();
    g.nodes.push_back(n);
  }
  return g;
}

double brute_force_cost(const std::vector<std::vector<double>>& c) {
  std::vector<int> perm(c[0].size());
  std::iota(perm.begin(), perm.end(), 0);
  double best = 1e18;
  do {
    double s = 0;
    for (std::size_t i = 0; i < c.size(); ++i) s += c[i][static_cast<std::size_t>(perm[i])];
    best = std::min(best, s);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

}  // namespace

TEST(Assignment, OptimalAgainstBruteForce) {
  tasc::Rng r(5);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = 1 + static_cast<std::size_t>(r.uniform_int(0, 6));
    std::vector<std::vector<double>> c(n, std::vector<double>(n));
    for (auto& row : c)
      for (auto& x : row) x = r.uniform(0, 10);
    const auto a = tasc::optimal_assignment(c, 1e9);
    double s = 0;
    std::vector<bool> used(n, false);
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_GE(a[i], 0);
      EXPECT_FALSE(used[static_cast<std::size_t>(a[i])]);
      used[static_cast<std::size_t>(a[i])] = true;
      s += c[i][static_cast<std::size_t>(a[i])];
    }
    EXPECT_NEAR(s, brute_force_cost(c), 1e-9);
  }
}

TEST(Assignment, GreedyWouldFailAndGatingDropsPairs) {
  // Greedy takes (0,0) = 1 and is left with (1,1) = 10; optimal is 2 + 3.
  const auto a = tasc::optimal_assignment({{1, 2}, {3, 10}}, 100);
  EXPECT_EQ(a, (std::vector<int>{1, 0}));
  // Row 1 has no admissible column; rectangular input.
  const auto g = tasc::optimal_assignment({{0.01, 0.5, 0.02}, {0.9, 0.8, 0.7}}, 0.05);
  EXPECT_EQ(g, (std::vector<int>{0, -1}));
}

TEST(RelationMetrics, PerfectGraphScoresOne) {
  const auto t = truth_marker_mug();
  auto g = perceived(t);
  g.edges = {{"node_marker", "insert", "node_mug", {{0, 2, 1}}, true}};
  const auto s = tasc::score_relations(g, t);
  EXPECT_TRUE(s.rel_success);
  EXPECT_TRUE(s.aff_success);
  EXPECT_LT(s.aff_error_rad, 1e-9);
  EXPECT_DOUBLE_EQ(s.rel_rr, 1.0 - 1.0 / 6.0);
  EXPECT_EQ(s.node_for_object[1], "node_mug");
}

TEST(RelationMetrics, AxisConventionsMayDifferIfTheRotationIsTheSame) {
  // Perception's marker axes are turned 180 degrees about z (axes 0 and 1 negated); the right
  // answer in those axes is [0, 2, -1], which implies the same rotation: success. The index-equal
  // answer [0, 2, 1] would put the marker in upside down: failure.
  const auto t = truth_marker_mug();
  auto g = perceived(t);
  g.nodes[0].axes_world = t.objects[0].axes_world() * Vector3d(-1, -1, 1).asDiagonal();
  g.edges = {{"node_marker", "insert", "node_mug", {{0, 2, -1}}, true}};
  EXPECT_TRUE(tasc::score_relations(g, t).aff_success);
  g.edges[0].constraints = {{0, 2, 1}};
  const auto s = tasc::score_relations(g, t);
  EXPECT_TRUE(s.rel_success);
  EXPECT_FALSE(s.aff_success);
  EXPECT_NEAR(s.aff_error_rad, M_PI, 1e-9);
}

TEST(RelationMetrics, MissingOrReversedRelationFailsBoth) {
  const auto t = truth_marker_mug();
  auto g = perceived(t);
  g.edges = {{"node_mug", "hold", "node_marker", {}, true}};  // wrong direction
  const auto s = tasc::score_relations(g, t);
  EXPECT_FALSE(s.rel_success);
  EXPECT_FALSE(s.aff_success);
  EXPECT_EQ(s.missing, std::vector<std::string>{"marker-insert-mug"});
  // A node too far from the true object is not matched to it.
  g = perceived(t);
  g.nodes[1].centre_world += Vector3d(0.2, 0, 0);
  g.edges = {{"node_marker", "insert", "node_mug", {{0, 2, 1}}, true}};
  EXPECT_FALSE(tasc::score_relations(g, t).rel_success);
}

TEST(RelationMetrics, MissingConstraintFailsAffinity) {
  const auto t = truth_marker_mug();
  auto g = perceived(t);
  g.edges = {{"node_marker", "insert", "node_mug", {}, true}};  // no constraint: R_pred = I
  const auto s = tasc::score_relations(g, t);
  EXPECT_TRUE(s.rel_success);
  EXPECT_FALSE(s.aff_success);  // the marker lies flat: axis 0 is 90 degrees from up
  EXPECT_NEAR(s.aff_error_rad, M_PI / 2, 1e-9);
}

TEST(RelationMetrics, NothingRequiredIsBadInput) {
  auto t = truth_marker_mug();
  t.required.clear();
  EXPECT_THROW(tasc::score_relations(perceived(t), t), tasc::InputError);
}
