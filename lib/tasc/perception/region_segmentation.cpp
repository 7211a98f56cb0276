// Objects apart on real clutter (docs/perception.md, "Geometric path"): RealSense depth is smoothed
// across object boundaries (a 10 cm occlusion step becomes a ramp of several pixels), so
// neighbour-wise depth tests alone connect touching objects. Colour edges are sharp. The
// candidates are therefore (1) over-segmented by OpenCV's marker-based watershed on the colour
// image with depth as a further channel, seeded from the candidate pixels away from Canny colour
// edges and depth steps (one seed per depth-connected piece), with every non-candidate pixel as
// the background marker (table remnants next to the table are flooded from it), and (2) the
// resulting regions are merged by PCL's LCCP (locally convex connected patches) over the graph of
// regions that touch in 3-D: textured faces of one object (a can's label) join, touching objects
// meeting at a concave crease or a depth step stay apart.
#include <pcl/point_types.h>
#include <pcl/segmentation/lccp_segmentation.h>

#include <spdlog/spdlog.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "tasc/perception/perception_internal.hpp"

namespace tasc::perception_detail {

namespace {

// Watershed labels: 1 = background marker, seeds from 2; OpenCV marks dams with -1.
constexpr int kBackground = 1;
constexpr int kFirstSeed = 2;
// Depth channel of the watershed image: one grey level per this many metres (0.51 m range).
constexpr double kDepthCodeStepM = 0.002;

struct Region {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  std::size_t n = 0;
};

}  // namespace

std::vector<int> segment_regions(const PointCloud& cloud_cam, const RgbImage* rgb,
                                 const std::vector<std::uint8_t>& candidate,
                                 const std::vector<std::uint8_t>& seedable,
                                 const GroundingOptions& o) {
  const int W = cloud_cam.width_px, H = cloud_cam.height_px;
  std::vector<int> out(static_cast<std::size_t>(W) * H, -1);
  int u_min = W, v_min = H, u_max = -1, v_max = -1;
  for (int i = 0; i < W * H; ++i)
    if (candidate[static_cast<std::size_t>(i)]) {
      u_min = std::min(u_min, i % W), u_max = std::max(u_max, i % W);
      v_min = std::min(v_min, i / W), v_max = std::max(v_max, i / W);
    }
  if (u_max < 0) return out;
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto ms = [&]() { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); };
  const int margin = 2;
  const int u0 = std::max(0, u_min - margin), v0 = std::max(0, v_min - margin);
  const int cw = std::min(W - 1, u_max + margin) - u0 + 1,
            ch = std::min(H - 1, v_max + margin) - v0 + 1;
  auto full = [&](int x, int y) { return static_cast<std::size_t>((v0 + y) * W + u0 + x); };

  // Watershed image: L, (a + b) / 2 of CIE Lab and the depth code; Canny colour edges.
  cv::Mat image(ch, cw, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat edges(ch, cw, CV_8U, cv::Scalar(0));
  double z_min = std::numeric_limits<double>::infinity();
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x)
      if (candidate[full(x, y)])
        z_min = std::min(z_min, cloud_cam.points(2, static_cast<Eigen::Index>(full(x, y))));
  const bool have_rgb = rgb != nullptr && !rgb->rgb.empty();
  cv::Mat lab;
  if (have_rgb) {
    cv::Mat crop_rgb(ch, cw, CV_8UC3);
    for (int y = 0; y < ch; ++y)
      std::copy_n(&rgb->rgb[3 * full(0, y)], 3 * cw, crop_rgb.ptr<std::uint8_t>(y));
    cv::cvtColor(crop_rgb, lab, cv::COLOR_RGB2Lab);
    cv::Canny(crop_rgb, edges, o.canny_low, o.canny_high, 3, true);
  }
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x) {
      cv::Vec3b& px = image.at<cv::Vec3b>(y, x);
      if (have_rgb) {
        const cv::Vec3b& l = lab.at<cv::Vec3b>(y, x);
        px[0] = l[0];
        px[1] = static_cast<std::uint8_t>((l[1] + l[2]) / 2);
      }
      const double z = cloud_cam.points(2, static_cast<Eigen::Index>(full(x, y)));
      px[2] =
          std::isfinite(z) ? cv::saturate_cast<std::uint8_t>((z - z_min) / kDepthCodeStepM) : 255;
    }

  // Seeds: candidates away from colour edges and depth steps, split into depth-connected pieces.
  auto z_at = [&](int x, int y) {
    return cloud_cam.points(2, static_cast<Eigen::Index>(full(x, y)));
  };
  auto jump = [&](double za, double zb) {
    return std::abs(za - zb) > o.depth_jump_ratio * std::min(za, zb) + o.depth_jump_min_m;
  };
  const int g = std::max(1, o.seed_edge_gap_px);
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x) {
      if (!candidate[full(x, y)]) continue;
      const double z = z_at(x, y);
      for (const auto& [dx, dy] : {std::pair{g, 0}, std::pair{0, g}}) {
        if (x + dx >= cw || y + dy >= ch) continue;
        const double zq = z_at(x + dx, y + dy);
        if (!std::isfinite(zq) || jump(z, zq)) {
          edges.at<std::uint8_t>(y, x) = 255;
          edges.at<std::uint8_t>(y + dy, x + dx) = 255;
        }
      }
    }
  cv::dilate(edges, edges,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * g + 1, 2 * g + 1)));
  std::vector<std::uint8_t> seed_px(static_cast<std::size_t>(W) * H, 0);
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x)
      if (candidate[full(x, y)] && seedable[full(x, y)] && !edges.at<std::uint8_t>(y, x))
        seed_px[full(x, y)] = 1;
  const double t_edges = ms();
  const std::vector<int> pieces = segment_candidates(cloud_cam, seed_px, o);
  const double t_seeds = ms();
  std::map<int, std::size_t> piece_size;
  for (int l : pieces)
    if (l >= 0) ++piece_size[l];
  cv::Mat markers(ch, cw, CV_32S, cv::Scalar(0));
  std::map<int, int> seed_of_piece;
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x) {
      const std::size_t i = full(x, y);
      if (!candidate[i]) {
        markers.at<int>(y, x) = kBackground;
        continue;
      }
      const int l = pieces[i];
      if (l < 0 || static_cast<int>(piece_size[l]) < o.min_seed_px) continue;
      auto [it, added] =
          seed_of_piece.emplace(l, kFirstSeed + static_cast<int>(seed_of_piece.size()));
      markers.at<int>(y, x) = it->second;
    }
  if (seed_of_piece.empty()) return out;
  cv::watershed(image, markers);
  const double t_watershed = ms();

  // Dams (-1) between regions go to a neighbouring region of the nearest depth.
  const int n_regions = static_cast<int>(seed_of_piece.size());
  std::vector<int> label(static_cast<std::size_t>(cw) * ch, -1);
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x) {
      if (!candidate[full(x, y)]) continue;
      int m = markers.at<int>(y, x);
      if (m == -1) {
        double best = std::numeric_limits<double>::infinity();
        for (const auto& [dx, dy] :
             {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
          if (x + dx < 0 || x + dx >= cw || y + dy < 0 || y + dy >= ch) continue;
          const int q = markers.at<int>(y + dy, x + dx);
          if (q < kFirstSeed) continue;
          const double dz = std::abs(z_at(x + dx, y + dy) - z_at(x, y));
          if (dz < best) best = dz, m = q;
        }
      }
      if (m >= kFirstSeed) label[static_cast<std::size_t>(y * cw + x)] = m - kFirstSeed;
    }

  // Region centroids and normals (PCA), and the regions that touch in 3-D: pixel pairs g apart
  // across the region boundary, most of them without a depth step.
  std::vector<Region> regions(static_cast<std::size_t>(n_regions));
  std::map<std::pair<int, int>, std::pair<int, int>> contact;  // (a < b) -> (pairs, continuous)
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x) {
      const int a = label[static_cast<std::size_t>(y * cw + x)];
      if (a < 0) continue;
      const Eigen::Vector3d p = cloud_cam.points.col(static_cast<Eigen::Index>(full(x, y)));
      Region& r = regions[static_cast<std::size_t>(a)];
      r.sum += p;
      r.outer += p * p.transpose();
      ++r.n;
      for (const auto& [dx, dy] : {std::pair{g, 0}, std::pair{0, g}}) {
        if (x + dx >= cw || y + dy >= ch) continue;
        const int b = label[static_cast<std::size_t>((y + dy) * cw + x + dx)];
        if (b < 0 || b == a) continue;
        auto& c = contact[{std::min(a, b), std::max(a, b)}];
        ++c.first;
        if (!jump(p.z(), z_at(x + dx, y + dy))) ++c.second;
      }
    }
  using PointT = pcl::PointXYZRGBA;
  std::map<std::uint32_t, pcl::Supervoxel<PointT>::Ptr> patches;
  for (int k = 0; k < n_regions; ++k) {
    const Region& r = regions[static_cast<std::size_t>(k)];
    if (r.n == 0) continue;
    const Eigen::Vector3d mean = r.sum / static_cast<double>(r.n);
    const Eigen::Matrix3d cov = r.outer / static_cast<double>(r.n) - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3d normal = es.eigenvectors().col(0);
    if (normal.dot(mean) > 0.0) normal = -normal;  // toward the camera
    auto sv = std::make_shared<pcl::Supervoxel<PointT>>();
    sv->centroid_.x = static_cast<float>(mean.x());
    sv->centroid_.y = static_cast<float>(mean.y());
    sv->centroid_.z = static_cast<float>(mean.z());
    sv->normal_.normal_x = static_cast<float>(normal.x());
    sv->normal_.normal_y = static_cast<float>(normal.y());
    sv->normal_.normal_z = static_cast<float>(normal.z());
    patches[static_cast<std::uint32_t>(k)] = sv;
  }
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
  for (const auto& [ab, c] : contact) {
    if (c.first < o.min_contact_pairs || 2 * c.second < c.first) continue;
    if (!patches.count(static_cast<std::uint32_t>(ab.first)) ||
        !patches.count(static_cast<std::uint32_t>(ab.second)))
      continue;
    adjacency.emplace(static_cast<std::uint32_t>(ab.first), static_cast<std::uint32_t>(ab.second));
    adjacency.emplace(static_cast<std::uint32_t>(ab.second), static_cast<std::uint32_t>(ab.first));
  }
  const double t_regions = ms();
  std::map<std::uint32_t, std::uint32_t> segment_of;
  if (!adjacency.empty()) {
    pcl::LCCPSegmentation<PointT> lccp;
    lccp.setConcavityToleranceThreshold(static_cast<float>(o.concavity_tolerance_deg));
    lccp.setSanityCheck(false);
    lccp.setSmoothnessCheck(false, 0.0f, 0.0f);
    lccp.setKFactor(0);
    lccp.setMinSegmentSize(0);
    lccp.setInputSupervoxels(patches, adjacency);
    lccp.segment();
    lccp.getSupervoxelToSegmentMap(segment_of);
  }
  spdlog::debug(
      "segment_regions: {} seeds, {} contacts; edges {:.1f} ms, seeds {:.1f}, watershed {:.1f}, "
      "regions {:.1f}, lccp {:.1f}",
      n_regions, adjacency.size() / 2, t_edges, t_seeds, t_watershed, t_regions, ms());
  // Segments numbered in order of their first pixel (deterministic).
  std::map<std::uint32_t, int> number;
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x) {
      const int a = label[static_cast<std::size_t>(y * cw + x)];
      if (a < 0) continue;
      const auto it = segment_of.find(static_cast<std::uint32_t>(a));
      const std::uint32_t s =
          it == segment_of.end() ? 1000000u + static_cast<std::uint32_t>(a) : it->second;
      auto [n, added] = number.emplace(s, static_cast<int>(number.size()));
      out[full(x, y)] = n->second;
    }
  return out;
}

std::vector<float> table_colour_distance2(const RgbImage& rgb,
                                          const std::vector<std::uint8_t>& table_px) {
  const int W = rgb.width_px, H = rgb.height_px;
  cv::Mat src(H, W, CV_8UC3, const_cast<std::uint8_t*>(rgb.rgb.data()));
  cv::Mat lab;
  cv::cvtColor(src, lab, cv::COLOR_RGB2Lab);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  double n = 0.0;
  constexpr int kStride = 4;
  for (int v = 0; v < H; v += kStride)
    for (int u = 0; u < W; u += kStride) {
      if (!table_px[static_cast<std::size_t>(v * W + u)]) continue;
      const cv::Vec3b& c = lab.at<cv::Vec3b>(v, u);
      const Eigen::Vector3d x(c[0], c[1], c[2]);
      sum += x;
      outer += x * x.transpose();
      n += 1.0;
    }
  std::vector<float> d2(static_cast<std::size_t>(W) * H, 0.0f);
  if (n < 10.0) return d2;
  const Eigen::Vector3d mean = sum / n;
  // Regularised: at least one grey level of spread per channel (a flat synthetic table).
  const Eigen::Matrix3d cov = outer / n - mean * mean.transpose() + Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d inv = cov.inverse();
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const cv::Vec3b& c = lab.at<cv::Vec3b>(v, u);
      const Eigen::Vector3d x = Eigen::Vector3d(c[0], c[1], c[2]) - mean;
      d2[static_cast<std::size_t>(v * W + u)] = static_cast<float>(x.dot(inv * x));
    }
  return d2;
}

}  // namespace tasc::perception_detail
