// SimulatedUser against scripted robots (issue 13, item 7): a robot that does what the user asks
// (stage transitions through to the release), one that turns the hand onto another valid grasp
// (the user re-chooses its grasp), and one that turns against the user (the fighting rule).
#include <gtest/gtest.h>

#include "sim_fixture.hpp"
#include "tasc/geometry/so3.hpp"

namespace tasc {
namespace {

const ReplayScene& banana_plate() {
  static const auto scene = test::make_replay_scene("banana-plate", 103);
  return *scene;
}

// A noise-free keyboard user that reacts at once: every decision is reproducible by hand.
UserOptions exact_user() {
  UserOptions o;
  o.position_noise_m = o.rotation_noise_rad = 0.0;
  o.wrong_key_probability = 0.0;
  o.reaction_time_s = 0.0;
  return o;
}

Vector6d twist_of(const UserCommand& c) {
  Vector6d t;
  t << c.lin_mps, c.rot_radps;
  return t;
}

const RelationTruth& task(const ReplayScene& s) {
  return s.truth.relations[s.truth.required.front()];
}

// One tick: the robot executes `twist` with the user's gripper command; grasp results go back.
KinematicWorld::StepReport tick(KinematicWorld& world, SimulatedUser& user, const UserCommand& c,
                                const Vector6d& twist) {
  const KinematicWorld::StepReport rep = world.step(twist, c.gripper);
  if (rep.grasp == GraspEvent::kAttached || rep.grasp == GraspEvent::kFailed)
    user.on_grasp_result(rep.grasp, rep.object);
  return rep;
}

TEST(SimulatedUser, StagesFollowEachOtherThroughToTheRelease) {
  const ReplayScene& s = banana_plate();
  KinematicWorld world(s.objects, WorldOptions{});
  SimulatedUser user(exact_user(), task(s), 1);
  std::vector<UserStage> stages = {user.stage()};
  bool attached = false, released = false;
  for (int k = 0; k < 2400 && user.stage() != UserStage::kDone; ++k) {
    const UserStage before = user.stage();
    const UserCommand c = user.act(world, world.world_from_tcp());
    if (c.gripper == GripperCommand::kClose) {
      // It closes only where the world accepts a grasp of the banana.
      const auto g = world.matching_grasp(world.world_from_tcp());
      ASSERT_TRUE(g.has_value());
      EXPECT_EQ(world.objects()[g->object].name, "banana");
      EXPECT_EQ(before, UserStage::kDescend);
    }
    const auto rep = tick(world, user, c, twist_of(c));
    attached = attached || (rep.grasp == GraspEvent::kAttached && rep.object == "banana");
    if (rep.grasp == GraspEvent::kReleased) {
      released = true;
      EXPECT_EQ(before, UserStage::kLower);
    }
    if (user.stage() != stages.back()) stages.push_back(user.stage());
  }
  EXPECT_EQ(stages,
            (std::vector<UserStage>{UserStage::kApproach, UserStage::kDescend,
                                    UserStage::kTransport, UserStage::kLower, UserStage::kDone}));
  EXPECT_TRUE(attached);
  EXPECT_TRUE(released);
  EXPECT_TRUE(user.released());
}

TEST(SimulatedUser, ReChoosesItsGraspWhenTheRobotTurnsTheHandOntoAnother) {
  const ReplayScene& s = banana_plate();
  KinematicWorld world(s.objects, WorldOptions{});
  SimulatedUser user(exact_user(), task(s), 2);
  for (int k = 0; k < 20; ++k) {
    const UserCommand c = user.act(world, world.world_from_tcp());
    tick(world, user, c, twist_of(c));
  }
  const Eigen::Matrix3d goal_before = user.last_goal().linear();
  // The scripted robot turns the hand by pi about its approach axis: the jaw-flip twin of the
  // grasp the user was heading for is now the one that needs the least turning.
  const int steps = 40;
  for (int k = 0; k < steps; ++k) {
    const Eigen::Vector3d z = world.world_from_tcp().linear().col(2);
    Vector6d turn = Vector6d::Zero();
    turn.tail<3>() = z * (3.14159265358979323846 / (steps * world.dt_s()));
    world.step(turn, GripperCommand::kNone);
  }
  user.act(world, world.world_from_tcp());
  const Eigen::Matrix3d goal_after = user.last_goal().linear();
  EXPECT_GT(geodesic_angle(goal_before, goal_after), 2.5);  // the other twin, pi away
  EXPECT_LT(geodesic_angle(goal_after, world.world_from_tcp().linear()),
            geodesic_angle(goal_before, world.world_from_tcp().linear()));
}

// Runs until the user first asks for a rotation, then lets `robot` answer it; returns the ticks
// after that on which the user asked for a rotation again, within `window` ticks.
int rotations_after_first(bool fight, int window) {
  const ReplayScene& s = banana_plate();
  KinematicWorld world(s.objects, WorldOptions{});
  SimulatedUser user(exact_user(), task(s), 3);
  int k = 0;
  UserCommand c;
  for (; k < 2400; ++k) {
    c = user.act(world, world.world_from_tcp());
    if (c.rotation()) break;
    tick(world, user, c, twist_of(c));
  }
  EXPECT_TRUE(c.rotation());
  int rotations = 0;
  for (int j = 0; j < window; ++j) {
    Vector6d t = twist_of(c);
    if (fight) t.tail<3>() = -2.0 * c.rot_radps;  // the robot turns the other way, faster
    tick(world, user, c, t);
    c = user.act(world, world.world_from_tcp());
    rotations += c.rotation() ? 1 : 0;
  }
  return rotations;
}

TEST(SimulatedUser, StopsTurningForAWhileWhenTheRobotTurnsAgainstIt) {
  // Keyboard, 20 Hz: fight_pause_s = 1 s is 20 ticks without rotation after the first fought one.
  const int window = 15;
  EXPECT_EQ(rotations_after_first(true, window), 0);
  // With a robot that follows, the same user keeps turning (so the check above can fail).
  EXPECT_GT(rotations_after_first(false, window), 0);
}

}  // namespace
}  // namespace tasc
