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

// The layouts OpenCV cannot write are written with libpng and libjpeg directly.
#include <png.h>

#include <jpeglib.h>
#include <cstdio>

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

// --- Layouts cv::imencode cannot write, written with libpng ----------------------------------

struct PngLayout {
  const char* name;
  int colour_type, bit_depth;
  bool interlaced, trns;
};

void append_bytes(png_structp png, png_bytep data, png_size_t n) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(png));
  out->insert(out->end(), data, data + n);
}
void no_flush(png_structp) {}

// A w x h PNG of the layout, its samples a deterministic pattern over every byte value (palette
// indices kept within the palette).
std::vector<std::uint8_t> libpng_image(const PngLayout& l, int w, int h) {
  std::vector<std::uint8_t> out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png)) != 0) {
    png_destroy_write_struct(&png, &info);
    ADD_FAILURE() << l.name << ": libpng could not write the test image";
    return {};
  }
  png_set_write_fn(png, &out, append_bytes, no_flush);
  png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), l.bit_depth,
               l.colour_type, l.interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  const int palette_size =
      l.colour_type == PNG_COLOR_TYPE_PALETTE ? std::min(16, 1 << l.bit_depth) : 0;
  png_color palette[16];
  for (int k = 0; k < palette_size; ++k)
    palette[k] = png_color{static_cast<png_byte>(16 * k), static_cast<png_byte>(255 - 10 * k),
                           static_cast<png_byte>(3 * k)};
  if (palette_size > 0) png_set_PLTE(png, info, palette, palette_size);
  if (l.trns) {
    if (l.colour_type == PNG_COLOR_TYPE_PALETTE) {
      png_byte alpha[4] = {0, 80, 160, 200};
      png_set_tRNS(png, info, alpha, std::min(4, palette_size), nullptr);
    } else {
      png_color_16 key{};
      key.red = key.green = key.blue = key.gray = 5;
      png_set_tRNS(png, info, nullptr, 0, &key);
    }
  }
  png_write_info(png, info);
  const std::size_t row_bytes = png_get_rowbytes(png, info);
  std::vector<std::uint8_t> samples(row_bytes * static_cast<std::size_t>(h));
  const int index_mask = palette_size > 0 && l.bit_depth == 8 ? 0x0f : 0xff;
  for (std::size_t y = 0; y < static_cast<std::size_t>(h); ++y)
    for (std::size_t x = 0; x < row_bytes; ++x)
      samples[y * row_bytes + x] =
          static_cast<std::uint8_t>(((x * 7 + y * 13 + (x * y) % 11) & 0xff) & index_mask);
  std::vector<png_bytep> rows(static_cast<std::size_t>(h));
  for (std::size_t y = 0; y < rows.size(); ++y) rows[y] = samples.data() + y * row_bytes;
  png_write_image(png, rows.data());
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return out;
}

TEST(ImageCodec, DecodesEveryPngLayoutAsCvImdecode) {
  const PngLayout layouts[] = {
      {"gray 8 interlaced", PNG_COLOR_TYPE_GRAY, 8, true, false},
      {"gray 2", PNG_COLOR_TYPE_GRAY, 2, false, false},
      {"gray 4 tRNS", PNG_COLOR_TYPE_GRAY, 4, false, true},
      {"gray 8 tRNS", PNG_COLOR_TYPE_GRAY, 8, false, true},
      {"gray 16 tRNS", PNG_COLOR_TYPE_GRAY, 16, false, true},
      {"gray+alpha 8", PNG_COLOR_TYPE_GRAY_ALPHA, 8, false, false},
      {"gray+alpha 16", PNG_COLOR_TYPE_GRAY_ALPHA, 16, false, false},
      {"rgb 8 interlaced", PNG_COLOR_TYPE_RGB, 8, true, false},
      {"rgb 16 interlaced", PNG_COLOR_TYPE_RGB, 16, true, false},
      {"rgb 8 tRNS", PNG_COLOR_TYPE_RGB, 8, false, true},
      {"rgb 16 tRNS", PNG_COLOR_TYPE_RGB, 16, false, true},
      {"rgba 16 interlaced", PNG_COLOR_TYPE_RGB_ALPHA, 16, true, false},
      {"palette 8", PNG_COLOR_TYPE_PALETTE, 8, false, false},
      {"palette 4", PNG_COLOR_TYPE_PALETTE, 4, false, false},
      {"palette 8 tRNS", PNG_COLOR_TYPE_PALETTE, 8, false, true},
      {"palette 2 tRNS interlaced", PNG_COLOR_TYPE_PALETTE, 2, true, true},
  };
  for (const PngLayout& l : layouts)
    for (const cv::Size& size : {cv::Size(13, 9), cv::Size(64, 33)}) {
      const std::vector<std::uint8_t> png = libpng_image(l, size.width, size.height);
      ASSERT_FALSE(png.empty());
      const cv::Mat cv_decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(cv_decoded.empty()) << l.name;
      const DecodedImage ours = tasc::decode_png(png.data(), png.size(), ChannelOrder::bgr);
      EXPECT_TRUE(same_pixels(as_mat(ours), cv_decoded))
          << l.name << " " << size << ": ours " << ours.channels << " x " << ours.bit_depth
          << " bit, OpenCV " << cv_decoded.channels() << " x " << 8 * cv_decoded.elemSize1();
    }
}

// --- JPEGs cv::imencode cannot write, written with libjpeg -----------------------------------

std::vector<std::uint8_t> libjpeg_image(int w, int h, J_COLOR_SPACE space, int components,
                                        bool progressive) {
  jpeg_compress_struct c;
  jpeg_error_mgr errors;
  c.err = jpeg_std_error(&errors);
  jpeg_create_compress(&c);
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&c, &buffer, &size);
  c.image_width = static_cast<JDIMENSION>(w);
  c.image_height = static_cast<JDIMENSION>(h);
  c.input_components = components;
  c.in_color_space = space;
  jpeg_set_defaults(&c);
  if (progressive) jpeg_simple_progression(&c);
  jpeg_start_compress(&c, TRUE);
  std::vector<std::uint8_t> row(static_cast<std::size_t>(w) * components);
  while (c.next_scanline < c.image_height) {
    for (std::size_t x = 0; x < row.size(); ++x)
      row[x] = static_cast<std::uint8_t>(x * 5 + c.next_scanline * 3);
    JSAMPROW r = row.data();
    jpeg_write_scanlines(&c, &r, 1);
  }
  jpeg_finish_compress(&c);
  std::vector<std::uint8_t> out(buffer, buffer + size);
  std::free(buffer);
  jpeg_destroy_compress(&c);
  return out;
}

TEST(ImageCodec, DecodesProgressiveJpegAsCvImdecode) {
  for (int components : {1, 3}) {
    const std::vector<std::uint8_t> jpg =
        libjpeg_image(33, 17, components == 1 ? JCS_GRAYSCALE : JCS_RGB, components, true);
    EXPECT_TRUE(same_pixels(as_mat(tasc::decode_jpeg(jpg.data(), jpg.size(), ChannelOrder::bgr)),
                            cv::imdecode(jpg, cv::IMREAD_UNCHANGED)))
        << components;
  }
}

TEST(ImageCodec, AJpegCutShortIsRefusedWhereOpenCvFillsItWithGrey) {
  for (bool progressive : {false, true}) {
    const std::vector<std::uint8_t> whole = libjpeg_image(64, 64, JCS_RGB, 3, progressive);
    for (int percent : {60, 67, 90}) {
      std::vector<std::uint8_t> cut(whole.begin(), whole.begin() + whole.size() * percent / 100);
      // OpenCV returns a cut baseline JPEG partly grey (a cut progressive one it refuses).
      if (!progressive) {
        EXPECT_FALSE(cv::imdecode(cut, cv::IMREAD_UNCHANGED).empty());
      }
      try {
        tasc::decode_jpeg(cut.data(), cut.size(), ChannelOrder::rgb);
        ADD_FAILURE() << "progressive " << progressive << ", " << percent << " %: decoded";
      } catch (const CodecError& e) {
        EXPECT_NE(std::string(e.what()).find("JPEG: "), std::string::npos) << e.what();
      }
    }
  }
}

TEST(ImageCodec, ACmykJpegIsRefusedWithLibjpegsReason) {
  const std::vector<std::uint8_t> jpg = libjpeg_image(16, 8, JCS_CMYK, 4, false);
  try {
    tasc::decode_jpeg(jpg.data(), jpg.size(), ChannelOrder::rgb);
    ADD_FAILURE() << "a CMYK JPEG decoded";
  } catch (const CodecError& e) {
    EXPECT_NE(std::string(e.what()).find("colo"), std::string::npos) << e.what();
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
