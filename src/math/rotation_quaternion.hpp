#pragma once
// Unit quaternions as plain numbers of type T (double for the reference, float for the
// simd/GPU paths), for the attribute rules and the splat covariance: R(q), q(R) and the
// Hamilton product. Hamilton's convention: R(a ⊗ b) = R(a) R(b), v -> q v q*.
#include <cmath>

#include "math/so3_closed_form.hpp"  // detail::Mat3Of
#include "math/types.hpp"

namespace probedeform::detail {

inline Mat3Of<double> rows_of(const Mat3& m) {
  Mat3Of<double> rows;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) rows[i][k] = m(i, k);
  }
  return rows;
}

inline Mat3 matrix_of(const Mat3Of<double>& rows) {
  Mat3 m;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) m(i, k) = rows[i][k];
  }
  return m;
}

template <class T>
struct QuatOf {
  T w, x, y, z;
};

template <class T>
inline QuatOf<T> hamilton_product(const QuatOf<T>& a, const QuatOf<T>& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

template <class T>
inline T squared_norm(const QuatOf<T>& q) {
  return q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z;
}

// R(q / |q|); the zero quaternion gives the identity (as the 3DGS reference code's
// build_rotation does after its guarded normalisation).
template <class T>
inline Mat3Of<T> rotation_of(const QuatOf<T>& q) {
  const T n2 = squared_norm(q);
  const T s = n2 > T(0) ? T(2) / n2 : T(0);
  const T xx = s * q.x * q.x, yy = s * q.y * q.y, zz = s * q.z * q.z;
  const T xy = s * q.x * q.y, xz = s * q.x * q.z, yz = s * q.y * q.z;
  const T wx = s * q.w * q.x, wy = s * q.w * q.y, wz = s * q.w * q.z;
  return {{{T(1) - (yy + zz), xy - wz, xz + wy},
           {xy + wz, T(1) - (xx + zz), yz - wx},
           {xz - wy, yz + wx, T(1) - (xx + yy)}}};
}

// q(R) of a rotation matrix, unit, w >= 0. Shepperd's method: the square root is taken of
// the largest of 1 + tr R, 1 + 2 R_ii - tr R (4 w², 4 x², 4 y², 4 z²), so it never divides by
// a small number. A matrix that is a rotation only to rounding gives the nearest such q to
// rounding.
template <class T>
inline QuatOf<T> quaternion_of(const Mat3Of<T>& r) {
  const T trace = r[0][0] + r[1][1] + r[2][2];
  QuatOf<T> q;
  if (trace >= r[0][0] && trace >= r[1][1] && trace >= r[2][2]) {
    const T s = T(2) * std::sqrt(T(1) + trace);  // 4 w
    q = {T(0.25) * s, (r[2][1] - r[1][2]) / s, (r[0][2] - r[2][0]) / s, (r[1][0] - r[0][1]) / s};
  } else if (r[0][0] >= r[1][1] && r[0][0] >= r[2][2]) {
    const T s = T(2) * std::sqrt(T(1) + r[0][0] - r[1][1] - r[2][2]);  // 4 x
    q = {(r[2][1] - r[1][2]) / s, T(0.25) * s, (r[0][1] + r[1][0]) / s, (r[0][2] + r[2][0]) / s};
  } else if (r[1][1] >= r[2][2]) {
    const T s = T(2) * std::sqrt(T(1) - r[0][0] + r[1][1] - r[2][2]);  // 4 y
    q = {(r[0][2] - r[2][0]) / s, (r[0][1] + r[1][0]) / s, T(0.25) * s, (r[1][2] + r[2][1]) / s};
  } else {
    const T s = T(2) * std::sqrt(T(1) - r[0][0] - r[1][1] + r[2][2]);  // 4 z
    q = {(r[1][0] - r[0][1]) / s, (r[0][2] + r[2][0]) / s, (r[1][2] + r[2][1]) / s, T(0.25) * s};
  }
  const T scale = (q.w < T(0) ? T(-1) : T(1)) / std::sqrt(squared_norm(q));
  return {q.w * scale, q.x * scale, q.y * scale, q.z * scale};
}

}  // namespace probedeform::detail
