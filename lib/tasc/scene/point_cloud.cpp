#include "tasc/scene/point_cloud.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <vector>

#include "tasc/core/cpu_features.hpp"
#include "tasc/core/error.hpp"

#if TASC_AVX2_DISPATCH
#include <immintrin.h>
#endif

namespace tasc {

namespace {

constexpr const char* kSource = "<depth>";

void check_options(const DepthToCloudOptions& o) {
  if (!std::isfinite(o.min_depth_m) || !std::isfinite(o.max_depth_m) || o.min_depth_m < 0.0 ||
      o.min_depth_m > o.max_depth_m) {
    throw InputError(kSource, "depth range", "expected 0 <= min_depth_m <= max_depth_m, finite");
  }
}

bool valid_depth(std::uint16_t raw, double z, const DepthToCloudOptions& o) {
  return raw != 0 && std::isfinite(z) && z >= o.min_depth_m && z <= o.max_depth_m;
}

#if TASC_AVX2_DISPATCH
// One row of the organized cloud (depth_to_cloud's loop), 4 pixels per AVX2 step: z = raw / scale
// (a correctly rounded division in each lane, as the scalar one), the validity test raw in
// [raw_lo, raw_end) on the integers, x = xn z, y = yn z, NaN where invalid, the three lanes
// interleaved into the points' x, y, z order: the same doubles as the scalar loop (speed: ~20
// instructions a pixel, a sixtieth of a capture's grounding; callgrind, session 18). Returns the
// number of pixels done (a multiple of 4); the caller does the rest.
__attribute__((target("avx2"))) int organized_row_avx2(const std::uint16_t* raw, int w,
                                                       double scale, std::uint32_t raw_lo,
                                                       std::uint32_t raw_end, const double* xn,
                                                       double yn, double* pts) {
  const __m256d scale4 = _mm256_set1_pd(scale), yn4 = _mm256_set1_pd(yn),
                nan4 = _mm256_set1_pd(std::numeric_limits<double>::quiet_NaN());
  // raw >= raw_lo as raw > raw_lo - 1, raw < raw_end (both within [0, 65536]: signed compares)
  const __m128i below = _mm_set1_epi32(static_cast<int>(raw_lo) - 1),
                end = _mm_set1_epi32(static_cast<int>(raw_end));
  int u = 0;
  for (; u + 4 <= w; u += 4, pts += 12) {
    const __m128i r32 =
        _mm_cvtepu16_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(raw + u)));
    const __m128i ok32 = _mm_and_si128(_mm_cmpgt_epi32(r32, below), _mm_cmpgt_epi32(end, r32));
    const __m256d ok = _mm256_castsi256_pd(_mm256_cvtepi32_epi64(ok32));
    const __m256d z = _mm256_div_pd(_mm256_cvtepi32_pd(r32), scale4);
    const __m256d X = _mm256_blendv_pd(nan4, _mm256_mul_pd(_mm256_loadu_pd(xn + u), z), ok);
    const __m256d Y = _mm256_blendv_pd(nan4, _mm256_mul_pd(yn4, z), ok);
    const __m256d Z = _mm256_blendv_pd(nan4, z, ok);
    // (x0 y0 | x2 y2), (z0 x1 | z2 x3), (y1 z1 | y3 z3), then the halves in point order
    const __m256d xy = _mm256_unpacklo_pd(X, Y), zx = _mm256_shuffle_pd(Z, X, 0xA),
                  yz = _mm256_shuffle_pd(Y, Z, 0xF);
    _mm256_storeu_pd(pts, _mm256_permute2f128_pd(xy, zx, 0x20));      // x0 y0 z0 x1
    _mm256_storeu_pd(pts + 4, _mm256_permute2f128_pd(yz, xy, 0x30));  // y1 z1 x2 y2
    _mm256_storeu_pd(pts + 8, _mm256_permute2f128_pd(zx, yz, 0x31));  // z2 x3 y3 z3
  }
  return u;
}
#endif

}  // namespace

Eigen::Vector3d back_project(const CameraModel& c, double u, double v, double z) {
  const double fx = c.K(0, 0), fy = c.K(1, 1), s = c.K(0, 1), cx = c.K(0, 2), cy = c.K(1, 2);
  const double yn = (v - cy) / fy;
  const double xn = (u - cx - s * yn) / fx;
  return Eigen::Vector3d(xn * z, yn * z, z);
}

Eigen::Vector2d project_to_pixel(const CameraModel& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d h = c.K * p;
  return Eigen::Vector2d(h.x() / h.z(), h.y() / h.z());
}

PointCloud depth_to_cloud(const DepthImage& depth, const CameraModel& camera, const RgbImage* rgb,
                          const DepthToCloudOptions& options) {
  check_options(options);
  if (depth.width_px != camera.width_px || depth.height_px != camera.height_px ||
      depth.raw.size() != static_cast<std::size_t>(std::max(0, depth.width_px)) *
                              static_cast<std::size_t>(std::max(0, depth.height_px))) {
    throw InputError(kSource, "image size",
                     "depth image does not match the camera's " + std::to_string(camera.width_px) +
                         " x " + std::to_string(camera.height_px));
  }
  if (!(depth.depth_scale > 0.0) || !std::isfinite(depth.depth_scale)) {
    throw InputError(kSource, "depth_scale", "expected a positive number of units per metre");
  }
  const bool colour = options.with_rgb && rgb != nullptr && !rgb->rgb.empty();
  if (colour && (rgb->width_px != depth.width_px || rgb->height_px != depth.height_px ||
                 rgb->rgb.size() != 3 * depth.raw.size())) {
    throw InputError("<rgb>", "image size", "RGB image does not match the depth image");
  }
  if (options.frame == CloudFrame::kWorld && !camera.world_from_cam) {
    throw InputError(kSource, "camera/world_from_cam", "a world-frame cloud needs the camera pose");
  }
  const int w = depth.width_px, h = depth.height_px;
  const std::size_t n_px = depth.raw.size();
  std::size_t n = n_px;
  if (!options.organized) {
    n = 0;
    for (std::size_t i = 0; i < n_px; ++i)
      n += valid_depth(depth.raw[i], depth.raw[i] / depth.depth_scale, options);
  }
  PointCloud cloud;
  cloud.organized = options.organized;
  cloud.width_px = w;
  cloud.height_px = h;
  cloud.frame = "cam";
  cloud.points.resize(3, static_cast<Eigen::Index>(n));
  cloud.pixel_index.resize(n);
  if (colour) cloud.rgb.resize(3, static_cast<Eigen::Index>(n));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // back_project's normalized coordinates: y_n per row; without skew (s = 0, the usual case)
  // x_n = (u - cx) / fx per column (u - cx - s y_n with s y_n = +-0): the same numbers.
  const double fx = camera.K(0, 0), fy = camera.K(1, 1), skew = camera.K(0, 1), cx = camera.K(0, 2),
               cy = camera.K(1, 2);
  // x_n per column, for each row (computed once when there is no skew).
  std::vector<double> xn_of_column(static_cast<std::size_t>(w));
  const auto fill_xn = [&](double yn) {
    for (int u = 0; u < w; ++u)
      xn_of_column[static_cast<std::size_t>(u)] =
          skew == 0.0 ? (u - cx) / fx : (u - cx - skew * yn) / fx;
  };
  if (skew == 0.0) fill_xn(0.0);
  // Row by row through raw pointers (the points' columns are contiguous: x, y, z).
  double* pts = cloud.points.data();
  std::uint32_t* index = cloud.pixel_index.data();
  std::uint8_t* rgb_out = colour ? cloud.rgb.data() : nullptr;
  // Locals: the stores through `pts` could alias the options' doubles (reloaded per pixel).
  const double scale = depth.depth_scale;
  DepthToCloudOptions range;
  range.min_depth_m = options.min_depth_m;
  range.max_depth_m = options.max_depth_m;
  const bool organized = options.organized;
  if (organized) {
    // valid_depth(raw, raw / scale) is raw in [raw_lo, raw_hi], raw != 0: raw / scale is finite
    // for a positive finite scale and does not decrease with raw (a correctly rounded division),
    // so the bounds are the first raw at or above min_depth_m and the last at or below
    // max_depth_m, found by bisection with the same test (speed: three double tests per pixel).
    const auto first_raw = [&](auto&& at_or_above) {  // the first raw value (0 .. 65536) for which
      std::uint32_t lo = 0, hi = 65536;               // at_or_above(raw / scale) holds
      while (lo < hi) {
        const std::uint32_t mid = (lo + hi) / 2;
        if (at_or_above(static_cast<std::uint16_t>(mid) / scale))
          hi = mid;
        else
          lo = mid + 1;
      }
      return lo;
    };
    const std::uint32_t raw_lo =
        std::max<std::uint32_t>(1, first_raw([&](double z) { return z >= range.min_depth_m; }));
    const std::uint32_t raw_end = first_raw([&](double z) { return z > range.max_depth_m; });
    // Every pixel is a point, in pixel order: the index is the pixel's and the colours are the
    // image's bytes as they are (speed: a per-byte copy and index store per pixel, whose byte
    // stores made the compiler reload the loop's pointers, were a third of the function,
    // callgrind, session 14).
    std::iota(cloud.pixel_index.begin(), cloud.pixel_index.end(), std::uint32_t{0});
    if (colour) std::memcpy(rgb_out, rgb->rgb.data(), 3 * n_px);
    for (int v = 0; v < h; ++v) {
      const double yn = (v - cy) / fy;
      if (skew != 0.0) fill_xn(yn);
      const std::uint16_t* raw_row = depth.raw.data() + static_cast<std::size_t>(v) * w;
      const double* xn_row = xn_of_column.data();
      int u = 0;
#if TASC_AVX2_DISPATCH
      if (cpu::use_avx2()) {
        u = organized_row_avx2(raw_row, w, scale, raw_lo, raw_end, xn_row, yn, pts);
        pts += 3 * static_cast<std::ptrdiff_t>(u);
      }
#endif
      for (; u < w; ++u, pts += 3) {
        const std::uint16_t raw = raw_row[u];
        const double z = raw / scale;
        if (raw >= raw_lo && raw < raw_end) {  // valid_depth(raw, z, range)
          pts[0] = xn_row[u] * z;              // back_project(camera, u, v, z)
          pts[1] = yn * z;
          pts[2] = z;
        } else {
          pts[0] = pts[1] = pts[2] = nan;
        }
      }
    }
  }
  for (int v = 0; v < h && !organized; ++v) {
    const double yn = (v - cy) / fy;
    if (skew != 0.0) fill_xn(yn);
    const std::size_t row = static_cast<std::size_t>(v) * w;
    const std::uint16_t* raw_row = depth.raw.data() + row;
    for (int u = 0; u < w; ++u) {
      const std::uint16_t raw = raw_row[u];
      const double z = raw / scale;
      const bool ok = valid_depth(raw, z, range);
      if (!ok && !organized) continue;
      if (ok) {
        const double xn = xn_of_column[static_cast<std::size_t>(u)];
        pts[0] = xn * z;  // back_project(camera, u, v, z)
        pts[1] = yn * z;
        pts[2] = z;
      } else {
        pts[0] = pts[1] = pts[2] = nan;
      }
      pts += 3;
      const std::size_t i = row + static_cast<std::size_t>(u);
      *index++ = static_cast<std::uint32_t>(i);
      if (rgb_out) {
        for (int c = 0; c < 3; ++c) rgb_out[c] = rgb->rgb[3 * i + static_cast<std::size_t>(c)];
        rgb_out += 3;
      }
    }
  }
  if (options.frame == CloudFrame::kWorld)
    return transform_cloud(cloud, *camera.world_from_cam, "world");
  return cloud;
}

PointCloud depth_to_cloud(const Scene& scene, const DepthToCloudOptions& options) {
  try {
    return depth_to_cloud(scene.depth, scene.camera, &scene.rgb, options);
  } catch (const InputError& e) {
    // Name the scene instead of the placeholder source.
    const std::string src = scene.folder.empty() ? e.source() : scene.folder.string();
    throw InputError(src, e.field(), e.problem());
  }
}

PointCloud transform_cloud(const PointCloud& cloud, const Pose& b_from_a,
                           const std::string& new_frame) {
  PointCloud out = cloud;
  // NaN columns stay NaN: R * NaN + t is NaN in every coordinate.
  out.points = (b_from_a.linear() * cloud.points).colwise() + b_from_a.translation();
  out.frame = new_frame;
  return out;
}

DepthStats depth_stats(const DepthImage& depth, const DepthToCloudOptions& options) {
  check_options(options);
  DepthStats s;
  for (std::uint16_t raw : depth.raw) {
    const double z = raw / depth.depth_scale;
    if (!valid_depth(raw, z, options)) continue;
    if (s.valid_px == 0 || z < s.min_depth_m) s.min_depth_m = z;
    if (s.valid_px == 0 || z > s.max_depth_m) s.max_depth_m = z;
    ++s.valid_px;
  }
  return s;
}

}  // namespace tasc
