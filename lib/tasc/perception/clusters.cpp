// The named stages of the geometric path between the support plane and the objects
// (docs/perception.md, "Geometric path"): valid pixels, candidate pixels, clusters, merge,
// fragments, filter, label. ground_objects (grounding.cpp) runs them in that order.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <opencv2/core.hpp>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <utility>

#include "tasc/core/cpu_features.hpp"
#if TASC_AVX2_DISPATCH
#include <immintrin.h>
#endif
#include "tasc/perception/perception_internal.hpp"
#include "tasc/scene/scene_io.hpp"

namespace tasc::perception_detail {

Eigen::Vector3d PointMoments::normal() const {
  const Eigen::Vector3d m = mean();
  const double count = static_cast<double>(n);
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(outer / count - m * m.transpose())
      .eigenvectors()
      .col(0);
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The table's local offset from its fitted plane at every pixel: the mean height of the table
// region's pixels in a window around it (normalized box filter); 0 where no table pixel is near.
// The fitted plane is one global least-squares fit; a real table seen by a RealSense bends away
// from it by several millimetres (warp, the sensor's depth bias growing toward the image edges),
// which is as much as a lying marker's height.
// The window (local_table_window_px) is wider than a lying marker (~15 px across) so that one
// does not lift the table under it, and narrow enough to follow the bias (several mm over ~10 cm
// on table_e).
// On the grid of every step-th pixel (the support evidence's grid, plane_evidence_stride_px), the
// window scaled to it; each pixel takes its nearest grid point's value (speed: the offset is
// smooth over the window, which is 15-30x the step; docs/perception.md "Speed, session 5"). Kept
// on the grid (row(v)[columns()[u]] is pixel (u, v)'s value), not expanded to a full-image array.
// Both are in this camera's pixels (pixel_options_for_camera).
class LocalTableOffset {
 public:
  LocalTableOffset(const PointCloud& cloud, const CameraPlane& plane, int window_px, int step_px) {
    const int W = cloud.width_px, H = cloud.height_px;
    step_ = std::max(1, step_px);
    const int Ws = (W + step_ - 1) / step_, Hs = (H + step_ - 1) / step_;
    column_.resize(static_cast<std::size_t>(W));
    for (int u = 0; u < W; ++u)
      column_[static_cast<std::size_t>(u)] = std::min(Ws - 1, (u + step_ / 2) / step_);
    if (window_px <= 0) {
      grid_ = cv::Mat(Hs, Ws, CV_32F, cv::Scalar(0));  // 0 everywhere
      return;
    }
    // Every cell of the three grids is written below (speed: not zeroed first).
    grid_ = cv::Mat(Hs, Ws, CV_32F);
    cv::Mat h(Hs, Ws, CV_32F), w(Hs, Ws, CV_32F);
    for (int y = 0; y < Hs; ++y)
      for (int x = 0; x < Ws; ++x) {
        const int i = y * step_ * W + x * step_;
        const bool table = plane.table_px[static_cast<std::size_t>(i)] != 0;
        h.at<float>(y, x) =
            table ? static_cast<float>(plane.n_cam.dot(cloud.points.col(i)) + plane.d) : 0.0f;
        w.at<float>(y, x) = table ? 1.0f : 0.0f;
      }
    int k = static_cast<int>(std::lround(static_cast<double>(window_px) / step_));
    k |= 1;
    cv::boxFilter(h, h, -1, cv::Size(k, k), cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
    cv::boxFilter(w, w, -1, cv::Size(k, k), cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
    // At least a tenth of the window must be table for a local estimate.
    const float min_weight = 0.1f * static_cast<float>(k * k);
    for (int y = 0; y < Hs; ++y)
      for (int x = 0; x < Ws; ++x)
        grid_.at<float>(y, x) =
            w.at<float>(y, x) >= min_weight ? h.at<float>(y, x) / w.at<float>(y, x) : 0.0f;
  }
  // The grid row that image row v takes its values from.
  const float* row(int v) const {
    return grid_.ptr<float>(std::min(grid_.rows - 1, (v + step_ / 2) / step_));
  }
  // The grid column of every image column u (columns()[u]).
  const int* columns() const { return column_.data(); }

 private:
  int step_ = 1;
  cv::Mat grid_;
  std::vector<int> column_;
};

// A full-image map from pixel to cluster index (-1: none), for the stages after the split that
// look up their neighbours' clusters; made with each pixel of clusters[k] set to k (ascending k:
// of overlapping clusters, a pixel is the last one's). It is lent from a per-thread buffer that is
// -1 everywhere between uses: a stage sets only pixels of `clusters` (its pixels end in some
// cluster: the stages move pixels between clusters and add fragments to them, never drop one), and
// the destructor resets the pixels `clusters` then hold (speed: a full-image allocation and fill
// per stage otherwise, 1.2 M instructions of memset each at 640x480, 3.7 M at 1280x720, callgrind).
// A nested use gets a buffer of its own.
class PixelOwners {
 public:
  PixelOwners(std::size_t n_px, const std::vector<PixelCluster>& clusters) : clusters_(clusters) {
    Buffer& b = thread_buffer();
    if (!b.lent) {
      if (b.owner.size() != n_px) b.owner.assign(n_px, -1);
      b.lent = true;  // after the assign: a bad_alloc leaves the buffer free
      buffer_ = &b;
    } else {
      buffer_ = &own_;
      own_.owner.assign(n_px, -1);
    }
    owner_ = buffer_->owner.data();
    for (std::size_t k = 0; k < clusters.size(); ++k)
      for (std::uint32_t px : clusters[k].pixels) owner_[px] = static_cast<int>(k);
  }
  ~PixelOwners() {
    for (const PixelCluster& c : clusters_)
      for (std::uint32_t px : c.pixels) owner_[px] = -1;
    assert(std::find_if(buffer_->owner.begin(), buffer_->owner.end(),
                        [](int k) { return k >= 0; }) == buffer_->owner.end());
    buffer_->lent = false;
  }
  PixelOwners(const PixelOwners&) = delete;
  PixelOwners& operator=(const PixelOwners&) = delete;
  int operator[](std::size_t px) const { return owner_[px]; }
  int& operator[](std::size_t px) { return owner_[px]; }

 private:
  struct Buffer {
    std::vector<int> owner;  // -1 between uses
    bool lent = false;
  };
  static Buffer& thread_buffer() {
    thread_local Buffer b;
    return b;
  }
  const std::vector<PixelCluster>& clusters_;
  Buffer own_;
  Buffer* buffer_ = nullptr;
  int* owner_ = nullptr;  // buffer_->owner.data()
};

// The largest float f0 not above `m`: for every float f, f > f0 exactly when double(f) > m.
float float_not_above(double m) {
  float f0 = static_cast<float>(m);
  if (static_cast<double>(f0) > m) f0 = std::nextafter(f0, -std::numeric_limits<float>::infinity());
  return f0;
}

// thin_object_pixels' first classification of a valid pixel not of the table's colour, at height
// h_m above the local table: 2 = core, 1 = flank (in the table region), 0 = neither.
std::uint8_t thin_kind(double h_m, bool table_px, double core_m, double flank_m) {
  if (h_m >= core_m) return 2;
  return flank_m > 0.0 && h_m >= flank_m && table_px ? 1 : 0;
}

// thin_object_pixels' core and flank heights.
double thin_core_m(double noise_m, const GroundingOptions& o) {
  return std::max(o.thin_min_height_m, 2.0 * noise_m);
}
double thin_flank_m(double noise_m, const GroundingOptions& o) {
  return o.thin_flank_noise_factor * noise_m;
}

// thin_object_pixels' hysteresis on `kind` (thin_kind per pixel; `front`: the cores' pixels in
// ascending order): flanks 8-connected to a core through flanks join it, up to thin_flank_px
// (scaled) steps from it (breadth first; a marker's flank is a few pixels wide, a shadow is not).
// Returns 1 per core or joined flank.
std::vector<std::uint8_t> thin_hysteresis(std::vector<std::uint8_t> kind,
                                          std::vector<std::size_t> front, int W,
                                          const GroundingOptions& o) {
  const int H = static_cast<int>(kind.size() / static_cast<std::size_t>(W));
  const int max_steps = o.thin_flank_px;
  std::vector<std::size_t> next;
  for (int step = 0; step < max_steps && !front.empty(); ++step) {
    next.clear();
    for (std::size_t i : front) {
      const int u = static_cast<int>(i % static_cast<std::size_t>(W)),
                v = static_cast<int>(i / static_cast<std::size_t>(W));
      if (u > 0 && u + 1 < W && v > 0 && v + 1 < H) {
        // Inside the image: the same neighbours in the same order, without the bounds tests
        // (speed: they were a third of the stage; callgrind, session 14).
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) {
            const std::size_t q = static_cast<std::size_t>((v + dv) * W + u + du);
            if (kind[q] == 1) kind[q] = 2, next.push_back(q);
          }
        continue;
      }
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          if (u + du < 0 || u + du >= W || v + dv < 0 || v + dv >= H) continue;
          const std::size_t q = static_cast<std::size_t>((v + dv) * W + u + du);
          if (kind[q] == 1) kind[q] = 2, next.push_back(q);
        }
    }
    front.swap(next);
  }
  for (std::uint8_t& k : kind) k = k == 2 ? 1 : 0;
  return kind;
}

Eigen::Vector2d pixel_uv(std::uint32_t px, int width_px) {
  return Eigen::Vector2d(px % static_cast<std::uint32_t>(width_px),
                         px / static_cast<std::uint32_t>(width_px));
}

void grow_box(Eigen::Vector4d& box, const Eigen::Vector2d& p) {
  box(0) = std::min(box(0), p.x());
  box(1) = std::min(box(1), p.y());
  box(2) = std::max(box(2), p.x());
  box(3) = std::max(box(3), p.y());
}

Eigen::Vector4d empty_box() { return Eigen::Vector4d(kInf, kInf, -kInf, -kInf); }

void set_footprint(PixelCluster& c, std::vector<Eigen::Vector2d> hull) {
  c.footprint_box = empty_box();
  for (const Eigen::Vector2d& h : hull) grow_box(c.footprint_box, h);
  c.footprint = std::move(hull);
}

// Adds one pixel to the cluster's box, top and area (not its footprint).
void add_pixel(PixelCluster& c, std::uint32_t px, const TableGeometry& t) {
  grow_box(c.box_px, pixel_uv(px, t.cloud_cam.width_px));
  c.top_m = std::max(c.top_m, t.height_m(px));
  c.area_m2 += t.area_m2(px);
  c.pixels.push_back(px);
}

// Convex hull of two convex hulls' vertices.
std::vector<Eigen::Vector2d> hull_of_both(const std::vector<Eigen::Vector2d>& a,
                                          const std::vector<Eigen::Vector2d>& b) {
  Eigen::Matrix2Xd both(2, static_cast<Eigen::Index>(a.size() + b.size()));
  Eigen::Index n = 0;
  for (const Eigen::Vector2d& h : a) both.col(n++) = h;
  for (const Eigen::Vector2d& h : b) both.col(n++) = h;
  return approximate_hull(both);
}

// Moves `small` into `dst`: pixels (kept ascending), image box, top, area, mean colour
// (pixel-weighted; the surface colour stays dst's) and footprint (hull of both hulls).
void join_clusters(PixelCluster& dst, PixelCluster& small) {
  const std::ptrdiff_t n_dst = static_cast<std::ptrdiff_t>(dst.pixels.size());
  dst.pixels.insert(dst.pixels.end(), small.pixels.begin(), small.pixels.end());
  std::inplace_merge(dst.pixels.begin(), dst.pixels.begin() + n_dst, dst.pixels.end());
  for (int e = 0; e < 2; ++e) dst.box_px(e) = std::min(dst.box_px(e), small.box_px(e));
  for (int e = 2; e < 4; ++e) dst.box_px(e) = std::max(dst.box_px(e), small.box_px(e));
  dst.top_m = std::max(dst.top_m, small.top_m);
  dst.area_m2 += small.area_m2;
  if (dst.lab && small.lab) {
    const double wd = static_cast<double>(dst.pixels.size() - small.pixels.size());
    const double ws = static_cast<double>(small.pixels.size());
    dst.lab = (wd * *dst.lab + ws * *small.lab) / (wd + ws);
  }
  set_footprint(dst, hull_of_both(dst.footprint, small.footprint));
  if (!small.colour_cuts.empty())
    dst.colour_cuts = union_of_cuts(dst.colour_cuts, small.colour_cuts);
  small.pixels.clear();
}

// Two clusters whose surface colours (set_colours with surfaces) are distinct_surfaces; false
// when either has none.
bool distinct_appearance(const PixelCluster& a, const PixelCluster& b, const GroundingOptions& o) {
  return a.surface && b.surface && distinct_surfaces(*a.surface, *b.surface, o);
}

// The PCA normal of a cluster's camera points (unit; sign arbitrary).
Eigen::Vector3d cluster_normal(const PixelCluster& c, const TableGeometry& t) {
  PointMoments m;
  for (std::uint32_t px : c.pixels) m.add(t.cloud_cam.points.col(px));
  return m.normal();
}

// Two clusters (surface colours set) of alike normals whose lightnesses are distinct_lightness:
// different albedos (a white plate against a black scale), as in the LCCP region graph.
bool distinct_albedo(const PixelCluster& a, const PixelCluster& b, const TableGeometry& t,
                     const GroundingOptions& o) {
  if (!a.surface || !b.surface || !(o.lightness_min_log_ratio > 0.0)) return false;
  // The lightness test first, at the angle that passes it when any does (the normals are the
  // costly part; speed).
  if (!distinct_lightness(*a.surface, *b.surface, 0.0, o)) return false;
  const double cos_angle = std::min(1.0, std::abs(cluster_normal(a, t).dot(cluster_normal(b, t))));
  return distinct_lightness(*a.surface, *b.surface, std::acos(cos_angle) * 180.0 / kPi, o);
}

// A piece of a larger cluster's surface has a colour that surface has: its median chromaticity
// within the larger one's spread of it (at least surface_colour_min_difference; true without
// surface colours or with the cue off). merge_pieces' broken-piece rule, join_attached_parts.
bool colour_of(const PixelCluster& piece, const PixelCluster& big, const GroundingOptions& o) {
  if (!piece.surface || !big.surface || !(o.surface_colour_min_difference > 0.0)) return true;
  return (piece.surface->chroma - big.surface->chroma).norm() <=
         std::max(o.surface_colour_min_difference, big.surface->spread);
}

// A cluster's top for the flat-top and rim tests: the 99th percentile of its heights above the
// table, not the highest reading, which is ~3 sigma of depth noise above the surface (7 mm on the
// synthetic scale, whose top then looked 25 % higher than the box standing on it saw it).
constexpr double kTopQuantile = 0.99;
// The heights above the table of c's pixels, in pixel order (heights_of).
std::vector<double> pixel_heights_m(const PixelCluster& c, const TableGeometry& t) {
  std::vector<double> hs(c.pixels.size());
  heights_of(t, c.pixels.data(), c.pixels.size(), hs.data());
  return hs;
}

// The kTopQuantile-th of heights `hs` (not empty; nth_element reorders them).
double top_quantile_of(std::vector<double>& hs) {
  const std::size_t q = static_cast<std::size_t>(kTopQuantile * static_cast<double>(hs.size() - 1));
  std::nth_element(hs.begin(), hs.begin() + static_cast<std::ptrdiff_t>(q), hs.end());
  return hs[q];
}

double top_quantile_m(const PixelCluster& c, const TableGeometry& t) {
  std::vector<double> hs = pixel_heights_m(c, t);
  return top_quantile_of(hs);
}

// The shape test of a bar lying on the table (flat_colour_bars, lying_colour_bar): the
// minimum-area rectangle (cv::minAreaRect) of the pixels' footprint on the table at least
// min_object_width_m wide, at most max_object_size_m long and at least flat_bar_min_aspect times
// as long as wide, and the pixels filling at least flat_bar_min_fill of their minimum-area
// rectangle in the image (one solid bar, not a scatter of print or grain). Its width, or nullopt.
// `on_plane`: the footprint is where the pixels' lines of sight meet the table plane
// (TableGeometry::ray_on_table; pixels of the table's inlier band, whose depth readings say only
// that they lie on the table), else their points' feet (TableGeometry::on_table).
std::optional<double> bar_width_m(const std::vector<std::uint32_t>& px, const TableGeometry& t,
                                  const GroundingOptions& o, bool on_plane) {
  const int W = t.cloud_cam.width_px;
  std::vector<cv::Point2f> image(px.size()), foot(px.size());
  for (std::size_t k = 0; k < px.size(); ++k) {
    const Eigen::Vector2d xy = on_plane ? t.ray_on_table(px[k]) : t.on_table(px[k]);
    image[k] = cv::Point2f(static_cast<float>(px[k] % static_cast<std::uint32_t>(W)),
                           static_cast<float>(px[k] / static_cast<std::uint32_t>(W)));
    foot[k] = cv::Point2f(static_cast<float>(xy.x()), static_cast<float>(xy.y()));
  }
  const cv::Size2f f = cv::minAreaRect(foot).size;
  const double width_m = std::min(f.width, f.height), length_m = std::max(f.width, f.height);
  // Pixel centres: a bar n px wide spans n - 1 between its outer centres.
  const cv::Size2f b = cv::minAreaRect(image).size;
  const double rect_px =
      (static_cast<double>(b.width) + 1.0) * (static_cast<double>(b.height) + 1.0);
  if (width_m < o.min_object_width_m || length_m > o.max_object_size_m ||
      length_m < o.flat_bar_min_aspect * width_m ||
      static_cast<double>(px.size()) < o.flat_bar_min_fill * rect_px)
    return std::nullopt;
  return width_m;
}

// Whether a window's PCA normal (PointMoments::normal, an eigen-solve) is within
// kMaxSupportTiltRad of the table's normal n, decided from bounds on the covariance C without the
// solve when they are clear of the threshold (speed: the solve was ~80 % of level_at, which runs
// per band pixel in stands_on_level_of); nullopt when they are not (the solve decides). With C's
// eigenvalues l0 <= l1 <= l2, the normal v0 and c0 = (n.v0)^2, and s = n^T C n:
// - s >= l0 c0 + l1 (1 - c0) gives c0 >= (l1 - s) / (l1 - l0): level when that bound, from
//   l1 >= mu, the smaller eigenvalue of C on the table's plane (e1, e2) (min-max theorem: l1 is
//   the largest over 2-D subspaces of the smallest Rayleigh quotient on them), and a lower bound
//   of l0, clears cos^2(kMaxSupportTiltRad);
// - s <= l0 c0 + l2 (1 - c0) gives c0 <= (l2 - s) / (l2 - l0): not level when that bound, from
//   l0 <= mu (interlacing) and l2 = trace(C) - l0 - l1, is clear below it.
// The solver is backward stable (its normal is the exact one of C plus ~1e-16 trace(C)), so the
// bounds hold for its normal too once every term is widened by kBoundSlack trace(C) and the
// margin kLevelMargin is left: the same answer as the solve.
constexpr double kLevelMargin = 1e-6;
constexpr double kBoundSlack = 1e-9;
constexpr double kMinorShare = 1e-3;

// cos(kMaxSupportTiltRad), the level tests' threshold, computed once (the same value; speed: a
// libm call per window otherwise, as -frounding-math keeps the compiler from folding it).
double cos_max_support_tilt() {
  static const double c = std::cos(kMaxSupportTiltRad);
  return c;
}

}  // namespace

std::optional<bool> level_by_bounds(const PointMoments& m, const TableGeometry& t) {
  constexpr double kUnitTolerance = 1e-12;  // n, e1 and e2 orthonormal (TableGeometry)
  if (!(std::abs(t.n_cam.squaredNorm() - 1.0) <= kUnitTolerance)) return std::nullopt;
  const Eigen::Vector3d mean = m.mean();
  const Eigen::Matrix3d c = m.outer / static_cast<double>(m.n) - mean * mean.transpose();
  const double trace = c.trace();
  if (!(trace > 0.0)) return std::nullopt;  // also NaN
  const double slack = kBoundSlack * trace;
  const double s = t.n_cam.dot(c * t.n_cam);
  const Eigen::Vector3d c_e1 = c * t.e1, c_e2 = c * t.e2;
  const double a = t.e1.dot(c_e1), b = t.e1.dot(c_e2), d = t.e2.dot(c_e2);
  const double mu = 0.5 * (a + d) - std::sqrt(0.25 * (a - d) * (a - d) + b * b);
  // l0 = det / (l1 l2) >= det / m2, m2 the sum of C's principal 2 x 2 minors (>= l1 l2), when m2
  // is at least kMinorShare trace^2 (det's rounding, ~1e-15 trace^3, and the solver's, then stay
  // well within the slack); else 0.
  const double m2 = c(0, 0) * c(1, 1) - c(0, 1) * c(0, 1) + c(0, 0) * c(2, 2) - c(0, 2) * c(0, 2) +
                    c(1, 1) * c(2, 2) - c(1, 2) * c(1, 2);
  const double l0_lo = (m2 >= kMinorShare * trace * trace ? c.determinant() / m2 : 0.0) - slack;
  const double l1_lo = mu - slack, s_hi = s + slack, s_lo = s - slack;
  const double cos2 = cos_max_support_tilt() * cos_max_support_tilt();
  // Level: c0 >= (l1 - s) / (l1 - l0), which grows with l0 and l1 (l0 <= s <= l1).
  if (l1_lo > l0_lo && l1_lo >= s_hi && (l1_lo - s_hi) / (l1_lo - l0_lo) >= cos2 + kLevelMargin)
    return true;
  // Not level: c0 <= (l2 - s) / (l2 - l0), which grows with l0 and l2 (l0 <= s <= l2); l0 <= mu
  // and l0 <= s, l2 = trace - l0 - l1.
  const double l2_hi = trace - l0_lo - l1_lo, l0_hi = std::min(mu, s) + slack;
  if (l2_hi > l0_hi && (l2_hi - s_lo) / (l2_hi - l0_hi) <= cos2 - kLevelMargin) return false;
  return std::nullopt;
}

namespace {

// Whether the surface at (x, y) of a mask over an image box (bw x bh, origin u0 v0) is one to
// stand on: the PCA normal of the mask's points within kLevelWindowPx of it tilted at most
// kMaxSupportTiltRad from the table's normal; false with fewer than kMinLevelPoints points.
constexpr int kLevelWindowPx = 3;
constexpr std::size_t kMinLevelPoints = 6;
bool level_at(const std::vector<std::uint8_t>& mask, int u0, int v0, int bw, int bh, int x, int y,
              const TableGeometry& t) {
  const int W = t.cloud_cam.width_px;
  const double* points = t.cloud_cam.points.data();  // (x, y, z) per column
  PointMoments m;
#if defined(__SSE2__)
  // PointMoments::add's nine sums in SSE2 lanes, each lane one sum in the same order with the
  // same products (x y = y x), so the same moments bit for bit (speed: the window is 7 x 7 and
  // the test runs per band pixel, stands_on_level_of): (sum x, sum y), (sum z, xx), (xy, xz),
  // (yy, yz), zz.
  __m128d s_xy = _mm_setzero_pd(), s_zxx = _mm_setzero_pd(), s_xyxz = _mm_setzero_pd(),
          s_yyyz = _mm_setzero_pd();
  double s_zz = 0.0;
  std::size_t n = 0;
#endif
  for (int yy = std::max(0, y - kLevelWindowPx); yy <= std::min(bh - 1, y + kLevelWindowPx); ++yy) {
    const std::uint8_t* row =
        mask.data() + static_cast<std::size_t>(yy) * static_cast<std::size_t>(bw);
    for (int xx = std::max(0, x - kLevelWindowPx); xx <= std::min(bw - 1, x + kLevelWindowPx);
         ++xx) {
      if (!row[xx]) continue;
      const double* p = points + 3 * static_cast<std::size_t>((v0 + yy) * W + u0 + xx);
#if defined(__SSE2__)
      const __m128d xy = _mm_loadu_pd(p);
      const __m128d yz = _mm_loadu_pd(p + 1);
      const __m128d xx2 = _mm_unpacklo_pd(xy, xy), yy2 = _mm_unpackhi_pd(xy, xy);
      const __m128d z_x = _mm_shuffle_pd(yz, xy, 0x1);  // (z, x), times (1, x) below: z exactly
      s_xy = _mm_add_pd(s_xy, xy);
      s_zxx = _mm_add_pd(s_zxx, _mm_mul_pd(z_x, _mm_unpacklo_pd(_mm_set_sd(1.0), xy)));
      s_xyxz = _mm_add_pd(s_xyxz, _mm_mul_pd(xx2, yz));
      s_yyyz = _mm_add_pd(s_yyyz, _mm_mul_pd(yy2, yz));
      s_zz += p[2] * p[2];
      ++n;
#else
      m.add(Eigen::Vector3d(p[0], p[1], p[2]));
#endif
    }
  }
#if defined(__SSE2__)
  double a[2], b[2], c[2], d[2];
  _mm_storeu_pd(a, s_xy), _mm_storeu_pd(b, s_zxx), _mm_storeu_pd(c, s_xyxz),
      _mm_storeu_pd(d, s_yyyz);
  m.sum = Eigen::Vector3d(a[0], a[1], b[0]);
  m.outer << b[1], c[0], c[1], c[0], d[0], d[1], c[1], d[1], s_zz;
  m.n = n;
#endif
  if (m.n < kMinLevelPoints) return false;
  if (const std::optional<bool> level = level_by_bounds(m, t)) return *level;  // the solve's too
  return std::abs(m.normal().dot(t.n_cam)) >= cos_max_support_tilt();
}

// `c`'s pixels as a mask over its image box (box_px; rows of the box's width).
std::vector<std::uint8_t> box_mask(const PixelCluster& c, int width_px) {
  const auto W = static_cast<std::uint32_t>(width_px);
  const int u0 = static_cast<int>(c.box_px(0)), v0 = static_cast<int>(c.box_px(1));
  const int bw = static_cast<int>(c.box_px(2)) - u0 + 1,
            bh = static_cast<int>(c.box_px(3)) - v0 + 1;
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh), 0);
  for (std::uint32_t px : c.pixels)
    mask[static_cast<std::size_t>(static_cast<int>(px / W) - v0) * static_cast<std::size_t>(bw) +
         static_cast<std::size_t>(static_cast<int>(px % W) - u0)] = 1;
  return mask;
}

// Whether at least half of `contact` ((x, y) in lower's image box, each once) is on a surface to
// stand on: level_at over `mask`, lower's box_mask.
bool mostly_level(const std::vector<std::uint8_t>& mask, const PixelCluster& lower,
                  const std::vector<Eigen::Vector2i>& contact, const TableGeometry& t) {
  const int u0 = static_cast<int>(lower.box_px(0)), v0 = static_cast<int>(lower.box_px(1));
  const int bw = static_cast<int>(lower.box_px(2)) - u0 + 1,
            bh = static_cast<int>(lower.box_px(3)) - v0 + 1;
  std::size_t level = 0;
  for (const Eigen::Vector2i& q : contact)
    if (level_at(mask, u0, v0, bw, bh, q.x(), q.y(), t)) ++level;
  return 2 * level >= contact.size();
}

// The same for `contact` given as image pixels of `lower`, each once.
bool level_contact(const PixelCluster& lower, const std::vector<std::uint32_t>& contact,
                   const TableGeometry& t) {
  const auto W = static_cast<std::uint32_t>(t.cloud_cam.width_px);
  const int u0 = static_cast<int>(lower.box_px(0)), v0 = static_cast<int>(lower.box_px(1));
  std::vector<Eigen::Vector2i> in_box;
  in_box.reserve(contact.size());
  for (std::uint32_t px : contact)
    in_box.emplace_back(static_cast<int>(px % W) - u0, static_cast<int>(px / W) - v0);
  return mostly_level(box_mask(lower, t.cloud_cam.width_px), lower, in_box, t);
}

// The share of the joint hull of a and b (`joint`, its box `jb`; sampled on a kGapSamples grid)
// that neither covers and `across` covers or hides at height_m (TableGeometry::seen_beyond false
// with tolerance min_height_m); -1 when the joint hull adds nothing to the two (no gap between
// them). rejoin_crossed_pieces, join_support_remnants.
constexpr int kGapSamples = 32;  // grid of the two parts' joint hull box, per axis
// gap_covered's sample points in the joint hull that neither a nor b covers (they do not depend
// on `across`: crossed_between tests several against one pair).
std::vector<Eigen::Vector2d> gap_samples(const PixelCluster& a, const PixelCluster& b,
                                         const std::vector<Eigen::Vector2d>& joint,
                                         const Eigen::Vector4d& jb) {
  std::vector<Eigen::Vector2d> gap;
  const HullTest in_joint(joint), in_a(a.footprint), in_b(b.footprint);
  for (int i = 0; i < kGapSamples; ++i)
    for (int j = 0; j < kGapSamples; ++j) {
      const Eigen::Vector2d p(jb(0) + (i + 0.5) * (jb(2) - jb(0)) / kGapSamples,
                              jb(1) + (j + 0.5) * (jb(3) - jb(1)) / kGapSamples);
      if (!in_joint.inside(p) || in_a.inside(p) || in_b.inside(p)) continue;
      gap.push_back(p);
    }
  return gap;
}
// gap_covered from the gap's samples (gap_samples).
double gap_share_covered(const std::vector<Eigen::Vector2d>& gap, const PixelCluster& across,
                         double height_m, const TableGeometry& t, const GroundingOptions& o) {
  int covered = 0;
  const HullTest in_across(across.footprint);
  for (const Eigen::Vector2d& p : gap)
    covered += in_across.inside(p) || !t.seen_beyond(p, height_m, o.min_height_m) ? 1 : 0;
  return gap.empty() ? -1.0 : static_cast<double>(covered) / static_cast<double>(gap.size());
}
double gap_covered(const PixelCluster& a, const PixelCluster& b,
                   const std::vector<Eigen::Vector2d>& joint, const Eigen::Vector4d& jb,
                   const PixelCluster& across, double height_m, const TableGeometry& t,
                   const GroundingOptions& o) {
  return gap_share_covered(gap_samples(a, b, joint, jb), across, height_m, t, o);
}

}  // namespace

std::vector<std::uint8_t> valid_pixels(const PointCloud& cloud_cam) {
  const std::size_t n =
      static_cast<std::size_t>(cloud_cam.width_px) * static_cast<std::size_t>(cloud_cam.height_px);
  std::vector<std::uint8_t> valid(n);
  const double* z = cloud_cam.points.data() + 2;  // (x, y, z) per column
  // (Through a raw pointer: a byte store through valid[i] may alias the vector's own pointer,
  // which was then reloaded per pixel; callgrind, session 17.)
  std::uint8_t* out = valid.data();
  for (std::size_t i = 0; i < n; ++i) out[i] = std::isfinite(z[3 * i]) ? 1 : 0;
  return valid;
}

namespace {

// candidate_row's byte and h_plane of a pixel to classify (valid, and not of the table region or
// not of the table's colour): the rules written out per pixel (the baseline path and the row's
// end).
std::uint8_t classified_byte(const CandidateRowRule& r, const CandidateRow& row, int u,
                             double& h_plane) {
  using R = CandidateRowRule;
  const Eigen::Map<const Eigen::Matrix3Xd> points(row.points, 3, row.width_px);
  const double h_p = r.n_cam.dot(points.col(u)) + r.d_m;
  const double h = h_p - static_cast<double>(row.ground[row.ground_column[u]]);
  const bool table = row.table[u] != 0;
  const bool off_colour = row.colour_d2 && row.colour_d2[u] > r.colour_d2_min;
  const std::uint8_t kind = off_colour ? thin_kind(h, table, r.core_m, r.flank_m) : 0;
  const bool core = kind == 2;
  const bool keep = !(table && !core) && (h >= r.min_height_m || core) && !(h > r.max_height_m);
  if (kind == 0 && !keep) return 0;
  h_plane = h_p;
  return static_cast<std::uint8_t>(R::kValid | (h >= r.min_height_m ? R::kAbove : 0) |
                                   (h > r.max_height_m ? R::kTooHigh : 0) |
                                   (h >= r.seed_min_height_m ? R::kSeedHigh : 0) |
                                   (kind == 1 ? R::kFlank : 0) | (core ? R::kCore : 0));
}

#if TASC_AVX2_DISPATCH
// a . (x, y, z) per lane as Eigen's dot of two 3-vectors sums it: (a0 x + a1 y) + a2 z, with a's
// coordinates broadcast (ax, ay, az: hoisted by callers that run it per step), or from a.
TASC_AVX2 inline __m256d dot3_avx2(__m256d ax, __m256d ay, __m256d az, __m256d x, __m256d y,
                                   __m256d z) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(ax, x), _mm256_mul_pd(ay, y)),
                       _mm256_mul_pd(az, z));
}
TASC_AVX2 inline __m256d dot3_avx2(const Eigen::Vector3d& a, __m256d x, __m256d y, __m256d z) {
  return dot3_avx2(_mm256_set1_pd(a.x()), _mm256_set1_pd(a.y()), _mm256_set1_pd(a.z()), x, y, z);
}

// candidate_row_avx2's rule in lanes: the plane, the thresholds and the colour threshold
// broadcast.
struct CandidateLanes {
  __m256d nx, ny, nz, d, min_h, max_h, seed_h, core_h, flank_h;
  bool flanks;  // flank_m > 0
};
// Bytes of 4 lanes, 0 or 1 each, from a lane mask (bit k: lane k).
constexpr std::uint32_t kLaneBytes[16] = {
    0x00000000, 0x00000001, 0x00000100, 0x00000101, 0x00010000, 0x00010001, 0x00010100, 0x00010101,
    0x01000000, 0x01000001, 0x01000100, 0x01000101, 0x01010000, 0x01010001, 0x01010100, 0x01010101};
// One step of candidate_row_avx2: pixels u..u+3 of the row, `classify`, `table` and `off` their
// lane masks (classified; of the table region; off the table's colour). Each lane
// classified_byte's operations: the height above the plane as Eigen's dot of two 3-vectors sums
// it, ((n0 x + n1 y) + n2 z) + d (the 4 points are 12 consecutive doubles, taken apart into x, y
// and z by permutes), the local offset gathered and widened to double (exact), then the ordered
// comparisons (false for NaN, as the scalar ones); the bytes from the lane masks by a table
// (kLaneBytes), no branch per lane.
TASC_AVX2 inline void candidate_step_avx2(const CandidateLanes& c, const CandidateRow& row, int u,
                                          int classify, int table, int off, std::uint8_t* work,
                                          double* h_plane) {
  using R = CandidateRowRule;
  // a = (x0 y0 z0 x1), b = (y1 z1 x2 y2), c = (z2 x3 y3 z3)
  const double* p = row.points + 3 * static_cast<std::size_t>(u);
  const __m256d a = _mm256_loadu_pd(p), b = _mm256_loadu_pd(p + 4), e = _mm256_loadu_pd(p + 8);
  const __m256d xy02 = _mm256_permute2f128_pd(a, b, 0x30);  // (x0 y0 x2 y2)
  const __m256d zx13 = _mm256_permute2f128_pd(a, e, 0x21);  // (z0 x1 z2 x3)
  const __m256d yz13 = _mm256_permute2f128_pd(b, e, 0x30);  // (y1 z1 y3 z3)
  const __m256d x = _mm256_shuffle_pd(xy02, zx13, 0xA), y = _mm256_shuffle_pd(xy02, yz13, 0x5),
                z = _mm256_shuffle_pd(zx13, yz13, 0xA);
  const __m256d h_p = _mm256_add_pd(dot3_avx2(c.nx, c.ny, c.nz, x, y, z), c.d);
  const __m128i column = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row.ground_column + u));
  const __m256d h = _mm256_sub_pd(h_p, _mm256_cvtps_pd(_mm_i32gather_ps(row.ground, column, 4)));
  const int above = _mm256_movemask_pd(_mm256_cmp_pd(h, c.min_h, _CMP_GE_OQ));
  const int too_high = _mm256_movemask_pd(_mm256_cmp_pd(h, c.max_h, _CMP_GT_OQ));
  const int core = off & _mm256_movemask_pd(_mm256_cmp_pd(h, c.core_h, _CMP_GE_OQ));
  const int flank =
      c.flanks ? off & ~core & table & _mm256_movemask_pd(_mm256_cmp_pd(h, c.flank_h, _CMP_GE_OQ))
               : 0;
  const int keep = ~(table & ~core) & (above | core) & ~too_high;
  const int todo = classify & (core | flank | keep);
  if (!todo) return;
  _mm256_storeu_pd(h_plane + u, h_p);
  const int seed = _mm256_movemask_pd(_mm256_cmp_pd(h, c.seed_h, _CMP_GE_OQ));
  // (Each byte of kLaneBytes 0 or 1: the shifts do not carry into the next lane.)
  const std::uint32_t bytes = kLaneBytes[todo] | kLaneBytes[above & todo] << 1 |
                              kLaneBytes[too_high & todo] << 2 | kLaneBytes[seed & todo] << 3 |
                              kLaneBytes[flank & todo] << 4 | kLaneBytes[core & todo] << 5;
  static_assert(R::kValid == 1 && R::kAbove == 2 && R::kTooHigh == 4 && R::kSeedHigh == 8 &&
                    R::kFlank == 16 && R::kCore == 32,
                "the shifts above");
  std::memcpy(work + u, &bytes, sizeof bytes);
}
// The bits of 32 bytes (bit k: byte k) that are not 0.
TASC_AVX2 inline std::uint32_t nonzero32_avx2(const std::uint8_t* bytes) {
  return ~static_cast<std::uint32_t>(_mm256_movemask_epi8(_mm256_cmpeq_epi8(
      _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bytes)), _mm256_setzero_si256())));
}
// The bits of 8 floats (bit k: f[k]) above `m`.
TASC_AVX2 inline std::uint32_t above8_avx2(const float* f, __m256 m) {
  return static_cast<std::uint32_t>(
      _mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(f), m, _CMP_GT_OQ)));
}
// candidate_row 4 pixels per AVX2 step (candidate_step_avx2), the masks of which pixels to
// classify 32 at a time, steps only where one is (speed: most classified pixels are table or low;
// the scalar pass cost ~45 instructions a classified pixel, callgrind, session 20). Returns the
// number done (a multiple of 4).
TASC_AVX2 int candidate_row_avx2(const CandidateRowRule& r, const CandidateRow& row,
                                 std::uint8_t* work, double* h_plane) {
  const int W = row.width_px;
  CandidateLanes c;
  c.nx = _mm256_set1_pd(r.n_cam.x()), c.ny = _mm256_set1_pd(r.n_cam.y()),
  c.nz = _mm256_set1_pd(r.n_cam.z()), c.d = _mm256_set1_pd(r.d_m);
  c.min_h = _mm256_set1_pd(r.min_height_m), c.max_h = _mm256_set1_pd(r.max_height_m),
  c.seed_h = _mm256_set1_pd(r.seed_min_height_m), c.core_h = _mm256_set1_pd(r.core_m),
  c.flank_h = _mm256_set1_pd(r.flank_m);
  c.flanks = r.flank_m > 0.0;
  // (Local copies: a byte store through `work` may alias the row's pointers.)
  const std::uint8_t *valid = row.valid, *table = row.table;
  const float* d2 = row.colour_d2;
  const __m256 d2_min = _mm256_set1_ps(r.colour_d2_min);
  // Bit k of the masks: pixel u + k. The pixels to classify of 32: valid, and not of the table
  // region or off the table's colour.
  int u = 0;
  for (; u + 32 <= W; u += 32) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(work + u), _mm256_setzero_si256());
    const std::uint32_t t = nonzero32_avx2(table + u);
    const std::uint32_t off =
        d2 ? above8_avx2(d2 + u, d2_min) | above8_avx2(d2 + u + 8, d2_min) << 8 |
                 above8_avx2(d2 + u + 16, d2_min) << 16 | above8_avx2(d2 + u + 24, d2_min) << 24
           : 0;
    std::uint32_t classify = nonzero32_avx2(valid + u) & (~t | off);
    while (classify) {
      const int g = __builtin_ctz(classify) & ~3;
      candidate_step_avx2(c, row, u + g, static_cast<int>(classify >> g & 0xF),
                          static_cast<int>(t >> g & 0xF), static_cast<int>(off >> g & 0xF), work,
                          h_plane);
      classify &= ~(0xFu << g);
    }
  }
  for (; u + 4 <= W; u += 4) {
    std::memset(work + u, 0, 4);
    int t = 0, off = 0, v = 0;
    for (int k = 0; k < 4; ++k) {
      t |= (table[u + k] != 0) << k;
      v |= (valid[u + k] != 0) << k;
      off |= (d2 && d2[u + k] > r.colour_d2_min) << k;
    }
    const int classify = v & (~t | off);
    if (classify) candidate_step_avx2(c, row, u, classify, t, off, work, h_plane);
  }
  return u;
}
#endif

}  // namespace

void candidate_row(const CandidateRowRule& rule, const CandidateRow& row, std::uint8_t* work,
                   double* h_plane) {
  const int W = row.width_px;
  int u = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) u = candidate_row_avx2(rule, row, work, h_plane);
#endif
  // The pixels to classify first, in a branch-free pass the compiler vectorises (the colour test
  // in float against the largest float not above the threshold, the same answer as in double),
  // then those pixels alone (speed: the two tests per pixel were half of the pass, more than half
  // of the pixels are table or invalid; callgrind, session 16).
  const std::uint8_t *va = row.valid, *ta = row.table;
  if (!row.colour_d2) {
    for (int x = u; x < W; ++x) work[x] = static_cast<std::uint8_t>((va[x] != 0) & (ta[x] == 0));
  } else {
    const float* da = row.colour_d2;
    const float d2_min = rule.colour_d2_min;
    for (int x = u; x < W; ++x)
      work[x] = static_cast<std::uint8_t>((va[x] != 0) & ((ta[x] == 0) | (da[x] > d2_min)));
  }
  // (for_each_set reads each byte before f overwrites it.)
  for_each_set(work + u, W - u, [&](int k) {
    const int x = u + k;
    work[x] = classified_byte(rule, row, x, h_plane[x]);
  });
}

CandidatePixels candidate_pixels(const Scene& scene, const PointCloud& cloud,
                                 const std::vector<std::uint8_t>& valid, const CameraPlane& plane,
                                 double min_height_m, const GroundingOptions& o) {
  const std::size_t n_px = valid.size();
  const int W = cloud.width_px, H = cloud.height_px;
  CandidatePixels out;
  out.candidate.assign(n_px, 0);
  out.seedable.assign(n_px, 0);
  // Real-clutter split: thin objects lying flat (a marker's smoothed depth is ~1 cm) are kept
  // where their colour is not the table's; table-coloured low pixels (remnants, blurred object
  // bases) may be flooded but never seed a region.
  const bool regions = o.object_split == ObjectSplit::kWatershedLccp;
  std::vector<float> colour_d2;
  if (regions && !scene.rgb.rgb.empty()) {
    out.lab = lab_image(scene.rgb);
    colour_d2 =
        table_colour_distance2(out.lab, scene.rgb.width_px, scene.rgb.height_px, plane.table_px);
  }
  const bool colour = !colour_d2.empty();
  const double colour_d2_min = o.table_colour_sigmas * o.table_colour_sigmas;
  // One pass per row computes each classified pixel's height above the local table once and keeps
  // what the rules below test of it (candidate_row: level bits, with thin_object_pixels' first
  // classification of the pixels not of the table's colour) for the pixels that have work (a
  // full-image array of double heights cost more than the products: the height above the plane
  // is recomputed, the same expression, only for the flanks kept after the hysteresis).
  using R = CandidateRowRule;
  CandidateRowRule rule;
  rule.n_cam = plane.n_cam;
  rule.d_m = plane.d;
  rule.min_height_m = min_height_m;
  rule.max_height_m = o.max_object_size_m;
  rule.seed_min_height_m = o.seed_height_factor * min_height_m;
  rule.core_m = thin_core_m(plane.noise_m, o);
  rule.flank_m = thin_flank_m(plane.noise_m, o);
  rule.colour_d2_min = float_not_above(colour_d2_min);
  const LocalTableOffset ground_m(cloud, plane, o.local_table_window_px,
                                  o.plane_evidence_stride_px);
  // The points through a local map (its data pointer stays in a register: through `cloud` it was
  // reloaded per pixel after every byte store, which may alias it; callgrind, session 17).
  const Eigen::Map<const Eigen::Matrix3Xd> points(cloud.points.data(), 3, cloud.points.cols());
  auto plane_height = [&](std::size_t i) {  // above the fitted plane
    return plane.n_cam.dot(points.col(static_cast<Eigen::Index>(i))) + plane.d;
  };
  // The rules for a valid pixel i of level l: above the table (or thin) and not beside it.
  // can_keep: the tests on the pixel's level and kind alone, which the loops below make before
  // they call keep, which does not repeat them. h_plane: plane_height(i), which the caller has
  // (speed: keep recomputed both, ~20 of its ~150 instructions per call; callgrind, session 17).
  auto can_keep = [](std::uint8_t l, bool table_px, bool thin_px) {
    return !(table_px && !thin_px) && ((l & R::kAbove) || thin_px) && !(l & R::kTooHigh);
  };
  auto keep = [&](std::size_t i, std::uint8_t l, double h_plane) {
    const bool off_table_colour = colour && static_cast<double>(colour_d2[i]) > colour_d2_min;
    out.seedable[i] = (l & R::kSeedHigh) || off_table_colour;
    const Eigen::Vector3d p = points.col(static_cast<Eigen::Index>(i));
    if (!plane.supports(scene.camera, cloud, p, h_plane, see_through_tolerance_m(o, p.z())))
      return;  // never beside the table
    out.candidate[i] = 1;
  };
  // A table pixel that is not thin is never a candidate (keep): its height is not needed
  // (candidate_row classifies only the other valid pixels).
  const std::uint8_t* table = plane.table_px.data();
  std::vector<std::uint8_t> work(static_cast<std::size_t>(W));
  std::vector<double> h_row(static_cast<std::size_t>(W));
  auto row_work = [&](int v) {
    const std::size_t row = static_cast<std::size_t>(v) * W;
    CandidateRow r;
    r.points = cloud.points.data() + 3 * row;
    r.valid = valid.data() + row;
    r.table = table + row;
    r.colour_d2 = colour ? colour_d2.data() + row : nullptr;
    r.ground = ground_m.row(v);
    r.ground_column = ground_m.columns();
    r.width_px = W;
    candidate_row(rule, r, work.data(), h_row.data());
    return work.data();
  };
  if (!colour) {
    // No thin objects: the rules need nothing but the pixel's own height, in the same pass (the
    // pixels with work are those to keep).
    for (int v = 0; v < H; ++v) {
      const std::size_t row = static_cast<std::size_t>(v) * W;
      const std::uint8_t* w = row_work(v);
      for_each_set(w, W, [&](int u) {
        keep(row + static_cast<std::size_t>(u), w[u] & R::kLevelBits, h_row[u]);
      });
    }
    return out;
  }
  // A pixel's thin status is known in this pass unless it is a flank (kind 1: thin when the
  // hysteresis reaches it; kind 0 never thin, a core always), and keep depends on the pixel alone,
  // so every other pixel is kept here and the flanks after the hysteresis (speed: no full-image
  // level array and second pass over it; the same pixels, callgrind).
  std::vector<std::uint8_t> kind(n_px, 0);
  std::vector<std::size_t> cores;
  std::vector<std::pair<std::size_t, std::uint8_t>> flanks;  // (pixel, level)
  for (int v = 0; v < H; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * W;
    const std::uint8_t* w = row_work(v);
    for_each_set(w, W, [&](int u) {
      const std::size_t i = row + static_cast<std::size_t>(u);
      const auto l = static_cast<std::uint8_t>(w[u] & R::kLevelBits);
      if (w[u] & R::kFlank) {
        kind[i] = 1;
        flanks.emplace_back(i, l);
        return;
      }
      const bool core = (w[u] & R::kCore) != 0;
      if (core) {
        kind[i] = 2;
        cores.push_back(i);
      }
      if (can_keep(l, table[i] != 0, core)) keep(i, l, h_row[u]);
    });
  }
  const std::vector<std::uint8_t> thin = thin_hysteresis(std::move(kind), std::move(cores), W, o);
  for (const auto& [i, l] : flanks) {
    const bool thin_px = thin[i] != 0;
    if (can_keep(l, table[i] != 0, thin_px)) keep(i, l, plane_height(i));
  }
  if (o.flat_bar_min_aspect > 0.0) {
    const std::vector<std::uint8_t> bars =
        flat_colour_bars(out.candidate, valid, plane.table_px, colour_d2,
                         TableGeometry(cloud, plane, scene.camera), o);
    // (0 or 1 each: the same bytes as setting both where bars[i]; a loop the compiler vectorizes)
    std::uint8_t *candidate = out.candidate.data(), *seedable = out.seedable.data();
    for (std::size_t i = 0; i < n_px; ++i) {
      candidate[i] |= bars[i];
      seedable[i] |= bars[i];
    }
  }
  out.colour_d2 = std::move(colour_d2);
  return out;
}

std::vector<std::uint8_t> thin_object_pixels(const std::vector<double>& height_m,
                                             const std::vector<std::uint8_t>& valid,
                                             const std::vector<std::uint8_t>& table_px,
                                             const std::vector<float>& colour_d2, int width_px,
                                             double noise_m, const GroundingOptions& o) {
  const std::size_t n_px = valid.size();
  const double core_m = thin_core_m(noise_m, o), flank_m = thin_flank_m(noise_m, o);
  const double colour_d2_min = o.table_colour_sigmas * o.table_colour_sigmas;
  // 1 = flank (not table-coloured, at least flank_m high, in the table region), 2 = core (at
  // least core_m high) or a flank reached from one.
  std::vector<std::uint8_t> kind(n_px, 0);
  std::vector<std::size_t> front;
  for (std::size_t i = 0; i < n_px; ++i) {
    if (!valid[i] || static_cast<double>(colour_d2[i]) <= colour_d2_min) continue;
    kind[i] = thin_kind(height_m[i], table_px[i] != 0, core_m, flank_m);
    if (kind[i] == 2) front.push_back(i);
  }
  return thin_hysteresis(std::move(kind), std::move(front), width_px, o);
}

std::vector<std::uint8_t> flat_colour_bars(const std::vector<std::uint8_t>& candidate,
                                           const std::vector<std::uint8_t>& valid,
                                           const std::vector<std::uint8_t>& table_px,
                                           const std::vector<float>& colour_d2,
                                           const TableGeometry& t, const GroundingOptions& o) {
  const int W = t.cloud_cam.width_px, H = t.cloud_cam.height_px;
  const std::size_t n_px = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
  std::vector<std::uint8_t> out(n_px, 0);
  if (colour_d2.empty() || !(o.flat_bar_min_aspect > 0.0)) return out;
  const double colour_d2_min = o.table_colour_sigmas * o.table_colour_sigmas;
  cv::Mat off(H, W, CV_8U), near(H, W, CV_8U);  // every pixel written below
  {
    // Without branches, through raw pointers (the compiler vectorizes it; speed: per-pixel
    // branches were a third of the stage, callgrind, session 14): the colour test in float
    // against the largest float not above colour_d2_min, the same answer as in double.
    const float d2_min = float_not_above(colour_d2_min);
    const std::uint8_t *va = valid.data(), *ta = table_px.data(), *ca = candidate.data();
    const float* d2 = colour_d2.data();
    std::uint8_t *off_px = off.ptr<std::uint8_t>(), *near_px = near.ptr<std::uint8_t>();
    for (std::size_t i = 0; i < n_px; ++i) {
      const std::uint8_t o_i =
          static_cast<std::uint8_t>((va[i] != 0) & (ta[i] != 0) & (d2[i] > d2_min));
      off_px[i] = o_i;
      near_px[i] = static_cast<std::uint8_t>((ca[i] != 0) & (o_i ^ 1u));
    }
  }
  // Only candidates of a piece that can be a segment (at least min_cluster_px, 8-connected) are
  // neighbours: a speck of a few pixels that the depth noise lifted over the height threshold
  // beside the bar (or on it) is no object it adjoins. (The pieces from the mask's runs, a small
  // one's runs cleared: components.cpp; every use is per piece, so their numbering does not
  // matter. Speed: no label image.)
  const cv::Rect near_box = cv::boundingRect(near);
  if (near_box.area() > 0) {
    std::vector<MaskRun> runs =
        joined_mask_runs(near.ptr<std::uint8_t>(0), near.step[0], near_box.x, near_box.y,
                         near_box.x + near_box.width, near_box.y + near_box.height, 8);
    std::vector<int> piece;
    const std::vector<int> piece_px = component_areas(runs, piece, label_by_first_run(runs, piece));
    for (std::size_t k = 0; k < runs.size(); ++k)
      if (piece_px[static_cast<std::size_t>(piece[k])] < o.min_cluster_px)
        std::memset(near.ptr<std::uint8_t>(runs[k].y) + runs[k].x0, 0,
                    static_cast<std::size_t>(runs[k].x1 - runs[k].x0));
  }
  const int r = std::max(1, o.link_radius_px);
  // Dilated within the box grown by r (beyond it the dilation of zeros is zero).
  if (near_box.area() > 0) {
    const cv::Rect grown =
        cv::Rect(near_box.x - r, near_box.y - r, near_box.width + 2 * r, near_box.height + 2 * r) &
        cv::Rect(0, 0, W, H);
    cv::Mat near_grown = near(grown);
    cv::dilate(near_grown, near_grown,
               cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * r + 1, 2 * r + 1)));
  }
  // Labelled from the mask's runs as cv::connectedComponents numbers the components (the same
  // algorithm as connectedComponentsWithStats; components.cpp); the areas are summed over the
  // runs (speed: OpenCV's statistics cost ~4x its labelling, its labelling ~18 instructions a
  // pixel; profile).
  const cv::Rect off_box = cv::boundingRect(off);
  MaskComponents comp;
  if (off_box.area() > 0) comp = mask_components(off(off_box), 8);
  const int n = comp.n;
  const std::vector<int> area = component_areas(comp.runs, comp.label, n);
  // Per component of at least min_cluster_px: its pixels (in the image's order: the runs are),
  // and whether a candidate is near.
  std::vector<std::vector<std::uint32_t>> pixels(static_cast<std::size_t>(n));
  std::vector<std::uint8_t> touches(static_cast<std::size_t>(n), 0);
  for (std::size_t k = 0; k < comp.runs.size(); ++k) {
    const MaskRun& run = comp.runs[k];
    const auto l = static_cast<std::size_t>(comp.label[k]);
    if (area[l] < o.min_cluster_px) continue;
    const std::uint8_t* nr = near.ptr<std::uint8_t>(off_box.y + run.y) + off_box.x;
    const std::uint32_t row = static_cast<std::uint32_t>((off_box.y + run.y) * W + off_box.x);
    for (int x = run.x0; x < run.x1; ++x) {
      pixels[l].push_back(row + static_cast<std::uint32_t>(x));
      touches[l] |= nr[x];
    }
  }
  for (int l = 1; l < n; ++l) {
    const std::vector<std::uint32_t>& px = pixels[static_cast<std::size_t>(l)];
    if (px.empty() || touches[static_cast<std::size_t>(l)] || !bar_width_m(px, t, o, true))
      continue;
    for (std::uint32_t p : px) out[p] = 1;
  }
  return out;
}

bool lying_colour_bar(const PixelCluster& cluster, const std::vector<float>& colour_d2,
                      const TableGeometry& t, const GroundingOptions& o) {
  if (!(o.flat_bar_min_aspect > 0.0) || colour_d2.empty() || cluster.pixels.empty()) return false;
  // Of object colour: the median pixel is not of the table's colour.
  std::vector<float> d2(cluster.pixels.size());
  for (std::size_t k = 0; k < d2.size(); ++k) d2[k] = colour_d2[cluster.pixels[k]];
  std::nth_element(d2.begin(), d2.begin() + static_cast<std::ptrdiff_t>(d2.size() / 2), d2.end());
  if (!(static_cast<double>(d2[d2.size() / 2]) > o.table_colour_sigmas * o.table_colour_sigmas))
    return false;
  const std::optional<double> width_m = bar_width_m(cluster.pixels, t, o, false);
  // Lying: a bar on the table is no higher than it is wide (a marker's, a pen's or a tube's
  // cross-section), plus the height threshold for the depth noise at its top.
  return width_m && top_quantile_m(cluster, t) <= *width_m + o.min_height_m;
}

std::vector<std::uint8_t> outside_of(const std::vector<std::uint8_t>& mask, int width_px,
                                     int height_px, int closing_px,
                                     std::vector<std::uint8_t>* closed_out) {
  const int W = width_px, H = height_px;
  // Computed on the mask's bounding box plus a margin of 2 closing_px + 2 (the same result as on
  // the whole image): the closing does not reach the margin's outer ring (it stays within
  // closing_px of the box, so the erosion's border rule at an inner crop edge meets only pixels
  // that are off after the dilation), and every pixel beyond the box is off and 4-connected to
  // the image border, so a component of the crop that touches the crop's edge is outside and one
  // that does not is enclosed as in the whole image.
  const int margin = 2 * std::max(0, closing_px) + 2;
  const std::optional<CandidateCrop> box = candidate_crop(mask, W, H, margin);
  std::vector<std::uint8_t> out(static_cast<std::size_t>(W) * H, 1);
  if (closed_out) closed_out->assign(static_cast<std::size_t>(W) * H, 0);
  if (!box) return out;
  const CandidateCrop& c = *box;
  cv::Mat closed(c.ch, c.cw, CV_8U);
  for (int y = 0; y < c.ch; ++y) {
    const std::uint8_t* src = mask.data() + c.full(0, y);
    std::uint8_t* dst = closed.ptr<std::uint8_t>(y);
    for (int x = 0; x < c.cw; ++x) dst[x] = src[x] ? 1 : 0;
  }
  if (closing_px > 0)
    cv::morphologyEx(closed, closed, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_RECT,
                                               cv::Size(2 * closing_px + 1, 2 * closing_px + 1)));
  if (closed_out)
    for (int y = 0; y < c.ch; ++y)
      std::copy_n(closed.ptr<std::uint8_t>(y), c.cw, closed_out->data() + c.full(0, y));
  // The open pixels' 4-connected components from their runs (components.cpp; speed: no label
  // image), those with a run on the crop's edge outside; the closed mask is not.
  const cv::Mat open = closed == 0;
  std::vector<MaskRun> runs =
      joined_mask_runs(open.ptr<std::uint8_t>(0), open.step[0], 0, 0, c.cw, c.ch, 4);
  std::vector<int> label;
  const int n = label_by_first_run(runs, label);
  std::vector<std::uint8_t> border(static_cast<std::size_t>(n), 0);
  for (std::size_t k = 0; k < runs.size(); ++k)
    if (runs[k].y == 0 || runs[k].y == c.ch - 1 || runs[k].x0 == 0 || runs[k].x1 == c.cw)
      border[static_cast<std::size_t>(label[k])] = 1;
  for (int y = 0; y < c.ch; ++y) std::fill_n(out.data() + c.full(0, y), c.cw, 0);
  for (std::size_t k = 0; k < runs.size(); ++k)
    if (border[static_cast<std::size_t>(label[k])])
      std::fill_n(out.data() + c.full(runs[k].x0, runs[k].y), runs[k].x1 - runs[k].x0, 1);
  return out;
}

namespace {

// A run's first pixel's index in the image (W wide) and on the crop c (c.cw wide).
std::size_t run_image_at(const MaskRun& run, int W) {
  return static_cast<std::size_t>(run.y) * static_cast<std::size_t>(W) +
         static_cast<std::size_t>(run.x0);
}
std::size_t run_crop_at(const MaskRun& run, const CandidateCrop& c) {
  return static_cast<std::size_t>(run.y - c.v0) * static_cast<std::size_t>(c.cw) +
         static_cast<std::size_t>(run.x0 - c.u0);
}

// enclosed_floors' heights: per enclosed component (the runs' labels 1 .. n - 1, on the crop c
// of the W wide image), the heights above the plane of its valid pixels in the floor's range
// [-plane_distance_m, min_height_m), in the image's order (the runs'), each computed once; those
// pixels marked 1 in in_range (c.cw x c.ch, all 0 before).
std::vector<std::vector<double>> enclosed_heights(
    const std::vector<MaskRun>& runs, const std::vector<int>& label, int n, const CandidateCrop& c,
    int W, const PointCloud& cloud, const std::vector<std::uint8_t>& valid,
    const CameraPlane& plane, double min_height_m, const GroundingOptions& o,
    std::vector<std::uint8_t>& in_range) {
  std::vector<std::vector<double>> heights(static_cast<std::size_t>(n));
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const std::size_t k0 = run_image_at(runs[r], W), j0 = run_crop_at(runs[r], c);
    for (int x = 0; x < runs[r].x1 - runs[r].x0; ++x) {
      const std::size_t k = k0 + static_cast<std::size_t>(x);
      if (!valid[k]) continue;
      const double h = plane.n_cam.dot(cloud.points.col(static_cast<Eigen::Index>(k))) + plane.d;
      if (!(h >= -o.plane_distance_m && h < min_height_m)) continue;
      in_range[j0 + static_cast<std::size_t>(x)] = 1;
      heights[static_cast<std::size_t>(label[r])].push_back(h);
    }
  }
  return heights;
}

}  // namespace

std::vector<std::uint8_t> enclosed_floors(const std::vector<std::uint8_t>& candidate,
                                          const PointCloud& cloud,
                                          const std::vector<std::uint8_t>& valid,
                                          const CameraPlane& plane, double min_height_m,
                                          const GroundingOptions& o) {
  const int W = cloud.width_px, H = cloud.height_px;
  const std::vector<std::uint8_t> outside = outside_of(candidate, W, H, o.link_radius_px);
  std::vector<std::uint8_t> enclosed_px(static_cast<std::size_t>(W) * H, 0);
  {
    // Neither (branch-free; through raw pointers, which the compiler vectorizes).
    const std::uint8_t* __restrict cand = candidate.data();
    const std::uint8_t* __restrict out = outside.data();
    std::uint8_t* __restrict enc = enclosed_px.data();
    for (std::size_t k = 0; k < enclosed_px.size(); ++k)
      enc[k] = static_cast<std::uint8_t>((cand[k] | out[k]) == 0);
  }
  std::vector<std::uint8_t> out(static_cast<std::size_t>(W) * H, 0);
  // Labelled inside the enclosed pixels' bounding box only, from their runs (components.cpp;
  // every use is per component, so the numbering does not matter; speed: no label image).
  const std::optional<CandidateCrop> box = candidate_crop(enclosed_px, W, H, 0);
  if (!box) return out;
  const CandidateCrop& c = *box;
  std::vector<MaskRun> runs = joined_mask_runs(enclosed_px.data(), static_cast<std::size_t>(W),
                                               c.u0, c.v0, c.u0 + c.cw, c.v0 + c.ch, 4);
  std::vector<int> label;
  const int n = label_by_first_run(runs, label);
  // Per enclosed component: the heights of its valid pixels in the floor's range, those pixels
  // marked on the crop (enclosed_heights).
  std::vector<std::uint8_t> in_range(static_cast<std::size_t>(c.cw) * c.ch, 0);
  std::vector<std::vector<double>> heights =
      enclosed_heights(runs, label, n, c, W, cloud, valid, plane, min_height_m, o, in_range);
  // A floor stands above the table (median at least floor_min_height_factor x its noise); the
  // table seen through a handle or a gap between objects does not.
  std::vector<std::uint8_t> is_floor(static_cast<std::size_t>(n), 0);
  for (int l = 1; l < n; ++l) {
    std::vector<double>& h = heights[static_cast<std::size_t>(l)];
    if (h.empty()) continue;
    std::nth_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(h.size() / 2), h.end());
    is_floor[static_cast<std::size_t>(l)] =
        h[h.size() / 2] >= o.floor_min_height_factor * plane.noise_m ? 1 : 0;
  }
  for (std::size_t r = 0; r < runs.size(); ++r)
    if (is_floor[static_cast<std::size_t>(label[r])])
      std::copy_n(in_range.data() + run_crop_at(runs[r], c), runs[r].x1 - runs[r].x0,
                  out.data() + run_image_at(runs[r], W));
  return out;
}

void fill_enclosed_floors(std::vector<int>& labels, const std::vector<std::uint8_t>& floors,
                          const TableGeometry& t, const GroundingOptions& o) {
  const int W = t.cloud_cam.width_px, H = t.cloud_cam.height_px;
  // The unlabelled floor pixels, ascending (the image's rows in order): every pass below visits
  // them only, not their bounding box (speed; the same pixels in the same order). The floor mask
  // is mostly zeros: eight of its bytes are tested at once.
  std::vector<std::uint32_t> open_px;
  const std::size_t n_px = floors.size();
  for (std::size_t i0 = 0; i0 < n_px; i0 += 8) {
    if (i0 + 8 <= n_px) {
      std::uint64_t eight;
      std::memcpy(&eight, floors.data() + i0, sizeof eight);
      if (eight == 0) continue;
    }
    for (std::size_t i = i0; i < std::min(n_px, i0 + 8); ++i)
      if (floors[i] && labels[i] < 0) open_px.push_back(static_cast<std::uint32_t>(i));
  }
  if (open_px.empty()) return;  // nothing to do
  // The floor pieces are labelled inside the bounding box of those pixels only (every use below
  // is per piece, so the pieces' numbering does not matter).
  int u0 = W, u1 = -1;
  for (std::uint32_t i : open_px) {
    const int u = static_cast<int>(i % static_cast<std::uint32_t>(W));
    u0 = std::min(u0, u), u1 = std::max(u1, u);
  }
  const int v0 = static_cast<int>(open_px.front() / static_cast<std::uint32_t>(W)),
            v1 = static_cast<int>(open_px.back() / static_cast<std::uint32_t>(W));
  cv::Mat mask = cv::Mat::zeros(v1 - v0 + 1, u1 - u0 + 1, CV_8U), comp;
  for (std::uint32_t i : open_px)
    mask.at<std::uint8_t>(static_cast<int>(i / static_cast<std::uint32_t>(W)) - v0,
                          static_cast<int>(i % static_cast<std::uint32_t>(W)) - u0) = 1;
  const int n = connected_components(mask, comp, 4);  // (components.cpp; speed)
  // Piece of full-image pixel (u, v) inside the box (0: none).
  auto piece = [&](int u, int v) { return comp.at<int>(v - v0, u - u0); };
  // Per floor piece: how many of its 4-neighbours each label holds. Neighbouring pixels mostly
  // count the same (piece, label) pair, so the last pair's counter is kept (speed: a map look-up
  // per labelled neighbour otherwise; the same counts).
  std::vector<std::map<int, std::size_t>> border(static_cast<std::size_t>(n));
  int last_l = -1, last_q = -1;
  std::size_t* last_count = nullptr;
  for (std::uint32_t i : open_px) {
    const int u = static_cast<int>(i % static_cast<std::uint32_t>(W)),
              v = static_cast<int>(i / static_cast<std::uint32_t>(W));
    const int l = piece(u, v);
    for (const auto& [du, dv] :
         {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
      if (u + du < 0 || u + du >= W || v + dv < 0 || v + dv >= H) continue;
      const int q = labels[static_cast<std::size_t>((v + dv) * W + u + du)];
      if (q < 0) continue;
      if (l != last_l || q != last_q) {
        last_l = l, last_q = q;
        last_count = &border[static_cast<std::size_t>(l)][q];
      }
      ++*last_count;
    }
  }
  std::vector<int> joins(static_cast<std::size_t>(n), -1);
  for (int l = 1; l < n; ++l) {
    std::size_t total = 0, best_n = 0;
    for (const auto& [q, k] : border[static_cast<std::size_t>(l)]) {
      total += k;
      if (k > best_n) best_n = k, joins[static_cast<std::size_t>(l)] = q;
    }
    if (static_cast<double>(best_n) < o.floor_enclosing_fraction * static_cast<double>(total))
      joins[static_cast<std::size_t>(l)] = -1;
  }
  // The footprint (hull on the table) of each wall a floor joins: a floor pixel whose point lies
  // outside it is not that object's inside (a reading through the opening at the table's height
  // far behind the wall, on a real frame).
  std::map<int, std::vector<std::uint32_t>> wall_px;  // the joined walls' pixels, ascending
  for (int l = 1; l < n; ++l)
    if (joins[static_cast<std::size_t>(l)] >= 0) wall_px[joins[static_cast<std::size_t>(l)]];
  if (wall_px.empty()) return;
  // One pass over the image for all the walls (not one per wall), by label value up to the
  // largest wall's.
  const std::size_t max_wall = static_cast<std::size_t>(wall_px.rbegin()->first);
  std::vector<std::vector<std::uint32_t>*> wall_of(max_wall + 1, nullptr);
  for (auto& [q, px] : wall_px) wall_of[static_cast<std::size_t>(q)] = &px;
  for_each_labelled(labels, [&](std::size_t i) {
    if (static_cast<std::size_t>(labels[i]) <= max_wall &&
        wall_of[static_cast<std::size_t>(labels[i])])
      wall_of[static_cast<std::size_t>(labels[i])]->push_back(static_cast<std::uint32_t>(i));
  });
  // Each joined wall's footprint by label value (a map look-up per floor pixel otherwise).
  std::vector<std::optional<HullTest>> footprint_of(max_wall + 1);
  for (const auto& [q, wall] : wall_px) {
    Eigen::Matrix2Xd foot(2, static_cast<Eigen::Index>(wall.size()));
    for (std::size_t k = 0; k < wall.size(); ++k)
      foot.col(static_cast<Eigen::Index>(k)) = t.on_table(wall[k]);
    footprint_of[static_cast<std::size_t>(q)].emplace(approximate_hull(foot));
  }
  for (std::uint32_t i : open_px) {
    const int q =
        joins[static_cast<std::size_t>(piece(static_cast<int>(i % static_cast<std::uint32_t>(W)),
                                             static_cast<int>(i / static_cast<std::uint32_t>(W))))];
    if (q >= 0 && footprint_of[static_cast<std::size_t>(q)]->inside(t.on_table(i))) labels[i] = q;
  }
}

TableGeometry::TableGeometry(const PointCloud& cloud, const CameraPlane& plane,
                             const CameraModel& camera)
    : cloud_cam(cloud),
      n_cam(plane.n_cam),
      d_m(plane.d),
      fx_px(camera.K(0, 0)),
      fy_px(camera.K(1, 1)),
      cx_px(camera.K(0, 2)),
      cy_px(camera.K(1, 2)) {
  e1 = (std::abs(n_cam.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
           .cross(n_cam)
           .normalized();
  e2 = n_cam.cross(e1);
}

double TableGeometry::height_m(std::uint32_t px) const {
  return n_cam.dot(cloud_cam.points.col(px)) + d_m;
}

namespace {
#if TASC_AVX2_DISPATCH
// The points of pixels px[0..3], gathered into their coordinates per lane.
TASC_AVX2 inline void gather_points_avx2(const double* points, const std::uint32_t* px, __m256d& x,
                                         __m256d& y, __m256d& z) {
  const __m256i i = _mm256_cvtepu32_epi64(_mm_loadu_si128(reinterpret_cast<const __m128i*>(px)));
  const __m256i first = _mm256_add_epi64(_mm256_add_epi64(i, i), i);  // 3 px: the point's x
  x = _mm256_i64gather_pd(points, first, 8);
  y = _mm256_i64gather_pd(points + 1, first, 8);
  z = _mm256_i64gather_pd(points + 2, first, 8);
}
// heights_of 4 pixels per AVX2 step, each lane height_m's operations (the dot, then + d). Returns
// the number done (a multiple of 4).
TASC_AVX2 std::size_t heights_avx2(const TableGeometry& t, const std::uint32_t* px, std::size_t n,
                                   double* out) {
  const double* points = t.cloud_cam.points.data();
  const __m256d d = _mm256_set1_pd(t.d_m);
  std::size_t k = 0;
  for (; k + 4 <= n; k += 4) {
    __m256d x, y, z;
    gather_points_avx2(points, px + k, x, y, z);
    _mm256_storeu_pd(out + k, _mm256_add_pd(dot3_avx2(t.n_cam, x, y, z), d));
  }
  return k;
}
// cluster_of's values of pixels px[0..n) 4 per AVX2 step, each lane the scalar operations: the
// heights (height_m), areas (area_m2: (z / fx) (z / fy)) and feet (on_table: e1's and e2's dots,
// into `foot`, a 2 x n column-major matrix's data). Returns the number done (a multiple of 4).
TASC_AVX2 std::size_t pixel_values_avx2(const TableGeometry& t, const std::uint32_t* px,
                                        std::size_t n, double* height, double* area, double* foot) {
  const double* points = t.cloud_cam.points.data();
  const __m256d d = _mm256_set1_pd(t.d_m), fx = _mm256_set1_pd(t.fx_px),
                fy = _mm256_set1_pd(t.fy_px);
  std::size_t k = 0;
  for (; k + 4 <= n; k += 4) {
    __m256d x, y, z;
    gather_points_avx2(points, px + k, x, y, z);
    _mm256_storeu_pd(height + k, _mm256_add_pd(dot3_avx2(t.n_cam, x, y, z), d));
    _mm256_storeu_pd(area + k, _mm256_mul_pd(_mm256_div_pd(z, fx), _mm256_div_pd(z, fy)));
    const __m256d f1 = dot3_avx2(t.e1, x, y, z), f2 = dot3_avx2(t.e2, x, y, z);
    // (f1, f2) per pixel, in pixel order: lo (a0 b0 a2 b2), hi (a1 b1 a3 b3).
    const __m256d lo = _mm256_unpacklo_pd(f1, f2), hi = _mm256_unpackhi_pd(f1, f2);
    _mm256_storeu_pd(foot + 2 * k, _mm256_permute2f128_pd(lo, hi, 0x20));
    _mm256_storeu_pd(foot + 2 * k + 4, _mm256_permute2f128_pd(lo, hi, 0x31));
  }
  return k;
}
#endif
}  // namespace

void heights_of(const TableGeometry& t, const std::uint32_t* px, std::size_t n, double* out) {
  std::size_t k = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) k = heights_avx2(t, px, n, out);
#endif
  for (; k < n; ++k) out[k] = t.height_m(px[k]);
}

Eigen::Vector2d TableGeometry::on_table(std::uint32_t px) const {
  const Eigen::Vector3d p = cloud_cam.points.col(px);
  return Eigen::Vector2d(e1.dot(p), e2.dot(p));
}

Eigen::Vector2d TableGeometry::ray_on_table(std::uint32_t px) const {
  const int W = cloud_cam.width_px;
  const Eigen::Vector3d ray(
      (static_cast<double>(px % static_cast<std::uint32_t>(W)) - cx_px) / fx_px,
      (static_cast<double>(px / static_cast<std::uint32_t>(W)) - cy_px) / fy_px, 1.0);
  const Eigen::Vector3d p = (-d_m / n_cam.dot(ray)) * ray;
  return Eigen::Vector2d(e1.dot(p), e2.dot(p));
}

namespace {

// std::lround(x) for |x| < 2^52 without the library call (speed: seen_beyond runs per cell of
// seen_through_rim's grid): x - trunc(x) is exact there, and a half rounds away from zero.
// Returns false for larger |x| and NaN, whose lround would lie outside any image as well.
bool lround_small(double x, long& out) {
  if (!(std::abs(x) < kRoundExactBelow)) return false;
  const long t = static_cast<long>(x);  // towards zero
  const double frac = x - static_cast<double>(t);
  out = t + (frac >= 0.5 ? 1 : 0) - (frac <= -0.5 ? 1 : 0);
  return true;
}

}  // namespace

bool TableGeometry::seen_beyond(const Eigen::Vector2d& xy, double height_m,
                                double tolerance_m) const {
  const Eigen::Vector3d p = xy.x() * e1 + xy.y() * e2 + (height_m - d_m) * n_cam;
  if (!(p.z() > 0.0)) return false;
  long u = 0, v = 0;
  if (!lround_small(fx_px * p.x() / p.z() + cx_px, u) ||
      !lround_small(fy_px * p.y() / p.z() + cy_px, v))
    return false;  // far outside the image
  if (u < 0 || v < 0 || u >= cloud_cam.width_px || v >= cloud_cam.height_px) return false;
  const double z = cloud_cam.points(2, static_cast<Eigen::Index>(v * cloud_cam.width_px + u));
  return std::isfinite(z) && z > p.z() + tolerance_m;
}

namespace {
// block_hidden_cells' cells along one grid axis: cell k's point has the products `var` (three
// arrays: its x, y and z, at var[0][k], var[1][k], var[2][k]) of the axis that varies and `fixed`
// of the other, and is (var + fixed) + c n per component (IEEE addition commutes: the same sums
// as seen_beyond's (x e1 + y e2) + c n). Sets out[k * stride] for each of the `count` cells not
// seen beyond (seen_beyond's test, tolerance_m); from cell `from` on.
struct CellRun {
  std::array<const double*, 3> var;
  Eigen::Vector3d fixed;
  int count = 0;
  std::uint8_t* out = nullptr;
  std::ptrdiff_t stride = 1;
};
void hidden_cells_from(const TableGeometry& t, const Eigen::Vector3d& cn, double tolerance_m,
                       const CellRun& r, int from) {
  const int W = t.cloud_cam.width_px, H = t.cloud_cam.height_px;
  const double* points = t.cloud_cam.points.data();
  for (int k = from; k < r.count; ++k) {
    const double pz = (r.var[2][k] + r.fixed.z()) + cn.z();
    long u = 0, v = 0;
    const bool seen =
        pz > 0.0 &&
        lround_small(t.fx_px * ((r.var[0][k] + r.fixed.x()) + cn.x()) / pz + t.cx_px, u) &&
        lround_small(t.fy_px * ((r.var[1][k] + r.fixed.y()) + cn.y()) / pz + t.cy_px, v) &&
        u >= 0 && v >= 0 && u < W && v < H && [&] {
          const double z = points[3 * static_cast<std::size_t>(v * W + u) + 2];
          return std::isfinite(z) && z > pz + tolerance_m;
        }();
    if (!seen) r.out[k * r.stride] = 1;
  }
}
#if TASC_AVX2_DISPATCH
// |x| per lane: the sign bit cleared (as std::abs; NaN stays NaN).
TASC_AVX2 inline __m256d abs_pd(__m256d x) {
  return _mm256_and_pd(x, _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL)));
}
// lround_small per lane where |x| < 2^52 (`ok` cleared elsewhere): the truncation, +1 from a
// fraction of 0.5 up, -1 from -0.5 down, in doubles (exact below 2^52).
TASC_AVX2 inline __m256d lround_small_avx2(__m256d x, __m256d& ok) {
  const __m256d one = _mm256_set1_pd(1.0);
  ok = _mm256_and_pd(ok, _mm256_cmp_pd(abs_pd(x), _mm256_set1_pd(kRoundExactBelow), _CMP_LT_OQ));
  const __m256d tr = _mm256_round_pd(x, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC);
  const __m256d frac = _mm256_sub_pd(x, tr);
  return _mm256_sub_pd(
      _mm256_add_pd(tr, _mm256_and_pd(_mm256_cmp_pd(frac, _mm256_set1_pd(0.5), _CMP_GE_OQ), one)),
      _mm256_and_pd(_mm256_cmp_pd(frac, _mm256_set1_pd(-0.5), _CMP_LE_OQ), one));
}
// hidden_cells_from's test 4 cells per AVX2 step, each lane its operations: the point's sums, the
// projection (f p / z + c), lround_small (lround_small_avx2), the bounds, the depth gathered where
// all hold, isfinite and the comparison. Returns the number of cells done (a multiple of 4).
TASC_AVX2 int hidden_cells_avx2(const TableGeometry& t, const Eigen::Vector3d& cn,
                                double tolerance_m, const CellRun& r) {
  const __m256d zero = _mm256_setzero_pd(),
                inf = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  const __m256d fix_x = _mm256_set1_pd(r.fixed.x()), fix_y = _mm256_set1_pd(r.fixed.y()),
                fix_z = _mm256_set1_pd(r.fixed.z()), cn_x = _mm256_set1_pd(cn.x()),
                cn_y = _mm256_set1_pd(cn.y()), cn_z = _mm256_set1_pd(cn.z());
  const __m256d fx = _mm256_set1_pd(t.fx_px), fy = _mm256_set1_pd(t.fy_px),
                cx = _mm256_set1_pd(t.cx_px), cy = _mm256_set1_pd(t.cy_px),
                width = _mm256_set1_pd(t.cloud_cam.width_px),
                height = _mm256_set1_pd(t.cloud_cam.height_px), tol = _mm256_set1_pd(tolerance_m);
  const __m128i two = _mm_set1_epi32(2);
  const double* points = t.cloud_cam.points.data();
  int k = 0;
  for (; k + 4 <= r.count; k += 4) {
    const __m256d px = _mm256_add_pd(_mm256_add_pd(_mm256_loadu_pd(r.var[0] + k), fix_x), cn_x);
    const __m256d py = _mm256_add_pd(_mm256_add_pd(_mm256_loadu_pd(r.var[1] + k), fix_y), cn_y);
    const __m256d pz = _mm256_add_pd(_mm256_add_pd(_mm256_loadu_pd(r.var[2] + k), fix_z), cn_z);
    __m256d ok = _mm256_cmp_pd(pz, zero, _CMP_GT_OQ);
    const __m256d u =
        lround_small_avx2(_mm256_add_pd(_mm256_div_pd(_mm256_mul_pd(fx, px), pz), cx), ok);
    const __m256d v =
        lround_small_avx2(_mm256_add_pd(_mm256_div_pd(_mm256_mul_pd(fy, py), pz), cy), ok);
    ok = _mm256_and_pd(
        ok, _mm256_and_pd(_mm256_cmp_pd(u, zero, _CMP_GE_OQ), _mm256_cmp_pd(v, zero, _CMP_GE_OQ)));
    ok = _mm256_and_pd(ok, _mm256_and_pd(_mm256_cmp_pd(u, width, _CMP_LT_OQ),
                                         _mm256_cmp_pd(v, height, _CMP_LT_OQ)));
    // The pixel v W + u (exact: integers far below 2^31 where ok), its depth 3 (v W + u) + 2.
    const __m128i at =
        _mm256_cvttpd_epi32(_mm256_and_pd(_mm256_add_pd(_mm256_mul_pd(v, width), u), ok));
    const __m128i z_at = _mm_add_epi32(_mm_add_epi32(_mm_add_epi32(at, at), at), two);
    const __m256d z = _mm256_mask_i32gather_pd(zero, points, z_at, ok, 8);
    const __m256d seen =
        _mm256_and_pd(ok, _mm256_and_pd(_mm256_cmp_pd(abs_pd(z), inf, _CMP_LT_OQ),
                                        _mm256_cmp_pd(z, _mm256_add_pd(pz, tol), _CMP_GT_OQ)));
    const int bits = _mm256_movemask_pd(seen);
    for (int lane = 0; lane < 4; ++lane)
      if (!(bits & (1 << lane))) r.out[(k + lane) * r.stride] = 1;
  }
  return k;
}
// round_to_pixel's AVX2 lanes (lround_small_avx2 on 4 values per step, every lane ok at first,
// as hidden_cells_avx2 calls it). Returns the number of values done (a multiple of 4).
TASC_AVX2 std::size_t round_to_pixel_avx2(const double* x, std::size_t n, long* out,
                                          std::uint8_t* ok) {
  const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  std::size_t k = 0;
  for (; k + 4 <= n; k += 4) {
    __m256d lane_ok = all;
    alignas(32) double rounded[4];
    _mm256_store_pd(rounded, lround_small_avx2(_mm256_loadu_pd(x + k), lane_ok));
    const int bits = _mm256_movemask_pd(lane_ok);
    for (std::size_t lane = 0; lane < 4; ++lane) {
      ok[k + lane] = (bits >> lane) & 1 ? 1 : 0;
      out[k + lane] = ok[k + lane] ? static_cast<long>(rounded[lane]) : 0;
    }
  }
  return k;
}
#endif
}  // namespace

void round_to_pixel(const double* x, std::size_t n, long* out, std::uint8_t* ok) {
  std::size_t k = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) k = round_to_pixel_avx2(x, n, out, ok);
#endif
  for (; k < n; ++k) {
    long r = 0;
    ok[k] = lround_small(x[k], r) ? 1 : 0;
    out[k] = ok[k] ? r : 0;
  }
}

void block_hidden_cells(const TableGeometry& t, const Eigen::Vector4d& box, double cell_m, int pad,
                        int gw, int gh, double height_m, double tolerance_m,
                        std::vector<std::uint8_t>& blocked) {
  // seen_beyond's point x e1 + y e2 + (height_m - d) n is ((x e1 + y e2) + c n) per component:
  // the products x e1 once per column and y e2 once per row (coordinate by coordinate), c n once
  // (the same products and sums as per cell; speed: the call per cell was most of
  // seen_through_rim's own work, callgrind). A cell already set is set either way (the test has
  // no other effect), so every cell but the border ring is tested, 4 at a time with AVX2.
  if (gw < 3 || gh < 3) return;  // no cell inside the border ring
  const double c = height_m - t.d_m;
  const Eigen::Vector3d cn = c * t.n_cam;
  std::vector<double> xe1(3 * static_cast<std::size_t>(gw)), ye2(3 * static_cast<std::size_t>(gh));
  for (int i = 0; i < gw; ++i) {
    const Eigen::Vector3d a = (box(0) + (i - pad + 0.5) * cell_m) * t.e1;
    for (int e = 0; e < 3; ++e) xe1[static_cast<std::size_t>(e * gw + i)] = a(e);
  }
  for (int j = 0; j < gh; ++j) {
    const Eigen::Vector3d a = (box(1) + (j - pad + 0.5) * cell_m) * t.e2;
    for (int e = 0; e < 3; ++e) ye2[static_cast<std::size_t>(e * gh + j)] = a(e);
  }
#if TASC_AVX2_DISPATCH
  const bool avx2 = cpu::use_avx2();
#endif
  auto run = [&](const CellRun& r) {
    int from = 0;
#if TASC_AVX2_DISPATCH
    if (avx2) from = hidden_cells_avx2(t, cn, tolerance_m, r);
#endif
    hidden_cells_from(t, cn, tolerance_m, r, from);
  };
  // The inner loop along the grid axis nearer the image's rows (the depth readings it looks up
  // lie near each other in memory; speed).
  // The cells from 1 to n_var - 2 along the axis of `var` (n_var values per coordinate) at cell
  // `at` of the other axis (`fixed`, n_fixed per coordinate).
  auto along = [&](const std::vector<double>& var, int n_var, const std::vector<double>& fixed,
                   int n_fixed, int at, std::uint8_t* out, std::ptrdiff_t stride) {
    const auto of = [](const std::vector<double>& a, int n, int e, int k) {
      return &a[static_cast<std::size_t>(e) * static_cast<std::size_t>(n) +
                static_cast<std::size_t>(k)];
    };
    run({{of(var, n_var, 0, 1), of(var, n_var, 1, 1), of(var, n_var, 2, 1)},
         Eigen::Vector3d(*of(fixed, n_fixed, 0, at), *of(fixed, n_fixed, 1, at),
                         *of(fixed, n_fixed, 2, at)),
         n_var - 2,
         out,
         stride});
  };
  if (std::abs(t.e1.x()) >= std::abs(t.e2.x())) {
    for (int j = 1; j + 1 < gh; ++j)
      along(xe1, gw, ye2, gh, j, &blocked[static_cast<std::size_t>(j * gw + 1)], 1);
  } else {
    for (int i = 1; i + 1 < gw; ++i)
      along(ye2, gh, xe1, gw, i, &blocked[static_cast<std::size_t>(gw + i)], gw);
  }
}

std::vector<ColourCutObject> union_of_cuts(const std::vector<ColourCutObject>& a,
                                           const std::vector<ColourCutObject>& b) {
  std::vector<ColourCutObject> out;
  out.reserve(a.size() + b.size());
  std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

double TableGeometry::area_m2(std::uint32_t px) const {
  const double z = cloud_cam.points(2, px);
  return (z / fx_px) * (z / fy_px);
}

ClusterSet make_clusters(const std::vector<int>& labels, const TableGeometry& t, int min_cluster_px,
                         const std::vector<int>* colour_cut) {
  // Pixels per label in an array indexed by label (labels are small: 0, 1, ... from the split),
  // in label order as a map would give them, empty labels skipped.
  const int max_label = labels.empty() ? -1 : *std::max_element(labels.begin(), labels.end());
  std::vector<std::vector<std::uint32_t>> groups(static_cast<std::size_t>(max_label + 1));
  for_each_labelled(labels, [&](std::size_t i) {
    groups[static_cast<std::size_t>(labels[i])].push_back(static_cast<std::uint32_t>(i));
  });
  ClusterSet out;
  for (std::size_t l = 0; l < groups.size(); ++l) {
    std::vector<std::uint32_t>& pixels = groups[l];
    if (pixels.empty()) continue;
    std::vector<ColourCutObject> cuts;
    if (colour_cut && l < colour_cut->size() && (*colour_cut)[l] >= 0)
      cuts = {{(*colour_cut)[l], static_cast<int>(l)}};
    if (static_cast<int>(pixels.size()) < min_cluster_px) {
      out.fragments.push_back(std::move(pixels));
      out.fragment_cuts.push_back(std::move(cuts));
      continue;
    }
    out.clusters.push_back(cluster_of(pixels, t));
    out.clusters.back().colour_cuts = std::move(cuts);
  }
  return out;
}

PixelCluster cluster_of(const std::vector<std::uint32_t>& pixels, const TableGeometry& t) {
  PixelCluster c;
  // add_pixel for every pixel, its box, top and area kept in locals (the same operations in the
  // same order; speed: a call per pixel that loaded and stored them in c, callgrind, session 17).
  // The heights, areas and feet first, 4 pixels per AVX2 step where the CPU has it
  // (pixel_values_avx2: the same operations per lane); then the top and the area in pixel order
  // and the box in integers (the least and greatest column and row: the same values; speed).
  const std::size_t n = pixels.size();
  const int W = t.cloud_cam.width_px;
  Eigen::Matrix2Xd foot(2, static_cast<Eigen::Index>(n));
  const std::unique_ptr<double[]> height(new double[n]), area(new double[n]);  // not zeroed
  std::size_t done = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2())
    done = pixel_values_avx2(t, pixels.data(), n, height.get(), area.get(), foot.data());
#endif
  for (std::size_t k = done; k < n; ++k) {
    height[k] = t.height_m(pixels[k]);
    area[k] = t.area_m2(pixels[k]);
    foot.col(static_cast<Eigen::Index>(k)) = t.on_table(pixels[k]);
  }
  int u0 = std::numeric_limits<int>::max(), v0 = u0, u1 = -1, v1 = -1;
  double top_m = -kInf, area_m2 = c.area_m2;
  for (std::size_t k = 0; k < n; ++k) {
    const int u = static_cast<int>(pixels[k] % static_cast<std::uint32_t>(W)),
              v = static_cast<int>(pixels[k] / static_cast<std::uint32_t>(W));
    u0 = std::min(u0, u), v0 = std::min(v0, v), u1 = std::max(u1, u), v1 = std::max(v1, v);
    top_m = std::max(top_m, height[k]);
    area_m2 += area[k];
  }
  c.box_px = n == 0 ? empty_box() : Eigen::Vector4d(u0, v0, u1, v1);
  c.top_m = top_m;
  c.area_m2 = area_m2;
  c.pixels = pixels;
  set_footprint(c, approximate_hull(foot));
  return c;
}

void set_colours(std::vector<PixelCluster>& clusters, const RgbImage& rgb, bool surfaces,
                 bool mean_lab) {
  if (rgb.rgb.empty()) return;
  for (PixelCluster& c : clusters) {
    if (c.pixels.empty()) continue;
    if (surfaces) c.surface = surface_colour(rgb, c.pixels);
    if (!mean_lab) continue;
    cv::Mat src(1, static_cast<int>(c.pixels.size()), CV_8UC3),
        lab(1, static_cast<int>(c.pixels.size()), CV_8UC3);
    for (std::size_t k = 0; k < c.pixels.size(); ++k)
      std::copy_n(&rgb.rgb[3 * static_cast<std::size_t>(c.pixels[k])], 3,
                  src.ptr<std::uint8_t>(0) + 3 * k);
    rgb_to_lab8(src.ptr<std::uint8_t>(0), c.pixels.size(), lab.ptr<std::uint8_t>(0));
    const cv::Scalar m = cv::mean(lab);
    c.lab = Eigen::Vector3d(m[0], m[1], m[2]);
  }
}

std::optional<double> InnerSurface::height_at(double rho_m) const {
  if (profile.empty() || rho_m < profile.front().x()) return std::nullopt;
  if (rho_m >= radius_m) return rim_m;
  // The block whose rho range holds rho_m: the last one starting at or before it.
  const auto it =
      std::upper_bound(profile.begin(), profile.end(), rho_m,
                       [](double r, const Eigen::Vector2d& block) { return r < block.x(); });
  return std::prev(it)->y();
}

InnerSurface inner_surface(const PixelCluster& c, const TableGeometry& t, double rim_m,
                           const GroundingOptions& o) {
  InnerSurface out;
  const FootprintCircle circle = footprint_circle(c.footprint, /*drop_outside=*/true);
  out.circular = circle.circular();
  if (!circle.round() || c.pixels.empty()) return out;
  out.axis = circle.centre;
  out.radius_m = circle.radius_m;
  out.rim_m = rim_m;
  // The camera is at height d_m above the table over its origin (on_table of the camera centre).
  const double opening_m = circle.radius_m * (1.0 - kMaxCircleResidual);
  std::vector<Eigen::Vector2d> inner;  // (rho, height)
  for (std::uint32_t px : c.pixels) {
    const double h = t.height_m(px);
    if (!(h < rim_m - o.min_height_m) || !(t.d_m > rim_m)) continue;
    const Eigen::Vector2d xy = t.on_table(px);
    const Eigen::Vector2d at_rim = xy * ((t.d_m - rim_m) / (t.d_m - h));  // the ray at rim height
    if ((at_rim - circle.centre).norm() >= opening_m) continue;
    inner.emplace_back((xy - circle.centre).norm(), h);
  }
  if (inner.size() < 3 ||
      static_cast<double>(inner.size()) < kMinInnerFraction * static_cast<double>(c.pixels.size()))
    return out;
  std::sort(inner.begin(), inner.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  // Pool adjacent violators: blocks (first rho, mean height, weight), merged while a block's mean
  // is below its predecessor's.
  struct Block {
    double rho, sum, n;
  };
  std::vector<Block> blocks;
  for (const Eigen::Vector2d& p : inner) {
    blocks.push_back({p.x(), p.y(), 1.0});
    while (blocks.size() > 1 && blocks.back().sum / blocks.back().n <
                                    blocks[blocks.size() - 2].sum / blocks[blocks.size() - 2].n) {
      const Block last = blocks.back();
      blocks.pop_back();
      blocks.back().sum += last.sum;
      blocks.back().n += last.n;
    }
  }
  for (const Block& b : blocks) out.profile.emplace_back(b.rho, b.sum / b.n);
  return out;
}

void support_heights(std::vector<PixelCluster>& clusters, const TableGeometry& t,
                     const GroundingOptions& o) {
  const int W = t.cloud_cam.width_px, H = t.cloud_cam.height_px;
  PixelOwners owner(static_cast<std::size_t>(W) * static_cast<std::size_t>(H), clusters);
  constexpr int kNextToPx = 2;  // "next to": within this many pixels in the image
  // Each cluster's top for the flat-top test (top_quantile_m), computed when first needed.
  std::vector<double> robust_top_m(clusters.size(), kInf);
  auto robust_top = [&](std::size_t b) {
    if (robust_top_m[b] == kInf) robust_top_m[b] = top_quantile_m(clusters[b], t);
    return robust_top_m[b];
  };
  std::vector<std::optional<InnerSurface>> inner_m(clusters.size());
  auto inner_surface_of = [&](std::size_t b) -> const InnerSurface& {
    if (!inner_m[b]) inner_m[b] = inner_surface(clusters[b], t, robust_top(b), o);
    return *inner_m[b];
  };
  // How far from `axis` a child reaches on the table: its footprint circle's farthest point when
  // round (its near side may be hidden by the container's wall), else its hull's farthest vertex.
  auto farthest_from = [](const PixelCluster& c, const Eigen::Vector2d& axis) {
    const FootprintCircle circle = footprint_circle(c.footprint);
    if (circle.round()) return (circle.centre - axis).norm() + circle.radius_m;
    double r = 0.0;
    for (const Eigen::Vector2d& v : c.footprint) r = std::max(r, (v - axis).norm());
    return r;
  };
  std::vector<std::uint8_t> may_support(clusters.size(), 0);
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    PixelCluster& child = clusters[k];
    if (child.pixels.empty()) continue;
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (std::uint32_t px : child.pixels) centroid += t.on_table(px);
    centroid /= static_cast<double>(child.pixels.size());
    // The clusters it may stand on: lower, their footprint holding its centroid (the first test
    // on each neighbour below, made first for every cluster: most have none, and then need no
    // neighbour heights; speed).
    bool any_support = false;
    for (std::size_t b = 0; b < clusters.size(); ++b) {
      const PixelCluster& base = clusters[b];
      may_support[b] = b != k && !base.pixels.empty() && !(base.top_m >= child.top_m) &&
                               base.footprint.size() >= 3 && inside_hull(base.footprint, centroid)
                           ? 1
                           : 0;
      any_support |= may_support[b] != 0;
    }
    if (!any_support) continue;
    // Its low end (5th percentile of its heights): nothing of a stacked child is seen below the
    // surface it stands on (an object beside a lower one shows its side or its inner floor).
    std::vector<double> own = pixel_heights_m(child, t);
    std::nth_element(own.begin(), own.begin() + own.size() / 20, own.end());
    const double low_m = own[own.size() / 20];
    // Its lowest reading but noise (1st percentile), for the hidden joint below.
    std::nth_element(own.begin(), own.begin() + own.size() / 100, own.begin() + own.size() / 20);
    const double lowest_m = own[own.size() / 100];
    // Heights of each other cluster's pixels next to the child (those it may stand on).
    std::map<int, std::vector<double>> next_to;
    std::map<int, std::vector<std::uint32_t>> contact_px;  // the same pixels, each once
    const int self = static_cast<int>(k);
    for (std::uint32_t px : child.pixels) {
      const int u = static_cast<int>(px % static_cast<std::uint32_t>(W)),
                v = static_cast<int>(px / static_cast<std::uint32_t>(W));
      // The window clipped to the image, row by row (most windows hold only the child's own
      // pixels and unowned ones: one comparison per pixel).
      const int du0 = std::max(-kNextToPx, -u), du1 = std::min(kNextToPx, W - 1 - u);
      for (int dv = std::max(-kNextToPx, -v); dv <= std::min(kNextToPx, H - 1 - v); ++dv) {
        const std::uint32_t row = static_cast<std::uint32_t>((v + dv) * W + u);
        for (int du = du0; du <= du1; ++du) {
          const std::uint32_t q = row + static_cast<std::uint32_t>(du);
          const int b = owner[q];
          if (b >= 0 && b != self && may_support[static_cast<std::size_t>(b)]) {
            next_to[b].push_back(t.height_m(q));
            contact_px[b].push_back(q);
          }
        }
      }
    }
    for (auto& [b, heights] : next_to) {
      const PixelCluster& base = clusters[static_cast<std::size_t>(b)];
      if (base.top_m >= child.top_m || base.footprint.size() < 3 ||
          !inside_hull(base.footprint, centroid))
        continue;
      const double top = robust_top(static_cast<std::size_t>(b));
      const InnerSurface& inside = inner_surface_of(static_cast<std::size_t>(b));
      if (inside.hollow() && (centroid - inside.axis).norm() < inside.radius_m) {
        // Nested: on the inner surface where it is as wide as the child.
        const std::optional<double> h = inside.height_at(farthest_from(child, inside.axis));
        if (h && std::min(*h, low_m) > child.base_m) {
          child.base_m = std::min(*h, low_m);
          child.support = -1;
        }
        continue;
      }
      std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
      const double h = heights[heights.size() / 2];
      if (h >= o.stacked_top_fraction * top && low_m >= h - o.min_height_m) {
        // The joint hidden: the support's surface next to the child is not a level top (its
        // wall: a can under a wider can seen from above, whose rim hides the joint and the lower
        // one's top) and nothing of either is seen between the support's top and the child's
        // lowest reading. The joint lies between the two; the middle is the estimate whose worst
        // error is least. Seen next to the child, a level top is what it stands on (h).
        double base_m = h;
        if (lowest_m > top + o.min_height_m) {
          std::vector<std::uint32_t>& q = contact_px[b];
          std::sort(q.begin(), q.end());
          q.erase(std::unique(q.begin(), q.end()), q.end());
          if (!level_contact(base, q, t)) base_m = 0.5 * (top + lowest_m);
        }
        if (base_m > child.base_m) {
          child.base_m = base_m;
          child.support = b;
        }
      } else if (!inside.circular && low_m >= top - o.min_height_m) {
        // Nothing of the child below the support's top: on its top, whose height is that of the
        // neighbours within stacked_top_fraction of it (not of its lower faces next to the child).
        std::vector<double> at_top;
        for (double x : heights)
          if (x >= o.stacked_top_fraction * top) at_top.push_back(x);
        if (at_top.empty()) continue;
        std::nth_element(at_top.begin(), at_top.begin() + at_top.size() / 2, at_top.end());
        if (at_top[at_top.size() / 2] > child.base_m) {
          child.base_m = at_top[at_top.size() / 2];
          child.support = b;
        }
      }
    }
  }
}

void return_support_surfaces(std::vector<PixelCluster>& clusters, const TableGeometry& t,
                             const GroundingOptions& o) {
  const int W = t.cloud_cam.width_px;
  for (PixelCluster& child : clusters) {
    if (child.support < 0 || child.pixels.empty()) continue;
    PixelCluster& support = clusters[static_cast<std::size_t>(child.support)];
    if (support.pixels.empty()) continue;
    // The child's pixels at its support's top: within min_height_m of base_m (the candidates' rule
    // for what is an object above a surface), on a mask over the child's image box.
    const int u0 = static_cast<int>(child.box_px(0)), v0 = static_cast<int>(child.box_px(1));
    const int bw = static_cast<int>(child.box_px(2)) - u0 + 1,
              bh = static_cast<int>(child.box_px(3)) - v0 + 1;
    std::vector<std::uint8_t> at_base(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh),
                                      0);
    auto cell = [&](std::uint32_t px) {
      return static_cast<std::size_t>(static_cast<int>(px / static_cast<std::uint32_t>(W)) - v0) *
                 static_cast<std::size_t>(bw) +
             static_cast<std::size_t>(static_cast<int>(px % static_cast<std::uint32_t>(W)) - u0);
    };
    // Only over the support (its footprint): a child's part beyond the support's edge (a rod's
    // end past the box it lies across) is the child's whatever its height.
    bool any = false;
    const HullTest in_support(support.footprint);
    for (std::uint32_t px : child.pixels)
      if (std::abs(t.height_m(px) - child.base_m) <= o.min_height_m &&
          in_support.inside(t.on_table(px))) {
        at_base[cell(px)] = 1;
        any = true;
      }
    if (!any) continue;
    // Of those, the ones on a surface to stand on (level_at) are the support's top; the others
    // (the foot of the child's own side faces, the contact's mixed windows) are no object by the
    // candidates' rule and leave the child.
    std::vector<std::uint32_t> kept, moved;
    for (std::uint32_t px : child.pixels) {
      if (!at_base[cell(px)]) {
        kept.push_back(px);
      } else if (level_at(at_base, u0, v0, bw, bh,
                          static_cast<int>(px % static_cast<std::uint32_t>(W)) - u0,
                          static_cast<int>(px / static_cast<std::uint32_t>(W)) - v0, t)) {
        moved.push_back(px);
      }
    }
    if (kept.size() == child.pixels.size() || kept.empty()) continue;
    std::vector<std::uint32_t> joined;
    joined.reserve(support.pixels.size() + moved.size());
    std::merge(support.pixels.begin(), support.pixels.end(), moved.begin(), moved.end(),
               std::back_inserter(joined));
    for (auto [c, px] : {std::pair<PixelCluster*, std::vector<std::uint32_t>*>{&child, &kept},
                         {&support, &joined}}) {
      PixelCluster r = cluster_of(*px, t);
      r.lab = c->lab;
      r.surface = c->surface;
      r.base_m = c->base_m;
      r.support = c->support;
      *c = std::move(r);
    }
  }
}

void join_support_remnants(std::vector<PixelCluster>& clusters, const TableGeometry& t,
                           const GroundingOptions& o) {
  if (!(o.crossed_gap_fraction > 0.0)) return;
  // Each cluster's top_quantile_m, computed when first needed and again after the cluster grows
  // (the same values as computing it at every use; speed: it was computed twice per pair).
  std::vector<double> top_of(clusters.size(), kInf);
  const auto robust_top = [&](std::size_t k) {
    if (top_of[k] == kInf) top_of[k] = top_quantile_m(clusters[k], t);
    return top_of[k];
  };
  for (std::size_t s = 0; s < clusters.size(); ++s) {
    PixelCluster& support = clusters[s];
    if (support.pixels.empty() || support.footprint.size() < 3) continue;
    const double top = robust_top(s);
    for (std::size_t p = 0; p < clusters.size(); ++p) {
      PixelCluster& piece = clusters[p];
      if (&piece == &support || piece.pixels.empty() || piece.support >= 0 ||
          piece.footprint.size() < 3 || piece.pixels.size() >= support.pixels.size() ||
          distinct_appearance(piece, support, o))
        continue;
      // More of the support's top (of either level of a two-level top: a scale's body beside its
      // platform): no part of it an object above that top (the candidates' rule).
      const double piece_top = robust_top(p);
      if (!(piece_top <= top + o.min_height_m)) continue;
      // What lies between them is under a child of the support or hidden by it.
      const std::vector<Eigen::Vector2d> joint = hull_of_both(support.footprint, piece.footprint);
      Eigen::Vector4d jb = empty_box();
      for (const Eigen::Vector2d& h : joint) grow_box(jb, h);
      const double height_m = std::min(top, piece_top);
      for (const PixelCluster& child : clusters) {
        if (child.support != static_cast<int>(s) || child.pixels.empty() ||
            gap_covered(support, piece, joint, jb, child, height_m, t, o) < o.crossed_gap_fraction)
          continue;
        join_clusters(support, piece);
        top_of[s] = kInf;  // grown (`top` above stays the value it had before, as it did)
        break;
      }
    }
  }
}

namespace {

// Lower's pixels within kNextToPx of upper's in the image, each once, as (x, y) in lower's image
// box (`in_lower`: lower's box_mask). is_support_of, stands_on_level_of.
constexpr int kNextToPx = 2;
std::vector<Eigen::Vector2i> contact_in_box(const PixelCluster& lower,
                                            const std::vector<std::uint8_t>& in_lower,
                                            const PixelCluster& upper, int width_px) {
  const int u0 = static_cast<int>(lower.box_px(0)), v0 = static_cast<int>(lower.box_px(1));
  const int bw = static_cast<int>(lower.box_px(2)) - u0 + 1,
            bh = static_cast<int>(lower.box_px(3)) - v0 + 1;
  auto cell = [&](int x, int y) {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(bw) + static_cast<std::size_t>(x);
  };
  std::vector<std::uint8_t> in_contact(in_lower.size(), 0);
  std::vector<Eigen::Vector2i> contact;
  const auto W = static_cast<std::uint32_t>(width_px);
  for (std::uint32_t px : upper.pixels) {
    const int u = static_cast<int>(px % W) - u0, v = static_cast<int>(px / W) - v0;
    for (int y = std::max(0, v - kNextToPx); y <= std::min(bh - 1, v + kNextToPx); ++y)
      for (int x = std::max(0, u - kNextToPx); x <= std::min(bw - 1, u + kNextToPx); ++x) {
        if (!in_lower[cell(x, y)] || in_contact[cell(x, y)]) continue;
        in_contact[cell(x, y)] = 1;
        contact.emplace_back(x, y);
      }
  }
  return contact;
}

// Over it: upper's footprint centroid (upper non-empty) inside lower's footprint.
bool centred_over(const PixelCluster& lower, const PixelCluster& upper, const TableGeometry& t) {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (std::uint32_t px : upper.pixels) centroid += t.on_table(px);
  centroid /= static_cast<double>(upper.pixels.size());
  return inside_hull(lower.footprint, centroid);
}

// rank_of's divisors: the 5th percentile (the lowest of an object seen, as the support tests take
// it) and the median.
constexpr std::size_t kLowRankDivisor = 20;
constexpr std::size_t kMedianRankDivisor = 2;

// The element of rank v.size() / divisor of `v` (reordered; v non-empty).
double rank_of(std::vector<double>& v, std::size_t divisor) {
  const std::size_t k = v.size() / divisor;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

bool is_support_of(const PixelCluster& lower, const PixelCluster& upper, const TableGeometry& t,
                   const GroundingOptions& o) {
  if (lower.pixels.empty() || upper.pixels.empty() || !(lower.top_m < upper.top_m) ||
      lower.footprint.size() < 3)
    return false;
  if (!centred_over(lower, upper, t)) return false;
  // The contact: lower's pixels within kNextToPx of upper's in the image, each once.
  const int W = t.cloud_cam.width_px;
  const int u0 = static_cast<int>(lower.box_px(0)), v0 = static_cast<int>(lower.box_px(1));
  const std::vector<std::uint8_t> in_lower = box_mask(lower, W);
  const std::vector<Eigen::Vector2i> contact = contact_in_box(lower, in_lower, upper, W);
  if (contact.empty()) return false;
  auto full = [&](int x, int y) { return static_cast<std::uint32_t>((v0 + y) * W + u0 + x); };
  // At lower's top (median contact height h at least stacked_top_fraction of its top).
  std::vector<double> hs;
  hs.reserve(contact.size());
  for (const Eigen::Vector2i& q : contact) hs.push_back(t.height_m(full(q.x(), q.y())));
  std::nth_element(hs.begin(), hs.begin() + static_cast<std::ptrdiff_t>(hs.size() / 2), hs.end());
  const double h = hs[hs.size() / 2];
  if (!(h >= o.stacked_top_fraction * top_quantile_m(lower, t))) return false;
  // Standing on h: nothing of upper seen more than min_height_m below it (5th height percentile),
  // and upper an object on that surface by the candidates' own rule (its median height at least
  // min_height_m above it), not more of one level surface.
  std::vector<double> own = pixel_heights_m(upper, t);
  if (!(rank_of(own, kLowRankDivisor) >= h - o.min_height_m)) return false;
  if (!(rank_of(own, kMedianRankDivisor) >= h + o.min_height_m)) return false;
  // Level: at at least half the contact pixels, lower's own surface (PCA normal of its points
  // within kNormalWindowPx) is tilted at most kMaxSupportTiltRad from the table's normal.
  if (!mostly_level(in_lower, lower, contact, t)) return false;
  // Not its inside: a bowl's or a mug's floor is level under the wall too, but seen through the
  // rim's opening.
  return seen_through_rim(lower, upper, top_quantile_m(upper, t), o.min_height_m, t) <
         o.hollow_inside_fraction;
}

bool stands_on_level_of(const PixelCluster& lower, const PixelCluster& upper,
                        const TableGeometry& t, const GroundingOptions& o) {
  // min_height_m steps the level search below: it must be a positive length.
  if (lower.pixels.empty() || upper.pixels.empty() || upper.area_m2 < o.min_visible_area_m2 ||
      !(lower.top_m < upper.top_m) || lower.footprint.size() < 3 ||
      !(o.min_height_m > 0.0 && std::isfinite(o.min_height_m)))
    return false;
  if (!centred_over(lower, upper, t)) return false;
  // Upper's 5th height percentile and median: a level L holds it when nothing of it is seen more
  // than min_height_m below L and it is an object above L (median at least L + min_height_m), so
  // L is at most hi_m, and only lower's pixels up to hi_m + min_height_m can count for it.
  std::vector<double> own = pixel_heights_m(upper, t);
  const double low_m = rank_of(own, kLowRankDivisor), median_m = rank_of(own, kMedianRankDivisor);
  const double dh = o.min_height_m;
  const double hi_m = std::min(low_m + dh, median_m - dh), reach_m = hi_m + dh;
  // The contact's heights (sorted), those up to reach_m.
  const int W = t.cloud_cam.width_px;
  const int u0 = static_cast<int>(lower.box_px(0)), v0 = static_cast<int>(lower.box_px(1));
  const int bw = static_cast<int>(lower.box_px(2)) - u0 + 1,
            bh = static_cast<int>(lower.box_px(3)) - v0 + 1;
  const std::vector<std::uint8_t> in_lower = box_mask(lower, W);
  std::vector<double> touch;
  for (const Eigen::Vector2i& q : contact_in_box(lower, in_lower, upper, W)) {
    const double h = t.height_m(static_cast<std::uint32_t>((v0 + q.y()) * W + u0 + q.x()));
    if (h <= reach_m) touch.push_back(h);
  }
  if (touch.empty() || touch.size() < static_cast<std::size_t>(std::max(1, o.min_contact_pairs)))
    return false;
  std::sort(touch.begin(), touch.end());
  // L lies within min_height_m of contact pixels, so only lower's pixels from the lowest contact
  // height - 2 min_height_m count for it; fewer than min_visible_area_m2 of them, level or not:
  // no level (the level test per pixel, a PCA of its window, is the costly part).
  const double from_m = touch.front() - 2.0 * dh;
  std::vector<std::uint32_t> band;
  double band_m2 = 0.0;
  for (std::uint32_t px : lower.pixels) {
    const double h = t.height_m(px);
    if (!(h >= from_m && h <= reach_m)) continue;  // (a NaN height is no level)
    band.push_back(px);
    band_m2 += t.area_m2(px);
  }
  if (band_m2 < o.min_visible_area_m2) return false;
  // Lower's level pixels in that band (level_at over its box mask): heights (sorted), areas.
  std::vector<std::pair<double, double>> level;
  for (std::uint32_t px : band)
    if (level_at(in_lower, u0, v0, bw, bh,
                 static_cast<int>(px % static_cast<std::uint32_t>(W)) - u0,
                 static_cast<int>(px / static_cast<std::uint32_t>(W)) - v0, t))
      level.emplace_back(t.height_m(px), t.area_m2(px));
  if (level.empty()) return false;
  std::sort(level.begin(), level.end());
  std::vector<double> cum(level.size() + 1, 0.0);
  for (std::size_t k = 0; k < level.size(); ++k) cum[k + 1] = cum[k] + level[k].second;
  const auto first_at = [&](double h) {
    return static_cast<std::size_t>(
        std::lower_bound(level.begin(), level.end(), std::make_pair(h, -kInf)) - level.begin());
  };
  const auto first_over = [&](double h) {
    return static_cast<std::size_t>(
        std::upper_bound(level.begin(), level.end(), std::make_pair(h, kInf)) - level.begin());
  };
  // Lower's levels: the modes of its level heights (mean shift with the median of the heights
  // within min_height_m, from starts min_height_m apart; it stops where the median stays). A level
  // holds upper when it is seen over at least min_visible_area_m2 (a surface an object of its own
  // could be seen on) within min_height_m of L, at least min_contact_pairs of the contact pixels
  // lie within min_height_m of L, and upper stands above it (above).
  constexpr int kMaxShiftSteps = 32;  // the median stays after a few steps; a bound, not a tuning
  for (double start_m = level.front().first; start_m <= level.back().first + dh; start_m += dh) {
    double at_m = start_m;
    for (int step = 0; step < kMaxShiftSteps; ++step) {
      const std::size_t a = first_at(at_m - dh), b = first_over(at_m + dh);
      if (a >= b) break;
      const double next_m = level[a + (b - a - 1) / 2].first;
      if (next_m == at_m) break;
      at_m = next_m;
    }
    if (!(low_m >= at_m - dh && median_m >= at_m + dh)) continue;
    const double area_m2 = cum[first_over(at_m + dh)] - cum[first_at(at_m - dh)];
    const auto touching = std::upper_bound(touch.begin(), touch.end(), at_m + dh) -
                          std::lower_bound(touch.begin(), touch.end(), at_m - dh);
    if (area_m2 >= o.min_visible_area_m2 && touching >= o.min_contact_pairs)
      // Not its inside (as is_support_of).
      return seen_through_rim(lower, upper, top_quantile_m(upper, t), o.min_height_m, t) <
             o.hollow_inside_fraction;
  }
  return false;
}

bool occluded_support_of(const PixelCluster& lower, const PixelCluster& upper,
                         const TableGeometry& t, const GroundingOptions& o) {
  // Lower an object by itself (the minimum visible area): a part of one object under an overhang
  // of it (a drill's handle under its body) is smaller.
  if (lower.pixels.empty() || upper.pixels.size() < 20 || lower.area_m2 < o.min_visible_area_m2)
    return false;
  // Upper floats over lower: nothing of it seen below lower's top (5th height percentile).
  std::vector<double> own = pixel_heights_m(upper, t);
  if (!(rank_of(own, kLowRankDivisor) >= top_quantile_m(lower, t) - o.min_height_m)) return false;
  // Upper's edge hides lower: lower's pixels within kNextToPx of upper's in the image, each once,
  // against the nearest upper reading next to it; most of them farther by a depth_step.
  const int W = t.cloud_cam.width_px;
  const int u0 = static_cast<int>(lower.box_px(0)), v0 = static_cast<int>(lower.box_px(1));
  const int bw = static_cast<int>(lower.box_px(2)) - u0 + 1,
            bh = static_cast<int>(lower.box_px(3)) - v0 + 1;
  const auto cell = [&](int x, int y) {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(bw) + static_cast<std::size_t>(x);
  };
  const auto z_of = [&](std::uint32_t px) {
    return t.cloud_cam.points(2, static_cast<Eigen::Index>(px));
  };
  // Per cell of lower's box: lower's depth there (NaN: not lower's), then the nearest upper
  // reading within kNextToPx (+inf: none).
  std::vector<double> z_lower(static_cast<std::size_t>(bw) * static_cast<std::size_t>(bh),
                              std::numeric_limits<double>::quiet_NaN());
  std::vector<double> z_upper(z_lower.size(), kInf);
  for (std::uint32_t px : lower.pixels)
    z_lower[cell(static_cast<int>(px % static_cast<std::uint32_t>(W)) - u0,
                 static_cast<int>(px / static_cast<std::uint32_t>(W)) - v0)] = z_of(px);
  for (std::uint32_t px : upper.pixels) {
    const int u = static_cast<int>(px % static_cast<std::uint32_t>(W)) - u0,
              v = static_cast<int>(px / static_cast<std::uint32_t>(W)) - v0;
    if (u < -kNextToPx || v < -kNextToPx || u >= bw + kNextToPx || v >= bh + kNextToPx) continue;
    for (int y = std::max(0, v - kNextToPx); y <= std::min(bh - 1, v + kNextToPx); ++y)
      for (int x = std::max(0, u - kNextToPx); x <= std::min(bw - 1, u + kNextToPx); ++x)
        if (!std::isnan(z_lower[cell(x, y)]))
          z_upper[cell(x, y)] = std::min(z_upper[cell(x, y)], z_of(px));
  }
  int pairs = 0, behind = 0;
  for (std::size_t k = 0; k < z_lower.size(); ++k) {
    if (std::isnan(z_lower[k]) || !std::isfinite(z_upper[k])) continue;
    ++pairs;
    if (z_lower[k] > z_upper[k] && depth_step(z_lower[k], z_upper[k], o)) ++behind;
  }
  return pairs >= o.min_contact_pairs && 2 * behind > pairs;
}

// nearest_gap_m: see perception_internal.hpp.
double nearest_gap_m(const PointCloud& cloud, const std::vector<std::uint32_t>& a, std::size_t sa,
                     const std::vector<std::uint32_t>& b, std::size_t sb) {
  auto point = [&](std::uint32_t px) -> Eigen::Vector3d { return cloud.points.col(px); };
  std::vector<std::uint32_t> bs;
  bs.reserve(b.size() / sb + 1);
  bool finite = true;
  for (std::size_t j = 0; j < b.size(); j += sb) {
    bs.push_back(b[j]);
    finite &= point(b[j]).allFinite();
  }
  for (std::size_t i = 0; i < a.size() && finite; i += sa) finite &= point(a[i]).allFinite();
  double best = kInf;
  if (!finite) {
    for (std::size_t i = 0; i < a.size(); i += sa)
      for (std::uint32_t q : bs) best = std::min(best, (point(a[i]) - point(q)).squaredNorm());
    return std::sqrt(best);
  }
  // The scan's axis: the one along which the two sets' centroids lie farthest apart (x on a tie),
  // where one coordinate's difference alone soonest exceeds the best so far (any axis bounds the
  // squared norm the same way; the minimum is the same whichever: speed).
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  std::size_t na = 0;
  for (std::size_t i = 0; i < a.size(); i += sa, ++na) ca += point(a[i]);
  for (std::uint32_t q : bs) cb += point(q);
  const Eigen::Vector3d apart = (ca / static_cast<double>(std::max<std::size_t>(1, na)) -
                                 cb / static_cast<double>(std::max<std::size_t>(1, bs.size())))
                                    .cwiseAbs();
  int k = 0;
  for (int e = 1; e < 3; ++e)
    if (apart(e) > apart(k)) k = e;
  std::sort(bs.begin(), bs.end(), [&](std::uint32_t p, std::uint32_t q) {
    return cloud.points(k, p) < cloud.points(k, q);
  });
  std::vector<double> bk(bs.size());
  for (std::size_t j = 0; j < bs.size(); ++j) bk[j] = cloud.points(k, bs[j]);
  for (std::size_t i = 0; i < a.size(); i += sa) {
    const Eigen::Vector3d p = point(a[i]);
    const double pk = p(k);
    const std::size_t mid =
        static_cast<std::size_t>(std::lower_bound(bk.begin(), bk.end(), pk) - bk.begin());
    for (std::size_t j = mid; j < bs.size(); ++j) {
      const double dk = pk - bk[j];
      if (dk * dk > best) break;
      best = std::min(best, (p - point(bs[j])).squaredNorm());
    }
    for (std::size_t j = mid; j-- > 0;) {
      const double dk = pk - bk[j];
      if (dk * dk > best) break;
      best = std::min(best, (p - point(bs[j])).squaredNorm());
    }
  }
  return std::sqrt(best);
}

namespace {

// merge_pieces' colour test: distinct surfaces, or mean Lab colours (lightness halved) farther
// than merge_colour_distance.
bool other_colour(const PixelCluster& a, const PixelCluster& b, const GroundingOptions& o) {
  if (distinct_appearance(a, b, o)) return true;
  if (!a.lab || !b.lab || !(o.merge_colour_distance > 0.0)) return false;
  Eigen::Vector3d d = *a.lab - *b.lab;
  d.x() *= 0.5;  // lightness varies with shading across one object's faces
  return d.norm() > o.merge_colour_distance;
}

// merge_pieces' stacked rule: not of another colour, and at least merge_footprint_fraction of the
// piece's pixels (at most kFootSamples of them, evenly spaced) project inside base's footprint.
bool stands_on_piece(const PixelCluster& piece, const PixelCluster& base, const TableGeometry& t,
                     const GroundingOptions& o) {
  if (base.footprint.size() < 3 || other_colour(piece, base, o)) return false;
  const Eigen::Vector4d& b = base.footprint_box;
  const Eigen::Vector4d& p = piece.footprint_box;
  if (p(0) > b(2) || p(2) < b(0) || p(1) > b(3) || p(3) < b(1)) return false;
  const std::size_t step = std::max<std::size_t>(1, piece.pixels.size() / kFootSamples);
  std::size_t inside = 0, tested = 0;
  const HullTest in_base(base.footprint);
  for (std::size_t i = 0; i < piece.pixels.size(); i += step, ++tested)
    inside += in_base.inside(t.on_table(piece.pixels[i])) ? 1 : 0;
  return static_cast<double>(inside) >= o.merge_footprint_fraction * static_cast<double>(tested);
}

// Either merge rule: a piece of the larger one has a colour that at least kMinColourShare of the
// larger one's pixels have (pixel_chroma within surface_colour_min_difference of the piece's
// median; true without RGB, surface colours or with the cue off).
bool holds_colour_share(const PixelCluster& piece, const PixelCluster& big, const RgbImage* rgb,
                        const GroundingOptions& o) {
  if (!rgb || !piece.surface || !big.surface || !(o.surface_colour_min_difference > 0.0))
    return true;
  return chroma_share(*rgb, big.pixels, piece.surface->chroma, o.surface_colour_min_difference) >=
         kMinColourShare;
}

// merge_pieces' vetoes on a piece that stands on `whole` or is broken off it (also
// join_pieces_on_rejoined_tops'): a colour-mode cut parted the two (apart_by_colour_cut), the
// piece is the object whole stands on, not a piece of it, its top seen or hidden by whole
// (is_support_of, occluded_support_of), it is an object of another colour on whole
// (holds_colour_share false), or it stands on one level of whole, a cluster of two levels
// (stands_on_level_of).
bool vetoed_piece(const PixelCluster& piece, const PixelCluster& whole, const TableGeometry& t,
                  const GroundingOptions& o, const RgbImage* rgb) {
  return apart_by_colour_cut(piece, whole) || is_support_of(piece, whole, t, o) ||
         occluded_support_of(piece, whole, t, o) || !holds_colour_share(piece, whole, rgb, o) ||
         stands_on_level_of(whole, piece, t, o);
}

}  // namespace

void merge_pieces(std::vector<PixelCluster>& clusters, const TableGeometry& t,
                  const GroundingOptions& o, const RgbImage* rgb) {
  // Largest first, so a piece goes to the largest cluster it stands on (a broken piece: to the
  // nearest cluster that could hold it, see below). Objects standing side by
  // side on the table have disjoint footprints and are not merged by the stacked rule, however
  // their image boxes overlap (a marker lying between a hammer's handle and head).
  std::stable_sort(clusters.begin(), clusters.end(),
                   [](const PixelCluster& a, const PixelCluster& b) {
                     return a.pixels.size() > b.pixels.size();
                   });
  auto box_area = [](const Eigen::Vector4d& b) { return (b(2) - b(0) + 1) * (b(3) - b(1) + 1); };
  // The 3-D gap between two clusters, of every 400th-part of their pixels (subsampled: only run
  // for the few pairs whose boxes overlap): nearest_gap_m.
  auto gap_m = [&](const PixelCluster& a, const PixelCluster& b) {
    return nearest_gap_m(t.cloud_cam, a.pixels, std::max<std::size_t>(1, a.pixels.size() / 400),
                         b.pixels, std::max<std::size_t>(1, b.pixels.size() / 400));
  };
  // The smaller image box at least half inside the other: the piece is the cluster with fewer
  // pixels, but two halves of one object can have their pixel counts and box sizes in opposite
  // order (a bowl's front wall and inside after reassign_bleed_pixels gave the wall the bowl pixels
  // the can's region held: docs/perception.md, "Colour bleed"), and the two within merge_gap_m.
  // The 3-D gap when the piece is broken off `big`, else nullopt.
  auto broken_piece_gap_m = [&](const PixelCluster& piece,
                                const PixelCluster& big) -> std::optional<double> {
    const double iw =
        std::min(piece.box_px(2), big.box_px(2)) - std::max(piece.box_px(0), big.box_px(0)) + 1;
    const double ih =
        std::min(piece.box_px(3), big.box_px(3)) - std::max(piece.box_px(1), big.box_px(1)) + 1;
    if (!(iw > 0 && ih > 0 &&
          iw * ih >= 0.5 * std::min(box_area(piece.box_px), box_area(big.box_px)) &&
          !distinct_appearance(piece, big, o) && colour_of(piece, big, o)))
      return std::nullopt;
    const double g = gap_m(piece, big);
    if (!(g <= o.merge_gap_m)) return std::nullopt;
    return g;
  };
  for (std::size_t k = clusters.size(); k-- > 1;) {
    PixelCluster& small = clusters[k];
    std::optional<std::size_t> into;
    double into_gap_m = kInf;
    for (std::size_t j = 0; j < k; ++j) {
      PixelCluster& dst = clusters[j];
      if (dst.pixels.empty()) continue;
      const bool st = stands_on_piece(small, dst, t, o);
      std::optional<double> broken_gap_m;
      if (!st && !(broken_gap_m = broken_piece_gap_m(small, dst))) continue;
      if (vetoed_piece(small, dst, t, o, rgb)) continue;
      // A piece standing on a cluster goes to the largest such one. A broken piece that several
      // clusters could hold (a sliver of one object's side wall that no seed reached, beside a
      // larger neighbour whose image box covers it) goes to the nearest in 3-D, the object it
      // was cut from, not to the largest.
      if (st) {
        into = j;
        break;
      }
      if (!into || *broken_gap_m < into_gap_m) {
        into = j;
        into_gap_m = *broken_gap_m;
      }
    }
    if (into) join_clusters(clusters[*into], small);
  }
}

// A hollow object's rim (its wall's thickness plus the inner wall's band below the rim) is at
// most this wide, seen from above: a mug's or cup's wall is 3-5 mm, a bowl's flared rim ~1 cm.
constexpr double kMaxRimWidthM = 0.01;

namespace {
#if TASC_AVX2_DISPATCH
// rim_readings' test on the `count` pixels from i (one row), 4 at a time: the points gathered, the
// height ((n0 x + n1 y) + n2 z) + d as Eigen's dot and height_m sum it, the same operations per
// lane; the kept pixels pushed and their depths summed in ascending order. Returns how many
// pixels it tested (a multiple of 4; the caller tests the rest).
__attribute__((target("avx2"))) int rim_row_avx2(const double* points, std::uint32_t i, int count,
                                                 const Eigen::Vector3d& n, double d, double rim_m,
                                                 double band_m, std::vector<std::uint32_t>& rim,
                                                 double& z_sum) {
  const __m256i lanes = _mm256_set_epi64x(9, 6, 3, 0);
  const __m256d n0 = _mm256_set1_pd(n.x()), n1 = _mm256_set1_pd(n.y()), n2 = _mm256_set1_pd(n.z()),
                dd = _mm256_set1_pd(d), rim4 = _mm256_set1_pd(rim_m),
                band4 = _mm256_set1_pd(band_m),
                inf = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  int k = 0;
  for (; k + 4 <= count; k += 4) {
    const double* p = points + 3 * static_cast<std::size_t>(i + static_cast<std::uint32_t>(k));
    const __m256d x = _mm256_i64gather_pd(p, lanes, 8), y = _mm256_i64gather_pd(p + 1, lanes, 8),
                  z = _mm256_i64gather_pd(p + 2, lanes, 8);
    const __m256d h =
        _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(n0, x), _mm256_mul_pd(n1, y)),
                                    _mm256_mul_pd(n2, z)),
                      dd);
    const __m256d off = abs_pd(_mm256_sub_pd(h, rim4));
    const __m256d keep = _mm256_and_pd(_mm256_cmp_pd(abs_pd(z), inf, _CMP_LT_OQ),
                                       _mm256_cmp_pd(off, band4, _CMP_NGT_UQ));  // !(off > band)
    int bits = _mm256_movemask_pd(keep);
    for (int lane = 0; bits != 0; ++lane, bits >>= 1)
      if (bits & 1) {
        rim.push_back(i + static_cast<std::uint32_t>(k + lane));
        z_sum += p[3 * lane + 2];
      }
  }
  return k;
}
#endif
}  // namespace

std::vector<std::uint32_t> rim_readings(const PointCloud& cloud_cam, const Eigen::Vector3d& n,
                                        double d, int u0, int v0, int u1, int v1, double rim_m,
                                        double band_m, double& z_sum) {
  // (The points and the plane in locals: rim.push_back could alias them, so a loop through
  // cloud_cam reloaded them per pixel. Speed, callgrind.)
  std::vector<std::uint32_t> rim;
  z_sum = 0.0;
  const int W = cloud_cam.width_px;
  const double* points = cloud_cam.points.data();
  const Eigen::Vector3d normal = n;
#if TASC_AVX2_DISPATCH
  const bool avx2 = cpu::use_avx2();
#endif
  for (int v = v0; v <= v1; ++v) {
    int u = u0;
#if TASC_AVX2_DISPATCH
    if (avx2)
      u += rim_row_avx2(points, static_cast<std::uint32_t>(v * W + u0), u1 - u0 + 1, normal, d,
                        rim_m, band_m, rim, z_sum);
#endif
    for (; u <= u1; ++u) {
      const std::uint32_t px = static_cast<std::uint32_t>(v * W + u);
      const Eigen::Map<const Eigen::Vector3d> p(points + 3 * static_cast<std::size_t>(px));
      const double z = p.z();
      if (!std::isfinite(z) || std::abs((normal.dot(p) + d) - rim_m) > band_m) continue;
      rim.push_back(px);
      z_sum += z;
    }
  }
  return rim;
}

double seen_through_rim(const PixelCluster& inside, const PixelCluster& wall, double rim_m,
                        double band_m, const TableGeometry& t) {
  if (inside.pixels.empty()) return 0.0;
  // The rim: every reading in the two clusters' image box within band_m of rim_m (rim pixels that
  // neither cluster holds, a dam or an arc no seed reached, count too), rasterised on the table in
  // cells of twice the mean pixel footprint (z / fx) at the rim's depth, so that a rim one pixel
  // wide is a connected ring.
  double z_sum = 0.0;
  const std::vector<std::uint32_t> rim = rim_readings(
      t.cloud_cam, t.n_cam, t.d_m, static_cast<int>(std::min(inside.box_px(0), wall.box_px(0))),
      static_cast<int>(std::min(inside.box_px(1), wall.box_px(1))),
      static_cast<int>(std::max(inside.box_px(2), wall.box_px(2))),
      static_cast<int>(std::max(inside.box_px(3), wall.box_px(3))), rim_m, band_m, z_sum);
  if (rim.empty()) return 0.0;
  const double cell_m = 2.0 * (z_sum / static_cast<double>(rim.size())) / t.fx_px;
  constexpr int kPadCells = 2;  // the grid's border cells are outside the rim
  Eigen::Vector4d box = inside.footprint_box;
  for (int e = 0; e < 2; ++e) box(e) = std::min(box(e), wall.footprint_box(e));
  for (int e = 2; e < 4; ++e) box(e) = std::max(box(e), wall.footprint_box(e));
  const int gw = static_cast<int>(std::ceil((box(2) - box(0)) / cell_m)) + 2 * kPadCells + 1;
  const int gh = static_cast<int>(std::ceil((box(3) - box(1)) / cell_m)) + 2 * kPadCells + 1;
  constexpr int kMaxCells = 1 << 20;  // an object's outline, not a table's
  if (!(gw > 0 && gh > 0) || static_cast<double>(gw) * gh > kMaxCells) return 0.0;
  auto cell_of = [&](const Eigen::Vector2d& xy) {
    const int i = floor_to_int((xy.x() - box(0)) / cell_m) + kPadCells;
    const int j = floor_to_int((xy.y() - box(1)) / cell_m) + kPadCells;
    return i < 0 || j < 0 || i >= gw || j >= gh ? -1 : j * gw + i;
  };
  std::vector<std::uint8_t> rim_cells(static_cast<std::size_t>(gw) * gh, 0);
  for (std::uint32_t px : rim) {
    const int k = cell_of(t.on_table(px));
    if (k >= 0) rim_cells[static_cast<std::size_t>(k)] = 1;
  }
  // The rim blocks the outside, and so does every cell whose point at the rim's height the camera
  // does not see past (hidden behind something nearer, out of the image): an object in front of
  // the rim hides part of its ring, which does not open it. The pad is beyond both footprints.
  std::vector<std::uint8_t> blocked(rim_cells);
  block_hidden_cells(t, box, cell_m, kPadCells, gw, gh, rim_m, band_m, blocked);
  std::vector<std::uint8_t> closed;
  const std::vector<std::uint8_t> outside = outside_of(blocked, gw, gh, 1, &closed);
  // The opening: the enclosed cells that the same closing leaves open (not the one-cell gaps
  // between a flat top's sparse readings).
  std::vector<std::uint8_t> open_cell(static_cast<std::size_t>(gw) * gh, 0);
  std::uint8_t any_open = 0;
  for (std::size_t k = 0; k < open_cell.size(); ++k) {
    open_cell[k] = !closed[k] && !outside[k] ? 1 : 0;
    any_open |= open_cell[k];
  }
  // No opening (a solid top: most touching pairs): no pixel is seen through it, and the wall test
  // below would find no wall point near it either; the answer is 0 without them (speed).
  if (!any_open) return 0.0;
  // The wall must be that rim's wall: most of its points (its outer surface below the rim) lie on
  // the table within kMaxRimWidthM of the opening (a plate's own rim encloses its inside; the
  // scale it touches has most of its footprint far from it). A mug's handle may stick out.
  cv::Mat opening(gh, gw, CV_8U);
  std::copy(open_cell.begin(), open_cell.end(), opening.ptr<std::uint8_t>());
  const int reach = static_cast<int>(std::ceil(kMaxRimWidthM / cell_m));
  cv::dilate(opening, opening,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * reach + 1, 2 * reach + 1)));
  std::size_t wall_near = 0;
  for (std::uint32_t px : wall.pixels) {
    const int c = cell_of(t.on_table(px));
    wall_near += c >= 0 && opening.ptr<std::uint8_t>()[c] ? 1 : 0;
  }
  if (2 * wall_near < wall.pixels.size()) return 0.0;
  // The line of sight from the camera (the origin) to p crosses the height rim_m at s p with
  // n . (s p) + d = rim_m, i.e. s = (d - rim_m) / (d - h(p)); its foot on the table is s
  // on_table(p).
  std::size_t through = 0;
  for (std::uint32_t px : inside.pixels) {
    const double h = t.height_m(px);
    if (h >= rim_m - band_m) continue;
    const double s = (t.d_m - rim_m) / (t.d_m - h);
    const int k = cell_of(s * t.on_table(px));
    if (k >= 0 && open_cell[static_cast<std::size_t>(k)]) ++through;
  }
  return static_cast<double>(through) / static_cast<double>(inside.pixels.size());
}

std::vector<double> join_hollow_insides(std::vector<PixelCluster>& clusters, const TableGeometry& t,
                                        const GroundingOptions& o) {
  if (!(o.hollow_inside_fraction > 0.0)) return {};
  const int W = t.cloud_cam.width_px, H = t.cloud_cam.height_px;
  // Owners, tops and touching pairs once, then updated at each join (the same as recomputing them
  // from the clusters: a join moves one cluster's pixels to another); a pair tested apart is not
  // tested again until one of its clusters changes (its test depends on the two alone; speed).
  PixelOwners owner(static_cast<std::size_t>(W) * static_cast<std::size_t>(H), clusters);
  std::vector<double> top_m(clusters.size(), 0.0);
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    if (clusters[k].pixels.empty()) continue;
    top_m[k] = top_quantile_m(clusters[k], t);  // the rim's height: not the noisiest reading
  }
  std::set<std::pair<int, int>> touching;  // (a < b), 4-neighbours in the image
  for (std::size_t a = 0; a < clusters.size(); ++a)
    for (std::uint32_t px : clusters[a].pixels) {
      const int u = static_cast<int>(px % static_cast<std::uint32_t>(W)),
                v = static_cast<int>(px / static_cast<std::uint32_t>(W));
      auto neighbour = [&](std::size_t q) {
        const int b = owner[q];
        if (b >= 0 && b != static_cast<int>(a))
          touching.emplace(std::min(static_cast<int>(a), b), std::max(static_cast<int>(a), b));
      };
      if (u + 1 < W) neighbour(px + 1u);  // right, then below
      if (v + 1 < H) neighbour(px + static_cast<std::size_t>(W));
    }
  std::set<std::pair<int, int>> apart;  // touching pairs tested and not joined
  for (;;) {  // a hollow object in three pieces (a floor cut off) joins in two steps
    int keep = -1, gone = -1;
    for (const auto& [a, b] : touching) {
      if (!apart.emplace(a, b).second) continue;
      PixelCluster& pa = clusters[static_cast<std::size_t>(a)];
      PixelCluster& pb = clusters[static_cast<std::size_t>(b)];
      const double ta = top_m[static_cast<std::size_t>(a)], tb = top_m[static_cast<std::size_t>(b)];
      if (distinct_appearance(pa, pb, o) || distinct_albedo(pa, pb, t, o)) continue;
      // `inside` (top not above the rim) seen through the rim at `wall`'s top.
      auto inside_of = [&](const PixelCluster& inside, double top_inside, const PixelCluster& wall,
                           double rim_m) {
        return top_inside <= rim_m + o.min_height_m &&
               seen_through_rim(inside, wall, rim_m, o.min_height_m, t) >= o.hollow_inside_fraction;
      };
      if (!inside_of(pa, ta, pb, tb) && !inside_of(pb, tb, pa, ta)) continue;
      keep = pa.pixels.size() >= pb.pixels.size() ? a : b;
      gone = keep == a ? b : a;
      break;
    }
    if (keep < 0) break;
    PixelCluster& dst = clusters[static_cast<std::size_t>(keep)];
    for (std::uint32_t px : clusters[static_cast<std::size_t>(gone)].pixels) owner[px] = keep;
    join_clusters(dst, clusters[static_cast<std::size_t>(gone)]);
    top_m[static_cast<std::size_t>(keep)] = top_quantile_m(dst, t);
    top_m[static_cast<std::size_t>(gone)] = 0.0;
    std::set<std::pair<int, int>> moved;  // gone's pairs are keep's now
    for (const auto& [x, y] : touching) {
      const int x2 = x == gone ? keep : x, y2 = y == gone ? keep : y;
      if (x2 != y2) moved.emplace(std::min(x2, y2), std::max(x2, y2));
    }
    touching.swap(moved);
    for (auto it = apart.begin(); it != apart.end();)
      it = it->first == keep || it->second == keep || it->first == gone || it->second == gone
               ? apart.erase(it)
               : std::next(it);
  }
  return top_m;
}

namespace {

// Whether a third cluster of `clusters` (neither pa nor pb) lies across the gap between two parts
// of one top surface (their tops level_a, level_b): its top at least min_height_m above both, and
// at least crossed_gap_fraction of the gap between their footprints under its footprint or hidden
// at their top height (rejoin_crossed_pieces' test). `may_cross` (when given): per cluster, whether
// it may be the one across (rejoin_crossed_fragments: those the fragment borders in the image).
bool crossed_between(const PixelCluster& pa, const PixelCluster& pb, double level_a, double level_b,
                     const std::vector<PixelCluster>& clusters, const TableGeometry& t,
                     const GroundingOptions& o,
                     const std::vector<std::uint8_t>* may_cross = nullptr) {
  auto boxes_overlap = [](const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
    return a(0) <= b(2) && b(0) <= a(2) && a(1) <= b(3) && b(1) <= a(3);
  };
  const std::vector<Eigen::Vector2d> joint = hull_of_both(pa.footprint, pb.footprint);
  Eigen::Vector4d jb = empty_box();
  for (const Eigen::Vector2d& h : joint) grow_box(jb, h);
  std::optional<std::vector<Eigen::Vector2d>> gap;  // gap_samples, when first needed
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    const PixelCluster& across = clusters[k];
    if (may_cross && !(*may_cross)[k]) continue;
    if (&across == &pa || &across == &pb || across.pixels.empty() || across.footprint.size() < 3 ||
        across.top_m < std::max(level_a, level_b) + o.min_height_m ||
        !boxes_overlap(across.footprint_box, jb))
      continue;
    if (!gap) gap = gap_samples(pa, pb, joint, jb);
    if (gap_share_covered(*gap, across, std::min(level_a, level_b), t, o) >= o.crossed_gap_fraction)
      return true;
  }
  return false;
}

}  // namespace

std::vector<std::uint8_t> rejoin_crossed_pieces(std::vector<PixelCluster>& clusters,
                                                const TableGeometry& t, const GroundingOptions& o,
                                                const std::vector<double>* tops) {
  std::vector<std::uint8_t> grown(clusters.size(), 0);
  if (!(o.crossed_gap_fraction > 0.0)) return grown;
  // The two parts' tops are their 99th height percentiles (top_quantile_m), not their highest
  // readings: a part's edge next to a taller object holds a few of its mixed pixels (a peg block's
  // top beside its peg: highest reading 73 mm, 99th percentile 44 mm), which would put one top
  // surface at two heights.
  std::vector<double> level_m(clusters.size(), 0.0);
  if (tops && tops->size() == clusters.size())
    level_m = *tops;  // the same values: top_quantile_m of the same pixels, 0 when empty
  else
    for (std::size_t k = 0; k < clusters.size(); ++k)
      if (!clusters[k].pixels.empty()) level_m[k] = top_quantile_m(clusters[k], t);
  bool joined = true;
  while (joined) {  // a part rejoined may meet its next part (a box under two rods)
    joined = false;
    for (std::size_t a = 0; a < clusters.size() && !joined; ++a) {
      for (std::size_t b = a + 1; b < clusters.size() && !joined; ++b) {
        PixelCluster& pa = clusters[a];
        PixelCluster& pb = clusters[b];
        if (pa.pixels.empty() || pb.pixels.empty() || !pa.surface || !pb.surface ||
            pa.footprint.size() < 3 || pb.footprint.size() < 3 || apart_by_colour_cut(pa, pb) ||
            distinct_appearance(pa, pb, o) || std::abs(level_m[a] - level_m[b]) > o.min_height_m)
          continue;
        if (!crossed_between(pa, pb, level_m[a], level_m[b], clusters, t, o)) continue;
        const bool a_keeps = pa.pixels.size() >= pb.pixels.size();
        join_clusters(a_keeps ? pa : pb, a_keeps ? pb : pa);
        grown[a_keeps ? a : b] = 1;
        level_m[a_keeps ? a : b] = top_quantile_m(a_keeps ? pa : pb, t);
        level_m[a_keeps ? b : a] = 0.0;
        joined = true;
      }
    }
  }
  return grown;
}

void join_pieces_on_rejoined_tops(std::vector<PixelCluster>& clusters,
                                  const std::vector<std::uint8_t>& grown, const TableGeometry& t,
                                  const GroundingOptions& o, const RgbImage* rgb) {
  if (!o.merge_contained) return;
  for (std::size_t r = 0; r < clusters.size() && r < grown.size(); ++r) {
    if (!grown[r]) continue;
    for (std::size_t p = 0; p < clusters.size(); ++p) {
      PixelCluster& piece = clusters[p];
      PixelCluster& whole = clusters[r];
      if (p == r || piece.pixels.empty() || piece.pixels.size() >= whole.pixels.size() ||
          !stands_on_piece(piece, whole, t, o) || vetoed_piece(piece, whole, t, o, rgb))
        continue;
      join_clusters(whole, piece);
    }
  }
}

namespace {
// The offsets within radius r of a pixel (du^2 + dv^2 <= r^2) in a window's order (rows, then
// columns), with their image index step in a W-wide image: a window walked by this list needs the
// bounds tests only for a pixel nearer than r to the image's edges (speed: the disc and bounds
// tests per offset of the (2r+1)^2 window were most of the window scans, callgrind, session 17).
struct DiscOffset {
  int du, dv;
  std::ptrdiff_t step;
};
std::vector<DiscOffset> disc_offsets(int r, int W) {
  std::vector<DiscOffset> disc;
  for (int dv = -r; dv <= r; ++dv)
    for (int du = -r; du <= r; ++du)
      if (du * du + dv * dv <= r * r)
        disc.push_back({du, dv, static_cast<std::ptrdiff_t>(dv) * W + du});
  return disc;
}
// Whether the window of radius r around pixel (u, v) lies inside a W x H image.
bool window_inside(int u, int v, int r, int W, int H) {
  return u >= r && u + r < W && v >= r && v + r < H;
}
// Whether (u, v) + d lies inside a W x H image.
bool offset_inside(int u, int v, const DiscOffset& d, int W, int H) {
  return u + d.du >= 0 && u + d.du < W && v + d.dv >= 0 && v + d.dv < H;
}

// top_quantile_m of cluster k's pixels that are not at an occlusion edge: those with no pixel of
// another cluster within fragment_link_radius_px nearer the camera by more than
// fragment_depth_step_m. A pixel there mixes the two depths (mixed15-top-08's box_1: 23 px of
// box_2's edge in its region, 54-92 mm high, put its 99th percentile at 58.1 mm; its top is 48.4 mm
// and its pixels clear of box_2 give 52.0). All of k's pixels when none is clear.
double top_clear_of_nearer_m(const std::vector<PixelCluster>& clusters, std::size_t k,
                             const PixelOwners& owner, const TableGeometry& t,
                             const GroundingOptions& o) {
  const PixelCluster& c = clusters[k];
  const int W = t.cloud_cam.width_px, H = t.cloud_cam.height_px, R = o.fragment_link_radius_px;
  // Speed (exact): a pixel whose whole window is k's or no cluster's is no edge. Those are the
  // ones left set by eroding that mask (the window's disc as kernel; outside the image counts as
  // set, as the scan skips it) over k's box plus R + 1 on every side.
  const int u0 = std::max(0, static_cast<int>(c.box_px(0)) - R - 1),
            v0 = std::max(0, static_cast<int>(c.box_px(1)) - R - 1),
            u1 = std::min(W - 1, static_cast<int>(c.box_px(2)) + R + 1),
            v1 = std::min(H - 1, static_cast<int>(c.box_px(3)) + R + 1);
  cv::Mat own(v1 - v0 + 1, u1 - u0 + 1, CV_8U), interior;
  for (int v = v0; v <= v1; ++v) {
    std::uint8_t* row = own.ptr<std::uint8_t>(v - v0);
    for (int u = u0; u <= u1; ++u) {
      const int oq = owner[static_cast<std::size_t>(v * W + u)];
      row[u - u0] = oq < 0 || static_cast<std::size_t>(oq) == k ? 255 : 0;
    }
  }
  // The erosion's kernel is the edge test's window (one definition of the disc: disc_offsets).
  const std::vector<DiscOffset> window = disc_offsets(R, W);
  cv::Mat disc = cv::Mat::zeros(2 * R + 1, 2 * R + 1, CV_8U);
  for (const DiscOffset& d : window) disc.at<std::uint8_t>(d.dv + R, d.du + R) = 1;
  cv::erode(own, interior, disc);
  std::vector<double> hs;
  hs.reserve(c.pixels.size());
  for (std::uint32_t px : c.pixels) {
    const int u = static_cast<int>(px % static_cast<std::uint32_t>(W)),
              v = static_cast<int>(px / static_cast<std::uint32_t>(W));
    if (interior.at<std::uint8_t>(v - v0, u - u0)) {
      hs.push_back(t.height_m(px));
      continue;
    }
    const double z_near = t.cloud_cam.points(2, px) - o.fragment_depth_step_m;
    const bool inside = window_inside(u, v, R, W, H);
    bool edge = false;
    for (const DiscOffset& d : window) {
      if (!inside && !offset_inside(u, v, d, W, H)) continue;
      const std::size_t q = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(px) + d.step);
      const int oq = owner[q];
      edge = oq >= 0 && static_cast<std::size_t>(oq) != k &&
             t.cloud_cam.points(2, static_cast<Eigen::Index>(q)) < z_near;
      if (edge) break;
    }
    if (!edge) hs.push_back(t.height_m(px));
  }
  return hs.empty() ? top_quantile_m(c, t) : top_quantile_of(hs);
}
}  // namespace

void rejoin_crossed_fragments(ClusterSet& set, const TableGeometry& t, const GroundingOptions& o,
                              const RgbImage& rgb) {
  // fragment_link_radius_px 0 = fragments are dropped (GroundingOptions), here as in
  // absorb_fragments.
  if (!(o.crossed_gap_fraction > 0.0) || rgb.rgb.empty() ||
      !(o.surface_colour_min_difference > 0.0) || o.fragment_link_radius_px <= 0)
    return;
  std::vector<PixelCluster>& clusters = set.clusters;
  std::vector<double> level_m(clusters.size(), kInf);        // top_quantile_m, when first needed
  std::vector<double> clear_level_m(clusters.size(), kInf);  // top_clear_of_nearer_m, likewise
  const int W = t.cloud_cam.width_px, H = t.cloud_cam.height_px;
  const int R = o.fragment_link_radius_px;
  std::optional<PixelOwners> owner;  // cluster per pixel, made when a fragment first needs it
  std::vector<std::uint8_t> borders(clusters.size(), 0);
  // Per cluster, the fragment's pixel pairs within R with it and those of them behind it.
  std::vector<int> pairs(clusters.size(), 0), behind(clusters.size(), 0);
  const std::vector<DiscOffset> disc = disc_offsets(R, W);
  for (std::size_t k = 0; k < set.fragments.size(); ++k) {
    std::vector<std::uint32_t>& f = set.fragments[k];
    if (f.empty()) continue;
    // Under min_seed_px the fragment is too small to stand for a surface by itself (the pieces
    // add_unlabelled_pieces gives back, slivers of a top between an object and the table): it
    // joins only with evidence that it is seen past the object across (behind it) and is of the
    // part's colour, and only a part that is an object by its own visible area (see the header).
    const bool small = static_cast<int>(f.size()) < o.min_seed_px;
    if (!owner) owner.emplace(static_cast<std::size_t>(W) * static_cast<std::size_t>(H), clusters);
    // The clusters the fragment borders: a pixel within R of one of its pixels (it is seen past
    // one of them, which must be the one across the gap); for a small fragment, only those
    // nearer the camera by a depth_step in more than half of those pairs (it is behind them).
    std::fill(borders.begin(), borders.end(), 0);
    if (small) {
      std::fill(pairs.begin(), pairs.end(), 0);
      std::fill(behind.begin(), behind.end(), 0);
    }
    bool any = false;
    for (std::uint32_t px : f) {
      const int u = static_cast<int>(px % static_cast<std::uint32_t>(W)),
                v = static_cast<int>(px / static_cast<std::uint32_t>(W));
      const double z = t.cloud_cam.points(2, px);
      const bool inside = window_inside(u, v, R, W, H);
      for (const DiscOffset& d : disc) {
        if (!inside && !offset_inside(u, v, d, W, H)) continue;
        const std::size_t q = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(px) + d.step);
        const int c = (*owner)[q];
        if (c < 0) continue;
        if (small) {
          const double zq = t.cloud_cam.points(2, static_cast<Eigen::Index>(q));
          ++pairs[static_cast<std::size_t>(c)];
          if (z > zq && depth_step(z, zq, o)) ++behind[static_cast<std::size_t>(c)];
          continue;
        }
        borders[static_cast<std::size_t>(c)] = 1;
        any = true;
      }
    }
    if (small)
      for (std::size_t c = 0; c < clusters.size(); ++c)
        if (pairs[c] > 0 && 2 * behind[c] > pairs[c]) borders[c] = 1, any = true;
    if (!any) continue;
    std::vector<PixelCluster> one{cluster_of(f, t)};
    set_colours(one, rgb, true, false);
    PixelCluster& piece = one.front();
    // A footprint of fewer than 3 points (one pixel; pixels on one line, mixed15-top-08's box_1
    // corner tip) is a point or a segment: the joint hull with a part's footprint is an area all
    // the same, and crossed_between's gap is that hull less the part's.
    if (!piece.surface || piece.footprint.empty()) continue;
    if (k < set.fragment_cuts.size()) piece.colour_cuts = set.fragment_cuts[k];
    const double piece_level = top_quantile_m(piece, t);
    for (std::size_t a = 0; a < clusters.size(); ++a) {
      PixelCluster& part = clusters[a];
      if (part.pixels.empty() || !part.surface || part.footprint.size() < 3 ||
          apart_by_colour_cut(part, piece) || distinct_appearance(part, piece, o) ||
          (small && (part.area_m2 < o.min_visible_area_m2 || !colour_of(piece, part, o))))
        continue;
      // A small fragment is a few readings of a top seen past a nearer object: the part's top it
      // is compared with leaves out the part's pixels at an occlusion edge (a few of the nearer
      // object's edge pixels in the part's region would raise it).
      double& level = small ? clear_level_m[a] : level_m[a];
      if (level == kInf)
        level = small ? top_clear_of_nearer_m(clusters, a, *owner, t, o) : top_quantile_m(part, t);
      if (std::abs(level - piece_level) > o.min_height_m ||
          !crossed_between(part, piece, level, piece_level, clusters, t, o, &borders))
        continue;
      join_clusters(part, piece);  // first: owners only for pixels a cluster holds (PixelOwners)
      for (std::uint32_t px : f) (*owner)[px] = static_cast<int>(a);
      level_m[a] = clear_level_m[a] = kInf;  // grown
      f.clear();
      if (k < set.fragment_cuts.size()) set.fragment_cuts[k].clear();
      break;
    }
  }
}

void add_unlabelled_pieces(ClusterSet& set, const std::vector<int>& labels,
                           const std::vector<std::uint8_t>& candidate,
                           const std::vector<std::uint8_t>& seedable, const PointCloud& cloud_cam,
                           const GroundingOptions& o) {
  // The mask without branches (a loop the compiler vectorises), then its pixels 8 zero bytes at a
  // time (speed: a branch per pixel, callgrind, session 17).
  const std::size_t n_px = labels.size();
  std::vector<std::uint8_t> unlabelled(n_px);
  {
    const int* l = labels.data();
    const std::uint8_t *ca = candidate.data(), *sa = seedable.data();
    std::uint8_t* u = unlabelled.data();
    for (std::size_t i = 0; i < n_px; ++i)
      u[i] = static_cast<std::uint8_t>((l[i] < 0) & (ca[i] != 0) & (sa[i] != 0));
  }
  std::vector<std::uint32_t> list;  // the unlabelled pixels, ascending (speed: grouped from it)
  // (for_each_set counts in int, x + 8 <= n included: the scene readers' largest frame fits.)
  static_assert(std::int64_t{kMaxImageSidePx} * kMaxImageSidePx <
                std::int64_t{std::numeric_limits<int>::max()} - 8);
  for_each_set(unlabelled.data(), static_cast<int>(n_px),
               [&](int i) { list.push_back(static_cast<std::uint32_t>(i)); });
  if (list.empty()) return;
  // segment_candidates labels only the mask's pixels: each piece's pixels, ascending.
  const std::vector<int> pieces = segment_candidates(cloud_cam, unlabelled, o);
  int n_pieces = 0;
  for (std::uint32_t i : list) n_pieces = std::max(n_pieces, pieces[i] + 1);
  std::vector<std::vector<std::uint32_t>> px(static_cast<std::size_t>(n_pieces));
  for (std::uint32_t i : list)
    if (pieces[i] >= 0) px[static_cast<std::size_t>(pieces[i])].push_back(i);
  // Fragments and their cuts stay index-aligned (ClusterSet).
  set.fragment_cuts.resize(set.fragments.size());
  for (std::vector<std::uint32_t>& p : px) {
    if (p.empty() || static_cast<int>(p.size()) >= o.min_seed_px) continue;
    set.fragments.push_back(std::move(p));
    set.fragment_cuts.emplace_back();
  }
}

void absorb_fragments(ClusterSet& set, const TableGeometry& t, const GroundingOptions& o) {
  std::vector<PixelCluster>& clusters = set.clusters;
  std::vector<std::vector<std::uint32_t>>& fragments = set.fragments;
  if (o.fragment_link_radius_px <= 0 || clusters.empty()) return;
  const int W = t.cloud_cam.width_px, H = t.cloud_cam.height_px;
  // Deterministic: fragments in label order, the first linked pixel in window order wins.
  PixelOwners owner(static_cast<std::size_t>(W) * static_cast<std::size_t>(H), clusters);
  const int R = o.fragment_link_radius_px;
  // The cluster of a pixel within R of (u, v) on the same surface (depth within the step) that no
  // colour-mode cut parted from the fragment's cut objects (`cuts`), or -1.
  // (The window by disc_offsets, as rejoin_crossed_fragments': the same offsets in the same order.)
  const std::vector<DiscOffset> window = disc_offsets(R, W);
  auto linked_cluster = [&](std::uint32_t px, const std::vector<ColourCutObject>& cuts) {
    const int u = static_cast<int>(px % static_cast<std::uint32_t>(W)),
              v = static_cast<int>(px / static_cast<std::uint32_t>(W));
    const double z = t.cloud_cam.points(2, px);
    const bool inside = window_inside(u, v, R, W, H);
    for (const DiscOffset& d : window) {
      if (!inside && !offset_inside(u, v, d, W, H)) continue;
      const std::size_t q = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(px) + d.step);
      if (owner[q] < 0) continue;
      if (std::abs(z - t.cloud_cam.points(2, static_cast<Eigen::Index>(q))) >
              o.fragment_depth_step_m ||
          (!cuts.empty() &&
           apart_by_colour_cut(clusters[static_cast<std::size_t>(owner[q])].colour_cuts, cuts)))
        continue;
      return owner[q];
    }
    return -1;
  };
  // Each cluster's own pixels (ascending); the fragments it takes are appended after them.
  std::vector<std::size_t> own_px(clusters.size());
  for (std::size_t k = 0; k < clusters.size(); ++k) own_px[k] = clusters[k].pixels.size();
  const std::vector<ColourCutObject> no_cuts;
  for (int pass = 0; pass < 3; ++pass) {  // a few passes let a chain of fragments reach its cluster
    bool changed = false;
    for (std::size_t k = 0; k < fragments.size(); ++k) {
      std::vector<std::uint32_t>& f = fragments[k];
      if (f.empty()) continue;
      // Cheap rejection: no cluster's image box within R of the fragment's.
      Eigen::Vector4d fb = empty_box();
      for (std::uint32_t px : f) grow_box(fb, pixel_uv(px, W));
      bool near = false;
      for (const PixelCluster& cl : clusters)
        near |= !cl.pixels.empty() && fb(0) <= cl.box_px(2) + R && fb(2) >= cl.box_px(0) - R &&
                fb(1) <= cl.box_px(3) + R && fb(3) >= cl.box_px(1) - R;
      if (!near) continue;
      const std::vector<ColourCutObject>& cuts =
          k < set.fragment_cuts.size() ? set.fragment_cuts[k] : no_cuts;
      int target = -1;
      for (std::size_t i = 0; i < f.size() && target < 0; ++i) target = linked_cluster(f[i], cuts);
      if (target < 0) continue;
      PixelCluster& dst = clusters[static_cast<std::size_t>(target)];
      for (std::uint32_t px : f) {
        add_pixel(dst, px, t);
        owner[px] = target;
      }
      if (k < set.fragment_cuts.size() && !set.fragment_cuts[k].empty()) {
        dst.colour_cuts = union_of_cuts(dst.colour_cuts, set.fragment_cuts[k]);
        set.fragment_cuts[k].clear();
      }
      f.clear();
      changed = true;
    }
    if (!changed) break;
  }
  // Ascending again: the appended pixels sorted and merged with the own ones (speed: a sort of
  // the few appended pixels, not of the whole cluster).
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    std::vector<std::uint32_t>& px = clusters[k].pixels;
    if (px.size() == own_px[k]) continue;
    const auto appended = px.begin() + static_cast<std::ptrdiff_t>(own_px[k]);
    std::sort(appended, px.end());
    std::inplace_merge(px.begin(), appended, px.end());
  }
}

namespace {
// join_attached_parts' joins (target per cluster, -1 none; a whole is larger than its part) as
// groups, the joins of most step-free pairs first (then cluster order): a join whose part's group
// and whole's group hold two objects of one colour-mode cut is not made (its target cleared), so
// a chain A -> B -> C never puts objects a cut parted in one cluster, though each join alone
// passed apart_by_colour_cut. Without cuts every join is made.
void keep_chains_apart_by_colour_cut(const std::vector<PixelCluster>& clusters,
                                     std::vector<int>& target,
                                     const std::vector<int>& target_pairs) {
  std::vector<int> joins;
  for (std::size_t a = 0; a < clusters.size(); ++a)
    if (target[a] >= 0) joins.push_back(static_cast<int>(a));
  std::stable_sort(joins.begin(), joins.end(), [&](int a, int b) {
    return target_pairs[static_cast<std::size_t>(a)] > target_pairs[static_cast<std::size_t>(b)];
  });
  // Per cluster the group it is in (following the joins made so far) and, per group, its cuts.
  std::vector<int> group(clusters.size());
  std::iota(group.begin(), group.end(), 0);
  std::vector<std::vector<ColourCutObject>> cuts(clusters.size());
  for (std::size_t k = 0; k < clusters.size(); ++k) cuts[k] = clusters[k].colour_cuts;
  const auto root = [&](int k) {
    while (group[static_cast<std::size_t>(k)] != k) k = group[static_cast<std::size_t>(k)];
    return static_cast<std::size_t>(k);
  };
  for (int a : joins) {
    int& to = target[static_cast<std::size_t>(a)];
    const std::size_t ra = root(a), rb = root(to);
    if (apart_by_colour_cut(cuts[ra], cuts[rb])) {
      to = -1;
      continue;
    }
    group[ra] = static_cast<int>(rb);
    if (!cuts[ra].empty()) cuts[rb] = union_of_cuts(cuts[rb], cuts[ra]);
  }
}
}  // namespace

void join_attached_parts(std::vector<PixelCluster>& clusters, const TableGeometry& t,
                         const GroundingOptions& o) {
  if (!(o.attached_part_share > 0.0)) return;
  const int W = t.cloud_cam.width_px, H = t.cloud_cam.height_px;
  const int n = static_cast<int>(clusters.size());
  PixelOwners owner(static_cast<std::size_t>(W) * static_cast<std::size_t>(H), clusters);
  // Outline pairs per cluster; per pair of clusters (a < b) their pixel pairs and step-free ones.
  std::vector<std::size_t> outline(clusters.size(), 0);
  std::map<std::pair<int, int>, std::pair<int, int>> contact;
  for (int a = 0; a < n; ++a)
    for (std::uint32_t px : clusters[static_cast<std::size_t>(a)].pixels) {
      const int u = static_cast<int>(px % static_cast<std::uint32_t>(W)),
                v = static_cast<int>(px / static_cast<std::uint32_t>(W));
      // The 4-neighbour at image index q (in_image false: off the image, an outline pair).
      auto neighbour = [&](bool in_image, std::size_t q) {
        if (!in_image) {
          ++outline[static_cast<std::size_t>(a)];
          return;
        }
        const int b = owner[q];
        if (b == a) return;
        ++outline[static_cast<std::size_t>(a)];
        if (b < a) return;  // counted from the lower index, once per pair
        auto& ct = contact[{a, b}];
        ++ct.first;
        if (!depth_step(t.cloud_cam.points(2, px), t.cloud_cam.points(2, q), o)) ++ct.second;
      };
      // Right, left, below, above (one bounds test each; speed).
      neighbour(u + 1 < W, px + 1u);
      neighbour(u > 0, px - 1u);
      neighbour(v + 1 < H, px + static_cast<std::uint32_t>(W));
      neighbour(v > 0, px - static_cast<std::uint32_t>(W));
    }
  // Per cluster: the clusters it touches in 3-D with their step-free pairs.
  std::vector<std::vector<std::pair<int, int>>> touching(clusters.size());
  for (const auto& [ab, ct] : contact) {
    if (!touch_in_3d(ct.first, ct.second, o)) continue;
    touching[static_cast<std::size_t>(ab.first)].emplace_back(ab.second, ct.second);
    touching[static_cast<std::size_t>(ab.second)].emplace_back(ab.first, ct.second);
  }
  std::vector<int> target(clusters.size(), -1), target_pairs(clusters.size(), 0);
  for (int a = 0; a < n; ++a) {
    const PixelCluster& part = clusters[static_cast<std::size_t>(a)];
    const auto& near = touching[static_cast<std::size_t>(a)];
    if (part.pixels.empty() || !part.surface || near.empty()) continue;
    std::size_t joint = 0, wholes = 0;  // wholes: the neighbours in 3-D whose colour it has
    int best = -1, best_pairs = 0;
    for (const auto& [b, pairs] : near) {
      joint += static_cast<std::size_t>(pairs);
      const PixelCluster& whole = clusters[static_cast<std::size_t>(b)];
      if (!whole.surface || distinct_appearance(part, whole, o) || !colour_of(part, whole, o) ||
          apart_by_colour_cut(part, whole))
        continue;
      ++wholes;
      if (whole.pixels.size() <= part.pixels.size() || pairs <= best_pairs) continue;
      best = b;
      best_pairs = pairs;
    }
    if (best < 0) continue;
    const bool small_alone = part.area_m2 < o.min_visible_area_m2 && wholes == 1;
    const bool enclosed =
        static_cast<double>(joint) >=
        o.attached_part_share * static_cast<double>(outline[static_cast<std::size_t>(a)]);
    if (small_alone || enclosed) {
      target[static_cast<std::size_t>(a)] = best;
      target_pairs[static_cast<std::size_t>(a)] = best_pairs;
    }
  }
  keep_chains_apart_by_colour_cut(clusters, target, target_pairs);
  // A whole is larger than its part, so the targets form no cycle: each part goes to the end of
  // its chain.
  for (int a = 0; a < n; ++a) {
    int root = target[static_cast<std::size_t>(a)];
    if (root < 0) continue;
    while (target[static_cast<std::size_t>(root)] >= 0)
      root = target[static_cast<std::size_t>(root)];
    join_clusters(clusters[static_cast<std::size_t>(root)], clusters[static_cast<std::size_t>(a)]);
  }
}

bool plausible_object(double area_m2, const GroundedObject& g, const GroundingOptions& o) {
  if (area_m2 < o.min_visible_area_m2) return false;
  const double largest = g.extents_m.maxCoeff();
  if (largest < o.min_object_size_m || largest > o.max_object_size_m)
    return false;                                                           // implausible size
  return std::min(g.extents_m(0), g.extents_m(1)) >= o.min_object_width_m;  // else a sliver
}

void label_objects(std::vector<GroundedObject>& objects) {
  std::sort(objects.begin(), objects.end(), [](const GroundedObject& a, const GroundedObject& b) {
    if (a.centroid_px.y() != b.centroid_px.y()) return a.centroid_px.y() < b.centroid_px.y();
    return a.centroid_px.x() < b.centroid_px.x();
  });
  for (std::size_t k = 0; k < objects.size(); ++k) objects[k].label = "object_" + std::to_string(k);
}

}  // namespace tasc::perception_detail
