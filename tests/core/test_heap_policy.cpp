// keep_freed_heap_memory against glibc's own accounting (mallinfo2): a block between the default
// and the fixed mmap threshold comes from the heap and stays in the process when freed; a block
// over the fixed threshold is still mapped on its own; malloc tunables of the user are kept.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/test_support.hpp"
#include "tasc/core/heap_policy.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace {

using tasc::test::kGlibcMallocVariables;
using tasc::test::user_set_malloc;

#if defined(TASC_TEST_ASAN)
constexpr bool kGlibcHeap = false;
#elif defined(__GLIBC__)
constexpr bool kGlibcHeap = true;
#else
constexpr bool kGlibcHeap = false;
#endif

// glibc's first mmap threshold (M_MMAP_THRESHOLD's default, before any dynamic adjustment).
constexpr std::size_t kGlibcDefaultMmapThresholdBytes = std::size_t{128} << 10;

// The policy's answer with `variable` set to `value` for the call (glibc reads both at start-up
// only: setting them here changes nothing in malloc), the variable restored after it.
tasc::HeapPolicy policy_with(const char* variable, const char* value) {
  const char* before = std::getenv(variable);
  const std::string saved = before ? before : "";
  EXPECT_EQ(setenv(variable, value, 1), 0);
  const tasc::HeapPolicy policy = tasc::keep_freed_heap_memory();
  if (before)
    setenv(variable, saved.c_str(), 1);
  else
    unsetenv(variable);
  return policy;
}

TEST(HeapPolicy, KeepsTheUsersMallocSettings) {
  const tasc::HeapPolicy tunables =
      policy_with("GLIBC_TUNABLES", "glibc.malloc.trim_threshold=1048576");
  const tasc::HeapPolicy unrelated_tunable = policy_with("GLIBC_TUNABLES", "glibc.rtld.nns=4");
  std::vector<tasc::HeapPolicy> variables;
  for (const char* variable : kGlibcMallocVariables)
    variables.push_back(policy_with(variable, "65536"));
  if (!kGlibcHeap) GTEST_SKIP() << "not glibc's allocator";
  EXPECT_EQ(tunables, tasc::HeapPolicy::kUserTunables);
  EXPECT_STREQ(tasc::to_string(tunables), "user-tunables");
  for (std::size_t k = 0; k < variables.size(); ++k)
    EXPECT_EQ(variables[k], tasc::HeapPolicy::kUserTunables) << kGlibcMallocVariables[k];
  if (!user_set_malloc()) {
    EXPECT_EQ(unrelated_tunable, tasc::HeapPolicy::kApplied);
  }
}

TEST(HeapPolicy, FrameSizedBlocksStayOnTheHeapAndLargerOnesAreMapped) {
  if (!kGlibcHeap) GTEST_SKIP() << "not glibc's allocator";
#if defined(__GLIBC__) && !defined(TASC_TEST_ASAN)
  if (user_set_malloc()) GTEST_SKIP() << "the user set malloc";
  ASSERT_EQ(tasc::keep_freed_heap_memory(), tasc::HeapPolicy::kApplied);

  // 8 MiB: 64x glibc's first mmap threshold, a quarter of the fixed one (a 640x480 float image is
  // 1.2 MiB, a 1280x720 cloud of doubles 22 MiB).
  const std::size_t frame_bytes = 64 * kGlibcDefaultMmapThresholdBytes;
  ASSERT_LT(frame_bytes, tasc::kHeapMmapThresholdBytes);
  const struct mallinfo2 start = mallinfo2();
  auto* frame = static_cast<char*>(std::malloc(frame_bytes));
  ASSERT_NE(frame, nullptr);
  std::memset(frame, 1, frame_bytes);
  const struct mallinfo2 holding = mallinfo2();
  EXPECT_EQ(holding.hblkhd, start.hblkhd) << "the block was mapped on its own";
  EXPECT_GE(holding.uordblks, start.uordblks + frame_bytes);
  std::free(frame);
  const struct mallinfo2 freed = mallinfo2();
  EXPECT_GE(freed.fordblks, frame_bytes) << "the freed block was given back to the kernel";
  EXPECT_GE(freed.arena, start.arena) << "the heap shrank";

  // Over the fixed threshold: mapped on its own, unmapped when freed, when the heap's top cannot
  // hold it (the top pad leaves up to ~80 MiB free there, mallinfo2's keepcost; a block the top
  // holds comes from it whatever its size). glibc's own dynamic limit is 32 MiB too, so this half
  // checks the value, not that the call was made.
  const std::size_t large_bytes =
      std::max(tasc::kHeapMmapThresholdBytes, mallinfo2().keepcost) + frame_bytes;
  auto* large = static_cast<char*>(std::malloc(large_bytes));
  ASSERT_NE(large, nullptr);
  large[0] = large[large_bytes - 1] = 1;
  EXPECT_GE(mallinfo2().hblkhd, start.hblkhd + large_bytes);
  std::free(large);
  EXPECT_EQ(mallinfo2().hblkhd, start.hblkhd);
#endif
}

// What the records carry (run.json, the benchmarks' context): applied thresholds stay in effect
// after a later call that keeps a user's setting; without glibc's allocator, the last answer.
TEST(HeapPolicy, InEffectIsWhatTheCallsLeft) {
  if (user_set_malloc()) GTEST_SKIP() << "the user set malloc";
  const tasc::HeapPolicy first = tasc::keep_freed_heap_memory();
  EXPECT_EQ(tasc::heap_policy_in_effect(), first);
  const tasc::HeapPolicy kept = policy_with("GLIBC_TUNABLES", "glibc.malloc.check=0");
  EXPECT_EQ(kept, tasc::HeapPolicy::kUserTunables);
  if (kGlibcHeap) {
    EXPECT_EQ(first, tasc::HeapPolicy::kApplied);
    EXPECT_EQ(tasc::heap_policy_in_effect(), tasc::HeapPolicy::kApplied);
  } else {
    EXPECT_EQ(tasc::heap_policy_in_effect(), tasc::HeapPolicy::kUserTunables);
  }
}

// The kernel's transparent huge page mode as its sysfs line shows it: the bracketed word.
std::string kernel_thp_mode() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  std::getline(in, line);
  const std::size_t open = line.find('['), close = line.find(']');
  return open == std::string::npos || close == std::string::npos
             ? std::string()
             : line.substr(open + 1, close - open - 1);
}

// Bytes of the process's heap mappings that the kernel has flagged for huge pages ("hg" among an
// smaps entry's VmFlags: madvise(MADV_HUGEPAGE) took effect there), read from /proc/self/smaps.
std::size_t heap_bytes_advised_for_huge_pages() {
  std::ifstream in("/proc/self/smaps");
  std::string line;
  std::size_t advised = 0, size = 0;
  bool heap = false;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string first;
    fields >> first;
    if (first.find('-') != std::string::npos && first.find(':') == std::string::npos) {
      unsigned long long lo = 0, hi = 0;
      std::sscanf(first.c_str(), "%llx-%llx", &lo, &hi);
      size = static_cast<std::size_t>(hi - lo);
      heap = line.find("[heap]") != std::string::npos;
    } else if (first == "VmFlags:" && heap) {
      for (std::string flag; fields >> flag;)
        if (flag == "hg") advised += size;
    }
  }
  return advised;
}

// In the kernel's madvise mode the heap's top is advised: the kernel's own record (smaps) shows
// at least the block the call took from the heap as huge-page memory. In the other modes there is
// nothing to do, and the answer says which.
TEST(HeapPolicy, AdvisesTheHeapForHugePagesInTheKernelsMadviseMode) {
  if (!kGlibcHeap) GTEST_SKIP() << "not glibc's allocator";
  if (user_set_malloc()) GTEST_SKIP() << "the user set malloc";
  ASSERT_EQ(tasc::keep_freed_heap_memory(), tasc::HeapPolicy::kApplied);
  const std::string mode = kernel_thp_mode();
  const tasc::HugePages pages = tasc::huge_pages_in_effect();
  if (mode == "never") {
    EXPECT_EQ(pages, tasc::HugePages::kKernelNever);
  } else if (mode == "always") {
    EXPECT_EQ(pages, tasc::HugePages::kKernelAlways);
  } else if (mode == "madvise") {
    EXPECT_EQ(pages, tasc::HugePages::kAdvised);
    // The advised range runs from the block (half the mmap threshold) to the program break, in
    // whole huge pages: two pages at most are lost to the rounding at its ends.
    constexpr std::size_t kLargestHugePageBytes = std::size_t{2} << 20;
    EXPECT_GE(heap_bytes_advised_for_huge_pages(),
              tasc::kHeapMmapThresholdBytes / 2 - 2 * kLargestHugePageBytes);
  } else {
    EXPECT_EQ(pages, tasc::HugePages::kUnavailable) << "mode '" << mode << "'";
  }
}

// Every value of a closed set has a name of its own, none of them to_string's fallback.
template <typename Enum, std::size_t N>
void expect_distinct_names(const Enum (&all)[N]) {
  std::set<std::string> names;
  for (const Enum value : all) names.insert(tasc::to_string(value));
  EXPECT_EQ(names.size(), N);
  EXPECT_EQ(names.count("unknown"), 0u);
}

TEST(HeapPolicy, EveryHugePagesAnswerHasItsOwnName) {
  const tasc::HugePages all[] = {tasc::HugePages::kAdvised, tasc::HugePages::kKernelAlways,
                                 tasc::HugePages::kKernelNever, tasc::HugePages::kUnavailable,
                                 tasc::HugePages::kNotSet};
  expect_distinct_names(all);
}

TEST(HeapPolicy, EveryPolicyHasItsOwnName) {
  const tasc::HeapPolicy all[] = {tasc::HeapPolicy::kApplied, tasc::HeapPolicy::kUserTunables,
                                  tasc::HeapPolicy::kNotGlibc, tasc::HeapPolicy::kRejected,
                                  tasc::HeapPolicy::kNotSet};
  expect_distinct_names(all);
}

}  // namespace
