// Collisions of the replay world (issue 19) against a brute-force computation that shares nothing
// with collision.cpp: exhaustive point-triangle distances and the generalized winding number over
// every triangle of the mesh (no CGAL, no trees), on grids of points.
//   - a scripted hand driven down into a mug's wall is reported at exactly the first tick where
//     the brute force finds the mug's solid deeper than the tolerance inside a hand box, and the
//     closed-loop trial fails `disturbed` on that tick;
//   - a hand passing 5 mm beside the mug is never reported;
//   - the held marker lowered into the mug's opening is not reported (and the insert succeeds);
//     the same marker lowered off-centre, 2.45 mm into the inner wall and rim, is exempt only in
//     an insert's final stage.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "sim_fixture.hpp"
#include "support/brute_force_geometry.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/robot/inverse_kinematics.hpp"
#include "tasc/robot/kinematics.hpp"
#include "tasc/sim/collision.hpp"
#include "tasc/sim/collision_rule.hpp"
#include "tasc/sim/task_check.hpp"
#include "tasc/sim/world.hpp"

namespace tasc {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGrid_m = 0.0005;  // brute-force grid spacing

// ---- Brute force ------------------------------------------------------------------------------

// A mesh placed in the world: world-frame triangles.
struct PlacedMesh {
  std::vector<std::array<Eigen::Vector3d, 3>> tri;
  Eigen::AlignedBox3d box;
  PlacedMesh(const TriangleMesh& m, const Pose& world_from_object) {
    for (const Eigen::Vector3i& t : m.triangles) {
      tri.push_back({world_from_object * m.vertices[t[0]], world_from_object * m.vertices[t[1]],
                     world_from_object * m.vertices[t[2]]});
      for (const auto& v : tri.back()) box.extend(v);
    }
  }
  double distance(const Eigen::Vector3d& p) const {  // exhaustive
    double best = std::numeric_limits<double>::infinity();
    for (const auto& t : tri)
      best = std::min(best, (test::closest_on_triangle(p, t[0], t[1], t[2]) - p).norm());
    return best;
  }
  // Generalized winding number (solid angles, van Oosterom & Strackee): ~1 inside a closed mesh.
  bool inside(const Eigen::Vector3d& p) const {
    if (!box.contains(p)) return false;
    double omega = 0.0;
    for (const auto& t : tri) {
      const Eigen::Vector3d a = t[0] - p, b = t[1] - p, c = t[2] - p;
      const double la = a.norm(), lb = b.norm(), lc = c.norm();
      const double num = a.dot(b.cross(c));
      const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
      omega += 2.0 * std::atan2(num, den);
    }
    return omega / (4.0 * kPi) > 0.5;
  }
};

// Deepest point of the mesh's solid inside a hand box: max over grid points of the box that lie
// inside the solid of their distance to the box's boundary (0 when none).
double box_depth(const PlacedMesh& mesh, const HandBox& b, const Pose& world_from_tcp) {
  double best = 0.0;
  const Eigen::Vector3d size = b.hi_grasp - b.lo_grasp;
  const Eigen::Vector3i n = (size / kGrid_m).array().ceil().cast<int>();
  for (int i = 0; i <= n.x(); ++i)
    for (int j = 0; j <= n.y(); ++j)
      for (int k = 0; k <= n.z(); ++k) {
        const Eigen::Vector3d f(static_cast<double>(i) / n.x(), static_cast<double>(j) / n.y(),
                                static_cast<double>(k) / n.z());
        const Eigen::Vector3d local = b.lo_grasp + f.cwiseProduct(size);
        const double to_face =
            std::min((local - b.lo_grasp).minCoeff(), (b.hi_grasp - local).minCoeff());
        if (to_face <= best) continue;
        if (mesh.inside(world_from_tcp * local)) best = to_face;
      }
  return best;
}

// Smallest distance between a hand box's surface (grid) and the mesh.
double box_distance(const PlacedMesh& mesh, const HandBox& b, const Pose& world_from_tcp,
                    double grid_m) {
  double best = std::numeric_limits<double>::infinity();
  const Eigen::Vector3d size = b.hi_grasp - b.lo_grasp;
  const Eigen::Vector3i n = (size / grid_m).array().ceil().cast<int>();
  for (int i = 0; i <= n.x(); ++i)
    for (int j = 0; j <= n.y(); ++j)
      for (int k = 0; k <= n.z(); ++k) {
        if (i != 0 && i != n.x() && j != 0 && j != n.y() && k != 0 && k != n.z())
          continue;  // surface only
        const Eigen::Vector3d f(static_cast<double>(i) / n.x(), static_cast<double>(j) / n.y(),
                                static_cast<double>(k) / n.z());
        best = std::min(best, mesh.distance(world_from_tcp * (b.lo_grasp + f.cwiseProduct(size))));
      }
  return best;
}

// Deepest point of mesh a's surface inside mesh b's solid and vice versa (grid on the triangles
// near the other's box): its distance to the other surface.
double mesh_depth(const PlacedMesh& a, const PlacedMesh& b) {
  double best = 0.0;
  const auto one_way = [&](const PlacedMesh& from, const PlacedMesh& into) {
    for (const auto& t : from.tri) {
      Eigen::AlignedBox3d tb(t[0]);
      tb.extend(t[1]);
      tb.extend(t[2]);
      if (!tb.intersects(into.box)) continue;
      const double longest =
          std::max({(t[1] - t[0]).norm(), (t[2] - t[1]).norm(), (t[0] - t[2]).norm()});
      const int n = std::max(1, static_cast<int>(std::ceil(longest / (2.0 * kGrid_m))));
      for (int i = 0; i <= n; ++i)
        for (int j = 0; i + j <= n; ++j) {
          const Eigen::Vector3d p = t[0] + (static_cast<double>(i) / n) * (t[1] - t[0]) +
                                    (static_cast<double>(j) / n) * (t[2] - t[0]);
          if (!into.inside(p)) continue;
          best = std::max(best, into.distance(p));
        }
    }
  };
  one_way(a, b);
  one_way(b, a);
  return best;
}

// ---- The scene: a nominal mug with its handle along +x, a marker
// ---------------------------------

WorldObject nominal(const std::string& category, const Pose& world_from_object) {
  WorldObject o;
  o.name = category;
  o.category = category;
  o.shape = make_nominal_object(category);
  o.world_from_object = world_from_object;
  return o;
}

WorldObject mug_at(double x, double y) {
  const ObjectInstance m = make_nominal_object("mug");
  return nominal("mug",
                 make_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(x, y, m.size_m.z() / 2.0)));
}

Eigen::Vector3d mug_axis(const WorldObject& mug) { return object_geometry(mug).top_centre_world; }
double param(const WorldObject& o, const std::string& name) {
  return o.shape.shape_params.at(name);
}

// The home hand (TCP pointing down, y_tcp = -y world) moved to a TCP position by IK.
Vector7d q_for(const Eigen::Vector3d& p_tcp,
               const Eigen::Matrix3d& R = Eigen::Vector3d(1, -1, -1).asDiagonal()) {
  const Fr3Model model = make_fr3_model(kDefaultLimitSet);
  const InverseKinematicsResult ik =
      solve_inverse_kinematics(model, make_pose(R, p_tcp), model.q_home_rad);
  EXPECT_TRUE(ik.reachable) << p_tcp.transpose();
  return ik.q_rad;
}

// A twist toward a TCP position at `speed`, holding orientation R.
Vector6d toward(const Pose& tcp, const Eigen::Vector3d& goal, double speed_mps,
                const Eigen::Matrix3d& R) {
  Vector6d tw = Vector6d::Zero();
  Eigen::Vector3d v = 20.0 * (goal - tcp.translation());
  if (v.norm() > speed_mps) v *= speed_mps / v.norm();
  tw.head<3>() = v;
  tw.tail<3>() = 2.0 * so3_log(R * tcp.linear().transpose());
  return tw;
}

const Eigen::Matrix3d kDown = Eigen::Vector3d(1, -1, -1).asDiagonal();

WorldOptions with_collisions() {
  WorldOptions wo;
  wo.collisions = true;
  return wo;
}

// Start of the drive-through: the left finger (y_tcp = -y world) centred over the mug's wall on
// the -y side, its tip 46 mm above the rim, so that descending 5 mm per tick the tip is 4 mm
// into the rim at tick 9 (the brute force decides the tick; the test checks it is clear-cut).
Eigen::Vector3d drive_start(const WorldObject& mug, const FrankaHandModel& hand) {
  const Eigen::Vector3d axis = mug_axis(mug);
  const double wall_centre = param(mug, "radius") - param(mug, "wall") / 2.0;
  const double finger_centre = hand.max_opening_m / 2.0 + hand.finger_thickness_m / 2.0;
  const double tip_z = object_geometry(mug).top_z + 0.046;
  return Eigen::Vector3d(axis.x(), axis.y() - wall_centre + finger_centre,
                         tip_z + hand.pad_length_m / 2.0);
}

TEST(Collision, HandDrivenIntoAMugIsReportedAtTheFirstContactTick) {
  const WorldObject mug = mug_at(0.5, 0.05);
  const PlacedMesh brute(mug.shape.mesh, mug.world_from_object);
  const FrankaHandModel hand;
  KinematicWorld world({mug}, with_collisions());
  world.reset(q_for(drive_start(mug, hand)));
  int reported = -1, brute_first = -1;
  for (int tick = 0; tick < 20 && (reported < 0 || brute_first < 0); ++tick) {
    Vector6d tw = Vector6d::Zero();
    tw.z() = -0.1;
    tw.tail<3>() = 2.0 * so3_log(kDown * world.world_from_tcp().linear().transpose());
    const KinematicWorld::StepReport rep = world.step(tw, GripperCommand::kNone);
    if (rep.contact && reported < 0) {
      reported = tick;
      EXPECT_EQ(rep.contact->object, "mug");
      EXPECT_EQ(rep.contact->part, "left_finger");
    }
    double depth = 0.0;
    for (const HandBox& b :
         franka_hand_boxes(hand, hand.max_opening_m / 2.0, hand.max_opening_m / 2.0))
      depth = std::max(depth, box_depth(brute, b, world.world_from_tcp()));
    // The crossing must be clear-cut for the grid: never within 2 grid steps of the tolerance.
    ASSERT_GT(std::abs(depth - kContactTolerance_m), 2.0 * kGrid_m)
        << "tick " << tick << " depth " << depth;
    if (depth > kContactTolerance_m && brute_first < 0) brute_first = tick;
  }
  ASSERT_GE(brute_first, 1) << "the hand must start clear of the mug";
  EXPECT_EQ(reported, brute_first);
}

TEST(Collision, ClosedLoopTrialThroughTheMugFailsDisturbedOnThatTick) {
  // A robot that ignores the user: from home to the drive-through start, then straight down.
  class DriveThrough : public AssistMethod {
   public:
    explicit DriveThrough(Eigen::Vector3d start) : start_(std::move(start)) {}
    const std::string& name() const override { return name_; }
    void start(const Pose&) override { descending_ = false; }
    MethodOutput step(const MethodInput& in) override {
      MethodOutput out;
      out.mode = AssistMode::kTeleop;
      if (!descending_ && (in.world_from_tcp.translation() - start_).norm() < 1e-3)
        descending_ = true;
      out.twist = descending_ ? toward(in.world_from_tcp,
                                       in.world_from_tcp.translation() - Eigen::Vector3d(0, 0, 1),
                                       0.1, kDown)
                              : toward(in.world_from_tcp, start_, 0.1, kDown);
      return out;
    }

   private:
    std::string name_ = "drive-through";
    Eigen::Vector3d start_;
    bool descending_ = false;
  };
  auto scene = test::make_replay_scene("marker-mug", 7);
  const RelationTruth& rel = scene->truth.relations[scene->truth.required.front()];
  // The scene's mug (its own seeded shape) where the world-level test has the nominal one; every
  // other object out of the way (behind the base).
  std::optional<WorldObject> scene_mug;
  for (std::size_t i = 0; i < scene->objects.size(); ++i) {
    WorldObject& o = scene->objects[i];
    if (o.name == rel.target) {
      ASSERT_EQ(o.category, "mug");
      o.world_from_object = make_pose(Eigen::Matrix3d::Identity(),
                                      Eigen::Vector3d(0.5, 0.05, o.shape.size_m.z() / 2.0));
      scene_mug = o;
    } else {
      o.world_from_object.translation() =
          Eigen::Vector3d(-0.6, -0.3 + 0.2 * static_cast<double>(i), o.shape.size_m.z() / 2.0);
    }
  }
  ASSERT_TRUE(scene_mug);
  const WorldObject& mug = *scene_mug;
  const Eigen::Vector3d start = drive_start(mug, FrankaHandModel{});
  DriveThrough robot(start);
  ReplayOptions options;
  options.world.collisions = true;
  const TrialResult r = run_closed_loop_trial(
      *scene, {"marker-mug", MethodId::kTeleop, scene->id, 1}, options, true, robot);
  EXPECT_FALSE(r.success);
  ASSERT_EQ(r.failure, TrialFailure::kDisturbed);
  // The same robot in a bare world: the brute force's first tick deeper than the tolerance.
  const PlacedMesh brute(mug.shape.mesh, mug.world_from_object);
  KinematicWorld world(scene->objects, options.world);
  DriveThrough again(start);
  again.start(world.world_from_tcp());
  int first = -1, reported = -1;
  for (int tick = 0; tick < 2000 && first < 0; ++tick) {
    MethodInput in;
    in.world_from_tcp = world.world_from_tcp();
    const KinematicWorld::StepReport rep =
        world.step(again.step(in).twist, r.trace.ticks.at(static_cast<std::size_t>(tick)).gripper);
    if (rep.contact && reported < 0) reported = tick;
    double depth = 0.0;
    for (const HandBox& b : franka_hand_boxes(FrankaHandModel{}, 0.04, 0.04))
      if ((world.world_from_tcp().translation() - mug_axis(mug)).norm() < 0.2)
        depth = std::max(depth, box_depth(brute, b, world.world_from_tcp()));
    if (depth > kContactTolerance_m) first = tick;
  }
  ASSERT_GE(first, 0);
  EXPECT_EQ(reported, first);
  EXPECT_EQ(r.trace.ticks.size(), static_cast<std::size_t>(first + 1));
  EXPECT_DOUBLE_EQ(r.completion_time_s, static_cast<double>(first + 1) * world.dt_s());
  // With collisions off the same robot drives on through the mug.
  options.world.collisions = false;
  options.timeout_s = 5.0;
  DriveThrough third(start);
  EXPECT_NE(run_closed_loop_trial(*scene, {"marker-mug", MethodId::kTeleop, scene->id, 1}, options,
                                  false, third)
                .failure,
            TrialFailure::kDisturbed);
}

TEST(Collision, HandPassingFiveMillimetresBesideTheMugIsNotReported) {
  const WorldObject mug = mug_at(0.5, 0.05);
  const PlacedMesh brute(mug.shape.mesh, mug.world_from_object);
  const FrankaHandModel hand;
  const Eigen::Vector3d axis = mug_axis(mug);
  // The right finger (-y_tcp = +y world, toward the mug) with its outer face 5 mm from the outer
  // wall, its tip 3 cm below the rim (the palm 2.4 cm above it); the hand moves along +x past it.
  const double outer = hand.max_opening_m / 2.0 + hand.finger_thickness_m;
  const double y = axis.y() - param(mug, "radius") - 0.005 - outer;
  const double z = object_geometry(mug).top_z - 0.03 + hand.pad_length_m / 2.0;
  KinematicWorld world({mug}, with_collisions());
  world.reset(q_for(Eigen::Vector3d(axis.x() - 0.1, y, z)));
  const Eigen::Vector3d goal(axis.x() + 0.1, y, z);
  double closest = std::numeric_limits<double>::infinity();
  for (int tick = 0; tick < 60; ++tick) {
    const KinematicWorld::StepReport rep =
        world.step(toward(world.world_from_tcp(), goal, 0.1, kDown), GripperCommand::kNone);
    EXPECT_FALSE(rep.contact) << "tick " << tick << ": " << rep.contact->part;
    if (std::abs(world.world_from_tcp().translation().x() - axis.x()) < 0.02)
      for (const HandBox& b :
           franka_hand_boxes(hand, hand.max_opening_m / 2.0, hand.max_opening_m / 2.0))
        closest = std::min(closest, box_distance(brute, b, world.world_from_tcp(), 0.001));
  }
  EXPECT_NEAR(world.world_from_tcp().translation().x(), goal.x(), 1e-3);
  // It did pass close: the brute-force clearance is 5 mm (IK drift and the 48-gon within 1 mm).
  EXPECT_NEAR(closest, 0.005, 0.001);
}

// The marker held vertically by a horizontal hand, its
// lowest point 2 cm above the rim over a point `offset_m` from the mug's axis (-x side); lowered
// until its lowest point is 3 cm below the rim. Returns the first contact and the brute-force
// depth between the marker and the mug at the end.
struct Lowering {
  std::optional<Contact> contact;
  double depth_m = 0.0;
  TaskStatus insert;
};
Lowering lower_marker(double offset_m, const CollisionRule& rule) {
  const WorldObject mug = mug_at(0.5, 0.05);
  const Eigen::Vector3d axis = mug_axis(mug);
  // x_tcp = -z (the marker's axis vertical), z_tcp horizontal toward +x-y (the palm away from the
  // handle): turned 90 degrees about y, then -45 degrees about the vertical (reachable under the
  // conservative limits).
  const Eigen::Matrix3d R =
      Eigen::Matrix3d(Eigen::AngleAxisd(-kPi / 4.0, Eigen::Vector3d::UnitZ())) *
      Eigen::Matrix3d(Eigen::AngleAxisd(kPi / 2.0, Eigen::Vector3d::UnitY()));
  WorldObject marker = nominal("marker", Pose::Identity());
  const Pose object_from_grasp = sample_grasp_frames(marker.shape.grasps.front(), 1).front();
  const double grasp_above_tip = [&] {  // the marker's lowest point below the grasp, held this way
    const ObjectGeometry g = mesh_geometry(
        marker.shape.mesh, make_pose(R, Eigen::Vector3d::Zero()) * object_from_grasp.inverse());
    return -g.bottom_z;
  }();
  const double rim = object_geometry(mug).top_z;
  const Eigen::Vector3d start(axis.x() - offset_m, axis.y(), rim + 0.02 + grasp_above_tip);
  marker.world_from_object = make_pose(R, start) * object_from_grasp.inverse();
  KinematicWorld world({mug, marker}, with_collisions());
  world.reset(q_for(start, R));
  world.set_collision_rule(rule);
  EXPECT_EQ(world.step(Vector6d::Zero(), GripperCommand::kClose).grasp, GraspEvent::kAttached);
  const Eigen::Vector3d goal = start - Eigen::Vector3d(0, 0, 0.05);
  Lowering out;
  for (int tick = 0; tick < 40 && !out.contact; ++tick)
    out.contact =
        world.step(toward(world.world_from_tcp(), goal, 0.1, R), GripperCommand::kNone).contact;
  out.depth_m =
      mesh_depth(PlacedMesh(world.objects()[1].shape.mesh, world.objects()[1].world_from_object),
                 PlacedMesh(mug.shape.mesh, mug.world_from_object));
  RelationTruth insert;
  insert.actor = "marker";
  insert.target = "mug";
  insert.action = "insert";
  insert.constraints = {{0, 2, 1}};
  out.insert = check_task(insert, world.objects()[1], world.objects()[0], true);
  return out;
}

TEST(Collision, HeldMarkerEnteringTheMugsOpeningIsNotReported) {
  const CollisionRule insert{1, 0, final_stage_exemption(TaskKind::kInsert)};
  const Lowering centred = lower_marker(0.0, insert);
  EXPECT_FALSE(centred.contact) << centred.contact->part << " " << centred.contact->object;
  EXPECT_DOUBLE_EQ(centred.depth_m, 0.0);  // brute force: the marker touches nothing
  EXPECT_TRUE(centred.insert.satisfied) << centred.insert.detail;
  // Without an exemption too (the opening is wide enough): the exemption is not what lets it in.
  EXPECT_FALSE(lower_marker(0.0, CollisionRule{1, 0, ContactExemption::kNone}).contact);
  // Off-centre: the marker's side 2.45 mm into the inner wall (under half the 5 mm wall, so every
  // point of it inside the wall is nearest the inner wall or the rim). The brute force finds it
  // deeper than the tolerance; only the insert's final-stage exemption lets it through.
  const WorldObject mug = mug_at(0.5, 0.05), marker = nominal("marker", Pose::Identity());
  const double offset =
      param(mug, "radius") - param(mug, "wall") + 0.00245 - param(marker, "radius");
  const Lowering exempt = lower_marker(offset, insert);
  EXPECT_FALSE(exempt.contact) << exempt.contact->part << " " << exempt.contact->object;
  EXPECT_GT(exempt.depth_m, kContactTolerance_m);
  const Lowering counted = lower_marker(offset, CollisionRule{1, 0, ContactExemption::kNone});
  ASSERT_TRUE(counted.contact);
  EXPECT_EQ(counted.contact->part, "held");
  EXPECT_EQ(counted.contact->object, "mug");
}

TEST(Collision, ExemptionsAreAFunctionOfTheRelationKind) {
  EXPECT_EQ(final_stage_exemption(task_kind_from_action("put on")),
            ContactExemption::kTargetTopAndInterior);
  EXPECT_EQ(final_stage_exemption(task_kind_from_action("insert")),
            ContactExemption::kTargetTopAndInterior);
  EXPECT_EQ(final_stage_exemption(task_kind_from_action("hit")), ContactExemption::kNone);
  EXPECT_EQ(final_stage_exemption(task_kind_from_action("wave at")), ContactExemption::kNone);
}

TEST(Collision, TheTableCountsAndCollisionsOffReportNothing) {
  // The home hand lowered straight down onto the table: the fingertips (pad_length/2 below the
  // TCP) reach z = -tolerance when the TCP is at pad_length/2 - tolerance.
  const FrankaHandModel hand;
  for (const bool on : {true, false}) {
    WorldOptions wo;
    wo.collisions = on;
    KinematicWorld world({}, wo);
    world.reset(q_for(Eigen::Vector3d(0.45, 0.0, 0.05)));
    std::optional<Contact> contact;
    double tcp_z = 0.0;
    for (int tick = 0; tick < 80 && !contact; ++tick) {
      Vector6d tw = Vector6d::Zero();
      tw.z() = -0.02;
      tw.tail<3>() = 2.0 * so3_log(kDown * world.world_from_tcp().linear().transpose());
      contact = world.step(tw, GripperCommand::kNone).contact;
      tcp_z = world.world_from_tcp().translation().z();
    }
    if (!on) {
      EXPECT_FALSE(contact);
      continue;
    }
    ASSERT_TRUE(contact);
    EXPECT_EQ(contact->object, "table");
    // 1 mm per tick: reported on the first tick past the tolerance.
    EXPECT_LT(tcp_z, hand.pad_length_m / 2.0 - kContactTolerance_m);
    EXPECT_GT(tcp_z, hand.pad_length_m / 2.0 - kContactTolerance_m - 0.0011);
  }
}

}  // namespace
}  // namespace tasc
