// The cabinet's hinged drawer front in the kinematic world (issue 19): once grasped, the front
// follows the hand projected onto its hinge; the hinge's range holds; a pull the hinge does not
// allow is commanded but not followed, so the deadlock rule ends it. The hinge line is found
// here from the front's mesh (its inner edge at the hinged end), not from the library's Hinge.
#include <gtest/gtest.h>

#include <cmath>

#include "tasc/core/error.hpp"
#include "tasc/sim/world.hpp"

namespace tasc {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Cabinet {
  std::vector<WorldObject> objects;  // cabinet, drawer
  Eigen::Vector3d hinge_point = Eigen::Vector3d::Zero(),
                  hinge_axis = Eigen::Vector3d::UnitZ();  // from the mesh
};

// A cabinet facing the robot (its front toward the base), the drawer front mounted and closed.
Cabinet make_cabinet() {
  Cabinet c;
  WorldObject body, front;
  body.name = body.category = "cabinet";
  body.shape = make_nominal_object("cabinet");
  front.name = front.category = "drawer";
  front.shape = make_nominal_object("drawer");
  body.world_from_object =
      make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(-kPi / 2.0, Eigen::Vector3d::UnitZ())),
                Eigen::Vector3d(0.72, 0.05, body.shape.size_m.z() / 2.0));
  front.world_from_object = body.world_from_object * *mount_pose(body.shape, front.shape);
  front.joint = make_world_joint(*front.shape.hinge, front.world_from_object, "test");
  // The hinge line from the mesh: the front's vertices at its hinged end (least x in its frame)
  // on its inner face (greatest y): the panel's edge, two vertices, top and bottom.
  const auto& v = front.shape.mesh.vertices;
  double x_min = 1e9, y_max = -1e9;
  for (const auto& p : v) x_min = std::min(x_min, p.x());
  for (const auto& p : v)
    if (p.x() < x_min + 1e-9) y_max = std::max(y_max, p.y());
  std::vector<Eigen::Vector3d> edge;
  for (const auto& p : v)
    if (p.x() < x_min + 1e-9 && p.y() > y_max - 1e-9) edge.push_back(front.world_from_object * p);
  EXPECT_EQ(edge.size(), 2u);
  c.hinge_point = edge[0];
  c.hinge_axis = (edge[1] - edge[0]).normalized();
  // Orient the axis so that a positive turn moves the free end away from the cabinet.
  const Eigen::Vector3d lever = front.world_from_object.translation() - c.hinge_point;
  const Eigen::Vector3d out =
      front.world_from_object.translation() - body.world_from_object.translation();
  if (c.hinge_axis.cross(lever).dot(out) < 0.0) c.hinge_axis = -c.hinge_axis;
  c.objects = {body, front};
  return c;
}

Eigen::Vector3d lever_of(const Cabinet& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d r = p - c.hinge_point;
  return r - r.dot(c.hinge_axis) * c.hinge_axis;
}

// The signed angle about the test's hinge axis from lever a to lever b.
double turned(const Cabinet& c, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d la = lever_of(c, a), lb = lever_of(c, b);
  return std::atan2(c.hinge_axis.dot(la.cross(lb)), la.dot(lb));
}

// Drives the open hand onto the handle's grasp and closes it there.
void grasp_handle(KinematicWorld& world) {
  const GraspFrame g = world.grasp_frames(1).front();
  for (int k = 0; k < 400; ++k) {
    const Pose& tcp = world.world_from_tcp();
    Vector6d tw;
    tw.head<3>() = 2.0 * (g.world_from_grasp.translation() - tcp.translation());
    const Eigen::AngleAxisd e(g.world_from_grasp.linear() * tcp.linear().transpose());
    tw.tail<3>() = 2.0 * e.angle() * e.axis();
    if (tw.head<3>().norm() < 1e-4 && e.angle() < 1e-3) break;
    world.step(tw, GripperCommand::kNone);
  }
  const auto rep = world.step(Vector6d::Zero(), GripperCommand::kClose);
  ASSERT_EQ(rep.grasp, GraspEvent::kAttached);
  ASSERT_EQ(rep.object, "drawer");
}

TEST(Articulation, TheFrontFollowsAPullAlongTheArcAboutItsHinge) {
  const Cabinet c = make_cabinet();
  KinematicWorld world(c.objects, WorldOptions{});
  grasp_handle(world);
  const Eigen::Vector3d p0 = world.world_from_tcp().translation();
  const Pose closed = world.objects()[1].world_from_object;
  // The scripted pull: 5 cm/s along the arc's tangent (from the test's hinge line) for 2 s.
  for (int k = 0; k < 40; ++k) {
    const Eigen::Vector3d t =
        c.hinge_axis.cross(lever_of(c, world.world_from_tcp().translation())).normalized();
    Vector6d tw = Vector6d::Zero();
    tw.head<3>() = 0.05 * t;
    const auto rep = world.step(tw, GripperCommand::kNone);
    ASSERT_FALSE(rep.deadlocked) << "tick " << k;
  }
  const Eigen::Vector3d p1 = world.world_from_tcp().translation();
  const double angle = turned(c, p0, p1);
  EXPECT_GT(angle, 0.3);  // about 2 s x 5 cm/s over a lever of about 0.2 m
  // The hand stayed on the arc: same distance from the hinge line, same height.
  EXPECT_NEAR(lever_of(c, p1).norm(), lever_of(c, p0).norm(), 2e-3);
  EXPECT_NEAR(p1.z(), p0.z(), 2e-3);
  // The world's angle and the front's pose are the hand's turn about the hinge.
  ASSERT_TRUE(world.objects()[1].joint.has_value());
  EXPECT_NEAR(world.objects()[1].joint->angle_rad, angle, 0.01);
  const Eigen::Matrix3d R(Eigen::AngleAxisd(angle, c.hinge_axis));
  const Pose expected = make_pose(R, c.hinge_point - R * c.hinge_point) * closed;
  for (const Eigen::Vector3d& v : world.objects()[1].shape.mesh.vertices)
    EXPECT_LT((world.objects()[1].world_from_object * v - expected * v).norm(), 3e-3);
}

TEST(Articulation, PullingAlongTheLeverAgainstTheHingeIsADeadlock) {
  const Cabinet c = make_cabinet();
  KinematicWorld world(c.objects, WorldOptions{});
  grasp_handle(world);
  bool deadlocked = false;
  int ticks = 0;
  for (; ticks < 60 && !deadlocked; ++ticks) {
    Vector6d tw = Vector6d::Zero();
    tw.head<3>() = 0.05 * lever_of(c, world.world_from_tcp().translation())
                              .normalized();  // straight away from the hinge
    deadlocked = world.step(tw, GripperCommand::kNone).deadlocked;
  }
  EXPECT_TRUE(deadlocked);
  // 1 s of commanded, unfollowed motion at 20 Hz (plus the tick it latches on).
  EXPECT_GE(ticks, 20);
  EXPECT_LE(ticks, 22);
  EXPECT_NEAR(world.objects()[1].joint->angle_rad, 0.0, 1e-6);
}

TEST(Articulation, PushingTheClosedFrontIntoTheCabinetIsHeldByTheRangeAndDeadlocks) {
  const Cabinet c = make_cabinet();
  KinematicWorld world(c.objects, WorldOptions{});
  grasp_handle(world);
  bool deadlocked = false;
  for (int k = 0; k < 60 && !deadlocked; ++k) {
    Vector6d tw = Vector6d::Zero();
    tw.head<3>() =
        -0.05 * c.hinge_axis.cross(lever_of(c, world.world_from_tcp().translation())).normalized();
    deadlocked = world.step(tw, GripperCommand::kNone).deadlocked;
    EXPECT_GE(world.objects()[1].joint->angle_rad, 0.0);
  }
  EXPECT_TRUE(deadlocked);
}

TEST(Articulation, AStraightPullOpensTheFrontUntilTheArcTurnsAwayFromIt) {
  // Pulling along the closed front's outward normal (a straight line, not the arc): the front
  // follows the projection, cos(angle) of the pull, until the tracking ratio cos^2 falls below
  // the deadlock rule's 0.1 (angle > acos(sqrt(0.1)) = 1.25 rad); it deadlocks 1 s later.
  const Cabinet c = make_cabinet();
  KinematicWorld world(c.objects, WorldOptions{});
  grasp_handle(world);
  const Eigen::Vector3d out =
      c.hinge_axis.cross(lever_of(c, world.world_from_tcp().translation())).normalized();
  const Eigen::Vector3d p0 = world.world_from_tcp().translation();
  bool deadlocked = false;
  double angle_at_deadlock = 0.0;
  for (int k = 0; k < 400 && !deadlocked; ++k) {
    Vector6d tw = Vector6d::Zero();
    tw.head<3>() = 0.1 * out;
    deadlocked = world.step(tw, GripperCommand::kNone).deadlocked;
    angle_at_deadlock = turned(c, p0, world.world_from_tcp().translation());
  }
  EXPECT_TRUE(deadlocked);
  EXPECT_GT(angle_at_deadlock, std::acos(std::sqrt(0.1)));
}

TEST(Articulation, AHingeAxisThatIsNotAUnitVectorIsBadInput) {
  Hinge h;
  h.axis_object = Eigen::Vector3d(0.0, 0.0, 1.1);
  EXPECT_THROW(make_world_joint(h, Pose::Identity(), "scene.json"), InputError);
}

}  // namespace
}  // namespace tasc
