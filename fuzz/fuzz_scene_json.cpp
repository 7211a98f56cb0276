// scene.json through load_scene (lib/tasc/scene/scene_io): the input replaces scene.json of a copy
// of the valid fixture folder (tests/data/scenes-bad/valid: 32x24 RGB, depth, two masks).
#include "fuzz_support.hpp"
#include "tasc/scene/scene_io.hpp"

namespace {
const std::filesystem::path& scene_folder() {
  static const std::filesystem::path dir = [] {
    namespace fs = std::filesystem;
    const fs::path d = tasc::fuzz::scratch_dir() / "scene";
    fs::copy(fs::path(TASC_SOURCE_DIR) / "tests/data/scenes-bad/valid", d,
             fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    return d;
  }();
  return dir;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path folder = scene_folder();
  {
    std::ofstream out(folder / "scene.json", std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  tasc::fuzz::expect_clean([&] { (void)tasc::load_scene(folder); });
  return 0;
}
