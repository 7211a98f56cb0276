#include "tasc/core/heap_policy.hpp"

#include <atomic>
#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace tasc {

const char* to_string(HeapPolicy policy) {
  switch (policy) {
    case HeapPolicy::kApplied:
      return "applied";
    case HeapPolicy::kUserTunables:
      return "user-tunables";
    case HeapPolicy::kNotGlibc:
      return "not-glibc";
    case HeapPolicy::kRejected:
      return "rejected";
    case HeapPolicy::kNotSet:
      return "not-set";
  }
  return "unknown";
}

namespace {

std::atomic<HeapPolicy> g_in_effect{HeapPolicy::kNotSet};

// Records a call's answer; applied thresholds stay in effect whatever a later call answers.
HeapPolicy record(HeapPolicy answer) {
  HeapPolicy before = g_in_effect.load();
  while (before != HeapPolicy::kApplied && !g_in_effect.compare_exchange_weak(before, answer)) {
  }
  return answer;
}

HeapPolicy decide() {
#if defined(__GLIBC__)
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables != nullptr && std::strstr(tunables, "glibc.malloc.") != nullptr)
    return HeapPolicy::kUserTunables;
  for (const char* variable : kUserMallocVariables)
    if (std::getenv(variable) != nullptr) return HeapPolicy::kUserTunables;
  // Setting either threshold also turns glibc's dynamic adjustment off, so both are set: the trim
  // threshold alone leaves the mmap threshold at its 128 KiB start, every frame buffer mapped and
  // unmapped per call (`bench_perception --benchmark_filter='RealCapture/table_a$'
  // --benchmark_min_time=1` on the session-17 VM: 73.6 K page faults, against 29-34 K with the
  // defaults and 14 K with both set).
  const bool mmap_set = mallopt(M_MMAP_THRESHOLD, static_cast<int>(kHeapMmapThresholdBytes)) == 1;
  const bool trim_set = mallopt(M_TRIM_THRESHOLD, static_cast<int>(kHeapTrimThresholdBytes)) == 1;
  return mmap_set && trim_set ? HeapPolicy::kApplied : HeapPolicy::kRejected;
#else
  return HeapPolicy::kNotGlibc;
#endif
}

}  // namespace

HeapPolicy keep_freed_heap_memory() { return record(decide()); }

HeapPolicy heap_policy_in_effect() { return g_in_effect.load(); }

}  // namespace tasc
