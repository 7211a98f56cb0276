// cpu::use_avx2() against the kernel's own CPU flags (/proc/cpuinfo), and the avx2_allowed()
// switch that the both-paths tests use. On a CPU without AVX2 the last test is skipped with a
// message, so a run there says that the both-paths tests checked the baseline copies only.
#include <gtest/gtest.h>

#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "tasc/core/cpu_features.hpp"

namespace {

// Whether /proc/cpuinfo's first "flags" line lists avx2; nullopt where there is none (not Linux,
// or not x86).
std::optional<bool> cpuinfo_lists_avx2() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("flags", 0) != 0) continue;
    std::istringstream words(line.substr(line.find(':') + 1));
    std::string flag;
    while (words >> flag)
      if (flag == "avx2") return true;
    return false;
  }
  return std::nullopt;
}

TEST(CpuFeatures, SwitchedOffMeansTheBaselinePath) {
  tasc::cpu::avx2_allowed() = false;
  const bool used = tasc::cpu::use_avx2();
  tasc::cpu::avx2_allowed() = true;
  EXPECT_FALSE(used);
}

TEST(CpuFeatures, Avx2PathsRunWhereTheKernelListsAvx2) {
  const std::optional<bool> listed = cpuinfo_lists_avx2();
  if (!TASC_AVX2_DISPATCH || !listed) GTEST_SKIP() << "no x86-64 CPU flags to compare with";
  ASSERT_TRUE(tasc::cpu::avx2_allowed());
  EXPECT_EQ(tasc::cpu::use_avx2(), *listed);
  if (!*listed)
    GTEST_SKIP() << "this CPU has no AVX2: the tests that run both paths (avx2_allowed() true "
                    "and false) check the baseline copies only";
}

}  // namespace
