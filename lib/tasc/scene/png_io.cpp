#include "tasc/scene/png_io.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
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

// Validates the header, checks the expected pixel format, then decodes.
cv::Mat decode(const fs::path& path, int want_bit_depth, int want_color_type, int want_cv_type,
               const char* want_text) {
  const std::vector<std::uint8_t> bytes = read_bytes(path);
  const PngHeader h = check_png_structure(bytes, path);
  if (h.bit_depth != want_bit_depth || h.color_type != want_color_type) {
    throw InputError(path.string(), "pixel format",
                     std::string("expected ") + want_text + ", got " + describe(h));
  }
  cv::Mat image;
  try {
    const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8UC1,
                      const_cast<std::uint8_t*>(bytes.data()));
    // IMREAD_UNCHANGED: the default flag silently converts 16-bit depth to 8-bit.
    image = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(path.string(), "PNG data", std::string("cannot decode: ") + e.what());
  }
  if (image.empty())
    throw InputError(path.string(), "PNG data", "cannot decode (corrupt image data)");
  if (image.type() != want_cv_type || image.cols != h.width_px || image.rows != h.height_px) {
    throw InputError(path.string(), "pixel format",
                     std::string("expected ") + want_text + " after decoding");
  }
  return image;
}

void write_encoded(const fs::path& path, const cv::Mat& image) {
  std::vector<std::uint8_t> buf;
  bool ok = false;
  try {
    ok = cv::imencode(".png", image, buf);
  } catch (const cv::Exception& e) {
    throw OutputError(path.string(), std::string("cannot encode PNG: ") + e.what());
  }
  if (!ok) throw OutputError(path.string(), "cannot encode PNG");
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
  static const std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  const std::string src = source.string();
  if (b.size() < 8 || std::memcmp(b.data(), kSignature, 8) != 0) {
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
  const cv::Mat bgr = decode(path, 8, 2, CV_8UC3, "8-bit RGB (3 channels)");
  RgbImage out;
  out.width_px = bgr.cols;
  out.height_px = bgr.rows;
  out.rgb.resize(static_cast<std::size_t>(bgr.cols) * bgr.rows * 3);
  std::size_t i = 0;
  for (int v = 0; v < bgr.rows; ++v) {
    const auto* row = bgr.ptr<cv::Vec3b>(v);
    for (int u = 0; u < bgr.cols; ++u) {  // OpenCV holds B,G,R
      out.rgb[i++] = row[u][2];
      out.rgb[i++] = row[u][1];
      out.rgb[i++] = row[u][0];
    }
  }
  return out;
}

DepthImage read_png_depth(const fs::path& path) {
  const cv::Mat d = decode(path, 16, 0, CV_16UC1, "16-bit grayscale (1 channel)");
  DepthImage out;
  out.width_px = d.cols;
  out.height_px = d.rows;
  out.raw.resize(static_cast<std::size_t>(d.cols) * d.rows);
  for (int v = 0; v < d.rows; ++v) {
    const auto* row = d.ptr<std::uint16_t>(v);
    std::copy(row, row + d.cols, out.raw.begin() + static_cast<std::ptrdiff_t>(v) * d.cols);
  }
  return out;
}

std::vector<std::uint8_t> read_png_gray8(const fs::path& path, int* width_px, int* height_px) {
  const cv::Mat m = decode(path, 8, 0, CV_8UC1, "8-bit grayscale (1 channel)");
  *width_px = m.cols;
  *height_px = m.rows;
  std::vector<std::uint8_t> out(static_cast<std::size_t>(m.cols) * m.rows);
  for (int v = 0; v < m.rows; ++v) {
    const auto* row = m.ptr<std::uint8_t>(v);
    std::copy(row, row + m.cols, out.begin() + static_cast<std::ptrdiff_t>(v) * m.cols);
  }
  return out;
}

std::vector<std::uint16_t> read_png_gray16(const fs::path& path, int* width_px, int* height_px) {
  const cv::Mat m = decode(path, 16, 0, CV_16UC1, "16-bit grayscale (1 channel)");
  *width_px = m.cols;
  *height_px = m.rows;
  std::vector<std::uint16_t> out(static_cast<std::size_t>(m.cols) * m.rows);
  for (int v = 0; v < m.rows; ++v) {
    const auto* row = m.ptr<std::uint16_t>(v);
    std::copy(row, row + m.cols, out.begin() + static_cast<std::ptrdiff_t>(v) * m.cols);
  }
  return out;
}

void write_png_rgb(const fs::path& path, const RgbImage& image) {
  check_buffer(path, image.width_px, image.height_px, 3, image.rgb.size());
  cv::Mat bgr(image.height_px, image.width_px, CV_8UC3);
  std::size_t i = 0;
  for (int v = 0; v < image.height_px; ++v) {
    auto* row = bgr.ptr<cv::Vec3b>(v);
    for (int u = 0; u < image.width_px; ++u, i += 3) {
      row[u] = cv::Vec3b(image.rgb[i + 2], image.rgb[i + 1], image.rgb[i]);
    }
  }
  write_encoded(path, bgr);
}

void write_png_gray8(const fs::path& path, int width_px, int height_px,
                     const std::vector<std::uint8_t>& pixels) {
  check_buffer(path, width_px, height_px, 1, pixels.size());
  const cv::Mat m(height_px, width_px, CV_8UC1, const_cast<std::uint8_t*>(pixels.data()));
  write_encoded(path, m);
}

void write_png_gray16(const fs::path& path, int width_px, int height_px,
                      const std::vector<std::uint16_t>& pixels) {
  check_buffer(path, width_px, height_px, 1, pixels.size());
  const cv::Mat m(height_px, width_px, CV_16UC1, const_cast<std::uint16_t*>(pixels.data()));
  write_encoded(path, m);
}

}  // namespace tasc
