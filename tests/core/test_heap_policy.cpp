// keep_freed_heap_memory against glibc's own accounting (mallinfo2): a block between the default
// and the fixed mmap threshold comes from the heap and stays in the process when freed; a block
// over the fixed threshold is still mapped on its own; malloc tunables of the user are kept.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <iterator>
#include <set>
#include <string>

#include "tasc/core/heap_policy.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kGlibcHeap = false;  // ASan's allocator replaces glibc's: mallopt is not its policy
#elif defined(__GLIBC__)
constexpr bool kGlibcHeap = true;
#else
constexpr bool kGlibcHeap = false;
#endif

// glibc's first mmap threshold (M_MMAP_THRESHOLD's default, before any dynamic adjustment).
constexpr std::size_t kGlibcDefaultMmapThresholdBytes = std::size_t{128} << 10;

TEST(HeapPolicy, KeepsTheUsersMallocTunables) {
  const char* before = std::getenv("GLIBC_TUNABLES");
  const std::string saved = before ? before : "";
  // Tunables are read at start-up only: setting the variable here changes nothing in malloc.
  ASSERT_EQ(setenv("GLIBC_TUNABLES", "glibc.malloc.trim_threshold=1048576", 1), 0);
  const tasc::HeapPolicy with_tunables = tasc::keep_freed_heap_memory();
  if (before)
    setenv("GLIBC_TUNABLES", saved.c_str(), 1);
  else
    unsetenv("GLIBC_TUNABLES");
  if (!kGlibcHeap) GTEST_SKIP() << "not glibc's allocator";
  EXPECT_EQ(with_tunables, tasc::HeapPolicy::kUserTunables);
  EXPECT_STREQ(tasc::to_string(with_tunables), "user-tunables");
}

TEST(HeapPolicy, FrameSizedBlocksStayOnTheHeapAndLargerOnesAreMapped) {
  if (!kGlibcHeap) GTEST_SKIP() << "not glibc's allocator";
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables && std::strstr(tunables, "glibc.malloc.")) GTEST_SKIP() << "user malloc tunables set";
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

  // Over the fixed threshold: mapped on its own, unmapped when freed.
  const std::size_t large_bytes = tasc::kHeapMmapThresholdBytes + frame_bytes;
  auto* large = static_cast<char*>(std::malloc(large_bytes));
  ASSERT_NE(large, nullptr);
  large[0] = large[large_bytes - 1] = 1;
  EXPECT_GE(mallinfo2().hblkhd, start.hblkhd + large_bytes);
  std::free(large);
  EXPECT_EQ(mallinfo2().hblkhd, start.hblkhd);
#endif
}

TEST(HeapPolicy, EveryPolicyHasItsOwnName) {
  const tasc::HeapPolicy all[] = {tasc::HeapPolicy::kApplied, tasc::HeapPolicy::kUserTunables,
                                  tasc::HeapPolicy::kNotGlibc, tasc::HeapPolicy::kRejected};
  std::set<std::string> names;
  for (const auto policy : all) names.insert(tasc::to_string(policy));
  EXPECT_EQ(names.size(), std::size(all));
  EXPECT_EQ(names.count("unknown"), 0u);
}

}  // namespace
