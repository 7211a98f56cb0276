// The named stages of ground_objects' geometric path (valid pixels, candidate pixels, clusters,
// merge, fragments, filter, label), each on a hand-made organized cloud whose answer is known in
// closed form: a camera looking straight down at a table 1 m away, boxes standing on it.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <utility>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "organized_grid.hpp"
#include "support/test_support.hpp"
#include "tasc/core/cpu_features.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/perception/perception_internal.hpp"

namespace {

using tasc::GroundingOptions;
using tasc::PointCloud;
using tasc::test::kF;
using tasc::test::kH;
using tasc::test::kW;
namespace pd = tasc::perception_detail;

constexpr double kTableZ = 1.0;

// The table z = 1 m seen from above: n_cam = (0, 0, -1) toward the camera, d = 1, so the height
// of a camera point above it is 1 - z. Its region (and hull) is the whole image unless `hull_u1`
// cuts the table at that column.
pd::CameraPlane table_plane(const PointCloud& c, int hull_u1 = kW - 1) {
  pd::CameraPlane p;
  p.n_cam = Eigen::Vector3d(0, 0, -1);
  p.d = kTableZ;
  p.table_px.assign(static_cast<std::size_t>(kW * kH), 0);
  p.hull_mask.assign(static_cast<std::size_t>(kW * kH), 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u <= hull_u1; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * kW + u);
      p.hull_mask[i] = 1;
      p.table_px[i] = std::isfinite(c.points(2, static_cast<Eigen::Index>(i))) &&
                      std::abs(c.points(2, static_cast<Eigen::Index>(i)) - kTableZ) < 1e-9;
    }
  p.hull_px = {{0, 0},
               {static_cast<double>(hull_u1), 0},
               {static_cast<double>(hull_u1), kH - 1.0},
               {0, kH - 1.0}};
  return p;
}

tasc::Scene scene_of(const PointCloud&) {
  tasc::Scene s;
  s.camera = tasc::test::grid_camera();
  return s;
}

bool in_rect(int u, int v, int u0, int v0, int u1, int v1) {
  return u >= u0 && u <= u1 && v >= v0 && v <= v1;
}

std::uint32_t px(int u, int v) { return static_cast<std::uint32_t>(v * kW + u); }

// The label image of a hand-made scene: shape(u, v) per pixel (-1: no object).
template <class Shape>
std::vector<int> label_image(const Shape& shape) {
  std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) labels[px(u, v)] = shape(u, v);
  return labels;
}

// The cloud of a hand-made scene: the table where shape(u, v) < 0, else object k = shape(u, v)
// standing height_m(k) above it.
template <class Shape, class Height>
PointCloud box_cloud(const Shape& shape, const Height& height_m) {
  return tasc::test::organized_cloud([&](int u, int v) {
    const int k = shape(u, v);
    return k < 0 ? kTableZ : kTableZ - height_m(k);
  });
}

// The pixel counts of the clusters a merge left non-empty, ascending.
std::vector<std::size_t> sorted_sizes(const std::vector<pd::PixelCluster>& clusters) {
  std::vector<std::size_t> sizes;
  for (const pd::PixelCluster& cl : clusters)
    if (!cl.pixels.empty()) sizes.push_back(cl.pixels.size());
  std::sort(sizes.begin(), sizes.end());
  return sizes;
}

}  // namespace

TEST(GroundingStages, ValidPixelsAreTheDepthReadings) {
  // Every 7th pixel has no reading.
  const PointCloud c =
      tasc::test::organized_cloud([](int u, int v) { return (u + 3 * v) % 7 == 0 ? 0.0 : 0.8; });
  const std::vector<std::uint8_t> valid = pd::valid_pixels(c);
  ASSERT_EQ(valid.size(), static_cast<std::size_t>(kW * kH));
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      EXPECT_EQ(valid[static_cast<std::size_t>(v * kW + u)] != 0, (u + 3 * v) % 7 != 0);
}

TEST(GroundingStages, CandidatesStandOnTheTableBetweenTheHeightLimits) {
  // A 5 cm box at u 20..39, a 3 mm sticker (below min height) at u 60..69, a 5 cm box at
  // u 100..109 beyond the table's hull (cut at u = 89): only the first box is a candidate.
  const PointCloud c = tasc::test::organized_cloud([](int u, int v) {
    if (in_rect(u, v, 20, 30, 39, 49)) return kTableZ - 0.05;
    if (in_rect(u, v, 60, 30, 69, 49)) return kTableZ - 0.003;
    if (in_rect(u, v, 100, 30, 109, 49)) return kTableZ - 0.05;
    return kTableZ;
  });
  pd::CameraPlane plane = table_plane(c, 89);
  for (int v = 0; v < kH; ++v)
    for (int u = 90; u < kW; ++u) plane.table_px[static_cast<std::size_t>(v * kW + u)] = 0;
  GroundingOptions o;
  const pd::CandidatePixels cand =
      pd::candidate_pixels(scene_of(c), c, pd::valid_pixels(c), plane, o.min_height_m, o);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      EXPECT_EQ(cand.candidate[static_cast<std::size_t>(v * kW + u)] != 0,
                in_rect(u, v, 20, 30, 39, 49))
          << u << "," << v;
}

TEST(GroundingStages, ClustersCarryBoxTopAreaAndFootprint) {
  // Label 0: a 10 x 10 px patch 4 cm above the table (z = 0.96); label 1: 5 px (a fragment).
  const PointCloud c = tasc::test::organized_cloud([](int, int) { return kTableZ - 0.04; });
  std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
  for (int v = 10; v < 20; ++v)
    for (int u = 30; u < 40; ++u) labels[px(u, v)] = 0;
  for (int u = 70; u < 75; ++u) labels[px(u, 50)] = 1;
  const pd::CameraPlane plane = table_plane(c);
  const pd::TableGeometry t(c, plane, tasc::test::grid_camera());
  const pd::ClusterSet set = pd::make_clusters(labels, t, 50);
  ASSERT_EQ(set.clusters.size(), 1u);
  ASSERT_EQ(set.fragments.size(), 1u);
  EXPECT_EQ(set.fragments[0].size(), 5u);
  const pd::PixelCluster& cl = set.clusters[0];
  EXPECT_EQ(cl.pixels.size(), 100u);
  EXPECT_EQ(cl.box_px, Eigen::Vector4d(30, 10, 39, 19));
  EXPECT_NEAR(cl.top_m, 0.04, 1e-12);
  const double z = kTableZ - 0.04;
  EXPECT_NEAR(cl.area_m2, 100 * (z / kF) * (z / kF), 1e-15);
  // Footprint: the patch's points on the table plane span 9 pixel pitches (z / f) per side.
  const double side = 9 * z / kF;
  EXPECT_NEAR(cl.footprint_box(2) - cl.footprint_box(0), side, 1e-9);
  EXPECT_NEAR(cl.footprint_box(3) - cl.footprint_box(1), side, 1e-9);
}

// Base 20 x 20 px at 5 cm, a 6 x 6 px block on it at 8 cm, and a 10 x 10 px box at 12 cm whose
// left column is box_u0 (41: a 1 px image gap to the base; 40: touching it in the image); labels
// 0 base, 1 block, 2 box.
struct BlockOnBase {
  PointCloud cloud;
  std::vector<int> labels;
  pd::CameraPlane plane;
};
BlockOnBase block_on_base_beside_box(int box_u0) {
  const int box_u1 = box_u0 + 9;
  const auto shape = [&](int u, int v) {
    if (in_rect(u, v, 27, 27, 32, 32)) return 1;
    if (in_rect(u, v, 20, 20, 39, 39)) return 0;
    if (in_rect(u, v, box_u0, 20, box_u1, 29)) return 2;
    return -1;
  };
  constexpr double kHeight_m[3] = {0.05, 0.08, 0.12};
  BlockOnBase s;
  s.cloud = box_cloud(shape, [&](int k) { return kHeight_m[k]; });
  s.labels = label_image(shape);
  s.plane = table_plane(s.cloud);
  return s;
}

TEST(GroundingStages, MergeJoinsAStackedPieceButNotANeighbour) {
  // Base 20 x 20 px at 5 cm; a 6 x 6 px block on top of it (8 cm: inside its footprint); a
  // 10 x 10 px box beside it (disjoint footprint, 1 px gap in the image, > merge_gap_m in 3-D
  // because of its height).
  const BlockOnBase scene = block_on_base_beside_box(41);
  const pd::TableGeometry t(scene.cloud, scene.plane, tasc::test::grid_camera());
  pd::ClusterSet set = pd::make_clusters(scene.labels, t, 10);
  ASSERT_EQ(set.clusters.size(), 3u);
  GroundingOptions o;
  pd::merge_pieces(set.clusters, t, o);
  EXPECT_EQ(sorted_sizes(set.clusters),
            (std::vector<std::size_t>{100, 400}));  // base + block (364 + 36), box apart
  for (const pd::PixelCluster& cl : set.clusters) {
    if (cl.pixels.size() == 400) {
      EXPECT_NEAR(cl.top_m, 0.08, 1e-12);
    }
  }
}

// The fragments' scene: a cluster at 5 cm (label 0, u/v 20..29), fragment 1 2 px to its right
// at the same depth, fragment 2 2 px below it 3 cm higher (a depth step); with far_box, a second
// box at 5 cm far from them (label 3, u 50..59, v 20..29).
struct FragmentsScene {
  PointCloud cloud;
  std::vector<int> labels;
};
FragmentsScene fragments_scene(bool far_box) {
  const auto in_far_box = [far_box](int u, int v) {
    return far_box && in_rect(u, v, 50, 20, 59, 29);
  };
  FragmentsScene s{
      tasc::test::organized_cloud([&](int u, int v) {
        if (in_rect(u, v, 20, 20, 29, 29) || in_rect(u, v, 32, 24, 33, 25) || in_far_box(u, v))
          return kTableZ - 0.05;
        if (in_rect(u, v, 24, 32, 25, 33)) return kTableZ - 0.08;
        return kTableZ;
      }),
      std::vector<int>(static_cast<std::size_t>(kW * kH), -1)};
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      if (in_rect(u, v, 20, 20, 29, 29)) s.labels[px(u, v)] = 0;
      if (in_rect(u, v, 32, 24, 33, 25)) s.labels[px(u, v)] = 1;
      if (in_rect(u, v, 24, 32, 25, 33)) s.labels[px(u, v)] = 2;
      if (in_far_box(u, v)) s.labels[px(u, v)] = 3;
    }
  return s;
}

TEST(GroundingStages, FragmentsJoinOnlyTheSameSurface) {
  // Fragment 1 (on the cluster's surface) joins; fragment 2 (a depth step off) does not.
  const FragmentsScene scene = fragments_scene(false);
  const PointCloud& c = scene.cloud;
  const std::vector<int>& labels = scene.labels;
  const pd::CameraPlane plane = table_plane(c);
  const pd::TableGeometry t(c, plane, tasc::test::grid_camera());
  pd::ClusterSet set = pd::make_clusters(labels, t, 50);
  ASSERT_EQ(set.clusters.size(), 1u);
  ASSERT_EQ(set.fragments.size(), 2u);
  GroundingOptions o;
  pd::absorb_fragments(set, t, o);
  const pd::PixelCluster& cl = set.clusters[0];
  EXPECT_EQ(cl.pixels.size(), 104u);
  EXPECT_TRUE(std::is_sorted(cl.pixels.begin(), cl.pixels.end()));
  EXPECT_EQ(cl.box_px, Eigen::Vector4d(20, 20, 33, 29));
  EXPECT_TRUE(set.fragments[0].empty());
  EXPECT_EQ(set.fragments[1].size(), 4u);
  o.fragment_link_radius_px = 0;  // off: fragments are never joined
  pd::ClusterSet again = pd::make_clusters(labels, t, 50);
  pd::absorb_fragments(again, t, o);
  EXPECT_EQ(again.clusters[0].pixels.size(), 100u);
}

TEST(GroundingStages, FragmentsCarryTheirColourCutToTheClusterTheyJoin) {
  // The scene of FragmentsJoinOnlyTheSameSurface (cluster 0 at 5 cm, fragment 1 2 px to its right
  // on its surface, fragment 2 a depth step off) and a second box at 5 cm far from them (label 3,
  // u 50..59, v 20..29). split_colour_modes cut one segment (3) into labels 3 and 1: fragment 1
  // and box 3 are two objects by their colours. Fragment 1 joins cluster 0 (absorb_fragments), so
  // cluster 0 now holds cut object (3, 1), which a cut parted from box 3: the later joins must see
  // it (apart_by_colour_cut). With a cut of its own (label 0 cut from segment 0), cluster 0 holds
  // both, sorted. Fragment 2 stays with its cut.
  const FragmentsScene scene = fragments_scene(true);
  const PointCloud& c = scene.cloud;
  const std::vector<int>& labels = scene.labels;
  const pd::CameraPlane plane = table_plane(c);
  const pd::TableGeometry t(c, plane, tasc::test::grid_camera());
  const GroundingOptions o;
  using Cuts = std::vector<pd::ColourCutObject>;
  const auto after = [&](const std::vector<int>& cut_per_label) {
    pd::ClusterSet set = pd::make_clusters(labels, t, 50, &cut_per_label);
    EXPECT_EQ(set.clusters.size(), 2u);
    EXPECT_EQ(set.fragments.size(), 2u);
    pd::absorb_fragments(set, t, o);
    EXPECT_EQ(set.clusters[0].pixels.size(), 104u);  // fragment 1 joined, as without cuts
    EXPECT_TRUE(set.fragments[0].empty());
    EXPECT_EQ(set.fragments[1].size(), 4u);
    return set;
  };
  const pd::ClusterSet one = after({-1, 3, 9, 3});
  EXPECT_EQ(one.clusters[0].colour_cuts, (Cuts{{3, 1}}));
  EXPECT_EQ(one.clusters[1].colour_cuts, (Cuts{{3, 3}}));
  EXPECT_TRUE(pd::apart_by_colour_cut(one.clusters[0], one.clusters[1]));
  EXPECT_EQ(one.fragment_cuts[1], (Cuts{{9, 2}}));  // the fragment left keeps its own
  const pd::ClusterSet both = after({0, 3, -1, 3});
  EXPECT_EQ(both.clusters[0].colour_cuts, (Cuts{{0, 0}, {3, 1}}));
  EXPECT_TRUE(pd::apart_by_colour_cut(both.clusters[0], both.clusters[1]));
  // Without cuts nothing is apart.
  const pd::ClusterSet none = after({-1, -1, -1, -1});
  EXPECT_TRUE(none.clusters[0].colour_cuts.empty());
  EXPECT_FALSE(pd::apart_by_colour_cut(none.clusters[0], none.clusters[1]));
}

TEST(GroundingStages, ThinObjectsAreColourRidgesWithACore) {
  // Heights above the table with a table noise of 2 mm (core from max(4 mm, 2 x 2 mm), flanks
  // from 1 x 2 mm, within thin_flank_px = 6 steps of a core): A, a marker's blurred ridge, not
  // table-coloured: a 3 px core 6 mm high between 3 mm flanks 2 px wide; F, A's flank running on
  // below its end for 10 rows (its first 6 rows are within 6 steps of the core); B, a stain not of
  // the table's colour, 3 mm high (no core); C, a ridge like A but of the table's colour; D, a 3 mm
  // flank pixel column next to A but table-coloured; E, a 3 mm column next to A that is not of the
  // table region (a standing object's side). Only A and F's first 6 rows are thin.
  const std::size_t n = static_cast<std::size_t>(kW * kH);
  std::vector<double> h(n, 0.0);
  std::vector<float> colour_d2(n, 1.0f);  // 1 sigma: the table's colour
  std::vector<std::uint8_t> valid(n, 1), table(n, 1);
  auto a_core = [](int u, int v) { return in_rect(u, v, 20, 10, 22, 69); };
  auto a_all = [](int u, int v) { return in_rect(u, v, 18, 10, 24, 69); };
  auto f_joined = [](int u, int v) { return in_rect(u, v, 18, 70, 24, 75); };
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const std::size_t i = px(u, v);
      if (a_all(u, v)) h[i] = a_core(u, v) ? 0.006 : 0.003, colour_d2[i] = 36.0f;
      if (in_rect(u, v, 18, 70, 24, 79)) h[i] = 0.003, colour_d2[i] = 36.0f;  // F
      if (in_rect(u, v, 50, 10, 60, 69)) h[i] = 0.003, colour_d2[i] = 36.0f;  // B
      if (in_rect(u, v, 80, 10, 86, 69)) h[i] = in_rect(u, v, 82, 10, 84, 69) ? 0.006 : 0.003;
      if (in_rect(u, v, 25, 10, 25, 69)) h[i] = 0.003;  // D: table-coloured
      if (in_rect(u, v, 17, 10, 17, 69)) h[i] = 0.003, colour_d2[i] = 36.0f, table[i] = 0;  // E
    }
  GroundingOptions o;
  o.thin_min_height_m = 0.004;
  o.thin_flank_noise_factor = 1.0;
  o.thin_flank_px = 6;
  const std::vector<std::uint8_t> thin =
      pd::thin_object_pixels(h, valid, table, colour_d2, kW, 0.002, o);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      EXPECT_EQ(thin[px(u, v)] != 0, a_all(u, v) || f_joined(u, v)) << u << "," << v;
  // Without flanks only the core is thin (the rule before the hysteresis).
  o.thin_flank_noise_factor = 0.0;
  const std::vector<std::uint8_t> core =
      pd::thin_object_pixels(h, valid, table, colour_d2, kW, 0.002, o);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) EXPECT_EQ(core[px(u, v)] != 0, a_core(u, v)) << u << "," << v;
}

TEST(GroundingStages, FlatColourBarsAreSolidBarsLyingAlone) {
  // The table seen from 1 m (1 px = 1/600 m = 1.67 mm on it), all of it table region with the
  // table's colour (1 sigma) except: A, a solid bar of another colour 10 x 60 px (16.7 x 100 mm,
  // aspect 6) lying alone; B, the same bar with a candidate 10 x 20 px box next to it (an
  // object's fringe or shadow); C, a 20 x 20 px square (aspect 1); D, a line 3 px wide (5 mm,
  // narrower than min_object_width_m); E, a checkerboard 16 x 80 px, one component through its
  // corners but filling half of its rectangle (print, grain). Only A is a flat colour bar.
  // Then G, A's outline as 10 x 2 px pieces a row apart, each under min_cluster_px: none.
  const PointCloud c = tasc::test::organized_cloud([](int, int) { return kTableZ; });
  const pd::CameraPlane plane = table_plane(c);
  const std::size_t n = static_cast<std::size_t>(kW * kH);
  std::vector<float> colour_d2(n, 1.0f);
  std::vector<std::uint8_t> cand(n, 0);
  auto a = [](int u, int v) { return in_rect(u, v, 5, 5, 14, 64); };
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const std::size_t i = px(u, v);
      const bool checker = in_rect(u, v, 95, 5, 110, 84) && (u + v) % 2 == 0;
      if (a(u, v) || in_rect(u, v, 25, 5, 34, 64) || in_rect(u, v, 50, 5, 69, 24) ||
          in_rect(u, v, 80, 5, 82, 64) || checker)
        colour_d2[i] = 36.0f;
      if (in_rect(u, v, 35, 20, 44, 39)) cand[i] = 1;  // B's neighbour
    }
  tasc::Scene s = scene_of(c);
  const pd::TableGeometry t(c, plane, s.camera);
  GroundingOptions o;
  ASSERT_GE(10.0 / kF, o.min_object_width_m);  // A is wide enough, D (3 px) is not
  ASSERT_LT(3.0 / kF, o.min_object_width_m);
  const std::vector<std::uint8_t> table_px(plane.table_px.begin(), plane.table_px.end());
  std::vector<std::uint8_t> table_only = table_px;
  for (std::size_t i = 0; i < n; ++i)
    if (cand[i]) table_only[i] = 0;  // a candidate is not table region
  const std::vector<std::uint8_t> bars =
      pd::flat_colour_bars(cand, tasc::test::finite_mask(c), table_only, colour_d2, t, o);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) EXPECT_EQ(bars[px(u, v)] != 0, a(u, v)) << u << "," << v;
  // G: A's shape as pieces too small to be clusters is no bar; off (aspect 0): nothing.
  std::vector<float> pieces(n, 1.0f);
  for (int v = 5; v <= 64; ++v)
    for (int u = 5; u <= 14; ++u)
      if (v % 3 != 0) pieces[px(u, v)] = 36.0f;  // 10 x 2 px pieces, rows apart
  const std::vector<std::uint8_t> none =
      pd::flat_colour_bars(cand, tasc::test::finite_mask(c), table_only, pieces, t, o);
  EXPECT_EQ(std::count(none.begin(), none.end(), std::uint8_t{1}), 0);
  // Noise specks: candidates of fewer than min_cluster_px pixels beside A (one pixel touching it,
  // a 3 x 3 speck a pixel away) are no object it adjoins; A is still a bar (B's 200 px neighbour
  // still is one).
  std::vector<std::uint8_t> specked = cand, specked_table = table_only;
  for (int v = 40; v <= 42; ++v)
    for (int u = 16; u <= 18; ++u) specked[px(u, v)] = 1;
  specked[px(15, 30)] = 1;
  for (std::size_t i = 0; i < n; ++i)
    if (specked[i]) specked_table[i] = 0;
  ASSERT_LT(9, o.min_cluster_px);
  const std::vector<std::uint8_t> with_specks =
      pd::flat_colour_bars(specked, tasc::test::finite_mask(c), specked_table, colour_d2, t, o);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      EXPECT_EQ(with_specks[px(u, v)] != 0, a(u, v)) << "specks " << u << "," << v;
  o.flat_bar_min_aspect = 0.0;
  const std::vector<std::uint8_t> off =
      pd::flat_colour_bars(cand, tasc::test::finite_mask(c), table_only, colour_d2, t, o);
  EXPECT_EQ(std::count(off.begin(), off.end(), std::uint8_t{1}), 0);
}

TEST(GroundingStages, FlatColourBarsFootprintIsOnThePlaneWhateverTheDepthNoise) {
  // Bar A of the test above (10 x 60 px, 16.7 x 100 mm on the table 1 m away: aspect 6) whose
  // depth readings are off along their lines of sight, alternately 25 cm nearer and farther by
  // column (a stereo camera's depth error moves a point along its ray): the points' feet on the
  // table spread across the bar by 0.25 m x (u - cx) / f, 19-23 mm on either side at its columns,
  // so their rectangle is about 60 mm wide (aspect under 2). The bar's pixels are still table
  // region (the caller's mask says so), and where their rays meet the plane is the bar itself.
  auto a = [](int u, int v) { return in_rect(u, v, 5, 5, 14, 64); };
  const PointCloud c = tasc::test::organized_cloud(
      [&](int u, int v) { return a(u, v) ? kTableZ + (u % 2 == 0 ? 0.25 : -0.25) : kTableZ; });
  const pd::CameraPlane plane = table_plane(c);
  const std::size_t n = static_cast<std::size_t>(kW * kH);
  std::vector<float> colour_d2(n, 1.0f);
  std::vector<std::uint8_t> table_px(n, 1), cand(n, 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      if (a(u, v)) colour_d2[px(u, v)] = 36.0f;
  tasc::Scene s = scene_of(c);
  const pd::TableGeometry t(c, plane, s.camera);
  // The points' feet: far wider than the bar (the rule before this one would find no bar).
  double across_m = 0.0;  // the largest distance between the feet of one row's pixels
  for (int u = 5; u <= 14; ++u)
    for (int w = 5; w <= 14; ++w)
      across_m = std::max(across_m, (t.on_table(px(u, 30)) - t.on_table(px(w, 30))).norm());
  ASSERT_GT(across_m, 0.04);
  const GroundingOptions o;
  const std::vector<std::uint8_t> bars =
      pd::flat_colour_bars(cand, tasc::test::finite_mask(c), table_px, colour_d2, t, o);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) EXPECT_EQ(bars[px(u, v)] != 0, a(u, v)) << u << "," << v;
}

TEST(GroundingStages, RayOnTableIsWhereTheLineOfSightMeetsThePlane) {
  // An oblique table (normal 40 degrees from the optical axis, 0.8 m from the camera centre) and
  // points on each pixel's ray nearer or farther than the table: ray_on_table is the same foot for
  // all of them, the one found by bisection of the height along the ray (a second algorithm), and
  // on_table of the point on the plane itself; on_table of the off-plane points is not.
  const double tilt = 40.0 * tasc::kPi / 180.0;
  pd::CameraPlane plane;
  plane.n_cam = Eigen::Vector3d(0.0, -std::sin(tilt), -std::cos(tilt));
  plane.d = 0.8;
  const tasc::Scene s = scene_of(tasc::test::organized_cloud([](int, int) { return 1.0; }));
  const Eigen::Matrix3d K = s.camera.K;
  auto ray = [&](int u, int v) {
    return Eigen::Vector3d((u - K(0, 2)) / K(0, 0), (v - K(1, 2)) / K(1, 1), 1.0);
  };
  // Depth of pixel (u, v)'s plane point by bisection of n . (z ray) + d on [0.1, 10] m.
  auto plane_depth = [&](int u, int v) {
    double lo = 0.1, hi = 10.0;
    for (int k = 0; k < 64; ++k) {  // 10 m / 2^64: below a double's resolution at 1 m
      const double mid = 0.5 * (lo + hi);
      (plane.n_cam.dot(mid * ray(u, v)) + plane.d > 0.0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  for (const auto& [offset_m, off_plane] :
       {std::pair{-0.05, true}, std::pair{0.0, false}, std::pair{0.03, true}}) {
    const PointCloud c =
        tasc::test::organized_cloud([&](int u, int v) { return plane_depth(u, v) + offset_m; });
    const PointCloud on = tasc::test::organized_cloud(plane_depth);
    const pd::TableGeometry t(c, plane, s.camera), t_on(on, plane, s.camera);
    for (const auto& [u, v] : {std::pair{0, 0}, std::pair{60, 50}, std::pair{119, 99}}) {
      const Eigen::Vector2d foot = t.ray_on_table(px(u, v));
      EXPECT_NEAR(std::abs(t_on.height_m(px(u, v))), 0.0, 1e-9);
      EXPECT_NEAR((foot - t_on.on_table(px(u, v))).norm(), 0.0, 1e-9) << u << "," << v;
      if (off_plane) {
        EXPECT_GT((t.on_table(px(u, v)) - foot).norm(), 0.01);
      }
    }
  }
}

TEST(GroundingStages, LyingColourBarIsAFlatBarOfObjectColour) {
  // The table seen from 1 m (1 px = 1.67 mm on it) and four clusters on it: A, a bar 10 x 50 px
  // (15 mm between its outer pixel centres across, 82 mm along: aspect 5.4) 15 mm high, of
  // another colour than the table's (6 sigma); C, the same footprint 60 mm high (a standing slab,
  // or a strip of a standing object's face); D, a 20 x 20 px square 15 mm high (aspect 1); E, a
  // checkerboard bar 16 x 80 px 15 mm high (one cluster filling half of its rectangle). Only A is
  // a lying bar: its top (15 mm) is within its width (15 mm) plus min_height_m; C's is not. A of
  // the table's colour (1 sigma) is no bar either; nor is anything with the cue off.
  auto a = [](int u, int v) { return in_rect(u, v, 5, 5, 14, 54); };
  auto c_slab = [](int u, int v) { return in_rect(u, v, 25, 5, 34, 54); };
  auto d = [](int u, int v) { return in_rect(u, v, 45, 5, 64, 24); };
  auto e = [](int u, int v) { return in_rect(u, v, 80, 5, 95, 84) && (u + v) % 2 == 0; };
  const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
    if (c_slab(u, v)) return kTableZ - 0.060;
    return a(u, v) || d(u, v) || e(u, v) ? kTableZ - 0.015 : kTableZ;
  });
  const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
  auto cluster = [&](auto in) {
    std::vector<std::uint32_t> pixels;
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u)
        if (in(u, v)) pixels.push_back(px(u, v));
    return pd::cluster_of(pixels, t);
  };
  const std::size_t n = static_cast<std::size_t>(kW * kH);
  std::vector<float> object_colour(n, 36.0f), table_colour(n, 1.0f);
  GroundingOptions o;
  ASSERT_GE(9.0 / kF, o.min_object_width_m);  // A's width between pixel centres
  ASSERT_LE(0.015, 9.0 / kF * (1.0 - 0.015) + o.min_height_m);
  ASSERT_GT(0.060, 9.0 / kF + o.min_height_m);
  EXPECT_TRUE(pd::lying_colour_bar(cluster(a), object_colour, t, o));
  EXPECT_FALSE(pd::lying_colour_bar(cluster(a), table_colour, t, o));
  EXPECT_FALSE(pd::lying_colour_bar(cluster(c_slab), object_colour, t, o));
  EXPECT_FALSE(pd::lying_colour_bar(cluster(d), object_colour, t, o));
  EXPECT_FALSE(pd::lying_colour_bar(cluster(e), object_colour, t, o));
  EXPECT_FALSE(pd::lying_colour_bar(cluster(a), {}, t, o));  // no colour
  o.flat_bar_min_aspect = 0.0;
  EXPECT_FALSE(pd::lying_colour_bar(cluster(a), object_colour, t, o));
}

TEST(GroundingStages, RegionSplitCutsAFaceAtAConcaveCrease) {
  // Seen from 1 m, two planes sloping at 45 degrees (1 px = 1/600 m across, 1/600 m of height per
  // px) across the image, of which a 100 x 80 px rectangle is candidates: a valley (the two meet
  // at a concave crease at u = 60, as a can's lid meets the box face behind it) and a ridge (a
  // convex edge, as a box's top meets its side). The depth is continuous (1.7 mm per px, under the
  // 2 % + 4 mm step), so the whole surface is one seed piece and one watershed region; without
  // colour nothing else parts it. Cut at the crease, the valley's two faces (each about 50 x 80
  // px, 100 cm^2) are two regions, and LCCP does not join them (90 degrees, concave): two
  // segments, parted at u = 60. The ridge stays one segment (no concave crease), and so does the
  // valley with the cut off, without a camera (no visible areas) or with faces under the minimum
  // visible area.
  auto surface = [](bool valley) {
    return tasc::test::organized_cloud([valley](int u, int) {
      const double slope = std::abs(u - 60) / kF;
      return kTableZ - (valley ? 0.02 + slope : 0.12 - slope);
    });
  };
  std::vector<std::uint8_t> cand(static_cast<std::size_t>(kW * kH), 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) cand[px(u, v)] = in_rect(u, v, 10, 10, 109, 89);
  GroundingOptions o;
  o.object_split = tasc::ObjectSplit::kWatershedLccp;
  const tasc::CameraModel camera = tasc::test::grid_camera();
  // The segment labels of the left (u <= 50) and right (u >= 70) faces, each one label.
  auto faces = [&](const PointCloud& c, const GroundingOptions& opt, const tasc::CameraModel* cam) {
    const std::vector<int> labels = pd::segment_regions(c, nullptr, cand, cand, {}, opt, {}, cam);
    std::array<std::set<int>, 2> side;
    for (int v = 12; v <= 87; ++v)
      for (int u = 12; u <= 107; ++u)
        if (u <= 50 || u >= 70) side[u >= 70 ? 1 : 0].insert(labels[px(u, v)]);
    EXPECT_EQ(side[0].size(), 1u);
    EXPECT_EQ(side[1].size(), 1u);
    EXPECT_EQ(side[0].count(-1), 0u);
    return std::pair{*side[0].begin(), *side[1].begin()};
  };
  ASSERT_GT(o.crease_angle_deg, 0.0);
  ASSERT_LT(o.crease_angle_deg, 90.0);
  const auto [left, right] = faces(surface(true), o, &camera);
  EXPECT_NE(left, right);
  const auto [ridge_l, ridge_r] = faces(surface(false), o, &camera);
  EXPECT_EQ(ridge_l, ridge_r);
  const auto [nocam_l, nocam_r] = faces(surface(true), o, nullptr);
  EXPECT_EQ(nocam_l, nocam_r);
  GroundingOptions off = o;
  off.crease_angle_deg = 0.0;
  const auto [off_l, off_r] = faces(surface(true), off, &camera);
  EXPECT_EQ(off_l, off_r);
  GroundingOptions big = o;
  big.min_visible_area_m2 = 0.02;  // 200 cm^2: more than a face
  const auto [big_l, big_r] = faces(surface(true), big, &camera);
  EXPECT_EQ(big_l, big_r);
}

TEST(GroundingStages, RegionSplitKeepsAThinObjectThatNoSeedReaches) {
  // A 20 x 20 px box and, apart from it, a bar 3 px wide and 60 px long, both 5 cm above the
  // table (a marker lying flat, seen from 1 m). The depth steps at the bar's sides (5 cm, above
  // the 2 % + 4 mm jump) widened by seed_edge_gap_px cover all of its pixels: it has no seed, and
  // the watershed alone floods it from the background. It is still a region of its own.
  const PointCloud c = tasc::test::organized_cloud([](int u, int v) {
    if (in_rect(u, v, 20, 30, 39, 49) || in_rect(u, v, 70, 20, 72, 79)) return kTableZ - 0.05;
    return kTableZ;
  });
  std::vector<std::uint8_t> cand(static_cast<std::size_t>(kW * kH), 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      cand[px(u, v)] = in_rect(u, v, 20, 30, 39, 49) || in_rect(u, v, 70, 20, 72, 79);
  GroundingOptions o;
  o.object_split = tasc::ObjectSplit::kWatershedLccp;
  ASSERT_GE(2 * o.seed_edge_gap_px + 1, 3);  // the bar is no wider than a widened edge
  const std::vector<int> labels = pd::segment_regions(c, nullptr, cand, cand, {}, o);
  const int box = labels[px(30, 40)], bar = labels[px(71, 50)];
  EXPECT_GE(box, 0);
  EXPECT_GE(bar, 0);
  EXPECT_NE(box, bar);
  int box_px = 0;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const int l = labels[px(u, v)];
      if (in_rect(u, v, 20, 30, 39, 49)) {  // the watershed's dams may take a corner pixel
        EXPECT_TRUE(l == box || l == -1) << u << "," << v;
        box_px += l == box ? 1 : 0;
      } else {
        EXPECT_EQ(l, in_rect(u, v, 70, 20, 72, 79) ? bar : -1) << u << "," << v;
      }
    }
  EXPECT_GE(box_px, 20 * 20 - 4);
}

TEST(GroundingStages, RegionSplitKeepsAThinPieceNextToARegionApartFromIt) {
  // A 20 x 20 px box 5 cm high and, against its right side, a bar 3 px wide and 40 px long 2 cm
  // high (a lying marker against a container; a cup's thin rim): no seed reaches the bar (its
  // depth steps, widened by seed_edge_gap_px, cover it) and the watershed floods it from the
  // background. Its pieces are regions of their own (before: left unlabelled, since they touch
  // the box's region), and LCCP does not give them the box's label: at most a few dam pixels
  // where they meet do (and a few stay unlabelled).
  auto box = [](int u, int v) { return in_rect(u, v, 20, 30, 39, 49); };
  auto bar = [](int u, int v) { return in_rect(u, v, 40, 20, 42, 59); };
  const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
    if (box(u, v)) return kTableZ - 0.05;
    if (bar(u, v)) return kTableZ - 0.02;
    return kTableZ;
  });
  std::vector<std::uint8_t> cand(static_cast<std::size_t>(kW * kH), 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) cand[px(u, v)] = box(u, v) || bar(u, v);
  GroundingOptions o;
  o.object_split = tasc::ObjectSplit::kWatershedLccp;
  const std::vector<int> labels = pd::segment_regions(c, nullptr, cand, cand, {}, o);
  const int b = labels[px(30, 40)];
  EXPECT_GE(b, 0);
  int bar_unlabelled = 0, bar_as_box = 0, box_as_box = 0;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const int l = labels[px(u, v)];
      if (bar(u, v)) bar_unlabelled += l < 0 ? 1 : 0, bar_as_box += l == b ? 1 : 0;
      if (box(u, v)) box_as_box += l == b ? 1 : 0;
    }
  EXPECT_LE(bar_unlabelled, 3);  // of its 120 px (a dam pixel against the background)
  EXPECT_LE(bar_as_box, 3);
  EXPECT_GE(box_as_box, 20 * 20 - 4);
}

TEST(GroundingStages, FilterAppliesTheDocumentedSizeLimits) {
  GroundingOptions o;
  tasc::GroundedObject g;
  g.extents_m = Eigen::Vector3d(0.08, 0.05, 0.10);
  EXPECT_TRUE(pd::plausible_object(2 * o.min_visible_area_m2, g, o));
  EXPECT_FALSE(pd::plausible_object(0.5 * o.min_visible_area_m2, g, o));  // too little visible
  g.extents_m = Eigen::Vector3d(0.08, 0.5 * o.min_object_width_m, 0.10);  // a sliver
  EXPECT_FALSE(pd::plausible_object(2 * o.min_visible_area_m2, g, o));
  g.extents_m = Eigen::Vector3d(1.2 * o.max_object_size_m, 0.05, 0.10);  // not an object
  EXPECT_FALSE(pd::plausible_object(2 * o.min_visible_area_m2, g, o));
  g.extents_m = Eigen::Vector3d::Constant(0.5 * o.min_object_size_m);
  EXPECT_FALSE(pd::plausible_object(2 * o.min_visible_area_m2, g, o));
}

TEST(GroundingStages, LabelsFollowImageRowsThenColumns) {
  std::vector<tasc::GroundedObject> objects(4);
  const Eigen::Vector2d centroids[] = {{50, 40}, {10, 40}, {90, 5}, {0, 80}};
  for (std::size_t k = 0; k < 4; ++k) objects[k].centroid_px = centroids[k];
  pd::label_objects(objects);
  const Eigen::Vector2d expected[] = {{90, 5}, {10, 40}, {50, 40}, {0, 80}};
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(objects[k].centroid_px, expected[k]);
    EXPECT_EQ(objects[k].label, "object_" + std::to_string(k));
  }
}

TEST(GroundingStages, OutsideOfAMaskIsWhatTheBorderReachesPastItsNarrowGaps) {
  // Ring A (columns 10..29) with a 1 px gap in its left wall: closing (2 px) bridges it, so its
  // inside is enclosed. Ring B (columns 50..69) with a 6 px gap: its inside is outside.
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(kW * kH), 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const bool ring_a =
          in_rect(u, v, 10, 10, 29, 29) && !in_rect(u, v, 14, 14, 25, 25) && !(v == 20 && u < 14);
      const bool ring_b = in_rect(u, v, 50, 10, 69, 29) && !in_rect(u, v, 54, 14, 65, 25) &&
                          !(v >= 17 && v <= 22 && u < 54);
      mask[px(u, v)] = ring_a || ring_b ? 1 : 0;
    }
  const std::vector<std::uint8_t> out = pd::outside_of(mask, kW, kH, 2);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      bool expected = !mask[px(u, v)];
      if (in_rect(u, v, 14, 14, 25, 25)) expected = false;  // A's inside
      if (v == 20 && u >= 10 && u < 14) expected = false;   // A's bridged gap
      EXPECT_EQ(out[px(u, v)] != 0, expected) << u << "," << v;
    }
}

namespace {

// Cup A: a square wall 8 cm high (columns/rows 20..39) around a floor 5 mm above the table; its
// wall has a 1 px dropout (no depth) right through it, and two floor pixels read the table's
// height exactly (table region pixels leaking in through the dropout, as in a real frame). Patch
// B: 5 mm high, open to the table. Ring C: a wall around a patch 1 mm above the table (the table
// seen through a handle: under the noise criterion). Cup D: like A with a 6 px wide gap in its
// wall (its floor is open to the table).
PointCloud cups_on_a_table() {
  return tasc::test::organized_cloud([](int u, int v) {
    if (v == 30 && u >= 20 && u <= 23) return -1.0;  // A's dropout
    if ((u == 26 && v == 28) || (u == 27 && v == 28)) return kTableZ;
    if (in_rect(u, v, 24, 24, 35, 35)) return kTableZ - 0.005;
    if (in_rect(u, v, 20, 20, 39, 39)) return kTableZ - 0.08;
    if (in_rect(u, v, 60, 20, 69, 29)) return kTableZ - 0.005;
    if (in_rect(u, v, 64, 54, 75, 65)) return kTableZ - 0.001;
    if (in_rect(u, v, 60, 50, 79, 69)) return kTableZ - 0.08;
    if (v >= 57 && v <= 62 && u >= 20 && u <= 23) return kTableZ;  // D's gap
    if (in_rect(u, v, 24, 54, 35, 65)) return kTableZ - 0.005;
    if (in_rect(u, v, 20, 50, 39, 69)) return kTableZ - 0.08;
    return kTableZ;
  });
}

}  // namespace

TEST(GroundingStages, EnclosedFloorIsTheInsideOfAWallNotTheTableOrAHandleHole) {
  const PointCloud c = cups_on_a_table();
  pd::CameraPlane plane = table_plane(c);
  plane.noise_m = 0.002;
  const double min_height_m = 0.008;
  // The candidates by hand: valid pixels at least min_height_m above the table.
  std::vector<std::uint8_t> candidate(static_cast<std::size_t>(kW * kH), 0);
  for (int i = 0; i < kW * kH; ++i)
    candidate[static_cast<std::size_t>(i)] =
        std::isfinite(c.points(2, i)) && kTableZ - c.points(2, i) >= min_height_m;
  const std::vector<std::uint8_t> valid = tasc::test::finite_mask(c);
  const GroundingOptions o;
  const std::vector<std::uint8_t> floors =
      pd::enclosed_floors(candidate, c, valid, plane, min_height_m, o);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      EXPECT_EQ(floors[px(u, v)] != 0, in_rect(u, v, 24, 24, 35, 35)) << u << "," << v;
}

TEST(GroundingStages, FilledFloorJoinsTheWallAroundItWithinItsFootprint) {
  // Walls 8 cm high, floors 5 mm high. Floor F1 (52..67 x 42..57, around the optical axis) inside
  // wall 0: its points lie within 8.5 x 0.995 / 600 = 0.0141 m of the axis, the wall's outer side
  // 9.5 x 0.92 / 600 = 0.0146 m. Floor F2 (10..19 x 10..19) between wall 1 (left half of its
  // border) and wall 2 (right half): no wall holds 80 % of its border. Floor F3 (100..109 x 60..69)
  // inside wall 3 (98..111 x 58..71) but read 1.5 m away: its points lie (u - 59.5) 1.5 / 600 >=
  // 0.10 m right of the optical axis, beyond the wall's outer side at (111 - 59.5) 0.92 / 600 =
  // 0.079 m: outside its footprint.
  auto floor_px = [](int u, int v) {
    return in_rect(u, v, 52, 42, 67, 57) || in_rect(u, v, 10, 10, 19, 19) ||
           in_rect(u, v, 100, 60, 109, 69);
  };
  const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
    if (in_rect(u, v, 100, 60, 109, 69)) return 1.5;
    if (floor_px(u, v)) return kTableZ - 0.005;
    if (in_rect(u, v, 50, 40, 69, 59) || in_rect(u, v, 8, 8, 21, 21) ||
        in_rect(u, v, 98, 58, 111, 71))
      return kTableZ - 0.08;
    return kTableZ;
  });
  std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
  std::vector<std::uint8_t> floors(static_cast<std::size_t>(kW * kH), 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      if (floor_px(u, v))
        floors[px(u, v)] = 1;
      else if (in_rect(u, v, 50, 40, 69, 59))
        labels[px(u, v)] = 0;
      else if (in_rect(u, v, 8, 8, 14, 21))
        labels[px(u, v)] = 1;
      else if (in_rect(u, v, 15, 8, 21, 21))
        labels[px(u, v)] = 2;
      else if (in_rect(u, v, 98, 58, 111, 71))
        labels[px(u, v)] = 3;
    }
  const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
  const GroundingOptions o;
  pd::fill_enclosed_floors(labels, floors, t, o);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      if (!floor_px(u, v)) continue;
      EXPECT_EQ(labels[px(u, v)], in_rect(u, v, 52, 42, 67, 57) ? 0 : -1) << u << "," << v;
    }
}

TEST(GroundingStages, SupportHeightIsTheTopOfTheObjectUnderneath) {
  // Base 20 x 20 px at 5 cm with a 6 x 6 px block on top at 8 cm (kept apart: no merge): the
  // block stands at 5 cm. A box beside the base (disjoint footprint) stands on the table, and so
  // does the base.
  const BlockOnBase scene = block_on_base_beside_box(40);
  const pd::TableGeometry t(scene.cloud, scene.plane, tasc::test::grid_camera());
  pd::ClusterSet set = pd::make_clusters(scene.labels, t, 10);
  ASSERT_EQ(set.clusters.size(), 3u);
  GroundingOptions o;
  pd::support_heights(set.clusters, t, o);
  EXPECT_NEAR(set.clusters[0].base_m, 0.0, 1e-12);  // the base, on the table
  EXPECT_NEAR(set.clusters[1].base_m, 0.05, 1e-9);  // the block, on the base's top
  EXPECT_NEAR(set.clusters[2].base_m, 0.0, 1e-12);  // the box beside the base
}

namespace {

// An RGB image of the grid's size whose colour at (u, v) is colour(u, v).
template <class Colour>
tasc::RgbImage rgb_image(Colour colour) {
  tasc::RgbImage img;
  img.width_px = kW;
  img.height_px = kH;
  img.rgb.resize(static_cast<std::size_t>(3 * kW * kH));
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const std::array<std::uint8_t, 3> c = colour(u, v);
      std::copy(c.begin(), c.end(), &img.rgb[3 * px(u, v)]);
    }
  return img;
}

// The documented chromaticity 100 (r, g, b) / (r + g + b + kChromaDarkOffset), by hand.
Eigen::Vector3d chroma_of(double r, double g, double b) {
  return 100.0 * Eigen::Vector3d(r, g, b) / (r + g + b + pd::kChromaDarkOffset);
}

// A patch of 10 x 10 pixels at the grid's origin: rows 0..7 of colour `top`, rows 8..9 of colour
// `bottom` (every row v of the image repeats row v % 10); `all` holds the patch's pixels, `upper`
// its rows 0..7.
struct TwoColourPatch {
  tasc::RgbImage img;
  std::vector<std::uint32_t> all, upper;
};
TwoColourPatch two_colour_patch(std::array<std::uint8_t, 3> top,
                                std::array<std::uint8_t, 3> bottom) {
  TwoColourPatch p;
  p.img = rgb_image([=](int, int v) { return v % 10 < 8 ? top : bottom; });
  for (int v = 0; v < 10; ++v)
    for (int u = 0; u < 10; ++u) {
      p.all.push_back(px(u, v));
      if (v < 8) p.upper.push_back(px(u, v));
    }
  return p;
}

// Two 20 x 20 px boxes, 4 cm high, touching side by side on the table (their tops flat and
// coplanar): the cloud and the candidate mask (the boxes' pixels).
bool in_left_box(int u, int v) { return in_rect(u, v, 30, 30, 49, 49); }
bool in_right_box(int u, int v) { return in_rect(u, v, 50, 30, 69, 49); }
struct TwoBoxes {
  PointCloud cloud;
  std::vector<std::uint8_t> cand;
};
TwoBoxes two_touching_boxes() {
  const auto on_box = [](int u, int v) { return in_left_box(u, v) || in_right_box(u, v); };
  TwoBoxes b{tasc::test::organized_cloud(
                 [&](int u, int v) { return on_box(u, v) ? kTableZ - 0.04 : kTableZ; }),
             std::vector<std::uint8_t>(static_cast<std::size_t>(kW * kH), 0)};
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) b.cand[px(u, v)] = on_box(u, v);
  return b;
}

// The number of segments segment_regions (watershed-lccp) makes of the candidates.
std::size_t segment_count(const PointCloud& c, const tasc::RgbImage& img,
                          const std::vector<std::uint8_t>& cand, const GroundingOptions& o) {
  const std::vector<int> labels = pd::segment_regions(c, &img, cand, cand, {}, o);
  std::vector<int> seen;
  for (int l : labels)
    if (l >= 0 && std::find(seen.begin(), seen.end(), l) == seen.end()) seen.push_back(l);
  return seen.size();
}

}  // namespace

TEST(GroundingStages, SurfaceColourLightnessIsTheSortedMedianAndPercentile) {
  // Against a sort of the pixels' lightnesses ln(r + g + b + kChromaDarkOffset): element n / 2,
  // then element 9 n / 10 of the distances to it, on random images and pixel sets (1 to all
  // pixels; narrow and wide intensity ranges, so that many pixels share a sum).
  tasc::Rng rng(20261217);
  for (int trial = 0; trial < 60; ++trial) {
    const int lo = static_cast<int>(rng.uniform_int(0, 200));
    const int hi = lo + static_cast<int>(rng.uniform_int(0, 55));
    const tasc::RgbImage img = rgb_image([&](int, int) {
      return std::array<std::uint8_t, 3>{static_cast<std::uint8_t>(rng.uniform_int(lo, hi)),
                                         static_cast<std::uint8_t>(rng.uniform_int(lo, hi)),
                                         static_cast<std::uint8_t>(rng.uniform_int(lo, hi))};
    });
    std::vector<std::uint32_t> pixels;
    const double share = trial % 3 == 0 ? 0.01 : rng.uniform(0.05, 1.0);
    for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(kW * kH); ++i)
      if (rng.bernoulli(share)) pixels.push_back(i);
    if (pixels.empty()) pixels.push_back(static_cast<std::uint32_t>(trial));
    std::vector<double> l;
    for (std::uint32_t i : pixels) {
      const std::uint8_t* c = &img.rgb[3 * static_cast<std::size_t>(i)];
      l.push_back(std::log(static_cast<double>(c[0] + c[1] + c[2]) + pd::kChromaDarkOffset));
    }
    std::sort(l.begin(), l.end());
    const double median = l[l.size() / 2];
    std::vector<double> d;
    for (double x : l) d.push_back(std::abs(x - median));
    std::sort(d.begin(), d.end());
    const pd::SurfaceColour s = pd::surface_colour(img, pixels);
    EXPECT_EQ(s.lightness, median) << "trial " << trial;
    EXPECT_EQ(s.lightness_spread, d[(9 * d.size()) / 10]) << "trial " << trial;
  }
}

TEST(GroundingStages, SurfaceColourIsTheMedianChromaticityAndItsSpread) {
  // Row v of a 10-row patch: rows 0..7 orange (200, 100, 50), rows 8..9 blue (40, 60, 200).
  const auto [img, all, orange] = two_colour_patch({200, 100, 50}, {40, 60, 200});
  const Eigen::Vector3d c_orange = chroma_of(200, 100, 50), c_blue = chroma_of(40, 60, 200);
  // Uniform: the colour's chromaticity, no spread.
  const pd::SurfaceColour u = pd::surface_colour(img, orange);
  EXPECT_LT((u.chroma - c_orange).norm(), 1e-12);
  EXPECT_NEAR(u.spread, 0.0, 1e-12);
  // 20 % blue: the median stays orange, and the 90th percentile of the distances is a blue
  // pixel's distance to orange.
  const pd::SurfaceColour m = pd::surface_colour(img, all);
  EXPECT_LT((m.chroma - c_orange).norm(), 1e-12);
  EXPECT_NEAR(m.spread, (c_blue - c_orange).norm(), 1e-12);
  // Shading: half the light on the same paint moves the chromaticity only through the offset.
  const tasc::RgbImage dim = rgb_image([](int, int) {
    return std::array<std::uint8_t, 3>{100, 50, 25};
  });
  const pd::SurfaceColour d = pd::surface_colour(dim, orange);
  EXPECT_LT((d.chroma - chroma_of(100, 50, 25)).norm(), 1e-12);
  EXPECT_LT((d.chroma - u.chroma).norm(), 5.0);
}

TEST(GroundingStages, DistinctSurfacesNeedADifferenceNeitherSpreadExplains) {
  GroundingOptions o;
  o.surface_colour_min_difference = 15.0;
  o.surface_colour_spread_factor = 4.0;
  pd::SurfaceColour a, b;
  a.chroma = Eigen::Vector3d(50, 30, 10);
  b.chroma = Eigen::Vector3d(50, 30, 30);  // 20 apart
  EXPECT_TRUE(pd::distinct_surfaces(a, b, o));
  EXPECT_TRUE(pd::distinct_surfaces(b, a, o));
  b.spread = 4.9;  // 4 x 4.9 = 19.6 < 20: still distinct
  EXPECT_TRUE(pd::distinct_surfaces(a, b, o));
  b.spread = 5.1;  // 20.4 > 20: the textured surface's own variation explains the difference
  EXPECT_FALSE(pd::distinct_surfaces(a, b, o));
  b.spread = 0.0;
  b.chroma = Eigen::Vector3d(50, 30, 24);  // 14 apart: below the minimum difference
  EXPECT_FALSE(pd::distinct_surfaces(a, b, o));
  o.surface_colour_min_difference = 0.0;  // off
  b.chroma = Eigen::Vector3d(0, 0, 0);
  EXPECT_FALSE(pd::distinct_surfaces(a, b, o));
}

TEST(GroundingStages, RegionsOfUniformlyDifferentColourStayApartInLccp) {
  // Two 20 x 20 px boxes, 4 cm high, touching side by side (flat coplanar tops: LCCP's convexity
  // joins them whatever their colour). Left (200, 60, 40) red, right (40, 160, 60) green.
  const auto left = in_left_box, right = in_right_box;
  const TwoBoxes boxes = two_touching_boxes();
  const PointCloud& c = boxes.cloud;
  const std::vector<std::uint8_t>& cand = boxes.cand;
  auto segments = [&](const tasc::RgbImage& img, const GroundingOptions& o) {
    const std::vector<int> labels = pd::segment_regions(c, &img, cand, cand, {}, o);
    // Every segment holds pixels of one box only when the boxes are apart (watershed dams at
    // the boxes' corners may stay unlabelled).
    std::vector<int> seen;
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) {
        const int l = labels[px(u, v)];
        EXPECT_TRUE(l < 0 || cand[px(u, v)] != 0) << u << "," << v;
        if (l >= 0 && std::find(seen.begin(), seen.end(), l) == seen.end()) seen.push_back(l);
      }
    if (seen.size() == 2) {
      EXPECT_NE(labels[px(40, 40)], labels[px(60, 40)]);
    }
    return seen.size();
  };
  const auto paint = [&](std::array<std::uint8_t, 3> l, std::array<std::uint8_t, 3> r) {
    return rgb_image([=](int u, int v) {
      return left(u, v) ? l : right(u, v) ? r : std::array<std::uint8_t, 3>{180, 150, 110};
    });
  };
  const tasc::RgbImage red_green = paint({200, 60, 40}, {40, 160, 60});
  GroundingOptions o;
  o.object_split = tasc::ObjectSplit::kWatershedLccp;
  EXPECT_EQ(segments(red_green, o), 2u);
  // The same paint lit half as much on the right (a face in shade): one surface, one segment.
  EXPECT_EQ(segments(paint({200, 60, 40}, {100, 30, 20}), o), 1u);
  // With the cue off, LCCP joins the red and the green box (flat contact).
  o.surface_colour_min_difference = 0.0;
  EXPECT_EQ(segments(red_green, o), 1u);
}

TEST(GroundingStages, ATableColouredRegionBehindTheObjectItTouchesIsADepthHalo) {
  // A red box (u 30..49, v 30..49, 4 cm high) and beside it a table-grey patch (u 50..69) that the
  // test's colour distances call table-coloured, 1 cm behind the box (a halo: the table's colour
  // at the object's depth, farther than the object) or 1 cm in front of it (a table-coloured face
  // of an object before its other face: not a halo). 1 cm is no depth step at 1 m, so the two
  // touch in 3-D either way.
  const auto box = in_left_box, patch = in_right_box;
  const std::array<std::uint8_t, 3> red{200, 60, 40}, grey{150, 150, 150};
  const tasc::RgbImage img = rgb_image([&](int u, int v) { return box(u, v) ? red : grey; });
  const auto run = [&](double patch_offset_m, bool patch_table_coloured) {
    const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
      return box(u, v) ? kTableZ - 0.04 : patch(u, v) ? kTableZ - 0.04 + patch_offset_m : kTableZ;
    });
    std::vector<std::uint8_t> cand(static_cast<std::size_t>(kW * kH), 0);
    std::vector<float> colour_d2(static_cast<std::size_t>(kW * kH), 0.f);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) {
        cand[px(u, v)] = box(u, v) || patch(u, v);
        if (box(u, v) || (patch(u, v) && !patch_table_coloured)) colour_d2[px(u, v)] = 1000.f;
      }
    GroundingOptions o;
    o.object_split = tasc::ObjectSplit::kWatershedLccp;
    std::vector<std::uint8_t> halo;
    const std::vector<int> labels = pd::segment_regions(c, &img, cand, cand, {}, o, {}, nullptr,
                                                        std::nullopt, &colour_d2, &halo);
    EXPECT_EQ(halo.size(), cand.size());
    std::size_t in_box = 0, in_patch = 0, n_patch = 0;
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) {
        if (halo[px(u, v)]) {
          EXPECT_GE(labels[px(u, v)], 0) << u << "," << v;  // halo pixels stay labelled
          in_box += box(u, v);
          in_patch += patch(u, v);
        }
        n_patch += patch(u, v);
      }
    EXPECT_EQ(in_box, 0u);
    return std::pair{in_patch, n_patch};
  };
  // Behind the box: the patch is a halo (the watershed may leave a dam line unlabelled).
  const auto [behind, n_patch] = run(+0.01, true);
  EXPECT_GE(behind, n_patch * 9 / 10);
  // In front of it, or not table-coloured: no halo.
  EXPECT_EQ(run(-0.01, true).first, 0u);
  EXPECT_EQ(run(+0.01, false).first, 0u);
  // Without the colour distances, no halo mask is made.
  const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
    return box(u, v) ? kTableZ - 0.04 : patch(u, v) ? kTableZ - 0.03 : kTableZ;
  });
  std::vector<std::uint8_t> cand(static_cast<std::size_t>(kW * kH), 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) cand[px(u, v)] = box(u, v) || patch(u, v);
  std::vector<std::uint8_t> halo;
  pd::segment_regions(c, &img, cand, cand, {}, GroundingOptions{}, {}, nullptr, std::nullopt,
                      nullptr, &halo);
  EXPECT_EQ(std::count(halo.begin(), halo.end(), 1), 0);
}

TEST(GroundingStages, ColourBleedMovesANeighboursBandAcrossATrueColourBoundaryOnly) {
  // Two regions side by side on the whole 120 x 100 frame (the crop): A (u < 60) white, B
  // (u >= 60) yellow. The watershed gave A a 6 px band of dark yellow along their boundary
  // (u 54..59: the banana's shaded underside in the plate's shadow region) and a 4 x 4 yellow
  // speck far from B (u 10..13, v 10..13: print, not connected to B).
  const pd::CandidateCrop crop{kW, 0, 0, kW, kH};
  const std::array<std::uint8_t, 3> white{200, 200, 200}, yellow{220, 190, 40},
      dark_yellow{110, 92, 20}, blue{40, 60, 200};
  const auto band = [](int u) { return u >= 54 && u < 60; };
  const auto speck = [](int u, int v) { return u >= 10 && u < 14 && v >= 10 && v < 14; };
  const auto labels = [] {
    std::vector<int> l(static_cast<std::size_t>(kW) * kH);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) l[px(u, v)] = u < 60 ? 0 : 1;
    return l;
  };
  GroundingOptions o;
  // (1) Plain white A: without the band it is distinct from B, so the band (and only it) moves.
  const tasc::RgbImage img = rgb_image([&](int u, int v) {
    return u >= 60 ? yellow : band(u) ? dark_yellow : speck(u, v) ? yellow : white;
  });
  std::vector<int> l = labels();
  EXPECT_EQ(pd::reassign_bleed_pixels(img, crop, 2, o, l), static_cast<std::size_t>(6 * kH));
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      ASSERT_EQ(l[px(u, v)], u < 60 && !band(u) ? 0 : 1) << u << "," << v;
  // (1b) The same given the list of the labelled pixels (row-major, column 0 unlabelled and off
  // the list): the same band moves.
  std::vector<cv::Point> listed;
  l = labels();
  for (int v = 0; v < kH; ++v) {
    l[px(0, v)] = -1;
    for (int u = 1; u < kW; ++u) listed.emplace_back(u, v);
  }
  EXPECT_EQ(pd::reassign_bleed_pixels(img, crop, 2, o, l, &listed),
            static_cast<std::size_t>(6 * kH));
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      ASSERT_EQ(l[px(u, v)], u == 0 ? -1 : u < 60 && !band(u) ? 0 : 1) << u << "," << v;
  // (2) A printed A (every fourth column blue, 25 %): without the band its spread still explains
  // yellow, so the band is no bleed and nothing moves.
  const tasc::RgbImage printed = rgb_image([&](int u, int) {
    return u >= 60 ? yellow : band(u) ? dark_yellow : u % 4 == 0 ? blue : white;
  });
  l = labels();
  EXPECT_EQ(pd::reassign_bleed_pixels(printed, crop, 2, o, l), 0u);
  EXPECT_EQ(l, labels());
  // (3) Alike colours (B a warm white, under the 15 minimum difference from A): nothing moves.
  const tasc::RgbImage alike = rgb_image([&](int u, int) {
    return u >= 60   ? std::array<std::uint8_t, 3>{215, 200, 175}
           : band(u) ? std::array<std::uint8_t, 3>{212, 200, 180}
                     : white;
  });
  l = labels();
  EXPECT_EQ(pd::reassign_bleed_pixels(alike, crop, 2, o, l), 0u);
  // (4) The cue off: nothing moves.
  o.surface_colour_min_difference = 0.0;
  l = labels();
  EXPECT_EQ(pd::reassign_bleed_pixels(img, crop, 2, o, l), 0u);
}

TEST(GroundingStages, WatershedPixelsAcrossADepthStepGoBackToTheSurfaceTheyContinue) {
  // A near surface (z 0.8 m) left of column `edge`, a far one (z 1.0 m) right of it: a 0.2 m step,
  // far over depth_step's 2 % + 4 mm. Labels are given as the watershed would leave them (the
  // whole 120 x 100 frame is the crop); each case's answer is by construction.
  const pd::CandidateCrop crop{kW, 0, 0, kW, kH};
  const GroundingOptions o;  // min_seed_px 20, min_cluster_px 50
  const auto cloud = [](int edge) {
    return tasc::test::organized_cloud([edge](int u, int) { return u < edge ? 0.8 : 1.0; });
  };
  const auto labels = [](auto region_of) {
    std::vector<int> l(static_cast<std::size_t>(kW) * kH);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) l[px(u, v)] = region_of(u, v);
    return l;
  };
  const auto at = [](int u, int v) { return v * kW + u; };  // crop-local index
  const PointCloud step60 = cloud(60);
  const std::vector<int> seeds{at(10, 50), at(100, 50)};
  // (1) Region 0 (seeded on the near surface) flooded a 6-column band of the far one (u 60..65);
  // region 1 holds the rest of the far surface: the band (600 px) continues region 1 and goes to
  // it.
  int n = 2;
  std::vector<int> l = labels([](int u, int) { return u < 66 ? 0 : 1; });
  EXPECT_EQ(pd::reassign_across_depth_steps(step60, crop, o, seeds, n, l), 600u);
  EXPECT_EQ(n, 2);
  EXPECT_EQ(l, labels([](int u, int) { return u < 60 ? 0 : 1; }));
  // (2) No region beyond the band (u >= 66 unlabelled): the band is a surface no seed reached, a
  // region of its own (600 >= min_cluster_px).
  l = labels([](int u, int) { return u < 66 ? 0 : -1; });
  EXPECT_EQ(pd::reassign_across_depth_steps(step60, crop, o, seeds, n, l), 600u);
  EXPECT_EQ(n, 3);
  EXPECT_EQ(l, labels([](int u, int) { return u < 60 ? 0 : u < 66 ? 2 : -1; }));
  // (3) A band under min_seed_px (2 x 5 = 10 px at u 60..61, v 0..4) on the far surface: every
  // pair across the step (14, to u 59) is the full 0.2 m, over twice depth_step's threshold
  // (0.02 m at 0.8 m), and it shares 18 step-free pairs with region 1 (14 to u 62, 4 to v 5): it
  // continues that surface and goes to it (a cup's rim band in the plate's region).
  n = 2;
  const auto small_band = [](int u, int v) { return u < 60 || (u < 62 && v < 5) ? 0 : 1; };
  l = labels(small_band);
  EXPECT_EQ(pd::reassign_across_depth_steps(step60, crop, o, seeds, n, l), 10u);
  EXPECT_EQ(l, labels([](int u, int) { return u < 60 ? 0 : 1; }));
  // (3b) The same band with its own region's pixels next to it between the two depths (u 59,
  // v 0..5 at 0.97 m, the rest of u 59 near: a smoothed boundary): the band's pairs across to them
  // are steps (0.03 m over 0.023) but not clean ones (under 0.047): mixed pixels, it stays.
  const PointCloud ramp = tasc::test::organized_cloud([](int u, int v) {
    return u < 59 ? 0.8 : u == 59 ? (v <= 5 ? 0.97 : 0.8) : 1.0;
  });
  l = labels(small_band);
  EXPECT_EQ(pd::reassign_across_depth_steps(ramp, crop, o, seeds, n, l), 0u);
  EXPECT_EQ(l, labels(small_band));
  // (3c) The band touching region 1 by one pixel only (u 62, v 2; u 60..65 otherwise unlabelled,
  // region 1 from u 66): 3 step-free pairs, under min_contact_pairs (5): no contact, it stays.
  const auto one_pixel = [](int u, int v) {
    if (u < 60 || (u < 62 && v < 5)) return 0;
    return u >= 66 || (u == 62 && v == 2) ? 1 : -1;
  };
  l = labels(one_pixel);
  EXPECT_EQ(pd::reassign_across_depth_steps(step60, crop, o, seeds, n, l), 0u);
  EXPECT_EQ(l, labels(one_pixel));
  // (4) A part of region 0 on the far surface (u 70..75) cut off from its seed's part only by
  // unlabelled pixels (u 50..69), not across a step: no crossing, it stays although it continues
  // region 1 (u >= 76).
  const auto gap = [](int u, int) { return u < 50 ? 0 : u < 70 ? -1 : u < 76 ? 0 : 1; };
  l = labels(gap);
  EXPECT_EQ(pd::reassign_across_depth_steps(step60, crop, o, seeds, n, l), 0u);
  EXPECT_EQ(l, labels(gap));
  // (5) The seed's part keeps the region, not the largest: one region over a step at u 30, seeded
  // at u 5 (near, 3000 px); the far part (9000 px) becomes region 1.
  const PointCloud step30 = cloud(30);
  n = 1;
  l = labels([](int, int) { return 0; });
  EXPECT_EQ(pd::reassign_across_depth_steps(step30, crop, o, {at(5, 50)}, n, l), 9000u);
  EXPECT_EQ(n, 2);
  EXPECT_EQ(l, labels([](int u, int) { return u < 30 ? 0 : 1; }));
  // (6) Without a seed pixel the largest part keeps it: the near part (3000 px) leaves.
  n = 1;
  l = labels([](int, int) { return 0; });
  EXPECT_EQ(pd::reassign_across_depth_steps(step30, crop, o, {}, n, l), 3000u);
  EXPECT_EQ(n, 2);
  EXPECT_EQ(l, labels([](int u, int) { return u < 30 ? 1 : 0; }));
}

TEST(GroundingStages, RegionContactsCountOnlyPixelsOnTheirRegionsSurface) {
  // A near surface (z 0.8 m) left of u = 60, a far one (z 1.0 m) from it: a 0.2 m step (depth_step
  // 2 % + 4 mm). Pairs are seed_edge_gap_px = 2 apart in u and in v; the whole 120 x 100 frame is
  // the crop. Counts by construction.
  const pd::CandidateCrop crop{kW, 0, 0, kW, kH};
  const GroundingOptions o;
  ASSERT_EQ(o.seed_edge_gap_px, 2);
  const auto labels = [](auto region_of) {
    std::vector<int> l(static_cast<std::size_t>(kW) * kH);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) l[px(u, v)] = region_of(u, v);
    return l;
  };
  // (1) Region 0 holds the near surface and a band of the far one (u 60..61, v < 60: its flood
  // went across the step); region 1 the rest of the far surface. Rows 60..99 give 2 u-pairs each
  // across the step (u 58 -> 60, 59 -> 61): 80 pairs, none step-free. The band's pairs with
  // region 1 (120 in u, 60 -> 62 and 61 -> 63 in rows 0..59; 4 in v, at u 60 and 61 from v 58
  // and 59) are step-free but the band is not region 0's surface: they are no contact, and the
  // regions do not touch (with them: 204 pairs, 124 step-free, touching).
  const PointCloud step =
      tasc::test::organized_cloud([](int u, int) { return u < 60 ? 0.8 : 1.0; });
  const pd::RegionContacts c1 = pd::region_contacts(
      step, crop, o, labels([](int u, int v) { return u < 60 || (u < 62 && v < 60) ? 0 : 1; }));
  ASSERT_EQ(c1.size(), 1u);
  ASSERT_EQ(c1.count({0, 1}), 1u);
  EXPECT_EQ(c1.at({0, 1}), std::make_pair(80, 0));
  EXPECT_FALSE(pd::touch_in_3d(c1.at({0, 1}).first, c1.at({0, 1}).second, o));
  // (2) Both regions on one surface side by side (region 0 u < 60, region 1 the rest, all at
  // 1.0 m): 2 u-pairs per row, all step-free, touching.
  const PointCloud flat = tasc::test::organized_cloud([](int, int) { return 1.0; });
  const pd::RegionContacts c2 =
      pd::region_contacts(flat, crop, o, labels([](int u, int) { return u < 60 ? 0 : 1; }));
  ASSERT_EQ(c2.count({0, 1}), 1u);
  EXPECT_EQ(c2.at({0, 1}), std::make_pair(200, 200));
  EXPECT_TRUE(pd::touch_in_3d(200, 200, o));
  // (3) The band as region 0's largest part (its near side only the column u = 0, 100 px, against
  // the band's 120; region 1 on the far surface on both sides of the band): the band is its
  // surface and the column is not, so the band's pairs are contact (u 58 -> 60, 59 -> 61,
  // 60 -> 62, 61 -> 63 in rows 0..59, and 4 in v: 244, all step-free) and the column's (u 0 -> 2)
  // none.
  const PointCloud step1 =
      tasc::test::organized_cloud([](int u, int) { return u < 1 ? 0.8 : 1.0; });
  const pd::RegionContacts c3 = pd::region_contacts(
      step1, crop, o,
      labels([](int u, int v) { return u < 1 || (u >= 60 && u < 62 && v < 60) ? 0 : 1; }));
  ASSERT_EQ(c3.count({0, 1}), 1u);
  EXPECT_EQ(c3.at({0, 1}), std::make_pair(244, 244));
}

TEST(GroundingStages, RegionSurfacesJoinDiagonallyAndAroundAStep) {
  // A surface is its region's largest part 8-connected without a depth step. Region 0: A (u 0..9,
  // v 0..9), B (u 10..19, v 10..29) and E (u 0..9, v 30..39) meet only at B's two diagonal
  // corners (up-left and down-left): 400 px joined, against C (u 90..109, v 80..96: 340 px), so
  // A + B + E is its surface (with either diagonal missed at most 300, and C would be). Region 2:
  // W (u 40..79, v 40..69) whose column u = 60 from v 50 on is 0.2 m nearer (a step: W's rows
  // 50..69 fall in two runs either side of it, which join only through rows 40..49): 1180 px
  // without the column, against D (u 85..119, v 0..29: 1050 px) and the column (20 px). The rest
  // is region 1 (one part). Expected: the pairs seed_edge_gap_px apart between region 1 and the
  // surfaces of 0 and 2, counted here by brute force; all flat (1.0 m), so all step-free.
  const pd::CandidateCrop crop{kW, 0, 0, kW, kH};
  const GroundingOptions o;
  const auto in = [](int u, int v, int u0, int u1, int v0, int v1) {
    return u >= u0 && u <= u1 && v >= v0 && v <= v1;
  };
  const auto column = [&](int u, int v) { return in(u, v, 60, 60, 50, 69); };
  const auto region = [&](int u, int v) {
    if (in(u, v, 0, 9, 0, 9) || in(u, v, 10, 19, 10, 29) || in(u, v, 0, 9, 30, 39) ||
        in(u, v, 90, 109, 80, 96))
      return 0;
    return in(u, v, 40, 79, 40, 69) || in(u, v, 85, 119, 0, 29) ? 2 : 1;
  };
  const auto surface = [&](int u, int v) {
    return region(u, v) == 1 || (region(u, v) == 0 && !in(u, v, 90, 109, 80, 96)) ||
           (in(u, v, 40, 79, 40, 69) && !column(u, v));
  };
  const PointCloud cloud =
      tasc::test::organized_cloud([&](int u, int v) { return column(u, v) ? 0.8 : 1.0; });
  std::vector<int> label(static_cast<std::size_t>(kW) * kH);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) label[px(u, v)] = region(u, v);
  const int g = o.seed_edge_gap_px;
  std::map<int, int> pairs;  // with region 1: region -> pairs
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      for (const auto& [du, dv] : {std::pair{g, 0}, std::pair{0, g}}) {
        if (u + du >= kW || v + dv >= kH) continue;
        const int a = region(u, v), b = region(u + du, v + dv);
        if (a != b && (a == 1 || b == 1) && surface(u, v) && surface(u + du, v + dv))
          ++pairs[a == 1 ? b : a];
      }
  ASSERT_EQ(pairs.size(), 2u);
  const pd::RegionContacts c = pd::region_contacts(cloud, crop, o, label);
  ASSERT_EQ(c.count({0, 1}), 1u);
  ASSERT_EQ(c.count({1, 2}), 1u);
  EXPECT_EQ(c.at({0, 1}), std::make_pair(pairs[0], pairs[0]));
  EXPECT_EQ(c.at({1, 2}), std::make_pair(pairs[2], pairs[2]));
}

namespace {

// split_colour_modes on one segment (label 0: the pixels where `in_segment`) of a frame whose
// depth is z(u, v) and colour colour(u, v): the label of every pixel afterwards (-1 none).
template <class Depth, class InSegment, class Colour>
std::vector<int> after_colour_modes(Depth z, InSegment in_segment, Colour colour,
                                    const GroundingOptions& o, int* n_cut = nullptr) {
  const PointCloud c = tasc::test::organized_cloud(z);
  const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
  std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      if (in_segment(u, v)) labels[px(u, v)] = 0;
  const int cut = pd::split_colour_modes(labels, rgb_image(colour), t, o);
  if (n_cut) *n_cut = cut;
  return labels;
}

}  // namespace

TEST(GroundingStages, ColourModesCutTwoUniformObjectsSideBySideAtTheirColourBoundary) {
  // Seen from 1 m (1 px = 1/600 m: 10 cm^2 = 360 px), two 30 x 30 px boxes (25 cm^2 each), 4 cm
  // high, touching side by side (u 20..49 and 50..79, v 30..59), given as one segment (one
  // watershed seed flooded both): a yellow one and a red one, with a blurred band between them
  // (u 47..52: the two colours mixed 0.9, 0.8, 0.7 | 0.3, 0.2, 0.1 yellow, the steepest step at
  // the boxes' boundary). Their chromaticities are over 25 apart, each uniform (Ashman's D
  // infinite): two objects, cut at the colour boundary (u 49 | 50).
  const std::array<std::uint8_t, 3> yellow{220, 190, 40}, red{200, 60, 60}, table{180, 150, 110};
  ASSERT_GT((chroma_of(220, 190, 40) - chroma_of(200, 60, 60)).norm(), 25.0);
  const auto boxes = [](int u, int v) { return in_rect(u, v, 20, 30, 79, 59); };
  const auto z = [&](int u, int v) { return boxes(u, v) ? kTableZ - 0.04 : kTableZ; };
  const auto mix = [](std::array<std::uint8_t, 3> a, std::array<std::uint8_t, 3> b, double w) {
    std::array<std::uint8_t, 3> m{};
    for (int e = 0; e < 3; ++e)
      m[static_cast<std::size_t>(e)] = static_cast<std::uint8_t>(std::lround(
          w * a[static_cast<std::size_t>(e)] + (1 - w) * b[static_cast<std::size_t>(e)]));
    return m;
  };
  const auto two_colours = [&](std::array<std::uint8_t, 3> left,
                               std::array<std::uint8_t, 3> right) {
    return [=](int u, int v) {
      if (!boxes(u, v)) return table;
      if (u < 47) return left;
      if (u > 52) return right;
      return mix(left, right, u < 50 ? (56 - u) / 10.0 : (53 - u) / 10.0);
    };
  };
  GroundingOptions o;
  ASSERT_TRUE(o.colour_mode_split);  // on by default (session 9)
  int n_cut = 0;
  for (const bool avx2 : {true, false}) {  // both copies of the nearest-of-four passes
    tasc::cpu::avx2_allowed() = avx2;
    const std::vector<int> l = after_colour_modes(z, boxes, two_colours(yellow, red), o, &n_cut);
    tasc::cpu::avx2_allowed() = true;
    EXPECT_EQ(n_cut, 1) << "avx2 allowed " << avx2;
    const int a = l[px(30, 45)], b = l[px(70, 45)];
    EXPECT_NE(a, b);
    EXPECT_TRUE(a == 0 || b == 0);  // one keeps the segment's label, the other is new (1)
    EXPECT_EQ(std::max(a, b), 1);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u)
        ASSERT_EQ(l[px(u, v)], !boxes(u, v) ? -1
                               : u <= 49    ? a
                                            : b)
            << u << "," << v << " avx2 allowed " << avx2;
  }
  // Alike colours (a warm white beside a white: under surface_colour_min_difference): one object.
  const std::vector<int> alike =
      after_colour_modes(z, boxes, two_colours({200, 200, 200}, {215, 200, 175}), o, &n_cut);
  EXPECT_EQ(n_cut, 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) ASSERT_EQ(alike[px(u, v)], boxes(u, v) ? 0 : -1);
  // One spread of colours: the two boxes painted as one ramp from the yellow (u 20) to the red
  // (u 79), linearly. The ramp's ends are as far apart as the two colours, but every colour in
  // between is there too: no two compact colours, one object.
  const std::vector<int> ramp = after_colour_modes(
      z, boxes,
      [&](int u, int v) { return boxes(u, v) ? mix(yellow, red, (79 - u) / 59.0) : table; }, o,
      &n_cut);
  EXPECT_EQ(n_cut, 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) ASSERT_EQ(ramp[px(u, v)], boxes(u, v) ? 0 : -1);
  // Both boxes printed: a 3 x 3 px blue dot every 6 px on white (each dot its own piece, so the
  // blue's largest piece holds under colour_mode_coherence of the blue; the white's holds all
  // of the white): the print is no part, one object.
  const auto printed = [&](int u, int v) {
    if (!boxes(u, v)) return table;
    return (u - 20) % 6 < 3 && (v - 30) % 6 < 3 ? std::array<std::uint8_t, 3>{40, 60, 200}
                                                : std::array<std::uint8_t, 3>{200, 200, 200};
  };
  const std::vector<int> print = after_colour_modes(z, boxes, printed, o, &n_cut);
  EXPECT_EQ(n_cut, 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) ASSERT_EQ(print[px(u, v)], boxes(u, v) ? 0 : -1);
  // A yellow block 24 x 24 px (576 px, 14 cm^2 at 0.94 m) standing on a red base 40 x 40 px, 2 cm
  // high: uniform and distinct, but all of the block's feet are inside the base's footprint
  // (stacked parts, a lid on its container): one object. With any overlap allowed, two.
  const auto base = [](int u, int v) { return in_rect(u, v, 30, 30, 69, 69); };
  const auto block = [](int u, int v) { return in_rect(u, v, 38, 38, 61, 61); };
  const auto stacked_z = [&](int u, int v) {
    return block(u, v) ? kTableZ - 0.06 : base(u, v) ? kTableZ - 0.02 : kTableZ;
  };
  const auto stacked_colour = [&](int u, int v) {
    return block(u, v) ? yellow : base(u, v) ? red : table;
  };
  const std::vector<int> stacked = after_colour_modes(stacked_z, base, stacked_colour, o, &n_cut);
  EXPECT_EQ(n_cut, 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) ASSERT_EQ(stacked[px(u, v)], base(u, v) ? 0 : -1);
  GroundingOptions any_overlap = o;
  any_overlap.colour_mode_max_overlap = 1.0;
  const std::vector<int> cut_anyway =
      after_colour_modes(stacked_z, base, stacked_colour, any_overlap, &n_cut);
  EXPECT_EQ(n_cut, 1);
  EXPECT_NE(cut_anyway[px(50, 50)], cut_anyway[px(32, 32)]);
  // Parts under the minimum visible area (30 cm^2: more than either box): one object.
  GroundingOptions big = o;
  big.min_visible_area_m2 = 0.003;
  after_colour_modes(z, boxes, two_colours(yellow, red), big, &n_cut);
  EXPECT_EQ(n_cut, 0);
  // The stage off.
  GroundingOptions off = o;
  off.colour_mode_split = false;
  after_colour_modes(z, boxes, two_colours(yellow, red), off, &n_cut);
  EXPECT_EQ(n_cut, 0);
}

TEST(GroundingStages, ColourModesCutTheSameUnderAGainAndAHaze) {
  // The two boxes of ColourModesCutTwoUniformObjectsSideBySideAtTheirColourBoundary (u 20..49 and
  // 50..79, v 30..59, one segment, a blurred band u 47..52) in table_e's toy block's and its
  // container lid's colours (the capture's medians, (201, 191, 95) and (174, 106, 122)), and a
  // shadow along the frame's top row (the frame's darkest pixels, as every capture has). Relit as
  // test_real_unseen does, c -> clip(g c + h): the same two objects, cut at the same column, at
  // every gain and haze. In pixel_chroma (dark offset 30) the two colours are 15.9 apart at the
  // capture but 14.2 apart, under surface_colour_min_difference (15), with haze +20.
  const Eigen::Vector3d block(201, 191, 95), lid(174, 106, 122), table(180, 150, 110),
      shadow(12, 10, 8);
  GroundingOptions o;
  ASSERT_GT((chroma_of(201, 191, 95) - chroma_of(174, 106, 122)).norm(),
            o.surface_colour_min_difference);
  ASSERT_LT((chroma_of(221, 211, 115) - chroma_of(194, 126, 142)).norm(),
            o.surface_colour_min_difference);
  const auto boxes = [](int u, int v) { return in_rect(u, v, 20, 30, 79, 59); };
  const auto z = [&](int u, int v) { return boxes(u, v) ? kTableZ - 0.04 : kTableZ; };
  for (const auto& [gain, haze] :
       {std::pair{1.0, 0.0}, std::pair{0.6, 0.0}, std::pair{0.8, 0.0}, std::pair{1.2, 0.0},
        std::pair{1.0, 20.0}, std::pair{1.0, 40.0}, std::pair{0.8, 20.0}}) {
    const auto relit = [&, gain = gain, haze = haze](const Eigen::Vector3d& c) {
      std::array<std::uint8_t, 3> out{};
      for (int e = 0; e < 3; ++e)
        out[static_cast<std::size_t>(e)] =
            static_cast<std::uint8_t>(std::clamp(std::lround(gain * c(e) + haze), 0L, 255L));
      return out;
    };
    const auto colour = [&](int u, int v) {
      if (v == 0) return relit(shadow);
      if (!boxes(u, v)) return relit(table);
      if (u < 47) return relit(block);
      if (u > 52) return relit(lid);
      const double w = u < 50 ? (56 - u) / 10.0 : (53 - u) / 10.0;
      return relit(w * block + (1 - w) * lid);
    };
    int n_cut = 0;
    const std::vector<int> l = after_colour_modes(z, boxes, colour, o, &n_cut);
    EXPECT_EQ(n_cut, 1) << "gain " << gain << ", haze " << haze;
    const int a = l[px(30, 45)], b = l[px(70, 45)];
    EXPECT_NE(a, b) << "gain " << gain << ", haze " << haze;
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u)
        ASSERT_EQ(l[px(u, v)], !boxes(u, v) ? -1
                               : u <= 49    ? a
                                            : b)
            << u << "," << v << ", gain " << gain << ", haze " << haze;
  }
}

TEST(GroundingStages, ColourModesKeepAWallBandUnderItsLidAsOneObject) {
  // A red lid 40 x 60 px, 6 cm high (u 20..59, v 20..79), and beside it in the image a yellow band
  // 7 px wide (u 60..66), 2 cm high: a can's side wall seen obliquely, whose feet lie on its lid's
  // outline, here 1.6 .. 11 mm outside the lid's footprint hull (1 px = 1.6 mm at 0.98 m): within
  // merge_gap_m (15 mm), so a band of the lid's object, not an object beside it, however
  // distinct the colours; with no tolerance (merge_gap_m 0) none of either's feet is in the
  // other's hull and the two are cut.
  const std::array<std::uint8_t, 3> yellow{220, 190, 40}, red{200, 60, 60}, table{180, 150, 110};
  const auto lid = [](int u, int v) { return in_rect(u, v, 20, 20, 59, 79); };
  const auto band = [](int u, int v) { return in_rect(u, v, 60, 20, 66, 79); };
  const auto segment = [&](int u, int v) { return lid(u, v) || band(u, v); };
  const auto z = [&](int u, int v) {
    return lid(u, v) ? kTableZ - 0.06 : band(u, v) ? kTableZ - 0.02 : kTableZ;
  };
  const auto colour = [&](int u, int v) { return lid(u, v) ? red : band(u, v) ? yellow : table; };
  GroundingOptions o;
  ASSERT_NEAR(o.merge_gap_m, 0.015, 1e-12);
  int n_cut = -1;
  const std::vector<int> one = after_colour_modes(z, segment, colour, o, &n_cut);
  EXPECT_EQ(n_cut, 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) ASSERT_EQ(one[px(u, v)], segment(u, v) ? 0 : -1);
  GroundingOptions no_tolerance = o;
  no_tolerance.merge_gap_m = 0.0;
  const std::vector<int> cut = after_colour_modes(z, segment, colour, no_tolerance, &n_cut);
  EXPECT_EQ(n_cut, 1);
  EXPECT_NE(cut[px(40, 50)], cut[px(63, 50)]);
}

TEST(GroundingStages, ColourModesCutFromMapsEachCutObjectToItsSegment) {
  // Three segments of boxes 4 cm high, 30 rows tall, apart on the table: segment 0 (u 5..64,
  // v 5..34) yellow on u 5..37 and red on u 38..64; segment 1 (u 70..114, v 5..34) all grey;
  // segment 2 (u 5..64, v 50..79) blue on u 5..31 and green on u 32..64. Each half is 27 or 33
  // columns (over 20 cm^2 at 0.96 m) of one uniform colour, the halves side by side: segments 0
  // and 2 are cut at their colour boundary, the larger half (33 columns) keeping the segment's
  // label, the other taking the next new label in segment order (red 3, blue 4); segment 1
  // stays. cut_from: per label, the segment a cut made it from, -1 for label 1.
  const std::array<std::uint8_t, 3> yellow{220, 190, 40}, red{200, 60, 60}, grey{150, 150, 150},
      blue{40, 60, 200}, green{60, 170, 60}, table{180, 150, 110};
  const auto segment_of = [](int u, int v) {
    if (in_rect(u, v, 5, 5, 64, 34)) return 0;
    if (in_rect(u, v, 70, 5, 114, 34)) return 1;
    if (in_rect(u, v, 5, 50, 64, 79)) return 2;
    return -1;
  };
  const auto colour = [&](int u, int v) {
    switch (segment_of(u, v)) {
      case 0:
        return u <= 37 ? yellow : red;
      case 1:
        return grey;
      case 2:
        return u <= 31 ? blue : green;
      default:
        return table;
    }
  };
  const auto expected_label = [&](int u, int v) {
    const int s = segment_of(u, v);
    if (s == 0 && u >= 38) return 3;
    if (s == 2 && u <= 31) return 4;
    return s;
  };
  const PointCloud c = tasc::test::organized_cloud(
      [&](int u, int v) { return segment_of(u, v) >= 0 ? kTableZ - 0.04 : kTableZ; });
  const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
  std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) labels[px(u, v)] = segment_of(u, v);
  const tasc::RgbImage img = rgb_image(colour);
  const GroundingOptions o;
  std::vector<int> cut_from;
  std::vector<int> l = labels;
  EXPECT_EQ(pd::split_colour_modes(l, img, t, o, &cut_from), 2);
  EXPECT_EQ(cut_from, (std::vector<int>{0, -1, 2, 0, 2}));
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) ASSERT_EQ(l[px(u, v)], expected_label(u, v)) << u << "," << v;
  // A vector that held something before: the same answer (per label, nothing kept from before).
  std::vector<int> reused(9, 7);
  l = labels;
  pd::split_colour_modes(l, img, t, o, &reused);
  EXPECT_EQ(reused, (std::vector<int>{0, -1, 2, 0, 2}));
  // The frame's black level handed in (the pipeline computes it once for segment_regions and
  // this stage): its own black level (40: the yellow and blue boxes' darkest channel, over 0.1 %
  // of the frame) gives the same cut; 255 relights every pixel to neutral grey, so no two parts
  // differ in colour and nothing is cut.
  ASSERT_EQ(pd::black_level(img), 40);
  l = labels;
  EXPECT_EQ(pd::split_colour_modes(l, img, t, o, &reused, 40), 2);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) ASSERT_EQ(l[px(u, v)], expected_label(u, v)) << u << "," << v;
  l = labels;
  EXPECT_EQ(pd::split_colour_modes(l, img, t, o, &reused, 255), 0);
  EXPECT_EQ(l, labels);
  // The split off: no label cut, one -1 per label.
  GroundingOptions off = o;
  off.colour_mode_split = false;
  l = labels;
  EXPECT_EQ(pd::split_colour_modes(l, img, t, off, &reused), 0);
  EXPECT_EQ(reused, (std::vector<int>{-1, -1, -1}));
  EXPECT_EQ(l, labels);
}

TEST(GroundingStages, ColourModesKeepEachCutObjectOnePieceJoiningStraysToTheirMostTouched) {
  // A cut segment (u 10..44, v 10..29, and a 2 x 2 px block at u 60..61, v 10..11 apart from
  // it) in three objects: 0 on u 10..24, 1 on u 25..34, 2 on u 35..44 and the block, with
  //  - an island of 1 (u 14..16, v 14..16) inside 0: touches only 0, joins it;
  //  - an island of 0 (u 33..35, v 20..22) across the 1 | 2 boundary: 7 pixel pairs with 1
  //    (3 to its left, 2 above and 2 below u 33..34), 5 with 2 (3 to its right, 1 above and 1
  //    below u 35): joins 1;
  //  - 0 and 1 swapped at (24, 25) | (25, 25): each pixel touches its own object's largest piece
  //    at two corners (8-connected), so both stay;
  //  - the block of 2: 2's second piece, touching no other object (outside the segment all
  //    round): stays.
  const auto in_segment = [](int u, int v) {
    return in_rect(u, v, 10, 10, 44, 29) || in_rect(u, v, 60, 10, 61, 11);
  };
  const auto region = [](int u, int) { return u <= 24 ? 0 : u <= 34 ? 1 : 2; };
  const auto given = [&](int u, int v) {
    if (in_rect(u, v, 14, 14, 16, 16)) return 1;
    if (in_rect(u, v, 33, 20, 35, 22)) return 0;
    if (u == 24 && v == 25) return 1;
    if (u == 25 && v == 25) return 0;
    return region(u, v);
  };
  const auto expected = [&](int u, int v) {
    if (in_rect(u, v, 14, 14, 16, 16)) return 0;
    if (in_rect(u, v, 33, 20, 35, 22)) return 1;
    return given(u, v);
  };
  std::vector<std::uint32_t> segment;
  std::vector<int> object;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      if (in_segment(u, v)) {
        segment.push_back(px(u, v));
        object.push_back(given(u, v));
      }
  pd::keep_objects_connected(object, 3, segment, kW, kH);
  ASSERT_EQ(object.size(), segment.size());
  for (std::size_t k = 0; k < segment.size(); ++k) {
    const int u = static_cast<int>(segment[k]) % kW, v = static_cast<int>(segment[k]) / kW;
    EXPECT_EQ(object[k], expected(u, v)) << u << "," << v;
  }
  // Each object one piece already: nothing moves.
  std::vector<int> regions;
  for (std::uint32_t p : segment)
    regions.push_back(region(static_cast<int>(p) % kW, static_cast<int>(p) / kW));
  std::vector<int> same = regions;
  pd::keep_objects_connected(same, 3, segment, kW, kH);
  EXPECT_EQ(same, regions);
}

// keep_objects_connected's checks on what a caller gives it (split_colour_modes' own call
// passes them by construction): each throw names the field and the value, and an empty segment
// returns without work (its box would be empty: cv::Mat of negative size).
TEST(GroundingStages, KeepObjectsConnectedRejectsObjectsThatDoNotFitTheSegment) {
  using tasc::test::contains;
  const auto thrown = [](const auto& call) { return tasc::test::invalid_argument_message(call); };
  const std::vector<std::uint32_t> segment{px(1, 1), px(2, 1), px(3, 1)};
  std::vector<int> object{0, 1};  // one short
  std::string what = thrown([&] { pd::keep_objects_connected(object, 2, segment, kW, kH); });
  EXPECT_TRUE(contains(what, "object holds 2 entries, px 3")) << what;
  object = {0, 2, 1};  // object 2 of two
  what = thrown([&] { pd::keep_objects_connected(object, 2, segment, kW, kH); });
  EXPECT_TRUE(contains(what, "object[1] = 2 is outside 0 .. n_objects - 1 (2 objects)")) << what;
  object = {0, 1, -1};
  what = thrown([&] { pd::keep_objects_connected(object, 2, segment, kW, kH); });
  EXPECT_TRUE(contains(what, "object[2] = -1")) << what;
  object = {0, 1, 1};
  const std::vector<std::uint32_t> outside{px(1, 1), px(2, 1), static_cast<std::uint32_t>(kW * kH)};
  what = thrown([&] { pd::keep_objects_connected(object, 2, outside, kW, kH); });
  EXPECT_TRUE(contains(what, "px[2] = " + std::to_string(kW * kH) + " is outside")) << what;
  what = thrown([&] { pd::keep_objects_connected(object, 2, segment, 0, kH); });
  EXPECT_TRUE(contains(what, "width_px 0")) << what;
  // A pixel listed twice (it would count twice in its piece's size), and one out of order.
  const std::vector<std::uint32_t> repeated{px(1, 1), px(2, 1), px(2, 1)};
  what = thrown([&] { pd::keep_objects_connected(object, 2, repeated, kW, kH); });
  EXPECT_TRUE(contains(what, "px[2] = " + std::to_string(px(2, 1)) +
                                 " is not above px[1] = " + std::to_string(px(2, 1))))
      << what;
  const std::vector<std::uint32_t> unordered{px(2, 1), px(1, 1), px(3, 1)};
  what = thrown([&] { pd::keep_objects_connected(object, 2, unordered, kW, kH); });
  EXPECT_TRUE(contains(what, "px[1] = " + std::to_string(px(1, 1)) + " is not above px[0]"))
      << what;
  // The same input, fitting: nothing thrown, nothing moved (each object one piece).
  pd::keep_objects_connected(object, 2, segment, kW, kH);
  EXPECT_EQ(object, (std::vector<int>{0, 1, 1}));
  std::vector<int> none;
  EXPECT_NO_THROW(pd::keep_objects_connected(none, 2, {}, kW, kH));
  EXPECT_TRUE(none.empty());
}

TEST(GroundingStages, MergeAndAttachedPartsDoNotJoinWhatAColourCutParted) {
  // The scene of MergeJoinsAStackedPieceButNotANeighbour (a block standing on a base, a box
  // beside them): the block joins the base, unless split_colour_modes cut the two from one
  // segment (the same cut segment, given to make_clusters per label): then they stay apart in
  // merge_pieces (join_attached_parts: AttachedPartsDoNotJoinAHandleTheColourCutParted).
  const BlockOnBase scene = block_on_base_beside_box(41);
  const pd::TableGeometry t(scene.cloud, scene.plane, tasc::test::grid_camera());
  GroundingOptions o;
  const int max_label = *std::max_element(scene.labels.begin(), scene.labels.end());
  const std::vector<int> one_cut(static_cast<std::size_t>(max_label + 1), 7);
  pd::ClusterSet set = pd::make_clusters(scene.labels, t, 10, &one_cut);
  ASSERT_EQ(set.clusters.size(), 3u);
  for (std::size_t k = 0; k < set.clusters.size(); ++k)  // labels 0, 1, 2 in order
    EXPECT_EQ(set.clusters[k].colour_cuts,
              (std::vector<pd::ColourCutObject>{{7, static_cast<int>(k)}}));
  pd::merge_pieces(set.clusters, t, o);
  EXPECT_EQ(sorted_sizes(set.clusters), (std::vector<std::size_t>{36, 100, 364}));
  // Not cut (-1 per label): the block joins the base.
  const std::vector<int> no_cut(static_cast<std::size_t>(max_label + 1), -1);
  pd::ClusterSet whole = pd::make_clusters(scene.labels, t, 10, &no_cut);
  pd::merge_pieces(whole.clusters, t, o);
  EXPECT_EQ(sorted_sizes(whole.clusters), (std::vector<std::size_t>{100, 400}));
}

TEST(GroundingStages, MergeKeepsWhatAColourCutPartedApartThroughAnAbsorbedPiece) {
  // A tower seen from above: label 0 a base 20 x 20 px at 5 cm (300 px seen), label 1 a block
  // 10 x 10 px on it at 8 cm (84 px seen), label 2 a cap 4 x 4 px on the block at 11 cm (16 px).
  // Each stands inside the footprints under it, so without cuts merge_pieces stacks all three
  // into the base (the cap is taken first: the base is skipped when a cut parted the two, then
  // the block takes it). When one cut made the base and the cap (two objects of segment 5), the
  // cap joins the block, and the block (now holding the cap) must not join the base, whether
  // the block was cut from another segment (6) or not cut at all: a cut parted a piece of it from
  // the base. Different cuts for base and cap part nothing.
  const auto shape = [](int u, int v) {
    if (in_rect(u, v, 28, 28, 31, 31)) return 2;
    if (in_rect(u, v, 25, 25, 34, 34)) return 1;
    if (in_rect(u, v, 20, 20, 39, 39)) return 0;
    return -1;
  };
  constexpr double kHeight_m[3] = {0.05, 0.08, 0.11};
  const PointCloud cloud = box_cloud(shape, [&](int k) { return kHeight_m[k]; });
  std::vector<int> labels = label_image(shape);
  const pd::TableGeometry t(cloud, table_plane(cloud), tasc::test::grid_camera());
  const GroundingOptions o;
  const auto merged = [&](const std::vector<int>& cut_from) {
    pd::ClusterSet set = pd::make_clusters(labels, t, 10, &cut_from);
    EXPECT_EQ(set.clusters.size(), 3u);
    pd::merge_pieces(set.clusters, t, o);
    return sorted_sizes(set.clusters);
  };
  const std::vector<std::size_t> one{400}, parted{100, 300};
  EXPECT_EQ(merged({-1, -1, -1}), one);
  EXPECT_EQ(merged({5, 7, 6}), one);      // three cuts: nothing parted
  EXPECT_EQ(merged({5, -1, 5}), parted);  // the block not cut
  EXPECT_EQ(merged({5, 6, 5}), parted);   // the block cut from another segment
}

TEST(GroundingStages, RankRangeByCountingEqualsSorting) {
  // Against std::sort of the whole set: random sets small and large (the counting path starts at
  // a few hundred values), continuous, with heavy ties (8-bit chromaticities take few values),
  // concentrated in one narrow mode with far outliers (most values in one bin), all equal; random
  // rank ranges, single ranks (medians, 90th percentiles) and whole sets.
  tasc::Rng rng(20261217);
  int counted = 0;
  for (int trial = 0; trial < 800; ++trial) {
    const auto n = static_cast<std::size_t>(rng.bernoulli(0.3) ? rng.uniform_int(1, 300)
                                                               : rng.uniform_int(300, 8000));
    const int kind = static_cast<int>(rng.uniform_int(0, 3));
    std::vector<double> values(n);
    for (double& x : values) {
      const double u = rng.uniform(0.0, 90.0);
      x = kind == 0   ? u
          : kind == 1 ? 100.0 * std::round(u * 2.55) / (std::round(rng.uniform(0.0, 765.0)) + 30.0)
          : kind == 2 ? (rng.bernoulli(0.01) ? rng.uniform(-1e3, 1e3) : 40.0 + 1e-9 * u)
                      : 7.5;
    }
    std::vector<double> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    auto first = static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(n) - 1));
    auto last = static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(n) - 1));
    if (first > last) std::swap(first, last);
    if (rng.bernoulli(0.3)) last = first + std::min<std::size_t>(n - 1 - first, 3);
    if (rng.bernoulli(0.05)) first = 0, last = n - 1;
    // Both paths (the bins and the extremes 4 values per AVX2 step where the CPU has it).
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      std::vector<double> out{1.0, 2.0};  // overwritten
      pd::rank_range(values, first, last, out);
      std::vector<double> scratch;
      const double median = pd::rank_value(values, n / 2, scratch);
      const double p90 = pd::rank_value(values, (9 * n) / 10, scratch);
      tasc::cpu::avx2_allowed() = true;
      ASSERT_EQ(out.size(), last - first + 1) << trial << ", avx2 " << avx2;
      for (std::size_t t = 0; t < out.size(); ++t)
        ASSERT_EQ(out[t], sorted[first + t]) << trial << ", avx2 " << avx2;
      ASSERT_EQ(median, sorted[n / 2]) << trial << ", avx2 " << avx2;
      ASSERT_EQ(p90, sorted[(9 * n) / 10]) << trial << ", avx2 " << avx2;
    }
    counted += n >= 300;
  }
  EXPECT_GT(counted, 450);
}

TEST(GroundingStages, BleedBandMediansFromBinnedValuesEqualBruteForce) {
  // Brute force: random channel values (few distinct ones, so ties occur, also across bin
  // edges, or continuous; small sets in one bin and large ones in many), a random subset of k
  // removed, or k random values added (also far outside the set's range, into its end bins); the
  // median (element m / 2 of the m values sorted here with std::sort) of what is left must equal
  // median_without / median_with.
  tasc::Rng rng(20261216);
  const auto median_of = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  int trials_without = 0, outside = 0, many_bins = 0, crowded = 0;
  pd::BinScratch scratch;
  for (int trial = 0; trial < 6000; ++trial) {
    const auto n = static_cast<std::size_t>(rng.bernoulli(0.8) ? rng.uniform_int(1, 60)
                                                               : rng.uniform_int(60, 3000));
    const bool ties = rng.bernoulli(0.5);
    // Peaked: 95 % of the values within 0.01 of 35 (one bin holds most of a set: a uniformly
    // coloured face, where the selection in that bin does the work), the rest anywhere.
    const bool peaked = rng.bernoulli(0.25);
    auto draw = [&](double lo, double hi) {
      if (peaked && rng.bernoulli(0.95)) {
        const double x = 35.0 + rng.uniform(-0.01, 0.01);
        return ties ? std::round(x * 1000.0) / 1000.0 : x;
      }
      return ties ? std::round(rng.uniform(lo, hi) / 5.0) * 5.0 : rng.uniform(lo, hi);
    };
    std::vector<double> values(n);
    for (double& x : values) x = draw(20.0, 50.0);
    // Both paths for the bins (4 values per AVX2 step where the CPU has it; the queries bin their
    // values one at a time, ValueBins::of, so the two must agree), alternate trials.
    tasc::cpu::avx2_allowed() = trial % 2 == 0;
    pd::BinnedValues w = pd::binned_values(values);  // the queries reorder values within bins
    tasc::cpu::avx2_allowed() = true;
    ASSERT_EQ(w.values.size(), n);
    many_bins += w.bins.bins > 4;
    for (std::size_t b = 0; b + 1 < w.start.size(); ++b)
      crowded += n >= 200 && 3 * (w.start[b + 1] - w.start[b]) >= n;
    ASSERT_EQ(pd::median_without(w, {}, scratch), median_of(values)) << trial;
    const auto k = static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(n) + 5));
    // Removed: a random k-subset (k < n, any order), by a partial Fisher-Yates shuffle.
    if (k < n) {
      std::vector<double> rest = values;
      for (std::size_t t = 0; t < k; ++t) {
        const auto pick = static_cast<std::size_t>(
            rng.uniform_int(static_cast<std::int64_t>(t), static_cast<std::int64_t>(n) - 1));
        std::swap(rest[t], rest[pick]);
      }
      const std::vector<double> removed(rest.begin(),
                                        rest.begin() + static_cast<std::ptrdiff_t>(k));
      rest.erase(rest.begin(), rest.begin() + static_cast<std::ptrdiff_t>(k));
      ASSERT_EQ(pd::median_without(w, removed, scratch), median_of(rest)) << trial;
      ++trials_without;
    }
    // Added: k values from a range that may reach outside the set's.
    std::vector<double> added(k), grown = values;
    const double a0 = rng.uniform(0.0, 70.0), a1 = a0 + rng.uniform(0.0, 20.0);
    for (double& x : added) x = draw(a0, a1);
    grown.insert(grown.end(), added.begin(), added.end());
    const double m = median_of(grown);
    ASSERT_EQ(pd::median_with(w, added, scratch), m) << trial;
    outside += m < *std::min_element(values.begin(), values.end()) ||
               m > *std::max_element(values.begin(), values.end());
  }
  EXPECT_GT(trials_without, 3000);
  EXPECT_GT(outside, 100);  // medians that the added values carry outside the set's range
  EXPECT_GT(many_bins, 1000);
  EXPECT_GT(crowded, 100);  // sets with one bin holding a third of them or more
}

TEST(GroundingStages, DistinctLightnessNeedsAlikeNormalsAndARatioNeitherSpreadExplains) {
  GroundingOptions o;
  o.lightness_min_log_ratio = 1.1;
  o.lightness_max_normal_angle_deg = 10.0;
  o.surface_colour_spread_factor = 4.0;
  // A white and a black matte surface: r + g + b = 690 and 90, lightnesses ln(720) and ln(120).
  pd::SurfaceColour white, black;
  white.lightness = std::log(720.0);
  black.lightness = std::log(120.0);  // 1.79 apart: a 6:1 albedo ratio
  EXPECT_TRUE(pd::distinct_lightness(white, black, 2.0, o));
  EXPECT_TRUE(pd::distinct_lightness(black, white, 2.0, o));
  // Normals 30 degrees apart: shading alone can make such a ratio (a lit and a shaded face).
  EXPECT_FALSE(pd::distinct_lightness(white, black, 30.0, o));
  // A surface whose own brightness varies this much (print, a cast shadow over part of it).
  black.lightness_spread = 0.45;  // 4 x 0.45 = 1.8 > 1.79
  EXPECT_FALSE(pd::distinct_lightness(white, black, 2.0, o));
  black.lightness_spread = 0.44;  // 1.76 < 1.79
  EXPECT_TRUE(pd::distinct_lightness(white, black, 2.0, o));
  // The same paint at half the light (ln 2 = 0.69 apart): below the minimum ratio.
  black.lightness_spread = 0.0;
  black.lightness = white.lightness - std::log(2.0);
  EXPECT_FALSE(pd::distinct_lightness(white, black, 0.0, o));
  o.lightness_min_log_ratio = 0.0;  // off
  black.lightness = std::log(120.0);
  EXPECT_FALSE(pd::distinct_lightness(white, black, 0.0, o));
}

TEST(GroundingStages, SurfaceLightnessIsTheMedianLogIntensityAndItsSpread) {
  // Rows 0..7 white (200, 200, 200), rows 8..9 black (20, 20, 20): the median is white's
  // ln(600 + offset), the 90th percentile of the distances a black pixel's.
  const auto [img, all, white] = two_colour_patch({200, 200, 200}, {20, 20, 20});
  const double l_white = std::log(600.0 + pd::kChromaDarkOffset);
  const double l_black = std::log(60.0 + pd::kChromaDarkOffset);
  const pd::SurfaceColour w = pd::surface_colour(img, white);
  EXPECT_NEAR(w.lightness, l_white, 1e-12);
  EXPECT_NEAR(w.lightness_spread, 0.0, 1e-12);
  const pd::SurfaceColour m = pd::surface_colour(img, all);
  EXPECT_NEAR(m.lightness, l_white, 1e-12);
  EXPECT_NEAR(m.lightness_spread, l_white - l_black, 1e-12);
}

TEST(GroundingStages, FlatNeutralSurfacesOfDifferentLightnessStayApartInLccp) {
  // Two 20 x 20 px boxes, 4 cm high, touching side by side (flat coplanar tops: LCCP joins them),
  // both neutral (chromaticities 12 apart: below the chromaticity cue): white beside black stays
  // two segments; the same grey at half the light is one; with the cue off, one.
  const auto left = in_left_box, right = in_right_box;
  const TwoBoxes boxes = two_touching_boxes();
  const PointCloud& c = boxes.cloud;
  const std::vector<std::uint8_t>& cand = boxes.cand;
  const auto paint = [&](std::array<std::uint8_t, 3> l, std::array<std::uint8_t, 3> r) {
    return rgb_image([=](int u, int v) {
      return left(u, v) ? l : right(u, v) ? r : std::array<std::uint8_t, 3>{180, 150, 110};
    });
  };
  GroundingOptions o;
  o.object_split = tasc::ObjectSplit::kWatershedLccp;
  const tasc::RgbImage white_black = paint({230, 230, 230}, {30, 30, 30});
  EXPECT_EQ(segment_count(c, white_black, cand, o), 2u);
  EXPECT_EQ(segment_count(c, paint({200, 200, 200}, {100, 100, 100}), cand, o), 1u);
  o.lightness_min_log_ratio = 0.0;
  EXPECT_EQ(segment_count(c, white_black, cand, o), 1u);
}

TEST(GroundingStages, ALitAndAShadedFaceOfOneObjectStayOneSegment) {
  // A ridge (a roof 40 x 20 px, 2 cm above the table at its eaves, faces tilted 30 degrees
  // toward u: normals 60 degrees apart, a convex crease), its left face lit (200, 200, 200) and
  // its right face in shade (50, 50, 50): the same lightness ratio as white against black
  // (ln(630 / 180) = 1.25 > 1.1), but shading explains it: one segment.
  const auto roof = [](int u, int v) { return in_rect(u, v, 30, 30, 69, 49); };
  const double slope = std::tan(30.0 * tasc::kPi / 180.0) / kF;  // metres of z per pixel of u
  const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
    return roof(u, v) ? kTableZ - 0.02 - slope * (20.0 - std::abs(u - 49.5)) : kTableZ;
  });
  std::vector<std::uint8_t> cand(static_cast<std::size_t>(kW * kH), 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) cand[px(u, v)] = roof(u, v);
  const tasc::RgbImage img = rgb_image([&](int u, int v) {
    return !roof(u, v) ? std::array<std::uint8_t, 3>{180, 150, 110}
           : u < 50    ? std::array<std::uint8_t, 3>{200, 200, 200}
                       : std::array<std::uint8_t, 3>{50, 50, 50};
  });
  GroundingOptions o;
  o.object_split = tasc::ObjectSplit::kWatershedLccp;
  EXPECT_EQ(segment_count(c, img, cand, o), 1u);
  // Without the normal condition the ratio would cut the crease.
  o.lightness_max_normal_angle_deg = 90.0;
  EXPECT_EQ(segment_count(c, img, cand, o), 2u);
}

TEST(GroundingStages, MergeKeepsAUniformlyDifferentStackedPieceApart) {
  // The block on the base (inside its footprint: the stacked rule joins it) with surface colours
  // set by hand: a green block on a black base stays apart; a base whose own print spreads as
  // far as that difference, or a block of the base's colour, joins.
  const BlockOnBase scene = block_on_base_beside_box(41);
  const pd::TableGeometry t(scene.cloud, scene.plane, tasc::test::grid_camera());
  GroundingOptions o;
  auto clusters_after_merge = [&](double block_chroma_g, double base_spread) {
    pd::ClusterSet set = pd::make_clusters(scene.labels, t, 10);
    pd::SurfaceColour base, block, box;
    base.chroma = Eigen::Vector3d(30, 30, 30);
    base.spread = base_spread;
    block.chroma = Eigen::Vector3d(30, block_chroma_g, 30);
    box.chroma = base.chroma;
    set.clusters[0].surface = base;
    set.clusters[1].surface = block;
    set.clusters[2].surface = box;
    pd::merge_pieces(set.clusters, t, o);
    return std::count_if(set.clusters.begin(), set.clusters.end(),
                         [](const pd::PixelCluster& cl) { return !cl.pixels.empty(); });
  };
  EXPECT_EQ(clusters_after_merge(60.0, 0.0), 3);  // 30 apart, uniform: block, base, box
  EXPECT_EQ(clusters_after_merge(60.0, 8.0), 2);  // 4 x 8 = 32 > 30: texture explains it
  EXPECT_EQ(clusters_after_merge(30.0, 0.0), 2);  // same colour: the stacked piece joins
}

TEST(GroundingStages, MergeJoinsABrokenPieceOnlyOfAColourTheLargerOneHas) {
  // A 30 x 30 px cluster 5 cm high with a 10 x 10 px notch, and a 15 x 10 px piece 4 cm high
  // filling the notch and reaching 5 px beyond it: two thirds of its image box inside the
  // larger one's, 1 cm from it in 3-D (within merge_gap_m), two thirds of its footprint inside
  // the larger one's (under merge_footprint_fraction): only the broken-piece rule can join it.
  // Surface colours by hand: the larger one grey (30, 30, 30) with spread 5; a piece 10 away in
  // chromaticity joins (within surface_colour_min_difference), one 25 away does not (not a colour
  // the larger one has), though it is not distinct_surfaces (its own spread 10: 4 x 10 > 25); a
  // larger one whose spread is 30 has that colour: it joins.
  auto notch = [](int u, int v) { return in_rect(u, v, 40, 30, 49, 39); };
  auto big = [&](int u, int v) { return in_rect(u, v, 20, 20, 49, 49) && !notch(u, v); };
  auto piece = [](int u, int v) { return in_rect(u, v, 40, 30, 54, 39); };
  const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
    if (big(u, v)) return kTableZ - 0.05;
    if (piece(u, v)) return kTableZ - 0.04;
    return kTableZ;
  });
  std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) labels[px(u, v)] = big(u, v) ? 0 : piece(u, v) ? 1 : -1;
  const pd::CameraPlane plane = table_plane(c);
  const pd::TableGeometry t(c, plane, tasc::test::grid_camera());
  GroundingOptions o;
  auto clusters_after_merge = [&](double piece_chroma_g, double big_spread) {
    pd::ClusterSet set = pd::make_clusters(labels, t, 10);
    pd::SurfaceColour b, p;
    b.chroma = Eigen::Vector3d(30, 30, 30);
    b.spread = big_spread;
    p.chroma = Eigen::Vector3d(30, piece_chroma_g, 30);
    p.spread = 10.0;
    set.clusters[0].surface = b;
    set.clusters[1].surface = p;
    EXPECT_FALSE(pd::distinct_surfaces(b, p, o));
    pd::merge_pieces(set.clusters, t, o);
    return std::count_if(set.clusters.begin(), set.clusters.end(),
                         [](const pd::PixelCluster& cl) { return !cl.pixels.empty(); });
  };
  EXPECT_EQ(clusters_after_merge(40.0, 5.0), 1);   // 10 <= max(15, 5): a piece of it
  EXPECT_EQ(clusters_after_merge(55.0, 5.0), 2);   // 25 > 15: not its colour
  EXPECT_EQ(clusters_after_merge(55.0, 30.0), 1);  // 25 <= 30: its print has that colour
}

TEST(GroundingStages, SupportIsALevelTopUnderTheObjectNotABoxBesideAFlankOrAnInside) {
  // Seen straight down, table 1 m away (1 px = 1.6 mm at 5 cm). (a) The block on its base: the
  // base is its support, not the other way round; the box beside the base (touching it in the
  // image, 12 cm) is not over it: its footprint centroid is outside the base's footprint.
  {
    const BlockOnBase scene = block_on_base_beside_box(40);
    const pd::TableGeometry t(scene.cloud, scene.plane, tasc::test::grid_camera());
    const pd::ClusterSet set = pd::make_clusters(scene.labels, t, 10);
    ASSERT_EQ(set.clusters.size(), 3u);
    const GroundingOptions o;
    EXPECT_TRUE(pd::is_support_of(set.clusters[0], set.clusters[1], t, o));
    EXPECT_FALSE(pd::is_support_of(set.clusters[1], set.clusters[0], t, o));
    EXPECT_FALSE(pd::is_support_of(set.clusters[0], set.clusters[2], t, o));
  }
  // (b) A 10 x 10 px box 10 cm high in a ring 8 px wide around it: a level ring 5 cm high (the
  // top of a wider object under it) is its support; the same ring falling away from it at 45 deg
  // (a flank cut from the object, steeper than atan 0.5) is not.
  for (const bool level : {true, false}) {
    auto ring = [](int u, int v) {
      return std::max(std::max(50 - u, u - 59), std::max(40 - v, v - 49));  // 1..8 in the ring
    };
    const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
      const int d = ring(u, v);
      if (d <= 0) return kTableZ - 0.10;
      if (d > 8) return kTableZ;
      const double pitch_m = (kTableZ - 0.05) / kF;  // one pixel on the table near the ring
      return kTableZ - (level ? 0.05 : 0.05 - (d - 1) * pitch_m);
    });
    std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) {
        const int d = ring(u, v);
        labels[px(u, v)] = d <= 0 ? 0 : d <= 8 ? 1 : -1;
      }
    const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
    const pd::ClusterSet set = pd::make_clusters(labels, t, 10);
    ASSERT_EQ(set.clusters.size(), 2u);
    EXPECT_EQ(pd::is_support_of(set.clusters[1], set.clusters[0], t, GroundingOptions()), level)
        << (level ? "level ring" : "sloped ring");
  }
  // (c) A cup: rim 9..12 px from its axis, 8 cm; floor inside it, 1 cm, level and under the rim,
  // but seen through the rim's opening: the cup's inside, not its support.
  {
    const auto shape = [](int u, int v) {
      const int d2 = (u - 60) * (u - 60) + (v - 50) * (v - 50);
      return d2 < 81 ? 1 : d2 <= 144 ? 0 : -1;
    };
    const PointCloud c = box_cloud(shape, [&](int k) { return k == 0 ? 0.08 : 0.01; });
    std::vector<int> labels = label_image(shape);
    const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
    const pd::ClusterSet set = pd::make_clusters(labels, t, 10);
    ASSERT_EQ(set.clusters.size(), 2u);
    EXPECT_FALSE(pd::is_support_of(set.clusters[1], set.clusters[0], t, GroundingOptions()));
  }
}

TEST(GroundingStages, MergeKeepsTheSupportUnderTheLargerClusterApart) {
  // A box (10 cm, 30 x 30 px) on a scale (4 cm, 43 x 38 px), the box's cluster holding a 5 px
  // strip of the scale beside it (a watershed region across the box's edge, as in
  // stack10-top-02): the rest of the scale is a smaller piece whose image box is mostly inside
  // the larger cluster's and which touches its strip (the broken-piece rule's conditions). The
  // box stands on it: it stays apart. With only the scale's right part as the piece (the box's
  // centre is not over it) it joins as before.
  for (const bool whole_scale : {true, false}) {
    auto box = [](int u, int v) { return in_rect(u, v, 40, 30, 69, 59); };
    auto strip = [](int u, int v) { return in_rect(u, v, 70, 30, 74, 59); };
    auto scale = [&](int u, int v) {
      return in_rect(u, v, whole_scale ? 36 : 60, 26, 78, 63) && !box(u, v) && !strip(u, v);
    };
    const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
      if (box(u, v)) return kTableZ - 0.10;
      if (strip(u, v) || in_rect(u, v, 36, 26, 78, 63)) return kTableZ - 0.04;
      return kTableZ;
    });
    std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
    std::size_t n_big = 0, n_piece = 0;
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) {
        if (box(u, v) || strip(u, v)) {
          labels[px(u, v)] = 0;
          ++n_big;
        } else if (scale(u, v)) {
          labels[px(u, v)] = 1;
          ++n_piece;
        }
      }
    const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
    pd::ClusterSet set = pd::make_clusters(labels, t, 10);
    ASSERT_EQ(set.clusters.size(), 2u);
    pd::merge_pieces(set.clusters, t, GroundingOptions());
    if (whole_scale) {
      EXPECT_EQ(sorted_sizes(set.clusters), (std::vector<std::size_t>{n_piece, n_big}));
    } else {
      EXPECT_EQ(sorted_sizes(set.clusters), (std::vector<std::size_t>{n_piece + n_big}));
    }
  }
}

// The scene of the stands_on_level_of tests, seen straight down, table 1 m away (1 px = 1.57 mm
// there): a lid 60 x 50 px at 6 cm with a block 20 x 20 px at 10 cm lying on it (label 0: one
// cluster, two levels) and a box 26 x 26 px on the lid beside the block, 2 px of lid between them
// (label 1), box_m(u, v) high at its pixel (u, v).
struct LidScene {
  PointCloud cloud;
  std::vector<int> labels;
};
bool in_lid(int u, int v) { return in_rect(u, v, 20, 20, 79, 69); }
bool in_lid_block(int u, int v) { return in_rect(u, v, 50, 25, 69, 44); }
bool in_lid_box(int u, int v) { return in_rect(u, v, 22, 22, 47, 47); }
template <typename F>
LidScene lid_scene(F box_m) {
  return {tasc::test::organized_cloud([&](int u, int v) {
            if (in_lid_box(u, v)) return kTableZ - box_m(u, v);
            if (in_lid_block(u, v)) return kTableZ - 0.10;
            return in_lid(u, v) ? kTableZ - 0.06 : kTableZ;
          }),
          label_image([](int u, int v) { return in_lid_box(u, v) ? 1
                                                : in_lid(u, v)   ? 0
                                                                 : -1; })};
}

TEST(GroundingStages, AnObjectStandsOnOneLevelOfAClusterWithTwo) {
  // lid_scene: the block's top is the cluster's 99th height percentile. A box at `box_m` stands
  // on the lid beside the block (visible area 12 cm^2 at 20 cm, over min_visible_area_m2).
  // The contact (lid pixels within 2 px of the box) is the lid's, under stacked_top_fraction 0.8
  // of the block's top, so is_support_of's one contact height does not see it standing there; on
  // the lid's level (1924 level pixels, about 4.7e-3 m^2) it does. A box at 6.5 cm is a flat
  // piece of the lid (median under 6 + 0.8 cm): not an object on it.
  for (const double box_m : {0.20, 0.065}) {
    const LidScene scene = lid_scene([&](int, int) { return box_m; });
    const PointCloud& c = scene.cloud;
    const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
    pd::ClusterSet set = pd::make_clusters(scene.labels, t, 10);
    ASSERT_EQ(set.clusters.size(), 2u);
    const GroundingOptions o;
    const pd::PixelCluster& two_levels = set.clusters[0];
    const pd::PixelCluster& upper = set.clusters[1];
    ASSERT_EQ(two_levels.pixels.size(), 60u * 50u - 26u * 26u);
    EXPECT_FALSE(pd::is_support_of(two_levels, upper, t, o)) << box_m;
    const bool stands = box_m > 0.1;
    EXPECT_EQ(pd::stands_on_level_of(two_levels, upper, t, o), stands) << box_m;
    EXPECT_FALSE(pd::stands_on_level_of(upper, two_levels, t, o)) << box_m;
    // The merge: the box's footprint lies inside the cluster's (the stacked rule); standing on
    // the lid, it stays apart; the flat piece joins.
    pd::merge_pieces(set.clusters, t, o);
    EXPECT_EQ(sorted_sizes(set.clusters),
              stands ? (std::vector<std::size_t>{26u * 26u, 60u * 50u - 26u * 26u})
                     : (std::vector<std::size_t>{60u * 50u}))
        << box_m;
  }
}

TEST(GroundingStages, StandingOnALevelNeedsTheMedianAboveIt) {
  // lid_scene with the box's left 16 of 26 columns at
  // 6.5 cm (a flat piece of the lid) and the rest at 20 cm: its top (20 cm) is over the cluster's
  // (10 cm) and nothing of it is below the lid's level, so only the median test (6.5 cm against
  // the lid's 6 + 0.8 cm) says it is no object standing there. With the left part at 10 cm (its
  // median) it stands. A part seen at 3 cm (under the lid's level less 0.8 cm: 5th percentile)
  // makes it no box standing on the lid either.
  const auto box_left = [](int u, int v) { return in_rect(u, v, 22, 22, 37, 47); };
  struct Case {
    double left_m;
    bool stands;
  };
  for (const Case k : {Case{0.065, false}, Case{0.10, true}, Case{0.03, false}}) {
    const LidScene scene =
        lid_scene([&](int u, int v) { return box_left(u, v) ? k.left_m : 0.20; });
    const PointCloud& c = scene.cloud;
    const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
    const pd::ClusterSet set = pd::make_clusters(scene.labels, t, 10);
    ASSERT_EQ(set.clusters.size(), 2u);
    EXPECT_EQ(pd::stands_on_level_of(set.clusters[0], set.clusters[1], t, GroundingOptions{}),
              k.stands)
        << k.left_m;
  }
}

TEST(GroundingStages, ChromaShareIsTheShareOfPixelsNearAColour) {
  // Red where (v * kW + u) % 10 < 3, blue elsewhere: 30 % of every run of 10 pixels, and of every
  // 3rd pixel (the whole image is 12000 pixels: sampled with step 3, 3 of each 30 are red).
  const std::array<std::uint8_t, 3> red{200, 50, 50}, blue{50, 50, 200};
  const tasc::RgbImage img =
      rgb_image([&](int u, int v) { return px(u, v) % 10 < 3 ? red : blue; });
  std::vector<std::uint32_t> all, first_row;
  for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(kW * kH); ++i) all.push_back(i);
  for (int u = 0; u < kW; ++u) first_row.push_back(px(u, 0));
  const Eigen::Vector3d r = chroma_of(200, 50, 50), b = chroma_of(50, 50, 200);
  EXPECT_DOUBLE_EQ(pd::chroma_share(img, first_row, r, 1.0), 0.3);
  EXPECT_DOUBLE_EQ(pd::chroma_share(img, all, r, 1.0), 0.3);
  EXPECT_DOUBLE_EQ(pd::chroma_share(img, all, b, 1.0), 0.7);
  // Both colours within a radius just over their distance from the red; none far from both.
  EXPECT_DOUBLE_EQ(pd::chroma_share(img, all, r, (r - b).norm() + 1e-9), 1.0);
  EXPECT_DOUBLE_EQ(pd::chroma_share(img, all, Eigen::Vector3d(0, 100, 0), 15.0), 0.0);
  EXPECT_DOUBLE_EQ(pd::chroma_share(img, {}, r, 1.0), 0.0);
}

TEST(GroundingStages, MergeKeepsAPieceOfAColourTheLargerOneLacksApart) {
  // A grey scale (60, 60, 70; 30 x 30 px, 4 cm) whose lower 12 rows are a yellow banana lying
  // against it (200, 180, 40), and a 10 x 10 px box (10 cm) standing on the grey part: inside its
  // footprint (the stacked rule). The yellow widens the scale's spread to the yellow's distance
  // (31 > 45 % of its pixels), so a muted green box (60, 120, 60; 20 from the grey, 26 from the
  // yellow) is neither distinct_surfaces from it nor outside its spread, but no pixel of the
  // scale has its colour: it stays apart. A grey box joins.
  for (const bool green : {true, false}) {
    auto box = [](int u, int v) { return in_rect(u, v, 38, 34, 47, 43); };
    auto scale = [&](int u, int v) { return in_rect(u, v, 30, 30, 59, 59) && !box(u, v); };
    const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
      return box(u, v) ? kTableZ - 0.10 : scale(u, v) ? kTableZ - 0.04 : kTableZ;
    });
    const std::array<std::uint8_t, 3> grey{60, 60, 70}, yellow{200, 180, 40}, muted{60, 120, 60},
        wood{150, 120, 90};
    const tasc::RgbImage img = rgb_image([&](int u, int v) {
      if (box(u, v)) return green ? muted : grey;
      if (scale(u, v)) return v >= 48 ? yellow : grey;
      return wood;
    });
    std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) labels[px(u, v)] = box(u, v) ? 1 : scale(u, v) ? 0 : -1;
    const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
    pd::ClusterSet set = pd::make_clusters(labels, t, 10);
    ASSERT_EQ(set.clusters.size(), 2u);
    pd::set_colours(set.clusters, img, true, false);
    const GroundingOptions o;
    const pd::SurfaceColour& sc = *set.clusters[0].surface;
    const pd::SurfaceColour& bx = *set.clusters[1].surface;
    ASSERT_NEAR((sc.chroma - chroma_of(60, 60, 70)).norm(), 0.0, 1e-9);  // median: the grey
    EXPECT_NEAR(sc.spread, (chroma_of(200, 180, 40) - chroma_of(60, 60, 70)).norm(), 1e-9);
    EXPECT_FALSE(pd::distinct_surfaces(sc, bx, o));
    EXPECT_LE((sc.chroma - bx.chroma).norm(), sc.spread);
    pd::merge_pieces(set.clusters, t, o);  // without the image: joins by the stacked rule
    EXPECT_EQ(sorted_sizes(set.clusters), (std::vector<std::size_t>{900}));
    set = pd::make_clusters(labels, t, 10);
    pd::set_colours(set.clusters, img, true, false);
    pd::merge_pieces(set.clusters, t, o, &img);
    if (green) {
      EXPECT_EQ(sorted_sizes(set.clusters), (std::vector<std::size_t>{100, 800}));
    } else {
      EXPECT_EQ(sorted_sizes(set.clusters), (std::vector<std::size_t>{900}));
    }
  }
}

TEST(GroundingStages, OccludedSupportIsAnObjectSeenBehindTheEdgeOfOneFloatingOverIt) {
  // Seen from above: an upper object's top (u 30..79, v 20..59) at 24 cm; below its edge in the
  // image, a lower object's side wall (u 30..79, v 60..79) whose height falls from 9 cm to 1.4 cm
  // (0.4 cm per row), its top hidden by the upper one: 15 cm farther at the edge, a depth step.
  // Variants, each with its known answer:
  //   kStack: as above -> the lower one is the support;
  //   kSmall: only its first 5 rows (250 px, ~5.4 cm^2 < 10 cm^2, not an object by itself) ->
  //           not (a part of one object under an overhang of it);
  //   kReachesDown: the upper one also shows a side face (u 80..89, v 20..59, 2 cm high: 17 % of
  //           its pixels), so it does not float over the lower one -> not;
  //   kContinuous: the wall starts at the upper one's height (24 cm, falling 0.4 cm per row): one
  //           surface, no step -> not.
  enum Variant { kStack, kSmall, kReachesDown, kContinuous };
  for (const Variant variant : {kStack, kSmall, kReachesDown, kContinuous}) {
    const int lower_v1 = variant == kSmall ? 64 : 79;
    const double wall_top_m = variant == kContinuous ? 0.24 : 0.09;
    auto upper = [](int u, int v) { return in_rect(u, v, 30, 20, 79, 59); };
    auto face = [&](int u, int v) {
      return variant == kReachesDown && in_rect(u, v, 80, 20, 89, 59);
    };
    auto lower = [&](int u, int v) { return in_rect(u, v, 30, 60, 79, lower_v1); };
    std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
    const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
      if (upper(u, v)) return labels[px(u, v)] = 0, kTableZ - 0.24;
      if (face(u, v)) return labels[px(u, v)] = 0, kTableZ - 0.02;
      if (lower(u, v)) return labels[px(u, v)] = 1, kTableZ - (wall_top_m - 0.004 * (v - 60));
      return kTableZ;
    });
    const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
    pd::ClusterSet set = pd::make_clusters(labels, t, 10);
    ASSERT_EQ(set.clusters.size(), 2u);
    const pd::PixelCluster& up = set.clusters[0];  // label order: 0 upper, 1 lower
    const pd::PixelCluster& low = set.clusters[1];
    ASSERT_EQ(up.pixels.size(), variant == kReachesDown ? 2400u : 2000u);
    ASSERT_EQ(low.pixels.size(), variant == kSmall ? 250u : 1000u);
    const GroundingOptions o;
    EXPECT_EQ(pd::occluded_support_of(low, up, t, o), variant == kStack) << variant;
    // Never the other way round: the upper one is not behind the lower one's edge.
    EXPECT_FALSE(pd::occluded_support_of(up, low, t, o)) << variant;
  }
}

TEST(GroundingStages, SupportHeightOverAHiddenJointIsMidwayBetweenWhatIsSeen) {
  // Seen from above: a child's top (u 45..74, v 35..64) at 24 cm, nothing of its sides seen, and
  // around it in the image a 5 px frame of the object under it (u 40..79, v 30..69). With
  // `wall`, the frame is that object's side wall below a hidden top, falling from 9 cm next to
  // the child to 1 cm (9, 8.5, 6, 3.5, 1 cm by ring): its top is not seen next to the child, and
  // neither is anything between 9 and 24 cm, so the joint lies between the two and the base is
  // the middle, 16.5 cm. Without, the frame is a level top at 9 cm: the child stands on what is
  // seen next to it, 9 cm.
  for (const bool wall : {true, false}) {
    auto child = [](int u, int v) { return in_rect(u, v, 45, 35, 74, 64); };
    auto frame_ring = [&](int u, int v) {  // 1..5 outside the child's rect, 0 elsewhere
      if (child(u, v) || !in_rect(u, v, 40, 30, 79, 69)) return 0;
      return std::max({45 - u, u - 74, 35 - v, v - 64});
    };
    const std::array<double, 6> ring_height_m{0.0, 0.09, 0.085, 0.06, 0.035, 0.01};
    std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
    const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
      if (child(u, v)) return labels[px(u, v)] = 1, kTableZ - 0.24;
      const int ring = frame_ring(u, v);
      if (ring > 0)
        return labels[px(u, v)] = 0,
                            kTableZ - (wall ? ring_height_m[static_cast<std::size_t>(ring)] : 0.09);
      return kTableZ;
    });
    const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
    pd::ClusterSet set = pd::make_clusters(labels, t, 10);
    ASSERT_EQ(set.clusters.size(), 2u);
    pd::support_heights(set.clusters, t, GroundingOptions());
    EXPECT_NEAR(set.clusters[1].base_m, wall ? 0.5 * (0.09 + 0.24) : 0.09, 1e-9) << wall;
    EXPECT_EQ(set.clusters[1].support, 0) << wall;
    EXPECT_NEAR(set.clusters[0].base_m, 0.0, 1e-12);
  }
}

TEST(GroundingStages, SupportHeightIgnoresTheBaseTopsNoisiestReadings) {
  // The same block on its base, with 3 of the base's 364 visible pixels reading 2 cm above its
  // top (depth noise spikes, under 1 %): the block still stands on the base's top at 5 cm (with
  // the highest reading as the base's top, 5 cm < 0.8 x 7 cm and it stood on the table).
  BlockOnBase scene = block_on_base_beside_box(40);
  for (int u = 20; u < 23; ++u)
    scene.cloud.points.col(static_cast<Eigen::Index>(px(u, 38))) *=
        (kTableZ - 0.07) / (kTableZ - 0.05);
  const pd::TableGeometry t(scene.cloud, scene.plane, tasc::test::grid_camera());
  pd::ClusterSet set = pd::make_clusters(scene.labels, t, 10);
  ASSERT_EQ(set.clusters.size(), 3u);
  ASSERT_NEAR(set.clusters[0].top_m, 0.07, 1e-9);  // the spikes are the base's highest readings
  GroundingOptions o;
  pd::support_heights(set.clusters, t, o);
  EXPECT_NEAR(set.clusters[1].base_m, 0.05, 1e-9);
  EXPECT_NEAR(set.clusters[0].base_m, 0.0, 1e-12);
}

namespace {

// A round container on the optical axis of the grid camera (table 1 m away, seen from above), ray
// cast by hand: outer radius 45 mm, rim 60 mm high, a vertical inner wall at 40 mm and a conical
// inner surface h(rho) = 10 mm + rho / 2 inside it; with `child`, a cylinder (radius 12 mm,
// 60 mm high) whose centre is 15 mm off the axis, resting where the cone is as high as its rim
// reaches: h(27 mm) = 23.5 mm. Labels: 0 the container, 1 the child.
constexpr double kRimHeight_m = 0.06, kInnerRadius_m = 0.04, kOuterRadius_m = 0.045;
constexpr double kChildRadius_m = 0.012, kChildOffset_m = 0.015, kChildHeight_m = 0.06;
double cone_height_m(double rho_m) { return 0.01 + 0.5 * rho_m; }
struct RayCast {
  PointCloud cloud;
  std::vector<int> labels;
};
RayCast container_scene(bool child) {
  const double child_base_m = cone_height_m(kChildOffset_m + kChildRadius_m);
  const Eigen::Vector2d child_xy(kChildOffset_m, 0.0);
  RayCast r;
  r.labels.assign(static_cast<std::size_t>(kW * kH), -1);
  r.cloud = tasc::test::organized_cloud([&](int u, int v) {
    // The ray's point at depth z is z (sx, sy, 1); height above the table 1 - z.
    const Eigen::Vector2d s((u - 0.5 * (kW - 1)) / kF, (v - 0.5 * (kH - 1)) / kF);
    double z = kTableZ;
    int label = -1;
    auto hit = [&](double zh, int l) {
      if (zh > 0.0 && zh < z) {
        z = zh;
        label = l;
      }
    };
    if (child) {
      const double z_top = kTableZ - child_base_m - kChildHeight_m;
      if ((z_top * s - child_xy).norm() <= kChildRadius_m) hit(z_top, 1);
      // Side wall: |z s - c| = r, the nearer root between its top and its base.
      const double a = s.squaredNorm(), b = -2.0 * s.dot(child_xy),
                   c = child_xy.squaredNorm() - kChildRadius_m * kChildRadius_m;
      const double disc = b * b - 4.0 * a * c;
      if (disc >= 0.0 && a > 0.0) {
        const double zw = (-b - std::sqrt(disc)) / (2.0 * a);
        if (zw >= z_top && zw <= kTableZ - child_base_m) hit(zw, 1);
      }
    }
    const double z_rim = kTableZ - kRimHeight_m;
    const double rim_rho = (z_rim * s).norm();
    if (rim_rho >= kInnerRadius_m && rim_rho <= kOuterRadius_m) hit(z_rim, 0);
    if (rim_rho < kInnerRadius_m) {
      // Cone: z = 1 - 0.01 - |z s| / 2; beyond the inner radius the ray meets the inner wall.
      const double zc = (kTableZ - 0.01) / (1.0 + 0.5 * s.norm());
      if ((zc * s).norm() < kInnerRadius_m)
        hit(zc, 0);
      else
        hit(kInnerRadius_m / s.norm(), 0);
    }
    r.labels[px(u, v)] = label;
    return z;
  });
  return r;
}

}  // namespace

TEST(GroundingStages, InnerSurfaceIsTheContainersInsideSeenThroughItsRim) {
  const RayCast scene = container_scene(false);
  const pd::TableGeometry t(scene.cloud, table_plane(scene.cloud), tasc::test::grid_camera());
  pd::ClusterSet set = pd::make_clusters(scene.labels, t, 10);
  ASSERT_EQ(set.clusters.size(), 1u);
  const GroundingOptions o;
  const pd::InnerSurface inside = pd::inner_surface(set.clusters[0], t, kRimHeight_m, o);
  ASSERT_TRUE(inside.hollow());
  EXPECT_TRUE(inside.circular);
  EXPECT_NEAR(inside.radius_m, kOuterRadius_m, 0.002);
  for (std::size_t k = 1; k < inside.profile.size(); ++k)
    EXPECT_GE(inside.profile[k].y(), inside.profile[k - 1].y());
  // The cone by hand, within a pixel's run of it (1.7 mm at 1 m; slope 1/2).
  for (double rho : {0.01, 0.02, 0.03}) {
    const std::optional<double> h = inside.height_at(rho);
    ASSERT_TRUE(h.has_value()) << rho;
    EXPECT_NEAR(*h, cone_height_m(rho), 0.001) << rho;
  }
  EXPECT_DOUBLE_EQ(*inside.height_at(0.05), kRimHeight_m);  // beyond the opening: the rim
  // A solid cylinder of the same outline (a can: a flat top at the rim's height) is not hollow.
  const PointCloud can = tasc::test::organized_cloud([&](int u, int v) {
    const Eigen::Vector2d s((u - 0.5 * (kW - 1)) / kF, (v - 0.5 * (kH - 1)) / kF);
    return ((kTableZ - kRimHeight_m) * s).norm() <= kOuterRadius_m ? kTableZ - kRimHeight_m
                                                                   : kTableZ;
  });
  std::vector<int> can_labels(static_cast<std::size_t>(kW * kH), -1);
  for (int i = 0; i < kW * kH; ++i)
    if (can.points(2, i) < kTableZ - 0.01) can_labels[static_cast<std::size_t>(i)] = 0;
  const pd::TableGeometry tc(can, table_plane(can), tasc::test::grid_camera());
  const pd::ClusterSet can_set = pd::make_clusters(can_labels, tc, 10);
  ASSERT_EQ(can_set.clusters.size(), 1u);
  const pd::InnerSurface solid = pd::inner_surface(can_set.clusters[0], tc, kRimHeight_m, o);
  EXPECT_FALSE(solid.hollow());
  EXPECT_TRUE(solid.circular);
}

TEST(GroundingStages, SupportHeightOfANestedChildIsTheInnerSurfaceWhereItRests) {
  // The cylinder in the container: it rests on the cone at 23.5 mm (by construction), not on the
  // table (the stacked rule does not hold: the container's pixels next to it are far below its
  // rim), and the container stands on the table.
  const RayCast scene = container_scene(true);
  const pd::TableGeometry t(scene.cloud, table_plane(scene.cloud), tasc::test::grid_camera());
  pd::ClusterSet set = pd::make_clusters(scene.labels, t, 10);
  ASSERT_EQ(set.clusters.size(), 2u);
  GroundingOptions o;
  pd::support_heights(set.clusters, t, o);
  EXPECT_NEAR(set.clusters[0].base_m, 0.0, 1e-12);
  // Within the child's footprint circle's pixel rounding (~1 px = 1.3 mm of radius, slope 1/2).
  EXPECT_NEAR(set.clusters[1].base_m, cone_height_m(kChildOffset_m + kChildRadius_m), 0.0015);
}

TEST(GroundingStages, SupportHeightOnATwoLevelTopIsItsUpperLevel) {
  // A support 50 x 40 px at 20 mm with a raised platform (u 45..66, v 42..57) at 30 mm, and a
  // box (u 44..63, v 41..58, 80 mm) on the platform that overhangs it on three sides: most of the
  // support's pixels next to the box are its lower level (20 mm < 0.8 x 30 mm), but nothing of the
  // box is seen below the platform, so it stands on the platform at 30 mm.
  const auto shape = [](int u, int v) {
    if (in_rect(u, v, 44, 41, 63, 58)) return 1;
    if (in_rect(u, v, 30, 30, 79, 69)) return 0;
    return -1;
  };
  const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
    if (shape(u, v) == 1) return kTableZ - 0.08;
    if (in_rect(u, v, 45, 42, 66, 57)) return kTableZ - 0.03;
    return shape(u, v) == 0 ? kTableZ - 0.02 : kTableZ;
  });
  std::vector<int> labels = label_image(shape);
  const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
  pd::ClusterSet set = pd::make_clusters(labels, t, 10);
  ASSERT_EQ(set.clusters.size(), 2u);
  GroundingOptions o;
  pd::support_heights(set.clusters, t, o);
  EXPECT_NEAR(set.clusters[0].base_m, 0.0, 1e-12);
  EXPECT_NEAR(set.clusters[1].base_m, 0.03, 1e-9);
}

TEST(GroundingStages, RejoinCrossedJoinsABoxCutByARodButNotTwoBoxes) {
  // A box (5 cm) with a rod (8 cm top) lying across it from v = 20 to 59 (beyond the box on both
  // sides): the rod cuts the box's visible top into two parts of one colour. Built by hand: one
  // box and one rod. With a table gap between two boxes instead (the rod across both), the camera
  // sees the table between them (free space at the boxes' height): they stay two. `mixed_px`:
  // that many pixels of the left part's edge next to the rod read the rod's depth (mixed pixels a
  // segmentation leaves in the part; its top surface is still at 5 cm).
  const auto scene_with = [](int left_u1, int right_u0, int mixed_px = 0) {
    const auto shape = [=](int u, int v) {
      if (in_rect(u, v, 44, 20, 47, 59)) return 1;  // the rod
      if (in_rect(u, v, 30, 30, left_u1, 49)) return 0;
      if (in_rect(u, v, right_u0, 30, 61, 49)) return 2;
      return -1;
    };
    BlockOnBase s;
    s.cloud = tasc::test::organized_cloud([&](int u, int v) {
      const int k = shape(u, v);
      const bool mixed = k == 0 && u == left_u1 && v >= 30 && v < 30 + mixed_px;
      return k < 0 ? kTableZ : kTableZ - (k == 1 || mixed ? 0.08 : 0.05);
    });
    s.labels = label_image(shape);
    s.plane = table_plane(s.cloud);
    return s;
  };
  const auto clusters_after = [](const BlockOnBase& s, double right_chroma_g) {
    const pd::TableGeometry t(s.cloud, s.plane, tasc::test::grid_camera());
    pd::ClusterSet set = pd::make_clusters(s.labels, t, 10);
    pd::SurfaceColour box, rod, right;
    box.chroma = Eigen::Vector3d(50, 25, 25);
    rod.chroma = Eigen::Vector3d(25, 25, 50);
    right.chroma = Eigen::Vector3d(50, right_chroma_g, 25);
    set.clusters[0].surface = box;
    set.clusters[1].surface = rod;
    set.clusters[2].surface = right;
    GroundingOptions o;
    pd::rejoin_crossed_pieces(set.clusters, t, o);
    return sorted_sizes(set.clusters);
  };
  const BlockOnBase crossed = scene_with(43, 48);
  // One box (32 x 20 px less the rod's 4 columns) and one rod (4 x 40 px).
  EXPECT_EQ(clusters_after(crossed, 25.0), (std::vector<std::size_t>{160, 560}));
  // The right part uniformly of another colour: another object, not joined.
  EXPECT_EQ(clusters_after(crossed, 50.0), (std::vector<std::size_t>{160, 280, 280}));
  // Two boxes 10 px apart with the rod between them: the table is seen in the gap.
  const BlockOnBase two_boxes = scene_with(39, 52);
  EXPECT_EQ(clusters_after(two_boxes, 25.0), (std::vector<std::size_t>{160, 200, 200}));
  // Two mixed pixels at the rod's height in the left part (280 px): its highest reading is the
  // rod's, its 99th height percentile the box top's, so the parts are one top and join.
  EXPECT_EQ(clusters_after(scene_with(43, 48, 2), 25.0), (std::vector<std::size_t>{160, 560}));
  // Its whole column by the rod at the rod's height (20 of 280 px, over 1 %): the part's top is
  // 8 cm, not one top with the right part.
  EXPECT_EQ(clusters_after(scene_with(43, 48, 20), 25.0),
            (std::vector<std::size_t>{160, 280, 280}));
}

TEST(GroundingStages, RejoinCrossedDoesNotJoinWhatAColourCutParted) {
  // The rod-over-a-box scene of RejoinCrossedJoinsABoxCutByARodButNotTwoBoxes (box 5 cm, u 30..43
  // and 48..61, v 30..49; rod 8 cm, u 44..47, v 20..59), both parts of the box's surface colour.
  // When split_colour_modes made the two parts two objects of one segment (cut 5, given to
  // make_clusters per label), they are two objects by their colours and stay apart, though the
  // rod covers the gap; without a cut, or with two different cuts, they join.
  const auto shape = [](int u, int v) {
    if (in_rect(u, v, 44, 20, 47, 59)) return 1;
    if (in_rect(u, v, 30, 30, 43, 49)) return 0;
    if (in_rect(u, v, 48, 30, 61, 49)) return 2;
    return -1;
  };
  const PointCloud cloud = box_cloud(shape, [&](int k) { return k == 1 ? 0.08 : 0.05; });
  std::vector<int> labels = label_image(shape);
  const pd::TableGeometry t(cloud, table_plane(cloud), tasc::test::grid_camera());
  const auto sizes_after = [&](const std::vector<int>& cut_per_label) {
    pd::ClusterSet set = pd::make_clusters(labels, t, 10, &cut_per_label);
    EXPECT_EQ(set.clusters.size(), 3u);
    pd::SurfaceColour box, rod;
    box.chroma = Eigen::Vector3d(50, 25, 25);
    rod.chroma = Eigen::Vector3d(25, 25, 50);
    set.clusters[0].surface = box;
    set.clusters[1].surface = rod;
    set.clusters[2].surface = box;
    const GroundingOptions o;
    pd::rejoin_crossed_pieces(set.clusters, t, o);
    return sorted_sizes(set.clusters);
  };
  EXPECT_EQ(sizes_after({5, -1, 5}), (std::vector<std::size_t>{160, 280, 280}));
  EXPECT_EQ(sizes_after({-1, -1, -1}), (std::vector<std::size_t>{160, 560}));
  EXPECT_EQ(sizes_after({5, -1, 6}), (std::vector<std::size_t>{160, 560}));
}

TEST(GroundingStages, RejoinedTopTakesAPieceStandingOnNeitherPartAlone) {
  // The rod-over-a-box scene of RejoinCrossedJoinsABoxCutByARodButNotTwoBoxes (box 5 cm, u 30..43
  // and 48..61, v 30..49; rod 8 cm, u 44..47, v 20..59) with a peg (9 cm, u 42..49, v 36..41:
  // 48 px) across the seam, seen over the rod, a cluster of its own; and a second box (5 cm,
  // u 70..85, v 30..49) that nothing crosses, with a peg of its own (9 cm, u 75..78, v 36..41:
  // 24 px) inside its footprint. Surface colours by hand; no RGB (no share test). The two parts
  // join (rejoin_crossed_pieces); the peg across the seam, of the box's colour, stands on the
  // joined top by merge_pieces' stacked rule and joins it (join_pieces_on_rejoined_tops):
  // 268 + 268 + 48 = 584 px. Of another colour, or with merge_contained off, it stays. The second
  // box did not grow here, so its peg stays (merge_pieces decides on it, not this stage).
  const auto shape = [](int u, int v) {
    if (in_rect(u, v, 42, 36, 49, 41)) return 3;
    if (in_rect(u, v, 44, 20, 47, 59)) return 1;
    if (in_rect(u, v, 30, 30, 43, 49)) return 0;
    if (in_rect(u, v, 48, 30, 61, 49)) return 2;
    if (in_rect(u, v, 75, 36, 78, 41)) return 5;
    if (in_rect(u, v, 70, 30, 85, 49)) return 4;
    return -1;
  };
  const PointCloud cloud = box_cloud(shape, [&](int k) {
    return k == 1 ? 0.08 : k == 3 || k == 5 ? 0.09 : 0.05;
  });
  std::vector<int> labels = label_image(shape);
  const pd::TableGeometry t(cloud, table_plane(cloud), tasc::test::grid_camera());
  const GroundingOptions defaults;
  // The stacked rule's precondition by hand: the share of a peg's points (camera x, y: the table
  // is the plane z = kTableZ seen straight down) inside the axis-aligned rectangle of the given
  // labels' points (each box part's footprint; both parts': the joined top's, one v range).
  const auto share_inside = [&](int peg, std::initializer_list<int> under) {
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = -lo;
    for (int i = 0; i < kW * kH; ++i)
      for (int l : under)
        if (labels[static_cast<std::size_t>(i)] == l) {
          lo = lo.cwiseMin(cloud.points.col(i).head<2>());
          hi = hi.cwiseMax(cloud.points.col(i).head<2>());
        }
    int inside = 0, n = 0;
    for (int i = 0; i < kW * kH; ++i) {
      if (labels[static_cast<std::size_t>(i)] != peg) continue;
      const Eigen::Vector2d p = cloud.points.col(i).head<2>();
      inside += (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all() ? 1 : 0;
      ++n;
    }
    return static_cast<double>(inside) / n;
  };
  EXPECT_LT(share_inside(3, {0}), 0.5 * defaults.merge_footprint_fraction);
  EXPECT_LT(share_inside(3, {2}), 0.5 * defaults.merge_footprint_fraction);
  EXPECT_DOUBLE_EQ(share_inside(3, {0, 2}), 1.0);
  EXPECT_DOUBLE_EQ(share_inside(5, {4}), 1.0);
  const auto sizes_after = [&](double peg_chroma_b, bool merge_contained) {
    pd::ClusterSet set = pd::make_clusters(labels, t, 10);
    EXPECT_EQ(set.clusters.size(), 6u);
    pd::SurfaceColour box, rod, peg;
    box.chroma = Eigen::Vector3d(50, 25, 25);
    rod.chroma = Eigen::Vector3d(25, 25, 50);
    peg.chroma = Eigen::Vector3d(50, 25, peg_chroma_b);
    for (pd::PixelCluster& cl : set.clusters) cl.surface = box;  // labels 0..5 in order
    set.clusters[1].surface = rod;
    set.clusters[3].surface = peg;
    GroundingOptions o;
    o.merge_contained = merge_contained;
    const std::vector<std::uint8_t> grown = pd::rejoin_crossed_pieces(set.clusters, t, o);
    EXPECT_EQ(grown, (std::vector<std::uint8_t>{1, 0, 0, 0, 0, 0}));  // the left part kept it
    pd::join_pieces_on_rejoined_tops(set.clusters, grown, t, o);
    return sorted_sizes(set.clusters);
  };
  EXPECT_EQ(sizes_after(25.0, true), (std::vector<std::size_t>{24, 136, 296, 584}));
  EXPECT_EQ(sizes_after(50.0, true), (std::vector<std::size_t>{24, 48, 136, 296, 536}));
  EXPECT_EQ(sizes_after(25.0, false), (std::vector<std::size_t>{24, 48, 136, 296, 536}));
}

TEST(GroundingStages, RejoinCrossedFragmentsJoinsACornerSeenPastTheRod) {
  // The box (5 cm, u 30..43 left of the rod) and the rod (8 cm, u 44..47, v 20..59) of
  // RejoinCrossedJoinsABoxCutByARodButNotTwoBoxes, but what is seen of the box right of the rod
  // is a strip of 3 x 20 px (u right_u0..right_u0 + 2, v 30..49: 60 px): under min_cluster_px
  // (100 here) it is a fragment, which rejoin_crossed_pieces (clusters only) never sees. Colours
  // from an RGB image by set_colours: box and rod as given, the strip `strip_rgb`.
  using Rgb = std::array<std::uint8_t, 3>;
  const Rgb box_rgb{200, 100, 100}, rod_rgb{100, 100, 200}, other_rgb{100, 200, 100};
  struct Outcome {
    std::vector<std::size_t> sizes;
    std::size_t fragment_px = 0;  // the strip's pixels still a fragment after the stage
  };
  // `cut_per_label` (when given, to make_clusters): the segment a colour-mode cut made each label
  // from (-1 none).
  const auto run = [&](int right_u0, Rgb strip_rgb, int min_seed_px,
                       const std::vector<int>* cut_per_label = nullptr) {
    const auto shape = [=](int u, int v) {
      if (in_rect(u, v, 44, 20, 47, 59)) return 1;  // the rod
      if (in_rect(u, v, 30, 30, 43, 49)) return 0;
      if (in_rect(u, v, right_u0, 30, right_u0 + 2, 49)) return 2;
      return -1;
    };
    const PointCloud cloud = box_cloud(shape, [&](int k) { return k == 1 ? 0.08 : 0.05; });
    std::vector<int> labels = label_image(shape);
    const tasc::RgbImage img = rgb_image([&](int u, int v) {
      const int k = shape(u, v);
      return k == 0 ? box_rgb : k == 1 ? rod_rgb : k == 2 ? strip_rgb : Rgb{128, 128, 128};
    });
    const pd::TableGeometry t(cloud, table_plane(cloud), tasc::test::grid_camera());
    pd::ClusterSet set = pd::make_clusters(labels, t, 100, cut_per_label);
    EXPECT_EQ(set.fragments.size(), 1u);
    std::vector<pd::ColourCutObject> strip_cuts;  // label 2's, by hand
    if (cut_per_label && (*cut_per_label)[2] >= 0) strip_cuts.push_back({(*cut_per_label)[2], 2});
    EXPECT_EQ(set.fragment_cuts, (std::vector<std::vector<pd::ColourCutObject>>{strip_cuts}));
    pd::set_colours(set.clusters, img, true, false);
    GroundingOptions o;
    o.min_seed_px = min_seed_px;
    pd::rejoin_crossed_fragments(set, t, o, img);
    Outcome out{sorted_sizes(set.clusters), 0};
    for (const auto& f : set.fragments) out.fragment_px += f.size();
    return out;
  };
  // The strip next to the rod: the box's top is one surface across the rod; it joins the box.
  const Outcome joined = run(48, box_rgb, 20);
  EXPECT_EQ(joined.sizes, (std::vector<std::size_t>{160, 340}));
  EXPECT_EQ(joined.fragment_px, 0u);
  // Of another colour: another object's piece; it stays a fragment.
  const Outcome other = run(48, other_rgb, 20);
  EXPECT_EQ(other.sizes, (std::vector<std::size_t>{160, 280}));
  EXPECT_EQ(other.fragment_px, 60u);
  // Four columns of table between the rod and the strip (u 48..51): free space seen at the box's
  // height, not one surface; it stays.
  const Outcome apart = run(52, box_rgb, 20);
  EXPECT_EQ(apart.sizes, (std::vector<std::size_t>{160, 280}));
  EXPECT_EQ(apart.fragment_px, 60u);
  // Under min_seed_px (61 here): a small fragment joins only a part that is an object by its
  // visible area (RejoinCrossedFragmentsTakesASmallSliverOnlyBehindTheRodOfThePartsColour); the
  // box part's 280 px at 0.95 m are 7.0e-4 m^2, under the default 1e-3: it stays.
  const Outcome small = run(48, box_rgb, 61);
  EXPECT_EQ(small.sizes, (std::vector<std::size_t>{160, 280}));
  EXPECT_EQ(small.fragment_px, 60u);
  // The box and the strip two objects of one colour-mode cut (segment 5): they stay apart, though
  // of one colour next to the rod; with different cuts (5 and 6) the strip joins the box.
  const std::vector<int> one_cut{5, -1, 5}, two_cuts{5, -1, 6};
  const Outcome cut = run(48, box_rgb, 20, &one_cut);
  EXPECT_EQ(cut.sizes, (std::vector<std::size_t>{160, 280}));
  EXPECT_EQ(cut.fragment_px, 60u);
  const Outcome cuts = run(48, box_rgb, 20, &two_cuts);
  EXPECT_EQ(cuts.sizes, (std::vector<std::size_t>{160, 340}));
  EXPECT_EQ(cuts.fragment_px, 0u);
}

TEST(GroundingStages, RejoinCrossedFragmentsNeedsTheFragmentToBorderTheObjectAcross) {
  // The scene of RejoinCrossedFragmentsJoinsACornerSeenPastTheRod (box 5 cm, u 30..43; rod 8 cm,
  // u 44..47, v 20..59; a strip of the box's colour at 5 cm, 3 x 20 px, min_cluster_px 100), but
  // between the rod and the strip `gap_cols` columns (v 20..59) have no depth reading. Pixels
  // without a reading count as hidden in the gap test, so the gap is covered whatever their
  // number; what says the strip is seen past the rod is that it borders the rod in the image
  // (a pixel within fragment_link_radius_px, 4 here). The strip never touches the box part: the
  // rod lies between them, which is the case the stage exists for.
  using Rgb = std::array<std::uint8_t, 3>;
  const Rgb box_rgb{200, 100, 100}, rod_rgb{100, 100, 200};
  const GroundingOptions o;
  ASSERT_EQ(o.fragment_link_radius_px, 4);
  const auto strip_px_left = [&](int gap_cols) {
    const int u0 = 48 + gap_cols;  // the strip's first column
    const auto shape = [=](int u, int v) {
      if (in_rect(u, v, 44, 20, 47, 59)) return 1;
      if (in_rect(u, v, 30, 30, 43, 49)) return 0;
      if (in_rect(u, v, u0, 30, u0 + 2, 49)) return 2;
      return -1;
    };
    const PointCloud cloud = tasc::test::organized_cloud([=](int u, int v) {
      if (gap_cols > 0 && in_rect(u, v, 48, 20, u0 - 1, 59)) return -1.0;  // no reading
      const int k = shape(u, v);
      return k < 0 ? kTableZ : kTableZ - (k == 1 ? 0.08 : 0.05);
    });
    const std::vector<int> labels = label_image(shape);
    const tasc::RgbImage img = rgb_image([&](int u, int v) {
      const int k = shape(u, v);
      return k == 1 ? rod_rgb : k >= 0 ? box_rgb : Rgb{128, 128, 128};
    });
    const pd::TableGeometry t(cloud, table_plane(cloud), tasc::test::grid_camera());
    pd::ClusterSet set = pd::make_clusters(labels, t, 100);
    EXPECT_EQ(set.clusters.size(), 2u);
    EXPECT_EQ(set.fragments.size(), 1u);
    pd::set_colours(set.clusters, img, true, false);
    pd::rejoin_crossed_fragments(set, t, o, img);
    std::size_t left = 0;
    for (const auto& f : set.fragments) left += f.size();
    return left;
  };
  EXPECT_EQ(strip_px_left(0), 0u);   // next to the rod: joins the box
  EXPECT_EQ(strip_px_left(3), 0u);   // 4 columns from the rod's last one: borders it
  EXPECT_EQ(strip_px_left(4), 60u);  // 5 columns: borders nothing, stays
  EXPECT_EQ(strip_px_left(12), 60u);
}

TEST(GroundingStages, RejoinCrossedFragmentsTakesASmallSliverOnlyBehindTheRodOfThePartsColour) {
  // The scene of RejoinCrossedFragmentsJoinsACornerSeenPastTheRod (box 5 cm, u 30..43, v 30..49:
  // 280 px; rod 8 cm, u 44..47, v 20..59; min_cluster_px 100), with what is seen of the box right
  // of the rod a sliver of one column, u 48, v 30..41: 12 px, under min_seed_px (20), as the
  // slivers add_unlabelled_pieces gives back are. The box is textured: every fifth column
  // (u 30, 35, 40: 3 of its 14) of colour B, chromaticity 10.3 from its colour A (100 (r, g, b) /
  // (r + g + b + 30): A (46.5, 23.3, 23.3)), so its spread (90th percentile) is 10.3.
  // A sliver this small joins only (a) when it is behind the cluster it borders (the rod nearer
  // by a depth step in more than half of their pixel pairs within fragment_link_radius_px, 4),
  // (b) of a colour the part has (within max(15, spread) of its median) and (c) into a part that
  // is an object by its visible area (280 px at 0.95 m, f = 600 px: 280 (0.95 / 600)^2 =
  // 7.0e-4 m^2). A sliver of min_seed_px or more needs none of these.
  using Rgb = std::array<std::uint8_t, 3>;
  const Rgb a_rgb{200, 100, 100}, b_rgb{164, 118, 118}, rod_rgb{100, 100, 200};
  // Chromaticity 19.9 from A: not distinct_surfaces (4 x 10.3 = 41 > 19.9), not colour_of (> 15).
  const Rgb near_rgb{130, 135, 135};
  const auto chroma = [](const Rgb& c) {
    const double s = c[0] + c[1] + c[2] + 30.0;
    return Eigen::Vector3d(100.0 * c[0] / s, 100.0 * c[1] / s, 100.0 * c[2] / s);
  };
  ASSERT_NEAR((chroma(b_rgb) - chroma(a_rgb)).norm(), 10.25, 0.01);
  ASSERT_NEAR((chroma(near_rgb) - chroma(a_rgb)).norm(), 19.9, 0.05);
  struct Case {
    Rgb sliver_rgb;
    int min_seed_px = 20;
    double min_visible_area_m2 = 2e-4;  // the part (7.0e-4 m^2) is an object
    double rod_edge_m = 0.08;           // the height of the rod's columns u 46..47
  };
  const auto sliver_px_left = [&](const Case& k) {
    const auto shape = [](int u, int v) {
      if (in_rect(u, v, 44, 20, 47, 59)) return 1;  // the rod
      if (in_rect(u, v, 30, 30, 43, 49)) return 0;
      if (in_rect(u, v, 48, 30, 48, 41)) return 2;
      return -1;
    };
    const PointCloud cloud = tasc::test::organized_cloud([&](int u, int v) {
      const int l = shape(u, v);
      if (l == 1) return kTableZ - (u >= 46 ? k.rod_edge_m : 0.08);
      return l < 0 ? kTableZ : kTableZ - 0.05;
    });
    const std::vector<int> labels = label_image(shape);
    const tasc::RgbImage img = rgb_image([&](int u, int v) {
      const int l = shape(u, v);
      return l == 0   ? (u % 5 == 0 ? b_rgb : a_rgb)
             : l == 1 ? rod_rgb
             : l == 2 ? k.sliver_rgb
                      : Rgb{128, 128, 128};
    });
    const pd::TableGeometry t(cloud, table_plane(cloud), tasc::test::grid_camera());
    pd::ClusterSet set = pd::make_clusters(labels, t, 100);
    EXPECT_EQ(set.clusters.size(), 2u);
    EXPECT_EQ(set.fragments.size(), 1u);
    pd::set_colours(set.clusters, img, true, false);
    GroundingOptions o;
    o.min_seed_px = k.min_seed_px;
    o.min_visible_area_m2 = k.min_visible_area_m2;
    pd::rejoin_crossed_fragments(set, t, o, img);
    std::size_t left = 0;
    for (const auto& f : set.fragments) left += f.size();
    return left;
  };
  EXPECT_EQ(sliver_px_left({a_rgb}), 0u);  // behind the rod, of A: joins the box
  EXPECT_EQ(sliver_px_left({b_rgb}), 0u);  // of B, a colour the box has: joins
  // (b) Of a colour the box does not have, though not distinct from it: stays; as a sliver of
  // min_seed_px or more (12 >= 10) it joins (not distinct is enough there).
  EXPECT_EQ(sliver_px_left({near_rgb}), 12u);
  EXPECT_EQ(sliver_px_left({near_rgb, 10}), 0u);
  // (c) The part under the minimum visible area: stays; not small: joins.
  EXPECT_EQ(sliver_px_left({a_rgb, 20, 1e-3}), 12u);
  EXPECT_EQ(sliver_px_left({a_rgb, 10, 1e-3}), 0u);
  // (a) The rod's two columns next to the sliver at the sliver's 5 cm (its top is still 8 cm):
  // of the sliver pixel's pairs with the rod within the radius (u 44: 1, u 45: 5, u 46: 7,
  // u 47: 7 per sliver pixel), 6 of 20 across a step: it continues that surface rather than
  // being seen past the rod. Stays; not small: joins.
  EXPECT_EQ(sliver_px_left({a_rgb, 20, 2e-4, 0.05}), 12u);
  EXPECT_EQ(sliver_px_left({a_rgb, 10, 2e-4, 0.05}), 0u);
}

TEST(GroundingStages, RejoinCrossedFragmentsTakesALineOfPixelsAndTheTopClearOfTheRod) {
  // The scene of RejoinCrossedFragmentsTakesASmallSliverOnlyBehindTheRodOfThePartsColour (box
  // 5 cm, u 30..43, v 30..49; rod 8 cm, u 44..47, v 20..59; min_cluster_px 100, min_seed_px 20,
  // one colour), with two changes, each of a rule of that stage:
  // (1) the sliver is 2 px, (48, 39) and (48, 40): its footprint has fewer than 3 points (a
  //     segment; checked below), as pixels whose feet lie on one line have. It is behind the rod
  //     and of the box's colour and height: it joins.
  // (2) the box's column next to the rod (u 43, 20 px of 280) reads `edge_m` (the rod's edge
  //     mixed into the box's region), which puts the box's 99th height percentile there. Those
  //     pixels, and the box's within fragment_link_radius_px (4) of the rod, have a rod pixel
  //     nearer by more than fragment_depth_step_m (4 mm): the box's top clear of them is its
  //     5 cm, the sliver's (the 12 px column u 48, v 30..41) too: it joins. Not small (min_seed_px
  //     10) the sliver is compared with the 99th percentile of all the box's pixels: it stays.
  using Rgb = std::array<std::uint8_t, 3>;
  const Rgb box_rgb{200, 100, 100}, rod_rgb{100, 100, 200};
  const auto pair = [](int u, int v) { return in_rect(u, v, 48, 39, 48, 40); };
  const auto column = [](int u, int v) { return in_rect(u, v, 48, 30, 48, 41); };
  struct Case {
    bool pair = false;
    double edge_m = 0.05;
    int min_seed_px = 20;
  };
  const auto sliver_px_left = [&](const Case& k) {
    const auto shape = [&](int u, int v) {
      if (in_rect(u, v, 44, 20, 47, 59)) return 1;
      if (in_rect(u, v, 30, 30, 43, 49)) return 0;
      if (k.pair ? pair(u, v) : column(u, v)) return 2;
      return -1;
    };
    const PointCloud cloud = tasc::test::organized_cloud([&](int u, int v) {
      const int l = shape(u, v);
      if (l == 1) return kTableZ - 0.08;
      if (l == 0 && u == 43) return kTableZ - k.edge_m;
      return l < 0 ? kTableZ : kTableZ - 0.05;
    });
    const std::vector<int> labels = label_image(shape);
    const tasc::RgbImage img = rgb_image([&](int u, int v) {
      const int l = shape(u, v);
      return l == 1 ? rod_rgb : l >= 0 ? box_rgb : Rgb{128, 128, 128};
    });
    const pd::TableGeometry t(cloud, table_plane(cloud), tasc::test::grid_camera());
    pd::ClusterSet set = pd::make_clusters(labels, t, 100);
    EXPECT_EQ(set.clusters.size(), 2u);
    EXPECT_EQ(set.fragments.size(), 1u);
    if (k.pair) {
      EXPECT_LT(pd::cluster_of(set.fragments.front(), t).footprint.size(), 3u);
    }
    pd::set_colours(set.clusters, img, true, false);
    GroundingOptions o;
    o.min_seed_px = k.min_seed_px;
    o.min_visible_area_m2 = 2e-4;            // the box (7.0e-4 m^2) is an object
    EXPECT_GT(0.07 - 0.05, o.min_height_m);  // the edge's 7 cm: over min_height_m above the top
    pd::rejoin_crossed_fragments(set, t, o, img);
    std::size_t left = 0;
    for (const auto& f : set.fragments) left += f.size();
    return left;
  };
  EXPECT_EQ(sliver_px_left({true}), 0u);              // (1) a segment's footprint: joins
  EXPECT_EQ(sliver_px_left({false}), 0u);             // the column, no edge: joins
  EXPECT_EQ(sliver_px_left({false, 0.07}), 0u);       // (2) the top clear of the rod: joins
  EXPECT_EQ(sliver_px_left({false, 0.07, 10}), 12u);  // not small: all the box's pixels
  EXPECT_EQ(sliver_px_left({true, 0.07}), 0u);        // both
}

TEST(GroundingStages, UnlabelledPiecesUnderTheSeedSizeBecomeFragments) {
  // Seen straight down, table 1 m away. Label 0: a box (5 cm, u 10..29, v 10..29), a cluster.
  // Unlabelled candidates: piece P (5 cm, u 40..44, v 10..12: 15 px), piece Q (u 40..49,
  // v 20..22: 30 px, over min_seed_px 20), piece R and S (one 3 x 3 block each, u 60..62, v 10..12
  // at 5 cm and u 63..65, v 10..12 at 9 cm: a depth step between them, two pieces of 9 px), and
  // T (u 70..74, v 10..12, 15 px) not seedable. Expected fragments: the existing one (label 1,
  // u 10..12, v 40..41: 6 px), then P, R, S in order of first pixel; Q is a seed's size (a region
  // by unseeded_pieces already, were it seedable at that stage) and T not seedable.
  const auto height = [](int u, int v) {
    if (in_rect(u, v, 10, 10, 29, 29) || in_rect(u, v, 10, 40, 12, 41) ||
        in_rect(u, v, 40, 10, 44, 12) || in_rect(u, v, 40, 20, 49, 22) ||
        in_rect(u, v, 60, 10, 62, 12) || in_rect(u, v, 70, 10, 74, 12))
      return 0.05;
    if (in_rect(u, v, 63, 10, 65, 12)) return 0.09;
    return 0.0;
  };
  const PointCloud cloud =
      tasc::test::organized_cloud([&](int u, int v) { return kTableZ - height(u, v); });
  std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
  std::vector<std::uint8_t> candidate(labels.size(), 0), seedable(labels.size(), 0);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const std::size_t i = px(u, v);
      if (height(u, v) > 0.0) candidate[i] = 1, seedable[i] = !in_rect(u, v, 70, 10, 74, 12);
      if (in_rect(u, v, 10, 10, 29, 29)) labels[i] = 0;
      if (in_rect(u, v, 10, 40, 12, 41)) labels[i] = 1;
    }
  const pd::TableGeometry t(cloud, table_plane(cloud), tasc::test::grid_camera());
  pd::ClusterSet set = pd::make_clusters(labels, t, 100);
  ASSERT_EQ(set.fragments.size(), 1u);
  GroundingOptions o;
  ASSERT_EQ(o.min_seed_px, 20);
  pd::add_unlabelled_pieces(set, labels, candidate, seedable, cloud, o);
  std::vector<std::vector<std::uint32_t>> want(4);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      if (in_rect(u, v, 10, 40, 12, 41)) want[0].push_back(px(u, v));
      if (in_rect(u, v, 40, 10, 44, 12)) want[1].push_back(px(u, v));
      if (in_rect(u, v, 60, 10, 62, 12)) want[2].push_back(px(u, v));
      if (in_rect(u, v, 63, 10, 65, 12)) want[3].push_back(px(u, v));
    }
  EXPECT_EQ(set.fragments, want);
  EXPECT_EQ(set.fragment_cuts.size(), 4u);
  for (const auto& c : set.fragment_cuts) EXPECT_TRUE(c.empty());
  EXPECT_EQ(set.clusters.size(), 1u);  // clusters untouched
}

TEST(GroundingStages, HollowInsideJoinsItsRimButNotANeighbourOrANestedObject) {
  // Seen straight down (table 1 m away, 1 px = 1.67 mm there). Built by hand, labels 0..8:
  //   cup A at (25, 25): rim 9 <= r <= 12 px, 8 cm high (0); floor r < 9 px, 1 cm high (1);
  //   can B at (25, 75): closed top r <= 12 px, 8 cm (2), and a box beside it touching it,
  //     3 cm (3), of one colour with the can;
  //   cup C at (82, 22): rim 14 <= r <= 17 px (4), floor 5 <= r < 14 px (5) and a can standing
  //     in it, r < 5 px, 12 cm (6): it sticks out of the rim;
  //   cup D at (85, 75): rim (7) and a floor (8) of another colour (a marker lying in a mug).
  // A line of sight straight down a pixel of a floor crosses the rim's height at that pixel, so
  // the cup floors lie inside the openings their rims enclose; the box's pixels lie outside the
  // can's top, which has no opening. Answer: A's floor joins A's rim and C's floor C's rim; the
  // can, the box, the nested can and D's other-coloured floor stay apart.
  struct Disc {
    int u, v;
  };
  const auto r2 = [](int u, int v, Disc c) {
    return (u - c.u) * (u - c.u) + (v - c.v) * (v - c.v);
  };
  const Disc a{25, 25}, b{25, 75}, cc{82, 22}, dd{85, 75};
  const auto shape = [&](int u, int v) {
    for (const auto& [c, rim, floor, r_in, r_out] :
         {std::tuple{a, 0, 1, 9, 12}, std::tuple{cc, 4, 5, 14, 17}, std::tuple{dd, 7, 8, 9, 12}}) {
      const int d2 = r2(u, v, c);
      if (rim == 4 && d2 < 25) return 6;
      if (d2 < r_in * r_in) return floor;
      if (d2 <= r_out * r_out) return rim;
    }
    if (r2(u, v, b) <= 144) return 2;
    if (in_rect(u, v, 36, 68, 50, 82)) return 3;
    return -1;
  };
  const auto height_m = [](int k) {
    switch (k) {
      case 1:
      case 5:
      case 8:
        return 0.01;
      case 3:
        return 0.03;
      case 6:
        return 0.12;
      default:
        return 0.08;
    }
  };
  const PointCloud c = box_cloud(shape, height_m);
  std::vector<int> labels(static_cast<std::size_t>(kW * kH), -1);
  std::array<std::size_t, 9> n{};
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      labels[px(u, v)] = shape(u, v);
      if (shape(u, v) >= 0) ++n[static_cast<std::size_t>(shape(u, v))];
    }
  const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
  pd::ClusterSet set = pd::make_clusters(labels, t, 10);
  ASSERT_EQ(set.clusters.size(), 9u);
  for (std::size_t k = 0; k < 9; ++k) {
    pd::SurfaceColour s;
    s.chroma = k == 8 ? Eigen::Vector3d(25, 25, 50) : Eigen::Vector3d(50, 25, 25);
    set.clusters[k].surface = s;
  }
  const GroundingOptions o;
  // Most of A's floor is seen through its rim's opening (all but the pixels whose line of sight
  // meets a rim cell at its edge); none of the box through the can's closed top.
  EXPECT_GE(pd::seen_through_rim(set.clusters[1], set.clusters[0], 0.08, o.min_height_m, t), 0.5);
  EXPECT_EQ(pd::seen_through_rim(set.clusters[3], set.clusters[2], 0.08, o.min_height_m, t), 0.0);
  pd::join_hollow_insides(set.clusters, t, o);
  std::vector<std::size_t> expected{n[0] + n[1], n[2], n[3], n[4] + n[5], n[6], n[7], n[8]};
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(sorted_sizes(set.clusters), expected);
  // Off: nothing joins.
  pd::ClusterSet off = pd::make_clusters(labels, t, 10);
  GroundingOptions o_off;
  o_off.hollow_inside_fraction = 0.0;
  pd::join_hollow_insides(off.clusters, t, o_off);
  for (const pd::PixelCluster& cl : off.clusters) EXPECT_FALSE(cl.pixels.empty());
  // Albedo: A's rim and floor are flat and parallel (normals alike, shaded alike); a floor 6x
  // darker than the rim (white against black, both neutral) is another object and stays apart,
  // one at half the rim's light (ln 2 below it) joins.
  for (const double darker : {std::log(6.0), std::log(2.0)}) {
    pd::ClusterSet albedo = pd::make_clusters(labels, t, 10);
    for (std::size_t k = 0; k < 9; ++k) {
      pd::SurfaceColour s;
      s.chroma = Eigen::Vector3d(30, 30, 30);
      s.lightness = std::log(720.0) - (k == 1 ? darker : 0.0);
      albedo.clusters[k].surface = s;
    }
    pd::join_hollow_insides(albedo.clusters, t, o);
    const bool apart = !albedo.clusters[0].pixels.empty() && !albedo.clusters[1].pixels.empty();
    EXPECT_EQ(apart, darker > o.lightness_min_log_ratio) << darker;
  }
}

namespace {

// Labelled boxes at heights above the table (top view of the grid camera): label k is rects[k]
// (u0, v0, u1, v1) at heights_m[k]; the clusters with hand-set surface colours chroma[k]
// (spread spread[k]).
struct Part {
  int u0, v0, u1, v1;
  double height_m;
  Eigen::Vector3d chroma;
  double spread = 5.0;
};
struct PartsScene {
  PointCloud cloud;
  std::vector<int> labels;
  pd::CameraPlane plane;
};
PartsScene parts_scene(const std::vector<Part>& parts) {
  auto label_at = [&](int u, int v) {
    for (std::size_t k = 0; k < parts.size(); ++k)
      if (in_rect(u, v, parts[k].u0, parts[k].v0, parts[k].u1, parts[k].v1))
        return static_cast<int>(k);
    return -1;
  };
  PartsScene s;
  s.cloud = tasc::test::organized_cloud([&](int u, int v) {
    const int k = label_at(u, v);
    return k < 0 ? kTableZ : kTableZ - parts[static_cast<std::size_t>(k)].height_m;
  });
  s.labels.assign(static_cast<std::size_t>(kW * kH), -1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) s.labels[px(u, v)] = label_at(u, v);
  s.plane = table_plane(s.cloud);
  return s;
}
// `colour_cuts` (when given): per part, the segment a colour-mode cut made it from (-1 none), to
// make_clusters: part k holds the cut object (colour_cuts[k], k).
std::vector<std::size_t> sizes_after_attached_parts(const std::vector<Part>& parts,
                                                    const GroundingOptions& o,
                                                    const std::vector<int>* colour_cuts = nullptr) {
  const PartsScene s = parts_scene(parts);
  const pd::TableGeometry t(s.cloud, s.plane, tasc::test::grid_camera());
  pd::ClusterSet set = pd::make_clusters(s.labels, t, 10, colour_cuts);
  EXPECT_EQ(set.clusters.size(), parts.size());  // labels in order, none a fragment
  for (std::size_t k = 0; k < parts.size(); ++k) {
    pd::SurfaceColour c;
    c.chroma = parts[k].chroma;
    c.spread = parts[k].spread;
    set.clusters[k].surface = c;
    if (colour_cuts) {
      const int cut = (*colour_cuts)[k];
      std::vector<pd::ColourCutObject> held;
      if (cut >= 0) held.push_back({cut, static_cast<int>(k)});
      EXPECT_EQ(set.clusters[k].colour_cuts, held);
    }
  }
  pd::join_attached_parts(set.clusters, t, o);
  for (const pd::PixelCluster& cl : set.clusters)
    EXPECT_TRUE(std::is_sorted(cl.pixels.begin(), cl.pixels.end()));
  return sorted_sizes(set.clusters);
}
std::size_t area_px(const Part& p) {
  return static_cast<std::size_t>((p.u1 - p.u0 + 1) * (p.v1 - p.v0 + 1));
}

}  // namespace

TEST(GroundingStages, ASmallPartTouchingOnlyItsWholeInThreeDJoinsIt) {
  // Heights 3-5 cm above a table 1 m away: a pixel covers (0.96 / 600)^2 m^2, so
  // min_visible_area_m2 (10 cm^2) is ~390 px. Depth steps: 4-neighbours whose depths differ by
  // more than 2 % + 4 mm (2.3 cm here); 1 cm between a body and its handle is no step.
  const Eigen::Vector3d grey(30, 30, 30), green(30, 55, 30), other_grey(30, 30, 33),
      blue(10, 30, 55);
  const std::vector<Part> parts{
      {20, 20, 49, 49, 0.05, grey},        // 0: body, 900 px
      {50, 30, 55, 37, 0.04, grey},        // 1: handle, 48 px, touches only the body: joins
      {30, 50, 37, 55, 0.005, grey},       // 2: touches the body across a 4.5 cm depth step
      {10, 28, 19, 35, 0.04, grey},        // 3: touches the body and box 4, both its colour: stays
      {10, 36, 17, 50, 0.04, other_grey},  // 4: box, 120 px, touches only 3, which is smaller
      {50, 40, 55, 47, 0.04, green},       // 5: not the body's colour (25 apart, spread 5)
      {50, 0, 74, 24, 0.04, grey},         // 6: 500 px (over 10 cm^2): an object alone
      {40, 50, 47, 55, 0.04, grey},        // 7: touches the body and box 8 in 3-D: joins the body
      {40, 56, 49, 70, 0.04, blue},        // 8: 150 px, distinct from 7: no whole 7 belongs to
  };
  GroundingOptions o;
  std::vector<std::size_t> expected{area_px(parts[0]) + area_px(parts[1]) + area_px(parts[7])};
  for (std::size_t k = 2; k < parts.size(); ++k)
    if (k != 7) expected.push_back(area_px(parts[k]));
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(sizes_after_attached_parts(parts, o), expected);
  // Piece 5 is not distinct_surfaces from the body (25 < 4 x spread 10) yet not of its colour.
  std::vector<Part> spread_parts = parts;
  spread_parts[5].spread = 10.0;
  EXPECT_EQ(sizes_after_attached_parts(spread_parts, o), expected);
  // Off: nothing joins.
  GroundingOptions off;
  off.attached_part_share = 0.0;
  std::vector<std::size_t> apart;
  for (const Part& p : parts) apart.push_back(area_px(p));
  std::sort(apart.begin(), apart.end());
  EXPECT_EQ(sizes_after_attached_parts(parts, off), apart);
}

TEST(GroundingStages, AttachedPartsDoNotJoinAHandleTheColourCutParted) {
  // A body and a handle of its colour touching only it (which join_attached_parts joins, as in
  // ASmallPartTouchingOnlyItsWholeInThreeDJoinsIt), with a cut segment per part: the same (the
  // two objects split_colour_modes made from one segment) keeps them apart; different cuts, or
  // none, do not.
  const Eigen::Vector3d grey(30, 30, 30);
  const std::vector<Part> parts{
      {20, 20, 49, 49, 0.05, grey},  // 0: body, 900 px
      {50, 30, 55, 37, 0.04, grey},  // 1: handle, 48 px
  };
  const GroundingOptions o;
  const std::size_t body = area_px(parts[0]), handle = area_px(parts[1]);
  EXPECT_EQ(sizes_after_attached_parts(parts, o), (std::vector<std::size_t>{body + handle}));
  const std::vector<int> one_cut{3, 3}, two_cuts{3, 4}, one_side{3, -1};
  EXPECT_EQ(sizes_after_attached_parts(parts, o, &one_cut),
            (std::vector<std::size_t>{handle, body}));
  EXPECT_EQ(sizes_after_attached_parts(parts, o, &two_cuts),
            (std::vector<std::size_t>{body + handle}));
  EXPECT_EQ(sizes_after_attached_parts(parts, o, &one_side),
            (std::vector<std::size_t>{body + handle}));
}

TEST(GroundingStages, AttachedPartsDoNotChainWhatAColourCutParted) {
  // A chain of attached parts, all grey: a body C (label 0), a handle B (label 1, 6 x 12 px)
  // between it and a stub A (label 2, 2 px wide). A is small and touches only B in 3-D: it
  // joins B; B's outline is 36 pixel pairs, 20 of them step-free contact with C and A (0.56,
  // over attached_part_share): it joins C, the larger. Without cuts all three are one.
  // When one cut made C and A (two objects of segment 5), they must not end in one cluster,
  // though no single join pairs them: the stronger attachment (more step-free pairs) is kept,
  // the other not made.
  const Eigen::Vector3d grey(30, 30, 30);
  // (1) B touches C along 12 rows, A along 8: B joins C, A stays alone.
  const std::vector<Part> to_body{
      {20, 20, 49, 49, 0.05, grey},  // C: 900 px
      {50, 28, 55, 39, 0.04, grey},  // B: 72 px, 12 pairs with C
      {56, 30, 57, 37, 0.04, grey},  // A: 16 px, 8 pairs with B
  };
  // (2) C ends at row 35: B touches it along 8 rows and A (now 12 rows) along 12: A joins B,
  // and B (holding A) does not join C.
  const std::vector<Part> to_stub{
      {20, 20, 49, 35, 0.05, grey},  // C: 480 px
      {50, 28, 55, 39, 0.04, grey},  // B: 72 px, 8 pairs with C
      {56, 28, 57, 39, 0.04, grey},  // A: 24 px, 12 pairs with B
  };
  const GroundingOptions o;
  ASSERT_NEAR(o.attached_part_share, 0.5, 1e-12);
  EXPECT_EQ(sizes_after_attached_parts(to_body, o), (std::vector<std::size_t>{988}));
  EXPECT_EQ(sizes_after_attached_parts(to_stub, o), (std::vector<std::size_t>{576}));
  const std::vector<int> other_cuts{5, -1, 6}, c_and_a{5, -1, 5}, b_cut_too{5, 6, 5};
  EXPECT_EQ(sizes_after_attached_parts(to_body, o, &other_cuts), (std::vector<std::size_t>{988}));
  for (const std::vector<int>* cuts : {&c_and_a, &b_cut_too}) {
    EXPECT_EQ(sizes_after_attached_parts(to_body, o, cuts), (std::vector<std::size_t>{16, 972}));
    EXPECT_EQ(sizes_after_attached_parts(to_stub, o, cuts), (std::vector<std::size_t>{96, 480}));
  }
}

TEST(GroundingStages, APartEnclosedBetweenTwoJoinsTheOneWhoseColourItHas) {
  // A drill lying on the table: body above, battery below, the handle between them (12 x 4 px:
  // outline 32 pixel pairs, 12 to the body and 12 to the battery, both step-free: 0.75 of it is
  // joint, over attached_part_share). It joins the one whose colour it has; a part as wide but
  // 40 px tall (480 px, over min_visible_area_m2; outline 104, joint 24: 0.23) stays, though it
  // touches both in 3-D.
  const Eigen::Vector3d black(25, 25, 25), orange(55, 30, 10), blue(10, 30, 55);
  auto drill = [&](const Eigen::Vector3d& handle, int handle_rows) {
    const int v1 = 35 + handle_rows - 1;
    return std::vector<Part>{{20, 20, 59, 34, 0.05, black},             // body, 600 px
                             {30, 35, 41, v1, 0.04, handle},            // handle
                             {20, v1 + 1, 59, v1 + 15, 0.05, orange}};  // battery, 600 px
  };
  GroundingOptions o;
  EXPECT_EQ(sizes_after_attached_parts(drill(black, 4), o), (std::vector<std::size_t>{600, 648}));
  EXPECT_EQ(sizes_after_attached_parts(drill(orange, 4), o), (std::vector<std::size_t>{600, 648}));
  EXPECT_EQ(sizes_after_attached_parts(drill(blue, 4), o),
            (std::vector<std::size_t>{48, 600, 600}));  // the colour of neither: stays
  EXPECT_EQ(sizes_after_attached_parts(drill(black, 40), o),
            (std::vector<std::size_t>{480, 600, 600}));  // more free than joint outline
  // The handle's depth steps away from both (1 cm above the table): not touching in 3-D.
  std::vector<Part> stepped = drill(black, 4);
  stepped[1].height_m = 0.01;
  EXPECT_EQ(sizes_after_attached_parts(stepped, o), (std::vector<std::size_t>{48, 600, 600}));
}

namespace {

// Seen straight down (table 1 m away): a base 30 x 30 px (u, v 10..39) 5 cm high and a block 8 cm
// high lying across it as a band (u 14..41, v 18..23: past the base's right edge by 2 px).
// Labels: 0 the base's visible part below the band with its left column (u 10..13) up to the top,
// 1 the block, 2 the base's part above the band (u 14..39, v 10..17: a piece that the
// segmentation cut off), 3 a box 5 cm high beside the base (u 46..51, v 30..35: table between).
// With `strip`, the block's label also holds the base's two rows under the band (u 14..39,
// v 24..25, 5 cm: what a shadow gave the block) and a ledge past the base's edge at 5.2 cm
// (u 42..43, v 18..23: the block's own, outside the base), and label 0 the base's right column
// (u 36..39) up to the top as well (label 2 is u 14..35 then), so that the base's footprint holds
// the strip.
struct BandOnBase {
  PointCloud cloud;
  std::vector<int> labels;
  pd::CameraPlane plane;
};
BandOnBase band_across_base(bool strip) {
  const auto height_m = [](int u, int v) {
    if (in_rect(u, v, 14, 18, 41, 23)) return 0.08;
    if (in_rect(u, v, 42, 18, 43, 23)) return 0.052;
    if (in_rect(u, v, 10, 10, 39, 39) || in_rect(u, v, 46, 30, 51, 35)) return 0.05;
    return 0.0;
  };
  const auto label = [&](int u, int v) {
    if (in_rect(u, v, 14, 18, 41, 23)) return 1;
    if (in_rect(u, v, 42, 18, 43, 23)) return strip ? 1 : -1;
    if (strip && in_rect(u, v, 14, 24, 39, 25)) return 1;
    if (in_rect(u, v, 14, 10, strip ? 35 : 39, 17)) return 2;
    if (in_rect(u, v, 10, 10, 39, 39)) return 0;
    if (in_rect(u, v, 46, 30, 51, 35)) return 3;
    return -1;
  };
  BandOnBase s;
  s.cloud = tasc::test::organized_cloud([&](int u, int v) { return kTableZ - height_m(u, v); });
  s.labels.assign(static_cast<std::size_t>(kW * kH), -1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) s.labels[px(u, v)] = label(u, v);
  s.plane = table_plane(s.cloud);
  return s;
}

// The scene's clusters after support_heights, as the support-top stages get them.
pd::ClusterSet supported_clusters(const BandOnBase& s, const pd::TableGeometry& t,
                                  const GroundingOptions& o) {
  pd::ClusterSet set = pd::make_clusters(s.labels, t, 10);
  pd::support_heights(set.clusters, t, o);
  return set;
}

}  // namespace

TEST(GroundingStages, SupportTopInTheChildsNodeGoesBackToTheSupport) {
  // The block stands on the base (support_heights: base_m 5 cm, support 0). Of its label, the two
  // base rows under the band (26 x 2 px at the base's top, level, over the base) go back to the
  // base; the ledge past the base's edge (2 x 6 px) is over no support and stays the block's, as do
  // its own 28 x 6 px at 8 cm.
  const BandOnBase scene = band_across_base(/*strip=*/true);
  const pd::TableGeometry t(scene.cloud, scene.plane, tasc::test::grid_camera());
  const GroundingOptions o;
  pd::ClusterSet set = supported_clusters(scene, t, o);
  ASSERT_EQ(set.clusters.size(), 4u);
  ASSERT_EQ(set.clusters[1].support, 0);
  EXPECT_NEAR(set.clusters[1].base_m, 0.05, 1e-9);
  const std::size_t base_px = set.clusters[0].pixels.size();
  pd::return_support_surfaces(set.clusters, t, o);
  EXPECT_EQ(set.clusters[1].pixels.size(), 28u * 6u + 2u * 6u);
  EXPECT_EQ(set.clusters[0].pixels.size(), base_px + 26u * 2u);
  EXPECT_TRUE(std::is_sorted(set.clusters[0].pixels.begin(), set.clusters[0].pixels.end()));
  for (std::uint32_t p : set.clusters[1].pixels) EXPECT_GT(t.height_m(p), 0.051);
  EXPECT_NEAR(set.clusters[1].top_m, 0.08, 1e-9);
  EXPECT_NEAR(set.clusters[1].base_m, 0.05, 1e-9);  // kept
  // Its box starts at the block's first row now, and the base's footprint reaches the strip.
  EXPECT_EQ(set.clusters[1].box_px(1), 18.0);
  EXPECT_EQ(set.clusters[1].box_px(3), 23.0);
  EXPECT_TRUE(pd::inside_hull(set.clusters[0].footprint, t.on_table(px(26, 24))));
}

TEST(GroundingStages, SupportTopBeyondItsChildJoinsTheSupport) {
  // The base's part above the band (26 x 8 px) is cut off from the rest by the block standing on
  // the base: what lies between them is under the block. It joins the base. The box beside the
  // base at the same height has seen table between them: it stays apart, and so does the block.
  const BandOnBase scene = band_across_base(/*strip=*/false);
  const pd::TableGeometry t(scene.cloud, scene.plane, tasc::test::grid_camera());
  const GroundingOptions o;
  pd::ClusterSet set = supported_clusters(scene, t, o);
  ASSERT_EQ(set.clusters.size(), 4u);
  ASSERT_EQ(set.clusters[1].support, 0);
  EXPECT_EQ(set.clusters[2].support, -1);
  const std::size_t base_px = 30u * 30u - 26u * 6u - 26u * 8u;
  ASSERT_EQ(set.clusters[0].pixels.size(), base_px);
  pd::join_support_remnants(set.clusters, t, o);
  EXPECT_EQ(set.clusters[0].pixels.size(), base_px + 26u * 8u);
  EXPECT_TRUE(set.clusters[2].pixels.empty());
  EXPECT_EQ(set.clusters[1].pixels.size(), 28u * 6u);
  EXPECT_EQ(set.clusters[3].pixels.size(), 36u);
  // Off with the crossed-objects cue.
  pd::ClusterSet off = pd::make_clusters(scene.labels, t, 10);
  GroundingOptions no_gap;
  no_gap.crossed_gap_fraction = 0.0;
  pd::support_heights(off.clusters, t, no_gap);
  pd::join_support_remnants(off.clusters, t, no_gap);
  EXPECT_EQ(off.clusters[2].pixels.size(), 26u * 8u);
}

namespace {

// A table 1 m below the camera, bowed by up to 6 mm across the view (a real table is not quite
// flat: within RANSAC's 1 cm band, but each hypothesis's band holds other points), with a box on
// its left: depth z(u, v); mirrored = the same scene seen with the image columns reversed (the
// principal point is the image centre, so the mirror is x -> -x in the camera frame).
double bowed_table_z(int u, int v) {
  const double x = (u - 0.5 * (kW - 1)) / (0.5 * kW), y = (v - 0.5 * (kH - 1)) / (0.5 * kH);
  if (in_rect(u, v, 15, 30, 40, 60)) return kTableZ - 0.05;  // a box 5 cm high
  return kTableZ + 0.004 * x * x + 0.002 * y * y * y + 0.0015 * x;
}

// The orthogonal least-squares plane of the region's points by a second algorithm: the right
// singular vector of the centred points' matrix with the smallest singular value (Eigen's
// JacobiSVD), toward the camera.
std::pair<Eigen::Vector3d, double> least_squares_plane(const PointCloud& c,
                                                       const std::vector<std::uint8_t>& region) {
  std::vector<int> idx;
  for (int i = 0; i < kW * kH; ++i)
    if (region[static_cast<std::size_t>(i)]) idx.push_back(i);
  Eigen::MatrixX3d a(static_cast<Eigen::Index>(idx.size()), 3);
  for (std::size_t k = 0; k < idx.size(); ++k)
    a.row(static_cast<Eigen::Index>(k)) = c.points.col(idx[k]).transpose();
  const Eigen::RowVector3d mean = a.colwise().mean();
  a.rowwise() -= mean;
  Eigen::Vector3d n = Eigen::JacobiSVD<Eigen::MatrixX3d>(a, Eigen::ComputeThinV).matrixV().col(2);
  double d = -n.dot(mean.transpose());
  if (d < 0.0) n = -n, d = -d;
  return {n, d};
}

}  // namespace

TEST(GroundingStages, RefittedPlaneIsItsRegionsLeastSquaresPlaneWhateverTheSample) {
  const PointCloud cloud = tasc::test::organized_cloud(bowed_table_z);
  const PointCloud mirrored =
      tasc::test::organized_cloud([](int u, int v) { return bowed_table_z(kW - 1 - u, v); });
  GroundingOptions o;
  o.plane_refit = true;
  const auto plane = pd::find_support_plane(cloud, tasc::test::grid_camera(), std::nullopt, {}, o);
  const auto mplane =
      pd::find_support_plane(mirrored, tasc::test::grid_camera(), std::nullopt, {}, o);
  ASSERT_TRUE(plane && mplane);
  // A fixpoint: the plane is the least-squares plane of its own region, and the region is every
  // table pixel (all within 1 cm of it), not the box.
  const auto [n_ls, d_ls] = least_squares_plane(cloud, plane->table_px);
  EXPECT_NEAR(plane->n_cam.dot(n_ls), 1.0, 1e-12);  // within 1.4 microradians
  EXPECT_NEAR(plane->d, d_ls, 1e-9);
  std::size_t table_pixels = 0;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const bool box = in_rect(u, v, 15, 30, 40, 60);
      table_pixels += box ? 0 : 1;
      EXPECT_EQ(plane->table_px[static_cast<std::size_t>(px(u, v))], box ? 0 : 1) << u << " " << v;
    }
  EXPECT_EQ(plane->inliers, table_pixels);
  // The mirrored scene's strided RANSAC sample holds the other columns (odd for even), yet the
  // refitted plane is the mirror image: n = (-nx, ny, nz), the same d.
  EXPECT_NEAR(mplane->n_cam.x(), -plane->n_cam.x(), 1e-9);
  EXPECT_NEAR(mplane->n_cam.y(), plane->n_cam.y(), 1e-9);
  EXPECT_NEAR(mplane->n_cam.z(), plane->n_cam.z(), 1e-9);
  EXPECT_NEAR(mplane->d, plane->d, 1e-9);
}

namespace {

// A floor 0.5 m below a camera looking along it (a grazing view, f = 120 px on a 120 x 100 image):
// rows below the horizon see it from 0.6 m out to 7 m. Each point's signed distance to the floor
// plane n0 = (0, -1, 0), d0 = 0.5 is e(u, v) = +-(threshold + a seeded offset within 2 mm), so many
// points lie near the inlier threshold and a plane move of under a millimetre at 7 m moves some of
// them across it. Points farther than 7 m are missing (NaN).
constexpr double kGrazingF = 120.0, kFloorBelowM = 0.5, kGrazingFarM = 7.0;
PointCloud grazing_floor(double threshold_m) {
  tasc::Rng rng(15);
  std::vector<double> e(static_cast<std::size_t>(kW * kH));
  for (double& x : e) {
    const double offset = rng.uniform(-0.002, 0.002);
    x = (rng.uniform() < 0.5 ? -1.0 : 1.0) * (threshold_m + offset);
  }
  return tasc::test::organized_cloud(
      [&](int u, int v) {
        const double ry = (v - 0.5 * (kH - 1)) / kGrazingF;  // the ray's y per unit depth
        if (ry <= 0.0) return -1.0;
        // On the ray: n0 . p + d0 = -y + 0.5 = e, y = z ry.
        const double z = (kFloorBelowM - e[static_cast<std::size_t>(v * kW + u)]) / ry;
        return z <= kGrazingFarM ? z : -1.0;
      },
      kW, kH, kGrazingF);
}

// n0 = (0, -1, 0) turned by theta about the camera's x axis, and d0 + dd.
std::pair<Eigen::Vector3d, double> floor_turned(double theta_rad, double dd_m) {
  return {Eigen::Vector3d(0.0, -std::cos(theta_rad), std::sin(theta_rad)), kFloorBelowM + dd_m};
}

}  // namespace

namespace {
// The largest 8-connected set of a mask's pixels, by breadth-first search (defined below).
std::vector<std::uint8_t> largest_component(const std::vector<std::uint8_t>& mask, int w, int h);
}  // namespace

// refit_rounds follows a round's few changed pixels instead of labelling the mask again
// (follow_flips): its region must be the largest component of every mask, against a search
// written out here, in the cases it follows (a pixel leaving or joining the region, a peninsula
// cut off and joined again, a second blob joined over a bridge, the region cut in two with the
// smaller half within the flood bound) and those it must hand back to the labelling (cut in two
// large halves, a block beyond the flood bound, the region shrunk below another component); then
// random flips along a noisy disc's edge.
TEST(GroundingStages, FollowedRegionIsTheLargestComponent) {
  constexpr int Ws = 160, Hs = 90;
  auto at = [](std::vector<std::uint8_t>& m, int x, int y) -> std::uint8_t& {
    return m[static_cast<std::size_t>(y * Ws + x)];
  };
  std::vector<std::vector<std::uint8_t>> masks;
  std::vector<std::uint8_t> m(static_cast<std::size_t>(Ws * Hs), 0);
  for (int y = 5; y <= 65; ++y)
    for (int x = 5; x <= 84; ++x) at(m, x, y) = 1;  // the region: 80 x 61
  for (int y = 5; y <= 14; ++y)
    for (int x = 100; x <= 109; ++x) at(m, x, y) = 1;  // a blob of 100
  for (int x = 85; x <= 90; ++x) at(m, x, 40) = 1;     // a peninsula: 6 + 9 pixels
  for (int y = 39; y <= 41; ++y)
    for (int x = 91; x <= 93; ++x) at(m, x, y) = 1;
  at(m, 150, 80) = 1;  // a speck
  masks.push_back(m);
  // 1: the peninsula cut off, a pixel joining the region's edge, an interior pixel leaving, a
  // new speck, the old speck leaving.
  at(m, 85, 40) = 0, at(m, 4, 20) = 1, at(m, 30, 30) = 0, at(m, 130, 70) = 1, at(m, 150, 80) = 0;
  masks.push_back(m);
  // 2: the peninsula joined again, the blob joined over a bridge at row 8.
  at(m, 85, 40) = 1;
  for (int x = 85; x <= 99; ++x) at(m, x, 8) = 1;
  masks.push_back(m);
  // 3: column 20 removed: the left part (15 x 61 + 1) is cut off within the flood bound.
  for (int y = 5; y <= 65; ++y) at(m, 20, y) = 0;
  masks.push_back(m);
  // 4: column 52 removed: two parts of 31 and 32 columns, both beyond the flood bound.
  for (int y = 5; y <= 65; ++y) at(m, 52, y) = 0;
  masks.push_back(m);
  // 5: a block of 3199 pixels appears (beyond the flood bound), 6: the region (it) grows.
  for (int y = 70; y <= 89; ++y)
    for (int x = 0; x <= 159; ++x) at(m, x, y) = y == 70 && x == 60 ? 0 : 1;
  masks.push_back(m);
  at(m, 60, 70) = 1;
  masks.push_back(m);
  // 7: the region (the block) shrinks to its last row, 160 pixels, smaller than the parts cut
  // off before (the area test hands it to the labelling); the blob grows by 40.
  for (int y = 15; y <= 18; ++y)
    for (int x = 100; x <= 109; ++x) at(m, x, y) = 1;
  for (int y = 70; y <= 88; ++y)
    for (int x = 0; x <= 159; ++x) at(m, x, y) = 0;
  masks.push_back(m);
  const std::vector<bool> must_follow = {false, true, true, true, false, false, true, false};
  const std::vector<pd::FollowedRegion> got = pd::followed_regions(Ws, Hs, masks);
  ASSERT_EQ(got.size(), masks.size());
  for (std::size_t k = 0; k < masks.size(); ++k) {
    SCOPED_TRACE("mask " + std::to_string(k));
    EXPECT_EQ(got[k].region, largest_component(masks[k], Ws, Hs));
    EXPECT_EQ(got[k].followed, must_follow[k]);
    EXPECT_TRUE(got[k].seen_clean) << "the flood buffer is shared by the rounds";
  }
  // The cases differ: the peninsula's 15 pixels leave and join, the blob and bridge join, the
  // left part leaves.
  auto count = [](const std::vector<std::uint8_t>& r) {
    return std::count(r.begin(), r.end(), std::uint8_t{1});
  };
  EXPECT_EQ(count(got[0].region), 80 * 61 + 15);
  EXPECT_EQ(count(got[1].region), 80 * 61 + 1 - 1);
  EXPECT_EQ(count(got[2].region), 80 * 61 + 15 + 15 + 100);
  EXPECT_EQ(count(got[3].region), 80 * 61 + 15 + 15 + 100 - 16 * 61 - 1);

  // Random flips along the edge of a disc with specks around it, 40 rounds.
  tasc::Rng rng(7);
  std::vector<std::uint8_t> d(static_cast<std::size_t>(Ws * Hs), 0);
  auto edge = [](int x, int y) { return std::hypot(x - 80.0, y - 45.0) - 35.0; };
  for (int y = 0; y < Hs; ++y)
    for (int x = 0; x < Ws; ++x) {
      const double e = edge(x, y);
      d[static_cast<std::size_t>(y * Ws + x)] =
          e < 0.0 || (e < 4.0 && rng.uniform_int(0, 2) == 0) ? 1 : 0;
    }
  std::vector<std::vector<std::uint8_t>> rounds = {d};
  for (int r = 0; r < 40; ++r) {
    for (int f = 0; f < 30; ++f) {
      const int x = static_cast<int>(rng.uniform_int(40, 120)),
                y = static_cast<int>(rng.uniform_int(5, 85));
      if (std::abs(edge(x, y)) < 4.0) d[static_cast<std::size_t>(y * Ws + x)] ^= 1;
    }
    rounds.push_back(d);
  }
  const std::vector<pd::FollowedRegion> flips = pd::followed_regions(Ws, Hs, rounds);
  int followed = 0;
  for (std::size_t k = 0; k < rounds.size(); ++k) {
    SCOPED_TRACE("round " + std::to_string(k));
    EXPECT_EQ(flips[k].region, largest_component(rounds[k], Ws, Hs));
    EXPECT_TRUE(flips[k].seen_clean);
    followed += flips[k].followed ? 1 : 0;
  }
  EXPECT_GT(followed, 20);  // the test means something: most rounds are followed
}

// RefitMasks' band pass (only the pixels within a margin of the threshold re-tested while the
// plane has moved by less than that margin at every cloud point) gives the masks a full
// classification gives, against a per-pixel |n . p + d| <= threshold written out here: planes
// turned by 0.05 to 0.08 mrad (0.35 to 0.56 mm at 7 m: band passes that move points across the
// threshold), by 0.3 mrad (2.1 mm at 7 m but 0.3 mm at 1 m: a full pass is needed, the bound must
// count the farthest point), then near that one again (a band pass from the new full pass), then
// back. On every pixel and on the grid of every 2nd pixel; the boxes as the masks'.
TEST(GroundingStages, RefitBandPassEqualsAFullClassification) {
  const double threshold = GroundingOptions{}.plane_distance_m;
  const PointCloud cloud = grazing_floor(threshold);
  const std::vector<std::pair<Eigen::Vector3d, double>> planes = {
      floor_turned(0.0, 0.0),    floor_turned(8e-5, 0.0),     floor_turned(-5e-5, 2e-4),
      floor_turned(3e-4, 0.0),   floor_turned(3.8e-4, -1e-4), floor_turned(0.0, 0.0),
      floor_turned(-6e-5, -2e-4)};
  // Which ones may re-test only the band (the move bound |dn| max|p| + |dd| < 1 mm from the last
  // full pass, max|p| about 7.9 m here): worked out from the list above.
  const std::vector<bool> band_expected = {false, true, true, false, true, false, true};
  // The full pass on both paths (AVX2 where the CPU has it, and the baseline's).
  for (const std::pair<bool, int>& path :
       {std::pair{true, 1}, std::pair{true, 2}, std::pair{false, 1}, std::pair{false, 2}}) {
    const bool avx2 = path.first;
    const int step = path.second;
    tasc::cpu::avx2_allowed() = avx2;
    const int Ws = (kW + step - 1) / step, Hs = (kH + step - 1) / step;
    auto full_mask = [&](const Eigen::Vector3d& n, double d) {
      std::vector<std::uint8_t> m(static_cast<std::size_t>(Ws * Hs), 0);
      for (int y = 0; y < Hs; ++y)
        for (int x = 0; x < Ws; ++x) {
          const Eigen::Index i = static_cast<Eigen::Index>(y * step * kW + x * step);
          const double px_ = cloud.points(0, i), py = cloud.points(1, i), pz = cloud.points(2, i);
          if (!std::isfinite(pz)) continue;
          const double dist = std::abs(n.x() * px_ + n.y() * py + n.z() * pz + d);
          m[static_cast<std::size_t>(y * Ws + x)] = dist <= threshold ? 1 : 0;
        }
      return m;
    };
    const std::vector<pd::RefitMask> got = pd::refit_masks(cloud, step, threshold, planes);
    ASSERT_EQ(got.size(), planes.size());
    const std::vector<std::uint8_t> first = full_mask(planes[0].first, planes[0].second);
    std::vector<std::uint8_t> before;    // the mask of the plane before (want)
    int band_flips = 0, full_flips = 0;  // rounds whose flips were listed, by pass
    for (std::size_t k = 0; k < planes.size(); ++k) {
      SCOPED_TRACE("avx2 allowed " + std::to_string(avx2) + ", step " + std::to_string(step) +
                   ", plane " + std::to_string(k));
      const std::vector<std::uint8_t> want = full_mask(planes[k].first, planes[k].second);
      EXPECT_EQ(got[k].band_pass, band_expected[k]);
      int wrong = 0, crossed = 0, crossed_far = 0;
      std::array<int, 4> box = {Ws, Hs, -1, -1};
      for (int y = 0; y < Hs; ++y)
        for (int x = 0; x < Ws; ++x) {
          const std::size_t g = static_cast<std::size_t>(y * Ws + x);
          wrong += got[k].mask[g] != want[g] ? 1 : 0;
          if (want[g] != first[g]) {
            ++crossed;
            const double z = cloud.points(2, static_cast<Eigen::Index>(y * step * kW + x * step));
            crossed_far += z > 4.0 ? 1 : 0;
          }
          if (want[g])
            box = {std::min(box[0], x), std::min(box[1], y), std::max(box[2], x),
                   std::max(box[3], y)};
        }
      EXPECT_EQ(wrong, 0);
      EXPECT_EQ(got[k].box, box);
      // The flips refit_rounds follows: the pixels that changed from the mask before (written
      // out), none listed for the first mask; a list too long for the classifier may be withheld.
      if (k == 0) {
        EXPECT_FALSE(got[k].flips.has_value());
      } else {
        std::vector<int> changed;
        for (std::size_t g = 0; g < want.size(); ++g)
          if (want[g] != before[g]) changed.push_back(static_cast<int>(g));
        if (got[k].flips.has_value()) {
          EXPECT_EQ(*got[k].flips, changed);
          if (!changed.empty()) ++(got[k].band_pass ? band_flips : full_flips);
        } else {
          EXPECT_GT(changed.size(), 4096u) << "only a long list is withheld";
        }
      }
      before = want;
      // The test means something: every plane but the first's twin moves pixels (far ones too)
      // across the threshold relative to the first.
      if (k != 0 && k != 5) {
        EXPECT_GT(crossed, 10 / step);
        EXPECT_GT(crossed_far, 0);
      }
    }
    // The test means something: flips listed by band passes and by full passes.
    EXPECT_GT(band_flips, 0);
    EXPECT_GT(full_flips, 0);
  }
  tasc::cpu::avx2_allowed() = true;
}

namespace {

// A table seen obliquely (the camera 0.8 m above it, pitched 40 degrees down; 160 x 120, f = 150
// px), 1.2 m wide and 1.5 m deep from 0.4 m in front of the camera, bowed (up 6 mm at its sides,
// down 3 mm at its near and far edges: the rounds take 2 or 3 to repeat their region), a floor
// 0.75 m below it beyond its edges, three boxes' tops 4 to 12 cm above it; depth noise 1.5 mm per
// metre (seeded). `table` marks the pixels on the table, `box` those on a box top.
constexpr int kObliqueW = 160, kObliqueH = 120;
constexpr double kObliqueF = 150.0, kCameraAboveM = 0.8, kPitchRad = 40.0 * tasc::kPi / 180.0;
struct ObliqueTable {
  PointCloud cloud;
  std::vector<std::uint8_t> table, box;
  Eigen::Vector3d up;  // the table's normal toward the camera (d = kCameraAboveM)
};
ObliqueTable oblique_table() {
  ObliqueTable s;
  s.up = Eigen::Vector3d(0.0, -std::cos(kPitchRad), -std::sin(kPitchRad));
  // The table's in-plane axes: lateral (the camera's x) and forward (away from the camera).
  const Eigen::Vector3d lateral = Eigen::Vector3d::UnitX(), forward = s.up.cross(lateral);
  const Eigen::Vector3d below = -kCameraAboveM * s.up;  // the camera's foot on the table
  struct Box {
    double a0, a1, f0, f1, h;  // lateral, forward extent (m), height (m)
  };
  const std::array<Box, 3> boxes = {
      {{-0.35, -0.15, 0.7, 0.9, 0.12}, {0.05, 0.2, 0.9, 1.0, 0.04}, {0.25, 0.45, 1.2, 1.4, 0.08}}};
  const int n = kObliqueW * kObliqueH;
  s.table.assign(static_cast<std::size_t>(n), 0);
  s.box.assign(static_cast<std::size_t>(n), 0);
  tasc::Rng rng(7);
  s.cloud.organized = true;
  s.cloud.width_px = kObliqueW;
  s.cloud.height_px = kObliqueH;
  s.cloud.points.setConstant(3, n, std::numeric_limits<double>::quiet_NaN());
  for (int v = 0; v < kObliqueH; ++v)
    for (int u = 0; u < kObliqueW; ++u) {
      const Eigen::Vector3d r((u - 0.5 * (kObliqueW - 1)) / kObliqueF,
                              (v - 0.5 * (kObliqueH - 1)) / kObliqueF, 1.0);
      const double ur = s.up.dot(r);
      const double noise = rng.normal();
      if (ur >= 0.0) continue;  // above the horizon
      // The ray meets the plane at height h above the table at t r, t = (kCameraAboveM - h) / -ur.
      auto at_height = [&](double h) { return r * ((kCameraAboveM - h) / -ur); };
      auto coords = [&](const Eigen::Vector3d& p) {
        return std::pair<double, double>((p - below).dot(lateral), (p - below).dot(forward));
      };
      Eigen::Vector3d p = at_height(0.0);
      const auto [a, f] = coords(p);
      const bool on_table = std::abs(a) < 0.6 && f > 0.4 && f < 1.9;
      if (on_table) {
        const double x = a / 0.6, y = (f - 1.15) / 0.75;
        p = at_height(0.006 * x * x - 0.003 * y * y);  // the bow
        s.table[static_cast<std::size_t>(v * kObliqueW + u)] = 1;
      } else {
        p = at_height(-0.75);  // the floor
      }
      for (const Box& b : boxes) {
        const Eigen::Vector3d top = at_height(b.h);
        const auto [ta, tf] = coords(top);
        if (ta > b.a0 && ta < b.a1 && tf > b.f0 && tf < b.f1 && top.z() < p.z()) {
          p = top;
          s.table[static_cast<std::size_t>(v * kObliqueW + u)] = 0;
          s.box[static_cast<std::size_t>(v * kObliqueW + u)] = 1;
        }
      }
      if (p.z() > 8.0) continue;
      s.cloud.points.col(v * kObliqueW + u) = p * (1.0 + 0.0015 * noise);
    }
  return s;
}

// The largest 8-connected set of `mask`'s pixels (W x H), by breadth-first search.
std::vector<std::uint8_t> largest_component(const std::vector<std::uint8_t>& mask, int w, int h) {
  std::vector<int> label(mask.size(), 0);
  std::vector<std::uint8_t> best;
  std::size_t best_size = 0;
  int next = 0;
  for (int s = 0; s < w * h; ++s) {
    if (!mask[static_cast<std::size_t>(s)] || label[static_cast<std::size_t>(s)]) continue;
    ++next;
    std::vector<int> queue = {s};
    label[static_cast<std::size_t>(s)] = next;
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const int x = queue[q] % w, y = queue[q] / w;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          const std::size_t j = static_cast<std::size_t>(yy * w + xx);
          if (!mask[j] || label[j]) continue;
          label[j] = next;
          queue.push_back(yy * w + xx);
        }
    }
    if (queue.size() > best_size) {
      best_size = queue.size();
      best.assign(mask.size(), 0);
      for (int i : queue) best[static_cast<std::size_t>(i)] = 1;
    }
  }
  if (best.empty()) best.assign(mask.size(), 0);
  return best;
}

}  // namespace

// refit_to_region's result does not depend on its start: an oblique, bowed, noisy table with
// boxes on it, refitted from its true plane turned by 1.5 degrees either way about the camera's
// x axis and about its forward axis (through the table's middle; each start's region its inliers,
// computed here), ends in the same region, plane and inlier count, bit for bit. The common answer
// is checked against computations written out here: it is the least-squares plane (SVD) of its
// region and the region is that plane's largest 8-connected inlier set (a fixed point: the rounds
// ended before the cap), holding no box pixel and nearly every table pixel.
TEST(GroundingStages, RefitToRegionEndsTheSameFromPlanesTiltedEitherWay) {
  const ObliqueTable s = oblique_table();
  const PointCloud& c = s.cloud;
  const int n = kObliqueW * kObliqueH;
  GroundingOptions o;
  const double threshold = o.plane_distance_m;
  auto inliers_of = [&](const Eigen::Vector3d& nn, double d) {
    std::vector<std::uint8_t> m(static_cast<std::size_t>(n), 0);
    for (int i = 0; i < n; ++i)
      if (std::isfinite(c.points(2, i)))
        m[static_cast<std::size_t>(i)] = std::abs(nn.dot(c.points.col(i)) + d) <= threshold;
    return m;
  };
  // The table's middle (1.15 m forward of the camera's foot) as the pivot.
  const Eigen::Vector3d forward = s.up.cross(Eigen::Vector3d::UnitX());
  const Eigen::Vector3d mid = -kCameraAboveM * s.up + 1.15 * forward;
  const double tilt = 1.5 * tasc::kPi / 180.0;
  std::vector<pd::CameraPlane> results;
  std::vector<std::vector<std::uint8_t>> starts;
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(Eigen::Vector3d::UnitX()), forward})
    for (const double sign : {-1.0, 1.0}) {
      pd::CameraPlane start;
      start.n_cam = Eigen::AngleAxisd(sign * tilt, axis) * s.up;
      start.d = -start.n_cam.dot(mid);
      start.table_px = inliers_of(start.n_cam, start.d);
      starts.push_back(start.table_px);
      results.push_back(pd::refit_to_region(c, start, o));
    }
  // The starts differ (each a band of the table across its own tilt).
  for (std::size_t k = 1; k < starts.size(); ++k) {
    int differ = 0;
    for (int i = 0; i < n; ++i)
      differ += starts[k][static_cast<std::size_t>(i)] != starts[0][static_cast<std::size_t>(i)];
    EXPECT_GT(differ, n / 20) << "start " << k;
  }
  const pd::CameraPlane& r = results[0];
  for (std::size_t k = 1; k < results.size(); ++k) {
    SCOPED_TRACE("start " + std::to_string(k));
    EXPECT_EQ(results[k].n_cam.x(), r.n_cam.x());
    EXPECT_EQ(results[k].n_cam.y(), r.n_cam.y());
    EXPECT_EQ(results[k].n_cam.z(), r.n_cam.z());
    EXPECT_EQ(results[k].d, r.d);
    EXPECT_EQ(results[k].inliers, r.inliers);
    EXPECT_TRUE(results[k].table_px == r.table_px);
  }
  // The common answer: its region's least-squares plane by SVD ...
  std::vector<int> idx;
  for (int i = 0; i < n; ++i)
    if (r.table_px[static_cast<std::size_t>(i)]) idx.push_back(i);
  ASSERT_GT(idx.size(), 1000u);
  Eigen::MatrixX3d a(static_cast<Eigen::Index>(idx.size()), 3);
  for (std::size_t k = 0; k < idx.size(); ++k)
    a.row(static_cast<Eigen::Index>(k)) = c.points.col(idx[k]).transpose();
  const Eigen::RowVector3d mean = a.colwise().mean();
  a.rowwise() -= mean;
  Eigen::Vector3d n_ls =
      Eigen::JacobiSVD<Eigen::MatrixX3d>(a, Eigen::ComputeThinV).matrixV().col(2);
  if (n_ls.dot(r.n_cam) < 0.0) n_ls = -n_ls;
  EXPECT_NEAR(r.n_cam.dot(n_ls), 1.0, 1e-12);
  EXPECT_NEAR(r.d, -n_ls.dot(mean.transpose()), 1e-9);
  // ... and the region is that plane's largest connected inlier set.
  EXPECT_TRUE(largest_component(inliers_of(r.n_cam, r.d), kObliqueW, kObliqueH) == r.table_px);
  EXPECT_EQ(r.inliers, idx.size());
  std::size_t on_box = 0, table = 0, table_in = 0;
  for (int i = 0; i < n; ++i) {
    const std::size_t j = static_cast<std::size_t>(i);
    on_box += s.box[j] && r.table_px[j];
    table += s.table[j];
    table_in += s.table[j] && r.table_px[j];
  }
  EXPECT_EQ(on_box, 0u);
  EXPECT_GT(table_in, table * 99 / 100);
  EXPECT_EQ(idx.size(), table_in);  // nothing off the table (the floor is 0.75 m below)
}

// The pixel options for a camera of focal length f are the reference camera's (615 px) times
// s = f / 615 for lengths and s^2 for areas, rounded: worked out by hand from the defaults (gap 2,
// contacts 5, link 2, fragment link 4, smoothing 10, seed 20 px, cluster 50 px).
TEST(GroundingStages, PixelOptionsFollowTheFocalLength) {
  auto camera = [](double fx, double fy) {
    tasc::CameraModel c;
    c.K << fx, 0, 320, 0, fy, 240, 0, 0, 1;
    return c;
  };
  const GroundingOptions o;
  const GroundingOptions twice = pd::pixel_options_for_camera(o, camera(1230.0, 1230.0));
  EXPECT_EQ(twice.seed_edge_gap_px, 4);
  EXPECT_EQ(twice.min_contact_pairs, 10);
  EXPECT_EQ(twice.link_radius_px, 4);
  EXPECT_EQ(twice.fragment_link_radius_px, 8);
  EXPECT_DOUBLE_EQ(twice.normal_smoothing_px, 20.0);
  EXPECT_EQ(twice.min_seed_px, 80);
  EXPECT_EQ(twice.min_cluster_px, 200);
  EXPECT_EQ(twice.plane_stride_px, 16);
  EXPECT_EQ(twice.plane_evidence_stride_px, 4);
  EXPECT_EQ(twice.local_table_window_px, 122);
  EXPECT_EQ(twice.thin_flank_px, 8);
  const GroundingOptions half = pd::pixel_options_for_camera(o, camera(307.5, 307.5));
  EXPECT_EQ(half.seed_edge_gap_px, 1);
  EXPECT_EQ(half.min_contact_pairs, 3);  // 2.5, rounded half away from zero
  EXPECT_EQ(half.link_radius_px, 1);
  EXPECT_EQ(half.fragment_link_radius_px, 2);
  EXPECT_DOUBLE_EQ(half.normal_smoothing_px, 5.0);
  EXPECT_EQ(half.min_seed_px, 5);
  EXPECT_EQ(half.min_cluster_px, 13);  // 12.5
  EXPECT_EQ(half.plane_stride_px, 4);
  EXPECT_EQ(half.plane_evidence_stride_px, 1);
  EXPECT_EQ(half.local_table_window_px, 31);  // 30.5
  EXPECT_EQ(half.thin_flank_px, 2);
  // The real captures' camera (fx 612.937, fy 613.173): every integer option as given.
  const GroundingOptions d435 = pd::pixel_options_for_camera(o, camera(612.937, 613.173));
  EXPECT_EQ(d435.seed_edge_gap_px, o.seed_edge_gap_px);
  EXPECT_EQ(d435.min_contact_pairs, o.min_contact_pairs);
  EXPECT_EQ(d435.link_radius_px, o.link_radius_px);
  EXPECT_EQ(d435.fragment_link_radius_px, o.fragment_link_radius_px);
  EXPECT_EQ(d435.min_seed_px, o.min_seed_px);
  EXPECT_EQ(d435.min_cluster_px, o.min_cluster_px);
  EXPECT_EQ(d435.plane_stride_px, o.plane_stride_px);
  EXPECT_EQ(d435.plane_evidence_stride_px, o.plane_evidence_stride_px);
  EXPECT_EQ(d435.local_table_window_px, o.local_table_window_px);
  EXPECT_EQ(d435.thin_flank_px, o.thin_flank_px);
  EXPECT_EQ(std::lround(0.5 * d435.normal_smoothing_px), std::lround(0.5 * o.normal_smoothing_px));
  // Anisotropic pixels: the geometric mean of fx and fy; the link radius stays within 1..8; a
  // fragment radius of 0 (fragments dropped) stays 0; no focal length: unchanged.
  EXPECT_EQ(pd::pixel_options_for_camera(o, camera(1230.0, 307.5)).min_cluster_px, 50);
  GroundingOptions wide = o;
  wide.link_radius_px = 6;
  wide.fragment_link_radius_px = 0;
  wide.local_table_window_px = 0;  // the local table off: stays off
  wide.thin_flank_px = 0;          // no flanks: stays so
  const GroundingOptions wide2 = pd::pixel_options_for_camera(wide, camera(1230.0, 1230.0));
  EXPECT_EQ(wide2.link_radius_px, 8);
  EXPECT_EQ(wide2.fragment_link_radius_px, 0);
  EXPECT_EQ(wide2.local_table_window_px, 0);
  EXPECT_EQ(wide2.thin_flank_px, 0);
  EXPECT_EQ(pd::pixel_options_for_camera(o, camera(0.0, 0.0)).min_cluster_px, 50);
}

// A rim broken by a one-pixel dropout, seen by a 615 px camera and by one of twice the focal
// length (each pixel two by two: the dropout two pixels wide). With the options scaled to each
// camera the depth split links across the dropout in both (one piece); with the reference
// camera's link radius at twice the resolution the rim falls in two.
TEST(GroundingStages, ScaledLinkRadiusBridgesTheSameDropoutAtTwiceTheResolution) {
  auto rim = [](int scale) {
    const int w = 40 * scale, h = 10 * scale;
    const double f = 615.0 * scale;
    // A flat rim at 0.8 m with the dropout at column 20 of the coarse camera.
    const PointCloud c = tasc::test::organized_cloud(
        [scale](int u, int) { return u / scale == 20 ? 0.0 : 0.8; }, w, h, f);
    tasc::CameraModel cam;
    cam.width_px = w;
    cam.height_px = h;
    cam.K << f, 0, 0.5 * (w - 1), 0, f, 0.5 * (h - 1), 0, 0, 1;
    return std::pair{c, cam};
  };
  auto pieces = [](const PointCloud& c, const GroundingOptions& o) {
    std::vector<std::uint8_t> cand(static_cast<std::size_t>(c.width_px * c.height_px), 0);
    for (int i = 0; i < c.width_px * c.height_px; ++i)
      cand[static_cast<std::size_t>(i)] = std::isfinite(c.points(2, i)) ? 1 : 0;
    std::set<int> labels;
    for (int l : pd::segment_candidates(c, cand, o))
      if (l >= 0) labels.insert(l);
    return labels.size();
  };
  const GroundingOptions o;
  const auto [coarse, coarse_cam] = rim(1);
  const auto [fine, fine_cam] = rim(2);
  EXPECT_EQ(pieces(coarse, pd::pixel_options_for_camera(o, coarse_cam)), 1u);
  EXPECT_EQ(pieces(fine, pd::pixel_options_for_camera(o, fine_cam)), 1u);
  EXPECT_EQ(pieces(fine, o), 2u);
}

TEST(GroundingStages, ExposureLevelFollowsAGainAndIgnoresAHaze) {
  // Canny's thresholds scale with exposure_level (docs/perception.md, "Frames we do not have",
  // session 11). Against a sort of the crop's brightest channels (element 9 (n - 1) / 10, less
  // the black level) on a random frame, its gain 1.2 and its haze +20 (relit as test_real_unseen
  // does, c -> clip(g c + h)): the same level with the haze, 1.2 x the level (to the rounding)
  // with the gain. Only the crop's pixels count: the frame outside it is white.
  tasc::Rng rng(20261217);
  const int w = 40, h = 30;
  tasc::RgbImage frame;
  frame.width_px = w;
  frame.height_px = h;
  frame.rgb.assign(static_cast<std::size_t>(3 * w * h), 255);
  pd::CandidateCrop crop;
  crop.W = w;
  crop.u0 = 5;
  crop.v0 = 4;
  crop.cw = 25;
  crop.ch = 20;
  for (int y = 0; y < crop.ch; ++y)
    for (int x = 0; x < crop.cw; ++x)
      for (int k = 0; k < 3; ++k)
        frame.rgb[3 * crop.full(x, y) + static_cast<std::size_t>(k)] =
            static_cast<std::uint8_t>(rng.uniform_int(0, 200));
  const auto by_sort = [&](const tasc::RgbImage& im, int black) {
    std::vector<int> v;
    for (int y = 0; y < crop.ch; ++y)
      for (int x = 0; x < crop.cw; ++x) {
        const std::uint8_t* p = &im.rgb[3 * crop.full(x, y)];
        v.push_back(std::max({p[0], p[1], p[2]}));
      }
    std::sort(v.begin(), v.end());
    return static_cast<double>(v[9 * (v.size() - 1) / 10] - black);
  };
  const auto relit = [&](double gain, int haze) {
    tasc::RgbImage t = frame;
    for (std::uint8_t& c : t.rgb)
      c = static_cast<std::uint8_t>(std::min(255L, std::lround(gain * c) + haze));
    return t;
  };
  const double level = pd::exposure_level(frame, crop, 0);
  EXPECT_EQ(level, by_sort(frame, 0));
  EXPECT_GT(level, 150.0);
  const tasc::RgbImage hazy = relit(1.0, 20), bright = relit(1.2, 0);
  EXPECT_EQ(pd::exposure_level(hazy, crop, 20), by_sort(hazy, 20));
  EXPECT_EQ(pd::exposure_level(hazy, crop, 20), level);
  EXPECT_EQ(pd::exposure_level(bright, crop, 0), by_sort(bright, 0));
  EXPECT_NEAR(pd::exposure_level(bright, crop, 0), 1.2 * level, 0.5);
}

// canny_edges' stage tests (docs/perception.md, "Review leftovers, session 12"): a 60 x 40 frame,
// white outside a 40 x 30 crop at (5, 4) of 5 x 5 px blocks of random grey levels in lo..hi
// (each channel within 4 of the block's grey): steps of every contrast up to hi - lo, so Canny's
// thresholds decide which of them are edges.
struct CannyFrame {
  tasc::RgbImage rgb;
  pd::CandidateCrop crop;
};
CannyFrame canny_frame(int lo, int hi) {
  tasc::Rng rng(20261217);
  CannyFrame f;
  f.rgb.width_px = 60;
  f.rgb.height_px = 40;
  f.rgb.rgb.assign(static_cast<std::size_t>(3 * 60 * 40), 255);
  f.crop.W = 60;
  f.crop.u0 = 5;
  f.crop.v0 = 4;
  f.crop.cw = 40;
  f.crop.ch = 30;
  std::vector<int> grey(8 * 6);
  for (int& g : grey) g = rng.uniform_int(lo, hi);
  for (int y = 0; y < f.crop.ch; ++y)
    for (int x = 0; x < f.crop.cw; ++x)
      for (int k = 0; k < 3; ++k)
        f.rgb.rgb[3 * f.crop.full(x, y) + static_cast<std::size_t>(k)] =
            static_cast<std::uint8_t>(std::clamp<std::int64_t>(
                grey[static_cast<std::size_t>((y / 5) * 8 + x / 5)] + rng.uniform_int(-4, 4), 0,
                255));
  return f;
}
// The crop as OpenCV sees the frame (a view of its buffer, cut and copied by cv::Mat itself).
cv::Mat crop_of(const CannyFrame& f) {
  const cv::Mat frame(f.rgb.height_px, f.rgb.width_px, CV_8UC3,
                      const_cast<std::uint8_t*>(f.rgb.rgb.data()));
  return frame(cv::Rect(f.crop.u0, f.crop.v0, f.crop.cw, f.crop.ch)).clone();
}
// The documented level, by a sort: element 9 (n - 1) / 10 of the crop's brightest channels, less
// the black level.
double level_by_sort(const CannyFrame& f, int black) {
  std::vector<int> v;
  for (int y = 0; y < f.crop.ch; ++y)
    for (int x = 0; x < f.crop.cw; ++x) {
      const std::uint8_t* p = &f.rgb.rgb[3 * f.crop.full(x, y)];
      v.push_back(std::max({p[0], p[1], p[2]}));
    }
  std::sort(v.begin(), v.end());
  return static_cast<double>(v[9 * (v.size() - 1) / 10] - black);
}
cv::Mat canny_at(const cv::Mat& image, double gain, const GroundingOptions& o) {
  cv::Mat e;
  cv::Canny(image, e, gain * o.canny_low, gain * o.canny_high, 3, true);
  return e;
}
bool same_edges(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

TEST(GroundingStages, CannyEdgesScaleTheirThresholdsByTheExposureGain) {
  // Thresholds gain x (canny_low, canny_high), gain = level / canny_reference_level clamped to
  // kMinCannyGain .. kMaxCannyGain: against cv::Canny on the crop with the thresholds worked out
  // from the sorted level. The unscaled thresholds give other edges (the case can fail).
  const CannyFrame f = canny_frame(100, 150);
  const cv::Mat crop = crop_of(f);
  GroundingOptions o;
  const int black = 30;
  const double level = level_by_sort(f, black);
  const double gain = level / o.canny_reference_level;
  ASSERT_GT(gain, pd::kMinCannyGain);
  ASSERT_LT(gain, pd::kMaxCannyGain);
  const cv::Mat edges = pd::canny_edges(f.rgb, f.crop, o, 0.0, black);
  EXPECT_TRUE(same_edges(edges, canny_at(crop, gain, o)));
  EXPECT_FALSE(same_edges(edges, canny_at(crop, 1.0, o)));
  EXPECT_GT(cv::countNonZero(edges), cv::countNonZero(canny_at(crop, 1.0, o)));
  // A black level near the crop's level: gain under kMinCannyGain, clamped to it.
  const int near_black = static_cast<int>(level_by_sort(f, 0)) - 5;
  const double low_gain = level_by_sort(f, near_black) / o.canny_reference_level;
  ASSERT_LT(low_gain, pd::kMinCannyGain);
  const cv::Mat clamped_low = pd::canny_edges(f.rgb, f.crop, o, 0.0, near_black);
  EXPECT_TRUE(same_edges(clamped_low, canny_at(crop, pd::kMinCannyGain, o)));
  EXPECT_FALSE(same_edges(clamped_low, canny_at(crop, low_gain, o)));
  // A black level over the crop's level (the level <= 0): the lowest gain too, not 1.
  EXPECT_TRUE(same_edges(pd::canny_edges(f.rgb, f.crop, o, 0.0, 255),
                         canny_at(crop, pd::kMinCannyGain, o)));
  // A reference level a third of the crop's (steps of up to 200 grey values): gain 3, over
  // kMaxCannyGain, clamped to it.
  const CannyFrame g = canny_frame(0, 200);
  const cv::Mat g_crop = crop_of(g);
  o.canny_reference_level = level_by_sort(g, 0) / 3.0;
  const cv::Mat clamped_high = pd::canny_edges(g.rgb, g.crop, o, 0.0, 0);
  EXPECT_TRUE(same_edges(clamped_high, canny_at(g_crop, pd::kMaxCannyGain, o)));
  EXPECT_FALSE(same_edges(clamped_high, canny_at(g_crop, 3.0, o)));
  // canny_reference_level 0: thresholds as given.
  o.canny_reference_level = 0.0;
  EXPECT_TRUE(same_edges(pd::canny_edges(f.rgb, f.crop, o, 0.0, black), canny_at(crop, 1.0, o)));
}

TEST(GroundingStages, CannyEdgesOfADoubledExposureAreTheOriginalOnes) {
  // Every value doubled (no value over 127: nothing clips; black level 0): the level doubles, so
  // the thresholds do, and the squared Sobel magnitudes grow by 4 as the squared thresholds do:
  // the same edges exactly. With fixed thresholds the doubled image has more (its weak steps
  // pass them).
  const CannyFrame f = canny_frame(60, 110);
  CannyFrame doubled = f;
  for (std::uint8_t& c : doubled.rgb.rgb)
    if (c != 255) c = static_cast<std::uint8_t>(2 * c);
  const GroundingOptions o;
  ASSERT_EQ(level_by_sort(doubled, 0), 2.0 * level_by_sort(f, 0));
  ASSERT_GT(level_by_sort(f, 0) / o.canny_reference_level, pd::kMinCannyGain);
  ASSERT_LT(level_by_sort(doubled, 0) / o.canny_reference_level, pd::kMaxCannyGain);
  const cv::Mat edges = pd::canny_edges(f.rgb, f.crop, o, 0.0, 0);
  EXPECT_GT(cv::countNonZero(edges), 0);
  EXPECT_TRUE(same_edges(pd::canny_edges(doubled.rgb, doubled.crop, o, 0.0, 0), edges));
  EXPECT_FALSE(same_edges(canny_at(crop_of(doubled), 1.0, o), canny_at(crop_of(f), 1.0, o)));
}

TEST(GroundingStages, CannyEdgesOfACoarseCameraRunOnTheCropUpsampled) {
  // A camera k = round(log2(kReferenceFocalPx / f)) octaves coarser: the crop bilinearly upsampled
  // by 2^min(k, kMaxCannyOctaves), Canny there (the same scaled thresholds), and a crop pixel an
  // edge when any pixel of its 2^k x 2^k block is (worked out here block by block). k <= 0 (a
  // camera within half an octave of the reference or finer) and an unknown focal length (0, NaN):
  // Canny on the crop itself.
  const CannyFrame f = canny_frame(100, 150);
  const cv::Mat crop = crop_of(f);
  const GroundingOptions o;
  const double gain = level_by_sort(f, 0) / o.canny_reference_level;
  ASSERT_GT(gain, pd::kMinCannyGain);  // inside the clamp: the gain as worked out here
  ASSERT_LT(gain, pd::kMaxCannyGain);
  const auto upsampled = [&](int m) {
    cv::Mat fine, fine_edges;
    cv::resize(crop, fine, cv::Size(m * crop.cols, m * crop.rows), 0, 0, cv::INTER_LINEAR);
    fine_edges = canny_at(fine, gain, o);
    cv::Mat back(crop.size(), CV_8U, cv::Scalar(0));
    for (int y = 0; y < fine_edges.rows; ++y)
      for (int x = 0; x < fine_edges.cols; ++x)
        if (fine_edges.at<std::uint8_t>(y, x)) back.at<std::uint8_t>(y / m, x / m) = 255;
    return back;
  };
  const cv::Mat plain = canny_at(crop, gain, o);
  const double ref = pd::kReferenceFocalPx;
  const cv::Mat one_octave = pd::canny_edges(f.rgb, f.crop, o, ref / 2.0, 0);
  EXPECT_TRUE(same_edges(one_octave, upsampled(2)));
  EXPECT_FALSE(same_edges(one_octave, plain));
  // One octave more than kMaxCannyOctaves asked for, the cap taken (and the cap's upsampling
  // differs from the next octave's, so a looser cap would fail here).
  const int cap = pd::kMaxCannyOctaves;
  const cv::Mat beyond_cap = pd::canny_edges(f.rgb, f.crop, o, ref / std::ldexp(1.0, cap + 1), 0);
  EXPECT_TRUE(same_edges(beyond_cap, upsampled(1 << cap)));
  EXPECT_FALSE(same_edges(upsampled(2 << cap), upsampled(1 << cap)));
  for (const double focal : {ref / 1.3, ref, 2.0 * ref, 0.0, std::nan("")})
    EXPECT_TRUE(same_edges(pd::canny_edges(f.rgb, f.crop, o, focal, 0), plain)) << focal;
}

TEST(GroundingStages, FragmentsDoNotJoinAnObjectTheirColourCutPartedThemFrom) {
  // A cluster at 5 cm (label 0, u/v 20..29), a fragment 2 px right of it at the same depth
  // (label 1, u 32..33, v 24..25) and a second cluster at 5 cm 3 px right of the fragment
  // (label 3, u 36..45, v 20..29). split_colour_modes cut one segment (5) into labels 0 and 1:
  // the fragment is an object of its own colour, under min_cluster_px. In window order the
  // fragment's first linked pixel is cluster 0's (u 29, 3 px left and 2 up); with the cut it
  // joins cluster 3 (not parted from it), or stays when cluster 3 is cut from it too. Without
  // cuts it joins cluster 0 as before.
  const PointCloud c = tasc::test::organized_cloud([](int u, int v) {
    return in_rect(u, v, 20, 20, 29, 29) || in_rect(u, v, 32, 24, 33, 25) ||
                   in_rect(u, v, 36, 20, 45, 29)
               ? kTableZ - 0.05
               : kTableZ;
  });
  const std::vector<int> labels = label_image([](int u, int v) {
    return in_rect(u, v, 20, 20, 29, 29)   ? 0
           : in_rect(u, v, 32, 24, 33, 25) ? 1
           : in_rect(u, v, 36, 20, 45, 29) ? 3
                                           : -1;
  });
  const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
  const GroundingOptions o;
  using Cuts = std::vector<pd::ColourCutObject>;
  struct Case {
    std::vector<int> cut_per_label;
    std::size_t cluster0_px, cluster3_px, fragment_px;
  };
  for (const Case& k : {Case{{-1, -1, -1, -1}, 104, 100, 0}, Case{{5, 5, -1, -1}, 100, 104, 0},
                        Case{{5, 5, -1, 5}, 100, 100, 4}}) {
    pd::ClusterSet set = pd::make_clusters(labels, t, 50, &k.cut_per_label);
    ASSERT_EQ(set.clusters.size(), 2u);
    ASSERT_EQ(set.fragments.size(), 1u);
    pd::absorb_fragments(set, t, o);
    EXPECT_EQ(set.clusters[0].pixels.size(), k.cluster0_px) << k.cut_per_label[3];
    EXPECT_EQ(set.clusters[1].pixels.size(), k.cluster3_px) << k.cut_per_label[3];
    EXPECT_EQ(set.fragments[0].size(), k.fragment_px) << k.cut_per_label[3];
  }
  // The fragment that joined cluster 3 took its cut object along; cluster 0 stays apart from it.
  const std::vector<int> cut{5, 5, -1, -1};
  pd::ClusterSet set = pd::make_clusters(labels, t, 50, &cut);
  pd::absorb_fragments(set, t, o);
  EXPECT_EQ(set.clusters[1].colour_cuts, (Cuts{{5, 1}}));
  EXPECT_TRUE(pd::apart_by_colour_cut(set.clusters[0], set.clusters[1]));
}

TEST(GroundingStages, ASteppedObjectStaysTwoPiecesWhenItsUpperPartCouldBeAnObject) {
  // One object of two levels seen straight down, the two levels two segments (LCCP cuts at the
  // concave step): a lower part 60 x 50 px at 6 cm (label 0) with a raised part at 10 cm on it
  // (label 1). Geometrically this is a box standing on a larger box of the same colour, which
  // stands_on_level_of keeps apart (session 11): a raised part with the visible area of an
  // object (26 x 26 px: 676 (0.9 m / 600)^2 = 1.5e-3 m^2 >= min_visible_area_m2) stays a piece
  // of its own; a smaller one (20 x 20 px: 9.0e-4 m^2) joins (the stacked rule). The choice is
  // stated in docs/perception.md, "Review leftovers, session 12".
  for (const int side : {26, 20}) {
    const auto in_raised = [side](int u, int v) {
      return in_rect(u, v, 45, 30, 45 + side - 1, 30 + side - 1);
    };
    const PointCloud c = tasc::test::organized_cloud([&](int u, int v) {
      return in_raised(u, v) ? kTableZ - 0.10 : in_lid(u, v) ? kTableZ - 0.06 : kTableZ;
    });
    const std::vector<int> labels = label_image([&](int u, int v) {
      return in_raised(u, v) ? 1 : in_lid(u, v) ? 0 : -1;
    });
    const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
    pd::ClusterSet set = pd::make_clusters(labels, t, 10);
    ASSERT_EQ(set.clusters.size(), 2u);
    const GroundingOptions o;
    const std::size_t raised = static_cast<std::size_t>(side * side);
    const std::size_t all = static_cast<std::size_t>(
        std::count_if(labels.begin(), labels.end(), [](int l) { return l >= 0; }));
    const double raised_z = kTableZ - 0.10;  // the raised part's depth, as in the cloud above
    const double raised_m2 = static_cast<double>(raised) * (raised_z / kF) * (raised_z / kF);
    const bool object_sized = raised_m2 >= o.min_visible_area_m2;
    EXPECT_EQ(object_sized, side == 26);
    EXPECT_NEAR(set.clusters[1].area_m2, raised_m2, 0.02 * raised_m2) << side;
    EXPECT_EQ(pd::stands_on_level_of(set.clusters[0], set.clusters[1], t, o), object_sized) << side;
    pd::merge_pieces(set.clusters, t, o);
    EXPECT_EQ(sorted_sizes(set.clusters), object_sized
                                              ? (std::vector<std::size_t>{raised, all - raised})
                                              : (std::vector<std::size_t>{all}))
        << side;
  }
}

TEST(GroundingStages, NearestGapIsTheBruteForceMinimum) {
  // nearest_gap_m against every pair of the same subsampled points: equal bit for bit (the same
  // minimum of the same squared norms). Points on a coarse lattice along one axis give many equal
  // coordinates (ties at the scan's break), the clouds overlap or stand apart along it, the axis
  // is x, y or z in turn (the scan runs along the axis of the centroids' largest difference), and
  // a NaN point takes the every-pair path.
  tasc::Rng rng(20261217);
  for (int trial = 0; trial < 200; ++trial) {
    PointCloud cloud;
    const int n = 1 + static_cast<int>(rng.uniform_int(0, 300));
    cloud.points.resize(3, n);
    const double shift = rng.uniform(0.0, 0.3);
    for (int i = 0; i < n; ++i) {
      const double x = 0.01 * static_cast<double>(rng.uniform_int(0, 20));
      cloud.points.col(i) << x + (i % 2 ? shift : 0.0), rng.uniform(-0.1, 0.1),
          rng.uniform(0.5, 1.0);
      std::swap(cloud.points(0, i), cloud.points(trial % 3, i));
    }
    if (trial % 10 == 9) cloud.points(1, 0) = std::nan("");
    std::vector<std::uint32_t> a, b;
    for (int i = 0; i < n; ++i) (i % 2 ? b : a).push_back(static_cast<std::uint32_t>(i));
    const std::size_t sa = 1 + static_cast<std::size_t>(rng.uniform_int(0, 3));
    const std::size_t sb = 1 + static_cast<std::size_t>(rng.uniform_int(0, 3));
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < a.size(); i += sa)
      for (std::size_t j = 0; j < b.size(); j += sb)
        best = std::min(best, (cloud.points.col(a[i]) - cloud.points.col(b[j])).squaredNorm());
    // (std::min keeps the best over a NaN norm, in both: never NaN.)
    EXPECT_EQ(pd::nearest_gap_m(cloud, a, sa, b, sb), std::sqrt(best)) << trial;
  }
}

TEST(GroundingStages, MakeClustersIsEveryLabelledPixelInOrder) {
  // make_clusters (its skip of 8 unlabelled pixels at a time; cluster_of's box, top and area kept
  // in locals) against grouping every pixel by its label and add_pixel's rules in pixel order, bit
  // for bit: runs of labels of 1-20 pixels at every offset of the 8-pixel groups among unlabelled
  // ones, label images not a multiple of 8 long (the scalar tail), a label on the last pixel.
  tasc::Rng rng(20261218);
  const PointCloud c = tasc::test::organized_cloud(
      [](int u, int v) { return kTableZ - 0.001 * static_cast<double>((7 * u + 3 * v) % 50); });
  const pd::TableGeometry t(c, table_plane(c), tasc::test::grid_camera());
  for (int trial = 0; trial < 64; ++trial) {
    const std::size_t n = static_cast<std::size_t>(kW * kH - trial % 8);
    const int n_labels = 1 + static_cast<int>(rng.uniform_int(0, 6));
    // Any negative label is unlabelled (the skip tests sign bits): -1, -2 and INT_MIN in turn.
    const int unlabelled = trial % 3 == 0   ? -1
                           : trial % 3 == 1 ? -2
                                            : std::numeric_limits<int>::min();
    std::vector<int> labels(n, unlabelled);
    const int runs = static_cast<int>(rng.uniform_int(0, 300));
    for (int r = 0; r < runs; ++r) {
      const std::size_t start = static_cast<std::size_t>(rng.uniform_int(0, kW * kH - 1));
      const std::size_t len = static_cast<std::size_t>(rng.uniform_int(1, 20));
      const int drawn = static_cast<int>(rng.uniform_int(-1, n_labels - 1));
      const int label = drawn < 0 ? unlabelled : drawn;
      for (std::size_t i = start; i < std::min(n, start + len); ++i) labels[i] = label;
    }
    if (trial % 4 == 0) labels.back() = n_labels - 1;
    const pd::ClusterSet set = pd::make_clusters(labels, t, 1);
    std::vector<std::vector<std::uint32_t>> groups(static_cast<std::size_t>(n_labels));
    for (std::size_t i = 0; i < n; ++i)
      if (labels[i] >= 0)
        groups[static_cast<std::size_t>(labels[i])].push_back(static_cast<std::uint32_t>(i));
    std::size_t k = 0;
    for (const std::vector<std::uint32_t>& g : groups) {
      if (g.empty()) continue;
      ASSERT_LT(k, set.clusters.size()) << trial;
      const pd::PixelCluster& cl = set.clusters[k++];
      const double inf = std::numeric_limits<double>::infinity();
      Eigen::Vector4d box(inf, inf, -inf, -inf);
      double top = -inf, area = 0.0;
      for (std::uint32_t p : g) {
        const double u = static_cast<double>(p % kW), v = static_cast<double>(p / kW);
        box << std::min(box(0), u), std::min(box(1), v), std::max(box(2), u), std::max(box(3), v);
        top = std::max(top, t.height_m(p));
        area += t.area_m2(p);
      }
      EXPECT_EQ(cl.pixels, g) << trial;
      EXPECT_EQ(cl.box_px, box) << trial;
      EXPECT_EQ(cl.top_m, top) << trial;
      EXPECT_EQ(cl.area_m2, area) << trial;
    }
    EXPECT_EQ(k, set.clusters.size()) << trial;
    EXPECT_TRUE(set.fragments.empty()) << trial;
  }
}

TEST(GroundingStages, FloorToIntIsTheLibraryFloor) {
  // floor_to_int against static_cast<int>(std::floor(x)) on every integer and half in
  // [-3000, 3000] and their neighbours one ulp either side, signed zeros, values near +-2^31 and
  // random values of every magnitude up to 2^31.
  std::vector<double> xs = {0.0,           -0.0,          2147483647.0,   2147483646.75,
                            -2147483647.0, -2147483647.5, -2147483647.75, 1e-300,
                            -1e-300};
  for (int k = -6000; k <= 6000; ++k) {
    const double x = 0.5 * k;
    xs.insert(xs.end(), {x, std::nextafter(x, -1e9), std::nextafter(x, 1e9)});
  }
  tasc::Rng rng(20261218);
  for (int k = 0; k < 100000; ++k) {
    const double x = std::ldexp(rng.uniform(-1.0, 1.0), static_cast<int>(rng.uniform_int(-40, 31)));
    xs.push_back(x);
  }
  for (const double x : xs) EXPECT_EQ(pd::floor_to_int(x), static_cast<int>(std::floor(x))) << x;
}
