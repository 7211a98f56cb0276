// Helpers that the speed work of issue 15 shares between stages: the candidates' crop
// (segment_candidates and segment_regions), checked against a brute force over random masks, and
// the frame's CIE Lab image (converted once for candidate_pixels and segment_regions), checked
// against closed-form colours and against converting each pixel on its own.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "tasc/core/rng.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace {

namespace pd = tasc::perception_detail;

TEST(SpeedHelpers, CandidateCropIsTheBoundingBoxPlusMarginClippedToTheImage) {
  tasc::Rng rng(11);
  const int W = 37, H = 23;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::uint8_t> cand(static_cast<std::size_t>(W * H), 0);
    const int n = static_cast<int>(rng.uniform_int(0, 6));
    for (int k = 0; k < n; ++k) cand[static_cast<std::size_t>(rng.uniform_int(0, W * H - 1))] = 1;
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
    for (int y = 0; y < crop->ch; ++y)
      for (int x = 0; x < crop->cw; ++x)
        EXPECT_EQ(crop->full(x, y), static_cast<std::size_t>(crop->full(y * crop->cw + x)));
    std::size_t inside = 0;
    for (int j = 0; j < crop->cw * crop->ch; ++j)
      inside += cand[static_cast<std::size_t>(crop->full(j))];
    EXPECT_EQ(inside, static_cast<std::size_t>(std::count(cand.begin(), cand.end(), 1)));
  }
}

tasc::RgbImage one_pixel(const std::uint8_t* rgb) {
  tasc::RgbImage im;
  im.width_px = im.height_px = 1;
  im.rgb.assign(rgb, rgb + 3);
  return im;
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
  // A frame's conversion (OpenCV's vectorized rows) equals each pixel converted alone, so a
  // crop of it is the crop's conversion.
  tasc::Rng rng(5);
  tasc::RgbImage frame;
  frame.width_px = 61;
  frame.height_px = 7;
  for (int k = 0; k < 3 * 61 * 7; ++k)
    frame.rgb.push_back(static_cast<std::uint8_t>(rng.uniform_int(0, 255)));
  const std::vector<std::uint8_t> lab = pd::lab_image(frame);
  ASSERT_EQ(lab.size(), frame.rgb.size());
  for (std::size_t i = 0; i < lab.size(); i += 3) {
    const std::vector<std::uint8_t> alone = pd::lab_image(one_pixel(&frame.rgb[i]));
    for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(lab[i + k], alone[k]) << "pixel " << i / 3;
  }
  EXPECT_TRUE(pd::lab_image(tasc::RgbImage{}).empty());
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

}  // namespace
