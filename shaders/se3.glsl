// exp of se(3) in float32: the GLSL twin of exp_se3 in math/se3.cpp.
//
// With θ = |ω|, K = [ω]x and h = θ/2, the twist ξ = (ω, u) exponentiates to
//   x -> exp(K) x + V u,  V = I + A K + B K²,  A = (1 - cos θ)/θ² = 2 sin²h/θ²,
//                                             B = (θ - sin θ)/θ³
// so V u = u + A (ω × u) + B ω × (ω × u). One sincos of h serves R and V.
#ifndef PROBEDEFORM_SE3_GLSL
#define PROBEDEFORM_SE3_GLSL

#include "so3.glsl"

// Below this θ² (θ < 0.5) A and B come from their Taylor series: in float the closed form
// of B loses 6ε/θ² to cancellation in θ - sin θ (1e-5 relative at θ = 0.1; its absolute
// effect on V u stays ~ε|u|, but the series costs nothing more). Through θ⁶ the first term
// left out is below 1e-9 relative at θ = 0.5.
const float kSe3SmallAngle2 = 0.25;

// x -> rotation x + translation = exp(ξ) x for the twist ξ = (omega, u).
void exp_se3(vec3 omega, vec3 u, out mat3 rotation, out vec3 translation) {
  const float theta2 = dot(omega, omega);
  float a, b, sin_half, cos_half;
  rodrigues_coefficients(theta2, a, b, sin_half, cos_half);
  rotation = rodrigues(omega, a, b);
  const float theta = sqrt(theta2);
  const bool small = theta2 < kSe3SmallAngle2;
  // A is Rodrigues' b; B from sin θ = 2 sin h cos h.
  const float big_a = small ? 0.5 - theta2 * (1.0 / 24.0 - theta2 * (1.0 / 720.0 - theta2 * (1.0 / 40320.0)))
                            : b;
  // The closed form's divisor is 1 where the series serves (no 0/0 at θ = 0).
  const float big_b = small ? 1.0 / 6.0 - theta2 * (1.0 / 120.0 - theta2 * (1.0 / 5040.0 - theta2 * (1.0 / 362880.0)))
                            : (theta - 2.0 * sin_half * cos_half) / (small ? 1.0 : theta2 * theta);
  const vec3 w_u = cross(omega, u);
  translation = u + big_a * w_u + big_b * cross(omega, w_u);
}

#endif  // PROBEDEFORM_SE3_GLSL
