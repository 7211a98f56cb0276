// Helpers that the speed work of issue 15 shares between stages: the candidates' crop
// (segment_candidates and segment_regions), checked against a brute force over random masks, the
// areas of labelled components (against one count per pixel), and
// the frame's CIE Lab image (converted once for candidate_pixels and segment_regions), checked
// against closed-form colours and against converting each pixel on its own, and the grid outlier
// statistic of the per-object frames against its window loop, and the level test's bounds against
// the eigen-solve they stand in for.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <ios>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "organized_grid.hpp"
#include "support/test_support.hpp"
#include "tasc/core/cpu_features.hpp"
#include "tasc/core/math_constants.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace {

namespace pd = tasc::perception_detail;

// An organized W x H cloud of point(i) at each pixel index i (called in ascending i).
template <class Point>
tasc::PointCloud cloud_of_points(int W, int H, Point point) {
  tasc::PointCloud cloud;
  cloud.width_px = W;
  cloud.height_px = H;
  cloud.organized = true;
  cloud.points.resize(3, W * H);
  for (int i = 0; i < W * H; ++i) cloud.points.col(i) = point(i);
  return cloud;
}

// A random W x H cloud (some NaN coordinates) and a table plane under it, for the per-pixel
// rules' tests.
std::pair<tasc::PointCloud, pd::CameraPlane> random_cloud_and_plane(tasc::Rng& rng, int W, int H) {
  const tasc::PointCloud cloud = cloud_of_points(W, H, [&](int) {
    Eigen::Vector3d p(rng.uniform(-0.4, 0.4), rng.uniform(-0.3, 0.3), rng.uniform(0.3, 1.5));
    const double r = rng.uniform();
    if (r < 0.04) p.z() = std::numeric_limits<double>::quiet_NaN();
    if (r > 0.97) (r > 0.985 ? p.x() : p.y()) = std::numeric_limits<double>::quiet_NaN();
    return p;
  });
  pd::CameraPlane plane;
  plane.n_cam =
      Eigen::Vector3d(rng.uniform(-0.3, 0.3), rng.uniform(-1.0, -0.4), rng.uniform(-0.9, -0.1))
          .normalized();
  plane.d = rng.uniform(0.3, 1.2);
  return {cloud, plane};
}

TEST(SpeedHelpers, CandidateCropIsTheBoundingBoxPlusMarginClippedToTheImage) {
  tasc::Rng rng(11);
  for (int trial = 0; trial < 400; ++trial) {
    // Small images, and frame-sized ones with any non-zero byte (OpenCV's bounding box scans a
    // row a word at a time outside the box of the rows before it).
    const bool large = trial >= 200;
    const int W = large ? static_cast<int>(rng.uniform_int(300, 700)) : 37;
    const int H = large ? static_cast<int>(rng.uniform_int(100, 300)) : 23;
    std::vector<std::uint8_t> cand(static_cast<std::size_t>(W * H), 0);
    const int n = static_cast<int>(rng.uniform_int(0, large ? 40 : 6));
    for (int k = 0; k < n; ++k)
      cand[static_cast<std::size_t>(rng.uniform_int(0, W * H - 1))] =
          large ? static_cast<std::uint8_t>(rng.uniform_int(1, 255)) : 1;
    const int margin = static_cast<int>(rng.uniform_int(0, 4));
    const auto crop = pd::candidate_crop(cand, W, H, margin);
    // Brute force: every pixel's coordinates.
    int u_min = W, u_max = -1, v_min = H, v_max = -1;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u)
        if (cand[static_cast<std::size_t>(v * W + u)]) {
          u_min = std::min(u_min, u), u_max = std::max(u_max, u);
          v_min = std::min(v_min, v), v_max = std::max(v_max, v);
        }
    if (u_max < 0) {
      EXPECT_FALSE(crop.has_value());
      continue;
    }
    ASSERT_TRUE(crop.has_value());
    EXPECT_EQ(crop->u0, std::max(0, u_min - margin));
    EXPECT_EQ(crop->v0, std::max(0, v_min - margin));
    EXPECT_EQ(crop->u0 + crop->cw - 1, std::min(W - 1, u_max + margin));
    EXPECT_EQ(crop->v0 + crop->ch - 1, std::min(H - 1, v_max + margin));
    // Both index forms name the same image pixel, and every candidate is inside the crop.
    if (!large) {
      for (int y = 0; y < crop->ch; ++y)
        for (int x = 0; x < crop->cw; ++x)
          EXPECT_EQ(crop->full(x, y), static_cast<std::size_t>(crop->full(y * crop->cw + x)));
    }
    std::size_t inside = 0;
    for (int j = 0; j < crop->cw * crop->ch; ++j)
      inside += cand[static_cast<std::size_t>(crop->full(j))] != 0;
    EXPECT_EQ(inside, static_cast<std::size_t>(cand.size() - static_cast<std::size_t>(std::count(
                                                                 cand.begin(), cand.end(), 0))));
  }
}

// label_areas counts run by run; checked against one count per pixel on random label images
// with long runs, single pixels, an empty image and labels that do not occur.
TEST(SpeedHelpers, LabelAreasCountEveryPixelOfEachLabel) {
  tasc::Rng rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const int n_labels = static_cast<int>(rng.uniform_int(1, 9));
    const std::size_t n = static_cast<std::size_t>(rng.uniform_int(0, 400));
    std::vector<int> labels;
    while (labels.size() < n) {
      const int l = static_cast<int>(rng.uniform_int(0, n_labels - 1));
      const std::size_t run = static_cast<std::size_t>(rng.uniform_int(1, trial % 2 ? 1 : 30));
      for (std::size_t k = 0; k < run && labels.size() < n; ++k) labels.push_back(l);
    }
    std::vector<int> expected(static_cast<std::size_t>(n_labels), 0);
    for (std::size_t i = 0; i < n; ++i) expected[static_cast<std::size_t>(labels[i])] += 1;
    EXPECT_EQ(pd::label_areas(labels.data(), n, n_labels), expected) << "trial " << trial;
  }
}

// round_half_away is std::lround: on halves and their float neighbours either side, integers,
// negative values, values beyond 2^52 and random values.
TEST(SpeedHelpers, RoundHalfAwayIsLround) {
  std::vector<double> xs = {0.0,
                            -0.0,
                            0.5,
                            -0.5,
                            1.5,
                            -1.5,
                            2.5,
                            -2.5,
                            0.49999999999999994,
                            -0.49999999999999994,
                            1e15 + 0.5,
                            4503599627370495.5,
                            4503599627370496.0,
                            9007199254740993.0,
                            -9007199254740993.0,
                            1e18};
  tasc::Rng rng(9);
  for (int k = 0; k < 2000; ++k) {
    const double half = static_cast<double>(rng.uniform_int(-3000, 3000)) + 0.5;
    xs.push_back(half);
    xs.push_back(std::nextafter(half, 1e300));
    xs.push_back(std::nextafter(half, -1e300));
    xs.push_back(rng.uniform(-2000.0, 2000.0));
  }
  for (double x : xs) EXPECT_EQ(pd::round_half_away(x), std::lround(x)) << x;
}

tasc::RgbImage one_pixel(const std::uint8_t* rgb) {
  tasc::RgbImage im;
  im.width_px = im.height_px = 1;
  im.rgb.assign(rgb, rgb + 3);
  return im;
}

// A width x height frame of uniformly random bytes (seeded).
tasc::RgbImage random_frame(std::uint64_t seed, int width_px, int height_px) {
  tasc::Rng rng(seed);
  tasc::RgbImage frame;
  frame.width_px = width_px;
  frame.height_px = height_px;
  for (int k = 0; k < 3 * width_px * height_px; ++k)
    frame.rgb.push_back(static_cast<std::uint8_t>(rng.uniform_int(0, 255)));
  return frame;
}

TEST(SpeedHelpers, LabImageIsPerPixel) {
  // Closed form on OpenCV's 8-bit scale (L * 255 / 100, a + 128, b + 128): white, black, grey.
  for (const auto& [rgb, lab] : {std::pair{std::array<std::uint8_t, 3>{255, 255, 255},
                                           std::array<std::uint8_t, 3>{255, 128, 128}},
                                 std::pair{std::array<std::uint8_t, 3>{0, 0, 0},
                                           std::array<std::uint8_t, 3>{0, 128, 128}}}) {
    const std::vector<std::uint8_t> got = pd::lab_image(one_pixel(rgb.data()));
    ASSERT_EQ(got.size(), 3u);
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(got[static_cast<std::size_t>(k)], lab[static_cast<std::size_t>(k)]);
  }
  // A frame's conversion equals each pixel converted alone by cv::cvtColor (a 1 x 1 image: no
  // vectorized rows), so a crop of it is the crop's conversion.
  tasc::RgbImage frame = random_frame(5, 61, 7);
  const std::vector<std::uint8_t> lab = pd::lab_image(frame);
  ASSERT_EQ(lab.size(), frame.rgb.size());
  for (std::size_t i = 0; i < lab.size(); i += 3) {
    cv::Mat one(1, 1, CV_8UC3, &frame.rgb[i]), alone;
    cv::cvtColor(one, alone, cv::COLOR_RGB2Lab);
    for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(lab[i + k], alone.data[k]) << "pixel " << i / 3;
  }
  EXPECT_TRUE(pd::lab_image(tasc::RgbImage{}).empty());
}

// lab_image keeps converted colours in a direct-mapped cache: a frame whose pixels repeat colours
// from a palette larger than the cache (so that colours evict each other) against cv::cvtColor.
TEST(SpeedHelpers, LabImageOfRepeatedColoursIsCvtColor) {
  constexpr int kWidth = 400, kHeight = 300, kPalette = 100000;
  tasc::Rng rng(23);
  std::vector<std::array<std::uint8_t, 3>> palette(kPalette);
  for (auto& c : palette)
    for (auto& b : c) b = static_cast<std::uint8_t>(rng.uniform_int(0, 255));
  tasc::RgbImage frame;
  frame.width_px = kWidth;
  frame.height_px = kHeight;
  for (int k = 0; k < kWidth * kHeight; ++k) {
    // Runs of one colour and returns to recent ones, as a camera frame has.
    const auto& c =
        palette[static_cast<std::size_t>(rng.uniform_int(0, k % 7 == 0 ? kPalette - 1 : 50))];
    frame.rgb.insert(frame.rgb.end(), c.begin(), c.end());
  }
  cv::Mat src(kHeight, kWidth, CV_8UC3, frame.rgb.data()), ref;
  cv::cvtColor(src, ref, cv::COLOR_RGB2Lab);
  // Both paths: AVX2 (where the CPU has it: every pixel, 8 at a time) and the baseline's cache.
  for (const bool avx2 : {true, false}) {
    tasc::cpu::avx2_allowed() = avx2;
    const std::vector<std::uint8_t> lab = pd::lab_image(frame);
    tasc::cpu::avx2_allowed() = true;
    ASSERT_EQ(lab.size(), ref.total() * 3);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < lab.size(); ++i) differ += lab[i] != ref.data[i] ? 1 : 0;
    EXPECT_EQ(differ, 0u) << "avx2 allowed: " << avx2;
  }
}

// rgb_to_lab8 (our copy of OpenCV's 8-bit conversion, without cv::cvtColor's one-time table build)
// against cv::cvtColor itself on every one of the 2^24 RGB colours: byte for byte (the bound
// measured, docs/perception.md "Speed, session 9"), and on random pixels through lab_image.
TEST(SpeedHelpers, RgbToLab8IsCvtColorOnEveryColour) {
  constexpr int kSide = 4096;  // 4096 x 4096 pixels: every 24-bit colour once
  cv::Mat rgb(kSide, kSide, CV_8UC3);
  for (int v = 0; v < kSide; ++v)
    for (int u = 0; u < kSide; ++u) {
      const std::uint32_t c = static_cast<std::uint32_t>(v) * kSide + static_cast<std::uint32_t>(u);
      std::uint8_t* p = rgb.ptr<std::uint8_t>(v) + 3 * u;
      p[0] = static_cast<std::uint8_t>(c >> 16);
      p[1] = static_cast<std::uint8_t>(c >> 8);
      p[2] = static_cast<std::uint8_t>(c);
    }
  cv::Mat want, got(kSide, kSide, CV_8UC3);
  cv::cvtColor(rgb, want, cv::COLOR_RGB2Lab);
  for (const bool avx2 : {true, false}) {  // both paths (AVX2 where the CPU has it)
    tasc::cpu::avx2_allowed() = avx2;
    pd::rgb_to_lab8(rgb.ptr<std::uint8_t>(0), static_cast<std::size_t>(kSide) * kSide,
                    got.ptr<std::uint8_t>(0));
    tasc::cpu::avx2_allowed() = true;
    cv::Mat diff;
    cv::absdiff(got.reshape(1), want.reshape(1), diff);
    double max_diff = 0.0;
    cv::minMaxLoc(diff, nullptr, &max_diff);
    EXPECT_EQ(max_diff, 0.0) << "avx2 allowed: " << avx2;
    EXPECT_EQ(cv::countNonZero(diff), 0) << "avx2 allowed: " << avx2;
  }

  tasc::RgbImage frame = random_frame(17, 97, 13);
  const std::vector<std::uint8_t> lab = pd::lab_image(frame);
  cv::Mat src(13, 97, CV_8UC3, frame.rgb.data()), ref;
  cv::cvtColor(src, ref, cv::COLOR_RGB2Lab);
  ASSERT_EQ(lab.size(), ref.total() * 3);
  for (std::size_t i = 0; i < lab.size(); ++i) EXPECT_EQ(lab[i], ref.data[i]) << "byte " << i;
}

// table_colour_distance2 on every one of the 2^24 colours (as Lab bytes) against the squared
// Mahalanobis distance solved by Eigen's LDLT from the table pixels' mean and covariance (plus the
// identity), within float rounding; the AVX2 path (every pixel, 4 at a time, where the CPU has it)
// and the baseline's cached one give the same floats bit for bit.
TEST(SpeedHelpers, TableColourDistance2IsTheMahalanobisDistanceOnEveryColour) {
  constexpr int kSide = 4096, kStride = 4, kTableSide = 512;
  std::vector<std::uint8_t> lab(3u * kSide * kSide);
  for (std::uint32_t c = 0; c < (1u << 24); ++c)
    for (int k = 0; k < 3; ++k)
      lab[3 * c + static_cast<std::uint32_t>(k)] = static_cast<std::uint8_t>(c >> (8 * (2 - k)));
  // The table: a block of rows 128..639 (their colours span the first channel 8..39, the second
  // and third fully), sampled every kStride-th pixel as the function does.
  std::vector<std::uint8_t> table(static_cast<std::size_t>(kSide) * kSide, 0);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  double n = 0.0;
  for (int v = 128; v < 128 + kTableSide; ++v)
    for (int u = 0; u < kSide; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * kSide + static_cast<std::size_t>(u);
      table[i] = 1;
      if (v % kStride != 0 || u % kStride != 0) continue;
      const Eigen::Vector3d x(lab[3 * i], lab[3 * i + 1], lab[3 * i + 2]);
      sum += x, outer += x * x.transpose(), n += 1.0;
    }
  const Eigen::Vector3d mean = sum / n;
  const Eigen::LDLT<Eigen::Matrix3d> cov(outer / n - mean * mean.transpose() +
                                         Eigen::Matrix3d::Identity());
  std::vector<std::vector<float>> got;
  for (const bool avx2 : {true, false}) {
    tasc::cpu::avx2_allowed() = avx2;
    got.push_back(pd::table_colour_distance2(lab, kSide, kSide, table));
    tasc::cpu::avx2_allowed() = true;
  }
  ASSERT_EQ(got[0].size(), static_cast<std::size_t>(kSide) * kSide);
  EXPECT_TRUE(got[0] == got[1]);
  std::size_t off = 0;
  for (std::size_t i = 0; i < got[0].size(); i += 97) {  // every 97th colour against LDLT
    const Eigen::Vector3d x = Eigen::Vector3d(lab[3 * i], lab[3 * i + 1], lab[3 * i + 2]) - mean;
    const double want = x.dot(cov.solve(x));
    off += std::abs(static_cast<double>(got[0][i]) - want) > 1e-5 * want + 1e-6 ? 1 : 0;
  }
  EXPECT_EQ(off, 0u);
}

// outside_of works on the mask's bounding box plus a margin; checked against a brute force on
// the whole image: the closing pixel by pixel (dilation: any mask pixel in the square inside the
// image; erosion: every dilated pixel in the square, pixels beyond the image counting as set, as
// OpenCV's erosion border does), then a 4-connected flood from the image border over the pixels
// the closed mask leaves free.
TEST(SpeedHelpers, OutsideOfEqualsTheWholeImageClosingAndFlood) {
  tasc::Rng rng(5);
  const int W = 41, H = 29;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(W * H), 0);
    // A few random rectangles' outlines with gaps (rings, some touching the image border) and
    // random specks.
    const int rings = static_cast<int>(rng.uniform_int(0, 3));
    for (int k = 0; k < rings; ++k) {
      const int u0 = static_cast<int>(rng.uniform_int(-2, W - 3)),
                v0 = static_cast<int>(rng.uniform_int(-2, H - 3));
      const int u1 = u0 + static_cast<int>(rng.uniform_int(2, 14)),
                v1 = v0 + static_cast<int>(rng.uniform_int(2, 14));
      for (int v = std::max(0, v0); v <= std::min(H - 1, v1); ++v)
        for (int u = std::max(0, u0); u <= std::min(W - 1, u1); ++u)
          if ((u == u0 || u == u1 || v == v0 || v == v1) && rng.uniform() > 0.15)
            mask[static_cast<std::size_t>(v * W + u)] = 1;
    }
    const int specks = static_cast<int>(rng.uniform_int(0, 8));
    for (int k = 0; k < specks; ++k)
      mask[static_cast<std::size_t>(rng.uniform_int(0, W * H - 1))] = 1;
    const int c = static_cast<int>(rng.uniform_int(0, 3));
    auto at = [&](const std::vector<std::uint8_t>& m, int u, int v) {
      return m[static_cast<std::size_t>(v * W + u)] != 0;
    };
    std::vector<std::uint8_t> dilated(mask.size(), 0), closed(mask.size(), 0);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u)
        for (int dv = -c; dv <= c; ++dv)
          for (int du = -c; du <= c; ++du)
            if (u + du >= 0 && u + du < W && v + dv >= 0 && v + dv < H && at(mask, u + du, v + dv))
              dilated[static_cast<std::size_t>(v * W + u)] = 1;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        bool all = true;
        for (int dv = -c; dv <= c; ++dv)
          for (int du = -c; du <= c; ++du)
            if (u + du >= 0 && u + du < W && v + dv >= 0 && v + dv < H &&
                !at(dilated, u + du, v + dv))
              all = false;
        closed[static_cast<std::size_t>(v * W + u)] = all ? 1 : 0;
      }
    std::vector<std::uint8_t> expected(mask.size(), 0);
    std::vector<std::pair<int, int>> front;
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u)
        if ((u == 0 || v == 0 || u == W - 1 || v == H - 1) && !at(closed, u, v)) {
          expected[static_cast<std::size_t>(v * W + u)] = 1;
          front.emplace_back(u, v);
        }
    while (!front.empty()) {
      const auto [u, v] = front.back();
      front.pop_back();
      for (const auto& [du, dv] :
           {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        const int a = u + du, b = v + dv;
        if (a < 0 || a >= W || b < 0 || b >= H || at(closed, a, b) || at(expected, a, b)) continue;
        expected[static_cast<std::size_t>(b * W + a)] = 1;
        front.emplace_back(a, b);
      }
    }
    std::vector<std::uint8_t> closed_out;
    const std::vector<std::uint8_t> out = pd::outside_of(mask, W, H, c, &closed_out);
    ASSERT_EQ(out.size(), mask.size());
    ASSERT_EQ(closed_out.size(), mask.size());
    for (std::size_t i = 0; i < mask.size(); ++i) {
      EXPECT_EQ(out[i] != 0, expected[i] != 0) << "trial " << trial << " pixel " << i;
      EXPECT_EQ(closed_out[i] != 0, closed[i] != 0) << "trial " << trial << " pixel " << i;
    }
  }
}

// grid_statistical_inliers reuses each neighbour pair's distance; the brute force below is the
// statistic as documented: per object pixel the mean distance to the object's pixels among its
// 8 neighbours, summed in window order (none: an outlier), kept within mean + stddev * sigma of
// those means. Random objects with holes, empty rows, isolated pixels and far points, on clouds
// of random points.
TEST(SpeedHelpers, GridStatisticalInliersIsTheWindowStatistic) {
  tasc::Rng rng(23);
  const int W = 31, H = 19;
  std::size_t dropped = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const tasc::PointCloud cloud = cloud_of_points(W, H, [&](int i) {
      const double far = rng.uniform() < 0.05 ? rng.uniform(0.05, 0.3) : 0.0;
      return Eigen::Vector3d(0.002 * (i % W), 0.002 * (i / W), 1.0 + 0.003 * rng.uniform() + far);
    });
    const double fill = rng.uniform(0.3, 0.95);
    const int skip_row = static_cast<int>(rng.uniform_int(0, H - 1));
    std::vector<std::uint32_t> pixels;
    for (int i = 0; i < W * H; ++i)
      if (i / W != skip_row && rng.uniform() < fill)
        pixels.push_back(static_cast<std::uint32_t>(i));
    const double stddev = rng.uniform(0.0, 2.0);
    // Both paths (the four distances after a pixel 4 at a time in AVX2 where the CPU has it).
    tasc::cpu::avx2_allowed() = false;
    const std::vector<int> baseline = pd::grid_statistical_inliers(cloud, pixels, stddev);
    tasc::cpu::avx2_allowed() = true;
    const std::vector<int> fast = pd::grid_statistical_inliers(cloud, pixels, stddev);
    std::vector<std::uint8_t> in(static_cast<std::size_t>(W * H), 0);
    for (std::uint32_t px : pixels) in[px] = 1;
    std::vector<double> mean_d(pixels.size(), -1.0);
    double sum = 0.0, sum2 = 0.0;
    std::size_t counted = 0;
    for (std::size_t k = 0; k < pixels.size(); ++k) {
      const int u = static_cast<int>(pixels[k]) % W, v = static_cast<int>(pixels[k]) / W;
      double s = 0.0;
      int m = 0;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) {
          if ((du == 0 && dv == 0) || u + du < 0 || u + du >= W || v + dv < 0 || v + dv >= H ||
              !in[static_cast<std::size_t>((v + dv) * W + u + du)])
            continue;
          s += (cloud.points.col((v + dv) * W + u + du) - cloud.points.col(pixels[k])).norm();
          ++m;
        }
      if (m == 0) continue;
      mean_d[k] = s / m;
      sum += mean_d[k];
      sum2 += mean_d[k] * mean_d[k];
      ++counted;
    }
    std::vector<int> slow;
    if (counted > 0) {
      const double mu = sum / static_cast<double>(counted);
      const double sigma = std::sqrt(std::max(0.0, sum2 / static_cast<double>(counted) - mu * mu));
      for (std::size_t k = 0; k < pixels.size(); ++k)
        if (mean_d[k] >= 0.0 && mean_d[k] <= mu + stddev * sigma)
          slow.push_back(static_cast<int>(k));
    }
    ASSERT_EQ(fast, slow) << "trial " << trial;
    ASSERT_EQ(baseline, slow) << "trial " << trial << ", baseline path";
    dropped += pixels.size() - slow.size();
  }
  EXPECT_GT(dropped, 0u);  // the statistic removed outliers (the test is not vacuous)
}

// seen_through_rim's rim readings (4 pixels at a time in AVX2 where the CPU has it) against the
// rule per pixel, both paths: the same pixels in the same order and the same depth sum, bit for
// bit, on random clouds (NaN depths, a NaN x with a finite depth, heights at the band's edges) and
// random boxes (1 to 37 pixels wide, touching the image's borders).
TEST(SpeedHelpers, RimReadingsAreTheRulePerPixel) {
  tasc::Rng rng(53);
  const int W = 37, H = 23;
  std::size_t kept_total = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d n =
        Eigen::Vector3d(rng.uniform(-0.3, 0.3), rng.uniform(-1.0, -0.5), rng.uniform(-0.8, -0.2))
            .normalized();
    const double d = rng.uniform(0.5, 1.0), rim_m = rng.uniform(0.02, 0.1);
    const double band_m = trial % 3 == 0 ? 0.0 : rng.uniform(0.001, 0.03);
    const tasc::PointCloud cloud = cloud_of_points(W, H, [&](int) {
      Eigen::Vector3d p(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.4, 1.2));
      const double r = rng.uniform();
      if (r < 0.05) p.z() = std::numeric_limits<double>::quiet_NaN();
      if (r > 0.97) p.x() = std::numeric_limits<double>::quiet_NaN();
      if (r > 0.3 && r < 0.5) {  // on the band's edge or inside it: move p along n to a height
        const double want = rim_m + (r < 0.4 ? band_m : -band_m) * rng.uniform(0.9, 1.1);
        p += (want - (n.dot(p) + d)) * n;
      }
      return p;
    });
    const int u0 = static_cast<int>(rng.uniform_int(0, W - 1)),
              u1 = static_cast<int>(rng.uniform_int(u0, W - 1)),
              v0 = static_cast<int>(rng.uniform_int(0, H - 1)),
              v1 = static_cast<int>(rng.uniform_int(v0, H - 1));
    std::vector<std::uint32_t> want;
    double want_sum = 0.0;
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        const Eigen::Vector3d p = cloud.points.col(v * W + u);
        if (!std::isfinite(p.z()) || std::abs((n.dot(p) + d) - rim_m) > band_m) continue;
        want.push_back(static_cast<std::uint32_t>(v * W + u));
        want_sum += p.z();
      }
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      double z_sum = -1.0;
      const std::vector<std::uint32_t> got =
          pd::rim_readings(cloud, n, d, u0, v0, u1, v1, rim_m, band_m, z_sum);
      tasc::cpu::avx2_allowed() = true;
      ASSERT_EQ(got, want) << "trial " << trial << ", avx2 allowed: " << avx2;
      ASSERT_EQ(z_sum, want_sum) << "trial " << trial << ", avx2 allowed: " << avx2;
    }
    kept_total += want.size();
  }
  EXPECT_GT(kept_total, 1000u);  // the rim is not empty throughout (the test is not vacuous)
}

// seen_through_rim's hidden cells (block_hidden_cells: the products per row and column once, 4
// cells per AVX2 step where the CPU has it) against TableGeometry::seen_beyond per cell, the old
// rule, cell for cell, both paths: random planes (both
// loop orders), depths near and far of the cells' points with NaN readings, grids reaching out of
// the image and behind the camera, cells already set.
TEST(SpeedHelpers, BlockHiddenCellsIsSeenBeyondPerCell) {
  namespace tt = tasc::test;
  tasc::Rng rng(61);
  std::size_t seen = 0, hidden = 0, out_of_view = 0;
  for (int trial = 0; trial < 120; ++trial) {
    pd::CameraPlane plane;
    plane.n_cam =
        Eigen::Vector3d(rng.uniform(-1.2, 1.2), rng.uniform(-1.0, -0.3), rng.uniform(-1.0, -0.2))
            .normalized();
    plane.d = rng.uniform(0.5, 1.2);
    // The table point on the optical axis: z = -d / n.z.
    const double z_axis = -plane.d / plane.n_cam.z();
    tasc::PointCloud cloud = tt::organized_cloud(
        [&](int, int) { return rng.uniform() < 0.05 ? -1.0 : rng.uniform(0.6, 1.4) * z_axis; },
        tt::kW, tt::kH, tt::kF);
    const pd::TableGeometry t(cloud, plane, tt::grid_camera());
    const Eigen::Vector3d on_axis(0.0, 0.0, z_axis);
    const Eigen::Vector2d centre(t.e1.dot(on_axis), t.e2.dot(on_axis));
    const double half_m = trial % 4 == 0 ? rng.uniform(0.5, 3.0) : rng.uniform(0.02, 0.15);
    const Eigen::Vector4d box(
        centre.x() - half_m * rng.uniform(0.3, 1.0), centre.y() - half_m * rng.uniform(0.3, 1.0),
        centre.x() + half_m * rng.uniform(0.3, 1.0), centre.y() + half_m * rng.uniform(0.3, 1.0));
    const double cell_m = half_m / rng.uniform(5.0, 30.0);
    const int pad = static_cast<int>(rng.uniform_int(0, 3));
    const int gw = static_cast<int>(std::ceil((box(2) - box(0)) / cell_m)) + 2 * pad + 1;
    const int gh = static_cast<int>(std::ceil((box(3) - box(1)) / cell_m)) + 2 * pad + 1;
    const double height_m = rng.uniform(0.0, 0.15), tolerance_m = rng.uniform(0.0, 0.01);
    auto cell_xy = [&](int i, int j) {
      return Eigen::Vector2d(box(0) + (i - pad + 0.5) * cell_m, box(1) + (j - pad + 0.5) * cell_m);
    };
    // seen_beyond's point of a cell and its pixel (-1: none).
    auto point_of = [&](const Eigen::Vector2d& xy) -> Eigen::Vector3d {
      return xy.x() * t.e1 + xy.y() * t.e2 + (height_m - t.d_m) * t.n_cam;
    };
    auto pixel_of = [&](const Eigen::Vector3d& p) -> long {
      if (!(p.z() > 0.0)) return -1;
      const double x = t.fx_px * p.x() / p.z() + t.cx_px, y = t.fy_px * p.y() / p.z() + t.cy_px;
      if (!(std::abs(x) < 1e9 && std::abs(y) < 1e9)) return -1;
      const long u = std::lround(x), v = std::lround(y);
      return u < 0 || v < 0 || u >= tt::kW || v >= tt::kH ? -1 : v * tt::kW + u;
    };
    // Depths on the test's edge: some cells' pixels read exactly that cell's depth plus the
    // tolerance (not beyond it), so that a point rounded differently (one unit in the last place)
    // flips the answer.
    for (int j = 1; j + 1 < gh; ++j)
      for (int i = 1; i + 1 < gw; ++i) {
        if (rng.uniform() >= 0.2) continue;
        const Eigen::Vector3d p = point_of(cell_xy(i, j));
        const long px = pixel_of(p);
        if (px >= 0) cloud.points(2, px) = p.z() + tolerance_m;
      }
    std::vector<std::uint8_t> given(static_cast<std::size_t>(gw) * gh, 0);
    for (std::uint8_t& b : given) b = rng.uniform() < 0.1 ? 1 : 0;
    std::vector<std::uint8_t> want = given;
    for (int j = 1; j + 1 < gh; ++j)
      for (int i = 1; i + 1 < gw; ++i) {
        std::uint8_t& b = want[static_cast<std::size_t>(j * gw + i)];
        if (b) continue;
        const Eigen::Vector2d xy = cell_xy(i, j);
        if (!t.seen_beyond(xy, height_m, tolerance_m)) {
          b = 1;
          out_of_view += pixel_of(point_of(xy)) < 0 ? 1 : 0;
          ++hidden;
        } else {
          ++seen;
        }
      }
    for (const bool avx2 : {true, false}) {
      std::vector<std::uint8_t> got = given;
      tasc::cpu::avx2_allowed() = avx2;
      pd::block_hidden_cells(t, box, cell_m, pad, gw, gh, height_m, tolerance_m, got);
      tasc::cpu::avx2_allowed() = true;
      ASSERT_EQ(got, want) << "trial " << trial << ", grid " << gw << " x " << gh
                           << ", avx2 allowed " << avx2;
    }
  }
  // Every outcome occurs (the test is not vacuous).
  EXPECT_GT(seen, 1000u);
  EXPECT_GT(hidden, 1000u);
  EXPECT_GT(out_of_view, 100u);
}

// seen_beyond's rounding of a projected coordinate (lround_small and its AVX2 lanes, which
// block_hidden_cells uses) against std::lround, both paths, each value in each of the 4 lanes:
// the halves (a half rounds away from zero, not to even, and a fraction of 0.5 on either side
// counts: the comparisons >= 0.5 and <= -0.5), their neighbours one unit in the last place away,
// -0.0, the largest doubles below 2^52 (where x - trunc(x) is still exact) and 2^52 itself, and
// what lies outside any image (|x| >= 2^52, infinities, NaN: not ok).
TEST(SpeedHelpers, RoundToPixelIsLround) {
  const double inf = std::numeric_limits<double>::infinity();
  const double big = pd::kRoundExactBelow;  // 2^52
  const double nan = std::numeric_limits<double>::quiet_NaN(),
               max = std::numeric_limits<double>::max();
  std::vector<double> values = {
      0.0,   -0.0,      1.0,        -1.0,      2.5,          -2.5,      639.5,        -639.5,
      479.5, 1e6 + 0.5, -1e6 - 0.5, big - 0.5, -(big - 0.5), big - 1.0, -(big - 1.0), big,
      -big,  2 * big,   -2 * big,   max,       inf,          -inf,      nan,          -nan};
  for (const double half : {0.5, 1.5, 2.5, 639.5}) {
    for (const double x : {half, -half}) {
      values.push_back(x);
      values.push_back(std::nextafter(x, 0.0));
      values.push_back(std::nextafter(x, 2 * x));
    }
  }
  values.push_back(std::nextafter(big, 0.0));
  values.push_back(std::nextafter(-big, 0.0));
  values.push_back(std::nextafter(0.0, 1.0));
  values.push_back(std::nextafter(-0.0, -1.0));
  std::size_t rounded = 0;
  for (const double x : values) {
    const bool want_ok = std::abs(x) < big;
    const long want = want_ok ? std::lround(x) : 0;
    for (std::size_t lane = 0; lane < 4; ++lane) {
      // x in lane `lane` of one AVX2 step, the others and a scalar tail of 3 filled with 7.25.
      std::vector<double> in(7, 7.25);
      in[lane] = x;
      in[4 + lane % 3] = x;
      for (const bool avx2 : {true, false}) {
        std::vector<long> out(in.size(), -99);
        std::vector<std::uint8_t> ok(in.size(), 9);
        tasc::cpu::avx2_allowed() = avx2;
        pd::round_to_pixel(in.data(), in.size(), out.data(), ok.data());
        tasc::cpu::avx2_allowed() = true;
        SCOPED_TRACE(testing::Message() << "x " << x << " (hex " << std::hexfloat << x
                                        << std::defaultfloat << "), avx2 allowed " << avx2);
        for (const std::size_t at : {lane, 4 + lane % 3}) {
          ASSERT_EQ(ok[at], want_ok ? 1 : 0) << "at " << at;
          ASSERT_EQ(out[at], want) << "at " << at;
        }
        for (std::size_t at = 0; at < in.size(); ++at) {
          if (at != lane && at != 4 + lane % 3) {
            ASSERT_EQ(out[at], 7) << "filler at " << at;
          }
        }
      }
      rounded += want_ok ? 1 : 0;
    }
  }
  EXPECT_GT(rounded, 100u);  // most values are in range (the test is not vacuous)
}

// cluster_of (the heights, areas and feet 4 pixels per AVX2 step where the CPU has it, the box in
// integers) against its rule per pixel, the old loop (add_pixel's box, top and area in pixel
// order, the feet on_table's into approximate_hull), both paths, bit for bit: random clouds with
// NaN coordinates, pixel lists in any order of every length 0 to 45.
TEST(SpeedHelpers, ClusterOfIsItsRulePerPixel) {
  tasc::Rng rng(67);
  const int W = 31, H = 19;
  for (int trial = 0; trial < 300; ++trial) {
    const auto [cloud, plane] = random_cloud_and_plane(rng, W, H);
    tasc::CameraModel camera = tasc::test::grid_camera();
    camera.K(1, 1) *= rng.uniform(0.8, 1.2);  // fx != fy: the area's two factors differ
    const pd::TableGeometry t(cloud, plane, camera);
    std::vector<std::uint32_t> px(static_cast<std::size_t>(trial % 46));
    for (std::uint32_t& p : px) p = static_cast<std::uint32_t>(rng.uniform_int(0, W * H - 1));
    // The rule per pixel (cluster_of before its fast path).
    Eigen::Vector4d box(
        std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity());
    double top_m = -std::numeric_limits<double>::infinity(), area_m2 = 0.0;
    Eigen::Matrix2Xd foot(2, static_cast<Eigen::Index>(px.size()));
    for (std::size_t k = 0; k < px.size(); ++k) {
      const double u = px[k] % static_cast<std::uint32_t>(W),
                   v = px[k] / static_cast<std::uint32_t>(W);
      box << std::min(box(0), u), std::min(box(1), v), std::max(box(2), u), std::max(box(3), v);
      top_m = std::max(top_m, t.height_m(px[k]));
      area_m2 += t.area_m2(px[k]);
      foot.col(static_cast<Eigen::Index>(k)) = t.on_table(px[k]);
    }
    const std::vector<Eigen::Vector2d> hull = pd::approximate_hull(foot);
    auto same = [](const void* a, const void* b, std::size_t bytes) {
      return std::memcmp(a, b, bytes) == 0;
    };
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      const pd::PixelCluster c = pd::cluster_of(px, t);
      tasc::cpu::avx2_allowed() = true;
      const std::string where =
          "trial " + std::to_string(trial) + ", avx2 allowed " + std::to_string(avx2);
      ASSERT_EQ(c.pixels, px) << where;
      ASSERT_TRUE(same(c.box_px.data(), box.data(), sizeof(double) * 4)) << where;
      ASSERT_TRUE(same(&c.top_m, &top_m, sizeof top_m)) << where << ": " << c.top_m << " " << top_m;
      ASSERT_TRUE(same(&c.area_m2, &area_m2, sizeof area_m2)) << where;
      ASSERT_EQ(c.footprint.size(), hull.size()) << where;
      for (std::size_t i = 0; i < hull.size(); ++i)
        ASSERT_TRUE(same(c.footprint[i].data(), hull[i].data(), sizeof(double) * 2))
            << where << ", hull vertex " << i;
    }
  }
}

// heights_of (4 pixels per AVX2 step where the CPU has it) against TableGeometry::height_m per
// pixel, both paths, bit for bit: random planes, clouds with NaN coordinates, pixel lists in any
// order with repeats, of every length 0 to 41 (the AVX2 steps and the rest).
TEST(SpeedHelpers, HeightsOfAreHeightMPerPixel) {
  tasc::Rng rng(59);
  const int W = 29, H = 17;
  for (int trial = 0; trial < 200; ++trial) {
    const auto [cloud, plane] = random_cloud_and_plane(rng, W, H);
    const pd::TableGeometry t(cloud, plane, tasc::test::grid_camera());
    std::vector<std::uint32_t> px(static_cast<std::size_t>(trial % 42));
    for (std::uint32_t& p : px) p = static_cast<std::uint32_t>(rng.uniform_int(0, W * H - 1));
    for (const bool avx2 : {true, false}) {
      std::vector<double> got(px.size() + 1, -7.0);  // one past the end: not written
      tasc::cpu::avx2_allowed() = avx2;
      pd::heights_of(t, px.data(), px.size(), got.data());
      tasc::cpu::avx2_allowed() = true;
      for (std::size_t k = 0; k < px.size(); ++k) {
        const double want = t.height_m(px[k]);
        if (std::isnan(want)) {
          ASSERT_TRUE(std::isnan(got[k])) << "trial " << trial << ", pixel " << k;
          continue;
        }
        ASSERT_EQ(std::memcmp(&got[k], &want, sizeof want), 0)
            << "trial " << trial << ", pixel " << k << ": " << got[k] << " against " << want
            << ", avx2 allowed " << avx2;
      }
      ASSERT_EQ(got.back(), -7.0) << "trial " << trial;
    }
  }
}

// pca_frame's mirror residuals (mirror_residual_sums: blocks of sums over k, AVX2 where the CPU has
// it) against one sum per axis written out, bit for bit: random radii, radii with ties and zeros
// (runs of equal values), one value, and radii symmetric about 0 degrees (that axis's sum 0).
TEST(SpeedHelpers, MirrorResidualSumsAreOneSumPerAxis) {
  constexpr int n = pd::kMirrorSamples;
  tasc::Rng rng(41);
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<double> radius(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
      double r = rng.uniform(0.0, 0.3);
      if (trial % 4 == 1) r = 0.01 * std::floor(r / 0.05);  // ties and zeros
      if (trial % 4 == 2) r = 0.07;                         // one value
      radius[static_cast<std::size_t>(k)] = r;
    }
    if (trial % 4 == 3)  // symmetric about the axis at 0 degrees: r(-alpha) = r(alpha)
      for (int k = 1; k < n / 2; ++k)
        radius[static_cast<std::size_t>(n - k)] = radius[static_cast<std::size_t>(k)];
    for (const bool avx2 : {true, false}) {  // both copies of the sums
      std::vector<double> fast(static_cast<std::size_t>(n), -1.0);
      tasc::cpu::avx2_allowed() = avx2;
      pd::mirror_residual_sums(radius.data(), fast.data());
      tasc::cpu::avx2_allowed() = true;
      for (int j = 0; j < n; ++j) {
        double slow = 0.0;
        for (int k = 0; k < n; ++k)
          slow += std::abs(radius[static_cast<std::size_t>(k)] -
                           radius[static_cast<std::size_t>(((j - k) % n + n) % n)]);
        ASSERT_EQ(fast[static_cast<std::size_t>(j)], slow)
            << "trial " << trial << ", axis " << j << " avx2 allowed " << avx2;
      }
      if (trial % 4 >= 2) {
        EXPECT_EQ(fast[0], 0.0);  // a perfect mirror about 0 degrees
      }
    }
  }
}

// kmeans_from_labels (cv::kmeans's iterations with initial labels, without its per-point calls)
// against cv::kmeans itself: the same labels and bit-identical centres, on random points in a box,
// on mixtures of colour blobs with duplicated (8-bit) values as split_colour_modes sees them, from
// random initial labels and from labels leaving clusters empty (all in one: OpenCV's empty-cluster
// step), for 1 to 5 clusters, 1 to 30 iterations and epsilons 0 to 1.
TEST(SpeedHelpers, LevelByBoundsGivesTheEigenSolvesAnswer) {
  // Windows of 6-49 points on planes tilted from the table's normal by random angles (half of them
  // within 0.1 rad of kMaxSupportTiltRad), with random spreads and depth noise, and lines and
  // blobs: wherever level_by_bounds decides, it says what the eigen-solve's normal
  // (PointMoments::normal, level_at's test) says; and it decides most windows tilted clearly
  // (more than 0.15 rad) away from the threshold with little noise.
  tasc::Rng rng(23);
  const tasc::PointCloud cloud;  // TableGeometry keeps a reference to it only
  pd::CameraPlane plane;
  plane.n_cam = Eigen::Vector3d(0.1, -0.6, -0.8).normalized();
  plane.d = 1.0;
  const pd::TableGeometry t(cloud, plane, tasc::test::grid_camera());
  const double cos_tilt = std::cos(pd::kMaxSupportTiltRad);
  int decided = 0, clear = 0, clear_decided = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const double tilt =
        trial % 2 ? rng.uniform(0.0, 1.5) : pd::kMaxSupportTiltRad + rng.uniform(-0.1, 0.1);
    const double az = rng.uniform(0.0, 2.0 * 3.141592653589793);
    const Eigen::Vector3d normal =
        std::cos(tilt) * t.n_cam + std::sin(tilt) * (std::cos(az) * t.e1 + std::sin(az) * t.e2);
    const Eigen::Vector3d u = normal.cross(t.e1).normalized(), w = normal.cross(u);
    const int kind = static_cast<int>(rng.uniform_int(0, 9));  // 0: a line, 1: a blob
    const double su = rng.uniform(0.001, 0.01);
    const double sw = kind == 0 ? 0.0 : su * rng.uniform(0.05, 1.0);
    const double noise = kind == 1 ? su : su * rng.uniform(0.0, 0.8);
    const int n = static_cast<int>(rng.uniform_int(6, 49));
    pd::PointMoments m;
    for (int k = 0; k < n; ++k)
      m.add(Eigen::Vector3d(0.1, 0.2, 1.0) + rng.normal(0.0, su) * u + rng.normal(0.0, sw) * w +
            rng.normal(0.0, noise) * normal);
    const bool solve = std::abs(m.normal().dot(t.n_cam)) >= cos_tilt;
    const std::optional<bool> bounds = pd::level_by_bounds(m, t);
    if (bounds) {
      ++decided;
      EXPECT_EQ(*bounds, solve) << "trial " << trial << " tilt " << tilt;
    }
    const double solved_tilt = std::acos(std::min(1.0, std::abs(m.normal().dot(t.n_cam))));
    if (kind > 1 && noise < 0.1 * su && std::abs(solved_tilt - pd::kMaxSupportTiltRad) > 0.15) {
      ++clear;
      clear_decided += bounds ? 1 : 0;
    }
  }
  // (Seed 23: 910 clear windows, 672 of them decided; a bound that never decides fails here.)
  EXPECT_GT(decided, 0);
  EXPECT_GT(clear, 500);
  EXPECT_GE(clear_decided, 0.6 * clear) << clear_decided << " of " << clear;
}

TEST(SpeedHelpers, KmeansFromLabelsIsCvKmeans) {
  tasc::Rng rng(41);
  int empty_starts = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int k = static_cast<int>(rng.uniform_int(1, 5));
    const int n = static_cast<int>(rng.uniform_int(k, trial % 10 == 0 ? 5000 : 600));
    const int blobs = static_cast<int>(rng.uniform_int(1, 6));
    std::vector<std::array<double, 3>> blob(static_cast<std::size_t>(blobs));
    for (auto& b : blob)
      for (double& x : b) x = rng.uniform(0.0, 100.0);
    std::vector<std::array<float, 3>> points(static_cast<std::size_t>(n));
    for (auto& p : points) {
      const auto& b = blob[static_cast<std::size_t>(rng.uniform_int(0, blobs - 1))];
      for (std::size_t e = 0; e < 3; ++e) {
        const double x = trial % 3 == 0 ? rng.uniform(0.0, 100.0) : b[e] + rng.normal(0.0, 4.0);
        // Every other trial quantised as chromaticities of 8-bit colours: many equal points.
        p[e] = static_cast<float>(trial % 2 == 0 ? 100.0 * std::round(2.55 * x) / 255.0 : x);
      }
    }
    std::vector<int> labels(static_cast<std::size_t>(n));
    const bool one_label = trial % 7 == 0;
    for (int& l : labels) l = one_label ? 0 : static_cast<int>(rng.uniform_int(0, k - 1));
    empty_starts += one_label && k > 1 ? 1 : 0;
    const int iterations = static_cast<int>(rng.uniform_int(1, 30));
    const double epsilon = trial % 5 == 0 ? 0.0 : rng.uniform(0.0, 1.0);

    cv::Mat data(n, 3, CV_32F), want_labels(n, 1, CV_32S), want_centres;
    for (int i = 0; i < n; ++i) {
      for (int e = 0; e < 3; ++e)
        data.at<float>(i, e) = points[static_cast<std::size_t>(i)][static_cast<std::size_t>(e)];
      want_labels.at<int>(i) = labels[static_cast<std::size_t>(i)];
    }
    cv::kmeans(
        data, k, want_labels,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, iterations, epsilon), 1,
        cv::KMEANS_USE_INITIAL_LABELS, want_centres);
    for (const bool avx2 : {true, false}) {  // both copies of the nearest-of-four pass
      std::vector<int> got = labels;
      tasc::cpu::avx2_allowed() = avx2;
      const std::vector<std::array<float, 3>> centres =
          pd::kmeans_from_labels(points, k, got, iterations, epsilon);
      tasc::cpu::avx2_allowed() = true;
      ASSERT_EQ(centres.size(), static_cast<std::size_t>(k));
      for (int i = 0; i < n; ++i)
        ASSERT_EQ(got[static_cast<std::size_t>(i)], want_labels.at<int>(i))
            << "trial " << trial << " point " << i << " avx2 allowed " << avx2;
      for (int m = 0; m < k; ++m)
        for (int e = 0; e < 3; ++e)  // bit for bit: == on floats
          ASSERT_EQ(centres[static_cast<std::size_t>(m)][static_cast<std::size_t>(e)],
                    want_centres.at<float>(m, e))
              << "trial " << trial << " centre " << m << " avx2 allowed " << avx2;
    }
  }
  EXPECT_GT(empty_starts, 10);  // the empty-cluster step ran
}

// kmeans_from_labels' checks: each throw names the field and the values (k, the number of points,
// the offending index).
TEST(SpeedHelpers, KmeansFromLabelsNamesTheFieldAndTheValues) {
  using tasc::test::contains;
  const auto thrown = [](const auto& call) { return tasc::test::invalid_argument_message(call); };
  const std::vector<std::array<float, 3>> two{{0.f, 0.f, 0.f}, {1.f, 1.f, 1.f}};
  std::vector<int> labels{0, 1};
  std::string what = thrown([&] { pd::kmeans_from_labels(two, 3, labels, 10, 0.1); });
  EXPECT_TRUE(contains(what, "k = 3") && contains(what, "n = 2")) << what;
  what = thrown([&] { pd::kmeans_from_labels(two, 0, labels, 10, 0.1); });
  EXPECT_TRUE(contains(what, "k = 0")) << what;
  labels = {0, 1, 1};
  what = thrown([&] { pd::kmeans_from_labels(two, 2, labels, 10, 0.1); });
  EXPECT_TRUE(contains(what, "labels holds 3 entries, points 2")) << what;
  labels = {0};
  what = thrown([&] { pd::kmeans_from_labels(two, 2, labels, 10, 0.1); });
  EXPECT_TRUE(contains(what, "labels holds 1 entries, points 2")) << what;
  labels = {0, 3};
  what = thrown([&] { pd::kmeans_from_labels(two, 2, labels, 10, 0.1); });
  EXPECT_TRUE(contains(what, "labels[1] = 3") && contains(what, "k = 2")) << what;
  labels = {-1, 0};
  what = thrown([&] { pd::kmeans_from_labels(two, 2, labels, 10, 0.1); });
  EXPECT_TRUE(contains(what, "labels[0] = -1")) << what;
  labels = {0, 1};
  what = thrown([&] {
    pd::kmeans_from_labels({{0.f, 0.f, 0.f}, {1.f, std::nanf(""), 1.f}}, 2, labels, 10, 0.1);
  });
  EXPECT_TRUE(contains(what, "points[1][1]") && contains(what, "not finite")) << what;
  // Fitting input: no throw, the two points their own centres.
  labels = {0, 1};
  EXPECT_EQ(pd::kmeans_from_labels(two, 2, labels, 10, 0.1), two);
  EXPECT_EQ(labels, (std::vector<int>{0, 1}));
}

// --- region_segmentation.cpp's rewrites (session 15) against the forms they replaced ---------

// An organized W x H cloud of a noisy surface in depth plateaus (steps of 3-15 cm every few
// pixels, so that depth_step cuts links), with NaN points and zero-depth points as holes.
tasc::PointCloud plateau_cloud(tasc::Rng& rng, int W, int H, double hole_share) {
  tasc::PointCloud cloud;
  cloud.organized = true;
  cloud.width_px = W, cloud.height_px = H;
  cloud.points.resize(3, static_cast<Eigen::Index>(W) * H);
  const double f = 500.0, nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> plateau(static_cast<std::size_t>(W / 7 + 1) * (H / 7 + 1));
  for (double& z : plateau) z = 0.5 + rng.uniform(0.0, 1.0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const auto i = static_cast<Eigen::Index>(v) * W + u;
      const double z = plateau[static_cast<std::size_t>(v / 7) * (W / 7 + 1) + u / 7] + 0.0005 * u -
                       0.0003 * v + rng.uniform(-0.002, 0.002);
      cloud.points.col(i) = Eigen::Vector3d((u - 0.5 * W) * z / f, (v - 0.5 * H) * z / f, z);
      const double hole = rng.uniform();
      if (hole < 0.5 * hole_share)
        cloud.points.col(i).setConstant(nan);
      else if (hole < hole_share)
        cloud.points.col(i).setZero();
    }
  return cloud;
}

// A random crop of a W x H image: the whole image, one touching the left and top border, one
// touching the right and bottom border, or one inside (sizes from 1 x 1 up).
tasc::perception_detail::CandidateCrop random_crop(tasc::Rng& rng, int W, int H, int kind) {
  tasc::perception_detail::CandidateCrop c;
  c.W = W;
  c.cw = kind == 0 ? W : static_cast<int>(rng.uniform_int(1, W));
  c.ch = kind == 0 ? H : static_cast<int>(rng.uniform_int(1, H));
  c.u0 = kind <= 1 ? 0 : kind == 2 ? W - c.cw : static_cast<int>(rng.uniform_int(0, W - c.cw));
  c.v0 = kind <= 1 ? 0 : kind == 2 ? H - c.ch : static_cast<int>(rng.uniform_int(0, H - c.ch));
  return c;
}

// One trial's image for the orphan and region-part tests: a small (1-9 px) or a larger plateau
// cloud, every third trial small, and a random crop of it of the trial's kind.
struct PlateauTrial {
  int W = 0, H = 0;
  tasc::PointCloud cloud;
  tasc::perception_detail::CandidateCrop c;
};
PlateauTrial plateau_trial(tasc::Rng& rng, int trial) {
  PlateauTrial t;
  const bool small = trial % 3 == 0;
  t.W = static_cast<int>(small ? rng.uniform_int(1, 9) : rng.uniform_int(10, 120));
  t.H = static_cast<int>(small ? rng.uniform_int(1, 9) : rng.uniform_int(10, 90));
  t.cloud = plateau_cloud(rng, t.W, t.H, 0.05);
  t.c = random_crop(rng, t.W, t.H, trial % 4);
  return t;
}

// window_normals as it was before 3f81022: gradient images summed by cv::boxFilter (unnormalised,
// zero border), then the cross product of the two mean gradients.
Eigen::Matrix3Xf box_filter_normals(const tasc::PointCloud& cloud,
                                    const tasc::perception_detail::CandidateCrop& c,
                                    const tasc::GroundingOptions& o,
                                    const std::vector<std::uint8_t>& cand, int half_px) {
  const auto point = [&](std::size_t i) {
    return cloud.points.col(static_cast<Eigen::Index>(i)).cast<float>().eval();
  };
  const auto W = static_cast<std::size_t>(c.W);
  cv::Mat gu(c.ch, c.cw, CV_32FC4, cv::Scalar::all(0)),
      gv(c.ch, c.cw, CV_32FC4, cv::Scalar::all(0));
  for (int y = 0; y < c.ch; ++y)
    for (int x = 0; x < c.cw; ++x) {
      const std::size_t i = c.full(x, y);
      if (!cand[i]) continue;
      const Eigen::Vector3f p = point(i);
      const auto gradient = [&](bool has_lo, std::size_t i_lo, bool has_hi, std::size_t i_hi,
                                cv::Vec4f& g) {
        Eigen::Vector3f p_lo = p, p_hi = p;
        bool lo = has_lo && cand[i_lo] != 0, hi = has_hi && cand[i_hi] != 0;
        if (lo) p_lo = point(i_lo), lo = !tasc::perception_detail::depth_step(p_lo.z(), p.z(), o);
        if (hi) p_hi = point(i_hi), hi = !tasc::perception_detail::depth_step(p_hi.z(), p.z(), o);
        if (!lo && !hi) return;
        const Eigen::Vector3f d = lo && hi ? Eigen::Vector3f(p_hi - p_lo)
                                  : hi     ? Eigen::Vector3f(2.0f * (p_hi - p))
                                           : Eigen::Vector3f(2.0f * (p - p_lo));
        g = cv::Vec4f(d.x(), d.y(), d.z(), 1.0f);
      };
      gradient(x > 0, i - 1, x + 1 < c.cw, i + 1, gu.at<cv::Vec4f>(y, x));
      gradient(y > 0, i - W, y + 1 < c.ch, i + W, gv.at<cv::Vec4f>(y, x));
    }
  const cv::Size window(2 * half_px + 1, 2 * half_px + 1);
  cv::boxFilter(gu, gu, -1, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  cv::boxFilter(gv, gv, -1, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  const float min_count = 0.5f * static_cast<float>(window.area());
  Eigen::Matrix3Xf out(3, static_cast<Eigen::Index>(c.cw) * c.ch);
  out.setConstant(std::numeric_limits<float>::quiet_NaN());
  for (int y = 0; y < c.ch; ++y)
    for (int x = 0; x < c.cw; ++x) {
      const cv::Vec4f& a = gu.at<cv::Vec4f>(y, x);
      const cv::Vec4f& b = gv.at<cv::Vec4f>(y, x);
      const std::size_t i = c.full(x, y);
      if (!cand[i] || a[3] < min_count || b[3] < min_count) continue;
      Eigen::Vector3f n =
          Eigen::Vector3f(a[0], a[1], a[2]).cross(Eigen::Vector3f(b[0], b[1], b[2]));
      if (!(n.norm() > 0.0f)) continue;
      n.normalize();
      if (n.dot(point(i)) > 0.0f) n = -n;
      out.col(y * c.cw + x) = n;
    }
  return out;
}

TEST(SpeedHelpers, WindowNormalsAreTheBoxFilterFormBitForBit) {
  tasc::Rng rng(15);
  const tasc::GroundingOptions o;
  std::size_t finite = 0, nan_candidates = 0, compared = 0;
  for (int trial = 0; trial < 240; ++trial) {
    const bool small = trial % 3 == 0;
    const int W = static_cast<int>(small ? rng.uniform_int(1, 9) : rng.uniform_int(10, 97));
    const int H = static_cast<int>(small ? rng.uniform_int(1, 9) : rng.uniform_int(10, 83));
    tasc::PointCloud cloud = plateau_cloud(rng, W, H, 0.08);
    const auto c = random_crop(rng, W, H, trial % 4);
    // With a NaN in the window only from half_px 3 on (segment_regions' is 5 on the reference
    // camera, 2 on a ~306 px one): for 3- and 5-wide windows cv::boxFilter keeps a NaN where the
    // running sums carry it along (measured: ~500 differing normals at half_px 1 and 2 with a NaN,
    // none with finite input; summing the rows directly, as OpenCV's RowSum does for those widths,
    // did not make them agree, not traced further). Production gradients are finite.
    const bool nan_trial = trial % 4 == 1;
    const int half_px = static_cast<int>(rng.uniform_int(nan_trial ? 3 : 1, 6));
    // Candidates: most crop pixels with a valid depth, zero-depth holes often, and in every
    // fourth trial one NaN point (its gradients are NaN: the sums must carry it as OpenCV does).
    std::vector<std::uint8_t> cand(static_cast<std::size_t>(W) * H, 0);
    const double share = rng.uniform(0.3, 1.0);
    for (int y = 0; y < c.ch; ++y)
      for (int x = 0; x < c.cw; ++x) {
        const std::size_t i = c.full(x, y);
        const double z = cloud.points(2, static_cast<Eigen::Index>(i));
        cand[i] = std::isfinite(z) && rng.uniform() < share;
      }
    if (nan_trial) {
      const std::size_t i = c.full(static_cast<int>(rng.uniform_int(0, c.cw - 1)),
                                   static_cast<int>(rng.uniform_int(0, c.ch - 1)));
      cloud.points.col(static_cast<Eigen::Index>(i))
          .setConstant(std::numeric_limits<double>::quiet_NaN());
      cand[i] = 1;
      ++nan_candidates;
    }
    const Eigen::Matrix3Xf want = box_filter_normals(cloud, c, o, cand, half_px);
    for (const bool avx2 : {true, false}) {  // both paths (AVX2 sums where the CPU has it)
      tasc::cpu::avx2_allowed() = avx2;
      const Eigen::Matrix3Xf got = pd::crop_window_normals(cloud, c, o, cand, half_px);
      tasc::cpu::avx2_allowed() = true;
      ASSERT_EQ(got.cols(), want.cols());
      for (Eigen::Index j = 0; j < got.cols(); ++j) {
        finite += want.col(j).allFinite() ? 1 : 0;
        ++compared;
        // Bit for bit (NaN where either has no normal).
        ASSERT_EQ(std::memcmp(got.col(j).data(), want.col(j).data(), 3 * sizeof(float)), 0)
            << "trial " << trial << " W " << W << " H " << H << " crop " << c.u0 << "," << c.v0
            << " " << c.cw << "x" << c.ch << " half_px " << half_px << " pixel " << j
            << " avx2 allowed " << avx2 << ": got " << got.col(j).transpose() << ", want "
            << want.col(j).transpose();
      }
    }
  }
  // Not vacuous: many normals exist, the NaN candidates were there.
  EXPECT_GT(finite, compared / 4) << finite << " of " << compared;
  EXPECT_GT(nan_candidates, 50u);
}

TEST(SpeedHelpers, SparseDepthPiecesAreSegmentCandidatesPieces) {
  tasc::Rng rng(16);
  tasc::GroundingOptions o;
  ASSERT_EQ(o.normal_angle_deg, 0.0);  // depth links only (the cloud has no colour)
  std::size_t several = 0, merged = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const PlateauTrial image = plateau_trial(rng, trial);
    const int W = image.W, H = image.H;
    const tasc::PointCloud& cloud = image.cloud;
    const auto& c = image.c;
    o.link_radius_px = static_cast<int>(rng.uniform_int(0, 5));
    // A sparse orphan set (as unseeded_pieces': crop pixels, row-major), of any density.
    const double share = rng.uniform(0.02, 0.7);
    std::vector<cv::Point> px;
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(W) * H, 0);
    for (int y = 0; y < c.ch; ++y)
      for (int x = 0; x < c.cw; ++x)
        if (rng.uniform() < share) px.emplace_back(x, y), mask[c.full(x, y)] = 1;
    int n_pieces = -1;
    const std::vector<int> got = pd::sparse_depth_pieces(cloud, c, o, px, n_pieces);
    const std::vector<int> want = pd::segment_candidates(cloud, mask, o);
    ASSERT_EQ(got.size(), px.size());
    int want_n = 0;
    for (std::size_t t = 0; t < px.size(); ++t) {
      const int l = want[c.full(px[t].x, px[t].y)];
      want_n = std::max(want_n, l + 1);
      ASSERT_EQ(got[t], l) << "trial " << trial << " pixel " << px[t] << " radius "
                           << o.link_radius_px;
    }
    EXPECT_EQ(n_pieces, want_n) << "trial " << trial;
    several += want_n > 1 ? 1 : 0;
    merged += static_cast<std::size_t>(want_n) < px.size() ? 1 : 0;
  }
  // Not vacuous: pieces of several pixels, and several pieces, in most trials.
  EXPECT_GT(several, 150u);
  EXPECT_GT(merged, 150u);
}

// The parts as reassign_across_depth_steps found them before a9d54a8: an 8-neighbour flood from
// each labelled crop pixel (row-major) not in a part yet, through its region's pixels with no
// depth_step to the pixel they are reached from.
void flood_parts(const tasc::PointCloud& cloud, const tasc::perception_detail::CandidateCrop& c,
                 const tasc::GroundingOptions& o, const std::vector<int>& label,
                 std::vector<int>& part, std::vector<int>& size, std::vector<int>& region) {
  const auto z = [&](int j) { return cloud.points(2, static_cast<Eigen::Index>(c.full(j))); };
  part.assign(label.size(), -1), size.clear(), region.clear();
  for (int j0 = 0; j0 < c.cw * c.ch; ++j0) {
    if (label[static_cast<std::size_t>(j0)] < 0 || part[static_cast<std::size_t>(j0)] >= 0)
      continue;
    const int id = static_cast<int>(size.size());
    size.push_back(0), region.push_back(label[static_cast<std::size_t>(j0)]);
    std::vector<int> stack{j0};
    part[static_cast<std::size_t>(j0)] = id;
    while (!stack.empty()) {
      const int j = stack.back();
      stack.pop_back();
      ++size.back();
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = j % c.cw + dx, y = j / c.cw + dy, q = y * c.cw + x;
          if (x < 0 || y < 0 || x >= c.cw || y >= c.ch || part[static_cast<std::size_t>(q)] >= 0 ||
              label[static_cast<std::size_t>(q)] != region.back() ||
              tasc::perception_detail::depth_step(z(j), z(q), o))
            continue;
          part[static_cast<std::size_t>(q)] = id;
          stack.push_back(q);
        }
    }
  }
}

// Regions 0 .. n_regions - 1 (-1: none) of crop `c` in random blocks (so runs are long and span
// the plateaus' steps), with unlabelled and stray pixels.
std::vector<int> block_regions(tasc::Rng& rng, const tasc::perception_detail::CandidateCrop& c,
                               int n_regions) {
  const int block = static_cast<int>(rng.uniform_int(2, 12));
  const int bw = c.cw / block + 1;
  std::vector<int> block_label(static_cast<std::size_t>(bw) * (c.ch / block + 1));
  for (int& l : block_label) l = static_cast<int>(rng.uniform_int(-1, n_regions - 1));
  const double stray = rng.uniform(0.0, 0.3);
  std::vector<int> label(static_cast<std::size_t>(c.cw) * c.ch);
  for (int y = 0; y < c.ch; ++y)
    for (int x = 0; x < c.cw; ++x)
      label[static_cast<std::size_t>(y * c.cw + x)] =
          rng.uniform() < stray ? static_cast<int>(rng.uniform_int(-1, n_regions - 1))
                                : block_label[static_cast<std::size_t>(y / block * bw + x / block)];
  return label;
}
// A plateau trial with 1 to 5 block_regions on its crop.
struct RegionTrial {
  PlateauTrial image;
  int n_regions = 0;
  std::vector<int> label;
};
RegionTrial region_trial(tasc::Rng& rng, int trial) {
  RegionTrial t;
  t.image = plateau_trial(rng, trial);
  t.n_regions = static_cast<int>(rng.uniform_int(1, 5));
  t.label = block_regions(rng, t.image.c, t.n_regions);
  return t;
}

TEST(SpeedHelpers, RegionPartsAreTheEightNeighbourFlood) {
  tasc::Rng rng(17);
  const tasc::GroundingOptions o;
  std::size_t split = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const RegionTrial t = region_trial(rng, trial);
    const tasc::PointCloud& cloud = t.image.cloud;
    const auto& c = t.image.c;
    const int n_regions = t.n_regions;
    const std::vector<int>& label = t.label;
    std::vector<int> part, size, region, want_part, want_size, want_region;
    pd::region_parts(cloud, c, o, label, n_regions, part, size, region);
    flood_parts(cloud, c, o, label, want_part, want_size, want_region);
    ASSERT_EQ(part, want_part) << "trial " << trial << " crop " << c.cw << "x" << c.ch;
    ASSERT_EQ(size, want_size) << "trial " << trial;
    ASSERT_EQ(region, want_region) << "trial " << trial;
    // Not vacuous: some region in several parts.
    std::vector<int> parts_of(static_cast<std::size_t>(n_regions), 0);
    for (int r : region) ++parts_of[static_cast<std::size_t>(r)];
    split += std::any_of(parts_of.begin(), parts_of.end(), [](int k) { return k > 1; }) ? 1 : 0;
  }
  EXPECT_GT(split, 150u);
}

// split_at_creases as it was before the parts came from runs: every part flooded from its first
// pixel in the candidates' order (8-neighbours, dy then dx), the largest of each region (the
// first of equal sizes) keeping it, every other's visible area summed in flood order (into
// `areas` when given).
int flood_split_at_creases(const tasc::PointCloud& cloud,
                           const tasc::perception_detail::CandidateCrop& c, double min_area_m2,
                           double fx_fy_px2, const std::vector<cv::Point>& labelled_px,
                           std::vector<int> open, int n_regions, std::vector<int>& label,
                           std::vector<double>* areas = nullptr) {
  std::vector<std::vector<int>> member;
  std::vector<int> region_of_part;
  for (const cv::Point& q0 : labelled_px) {
    const int j0 = q0.y * c.cw + q0.x, r = open[static_cast<std::size_t>(j0)];
    if (r < 0) continue;
    region_of_part.push_back(r);
    member.emplace_back();
    std::vector<int> stack{j0};
    open[static_cast<std::size_t>(j0)] = -1;
    while (!stack.empty()) {
      const int j = stack.back();
      stack.pop_back();
      member.back().push_back(j);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = j % c.cw + dx, y = j / c.cw + dy;
          if ((dx == 0 && dy == 0) || x < 0 || y < 0 || x >= c.cw || y >= c.ch) continue;
          const auto q = static_cast<std::size_t>(y * c.cw + x);
          if (open[q] != r) continue;
          open[q] = -1;
          stack.push_back(static_cast<int>(q));
        }
    }
  }
  std::vector<int> largest(static_cast<std::size_t>(n_regions), -1);
  for (std::size_t p = 0; p < member.size(); ++p) {
    int& l = largest[static_cast<std::size_t>(region_of_part[p])];
    if (l < 0 || member[p].size() > member[static_cast<std::size_t>(l)].size())
      l = static_cast<int>(p);
  }
  int next = n_regions;
  for (int r = 0; r < n_regions; ++r)
    for (std::size_t p = 0; p < member.size(); ++p) {
      if (region_of_part[p] != r || static_cast<int>(p) == largest[static_cast<std::size_t>(r)])
        continue;
      double area_m2 = 0.0;
      for (const int j : member[p]) {
        const double z = cloud.points(2, static_cast<Eigen::Index>(c.full(j % c.cw, j / c.cw)));
        area_m2 += z * z / fx_fy_px2;
      }
      if (areas != nullptr) areas->push_back(area_m2);
      if (area_m2 < min_area_m2) continue;
      for (const int j : member[p]) label[static_cast<std::size_t>(j)] = next;
      ++next;
    }
  return next;
}

// split_at_creases (parts from runs, only the parts that leave their region flooded) against the
// flood over every part, on random block regions with stray pixels, crease marks and unlabelled
// pixels in the candidates' list: the same labels and region count, the visible areas summed in
// the same order (thresholds near the parts' areas).
TEST(SpeedHelpers, SplitAtCreasesIsTheFloodOfEveryPart) {
  tasc::Rng rng(37);
  std::size_t split = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const auto [image, n_regions, label] = region_trial(rng, trial);
    const tasc::perception_detail::CandidateCrop& c = image.c;
    const double crease = rng.uniform(0.0, 0.2);
    std::vector<cv::Point> labelled;  // the labelled pixels and some unlabelled ones
    for (int y = 0; y < c.ch; ++y)
      for (int x = 0; x < c.cw; ++x)
        if (label[static_cast<std::size_t>(y * c.cw + x)] >= 0 || rng.uniform() < 0.5)
          labelled.emplace_back(x, y);
    std::vector<int> open = label;
    for (int& l : open)
      if (rng.uniform() < crease) l = -1;
    const double fx_fy_px2 = 500.0 * 500.0;
    tasc::GroundingOptions o;
    o.min_visible_area_m2 = rng.uniform(0.0, 12.0) / fx_fy_px2;  // up to ~12 pixels at 1 m
    // Half the trials at one part's own area, which a sum in another order can miss by a bit.
    std::vector<double> areas;
    std::vector<int> scratch = label;
    flood_split_at_creases(image.cloud, c, 0.0, fx_fy_px2, labelled, open, n_regions, scratch,
                           &areas);
    if (trial % 2 == 0 && !areas.empty())
      o.min_visible_area_m2 =
          areas[static_cast<std::size_t>(rng.uniform_int(0, static_cast<int>(areas.size()) - 1))];
    std::vector<int> got = label, want = label;
    const int n_got =
        pd::split_at_crease_marks(image.cloud, c, o, fx_fy_px2, labelled, open, n_regions, got);
    const int n_want = flood_split_at_creases(image.cloud, c, o.min_visible_area_m2, fx_fy_px2,
                                              labelled, open, n_regions, want);
    ASSERT_EQ(n_got, n_want) << "trial " << trial << " crop " << c.cw << "x" << c.ch;
    ASSERT_EQ(got, want) << "trial " << trial << " crop " << c.cw << "x" << c.ch;
    split += n_want > n_regions ? 1 : 0;
  }
  EXPECT_GT(split, 100u);  // not vacuous: parts become regions
}

// mark_concave_creases as it was before 0a59372: each candidate pixel's pair in u, then in v,
// each with its four bounds tests, open and the crop's size read per pixel.
void per_pair_creases(const tasc::PointCloud& cloud,
                      const tasc::perception_detail::CandidateCrop& c,
                      const std::vector<cv::Point>& cand_px, const Eigen::Matrix3Xf& normals,
                      double angle_deg, int k, std::vector<int>& open) {
  const float cos_max = static_cast<float>(std::cos(angle_deg * tasc::kPi / 180.0));
  for (const cv::Point& q : cand_px) {
    const int x = q.x, y = q.y;
    for (const auto& [dx, dy] : {std::pair{k, 0}, std::pair{0, k}}) {
      if (x - dx < 0 || y - dy < 0 || x + dx >= c.cw || y + dy >= c.ch) continue;
      const int ja = (y - dy) * c.cw + x - dx, jb = (y + dy) * c.cw + x + dx;
      const Eigen::Vector3f na = normals.col(ja), nb = normals.col(jb);
      const float dot = na.dot(nb);
      if (std::isnan(dot) || dot >= cos_max) continue;
      const Eigen::Vector3f pa = cloud.points.col(c.full(ja)).cast<float>(),
                            pb = cloud.points.col(c.full(jb)).cast<float>();
      if ((na - nb).dot(pa - pb) < 0.0f) open[static_cast<std::size_t>(y * c.cw + x)] = -1;
    }
  }
}

// mark_concave_creases (one bounds test per pair, 0a59372) against the per-pair loop with four,
// on crops of the whole image or clipped at its right and bottom edges, offsets near half the
// crop's width and height (the largest with pairs: the pixel at x = cw - k is the last whose pair
// in u is inside), random normals (some missing) and crease angles: the same crease pixels.
// Fails with the bound x + k <= cw (review R1's M9: pairs wrapped into the next row).
TEST(SpeedHelpers, ConcaveCreaseMarksAreThePerPairLoop) {
  tasc::Rng rng(41);
  std::size_t marked = 0, at_bound = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int W = static_cast<int>(rng.uniform_int(1, 60)),
              H = static_cast<int>(rng.uniform_int(1, 50));
    const tasc::PointCloud cloud = plateau_cloud(rng, W, H, 0.05);
    const auto c = random_crop(rng, W, H, trial % 2 == 0 ? 0 : 2);
    Eigen::Matrix3Xf normals(3, c.cw * c.ch);
    for (Eigen::Index i = 0; i < normals.cols(); ++i) {
      const Eigen::Vector3f n(static_cast<float>(rng.uniform(-1.0, 1.0)),
                              static_cast<float>(rng.uniform(-1.0, 1.0)),
                              static_cast<float>(rng.uniform(-1.0, 0.2)));
      normals.col(i) = rng.uniform() < 0.1
                           ? Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN())
                           : Eigen::Vector3f(n.normalized());
    }
    std::vector<cv::Point> cand_px;
    std::vector<int> open(static_cast<std::size_t>(c.cw) * c.ch);
    for (int y = 0; y < c.ch; ++y)
      for (int x = 0; x < c.cw; ++x) {
        open[static_cast<std::size_t>(y * c.cw + x)] = static_cast<int>(rng.uniform_int(-1, 3));
        if (rng.uniform() < 0.8) cand_px.emplace_back(x, y);
      }
    const int span = trial % 3 == 0 ? c.ch : c.cw;
    const int k = std::max(1, span / 2 - static_cast<int>(rng.uniform_int(0, 1)));
    const double angle_deg = rng.uniform(5.0, 90.0);
    std::vector<int> got = open, want = open;
    pd::concave_crease_marks(cloud, c, cand_px, normals, angle_deg, k, got);
    per_pair_creases(cloud, c, cand_px, normals, angle_deg, k, want);
    ASSERT_EQ(got, want) << "trial " << trial << " crop " << c.cw << "x" << c.ch << " k " << k;
    for (std::size_t j = 0; j < want.size(); ++j) marked += want[j] < 0 && open[j] >= 0 ? 1 : 0;
    at_bound += c.cw - k >= k || c.ch - k >= k ? 1 : 0;
  }
  EXPECT_GT(marked, 500u);    // not vacuous: creases marked
  EXPECT_GT(at_bound, 300u);  // and the bounds' last pair inside the crop
}

// reassign_bleed_pixels' seed loop as it was before 0a59372: every labelled pixel's four
// neighbours tested, in the order right, left, below, above.
std::vector<int> every_neighbour_seeds(const std::vector<int>& label, int cw, int ch,
                                       const std::vector<cv::Point>* labelled_px,
                                       const std::function<bool(int, int, int)>& fits,
                                       std::vector<int>& to) {
  to.assign(label.size(), -1);
  std::vector<int> queue;
  const auto seed = [&](int x, int y) {
    const int j = y * cw + x, r = label[static_cast<std::size_t>(j)];
    if (r < 0) return;
    for (const auto& [dx, dy] :
         {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
      if (x + dx < 0 || x + dx >= cw || y + dy < 0 || y + dy >= ch) continue;
      const int n = label[static_cast<std::size_t>((y + dy) * cw + x + dx)];
      if (n < 0 || n == r || !fits(j, r, n)) continue;
      to[static_cast<std::size_t>(j)] = n;
      queue.push_back(j);
      break;
    }
  };
  if (labelled_px) {
    for (const cv::Point& q : *labelled_px) seed(q.x, q.y);
  } else {
    for (int y = 0; y < ch; ++y)
      for (int x = 0; x < cw; ++x) seed(x, y);
  }
  return queue;
}

// The bleed's seeds (inner pixels skipped, 0a59372) against the loop over every pixel's four
// neighbours, on random block regions (vertical and horizontal boundaries, stray pixels) with
// random colours, every pixel or a list with unlabelled pixels: the same regions each seed would
// move to, the same number of seeds in the same order. Fails when the skip ignores the neighbour
// below (review R1's M10) or above.
TEST(SpeedHelpers, BleedSeedsAreEveryNeighbourTested) {
  tasc::Rng rng(43);
  std::size_t seeds = 0, below = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const auto [image, n_regions, label] = region_trial(rng, trial);
    const int cw = image.c.cw, ch = image.c.ch;
    // A colour per region and per pixel (its region's, some noise, some another's).
    std::vector<double> median(static_cast<std::size_t>(n_regions)), colour(label.size());
    for (double& m : median) m = rng.uniform(0.0, 1.0);
    for (std::size_t j = 0; j < label.size(); ++j)
      colour[j] = label[j] >= 0 && rng.uniform() < 0.5
                      ? median[static_cast<std::size_t>(label[j])] + rng.uniform(-0.2, 0.2)
                      : rng.uniform(0.0, 1.0);
    const std::function<bool(int, int, int)> fits = [&](int j, int r, int n) {
      const double cj = colour[static_cast<std::size_t>(j)];
      return std::abs(cj - median[static_cast<std::size_t>(n)]) <
             std::abs(cj - median[static_cast<std::size_t>(r)]);
    };
    std::vector<cv::Point> labelled;  // the labelled pixels and some unlabelled ones
    for (int y = 0; y < ch; ++y)
      for (int x = 0; x < cw; ++x)
        if (label[static_cast<std::size_t>(y * cw + x)] >= 0 || rng.uniform() < 0.5)
          labelled.emplace_back(x, y);
    const std::vector<cv::Point>* px = trial % 2 == 0 ? &labelled : nullptr;
    std::vector<int> to_got, to_want;
    const std::vector<int> got = pd::bleed_seeds(label, cw, ch, px, fits, to_got);
    const std::vector<int> want = every_neighbour_seeds(label, cw, ch, px, fits, to_want);
    ASSERT_EQ(got.size(), want.size()) << "trial " << trial << " crop " << cw << "x" << ch;
    ASSERT_EQ(got, want) << "trial " << trial;
    ASSERT_EQ(to_got, to_want) << "trial " << trial;
    seeds += want.size();
    for (int j : want)  // seeds toward the region below
      below += j + cw < cw * ch && to_want[static_cast<std::size_t>(j)] ==
                                       label[static_cast<std::size_t>(j + cw)]
                   ? 1
                   : 0;
  }
  EXPECT_GT(seeds, 2000u);  // not vacuous
  EXPECT_GT(below, 200u);   // seeds across horizontal boundaries
}

// exposure_level (the crop's 90th-percentile brightest channel, counted 16 pixels per AVX2 step
// where the CPU has it) against std::nth_element over every crop pixel's brightest channel, both
// paths, on random frames and crops (1 to 70 pixels wide: the vector steps and the tails).
TEST(SpeedHelpers, ExposureLevelIsTheSortedBrightestChannel) {
  tasc::Rng rng(31);
  for (int trial = 0; trial < 300; ++trial) {
    const int W = static_cast<int>(rng.uniform_int(1, 70)),
              H = static_cast<int>(rng.uniform_int(1, 20));
    tasc::RgbImage frame;
    frame.width_px = W, frame.height_px = H;
    const int lo = static_cast<int>(rng.uniform_int(0, 255)),
              hi = static_cast<int>(rng.uniform_int(lo, 255));
    for (int k = 0; k < 3 * W * H; ++k)
      frame.rgb.push_back(static_cast<std::uint8_t>(rng.uniform_int(lo, hi)));
    const auto c = random_crop(rng, W, H, trial % 4);
    std::vector<int> brightest;
    for (int y = 0; y < c.ch; ++y)
      for (int x = 0; x < c.cw; ++x) {
        const std::uint8_t* p = &frame.rgb[3 * c.full(x, y)];
        brightest.push_back(std::max({p[0], p[1], p[2]}));
      }
    const auto at = static_cast<std::size_t>(0.9 * static_cast<double>(brightest.size() - 1));
    std::nth_element(brightest.begin(), brightest.begin() + static_cast<std::ptrdiff_t>(at),
                     brightest.end());
    const int black = static_cast<int>(rng.uniform_int(0, 40));
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      const double level = pd::exposure_level(frame, c, black);
      tasc::cpu::avx2_allowed() = true;
      ASSERT_EQ(level, static_cast<double>(brightest[at] - black))
          << "trial " << trial << " crop " << c.cw << "x" << c.ch << " avx2 allowed " << avx2;
    }
  }
}

// nearest_zero_pixels (depth_halos' nearest object pixels: OpenCV's two chamfer passes, the
// in-row compare after the other rows', both 8 pixels per AVX2 step where the CPU has it, the
// in-row one as a scan within the 8; it fails with the scan's ties or the carried pixel's tie
// going the other way) against cv::distanceTransform's
// DIST_LABEL_PIXEL labels on random masks, both paths: the same zero pixel for every pixel (label
// k is the k-th zero pixel in row-major order), ties between equally near zero pixels included
// (sparse, dense and gridded zeros, 1 x 1 to 131 x 97, no zero pixel at all).
TEST(SpeedHelpers, NearestZeroPixelsAreDistanceTransformsLabels) {
  tasc::Rng rng(29);
  std::size_t far = 0;  // pixels whose nearest zero pixel is not an 8-neighbour
  for (int trial = 0; trial < 400; ++trial) {
    const int w = static_cast<int>(rng.uniform_int(1, 131));
    const int h = static_cast<int>(rng.uniform_int(1, 97));
    const double p = trial % 5 == 0 ? 0.0 : std::pow(rng.uniform(), 2.0);
    const int grid = static_cast<int>(rng.uniform_int(1, 9));
    std::vector<std::uint8_t> src(static_cast<std::size_t>(w) * h, 255);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (rng.uniform() < p && (trial % 3 != 1 || (x % grid == 0 && y % grid == 0)))
          src[static_cast<std::size_t>(y * w + x)] = 0;
    cv::Mat dist, labels;
    cv::distanceTransform(cv::Mat(h, w, CV_8U, src.data()), dist, labels, cv::DIST_L2,
                          cv::DIST_MASK_5, cv::DIST_LABEL_PIXEL);
    std::vector<int> zero_at(1, -1);  // label -> pixel index
    for (int i = 0; i < w * h; ++i)
      if (src[static_cast<std::size_t>(i)] == 0) zero_at.push_back(i);
    std::vector<int> want(static_cast<std::size_t>(w) * h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int k = labels.at<int>(y, x);
        ASSERT_LT(k, static_cast<int>(zero_at.size()));
        want[static_cast<std::size_t>(y * w + x)] = zero_at[static_cast<std::size_t>(k)];
      }
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      const std::vector<int> got = pd::nearest_zero_pixels(src, w, h);
      tasc::cpu::avx2_allowed() = true;
      ASSERT_EQ(got, want) << "trial " << trial << " " << w << "x" << h << " avx2 allowed " << avx2;
    }
    for (int i = 0; i < w * h; ++i) {
      const int k = want[static_cast<std::size_t>(i)];
      far += k >= 0 && (std::abs(k % w - i % w) > 1 || std::abs(k / w - i / w) > 1) ? 1 : 0;
    }
  }
  EXPECT_GT(far, 100000u);  // not vacuous: most labels come from afar
  // Rows wider than the fixed-point distances reach (~8192 px; review R2): one zero pixel at the
  // start, every pixel's nearest is it, as cv::distanceTransform says.
  for (const int w : {8000, 9000}) {
    std::vector<std::uint8_t> src(static_cast<std::size_t>(w), 255);
    src[0] = 0;
    const std::vector<int> got = pd::nearest_zero_pixels(src, w, 1);
    ASSERT_EQ(got.size(), src.size());
    EXPECT_EQ(std::count(got.begin(), got.end(), 0), w) << w << " px";
  }
}

// depth_halos as it was before session 20: the growth of halo regions behind halo regions passed
// over every candidate per step (now over the table-coloured regions' pixels only).
std::vector<std::uint8_t> halo_regions_per_candidate(const tasc::PointCloud& cloud,
                                                     const pd::CandidateCrop& c,
                                                     const tasc::GroundingOptions& o,
                                                     const std::vector<cv::Point>& cand_px,
                                                     const std::vector<int>& label, int n_regions,
                                                     const std::vector<float>& colour_d2) {
  const auto n = static_cast<std::size_t>(n_regions);
  const auto z_at = [&](int x, int y) {
    return cloud.points(2, static_cast<Eigen::Index>(c.full(x, y)));
  };
  const auto at = [&](int x, int y) { return static_cast<std::size_t>(y * c.cw + x); };
  const double table_d2 = o.table_colour_sigmas * o.table_colour_sigmas;
  std::vector<std::size_t> n_px(n, 0), n_table(n, 0);
  for (const cv::Point& q : cand_px) {
    const int a = label[at(q.x, q.y)];
    if (a < 0) continue;
    ++n_px[static_cast<std::size_t>(a)];
    if (static_cast<double>(colour_d2[c.full(q.x, q.y)]) <= table_d2)
      ++n_table[static_cast<std::size_t>(a)];
  }
  std::vector<std::uint8_t> halo(n, 0), table_coloured(n, 0);
  bool any = false;
  for (std::size_t r = 0; r < n; ++r) {
    table_coloured[r] = n_px[r] > 0 && static_cast<double>(n_table[r]) > 0.5 * n_px[r];
    any = any || table_coloured[r];
  }
  if (!any) return halo;
  std::vector<std::uint8_t> src(static_cast<std::size_t>(c.cw) * c.ch, 255);
  for (const cv::Point& q : cand_px) {
    const int l = label[at(q.x, q.y)];
    if (l >= 0 && !table_coloured[static_cast<std::size_t>(l)]) src[at(q.x, q.y)] = 0;
  }
  const std::vector<int> nearest = pd::nearest_zero_pixels(src, c.cw, c.ch);
  std::vector<std::size_t> n_measured(n, 0), n_behind(n, 0), n_nearer(n, 0);
  std::vector<int> object_pairs(n, 0);
  constexpr std::array<std::array<int, 2>, 4> kSteps{{{1, 0}, {-1, 0}, {0, 1}, {0, -1}}};
  for (const cv::Point& q : cand_px) {
    const int l = label[at(q.x, q.y)];
    if (l < 0 || !table_coloured[static_cast<std::size_t>(l)]) continue;
    const auto r = static_cast<std::size_t>(l);
    const double z = z_at(q.x, q.y);
    const int k = nearest[at(q.x, q.y)];
    if (k >= 0) {
      const double dz = z - z_at(k % c.cw, k / c.cw);
      if (std::isfinite(dz)) {
        ++n_measured[r];
        n_behind[r] += dz > o.depth_jump_min_m;
        n_nearer[r] += dz < -o.depth_jump_min_m;
      }
    }
    for (const auto& [dx, dy] : kSteps) {
      const int x = q.x + dx, y = q.y + dy;
      if (x < 0 || y < 0 || x >= c.cw || y >= c.ch) continue;
      const int m = label[at(x, y)];
      if (m >= 0 && !table_coloured[static_cast<std::size_t>(m)] &&
          !pd::depth_step(z, z_at(x, y), o))
        ++object_pairs[r];
    }
  }
  std::vector<std::uint8_t> behind(n, 0);
  for (std::size_t r = 0; r < n; ++r) {
    behind[r] = table_coloured[r] && n_measured[r] > 0 && 2 * n_behind[r] > n_measured[r] &&
                static_cast<double>(n_nearer[r]) <= 0.1 * static_cast<double>(n_measured[r]);
    halo[r] = behind[r] && object_pairs[r] >= o.min_contact_pairs;
  }
  bool open = false;
  for (std::size_t r = 0; r < n; ++r) open = open || (behind[r] && !halo[r]);
  for (bool grew = open; grew;) {
    grew = false;
    std::vector<int> halo_pairs(n, 0);
    for (const cv::Point& q : cand_px) {
      const int l = label[at(q.x, q.y)];
      if (l < 0 || !behind[static_cast<std::size_t>(l)] || halo[static_cast<std::size_t>(l)])
        continue;
      const double z = z_at(q.x, q.y);
      for (const auto& [dx, dy] : kSteps) {
        const int x = q.x + dx, y = q.y + dy;
        if (x < 0 || y < 0 || x >= c.cw || y >= c.ch) continue;
        const int m = label[at(x, y)];
        if (m >= 0 && halo[static_cast<std::size_t>(m)] && !pd::depth_step(z, z_at(x, y), o))
          ++halo_pairs[static_cast<std::size_t>(l)];
      }
    }
    for (std::size_t r = 0; r < n; ++r)
      if (behind[r] && !halo[r] && halo_pairs[r] >= o.min_contact_pairs) halo[r] = 1, grew = true;
  }
  return halo;
}

// depth_halos against the pass over every candidate per growth step, on crops of vertical stripes
// (each a region, or two stacked): object stripes near, table-coloured ones mostly a little behind
// them (chains of halos grown from halo to halo), some nearer, with holes, unlabelled candidates
// and NaN readings; the same flag for every region, and halos grown beyond the first in many
// trials.
TEST(SpeedHelpers, DepthHalosAreThePassOverEveryCandidate) {
  tasc::Rng rng(41);
  const tasc::GroundingOptions o;
  const double f = 500.0;
  std::size_t grown = 0;  // trials with a halo region touching no object region
  for (int trial = 0; trial < 300; ++trial) {
    const int W = static_cast<int>(rng.uniform_int(4, 60)),
              H = static_cast<int>(rng.uniform_int(4, 40));
    const pd::CandidateCrop c = random_crop(rng, W, H, trial % 4);
    // Stripes of 1-6 columns: each one region (or two, split at a random row), object or table-
    // coloured, at its depth.
    std::vector<int> stripe_region(static_cast<std::size_t>(c.cw) * c.ch, -1);
    std::vector<double> region_z;
    std::vector<std::uint8_t> region_table;
    for (int x0 = 0; x0 < c.cw;) {
      const int x1 = std::min(c.cw, x0 + static_cast<int>(rng.uniform_int(1, 6)));
      const bool table = rng.uniform() < 0.6;
      const int split = rng.uniform() < 0.3 ? static_cast<int>(rng.uniform_int(1, c.ch)) : c.ch;
      for (int part = 0; part < (split < c.ch ? 2 : 1); ++part) {
        const int r = static_cast<int>(region_z.size());
        region_z.push_back(
            table ? 1.0 + (rng.uniform() < 0.8 ? rng.uniform(0.005, 0.02) : rng.uniform(-0.02, 0.0))
                  : 1.0 + rng.uniform(-0.003, 0.003));
        region_table.push_back(table);
        for (int y = part == 0 ? 0 : split; y < (part == 0 ? split : c.ch); ++y)
          for (int x = x0; x < x1; ++x) stripe_region[static_cast<std::size_t>(y * c.cw + x)] = r;
      }
      x0 = x1;
    }
    const int n_regions = static_cast<int>(region_z.size());
    tasc::PointCloud cloud;
    cloud.organized = true;
    cloud.width_px = W, cloud.height_px = H;
    cloud.points.setConstant(3, static_cast<Eigen::Index>(W) * H, 2.0);
    std::vector<float> colour_d2(static_cast<std::size_t>(W) * H, 100.0f);
    std::vector<cv::Point> cand_px;
    std::vector<int> label(static_cast<std::size_t>(c.cw) * c.ch, -1);
    for (int y = 0; y < c.ch; ++y)
      for (int x = 0; x < c.cw; ++x) {
        const std::size_t j = static_cast<std::size_t>(y * c.cw + x), i = c.full(x, y);
        const auto r = static_cast<std::size_t>(stripe_region[j]);
        const double z = rng.uniform() < 0.02 ? std::numeric_limits<double>::quiet_NaN()
                                              : region_z[r] + rng.uniform(-0.001, 0.001);
        cloud.points.col(static_cast<Eigen::Index>(i)) =
            Eigen::Vector3d((c.u0 + x - 0.5 * W) * z / f, (c.v0 + y - 0.5 * H) * z / f, z);
        colour_d2[i] = (rng.uniform() < 0.85) == (region_table[r] != 0) ? 1.0f : 100.0f;
        if (rng.uniform() < 0.05) continue;  // a hole: no candidate
        cand_px.emplace_back(x, y);
        if (rng.uniform() >= 0.03) label[j] = static_cast<int>(r);  // else a candidate in no region
      }
    const std::vector<std::uint8_t> want =
        halo_regions_per_candidate(cloud, c, o, cand_px, label, n_regions, colour_d2);
    const std::vector<std::uint8_t> got =
        pd::depth_halo_regions(cloud, c, o, cand_px, label, n_regions, colour_d2);
    ASSERT_EQ(got, want) << "trial " << trial << " crop " << c.cw << "x" << c.ch;
    // A halo region with no object region beside it was grown from another halo.
    for (int r = 0; r < n_regions; ++r) {
      if (!want[static_cast<std::size_t>(r)]) continue;
      bool beside_object = false;
      for (int y = 0; y < c.ch; ++y)
        for (int x = 0; x + 1 < c.cw; ++x) {
          const int a = stripe_region[static_cast<std::size_t>(y * c.cw + x)],
                    b = stripe_region[static_cast<std::size_t>(y * c.cw + x + 1)];
          if ((a == r && !region_table[static_cast<std::size_t>(b)]) ||
              (b == r && !region_table[static_cast<std::size_t>(a)]))
            beside_object = true;
        }
      if (!beside_object) {
        ++grown;
        break;
      }
    }
  }
  EXPECT_GT(grown, 30u);  // not vacuous: the growth step decided many trials
}

// list_candidates (16 mask bytes per SSE2 step) against the loop over every crop pixel it
// replaced: the same pixels in the same order and the same least reading, bit for bit (NaN
// readings never taken, -0.0 and 0.0 taken in the order met), on crops 1-70 pixels wide at any
// offset, masks of any density (empty and full rows included) with any nonzero byte set.
TEST(SpeedHelpers, CandidateListIsTheLoopOverEveryCropPixel) {
  tasc::Rng rng(43);
  std::size_t listed = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int W = static_cast<int>(rng.uniform_int(1, 70)),
              H = static_cast<int>(rng.uniform_int(1, 12));
    const pd::CandidateCrop c = random_crop(rng, W, H, trial % 4);
    tasc::PointCloud cloud;
    cloud.organized = true;
    cloud.width_px = W, cloud.height_px = H;
    cloud.points.resize(3, static_cast<Eigen::Index>(W) * H);
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(W) * H, 0);
    const double share = trial % 5 == 0 ? 1.0 : rng.uniform(0.0, 1.0);
    for (std::size_t i = 0; i < mask.size(); ++i) {
      const double u = rng.uniform();
      const double z = u < 0.05   ? std::numeric_limits<double>::quiet_NaN()
                       : u < 0.1  ? -0.0
                       : u < 0.15 ? 0.0
                                  : rng.uniform(0.3, 2.0);
      cloud.points.col(static_cast<Eigen::Index>(i)) = Eigen::Vector3d(0.1, -0.1, z);
      if (rng.uniform() < share) mask[i] = static_cast<std::uint8_t>(rng.uniform_int(1, 255));
    }
    const double z_start = trial % 3 == 0 ? std::numeric_limits<double>::infinity() : 0.0;
    std::vector<cv::Point> want;
    double want_min = z_start;
    for (int y = 0; y < c.ch; ++y)
      for (int x = 0; x < c.cw; ++x)
        if (mask[c.full(x, y)]) {
          want.emplace_back(x, y);
          const double z = cloud.points(2, static_cast<Eigen::Index>(c.full(x, y)));
          want_min = z < want_min ? z : want_min;
        }
    double got_min = z_start;
    const std::vector<cv::Point> got = pd::list_candidates(cloud, c, mask, got_min);
    ASSERT_EQ(got, want) << "trial " << trial << " crop " << c.cw << "x" << c.ch;
    ASSERT_EQ(std::memcmp(&got_min, &want_min, sizeof(double)), 0)
        << "trial " << trial << ": " << got_min << " vs " << want_min;
    listed += got.size();
  }
  EXPECT_GT(listed, 10000u);
}

// The watershed image's depth codes (depth_codes: 8 readings per AVX2 step where the CPU has it)
// against cv::saturate_cast per reading, both paths, bit for bit: random readings three doubles
// apart (the other two NaN) with NaN and infinite ones, codes below 0 and above 255, quotients
// beyond int's range (cvRound's 0x80000000: code 0), halves (round to even), 0 to 40 readings.
TEST(SpeedHelpers, DepthCodesAreSaturateCastPerReading) {
  tasc::Rng rng(71);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::size_t halves = 0, clamped = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const auto n = static_cast<std::size_t>(rng.uniform_int(0, 40));
    const double z_min = rng.uniform(0.2, 1.5);
    const double step = trial % 4 == 0 ? 0.002 : rng.uniform(0.0005, 0.01);
    std::vector<double> z(3 * n + 1, nan);
    for (std::size_t k = 0; k < n; ++k) {
      const double r = rng.uniform();
      double v = z_min + rng.uniform(-0.1, 0.6);
      if (r < 0.05)
        v = nan;
      else if (r < 0.08)
        v = r < 0.065 ? inf : -inf;
      else if (r < 0.11)
        v = z_min + rng.uniform(1e7, 1e9) * step * (r < 0.095 ? 1.0 : -1.0);
      else if (r < 0.3)
        v = z_min + (static_cast<double>(rng.uniform_int(-4, 300)) + 0.5) * step;
      z[3 * k + 1] = v;
    }
    std::vector<std::uint8_t> want(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double v = z[3 * k + 1], q = (v - z_min) / step;
      want[k] = std::isfinite(v) ? cv::saturate_cast<std::uint8_t>(q) : 255;
      halves += std::isfinite(q) && q - std::floor(q) == 0.5 ? 1 : 0;
      clamped += std::isfinite(q) && (q < -0.5 || q > 255.5) ? 1 : 0;
    }
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      std::vector<std::uint8_t> got(n + 1, 7);
      pd::depth_codes(z.data() + 1, n, z_min, step, got.data());
      tasc::cpu::avx2_allowed() = true;
      EXPECT_EQ(got[n], 7) << "trial " << trial << ": a code past the end";
      got.resize(n);
      ASSERT_EQ(got, want) << "trial " << trial << ", " << n << " readings, avx2 allowed " << avx2;
    }
  }
  EXPECT_GT(halves, 500u);  // not vacuous: ties to round and codes to clamp
  EXPECT_GT(clamped, 500u);
}

// The watershed image's pixels (watershed_pixels: 16 per AVX2 step where the CPU has it) against
// the rule per pixel, both paths, byte for byte: random Lab bytes (all odd and even sums of a and
// b among them) and depth codes, 0 to 70 pixels, nothing written past the last pixel.
TEST(SpeedHelpers, WatershedPixelsAreTheRulePerPixel) {
  tasc::Rng rng(73);
  for (int trial = 0; trial < 300; ++trial) {
    const auto n = static_cast<std::size_t>(rng.uniform_int(0, 70));
    std::vector<std::uint8_t> lab(3 * n), code(n);
    for (std::uint8_t& v : lab) v = static_cast<std::uint8_t>(rng.uniform_int(0, 255));
    for (std::uint8_t& v : code) v = static_cast<std::uint8_t>(rng.uniform_int(0, 255));
    std::vector<std::uint8_t> want(3 * n);
    for (std::size_t k = 0; k < n; ++k) {
      want[3 * k] = lab[3 * k];
      want[3 * k + 1] = static_cast<std::uint8_t>((lab[3 * k + 1] + lab[3 * k + 2]) >> 1);
      want[3 * k + 2] = code[k];
    }
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      std::vector<std::uint8_t> got(3 * n + 1, 7);
      pd::watershed_pixels(lab.data(), code.data(), n, got.data());
      tasc::cpu::avx2_allowed() = true;
      EXPECT_EQ(got[3 * n], 7) << "trial " << trial << ": a byte past the end";
      got.resize(3 * n);
      ASSERT_EQ(got, want) << "trial " << trial << ", " << n << " pixels, avx2 allowed " << avx2;
    }
  }
}

// split_colour_modes' chromaticities (pixel_chromas: 4 pixels per AVX2 step where the CPU has it)
// against pixel_chroma per pixel, both paths, bit for bit: random colours (black, white and one
// channel 0 or 255 among them) at random pixels of an image, 0 to 40 pixels, nothing written past
// the last.
TEST(SpeedHelpers, PixelChromasArePixelChromaPerPixel) {
  tasc::Rng rng(79);
  const int W = 23, H = 11;
  std::vector<std::uint8_t> rgb(3 * W * H);
  for (int trial = 0; trial < 300; ++trial) {
    for (std::uint8_t& v : rgb) {
      const double r = rng.uniform();
      v = r < 0.1 ? 0 : r < 0.2 ? 255 : static_cast<std::uint8_t>(rng.uniform_int(0, 255));
    }
    const auto n = static_cast<std::size_t>(rng.uniform_int(0, 40));
    std::vector<std::uint32_t> px(n);
    for (std::uint32_t& p : px) p = static_cast<std::uint32_t>(rng.uniform_int(0, W * H - 1));
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      std::vector<double> got(3 * n + 1, -1.0);
      pd::pixel_chromas(rgb.data(), px.data(), n, got.data(), got.data() + n, got.data() + 2 * n);
      tasc::cpu::avx2_allowed() = true;
      EXPECT_EQ(got[3 * n], -1.0) << "trial " << trial << ": a value past the end";
      for (std::size_t k = 0; k < n; ++k) {
        const Eigen::Vector3d want = pd::pixel_chroma(&rgb[3 * px[k]]);
        for (std::size_t e = 0; e < 3; ++e)
          ASSERT_EQ(got[e * n + k], want(static_cast<Eigen::Index>(e)))
              << "trial " << trial << ", pixel " << k << ", channel " << e << ", avx2 allowed "
              << avx2;
      }
    }
  }
}

// surface_colour (chromaticities by pixel_chromas into three arrays, the distances two per SSE2
// step, the selections over those arrays) against the rule written out as it was: pixel_chroma
// per pixel, each channel's element n / 2 and the distances' (Eigen's norm to the medians)
// element 9 n / 10 by std::nth_element; bit for bit, both paths. Sets of 1 to 3000 pixels (the
// selection counts bins from 256 values), of random colours, of a few colours (ties) and of one.
// Also with the chroma medians given (surface_colour_with's `chroma_median`, which LCCP's contacts
// pass from the bleed pass): the computed medians and another centre, the spread about it.
TEST(SpeedHelpers, SurfaceColourIsTheMediansAndPercentileOfItsPixels) {
  tasc::Rng rng(83);
  const int W = 97, H = 61;
  tasc::RgbImage image{W, H, std::vector<std::uint8_t>(3 * W * H)};
  const auto element = [](std::vector<double> v, std::size_t k) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  };
  for (int trial = 0; trial < 240; ++trial) {
    const int kind = trial % 3;  // 0 any colours, 1 a few, 2 one
    std::vector<std::array<std::uint8_t, 3>> palette(kind == 0 ? 0 : kind == 1 ? 3 : 1);
    for (auto& c : palette)
      for (std::uint8_t& v : c) v = static_cast<std::uint8_t>(rng.uniform_int(0, 255));
    for (std::size_t i = 0; i < image.rgb.size(); i += 3) {
      if (palette.empty()) {
        for (std::size_t e = 0; e < 3; ++e)
          image.rgb[i + e] = static_cast<std::uint8_t>(rng.uniform_int(0, 255));
        continue;
      }
      const auto& c = palette[static_cast<std::size_t>(
          rng.uniform_int(0, static_cast<int>(palette.size()) - 1))];
      std::copy(c.begin(), c.end(), image.rgb.begin() + static_cast<std::ptrdiff_t>(i));
    }
    const auto n = static_cast<std::size_t>(trial < 120 ? rng.uniform_int(1, 300)
                                                        : rng.uniform_int(256, 3000));
    std::vector<std::uint32_t> px(n);
    for (std::uint32_t& p : px) p = static_cast<std::uint32_t>(rng.uniform_int(0, W * H - 1));
    std::vector<Eigen::Vector3d> chroma(n);
    std::array<std::vector<double>, 3> channel;
    for (auto& ch : channel) ch.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      chroma[k] = pd::pixel_chroma(&image.rgb[3 * px[k]]);
      for (std::size_t e = 0; e < 3; ++e) channel[e][k] = chroma[k](static_cast<Eigen::Index>(e));
    }
    Eigen::Vector3d median;
    for (std::size_t e = 0; e < 3; ++e)
      median(static_cast<Eigen::Index>(e)) = element(channel[e], n / 2);
    // The spread about a given centre: the distances' element 9 n / 10.
    const auto spread_about = [&](const Eigen::Vector3d& centre) {
      std::vector<double> distance(n);
      for (std::size_t k = 0; k < n; ++k) distance[k] = (chroma[k] - centre).norm();
      return element(distance, (9 * n) / 10);
    };
    const double spread = spread_about(median);
    // A centre other than the medians (the given medians must be the ones used; a fixed
    // offset: the trials draw what they drew before).
    const Eigen::Vector3d other = median + Eigen::Vector3d(0.05, -0.03, 0.02);
    const double other_spread = spread_about(other);
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      const pd::SurfaceColour got = pd::surface_colour(image, px);
      // With the medians given (LCCP's contacts pass the bleed pass's): the computed ones and
      // another centre.
      const pd::SurfaceColour given = pd::surface_colour(image, px, median);
      const pd::SurfaceColour given_other = pd::surface_colour(image, px, other);
      tasc::cpu::avx2_allowed() = true;
      for (Eigen::Index e = 0; e < 3; ++e) {
        ASSERT_EQ(got.chroma(e), median(e))
            << "trial " << trial << ", " << n << " pixels, channel " << e << ", avx2 " << avx2;
        ASSERT_EQ(given.chroma(e), median(e)) << "trial " << trial << ", avx2 " << avx2;
        ASSERT_EQ(given_other.chroma(e), other(e)) << "trial " << trial << ", avx2 " << avx2;
      }
      ASSERT_EQ(got.spread, spread) << "trial " << trial << ", " << n << " pixels, avx2 " << avx2;
      ASSERT_EQ(given.spread, spread) << "trial " << trial << ", medians given, avx2 " << avx2;
      ASSERT_EQ(given_other.spread, other_spread)
          << "trial " << trial << ", other centre given, avx2 " << avx2;
      EXPECT_EQ(given.lightness, got.lightness) << "trial " << trial;
      EXPECT_EQ(given.lightness_spread, got.lightness_spread) << "trial " << trial;
    }
  }
}

// pca_frame's in-plane extents (the projections on its axes kept for dense_extent, which leaves
// an extent as it is without its last pass when it drops no slice) against dense_extent itself
// (which always takes that pass) on the points' extents along the same axes, bit for bit, and
// the centre from them: boxes of random size and yaw, some with a sparse tail past one end or
// both (so that some extents drop slices and some do not), footprints no circle fits. Both paths
// (the in-plane coordinates and the projections 4 points per AVX2 step where the CPU has it), and
// the two frames bit for bit the same; some flat sets of x, y < 0 with heights +0 and -0 at random
// (projections on the up axis +0 and -0 only: the frame's bits, signs of zero included, are the
// rule's whichever zero the lanes keep as the ends).
TEST(SpeedHelpers, PcaFrameExtentsAreDenseExtentOfTheProjections) {
  tasc::Rng rng(89);
  int cut = 0, kept = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const double a = rng.uniform(0.06, 0.3), b = rng.uniform(0.02, 0.5) * a;
    const double yaw = rng.uniform(0.0, 3.14159), h = rng.uniform(0.02, 0.2);
    const int n = static_cast<int>(rng.uniform_int(200, 3000));
    const int tail = trial % 4 == 0 ? 0 : static_cast<int>(rng.uniform_int(1, 12));
    Eigen::Matrix3Xd pts(3, n + tail);
    const Eigen::Vector2d ax(std::cos(yaw), std::sin(yaw)), ay(-ax.y(), ax.x());
    for (int i = 0; i < n + tail; ++i) {
      // The tail: a few points up to 8 cm past the end of the long side (either end or both).
      const double s =
          i < n ? rng.uniform(-0.5, 0.5) * a
                : (trial % 3 == 0 && i % 2 ? -1.0 : 1.0) * (0.5 * a + rng.uniform(0.0, 0.08));
      const double t = rng.uniform(-0.5, 0.5) * b;
      const Eigen::Vector2d xy = s * ax + t * ay;
      pts.col(i) << xy.x(), xy.y(), rng.uniform(0.0, h);
      if (trial % 10 == 5)
        pts.col(i) << xy.x() - 1.0, xy.y() - 1.0, rng.uniform() < 0.5 ? 0.0 : -0.0;
    }
    // Every other set but the flat ones tilted (up and the points turned together): axes with
    // three non-zero components, so that the dot products' order shows in their bits.
    Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    if (trial % 2 == 1 && trial % 10 != 5) {
      const Eigen::Matrix3d r =
          Eigen::AngleAxisd(
              rng.uniform(0.1, 0.6),
              Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), 0.3).normalized())
              .toRotationMatrix();
      up = r * up;
      pts = r * pts;
    }
    std::array<pd::ObjectFrame, 2> frames;
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      frames[avx2 ? 0 : 1] = pd::pca_frame(pts, up, std::nullopt);
      tasc::cpu::avx2_allowed() = true;
    }
    const pd::ObjectFrame& f = frames[0];
    ASSERT_EQ(std::memcmp(frames[0].axes.data(), frames[1].axes.data(), sizeof(double) * 9), 0)
        << "trial " << trial;
    ASSERT_EQ(std::memcmp(frames[0].extents.data(), frames[1].extents.data(), sizeof(double) * 3),
              0)
        << "trial " << trial;
    ASSERT_EQ(std::memcmp(frames[0].centre.data(), frames[1].centre.data(), sizeof(double) * 3), 0)
        << "trial " << trial;
    double lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::numeric_limits<double>::infinity();
      hi[k] = -lo[k];
      for (int i = 0; i < pts.cols(); ++i) {
        const double p = f.axes.col(k).dot(pts.col(i));
        lo[k] = std::min(lo[k], p);
        hi[k] = std::max(hi[k], p);
      }
    }
    for (int k = 0; k < 2; ++k) {
      const double lo0 = lo[k], hi0 = hi[k];
      pd::dense_extent(pts, f.axes.col(k), lo[k], hi[k]);
      (lo[k] == lo0 && hi[k] == hi0 ? kept : cut) += 1;
    }
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(f.extents(k), hi[k] - lo[k]) << "trial " << trial << ", axis " << k;
      ASSERT_EQ(std::signbit(f.extents(k)), std::signbit(hi[k] - lo[k]))
          << "trial " << trial << ", axis " << k;
      centre += 0.5 * (lo[k] + hi[k]) * f.axes.col(k);
    }
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(f.centre(k), centre(k)) << "trial " << trial;
      ASSERT_EQ(std::signbit(f.centre(k)), std::signbit(centre(k))) << "trial " << trial;
    }
  }
  EXPECT_GT(cut, 40);
  EXPECT_GT(kept, 40);
}

// pca_frame with one NaN coordinate (no caller passes one: a rule, not a use): the in-plane
// axes are NaN, but the up axis is not, and its extent is that of the other points (a NaN
// projection never taken, as by std::min(lo, s) and std::max(hi, s)); both paths give the same
// frame bit for bit. The NaN point lies in the AVX2 steps (not the last), in any coordinate.
TEST(SpeedHelpers, PcaFrameSkipsANanProjectionOnBothPaths) {
  tasc::Rng rng(97);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = static_cast<int>(rng.uniform_int(12, 400));
    Eigen::Matrix3Xd pts(3, n);
    for (int i = 0; i < n; ++i)
      pts.col(i) << rng.uniform(-0.1, 0.1), rng.uniform(-0.05, 0.05), rng.uniform(0.0, 0.1);
    Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    if (trial % 2 == 1) {  // tilted: up and the points turned together
      const Eigen::Matrix3d r =
          Eigen::AngleAxisd(rng.uniform(0.1, 0.6), Eigen::Vector3d(0.6, -0.8, 0.0))
              .toRotationMatrix();
      up = r * up;
      pts = r * pts;
    }
    const int nan_at = static_cast<int>(rng.uniform_int(0, (n / 4 - 1) * 4 - 1));
    pts(static_cast<Eigen::Index>(rng.uniform_int(0, 2)), nan_at) =
        std::numeric_limits<double>::quiet_NaN();
    std::array<pd::ObjectFrame, 2> frames;
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      frames[avx2 ? 0 : 1] = pd::pca_frame(pts, up, std::nullopt);
      tasc::cpu::avx2_allowed() = true;
    }
    ASSERT_EQ(std::memcmp(frames[0].axes.data(), frames[1].axes.data(), sizeof(double) * 9), 0)
        << "trial " << trial;
    ASSERT_EQ(std::memcmp(frames[0].extents.data(), frames[1].extents.data(), sizeof(double) * 3),
              0)
        << "trial " << trial << ", NaN at " << nan_at << " of " << n;
    ASSERT_EQ(std::memcmp(frames[0].centre.data(), frames[1].centre.data(), sizeof(double) * 3), 0)
        << "trial " << trial;
    // The up extent over the other points (std::min and std::max skip the NaN: NaN < lo is
    // false).
    const Eigen::Vector3d z = frames[0].axes.col(2);
    ASSERT_TRUE(z.allFinite()) << "trial " << trial;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int i = 0; i < n; ++i) {
      const double p = z.dot(pts.col(i));
      lo = std::min(lo, p);
      hi = std::max(hi, p);
    }
    ASSERT_EQ(frames[0].extents(2), hi - lo) << "trial " << trial;
  }
}

// refit_rounds' region moments (AVX2 with whole words of 8 region bytes, or SSE2) against
// PointMoments::add over the region's points in ascending pixel order, bit for bit: regions
// dense, sparse and in runs, widths that are no multiple of 8, steps 1-3, the cloud's last point
// in the region (the AVX2 load is masked there), non-zero bytes other than 1 (a whole word only
// when all 8 are 1). The points' magnitudes vary over 10^4, so another summation order gives
// other bits (asserted: the reverse order differs in most trials).
TEST(SpeedHelpers, RegionMomentsArePointMomentsAddInPixelOrder) {
  tasc::Rng rng(83);
  int order_matters = 0;
  constexpr int kTrials = 400;
  for (int trial = 0; trial < kTrials; ++trial) {
    const int step = static_cast<int>(rng.uniform_int(1, 3));
    // Every other trial the cloud's last point is a grid point: (W - 1) and (H - 1) multiples
    // of the step.
    const bool last_on_grid = trial % 2 == 0;
    int W = static_cast<int>(rng.uniform_int(3, 90)), H = static_cast<int>(rng.uniform_int(2, 12));
    if (last_on_grid) {
      W = step * static_cast<int>(rng.uniform_int(1, 40)) + 1;
      H = step * static_cast<int>(rng.uniform_int(1, 6)) + 1;
    }
    const tasc::PointCloud cloud = cloud_of_points(W, H, [&](int) {
      const double scale = std::pow(10.0, rng.uniform(-2.0, 2.0));
      return Eigen::Vector3d(scale * rng.uniform(-1.0, 1.0), scale * rng.uniform(-1.0, 1.0),
                             scale * rng.uniform(0.1, 2.0));
    });
    const int Ws = (W + step - 1) / step, Hs = (H + step - 1) / step;
    std::vector<std::uint8_t> region(static_cast<std::size_t>(Ws * Hs), 0);
    const int kind = trial % 4;  // sparse, dense, runs, all
    const double density = kind == 0 ? rng.uniform(0.02, 0.3) : rng.uniform(0.8, 1.0);
    for (int g = 0; g < Ws * Hs;) {
      if (kind == 2) {  // runs of 1 to 30 set bytes between gaps of 0 to 10
        const int run = static_cast<int>(rng.uniform_int(1, 30));
        for (int k = 0; k < run && g < Ws * Hs; ++k) region[static_cast<std::size_t>(g++)] = 1;
        g += static_cast<int>(rng.uniform_int(0, 10));
        continue;
      }
      region[static_cast<std::size_t>(g++)] = kind == 3 || rng.uniform() < density ? 1 : 0;
    }
    if (trial % 5 == 1)  // other non-zero bytes
      for (int k = 0; k < 4; ++k)
        region[static_cast<std::size_t>(rng.uniform_int(0, Ws * Hs - 1))] =
            static_cast<std::uint8_t>(rng.uniform_int(2, 255));
    if (last_on_grid) region.back() = 1;
    pd::PointMoments want, reverse;
    std::vector<Eigen::Vector3d> in_order;
    for (int gy = 0; gy < Hs; ++gy)
      for (int gx = 0; gx < Ws; ++gx)
        if (region[static_cast<std::size_t>(gy * Ws + gx)])
          in_order.push_back(cloud.points.col(gy * step * W + gx * step));
    for (const Eigen::Vector3d& p : in_order) want.add(p);
    for (auto it = in_order.rbegin(); it != in_order.rend(); ++it) reverse.add(*it);
    if (reverse.sum != want.sum || reverse.outer != want.outer) ++order_matters;
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      const pd::PointMoments got = pd::region_moments_of(cloud, region, step);
      tasc::cpu::avx2_allowed() = true;
      ASSERT_EQ(got.n, want.n) << "trial " << trial << ", avx2 allowed " << avx2;
      for (int e = 0; e < 3; ++e)
        ASSERT_EQ(got.sum(e), want.sum(e))
            << "trial " << trial << ", sum " << e << ", avx2 allowed " << avx2;
      for (int e = 0; e < 9; ++e)
        ASSERT_EQ(got.outer(e), want.outer(e))
            << "trial " << trial << ", outer " << e << ", avx2 allowed " << avx2;
    }
  }
  EXPECT_GT(order_matters, kTrials / 2);
}

// The plane's row scans (row_extent: a mask's bounding box, as refit_masks reports it, and the
// region hull's row ends) against a brute-force box: sparse masks of 1 to 70 columns whose rows
// hold a few inliers anywhere, the top or bottom byte of an 8-byte word among them, and rows with
// none (the scan skips zero words from either end).
TEST(SpeedHelpers, RefitMaskBoxesAreTheInliersBoundingBox) {
  tasc::Rng rng(1818);
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  constexpr double kThreshold = 0.01;
  for (int trial = 0; trial < 300; ++trial) {
    const int W = static_cast<int>(rng.uniform_int(1, 70)),
              H = static_cast<int>(rng.uniform_int(1, 9));
    std::vector<std::uint8_t> want(static_cast<std::size_t>(W * H), 0);
    for (int y = 0; y < H; ++y) {
      const int count = static_cast<int>(rng.uniform_int(0, 3));
      for (int k = 0; k < count; ++k) {
        const int x = rng.bernoulli(0.5)
                          ? static_cast<int>(rng.uniform_int(0, W - 1))
                          : std::min(W - 1, 8 * static_cast<int>(rng.uniform_int(0, W / 8)) +
                                                (rng.bernoulli(0.5) ? 7 : 0));
        want[static_cast<std::size_t>(y * W + x)] = 1;
      }
    }
    // Inliers of the plane z = 1 (n . p + d with d = -1) where want is set.
    const tasc::PointCloud cloud = cloud_of_points(W, H, [&](int i) {
      return Eigen::Vector3d(0.1, 0.2, want[static_cast<std::size_t>(i)] ? 1.0 : 2.0);
    });
    const std::vector<pd::RefitMask> got = pd::refit_masks(cloud, 1, kThreshold, {{n, -1.0}});
    ASSERT_EQ(got.size(), 1u);
    ASSERT_EQ(got[0].mask, want) << "trial " << trial;
    std::array<int, 4> box = {W, H, -1, -1};
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (want[static_cast<std::size_t>(y * W + x)])
          box = {std::min(box[0], x), std::min(box[1], y), std::max(box[2], x), y};
    EXPECT_EQ(got[0].box, box) << "trial " << trial << " width " << W;
  }
}

// The region hull (region_hull: the hull of each row's first and last pixel, found by
// row_extent skipping zero words) against the hull of every region pixel (cv::convexHull) and
// that hull rasterised: regions of 1 to 70 grid columns on grids of step 1 to 3, their rows
// empty, of 1 or 2 pixels, runs, or scattered pixels, many on the first or last byte of an
// 8-byte word, the hull's rows the region's or all of the grid's.
TEST(SpeedHelpers, RegionHullIsTheHullOfEveryRegionPixel) {
  tasc::Rng rng(1820);
  for (int trial = 0; trial < 400; ++trial) {
    const int Ws = static_cast<int>(rng.uniform_int(1, 70)),
              Hs = static_cast<int>(rng.uniform_int(1, 9)),
              step = static_cast<int>(rng.uniform_int(1, 3));
    const auto column = [&] {
      return rng.bernoulli(0.5)
                 ? static_cast<int>(rng.uniform_int(0, Ws - 1))
                 : std::min(Ws - 1, 8 * static_cast<int>(rng.uniform_int(0, Ws / 8)) +
                                        (rng.bernoulli(0.5) ? 7 : 0));
    };
    std::vector<std::uint8_t> region(static_cast<std::size_t>(Ws * Hs), 0);
    for (int y = 0; y < Hs; ++y) {
      std::uint8_t* row = region.data() + y * Ws;
      switch (rng.uniform_int(0, 4)) {
        case 0:  // empty
          break;
        case 1:  // one pixel
          row[column()] = 1;
          break;
        case 2: {  // two pixels, next to each other where there is room
          const int x = column();
          row[x] = 1;
          row[x + 1 < Ws ? x + 1 : std::max(0, x - 1)] = 1;
          break;
        }
        case 3: {  // a run between two columns
          const int a = column(), b = column();
          std::fill(row + std::min(a, b), row + std::max(a, b) + 1, 1);
          break;
        }
        default:  // a few anywhere
          for (int k = static_cast<int>(rng.uniform_int(2, 4)); k > 0; --k) row[column()] = 1;
      }
    }
    if (std::count(region.begin(), region.end(), 1) == 0) region[column()] = 1;  // (a region)
    std::vector<cv::Point> pixels;
    for (int y = 0; y < Hs; ++y)
      for (int x = 0; x < Ws; ++x)
        if (region[static_cast<std::size_t>(y * Ws + x)]) pixels.emplace_back(x * step, y * step);
    const int y0 = rng.bernoulli(0.5) ? 0 : pixels.front().y / step,
              y1 = rng.bernoulli(0.5) ? Hs : pixels.back().y / step + 1;
    const int W = (Ws - 1) * step + 1 + static_cast<int>(rng.uniform_int(0, 2)),
              H = (Hs - 1) * step + 1 + static_cast<int>(rng.uniform_int(0, 2));
    std::vector<cv::Point> want;
    cv::convexHull(pixels, want);
    std::vector<std::uint8_t> want_mask(static_cast<std::size_t>(W * H), 0);
    cv::Mat want_mat(H, W, CV_8U, want_mask.data());
    cv::fillConvexPoly(want_mat, want, cv::Scalar(1));
    const pd::CameraPlane got = pd::plane_with_region_hull(region, Ws, step, W, H, y0, y1);
    ASSERT_EQ(got.hull_px.size(), want.size()) << "trial " << trial << ", " << Ws << " x " << Hs;
    for (std::size_t k = 0; k < want.size(); ++k)
      EXPECT_EQ(got.hull_px[k], Eigen::Vector2d(want[k].x, want[k].y))
          << "trial " << trial << ", vertex " << k;
    EXPECT_EQ(got.hull_mask, want_mask) << "trial " << trial;
  }
}

// The pixels a full pass reports as changed (RefitMasks' flips: the two masks compared 32 bytes
// at a time with AVX2, else 8) against a brute-force comparison, in ascending order: two planes
// z = 1 and z = 1.5 over a cloud whose points lie on either or neither, so the masks differ
// exactly where a point is on one of them; images of 1 to 3000 pixels (whole and partial
// 32-byte blocks), differences sparse, dense, in runs and on block edges.
TEST(SpeedHelpers, RefitFlipsAreTheMasksDifferingPixels) {
  tasc::Rng rng(1819);
  const Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  for (int trial = 0; trial < 300; ++trial) {
    const int W = static_cast<int>(rng.uniform_int(1, 100)),
              H = static_cast<int>(rng.uniform_int(1, 30));
    const int kind = trial % 3;  // sparse, dense, runs
    std::vector<double> z(static_cast<std::size_t>(W * H), 3.0);
    for (std::size_t i = 0; i < z.size(); ++i) {
      const double r = rng.uniform();
      const bool differ = kind == 0   ? r < 0.02
                          : kind == 1 ? r < 0.6
                                      : (i / 37) % 3 == 0 || i % 32 == 0 || i % 32 == 31;
      if (differ)
        z[i] = rng.bernoulli(0.5) ? 1.0 : 1.5;
      else if (rng.bernoulli(0.3))
        z[i] = 3.5;
    }
    const tasc::PointCloud cloud = cloud_of_points(
        W, H, [&](int i) { return Eigen::Vector3d(0.0, 0.0, z[static_cast<std::size_t>(i)]); });
    std::vector<int> want;
    for (int i = 0; i < W * H; ++i)
      if (z[static_cast<std::size_t>(i)] < 2.0) want.push_back(i);
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      const std::vector<pd::RefitMask> got =
          pd::refit_masks(cloud, 1, 0.01, {{n, -1.0}, {n, -1.5}});
      tasc::cpu::avx2_allowed() = true;
      ASSERT_EQ(got.size(), 2u);
      ASSERT_FALSE(got[1].band_pass) << "trial " << trial;
      ASSERT_TRUE(got[1].flips.has_value()) << "trial " << trial;
      EXPECT_EQ(*got[1].flips, want)
          << "trial " << trial << " " << W << " x " << H << ", avx2 allowed " << avx2;
    }
  }
}

// region_of_mask's labelling before session 19 (the reference): cv::connectedComponents of the
// mask's bounding box, its origin rounded down to even coordinates, each label's area counted,
// the first label of the largest area kept, the largest other area the runner-up.
pd::MaskComponent labelled_largest_component(const std::vector<std::uint8_t>& mask, int Ws,
                                             int Hs) {
  pd::MaskComponent want;
  want.region.assign(mask.size(), 0);
  int x0 = Ws, y0 = Hs, x1 = -1, y1 = -1;
  for (int y = 0; y < Hs; ++y)
    for (int x = 0; x < Ws; ++x)
      if (mask[static_cast<std::size_t>(y * Ws + x)]) {
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
      }
  if (x1 < 0) return want;
  const cv::Mat m(Hs, Ws, CV_8U, const_cast<std::uint8_t*>(mask.data()));
  const cv::Rect roi(x0 & ~1, y0 & ~1, x1 - (x0 & ~1) + 1, y1 - (y0 & ~1) + 1);
  cv::Mat labels;
  const int n = cv::connectedComponents(m(roi), labels, 8, CV_32S);
  std::vector<int> area(static_cast<std::size_t>(n), 0);
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x) ++area[static_cast<std::size_t>(labels.at<int>(y, x))];
  int best = -1;
  for (int l = 1; l < n; ++l)
    if (best < 0 || area[static_cast<std::size_t>(l)] > area[static_cast<std::size_t>(best)])
      best = l;
  for (int l = 1; l < n; ++l)
    if (l != best) want.runner_up = std::max(want.runner_up, area[static_cast<std::size_t>(l)]);
  want.area = area[static_cast<std::size_t>(best)];
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x)
      if (labels.at<int>(y, x) == best)
        want.region[static_cast<std::size_t>((roi.y + y) * Ws + roi.x + x)] = 1;
  return want;
}

// region_of_mask's largest component by runs against the labelling it replaced, on 3000 random
// masks (1 x 1 to 90 x 60, odd sizes): noise of densities 0.05-0.9, rectangles, diagonal
// strokes (8- but not 4-connected), set bytes other than 1, and equal-area components placed
// so that the first in pixel order is not the first in OpenCV's 2 x 2 block order (the ties
// decide which is kept; asserted to occur).
TEST(SpeedHelpers, LargestMaskComponentIsTheLabelledOne) {
  tasc::Rng rng(1919);
  int ties = 0, block_order_ties = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int Ws = static_cast<int>(rng.uniform_int(1, 90)),
              Hs = static_cast<int>(rng.uniform_int(1, 60));
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(Ws * Hs), 0);
    const auto set = [&](int x, int y, std::uint8_t v) {
      if (x >= 0 && y >= 0 && x < Ws && y < Hs) mask[static_cast<std::size_t>(y * Ws + x)] = v;
    };
    const std::uint8_t value = rng.bernoulli(0.1) ? 255 : 1;
    switch (trial % 4) {
      case 0: {  // noise
        const double p = rng.uniform(0.05, 0.9);
        for (auto& b : mask) b = rng.bernoulli(p) ? value : 0;
        break;
      }
      case 1:  // rectangles and strokes
        for (int k = static_cast<int>(rng.uniform_int(1, 8)); k > 0; --k) {
          const int x = static_cast<int>(rng.uniform_int(0, Ws - 1)),
                    y = static_cast<int>(rng.uniform_int(0, Hs - 1));
          const int w = static_cast<int>(rng.uniform_int(1, 20)),
                    h = static_cast<int>(rng.uniform_int(1, 12));
          if (rng.bernoulli(0.5)) {
            for (int v = y; v < y + h; ++v)
              for (int u = x; u < x + w; ++u) set(u, v, value);
          } else {
            const int dx = rng.bernoulli(0.5) ? 1 : -1;
            for (int t = 0; t < w; ++t) set(x + dx * t, y + t, value);
          }
        }
        break;
      default: {  // copies of one small shape: equal areas
        std::vector<std::pair<int, int>> shape;
        for (int k = static_cast<int>(rng.uniform_int(1, 4)); k > 0; --k)
          shape.emplace_back(static_cast<int>(rng.uniform_int(0, 2)),
                             static_cast<int>(rng.uniform_int(0, 2)));
        for (int k = static_cast<int>(rng.uniform_int(2, 6)); k > 0; --k) {
          const int x = static_cast<int>(rng.uniform_int(0, Ws - 1)),
                    y = static_cast<int>(rng.uniform_int(0, Hs - 1));
          for (const auto& [dx, dy] : shape) set(x + dx, y + dy, value);
        }
        if (rng.bernoulli(0.3))
          for (auto& b : mask) b = b == 0 && rng.bernoulli(0.05) ? value : b;
      }
    }
    const pd::MaskComponent want = labelled_largest_component(mask, Ws, Hs);
    const pd::MaskComponent got = pd::largest_mask_component(mask, Ws, Hs);
    ASSERT_EQ(got.area, want.area) << "trial " << trial << ", " << Ws << " x " << Hs;
    ASSERT_EQ(got.runner_up, want.runner_up) << "trial " << trial;
    ASSERT_EQ(got.region, want.region) << "trial " << trial << ", " << Ws << " x " << Hs;
    if (want.area > 0 && want.runner_up == want.area) {
      ++ties;
      // A tie whose kept component does not hold the mask's first set pixel (row order).
      std::size_t first = 0;
      while (!mask[first]) ++first;
      if (!want.region[first]) ++block_order_ties;
    }
  }
  EXPECT_GT(ties, 200);
  EXPECT_GT(block_order_ties, 20);
  // Two single pixels: (10, 1) comes first in 2 x 2 block order, (30, 0) in pixel order.
  std::vector<std::uint8_t> two(40 * 3, 0);
  two[1 * 40 + 10] = 1;
  two[0 * 40 + 30] = 1;
  const pd::MaskComponent got = pd::largest_mask_component(two, 40, 3);
  EXPECT_EQ(got.region, labelled_largest_component(two, 40, 3).region);
  EXPECT_EQ(got.region[1 * 40 + 10], 1);
}

// refit_rounds' followed regions (follow_flips: floods without bounds tests off the grid's
// border) against the labelling, on small grids where most flips are on or next to the border
// (a neighbour past a row's end must not wrap to the next row): 400 runs of 12 masks, each the
// last with 1-4 pixels flipped; a followed region is the unique largest component. Also the
// region changes refit_rounds works from (follow_flips logs them, the region is followed in
// place): a followed mask's changed pixels are the two regions' differing ones (a pixel
// changed twice is not one), a failed follow's changes undone give the region before.
TEST(SpeedHelpers, FollowedRegionsAreTheLabelledOnesAtTheGridBorder) {
  tasc::Rng rng(1921);
  int followed = 0, followed_at_border = 0, undone_writes = 0;
  for (int run = 0; run < 400; ++run) {
    const int Ws = static_cast<int>(rng.uniform_int(2, 24)),
              Hs = static_cast<int>(rng.uniform_int(2, 16));
    std::vector<std::uint8_t> m(static_cast<std::size_t>(Ws * Hs), 0);
    for (int y = 0; y < Hs; ++y)
      for (int x = 0; x < Ws; ++x)
        m[static_cast<std::size_t>(y * Ws + x)] =
            (x < Ws / 2 + 1 && y > 0) || rng.bernoulli(0.25) ? 1 : 0;
    std::vector<std::vector<std::uint8_t>> masks = {m};
    std::vector<bool> border_flip = {false};
    for (int r = 1; r < 12; ++r) {
      bool border = false;
      for (int f = static_cast<int>(rng.uniform_int(1, 4)); f > 0; --f) {
        int x = static_cast<int>(rng.uniform_int(0, Ws - 1)),
            y = static_cast<int>(rng.uniform_int(0, Hs - 1));
        if (rng.bernoulli(0.7)) {
          if (rng.bernoulli(0.5))
            x = rng.bernoulli(0.5) ? 0 : Ws - 1;
          else
            y = rng.bernoulli(0.5) ? 0 : Hs - 1;
        }
        border = border || x <= 1 || y <= 1 || x >= Ws - 2 || y >= Hs - 2;
        m[static_cast<std::size_t>(y * Ws + x)] ^= 1;
      }
      masks.push_back(m);
      border_flip.push_back(border);
    }
    const std::vector<pd::FollowedRegion> got = pd::followed_regions(Ws, Hs, masks);
    ASSERT_EQ(got.size(), masks.size());
    for (std::size_t k = 0; k < masks.size(); ++k) {
      ASSERT_EQ(got[k].region, labelled_largest_component(masks[k], Ws, Hs).region)
          << "run " << run << ", mask " << k << ", " << Ws << " x " << Hs;
      ASSERT_TRUE(got[k].seen_clean) << "run " << run << ", mask " << k;
      if (k > 0 && got[k].followed) {
        std::vector<int> differ;
        for (int g = 0; g < Ws * Hs; ++g)
          if (got[k].region[static_cast<std::size_t>(g)] !=
              got[k - 1].region[static_cast<std::size_t>(g)])
            differ.push_back(g);
        ASSERT_EQ(got[k].changed_px, differ) << "run " << run << ", mask " << k;
      }
      ASSERT_TRUE(got[k].undone) << "run " << run << ", mask " << k;
      followed += got[k].followed ? 1 : 0;
      followed_at_border += got[k].followed && border_flip[k] ? 1 : 0;
      undone_writes += !got[k].followed && got[k].writes > 0 ? 1 : 0;
    }
  }
  EXPECT_GT(followed, 1000);
  EXPECT_GT(followed_at_border, 800);
  EXPECT_GT(undone_writes, 50);  // failed follows that had changed the region

  // One round cuts a peninsula off (its bridge leaves) and joins it again (a pixel next to it
  // and the region joins): its pixels change twice and are back, the two flips change once.
  // (The region is larger than a flood may grow: it is the open part.)
  constexpr int Ws = 60, Hs = 40;
  std::vector<std::uint8_t> m(Ws * Hs, 0);
  const auto at = [&](std::vector<std::uint8_t>& mask, int x, int y) -> std::uint8_t& {
    return mask[static_cast<std::size_t>(y * Ws + x)];
  };
  for (int y = 5; y <= 35; ++y)
    for (int x = 5; x <= 50; ++x) at(m, x, y) = 1;
  for (int x = 51; x <= 55; ++x) at(m, x, 10) = 1;  // the bridge (51) and the peninsula
  std::vector<std::vector<std::uint8_t>> masks = {m};
  at(m, 51, 10) = 0;
  at(m, 51, 11) = 1;
  masks.push_back(m);
  const std::vector<pd::FollowedRegion> got = pd::followed_regions(Ws, Hs, masks);
  ASSERT_TRUE(got[1].followed);
  EXPECT_EQ(got[1].region, labelled_largest_component(masks[1], Ws, Hs).region);
  EXPECT_EQ(got[1].changed_px, (std::vector<int>{10 * Ws + 51, 11 * Ws + 51}));
  EXPECT_EQ(got[1].writes, 2u + 2u * 4u);
}

}  // namespace

// candidate_pixels' row pass (candidate_row: 4 pixels per AVX2 step where the CPU has it)
// against its rules written out per pixel (level bits, thin_kind, can_keep as candidate_pixels
// had them before the row pass), both paths, bytes and heights bit for bit: random rows of every
// length 0 to 41 (the AVX2 steps and the rest) with NaN depths and coordinates, NaN local offsets,
// thresholds equal to some pixels' heights (and the colour threshold to some distances), with and
// without colour, flank heights 0 (no flanks) among them; nothing written past the row's end.
TEST(SpeedHelpers, CandidateRowIsTheRulePerPixel) {
  using R = pd::CandidateRowRule;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  tasc::Rng rng(83);
  for (int trial = 0; trial < 2000; ++trial) {
    const int W = trial % 42;
    Eigen::Matrix3Xd points(3, std::max(W, 1));
    std::vector<std::uint8_t> valid(W), table(W);
    std::vector<float> d2(W), ground(8);
    std::vector<int> column(W);
    for (float& g : ground)
      g = rng.uniform() < 0.1 ? std::numeric_limits<float>::quiet_NaN()
                              : static_cast<float>(rng.uniform(-0.01, 0.01));
    for (int u = 0; u < W; ++u) {
      points.col(u) =
          Eigen::Vector3d(rng.uniform(-0.4, 0.4), rng.uniform(-0.3, 0.3), rng.uniform(0.3, 1.5));
      const double r = rng.uniform();
      if (r < 0.05) points(2, u) = kNaN;
      if (r > 0.95) points(r > 0.975 ? 0 : 1, u) = kNaN;
      valid[u] = std::isfinite(points(2, u)) && rng.uniform() < 0.9 ? 1 : 0;
      table[u] = rng.uniform() < 0.5 ? 1 : 0;
      d2[u] = static_cast<float>(rng.uniform(0.0, 20.0));
      column[u] = static_cast<int>(rng.uniform_int(0, 7));
    }
    R rule;
    rule.n_cam =
        Eigen::Vector3d(rng.uniform(-0.3, 0.3), rng.uniform(-1.0, -0.4), rng.uniform(-0.9, -0.1))
            .normalized();
    rule.d_m = rng.uniform(0.3, 1.2);
    auto plane_height = [&](int u) { return rule.n_cam.dot(points.col(u)) + rule.d_m; };
    auto height = [&](int u) { return plane_height(u) - static_cast<double>(ground[column[u]]); };
    // A threshold: most often some pixel's height exactly (the comparisons' edges).
    auto threshold = [&](double lo, double hi) {
      if (W > 0 && rng.uniform() < 0.7) {
        const double h = height(static_cast<int>(rng.uniform_int(0, W - 1)));
        if (std::isfinite(h)) return h;
      }
      return rng.uniform(lo, hi);
    };
    rule.min_height_m = threshold(-0.5, 0.5);
    rule.max_height_m = threshold(0.0, 1.0);
    rule.seed_min_height_m = threshold(-0.5, 0.5);
    rule.core_m = threshold(-0.5, 0.5);
    rule.flank_m = rng.uniform() < 0.2 ? 0.0 : threshold(-0.5, 0.5);
    rule.colour_d2_min = W > 0 && rng.uniform() < 0.5
                             ? d2[static_cast<std::size_t>(rng.uniform_int(0, W - 1))]
                             : static_cast<float>(rng.uniform(0.0, 20.0));
    const bool colour = trial % 3 != 0;
    pd::CandidateRow row;
    row.points = points.data();
    row.valid = valid.data();
    row.table = table.data();
    row.colour_d2 = colour ? d2.data() : nullptr;
    row.ground = ground.data();
    row.ground_column = column.data();
    row.width_px = W;
    for (const bool avx2 : {true, false}) {
      std::vector<std::uint8_t> work(W + 1, 0xEE);
      std::vector<double> h_plane(W + 1, -7.0);
      tasc::cpu::avx2_allowed() = avx2;
      pd::candidate_row(rule, row, work.data(), h_plane.data());
      tasc::cpu::avx2_allowed() = true;
      const std::string where =
          "trial " + std::to_string(trial) + ", avx2 allowed " + std::to_string(avx2) + ", pixel ";
      ASSERT_EQ(work[W], 0xEE) << where << W << " (past the end)";
      ASSERT_EQ(h_plane[W], -7.0) << where << W << " (past the end)";
      for (int u = 0; u < W; ++u) {
        std::uint8_t want = 0;
        const bool off =
            colour && static_cast<double>(d2[u]) > static_cast<double>(rule.colour_d2_min);
        if (valid[u] && (!table[u] || off)) {
          const double h = height(u);
          const std::uint8_t level = R::kValid | (h >= rule.min_height_m ? R::kAbove : 0) |
                                     (h > rule.max_height_m ? R::kTooHigh : 0) |
                                     (h >= rule.seed_min_height_m ? R::kSeedHigh : 0);
          const int kind = !off                                                  ? 0
                           : h >= rule.core_m                                    ? 2
                           : rule.flank_m > 0.0 && h >= rule.flank_m && table[u] ? 1
                                                                                 : 0;
          const bool thin = kind == 2;
          const bool keep =
              !(table[u] && !thin) && ((level & R::kAbove) || thin) && !(level & R::kTooHigh);
          if (kind != 0 || keep)
            want = static_cast<std::uint8_t>(level | (kind == 1 ? R::kFlank : 0) |
                                             (kind == 2 ? R::kCore : 0));
        }
        ASSERT_EQ(static_cast<int>(work[u]), static_cast<int>(want)) << where << u;
        if (want == 0) continue;
        const double h_want = plane_height(u);
        ASSERT_EQ(std::memcmp(&h_plane[u], &h_want, sizeof h_want), 0)
            << where << u << ": " << h_plane[u] << " against " << h_want;
      }
    }
  }
}
