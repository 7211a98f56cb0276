// Frames we do not have, made from the five real captures (real_frames.hpp): the same camera
// mirrored left-right, cropped (the table filling more of the view), relit (gain and offset on
// the colour, clipped), re-noised at the RealSense depth noise level, stored in a finer depth
// unit, resampled (a 320x240 and a 1280x960 camera), rolled about the optical axis (10 and 20 deg
// either way; a quarter turn either way and a half turn, exact permutations of the pixels) and in
// the RealSense's 848x480 and 1280x720 modes. Each is a physically valid RGB-D
// frame with its own intrinsics, and the hand annotations are carried over by the same pixel map
// (not re-annotated, not taken from the code's output): every answer of the real-capture test must
// hold, the known shortfalls included (asserted both ways, so a transform that fixes one shows
// too). An answer that changes under a mirror is an order dependence or an asymmetric rule; under
// a crop or a resampling, a rule tied to the image size rather than to the scene.
// docs/perception.md, "Frames we do not have". Skipped when ../shared/real-captures is absent.
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Geometry>

#include "real_frames.hpp"
#include "tasc/core/rng.hpp"

namespace {

using tasc::GroundedObject;
using tasc::Scene;
using tasc::test::Frame;
using tasc::test::Listed;
using tasc::test::PixelBox;

// A transform: the new frame, and where a pixel (u, v) of the original lands in it.
struct Unseen {
  std::string name;
  std::function<Scene(const Scene&)> frame;
  std::function<std::array<int, 2>(int u, int v, const Scene& original)> pixel;
};

std::array<int, 2> same_pixel(int u, int v, const Scene&) { return {u, v}; }

cv::Mat rgb_mat(tasc::RgbImage& im) { return {im.height_px, im.width_px, CV_8UC3, im.rgb.data()}; }
cv::Mat depth_mat(tasc::DepthImage& d) { return {d.height_px, d.width_px, CV_16UC1, d.raw.data()}; }

// Images and camera of a new size; the caller fills the pixels and the intrinsics.
Scene resized_like(const Scene& s, int width_px, int height_px) {
  Scene t = s;
  t.camera.width_px = t.rgb.width_px = t.depth.width_px = width_px;
  t.camera.height_px = t.rgb.height_px = t.depth.height_px = height_px;
  const std::size_t n = static_cast<std::size_t>(width_px) * static_cast<std::size_t>(height_px);
  t.rgb.rgb.assign(3 * n, 0);
  t.depth.raw.assign(n, 0);
  return t;
}

// Left-right mirror: the image columns reversed, cx' = w - 1 - cx (a pixel u -> w - 1 - u). The
// mirrored world is left-handed, but every rule of the grounding is about image neighbourhoods,
// depths and colours, none about handedness: the answers must not change.
Scene mirrored(const Scene& s) {
  Scene t = s;
  cv::flip(rgb_mat(const_cast<Scene&>(s).rgb), rgb_mat(t.rgb), 1);
  cv::flip(depth_mat(const_cast<Scene&>(s).depth), depth_mat(t.depth), 1);
  t.camera.K(0, 2) = s.camera.width_px - 1 - s.camera.K(0, 2);
  return t;
}

// The window [u0, u0 + w) x [v0, v0 + h) of the frame: the principal point shifts by its origin.
Scene cropped(const Scene& s, int u0, int v0, int w, int h) {
  Scene t = resized_like(s, w, h);
  const cv::Rect window(u0, v0, w, h);
  rgb_mat(const_cast<Scene&>(s).rgb)(window).copyTo(rgb_mat(t.rgb));
  depth_mat(const_cast<Scene&>(s).depth)(window).copyTo(depth_mat(t.depth));
  t.camera.K(0, 2) -= u0;
  t.camera.K(1, 2) -= v0;
  return t;
}

// Colour c -> clip(gain * c + offset): a longer or shorter exposure, or haze.
Scene relit(const Scene& s, double gain, double offset) {
  Scene t = s;
  rgb_mat(const_cast<Scene&>(s).rgb).convertTo(rgb_mat(t.rgb), CV_8UC3, gain, offset);
  return t;
}

// RealSense D400 depth noise (docs/perception.md, "Frames we do not have"): a stereo camera
// measures disparity d = f b / z, with an RMS error of about 0.08 px (Intel's subpixel figure for
// a textured scene) and in steps of 1/32 px (its subpixel resolution), so the depth error grows
// with z^2 (RMS z^2 x 0.08 / (f b): 2.7 mm at 0.8 m) and its readings lie on levels z^2 / (32 f b)
// apart (1.05 mm at 0.8 m, 1.8 mm at 1.05 m). The D435's 50 mm baseline and its depth imager's
// focal length at 640 px wide (about 380 px, scaled with the width); the captures show the same
// levels (table_b, d, e: 56 of the 100 millimetre values between 1.0 and 1.1 m occur, f b / q =
// 617 px m, i.e. f = 386 px at q = 1/32, b = 50 mm). Added on top of the capture's own noise
// (seeded), the noisy disparity quantised, back to depth and rounded to the depth unit; no
// reading stays no reading.
constexpr double kStereoBaselineM = 0.050;
constexpr std::uint64_t kNoiseSeed = 15;
constexpr double kSubpixelRms = 0.08;
constexpr double kSubpixelSteps = 32.0;  // disparity levels per pixel
constexpr double kDepthFocalPxAt640 = 380.0;
Scene renoised(const Scene& s, std::uint64_t seed) {
  Scene t = s;
  tasc::Rng rng(seed);
  const double focal_baseline_px_m =
      kDepthFocalPxAt640 * s.camera.width_px / 640.0 * kStereoBaselineM;
  for (std::uint16_t& raw : t.depth.raw) {
    if (raw == 0) continue;
    const double disparity_px = focal_baseline_px_m / (raw / s.depth.depth_scale);
    const double noisy_px =
        std::round((disparity_px + rng.normal(0.0, kSubpixelRms)) * kSubpixelSteps) /
        kSubpixelSteps;
    const double noisy =
        noisy_px > 0.0 ? std::round(focal_baseline_px_m / noisy_px * s.depth.depth_scale) : 65535.0;
    raw = static_cast<std::uint16_t>(std::clamp(noisy, 1.0, 65535.0));
  }
  return t;
}

// The same depths in a finer unit (0.1 mm, as RealSense's high-accuracy presets and the D405
// store them): raw x 10, depth_scale x 10; readings beyond the 16-bit range (6.5 m) become "no
// reading", as the sensor would report them.
constexpr int kFinerUnit = 10;
Scene finer_depth_unit(const Scene& s) {
  Scene t = s;
  for (std::uint16_t& raw : t.depth.raw)
    raw = raw * kFinerUnit > 65535 ? 0 : static_cast<std::uint16_t>(raw * kFinerUnit);
  t.depth.depth_scale *= kFinerUnit;
  t.camera.depth_scale *= kFinerUnit;
  return t;
}

// A camera of half the resolution on the same lens: colour averaged over 2x2 blocks (OpenCV's
// area resampling), depth the median of each block's valid readings (the RealSense decimation
// filter), fx/2, fy/2, and the principal point where the block centres put it: u' = (u + 0.5)/2 -
// 0.5.
Scene half_resolution(const Scene& s) {
  const int w = s.camera.width_px / 2, h = s.camera.height_px / 2;
  Scene t = resized_like(s, w, h);
  cv::resize(rgb_mat(const_cast<Scene&>(s).rgb), rgb_mat(t.rgb), cv::Size(w, h), 0, 0,
             cv::INTER_AREA);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      std::array<std::uint16_t, 4> block{};
      int n = 0;
      for (int dv = 0; dv < 2; ++dv)
        for (int du = 0; du < 2; ++du) {
          const std::uint16_t raw =
              s.depth.raw[static_cast<std::size_t>(2 * v + dv) * s.depth.width_px + 2 * u + du];
          if (raw != 0) block[n++] = raw;
        }
      std::sort(block.begin(), block.begin() + n);
      t.depth.raw[static_cast<std::size_t>(v) * w + u] = n == 0 ? 0 : block[(n - 1) / 2];
    }
  t.camera.K(0, 0) /= 2.0;
  t.camera.K(1, 1) /= 2.0;
  t.camera.K(0, 2) = (s.camera.K(0, 2) + 0.5) / 2.0 - 0.5;
  t.camera.K(1, 2) = (s.camera.K(1, 2) + 0.5) / 2.0 - 0.5;
  return t;
}

// A camera of twice the resolution: colour and depth from the nearest pixel (2x2 blocks), 2 fx,
// 2 fy, u' = 2u + 0.5. Nearest depth invents no depth between an object and the background (as
// RealSense's depth-to-colour alignment upsamples a 640x480 depth stream). Nearest colour keeps
// the capture's edge contrast per pixel, as a real 1280 px colour stream has it (the D435's
// colour sensor is 1920x1080, both streams are scaled from it); bilinear interpolation made a
// camera twice as blurred per pixel, whose weaker gradients fall under Canny's thresholds: a
// defocus test, not a resolution one (docs/perception.md, "Frames we do not have").
Scene double_resolution(const Scene& s) {
  const int w = 2 * s.camera.width_px, h = 2 * s.camera.height_px;
  Scene t = resized_like(s, w, h);
  cv::resize(rgb_mat(const_cast<Scene&>(s).rgb), rgb_mat(t.rgb), cv::Size(w, h), 0, 0,
             cv::INTER_NEAREST);
  cv::resize(depth_mat(const_cast<Scene&>(s).depth), depth_mat(t.depth), cv::Size(w, h), 0, 0,
             cv::INTER_NEAREST);
  t.camera.K(0, 0) *= 2.0;
  t.camera.K(1, 1) *= 2.0;
  t.camera.K(0, 2) = 2.0 * s.camera.K(0, 2) + 0.5;
  t.camera.K(1, 2) = 2.0 * s.camera.K(1, 2) + 0.5;
  return t;
}

// A camera rolled about its optical axis by t (a hand-held or tilted mount). A point's depth z is
// unchanged by the roll and its pixel moves by p' = K' R_z(t) K^-1 p: in normalised coordinates
// (x, y) = ((u - cx) / fx, (v - cy) / fy) a rotation, in pixels an affine map (fx != fy). The
// rolled view is cropped to the largest axis-aligned rectangle inside the turned frame, centred on
// it (a real camera has no black corners, and their edges would fake colour edges), on the same
// fx, fy, with the principal point where the crop puts it. Depth from the nearest source pixel
// (never interpolated across an object's edge), colour bilinear; a pixel without a source (none
// inside the crop, to rounding) would get no reading. Positive t turns the image content
// clockwise as seen (v points down).
struct Roll {
  double cos_t, sin_t;
  int width_px, height_px;
  double cx, cy;  // the rolled camera's principal point
};
Roll roll_frame(const Scene& s, double degrees) {
  const double t = degrees * M_PI / 180.0;
  Roll r{std::cos(t), std::sin(t), 0, 0, 0.0, 0.0};
  const double fx = s.camera.K(0, 0), fy = s.camera.K(1, 1);
  const double cx = s.camera.K(0, 2), cy = s.camera.K(1, 2);
  // The frame's pixel centres span [0, w - 1] x [0, h - 1]: in normalised units a rectangle of
  // sides a x b around (xc, yc). The largest axis-aligned rectangle inside it turned by t (of the
  // largest area; centred on the turned centre by symmetry).
  const double a = (s.camera.width_px - 1) / fx, b = (s.camera.height_px - 1) / fy;
  const double xc = ((s.camera.width_px - 1) / 2.0 - cx) / fx;
  const double yc = ((s.camera.height_px - 1) / 2.0 - cy) / fy;
  const double c = std::abs(r.cos_t), sn = std::abs(r.sin_t);
  const double longer = std::max(a, b), shorter = std::min(a, b);
  double wr = 0.0, hr = 0.0;
  if (shorter <= 2.0 * sn * c * longer) {  // only the shorter side's half fits: a square's corner
    const double x = 0.5 * shorter;
    wr = a >= b ? x / sn : x / c;
    hr = a >= b ? x / c : x / sn;
  } else {
    const double cos_2t = c * c - sn * sn;
    wr = (a * c - b * sn) / cos_2t;
    hr = (b * c - a * sn) / cos_2t;
  }
  // Whole pixels whose centres span at most the rectangle, one pixel in from its border (the
  // bilinear colour then reads no pixel outside the capture).
  r.width_px = static_cast<int>(std::floor(wr * fx));
  r.height_px = static_cast<int>(std::floor(hr * fy));
  r.cx = (r.width_px - 1) / 2.0 - fx * (r.cos_t * xc - r.sin_t * yc);
  r.cy = (r.height_px - 1) / 2.0 - fy * (r.sin_t * xc + r.cos_t * yc);
  return r;
}
std::array<int, 2> rolled_pixel(int u, int v, const Scene& s, double degrees) {
  const Roll r = roll_frame(s, degrees);
  const double x = (u - s.camera.K(0, 2)) / s.camera.K(0, 0);
  const double y = (v - s.camera.K(1, 2)) / s.camera.K(1, 1);
  return {static_cast<int>(std::lround(s.camera.K(0, 0) * (r.cos_t * x - r.sin_t * y) + r.cx)),
          static_cast<int>(std::lround(s.camera.K(1, 1) * (r.sin_t * x + r.cos_t * y) + r.cy))};
}
Scene rolled(const Scene& s, double degrees) {
  const Roll r = roll_frame(s, degrees);
  Scene t = resized_like(s, r.width_px, r.height_px);
  const double fx = s.camera.K(0, 0), fy = s.camera.K(1, 1);
  cv::Mat map_u(r.height_px, r.width_px, CV_32FC1), map_v(r.height_px, r.width_px, CV_32FC1);
  for (int v = 0; v < r.height_px; ++v)
    for (int u = 0; u < r.width_px; ++u) {
      const double x = (u - r.cx) / fx, y = (v - r.cy) / fy;  // R_z(-t) back to the capture
      const double su = fx * (r.cos_t * x + r.sin_t * y) + s.camera.K(0, 2);
      const double sv = fy * (-r.sin_t * x + r.cos_t * y) + s.camera.K(1, 2);
      map_u.at<float>(v, u) = static_cast<float>(su);
      map_v.at<float>(v, u) = static_cast<float>(sv);
      const long nu = std::lround(su), nv = std::lround(sv);
      if (nu >= 0 && nv >= 0 && nu < s.camera.width_px && nv < s.camera.height_px)
        t.depth.raw[static_cast<std::size_t>(v) * r.width_px + u] =
            s.depth.raw[static_cast<std::size_t>(nv) * s.depth.width_px + nu];
    }
  cv::remap(rgb_mat(const_cast<Scene&>(s).rgb), rgb_mat(t.rgb), map_u, map_v, cv::INTER_LINEAR,
            cv::BORDER_CONSTANT);
  t.camera.K(0, 2) = r.cx;
  t.camera.K(1, 2) = r.cy;
  return t;
}
Unseen roll(const std::string& name, double degrees) {
  return {name, [degrees](const Scene& s) { return rolled(s, degrees); },
          [degrees](int u, int v, const Scene& s) { return rolled_pixel(u, v, s, degrees); }};
}

// The camera turned a quarter or a half turn about its optical axis (portrait, or a wrist camera
// upside down): the pixel grid turns with it, so the frame is the capture's pixels permuted, no
// resampling, and every rule of the grounding must give the same answers; one that does not is
// tied to the image's axes or its scan order. Turned clockwise as seen (quarter_turns = 1, the
// roll's +90 deg, x' = -y, y' = x): a pixel (u, v) -> (h - 1 - v, u), fx' = fy, fy' = fx,
// cx' = h - 1 - cy, cy' = cx; anticlockwise (-1): (u, v) -> (v, w - 1 - u); a half turn (2):
// (u, v) -> (w - 1 - u, h - 1 - v).
std::array<int, 2> turned_pixel(int u, int v, const Scene& s, int quarter_turns) {
  const int w = s.camera.width_px, h = s.camera.height_px;
  if (quarter_turns == 1) return {h - 1 - v, u};
  if (quarter_turns == -1) return {v, w - 1 - u};
  return {w - 1 - u, h - 1 - v};
}
Scene turned(const Scene& s, int quarter_turns) {
  const bool quarter = quarter_turns != 2;
  const int w = s.camera.width_px, h = s.camera.height_px;
  Scene t = resized_like(s, quarter ? h : w, quarter ? w : h);
  const int code = quarter_turns == 1    ? cv::ROTATE_90_CLOCKWISE
                   : quarter_turns == -1 ? cv::ROTATE_90_COUNTERCLOCKWISE
                                         : cv::ROTATE_180;
  cv::rotate(rgb_mat(const_cast<Scene&>(s).rgb), rgb_mat(t.rgb), code);
  cv::rotate(depth_mat(const_cast<Scene&>(s).depth), depth_mat(t.depth), code);
  const double fx = s.camera.K(0, 0), fy = s.camera.K(1, 1);
  const double cx = s.camera.K(0, 2), cy = s.camera.K(1, 2);
  t.camera.K(0, 0) = quarter ? fy : fx;
  t.camera.K(1, 1) = quarter ? fx : fy;
  t.camera.K(0, 2) = quarter_turns == 1 ? h - 1 - cy : quarter_turns == -1 ? cy : w - 1 - cx;
  t.camera.K(1, 2) = quarter_turns == 1 ? cx : quarter_turns == -1 ? w - 1 - cx : h - 1 - cy;
  return t;
}
Unseen turn(const std::string& name, int quarter_turns) {
  return {name, [quarter_turns](const Scene& s) { return turned(s, quarter_turns); },
          [quarter_turns](int u, int v, const Scene& s) {
            return turned_pixel(u, v, s, quarter_turns);
          }};
}

// The RealSense's other modes, as valid pinhole frames of their own made from the 640x480 one.
// 848x480 (the D435's native depth mode, 16:9): the frame resampled by 848 / 640 = 1.325 in both
// axes (fx, fy x 1.325, u' = 1.325 (u + 0.5) - 0.5; colour bilinear, depth from the source pixel
// holding the new pixel's centre) to 848x636, and the centred 848x480 window (cy shifted): the
// capture's width on a narrower vertical view. 1280x720 (the colour sensor's and the depth
// imager's largest mode): the 1280x960 camera above (nearest colour and depth), the centred
// 1280x720 window.
constexpr int kWideWidthPx = 848, kWideHeightPx = 480;
constexpr double kWideFactor = static_cast<double>(kWideWidthPx) / 640.0;
constexpr int kHdHeightPx = 720;
Scene upsampled(const Scene& s, double factor) {
  const int w = static_cast<int>(std::lround(s.camera.width_px * factor));
  const int h = static_cast<int>(std::lround(s.camera.height_px * factor));
  Scene t = resized_like(s, w, h);
  cv::resize(rgb_mat(const_cast<Scene&>(s).rgb), rgb_mat(t.rgb), cv::Size(w, h), 0, 0,
             cv::INTER_LINEAR);
  for (int v = 0; v < h; ++v) {
    const int sv = std::min(s.camera.height_px - 1, static_cast<int>((v + 0.5) / factor));
    for (int u = 0; u < w; ++u) {
      const int su = std::min(s.camera.width_px - 1, static_cast<int>((u + 0.5) / factor));
      t.depth.raw[static_cast<std::size_t>(v) * w + u] =
          s.depth.raw[static_cast<std::size_t>(sv) * s.depth.width_px + su];
    }
  }
  t.camera.K(0, 0) *= factor;
  t.camera.K(1, 1) *= factor;
  t.camera.K(0, 2) = factor * (s.camera.K(0, 2) + 0.5) - 0.5;
  t.camera.K(1, 2) = factor * (s.camera.K(1, 2) + 0.5) - 0.5;
  return t;
}
int centred_top(int height_px, int window_px) { return (height_px - window_px) / 2; }
Scene wide_848x480(const Scene& s) {
  const Scene t = upsampled(s, kWideFactor);
  return cropped(t, 0, centred_top(t.camera.height_px, kWideHeightPx), kWideWidthPx, kWideHeightPx);
}
std::array<int, 2> wide_pixel(int u, int v, const Scene& s) {
  const int top =
      centred_top(static_cast<int>(std::lround(s.camera.height_px * kWideFactor)), kWideHeightPx);
  return {static_cast<int>(std::lround(kWideFactor * (u + 0.5) - 0.5)),
          static_cast<int>(std::lround(kWideFactor * (v + 0.5) - 0.5)) - top};
}
Scene hd_1280x720(const Scene& s) {
  const Scene t = double_resolution(s);
  return cropped(t, 0, centred_top(t.camera.height_px, kHdHeightPx), t.camera.width_px,
                 kHdHeightPx);
}
std::array<int, 2> hd_pixel(int u, int v, const Scene& s) {
  return {2 * u, 2 * v - centred_top(2 * s.camera.height_px, kHdHeightPx)};
}

// Crops as fractions of the frame: a strip off one side, or a centred window.
struct Window {
  double u0, v0, u1, v1;  // fractions of width and height
};
Unseen crop(const std::string& name, Window w) {
  auto rect = [w](const Scene& s) {
    const int u0 = static_cast<int>(std::lround(w.u0 * s.camera.width_px));
    const int v0 = static_cast<int>(std::lround(w.v0 * s.camera.height_px));
    const int u1 = static_cast<int>(std::lround(w.u1 * s.camera.width_px));
    const int v1 = static_cast<int>(std::lround(w.v1 * s.camera.height_px));
    return cv::Rect(u0, v0, u1 - u0, v1 - v0);
  };
  return {name,
          [rect](const Scene& s) {
            const cv::Rect r = rect(s);
            return cropped(s, r.x, r.y, r.width, r.height);
          },
          [rect](int u, int v, const Scene& s) -> std::array<int, 2> {
            const cv::Rect r = rect(s);
            return {u - r.x, v - r.y};
          }};
}

const std::vector<Unseen>& unseen_transforms() {
  static const std::vector<Unseen> transforms = {
      {"mirror", mirrored,
       [](int u, int v, const Scene& s) -> std::array<int, 2> {
         return {s.camera.width_px - 1 - u, v};
       }},
      crop("crop-left", {0.15, 0.0, 1.0, 1.0}),
      crop("crop-right", {0.0, 0.0, 0.85, 1.0}),
      crop("crop-top", {0.0, 0.15, 1.0, 1.0}),
      crop("crop-bottom", {0.0, 0.0, 1.0, 0.85}),
      crop("crop-centre", {0.1, 0.1, 0.9, 0.9}),
      {"gain-0.8", [](const Scene& s) { return relit(s, 0.8, 0.0); }, same_pixel},
      {"gain-1.2", [](const Scene& s) { return relit(s, 1.2, 0.0); }, same_pixel},
      {"haze+20", [](const Scene& s) { return relit(s, 1.0, 20.0); }, same_pixel},
      {"depth-noise", [](const Scene& s) { return renoised(s, kNoiseSeed); }, same_pixel},
      {"depth-0.1mm", finer_depth_unit, same_pixel},
      {"half-320x240", half_resolution,
       [](int u, int v, const Scene&) -> std::array<int, 2> {
         return {u / 2, v / 2};
       }},
      {"double-1280x960", double_resolution,
       [](int u, int v, const Scene&) -> std::array<int, 2> {
         return {2 * u, 2 * v};
       }},
      roll("roll-cw10", 10.0),
      roll("roll-ccw10", -10.0),
      roll("roll-cw20", 20.0),
      roll("roll-ccw20", -20.0),
      {"mode-848x480", wide_848x480, wide_pixel},
      {"mode-1280x720", hd_1280x720, hd_pixel},
      turn("turn-cw90", 1),
      turn("turn-ccw90", -1),
      turn("turn-180", 2),
  };
  return transforms;
}

// What a transform changes, seen in the overlays (docs/perception.md, "Frames we do not have"):
// recorded so that it cannot grow and a fix shows, asserted both ways like the capture's own
// shortfalls.
struct Changed {
  const char* frame;
  const char* transform;
  std::vector<const char*> lost;                            // listed objects without a node
  std::vector<std::pair<const char*, const char*>> merged;  // listed pairs sharing a node
  std::vector<std::pair<const char*, const char*>> apart;   // the capture's known merges undone
  std::size_t extra_spurious = 0;                           // more nodes holding no listed object
  double oversized_m = 0.0;  // a node's box longer than 0.40 m, up to this (known_oversized_m)
};
const std::vector<Changed>& changed_answers() {
  static const std::vector<Changed> changed = {
      // At 1280x960 the robot tin joins the small container's node, which holds the eraser (one
      // segment in every frame, the capture's too), in one segment before any merge (one LCCP
      // edge convex by 1.1 deg). Under depth noise and at 320x240 merge_pieces took the tin too
      // (the broken-piece and the stacked rule) until session 11: it stands on the container's
      // lid level, one of the cluster's two (stands_on_level_of; docs/perception.md, "Frames we
      // do not have", session 11). A stacked pair may be missed; the tin and the eraser are not.
      {"table_e", "double-1280x960", {}, {{"robot tin", "eraser"}}, {}, 0},
      // 1280x720 is the 1280x960 camera cropped: the same join (session 18).
      {"table_e", "mode-1280x720", {}, {{"robot tin", "eraser"}}, {}, 0},
      // At 848x480 the back purple cup's regions join the long container's (and the toy
      // block's) in one LCCP segment, which split_colour_modes keeps whole (its four colour
      // modes now shared by three objects). It follows the colour resampling: with nearest
      // colour the toy block joins the container and the robot tin the eraser, with bicubic
      // every answer holds, with Lanczos table_c's mustard bottle joins the meat can: weak
      // colour edges at a 1.325x magnification, not a size rule (session 18).
      {"table_e",
       "mode-848x480",
       {},
       {{"purple cup (back)", "toy block"},
        {"purple cup (back)", "long container"},
        {"toy block", "long container"}},
       {},
       0},
      // Rolled 20 deg anticlockwise the purple cup's inside is a node apart from its wall. They
      // join only by merge_pieces' broken-piece rule, whose smaller image box must lie at least
      // half inside the other's: 0.57 on the capture, 0.496 here and 0.40 at roll-ccw10, as the
      // axis-aligned box of a turned ellipse grows. A rule on image axes; boxes along the table
      // normal's image direction fix the rolls but move 7 digest runs (docs/perception.md,
      // "Frames we do not have, session 18"). Here the cup's inside (3783 px, 0.09 of it on the
      // cut cashew can's remainder beside it) is the second of two spurious nodes; the first, the
      // cashew can's remnant in a second node (both wholly on its remainder).
      // The frame's one spurious node allowed, on no cut object's remainder (the capture has
      // none): the cup's inside at roll-ccw10; table_d's sliver between the coffee bag and the
      // small container at roll-ccw10, roll-ccw20, gain-0.8 and 848x480 (the same rule: its box
      // 0.44, 0.36, 0.44, 0.42 inside the container's; on the capture 0.94, once a piece below it
      // has joined the container at 0.59 and widened that box to the sliver: at gain-0.8 that
      // piece stays apart, 0.40), at 1280x720 a piece over the gap and the bag's end (0.49 inside
      // the bag's box); table_e's wipes canister's shaded side at roll-ccw10 (its lid in the
      // body's LCCP segment, so the colour modes lose the mode that bridged the two sides). A
      // cut object's remnant in two nodes, the second the frame's one spurious: table_d's coffee
      // bag at roll-cw10 (0.20), table_b's purple cup at roll-cw20, table_e's wipes canister at
      // roll-cw20 and its coffee bag at crop-left.
      {"table_b", "roll-ccw20", {}, {}, {}, 1},
      // Held since session 13: table_d depth-noise (the small container's node was 0.406 m long:
      // its lid's far edge mixed with the table's depth behind it, a thin tail of points on the
      // rays; pca_frame's in-plane extents drop sparse end slices, dense_extent: 0.350 m).
      // Held since session 11 (segment_regions' Canny: thresholds follow the crop's exposure
      // level, and a coarser camera's crop is upsampled to the reference scale first): table_e
      // gain-1.2 (the toy block apart from the long container) and table_b half-320x240 (the
      // toy block in one node; the purple cup's rim still a node of its own, 1 spurious).
  };
  return changed;
}

bool same_pair(const std::pair<const char*, const char*>& a,
               const std::pair<const char*, const char*>& b) {
  const std::string a0 = a.first, a1 = a.second;
  return (a0 == b.first && a1 == b.second) || (a0 == b.second && a1 == b.first);
}

// The capture's shortfalls with the transform's changes.
void apply_changes(Frame& g, const std::string& frame, const std::string& transform) {
  for (const Changed& c : changed_answers()) {
    if (frame != c.frame || transform != c.transform) continue;
    g.known_lost.insert(g.known_lost.end(), c.lost.begin(), c.lost.end());
    g.known_merged.insert(g.known_merged.end(), c.merged.begin(), c.merged.end());
    for (const auto& a : c.apart)
      g.known_merged.erase(std::remove_if(g.known_merged.begin(), g.known_merged.end(),
                                          [&](const auto& m) { return same_pair(a, m); }),
                           g.known_merged.end());
    g.known_extra_spurious += c.extra_spurious;
    g.known_oversized_m = std::max(g.known_oversized_m, c.oversized_m);
  }
}

bool names(const std::vector<const char*>& cut, const char* name) {
  return std::any_of(cut.begin(), cut.end(), [&](const char* c) { return std::string(c) == name; });
}

// The box's four corners carried over, in order around it.
std::array<std::array<int, 2>, 4> carried_corners(const PixelBox& b, const Unseen& t,
                                                  const Scene& original) {
  return {t.pixel(b.u0, b.v0, original), t.pixel(b.u1, b.v0, original),
          t.pixel(b.u1, b.v1, original), t.pixel(b.u0, b.v1, original)};
}

// The box around the four corners carried over (a roll turns the box: the box around it).
PixelBox carried_box(const PixelBox& b, const Unseen& t, const Scene& original) {
  PixelBox c{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
             std::numeric_limits<int>::min(), std::numeric_limits<int>::min()};
  for (const auto& p : carried_corners(b, t, original))
    c = {std::min(c.u0, p[0]), std::min(c.v0, p[1]), std::max(c.u1, p[0]), std::max(c.v1, p[1])};
  return c;
}

// An annotated object stays listed when its box, carried over, lies inside the new frame and
// keeps this margin from every border the transform made (a crop's edge); a side that touched
// the capture's own border (table_c's cracker box at the top) may touch it still.
constexpr int kCropMarginPx = 2;
bool cut_by(const PixelBox& box, const PixelBox& frame, const PixelBox& capture) {
  const std::array<int, 4> b{box.u0, box.v0, -box.u1, -box.v1};
  const std::array<int, 4> f{frame.u0, frame.v0, -frame.u1, -frame.v1};
  const std::array<int, 4> c{capture.u0, capture.v0, -capture.u1, -capture.v1};
  for (int side = 0; side < 4; ++side) {
    if (b[side] < f[side]) return true;  // outside the new frame
    if (b[side] < f[side] + kCropMarginPx && b[side] >= c[side] + kCropMarginPx) return true;
  }
  return false;
}

Frame carried_over(const Frame& f, const Unseen& t, const Scene& original, const Scene& image) {
  Frame g;
  g.name = f.name + "/" + t.name;
  g.known_extra_spurious = f.known_extra_spurious;
  const PixelBox frame{0, 0, image.camera.width_px - 1, image.camera.height_px - 1};
  const PixelBox capture =
      carried_box({0, 0, original.camera.width_px - 1, original.camera.height_px - 1}, t, original);
  std::vector<const char*> cut;
  for (const Listed& o : f.objects) {
    const PixelBox box = carried_box(o.box, t, original);
    if (cut_by(box, frame, capture)) {
      cut.push_back(o.name);
      g.cut.push_back({o.name, carried_corners(o.box, t, original), image.camera.width_px,
                       image.camera.height_px});
      continue;
    }
    const auto p = t.pixel(o.u, o.v, original);
    g.objects.push_back({o.name, p[0], p[1], box, o.on});
  }
  std::printf("%s: %zu listed, %zu cut by the new border\n", g.name.c_str(), g.objects.size(),
              g.cut.size());
  for (const char* n : f.known_lost)
    if (!names(cut, n)) g.known_lost.push_back(n);
  for (const auto& m : f.known_merged)
    if (!names(cut, m.first) && !names(cut, m.second)) g.known_merged.push_back(m);
  apply_changes(g, f.name, t.name);
  return g;
}

class UnseenFrames : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(UnseenFrames, SameAnswers) {
  if (!tasc::test::captures_present())
    GTEST_SKIP() << "no real captures at " << tasc::test::captures_dir();
  const auto& [frame_name, transform_name] = GetParam();
  const Scene original = tasc::test::load_real_frame(frame_name);
  const auto& ts = unseen_transforms();
  const Unseen& t = *std::find_if(ts.begin(), ts.end(),
                                  [&](const Unseen& u) { return u.name == transform_name; });
  const Scene image = t.frame(original);
  tasc::test::ground_and_check(
      image, carried_over(tasc::test::real_frame(frame_name), t, original, image));
}

// The rolled and the mode frames are pinhole frames of the same scene: every depth reading of the
// new frame, back-projected with the new intrinsics (and turned back by R_z(-t) for a roll: the
// camera turned, the scene not), projects with the capture's intrinsics into the capture's pixel
// that holds the same reading (nearest: within half a pixel of its centre). A synthetic capture
// whose readings differ between neighbours (no real frame needed), the camera of the captures.
Scene patterned_capture() {
  Scene s;
  s.camera.width_px = s.rgb.width_px = s.depth.width_px = 640;
  s.camera.height_px = s.rgb.height_px = s.depth.height_px = 480;
  s.camera.K << 612.937, 0.0, 322.549, 0.0, 613.173, 248.158, 0.0, 0.0, 1.0;
  s.rgb.rgb.assign(3u * 640u * 480u, 128);
  s.depth.raw.resize(640u * 480u);
  for (int v = 0; v < 480; ++v)
    for (int u = 0; u < 640; ++u)
      s.depth.raw[static_cast<std::size_t>(v) * 640 + u] =
          static_cast<std::uint16_t>(500 + (u + 641 * v) % 3000);
  return s;
}

void expect_same_scene(const Scene& capture, const Scene& image, double roll_deg) {
  const Eigen::Matrix3d back =
      Eigen::AngleAxisd(-roll_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d to_capture = capture.camera.K * back * image.camera.K.inverse();
  std::size_t read = 0, wrong = 0;
  for (int v = 0; v < image.camera.height_px; ++v)
    for (int u = 0; u < image.camera.width_px; ++u) {
      const std::uint16_t raw =
          image.depth.raw[static_cast<std::size_t>(v) * image.depth.width_px + u];
      if (raw == 0) continue;
      ++read;
      const Eigen::Vector3d p = to_capture * Eigen::Vector3d(u, v, 1.0);
      // The nearest pixel; on a tie (a half to within rounding) either of the two.
      auto holds = [&](double du, double dv) {
        const long su = std::lround(p.x() / p.z() + du), sv = std::lround(p.y() / p.z() + dv);
        return su >= 0 && sv >= 0 && su < capture.camera.width_px &&
               sv < capture.camera.height_px &&
               capture.depth.raw[static_cast<std::size_t>(sv) * capture.depth.width_px +
                                 static_cast<std::size_t>(su)] == raw;
      };
      constexpr double kTie = 1e-6;
      if (!holds(0, 0) && !holds(kTie, kTie) && !holds(kTie, -kTie) && !holds(-kTie, kTie) &&
          !holds(-kTie, -kTie))
        ++wrong;
    }
  // Every pixel has a source (the crop lies inside the turned frame): no reading lost.
  EXPECT_EQ(read, static_cast<std::size_t>(image.camera.width_px) * image.camera.height_px);
  EXPECT_EQ(wrong, 0u);
}

TEST(UnseenFrameTransforms, RolledAndModeFramesAreTheCapturesScene) {
  const Scene capture = patterned_capture();
  for (double deg : {10.0, -10.0, 20.0, -20.0}) {
    SCOPED_TRACE(deg);
    expect_same_scene(capture, rolled(capture, deg), deg);
  }
  const Scene wide = wide_848x480(capture), hd = hd_1280x720(capture);
  EXPECT_EQ(wide.camera.width_px, kWideWidthPx);
  EXPECT_EQ(wide.camera.height_px, kWideHeightPx);
  EXPECT_EQ(hd.camera.height_px, kHdHeightPx);
  expect_same_scene(capture, wide, 0.0);
  expect_same_scene(capture, hd, 0.0);
  for (const auto& [quarter_turns, deg] :
       {std::pair<int, double>{1, 90.0}, {-1, -90.0}, {2, 180.0}}) {
    SCOPED_TRACE(deg);
    expect_same_scene(capture, turned(capture, quarter_turns), deg);
  }
  // The annotations' pixel maps agree with the frames' intrinsics (within a pixel: they round).
  for (const auto& [u, v] :
       {std::array<int, 2>{100, 120}, std::array<int, 2>{320, 240}, std::array<int, 2>{500, 400}}) {
    // The pixel q the map gives against K' R_z(deg) K^-1 (u, v, 1) of the new frame's camera.
    const auto expect_map = [&](const Scene& image, double deg, std::array<int, 2> q,
                                double tolerance_px) {
      const Eigen::Matrix3d turn =
          Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Vector3d p =
          image.camera.K * turn * capture.camera.K.inverse() * Eigen::Vector3d(u, v, 1.0);
      EXPECT_NEAR(q[0], p.x() / p.z(), tolerance_px);
      EXPECT_NEAR(q[1], p.y() / p.z(), tolerance_px);
    };
    for (double deg : {10.0, -20.0})
      expect_map(rolled(capture, deg), deg, rolled_pixel(u, v, capture, deg), 0.5 + 1e-9);
    for (const auto& [quarter_turns, deg] :
         {std::pair<int, double>{1, 90.0}, {-1, -90.0}, {2, 180.0}})  // a permutation: exact
      expect_map(turned(capture, quarter_turns), deg, turned_pixel(u, v, capture, quarter_turns),
                 1e-9);
    const Eigen::Vector3d w =
        wide.camera.K * capture.camera.K.inverse() * Eigen::Vector3d(u, v, 1.0);
    EXPECT_NEAR(wide_pixel(u, v, capture)[0], w.x(), 0.5 + 1e-9);
    EXPECT_NEAR(wide_pixel(u, v, capture)[1], w.y(), 0.5 + 1e-9);
  }
}

// The remnant allowance, on made-up nodes (no real frame needed): a node is a cut object's remnant
// only when it lies on the cut object's remainder (the turned box, inside the frame), one node per
// cut object; every other node holding no listed object counts against the one spurious node
// allowed, and a frame recorded with more must still have them.
GroundedObject pixel_node(const char* label, int width_px, int u0, int v0, int u1, int v1) {
  GroundedObject g;
  g.label = label;
  for (int v = v0; v <= v1; ++v)
    for (int u = u0; u <= u1; ++u) g.pixels.push_back(static_cast<std::uint32_t>(v * width_px + u));
  g.box_px << u0, v0, u1, v1;
  return g;
}

// The failures check_listed_objects reports (gtest's own reporter kept out of it).
std::vector<std::string> acceptance_failures(const Frame& f, int width_px,
                                             const std::vector<GroundedObject>& nodes) {
  ::testing::TestPartResultArray results;
  {
    ::testing::ScopedFakeTestPartResultReporter reporter(
        ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &results);
    tasc::test::check_listed_objects(f, width_px, nodes);
  }
  std::vector<std::string> messages;
  for (int i = 0; i < results.size(); ++i)
    messages.push_back(results.GetTestPartResult(i).message());
  return messages;
}

TEST(UnseenFrameTransforms, CutObjectExcusesOneNodeOnItsRemainder) {
  constexpr int kWidth = 100, kHeight = 80;
  Frame f;
  f.name = "made-up";
  f.objects.push_back({"cup", 50, 40, {45, 35, 55, 45}});
  // A box turned and cut by the frame's left border: its remainder is the quadrilateral's part at
  // u >= 0 (about u 0..25, v 5..40).
  f.cut.push_back({"bag", {{{-10, 10}, {20, 5}, {25, 35}, {-5, 40}}}, kWidth, kHeight});
  EXPECT_TRUE(f.cut[0].holds(0, 20));
  EXPECT_TRUE(f.cut[0].holds(24, 33));
  EXPECT_FALSE(f.cut[0].holds(-1, 20));  // outside the frame
  EXPECT_FALSE(f.cut[0].holds(24, 10));  // inside the box around the turned box, not in it
  const GroundedObject cup = pixel_node("cup", kWidth, 44, 34, 56, 46);
  const GroundedObject remnant = pixel_node("remnant", kWidth, 0, 15, 15, 30);
  const GroundedObject also_on_it = pixel_node("also on it", kWidth, 2, 32, 12, 36);
  // Across the remainder's right edge (u 20.5 .. 22 at these rows): 0.67 and 0.42 of it on it.
  const GroundedObject across = pixel_node("across", kWidth, 5, 12, 30, 20);
  const GroundedObject beside = pixel_node("beside", kWidth, 12, 12, 36, 20);
  const GroundedObject spurious = pixel_node("spurious", kWidth, 70, 60, 80, 70);
  EXPECT_TRUE(acceptance_failures(f, kWidth, {cup, remnant, spurious}).empty());
  EXPECT_TRUE(acceptance_failures(f, kWidth, {cup, across, spurious}).empty());
  // Two nodes on one cut object's remainder: the second counts as spurious.
  EXPECT_FALSE(acceptance_failures(f, kWidth, {cup, remnant, also_on_it, spurious}).empty());
  // A node mostly off the remainder is no remnant.
  EXPECT_FALSE(acceptance_failures(f, kWidth, {cup, beside, spurious}).empty());
  // Recorded with one spurious node more than allowed: must have it, the remnant not counted.
  f.known_extra_spurious = 1;
  EXPECT_TRUE(acceptance_failures(f, kWidth, {cup, remnant, also_on_it, spurious}).empty());
  EXPECT_FALSE(acceptance_failures(f, kWidth, {cup, remnant, spurious}).empty());
}

std::vector<std::string> transform_names() {
  std::vector<std::string> n;
  for (const Unseen& t : unseen_transforms()) n.push_back(t.name);
  return n;
}

std::string unseen_test_name(
    const ::testing::TestParamInfo<std::tuple<std::string, std::string>>& info) {
  std::string n = std::get<0>(info.param) + "_" + std::get<1>(info.param);
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(RealCaptures, UnseenFrames,
                         ::testing::Combine(::testing::Values("table_a", "table_b", "table_c",
                                                              "table_d", "table_e"),
                                            ::testing::ValuesIn(transform_names())),
                         unseen_test_name);

}  // namespace
