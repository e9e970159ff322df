#pragma once
// The closed forms behind sym3.hpp, on a symmetric 3x3 matrix kept as its 6 unique entries:
// the one implementation that exp_sym / log_sym / eigenvalues_sym (Mat3, in sym3.cpp) and
// the deformer's lie kernel (deform/lie_kernel.cpp) share. Templates on the number type T:
// double, or Lanes for a block of matrices at once (math/lanes.hpp).
//
// Eigenvalues by Smith's trigonometric form (one acos, one sincos); a spectral function
// f(Y) in Newton's divided-difference form, which needs no eigenvectors and so stays exact
// at repeated and near-repeated eigenvalues:
//
//   f(Y) = f[λ1] I + f[λ1,λ2] (Y - λ1 I) + f[λ1,λ2,λ3] (Y - λ1 I)(Y - λ2 I)
//
// (the interpolating polynomial of f at the eigenvalues, which equals f(Y) for symmetric Y
// by Cayley-Hamilton). For exp the divided differences take two exp and two expm1.
//
// Branches are written as selects (if_less, if_equal, clamp) so that a block of matrices
// runs them as whole vectors; only libm calls run lane by lane.
#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>

#include "math/lanes.hpp"
#include "math/types.hpp"

namespace probedeform {

// A symmetric 3x3 matrix as its 6 unique entries.
template <class T>
struct Sym3Of {
  T xx, yy, zz;  // diagonal
  T xy, xz, yz;  // (0,1), (0,2), (1,2) = (1,0), (2,0), (2,1)
};
using Sym3 = Sym3Of<double>;

// (Y + Yᵀ)/2 of any 3x3 Y (exactly Y's entries when Y is symmetric).
inline Sym3 to_sym3(const Mat3& y) {
  return {y(0, 0), y(1, 1), y(2, 2), 0.5 * (y(0, 1) + y(1, 0)), 0.5 * (y(0, 2) + y(2, 0)), 0.5 * (y(1, 2) + y(2, 1))};
}

inline Mat3 to_mat3(const Sym3& s) {
  Mat3 m;
  m << s.xx, s.xy, s.xz,  //
      s.xy, s.yy, s.yz,   //
      s.xz, s.yz, s.zz;
  return m;
}

namespace detail {

// Below this eigenvalue spread (relative, for exp additively since exp(Y + cI) = e^c exp(Y))
// the second divided difference is replaced by f''(mean)/2. Its error, O(spread) relative,
// multiplies (Y - λ1)(Y - λ2), whose norm is at most spread²: O(1e-18) in all.
inline constexpr double kConfluentSpread = 1e-6;

// Eigenvalues λ1 >= λ2 >= λ3.
template <class T>
using Eigenvalues = std::array<T, 3>;

// f(λ1), f[λ1, λ2] and f[λ1, λ2, λ3] of a scalar function at the eigenvalues.
template <class T>
struct DividedDifferences {
  T f1;
  T d1;
  T d2;
};

// Smith (1961): the eigenvalues of B = (Y - qI)/p, q = tr(Y)/3, p² = tr((Y - qI)²)/6, are
// 2 cos(φ + 2πk/3) with cos 3φ = r = det(B)/2 and φ = acos(r)/3 in [0, π/3].
template <class T>
struct SmithReduction {
  T q;
  T p;  // 0 when Y = qI
  T r;  // in [-1, 1]
};

template <class T>
inline SmithReduction<T> smith_reduction(const Sym3Of<T>& y) {
  const T q = (y.xx + y.yy + y.zz) / 3.0;
  const T off = y.xy * y.xy + y.xz * y.xz + y.yz * y.yz;
  const T b_xx = y.xx - q, b_yy = y.yy - q, b_zz = y.zz - q;
  const T p2 = b_xx * b_xx + b_yy * b_yy + b_zz * b_zz + 2.0 * off;
  const T p = sqrt(p2 / 6.0);
  // B's entries divided by p (not multiplied by 1/p): near a repeated pair, r below moves
  // λ by up to ~2000 p per unit, so one more rounding in B shows in log_sym's last digits.
  const T xx = b_xx / p, yy = b_yy / p, zz = b_zz / p;
  const T xy = y.xy / p, xz = y.xz / p, yz = y.yz / p;
  const T det = xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz);
  const T half_det = 0.5 * det;
  // Y = qI (p = 0, B undefined): any r; 0 keeps acos quiet.
  return {q, if_equal(p2, 0.0, 0.0, p), if_equal(p2, 0.0, 0.0, clamp(half_det, -1.0, 1.0))};
}

// φ = acos(r)/3.
template <class T>
inline T smith_angle(const SmithReduction<T>& s) {
  const T acos_r = each([](double r) { return std::acos(r); }, s.r);
  return acos_r / 3.0;
}

// Eigenvalues in descending order from cos φ and sin φ: the largest is q + 2p cos φ, the
// smallest q + 2p cos(φ + 2π/3) = q - p (cos φ + √3 sin φ), from the same sincos.
template <class T>
inline Eigenvalues<T> smith_eigenvalues(const SmithReduction<T>& s, const T& cos_phi, const T& sin_phi) {
  const T largest = s.q + 2.0 * s.p * cos_phi;
  const T smallest = s.q - s.p * (cos_phi + std::numbers::sqrt3 * sin_phi);
  const T middle = 3.0 * s.q - largest - smallest;
  // Rounding can put `middle` a hair outside [smallest, largest]. At p = 0 all are q.
  return {if_equal(s.p, 0.0, s.q, largest), if_equal(s.p, 0.0, s.q, clamp(middle, smallest, largest)),
          if_equal(s.p, 0.0, s.q, smallest)};
}

// Eigenvalues in descending order: one acos, one sincos.
template <class T>
inline Eigenvalues<T> eigenvalues_sym3(const Sym3Of<T>& y) {
  const SmithReduction<T> s = smith_reduction(y);
  T sin_phi, cos_phi;
  sin_cos(smith_angle(s), sin_phi, cos_phi);
  return smith_eigenvalues(s, cos_phi, sin_phi);
}

// Divided differences of exp, shifted to λ2 (e^a = e^λ2 e^(a - λ2)): with the gaps
// h1 = λ1 - λ2 >= 0 and h2 = λ2 - λ3 >= 0,
//   f[λ1, λ2] = e^λ2 expm1(h1) / h1,   f[λ2, λ3] = e^λ2 (-expm1(-h2)) / h2,
// both exact to rounding for every gap, 0 included: two exp and two expm1, or at a
// confluent spread exp of the mean instead of the second expm1.
template <class T>
inline DividedDifferences<T> exp_divided_differences(const Eigenvalues<T>& l) {
  const T h1 = l[0] - l[1];
  const T h2 = l[1] - l[2];
  const T spread = l[0] - l[2];
  const T mean = (l[0] + l[1] + l[2]) / 3.0;
  T exp1, exp2, expm1_h1, tail;  // tail: expm1(-h2), or e^mean where confluent
  for (std::size_t k = 0; k < lane_count<T>; ++k) {
    lane(exp1, k) = std::exp(lane(l[0], k));
    lane(exp2, k) = std::exp(lane(l[1], k));
    lane(expm1_h1, k) = std::expm1(lane(h1, k));
    lane(tail, k) = lane(spread, k) < kConfluentSpread ? std::exp(lane(mean, k)) : std::expm1(-lane(h2, k));
  }
  const T d1 = if_equal(h1, 0.0, exp2, T(exp2 * (expm1_h1 / h1)));
  const T d23 = if_equal(h2, 0.0, exp2, T(exp2 * (-tail / h2)));
  const T d2 = if_less(spread, kConfluentSpread, T(0.5 * tail), T((d1 - d23) / spread));
  return {exp1, d1, d2};
}

// Newton's form f(λ1) I + f[λ1,λ2] A + f[λ1,λ2,λ3] A B with A = Y - λ1 I, B = Y - λ2 I.
// A and B commute, so A B is symmetric; its rounding is symmetrised, (A B + B A)/2, as the
// Mat3 form (A B + (A B)ᵀ)/2 does.
template <class T>
inline Sym3Of<T> spectral_function(const Sym3Of<T>& y, const Eigenvalues<T>& l, const DividedDifferences<T>& d) {
  const T a_xx = y.xx - l[0], a_yy = y.yy - l[0], a_zz = y.zz - l[0];
  const T b_xx = y.xx - l[1], b_yy = y.yy - l[1], b_zz = y.zz - l[1];
  const T& xy = y.xy;  // off-diagonal entries of A and of B
  const T& xz = y.xz;
  const T& yz = y.yz;
  // (A B)_ii, and (A B)_ij + (A B)_ji = (A B)_ij + (B A)_ij for i < j.
  const T ab_xx = a_xx * b_xx + xy * xy + xz * xz;
  const T ab_yy = xy * xy + a_yy * b_yy + yz * yz;
  const T ab_zz = xz * xz + yz * yz + a_zz * b_zz;
  const T ab_xy = (a_xx * xy + xy * b_yy + xz * yz) + (b_xx * xy + xy * a_yy + xz * yz);
  const T ab_xz = (a_xx * xz + xy * yz + xz * b_zz) + (b_xx * xz + xy * yz + xz * a_zz);
  const T ab_yz = (xy * xz + a_yy * yz + yz * b_zz) + (xy * xz + b_yy * yz + yz * a_zz);
  return {d.f1 + (d.d1 * a_xx + d.d2 * ab_xx), d.f1 + (d.d1 * a_yy + d.d2 * ab_yy), d.f1 + (d.d1 * a_zz + d.d2 * ab_zz),
          d.d1 * xy + d.d2 * (0.5 * ab_xy),    d.d1 * xz + d.d2 * (0.5 * ab_xz),    d.d1 * yz + d.d2 * (0.5 * ab_yz)};
}

// exp(Y) for Y in sym(3): symmetric positive definite.
template <class T>
inline Sym3Of<T> exp_sym3(const Sym3Of<T>& y) {
  const Eigenvalues<T> l = eigenvalues_sym3(y);
  return spectral_function(y, l, exp_divided_differences(l));
}

}  // namespace detail
}  // namespace probedeform
