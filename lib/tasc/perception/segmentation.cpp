// Geometric segmentation of the points above the table: connected components of the organized
// cloud where two candidate pixels are linked unless a cue says they belong to different
// surfaces: a depth discontinuity (occlusion boundary between objects), a concave crease of the
// smoothed normals (where two touching objects meet; optional) or a strong colour edge
// (optional). Plain Euclidean clustering merges touching objects (pitfalls.md); these cues
// separate most of them.
//
// Links are tested between each pixel and every pixel within `link_radius_px` in the image (not
// only its 4 neighbours, as PCL's OrganizedConnectedComponentSegmentation does): a thin rim (a
// 3 mm cup wall is under 2 px) loses about half its readings to edge dropouts, and 4-neighbour
// connectivity breaks it into arcs that are then lost or shift the object's box. Bridging holes
// of up to link_radius_px - 1 pixels keeps such rims whole; the depth cut is not widened with the
// pixel distance, so a wider window never links across an occlusion boundary that the 4-neighbour
// test would cut. Union-find over the links; labels are numbered in pixel order (deterministic).
#include <pcl/features/integral_image_normal.h>
#include <pcl/point_types.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "tasc/core/math_constants.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace tasc::perception_detail {

namespace {

// Disjoint sets over crop-local indices with path halving; the smaller index becomes the root,
// so the final labels do not depend on the order links are found in (a root is its component's
// smallest index). Pixels that are not candidates have parent kNotCandidate and are never looked
// up.
constexpr int kNotCandidate = -1;
struct DisjointSets {
  // Not value-initialised (every entry is written below; zeroing the crop first was a memset of
  // its size per call, callgrind, session 15).
  std::unique_ptr<int[]> parent;
  // One set per candidate pixel of the crop.
  DisjointSets(const CandidateCrop& c, const std::vector<std::uint8_t>& candidate)
      : parent(new int[static_cast<std::size_t>(c.cw) * static_cast<std::size_t>(c.ch)]) {
    // (The crop's size in locals: an int store may alias c, so the loop reloaded c.cw per pixel
    // and was not vectorised; callgrind, session 17.)
    const int cw = c.cw, ch = c.ch;
    for (int y = 0; y < ch; ++y) {
      const std::uint8_t* cand = candidate.data() + c.full(0, y);
      int* p = parent.get() + static_cast<std::ptrdiff_t>(y) * cw;
      for (int x = 0; x < cw; ++x) p[x] = cand[x] ? y * cw + x : kNotCandidate;
    }
  }
  int find(int a) {
    while (parent[static_cast<std::size_t>(a)] != a) {
      parent[static_cast<std::size_t>(a)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
      a = parent[static_cast<std::size_t>(a)];
    }
    return a;
  }
  // Joins two different roots; returns the root of the union (the smaller).
  int unite_roots(int ra, int rb) {
    if (ra < rb) {
      parent[static_cast<std::size_t>(rb)] = ra;
      return ra;
    }
    parent[static_cast<std::size_t>(ra)] = rb;
    return rb;
  }
};
}  // namespace

namespace {

// Smoothed normals of the crop (PCL integral images), for the optional normal cut.
pcl::PointCloud<pcl::Normal> crop_normals(const PointCloud& cloud_cam, const CandidateCrop& c,
                                          const GroundingOptions& options) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>(
      static_cast<std::uint32_t>(c.cw), static_cast<std::uint32_t>(c.ch)));
  pc->is_dense = false;
  for (int j = 0; j < c.cw * c.ch; ++j) {
    const int i = c.full(j);
    pcl::PointXYZ& p = (*pc)[static_cast<std::size_t>(j)];
    if (std::isfinite(cloud_cam.points(2, i))) {
      p.x = static_cast<float>(cloud_cam.points(0, i));
      p.y = static_cast<float>(cloud_cam.points(1, i));
      p.z = static_cast<float>(cloud_cam.points(2, i));
    } else {
      p.x = p.y = p.z = nan;
    }
  }
  pcl::PointCloud<pcl::Normal> normals;
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(ne.AVERAGE_3D_GRADIENT);
  ne.setMaxDepthChangeFactor(static_cast<float>(options.depth_jump_ratio));
  ne.setNormalSmoothingSize(static_cast<float>(options.normal_smoothing_px));
  ne.setViewPoint(0.0f, 0.0f, 0.0f);
  ne.setInputCloud(pc);
  ne.compute(normals);
  return normals;
}

}  // namespace

std::optional<CandidateCrop> candidate_crop(const std::vector<std::uint8_t>& candidate,
                                            int width_px, int height_px, int margin_px) {
  const int W = width_px, H = height_px;
  // OpenCV's bounding box of a mask's non-zero pixels (each row is scanned only outside the box
  // of the rows before it, a word at a time; a per-byte scan of the whole frame cost 1 % of a
  // real frame's grounding over the calls per frame).
  const cv::Rect box =
      cv::boundingRect(cv::Mat(H, W, CV_8U, const_cast<std::uint8_t*>(candidate.data())));
  if (box.width <= 0 || box.height <= 0) return std::nullopt;
  const int u_min = box.x, v_min = box.y, u_max = box.x + box.width - 1,
            v_max = box.y + box.height - 1;
  CandidateCrop c;
  c.W = W;
  c.u0 = std::max(0, u_min - margin_px);
  c.v0 = std::max(0, v_min - margin_px);
  c.cw = std::min(W - 1, u_max + margin_px) - c.u0 + 1;
  c.ch = std::min(H - 1, v_max + margin_px) - c.v0 + 1;
  return c;
}

std::vector<int> label_areas(const int* labels, std::size_t n, int n_labels) {
  std::vector<int> area(static_cast<std::size_t>(std::max(0, n_labels)), 0);
  for (std::size_t i = 0; i < n;) {
    const int l = labels[i];
    std::size_t j = i + 1;
#if defined(__SSE2__)
    // A run's labels 4 at a time (the same run ends: integers; speed: label images are long runs,
    // callgrind, session 14).
    const __m128i run = _mm_set1_epi32(l);
    for (; j + 4 <= n; j += 4) {
      const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(labels + j));
      if (_mm_movemask_epi8(_mm_cmpeq_epi32(v, run)) != 0xffff) break;
    }
#endif
    while (j < n && labels[j] == l) ++j;
    area[static_cast<std::size_t>(l)] += static_cast<int>(j - i);
    i = j;
  }
  return area;
}

std::vector<int> segment_candidates(const PointCloud& cloud_cam,
                                    const std::vector<std::uint8_t>& candidate,
                                    const GroundingOptions& options) {
  const int W = cloud_cam.width_px, H = cloud_cam.height_px;
  std::vector<int> out(static_cast<std::size_t>(W) * H, -1);
  // Work on the candidates' bounding box (plus a margin for the normal window) only: per-frame
  // full-image buffers cost more in page faults than the segmentation itself.
  const bool use_normals = options.normal_angle_deg > 0.0 && options.normal_angle_deg < 180.0;
  const int margin = use_normals ? static_cast<int>(std::ceil(options.normal_smoothing_px)) + 1 : 0;
  const std::optional<CandidateCrop> crop = candidate_crop(candidate, W, H, margin);
  if (!crop) return out;
  const CandidateCrop& c = *crop;
  const int cw = c.cw, ch = c.ch;
  const pcl::PointCloud<pcl::Normal> normals =
      use_normals ? crop_normals(cloud_cam, c, options) : pcl::PointCloud<pcl::Normal>();
  const double cos_normal = std::cos(options.normal_angle_deg * kPi / 180.0);
  const bool use_colour = options.colour_distance > 0.0 && cloud_cam.has_rgb();

  // Disjoint sets over the crop (crop index j = y cw + x is image pixel c.full(x, y)).
  DisjointSets sets(c, candidate);
  // The link test between two candidate pixels (crop indices ja, jb; image indices a, b).
  auto linked = [&](int ja, int jb, std::size_t a, std::size_t b) {
    if (depth_step(cloud_cam.points(2, static_cast<Eigen::Index>(a)),
                   cloud_cam.points(2, static_cast<Eigen::Index>(b)), options))
      return false;
    if (use_colour) {
      const Eigen::Vector3d ca = cloud_cam.rgb.col(static_cast<Eigen::Index>(a)).cast<double>(),
                            cb = cloud_cam.rgb.col(static_cast<Eigen::Index>(b)).cast<double>();
      if ((ca - cb).norm() > options.colour_distance) return false;
    }
    if (use_normals) {
      const pcl::Normal& na = normals[static_cast<std::size_t>(ja)];
      const pcl::Normal& nb = normals[static_cast<std::size_t>(jb)];
      if (std::isfinite(na.normal_x) && std::isfinite(nb.normal_x)) {
        const Eigen::Vector3d pa = cloud_cam.points.col(static_cast<Eigen::Index>(a)),
                              pb = cloud_cam.points.col(static_cast<Eigen::Index>(b));
        const Eigen::Vector3d ea = na.getNormalVector3fMap().cast<double>(),
                              eb = nb.getNormalVector3fMap().cast<double>();
        // Concave (LCCP's criterion: convex when (n_a - n_b) . (p_a - p_b) > 0) and sharp.
        if (ea.dot(eb) < cos_normal && (ea - eb).dot(pa - pb) < 0.0) return false;
      }
    }
    return true;
  };

  // Each unordered pair once: the forward half of the (2r+1)^2 window (same row to the right,
  // then the rows below), restricted to the disc of radius r.
  const int r = std::max(1, options.link_radius_px);
  struct Offset {
    int dx, dy, crop, image;
  };
  std::vector<Offset> window, front;  // front: each window row's rightmost offset
  for (int dy = 0; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx)
      if ((dy > 0 || dx > 0) && dx * dx + dy * dy <= r * r)
        window.push_back({dx, dy, dy * cw + dx, dy * W + dx});
    front.push_back(window.back());
  }
  // A pair is tested only when its pixels are not joined yet (the partition, and so the labels,
  // are those of testing every pair):
  // * the root of the pixel is kept (ra; unite makes the smaller root the root), and a neighbour
  //   whose parent is that root is joined without a find;
  // * when every candidate of the previous pixel's window was joined with it (`clean`: no link
  //   failed there) and this pixel is one of them, only the offsets that the window gains by the
  //   step to the right (each row's rightmost, `front`) can hold a pixel not joined yet: 5 of 24
  //   pairs at radius 4, 3 of 6 at radius 2. Inside a surface most pixels are such.
  // The candidates of each crop row come from the candidate mask, skipping 8 non-candidates at
  // a time (for_each_set; the same pixels in the same order: the scan of the crop's
  // non-candidates, most of its pixels, was most of the stage, callgrind, session 17).
  for (int y = 0; y < ch; ++y) {
    const std::size_t row = c.full(0, y);
    bool clean = false;  // the previous pixel's window all joined with it
    int ra = -1;         // the previous, then this pixel's root
    int last = -2;       // the previous candidate's x
    for_each_set(candidate.data() + row, cw, [&](int x) {
      const int ja = y * cw + x;
      if (x != last + 1) clean = false;  // a non-candidate between
      last = x;
      const bool inside = x >= r && x + r < cw && y + r < ch;  // every offset within the crop
      const bool shifted = clean && inside;  // (the previous pixel's window may be cut at x < 0)
      if (!shifted) ra = sets.find(ja);
      clean = true;
      for (const Offset& d : shifted ? front : window) {
        if (!inside && (x + d.dx < 0 || x + d.dx >= cw || y + d.dy >= ch)) continue;
        const int jb = ja + d.crop;
        const int pb = sets.parent[static_cast<std::size_t>(jb)];
        if (pb == ra || pb == kNotCandidate) continue;
        const int rb = sets.find(jb);
        if (rb == ra) continue;
        const std::size_t a = row + static_cast<std::size_t>(x);
        if (!linked(ja, jb, a,
                    static_cast<std::size_t>(static_cast<std::ptrdiff_t>(a) + d.image))) {
          clean = false;
          continue;
        }
        ra = sets.unite_roots(ra, rb);
      }
    });
  }
  // Labels 0, 1, ... in order of each component's first pixel, which is its root (its smallest
  // index). In ascending order every parent (not larger than its child) already holds its label:
  // parent[j] becomes a root's new label or its parent's label.
  int next = 0;
  for (int y = 0; y < ch; ++y) {
    const std::size_t row = c.full(0, y);
    int* parent = sets.parent.get() + static_cast<std::ptrdiff_t>(y) * cw;
    for_each_set(candidate.data() + row, cw, [&](int x) {
      const int j = y * cw + x, p = parent[x];
      parent[x] = p == j ? next++ : sets.parent[static_cast<std::size_t>(p)];
      out[row + static_cast<std::size_t>(x)] = parent[x];
    });
  }
  return out;
}

}  // namespace tasc::perception_detail
