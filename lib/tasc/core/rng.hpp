#pragma once
// Seeded random numbers that are identical on every platform and standard library:
// std::mt19937_64's sequence is fixed by the standard, but std::*_distribution are not, so the
// transforms to uniform/normal values are our own.
#include <cstdint>
#include <random>

namespace tasc {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(mix(seed)) {}

  // An independent stream for sub-task `stream` (e.g. trial index), stable whatever order
  // the sub-tasks run in, so results do not depend on the thread count.
  Rng fork(std::uint64_t stream) const { return Rng(mix(seed_of_engine() ^ mix(stream + 1))); }

  std::uint64_t next_u64() { return engine_(); }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [lo, hi] (inclusive), unbiased (rejection sampling).
  std::int64_t uniform_int(std::int64_t lo, std::int64_t hi);
  // Standard normal by the Marsaglia polar method (pairs cached).
  double normal();
  double normal(double mean, double stddev) { return mean + stddev * normal(); }
  bool bernoulli(double p) { return uniform() < p; }

 private:
  static std::uint64_t mix(std::uint64_t x);  // splitmix64 finaliser
  std::uint64_t seed_of_engine() const;
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace tasc
