// Readers: hand-made GraspNet/AnyGrasp-style files (tests/data/grasps) convert to our frame as
// worked out by hand (GraspNet approach = x becomes our z), and malformed files give an
// InputError naming the file and the line (CSV) or JSON pointer.
#include <gtest/gtest.h>

#include <string>

#include "support/test_support.hpp"
#include "tasc/core/error.hpp"
#include "tasc/grasp/grasp.hpp"

namespace tasc {
namespace {

const std::filesystem::path kData =
    std::filesystem::path(TASC_SOURCE_DIR) / "tests" / "data" / "grasps";

void expect_axes(const GraspCandidate& g, const Eigen::Vector3d& x, const Eigen::Vector3d& y,
                 const Eigen::Vector3d& z) {
  EXPECT_LT((g.world_from_grasp.linear().col(0) - x).norm(), 1e-12);
  EXPECT_LT((g.world_from_grasp.linear().col(1) - y).norm(), 1e-12);
  EXPECT_LT((g.world_from_grasp.linear().col(2) - z).norm(), 1e-12);
}

// The two rows of anygrasp_two.*, converted by hand:
// row 1: GraspNet R = I, approach x_gn = world x -> ours z = (1,0,0), y = (0,1,0), x = y cross z =
// (0,0,-1). row 2: GraspNet columns x_gn = (0,0,-1) (approach straight down), y_gn = (0,1,0), z_gn
// = (1,0,0)
//        -> ours z = (0,0,-1), y = (0,1,0), x = y cross z = (-1,0,0).
void expect_two_rows(const std::vector<GraspCandidate>& g) {
  ASSERT_EQ(g.size(), 2u);
  expect_axes(g[0], {0, 0, -1}, {0, 1, 0}, {1, 0, 0});
  expect_axes(g[1], {-1, 0, 0}, {0, 1, 0}, {0, 0, -1});
  EXPECT_EQ(g[0].world_from_grasp.translation(), Eigen::Vector3d(0.5, 0.1, 0.05));
  EXPECT_EQ(g[1].world_from_grasp.translation(), Eigen::Vector3d(0.45, -0.05, 0.12));
  EXPECT_EQ(g[0].width_m, 0.045);
  EXPECT_EQ(g[1].width_m, 0.02);
  EXPECT_EQ(g[0].score, 0.9);
  EXPECT_EQ(g[1].score, 0.4);
  EXPECT_EQ(g[0].object, "3");
  EXPECT_FALSE(g[0].flipped);
}

TEST(ReadGrasps, CsvWithHeaderConvertsGraspNetFrame) {
  const auto g = read_grasps_csv(kData / "anygrasp_two.csv");
  expect_two_rows(g);
  EXPECT_EQ(g[1].object, "-1");
}

TEST(ReadGrasps, MatchFingertipDepthMovesTheTcpAlongTheApproach) {
  GraspReadOptions options;
  options.match_fingertip_depth = true;
  const auto g = read_grasps_csv(kData / "anygrasp_two.csv", options);
  ASSERT_EQ(g.size(), 2u);
  // Row 1: approach = world +x, depth 0.03: TCP = t + (0.03 - 0.00875) x. Row 2: approach = -z,
  // depth 0.01: TCP = t - (0.01 - 0.00875) z.
  EXPECT_LT((g[0].world_from_grasp.translation() - Eigen::Vector3d(0.52125, 0.1, 0.05)).norm(),
            1e-15);
  EXPECT_LT((g[1].world_from_grasp.translation() - Eigen::Vector3d(0.45, -0.05, 0.11875)).norm(),
            1e-15);
}

TEST(ReadGrasps, HeaderlessCsvIsTheSame) {
  expect_two_rows(read_grasps_csv(kData / "anygrasp_noheader.csv"));
}

TEST(ReadGrasps, JsonGraspNetAndTascFrames) {
  const auto g = read_grasps_json(kData / "anygrasp_two.json");
  expect_two_rows(g);
  EXPECT_EQ(g[1].object, "mug");
  const auto t = read_grasps_json(kData / "tasc_frame.json");
  ASSERT_EQ(t.size(), 1u);
  expect_axes(t[0], {1, 0, 0}, {0, -1, 0}, {0, 0, -1});  // kept as given
}

TEST(ReadGrasps, ConversionMatrixMapsApproachXToZ) {
  const Eigen::Matrix3d M = graspnet_from_tasc_rotation();
  EXPECT_NEAR(M.determinant(), 1.0, 1e-15);
  EXPECT_EQ(M * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX());  // our approach = their x
  EXPECT_EQ(M * Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitY());  // closing kept
}

TEST(ReadGrasps, TransformMovesCameraFrameGraspsToWorld) {
  const auto g = read_grasps_csv(kData / "anygrasp_two.csv");
  const Pose world_from_cam =
      make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())),
                Eigen::Vector3d(1, 2, 3));
  const auto w = transform_grasps(g, world_from_cam);
  // Rotating (0.5, 0.1, 0.05) by +90 deg about z gives (-0.1, 0.5, 0.05); plus (1, 2, 3).
  EXPECT_LT((w[0].world_from_grasp.translation() - Eigen::Vector3d(0.9, 2.5, 3.05)).norm(), 1e-12);
  EXPECT_LT((w[0].world_from_grasp.linear().col(2) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
}

class MalformedCsv : public ::testing::Test {
 protected:
  test::TempDir dir;
  const std::string header =
      "score,width,height,depth,r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz,object_id\n";
  const std::string good = "0.9,0.045,0.02,0.03,1,0,0,0,1,0,0,0,1,0.5,0.1,0.05,3\n";
  // Expects an InputError whose message names the file and contains `where` and `what`.
  void expect_error(const std::string& text, const std::string& where, const std::string& what,
                    const GraspReadOptions& options = {}) {
    const auto path = dir / "bad.csv";
    test::spit(path, text);
    try {
      read_grasps_csv(path, options);
      ADD_FAILURE() << "no error for " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), path.string());
      EXPECT_NE(e.field().find(where), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }
};

TEST_F(MalformedCsv, NaN) {
  expect_error(header + good + "0.9,nan,0.02,0.03,1,0,0,0,1,0,0,0,1,0.5,0.1,0.05,3\n",
               "line 3, column 'width'", "finite");
}
TEST_F(MalformedCsv, NotARotation) {
  expect_error(header + "0.9,0.045,0.02,0.03,2,0,0,0,1,0,0,0,1,0.5,0.1,0.05,3\n", "line 2",
               "rotation");
  // A reflection (det -1) is not a rotation either.
  expect_error(header + good + "0.9,0.045,0.02,0.03,-1,0,0,0,1,0,0,0,1,0.5,0.1,0.05,3\n", "line 3",
               "rotation");
}
TEST_F(MalformedCsv, WrongColumnCount) {
  expect_error(header + "0.9,0.045,0.02,0.03,1,0,0,0,1,0,0,0,1,0.5,0.1,0.05\n", "line 2",
               "columns");
}
TEST_F(MalformedCsv, WrongColumnCountWithoutHeader) {
  expect_error(good + "0.9,0.045\n", "line 2", "columns");
}
TEST_F(MalformedCsv, NaNWithoutHeaderNamesTheFileLine) {
  expect_error(good + good + "0.9,0.045,nan,0.03,1,0,0,0,1,0,0,0,1,0.5,0.1,0.05,3\n", "line 3",
               "finite");
}
TEST_F(MalformedCsv, WrongHeader) { expect_error("score,w\n1,2\n", "line 1", "header"); }
TEST_F(MalformedCsv, NegativeWidth) {
  expect_error(header + "0.9,-0.01,0.02,0.03,1,0,0,0,1,0,0,0,1,0.5,0.1,0.05,3\n",
               "line 2, column 'width'", ">= 0");
}
TEST_F(MalformedCsv, TooWideIsAnErrorOrDropped) {
  const std::string wide = "0.9,0.09,0.02,0.03,1,0,0,0,1,0,0,0,1,0.5,0.1,0.05,3\n";
  expect_error(header + good + wide, "line 3, column 'width'", "0.08");
  GraspReadOptions drop;
  drop.drop_too_wide = true;
  test::spit(dir / "wide.csv", header + good + wide + good);
  EXPECT_EQ(read_grasps_csv(dir / "wide.csv", drop).size(), 2u);
}
TEST_F(MalformedCsv, MissingFile) { EXPECT_THROW(read_grasps_csv(dir / "none.csv"), InputError); }

TEST(MalformedJson, NamesThePointer) {
  test::TempDir dir;
  auto expect_error = [&](const std::string& text, const std::string& where) {
    const auto path = dir / "bad.json";
    test::spit(path, text);
    try {
      read_grasps_json(path);
      ADD_FAILURE() << "no error for " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.source(), path.string());
      EXPECT_NE(e.field().find(where), std::string::npos) << e.what();
    }
  };
  const std::string rot = R"("rotation": [[1,0,0],[0,1,0],[0,0,1]])";
  expect_error(R"({"grasps": [{"score": 1, "width": 0.02, "translation": [0,0,0]}]})", "/grasps/0");
  expect_error(
      R"({"grasps": [{"score": 1, "width": 0.02, "rotation": [[1,0,0],[0,1,0],[0,0,3]], "translation": [0,0,0]}]})",
      "/grasps/0/rotation");
  expect_error(
      R"({"grasps": [{"score": 1, "width": 0.2, )" + rot + R"(, "translation": [0,0,0]}]})",
      "/grasps/0/width");
  expect_error(R"({"grasps": [{"score": 1, "width": 0.02, )" + rot + R"(, "translation": [0,0]}]})",
               "/grasps/0/translation");
  expect_error(R"({"frame": "robot", "grasps": []})", "/frame");
  expect_error(R"({"grasps": 3})", "/grasps");
}

}  // namespace
}  // namespace tasc
