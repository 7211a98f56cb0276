// Helpers that the speed work of issue 15 shares between stages, each checked against a brute
// force over random masks: the candidates' crop (segment_candidates and segment_regions).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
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

}  // namespace
