// Success checks on hand-placed objects, against geometry computed here.
#include <gtest/gtest.h>

#include <cmath>

#include "tasc/sim/task_check.hpp"

namespace tasc {
namespace {

WorldObject object_at(const std::string& category, const Eigen::Matrix3d& R,
                      const Eigen::Vector3d& p) {
  WorldObject o;
  o.name = category;
  o.category = category;
  o.shape = make_nominal_object(category);
  o.world_from_object = make_pose(R, p);
  return o;
}

// Lowest world z of the mesh, by brute force.
double lowest_z(const WorldObject& o) {
  double z = 1e9;
  for (const auto& v : o.shape.mesh.vertices) z = std::min(z, (o.world_from_object * v).z());
  return z;
}

TEST(TaskCheck, KindsFromVerbs) {
  EXPECT_EQ(task_kind_from_action("place"), TaskKind::kPlace);
  EXPECT_EQ(task_kind_from_action("Put On"), TaskKind::kPlace);
  EXPECT_EQ(task_kind_from_action("insert"), TaskKind::kInsert);
  EXPECT_EQ(task_kind_from_action("put in"), TaskKind::kInsert);
  EXPECT_EQ(task_kind_from_action("hit"), TaskKind::kHit);
  EXPECT_EQ(task_kind_from_action("pour"), TaskKind::kGeneric);
}

TEST(TaskCheck, PlaceNeedsReleaseFootprintAndRestingHeight) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const WorldObject plate =
      object_at("plate", I, {0.5, 0.0, make_nominal_object("plate").size_m.z() / 2});
  const double plate_top = plate.world_from_object.translation().z() + plate.shape.size_m.z() / 2;
  const double half = make_nominal_object("banana").size_m.z() / 2;
  const RelationTruth place{"banana", "place", "plate", {{2, 2, 1}}};
  // Resting 1 cm above the plate's top, over its centre.
  const WorldObject on = object_at("banana", I, {0.52, 0.01, plate_top + 0.01 + half});
  ASSERT_NEAR(lowest_z(on), plate_top + 0.01, 1e-6);
  EXPECT_TRUE(check_task(place, on, plate, false).satisfied);
  EXPECT_FALSE(check_task(place, on, plate, true).satisfied);  // still in the hand
  // Beside the plate (radius 0.125 m): 0.2 m away.
  EXPECT_FALSE(
      check_task(place, object_at("banana", I, {0.7, 0.0, plate_top + 0.01 + half}), plate, false)
          .satisfied);
  // 10 cm above the top: dropped from high up.
  EXPECT_FALSE(
      check_task(place, object_at("banana", I, {0.5, 0.0, plate_top + 0.1 + half}), plate, false)
          .satisfied);
  // Upside down violates [2, 2, +1] (axis 2 up): 180 degrees off.
  const Eigen::Matrix3d flip = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const TaskStatus st = check_task(
      place, object_at("banana", flip, {0.5, 0.0, plate_top + 0.01 + half}), plate, false);
  EXPECT_FALSE(st.satisfied);
  EXPECT_NEAR(st.constraint_error_rad, M_PI, 1e-9);
}

TEST(TaskCheck, InsertNeedsTheTipInsideTheOpeningAndTheAxesAligned) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const WorldObject mug =
      object_at("mug", I, {0.5, 0.1, make_nominal_object("mug").size_m.z() / 2});
  // The rim: the mug's highest vertices; its centre as the middle of their bounding box (the
  // check uses their centroid: a different computation of the same point).
  double top = -1e9;
  for (const auto& v : mug.shape.mesh.vertices)
    top = std::max(top, (mug.world_from_object * v).z());
  Eigen::AlignedBox3d rim;
  for (const auto& v : mug.shape.mesh.vertices)
    if ((mug.world_from_object * v).z() > top - 1e-9) rim.extend(mug.world_from_object * v);
  const Eigen::Vector3d rim_centre = rim.center();
  // Marker standing: its axis 0 along world z (rotation of -90 degrees about y maps x to z).
  const Eigen::Matrix3d stand =
      Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  ASSERT_NEAR((stand * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  const double half_length = make_nominal_object("marker").size_m.x() / 2;
  const RelationTruth insert{"marker", "insert", "mug", {{0, 2, 1}}};
  const auto marker_with_tip = [&](const Eigen::Vector3d& tip, const Eigen::Matrix3d& R) {
    return object_at("marker", R, tip + Eigen::Vector3d(0, 0, half_length));
  };
  const Eigen::Vector3d inside = rim_centre - Eigen::Vector3d(0, 0, 0.03);
  EXPECT_TRUE(check_task(insert, marker_with_tip(inside, stand), mug, true).satisfied);
  EXPECT_TRUE(check_task(insert, marker_with_tip(inside, stand), mug, false).satisfied);
  // 5 cm to the side (inner radius 0.032 m): outside the opening.
  EXPECT_FALSE(
      check_task(insert, marker_with_tip(inside + Eigen::Vector3d(0.05, 0, 0), stand), mug, true)
          .satisfied);
  // Tip 2 cm above the rim.
  EXPECT_FALSE(check_task(insert, marker_with_tip(rim_centre + Eigen::Vector3d(0, 0, 0.02), stand),
                          mug, true)
                   .satisfied);
  // Tilted 30 degrees (tolerance 15): the constraint fails; 10 degrees passes.
  for (const auto& [deg, ok] : {std::pair{30.0, false}, std::pair{10.0, true}}) {
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix() * stand;
    const WorldObject m = object_at("marker", R, inside + R * Eigen::Vector3d(half_length, 0, 0));
    const TaskStatus st = check_task(insert, m, mug, true);
    EXPECT_NEAR(st.constraint_error_rad, deg * M_PI / 180, 1e-9);
    EXPECT_EQ(st.satisfied, ok) << deg << " degrees: " << st.detail;
  }
}

TEST(TaskCheck, HitNeedsTheStrikingFaceDownOnThePegTop) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const WorldObject block =
      object_at("peg_block", I, {0.5, -0.2, make_nominal_object("peg_block").size_m.z() / 2});
  const double peg_top = block.world_from_object.translation().z() + block.shape.size_m.z() / 2;
  // Hammer with its axis 1 pointing down (constraint [1, 2, -1]): +90 degrees about x maps y to z,
  // so -90 maps y to -z.
  const Eigen::Matrix3d down =
      Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  ASSERT_NEAR((down * Eigen::Vector3d::UnitY() + Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  const RelationTruth hit{"hammer", "hit", "peg_block", {{1, 2, -1}}};
  WorldObject hammer = object_at("hammer", down, Eigen::Vector3d::Zero());
  // Put the head's lowest face on the peg top: shift the hammer so that its lowest vertices'
  // centroid (computed here by brute force) lands there.
  double lo = 1e9;
  for (const auto& v : hammer.shape.mesh.vertices) lo = std::min(lo, (down * v).z());
  Eigen::Vector3d face = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& v : hammer.shape.mesh.vertices)
    if ((down * v).z() < lo + 0.002) face += down * v, ++n;
  face /= n;
  const Eigen::Vector3d peg_centre(0.5, -0.2, peg_top);
  hammer.world_from_object = make_pose(down, peg_centre - face);
  EXPECT_TRUE(check_task(hit, hammer, block, true).satisfied);
  EXPECT_FALSE(check_task(hit, hammer, block, false).satisfied);  // let go of it
  WorldObject high = hammer;
  high.world_from_object.translation().z() += 0.03;
  EXPECT_FALSE(check_task(hit, high, block, true).satisfied);
  WorldObject aside = hammer;
  aside.world_from_object.translation().x() += 0.05;
  EXPECT_FALSE(check_task(hit, aside, block, true).satisfied);
  // Head up instead of down.
  const Eigen::Matrix3d up =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_NEAR(
      check_task(hit, object_at("hammer", up, hammer.world_from_object.translation()), block, true)
          .constraint_error_rad,
      M_PI, 1e-9);
}

}  // namespace
}  // namespace tasc
