// Classical antipodal grasp sampler for the Franka Hand on an object point cloud, and the
// three-box hand model used to reject grasps that touch the scene or the table.
// PCL supplies the PCA normals (on its k-d tree) and the octree of the obstacle box queries.
#include <pcl/features/normal_3d.h>
#include <pcl/octree/octree_search.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tasc/core/error.hpp"
#include "tasc/core/math_constants.hpp"
#include "tasc/core/number_format.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/grasp/grasp.hpp"

namespace tasc {
namespace {

pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl(const Eigen::Matrix3Xd& points) {
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(static_cast<std::size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (!points.col(i).allFinite()) continue;
    cloud->push_back(pcl::PointXYZ(static_cast<float>(points(0, i)),
                                   static_cast<float>(points(1, i)),
                                   static_cast<float>(points(2, i))));
  }
  return cloud;
}

Eigen::Vector3d eigen_of(const pcl::PointXYZ& p) { return p.getVector3fMap().cast<double>(); }

// Octree leaf size of the obstacle index (the fastest of 1, 2 and 4 cm on the sim-tasks scenes);
// the answers do not depend on it, only the query time.
constexpr double kObstacleVoxel_m = 0.02;
constexpr double kObstacleBoundsPad_m = 1e-5;
// How far the float prefilter of second contacts widens its bounds (see sample_antipodal_grasps).
constexpr double kPrefilterMargin_m = 1e-5;

std::array<Eigen::Vector3d, 8> corners(const HandBox& b) {
  std::array<Eigen::Vector3d, 8> c;
  for (int k = 0; k < 8; ++k) {
    c[static_cast<std::size_t>(k)] = Eigen::Vector3d((k & 1) ? b.hi_grasp.x() : b.lo_grasp.x(),
                                                     (k & 2) ? b.hi_grasp.y() : b.lo_grasp.y(),
                                                     (k & 4) ? b.hi_grasp.z() : b.lo_grasp.z());
  }
  return c;
}

}  // namespace

// The scene points in an octree: a box query asks for the points in the world-frame bounds of the
// (rotated) hand box, a few times fewer than in the sphere around it that a radius search would
// return, and the exact inside test runs on those only.
struct HandObstacles::Index {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud;
  pcl::octree::OctreePointCloudSearch<pcl::PointXYZ> octree{kObstacleVoxel_m};
  mutable std::vector<int> found;  // scratch of one query (the sampler runs on one thread)
};

HandObstacles::HandObstacles(const Eigen::Matrix3Xd& scene_points_world)
    : index_(std::make_unique<Index>()) {
  index_->cloud = to_pcl(scene_points_world);
  if (!index_->cloud->empty()) {
    index_->octree.setInputCloud(index_->cloud);
    index_->octree.addPointsFromInputCloud();
  }
}
HandObstacles::~HandObstacles() = default;
HandObstacles::HandObstacles(HandObstacles&&) noexcept = default;
HandObstacles& HandObstacles::operator=(HandObstacles&&) noexcept = default;

bool HandObstacles::any_inside(const Pose& world_from_grasp, const HandBox& b) const {
  if (index_->cloud->empty()) return false;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const Eigen::Vector3d& c : corners(b)) {
    const Eigen::Vector3d w = world_from_grasp * c;
    lo = lo.cwiseMin(w);
    hi = hi.cwiseMax(w);
  }
  // Padded so that float rounding of the bounds never drops a point strictly inside the box.
  const Eigen::Vector3f lo_f = (lo.array() - kObstacleBoundsPad_m).matrix().cast<float>();
  const Eigen::Vector3f hi_f = (hi.array() + kObstacleBoundsPad_m).matrix().cast<float>();
  index_->octree.boxSearch(lo_f, hi_f, index_->found);
  const Pose grasp_from_world = world_from_grasp.inverse(Eigen::Isometry);
  for (const int i : index_->found) {
    const Eigen::Vector3d p =
        grasp_from_world * eigen_of((*index_->cloud)[static_cast<std::size_t>(i)]);
    if ((p.array() > b.lo_grasp.array()).all() && (p.array() < b.hi_grasp.array()).all())
      return true;
  }
  return false;
}

namespace {

bool below_table(const Pose& world_from_grasp, const std::vector<HandBox>& boxes,
                 const SupportPlane& table, double margin_m) {
  for (const auto& b : boxes) {
    for (const auto& c : corners(b)) {
      if (table.height_of(world_from_grasp * c) < margin_m) return true;
    }
  }
  return false;
}

enum class Contact { kFree, kTable, kScene };

Contact collision(const Pose& world_from_grasp, const std::vector<HandBox>& boxes,
                  const HandObstacles& scene, const SupportPlane& table, double margin_m) {
  if (below_table(world_from_grasp, boxes, table, margin_m)) return Contact::kTable;
  for (const auto& b : boxes) {
    if (scene.any_inside(world_from_grasp, b)) return Contact::kScene;
  }
  return Contact::kFree;
}

bool collides(const Pose& world_from_grasp, const std::vector<HandBox>& boxes,
              const HandObstacles& scene, const SupportPlane& table, double margin_m) {
  return collision(world_from_grasp, boxes, scene, table, margin_m) != Contact::kFree;
}

}  // namespace

std::vector<HandBox> hand_boxes(const FrankaHandModel& hand, double width_m) {
  const double tip_z = 0.5 * hand.pad_length_m;
  const double inner = 0.5 * width_m + hand.clearance_m;
  const double hx = 0.5 * hand.pad_width_m;
  const double finger_base_z = tip_z - hand.finger_length_m;
  std::vector<HandBox> boxes(3);
  boxes[0].lo_grasp = Eigen::Vector3d(-hx, -inner - hand.finger_thickness_m, finger_base_z);
  boxes[0].hi_grasp = Eigen::Vector3d(hx, -inner, tip_z);
  boxes[1].lo_grasp = Eigen::Vector3d(-hx, inner, finger_base_z);
  boxes[1].hi_grasp = Eigen::Vector3d(hx, inner + hand.finger_thickness_m, tip_z);
  boxes[2].lo_grasp = Eigen::Vector3d(-0.5 * hand.palm_depth_m, -0.5 * hand.palm_width_m,
                                      finger_base_z - hand.palm_height_m);
  boxes[2].hi_grasp =
      Eigen::Vector3d(0.5 * hand.palm_depth_m, 0.5 * hand.palm_width_m, finger_base_z);
  return boxes;
}

bool hand_collides(const GraspCandidate& candidate, const Eigen::Matrix3Xd& scene_points_world,
                   const SupportPlane& table, const FrankaHandModel& hand, double table_margin_m) {
  const HandObstacles scene(scene_points_world);
  return collides(candidate.world_from_grasp, hand_boxes(hand, candidate.width_m), scene, table,
                  table_margin_m);
}

void AntipodalOptions::validate() const {
  auto positive = [](double v, const char* field) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw InputError("AntipodalOptions", field,
                       "expected a finite value > 0, got " + format_double(v));
  };
  positive(hand.max_opening_m, "hand.max_opening_m");
  positive(hand.pad_length_m, "hand.pad_length_m");
  positive(hand.pad_width_m, "hand.pad_width_m");
  positive(hand.finger_length_m, "hand.finger_length_m");
  positive(hand.finger_thickness_m, "hand.finger_thickness_m");
  positive(hand.palm_width_m, "hand.palm_width_m");
  positive(hand.palm_depth_m, "hand.palm_depth_m");
  positive(hand.palm_height_m, "hand.palm_height_m");
  positive(friction_angle_rad, "friction_angle_rad");
  positive(line_tolerance_m, "line_tolerance_m");
  if (!(hand.clearance_m >= 0.0))
    throw InputError("AntipodalOptions", "hand.clearance_m", "expected >= 0");
  if (!(min_width_m >= 0.0) || min_width_m + 2.0 * hand.clearance_m >= hand.max_opening_m) {
    throw InputError("AntipodalOptions", "min_width_m",
                     "expected >= 0 and min_width + 2 clearance < max opening");
  }
  if (friction_angle_rad >= kPi / 2)
    throw InputError("AntipodalOptions", "friction_angle_rad", "expected < pi/2");
  if (normal_neighbours < 3)
    throw InputError("AntipodalOptions", "normal_neighbours", "expected >= 3");
  if (max_attempts < 0 || max_grasps < 0)
    throw InputError("AntipodalOptions", "max_attempts", "expected >= 0");
  if (depth_samples < 1) throw InputError("AntipodalOptions", "depth_samples", "expected >= 1");
  if (approach_samples < 1)
    throw InputError("AntipodalOptions", "approach_samples", "expected >= 1");
  if (!std::isfinite(max_approach_elevation_rad) || !std::isfinite(table_margin_m)) {
    throw InputError("AntipodalOptions", "max_approach_elevation_rad", "expected finite values");
  }
}

std::vector<GraspCandidate> sample_antipodal_grasps(const Eigen::Matrix3Xd& object_points_world,
                                                    const Eigen::Matrix3Xd& scene_points_world,
                                                    const SupportPlane& table,
                                                    const AntipodalOptions& options,
                                                    std::uint64_t seed) {
  return sample_antipodal_grasps(object_points_world, HandObstacles(scene_points_world), table,
                                 options, seed);
}

namespace {

// The object's surface normals from its k nearest neighbours (PCL; NaN for a degenerate
// neighbourhood).
pcl::PointCloud<pcl::Normal> object_normals(const pcl::PointCloud<pcl::PointXYZ>::Ptr& object,
                                            int neighbours) {
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> estimator;
  estimator.setInputCloud(object);
  estimator.setSearchMethod(tree);
  estimator.setKSearch(neighbours);
  pcl::PointCloud<pcl::Normal> normals;
  estimator.compute(normals);
  return normals;
}

// Approach angles about the closing line, in the order tried: 0, +d, -d, +2d, -2d, ... (closest
// to straight down first), `samples` of them, d = 2 pi / samples.
std::vector<double> approach_angles(int samples) {
  std::vector<double> angles;
  const double step = 2.0 * kPi / samples;
  angles.push_back(0.0);
  for (int k = 1; static_cast<int>(angles.size()) < samples; ++k) {
    angles.push_back(k * step);
    if (static_cast<int>(angles.size()) < samples) angles.push_back(-k * step);
  }
  return angles;
}

// The first collision-free grasp closing from contact p1 to p2: approach angles in order, each
// from the contact depth 0 down to half a pad, lifting the TCP only against the table (a scene
// contact ends that approach). nullopt when every approach collides or is too steep.
std::optional<GraspCandidate> first_free_grasp(const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                                               double score, const std::vector<double>& angles,
                                               const AntipodalOptions& options,
                                               const HandObstacles& scene,
                                               const SupportPlane& table) {
  const Eigen::Vector3d up = table.normal_world.normalized();
  const double max_up = std::sin(options.max_approach_elevation_rad);
  const double max_depth = std::max(0.0, 0.5 * options.hand.pad_length_m - 0.001);
  const double width = (p2 - p1).norm();
  const Eigen::Vector3d y = (p2 - p1) / width;
  const Eigen::Vector3d centre = 0.5 * (p1 + p2);
  Eigen::Vector3d z0 = -up - (-up).dot(y) * y;
  if (z0.norm() < 1e-6) z0 = y.unitOrthogonal();
  z0.normalize();
  const Eigen::Vector3d x0 = y.cross(z0);
  const std::vector<HandBox> boxes = hand_boxes(options.hand, width);
  for (const double theta : angles) {
    const Eigen::Vector3d z = std::cos(theta) * z0 + std::sin(theta) * x0;
    if (z.dot(up) > max_up) continue;
    Eigen::Matrix3d R;
    R.col(0) = y.cross(z);
    R.col(1) = y;
    R.col(2) = z;
    for (int k = 0; k < options.depth_samples; ++k) {
      const double depth =
          options.depth_samples == 1 ? 0.0 : max_depth * k / (options.depth_samples - 1);
      const Pose world_from_grasp = make_pose(R, centre - depth * z);
      const Contact contact =
          collision(world_from_grasp, boxes, scene, table, options.table_margin_m);
      if (contact == Contact::kScene) break;
      if (contact == Contact::kTable) continue;
      GraspCandidate g;
      g.world_from_grasp = world_from_grasp;
      g.width_m = width;
      g.score = score;
      g.object = options.object;
      g.contact_depth_m = depth;
      return g;
    }
  }
  return std::nullopt;
}

}  // namespace

namespace {

// The second-contact search over one object's points: the points as doubles (the same values the
// normals were computed from) for the exact tests, and as float columns for the vectorised
// prefilter, with the bounds of both (docs/grasp.md, "Antipodal sampler").
class AntipodalSearch {
 public:
  // Per side of the closing line (0: along n1, 1: against it): the nearest valid second contact's
  // point index (-1: none) and its friction score (min |n . u| of the two contacts).
  struct Contacts {
    std::array<int, 2> index = {-1, -1};
    std::array<double, 2> score = {0.0, 0.0};
  };

  AntipodalSearch(const pcl::PointCloud<pcl::PointXYZ>& object,
                  const pcl::PointCloud<pcl::Normal>& normals, const AntipodalOptions& options)
      : normals_(normals),
        n_(static_cast<Eigen::Index>(object.size())),
        points_(3, n_),
        xs_(n_),
        ys_(n_),
        zs_(n_),
        near_line_(static_cast<std::size_t>(n_)),
        cos_friction_(std::cos(options.friction_angle_rad)),
        max_width_(options.hand.max_opening_m - 2.0 * options.hand.clearance_m),
        min_width_(options.min_width_m),
        line_tolerance_(options.line_tolerance_m),
        // |d . n1| <= |d| |n1| and |n1| = 1 up to float rounding: a point this far along n1 is
        // farther than max_width, so it is skipped before the line test.
        max_along_(max_width_ * (1.0 + 1e-6)),
        // The prefilter's bounds, widened by far more than float rounding of offsets within an
        // object (< 1e-6 m): it keeps every point the exact tests accept, and drops almost all
        // the others.
        lo_along_(static_cast<float>(min_width_ - kPrefilterMargin_m)),
        hi_along_(static_cast<float>(max_along_ + kPrefilterMargin_m)),
        max_perp2_(static_cast<float>((line_tolerance_ + kPrefilterMargin_m) *
                                      (line_tolerance_ + kPrefilterMargin_m))) {
    for (Eigen::Index j = 0; j < n_; ++j) {
      const pcl::PointXYZ& p = object[static_cast<std::size_t>(j)];
      points_.col(j) = eigen_of(p);
      xs_[j] = p.x;
      ys_[j] = p.y;
      zs_[j] = p.z;
    }
  }

  Eigen::Index size() const { return n_; }
  Eigen::Vector3d point(Eigen::Index i) const { return points_.col(i); }
  Eigen::Vector3d normal(std::size_t i) const {
    return normals_[i].getNormalVector3fMap().cast<double>();
  }

  // Nearest valid second contact on each side of the closing line through point i along n1, over
  // every object point in index order (ties keep the lowest index). A branch-free float pass
  // marks the points near the closing line (the compiler vectorises it); the exact tests run on
  // those, cheapest and most selective first: the offset along n1, then the distance from the
  // line, the width, and both contacts' friction cones.
  Contacts second_contacts(std::size_t i, const Eigen::Vector3d& n1) {
    const Eigen::Vector3d p1 = points_.col(static_cast<Eigen::Index>(i));
    const float qx = xs_[static_cast<Eigen::Index>(i)], qy = ys_[static_cast<Eigen::Index>(i)],
                qz = zs_[static_cast<Eigen::Index>(i)];
    const Eigen::Vector3f n1f = n1.cast<float>();
    for (Eigen::Index j = 0; j < n_; ++j) {
      const float dx = xs_[j] - qx, dy = ys_[j] - qy, dz = zs_[j] - qz;
      const float along = dx * n1f.x() + dy * n1f.y() + dz * n1f.z();
      const float a = std::fabs(along);
      const float perp2 = dx * dx + dy * dy + dz * dz - along * along;
      near_line_[static_cast<std::size_t>(j)] =
          static_cast<std::uint8_t>((a >= lo_along_) & (a <= hi_along_) & (perp2 <= max_perp2_));
    }
    Contacts out;
    std::array<double, 2> best_dist = {1e300, 1e300};
    const std::uint8_t* const marks = near_line_.data();
    for (const std::uint8_t* m = marks;; ++m) {
      m = static_cast<const std::uint8_t*>(
          std::memchr(m, 1, static_cast<std::size_t>(marks + n_ - m)));
      if (!m) break;
      const Eigen::Index j = m - marks;
      const Eigen::Vector3d d = points_.col(j) - p1;
      const double along = d.dot(n1);
      if (std::fabs(along) < min_width_ || std::fabs(along) > max_along_) continue;
      if ((d - along * n1).norm() > line_tolerance_) continue;
      const double dist = d.norm();
      if (dist > max_width_) continue;
      const Eigen::Vector3d n2 = normal(static_cast<std::size_t>(j));
      if (!n2.allFinite() || n2.norm() < 0.5) continue;
      const Eigen::Vector3d u = d / dist;
      const double c1 = std::fabs(n1.dot(u)), c2 = std::fabs(n2.dot(u));
      if (c1 < cos_friction_ || c2 < cos_friction_) continue;
      const auto side = static_cast<std::size_t>(along > 0 ? 0 : 1);
      if (dist < best_dist[side]) {
        best_dist[side] = dist;
        out.index[side] = static_cast<int>(j);
        out.score[side] = std::min(c1, c2);
      }
    }
    return out;
  }

 private:
  const pcl::PointCloud<pcl::Normal>& normals_;
  Eigen::Index n_;
  Eigen::Matrix3Xd points_;
  Eigen::ArrayXf xs_, ys_, zs_;
  std::vector<std::uint8_t> near_line_;  // the prefilter's marks (reused per first contact)
  double cos_friction_, max_width_, min_width_, line_tolerance_, max_along_;
  float lo_along_, hi_along_, max_perp2_;
};

}  // namespace

std::vector<GraspCandidate> sample_antipodal_grasps(const Eigen::Matrix3Xd& object_points_world,
                                                    const HandObstacles& scene,
                                                    const SupportPlane& table,
                                                    const AntipodalOptions& options,
                                                    std::uint64_t seed) {
  options.validate();
  const auto object = to_pcl(object_points_world);
  if (object->size() < static_cast<std::size_t>(options.normal_neighbours)) {
    throw InputError("antipodal", "object points",
                     "expected at least " + std::to_string(options.normal_neighbours) +
                         " finite points, got " + std::to_string(object->size()));
  }
  const pcl::PointCloud<pcl::Normal> normals = object_normals(object, options.normal_neighbours);
  AntipodalSearch search(*object, normals, options);
  const std::vector<double> angles = approach_angles(options.approach_samples);

  // Everything after drawing the first contact i depends on i alone: its second contacts (one per
  // side of the closing line) and, per side, the first collision-free grasp. It is computed once
  // per distinct i and replayed when i is drawn again (2000 draws over a few hundred to a few
  // thousand points repeat many), which gives exactly the grasps of computing it every time.
  struct ContactResult {
    std::array<bool, 2> found = {false, false};  // a grasp on this side
    std::array<GraspCandidate, 2> grasp;
  };
  std::vector<std::int32_t> memo_slot(static_cast<std::size_t>(search.size()), -1);
  std::vector<ContactResult> memo;
  const auto compute_contact = [&](std::size_t i, const Eigen::Vector3d& n1) {
    ContactResult result;
    const AntipodalSearch::Contacts c = search.second_contacts(i, n1);
    for (std::size_t side = 0; side < 2; ++side) {
      if (c.index[side] < 0) continue;
      const std::optional<GraspCandidate> g =
          first_free_grasp(search.point(static_cast<Eigen::Index>(i)), search.point(c.index[side]),
                           c.score[side], angles, options, scene, table);
      if (g) {
        result.grasp[side] = *g;
        result.found[side] = true;
      }
    }
    return result;
  };

  Rng rng(seed);
  std::vector<GraspCandidate> grasps;
  for (int attempt = 0;
       attempt < options.max_attempts && static_cast<int>(grasps.size()) < options.max_grasps;
       ++attempt) {
    const auto i = static_cast<std::size_t>(rng.uniform_int(0, search.size() - 1));
    const Eigen::Vector3d n1 = search.normal(i);
    if (!n1.allFinite() || n1.norm() < 0.5)
      continue;  // PCL leaves NaN for degenerate neighbourhoods
    if (memo_slot[i] < 0) {
      memo_slot[i] = static_cast<std::int32_t>(memo.size());
      memo.push_back(compute_contact(i, n1));
    }
    const ContactResult& r = memo[static_cast<std::size_t>(memo_slot[i])];
    for (std::size_t side = 0; side < 2; ++side)
      if (r.found[side] && static_cast<int>(grasps.size()) < options.max_grasps)
        grasps.push_back(r.grasp[side]);
  }
  return grasps;
}

}  // namespace tasc
