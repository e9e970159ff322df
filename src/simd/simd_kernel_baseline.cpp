// The float kernel (simd_kernel.inc) for x86-64 baseline (SSE2), or elsewhere the target's
// default flags (4-lane generic vectors): the path that runs anywhere. Its target flags are
// set in src/CMakeLists.txt; simd_deformer.cpp calls it only where the CPU has them.
#define PROBEDEFORM_SIMD_ISA baseline
#include "simd/simd_kernel.inc"
