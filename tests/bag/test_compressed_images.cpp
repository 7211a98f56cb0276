// sensor_msgs/CompressedImage payloads (PNG and JPEG, as image_transport's compressed plugin
// writes them) decoded by the bag module, against OpenCV's imgcodecs (test-only here: the product
// decodes with libpng / libjpeg-turbo).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "tasc/bag/ros_messages.hpp"
#include "tasc/core/error.hpp"

namespace {

cv::Mat pattern(int rows, int cols, int type) {
  cv::Mat m(rows, cols, type);
  cv::randu(m, cv::Scalar::all(0), cv::Scalar::all(CV_MAT_DEPTH(type) == CV_16U ? 65535 : 255));
  cv::rectangle(m, cv::Rect(2, 2, cols / 2, rows / 2), cv::Scalar::all(90), cv::FILLED);
  return m;
}

tasc::CompressedImageMsg message(const std::string& format, const cv::Mat& m,
                                 const std::string& ext, const std::vector<int>& params = {}) {
  tasc::CompressedImageMsg msg;
  msg.format = format;
  EXPECT_TRUE(cv::imencode(ext, m, msg.data, params));
  return msg;
}

// OpenCV's decoding of the message, as R, G, B bytes.
std::vector<std::uint8_t> cv_rgb(const tasc::CompressedImageMsg& msg) {
  const cv::Mat bgr = cv::imdecode(msg.data, cv::IMREAD_COLOR);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return std::vector<std::uint8_t>(rgb.data, rgb.data + rgb.total() * 3);
}

TEST(CompressedImage, JpegColourIsWhatOpenCvDecodes) {
  const cv::Mat bgr = pattern(37, 53, CV_8UC3);
  const tasc::CompressedImageMsg msg = message("bgr8; jpeg compressed bgr8", bgr, ".jpg");
  const tasc::RgbImage out = tasc::to_rgb_image(msg, "bag.mcap", "/image/compressed");
  EXPECT_EQ(out.width_px, 53);
  EXPECT_EQ(out.height_px, 37);
  EXPECT_EQ(out.rgb, cv_rgb(msg));
}

TEST(CompressedImage, PngColourAndAlphaAreTheImageLessItsAlpha) {
  for (int type : {CV_8UC3, CV_8UC4}) {
    const cv::Mat m = pattern(20, 31, type);
    const tasc::CompressedImageMsg msg = message("png", m, ".png");
    cv::Mat rgb;
    cv::cvtColor(m, rgb, type == CV_8UC3 ? cv::COLOR_BGR2RGB : cv::COLOR_BGRA2RGB);
    EXPECT_EQ(tasc::to_rgb_image(msg, "bag.mcap", "/image/compressed").rgb,
              std::vector<std::uint8_t>(rgb.data, rgb.data + rgb.total() * 3))
        << type;
  }
}

TEST(CompressedImage, SixteenBitPngDepthKeepsItsValues) {
  const cv::Mat d = pattern(24, 32, CV_16UC1);
  const tasc::DepthImage out =
      tasc::to_depth_image(message("16UC1; png compressed", d, ".png"), 1000.0, "bag.mcap", "/d");
  ASSERT_EQ(out.raw.size(), d.total());
  EXPECT_TRUE(std::equal(out.raw.begin(), out.raw.end(), d.ptr<std::uint16_t>(0)));
  EXPECT_EQ(out.depth_scale, 1000.0);
}

TEST(CompressedImage, WrongKindsAreBadInputNamingTheField) {
  auto expect_bad = [](const tasc::CompressedImageMsg& msg, bool depth, const char* why) {
    try {
      if (depth)
        tasc::to_depth_image(msg, 1000.0, "bag.mcap", "/topic");
      else
        tasc::to_rgb_image(msg, "bag.mcap", "/topic");
      ADD_FAILURE() << why << ": no error";
    } catch (const tasc::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bag.mcap: /topic, data: "), std::string::npos)
          << why << ": " << e.what();
    }
  };
  expect_bad(message("jpeg", pattern(8, 8, CV_8UC1), ".jpg"), false, "gray JPEG as colour");
  expect_bad(message("png", pattern(8, 8, CV_8UC3), ".png"), true, "colour PNG as depth");
  tasc::CompressedImageMsg junk;
  junk.format = "jpeg";
  junk.data = {0xff, 0xd8, 0xff, 0xe0, 0x00, 0x10, 'J', 'F'};  // a JPEG's start, then nothing
  expect_bad(junk, false, "truncated JPEG");
  junk.data = {'B', 'M', 0, 0};
  expect_bad(junk, false, "a BMP");
  // Over the side limit: refused by the decoder before its pixels are decoded, the limit named.
  const tasc::CompressedImageMsg wide =
      message("jpeg", cv::Mat(1, 8193, CV_8UC3, cv::Scalar::all(7)), ".jpg");
  expect_bad(wide, false, "a JPEG 8193 px wide");
  try {
    tasc::to_rgb_image(wide, "bag.mcap", "/topic");
  } catch (const tasc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("8192 px a side"), std::string::npos) << e.what();
  }
}

}  // namespace
