// ground_objects: the two grounding paths (masks / geometric) on top of the table plane, the
// world frame from the table when the scene has no camera pose, and per-object frames.
#include "tasc/perception/grounding.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include "tasc/core/error.hpp"
#include "tasc/perception/perception_internal.hpp"
#include "tasc/scene/point_cloud.hpp"

namespace tasc {

using namespace perception_detail;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_between(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

void check_options(const GroundingOptions& o, const std::string& source) {
  if (o.segmentation != "masks" && o.segmentation != "geometric")
    throw InputError(source, "segmentation", "expected \"masks\" or \"geometric\", got \"" + o.segmentation + "\"");
  if (o.outlier_removal != "grid" && o.outlier_removal != "pcl" && o.outlier_removal != "none")
    throw InputError(source, "outlier_removal", "expected \"grid\", \"pcl\" or \"none\", got \"" + o.outlier_removal + "\"");
  if (o.object_split != "watershed-lccp" && o.object_split != "depth")
    throw InputError(source, "object_split", "expected \"watershed-lccp\" or \"depth\", got \"" + o.object_split + "\"");
  if (o.axes != "pca" && o.axes != "obb")
    throw InputError(source, "axes", "expected \"pca\" or \"obb\", got \"" + o.axes + "\"");
  if (!(o.min_depth_m >= 0.0) || !(o.max_depth_m > o.min_depth_m))
    throw InputError(source, "min_depth_m/max_depth_m", "expected 0 <= min < max");
  if (!(o.plane_distance_m > 0.0)) throw InputError(source, "plane_distance_m", "expected > 0");
  if (o.link_radius_px < 1 || o.link_radius_px > 8)
    throw InputError(source, "link_radius_px", "expected 1..8 pixels, got " + std::to_string(o.link_radius_px));
  if (!(o.merge_footprint_fraction > 0.0 && o.merge_footprint_fraction <= 1.0))
    throw InputError(source, "merge_footprint_fraction", "expected a fraction in (0, 1]");
  if (!(o.min_object_size_m >= 0.0) || !(o.max_object_size_m > o.min_object_size_m))
    throw InputError(source, "min_object_size_m/max_object_size_m", "expected 0 <= min < max");
}

// World frame from the table plane (docs/perception.md): z = plane normal toward the camera;
// x = the image "up" direction (camera -y) projected on the plane (camera +x if that is
// degenerate); y = z x x; origin = where the optical axis meets the plane (the foot of the
// perpendicular from the camera when the axis does not hit the plane in front of it).
Pose world_from_table(const CameraPlane& plane) {
  const Eigen::Vector3d n = plane.n_cam;
  const Eigen::Vector3d image_up(0, -1, 0);
  Eigen::Vector3d x = image_up - image_up.dot(n) * n;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX() - n.x() * n;
  x.normalize();
  const Eigen::Vector3d y = n.cross(x);
  Eigen::Vector3d origin;
  const double t = n.z() != 0.0 ? -plane.d / n.z() : -1.0;  // (0,0,t) on the plane
  if (t > 0.0 && std::isfinite(t)) origin = Eigen::Vector3d(0, 0, t);
  else origin = -plane.d * n;
  Eigen::Matrix3d cam_R_world;
  cam_R_world.col(0) = x;
  cam_R_world.col(1) = y;
  cam_R_world.col(2) = n;
  Pose cam_from_world = Pose::Identity();
  cam_from_world.linear() = cam_R_world;
  cam_from_world.translation() = origin;
  return cam_from_world.inverse(Eigen::Isometry);
}

struct Context {
  const Scene& scene;
  const GroundingOptions& o;
  std::string source;
  const PointCloud& cloud_cam;
  Pose world_from_cam;
  Eigen::Vector3d up_world;
  std::optional<double> table_height_m;
};

// One object from its pixels, or nullopt (with a warning) when too few valid points remain.
std::optional<GroundedObject> build_object(const Context& c, const std::string& label,
                                           const std::vector<std::uint32_t>& pixels) {
  const int min_points = std::max(c.o.min_object_points, c.o.axes == "obb" ? 4 : 1);
  if (static_cast<int>(pixels.size()) < min_points) {
    spdlog::warn("{}: object \"{}\" skipped: {} valid depth points, need at least {}", c.source, label,
                 pixels.size(), min_points);
    return std::nullopt;
  }
  Eigen::Matrix3Xd pts(3, static_cast<Eigen::Index>(pixels.size()));
  for (std::size_t k = 0; k < pixels.size(); ++k)
    pts.col(static_cast<Eigen::Index>(k)) = c.world_from_cam * Eigen::Vector3d(c.cloud_cam.points.col(pixels[k]));
  std::vector<int> kept;
  if (c.o.outlier_removal == "pcl") {
    kept = statistical_inliers(pts, c.o.outlier_k, c.o.outlier_stddev);
  } else if (c.o.outlier_removal == "grid") {
    kept = grid_statistical_inliers(c.cloud_cam, pixels, c.o.outlier_stddev);
  } else {
    kept.resize(pixels.size());
    for (std::size_t k = 0; k < kept.size(); ++k) kept[k] = static_cast<int>(k);
  }
  if (static_cast<int>(kept.size()) < min_points) {
    spdlog::warn("{}: object \"{}\" skipped: {} points after outlier removal, need at least {}", c.source,
                 label, kept.size(), min_points);
    return std::nullopt;
  }
  GroundedObject g;
  g.label = label;
  g.points_world.resize(3, static_cast<Eigen::Index>(kept.size()));
  g.pixels.reserve(kept.size());
  const int W = c.cloud_cam.width_px;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  g.box_px << std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
      -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < kept.size(); ++k) {
    const std::uint32_t px = pixels[static_cast<std::size_t>(kept[k])];
    g.pixels.push_back(px);
    g.points_world.col(static_cast<Eigen::Index>(k)) = pts.col(kept[k]);
    const double u = px % static_cast<std::uint32_t>(W), v = px / static_cast<std::uint32_t>(W);
    sum += Eigen::Vector2d(u, v);
    g.box_px << std::min(g.box_px(0), u), std::min(g.box_px(1), v), std::max(g.box_px(2), u), std::max(g.box_px(3), v);
  }
  g.centroid_px = sum / static_cast<double>(kept.size());
  const ObjectFrame f = c.o.axes == "obb" ? obb_frame(g.points_world, c.up_world, c.o.seed, c.source + ": " + label)
                                          : pca_frame(g.points_world, c.up_world, c.table_height_m);
  g.centre_world = f.centre;
  g.axes_world = f.axes;
  g.extents_m = f.extents;
  return g;
}

}  // namespace

GroundingResult ground_objects(const Scene& scene, const GroundingOptions& o) {
  const std::string source = scene.id.empty() ? std::string("<scene>") : scene.id;
  check_options(o, source);
  if (scene.depth.raw.empty() || scene.depth.width_px <= 0 || scene.depth.height_px <= 0)
    throw InputError(source, "depth", "empty depth image");
  DepthToCloudOptions dc;
  dc.min_depth_m = o.min_depth_m;
  dc.max_depth_m = o.max_depth_m;
  dc.organized = true;
  dc.with_rgb = o.colour_distance > 0.0;  // colours only when the colour cut is on (speed)
  dc.frame = CloudFrame::kCamera;
  GroundingResult result;
  const auto t_cloud = Clock::now();
  const PointCloud cloud = depth_to_cloud(scene, dc);
  const int W = cloud.width_px, H = cloud.height_px;
  const std::size_t n_px = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
  std::vector<std::uint8_t> valid(n_px, 0);
  std::size_t n_valid = 0;
  for (std::size_t i = 0; i < n_px; ++i)
    if (std::isfinite(cloud.points(2, static_cast<Eigen::Index>(i)))) {
      valid[i] = 1;
      ++n_valid;
    }
  if (n_valid == 0)
    throw InputError(source, "depth", "no valid depth reading between " + std::to_string(o.min_depth_m) + " and " +
                                          std::to_string(o.max_depth_m) + " m");

  const bool use_masks = o.segmentation == "masks";
  if (use_masks && scene.masks.empty())
    throw InputError(source, "masks", "segmentation \"masks\" needs per-object masks; the scene has none");
  std::vector<std::uint8_t> exclude;
  if (use_masks) {
    exclude.assign(n_px, 0);
    for (const ObjectMask& m : scene.masks) {
      if (m.width_px != W || m.height_px != H || m.mask.size() != n_px)
        throw InputError(source, "masks/" + m.object, "mask size differs from the depth image");
      for (std::size_t i = 0; i < n_px; ++i) exclude[i] |= m.mask[i] ? 1 : 0;
    }
  }

  std::optional<Eigen::Vector3d> up_cam;
  if (scene.camera.world_from_cam) up_cam = scene.camera.world_from_cam->linear().transpose() * Eigen::Vector3d::UnitZ();
  const auto t_plane = Clock::now();
  result.timings.cloud_s = seconds_between(t_cloud, t_plane);
  const std::optional<CameraPlane> plane = find_support_plane(cloud, scene.camera, up_cam, exclude, o);
  const auto t_plane_done = Clock::now();
  result.timings.plane_s = seconds_between(t_plane, t_plane_done);
  if (plane) {
    result.plane_candidates = plane->candidates;
    for (std::size_t k = 0; k < plane->candidates.size(); ++k) {
      const PlaneCandidate& pc = plane->candidates[k];
      spdlog::debug("{}: plane candidate {}: n_cam ({:.3f} {:.3f} {:.3f}) d {:.3f} m, region {} px, supports {} px{}",
                    source, k, pc.n_cam.x(), pc.n_cam.y(), pc.n_cam.z(), pc.d_m, pc.region_px, pc.supported_px,
                    pc.chosen ? " <- support plane" : pc.same_surface_as_larger ? " (same surface as a larger one)" : "");
    }
  }

  if (scene.camera.world_from_cam) {
    result.world_from_cam = *scene.camera.world_from_cam;
  } else if (plane) {
    result.world_from_cam = world_from_table(*plane);
    result.world_from_table = true;
  } else {
    throw InputError(source, "camera/world_from_cam", "no camera pose given and no table plane found in the depth");
  }
  if (plane) {
    TablePlane t;
    t.normal_world = result.world_from_cam.linear() * plane->n_cam;
    // n_cam . p_cam + d = 0 and p_cam = R^T (p_world - t)  =>  n_world . p_world = n_world . t - d.
    t.height_m = t.normal_world.dot(result.world_from_cam.translation()) - plane->d;
    t.inliers = plane->inliers;
    result.table = t;
  }
  Context c{scene, o, source, cloud, result.world_from_cam,
            result.table ? result.table->normal_world : Eigen::Vector3d::UnitZ(), std::nullopt};
  if (result.table) c.table_height_m = result.table->height_m;

  if (use_masks) {
    for (const ObjectMask& m : scene.masks) {  // sorted by name already (Scene contract)
      std::vector<std::uint32_t> pixels;
      for (std::size_t i = 0; i < n_px; ++i)
        if (m.mask[i] && valid[i]) pixels.push_back(static_cast<std::uint32_t>(i));
      if (auto g = build_object(c, m.object, pixels)) result.objects.push_back(std::move(*g));
    }
    result.timings.objects_s = seconds_between(t_plane_done, Clock::now());
    std::sort(result.objects.begin(), result.objects.end(),
              [](const GroundedObject& a, const GroundedObject& b) { return a.label < b.label; });
    return result;
  }

  if (!plane) throw InputError(source, "depth", "geometric segmentation needs a table plane; none found");
  std::vector<std::uint8_t> candidate(n_px, 0);
  const double max_height_m = o.max_object_size_m;
  const double min_height_m = std::max(o.min_height_m, o.plane_noise_factor * plane->noise_m);
  result.min_height_used_m = min_height_m;
  spdlog::debug("{}: table noise {:.4f} m, objects from {:.4f} m above it", source, plane->noise_m, min_height_m);
  // Real-clutter split: thin objects lying flat (a marker's smoothed depth is ~1 cm) are kept
  // where their colour is not the table's; table-coloured low pixels (remnants, blurred object
  // bases) may be flooded but never seed a region.
  const bool regions = o.object_split == "watershed-lccp";
  std::vector<float> colour_d2;
  if (regions && !scene.rgb.rgb.empty()) colour_d2 = table_colour_distance2(scene.rgb, plane->table_px);
  const double thin_min_height_m = std::max(o.thin_min_height_m, 2.0 * plane->noise_m);
  const double seed_min_height_m = o.seed_height_factor * min_height_m;
  const double colour_d2_min = o.table_colour_sigmas * o.table_colour_sigmas;
  std::vector<std::uint8_t> seedable(n_px, 0);
  for (std::size_t i = 0; i < n_px; ++i) {
    if (!valid[i]) continue;
    const Eigen::Vector3d p = cloud.points.col(static_cast<Eigen::Index>(i));
    const double h = plane->n_cam.dot(p) + plane->d;
    const bool off_table_colour = !colour_d2.empty() && colour_d2[i] > colour_d2_min;
    const bool thin = off_table_colour && h >= thin_min_height_m;
    if (plane->table_px[i] && !thin) continue;
    if ((h < min_height_m && !thin) || h > max_height_m) continue;
    seedable[i] = h >= seed_min_height_m || off_table_colour;
    if (!plane->supports(scene.camera, cloud, p, h, see_through_tolerance_m(o, p.z()))) continue;  // never beside the table
    candidate[i] = 1;
  }
  const std::vector<int> labels = o.object_split == "depth" ? segment_candidates(cloud, candidate, o)
                                  : segment_regions(cloud, scene.rgb.rgb.empty() ? nullptr : &scene.rgb, candidate, seedable, o);
  std::map<int, std::vector<std::uint32_t>> groups;
  for (std::size_t i = 0; i < n_px; ++i)
    if (labels[i] >= 0) groups[labels[i]].push_back(static_cast<std::uint32_t>(i));
  // Clusters: pixels, image box, top height above the table, visible area, footprint (convex
  // hull of the points projected on the table plane, in an in-plane basis e1, e2; metres).
  struct Cluster {
    std::vector<std::uint32_t> pixels;
    Eigen::Vector4d box;
    double top_m = 0.0, area_m2 = 0.0;
    std::vector<Eigen::Vector2d> footprint;
    Eigen::Vector4d footprint_box;  // e1_min, e2_min, e1_max, e2_max
  };
  const Eigen::Vector3d n_cam = plane->n_cam;
  const Eigen::Vector3d e1 =
      (std::abs(n_cam.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(n_cam).normalized();
  const Eigen::Vector3d e2 = n_cam.cross(e1);
  auto on_table = [&](std::uint32_t px) {
    const Eigen::Vector3d p = cloud.points.col(px);
    return Eigen::Vector2d(e1.dot(p), e2.dot(p));
  };
  auto set_footprint = [](std::vector<Eigen::Vector2d> hull, Eigen::Vector4d& box) {
    box << std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity();
    for (const Eigen::Vector2d& h : hull) box << std::min(box(0), h.x()), std::min(box(1), h.y()), std::max(box(2), h.x()), std::max(box(3), h.y());
    return hull;
  };
  std::vector<Cluster> clusters;
  const double fx = scene.camera.K(0, 0), fy = scene.camera.K(1, 1);
  std::vector<std::vector<std::uint32_t>> fragments;  // groups under min_cluster_px
  for (auto& [l, pixels] : groups) {
    if (static_cast<int>(pixels.size()) < o.min_cluster_px) {
      fragments.push_back(std::move(pixels));
      continue;
    }
    Cluster cl;
    cl.box << W, H, -1, -1;
    cl.top_m = -std::numeric_limits<double>::infinity();
    Eigen::Matrix2Xd foot(2, static_cast<Eigen::Index>(pixels.size()));
    Eigen::Index n_foot = 0;
    for (std::uint32_t px : pixels) {
      const Eigen::Vector3d p = cloud.points.col(px);
      const double u = px % static_cast<std::uint32_t>(W), v = px / static_cast<std::uint32_t>(W);
      cl.box << std::min(cl.box(0), u), std::min(cl.box(1), v), std::max(cl.box(2), u), std::max(cl.box(3), v);
      cl.top_m = std::max(cl.top_m, plane->n_cam.dot(p) + plane->d);
      cl.area_m2 += (p.z() / fx) * (p.z() / fy);
      foot.col(n_foot++) = on_table(px);
    }
    cl.footprint = set_footprint(approximate_hull(foot), cl.footprint_box);
    cl.pixels = std::move(pixels);
    clusters.push_back(std::move(cl));
  }
  if (o.merge_contained) {
    // Pieces of one object are merged into a larger cluster:
    // (a) stacked parts: the piece stands on the larger one's footprint (at least
    //     merge_footprint_fraction of its points project inside the larger cluster's footprint
    //     hull on the table): a peg on its block, the inside of a bowl cut off at its rim. Depth
    //     jumps separate them, and the peg's top alone is below the minimum visible area.
    // (b) broken pieces: the piece's image box lies mostly (>= half) inside the larger one's and
    //     the two come within merge_gap_m in 3-D (a hollow rim broken by dropouts into arcs).
    // Objects standing side by side on the table have disjoint footprints and are not merged by
    // (a), however their image boxes overlap (a marker lying between a hammer's handle and head).
    // Largest first, so a piece goes to the largest cluster holding it.
    std::stable_sort(clusters.begin(), clusters.end(),
                     [](const Cluster& a, const Cluster& b) { return a.pixels.size() > b.pixels.size(); });
    auto box_area = [](const Eigen::Vector4d& b) { return (b(2) - b(0) + 1) * (b(3) - b(1) + 1); };
    auto gap_m = [&](const Cluster& a, const Cluster& b) {
      // Subsampled brute force: only run for the few pairs whose boxes overlap.
      const std::size_t sa = std::max<std::size_t>(1, a.pixels.size() / 400);
      const std::size_t sb = std::max<std::size_t>(1, b.pixels.size() / 400);
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < a.pixels.size(); i += sa)
        for (std::size_t j = 0; j < b.pixels.size(); j += sb)
          best = std::min(best, (cloud.points.col(a.pixels[i]) - cloud.points.col(b.pixels[j])).squaredNorm());
      return std::sqrt(best);
    };
    auto stands_on = [&](const Cluster& piece, const Cluster& base) {
      if (base.footprint.size() < 3) return false;
      const Eigen::Vector4d& b = base.footprint_box;
      const Eigen::Vector4d& p = piece.footprint_box;
      if (p(0) > b(2) || p(2) < b(0) || p(1) > b(3) || p(3) < b(1)) return false;
      const std::size_t step = std::max<std::size_t>(1, piece.pixels.size() / 200);
      std::size_t inside = 0, tested = 0;
      for (std::size_t i = 0; i < piece.pixels.size(); i += step, ++tested)
        inside += inside_hull(base.footprint, on_table(piece.pixels[i])) ? 1 : 0;
      return static_cast<double>(inside) >= o.merge_footprint_fraction * static_cast<double>(tested);
    };
    for (std::size_t k = clusters.size(); k-- > 1;) {
      for (std::size_t j = 0; j < k; ++j) {
        const Cluster& big = clusters[j];
        Cluster& small = clusters[k];
        if (big.pixels.empty()) continue;
        bool merge = stands_on(small, big);
        if (!merge) {
          const double iw = std::min(small.box(2), big.box(2)) - std::max(small.box(0), big.box(0)) + 1;
          const double ih = std::min(small.box(3), big.box(3)) - std::max(small.box(1), big.box(1)) + 1;
          merge = iw > 0 && ih > 0 && iw * ih >= 0.5 * box_area(small.box) && gap_m(small, big) <= o.merge_gap_m;
        }
        if (!merge) continue;
        Cluster& dst = clusters[j];
        dst.pixels.insert(dst.pixels.end(), small.pixels.begin(), small.pixels.end());
        std::sort(dst.pixels.begin(), dst.pixels.end());
        for (int e = 0; e < 2; ++e) dst.box(e) = std::min(dst.box(e), small.box(e));
        for (int e = 2; e < 4; ++e) dst.box(e) = std::max(dst.box(e), small.box(e));
        dst.top_m = std::max(dst.top_m, small.top_m);
        dst.area_m2 += small.area_m2;
        Eigen::Matrix2Xd both(2, static_cast<Eigen::Index>(dst.footprint.size() + small.footprint.size()));
        Eigen::Index n_both = 0;
        for (const Eigen::Vector2d& h : dst.footprint) both.col(n_both++) = h;
        for (const Eigen::Vector2d& h : small.footprint) both.col(n_both++) = h;
        dst.footprint = set_footprint(approximate_hull(both), dst.footprint_box);
        small.pixels.clear();
        break;
      }
    }
  }
  if (o.fragment_link_radius_px > 0 && !clusters.empty()) {
    // Fragments (groups under min_cluster_px: pieces of a thin rim cut off by dropouts wider
    // than the link window, flying pixels) join the cluster of a pixel within
    // fragment_link_radius_px of one of theirs that passes the depth test; the rest are dropped.
    // Only fragments move, so two clusters of min_cluster_px or more are never joined here.
    // A few passes let a chain of fragments reach its cluster. Deterministic: fragments in
    // label order, the first linked pixel in window order wins.
    std::vector<int> owner(n_px, -1);
    for (std::size_t k = 0; k < clusters.size(); ++k)
      for (std::uint32_t px : clusters[k].pixels) owner[px] = static_cast<int>(k);
    const int R = o.fragment_link_radius_px;
    std::vector<std::uint8_t> grown(clusters.size(), 0);
    for (int pass = 0; pass < 3; ++pass) {
      bool changed = false;
      for (std::vector<std::uint32_t>& f : fragments) {
        if (f.empty()) continue;
        // Cheap rejection: no cluster's image box within R of the fragment's.
        double fu0 = W, fv0 = H, fu1 = -1, fv1 = -1;
        for (std::uint32_t px : f) {
          const double u = px % static_cast<std::uint32_t>(W), v = px / static_cast<std::uint32_t>(W);
          fu0 = std::min(fu0, u), fv0 = std::min(fv0, v), fu1 = std::max(fu1, u), fv1 = std::max(fv1, v);
        }
        bool near = false;
        for (const Cluster& cl : clusters)
          near |= !cl.pixels.empty() && fu0 <= cl.box(2) + R && fu1 >= cl.box(0) - R && fv0 <= cl.box(3) + R &&
                  fv1 >= cl.box(1) - R;
        if (!near) continue;
        int target = -1;
        for (std::size_t i = 0; i < f.size() && target < 0; ++i) {
          const int u = static_cast<int>(f[i] % static_cast<std::uint32_t>(W)), v = static_cast<int>(f[i] / static_cast<std::uint32_t>(W));
          const double z = cloud.points(2, f[i]);
          for (int dv = -R; dv <= R && target < 0; ++dv)
            for (int du = -R; du <= R; ++du) {
              if (du * du + dv * dv > R * R || u + du < 0 || u + du >= W || v + dv < 0 || v + dv >= H) continue;
              const std::size_t q = static_cast<std::size_t>((v + dv) * W + u + du);
              if (owner[q] < 0) continue;
              const double zq = cloud.points(2, static_cast<Eigen::Index>(q));
              if (std::abs(z - zq) > o.fragment_depth_step_m) continue;
              target = owner[q];
              break;
            }
        }
        if (target < 0) continue;
        Cluster& dst = clusters[static_cast<std::size_t>(target)];
        for (std::uint32_t px : f) {
          const Eigen::Vector3d p = cloud.points.col(px);
          const double u = px % static_cast<std::uint32_t>(W), v = px / static_cast<std::uint32_t>(W);
          dst.box << std::min(dst.box(0), u), std::min(dst.box(1), v), std::max(dst.box(2), u), std::max(dst.box(3), v);
          dst.top_m = std::max(dst.top_m, plane->n_cam.dot(p) + plane->d);
          dst.area_m2 += (p.z() / fx) * (p.z() / fy);
          dst.pixels.push_back(px);
          owner[px] = target;
        }
        grown[static_cast<std::size_t>(target)] = 1;
        f.clear();
        changed = true;
      }
      if (!changed) break;
    }
    for (std::size_t k = 0; k < clusters.size(); ++k)
      if (grown[k]) std::sort(clusters[k].pixels.begin(), clusters[k].pixels.end());
  }
  const auto t_segmented = Clock::now();
  result.timings.segmentation_s = seconds_between(t_plane_done, t_segmented);
  for (const Cluster& cl : clusters) {
    if (cl.pixels.empty() || cl.area_m2 < o.min_visible_area_m2) continue;
    std::optional<GroundedObject> g = build_object(c, "cluster", cl.pixels);
    if (!g) continue;
    const double largest = g->extents_m.maxCoeff();
    if (largest < o.min_object_size_m || largest > o.max_object_size_m) continue;  // implausible
    if (std::min(g->extents_m(0), g->extents_m(1)) < o.min_object_width_m) continue;  // sliver
    result.objects.push_back(std::move(*g));
  }
  std::sort(result.objects.begin(), result.objects.end(), [](const GroundedObject& a, const GroundedObject& b) {
    if (a.centroid_px.y() != b.centroid_px.y()) return a.centroid_px.y() < b.centroid_px.y();
    return a.centroid_px.x() < b.centroid_px.x();
  });
  for (std::size_t k = 0; k < result.objects.size(); ++k) result.objects[k].label = "object_" + std::to_string(k);
  result.timings.objects_s = seconds_between(t_segmented, Clock::now());
  spdlog::debug("{}: grounding times: cloud {:.2f} ms, plane {:.2f} ms, segmentation {:.2f} ms, objects {:.2f} ms", source,
                1e3 * result.timings.cloud_s, 1e3 * result.timings.plane_s, 1e3 * result.timings.segmentation_s,
                1e3 * result.timings.objects_s);
  return result;
}

}  // namespace tasc
