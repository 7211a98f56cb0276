// The two real RealSense frames in ../shared/real-captures load with the plain intrinsics reader
// and back-project to a table: a seeded RANSAC plane fit (written here, independent of the
// module) holds a large share of the valid points, at a plausible distance, facing the camera.
// Skips cleanly when the captures are absent (they are not part of the repository).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "tasc/core/rng.hpp"
#include "tasc/scene/point_cloud.hpp"
#include "tasc/scene/scene_io.hpp"

namespace fs = std::filesystem;

namespace {

fs::path captures_dir() {
  if (const char* env = std::getenv("TASC_REAL_CAPTURES")) return env;
  return fs::path(TASC_SOURCE_DIR) / ".." / "shared" / "real-captures";
}

struct PlaneFit {
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();  // unit normal, oriented toward the camera
  double d = 0.0;                                // n . p = d; |d| = distance of the camera centre
  double inlier_share = 0.0;
};

// RANSAC with a fixed seed: 3-point hypotheses, inliers within tol_m, best count wins, then a
// least-squares refit (PCA of the inliers).
PlaneFit ransac_plane(const Eigen::Matrix3Xd& pts, double tol_m, int iterations,
                      std::uint64_t seed) {
  tasc::Rng rng(seed);
  const Eigen::Index n = pts.cols();
  std::size_t best = 0;
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_d = 0.0;
  for (int it = 0; it < iterations; ++it) {
    const Eigen::Vector3d a = pts.col(rng.uniform_int(0, n - 1)),
                          b = pts.col(rng.uniform_int(0, n - 1)),
                          c = pts.col(rng.uniform_int(0, n - 1));
    Eigen::Vector3d nn = (b - a).cross(c - a);
    if (nn.norm() < 1e-9) continue;
    nn.normalize();
    const double dd = nn.dot(a);
    std::size_t count = 0;
    for (Eigen::Index i = 0; i < n; i += 3) count += std::abs(nn.dot(pts.col(i)) - dd) < tol_m;
    if (count > best) {
      best = count;
      best_n = nn;
      best_d = dd;
    }
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::size_t m = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    if (std::abs(best_n.dot(pts.col(i)) - best_d) < tol_m) {
      mean += pts.col(i);
      ++m;
    }
  mean /= static_cast<double>(m);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < n; ++i)
    if (std::abs(best_n.dot(pts.col(i)) - best_d) < tol_m)
      cov += (pts.col(i) - mean) * (pts.col(i) - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  PlaneFit f;
  f.n = es.eigenvectors().col(0);
  f.d = f.n.dot(mean);
  if (f.d > 0) {  // orient toward the camera at the origin: n . (0 - p) > 0
    f.n = -f.n;
    f.d = -f.d;
  }
  std::size_t in = 0;
  for (Eigen::Index i = 0; i < n; ++i) in += std::abs(f.n.dot(pts.col(i)) - f.d) < tol_m;
  f.inlier_share = static_cast<double>(in) / static_cast<double>(n);
  return f;
}

void check_capture(const std::string& name) {
  const fs::path dir = captures_dir();
  if (!fs::exists(dir / (name + "-depth.png")))
    GTEST_SKIP() << "real captures not found in " << dir;
  const tasc::Scene s = tasc::load_capture(dir / (name + "-color.png"), dir / (name + "-depth.png"),
                                           dir / "camera_params.json");
  // The README's published intrinsics, read back through x_offset / y_offset / img_width.
  EXPECT_EQ(s.camera.width_px, 640);
  EXPECT_EQ(s.camera.height_px, 480);
  EXPECT_DOUBLE_EQ(s.camera.K(0, 0), 612.937);
  EXPECT_DOUBLE_EQ(s.camera.K(1, 1), 613.173);
  EXPECT_DOUBLE_EQ(s.camera.K(0, 2), 322.549);
  EXPECT_DOUBLE_EQ(s.camera.K(1, 2), 248.158);
  EXPECT_EQ(s.camera.depth_scale, 1000.0);  // millimetres unless the file says otherwise

  tasc::DepthToCloudOptions o;
  o.max_depth_m = 3.0;
  const tasc::PointCloud c = tasc::depth_to_cloud(s, o);
  ASSERT_GT(c.size(), 640u * 480u / 2);  // most pixels have a reading
  const PlaneFit f = ransac_plane(c.points, 0.01, 200, 42);
  ::testing::Test::RecordProperty("inlier_share", std::to_string(f.inlier_share));
  std::printf(
      "%s: %zu valid points, plane n = (%.3f, %.3f, %.3f), distance %.3f m, inliers %.1f %%\n",
      name.c_str(), c.size(), f.n.x(), f.n.y(), f.n.z(), -f.d, 100 * f.inlier_share);
  EXPECT_GT(f.inlier_share, 0.35);
  EXPECT_GT(-f.d, 0.3);
  EXPECT_LT(-f.d, 2.0);
  // Facing the camera: the normal toward the camera has a large component against the optical
  // axis (a table seen edge-on would have n_z near 0).
  EXPECT_LT(f.n.z(), -0.5);
}

}  // namespace

TEST(RealCaptures, TableA) { check_capture("table_a"); }
TEST(RealCaptures, TableB) { check_capture("table_b"); }
