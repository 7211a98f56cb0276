// Objects apart on real clutter (docs/perception.md, "Geometric path"): RealSense depth is smoothed
// across object boundaries (a 10 cm occlusion step becomes a ramp of several pixels), so
// neighbour-wise depth tests alone connect touching objects. Colour edges are sharp. The
// candidates are therefore (1) over-segmented by OpenCV's marker-based watershed on the colour
// image with depth as a further channel, seeded from the candidate pixels away from Canny colour
// edges and depth steps (one seed per depth-connected piece), with every non-candidate pixel as
// the background marker (table remnants next to the table are flooded from it), and (2) the
// resulting regions are merged by PCL's LCCP (locally convex connected patches) over the graph of
// regions that touch in 3-D: textured faces of one object (a can's label) join, touching objects
// meeting at a concave crease or a depth step stay apart. (3) Regions of uniformly different
// colour (distinct_surfaces: a chromaticity difference that neither region's own spread explains)
// are not adjacent for LCCP, whose convexity test joins touching objects with flat or convex
// contact (a plate beside a scale, a marker against a hammer) regardless of colour.
#include <pcl/point_types.h>
#include <pcl/segmentation/lccp_segmentation.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include "tasc/core/cpu_features.hpp"
#if TASC_AVX2_DISPATCH
#include <immintrin.h>
#endif

#include <spdlog/spdlog.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/core/softfloat.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <tuple>

#include "tasc/perception/perception_internal.hpp"

namespace tasc::perception_detail {

namespace {

// Watershed labels: 1 = background marker, seeds from 2; OpenCV marks dams with -1.
constexpr int kBackground = 1;
constexpr int kFirstSeed = 2;
// Depth channel of the watershed image: one grey level per this many metres (0.51 m range).
constexpr double kDepthCodeStepM = 0.002;
// Segment keys of regions that LCCP did not see (no contact): this + the region index.
constexpr std::uint32_t kUnmergedSegment = 1000000u;
// The crop keeps this many pixels around the candidates' bounding box.
constexpr int kCropMarginPx = 2;
// reassign_across_depth_steps: a part under min_seed_px moves only across steps of at least this
// many times depth_step's threshold (a mixed pixel of a smoothed boundary lies between the two
// surfaces, so some of its pairs are barely steps; docs/perception.md, "Centres of partly seen
// objects", session 9).
constexpr double kCleanStepFactor = 2.0;
// exposure_level: this quantile of the crop's pixels' brightest channel.
constexpr double kCannyLevelShare = 0.9;
// depth_halos: a halo region is more than this share table-coloured, and at most this share of
// its pixels lies nearer than its nearest object pixel by more than depth_jump_min_m.
constexpr double kHaloTableShare = 0.5;
constexpr double kHaloNearerShare = 0.1;

struct Region {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  std::size_t n = 0;
};

using PointT = pcl::PointXYZRGBA;

// The candidates' crop (plus kCropMarginPx) and the image-wide buffers it indexes into.
struct Crop : CandidateCrop {
  const PointCloud& cloud;
  const GroundingOptions& o;
  double fx_fy_px2 = 0.0;  // fx * fy of the camera; 0 when unknown
  // The candidates' crop pixels (x, y), row-major: the passes that only read or write candidates
  // walk this list, not the crop (speed: table_a's crop holds 231k pixels, 70k of them
  // candidates; the same pixels in the same order).
  std::vector<cv::Point> cand_px;
  // The least depth reading of cand_px (watershed_image's depth code origin), found as the list is
  // built (speed: one pass over the candidates fewer; the same minimum in the same order).
  double cand_z_min = std::numeric_limits<double>::infinity();
  double z_at(int x, int y) const { return cloud.points(2, static_cast<Eigen::Index>(full(x, y))); }
  // A depth step between two readings (the depth path's link test).
  bool jump(double za, double zb) const { return depth_step(za, zb, o); }
};

}  // namespace

cv::Mat canny_edges(const RgbImage& rgb, const CandidateCrop& crop, const GroundingOptions& o,
                    double focal_px, int black) {
  cv::Mat crop_rgb(crop.ch, crop.cw, CV_8UC3);
  for (int y = 0; y < crop.ch; ++y)
    std::copy_n(&rgb.rgb[3 * crop.full(0, y)], 3 * crop.cw, crop_rgb.ptr<std::uint8_t>(y));
  const double level = exposure_level(rgb, crop, black);
  const double gain =
      o.canny_reference_level > 0.0
          ? std::clamp(std::max(level, 0.0) / o.canny_reference_level, kMinCannyGain, kMaxCannyGain)
          : 1.0;
  const int octaves =
      focal_px > 0.0 && std::isfinite(focal_px)
          ? std::min(kMaxCannyOctaves,
                     static_cast<int>(std::lround(-std::log2(focal_px / kReferenceFocalPx))))
          : 0;
  cv::Mat edges;
  if (octaves <= 0) {
    cv::Canny(crop_rgb, edges, gain * o.canny_low, gain * o.canny_high, 3, true);
    return edges;
  }
  const int m = 1 << octaves;
  cv::Mat fine, fine_edges, back;
  cv::resize(crop_rgb, fine, cv::Size(m * crop.cw, m * crop.ch), 0, 0, cv::INTER_LINEAR);
  cv::Canny(fine, fine_edges, gain * o.canny_low, gain * o.canny_high, 3, true);
  cv::resize(fine_edges, back, crop_rgb.size(), 0, 0, cv::INTER_AREA);
  return back > 0;
}

namespace {
#if TASC_AVX2_DISPATCH
// depth_codes' rule for the four readings p[0], p[3], p[6], p[9], each lane the scalar rule's
// operations: the finite test as |z| <= DBL_MAX (false for NaN), the same subtraction and
// division, the rounding of cv::saturate_cast (cvRound's cvtsd2si, to nearest by MXCSR; out of
// range 0x80000000 as there), 255.0 in the lanes not finite. (Its constants are hoisted out of
// depth_codes_avx2's loop, where it is inlined.)
TASC_AVX2 inline __m128i depth_codes4(const double* p, double z_min, double step_m) {
  const __m256d magnitude = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffff));
  const __m256d largest = _mm256_set1_pd(std::numeric_limits<double>::max());
  const __m256d v = _mm256_set_pd(p[9], p[6], p[3], p[0]);
  const __m256d finite = _mm256_cmp_pd(_mm256_and_pd(v, magnitude), largest, _CMP_LE_OQ);
  const __m256d q = _mm256_div_pd(_mm256_sub_pd(v, _mm256_set1_pd(z_min)), _mm256_set1_pd(step_m));
  return _mm256_cvtpd_epi32(_mm256_blendv_pd(_mm256_set1_pd(255.0), q, finite));
}

// depth_codes 8 readings per AVX2 step (depth_codes4 twice), clamped to 0 .. 255 by two
// saturating packs (int32 -> int16 -> uint8: saturate_cast<uchar>(int)'s clamp). Returns the
// number coded (a multiple of 8).
TASC_AVX2 std::size_t depth_codes_avx2(const double* z, std::size_t n, double z_min, double step_m,
                                       std::uint8_t* code) {
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8, z += 24) {
    const __m128i c16 =
        _mm_packs_epi32(depth_codes4(z, z_min, step_m), depth_codes4(z + 12, z_min, step_m));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(code + k), _mm_packus_epi16(c16, c16));
  }
  return k;
}
#endif
}  // namespace

void depth_codes(const double* z, std::size_t n, double z_min, double step_m, std::uint8_t* code) {
  std::size_t k = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) k = depth_codes_avx2(z, n, z_min, step_m, code);
#endif
  for (; k < n; ++k) {
    const double v = z[3 * k];
    code[k] = std::isfinite(v) ? cv::saturate_cast<std::uint8_t>((v - z_min) / step_m) : 255;
  }
}

namespace {

// The watershed image (L, (a + b) / 2 of CIE Lab and the depth code) and Canny colour edges.
void watershed_image(const Crop& c, const RgbImage* rgb, const std::vector<std::uint8_t>& lab_px,
                     std::optional<int> black, cv::Mat& image, cv::Mat& edges) {
  // Every pixel of the image is written below (speed: no fill before).
  image = cv::Mat(c.ch, c.cw, CV_8UC3);
  const double z_min = c.cand_z_min;
  const bool have_rgb = rgb != nullptr && !rgb->rgb.empty();
  if (have_rgb) {
    // Canny on a copy of the crop (its border rule, not the pixels beyond the crop); the Lab
    // channels come from the frame's conversion (per pixel: the same as the crop's).
    edges = canny_edges(*rgb, c, c.o, c.fx_fy_px2 > 0.0 ? std::sqrt(c.fx_fy_px2) : 0.0,
                        black ? *black : black_level(*rgb));
  } else {
    edges = cv::Mat(c.ch, c.cw, CV_8U, cv::Scalar(0));
  }
  const double* points = c.cloud.points.data();  // point i's z at 3 i + 2
  const auto cw = static_cast<std::size_t>(c.cw);
  // A row's depth codes first, then the row's pixels (speed: depth_codes takes 8 readings,
  // watershed_pixels 16 pixels per AVX2 step; the same bytes).
  std::vector<std::uint8_t> code(cw);
  for (int y = 0; y < c.ch; ++y) {
    // Row pointers (speed; the same pixels in the same order).
    const std::size_t row = c.full(0, y);
    depth_codes(points + 3 * row + 2, cw, z_min, kDepthCodeStepM, code.data());
    std::uint8_t* px = image.ptr<std::uint8_t>(y);
    if (have_rgb) {
      watershed_pixels(&lab_px[3 * row], code.data(), cw, px);
    } else {
      for (std::size_t x = 0; x < cw; ++x, px += 3) px[0] = px[1] = 0, px[2] = code[x];
    }
  }
}

// Adds the depth steps (and missing readings) between candidates seed_edge_gap_px apart to the
// edge map, then widens it by that gap: seeds keep this far from any edge.
void add_depth_steps(const Crop& c, cv::Mat& edges) {
  const int g = std::max(1, c.o.seed_edge_gap_px);
  // The readings by image index (point i's z at 3 i + 2) and each neighbour's index offset
  // (speed: no index from (x, y) per neighbour; the same pairs in the same order).
  const double* points = c.cloud.points.data();
  const std::array<std::size_t, 2> offset = {static_cast<std::size_t>(g),
                                             static_cast<std::size_t>(g) * c.W};
  for (const cv::Point& q : c.cand_px) {
    const int x = q.x, y = q.y;
    const std::size_t i = c.full(x, y);
    const double z = points[3 * i + 2];
    for (std::size_t s = 0; s < offset.size(); ++s) {
      const int dx = s == 0 ? g : 0, dy = s == 0 ? 0 : g;
      if (x + dx >= c.cw || y + dy >= c.ch) continue;
      const double zq = points[3 * (i + offset[s]) + 2];
      if (!std::isfinite(zq) || c.jump(z, zq)) {
        edges.at<std::uint8_t>(y, x) = 255;
        edges.at<std::uint8_t>(y + dy, x + dx) = 255;
      }
    }
  }
  cv::dilate(edges, edges,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * g + 1, 2 * g + 1)));
}

// Pixels per piece of a segment_candidates labelling of candidates inside crop `c` (pieces are
// numbered 0, 1, ...: an array indexed by piece, not a map per pixel). Only the crop's candidates
// are read: the pieces label a subset of them (seed pixels, orphans), the image outside holds
// none (speed: the candidates' list, not the crop's rows; counts, so the order is no part).
std::vector<std::size_t> piece_sizes(const Crop& c, const std::vector<int>& pieces) {
  std::vector<std::size_t> size;
  for (const cv::Point& q : c.cand_px) {
    const int l = pieces[c.full(q.x, q.y)];
    if (l < 0) continue;
    if (static_cast<std::size_t>(l) >= size.size()) size.resize(static_cast<std::size_t>(l) + 1, 0);
    ++size[static_cast<std::size_t>(l)];
  }
  return size;
}

// Calls f(q) for each 8-neighbour q (crop index) of crop pixel (x, y) inside the cw x ch crop,
// in the order dy = -1, 0, 1 (outer), dx = -1, 0, 1 (inner): for a pixel off the crop's border
// without a bounds test per neighbour (speed; the same neighbours in the same order).
template <typename F>
void for_each_neighbour8(int x, int y, int cw, int ch, F&& f) {
  const int j = y * cw + x;
  if (x > 0 && y > 0 && x + 1 < cw && y + 1 < ch) {
    const std::array<int, 8> offsets = {-cw - 1, -cw, -cw + 1, -1, 1, cw - 1, cw, cw + 1};
    for (int o : offsets) f(static_cast<std::size_t>(j + o));
    return;
  }
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx)
      if (!(dx == 0 && dy == 0) && x + dx >= 0 && x + dx < cw && y + dy >= 0 && y + dy < ch)
        f(static_cast<std::size_t>((y + dy) * cw + x + dx));
}

// Watershed markers: every non-candidate pixel but the enclosed floors is the background (a floor
// would flood its hollow object's inner wall as background; it is flooded instead and filled after
// the split); each depth-connected piece of seedable candidates away from the edges (at least
// min_seed_px) is one seed. Returns the number of seeds; `seed_pixel` gets the first pixel
// (crop-local index) of each.
int seed_markers(const Crop& c, const std::vector<std::uint8_t>& cand,
                 const std::vector<std::uint8_t>& seedable, const std::vector<std::uint8_t>& floors,
                 const cv::Mat& edges, cv::Mat& markers, std::vector<int>& seed_pixel) {
  std::vector<std::uint8_t> seed_px(cand.size(), 0);
  for (const cv::Point& q : c.cand_px) {
    const std::size_t i = c.full(q.x, q.y);
    if (seedable[i] && !edges.at<std::uint8_t>(q.y, q.x)) seed_px[i] = 1;
  }
  const std::vector<int> pieces = segment_candidates(c.cloud, seed_px, c.o);
  const std::vector<std::size_t> piece_size = piece_sizes(c, pieces);
  markers = cv::Mat(c.ch, c.cw, CV_32S);  // every pixel written below (speed: no fill before)
  // The background first, row by row without a branch (0, flooded: an enclosed floor, or a
  // candidate in no seed), then the seeds over the candidates' list (speed: the crop's pixels
  // are mostly not candidates; the list is row-major, so the seeds keep their numbers).
  for (int y = 0; y < c.ch; ++y) {
    const std::size_t row = c.full(0, y);
    const std::uint8_t* cand_row = cand.data() + row;
    int* marker_row = markers.ptr<int>(y);
    if (floors.empty()) {
      for (int x = 0; x < c.cw; ++x) marker_row[x] = cand_row[x] ? 0 : kBackground;
    } else {
      const std::uint8_t* floor_row = floors.data() + row;
      for (int x = 0; x < c.cw; ++x) marker_row[x] = cand_row[x] | floor_row[x] ? 0 : kBackground;
    }
  }
  std::vector<int> seed_of_piece(piece_size.size(), 0);  // 0: no seed yet
  int n_seeds = 0;
  seed_pixel.clear();
  for (const cv::Point& q : c.cand_px) {
    const int l = pieces[c.full(q.x, q.y)];
    if (l < 0 || static_cast<int>(piece_size[static_cast<std::size_t>(l)]) < c.o.min_seed_px)
      continue;
    int& seed = seed_of_piece[static_cast<std::size_t>(l)];
    if (seed == 0) {
      seed = kFirstSeed + n_seeds++;
      seed_pixel.push_back(q.y * c.cw + q.x);
    }
    markers.at<int>(q.y, q.x) = seed;
  }
  return n_seeds;
}

// Region per crop pixel (0, 1, ...; -1 = none) from the flooded markers: dams (-1) between
// regions go to a neighbouring region of the nearest depth. `orphans` gets the seedable
// candidates left without a region, row-major (unseeded_pieces' input: the later stages before it
// move labelled pixels between regions and label no other pixel, so these are the pixels it
// would find; speed: no pass of its own over the candidates).
std::vector<int> resolve_dams(const Crop& c, const cv::Mat& markers,
                              const std::vector<std::uint8_t>& seedable,
                              std::vector<cv::Point>& orphans) {
  std::vector<int> label(static_cast<std::size_t>(c.cw) * c.ch, -1);
  for (const cv::Point& px : c.cand_px) {
    const int x = px.x, y = px.y;
    int m = markers.at<int>(y, x);
    if (m == -1) {
      double best = std::numeric_limits<double>::infinity();
      for (const auto& [dx, dy] :
           {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        if (x + dx < 0 || x + dx >= c.cw || y + dy < 0 || y + dy >= c.ch) continue;
        const int q = markers.at<int>(y + dy, x + dx);
        if (q < kFirstSeed) continue;
        const double dz = std::abs(c.z_at(x + dx, y + dy) - c.z_at(x, y));
        if (dz < best) best = dz, m = q;
      }
    }
    if (m >= kFirstSeed)
      label[static_cast<std::size_t>(y * c.cw + x)] = m - kFirstSeed;
    else if (seedable[c.full(x, y)])
      orphans.push_back(px);
  }
  return label;
}

// Disjoint sets as a parent vector (RegionSurfaces' runs, sparse_pieces' orphans): each element
// its own set at first, roots found by path halving, and a union's root the smaller of the two,
// so a root is its set's lowest element whatever order the links come in.
std::vector<int> singleton_sets(std::size_t n) {
  std::vector<int> parent(n);
  for (std::size_t k = 0; k < n; ++k) parent[k] = static_cast<int>(k);
  return parent;
}
int lowest_root(std::vector<int>& parent, int a) {
  while (parent[static_cast<std::size_t>(a)] != a)
    a = parent[static_cast<std::size_t>(a)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
  return a;
}
void unite_roots(std::vector<int>& parent, int ra, int rb) {
  parent[static_cast<std::size_t>(std::max(ra, rb))] = std::min(ra, rb);
}

// Each region's surface: its largest part 8-connected without a depth_step (ties: the first in
// row-major order). The other parts are pixels its flood took across a step and
// reassign_across_depth_steps left (mixed pixels, parts under min_seed_px), or pieces a later
// stage gave it. Found on runs (speed: one test per pixel, not eight): a run is a row's stretch
// of one region without a step between neighbours; two runs of one region in neighbouring rows
// are joined (union-find, the lower run number the root) when any 8-neighbour pair between them
// has no step; a part is a set of joined runs, numbered by its first run (its first pixel).
// `labelled_px` (optional): the crop pixels (x, y), row-major, that hold every label
// (segment_regions' candidates' list): the runs are built from it instead of the crop's rows
// (speed; the same labelled pixels in the same order, so the same runs). With PartBreaks::kNone,
// no pair is a step: the parts are each region's 8-connected components (split_at_creases).
enum class PartBreaks { kDepthSteps, kNone };
class RegionSurfaces {
 public:
  RegionSurfaces(const Crop& c, const std::vector<int>& label, int n_regions,
                 const std::vector<cv::Point>* labelled_px = nullptr,
                 PartBreaks breaks = PartBreaks::kDepthSteps)
      : cw_(c.cw),
        ch_(c.ch),
        run_of_(new int[label.size()]),
        largest_(static_cast<std::size_t>(n_regions), -1) {
    if (breaks == PartBreaks::kDepthSteps)
      build<true>(c, label, labelled_px);
    else
      build<false>(c, label, labelled_px);
  }
  // Every part in order of its first pixel: f(part, x, y, region, size), part the number of its
  // first run, (x, y) its first pixel.
  template <typename F>
  void for_each_part(F&& f) const {
    for (std::size_t k = 0; k < runs_.size(); ++k)
      if (root_[k] == static_cast<int>(k))
        f(static_cast<int>(k), runs_[k].x0, runs_[k].y, runs_[k].r, size_[k]);
  }
  // Region r's largest part (as for_each_part numbers it; -1: r has no pixel).
  int largest_part(int r) const { return largest_[static_cast<std::size_t>(r)]; }
  // Every part, numbered in order of its first pixel (row-major; a part's first run is its
  // root): each crop pixel's part (-1: none), and each part's pixel count and region.
  void parts(std::vector<int>& part, std::vector<int>& size, std::vector<int>& region) const {
    std::vector<int> id(runs_.size(), -1);
    size.clear(), region.clear();
    for (std::size_t k = 0; k < runs_.size(); ++k) {
      if (root_[k] != static_cast<int>(k)) continue;
      id[k] = static_cast<int>(size.size());
      size.push_back(size_[k]);
      region.push_back(runs_[k].r);
    }
    part.assign(static_cast<std::size_t>(cw_) * static_cast<std::size_t>(ch_), -1);
    for (std::size_t k = 0; k < runs_.size(); ++k) {
      const Run& run = runs_[k];
      int* row = part.data() + static_cast<std::ptrdiff_t>(run.y) * cw_;
      std::fill(row + run.x0, row + run.x1, id[static_cast<std::size_t>(root_[k])]);
    }
  }
  // Crop pixel (x, y), labelled r, is on r's surface.
  bool on(int x, int y, int r) const {
    const int run = run_of_[static_cast<std::size_t>(y) * static_cast<std::size_t>(cw_) +
                            static_cast<std::size_t>(x)];
    return root_[static_cast<std::size_t>(run)] == largest_[static_cast<std::size_t>(r)];
  }

 private:
  // The runs, their parts and each region's largest part; kSteps: pairs across a depth_step are
  // not linked (a compile-time choice: speed, no test of it per pair).
  template <bool kSteps>
  void build(const Crop& c, const std::vector<int>& label,
             const std::vector<cv::Point>* labelled_px) {
    const double* points = c.cloud.points.data();  // point i's z at 3 i + 2
    const auto z = [&](int x, int y) { return points[3 * c.full(x, y) + 2]; };
    // depth_step's options copied and the crop's width in a local (speed: a store to the runs
    // could alias them through the references, so they were reloaded per pixel; the same tests).
    const GroundingOptions o = c.o;
    const int cw = c.cw;
    const auto step = [&](double za, double zb) { return kSteps && depth_step(za, zb, o); };
    std::vector<int> row_start(static_cast<std::size_t>(c.ch) + 1, 0);
    // Labelled pixel x of row y (l, run, zr: the row's labels, runs and z at zr[3 x]) extends the
    // run of pixel x - 1 or starts one.
    const auto add = [&](int x, int y, const int* l, int* run, const double* zr) {
      if (x > 0 && l[x - 1] == l[x] && !step(zr[3 * (x - 1)], zr[3 * x]))
        ++runs_.back().x1;
      else
        runs_.push_back({x, x + 1, y, l[x]});
      run[x] = static_cast<int>(runs_.size()) - 1;
    };
    const auto row_of = [&](int y, const int*& l, int*& run, const double*& zr) {
      l = label.data() + static_cast<std::ptrdiff_t>(y) * cw;
      run = run_of_.get() + static_cast<std::ptrdiff_t>(y) * cw;
      zr = points + 3 * c.full(0, y) + 2;
    };
    const int* row_label = nullptr;
    int* row_run = nullptr;
    const double* row_z = nullptr;
    if (labelled_px != nullptr) {
      int next_row = 0;  // rows before it have their start
      for (const cv::Point& q : *labelled_px) {
        if (q.y >= next_row) {
          while (next_row <= q.y)
            row_start[static_cast<std::size_t>(next_row++)] = static_cast<int>(runs_.size());
          row_of(q.y, row_label, row_run, row_z);
        }
        if (row_label[q.x] >= 0) add(q.x, q.y, row_label, row_run, row_z);
      }
      while (next_row < c.ch)
        row_start[static_cast<std::size_t>(next_row++)] = static_cast<int>(runs_.size());
    } else {
      for (int y = 0; y < c.ch; ++y) {
        row_start[static_cast<std::size_t>(y)] = static_cast<int>(runs_.size());
        row_of(y, row_label, row_run, row_z);
        for (int x = 0; x < cw; ++x)
          if (row_label[x] >= 0) add(x, y, row_label, row_run, row_z);
      }
    }
    row_start[static_cast<std::size_t>(c.ch)] = static_cast<int>(runs_.size());
    root_ = singleton_sets(runs_.size());
    const auto find = [&](int k) { return lowest_root(root_, k); };
    // Run a (row y - 1) and run b (row y) have a step-free 8-neighbour pair.
    const auto linked = [&](const Run& a, const Run& b, int y) {
      for (int xb = std::max(b.x0, a.x0 - 1); xb <= std::min(b.x1 - 1, a.x1); ++xb)
        for (int xa = std::max(a.x0, xb - 1); xa <= std::min(a.x1 - 1, xb + 1); ++xa)
          if (!step(z(xb, y), z(xa, y - 1))) return true;
      return false;
    };
    for (int y = 1; y < c.ch; ++y) {
      int first = row_start[static_cast<std::size_t>(y) - 1];
      const int above_end = row_start[static_cast<std::size_t>(y)];
      for (int b = above_end; b < row_start[static_cast<std::size_t>(y) + 1]; ++b) {
        const Run& rb = runs_[static_cast<std::size_t>(b)];
        // Runs above in x order: those ending left of rb's neighbours reach no later run either.
        while (first < above_end && runs_[static_cast<std::size_t>(first)].x1 < rb.x0) ++first;
        for (int a = first; a < above_end && runs_[static_cast<std::size_t>(a)].x0 <= rb.x1; ++a) {
          const Run& ra = runs_[static_cast<std::size_t>(a)];
          if (ra.r != rb.r) continue;
          const int fa = find(a), fb = find(b);
          if (fa == fb || !linked(ra, rb, y)) continue;
          unite_roots(root_, fa, fb);
        }
      }
    }
    size_.assign(runs_.size(), 0);
    for (std::size_t k = 0; k < runs_.size(); ++k) {
      root_[k] = find(static_cast<int>(k));
      size_[static_cast<std::size_t>(root_[k])] += runs_[k].x1 - runs_[k].x0;
    }
    for (std::size_t k = 0; k < runs_.size(); ++k) {
      if (root_[k] != static_cast<int>(k)) continue;
      int& l = largest_[static_cast<std::size_t>(runs_[k].r)];
      if (l < 0 || size_[k] > size_[static_cast<std::size_t>(l)]) l = static_cast<int>(k);
    }
  }
  struct Run {
    int x0, x1, y, r;  // pixels x0 .. x1 - 1 of row y, region r
  };
  int cw_, ch_;
  std::vector<Run> runs_;  // in row-major order of their first pixel
  // Each labelled crop pixel's run (speed: no fill; the others are never read).
  std::unique_ptr<int[]> run_of_;
  std::vector<int> root_;     // each run's part: its lowest run
  std::vector<int> size_;     // each root run's part's pixel count
  std::vector<int> largest_;  // each region's largest part
};

// reassign_across_depth_steps; `labelled_px` (optional): the crop pixels (x, y), row-major, that
// hold every label (segment_regions' candidates' list): walked instead of the crop (speed; the
// same labelled pixels in the same order).
std::size_t reassign_across_depth_steps_with(const PointCloud& cloud_cam, const CandidateCrop& crop,
                                             const GroundingOptions& o,
                                             const std::vector<int>& seed_pixel, int& n_regions,
                                             std::vector<int>& label,
                                             const std::vector<cv::Point>* labelled_px) {
  const int cw = crop.cw, ch = crop.ch;
  const std::size_t n = static_cast<std::size_t>(cw) * static_cast<std::size_t>(ch);
  // The crop-local indices of the pixels that may hold a label, ascending: labelled(t) for t <
  // n_labelled (a loop, not a callback: the flood below stays inline).
  const std::size_t n_labelled = labelled_px ? labelled_px->size() : n;
  const auto labelled = [&](std::size_t t) {
    if (!labelled_px) return t;
    const cv::Point& q = (*labelled_px)[t];
    return static_cast<std::size_t>(q.y * cw + q.x);
  };
  // Each labelled pixel's depth (speed: no fill; only labelled pixels' depths are read below), and
  // the number of labels, in one pass (speed; each reads the pixel's own label only).
  const std::unique_ptr<double[]> z(new double[n]);
  int n_labels = 0;
  for (std::size_t t = 0; t < n_labelled; ++t) {
    const std::size_t j = labelled(t);
    if (label[j] < 0) continue;
    z[j] = cloud_cam.points(2, static_cast<Eigen::Index>(crop.full(static_cast<int>(j))));
    n_labels = std::max(n_labels, label[j] + 1);
  }
  const auto step_free = [&](std::size_t a, std::size_t b) { return !depth_step(z[a], z[b], o); };
  // Parts: 8-connected, same region, no depth step between neighbours (RegionSurfaces' parts,
  // numbered in order of their first pixel). Part p's pixels are order[start[p] .. start[p + 1])
  // (one array, no allocation per part: most parts are single mixed pixels; in row-major order
  // within a part, which no test below depends on: counts, and the best region by count).
  std::vector<int> part, size_of_part, region_of_part;
  RegionSurfaces(Crop{crop, cloud_cam, o, 0.0, {}}, label, n_labels, labelled_px)
      .parts(part, size_of_part, region_of_part);
  const std::size_t n_parts = size_of_part.size();
  std::vector<int> start(n_parts + 1, 0), order(static_cast<std::size_t>(n_labelled));
  for (std::size_t p = 0; p < n_parts; ++p) start[p + 1] = start[p] + size_of_part[p];
  {
    std::vector<int> next(start.begin(), start.end() - 1);
    for (std::size_t t = 0; t < n_labelled; ++t) {
      const std::size_t j = labelled(t);
      if (part[j] >= 0)
        order[static_cast<std::size_t>(next[static_cast<std::size_t>(part[j])]++)] =
            static_cast<int>(j);
    }
  }
  const auto part_size = [&](std::size_t p) {
    return static_cast<std::size_t>(start[p + 1] - start[p]);
  };
  const auto pixels_of = [&](std::size_t p) {
    return std::pair{order.begin() + start[p], order.begin() + start[p + 1]};
  };
  if (n_parts == 0) return 0;
  // The part that keeps each region: its seed's (a region without a seed keeps its largest).
  std::vector<int> keeper(n_parts, 0);
  std::vector<int> largest;
  for (std::size_t p = 0; p < n_parts; ++p) {
    const auto r = static_cast<std::size_t>(region_of_part[p]);
    if (r >= largest.size()) largest.resize(r + 1, -1);
    if (largest[r] < 0 || part_size(p) > part_size(static_cast<std::size_t>(largest[r])))
      largest[r] = static_cast<int>(p);
  }
  for (std::size_t r = 0; r < largest.size(); ++r) {
    int k = largest[r];
    if (r < seed_pixel.size() &&
        label[static_cast<std::size_t>(seed_pixel[r])] == static_cast<int>(r))
      k = part[static_cast<std::size_t>(seed_pixel[r])];
    if (k >= 0) keeper[static_cast<std::size_t>(k)] = 1;
  }
  std::size_t moved = 0;
  std::vector<int> to(n_parts, -1);
  // A clean step: at least kCleanStepFactor times depth_step's threshold (see the header).
  const auto clean_step = [&](std::size_t a, std::size_t b) {
    return std::abs(z[a] - z[b]) >= kCleanStepFactor * depth_step_threshold_m(z[a], z[b], o);
  };
  // Other region -> step-free pixel pairs (a short list, reused: most parts are single pixels).
  std::vector<std::pair<int, int>> free_pairs;
  for (std::size_t p = 0; p < n_parts; ++p) {
    if (keeper[p]) continue;
    const bool small = static_cast<int>(part_size(p)) < o.min_seed_px;
    const int r = region_of_part[p];
    int crossing = 0;       // pairs meeting the rest of its region across a depth step
    bool all_clean = true;  // every crossing pair a clean step
    free_pairs.clear();
    for (auto [it, end] = pixels_of(p); it != end; ++it) {
      const int j = *it;
      // (8-neighbours in the same order as a dy, dx loop: for_each_neighbour8.)
      for_each_neighbour8(j % cw, j / cw, cw, ch, [&](std::size_t q) {
        const int lq = label[q];
        if (lq < 0 || part[q] == static_cast<int>(p)) return;
        if (lq == r) {
          ++crossing;
          all_clean = all_clean && clean_step(static_cast<std::size_t>(j), q);
        } else if (step_free(static_cast<std::size_t>(j), q)) {
          auto f = std::find_if(free_pairs.begin(), free_pairs.end(),
                                [lq](const std::pair<int, int>& e) { return e.first == lq; });
          if (f == free_pairs.end()) f = free_pairs.insert(free_pairs.end(), {lq, 0});
          ++f->second;
        }
      });
    }
    if (crossing == 0) continue;
    if (free_pairs.empty()) {
      if (!small && static_cast<int>(part_size(p)) >= o.min_cluster_px) to[p] = n_regions++;
      continue;
    }
    int best = -1, best_pairs = 0;  // the most pairs; of equal counts the lowest region
    for (const auto& [lq, pairs] : free_pairs)
      if (pairs > best_pairs || (pairs == best_pairs && lq < best)) best = lq, best_pairs = pairs;
    if (small && !(all_clean && best_pairs >= o.min_contact_pairs && best_pairs > crossing))
      continue;
    to[p] = best;
  }
  for (std::size_t p = 0; p < n_parts; ++p) {
    if (to[p] < 0) continue;
    for (auto [it, end] = pixels_of(p); it != end; ++it)
      label[static_cast<std::size_t>(*it)] = to[p];
    moved += part_size(p);
  }
  return moved;
}

}  // namespace

std::size_t reassign_across_depth_steps(const PointCloud& cloud_cam, const CandidateCrop& crop,
                                        const GroundingOptions& o,
                                        const std::vector<int>& seed_pixel, int& n_regions,
                                        std::vector<int>& label) {
  return reassign_across_depth_steps_with(cloud_cam, crop, o, seed_pixel, n_regions, label,
                                          nullptr);
}

namespace {

// window_normals' sums per pixel: the gradient in u (x, y, z, 1), then in v.
constexpr std::size_t kGradientSums = 8;

#if TASC_AVX2_DISPATCH
// window_row_sums' running sums for x = 1 .. cw - 1 from s (the sums at x = 0), the eight sums
// as two AVX2 quadruples (speed; each lane the same operations as the SSE2 pairs).
__attribute__((target("avx2"))) void running_row_sums_avx2(const float* padded, int cw, int h,
                                                           const double* s, double* out) {
  const std::size_t K = kGradientSums;
  __m256d s03 = _mm256_loadu_pd(s), s47 = _mm256_loadu_pd(s + 4);
  for (int x = 0; x + 1 < cw; ++x) {
    const float* in = padded + static_cast<std::size_t>(x + 2 * h + 1) * K;
    const float* old = padded + static_cast<std::size_t>(x) * K;
    s03 = _mm256_add_pd(
        s03, _mm256_sub_pd(_mm256_cvtps_pd(_mm_loadu_ps(in)), _mm256_cvtps_pd(_mm_loadu_ps(old))));
    s47 = _mm256_add_pd(s47, _mm256_sub_pd(_mm256_cvtps_pd(_mm_loadu_ps(in + 4)),
                                           _mm256_cvtps_pd(_mm_loadu_ps(old + 4))));
    double* o = out + static_cast<std::size_t>(x + 1) * K;
    _mm256_storeu_pd(o, s03), _mm256_storeu_pd(o + 4, s47);
  }
}

// window_normals' column step for a row of n pixels, four doubles per AVX2 step: s = SUM + R(y +
// h) as float into `sums`, SUM = s - R(y - h) (speed; the SSE2 pairs' operations lane for lane,
// every pixel converted).
__attribute__((target("avx2"))) void column_sums_avx2(double* column, const double* plus,
                                                      const double* minus, std::size_t n,
                                                      float* sums) {
  for (std::size_t k = 0; k < n * kGradientSums; k += 4) {
    const __m256d s = _mm256_add_pd(_mm256_loadu_pd(column + k), _mm256_loadu_pd(plus + k));
    _mm256_storeu_pd(column + k, _mm256_sub_pd(s, _mm256_loadu_pd(minus + k)));
    _mm_storeu_ps(sums + k, _mm256_cvtpd_ps(s));
  }
}
#endif

// Row sums of one row for window_normals: the sums (doubles) of 2 h + 1 consecutive pixels'
// kGradientSums floats of `padded` (the row with h zero pixels either side), for each of the row's
// cw pixels, in the order of OpenCV's box filter (cv::boxFilter on CV_32F sums in double; its row
// sum): s = 0 + P[0] + ... + P[2 h], then s += P[x + 2 h + 1] - P[x] (each difference in double);
// (for a 3- or 5-wide window with a NaN in it the result differs from cv::boxFilter's: the running
// sum carries the NaN on; production gradients are finite, docs/perception.md "Speed, session 15
// (regions)"); the running sums with AVX2 where `avx2`.
void window_row_sums(const float* padded, int cw, int h, bool avx2, double* out) {
  const std::size_t K = kGradientSums;
  std::array<double, kGradientSums> s{};
  for (int j = 0; j <= 2 * h; ++j)
    for (std::size_t k = 0; k < K; ++k) s[k] += static_cast<double>(padded[j * K + k]);
  for (std::size_t k = 0; k < K; ++k) out[k] = s[k];
#if TASC_AVX2_DISPATCH
  if (avx2) {
    running_row_sums_avx2(padded, cw, h, s.data(), out);
    return;
  }
#else
  (void)avx2;
#endif
  int x = 0;
#if defined(__SSE2__)
  // The eight sums as four SSE2 pairs (speed; each lane the same operations).
  __m128d s01 = _mm_loadu_pd(s.data()), s23 = _mm_loadu_pd(s.data() + 2);
  __m128d s45 = _mm_loadu_pd(s.data() + 4), s67 = _mm_loadu_pd(s.data() + 6);
  for (; x + 1 < cw; ++x) {
    const float* in = padded + static_cast<std::size_t>(x + 2 * h + 1) * K;
    const float* old = padded + static_cast<std::size_t>(x) * K;
    const __m128 in03 = _mm_loadu_ps(in), in47 = _mm_loadu_ps(in + 4);
    const __m128 old03 = _mm_loadu_ps(old), old47 = _mm_loadu_ps(old + 4);
    s01 = _mm_add_pd(s01, _mm_sub_pd(_mm_cvtps_pd(in03), _mm_cvtps_pd(old03)));
    s23 = _mm_add_pd(s23, _mm_sub_pd(_mm_cvtps_pd(_mm_movehl_ps(in03, in03)),
                                     _mm_cvtps_pd(_mm_movehl_ps(old03, old03))));
    s45 = _mm_add_pd(s45, _mm_sub_pd(_mm_cvtps_pd(in47), _mm_cvtps_pd(old47)));
    s67 = _mm_add_pd(s67, _mm_sub_pd(_mm_cvtps_pd(_mm_movehl_ps(in47, in47)),
                                     _mm_cvtps_pd(_mm_movehl_ps(old47, old47))));
    double* o = out + static_cast<std::size_t>(x + 1) * K;
    _mm_storeu_pd(o, s01), _mm_storeu_pd(o + 2, s23);
    _mm_storeu_pd(o + 4, s45), _mm_storeu_pd(o + 6, s67);
  }
#else
  for (; x + 1 < cw; ++x) {
    const float* in = padded + static_cast<std::size_t>(x + 2 * h + 1) * K;
    const float* old = padded + static_cast<std::size_t>(x) * K;
    double* o = out + static_cast<std::size_t>(x + 1) * K;
    for (std::size_t k = 0; k < K; ++k)
      o[k] = s[k] += static_cast<double>(in[k]) - static_cast<double>(old[k]);
  }
#endif
}

// Surface normals of the crop's candidates (crop-local columns; NaN where none): the cross product
// of the mean 3-D gradients in u and in v over a (2 half_px + 1) square window, the gradient of a
// pixel being the difference of its two neighbours' points (twice the one-sided difference where
// one neighbour is not a candidate or lies across a depth step; none where neither is): PCL's
// AVERAGE_3D_GRADIENT integral-image normals. Oriented toward the camera; NaN when fewer than half
// of the window's gradients exist. The window sums are OpenCV's box filter (cv::boxFilter,
// unnormalised, zero border) operation for operation: row sums (window_row_sums), then per column
// s = SUM + R(y + h), the output float(s), SUM = s - R(y - h), SUM starting at R(0) + ... +
// R(h - 1) (speed: rows of the gradients in u and v together, computed as they are summed; no
// gradient images; the same doubles, so the same floats).
Eigen::Matrix3Xf window_normals(const Crop& c, const std::vector<std::uint8_t>& cand, int half_px) {
  const int cw = c.cw, ch = c.ch, h = half_px;
  const std::size_t K = kGradientSums, ucw = static_cast<std::size_t>(cw);
  // Crop pixel (x, y)'s point (as float) from its image index; image rows are W points apart.
  const double* points = c.cloud.points.data();
  const auto point = [&](std::size_t i) {
    return Eigen::Vector3f(static_cast<float>(points[3 * i]), static_cast<float>(points[3 * i + 1]),
                           static_cast<float>(points[3 * i + 2]));
  };
  const auto W = static_cast<std::size_t>(c.W);
  // One row's gradients (h zero pixels either side), the row sums of the last 2 h + 1 rows (a
  // ring), a row of zeros (the rows beyond the crop) and the column sums.
  std::vector<float> padded((ucw + 2 * static_cast<std::size_t>(h)) * K, 0.0f);
  const std::size_t ring = 2 * static_cast<std::size_t>(h) + 1;
  // (Each ring row is written before it is read: no fill; speed.)
  const std::unique_ptr<double[]> row_sums(new double[ring * ucw * K]);
  std::vector<double> zero_row(ucw * K, 0.0), column(ucw * K, 0.0);
  // Row y's candidates: c.cand_px[first .. last) (the list is row-major; rows are visited in
  // order, so a cursor finds them: speed, the rows' other pixels are not visited).
  const std::vector<cv::Point>& cand_px = c.cand_px;
  const auto row_candidates = [&](std::size_t& cursor, int y) {
    const std::size_t first = cursor;
    while (cursor < cand_px.size() && cand_px[cursor].y == y) ++cursor;
    return std::pair{first, cursor};
  };
  std::size_t gradient_cursor = 0;
  // Row y's candidates c.cand_px[row_first[y] .. row_first[y + 1]), as the gradient pass finds
  // them (speed: the AVX2 column step, h rows behind, reads them without a cursor of its own).
  std::vector<std::size_t> row_first(static_cast<std::size_t>(ch) + 1, 0);
  // Each pixel's step-free link to the pixel below (set at row y's candidates, read at row y + 1's
  // where the pixel above is a candidate, so never stale): the row above's and this row's.
  std::vector<std::uint8_t> link_up(ucw), link_down(ucw);
  // Row y's gradients into `padded`, at its candidates only: every other entry is zero (written
  // only here, and zeroed again by clear_row after the row's sums; speed: no fill per pixel).
  // Each pair of neighbouring candidates is tested for a depth step once, not from both ends (the
  // left one's test carried to the right one, the upper one's kept in link_down; depth_step is
  // symmetric, NaN readings included: speed, the same links, points and floats).
  const auto gradients_of_row = [&](int y) {
    const std::size_t row = c.full(0, y);
    const auto [first, last] = row_candidates(gradient_cursor, y);
    row_first[static_cast<std::size_t>(y)] = first,
    row_first[static_cast<std::size_t>(y) + 1] = last;
    std::swap(link_up, link_down);
    int left_x = -2;  // the last candidate of the row (its point and its link to the right)
    Eigen::Vector3f left_p = Eigen::Vector3f::Zero();
    bool left_link = false;
    for (std::size_t t = first; t < last; ++t) {
      const int x = cand_px[t].x;
      const std::size_t i = row + static_cast<std::size_t>(x);
      float* g = padded.data() + static_cast<std::size_t>(x + h) * K;
      const Eigen::Vector3f p = point(i);
      // Whether neighbour j (lo or hi; `has`: inside the crop) is a candidate without a depth step
      // to p, its point into q when it is a candidate.
      const auto linked = [&](bool has, std::size_t j, Eigen::Vector3f& q) {
        if (!has || cand[j] == 0) return false;
        q = point(j);
        return !c.jump(q.z(), p.z());
      };
      // Central difference, or one-sided (doubled) at the candidates' border and at a step.
      const auto gradient = [&](bool lo, const Eigen::Vector3f& p_lo, bool hi,
                                const Eigen::Vector3f& p_hi, float* gk) {
        if (!lo && !hi) return;
        const Eigen::Vector3f d = lo && hi ? Eigen::Vector3f(p_hi - p_lo)
                                  : hi     ? Eigen::Vector3f(2.0f * (p_hi - p))
                                           : Eigen::Vector3f(2.0f * (p - p_lo));
        gk[0] = d.x(), gk[1] = d.y(), gk[2] = d.z(), gk[3] = 1.0f;
      };
      Eigen::Vector3f p_hi = p;
      const bool lo_u = left_x == x - 1 && left_link;
      const bool hi_u = linked(x + 1 < cw, i + 1, p_hi);
      gradient(lo_u, left_p, hi_u, p_hi, g);
      left_x = x, left_p = p, left_link = hi_u;
      Eigen::Vector3f p_lo = p;
      p_hi = p;
      const bool lo_v = y > 0 && cand[i - W] != 0 && link_up[static_cast<std::size_t>(x)] != 0;
      if (lo_v) p_lo = point(i - W);
      const bool hi_v = linked(y + 1 < ch, i + W, p_hi);
      link_down[static_cast<std::size_t>(x)] = hi_v;
      gradient(lo_v, p_lo, hi_v, p_hi, g + 4);
    }
    return std::pair{first, last};
  };
  // (0.0f is all zero bits: memset's constant-size stores, not a loop of K floats; speed.)
  const auto clear_row = [&](std::pair<std::size_t, std::size_t> range) {
    for (std::size_t t = range.first; t < range.second; ++t)
      std::memset(padded.data() + static_cast<std::size_t>(cand_px[t].x + h) * K, 0,
                  kGradientSums * sizeof(float));
  };
  const auto ring_row = [&](int r) {
    return row_sums.get() + static_cast<std::size_t>(r) % ring * ucw * K;
  };
  const float min_count = 0.5f * static_cast<float>((2 * h + 1) * (2 * h + 1));
  // Every column is written below (NaN where there is no normal): no fill beforehand.
  Eigen::Matrix3Xf out(3, static_cast<Eigen::Index>(cw) * ch);
  const Eigen::Vector3f none = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  // Column `col`'s normal from candidate i's window sums f (as floats).
  const auto set_normal = [&](const float* f, std::size_t i, Eigen::Index col) {
    if (f[3] < min_count || f[7] < min_count) return;
    Eigen::Vector3f n = Eigen::Vector3f(f[0], f[1], f[2]).cross(Eigen::Vector3f(f[4], f[5], f[6]));
    if (!(n.norm() > 0.0f)) return;
    n.normalize();
    if (n.dot(point(i)) > 0.0f) n = -n;  // toward the camera
    out.col(col) = n;
  };
  const bool avx2 = cpu::use_avx2();
  std::vector<float> row_floats(avx2 ? ucw * K : 0);  // the AVX2 column step's float sums
  for (int r = 0; r < ch + h; ++r) {
    const double* plus = zero_row.data();  // R(r), zero beyond the crop
    if (r < ch) {
      const auto range = gradients_of_row(r);
      window_row_sums(padded.data(), cw, h, avx2, ring_row(r));
      clear_row(range);
      plus = ring_row(r);
    }
    if (r < h) {  // SUM = R(0) + ... + R(h - 1)
      for (std::size_t k = 0; k < ucw * K; ++k) column[k] += plus[k];
      continue;
    }
    const int y = r - h;
    const double* minus = y - h >= 0 ? ring_row(y - h) : zero_row.data();
    const std::size_t row = c.full(0, y);
#if TASC_AVX2_DISPATCH
    if (avx2) {
      column_sums_avx2(column.data(), plus, minus, ucw, row_floats.data());
      // The row's columns NaN, then its candidates' normals (speed: the fill vectorised, the
      // other pixels not visited; the same columns).
      std::fill_n(out.data() + 3 * static_cast<std::size_t>(y) * ucw, 3 * ucw, none.x());
      const std::size_t first = row_first[static_cast<std::size_t>(y)],
                        last = row_first[static_cast<std::size_t>(y) + 1];
      for (std::size_t t = first; t < last; ++t) {
        const int x = cand_px[t].x;
        set_normal(row_floats.data() + static_cast<std::size_t>(x) * K,
                   row + static_cast<std::size_t>(x), static_cast<Eigen::Index>(y * cw + x));
      }
      continue;
    }
#endif
    for (int x = 0; x < cw; ++x) {
      const std::size_t k0 = static_cast<std::size_t>(x) * K;
      const std::size_t i = row + static_cast<std::size_t>(x);
      const auto col = static_cast<Eigen::Index>(y * cw + x);
      std::array<float, kGradientSums> f;
#if defined(__SSE2__)
      // Two sums per SSE2 step (speed; each lane the same operations).
      __m128d s[4];
      for (std::size_t k = 0; k < 4; ++k) {
        double* sum = column.data() + k0 + 2 * k;
        s[k] = _mm_add_pd(_mm_loadu_pd(sum), _mm_loadu_pd(plus + k0 + 2 * k));
        _mm_storeu_pd(sum, _mm_sub_pd(s[k], _mm_loadu_pd(minus + k0 + 2 * k)));
      }
      out.col(col) = none;
      if (!cand[i]) continue;
      _mm_storeu_ps(f.data(), _mm_movelh_ps(_mm_cvtpd_ps(s[0]), _mm_cvtpd_ps(s[1])));
      _mm_storeu_ps(f.data() + 4, _mm_movelh_ps(_mm_cvtpd_ps(s[2]), _mm_cvtpd_ps(s[3])));
#else
      std::array<double, kGradientSums> s;
      for (std::size_t k = 0; k < K; ++k) {
        s[k] = column[k0 + k] + plus[k0 + k];
        column[k0 + k] = s[k] - minus[k0 + k];
      }
      out.col(col) = none;
      if (!cand[i]) continue;
      for (std::size_t k = 0; k < K; ++k) f[k] = static_cast<float>(s[k]);
#endif
      set_normal(f.data(), i, col);
    }
  }
  return out;
}

// Concave creases: candidate pixels whose window_normals offset_px before and after them (in u,
// in v) differ by more than angle_deg and meet concavely (LCCP's criterion on the two points:
// (n_a - n_b) . (p_a - p_b) < 0), set to -1 in `open` (crop-local; split_at_creases' regions off
// the creases: speed, the creases written where split_at_creases reads them, not in a mask of
// their own that a further pass over the candidates copied; each pixel's test reads the normals
// only, so the same pixels).
void mark_concave_creases(const Crop& c, const Eigen::Matrix3Xf& normals, double angle_deg,
                          int offset_px, std::vector<int>& open) {
  const float cos_max = static_cast<float>(std::cos(angle_deg * kPi / 180.0));
  const int k = offset_px;
  // The crop's size and the arrays in locals (speed: a store to `open` could alias the crop's
  // members and the vectors', so they were reloaded per pixel; the same tests in the same order).
  const int cw = c.cw, ch = c.ch;
  int* const open_px = open.data();
  // Pixel j's pair ja, jb (offset_px before and after it) is a concave crease.
  const auto crease = [&](int j, int ja, int jb) {
    const Eigen::Vector3f na = normals.col(ja), nb = normals.col(jb);
    // (A missing normal is NaN in every component and makes the dot product NaN: no crease.
    // window_normals' normals have no infinite component. Speed: no allFinite tests. The NaN
    // test on its own, so that a NaN cos_max (an infinite crease angle) lets pairs through as
    // the allFinite tests did; review R2.)
    const float dot = na.dot(nb);
    if (std::isnan(dot) || dot >= cos_max) return;
    const Eigen::Vector3f pa = c.cloud.points.col(c.full(ja)).cast<float>(),
                          pb = c.cloud.points.col(c.full(jb)).cast<float>();
    if ((na - nb).dot(pa - pb) < 0.0f) open_px[j] = -1;
  };
  for (const cv::Point& q : c.cand_px) {
    const int x = q.x, y = q.y, j = y * cw + x;
    if (x >= k && x + k < cw) crease(j, j - k, j + k);            // in u
    if (y >= k && y + k < ch) crease(j, j - k * cw, j + k * cw);  // in v
  }
}

// Regions cut at concave creases (docs/perception.md, "Faces across a concave crease"): each
// region's pixels off the creases in 8-connected components; the largest keeps the region, every
// other of at least min_visible_area_m2 (sum of (z/fx)(z/fy)) becomes a region of its own,
// numbered from n_regions on in order of region and first pixel. Crease pixels and smaller parts
// stay. `open`: label with -1 on the creases (mark_concave_creases). Returns the new number of
// regions.
int split_at_creases(const Crop& c, std::vector<int> open, int n_regions, std::vector<int>& label) {
  // The parts (8-connected, one region, off the creases) and each region's largest from runs
  // (RegionSurfaces without steps: numbered by first pixel, the first of equal sizes the largest,
  // as a flood from each part's first pixel in row-major order numbers them). Only the parts that
  // leave their region are flooded (speed: the largest parts, most pixels, are not), from their
  // first pixel as before, so each visible-area sum adds its pixels in the same order.
  const RegionSurfaces parts(c, open, n_regions, &c.cand_px, PartBreaks::kNone);
  std::vector<std::vector<int>> other_parts(static_cast<std::size_t>(n_regions));
  std::vector<int> first_px;  // per part number (its first run): its first pixel
  parts.for_each_part([&](int p, int x, int y, int r, int) {
    if (p == parts.largest_part(r)) return;
    other_parts[static_cast<std::size_t>(r)].push_back(p);
    if (static_cast<std::size_t>(p) >= first_px.size())
      first_px.resize(static_cast<std::size_t>(p) + 1);
    first_px[static_cast<std::size_t>(p)] = y * c.cw + x;
  });
  // open: each pixel's region while no flood holds it yet, -1 when one does, on a crease or
  // unlabelled (speed: one test per neighbour, not three). The flood's pixels in member, its
  // stack in stack, with pointers and counters in locals (speed: not reloaded after each store).
  const int cw = c.cw, ch = c.ch;
  const std::unique_ptr<int[]> member(new int[label.size()]), stack(new int[label.size()]);
  int* const open_px = open.data();
  int next = n_regions;
  for (int r = 0; r < n_regions; ++r)
    for (const int p : other_parts[static_cast<std::size_t>(r)]) {
      const int j0 = first_px[static_cast<std::size_t>(p)];
      std::size_t top = 0, n_members = 0;
      stack[top++] = j0;
      open_px[j0] = -1;
      while (top > 0) {
        const int j = stack[--top];
        member[n_members++] = j;
        // (Pixel j itself is in the part already: its 8-neighbours only.)
        for_each_neighbour8(j % cw, j / cw, cw, ch, [&](std::size_t q) {
          if (open_px[q] != r) return;
          open_px[q] = -1;
          stack[top++] = static_cast<int>(q);
        });
      }
      double area_m2 = 0.0;
      for (std::size_t t = 0; t < n_members; ++t) {
        const int j = member[t];
        const double z = c.z_at(j % cw, j / cw);
        area_m2 += z * z / c.fx_fy_px2;
      }
      if (area_m2 < c.o.min_visible_area_m2) continue;
      for (std::size_t t = 0; t < n_members; ++t) label[static_cast<std::size_t>(member[t])] = next;
      ++next;
    }
  return next;
}

// Seedable candidates that the background flooded (no seed reached them: an object thinner than
// the seed margin, whose every pixel lies within seed_edge_gap_px of a colour edge, a texture
// speck or a dropout, such as a lying marker or a sliver of a bottle behind a can) become regions
// of their own: each depth-connected piece of them of at least min_seed_px pixels, numbered from
// n_regions on in order of first pixel. Table remnants are not seedable, so stay background.
// `attached` (one flag per region, resized here) marks the new regions next to a seeded one (a
// cup's thin rim, a marker against a container): they get no contact in region_graph, since LCCP
// linked objects through them (table_e: the robot tin and the back cup through a remnant between
// them; a sliver's patch normal is noise), and join a cluster only by merge_pieces' rules.
// Returns the new number of regions.
// segment_candidates' pieces of a sparse mask given as its crop pixels `px` (row-major): the
// partition of its links (pixels within link_radius_px, no depth_step between them; only when
// neither its colour nor its normal cut is on), numbered in order of each piece's first pixel.
// Union-find over the listed pixels only, a neighbour found by its row's part of the list
// (speed: segment_candidates walks and labels the mask's whole box and a frame-sized image; the
// orphans of unseeded_pieces are a few thousand pixels of table_e's 240k-pixel crop). Returns the
// piece of each listed pixel.
bool depth_links_only(const GroundingOptions& o, const PointCloud& cloud) {
  const bool normals = o.normal_angle_deg > 0.0 && o.normal_angle_deg < 180.0;
  const bool colour = o.colour_distance > 0.0 && cloud.has_rgb();
  return !normals && !colour;
}
std::vector<int> sparse_pieces(const Crop& c, const std::vector<cv::Point>& px, int& n_pieces) {
  const int r = std::max(1, c.o.link_radius_px);
  std::vector<int> row_start(static_cast<std::size_t>(c.ch) + 1, 0);
  for (const cv::Point& q : px) ++row_start[static_cast<std::size_t>(q.y) + 1];
  for (int y = 0; y < c.ch; ++y)
    row_start[static_cast<std::size_t>(y) + 1] += row_start[static_cast<std::size_t>(y)];
  // The forward half of the disc of radius r, as segment_candidates' window, in its order (dy,
  // then dx ascending).
  std::vector<std::array<int, 2>> window;
  for (int dy = 0; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      if ((dy > 0 || dx > 0) && dx * dx + dy * dy <= r * r) window.push_back({dx, dy});
  std::vector<int> parent = singleton_sets(px.size());
  const auto find = [&](int a) { return lowest_root(parent, a); };
  const auto by_x = [](const cv::Point& q, int xq) { return q.x < xq; };
  for (std::size_t t = 0; t < px.size(); ++t) {
    const int x = px[t].x, y = px[t].y;
    const double z = c.z_at(x, y);
    // A window row's pixels are found by one binary search in px's part of that row, then by
    // walking on (speed: its x rise along the row, as the listed pixels' do; the same pairs in the
    // same order).
    int row_dy = -1;
    std::vector<cv::Point>::const_iterator it, hi;
    for (const auto& [dx, dy] : window) {
      if (x + dx < 0 || x + dx >= c.cw || y + dy >= c.ch) continue;
      if (dy != row_dy) {
        row_dy = dy;
        hi = px.begin() + row_start[static_cast<std::size_t>(y + dy) + 1];
        it = std::lower_bound(px.begin() + row_start[static_cast<std::size_t>(y + dy)], hi, x + dx,
                              by_x);
      }
      while (it != hi && it->x < x + dx) ++it;
      if (it == hi || it->x != x + dx) continue;
      const int b = static_cast<int>(it - px.begin());
      if (c.jump(z, c.z_at(x + dx, y + dy))) continue;
      const int ra = find(static_cast<int>(t)), rb = find(b);
      if (ra != rb) unite_roots(parent, ra, rb);
    }
  }
  std::vector<int> piece(px.size(), -1), id(px.size(), -1);
  n_pieces = 0;
  for (std::size_t t = 0; t < px.size(); ++t) {
    int& k = id[static_cast<std::size_t>(find(static_cast<int>(t)))];
    if (k < 0) k = n_pieces++;
    piece[t] = k;
  }
  return piece;
}

int unseeded_pieces(const Crop& c, const std::vector<std::uint8_t>& seedable,
                    const std::vector<cv::Point>& orphans, int n_regions, std::vector<int>& label,
                    std::vector<std::uint8_t>& attached) {
  attached.assign(static_cast<std::size_t>(n_regions), 0);
  // The orphans (row-major, as the candidates' list; resolve_dams) and their pieces.
  if (orphans.empty()) return n_regions;
  std::vector<int> piece;
  int n_pieces = 0;
  if (depth_links_only(c.o, c.cloud)) {
    piece = sparse_pieces(c, orphans, n_pieces);
  } else {
    std::vector<std::uint8_t> orphan(seedable.size(), 0);  // an image mask, as seedable
    for (const cv::Point& q : orphans) orphan[c.full(q.x, q.y)] = 1;
    const std::vector<int> pieces = segment_candidates(c.cloud, orphan, c.o);
    for (const cv::Point& q : orphans) {
      piece.push_back(pieces[c.full(q.x, q.y)]);
      n_pieces = std::max(n_pieces, piece.back() + 1);
    }
  }
  std::vector<std::size_t> piece_size(static_cast<std::size_t>(n_pieces), 0);
  for (int l : piece) ++piece_size[static_cast<std::size_t>(l)];
  // Pieces next to a seeded region (8-neighbours): rims, remnants.
  std::vector<std::uint8_t> touching(piece_size.size(), 0);
  for (std::size_t t = 0; t < orphans.size(); ++t) {
    const int x = orphans[t].x, y = orphans[t].y;
    const auto l = static_cast<std::size_t>(piece[t]);
    if (touching[l]) continue;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (x + dx >= 0 && x + dx < c.cw && y + dy >= 0 && y + dy < c.ch &&
            label[static_cast<std::size_t>((y + dy) * c.cw + x + dx)] >= 0)
          touching[l] = 1;
  }
  std::vector<int> region_of(piece_size.size(), -1);  // -1: not numbered yet
  int n_new = 0;
  for (std::size_t t = 0; t < orphans.size(); ++t) {
    const int x = orphans[t].x, y = orphans[t].y;
    const auto k = static_cast<std::size_t>(piece[t]);
    if (static_cast<int>(piece_size[k]) < c.o.min_seed_px) continue;
    if (region_of[k] < 0) {
      region_of[k] = n_regions + n_new++;
      attached.push_back(touching[k]);
    }
    label[static_cast<std::size_t>(y * c.cw + x)] = region_of[k];
  }
  return n_regions + n_new;
}

// Pixel i of rgb's pixel_chroma (surface_colour's chromaticity).
Eigen::Vector3d pixel_chroma(const RgbImage& rgb, std::size_t i) {
  return perception_detail::pixel_chroma(&rgb.rgb[3 * i]);
}

// Each region's chroma medians as reassign_bleed_pixels took them (speed: region_graph's
// surface_colour reuses them for the regions no band moved from or to, whose pixels are the same
// set, so element n / 2 of each channel is the same value).
struct BleedMedians {
  std::vector<Eigen::Vector3d> median;
  std::vector<std::uint8_t> same;  // the region's pixels after the bleed are those it was given
};
std::size_t reassign_bleed_pixels_with(const RgbImage& rgb, const CandidateCrop& crop,
                                       int n_regions, const GroundingOptions& o,
                                       std::vector<int>& label,
                                       const std::vector<cv::Point>* labelled_px,
                                       BleedMedians* medians);
SurfaceColour surface_colour_with(const RgbImage& rgb, const std::vector<std::uint32_t>& pixels,
                                  const Eigen::Vector3d* chroma_median);

// LCCP's input: one patch per region (centroid, PCA normal toward the camera) and the regions
// that touch in 3-D (region_contacts: at least min_contact_pairs pixel pairs seed_edge_gap_px
// apart across their boundary, between pixels on their regions' surfaces, at least half of them
// without a depth step), are not `attached` and, with colour, are not distinct_surfaces.
struct RegionGraph {
  std::map<std::uint32_t, pcl::Supervoxel<PointT>::Ptr> patches;
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
};
// Each region's labelled pixels and those of them table-coloured (colour_d2 within
// table_colour_sigmas): depth_halos' shares, counted in region_graph's pass over the candidates
// (speed: no pass of their own; the same labels).
struct RegionCounts {
  std::vector<std::size_t> n_px, n_table;
};
// Angle between two patches' normals, in degrees.
double normal_angle_deg(const pcl::Supervoxel<PointT>& a, const pcl::Supervoxel<PointT>& b) {
  const Eigen::Vector3d na(a.normal_.normal_x, a.normal_.normal_y, a.normal_.normal_z);
  const Eigen::Vector3d nb(b.normal_.normal_x, b.normal_.normal_y, b.normal_.normal_z);
  return std::acos(std::clamp(na.normalized().dot(nb.normalized()), -1.0, 1.0)) * 180.0 / kPi;
}

// region_contacts on the crop. (The surface test only for pixel pairs of two regions: speed.)
// `labelled_px` (optional): the crop pixels (x, y), row-major, that hold every label
// (segment_regions' candidates' list): walked instead of the crop (speed; the same labelled
// pixels in the same order).
RegionContacts contacts_of(const Crop& c, const std::vector<int>& label, int n_regions,
                           const std::vector<cv::Point>* labelled_px = nullptr) {
  const int g = std::max(1, c.o.seed_edge_gap_px);
  const RegionSurfaces surface(c, label, n_regions, labelled_px);
  RegionContacts contact;
  // The pair (x, y), (xb, yb) of region a (a pair in u, then one in v: two calls, not a loop
  // over a list of offsets; speed, the same pairs in the same order).
  const auto pair_with = [&](int x, int y, int a, int xb, int yb) {
    const int b = label[static_cast<std::size_t>(yb * c.cw + xb)];
    if (b < 0 || b == a || !surface.on(x, y, a) || !surface.on(xb, yb, b)) return;
    auto& ct = contact[{std::min(a, b), std::max(a, b)}];
    ++ct.first;
    if (!c.jump(c.z_at(x, y), c.z_at(xb, yb))) ++ct.second;
  };
  const auto visit = [&](int x, int y) {
    const int a = label[static_cast<std::size_t>(y * c.cw + x)];
    if (a < 0) return;
    if (x + g < c.cw) pair_with(x, y, a, x + g, y);
    if (y + g < c.ch) pair_with(x, y, a, x, y + g);
  };
  if (labelled_px != nullptr) {
    for (const cv::Point& q : *labelled_px) visit(q.x, q.y);
    return contact;
  }
  for (int y = 0; y < c.ch; ++y)
    for (int x = 0; x < c.cw; ++x) visit(x, y);
  return contact;
}

// `colour_d2` (optional: the frame's colour_d2): the RegionCounts into `counts`.
RegionGraph region_graph(const Crop& c, const RgbImage* rgb, const std::vector<int>& label,
                         int n_regions, const std::vector<std::uint8_t>& attached,
                         const BleedMedians& bleed, const std::vector<float>* colour_d2,
                         RegionCounts& counts) {
  std::vector<Region> regions(static_cast<std::size_t>(n_regions));
  std::vector<std::vector<std::uint32_t>> region_px(static_cast<std::size_t>(n_regions));
  const double table_d2 = c.o.table_colour_sigmas * c.o.table_colour_sigmas;
  const float* const d2 = colour_d2 != nullptr ? colour_d2->data() : nullptr;
  counts.n_table.assign(d2 != nullptr ? static_cast<std::size_t>(n_regions) : 0, 0);
  // Labelled pixels are candidates (see segment_regions): the candidates' list.
  for (const cv::Point& q : c.cand_px) {
    const int x = q.x, y = q.y;
    const int a = label[static_cast<std::size_t>(y * c.cw + x)];
    if (a < 0) continue;
    if (d2 != nullptr && static_cast<double>(d2[c.full(x, y)]) <= table_d2)
      ++counts.n_table[static_cast<std::size_t>(a)];
    const Eigen::Vector3d p = c.cloud.points.col(static_cast<Eigen::Index>(c.full(x, y)));
    Region& r = regions[static_cast<std::size_t>(a)];
    r.sum += p;
    // The upper triangle only (speed): p_i p_j and p_j p_i are the same double, so the lower one's
    // sum is the upper one's, mirrored below.
    for (int i = 0; i < 3; ++i)
      for (int k = i; k < 3; ++k) r.outer(i, k) += p(i) * p(k);
    ++r.n;
    region_px[static_cast<std::size_t>(a)].push_back(static_cast<std::uint32_t>(c.full(x, y)));
  }
  for (Region& r : regions) r.outer.triangularView<Eigen::StrictlyLower>() = r.outer.transpose();
  counts.n_px.resize(regions.size());
  for (std::size_t k = 0; k < regions.size(); ++k) counts.n_px[k] = regions[k].n;
  const RegionContacts contact = contacts_of(c, label, n_regions, &c.cand_px);
  RegionGraph out;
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
    out.patches[static_cast<std::uint32_t>(k)] = sv;
  }
  const bool colour = rgb != nullptr && !rgb->rgb.empty() && c.o.surface_colour_min_difference > 0;
  // Each region's surface_colour when a contact first asks for it (speed: regions without a
  // contact that passes the tests above never need one).
  std::vector<std::optional<SurfaceColour>> surface(region_px.size());
  const auto surface_of = [&](std::uint32_t k) -> const SurfaceColour& {
    std::optional<SurfaceColour>& s = surface[k];
    if (!s) {
      const bool same = k < bleed.same.size() && bleed.same[k];
      s = surface_colour_with(*rgb, region_px[k], same ? &bleed.median[k] : nullptr);
    }
    return *s;
  };
  for (const auto& [ab, ct] : contact) {
    if (!touch_in_3d(ct.first, ct.second, c.o)) continue;
    const auto a = static_cast<std::uint32_t>(ab.first), b = static_cast<std::uint32_t>(ab.second);
    if (!out.patches.count(a) || !out.patches.count(b)) continue;
    if (attached[a] || attached[b]) continue;  // no contact: see unseeded_pieces
    if (colour &&
        (distinct_surfaces(surface_of(a), surface_of(b), c.o) ||
         distinct_lightness(surface_of(a), surface_of(b),
                            normal_angle_deg(*out.patches.at(a), *out.patches.at(b)), c.o)))
      continue;
    out.adjacency.emplace(a, b);
    out.adjacency.emplace(b, a);
  }
  return out;
}

// PCL LCCP over the region graph: region -> segment.
std::map<std::uint32_t, std::uint32_t> lccp_segments(const RegionGraph& graph,
                                                     const GroundingOptions& o) {
  std::map<std::uint32_t, std::uint32_t> segment_of;
  if (graph.adjacency.empty()) return segment_of;
  pcl::LCCPSegmentation<PointT> lccp;
  lccp.setConcavityToleranceThreshold(static_cast<float>(o.concavity_tolerance_deg));
  lccp.setSanityCheck(false);
  lccp.setSmoothnessCheck(false, 0.0f, 0.0f);
  lccp.setKFactor(0);
  lccp.setMinSegmentSize(0);
  lccp.setInputSupervoxels(graph.patches, graph.adjacency);
  lccp.segment();
  lccp.getSupervoxelToSegmentMap(segment_of);
  return segment_of;
}

}  // namespace

Eigen::Matrix3Xf crop_window_normals(const PointCloud& cloud_cam, const CandidateCrop& crop,
                                     const GroundingOptions& options,
                                     const std::vector<std::uint8_t>& cand, int half_px) {
  // The candidates' list as segment_regions builds it (row-major crop pixels of `cand`).
  Crop c{crop, cloud_cam, options, 0.0, {}};
  c.cand_px = list_candidates(cloud_cam, crop, cand, c.cand_z_min);
  return window_normals(c, cand, half_px);
}

void concave_crease_marks(const PointCloud& cloud_cam, const CandidateCrop& crop,
                          const std::vector<cv::Point>& cand_px, const Eigen::Matrix3Xf& normals,
                          double angle_deg, int offset_px, std::vector<int>& open) {
  const GroundingOptions options;  // (mark_concave_creases reads none)
  mark_concave_creases(Crop{crop, cloud_cam, options, 0.0, cand_px}, normals, angle_deg, offset_px,
                       open);
}

std::vector<int> sparse_depth_pieces(const PointCloud& cloud_cam, const CandidateCrop& crop,
                                     const GroundingOptions& options,
                                     const std::vector<cv::Point>& px, int& n_pieces) {
  return sparse_pieces(Crop{crop, cloud_cam, options, 0.0, {}}, px, n_pieces);
}

void region_parts(const PointCloud& cloud_cam, const CandidateCrop& crop,
                  const GroundingOptions& options, const std::vector<int>& label, int n_regions,
                  std::vector<int>& part, std::vector<int>& size, std::vector<int>& region) {
  // The runs from the list of labelled pixels, as segment_regions builds them (its test covers
  // that path; the crop's rows are the original's, which region_contacts' and
  // reassign_across_depth_steps' tests walk).
  std::vector<cv::Point> labelled;
  for (int y = 0; y < crop.ch; ++y)
    for (int x = 0; x < crop.cw; ++x)
      if (label[static_cast<std::size_t>(y * crop.cw + x)] >= 0) labelled.emplace_back(x, y);
  RegionSurfaces(Crop{crop, cloud_cam, options, 0.0, {}}, label, n_regions, &labelled)
      .parts(part, size, region);
}

int split_at_crease_marks(const PointCloud& cloud_cam, const CandidateCrop& crop,
                          const GroundingOptions& options, double fx_fy_px2,
                          const std::vector<cv::Point>& labelled_px, const std::vector<int>& open,
                          int n_regions, std::vector<int>& label) {
  Crop c{crop, cloud_cam, options, fx_fy_px2, labelled_px};
  return split_at_creases(c, open, n_regions, label);
}

RegionContacts region_contacts(const PointCloud& cloud_cam, const CandidateCrop& crop,
                               const GroundingOptions& o, const std::vector<int>& label) {
  int n_regions = 0;
  for (int l : label) n_regions = std::max(n_regions, l + 1);
  return contacts_of(Crop{crop, cloud_cam, o, 0.0, {}}, label, n_regions);
}

namespace {
#if TASC_AVX2_DISPATCH
// One channel of 16 RGB pixels (48 bytes a, b, c) by the shuffles s0, s1, s2 of each 16.
__attribute__((target("avx2"))) __m128i gather_channel(__m128i a, __m128i b, __m128i c, __m128i s0,
                                                       __m128i s1, __m128i s2) {
  return _mm_or_si128(_mm_or_si128(_mm_shuffle_epi8(a, s0), _mm_shuffle_epi8(b, s1)),
                      _mm_shuffle_epi8(c, s2));
}

// exposure_level's count of each pixel's brightest channel over n RGB pixels, 16 per step (each
// channel of the step's 48 bytes gathered by three byte shuffles, the maximum by byte; speed: the
// same bytes counted). Returns the number of pixels counted (a multiple of 16).
__attribute__((target("avx2"))) std::size_t count_brightest_avx2(
    const std::uint8_t* p, std::size_t n, std::array<std::size_t, 256>& count) {
  constexpr char kZ = -1;  // pshufb: a zero byte
  // Pixel k's channel e is byte 3 k + e of the 48: pixels 0-5 / 0-4 in the first 16 bytes, the
  // next five or six in the second, the rest in the third.
  const __m128i r0 = _mm_setr_epi8(0, 3, 6, 9, 12, 15, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ);
  const __m128i r1 = _mm_setr_epi8(kZ, kZ, kZ, kZ, kZ, kZ, 2, 5, 8, 11, 14, kZ, kZ, kZ, kZ, kZ);
  const __m128i r2 = _mm_setr_epi8(kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, 1, 4, 7, 10, 13);
  const __m128i g0 = _mm_setr_epi8(1, 4, 7, 10, 13, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ);
  const __m128i g1 = _mm_setr_epi8(kZ, kZ, kZ, kZ, kZ, 0, 3, 6, 9, 12, 15, kZ, kZ, kZ, kZ, kZ);
  const __m128i g2 = _mm_setr_epi8(kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, 2, 5, 8, 11, 14);
  const __m128i b0 = _mm_setr_epi8(2, 5, 8, 11, 14, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ);
  const __m128i b1 = _mm_setr_epi8(kZ, kZ, kZ, kZ, kZ, 1, 4, 7, 10, 13, kZ, kZ, kZ, kZ, kZ, kZ);
  const __m128i b2 = _mm_setr_epi8(kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, kZ, 0, 3, 6, 9, 12, 15);
  std::array<std::uint8_t, 16> brightest;
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16, p += 48) {
    const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16));
    const __m128i c = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 32));
    const __m128i m = _mm_max_epu8(
        _mm_max_epu8(gather_channel(a, b, c, r0, r1, r2), gather_channel(a, b, c, g0, g1, g2)),
        gather_channel(a, b, c, b0, b1, b2));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(brightest.data()), m);
    for (std::uint8_t v : brightest) ++count[v];
  }
  return i;
}
#endif
}  // namespace

double exposure_level(const RgbImage& rgb, const CandidateCrop& crop, int black) {
  std::array<std::size_t, 256> count{};
  const bool avx2 = cpu::use_avx2();
  for (int y = 0; y < crop.ch; ++y) {
    const std::uint8_t* p = &rgb.rgb[3 * crop.full(0, y)];
    std::size_t x = 0;
#if TASC_AVX2_DISPATCH
    if (avx2) x = count_brightest_avx2(p, static_cast<std::size_t>(crop.cw), count);
#else
    (void)avx2;
#endif
    for (p += 3 * x; x < static_cast<std::size_t>(crop.cw); ++x, p += 3)
      ++count[std::max({p[0], p[1], p[2]})];
  }
  const std::size_t n = static_cast<std::size_t>(crop.cw) * static_cast<std::size_t>(crop.ch);
  if (n == 0) return 0.0;
  // The value at this index of the sorted brightest channels (as std::nth_element).
  const auto at = static_cast<std::size_t>(kCannyLevelShare * static_cast<double>(n - 1));
  return static_cast<double>(level_of_rank(count, at) - black);
}

namespace {
#if TASC_AVX2_DISPATCH
// Byte shuffles between 16 pixels of 3 bytes (48 bytes, three blocks of 16) and their channels:
// kToChannel[3 t + e] takes channel e's bytes from block t (zero where another block holds
// them), kFromChannel[3 t + e] puts channel e's bytes where block t holds them.
using ByteShuffles = std::array<std::array<std::int8_t, 16>, 9>;
constexpr std::int8_t kZeroByte = -1;  // pshufb: a zero byte
constexpr ByteShuffles kToChannel = [] {
  ByteShuffles s{};
  for (int t = 0; t < 3; ++t)
    for (int e = 0; e < 3; ++e)
      for (int k = 0; k < 16; ++k) {
        const int b = 3 * k + e;  // pixel k's channel e
        s[3 * t + e][k] = static_cast<std::int8_t>(b / 16 == t ? b % 16 : kZeroByte);
      }
  return s;
}();
constexpr ByteShuffles kFromChannel = [] {
  ByteShuffles s{};
  for (int t = 0; t < 3; ++t)
    for (int e = 0; e < 3; ++e)
      for (int i = 0; i < 16; ++i) {
        const int b = 16 * t + i;  // pixel b / 3's channel b % 3
        s[3 * t + e][i] = static_cast<std::int8_t>(b % 3 == e ? b / 3 : kZeroByte);
      }
  return s;
}();
TASC_AVX2 inline __m128i byte_shuffle(__m128i v, const ByteShuffles& s, int k) {
  return _mm_shuffle_epi8(v, _mm_loadu_si128(reinterpret_cast<const __m128i*>(s[k].data())));
}

// watershed_pixels 16 per step: the Lab channels gathered by byte shuffles, (a + b) / 2 as the
// rounded-up byte mean less the odd sums' 1 (the same floor), the three channels put back by
// shuffles. Returns the number done (a multiple of 16).
TASC_AVX2 std::size_t watershed_pixels_avx2(const std::uint8_t* lab, const std::uint8_t* code,
                                            std::size_t n, std::uint8_t* out) {
  const __m128i one = _mm_set1_epi8(1);
  std::size_t k = 0;
  for (; k + 16 <= n; k += 16, lab += 48, out += 48) {
    __m128i in[3], channel[3];
    for (int t = 0; t < 3; ++t)
      in[t] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(lab + 16 * t));
    for (int e = 0; e < 3; ++e)
      channel[e] = _mm_or_si128(
          _mm_or_si128(byte_shuffle(in[0], kToChannel, e), byte_shuffle(in[1], kToChannel, 3 + e)),
          byte_shuffle(in[2], kToChannel, 6 + e));
    const __m128i a = channel[1], b = channel[2];
    channel[1] = _mm_sub_epi8(_mm_avg_epu8(a, b), _mm_and_si128(_mm_xor_si128(a, b), one));
    channel[2] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(code + k));
    for (int t = 0; t < 3; ++t)
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 16 * t),
                       _mm_or_si128(_mm_or_si128(byte_shuffle(channel[0], kFromChannel, 3 * t),
                                                 byte_shuffle(channel[1], kFromChannel, 3 * t + 1)),
                                    byte_shuffle(channel[2], kFromChannel, 3 * t + 2)));
  }
  return k;
}
#endif
}  // namespace

void watershed_pixels(const std::uint8_t* lab, const std::uint8_t* code, std::size_t n,
                      std::uint8_t* out) {
  std::size_t k = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) k = watershed_pixels_avx2(lab, code, n, out);
#endif
  for (lab += 3 * k, out += 3 * k; k < n; ++k, lab += 3, out += 3) {
    out[0] = lab[0];
    out[1] = static_cast<std::uint8_t>((lab[1] + lab[2]) / 2);
    out[2] = code[k];
  }
}

namespace {

// nearest_zero_pixels: OpenCV's chamfer distances for DIST_L2 with a 5 x 5 mask (distransform.cpp,
// getDistanceTransformMask and distanceTransformEx_5x5): fixed point with kChamferShift fraction
// bits, the horizontal / vertical, diagonal and knight's-move steps, "no distance yet", and the
// border the 5 x 5 mask reads beyond the image.
constexpr int kChamferShift = 16;
const int kChamferHv = cvRound(1.0f * (1 << kChamferShift));
const int kChamferDiag = cvRound(1.4f * (1 << kChamferShift));
const int kChamferLong = cvRound(2.1969f * (1 << kChamferShift));
constexpr int kChamferInit = std::numeric_limits<int>::max() >> 2;
constexpr int kChamferBorder = 2;
constexpr int kChamferRowCandidates = 7;  // of the mask's 8, those in the two rows before or after

// One row's (n pixels') distances t and labels l relaxed over kChamferRowCandidates other-row
// neighbours (offsets `off`, steps `step`) in OpenCV's order, each replacing the pixel's when its
// distance plus the step is smaller (strictly: the first of equal ones stays).
void relax_row_scalar(int* t, int* l, int n, const std::array<int, kChamferRowCandidates>& off,
                      const std::array<int, kChamferRowCandidates>& step) {
  for (int x = 0; x < n; ++x) {
    int t0 = t[x], l0 = l[x];
    for (int k = 0; k < kChamferRowCandidates; ++k) {
      const int tk = t[x + off[k]] + step[k];
      if (t0 > tk) t0 = tk, l0 = l[x + off[k]];
    }
    t[x] = t0, l[x] = l0;
  }
}

#if TASC_AVX2_DISPATCH
// relax_row_scalar for 8 pixels per step (speed: each lane the same compares in the same order;
// integers). Returns the number of pixels done (a multiple of 8).
__attribute__((target("avx2"))) int relax_row_avx2(
    int* t, int* l, int n, const std::array<int, kChamferRowCandidates>& off,
    const std::array<int, kChamferRowCandidates>& step) {
  int x = 0;
  for (; x + 8 <= n; x += 8) {
    __m256i t0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(t + x));
    __m256i l0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(l + x));
    for (int k = 0; k < kChamferRowCandidates; ++k) {
      const __m256i tk =
          _mm256_add_epi32(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(t + x + off[k])),
                           _mm256_set1_epi32(step[k]));
      const __m256i lk = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(l + x + off[k]));
      const __m256i smaller = _mm256_cmpgt_epi32(t0, tk);
      t0 = _mm256_min_epi32(t0, tk);
      l0 = _mm256_blendv_epi8(l0, lk, smaller);
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(t + x), t0);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(l + x), l0);
  }
  return x;
}
#endif

void relax_row(int* t, int* l, int n, const std::array<int, kChamferRowCandidates>& off,
               const std::array<int, kChamferRowCandidates>& step) {
  int x = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) x = relax_row_avx2(t, l, n, off, step);
#endif
  relax_row_scalar(t + x, l + x, n - x, off, step);
}

#if TASC_AVX2_DISPATCH
// One step of in_row_avx2's scan within 8 pixels: each lane's distance against that of the lane
// kShift before it in the pass's direction (lane index - kShift forward, + kShift backward: the
// lane order `from`; kNone's bits the lanes without one, which get kChamferInit and never win)
// plus kShift steps, replacing it (and its label) when strictly smaller.
template <int kShift, int kNone>
TASC_AVX2 inline void in_row_step(__m256i& t, __m256i& l, __m256i from) {
  const __m256i shifted =
      _mm256_add_epi32(_mm256_blend_epi32(_mm256_permutevar8x32_epi32(t, from),
                                          _mm256_set1_epi32(kChamferInit), kNone),
                       _mm256_set1_epi32(kShift * kChamferHv));
  const __m256i smaller = _mm256_cmpgt_epi32(t, shifted);
  t = _mm256_min_epi32(t, shifted);
  l = _mm256_blendv_epi8(l, _mm256_permutevar8x32_epi32(l, from), smaller);
}

// chamfer_pass' in-row compare (t[x] against t[x - d] + kChamferHv, d = 1 forward, -1 backward,
// in the pass's direction, the labels following) 8 pixels per AVX2 step, from the row's start in
// that direction; returns the number of pixels done (a multiple of 8: x = 0 .. done - 1 forward,
// n - done .. n - 1 backward). The sequential compares leave at each pixel the least of t[x - k d]
// + k kChamferHv over k >= 0 with the label of the least such k (a pixel takes its predecessor's
// only when strictly smaller, and that one holds its own least k). Here: the lanes' scan over
// the 8 pixels in three steps, 1, 2 and 4 lanes back (after the step of s lanes each lane holds
// that least over itself and the 2 s - 1 lanes before it, the nearer ones winning ties), then
// the pixel before the 8 (already final) at k = lane distance + 1, which wins only when strictly
// smaller (speed; integers, so the same distances and labels).
TASC_AVX2 int in_row_avx2(int* t, int* l, int n, bool forward) {
  const __m256i back1 = forward ? _mm256_setr_epi32(0, 0, 1, 2, 3, 4, 5, 6)
                                : _mm256_setr_epi32(1, 2, 3, 4, 5, 6, 7, 7);
  const __m256i back2 = forward ? _mm256_setr_epi32(0, 0, 0, 1, 2, 3, 4, 5)
                                : _mm256_setr_epi32(2, 3, 4, 5, 6, 7, 7, 7);
  const __m256i back4 = forward ? _mm256_setr_epi32(0, 0, 0, 0, 0, 1, 2, 3)
                                : _mm256_setr_epi32(4, 5, 6, 7, 7, 7, 7, 7);
  const int h = kChamferHv;
  const __m256i carry_steps =
      forward ? _mm256_setr_epi32(h, 2 * h, 3 * h, 4 * h, 5 * h, 6 * h, 7 * h, 8 * h)
              : _mm256_setr_epi32(8 * h, 7 * h, 6 * h, 5 * h, 4 * h, 3 * h, 2 * h, h);
  // The pixel before the block: t[-1] forward, t[n] backward (the border at a row's start).
  const __m256i last = _mm256_set1_epi32(forward ? 7 : 0);
  const int before = forward ? -1 : n;
  __m256i ct = _mm256_set1_epi32(t[before]), cl = _mm256_set1_epi32(l[before]);
  int done = 0;
  for (; done + 8 <= n; done += 8) {
    const int x = forward ? done : n - done - 8;
    __m256i tv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(t + x));
    __m256i lv = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(l + x));
    if (forward) {
      in_row_step<1, 0x01>(tv, lv, back1);
      in_row_step<2, 0x03>(tv, lv, back2);
      in_row_step<4, 0x0f>(tv, lv, back4);
    } else {
      in_row_step<1, 0x80>(tv, lv, back1);
      in_row_step<2, 0xc0>(tv, lv, back2);
      in_row_step<4, 0xf0>(tv, lv, back4);
    }
    const __m256i from_carry = _mm256_add_epi32(ct, carry_steps);
    const __m256i smaller = _mm256_cmpgt_epi32(tv, from_carry);
    tv = _mm256_min_epi32(tv, from_carry);
    lv = _mm256_blendv_epi8(lv, cl, smaller);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(t + x), tv);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(l + x), lv);
    ct = _mm256_permutevar8x32_epi32(tv, last), cl = _mm256_permutevar8x32_epi32(lv, last);
  }
  return done;
}
#endif

// One of OpenCV's two passes over the w x h pixels of t and l (at pixel (0, 0), rows `stride`
// apart): the forward pass visits, per pixel, the neighbours two rows up (x - 1, x + 1), one
// row up (x - 2 .. x + 2), then x - 1 in its own row; the backward pass (rows bottom-up, pixels
// right to left) the mirror image. A row's first seven compares read other rows only, so they run
// over the whole row first (relax_row), then the in-row one in the pass's direction. No distance
// is below kChamferHv but a zero pixel's 0, so OpenCV's "t0 > HV_DIST" guard of the backward pass
// changes nothing, and a zero pixel keeps its 0 and its own label.
void chamfer_pass(int* t, int* l, int w, int h, int stride, bool forward) {
  const int s = forward ? -stride : stride, d = forward ? -1 : 1;  // toward the rows done
  const std::array<int, kChamferRowCandidates> off = {2 * s + d, 2 * s - d, s + 2 * d, s + d,
                                                      s,         s - d,     s - 2 * d};
  const std::array<int, kChamferRowCandidates> step = {kChamferLong, kChamferLong, kChamferLong,
                                                       kChamferDiag, kChamferHv,   kChamferDiag,
                                                       kChamferLong};
  [[maybe_unused]] const bool avx2 = cpu::use_avx2();
  for (int k = 0; k < h; ++k) {
    const int y = forward ? k : h - 1 - k;
    int* tr = t + static_cast<std::ptrdiff_t>(y) * stride;
    int* lr = l + static_cast<std::ptrdiff_t>(y) * stride;
    relax_row(tr, lr, w, off, step);
    // The in-row compare from the pixel before (x + d), a loop per direction (speed), after the
    // pixels in_row_avx2 did.
    int done = 0;
#if TASC_AVX2_DISPATCH
    if (avx2) done = in_row_avx2(tr, lr, w, forward);
#endif
    const auto from_before = [&](int x) {
      if (tr[x] > tr[x + d] + kChamferHv) tr[x] = tr[x + d] + kChamferHv, lr[x] = lr[x + d];
    };
    if (forward)
      for (int x = done; x < w; ++x) from_before(x);
    else
      for (int x = w - 1 - done; x >= 0; --x) from_before(x);
  }
}

}  // namespace

namespace {

// nearest_zero_pixels' fixed-point distances stay below kChamferInit while a path of horizontal and
// vertical steps across the whole image does: w + h under ~8192 px (OpenCV's own "no distance yet"
// is unsigned and larger). Review R2: a pixel farther than that from every zero pixel would keep no
// label here and get one from OpenCV.
bool chamfer_fits(int w, int h) {
  return static_cast<long long>(w) + h <
         (static_cast<long long>(kChamferInit) - kChamferLong) / static_cast<long long>(kChamferHv);
}

// cv::distanceTransform's labels turned into the zero pixels' indices (images too large for
// chamfer_fits).
std::vector<int> distance_transform_nearest(const std::vector<std::uint8_t>& src, int w, int h) {
  cv::Mat dist, labels;
  cv::distanceTransform(cv::Mat(h, w, CV_8U, const_cast<std::uint8_t*>(src.data())), dist, labels,
                        cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_PIXEL);
  std::vector<int> zero_at(1, -1);  // label -> pixel index (labels count the zero pixels from 1)
  for (std::size_t i = 0; i < src.size(); ++i)
    if (src[i] == 0) zero_at.push_back(static_cast<int>(i));
  std::vector<int> out(src.size(), -1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int k = labels.at<int>(y, x);
      if (k >= 0 && k < static_cast<int>(zero_at.size()))
        out[static_cast<std::size_t>(y) * w + x] = zero_at[static_cast<std::size_t>(k)];
    }
  return out;
}

}  // namespace

std::vector<int> nearest_zero_pixels(const std::vector<std::uint8_t>& src, int w, int h) {
  if (w <= 0 || h <= 0) return {};
  if (!chamfer_fits(w, h)) return distance_transform_nearest(src, w, h);
  // Distances and labels (the zero pixel's index) on the image with kChamferBorder pixels of "no
  // distance yet" around it (its 5 x 5 mask reads there; such a neighbour never wins), each entry
  // written once (speed: no fill before; the rows' pixels branch-free).
  const int b = kChamferBorder, stride = w + 2 * b;
  const std::size_t size = static_cast<std::size_t>(stride) * static_cast<std::size_t>(h + 2 * b);
  const std::unique_ptr<int[]> t_buffer(new int[size]), l_buffer(new int[size]);
  int* const t = t_buffer.get();
  int* const l = l_buffer.get();
  const auto at = [&](int x, int y) {
    return static_cast<std::size_t>(y + b) * static_cast<std::size_t>(stride) +
           static_cast<std::size_t>(x + b);
  };
  const auto border = [&](std::size_t from, std::size_t n) {
    std::fill_n(t + from, n, kChamferInit);
    std::fill_n(l + from, n, -1);
  };
  border(0, at(0, 0));  // the rows above, and the first row's left border
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* s_row = src.data() + static_cast<std::size_t>(y) * w;
    int* t_row = t + at(0, y);
    int* l_row = l + at(0, y);
    for (int x = 0; x < w; ++x) {
      t_row[x] = s_row[x] ? kChamferInit : 0;
      l_row[x] = s_row[x] ? -1 : y * w + x;
    }
    border(at(w, y), 2 * static_cast<std::size_t>(b));  // right border, next row's left one
  }
  border(at(w, h - 1) + 2 * static_cast<std::size_t>(b), size - at(w, h - 1) - 2 * b);
  chamfer_pass(t + at(0, 0), l + at(0, 0), w, h, stride, true);
  chamfer_pass(t + at(0, 0), l + at(0, 0), w, h, stride, false);
  std::vector<int> out;  // the rows appended (speed: no fill before the copy)
  out.reserve(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  for (int y = 0; y < h; ++y) out.insert(out.end(), l + at(0, y), l + at(w, y));
  return out;
}

namespace {

// Depth halos (docs/perception.md, "Frames we do not have", session 15): table-coloured pixels
// that carry an object's depth (stereo edge fattening on the far side of an occluding edge), in
// watershed regions of their own that LCCP joins to the object. A region is a halo when more
// than kHaloTableShare of its pixels are table-coloured (colour_d2 within table_colour_sigmas), it
// lies behind the object it carries (each pixel against its nearest pixel of a region that is not
// table-coloured, cv::distanceTransform's DIST_LABEL_PIXEL: the median offset farther than
// depth_jump_min_m, at most kHaloNearerShare of them nearer by more than that), and it touches,
// at min_contact_pairs 4-neighbour pairs without a depth_step, such an object region or (passed
// on until no region is added) a halo region. A table-coloured face of an object in front of
// its other faces (a white bowl's outer wall before its inside, a mug's wall) lies nearer: not a
// halo. Returns one flag per region.
// `counts`: each region's labelled and table-coloured pixels (RegionCounts, counted by
// region_graph's pass over the candidates).
std::vector<std::uint8_t> depth_halos(const Crop& c, const std::vector<int>& label, int n_regions,
                                      const std::vector<float>& colour_d2,
                                      const RegionCounts& counts) {
  const auto n = static_cast<std::size_t>(n_regions);
  std::vector<std::uint8_t> halo(n, 0);
  if (n == 0 || colour_d2.empty()) return halo;
  const std::vector<std::size_t>& n_px = counts.n_px;
  const std::vector<std::size_t>& n_table = counts.n_table;
  // The table-coloured regions, and their pixels in all (a table-coloured region has some).
  std::vector<std::uint8_t> table_coloured(n, 0);
  std::size_t n_table_px = 0;
  for (std::size_t r = 0; r < n; ++r) {
    table_coloured[r] = n_px[r] > 0 && static_cast<double>(n_table[r]) >
                                           kHaloTableShare * static_cast<double>(n_px[r]);
    n_table_px += table_coloured[r] ? n_px[r] : 0;
  }
  if (n_table_px == 0) return halo;
  // Each pixel's nearest object pixel (a labelled pixel of a region not table-coloured), as
  // cv::distanceTransform's DIST_LABEL_PIXEL labels pick it (nearest_zero_pixels: its compares,
  // AVX2 where there is AVX2, and the pixel itself for a label; speed).
  std::vector<std::uint8_t> src(static_cast<std::size_t>(c.cw) * c.ch, 255);
  for (const cv::Point& q : c.cand_px) {
    const int l = label[static_cast<std::size_t>(q.y * c.cw + q.x)];
    if (l >= 0 && !table_coloured[static_cast<std::size_t>(l)])
      src[static_cast<std::size_t>(q.y * c.cw + q.x)] = 0;
  }
  const std::vector<int> nearest = nearest_zero_pixels(src, c.cw, c.ch);
  // Per table-coloured region: pixels behind / nearer than their nearest object pixel by more
  // than depth_jump_min_m, and its step-free contact pairs with object regions.
  std::vector<std::size_t> n_measured(n, 0), n_behind(n, 0), n_nearer(n, 0);
  std::vector<int> object_pairs(n, 0);
  constexpr std::array<std::array<int, 2>, 4> kSteps{{{1, 0}, {-1, 0}, {0, 1}, {0, -1}}};
  // The pixels of table-coloured regions, in the candidates' order: the growth below walks these,
  // not the candidates (speed: only its regions behind their object, all table-coloured, count).
  std::vector<cv::Point> table_px;
  table_px.reserve(n_table_px);
  for (const cv::Point& q : c.cand_px) {
    const int l = label[static_cast<std::size_t>(q.y * c.cw + q.x)];
    if (l < 0 || !table_coloured[static_cast<std::size_t>(l)]) continue;
    table_px.push_back(q);
    const auto r = static_cast<std::size_t>(l);
    const double z = c.z_at(q.x, q.y);
    const int k = nearest[static_cast<std::size_t>(q.y * c.cw + q.x)];
    if (k >= 0) {
      const double dz = z - c.z_at(k % c.cw, k / c.cw);
      if (std::isfinite(dz)) {
        ++n_measured[r];
        n_behind[r] += dz > c.o.depth_jump_min_m;
        n_nearer[r] += dz < -c.o.depth_jump_min_m;
      }
    }
    for (const auto& [dx, dy] : kSteps) {
      const int x = q.x + dx, y = q.y + dy;
      if (x < 0 || y < 0 || x >= c.cw || y >= c.ch) continue;
      const int m = label[static_cast<std::size_t>(y * c.cw + x)];
      if (m >= 0 && !table_coloured[static_cast<std::size_t>(m)] && !c.jump(z, c.z_at(x, y)))
        ++object_pairs[r];
    }
  }
  std::vector<std::uint8_t> behind(n, 0);
  for (std::size_t r = 0; r < n; ++r) {
    const auto m = static_cast<double>(n_measured[r]);
    behind[r] = table_coloured[r] && n_measured[r] > 0 && 2 * n_behind[r] > n_measured[r] &&
                static_cast<double>(n_nearer[r]) <= kHaloNearerShare * m;
    halo[r] = behind[r] && object_pairs[r] >= c.o.min_contact_pairs;
  }
  // Halo regions behind halo regions (the halo zone wider than one region).
  bool open = false;  // a region behind its object that is not a halo yet
  for (std::size_t r = 0; r < n; ++r) open = open || (behind[r] && !halo[r]);
  for (bool grew = open; grew;) {
    grew = false;
    std::vector<int> halo_pairs(n, 0);
    for (const cv::Point& q : table_px) {
      const int l = label[static_cast<std::size_t>(q.y * c.cw + q.x)];
      if (!behind[static_cast<std::size_t>(l)] || halo[static_cast<std::size_t>(l)]) continue;
      const double z = c.z_at(q.x, q.y);
      for (const auto& [dx, dy] : kSteps) {
        const int x = q.x + dx, y = q.y + dy;
        if (x < 0 || y < 0 || x >= c.cw || y >= c.ch) continue;
        const int m = label[static_cast<std::size_t>(y * c.cw + x)];
        if (m >= 0 && halo[static_cast<std::size_t>(m)] && !c.jump(z, c.z_at(x, y)))
          ++halo_pairs[static_cast<std::size_t>(l)];
      }
    }
    for (std::size_t r = 0; r < n; ++r)
      // Only a region behind its object that is not a halo yet (else, with min_contact_pairs <= 0,
      // every region would be marked and the loop would not end; review R1).
      if (behind[r] && !halo[r] && halo_pairs[r] >= c.o.min_contact_pairs) halo[r] = 1, grew = true;
  }
  return halo;
}

}  // namespace

std::vector<cv::Point> list_candidates(const PointCloud& cloud_cam, const CandidateCrop& crop,
                                       const std::vector<std::uint8_t>& candidate, double& z_min) {
  std::vector<cv::Point> px;
  // (At most one per crop pixel: no growth while the list is built; speed. The minimum and the
  // crop's width in locals, and each point built from copies of x and y, not from references to
  // them: otherwise kept in memory, stored per pixel; speed. The minimum as std::min(z_min, z): z
  // when z < z_min, so a NaN reading never takes it.)
  px.reserve(static_cast<std::size_t>(crop.cw) * static_cast<std::size_t>(crop.ch));
  double least = z_min;
  const int cw = crop.cw;
  for (int y = 0; y < crop.ch; ++y) {
    const std::uint8_t* row = candidate.data() + crop.full(0, y);
    const double* zr = cloud_cam.points.data() + 3 * crop.full(0, y) + 2;  // x's z at zr[3 x]
    const auto add = [&](int x) {
      px.push_back(cv::Point(x, y));
      const double z = zr[3 * x];
      least = z < least ? z : least;
    };
    int x = 0;
#if defined(__SSE2__)
    // 16 mask bytes per SSE2 step, their candidates in order from the set bits (speed: a step
    // without a candidate is one test; the same pixels in the same order).
    const __m128i zero = _mm_setzero_si128();
    for (; x + 16 <= cw; x += 16) {
      const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x));
      auto set = static_cast<unsigned>(~_mm_movemask_epi8(_mm_cmpeq_epi8(bytes, zero)) & 0xFFFF);
      for (; set != 0; set &= set - 1) add(x + __builtin_ctz(set));
    }
#endif
    for (; x < cw; ++x)
      if (row[x]) add(x);
  }
  z_min = least;
  return px;
}

std::vector<std::uint8_t> depth_halo_regions(const PointCloud& cloud_cam, const CandidateCrop& crop,
                                             const GroundingOptions& options,
                                             const std::vector<cv::Point>& cand_px,
                                             const std::vector<int>& label, int n_regions,
                                             const std::vector<float>& colour_d2) {
  const Crop c{crop, cloud_cam, options, 0.0, cand_px};
  // The counts as region_graph's pass takes them.
  RegionCounts counts;
  counts.n_px.assign(static_cast<std::size_t>(n_regions), 0);
  counts.n_table.assign(static_cast<std::size_t>(n_regions), 0);
  const double table_d2 = options.table_colour_sigmas * options.table_colour_sigmas;
  for (const cv::Point& q : cand_px) {
    const int a = label[static_cast<std::size_t>(q.y * c.cw + q.x)];
    if (a < 0) continue;
    ++counts.n_px[static_cast<std::size_t>(a)];
    if (static_cast<double>(colour_d2[c.full(q.x, q.y)]) <= table_d2)
      ++counts.n_table[static_cast<std::size_t>(a)];
  }
  return depth_halos(c, label, n_regions, colour_d2, counts);
}

std::vector<int> segment_regions(const PointCloud& cloud_cam, const RgbImage* rgb,
                                 const std::vector<std::uint8_t>& candidate,
                                 const std::vector<std::uint8_t>& seedable,
                                 const std::vector<std::uint8_t>& floors, const GroundingOptions& o,
                                 const std::vector<std::uint8_t>& lab, const CameraModel* camera,
                                 std::optional<int> black, const std::vector<float>* colour_d2,
                                 std::vector<std::uint8_t>* halo_px) {
  std::vector<int> out(candidate.size(), -1);
  if (halo_px != nullptr) halo_px->assign(candidate.size(), 0);
  const std::optional<CandidateCrop> box =
      candidate_crop(candidate, cloud_cam.width_px, cloud_cam.height_px, kCropMarginPx);
  if (!box) return out;
  Crop c{*box, cloud_cam, o, 0.0, {}};
  if (camera != nullptr) c.fx_fy_px2 = camera->K(0, 0) * camera->K(1, 1);
  c.cand_px = list_candidates(cloud_cam, c, candidate, c.cand_z_min);
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto ms = [&]() { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); };
  cv::Mat image, edges, markers;
  std::vector<std::uint8_t> own_lab;
  if (rgb != nullptr && !rgb->rgb.empty() && lab.empty()) own_lab = lab_image(*rgb);
  watershed_image(c, rgb, lab.empty() ? own_lab : lab, black, image, edges);
  add_depth_steps(c, edges);
  const double t_edges = ms();
  std::vector<int> seed_pixel;
  const int n_seeded = seed_markers(c, candidate, seedable, floors, edges, markers, seed_pixel);
  const double t_seeds = ms();
  if (n_seeded > 0) cv::watershed(image, markers);  // else every candidate is background
  const double t_watershed = ms();
  std::vector<cv::Point> orphans;
  std::vector<int> label = resolve_dams(c, markers, seedable, orphans);
  int n_stepped_regions = n_seeded;
  const std::size_t n_stepped = reassign_across_depth_steps_with(
      cloud_cam, c, o, seed_pixel, n_stepped_regions, label, &c.cand_px);
  const double t_steps = ms();
  int n_faces = n_stepped_regions;
  if (o.crease_angle_deg > 0.0 && c.fx_fy_px2 > 0.0) {
    // Normals over normal_smoothing_px; compared this far apart, their windows lie on either side.
    const int half_px = static_cast<int>(std::lround(0.5 * o.normal_smoothing_px));
    std::vector<int> open = label;
    mark_concave_creases(c, window_normals(c, candidate, half_px), o.crease_angle_deg, half_px + 1,
                         open);
    n_faces = split_at_creases(c, std::move(open), n_stepped_regions, label);
  }
  const double t_faces = ms();
  std::vector<std::uint8_t> attached;
  const int n_regions = unseeded_pieces(c, seedable, orphans, n_faces, label, attached);
  BleedMedians bleed;
  const std::size_t n_bleed =
      rgb != nullptr ? reassign_bleed_pixels_with(*rgb, c, n_regions, o, label, &c.cand_px, &bleed)
                     : 0;
  const double t_bleed = ms();
  // The region graph before the halos (neither reads the other's result): its pass over the
  // candidates counts the halos' shares (speed: no pass of their own).
  const bool halos = halo_px != nullptr && colour_d2 != nullptr && rgb != nullptr;
  RegionCounts counts;
  const RegionGraph graph =
      region_graph(c, rgb, label, n_regions, attached, bleed, halos ? colour_d2 : nullptr, counts);
  const double t_regions = ms();
  // Each region's halo flag (none: no halo pass); its pixels are marked in halo_px by the
  // numbering pass below (speed: no pass of its own; no stage between reads halo_px or changes a
  // label).
  std::vector<std::uint8_t> halo;
  if (halos) halo = depth_halos(c, label, n_regions, *colour_d2, counts);
  const double t_halo = ms();
  const std::map<std::uint32_t, std::uint32_t> segment_of = lccp_segments(graph, o);
  const double t_lccp = ms();
  // Segments numbered in order of their first pixel (deterministic); regions LCCP did not see
  // (no contact) are segments of their own. Only candidates are ever labelled (resolve_dams labels
  // the candidates' list, unseeded_pieces orphans, which are candidates, and the other stages move
  // labelled pixels between regions), so this pass, region_graph's and split_at_creases' walk the
  // candidates' list in the crop's order.
  // Looked up once per region, not per pixel.
  std::map<std::uint32_t, int> number;
  std::vector<int> number_of_region(static_cast<std::size_t>(n_regions), -1);
  std::size_t n_halo = 0;
  // The halo flags and marks by pointer (none: no halo pass; speed: a mark's byte store could
  // alias the vectors' members, so they were reloaded per pixel).
  const std::uint8_t* const halo_of = halo.empty() ? nullptr : halo.data();
  std::uint8_t* const halo_mark = halo_of != nullptr ? halo_px->data() : nullptr;
  for (const cv::Point& q : c.cand_px) {
    const int x = q.x, y = q.y;
    const int a = label[static_cast<std::size_t>(y * c.cw + x)];
    if (a < 0) continue;
    int& na = number_of_region[static_cast<std::size_t>(a)];
    if (na < 0) {
      const auto it = segment_of.find(static_cast<std::uint32_t>(a));
      const std::uint32_t s =
          it == segment_of.end() ? kUnmergedSegment + static_cast<std::uint32_t>(a) : it->second;
      na = number.emplace(s, static_cast<int>(number.size())).first->second;
    }
    const std::size_t i = c.full(x, y);
    out[i] = na;
    if (halo_of != nullptr && halo_of[a]) halo_mark[i] = 1, ++n_halo;
  }
  spdlog::debug(
      "segment_regions: {} seeds, {} pixels back across depth steps, {} faces cut at creases, {} "
      "unseeded pieces, {} bleed pixels moved, {} depth-halo pixels, {} contacts; edges {:.1f} "
      "ms, seeds {:.1f}, watershed {:.1f}, steps {:.1f}, creases {:.1f}, unseeded + bleed {:.1f}, "
      "regions {:.1f}, halos {:.1f}, lccp {:.1f}",
      n_seeded, n_stepped, n_faces - n_stepped_regions, n_regions - n_faces, n_bleed, n_halo,
      graph.adjacency.size() / 2, t_edges, t_seeds, t_watershed, t_steps, t_faces, t_bleed,
      t_regions, t_halo, t_lccp);
  return out;
}

namespace {
// rank_range's bin count, and the set size under which it sorts the whole set.
constexpr int kRankBins = 1024;
constexpr std::size_t kRankBinsFromSize = 256;
// BinnedValues' values per bin.
constexpr std::size_t kValuesPerBin = 8;

// Keeps ranks first .. last of g, in ascending order.
void keep_ranks(std::vector<double>& g, std::size_t first, std::size_t last) {
  const auto f = g.begin() + static_cast<std::ptrdiff_t>(first);
  const auto l = g.begin() + static_cast<std::ptrdiff_t>(last);
  std::nth_element(g.begin(), f, g.end());
  if (last > first) {
    std::nth_element(f + 1, l, g.end());
    std::sort(f + 1, l);
  }
  g.erase(l + 1, g.end());
  g.erase(g.begin(), f);
}

#if TASC_AVX2_DISPATCH
// min_max's four lanes over values[0 .. n4) in one AVX2 register (lane t: the values i = t mod
// 4, _mm256_min_pd / _mm256_max_pd picking as the SSE2 pairs below do; speed, the same lanes).
TASC_AVX2 void min_max_lanes_avx2(const double* values, std::size_t n4, double* lo, double* hi) {
  __m256d l = _mm256_loadu_pd(lo), h = _mm256_loadu_pd(hi);
  for (std::size_t i = 0; i < n4; i += 4) {
    const __m256d v = _mm256_loadu_pd(values + i);
    l = _mm256_min_pd(v, l), h = _mm256_max_pd(v, h);
  }
  _mm256_storeu_pd(lo, l), _mm256_storeu_pd(hi, h);
}
#endif

// Min and max of a non-empty set in four independent lanes (std::minmax_element branches on
// every value).
std::pair<double, double> min_max(const double* values, std::size_t n) {
  std::array<double, 4> lo, hi;
  lo.fill(values[0]);
  hi.fill(values[0]);
  const std::size_t n4 = n - n % 4;
#if TASC_AVX2_DISPATCH
  const bool avx2 = cpu::use_avx2();
  if (avx2) min_max_lanes_avx2(values, n4, lo.data(), hi.data());
#else
  constexpr bool avx2 = false;
#endif
  if (!avx2) {
#if defined(__SSE2__)
    // The four lanes as two SSE2 pairs: _mm_min_pd(v, lo) picks ((v < lo) ? v : lo) as
    // std::min(lo, v), _mm_max_pd(v, hi) picks ((v > hi) ? v : hi) as std::max(hi, v) (speed; the
    // same lanes).
    __m128d lo01 = _mm_loadu_pd(lo.data()), lo23 = _mm_loadu_pd(lo.data() + 2);
    __m128d hi01 = _mm_loadu_pd(hi.data()), hi23 = _mm_loadu_pd(hi.data() + 2);
    for (std::size_t i = 0; i < n4; i += 4) {
      const __m128d v01 = _mm_loadu_pd(values + i), v23 = _mm_loadu_pd(values + i + 2);
      lo01 = _mm_min_pd(v01, lo01), lo23 = _mm_min_pd(v23, lo23);
      hi01 = _mm_max_pd(v01, hi01), hi23 = _mm_max_pd(v23, hi23);
    }
    _mm_storeu_pd(lo.data(), lo01), _mm_storeu_pd(lo.data() + 2, lo23);
    _mm_storeu_pd(hi.data(), hi01), _mm_storeu_pd(hi.data() + 2, hi23);
#else
    for (std::size_t i = 0; i < n4; i += 4)
      for (std::size_t t = 0; t < 4; ++t) {
        lo[t] = std::min(lo[t], values[i + t]);
        hi[t] = std::max(hi[t], values[i + t]);
      }
#endif
  }
  for (std::size_t i = n4; i < n; ++i) {
    lo[0] = std::min(lo[0], values[i]);
    hi[0] = std::max(hi[0], values[i]);
  }
  return {std::min(std::min(lo[0], lo[1]), std::min(lo[2], lo[3])),
          std::max(std::max(hi[0], hi[1]), std::max(hi[2], hi[3]))};
}

#if TASC_AVX2_DISPATCH
// count_bins 4 values per AVX2 step, each lane the SSE2 step's operations (below); returns the
// number done (a multiple of 4).
TASC_AVX2 std::size_t count_bins_avx2(const ValueBins& bins, const double* values, std::size_t n,
                                      std::uint16_t* bin, std::uint32_t* count) {
  const __m256d lo = _mm256_set1_pd(bins.lo), scale = _mm256_set1_pd(bins.scale);
  const __m256d zero = _mm256_setzero_pd(), top = _mm256_set1_pd(bins.bins - 1.0);
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    const __m256d x = _mm256_mul_pd(_mm256_sub_pd(_mm256_loadu_pd(values + i), lo), scale);
    const __m128i b = _mm256_cvttpd_epi32(_mm256_min_pd(top, _mm256_max_pd(x, zero)));
    const auto b0 = static_cast<std::uint16_t>(_mm_cvtsi128_si32(b));
    const auto b1 = static_cast<std::uint16_t>(_mm_extract_epi32(b, 1));
    const auto b2 = static_cast<std::uint16_t>(_mm_extract_epi32(b, 2));
    const auto b3 = static_cast<std::uint16_t>(_mm_extract_epi32(b, 3));
    bin[i] = b0, bin[i + 1] = b1, bin[i + 2] = b2, bin[i + 3] = b3;
    ++count[b0], ++count[b1], ++count[b2], ++count[b3];
  }
  return i;
}
#endif

// Bin of every value (into bin[0 .. n), not zeroed first: every entry is written) and the count
// of every bin.
void count_bins(const ValueBins& bins, const double* values, std::size_t n, std::uint16_t* bin,
                std::vector<std::uint32_t>& count) {
  count.assign(static_cast<std::size_t>(bins.bins), 0);
  std::size_t i = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) i = count_bins_avx2(bins, values, n, bin, count.data());
#endif
#if defined(__SSE2__)
  // Two values per SSE2 step, each lane ValueBins::of's operations: (v - lo) * scale, then
  // max(v, 0) as std::max(0.0, v) picks ((v > 0) ? v : 0), min(top, v) as std::min(v, top) picks
  // ((top < v) ? top : v), and a truncation (speed: the same bins; no FMA without -march).
  const __m128d lo = _mm_set1_pd(bins.lo), scale = _mm_set1_pd(bins.scale);
  const __m128d zero = _mm_setzero_pd(), top = _mm_set1_pd(bins.bins - 1.0);
  for (; i + 2 <= n; i += 2) {
    const __m128d x = _mm_mul_pd(_mm_sub_pd(_mm_loadu_pd(values + i), lo), scale);
    const __m128i b = _mm_cvttpd_epi32(_mm_min_pd(top, _mm_max_pd(x, zero)));
    const auto b0 = static_cast<std::uint16_t>(_mm_cvtsi128_si32(b));
    const auto b1 = static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_srli_si128(b, 4)));
    bin[i] = b0;
    bin[i + 1] = b1;
    ++count[b0];
    ++count[b1];
  }
#endif
  for (; i < n; ++i) {
    bin[i] = static_cast<std::uint16_t>(bins.of(values[i]));
    ++count[bin[i]];
  }
}

// One step of select_without / select_with, a three-way quickselect over two ranges at once: both
// are partitioned round a pivot of a, and the elements below, equal to and above it are counted in
// a plus kSign times those in b (kSign -1: b is a sub-multiset taken out of a; +1: b's values are
// added). Returns the pivot when it is element t; otherwise narrows the ranges (and t) to the part
// that holds element t and returns nothing.
template <int kSign, typename It>
std::optional<double> select_step(It& a_lo, It& a_hi, It& b_lo, It& b_hi, std::size_t& t) {
  const double p = a_lo[(a_hi - a_lo) / 2];
  const auto a_lt = std::partition(a_lo, a_hi, [p](double v) { return v < p; });
  const auto a_eq = std::partition(a_lt, a_hi, [p](double v) { return !(p < v); });
  const auto b_lt = std::partition(b_lo, b_hi, [p](double v) { return v < p; });
  const auto b_eq = std::partition(b_lt, b_hi, [p](double v) { return !(p < v); });
  const auto below = static_cast<std::size_t>((a_lt - a_lo) + kSign * (b_lt - b_lo));
  const auto equal = static_cast<std::size_t>((a_eq - a_lt) + kSign * (b_eq - b_lt));
  if (t < below) {
    a_hi = a_lt, b_hi = b_lt;
  } else if (t < below + equal) {
    return p;
  } else {
    t -= below + equal;
    a_lo = a_eq, b_lo = b_eq;
  }
  return std::nullopt;
}

// Element t (0-based, ascending) of the multiset [a_lo, a_hi) less [b_lo, b_hi) (b a
// sub-multiset of a, t < |a| - |b|): select_step until b is used up (expected linear; a sort of a
// bin that holds most of a region's values, a uniformly coloured face, was the bleed's largest
// cost on the clutter frames); both ranges are reordered.
template <typename It>
double select_without(It a_lo, It a_hi, It b_lo, It b_hi, std::size_t t) {
  while (b_lo != b_hi)
    if (const auto p = select_step<-1>(a_lo, a_hi, b_lo, b_hi, t)) return *p;
  std::nth_element(a_lo, a_lo + static_cast<std::ptrdiff_t>(t), a_hi);
  return a_lo[static_cast<std::ptrdiff_t>(t)];
}

// Element t (0-based, ascending) of the multiset [a_lo, a_hi) plus [b_lo, b_hi) (t < |a| + |b|):
// select_step with the two ranges' counts added (no copy of a into one range with b); both
// ranges are reordered.
template <typename It>
double select_with(It a_lo, It a_hi, It b_lo, It b_hi, std::size_t t) {
  while (b_lo != b_hi && a_lo != a_hi)
    if (const auto p = select_step<1>(a_lo, a_hi, b_lo, b_hi, t)) return *p;
  if (a_lo == a_hi) a_lo = b_lo, a_hi = b_hi;  // only b's part left (or only a's)
  std::nth_element(a_lo, a_lo + static_cast<std::ptrdiff_t>(t), a_hi);
  return a_lo[static_cast<std::ptrdiff_t>(t)];
}
}  // namespace

ValueBins::ValueBins(double min, double max, int n_bins) : lo(min), bins(n_bins) {
  scale = static_cast<double>(n_bins) / (max - min);
  if (!std::isfinite(scale) || n_bins <= 1) scale = 0.0, bins = 1;
}

namespace {
// rank_range of the n values at `values` (speed: callers' arrays need not be vectors).
void rank_range_of(const double* values, std::size_t n, std::size_t first, std::size_t last,
                   std::vector<double>& out) {
  const auto [lo, hi] = min_max(values, n);
  const ValueBins bins(lo, hi, kRankBins);
  if (n < kRankBinsFromSize || bins.bins == 1) {  // small, or all values equal
    out.assign(values, values + n);
    keep_ranks(out, first, last);
    return;
  }
  const std::unique_ptr<std::uint16_t[]> bin(new std::uint16_t[n]);  // count_bins writes each
  std::vector<std::uint32_t> count;
  count_bins(bins, values, n, bin.get(), count);
  // The bins holding ranks first and last, and the number of values below the first of them.
  std::size_t below = 0, b_first = 0;
  while (below + count[b_first] <= first) below += count[b_first++];
  std::size_t upto = below, b_last = b_first;
  while (upto + count[b_last] <= last) upto += count[b_last++];
  // Gathered without a branch per value (one spare slot for the last write).
  const std::size_t m = upto + count[b_last] - below;
  out.resize(m + 1);
  const auto span = static_cast<std::uint32_t>(b_last - b_first);
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    out[k] = values[i];
    k += static_cast<std::uint32_t>(bin[i] - b_first) <= span;
  }
  out.resize(m);
  keep_ranks(out, first - below, last - below);
}

double rank_value_of(const double* values, std::size_t n, std::size_t k,
                     std::vector<double>& scratch) {
  rank_range_of(values, n, k, k, scratch);
  return scratch[0];
}
}  // namespace

void rank_range(const std::vector<double>& values, std::size_t first, std::size_t last,
                std::vector<double>& out) {
  rank_range_of(values.data(), values.size(), first, last, out);
}

double rank_value(const std::vector<double>& values, std::size_t k, std::vector<double>& scratch) {
  return rank_value_of(values.data(), values.size(), k, scratch);
}

BinnedValues binned_values(const std::vector<double>& values) {
  BinnedValues w;
  if (values.empty()) {
    w.start.assign(2, 0);
    return w;
  }
  const auto [lo, hi] = min_max(values.data(), values.size());
  w.bins = ValueBins(lo, hi,
                     static_cast<int>(std::clamp<std::size_t>(
                         values.size() / kValuesPerBin, 1, static_cast<std::size_t>(kRankBins))));
  const std::unique_ptr<std::uint16_t[]> bin(new std::uint16_t[values.size()]);  // each written
  std::vector<std::uint32_t> count;
  count_bins(w.bins, values.data(), values.size(), bin.get(), count);
  w.start.assign(count.size() + 1, 0);
  for (std::size_t b = 0; b < count.size(); ++b) w.start[b + 1] = w.start[b] + count[b];
  std::vector<std::uint32_t> next(w.start.begin(), w.start.end() - 1);
  w.values.resize(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) w.values[next[bin[i]]++] = values[i];
  return w;
}

double median_without(BinnedValues& w, const std::vector<double>& removed, BinScratch& scratch) {
  // The bin where the rest's count first passes h, then the rest's element of that bin.
  const std::size_t h = (w.values.size() - removed.size()) / 2;
  scratch.count.assign(static_cast<std::size_t>(w.bins.bins), 0);
  for (double v : removed) ++scratch.count[static_cast<std::size_t>(w.bins.of(v))];
  std::size_t below = 0, b = 0;
  for (;; ++b) {
    const std::size_t in_bin = w.start[b + 1] - w.start[b] - scratch.count[b];
    if (below + in_bin > h) break;
    below += in_bin;
  }
  // Selected in place: the order of the values within a bin is no part of the set.
  scratch.b.clear();
  for (double v : removed)
    if (static_cast<std::size_t>(w.bins.of(v)) == b) scratch.b.push_back(v);
  return select_without(w.values.begin() + w.start[b], w.values.begin() + w.start[b + 1],
                        scratch.b.begin(), scratch.b.end(), h - below);
}

double median_with(BinnedValues& w, const std::vector<double>& added, BinScratch& scratch) {
  // The bin where the union's count first passes h (added values beyond the set's range fall in
  // its first or last bin), then the union's element of that bin.
  const std::size_t h = (w.values.size() + added.size()) / 2;
  scratch.count.assign(static_cast<std::size_t>(w.bins.bins), 0);
  for (double v : added) ++scratch.count[static_cast<std::size_t>(w.bins.of(v))];
  std::size_t below = 0, b = 0;
  for (;; ++b) {
    const std::size_t in_bin = w.start[b + 1] - w.start[b] + scratch.count[b];
    if (below + in_bin > h) break;
    below += in_bin;
  }
  // The bin's values in place (their order within the bin is no part of the set), the added
  // ones of that bin beside them.
  scratch.b.clear();
  for (double v : added)
    if (static_cast<std::size_t>(w.bins.of(v)) == b) scratch.b.push_back(v);
  return select_with(w.values.begin() + w.start[b], w.values.begin() + w.start[b + 1],
                     scratch.b.begin(), scratch.b.end(), h - below);
}

namespace {
// The crop pixels (x, y) of a cw x ch crop that may hold a label, in row-major order, each to f:
// the list, or every pixel.
template <class F>
void for_each_labelled_px(int cw, int ch, const std::vector<cv::Point>* labelled_px, const F& f) {
  if (labelled_px) {
    for (const cv::Point& q : *labelled_px) f(q.x, q.y);
    return;
  }
  for (int y = 0; y < ch; ++y)
    for (int x = 0; x < cw; ++x) f(x, y);
}

// The bleed's 4-neighbour steps (seeds and growth, in this order) and their index offsets in a
// crop cw wide.
constexpr std::array<std::pair<int, int>, 4> kBleedSteps{{{1, 0}, {-1, 0}, {0, 1}, {0, -1}}};
std::array<int, 4> bleed_step_offsets(int cw) { return {{1, -1, cw, -cw}}; }

// The bleed's seeds (reassign_bleed_pixels_with): each pixel j of a region r (labelled_px's, or
// every pixel of the cw x ch crop, in row-major order; label_px one per crop pixel, -1: none)
// 4-adjacent to a pixel of another region n whose colour it fits (fits(j, r, n)), the first such n
// in kBleedSteps' order: to[j] = n and j appended to `queue`.
template <class Fits>
void seed_bleed(const int* label_px, int cw, int ch, const std::vector<cv::Point>* labelled_px,
                const Fits& fits, int* to, std::vector<int>& queue) {
  // (Off the crop's border without a bounds test per neighbour: speed; the same neighbours in the
  // same order.)
  const std::array<int, 4> step_offsets = bleed_step_offsets(cw);
  for_each_labelled_px(cw, ch, labelled_px, [&](int x, int y) {
    const int j = y * cw + x, r = label_px[j];
    if (r < 0) return;
    const bool interior = x > 0 && y > 0 && x + 1 < cw && y + 1 < ch;
    // A pixel inside its region (all four neighbours r) seeds nothing: every step below would
    // find n == r (speed: one test of the four; the same seeds in the same order).
    if (interior && label_px[j + 1] == r && label_px[j - 1] == r && label_px[j + cw] == r &&
        label_px[j - cw] == r)
      return;
    for (std::size_t s = 0; s < kBleedSteps.size(); ++s) {
      const int xs = x + kBleedSteps[s].first, ys = y + kBleedSteps[s].second;
      if (!interior && !(xs >= 0 && xs < cw && ys >= 0 && ys < ch)) continue;
      const int n = label_px[j + step_offsets[s]];
      if (n < 0 || n == r || !fits(j, r, n)) continue;
      to[j] = n;
      queue.push_back(j);
      break;
    }
  });
}

// Intensity sums r + g + b of an 8-bit pixel: 0 .. kIntensitySums - 1.
constexpr std::size_t kIntensitySums = 766;

// ln(s + kChromaDarkOffset) for every sum s = r + g + b of an 8-bit pixel.
const std::array<double, kIntensitySums>& log_intensity_table() {
  static const std::array<double, kIntensitySums> table = [] {
    std::array<double, kIntensitySums> t{};
    for (std::size_t s = 0; s < t.size(); ++s)
      t[s] = std::log(static_cast<double>(s) + kChromaDarkOffset);
    return t;
  }();
  return table;
}

// The median of the lightnesses ln(s + kChromaDarkOffset) of n pixels whose intensity sums s are
// counted in `count`, and the 90th percentile of their distances to it: the values rank_value
// takes from the n lightnesses, from the counts (speed: no pass over n values). The lightness
// rises with s, so element t of the lightnesses is that of element t of the sums; the distance
// |l(s) - median| (as rounded) does not fall with s above the median's sum nor below it as s
// falls, so the two runs merged from the median's sum outward are the distances in ascending
// order, each with its count.
std::pair<double, double> lightness_median_and_spread(
    const std::array<std::uint32_t, kIntensitySums>& count, std::size_t n,
    const std::array<double, kIntensitySums>& log_intensity) {
  std::size_t below = 0, s_median = 0;
  while (below + count[s_median] <= n / 2) below += count[s_median++];
  const double median = log_intensity[s_median];
  const std::size_t t = (9 * n) / 10;  // 90th percentile
  const auto distance = [&](std::size_t s) { return std::abs(log_intensity[s] - median); };
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  std::size_t up = s_median, down = s_median;  // next sums above (up) and below (down - 1)
  below = 0;
  for (;;) {
    while (up < kIntensitySums && count[up] == 0) ++up;
    while (down > 0 && count[down - 1] == 0) --down;
    const double d_up = up < kIntensitySums ? distance(up) : kInfinity;
    const double d_down = down > 0 ? distance(down - 1) : kInfinity;
    const std::size_t s = d_up <= d_down ? up++ : --down;
    if (below + count[s] > t) return {median, std::min(d_up, d_down)};
    below += count[s];
  }
}
}  // namespace

std::size_t reassign_bleed_pixels(const RgbImage& rgb, const CandidateCrop& crop, int n_regions,
                                  const GroundingOptions& o, std::vector<int>& label,
                                  const std::vector<cv::Point>* labelled_px) {
  return reassign_bleed_pixels_with(rgb, crop, n_regions, o, label, labelled_px, nullptr);
}

std::vector<int> bleed_seeds(const std::vector<int>& label, int cw, int ch,
                             const std::vector<cv::Point>* labelled_px,
                             const std::function<bool(int, int, int)>& fits, std::vector<int>& to) {
  to.assign(label.size(), -1);
  std::vector<int> queue;
  seed_bleed(label.data(), cw, ch, labelled_px, fits, to.data(), queue);
  return queue;
}

namespace {
std::size_t reassign_bleed_pixels_with(const RgbImage& rgb, const CandidateCrop& crop,
                                       int n_regions, const GroundingOptions& o,
                                       std::vector<int>& label,
                                       const std::vector<cv::Point>* labelled_px,
                                       BleedMedians* medians) {
  if (rgb.rgb.empty() || n_regions <= 1 || !(o.surface_colour_min_difference > 0.0)) return 0;
  const int cw = crop.cw, ch = crop.ch;
  const auto for_each_labelled = [&](const auto& f) {
    for_each_labelled_px(cw, ch, labelled_px, f);
  };
  std::vector<std::vector<std::uint32_t>> region_px(static_cast<std::size_t>(n_regions));
  std::vector<Eigen::Vector3d> chroma(label.size());
  // The region a labelled pixel would move to (-1: none; speed: set for labelled pixels only,
  // the only ones read).
  const std::unique_ptr<int[]> to(new int[label.size()]);
  for_each_labelled([&](int x, int y) {
    const int j = y * cw + x;
    if (label[static_cast<std::size_t>(j)] >= 0) {
      region_px[static_cast<std::size_t>(label[static_cast<std::size_t>(j)])].push_back(
          static_cast<std::uint32_t>(j));
      chroma[static_cast<std::size_t>(j)] = pixel_chroma(rgb, crop.full(x, y));  // (no division)
      to[static_cast<std::size_t>(j)] = -1;
    }
  });
  // Each region's three channels, binned (BinnedValues): its medians, and below those of the
  // regions with and without a band.
  // One vector per channel, the three gathered in one pass over the pixels (speed; the same
  // values in the same order).
  std::array<std::vector<double>, 3> values;
  BinScratch scratch;
  std::vector<std::array<BinnedValues, 3>> binned(static_cast<std::size_t>(n_regions));
  std::vector<Eigen::Vector3d> median(static_cast<std::size_t>(n_regions), Eigen::Vector3d::Zero());
  for (std::size_t k = 0; k < binned.size(); ++k) {
    const std::vector<std::uint32_t>& px = region_px[k];
    if (px.empty()) continue;
    for (std::vector<double>& v : values) v.resize(px.size());
    for (std::size_t t = 0; t < px.size(); ++t) {
      const Eigen::Vector3d& c = chroma[px[t]];
      values[0][t] = c(0), values[1][t] = c(1), values[2][t] = c(2);
    }
    for (int e = 0; e < 3; ++e) {
      binned[k][static_cast<std::size_t>(e)] = binned_values(values[static_cast<std::size_t>(e)]);
      median[k](e) = median_without(binned[k][static_cast<std::size_t>(e)], {}, scratch);
    }
  }
  // A pixel j of region r fits region n better: nearer n's median than r's. (No test of the two
  // medians here: a region holding much of n's colour has its median pulled toward n's.)
  auto fits = [&](int j, int r, int n) {
    const Eigen::Vector3d& c = chroma[static_cast<std::size_t>(j)];
    return (c - median[static_cast<std::size_t>(n)]).norm() <
           (c - median[static_cast<std::size_t>(r)]).norm();
  };
  // Seeds: pixels of a region 4-adjacent to a pixel of another region whose colour they fit.
  std::vector<int> queue;
  seed_bleed(label.data(), cw, ch, labelled_px, fits, to.get(), queue);
  const auto& steps = kBleedSteps;
  auto inside = [&](int x, int y) { return x >= 0 && x < cw && y >= 0 && y < ch; };
  const std::array<int, 4> step_offsets = bleed_step_offsets(cw);
  // Grown through 4-neighbours of the same region that fit the same neighbour.
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const int j = queue[head], x = j % cw, y = j / cw;
    const int r = label[static_cast<std::size_t>(j)], n = to[static_cast<std::size_t>(j)];
    const bool interior = x > 0 && y > 0 && x + 1 < cw && y + 1 < ch;  // (as the seeds above)
    for (std::size_t s = 0; s < steps.size(); ++s) {
      if (!interior && !inside(x + steps[s].first, y + steps[s].second)) continue;
      const int q = j + step_offsets[s];
      if (label[static_cast<std::size_t>(q)] != r || to[static_cast<std::size_t>(q)] >= 0 ||
          !fits(q, r, n))
        continue;
      to[static_cast<std::size_t>(q)] = n;
      queue.push_back(q);
    }
  }
  // Each band (the pixels of r that would move to n) moves when, without it, r and n (with it)
  // are distinct_surfaces: the band was n's colour across a true colour boundary.
  std::map<std::pair<int, int>, std::vector<std::uint32_t>> band;
  // (A pixel's band looked up only when it is not the previous pixel's: a seed's growth queues
  // runs of one band; speed, the same pixels in the same order.)
  std::vector<std::uint32_t>* last = nullptr;
  std::pair<int, int> last_rn{-1, -1};
  for (int j : queue) {
    const std::pair<int, int> rn{label[static_cast<std::size_t>(j)],
                                 to[static_cast<std::size_t>(j)]};
    if (last == nullptr || rn != last_rn) last = &band[rn], last_rn = rn;
    last->push_back(static_cast<std::uint32_t>(j));
  }
  std::size_t moved = 0;
  std::vector<std::uint8_t> same(medians != nullptr ? static_cast<std::size_t>(n_regions) : 0, 1);
  // r without the band and n with it, visited in place (the band's pixels of r are those whose
  // `to` is n) for their spreads, without copying either set.
  const auto visit = [&](int r, int n, bool grown, const std::vector<std::uint32_t>& js,
                         const auto& f) {
    if (grown) {
      for (std::uint32_t j : region_px[static_cast<std::size_t>(n)])
        if (!f(j)) return;
      for (std::uint32_t j : js)
        if (!f(j)) return;
    } else {
      for (std::uint32_t j : region_px[static_cast<std::size_t>(r)])
        if (to[j] != n && !f(j)) return;
    }
  };
  const auto spread_under = [&](int r, int n, bool grown, const std::vector<std::uint32_t>& js,
                                std::size_t count, const Eigen::Vector3d& m, double limit) {
    const std::size_t allowed = count - (9 * count) / 10 - 1;
    std::size_t reach = 0;
    visit(r, n, grown, js,
          [&](std::uint32_t j) { return !((chroma[j] - m).norm() >= limit && ++reach > allowed); });
    return reach <= allowed;
  };
  for (auto& [rn, js] : band) {
    const auto [r, n] = rn;
    const std::size_t n_rest = region_px[static_cast<std::size_t>(r)].size() - js.size();
    if (n_rest == 0) continue;  // nothing of r rests
    const std::size_t n_grown = region_px[static_cast<std::size_t>(n)].size() + js.size();
    // distinct_surfaces(rest, grown): medians more than surface_colour_min_difference apart and
    // more than surface_colour_spread_factor x either spread.
    Eigen::Vector3d mr, mn;
    for (std::vector<double>& v : values) v.resize(js.size());
    for (std::size_t t = 0; t < js.size(); ++t) {
      const Eigen::Vector3d& c = chroma[js[t]];
      values[0][t] = c(0), values[1][t] = c(1), values[2][t] = c(2);
    }
    for (int e = 0; e < 3; ++e) {
      const auto ue = static_cast<std::size_t>(e);
      mr(e) = median_without(binned[static_cast<std::size_t>(r)][ue], values[ue], scratch);
      mn(e) = median_with(binned[static_cast<std::size_t>(n)][ue], values[ue], scratch);
    }
    const double d = (mr - mn).norm();
    const double limit = d / o.surface_colour_spread_factor;
    if (!(d > o.surface_colour_min_difference) ||
        !spread_under(r, n, false, js, n_rest, mr, limit) ||
        !spread_under(r, n, true, js, n_grown, mn, limit))
      continue;
    for (std::uint32_t j : js) label[j] = n;
    moved += js.size();
    if (medians != nullptr)
      same[static_cast<std::size_t>(r)] = same[static_cast<std::size_t>(n)] = 0;
  }
  if (medians != nullptr) {
    medians->median = std::move(median);
    medians->same = std::move(same);
  }
  return moved;
}
}  // namespace

SurfaceColour surface_colour(const RgbImage& rgb, const std::vector<std::uint32_t>& pixels) {
  return surface_colour_with(rgb, pixels, nullptr);
}
SurfaceColour surface_colour(const RgbImage& rgb, const std::vector<std::uint32_t>& pixels,
                             const Eigen::Vector3d& chroma_median) {
  return surface_colour_with(rgb, pixels, &chroma_median);
}

namespace {
// Each pixel's distance to `median` from its chromaticities given as three arrays, into
// distance (which may be c0): Eigen's (chroma - median).norm(), sqrt((d0 d0 + d1 d1) + d2 d2),
// two pixels per SSE2 step (speed: the same operations in each lane; the square root is IEEE's
// correctly rounded one in either form).
void chroma_distances(const double* c0, const double* c1, const double* c2, std::size_t n,
                      const Eigen::Vector3d& median, double* distance) {
  std::size_t k = 0;
#if defined(__SSE2__)
  const __m128d m0 = _mm_set1_pd(median(0)), m1 = _mm_set1_pd(median(1)),
                m2 = _mm_set1_pd(median(2));
  for (; k + 2 <= n; k += 2) {
    const __m128d d0 = _mm_sub_pd(_mm_loadu_pd(c0 + k), m0);
    const __m128d d1 = _mm_sub_pd(_mm_loadu_pd(c1 + k), m1);
    const __m128d d2 = _mm_sub_pd(_mm_loadu_pd(c2 + k), m2);
    const __m128d d2sum =
        _mm_add_pd(_mm_add_pd(_mm_mul_pd(d0, d0), _mm_mul_pd(d1, d1)), _mm_mul_pd(d2, d2));
    _mm_storeu_pd(distance + k, _mm_sqrt_pd(d2sum));
  }
#endif
  for (; k < n; ++k) distance[k] = (Eigen::Vector3d(c0[k], c1[k], c2[k]) - median).norm();
}

// surface_colour; `chroma_median` (optional): the pixels' chroma medians, known.
// The chromaticities come from pixel_chromas (AVX2 4 pixels per step) into three arrays, from
// which the medians and the distances are taken (speed: no per-pixel vector of them; the same
// values, so the same medians, distances and percentiles).
SurfaceColour surface_colour_with(const RgbImage& rgb, const std::vector<std::uint32_t>& pixels,
                                  const Eigen::Vector3d* chroma_median) {
  SurfaceColour out;
  if (pixels.empty()) return out;
  const std::size_t n = pixels.size();
  const std::array<double, kIntensitySums>& log_intensity = log_intensity_table();
  // The three channels, each entry written by pixel_chromas (not zeroed first; speed).
  const std::unique_ptr<double[]> chroma(new double[3 * n]);
  double *c0 = chroma.get(), *c1 = c0 + n, *c2 = c1 + n;
  pixel_chromas(rgb.rgb.data(), pixels.data(), n, c0, c1, c2);
  std::array<std::uint32_t, kIntensitySums> sum_count{};
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint8_t* p = &rgb.rgb[3 * static_cast<std::size_t>(pixels[k])];
    ++sum_count[static_cast<std::size_t>(p[0] + p[1] + p[2])];
  }
  std::vector<double> scratch;
  if (chroma_median != nullptr)
    out.chroma = *chroma_median;
  else
    for (std::size_t e = 0; e < 3; ++e)
      out.chroma(static_cast<Eigen::Index>(e)) =
          rank_value_of(chroma.get() + e * n, n, n / 2, scratch);
  double* distance = c0;  // each entry read before it is written
  chroma_distances(c0, c1, c2, n, out.chroma, distance);
  out.spread = rank_value_of(distance, n, (9 * n) / 10, scratch);  // 90th percentile
  std::tie(out.lightness, out.lightness_spread) =
      lightness_median_and_spread(sum_count, n, log_intensity);
  return out;
}
}  // namespace

double chroma_share(const RgbImage& rgb, const std::vector<std::uint32_t>& pixels,
                    const Eigen::Vector3d& chroma, double radius) {
  if (pixels.empty()) return 0.0;
  const std::size_t step = (pixels.size() + kMaxChromaShareSamples - 1) / kMaxChromaShareSamples;
  std::size_t near = 0, tested = 0;
  for (std::size_t k = 0; k < pixels.size(); k += step, ++tested)
    if ((pixel_chroma(&rgb.rgb[3 * static_cast<std::size_t>(pixels[k])]) - chroma).norm() <= radius)
      ++near;
  return static_cast<double>(near) / static_cast<double>(tested);
}

bool distinct_surfaces(const SurfaceColour& a, const SurfaceColour& b, const GroundingOptions& o) {
  if (!(o.surface_colour_min_difference > 0.0)) return false;
  const double d = (a.chroma - b.chroma).norm();
  return d > o.surface_colour_min_difference &&
         d > o.surface_colour_spread_factor * std::max(a.spread, b.spread);
}

bool distinct_lightness(const SurfaceColour& a, const SurfaceColour& b, double normal_angle_deg,
                        const GroundingOptions& o) {
  if (!(o.lightness_min_log_ratio > 0.0) || !(normal_angle_deg <= o.lightness_max_normal_angle_deg))
    return false;
  const double d = std::abs(a.lightness - b.lightness);
  return d > o.lightness_min_log_ratio &&
         d > o.surface_colour_spread_factor * std::max(a.lightness_spread, b.lightness_spread);
}

namespace {

// OpenCV 4.6's 8-bit RGB -> Lab (cv::COLOR_RGB2Lab on CV_8UC3) is fixed-point arithmetic on three
// small tables: the sRGB gamma of each byte (scale 255 * 2^kLabGammaShift), the Lab f(t) of each
// descaled XYZ value (scale 2^kLabShift2) and the sRGB -> XYZ matrix over the D65 white point
// (scale 2^kLabXyzShift). cv::cvtColor builds them in its first call together with tables the 8-bit
// conversion never reads (the float and Luv interpolation grids): ~1.35 G instructions, ~0.5 s,
// most of a one-frame run (docs/perception.md, "Speed, session 9"). These are the same three
// tables, built with OpenCV's own soft-float (cv::softfloat, cv::cbrt, cv::pow) so that every entry
// rounds as OpenCV's does: ~3,300 soft-float evaluations instead of ~70,000.
constexpr int kLabXyzShift = 12;
constexpr int kLabGammaShift = 3;
constexpr int kLabShift2 = kLabXyzShift + kLabGammaShift;
constexpr int kLabCbrtTableSize = 256 * 3 / 2 * (1 << kLabGammaShift);

struct Lab8Tables {
  std::array<int, 256> gamma{};
  std::array<int, kLabCbrtTableSize> f{};
  std::array<int, 9> rgb_to_xyz{};  // row-major, R G B columns, each row over the white point
};

Lab8Tables build_lab8_tables() {
  using cv::softdouble;
  using cv::softfloat;
  Lab8Tables t;
  const softfloat f255(255);
  // sRGB gamma: linear = c / 12.92 up to 0.04045, ((c + 0.055) / 1.055)^2.4 above.
  const softdouble gamma_threshold = softdouble(809) / softdouble(20000);
  const softdouble gamma_low_scale = softdouble(323) / softdouble(25);
  const softdouble gamma_power = softdouble(12) / softdouble(5);
  const softdouble gamma_shift = softdouble(11) / softdouble(200);
  const softfloat gamma_scale(255 * (1 << kLabGammaShift));
  for (int i = 0; i < 256; ++i) {
    const softdouble c = softdouble(softfloat(i) / f255);
    const softfloat linear =
        c <= gamma_threshold
            ? softfloat(c / gamma_low_scale)
            : softfloat(
                  cv::pow((c + gamma_shift) / (softdouble::one() + gamma_shift), gamma_power));
    t.gamma[static_cast<std::size_t>(i)] = cvRound(gamma_scale * linear);
  }
  // CIE f(t): t^(1/3) above (6/29)^3, t * (29/6)^2 / 3 + 4/29 below.
  const softfloat f_threshold = softfloat(216) / softfloat(24389);
  const softfloat f_slope = softfloat(841) / softfloat(108);
  const softfloat f_bias = softfloat(16) / softfloat(116);
  const softfloat step = softfloat::one() / (f255 * softfloat(1 << kLabGammaShift));
  const softfloat f_scale(1 << kLabShift2);
  for (int i = 0; i < kLabCbrtTableSize; ++i) {
    const softfloat x = step * softfloat(i);
    const softfloat f = x < f_threshold ? cv::mulAdd(x, f_slope, f_bias) : cv::cbrt(x);
    t.f[static_cast<std::size_t>(i)] = cvRound(f_scale * f);
  }
  // sRGB -> XYZ (D65; 0.412453 0.357580 0.180423 / 0.212671 0.715160 0.072169 / 0.019334 0.119193
  // 0.950227) and the D65 white (0.950456, 1, 1.088754), as OpenCV spells them bit for bit.
  static constexpr std::array<std::uint64_t, 9> kRgbToXyzRaw = {
      0x3fda65a14488c60d, 0x3fd6e297396d0918, 0x3fc71819d2391d58,
      0x3fcb38cda6e75ff6, 0x3fe6e297396d0918, 0x3fb279aae6c8f755,
      0x3f93cc4ac6cdaf4b, 0x3fbe836eb4e98138, 0x3fee68427418d691};
  const std::array<softdouble, 3> white = {softdouble::fromRaw(0x3fee6a22b3892ee8),
                                           softdouble::one(),
                                           softdouble::fromRaw(0x3ff16b8950763a19)};
  const softdouble xyz_scale(1 << kLabXyzShift);
  for (std::size_t k = 0; k < kRgbToXyzRaw.size(); ++k)
    t.rgb_to_xyz[k] = cvRound(xyz_scale * softdouble::fromRaw(kRgbToXyzRaw[k]) / white[k / 3]);
  return t;
}

const Lab8Tables& lab8_tables() {
  static const Lab8Tables tables = build_lab8_tables();
  return tables;
}

constexpr int descale(int v, int shift) { return (v + (1 << (shift - 1))) >> shift; }

std::uint8_t saturate_u8(int v) { return static_cast<std::uint8_t>(std::clamp(v, 0, 255)); }

}  // namespace

namespace {

// One pixel of rgb_to_lab8.
void lab8_pixel(const Lab8Tables& t, const std::uint8_t* rgb, std::uint8_t* lab) {
  const auto& m = t.rgb_to_xyz;
  // L = 116 f(Y) - 16 and a = 500 (f(X) - f(Y)), b = 200 (f(Y) - f(Z)) + 128, on the 8-bit scale
  // (L * 255 / 100), in OpenCV's integer constants.
  constexpr int kLScale = (116 * 255 + 50) / 100;
  constexpr int kLOffset = -((16 * 255 * (1 << kLabShift2) + 50) / 100);
  constexpr int kAbOffset = 128 * (1 << kLabShift2);
  const int r = t.gamma[rgb[0]], g = t.gamma[rgb[1]], b = t.gamma[rgb[2]];
  const int fx =
      t.f[static_cast<std::size_t>(descale(r * m[0] + g * m[1] + b * m[2], kLabXyzShift))];
  const int fy =
      t.f[static_cast<std::size_t>(descale(r * m[3] + g * m[4] + b * m[5], kLabXyzShift))];
  const int fz =
      t.f[static_cast<std::size_t>(descale(r * m[6] + g * m[7] + b * m[8], kLabXyzShift))];
  lab[0] = saturate_u8(descale(kLScale * fy + kLOffset, kLabShift2));
  lab[1] = saturate_u8(descale(500 * (fx - fy) + kAbOffset, kLabShift2));
  lab[2] = saturate_u8(descale(200 * (fy - fz) + kAbOffset, kLabShift2));
}

// lab_image's colour cache: 2^kLabCacheBits direct-mapped entries, each (colour + 1) << 24 | Lab
// (0: empty). A real frame repeats colours (measured with this hash: 77 % of table_a's 307,200
// pixels and 58 % of table_e's find their colour in it).
constexpr int kLabCacheBits = 16;

#if TASC_AVX2_DISPATCH
// lab8_pixel for 8 pixels at a time in AVX2 (the same integer arithmetic lane for lane, the
// tables read by gathers), for the pixels before the last kLab8Tail (a step reads 28 bytes and
// writes 28, four past its 8 pixels). Returns the number of pixels converted (a multiple of 8).
constexpr std::size_t kLab8Tail = 2;
__attribute__((target("avx2"))) __m256i lab8_descale(__m256i v, int shift) {
  return _mm256_srai_epi32(_mm256_add_epi32(v, _mm256_set1_epi32(1 << (shift - 1))), shift);
}
__attribute__((target("avx2"))) __m256i lab8_saturated(__m256i v) {
  return _mm256_min_epi32(_mm256_max_epi32(lab8_descale(v, kLabShift2), _mm256_setzero_si256()),
                          _mm256_set1_epi32(255));
}
// Row k of rgb_to_xyz times (r, g, b), descaled: an index into the f table.
__attribute__((target("avx2"))) __m256i lab8_xyz(const Lab8Tables& t, int k, __m256i r, __m256i g,
                                                 __m256i b) {
  const int* m = t.rgb_to_xyz.data() + 3 * k;
  return lab8_descale(
      _mm256_add_epi32(_mm256_add_epi32(_mm256_mullo_epi32(r, _mm256_set1_epi32(m[0])),
                                        _mm256_mullo_epi32(g, _mm256_set1_epi32(m[1]))),
                       _mm256_mullo_epi32(b, _mm256_set1_epi32(m[2]))),
      kLabXyzShift);
}
__attribute__((target("avx2"))) std::size_t rgb_to_lab8_avx2(const Lab8Tables& t,
                                                             const std::uint8_t* rgb, std::size_t n,
                                                             std::uint8_t* lab) {
  constexpr int kLScale = (116 * 255 + 50) / 100;
  constexpr int kLOffset = -((16 * 255 * (1 << kLabShift2) + 50) / 100);
  constexpr int kAbOffset = 128 * (1 << kLabShift2);
  // Each 128-bit lane holds 4 pixels (12 bytes); a channel's bytes go to the lanes' 32-bit words,
  // and the words' low three bytes (L, a, b) back to 12 bytes per lane.
  constexpr char kZ = -1;  // pshufb: a zero byte
  const __m256i pick_r =
      _mm256_setr_epi8(0, kZ, kZ, kZ, 3, kZ, kZ, kZ, 6, kZ, kZ, kZ, 9, kZ, kZ, kZ, 0, kZ, kZ, kZ, 3,
                       kZ, kZ, kZ, 6, kZ, kZ, kZ, 9, kZ, kZ, kZ);
  const __m256i pick_g =
      _mm256_setr_epi8(1, kZ, kZ, kZ, 4, kZ, kZ, kZ, 7, kZ, kZ, kZ, 10, kZ, kZ, kZ, 1, kZ, kZ, kZ,
                       4, kZ, kZ, kZ, 7, kZ, kZ, kZ, 10, kZ, kZ, kZ);
  const __m256i pick_b =
      _mm256_setr_epi8(2, kZ, kZ, kZ, 5, kZ, kZ, kZ, 8, kZ, kZ, kZ, 11, kZ, kZ, kZ, 2, kZ, kZ, kZ,
                       5, kZ, kZ, kZ, 8, kZ, kZ, kZ, 11, kZ, kZ, kZ);
  const __m256i pack = _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, kZ, kZ, kZ, kZ, 0,
                                        1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, kZ, kZ, kZ, kZ);
  const int* gamma = t.gamma.data();
  const int* f = t.f.data();
  std::size_t i = 0;
  for (; i + 8 + kLab8Tail <= n; i += 8, rgb += 24, lab += 24) {
    const __m256i px = _mm256_inserti128_si256(
        _mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(rgb))),
        _mm_loadu_si128(reinterpret_cast<const __m128i*>(rgb + 12)), 1);
    const __m256i r = _mm256_i32gather_epi32(gamma, _mm256_shuffle_epi8(px, pick_r), 4);
    const __m256i g = _mm256_i32gather_epi32(gamma, _mm256_shuffle_epi8(px, pick_g), 4);
    const __m256i b = _mm256_i32gather_epi32(gamma, _mm256_shuffle_epi8(px, pick_b), 4);
    const __m256i fx = _mm256_i32gather_epi32(f, lab8_xyz(t, 0, r, g, b), 4);
    const __m256i fy = _mm256_i32gather_epi32(f, lab8_xyz(t, 1, r, g, b), 4);
    const __m256i fz = _mm256_i32gather_epi32(f, lab8_xyz(t, 2, r, g, b), 4);
    const __m256i l8 = lab8_saturated(_mm256_add_epi32(
        _mm256_mullo_epi32(_mm256_set1_epi32(kLScale), fy), _mm256_set1_epi32(kLOffset)));
    const __m256i a8 = lab8_saturated(
        _mm256_add_epi32(_mm256_mullo_epi32(_mm256_set1_epi32(500), _mm256_sub_epi32(fx, fy)),
                         _mm256_set1_epi32(kAbOffset)));
    const __m256i b8 = lab8_saturated(
        _mm256_add_epi32(_mm256_mullo_epi32(_mm256_set1_epi32(200), _mm256_sub_epi32(fy, fz)),
                         _mm256_set1_epi32(kAbOffset)));
    const __m256i words =
        _mm256_or_si256(l8, _mm256_or_si256(_mm256_slli_epi32(a8, 8), _mm256_slli_epi32(b8, 16)));
    const __m256i packed = _mm256_shuffle_epi8(words, pack);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(lab), _mm256_castsi256_si128(packed));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(lab + 12), _mm256_extracti128_si256(packed, 1));
  }
  return i;
}
#endif

}  // namespace

void rgb_to_lab8(const std::uint8_t* rgb, std::size_t n, std::uint8_t* lab) {
  const Lab8Tables& t = lab8_tables();
  std::size_t i = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) i = rgb_to_lab8_avx2(t, rgb, n, lab);
#endif
  for (rgb += 3 * i, lab += 3 * i; i < n; ++i, rgb += 3, lab += 3) lab8_pixel(t, rgb, lab);
}

std::vector<std::uint8_t> lab_image(const RgbImage& rgb) {
  std::vector<std::uint8_t> out(rgb.rgb.size());
  // With AVX2 every pixel is converted, 8 at a time: 2-3x faster than the cache below on real
  // frames (taskset -c 1, session 15).
  if (cpu::use_avx2()) {
    rgb_to_lab8(rgb.rgb.data(), rgb.rgb.size() / 3, out.data());
    return out;
  }
  const Lab8Tables& t = lab8_tables();
  // Each colour is converted when it is not in the cache (speed; the same bytes: rgb_to_lab8's).
  std::vector<std::uint64_t> cache(std::size_t{1} << kLabCacheBits, 0);
  const std::uint8_t* px = rgb.rgb.data();
  std::uint8_t* lab = out.data();
  for (std::size_t i = 0, n = rgb.rgb.size() / 3; i < n; ++i, px += 3, lab += 3) {
    const std::uint32_t key = (static_cast<std::uint32_t>(px[0]) << 16) |
                              (static_cast<std::uint32_t>(px[1]) << 8) | px[2];
    std::uint64_t& e = cache[(key * 2654435761u) >> (32 - kLabCacheBits)];  // Knuth's hash
    if (e >> 24 == std::uint64_t{key} + 1) {
      lab[0] = static_cast<std::uint8_t>(e >> 16);
      lab[1] = static_cast<std::uint8_t>(e >> 8);
      lab[2] = static_cast<std::uint8_t>(e);
      continue;
    }
    lab8_pixel(t, px, lab);
    e = (std::uint64_t{key} + 1) << 24 | std::uint64_t{lab[0]} << 16 | std::uint64_t{lab[1]} << 8 |
        lab[2];
  }
  return out;
}

namespace {
#if TASC_AVX2_DISPATCH
// table_colour_distance2's d2 = x . (inv x), x = colour - mean, for 4 pixels at a time in AVX2
// (lab: 3 bytes per pixel) up to the last kColourTail pixels (a step reads 16 bytes), in Eigen's
// order for Vector3d x.dot(Matrix3d inv * x) under SSE2: rows 0 and 1 of inv x as packets,
// (a0 + a1) + a2, row 2 by Eigen's halving unroller, a0 + (a1 + a2), the dot product
// (p0 + p1) + p2 (this order matched Eigen's doubles on 20 M random cases, session 15; the float
// results are compared on all 2^24 colours in test_speed_helpers, which a last-bit difference in
// the double rarely reaches: a variant with row 2 in the other order passed that test). Returns
// the number of pixels done (a multiple of 4).
constexpr std::size_t kColourTail = 2;
__attribute__((target("avx2"))) std::size_t colour_distance2_avx2(const std::uint8_t* lab,
                                                                  std::size_t n,
                                                                  const Eigen::Vector3d& mean,
                                                                  const Eigen::Matrix3d& inv,
                                                                  float* d2) {
  constexpr char kZ = -1;  // pshufb: a zero byte
  const __m128i pick0 = _mm_setr_epi8(0, kZ, kZ, kZ, 3, kZ, kZ, kZ, 6, kZ, kZ, kZ, 9, kZ, kZ, kZ);
  const __m128i pick1 = _mm_setr_epi8(1, kZ, kZ, kZ, 4, kZ, kZ, kZ, 7, kZ, kZ, kZ, 10, kZ, kZ, kZ);
  const __m128i pick2 = _mm_setr_epi8(2, kZ, kZ, kZ, 5, kZ, kZ, kZ, 8, kZ, kZ, kZ, 11, kZ, kZ, kZ);
  const __m256d m0 = _mm256_set1_pd(mean(0)), m1 = _mm256_set1_pd(mean(1)),
                m2 = _mm256_set1_pd(mean(2));
  __m256d a[9];  // inv, row-major
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) a[3 * r + k] = _mm256_set1_pd(inv(r, k));
  std::size_t i = 0;
  for (; i + 4 + kColourTail <= n; i += 4, lab += 12) {
    const __m128i px = _mm_loadu_si128(reinterpret_cast<const __m128i*>(lab));
    const __m256d x0 = _mm256_sub_pd(_mm256_cvtepi32_pd(_mm_shuffle_epi8(px, pick0)), m0);
    const __m256d x1 = _mm256_sub_pd(_mm256_cvtepi32_pd(_mm_shuffle_epi8(px, pick1)), m1);
    const __m256d x2 = _mm256_sub_pd(_mm256_cvtepi32_pd(_mm_shuffle_epi8(px, pick2)), m2);
    const __m256d y0 = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(a[0], x0), _mm256_mul_pd(a[1], x1)), _mm256_mul_pd(a[2], x2));
    const __m256d y1 = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(a[3], x0), _mm256_mul_pd(a[4], x1)), _mm256_mul_pd(a[5], x2));
    const __m256d y2 = _mm256_add_pd(
        _mm256_mul_pd(a[6], x0), _mm256_add_pd(_mm256_mul_pd(a[7], x1), _mm256_mul_pd(a[8], x2)));
    const __m256d d = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(x0, y0), _mm256_mul_pd(x1, y1)),
                                    _mm256_mul_pd(x2, y2));
    _mm_storeu_ps(d2 + i, _mm256_cvtpd_ps(d));
  }
  return i;
}
#endif
}  // namespace

std::vector<float> table_colour_distance2(const std::vector<std::uint8_t>& lab_px, int width_px,
                                          int height_px,
                                          const std::vector<std::uint8_t>& table_px) {
  const int W = width_px, H = height_px;
  const cv::Mat lab(H, W, CV_8UC3, const_cast<std::uint8_t*>(lab_px.data()));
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
  // One pixel's distance (the expression colour_distance2_avx2 follows).
  auto distance2 = [&](const std::uint8_t* p) {
    const Eigen::Vector3d x = Eigen::Vector3d(p[0], p[1], p[2]) - mean;
    return static_cast<float>(x.dot(inv * x));
  };
#if TASC_AVX2_DISPATCH
  // With AVX2 every pixel's distance is computed, 4 at a time (faster than the cache below;
  // taskset -c 1, session 15).
  if (cpu::use_avx2()) {
    std::size_t i = colour_distance2_avx2(lab_px.data(), d2.size(), mean, inv, d2.data());
    for (; i < d2.size(); ++i) d2[i] = distance2(&lab_px[3 * i]);
    return d2;
  }
#endif
  // Each colour's distance is computed when the colour is not in a direct-mapped cache keyed by
  // it (neighbouring pixels repeat colours: the 3 x 3 product per pixel was most of the stage;
  // the same expression, so the same floats).
  struct Cached {
    std::uint32_t key = std::numeric_limits<std::uint32_t>::max();  // no 24-bit colour
    float d2 = 0.0f;
  };
  constexpr int kCacheBits = 16;
  std::vector<Cached> cache(std::size_t{1} << kCacheBits);
  const std::uint8_t* px = lab_px.data();
  for (std::size_t i = 0; i < d2.size(); ++i, px += 3) {
    const std::uint32_t key = (static_cast<std::uint32_t>(px[0]) << 16) |
                              (static_cast<std::uint32_t>(px[1]) << 8) | px[2];
    Cached& e = cache[(key * 2654435761u) >> (32 - kCacheBits)];  // Knuth's multiplicative hash
    if (e.key != key) {
      e.key = key;
      e.d2 = distance2(px);
    }
    d2[i] = e.d2;
  }
  return d2;
}

}  // namespace tasc::perception_detail
