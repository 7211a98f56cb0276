// Grasp benchmarks: one grasp selection (choose_least_rotation over K = 5 candidates plus their
// jaw flips; target < 50 us), the whole thinning + flips + choice from 60 sampled grasps, the
// antipodal sampler on a mug cloud (and as scene preparation calls it, on five categories), and the
// FR3 IK filter (grasp + pre-grasp) on 10 candidates.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "support/surface_samples.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/grasp/grasp.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/synth/object_library.hpp"

namespace {

// Area-weighted surface samples of a nominal object standing on the table at (0.5, 0).
struct BenchObject {
  Eigen::Matrix3Xd points_world;
};

BenchObject make_cloud(const std::string& category, int n) {
  const tasc::ObjectInstance o = tasc::make_nominal_object(category);
  const tasc::TriangleMesh mesh = o.mesh.transformed(
      tasc::make_pose(Eigen::Matrix3d(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ())),
                      Eigen::Vector3d(0.5, 0.0, o.size_m(2) / 2)));
  BenchObject b;
  b.points_world = tasc::test::sample_surface(mesh, n, 5);
  return b;
}

const std::vector<tasc::GraspCandidate>& mug_grasps() {
  static const std::vector<tasc::GraspCandidate> g = [] {
    const BenchObject mug = make_cloud("mug", 3000);
    tasc::AntipodalOptions options;
    options.max_grasps = 60;
    return tasc::sample_antipodal_grasps(mug.points_world, mug.points_world, tasc::SupportPlane{},
                                         options, 1);
  }();
  return g;
}

std::vector<Eigen::Matrix3d> eef_rotations(int n) {
  tasc::Rng rng(9);
  std::vector<Eigen::Matrix3d> r;
  for (int i = 0; i < n; ++i)
    r.push_back(Eigen::Quaterniond(rng.normal(), rng.normal(), rng.normal(), rng.normal())
                    .normalized()
                    .toRotationMatrix());
  return r;
}

void BM_GraspSelection_K5PlusFlips(benchmark::State& state) {
  const auto candidates = tasc::with_jaw_flips(tasc::farthest_point_subset(mug_grasps(), 5, 1));
  const auto rotations = eef_rotations(64);
  std::size_t k = 0;
  for (auto _ : state) {
    const tasc::GraspChoice c = tasc::choose_least_rotation(candidates, rotations[k++ & 63]);
    benchmark::DoNotOptimize(c);
  }
  state.counters["candidates"] = static_cast<double>(candidates.size());
}
BENCHMARK(BM_GraspSelection_K5PlusFlips);

void BM_ThinFlipChoose_From60(benchmark::State& state) {
  const auto& grasps = mug_grasps();
  const auto rotations = eef_rotations(64);
  std::size_t k = 0;
  for (auto _ : state) {
    const auto candidates = tasc::with_jaw_flips(tasc::farthest_point_subset(grasps, 5, 1));
    const tasc::GraspChoice c = tasc::choose_least_rotation(candidates, rotations[k++ & 63]);
    benchmark::DoNotOptimize(c);
  }
  state.counters["input_grasps"] = static_cast<double>(grasps.size());
}
BENCHMARK(BM_ThinFlipChoose_From60);

void BM_AntipodalSampling(benchmark::State& state) {
  const BenchObject cloud = make_cloud(state.range(0) == 0 ? "mug" : "can", 3000);
  tasc::AntipodalOptions options;
  options.max_grasps = 60;
  std::size_t n = 0;
  for (auto _ : state) {
    const auto g = tasc::sample_antipodal_grasps(cloud.points_world, cloud.points_world,
                                                 tasc::SupportPlane{}, options, 1);
    n = g.size();
    benchmark::DoNotOptimize(g.data());
  }
  state.SetLabel(state.range(0) == 0 ? "mug, 3000 points" : "can, 3000 points");
  state.counters["grasps"] = static_cast<double>(n);
}
BENCHMARK(BM_AntipodalSampling)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The sampler as replay's scene preparation calls it per object (sim/scene_prep.cpp: default
// options, 2000 attempts, up to 200 grasps), on 1500 points (a masks-grounded object of the
// sim-tasks scenes has 300-3000) of the study's object categories.
void BM_AntipodalSampling_ScenePrep(benchmark::State& state) {
  static const char* const kCategories[] = {"mug", "can", "marker", "banana", "hammer"};
  const char* category = kCategories[state.range(0)];
  const BenchObject cloud = make_cloud(category, 1500);
  tasc::AntipodalOptions options;
  options.max_attempts = 2000;
  std::size_t n = 0;
  for (auto _ : state) {
    const auto g = tasc::sample_antipodal_grasps(cloud.points_world, cloud.points_world,
                                                 tasc::SupportPlane{}, options, 1);
    n = g.size();
    benchmark::DoNotOptimize(g.data());
  }
  state.SetLabel(std::string(category) + ", 1500 points");
  state.counters["grasps"] = static_cast<double>(n);
}
BENCHMARK(BM_AntipodalSampling_ScenePrep)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

void BM_ReachabilityFilter_10(benchmark::State& state) {
  const auto candidates = tasc::with_jaw_flips(tasc::farthest_point_subset(mug_grasps(), 5, 1));
  const tasc::Fr3Model model = tasc::make_fr3_model();
  tasc::ReachabilityOptions options;
  options.check_pregrasp = state.range(0) != 0;
  std::size_t kept = 0;
  for (auto _ : state) {
    const auto r = tasc::reachable_grasps(candidates, model, model.q_home_rad, options);
    kept = r.size();
    benchmark::DoNotOptimize(r.data());
  }
  state.SetLabel(options.check_pregrasp ? "grasp + pre-grasp" : "grasp only");
  state.counters["kept"] = static_cast<double>(kept);
}
BENCHMARK(BM_ReachabilityFilter_10)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace
