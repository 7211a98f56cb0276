// Table plane: seeded RANSAC on a strided subset of the organized cloud, then the full-resolution
// inliers, their largest connected region (the table, not other coplanar bits) and its convex
// hull in the image.
#include <pcl/ModelCoefficients.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "tasc/core/rng.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace tasc::perception_detail {

namespace {
constexpr double kPi = 3.14159265358979323846;
// A plane needs at least this many sampled inliers to count as the table (of the strided cloud).
constexpr std::size_t kMinSampledInliers = 50;
}  // namespace

std::optional<CameraPlane> fit_table_plane(const PointCloud& cloud_cam,
                                           const std::optional<Eigen::Vector3d>& up_cam,
                                           const std::vector<std::uint8_t>& exclude,
                                           const GroundingOptions& options) {
  const int W = cloud_cam.width_px, H = cloud_cam.height_px;
  const int stride = std::max(1, options.plane_stride_px);
  std::vector<int> sample;  // pixel indices
  for (int v = 0; v < H; v += stride)
    for (int u = 0; u < W; u += stride) {
      const int i = v * W + u;
      if (!std::isfinite(cloud_cam.points(2, i))) continue;
      if (!exclude.empty() && exclude[static_cast<std::size_t>(i)]) continue;
      sample.push_back(i);
    }
  if (sample.size() < kMinSampledInliers) return std::nullopt;
  // PCL's RANSAC draws with its own fixed-seed generator (SampleConsensusModel(random = false));
  // our seed permutes the input order, which changes the draws deterministically.
  Rng rng(options.seed);
  for (std::size_t k = sample.size() - 1; k > 0; --k)
    std::swap(sample[k], sample[static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(k)))]);

  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->reserve(sample.size());
  for (int i : sample)
    pc->push_back(pcl::PointXYZ(static_cast<float>(cloud_cam.points(0, i)), static_cast<float>(cloud_cam.points(1, i)),
                                static_cast<float>(cloud_cam.points(2, i))));
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(true);
  if (up_cam) {
    seg.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
    seg.setAxis(up_cam->cast<float>());
    seg.setEpsAngle(options.plane_max_tilt_deg * kPi / 180.0);
  } else {
    seg.setModelType(pcl::SACMODEL_PLANE);
  }
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(options.plane_distance_m);
  seg.setMaxIterations(std::max(1, options.plane_max_iterations));
  // PCL 1.13's RANSAC defaults to one OpenMP thread per core (threads = -1), whose samples and
  // tie-breaks depend on scheduling: one thread keeps the result identical across runs/machines.
  seg.setNumberOfThreads(1);
  seg.setInputCloud(pc);
  pcl::PointIndices inl;
  pcl::ModelCoefficients coef;
  seg.segment(inl, coef);
  if (inl.indices.size() < kMinSampledInliers || coef.values.size() != 4) return std::nullopt;

  CameraPlane plane;
  Eigen::Vector3d n(coef.values[0], coef.values[1], coef.values[2]);
  double d = coef.values[3];
  const double norm = n.norm();
  if (!(norm > 0.0) || !std::isfinite(d)) return std::nullopt;
  n /= norm;
  d /= norm;
  if (d < 0.0) {  // the camera (origin) must be on the positive side
    n = -n;
    d = -d;
  }
  plane.n_cam = n;
  plane.d = d;

  // Full-resolution inliers, then the largest 8-connected region.
  cv::Mat mask(H, W, CV_8U, cv::Scalar(0));
  for (int i = 0; i < W * H; ++i) {
    const double z = cloud_cam.points(2, i);
    if (!std::isfinite(z)) continue;
    if (std::abs(n.dot(cloud_cam.points.col(i)) + d) <= options.plane_distance_m) mask.data[i] = 1;
  }
  cv::Mat labels, stats, centroids;
  const int n_labels = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  int best = -1, best_area = 0;
  for (int l = 1; l < n_labels; ++l) {
    const int area = stats.at<int>(l, cv::CC_STAT_AREA);
    if (area > best_area) {
      best_area = area;
      best = l;
    }
  }
  if (best < 0) return std::nullopt;
  plane.table_px.assign(static_cast<std::size_t>(W) * H, 0);
  // The hull of a pixel set is the hull of each row's leftmost and rightmost pixels: at most 2H
  // points instead of all table pixels (exact, and ~100x faster).
  std::vector<cv::Point> pts;
  const int* lab = labels.ptr<int>(0);
  std::size_t count = 0;
  for (int v = 0; v < H; ++v) {
    int first = -1, last = -1;
    for (int u = 0; u < W; ++u)
      if (lab[v * W + u] == best) {
        plane.table_px[static_cast<std::size_t>(v * W + u)] = 1;
        if (first < 0) first = u;
        last = u;
        ++count;
      }
    if (first >= 0) {
      pts.emplace_back(first, v);
      if (last != first) pts.emplace_back(last, v);
    }
  }
  plane.inliers = count;
  std::vector<cv::Point> hull;
  cv::convexHull(pts, hull);
  for (const cv::Point& p : hull) plane.hull_px.emplace_back(p.x, p.y);
  return plane;
}

bool inside_hull(const std::vector<Eigen::Vector2d>& hull_px, const Eigen::Vector2d& uv) {
  if (hull_px.size() < 3) return false;
  // Convex polygon (either orientation): inside when all edge cross products share a sign.
  int sign = 0;
  for (std::size_t k = 0; k < hull_px.size(); ++k) {
    const Eigen::Vector2d& a = hull_px[k];
    const Eigen::Vector2d& b = hull_px[(k + 1) % hull_px.size()];
    const double c = (b.x() - a.x()) * (uv.y() - a.y()) - (b.y() - a.y()) * (uv.x() - a.x());
    if (c == 0.0) continue;
    const int s = c > 0 ? 1 : -1;
    if (sign == 0) sign = s;
    else if (s != sign) return false;
  }
  return true;
}

}  // namespace tasc::perception_detail
