// Object library: closed, outward meshes; canonical axes = principal directions of the surface
// (area-weighted PCA computed here); sizes = extents; grasp regions that fit the Franka Hand.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <map>
#include <utility>

#include "tasc/core/error.hpp"
#include "tasc/synth/object_library.hpp"

namespace tasc {
namespace {

// Area-weighted second moments of the surface, exact per triangle:
// int_T x x^T dA = A / 12 (sum v v^T + (sum v)(sum v)^T).
Eigen::Matrix3d surface_covariance(const TriangleMesh& m) {
  double area = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3i& t : m.triangles) {
    const Eigen::Vector3d &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const double A = 0.5 * (b - a).cross(c - a).norm();
    const Eigen::Vector3d s = a + b + c;
    area += A;
    first += A * s / 3.0;
    second +=
        A / 12.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  const Eigen::Vector3d mean = first / area;
  return second / area - mean * mean.transpose();
}

TEST(ObjectLibrary, HasThePaperSetAndTheDistractors) {
  for (const char* c : {"banana", "plate", "marker", "mug", "hammer", "peg_block", "box", "can",
                        "bottle", "bowl", "cup", "scale", "tube", "orange", "cabinet", "drawer"})
    EXPECT_TRUE(is_object_category(c)) << c;
  // The seeded --n-objects draw keeps to the first 13 (the datasets made before the real-robot
  // objects stay the same).
  ASSERT_EQ(drawn_object_categories().size(), 13u);
  EXPECT_EQ(drawn_object_categories().back(), "tube");
  EXPECT_FALSE(is_object_category("nail"));
  Rng rng(1);
  EXPECT_THROW(make_object("nail", rng), InputError);
}

TEST(ObjectLibrary, MeshesAreClosedAndOutward) {
  for (const std::string& c : object_categories()) {
    const ObjectInstance o = make_nominal_object(c);
    // Every directed edge appears once and its reverse once: a closed, consistently oriented
    // surface (parts may interpenetrate, each part is closed).
    std::map<std::pair<int, int>, int> edges;
    for (const Eigen::Vector3i& t : o.mesh.triangles)
      for (int k = 0; k < 3; ++k) ++edges[{t[k], t[(k + 1) % 3]}];
    int bad = 0;
    for (const auto& [e, n] : edges)
      if (n != 1 || edges.count({e.second, e.first}) == 0 || edges.at({e.second, e.first}) != 1)
        ++bad;
    EXPECT_EQ(bad, 0) << c;
    EXPECT_GT(o.mesh.signed_volume_m3(), 0.0) << c;
    // Outward: the volume is less than the bounding box volume (an inside-out or self-inverted
    // part would give a wrong sign or overshoot).
    EXPECT_LT(o.mesh.signed_volume_m3(), o.size_m.prod()) << c;
  }
}

TEST(ObjectLibrary, CanonicalAxesArePrincipalDirectionsAndSizesAreExtents) {
  Rng rng(42);
  for (int rep = 0; rep < 3; ++rep)
    for (const std::string& c : object_categories()) {
      const ObjectInstance o = make_object(c, rng);
      const Eigen::AlignedBox3d box = o.mesh.bounds();
      EXPECT_LT((box.center()).norm(), 1e-12) << c << ": origin at the box centre";
      EXPECT_LT((box.sizes() - o.size_m).norm(), 1e-12) << c;
      // The canonical axes are the identity in the object frame (right-handed by construction);
      // check they diagonalise the covariance: correlations between axes small.
      const Eigen::Matrix3d C = surface_covariance(o.mesh);
      for (int i = 0; i < 3; ++i)
        for (int j = i + 1; j < 3; ++j)
          EXPECT_LT(std::abs(C(i, j)) / std::sqrt(C(i, i) * C(j, j)), 0.03)
              << c << " axes " << i << "," << j;
      // Axis 0 is the larger in-plane principal direction (equal for solids of revolution).
      EXPECT_GE(C(0, 0), C(1, 1) * (1.0 - 1e-9)) << c;
      EXPECT_GE(o.size_m.x(), o.size_m.y() - 1e-12) << c;
      // The in-plane eigenvector of largest eigenvalue is +-axis 0 unless the two in-plane
      // eigenvalues are (nearly) equal.
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C.topLeftCorner<2, 2>());
      const double l0 = es.eigenvalues()(1), l1 = es.eigenvalues()(0);
      if (l0 - l1 > 0.05 * l0) {
        EXPECT_GT(std::abs(es.eigenvectors().col(1).x()), std::cos(0.05)) << c;
      }
      // Axis 2 (up) is a principal direction of the 3-D covariance too.
      const Eigen::Vector3d z = C.col(2);
      EXPECT_LT(z.head<2>().norm(), 0.05 * std::abs(z.z()) + 1e-12) << c;
    }
}

TEST(ObjectLibrary, AxesMatchKnownShapes) {
  // Independent facts about the shapes: the hammer handle runs along axis 0 and the head along
  // axis 1; the marker tip (thin end) is at -axis 0; the mug handle sticks out along +axis 0.
  const ObjectInstance hammer = make_nominal_object("hammer");
  EXPECT_NEAR(hammer.size_m.x(), hammer.shape_params.at("length"), 1e-12);
  EXPECT_NEAR(hammer.size_m.y(), hammer.shape_params.at("head_length"), 1e-12);
  const ObjectInstance marker = make_nominal_object("marker");
  double r_min_end = 1, r_max_end = 0;
  for (const auto& v : marker.mesh.vertices) {
    if (v.x() < -marker.size_m.x() / 2 + 1e-9)
      r_min_end = std::min(r_min_end, v.tail<2>().norm() + 1e-12);
    if (v.x() > marker.size_m.x() / 2 - 1e-9) r_max_end = std::max(r_max_end, v.tail<2>().norm());
  }
  EXPECT_LT(r_min_end, 0.004);
  EXPECT_NEAR(r_max_end, marker.shape_params.at("radius"), 1e-9);
  const ObjectInstance mug = make_nominal_object("mug");
  EXPECT_NEAR(mug.size_m.y(), 2 * mug.shape_params.at("radius"), 1e-9);
  EXPECT_GT(mug.size_m.x(), mug.size_m.y() + 0.02);
}

TEST(ObjectLibrary, RealisticSizesAndSeededVariation) {
  // Nominal extents (metres) of the real objects, +-25 %.
  const std::map<std::string, double> longest = {
      {"banana", 0.19}, {"plate", 0.25},     {"marker", 0.135}, {"mug", 0.105},
      {"hammer", 0.30}, {"peg_block", 0.12}, {"can", 0.122},    {"bottle", 0.22},
      {"bowl", 0.16},   {"box", 0.12},       {"cup", 0.09},     {"scale", 0.19},
      {"tube", 0.15},   {"orange", 0.075},   {"cabinet", 0.35}, {"drawer", 0.30}};
  for (const auto& [c, expect] : longest) {
    const ObjectInstance o = make_nominal_object(c);
    EXPECT_NEAR(o.size_m.maxCoeff(), expect, 0.25 * expect) << c;
  }
  Rng a(7), b(7), d(8);
  const ObjectInstance x = make_object("mug", a), y = make_object("mug", b),
                       z = make_object("mug", d);
  EXPECT_EQ(x.shape_params, y.shape_params);
  EXPECT_NE(x.shape_params, z.shape_params);
  const ObjectInstance nominal = make_nominal_object("mug");
  for (const auto& [k, v] : z.shape_params) {
    EXPECT_GE(v, 0.92 * nominal.shape_params.at(k) - 1e-15) << k;
    EXPECT_LE(v, 1.08 * nominal.shape_params.at(k) + 1e-15) << k;
  }
}

TEST(ObjectLibrary, GraspRegionsFitTheFrankaHand) {
  Rng rng(3);
  for (int rep = 0; rep < 5; ++rep)
    for (const std::string& c : object_categories()) {
      const ObjectInstance o = make_object(c, rng);
      if (c == "cabinet") {  // a fixed body: only its mounted drawer front is grasped
        EXPECT_TRUE(o.grasps.empty());
        continue;
      }
      ASSERT_FALSE(o.grasps.empty()) << c;
      const Eigen::AlignedBox3d box = o.mesh.bounds();
      for (const GraspRegion& g : o.grasps) {
        EXPECT_GT(g.width_m, 0.0) << c << " " << g.name;
        EXPECT_LT(g.width_m, kFrankaHandMaxOpening_m) << c << " " << g.name;
        EXPECT_NEAR(g.approach_object.norm(), 1.0, 1e-12);
        EXPECT_NEAR(g.closing_object.norm(), 1.0, 1e-12);
        EXPECT_NEAR(g.approach_object.dot(g.closing_object), 0.0, 1e-12);
        EXPECT_TRUE(box.contains(g.p0_object) && box.contains(g.p1_object)) << c << " " << g.name;
        // The object is no thicker between the jaws than the box allows along the closing axis.
        const double extent = (o.size_m.array() * g.closing_object.cwiseAbs().array()).sum();
        EXPECT_LE(g.width_m, extent + 1e-9) << c << " " << g.name;
        for (const Pose& f : sample_grasp_frames(g, 3)) {
          EXPECT_NEAR(f.linear().determinant(), 1.0, 1e-12);
          EXPECT_LT((f.linear().col(2) - g.approach_object).norm(), 1e-12);
        }
      }
    }
}

}  // namespace
}  // namespace tasc
