#pragma once
// The vertex-based deformer (Kaji & Liu 2014, section 3.4; math.md "Attributes carried by a
// point"): every point follows the blend of the probes' transforms, weighted at its input
// position. Multi-threaded with TBB; allocates nothing per point. The lie blend takes a
// dedicated kernel (deform/lie_kernel.hpp), equal to the generic path to the last bit;
// every other mode the generic per-point weights-then-blend() loop.
//
// Bulk data travels as caller-owned interleaved spans (x0 y0 z0 x1 y1 z1 ...), so PLY
// columns, VDB leaf buffers and mapped GPU memory can feed the same function.
#include <cstddef>
#include <span>
#include <vector>

#include "deform/deform_frame.hpp"
#include "deform/grid_order.hpp"

namespace probedeform {

struct PointBuffers {
  std::span<const double> rest;            // 3N input positions
  std::span<double> deformed;              // 3N output positions (may not alias rest)
  std::span<const double> mask;            // N mask values in [0, 1] (clamped), or empty
  std::vector<std::span<double>> vectors;  // 3N each: v -> J v, in place
  std::vector<std::span<double>> normals;  // 3N each: n -> J^-T n scaled to |n|, in place
  // Outputs for the attribute rules (math/attribute_rules.hpp), each 9N row by row or empty:
  // J, the blended linear part at each point, and R_J, its rotation (lie: exp([ω̄]x)
  // itself; every other mode: the right polar factor of J).
  std::span<double> linear_maps = {};
  std::span<double> rotations = {};
  // The same J and R_J in float, 18N or empty, column by column: component k of point i at
  // float_maps[k N + i], J's nine row by row (k 0..8), then R_J's (9..17); each the double
  // map rounded to float (the identity's for a point left unchanged). Only the simd backend's deform_points
  // (simd/simd_deformer.hpp) fills it (for the lie blend straight from its float kernel, without the double round
  // trip): the float splat rules' input (pipeline/typed_attributes.hpp).
  std::span<float> float_maps = {};
};

// Deforms N = rest.size() / 3 points with one frame's probes.
void deform_points(const DeformFrame& frame, const PointBuffers& points);

// Adds the deformer's own motion at each point to `velocity` (3N, in place):
// (x'(f + ½) - x'(f - ½)) · fps, the rig evaluated half a frame either side of the same
// input positions (math.md, --velocity-from-motion).
void add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps, std::span<const double> rest,
                         std::span<const double> mask, std::span<double> velocity);

// How a normal follows the linear map J (math.md "Attributes carried by a point"): J^-T n
// scaled back to the input's length, so a unit normal stays unit and any other keeps its
// length; a zero normal stays zero; where J is exactly the identity, n itself, bit for bit.
// Through the cofactor matrix, so that a singular J still gives a direction (zero where J
// has rank 1 or 0). The rule is math/attribute_rules.hpp's deform_normal.
Vec3 transform_normal(const Mat3& j, const Vec3& n);

namespace detail {

// The CPU path's threshold for ProbeSearch::Automatic (deform/grid_order.hpp).
inline constexpr std::size_t kGridMinProbes = 32;

void deform_points(const DeformFrame& frame, const PointBuffers& points, ProbeSearch search);
void add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps, std::span<const double> rest,
                         std::span<const double> mask, std::span<double> velocity, ProbeSearch search);

// deform_points and add_motion_velocity by the generic path for every blend mode, lie
// included: weights, then blend(), one point at a time, over every probe. The scalar
// reference that the lie kernel and the grid are tested against
// (tests/deform/lie_kernel_test.cpp, tests/deform/vertex_deformer_test.cpp).
void deform_points_generic(const DeformFrame& frame, const PointBuffers& points);
void add_motion_velocity_generic(const DeformFrame& before, const DeformFrame& after, double fps,
                                 std::span<const double> rest, std::span<const double> mask,
                                 std::span<double> velocity);

}  // namespace detail

}  // namespace probedeform
