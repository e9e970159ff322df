// The general matrix exponential in float32: the GLSL twin of exp_matrix in
// math/matrix_function.cpp (3x3 for log3, 4x4 with last row 0 for log4).
//
// Scaling and squaring with the diagonal Padé approximant r7 = q7(A)^-1 p7(A) (Higham,
// "The scaling and squaring method for the matrix exponential revisited", SIAM J. Matrix
// Anal. Appl. 26(4), 2005): A is scaled by 2^-s until its 1-norm is at most θ7 = 3.9257,
// where r7 reaches single precision in backward error (Higham 2005, Table 2.1,
// u = 2^-24), then squared s times. The C++ picks degree 3..13 for double; in float one
// degree serves: the log3/log4 blends meet norms up to about π plus the stretch, so s is
// 0 or 1, and lower degrees would save a matrix product only below norm 1.9.
//
// A 4x4 matrix with last row 0, [[L, b], [0, 0]], is kept as (L, b): every polynomial in it
// is [[p(L), p̃ b], [0, p(0)]] (block triangular), and exp of it is [[e^L, φ(L) b], [0, 1]]
// with the last row exact, as the C++ sets it. The Padé accuracy of the b column is set by
// L alone (r7(A)'s corner block is the divided difference (r7(L) - 1)/L times b), so s
// comes from ||L||_1, not from the 4x4 norm: a translation far from the chunk's origin
// costs no squarings, and rounding stays relative to |b|.
#ifndef PROBEDEFORM_MATRIX_FUNCTION_GLSL
#define PROBEDEFORM_MATRIX_FUNCTION_GLSL

const float kPade7Theta = 3.925724783138660;

// p7's coefficients b_j / b_0 (b = 17297280, 8648640, 1995840, 277200, 25200, 1512, 56, 1):
// q7(A) = V - U and p7(A) = V + U with U the odd and V the even part.
const float kPade7B1 = 0.5;
const float kPade7B2 = 0.11538461538461539;    // 3/26
const float kPade7B3 = 0.016025641025641024;   // 5/312
const float kPade7B4 = 0.001456876456876457;   // 5/3432
const float kPade7B5 = 8.741258741258741e-05;  // 1/11440
const float kPade7B6 = 3.2375032375032376e-06; // 1/308880
const float kPade7B7 = 5.781255781255781e-08;  // 1/17297280

// No more squarings than this: only a non-finite or absurd (> 1e19) norm reaches it.
const int kMaxSquarings = 64;

// The 1-norm (largest column sum of |entries|); GLSL's m[c] is column c.
float norm1(mat3 m) {
  const vec3 ones = vec3(1.0);
  return max(max(dot(abs(m[0]), ones), dot(abs(m[1]), ones)), dot(abs(m[2]), ones));
}

// exp([[l, b], [0, 0]]) = [[e, t], [0, 1]].
void exp_matrix(mat3 l, vec3 b, out mat3 e, out vec3 t) {
  // s = floor(log2(norm/θ7)) + 1 when norm > θ7: ceil(log2) but for an exact power of 2,
  // where it squares once more than needed. Read off the exponent bits.
  const float excess = norm1(l) * (1.0 / kPade7Theta);
  const int exponent = ((floatBitsToInt(excess) >> 23) & 0xff) - 127;
  const int s = excess > 1.0 ? min(exponent + 1, kMaxSquarings) : 0;
  const float scale = intBitsToFloat((127 - s) << 23);  // 2^-s, exact
  const mat3 a = l * scale;
  const vec3 a_b = b * scale;
  // Powers A^k = [[L^k, L^(k-1) b], [0, 0]] for k >= 1.
  const mat3 a2 = a * a;
  const mat3 a4 = a2 * a2;
  const mat3 a6 = a4 * a2;
  const vec3 a2_b = a * a_b;
  const vec3 a4_b = a2 * a2_b;
  const vec3 a6_b = a4 * a2_b;
  const mat3 identity = mat3(1.0);
  // U = A (b7 A^6 + b5 A^4 + b3 A^2 + b1 I), V = b6 A^6 + b4 A^4 + b2 A^2 + b0 I.
  const mat3 inner = kPade7B7 * a6 + kPade7B5 * a4 + kPade7B3 * a2 + kPade7B1 * identity;
  const vec3 inner_b = kPade7B7 * a6_b + kPade7B5 * a4_b + kPade7B3 * a2_b;
  const mat3 u = a * inner;
  const vec3 u_b = a * inner_b + kPade7B1 * a_b;
  const mat3 v = kPade7B6 * a6 + kPade7B4 * a4 + kPade7B2 * a2 + identity;
  // r7 = (V - U)^-1 (V + U). With corners b0 = 1 on both, the b column of the quotient is
  // (V - U)_L^-1 ((V + U)_b - (V - U)_b) = (V - U)_L^-1 (2 U_b) (V's own b column cancels),
  // and its corner is 1.
  // V - U is well conditioned at norms up to θ7, so the adjugate inverse does.
  const mat3 q_inverse = inverse(v - u);
  mat3 r = q_inverse * (v + u);
  vec3 r_b = q_inverse * (2.0 * u_b);
  // [[E, t], [0, 1]]² = [[E², E t + t], [0, 1]], s times (as many as the lane needs).
  for (int k = 0; k < s; ++k) {
    r_b = r * r_b + r_b;
    r = r * r;
  }
  e = r;
  t = r_b;
}

// exp(M) of a 3x3 matrix.
mat3 exp_matrix(mat3 m) {
  mat3 e;
  vec3 t;
  exp_matrix(m, vec3(0.0), e, t);
  return e;
}

#endif  // PROBEDEFORM_MATRIX_FUNCTION_GLSL
