#pragma once
// REHABOPT_AVX2_CLONE before a function: GCC builds it twice, for AVX2 and for any x86-64,
// and picks one when the program loads (target_clones). Clang 14 cannot clone member
// functions (the clones do not link), so a Clang build (the sanitizer configuration) has
// the portable version alone; the numbers are the same bits either way.
#if defined(__clang__)
#define REHABOPT_AVX2_CLONE
#else
#define REHABOPT_AVX2_CLONE __attribute__((target_clones("avx2", "default")))
#endif
