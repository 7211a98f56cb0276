// FR3 kinematics benchmarks: FK + Jacobian, one damped-least-squares step, one full IK.
// Targets (Release, this machine): FK + Jacobian and the DLS step each under 2 us.
#include <benchmark/benchmark.h>

#include <vector>

#include "tasc/core/rng.hpp"
#include "tasc/robot/differential_ik.hpp"
#include "tasc/robot/fr3_model.hpp"
#include "tasc/robot/inverse_kinematics.hpp"
#include "tasc/robot/kinematics.hpp"

namespace {

std::vector<tasc::Vector7d> configurations(const tasc::Fr3Model& model, int n) {
  tasc::Rng rng(42);
  std::vector<tasc::Vector7d> qs(static_cast<std::size_t>(n));
  for (auto& q : qs)
    for (int i = 0; i < 7; ++i)
      q(i) = rng.uniform(model.limits.q_min_rad(i), model.limits.q_max_rad(i));
  return qs;
}

void BM_FkJacobian(benchmark::State& state) {
  const tasc::Fr3Model model = tasc::make_fr3_model();
  const auto qs = configurations(model, 256);
  tasc::Fr3Data data;
  std::size_t k = 0;
  for (auto _ : state) {
    const tasc::Jacobian6x7& J = tasc::compute_tcp_jacobian(model, qs[k++ & 255], data);
    benchmark::DoNotOptimize(J.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_FkJacobian);

void BM_DlsStep(benchmark::State& state) {
  const tasc::Fr3Model model = tasc::make_fr3_model();
  const auto qs = configurations(model, 256);
  const tasc::DifferentialIkOptions options;
  tasc::Fr3Data data;
  tasc::Vector6d twist;
  twist << 0.05, -0.02, 0.01, 0.1, 0.0, -0.05;
  std::size_t k = 0;
  for (auto _ : state) {
    const tasc::DifferentialIkStep s =
        tasc::differential_ik_step(model, qs[k++ & 255], twist, 0.001, options, data);
    benchmark::DoNotOptimize(s.qdot_rad_s.data());
  }
}
BENCHMARK(BM_DlsStep);

void BM_FullIk(benchmark::State& state) {
  const tasc::Fr3Model model = tasc::make_fr3_model();
  const auto qs = configurations(model, 64);
  tasc::Fr3Data data;
  std::vector<tasc::Pose> targets;
  for (const auto& q : qs) targets.push_back(tasc::forward_kinematics(model, q, data));
  std::size_t k = 0;
  for (auto _ : state) {
    const tasc::InverseKinematicsResult r =
        tasc::solve_inverse_kinematics(model, targets[k++ & 63], model.q_home_rad);
    benchmark::DoNotOptimize(r.q_rad.data());
  }
}
BENCHMARK(BM_FullIk)->Unit(benchmark::kMicrosecond);

}  // namespace
