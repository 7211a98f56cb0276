// Colour modes within one segment (docs/perception.md, "Real captures", session 8): the watershed
// can flood two touching objects from one seed across a blurred colour boundary, and LCCP never
// compares them then (table_e's yellow toy block and the red lid of the container beside it: one
// segment before any merge, no depth step between them). split_colour_modes looks at the colours
// of each segment: OpenCV k-means on the pixels' chromaticities, each colour mode's largest
// connected piece; two pieces of different, compact colours (Ashman's D) that stand side by side
// (neither's feet inside the other's footprint) are different objects, and the segment is cut
// between them by OpenCV's watershed on the colour image, from the pieces' interiors: the cut
// follows the colour boundary.
#include <spdlog/spdlog.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "tasc/core/cpu_features.hpp"
#if TASC_AVX2_DISPATCH
#include <immintrin.h>
#endif
#include "tasc/perception/perception_internal.hpp"

namespace tasc::perception_detail {

namespace {

// k-means clusters per segment: up to four colours (table_e's container: its lid's face, its
// saturated rim and its blue base, and the block beside it; with three, k-means put the block
// in the lid face's mode), a blurred band between two colours, or one colour's lit and shaded
// halves (one object again below: not apart).
constexpr int kColourModes = 4;
constexpr int kKmeansIterations = 20;
constexpr double kKmeansEpsilon = 0.01;  // chromaticity units (0..100 scale)
// k-means is fitted to at most this many of a segment's pixels (chroma_share samples as many).
constexpr std::size_t kMaxModeSamples = 4096;
// The frame's black level: the kBlackLevelShare quantile of its pixels' darkest channel (an
// 8-bit level). Haze adds a constant to every channel and moves this quantile by as much; a gain
// scales it (0 stays 0). It assumes that some of the frame is nearly black in one channel
// (shadows, dark objects: the five captures' quantile is 0-4); in a frame with none it is the
// darkest colour's.
constexpr double kBlackLevelShare = 0.001;
// feet_inside: a foot farther than this beyond the tolerance from the hull's box is outside it
// (metres; pointPolygonTest's float rounding on table coordinates is about 1e-7 m).
constexpr double kFootBoxMargin_m = 1e-3;

// `nearer ? a : b` in the form that lets GCC vectorise the caller's loop over the points (speed):
// a select for a double; for an int a bit mask (with the select GCC 12 kept kmeans_from_labels'
// loop scalar with a branch per point: "control flow in loop").
inline double select_nearer(bool nearer, double a, double b) { return nearer ? a : b; }
inline int select_nearer(bool nearer, int a, int b) {
  const int mask = -static_cast<int>(nearer);  // all bits set when nearer
  return (a & mask) | (b & ~mask);
}

#if TASC_AVX2_DISPATCH
// pixel_chromas 4 pixels per AVX2 step, each lane pixel_chroma's operations: the channels as
// doubles, their sum (r + g) + b plus kChromaDarkOffset, 100 c / that sum per channel. Returns
// the number done (a multiple of 4).
TASC_AVX2 std::size_t pixel_chromas_avx2(const std::uint8_t* rgb, const std::uint32_t* px,
                                         std::size_t n, double* c0, double* c1, double* c2) {
  const __m256d hundred = _mm256_set1_pd(100.0), offset = _mm256_set1_pd(kChromaDarkOffset);
  std::size_t k = 0;
  for (; k + 4 <= n; k += 4) {
    std::array<const std::uint8_t*, 4> p;
    for (std::size_t t = 0; t < 4; ++t) p[t] = rgb + 3 * static_cast<std::size_t>(px[k + t]);
    const __m256d r = _mm256_cvtepi32_pd(_mm_setr_epi32(p[0][0], p[1][0], p[2][0], p[3][0]));
    const __m256d g = _mm256_cvtepi32_pd(_mm_setr_epi32(p[0][1], p[1][1], p[2][1], p[3][1]));
    const __m256d b = _mm256_cvtepi32_pd(_mm_setr_epi32(p[0][2], p[1][2], p[2][2], p[3][2]));
    const __m256d sum = _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(r, g), b), offset);
    _mm256_storeu_pd(c0 + k, _mm256_div_pd(_mm256_mul_pd(hundred, r), sum));
    _mm256_storeu_pd(c1 + k, _mm256_div_pd(_mm256_mul_pd(hundred, g), sum));
    _mm256_storeu_pd(c2 + k, _mm256_div_pd(_mm256_mul_pd(hundred, b), sum));
  }
  return k;
}
#endif

// The index of the nearest of four centres to (px, py, pz), the first on a tie: the squared
// distances (x - c)^2 summed x, y, z in T, compared in centre order from the first's (the same as
// from infinity: the distances are finite). Label: the index's type in the caller's loop
// (colour_modes carries it as a double so that its loop vectorises; speed).
template <class Label, class T, class Centre>
Label nearest_of_four(T px, T py, T pz, const Centre& c0, const Centre& c1, const Centre& c2,
                      const Centre& c3) {
  const auto dist2_to = [&](const Centre& c) {
    const T tx = px - c[0], ty = py - c[1], tz = pz - c[2];
    return tx * tx + ty * ty + tz * tz;
  };
  T b = dist2_to(c0);
  Label label = 0;
  const auto nearer = [&](const Centre& c, Label m) {
    const T d = dist2_to(c);
    const bool is_nearer = d < b;
    b = std::min(b, d);  // d < b ? d : b
    label = select_nearer(is_nearer, m, label);
  };
  nearer(c1, Label{1});
  nearer(c2, Label{2});
  nearer(c3, Label{3});
  return label;
}

// nearest_of_four over n points given as three arrays, into label_of: the two callers' passes,
// each compiled twice (TASC_AVX2_BODY: the loop vectorises, with AVX2 twice the points per step;
// the same operations per point in every lane, so the same labels; speed).
template <class Label, class T, class Centre>
TASC_AVX2_BODY void nearest_of_four_pass(const T* __restrict xs, const T* __restrict ys,
                                         const T* __restrict zs, std::size_t n, const Centre c0,
                                         const Centre c1, const Centre c2, const Centre c3,
                                         Label* __restrict label_of) {
  for (std::size_t k = 0; k < n; ++k)
    label_of[k] = nearest_of_four<Label>(xs[k], ys[k], zs[k], c0, c1, c2, c3);
}
// The pass compiled for AVX2 and for the baseline, chosen by cpu::use_avx2().
template <class Label, class T, class Centre>
TASC_AVX2 void nearest_of_four_avx2(const T* xs, const T* ys, const T* zs, std::size_t n,
                                    const Centre c0, const Centre c1, const Centre c2,
                                    const Centre c3, Label* label_of) {
  nearest_of_four_pass(xs, ys, zs, n, c0, c1, c2, c3, label_of);
}
template <class Label, class T, class Centre>
void nearest_of_four_baseline(const T* xs, const T* ys, const T* zs, std::size_t n, const Centre c0,
                              const Centre c1, const Centre c2, const Centre c3, Label* label_of) {
  nearest_of_four_pass(xs, ys, zs, n, c0, c1, c2, c3, label_of);
}
template <class Label, class T, class Centre>
void nearest_of_four_each(const T* xs, const T* ys, const T* zs, std::size_t n, const Centre c0,
                          const Centre c1, const Centre c2, const Centre c3, Label* label_of) {
  if (cpu::use_avx2())
    nearest_of_four_avx2(xs, ys, zs, n, c0, c1, c2, c3, label_of);
  else
    nearest_of_four_baseline(xs, ys, zs, n, c0, c1, c2, c3, label_of);
}
// colour_modes' pixels (double chromaticities, the label as a double: see nearest_of_four).
void nearest_of_four_pixels(const double* xs, const double* ys, const double* zs, std::size_t n,
                            std::array<double, 3> c0, std::array<double, 3> c1,
                            std::array<double, 3> c2, std::array<double, 3> c3, double* label_of) {
  nearest_of_four_each(xs, ys, zs, n, c0, c1, c2, c3, label_of);
}
// kmeans_from_labels' points (floats, int labels).
void nearest_of_four_points(const float* xs, const float* ys, const float* zs, std::size_t n,
                            std::array<float, 3> c0, std::array<float, 3> c1,
                            std::array<float, 3> c2, std::array<float, 3> c3, int* label_of) {
  nearest_of_four_each(xs, ys, zs, n, c0, c1, c2, c3, label_of);
}

}  // namespace

void pixel_chromas(const std::uint8_t* rgb, const std::uint32_t* px, std::size_t n, double* c0,
                   double* c1, double* c2) {
  std::size_t k = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) k = pixel_chromas_avx2(rgb, px, n, c0, c1, c2);
#endif
  for (; k < n; ++k) {
    const Eigen::Vector3d c = pixel_chroma(rgb + 3 * static_cast<std::size_t>(px[k]));
    c0[k] = c(0), c1[k] = c(1), c2[k] = c(2);
  }
}

int black_level(const RgbImage& rgb) {
  std::array<std::size_t, 256> count{};
  const std::size_t n = rgb.rgb.size() / 3;
  if (n > 0) {
    // Each pixel's darkest channel: OpenCV's split and per-element minimum (vectorised; speed),
    // then the count of each level.
    const cv::Mat pixels(1, static_cast<int>(n), CV_8UC3,
                         const_cast<std::uint8_t*>(rgb.rgb.data()));
    std::array<cv::Mat, 3> channel;
    cv::split(pixels, channel.data());
    cv::Mat darkest;
    cv::min(channel[0], channel[1], darkest);
    cv::min(darkest, channel[2], darkest);
    const std::uint8_t* d = darkest.ptr<std::uint8_t>();
    for (std::size_t i = 0; i < n; ++i) ++count[d[i]];
  }
  // A count exceeds kBlackLevelShare n exactly when it exceeds its floor.
  return level_of_rank(count, static_cast<std::size_t>(kBlackLevelShare * static_cast<double>(n)));
}

int level_of_rank(const std::array<std::size_t, 256>& count, std::size_t rank) {
  std::size_t below = 0;
  for (int level = 0; level < 256; ++level) {
    below += count[static_cast<std::size_t>(level)];
    if (below > rank) return level;
  }
  return 255;
}

namespace {

// A pixel's chromaticity over the frame's black level, 100 (c - k) / sum(c - k): the same under
// a global gain (c -> g c, k -> g k) and a haze (c -> c + h, k -> k + h), which pixel_chroma's
// dark offset and its sum are not (table_e's toy block and its container's lid, the parts' core
// medians: 15.2 apart at the capture, 15.0 at gain 0.8 and 13.5 with haze +20 in pixel_chroma,
// against surface_colour_min_difference 15; 16.3 in all three in this one: docs/perception.md,
// "Frames we do not have", session 10). No dark offset: a dark part's chromaticities spread
// wide, and Ashman's D (separation) does not take it apart. A pixel at the black level has no
// colour: neutral. The parts' test and the cut's leftover pixels use it; the k-means
// (colour_modes) stays on pixel_chroma (its modes are relative to each other).
Eigen::Vector3d relit_chroma(const std::uint8_t* p, int black) {
  const Eigen::Vector3d c(std::max(0, p[0] - black), std::max(0, p[1] - black),
                          std::max(0, p[2] - black));
  const double sum = c.sum();
  return sum > 0.0 ? Eigen::Vector3d(100.0 * c / sum) : Eigen::Vector3d::Constant(100.0 / 3.0);
}

// Union-find over a few elements (modes, parts).
struct Groups {
  std::vector<int> parent;
  explicit Groups(int n) : parent(static_cast<std::size_t>(n)) {
    std::iota(parent.begin(), parent.end(), 0);
  }
  int find(int a) {
    while (parent[static_cast<std::size_t>(a)] != a) a = parent[static_cast<std::size_t>(a)];
    return a;
  }
  void join(int a, int b) {
    a = find(a), b = find(b);
    if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }
  // Group number (0, 1, ... in order of first element) per element, and the number of groups.
  std::pair<std::vector<int>, int> numbered() {
    std::vector<int> out(parent.size(), -1), number(parent.size(), -1);
    int n = 0;
    for (std::size_t k = 0; k < parent.size(); ++k) {
      int& g = number[static_cast<std::size_t>(find(static_cast<int>(k)))];
      if (g < 0) g = n++;
      out[k] = g;
    }
    return {out, n};
  }
};

// A segment's image box plus one pixel (clipped to the image): OpenCV's watershed marks the
// border of its image as dams.
struct SegmentBox {
  int u0 = 0, v0 = 0, w = 0, h = 0, W = 0;
  int local(std::uint32_t px) const {
    return (static_cast<int>(px) / W - v0) * w + static_cast<int>(px) % W - u0;
  }
  std::uint32_t full(int j) const {
    return static_cast<std::uint32_t>((v0 + j / w) * W + u0 + j % w);
  }
};
SegmentBox box_of(const std::vector<std::uint32_t>& px, int W, int H) {
  int u0 = W, v0 = H, u1 = -1, v1 = -1;
  for (std::uint32_t p : px) {
    const int u = static_cast<int>(p) % W, v = static_cast<int>(p) / W;
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  u0 = std::max(0, u0 - 1), v0 = std::max(0, v0 - 1);
  u1 = std::min(W - 1, u1 + 1), v1 = std::min(H - 1, v1 + 1);
  return {u0, v0, u1 - u0 + 1, v1 - v0 + 1, W};
}
// Each pixel's box-local index (b.local), once per segment (speed: a division per call).
std::vector<int> local_of(const std::vector<std::uint32_t>& px, const SegmentBox& b) {
  std::vector<int> local(px.size());
  for (std::size_t k = 0; k < px.size(); ++k) local[k] = b.local(px[k]);
  return local;
}

// Colour modes of a segment's pixels: OpenCV's k-means (kColourModes clusters; kmeans_from_labels,
// its iterations bit for bit) on the chromaticities of at most kMaxModeSamples of them (evenly
// spaced; speed), started from the segment's principal chromaticity axis cut into equal ranges
// (deterministic: no random centres), then every pixel to its nearest centre. Mode per pixel (0 ..
// kColourModes - 1; a mode may be empty); all 0 when the colours do not spread along any axis.
// Modes are not joined here by their centres' distance: a blurred band between two colours is a
// mode near both, and would chain them; alike parts are one object below (split_segment), and a
// band is no part.
// The n_px chromaticities come as three arrays (component 0, 1, 2 per pixel; speed: the
// nearest-centre pass below is vectorised over them).
std::vector<int> colour_modes(const std::array<const double*, 3>& chroma, std::size_t n_px) {
  const std::size_t step = (n_px + kMaxModeSamples - 1) / kMaxModeSamples;
  std::vector<Eigen::Vector3d> sample;
  for (std::size_t k = 0; k < n_px; k += step)
    sample.emplace_back(chroma[0][k], chroma[1][k], chroma[2][k]);
  const int n = static_cast<int>(sample.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& c : sample) mean += c;
  mean /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& c : sample) cov += (c - mean) * (c - mean).transpose();
  const Eigen::Vector3d axis =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov / n).eigenvectors().col(
          2);  // largest eigenvalue's
  std::vector<double> t(sample.size());
  for (std::size_t k = 0; k < sample.size(); ++k) t[k] = (sample[k] - mean).dot(axis);
  const auto [lo, hi] = std::minmax_element(t.begin(), t.end());
  if (!(*hi - *lo > 0.0)) return std::vector<int>(n_px, 0);
  std::vector<std::array<float, 3>> data(sample.size());
  std::vector<int> labels(sample.size());
  for (std::size_t k = 0; k < sample.size(); ++k) {
    for (int e = 0; e < 3; ++e)
      data[k][static_cast<std::size_t>(e)] = static_cast<float>(sample[k](e));
    labels[k] =
        std::min(kColourModes - 1, static_cast<int>(kColourModes * (t[k] - *lo) / (*hi - *lo)));
  }
  const std::vector<std::array<float, 3>> centres =
      kmeans_from_labels(data, kColourModes, labels, kKmeansIterations, kKmeansEpsilon);
  using Centre = std::array<double, 3>;
  std::array<Centre, kColourModes> centre;
  for (std::size_t m = 0; m < centre.size(); ++m)
    for (std::size_t e = 0; e < 3; ++e) centre[m][e] = static_cast<double>(centres[m][e]);
  // Every pixel to its nearest centre, the first on a tie (nearest_of_four: (x - c)^2 summed x, y,
  // z in double, Eigen's squaredNorm of the difference in its order). The mode is carried as a
  // double so that the loop vectorises (speed), then converted.
  static_assert(kColourModes == 4, "the pass below is written for 4 centres");
  const std::unique_ptr<double[]> nearest(new double[n_px]);  // not zeroed (speed)
  nearest_of_four_pixels(chroma[0], chroma[1], chroma[2], n_px, centre[0], centre[1], centre[2],
                         centre[3], nearest.get());
  // (Converted as the vector is made: no zero fill first; the modes 0 .. 3 are exact doubles.)
  return std::vector<int>(nearest.get(), nearest.get() + n_px);
}

// The 8-connected components of a 0/1 mask (cv::connectedComponents' labels, 0 the background,
// into `comp`): their number with the background, and the label of the largest, the first on a
// tie (0 for an empty mask). Labelled from the mask's runs, the sizes summed over them
// (connected_components' labels: components.cpp; speed: OpenCV's labelling was 7.0 M on table_e,
// 31 calls; callgrind, session 20).
std::pair<int, int> largest_component(const cv::Mat& mask, cv::Mat& comp) {
  const MaskComponents c = mask_components(mask, 8);
  label_image(c, mask.rows, mask.cols, comp);
  if (c.n <= 2) return {c.n, c.n - 1};
  const std::vector<int> size = component_areas(c.runs, c.label, c.n);
  return {c.n, static_cast<int>(std::max_element(size.begin() + 1, size.end()) - size.begin())};
}

// One colour's largest 8-connected piece in the segment's box: its pixels (ascending) and their
// box-local indices, the share of the colour's pixels it holds and its area (px_area: each
// pixel's area_m2, summed in the piece's order). `colour`: the indices k (into px, ascending) of
// the colour's pixels; local: each pixel's box-local index.
struct Piece {
  std::vector<std::uint32_t> pixels;
  std::vector<int> local;
  double share = 0.0, area_m2 = 0.0;
};
Piece largest_piece(const std::vector<std::uint32_t>& px, const std::vector<int>& local,
                    const std::vector<double>& px_area, const std::vector<std::uint32_t>& colour,
                    const SegmentBox& b) {
  if (colour.empty()) return {};
  cv::Mat mask(b.h, b.w, CV_8U, cv::Scalar(0)), comp;
  std::vector<int> set(colour.size());
  for (std::size_t i = 0; i < colour.size(); ++i) {
    set[i] = local[colour[i]];
    mask.ptr<std::uint8_t>()[set[i]] = 1;
  }
  const int best = largest_component(mask, comp).second;
  // The component's pixels are the colour's pixels of px labelled best: px's order, ascending
  // (speed: the colour's pixels, not the box).
  // (Written by index into arrays of the colour's size, cut to the piece's after, the area summed
  // in a local: push_back's growth path kept the vectors and the sum in memory, reloaded and
  // stored per pixel; speed, the same pixels and the same sum.)
  Piece out;
  out.pixels.resize(colour.size()), out.local.resize(colour.size());
  std::uint32_t* pixels = out.pixels.data();
  int* local_px = out.local.data();
  const int* c = comp.ptr<int>();
  std::size_t m = 0;
  double area_m2 = 0.0;
  for (std::size_t i = 0; i < colour.size(); ++i)
    if (c[set[i]] == best) {
      const std::uint32_t k = colour[i];
      pixels[m] = px[k], local_px[m] = set[i], ++m, area_m2 += px_area[k];
    }
  out.pixels.resize(m), out.local.resize(m);
  out.area_m2 = area_m2;
  out.share = static_cast<double>(m) / static_cast<double>(colour.size());
  return out;
}

// The share of `part`'s pixels (every step-th) whose foot on the table lies inside `other`'s
// footprint hull or within `tolerance_m` of it (OpenCV's pointPolygonTest distance): a can's side
// wall seen obliquely is a thin crescent whose feet lie on its lid's outline, half of them just
// outside the lid's hull (table_a's meat can, table_d's small container: "Real captures",
// session 9). `footprint`: the other's footprint hull (approximate_hull of its pixels' feet, as
// cluster_of's).
double feet_inside(const std::vector<std::uint32_t>& part,
                   const std::vector<Eigen::Vector2d>& footprint, const TableGeometry& t,
                   double tolerance_m) {
  if (footprint.size() < 3) return 0.0;
  std::vector<cv::Point2f> hull;
  hull.reserve(footprint.size());
  for (const Eigen::Vector2d& h : footprint)
    hull.emplace_back(static_cast<float>(h.x()), static_cast<float>(h.y()));
  // A foot beyond the hull's box by more than the tolerance (and a millimetre, far above the
  // float rounding of pointPolygonTest's distance) is outside and farther than the tolerance:
  // pointPolygonTest would say so (speed: no call for it).
  const float reach = static_cast<float>(std::max(tolerance_m, 0.0) + kFootBoxMargin_m);
  float x0 = hull[0].x, x1 = hull[0].x, y0 = hull[0].y, y1 = hull[0].y;
  for (const cv::Point2f& h : hull)
    x0 = std::min(x0, h.x), x1 = std::max(x1, h.x), y0 = std::min(y0, h.y), y1 = std::max(y1, h.y);
  x0 -= reach, x1 += reach, y0 -= reach, y1 += reach;
  const std::size_t step = std::max<std::size_t>(1, part.size() / kFootSamples);
  std::size_t inside = 0, tested = 0;
  for (std::size_t i = 0; i < part.size(); i += step, ++tested) {
    const Eigen::Vector2d f = t.on_table(part[i]);
    const cv::Point2f foot(static_cast<float>(f.x()), static_cast<float>(f.y()));
    if (foot.x < x0 || foot.x > x1 || foot.y < y0 || foot.y > y1) continue;
    const double d = cv::pointPolygonTest(hull, foot, true);
    inside += d >= -tolerance_m ? 1 : 0;
  }
  return static_cast<double>(inside) / static_cast<double>(tested);
}

// A colour's part of a segment: its largest piece (pixels; its footprint hull only when a pair's
// feet are tested: piece_footprint) and that piece's core, the piece eroded by one pixel (off the
// blurred colour boundary: the colour image is blurred over a pixel or two), with its
// chromaticities and their per-channel median.
struct Part {
  std::vector<std::uint32_t> pixels;
  std::optional<std::vector<Eigen::Vector2d>> footprint;
  std::vector<int> core;  // box-local indices
  std::vector<Eigen::Vector3d> chroma;
  Eigen::Vector3d median = Eigen::Vector3d::Zero();
};

// Element n/2 of v in order (v is reordered: its callers refill it or, for the absolute
// deviations, use it in an order-free way; speed: no copy).
double median_of(std::vector<double>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// The part of colour m, or nullopt when the colour has no core.
std::optional<Part> part_of(const Piece& piece, const RgbImage& rgb, int black,
                            const SegmentBox& b) {
  cv::Mat mask(b.h, b.w, CV_8U, cv::Scalar(0));
  for (int j : piece.local) mask.ptr<std::uint8_t>()[j] = 1;
  cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  Part part;
  part.core.reserve(piece.pixels.size()), part.chroma.reserve(piece.pixels.size());
  // The core lies in the piece (an erosion keeps no pixel the piece has not): the piece's pixels
  // in their (ascending) order, the box's order (speed: the piece, not the box).
  for (std::size_t i = 0; i < piece.pixels.size(); ++i) {
    const int j = piece.local[i];
    if (mask.ptr<std::uint8_t>()[j]) {
      part.core.push_back(j);
      part.chroma.push_back(
          relit_chroma(&rgb.rgb[3 * static_cast<std::size_t>(piece.pixels[i])], black));
    }
  }
  if (part.core.empty()) return std::nullopt;
  std::vector<double> channel(part.chroma.size());
  for (int e = 0; e < 3; ++e) {
    for (std::size_t k = 0; k < part.chroma.size(); ++k) channel[k] = part.chroma[k](e);
    part.median(e) = median_of(channel);
  }
  part.pixels = piece.pixels;
  return part;
}

// The piece's footprint hull: cluster_of's (approximate_hull of the pixels' feet, in their
// order), without the cluster's box, top and area (speed).
const std::vector<Eigen::Vector2d>& piece_footprint(Part& p, const TableGeometry& t) {
  if (!p.footprint) {
    Eigen::Matrix2Xd foot(2, static_cast<Eigen::Index>(p.pixels.size()));
    for (std::size_t k = 0; k < p.pixels.size(); ++k)
      foot.col(static_cast<Eigen::Index>(k)) = t.on_table(p.pixels[k]);
    p.footprint = approximate_hull(foot);
  }
  return *p.footprint;
}

// The robust spread (1.4826 x the median absolute deviation: a normal distribution's sigma) of a
// part's core chromaticities projected on the unit direction u.
double sigma_along(const Part& p, const Eigen::Vector3d& u) {
  std::vector<double> x(p.chroma.size());
  for (std::size_t k = 0; k < x.size(); ++k) x[k] = p.chroma[k].dot(u);
  const double m = median_of(x);
  for (double& v : x) v = std::abs(v - m);
  return 1.4826 * median_of(x);
}

// Two parts' colours: the distance of their core medians and Ashman's D along the line through
// them, sqrt(2) d / sqrt(sigma_a^2 + sigma_b^2) (Ashman, Bird and Zepf 1994: two modes of a
// mixture are cleanly apart for D > 2). D is 0 (not computed: speed) for medians no more than
// min_difference apart, unless debug lines are logged (they print it).
std::pair<double, double> separation(const Part& a, const Part& b, double min_difference) {
  const Eigen::Vector3d delta = b.median - a.median;
  const double d = delta.norm();
  if (!(d > 0.0)) return {0.0, 0.0};
  if (!(d > min_difference) && !spdlog::should_log(spdlog::level::debug)) return {d, 0.0};
  const Eigen::Vector3d u = delta / d;
  const double sa = sigma_along(a, u), sb = sigma_along(b, u);
  const double pooled = std::sqrt(sa * sa + sb * sb);
  return {d, pooled > 0.0 ? std::sqrt(2.0) * d / pooled : std::numeric_limits<double>::infinity()};
}

// Each object of a cut segment one connected piece: the watershed on the colour image can leave
// a strip of one object's outline (a dark edge or a shadow of neither colour) to the other's
// marker, flooded around the object between (table_e: a strip of 1-6 px along the toy block's
// left edge went to the container, a piece apart from the container's own, and made the
// container's footprint hull cover the block: "Real captures", session 9). Every 8-connected
// piece of an object but its largest goes to the object it shares most 4-neighbour pixel pairs
// with (in the segment; a piece touching no other object stays). Pieces are taken in order of
// their object and their first pixel (deterministic).
// local: each pixel's box-local index in b.
void keep_objects_connected(std::vector<int>& object, int n_objects, const std::vector<int>& local,
                            const SegmentBox& b) {
  cv::Mat of(b.h, b.w, CV_32S, cv::Scalar(-1));
  for (std::size_t k = 0; k < local.size(); ++k) of.ptr<int>()[local[k]] = object[k];
  for (int g = 0; g < n_objects; ++g) {
    cv::Mat mask = of == g, comp;
    const auto [n, largest] = largest_component(mask, comp);
    if (n <= 2) continue;
    // Per piece, its contact pairs with every other object.
    std::vector<std::vector<int>> pairs(static_cast<std::size_t>(n),
                                        std::vector<int>(static_cast<std::size_t>(n_objects), 0));
    for (int y = 0; y < b.h; ++y)
      for (int x = 0; x < b.w; ++x) {
        const int c = comp.at<int>(y, x);
        if (c == 0 || c == largest) continue;
        for (const auto& [dx, dy] :
             {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
          if (x + dx < 0 || x + dx >= b.w || y + dy < 0 || y + dy >= b.h) continue;
          const int h = of.at<int>(y + dy, x + dx);
          if (h >= 0 && h != g) ++pairs[static_cast<std::size_t>(c)][static_cast<std::size_t>(h)];
        }
      }
    // Each piece's new object (-1: stays), then one pass over the box.
    std::vector<int> to(static_cast<std::size_t>(n), -1);
    for (int c = 1; c < n; ++c) {
      if (c == largest) continue;
      const std::vector<int>& pc = pairs[static_cast<std::size_t>(c)];
      const auto most = std::max_element(pc.begin(), pc.end());
      if (*most > 0) to[static_cast<std::size_t>(c)] = static_cast<int>(most - pc.begin());
    }
    for (int y = 0; y < b.h; ++y)
      for (int x = 0; x < b.w; ++x) {
        const int c = comp.at<int>(y, x);
        if (c > 0 && to[static_cast<std::size_t>(c)] >= 0)
          of.at<int>(y, x) = to[static_cast<std::size_t>(c)];
      }
  }
  for (std::size_t k = 0; k < local.size(); ++k) object[k] = of.ptr<int>()[local[k]];
}

// The objects of one segment (object per pixel of px, 0 keeping the segment; px_area: each
// pixel's area_m2), or empty when it stays whole.
std::vector<int> split_segment(int s, const std::vector<std::uint32_t>& px,
                               const std::vector<double>& px_area, const RgbImage& rgb, int black,
                               const TableGeometry& t, const GroundingOptions& o) {
  // Each pixel's pixel_chroma, as three arrays (not zeroed first; pixel_chromas: AVX2 4 pixels
  // per step; speed).
  const std::size_t n = px.size();
  const std::unique_ptr<double[]> chroma(new double[3 * n]);
  pixel_chromas(rgb.rgb.data(), px.data(), n, &chroma[0], &chroma[n], &chroma[2 * n]);
  const std::vector<int> mode = colour_modes({&chroma[0], &chroma[n], &chroma[2 * n]}, n);
  // The parts: each colour's largest piece, when it holds colour_mode_coherence of the colour
  // (print is scattered) and is an object's size.
  // A colour of less than min_visible_area_m2 has no part (its largest piece has less; the areas
  // summed in the same pixel order), and a segment without two other colours stays whole (speed:
  // no components).
  std::array<double, kColourModes> colour_area{};
  std::array<std::size_t, kColourModes> colour_size{};
  for (std::size_t k = 0; k < px.size(); ++k) {
    colour_area[static_cast<std::size_t>(mode[k])] += px_area[k];
    ++colour_size[static_cast<std::size_t>(mode[k])];
  }
  if (std::count_if(colour_area.begin(), colour_area.end(),
                    [&](double a) { return !(a < o.min_visible_area_m2); }) < 2)
    return {};
  // Each colour's pixels (their k, ascending) and each pixel's box-local index, once (speed).
  std::array<std::vector<std::uint32_t>, kColourModes> colour;
  for (std::size_t m = 0; m < colour.size(); ++m) colour[m].reserve(colour_size[m]);
  for (std::size_t k = 0; k < px.size(); ++k)
    colour[static_cast<std::size_t>(mode[k])].push_back(static_cast<std::uint32_t>(k));
  const SegmentBox b = box_of(px, rgb.width_px, rgb.height_px);
  const std::vector<int> local = local_of(px, b);
  std::vector<Part> parts;
  for (int m = 0; m < kColourModes; ++m) {
    if (colour_area[static_cast<std::size_t>(m)] < o.min_visible_area_m2) continue;
    const Piece piece = largest_piece(px, local, px_area, colour[static_cast<std::size_t>(m)], b);
    const double share = piece.share, area = piece.area_m2;
    if (piece.pixels.empty()) continue;
    // The core only for a piece that can be a part (speed).
    std::optional<Part> part = share >= o.colour_mode_coherence && area >= o.min_visible_area_m2
                                   ? part_of(piece, rgb, black, b)
                                   : std::nullopt;
    spdlog::debug(
        "split_colour_modes: segment {} ({} px, box u {}..{} v {}..{}): colour {}: largest piece "
        "{} px ({:.2f} of the colour), {:.1f} cm2, core {} px, median chroma ({:.1f} {:.1f} "
        "{:.1f}){}",
        s, px.size(), b.u0, b.u0 + b.w - 1, b.v0, b.v0 + b.h - 1, m, piece.pixels.size(), share,
        1e4 * area, part ? part->core.size() : 0, part ? part->median.x() : 0.0,
        part ? part->median.y() : 0.0, part ? part->median.z() : 0.0, part ? "" : ": no part");
    if (part) parts.push_back(std::move(*part));
  }
  if (parts.size() < 2) return {};
  // Parts apart: different colours (medians more than surface_colour_min_difference apart, each
  // compact beside that difference: Ashman's D over colour_mode_min_separation), standing side by
  // side. The others are one object.
  const int n_parts = static_cast<int>(parts.size());
  Groups together(n_parts);
  for (int i = 0; i < n_parts; ++i)
    for (int j = i + 1; j < n_parts; ++j) {
      Part &a = parts[static_cast<std::size_t>(i)], &c = parts[static_cast<std::size_t>(j)];
      const auto [d, ashman_d] = separation(a, c, o.surface_colour_min_difference);
      const bool colours_apart =
          d > o.surface_colour_min_difference && ashman_d > o.colour_mode_min_separation;
      // The feet (footprint hulls) only for different colours (speed); -1 when not tested.
      const double a_in_c =
          colours_apart ? feet_inside(a.pixels, piece_footprint(c, t), t, o.merge_gap_m) : -1.0;
      const double c_in_a =
          colours_apart ? feet_inside(c.pixels, piece_footprint(a, t), t, o.merge_gap_m) : -1.0;
      const bool apart = colours_apart && a_in_c <= o.colour_mode_max_overlap &&
                         c_in_a <= o.colour_mode_max_overlap;
      spdlog::debug(
          "split_colour_modes: segment {}: parts {} and {}: chroma {:.1f} apart, Ashman's D "
          "{:.1f}, feet inside the other {:.2f} / {:.2f}: {}",
          s, i, j, d, ashman_d, a_in_c, c_in_a, apart ? "apart" : "one object");
      if (!apart) together.join(i, j);
    }
  const auto [object_of_part, n_objects] = together.numbered();
  if (n_objects < 2) return {};
  // The cut: OpenCV watershed on the colour image in the segment's box, from each object's parts'
  // cores; pixels outside the segment are a background marker. Segment pixels the background or
  // a dam took go to the object of the part of nearest median chromaticity.
  const int background = n_objects + 1;
  cv::Mat image(b.h, b.w, CV_8UC3), markers(b.h, b.w, CV_32S, cv::Scalar(background));
  for (int y = 0; y < b.h; ++y)
    std::copy_n(&rgb.rgb[3 * (static_cast<std::size_t>(b.v0 + y) * rgb.width_px + b.u0)], 3 * b.w,
                image.ptr<std::uint8_t>(y));
  for (int j : local) markers.ptr<int>()[j] = 0;
  for (int i = 0; i < n_parts; ++i)
    for (int j : parts[static_cast<std::size_t>(i)].core)
      markers.ptr<int>()[j] = 1 + object_of_part[static_cast<std::size_t>(i)];
  cv::watershed(image, markers);
  std::vector<int> object(px.size());
  for (std::size_t k = 0; k < px.size(); ++k) {
    const int m = markers.ptr<int>()[local[k]];
    if (m >= 1 && m <= n_objects) {
      object[k] = m - 1;
      continue;
    }
    double best = std::numeric_limits<double>::infinity();
    const Eigen::Vector3d c = relit_chroma(&rgb.rgb[3 * px[k]], black);
    for (int i = 0; i < n_parts; ++i) {
      const double d = (c - parts[static_cast<std::size_t>(i)].median).norm();
      if (d < best) best = d, object[k] = object_of_part[static_cast<std::size_t>(i)];
    }
  }
  keep_objects_connected(object, n_objects, local, b);
  // The object of most pixels keeps the segment's number.
  std::vector<std::size_t> count(static_cast<std::size_t>(n_objects), 0);
  for (int g : object) ++count[static_cast<std::size_t>(g)];
  const int keeper = static_cast<int>(std::max_element(count.begin(), count.end()) - count.begin());
  for (int& g : object) g = g == keeper ? 0 : g < keeper ? g + 1 : g;
  spdlog::debug("split_colour_modes: segment {} cut into {} objects", s, n_objects);
  return object;
}

}  // namespace

void keep_objects_connected(std::vector<int>& object, int n_objects,
                            const std::vector<std::uint32_t>& px, int width_px, int height_px) {
  if (object.size() != px.size())
    throw std::invalid_argument("keep_objects_connected: object holds " +
                                std::to_string(object.size()) + " entries, px " +
                                std::to_string(px.size()) + ": one per pixel");
  if (width_px < 1 || height_px < 1)
    throw std::invalid_argument("keep_objects_connected: width_px " + std::to_string(width_px) +
                                " x height_px " + std::to_string(height_px) + " is no image");
  const std::size_t n_px = static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  for (std::size_t k = 0; k < px.size(); ++k) {
    if (object[k] < 0 || object[k] >= n_objects)
      throw std::invalid_argument("keep_objects_connected: object[" + std::to_string(k) + "] = " +
                                  std::to_string(object[k]) + " is outside 0 .. n_objects - 1 (" +
                                  std::to_string(n_objects) + " objects)");
    if (px[k] >= n_px)
      throw std::invalid_argument("keep_objects_connected: px[" + std::to_string(k) +
                                  "] = " + std::to_string(px[k]) + " is outside the " +
                                  std::to_string(width_px) + " x " + std::to_string(height_px) +
                                  " image");
    // Strictly ascending: each pixel once (the component sizes are counted over px, so a pixel
    // listed twice would count twice), in the order split_colour_modes' segments have.
    if (k > 0 && px[k] <= px[k - 1])
      throw std::invalid_argument("keep_objects_connected: px[" + std::to_string(k) +
                                  "] = " + std::to_string(px[k]) + " is not above px[" +
                                  std::to_string(k - 1) + "] = " + std::to_string(px[k - 1]) +
                                  ": the pixels must be strictly ascending");
  }
  if (px.empty()) return;
  const SegmentBox b = box_of(px, width_px, height_px);
  keep_objects_connected(object, n_objects, local_of(px, b), b);
}

// cv::kmeans's iterations rewritten (perception_internal.hpp says which). Its gate is the
// bit-exact test against cv::kmeans itself (SpeedHelpers.KmeansFromLabelsIsCvKmeans,
// tests/perception/test_speed_helpers.cpp: labels and centres == on 300 random sets): it mirrors
// OpenCV 4.6's modules/core/src/kmeans.cpp, so an OpenCV upgrade that changes that arithmetic
// fails that test first, before any answer moves. It relies on no floating-point contraction
// (no FMA: the project is built with -ffp-contract=off, cmake/TascWarnings.cmake).
// Why not cv::kmeans under cv::setNumThreads(1): that drops the thread dispatch, not the cost,
// since each point's distance to each centre is still an hal::normL2Sqr_ call (measured,
// callgrind, 10 sets of 2,000-4,096 quantised chromaticities, k 4, 20 iterations: cv::kmeans
// under setNumThreads(1) 84.1 M instructions, 1.14 M normL2Sqr_ calls and 110 parallel_for_ run
// in place; this function 23.0 M; docs/perception.md, "Speed, session 10: split_colour_modes"),
// and setNumThreads changes OpenCV's global state for the whole process (every other parallel
// OpenCV call of a caller's, e.g. cv::Canny).
std::vector<std::array<float, 3>> kmeans_from_labels(
    const std::vector<std::array<float, 3>>& points, int k, std::vector<int>& labels,
    int max_iterations, double epsilon) {
  using Centre = std::array<float, 3>;
  const std::size_t n = points.size(), n_centres = static_cast<std::size_t>(std::max(k, 0));
  if (k < 1 || n < n_centres)
    throw std::invalid_argument("kmeans_from_labels: k = " + std::to_string(k) +
                                " must be 1 .. the number of points (n = " + std::to_string(n) +
                                ")");
  if (labels.size() != n)
    throw std::invalid_argument("kmeans_from_labels: labels holds " +
                                std::to_string(labels.size()) + " entries, points " +
                                std::to_string(n) + ": one per point");
  for (std::size_t i = 0; i < n; ++i)
    if (labels[i] < 0 || labels[i] >= k)
      throw std::invalid_argument("kmeans_from_labels: labels[" + std::to_string(i) +
                                  "] = " + std::to_string(labels[i]) +
                                  " is outside 0 .. k - 1 (k = " + std::to_string(k) + ")");
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t e = 0; e < 3; ++e)
      if (!std::isfinite(points[i][e]))
        throw std::invalid_argument("kmeans_from_labels: points[" + std::to_string(i) + "][" +
                                    std::to_string(e) + "] = " + std::to_string(points[i][e]) +
                                    " is not finite");
  // OpenCV's criteria: the squared epsilon; 2 .. 100 iterations (2 for one cluster).
  const double epsilon2 = std::max(epsilon, 0.0) * std::max(epsilon, 0.0);
  const int iterations = k == 1 ? 2 : std::min(std::max(max_iterations, 2), 100);
  // hal::normL2Sqr_ on 3 floats: its SIMD blocks of 4 do not run; the float sum in order.
  const auto dist2 = [](const Centre& a, const Centre& b) {
    float d = 0.f;
    for (std::size_t e = 0; e < 3; ++e) {
      const float t = a[e] - b[e];
      d += t * t;
    }
    return static_cast<double>(d);
  };
  std::vector<Centre> centres(n_centres), old(n_centres);
  std::vector<int> count(n_centres);
  // The points' coordinates as three arrays and each point's best distance so far (not zeroed:
  // every entry is written before it is read; speed).
  const std::unique_ptr<float[]> coordinates(new float[4 * n]);
  float *x = coordinates.get(), *y = x + n, *z = y + n, *best = z + n;
  for (std::size_t i = 0; i < n; ++i) x[i] = points[i][0], y[i] = points[i][1], z[i] = points[i][2];
  // The points padded to 4 floats (the 4th 0), for the centre sums in one vector add per point
  // (each lane the same float sum in point order; speed).
  using Sum = std::array<float, 4>;
  const std::unique_ptr<Sum[]> padded(new Sum[n]);
  for (std::size_t i = 0; i < n; ++i) padded[i] = {points[i][0], points[i][1], points[i][2], 0.f};
  std::vector<Sum> sum(n_centres);
  for (int iter = 0;;) {
    double max_shift = iter == 0 ? std::numeric_limits<double>::max() : 0.0;
    std::swap(centres, old);
    // The centres of the current labels: float sums in point order.
    std::fill(sum.begin(), sum.end(), Sum{0.f, 0.f, 0.f, 0.f});
    std::fill(count.begin(), count.end(), 0);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t m = static_cast<std::size_t>(labels[i]);
      for (std::size_t e = 0; e < 4; ++e) sum[m][e] += padded[i][e];
      ++count[m];
    }
    for (std::size_t m = 0; m < n_centres; ++m) centres[m] = {sum[m][0], sum[m][1], sum[m][2]};
    // An empty cluster takes the point of the largest cluster farthest from that one's centre
    // (the last such point).
    for (std::size_t m = 0; m < n_centres; ++m) {
      if (count[m] != 0) continue;
      std::size_t largest = 0;
      for (std::size_t m1 = 1; m1 < n_centres; ++m1)
        if (count[largest] < count[m1]) largest = m1;
      const float scale = 1.f / static_cast<float>(count[largest]);
      Centre base;
      for (std::size_t e = 0; e < 3; ++e) base[e] = centres[largest][e] * scale;
      double max_d = 0.0;
      std::size_t farthest = 0;
      for (std::size_t i = 0; i < n; ++i) {
        if (static_cast<std::size_t>(labels[i]) != largest) continue;
        const double d = dist2(points[i], base);
        if (max_d <= d) max_d = d, farthest = i;
      }
      --count[largest];
      ++count[m];
      labels[farthest] = static_cast<int>(m);
      for (std::size_t e = 0; e < 3; ++e) {
        centres[largest][e] -= points[farthest][e];
        centres[m][e] += points[farthest][e];
      }
    }
    for (std::size_t m = 0; m < n_centres; ++m) {
      const float scale = 1.f / static_cast<float>(count[m]);
      for (std::size_t e = 0; e < 3; ++e) centres[m][e] *= scale;
      if (iter > 0) {
        double d = 0.0;
        for (std::size_t e = 0; e < 3; ++e) {
          const double t = static_cast<double>(centres[m][e] - old[m][e]);
          d += t * t;
        }
        max_shift = std::max(max_shift, d);
      }
    }
    // The last iteration keeps its labels (OpenCV only measures the distances then).
    if (++iter == iterations || max_shift <= epsilon2) break;
    // Each point to its nearest centre, the first on a tie (OpenCV's `min_dist > dist` from
    // DBL_MAX: for distances that are not NaN, the same as starting from centre 0's), one centre
    // at a time over the points (loops the compiler vectorises: the arrays through restrict
    // pointers, the label's select as a bit mask; with `nearer ? label : labels[i]` GCC 12 kept
    // the loop of centres 1.. scalar with a branch per point: "control flow in loop").
    const float* __restrict xs = x;
    const float* __restrict ys = y;
    const float* __restrict zs = z;
    float* __restrict best_d = best;
    int* __restrict label_of = labels.data();
    if (n_centres == static_cast<std::size_t>(kColourModes)) {
      // colour_modes' k: all centres per point (nearest_of_four in float: one pass, no stores of
      // the best distance; the same distances, compared in the same centre order).
      static_assert(kColourModes == 4, "the pass below is written for 4 centres");
      nearest_of_four_points(xs, ys, zs, n, centres[0], centres[1], centres[2], centres[3],
                             label_of);
      continue;
    }
    for (std::size_t m = 0; m < n_centres; ++m) {
      const float cx = centres[m][0], cy = centres[m][1], cz = centres[m][2];
      const int label = static_cast<int>(m);
      if (m == 0) {
        for (std::size_t i = 0; i < n; ++i) {
          const float tx = xs[i] - cx, ty = ys[i] - cy, tz = zs[i] - cz;
          best_d[i] = tx * tx + ty * ty + tz * tz;  // = normL2Sqr_'s 0 + tx^2 + ...: tx^2 >= +0
          label_of[i] = 0;
        }
        continue;
      }
      for (std::size_t i = 0; i < n; ++i) {
        const float tx = xs[i] - cx, ty = ys[i] - cy, tz = zs[i] - cz;
        const float d = tx * tx + ty * ty + tz * tz;
        const float b = best_d[i];
        const int nearer = -static_cast<int>(d < b);  // all bits set when nearer
        best_d[i] = std::min(b, d);                   // d < b ? d : b
        label_of[i] = (label & nearer) | (label_of[i] & ~nearer);
      }
    }
  }
  return centres;
}

int split_colour_modes(std::vector<int>& labels, const RgbImage& rgb, const TableGeometry& table,
                       const GroundingOptions& o, std::vector<int>* cut_from,
                       std::optional<int> black_given) {
  if (rgb.rgb.empty() || !o.colour_mode_split || !(o.colour_mode_coherence > 0.0) ||
      !(o.surface_colour_min_difference > 0.0)) {
    // The largest label (-1 for none; a plain max, which the compiler vectorises: speed).
    int max_label = -1;
    for (int l : labels) max_label = std::max(max_label, l);
    if (cut_from) cut_from->assign(static_cast<std::size_t>(max_label + 1), -1);
    return 0;
  }
  // Each segment's pixels, ascending (for_each_labelled: 8 negative labels, most of the frame,
  // passed over per SSE2 test), numbered up to the largest label met (speed: one pass, no
  // separate pass for the maximum).
  std::vector<std::vector<std::uint32_t>> segment;
  for_each_labelled(labels, [&](std::size_t i) {
    const auto l = static_cast<std::size_t>(labels[i]);
    if (l >= segment.size()) segment.resize(l + 1);
    segment[l].push_back(static_cast<std::uint32_t>(i));
  });
  const int max_label = static_cast<int>(segment.size()) - 1;
  if (cut_from) cut_from->assign(segment.size(), -1);
  const int black = black_given ? *black_given : black_level(rgb);
  spdlog::debug("split_colour_modes: black level {}", black);
  int next = max_label + 1, n_split = 0;
  std::vector<double> px_area;  // one segment's pixels' areas (reused)
  for (int s = 0; s <= max_label; ++s) {
    const std::vector<std::uint32_t>& px = segment[static_cast<std::size_t>(s)];
    // Two parts of an object's size at least.
    if (px.size() < 2) continue;
    // Each pixel's area once (the sums below add them in the same orders as before).
    px_area.resize(px.size());
    double area = 0.0;
    for (std::size_t k = 0; k < px.size(); ++k) area += px_area[k] = table.area_m2(px[k]);
    if (area < 2.0 * o.min_visible_area_m2) continue;
    const std::vector<int> object = split_segment(s, px, px_area, rgb, black, table, o);
    if (object.empty()) continue;
    ++n_split;
    const int first_new = next;
    int n_new = 0;
    for (std::size_t k = 0; k < px.size(); ++k)
      if (object[k] > 0) {
        labels[px[k]] = first_new + object[k] - 1;
        n_new = std::max(n_new, object[k]);
      }
    next += n_new;
    if (cut_from) {
      cut_from->resize(static_cast<std::size_t>(next), -1);
      (*cut_from)[static_cast<std::size_t>(s)] = s;
      for (int l = first_new; l < next; ++l) (*cut_from)[static_cast<std::size_t>(l)] = s;
    }
  }
  if (cut_from) cut_from->resize(static_cast<std::size_t>(next), -1);
  return n_split;
}

}  // namespace tasc::perception_detail
