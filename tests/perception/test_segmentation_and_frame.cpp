// The pieces behind the 1 cm centres, on hand-made inputs with closed-form answers: the windowed
// segmentation bridges dropouts in a thin ring without linking across a depth jump; the in-plane
// box of a mug-like footprint follows its mirror axis; the approximate footprint hull.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <set>

#include "organized_grid.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace {

using tasc::GroundingOptions;
using tasc::PointCloud;
namespace pd = tasc::perception_detail;

constexpr double kPi = 3.14159265358979323846;
using tasc::test::kF;
using tasc::test::kH;
using tasc::test::kW;
using tasc::test::organized_cloud;
std::vector<std::uint8_t> valid_pixels(const PointCloud& c) { return tasc::test::finite_mask(c); }

std::set<int> labels_of(const std::vector<int>& labels) {
  std::set<int> s;
  for (int l : labels)
    if (l >= 0) s.insert(l);
  return s;
}

}  // namespace

TEST(Segmentation, RingWithDropoutsStaysOneComponent) {
  // A 2-px-wide ring at 0.9 m with every third pixel along it missing in a checkerboard-like
  // pattern (as edge dropouts leave a thin rim): 4-neighbour links break it, links up to 2 px
  // apart keep it whole.
  const PointCloud c = organized_cloud([](int u, int v) {
    const double r = std::hypot(u - 60.0, v - 50.0);
    if (r < 30.0 || r >= 32.0) return 0.0;
    if ((u + 2 * v) % 3 == 0) return 0.0;  // dropout
    return 0.9;
  });
  const std::vector<std::uint8_t> cand = valid_pixels(c);
  GroundingOptions o;
  o.link_radius_px = 1;
  const std::size_t pieces = labels_of(pd::segment_candidates(c, cand, o)).size();
  EXPECT_GT(pieces, 1u) << "the pattern should break 4-neighbour connectivity";
  o.link_radius_px = 2;
  const std::vector<int> labels = pd::segment_candidates(c, cand, o);
  EXPECT_EQ(labels_of(labels).size(), 1u);
  for (int i = 0; i < kW * kH; ++i)
    EXPECT_EQ(labels[static_cast<std::size_t>(i)] >= 0, cand[static_cast<std::size_t>(i)] != 0);
}

TEST(Segmentation, WiderWindowDoesNotLinkAcrossADepthJump) {
  // Two patches side by side, 1 px apart, at 0.90 and 0.95 m: the jump (50 mm) exceeds
  // 2 % * 0.90 + 4 mm = 22 mm, so they stay apart for any window; a 10 mm step is linked.
  for (const double far : {0.95, 0.91}) {
    const PointCloud c = organized_cloud([&](int u, int v) {
      if (v < 30 || v >= 70) return 0.0;
      if (u >= 20 && u < 59) return 0.90;
      if (u >= 60 && u < 100) return far;
      return 0.0;
    });
    GroundingOptions o;
    o.link_radius_px = 3;
    const std::size_t n = labels_of(pd::segment_candidates(c, valid_pixels(c), o)).size();
    EXPECT_EQ(n, far > 0.93 ? 2u : 1u) << "far patch at " << far << " m";
  }
}

TEST(ObjectFrame, MugLikeFootprintBoxFollowsTheHandle) {
  // A disc of radius 37 mm (dense) with a 10 mm wide handle reaching 68 mm from the centre along
  // direction phi, standing on the table z = 0, top 95 mm. The footprint is mirror-symmetric
  // about the handle's line, so axis 0 = +-(cos phi, sin phi); the box along it spans
  // [-37, 68] mm x [-37, 37] mm: centre 15.5 mm from the disc centre along the handle,
  // z = 95 / 2 mm.
  for (const double phi_deg : {0.0, 30.0, 72.5, 135.0}) {
    const double phi = phi_deg * kPi / 180.0;
    const Eigen::Vector2d d(std::cos(phi), std::sin(phi)), p(-d.y(), d.x());
    const Eigen::Vector2d disc_centre(0.40, -0.10);
    std::vector<Eigen::Vector3d> pts;
    // The interior is seen only on one side (as a cup's inner bottom, partly below the height
    // cut): it skews the principal directions but not the footprint's outline.
    const Eigen::Vector2d skew(std::cos(1.0), std::sin(1.0));
    for (double x = -0.037; x <= 0.037 + 1e-12; x += 0.001)
      for (double y = -0.037; y <= 0.037 + 1e-12; y += 0.001)
        if (x * x + y * y <= 0.037 * 0.037 + 1e-12 &&
            (x * x + y * y >= 0.033 * 0.033 || skew.dot(Eigen::Vector2d(x, y)) > 0.0)) {
          const Eigen::Vector2d q = disc_centre + x * d + y * p;
          pts.emplace_back(q.x(), q.y(), 0.095);
        }
    for (double s = 0.037; s <= 0.068 + 1e-12; s += 0.002)
      for (double t = -0.005; t <= 0.005 + 1e-12; t += 0.0025) {
        const Eigen::Vector2d q = disc_centre + s * d + t * p;
        pts.emplace_back(q.x(), q.y(), 0.06);
      }
    Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(pts.size()));
    for (std::size_t i = 0; i < pts.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = pts[i];
    // The case is hard: the major principal direction is more than 10 degrees off the handle.
    const Eigen::Vector2d mean = m.topRows<2>().rowwise().mean();
    const Eigen::Matrix2Xd c = m.topRows<2>().colwise() - mean;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(c * c.transpose());
    EXPECT_LT(std::abs(es.eigenvectors().col(1).dot(d)), std::cos(10.0 * kPi / 180.0))
        << "phi " << phi_deg;
    const pd::ObjectFrame f = pd::pca_frame(m, Eigen::Vector3d::UnitZ(), 0.0);
    const Eigen::Vector2d a0 = f.axes.col(0).head<2>();
    EXPECT_GT(std::abs(a0.dot(d)), std::cos(1.0 * kPi / 180.0)) << "phi " << phi_deg;
    const Eigen::Vector2d expected = disc_centre + 0.5 * (0.068 - 0.037) * d;
    EXPECT_NEAR((f.centre.head<2>() - expected).norm(), 0.0, 0.001) << "phi " << phi_deg;
    EXPECT_NEAR(f.centre.z(), 0.5 * 0.095, 1e-9);
    EXPECT_NEAR(f.extents(0), 0.068 + 0.037, 0.0015) << "axis 0 = the long side, along the handle";
    EXPECT_NEAR(f.extents(1), 0.074, 0.0015);
    EXPECT_NEAR(f.axes.determinant(), 1.0, 1e-9);
  }
}

TEST(ObjectFrame, ApproximateHullOfACircle) {
  // Points on a circle of radius r: the hull's vertices are input points, counter-clockwise, and
  // its area lies between the inscribed 64-gon's and the circle's.
  const double r = 0.05;
  Eigen::Matrix2Xd q(2, 1000);
  for (int i = 0; i < 1000; ++i)
    q.col(i) << 0.3 + r * std::cos(0.00731 + 2 * kPi * i / 1000),
        r * std::sin(0.00731 + 2 * kPi * i / 1000);
  const std::vector<Eigen::Vector2d> h = pd::approximate_hull(q);
  ASSERT_GE(h.size(), 60u);
  double area2 = 0.0;
  for (std::size_t k = 0; k < h.size(); ++k) {
    EXPECT_NEAR((h[k] - Eigen::Vector2d(0.3, 0.0)).norm(), r, 1e-12);
    area2 += h[k].x() * h[(k + 1) % h.size()].y() - h[(k + 1) % h.size()].x() * h[k].y();
  }
  EXPECT_GT(area2, 0.0) << "counter-clockwise";
  const double inscribed = 0.5 * 64 * r * r * std::sin(2 * kPi / 64);
  EXPECT_GE(0.5 * area2, inscribed * 0.999);
  EXPECT_LE(0.5 * area2, kPi * r * r);
  // Every input point is inside the hull grown by r (1 - cos(pi / 64)).
  for (int i = 0; i < 1000; i += 7) {
    const Eigen::Vector2d c(0.3, 0.0);
    const Eigen::Vector2d shrunk = c + (1.0 - 1.3e-3) * (Eigen::Vector2d(q.col(i)) - c);
    EXPECT_TRUE(pd::inside_hull(h, shrunk)) << i;
  }
}

namespace {
Eigen::Matrix3Xd matrix_of(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = pts[i];
  return m;
}
std::vector<Eigen::Vector2d> hull_of(const Eigen::Matrix3Xd& m) {
  return pd::approximate_hull(m.topRows<2>());
}
}  // namespace

TEST(ObjectFrame, HalfSeenBottleIsBoxedByItsWidestCircle) {
  // A bottle on the table z = 0: body radius 33 mm up to 0.15 m, neck radius 12 mm up to 0.20 m,
  // centre c. Seen obliquely from horizontal direction `toward` (the camera side), only the near
  // half of the body's side wall is visible (the shoulder hides the top), and all of the neck's
  // top. The visible points' box misses the body's far half (its centre 7-10 mm off c); the
  // frame is the circle's: centre c, in-plane extents 66 mm, z = 0.1 m.
  const Eigen::Vector2d c(0.55, -0.12);
  const double r = 0.033, r_neck = 0.012;
  for (const double toward_deg : {0.0, 20.0, 135.0, 250.0}) {
    const double a = toward_deg * kPi / 180.0;
    const Eigen::Vector2d toward(std::cos(a), std::sin(a));
    std::vector<Eigen::Vector3d> pts;
    for (int k = 0; k < 360; ++k) {
      const Eigen::Vector2d u(std::cos(k * kPi / 180.0), std::sin(k * kPi / 180.0));
      if (u.dot(toward) < 0.0) continue;  // the far half of the body is hidden
      for (double z = 0.005; z <= 0.15; z += 0.005)
        pts.emplace_back(c.x() + r * u.x(), c.y() + r * u.y(), z);
    }
    for (double x = -r_neck; x <= r_neck; x += 0.001)
      for (double y = -r_neck; y <= r_neck; y += 0.001)
        if (x * x + y * y <= r_neck * r_neck) pts.emplace_back(c.x() + x, c.y() + y, 0.2);
    const Eigen::Matrix3Xd m = matrix_of(pts);
    const Eigen::Vector2d box_centre =
        0.5 * (m.topRows<2>().rowwise().minCoeff() + m.topRows<2>().rowwise().maxCoeff());
    ASSERT_GT((box_centre - c).norm(), 0.005) << "the case is hard: the visible box is off";
    const pd::FootprintCircle circle = pd::footprint_circle(hull_of(m));
    EXPECT_TRUE(circle.round()) << toward_deg;
    const pd::ObjectFrame f = pd::pca_frame(m, Eigen::Vector3d::UnitZ(), 0.0);
    EXPECT_NEAR((f.centre.head<2>() - c).norm(), 0.0, 0.0005) << toward_deg;
    EXPECT_NEAR(f.centre.z(), 0.1, 1e-9);
    EXPECT_NEAR(f.extents(0), 2 * r, 0.0005);
    EXPECT_NEAR(f.extents(1), 2 * r, 0.0005);
  }
}

TEST(ObjectFrame, BoxesAndCurvedObjectsAreNotCircles) {
  // A 120 x 60 mm box footprint (dense, rotated 25 degrees): its corners lie on a circle, but
  // the hull has no vertices between them; pca_frame keeps its box (centre, extents).
  const double t = 25.0 * kPi / 180.0;
  const Eigen::Vector2d d(std::cos(t), std::sin(t)), p(-d.y(), d.x()), c(0.4, 0.2);
  std::vector<Eigen::Vector3d> box;
  for (double x = -0.06; x <= 0.06 + 1e-12; x += 0.002)
    for (double y = -0.03; y <= 0.03 + 1e-12; y += 0.002) {
      const Eigen::Vector2d q = c + x * d + y * p;
      box.emplace_back(q.x(), q.y(), 0.05);
    }
  const Eigen::Matrix3Xd mb = matrix_of(box);
  EXPECT_FALSE(pd::footprint_circle(hull_of(mb)).round());
  const pd::ObjectFrame f = pd::pca_frame(mb, Eigen::Vector3d::UnitZ(), 0.0);
  EXPECT_NEAR((f.centre.head<2>() - c).norm(), 0.0, 1e-9);
  EXPECT_NEAR(f.extents(0), 0.12, 1e-9);
  EXPECT_NEAR(f.extents(1), 0.06, 1e-9);
  // A banana-like curved tube: 28 mm thick along an arc of radius 100 mm spanning 110 degrees.
  // Its outer curve is a circle arc, but covers less than the half circle a solid of revolution
  // shows.
  std::vector<Eigen::Vector3d> banana;
  for (double a = -55.0; a <= 55.0; a += 1.0)
    for (double s = -0.014; s <= 0.014 + 1e-12; s += 0.002) {
      const double ar = a * kPi / 180.0;
      banana.emplace_back((0.1 + s) * std::cos(ar), (0.1 + s) * std::sin(ar), 0.03);
    }
  EXPECT_FALSE(pd::footprint_circle(hull_of(matrix_of(banana))).round());
}

TEST(ObjectFrame, FootprintCircleOfAFullDisc) {
  // The hull of a dense disc: the circle through it is the disc's (within the 64-direction hull's
  // sampling), covering the whole turn.
  std::vector<Eigen::Vector3d> disc;
  const Eigen::Vector2d c(-0.2, 0.35);
  for (double x = -0.04; x <= 0.04 + 1e-12; x += 0.0005)
    for (double y = -0.04; y <= 0.04 + 1e-12; y += 0.0005)
      if (x * x + y * y <= 0.04 * 0.04) disc.emplace_back(c.x() + x, c.y() + y, 0.0);
  const pd::FootprintCircle circle = pd::footprint_circle(hull_of(matrix_of(disc)));
  EXPECT_TRUE(circle.round());
  EXPECT_NEAR((circle.centre - c).norm(), 0.0, 1e-4);
  EXPECT_NEAR(circle.radius_m, 0.04, 5e-4);
  EXPECT_GT(circle.coverage_rad, 1.9 * kPi);
}
