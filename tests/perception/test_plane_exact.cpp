// The support plane's exact rewrites of session 15 against the algorithms they replaced:
// classify_points' SSE2 pass (two points a step) against the scalar Eigen expression, and
// refit_rounds' moments updated round to round against the region summed every round.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tasc/core/cpu_features.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace {

using tasc::GroundingOptions;
using tasc::PointCloud;
namespace pd = tasc::perception_detail;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

std::uint64_t bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

Eigen::Vector3d random_unit(tasc::Rng& rng) {
  for (;;) {
    const Eigen::Vector3d v(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
    const double norm = v.norm();
    if (norm > 0.1 && norm <= 1.0) return v / norm;
  }
}

// The scalar pass written out with the plain Eigen expression the SSE2 pass replaced.
pd::PlaneRowPass scalar_pass(const std::vector<double>& row, int step, int Ws,
                             const Eigen::Vector3d& n, double d, double threshold, double band_m) {
  pd::PlaneRowPass r;
  r.inlier.assign(static_cast<std::size_t>(Ws), 0);
  for (int x = 0; x < Ws; ++x) {
    const double* p = row.data() + 3 * static_cast<std::ptrdiff_t>(x) * step;
    const double distance = std::abs(n.dot(Eigen::Map<const Eigen::Vector3d>(p)) + d);
    r.inlier[static_cast<std::size_t>(x)] = distance <= threshold ? 1 : 0;
    if (std::abs(distance - threshold) <= band_m) r.band.push_back(x);
    const double norm2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    if (norm2 > r.max_norm2 && std::isfinite(norm2)) r.max_norm2 = norm2;
  }
  return r;
}

}  // namespace

// classify_points' two-points-a-step SSE2 pass gives the scalar Eigen expression's inlier bytes,
// band list and largest finite squared norm bit for bit, with and without the band and the norm:
// random rows (1 to 41 points, odd and even grid widths, so a last single point; steps 1 to 3) of
// planes of every orientation (the six axis directions and random ones), points at random
// heights, near the threshold and its band edges, exactly one threshold off the plane, invalid
// (NaN, one NaN coordinate), infinite, and finite with an overflowing squared norm. The data can
// fail an order change: points whose answer differs when n . p is summed n0 x + (n1 y + n2 z)
// are counted and must occur. The inlier pass alone (plane_regions' rows) also has an AVX2 copy
// (4 points a step): both paths are run.
TEST(PlaneExact, TwoPointPassEqualsTheScalarEigenExpression) {
  tasc::Rng rng(1515);
  const std::vector<Eigen::Vector3d> axes = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                             Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY(),
                                             Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
  int odd_rows = 0, inliers = 0, outliers = 0, banded = 0, invalid = 0, overflow = 0;
  int order_sensitive = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const Eigen::Vector3d n =
        trial < 600 ? axes[static_cast<std::size_t>(trial % 6)] : random_unit(rng);
    const double d = rng.uniform(-3.0, 3.0);
    const double threshold = trial % 2 == 0 ? 0.01 : rng.uniform(1e-4, 0.05);
    const double band_m = trial % 3 == 0 ? 0.001 : rng.uniform(0.0, 0.5 * threshold);
    const int step = static_cast<int>(rng.uniform_int(1, 3));
    const int W = static_cast<int>(rng.uniform_int(1, 41));
    const int Ws = (W + step - 1) / step;
    odd_rows += Ws % 2;
    // Two tangents of the plane for the points' feet.
    const Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    std::vector<double> row(static_cast<std::size_t>(3 * W));
    for (int i = 0; i < W; ++i) {
      const Eigen::Vector3d foot =
          -d * n + rng.uniform(-5.0, 5.0) * t1 + rng.uniform(-5.0, 5.0) * t2;
      const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
      Eigen::Vector3d p;
      switch (rng.uniform_int(0, 9)) {
        case 0:
          p = foot + rng.uniform(-3.0, 3.0) * threshold * n;
          break;
        case 1:
          p = foot + side * threshold * n;
          break;  // on the threshold (to rounding)
        case 2:
          p = foot + side * (threshold + band_m) * n;
          break;  // on the band's far edge
        case 3:
          p = foot + side * (threshold - band_m) * n;
          break;  // on the band's near edge
        case 4:
          p = foot + side * (threshold + rng.uniform(-1.2, 1.2) * band_m) * n;
          break;
        case 5:
          p = Eigen::Vector3d(kNaN, kNaN, kNaN);
          break;  // an invalid pixel
        case 6: {
          p = foot;
          p(rng.uniform_int(0, 2)) = kNaN;
          break;
        }
        case 7: {
          p = foot;
          p(rng.uniform_int(0, 2)) = side * kInf;
          break;
        }
        case 8:
          p = Eigen::Vector3d(1e160, -2e155, 3e150) * side;
          break;  // norm2 overflows
        default:
          p = foot + rng.uniform(-50.0, 50.0) * threshold * n;
          break;
      }
      for (int k = 0; k < 3; ++k) row[static_cast<std::size_t>(3 * i + k)] = p(k);
    }
    const pd::PlaneRowPass want = scalar_pass(row, step, Ws, n, d, threshold, band_m);
    for (const bool with_band : {false, true})
      for (const bool with_norm : {false, true})
        for (const bool avx2 : {true, false}) {  // (the inlier pass alone has an AVX2 copy)
          SCOPED_TRACE("trial " + std::to_string(trial) + " band " + std::to_string(with_band) +
                       " norm " + std::to_string(with_norm) + " avx2 allowed " +
                       std::to_string(avx2));
          tasc::cpu::avx2_allowed() = avx2;
          const pd::PlaneRowPass got = pd::plane_row_pass(row.data(), step, Ws, n, d, threshold,
                                                          band_m, with_band, with_norm);
          tasc::cpu::avx2_allowed() = true;
          ASSERT_EQ(got.inlier, want.inlier);
          if (with_band) {
            ASSERT_EQ(got.band, want.band);
          } else {
            ASSERT_TRUE(got.band.empty());
          }
          if (with_norm) {
            ASSERT_EQ(bits(got.max_norm2), bits(want.max_norm2));
          }
        }
    for (int x = 0; x < Ws; ++x) {
      const double* p = row.data() + 3 * static_cast<std::ptrdiff_t>(x) * step;
      inliers += want.inlier[static_cast<std::size_t>(x)];
      if (std::isnan(p[0] + p[1] + p[2])) ++invalid;
      const double norm2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
      if (std::isinf(norm2) && std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))
        ++overflow;
      const double other = std::abs(n.x() * p[0] + (n.y() * p[1] + n.z() * p[2]) + d);
      const double distance = std::abs(n.dot(Eigen::Map<const Eigen::Vector3d>(p)) + d);
      if ((other <= threshold) != (distance <= threshold) ||
          (std::abs(other - threshold) <= band_m) != (std::abs(distance - threshold) <= band_m))
        ++order_sensitive;
      outliers += want.inlier[static_cast<std::size_t>(x)] == 0 ? 1 : 0;
    }
    banded += static_cast<int>(want.band.size());
  }
  // The cases the data meant to hold are there.
  EXPECT_GT(odd_rows, 1000);
  EXPECT_GT(inliers, 5000);
  EXPECT_GT(outliers, 5000);
  EXPECT_GT(banded, 5000);
  EXPECT_GT(invalid, 1000);
  EXPECT_GT(overflow, 500);
  EXPECT_GT(order_sensitive, 20);
}

namespace {

constexpr int kRefitW = 160, kRefitH = 120;
constexpr double kRefitF = 140.0;

Eigen::Vector3d pixel_ray(int u, int v) {
  return {(u - 0.5 * kRefitW) / kRefitF, (v - 0.5 * kRefitH) / kRefitF, 1.0};
}

// A noisy table seen from above at `pitch` about the camera's x axis and `roll` about its
// forward axis (plane n . p + d = 0, n toward the camera), depth noise 0.2 % with 3 % of the
// readings off by up to 1.5 %, 1 % invalid pixels, nothing beyond
// 8 m, and boxes: pixel rectangles whose points lie on planes 4 to 12 cm above the table.
struct RefitScene {
  PointCloud cloud;
  Eigen::Vector3d n;
  double d = 0.0;
  std::vector<std::array<int, 4>> boxes;  // u0, v0, u1, v1 (exclusive)
};

RefitScene refit_scene(std::uint64_t seed, double pitch, double roll) {
  tasc::Rng rng(seed);
  RefitScene s;
  s.n = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) *
        (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0.0, -1.0, 0.0));
  s.d = 0.8;
  const int nb = static_cast<int>(rng.uniform_int(2, 5));
  for (int b = 0; b < nb; ++b) {
    const int u0 = static_cast<int>(rng.uniform_int(5, kRefitW - 35)),
              v0 = static_cast<int>(rng.uniform_int(kRefitH / 2, kRefitH - 30));
    s.boxes.push_back({u0, v0, u0 + static_cast<int>(rng.uniform_int(20, 30)),
                       v0 + static_cast<int>(rng.uniform_int(20, 28))});
  }
  std::vector<double> heights;
  for (int b = 0; b < nb; ++b) heights.push_back(rng.uniform(0.04, 0.12));
  PointCloud& c = s.cloud;
  c.organized = true;
  c.width_px = kRefitW;
  c.height_px = kRefitH;
  c.points.resize(3, kRefitW * kRefitH);
  c.pixel_index.resize(static_cast<std::size_t>(kRefitW * kRefitH));
  for (int v = 0; v < kRefitH; ++v)
    for (int u = 0; u < kRefitW; ++u) {
      const int i = v * kRefitW + u;
      c.pixel_index[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(i);
      const Eigen::Vector3d r = pixel_ray(u, v);
      double h = 0.0;
      for (int b = 0; b < nb; ++b) {
        const std::array<int, 4>& q = s.boxes[static_cast<std::size_t>(b)];
        if (u >= q[0] && u < q[2] && v >= q[1] && v < q[3])
          h = heights[static_cast<std::size_t>(b)];
      }
      const double t = (h - s.d) / s.n.dot(r);  // n . (t r) + d = h
      // (3 % of the readings off by up to 1.5 %: pixels that leave and join the region as it
      // moves, so the rounds take pixels out of it as well as adding them)
      const double noise =
          rng.bernoulli(0.03) ? rng.uniform(-0.015, 0.015) : rng.normal(0.0, 0.002);
      if (rng.bernoulli(0.01) || !(t > 0.0) || t > 8.0)
        c.points.col(i).setConstant(kNaN);
      else
        c.points.col(i) = (t * (1.0 + noise)) * r;
    }
  return s;
}

// The start: the true plane turned by `turn` about the camera's x axis through the table's point
// under the image centre.
pd::CameraPlane turned_start(const RefitScene& s, double turn) {
  const Eigen::Vector3d r = pixel_ray(kRefitW / 2, 3 * kRefitH / 4);
  const Eigen::Vector3d mid = (-s.d / s.n.dot(r)) * r;
  pd::CameraPlane start;
  start.n_cam = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitX()) * s.n;
  start.d = -start.n_cam.dot(mid);
  return start;
}

void expect_same_result(const pd::RefitRoundsResult& got, const pd::RefitRoundsResult& want) {
  EXPECT_EQ(got.refitted, want.refitted);
  EXPECT_EQ(bits(got.plane.n_cam.x()), bits(want.plane.n_cam.x()));
  EXPECT_EQ(bits(got.plane.n_cam.y()), bits(want.plane.n_cam.y()));
  EXPECT_EQ(bits(got.plane.n_cam.z()), bits(want.plane.n_cam.z()));
  EXPECT_EQ(bits(got.plane.d), bits(want.plane.d));
  EXPECT_EQ(got.plane.inliers, want.plane.inliers);
  EXPECT_TRUE(got.plane.table_px == want.plane.table_px);
}

}  // namespace

// refit_rounds with its moments updated by the pixels each round adds and removes ends in the
// plane, region and inlier count of the rounds that sum the region every round, bit for bit: noisy
// tables with boxes at pitches of 25 to 65 degrees and rolls of -20 to 20 degrees, from starts
// turned by -2 to 2 degrees, on every pixel and on the grids of every 2nd and 3rd pixel. The
// updated moments' plane differs from the summed plane in its bits in some of them (so the
// confirmation compares something), and the rounds move the plane (the start is not the end).
TEST(PlaneExact, UpdatedMomentsRefitEqualsSummingTheRegionEachRound) {
  GroundingOptions o;
  int cases = 0, updated_differs = 0, moved = 0, summed_again = 0;
  for (std::uint64_t seed = 0; seed < 12; ++seed) {
    const double pitch = (25.0 + 40.0 * static_cast<double>(seed) / 11.0) * kPi / 180.0;
    const double roll = (-20.0 + 40.0 * static_cast<double>((seed * 5) % 12) / 11.0) * kPi / 180.0;
    const RefitScene s = refit_scene(seed, pitch, roll);
    const double turn = (-2.0 + 4.0 * static_cast<double>((seed * 7) % 12) / 11.0) * kPi / 180.0;
    const pd::CameraPlane start = turned_start(s, turn);
    for (const int step : {1, 2, 3}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + " step " + std::to_string(step));
      const pd::RefitRoundsResult summed =
          pd::refit_rounds_result(s.cloud, start, step, o, true, false);
      const pd::RefitRoundsResult updated =
          pd::refit_rounds_result(s.cloud, start, step, o, true, true);
      expect_same_result(updated, summed);
      ++cases;
      summed_again += updated.trace.summed_again ? 1 : 0;
      if (!updated.trace.summed_again &&
          (bits(updated.trace.updated_n.x()) != bits(updated.plane.n_cam.x()) ||
           bits(updated.trace.updated_n.y()) != bits(updated.plane.n_cam.y()) ||
           bits(updated.trace.updated_n.z()) != bits(updated.plane.n_cam.z()) ||
           bits(updated.trace.updated_d) != bits(updated.plane.d)))
        ++updated_differs;
      // The rounds moved the plane (by more than 0.2 degrees from the start).
      if (summed.plane.n_cam.dot(start.n_cam) < std::cos(0.2 * kPi / 180.0)) ++moved;
    }
  }
  EXPECT_EQ(summed_again, 0);  // (none of these hits the fallback: see the next tests)
  EXPECT_GT(updated_differs, 3);
  EXPECT_GT(moved, cases / 2);
}

// The fallback, 1: a start with no inliers (the true plane moved 1 m toward the camera): the
// rounds end without a fixed point (a region too small), so the updated rounds run again summed,
// with the summed rounds' answer.
TEST(PlaneExact, UpdatedMomentsRefitFallsBackWhenTheRegionIsTooSmall) {
  GroundingOptions o;
  const RefitScene s = refit_scene(3, 45.0 * kPi / 180.0, 0.0);
  pd::CameraPlane start = turned_start(s, 0.0);
  start.d -= 1.0;
  for (const int step : {1, 2}) {
    const pd::RefitRoundsResult summed =
        pd::refit_rounds_result(s.cloud, start, step, o, true, false);
    const pd::RefitRoundsResult updated =
        pd::refit_rounds_result(s.cloud, start, step, o, true, true);
    EXPECT_TRUE(updated.trace.summed_again);
    EXPECT_EQ(summed.plane.inliers, 0u);
    expect_same_result(updated, summed);
  }
}

// The fallback, 2: the confirmation fails. On a scene whose updated moments' plane differs in its
// bits from the summed one, one pixel in the middle of a box (a component of its own, so the
// region and every round's moments stay as they were) is moved to a distance from the table that
// the two planes classify differently (found here by scanning distances a few 1e-18 m apart):
// the summed plane's mask then flips that pixel, so the rounds run again summed, and the answer
// is still the summed rounds' (and the unmodified scene's plane and region).
TEST(PlaneExact, UpdatedMomentsRefitFallsBackWhenTheSummedPlaneFlipsAPixel) {
  GroundingOptions o;
  const double threshold = o.plane_distance_m;
  int constructed = 0;
  for (std::uint64_t seed = 0; seed < 40 && constructed < 3; ++seed) {
    const RefitScene s = refit_scene(100 + seed, (30.0 + seed) * kPi / 180.0, 0.0);
    const pd::CameraPlane start = turned_start(s, 1.0 * kPi / 180.0);
    const int step = 1 + static_cast<int>(seed % 2);
    const pd::RefitRoundsResult base = pd::refit_rounds_result(s.cloud, start, step, o, true, true);
    if (base.trace.summed_again) continue;
    const Eigen::Vector3d nu = base.trace.updated_n, ne = base.plane.n_cam;
    const double du = base.trace.updated_d, de = base.plane.d;
    if (nu == ne && du == de) continue;
    // The pixel: a box's middle, on the grid.
    const std::array<int, 4>& q = s.boxes[0];
    const int u = ((q[0] + q[2]) / 2 / step) * step, v = ((q[1] + q[3]) / 2 / step) * step;
    const Eigen::Vector3d r = pixel_ray(u, v);
    Eigen::Vector3d p;
    bool found = false;
    for (int k = -20000; k <= 20000 && !found; ++k)
      for (const double side : {1.0, -1.0}) {
        const double dist = side * (threshold + k * 1e-18);
        p = ((dist - du) / nu.dot(r)) * r;
        const bool in_u = std::abs(nu.dot(p) + du) <= threshold,
                   in_e = std::abs(ne.dot(p) + de) <= threshold;
        if (in_u != in_e) {
          found = true;
          break;
        }
      }
    if (!found) continue;
    SCOPED_TRACE("seed " + std::to_string(seed));
    RefitScene m = s;
    m.cloud.points.col(v * kRefitW + u) = p;
    const pd::RefitRoundsResult summed =
        pd::refit_rounds_result(m.cloud, start, step, o, true, false);
    const pd::RefitRoundsResult updated =
        pd::refit_rounds_result(m.cloud, start, step, o, true, true);
    EXPECT_TRUE(updated.trace.summed_again);
    expect_same_result(updated, summed);
    expect_same_result(updated, base);
    ++constructed;
  }
  EXPECT_GT(constructed, 0);
}
