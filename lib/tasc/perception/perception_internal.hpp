#pragma once
// Internal pieces of the perception module shared between its .cpp files (not installed API).
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>  // for_each_labelled
#endif

#include "tasc/core/math_constants.hpp"
#include "tasc/perception/grounding.hpp"
#include "tasc/scene/point_cloud.hpp"

namespace cv {
class Mat;
template <typename T>
class Point_;  // cv::Point is Point_<int>
}  // namespace cv

namespace tasc::perception_detail {

// Running first and second moments of camera points: their mean and their covariance's smallest
// axis (the PCA normal; unit, sign arbitrary; clusters.cpp). cluster_normal, level_at and
// refit_to_region accumulate with it.
struct PointMoments {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  std::size_t n = 0;
  // outer += p p^T entry by entry: the same products and sums as the Eigen expression (x y and
  // y x are the same double), without its 3x3 temporary on the stack, whose reload stalled on
  // store forwarding (profile: three quarters of refit_to_region's own time).
  void add(const Eigen::Vector3d& p) {
    const double x = p.x(), y = p.y(), z = p.z();
    sum += p;
    const double xx = x * x, xy = x * y, xz = x * z, yy = y * y, yz = y * z, zz = z * z;
    outer(0, 0) += xx, outer(0, 1) += xy, outer(0, 2) += xz;
    outer(1, 0) += xy, outer(1, 1) += yy, outer(1, 2) += yz;
    outer(2, 0) += xz, outer(2, 1) += yz, outer(2, 2) += zz;
    ++n;
  }
  Eigen::Vector3d mean() const { return sum / static_cast<double>(n); }
  Eigen::Vector3d normal() const;
};

// Focal length (pixels) the segmentation's pixel options are given for: the 640x480 cameras they
// were chosen on (the synthetic sets' 615 px, the RealSense D435 colour stream's ~613 px).
inline constexpr double kReferenceFocalPx = 615.0;

// `o` with its options in pixels converted from a kReferenceFocalPx camera to `camera`
// (docs/perception.md, "Frames we do not have"): s = sqrt(fx fy) / kReferenceFocalPx, each
// rounded to the nearest integer (at least 1). Lengths in the image scale with s (an object or a
// depth ramp spans s times as many pixels): seed_edge_gap_px, min_contact_pairs (a count along a
// boundary), link_radius_px (at most 8), fragment_link_radius_px (0 stays off),
// normal_smoothing_px (not rounded), and since session 8 the support plane's strides
// (plane_stride_px, plane_evidence_stride_px), local_table_window_px and thin_flank_px (0 stays
// off; scaled with the image width before, which a crop changes without changing the camera).
// Areas scale with s^2: min_seed_px, min_cluster_px. Unchanged: options already in metres,
// Canny's gradient thresholds (a sharp edge's gradient does not depend on the resolution),
// min_object_points (a count of samples for the object's frame). `o` unchanged when the camera
// has no positive, finite focal length. Idempotent only at s = 1: ground_objects applies it once.
GroundingOptions pixel_options_for_camera(GroundingOptions o, const CameraModel& camera);

// Table plane in the camera frame: n_cam . p_cam + d = 0, n_cam unit and pointing toward the
// camera (so d > 0). `table_px` marks the table's pixels (the largest connected inlier region);
// `hull_px` is its convex hull in the image (u, v) and `hull_mask` that hull rasterised (1 inside):
// only points whose foot on the plane projects inside it can be objects. `noise_m` is the robust
// spread of the region's heights (1.4826 * median |residual|). `candidates` lists every plane
// that was considered (support evidence, for the log and the run's JSON).
struct CameraPlane {
  Eigen::Vector3d n_cam = Eigen::Vector3d::UnitZ();
  double d = 0.0;
  std::size_t inliers = 0;
  std::vector<std::uint8_t> table_px;
  std::vector<Eigen::Vector2d> hull_px;
  std::vector<std::uint8_t> hull_mask;
  double noise_m = 0.0;
  std::vector<PlaneCandidate> candidates;
  // True when a point at height h_m above the plane can stand on it: its foot (p_cam - h n_cam)
  // projects inside hull_mask and the camera does not see through the foot (the depth reading at
  // the foot's pixel, when there is one, is not farther than the foot by more than tolerance_m:
  // the plane is really there or hidden behind something).
  bool supports(const CameraModel& camera, const PointCloud& cloud_cam,
                const Eigen::Vector3d& p_cam, double h_m, double tolerance_m) const;
};

// A depth step between two readings za, zb (m): they differ by more than depth_jump_ratio of
// the nearer plus depth_jump_min_m (the depth path's link test; LCCP's and the attached parts'
// step-free contacts).
inline double depth_step_threshold_m(double za, double zb, const GroundingOptions& o) {
  return o.depth_jump_ratio * std::min(za, zb) + o.depth_jump_min_m;
}
inline bool depth_step(double za, double zb, const GroundingOptions& o) {
  return std::abs(za - zb) > depth_step_threshold_m(za, zb, o);
}
// Two regions or clusters touch in 3-D: at least min_contact_pairs neighbouring pixel pairs join
// them, and at least half of those have no depth_step.
inline bool touch_in_3d(int pairs, int step_free, const GroundingOptions& o) {
  return pairs >= o.min_contact_pairs && 2 * step_free >= pairs;
}

// Below this |x| a double's fraction x - trunc(x) is exact (every double from 2^52 on is an
// integer), so the rounding helpers' half-way tests are exact there.
constexpr double kRoundExactBelow = 0x1p52;

// std::lround(x), inline (glibc's lround is a library call per pixel in the projection tests):
// x - trunc(x) is exact below 2^52, so the half-way test is exact; beyond that (and NaN) it is
// std::lround itself.
inline long round_half_away(double x) {
  if (!(std::abs(x) < kRoundExactBelow)) return std::lround(x);
  const long r = static_cast<long>(x);
  const double f = x - static_cast<double>(r);
  return f >= 0.5 ? r + 1 : f <= -0.5 ? r - 1 : r;
}

// static_cast<int>(std::floor(x)), inline (glibc's floor is a library call per rim pixel in
// seen_through_rim's grid; callgrind, session 17): for |x| < 2^31 the truncation is exact and
// floor is one less where x lies below it; beyond that (and NaN) it is the expression itself.
inline int floor_to_int(double x) {
  constexpr double kIntRange = 2147483648.0;  // 2^31
  if (!(std::abs(x) < kIntRange)) return static_cast<int>(std::floor(x));
  const int t = static_cast<int>(x);
  return x < static_cast<double>(t) ? t - 1 : t;
}

// Calls f(x) for each x in [0, n) with row[x] != 0, in ascending order, skipping 8 zero bytes at
// a time (a plane's region or mask is a fraction of the frame: a per-byte test of every pixel was
// most of a refit round's moments; callgrind, session 14; candidate_pixels' pixels to classify).
template <class F>
void for_each_set(const std::uint8_t* row, int n, F&& f) {
  int x = 0;
  for (; x + 8 <= n; x += 8) {
    std::uint64_t word;
    std::memcpy(&word, row + x, sizeof word);
    if (word == 0) continue;
    for (int k = x; k < x + 8; ++k)
      if (row[k]) f(k);
  }
  for (; x < n; ++x)
    if (row[x]) f(x);
}

// Calls f(i) for each i with labels[i] >= 0, in ascending order, skipping 8 negative labels at a
// time (SSE2: the sign bits of two groups of 4 ANDed; a label image is mostly unlabelled, and the
// per-pixel test was most of make_clusters' own pass, callgrind, session 17; split_colour_modes'
// segments).
template <class F>
void for_each_labelled(const std::vector<int>& labels, F&& f) {
  const int* l = labels.data();
  const std::size_t n = labels.size();
  std::size_t i = 0;
#if defined(__SSE2__)
  for (; i + 8 <= n; i += 8) {
    const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(l + i));
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(l + i + 4));
    if (_mm_movemask_ps(_mm_castsi128_ps(_mm_and_si128(a, b))) == 0xF) continue;
    for (std::size_t k = i; k < i + 8; ++k)
      if (l[k] >= 0) f(k);
  }
#endif
  for (; i < n; ++i)
    if (l[i] >= 0) f(i);
}

// Depth margin of CameraPlane::supports at depth z_m: plane_distance_m + depth_jump_ratio * z_m.
inline double see_through_tolerance_m(const GroundingOptions& options, double z_m) {
  return options.plane_distance_m + options.depth_jump_ratio * z_m;
}

// (Inline: called per candidate pixel and per evidence pixel; a call each was a few % of a
// 1280x720 frame.)
inline bool CameraPlane::supports(const CameraModel& camera, const PointCloud& cloud_cam,
                                  const Eigen::Vector3d& p_cam, double h_m,
                                  double tolerance_m) const {
  const Eigen::Vector3d foot = p_cam - h_m * n_cam;
  if (!(foot.z() > 0.0)) return false;
  const Eigen::Vector3d h = camera.K * foot;  // project_to_pixel, inlined
  const long u = round_half_away(h.x() / h.z()), v = round_half_away(h.y() / h.z());
  if (u < 0 || v < 0 || u >= camera.width_px || v >= camera.height_px) return false;
  const std::size_t i = static_cast<std::size_t>(v * camera.width_px + u);
  if (!hull_mask[i]) return false;
  const double z_seen = cloud_cam.points(2, static_cast<Eigen::Index>(i));
  return !(std::isfinite(z_seen) && z_seen > foot.z() + tolerance_m);
}

// The support plane (docs/perception.md, "Support plane"): up to plane_candidates planes by
// sequential seeded RANSAC (PCL SACSegmentation) on every stride-th valid pixel (stride scaled
// with the image width), each reduced to its largest connected inlier region; the chosen one is
// the candidate that most off-plane points stand on (nearest candidate below them, foot inside
// its hull). When up_cam is given the normals are constrained to within plane_max_tilt_deg of
// it. `exclude` (may be empty) marks pixels not to fit planes to (e.g. mask pixels); they still
// count as support evidence (they are the objects standing on it). nullopt when no plane has enough
// support. With plane_refit the chosen plane is then refit_to_region's.
std::optional<CameraPlane> find_support_plane(const PointCloud& cloud_cam,
                                              const CameraModel& camera,
                                              const std::optional<Eigen::Vector3d>& up_cam,
                                              const std::vector<std::uint8_t>& exclude,
                                              const GroundingOptions& options);

// `plane` refitted to its own region: the least-squares plane (centroid, smallest principal axis)
// of its table_px points, its largest connected inlier region (plane_distance_m, full resolution)
// recomputed for it, repeated until the region no longer changes (at most kMaxPlaneRefits rounds
// per grid, logged at debug level when the cap ends them; find_support_plane runs the rounds on
// its evidence grid first, then calls this). Ended before the cap, the result depends on the
// table's points only, not on the RANSAC hypothesis it started from (a
// mirrored or cropped frame samples other pixels of the same table). `candidates` is kept; noise_m
// is not recomputed. Returns `plane` unchanged when its region has too few points.
CameraPlane refit_to_region(const PointCloud& cloud_cam, CameraPlane plane,
                            const GroundingOptions& o);

// For tests (the plane's exact rewrites, session 15): classify_points (table_plane.cpp), the
// plane's full pass over one grid row (Ws grid points, every step-th point of `row`, 3 doubles a
// point): inlier[x] = 1 where |n . p + d| <= threshold_m, else 0; with_band: band lists each x
// whose distance is within band_m of threshold_m (ascending); with_norm: max_norm2 is the largest
// finite squared norm of the points (else 0). Without either it is plane_regions' row pass
// (classify_inliers: its AVX2 copy where cpu::use_avx2(), session 18).
struct PlaneRowPass {
  std::vector<std::uint8_t> inlier;
  std::vector<int> band;
  double max_norm2 = 0.0;
};
PlaneRowPass plane_row_pass(const double* row, int step, int Ws, const Eigen::Vector3d& n, double d,
                            double threshold_m, double band_m, bool with_band, bool with_norm);
// For tests: the moments refit_rounds sums over a region (table_plane.cpp; `region` on the grid of
// every step-th pixel, row-major, non-zero = in it): PointMoments::add of its points in ascending
// pixel order, bit for bit (AVX2 or SSE2 lanes, chosen by cpu::use_avx2()).
PointMoments region_moments_of(const PointCloud& cloud_cam, const std::vector<std::uint8_t>& region,
                               int step);
// For tests: refit_rounds (table_plane.cpp) on the grid of every step-th pixel from `plane`
// (from_plane: its region first computed from its n_cam, d), with or without `incremental`
// (moments updated round to round). trace: with `incremental`, the plane of the updated moments
// where the rounds ended (before the confirmation) and summed_again: they were not confirmed and
// ran again summed (the fallback).
struct RefitTrace {
  bool summed_again = false;
  Eigen::Vector3d updated_n = Eigen::Vector3d::Zero();
  double updated_d = 0.0;
};
struct RefitRoundsResult {
  CameraPlane plane;
  bool refitted = false;
  RefitTrace trace;
};
RefitRoundsResult refit_rounds_result(const PointCloud& cloud_cam, CameraPlane plane, int step,
                                      const GroundingOptions& o, bool from_plane, bool incremental);

// For tests: the inlier masks refit_rounds' classifier (RefitMasks, table_plane.cpp) gives the
// planes (n, d) classified in order by one classifier on the grid of every step-th pixel: a full
// pass, then only the pixels within a band of threshold_m re-tested while a plane is near the last
// full pass's. Each mask is Hs x Ws, row-major, 1 where |n . p + d| <= threshold_m; its box is
// (x_min, y_min, x_max, y_max), x_max < 0 when empty; band_pass: only the band was re-tested;
// flips: the pixels (y Ws + x, ascending) the classifier reports as changed from the mask before
// (refit_rounds follows them), nullopt when it reports none (the first mask, or too many).
struct RefitMask {
  std::vector<std::uint8_t> mask;
  std::array<int, 4> box{};
  bool band_pass = false;
  std::optional<std::vector<int>> flips;
};
std::vector<RefitMask> refit_masks(const PointCloud& cloud_cam, int step, double threshold_m,
                                   const std::vector<std::pair<Eigen::Vector3d, double>>& planes);

// For tests: the plane whose region is `table_px` (on the grid of every step-th pixel, Ws wide,
// row-major, 1 = region, at least one pixel, all in grid rows [y0, y1)) with the image hull and
// the W x H hull mask region_hull (table_plane.cpp) gives it from each row's end pixels.
CameraPlane plane_with_region_hull(std::vector<std::uint8_t> table_px, int Ws, int step, int W,
                                   int H, int y0, int y1);

// For tests: the largest 8-connected component of a Hs x Ws mask (row-major, non-zero = set) as
// region_of_mask takes it (table_plane.cpp, largest_component: by runs, as cv::connectedComponents
// labels it; of equal areas the first label): region (1 = in it, else 0), its area (0: the mask
// is empty) and runner_up, the largest area among the other components (0: none).
struct MaskComponent {
  std::vector<std::uint8_t> region;
  int area = 0;
  int runner_up = 0;
};
MaskComponent largest_mask_component(const std::vector<std::uint8_t>& mask, int Ws, int Hs);

// For tests: the region refit_rounds takes from each of `masks` (Hs x Ws, row-major, 1 =
// inlier) in order: the first labelled (its largest 8-connected component,
// cv::connectedComponents), each next one followed from the last one's region through the pixels
// that changed (follow_flips, table_plane.cpp) where it can, else labelled. followed: whether it
// was followed. One flood buffer serves every mask, as in refit_rounds; seen_clean: it was all
// zeros again after this mask's follow (refit_rounds relies on that). changed_px: for a followed
// mask, the pixels refit_rounds updates its moments by (ascending: those follow_flips changed an
// odd number of times, update_moments_by); writes: how many changes follow_flips logged;
// undone: for a mask not followed, the region with those changes undone is the last one again
// (undo_writes: refit_rounds then labels the mask).
struct FollowedRegion {
  std::vector<std::uint8_t> region;
  bool followed = false;
  bool seen_clean = true;
  std::vector<int> changed_px;
  std::size_t writes = 0;
  bool undone = true;
};
std::vector<FollowedRegion> followed_regions(int Ws, int Hs,
                                             const std::vector<std::vector<std::uint8_t>>& masks);

// RANSAC's inner loop (table_plane.cpp): the number of the n points (x, y, z arrays) whose
// distance |plane . (p, 1)| is below threshold_m, bit-identical to PCL 1.13's
// SampleConsensusModelPlane::countWithinDistance, which pcl_plane_inlier_count calls (for tests).
std::size_t count_plane_inliers(const float* x, const float* y, const float* z, std::size_t n,
                                const Eigen::Vector4f& plane, double threshold_m);
std::size_t pcl_plane_inlier_count(const float* x, const float* y, const float* z, std::size_t n,
                                   const Eigen::Vector4f& plane, double threshold_m);

// RANSAC's local sampling (table_plane.cpp): the points of the n-point cloud (x, y, z arrays)
// within radius_m of point `query`, sorted by distance then index, as the grid search that the
// sampler uses returns them, and as PCL's sorted KdTree (FLANN) returns them (for tests).
std::vector<int> grid_radius_neighbours(const float* x, const float* y, const float* z,
                                        std::size_t n, std::size_t query, double radius_m);
std::vector<int> pcl_radius_neighbours(const float* x, const float* y, const float* z,
                                       std::size_t n, std::size_t query, double radius_m);

// RANSAC with local samples (plane model, radius_m, threshold_m, max_iterations, one thread) on the
// n points (x, y, z arrays): the inliers of PCL's SACSegmentation as ransac_plane runs it (the grid
// search, the neighbours drawn by rank without sorting, the structure-of-arrays count), or with
// pcl_reference PCL's own sampler, sorted KdTree and count (for tests).
std::vector<int> local_ransac_inliers(const float* x, const float* y, const float* z, std::size_t n,
                                      double radius_m, double threshold_m, int max_iterations,
                                      bool pcl_reference);

// True when (u, v) lies inside the convex polygon (either orientation; image pixels or any 2-D
// coordinates).
bool inside_hull(const std::vector<Eigen::Vector2d>& hull_px, const Eigen::Vector2d& uv);

// inside_hull for many points against one polygon: its edges precomputed once (the same products
// per edge, so the same answer as inside_hull for every point), tested two edges at a time
// (SSE2, part of every x86-64; scalar elsewhere). Speed: fill_enclosed_floors tests every floor
// pixel against its wall's footprint.
class HullTest {
 public:
  explicit HullTest(const std::vector<Eigen::Vector2d>& hull);
  bool inside(const Eigen::Vector2d& uv) const;

 private:
  // Per edge k (from vertex k - 1 to vertex k, the closing edge first): its start and its
  // direction, padded to an even count by repeating the last edge (the same sign again).
  std::vector<double> ax_, ay_, ex_, ey_;
};

// The candidates' bounding box plus margin_px on every side, clipped to the image: the window
// that the split stages (segment_candidates, segment_regions) work in. Crop pixel (x, y), or
// crop-local index j = y * cw + x, is image pixel full(x, y) / full(j).
struct CandidateCrop {
  int W = 0, u0 = 0, v0 = 0, cw = 0, ch = 0;
  std::size_t full(int x, int y) const {
    return static_cast<std::size_t>(v0 + y) * static_cast<std::size_t>(W) +
           static_cast<std::size_t>(u0 + x);
  }
  int full(int j) const { return (v0 + j / cw) * W + u0 + j % cw; }
};
// The brightness level Canny's thresholds follow (segment_regions; docs/perception.md, "Frames
// we do not have", session 11): a high quantile (kCannyLevelShare) of the crop's pixels' brightest
// channel, less the frame's black level (black_level). A gain scales it (until the quantile clips
// at 255), a haze moves it and the black level alike.
double exposure_level(const RgbImage& rgb, const CandidateCrop& crop, int black);
// canny_edges upsamples a coarse camera's crop by at most 2^kMaxCannyOctaves per side (memory
// grows with its square: a valid 640x480 camera of f = 10 px would ask for 4096 x the crop's
// pixels, f = 1 px for 2^18 x); below the cap INTER_AREA's "> 0" is exactly "any of the block"
// (255 / 4^k rounds to >= 1 while k <= 4).
inline constexpr int kMaxCannyOctaves = 2;
// canny_edges' exposure gain is clamped to this band: a near-black crop (level of a few grey
// values over the black level) would otherwise scale the thresholds to a fraction of one grey
// value and make every quantisation step an edge. The transformed real frames span 0.78-1.30
// (docs/perception.md, "Frames we do not have", session 11), well inside.
inline constexpr double kMinCannyGain = 0.5;
inline constexpr double kMaxCannyGain = 2.0;
// Canny colour edges of the crop (docs/perception.md, "Frames we do not have", session 11): the
// thresholds follow the crop's exposure level, and a camera k = round(-log2(f / kReferenceFocalPx))
// >= 1 octaves coarser (f < 435 px) has its crop upsampled by 2^k (bilinear; k at most
// kMaxCannyOctaves) first, the edges mapped back (a pixel is an edge when any of its upsampled
// pixels is). A shading ramp's gradient per pixel grows as the pixels grow, a step's does not:
// at 320x240 Canny closes rings round a toy block's stud shading that it leaves open at 640x480.
// A finer camera keeps its own scale (a ramp's gradient only falls; an area average to the
// reference scale lost clutter objects at 1280x720, session 11). Canny runs on a copy of the crop
// (its border rule, not the pixels beyond the crop). black: the frame's black_level; focal_px 0
// or not finite: no upsampling. Returns CV_8U 0/255 edges of the crop's size.
cv::Mat canny_edges(const RgbImage& rgb, const CandidateCrop& crop, const GroundingOptions& o,
                    double focal_px, int black);
// The frame's black level: the 0.1 % quantile of its pixels' darkest channel (colour_modes.cpp).
int black_level(const RgbImage& rgb);
// The 8-bit level of rank `rank` (0-based, ascending) among the values counted per level in
// `count`, as std::nth_element would pick it: the first level whose running count exceeds rank;
// 255 when the counts hold no more than rank values (exposure_level, black_level).
int level_of_rank(const std::array<std::size_t, 256>& count, std::size_t rank);
// Pixels per label of n labels (0 .. n_labels - 1, as cv::connectedComponents numbers them),
// counted run by run (a run of one label is one addition; a per-pixel ++area[label] waits on
// its own previous store: profile, a quarter of the plane candidates' regions).
std::vector<int> label_areas(const int* labels, std::size_t n, int n_labels);

// Connected components from runs (components.cpp): the same labels as
// cv::connectedComponents(mask, labels, connectivity, CV_32S), for 4- and 8-connectivity.
// The first x in [x, end) of row m whose byte is set (non-zero) when `set` is false, or clear
// when it is true; end when there is none. 8 bytes at a time while they are all 0, or all
// non-zero, then byte by byte.
int skip_bytes(const std::uint8_t* m, int x, int end, bool set);
// A run of set bytes [x0, x1) of one mask row y, and its component (union-find over runs).
struct MaskRun {
  int y, x0, x1;
  int parent;  // a run of its component with a smaller index, or itself (a root)
};
// The runs of set (non-zero) bytes of mask (rows mask_step bytes apart) in columns [x_begin,
// x_end) of rows [y_begin, y_end), row by row (coordinates from the mask's origin), each joined
// with the runs of the row above that it touches with `connectivity` (4 or 8): a component's root
// is its first run.
std::vector<MaskRun> joined_mask_runs(const std::uint8_t* mask, std::size_t mask_step, int x_begin,
                                      int y_begin, int x_end, int y_end, int connectivity);
// Each run's component label (into `label`), 1 .. n - 1 in order of the components' first runs
// (their roots; the raster order of their first pixels); returns n (with the background, 0).
int label_by_first_run(std::vector<MaskRun>& runs, std::vector<int>& label);
// Each run's component label (into `label`), 1 .. n - 1 numbered as cv::connectedComponents
// numbers a mask whose origin is the runs' origin; returns n (the components and the
// background, 0).
int number_components(std::vector<MaskRun>& runs, int connectivity, std::vector<int>& label);
// Pixels per label 0 .. n - 1 of numbered runs (0, the background: 0).
std::vector<int> component_areas(const std::vector<MaskRun>& runs, const std::vector<int>& label,
                                 int n);
// A mask's (CV_8U, non-zero = set) joined runs, each run's label and their number n (with the
// background), as number_components gives them.
struct MaskComponents {
  std::vector<MaskRun> runs;
  std::vector<int> label;
  int n = 1;
};
MaskComponents mask_components(const cv::Mat& mask, int connectivity);
// The rows x cols label image (CV_32S, 0 off the runs) of numbered components.
void label_image(const MaskComponents& c, int rows, int cols, cv::Mat& labels);
// cv::connectedComponents(mask, labels, connectivity, CV_32S) from runs: the same labels (CV_32S)
// and the same return value.
int connected_components(const cv::Mat& mask, cv::Mat& labels, int connectivity);

// nullopt when no pixel is a candidate.
std::optional<CandidateCrop> candidate_crop(const std::vector<std::uint8_t>& candidate,
                                            int width_px, int height_px, int margin_px);

// The outside of a pixel set (a W x H mask): 1 where a pixel not in the mask closed by a
// (2 closing_px + 1) square is 4-connected, through such pixels, to the image border. The other
// pixels not in the mask are enclosed by it: the inside of a hollow object seen through its rim
// (its inner floor, below the height threshold), a handle's hole, and gaps up to 2 closing_px
// wide (depth dropouts on a rim do not open the inside to the table). OpenCV morphology and
// connected components. `closed` (optional): the closed mask itself, 1 inside, 0 elsewhere.
std::vector<std::uint8_t> outside_of(const std::vector<std::uint8_t>& mask, int width_px,
                                     int height_px, int closing_px,
                                     std::vector<std::uint8_t>* closed = nullptr);

// Organized segmentation of candidate pixels: connected components where pixels up to
// link_radius_px apart are linked unless a depth jump (or the optional normal / colour cut)
// separates them. Returns one label per pixel (0, 1, ... in order of first pixel), -1 for
// non-candidates.
std::vector<int> segment_candidates(const PointCloud& cloud_cam,
                                    const std::vector<std::uint8_t>& candidate,
                                    const GroundingOptions& options);

// Real-clutter segmentation (region_segmentation.cpp): OpenCV watershed on the colour + depth
// image from seeds away from Canny colour edges and depth steps, then PCL LCCP over the regions
// that touch in 3-D and are not distinct_surfaces (with rgb). `rgb` may be null (depth only).
// Labels as segment_candidates.
// `seedable` marks the candidates that may seed a region (tall enough, or not table-coloured);
// the other candidates are only flooded. `floors` (enclosed_floors; may be empty) are flooded too
// but never labelled: the background marker is the other non-candidate pixels. Seedable
// candidates that no seed reached (an object thinner than the seed margin, a thin rim) become
// regions of their own, one per depth-connected piece of at least min_seed_px; a piece that
// touches a seeded region gets no contact in LCCP's graph (it joins an object only by the merge).
// `lab`: rgb's lab_image when the caller has it (the frame is converted once, candidate_pixels
// does it); empty: converted here. `black`: rgb's black_level when the caller has it (the frame's
// pass is made once, for this stage and split_colour_modes); nullopt: computed here.
// With `camera` (its focal lengths give the pixels' visible areas) and crease_angle_deg > 0, the
// watershed regions are cut at concave creases (surface normals over normal_smoothing_px, compared
// on either side of a pixel, more than crease_angle_deg apart and meeting concavely): a part of a
// region across a crease from its largest part, of at least min_visible_area_m2, is a region of
// its own (a face the watershed flooded from a neighbour it meets at a concave edge: a can's lid
// from the box face behind it).
// With `colour_d2` (candidate_pixels' table-colour distances) and `halo_px`, rgb given: halo_px
// (one byte per pixel) marks the labelled pixels of depth-halo regions (table-coloured regions
// behind the object whose depth they carry, region_segmentation.cpp's depth_halos); they stay
// labelled (the split and the merges see them as before), the caller builds objects without them.
std::vector<int> segment_regions(
    const PointCloud& cloud_cam, const RgbImage* rgb, const std::vector<std::uint8_t>& candidate,
    const std::vector<std::uint8_t>& seedable, const std::vector<std::uint8_t>& floors,
    const GroundingOptions& options, const std::vector<std::uint8_t>& lab = {},
    const CameraModel* camera = nullptr, std::optional<int> black = std::nullopt,
    const std::vector<float>* colour_d2 = nullptr, std::vector<std::uint8_t>* halo_px = nullptr);

// n RGB pixels (3 bytes each) to CIE Lab on OpenCV's 8-bit scale, byte for byte what
// cv::cvtColor(..., cv::COLOR_RGB2Lab) gives on CV_8UC3 (test: every one of the 2^24 colours)
// without its one-time table build (~0.5 s; docs/perception.md, "Speed, session 9").
void rgb_to_lab8(const std::uint8_t* rgb, std::size_t n, std::uint8_t* lab);

// The image in CIE Lab, OpenCV's 8-bit scale (cv::COLOR_RGB2Lab, computed by rgb_to_lab8): 3 bytes
// per pixel, row-major; empty when rgb is.
std::vector<std::uint8_t> lab_image(const RgbImage& rgb);

// Squared Mahalanobis distance of every pixel's CIE Lab colour (`lab`: lab_image of a
// width_px x height_px frame) to the table's colour (mean and covariance over the table region's
// pixels, every 4th in u and v).
std::vector<float> table_colour_distance2(const std::vector<std::uint8_t>& lab, int width_px,
                                          int height_px, const std::vector<std::uint8_t>& table_px);

// Appearance of a surface (docs/perception.md, "Appearance boundaries"): the per-channel median of
// its pixels' chromaticity 100 (r, g, b) / (r + g + b + kChromaDarkOffset) (independent of the
// shading of a matte surface; the offset pulls near-black pixels, whose hue is noise, toward 0)
// and its spread, the 90th percentile of the pixels' distance to that median (0 for a uniformly
// coloured surface, large for print, labels and pictures).
// Its lightness is the median of ln(r + g + b + kChromaDarkOffset) and its lightness spread the
// 90th percentile of the pixels' |ln(...) - that median| (shading scales r + g + b, so a ratio
// of intensities is a difference of these).
inline constexpr double kChromaDarkOffset = 30.0;
// One 8-bit RGB pixel's chromaticity 100 (r, g, b) / (r + g + b + kChromaDarkOffset).
inline Eigen::Vector3d pixel_chroma(const std::uint8_t* rgb) {
  const Eigen::Vector3d c(rgb[0], rgb[1], rgb[2]);
  return 100.0 * c / (c.sum() + kChromaDarkOffset);
}
// pixel_chroma of the n pixels rgb[3 px[k] ..] into three arrays (split_colour_modes' colour
// modes; AVX2 4 pixels per step). Exposed for its test against pixel_chroma on both paths.
void pixel_chromas(const std::uint8_t* rgb, const std::uint32_t* px, std::size_t n, double* c0,
                   double* c1, double* c2);
// The share of the given pixels (v * width + u of rgb) whose pixel_chroma lies within radius of
// `chroma`, over every step-th pixel (at most kMaxChromaShareSamples evenly spaced; a share to
// within ~1 %); 0 when empty.
inline constexpr std::size_t kMaxChromaShareSamples = 4096;
double chroma_share(const RgbImage& rgb, const std::vector<std::uint32_t>& pixels,
                    const Eigen::Vector3d& chroma, double radius);
struct SurfaceColour {
  Eigen::Vector3d chroma = Eigen::Vector3d::Zero();
  double spread = 0.0;
  double lightness = 0.0, lightness_spread = 0.0;
};
// Over the given pixel indices (v * width + u) of rgb; zero chroma and spread when empty.
SurfaceColour surface_colour(const RgbImage& rgb, const std::vector<std::uint32_t>& pixels);
// For tests: the same with the pixels' chroma medians given (`chroma_median`, as LCCP's contacts
// pass a region's medians from the bleed pass when its pixels did not change): chroma is
// chroma_median and spread the 90th percentile of the pixels' distances to it.
SurfaceColour surface_colour(const RgbImage& rgb, const std::vector<std::uint32_t>& pixels,
                             const Eigen::Vector3d& chroma_median);
// Felzenszwalb-style external vs internal difference: true when two surfaces are uniformly
// different, i.e. their chromaticities differ by more than surface_colour_min_difference and
// by more than surface_colour_spread_factor x the larger of their spreads (a difference that
// neither surface's own texture explains). False when the cue is off (min difference <= 0).
bool distinct_surfaces(const SurfaceColour& a, const SurfaceColour& b,
                       const GroundingOptions& options);
// Albedo boundary (docs/perception.md, "Appearance boundaries"): a matte surface's brightness is
// its albedo times a shading that depends only on its normal and the light, so two surfaces whose
// normals are within lightness_max_normal_angle_deg of each other (normal_angle_deg) are shaded
// alike and a brightness ratio between them is a ratio of albedos. True when their lightnesses
// differ by more than lightness_min_log_ratio and by more than surface_colour_spread_factor x the
// larger lightness spread (as distinct_surfaces: a difference neither surface's own texture
// explains): a white plate against a black scale, whose chromaticities are both neutral. False
// when the cue is off (lightness_min_log_ratio <= 0).
bool distinct_lightness(const SurfaceColour& a, const SurfaceColour& b, double normal_angle_deg,
                        const GroundingOptions& options);

// Colour bleed across a watershed boundary (docs/perception.md, "Colour bleed"): a region whose
// seed floods past a dark or blurred colour boundary holds a band of its neighbour's pixels (the
// banana's shaded underside in the plate's shadow region, a marker's cap in the mug's inside),
// and that band's spread then explains the neighbour's colour for distinct_surfaces. `label`:
// one region id (0 .. n_regions - 1, -1 none) per crop pixel (y * crop.cw + x), pixels of rgb
// at crop.full(x, y). A band of region r for region n is the pixels of r 4-connected to n through
// pixels of r whose chromaticity is nearer n's median than r's (medians as surface_colour). The
// band moves to n when, without it, r is distinct_surfaces from n with it (the boundary is a true
// colour boundary); otherwise nothing moves (a textured or printed region keeps its own pixels,
// a pair of alike colours is never touched). One pass; returns the number of pixels moved. Does
// nothing without rgb or with the appearance cue off (surface_colour_min_difference <= 0).
// `labelled_px` (optional): crop pixels (x, y), row-major, that hold every label
// (segment_regions' candidates' list): walked instead of the crop (speed; the same pixels in the
// same order).
std::size_t reassign_bleed_pixels(const RgbImage& rgb, const CandidateCrop& crop, int n_regions,
                                  const GroundingOptions& options, std::vector<int>& label,
                                  const std::vector<cv::Point_<int>>* labelled_px = nullptr);
// reassign_bleed_pixels' seeds: each pixel j of a region r (`labelled_px`'s crop pixels (x, y),
// row-major, or every pixel of the cw x ch crop when null; `label` one per crop pixel, -1: none)
// 4-adjacent to a pixel of another region n (right, left, below, above: the first) for which
// fits(j, r, n): to[j] = n (to: one per crop pixel, -1 elsewhere). Returns the seeds in order.
// Exposed for its test against the seed loop that tested every pixel's four neighbours.
std::vector<int> bleed_seeds(const std::vector<int>& label, int cw, int ch,
                             const std::vector<cv::Point_<int>>* labelled_px,
                             const std::function<bool(int, int, int)>& fits, std::vector<int>& to);
// Pixels a watershed region took across a depth step (segment_regions, after the watershed;
// docs/perception.md, "Centres of partly seen objects", session 8). OpenCV's watershed fixes a
// pixel's flooding priority when it first enters the queue and labels it from its neighbours when
// it leaves, so a region can flood past a depth step into a surface that its own seed has not
// reached yet (a cup's rim band seen against the plate behind it; the mug behind a can). `label`:
// one region id (0 .. n_regions - 1, -1 none) per crop pixel (y * crop.cw + x), points of
// cloud_cam at crop.full(x, y); `seed_pixel[r]`: a crop pixel of region r's seed (regions without
// one keep their largest part). Each region's pixels fall into parts 8-connected without a
// depth_step; the part holding the seed pixel keeps the region. Another part of at least
// min_seed_px pixels that meets the rest of its region across a depth step (at least one such
// 8-neighbour pair: the flood crossed there; a part cut off only by pixels without a label stays)
// goes
//  - to the other region it shares the most step-free 8-neighbour pairs with: it continues that
//    surface;
//  - when it meets no other region without a step, to a region of its own (numbered from
//    n_regions on in order of first pixel; n_regions is updated) if it has at least
//    min_cluster_px pixels (a smaller one would be a fragment, dropped, where in its region it
//    is kept); else it stays.
// A smaller part is most often mixed pixels of a blurred or noisy boundary, which lie between the
// two surfaces' depths; it goes to the region it continues only when it continues it as a surface
// does (session 9: a cup's rim band of 23-32 px at 1280 x 720 in the plate's region 9 cm behind):
// every pair across the step to its own region is a step of at least twice depth_step's
// threshold (no pixel between the two depths), it shares at least min_contact_pairs step-free
// pairs with that region (touch_in_3d's count; a stray pixel pair is no contact), and more than
// it has across the step. Otherwise it stays.
// One pass; returns the number of pixels moved.
std::size_t reassign_across_depth_steps(const PointCloud& cloud_cam, const CandidateCrop& crop,
                                        const GroundingOptions& options,
                                        const std::vector<int>& seed_pixel, int& n_regions,
                                        std::vector<int>& label);
// segment_regions' crease normals (region_segmentation.cpp's window_normals) over `crop` of
// `cloud_cam`: one column per crop pixel (row-major), NaN where none; `cand` an image mask.
// Exposed for its test against the cv::boxFilter form it replaced.
Eigen::Matrix3Xf crop_window_normals(const PointCloud& cloud_cam, const CandidateCrop& crop,
                                     const GroundingOptions& options,
                                     const std::vector<std::uint8_t>& cand, int half_px);
// segment_regions' concave creases (region_segmentation.cpp's mark_concave_creases) on `crop` of
// `cloud_cam`: each candidate pixel of `cand_px` (crop pixels (x, y), row-major) whose `normals`
// (one column per crop pixel) offset_px before and after it, in u and in v, differ by more than
// angle_deg and meet concavely set to -1 in `open` (one per crop pixel). Exposed for its test
// against the per-pair loop with four bounds tests it replaced.
void concave_crease_marks(const PointCloud& cloud_cam, const CandidateCrop& crop,
                          const std::vector<cv::Point_<int>>& cand_px,
                          const Eigen::Matrix3Xf& normals, double angle_deg, int offset_px,
                          std::vector<int>& open);
// unseeded_pieces' depth-only pieces of crop pixels `px` (row-major, inside `crop`): the piece of
// each, numbered by first pixel, as segment_candidates' (neither colour nor normal cut on).
// Exposed for its test against segment_candidates.
std::vector<int> sparse_depth_pieces(const PointCloud& cloud_cam, const CandidateCrop& crop,
                                     const GroundingOptions& options,
                                     const std::vector<cv::Point_<int>>& px, int& n_pieces);
// reassign_across_depth_steps' parts of `label` (one per crop pixel, -1: none; regions 0 ..
// n_regions - 1): 8-connected, one region, no depth_step between neighbours (region_segmentation.
// cpp's RegionSurfaces, on runs), numbered by first pixel: each crop pixel's part (-1: none), each
// part's pixel count and region. Exposed for its test against an 8-neighbour flood.
void region_parts(const PointCloud& cloud_cam, const CandidateCrop& crop,
                  const GroundingOptions& options, const std::vector<int>& label, int n_regions,
                  std::vector<int>& part, std::vector<int>& size, std::vector<int>& region);
// segment_regions' cut at concave creases (region_segmentation.cpp's split_at_creases) on `crop`
// of `cloud_cam`: `open` is `label` (regions 0 .. n_regions - 1, -1: none) with -1 on the crease
// pixels; each region's 8-connected parts of its open pixels, the largest keeping the region and
// every other of at least min_visible_area_m2 (sum of z^2 / fx_fy_px2, in flood order from its
// first pixel) relabelled in `label` from n_regions on. `labelled_px`: the crop pixels (x, y),
// row-major, that hold every label. Returns the new number of regions. Exposed for its test
// against the flood over every part it replaced.
int split_at_crease_marks(const PointCloud& cloud_cam, const CandidateCrop& crop,
                          const GroundingOptions& options, double fx_fy_px2,
                          const std::vector<cv::Point_<int>>& labelled_px,
                          const std::vector<int>& open, int n_regions, std::vector<int>& label);
// segment_regions' candidates' list: the crop pixels (x, y) of `crop` where `candidate` (an image
// mask) is set, row-major; z_min becomes the least of it and their depth readings, taken in that
// order as z < z_min ? z : z_min (no NaN reading taken). Exposed for its test against the loop
// over every crop pixel (16 mask bytes per SSE2 step).
std::vector<cv::Point_<int>> list_candidates(const PointCloud& cloud_cam, const CandidateCrop& crop,
                                             const std::vector<std::uint8_t>& candidate,
                                             double& z_min);
// segment_regions' depth-halo flags (region_segmentation.cpp's depth_halos), one per region of
// `label` (one per crop pixel, -1: none; regions 0 .. n_regions - 1) on `crop` of `cloud_cam`, its
// candidates `cand_px` (crop pixels (x, y), row-major, holding every label) and the frame's
// colour_d2. Exposed for its test against the pass over every candidate per growth step it
// replaced.
std::vector<std::uint8_t> depth_halo_regions(const PointCloud& cloud_cam, const CandidateCrop& crop,
                                             const GroundingOptions& options,
                                             const std::vector<cv::Point_<int>>& cand_px,
                                             const std::vector<int>& label, int n_regions,
                                             const std::vector<float>& colour_d2);
// The watershed image's depth channel (segment_regions): for each of n readings z[3 k] (a point
// cloud's z, three doubles apart), cv::saturate_cast<uint8>((z - z_min) / step_m), 255 where z is
// not finite. Exposed for its test against that rule on both paths (AVX2 8 readings per step).
void depth_codes(const double* z, std::size_t n, double z_min, double step_m, std::uint8_t* code);
// For tests: seen_beyond's rounding of a projected coordinate (lround_small, clusters.cpp; its
// AVX2 lanes, 4 values per step, where cpu::use_avx2()) on each of the n values x[k]: ok[k] = 1
// and out[k] = std::lround(x[k]) where |x[k]| < 2^52, else ok[k] = 0 and out[k] = 0 (larger
// values, infinities and NaN lie outside any image).
void round_to_pixel(const double* x, std::size_t n, long* out, std::uint8_t* ok);
// The watershed image's pixels (segment_regions): for each of n pixels, L and (a + b) / 2 of its
// CIE Lab bytes lab[3 k ..] and its depth code code[k], into out[3 k ..]. Exposed for its test
// against that rule on both paths (AVX2 16 pixels per step).
void watershed_pixels(const std::uint8_t* lab, const std::uint8_t* code, std::size_t n,
                      std::uint8_t* out);
// Each pixel's nearest zero pixel of the w x h byte mask `src` (row-major; zero or not), as
// cv::distanceTransform(src, dist, labels, DIST_L2, DIST_MASK_5, DIST_LABEL_PIXEL) picks it: its
// index y w + x (-1 where there is no zero pixel). OpenCV's two chamfer passes, compare for
// compare (depth_halos' nearest object pixels); images with w + h over ~8192 px, where its
// fixed-point distances would not fit, through cv::distanceTransform itself. Exposed for its test
// against cv::distanceTransform.
std::vector<int> nearest_zero_pixels(const std::vector<std::uint8_t>& src, int w, int h);
// Regions that touch, as segment_regions' region graph counts it (docs/perception.md, "Centres
// of partly seen objects", session 13): for each pair a < b of regions (`label` as in
// reassign_across_depth_steps), (pairs, step_free): the pixel pairs seed_edge_gap_px apart in u
// or in v with one pixel in each, and how many of them have no depth_step (touch_in_3d decides).
// Only pixels on their region's surface count: its largest part 8-connected without a
// depth_step. A part its flood took across a step (mixed pixels, or pixels of the surface behind
// that reassign_across_depth_steps left where they were, under min_seed_px) is not where the
// region is, so its step-free pairs with the surface it lies on are no contact of the two
// (mixed15-oblique-09: 4 px of box_1's face in box_2's face region made their corner contact 10
// of 20 step-free, enough for LCCP to join the two boxes; without them 8 of 18).
using RegionContacts = std::map<std::pair<int, int>, std::pair<int, int>>;
RegionContacts region_contacts(const PointCloud& cloud_cam, const CandidateCrop& crop,
                               const GroundingOptions& options, const std::vector<int>& label);
// Equal-width bins from lo, `scale` bins per unit (rank_range, BinnedValues): the bin of v is
// (v - lo) * scale truncated and clamped to 0 .. bins - 1, monotone in v, so every value of a
// bin is below every value of a later bin. One bin when scale is 0.
struct ValueBins {
  double lo = 0.0, scale = 0.0;
  int bins = 1;
  ValueBins() = default;
  // `bins` bins from min to max (one when they are equal).
  ValueBins(double min, double max, int bins);
  int of(double v) const {
    return static_cast<int>(std::min(std::max(0.0, (v - lo) * scale), bins - 1.0));
  }
};
// Elements first .. last (0-based, first <= last < values.size()) of `values` in ascending
// order, the values std::sort would put there, into `out` (resized). Large sets are counted into
// ValueBins between their min and max and only the bins that hold ranks first .. last are sorted
// (std::nth_element, std::sort): a selection in a few passes instead of nth_element's partitions.
void rank_range(const std::vector<double>& values, std::size_t first, std::size_t last,
                std::vector<double>& out);
// Element k of `values` in ascending order (rank_range of k .. k; scratch: its buffer).
double rank_value(const std::vector<double>& values, std::size_t k, std::vector<double>& scratch);

// reassign_bleed_pixels' band medians (docs/perception.md, "Colour bleed"): one channel's
// median (element m / 2 of the m values in ascending order, as surface_colour's) of a region
// without a band of its pixels, or of a region with a band of another's, from the region's values
// grouped by ValueBins (about 8 a bin): the bin counts less or plus the band's give the bin that
// holds the median, and only that bin's values are sorted.
struct BinnedValues {
  ValueBins bins;
  std::vector<std::uint32_t> start;  // bin b holds values[start[b] .. start[b + 1])
  std::vector<double> values;        // grouped by bin
};
BinnedValues binned_values(const std::vector<double>& values);
// Buffers of the two queries.
struct BinScratch {
  std::vector<std::uint32_t> count;
  std::vector<double> b;
};
// Exactly element (n - k) / 2 of the n values without `removed` (k of them, any order, k < n);
// with none removed, the median of the n values. Both queries select within w's bin in place
// (speed: no copy of the bin), so they reorder the values inside that bin, never across bins:
// w holds the same multiset per bin, and later queries give the same answers.
double median_without(BinnedValues& w, const std::vector<double>& removed, BinScratch& scratch);
// Exactly element (n + k) / 2 of the n values with `added` (k values from anywhere, any order).
double median_with(BinnedValues& w, const std::vector<double>& added, BinScratch& scratch);

// PCL statistical outlier removal; returns the indices (into the columns of points) kept.
std::vector<int> statistical_inliers(const Eigen::Matrix3Xd& points, int k, double stddev);
// The same statistic on the organized grid: each point's neighbours are the object's pixels
// among its 8 image neighbours (instead of a k-d tree's k nearest); a point with none is an
// outlier; kept when its mean neighbour distance <= mean + stddev * sigma over the object.
// `pixels` ascending, points in camera or world frame (distances are frame-independent).
std::vector<int> grid_statistical_inliers(const PointCloud& cloud,
                                          const std::vector<std::uint32_t>& pixels, double stddev);

// Convex hull of 2-D points (columns), approximated by their support points in kHullDirections
// (64) directions:
// counter-clockwise vertices, an inner approximation within r (1 - cos(pi / 64)) = 0.0012 r of
// the exact hull (0.05 mm at r = 4 cm), in O(64 n) instead of a sort of all points.
inline constexpr int kHullDirections = 64;
std::vector<Eigen::Vector2d> approximate_hull(const Eigen::Matrix2Xd& points);

// ---- The stages of the geometric path (clusters.cpp), in the order ground_objects runs them ----

// 1. Valid pixels: 1 where the organized cloud has a finite point (depth in range).
std::vector<std::uint8_t> valid_pixels(const PointCloud& cloud_cam);

// 2. Candidate pixels: valid, not table (unless a thin off-table-colour object lies there),
// between min_height_m (thin_min_height_m for pixels not of the table's colour, watershed-lccp
// only) and max_object_size_m above the plane, standing on the table (CameraPlane::supports).
// `seedable` (watershed-lccp): candidates that may seed a region (tall enough or not
// table-coloured).
struct CandidatePixels {
  std::vector<std::uint8_t> candidate;
  std::vector<std::uint8_t> seedable;
  std::vector<std::uint8_t> lab;  // lab_image of the frame (watershed-lccp with RGB), else empty
  // table_colour_distance2 of the frame (watershed-lccp with RGB), else empty
  std::vector<float> colour_d2;
};
CandidatePixels candidate_pixels(const Scene& scene, const PointCloud& cloud_cam,
                                 const std::vector<std::uint8_t>& valid, const CameraPlane& plane,
                                 double min_height_m, const GroundingOptions& options);
// candidate_pixels' per-pixel rules on one image row (declared here for the tests): a pixel is
// classified when it is valid and not of the table region or not of the table's colour
// (colour_d2 above colour_d2_min; never without colour); its height h above the local table is
// its height above the plane (n_cam . p + d_m) less the local table offset
// (ground[ground_column[u]]). Its level bits say h >= min_height_m (kAbove), h > max_height_m
// (kTooHigh), h >= seed_min_height_m (kSeedHigh); its thin kind (thin_object_pixels' first
// classification, off the table's colour only) h >= core_m (kCore), else flank_m > 0, h >= flank_m
// and in the table region (kFlank).
struct CandidateRowRule {
  static constexpr std::uint8_t kValid = 1, kAbove = 2, kTooHigh = 4, kSeedHigh = 8, kFlank = 16,
                                kCore = 32;
  static constexpr std::uint8_t kLevelBits = kValid | kAbove | kTooHigh | kSeedHigh;
  Eigen::Vector3d n_cam = Eigen::Vector3d::Zero();
  double d_m = 0.0;
  double min_height_m = 0.0, max_height_m = 0.0, seed_min_height_m = 0.0;
  double core_m = 0.0, flank_m = 0.0;
  float colour_d2_min = 0.0f;  // the largest float not above table_colour_sigmas^2
};
struct CandidateRow {
  const double* points = nullptr;  // the row's width_px points, (x, y, z) each
  const std::uint8_t* valid = nullptr;
  const std::uint8_t* table = nullptr;
  const float* colour_d2 = nullptr;  // nullptr: no colour
  const float* ground = nullptr;
  const int* ground_column = nullptr;
  int width_px = 0;
};
// work[u]: 0 for a pixel that candidate_pixels does nothing with (not classified; or neither a
// thin core nor flank and not to keep: in the table region and not a core, below min_height_m and
// not a core, or too high), else its level bits (kValid set) and kind bits; h_plane[u] its height
// above the plane for those pixels (other entries unspecified). 4 pixels per AVX2 step where the
// CPU has it.
void candidate_row(const CandidateRowRule& rule, const CandidateRow& row, std::uint8_t* work,
                   double* h_plane);

// 2a. Thin objects lying flat (watershed-lccp with colour; part of candidate_pixels): pixels not
// of the table's colour (squared Mahalanobis distance colour_d2 above table_colour_sigmas^2)
// whose height above the local table (height_m, per pixel) is at least max(thin_min_height_m,
// 2 x noise_m) are cores; such pixels of the table region (table_px: a lying object's flanks are
// within the table's inlier band) at least thin_flank_noise_factor x noise_m high are flanks,
// kept when 8-connected through flanks to a core within thin_flank_px steps (hysteresis, as
// Canny's: a marker's depth is blurred into a ridge whose flanks are a few millimetres high, while
// a stain or a print on the table has no core). Returns 1 per thin-object pixel.
std::vector<std::uint8_t> thin_object_pixels(const std::vector<double>& height_m,
                                             const std::vector<std::uint8_t>& valid,
                                             const std::vector<std::uint8_t>& table_px,
                                             const std::vector<float>& colour_d2, int width_px,
                                             double noise_m, const GroundingOptions& options);

// 2b. Enclosed floors (after the candidates, before the split): the inner floor of a hollow
// object (a bowl's, a mug's, a cup's) lies within a few millimetres of the table, below the height
// threshold, and its wall encloses it in the image. Returns 1 for the valid pixels in the floor's
// height range [-plane_distance_m, min_height_m) of every 4-connected set of non-candidate pixels
// enclosed by the candidates (outside_of with closing_px = link_radius_px: dropouts on the rim,
// and table-region pixels leaking in through them, do not open it) whose in-range heights have a
// median at least floor_min_height_factor x the table noise (the table seen through a handle or
// between objects is at the table's height). The watershed does not use floors as its background
// marker (from which they flooded the inner wall: 30-40 % of a top-viewed cup left unlabelled).
std::vector<std::uint8_t> enclosed_floors(const std::vector<std::uint8_t>& candidate,
                                          const PointCloud& cloud_cam,
                                          const std::vector<std::uint8_t>& valid,
                                          const CameraPlane& plane, double min_height_m,
                                          const GroundingOptions& options);

// The support plane's in-plane basis (e1, e2) and the camera's focal lengths: heights, footprints
// (points projected on the plane, metres) and visible areas of single pixels.
struct TableGeometry {
  TableGeometry(const PointCloud& cloud_cam, const CameraPlane& plane, const CameraModel& camera);
  const PointCloud& cloud_cam;
  Eigen::Vector3d n_cam, e1, e2;
  double d_m = 0.0, fx_px = 1.0, fy_px = 1.0, cx_px = 0.0, cy_px = 0.0;
  double height_m(std::uint32_t px) const;
  Eigen::Vector2d on_table(std::uint32_t px) const;
  // Where pixel px's line of sight meets the plane, in on_table's coordinates: the foot of a point
  // lying on the table whatever its depth reading (a stereo camera's depth error moves a point
  // along its ray, and its foot by as much, ~cot(elevation) x the error; this foot has none).
  // Behind the camera or at infinity for a ray that does not meet the plane in front of it.
  Eigen::Vector2d ray_on_table(std::uint32_t px) const;
  double area_m2(std::uint32_t px) const;  // fronto-parallel area (z/fx)(z/fy)
  // True when the camera sees past the point at `xy` on the table, height_m above it: the pixel
  // it projects to has a point more than tolerance_m farther away (that point is free space).
  // False when it is hidden (something in front), out of the image or without depth.
  bool seen_beyond(const Eigen::Vector2d& xy, double height_m, double tolerance_m) const;
};
// The heights above the table (TableGeometry::height_m) of the n pixels px, into out: 4 pixels per
// AVX2 step where the CPU has it, the same operations per lane (speed: top_quantile_m's and the
// support tests' height lists). Exposed for its test (both paths against height_m).
void heights_of(const TableGeometry& table, const std::uint32_t* px, std::size_t n, double* out);

// 2d. Objects lying flat that the depth does not show (watershed-lccp with colour; part of
// candidate_pixels, after the height rules): the sensor reads the table through a black marker
// (table_e: 1.5 mm above the local table where its noise is 3.1 mm), so only its colour shows it.
// Returns 1 for the pixels of every 8-connected component of valid table-region pixels
// (table_px), not candidates, not of the table's colour (colour_d2 above table_colour_sigmas^2)
// that is a bar lying alone: no candidate within link_radius_px of it (the fringes, shadows and
// blurred bases of objects adjoin their object) but those of 8-connected candidate pieces under
// min_cluster_px (specks the depth noise lifts over the height threshold, beside the bar or on
// it: no segment, so no object it adjoins), its footprint's minimum-area rectangle on the
// table (where its pixels' lines of sight meet the plane, TableGeometry::ray_on_table: they are
// table region, and their depth noise would widen the rectangle by its extremes) at least
// min_object_width_m wide, at most max_object_size_m long and at least
// flat_bar_min_aspect times as long as wide, and the component filling at least
// flat_bar_min_fill of its minimum-area rectangle in the image (one solid bar, not a scatter of
// print or grain). Components under min_cluster_px are not considered. All 0 when
// flat_bar_min_aspect <= 0 (off) or colour_d2 is empty.
std::vector<std::uint8_t> flat_colour_bars(const std::vector<std::uint8_t>& candidate,
                                           const std::vector<std::uint8_t>& valid,
                                           const std::vector<std::uint8_t>& table_px,
                                           const std::vector<float>& colour_d2,
                                           const TableGeometry& table,
                                           const GroundingOptions& options);

// 2c. Fill (after the split): each 4-connected piece of unlabelled floor pixels joins the label
// that holds at least floor_enclosing_fraction of its labelled 4-neighbours (the wall around it;
// a floor between two objects' walls stays unlabelled); only its pixels whose points lie inside
// that wall's footprint (hull on the table) do: a hollow object's inside is within its outline.
void fill_enclosed_floors(std::vector<int>& labels, const std::vector<std::uint8_t>& floors,
                          const TableGeometry& table, const GroundingOptions& options);

// 2b'. Colour modes (watershed-lccp with colour; after the split, before the floor fill;
// colour_modes.cpp, docs/perception.md "Real captures", session 8): each segment of at least
// twice min_visible_area_m2 whose pixels' chromaticities (pixel_chroma) fall in colours (OpenCV
// k-means, 4 clusters fitted to at most 4096 evenly spaced pixels, started from their principal
// chromaticity axis cut in equal ranges; every pixel to its nearest centre), of which two or more
// have a largest 8-connected piece holding colour_mode_coherence of the colour's pixels and at
// least min_visible_area_m2 (a part), is cut when two parts are apart: the per-channel medians of
// their cores (the piece eroded by one pixel, 3 x 3) more than surface_colour_min_difference
// apart, Ashman's D along the line through them (sqrt(2) d / sqrt(sa^2 + sb^2), s = 1.4826 x the
// median absolute deviation of the core's chromaticities projected on it) above
// colour_mode_min_separation, and neither with more than colour_mode_max_overlap of its feet
// (on_table, at most 200 pixels sampled) inside or within merge_gap_m of the other's footprint
// hull (cluster_of; the tolerance: an oblique wall's feet lie on its top's outline, session 9);
// parts not apart are one object (union over pairs). The cut is OpenCV's watershed on the colour
// image in the segment's box (plus a pixel) from each object's parts' cores, the pixels outside the
// segment a background marker; segment pixels on a dam or taken by the background go to the
// object of the part of nearest median; every 8-connected piece of an object but its largest goes
// to the object it shares most 4-neighbour pairs with (a strip of one object's outline flooded
// from the other's marker). The object of most pixels keeps the segment's label, the
// others get new labels after the largest one. `labels`: one per image pixel (-1 none). Returns
// the number of segments cut; nothing without rgb, without colour_mode_split (on by default),
// with colour_mode_coherence <= 0 or with the appearance cue off (surface_colour_min_difference
// <= 0).
// `cut_from` (when given; whatever it held before): per label (the labels' largest + 1 after the
// cut, also when nothing is cut), the segment a cut made it from (the segment's own label and the
// new ones), -1 for labels not cut; make_clusters carries it to PixelCluster::colour_cuts.
// `black`: rgb's black_level when the caller has it (segment_regions reads it too); nullopt:
// computed here.
int split_colour_modes(std::vector<int>& labels, const RgbImage& rgb, const TableGeometry& table,
                       const GroundingOptions& options, std::vector<int>* cut_from = nullptr,
                       std::optional<int> black = std::nullopt);
// split_colour_modes' last step on one cut segment: `object` per pixel of `px` (the segment's
// pixels in a width_px x height_px image; objects 0 .. n_objects - 1). Every 8-connected piece of
// an object but its largest goes to the object it shares most 4-neighbour pixel pairs with (pairs
// within the segment; a piece touching no other object stays), objects in order, each object's
// pieces in order of their first pixel (row-major in the segment's box). Throws
// std::invalid_argument (naming the field and value) unless `object` holds one entry per pixel,
// each in 0 .. n_objects - 1, every pixel lies in the image and `px` is strictly ascending (each
// pixel once: piece sizes are counted over px); an empty `px` returns at once.
void keep_objects_connected(std::vector<int>& object, int n_objects,
                            const std::vector<std::uint32_t>& px, int width_px, int height_px);

// One object of a colour-mode cut (split_colour_modes): the segment that was cut and the label the
// object has after the cut (the segment's own label for the object that kept it).
struct ColourCutObject {
  int segment = -1, label = -1;
  bool operator<(const ColourCutObject& o) const {
    return segment != o.segment ? segment < o.segment : label < o.label;
  }
  bool operator==(const ColourCutObject& o) const {
    return segment == o.segment && label == o.label;
  }
};

// cv::kmeans on 3-D float points with cv::KMEANS_USE_INITIAL_LABELS, one attempt and the
// criteria COUNT + EPS (max_iterations, epsilon), operation for operation in the same float and
// double arithmetic and order as OpenCV 4.6 (modules/core/src/kmeans.cpp: centres as the float
// sums of their points in point order times 1.f / count, an empty cluster taking the point of the
// largest one farthest from its centre, the shift test on the squared largest centre move, the
// last centres from the last assignment; hal::normL2Sqr_'s float sum for 3 dimensions), so its
// labels and centres are bit for bit OpenCV's (test: SpeedHelpers.KmeansFromLabelsIsCvKmeans),
// without the per-point distance calls and the thread dispatch of every iteration (a third of
// the instructions on the real frames; docs/perception.md, "Speed, session 10:
// split_colour_modes"). `labels`: one per point in 0 .. k - 1 on entry, the final assignment on
// return. Returns the k centres. Needs finite points, at least k of them (cv::kmeans: k points);
// throws std::invalid_argument naming k, the number of points or the offending index otherwise.
std::vector<std::array<float, 3>> kmeans_from_labels(
    const std::vector<std::array<float, 3>>& points, int k, std::vector<int>& labels,
    int max_iterations, double epsilon);

// A segment with what the merge and filter stages need: pixels (ascending), image box (u_min,
// v_min, u_max, v_max), top height above the table, visible area, footprint hull on the table and
// its box (e1_min, e2_min, e1_max, e2_max).
struct PixelCluster {
  std::vector<std::uint32_t> pixels;
  Eigen::Vector4d box_px = Eigen::Vector4d::Zero();
  double top_m = 0.0, area_m2 = 0.0;
  std::vector<Eigen::Vector2d> footprint;
  Eigen::Vector4d footprint_box = Eigen::Vector4d::Zero();
  // Mean CIE Lab colour (OpenCV 8-bit scale) of its pixels and its surface colour; absent
  // without RGB (set_colours).
  std::optional<Eigen::Vector3d> lab;
  std::optional<SurfaceColour> surface;
  // Height above the table of the surface it stands on: 0 on the table, the top of the object
  // under it when stacked (support_heights).
  double base_m = 0.0;
  // The cluster it stands on (index in the same vector) when base_m is that one's top; -1 on the
  // table or nested in a hollow one (support_heights).
  int support = -1;
  // The objects of split_colour_modes cuts whose pixels it holds (make_clusters: one per cut
  // label; join_clusters and absorb_fragments: the union of both clusters' or the fragment's),
  // sorted, each once; empty: none. Two objects of one cut are different objects by their colours;
  // merge_pieces and join_attached_parts do not join two clusters holding them
  // (apart_by_colour_cut), also after either absorbed a piece of a cut (session 10: one segment per
  // cluster until then).
  std::vector<ColourCutObject> colour_cuts;
};
// Whether some cut parted a and b: a holds one object of a cut segment and b another object of
// the same segment.
inline bool apart_by_colour_cut(const std::vector<ColourCutObject>& a,
                                const std::vector<ColourCutObject>& b) {
  for (const ColourCutObject& x : a)
    for (const ColourCutObject& y : b)
      if (x.segment == y.segment && x.label != y.label) return true;
  return false;
}
inline bool apart_by_colour_cut(const PixelCluster& a, const PixelCluster& b) {
  return apart_by_colour_cut(a.colour_cuts, b.colour_cuts);
}
// a's cut objects plus b's (sorted, each once).
std::vector<ColourCutObject> union_of_cuts(const std::vector<ColourCutObject>& a,
                                           const std::vector<ColourCutObject>& b);

// 3. Clusters: the segmentation's labels grouped (label order); groups under min_cluster_px are
// returned as fragments instead.
struct ClusterSet {
  std::vector<PixelCluster> clusters;
  std::vector<std::vector<std::uint32_t>> fragments;
  // Per fragment (same order), the cut objects it holds, as PixelCluster::colour_cuts (a fragment
  // of a cut label l: (colour_cut[l], l)); empty: none. rejoin_crossed_fragments carries them.
  std::vector<std::vector<ColourCutObject>> fragment_cuts;
};
// `colour_cut`: per label, the segment split_colour_modes cut it from (its cut_from; none: no
// cut): a cluster (a fragment) of a cut label l holds the cut object (colour_cut[l], l) in its
// colour_cuts (ClusterSet::fragment_cuts).
ClusterSet make_clusters(const std::vector<int>& labels, const TableGeometry& table,
                         int min_cluster_px, const std::vector<int>* colour_cut = nullptr);
// One cluster of the given pixels (ascending): box, top, area and footprint hull.
PixelCluster cluster_of(const std::vector<std::uint32_t>& pixels, const TableGeometry& table);

// 3b. Colours: each cluster's mean CIE Lab colour and surface colour (for the merge's cues).
// `surfaces`: the surface colours (surface_colour; the watershed-lccp path's cue); `mean_lab`:
// the mean Lab colours (the merge's colour cue, merge_colour_distance > 0; a per-cluster Lab
// conversion, skipped when the cue is off).
void set_colours(std::vector<PixelCluster>& clusters, const RgbImage& rgb, bool surfaces,
                 bool mean_lab);

// 4. Merge: pieces of one object join a larger cluster (largest first) when stacked (at least
// merge_footprint_fraction of the piece projects inside the larger one's footprint) or broken
// (the smaller of the two image boxes at least half inside the other, and within merge_gap_m in
// 3-D). With colours
// (set_colours), a stacked piece whose mean colour differs from the larger one's by more than
// merge_colour_distance is a different object standing on it (a box on a scale) and stays apart;
// with surface colours (watershed-lccp), a piece that is distinct_surfaces from the larger one
// joins it by neither rule (a uniformly coloured box on a uniformly coloured scale, a marker in a
// mug). A broken piece must also have a colour the larger one has: its median chromaticity within
// the larger one's spread (at least surface_colour_min_difference) of the larger one's median (a
// marker lying against a container is not a piece of it). With `rgb` and surface colours, a piece
// joins by neither rule unless its colour is one that at least kMinColourShare of the larger
// one's pixels have (chroma_share within surface_colour_min_difference of the piece's median): a
// green box on a black scale whose print and a banana beside it widen its spread past the box's
// colour. A piece that is the larger one's support (is_support_of: a scale under a box) joins it
// by neither rule, nor does a piece that holds an object of a split_colour_modes cut whose other
// object the larger one holds (apart_by_colour_cut; also a piece either absorbed earlier). The
// merged cluster keeps the larger one's colours. Merged-away clusters
// are left empty (pixels cleared).
// kMinColourShare: the share of a surface's pixels that its spread (90th percentile) leaves out.
inline constexpr double kMinColourShare = 0.1;
// kFootSamples: the stacked rule tests at most this many of a piece's pixels (evenly spaced) for
// their feet inside the base's footprint hull; split_colour_modes' feet test of two parts as many.
inline constexpr std::size_t kFootSamples = 200;
void merge_pieces(std::vector<PixelCluster>& clusters, const TableGeometry& table,
                  const GroundingOptions& options, const RgbImage* rgb = nullptr);

// 4'. Support (merge_pieces; docs/perception.md, "Stacked objects in the merge"): true when
// `upper` stands on `lower`'s top, i.e. lower is the object under it, not a piece of it:
//  - lower is lower (top_m) and upper is over it: upper's footprint centroid (the mean of its
//    points on the table) lies inside lower's footprint (an object rests on a support that holds
//    its centre of mass; support_heights' test);
//  - they touch at lower's top: the median height h of lower's pixels within 2 px of upper's in
//    the image is at least stacked_top_fraction of lower's top (99th height percentile);
//  - upper stands on h: its 5th height percentile at least h - min_height_m, and it is an object
//    above that surface by the candidates' rule, its median height at least h + min_height_m
//    (not more of the same level surface);
//  - the surface there is one to stand on: at at least half of those contact pixels, lower's own
//    surface (PCA normal of its points within 3 px) is tilted at most kMaxSupportTiltRad from the
//    table's normal (a cut across one object's wall or a banana's flank is steep there);
//  - lower is not upper's inside: seen_through_rim(lower, upper, upper's top, min_height_m) below
//    hollow_inside_fraction (a bowl's or a mug's floor is level under its wall too).
// The tilt bound is the friction angle atan(0.5): household objects slide off a steeper surface.
inline constexpr double kMaxSupportTiltRad = 0.46364760900080611;  // atan(0.5)
bool is_support_of(const PixelCluster& lower, const PixelCluster& upper, const TableGeometry& table,
                   const GroundingOptions& options);

// Whether the PCA normal of a window's points (m.normal(), an eigen-solve) is tilted at most
// kMaxSupportTiltRad from table.n_cam, decided from bounds on the window's covariance without the
// solve; nullopt when the bounds are not clear of the threshold (the solve decides then). The
// level test of is_support_of and stands_on_level_of (speed; clusters.cpp says why it gives the
// solve's answer).
std::optional<bool> level_by_bounds(const PointMoments& m, const TableGeometry& table);

// The smallest distance between the points of every sa-th pixel of `a` and every sb-th of `b`:
// the minimum of the same squared norms as testing every pair, in fewer tests. b's points are
// sorted along one axis (the one along which the two sets' centroids lie farthest apart, x on a
// tie), and from each of a's points the scan goes outward along it until that coordinate's
// difference squared alone reaches the best so far (a pair's squared norm, a sum of non-negative
// rounded squares, is never below one of its rounded squares, so no skipped pair is below the
// minimum; the minimum of the same values depends neither on their order nor on the axis). A
// non-finite coordinate (never a cluster pixel's): every pair, as before (speed: merge_pieces'
// pairs cost 1.6 M instructions each by brute force, callgrind).
double nearest_gap_m(const PointCloud& cloud, const std::vector<std::uint32_t>& a, std::size_t sa,
                     const std::vector<std::uint32_t>& b, std::size_t sb);

// 4'''. An object standing on one level of a cluster with several (merge_pieces' veto with the
// larger cluster as `lower`; docs/perception.md, "Frames we do not have", session 11): true when
// upper is an object by itself (visible area at least min_visible_area_m2), lower is lower
// (top_m), upper's footprint centroid lies inside lower's footprint, and one of lower's levels L
// holds it: nothing of upper is seen more than min_height_m below L (5th height percentile b) and
// upper is an object above L (median at least L + min_height_m); lower's level pixels (level_at:
// PCA normal within kMaxSupportTiltRad of the table's) within min_height_m of L are seen over at
// least min_visible_area_m2; at least min_contact_pairs of lower's pixels within 2 px of upper's
// in the image lie within min_height_m of L; and lower is not upper's inside (seen_through_rim
// below hollow_inside_fraction). The levels are the modes of the level pixels' heights from the
// lowest contact height - 2 min_height_m up to upper's reach (min(b + min_height_m, median -
// min_height_m) + min_height_m; mean shift with
// the median of the heights within min_height_m, from starts min_height_m apart). is_support_of
// tests one contact height, the contact's median, against lower's top, and a cluster with two
// levels mixes them (table_e: a lid with an eraser lying on it, the robot tin standing on the lid
// beside the eraser).
bool stands_on_level_of(const PixelCluster& lower, const PixelCluster& upper,
                        const TableGeometry& table, const GroundingOptions& options);

// 4''. Support seen behind its load (merge_pieces; docs/perception.md, "Centres of partly seen
// objects", session 7): true when `upper` is seen floating over `lower`, whose top it hides, so
// lower is what it stands on: lower is an object by itself (visible area at least
// min_visible_area_m2: a part of one object under an overhang of it, such as a drill's handle
// under its body on table_a, is smaller), nothing of upper is seen below lower's top (upper's 5th
// height percentile at least lower's top quantile - min_height_m), and upper's edge hides lower: of
// lower's pixels within 2 px of upper's in the image (at least min_contact_pairs), more than half
// are farther than the nearest upper reading next to them by a depth_step. is_support_of needs
// lower's top seen at the contact, level, with upper's centre over lower's visible footprint;
// seen from above, a can under a wider can shows only its side wall below the upper's rim, a box
// under a box only the part of its top beside the upper one.
bool occluded_support_of(const PixelCluster& lower, const PixelCluster& upper,
                         const TableGeometry& table, const GroundingOptions& options);

// 4h. Hollow insides (after the merge; docs/perception.md, "Hollow insides"): a mug, cup or bowl
// seen from above comes out as two segments, the outer wall and the inside seen through the
// opening (LCCP's one normal per region makes the cavity concave against the wall, and neither
// footprint holds the other in an oblique view: the wall is the near half of the outline, the
// inside the far half). Two clusters that touch in the image (4-neighbours) and are not
// distinct_surfaces (nor, with their PCA normals within lightness_max_normal_angle_deg,
// distinct_lightness: a flat white plate and the flat black scale beside it) join when one, the
// inside, has its top (99th height percentile) at most
// min_height_m above the other's top, the rim height, and at least hollow_inside_fraction of its
// pixels are seen through the rim's opening (seen_through_rim with band min_height_m). A nested
// object sticking out of the rim (a can in a bowl, a tube in a cup) has a higher top; one of
// another colour is distinct_surfaces: neither joins. Repeated until nothing joins (a floor cut
// off as a third piece); the larger cluster keeps the merged one. 0 = off. Returns each
// cluster's top (top_quantile_m; 0 for an empty one) after the joins, for rejoin_crossed_pieces
// (empty when off).
std::vector<double> join_hollow_insides(std::vector<PixelCluster>& clusters,
                                        const TableGeometry& table,
                                        const GroundingOptions& options);

// The share of `inside`'s pixels seen through the opening of a rim at rim_m above the table. The
// rim: the readings in the two clusters' image box within band_m of rim_m, rasterised on the
// table plane (cells of twice the pixel footprint at their depth). The opening: the cells that
// are neither rim nor hidden at rim_m (TableGeometry::seen_beyond false: an object in front hides
// part of the ring) and that the rim and the hidden cells enclose (outside_of, closing 1 cell;
// the cells that closing fills are no opening). 0 unless `wall` is that rim's wall: at least half
// of its points lie on the table within 1 cm (a wall and the inner band) of the opening.
// A pixel is seen through it when it lies below the band and its line of sight crosses the
// height rim_m over the opening: a closed top (a can's, a box's) would hide it, so only the
// inside of a hollow object is seen that way.
double seen_through_rim(const PixelCluster& inside, const PixelCluster& wall, double rim_m,
                        double band_m, const TableGeometry& table);
// seen_through_rim's rim readings: the pixels of the image box [u0, u1] x [v0, v1] (inside the
// image) with a finite depth whose height n . p + d is not more than band_m from rim_m, in
// ascending order, and the sum of their depths in that order (z_sum). Exposed for its test (both
// paths against the rule per pixel).
std::vector<std::uint32_t> rim_readings(const PointCloud& cloud_cam, const Eigen::Vector3d& n,
                                        double d, int u0, int v0, int u1, int v1, double rim_m,
                                        double band_m, double& z_sum);
// seen_through_rim's hidden cells: every cell (i, j) of a gw x gh grid but its border ring whose
// centre (box(0) + (i - pad + 0.5) cell_m, box(1) + (j - pad + 0.5) cell_m) on the table is not
// seen beyond at height_m (TableGeometry::seen_beyond false with tolerance_m) is set in `blocked`
// (gw x gh, row-major; set cells stay set and are not tested). Exposed for its test (against
// seen_beyond per cell).
void block_hidden_cells(const TableGeometry& table, const Eigen::Vector4d& box, double cell_m,
                        int pad, int gw, int gh, double height_m, double tolerance_m,
                        std::vector<std::uint8_t>& blocked);

// 4a. Crossed objects: an object with another lying across it (a box under a rod) is seen as
// two parts on either side of the crossing one. Two clusters (surface colours set) that are not
// distinct_surfaces, whose tops (99th height percentiles: a few mixed pixels of a taller
// neighbour do not move a top) are within min_height_m of each other (one top surface), join when
// for a third cluster whose top is at least min_height_m above both, at least
// crossed_gap_fraction of the gap between them (of the convex hull of their two footprints, the
// part neither footprint covers; sampled on a 32 x 32 grid) is under its footprint or hidden from
// the camera at their top height (TableGeometry::seen_beyond false): the two parts and the strip
// the crossing object covers or hides would be one convex surface, and no free space seen between
// them. Two clusters apart_by_colour_cut stay apart (two objects by their colours). Repeated
// until nothing joins; the larger part keeps the merged cluster. 0 = off. Returns, per cluster, 1
// when it grew here (join_pieces_on_rejoined_tops' input). `tops`: the clusters' tops as they
// are (join_hollow_insides' return, right before; speed); computed here when null or not one per
// cluster.
std::vector<std::uint8_t> rejoin_crossed_pieces(std::vector<PixelCluster>& clusters,
                                                const TableGeometry& table,
                                                const GroundingOptions& options,
                                                const std::vector<double>* tops = nullptr);

// 4a'. Pieces on rejoined tops (right after rejoin_crossed_pieces): a smaller cluster that
// stands on a top rejoin_crossed_pieces made whole (`grown`: its return) joins it by
// merge_pieces' stacked rule and its vetoes (apart_by_colour_cut, is_support_of,
// occluded_support_of, the colour share; `rgb` for the share, none: no share test): its
// footprint lies inside that top's only now (a peg block's peg, whose foot the crossing mug
// hides, stands on neither part alone). Tops in cluster order, pieces in cluster order; a
// cluster that did not grow takes nothing here (merge_pieces saw it). Only when merge_contained.
void join_pieces_on_rejoined_tops(std::vector<PixelCluster>& clusters,
                                  const std::vector<std::uint8_t>& grown,
                                  const TableGeometry& table, const GroundingOptions& options,
                                  const RgbImage* rgb = nullptr);

// 4b. Support heights: a cluster whose footprint centroid lies inside a lower cluster's footprint,
// that touches it in the image where that cluster is flat at its top (median height of its
// pixels next to the child within stacked_top_fraction of its top) and that shows nothing more
// than min_height_m below that height (5th percentile of its heights) stands on it: base_m = that
// median height, unless the joint is hidden: that cluster's surface next to the child is not a
// level top (fewer than half of those pixels level_at) and the child's lowest reading (1st
// percentile) is more than min_height_m above that cluster's top (99th percentile); then base_m =
// the middle of the two (a can under a wider can seen from above: its wall below the upper one's
// rim). A child whose footprint centroid lies in the opening of a hollow cluster
// (inner_surface) is nested in it: base_m = the inner surface's height where it is as wide as
// the child (the child's footprint circle's farthest point from the axis, else its hull's), at
// most the child's 5th-percentile height; the table when that part of the inside is hidden.
// A child on a cluster that is not circular (InnerSurface::circular: not a cup or mug whose inside
// the child hides) also stands on it when nothing of it is seen more than
// min_height_m below that cluster's top (a box on a two-level scale whose front face touches it
// in the image: most of its neighbours are below the top): base_m = the median of the neighbour
// heights within stacked_top_fraction of the top.
void support_heights(std::vector<PixelCluster>& clusters, const TableGeometry& table,
                     const GroundingOptions& options);

// 4b''. A support's top back to it (after support_heights; docs/perception.md, "A support's top
// in its child's node"): a child standing on another cluster (support >= 0) keeps none of the
// surface it stands on. Its pixels within min_height_m of base_m (the candidates' rule: nothing
// less than that above a surface is an object on it) where that surface is one to stand on (the
// PCA normal of those pixels within 3 px tilted at most kMaxSupportTiltRad from the table's
// normal; the foot of the child's own side faces is steep) move to the support. Both clusters
// are rebuilt from their pixels (cluster_of; colours, base_m and support kept). Nothing moves
// when the child would keep no pixel.
void return_support_surfaces(std::vector<PixelCluster>& clusters, const TableGeometry& table,
                             const GroundingOptions& options);

// 4b'''. A support's top beyond its children (after return_support_surfaces; docs/perception.md,
// "A support's top in its child's node"): an object that carries others extends under them, so
// a smaller cluster that is more of its top seen past a child (a scale's corner behind the box
// on it, cut off from the rest of the scale in the image by the box) joins it: the piece stands
// on nothing itself (support < 0), is not distinct_surfaces from the support, no part of it is an
// object above the support's top (its 99th height percentile at most min_height_m above the
// support's; lower is allowed: a two-level top, a scale's body beside its platform), and at least
// crossed_gap_fraction of the gap between the two footprints (their joint hull that neither
// covers) is under the footprint of a cluster standing on the support or hidden by it at the lower
// of the two tops (rejoin_crossed_pieces' test, with the child as the crossing object).
// 0 = off (crossed_gap_fraction).
void join_support_remnants(std::vector<PixelCluster>& clusters, const TableGeometry& table,
                           const GroundingOptions& options);

// 4b'. The inside of a hollow support (support_heights): a cluster whose footprint is round
// (footprint_circle with drop_outside: a handle is not the body) and of whose pixels at least
// kMinInnerFraction are seen through its opening (the camera's ray to the point crosses the rim
// height, rim_m above the table, inside the circle less kMaxCircleResidual of its radius) at least
// min_height_m below the rim: its inner wall or floor (an outer wall's rays pass outside the rim; a
// closed top is at the rim's height). Its inner surface is a solid of revolution about the circle's
// axis whose height never decreases outward (a bowl's, a cup's, a plate's), so `profile` is the
// non-decreasing least-squares fit of the inner points' heights to their distance from the axis
// (pool-adjacent-violators): (rho, height) per pooled block, rho ascending. Empty profile: not
// hollow.
inline constexpr double kMinInnerFraction = 0.05;
// A rectangle's corners lie on a circle too, but leave two gaps of at least 90 degrees between
// them (opposite gaps are equal); a mug's handle and what stands in it leave less than this.
inline constexpr double kMaxCircularGapRad = 60.0 * kPi / 180.0;
struct InnerSurface {
  Eigen::Vector2d axis = Eigen::Vector2d::Zero();  // on the table, TableGeometry::on_table
  double radius_m = 0.0, rim_m = 0.0;
  // The footprint hull lies on a circle (RMS residual <= kMaxCircleResidual, no gap but the
  // largest wider than kMaxCircularGapRad), however much of it is seen: a solid of revolution,
  // hollow or not (its inside may be hidden by what stands in it).
  bool circular = false;
  std::vector<Eigen::Vector2d> profile;
  bool hollow() const { return !profile.empty(); }
  // The fitted height at distance rho_m from the axis: the rim beyond the opening, the last block's
  // beyond the widest inner point; nullopt nearer the axis than every inner point (the floor
  // there is hidden: only an upper bound is seen).
  std::optional<double> height_at(double rho_m) const;
};
InnerSurface inner_surface(const PixelCluster& cluster, const TableGeometry& table, double rim_m,
                           const GroundingOptions& options);

// 5'0. Unlabelled pieces (watershed-lccp, after absorb_fragments, before rejoin_crossed_fragments;
// docs/perception.md, "Centres of partly seen objects", session 14): the seedable candidates in
// no label after the split (no seed reached them and unseeded_pieces made no region of them),
// in depth-connected pieces (segment_candidates' links); each piece under min_seed_px is appended
// to set.fragments (no cut objects), in order of its first pixel. A sliver of a top seen past an
// object lying on it, one or two pixels wide between that object and the table and broken by
// dropouts, is such a piece (mixed15-oblique-09's box_1: 11 px, which give its far extent).
// Only rejoin_crossed_fragments' test may join them: absorb_fragments' (a pixel within
// fragment_link_radius_px at a depth within fragment_depth_step_m) took the mixed pixels of
// objects' edges into their neighbours (session 10, when they were regions).
void add_unlabelled_pieces(ClusterSet& set, const std::vector<int>& labels,
                           const std::vector<std::uint8_t>& candidate,
                           const std::vector<std::uint8_t>& seedable, const PointCloud& cloud_cam,
                           const GroundingOptions& options);

// 5'. Crossed fragments (after absorb_fragments; watershed-lccp with surface colours): a part of
// one top surface cut off by an object lying across it can be under min_cluster_px (a box's corner
// seen past the box stacked on it, in a top view), so rejoin_crossed_pieces, which joins clusters,
// never sees it and absorb_fragments finds no cluster next to it on its surface. Each fragment
// left joins the first cluster, in
// cluster order, that passes rejoin_crossed_pieces' test with it: not apart_by_colour_cut (the
// fragment's cut objects: ClusterSet::fragment_cuts; the cluster then holds them too), not
// distinct_surfaces, tops (99th height percentiles) within min_height_m, and a third cluster
// across the gap between them that the fragment borders in the image (a pixel of it within
// fragment_link_radius_px of one of the fragment's): the fragment is seen past that object. The
// fragment need not touch the cluster it joins (the object across lies between them in the image:
// the case the stage is for); without the border test a fragment ringed by pixels without a depth
// reading would join too, since unread pixels count as hidden in the gap test. Fragments emptied
// before (absorb_fragments) are skipped. A fragment under min_seed_px (too few pixels to be a
// seed: its top and colour are a few readings; add_unlabelled_pieces' slivers) needs positive
// evidence too (session 14): the clusters it borders are only those it is seen behind (more than
// half of its pixel pairs within the radius with that cluster nearer the camera by a
// depth_step: an occlusion edge, not a surface it continues), it has the part's colour
// (colour_of, not only not distinct_surfaces), and the part is an object by its own visible
// area (min_visible_area_m2: a smaller cluster is kept only as a bar lying on the table, a shape
// that a piece seen past an occluder breaks; mixed15-oblique-1280-11's tube lost its node).
void rejoin_crossed_fragments(ClusterSet& set, const TableGeometry& table,
                              const GroundingOptions& options, const RgbImage& rgb);

// 5. Fragments: each joins the cluster of a pixel within fragment_link_radius_px whose depth
// differs by at most fragment_depth_step_m and that no colour-mode cut parted from it (not
// apart_by_colour_cut with the fragment's cut objects, ClusterSet::fragment_cuts: a cut object
// under min_cluster_px does not go back to the object its cut parted it from; session 12), the
// first such pixel in window order (a few passes for chains); the rest stay unassigned. Only
// fragments move: two clusters are never joined here. The cluster takes the fragment's cut
// objects too (union_of_cuts, as join_clusters), so the later joins (rejoin_crossed_fragments,
// join_attached_parts) still keep it apart from another object of a cut whose piece it absorbed.
void absorb_fragments(ClusterSet& set, const TableGeometry& table, const GroundingOptions& options);

// 5a. Attached parts (after the fragments; watershed-lccp with surface colours; docs/perception.md,
// "Attached parts"): LCCP cuts an object at a concave junction between its parts (a mug's body and
// its handle, a drill's body and its handle), and no merge rule joins them (the part sticks out of
// the whole's footprint and image box). Two clusters touch in 3-D when at least min_contact_pairs
// 4-neighbour pixel pairs join them in the image and at least half of those pairs have no depth
// step (depth_jump_ratio, depth_jump_min_m). A cluster joins a larger one that it touches in 3-D,
// that is not distinct_surfaces from it and whose colour it has (its median chromaticity within
// the larger one's spread, at least surface_colour_min_difference, of the larger one's median:
// the broken-piece rule's colour test) when (a) it is under min_visible_area_m2 (too small to be
// an object alone) and touches no other cluster of its colour in 3-D (a mug's handle; one it
// touches of another colour is no whole it can belong to), or (b) at least attached_part_share of
// its outline (its pixels' 4-neighbour pairs to pixels not its own, or off the image) are step-free
// pairs to clusters it touches in 3-D: more joint than free outline (Hoffman and Singh's
// protrusion below 1), so it lies between parts, not beside them; it joins the one of longest
// step-free contact. Decided on the clusters as they come in, then applied (a chain of parts goes
// to its last larger one). Clusters without a surface colour are left alone, and no cluster
// joins one split_colour_modes cut it from (apart_by_colour_cut); nor does a chain (A joins B, B
// joins C) put two objects of one cut together: the joins are grouped in order of most step-free
// pairs (then cluster order), and one whose two groups a cut parted is not made. 0 = off.
void join_attached_parts(std::vector<PixelCluster>& clusters, const TableGeometry& table,
                         const GroundingOptions& options);

// 6. Filter: true when a cluster of this visible area, grounded as `object`, is a plausible
// object (documented size limits: minimum visible area, extents, width).
bool plausible_object(double area_m2, const GroundedObject& object,
                      const GroundingOptions& options);

// 6a. A bar lying on the table (watershed-lccp with colour; before the filter): a cluster under
// the minimum visible area is still an object when it is a thin bar of object colour lying flat
// (a marker, a pen, a tube seen obliquely: its visible area is foreshortened and a marker's cap
// of another colour may be a cluster of its own, so a 12 x 1.8 cm marker shows 9 cm^2). True when
// the median pixel is not of the table's colour (colour_d2, as candidate_pixels: above
// table_colour_sigmas^2), its pixels have flat_colour_bars' bar shape (footprint's minimum-area
// rectangle on the table at least min_object_width_m wide, at most max_object_size_m long, at
// least flat_bar_min_aspect times as long as wide; filling flat_bar_min_fill of the image
// rectangle) and it lies: its top (99th height percentile) at most that width plus min_height_m
// (the cross-section of a lying marker or tube is as high as wide; a strip of a standing object's
// face is higher). False when flat_bar_min_aspect <= 0 (off) or colour_d2 is empty.
bool lying_colour_bar(const PixelCluster& cluster, const std::vector<float>& colour_d2,
                      const TableGeometry& table, const GroundingOptions& options);

// 7. Label: objects sorted by image centroid (v, then u) and named object_0, object_1, ...
void label_objects(std::vector<GroundedObject>& objects);

// Least-squares (algebraic) circle through a footprint's hull vertices (approximate_hull), and how
// well it explains them: RMS radial residual / radius, the angular coverage of the vertices about
// the centre (2 pi minus their largest gap: the hidden side of a half-seen cylinder) and the
// second-largest gap. round(): residual <= kMaxCircleResidual, second gap <= kMaxArcGapRad (a
// polygon's corners leave wide gaps between the vertices; a circle's 64 support points do not),
// coverage >= kMinArcCoverageRad (a solid of revolution seen from above the table shows at least
// the near half of its widest circle; a banana's outer curve covers less).
inline constexpr double kMaxCircleResidual = 0.05;
inline constexpr double kMaxArcGapRad = 40.0 * kPi / 180.0;
inline constexpr double kMinArcCoverageRad = kPi - 2.0 * (2.0 * kPi / kHullDirections);
struct FootprintCircle {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius_m = 0.0;
  double relative_residual = std::numeric_limits<double>::infinity();
  double coverage_rad = 0.0, second_gap_rad = 0.0;
  bool round() const;
  // circular(): residual <= kMaxCircleResidual and second gap <= kMaxCircularGapRad, whatever the
  // coverage (a support whose footprint is a circle, its handle or a child breaking it up to that
  // gap: inner_surface).
  bool circular() const;
};
// drop_outside: vertices more than kMaxCircleResidual of the radius outside the fit are dropped
// too (a mug's handle: the body's circle; inner_surface), not only those inside it.
FootprintCircle footprint_circle(const std::vector<Eigen::Vector2d>& hull,
                                 bool drop_outside = false);

// A curved wall seen alone (a can under a wider can seen from above shows a crescent of its side
// wall, its top hidden; pca_frame boxes it by its circle): the hull's arc is a circle (residual
// and second gap as round()) over at least kMinWallArcRad, which is less than round() asks, and
// the points are the wall, not a surface inside it: at least kMinWallShare of footprint_points
// (the points on the table plane) lie within kMaxWallBand of the radius inside the circle, and
// the points span at least the radius in height (a wall standing on the table; a banana's or a
// tube's curved outline lies low and its points fill the band inside it).
inline constexpr double kMinWallArcRad = kPi / 2.0;
inline constexpr double kMaxWallBand = 2.0 * kMaxCircleResidual;
inline constexpr double kMinWallShare = 0.9;
bool wall_arc(const FootprintCircle& circle, const Eigen::Matrix2Xd& footprint_points,
              double height_span_m);

// The in-plane extent along `axis` where the points are dense (lo, hi: the points' extent along it,
// narrowed in place): from each end, kExtentBinM slices (counted from that end) holding fewer than
// kMinEndDensityShare of the median slice's points are dropped. A real depth sensor's mixed
// pixels past an edge seen along the line of sight (depths between the edge and the background
// behind it) lie on the rays behind the object, a thin tail of a few points per slice
// (docs/perception.md, "Frames we do not have", session 13: table_d's small container); a
// handle, a tapering end or a partly hidden corner, sampled as densely as the rest, holds more.
// Extents under kMinExtentBins slices are left as they are.
inline constexpr double kExtentBinM = 0.01;
inline constexpr int kMinExtentBins = 5;
inline constexpr double kMinEndDensityShare = 0.05;
void dense_extent(const Eigen::Matrix3Xd& points_world, const Eigen::Vector3d& axis, double& lo,
                  double& hi);

// pca_frame's mirror axis (object_frame.cpp): the footprint hull's radius about its centroid
// sampled every degree (kMirrorSamples values), and the residual of the reflection about each axis
// theta = j / 2 degrees, sum[j] = the sum over k = 0, 1, ... (in that order) of |radius[k] -
// radius[(j - k) mod kMirrorSamples]|, j = 0 .. kMirrorSamples - 1. Exposed for its test against
// that sum written out.
inline constexpr int kMirrorSamples = 360;
void mirror_residual_sums(const double* radius, double* sum);

// Canonical frame of a point set (TASC): see grounding.hpp. table_height_m along `up`.
// load_base_m (along `up`, as table_height_m): the base of an object standing on this one
// (support_heights); the box reaches at least that high (a support carries its load: a can under
// a wider can seen from above, whose top the upper can hides). nullopt: nothing stands on it.
struct ObjectFrame {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d extents = Eigen::Vector3d::Zero();
};
ObjectFrame pca_frame(const Eigen::Matrix3Xd& points_world, const Eigen::Vector3d& up_world,
                      std::optional<double> table_height_m,
                      std::optional<double> load_base_m = std::nullopt);

// The object of each cluster (nullopt: none), built loads first: make(k, load_base_m) builds
// cluster k's object (nullopt when it is no object: too few points, or dropped by the caller's
// filter), load_base_m being the highest base_m of the clusters standing on it (support == k;
// what support_heights set) whose objects were made, or nullopt when none was. So a cluster that
// is dropped as no object (a speck, a sliver, one of implausible size) does not lift its
// support's box, and one that is kept under the area floor (a lying bar) does. Every cluster is
// made after all that stand on it (depth-first over the support links; a nested child, support
// -1, is no load); clusters without pixels are not made; make is called once for each of the
// others.
std::vector<std::optional<GroundedObject>> objects_loads_first(
    const std::vector<PixelCluster>& clusters,
    const std::function<std::optional<GroundedObject>(std::size_t, std::optional<double>)>& make);
// CGAL optimal oriented bounding box (seeded), axes re-ordered/signed by the TASC rule.
// Throws InputError(source, "points", ...) for fewer than 4 points.
ObjectFrame obb_frame(const Eigen::Matrix3Xd& points_world, const Eigen::Vector3d& up_world,
                      std::uint64_t seed, const std::string& source);

// The sign rule: flips `a` so that its x component is positive (ties |x| < 1e-9: positive y,
// then positive z).
Eigen::Vector3d canonical_sign(const Eigen::Vector3d& a);

}  // namespace tasc::perception_detail
