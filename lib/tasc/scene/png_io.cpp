#include "tasc/scene/png_io.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/scene/image_codec.hpp"
#include "tasc/scene/scene_io.hpp"

namespace fs = std::filesystem;

namespace tasc {

namespace {

// A PNG of the largest allowed size, 16-bit RGBA and incompressible, is ~540 MB; anything bigger
// than this is not a PNG we would accept anyway.
constexpr std::uintmax_t kMaxPngFileBytes = 1024ull << 20;

std::vector<std::uint8_t> read_bytes(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string(), "", "file not found");
  if (!fs::is_regular_file(path, ec)) throw InputError(path.string(), "", "not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(path.string(), "", "cannot read: " + ec.message());
  if (size > kMaxPngFileBytes) {
    throw InputError(path.string(), "",
                     "file is larger than " + std::to_string(kMaxPngFileBytes >> 20) + " MB");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", std::string("cannot read: ") + std::strerror(errno));
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size) {
    throw InputError(path.string(), "", "read error");
  }
  return bytes;
}

std::uint32_t be32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
         (std::uint32_t{b[at + 2]} << 8) | std::uint32_t{b[at + 3]};
}

std::string describe(const PngHeader& h) {
  const char* kind = "unknown colour type";
  switch (h.color_type) {
    case 0:
      kind = "grayscale (1 channel)";
      break;
    case 2:
      kind = "RGB (3 channels)";
      break;
    case 3:
      kind = "palette";
      break;
    case 4:
      kind = "grayscale+alpha (2 channels)";
      break;
    case 6:
      kind = "RGBA (4 channels)";
      break;
    default:
      break;
  }
  return std::to_string(h.bit_depth) + "-bit " + kind;
}

// Validates the header, checks the expected pixel format, then decodes (colour as R, G, B).
DecodedImage decode(const fs::path& path, int want_bit_depth, int want_color_type,
                    int want_channels, const char* want_text) {
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  const PngHeader h = check_png_structure(bytes, path);
  if (h.bit_depth != want_bit_depth || h.color_type != want_color_type) {
    throw InputError(path.string(), "pixel format",
                     std::string("expected ") + want_text + ", got " + describe(h));
  }
  DecodedImage image;
  try {
    image = decode_png(bytes.data(), bytes.size(), ChannelOrder::rgb);
  } catch (const CodecError& e) {
    throw InputError(path.string(), "PNG data", std::string("cannot decode: ") + e.what());
  }
  if (image.channels != want_channels || image.bit_depth != want_bit_depth ||
      image.width_px != h.width_px || image.height_px != h.height_px) {
    throw InputError(path.string(), "pixel format",
                     std::string("expected ") + want_text + " after decoding");
  }
  return image;
}

void write_encoded(const fs::path& path, const ImageView& image) {
  std::vector<std::uint8_t> buf;
  try {
    buf = encode_png(image);
  } catch (const CodecError& e) {
    throw OutputError(path.string(), std::string("cannot encode PNG: ") + e.what());
  }
  write_file_atomically(
      path, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()), true);
}

void check_buffer(const fs::path& path, int w, int h, std::size_t values, std::size_t have) {
  if (w <= 0 || h <= 0 || w > kMaxImageSidePx || h > kMaxImageSidePx ||
      have != values * static_cast<std::size_t>(w) * static_cast<std::size_t>(h)) {
    throw OutputError(path.string(), "image buffer does not match its size " + std::to_string(w) +
                                         " x " + std::to_string(h));
  }
}

}  // namespace

PngHeader check_png_structure(const std::vector<std::uint8_t>& b, const fs::path& source) {
  const std::string src = source.string();
  if (!is_png(b.data(), b.size())) {
    throw InputError(src, "PNG header", "not a PNG file (bad signature)");
  }
  // IHDR must be the first chunk: length 13, then width, height, bit depth, colour type, ...
  if (b.size() < 8 + 8 + 13 + 4 || be32(b, 8) != 13 || std::memcmp(&b[12], "IHDR", 4) != 0) {
    throw InputError(src, "PNG header", "truncated or missing IHDR chunk");
  }
  const std::uint32_t w = be32(b, 16), h = be32(b, 20);
  PngHeader hdr;
  hdr.bit_depth = b[24];
  hdr.color_type = b[25];
  if (w == 0 || h == 0) throw InputError(src, "image size", "width and height must be positive");
  if (w > static_cast<std::uint32_t>(kMaxImageSidePx) ||
      h > static_cast<std::uint32_t>(kMaxImageSidePx)) {
    throw InputError(src, "image size",
                     "header claims " + std::to_string(w) + " x " + std::to_string(h) +
                         " px, beyond the maximum " + std::to_string(kMaxImageSidePx) + " x " +
                         std::to_string(kMaxImageSidePx));
  }
  hdr.width_px = static_cast<int>(w);
  hdr.height_px = static_cast<int>(h);
  // Walk the chunks: every declared length must fit in the file and the file must end with IEND.
  std::size_t at = 8;
  bool have_idat = false;
  while (true) {
    if (at + 12 > b.size()) {
      throw InputError(src, "PNG data", "truncated: file ends before the IEND chunk");
    }
    const std::uint32_t len = be32(b, at);
    if (len > 0x7fffffffu || at + 12 + len > b.size()) {
      throw InputError(src, "PNG data", "truncated: a chunk runs past the end of the file");
    }
    if (std::memcmp(&b[at + 4], "IDAT", 4) == 0) have_idat = true;
    if (std::memcmp(&b[at + 4], "IEND", 4) == 0) break;
    at += 12 + len;
  }
  if (!have_idat) throw InputError(src, "PNG data", "no image data (IDAT chunk)");
  return hdr;
}

RgbImage read_png_rgb(const fs::path& path) {
  DecodedImage rgb = decode(path, 8, 2, 3, "8-bit RGB (3 channels)");
  RgbImage out;
  out.width_px = rgb.width_px;
  out.height_px = rgb.height_px;
  out.rgb = std::move(rgb.data);
  return out;
}

DepthImage read_png_depth(const fs::path& path) {
  const DecodedImage d = decode(path, 16, 0, 1, "16-bit grayscale (1 channel)");
  DepthImage out;
  out.width_px = d.width_px;
  out.height_px = d.height_px;
  out.raw = samples16(d);
  return out;
}

std::vector<std::uint8_t> read_png_gray8(const fs::path& path, int* width_px, int* height_px) {
  DecodedImage m = decode(path, 8, 0, 1, "8-bit grayscale (1 channel)");
  *width_px = m.width_px;
  *height_px = m.height_px;
  return std::move(m.data);
}

std::vector<std::uint16_t> read_png_gray16(const fs::path& path, int* width_px, int* height_px) {
  const DecodedImage m = decode(path, 16, 0, 1, "16-bit grayscale (1 channel)");
  *width_px = m.width_px;
  *height_px = m.height_px;
  return samples16(m);
}

void write_png_rgb(const fs::path& path, const RgbImage& image) {
  check_buffer(path, image.width_px, image.height_px, 3, image.rgb.size());
  write_encoded(path, ImageView{image.rgb.data(), image.width_px, image.height_px, 3, 8,
                                3 * static_cast<std::size_t>(image.width_px), ChannelOrder::rgb});
}

void write_png_gray8(const fs::path& path, int width_px, int height_px,
                     const std::vector<std::uint8_t>& pixels) {
  check_buffer(path, width_px, height_px, 1, pixels.size());
  write_encoded(path, ImageView{pixels.data(), width_px, height_px, 1, 8,
                                static_cast<std::size_t>(width_px), ChannelOrder::rgb});
}

void write_png_gray16(const fs::path& path, int width_px, int height_px,
                      const std::vector<std::uint16_t>& pixels) {
  check_buffer(path, width_px, height_px, 1, pixels.size());
  write_encoded(path, ImageView{pixels.data(), width_px, height_px, 1, 16,
                                2 * static_cast<std::size_t>(width_px), ChannelOrder::rgb});
}

}  // namespace tasc
