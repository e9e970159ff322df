#pragma once
// exp([ω]x) by Rodrigues' formula: the one implementation that exp_so3 (so3.cpp) and the
// deformer's lie kernel (deform/lie_kernel.cpp) share. A template on the number type T:
// double, or Lanes for a block of rotation vectors at once (math/lanes.hpp).
//
//   exp([ω]x) = I + a [ω]x + b [ω]x²,  a = sin θ / θ,  b = (1 - cos θ) / θ²,  θ = |ω|
//
// with [ω]x² = ω ωᵀ - θ² I written out entry by entry. Both coefficients come from one
// sincos of θ/2: sin θ = 2 sin(θ/2) cos(θ/2), 1 - cos θ = 2 sin²(θ/2) (no cancellation at
// small θ).
#include <array>

#include "math/lanes.hpp"
#include "math/types.hpp"

namespace probedeform::detail {

// Below this angle a and b are taken from their Taylor series: the series' next terms are
// below θ⁴/120 ≈ 1e-18 there.
inline constexpr double kSmallAngle = 1e-4;

// A 3x3 matrix as rows of numbers of type T.
template <class T>
using Mat3Of = std::array<std::array<T, 3>, 3>;

template <class T>
inline Mat3Of<T> exp_so3_closed_form(const T& x, const T& y, const T& z) {
  const T xx = x * x, yy = y * y, zz = z * z;
  const T theta2 = xx + yy + zz;
  const T theta = sqrt(theta2);
  const T half = 0.5 * theta;
  T s, c;
  sin_cos(half, s, c);
  const T a = if_less(theta, kSmallAngle, T(1.0 - theta2 / 6.0 * (1.0 - theta2 / 20.0)),
                      T(2.0 * s * c / theta));  // sin θ / θ
  const T b = if_less(theta, kSmallAngle, T(0.5 - theta2 / 24.0 * (1.0 - theta2 / 30.0)),
                      T(2.0 * s * s / theta2));  // (1 - cos θ) / θ²
  const T bxy = b * (x * y), bxz = b * (x * z), byz = b * (y * z);
  const T ax = a * x, ay = a * y, az = a * z;
  return {{{T(1.0 - b * (yy + zz)), T(bxy - az), T(bxz + ay)},
           {T(bxy + az), T(1.0 - b * (xx + zz)), T(byz - ax)},
           {T(bxz - ay), T(byz + ax), T(1.0 - b * (xx + yy))}}};
}

inline Mat3 exp_so3_closed_form(const Vec3& omega) {
  const Mat3Of<double> r = exp_so3_closed_form(omega.x(), omega.y(), omega.z());
  Mat3 m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = r[i][j];
  }
  return m;
}

}  // namespace probedeform::detail
