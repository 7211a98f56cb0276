#pragma once
// PNG reading and writing for the scene module (the codec itself: image_codec.hpp).
//
// Reading validates before decoding: PNG signature, IHDR, the claimed width/height against
// kMaxImageSidePx (so a hostile header cannot make the decoder allocate gigabytes), the chunk
// structure up to IEND (a truncated file is reported as such instead of being decoded partially),
// then bit depth and channel count. Failures throw InputError(path, field, problem) with field one
// of "PNG header", "image size", "pixel format", "PNG data".
#include <cstdint>
#include <filesystem>
#include <vector>

#include "tasc/scene/scene.hpp"

namespace tasc {

struct PngHeader {
  int width_px = 0, height_px = 0;
  int bit_depth = 0;   // 1, 2, 4, 8 or 16
  int color_type = 0;  // 0 gray, 2 RGB, 3 palette, 4 gray+alpha, 6 RGBA
};

// Checks signature, IHDR, size limits and the chunk structure of a PNG held in memory.
PngHeader check_png_structure(const std::vector<std::uint8_t>& bytes,
                              const std::filesystem::path& source);

RgbImage read_png_rgb(const std::filesystem::path& path);  // 8-bit, 3 channels
DepthImage read_png_depth(
    const std::filesystem::path& path);  // 16-bit, 1 channel (depth_scale untouched)
// 8-bit, 1 channel; returns the raw values (callers map non-zero to 1).
std::vector<std::uint8_t> read_png_gray8(const std::filesystem::path& path, int* width_px,
                                         int* height_px);
// 16-bit, 1 channel (labels.png).
std::vector<std::uint16_t> read_png_gray16(const std::filesystem::path& path, int* width_px,
                                           int* height_px);

// Writers: encode with libpng (image_codec.hpp) and write atomically. OutputError on failure.
void write_png_rgb(const std::filesystem::path& path, const RgbImage& image);
void write_png_gray8(const std::filesystem::path& path, int width_px, int height_px,
                     const std::vector<std::uint8_t>& pixels);
void write_png_gray16(const std::filesystem::path& path, int width_px, int height_px,
                      const std::vector<std::uint16_t>& pixels);

}  // namespace tasc
