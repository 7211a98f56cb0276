// Synthetic generator costs: object meshes, placement, ray casting (per resolution and thread
// count), the whole scene with noise.
#include <benchmark/benchmark.h>

#include "tasc/synth/generate.hpp"

namespace {

std::vector<tasc::SceneObject> task_objects() {
  tasc::SynthOptions o;
  o.task = "banana-plate";
  o.camera.width_px = 32;
  o.camera.height_px = 24;
  return tasc::generate_synthetic_scene(o, "b").objects;
}

void BM_MakeObjects(benchmark::State& state) {
  tasc::Rng rng(1);
  for (auto _ : state)
    for (const auto& c : tasc::object_categories())
      benchmark::DoNotOptimize(tasc::make_object(c, rng));
}
BENCHMARK(BM_MakeObjects);

void BM_PlaceTenObjects(benchmark::State& state) {
  tasc::Rng shapes(2);
  std::vector<tasc::ObjectInstance> objects;
  for (int i = 0; i < 10; ++i)
    objects.push_back(tasc::make_object(tasc::object_categories()[i], shapes));
  std::uint64_t seed = 0;
  for (auto _ : state) {
    tasc::Rng rng(seed++);
    benchmark::DoNotOptimize(tasc::place_objects(objects, {}, rng));
  }
}
BENCHMARK(BM_PlaceTenObjects);

// Arguments: width (height = 3/4 width), threads.
void BM_RenderView(benchmark::State& state) {
  const auto objects = task_objects();
  tasc::SynthCameraOptions c;
  c.width_px = static_cast<int>(state.range(0));
  c.height_px = c.width_px * 3 / 4;
  const tasc::CameraModel cam = tasc::make_synth_camera(c);
  tasc::RenderOptions r;
  r.threads = static_cast<unsigned>(state.range(1));
  for (auto _ : state) benchmark::DoNotOptimize(tasc::render_view(objects, cam, r));
  state.SetItemsProcessed(state.iterations() * c.width_px * c.height_px);
}
BENCHMARK(BM_RenderView)
    ->Args({160, 1})
    ->Args({640, 1})
    ->Args({640, 2})
    ->Unit(benchmark::kMillisecond);

void BM_GenerateScene(benchmark::State& state) {
  tasc::SynthOptions o;
  o.n_objects = static_cast<int>(state.range(0));
  o.threads = 1;
  std::uint64_t seed = 0;
  for (auto _ : state) {
    o.seed = seed++;
    benchmark::DoNotOptimize(tasc::generate_synthetic_scene(o, "s"));
  }
}
BENCHMARK(BM_GenerateScene)->Arg(3)->Arg(10)->Unit(benchmark::kMillisecond);

}  // namespace
