#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>

#include "tasc/graph/axis_overlay.hpp"

namespace {
struct Blob {
  double u = 0, v = 0;
  int n = 0;
};
// Mean pixel of strongly red / green / blue pixels (the axis colours) inside a panel.
Blob colour_blob(const cv::Mat& img, int u0, int u1, int channel) {
  Blob b;
  for (int v = 0; v < img.rows; ++v)
    for (int u = u0; u < u1; ++u) {
      const cv::Vec3b p = img.at<cv::Vec3b>(v, u);  // BGR
      const int c = p[2 - channel];                 // channel 0 = red
      const int others = p[0] + p[1] + p[2] - c;
      if (c > 150 && others < 2 * 120) {
        b.u += u;
        b.v += v;
        ++b.n;
      }
    }
  if (b.n) {
    b.u /= b.n;
    b.v /= b.n;
  }
  return b;
}
}  // namespace

TEST(AxisOverlay, ArrowsPointWhereTheAxesPoint) {
  tasc::OverlayObject a, t;
  a.name = "marker";
  a.centre_world = Eigen::Vector3d(0.4, 0.0, 0.02);
  a.extents_m = Eigen::Vector3d(0.14, 0.02, 0.02);
  t.name = "mug";
  t.centre_world = Eigen::Vector3d(0.55, 0.1, 0.05);
  t.axes_world = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.extents_m = Eigen::Vector3d(0.08, 0.08, 0.1);
  a.points_world = Eigen::Matrix3Xd::Random(3, 500) * 0.01;
  a.points_world.colwise() += a.centre_world;
  const std::string png = tasc::render_axis_overlay_png(a, t);
  const cv::Mat img =
      cv::imdecode(cv::Mat(1, static_cast<int>(png.size()), CV_8UC1, const_cast<char*>(png.data())),
                   cv::IMREAD_COLOR);
  ASSERT_EQ(img.cols, 960);
  ASSERT_EQ(img.rows, 480);
  // Top panel: red (axis 0 = +x for the marker, +y for the mug) lies to the right of / above the
  // blue dots (axis 2 points at the viewer, so its arrow collapses onto the centre).
  const Blob red_top = colour_blob(img, 0, 480, 0), blue_top = colour_blob(img, 0, 480, 2);
  const Blob green_top = colour_blob(img, 0, 480, 1);
  ASSERT_GT(red_top.n, 50);
  ASSERT_GT(green_top.n, 50);
  EXPECT_LT(green_top.v, blue_top.v + 5);  // green (marker +y, mug -x) overall upward/left
  // Front panel: blue (axis 2 = up) above both centres, red not.
  const Blob blue_front = colour_blob(img, 480, 960, 2), red_front = colour_blob(img, 480, 960, 0);
  ASSERT_GT(blue_front.n, 50);
  EXPECT_LT(blue_front.v, red_front.v);
  EXPECT_EQ(tasc::render_axis_overlay_png(a, t), png);  // deterministic
  if (const char* dump = std::getenv("TASC_TEST_DUMP_DIR"))
    cv::imwrite(std::string(dump) + "/axis_overlay.png", img);
}
