#pragma once
// PNG and JPEG codecs on libpng and libjpeg-turbo, for every image tasc reads or writes.
//
// Why not OpenCV's imgcodecs: libopencv_imgcodecs links GDAL, and through it ~110 further shared
// libraries, whose loading and relocation cost every tasc process ~0.12 s before main (measured in
// docs/architecture.md, "Start-up cost"). libpng and libjpeg-turbo are the libraries
// imgcodecs itself decodes and encodes with, so the pixels are the same.
//
// Decoding takes the file in memory and throws CodecError with libpng's or libjpeg's message;
// callers (png_io.cpp, the bag reader) turn it into an InputError naming the file and field.
// Encoding writes PNG with the settings cv::imencode(".png") uses by default (filter SUB, zlib
// level Z_BEST_SPEED, strategy Z_RLE), so the files are byte for byte those OpenCV wrote before
// (tests/scene/test_image_codec.cpp compares with cv::imencode).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "tasc/core/error.hpp"

namespace tasc {

// The order of the three colour samples of a pixel in memory (OpenCV's cv::Mat holds B, G, R).
enum class ChannelOrder { rgb, bgr };

// An image in memory: rows of width_px pixels of `channels` samples (1 gray, 3 colour, 4 colour +
// alpha), each sample 8 or 16 bits (16-bit samples in the machine's byte order), row_bytes apart.
struct ImageView {
  const void* data = nullptr;
  int width_px = 0, height_px = 0;
  int channels = 1;
  int bit_depth = 8;  // 8 or 16
  std::size_t row_bytes = 0;
  ChannelOrder order = ChannelOrder::rgb;  // for 3 and 4 channels
};

// A decoded image: rows packed (row_bytes = width_px * channels * bit_depth / 8), 16-bit samples in
// the machine's byte order.
struct DecodedImage {
  int width_px = 0, height_px = 0;
  int channels = 0;
  int bit_depth = 0;
  std::vector<std::uint8_t> data;
};

// A PNG or JPEG that libpng or libjpeg cannot decode (or an image it cannot encode), with the
// library's message. Exit code 1 where no caller names the file (an internal image); readers of
// files catch it and throw InputError(file, field, message) instead.
class CodecError : public Error {
 public:
  using Error::Error;
};

// PNG of `image` (8- or 16-bit, 1, 3 or 4 channels). Throws CodecError on a bad view or a libpng
// failure.
std::vector<std::uint8_t> encode_png(const ImageView& image);

// The PNG's pixels as cv::imdecode(IMREAD_UNCHANGED) gives them, colour in `order`: gray at 8 or 16
// bits (1-, 2- and 4-bit gray expanded to 8), RGB or RGBA at 8 or 16 bits, a palette expanded to
// RGB, gray + alpha to RGBA, and a tRNS colour of an RGB or palette image to an alpha channel;
// interlaced images de-interlaced. No gamma or colour conversion.
DecodedImage decode_png(const std::uint8_t* bytes, std::size_t size, ChannelOrder order);

// The JPEG's pixels: 1 channel for a grayscale JPEG, else 3 in `order` (libjpeg's default integer
// DCT and fancy upsampling, as cv::imdecode), baseline or progressive. Refused with CodecError,
// where cv::imdecode differs: data that ends before the image does (OpenCV returns it filled with
// grey), and CMYK / YCCK JPEGs (libjpeg does not convert them to RGB; OpenCV does; neither is a
// camera's format).
DecodedImage decode_jpeg(const std::uint8_t* bytes, std::size_t size, ChannelOrder order);

// A 16-bit image's samples as values (they are in the machine's byte order already).
std::vector<std::uint16_t> samples16(const DecodedImage& image);

// True when the bytes start with the PNG / JPEG signature.
bool is_png(const std::uint8_t* bytes, std::size_t size);
bool is_jpeg(const std::uint8_t* bytes, std::size_t size);

}  // namespace tasc
