// exp([ω]x) by Rodrigues' formula in float32: the GLSL twin of math/so3_closed_form.hpp
// (exp_so3_closed_form, which math/so3.cpp's exp_so3 and the lie kernel share).
//
//   exp([ω]x) = I + a [ω]x + b [ω]x²,  a = sin θ / θ,  b = (1 - cos θ) / θ²,  θ = |ω|
//
// with [ω]x² = ω ωᵀ - θ² I written out entry by entry, both coefficients from one sincos of
// θ/2: sin θ = 2 sin(θ/2) cos(θ/2), 1 - cos θ = 2 sin²(θ/2), free of cancellation at small
// θ. GLSL matrices are column-major: m[column][row].
#ifndef PROBEDEFORM_SO3_GLSL
#define PROBEDEFORM_SO3_GLSL

#include "scalar.glsl"

// a = sin θ / θ and b = (1 - cos θ) / θ² from θ², and the sincos of θ/2 they came from
// (se3.glsl reuses it for sin θ); below kSmallAngle2 (float_maths.h) from their series.
void rodrigues_coefficients(float theta2, out float a, out float b, out float sin_half,
                            out float cos_half) {
  const bool small = theta2 < kSmallAngle2;
  // sqrt and a division rather than inversesqrt: θ/2 feeds the sincos, where an error of
  // a few ULP of θ (several turns) shows in R; below kSmallAngle2 the quotient is discarded
  // (series), and it divides by 1 there, so that θ = 0 makes no 0/0.
  const float theta = sqrt(theta2);
  sin_cos(0.5 * theta, sin_half, cos_half);
  const float sin_half_over_theta = sin_half / (small ? 1.0 : theta);
  a = small ? 1.0 - theta2 * kRodriguesA2 : 2.0 * cos_half * sin_half_over_theta;
  b = small ? 0.5 - theta2 * kRodriguesB2 : 2.0 * sin_half_over_theta * sin_half_over_theta;
}

// I + a [ω]x + b [ω]x² for given a and b.
mat3 rodrigues(vec3 omega, float a, float b) {
  const vec3 sq = omega * omega;
  const float bxy = b * (omega.x * omega.y), bxz = b * (omega.x * omega.z),
              byz = b * (omega.y * omega.z);
  const vec3 aw = a * omega;
  return mat3(1.0 - b * (sq.y + sq.z), bxy + aw.z, bxz - aw.y,   // column 0
              bxy - aw.z, 1.0 - b * (sq.x + sq.z), byz + aw.x,   // column 1
              bxz + aw.y, byz - aw.x, 1.0 - b * (sq.x + sq.y));  // column 2
}

// exp([ω]x) (math/so3.cpp exp_so3).
mat3 exp_so3(vec3 omega) {
  float a, b, sin_half, cos_half;
  rodrigues_coefficients(dot(omega, omega), a, b, sin_half, cos_half);
  return rodrigues(omega, a, b);
}

#endif  // PROBEDEFORM_SO3_GLSL
