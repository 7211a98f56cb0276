// The PNG and JPEG codecs (libpng, libjpeg-turbo) against OpenCV's imgcodecs, an independent
// implementation that the product no longer links: the PNGs we write must be the bytes
// cv::imencode wrote before (so every output file is unchanged), and what we decode must be the
// pixels cv::imdecode gives, for every layout the readers accept.
#include <gtest/gtest.h>

#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "tasc/scene/image_codec.hpp"

namespace {

using tasc::ChannelOrder;
using tasc::CodecError;
using tasc::DecodedImage;
using tasc::ImageView;

// A random image of the given type, smooth in part (so deflate finds runs) and noisy in part.
cv::Mat random_image(int rows, int cols, int type, std::mt19937& rng) {
  cv::Mat m(rows, cols, type);
  const int depth_max = CV_MAT_DEPTH(type) == CV_16U ? 65535 : 255;
  std::uniform_int_distribution<int> value(0, depth_max);
  const int ch = CV_MAT_CN(type);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols * ch; ++x) {
      const int v = x < cols * ch / 2 ? (y * 7 + x) % (depth_max + 1) : value(rng);
      if (CV_MAT_DEPTH(type) == CV_16U)
        m.ptr<std::uint16_t>(y)[x] = static_cast<std::uint16_t>(v);
      else
        m.ptr<std::uint8_t>(y)[x] = static_cast<std::uint8_t>(v);
    }
  return m;
}

ImageView view_of(const cv::Mat& m, ChannelOrder order) {
  return ImageView{m.data,    m.cols, m.rows, m.channels(), m.depth() == CV_16U ? 16 : 8,
                   m.step[0], order};
}

std::vector<std::uint8_t> cv_encode(const cv::Mat& m, const std::vector<int>& params = {}) {
  std::vector<std::uint8_t> out;
  EXPECT_TRUE(cv::imencode(".png", m, out, params));
  return out;
}

// The decoded image as a cv::Mat of the same layout (rows packed).
cv::Mat as_mat(const DecodedImage& d) {
  const int type = CV_MAKETYPE(d.bit_depth == 16 ? CV_16U : CV_8U, d.channels);
  return cv::Mat(d.height_px, d.width_px, type, const_cast<std::uint8_t*>(d.data.data())).clone();
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}

const int kTypes[] = {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3, CV_16UC4};
const cv::Size kSizes[] = {{1, 1}, {7, 3}, {64, 48}, {333, 17}, {640, 480}};

TEST(ImageCodec, WritesTheBytesCvImencodeWrites) {
  std::mt19937 rng(20);
  for (int type : kTypes)
    for (const cv::Size& size : kSizes) {
      const cv::Mat m = random_image(size.height, size.width, type, rng);
      EXPECT_EQ(tasc::encode_png(view_of(m, ChannelOrder::bgr)), cv_encode(m))
          << "type " << type << " size " << size;
    }
}

TEST(ImageCodec, WritesRgbOrderAsOpenCvWritesTheSwappedImage) {
  std::mt19937 rng(21);
  for (int type : {CV_8UC3, CV_8UC4, CV_16UC3}) {
    const cv::Mat rgb = random_image(31, 45, type, rng);
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, CV_MAT_CN(type) == 3 ? cv::COLOR_RGB2BGR : cv::COLOR_RGBA2BGRA);
    EXPECT_EQ(tasc::encode_png(view_of(rgb, ChannelOrder::rgb)), cv_encode(bgr)) << type;
  }
}

TEST(ImageCodec, WritesAViewWithPaddedRows) {
  std::mt19937 rng(22);
  const cv::Mat big = random_image(40, 50, CV_8UC3, rng);
  const cv::Mat part = big(cv::Rect(3, 5, 21, 13));  // row step 150 bytes, 63 used
  ASSERT_FALSE(part.isContinuous());
  EXPECT_EQ(tasc::encode_png(view_of(part, ChannelOrder::bgr)), cv_encode(part.clone()));
}

TEST(ImageCodec, DecodesThePixelsCvImdecodeGives) {
  std::mt19937 rng(23);
  for (int type : kTypes)
    for (const cv::Size& size : kSizes)
      for (int level : {-1, 9}) {  // OpenCV's fast default, and level 9 with adaptive filters
        const cv::Mat m = random_image(size.height, size.width, type, rng);
        const std::vector<std::uint8_t> png =
            level < 0 ? cv_encode(m) : cv_encode(m, {cv::IMWRITE_PNG_COMPRESSION, level});
        const cv::Mat cv_decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
        ASSERT_TRUE(same_pixels(cv_decoded, m));
        const cv::Mat ours = as_mat(tasc::decode_png(png.data(), png.size(), ChannelOrder::bgr));
        EXPECT_TRUE(same_pixels(ours, cv_decoded)) << "type " << type << " size " << size;
      }
}

TEST(ImageCodec, DecodesRgbOrderAsTheSwappedImage) {
  std::mt19937 rng(24);
  const cv::Mat bgr = random_image(29, 37, CV_8UC3, rng);
  const std::vector<std::uint8_t> png = cv_encode(bgr);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  EXPECT_TRUE(
      same_pixels(as_mat(tasc::decode_png(png.data(), png.size(), ChannelOrder::rgb)), rgb));
}

TEST(ImageCodec, ExpandsBilevelGrayTo8BitsAsOpenCv) {
  cv::Mat bits(19, 23, CV_8UC1);
  for (int y = 0; y < bits.rows; ++y)
    for (int x = 0; x < bits.cols; ++x) bits.at<std::uint8_t>(y, x) = ((x * y) % 3 == 0) ? 255 : 0;
  const std::vector<std::uint8_t> png = cv_encode(bits, {cv::IMWRITE_PNG_BILEVEL, 1});
  ASSERT_EQ(png[24], 1) << "a 1-bit PNG";  // IHDR bit depth
  const DecodedImage ours = tasc::decode_png(png.data(), png.size(), ChannelOrder::bgr);
  EXPECT_EQ(ours.bit_depth, 8);
  EXPECT_TRUE(same_pixels(as_mat(ours), cv::imdecode(png, cv::IMREAD_UNCHANGED)));
}

TEST(ImageCodec, DecodesJpegAsCvImdecode) {
  std::mt19937 rng(25);
  for (int type : {CV_8UC1, CV_8UC3})
    for (const cv::Size& size : kSizes)
      for (int quality : {50, 95}) {
        const cv::Mat m = random_image(size.height, size.width, type, rng);
        std::vector<std::uint8_t> jpg;
        ASSERT_TRUE(cv::imencode(".jpg", m, jpg, {cv::IMWRITE_JPEG_QUALITY, quality}));
        ASSERT_TRUE(tasc::is_jpeg(jpg.data(), jpg.size()));
        const cv::Mat cv_decoded = cv::imdecode(jpg, cv::IMREAD_UNCHANGED);
        for (ChannelOrder order : {ChannelOrder::bgr, ChannelOrder::rgb}) {
          cv::Mat want = cv_decoded;
          if (order == ChannelOrder::rgb && want.channels() == 3)
            cv::cvtColor(cv_decoded, want, cv::COLOR_BGR2RGB);
          EXPECT_TRUE(same_pixels(as_mat(tasc::decode_jpeg(jpg.data(), jpg.size(), order)), want))
              << "type " << type << " size " << size << " quality " << quality;
        }
      }
}

TEST(ImageCodec, CorruptDataIsACodecErrorNotACrash) {
  std::mt19937 rng(26);
  const cv::Mat m = random_image(48, 64, CV_8UC3, rng);
  const std::vector<std::uint8_t> png = cv_encode(m);
  std::vector<std::uint8_t> jpg;
  ASSERT_TRUE(cv::imencode(".jpg", m, jpg));
  // Truncated anywhere past the signature, and one flipped byte in the image data.
  for (std::size_t keep : {std::size_t{8}, std::size_t{40}, png.size() / 2, png.size() - 13}) {
    EXPECT_THROW(tasc::decode_png(png.data(), keep, ChannelOrder::rgb), CodecError) << keep;
  }
  std::vector<std::uint8_t> flipped = png;
  flipped[png.size() / 2] ^= 0x5a;  // inside IDAT: a CRC error on a critical chunk
  EXPECT_THROW(tasc::decode_png(flipped.data(), flipped.size(), ChannelOrder::rgb), CodecError);
  EXPECT_THROW(tasc::decode_jpeg(jpg.data(), 100, ChannelOrder::rgb), CodecError);
  const std::vector<std::uint8_t> text = {'n', 'o', 't', ' ', 'a', 'n',
                                          ' ', 'i', 'm', 'a', 'g', 'e'};
  EXPECT_THROW(tasc::decode_png(text.data(), text.size(), ChannelOrder::rgb), CodecError);
  EXPECT_THROW(tasc::decode_jpeg(text.data(), text.size(), ChannelOrder::rgb), CodecError);
  EXPECT_FALSE(tasc::is_png(text.data(), text.size()));
  EXPECT_FALSE(tasc::is_jpeg(text.data(), text.size()));
}

TEST(ImageCodec, AnImageOverTheSideLimitIsRefusedBeforeDecoding) {
  const cv::Mat wide(1, 8193, CV_8UC1, cv::Scalar(7));
  const std::vector<std::uint8_t> png = cv_encode(wide);
  EXPECT_THROW(tasc::decode_png(png.data(), png.size(), ChannelOrder::rgb), CodecError);
  std::vector<std::uint8_t> jpg;
  ASSERT_TRUE(cv::imencode(".jpg", wide, jpg));
  EXPECT_THROW(tasc::decode_jpeg(jpg.data(), jpg.size(), ChannelOrder::rgb), CodecError);
}

TEST(ImageCodec, RefusesAViewItCannotEncode) {
  const std::vector<std::uint8_t> px(12, 0);
  EXPECT_THROW(tasc::encode_png(ImageView{px.data(), 2, 2, 2, 8, 4, ChannelOrder::rgb}),
               CodecError);  // 2 channels
  EXPECT_THROW(tasc::encode_png(ImageView{px.data(), 2, 2, 3, 12, 6, ChannelOrder::rgb}),
               CodecError);  // 12 bits
  EXPECT_THROW(tasc::encode_png(ImageView{px.data(), 2, 2, 3, 8, 5, ChannelOrder::rgb}),
               CodecError);  // rows shorter than the pixels
  EXPECT_THROW(tasc::encode_png(ImageView{nullptr, 2, 2, 1, 8, 2, ChannelOrder::rgb}), CodecError);
}

}  // namespace
