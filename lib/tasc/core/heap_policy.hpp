// Process-wide heap policy for the tasc binaries (the CLI and the benchmarks; the library never
// sets it: it is the application's choice, as the Linux Foundation real-time wiki's memory
// guidance fixes glibc's trim and mmap behaviour at start-up).
//
// Why: one grounding allocates and frees ~10 MB of image-sized buffers. With glibc's default
// dynamic thresholds, buffers over the mmap threshold are mapped and unmapped per call, and the
// heap top is trimmed back to the kernel whenever its free tail passes the trim threshold; the
// next call faults the same pages in again. On the session-17 VM that was ~2.4 K page faults per
// `table_a` grounding and 59 or 86 ms from one run to the next (docs/perception.md, "Speed,
// session 17: the heap policy"). Fixed thresholds keep freed memory in the process for the next
// call.
#pragma once

#include <cstddef>

namespace tasc {

// Blocks under this size come from the heap (glibc's largest dynamic mmap threshold on 64-bit,
// DEFAULT_MMAP_THRESHOLD_MAX): a frame's buffers stay there. Larger ones are mapped on their own
// unless a free chunk or the heap's top already holds them.
inline constexpr std::size_t kHeapMmapThresholdBytes = std::size_t{32} << 20;
// The free tail of a heap (per malloc arena: a threaded process can keep this much in each) is
// given back to the kernel only beyond this.
inline constexpr std::size_t kHeapTrimThresholdBytes = std::size_t{512} << 20;

enum class HeapPolicy {
  kApplied,       // the two thresholds above are set
  kUserTunables,  // the user set malloc (GLIBC_TUNABLES' glibc.malloc.*, or one of
                  // kUserMallocVariables): the user's choice is kept
  kNotGlibc,      // another C library: nothing to set
  kRejected,      // mallopt refused a value (also under ASan, whose allocator is not glibc's)
  kNotSet,        // keep_freed_heap_memory was never called (a program of the library's user)
};
const char* to_string(HeapPolicy policy);

// The environment variables through which glibc 2.36 also takes these settings (mallopt would
// overwrite them).
inline constexpr const char* kUserMallocVariables[] = {
    "MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_", "MALLOC_MMAP_MAX_"};

// With the thresholds applied, the heap's top also grows this much past each request (M_TOP_PAD),
// so the first growth after start-up holds a grounding's buffers (~30 MB touched by the first
// 640x480 frame) and is advised for transparent huge pages at once (below).
inline constexpr std::size_t kHeapTopPadBytes = std::size_t{64} << 20;

// Transparent huge pages for the heap. The first grounding in a process faults its buffers in
// page by page: ~7 K faults of 4 KiB on `table_e`, about 40 % of that call's time on the
// session-19 VM (docs/perception.md, "The first grounding in a process"). With the heap's top
// advised (madvise MADV_HUGEPAGE, as glibc's own glibc.malloc.hugetlb=1 does), 2 MiB pages
// serve it. Only what the kernel's `madvise` mode needs is done; the answers do not depend on it.
enum class HugePages {
  kAdvised,       // the heap's top, grown by kHeapTopPadBytes, is advised for huge pages
  kKernelAlways,  // the kernel gives every anonymous mapping huge pages already
  kKernelNever,   // transparent huge pages are off in the kernel
  kUnavailable,   // no transparent huge pages here (no sysfs entry) or madvise refused
  kNotSet,        // the thresholds were not applied (the user's malloc setting, not glibc, ASan)
};
const char* to_string(HugePages pages);

// Sets the two thresholds (mallopt) unless the user set malloc (kUserTunables), and when they are
// set, the top pad and the huge-page advice. Call once, first thing in main(), before threads
// start.
HeapPolicy keep_freed_heap_memory();

// What this process runs with, for the records that carry timings (build-graph's run.json, the
// benchmarks' context): kApplied once a call applied the thresholds (a later call cannot undo
// them), else the last call's answer, kNotSet before any call.
HeapPolicy heap_policy_in_effect();

// The huge-page answer of the call that applied the thresholds (kNotSet before, or when none did).
HugePages huge_pages_in_effect();

}  // namespace tasc
