// The float kernel (simd_kernel.inc) for AVX-512 F/VL/DQ/BW (Skylake-X, Zen 4 and later). Its target flags are set in
// src/CMakeLists.txt; simd_deformer.cpp calls it only where the CPU has them.
#define PROBEDEFORM_SIMD_ISA avx512
#include "simd/simd_kernel.inc"
