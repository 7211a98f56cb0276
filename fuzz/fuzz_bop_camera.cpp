// BOP scene_camera.json (read_bop_camera, lib/tasc/scene/scene_io): lowest id, then id "1".
#include "fuzz_support.hpp"
#include "tasc/scene/scene_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto p = tasc::fuzz::write_input("scene_camera.json", data, size);
  tasc::fuzz::expect_clean([&] { (void)tasc::read_bop_camera(p, 640, 480); });
  tasc::fuzz::expect_clean([&] { (void)tasc::read_bop_camera(p, 640, 480, "1"); });
  return 0;
}
