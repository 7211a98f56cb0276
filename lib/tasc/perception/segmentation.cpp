// Geometric segmentation of the points above the table: PCL's organized connected-component
// segmentation with a comparator that cuts 4-neighbour links at depth discontinuities (occlusion
// boundaries between objects), at concave creases of the smoothed normals (where two touching
// objects meet) and, optionally, at strong colour edges. Plain Euclidean clustering merges
// touching objects (pitfalls.md); these cues separate most of them.
#include <pcl/features/integral_image_normal.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/comparator.h>
#include <pcl/segmentation/organized_connected_component_segmentation.h>

#include <algorithm>
#include <cmath>

#include "tasc/perception/perception_internal.hpp"

namespace tasc::perception_detail {

namespace {
constexpr double kPi = 3.14159265358979323846;

class CutComparator : public pcl::Comparator<pcl::PointXYZ> {
 public:
  // PCL indices are into the crop (u0, v0, crop_w wide); `full` maps them to image pixels.
  CutComparator(const tasc::PointCloud& cloud, const std::vector<std::uint8_t>& candidate,
                const pcl::PointCloud<pcl::Normal>* normals, const GroundingOptions& o, int u0, int v0, int crop_w)
      : cloud_(cloud), candidate_(candidate), normals_(normals), o_(o),
        cos_normal_(std::cos(o.normal_angle_deg * kPi / 180.0)), u0_(u0), v0_(v0), crop_w_(crop_w) {}

  int full(int j) const { return (v0_ + j / crop_w_) * cloud_.width_px + u0_ + j % crop_w_; }

  bool compare(int ja, int jb) const override {
    const int a = full(ja), b = full(jb);
    if (!candidate_[static_cast<std::size_t>(a)] || !candidate_[static_cast<std::size_t>(b)]) return false;
    const Eigen::Vector3d pa = cloud_.points.col(a), pb = cloud_.points.col(b);
    const double z = std::min(pa.z(), pb.z());
    if (std::abs(pa.z() - pb.z()) > o_.depth_jump_ratio * z + o_.depth_jump_min_m) return false;
    if (o_.colour_distance > 0.0 && cloud_.has_rgb()) {
      const Eigen::Vector3d ca = cloud_.rgb.col(a).cast<double>(), cb = cloud_.rgb.col(b).cast<double>();
      if ((ca - cb).norm() > o_.colour_distance) return false;
    }
    if (normals_ != nullptr) {
      const pcl::Normal& na = (*normals_)[static_cast<std::size_t>(ja)];
      const pcl::Normal& nb = (*normals_)[static_cast<std::size_t>(jb)];
      if (std::isfinite(na.normal_x) && std::isfinite(nb.normal_x)) {
        const Eigen::Vector3d ea(na.normal_x, na.normal_y, na.normal_z), eb(nb.normal_x, nb.normal_y, nb.normal_z);
        // Concave (LCCP's criterion: convex when (n_a - n_b) . (p_a - p_b) > 0) and sharp.
        if (ea.dot(eb) < cos_normal_ && (ea - eb).dot(pa - pb) < 0.0) return false;
      }
    }
    return true;
  }

 private:
  const tasc::PointCloud& cloud_;
  const std::vector<std::uint8_t>& candidate_;
  const pcl::PointCloud<pcl::Normal>* normals_;
  const GroundingOptions& o_;
  double cos_normal_;
  int u0_, v0_, crop_w_;
};
}  // namespace

std::vector<int> segment_candidates(const PointCloud& cloud_cam, const std::vector<std::uint8_t>& candidate,
                                    const GroundingOptions& options) {
  const int W = cloud_cam.width_px, H = cloud_cam.height_px;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<int> out(static_cast<std::size_t>(W) * H, -1);
  // Work on the candidates' bounding box (plus a margin for the normal window) only: the PCL
  // clouds are allocated per frame and page faults on them dominated the run time.
  int u_min = W, v_min = H, u_max = -1, v_max = -1;
  for (int i = 0; i < W * H; ++i)
    if (candidate[static_cast<std::size_t>(i)]) {
      u_min = std::min(u_min, i % W);
      u_max = std::max(u_max, i % W);
      v_min = std::min(v_min, i / W);
      v_max = std::max(v_max, i / W);
    }
  if (u_max < 0) return out;
  const int margin = static_cast<int>(std::ceil(options.normal_smoothing_px)) + 1;
  const int u0 = std::max(0, u_min - margin), v0 = std::max(0, v_min - margin);
  const int cw = std::min(W - 1, u_max + margin) - u0 + 1, ch = std::min(H - 1, v_max + margin) - v0 + 1;
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>(static_cast<std::uint32_t>(cw),
                                                                             static_cast<std::uint32_t>(ch)));
  pc->is_dense = false;
  for (int j = 0; j < cw * ch; ++j) {
    const int i = (v0 + j / cw) * W + u0 + j % cw;
    pcl::PointXYZ& p = (*pc)[static_cast<std::size_t>(j)];
    if (std::isfinite(cloud_cam.points(2, i))) {
      p.x = static_cast<float>(cloud_cam.points(0, i));
      p.y = static_cast<float>(cloud_cam.points(1, i));
      p.z = static_cast<float>(cloud_cam.points(2, i));
    } else {
      p.x = p.y = p.z = nan;
    }
  }
  pcl::PointCloud<pcl::Normal> normals;
  const bool use_normals = options.normal_angle_deg > 0.0 && options.normal_angle_deg < 180.0;
  if (use_normals) {
    pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setNormalEstimationMethod(ne.AVERAGE_3D_GRADIENT);
    ne.setMaxDepthChangeFactor(static_cast<float>(options.depth_jump_ratio));
    ne.setNormalSmoothingSize(static_cast<float>(options.normal_smoothing_px));
    ne.setViewPoint(0.0f, 0.0f, 0.0f);
    ne.setInputCloud(pc);
    ne.compute(normals);
  }
  // Only candidates take part: the others become NaN so PCL gives them no label.
  for (int j = 0; j < cw * ch; ++j)
    if (!candidate[static_cast<std::size_t>((v0 + j / cw) * W + u0 + j % cw)]) (*pc)[static_cast<std::size_t>(j)].x = nan;
  auto comparator =
      std::make_shared<CutComparator>(cloud_cam, candidate, use_normals ? &normals : nullptr, options, u0, v0, cw);
  comparator->setInputCloud(pc);
  pcl::OrganizedConnectedComponentSegmentation<pcl::PointXYZ, pcl::Label> seg(comparator);
  seg.setInputCloud(pc);
  pcl::PointCloud<pcl::Label> labels;
  std::vector<pcl::PointIndices> label_indices;
  seg.segment(labels, label_indices);
  for (std::size_t l = 0; l < label_indices.size(); ++l)
    for (int j : label_indices[l].indices) {
      const int i = comparator->full(j);
      if (candidate[static_cast<std::size_t>(i)]) out[static_cast<std::size_t>(i)] = static_cast<int>(l);
    }
  return out;
}

}  // namespace tasc::perception_detail
