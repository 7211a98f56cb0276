// Replay costs: one world step (10 differential-IK substeps + the limit guard), one closed-loop
// trial of each method (keyboard user, marker-mug, 640x480 scene prepared once), and preparing a
// scene (oracle graph on masks + grasp candidates). A 750-trial study costs about 750 trials.
#include <benchmark/benchmark.h>

#include "tasc/sim/collision.hpp"
#include "tasc/sim/replay.hpp"
#include "tasc/sim/user_profile.hpp"
#include "tasc/synth/generate.hpp"
#include "tasc/vlm/provider.hpp"

namespace {

const tasc::Scene& scene_640() {
  static const tasc::Scene s = [] {
    tasc::SynthOptions o;
    o.seed = 201;
    o.task = "marker-mug";
    o.threads = 1;
    return tasc::generate_synthetic_scene(o, "marker-mug-bench").scene;
  }();
  return s;
}

std::unique_ptr<tasc::ReplayScene> prepare() {
  tasc::VlmOptions vo;
  vo.provider = tasc::VlmKind::kOracle;
  const std::shared_ptr<tasc::VlmProvider> vlm = tasc::make_vlm_provider(vo);
  tasc::SceneSetupOptions so;
  so.graph.grounding.segmentation = tasc::Segmentation::kMasks;
  return tasc::prepare_replay_scene(scene_640(), vlm, so);
}

void BM_WorldStep(benchmark::State& state, bool collisions) {
  const auto rs = prepare();
  tasc::WorldOptions wo;
  wo.collisions = collisions;
  tasc::KinematicWorld world(rs->objects, wo);
  tasc::Vector6d twist;
  twist << 0.02, 0.01, -0.01, 0.1, 0.0, 0.05;
  int k = 0;
  for (auto _ : state) {
    if (++k % 200 == 0) world.reset(world.model().q_home_rad);
    benchmark::DoNotOptimize(world.step(twist, tasc::GripperCommand::kNone));
  }
}
BENCHMARK_CAPTURE(BM_WorldStep, collisions_off, false);
// The same with the contact checks (collision.hpp): the hand's and held object's boxes against
// every object's bounds, and the exact tests where they overlap.
BENCHMARK_CAPTURE(BM_WorldStep, collisions_on, true);

// One contact check with the open hand over the marker-mug scene's mug, its fingertips 1 cm
// above the rim: the usual case near an object, decided by the bounds (no tree query).
void BM_ContactCheckAboveTheMug(benchmark::State& state) {
  const auto rs = prepare();
  const tasc::RelationTruth& rel = rs->truth.relations[rs->truth.required.front()];
  int target = -1;
  for (std::size_t i = 0; i < rs->objects.size(); ++i)
    if (rs->objects[i].name == rel.target) target = static_cast<int>(i);
  const tasc::CollisionChecker checker(rs->objects, tasc::CollisionRule{});
  const tasc::ObjectGeometry g =
      tasc::object_geometry(rs->objects[static_cast<std::size_t>(target)]);
  tasc::Pose tcp = tasc::make_pose(Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal()),
                                   g.top_centre_world + Eigen::Vector3d(0, 0, 0.01 + 0.00875));
  for (auto _ : state) benchmark::DoNotOptimize(checker.first_contact(rs->objects, tcp, false, -1));
}
BENCHMARK(BM_ContactCheckAboveTheMug);

void BM_Trial(benchmark::State& state, tasc::MethodId method) {
  static const auto rs = prepare();
  std::uint64_t seed = 0;
  double ticks = 0;
  for (auto _ : state) {
    const tasc::TrialResult r =
        tasc::run_closed_loop_trial(*rs, {"marker-mug", method, rs->id, seed++}, {}, false);
    ticks += r.completion_time_s * 20.0;
    benchmark::DoNotOptimize(r.inputs);
  }
  state.counters["ticks_per_trial"] =
      benchmark::Counter(ticks / static_cast<double>(state.iterations()));
}
BENCHMARK_CAPTURE(BM_Trial, teleop, tasc::MethodId::kTeleop)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Trial, tasc, tasc::MethodId::kTasc)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Trial, maxent_ioc, tasc::MethodId::kMaxentIoc)->Unit(benchmark::kMillisecond);

// A teleop trial of the user fitted to the paper's Teleop row
// (configs/users/paper-sim-fitted.yaml): its trials are longer (think pauses), so a 750-trial study
// costs more than with the defaults.
void BM_TrialFittedUser(benchmark::State& state, tasc::MethodId method) {
  static const auto rs = prepare();
  tasc::ReplayOptions o;
  o.user =
      tasc::load_user_profile(TASC_BENCH_SOURCE_DIR "/configs/users/paper-sim-fitted.yaml").user;
  std::uint64_t seed = 0;
  double ticks = 0;
  for (auto _ : state) {
    const tasc::TrialResult r =
        tasc::run_closed_loop_trial(*rs, {"marker-mug", method, rs->id, seed++}, o, false);
    ticks += r.completion_time_s * 20.0;
    benchmark::DoNotOptimize(r.inputs);
  }
  state.counters["ticks_per_trial"] =
      benchmark::Counter(ticks / static_cast<double>(state.iterations()));
}
BENCHMARK_CAPTURE(BM_TrialFittedUser, teleop, tasc::MethodId::kTeleop)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TrialFittedUser, tasc, tasc::MethodId::kTasc)->Unit(benchmark::kMillisecond);

void BM_PrepareScene(benchmark::State& state) {
  scene_640();
  for (auto _ : state) benchmark::DoNotOptimize(prepare());
}
BENCHMARK(BM_PrepareScene)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
