// The float kernel (simd_kernel.inc) for AVX2 with FMA (Haswell, Zen 1 and later). Its target flags are set in
// src/CMakeLists.txt; simd_deformer.cpp calls it only where the CPU has them.
#define PROBEDEFORM_SIMD_ISA avx2
#include "simd/simd_kernel.inc"
