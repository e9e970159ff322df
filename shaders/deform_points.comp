// The vertex deformer on the device: the float32 twin of deform_points in
// src/deform/vertex_deformer.cpp (blended_map, apply_map, transform_normal), for every blend
// mode, falloff and normalisation. One invocation per point; buffers, specialisation
// constants and push constants as deform_layout.h lays them out.
//
// Per point: the weights' pass 1 over the probes (normalisation sums, weights.glsl), pass 2
// (each probe's final weights, accumulated by blend.glsl), the closed forms of the blend
// mode, then x' = J x + offset, vectors v -> J v, normals n -> J^-T n scaled to |n|.
//
// Written for llvmpipe (Mesa's CPU Vulkan driver) as much as for GPUs: no early return (a
// point past the end loads the last point and only its stores are skipped, or llvmpipe
// turns every load into a per-lane gather); every choice the rig fixes is a specialisation
// constant, so its branches fold away, and what varies per point is a select. llvmpipe
// reads a storage buffer with one scalar read only in straight-line code at an index made
// of constants and push constants: inside any loop every read goes lane by lane, and both
// sides of a branch on a push constant run. Hence the optional specialisation constants
// kSpecUnrolledProbes (straight-line passes over the probes), kSpecSquarePowers (no pow
// for p = 2), kSpecVectorCount and kSpecNormalCount (straight-line attributes), and
// kSpecProbeGrid (many probes of bounded reach: only the candidates of the point's grid cell
// are visited, in a loop; see probes_to_visit), whose loop reads the records and lists
// through texel buffers (kSpecTexelRecords, see record_float); with all set, 8 probes, the lie
// blend measured 40-60M points/s on 2 threads (Zen 5, shared machine, workgroups of 256;
// 64 is 25% slower), linear 60-97M; with none set, 4-6M.
#version 450
#extension GL_GOOGLE_include_directive : require

#include "deform_layout.h"

layout(local_size_x_id = kSpecWorkgroupSize) in;

// Blend mode, falloffs and normalisations take the numbers of the C++ enums (deform_layout.h).
layout(constant_id = kSpecBlendMode) const uint kBlendMode = kBlendLie;
layout(constant_id = kSpecFalloffRotation) const uint kFalloffRotation = kFalloffInverse;
layout(constant_id = kSpecFalloffStretch) const uint kFalloffStretch = kFalloffInverse;
layout(constant_id = kSpecFalloffTranslation) const uint kFalloffTranslation = kFalloffInverse;
layout(constant_id = kSpecNormalisationRotation) const uint kNormalisationRotation = kNormalisationLinear;
layout(constant_id = kSpecNormalisationStretch) const uint kNormalisationStretch = kNormalisationLinear;
layout(constant_id = kSpecNormalisationTranslation) const uint kNormalisationTranslation = kNormalisationLinear;
layout(constant_id = kSpecComponentsEqual) const bool kComponentsEqual = true;
layout(constant_id = kSpecHasMask) const bool kHasMask = false;
layout(constant_id = kSpecUnrolledProbes) const uint kUnrolledProbes = 0u;
layout(constant_id = kSpecSquarePowers) const uint kSquarePowers = 0u;
layout(constant_id = kSpecVectorCount) const uint kVectorCount = kRuntimeCount;
layout(constant_id = kSpecNormalCount) const uint kNormalCount = kRuntimeCount;
layout(constant_id = kSpecProbeGrid) const bool kProbeGrid = false;
layout(constant_id = kSpecTexelRecords) const bool kTexelRecords = false;
layout(constant_id = kSpecUniformFrame) const bool kUniformFrame = false;
layout(constant_id = kSpecUniformFrameVec4s) const uint kUniformFrameVec4s = kMinUniformFrameBytes / 16u;

layout(std430, set = 0, binding = kBindingRest) restrict readonly buffer RestBuffer { float rest[]; };
// The deformed positions as their bits: a NaN position (a broken precondition, a blend out
// of float's range) is written from integer bits, which no assumption about floats touches.
layout(std430, set = 0, binding = kBindingDeformed) restrict writeonly buffer DeformedBuffer { uint deformed[]; };
layout(std430, set = 0, binding = kBindingMask) restrict readonly buffer MaskBuffer { float mask[]; };
layout(std430, set = 0, binding = kBindingVectors) restrict buffer VectorBuffer { float vectors[]; };
layout(std430, set = 0, binding = kBindingNormals) restrict buffer NormalBuffer { float normals[]; };
layout(std430, set = 0, binding = kBindingFrame) restrict readonly buffer FrameBuffer { float frame[]; };

// The frame buffer again, as texel buffers (deform_layout.h, kSpecTexelRecords): the records
// four floats a texel, and every float's bits as a uint for the grid's cell starts and lists.
layout(set = 0, binding = kBindingRecordTexels) uniform samplerBuffer record_texels;
layout(set = 0, binding = kBindingGridTexels) uniform usamplerBuffer grid_texels;

// The frame buffer again, as a uniform block (deform_layout.h, kSpecUniformFrame): the
// records and curves, four floats a vec4, as the device's constant cache serves them.
layout(std140, set = 0, binding = kBindingFrameUniform) uniform FrameUniform { vec4 frame_vec4[kUniformFrameVec4s]; };

layout(push_constant) uniform PushConstants { DeformPush push; };

// Float k of probe p's record (weights.glsl and blend.glsl read records only through it). k
// is a constant wherever it is called, so with texels the component pick folds and the
// reads of one texel merge into one fetch (lie: 5 fetches a probe for about 20 floats).
// kSpecTexelRecords is for the loops, where p differs per lane: llvmpipe (Mesa 22.3) reads
// a storage buffer at a per-lane index one lane at a time with a branch per lane and float,
// and fetches a texel for all lanes at once. Measured (bench gpu/grid/*/probes:10648 against
// its /storage row, 7.6 probes in reach of 35 candidates a point, 2 threads of a shared
// Zen 5, best CPU-time rates of 3): lie 0.44-0.69M -> 1.34-1.67M points/s, linear
// 0.48-0.75M -> 1.42-1.73M, 2-3.5x. The straight-line passes (kSpecUnrolledProbes) read at
// constant indices, one scalar read each: the storage buffer serves them best.
// With kSpecUniformFrame (no grid: every lane reads the same probe), the uniform block at
// the texels' indices, so that the component is a constant too.
float record_float(uint p, uint k) {
  if (kTexelRecords) return texelFetch(record_texels, int(p * kProbeTexels + k / 4u))[k % 4u];
  if (kUniformFrame) return frame_vec4[p * kProbeTexels + k / 4u][k % 4u];
  return frame[p * kProbeFloats + k];
}

// Float `at` of the frame buffer past the records (the curves, weights.glsl), from the
// uniform block where the records come from it.
float frame_float(uint at) {
  if (kUniformFrame) return frame_vec4[at / 4u][at % 4u];
  return frame[at];
}

#include "blend.glsl"
#include "weights.glsl"

// The ramp of component k (0 rotation, 1 stretch, 2 translation).
Ramp component_ramp(uint falloff, uint normalisation, uint k) {
  return Ramp(falloff, normalisation, (kSquarePowers & (1u << k)) != 0u, push.power[k],
              push.curve_offset[k], push.curve_count[k]);
}

// The point and the passes' running state, global so that the per-probe steps below can be
// called once per probe of the unrolled part (private to the invocation, like locals).
vec3 g_x;
Ramp g_ramp_rotation, g_ramp_stretch, g_ramp_translation;
RampSums g_sums_rotation, g_sums_stretch, g_sums_translation;
RampNormaliser g_normaliser_rotation, g_normaliser_stretch, g_normaliser_translation;
BlendSums g_blend;

// |x - c_p|², which pass 1 computes and pass 2 reuses.
float probe_squared_distance(WeightProbe probe) {
  const vec3 dx = g_x - probe.centre;
  return dot(dx, dx);
}

// Probe p's raw falloff weight for each ramp at g_x (one when the components are equal),
// and whether the point is on its centre for each.
struct RawWeights {
  float rotation, stretch, translation;
  bool on_rotation, on_stretch, on_translation;
};

RawWeights raw_weights(WeightProbe probe) {
  const float d2 = probe_squared_distance(probe);
  RawWeights raw;
  float floored = floored_squared_distance(g_ramp_rotation, probe, d2, raw.on_rotation);
  raw.rotation = falloff_weight(g_ramp_rotation, probe, floored);
  raw.stretch = raw.translation = raw.rotation;
  raw.on_stretch = raw.on_translation = raw.on_rotation;
  if (!kComponentsEqual) {
    floored = floored_squared_distance(g_ramp_stretch, probe, d2, raw.on_stretch);
    raw.stretch = falloff_weight(g_ramp_stretch, probe, floored);
    floored = floored_squared_distance(g_ramp_translation, probe, d2, raw.on_translation);
    raw.translation = falloff_weight(g_ramp_translation, probe, floored);
  }
  return raw;
}

// Pass 1, probe p: what normalisation needs; returns the raw weights for pass 2.
RawWeights pass_1_probe(uint p) {
  const RawWeights raw = raw_weights(load_weight_probe(p));
  ramp_sums_add(g_sums_rotation, g_ramp_rotation, raw.rotation, raw.on_rotation, p);
  if (!kComponentsEqual) {
    ramp_sums_add(g_sums_stretch, g_ramp_stretch, raw.stretch, raw.on_stretch, p);
    ramp_sums_add(g_sums_translation, g_ramp_translation, raw.translation, raw.on_translation, p);
  }
  return raw;
}

// Pass 2, probe p with its raw weights: its final weights, straight into the blend's sums.
void pass_2_probe(uint p, RawWeights raw) {
  const float w_rotation = ramp_weight(g_ramp_rotation, g_normaliser_rotation, raw.rotation, p);
  float w_stretch = w_rotation;
  float w_translation = w_rotation;
  if (!kComponentsEqual) {
    w_stretch = ramp_weight(g_ramp_stretch, g_normaliser_stretch, raw.stretch, p);
    w_translation = ramp_weight(g_ramp_translation, g_normaliser_translation, raw.translation, p);
  }
  blend_accumulate(g_blend, p, load_vec3(p, kProbeCentre), w_rotation, w_stretch, w_translation);
}

// With kUnrolledProbes = k in 1 .. kMaxUnrolledProbes, the passes are loops of exactly k
// trips that the driver unrolls into straight-line code, so that every record read is at a
// constant index: one scalar read on llvmpipe. probe_count = k is then a precondition. NIR
// unrolls a loop of constant trip count only while it is small, unless the loop indexes a
// local array of exactly that length with its counter: g_raw, pass 1's raw weights kept
// for pass 2 (in registers once unrolled), is that array. With 0 (or more than the maximum) one loop
// runs over probe_count probes: right for any count, but on llvmpipe every read in a loop
// goes lane by lane, and a loop that runs zero times still runs its body once, masked.
// Hence all or nothing, not an unrolled head and a looping tail.
const uint kUnrolled = !kProbeGrid && kUnrolledProbes <= kMaxUnrolledProbes ? kUnrolledProbes : 0u;
RawWeights g_raw[kUnrolled > 0u ? kUnrolled : 1u];

// The probes that the looping passes visit: j in [first, last) stands for probe
// probe_at(j). Without the grid, every probe (j is the probe). With the grid (kProbeGrid),
// the candidates of the point's cell, ascending as the C++ visits them, so the on-centre
// rule's first hit and every sum's order are the brute-force loop's less the probes of
// weight 0; a point outside the grid visits none and keeps the identity (every weight 0, so
// whatever the mask and envelope leave belongs to the identity, as without the grid).
struct ProbeRange {
  uint first, last;
};
uint g_grid_indices;  // where the grid's indices start in `frame`

// Float `at` of the frame buffer as a uint, at a per-lane index (the grid's cell starts and
// lists; with kSpecTexelRecords one fetch for all lanes, as record_float).
uint frame_uint(uint at) {
  if (kTexelRecords) return texelFetch(grid_texels, int(at)).x;
  return floatBitsToUint(frame[at]);
}

uint probe_at(uint j) { return kProbeGrid ? frame_uint(g_grid_indices + j) : j; }

uint grid_uint(uint at) { return floatBitsToUint(frame[push.grid_offset + at]); }

ProbeRange probes_to_visit(vec3 x) {
  if (!kProbeGrid) return ProbeRange(0u, push.probe_count);
  const uint grid = push.grid_offset;
  const vec3 origin = vec3(frame[grid + kGridOrigin], frame[grid + kGridOrigin + 1u],
                           frame[grid + kGridOrigin + 2u]);
  const uvec3 dims = uvec3(grid_uint(kGridDims), grid_uint(kGridDims + 1u), grid_uint(kGridDims + 2u));
  g_grid_indices = grid + grid_uint(kGridIndices);
  // Floor in float. x is finite (the host sends a point with a non-finite coordinate as
  // the origin and keeps its input, deform/point_isolation.hpp) and within 2^60 of the
  // origin, so the cell is a finite float, and `inside` is a plain range test.
  const vec3 cell = floor((x - origin) * frame[grid + kGridInverseCellSize]);
  const bool inside = all(greaterThanEqual(cell, vec3(0.0))) && all(lessThan(cell, vec3(dims)));
  const uvec3 c = inside ? uvec3(cell) : uvec3(0u);
  const uint at = grid + kGridCellStart + c.x + dims.x * (c.y + dims.y * c.z);
  const uint first = frame_uint(at);
  return ProbeRange(first, inside ? frame_uint(at + 1u) : first);
}

// The single pass, for every normalisation but softmax: linear, cap and none divide every
// weight of a ramp by one number, and every blended sum is linear in its weights (c̄ a
// ratio of them), so the sums of raw weights are scaled once at the end instead: one pass
// over the probes instead of two (about a third fewer operations on llvmpipe). The
// on-centre rule comes from the floor of the squared distance at (1e-12 r)²: the probe's
// weight is then 1e24 s / r, and every other weight's share rounds away in float32. It
// differs from the C++ only where two probes share a centre and the point sits on it.
const bool kSinglePass =
    kNormalisationRotation != kNormalisationSoftmax &&
    (kComponentsEqual || (kNormalisationStretch != kNormalisationSoftmax &&
                          kNormalisationTranslation != kNormalisationSoftmax));
float g_total_rotation, g_total_stretch, g_total_translation;

// The bits of a quiet NaN (deform_points writes them, never a NaN float).
const uint kQuietNanBits = 0x7fc00000u;

void single_pass_probe(uint p) {
  const WeightProbe probe = load_weight_probe(p);
  const RawWeights raw = raw_weights(probe);
  g_total_rotation += raw.rotation;
  if (!kComponentsEqual) {
    g_total_stretch += raw.stretch;
    g_total_translation += raw.translation;
  }
  // A grid's candidate mostly has weight 0 (its sphere meets the cell, not the point): its
  // blend data is then not read. Skipping a 0 changes no sum. On llvmpipe with points in
  // random order this measured neutral (the block runs when any of 8 lanes weighs, 86% of
  // trips at 8 in reach of 35 candidates; inactive lanes skip only their loads); it pays where
  // neighbouring points are neighbours in space (sorted caches) and on GPUs' wide warps.
  const bool weighs = raw.rotation != 0.0 || raw.stretch != 0.0 || raw.translation != 0.0;
  if (!kProbeGrid || weighs) {
    blend_accumulate(g_blend, p, probe.centre, raw.rotation, raw.stretch, raw.translation);
  }
}

// What a ramp's raw weights are multiplied by: 1/Σw (linear, where Σw > 0; cap, where
// Σw > 1) times the point's scale (normalise_weights, then point_weights' scale). A Σw
// below the smallest normal float counts as 0, as in ramp_normaliser (weights.glsl).
float single_pass_factor(Ramp ramp, float total, float scale) {
  if (kComponentsEqual) total = g_total_rotation;
  if (ramp.normalisation == kNormalisationLinear && total >= kFloatMinNormal) return scale / total;
  if (ramp.normalisation == kNormalisationCap && total > 1.0) return scale / total;
  return scale;
}

// Straight-line code for the first kUnrolled probes (kMaxUnrolledProbes = 32 = 4 x 8): each
// guard is a specialisation constant, folded when the pipeline is made.
#define SINGLE_PASS_PROBE(p) if ((p) < kUnrolled) single_pass_probe(p);
#define SINGLE_PASS_8(p)                                                                   \
  SINGLE_PASS_PROBE(p) SINGLE_PASS_PROBE((p) + 1u) SINGLE_PASS_PROBE((p) + 2u)            \
  SINGLE_PASS_PROBE((p) + 3u) SINGLE_PASS_PROBE((p) + 4u) SINGLE_PASS_PROBE((p) + 5u)     \
  SINGLE_PASS_PROBE((p) + 6u) SINGLE_PASS_PROBE((p) + 7u)

// A curve longer than the curve falloff reads (kMaxCurvePoints).
bool curve_too_long(Ramp ramp) {
  return ramp.falloff == kFalloffCurve && ramp.curve_count > kMaxCurvePoints;
}

// J^-T n scaled back to |n| (transform_normal): the cofactor matrix is det(J) J^-T, so only
// det's sign matters. Scale 0 where cof n is 0 (J of rank 1 or 0), so a zero normal stays
// zero; 1 where cof n is n (J the identity), so that the host gets the input back: the two
// squared lengths, or a division of 2.5 ulp (Vulkan's bound), need not give exactly 1.
// |cof n|² below the smallest normal float counts as 0 (the quotient then divides by 1).
vec3 transform_normal(mat3 j, vec3 n) {
  const vec3 c0 = cross(j[1], j[2]), c1 = cross(j[2], j[0]), c2 = cross(j[0], j[1]);
  const vec3 result = n.x * c0 + n.y * c1 + n.z * c2;
  const float length2 = dot(result, result);
  const bool zero = length2 < kFloatMinNormal;
  const float ratio = all(equal(result, n)) ? 1.0 : (zero ? 0.0 : sqrt(dot(n, n) / (zero ? 1.0 : length2)));
  return result * (dot(j[0], c0) < 0.0 ? -ratio : ratio);
}

void main() {
  const uint point_count = push.point_count;
  // A 2D dispatch (for more than 65535 workgroups) numbers points row by row.
  const uint gid = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * (gl_NumWorkGroups.x * gl_WorkGroupSize.x);
  const bool in_range = gid < point_count;
  const uint i = min(gid, max(point_count, 1u) - 1u);

  const vec3 x = vec3(rest[3u * i], rest[3u * i + 1u], rest[3u * i + 2u]);
  g_x = x;
  // point_scale: clamp(mask, 0, 1) times the envelope.
  const float scale = kHasMask ? clamp(mask[i], 0.0, 1.0) * push.envelope : push.envelope;

  // With equal components the rotation ramp serves all three (blended_map).
  g_ramp_rotation = component_ramp(kFalloffRotation, kNormalisationRotation, 0u);
  g_ramp_stretch = component_ramp(kFalloffStretch, kNormalisationStretch, 1u);
  g_ramp_translation = component_ramp(kFalloffTranslation, kNormalisationTranslation, 2u);
  const ProbeRange visit = probes_to_visit(x);

  if (kSinglePass) {
    // One pass of raw weights; each component's normalisation and scale afterwards.
    g_total_rotation = g_total_stretch = g_total_translation = 0.0;
    g_blend = blend_sums_init();
    if (kUnrolled == 0u) {
      for (uint j = visit.first; j < visit.last; ++j) single_pass_probe(probe_at(j));
    }
    SINGLE_PASS_8(0u) SINGLE_PASS_8(8u) SINGLE_PASS_8(16u) SINGLE_PASS_8(24u)
    scale_blend_sums(g_blend, single_pass_factor(g_ramp_rotation, g_total_rotation, scale),
                     single_pass_factor(g_ramp_stretch, g_total_stretch, scale),
                     single_pass_factor(g_ramp_translation, g_total_translation, scale));
  } else {
    // Pass 1: what normalisation needs.
    g_sums_rotation = ramp_sums_init();
    g_sums_stretch = ramp_sums_init();
    g_sums_translation = ramp_sums_init();
    if (kUnrolled == 0u) {
      for (uint j = visit.first; j < visit.last; ++j) pass_1_probe(probe_at(j));
    }
    for (uint p = 0u; p < kUnrolled; ++p) g_raw[p] = pass_1_probe(p);

    // Pass 2: each probe's final weights, accumulated by the blend.
    g_normaliser_rotation = ramp_normaliser(g_ramp_rotation, g_sums_rotation, scale);
    g_normaliser_stretch = ramp_normaliser(g_ramp_stretch, g_sums_stretch, scale);
    g_normaliser_translation = ramp_normaliser(g_ramp_translation, g_sums_translation, scale);
    g_blend = blend_sums_init();
    if (kUnrolled == 0u) {
      for (uint j = visit.first; j < visit.last; ++j) {
        const uint p = probe_at(j);
        pass_2_probe(p, raw_weights(load_weight_probe(p)));
      }
    }
    for (uint p = 0u; p < kUnrolled; ++p) pass_2_probe(p, g_raw[p]);
  }
  const Affine map = blend_finish(g_blend, vec3(push.origin[0], push.origin[1], push.origin[2]));

  // apply_map: the position, then each vector and normal attribute (attribute after
  // attribute, 3N floats each). A broken precondition (probe_count is not kUnrolledProbes,
  // a curve too long) shows as NaN positions, not as a quietly wrong deformation; so does a
  // blend that left float's range (g_out_of_range, scalar.glsl), which the host reports as
  // a non-finite result. The NaN is the bits of a quiet NaN, stored as they are.
  bool broken = g_out_of_range || (kUnrolled != 0u && push.probe_count != kUnrolled);
  broken = broken || curve_too_long(g_ramp_rotation);
  if (!kComponentsEqual) {
    broken = broken || curve_too_long(g_ramp_stretch) || curve_too_long(g_ramp_translation);
  }
  const uvec3 y = broken ? uvec3(kQuietNanBits) : floatBitsToUint(map.linear * x + map.offset);
  if (in_range) {
    deformed[3u * i] = y.x;
    deformed[3u * i + 1u] = y.y;
    deformed[3u * i + 2u] = y.z;
  }
  // A loop that runs zero times still costs llvmpipe one masked pass of its body, and a
  // loop of a push-constant count reads and writes lane by lane: counts given as
  // specialisation constants make both loops straight-line code, or nothing.
  const uint vector_count = kVectorCount == kRuntimeCount ? push.vector_count : kVectorCount;
  const uint normal_count = kNormalCount == kRuntimeCount ? push.normal_count : kNormalCount;
  for (uint k = 0u; k < vector_count; ++k) {
    const uint at = 3u * (k * point_count + i);
    const vec3 v = map.linear * vec3(vectors[at], vectors[at + 1u], vectors[at + 2u]);
    if (in_range) {
      vectors[at] = v.x;
      vectors[at + 1u] = v.y;
      vectors[at + 2u] = v.z;
    }
  }
  for (uint k = 0u; k < normal_count; ++k) {
    const uint at = 3u * (k * point_count + i);
    const vec3 n = transform_normal(map.linear, vec3(normals[at], normals[at + 1u], normals[at + 2u]));
    if (in_range) {
      normals[at] = n.x;
      normals[at + 1u] = n.y;
      normals[at + 2u] = n.z;
    }
  }
}
