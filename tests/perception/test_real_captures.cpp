// Geometric grounding on the two real RealSense frames in ../shared/real-captures (README: 10 and
// 4 objects on a table, no camera pose). Skipped when the folder is absent.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "tasc/perception/grounding.hpp"
#include "tasc/scene/scene_io.hpp"

namespace fs = std::filesystem;

namespace {

fs::path captures_dir() {
  if (const char* env = std::getenv("TASC_REAL_CAPTURES")) return env;
  return fs::path(TASC_SOURCE_DIR) / ".." / "shared" / "real-captures";
}

void check_capture(const std::string& name, std::size_t expected_objects) {
  const fs::path dir = captures_dir();
  if (!fs::exists(dir / (name + "-color.png"))) GTEST_SKIP() << "no real captures at " << dir;
  const tasc::Scene scene = tasc::load_capture(dir / (name + "-color.png"), dir / (name + "-depth.png"),
                                               dir / "camera_params.json");
  tasc::GroundingOptions options;
  if (const char* f = std::getenv("TASC_PERCEPTION_OUTLIERS")) options.outlier_removal = f;
  const tasc::GroundingResult r = tasc::ground_objects(scene, options);
  ASSERT_TRUE(r.table.has_value());
  EXPECT_TRUE(r.world_from_table);
  // Set TASC_PERCEPTION_OVERLAY_DIR to look at the clusters (docs/perception.md).
  if (const char* out = std::getenv("TASC_PERCEPTION_OVERLAY_DIR"))
    tasc::write_grounding_overlay(scene, r, fs::path(out) / ("perception-" + name + ".png"));
  for (const auto& g : r.objects)
    std::printf("%s px=%zu centre=(%.3f %.3f %.3f) ext=(%.3f %.3f %.3f) box=(%g %g %g %g)\n", g.label.c_str(),
                g.pixels.size(), g.centre_world.x(), g.centre_world.y(), g.centre_world.z(), g.extents_m.x(),
                g.extents_m.y(), g.extents_m.z(), g.box_px(0), g.box_px(1), g.box_px(2), g.box_px(3));
  EXPECT_EQ(r.objects.size(), expected_objects);
  // Plausible objects: resting on the estimated table (world z up, table at z = 0), sized like
  // the YCB-style objects of the README (1.5 cm .. 30 cm).
  EXPECT_NEAR(r.table->height_m, 0.0, 1e-9);
  for (const auto& g : r.objects) {
    EXPECT_GT(g.centre_world.z(), 0.0) << g.label;
    EXPECT_GT(g.extents_m.maxCoeff(), 0.015) << g.label;
    EXPECT_LT(g.extents_m.maxCoeff(), 0.30) << g.label;
  }
}

}  // namespace

TEST(RealCaptures, TableAHasTenObjects) { check_capture("table_a", 10); }
TEST(RealCaptures, TableBHasFourObjects) { check_capture("table_b", 4); }
