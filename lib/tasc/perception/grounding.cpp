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

const char* to_string(Segmentation s) { return s == Segmentation::kMasks ? "masks" : "geometric"; }
const char* to_string(ObjectAxes a) { return a == ObjectAxes::kObb ? "obb" : "pca"; }
const char* to_string(OutlierRemoval r) {
  switch (r) {
    case OutlierRemoval::kGrid:
      return "grid";
    case OutlierRemoval::kPcl:
      return "pcl";
    case OutlierRemoval::kNone:
      return "none";
  }
  return "grid";
}
const char* to_string(ObjectSplit s) {
  return s == ObjectSplit::kWatershedLccp ? "watershed-lccp" : "depth";
}

namespace {
// Inverse of to_string over every value of a closed set.
template <class E, std::size_t N>
std::optional<E> from_name(std::string_view name, const E (&values)[N]) {
  for (E e : values)
    if (name == to_string(e)) return e;
  return std::nullopt;
}
}  // namespace

std::optional<Segmentation> segmentation_from_string(std::string_view name) {
  return from_name(name, {Segmentation::kMasks, Segmentation::kGeometric});
}
std::optional<ObjectAxes> object_axes_from_string(std::string_view name) {
  return from_name(name, {ObjectAxes::kPca, ObjectAxes::kObb});
}
std::optional<OutlierRemoval> outlier_removal_from_string(std::string_view name) {
  return from_name(name, {OutlierRemoval::kGrid, OutlierRemoval::kPcl, OutlierRemoval::kNone});
}
std::optional<ObjectSplit> object_split_from_string(std::string_view name) {
  return from_name(name, {ObjectSplit::kDepth, ObjectSplit::kWatershedLccp});
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

void check_options(const GroundingOptions& o, const std::string& source) {
  if (!(o.min_depth_m >= 0.0) || !(o.max_depth_m > o.min_depth_m))
    throw InputError(source, "min_depth_m/max_depth_m", "expected 0 <= min < max");
  if (!(o.plane_distance_m > 0.0)) throw InputError(source, "plane_distance_m", "expected > 0");
  if (o.link_radius_px < 1 || o.link_radius_px > 8)
    throw InputError(source, "link_radius_px",
                     "expected 1..8 pixels, got " + std::to_string(o.link_radius_px));
  if (!(o.merge_footprint_fraction > 0.0 && o.merge_footprint_fraction <= 1.0))
    throw InputError(source, "merge_footprint_fraction", "expected a fraction in (0, 1]");
  if (!(o.colour_mode_coherence >= 0.0 && o.colour_mode_coherence <= 1.0))
    throw InputError(source, "colour_mode_coherence", "expected a share in [0, 1]");
  if (!(o.colour_mode_min_separation >= 0.0))
    throw InputError(source, "colour_mode_min_separation", "expected >= 0");
  if (!(o.colour_mode_max_overlap >= 0.0 && o.colour_mode_max_overlap <= 1.0))
    throw InputError(source, "colour_mode_max_overlap", "expected a share in [0, 1]");
  if (!(o.canny_reference_level >= 0.0) || !std::isfinite(o.canny_reference_level))
    throw InputError(source, "canny_reference_level",
                     "expected a finite level >= 0 (0: the thresholds as they are)");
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
  if (t > 0.0 && std::isfinite(t))
    origin = Eigen::Vector3d(0, 0, t);
  else
    origin = -plane.d * n;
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
// base_m: height above the table of the surface the object stands on (stacked objects).
std::optional<GroundedObject> build_object(const Context& c, const std::string& label,
                                           const std::vector<std::uint32_t>& pixels,
                                           double base_m = 0.0,
                                           std::optional<double> load_base_m = std::nullopt) {
  const int min_points = std::max(c.o.min_object_points, c.o.axes == ObjectAxes::kObb ? 4 : 1);
  if (static_cast<int>(pixels.size()) < min_points) {
    spdlog::warn("{}: object \"{}\" skipped: {} valid depth points, need at least {}", c.source,
                 label, pixels.size(), min_points);
    return std::nullopt;
  }
  const auto world_point = [&](std::uint32_t px) -> Eigen::Vector3d {
    return c.world_from_cam * Eigen::Vector3d(c.cloud_cam.points.col(px));
  };
  // Every pixel's world point only for PCL's filter, which reads them all; the grid filter works
  // on the camera cloud, so the others transform only the points they keep (speed: the same
  // transform of each kept point, no copy of the rest).
  Eigen::Matrix3Xd pts;
  std::vector<int> kept;
  switch (c.o.outlier_removal) {
    case OutlierRemoval::kPcl:
      pts.resize(3, static_cast<Eigen::Index>(pixels.size()));
      for (std::size_t k = 0; k < pixels.size(); ++k)
        pts.col(static_cast<Eigen::Index>(k)) = world_point(pixels[k]);
      kept = statistical_inliers(pts, c.o.outlier_k, c.o.outlier_stddev);
      break;
    case OutlierRemoval::kGrid:
      kept = grid_statistical_inliers(c.cloud_cam, pixels, c.o.outlier_stddev);
      break;
    case OutlierRemoval::kNone:
      kept.resize(pixels.size());
      for (std::size_t k = 0; k < kept.size(); ++k) kept[k] = static_cast<int>(k);
      break;
  }
  if (static_cast<int>(kept.size()) < min_points) {
    spdlog::warn("{}: object \"{}\" skipped: {} points after outlier removal, need at least {}",
                 c.source, label, kept.size(), min_points);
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
    g.points_world.col(static_cast<Eigen::Index>(k)) =
        pts.size() > 0 ? Eigen::Vector3d(pts.col(kept[k])) : world_point(px);
    const double u = px % static_cast<std::uint32_t>(W), v = px / static_cast<std::uint32_t>(W);
    sum += Eigen::Vector2d(u, v);
    g.box_px << std::min(g.box_px(0), u), std::min(g.box_px(1), v), std::max(g.box_px(2), u),
        std::max(g.box_px(3), v);
  }
  g.centroid_px = sum / static_cast<double>(kept.size());
  const ObjectFrame f =
      c.o.axes == ObjectAxes::kObb
          ? obb_frame(g.points_world, c.up_world, c.o.seed, c.source + ": " + label)
          : pca_frame(
                g.points_world, c.up_world,
                c.table_height_m ? std::optional<double>(*c.table_height_m + base_m) : std::nullopt,
                c.table_height_m && load_base_m
                    ? std::optional<double>(*c.table_height_m + *load_base_m)
                    : std::nullopt);
  g.centre_world = f.centre;
  g.axes_world = f.axes;
  g.extents_m = f.extents;
  return g;
}

// Every support-plane candidate and the choice, at debug level.
void log_plane_candidates(const std::string& source, const std::vector<PlaneCandidate>& cands) {
  for (std::size_t k = 0; k < cands.size(); ++k) {
    const PlaneCandidate& pc = cands[k];
    spdlog::debug(
        "{}: plane candidate {}: n_cam ({:.3f} {:.3f} {:.3f}) d {:.3f} m, region {} px, supports "
        "{} px{}",
        source, k, pc.n_cam.x(), pc.n_cam.y(), pc.n_cam.z(), pc.d_m, pc.region_px, pc.supported_px,
        pc.chosen                   ? " <- support plane"
        : pc.same_surface_as_larger ? " (same surface as a larger one)"
                                    : "");
  }
}

// The geometric path's stages after the support plane (docs/perception.md, "Stages"): candidate
// pixels, enclosed floors, split, floor fill, clusters, colours, merge, fragments (and crossed
// fragments), support heights, objects, filter, label. Fills result.objects and the segmentation /
// objects timings.
void ground_geometric(const Context& c, const CameraPlane& plane,
                      const std::vector<std::uint8_t>& valid, GroundingResult& result) {
  const GroundingOptions& o = c.o;
  const Scene& scene = c.scene;
  const auto t_start = Clock::now();
  const double min_height_m = std::max(o.min_height_m, o.plane_noise_factor * plane.noise_m);
  result.min_height_used_m = min_height_m;
  spdlog::debug("{}: table noise {:.4f} m, objects from {:.4f} m above it", c.source, plane.noise_m,
                min_height_m);
  const CandidatePixels cand = candidate_pixels(scene, c.cloud_cam, valid, plane, min_height_m, o);
  const std::vector<std::uint8_t> floors =
      o.fill_floors ? enclosed_floors(cand.candidate, c.cloud_cam, valid, plane, min_height_m, o)
                    : std::vector<std::uint8_t>();
  // The frame's black level, one pass for both of the watershed-lccp stages that read it.
  const std::optional<int> black =
      o.object_split == ObjectSplit::kWatershedLccp && !scene.rgb.rgb.empty()
          ? std::optional<int>(black_level(scene.rgb))
          : std::nullopt;
  std::vector<std::uint8_t> halo;  // depth-halo pixels (watershed-lccp with rgb), else empty
  std::vector<int> labels =
      o.object_split == ObjectSplit::kDepth
          ? segment_candidates(c.cloud_cam, cand.candidate, o)
          : segment_regions(c.cloud_cam, scene.rgb.rgb.empty() ? nullptr : &scene.rgb,
                            cand.candidate, cand.seedable, floors, o, cand.lab, &scene.camera,
                            black, &cand.colour_d2, &halo);
  const TableGeometry table(c.cloud_cam, plane, scene.camera);
  std::vector<int> colour_cut;  // per label, the segment a colour-mode cut made it from
  if (o.object_split == ObjectSplit::kWatershedLccp)
    split_colour_modes(labels, scene.rgb, table, o, &colour_cut, black);
  if (o.fill_floors) fill_enclosed_floors(labels, floors, table, o);
  ClusterSet set = make_clusters(labels, table, o.min_cluster_px, &colour_cut);
  const bool surfaces =
      o.object_split == ObjectSplit::kWatershedLccp && o.surface_colour_min_difference > 0.0;
  if (!scene.rgb.rgb.empty() && (o.merge_colour_distance > 0.0 || surfaces))
    set_colours(set.clusters, scene.rgb, surfaces, o.merge_colour_distance > 0.0);
  if (o.merge_contained)
    merge_pieces(set.clusters, table, o, scene.rgb.rgb.empty() ? nullptr : &scene.rgb);
  const std::vector<double> tops = join_hollow_insides(set.clusters, table, o);
  const std::vector<std::uint8_t> rejoined = rejoin_crossed_pieces(set.clusters, table, o, &tops);
  join_pieces_on_rejoined_tops(set.clusters, rejoined, table, o,
                               scene.rgb.rgb.empty() ? nullptr : &scene.rgb);
  absorb_fragments(set, table, o);
  if (o.object_split == ObjectSplit::kWatershedLccp) {
    add_unlabelled_pieces(set, labels, cand.candidate, cand.seedable, c.cloud_cam, o);
    rejoin_crossed_fragments(set, table, o, scene.rgb);
  }
  join_attached_parts(set.clusters, table, o);
  support_heights(set.clusters, table, o);
  return_support_surfaces(set.clusters, table, o);
  join_support_remnants(set.clusters, table, o);
  const auto t_segmented = Clock::now();
  result.timings.segmentation_s = seconds_between(t_start, t_segmented);
  // Only a load that is an object lifts its support's box (objects_loads_first).
  std::vector<std::optional<GroundedObject>> objects = objects_loads_first(
      set.clusters,
      [&](std::size_t k, std::optional<double> load_base_m) -> std::optional<GroundedObject> {
        const PixelCluster& cl = set.clusters[k];
        // A bar lying on the table is an object under the minimum visible area too.
        const bool small = cl.area_m2 < o.min_visible_area_m2;
        if (small && !lying_colour_bar(cl, cand.colour_d2, table, o)) return std::nullopt;
        const double area_m2 = small ? o.min_visible_area_m2 : cl.area_m2;
        // Its frame from its pixels less the depth halos it holds (a cluster of halo pixels
        // only keeps them all).
        std::vector<std::uint32_t> own;
        if (!halo.empty()) {
          own.reserve(cl.pixels.size());
          for (std::uint32_t i : cl.pixels)
            if (!halo[i]) own.push_back(i);
        }
        const bool less_halo = !own.empty() && own.size() < cl.pixels.size();
        std::optional<GroundedObject> g =
            build_object(c, "cluster", less_halo ? own : cl.pixels, cl.base_m, load_base_m);
        if (g && plausible_object(area_m2, *g, o)) return g;
        return std::nullopt;
      });
  for (std::optional<GroundedObject>& g : objects)
    if (g) result.objects.push_back(std::move(*g));
  label_objects(result.objects);
  result.timings.objects_s = seconds_between(t_segmented, Clock::now());
}

// The masks path: one object per mask, from its pixels with a depth reading. With a table plane,
// the masks' clusters go through support_heights so that an object standing on another one
// (a box on a scale) starts at that one's top, not at the table.
void ground_masks(const Context& c, const CameraPlane* plane,
                  const std::vector<std::uint8_t>& valid, GroundingResult& result) {
  const std::vector<ObjectMask>& masks = c.scene.masks;  // sorted by name (Scene contract)
  std::vector<std::vector<std::uint32_t>> pixels(masks.size());
  for (std::size_t k = 0; k < masks.size(); ++k)
    for (std::size_t i = 0; i < valid.size(); ++i)
      if (masks[k].mask[i] && valid[i]) pixels[k].push_back(static_cast<std::uint32_t>(i));
  if (!plane) {
    for (std::size_t k = 0; k < masks.size(); ++k)
      if (auto g = build_object(c, masks[k].object, pixels[k]))
        result.objects.push_back(std::move(*g));
    return;
  }
  const TableGeometry table(c.cloud_cam, *plane, c.scene.camera);
  std::vector<PixelCluster> clusters;
  clusters.reserve(masks.size());
  for (const std::vector<std::uint32_t>& p : pixels) clusters.push_back(cluster_of(p, table));
  support_heights(clusters, table, c.o);
  // Every mask is an object; one whose build fails (too few points) is no load.
  std::vector<std::optional<GroundedObject>> objects =
      objects_loads_first(clusters, [&](std::size_t k, std::optional<double> load_base_m) {
        return build_object(c, masks[k].object, pixels[k], clusters[k].base_m, load_base_m);
      });
  for (std::size_t k = 0; k < masks.size(); ++k) {
    if (pixels[k].empty()) objects[k] = build_object(c, masks[k].object, pixels[k]);  // warns
    if (objects[k]) result.objects.push_back(std::move(*objects[k]));
  }
}

}  // namespace

namespace perception_detail {
GroundingOptions pixel_options_for_camera(GroundingOptions o, const CameraModel& camera) {
  const double focal_px = std::sqrt(camera.K(0, 0) * camera.K(1, 1));
  if (!(focal_px > 0.0) || !std::isfinite(focal_px)) return o;
  const double s = focal_px / kReferenceFocalPx;
  const auto scaled = [](int px, double factor) {
    return std::max(1, static_cast<int>(std::lround(px * factor)));
  };
  o.seed_edge_gap_px = scaled(o.seed_edge_gap_px, s);
  o.min_contact_pairs = scaled(o.min_contact_pairs, s);
  o.link_radius_px = std::min(8, scaled(o.link_radius_px, s));
  if (o.fragment_link_radius_px > 0)
    o.fragment_link_radius_px = scaled(o.fragment_link_radius_px, s);
  o.normal_smoothing_px *= s;
  o.min_seed_px = scaled(o.min_seed_px, s * s);
  o.min_cluster_px = scaled(o.min_cluster_px, s * s);
  // The support plane's sampling grids, the local table window and the thin objects' flanks:
  // lengths in the image too (given for the same 640x480 cameras; scaled with the image width
  // until session 8, which a crop changes without changing the camera).
  o.plane_stride_px = scaled(o.plane_stride_px, s);
  o.plane_evidence_stride_px = scaled(o.plane_evidence_stride_px, s);
  if (o.local_table_window_px > 0) o.local_table_window_px = scaled(o.local_table_window_px, s);
  if (o.thin_flank_px > 0) o.thin_flank_px = scaled(o.thin_flank_px, s);
  return o;
}
}  // namespace perception_detail

GroundingOptions capture_grounding_options(GroundingOptions o) {
  o.object_split = ObjectSplit::kWatershedLccp;
  o.plane_refit = true;
  return o;
}

GroundingResult ground_objects(const Scene& scene, const GroundingOptions& options) {
  const std::string source = scene.id.empty() ? std::string("<scene>") : scene.id;
  check_options(options, source);
  // The segmentation's pixel options are given for a 615 px focal length: this camera's.
  const GroundingOptions o = pixel_options_for_camera(options, scene.camera);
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
  const std::vector<std::uint8_t> valid = valid_pixels(cloud);
  if (std::find(valid.begin(), valid.end(), std::uint8_t{1}) == valid.end())
    throw InputError(source, "depth",
                     "no valid depth reading between " + std::to_string(o.min_depth_m) + " and " +
                         std::to_string(o.max_depth_m) + " m");

  const bool use_masks = o.segmentation == Segmentation::kMasks;
  if (use_masks && scene.masks.empty())
    throw InputError(source, "masks",
                     "segmentation \"masks\" needs per-object masks; the scene has none");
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
  if (scene.camera.world_from_cam)
    up_cam = scene.camera.world_from_cam->linear().transpose() * Eigen::Vector3d::UnitZ();
  const auto t_plane = Clock::now();
  result.timings.cloud_s = seconds_between(t_cloud, t_plane);
  const std::optional<CameraPlane> plane =
      find_support_plane(cloud, scene.camera, up_cam, exclude, o);
  const auto t_plane_done = Clock::now();
  result.timings.plane_s = seconds_between(t_plane, t_plane_done);
  if (plane) {
    result.plane_candidates = plane->candidates;
    log_plane_candidates(source, plane->candidates);
  }

  if (scene.camera.world_from_cam) {
    result.world_from_cam = *scene.camera.world_from_cam;
  } else if (plane) {
    result.world_from_cam = world_from_table(*plane);
    result.world_from_table = true;
  } else {
    throw InputError(source, "camera/world_from_cam",
                     "no camera pose given and no table plane found in the depth");
  }
  if (plane) {
    TablePlane t;
    t.normal_world = result.world_from_cam.linear() * plane->n_cam;
    // n_cam . p_cam + d = 0 and p_cam = R^T (p_world - t)  =>  n_world . p_world = n_world . t - d.
    t.height_m = t.normal_world.dot(result.world_from_cam.translation()) - plane->d;
    t.inliers = plane->inliers;
    result.table = t;
  }
  Context c{scene,
            o,
            source,
            cloud,
            result.world_from_cam,
            result.table ? result.table->normal_world : Eigen::Vector3d::UnitZ(),
            std::nullopt};
  if (result.table) c.table_height_m = result.table->height_m;

  if (use_masks) {
    ground_masks(c, plane ? &*plane : nullptr, valid, result);
    result.timings.objects_s = seconds_between(t_plane_done, Clock::now());
    std::sort(result.objects.begin(), result.objects.end(),
              [](const GroundedObject& a, const GroundedObject& b) { return a.label < b.label; });
    return result;
  }

  if (!plane)
    throw InputError(source, "depth", "geometric segmentation needs a table plane; none found");
  ground_geometric(c, *plane, valid, result);
  spdlog::debug(
      "{}: grounding times: cloud {:.2f} ms, plane {:.2f} ms, segmentation {:.2f} ms, objects "
      "{:.2f} ms",
      source, 1e3 * result.timings.cloud_s, 1e3 * result.timings.plane_s,
      1e3 * result.timings.segmentation_s, 1e3 * result.timings.objects_s);
  return result;
}

}  // namespace tasc
