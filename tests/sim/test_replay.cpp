// Closed-loop trials, open-loop reproduction, study plans and shards.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "sim_fixture.hpp"
#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/sim/log_replay.hpp"
#include "tasc/trace/trace.hpp"

namespace tasc {
namespace {

const ReplayScene& marker_mug() {
  static const auto scene = test::make_replay_scene("marker-mug", 201);
  return *scene;
}

TEST(Replay, EveryTickOfEveryMethodStaysInsideTheJointLimits) {
  const JointLimits limits = fr3_joint_limits(kDefaultLimitSet);
  ReplayOptions options;
  options.timeout_s = 40.0;
  for (const auto& [method, name] : kMethodNames) {
    for (std::uint64_t seed : {1u, 2u}) {
      const TrialResult r = run_closed_loop_trial(
          marker_mug(), {"marker-mug", method, marker_mug().id, seed}, options, true);
      ASSERT_FALSE(r.trace.ticks.empty());
      for (std::size_t i = 0; i < r.trace.ticks.size(); ++i) {
        ASSERT_TRUE(within_limits(limits, r.trace.ticks[i].q_rad, 1e-9)) << name << " tick " << i;
        if (i > 0) {
          const Vector7d qdot = (r.trace.ticks[i].q_rad - r.trace.ticks[i - 1].q_rad) / 0.05;
          for (int j = 0; j < 7; ++j) ASSERT_LE(std::abs(qdot[j]), limits.qdot_max_rad_s[j] + 1e-9);
        }
      }
      // The metrics agree with the trace they came from.
      std::size_t inputs = 0, rotations = 0;
      for (const TraceTick& t : r.trace.ticks) {
        inputs += t.has_user_input() ? 1 : 0;
        rotations += t.user_rot_radps.cwiseAbs().maxCoeff() > 0 ? 1 : 0;
      }
      EXPECT_EQ(r.inputs, inputs);
      EXPECT_EQ(r.rotation_inputs, rotations);
      EXPECT_NEAR(r.completion_time_s, 0.05 * static_cast<double>(r.trace.ticks.size()), 1e-9);
      EXPECT_EQ(r.success, r.failure == TrialFailure::kNone);
    }
  }
}

TEST(Replay, TascNeverAltersTheUsersTranslation) {
  const TrialResult r = run_closed_loop_trial(
      marker_mug(), {"marker-mug", MethodId::kTasc, marker_mug().id, 3}, {}, true);
  bool rotated = false;
  for (const TraceTick& t : r.trace.ticks) {
    ASSERT_EQ(t.assist.head<3>(), Eigen::Vector3d::Zero());
    rotated = rotated || t.assist.tail<3>().norm() > 0.0;
  }
  EXPECT_TRUE(rotated);  // it did help with rotation
  const TrialResult v = run_closed_loop_trial(
      marker_mug(), {"marker-mug", MethodId::kVosa, marker_mug().id, 3}, {}, true);
  bool moved = false;
  for (const TraceTick& t : v.trace.ticks) {
    ASSERT_EQ(t.assist.tail<3>(), Eigen::Vector3d::Zero());  // VOSA: no orientation help
    moved = moved || t.assist.head<3>().norm() > 0.0;
  }
  EXPECT_TRUE(moved);
}

TEST(Replay, OpenLoopReplayOfAClosedLoopTraceReproducesItsPath) {
  test::TempDir dir;
  for (const MethodId method : {MethodId::kTasc, MethodId::kMaxentIoc}) {
    const TrialResult r =
        run_closed_loop_trial(marker_mug(), {"marker-mug", method, marker_mug().id, 4}, {}, true);
    const auto file = dir.path() / (std::string(to_string(method)) + ".csv");
    write_trace_csv(r.trace, file);  // through the file format, as a user would
    const Trace logged = read_trace_csv(file);
    const OpenLoopResult same = run_open_loop(marker_mug(), logged, method, {});
    EXPECT_LE(same.max_deviation_m, 1e-9) << to_string(method);
    ASSERT_EQ(same.trace.ticks.size(), logged.ticks.size());
    // Re-executed without assistance, the same keys give another path (the check can fail).
    const OpenLoopResult teleop = run_open_loop(marker_mug(), logged, MethodId::kTeleop, {});
    EXPECT_GT(teleop.max_deviation_m, 1e-3) << to_string(method);
  }
}

TEST(Replay, TrialsAreDeterministic) {
  const TrialSpec spec{"marker-mug", MethodId::kTascMinus, marker_mug().id, 9};
  const std::string a = format_trials_csv({run_closed_loop_trial(marker_mug(), spec, {}, false)});
  const std::string b = format_trials_csv({run_closed_loop_trial(marker_mug(), spec, {}, false)});
  EXPECT_EQ(a, b);
  ReplayOptions on;  // the contact checks are deterministic too
  on.world.collisions = true;
  const std::string c = format_trials_csv({run_closed_loop_trial(marker_mug(), spec, on, false)});
  EXPECT_EQ(c, format_trials_csv({run_closed_loop_trial(marker_mug(), spec, on, false)}));
}

TEST(Replay, StudyPlansPairMethodsAndShardsPartitionThem) {
  const auto other = test::make_replay_scene("marker-mug", 202);
  StudySpec spec;
  spec.methods = {MethodId::kTeleop, MethodId::kTasc};
  spec.users = 5;
  spec.seed = 3;
  const auto plan = plan_study({&marker_mug(), other.get()}, spec);
  ASSERT_EQ(plan.size(), 10u);
  std::set<std::pair<std::string, std::uint64_t>> teleop, tasc;
  for (const auto& t : plan)
    (t.method == MethodId::kTeleop ? teleop : tasc).insert({t.scene, t.seed});
  EXPECT_EQ(teleop, tasc);  // same scenes and seeds for every method
  EXPECT_EQ(teleop.size(), 5u);
  std::multiset<std::string> seen;
  for (int i = 1; i <= 3; ++i)
    for (const auto& t : shard_of(plan, i, 3))
      seen.insert(to_string(t.method) + t.scene + std::to_string(t.seed));
  EXPECT_EQ(seen.size(), plan.size());
  for (const auto& t : plan)
    EXPECT_EQ(seen.count(to_string(t.method) + t.scene + std::to_string(t.seed)), 1u);
  EXPECT_THROW(parse_shard("3/2"), UsageError);
  EXPECT_THROW(parse_shard("0/2"), UsageError);
  EXPECT_THROW(parse_shard("a/b"), UsageError);
  EXPECT_EQ(parse_shard("2/4"), std::make_pair(2, 4));
  spec.tasks = {"hammer-peg"};
  EXPECT_THROW(plan_study({&marker_mug()}, spec), UsageError);
}

TEST(Replay, MergingShardsRestoresTheOrderAndRejectsDuplicates) {
  std::vector<TrialResult> all;
  for (std::uint64_t s = 0; s < 4; ++s)
    all.push_back(run_closed_loop_trial(
        marker_mug(), {"marker-mug", MethodId::kTeleop, marker_mug().id, s}, {}, false));
  test::TempDir dir;
  test::spit(dir.path() / "a.csv", format_trials_csv({all[3], all[0]}));
  test::spit(dir.path() / "b.csv", format_trials_csv({all[2], all[1]}));
  EXPECT_EQ(merge_trials_csv({dir.path() / "a.csv", dir.path() / "b.csv"}), format_trials_csv(all));
  test::spit(dir.path() / "c.csv", format_trials_csv({all[1]}));
  try {
    merge_trials_csv({dir.path() / "b.csv", dir.path() / "c.csv"});
    FAIL() << "duplicate accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("b.csv"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("c.csv"), std::string::npos);
  }
}

}  // namespace
}  // namespace tasc
