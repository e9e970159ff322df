#pragma once
// The entry points of the float splat kernel (math/splat_block_float_kernel.inc), one per
// instruction set, each compiled with its own target flags: the rules on every lane of the
// block, returning the lanes (bit l for lane l) left to the double rules. Called only by
// deform_splat_block (math/splat_block_float.cpp), and only where the CPU runs them.
#include <cstdint>

#include "math/splat_block.hpp"

namespace probedeform::detail {

std::uint64_t splat_float_lanes_baseline(SplatBlockFloat& block, int degree);
std::uint64_t splat_float_lanes_avx2(SplatBlockFloat& block, int degree);    // AVX2 and FMA
std::uint64_t splat_float_lanes_avx512(SplatBlockFloat& block, int degree);  // AVX-512 F/VL/DQ/BW

}  // namespace probedeform::detail
