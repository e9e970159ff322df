#pragma once
// The interface between simd_deformer.cpp (TBB, probe preparation, ISA choice) and the
// float kernel of simd_kernel.inc, which is compiled three times with different target
// flags (simd_kernel_{baseline,avx2,avx512}.cpp) into the namespaces baseline, avx2 and
// avx512; off x86-64, baseline only (src/CMakeLists.txt).
//
// Plain data only, and this header includes nothing that defines inline functions: a
// kernel translation unit compiled with -mavx512f must emit no out-of-line copy of an
// inline function (std::vector's, Eigen's, TBB's) that the linker could pick for the
// baseline code too, which would then run AVX-512 instructions on any x86-64.
#include <cstddef>
#include <cstdint>

namespace probedeform::simd::detail {

// Points per block: one float lane each, 16 = one AVX-512 register, two AVX2 registers,
// four SSE2 registers. Every intermediate of the blend is one such vector.
inline constexpr std::size_t kBlock = 16;

// What the kernel reads of one probe, all in float, every position relative to the local
// origin o (prepared in double, then rounded).
struct ProbeRecord {
  float centre[3];        // c_i - o (weights)
  float radius;           // r_i
  float strength;         // s_i
  float strength_radius;  // s_i r_i
  float on_centre;        // max((1e-12 r_i)², smallest normal float)
  float omega[3];         // ω_i
  float log_stretch[6];   // Y_i: xx yy zz xy xz yz
  float displacement[3];  // t_i
  float blend_centre[3];  // c_i - o (c̄)
  float reach2;           // with KernelFrame::reach_filter: weight 0 where |x - c_i|² >= this
};

// weight_settings.hpp's enums, as numbers.
enum KernelFalloff : int { kInverse = 0, kCutoff = 1, kCurve = 2 };
enum KernelNormalisation : int { kLinear = 0, kCap = 1, kNone = 2, kSoftmax = 3 };

struct KernelRamp {
  int falloff = kInverse;
  int normalisation = kLinear;
  float power = 2.0f;
  bool square = true;              // power == 2: no pow
  const float* curve_u = nullptr;  // curve points (u, f), curve_count of them (>= 1 for curve)
  const float* curve_f = nullptr;
  std::size_t curve_count = 0;
};

struct KernelFrame {
  std::size_t probes = 0;
  KernelRamp ramps[3];  // rotation, stretch, translation
  bool components_equal = true;
  bool signed_weights = true;  // false: every probe's strength is >= 0, and so every weight
  float envelope = 1.0f;
  // The grid path: per slice of lanes, the probes whose reach2 no lane is inside are left
  // out (their weights are exactly 0 there), the others copied into the scratch's records.
  bool reach_filter = false;
  // Set by the kernel itself (deform_range, velocity_range), not the caller: every probe's
  // on-centre weight (s_i r_i over its on_centre floor) exceeds the folded sums' weight limit,
  // so that they can leave the on-centre test and the cap to that limit's test.
  bool on_centre_folds = false;
};

// Caller-owned points (vertex_deformer.hpp's PointBuffers as pointers).
struct KernelPoints {
  const double* rest = nullptr;      // 3N
  double* deformed = nullptr;        // 3N
  const double* mask = nullptr;      // N, or null
  double* const* vectors = nullptr;  // vector_count arrays of 3N, in place
  std::size_t vector_count = 0;
  double* const* normals = nullptr;  // normal_count arrays of 3N, in place
  std::size_t normal_count = 0;
  // J and R_J of each point (9N each, row by row; simd_jacobian_kernel.inc), or both null.
  double* linear_maps = nullptr;
  double* rotations = nullptr;
  // The same J and R_J in float columns (deform/vertex_deformer.hpp PointBuffers::float_maps:
  // component k of point i at float_maps[k * float_map_stride + i], J's nine row by row,
  // then R_J's), or null. Written by DeformRange only (the grid path's callers widen).
  float* float_maps = nullptr;
  std::size_t float_map_stride = 0;
};

// A point the kernel leaves alone (deform/point_isolation.hpp float_special, which
// simd_deformer.cpp holds to this): a coordinate of magnitude 2^kFloatLimitExponent or more
// (its exponent field at 1023 + kFloatLimitExponent or above; NaN and infinities too), or a
// NaN mask value. Its deformed position is its rest position, bit for bit, and its vectors,
// normals and velocity stay as they were.
inline constexpr int kFloatLimitExponent = 60;

// What a call of the kernel counted, added to by each call.
struct KernelCensus {
  std::size_t special = 0;     // points left alone
  std::size_t non_finite = 0;  // not 0 where some other point's position (or velocity
                               // increment) came out NaN or infinite
};

// A range's or block's scratch: 3 · probes · kBlock + kBlock floats (the kernel aligns it
// itself), probes = frame.probes (the larger frame's for velocity); with reach_filter, room
// for `probes` 32-bit indices after that.

// Points begin .. end - 1, with `probes` prepared relative to `origin` (3 doubles).
using DeformRange = void (*)(const KernelFrame& frame, const ProbeRecord* probes, const KernelPoints& points,
                             std::size_t begin, std::size_t end, const double* origin, float* scratch,
                             KernelCensus& census);
// velocity += (x'_after - x'_before) · fps at points begin .. end - 1.
using VelocityRange = void (*)(const KernelFrame& before, const ProbeRecord* probes_before, const KernelFrame& after,
                               const ProbeRecord* probes_after, double fps, const double* rest, const double* mask,
                               double* velocity, std::size_t begin, std::size_t end, const double* origin,
                               float* scratch, KernelCensus& census);

// The probe grid's path (simd_deformer.cpp): one block of count <= kBlock points given by
// index, rest[3 indices[l] ..], their results written back at those indices; `probes` is
// the block's candidate list (frame.probes of them, gathered contiguously, relative to
// `origin`). Per point the same arithmetic as DeformRange over the same records.
using DeformBlock = void (*)(const KernelFrame& frame, const ProbeRecord* probes, const KernelPoints& points,
                             const std::uint32_t* indices, std::size_t count, const double* origin, float* scratch,
                             KernelCensus& census);
using VelocityBlock = void (*)(const KernelFrame& before, const ProbeRecord* probes_before, const KernelFrame& after,
                               const ProbeRecord* probes_after, double fps, const double* rest, const double* mask,
                               double* velocity, const std::uint32_t* indices, std::size_t count, const double* origin,
                               float* scratch, KernelCensus& census);

struct KernelTable {
  DeformRange deform;
  VelocityRange velocity;
  DeformBlock deform_block;
  VelocityBlock velocity_block;
};

namespace baseline {
KernelTable kernel_table();
}
namespace avx2 {
KernelTable kernel_table();
}
namespace avx512 {
KernelTable kernel_table();
}

}  // namespace probedeform::simd::detail
