// Scalar functions for the float32 twin of src/math, where GLSL's own are missing (expm1)
// or only loosely specified: Vulkan allows sin and cos an absolute error of 2^-11, acos
// that of atan (4096 ULP; Mesa's lowering is a ~1e-4 rational fit), exp 3 + 2|x| ULP. The
// closed forms of so3.glsl and sym3.glsl lose those errors straight into the points, so
// these are our own: Cody-Waite range reduction and the single-precision minimax
// polynomials of Cephes (S. Moshier), about 1 ULP on every device. The C++ counterpart is
// the libm call behind each (std::sin/cos via sin_cos of math/lanes.hpp, std::acos,
// std::exp, std::expm1).
//
// `precise` keeps the reductions' subtraction order: a compiler that reassociated or fused
// them could lose the low part that the split constants exist for.
//
// No Inf, no NaN: the shaders target Vulkan 1.1 SPIR-V, which cannot declare
// SignedZeroInfNanPreserve, so a device's compiler may assume that no float operand or
// result is infinite or NaN (and fold selects, compares and products on that assumption).
// So no value in these shaders is meant to be Inf or NaN: a quotient whose divisor may be 0
// divides by 1 where its result is discarded; a running maximum starts from a flag, not
// -inf; an exp beyond float's range clamps its exponent and says so (expm1_reduced), and a
// point whose blend left the range is written as NaN from integer bits (deform_points.comp),
// never through float arithmetic. The host sends no non-finite coordinate (such points go
// up as the origin and keep their input; deform/point_isolation.hpp) and checks every
// result with IEEE tests in C++, so a plain overflow of a finite product still shows there.
#ifndef PROBEDEFORM_SCALAR_GLSL
#define PROBEDEFORM_SCALAR_GLSL

// The constants and polynomials, shared with the simd kernel.
#include "float_maths.h"

// Set where a result of the point's blend went beyond float's range (exp_accurate, expm1,
// the exp of a stretch): deform_points.comp then writes the point as NaN, which the host
// reports as a non-finite result, as it would the infinity the maths stands for.
bool g_out_of_range = false;

// e^x is finite below this: e^88.72 = 3.3995e38 < FLT_MAX = 3.4028e38.
const float kExpFiniteMax = 88.72;

// sin x and cos x from one range reduction (math/lanes.hpp sin_cos): x = q π/2 + r,
// |r| <= π/4, then both polynomials and the quadrant's swap and signs. Accurate to ~1 ULP
// relative for |x| below a few thousand; in particular relative at small x, which
// Rodrigues' sin θ / θ needs.
void sin_cos(float x, out float s, out float c) {
  const float q = round(x * kTwoOverPi);
  precise float r = x - q * kHalfPi1;
  r = r - q * kHalfPi2;
  r = r - q * kHalfPi3;
  const float z = r * r;
  const float sin_r = PROBEDEFORM_SIN_REDUCED(r, z);
  const float cos_r = PROBEDEFORM_COS_REDUCED(z);
  // Quadrant q mod 4: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s) of r.
  const int quadrant = int(q);
  const bool swap = (quadrant & 1) != 0;
  const float sin_abs = swap ? cos_r : sin_r;
  const float cos_abs = swap ? sin_r : cos_r;
  s = ((quadrant & 2) != 0) ? -sin_abs : sin_abs;
  c = (((quadrant + 1) & 2) != 0) ? -cos_abs : cos_abs;
}

// sin x and cos x for |x| <= π/3 without range reduction (Smith's angle φ = acos(r)/3):
// Taylor series through x^11 and x^12, whose first omitted terms are below 3e-10 there.
void sin_cos_small(float x, out float s, out float c) {
  const float z = x * x;
  s = PROBEDEFORM_SIN_TAYLOR(x, z);
  c = PROBEDEFORM_COS_TAYLOR(z);
}

// acos x for x in [-1, 1] (std::acos), to ~1 ULP: asin on |x| <= 1/2 by its polynomial,
// beyond through acos|x| = 2 asin(sqrt((1 - |x|)/2)), whose 1 - |x| is exact (Sterbenz), so
// the result stays accurate up to x = ±1, where Smith's eigenvalues need it.
float acos_accurate(float x) {
  const float a = abs(x);
  const bool outer = a > 0.5;
  const float z = outer ? 0.5 * (1.0 - a) : a * a;
  const float t = outer ? sqrt(z) : a;
  const float asin_t = PROBEDEFORM_ASIN_REDUCED(t, z);
  const float acos_a = outer ? 2.0 * asin_t : kHalfPi - asin_t;  // acos |x|
  return x < 0.0 ? kPi - acos_a : acos_a;
}

// x = k ln 2 + r with |r| <= ln2/2 and expm1(r) by Cephes' expf polynomial, written as
// r + r² P(r): relative to expm1(r), not only to e^r. `two_k` = 2^k exactly. The argument is
// clamped so that 2^k stays a normal float: exp(-87.3) = 1.2e-38 stands in for anything
// smaller (absolute error below 1.2e-38). Above, k = 128 (only for x > 88.38, where the
// result is 2^127.5 or more) would be the bits of +inf: 2^k is held at 2^127 instead, and
// k (returned) says so; the result is then not e^x, and the caller must not use it.
float expm1_reduced(float x, out float two_k, out int k) {
  const float y = clamp(x, kExpArgumentMin, kExpArgumentMax);
  const float k_float = round(y * kInverseLn2);
  precise float r = y - k_float * kLn2Hi;
  r = r - k_float * kLn2Lo;
  k = int(k_float);
  two_k = intBitsToFloat((min(k, 127) + 127) << 23);
  return PROBEDEFORM_EXPM1_REDUCED(r);
}

// e^x for x <= 0 (std::exp), ~1 ULP: the softmax weights, which never leave the range.
float exp_nonpositive(float x) {
  float two_k;
  int k;
  const float em = expm1_reduced(x, two_k, k);
  return two_k + two_k * em;
}

// e^x (std::exp), ~1 ULP; sets g_out_of_range where it is beyond float (x > 88.38).
float exp_accurate(float x) {
  float two_k;
  int k;
  const float em = expm1_reduced(x, two_k, k);
  g_out_of_range = g_out_of_range || k > 127;
  return two_k + two_k * em;
}

// e^x - 1 (std::expm1), ~1 ULP relative for every x, 0 included: at |x| <= ln2/2 the
// polynomial itself (k = 0); beyond, 2^k expm1(r) + (2^k - 1), where 2^k - 1 is exact for
// |k| <= 24 and rounds to -1 below, and the relative error is that of a value >= 0.29.
// Sets g_out_of_range as exp_accurate does.
float expm1(float x) {
  float two_k;
  int k;
  const float em = expm1_reduced(x, two_k, k);
  g_out_of_range = g_out_of_range || k > 127;
  precise float result = two_k * em + (two_k - 1.0);
  return result;
}

// ln(1 + t) for |t| <= √2 - 1 (Cephes logf's polynomial): t - t²/2 + t³ P(t), ~1 ULP.
float log1p_reduced(float t) {
  const float z = t * t;
  const float p = PROBEDEFORM_LOG1P_P(t);
  return PROBEDEFORM_LOG1P_REDUCED(t, z, p);
}

// x^p (std::pow) for a normal x > 0, to a few ULP whatever the size of p log x. GLSL's pow
// is exp2(p log2 x) (llvmpipe's errs by 1.2e-6 relative at p = 1.5; Vulkan allows more),
// and any rounding of the product p log2 x, which can reach hundreds, becomes relative
// error in the weight. Here x = m 2^e with m in [√½, √2), and
//   p log2 x = p_hi e + (p_lo e + p log2 m),
// where p_hi, p with its low 8 significand bits cleared, times |e| <= 126 is exact; its
// integer part n goes into the exponent of the result, and only the small rest
// f + p_lo e + p log2 m (|.| <= 1/2 + |p|/2) meets rounding. `huge` where the result,
// 2^(k + n) (1 + expm1 r), would be 2^127.5 or more (+inf, or within a factor 1.42 of
// FLT_MAX); the value returned is then 0, and the caller takes its own bound instead.
float pow_accurate(float x, float p, out bool huge) {
  const int bits = floatBitsToInt(x);
  int e = ((bits >> 23) & 0xff) - 127;
  float m = intBitsToFloat((bits & 0x007fffff) | 0x3f800000);  // [1, 2)
  const bool high = m > kSqrt2;
  m = high ? 0.5 * m : m;
  e = high ? e + 1 : e;
  const float fe = float(e);
  const float p_hi = intBitsToFloat(floatBitsToInt(p) & int(0xffffff00u));
  const float p_lo = p - p_hi;
  precise const float a = p_hi * fe;
  const float n = round(a);
  precise const float f = a - n;
  precise const float z = f + (p_lo * fe + (p * kInverseLn2) * log1p_reduced(m - 1.0));
  // 2^n in two halves, so that the exponent field holds any n a float result can have.
  const int n_clamped = int(clamp(n, kPowExponentMin, kPowExponentMax));
  float two_k;
  int k;
  const float em = expm1_reduced(z * kLn2, two_k, k);
  // Below 2^127.5 neither factor nor product overflows (n1 and n2 share a sign); above, the
  // product is taken with n = 0, a finite number that is discarded.
  huge = k > 127 || k + n_clamped > 127;
  const int n_int = huge ? 0 : n_clamped;
  const int n1 = n_int / 2, n2 = n_int - n_int / 2;
  const float result = (two_k + two_k * em) * intBitsToFloat((n1 + 127) << 23) *
                       intBitsToFloat((n2 + 127) << 23);
  return huge ? 0.0 : result;
}

#endif  // PROBEDEFORM_SCALAR_GLSL
