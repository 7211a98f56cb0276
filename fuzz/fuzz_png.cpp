// PNG loading path (lib/tasc/scene/png_io): the structure check on the bytes in memory, then all
// four readers (RGB, depth, 8-bit mask, 16-bit labels) on the same bytes as a file, so that
// OpenCV only ever decodes what passed the header, size and chunk checks.
#include <vector>

#include "fuzz_support.hpp"
#include "tasc/scene/png_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::uint8_t> bytes(data, data + size);
  bool structure_ok = false;
  tasc::fuzz::expect_clean([&] {
    (void)tasc::check_png_structure(bytes, "fuzz.png");
    structure_ok = true;
  });
  if (!structure_ok) return 0;  // the readers run the same check first
  const auto p = tasc::fuzz::write_input("image.png", data, size);
  int w = 0, h = 0;
  tasc::fuzz::expect_clean([&] { (void)tasc::read_png_rgb(p); });
  tasc::fuzz::expect_clean([&] { (void)tasc::read_png_depth(p); });
  tasc::fuzz::expect_clean([&] { (void)tasc::read_png_gray8(p, &w, &h); });
  tasc::fuzz::expect_clean([&] { (void)tasc::read_png_gray16(p, &w, &h); });
  return 0;
}
