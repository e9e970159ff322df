// Blending the probes' transforms with per-point weights in float32: the GLSL twin of
// src/math/blend.cpp (one branch per blend mode, as blend_lie, blend_lie_origin, ...), and of
// math/lie_compose.hpp's compose_lie.
//
// blend() takes whole weight vectors; here the weights arrive one probe at a time (pass 2
// of weights.glsl), so each mode is split into blend_accumulate, the sums over the probes,
// and blend_finish, the closed forms on those sums. Which weights feed which sum follows
// blend.hpp: quantities that mix components (se3's twist, dq's motion, log3's log Â, log4's
// log A, linear's A) take the rotation weights, Y or S - I the stretch weights, t̄ and c̄
// the translation weights.
//
// Every position-like quantity is relative to the chunk's origin o (deform_layout.h): the
// record's centres, offsets and conjugated motions, the rest and the deformed points. Every
// mode but lie-origin is equivariant under that translation, so it blends exactly as the C++
// does in world coordinates. lie-origin blends about the world origin,
//   y = J x + Σ w_i T(A_i)   =>   y - o = J (x - o) + (J - I) o + Σ w_i T(A_i),
// with T(A_i) in world coordinates in the record and o from the push constants.
//
// Expects the including shader to declare `float record_float(uint probe, uint k)` (float k
// of a probe's record, k a constant: deform_points.comp reads it from a storage or a texel
// buffer) and the specialisation constant kBlendMode.
#ifndef PROBEDEFORM_BLEND_GLSL
#define PROBEDEFORM_BLEND_GLSL

#include "dual_quaternion.glsl"
#include "matrix_function.glsl"
#include "se3.glsl"
#include "so3.glsl"
#include "sym3.glsl"

// x -> linear x + offset.
struct Affine {
  mat3 linear;
  vec3 offset;
};

// The sums over the probes; each mode uses its own few (the rest fold away).
struct BlendSums {
  vec3 omega;            // lie, lie-origin: Σ w_rot ω; se3: the twist's ω
  vec3 u;                // se3: the twist's u; lie-origin, linear: Σ w T(A_i); log4: Σ w T(log A)
  Sym3 stretch;          // Σ w_str Y (lie, lie-origin, se3) or Σ w_str (S - I) (quat, dq)
  vec3 displacement;     // Σ w_tr t
  vec3 centre;           // Σ |w_tr| c
  float centre_weight;   // Σ |w_tr|
  mat3 linear;           // log3: Σ w log Â; log4: Σ w L(log A); linear: Σ w (Â - I)
  vec4 real;             // quat: Σ ±w q; dq: Σ ±w real
  vec4 dual;             // dq: Σ ±w dual
  float rotation_weight; // quat, dq: Σ w_rot (the identity takes 1 - Σ w_rot)
  vec4 reference;        // quat, dq: q of the first probe with nonzero rotation weight
  bool has_reference;
};

BlendSums blend_sums_init() {
  return BlendSums(vec3(0.0), vec3(0.0), sym3_zero(), vec3(0.0), vec3(0.0), 0.0, mat3(0.0),
                   vec4(0.0), vec4(0.0), 0.0, vec4(0.0), false);
}

// Floats k .. of probe p's record (record_float of the including shader; k a constant).
vec3 load_vec3(uint p, uint k) {
  return vec3(record_float(p, k), record_float(p, k + 1u), record_float(p, k + 2u));
}

vec4 load_vec4(uint p, uint k) {
  return vec4(record_float(p, k), record_float(p, k + 1u), record_float(p, k + 2u), record_float(p, k + 3u));
}

Sym3 load_sym3(uint p, uint k) { return Sym3(load_vec3(p, k), load_vec3(p, k + 3u)); }

// A 3x3 matrix stored row-major with `stride` floats a row (3, or 4 for a 3x4 block).
mat3 load_mat3_rows(uint p, uint k, uint stride) {
  const vec3 row0 = load_vec3(p, k), row1 = load_vec3(p, k + stride), row2 = load_vec3(p, k + 2u * stride);
  return mat3(row0.x, row1.x, row2.x, row0.y, row1.y, row2.y, row0.z, row1.z, row2.z);
}

void add_scaled(inout Sym3 sum, float w, Sym3 y) {
  sum.diagonal += w * y.diagonal;
  sum.off_diagonal += w * y.off_diagonal;
}

// The quat and dq modes' sign: toward the first probe with nonzero rotation weight. The
// probes before it have weight 0, so their sign does not matter, and the reference can be
// picked up on the way: blend.cpp's first_weighted without a pass of its own.
float hemisphere_sign(inout BlendSums s, vec4 q, float w_rotation) {
  const bool first = !s.has_reference && w_rotation != 0.0;
  s.reference = first ? q : s.reference;
  s.has_reference = s.has_reference || first;
  return dot(q, s.reference) < 0.0 ? -1.0 : 1.0;
}

// Probe p's share, with its rotation, stretch and translation weights.
void blend_accumulate(inout BlendSums s, uint p, vec3 centre, float w_rotation,
                      float w_stretch, float w_translation) {
  const uint mode = kProbeModeData;
  if (kBlendMode == kBlendLie || kBlendMode == kBlendLieOrigin || kBlendMode == kBlendSe3) {
    s.omega += w_rotation * load_vec3(p, mode);
    add_scaled(s.stretch, w_stretch, load_sym3(p, kProbeStretch));
  }
  if (kBlendMode == kBlendLieOrigin) s.u += w_translation * load_vec3(p, mode + 3u);
  if (kBlendMode == kBlendSe3) s.u += w_rotation * load_vec3(p, mode + 3u);
  if (kBlendMode == kBlendLog3) s.linear += w_rotation * load_mat3_rows(p, mode, 3u);
  if (kBlendMode == kBlendLog4) {
    s.linear += w_rotation * load_mat3_rows(p, mode, 4u);
    s.u += w_rotation * vec3(record_float(p, mode + 3u), record_float(p, mode + 7u), record_float(p, mode + 11u));
  }
  if (kBlendMode == kBlendLinear) {
    s.linear += w_rotation * load_mat3_rows(p, mode, 3u);
    s.u += w_rotation * load_vec3(p, mode + 9u);
  }
  if (kBlendMode == kBlendQuat || kBlendMode == kBlendDq) {
    const vec4 real = load_vec4(p, mode);
    const float w = hemisphere_sign(s, real, w_rotation) * w_rotation;
    s.real += w * real;
    if (kBlendMode == kBlendDq) s.dual += w * load_vec4(p, mode + 4u);
    s.rotation_weight += w_rotation;
    add_scaled(s.stretch, w_stretch, load_sym3(p, kProbeStretch));
  }
  if (kBlendMode == kBlendLie || kBlendMode == kBlendSe3 || kBlendMode == kBlendLog3 ||
      kBlendMode == kBlendQuat || kBlendMode == kBlendDq) {
    const float a = abs(w_translation);
    s.centre += a * centre;
    s.centre_weight += a;
  }
  if (kBlendMode == kBlendLie || kBlendMode == kBlendLog3 || kBlendMode == kBlendQuat) {
    s.displacement += w_translation * load_vec3(p, kProbeDisplacement);
  }
}

// The sums of raw weights times each component's factor (the single pass of
// deform_points.comp): every sum is linear in its weights. c̄ is a ratio of |w| sums, which a
// factor >= 0 leaves alone, except that with no translation weight left it is the C++'s
// world origin (blended_centre).
void scale_blend_sums(inout BlendSums s, float f_rotation, float f_stretch, float f_translation) {
  s.omega *= f_rotation;
  s.u *= kBlendMode == kBlendLieOrigin ? f_translation : f_rotation;
  s.stretch.diagonal *= f_stretch;
  s.stretch.off_diagonal *= f_stretch;
  s.displacement *= f_translation;
  s.linear *= f_rotation;
  s.real *= f_rotation;
  s.dual *= f_rotation;
  s.rotation_weight *= f_rotation;
  s.centre_weight = f_translation != 0.0 ? s.centre_weight : 0.0;
}

// c̄ = Σ |w| c / Σ |w| (blended_centre). With all weights 0 the C++ takes the world origin,
// -o here: it still matters when only the translation weights vanish. A Σ |w| below the
// smallest normal float counts as 0 (it is 0 where denormals are flushed, as on lavapipe),
// so that its reciprocal stays finite.
vec3 blended_centre(BlendSums s, vec3 origin) {
  const bool weighed = s.centre_weight >= kFloatMinNormal;
  return weighed ? s.centre * (1.0 / (weighed ? s.centre_weight : 1.0)) : -origin;
}

// S̄ = I + Σ w (S_i - I) of quat and dq (blended_stretch).
mat3 blended_stretch(BlendSums s) {
  return to_mat3(Sym3(s.stretch.diagonal + 1.0, s.stretch.off_diagonal));
}

// x -> J (x - c̄) + c̄ + t̄ (about_centre).
Affine about_centre(mat3 j, vec3 centre, vec3 displacement) {
  return Affine(j, (centre + displacement) - j * centre);
}

// x -> G (S (x - c̄) + c̄) for a rigid G = (rotation, translation) (rigid_after_stretch).
Affine rigid_after_stretch(mat3 rotation, vec3 translation, mat3 stretch, vec3 centre) {
  return Affine(rotation * stretch, rotation * (centre - stretch * centre) + translation);
}

// The blended map at the point; `origin` is o, the chunk's origin in world coordinates.
Affine blend_finish(BlendSums s, vec3 origin) {
  if (kBlendMode == kBlendLie) {
    // compose_lie: exp([ω̄]x) exp(Ȳ) about c̄, then t̄.
    const mat3 j = exp_so3(s.omega) * to_mat3(exp_sym(s.stretch));
    return about_centre(j, blended_centre(s, origin), s.displacement);
  }
  if (kBlendMode == kBlendLieOrigin) {
    const mat3 j = exp_so3(s.omega) * to_mat3(exp_sym(s.stretch));
    return Affine(j, s.u + (j - mat3(1.0)) * origin);
  }
  if (kBlendMode == kBlendSe3) {
    mat3 rotation;
    vec3 translation;
    exp_se3(s.omega, s.u, rotation, translation);
    return rigid_after_stretch(rotation, translation, to_mat3(exp_sym(s.stretch)),
                               blended_centre(s, origin));
  }
  if (kBlendMode == kBlendLog3) {
    return about_centre(exp_matrix(s.linear), blended_centre(s, origin), s.displacement);
  }
  if (kBlendMode == kBlendLog4) {
    mat3 e;
    vec3 t;
    exp_matrix(s.linear, s.u, e, t);
    return Affine(e, t);
  }
  if (kBlendMode == kBlendQuat) {
    const vec4 q = s.real + (1.0 - s.rotation_weight) * kQuaternionIdentity;
    return about_centre(rotation_matrix(q) * blended_stretch(s), blended_centre(s, origin),
                        s.displacement);
  }
  if (kBlendMode == kBlendDq) {
    // The identity (1, 0) takes the weight the probes leave.
    const vec4 real = s.real + (1.0 - s.rotation_weight) * kQuaternionIdentity;
    mat3 rotation;
    vec3 translation;
    rigid_motion(real, s.dual, rotation, translation);
    return rigid_after_stretch(rotation, translation, blended_stretch(s), blended_centre(s, origin));
  }
  // kBlendLinear: x + Σ w (A_i x - x) = (I + Σ w (Â_i - I)) x + Σ w T(A_i).
  return Affine(mat3(1.0) + s.linear, s.u);
}

#endif  // PROBEDEFORM_BLEND_GLSL
