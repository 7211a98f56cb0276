#include "tasc/scene/image_codec.hpp"

#include <png.h>
#include <zlib.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>

// jpeglib.h needs FILE and size_t declared before it.
#include <jerror.h>
#include <jpeglib.h>

#include "tasc/scene/scene_io.hpp"

namespace tasc {

namespace {

// libpng and libjpeg report errors by longjmp. Every C++ object the codecs fill lives in the caller
// of the function that calls setjmp (passed by reference), so a longjmp leaves no destructor
// skipped and no object in an indeterminate state; the functions that call setjmp hold only
// trivially destructible locals.
constexpr std::size_t kMessageChars = 200;

bool little_endian() {
  const std::uint16_t one = 1;
  std::uint8_t first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

void copy_message(char* to, const char* from) {
  std::snprintf(to, kMessageChars, "%s", from != nullptr ? from : "unknown error");
}

// libpng's error handler for reading and writing alike: its error pointer is the caller's message
// buffer (kMessageChars).
void png_on_error(png_structp png, png_const_charp message) {
  copy_message(static_cast<char*>(png_get_error_ptr(png)), message);
  png_longjmp(png, 1);
}
void png_on_warning(png_structp, png_const_charp) {}  // warnings (bad ancillary CRC...) as OpenCV

// --- PNG, reading ---------------------------------------------------------------------------

struct PngSource {
  const std::uint8_t* bytes = nullptr;
  std::size_t size = 0, at = 0;
  char message[kMessageChars] = {};
};

void png_read_from_memory(png_structp png, png_bytep to, png_size_t n) {
  auto* s = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > s->size - s->at) png_error(png, "truncated PNG data");
  std::memcpy(to, s->bytes + s->at, n);
  s->at += n;
}

// The transformations that give decode_png's layout, then the layout itself.
void request_png_layout(png_structp png, png_infop info, ChannelOrder order) {
  const int colour = png_get_color_type(png, info);
  const int depth = png_get_bit_depth(png, info);
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (colour != PNG_COLOR_TYPE_GRAY && png_get_valid(png, info, PNG_INFO_tRNS) != 0)
    png_set_tRNS_to_alpha(png);
  if (colour == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);  // cv::imdecode: BGRA
  if (depth == 16 && little_endian()) png_set_swap(png);
  if (order == ChannelOrder::bgr) png_set_bgr(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
}

bool read_png(PngSource& src, ChannelOrder order, DecodedImage& out, std::vector<png_bytep>& rows) {
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, src.message, png_on_error, png_on_warning);
  if (png == nullptr) {
    copy_message(src.message, "libpng: cannot allocate a reader");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    copy_message(src.message, "libpng: cannot allocate a reader");
    return false;
  }
  if (setjmp(png_jmpbuf(png)) != 0) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, &src, png_read_from_memory);
  png_set_user_limits(png, kMaxImageSidePx, kMaxImageSidePx);
  png_read_info(png, info);
  request_png_layout(png, info, order);
  out.width_px = static_cast<int>(png_get_image_width(png, info));
  out.height_px = static_cast<int>(png_get_image_height(png, info));
  out.channels = png_get_channels(png, info);
  out.bit_depth = png_get_bit_depth(png, info);
  const std::size_t row_bytes = png_get_rowbytes(png, info);
  try {
    out.data.resize(row_bytes * static_cast<std::size_t>(out.height_px));
    rows.resize(static_cast<std::size_t>(out.height_px));
  } catch (...) {  // out of memory: the reader is freed before the exception goes on
    png_destroy_read_struct(&png, &info, nullptr);
    throw;
  }
  for (std::size_t y = 0; y < rows.size(); ++y) rows[y] = out.data.data() + y * row_bytes;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

// --- PNG, writing ---------------------------------------------------------------------------

struct PngSink {
  std::vector<std::uint8_t>* bytes = nullptr;
  char message[kMessageChars] = {};
};

void png_write_to_memory(png_structp png, png_bytep from, png_size_t n) {
  auto* s = static_cast<PngSink*>(png_get_io_ptr(png));
  bool stored = true;
  try {
    s->bytes->insert(s->bytes->end(), from, from + n);
  } catch (...) {  // no C++ exception may unwind through libpng: its error path instead
    stored = false;
  }
  if (!stored) png_error(png, "out of memory");
}
void png_flush_memory(png_structp) {}

int png_colour_type(int channels) {
  return channels == 1   ? PNG_COLOR_TYPE_GRAY
         : channels == 3 ? PNG_COLOR_TYPE_RGB
                         : PNG_COLOR_TYPE_RGB_ALPHA;
}

bool write_png(PngSink& sink, const ImageView& image, std::vector<png_bytep>& rows) {
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, sink.message, png_on_error, png_on_warning);
  if (png == nullptr) {
    copy_message(sink.message, "libpng: cannot allocate a writer");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    copy_message(sink.message, "libpng: cannot allocate a writer");
    return false;
  }
  if (setjmp(png_jmpbuf(png)) != 0) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_set_write_fn(png, &sink, png_write_to_memory, png_flush_memory);
  // cv::imencode(".png")'s defaults (no compression parameter given): tuned for speed.
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);
  png_set_compression_level(png, Z_BEST_SPEED);
  png_set_compression_strategy(png, Z_RLE);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width_px),
               static_cast<png_uint_32>(image.height_px), image.bit_depth,
               png_colour_type(image.channels), PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (image.channels >= 3 && image.order == ChannelOrder::bgr) png_set_bgr(png);
  if (image.bit_depth == 16 && little_endian()) png_set_swap(png);
  png_write_image(png, rows.data());
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return true;
}

// --- JPEG, reading --------------------------------------------------------------------------

struct JpegErrors {
  jpeg_error_mgr mgr;  // first member: libjpeg passes &mgr, which is this object's address
  std::jmp_buf jump;
  char message[kMessageChars] = {};
  bool truncated = false;  // libjpeg's warning that the data ended early (it fills the rest)
};

// libjpeg's text for its current message, kept in the JpegErrors around cinfo->err.
JpegErrors& keep_jpeg_message(j_common_ptr cinfo) {
  auto& e = *reinterpret_cast<JpegErrors*>(cinfo->err);
  char text[JMSG_LENGTH_MAX];
  (*cinfo->err->format_message)(cinfo, text);
  copy_message(e.message, text);
  return e;
}

void jpeg_on_error(j_common_ptr cinfo) { std::longjmp(keep_jpeg_message(cinfo).jump, 1); }
// Warnings and trace output are silent, as OpenCV's, except the two that say the data ended
// before the image: libjpeg then fills the rest with grey and finishes, where a truncated PNG is
// refused (cv::imdecode returns such a JPEG; we do not hand on half an image).
void jpeg_on_message(j_common_ptr cinfo, int level) {
  const int code = cinfo->err->msg_code;
  if (level < 0 && (code == JWRN_JPEG_EOF || code == JWRN_HIT_MARKER))
    keep_jpeg_message(cinfo).truncated = true;
}

bool read_jpeg(const std::uint8_t* bytes, std::size_t size, ChannelOrder order, JpegErrors& errors,
               jpeg_decompress_struct& cinfo, DecodedImage& out) {
  cinfo.err = jpeg_std_error(&errors.mgr);
  errors.mgr.error_exit = jpeg_on_error;
  errors.mgr.emit_message = jpeg_on_message;
  if (setjmp(errors.jump) != 0) {
    jpeg_destroy_decompress(&cinfo);
    return false;
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, bytes, static_cast<unsigned long>(size));
  jpeg_read_header(&cinfo, TRUE);
  if (cinfo.image_width > static_cast<JDIMENSION>(kMaxImageSidePx) ||
      cinfo.image_height > static_cast<JDIMENSION>(kMaxImageSidePx)) {
    std::snprintf(errors.message, kMessageChars, "image larger than %d px a side", kMaxImageSidePx);
    jpeg_destroy_decompress(&cinfo);
    return false;
  }
  cinfo.out_color_space = cinfo.num_components == 1
                              ? JCS_GRAYSCALE
                              : (order == ChannelOrder::bgr ? JCS_EXT_BGR : JCS_EXT_RGB);
  jpeg_start_decompress(&cinfo);
  out.width_px = static_cast<int>(cinfo.output_width);
  out.height_px = static_cast<int>(cinfo.output_height);
  out.channels = cinfo.output_components;
  out.bit_depth = 8;
  const std::size_t row_bytes = static_cast<std::size_t>(out.width_px) * out.channels;
  try {
    out.data.resize(row_bytes * static_cast<std::size_t>(out.height_px));
  } catch (...) {  // out of memory: the decoder is freed before the exception goes on
    jpeg_destroy_decompress(&cinfo);
    throw;
  }
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = out.data.data() + cinfo.output_scanline * row_bytes;
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  return !errors.truncated;
}

}  // namespace

bool is_png(const std::uint8_t* bytes, std::size_t size) {
  static const std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  return size >= sizeof(kSignature) && std::memcmp(bytes, kSignature, sizeof(kSignature)) == 0;
}

bool is_jpeg(const std::uint8_t* bytes, std::size_t size) {
  // Start of image (FF D8), then the first marker's FF.
  static const std::uint8_t kSignature[3] = {0xff, 0xd8, 0xff};
  return size >= sizeof(kSignature) && std::memcmp(bytes, kSignature, sizeof(kSignature)) == 0;
}

DecodedImage decode_png(const std::uint8_t* bytes, std::size_t size, ChannelOrder order) {
  PngSource src;
  src.bytes = bytes;
  src.size = size;
  DecodedImage out;
  std::vector<png_bytep> rows;
  if (!read_png(src, order, out, rows)) throw CodecError(std::string("PNG: ") + src.message);
  return out;
}

DecodedImage decode_jpeg(const std::uint8_t* bytes, std::size_t size, ChannelOrder order) {
  JpegErrors errors;
  jpeg_decompress_struct cinfo;
  DecodedImage out;
  if (!read_jpeg(bytes, size, order, errors, cinfo, out))
    throw CodecError(std::string("JPEG: ") + errors.message);
  return out;
}

std::vector<std::uint16_t> samples16(const DecodedImage& image) {
  std::vector<std::uint16_t> out(image.data.size() / 2);
  std::memcpy(out.data(), image.data.data(), 2 * out.size());
  return out;
}

std::vector<std::uint8_t> encode_png(const ImageView& image) {
  const bool channels_ok = image.channels == 1 || image.channels == 3 || image.channels == 4;
  const bool depth_ok = image.bit_depth == 8 || image.bit_depth == 16;
  if (image.data == nullptr || image.width_px <= 0 || image.height_px <= 0 || !channels_ok ||
      !depth_ok ||
      image.row_bytes <
          static_cast<std::size_t>(image.width_px) * image.channels * (image.bit_depth / 8)) {
    throw CodecError("PNG: the image to encode is empty or not 8/16-bit with 1, 3 or 4 channels");
  }
  std::vector<std::uint8_t> bytes;
  PngSink sink;
  sink.bytes = &bytes;
  std::vector<png_bytep> rows(static_cast<std::size_t>(image.height_px));
  auto* first = static_cast<png_bytep>(const_cast<void*>(image.data));
  for (std::size_t y = 0; y < rows.size(); ++y) rows[y] = first + y * image.row_bytes;
  if (!write_png(sink, image, rows)) throw CodecError(std::string("PNG: ") + sink.message);
  return bytes;
}

}  // namespace tasc
