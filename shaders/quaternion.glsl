// Unit quaternions in float32, (x, y, z, w) as in the probe record: the GLSL side of what
// the quat blend (math/blend.cpp blend_quat) takes from Eigen's Quaternion and from
// math/dual_quaternion.cpp (dot, normalised_or_identity, toRotationMatrix).
#ifndef PROBEDEFORM_QUATERNION_GLSL
#define PROBEDEFORM_QUATERNION_GLSL

#include "float_maths.h"  // kFloatMinNormal

const vec4 kQuaternionIdentity = vec4(0.0, 0.0, 0.0, 1.0);

// R(q / |q|) of any q, or I when q = 0 (normalised_or_identity, then toRotationMatrix),
// without the square root: with s = 2/|q|², I - s (|v|² I - v vᵀ) + s w [v]x is the rotation
// of q/|q| exactly. |q|² below the smallest normal float counts as 0 (it is 0 where
// denormals are flushed, as on lavapipe), so that 2/|q|² stays finite.
mat3 rotation_matrix(vec4 q) {
  const float n2 = dot(q, q);
  const bool zero = n2 < kFloatMinNormal;
  const float s = zero ? 0.0 : 2.0 / (zero ? 1.0 : n2);
  const vec3 sv = s * q.xyz;
  const float xx = sv.x * q.x, yy = sv.y * q.y, zz = sv.z * q.z;
  const float xy = sv.x * q.y, xz = sv.x * q.z, yz = sv.y * q.z;
  const float xw = sv.x * q.w, yw = sv.y * q.w, zw = sv.z * q.w;
  return mat3(1.0 - (yy + zz), xy + zw, xz - yw,   // column 0
              xy - zw, 1.0 - (xx + zz), yz + xw,   // column 1
              xz + yw, yz - xw, 1.0 - (xx + yy));  // column 2
}

#endif  // PROBEDEFORM_QUATERNION_GLSL
