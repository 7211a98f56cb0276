// Synthetic dataset manifests (read_synth_manifest, lib/tasc/synth); parsing only, no rendering.
#include "fuzz_support.hpp"
#include "tasc/synth/generate.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto p = tasc::fuzz::write_input("manifest.json", data, size);
  tasc::fuzz::expect_clean([&] { (void)tasc::read_synth_manifest(p); });
  return 0;
}
