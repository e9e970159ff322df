#pragma once
// The Gaussian-splat rules (math/splat_covariance.hpp, math/sh_rotation.hpp) for a block of
// splats at once, one splat a lane, in double: Σ' = J Σ Jᵀ re-decomposed into scale and rot,
// and the spherical harmonics rotated by R_J. Lane by lane the same bits as
// deform_splat_shape and rotate_splat_sh: the same operations in the same order, vectorised
// across the lanes (compiled for AVX-512, AVX2 and the baseline, chosen at run time, never
// contracted into fused multiply-adds). A lane whose input is not finite, or whose factor
// needs a scaling beyond the normal doubles, or whose Σ' is singular in a way that takes
// the scalar code's rare branches, is handed to the scalar rule itself.
#include <array>
#include <cstddef>

namespace probedeform {

// A block's numbers, structure of arrays: [component][lane], N lanes of T.
template <class T, std::size_t N>
struct SplatBlockOf {
  using Lanes = std::array<T, N>;
  std::array<Lanes, 9> linear;     // J, row by row
  std::array<Lanes, 9> rotation;   // R_J, row by row
  std::array<Lanes, 3> log_scale;  // scale_0..2, in place
  std::array<Lanes, 4> rot;        // rot_0..3 (w x y z), in place
  std::array<Lanes, 45> f_rest;    // 3 channels of sh_rest_count(degree) coefficients, in place
};

inline constexpr std::size_t kSplatLanes = 16;
using SplatBlock = SplatBlockOf<double, kSplatLanes>;

// Deforms every lane of `block` (a lane not in use may hold anything finite, e.g. the
// identity). `degree`: of the harmonics, 0..3 (0: f_rest is left alone); any other throws
// std::invalid_argument.
void deform_splat_block(SplatBlock& block, int degree);

// The same rules in float (the simd backend's, whose J and R_J are float to begin with),
// kSplatFloatLanes splats a block, with fused multiply-adds and polynomial exp and log:
// Σ' and the rotated harmonics agree with the double rules to a few float roundings (tests:
// covariance and colour within 1e-5 relative), not bit for bit. J exactly the identity gives
// scale and rot back bit for bit, R_J exactly the identity f_rest; a lane whose input is not
// finite, whose scales span more than kSplatFloatScaleRange (σ ratios below e^-16, whose
// squares float's Jacobi could not resolve) or whose factor is singular or beyond float's
// scaling is deformed by the double rules and rounded to float.
inline constexpr std::size_t kSplatFloatLanes = 32;
inline constexpr float kSplatFloatScaleRange = 16.0F;

using SplatBlockFloat = SplatBlockOf<float, kSplatFloatLanes>;

void deform_splat_block(SplatBlockFloat& block, int degree);

// A float block's values between a file's rows and a tile, for the splats' scalars where
// they all lie in one window of each row (pipeline/typed_attributes.cpp): floats [0, width)
// of lanes [0, lanes) (lane l's row at rows + l * stride; width a multiple of
// kSplatRowTile), float t of lane l at tile[t * kSplatFloatLanes + l], and back; a
// transpose in registers, kSplatRowTile rows at a time, on the widest instruction set this
// CPU runs. Bits unchanged both ways.
inline constexpr std::size_t kSplatRowTile = 8;
void splat_rows_to_tile(const float* rows, std::size_t stride, std::size_t lanes, std::size_t width, float* tile);
void splat_tile_to_rows(const float* tile, std::size_t lanes, std::size_t width, float* rows, std::size_t stride);

namespace detail {

// Lane l of `block` by the double rules themselves (deform_splat_shape, rotate_splat_sh),
// rounded to the block's type: the lanes the vector code hands back.
template <class T, std::size_t N>
void deform_lane_by_double_rules(SplatBlockOf<T, N>& block, int degree, std::size_t l);
extern template void deform_lane_by_double_rules(SplatBlock&, int, std::size_t);
extern template void deform_lane_by_double_rules(SplatBlockFloat&, int, std::size_t);

// The instruction sets deform_splat_block chooses from (the widest this CPU runs), each
// callable alone so that tests compare every one this CPU runs with the scalar rules.
enum class SplatIsa { Baseline, Avx2, Avx512 };
bool splat_isa_supported(SplatIsa isa);
SplatIsa widest_splat_isa();  // the widest this CPU runs
void deform_splat_block(SplatBlock& block, int degree, SplatIsa isa);
// The float rules' instruction sets: AVX2 with FMA, AVX-512 with F, VL, DQ and BW.
bool splat_float_isa_supported(SplatIsa isa);
void deform_splat_block(SplatBlockFloat& block, int degree, SplatIsa isa);

}  // namespace detail

}  // namespace probedeform
