// Scale-Fruits (issue 19): two place relations in sequence, banana and orange onto the scale. The
// task holds only when both fruits rest on the scale; the poses are built here from the meshes
// (the scale's top and each fruit's lowest point), independently of the checks' own geometry.
#include <gtest/gtest.h>

#include <limits>

#include "tasc/sim/task_check.hpp"
#include "tasc/sim/world.hpp"

namespace tasc {
namespace {

WorldObject object(const std::string& category, const Eigen::Vector3d& at) {
  WorldObject o;
  o.name = o.category = category;
  o.shape = make_nominal_object(category);
  o.world_from_object = make_pose(Eigen::Matrix3d::Identity(), at);
  return o;
}

double mesh_z(const WorldObject& o, bool top) {
  double z =
      top ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  for (const auto& v : o.shape.mesh.vertices) {
    const double w = (o.world_from_object * v).z();
    z = top ? std::max(z, w) : std::min(z, w);
  }
  return z;
}

// The fruit with its lowest point `above_m` over the scale's top, its centre `dx` along the scale.
void rest_on(WorldObject& fruit, const WorldObject& scale, double dx, double above_m) {
  const double top = mesh_z(scale, true);
  fruit.world_from_object.translation() =
      scale.world_from_object.translation() + Eigen::Vector3d(dx, 0.0, 0.0);
  fruit.world_from_object.translation().z() = 0.0;
  fruit.world_from_object.translation().z() = top + above_m - mesh_z(fruit, false);
}

void rest_on_table(WorldObject& fruit, const Eigen::Vector3d& xy) {
  fruit.world_from_object.translation() = xy;
  fruit.world_from_object.translation().z() = 0.0;
  fruit.world_from_object.translation().z() = -mesh_z(fruit, false);
}

std::vector<RelationTruth> scale_fruits() {
  return {{"banana", "place", "scale", {{2, 2, 1}}}, {"orange", "place", "scale", {{2, 2, 1}}}};
}

struct Layout {
  WorldObject scale = object("scale", {0.5, 0.0, 0.0}), banana = object("banana", {0.0, 0.0, 0.0}),
              orange = object("orange", {0.0, 0.0, 0.0});
  Layout() { scale.world_from_object.translation().z() = scale.shape.size_m.z() / 2.0; }
  TaskStatus check() const {
    const KinematicWorld world({scale, banana, orange}, WorldOptions{});
    return check_tasks(scale_fruits(), world);
  }
};

TEST(ScaleFruits, BothFruitsOnTheScaleSucceed) {
  Layout l;
  rest_on(l.banana, l.scale, -0.045, 0.002);
  rest_on(l.orange, l.scale, 0.05, 0.002);
  const TaskStatus st = l.check();
  EXPECT_TRUE(st.satisfied) << st.detail;
}

TEST(ScaleFruits, OneFruitOnTheScaleIsNotEnough) {
  Layout l;
  rest_on(l.banana, l.scale, -0.045, 0.002);
  rest_on_table(l.orange, {0.3, 0.25, 0.0});  // still where it started
  const TaskStatus st = l.check();
  EXPECT_FALSE(st.satisfied);
  EXPECT_EQ(st.detail.rfind("orange:", 0), 0u) << st.detail;
}

TEST(ScaleFruits, AFruitDroppedBesideTheScaleFails) {
  Layout l;
  rest_on(l.banana, l.scale, -0.045, 0.002);
  // On the table just past the scale's edge (half its length + the orange's radius + 1 cm).
  rest_on_table(l.orange, l.scale.world_from_object.translation() +
                              Eigen::Vector3d(l.scale.shape.size_m.x() / 2.0 +
                                                  l.orange.shape.size_m.x() / 2.0 + 0.01,
                                              0.0, 0.0));
  const TaskStatus st = l.check();
  EXPECT_FALSE(st.satisfied);
  EXPECT_EQ(st.detail.rfind("orange:", 0), 0u) << st.detail;
  // ... and the same fruit dropped 5 cm above the scale (not resting) fails too.
  rest_on(l.orange, l.scale, 0.05, 0.05);
  EXPECT_FALSE(l.check().satisfied);
}

TEST(ScaleFruits, TheVerbsPickTheirChecks) {
  EXPECT_EQ(task_kind_from_action("place"), TaskKind::kPlace);
  EXPECT_EQ(task_kind_from_action("open"), TaskKind::kOpen);
  EXPECT_EQ(task_kind_from_action("Pull open"), TaskKind::kOpen);
  EXPECT_EQ(judged_at(TaskKind::kOpen), JudgedAt::kWhileHeld);
  EXPECT_EQ(judged_at(TaskKind::kPlace), JudgedAt::kRelease);
  EXPECT_EQ(judged_at(TaskKind::kInsert), JudgedAt::kWhileHeld);
}

}  // namespace
}  // namespace tasc
