// Closed loop (issue 13, items 1, 3 and 4): the world's attach and release events reach the method
// and the trace, TASC-minus never reads the graph's edges, and a trial's counts agree with a
// recount from its trace. Key presses of a scripted keyboard user.
#include <gtest/gtest.h>

#include "sim_fixture.hpp"
#include "tasc/sim/input_counts.hpp"

namespace tasc {
namespace {

const ReplayScene& banana_plate() {
  static const auto scene = test::make_replay_scene("banana-plate", 103);
  return *scene;
}

TEST(InputCounts, HoldTenTicksThenTapThreeTimes) {
  // The scripted keyboard user: key x+ held for 10 ticks, then three taps with a tick between.
  std::vector<std::vector<std::string>> keys(10, {"key_x+"});
  for (int k = 0; k < 3; ++k) {
    keys.push_back({});
    keys.push_back({"key_x+"});
  }
  InputCounter translation, rotation;
  Trace trace;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const bool down = !keys[i].empty();
    translation.add(keys[i], down, false);
    std::vector<std::string> yaw;
    if (down) yaw.push_back("key_yaw+");
    rotation.add(yaw, down, down);
    TraceTick t;
    t.t_s = 0.05 * static_cast<double>(i);
    t.events = keys[i];
    if (down) t.user_lin_mps.x() = 0.1;
    trace.ticks.push_back(t);
  }
  EXPECT_EQ(translation.counts().presses, 4u);
  EXPECT_EQ(translation.counts().inputs, 13u);
  EXPECT_EQ(translation.counts().rotation_presses, 0u);
  EXPECT_EQ(rotation.counts().rotation_presses, 4u);
  EXPECT_EQ(rotation.counts().rotation_inputs, 13u);
  // The same from a logged trace.
  const InputCounts c = count_inputs(trace);
  EXPECT_EQ(c.presses, 4u);
  EXPECT_EQ(c.inputs, 13u);
  // Two keys down together are two presses; switching keys is a new press; a joystick
  // deflection (no key names) is one press until it returns to rest.
  InputCounter mixed;
  mixed.add({"key_x+", "key_yaw-"}, true, true);
  mixed.add({"key_x+"}, true, false);
  mixed.add({"key_y-"}, true, false);
  mixed.add({}, true, true);
  mixed.add({}, true, true);
  mixed.add({}, false, false);
  mixed.add({}, true, false);
  EXPECT_EQ(mixed.counts().presses, 5u);
  EXPECT_EQ(mixed.counts().rotation_presses, 2u);
}

TEST(ClosedLoop, TheMethodAndTheTraceFollowTheWorldsGraspEvents) {
  for (const MethodId method : {MethodId::kTasc, MethodId::kTascMinus, MethodId::kMaxentIoc}) {
    const TrialResult r = run_closed_loop_trial(
        banana_plate(), {"banana-plate", method, banana_plate().id, 5}, {}, true);
    ASSERT_TRUE(r.trace.has_held);
    bool grasped = false;
    std::size_t first_held = r.trace.ticks.size();
    for (std::size_t i = 0; i < r.trace.ticks.size(); ++i) {
      // The method learns on tick i what the hand did on tick i - 1: interaction exactly while
      // the hand held something after the previous tick.
      const bool held_before = i > 0 && !r.trace.ticks[i - 1].held.empty();
      ASSERT_EQ(r.trace.ticks[i].mode, held_before ? "interaction" : "grasp")
          << to_string(method) << " tick " << i;
      if (!r.trace.ticks[i].held.empty() && first_held == r.trace.ticks.size()) first_held = i;
      grasped = grasped || r.trace.ticks[i].held == "banana";
    }
    if (method != MethodId::kMaxentIoc) {
      EXPECT_TRUE(grasped) << to_string(method);
    }
    // The counts of trials.csv against a recount from the trace.
    const InputCounts c = count_inputs(r.trace);
    EXPECT_EQ(r.inputs, c.inputs);
    EXPECT_EQ(r.presses, c.presses);
    EXPECT_EQ(r.rotation_presses, c.rotation_presses);
    EXPECT_LE(r.presses, r.inputs);
    if (!grasped) {  // never grasped: the whole trial is "before the grasp"
      EXPECT_FALSE(r.time_to_grasp_s.has_value());
      EXPECT_EQ(r.to_grasp.inputs, r.inputs);
      continue;
    }
    ASSERT_TRUE(r.time_to_grasp_s.has_value());
    EXPECT_NEAR(*r.time_to_grasp_s, r.trace.ticks[first_held].t_s + 0.05, 1e-9);
    Trace before = r.trace;
    before.ticks.resize(first_held + 1);
    EXPECT_EQ(r.to_grasp.inputs, count_inputs(before).inputs);
    EXPECT_EQ(r.to_grasp.presses, count_inputs(before).presses);
  }
}

TEST(ClosedLoop, TascMinusExecutesTheSameTwistsWithAndWithoutTheGraphsEdges) {
  const ReplayScene& a = banana_plate();
  ReplayScene b;
  b.id = a.id;
  b.truth = a.truth;
  b.objects = a.objects;
  b.graph = a.graph;
  b.graph.edges.clear();
  b.node_for_object = a.node_for_object;
  b.context.graph = &b.graph;
  b.context.node_grasps = a.context.node_grasps;
  b.context.pairs = a.context.pairs;  // the same VLM answers per pair
  ASSERT_FALSE(a.graph.edges.empty());
  for (std::uint64_t seed : {1u, 2u}) {
    const TrialSpec spec{"banana-plate", MethodId::kTascMinus, a.id, seed};
    const TrialResult with = run_closed_loop_trial(a, spec, {}, true),
                      without = run_closed_loop_trial(b, spec, {}, true);
    ASSERT_EQ(with.trace.ticks.size(), without.trace.ticks.size());
    bool helped = false;
    for (std::size_t i = 0; i < with.trace.ticks.size(); ++i) {
      ASSERT_EQ(with.trace.ticks[i].assist, without.trace.ticks[i].assist) << "tick " << i;
      ASSERT_EQ(with.trace.ticks[i].user_rot_radps, without.trace.ticks[i].user_rot_radps)
          << "tick " << i;
      helped =
          helped || (with.trace.ticks[i].mode == "interaction" && with.trace.ticks[i].assisted);
    }
    EXPECT_TRUE(helped);  // it did help after the grasp, from the pair answers
    // TASC does read them: without edges it has no candidates and gives no help.
    const TrialSpec tasc{"banana-plate", MethodId::kTasc, a.id, seed};
    const TrialResult t = run_closed_loop_trial(b, tasc, {}, true);
    for (const TraceTick& tick : t.trace.ticks) ASSERT_FALSE(tick.assisted);
  }
}

}  // namespace
}  // namespace tasc
