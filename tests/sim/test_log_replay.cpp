// Replay of pose-only logs (issue 16): the IK start, the authors' recording round trip in both
// modes, and a log that drives the FR3 past a joint limit.
#include <gtest/gtest.h>

#include "sim_fixture.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/robot/kinematics.hpp"
#include "tasc/sim/log_replay.hpp"
#include "tasc/trace/tasc_recording.hpp"

namespace tasc {
namespace {
const ReplayScene& marker_mug() {
  static const auto scene = test::make_replay_scene("marker-mug", 201);
  return *scene;
}

// A pose-only trace (no q) of FK poses of the given configurations at 20 Hz.
Trace fk_trace(const Fr3Model& model, const std::vector<Vector7d>& qs) {
  Trace tr;
  tr.source = "fk-log.csv";
  Fr3Data data;
  for (std::size_t i = 0; i < qs.size(); ++i) {
    const Pose& T = forward_kinematics(model, qs[i], data);
    TraceTick t;
    t.t_s = 0.05 * static_cast<double>(i);
    t.eef_p_world = T.translation();
    t.eef_q_world = Eigen::Quaterniond(T.linear());
    tr.ticks.push_back(t);
  }
  return tr;
}

TEST(StartConfiguration, IkOfTwoHundredRandomReachablePosesMatchesTheirFk) {
  const Fr3Model model = make_fr3_model(kDefaultLimitSet);
  const JointLimits& lim = model.limits;
  Rng rng(16);
  Fr3Data data;
  int nearer_or_equal = 0, near_cases = 0;
  for (int k = 0; k < 200; ++k) {
    // Every 4th pose comes from a configuration near the ready posture (the seed): then that
    // configuration itself is a solution, and the one returned must be at least as near the seed.
    Vector7d q_gen;
    const bool near = k % 4 == 0;
    for (int j = 0; j < kFr3Joints; ++j)
      q_gen(j) = near ? std::clamp(model.q_home_rad(j) + rng.uniform(-0.3, 0.3), lim.q_min_rad(j),
                                   lim.q_max_rad(j))
                      : rng.uniform(lim.q_min_rad(j), lim.q_max_rad(j));
    const Trace log = fk_trace(model, {q_gen});
    const StartConfiguration s =
        start_configuration_from_pose(model, log, model.q_home_rad, "eef_pose");
    ASSERT_EQ(s.source, StartSource::kInverseKinematics);
    // Independent check: FK of the returned q against the pose the configuration was made from.
    const Pose target = forward_kinematics(model, q_gen, data);
    const Pose& got = forward_kinematics(model, s.q_rad, data);
    EXPECT_LE((got.translation() - target.translation()).norm(), 1e-6) << k;
    EXPECT_LE(geodesic_angle(got.linear(), target.linear()), 1e-5) << k;
    EXPECT_TRUE(within_limits(lim, s.q_rad)) << k;
    if (near) {
      ++near_cases;
      nearer_or_equal +=
          (s.q_rad - model.q_home_rad).norm() <= (q_gen - model.q_home_rad).norm() + 1e-6 ? 1 : 0;
    }
  }
  EXPECT_EQ(nearer_or_equal, near_cases);
}

TEST(StartConfiguration, AnUnreachableFirstPoseIsBadInputNamingTheFrame) {
  const Fr3Model model = make_fr3_model(kDefaultLimitSet);
  Trace log = fk_trace(model, {model.q_home_rad});
  log.frame_ids = {17};
  log.ticks[0].eef_p_world = Eigen::Vector3d(1.5, 0.0, 0.3);  // beyond the FR3's 0.855 m reach
  try {
    start_configuration_from_pose(model, log, model.q_home_rad, "eef_pose");
    FAIL() << "unreachable pose accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "fk-log.csv");
    EXPECT_EQ(e.field(), "frame 17, column 'eef_pose'");
  }
}

// A closed-loop trial, written in the authors' format and read back: the IK start is the
// trial's ready posture, commands mode reproduces its TCP path, track mode follows it.
TEST(LogReplay, RecordingRoundTripReproducesAClosedLoopTrialInBothModes) {
  const TrialResult trial = run_closed_loop_trial(
      marker_mug(), {"marker-mug", MethodId::kTasc, marker_mug().id, 4}, {}, true);
  ASSERT_TRUE(trial.success) << to_string(trial.failure);
  const RecordingFrames frames;  // robosuite's Panda base
  const Trace imported =
      parse_tasc_recording(format_tasc_recording(trial.trace, frames), "rec.csv");
  ASSERT_FALSE(imported.has_q);
  // The recording is in robosuite's world: the base offset is applied (hand computation).
  const Eigen::Vector3d p0 = trial.trace.ticks[0].eef_p_world;
  EXPECT_NEAR((imported.ticks[0].eef_p_world - (p0 + Eigen::Vector3d(-0.56, 0.0, 0.912))).norm(),
              0.0, 1e-12);
  const Trace log = tcp_trace_from_recording(imported, frames);

  const Fr3Model model = make_fr3_model(kDefaultLimitSet);
  const StartConfiguration start =
      start_configuration_from_pose(model, log, model.q_home_rad, "eef_pose");
  EXPECT_LE(start.position_error_m, 1e-6);
  EXPECT_LE(start.rotation_error_rad, 1e-5);

  const OpenLoopResult c = run_open_loop(marker_mug(), log, MethodId::kTasc, {}, start.q_rad);
  ASSERT_EQ(c.trace.ticks.size(), trial.trace.ticks.size());
  double max_p = 0.0, max_r = 0.0;  // against the original trial, not the imported log
  for (std::size_t i = 0; i < c.trace.ticks.size(); ++i) {
    max_p =
        std::max(max_p, (c.trace.ticks[i].eef_p_world - trial.trace.ticks[i].eef_p_world).norm());
    max_r = std::max(
        max_r, geodesic_angle(c.trace.ticks[i].eef_q_world, trial.trace.ticks[i].eef_q_world));
  }
  EXPECT_LE(max_p, 1e-6);
  EXPECT_LE(max_r, 1e-6);
  EXPECT_LE(c.max_deviation_m, 1e-6);
  EXPECT_LE(c.max_rotation_deviation_rad, 1e-6);
  // The gripper travelled in our extension column: without it the grasp never happens.
  Trace no_gripper = log;
  for (TraceTick& t : no_gripper.ticks) t.gripper = GripperCommand::kNone;
  EXPECT_GT(
      run_open_loop(marker_mug(), no_gripper, MethodId::kTasc, {}, start.q_rad).max_deviation_m,
      1e-3);

  const TrackResult t = run_track(log, start.q_rad, WorldOptions{}, TrackOptions{});
  ASSERT_EQ(t.frames.size(), log.ticks.size());
  EXPECT_LE(t.max_position_error_m, 1e-3);
  EXPECT_TRUE(t.feasible());
  std::printf("[ measured ] round trip: commands %.3g m / %.3g rad; track max %.3g m, %.3g rad\n",
              max_p, max_r, t.max_position_error_m, t.max_rotation_error_rad);
}

// A log of the wrist (q6) pitching up at 0.8 rad/s from the ready posture, FK of the joint path,
// past the conservative q6 bound (4.2841 rad, crossed between frames 67 and 68). The other joints
// cannot stand in for the wrist here, so under the conservative set (constant speed limits) the
// FR3 follows while the logged q6 is inside the range and stops at the first frame past it, or
// one later (a bound crossed by less than 1 mm of TCP motion is still within tolerance); it
// reports joint 6 at its bound and never commands past a limit. Second reference: the bounded
// full IK (Ceres, 64 seeds) of each pose. Under the hardware set (q6 bound 4.6216, crossed between
// frames 76 and 77) the speed allowed toward a bound shrinks near it (0.8 rad/s only down to
// 0.15 rad from it, fr3.md), so the FR3 falls behind a few frames before the bound: later than
// under the conservative set, not after the bound, with the speed limit cutting the motion.
TEST(LogReplay, TrackReportsWhereALogDrivesPastAJointLimitAndNeverExceedsIt) {
  Fr3Data data;
  std::vector<Vector7d> qs;
  const Fr3Model conservative = make_fr3_model(LimitSet::kConservative);
  for (int i = 0; i <= 100; ++i) {
    Vector7d q = conservative.q_home_rad;
    q(5) += 0.04 * i;
    qs.push_back(q);
  }
  const Trace log = fk_trace(conservative, qs);
  std::size_t conservative_stop = 0;
  for (const LimitSet set : {LimitSet::kConservative, LimitSet::kHardware}) {
    const Fr3Model model = make_fr3_model(set);
    const JointLimits& lim = model.limits;
    std::size_t first_beyond =
        0;  // by construction: the first frame whose logged q6 is past the bound
    while (qs[first_beyond](5) <= lim.q_max_rad(5)) ++first_beyond;
    WorldOptions world;
    world.limits = set;
    const StartConfiguration start =
        start_configuration_from_pose(model, log, model.q_home_rad, "eef_pose");
    const TrackResult r = run_track(log, start.q_rad, world, TrackOptions{});
    ASSERT_TRUE(r.first_not_following) << limit_set_name(set);
    std::optional<std::size_t> unreachable;
    InverseKinematicsOptions ik;
    ik.position_tolerance_m = TrackOptions{}.follow_tolerance_m;
    ik.rotation_tolerance_rad = TrackOptions{}.follow_tolerance_rad;
    for (std::size_t i = 0; i < log.ticks.size() && !unreachable; ++i)
      if (!solve_inverse_kinematics(model, log.ticks[i].world_from_eef(), model.q_home_rad, ik)
               .reachable)
        unreachable = i;
    std::printf(
        "[ measured ] %s limits: logged q6 past the bound from frame %zu; first frame not followed "
        "%zu "
        "(joints at limit mask %u, max error there %.3g m); first pose no in-limit configuration "
        "reaches: %s; "
        "deadlocks %zu\n",
        limit_set_name(set), first_beyond, *r.first_not_following,
        r.frames[*r.first_not_following].joints_at_limit,
        r.frames[*r.first_not_following].position_error_m,
        unreachable ? std::to_string(*unreachable).c_str() : "none", r.deadlocks);
    EXPECT_LE(*r.first_not_following, first_beyond + 1) << limit_set_name(set);
    for (std::size_t i = 0; i < *r.first_not_following; ++i)
      EXPECT_LE(r.frames[i].position_error_m, 1e-3) << i;
    if (set == LimitSet::kConservative) {
      conservative_stop = *r.first_not_following;
      EXPECT_GE(*r.first_not_following, first_beyond);
      ASSERT_TRUE(unreachable);
      EXPECT_LE(*r.first_not_following,
                *unreachable);  // never claims to follow an unreachable pose
      EXPECT_TRUE(r.frames[*r.first_not_following].joints_at_limit & (1u << 5));
    } else {
      EXPECT_GT(*r.first_not_following, conservative_stop);
      EXPECT_TRUE(r.frames[*r.first_not_following].limited);
    }
    // The log goes on out of reach to its end: one segment, reported to the last frame.
    ASSERT_EQ(r.not_following.size(), 1u);
    EXPECT_EQ(r.not_following[0].last, log.ticks.size() - 1);
    EXPECT_TRUE(r.not_following[0].joints_at_limit & (1u << 5));
    // The limit guard held: every frame's q inside the limits, every frame's motion within the
    // joint speed limits (independent of the tracker's own checks).
    for (std::size_t i = 0; i < r.frames.size(); ++i) {
      EXPECT_TRUE(within_limits(lim, r.frames[i].q_rad, 1e-9)) << i;
      for (int j = 0; j < kFr3Joints && i > 0; ++j) {
        EXPECT_LE(std::abs(r.frames[i].q_rad(j) - r.frames[i - 1].q_rad(j)) / 0.05,
                  lim.qdot_max_rad_s(j) + 1e-9);
      }
    }
  }
}

}  // namespace
}  // namespace tasc
