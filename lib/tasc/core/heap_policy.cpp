#include "tasc/core/heap_policy.hpp"

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#if defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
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

const char* to_string(HugePages pages) {
  switch (pages) {
    case HugePages::kAdvised:
      return "advised";
    case HugePages::kKernelAlways:
      return "kernel-always";
    case HugePages::kKernelNever:
      return "kernel-never";
    case HugePages::kUnavailable:
      return "unavailable";
    case HugePages::kNotSet:
      return "not-set";
  }
  return "unknown";
}

namespace {

std::atomic<HeapPolicy> g_in_effect{HeapPolicy::kNotSet};
std::atomic<HugePages> g_huge_pages{HugePages::kNotSet};

// Records a call's answer; applied thresholds stay in effect whatever a later call answers.
HeapPolicy record(HeapPolicy answer) {
  HeapPolicy before = g_in_effect.load();
  while (before != HeapPolicy::kApplied && !g_in_effect.compare_exchange_weak(before, answer)) {
  }
  return answer;
}

#if defined(__GLIBC__)
// The kernel's transparent huge page settings (Documentation/admin-guide/mm/transhuge.rst).
constexpr const char* kThpEnabledPath = "/sys/kernel/mm/transparent_hugepage/enabled";
constexpr const char* kThpPageSizePath = "/sys/kernel/mm/transparent_hugepage/hpage_pmd_size";

std::string first_line(const char* path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

// The kernel's mode is the bracketed word of its `enabled` line ("always [madvise] never").
// In madvise mode: the top pad set, one block from the heap under the mmap threshold (which grows
// the top by the pad when it is short), and the whole 2 MiB pages from that block to the program
// break advised; the block is freed into the top again. Nothing is touched: no page is resident
// that was not before. Later growths of the heap are not advised (the first grounding's is).
HugePages advise_huge_pages() {
  const std::string mode = first_line(kThpEnabledPath);
  if (mode.find("[never]") != std::string::npos) return HugePages::kKernelNever;
  if (mode.find("[always]") != std::string::npos) return HugePages::kKernelAlways;
  if (mode.find("[madvise]") == std::string::npos) return HugePages::kUnavailable;
  const std::string size_text = first_line(kThpPageSizePath);
  const std::uintptr_t page = std::strtoull(size_text.c_str(), nullptr, 10);
  if (page == 0 || (page & (page - 1)) != 0) return HugePages::kUnavailable;
  if (mallopt(M_TOP_PAD, static_cast<int>(kHeapTopPadBytes)) != 1) return HugePages::kUnavailable;
  void* block = std::malloc(kHeapMmapThresholdBytes / 2);
  if (block == nullptr) return HugePages::kUnavailable;
  const std::uintptr_t low = (reinterpret_cast<std::uintptr_t>(block) + page - 1) & ~(page - 1);
  const std::uintptr_t high = reinterpret_cast<std::uintptr_t>(sbrk(0)) & ~(page - 1);
  // The block lies below the program break when the main heap is brk-grown, as glibc does unless
  // brk fails (then its heap is mapped elsewhere and there is nothing here to advise).
  const bool advised =
      high > low && madvise(reinterpret_cast<void*>(low), high - low, MADV_HUGEPAGE) == 0;
  std::free(block);
  return advised ? HugePages::kAdvised : HugePages::kUnavailable;
}
#endif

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
  if (!mmap_set || !trim_set) return HeapPolicy::kRejected;
  g_huge_pages.store(advise_huge_pages());
  return HeapPolicy::kApplied;
#else
  return HeapPolicy::kNotGlibc;
#endif
}

}  // namespace

HeapPolicy keep_freed_heap_memory() { return record(decide()); }

HeapPolicy heap_policy_in_effect() { return g_in_effect.load(); }

HugePages huge_pages_in_effect() { return g_huge_pages.load(); }

}  // namespace tasc
