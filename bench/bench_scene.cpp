// Scene module benchmarks: back-projection of a 640 x 480 depth image and a scene folder round
// trip (PNG encode/decode dominates).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "tasc/scene/point_cloud.hpp"
#include "tasc/scene/scene_io.hpp"

namespace {

tasc::Scene make_scene(int w, int h) {
  tasc::Scene s;
  s.id = "bench";
  s.camera.width_px = w;
  s.camera.height_px = h;
  s.camera.K << 600.0, 0.0, (w - 1) / 2.0, 0.0, 600.0, (h - 1) / 2.0, 0.0, 0.0, 1.0;
  s.rgb.width_px = s.depth.width_px = w;
  s.rgb.height_px = s.depth.height_px = h;
  s.rgb.rgb.resize(static_cast<std::size_t>(w) * h * 3);
  s.depth.raw.resize(static_cast<std::size_t>(w) * h);
  for (std::size_t i = 0; i < s.depth.raw.size(); ++i) {
    s.depth.raw[i] = static_cast<std::uint16_t>(i % 97 == 0 ? 0 : 700 + i % 500);
    s.rgb.rgb[3 * i] = static_cast<std::uint8_t>(i);
  }
  return s;
}

void BM_DepthToCloud(benchmark::State& state) {
  const tasc::Scene s = make_scene(640, 480);
  tasc::DepthToCloudOptions o;
  o.organized = state.range(0) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(tasc::depth_to_cloud(s, o));
  state.SetItemsProcessed(state.iterations() * 640 * 480);
}
BENCHMARK(BM_DepthToCloud)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_WriteLoadScene(benchmark::State& state) {
  const tasc::Scene s = make_scene(640, 480);
  const auto dir = std::filesystem::temp_directory_path() / "tasc-bench-scene";
  tasc::WriteSceneOptions o;
  o.overwrite = true;
  for (auto _ : state) {
    tasc::write_scene(s, dir, o);
    benchmark::DoNotOptimize(tasc::load_scene(dir));
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_WriteLoadScene)->Unit(benchmark::kMillisecond);

}  // namespace
