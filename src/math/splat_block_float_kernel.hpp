#pragma once
// The entry points of the float splat kernel (math/splat_block_float_kernel.inc), one per
// instruction set, each compiled with its own target flags: the rules on every lane of the
// block, returning the lanes (bit l for lane l) left to the double rules. Called only by
// deform_splat_block (math/splat_block_float.cpp), and only where the CPU runs them.
#include <cstddef>
#include <cstdint>

#include "math/splat_block.hpp"

namespace probedeform::detail {

std::uint64_t splat_float_lanes_baseline(SplatBlockFloat& block, int degree);
std::uint64_t splat_float_lanes_avx2(SplatBlockFloat& block, int degree);    // AVX2 and FMA
std::uint64_t splat_float_lanes_avx512(SplatBlockFloat& block, int degree);  // AVX-512 F/VL/DQ/BW

// splat_rows_to_tile and splat_tile_to_rows (math/splat_block.hpp) on each instruction set,
// named after its kernel: PD_SPLAT_ENTRY(splat_float_lanes_avx2, _rows_to_tile) is
// splat_float_lanes_avx2_rows_to_tile.
#define PD_SPLAT_ENTRY_JOINED(isa, suffix) isa##suffix
#define PD_SPLAT_ENTRY(isa, suffix) PD_SPLAT_ENTRY_JOINED(isa, suffix)
#define PD_SPLAT_ROWS_ENTRIES(isa)                                                                                     \
  void PD_SPLAT_ENTRY(isa, _rows_to_tile)(const float* rows, std::size_t stride, std::size_t lanes, std::size_t width, \
                                          float* tile);                                                                \
  void PD_SPLAT_ENTRY(isa, _tile_to_rows)(const float* tile, std::size_t lanes, std::size_t width, float* rows,        \
                                          std::size_t stride);
PD_SPLAT_ROWS_ENTRIES(splat_float_lanes_baseline)
PD_SPLAT_ROWS_ENTRIES(splat_float_lanes_avx2)
PD_SPLAT_ROWS_ENTRIES(splat_float_lanes_avx512)
#undef PD_SPLAT_ROWS_ENTRIES

}  // namespace probedeform::detail
