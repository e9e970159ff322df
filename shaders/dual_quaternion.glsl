// Dual quaternions for rigid motions in float32 (Kavan, Collins, Žára & O'Sullivan,
// "Geometric skinning with approximate dual quaternion blending", ACM TOG 27(4), 2008): the
// GLSL twin of rigid_motion in math/dual_quaternion.cpp. q = real + ε dual, quaternions as
// (x, y, z, w); a unit one is x -> R(real) x + 2 (dual real*).vec.
#ifndef PROBEDEFORM_DUAL_QUATERNION_GLSL
#define PROBEDEFORM_DUAL_QUATERNION_GLSL

#include "quaternion.glsl"

// The rigid motion of a blended (not unit) dual quaternion: both parts divided by |real|,
// then R and t = 2 (dual real*).vec; the scalar part of dual real*, which is no
// translation, is dropped. A zero real part (weights that cancel; |real|² below the
// smallest normal float, as in rotation_matrix) gives the identity.
// With the division folded in: t = (2/|real|²) (real.w dual.v - dual.w real.v + real.v × dual.v).
void rigid_motion(vec4 real, vec4 dual, out mat3 rotation, out vec3 translation) {
  rotation = rotation_matrix(real);
  const float n2 = dot(real, real);
  const bool zero = n2 < kFloatMinNormal;
  const float s = zero ? 0.0 : 2.0 / (zero ? 1.0 : n2);
  translation = s * (real.w * dual.xyz - dual.w * real.xyz + cross(real.xyz, dual.xyz));
}

#endif  // PROBEDEFORM_DUAL_QUATERNION_GLSL
