// Symmetric 3x3 matrices in float32: the GLSL twin of math/sym3_closed_form.hpp
// (eigenvalues_sym3, exp_sym3 behind math/sym3.cpp's eigenvalues_sym and exp_sym).
//
// Eigenvalues by Smith's trigonometric form (one acos, one sincos); exp(Y) in Newton's
// divided-difference form, which needs no eigenvectors and so stays exact at repeated and
// near-repeated eigenvalues:
//
//   exp(Y) = e^λ1 I + f[λ1,λ2] (Y - λ1 I) + f[λ1,λ2,λ3] (Y - λ1 I)(Y - λ2 I)
//
// (the interpolating polynomial of exp at the eigenvalues, equal to exp(Y) for symmetric Y
// by Cayley-Hamilton). Near a double eigenvalue Smith's eigenvalues are only good to
// ~sqrt(ε)·p, but the interpolation forgives it: the error of exp(Y) goes as the product of
// two node errors, ε p². One exp and two expm1 per matrix.
#ifndef PROBEDEFORM_SYM3_GLSL
#define PROBEDEFORM_SYM3_GLSL

#include "scalar.glsl"

// A symmetric 3x3 matrix as its 6 unique entries, in the record's order.
struct Sym3 {
  vec3 diagonal;      // xx, yy, zz
  vec3 off_diagonal;  // xy, xz, yz
};

Sym3 sym3_zero() { return Sym3(vec3(0.0), vec3(0.0)); }

// The full matrix (symmetric, so column-major and row-major agree).
mat3 to_mat3(Sym3 s) {
  return mat3(s.diagonal.x, s.off_diagonal.x, s.off_diagonal.y,
              s.off_diagonal.x, s.diagonal.y, s.off_diagonal.z,
              s.off_diagonal.y, s.off_diagonal.z, s.diagonal.z);
}

// Smith (1961): the eigenvalues of B = (Y - qI)/p, q = tr(Y)/3, p² = tr((Y - qI)²)/6, are
// 2 cos(φ + 2πk/3) with cos 3φ = r = det(B)/2 and φ = acos(r)/3 in [0, π/3]. p = 0 (and
// r = 0, which keeps acos quiet) when Y = qI, or so nearly that p² is below the smallest
// normal float (a spread of 1e-19: a device that flushes denormals, as lavapipe, sees 0
// there; 1/p would overflow on one that does not), and the inversesqrt then takes 1.
void smith_reduction(Sym3 y, out float q, out float p, out float r) {
  q = (y.diagonal.x + y.diagonal.y + y.diagonal.z) * (1.0 / 3.0);
  const vec3 b_diagonal = y.diagonal - q;
  const vec3 o = y.off_diagonal;
  const float p2 = dot(b_diagonal, b_diagonal) + 2.0 * dot(o, o);
  const float p2_sixth = p2 * (1.0 / 6.0);
  const bool scalar = p2_sixth < kFloatMinNormal;
  const float p_raw = sqrt(p2_sixth);
  // 1/p for B's six entries from inversesqrt, beside the sqrt rather than after it (this
  // chain is the kernel's critical path): its ULP or two in B is of the size of the
  // rounding in r itself, and the exp above forgives what it does at a repeated pair.
  const float inverse_p = inversesqrt(scalar ? 1.0 : p2_sixth);
  const float xx = b_diagonal.x * inverse_p, yy = b_diagonal.y * inverse_p,
              zz = b_diagonal.z * inverse_p;
  const float xy = o.x * inverse_p, xz = o.y * inverse_p, yz = o.z * inverse_p;
  const float det = xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz);
  p = scalar ? 0.0 : p_raw;
  r = scalar ? 0.0 : clamp(0.5 * det, -1.0, 1.0);
}

// Eigenvalues in descending order from q, p and φ: the largest is q + 2p cos φ, the
// smallest q + 2p cos(φ + 2π/3) = q - p (cos φ + √3 sin φ), from the same sincos; the middle
// one from the trace, clamped between (rounding can put it a hair outside).
vec3 smith_eigenvalues(float q, float p, float cos_phi, float sin_phi) {
  const float largest = q + 2.0 * p * cos_phi;
  const float smallest = q - p * (cos_phi + kSqrt3 * sin_phi);
  const float middle = clamp(3.0 * q - largest - smallest, smallest, largest);
  return p == 0.0 ? vec3(q) : vec3(largest, middle, smallest);
}

// Eigenvalues λ1 >= λ2 >= λ3 (math/sym3.cpp eigenvalues_sym): one acos, one sincos.
vec3 eigenvalues_sym(Sym3 y) {
  float q, p, r;
  smith_reduction(y, q, p, r);
  float sin_phi, cos_phi;
  sin_cos_small(acos_accurate(r) * (1.0 / 3.0), sin_phi, cos_phi);
  return smith_eigenvalues(q, p, cos_phi, sin_phi);
}

// f[λ1], f[λ1,λ2] and f[λ1,λ2,λ3] of exp (exp_divided_differences), shifted to λ2 with the
// gaps h1 = λ1 - λ2 >= 0 and h2 = λ2 - λ3 >= 0:
//   e^λ1 = e^λ2 (1 + expm1(h1)),  f[λ1,λ2] = e^λ2 expm1(h1)/h1,  f[λ2,λ3] = e^λ2 (-expm1(-h2))/h2,
// exact to rounding for every gap, 0 included. e^λ1 from e^λ2 saves an exp; it overflows
// early only for a spread beyond 88, far past any stretch (e^88 = 1.6e38). Below a spread of
// kConfluentSpread (float_maths.h, where its bound is derived) f[λ1,λ2,λ3] is e^mean / 2.
// A gap below the smallest normal float takes the confluent value e^λ2 (expm1(h)/h = 1 to
// rounding there); each reciprocal divides by 1 where its quotient is not taken, so no
// 1/0 is formed. Where e^λ1 would leave float's range (λ1 >= 88.72, or the exp or expm1
// of λ2 or h1 say so), g_out_of_range is set.
vec3 exp_divided_differences(vec3 l) {
  const float h1 = l.x - l.y;
  const float h2 = l.y - l.z;
  const float spread = l.x - l.z;
  const float mean = (l.x + l.y + l.z) * (1.0 / 3.0);
  const bool gap1 = h1 >= kFloatMinNormal, gap2 = h2 >= kFloatMinNormal;
  const bool confluent = spread < kConfluentSpread;
  // The reciprocals first, beside the exponentials, so that no division waits on them.
  const float inverse_h1 = 1.0 / (gap1 ? h1 : 1.0), inverse_h2 = 1.0 / (gap2 ? h2 : 1.0),
              inverse_spread = 1.0 / (confluent ? 1.0 : spread);
  const float exp_l2 = exp_accurate(l.y);
  const float expm1_h1 = expm1(h1);
  const float expm1_h2 = expm1(-h2);
  g_out_of_range = g_out_of_range || l.x >= kExpFiniteMax;
  const float f1 = exp_l2 + exp_l2 * expm1_h1;
  const float d1 = gap1 ? exp_l2 * (expm1_h1 * inverse_h1) : exp_l2;
  const float d23 = gap2 ? exp_l2 * (-expm1_h2 * inverse_h2) : exp_l2;
  const float d2 = confluent ? 0.5 * (exp_l2 + exp_l2 * (mean - l.y)) : (d1 - d23) * inverse_spread;
  return vec3(f1, d1, d2);
}

// Newton's form f(λ1) I + f[λ1,λ2] A + f[λ1,λ2,λ3] A B with A = Y - λ1 I, B = Y - λ2 I
// (spectral_function). A and B commute, so A B is symmetric; its off-diagonal rounding is
// symmetrised, (A B + B A)/2, as the C++ does.
Sym3 spectral_function(Sym3 y, vec3 l, vec3 d) {
  const vec3 a = y.diagonal - l.x;  // A's diagonal
  const vec3 b = y.diagonal - l.y;  // B's diagonal
  const float xy = y.off_diagonal.x, xz = y.off_diagonal.y, yz = y.off_diagonal.z;
  const float xy2 = xy * xy, xz2 = xz * xz, yz2 = yz * yz;
  const vec3 ab_diagonal = vec3(a.x * b.x + xy2 + xz2, xy2 + a.y * b.y + yz2, xz2 + yz2 + a.z * b.z);
  // (A B)_ij + (B A)_ij for i < j: the diagonal sums a + b meet each off-diagonal entry.
  const vec3 ab_off = vec3((a.x + b.x + a.y + b.y) * xy + 2.0 * (xz * yz),
                           (a.x + b.x + a.z + b.z) * xz + 2.0 * (xy * yz),
                           (a.y + b.y + a.z + b.z) * yz + 2.0 * (xy * xz));
  return Sym3(d.x + (d.y * a + d.z * ab_diagonal),
              d.y * y.off_diagonal + d.z * (0.5 * ab_off));
}

// exp(Y) for Y in sym(3) (math/sym3.cpp exp_sym): symmetric positive definite.
Sym3 exp_sym(Sym3 y) {
  const vec3 l = eigenvalues_sym(y);
  return spectral_function(y, l, exp_divided_differences(l));
}

#endif  // PROBEDEFORM_SYM3_GLSL
