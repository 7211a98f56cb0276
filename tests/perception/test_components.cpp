// Connected components from runs (components.cpp) against cv::connectedComponents itself (an
// independent implementation): the same labels, numbering and count for 4- and 8-connectivity, on
// random masks of several densities, shapes and sizes (odd sizes, single rows and columns, empty
// and full masks, masks touching the border, views into a larger image at odd offsets).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "tasc/core/rng.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace {

namespace pd = tasc::perception_detail;

// A random h x w mask (values `value` or 0) of one of several kinds, chosen by `kind`.
cv::Mat random_mask(tasc::Rng& rng, int w, int h, int kind, std::uint8_t value) {
  cv::Mat m(h, w, CV_8U, cv::Scalar(0));
  const auto set = [&](int x, int y) {
    if (x >= 0 && y >= 0 && x < w && y < h) m.at<std::uint8_t>(y, x) = value;
  };
  switch (kind) {
    case 0: {  // noise of a random density
      const double p = rng.uniform(0.02, 0.98);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          if (rng.bernoulli(p)) set(x, y);
      break;
    }
    case 1:  // rectangles, diagonal strokes (8- but not 4-connected) and rings
      for (int k = static_cast<int>(rng.uniform_int(1, 10)); k > 0; --k) {
        const int x = static_cast<int>(rng.uniform_int(-3, w)),
                  y = static_cast<int>(rng.uniform_int(-3, h));
        const int rw = static_cast<int>(rng.uniform_int(1, 30)),
                  rh = static_cast<int>(rng.uniform_int(1, 20));
        const int shape = static_cast<int>(rng.uniform_int(0, 2));
        if (shape == 0) {
          for (int v = y; v < y + rh; ++v)
            for (int u = x; u < x + rw; ++u) set(u, v);
        } else if (shape == 1) {
          const int dx = rng.bernoulli(0.5) ? 1 : -1;
          for (int t = 0; t < rw; ++t) set(x + dx * t, y + t);
        } else {
          for (int u = x; u < x + rw; ++u) set(u, y), set(u, y + rh);
          for (int v = y; v < y + rh; ++v) set(x, v), set(x + rw, v);
        }
      }
      break;
    case 2: {  // copies of one small shape (equal areas: the numbering decides which is which)
      std::vector<std::pair<int, int>> shape;
      for (int k = static_cast<int>(rng.uniform_int(1, 4)); k > 0; --k)
        shape.emplace_back(static_cast<int>(rng.uniform_int(0, 2)),
                           static_cast<int>(rng.uniform_int(0, 2)));
      for (int k = static_cast<int>(rng.uniform_int(2, 12)); k > 0; --k) {
        const int x = static_cast<int>(rng.uniform_int(0, w - 1)),
                  y = static_cast<int>(rng.uniform_int(0, h - 1));
        for (const auto& [dx, dy] : shape) set(x + dx, y + dy);
      }
      break;
    }
    case 3:  // full, with a few holes or none
      m.setTo(value);
      for (int k = static_cast<int>(rng.uniform_int(0, 3)); k > 0; --k)
        m.at<std::uint8_t>(static_cast<int>(rng.uniform_int(0, h - 1)),
                           static_cast<int>(rng.uniform_int(0, w - 1))) = 0;
      break;
    default:  // empty, or one pixel
      if (rng.bernoulli(0.5)) set(static_cast<int>(rng.uniform_int(0, w - 1)), 0);
  }
  return m;
}

// Whether the labels of two label images (CV_32S, the same size) are equal.
bool same_labels(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x)
      if (a.at<int>(y, x) != b.at<int>(y, x)) return false;
  return true;
}

// connected_components against cv::connectedComponents on 6000 random masks (1 x 1 to 97 x 71,
// single rows and columns a tenth of them), both connectivities, the masks' set value 1 or 255;
// a third of them views into a larger image at a random offset (a row step wider than the mask).
// Masks with components that the raster order of first pixels numbers differently from the 2 x 2
// block order occur (asserted), so a numbering by first pixel fails the 8-connected case.
TEST(Components, LabelsAreCvConnectedComponents) {
  tasc::Rng rng(2020);
  int block_order_differs = 0, several = 0;
  for (int trial = 0; trial < 6000; ++trial) {
    int w = static_cast<int>(rng.uniform_int(1, 97)), h = static_cast<int>(rng.uniform_int(1, 71));
    if (trial % 10 == 0) (rng.bernoulli(0.5) ? w : h) = 1;
    const std::uint8_t value = rng.bernoulli(0.2) ? 255 : 1;
    const cv::Mat drawn = random_mask(rng, w, h, trial % 5, value);
    cv::Mat mask = drawn;
    if (trial % 3 == 0) {  // a view: odd offsets, set pixels around it
      const int ox = static_cast<int>(rng.uniform_int(0, 5)),
                oy = static_cast<int>(rng.uniform_int(0, 5));
      cv::Mat big(h + oy + 3, w + ox + 9, CV_8U, cv::Scalar(value));
      drawn.copyTo(big(cv::Rect(ox, oy, w, h)));
      mask = big(cv::Rect(ox, oy, w, h));
    }
    for (int connectivity : {4, 8}) {
      cv::Mat want, got;
      const int n_want = cv::connectedComponents(mask, want, connectivity, CV_32S);
      const int n_got = pd::connected_components(mask, got, connectivity);
      ASSERT_EQ(n_got, n_want) << "trial " << trial << ", " << w << " x " << h << ", "
                               << connectivity << "-connected";
      ASSERT_TRUE(same_labels(got, want))
          << "trial " << trial << ", " << w << " x " << h << ", " << connectivity << "-connected";
      // The areas per label from the runs, against a count over the label image.
      const pd::MaskComponents c = pd::mask_components(mask, connectivity);
      ASSERT_EQ(c.n, n_want);
      std::vector<int> area(static_cast<std::size_t>(n_want), 0);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          if (want.at<int>(y, x) > 0) ++area[static_cast<std::size_t>(want.at<int>(y, x))];
      ASSERT_EQ(pd::component_areas(c.runs, c.label, c.n), area) << "trial " << trial;
      if (connectivity == 8 && n_want > 2) {
        ++several;
        // The labels in order of each component's first pixel (raster order) would differ.
        std::vector<int> seen;
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x) {
            const int l = want.at<int>(y, x);
            if (l > 0 && std::find(seen.begin(), seen.end(), l) == seen.end()) seen.push_back(l);
          }
        for (std::size_t k = 0; k < seen.size(); ++k)
          if (seen[k] != static_cast<int>(k) + 1) {
            ++block_order_differs;
            break;
          }
      }
    }
  }
  EXPECT_GT(several, 1500);
  EXPECT_GT(block_order_differs, 200);
}

// Larger masks (up to 640 x 480, OpenCV's parallel labelling's stripes when it has threads):
// 40 noise and shape masks, both connectivities.
TEST(Components, LabelsAreCvConnectedComponentsOnLargeMasks) {
  tasc::Rng rng(2021);
  for (int trial = 0; trial < 40; ++trial) {
    const int w = static_cast<int>(rng.uniform_int(200, 640)),
              h = static_cast<int>(rng.uniform_int(150, 480));
    const cv::Mat mask = random_mask(rng, w, h, trial % 3, 1);
    for (int connectivity : {4, 8}) {
      cv::Mat want, got;
      const int n_want = cv::connectedComponents(mask, want, connectivity, CV_32S);
      ASSERT_EQ(pd::connected_components(mask, got, connectivity), n_want) << "trial " << trial;
      ASSERT_TRUE(same_labels(got, want)) << "trial " << trial << ", " << connectivity;
    }
  }
}

// A label image (CV_32S) renumbered in the raster order of each label's first pixel (0 stays 0).
cv::Mat raster_numbered(const cv::Mat& labels, int n) {
  std::vector<int> rank(static_cast<std::size_t>(n), 0);
  int next = 1;
  cv::Mat out(labels.size(), CV_32S);
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x) {
      const int l = labels.at<int>(y, x);
      if (l > 0 && rank[static_cast<std::size_t>(l)] == 0)
        rank[static_cast<std::size_t>(l)] = next++;
      out.at<int>(y, x) = rank[static_cast<std::size_t>(l)];
    }
  return out;
}

// The label image of numbered runs on a w x h rectangle at (x_begin, y_begin) of the runs'
// coordinates (every run inside it, asserted by the caller).
cv::Mat runs_label_image(const std::vector<pd::MaskRun>& runs, const std::vector<int>& label,
                         int x_begin, int y_begin, int w, int h) {
  cv::Mat out(h, w, CV_32S, cv::Scalar(0));
  for (std::size_t r = 0; r < runs.size(); ++r)
    for (int x = runs[r].x0; x < runs[r].x1; ++x)
      out.at<int>(runs[r].y - y_begin, x - x_begin) = label[r];
  return out;
}

// joined_mask_runs on a sub-rectangle (x_begin, y_begin non-zero, as flat_colour_bars,
// enclosed_floors and largest_component call it) against cv::connectedComponents of the cropped
// mask, on 3000 random masks (up to 97 x 71) with set pixels around the rectangle, both
// connectivities: every run inside the rectangle, in mask coordinates; label_by_first_run's
// labels those of OpenCV's components in raster order of their first pixels (OpenCV's own
// numbering for 4-connectivity), their count and areas; number_components of the runs moved to
// the rectangle's origin OpenCV's labels. Rectangles at odd offsets occur (asserted).
TEST(Components, RunsOfASubRectangleAreItsComponents) {
  tasc::Rng rng(2022);
  int odd_offsets = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int W = static_cast<int>(rng.uniform_int(2, 97)),
              H = static_cast<int>(rng.uniform_int(2, 71));
    const std::uint8_t value = rng.bernoulli(0.2) ? 255 : 1;
    const cv::Mat mask = random_mask(rng, W, H, trial % 4, value);
    const int x_begin = static_cast<int>(rng.uniform_int(1, W - 1)),
              y_begin = static_cast<int>(rng.uniform_int(1, H - 1));
    const int x_end = static_cast<int>(rng.uniform_int(x_begin + 1, W)),
              y_end = static_cast<int>(rng.uniform_int(y_begin + 1, H));
    const int w = x_end - x_begin, h = y_end - y_begin;
    if (x_begin % 2 == 1 && y_begin % 2 == 1) ++odd_offsets;
    const cv::Mat crop = mask(cv::Rect(x_begin, y_begin, w, h));
    for (int connectivity : {4, 8}) {
      const std::string where = "trial " + std::to_string(trial) + ", (" + std::to_string(x_begin) +
                                ", " + std::to_string(y_begin) + ") " + std::to_string(w) + " x " +
                                std::to_string(h) + ", " + std::to_string(connectivity) +
                                "-connected";
      cv::Mat want;
      const int n_want = cv::connectedComponents(crop, want, connectivity, CV_32S);
      std::vector<pd::MaskRun> runs = pd::joined_mask_runs(
          mask.ptr<std::uint8_t>(0), mask.step[0], x_begin, y_begin, x_end, y_end, connectivity);
      for (const pd::MaskRun& run : runs)
        ASSERT_TRUE(run.y >= y_begin && run.y < y_end && run.x0 >= x_begin && run.x0 < run.x1 &&
                    run.x1 <= x_end)
            << where;
      std::vector<int> label;
      const int n = pd::label_by_first_run(runs, label);
      ASSERT_EQ(n, n_want) << where;
      const cv::Mat raster_want = raster_numbered(want, n_want);
      ASSERT_TRUE(same_labels(runs_label_image(runs, label, x_begin, y_begin, w, h), raster_want))
          << where;
      if (connectivity == 4) {
        ASSERT_TRUE(same_labels(raster_want, want)) << where;
      }
      std::vector<int> area(static_cast<std::size_t>(n_want), 0);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
          if (want.at<int>(y, x) > 0) ++area[static_cast<std::size_t>(want.at<int>(y, x))];
      // (number_components numbers a mask whose origin is the runs' origin: moved to the crop's.)
      for (pd::MaskRun& run : runs) run.y -= y_begin, run.x0 -= x_begin, run.x1 -= x_begin;
      ASSERT_EQ(pd::number_components(runs, connectivity, label), n_want) << where;
      ASSERT_TRUE(same_labels(runs_label_image(runs, label, 0, 0, w, h), want)) << where;
      ASSERT_EQ(pd::component_areas(runs, label, n_want), area) << where;
    }
  }
  EXPECT_GT(odd_offsets, 300);
}

}  // namespace
