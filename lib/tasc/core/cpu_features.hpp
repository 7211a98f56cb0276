// Runtime dispatch to the few loops that have an AVX2 variant. The build targets baseline x86-64
// (no -march: Debian's PCL and Eigen alignment, cmake/TascWarnings.cmake); a function marked
// __attribute__((target("avx2"))) is compiled for AVX2 alone and called only where the CPU has
// it. Every variant computes the same values as the baseline code (integer lanes, or the same
// floating-point operations in the same order: no contraction, -ffp-contract=off), so outputs are
// byte-identical with and without AVX2 (the grounding digest; tests compare both paths).
#pragma once

#if defined(__GNUC__) && defined(__x86_64__)
#define TASC_AVX2_DISPATCH 1
#else
#define TASC_AVX2_DISPATCH 0
#endif

// A loop the compiler vectorises, compiled twice: its body a TASC_AVX2_BODY function, inlined
// into a TASC_AVX2 copy and into a baseline one, the caller choosing by use_avx2() (twice the
// lanes where the CPU has AVX2). Not GCC's target_clones: the loader picks a clone, so
// avx2_allowed() could not reach it and the tests could not run the baseline copy on an AVX2
// machine (review R2).
#if TASC_AVX2_DISPATCH
#define TASC_AVX2 __attribute__((target("avx2")))
#define TASC_AVX2_BODY inline __attribute__((always_inline))
#else
#define TASC_AVX2
#define TASC_AVX2_BODY inline
#endif

namespace tasc::cpu {

// Whether AVX2 variants may run (tests switch them off to check the baseline path on an AVX2
// machine; nothing else does).
inline bool& avx2_allowed() {
  static bool allowed = true;
  return allowed;
}

// Whether the CPU has AVX2 and the variants are allowed.
inline bool use_avx2() {
#if TASC_AVX2_DISPATCH
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return has && avx2_allowed();
#else
  return false;
#endif
}

}  // namespace tasc::cpu
