#pragma once
// A Gaussian splat's shape under a linear map J (math.md "Gaussian splats"):
//
//   Σ = R(q) diag(e^{2 s}) R(q)ᵀ,  q = rot / |rot| (w x y z),  s = scale = log σ
//   Σ' = J Σ Jᵀ = R' diag(σ'²) R'ᵀ,  scale' = log σ',  rot' = q(R'), det R' = +1, w >= 0
//
// Only Σ' is defined: the order of the three axes and their signs are free.
//
// Method: Σ' is never formed. Σ' = A Aᵀ with A = J R(q) diag(σ), and the one-sided Jacobi
// SVD of A (Hestenes: rotate pairs of A's columns until they are orthogonal) gives R' (the
// columns' directions) and σ' (their lengths). Each σ' so comes out to a relative accuracy
// of about cond(J)·ε even when the splat is very thin: an eigen-decomposition of the formed
// Σ' has an absolute error of ε·|Σ'| in every eigenvalue, so its thinnest axis would be
// known only to about ε·σ_max²/σ_min² relative (Eigen's SelfAdjointEigenSolver: 1.5e-5 in
// double for a splat 1e-6 as thick as it is wide; nothing left in float). The axes stay in
// their input order where J leaves them orthogonal (no rotation is needed), so a sequence of
// frames does not swap them.
//
// Templates on the number type T (double for the reference, float for the simd/GPU paths).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

#include "math/rotation_quaternion.hpp"
#include "math/so3_closed_form.hpp"  // detail::Mat3Of
#include "math/types.hpp"

namespace probedeform {

template <class T>
struct SplatShapeOf {
  std::array<T, 3> log_scale;  // scale_0..2: log σ
  detail::QuatOf<T> rotation;  // rot_0..3: w x y z, not necessarily unit
};

struct SplatShape {
  Vec3 log_scale = Vec3::Zero();             // scale_0..2
  Vec4 rotation = Vec4(1.0, 0.0, 0.0, 0.0);  // rot_0..3, w x y z, not necessarily unit
};

// Σ of a splat (the zero quaternion counts as the identity rotation).
Mat3 splat_covariance(const SplatShape& splat);

// The splat's shape after J: Σ' = J Σ Jᵀ as (scale', rot'), rot' unit with w >= 0. J exactly
// the identity returns the input, bit for bit. A σ' of 0 (J singular) gives scale' = -inf.
SplatShape deform_splat_shape(const Mat3& j, const SplatShape& splat);
template <class T>
SplatShapeOf<T> deform_splat_shape(const detail::Mat3Of<T>& j, const SplatShapeOf<T>& splat);

// The shape whose Σ is A Aᵀ · e^{2 log_unit} (A's columns scaled by e^{log_unit}).
template <class T>
SplatShapeOf<T> splat_shape_from_factor(detail::Mat3Of<T> a, T log_unit = T(0));

namespace detail {

// Two columns count as orthogonal where |cos| between them is below this many ε: the
// rounding of a 3-term dot product and of the rotation itself, so that float, too, stops
// (at 1 ε, 2 in 100,000 random float inputs still rotated after 16 sweeps).
inline constexpr double kSplatJacobiTolerance = 4.0;
// Sweeps of the one-sided Jacobi: it converges quadratically and a 3x3 factor is orthogonal
// to rounding after 2 to 5 sweeps; the cap only bounds a pathological input.
inline constexpr int kSplatJacobiSweeps = 16;

template <class T>
inline T column_dot(const Mat3Of<T>& a, int p, int q) {
  return a[0][p] * a[0][q] + a[1][p] * a[1][q] + a[2][p] * a[2][q];
}

// A unit vector orthogonal to the unit vector u.
template <class T>
inline std::array<T, 3> any_orthogonal(const std::array<T, 3>& u) {
  // Cross u with the axis it is least aligned with.
  const T ax = std::abs(u[0]), ay = std::abs(u[1]), az = std::abs(u[2]);
  std::array<T, 3> v = ax <= ay && ax <= az ? std::array<T, 3>{T(0), -u[2], u[1]}
                       : ay <= az           ? std::array<T, 3>{u[2], T(0), -u[0]}
                                            : std::array<T, 3>{-u[1], u[0], T(0)};
  const T n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return {v[0] / n, v[1] / n, v[2] / n};
}

}  // namespace detail

template <class T>
SplatShapeOf<T> splat_shape_from_factor(detail::Mat3Of<T> a, T log_unit) {
  // A scaled by a power of two (exactly) to a largest entry in [0.5, 1), so that the squared
  // column products below neither overflow nor underflow for any J a rig can give.
  T largest = T(0);
  for (const auto& row : a) {
    for (const T& entry : row) largest = std::max(largest, std::abs(entry));
  }
  if (largest > T(0) && std::isfinite(largest)) {
    int exponent = 0;
    static_cast<void>(std::frexp(largest, &exponent));
    for (auto& row : a) {
      for (T& entry : row) entry = std::ldexp(entry, -exponent);
    }
    log_unit += T(exponent) * T(std::numbers::ln2);
  }
  constexpr T eps = std::numeric_limits<T>::epsilon();
  const T tolerance2 = T(detail::kSplatJacobiTolerance) * T(detail::kSplatJacobiTolerance) * eps * eps;
  // Beyond this |ζ|, sqrt(1 + ζ²) = |ζ| to rounding (and ζ² might overflow).
  const T large_zeta = T(1) / std::sqrt(eps);
  constexpr int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  for (int sweep = 0; sweep < detail::kSplatJacobiSweeps; ++sweep) {
    bool rotated = false;
    for (const auto& pair : kPairs) {
      const int p = pair[0], q = pair[1];
      const T alpha = detail::column_dot(a, p, p);
      const T beta = detail::column_dot(a, q, q);
      const T gamma = detail::column_dot(a, p, q);
      if (!(gamma * gamma > tolerance2 * (alpha * beta))) continue;  // orthogonal to rounding
      rotated = true;
      // The smaller of the two angles that make columns p and q orthogonal: |t| <= 1.
      const T zeta = (beta - alpha) / (T(2) * gamma);
      const T abs_zeta = std::abs(zeta);
      const T sign = zeta >= T(0) ? T(1) : T(-1);
      const T t = abs_zeta > large_zeta ? sign / (T(2) * abs_zeta) : sign / (abs_zeta + std::sqrt(T(1) + zeta * zeta));
      const T c = T(1) / std::sqrt(T(1) + t * t);
      const T s = c * t;
      for (int i = 0; i < 3; ++i) {
        const T ap = a[i][p], aq = a[i][q];
        a[i][p] = c * ap - s * aq;
        a[i][q] = s * ap + c * aq;
      }
    }
    if (!rotated) break;
  }

  std::array<T, 3> sigma;
  for (int k = 0; k < 3; ++k) sigma[k] = std::sqrt(detail::column_dot(a, k, k));
  SplatShapeOf<T> shape;
  for (int k = 0; k < 3; ++k) shape.log_scale[k] = std::log(sigma[k]) + log_unit;

  // Axes by decreasing σ: the first two from the columns (the second re-orthogonalised
  // against the first, or any orthogonal direction where σ is 0), the third their cross
  // product, signed so that det R' = +1 whatever the order.
  int i0 = 0;
  if (sigma[1] > sigma[i0]) i0 = 1;
  if (sigma[2] > sigma[i0]) i0 = 2;
  int i1 = (i0 + 1) % 3, i2 = (i0 + 2) % 3;
  const bool even = sigma[i1] >= sigma[i2];
  if (!even) std::swap(i1, i2);
  if (!(sigma[i0] > T(0))) {
    shape.rotation = {T(1), T(0), T(0), T(0)};  // Σ' = 0 (or NaN): any axes
    return shape;
  }
  std::array<std::array<T, 3>, 3> axis;  // axis[k]: column k of R'
  for (int i = 0; i < 3; ++i) axis[i0][i] = a[i][i0] / sigma[i0];
  const T along = axis[i0][0] * a[0][i1] + axis[i0][1] * a[1][i1] + axis[i0][2] * a[2][i1];
  std::array<T, 3> v;
  for (int i = 0; i < 3; ++i) v[i] = a[i][i1] - along * axis[i0][i];
  const T v_length = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (v_length > T(0)) {
    for (int i = 0; i < 3; ++i) axis[i1][i] = v[i] / v_length;
  } else {
    axis[i1] = detail::any_orthogonal(axis[i0]);
  }
  // (i0, i1, i2) is an even permutation of (0, 1, 2) exactly when i1 follows i0 cyclically.
  const T handedness = even ? T(1) : T(-1);
  const std::array<T, 3>& u = axis[i0];
  const std::array<T, 3>& w = axis[i1];
  axis[i2] = {handedness * (u[1] * w[2] - u[2] * w[1]), handedness * (u[2] * w[0] - u[0] * w[2]),
              handedness * (u[0] * w[1] - u[1] * w[0])};
  detail::Mat3Of<T> r;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) r[i][k] = axis[k][i];
  }
  shape.rotation = detail::quaternion_of(r);
  return shape;
}

template <class T>
SplatShapeOf<T> deform_splat_shape(const detail::Mat3Of<T>& j, const SplatShapeOf<T>& splat) {
  bool identity = true;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) identity = identity && j[i][k] == T(i == k ? 1 : 0);
  }
  if (identity) return splat;
  // σ relative to the largest, so that e^s neither overflows nor underflows needlessly.
  T unit = std::max(splat.log_scale[0], std::max(splat.log_scale[1], splat.log_scale[2]));
  if (!std::isfinite(unit)) unit = T(0);
  const detail::Mat3Of<T> r = detail::rotation_of(splat.rotation);
  std::array<T, 3> sigma;
  for (int k = 0; k < 3; ++k) sigma[k] = std::exp(splat.log_scale[k] - unit);
  detail::Mat3Of<T> a;  // J R diag(σ)
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      a[i][k] = (j[i][0] * r[0][k] + j[i][1] * r[1][k] + j[i][2] * r[2][k]) * sigma[k];
    }
  }
  return splat_shape_from_factor(a, unit);
}

}  // namespace probedeform
