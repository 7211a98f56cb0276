// The phase from the hand's state (issue 13, item 3): with a hand event the grasped object is the
// one the hand holds, a close that grasped nothing keeps the grasp phase; without one, the
// close-command rule (nearest centre) is the fallback. Graspable restricts the grasp phase.
#include <gtest/gtest.h>

#include "support/authors_graph.hpp"
#include "tasc/inference/goal_tracker.hpp"

namespace {

using Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;

tasc::InteractionGraph graph() {
  return tasc::test::authors_graph_with({{"plate", {0.6, 0.2, 0.01}},
                                         {"block", {0.6, -0.2, 0.03}},
                                         {"banana", {0.4, 0.25, 0.02}},
                                         {"hammer", {0.45, -0.25, 0.02}},
                                         {"mug", {0.5, 0.0, 0.05}},
                                         {"marker", {0.42, 0.0, 0.01}}});
}

TEST(HandEvents, TheHeldObjectIsTheOneTheHandReportsNotTheNearest) {
  const auto g = graph();
  tasc::GoalTracker t(g, tasc::GoalTrackerOptions::for_model(tasc::InferenceModel::kTascMinus));
  const Vector3d at_marker = g.find_node("marker")->centre_world;
  t.start(at_marker);
  // A failed close (nothing attached): the hand reports nothing, the phase stays.
  tasc::GoalTracker::Step s = t.step(at_marker, Vec6::Zero(), tasc::HandEvent{});
  EXPECT_EQ(s.phase, tasc::Phase::kGrasp);
  // The hand closed on the mug although the marker's centre is nearer the EEF.
  s = t.step(at_marker, Vec6::Zero(), {tasc::HandEventKind::kGrasped, "mug"});
  EXPECT_TRUE(s.phase_changed);
  EXPECT_EQ(s.phase, tasc::Phase::kInteraction);
  EXPECT_EQ(s.grasped, "mug");
  s = t.step(at_marker, Vec6::Zero(), {tasc::HandEventKind::kReleased, ""});
  EXPECT_EQ(s.phase, tasc::Phase::kGrasp);
  // Held, object unknown to the hand: the nearest centre names it.
  s = t.step(at_marker, Vec6::Zero(), {tasc::HandEventKind::kGrasped, ""});
  EXPECT_EQ(s.grasped, "marker");
}

TEST(HandEvents, WithoutAHandStateTheCloseCommandRuleIsTheFallback) {
  const auto g = graph();
  tasc::GoalTracker t(g, tasc::GoalTrackerOptions::for_model(tasc::InferenceModel::kTascMinus));
  const Vector3d at_marker = g.find_node("marker")->centre_world;
  t.start(at_marker);
  // A close command switches the phase on the nearest centre, even if the world attached nothing.
  const tasc::GoalTracker::Step s = t.step(at_marker, Vec6::Zero(), true, false);
  EXPECT_EQ(s.phase, tasc::Phase::kInteraction);
  EXPECT_EQ(s.grasped, "marker");
}

TEST(HandEvents, OnlyGraspableObjectsAreGraspPhaseCandidates) {
  const auto g = graph();
  tasc::GoalTrackerOptions o =
      tasc::GoalTrackerOptions::for_model(tasc::InferenceModel::kTascMinus);
  o.graspable = std::vector<std::string>{"banana", "marker"};
  tasc::GoalTracker t(g, o);
  t.start({0.5, 0.0, 0.3});
  EXPECT_EQ(t.candidates(), (std::vector<std::string>{"banana", "marker"}));
  t.step({0.5, 0.0, 0.3}, Vec6::Zero(), {tasc::HandEventKind::kGrasped, "marker"});
  // Every other object is a target, graspable or not.
  EXPECT_EQ(t.candidates(),
            (std::vector<std::string>{"plate", "block", "banana", "hammer", "mug"}));
}

}  // namespace
