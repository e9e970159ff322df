// The float splat kernel (splat_block_float_kernel.inc) for SSE2, 4 floats a vector. Its target
// flags are set in src/CMakeLists.txt; deform_splat_block calls it only where the CPU has them.
#define PROBEDEFORM_SPLAT_ISA splat_float_lanes_baseline
#define PROBEDEFORM_SPLAT_WIDTH 4
#include "math/splat_block_float_kernel.inc"
