#pragma once
// PROBEDEFORM_CPU_CLONES before a function: GCC compiles it for AVX-512, AVX2 and the
// baseline, and the loader picks the best this CPU runs (target_clones, an ifunc), so that a
// plain loop vectorises as wide as the machine allows in a binary that runs on any x86-64.
// The clones are x86 instruction sets, which GCC rejects for other targets: there the
// function is compiled once, with the default flags.
#if defined(__x86_64__)
#define PROBEDEFORM_CPU_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define PROBEDEFORM_CPU_CLONES
#endif
