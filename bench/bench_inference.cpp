// Belief update over 10 candidate goals, one alignment solve (closed form, 2 and 3 constraints)
// and one rotation-assist command: the per-tick costs of TASC's online stages.
#include <benchmark/benchmark.h>

#include "tasc/assist/alignment.hpp"
#include "tasc/assist/rotation_assist.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/inference/belief.hpp"

namespace {

void BM_BeliefUpdate10(benchmark::State& state) {
  tasc::Rng r(1);
  std::vector<Eigen::Vector3d> goals;
  for (int g = 0; g < 10; ++g)
    goals.emplace_back(r.uniform(0.3, 0.7), r.uniform(-0.3, 0.3), r.uniform(0.0, 0.1));
  tasc::BeliefFilter f(tasc::BeliefOptions::ours());
  Eigen::Vector3d p(0.5, 0.0, 0.3);
  f.reset(goals, p);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(6);
  u << 0.3, -0.2, -0.5, 0, 0, 0;
  for (auto _ : state) {
    f.update(p, u);
    benchmark::DoNotOptimize(f.log_belief().data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_BeliefUpdate10);

void BM_AlignmentSolve(benchmark::State& state) {
  tasc::Rng r(2);
  const Eigen::Matrix3d A = tasc::so3_exp(Eigen::Vector3d(0.3, 0.2, -0.4)),
                        B = tasc::so3_exp(Eigen::Vector3d(-1, 0.5, 0.1));
  std::vector<tasc::AlignmentTerm> terms;
  for (int k = 0; k < state.range(0); ++k) {
    tasc::AlignmentTerm t;
    t.a = A.col(k);
    t.b = B.col((k + 1) % 3);
    t.sign = k % 2 ? -1 : 1;
    terms.push_back(t);
  }
  for (auto _ : state) {
    auto res = tasc::solve_alignment(terms);
    benchmark::DoNotOptimize(res.rotation.data());
  }
}
BENCHMARK(BM_AlignmentSolve)->Arg(1)->Arg(2)->Arg(3);

void BM_RotationAssist(benchmark::State& state) {
  const Eigen::Matrix3d R = tasc::so3_exp(Eigen::Vector3d(0.1, 0.2, 0.3)),
                        T = tasc::so3_exp(Eigen::Vector3d(-0.5, 1.0, 0.2));
  for (auto _ : state) {
    auto w = tasc::rotation_assist(R, T, true, 1.0);
    benchmark::DoNotOptimize(w.data());
  }
}
BENCHMARK(BM_RotationAssist);

}  // namespace
