// Connected components of 0/1 masks from their runs (union-find over each row's runs of set
// bytes), numbered as cv::connectedComponents numbers them. (Speed: OpenCV's labelling writes and
// reads a label per pixel, ~18 instructions a pixel; the masks here are long runs. It was called
// 47 times per grounding on table_e, 23.8 M instructions; callgrind, session 20.)
#include <algorithm>
#include <cstring>
#include <limits>
#include <opencv2/core.hpp>

#include "tasc/perception/perception_internal.hpp"

namespace tasc::perception_detail {

namespace {

// Appends row y's runs of set (non-zero) bytes in [xa, xb) of m (the row) to runs, skipping 8
// bytes at a time where they are all zero or all non-zero (skip_bytes).
void append_row_runs(const std::uint8_t* m, int y, int xa, int xb, std::vector<MaskRun>& runs) {
  for (int x = xa; x < xb;) {
    const int x0 = skip_bytes(m, x, xb, false);
    if (x0 == xb) return;
    x = skip_bytes(m, x0, xb, true);
    runs.push_back({y, x0, x, static_cast<int>(runs.size())});
  }
}

// A component's first 2 x 2 block in OpenCV's 8-connected scan order, (y / 2) * 2^32 + x / 2, of
// a run (its start's).
std::uint64_t first_block(const MaskRun& run) {
  return static_cast<std::uint64_t>(run.y >> 1) << 32 | static_cast<std::uint32_t>(run.x0 >> 1);
}

// The root of run r's component (path halving; the same find as region_segmentation.cpp's
// lowest_root, over the runs' own parent fields).
int run_root(std::vector<MaskRun>& runs, int r) {
  while (runs[static_cast<std::size_t>(r)].parent != r) {  // path halving
    MaskRun& run = runs[static_cast<std::size_t>(r)];
    run.parent = runs[static_cast<std::size_t>(run.parent)].parent;
    r = run.parent;
  }
  return r;
}

}  // namespace

int skip_bytes(const std::uint8_t* m, int x, int end, bool set) {
  constexpr std::uint64_t kOnes = 0x0101010101010101ULL, kHighs = 0x8080808080808080ULL;
  for (std::uint64_t word; x + 8 <= end; x += 8) {
    std::memcpy(&word, m + x, sizeof word);
    // Set: all eight bytes non-zero (a word has a zero byte iff (w - ones) & ~w & highs is
    // non-zero; masks set to 1 or to 255, as cv::compare writes them); clear: all zero.
    if (set ? ((word - kOnes) & ~word & kHighs) != 0 : word != 0) break;
  }
  while (x < end && (m[x] != 0) == set) ++x;
  return x;
}

std::vector<MaskRun> joined_mask_runs(const std::uint8_t* mask, std::size_t mask_step, int x_begin,
                                      int y_begin, int x_end, int y_end, int connectivity) {
  // Two runs of adjacent rows touch when their column ranges overlap, widened by one for
  // 8-connectivity (a diagonal neighbour).
  const int reach = connectivity == 8 ? 1 : 0;
  std::vector<MaskRun> runs;
  std::size_t above = 0, above_end = 0;  // the runs of row y - 1: [above, above_end)
  for (int y = y_begin; y < y_end; ++y) {
    const std::size_t begin = runs.size();
    append_row_runs(mask + static_cast<std::size_t>(y) * mask_step, y, x_begin, x_end, runs);
    if (above_end > above && runs[above].y + 1 == y) {
      std::size_t q = above;
      for (std::size_t r = begin; r < runs.size(); ++r) {
        const int x0 = runs[r].x0 - reach, x1 = runs[r].x1 + reach;
        while (q < above_end && runs[q].x1 <= x0) ++q;  // ends left of r's reach
        for (std::size_t k = q; k < above_end && runs[k].x0 < x1; ++k) {
          const int a = run_root(runs, static_cast<int>(r)),
                    b = run_root(runs, static_cast<int>(k));
          if (a != b) runs[static_cast<std::size_t>(std::max(a, b))].parent = std::min(a, b);
        }
      }
    }
    above = begin;
    above_end = runs.size();
  }
  return runs;
}

int label_by_first_run(std::vector<MaskRun>& runs, std::vector<int>& label) {
  label.assign(runs.size(), 0);
  int n = 1;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const auto root = static_cast<std::size_t>(run_root(runs, static_cast<int>(r)));
    label[r] = root == r ? n++ : label[root];  // (root <= r: labelled already)
  }
  return n;
}

// OpenCV's union-find keeps the smaller provisional label as a component's root and numbers the
// roots in order, so a component's label follows the first provisional label it got: where its
// scan first meets it. With 4-connectivity (CCL_DEFAULT: Spaghetti4C, as OpenCV 4.6's
// imgproc.hpp documents it) the labels follow the raster order of the components' first pixels:
// the component's first run, its root here (the smaller index is the root); test_components.cpp
// checks that numbering against cv::connectedComponents. With 8-connectivity (Spaghetti) it
// scans 2 x 2 blocks in raster order of the blocks: the component's first block, the least over
// its runs (every set pixel of a block is 8-adjacent to the others, so no two components share a
// block).
int number_components(std::vector<MaskRun>& runs, int connectivity, std::vector<int>& label) {
  const int n = label_by_first_run(runs, label);
  if (connectivity != 8 || n <= 2) return n;
  std::vector<std::uint64_t> block(static_cast<std::size_t>(n),
                                   std::numeric_limits<std::uint64_t>::max());
  for (std::size_t r = 0; r < runs.size(); ++r) {
    std::uint64_t& b = block[static_cast<std::size_t>(label[r])];
    b = std::min(b, first_block(runs[r]));
  }
  std::vector<int> order(static_cast<std::size_t>(n - 1));
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k) + 1;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return block[static_cast<std::size_t>(a)] < block[static_cast<std::size_t>(b)];
  });
  std::vector<int> rank(static_cast<std::size_t>(n), 0);
  for (std::size_t k = 0; k < order.size(); ++k)
    rank[static_cast<std::size_t>(order[k])] = static_cast<int>(k) + 1;
  for (int& l : label) l = rank[static_cast<std::size_t>(l)];
  return n;
}

std::vector<int> component_areas(const std::vector<MaskRun>& runs, const std::vector<int>& label,
                                 int n) {
  std::vector<int> area(static_cast<std::size_t>(n), 0);
  for (std::size_t r = 0; r < runs.size(); ++r)
    area[static_cast<std::size_t>(label[r])] += runs[r].x1 - runs[r].x0;
  return area;
}

MaskComponents mask_components(const cv::Mat& mask, int connectivity) {
  MaskComponents c;
  c.runs = joined_mask_runs(mask.ptr<std::uint8_t>(0), mask.step[0], 0, 0, mask.cols, mask.rows,
                            connectivity);
  c.n = number_components(c.runs, connectivity, c.label);
  return c;
}

void label_image(const MaskComponents& c, int rows, int cols, cv::Mat& labels) {
  labels.create(rows, cols, CV_32S);
  labels.setTo(0);
  for (std::size_t r = 0; r < c.runs.size(); ++r) {
    const MaskRun& run = c.runs[r];
    std::fill(labels.ptr<int>(run.y) + run.x0, labels.ptr<int>(run.y) + run.x1, c.label[r]);
  }
}

int connected_components(const cv::Mat& mask, cv::Mat& labels, int connectivity) {
  const MaskComponents c = mask_components(mask, connectivity);
  label_image(c, mask.rows, mask.cols, labels);
  return c.n;
}

}  // namespace tasc::perception_detail
