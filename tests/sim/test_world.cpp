// The kinematic world: limits on every step, deadlock at the workspace boundary, the grasp model.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "tasc/core/error.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/joint_limits.hpp"
#include "tasc/robot/kinematics.hpp"
#include "tasc/sim/limit_guard.hpp"
#include "tasc/sim/world.hpp"

namespace tasc {
namespace {

// One object: a marker lying at (0.5, 0, r) along world x (its canonical frame = world axes).
std::vector<WorldObject> one_marker() {
  WorldObject o;
  o.name = "marker";
  o.category = "marker";
  o.shape = make_nominal_object("marker");
  o.world_from_object =
      make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.5, 0.0, o.shape.size_m.z() / 2));
  return {o};
}

TEST(LimitGuard, ThrowsOnPositionOrVelocityOutsideTheLimits) {
  const Fr3Model m = make_fr3_model(LimitSet::kConservative);
  const Vector7d q = m.q_home_rad;
  EXPECT_NO_THROW(guard_joint_command(m.limits, q, Vector7d::Zero(), q));
  Vector7d q_bad = q;
  q_bad[3] = m.limits.q_max_rad[3] + 1e-6;
  EXPECT_THROW(guard_joint_command(m.limits, q, Vector7d::Zero(), q_bad), std::logic_error);
  Vector7d qdot = Vector7d::Zero();
  qdot[0] = m.limits.qdot_max_rad_s[0] * 1.001;
  EXPECT_THROW(guard_joint_command(m.limits, q, qdot, q), std::logic_error);
  qdot[0] = std::nan("");
  EXPECT_THROW(guard_joint_command(m.limits, q, qdot, q), std::logic_error);
}

// A scripted user pushing the hand straight away from the base at 0.2 m/s (and twisting it):
// every step stays inside the limits (checked here, independently of the world's own guard), and
// the run ends in a deadlock once the arm is stretched out.
TEST(KinematicWorld, DrivingIntoTheWorkspaceBoundaryDeadlocksWithinTheLimits) {
  for (const LimitSet set : {LimitSet::kConservative, LimitSet::kHardware}) {
    WorldOptions wo;
    wo.limits = set;
    KinematicWorld world(one_marker(), wo);
    const JointLimits limits = fr3_joint_limits(set);
    Vector6d twist;
    twist << 0.2, 0.05, 0.0, 0.0, 0.0, 0.3;
    bool deadlocked = false;
    int steps = 0;
    Vector7d q_prev = world.q();
    for (; steps < 20 * 60 && !deadlocked; ++steps) {
      deadlocked = world.step(twist, GripperCommand::kNone).deadlocked;
      ASSERT_TRUE(within_limits(limits, world.q(), 1e-9)) << "step " << steps;
      const Vector7d qdot = (world.q() - q_prev) / world.dt_s();
      for (int i = 0; i < 7; ++i)
        ASSERT_LE(std::abs(qdot[i]), limits.qdot_max_rad_s[i] + 1e-9) << "joint " << i;
      q_prev = world.q();
    }
    EXPECT_TRUE(deadlocked) << limit_set_name(set);
    // Reached by moving outward: the TCP is much farther from the base than at home (0.307 m).
    EXPECT_GT(world.world_from_tcp().translation().head<2>().norm(), 0.6);
  }
}

TEST(KinematicWorld, ATwistIsFollowedWhereTheArmCan) {
  KinematicWorld world(one_marker(), WorldOptions{});
  const Eigen::Vector3d p0 = world.world_from_tcp().translation();
  Vector6d twist = Vector6d::Zero();
  twist[2] = 0.05;  // up 5 cm/s for one second
  for (int k = 0; k < 20; ++k) EXPECT_FALSE(world.step(twist, GripperCommand::kNone).deadlocked);
  EXPECT_NEAR((world.world_from_tcp().translation() - p0).z(), 0.05, 1e-3);
}

TEST(KinematicWorld, ClosingAtAValidGraspAttachesAndTheObjectFollowsTheHand) {
  const auto objects = one_marker();
  KinematicWorld world(objects, WorldOptions{});
  const std::vector<GraspFrame> frames = world.grasp_frames(0);
  ASSERT_FALSE(frames.empty());
  // Within tolerance: a frame itself, 1 cm off, turned 0.2 rad about the approach.
  Pose near = frames.front().world_from_grasp;
  near.translation() += Eigen::Vector3d(0.01, 0.0, 0.0);
  near.linear() =
      near.linear() * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(world.matching_grasp(near).has_value());
  // Outside: 3 cm above (tolerance 2 cm), or the approach tilted by 0.5 rad.
  Pose far = frames.front().world_from_grasp;
  far.translation().z() += 0.03;
  EXPECT_FALSE(world.matching_grasp(far).has_value());
  Pose tilted = frames.front().world_from_grasp;
  tilted.linear() =
      tilted.linear() * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_FALSE(world.matching_grasp(tilted).has_value());
}

TEST(KinematicWorld, CloseAwayFromObjectsFailsAndAHeldObjectMovesRigidly) {
  KinematicWorld world(one_marker(), WorldOptions{});
  // At home the TCP is 0.49 m above the table: nothing to grasp.
  EXPECT_EQ(world.step(Vector6d::Zero(), GripperCommand::kClose).grasp, GraspEvent::kFailed);
  EXPECT_TRUE(world.hand_closed());
  EXPECT_EQ(world.step(Vector6d::Zero(), GripperCommand::kOpen).grasp,
            GraspEvent::kNone);  // nothing held

  // Drive the TCP onto the marker's middle grasp frame by differential steps toward it.
  const Pose goal = world.grasp_frames(0).front().world_from_grasp;
  for (int k = 0; k < 400; ++k) {
    const Pose& c = world.world_from_tcp();
    Vector6d tw;
    tw.head<3>() = 2.0 * (goal.translation() - c.translation());
    tw.tail<3>() = 2.0 * so3_log(goal.linear() * c.linear().transpose());
    world.step(tw, GripperCommand::kNone);
  }
  ASSERT_LT((world.world_from_tcp().translation() - goal.translation()).norm(), 0.005);
  const KinematicWorld::StepReport attach = world.step(Vector6d::Zero(), GripperCommand::kClose);
  ASSERT_EQ(attach.grasp, GraspEvent::kAttached);
  EXPECT_EQ(attach.object, "marker");
  const Pose tcp_from_object =
      world.world_from_tcp().inverse() * world.objects()[0].world_from_object;
  Vector6d up = Vector6d::Zero();
  up[2] = 0.1;
  up[5] = 0.5;
  for (int k = 0; k < 20; ++k) world.step(up, GripperCommand::kNone);
  const Pose expected = world.world_from_tcp() * tcp_from_object;
  EXPECT_LT((world.objects()[0].world_from_object.translation() - expected.translation()).norm(),
            1e-12);
  EXPECT_GT(world.objects()[0].world_from_object.translation().z(), 0.09);
  // Released: it stays where it is while the hand moves on.
  EXPECT_EQ(world.step(Vector6d::Zero(), GripperCommand::kOpen).grasp, GraspEvent::kReleased);
  const Eigen::Vector3d left = world.objects()[0].world_from_object.translation();
  for (int k = 0; k < 10; ++k) world.step(up, GripperCommand::kNone);
  EXPECT_EQ(world.objects()[0].world_from_object.translation(), left);
}

TEST(KinematicWorld, RebuiltObjectsMatchTheGeneratorsMeshes) {
  Rng rng(7);
  for (const std::string& c : object_categories()) {
    Rng fork = rng.fork(c.size());
    const ObjectInstance a = make_object(c, fork);
    const ObjectInstance b = make_object_from_params(c, a.shape_params, "test");
    ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size()) << c;
    for (std::size_t i = 0; i < a.mesh.vertices.size(); ++i)
      ASSERT_EQ(a.mesh.vertices[i], b.mesh.vertices[i]) << c;
    ASSERT_EQ(a.grasps.size(), b.grasps.size());
  }
  std::map<std::string, double> missing;
  EXPECT_THROW(make_object_from_params("mug", missing, "scene.json"), InputError);
}

}  // namespace
}  // namespace tasc
