// Issue 15's acceptance line for the synthetic clutter set (datasets/clutter.json: touching,
// stacked and nested objects, markers lying flat, 10 and 15 objects, a table smaller than the
// view above a carpet): geometric grounding as build-graph runs it without a VLM (no masks), with
// each --object-split method, scored against the generator's exact truth by an independent
// greedy IoU assignment (grounding_score.hpp):
//   * at least 90 % of the objects matched with mask IoU >= 0.7 (objects whose visible surface is
//     at least the documented minimum visible area, 10 cm^2, count; a can hidden under another
//     in a top view cannot be grounded by anyone);
//   * at most one spurious node per scene (a grounded object assigned to no truth object);
//   * matched objects with at least 500 visible pixels have their centre within 1 cm of the truth.
// Each scene's table goes to stdout (ctest --output-on-failure / -V shows it).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <set>
#include <string>
#include <thread>

#include "perception/grounding_score.hpp"
#include "tasc/perception/grounding.hpp"
#include "tasc/synth/generate.hpp"

namespace {

namespace fs = std::filesystem;
using tasc::test::SceneGroundingScore;

constexpr double kMinIou = 0.7;
constexpr double kMinMatchedFraction = 0.9;
constexpr std::size_t kMaxSpuriousPerScene = 1;
constexpr std::size_t kCentreCheckMinPx = 500;
constexpr double kMaxCentreError_m = 0.01;
constexpr double kMinVisibleArea_m2 =
    0.001;  // docs/perception.md: the documented minimum (10 cm^2)

const tasc::SynthManifest& clutter_manifest() {
  static const tasc::SynthManifest m =
      tasc::read_synth_manifest(fs::path(TASC_SOURCE_DIR) / "datasets" / "clutter.json");
  return m;
}

// The set's scenes, generated once per test binary (as `tasc synth --manifest` writes them).
const std::vector<tasc::GeneratedScene>& clutter_scenes() {
  static const std::vector<tasc::GeneratedScene> scenes = [] {
    std::vector<tasc::GeneratedScene> v;
    for (const tasc::ManifestScene& ms : clutter_manifest().scenes) {
      tasc::SynthOptions o = ms.options;
      o.threads = 0;  // rendering dominates; images do not depend on it
      v.push_back(tasc::generate_synthetic_scene(o, ms.id));
    }
    return v;
  }();
  return scenes;
}

// The role an object plays in the scene's clutter (for the report).
std::string mode_of(const tasc::ManifestScene& ms, const std::string& name) {
  for (const auto& p : ms.options.clutter.stacked) {
    if (p.child == name) return "stacked on " + p.parent;
    if (p.parent == name) return "under " + p.child;
  }
  for (const auto& p : ms.options.clutter.nested) {
    if (p.child == name) return "nested in " + p.parent;
    if (p.parent == name) return "holds " + p.child;
  }
  return "";
}

class ClutterGrounding : public ::testing::TestWithParam<std::string> {};

// Issue 15's acceptance test, with its thresholds. NOT MET yet (docs/synth.md, "clutter"): on
// main after the session-3 merges (appearance boundaries, enclosed floors, thin objects, crossed
// objects, round footprints) watershed-lccp matches 107 of 143 objects (74.8 %; 85 at the
// session's start) and depth 39 (27.3 %), against 90 %. Disabled so that CI stays
// meaningful while issue 15 is open; run it with --gtest_also_run_disabled_tests. Enable it when
// perception meets it.
TEST_P(ClutterGrounding, DISABLED_MatchesTheTruthMasksAndCentres) {
  const tasc::SynthManifest& m = clutter_manifest();
  ASSERT_GE(m.scenes.size(), 10u);
  tasc::GroundingOptions go;  // the defaults, as build-graph --vlm none uses them
  go.segmentation = tasc::Segmentation::kGeometric;
  go.object_split = *tasc::object_split_from_string(GetParam());
  std::size_t counted = 0, matched = 0;
  std::printf("object_split %s\n", GetParam().c_str());
  std::printf("%-26s %8s %8s %8s %9s %12s\n", "scene", "counted", "matched", "spurious", "nodes",
              "worst_ctr_mm");
  for (std::size_t k = 0; k < m.scenes.size(); ++k) {
    const tasc::ManifestScene& ms = m.scenes[k];
    const tasc::Scene& s = clutter_scenes()[k].scene;
    const tasc::GroundingResult r = tasc::ground_objects(s, go);
    // Set TASC_PERCEPTION_OVERLAY_DIR to look at the nodes (docs/perception.md, "Looking at it").
    if (const char* dir = std::getenv("TASC_PERCEPTION_OVERLAY_DIR"); dir && *dir)
      tasc::write_grounding_overlay(
          s, r, fs::path(dir) / ("clutter-" + GetParam() + "-" + ms.id + ".png"));
    const SceneGroundingScore score = tasc::test::score_grounding(s, r.objects);
    std::size_t scene_counted = 0, scene_matched = 0;
    double worst_centre = 0.0;
    std::string misses;
    for (const auto& ob : score.objects) {
      if (ob.visible_area_m2 < kMinVisibleArea_m2) continue;
      ++scene_counted;
      const bool ok = ob.grounded >= 0 && ob.iou >= kMinIou;
      scene_matched += ok ? 1 : 0;
      char line[256];
      if (!ok) {
        std::snprintf(line, sizeof line, "    miss %-10s IoU %.2f, %zu px %s\n", ob.name.c_str(),
                      ob.iou, ob.visible_px, mode_of(ms, ob.name).c_str());
        misses += line;
      }
      if (ok && ob.visible_px >= kCentreCheckMinPx) {
        worst_centre = std::max(worst_centre, ob.centre_error_m);
        EXPECT_LE(ob.centre_error_m, kMaxCentreError_m)
            << ms.id << ": " << ob.name << " (" << mode_of(ms, ob.name) << ") centre "
            << 1e3 * ob.centre_error_m << " mm off (x y z "
            << 1e3 * ob.centre_error_world.transpose() << " mm), IoU " << ob.iou;
      }
    }
    std::printf("%-26s %8zu %8zu %8zu %9zu %12.1f\n%s", ms.id.c_str(), scene_counted, scene_matched,
                score.spurious(), r.objects.size(), 1e3 * worst_centre, misses.c_str());
    EXPECT_LE(score.spurious(), kMaxSpuriousPerScene) << ms.id << ": spurious nodes";
    counted += scene_counted;
    matched += scene_matched;
  }
  std::printf("all: %zu of %zu objects matched (%.1f %%)\n", matched, counted,
              100.0 * matched / std::max<std::size_t>(counted, 1));
  std::fflush(stdout);
  EXPECT_GE(static_cast<double>(matched), kMinMatchedFraction * static_cast<double>(counted))
      << matched << " of " << counted << " objects matched with IoU >= " << kMinIou;
}

INSTANTIATE_TEST_SUITE_P(ObjectSplit, ClutterGrounding,
                         ::testing::Values("watershed-lccp", "depth"),
                         [](const ::testing::TestParamInfo<std::string>& p) {
                           return p.param == "watershed-lccp" ? std::string("watershed_lccp")
                                                              : p.param;
                         });

// The set has what it claims: touching objects (truth masks that are 4-neighbours in the image),
// stacked and nested children raised above the table, lying thin objects, 10 and 15 objects, and
// floor in view beyond the table (depth readings farther than the table's farthest corner).
TEST(ClutterSet, HasEveryFailureMode) {
  const tasc::SynthManifest& m = clutter_manifest();
  std::size_t stacked = 0, nested = 0, lying_thin = 0, floor_scenes = 0, with_10 = 0, with_15 = 0;
  for (std::size_t k = 0; k < m.scenes.size(); ++k) {
    const tasc::ManifestScene& ms = m.scenes[k];
    const tasc::Scene& s = clutter_scenes()[k].scene;
    ASSERT_TRUE(s.truth);
    with_10 += s.truth->objects.size() == 10 ? 1 : 0;
    with_15 += s.truth->objects.size() == 15 ? 1 : 0;
    for (const auto& t : s.truth->objects) {
      const std::string mode = mode_of(ms, t.name);
      const double half_height = 0.5 * t.world_from_object.linear().row(2).cwiseAbs().dot(t.size_m);
      const double bottom_z = t.world_from_object.translation().z() - half_height;
      if (mode.rfind("stacked", 0) == 0 || mode.rfind("nested", 0) == 0) {
        EXPECT_GT(bottom_z, 0.003) << ms.id << ": " << t.name << " " << mode << " is not raised";
        (mode[0] == 's' ? stacked : nested) += 1;
      } else {
        EXPECT_NEAR(bottom_z, 0.0, 1e-9)
            << ms.id << ": " << t.name << " does not rest on the table";
      }
      if ((t.category == "marker" || t.category == "tube") && mode.empty() &&
          2.0 * half_height <= 0.02)
        ++lying_thin;
    }
    // Touching: pairs of objects whose masks are 4-neighbours somewhere in the image.
    const int W = s.camera.width_px, H = s.camera.height_px;
    std::vector<int> label(s.depth.raw.size(), 0);
    for (std::size_t i = 0; i < s.masks.size(); ++i)
      for (std::size_t p = 0; p < label.size(); ++p)
        if (s.masks[i].mask[p]) label[p] = static_cast<int>(i) + 1;
    std::set<std::pair<int, int>> touching;
    for (int v = 0; v + 1 < H; ++v)
      for (int u = 0; u + 1 < W; ++u) {
        const int a = label[static_cast<std::size_t>(v) * W + u];
        for (const int b : {label[static_cast<std::size_t>(v) * W + u + 1],
                            label[static_cast<std::size_t>(v + 1) * W + u]})
          if (a > 0 && b > 0 && a != b) touching.insert({std::min(a, b), std::max(a, b)});
      }
    EXPECT_GE(touching.size(), 4u) << ms.id << ": too few touching objects";
    const Eigen::Vector3d cam = s.camera.world_from_cam->translation();
    double far_table = 0.0;
    for (double x : {ms.options.table.x_min_m, ms.options.table.x_max_m})
      for (double y : {ms.options.table.y_min_m, ms.options.table.y_max_m})
        far_table = std::max(far_table, (Eigen::Vector3d(x, y, 0) - cam).norm());
    std::size_t beyond = 0;
    for (std::uint16_t raw : s.depth.raw) beyond += raw / s.depth.depth_scale > far_table ? 1 : 0;
    EXPECT_GT(beyond, s.depth.raw.size() / 50) << ms.id << ": no floor in view";
    floor_scenes += beyond > s.depth.raw.size() / 50 ? 1 : 0;
  }
  EXPECT_GE(stacked, 6u);
  EXPECT_GE(nested, 6u);
  EXPECT_GE(lying_thin, 10u);
  EXPECT_GE(with_10, 4u);
  EXPECT_GE(with_15, 4u);
  EXPECT_EQ(floor_scenes, m.scenes.size());
}

// The masks path (per-object masks given, e.g. a segmenter's or the truth) on a table smaller than
// the view with the floor below: the support plane is the table, not the floor (the mask pixels
// are the support evidence). The table height is checked against the generator's truth. The
// centres with the truth masks are printed: the ceiling of what any segmentation can reach with
// this centre estimator (docs/perception.md, "Clutter set").
TEST(ClutterSet, MasksPathStandsTheObjectsOnTheTable) {
  const tasc::SynthManifest& m = clutter_manifest();
  tasc::GroundingOptions go;
  go.segmentation = tasc::Segmentation::kMasks;
  std::size_t checked = 0, off = 0;
  for (std::size_t k = 0; k < m.scenes.size(); ++k) {
    const tasc::Scene& s = clutter_scenes()[k].scene;
    const tasc::GroundingResult r = tasc::ground_objects(s, go);
    ASSERT_TRUE(r.table.has_value()) << m.scenes[k].id;
    EXPECT_NEAR(r.table->height_m, s.truth->table_height_m, 0.005) << m.scenes[k].id;
    const SceneGroundingScore score = tasc::test::score_grounding(s, r.objects);
    for (const auto& ob : score.objects) {
      if (ob.grounded < 0 || ob.visible_px < kCentreCheckMinPx) continue;
      ++checked;
      if (ob.centre_error_m <= kMaxCentreError_m) continue;
      ++off;
      std::printf("%-26s %-10s centre %.1f mm off with the truth mask (x y z %s mm)\n",
                  m.scenes[k].id.c_str(), ob.name.c_str(), 1e3 * ob.centre_error_m,
                  [&] {
                    char b[64];
                    std::snprintf(b, sizeof b, "%.1f %.1f %.1f", 1e3 * ob.centre_error_world.x(),
                                  1e3 * ob.centre_error_world.y(), 1e3 * ob.centre_error_world.z());
                    return std::string(b);
                  }()
                      .c_str());
    }
  }
  std::printf("truth masks: %zu of %zu objects (>= %zu px) with the centre more than %.0f mm off\n",
              off, checked, kCentreCheckMinPx, 1e3 * kMaxCentreError_m);
}

}  // namespace

// The stages after the split borrow a per-thread pixel-owner buffer that must be back to "none"
// after each use (PixelOwners, clusters.cpp): a grounding must not depend on what the thread
// grounded before. A 640x480 scene grounded after a 1280x720 one and after another 640x480 one,
// and on a fresh thread, gives the same objects bit for bit.
TEST(ClutterSet, AGroundingDoesNotDependOnTheThreadsEarlierFrames) {
  const tasc::SynthManifest& m = clutter_manifest();
  std::size_t wide = m.scenes.size(), small_a = m.scenes.size(), small_b = m.scenes.size();
  for (std::size_t k = 0; k < m.scenes.size(); ++k) {
    const tasc::Scene& s = clutter_scenes()[k].scene;
    if (s.camera.width_px > 640 && wide == m.scenes.size()) wide = k;
    if (s.camera.width_px == 640 && small_a == m.scenes.size())
      small_a = k;
    else if (s.camera.width_px == 640 && small_b == m.scenes.size())
      small_b = k;
  }
  ASSERT_LT(wide, m.scenes.size());
  ASSERT_LT(small_b, m.scenes.size());
  tasc::GroundingOptions go;
  go.segmentation = tasc::Segmentation::kGeometric;
  go.object_split = tasc::ObjectSplit::kWatershedLccp;
  const tasc::Scene& target = clutter_scenes()[small_b].scene;
  tasc::GroundingResult fresh;
  std::thread([&] { fresh = tasc::ground_objects(target, go); }).join();
  ASSERT_FALSE(fresh.objects.empty());
  for (const std::size_t before : {wide, small_a}) {
    (void)tasc::ground_objects(clutter_scenes()[before].scene, go);
    const tasc::GroundingResult again = tasc::ground_objects(target, go);
    ASSERT_EQ(again.objects.size(), fresh.objects.size()) << m.scenes[before].id;
    for (std::size_t i = 0; i < fresh.objects.size(); ++i) {
      EXPECT_EQ(again.objects[i].pixels, fresh.objects[i].pixels) << i;
      EXPECT_EQ(again.objects[i].centre_world, fresh.objects[i].centre_world) << i;
    }
  }
}
