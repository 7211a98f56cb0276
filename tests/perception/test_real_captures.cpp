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
  tasc::GroundingOptions o;
  if (const char* e = std::getenv("XC")) o.colour_distance = std::atof(e);
  if (const char* e = std::getenv("XN")) o.normal_angle_deg = std::atof(e);
  if (const char* e = std::getenv("XJ")) o.depth_jump_ratio = std::atof(e);
  if (const char* e = std::getenv("XM")) o.min_cluster_px = std::atoi(e);
  const tasc::GroundingResult r = tasc::ground_objects(scene, o);
  ASSERT_TRUE(r.table.has_value());
  EXPECT_TRUE(r.world_from_table);
  if (const char* out = std::getenv("TASC_PERCEPTION_OVERLAY_DIR"))
    tasc::write_grounding_overlay(scene, r, fs::path(out) / ("perception-" + name + ".png"));
  for (const auto& g : r.objects)
    std::printf("%s px=%zu centre=(%.3f %.3f %.3f) ext=(%.3f %.3f %.3f) box=(%g %g %g %g)\n", g.label.c_str(),
                g.pixels.size(), g.centre_world.x(), g.centre_world.y(), g.centre_world.z(), g.extents_m.x(),
                g.extents_m.y(), g.extents_m.z(), g.box_px(0), g.box_px(1), g.box_px(2), g.box_px(3));
  EXPECT_EQ(r.objects.size(), expected_objects);
}

}  // namespace

TEST(RealCaptures, TableAHasTenObjects) { check_capture("table_a", 10); }
TEST(RealCaptures, TableBHasFourObjects) { check_capture("table_b", 4); }
