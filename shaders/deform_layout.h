// The buffer layout of the vertex-deformer shader, in the one place that both GLSL
// (shaders/*.comp, through GL_GOOGLE_include_directive) and C++ (src/gpu/deform_layout.hpp,
// which checks sizes and offsets with static_assert) read. Plain scalars and scalar arrays
// only: every buffer is an array of float, so std430, scalar and C++ layouts agree.
//
// Bindings (descriptor set 0; 0-5 storage buffers, 6-7 uniform texel buffers, 8 a uniform
// buffer; all float32):
//   0 rest       3N  input positions x - o, relative to the chunk's origin o
//   1 deformed   3N  output positions y - o
//   2 mask       N   mask values (spec constant kHasMask), else a dummy buffer
//   3 vectors    3N per vector attribute, attribute after attribute: v -> J v, in place
//   4 normals    3N per normal attribute, the same: n -> J^-T n scaled to |n|, in place
//   5 frame      probe_count records of kProbeFloats floats, then the curves' (u, f) pairs,
//                then (kSpecProbeGrid) the probe grid at push.grid_offset (kGrid* below)
//   6 frame as RGBA32F texels (kSpecTexelRecords): texel p · kProbeTexels + k / 4 holds
//                record float k of probe p, component k % 4
//   7 frame as R32UI texels (kSpecTexelRecords): texel k is float k's bit pattern (the
//                grid's cell starts and candidate lists)
//   8 frame as a uniform block of vec4s (kSpecUniformFrame): float k is component k % 4
//                of vec4 k / 4 (std140 strides a vec4 array by 16 bytes: the same floats)
// Bindings 6 and 7 are views of binding 5's buffer, from offset 0, as many texels as the
// buffer holds up to maxTexelBufferElements; binding 8 is its first kSpecUniformFrameVec4s
// vec4s (the buffer is never shorter). All are bound whether or not the shader reads them.
//
// Every position-like quantity in a probe record (its centre, and the offsets of linear,
// log4 and the twist of se3) is already relative to o, prepared on the CPU in double, so
// that a cloud far from the world origin keeps its relative accuracy in float32.
#ifndef PROBEDEFORM_DEFORM_LAYOUT_H
#define PROBEDEFORM_DEFORM_LAYOUT_H

#ifdef __cplusplus
#include <cstdint>
namespace probedeform::gpu {
using uint = std::uint32_t;
#define PROBEDEFORM_CONSTANT inline constexpr
#else
#define PROBEDEFORM_CONSTANT const
#endif

// Bindings.
PROBEDEFORM_CONSTANT uint kBindingRest = 0u;
PROBEDEFORM_CONSTANT uint kBindingDeformed = 1u;
PROBEDEFORM_CONSTANT uint kBindingMask = 2u;
PROBEDEFORM_CONSTANT uint kBindingVectors = 3u;
PROBEDEFORM_CONSTANT uint kBindingNormals = 4u;
PROBEDEFORM_CONSTANT uint kBindingFrame = 5u;
PROBEDEFORM_CONSTANT uint kBindingStorageCount = 6u;  // bindings below it: storage buffers
PROBEDEFORM_CONSTANT uint kBindingRecordTexels = 6u;  // the frame, RGBA32F texels
PROBEDEFORM_CONSTANT uint kBindingGridTexels = 7u;    // the frame, R32UI texels
PROBEDEFORM_CONSTANT uint kBindingFrameUniform = 8u;  // the frame, a uniform buffer
PROBEDEFORM_CONSTANT uint kBindingCount = 9u;

// Specialisation constant ids. Blend mode, falloff and normalisation take the numbers of
// the C++ enums BlendMode, Falloff and Normalisation (src/math/blend.hpp,
// src/weights/weight_settings.hpp), which deform_layout.hpp checks.
PROBEDEFORM_CONSTANT uint kSpecBlendMode = 0u;
PROBEDEFORM_CONSTANT uint kSpecFalloffRotation = 1u;
PROBEDEFORM_CONSTANT uint kSpecFalloffStretch = 2u;
PROBEDEFORM_CONSTANT uint kSpecFalloffTranslation = 3u;
PROBEDEFORM_CONSTANT uint kSpecNormalisationRotation = 4u;
PROBEDEFORM_CONSTANT uint kSpecNormalisationStretch = 5u;
PROBEDEFORM_CONSTANT uint kSpecNormalisationTranslation = 6u;
PROBEDEFORM_CONSTANT uint kSpecComponentsEqual = 7u;  // bool: one weight ramp serves all three
PROBEDEFORM_CONSTANT uint kSpecHasMask = 8u;          // bool: binding 2 holds a mask
PROBEDEFORM_CONSTANT uint kSpecWorkgroupSize = 9u;    // local_size_x
// Optional, for llvmpipe (Mesa's CPU Vulkan driver; shaders/deform_points.comp measures
// them): their defaults are always correct, setting them makes the kernel about 10x faster
// there. llvmpipe reads a storage buffer with one scalar read only in straight-line code at
// an index of constants and push constants (inside any loop every read goes lane by lane,
// and a loop that runs zero times still runs once, masked), and runs both sides of every
// branch on a push constant.
//   kSpecUnrolledProbes: k in 1 .. kMaxUnrolledProbes runs the k probes as straight-line
//     code; probe_count = k is then a precondition (broken: NaN positions). Set it to the
//     rig's probe count. 0 (default), or more than the maximum: a loop over probe_count.
//   kSpecSquarePowers: bit k set says ramp k's power (0 rotation, 1 stretch, 2 translation)
//     is exactly 2 (default 0: the shader tests power per dispatch, paying a pow).
//   kSpecVectorCount, kSpecNormalCount: the number of vector and normal attributes, which
//     then runs their loops as straight-line code (0 removes a loop); kRuntimeCount
//     (default) takes vector_count and normal_count from the push constants instead.
PROBEDEFORM_CONSTANT uint kSpecUnrolledProbes = 10u;
PROBEDEFORM_CONSTANT uint kSpecSquarePowers = 11u;
PROBEDEFORM_CONSTANT uint kSpecVectorCount = 12u;
PROBEDEFORM_CONSTANT uint kSpecNormalCount = 13u;
// kSpecProbeGrid (bool, default false): the passes visit only the candidates of the point's
//   cell of the probe grid in the frame buffer (kGrid* below), in one loop whatever the probe
//   count, instead of every probe; kSpecUnrolledProbes is then ignored. Right only where
//   every probe outside a cell's list has weight 0 at every point of that cell (bounded
//   falloffs, no softmax: reach_factor of weights/probe_grid.hpp), which the host checks.
PROBEDEFORM_CONSTANT uint kSpecProbeGrid = 14u;
// kSpecTexelRecords (bool, default false): the looping passes read the probe records
//   through binding 6 and the grid's cell starts and lists through binding 7 instead of the
//   storage buffer. Same values, so the same result to the bit; on llvmpipe a texel fetch
//   at a per-lane index gathers for the whole vector (a storage-buffer read there is a
//   branchy scalar loop over the lanes, per float), and a record of kProbeTexels texels
//   takes 5 fetches instead of about 20 reads for lie. Measured on the grid path (bench
//   gpu/grid/*/probes:10648 against its /storage row, 7.6 of 35 candidates in reach, 2
//   threads): 2-3.5x the points/s (deform_points.comp, record_float). The host sets it with
//   kSpecProbeGrid where the frame buffer fits maxTexelBufferElements as R32UI texels (Vulkan
//   guarantees only 65536; lavapipe has 128M), and for any loop when measuring one
//   (GpuOptions::straight_line).
PROBEDEFORM_CONSTANT uint kSpecTexelRecords = 15u;
// kSpecUniformFrame (bool, default false): the records and curves are read from binding 8,
//   the uniform block, instead of the storage buffer (the grid's loop keeps the storage
//   buffer or the texels: its lanes read different probes). Same floats, so the same result
//   to the bit. On GPUs a uniform block goes through the constant cache (NVIDIA: 64 KiB),
//   which serves a read that every lane makes at once, as the straight-line passes and the
//   loop over every probe make; llvmpipe reads it once for all lanes where a loop reads a
//   storage buffer lane by lane. The host sets it where the frame buffer fits the block, on
//   a GPU for every pass, on a CPU device for the loop (src/gpu/frame_read.hpp says why).
// kSpecUniformFrameVec4s: the block's length in vec4s, the device's maxUniformBufferRange / 16
//   capped at kMaxUniformFrameBytes / 16 (default: Vulkan's guaranteed 16 KiB).
PROBEDEFORM_CONSTANT uint kSpecUniformFrame = 16u;
PROBEDEFORM_CONSTANT uint kSpecUniformFrameVec4s = 17u;
PROBEDEFORM_CONSTANT uint kMinUniformFrameBytes = 16384u;  // Vulkan's least maxUniformBufferRange
PROBEDEFORM_CONSTANT uint kMaxUniformFrameBytes = 65536u;  // NVIDIA's constant cache
PROBEDEFORM_CONSTANT uint kRuntimeCount = 0xffffffffu;
PROBEDEFORM_CONSTANT uint kMaxUnrolledProbes = 32u;
// The curve falloff reads at most this many (u, f) points per curve (curve_count); a longer
// curve gives NaN positions.
PROBEDEFORM_CONSTANT uint kMaxCurvePoints = 16u;

PROBEDEFORM_CONSTANT uint kBlendLie = 0u;
PROBEDEFORM_CONSTANT uint kBlendLieOrigin = 1u;
PROBEDEFORM_CONSTANT uint kBlendSe3 = 2u;
PROBEDEFORM_CONSTANT uint kBlendLog3 = 3u;
PROBEDEFORM_CONSTANT uint kBlendLog4 = 4u;
PROBEDEFORM_CONSTANT uint kBlendQuat = 5u;
PROBEDEFORM_CONSTANT uint kBlendDq = 6u;
PROBEDEFORM_CONSTANT uint kBlendLinear = 7u;

PROBEDEFORM_CONSTANT uint kFalloffInverse = 0u;
PROBEDEFORM_CONSTANT uint kFalloffCutoff = 1u;
PROBEDEFORM_CONSTANT uint kFalloffCurve = 2u;

PROBEDEFORM_CONSTANT uint kNormalisationLinear = 0u;
PROBEDEFORM_CONSTANT uint kNormalisationCap = 1u;
PROBEDEFORM_CONSTANT uint kNormalisationNone = 2u;
PROBEDEFORM_CONSTANT uint kNormalisationSoftmax = 3u;

// One probe's record in the frame buffer: offsets in floats. Symmetric 3x3 matrices are 6
// floats (xx, yy, zz, xy, xz, yz); general 3x3 matrices 9 floats, row-major; quaternions
// (x, y, z, w).
PROBEDEFORM_CONSTANT uint kProbeCentre = 0u;          // 3: c_i - o (weights and blend centre)
PROBEDEFORM_CONSTANT uint kProbeRadius = 3u;          // r_i
PROBEDEFORM_CONSTANT uint kProbeStrength = 4u;        // s_i
PROBEDEFORM_CONSTANT uint kProbeStrengthRadius = 5u;  // s_i r_i: the inverse falloff's numerator
PROBEDEFORM_CONSTANT uint kProbeOnCentre = 6u;        // (kOnCentreDistance r_i)²
PROBEDEFORM_CONSTANT uint kProbeDisplacement = 7u;    // 3: t_i
PROBEDEFORM_CONSTANT uint kProbeStretch = 10u;        // 6: Y_i (lie, lie-origin, se3) or S_i - I (quat, dq)
PROBEDEFORM_CONSTANT uint kProbeModeData = 16u;       // 12, by blend mode:
//   lie         ω_i (3)
//   lie-origin  ω_i (3), then T(A_i) (3): the probe's A_i(0) in world coordinates; the
//               shader adds (J - I) o, since this mode is not equivariant under translation
//   se3         twist ω (3), then u (3) of the rigid part, conjugated to the chunk's origin
//   log3        log Â_i (9)
//   log4        rows 0-2 of log A_i (12; row 3 is 0), conjugated to the chunk's origin
//   quat        q_i (4), w >= 0
//   dq          real part (4), then dual part (4) of G_i, conjugated to the chunk's origin
//   linear      Â_i - I (9), then T(A_i) (3), conjugated to the chunk's origin
PROBEDEFORM_CONSTANT uint kProbeFloats = 32u;         // record stride (28 used)
PROBEDEFORM_CONSTANT uint kProbeTexels = kProbeFloats / 4u;  // RGBA32F texels a record (binding 6)

// The probe grid (kSpecProbeGrid), at push.grid_offset floats into the frame buffer: a uniform
// grid over the probes' spheres of reach (weights/probe_grid.hpp's ProbeGrid), built on the
// CPU per frame. Offsets in floats from the grid's start; a uint is stored as its bit
// pattern (GLSL: floatBitsToUint). A point x (relative to o) lies in cell
// floor((x - origin) · inverse_cell_size) per axis, numbered ix + dims[0] (iy + dims[1] iz),
// and outside the grid (no probe reaches it) where any coordinate is < 0 or >= dims. Cell c's
// candidates, ascending probe indices, are indices[cell_start[c] .. cell_start[c + 1]).
PROBEDEFORM_CONSTANT uint kGridOrigin = 0u;           // 3: the grid's lowest corner - o
PROBEDEFORM_CONSTANT uint kGridInverseCellSize = 3u;  // 1 / the cells' edge length
PROBEDEFORM_CONSTANT uint kGridDims = 4u;             // 3 uints: cells per axis
PROBEDEFORM_CONSTANT uint kGridIndices = 7u;          // uint: where `indices` starts
PROBEDEFORM_CONSTANT uint kGridCellStart = 8u;        // cells + 1 uints, then `indices`

// Push constants: what changes per dispatch besides the frame buffer.
struct DeformPush {
  uint point_count;      // N of this chunk
  uint probe_count;
  uint vector_count;     // attributes in binding 3
  uint normal_count;     // attributes in binding 4
  float envelope;        // the rig's envelope, scales every weight
  float power[3];        // falloff power: rotation, stretch, translation ramps
  uint curve_offset[3];  // where each ramp's curve starts in the frame buffer (floats)
  uint curve_count[3];   // (u, f) points in each ramp's curve
  float origin[3];       // o itself: lie-origin blends about the world origin
  uint grid_offset;      // where the probe grid starts in the frame buffer (kSpecProbeGrid)
};

#ifdef __cplusplus
}  // namespace probedeform::gpu
#endif
#undef PROBEDEFORM_CONSTANT

#endif  // PROBEDEFORM_DEFORM_LAYOUT_H
