// Plain intrinsics JSON (read_plain_intrinsics, lib/tasc/scene/scene_io).
#include "fuzz_support.hpp"
#include "tasc/scene/scene_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto p = tasc::fuzz::write_input("intrinsics.json", data, size);
  tasc::fuzz::expect_clean([&] { (void)tasc::read_plain_intrinsics(p); });
  return 0;
}
