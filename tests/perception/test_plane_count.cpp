// Exact speed-ups of the grounding (issue 15): the outputs must not change.
// RANSAC's inner loop (table_plane.cpp counts plane inliers over a structure-of-arrays copy of the
// cloud instead of PCL's per-point loop) must count exactly what PCL's
// SampleConsensusModelPlane::countWithinDistance counts, hypothesis by hypothesis: otherwise
// RANSAC keeps another model and the grounding changes. Checked against PCL itself on points
// placed at the threshold (where rounding decides) and on hypotheses drawn as RANSAC draws them.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <vector>

#include "tasc/core/cpu_features.hpp"
#include "tasc/core/math_constants.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace {

using tasc::perception_detail::count_plane_inliers;
using tasc::perception_detail::grid_radius_neighbours;
using tasc::perception_detail::local_ransac_inliers;
using tasc::perception_detail::pcl_plane_inlier_count;
using tasc::perception_detail::pcl_radius_neighbours;

struct Soa {
  std::vector<float> x, y, z;
  void push(const Eigen::Vector3f& p) {
    x.push_back(p.x());
    y.push_back(p.y());
    z.push_back(p.z());
  }
  std::size_t size() const { return x.size(); }
};

Eigen::Vector3f random_unit(tasc::Rng& rng) {
  Eigen::Vector3f n(static_cast<float>(rng.normal()), static_cast<float>(rng.normal()),
                    static_cast<float>(rng.normal()));
  return n.normalized();
}

TEST(PlaneInlierCount, MatchesPclOnPointsAtTheThreshold) {
  tasc::Rng rng(15);
  for (double threshold : {0.01, 0.005, 0.0125, 0.02}) {
    for (int trial = 0; trial < 50; ++trial) {
      const Eigen::Vector3f n = random_unit(rng);
      const float d = static_cast<float>(rng.uniform(0.3, 2.0));
      // Points whose distance to the plane is the threshold plus a few float ulps either way,
      // plus uniform ones; 1001 points so that the vector loop has a remainder.
      Soa pts;
      for (int k = 0; k < 1001; ++k) {
        const Eigen::Vector3f q(static_cast<float>(rng.uniform(-1, 1)),
                                static_cast<float>(rng.uniform(-1, 1)),
                                static_cast<float>(rng.uniform(0.2, 3)));
        if (k % 3 == 0) {
          pts.push(q);
          continue;
        }
        const float h = static_cast<float>(threshold) *
                        (1.0f + static_cast<float>(rng.uniform_int(-8, 8)) * 1e-7f) *
                        (k % 2 ? 1.0f : -1.0f);
        pts.push(q - (n.dot(q) + d - h) * n);
      }
      const Eigen::Vector4f plane(n.x(), n.y(), n.z(), d);
      const std::size_t pcl = pcl_plane_inlier_count(pts.x.data(), pts.y.data(), pts.z.data(),
                                                     pts.size(), plane, threshold);
      for (const bool avx2 : {true, false}) {  // both copies of the count
        tasc::cpu::avx2_allowed() = avx2;
        const std::size_t ours = count_plane_inliers(pts.x.data(), pts.y.data(), pts.z.data(),
                                                     pts.size(), plane, threshold);
        tasc::cpu::avx2_allowed() = true;
        ASSERT_EQ(ours, pcl) << "threshold " << threshold << " trial " << trial << " avx2 allowed "
                             << avx2;
      }
      ASSERT_GT(pcl, 0u);
      ASSERT_LT(pcl, pts.size());
    }
  }
}

TEST(PlaneInlierCount, MatchesPclOnHypothesesThroughThreePoints) {
  tasc::Rng rng(16);
  // A noisy table and clutter above it, and planes through three of its points (RANSAC's
  // hypotheses, normalized as PCL's computeModelCoefficients does).
  Soa pts;
  for (int k = 0; k < 4800; ++k) {
    const float u = static_cast<float>(rng.uniform(-0.5, 0.5)),
                v = static_cast<float>(rng.uniform(-0.4, 0.4));
    const float h = k % 4 == 0 ? static_cast<float>(rng.uniform(0, 0.3))
                               : static_cast<float>(rng.normal() * 0.003);
    pts.push(Eigen::Vector3f(u, v + 0.5f * h, 1.0f + 0.3f * v - h));
  }
  std::size_t max_count = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Eigen::Vector3f p[3];
    for (auto& q : p) {
      const auto i =
          static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(pts.size()) - 1));
      q = Eigen::Vector3f(pts.x[i], pts.y[i], pts.z[i]);
    }
    Eigen::Vector3f n = (p[1] - p[0]).cross(p[2] - p[0]);
    if (!(n.norm() > 0.0f)) continue;
    n.normalize();
    const Eigen::Vector4f plane(n.x(), n.y(), n.z(), -n.dot(p[0]));
    const std::size_t ours =
        count_plane_inliers(pts.x.data(), pts.y.data(), pts.z.data(), pts.size(), plane, 0.01);
    ASSERT_EQ(ours, pcl_plane_inlier_count(pts.x.data(), pts.y.data(), pts.z.data(), pts.size(),
                                           plane, 0.01))
        << "trial " << trial;
    max_count = std::max(max_count, ours);
  }
  EXPECT_GT(max_count, 3000u);  // some hypotheses found the table
}

}  // namespace

namespace {

// approximate_hull skips blocks of points that cannot reach the hull; the result must be what
// testing every point gives: per direction the first point with the largest d . p (brute force
// here, written from the documented definition), consecutive duplicates removed.
std::vector<Eigen::Vector2d> brute_force_support_hull(const Eigen::Matrix2Xd& q) {
  constexpr int kDirections = 64;
  std::vector<Eigen::Vector2d> hull;
  for (int k = 0; k < kDirections; ++k) {
    const double a = 2.0 * tasc::kPi * k / kDirections;
    const double dx = std::cos(a), dy = std::sin(a);
    Eigen::Index arg = 0;
    double best = -std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < q.cols(); ++i) {
      const double s = dx * q(0, i) + dy * q(1, i);
      if (s > best) best = s, arg = i;
    }
    if (!hull.empty() && hull.back() == Eigen::Vector2d(q.col(arg))) continue;
    hull.emplace_back(q.col(arg));
  }
  while (hull.size() > 1 && hull.back() == hull.front()) hull.pop_back();
  return hull;
}

// approximate_hull of `pts` is, vertex for vertex and bit for bit, the hull found by testing every
// point (brute_force_support_hull), on both paths (its block maxima 4 points and its open
// directions 4 at a time per AVX2 step where the CPU has it, 2 per SSE2 step otherwise). Returns
// the number of vertices.
std::size_t expect_hull_is_brute_force(const std::vector<Eigen::Vector2d>& pts, int trial) {
  Eigen::Matrix2Xd q(2, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) q.col(static_cast<Eigen::Index>(i)) = pts[i];
  const std::vector<Eigen::Vector2d> slow = brute_force_support_hull(q);
  for (const bool avx2 : {true, false}) {
    tasc::cpu::avx2_allowed() = avx2;
    const std::vector<Eigen::Vector2d> fast = tasc::perception_detail::approximate_hull(q);
    tasc::cpu::avx2_allowed() = true;
    EXPECT_EQ(fast.size(), slow.size()) << "trial " << trial << ", avx2 allowed " << avx2;
    if (fast.size() != slow.size()) return slow.size();
    for (std::size_t k = 0; k < fast.size(); ++k)
      EXPECT_TRUE(fast[k].x() == slow[k].x() && fast[k].y() == slow[k].y() &&
                  std::signbit(fast[k].x()) == std::signbit(slow[k].x()) &&
                  std::signbit(fast[k].y()) == std::signbit(slow[k].y()))
          << "trial " << trial << " vertex " << k << ", avx2 allowed " << avx2;  // bit-exact
  }
  return slow.size();
}

TEST(ApproximateHull, SameAsTestingEveryPoint) {
  tasc::Rng rng(17);
  for (int trial = 0; trial < 40; ++trial) {
    // Footprint-like: pixels of a blob in row order, back-projected onto a tilted table (rows of
    // nearly collinear points, ties between points of one row), sometimes on a coarse grid
    // (exact ties), with a far outlier now and then.
    const double cx = rng.uniform(-0.5, 0.5), cy = rng.uniform(-0.5, 0.5);
    const double rx = rng.uniform(0.01, 0.2), ry = rng.uniform(0.01, 0.2);
    const bool grid = trial % 3 == 0;
    std::vector<Eigen::Vector2d> pts;
    for (int v = -60; v <= 60; ++v)
      for (int u = -60; u <= 60; ++u) {
        if (u * u + v * v > 3600 || rng.uniform() < 0.1) continue;
        double x = cx + rx * u / 60.0 + 1e-4 * v, y = cy + ry * v / 60.0;
        if (grid) x = std::round(x * 200.0) / 200.0, y = std::round(y * 200.0) / 200.0;
        pts.emplace_back(x, y);
      }
    if (trial % 4 == 1)
      pts.insert(pts.begin() + static_cast<std::ptrdiff_t>(pts.size() / 2),
                 Eigen::Vector2d(cx + 3 * rx, cy));
    expect_hull_is_brute_force(pts, trial);
    if (HasFailure()) return;
  }
}

// The same on the sets where blocks stay open in many directions or the last block is short:
// small sets (1 to 80 points: one or a few blocks, an odd count), the wall of a cylinder seen from
// the side (every point within depth noise of the hull's arc) and exact repeats of points.
TEST(ApproximateHull, SameAsTestingEveryPointOnSmallSetsAndWalls) {
  tasc::Rng rng(23);
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + trial % 80;
    const bool wall = trial % 2 == 1;
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < n; ++i) {
      if (i > 0 && rng.uniform() < 0.1) {
        pts.push_back(pts[static_cast<std::size_t>(rng.uniform() * i)]);  // an exact repeat
        continue;
      }
      if (wall) {
        const double a = rng.uniform(0.0, tasc::kPi), r = 0.04 + rng.uniform(-1e-3, 1e-3);
        pts.emplace_back(0.3 + r * std::cos(a), -0.2 + r * std::sin(a));
      } else {
        pts.emplace_back(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
      }
    }
    expect_hull_is_brute_force(pts, trial);
    if (HasFailure()) return;
  }
}

// The same on both paths' step edges: footprint-like blobs in row order of every radius 3 to 40
// (most blocks skipped, sparse direction masks), walls and scatters of every size 1 to 99 (blocks
// and AVX2 steps cut short), points on a coarse grid (ties) and exact repeats. No NaN: the callers'
// points are valid readings, and a NaN beside a block's extreme point can hide that point from the
// block's box (Eigen's minCoeff), on both paths alike.
TEST(ApproximateHull, SameAsTestingEveryPointAtStepEdges) {
  tasc::Rng rng(71);
  std::size_t vertices = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const int kind = trial % 3;  // 0: blob, 1: wall, 2: small scatter
    std::vector<Eigen::Vector2d> pts;
    if (kind == 0) {
      const double cx = rng.uniform(-0.5, 0.5), cy = rng.uniform(-0.5, 0.5);
      const double rx = rng.uniform(0.01, 0.2), ry = rng.uniform(0.01, 0.2);
      const int r = static_cast<int>(rng.uniform_int(3, 40));
      for (int v = -r; v <= r; ++v)
        for (int u = -r; u <= r; ++u)
          if (u * u + v * v <= r * r && rng.uniform() > 0.1)
            pts.emplace_back(cx + rx * u / r + 1e-4 * v, cy + ry * v / r);
    } else {
      const int n = 1 + (trial / 3) % 99;
      for (int i = 0; i < n; ++i) {
        if (kind == 1) {
          const double a = rng.uniform(0.0, tasc::kPi), rr = 0.04 + rng.uniform(-1e-3, 1e-3);
          pts.emplace_back(0.3 + rr * std::cos(a), -0.2 + rr * std::sin(a));
        } else {
          pts.emplace_back(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
        }
      }
    }
    if (trial % 4 == 0)  // a coarse grid: exact ties
      for (Eigen::Vector2d& p : pts) p = (p * 100.0).array().round() / 100.0;
    for (std::size_t i = 1; i < pts.size(); ++i)
      if (rng.uniform() < 0.05) pts[i] = pts[static_cast<std::size_t>(rng.uniform() * i)];
    vertices += expect_hull_is_brute_force(pts, trial);
    if (HasFailure()) return;
  }
  EXPECT_GT(vertices, 600u * 8);  // hulls of many vertices (the test is not vacuous)
}

// RANSAC's local samples are drawn by rank from the sorted neighbour list, so the grid search must
// return PCL's KdTree list exactly: the same points (rounding at the radius decides) in the same
// order (ties in distance by index). Points placed at the radius plus a few float ulps either way
// around each query, exact duplicates (equal distances), and a table-like plane with clutter.
TEST(PlaneSampleNeighbours, GridSearchReturnsPclKdTreeList) {
  tasc::Rng rng(16);
  for (double radius : {0.15, 0.05, 0.3}) {
    for (int trial = 0; trial < 4; ++trial) {
      Soa pts;
      const Eigen::Vector3f n = random_unit(rng);
      for (int k = 0; k < 1500; ++k) {
        Eigen::Vector3f q(static_cast<float>(rng.uniform(-0.8, 0.8)),
                          static_cast<float>(rng.uniform(-0.6, 0.6)),
                          static_cast<float>(rng.uniform(0.5, 1.5)));
        if (k % 2 == 0) q -= (n.dot(q) - 0.1f) * n;  // on a plane
        pts.push(q);
      }
      for (int k = 0; k < 50; ++k) pts.push({pts.x[k], pts.y[k], pts.z[k]});  // duplicates
      const std::size_t n_base = pts.size();
      for (std::size_t qi = 0; qi < 60; ++qi) {  // points at the radius of the first 60
        const Eigen::Vector3f c(pts.x[qi], pts.y[qi], pts.z[qi]);
        for (int k = 0; k < 6; ++k) {
          const float r = static_cast<float>(radius) *
                          (1.0f + static_cast<float>(rng.uniform_int(-4, 4)) * 6e-8f);
          pts.push(c + r * random_unit(rng));
        }
      }
      std::size_t compared = 0, neighbours = 0;
      for (std::size_t q = 0; q < n_base; q += 7) {
        const std::vector<int> ours =
            grid_radius_neighbours(pts.x.data(), pts.y.data(), pts.z.data(), pts.size(), q, radius);
        const std::vector<int> pcl =
            pcl_radius_neighbours(pts.x.data(), pts.y.data(), pts.z.data(), pts.size(), q, radius);
        ASSERT_EQ(ours, pcl) << "radius " << radius << ", query " << q;
        ++compared;
        neighbours += ours.size();
      }
      // The lists are long (order and ties exercised): ~100 points within 0.15 m on average.
      EXPECT_GT(neighbours, (radius >= 0.15 ? 10 : 2) * compared);
    }
  }
}

// RANSAC's local draws take the two neighbours by rank from the unsorted list (getSamples in
// table_plane.cpp): the same random numbers and swaps as PCL's drawIndexSampleRadius on its sorted
// list, so the whole RANSAC must return exactly what PCL's SACSegmentation with its own sampler
// and a sorted KdTree returns. Clouds of a table plane, a second plane, clutter above the table,
// duplicated points (ties in distance) and sparse points (neighbour lists of one or two).
TEST(PlaneSampleNeighbours, RankDrawsGiveThePclRansacResult) {
  tasc::Rng rng(21);
  std::size_t compared = 0;
  for (int trial = 0; trial < 12; ++trial) {
    Soa pts;
    const Eigen::Vector3f n = random_unit(rng);
    const Eigen::Vector3f n2 = random_unit(rng);
    const int count = static_cast<int>(rng.uniform_int(200, 2500));
    for (int k = 0; k < count; ++k) {
      Eigen::Vector3f q(static_cast<float>(rng.uniform(-0.8, 0.8)),
                        static_cast<float>(rng.uniform(-0.6, 0.6)),
                        static_cast<float>(rng.uniform(0.5, 1.5)));
      const double kind = rng.uniform();
      const float noise = static_cast<float>(rng.normal() * 0.003);
      if (kind < 0.5)
        q -= (n.dot(q) - 0.1f + noise) * n;  // the table
      else if (kind < 0.7)
        q -= (n2.dot(q) + 0.2f + noise) * n2;  // a second plane
      else if (kind < 0.75)
        q *= static_cast<float>(rng.uniform(2.0, 6.0));  // sparse, far away
      pts.push(q);
    }
    for (int k = 0; k < 40; ++k) pts.push({pts.x[k], pts.y[k], pts.z[k]});  // duplicates
    for (double radius : {0.15, 0.05}) {
      const std::vector<int> ours = local_ransac_inliers(pts.x.data(), pts.y.data(), pts.z.data(),
                                                         pts.size(), radius, 0.01, 300, false);
      const std::vector<int> pcl = local_ransac_inliers(pts.x.data(), pts.y.data(), pts.z.data(),
                                                        pts.size(), radius, 0.01, 300, true);
      ASSERT_EQ(ours, pcl) << "trial " << trial << ", radius " << radius;
      EXPECT_GT(ours.size(), pts.size() / 5);  // a plane was found
      ++compared;
    }
  }
  EXPECT_EQ(compared, 24u);
}

}  // namespace
