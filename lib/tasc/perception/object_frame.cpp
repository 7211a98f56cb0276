// Per-object statistics: PCL statistical outlier removal and the TASC canonical frame of the
// points projected on the table plane: the box aligned with the footprint's mirror-symmetry axis
// (every library object and most household objects have one; it is what the synthetic truth's
// canonical frame is aligned with), else with the 2-D principal directions.
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/point_types.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include "tasc/core/cpu_features.hpp"
#if TASC_AVX2_DISPATCH
#include <immintrin.h>
#endif

#include "tasc/core/math_constants.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace tasc::perception_detail {

std::vector<int> statistical_inliers(const Eigen::Matrix3Xd& points, int k, double stddev) {
  std::vector<int> all(static_cast<std::size_t>(points.cols()));
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  if (k <= 0 || points.cols() <= k) return all;  // too few points for the statistics: keep all
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->reserve(static_cast<std::size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    pc->push_back(pcl::PointXYZ(static_cast<float>(points(0, i)), static_cast<float>(points(1, i)),
                                static_cast<float>(points(2, i))));
  pcl::StatisticalOutlierRemoval<pcl::PointXYZ> sor;
  sor.setInputCloud(pc);
  sor.setMeanK(k);
  sor.setStddevMulThresh(stddev);
  pcl::Indices kept;
  sor.filter(kept);
  std::vector<int> out(kept.begin(), kept.end());
  std::sort(out.begin(), out.end());
  return out;
}

namespace {
#if TASC_AVX2_DISPATCH
// grid_statistical_inliers' distances from point i (the cloud's points, x y z per column) to its
// four neighbours after it, i + 1, i + W - 1, i + W and i + W + 1 (all in the cloud), into
// ahead[0 .. 3], one per lane: Eigen's (q - p).norm(), sqrt((dx dx + dy dy) + dz dz), in the
// same operations (speed: the four were ~90 instructions a pixel, scalar).
__attribute__((target("avx2"))) void ahead_distances_avx2(const double* points, std::size_t i,
                                                          std::size_t W, double* ahead) {
  const __m256i q = _mm256_set_epi64x(
      static_cast<long long>(3 * (i + W + 1)), static_cast<long long>(3 * (i + W)),
      static_cast<long long>(3 * (i + W - 1)), static_cast<long long>(3 * (i + 1)));
  const double* p = points + 3 * i;
  const __m256d dx = _mm256_sub_pd(_mm256_i64gather_pd(points, q, 8), _mm256_set1_pd(p[0]));
  const __m256d dy = _mm256_sub_pd(_mm256_i64gather_pd(points + 1, q, 8), _mm256_set1_pd(p[1]));
  const __m256d dz = _mm256_sub_pd(_mm256_i64gather_pd(points + 2, q, 8), _mm256_set1_pd(p[2]));
  const __m256d d2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                                   _mm256_mul_pd(dz, dz));
  _mm256_storeu_pd(ahead, _mm256_sqrt_pd(d2));
}
#endif
}  // namespace

namespace {
// grid_statistical_inliers, compiled twice (kAvx2: inlined into an AVX2 copy, whose per-pixel
// distance step is then inlined too, no call per pixel; speed: the same operations in both).
template <bool kAvx2>
TASC_AVX2_BODY std::vector<int> grid_inliers(const PointCloud& cloud,
                                             const std::vector<std::uint32_t>& pixels,
                                             double stddev) {
  const int W = cloud.width_px, H = cloud.height_px;
  const std::size_t n = pixels.size();
  const std::unique_ptr<double[]> mean_d(new double[n]);  // -1: an isolated pixel (each written)
  // Membership by a bitmap over the object's bounding rows, padded by one pixel on every side
  // (cheaper than a search per neighbour; the pad makes every neighbour a lookup without bounds
  // tests: off the image is not in the object).
  const int first_row = pixels.empty() ? 0 : static_cast<int>(pixels.front()) / W;
  const int rows = pixels.empty() ? 0 : static_cast<int>(pixels.back()) / W - first_row + 1;
  const int PW = W + 2;
  std::vector<std::uint8_t> member(
      static_cast<std::size_t>(PW) * static_cast<std::size_t>(rows + 2), 0);
  auto padded = [&](int u, int v) {
    return static_cast<std::size_t>(v - first_row + 1) * static_cast<std::size_t>(PW) +
           static_cast<std::size_t>(u + 1);
  };
  for (std::uint32_t px : pixels)
    member[padded(static_cast<int>(px) % W, static_cast<int>(px) / W)] = 1;
  double sum = 0.0, sum2 = 0.0;
  std::size_t counted = 0;
  // Each neighbour pair's distance once: a pixel's distances to the neighbours after it (right,
  // below left, below, below right) are kept for its row and the row above, and are those
  // neighbours' distances to it (|q - p| = |p - q| bit for bit); the sum adds the window's
  // distances in the same order as one loop over it (speed: half the square roots). With AVX2 a
  // pixel inside the image computes all four in one step, members or not (an entry is read only
  // for a member).
  // (Not zeroed: an entry is read only for a member neighbour, whose pixel wrote it; speed.)
  constexpr int kAhead = 4;
  constexpr int kAheadDu[kAhead] = {1, -1, 0, 1}, kAheadDv[kAhead] = {0, 1, 1, 1};
  std::unique_ptr<double[]> ahead_row(new double[static_cast<std::size_t>(kAhead * W)]),
      ahead_above(new double[static_cast<std::size_t>(kAhead * W)]);
  int row = -1;
  for (std::size_t k = 0; k < n; ++k) {
    const int u = static_cast<int>(pixels[k] % static_cast<std::uint32_t>(W));
    const int v = static_cast<int>(pixels[k] / static_cast<std::uint32_t>(W));
    if (v != row) {  // pixels ascending: the row above, when it has members, was the last one
      ahead_above.swap(ahead_row);
      row = v;
    }
    const std::uint8_t* at = member.data() + padded(u, v);
    auto in_object = [&](int du, int dv) { return at[dv * PW + du] != 0; };
    double* ahead = ahead_row.get() + static_cast<std::size_t>(kAhead * u);
    bool ahead_member[kAhead];
    for (int a = 0; a < kAhead; ++a) ahead_member[a] = in_object(kAheadDu[a], kAheadDv[a]);
    bool ahead_done = false;
#if TASC_AVX2_DISPATCH
    if constexpr (kAvx2)
      if (u > 0 && u + 1 < W && v + 1 < H) {
        ahead_distances_avx2(cloud.points.data(), pixels[k], static_cast<std::size_t>(W), ahead);
        ahead_done = true;
      }
#endif
    if (!ahead_done) {
      const Eigen::Vector3d p = cloud.points.col(pixels[k]);
      for (int a = 0; a < kAhead; ++a)
        if (ahead_member[a])
          ahead[a] = (cloud.points.col(
                          static_cast<std::uint32_t>((v + kAheadDv[a]) * W + u + kAheadDu[a])) -
                      p)
                         .norm();
    }
    // The 3 x 3 window in row order (5 x 5 and 7 x 7 measured no better on the real captures):
    // above left, above and above right (entries 3, 2, 1 of theirs), left (entry 0 of its),
    // then this pixel's own four.
    double s = 0.0;
    int m = 0;
    const double* above = ahead_above.get() + static_cast<std::size_t>(kAhead * u);
    if (in_object(-1, -1)) s += above[-kAhead + 3], ++m;
    if (in_object(0, -1)) s += above[2], ++m;
    if (in_object(1, -1)) s += above[kAhead + 1], ++m;
    if (in_object(-1, 0)) s += ahead[-kAhead], ++m;
    for (int a = 0; a < kAhead; ++a)
      if (ahead_member[a]) s += ahead[a], ++m;
    if (m == 0) {  // isolated pixel: outlier
      mean_d[k] = -1.0;
      continue;
    }
    mean_d[k] = s / m;
    sum += mean_d[k];
    sum2 += mean_d[k] * mean_d[k];
    ++counted;
  }
  std::vector<int> kept;
  if (counted == 0) return kept;
  kept.reserve(counted);  // at most the pixels counted (speed: no regrowth)
  const double mu = sum / static_cast<double>(counted);
  const double sigma = std::sqrt(std::max(0.0, sum2 / static_cast<double>(counted) - mu * mu));
  const double limit = mu + stddev * sigma;
  for (std::size_t k = 0; k < n; ++k)
    if (mean_d[k] >= 0.0 && mean_d[k] <= limit) kept.push_back(static_cast<int>(k));
  return kept;
}

#if TASC_AVX2_DISPATCH
TASC_AVX2 std::vector<int> grid_inliers_avx2(const PointCloud& cloud,
                                             const std::vector<std::uint32_t>& pixels,
                                             double stddev) {
  return grid_inliers<true>(cloud, pixels, stddev);
}
#endif
}  // namespace

std::vector<int> grid_statistical_inliers(const PointCloud& cloud,
                                          const std::vector<std::uint32_t>& pixels, double stddev) {
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) return grid_inliers_avx2(cloud, pixels, stddev);
#endif
  return grid_inliers<false>(cloud, pixels, stddev);
}

Eigen::Vector3d canonical_sign(const Eigen::Vector3d& a) {
  constexpr double kTie = 1e-9;
  for (int c = 0; c < 3; ++c) {
    if (a(c) > kTie) return a;
    if (a(c) < -kTie) return -a;
  }
  return a;
}

HullTest::HullTest(const std::vector<Eigen::Vector2d>& hull) {
  if (hull.size() < 3) return;  // inside nothing, as inside_hull
  const std::size_t n = hull.size(), padded = n + n % 2;
  ax_.resize(padded), ay_.resize(padded), ex_.resize(padded), ey_.resize(padded);
  for (std::size_t k = 0; k < padded; ++k) {
    const std::size_t kb = std::min(k, n - 1);
    const Eigen::Vector2d& a = hull[(kb + n - 1) % n];
    const Eigen::Vector2d& b = hull[kb];
    ax_[k] = a.x(), ay_[k] = a.y(), ex_[k] = b.x() - a.x(), ey_[k] = b.y() - a.y();
  }
}

namespace {
#if TASC_AVX2_DISPATCH
// HullTest::inside's edge test 4 edges at a time in AVX2 (n: even, the SSE2 padding; the last
// pair one at a time): the same cross product per edge, and the answer does not depend on which
// edges come first.
__attribute__((target("avx2"))) bool inside_avx2(const double* ax, const double* ay,
                                                 const double* ex, const double* ey, std::size_t n,
                                                 double u, double v) {
  const __m256d x = _mm256_set1_pd(u), y = _mm256_set1_pd(v), zero = _mm256_setzero_pd();
  __m256d pos = zero, neg = zero;
  constexpr std::size_t kCheckEvery = 8;  // edges between the early exits (a point outside)
  std::size_t k = 0;
  for (; k + 4 <= n; k += 4) {
    const __m256d c = _mm256_sub_pd(
        _mm256_mul_pd(_mm256_loadu_pd(ex + k), _mm256_sub_pd(y, _mm256_loadu_pd(ay + k))),
        _mm256_mul_pd(_mm256_loadu_pd(ey + k), _mm256_sub_pd(x, _mm256_loadu_pd(ax + k))));
    pos = _mm256_or_pd(pos, _mm256_cmp_pd(c, zero, _CMP_GT_OQ));
    neg = _mm256_or_pd(neg, _mm256_cmp_pd(c, zero, _CMP_NGE_UQ));  // NaN counts as negative
    if ((k + 4) % kCheckEvery == 0 && _mm256_movemask_pd(pos) && _mm256_movemask_pd(neg))
      return false;
  }
  bool any_pos = _mm256_movemask_pd(pos) != 0, any_neg = _mm256_movemask_pd(neg) != 0;
  for (; k < n; ++k) {
    const double c = ex[k] * (v - ay[k]) - ey[k] * (u - ax[k]);
    any_pos |= c > 0.0;
    any_neg |= !(c >= 0.0);
  }
  return !(any_pos && any_neg);
}
#endif
}  // namespace

bool HullTest::inside(const Eigen::Vector2d& uv) const {
  const std::size_t n = ax_.size();
  if (n == 0) return false;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2())
    return inside_avx2(ax_.data(), ay_.data(), ex_.data(), ey_.data(), n, uv.x(), uv.y());
#endif
    // inside_hull's test: no edge cross product positive while another is negative or NaN.
#if defined(__SSE2__)
  const __m128d x = _mm_set1_pd(uv.x()), y = _mm_set1_pd(uv.y()), zero = _mm_setzero_pd();
  __m128d pos = zero, neg = zero;
  constexpr std::size_t kCheckEvery = 8;  // edges between the early exits (a point outside)
  for (std::size_t k = 0; k < n; k += 2) {
    const __m128d c =
        _mm_sub_pd(_mm_mul_pd(_mm_loadu_pd(&ex_[k]), _mm_sub_pd(y, _mm_loadu_pd(&ay_[k]))),
                   _mm_mul_pd(_mm_loadu_pd(&ey_[k]), _mm_sub_pd(x, _mm_loadu_pd(&ax_[k]))));
    pos = _mm_or_pd(pos, _mm_cmpgt_pd(c, zero));
    neg = _mm_or_pd(neg, _mm_cmpnge_pd(c, zero));  // NaN counts as negative
    if ((k + 2) % kCheckEvery == 0 && _mm_movemask_pd(pos) && _mm_movemask_pd(neg)) return false;
  }
  return !(_mm_movemask_pd(pos) && _mm_movemask_pd(neg));
#else
  bool pos = false, neg = false;
  for (std::size_t k = 0; k < n; ++k) {
    const double c = ex_[k] * (uv.y() - ay_[k]) - ey_[k] * (uv.x() - ax_[k]);
    pos |= c > 0.0;
    neg |= !(c >= 0.0);
    if (pos && neg) return false;
  }
  return true;
#endif
}

namespace {

// The two bit counts approximate_hull's direction masks need, the compiler's builtins in one
// place (a portable loop elsewhere). ctz64: v != 0.
inline int ctz64(std::uint64_t v) {
#if defined(__GNUC__)
  return __builtin_ctzll(v);
#else
  int n = 0;
  for (; (v & 1) == 0; v >>= 1) ++n;
  return n;
#endif
}
inline int popcount64(std::uint64_t v) {
#if defined(__GNUC__)
  return __builtin_popcountll(v);
#else
  int n = 0;
  for (; v != 0; v &= v - 1) ++n;
  return n;
#endif
}

constexpr int kDirections = kHullDirections;
static_assert(kDirections == 64, "a block's open directions are one 64-bit mask");
using DirectionValues = std::array<double, kDirections>;
// Points in blocks (consecutive pixels: a short stretch of an image row, small on the table).
constexpr Eigen::Index kBlock = 16;
// Groups of kGroup blocks (approximate_hull says why).
constexpr int kGroup = 8;
// Doubles per AVX2 step (block_maxima_avx2, open_in_avx2, the pca_frame loops).
constexpr int kAvx2Lanes = 4;
static_assert(kBlock % kAvx2Lanes == 0, "a block pads to whole AVX2 steps");
static_assert(kDirections % kAvx2Lanes == 0, "the directions are whole AVX2 steps");

// approximate_hull's kDirections unit directions (angle 2 pi k / kDirections), column-major: all
// cosines, then all sines.
const Eigen::Matrix<double, kDirections, 2>& hull_directions() {
  static const Eigen::Matrix<double, kDirections, 2> dirs = [] {
    Eigen::Matrix<double, kDirections, 2> d;
    for (int k = 0; k < kDirections; ++k) {
      const double a = 2.0 * kPi * k / kDirections;
      d(k, 0) = std::cos(a);
      d(k, 1) = std::sin(a);
    }
    return d;
  }();
  return dirs;
}

// Lower bounds of every direction's maximum over q, from every fourth block's first point: any
// point's projection is a valid lower bound (the result does not depend on which), and fewer of
// them cost less than the few more blocks a slightly lower bound leaves open (speed, callgrind).
void lower_bounds(const Eigen::Matrix2Xd& q, const Eigen::Matrix<double, kDirections, 2>& dirs,
                  DirectionValues& lower) {
  constexpr Eigen::Index kLowerStride = 4 * kBlock;
  auto project = [&](int k, Eigen::Index i) { return dirs(k, 0) * q(0, i) + dirs(k, 1) * q(1, i); };
  lower.fill(-std::numeric_limits<double>::infinity());
  for (Eigen::Index b0 = 0; b0 < q.cols(); b0 += kLowerStride)
    for (int k = 0; k < kDirections; ++k)
      lower[static_cast<std::size_t>(k)] =
          std::max(lower[static_cast<std::size_t>(k)], project(k, b0));
}

// The margin of open_in's bound: far above the rounding error of d . p over the box [lo, hi].
double box_margin(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  return 1e-9 * (std::max(std::abs(lo.x()), std::abs(hi.x())) +
                 std::max(std::abs(lo.y()), std::abs(hi.y())) + 1.0);
}

// The directions (dx, dy: cosines, sines) whose maximum the box [lo, hi] may reach, as a bit
// mask: its corner ahead (per axis the larger product: the same rounding as a point's, so no
// point's projection exceeds it) plus the margin not below the reach (a point's projection too:
// a point below it cannot replace it, and one equal to it comes later; NaN: open). Only the
// direction pairs with a bit in `among` are tested; the caller knows the others are closed. Two
// directions per SSE2 step (the same products and sums as one at a time; SSE2 is part of every
// x86-64). `reach`: 16-byte aligned.
std::uint64_t open_in(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, std::uint64_t among,
                      const double* dx, const double* dy, const DirectionValues& reach) {
  const double margin = box_margin(lo, hi);
#if defined(__SSE2__)
  const __m128d lx = _mm_set1_pd(lo.x()), hx = _mm_set1_pd(hi.x()), ly = _mm_set1_pd(lo.y()),
                hy = _mm_set1_pd(hi.y()), mg = _mm_set1_pd(margin);
  auto pair_open = [&](int k) {
    const __m128d cx = _mm_loadu_pd(dx + k), cy = _mm_loadu_pd(dy + k);
    // std::max(a, b) is maxpd(b, a) (NaN or equal operands give a).
    const __m128d bound = _mm_add_pd(_mm_add_pd(_mm_max_pd(_mm_mul_pd(cx, hx), _mm_mul_pd(cx, lx)),
                                                _mm_max_pd(_mm_mul_pd(cy, hy), _mm_mul_pd(cy, ly))),
                                     mg);
    return static_cast<std::uint64_t>(
               _mm_movemask_pd(_mm_cmpnlt_pd(bound, _mm_load_pd(reach.data() + k))))
           << k;
  };
#else
  auto pair_open = [&](int k) {
    std::uint64_t m = 0;
    for (int kk = k; kk < k + 2; ++kk) {
      const double bound = std::max(dx[kk] * lo.x(), dx[kk] * hi.x()) +
                           std::max(dy[kk] * lo.y(), dy[kk] * hi.y()) + margin;
      if (!(bound < reach[static_cast<std::size_t>(kk)])) m |= std::uint64_t{1} << kk;
    }
    return m;
  };
#endif
  constexpr std::uint64_t kEven = 0x5555555555555555ull;
  std::uint64_t pairs = (among | (among >> 1)) & kEven;  // each pair's first direction
  std::uint64_t open = 0;
  if (pairs == kEven) {
    for (int k = 0; k < kDirections; k += 2) open |= pair_open(k);
  } else {
    for (; pairs != 0; pairs &= pairs - 1) open |= pair_open(ctz64(pairs));
  }
  return open;
}

#if TASC_AVX2_DISPATCH
// open_in four directions per AVX2 step: the same bound per direction (the same products, maxima
// and sums), so each direction it tests has the same bit. The mask may hold more directions
// outside `among` (a quad's others, as a pair's other already is): an open direction only makes a
// block's maxima searched there, which finds the same first maximising points (the true maximum's
// blocks are open in every case; speed: half the steps, callgrind).
TASC_AVX2 std::uint64_t quad_open(int k, __m256d lx, __m256d hx, __m256d ly, __m256d hy, __m256d mg,
                                  const double* dx, const double* dy,
                                  const DirectionValues& reach) {
  const __m256d cx = _mm256_loadu_pd(dx + k), cy = _mm256_loadu_pd(dy + k);
  // std::max(a, b) is maxpd(b, a), as in open_in.
  const __m256d bound =
      _mm256_add_pd(_mm256_add_pd(_mm256_max_pd(_mm256_mul_pd(cx, hx), _mm256_mul_pd(cx, lx)),
                                  _mm256_max_pd(_mm256_mul_pd(cy, hy), _mm256_mul_pd(cy, ly))),
                    mg);
  return static_cast<std::uint64_t>(_mm256_movemask_pd(
             _mm256_cmp_pd(bound, _mm256_loadu_pd(reach.data() + k), _CMP_NLT_UQ)))
         << k;
}
TASC_AVX2 std::uint64_t open_in_avx2(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                                     std::uint64_t among, const double* dx, const double* dy,
                                     const DirectionValues& reach) {
  const __m256d lx = _mm256_set1_pd(lo.x()), hx = _mm256_set1_pd(hi.x()),
                ly = _mm256_set1_pd(lo.y()), hy = _mm256_set1_pd(hi.y()),
                mg = _mm256_set1_pd(box_margin(lo, hi));
  constexpr std::uint64_t kFirstOfFour = 0x1111111111111111ull;
  std::uint64_t quads = (among | (among >> 1) | (among >> 2) | (among >> 3)) & kFirstOfFour;
  std::uint64_t open = 0;
  if (quads == kFirstOfFour) {
    for (int k = 0; k < kDirections; k += kAvx2Lanes)
      open |= quad_open(k, lx, hx, ly, hy, mg, dx, dy, reach);
  } else {
    for (; quads != 0; quads &= quads - 1)
      open |= quad_open(ctz64(quads), lx, hx, ly, hy, mg, dx, dy, reach);
  }
  return open;
}
#endif

// One group's blocks from point g0 on (up to kGroup blocks of kBlock points): each block's box
// [blo, bhi], the group's box [glo, ghi] (their union) and whether a box holds a NaN. Returns the
// number of blocks.
struct GroupBoxes {
  std::array<Eigen::Vector2d, kGroup> blo, bhi;
  Eigen::Vector2d glo, ghi;
  bool nan_box = false;
};
int group_boxes(const Eigen::Matrix2Xd& q, Eigen::Index g0, GroupBoxes& g) {
  int n_blocks = 0;
  g.nan_box = false;
  for (Eigen::Index b0 = g0; b0 < q.cols() && n_blocks < kGroup; b0 += kBlock, ++n_blocks) {
    const Eigen::Index b1 = std::min<Eigen::Index>(q.cols(), b0 + kBlock);
    const std::size_t bi = static_cast<std::size_t>(n_blocks);
    g.blo[bi] = q.middleCols(b0, b1 - b0).rowwise().minCoeff();
    g.bhi[bi] = q.middleCols(b0, b1 - b0).rowwise().maxCoeff();
    g.nan_box |= g.blo[bi].hasNaN() || g.bhi[bi].hasNaN();
    g.glo = n_blocks == 0 ? g.blo[0] : Eigen::Vector2d(g.glo.cwiseMin(g.blo[bi]));
    g.ghi = n_blocks == 0 ? g.bhi[0] : Eigen::Vector2d(g.ghi.cwiseMax(g.bhi[bi]));
  }
  return n_blocks;
}

// The block of nb points from b0 on, in its open directions: the block's coordinates apart (x
// and y each contiguous, padded to an even count with its last point, which changes no maximum);
// each open direction's maximum over the block, two points at a time (the same products and sums
// as lower_bounds' projections; a NaN projection never wins), then, only where it beats the best
// so far, the block's first point that attains it (into best, reach, arg): the same first
// maximising point as testing the points one by one.
void block_maxima(const Eigen::Matrix2Xd& q, Eigen::Index b0, int nb, std::uint64_t open,
                  const double* dx, const double* dy, DirectionValues& best, DirectionValues& reach,
                  std::array<Eigen::Index, kDirections>& arg) {
  alignas(16) double bx[kBlock], by[kBlock];
  for (int j = 0; j < nb; ++j) bx[j] = q(0, b0 + j), by[j] = q(1, b0 + j);
  const int padded = nb + nb % 2;
  if (padded != nb) bx[nb] = bx[nb - 1], by[nb] = by[nb - 1];
  for (std::uint64_t rest = open; rest != 0; rest &= rest - 1) {
    const int k = ctz64(rest);
    const std::size_t kk = static_cast<std::size_t>(k);
    int j = 0;
#if defined(__SSE2__)
    const __m128d cx = _mm_set1_pd(dx[k]), cy = _mm_set1_pd(dy[k]);
    auto projections = [&](int at) {
      return _mm_add_pd(_mm_mul_pd(cx, _mm_load_pd(bx + at)), _mm_mul_pd(cy, _mm_load_pd(by + at)));
    };
    __m128d mm = _mm_set1_pd(-std::numeric_limits<double>::infinity());
    for (int at = 0; at < padded; at += 2) mm = _mm_max_pd(projections(at), mm);
    const double m = std::max(_mm_cvtsd_f64(mm), _mm_cvtsd_f64(_mm_unpackhi_pd(mm, mm)));
    if (!(m > best[kk])) continue;
    const __m128d target = _mm_set1_pd(m);
    for (;; j += 2) {
      const int eq = _mm_movemask_pd(_mm_cmpeq_pd(projections(j), target));
      if (eq != 0) {
        j += (eq & 1) ? 0 : 1;
        break;
      }
    }
#else
    double m = -std::numeric_limits<double>::infinity();
    for (int at = 0; at < nb; ++at) m = std::max(m, dx[k] * bx[at] + dy[k] * by[at]);
    if (!(m > best[kk])) continue;
    while (!(dx[k] * bx[j] + dy[k] * by[j] == m)) ++j;
#endif
    best[kk] = m;
    reach[kk] = std::max(reach[kk], m);
    arg[kk] = b0 + j;
  }
}

#if TASC_AVX2_DISPATCH
// block_maxima four points per AVX2 step (padded to a multiple of 4 with the block's last point):
// the same product and sum per point, a NaN projection never wins (maxpd keeps its second operand
// then), and the first point equal to the maximum is the same point. The maximum's value can
// differ from the SSE2 order's only in the sign of a zero, which no comparison here sees (speed:
// half the steps of the per-direction search, callgrind).
TASC_AVX2 __m256d block_projections(__m256d cx, __m256d cy, const double* bx, const double* by,
                                    int at) {
  return _mm256_add_pd(_mm256_mul_pd(cx, _mm256_load_pd(bx + at)),
                       _mm256_mul_pd(cy, _mm256_load_pd(by + at)));
}
TASC_AVX2 void block_maxima_avx2(const Eigen::Matrix2Xd& q, Eigen::Index b0, int nb,
                                 std::uint64_t open, const double* dx, const double* dy,
                                 DirectionValues& best, DirectionValues& reach,
                                 std::array<Eigen::Index, kDirections>& arg) {
  alignas(32) double bx[kBlock], by[kBlock];
  for (int j = 0; j < nb; ++j) bx[j] = q(0, b0 + j), by[j] = q(1, b0 + j);
  const int padded = (nb + kAvx2Lanes - 1) / kAvx2Lanes * kAvx2Lanes;
  for (int j = nb; j < padded; ++j) bx[j] = bx[nb - 1], by[j] = by[nb - 1];
  for (std::uint64_t rest = open; rest != 0; rest &= rest - 1) {
    const int k = ctz64(rest);
    const std::size_t kk = static_cast<std::size_t>(k);
    const __m256d cx = _mm256_set1_pd(dx[k]), cy = _mm256_set1_pd(dy[k]);
    __m256d mm = _mm256_set1_pd(-std::numeric_limits<double>::infinity());
    for (int at = 0; at < padded; at += kAvx2Lanes)
      mm = _mm256_max_pd(block_projections(cx, cy, bx, by, at), mm);
    const __m128d half = _mm_max_pd(_mm256_castpd256_pd128(mm), _mm256_extractf128_pd(mm, 1));
    const double m = std::max(_mm_cvtsd_f64(half), _mm_cvtsd_f64(_mm_unpackhi_pd(half, half)));
    if (!(m > best[kk])) continue;
    const __m256d target = _mm256_set1_pd(m);
    int j = 0;
    for (;; j += kAvx2Lanes) {
      const int eq = _mm256_movemask_pd(
          _mm256_cmp_pd(block_projections(cx, cy, bx, by, j), target, _CMP_EQ_OQ));
      if (eq != 0) {
        j += ctz64(static_cast<std::uint64_t>(eq));
        break;
      }
    }
    best[kk] = m;
    reach[kk] = std::max(reach[kk], m);
    arg[kk] = b0 + j;
  }
}
#endif

}  // namespace

std::vector<Eigen::Vector2d> approximate_hull(const Eigen::Matrix2Xd& q) {
  std::vector<Eigen::Vector2d> hull;
  if (q.cols() == 0) return hull;
  const Eigen::Matrix<double, kDirections, 2>& dirs = hull_directions();
  const double* dx = dirs.data();  // column-major: all cosines, then all sines
  const double* dy = dirs.data() + kDirections;
  // Support point per direction; the first point wins ties (deterministic).
  DirectionValues best;
  best.fill(-std::numeric_limits<double>::infinity());
  std::array<Eigen::Index, kDirections> arg{};
  // Lower bounds of every direction's maximum come first, from some blocks' first points; then a
  // block whose bounding box cannot reach any of them is skipped whole. The box bound is its
  // corner's projection plus a margin far above the rounding error of d . p (1e-9 of the
  // coordinates' magnitude), so no skipped point attains a maximum, and the first point that does
  // is found among the others in index order as before: the same result as testing every point,
  // in fewer tests (a footprint's interior never reaches its hull; the points of a vertical face
  // all project onto a hull edge, though, and are all tested).
  alignas(16) DirectionValues lower;
  lower_bounds(q, dirs, lower);
  alignas(16) DirectionValues reach = lower;  // max(lower, best)
  // Groups of kGroup blocks: the group's box (the union of its blocks' boxes) first; a block's
  // directions are a subset of its group's (its box inside the group's, its margin not larger, the
  // reach not lower later on), so only the group's open pairs are tested for each block, and a
  // closed group skips its blocks' tests (speed, callgrind).
  GroupBoxes g;
  // Four directions or points per step where the CPU has AVX2 (the same answers, above).
#if TASC_AVX2_DISPATCH
  const bool avx2 = cpu::use_avx2();
  const auto open = [&](const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, std::uint64_t among) {
    return avx2 ? open_in_avx2(lo, hi, among, dx, dy, reach)
                : open_in(lo, hi, among, dx, dy, reach);
  };
#else
  const auto open = [&](const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, std::uint64_t among) {
    return open_in(lo, hi, among, dx, dy, reach);
  };
#endif
  for (Eigen::Index g0 = 0; g0 < q.cols(); g0 += kGroup * kBlock) {
    const int n_blocks = group_boxes(q, g0, g);
    // A NaN in a block's box opens its directions (in the block's own test); the union could
    // drop it, so such a group is tested block by block.
    const std::uint64_t group_open =
        g.nan_box ? ~std::uint64_t{0} : open(g.glo, g.ghi, ~std::uint64_t{0});
    if (group_open == 0) continue;
    for (int bi = 0; bi < n_blocks; ++bi) {
      const Eigen::Index b0 = g0 + bi * kBlock;
      const int nb = static_cast<int>(std::min<Eigen::Index>(q.cols(), b0 + kBlock) - b0);
      std::uint64_t directions = open(g.blo[static_cast<std::size_t>(bi)],
                                      g.bhi[static_cast<std::size_t>(bi)], group_open);
      if (directions == 0) continue;
      // A block open in many directions is searched in all of them, as before the masks (the
      // same answer also where a NaN point made its box leave out some of its points).
      constexpr int kManyOpen = kDirections / 4;
      if (popcount64(directions) > kManyOpen) directions = ~std::uint64_t{0};
#if TASC_AVX2_DISPATCH
      if (avx2) {
        block_maxima_avx2(q, b0, nb, directions, dx, dy, best, reach, arg);
        continue;
      }
#endif
      block_maxima(q, b0, nb, directions, dx, dy, best, reach, arg);
    }
  }
  // Support points of increasing direction angle run counter-clockwise around the hull.
  for (int k = 0; k < kDirections; ++k) {
    const Eigen::Index i = arg[static_cast<std::size_t>(k)];
    if (!hull.empty() && (hull.back() - Eigen::Vector2d(q.col(i))).squaredNorm() == 0.0) continue;
    hull.emplace_back(q.col(i));
  }
  while (hull.size() > 1 && (hull.back() - hull.front()).squaredNorm() == 0.0) hull.pop_back();
  return hull;
}

namespace {

// mirror_residual_sums' loop, `twice` holding the radius twice over so that (j - k) mod
// kMirrorSamples = j - k + kMirrorSamples indexes it without a modulo. kBlock sums at a time stay
// in registers or the stack frame over the k loop (the loop over them vectorises; TASC_AVX2_BODY:
// with AVX2 4 doubles per step instead of 2, the same operations per lane; speed: it was a load and
// a store of each sum per term, 3.5 instructions per term, callgrind).
TASC_AVX2_BODY void reflection_sums_body(const double* radius, const double* twice, double* sum) {
  constexpr int kBlock = 24;
  static_assert(kMirrorSamples % kBlock == 0, "whole blocks of sums");
  for (int j0 = 0; j0 < kMirrorSamples; j0 += kBlock) {
    double acc[kBlock] = {};
    for (int k = 0; k < kMirrorSamples; ++k) {
      const double r = radius[k];
      const double* reflected =
          twice + (kMirrorSamples - k + j0);  // [t]: twice[j0 + t - k + kMirrorSamples]
      for (int t = 0; t < kBlock; ++t) acc[t] += std::abs(r - reflected[t]);
    }
    std::copy_n(acc, kBlock, sum + j0);
  }
}
TASC_AVX2 void reflection_sums_avx2(const double* radius, const double* twice, double* sum) {
  reflection_sums_body(radius, twice, sum);
}
void reflection_sums_baseline(const double* radius, const double* twice, double* sum) {
  reflection_sums_body(radius, twice, sum);
}

}  // namespace

void mirror_residual_sums(const double* radius, double* sum) {
  std::array<double, 2 * kMirrorSamples> twice;
  std::copy_n(radius, kMirrorSamples, twice.data());
  std::copy_n(radius, kMirrorSamples, twice.data() + kMirrorSamples);
  if (cpu::use_avx2())
    reflection_sums_avx2(radius, twice.data(), sum);
  else
    reflection_sums_baseline(radius, twice.data(), sum);
}

namespace {

// Footprints with a larger residual asymmetry (mean |r(a) - r(2 theta - a)| / mean r) have no
// mirror axis and use PCA. Measured on the synthetic library objects (top view, noise): <= 0.033.
constexpr double kMaxMirrorAsymmetry = 0.05;

// Mirror-symmetry axis of a footprint: the 2-D points' convex hull, its radius function r(alpha)
// about the hull's area centroid sampled every degree, and the reflection (alpha -> 2 theta -
// alpha) that best preserves it, theta in half-degree steps. Returns the axis direction and the
// residual asymmetry, mean |r(alpha) - r(2 theta - alpha)| / mean r (0 = perfectly symmetric).
struct MirrorAxis {
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();
  double asymmetry = std::numeric_limits<double>::infinity();
};
MirrorAxis mirror_axis(const std::vector<Eigen::Vector2d>& hull) {
  MirrorAxis out;
  const std::size_t m = hull.size();
  if (m < 3) return out;
  // Area centroid (shoelace).
  double a2 = 0.0, cx = 0.0, cy = 0.0;
  for (std::size_t k = 0; k < m; ++k) {
    const Eigen::Vector2d& p = hull[k];
    const Eigen::Vector2d& r = hull[(k + 1) % m];
    const double c = p.x() * r.y() - r.x() * p.y();
    a2 += c;
    cx += (p.x() + r.x()) * c;
    cy += (p.y() + r.y()) * c;
  }
  if (!(std::abs(a2) > 1e-12)) return out;
  const Eigen::Vector2d centroid(cx / (3.0 * a2), cy / (3.0 * a2));
  // r(alpha): the ray from the centroid (inside the convex hull) leaves it through exactly one
  // edge. Vertex angles about the centroid are monotonic along the hull, so one walk around it
  // finds each sample direction's edge.
  constexpr int kN = kMirrorSamples;
  std::vector<double> vertex_angle(m);
  for (std::size_t k = 0; k < m; ++k)
    vertex_angle[k] = std::atan2(hull[k].y() - centroid.y(), hull[k].x() - centroid.x());
  std::array<double, kN> radius{};
  double radius_sum = 0.0;
  for (std::size_t e = 0; e < m; ++e) {
    const Eigen::Vector2d& a = hull[e];
    const Eigen::Vector2d& b = hull[(e + 1) % m];
    double a0 = vertex_angle[e], a1 = vertex_angle[(e + 1) % m];
    if (a1 < a0) std::swap(a0, a1);
    const bool wraps = a1 - a0 > kPi;  // the edge crosses the +-pi cut
    const Eigen::Vector2d ab = b - a, ca = a - centroid;
    for (int k = 0; k < kN; ++k) {
      double alpha = k * kPi / 180.0;
      if (alpha > kPi) alpha -= 2.0 * kPi;
      const bool in = wraps ? (alpha >= a1 || alpha <= a0) : (alpha >= a0 && alpha <= a1);
      if (!in) continue;
      const Eigen::Vector2d u(std::cos(alpha), std::sin(alpha));
      const double den = u.x() * ab.y() - u.y() * ab.x();
      if (std::abs(den) < 1e-15) continue;
      radius[static_cast<std::size_t>(k)] =
          std::max(radius[static_cast<std::size_t>(k)], (ca.x() * ab.y() - ca.y() * ab.x()) / den);
    }
  }
  for (double r : radius) radius_sum += r;
  if (!(radius_sum > 0.0)) return out;
  // Reflection about the axis at theta = j / 2 degrees maps direction k to (j - k) mod 360.
  std::array<double, kN> sum;
  mirror_residual_sums(radius.data(), sum.data());
  double best = std::numeric_limits<double>::infinity();
  int best_j = 0;
  for (int j = 0; j < kN; ++j) {
    const double s = sum[static_cast<std::size_t>(j)];
    if (s < best) {
      best = s;
      best_j = j;
    }
  }
  const double theta = 0.5 * best_j * kPi / 180.0;
  out.direction = Eigen::Vector2d(std::cos(theta), std::sin(theta));
  out.asymmetry = best / radius_sum;
  return out;
}

}  // namespace

namespace {

// Algebraic (Kasa) least-squares circle through the points: |p|^2 = 2 c . p + k, k = r^2 - |c|^2.
bool fit_circle(const std::vector<Eigen::Vector2d>& pts, Eigen::Vector2d& centre, double& r_m) {
  const Eigen::Index m = static_cast<Eigen::Index>(pts.size());
  if (m < 3) return false;
  Eigen::MatrixX3d a(m, 3);
  Eigen::VectorXd b(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const Eigen::Vector2d& p = pts[static_cast<std::size_t>(i)];
    a.row(i) << 2.0 * p.x(), 2.0 * p.y(), 1.0;
    b(i) = p.squaredNorm();
  }
  const Eigen::Vector3d sol = a.colPivHouseholderQr().solve(b);
  centre = sol.head<2>();
  const double r2 = sol(2) + centre.squaredNorm();
  if (!(r2 > 0.0) || !std::isfinite(r2)) return false;
  r_m = std::sqrt(r2);
  return true;
}

}  // namespace

FootprintCircle footprint_circle(const std::vector<Eigen::Vector2d>& hull, bool drop_outside) {
  FootprintCircle out;
  if (!fit_circle(hull, out.centre, out.radius_m)) return out;
  // The visible footprint of a solid of revolution lies inside its widest circle and reaches it
  // along the seen arc; hull vertices well inside the fit (a bottle's neck behind its body's
  // chord) are not on the circle: the arc is the vertices not inside the current fit by more
  // than kMaxCircleResidual of its radius, fitted again until it no longer changes (at most
  // kMaxCircleRefits times).
  constexpr int kMaxCircleRefits = 8;
  std::vector<Eigen::Vector2d> arc = hull, next;
  for (int pass = 0; pass < kMaxCircleRefits; ++pass) {
    next.clear();
    for (const Eigen::Vector2d& p : hull) {
      const double e = (p - out.centre).norm() - out.radius_m;
      if (e >= -kMaxCircleResidual * out.radius_m &&
          (!drop_outside || e <= kMaxCircleResidual * out.radius_m))
        next.push_back(p);
    }
    if (next.size() < 5) return FootprintCircle{};
    if (next == arc) break;
    arc.swap(next);
    if (!fit_circle(arc, out.centre, out.radius_m)) return FootprintCircle{};
  }
  double sum2 = 0.0;
  std::vector<double> angle(arc.size());
  for (std::size_t i = 0; i < arc.size(); ++i) {
    const Eigen::Vector2d d = arc[i] - out.centre;
    const double e = d.norm() - out.radius_m;
    sum2 += e * e;
    angle[i] = std::atan2(d.y(), d.x());
  }
  out.relative_residual = std::sqrt(sum2 / static_cast<double>(arc.size())) / out.radius_m;
  std::sort(angle.begin(), angle.end());
  double largest = 0.0, second = 0.0;
  for (std::size_t i = 0; i < angle.size(); ++i) {
    const double gap =
        i + 1 < angle.size() ? angle[i + 1] - angle[i] : angle.front() + 2.0 * kPi - angle.back();
    if (gap > largest) {
      second = largest;
      largest = gap;
    } else if (gap > second) {
      second = gap;
    }
  }
  out.coverage_rad = 2.0 * kPi - largest;
  out.second_gap_rad = second;
  return out;
}

bool FootprintCircle::round() const {
  return relative_residual <= kMaxCircleResidual && second_gap_rad <= kMaxArcGapRad &&
         coverage_rad >= kMinArcCoverageRad;
}

bool FootprintCircle::circular() const {
  return relative_residual <= kMaxCircleResidual && second_gap_rad <= kMaxCircularGapRad;
}

bool wall_arc(const FootprintCircle& circle, const Eigen::Matrix2Xd& footprint_points,
              double height_span_m) {
  if (!(circle.relative_residual <= kMaxCircleResidual) || circle.second_gap_rad > kMaxArcGapRad ||
      circle.coverage_rad < kMinWallArcRad || !(height_span_m >= circle.radius_m) ||
      footprint_points.cols() == 0)
    return false;
  Eigen::Index on_wall = 0;
  for (Eigen::Index i = 0; i < footprint_points.cols(); ++i)
    if ((footprint_points.col(i) - circle.centre).norm() >= (1.0 - kMaxWallBand) * circle.radius_m)
      ++on_wall;
  return static_cast<double>(on_wall) >=
         kMinWallShare * static_cast<double>(footprint_points.cols());
}

namespace {
// dense_extent on the points' projections s[0 .. n) on the axis. `exact_ends`: lo and hi are the
// minimum and the maximum of those projections (std::min and std::max over them in order, as
// pca_frame takes them); when no slice is dropped they stay as they are without the pass that
// takes the extent of the points kept (speed: that pass would find the same two values, the same
// comparisons over the same values in the same order).
void dense_extent_of(const double* s, std::size_t n, bool exact_ends, double& lo, double& hi) {
  const int bins = static_cast<int>(std::ceil((hi - lo) / kExtentBinM));
  if (bins < kMinExtentBins) return;
  // Slices counted from either end (from_lo[j]: the j-th from lo), so that neither end has a
  // partial slice; the median slice is taken over those from lo.
  std::vector<int> from_lo(static_cast<std::size_t>(bins), 0),
      from_hi(static_cast<std::size_t>(bins), 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = s[i];
    ++from_lo[static_cast<std::size_t>(
        std::clamp(static_cast<int>((x - lo) / kExtentBinM), 0, bins - 1))];
    ++from_hi[static_cast<std::size_t>(
        std::clamp(static_cast<int>((hi - x) / kExtentBinM), 0, bins - 1))];
  }
  std::vector<int> sorted = from_lo;
  std::nth_element(sorted.begin(), sorted.begin() + bins / 2, sorted.end());
  const double floor_count = kMinEndDensityShare * sorted[static_cast<std::size_t>(bins / 2)];
  int cut_lo = 0, cut_hi = 0;
  while (cut_lo + cut_hi < bins - 1 && from_lo[static_cast<std::size_t>(cut_lo)] < floor_count)
    ++cut_lo;
  while (cut_lo + cut_hi < bins - 1 && from_hi[static_cast<std::size_t>(cut_hi)] < floor_count)
    ++cut_hi;
  if (exact_ends && cut_lo == 0 && cut_hi == 0) return;
  const double new_lo = lo + cut_lo * kExtentBinM, new_hi = hi - cut_hi * kExtentBinM;
  double a = std::numeric_limits<double>::infinity(), b = -a;
  for (std::size_t i = 0; i < n; ++i)
    if (s[i] >= new_lo && s[i] <= new_hi) a = std::min(a, s[i]), b = std::max(b, s[i]);
  if (a <= b) lo = a, hi = b;
}
}  // namespace

void dense_extent(const Eigen::Matrix3Xd& points_world, const Eigen::Vector3d& axis, double& lo,
                  double& hi) {
  const std::size_t n = static_cast<std::size_t>(points_world.cols());
  const std::unique_ptr<double[]> s(new double[n]);  // every entry written next (speed: not zeroed)
  for (Eigen::Index i = 0; i < points_world.cols(); ++i)
    s[static_cast<std::size_t>(i)] = axis.dot(points_world.col(i));
  dense_extent_of(s.get(), n, false, lo, hi);
}

namespace {
#if TASC_AVX2_DISPATCH
// Points per AVX2 step: kAvx2Lanes doubles, as an index.
constexpr Eigen::Index kPointLanes = kAvx2Lanes;
// Four points' 12 coordinates from p (x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3) as x, y and z lanes
// (each blended into the lanes in another order, then put in point order).
TASC_AVX2 void point_lanes(const double* p, __m256d& x, __m256d& y, __m256d& z) {
  const __m256d r0 = _mm256_loadu_pd(p), r1 = _mm256_loadu_pd(p + 4), r2 = _mm256_loadu_pd(p + 8);
  x = _mm256_permute4x64_pd(_mm256_blend_pd(_mm256_blend_pd(r0, r1, 0x4), r2, 0x2),
                            0x6C);  // (x0 x3 x2 x1) -> (x0 x1 x2 x3)
  y = _mm256_permute4x64_pd(_mm256_blend_pd(_mm256_blend_pd(r0, r1, 0x9), r2, 0x4),
                            0xB1);  // (y1 y0 y3 y2) -> (y0 y1 y2 y3)
  z = _mm256_permute4x64_pd(_mm256_blend_pd(_mm256_blend_pd(r0, r1, 0x2), r2, 0x9),
                            0xC6);  // (z2 z1 z0 z3) -> (z0 z1 z2 z3)
}
// Eigen's dot product of a 3-vector (a: its broadcast components) with each lane's point,
// ((a0 x + a1 y) + a2 z).
TASC_AVX2 __m256d dot_lanes(const __m256d* a, __m256d x, __m256d y, __m256d z) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a[0], x), _mm256_mul_pd(a[1], y)),
                       _mm256_mul_pd(a[2], z));
}
// pca_frame's in-plane coordinates (e1 . p, e2 . p) of the points (x, y, z per column, n of
// them) into q (2 x n), 4 points per AVX2 step: the same dot products. Returns the number of
// points done (whole steps; speed, callgrind).
TASC_AVX2 Eigen::Index plane_coordinates_avx2(const double* p, Eigen::Index n,
                                              const Eigen::Vector3d& e1, const Eigen::Vector3d& e2,
                                              double* q) {
  const __m256d a1[3] = {_mm256_set1_pd(e1.x()), _mm256_set1_pd(e1.y()), _mm256_set1_pd(e1.z())};
  const __m256d a2[3] = {_mm256_set1_pd(e2.x()), _mm256_set1_pd(e2.y()), _mm256_set1_pd(e2.z())};
  Eigen::Index i = 0;
  for (; i + kPointLanes <= n; i += kPointLanes) {
    __m256d x, y, z;
    point_lanes(p + 3 * i, x, y, z);
    const __m256d s1 = dot_lanes(a1, x, y, z), s2 = dot_lanes(a2, x, y, z);
    // (s1_0 s2_0 s1_1 s2_1 | s1_2 s2_2 s1_3 s2_3): the columns of q in order.
    const __m256d lo = _mm256_unpacklo_pd(s1, s2), hi = _mm256_unpackhi_pd(s1, s2);
    _mm256_storeu_pd(q + 2 * i, _mm256_permute2f128_pd(lo, hi, 0x20));
    _mm256_storeu_pd(q + 2 * i + 4, _mm256_permute2f128_pd(lo, hi, 0x31));
  }
  return i;
}
// pca_frame's projections of the points (x, y, z per column, n of them) on the three axes (the
// columns of `axes`), 4 points per AVX2 step: the same dot product per point as Eigen's for a
// column of the axes, ((a0 x + a1 y) + a2 z); those on axes 0 and 1 into along[k n + i]; lo and hi
// (from +-infinity) the least and greatest per axis over the points done, the same values as
// std::min and std::max in point order (a NaN projection never taken, as by std::min(lo, s): the
// operands' order. No caller passes a NaN point: build_object's are of valid pixels, a finite
// depth back-projected; with one the in-plane axes are NaN but the up axis's extent is that of
// the other points, which test_speed_helpers.cpp checks on both paths). Only the sign of a zero
// end can differ (of +0 and -0 the lanes keep each lane's first), and only when the other end is
// not zero (all projections zero: lane 0's first is point 0's, the end in order), where nothing
// sees it: the extent hi - lo, the centre's lo + hi, dense_extent_of's differences and every
// comparison give the same bits. Returns the number of points done (whole steps; speed, callgrind).
TASC_AVX2 Eigen::Index axis_projections_avx2(const double* p, Eigen::Index n,
                                             const Eigen::Matrix3d& axes, double* along, double* lo,
                                             double* hi) {
  __m256d a[3][3], l[3], h[3];
  for (int k = 0; k < 3; ++k) {
    for (int e = 0; e < 3; ++e) a[k][e] = _mm256_set1_pd(axes(e, k));
    l[k] = _mm256_set1_pd(std::numeric_limits<double>::infinity());
    h[k] = _mm256_set1_pd(-std::numeric_limits<double>::infinity());
  }
  Eigen::Index i = 0;
  for (; i + kPointLanes <= n; i += kPointLanes) {
    __m256d x, y, z;
    point_lanes(p + 3 * i, x, y, z);
    for (int k = 0; k < 3; ++k) {
      const __m256d s = dot_lanes(a[k], x, y, z);
      if (k < 2) _mm256_storeu_pd(along + k * n + i, s);
      l[k] = _mm256_min_pd(s, l[k]);  // std::min(lo, s): s < lo ? s : lo
      h[k] = _mm256_max_pd(s, h[k]);  // std::max(hi, s): hi < s ? s : hi
    }
  }
  for (int k = 0; k < 3; ++k) {
    alignas(32) double ll[kPointLanes], hh[kPointLanes];
    _mm256_store_pd(ll, l[k]), _mm256_store_pd(hh, h[k]);
    for (Eigen::Index j = 0; j < kPointLanes; ++j)
      lo[k] = std::min(lo[k], ll[j]), hi[k] = std::max(hi[k], hh[j]);
  }
  return i;
}
#endif
}  // namespace

ObjectFrame pca_frame(const Eigen::Matrix3Xd& points_world, const Eigen::Vector3d& up_world,
                      std::optional<double> table_height_m, std::optional<double> load_base_m) {
  ObjectFrame f;
  const Eigen::Vector3d z = up_world.normalized();
  // Any in-plane basis (e1, e2) to express the 2-D problem in.
  const Eigen::Vector3d seed =
      std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = (seed - seed.dot(z) * z).normalized();
  const Eigen::Vector3d e2 = z.cross(e1);
  const Eigen::Index n = points_world.cols();
  Eigen::Matrix2Xd q(2, n);
  Eigen::Index in_plane = 0;  // points done in AVX2 steps
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) in_plane = plane_coordinates_avx2(points_world.data(), n, e1, e2, q.data());
#endif
  for (Eigen::Index i = in_plane; i < n; ++i)
    q.col(i) << e1.dot(points_world.col(i)), e2.dot(points_world.col(i));
  const Eigen::Vector2d mean = q.rowwise().mean();
  const Eigen::Matrix2Xd c = q.colwise() - mean;
  const Eigen::Matrix2d cov = c * c.transpose() / static_cast<double>(std::max<Eigen::Index>(n, 1));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  Eigen::Vector2d major = es.eigenvectors().col(1);  // largest eigenvalue last
  const std::vector<Eigen::Vector2d> hull = approximate_hull(q);
  const MirrorAxis mirror = mirror_axis(hull);
  if (mirror.asymmetry <= kMaxMirrorAsymmetry) {
    // The box is aligned with the mirror axis; axis 0 is the longer of its two sides.
    const Eigen::Vector2d d = mirror.direction, p(-d.y(), d.x());
    double lo_d = std::numeric_limits<double>::infinity(), hi_d = -lo_d, lo_p = lo_d, hi_p = -lo_d;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double sd = d.dot(q.col(i)), sp = p.dot(q.col(i));
      lo_d = std::min(lo_d, sd);
      hi_d = std::max(hi_d, sd);
      lo_p = std::min(lo_p, sp);
      hi_p = std::max(hi_p, sp);
    }
    major = hi_d - lo_d >= hi_p - lo_p ? d : p;
  }
  Eigen::Vector3d a0 = canonical_sign((major.x() * e1 + major.y() * e2).normalized());
  const Eigen::Vector3d a1 = z.cross(a0);
  f.axes.col(0) = a0;
  f.axes.col(1) = a1;
  f.axes.col(2) = z;
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    hi[k] = -lo[k];
  }
  // The in-plane projections are kept for dense_extent (speed: computed once; the same dot
  // products, Eigen's ((a0 b0 + a1 b1) + a2 b2) for a column of the axes as for a copy of it).
  const std::unique_ptr<double[]> along(new double[2 * static_cast<std::size_t>(n)]);
  Eigen::Index done = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2())
    done = axis_projections_avx2(points_world.data(), n, f.axes, along.get(), lo, hi);
#endif
  for (Eigen::Index i = done; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const double s = f.axes.col(k).dot(points_world.col(i));
      if (k < 2) along[static_cast<std::size_t>(k * n + i)] = s;
      lo[k] = std::min(lo[k], s);
      hi[k] = std::max(hi[k], s);
    }
  for (int k = 0; k < 2; ++k)
    dense_extent_of(along.get() + static_cast<std::size_t>(k * n), static_cast<std::size_t>(n),
                    true, lo[k], hi[k]);
  const double points_lo_up = lo[2], points_hi_up = hi[2];
  if (table_height_m && *table_height_m < hi[2]) lo[2] = *table_height_m;  // resting on the table
  if (load_base_m && *load_base_m > hi[2]) hi[2] = *load_base_m;  // its top hidden under its load
  // A round footprint (a solid of revolution: can, bottle, cup, bowl, plate): its box is the
  // widest circle's, of which an oblique view shows only the near half when the top does not
  // cover it (a bottle's body under its shoulder, a can under another one).
  const FootprintCircle circle = footprint_circle(hull);
  if (circle.round() || wall_arc(circle, q, points_hi_up - points_lo_up)) {
    const Eigen::Vector3d circle_centre = circle.centre.x() * e1 + circle.centre.y() * e2;
    for (int k = 0; k < 2; ++k) {
      const double ck = f.axes.col(k).dot(circle_centre);
      lo[k] = ck - circle.radius_m;
      hi[k] = ck + circle.radius_m;
    }
  }
  for (int k = 0; k < 3; ++k) f.extents(k) = hi[k] - lo[k];
  f.centre = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) f.centre += 0.5 * (lo[k] + hi[k]) * f.axes.col(k);
  return f;
}

std::vector<std::optional<GroundedObject>> objects_loads_first(
    const std::vector<PixelCluster>& clusters,
    const std::function<std::optional<GroundedObject>(std::size_t, std::optional<double>)>& make) {
  const std::size_t n = clusters.size();
  std::vector<std::vector<std::size_t>> loads(n);  // clusters standing on each
  for (std::size_t k = 0; k < n; ++k) {
    const int s = clusters[k].support;
    if (!clusters[k].pixels.empty() && s >= 0 && s < static_cast<int>(n) &&
        static_cast<std::size_t>(s) != k)
      loads[static_cast<std::size_t>(s)].push_back(k);
  }
  std::vector<std::optional<GroundedObject>> out(n);
  std::vector<std::uint8_t> visited(n, 0);
  // Depth-first: a cluster's loads are made before it (a cycle of support links, which
  // support_heights does not make, is cut where it is first entered).
  const std::function<void(std::size_t)> visit = [&](std::size_t k) {
    if (visited[k]) return;
    visited[k] = 1;
    for (std::size_t l : loads[k]) visit(l);
    if (clusters[k].pixels.empty()) return;
    std::optional<double> load_base;
    for (std::size_t l : loads[k])
      if (out[l])
        load_base = load_base ? std::max(*load_base, clusters[l].base_m) : clusters[l].base_m;
    out[k] = make(k, load_base);
  };
  for (std::size_t k = 0; k < n; ++k) visit(k);
  return out;
}

}  // namespace tasc::perception_detail
