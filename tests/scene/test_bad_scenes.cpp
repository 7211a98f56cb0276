// One test per kind of malformed scene folder: load_scene must throw InputError naming the file
// and the field (cases in bad_scene_cases.hpp; the CLI side is in tests/cli/test_cli_check.cpp).
#include <gtest/gtest.h>

#include "scene/bad_scene_cases.hpp"
#include "scene/scene_fixture.hpp"
#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/scene/scene_io.hpp"

namespace fs = std::filesystem;

TEST(BadScenes, CommittedValidFixtureIsTheInMemoryFixture) {
  // Guards the base of every bad case: if make_valid_scene() changes, the committed copy must be
  // regenerated, else the bad cases would test something else.
  const tasc::Scene s = tasc::load_scene(tasc::test::bad_scene_data() / "valid");
  EXPECT_TRUE(tasc::scenes_equal(s, tasc::test::make_valid_scene()));
}

class BadScene : public ::testing::TestWithParam<tasc::test::BadSceneCase> {};

TEST_P(BadScene, LoadThrowsInputErrorNamingFileAndField) {
  const tasc::test::BadSceneCase& c = GetParam();
  tasc::test::TempDir tmp;
  const fs::path folder = tmp / "scene";
  fs::copy(tasc::test::bad_scene_data() / "valid", folder, fs::copy_options::recursive);
  ASSERT_NO_THROW(tasc::load_scene(folder));  // valid before the mutation
  c.mutate(folder);
  try {
    tasc::load_scene(folder);
    FAIL() << c.name << ": expected InputError";
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.source(), c.file.empty() ? folder.string() : (folder / c.file).string())
        << e.what();
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_FALSE(e.problem().empty());
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, BadScene, ::testing::ValuesIn(tasc::test::bad_scene_cases()),
                         [](const ::testing::TestParamInfo<tasc::test::BadSceneCase>& i) {
                           return i.param.name;
                         });

// Foreign camera formats: BOP scene_camera.json and a plain intrinsics file.
TEST(CameraReaders, BopSceneCameraConvertsUnits) {
  tasc::test::TempDir tmp;
  // cam_R_w2c = rotation of 90 deg about z; t_w2c = (100, 0, 500) mm; depth_scale 0.1 mm/unit.
  tasc::test::spit(tmp / "scene_camera.json",
                   R"({"3": {"cam_K": [1, 0, 0, 0, 1, 0, 0, 0, 1], "depth_scale": 1.0},
                       "1": {"cam_K": [600.0, 0.0, 320.0, 0.0, 601.0, 240.0, 0.0, 0.0, 1.0],
                             "depth_scale": 0.1,
                             "cam_R_w2c": [0, -1, 0, 1, 0, 0, 0, 0, 1],
                             "cam_t_w2c": [100, 0, 500]}})");
  const tasc::CameraModel c = tasc::read_bop_camera(tmp / "scene_camera.json", 640, 480);
  EXPECT_EQ(c.K(0, 0), 600.0);
  EXPECT_EQ(c.K(1, 1), 601.0);
  EXPECT_EQ(c.K(0, 2), 320.0);
  EXPECT_DOUBLE_EQ(c.depth_scale, 10000.0);  // 0.1 mm per unit = 10000 units per metre
  ASSERT_TRUE(c.world_from_cam.has_value());
  // The camera centre in world: -R^T t = -[[0,1,0],[-1,0,0],[0,0,1]] (0.1, 0, 0.5) = (0, 0.1,
  // -0.5).
  EXPECT_LT((c.world_from_cam->translation() - Eigen::Vector3d(0.0, 0.1, -0.5)).norm(), 1e-12);
  // A world point 1 m along the camera's z axis: R^T (0,0,1) + centre.
  const Eigen::Vector3d p = *c.world_from_cam * Eigen::Vector3d(0, 0, 1);
  EXPECT_LT((p - Eigen::Vector3d(0.0, 0.1, 0.5)).norm(), 1e-12);
  // Asking for an absent image id names it.
  try {
    tasc::read_bop_camera(tmp / "scene_camera.json", 640, 480, "7");
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.field(), "/7");
  }
}

TEST(CameraReaders, PlainIntrinsicsBothSpellings) {
  tasc::test::TempDir tmp;
  tasc::test::spit(tmp / "a.json",
                   R"({"fx": 500, "fy": 501, "cx": 319.5, "cy": 239.5, "width": 640, "height": 480,
                                       "depth_unit_m": 0.00025})");
  const tasc::CameraModel a = tasc::read_plain_intrinsics(tmp / "a.json");
  EXPECT_EQ(a.K(0, 2), 319.5);
  EXPECT_EQ(a.K(1, 2), 239.5);
  EXPECT_DOUBLE_EQ(a.depth_scale, 4000.0);
  tasc::test::spit(tmp / "b.json", R"({"fx": 500, "fy": 501, "x_offset": 319.5, "y_offset": 239.5,
                                       "img_width": 640, "img_height": 480})");
  const tasc::CameraModel b = tasc::read_plain_intrinsics(tmp / "b.json");
  EXPECT_TRUE(a.K == b.K);
  EXPECT_EQ(b.depth_scale, 1000.0);
  tasc::test::spit(tmp / "c.json",
                   R"({"fx": 500, "fy": 501, "cx": 319.5, "x_offset": 319.5, "cy": 1,
                                       "width": 640, "height": 480})");
  try {
    tasc::read_plain_intrinsics(tmp / "c.json");
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.field(), "/x_offset");
  }
  tasc::test::spit(tmp / "d.json",
                   R"({"fx": 0, "fy": 501, "cx": 319.5, "cy": 1, "width": 640, "height": 480})");
  EXPECT_THROW(tasc::read_plain_intrinsics(tmp / "d.json"), tasc::InputError);
}

TEST(CameraReaders, CaptureWithMismatchedIntrinsicsNamesTheImage) {
  tasc::test::TempDir tmp;
  const fs::path v = tasc::test::bad_scene_data() / "valid";
  tasc::test::spit(tmp / "k.json",
                   R"({"fx": 30, "fy": 31, "cx": 15, "cy": 11, "width": 64, "height": 24})");
  try {
    tasc::load_capture(v / "rgb.png", v / "depth.png", tmp / "k.json");
    FAIL();
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.source(), (v / "rgb.png").string());
    EXPECT_EQ(e.field(), "image size");
  }
}

TEST(BadScenes, EveryTruncationOfTheDepthPngIsAnInputError) {
  // Cutting the file at any byte must give InputError on depth.png (never a crash, never a
  // silently half-decoded image).
  tasc::test::TempDir tmp;
  const fs::path folder = tmp / "scene";
  fs::copy(tasc::test::bad_scene_data() / "valid", folder, fs::copy_options::recursive);
  const std::string full = tasc::test::slurp(folder / "depth.png");
  ASSERT_GT(full.size(), 100u);
  for (std::size_t n = 0; n < full.size(); ++n) {
    tasc::test::spit(folder / "depth.png", full.substr(0, n));
    try {
      tasc::load_scene(folder);
      ADD_FAILURE() << "truncated to " << n << " bytes but loaded";
    } catch (const tasc::InputError& e) {
      EXPECT_EQ(e.source(), (folder / "depth.png").string()) << n;
    }
  }
  tasc::test::spit(folder / "depth.png", full);
  EXPECT_NO_THROW(tasc::load_scene(folder));
}
