// Named-object matching (optimality against brute force, gating) and bad input.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>
#include <set>

#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/perception/box_projection.hpp"
#include "tasc/perception/grounding.hpp"
#include "tasc/synth/generate.hpp"

namespace {

tasc::GroundedObject object_at(double u, double v, double half) {
  tasc::GroundedObject g;
  g.centroid_px = Eigen::Vector2d(u, v);
  g.box_px = Eigen::Vector4d(u - half, v - half, u + half, v + half);
  return g;
}
tasc::NamedHint point_hint(const std::string& name, double u, double v) {
  tasc::NamedHint h;
  h.name = name;
  h.point_px = Eigen::Vector2d(u, v);
  return h;
}

tasc::Scene small_scene() {
  tasc::SynthOptions o;
  o.seed = 4;
  o.objects = {"box", "can"};
  o.camera.width_px = 160;
  o.camera.height_px = 120;
  o.threads = 1;
  return tasc::generate_synthetic_scene(o, "small").scene;
}

}  // namespace

TEST(Matching, OptimalWhereGreedyFails) {
  // Objects A at u = 0 and B at u = 30 (small boxes). Hint 1 at u = 14 is nearest A (14 < 16);
  // hint 2 at u = -60 can only reach A (B is 90 px away, beyond the 80 px gate). Greedy in hint
  // order gives 1 -> A and leaves 2 unmatched; the optimum matches both: 1 -> B, 2 -> A.
  const std::vector<tasc::GroundedObject> objects = {object_at(0, 0, 2), object_at(30, 0, 2)};
  const std::vector<tasc::NamedHint> hints = {point_hint("one", 14, 0), point_hint("two", -60, 0)};
  EXPECT_EQ(tasc::match_named_objects(hints, objects), (std::vector<int>{1, 0}));
}

TEST(Matching, MinimumTotalCostAgreesWithBruteForce) {
  tasc::Rng rng(11);
  tasc::MatchOptions opt;
  opt.max_point_distance_px = 1e9;  // no gating: pure assignment
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 1 + static_cast<int>(rng.uniform_int(0, 4));
    std::vector<tasc::GroundedObject> objects;
    std::vector<tasc::NamedHint> hints;
    for (int k = 0; k < n; ++k)
      objects.push_back(object_at(rng.uniform(0, 100), rng.uniform(0, 100), 1));
    for (int k = 0; k < n; ++k)
      hints.push_back(point_hint("h", rng.uniform(0, 100), rng.uniform(0, 100)));
    const std::vector<int> m = tasc::match_named_objects(hints, objects, opt);
    auto total = [&](const std::vector<int>& perm) {
      double c = 0;
      for (int h = 0; h < n; ++h)
        c += (hints[h].point_px.value() - objects[perm[h]].centroid_px).norm();
      return c;
    };
    std::vector<int> perm(n);
    std::iota(perm.begin(), perm.end(), 0);
    double best = 1e300;
    do {
      best = std::min(best, total(perm));
    } while (std::next_permutation(perm.begin(), perm.end()));
    for (int x : m) ASSERT_GE(x, 0);
    EXPECT_NEAR(total(m), best, 1e-9) << "trial " << trial;
  }
}

TEST(Matching, GatingLeavesUnfitHintsUnmatched) {
  const std::vector<tasc::GroundedObject> objects = {object_at(50, 50, 10)};
  tasc::NamedHint far = point_hint("far", 300, 300);
  tasc::NamedHint inside = point_hint("inside", 52, 45);
  tasc::NamedHint box_off;
  box_off.name = "box_off";
  box_off.box_px = Eigen::Vector4d(58, 58, 100, 100);  // IoU = 4/(441+1764-4) < 0.1
  tasc::NamedHint box_on;
  box_on.name = "box_on";
  box_on.box_px = Eigen::Vector4d(41, 41, 61, 61);
  tasc::NamedHint nothing;
  nothing.name = "nothing";
  EXPECT_EQ(tasc::match_named_objects({far}, objects), (std::vector<int>{-1}));
  EXPECT_EQ(tasc::match_named_objects({inside}, objects), (std::vector<int>{0}));
  EXPECT_EQ(tasc::match_named_objects({box_off}, objects), (std::vector<int>{-1}));
  EXPECT_EQ(tasc::match_named_objects({box_on}, objects), (std::vector<int>{0}));
  EXPECT_EQ(tasc::match_named_objects({box_off, box_on}, objects), (std::vector<int>{-1, 0}));
  EXPECT_EQ(tasc::match_named_objects({nothing}, objects), (std::vector<int>{-1}));
  EXPECT_TRUE(tasc::match_named_objects({}, objects).empty());
  EXPECT_EQ(tasc::match_named_objects({inside}, {}), (std::vector<int>{-1}));
}

TEST(BadInput, EmptyDepthIsAnInputError) {
  tasc::Scene s;
  s.id = "empty";
  EXPECT_THROW(tasc::ground_objects(s, {}), tasc::InputError);
  tasc::Scene z = small_scene();
  std::fill(z.depth.raw.begin(), z.depth.raw.end(), 0);
  EXPECT_THROW(tasc::ground_objects(z, {}), tasc::InputError);
}

TEST(BadInput, UnknownOptionsAndMissingMasks) {
  tasc::Scene s = small_scene();
  tasc::GroundingOptions o;
  o.segmentation = tasc::Segmentation::kMasks;
  o.link_radius_px = 0;
  EXPECT_THROW(tasc::ground_objects(s, o), tasc::InputError);
  o.link_radius_px = 2;
  o.merge_footprint_fraction = 1.5;
  EXPECT_THROW(tasc::ground_objects(s, o), tasc::InputError);
  o.merge_footprint_fraction = 0.9;
  for (const double bad :
       {-1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    o.canny_reference_level = bad;  // inf: thresholds x 0, every gradient an edge
    try {
      tasc::ground_objects(s, o);
      ADD_FAILURE() << "canny_reference_level " << bad << " accepted";
    } catch (const tasc::InputError& e) {
      EXPECT_EQ(e.field(), "canny_reference_level");
    }
  }
  o.canny_reference_level = 0.0;  // off: the thresholds as they are
  EXPECT_NO_THROW(tasc::ground_objects(s, o));
  o.canny_reference_level = tasc::GroundingOptions{}.canny_reference_level;
  EXPECT_NO_THROW(tasc::ground_objects(s, o));
  s.masks.clear();
  EXPECT_THROW(tasc::ground_objects(s, o), tasc::InputError);
}

TEST(BadInput, TinyAndDepthlessMasksAreSkippedWithAWarning) {
  spdlog::set_level(spdlog::level::off);
  tasc::Scene s = small_scene();
  const int W = s.camera.width_px;
  tasc::ObjectMask one{"a_one_pixel", W, s.camera.height_px,
                       std::vector<std::uint8_t>(s.depth.raw.size(), 0)};
  one.mask[static_cast<std::size_t>(60 * W + 80)] = 1;
  tasc::ObjectMask dry{"b_no_depth", W, s.camera.height_px,
                       std::vector<std::uint8_t>(s.depth.raw.size(), 0)};
  for (int v = 0; v < 10; ++v)
    for (int u = 0; u < 10; ++u) {
      dry.mask[static_cast<std::size_t>(v * W + u)] = 1;
      s.depth.raw[static_cast<std::size_t>(v * W + u)] = 0;
    }
  s.masks.push_back(one);
  s.masks.push_back(dry);
  tasc::GroundingOptions o;
  o.segmentation = tasc::Segmentation::kMasks;
  for (const tasc::ObjectAxes axes : {tasc::ObjectAxes::kPca, tasc::ObjectAxes::kObb}) {
    o.axes = axes;
    o.min_object_points = 1;  // even then the OBB needs 4 points: skipped, not thrown
    const tasc::GroundingResult r = tasc::ground_objects(s, o);
    for (const auto& g : r.objects) {
      if (axes == tasc::ObjectAxes::kObb) {
        EXPECT_NE(g.label, "a_one_pixel");
      }
      EXPECT_NE(g.label, "b_no_depth");
    }
    EXPECT_GE(r.objects.size(), 2u) << "the real objects remain";
  }
  spdlog::set_level(spdlog::level::info);
}

TEST(Overlay, WritesAPngWithTintedObjects) {
  const tasc::Scene s = small_scene();
  const tasc::GroundingResult r = tasc::ground_objects(s, {});
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "tasc_perception_overlay_test";
  std::filesystem::create_directories(dir);
  const std::filesystem::path png = dir / "overlay.png";
  tasc::write_grounding_overlay(s, r, png);
  ASSERT_TRUE(std::filesystem::exists(png));
  EXPECT_GT(std::filesystem::file_size(png), 100u);
  std::filesystem::remove_all(dir);
}

// The overlay's 3-D box corners against the pinhole projection written out by hand.
TEST(Overlay, BoxCornersAreTheProjectedCornersOfTheBox) {
  namespace pd = tasc::perception_detail;
  tasc::CameraModel cam;
  cam.width_px = 640, cam.height_px = 480;
  cam.K << 500.0, 0.0, 320.0, 0.0, 400.0, 240.0, 0.0, 0.0, 1.0;
  tasc::GroundedObject g;
  g.centre_world = Eigen::Vector3d(0.1, -0.05, 1.0);
  g.extents_m = Eigen::Vector3d(0.2, 0.1, 0.3);
  // World = camera frame: corner k at centre +- half extents along x, y, z by bits 0, 1, 2.
  const pd::BoxCorners same = pd::box_corners_px(g, tasc::Pose::Identity(), cam);
  for (int k = 0; k < 8; ++k) {
    const double x = 0.1 + ((k & 1) ? 0.1 : -0.1), y = -0.05 + ((k & 2) ? 0.05 : -0.05),
                 z = 1.0 + ((k & 4) ? 0.15 : -0.15);
    ASSERT_TRUE(same[static_cast<std::size_t>(k)].has_value()) << k;
    EXPECT_NEAR(same[static_cast<std::size_t>(k)]->x(), 500.0 * x / z + 320.0, 1e-9) << k;
    EXPECT_NEAR(same[static_cast<std::size_t>(k)]->y(), 400.0 * y / z + 240.0, 1e-9) << k;
  }
  // A camera turned +90 degrees about x and moved: world = (xc, -zc, yc) + t, so a world point
  // is at xc = xw - tx, yc = zw - tz, zc = ty - yw. The box's axes are the world's, swapped.
  tasc::Pose w_from_c = tasc::Pose::Identity();
  w_from_c.linear() << 1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0;
  w_from_c.translation() = Eigen::Vector3d(0.3, 2.0, 0.5);
  g.centre_world = Eigen::Vector3d(0.25, 1.2, 0.55);
  g.axes_world.col(0) = Eigen::Vector3d(0.0, 1.0, 0.0);
  g.axes_world.col(1) = Eigen::Vector3d(0.0, 0.0, 1.0);
  g.axes_world.col(2) = Eigen::Vector3d(1.0, 0.0, 0.0);
  const pd::BoxCorners turned = pd::box_corners_px(g, w_from_c, cam);
  for (int k = 0; k < 8; ++k) {
    const double xw = 0.25 + ((k & 4) ? 0.15 : -0.15), yw = 1.2 + ((k & 1) ? 0.1 : -0.1),
                 zw = 0.55 + ((k & 2) ? 0.05 : -0.05);
    const double xc = xw - 0.3, yc = zw - 0.5, zc = 2.0 - yw;
    ASSERT_TRUE(turned[static_cast<std::size_t>(k)].has_value()) << k;
    EXPECT_NEAR(turned[static_cast<std::size_t>(k)]->x(), 500.0 * xc / zc + 320.0, 1e-9) << k;
    EXPECT_NEAR(turned[static_cast<std::size_t>(k)]->y(), 400.0 * yc / zc + 240.0, 1e-9) << k;
  }
  // A box reaching behind the camera: its near corners are not projected, its far ones are.
  g.axes_world = Eigen::Matrix3d::Identity();
  g.centre_world = Eigen::Vector3d(0.0, 0.0, 0.05);
  g.extents_m = Eigen::Vector3d(0.1, 0.1, 0.2);
  const pd::BoxCorners behind = pd::box_corners_px(g, tasc::Pose::Identity(), cam);
  for (int k = 0; k < 8; ++k)
    EXPECT_EQ(behind[static_cast<std::size_t>(k)].has_value(), (k & 4) != 0) << k;
}

TEST(Overlay, BoxEdgesAreTheTwelveEdgesOfACube) {
  std::set<std::pair<int, int>> seen;
  std::array<int, 8> degree{};
  for (const auto& [i, j] : tasc::perception_detail::box_edges()) {
    EXPECT_LT(i, j);
    EXPECT_GE(i, 0);
    EXPECT_LT(j, 8);
    const int d = i ^ j;
    EXPECT_TRUE(d == 1 || d == 2 || d == 4) << i << " " << j;  // one bit: one axis
    seen.insert({i, j});
    ++degree[static_cast<std::size_t>(i)], ++degree[static_cast<std::size_t>(j)];
  }
  EXPECT_EQ(seen.size(), 12u);
  for (int d : degree) EXPECT_EQ(d, 3);
}

TEST(OptionNames, EveryChoiceRoundTripsAndUnknownNamesAreRefused) {
  // The stable names written to graph.json provenance and accepted by the CLI flags.
  const std::vector<std::pair<std::string, tasc::Segmentation>> seg = {
      {"masks", tasc::Segmentation::kMasks}, {"geometric", tasc::Segmentation::kGeometric}};
  for (const auto& [name, e] : seg) {
    EXPECT_EQ(tasc::to_string(e), name);
    EXPECT_EQ(tasc::segmentation_from_string(name), e);
  }
  const std::vector<std::pair<std::string, tasc::ObjectAxes>> axes = {
      {"pca", tasc::ObjectAxes::kPca}, {"obb", tasc::ObjectAxes::kObb}};
  for (const auto& [name, e] : axes) {
    EXPECT_EQ(tasc::to_string(e), name);
    EXPECT_EQ(tasc::object_axes_from_string(name), e);
  }
  const std::vector<std::pair<std::string, tasc::OutlierRemoval>> out = {
      {"grid", tasc::OutlierRemoval::kGrid},
      {"pcl", tasc::OutlierRemoval::kPcl},
      {"none", tasc::OutlierRemoval::kNone}};
  for (const auto& [name, e] : out) {
    EXPECT_EQ(tasc::to_string(e), name);
    EXPECT_EQ(tasc::outlier_removal_from_string(name), e);
  }
  const std::vector<std::pair<std::string, tasc::ObjectSplit>> split = {
      {"depth", tasc::ObjectSplit::kDepth}, {"watershed-lccp", tasc::ObjectSplit::kWatershedLccp}};
  for (const auto& [name, e] : split) {
    EXPECT_EQ(tasc::to_string(e), name);
    EXPECT_EQ(tasc::object_split_from_string(name), e);
  }
  for (const char* bad : {"magic", "", "Masks", "round", "auto"}) {
    EXPECT_FALSE(tasc::segmentation_from_string(bad).has_value()) << bad;
    EXPECT_FALSE(tasc::object_axes_from_string(bad).has_value()) << bad;
    EXPECT_FALSE(tasc::outlier_removal_from_string(bad).has_value()) << bad;
    EXPECT_FALSE(tasc::object_split_from_string(bad).has_value()) << bad;
  }
}
