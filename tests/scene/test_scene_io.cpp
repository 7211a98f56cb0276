// Scene folder write/load: round trip, atomic output, and one test per kind of malformed input.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "scene/scene_fixture.hpp"
#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/scene/scene_io.hpp"

namespace fs = std::filesystem;
using tasc::InputError;
using tasc::Scene;
using tasc::test::TempDir;

namespace {

// Field-by-field comparison written independently of tasc::scenes_equal.
void expect_same(const Scene& a, const Scene& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.camera.width_px, b.camera.width_px);
  EXPECT_EQ(a.camera.height_px, b.camera.height_px);
  EXPECT_TRUE(a.camera.K == b.camera.K);
  EXPECT_EQ(a.camera.depth_scale, b.camera.depth_scale);
  ASSERT_EQ(a.camera.world_from_cam.has_value(), b.camera.world_from_cam.has_value());
  if (a.camera.world_from_cam) {
    EXPECT_TRUE(a.camera.world_from_cam->matrix() == b.camera.world_from_cam->matrix());
  }
  EXPECT_EQ(a.rgb.rgb, b.rgb.rgb);
  EXPECT_EQ(a.depth.raw, b.depth.raw);
  EXPECT_EQ(a.depth.depth_scale, b.depth.depth_scale);
  ASSERT_EQ(a.masks.size(), b.masks.size());
  for (std::size_t i = 0; i < a.masks.size(); ++i) {
    EXPECT_EQ(a.masks[i].object, b.masks[i].object);
    EXPECT_EQ(a.masks[i].mask, b.masks[i].mask);
  }
  EXPECT_EQ(a.generator, b.generator);
  ASSERT_EQ(a.truth.has_value(), b.truth.has_value());
  if (!a.truth) return;
  EXPECT_EQ(a.truth->table_height_m, b.truth->table_height_m);
  EXPECT_EQ(a.truth->task, b.truth->task);
  EXPECT_EQ(a.truth->required, b.truth->required);
  ASSERT_EQ(a.truth->objects.size(), b.truth->objects.size());
  for (std::size_t i = 0; i < a.truth->objects.size(); ++i) {
    const auto &x = a.truth->objects[i], &y = b.truth->objects[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.category, y.category);
    EXPECT_TRUE(x.world_from_object.matrix() == y.world_from_object.matrix()) << x.name;
    EXPECT_TRUE(x.size_m == y.size_m);
    EXPECT_EQ(x.shape_params, y.shape_params);
    EXPECT_EQ(x.role, y.role);
    EXPECT_EQ(x.label_id, y.label_id);
  }
  ASSERT_EQ(a.truth->relations.size(), b.truth->relations.size());
  for (std::size_t i = 0; i < a.truth->relations.size(); ++i) {
    const auto &x = a.truth->relations[i], &y = b.truth->relations[i];
    EXPECT_EQ(x.actor, y.actor);
    EXPECT_EQ(x.action, y.action);
    EXPECT_EQ(x.target, y.target);
    ASSERT_EQ(x.constraints.size(), y.constraints.size());
    for (std::size_t k = 0; k < x.constraints.size(); ++k) {
      EXPECT_EQ(x.constraints[k].actor_axis, y.constraints[k].actor_axis);
      EXPECT_EQ(x.constraints[k].target_axis, y.constraints[k].target_axis);
      EXPECT_EQ(x.constraints[k].sign, y.constraints[k].sign);
    }
  }
}

}  // namespace

TEST(SceneIo, WriteThenLoadReproducesTheScene) {
  TempDir tmp;
  const Scene s = tasc::test::make_valid_scene();
  tasc::write_scene(s, tmp / "s1");
  const Scene back = tasc::load_scene(tmp / "s1");
  expect_same(s, back);
  EXPECT_TRUE(tasc::scenes_equal(s, back));
  EXPECT_EQ(back.folder, tmp / "s1");
  // The folder holds exactly the documented files, and no temporary sibling is left behind.
  EXPECT_TRUE(fs::exists(tmp / "s1" / "masks" / "mug.png"));
  EXPECT_TRUE(fs::exists(tmp / "s1" / "masks" / "plate.png"));
  int entries = 0;
  for (const auto& e : fs::directory_iterator(tmp.path()))
    entries += e.path().filename() == "s1" ? 1 : 100;
  EXPECT_EQ(entries, 1);
}

// load_scene_description reads scene.json alone: everything but the images and masks, as
// load_scene gives it, and it does not open the images (they may be missing).
TEST(SceneIo, DescriptionIsTheSceneWithoutImagesOrMasks) {
  TempDir tmp;
  const Scene s = tasc::test::make_valid_scene();
  tasc::write_scene(s, tmp / "s1");
  Scene expected = tasc::load_scene(tmp / "s1");
  EXPECT_TRUE(tasc::scene_has_images(expected));
  expected.rgb = {};
  expected.depth = {};
  expected.masks.clear();
  fs::remove(tmp / "s1" / "rgb.png");
  fs::remove_all(tmp / "s1" / "masks");
  const Scene d = tasc::load_scene_description(tmp / "s1");
  EXPECT_FALSE(tasc::scene_has_images(d));
  expect_same(expected, d);
  EXPECT_EQ(d.folder, tmp / "s1");
  EXPECT_THROW(tasc::load_scene(tmp / "s1"), tasc::InputError);
}

TEST(SceneIo, RgbIsStoredAsRgbOnDisk) {
  // Independent reader (OpenCV, BGR in memory): pixel (u=5, v=3) has R = 40, G = 30, B = 15.
  TempDir tmp;
  tasc::write_scene(tasc::test::make_valid_scene(), tmp / "s");
  const cv::Mat bgr = cv::imread((tmp / "s" / "rgb.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(bgr.type(), CV_8UC3);
  const cv::Vec3b px = bgr.at<cv::Vec3b>(3, 5);
  EXPECT_EQ(px[2], 40);
  EXPECT_EQ(px[1], 30);
  EXPECT_EQ(px[0], 15);
  const cv::Mat d = cv::imread((tmp / "s" / "depth.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(d.type(), CV_16UC1);
  EXPECT_EQ(d.at<std::uint16_t>(3, 5), 800 + 35 + 9);
}

TEST(SceneIo, LabelsImageRoundTrip) {
  TempDir tmp;
  const Scene s = tasc::test::make_valid_scene();
  tasc::WriteSceneOptions opt;
  opt.write_labels = true;
  tasc::write_scene(s, tmp / "s", opt);
  EXPECT_TRUE(fs::exists(tmp / "s" / "labels.png"));
  EXPECT_FALSE(fs::exists(tmp / "s" / "masks"));
  expect_same(s, tasc::load_scene(tmp / "s"));
}

TEST(SceneIo, SceneWithoutTruthOrPoseRoundTrips) {
  TempDir tmp;
  Scene s = tasc::test::make_valid_scene();
  s.truth.reset();
  s.masks.clear();
  s.generator.clear();
  s.camera.world_from_cam.reset();
  tasc::write_scene(s, tmp / "s");
  expect_same(s, tasc::load_scene(tmp / "s"));
}

TEST(SceneIo, RefusesToOverwriteUnlessAsked) {
  TempDir tmp;
  Scene s = tasc::test::make_valid_scene();
  tasc::write_scene(s, tmp / "s");
  s.generator["seed"] = "8";
  EXPECT_THROW(tasc::write_scene(s, tmp / "s"), tasc::OutputError);
  EXPECT_EQ(tasc::load_scene(tmp / "s").generator.at("seed"), "7");  // untouched
  tasc::WriteSceneOptions opt;
  opt.overwrite = true;
  tasc::write_scene(s, tmp / "s", opt);
  EXPECT_EQ(tasc::load_scene(tmp / "s").generator.at("seed"), "8");
  // An existing empty folder is fine without overwrite.
  fs::create_directories(tmp / "empty");
  tasc::write_scene(s, tmp / "empty");
  EXPECT_TRUE(fs::exists(tmp / "empty" / "scene.json"));
}

TEST(SceneIo, InconsistentSceneIsRefusedAndNothingIsWritten) {
  TempDir tmp;
  Scene s = tasc::test::make_valid_scene();
  s.depth.raw.pop_back();
  EXPECT_THROW(tasc::write_scene(s, tmp / "s"), InputError);
  EXPECT_FALSE(fs::exists(tmp / "s"));
  // Overlapping masks cannot become one labels.png; the failure happens before anything is written.
  Scene o = tasc::test::make_valid_scene();
  o.masks[1].mask = o.masks[0].mask;
  tasc::WriteSceneOptions opt;
  opt.write_labels = true;
  EXPECT_THROW(tasc::write_scene(o, tmp / "o", opt), InputError);
  EXPECT_FALSE(fs::exists(tmp / "o"));
  EXPECT_TRUE(fs::is_empty(tmp.path()));
}

TEST(SceneIo, DocumentedExampleSceneJsonLoads) {
  // The example in docs/formats.md must stay a valid scene.json.
  const std::string doc = tasc::test::slurp(fs::path(TASC_SOURCE_DIR) / "docs" / "formats.md");
  const std::size_t section = doc.find("### scene.json");
  ASSERT_NE(section, std::string::npos);
  const std::size_t begin = doc.find("```json\n", section);
  ASSERT_NE(begin, std::string::npos);
  const std::size_t end = doc.find("```", begin + 8);
  const std::string json = doc.substr(begin + 8, end - begin - 8);
  TempDir tmp;
  const fs::path f = tmp / "example";
  tasc::test::spit(f / "scene.json", json);
  ASSERT_TRUE(
      cv::imwrite((f / "rgb.png").string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(10, 20, 30))));
  ASSERT_TRUE(
      cv::imwrite((f / "depth.png").string(), cv::Mat(480, 640, CV_16UC1, cv::Scalar(1000))));
  cv::Mat labels(480, 640, CV_16UC1, cv::Scalar(0));
  labels(cv::Rect(100, 100, 20, 10)) = 1;
  labels(cv::Rect(300, 200, 40, 40)) = 2;
  ASSERT_TRUE(cv::imwrite((f / "labels.png").string(), labels));
  const Scene s = tasc::load_scene(f);
  EXPECT_EQ(s.id, "banana-plate-0007");
  ASSERT_TRUE(s.truth.has_value());
  EXPECT_EQ(s.truth->objects.size(), 2u);
  ASSERT_EQ(s.masks.size(), 2u);
  EXPECT_EQ(s.masks[0].object, "banana");
  std::size_t banana_px = 0;
  for (std::uint8_t m : s.masks[0].mask) banana_px += m;
  EXPECT_EQ(banana_px, 20u * 10u);
  EXPECT_EQ(s.truth->required, (std::vector<std::size_t>{0}));
}

TEST(SceneIo, OutputIsByteIdenticalAcrossRuns) {
  TempDir tmp;
  const Scene s = tasc::test::make_valid_scene();
  tasc::write_scene(s, tmp / "a");
  tasc::write_scene(s, tmp / "b");
  for (const char* f : {"scene.json", "rgb.png", "depth.png", "masks/mug.png", "masks/plate.png"}) {
    EXPECT_EQ(tasc::test::slurp(tmp / "a" / f), tasc::test::slurp(tmp / "b" / f)) << f;
  }
}
