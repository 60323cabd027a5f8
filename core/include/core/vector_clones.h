#pragma once
// SD_VECTOR_CLONES: a function built for AVX-512, AVX2 and the x86-64 baseline, the loader picking
// one for the CPU (GCC's target_clones). SHADEDIFF_NO_VECTOR_CLONES builds the baseline alone (the
// test that the vector paths agree bit for bit, tests/cmp_vector_paths_test.cpp).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(SHADEDIFF_NO_VECTOR_CLONES)
#define SD_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define SD_VECTOR_CLONES
#endif
