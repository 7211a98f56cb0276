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
