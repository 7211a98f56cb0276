#include <gtest/gtest.h>

#include "support/authors_graph.hpp"
#include "tasc/core/error.hpp"
#include "tasc/inference/goal_tracker.hpp"

using Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;

namespace {
tasc::InteractionGraph authors_graph() {
  return tasc::test::authors_graph_with({{"plate", {0.6, 0.2, 0.01}},
                                         {"block", {0.6, -0.2, 0.03}},
                                         {"banana", {0.4, 0.25, 0.02}},
                                         {"hammer", {0.45, -0.25, 0.02}},
                                         {"mug", {0.5, 0.0, 0.05}},
                                         {"marker", {0.35, 0.0, 0.01}}});
}
Vec6 toward(const Vector3d& from, const Vector3d& to) {
  Vec6 u = Vec6::Zero();
  u.head<3>() = (to - from).normalized();
  return u;
}
}  // namespace

TEST(GoalTracker, PhasesFollowTheGripperAndRestrictCandidates) {
  const auto g = authors_graph();
  tasc::GoalTracker t(g, tasc::GoalTrackerOptions::for_model(tasc::InferenceModel::kTasc));
  Vector3d p(0.45, 0.0, 0.3);
  t.start(p);
  EXPECT_EQ(t.candidates(), (std::vector<std::string>{"banana", "hammer", "mug", "marker"}));
  const Vector3d banana = g.find_node("banana")->centre_world;
  tasc::GoalTracker::Step s;
  for (int k = 0; k < 80; ++k) {
    s = t.step(p, toward(p, banana), false, false);
    p += 0.005 * (banana - p).normalized();
    if ((banana - p).norm() < 0.02) break;
  }
  EXPECT_EQ(s.argmax, "banana");
  s = t.step(p, Vec6::Zero(), true, false);  // close on the banana
  EXPECT_TRUE(s.phase_changed);
  EXPECT_EQ(s.phase, tasc::Phase::kInteraction);
  EXPECT_EQ(s.grasped, "banana");
  EXPECT_EQ(t.candidates(), std::vector<std::string>{"plate"});  // banana -> plate only
  const Eigen::VectorXd p_nodes = t.node_probabilities();
  EXPECT_DOUBLE_EQ(p_nodes(g.node_index("plate")), 1.0);
  EXPECT_DOUBLE_EQ(p_nodes.sum(), 1.0);
  s = t.step(p, Vec6::Zero(), false, true);  // release
  EXPECT_EQ(s.phase, tasc::Phase::kGrasp);
  EXPECT_EQ(t.candidates().size(), 4u);
}

TEST(GoalTracker, TascMinusConsidersEveryObject) {
  const auto g = authors_graph();
  tasc::GoalTracker t(g, tasc::GoalTrackerOptions::for_model(tasc::InferenceModel::kTascMinus));
  const Vector3d marker = g.find_node("marker")->centre_world;
  t.start(marker + Vector3d(0, 0, 0.05));
  EXPECT_EQ(t.candidates().size(), 6u);
  t.step(marker + Vector3d(0, 0, 0.05), Vec6::Zero(), true, false);
  EXPECT_EQ(t.grasped(), "marker");
  EXPECT_EQ(t.candidates().size(), 5u);  // every other object
  const Eigen::VectorXd p = t.node_probabilities();
  EXPECT_DOUBLE_EQ(p(g.node_index("marker")), 0.0);
  EXPECT_NEAR(p.sum(), 1.0, 1e-12);
}

TEST(GoalTracker, ClosingFarFromEveryObjectIsAFailedGrasp) {
  const auto g = authors_graph();
  tasc::GoalTracker t(g, tasc::GoalTrackerOptions::for_model(tasc::InferenceModel::kReference));
  t.start(Vector3d(0.3, 0.0, 0.5));
  const auto s = t.step(Vector3d(0.3, 0.0, 0.5), Vec6::Zero(), true, false);
  EXPECT_FALSE(s.phase_changed);
  EXPECT_EQ(s.phase, tasc::Phase::kGrasp);
  EXPECT_FALSE(tasc::inference_model_from_string("oracle").has_value());
  EXPECT_EQ(tasc::inference_model_from_string("tasc-minus"), tasc::InferenceModel::kTascMinus);
}

#include <cmath>

#include "tasc/inference/prediction_summary.hpp"

TEST(PredictionSummary, HandCountedTrial) {
  // grasp: wrong, right, wrong, right, right (t = 0..0.4); interaction: right throughout.
  const std::vector<tasc::PredictionTick> ticks = {{0.0, tasc::Phase::kGrasp, "mug", "marker"},
                                                   {0.1, tasc::Phase::kGrasp, "marker", "marker"},
                                                   {0.2, tasc::Phase::kGrasp, "mug", "marker"},
                                                   {0.3, tasc::Phase::kGrasp, "marker", "marker"},
                                                   {0.4, tasc::Phase::kGrasp, "marker", "marker"},
                                                   {0.5, tasc::Phase::kInteraction, "cup", ""},
                                                   {0.6, tasc::Phase::kInteraction, "mug", "mug"},
                                                   {0.7, tasc::Phase::kInteraction, "mug", "mug"}};
  const auto g = tasc::summarise_phase(ticks, tasc::Phase::kGrasp);
  EXPECT_EQ(g.ticks, 5u);
  EXPECT_DOUBLE_EQ(g.accuracy, 0.6);
  EXPECT_DOUBLE_EQ(g.first_correct_s, 0.1);
  EXPECT_NEAR(g.convergence_s, 0.3, 1e-15);
  EXPECT_EQ(g.switches, 3u);
  const auto i = tasc::summarise_phase(ticks, tasc::Phase::kInteraction);
  EXPECT_EQ(i.ticks, 2u);  // the first tick has no true goal
  EXPECT_DOUBLE_EQ(i.accuracy, 1.0);
  EXPECT_DOUBLE_EQ(i.first_correct_s, 0.0);
  EXPECT_DOUBLE_EQ(i.convergence_s, 0.0);
  EXPECT_EQ(i.switches, 1u);  // cup -> mug
  const auto never =
      tasc::summarise_phase({{0.0, tasc::Phase::kGrasp, "a", "b"}}, tasc::Phase::kGrasp);
  EXPECT_TRUE(std::isnan(never.convergence_s));
  EXPECT_TRUE(std::isnan(never.first_correct_s));
  EXPECT_DOUBLE_EQ(never.accuracy, 0.0);
}
