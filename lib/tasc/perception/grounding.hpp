#pragma once
// Grounding: from one RGB-D scene to objects in 3-D (points, centre, canonical axes, extents).
// Two paths (docs/perception.md):
//   "masks"     per-object masks (Scene::masks: a segmenter's or the synthetic ground truth)
//   "geometric" no masks: table plane by seeded RANSAC, points above it segmented into objects
//               using depth discontinuities of the organized cloud, normals and colour.
// Frames: every `_world` quantity is in the world frame (z up). When the scene has no
// camera.world_from_cam, the world frame is defined by the table plane (see
// GroundingResult::world_from_cam and docs/perception.md, "World frame from the table").
// Units: metres for 3-D quantities, pixels (`_px`) for image quantities; pixel centres at integer
// (u, v), u = column, v = row (as tasc/scene/point_cloud.hpp).
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tasc/geometry/pose.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc {

struct GroundedObject {
  std::string label;                  // mask's object name (masks path) or "object_<k>" (geometric)
  std::vector<std::uint32_t> pixels;  // pixel indices v*width+u of its (inlier) points, ascending
  Eigen::Matrix3Xd points_world;      // its points after outlier removal, world frame, metres
  Eigen::Vector3d centre_world =
      Eigen::Vector3d::Zero();  // object centre, world frame, metres:
                                // x/y = centre of the in-plane box along axes 0/1 (of the circle
                                // fitted to a round footprint), z = (top + base) / 2, base = the
                                // table height, or the top of the object it stands on (support
                                // heights; objects rest there, the hidden part extends down to
                                // it). Without a table (masks path with no table found) z =
                                // centre of the visible points' extent along axis 2. Option "obb":
                                // the centre of the oriented box of the visible points (not
                                // extended to the table).
  Eigen::Matrix3d axes_world = Eigen::Matrix3d::
      Identity();  // columns = canonical axes 0,1,2
                   // (TASC convention): axis 2 = table normal (world up); axes 0/1 = the in-plane
                   // box axes: aligned with the footprint's mirror-symmetry axis when it has one (a
                   // mug: along the handle, where PCA is ill-conditioned), else the principal
                   // directions (2-D PCA); axis 0 is the longer box side (PCA: the major
                   // direction), axis 1 = axis 2 x axis 0 (right-handed). Sign rule: axis 0 has a
                   // positive world-x component (ties |x| < 1e-9: positive y). Option "obb": CGAL's
                   // box axes, sorted and signed as in docs/perception.md.
  Eigen::Vector3d extents_m =
      Eigen::Vector3d::Zero();  // size along axes 0,1,2, metres (axis 2
                                // from the table to the top when a table is known)
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();  // mean pixel (u, v) of `pixels`
  Eigen::Vector4d box_px = Eigen::Vector4d::Zero();       // u_min, v_min, u_max, v_max (inclusive)
};

struct TablePlane {
  Eigen::Vector3d normal_world = Eigen::Vector3d::UnitZ();  // unit, world frame, toward the camera
  double height_m = 0.0;  // plane: normal_world . p_world = height_m (table top z when normal = z)
  std::size_t inliers = 0;  // RANSAC inliers (points of the analysed cloud)
};

// One plane considered as the support (camera frame: n_cam . p_cam + d_m = 0, n_cam toward the
// camera), with the evidence the choice was made on (docs/perception.md, "Support plane").
struct PlaneCandidate {
  Eigen::Vector3d n_cam = Eigen::Vector3d::UnitZ();
  double d_m = 0.0;
  std::size_t region_px = 0;     // pixels of its largest connected inlier region
  std::size_t supported_px = 0;  // off-plane pixels for which it is the nearest plane below
                                 // (foot inside its hull; estimated from a strided grid)
  bool chosen = false;
  bool same_surface_as_larger = false;  // a slice of a larger candidate: not competing
};

// Wall-clock seconds per stage of ground_objects (never part of deterministic outputs).
struct GroundingTimings {
  double cloud_s = 0.0;         // depth -> organized cloud
  double plane_s = 0.0;         // support plane candidates and choice
  double segmentation_s = 0.0;  // candidates, segmentation, merges
  double objects_s = 0.0;       // per-object outlier removal and frames
};

struct GroundingResult {
  Pose world_from_cam = Pose::Identity();  // given by the scene, or estimated from the table plane
  bool world_from_table = false;           // true when estimated from the table plane
  std::optional<TablePlane> table;         // absent when no plane was found (masks path only)
  std::vector<PlaneCandidate> plane_candidates;  // every plane considered, the chosen one marked
  double min_height_used_m = 0.0;       // geometric path: the height threshold used (max of
                                        // min_height_m and plane_noise_factor * the table's noise)
  std::vector<GroundedObject> objects;  // masks: by label; geometric: by centroid (v, then u)
  GroundingTimings timings;
};

// Closed option sets (docs/perception.md). Each has one stable name (to_string) and its inverse
// (*_from_string: nullopt for an unknown name); callers parse at their edge (CLI flags, files).
enum class Segmentation {
  kMasks,      // "masks": per-object masks (Scene::masks)
  kGeometric,  // "geometric": table plane, then the points above it split into objects
};
enum class ObjectAxes {
  kPca,  // "pca": TASC in-plane PCA / mirror axis
  kObb,  // "obb": CGAL optimal 3-D oriented box
};
enum class OutlierRemoval {
  kGrid,  // "grid": statistical outliers among the 8 image neighbours (organized cloud)
  kPcl,   // "pcl": PCL StatisticalOutlierRemoval (k-d tree, outlier_k neighbours)
  kNone,  // "none"
};
enum class ObjectSplit {
  kDepth,          // "depth": connected components cut at depth steps
  kWatershedLccp,  // "watershed-lccp": OpenCV watershed regions merged by PCL LCCP
};
const char* to_string(Segmentation s);
const char* to_string(ObjectAxes a);
const char* to_string(OutlierRemoval r);
const char* to_string(ObjectSplit s);
std::optional<Segmentation> segmentation_from_string(std::string_view name);
std::optional<ObjectAxes> object_axes_from_string(std::string_view name);
std::optional<OutlierRemoval> outlier_removal_from_string(std::string_view name);
std::optional<ObjectSplit> object_split_from_string(std::string_view name);

struct GroundingOptions {
  Segmentation segmentation = Segmentation::kGeometric;
  ObjectAxes axes = ObjectAxes::kPca;
  std::uint64_t seed = 0;  // RANSAC and OBB randomness

  // Depth validity (camera z, metres).
  double min_depth_m = 0.1;
  double max_depth_m = 3.0;

  // Statistical outlier removal per object (mean neighbour distance > mean + stddev * sigma):
  // kGrid = neighbours are the object's pixels among the 8 image neighbours of the organized
  // cloud (default: ~0.1 us/point); kPcl = PCL StatisticalOutlierRemoval with a k-d tree and
  // outlier_k nearest neighbours (~4 us/point measured, 200 ms on a 640x480 frame); kNone.
  OutlierRemoval outlier_removal = OutlierRemoval::kGrid;
  int outlier_k = 20;
  double outlier_stddev = 2.0;

  // Table plane (PCL SACSegmentation, RANSAC with the seed above).
  double plane_distance_m = 0.01;  // inlier threshold
  int plane_max_iterations = 1000;
  double plane_sample_radius_m = 0.15;  // RANSAC draws its 2nd and 3rd points within this of the
                                        // 1st (local sampling; 0 = uniform over the cloud)
  int plane_stride_px = 8;              // analyse every n-th pixel in u and v (speed; for a
                                        // 615 px focal length, scaled with it)
  int plane_candidates = 5;          // planes found by sequential RANSAC, then the support chosen
  double plane_min_fraction = 0.04;  // a candidate needs this fraction of the sampled points
  double plane_same_surface_deg = 10.0;  // a smaller candidate this parallel to a larger one and
  double plane_same_surface_m = 0.02;    // this close (median over its region) is the same surface
  int plane_evidence_stride_px = 2;      // support evidence from every n-th pixel (615 px; scaled)
  double plane_noise_factor = 3.0;       // objects start at max(min_height_m, this * table noise)
  int local_table_window_px = 61;        // heights are taken above the local table surface: the
                                         // table pixels' mean offset from the fitted plane in this
                                         // window (615 px focal; scaled); 0 = the plane
  bool plane_refit = false;  // the chosen plane refitted by least squares to its own region until
                             // the region stops changing (order-free: a mirrored or cropped frame
                             // gets the same plane); build-graph's choice for captures
  double plane_max_tilt_deg = 60.0;  // with a known world frame, the plane normal must be within
                                     // this angle of world z (else the floor/wall is refused)

  // Geometric segmentation. Options in pixels (_px, min_contact_pairs) are for a camera of 615 px
  // focal length (640x480); ground_objects scales them to the scene's camera (lengths with
  // sqrt(fx fy) / 615, areas with its square: docs/perception.md, "Frames we do not have").
  // object_split: kWatershedLccp (OpenCV watershed on colour + depth
  // from seeds away from Canny edges and depth steps, regions merged by PCL LCCP; build-graph's
  // choice for captures) or kDepth (default: connected components cut at depth steps only).
  ObjectSplit object_split = ObjectSplit::kDepth;
  double canny_low = 40.0, canny_high = 120.0;  // Canny hysteresis thresholds (colour edges)
  double canny_reference_level = 196.0;  // ... for a crop of this exposure level (its pixels'
                                         // brightest channel, 90 % quantile, over the frame's
                                         // black level: the median of the five captures', 191-213,
                                         // on which 40 / 120 were set); each frame's thresholds
                                         // scale with its own level, so a gain does not add
                                         // edges; 0 = the thresholds as they are
  int seed_edge_gap_px = 2;              // depth steps tested between pixels this far apart; seeds
                                         // keep this far from any edge
  int min_seed_px = 20;       // smaller seed pieces are not seeds (flooded by neighbours)
  int min_contact_pairs = 5;  // regions touch in 3-D with at least this many step-free
                              // pixel pairs across their boundary (and most pairs so)
  double concavity_tolerance_deg = 10.0;  // LCCP: concave connections up to this angle still join
  double crease_angle_deg = 35.0;    // watershed regions are cut at concave creases sharper than
                                     // this (normals over normal_smoothing_px; a part of at least
                                     // min_visible_area_m2 becomes a region); 0 = off
  double thin_min_height_m = 0.004;  // not table-coloured pixels count from this height (and
                                     // 2x the table noise): markers lying flat
  double thin_flank_noise_factor = 0.0;   // ... and their flanks from this x the table noise
                                          // when connected to such a pixel (0 = no flanks)
  int thin_flank_px = 4;                  // ... within this many pixels of it (615 px; scaled)
  double table_colour_sigmas = 4.0;       // "not table-coloured": Mahalanobis distance in CIE Lab
  double flat_bar_min_aspect = 4.0;       // a bar of not-table-coloured table pixels lying alone
                                          // (no candidate next to it) at least this many times
                                          // as long as wide is an object the depth does not
                                          // show (a black marker: flat_colour_bars); 0 = off
  double flat_bar_min_fill = 0.6;         // ... filling this share of its minimum-area rectangle
  double seed_height_factor = 2.0;        // table-coloured candidates seed regions only this many
                                          // times min height above the table
  double min_height_m = 0.008;            // points at least this far above the table are "object"
  bool fill_floors = true;                // the inner floor of a hollow object (low, enclosed by
                                          // the candidates) joins the segment around it, within
                                          // its footprint; it is not the watershed's background
  double floor_min_height_factor = 1.0;   // ... when its median height is at least this x the
                                          // table noise (not the table seen through a handle)
  double floor_enclosing_fraction = 0.8;  // ... and that segment holds this share of its border
  double depth_jump_ratio = 0.02;         // neighbours whose depths differ by more than
                                          // ratio * depth (+ depth_jump_min_m) are not connected
  double depth_jump_min_m = 0.004;
  int link_radius_px = 2;             // pixels up to this far apart in the image are tested for a
                                      // link (1 = 4-neighbours; 1..8): bridges dropouts in thin
                                      // rims
  double normal_angle_deg = 0.0;      // > 0: neighbours whose normals differ more are not connected
                                      // (only at concave creases: see docs); 0 = off
  double normal_smoothing_px = 10.0;  // PCL integral-image normal smoothing window
  double colour_distance = 0.0;       // RGB Euclidean distance cutting connections (0 = off:
                                      // on the real captures it splits labelled objects)
  int min_cluster_px = 50;            // groups with fewer pixels are fragments: they join a
                                      // cluster with a pixel within fragment_link_radius_px that
                                      // passes the depth test (rim pieces), or are dropped
  int fragment_link_radius_px = 4;    // 0 = fragments are always dropped
  double fragment_depth_step_m = 0.004;  // a fragment's link: depths differ by at most this
                                         // (same surface; flying pixels between an object and
                                         // the background differ more)
  double min_visible_area_m2 = 0.001;    // clusters whose visible surface (sum over pixels of
                                         // (z/fx)(z/fy), i.e. fronto-parallel area) is smaller are
                                         // dropped: the documented minimum visible area (10 cm^2)
  double min_object_width_m = 0.012;     // smaller in-plane extent below this: dropped (slivers)
  double min_object_size_m = 0.015;      // largest extent below this: dropped
  double max_object_size_m = 0.6;        // largest extent above this: dropped (not an object)
  // Pieces of one object are merged into a larger cluster when (a) at least
  // merge_footprint_fraction of the piece's points project (on the table plane) inside the larger
  // cluster's footprint hull (stacked parts: a peg on its block, the inside of a bowl), or (b)
  // its image box lies mostly (>= half) inside the larger one's box and the two come within
  // merge_gap_m in 3-D (a hollow rim broken by dropouts). merge_gap_m is also the tolerance of
  // colour_mode_split's side-by-side test (feet that near the other part's hull count as inside).
  bool merge_contained = true;
  double merge_footprint_fraction = 0.9;
  double merge_gap_m = 0.015;
  double merge_colour_distance = 0.0;  // > 0: stacked pieces of a different colour (CIE Lab
                                       // distance, L at half weight, 8-bit scale) are objects
                                       // apart; 0 = off (a bottle's cap, a drill's battery)
  // Appearance boundaries (watershed-lccp only; docs/perception.md): two regions, or a piece and
  // the cluster it would merge into, are different objects when their median chromaticities
  // (100 (r, g, b) / (r + g + b + 30)) differ by more than surface_colour_min_difference and by
  // more than surface_colour_spread_factor x the larger of their own spreads (90th percentile
  // of their pixels' distance to the median): uniformly coloured surfaces of different colour
  // stay apart, printed or textured ones are left to the geometry. 0 = off.
  double surface_colour_min_difference = 15.0;
  double surface_colour_spread_factor = 4.0;
  // ... and two regions whose normals are within lightness_max_normal_angle_deg (shaded alike)
  // are different objects when their lightnesses (median ln(r + g + b + 30)) differ by more than
  // lightness_min_log_ratio and by more than surface_colour_spread_factor x the larger of their
  // lightness spreads: a white plate against a black scale (chromaticities both neutral). 0 = off.
  double lightness_min_log_ratio = 1.1;
  double lightness_max_normal_angle_deg = 10.0;
  // Crossed objects (watershed-lccp with colours; rejoin_crossed_pieces): two parts of one
  // appearance and one top height join when at least this share of the gap between their
  // footprints is under an object lying across them (top at least min_height_m higher) or hidden
  // from the camera (not seen free at their top height). 0 = off.
  double crossed_gap_fraction = 0.9;
  // Hollow insides (join_hollow_insides): two touching segments of one appearance join when one,
  // whose top is at most min_height_m above the other's (the rim), has at least this share of its
  // pixels seen through the rim's opening (the line of sight crosses the rim's height inside the
  // ring the rim encloses): a mug's or cup's inside and its outer wall. 0 = off.
  double hollow_inside_fraction = 0.5;
  // Attached parts (watershed-lccp with colours; join_attached_parts): a segment joins the one
  // larger segment whose colour it has when it touches it in 3-D and (a) is too small to be an
  // object alone (under min_visible_area_m2) and touches no other segment in 3-D (a mug's
  // handle), or (b) at least this share of its outline touches other segments in 3-D (a drill's
  // handle between its body and its battery: more joint than free outline). 0 = off.
  double attached_part_share = 0.5;
  // Colour modes (watershed-lccp with colours; split_colour_modes, after the split): one
  // watershed seed can flood two touching objects across a blurred colour boundary (table_e's
  // toy block and the long container's lid), and LCCP's colour test never compares them then. A
  // segment whose pixels fall in colours (k-means on their chromaticities, 4 modes) is cut along
  // the colour boundary between two colours' largest connected pieces (parts) when each holds at
  // least colour_mode_coherence of its colour's pixels (print is scattered) and has at least
  // min_visible_area_m2, their cores' median chromaticities are more than
  // surface_colour_min_difference apart and Ashman's D between them (their distance over their
  // pooled robust spread along it, x sqrt 2) is above colour_mode_min_separation (two compact
  // colours, not one spread of colours cut in two), and they stand side by side: at most
  // colour_mode_max_overlap of either's feet (its pixels projected on the table) lie inside the
  // other's footprint hull (a lid over its base, a cap on its bottle, a label's bands on one can
  // are stacked: one object; feet within merge_gap_m of the hull count as inside, as an oblique
  // wall's feet lie on its lid's outline). The parts' chromaticity is taken over the frame's
  // black level (100 (c - k) / sum(c - k), k its 0.1 % quantile of the darkest channel; no dark
  // offset), not the appearance cue's pixel_chroma (dark offset 30): a global gain or a haze
  // does not move it (session 10); the k-means stays on pixel_chroma. Each cut object is one
  // connected piece (a smaller piece goes to the object it shares most 4-neighbour pairs with;
  // one with no such pair stays). merge_pieces (both rules), rejoin_crossed_pieces,
  // join_pieces_on_rejoined_tops, absorb_fragments and rejoin_crossed_fragments (a fragment keeps
  // its cut) and join_attached_parts (a chain of joins too) do not join two objects of one cut
  // again (PixelCluster::colour_cuts); join_hollow_insides and the support stages do not look at
  // the cut. On by default since session 9 (colour_mode_split): table_e's block
  // apart from the container, table_a..d unchanged, the clutter set 139 of 143 (138 off);
  // docs/perception.md, "Real captures", sessions 9 and 10.
  bool colour_mode_split = true;
  double colour_mode_coherence = 0.8;
  double colour_mode_min_separation = 2.0;
  double colour_mode_max_overlap = 0.5;
  double stacked_top_fraction = 0.8;  // a child stands on a lower object whose pixels next to
                                      // it are this high (share of its top): the child's base

  // Both paths: an object needs at least this many valid points after outlier removal.
  int min_object_points = 30;
};

// Grounds the scene's objects. Throws InputError("<scene id>", field, ...) for an empty or
// invalid scene (no valid depth at all, images inconsistent with the camera), for inconsistent
// option values, for kMasks without masks, and when the world frame is unknown and no table plane
// can be found. Masks with too few valid points are skipped with an spdlog warning.
GroundingResult ground_objects(const Scene& scene, const GroundingOptions& options = {});

// `o` with what a real capture needs (docs/perception.md): sensor depth is smoothed across object
// boundaries, so objects are split by watershed + LCCP (scene folders, synthetic with sharp depth,
// keep the depth-step components), and a real table is not quite flat, so the support plane is
// refitted to its own region ("Frames we do not have"). build-graph, the real-frame tests and
// the benchmark take their capture options from here.
GroundingOptions capture_grounding_options(GroundingOptions o = {});

// Matching named objects (e.g. the VLM's) to grounded ones by 2-D hints.
struct NamedHint {
  std::string name;
  std::optional<Eigen::Vector4d> box_px;    // u0, v0, u1, v1 (pixels of the scene image)
  std::optional<Eigen::Vector2d> point_px;  // u, v
};
struct MatchOptions {
  // Gating. Box hints: cost = 1 - IoU(hint box, object box), admissible when IoU >= min_iou.
  // Point hints: cost = |point - object centroid| / max_point_distance_px, admissible when the
  // point lies inside the object's box grown by box_margin_px, or within max_point_distance_px
  // of its centroid. A hint with a box uses the box (its point is ignored).
  double min_iou = 0.1;
  double max_point_distance_px = 80.0;
  double box_margin_px = 5.0;
};
// Returns, per hint, the index into `objects` it is matched to, or -1. The assignment is
// one-to-one and minimises the total cost over admissible pairs (maximum number of matches
// first, then minimum cost; Hungarian algorithm). A hint with neither box nor point matches -1.
std::vector<int> match_named_objects(const std::vector<NamedHint>& hints,
                                     const std::vector<GroundedObject>& objects,
                                     const MatchOptions& options = {});

// Debug/report image: the scene RGB with each object's pixels tinted, its box and label; PNG
// written atomically. InputError when the scene has no RGB, OutputError when writing fails.
void write_grounding_overlay(const Scene& scene, const GroundingResult& result,
                             const std::filesystem::path& png_path);

}  // namespace tasc
