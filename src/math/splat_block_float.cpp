// The float splat rules' dispatch (math/splat_block.hpp): the widest kernel
// (math/splat_block_float_kernel.inc) this CPU runs, then the double rules for the lanes it
// hands back.
#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>

#include "math/sh_rotation.hpp"
#include "math/splat_block.hpp"
#include "math/splat_block_float_kernel.hpp"
#include "math/splat_covariance.hpp"

namespace probedeform {

namespace {

using LanesKernel = std::uint64_t (*)(SplatBlockFloat&, int);

LanesKernel lanes_kernel(detail::SplatIsa isa) {
#if defined(PROBEDEFORM_SPLAT_X86)
  if (isa == detail::SplatIsa::Avx512) return detail::splat_float_lanes_avx512;
  if (isa == detail::SplatIsa::Avx2) return detail::splat_float_lanes_avx2;
#endif
  static_cast<void>(isa);
  return detail::splat_float_lanes_baseline;
}

struct RowsKernels {
  void (*to_tile)(const float*, std::size_t, std::size_t, std::size_t, float*);
  void (*to_rows)(const float*, std::size_t, std::size_t, float*, std::size_t);
};

RowsKernels rows_kernels(detail::SplatIsa isa) {
#if defined(PROBEDEFORM_SPLAT_X86)
  if (isa == detail::SplatIsa::Avx512) {
    return {detail::splat_float_lanes_avx512_rows_to_tile, detail::splat_float_lanes_avx512_tile_to_rows};
  }
  if (isa == detail::SplatIsa::Avx2) {
    return {detail::splat_float_lanes_avx2_rows_to_tile, detail::splat_float_lanes_avx2_tile_to_rows};
  }
#endif
  static_cast<void>(isa);
  return {detail::splat_float_lanes_baseline_rows_to_tile, detail::splat_float_lanes_baseline_tile_to_rows};
}

// The widest float kernel this CPU runs.
detail::SplatIsa widest_float_isa() {
  static const detail::SplatIsa isa = [] {
    for (const detail::SplatIsa candidate : {detail::SplatIsa::Avx512, detail::SplatIsa::Avx2}) {
      if (detail::splat_float_isa_supported(candidate)) return candidate;
    }
    return detail::SplatIsa::Baseline;
  }();
  return isa;
}

}  // namespace

void splat_rows_to_tile(const float* rows, std::size_t stride, std::size_t lanes, std::size_t width, float* tile) {
  static const RowsKernels kernels = rows_kernels(widest_float_isa());
  kernels.to_tile(rows, stride, lanes, width, tile);
}

void splat_tile_to_rows(const float* tile, std::size_t lanes, std::size_t width, float* rows, std::size_t stride) {
  static const RowsKernels kernels = rows_kernels(widest_float_isa());
  kernels.to_rows(tile, lanes, width, rows, stride);
}

namespace detail {

bool splat_float_isa_supported(SplatIsa isa) {
#if defined(PROBEDEFORM_SPLAT_X86)
  __builtin_cpu_init();
  if (isa == SplatIsa::Avx512) {
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
           __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("fma");
  }
  if (isa == SplatIsa::Avx2) return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#endif
  return isa == SplatIsa::Baseline;
}

void deform_splat_block(SplatBlockFloat& block, int degree, SplatIsa isa) {
  if (degree < 0 || degree > 3) throw std::invalid_argument("deform_splat_block: degree outside 0..3");
  if (!splat_float_isa_supported(isa)) {
    throw std::invalid_argument("deform_splat_block: instruction set not supported");
  }
  const std::uint64_t scalar = lanes_kernel(isa)(block, degree);
  for (std::size_t l = 0; l < kSplatFloatLanes; ++l) {
    if (scalar & (std::uint64_t{1} << l)) deform_lane_by_double_rules(block, degree, l);
  }
}

}  // namespace detail

void deform_splat_block(SplatBlockFloat& block, int degree) {
  detail::deform_splat_block(block, degree, widest_float_isa());
}

}  // namespace probedeform
