// Placement: never overlapping (distance between footprint rectangles computed here from the
// poses, by segment distances), inside the region, resting on the table; clear failure.
#include <gtest/gtest.h>

#include <array>

#include "tasc/core/error.hpp"
#include "tasc/synth/placement.hpp"

namespace tasc {
namespace {

using Quad = std::array<Eigen::Vector2d, 4>;

Quad rectangle(const ObjectInstance& o, const Pose& world_from_object) {
  const Eigen::Vector2d c = world_from_object.translation().head<2>();
  const Eigen::Vector2d ax = world_from_object.linear().col(0).head<2>() * 0.5 * o.size_m.x();
  const Eigen::Vector2d ay = world_from_object.linear().col(1).head<2>() * 0.5 * o.size_m.y();
  return {c + ax + ay, c - ax + ay, c - ax - ay, c + ax - ay};
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

bool inside_convex(const Quad& q, const Eigen::Vector2d& p) {
  int pos = 0, neg = 0;
  for (int i = 0; i < 4; ++i) {
    const double s = cross2(q[(i + 1) % 4] - q[i], p - q[i]);
    pos += s > 0;
    neg += s < 0;
  }
  return pos == 0 || neg == 0;
}

double point_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return (a + t * (b - a) - p).norm();
}

// Distance between two convex quads; 0 when they intersect.
double quad_distance(const Quad& a, const Quad& b) {
  for (const auto& p : a)
    if (inside_convex(b, p)) return 0.0;
  for (const auto& p : b)
    if (inside_convex(a, p)) return 0.0;
  double d = 1e300;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      const auto &a0 = a[i], &a1 = a[(i + 1) % 4], &b0 = b[j], &b1 = b[(j + 1) % 4];
      // Proper crossing of two edges.
      const double d1 = cross2(a1 - a0, b0 - a0), d2 = cross2(a1 - a0, b1 - a0);
      const double d3 = cross2(b1 - b0, a0 - b0), d4 = cross2(b1 - b0, a1 - b0);
      if (d1 * d2 < 0 && d3 * d4 < 0) return 0.0;
      d = std::min({d, point_segment(a0, b0, b1), point_segment(a1, b0, b1),
                    point_segment(b0, a0, a1), point_segment(b1, a0, a1)});
    }
  return d;
}

TEST(Placement, NeverOverlapsAndStaysOnTheTable) {
  const std::vector<std::string> cats = {"plate",  "peg_block", "banana", "hammer", "mug",
                                         "marker", "can",       "box",    "cup",    "tube"};
  PlacementOptions opt;
  int placed_sets = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    Rng rng(seed);
    std::vector<ObjectInstance> objects;
    const std::size_t n = 3 + seed % 8;  // 3..10 objects
    for (std::size_t i = 0; i < n; ++i) objects.push_back(make_object(cats[i], rng));
    const std::vector<Pose> poses = place_objects(objects, opt, rng);
    ASSERT_EQ(poses.size(), n);
    ++placed_sets;
    std::vector<Quad> quads;
    for (std::size_t i = 0; i < n; ++i) {
      const Quad q = rectangle(objects[i], poses[i]);
      quads.push_back(q);
      // The footprint bounds the mesh; the mesh rests on the table; axis 2 is world up.
      const TriangleMesh world = objects[i].mesh.transformed(poses[i]);
      for (const auto& v : world.vertices) {
        Quad grown = q;
        const Eigen::Vector2d c = poses[i].translation().head<2>();
        for (auto& p : grown) p = c + (p - c) * (1.0 + 1e-9);
        EXPECT_TRUE(inside_convex(grown, v.head<2>()));
      }
      EXPECT_NEAR(world.bounds().min().z(), opt.table_height_m, 1e-12);
      EXPECT_LT((poses[i].linear().col(2) - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
      EXPECT_NEAR(poses[i].linear().determinant(), 1.0, 1e-12);
      const Eigen::Vector3d c = poses[i].translation();
      EXPECT_TRUE(c.x() >= opt.x_min_m && c.x() <= opt.x_max_m && c.y() >= opt.y_min_m &&
                  c.y() <= opt.y_max_m);
      for (const auto& p : q) {
        EXPECT_GE(p.x(), opt.x_min_m - opt.max_overhang_m);
        EXPECT_LE(p.x(), opt.x_max_m + opt.max_overhang_m);
        EXPECT_GE(p.y(), opt.y_min_m - opt.max_overhang_m);
        EXPECT_LE(p.y(), opt.y_max_m + opt.max_overhang_m);
      }
    }
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j)
        EXPECT_GE(quad_distance(quads[i], quads[j]), opt.margin_m - 1e-9)
            << "seed " << seed << " " << i << "," << j;
  }
  EXPECT_EQ(placed_sets, 40);
}

TEST(Placement, SeededAndRandomYaw) {
  Rng shape(1);
  std::vector<ObjectInstance> objects = {make_object("hammer", shape),
                                         make_object("banana", shape)};
  Rng a(5), b(5), c(6);
  const auto pa = place_objects(objects, {}, a), pb = place_objects(objects, {}, b),
             pc = place_objects(objects, {}, c);
  EXPECT_TRUE(pa[0].isApprox(pb[0], 0.0) && pa[1].isApprox(pb[1], 0.0));
  EXPECT_FALSE(pa[0].isApprox(pc[0], 1e-6));
  // Over many seeds the yaw covers the circle (not always axis-aligned).
  double min_yaw = 10, max_yaw = -10;
  for (std::uint64_t s = 0; s < 50; ++s) {
    Rng r(s);
    const Pose p = place_objects(objects, {}, r)[0];
    const double yaw = std::atan2(p.linear()(1, 0), p.linear()(0, 0));
    min_yaw = std::min(min_yaw, yaw);
    max_yaw = std::max(max_yaw, yaw);
  }
  EXPECT_LT(min_yaw, -2.5);
  EXPECT_GT(max_yaw, 2.5);
}

TEST(Placement, FailsClearlyWhenObjectsDoNotFit) {
  Rng rng(2);
  std::vector<ObjectInstance> plates;
  for (int i = 0; i < 12; ++i) plates.push_back(make_object("plate", rng));
  PlacementOptions opt;
  opt.restarts = 3;
  opt.attempts_per_object = 100;
  try {
    place_objects(plates, opt, rng);
    FAIL() << "twelve plates (0.25 m) cannot fit on 0.65 m x 0.90 m";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "placement");
    EXPECT_NE(std::string(e.what()).find("cannot place 12 objects"), std::string::npos) << e.what();
  }
}

TEST(Placement, OverlapTestAgreesWithDistance) {
  // footprints_overlap (separating axes) against the segment-distance computation above.
  Rng rng(11);
  const ObjectInstance box = make_object("box", rng);
  int overlaps = 0;
  for (int k = 0; k < 2000; ++k) {
    const Pose pa =
        make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(rng.uniform(-3, 3), Eigen::Vector3d::UnitZ())),
                  Eigen::Vector3d(rng.uniform(0, 0.2), rng.uniform(0, 0.2), 0));
    const Pose pb =
        make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(rng.uniform(-3, 3), Eigen::Vector3d::UnitZ())),
                  Eigen::Vector3d(rng.uniform(0, 0.2), rng.uniform(0, 0.2), 0));
    const double d = quad_distance(rectangle(box, pa), rectangle(box, pb));
    const bool o = footprints_overlap(footprint_of(box, pa), footprint_of(box, pb));
    if (d > 1e-9) {
      EXPECT_FALSE(o) << k;
    }
    if (d == 0.0) {
      EXPECT_TRUE(o) << k;
    }
    overlaps += o;
  }
  EXPECT_GT(overlaps, 100);
  EXPECT_LT(overlaps, 1900);
}

}  // namespace
}  // namespace tasc
