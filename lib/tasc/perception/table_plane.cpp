// Support plane: sequential seeded RANSAC (PCL SACSegmentation) on a strided subset of the
// organized cloud gives up to plane_candidates planes; each is reduced to its largest connected
// full-resolution inlier region and that region's convex hull in the image. The support plane is
// the candidate that the most off-plane points stand on: every point that is not on any candidate
// region is assigned to the candidate right below it (the smallest height in
// [min_height_m, max_object_size_m] above it with its foot inside the candidate's hull), and the
// candidate with the most such points wins. A floor below a table gets the table's legs, not the
// objects (the table is nearer under them); a wall or a box face gets little; the dominant plane
// is not necessarily the support (a carpet filling the view around a low table).
#include <Eigen/Eigenvalues>

#include <pcl/ModelCoefficients.h>
#include <pcl/console/print.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/sample_consensus/sac_model_perpendicular_plane.h>
#include <pcl/sample_consensus/sac_model_plane.h>
#include <pcl/search/kdtree.h>
#include <pcl/search/search.h>
#include <pcl/segmentation/sac_segmentation.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include "tasc/core/cpu_features.hpp"
#if TASC_AVX2_DISPATCH
#include <immintrin.h>
#endif

#include <spdlog/spdlog.h>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "tasc/core/math_constants.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace tasc::perception_detail {

namespace {
// refit_to_region's rounds at most (on each grid). They stop when the region repeats: on the five
// real captures and their 65 transformed frames after 2 to 10 rounds at full resolution (session
// 12; the cap of 3 until then stopped before that in 3 of the 5 captures).
constexpr int kMaxPlaneRefits = 20;
// A plane needs at least this many sampled inliers to be a candidate (of the strided cloud).
constexpr std::size_t kMinSampledInliers = 50;
// RANSAC: probability of drawing at least one all-inlier sample (PCL's default), and the share
// of a first point's neighbours (within plane_sample_radius_m) assumed to lie on its plane.
constexpr double kRansacConfidence = 0.99;
constexpr double kLocalInlierShare = 0.5;
// Eight mask bytes that are all set (1), read as one word: the moments skip them whole.
constexpr std::uint64_t kAllSetWord = 0x0101010101010101ULL;

#if TASC_AVX2_DISPATCH
// The bytes next_differing_avx2 compares per step (one AVX2 register; one bit each in its mask).
constexpr std::size_t kAvx2Bytes = sizeof(__m256i);
static_assert(kAvx2Bytes == std::numeric_limits<std::uint32_t>::digits,
              "next_differing_avx2's mask: one bit per byte compared");
// The first k in [i, end) at which a and b differ, kAvx2Bytes per AVX2 step (`end`: a multiple
// of kAvx2Bytes, which for_each_differing computes once: its scalar loops compare the rest);
// end when they do not.
__attribute__((target("avx2"))) std::size_t next_differing_avx2(const std::uint8_t* a,
                                                                const std::uint8_t* b,
                                                                std::size_t i, std::size_t end) {
  for (std::size_t block = i - i % kAvx2Bytes; block < end; block += kAvx2Bytes) {
    const __m256i va = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(a + block));
    const __m256i vb = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(b + block));
    auto differ = ~static_cast<std::uint32_t>(_mm256_movemask_epi8(_mm256_cmpeq_epi8(va, vb)));
    if (block < i) differ &= ~0u << (i - block);  // (the bytes before i: already reported)
    if (differ != 0) return block + static_cast<std::size_t>(__builtin_ctz(differ));
  }
  return end;
}
#endif

// Calls f(k) for each k in [0, n) with a[k] != b[k], in ascending order, comparing kAvx2Bytes
// (32) at a time with AVX2 (next_differing_avx2), else 8 (two masks or regions of one refit
// differ in a few pixels of ~10^5; speed: the 8-byte scans were ~3 M of table_e's refit,
// callgrind, session 18).
template <class F>
void for_each_differing(const std::uint8_t* a, const std::uint8_t* b, std::size_t n, F&& f) {
  std::size_t i = 0;
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) {
    const std::size_t end = n - n % kAvx2Bytes;  // (whole AVX2 blocks)
    for (i = next_differing_avx2(a, b, 0, end); i < end; i = next_differing_avx2(a, b, i + 1, end))
      f(i);
    i = end;
  }
#endif
  for (; i + 8 <= n; i += 8) {
    std::uint64_t wa, wb;
    std::memcpy(&wa, a + i, sizeof wa);
    std::memcpy(&wb, b + i, sizeof wb);
    if (wa == wb) continue;
    for (std::size_t k = i; k < i + 8; ++k)
      if (a[k] != b[k]) f(k);
  }
  for (; i < n; ++i)
    if (a[i] != b[i]) f(i);
}

// RANSAC's local sampling (PCL's drawIndexSampleRadius) asks for every point within
// plane_sample_radius_m of the first sample point, sorted, and picks two by rank. This search
// returns what PCL's KdTree (FLANN, sorted) returns: the points whose float squared distance,
// summed as FLANN's L2_Simple does ((dx dx + dy dy) + dz dz), is below the float squared radius,
// ordered by (distance, index), from a uniform grid of cells one radius wide (the 27 cells around
// the query hold every such point) instead of a k-d tree built per plane and traversed per draw
// (profile: the tree's search and build were a third of the support plane's time).
// tests/perception/test_plane_count.cpp checks it against PCL's KdTree.
class GridRadiusSearch : public pcl::search::Search<pcl::PointXYZ> {
 public:
  // `radius_m`: the radius the sampler asks for (the cells are at least that wide).
  GridRadiusSearch(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr& cloud, double radius_m)
      : pcl::search::Search<pcl::PointXYZ>("GridRadiusSearch", true) {
    input_ = cloud;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    for (const pcl::PointXYZ& q : *cloud) {
      const Eigen::Vector3d v(q.x, q.y, q.z);
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    if (cloud->empty()) lo = hi = Eigen::Vector3d::Zero();
    origin_ = lo;
    // A hair wider than the radius (every point within it is in the 27 cells around the query),
    // and wide enough for at most kMaxCellsPerAxis^3 cells.
    constexpr double kMaxCellsPerAxis = 128.0;
    cell_m_ = std::max(radius_m * (1.0 + 1e-6), (hi - lo).maxCoeff() / kMaxCellsPerAxis);
    for (int e = 0; e < 3; ++e) n_[e] = static_cast<int>(std::floor((hi(e) - lo(e)) / cell_m_)) + 1;
    // Points by cell (counting sort).
    start_.assign(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2] + 1, 0);
    std::vector<int> cell_of(cloud->size());
    for (std::size_t i = 0; i < cloud->size(); ++i) {
      const pcl::PointXYZ& q = (*cloud)[i];
      cell_of[i] = cell_index(coord(q.x, 0), coord(q.y, 1), coord(q.z, 2));
      ++start_[static_cast<std::size_t>(cell_of[i]) + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    order_.resize(cloud->size());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < cloud->size(); ++i)
      order_[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_of[i])]++)] =
          static_cast<int>(i);
    for (std::vector<float>* a : {&x_, &y_, &z_}) a->reserve(cloud->size());
    for (int i : order_) {
      const pcl::PointXYZ& q = (*cloud)[static_cast<std::size_t>(i)];
      x_.push_back(q.x), y_.push_back(q.y), z_.push_back(q.z);
    }
    found_.resize(cloud->size());
  }
  int radiusSearch(const pcl::PointXYZ& p, double radius, pcl::Indices& k_indices,
                   std::vector<float>& k_sqr_distances, unsigned int max_nn = 0) const override {
    collect(p, radius);
    return emit(max_nn, k_indices, k_sqr_distances);
  }
  // The points within `radius` of p, unordered; returns their number. index_at_rank then gives
  // the point that radiusSearch's list holds at a rank, without sorting the list.
  std::size_t collect(const pcl::PointXYZ& p, double radius) const {
    const float r2 = static_cast<float>(radius * radius);
    const int reach = std::max(1, static_cast<int>(std::ceil(radius / cell_m_)));
    const int c[3] = {coord(p.x, 0), coord(p.y, 1), coord(p.z, 2)};
    int lo[3], hi[3];
    for (int e = 0; e < 3; ++e) {
      lo[e] = std::max(0, c[e] - reach);
      hi[e] = std::min(n_[e] - 1, c[e] + reach);
    }
    // (distance bits << 32) | index: ordered by distance, then index. The cells iz = lo .. hi
    // of one (ix, iy) are one run of the points in cell order (x_, y_, z_), whose distances are
    // computed 4 at a time with SSE2 (the same float operations as flann_distance: (0 + dx dx)
    // is dx dx, then + dy dy, + dz dz); most of the points in the 27 cells are beyond the radius
    // (speed: the per-point branch and push_back, and the gather through order_, were most of
    // RANSAC's sampling, callgrind, session 14; the same keys in the same order).
    std::uint64_t* out = found_.data();
    std::size_t m = 0;
    auto add = [&](float dist, int k) {
      std::uint32_t bits;
      std::memcpy(&bits, &dist, sizeof bits);  // non-negative floats order as their bits
      out[m++] = (static_cast<std::uint64_t>(bits) << 32) |
                 static_cast<std::uint32_t>(order_[static_cast<std::size_t>(k)]);
    };
    const float *xs = x_.data(), *ys = y_.data(), *zs = z_.data();
    for (int ix = lo[0]; ix <= hi[0]; ++ix)
      for (int iy = lo[1]; iy <= hi[1]; ++iy) {
        const int k0 = start_[static_cast<std::size_t>(cell_index(ix, iy, lo[2]))];
        const int k1 = start_[static_cast<std::size_t>(cell_index(ix, iy, hi[2])) + 1];
        int k = k0;
#if defined(__SSE2__)
        const __m128 qx = _mm_set1_ps(p.x), qy = _mm_set1_ps(p.y), qz = _mm_set1_ps(p.z),
                     r2s = _mm_set1_ps(r2);
        for (; k + 4 <= k1; k += 4) {
          const __m128 dx = _mm_sub_ps(qx, _mm_loadu_ps(xs + k)),
                       dy = _mm_sub_ps(qy, _mm_loadu_ps(ys + k)),
                       dz = _mm_sub_ps(qz, _mm_loadu_ps(zs + k));
          const __m128 d =
              _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
          const int within = _mm_movemask_ps(_mm_cmplt_ps(d, r2s));
          if (within == 0) continue;
          alignas(16) float dist[4];
          _mm_store_ps(dist, d);
          for (int j = 0; j < 4; ++j)
            if (within & (1 << j)) add(dist[j], k + j);
        }
#endif
        for (; k < k1; ++k) {
          const float dist = flann_distance(p, pcl::PointXYZ(xs[k], ys[k], zs[k]));
          if (dist < r2) add(dist, k);
        }
      }
    n_found_ = m;
    selected_ = kNoneSelected;
    return m;
  }
  // The index of the point at `rank` (0-based, < collect's count) of the last collect's points
  // in radiusSearch's order (distance, then index: the keys are distinct, so the selection is
  // the sorted list's entry whatever order found_ was left in). After a selection the keys are
  // partitioned about its rank, so the next one selects only on the side that holds its rank
  // (speed: the sampler's second rank selected over every key again; callgrind, session 19).
  int index_at_rank(std::size_t rank) const {
    auto first = found_.begin(), last = found_.begin() + static_cast<std::ptrdiff_t>(n_found_);
    if (selected_ < n_found_) {
      if (rank > selected_) first += static_cast<std::ptrdiff_t>(selected_ + 1);
      if (rank < selected_) last = found_.begin() + static_cast<std::ptrdiff_t>(selected_);
    }
    if (rank != selected_)
      std::nth_element(first, found_.begin() + static_cast<std::ptrdiff_t>(rank), last);
    selected_ = rank;
    return static_cast<int>(found_[rank] & 0xffffffffu);
  }
  // Not used by the sampler: the k nearest, by brute force.
  int nearestKSearch(const pcl::PointXYZ& p, int k, pcl::Indices& k_indices,
                     std::vector<float>& k_sqr_distances) const override {
    for (std::size_t i = 0; i < input_->size(); ++i) {
      const float dist = flann_distance(p, (*input_)[i]);
      std::uint32_t bits;
      std::memcpy(&bits, &dist, sizeof bits);
      found_[i] = (static_cast<std::uint64_t>(bits) << 32) | static_cast<std::uint32_t>(i);
    }
    n_found_ = input_->size();
    selected_ = kNoneSelected;
    return emit(static_cast<unsigned int>(std::max(0, k)), k_indices, k_sqr_distances);
  }

 private:
  // FLANN's L2_Simple<float>: the squared differences summed in x, y, z order.
  static float flann_distance(const pcl::PointXYZ& a, const pcl::PointXYZ& b) {
    float result = 0.0f, diff = a.x - b.x;
    result += diff * diff;
    diff = a.y - b.y;
    result += diff * diff;
    diff = a.z - b.z;
    result += diff * diff;
    return result;
  }
  int coord(float v, int axis) const {
    const int c = floor_to_int((static_cast<double>(v) - origin_(axis)) / cell_m_);
    return std::min(std::max(c, 0), n_[axis] - 1);
  }
  int cell_index(int ix, int iy, int iz) const { return (ix * n_[1] + iy) * n_[2] + iz; }
  int emit(unsigned int max_nn, pcl::Indices& k_indices,
           std::vector<float>& k_sqr_distances) const {
    const auto end = found_.begin() + static_cast<std::ptrdiff_t>(n_found_);
    std::sort(found_.begin(), end);
    const std::size_t n = max_nn > 0 ? std::min<std::size_t>(n_found_, max_nn) : n_found_;
    k_indices.resize(n);
    k_sqr_distances.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      k_indices[k] = static_cast<int>(found_[k] & 0xffffffffu);
      const std::uint32_t bits = static_cast<std::uint32_t>(found_[k] >> 32);
      std::memcpy(&k_sqr_distances[k], &bits, sizeof bits);
    }
    return static_cast<int>(n);
  }
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double cell_m_ = 1.0;
  int n_[3] = {1, 1, 1};
  std::vector<int> start_, order_;  // points by cell: order_[start_[c] .. start_[c + 1])
  std::vector<float> x_, y_,
      z_;  // the points in that order: (x_[k], y_[k], z_[k]) = cloud[order_[k]]
  // The last search's keys: found_[0 .. n_found_) (sized for every point once).
  mutable std::vector<std::uint64_t> found_;
  mutable std::size_t n_found_ = 0;
  // The rank index_at_rank selected last since the last search (kNoneSelected: none).
  static constexpr std::size_t kNoneSelected = std::numeric_limits<std::size_t>::max();
  mutable std::size_t selected_ = kNoneSelected;
};

// PCL's plane models with RANSAC's inner loop, countWithinDistance, over a structure-of-arrays
// copy of the cloud (the compiler vectorizes it: 4 points per SSE instruction) instead of PCL's
// per-point gather through the index list (profile: that loop was half of a capture's grounding
// time). The count is bit-identical to PCL 1.13's countWithinDistanceStandard, which Debian's
// build uses (no SSE4.1): the same float operations in the same order, (c0 x + c2 z) + (c1 y +
// c3) (Eigen's 4-lane dot product: the products summed as lanes 0+2, 1+3, then the two), and the
// same strict comparison with the double threshold (against the smallest float >= it, which is
// equivalent for float distances). Everything else (model fit, refinement, the random draws) is
// PCL's; the local samples' neighbours are taken by rank without sorting (getSamples).
template <class PclModel>
class SoaCountModel : public PclModel {
 public:
  SoaCountModel(const typename PclModel::PointCloudConstPtr& cloud, const pcl::Indices& indices,
                bool random)
      : PclModel(cloud, indices, random) {
    x_.reserve(indices.size());
    y_.reserve(indices.size());
    z_.reserve(indices.size());
    for (pcl::index_t i : indices) {
      x_.push_back((*cloud)[static_cast<std::size_t>(i)].x);
      y_.push_back((*cloud)[static_cast<std::size_t>(i)].y);
      z_.push_back((*cloud)[static_cast<std::size_t>(i)].z);
    }
  }
  std::size_t countWithinDistance(const Eigen::VectorXf& c, const double threshold) const override {
    if (!this->isModelValid(c)) return 0;
    return count_plane_inliers(x_.data(), y_.data(), z_.data(), x_.size(),
                               Eigen::Vector4f(c[0], c[1], c[2], c[3]), threshold);
  }
  // PCL 1.13's getSamples with its local draw (drawIndexSampleRadius) when the radius search is
  // a GridRadiusSearch: the same random numbers in the same order, the same swaps, but the two
  // neighbours taken by rank from the unsorted neighbour list (index_at_rank) instead of from a
  // sorted copy of it (profile: the sort was a third of RANSAC's time).
  // (The plane models override the base's protected, virtual isSampleGood as private: called
  // through the base's declaration it still dispatches to theirs.)
  using pcl::SampleConsensusModel<pcl::PointXYZ>::isSampleGood;
  void getSamples(int& iterations, pcl::Indices& samples) override {
    const auto* grid = dynamic_cast<const GridRadiusSearch*>(this->samples_radius_search_.get());
    if (grid == nullptr || this->samples_radius_ < std::numeric_limits<double>::epsilon() ||
        this->indices_->size() < this->getSampleSize()) {
      PclModel::getSamples(iterations, samples);
      return;
    }
    samples.resize(this->getSampleSize());
    for (unsigned int iter = 0; iter < this->max_sample_checks_; ++iter) {
      draw_local_sample(*grid, samples);
      if (this->isSampleGood(samples)) return;
    }
    samples.clear();
  }

 private:
  // drawIndexSampleRadius: a random first point; PCL then swaps its sorted neighbour list's entry
  // i with a random one of i .. n-1 for i = 0 .. sample_size - 2 and takes entries
  // 0 .. sample_size - 2. Here the swaps move ranks (`moved`: position -> rank of the entries
  // swapped so far; every other position holds its own rank).
  void draw_local_sample(const GridRadiusSearch& grid, pcl::Indices& sample) {
    const std::size_t sample_size = sample.size();
    pcl::Indices& shuffled = this->shuffled_indices_;
    std::swap(shuffled[0], shuffled[0 + (this->rnd() % (shuffled.size() - 0))]);
    const std::size_t n = grid.collect(this->input_->at(shuffled[0]), this->samples_radius_);
    if (n < sample_size - 1) {
      for (std::size_t i = 1; i < sample_size; ++i) shuffled[i] = shuffled[0];
    } else {
      // (one buffer for every draw: an allocation per draw was 0.6 M, callgrind, session 14)
      std::vector<std::pair<std::size_t, std::size_t>>& moved = moved_;
      moved.clear();
      auto rank_at = [&moved](std::size_t pos) {
        for (const auto& [p, r] : moved)
          if (p == pos) return r;
        return pos;
      };
      auto set_rank = [&moved](std::size_t pos, std::size_t rank) {
        for (auto& [p, r] : moved)
          if (p == pos) {
            r = rank;
            return;
          }
        moved.emplace_back(pos, rank);
      };
      for (std::size_t i = 0; i < sample_size - 1; ++i) {
        const std::size_t j = i + (this->rnd() % (n - i));
        const std::size_t ri = rank_at(i), rj = rank_at(j);
        set_rank(i, rj);
        set_rank(j, ri);
      }
      for (std::size_t i = 1; i < sample_size; ++i)
        shuffled[i] = grid.index_at_rank(rank_at(i - 1));
    }
    std::copy(shuffled.cbegin(), shuffled.cbegin() + static_cast<std::ptrdiff_t>(sample_size),
              sample.begin());
  }

  std::vector<float> x_, y_, z_;
  std::vector<std::pair<std::size_t, std::size_t>> moved_;  // draw_local_sample's swaps
};

// SACSegmentation whose plane models count with SoaCountModel (axis and angle set as PCL's
// initSACModel does).
class SoaPlaneSegmentation : public pcl::SACSegmentation<pcl::PointXYZ> {
 protected:
  bool initSACModel(const int model_type) override {
    model_.reset();
    if (model_type == pcl::SACMODEL_PLANE) {
      model_.reset(new SoaCountModel<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>(
          input_, *indices_, random_));
      return true;
    }
    if (model_type != pcl::SACMODEL_PERPENDICULAR_PLANE)
      return pcl::SACSegmentation<pcl::PointXYZ>::initSACModel(model_type);
    using Perpendicular = pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ>;
    auto model = std::make_shared<SoaCountModel<Perpendicular>>(input_, *indices_, random_);
    if (axis_ != Eigen::Vector3f::Zero() && model->getAxis() != axis_) model->setAxis(axis_);
    if (eps_angle_ != 0.0 && model->getEpsAngle() != eps_angle_) model->setEpsAngle(eps_angle_);
    model_ = model;
    return true;
  }
};

// PCL's own SACSegmentation and plane model (the reference of local_ransac_inliers), with the
// model built in this translation unit: PCL's precompiled initSACModel allocates it with Eigen's
// aligned_malloc, and the model's destructor instantiated here frees it with operator delete
// (AddressSanitizer: alloc-dealloc-mismatch). SoaPlaneSegmentation builds its models here too.
class PclPlaneSegmentation : public pcl::SACSegmentation<pcl::PointXYZ> {
 protected:
  bool initSACModel(const int model_type) override {
    if (model_type != pcl::SACMODEL_PLANE)
      return pcl::SACSegmentation<pcl::PointXYZ>::initSACModel(model_type);
    model_.reset(new pcl::SampleConsensusModelPlane<pcl::PointXYZ>(input_, *indices_, random_));
    return true;
  }
};

// One RANSAC plane of `sample` (pixel indices); nullopt when it has too few inliers. Removes the
// inliers from `sample`.
std::optional<std::pair<Eigen::Vector3d, double>> ransac_plane(
    const PointCloud& cloud_cam, std::vector<int>& sample,
    const std::optional<Eigen::Vector3d>& up_cam, std::size_t min_inliers,
    const GroundingOptions& o) {
  if (sample.size() < min_inliers) return std::nullopt;
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->reserve(sample.size());
  for (int i : sample)
    pc->push_back(pcl::PointXYZ(static_cast<float>(cloud_cam.points(0, i)),
                                static_cast<float>(cloud_cam.points(1, i)),
                                static_cast<float>(cloud_cam.points(2, i))));
  // Locally drawn samples (setSamplesMaxDist) are often collinear; PCL reports each rejected
  // draw on stderr ("isSampleGood ... collinear"). Those rejections are normal RANSAC work and
  // the fit is checked here, so PCL's console stays quiet (one error line per failure is ours).
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  SoaPlaneSegmentation seg;
  seg.setOptimizeCoefficients(true);
  if (up_cam) {
    seg.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
    seg.setAxis(up_cam->cast<float>());
    seg.setEpsAngle(o.plane_max_tilt_deg * kPi / 180.0);
  } else {
    seg.setModelType(pcl::SACMODEL_PLANE);
  }
  seg.setMethodType(pcl::SAC_RANSAC);
  if (o.plane_sample_radius_m > 0.0) {
    // Local samples (NAPSAC, PCL's setSamplesMaxDist): the second and third points are drawn
    // within plane_sample_radius_m of the first, so a hypothesis is all-inlier with probability
    // ~w (the inlier fraction) instead of w^3, and RANSAC's own stopping rule ends after tens of
    // iterations instead of plane_max_iterations for the smaller candidates (profile: counting
    // inliers of 1000 global hypotheses was a third of a capture's grounding time).
    seg.setSamplesMaxDist(o.plane_sample_radius_m,
                          std::make_shared<GridRadiusSearch>(pc, o.plane_sample_radius_m));
  }
  seg.setDistanceThreshold(o.plane_distance_m);
  int iterations = std::max(1, o.plane_max_iterations);
  if (o.plane_sample_radius_m > 0.0) {
    // PCL's stopping rule assumes uniform samples (all-inlier with probability w^3); with local
    // samples it is ~w q^2 (q: the inlier share among the first point's neighbours, taken as
    // kLocalInlierShare). Enough iterations to draw one all-inlier sample of the smallest
    // acceptable plane (min_inliers of the remaining points) with probability kRansacConfidence.
    const double w_min =
        std::min(1.0, static_cast<double>(min_inliers) / static_cast<double>(sample.size()));
    const double p_good = w_min * kLocalInlierShare * kLocalInlierShare;
    const double needed = std::log(1.0 - kRansacConfidence) / std::log(1.0 - p_good);
    if (std::isfinite(needed))
      iterations = std::min(iterations, std::max(1, static_cast<int>(std::ceil(needed))));
  }
  seg.setMaxIterations(iterations);
  seg.setProbability(kRansacConfidence);
  // PCL 1.13's RANSAC defaults to one OpenMP thread per core (threads = -1), whose samples and
  // tie-breaks depend on scheduling: one thread keeps the result identical across runs/machines.
  seg.setNumberOfThreads(1);
  seg.setInputCloud(pc);
  pcl::PointIndices inl;
  pcl::ModelCoefficients coef;
  seg.segment(inl, coef);
  if (inl.indices.size() < min_inliers || coef.values.size() != 4) return std::nullopt;
  Eigen::Vector3d n(coef.values[0], coef.values[1], coef.values[2]);
  double d = coef.values[3];
  const double norm = n.norm();
  if (!(norm > 0.0) || !std::isfinite(d)) return std::nullopt;
  n /= norm;
  d /= norm;
  if (d < 0.0) {  // the camera (origin) must be on the positive side
    n = -n;
    d = -d;
  }
  std::vector<std::uint8_t> drop(sample.size(), 0);
  for (int k : inl.indices) drop[static_cast<std::size_t>(k)] = 1;
  std::size_t w = 0;
  for (std::size_t k = 0; k < sample.size(); ++k)
    if (!drop[k]) sample[w++] = sample[k];
  sample.resize(w);
  return std::make_pair(n, d);
}

// The first and last non-zero byte of row m (Ws wide), scanned from either end, zero bytes 8 at a
// time; false when there is none.
bool row_extent(const std::uint8_t* m, int Ws, int& first, int& last) {
  first = skip_bytes(m, 0, Ws, false);
  if (first == Ws) return false;
  last = Ws - 1;
  for (std::uint64_t word; last - 7 > first; last -= 8) {
    std::memcpy(&word, m + last - 7, sizeof word);
    if (word != 0) break;
  }
  while (!m[last]) --last;
  return true;
}

// The image hull of plane's region (table_px on the grid of every step-th pixel, Ws wide, its
// pixels in grid rows [y0, y1)) and that hull rasterised at full resolution (W x H). The hull of a
// pixel set is the hull of each row's leftmost and rightmost pixels: at most 2H points instead of
// all region pixels (exact, and ~100x faster).
void region_hull(CameraPlane& plane, int Ws, int step, int W, int H, int y0, int y1) {
  std::vector<cv::Point> pts;
  for (int y = y0; y < y1; ++y) {
    const std::uint8_t* region = plane.table_px.data() + static_cast<std::ptrdiff_t>(y) * Ws;
    // The row's leftmost and rightmost region pixels (speed: scanned byte by byte, 1.9 M on
    // table_e's six hulls; callgrind, session 18).
    int first = 0, last = 0;
    if (row_extent(region, Ws, first, last)) {
      pts.emplace_back(first * step, y * step);
      if (last != first) pts.emplace_back(last * step, y * step);
    }
  }
  std::vector<cv::Point> hull;
  cv::convexHull(pts, hull);
  plane.hull_px.clear();
  for (const cv::Point& p : hull) plane.hull_px.emplace_back(p.x, p.y);
  plane.hull_mask.assign(static_cast<std::size_t>(W) * H, 0);
  cv::Mat hull_mask(H, W, CV_8U, plane.hull_mask.data());
  cv::fillConvexPoly(hull_mask, hull, cv::Scalar(1));
}

// The largest 8-connected component of mask (rows mask_step bytes apart, non-zero = set; its set
// bytes within box = (x_min, y_min, x_max, y_max), x_max < 0: none) as cv::connectedComponents
// labels it and region_of_mask chose it: the largest area, of equal ones the first label. Written
// as 1s into region (rows Ws bytes apart, all 0); returns its area (0: no component) and in
// runner_up_px the largest area among the other components (0: none). Labelled by runs, numbered
// as OpenCV numbers them (joined_mask_runs, number_components: components.cpp). (Speed: OpenCV's
// labelling of each candidate's mask box, its label image and label_areas' pass over it were ~13 M
// of find_support_plane's 69 M on table_e, about 18 instructions a pixel; callgrind, session 19.)
int largest_component(const std::uint8_t* mask, std::size_t mask_step, const cv::Vec4i& box,
                      std::uint8_t* region, int Ws, int& runner_up_px) {
  runner_up_px = 0;
  if (box[2] < 0) return 0;
  std::vector<MaskRun> runs =
      joined_mask_runs(mask, mask_step, box[0], box[1], box[2] + 1, box[3] + 1, 8);
  std::vector<int> label;
  const int n = number_components(runs, 8, label);
  if (n < 2) return 0;
  const std::vector<int> area = component_areas(runs, label, n);
  // The first label of the largest area (max_element: the first), the largest other area.
  const auto best = static_cast<int>(std::max_element(area.begin() + 1, area.end()) - area.begin());
  for (int l = 1; l < n; ++l)
    if (l != best) runner_up_px = std::max(runner_up_px, area[static_cast<std::size_t>(l)]);
  for (std::size_t r = 0; r < runs.size(); ++r)  // the region written as 1s
    if (label[r] == best)
      std::memset(region + static_cast<std::ptrdiff_t>(runs[r].y) * Ws + runs[r].x0, 1,
                  static_cast<std::size_t>(runs[r].x1 - runs[r].x0));
  return area[static_cast<std::size_t>(best)];
}

// One plane's region from its inlier mask on the grid of every step-th pixel (Ws x Hs, 1 =
// inlier) and the mask's bounding box `box` on it (x_min, y_min, x_max, y_max; x_max < 0: no
// inlier): its largest 8-connected region (table_px; largest_component), its image hull and the
// hull rasterised at full resolution (W x H image), as plane_regions describes. Without
// `with_hull` hull_px and hull_mask stay empty (region_hull adds them). `runner_up_px`, when
// given, receives the largest area among the mask's other components (0: none).
void region_of_mask(const cv::Mat& mask, const cv::Vec4i& box, int step, int W, int H,
                    bool with_hull, CameraPlane& plane, int* runner_up_px = nullptr) {
  const int Ws = mask.cols, Hs = mask.rows;
  plane.table_px.assign(static_cast<std::size_t>(Ws) * Hs, 0);
  int runner_up = 0;
  const int area = largest_component(mask.ptr<std::uint8_t>(0), mask.step[0], box,
                                     plane.table_px.data(), Ws, runner_up);
  if (runner_up_px != nullptr) *runner_up_px = runner_up;
  if (area == 0) {
    if (with_hull) plane.hull_mask.assign(static_cast<std::size_t>(W) * H, 0);
    return;  // (with a region, region_hull writes the whole hull mask)
  }
  plane.inliers = static_cast<std::size_t>(area) * static_cast<std::size_t>(step * step);
  if (with_hull) region_hull(plane, Ws, step, W, H, box[1], box[3] + 1);
}

// A mask's bounding box `box` (x_min, y_min, x_max, y_max) grown by its row y (m, Ws wide): the
// row's first and last inlier (row_extent; not tracked per pixel).
void grow_box_by_row(const std::uint8_t* m, int Ws, int y, cv::Vec4i& box) {
  int first = 0, last = 0;
  if (!row_extent(m, Ws, first, last)) return;
  box[0] = std::min(box[0], first), box[1] = std::min(box[1], y), box[2] = std::max(box[2], last),
  box[3] = y;
}

// One grid row's inlier bytes: m[x] = 1 where |n . p + d| <= threshold for the row's Ws grid
// points p (every step-th point of `row`), else 0; with kBand, band(x) for each x whose distance
// is within band_m of the threshold (||n . p + d| - threshold| <= band_m); with kNorm, returns the
// largest finite squared norm x x + y y + z z of the points (else 0). n . p is Eigen's dot of two
// 3-vectors, (n0 x + n1 y) + n2 z; SSE2 takes two points per step with the same products and sums
// in that order (no FMA: -ffp-contract=off) and the maximum is exact, so the same bytes and the
// same norm as the scalar loop (speed: the per-point test was most of the plane's full passes,
// callgrind, session 15). An invalid (NaN) point is no inlier, not in the band, not in the norm.
template <bool kBand, bool kNorm, class Band>
double classify_points(const double* row, int step, int Ws, const Eigen::Vector3d& n, double d,
                       double threshold, double band_m, std::uint8_t* m, Band&& band) {
  int x = 0;
  const std::ptrdiff_t stride = 3 * static_cast<std::ptrdiff_t>(step);
  double max_norm2 = 0.0;
#if defined(__SSE2__)
  const __m128d n0 = _mm_set1_pd(n.x()), n1 = _mm_set1_pd(n.y()), n2 = _mm_set1_pd(n.z()),
                dd = _mm_set1_pd(d), t = _mm_set1_pd(threshold), b = _mm_set1_pd(band_m),
                sign = _mm_set1_pd(-0.0);
  __m128d norm_max = _mm_setzero_pd();
  for (; x + 2 <= Ws; x += 2) {
    const double* pa = row + x * stride;
    const double* pb = pa + stride;
    const __m128d a = _mm_loadu_pd(pa), c = _mm_loadu_pd(pb);
    const __m128d xs = _mm_unpacklo_pd(a, c), ys = _mm_unpackhi_pd(a, c),
                  zs = _mm_loadh_pd(_mm_load_sd(pa + 2), pb + 2);
    const __m128d dot =
        _mm_add_pd(_mm_add_pd(_mm_mul_pd(n0, xs), _mm_mul_pd(n1, ys)), _mm_mul_pd(n2, zs));
    const __m128d dist = _mm_andnot_pd(sign, _mm_add_pd(dot, dd));
    const int in = _mm_movemask_pd(_mm_cmple_pd(dist, t));
    m[x] = static_cast<std::uint8_t>(in & 1);
    m[x + 1] = static_cast<std::uint8_t>(in >> 1);
    if constexpr (kBand) {
      const int near = _mm_movemask_pd(_mm_cmple_pd(_mm_andnot_pd(sign, _mm_sub_pd(dist, t)), b));
      if (near != 0) {
        if (near & 1) band(x);
        if (near & 2) band(x + 1);
      }
    }
    if constexpr (kNorm) {
      const __m128d norm2 =
          _mm_add_pd(_mm_add_pd(_mm_mul_pd(xs, xs), _mm_mul_pd(ys, ys)), _mm_mul_pd(zs, zs));
      // (a non-finite norm gives NaN - NaN = NaN: not equal to 0, so it counts as 0)
      const __m128d finite = _mm_cmpeq_pd(_mm_sub_pd(norm2, norm2), _mm_setzero_pd());
      norm_max = _mm_max_pd(norm_max, _mm_and_pd(norm2, finite));
    }
  }
  if constexpr (kNorm) {
    double lanes[2];
    _mm_storeu_pd(lanes, norm_max);
    max_norm2 = std::max(lanes[0], lanes[1]);
  }
#endif
  for (; x < Ws; ++x) {
    const double* p = row + x * stride;
    const double distance = std::abs(n.dot(Eigen::Map<const Eigen::Vector3d>(p)) + d);
    m[x] = distance <= threshold ? 1 : 0;
    if constexpr (kBand)
      if (std::abs(distance - threshold) <= band_m) band(x);
    if constexpr (kNorm) {
      const double norm2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
      if (norm2 > max_norm2 && std::isfinite(norm2)) max_norm2 = norm2;
    }
  }
  return max_norm2;
}

#if TASC_AVX2_DISPATCH
// Byte k of entry b: bit k of b (4 mask bytes from a 4-bit compare mask).
constexpr std::array<std::uint32_t, 16> kSpreadBits = {
    0x00000000, 0x00000001, 0x00000100, 0x00000101, 0x00010000, 0x00010001, 0x00010100, 0x00010101,
    0x01000000, 0x01000001, 0x01000100, 0x01000101, 0x01010000, 0x01010001, 0x01010100, 0x01010101};

// A plane and a grid step broadcast for the plane's AVX2 passes: the normal's components, d and
// the inlier threshold in every lane, and the offsets (in doubles) of 4 consecutive grid points.
struct PlaneLanes {
  __m256d n0, n1, n2, dd, thr;
  __m256i lanes;
};
__attribute__((target("avx2"), always_inline)) inline PlaneLanes plane_lanes(
    const Eigen::Vector3d& n, double d, double threshold, int step) {
  const long long s = 3LL * step;  // doubles between grid points
  return {_mm256_set1_pd(n(0)), _mm256_set1_pd(n(1)),      _mm256_set1_pd(n(2)),
          _mm256_set1_pd(d),    _mm256_set1_pd(threshold), _mm256_setr_epi64x(0, s, 2 * s, 3 * s)};
}

// Four grid points (p + k s, k = 0..3, s in the plane's `lanes`) gathered, their distances
// |(n0 x + n1 y) + n2 z + d| (classify_points' products and sums, no FMA) and their 4 inlier
// bytes (distance <= thr) stored at m: the step of the plane's AVX2 passes.
struct GridPoints4 {
  __m256d x, y, z, distance;
};
__attribute__((target("avx2"), always_inline)) inline GridPoints4 classify4_avx2(
    const double* p, const PlaneLanes& pl, std::uint8_t* m) {
  GridPoints4 g;
  g.x = _mm256_i64gather_pd(p, pl.lanes, 8);
  g.y = _mm256_i64gather_pd(p + 1, pl.lanes, 8);
  g.z = _mm256_i64gather_pd(p + 2, pl.lanes, 8);
  const __m256d dot =
      _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(pl.n0, g.x), _mm256_mul_pd(pl.n1, g.y)),
                    _mm256_mul_pd(pl.n2, g.z));
  g.distance = _mm256_andnot_pd(_mm256_set1_pd(-0.0), _mm256_add_pd(dot, pl.dd));
  const int in = _mm256_movemask_pd(_mm256_cmp_pd(g.distance, pl.thr, _CMP_LE_OQ));
  std::memcpy(m, &kSpreadBits[static_cast<std::size_t>(in)], 4);
  return g;
}

// classify_points' inlier bytes (no band, no norm) in AVX2: 4 grid points per step, gathered,
// each lane the same products and sums, |(n0 x + n1 y) + n2 z + d| (no FMA), so the same bytes;
// the row's last Ws % 4 points through classify_points itself (speed: plane_regions' rows of
// the 5 candidates were 8.5 instructions a point in SSE2; callgrind, session 18).
__attribute__((target("avx2"))) void classify_inliers_avx2(const double* row, int step, int Ws,
                                                           const Eigen::Vector3d& n, double d,
                                                           double threshold, std::uint8_t* m) {
  const PlaneLanes pl = plane_lanes(n, d, threshold, step);
  const std::ptrdiff_t s = 3 * static_cast<std::ptrdiff_t>(step);  // doubles between grid points
  int x = 0;
  for (; x + 4 <= Ws; x += 4) classify4_avx2(row + x * s, pl, m + x);
  if (x < Ws)
    classify_points<false, false>(row + x * s, step, Ws - x, n, d, threshold, 0.0, m + x,
                                  [](int) {});
}
#endif

// One grid row's inlier bytes: classify_points without the band and the norm (its AVX2 copy where
// the CPU has it: the same bytes).
void classify_inliers(const double* row, int step, int Ws, const Eigen::Vector3d& n, double d,
                      double threshold, std::uint8_t* m) {
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) {
    classify_inliers_avx2(row, step, Ws, n, d, threshold, m);
    return;
  }
#endif
  classify_points<false, false>(row, step, Ws, n, d, threshold, 0.0, m, [](int) {});
}

// One grid row of a plane's inlier mask (m[x] = 1 where |n . p + d| <= threshold for the row's
// grid points p, row: the image row's points) and the mask's bounding box `box` grown by it.
void classify_row(const double* row, const Eigen::Vector3d& n, double d, double threshold, int Ws,
                  int step, int y, std::uint8_t* m, cv::Vec4i& box) {
  classify_inliers(row, step, Ws, n, d, threshold, m);
  grow_box_by_row(m, Ws, y, box);
}

// Each candidate's inliers on the grid of every step-th pixel in u and v (step 1: every pixel),
// their largest 8-connected region on that grid, its image hull and the hull rasterised at full
// resolution. table_px marks the region on the grid (Ws x Hs, grid pixel (x, y) is image pixel
// (x step, y step): with step 1 the image, as CameraPlane has it); inliers counts them times
// step^2 (pixels the region stands for). One pass over the cloud tests every plane (the cloud is
// read once, not once per candidate: that pass is memory-bound). Without `with_hull`, hull_px and
// hull_mask stay empty (region_hull adds them).
std::vector<CameraPlane> plane_regions(const PointCloud& cloud_cam,
                                       const std::vector<std::pair<Eigen::Vector3d, double>>& nd,
                                       int step, const GroundingOptions& o, bool with_hull = true) {
  const int W = cloud_cam.width_px, H = cloud_cam.height_px;
  const int Ws = (W + step - 1) / step, Hs = (H + step - 1) / step;  // the grid
  std::vector<cv::Mat> masks;
  for (std::size_t k = 0; k < nd.size(); ++k) masks.emplace_back(Hs, Ws, CV_8U);  // all written
  // Each mask's bounding box on the grid (x_min, y_min, x_max, y_max). Row by row, plane by
  // plane: a row of the cloud stays in cache while every plane tests it; an invalid (NaN) point
  // fails the test.
  std::vector<cv::Vec4i> box(nd.size(), cv::Vec4i(Ws, Hs, -1, -1));
  for (int y = 0; y < Hs; ++y) {
    const double* row = cloud_cam.points.data() + 3 * static_cast<std::ptrdiff_t>(y) * step * W;
    for (std::size_t k = 0; k < nd.size(); ++k)
      classify_row(row, nd[k].first, nd[k].second, o.plane_distance_m, Ws, step, y,
                   masks[k].ptr<std::uint8_t>(y), box[k]);
  }
  std::vector<CameraPlane> out;
  for (std::size_t k = 0; k < nd.size(); ++k) {
    CameraPlane& plane = out.emplace_back();
    plane.n_cam = nd[k].first;
    plane.d = nd[k].second;
    region_of_mask(masks[k], box[k], step, W, H, with_hull, plane);
  }
  return out;
}

// Robust spread of the region's heights about the plane: 1.4826 * median absolute residual.
double region_noise_m(const PointCloud& cloud_cam, const CameraPlane& plane, int stride) {
  const int W = cloud_cam.width_px, H = cloud_cam.height_px;
  std::vector<double> r;
  // About the region's share of the grid (a hint: the growth's copies were 0.7 M, callgrind).
  r.reserve(plane.inliers / static_cast<std::size_t>(stride * stride) +
            static_cast<std::size_t>(W + H));
  for (int v = 0; v < H; v += stride)
    for (int u = 0; u < W; u += stride) {
      const int i = v * W + u;
      if (plane.table_px[static_cast<std::size_t>(i)])
        r.push_back(std::abs(plane.n_cam.dot(cloud_cam.points.col(i)) + plane.d));
    }
  if (r.empty()) return 0.0;
  std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
  return 1.4826 * r[r.size() / 2];
}

// count_plane_inliers' loop (AVX2: 8 points per step instead of SSE2's 4, the same float
// operations per point), compiled twice (TASC_AVX2_BODY).
TASC_AVX2_BODY std::size_t count_plane_inliers_body(const float* x, const float* y, const float* z,
                                                    std::size_t n, const Eigen::Vector4f& plane,
                                                    double threshold) {
  float t = static_cast<float>(threshold);
  if (static_cast<double>(t) < threshold)
    t = std::nextafter(t, std::numeric_limits<float>::infinity());
  const float c0 = plane[0], c1 = plane[1], c2 = plane[2], c3 = plane[3];
  std::uint32_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float distance = (c0 * x[i] + c2 * z[i]) + (c1 * y[i] + c3);
    count += std::abs(distance) < t ? 1u : 0u;
  }
  return count;
}
TASC_AVX2 std::size_t count_plane_inliers_avx2(const float* x, const float* y, const float* z,
                                               std::size_t n, const Eigen::Vector4f& plane,
                                               double threshold) {
  return count_plane_inliers_body(x, y, z, n, plane, threshold);
}
std::size_t count_plane_inliers_baseline(const float* x, const float* y, const float* z,
                                         std::size_t n, const Eigen::Vector4f& plane,
                                         double threshold) {
  return count_plane_inliers_body(x, y, z, n, plane, threshold);
}
}  // namespace

std::size_t count_plane_inliers(const float* x, const float* y, const float* z, std::size_t n,
                                const Eigen::Vector4f& plane, double threshold) {
  return cpu::use_avx2() ? count_plane_inliers_avx2(x, y, z, n, plane, threshold)
                         : count_plane_inliers_baseline(x, y, z, n, plane, threshold);
}

namespace {
pcl::PointCloud<pcl::PointXYZ>::Ptr cloud_of(const float* x, const float* y, const float* z,
                                             std::size_t n) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  for (std::size_t i = 0; i < n; ++i) pc->push_back(pcl::PointXYZ(x[i], y[i], z[i]));
  return pc;
}
}  // namespace

std::size_t pcl_plane_inlier_count(const float* x, const float* y, const float* z, std::size_t n,
                                   const Eigen::Vector4f& plane, double threshold) {
  pcl::SampleConsensusModelPlane<pcl::PointXYZ> model(cloud_of(x, y, z, n));
  Eigen::VectorXf c(4);
  c << plane[0], plane[1], plane[2], plane[3];
  return model.countWithinDistance(c, threshold);
}

std::vector<int> local_ransac_inliers(const float* x, const float* y, const float* z, std::size_t n,
                                      double radius_m, double threshold_m, int max_iterations,
                                      bool pcl_reference) {
  const pcl::PointCloud<pcl::PointXYZ>::Ptr pc = cloud_of(x, y, z, n);
  std::unique_ptr<pcl::SACSegmentation<pcl::PointXYZ>> seg;
  if (pcl_reference) {
    seg = std::make_unique<PclPlaneSegmentation>();
    auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();  // sorted
    tree->setInputCloud(pc);
    seg->setSamplesMaxDist(radius_m, tree);
  } else {
    seg = std::make_unique<SoaPlaneSegmentation>();
    seg->setSamplesMaxDist(radius_m, std::make_shared<GridRadiusSearch>(pc, radius_m));
  }
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  seg->setOptimizeCoefficients(true);
  seg->setModelType(pcl::SACMODEL_PLANE);
  seg->setMethodType(pcl::SAC_RANSAC);
  seg->setDistanceThreshold(threshold_m);
  seg->setMaxIterations(max_iterations);
  seg->setProbability(kRansacConfidence);
  seg->setNumberOfThreads(1);
  seg->setInputCloud(pc);
  pcl::PointIndices inl;
  pcl::ModelCoefficients coef;
  seg->segment(inl, coef);
  return std::vector<int>(inl.indices.begin(), inl.indices.end());
}

std::vector<int> grid_radius_neighbours(const float* x, const float* y, const float* z,
                                        std::size_t n, std::size_t query, double radius_m) {
  const pcl::PointCloud<pcl::PointXYZ>::Ptr pc = cloud_of(x, y, z, n);
  pcl::Indices indices;
  std::vector<float> sqr_dists;
  GridRadiusSearch(pc, radius_m).radiusSearch((*pc)[query], radius_m, indices, sqr_dists);
  return std::vector<int>(indices.begin(), indices.end());
}

std::vector<int> pcl_radius_neighbours(const float* x, const float* y, const float* z,
                                       std::size_t n, std::size_t query, double radius_m) {
  const pcl::PointCloud<pcl::PointXYZ>::Ptr pc = cloud_of(x, y, z, n);
  pcl::search::KdTree<pcl::PointXYZ> tree;  // sorted, as RANSAC's sampler had it
  tree.setInputCloud(pc);
  pcl::Indices indices;
  std::vector<float> sqr_dists;
  tree.radiusSearch((*pc)[query], radius_m, indices, sqr_dists);
  return std::vector<int>(indices.begin(), indices.end());
}

namespace {

// A candidate that is a slice of a larger one (a noisy or slightly curved table cut by a tilted
// plane: normals within plane_same_surface_deg, its region's median distance to the larger plane
// within plane_same_surface_m) is the same surface: it does not compete (1 per such candidate).
std::vector<std::uint8_t> same_surface_duplicates(const PointCloud& cloud_cam,
                                                  const std::vector<CameraPlane>& candidates,
                                                  int step, const GroundingOptions& o) {
  const int W = cloud_cam.width_px, H = cloud_cam.height_px;
  const int Ws = (W + step - 1) / step, Hs = (H + step - 1) / step;  // the regions' grid
  std::vector<std::uint8_t> duplicate(candidates.size(), 0);
  const double cos_same = std::cos(o.plane_same_surface_deg * kPi / 180.0);
  for (std::size_t k = 0; k < candidates.size(); ++k)
    for (std::size_t j = 0; j < candidates.size() && !duplicate[k]; ++j) {
      if (j == k || duplicate[j] || candidates[j].inliers <= candidates[k].inliers) continue;
      if (candidates[j].n_cam.dot(candidates[k].n_cam) < cos_same) continue;
      std::vector<double> dist;  // over the region's grid pixels (inliers / step^2 of them)
      dist.reserve(candidates[k].inliers / static_cast<std::size_t>(step * step));
      for (int y = 0; y < Hs; ++y)
        for_each_set(
            candidates[k].table_px.data() + static_cast<std::ptrdiff_t>(y) * Ws, Ws, [&](int x) {
              const int i = y * step * W + x * step;
              dist.push_back(
                  std::abs(candidates[j].n_cam.dot(cloud_cam.points.col(i)) + candidates[j].d));
            });
      if (dist.empty()) continue;
      std::nth_element(dist.begin(), dist.begin() + static_cast<std::ptrdiff_t>(dist.size() / 2),
                       dist.end());
      if (dist[dist.size() / 2] <= o.plane_same_surface_m) duplicate[k] = 1;
    }
  return duplicate;
}

// The support evidence per candidate: the off-plane points (every estride-th pixel in u and v,
// the candidates' regions' grid) for which it is the nearest candidate below (not a duplicate;
// height in [min_height_m, max_object_size_m]; CameraPlane::supports).
std::vector<std::size_t> support_evidence(const PointCloud& cloud_cam, const CameraModel& camera,
                                          const std::vector<CameraPlane>& candidates,
                                          const std::vector<std::uint8_t>& duplicate, int estride,
                                          const GroundingOptions& o) {
  const int W = cloud_cam.width_px, H = cloud_cam.height_px;
  const int Ws = (W + estride - 1) / estride, Hs = (H + estride - 1) / estride;
  std::vector<std::uint8_t> on_plane(static_cast<std::size_t>(Ws) * Hs, 0);
  for (const CameraPlane& c : candidates) {
    const std::uint8_t* region = c.table_px.data();
    std::uint8_t* on = on_plane.data();
    for (std::size_t g = 0; g < on_plane.size(); ++g) on[g] |= region[g];
  }
  std::vector<std::size_t> supported(candidates.size(), 0);
  for (int y = 0; y < Hs; ++y)
    for (int x = 0; x < Ws; ++x) {
      const std::size_t g = static_cast<std::size_t>(y * Ws + x);
      const std::size_t i = static_cast<std::size_t>(y * estride * W + x * estride);
      // Excluded (mask) pixels count: they are the objects whose support is sought. Leaving
      // them out left only the table's own sides as evidence, and with a floor in view the
      // masks path chose the floor (every centre 0.22 m low on the clutter set).
      if (on_plane[g] || !std::isfinite(cloud_cam.points(2, static_cast<Eigen::Index>(i))))
        continue;
      const Eigen::Vector3d p = cloud_cam.points.col(static_cast<Eigen::Index>(i));
      int below = -1;
      double below_h = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < candidates.size(); ++k) {
        if (duplicate[k]) continue;
        const CameraPlane& c = candidates[k];
        const double h = c.n_cam.dot(p) + c.d;
        if (h < o.min_height_m || h > o.max_object_size_m || h >= below_h) continue;
        if (!c.supports(camera, cloud_cam, p, h, see_through_tolerance_m(o, p.z()))) continue;
        below = static_cast<int>(k);
        below_h = h;
      }
      if (below >= 0) ++supported[static_cast<std::size_t>(below)];
    }
  return supported;
}

}  // namespace

// On a table that is not quite flat each RANSAC hypothesis's 1 cm band holds other points, and
// the winner depends on the strided sample (which pixels, in which order); the least-squares fit
// to the region, iterated, depends on the table's points only.
namespace {
#if TASC_AVX2_DISPATCH
// One point's terms added to region_moments_avx2's sums: (sum x, sum y, sum z) += (x, y, z),
// (xx, yy, zz) += (x, y, z) (x, y, z), (xy, yz, zx) += (x, y, z) (y, z, x) (the fourth lane
// masked off at the load: the cloud's last point has nothing after it); each lane one of
// PointMoments::add's sums with its product (z x = x z).
__attribute__((target("avx2"), always_inline)) inline void add_moments_avx2(
    const double* p, __m256i xyz_lanes, __m256d& sum, __m256d& squares, __m256d& cross) {
  const __m256d v = _mm256_maskload_pd(p, xyz_lanes);
  sum = _mm256_add_pd(sum, v);
  squares = _mm256_add_pd(squares, _mm256_mul_pd(v, v));
  cross = _mm256_add_pd(cross, _mm256_mul_pd(v, _mm256_permute4x64_pd(v, 0xC9)));  // (y, z, x, 0)
}

// region_moments in AVX2: the nine sums in three registers (add_moments_avx2), each lane the
// scalar sum's products and additions in the same pixel order (no FMA), so the same moments bit
// for bit; a word of 8 region bytes that are all 1 (most of a table region's rows) adds its 8
// points without a test per byte (speed: the per-byte test and the SSE2 shuffles were ~22
// instructions per region pixel, and region_moments a third of refit_rounds; callgrind, session
// 18).
__attribute__((target("avx2"))) PointMoments region_moments_avx2(
    const PointCloud& cloud_cam, const std::vector<std::uint8_t>& table_px, int step, int Ws,
    int Hs) {
  const int W = cloud_cam.width_px;
  const __m256i xyz_lanes = _mm256_setr_epi64x(-1, -1, -1, 0);
  __m256d sum = _mm256_setzero_pd(), squares = _mm256_setzero_pd(), cross = _mm256_setzero_pd();
  std::size_t n = 0;
  const std::ptrdiff_t stride = 3 * static_cast<std::ptrdiff_t>(step);  // doubles per grid point
  for (int y = 0; y < Hs; ++y) {
    const std::uint8_t* region = table_px.data() + static_cast<std::ptrdiff_t>(y) * Ws;
    const double* row = cloud_cam.points.data() + 3 * static_cast<std::ptrdiff_t>(y) * step * W;
    int x = 0;
    for (; x + 8 <= Ws; x += 8) {
      std::uint64_t word;
      std::memcpy(&word, region + x, sizeof word);
      if (word == 0) continue;
      const double* p = row + x * stride;
      if (word == kAllSetWord) {
        for (int k = 0; k < 8; ++k, p += stride)
          add_moments_avx2(p, xyz_lanes, sum, squares, cross);
        n += 8;
        continue;
      }
      for (int k = 0; k < 8; ++k, p += stride)
        if (region[x + k]) {
          add_moments_avx2(p, xyz_lanes, sum, squares, cross);
          ++n;
        }
    }
    for (; x < Ws; ++x)
      if (region[x]) {
        add_moments_avx2(row + x * stride, xyz_lanes, sum, squares, cross);
        ++n;
      }
  }
  alignas(32) double s[4], sq[4], c[4];
  _mm256_store_pd(s, sum);
  _mm256_store_pd(sq, squares);
  _mm256_store_pd(c, cross);
  PointMoments m;
  m.sum = Eigen::Vector3d(s[0], s[1], s[2]);
  m.outer << sq[0], c[0], c[2], c[0], sq[1], c[1], c[2], c[1], sq[2];
  m.n = n;
  return m;
}
#endif

// The moments of the region's points (table_px on the grid of every step-th pixel, Ws x Hs):
// PointMoments::add's sums in the same order, kept in locals (the symmetric entries are the same
// sums) instead of in the struct's memory (speed: half of a refit round's instructions).
PointMoments region_moments(const PointCloud& cloud_cam, const std::vector<std::uint8_t>& table_px,
                            int step, int Ws, int Hs) {
#if TASC_AVX2_DISPATCH
  if (cpu::use_avx2()) return region_moments_avx2(cloud_cam, table_px, step, Ws, Hs);
#endif
  const int W = cloud_cam.width_px;
  std::size_t n = 0;
#if defined(__SSE2__)
  // Two sums per SSE2 lane pair, each lane the same products and additions in the same order as
  // one scalar sum below (no FMA: no -march), so bit-identical (speed: 8 M fewer instructions on
  // table_e).
  __m128d s_xy = _mm_setzero_pd(), xx_xy = _mm_setzero_pd(), xz_yz = _mm_setzero_pd(),
          yy_zz = _mm_setzero_pd();
  double sz = 0;
  for (int y = 0; y < Hs; ++y) {
    const std::uint8_t* region = table_px.data() + static_cast<std::ptrdiff_t>(y) * Ws;
    const double* row = cloud_cam.points.data() + 3 * static_cast<std::ptrdiff_t>(y) * step * W;
    for_each_set(region, Ws, [&](int x) {
      const double* p = row + 3 * static_cast<std::ptrdiff_t>(x) * step;
      const __m128d pxy = _mm_loadu_pd(p), pyz = _mm_loadu_pd(p + 1);
      const __m128d pxx = _mm_unpacklo_pd(pxy, pxy), pzz = _mm_unpackhi_pd(pyz, pyz);
      s_xy = _mm_add_pd(s_xy, pxy);
      sz += p[2];
      xx_xy = _mm_add_pd(xx_xy, _mm_mul_pd(pxx, pxy));
      xz_yz = _mm_add_pd(xz_yz, _mm_mul_pd(pxy, pzz));
      yy_zz = _mm_add_pd(yy_zz, _mm_mul_pd(pyz, pyz));
      ++n;
    });
  }
  double sum_xy[2], xxy[2], xyz[2], yzz[2];
  _mm_storeu_pd(sum_xy, s_xy);
  _mm_storeu_pd(xxy, xx_xy);
  _mm_storeu_pd(xyz, xz_yz);
  _mm_storeu_pd(yzz, yy_zz);
  const double sx = sum_xy[0], sy = sum_xy[1];
  const double xx = xxy[0], xy = xxy[1], xz = xyz[0], yz = xyz[1], yy = yzz[0], zz = yzz[1];
#else
  double sx = 0, sy = 0, sz = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
  for (int y = 0; y < Hs; ++y) {
    const std::uint8_t* region = table_px.data() + static_cast<std::ptrdiff_t>(y) * Ws;
    const double* row = cloud_cam.points.data() + 3 * static_cast<std::ptrdiff_t>(y) * step * W;
    for_each_set(region, Ws, [&](int x) {
      const double* p = row + 3 * static_cast<std::ptrdiff_t>(x) * step;
      const double px = p[0], py = p[1], pz = p[2];
      sx += px, sy += py, sz += pz;
      xx += px * px, xy += px * py, xz += px * pz;
      yy += py * py, yz += py * pz, zz += pz * pz;
      ++n;
    });
  }
#endif
  PointMoments m;
  m.sum = Eigen::Vector3d(sx, sy, sz);
  m.outer << xx, xy, xz, xy, yy, yz, xz, yz, zz;
  m.n = n;
  return m;
}

// A refit round re-tests only the grid pixels whose distance was within this of the inlier
// threshold at the last full pass, while the plane has moved by less than it at every point of the
// cloud (|dn| max|p| + |dd|: Cauchy-Schwarz); the other pixels keep their side of the threshold.
// The same masks as a full pass (the same expression for the pixels re-tested); after the first
// rounds a round moves the plane by under 0.1 mm (session 12).
constexpr double kRefitBandM = 0.001;

#if TASC_AVX2_DISPATCH
// RefitMasks' full pass (classify_all) over the Ws x Hs grid of every step-th point of a W wide
// cloud, 4 grid points at a time in AVX2: the same doubles as the baseline's per point, |(n0 x +
// n1 y) + n2 z + d| (Eigen's order for Vector3d::dot under SSE2), x x + y y + z z, the band pixels
// pushed in ascending order, the largest finite squared norm a maximum (the same value in any
// order). Each row's last Ws % 4 points go through the same expressions one at a time.
template <bool kNorm>
__attribute__((target("avx2"))) double classify_grid_avx2(const double* points, int W, int Ws,
                                                          int Hs, int step,
                                                          const Eigen::Vector3d& n, double d,
                                                          double threshold, cv::Mat& mask,
                                                          std::vector<int>& band) {
  const PlaneLanes pl = plane_lanes(n, d, threshold, step);
  const __m256d band_m = _mm256_set1_pd(kRefitBandM), sign = _mm256_set1_pd(-0.0),
                inf = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  __m256d max4 = _mm256_setzero_pd();
  double max_norm2 = 0.0;
  for (int y = 0; y < Hs; ++y) {
    std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    const double* row = points + 3 * static_cast<std::ptrdiff_t>(y) * step * W;
    int x = 0;
    for (; x + 4 <= Ws; x += 4) {
      const GridPoints4 g =
          classify4_avx2(row + 3 * static_cast<std::ptrdiff_t>(x) * step, pl, m + x);
      int near = _mm256_movemask_pd(_mm256_cmp_pd(
          _mm256_andnot_pd(sign, _mm256_sub_pd(g.distance, pl.thr)), band_m, _CMP_LE_OQ));
      for (; near != 0; near &= near - 1) band.push_back(y * Ws + x + __builtin_ctz(near));
      if constexpr (kNorm) {
        const __m256d norm2 =
            _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(g.x, g.x), _mm256_mul_pd(g.y, g.y)),
                          _mm256_mul_pd(g.z, g.z));
        const __m256d finite = _mm256_cmp_pd(norm2, inf, _CMP_LT_OQ);
        max4 = _mm256_max_pd(max4, _mm256_and_pd(norm2, finite));
      }
    }
    for (; x < Ws; ++x) {
      const double* p = row + 3 * static_cast<std::ptrdiff_t>(x) * step;
      const double distance = std::abs(((n(0) * p[0] + n(1) * p[1]) + n(2) * p[2]) + d);
      m[x] = distance <= threshold ? 1 : 0;
      if (std::abs(distance - threshold) <= kRefitBandM) band.push_back(y * Ws + x);
      if constexpr (kNorm) {
        const double norm2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        if (norm2 > max_norm2 && std::isfinite(norm2)) max_norm2 = norm2;
      }
    }
  }
  if constexpr (kNorm) {
    alignas(32) double lane[4];
    _mm256_store_pd(lane, max4);
    for (double v : lane) max_norm2 = std::max(max_norm2, v);
  }
  return max_norm2;
}
#endif

// A plane's inlier mask on the grid of every step-th pixel for refit_rounds (classify_row's
// test), computed in full only when the plane has moved by kRefitBandM since the last full pass.
class RefitMasks {
 public:
  RefitMasks(const PointCloud& cloud_cam, int step, double threshold_m)
      : cloud_(cloud_cam), step_(step), threshold_(threshold_m) {
    Ws_ = (cloud_cam.width_px + step - 1) / step;
    Hs_ = (cloud_cam.height_px + step - 1) / step;
    last_.create(Hs_, Ws_, CV_8U);
  }
  // The mask of plane (n, d) into `out` (Hs x Ws, CV_8U, continuous); returns its bounding box
  // (x_min, y_min, x_max, y_max; x_max < 0: empty), as plane_regions' rows give it.
  cv::Vec4i classify(const Eigen::Vector3d& n, double d, cv::Mat& out) {
    classify(n, d).copyTo(out);
    return box();
  }
  // The mask of plane (n, d), held until the next classify (refit_rounds copies it only for a
  // round that labels it: follow_flips updates its own copy).
  const cv::Mat& classify(const Eigen::Vector3d& n, double d) {
    const bool near =
        full_pass_done_ &&
        (n - n_ref_).norm() * max_norm_ + std::abs(d - d_ref_) + kRoundingM < kRefitBandM;
    last_was_band_ = near;
    flips_.clear();
    flips_known_ = classified_;
    classified_ = true;
    if (near)
      band_pass(n, d);
    else
      full_pass(n, d);
    return last_;
  }
  // The last mask's bounding box, as classify(n, d, out) returns it.
  cv::Vec4i box() const {
    cv::Vec4i box(Ws_, Hs_, -1, -1);
    for (int y = 0; y < Hs_; ++y) grow_box_by_row(last_.ptr<std::uint8_t>(y), Ws_, y, box);
    return box;
  }
  // Whether the last classify re-tested only the band (for tests: refit_masks).
  bool last_was_band() const { return last_was_band_; }
  // The grid pixels (y Ws + x, ascending) whose side the last classify changed from the one
  // before it; nullptr after the first classify or when more than kMaxTrackedFlips changed.
  const std::vector<int>* flips() const { return flips_known_ ? &flips_ : nullptr; }

 private:
  static constexpr double kRoundingM = 1e-9;  // far above the residuals' rounding (~1e-15 m)
  // flips() lists at most this many (a round changes 0 to ~80 of the band: session 13).
  static constexpr std::size_t kMaxTrackedFlips = 4096;
  const double* point(int x, int y) const {
    return cloud_.points.data() + 3 * (static_cast<std::ptrdiff_t>(y) * step_ * cloud_.width_px +
                                       static_cast<std::ptrdiff_t>(x) * step_);
  }
  bool inlier(const Eigen::Vector3d& n, double d, const double* p, double& distance) const {
    distance = std::abs(n.dot(Eigen::Map<const Eigen::Vector3d>(p)) + d);
    return distance <= threshold_;
  }
  // Every grid pixel's mask bit and the band; with kNorm, the points' largest squared norm
  // (returned; else 0). The plane and threshold in locals: the mask's byte stores may alias any
  // member, which made the compiler reload them per pixel. The same expression as inlier().
  template <bool kNorm>
  double classify_all(const Eigen::Vector3d& n, double d) {
    const Eigen::Vector3d nl = n;
    const double dl = d, threshold = threshold_;
    const int Ws = Ws_, step = step_, W = cloud_.width_px;
    const double* points = cloud_.points.data();
#if TASC_AVX2_DISPATCH
    if (cpu::use_avx2())
      return classify_grid_avx2<kNorm>(points, W, Ws, Hs_, step, nl, dl, threshold, last_, band_);
#endif
    double max_norm2 = 0.0;
    for (int y = 0; y < Hs_; ++y) {
      const int row0 = y * Ws;
      max_norm2 =
          std::max(max_norm2, classify_points<true, kNorm>(
                                  points + 3 * static_cast<std::ptrdiff_t>(y) * step * W, step, Ws,
                                  nl, dl, threshold, kRefitBandM, last_.ptr<std::uint8_t>(y),
                                  [&](int x) { band_.push_back(row0 + x); }));
    }
    return max_norm2;
  }
  void full_pass(const Eigen::Vector3d& n, double d) {
    if (flips_known_) last_.copyTo(before_);  // the flips from a word-by-word comparison after
    band_.clear();
    // max_norm_ is the grid points' own: the first full pass's holds for every later one.
    if (full_pass_done_) {
      classify_all<false>(n, d);
    } else {
      max_norm_ = std::sqrt(classify_all<true>(n, d));
    }
    n_ref_ = n;
    d_ref_ = d;
    full_pass_done_ = true;
    if (flips_known_) note_flips(before_, last_);
  }
  // The pixels where masks a and b (continuous, of one size) differ, 8 bytes at a time
  // (speed: a per-pixel test in the full pass cost 6 % of it).
  void note_flips(const cv::Mat& a, const cv::Mat& b) {
    const std::size_t n = a.total();
    for_each_differing(a.ptr<std::uint8_t>(0), b.ptr<std::uint8_t>(0), n,
                       [&](std::size_t k) { note_flip(static_cast<int>(k)); });
  }
  void band_pass(const Eigen::Vector3d& n, double d) {
    std::uint8_t* m = last_.ptr<std::uint8_t>(0);
    for (int g : band_) {
      double distance;
      const std::uint8_t side = inlier(n, d, point(g % Ws_, g / Ws_), distance) ? 1 : 0;
      if (side != m[g]) note_flip(g);
      m[g] = side;
    }
  }
  void note_flip(int g) {
    if (!flips_known_) return;
    if (flips_.size() < kMaxTrackedFlips) {
      flips_.push_back(g);
    } else {
      flips_known_ = false;
      flips_.clear();
    }
  }

  const PointCloud& cloud_;
  int step_;
  double threshold_;
  int Ws_ = 0, Hs_ = 0;
  cv::Mat last_;           // the last mask
  cv::Mat before_;         // the mask before a full pass (note_flips)
  std::vector<int> band_;  // grid pixels within kRefitBandM of the threshold at the full pass
  Eigen::Vector3d n_ref_ = Eigen::Vector3d::Zero();
  double d_ref_ = 0.0, max_norm_ = 0.0;
  bool full_pass_done_ = false;
  bool last_was_band_ = false;
  bool classified_ = false;   // last_ holds a mask
  std::vector<int> flips_;    // flips()
  bool flips_known_ = false;  // flips_ lists every change of the last classify
};

// The 8 neighbours of a grid pixel, clockwise from the top left (bit k of a neighbourhood mask).
constexpr int kRingDx[8] = {-1, 0, 1, 1, 1, 0, -1, -1}, kRingDy[8] = {-1, -1, -1, 0, 1, 1, 1, 0};

// A component of a mask a flip cuts off or joins is followed by a flood fill of at most this
// many grid pixels (the specks a band flip touches; a larger one is labelled: follow_flips).
constexpr std::size_t kMaxFollowedPx = 1024;

// follow_flips' state: the mask (Ws x Hs, 1 = inlier) and its largest component `region`.
struct FollowedMask {
  std::uint8_t* m;
  std::uint8_t* region;
  int Ws, Hs;
  std::vector<std::uint8_t>& seen;  // Ws x Hs, 0 outside a flood (reset after each)
  std::vector<int>& pixels;         // the last flood's pixels
  // The set neighbours of grid pixel g (bits), and those in the region.
  void neighbours(int g, unsigned& set, unsigned& in_region) const {
    const int x = g % Ws, y = g / Ws;
    set = in_region = 0;
    for (int k = 0; k < 8; ++k) {
      const int nx = x + kRingDx[k], ny = y + kRingDy[k];
      if (nx < 0 || ny < 0 || nx >= Ws || ny >= Hs) continue;
      const int q = ny * Ws + nx;
      if (m[q]) set |= 1u << k;
      if (region[q]) in_region |= 1u << k;
    }
  }
  int neighbour(int g, int k) const { return g + kRingDy[k] * Ws + kRingDx[k]; }
  // Flood fill (8-connected) from `seed` over the pixels with m set and region == in_region,
  // marking them `mark` in seen; stops at a pixel marked otherwise (returns that mark) or beyond
  // kMaxFollowedPx pixels (returns 255); 0 when the component is complete (pixels).
  std::uint8_t flood(int seed, bool in_region, std::uint8_t mark) {
    pixels.clear();
    if (seen[static_cast<std::size_t>(seed)]) return seen[static_cast<std::size_t>(seed)];
    seen[static_cast<std::size_t>(seed)] = mark;
    pixels.push_back(seed);
    int offset[8];  // neighbour(g, k) - g
    for (int k = 0; k < 8; ++k) offset[k] = kRingDy[k] * Ws + kRingDx[k];
    for (std::size_t next = 0; next < pixels.size(); ++next) {
      const int g = pixels[next], x = g % Ws, y = g / Ws;
      // Off the grid's border every neighbour is in it: the same neighbours in the same order
      // without the bounds tests (speed: they were a third of the floods; callgrind, session 19).
      const bool inside = x > 0 && y > 0 && x + 1 < Ws && y + 1 < Hs;
      for (int k = 0; k < 8; ++k) {
        int q = g + offset[k];
        if (!inside) {
          const int nx = x + kRingDx[k], ny = y + kRingDy[k];
          if (nx < 0 || ny < 0 || nx >= Ws || ny >= Hs) continue;
          q = ny * Ws + nx;
        }
        if (!m[q] || (region[q] != 0) != in_region) continue;
        const std::uint8_t s = seen[static_cast<std::size_t>(q)];
        if (s == mark) continue;
        if (s != 0) return s;
        if (pixels.size() == kMaxFollowedPx) return 255;
        seen[static_cast<std::size_t>(q)] = mark;
        pixels.push_back(q);
      }
    }
    return 0;
  }
};

// The set bits of an 8-neighbourhood (kRingDx, kRingDy; not none) 8-connected among themselves
// to its lowest one.
unsigned ring_group(unsigned bits) {
  unsigned reached = bits & (~bits + 1);  // the lowest set bit, then its neighbours while new
  for (unsigned last = 0; last != reached;) {
    last = reached;
    for (int k = 0; k < 8; ++k)
      for (int j = 0; j < 8; ++j)
        if ((reached >> k & 1u) && (bits >> j & 1u) && std::abs(kRingDx[k] - kRingDx[j]) <= 1 &&
            std::abs(kRingDy[k] - kRingDy[j]) <= 1)
          reached |= 1u << j;
  }
  return reached;
}
// Whether the set bits of an 8-neighbourhood are one 8-connected set among themselves (false for
// none).
bool ring_connected(unsigned bits) {
  static const std::array<bool, 256> table = [] {
    std::array<bool, 256> t{};
    for (unsigned b = 1; b < 256; ++b) t[b] = ring_group(b) == b;
    return t;
  }();
  return table[bits & 0xffu];
}

// refit_rounds' next region when a round's inlier mask differs from the last one (`mask`, Ws x
// Hs, whose largest 8-connected component is `region`, `area` grid pixels; no other component
// larger than `runner_up`) in the grid pixels `flips`: the flips followed one by one instead of
// labelling the mask again (a round changes 0 to ~80 pixels of the band; labelling them was a
// third of a round: session 13). Each flip is one of
//  - a region pixel leaving: when its region neighbours are 8-connected among themselves every
//    path through it goes around it (the region stays one component); otherwise each group of
//    them is flood-filled in the region: the groups that end within kMaxFollowedPx are cut off
//    (other components), at most one may not end (the region),
//  - a pixel of another component leaving (that component shrinks or splits),
//  - a pixel joining: the other components it touches (flood-filled, each within
//    kMaxFollowedPx) join it, and all of them the region when it touches the region,
// and the region must stay larger than every other component (strictly: the largest without a
// tie, so the labels' numbering that breaks ties does not matter). Otherwise returns false and
// the caller labels the mask (mask, region, area and runner_up are then partly updated).
// `mask` becomes the new mask (each flip's neighbours are taken as they stand before it);
// `changed`: whether the region changed. `seen`: a buffer (the region's size, all 0; left so).
// `written`, when given, receives each pixel whose region byte it changed, once per change (a
// pixel changed twice is back to its value), followed or not.
bool follow_flips(cv::Mat& mask, const std::vector<int>& flips, std::vector<std::uint8_t>& region,
                  int& area, int& runner_up, bool& changed, std::vector<std::uint8_t>& seen,
                  std::vector<int>* written = nullptr) {
  std::vector<int> pixels, cut;
  FollowedMask f{mask.ptr<std::uint8_t>(0), region.data(), mask.cols, mask.rows, seen, pixels};
  auto set_region = [&region, written](int q, std::uint8_t v) {
    std::uint8_t& r = region[static_cast<std::size_t>(q)];
    if (r == v) return;
    r = v;
    if (written != nullptr) written->push_back(q);
  };
  auto unsee = [&seen](const std::vector<int>& px) {
    for (int q : px) seen[static_cast<std::size_t>(q)] = 0;
  };
  changed = false;
  for (int g : flips) {
    unsigned set = 0, in_region = 0;
    f.neighbours(g, set, in_region);
    const std::size_t gi = static_cast<std::size_t>(g);
    if (f.m[g] && !region[gi]) {  // another component's pixel leaving
      f.m[g] = 0;
      continue;
    }
    if (f.m[g]) {  // a region pixel leaving
      f.m[g] = 0;
      set_region(g, 0);
      --area;
      changed = true;
      if (ring_connected(in_region)) continue;
      if (in_region == 0) return false;  // the region was this pixel
      // Each group of region neighbours flood-filled (mark: its number); complete ones are cut off.
      bool open = false;  // a group that did not end (the region, as far as it is followed)
      std::vector<int> touched;
      std::uint8_t mark = 0;
      for (unsigned rest = in_region; rest != 0;) {
        const unsigned group = ring_group(rest);
        rest &= ~group;
        int k = 0;
        while (!(group >> k & 1u)) ++k;
        const std::uint8_t end = f.flood(f.neighbour(g, k), true, ++mark);
        touched.insert(touched.end(), pixels.begin(), pixels.end());
        if (end == 0) {
          cut.assign(pixels.begin(), pixels.end());
          for (int q : cut) set_region(q, 0);
          area -= static_cast<int>(cut.size());
          runner_up = std::max(runner_up, static_cast<int>(cut.size()));
        } else if (end == 255) {
          if (open) {
            unsee(touched);
            return false;  // two groups that may be two large parts
          }
          open = true;
        }  // else it reached an open group's pixels: the same part
      }
      unsee(touched);
      if (!open) return false;
      continue;
    }
    // joining: the other components among its neighbours flood-filled (one mark).
    int joined = 1;
    std::vector<int> touched;
    for (int k = 0; k < 8; ++k) {
      if (!(set >> k & 1u) || (in_region >> k & 1u)) continue;
      const std::uint8_t end = f.flood(f.neighbour(g, k), false, 1);
      touched.insert(touched.end(), pixels.begin(), pixels.end());
      if (end == 255) {
        unsee(touched);
        return false;
      }
      joined += static_cast<int>(pixels.size());
    }
    unsee(touched);
    f.m[g] = 1;
    if (in_region != 0) {
      set_region(g, 1);
      for (int q : touched) set_region(q, 1);
      area += joined;
      changed = true;
    } else {
      runner_up = std::max(runner_up, joined);
    }
  }
  return area > runner_up;
}

// PointMoments' sums changed by grid pixel g (on the grid of every step-th pixel, Ws wide) that
// a region gained (`added`) or lost.
void change_moments(PointMoments& m, const PointCloud& cloud_cam, std::size_t g, bool added,
                    int step, int Ws) {
  const int W = cloud_cam.width_px;
  const int x = static_cast<int>(g % static_cast<std::size_t>(Ws)),
            y = static_cast<int>(g / static_cast<std::size_t>(Ws));
  const double* p = cloud_cam.points.data() + 3 * (static_cast<std::ptrdiff_t>(y) * step * W +
                                                   static_cast<std::ptrdiff_t>(x) * step);
  const double s = added ? 1.0 : -1.0;
  const double px = p[0], py = p[1], pz = p[2];
  m.sum += s * Eigen::Vector3d(px, py, pz);
  const double xx = px * px, xy = px * py, xz = px * pz, yy = py * py, yz = py * pz, zz = pz * pz;
  m.outer(0, 0) += s * xx, m.outer(0, 1) += s * xy, m.outer(0, 2) += s * xz;
  m.outer(1, 0) += s * xy, m.outer(1, 1) += s * yy, m.outer(1, 2) += s * yz;
  m.outer(2, 0) += s * xz, m.outer(2, 1) += s * yz, m.outer(2, 2) += s * zz;
  if (added)
    ++m.n;
  else
    --m.n;
}

// PointMoments' sums changed by the grid pixels where two regions (table_px on the grid of every
// step-th pixel, Ws x Hs) differ, in ascending order: a pixel of `after` only is added, one of
// `before` only taken out. Compared 8 bytes at a time (a round changes tens to a few thousand
// pixels of a region of ~10^5).
void update_moments(PointMoments& m, const PointCloud& cloud_cam,
                    const std::vector<std::uint8_t>& before, const std::vector<std::uint8_t>& after,
                    int step, int Ws) {
  const std::uint8_t* pa = after.data();
  for_each_differing(before.data(), pa, after.size(),
                     [&](std::size_t g) { change_moments(m, cloud_cam, g, pa[g] != 0, step, Ws); });
}

// A region (0/1 bytes) before follow_flips' changes (`written`: each change once): each byte
// written turned back (a failed follow; refit_rounds then labels the mask).
void undo_writes(std::vector<std::uint8_t>& region, const std::vector<int>& written) {
  for (int g : written) {
    assert(region[static_cast<std::size_t>(g)] <= 1 && "a region holds 0/1 bytes only");
    region[static_cast<std::size_t>(g)] ^= 1;
  }
}

// The pixels follow_flips' changes (`written`: each change of a 0/1 byte once, in any order)
// leave changed: those changed an odd number of times, ascending (written is sorted, then
// compacted to them).
void changed_pixels(std::vector<int>& written) {
  std::sort(written.begin(), written.end());
  std::size_t out = 0;
  for (std::size_t k = 0; k < written.size();) {
    std::size_t j = k + 1;
    while (j < written.size() && written[j] == written[k]) ++j;
    if ((j - k) % 2 == 1) written[out++] = written[k];
    k = j;
  }
  written.resize(out);
}

// update_moments from the pixels follow_flips changed in `after` (`written`, changed_pixels:
// the pixels where after differs from the region before, in ascending order, as update_moments
// takes them).
void update_moments_by(PointMoments& m, const PointCloud& cloud_cam,
                       const std::vector<std::uint8_t>& after, std::vector<int>& written, int step,
                       int Ws) {
  changed_pixels(written);
  for (int g : written)
    change_moments(m, cloud_cam, static_cast<std::size_t>(g),
                   after[static_cast<std::size_t>(g)] != 0, step, Ws);
}

// The least-squares plane of moments m, its normal on the side of `towards`; false when it is not
// a plane in front of the camera (too few points, not finite, d <= 0).
bool fit_moments(const PointMoments& m, const Eigen::Vector3d& towards, Eigen::Vector3d& normal,
                 double& d) {
  if (m.n < kMinSampledInliers) return false;
  normal = m.normal();
  if (normal.dot(towards) < 0.0) normal = -normal;
  d = -normal.dot(m.mean());
  return normal.allFinite() && std::isfinite(d) && d > 0.0;
}

// refit_to_region's rounds on the grid of every step-th pixel (plane.table_px on that grid; step
// 1: full resolution): the least-squares plane of the region's points, then that plane's largest
// connected inlier region on the grid, until the region repeats (a fixed point: the plane is its
// region's least-squares plane, the region is its plane's) or kMaxPlaneRefits rounds. With
// `from_plane` plane's region is first computed from its n_cam, d (plane_regions' region). A
// round whose inlier mask repeats the last one has the same region (its components are not
// labelled again); one that changes a few pixels of it follows them (follow_flips). Returns
// whether a round replaced the plane.
// With `incremental` a round's moments are the last round's updated by the pixels its region
// gained and lost (update_moments; summing the whole region was a third of a round: callgrind,
// session 15) instead of region_moments' sum over the region. The sums then differ from
// region_moments' in their last bits, so the fixed point is confirmed with region_moments' exact
// sums: their plane must give the same mask (RefitMasks reports no flip); otherwise (and for
// every other ending: the cap, a region too small) the rounds are run again without
// `incremental`. Either way the result is the rounds' without it, bit for bit, unless a grid
// point's distance lies within the update's rounding (~1e-15 m) of the threshold in a round before
// the last (the digest checks the sets).
bool refit_rounds(const PointCloud& cloud_cam, CameraPlane& plane, int step,
                  const GroundingOptions& o, bool from_plane, bool incremental = true,
                  RefitTrace* trace = nullptr) {
  const int W = cloud_cam.width_px, H = cloud_cam.height_px;
  const int Ws = (W + step - 1) / step, Hs = (H + step - 1) / step;
  std::optional<CameraPlane> start;  // for the rounds again without `incremental`
  if (incremental) start = plane;
  RefitMasks masks(cloud_cam, step, o.plane_distance_m);
  cv::Mat mask;       // the mask whose largest region plane.table_px is, when known
  int runner_up = 0;  // with `mask`: the largest area of its components other than the region
  std::vector<std::uint8_t> seen;  // follow_flips' buffer
  std::vector<int> written;        // the region pixels follow_flips changed
  if (from_plane) {
    mask.create(Hs, Ws, CV_8U);
    region_of_mask(mask, masks.classify(plane.n_cam, plane.d, mask), step, W, H, false, plane,
                   &runner_up);
  }
  bool refitted = false, fixed_point = false;
  int round = 0;
  PointMoments m;  // with `incremental`: plane.table_px's, updated round by round
  if (incremental) m = region_moments(cloud_cam, plane.table_px, step, Ws, Hs);
  for (; round < kMaxPlaneRefits; ++round) {
    if (!incremental) m = region_moments(cloud_cam, plane.table_px, step, Ws, Hs);
    Eigen::Vector3d normal;
    double d = 0.0;
    if (!fit_moments(m, plane.n_cam, normal, d)) break;
    const cv::Mat& next_mask = masks.classify(normal, d);
    refitted = true;
    // (With `mask`, flips are next_mask's changes from it: the last classify's mask.)
    const std::vector<int>* flips = mask.empty() ? nullptr : masks.flips();
    if (!mask.empty() &&
        (flips != nullptr ? flips->empty()
                          : std::equal(next_mask.datastart, next_mask.dataend, mask.datastart))) {
      plane.n_cam = normal;  // the same mask: the same region
      plane.d = d;
      fixed_point = true;
      break;
    }
    CameraPlane next;
    next.n_cam = normal;
    next.d = d;
    bool same_region = false, followed = false;
    if (flips != nullptr) {
      // The region is followed in place, its changes logged: a failed follow is undone by them
      // and a followed one updates the moments by them (speed: a copy of the region per round
      // and a comparison of the two; callgrind, session 19).
      next.table_px = std::move(plane.table_px);
      written.clear();
      const std::size_t per_px = static_cast<std::size_t>(step) * static_cast<std::size_t>(step);
      int area = static_cast<int>(plane.inliers / per_px);
      bool changed = false;
      if (seen.empty()) seen.assign(static_cast<std::size_t>(Ws) * Hs, 0);
      followed =
          follow_flips(mask, *flips, next.table_px, area, runner_up, changed, seen, &written);
      if (followed) {
        next.inliers = static_cast<std::size_t>(area) * per_px;
        same_region = !changed;
      } else {
        undo_writes(next.table_px, written);
        plane.table_px = std::move(next.table_px);
      }
    }
    if (!followed) {
      region_of_mask(next_mask, masks.box(), step, W, H, false, next, &runner_up);
      same_region = next.table_px == plane.table_px;
    }
    if (incremental && !same_region) {
      if (followed)
        update_moments_by(m, cloud_cam, next.table_px, written, step, Ws);
      else
        update_moments(m, cloud_cam, plane.table_px, next.table_px, step, Ws);
    }
    next.candidates = std::move(plane.candidates);
    plane = std::move(next);
    if (same_region) {
      fixed_point = true;
      break;
    }
    if (!followed) next_mask.copyTo(mask);  // (followed: follow_flips made mask next_mask)
  }
  if (incremental) {
    // The fixed point's plane from region_moments' sums over its region, confirmed by its mask.
    Eigen::Vector3d normal;
    double d = 0.0;
    bool confirmed = false;
    if (trace != nullptr) {
      trace->updated_n = plane.n_cam;
      trace->updated_d = plane.d;
    }
    if (fixed_point && fit_moments(region_moments(cloud_cam, plane.table_px, step, Ws, Hs),
                                   plane.n_cam, normal, d)) {
      confirmed = normal == plane.n_cam && d == plane.d;
      if (!confirmed) {
        masks.classify(normal, d);
        const std::vector<int>* flips = masks.flips();
        confirmed = flips != nullptr && flips->empty();
      }
    }
    if (!confirmed) {
      if (trace != nullptr) trace->summed_again = true;
      plane = std::move(*start);
      return refit_rounds(cloud_cam, plane, step, o, from_plane, false);
    }
    plane.n_cam = normal;
    plane.d = d;
  }
  if (round == kMaxPlaneRefits)
    spdlog::debug(
        "plane refit: {} rounds on every {}. pixel without the region repeating (the "
        "cap kMaxPlaneRefits): the last round's plane is kept",
        kMaxPlaneRefits, step);
  return refitted;
}

// refit_to_region, with `from_plane` from plane's n_cam, d (refit_rounds).
CameraPlane refit_at_full_resolution(const PointCloud& cloud_cam, CameraPlane plane,
                                     const GroundingOptions& o, bool from_plane) {
  const int W = cloud_cam.width_px, H = cloud_cam.height_px;
  // The regions' hull only for the plane returned (the rounds compare regions).
  const bool refitted = refit_rounds(cloud_cam, plane, 1, o, from_plane);
  // (find_support_plane hands its choice over without a hull when it refits.)
  if (refitted || (plane.hull_mask.empty() && plane.inliers > 0))
    region_hull(plane, W, 1, W, H, 0, H);
  else if (plane.hull_mask.empty())
    plane.hull_mask.assign(static_cast<std::size_t>(W) * H, 0);
  return plane;
}
}  // namespace

CameraPlane refit_to_region(const PointCloud& cloud_cam, CameraPlane plane,
                            const GroundingOptions& o) {
  return refit_at_full_resolution(cloud_cam, std::move(plane), o, false);
}

PlaneRowPass plane_row_pass(const double* row, int step, int Ws, const Eigen::Vector3d& n, double d,
                            double threshold_m, double band_m, bool with_band, bool with_norm) {
  PlaneRowPass r;
  r.inlier.assign(static_cast<std::size_t>(Ws), 2);  // (2: a byte the pass did not write)
  auto band = [&](int x) { r.band.push_back(x); };
  std::uint8_t* m = r.inlier.data();
  if (with_band && with_norm)
    r.max_norm2 = classify_points<true, true>(row, step, Ws, n, d, threshold_m, band_m, m, band);
  else if (with_band)
    r.max_norm2 = classify_points<true, false>(row, step, Ws, n, d, threshold_m, band_m, m, band);
  else if (with_norm)
    r.max_norm2 = classify_points<false, true>(row, step, Ws, n, d, threshold_m, band_m, m, band);
  else
    classify_inliers(row, step, Ws, n, d, threshold_m, m);  // (plane_regions' rows)
  return r;
}

PointMoments region_moments_of(const PointCloud& cloud_cam, const std::vector<std::uint8_t>& region,
                               int step) {
  const int Ws = (cloud_cam.width_px + step - 1) / step,
            Hs = (cloud_cam.height_px + step - 1) / step;
  return region_moments(cloud_cam, region, step, Ws, Hs);
}

RefitRoundsResult refit_rounds_result(const PointCloud& cloud_cam, CameraPlane plane, int step,
                                      const GroundingOptions& o, bool from_plane,
                                      bool incremental) {
  RefitRoundsResult r;
  r.refitted = refit_rounds(cloud_cam, plane, step, o, from_plane, incremental, &r.trace);
  r.plane = std::move(plane);
  return r;
}

std::vector<RefitMask> refit_masks(const PointCloud& cloud_cam, int step, double threshold_m,
                                   const std::vector<std::pair<Eigen::Vector3d, double>>& planes) {
  RefitMasks masks(cloud_cam, step, threshold_m);
  cv::Mat mask;
  std::vector<RefitMask> out;
  for (const auto& [n, d] : planes) {
    const cv::Vec4i box = masks.classify(n, d, mask);
    RefitMask& r = out.emplace_back();
    r.mask.assign(mask.datastart, mask.dataend);
    r.box = {box[0], box[1], box[2], box[3]};
    r.band_pass = masks.last_was_band();
    if (const std::vector<int>* flips = masks.flips()) r.flips = *flips;
  }
  return out;
}

CameraPlane plane_with_region_hull(std::vector<std::uint8_t> table_px, int Ws, int step, int W,
                                   int H, int y0, int y1) {
  CameraPlane plane;
  plane.table_px = std::move(table_px);
  region_hull(plane, Ws, step, W, H, y0, y1);
  return plane;
}

MaskComponent largest_mask_component(const std::vector<std::uint8_t>& mask, int Ws, int Hs) {
  cv::Vec4i box(Ws, Hs, -1, -1);
  for (int y = 0; y < Hs; ++y)
    grow_box_by_row(mask.data() + static_cast<std::ptrdiff_t>(y) * Ws, Ws, y, box);
  MaskComponent c;
  c.region.assign(mask.size(), 0);
  c.area = largest_component(mask.data(), static_cast<std::size_t>(Ws), box, c.region.data(), Ws,
                             c.runner_up);
  return c;
}

std::vector<FollowedRegion> followed_regions(int Ws, int Hs,
                                             const std::vector<std::vector<std::uint8_t>>& masks) {
  std::vector<FollowedRegion> out;
  cv::Mat last;
  CameraPlane plane;
  int runner_up = 0;
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(Ws) * Hs, 0);  // refit_rounds': one
  for (const std::vector<std::uint8_t>& m : masks) {
    cv::Mat next = cv::Mat(Hs, Ws, CV_8U, const_cast<std::uint8_t*>(m.data())).clone();
    FollowedRegion& r = out.emplace_back();
    if (!last.empty()) {
      std::vector<int> flips;
      for (int g = 0; g < Ws * Hs; ++g)
        if (last.data[g] != next.data[g]) flips.push_back(g);
      std::vector<std::uint8_t> region = plane.table_px;
      int area = static_cast<int>(plane.inliers);
      bool changed = false;
      std::vector<int> written;
      r.followed = follow_flips(last, flips, region, area, runner_up, changed, seen, &written);
      r.seen_clean = std::all_of(seen.begin(), seen.end(), [](std::uint8_t v) { return v == 0; });
      r.writes = written.size();
      if (!r.followed) {
        undo_writes(region, written);
        r.undone = region == plane.table_px;
      }
      changed_pixels(written);
      r.changed_px = std::move(written);
      if (r.followed) {
        plane.table_px = std::move(region);
        plane.inliers = static_cast<std::size_t>(area);
      }
    }
    if (!r.followed) {
      cv::Vec4i box(Ws, Hs, -1, -1);
      for (int y = 0; y < Hs; ++y) grow_box_by_row(next.ptr<std::uint8_t>(y), Ws, y, box);
      plane = CameraPlane{};
      region_of_mask(next, box, 1, Ws, Hs, false, plane, &runner_up);
    }
    r.region = plane.table_px;
    last = next;
  }
  return out;
}

std::optional<CameraPlane> find_support_plane(const PointCloud& cloud_cam,
                                              const CameraModel& camera,
                                              const std::optional<Eigen::Vector3d>& up_cam,
                                              const std::vector<std::uint8_t>& exclude,
                                              const GroundingOptions& o) {
  const int W = cloud_cam.width_px, H = cloud_cam.height_px;
  const int stride = std::max(1, o.plane_stride_px);  // this camera's (pixel_options_for_camera)
  std::vector<int> sample;                            // pixel indices
  for (int v = 0; v < H; v += stride)
    for (int u = 0; u < W; u += stride) {
      const int i = v * W + u;
      if (!std::isfinite(cloud_cam.points(2, i))) continue;
      if (!exclude.empty() && exclude[static_cast<std::size_t>(i)]) continue;
      sample.push_back(i);
    }
  if (sample.size() < kMinSampledInliers) return std::nullopt;
  // PCL's RANSAC draws with its own fixed-seed generator (SampleConsensusModel(random = false));
  // our seed permutes the input order, which changes the draws deterministically.
  Rng rng(o.seed);
  for (std::size_t k = sample.size() - 1; k > 0; --k)
    std::swap(sample[k],
              sample[static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(k)))]);
  const std::size_t min_inliers =
      std::max(kMinSampledInliers, static_cast<std::size_t>(std::ceil(
                                       o.plane_min_fraction * static_cast<double>(sample.size()))));

  // Sequential RANSAC on the sample (each round removes its sampled inliers), then every plane's
  // full-resolution region in one pass; a plane without a region does not count, and more are
  // drawn (the rounds do not depend on the regions, so this is plane-by-plane order).
  // The candidates' regions and their support evidence on the evidence grid (every estride-th
  // pixel); only the chosen plane's region at full resolution (speed: docs/perception.md).
  const int estride = std::max(1, o.plane_evidence_stride_px);
  const std::size_t wanted = static_cast<std::size_t>(std::max(1, o.plane_candidates));
  std::vector<CameraPlane> candidates;
  bool exhausted = false;
  while (candidates.size() < wanted && !exhausted) {
    std::vector<std::pair<Eigen::Vector3d, double>> planes;
    while (candidates.size() + planes.size() < wanted) {
      const auto nd = ransac_plane(cloud_cam, sample, up_cam, min_inliers, o);
      if (!nd) {
        exhausted = true;
        break;
      }
      planes.push_back(*nd);
    }
    auto regs = plane_regions(cloud_cam, planes, estride, o);
    for (CameraPlane& c : regs)
      if (c.inliers > 0) candidates.push_back(std::move(c));
  }
  if (candidates.empty()) return std::nullopt;

  const std::vector<std::uint8_t> duplicate =
      same_surface_duplicates(cloud_cam, candidates, estride, o);
  const std::vector<std::size_t> supported =
      support_evidence(cloud_cam, camera, candidates, duplicate, estride, o);
  // Most supported points; ties (an empty table: none) go to the larger region, then the first.
  std::size_t best = 0;
  while (duplicate[best]) ++best;  // the largest candidate is never a duplicate
  for (std::size_t k = best + 1; k < candidates.size(); ++k) {
    if (duplicate[k]) continue;
    if (supported[k] > supported[best] ||
        (supported[k] == supported[best] && candidates[k].inliers > candidates[best].inliers))
      best = k;
  }
  // The chosen plane's region at full resolution (the grid region's plane: the same n, d).
  // With the refit its hull is the refitted region's (refit_to_region adds it).
  // With the refit, its rounds run on the evidence grid first (from the candidate's grid region)
  // and then at full resolution from the grid's plane: full-resolution rounds cost four times a
  // grid round, and from the grid's plane 1 to 7 of them reach a region that repeats (from the
  // candidate's plane 2 to 10).
  CameraPlane chosen;
  if (o.plane_refit) {
    CameraPlane grid;
    grid.n_cam = candidates[best].n_cam;
    grid.d = candidates[best].d;
    grid.table_px = candidates[best].table_px;
    refit_rounds(cloud_cam, grid, estride, o, false);
    chosen.n_cam = grid.n_cam;  // its full-resolution region first (refit_rounds)
    chosen.d = grid.d;
    chosen = refit_at_full_resolution(cloud_cam, std::move(chosen), o, true);
  } else {
    chosen = std::move(
        plane_regions(cloud_cam, {{candidates[best].n_cam, candidates[best].d}}, 1, o).front());
  }
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const CameraPlane& c = k == best ? chosen : candidates[k];
    PlaneCandidate e;
    e.n_cam = c.n_cam;
    e.d_m = c.d;
    e.region_px = c.inliers;
    e.supported_px =
        supported[k] * static_cast<std::size_t>(estride) * static_cast<std::size_t>(estride);
    e.chosen = k == best;
    e.same_surface_as_larger = duplicate[k] != 0;
    chosen.candidates.push_back(e);
  }
  chosen.noise_m = region_noise_m(cloud_cam, chosen, estride);
  return chosen;
}

bool inside_hull(const std::vector<Eigen::Vector2d>& hull_px, const Eigen::Vector2d& uv) {
  if (hull_px.size() < 3) return false;
  // Convex polygon (either orientation): inside when all edge cross products share a sign (zero
  // ones do not count). Which edge comes first does not matter, so the closing edge (last vertex
  // to first) is tested first and the others follow without an index modulo (speed: a division
  // per edge in a test called per pixel and per sample point; the same products, the same answer).
  bool pos = false, neg = false;
  const Eigen::Vector2d* a = &hull_px.back();
  for (const Eigen::Vector2d& b : hull_px) {
    const double c = (b.x() - a->x()) * (uv.y() - a->y()) - (b.y() - a->y()) * (uv.x() - a->x());
    pos |= c > 0.0;
    neg |= !(c >= 0.0);  // NaN counts as negative, as it always has
    if (pos && neg) return false;
    a = &b;
  }
  return true;
}

}  // namespace tasc::perception_detail
