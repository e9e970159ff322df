// The float splat kernel (splat_block_float_kernel.inc) for AVX-512 F/VL/DQ/BW, 16 floats a vector. Its target
// flags are set in src/CMakeLists.txt; deform_splat_block calls it only where the CPU has them.
#define PROBEDEFORM_SPLAT_ISA splat_float_lanes_avx512
#define PROBEDEFORM_SPLAT_WIDTH 16
#include "math/splat_block_float_kernel.inc"
