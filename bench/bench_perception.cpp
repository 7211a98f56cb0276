// Geometric grounding of one 640x480 synthetic frame (oblique view, ten objects, sensor noise).
// Run: build/bench/bench_perception  (single-threaded: the grounding itself uses one core).
#include <benchmark/benchmark.h>

#include "tasc/perception/grounding.hpp"
#include "tasc/synth/generate.hpp"

namespace {

const tasc::Scene& frame(const std::string& view) {
  static std::map<std::string, tasc::Scene> cache;
  auto it = cache.find(view);
  if (it == cache.end()) {
    tasc::SynthOptions o;
    o.seed = 7;
    o.n_objects = 10;
    o.camera.view = view;
    o.camera.width_px = 640;
    o.camera.height_px = 480;
    o.threads = 1;
    it = cache.emplace(view, tasc::generate_synthetic_scene(o, "bench").scene).first;
  }
  return it->second;
}

void BM_GeometricGrounding(benchmark::State& state, const std::string& view) {
  const tasc::Scene& s = frame(view);
  std::size_t n = 0;
  for (auto _ : state) {
    const tasc::GroundingResult r = tasc::ground_objects(s, {});
    n = r.objects.size();
    benchmark::DoNotOptimize(n);
  }
  state.counters["objects"] = static_cast<double>(n);
}
BENCHMARK_CAPTURE(BM_GeometricGrounding, top_640x480, std::string("top"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GeometricGrounding, oblique_640x480, std::string("oblique"))->Unit(benchmark::kMillisecond);

}  // namespace
