// Per-object statistics: PCL statistical outlier removal and the TASC canonical frame by 2-D PCA
// of the points projected on the table plane.
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/point_types.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "tasc/perception/perception_internal.hpp"

namespace tasc::perception_detail {

std::vector<int> statistical_inliers(const Eigen::Matrix3Xd& points, int k, double stddev) {
  std::vector<int> all(static_cast<std::size_t>(points.cols()));
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  if (k <= 0 || points.cols() <= k) return all;  // too few points for the statistics: keep all
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->reserve(static_cast<std::size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    pc->push_back(pcl::PointXYZ(static_cast<float>(points(0, i)), static_cast<float>(points(1, i)),
                                static_cast<float>(points(2, i))));
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(pc);
  sor.setMeanK(k);
  sor.setStddevMulThresh(stddev);
  pcl::Indices kept;
  sor.filter(kept);
  std::vector<int> out(kept.begin(), kept.end());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<int> grid_statistical_inliers(const PointCloud& cloud, const std::vector<std::uint32_t>& pixels,
                                          double stddev) {
  const int W = cloud.width_px, H = cloud.height_px;
  constexpr int kR = 1;  // 3x3 window; 5x5 and 7x7 measured no better on the real captures
  const std::size_t n = pixels.size();
  std::vector<double> mean_d(n, -1.0);
  // Membership by a bitmap over the object's bounding rows (cheaper than a search per neighbour).
  const std::uint32_t first_row = pixels.empty() ? 0 : pixels.front() / static_cast<std::uint32_t>(W);
  const std::uint32_t base = first_row * static_cast<std::uint32_t>(W);
  std::vector<std::uint8_t> member(pixels.empty() ? 0 : pixels.back() - base + 1, 0);
  for (std::uint32_t px : pixels) member[px - base] = 1;
  auto index_of = [&](std::uint32_t px) -> long {
    return px >= base && px - base < member.size() && member[px - base] ? 0 : -1;
  };
  double sum = 0.0, sum2 = 0.0;
  std::size_t counted = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const int u = static_cast<int>(pixels[k] % static_cast<std::uint32_t>(W));
    const int v = static_cast<int>(pixels[k] / static_cast<std::uint32_t>(W));
    const Eigen::Vector3d p = cloud.points.col(pixels[k]);
    double s = 0.0;
    int m = 0;
    for (int dv = -kR; dv <= kR; ++dv)
      for (int du = -kR; du <= kR; ++du) {
        if ((du == 0 && dv == 0) || u + du < 0 || u + du >= W || v + dv < 0 || v + dv >= H) continue;
        const std::uint32_t q = static_cast<std::uint32_t>((v + dv) * W + (u + du));
        if (index_of(q) < 0) continue;
        s += (cloud.points.col(q) - p).norm();
        ++m;
      }
    if (m == 0) continue;  // isolated pixel: outlier
    mean_d[k] = s / m;
    sum += mean_d[k];
    sum2 += mean_d[k] * mean_d[k];
    ++counted;
  }
  std::vector<int> kept;
  if (counted == 0) return kept;
  const double mu = sum / static_cast<double>(counted);
  const double sigma = std::sqrt(std::max(0.0, sum2 / static_cast<double>(counted) - mu * mu));
  const double limit = mu + stddev * sigma;
  for (std::size_t k = 0; k < n; ++k)
    if (mean_d[k] >= 0.0 && mean_d[k] <= limit) kept.push_back(static_cast<int>(k));
  return kept;
}

Eigen::Vector3d canonical_sign(const Eigen::Vector3d& a) {
  constexpr double kTie = 1e-9;
  for (int c = 0; c < 3; ++c) {
    if (a(c) > kTie) return a;
    if (a(c) < -kTie) return -a;
  }
  return a;
}

ObjectFrame pca_frame(const Eigen::Matrix3Xd& points_world, const Eigen::Vector3d& up_world,
                      std::optional<double> table_height_m) {
  ObjectFrame f;
  const Eigen::Vector3d z = up_world.normalized();
  // Any in-plane basis (e1, e2) to express the 2-D problem in.
  const Eigen::Vector3d seed = std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = (seed - seed.dot(z) * z).normalized();
  const Eigen::Vector3d e2 = z.cross(e1);
  const Eigen::Index n = points_world.cols();
  Eigen::Matrix2Xd q(2, n);
  for (Eigen::Index i = 0; i < n; ++i) q.col(i) << e1.dot(points_world.col(i)), e2.dot(points_world.col(i));
  const Eigen::Vector2d mean = q.rowwise().mean();
  const Eigen::Matrix2Xd c = q.colwise() - mean;
  const Eigen::Matrix2d cov = c * c.transpose() / static_cast<double>(std::max<Eigen::Index>(n, 1));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  const Eigen::Vector2d major = es.eigenvectors().col(1);  // largest eigenvalue last
  Eigen::Vector3d a0 = canonical_sign((major.x() * e1 + major.y() * e2).normalized());
  const Eigen::Vector3d a1 = z.cross(a0);
  f.axes.col(0) = a0;
  f.axes.col(1) = a1;
  f.axes.col(2) = z;
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    hi[k] = -lo[k];
  }
  for (Eigen::Index i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const double s = f.axes.col(k).dot(points_world.col(i));
      lo[k] = std::min(lo[k], s);
      hi[k] = std::max(hi[k], s);
    }
  if (table_height_m && *table_height_m < hi[2]) lo[2] = *table_height_m;  // resting on the table
  for (int k = 0; k < 3; ++k) f.extents(k) = hi[k] - lo[k];
  f.centre = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) f.centre += 0.5 * (lo[k] + hi[k]) * f.axes.col(k);
  return f;
}

}  // namespace tasc::perception_detail
