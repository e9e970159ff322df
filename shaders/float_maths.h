// The constants and polynomials of the float32 maths, in the one place that both GLSL
// (scalar.glsl, so3.glsl, sym3.glsl, weights.glsl, through GL_GOOGLE_include_directive) and
// C++ (src/simd/simd_kernel.inc) read, so that the two twins cannot drift apart: the range
// reductions' split constants, the minimax coefficients of Cephes (S. Moshier), the Taylor
// series, the small-angle and confluence thresholds and the weights' floors and caps.
//
// Each polynomial is a macro in Horner form, for both languages parse it to the same
// expression tree (the same roundings, and the same contractions where a compiler fuses
// a * b + c): its arguments are plain variables, scalars in GLSL, vectors of lanes in C++
// (GCC's vector extension takes the float constants lane by lane). The algorithms around
// them, and why each is accurate, are in scalar.glsl.
//
// Every literal carries the `f` suffix, which GLSL 4.50 accepts as well: the values are the
// floats nearest the decimals, the same in both languages.
#ifndef PROBEDEFORM_FLOAT_MATHS_H
#define PROBEDEFORM_FLOAT_MATHS_H

#ifdef __cplusplus
namespace probedeform::float_maths {
#define PROBEDEFORM_FLOAT inline constexpr float
#else
#define PROBEDEFORM_FLOAT const float
#endif

PROBEDEFORM_FLOAT kPi = 3.14159265358979f;
PROBEDEFORM_FLOAT kHalfPi = 1.57079632679490f;
PROBEDEFORM_FLOAT kSqrt2 = 1.41421356237310f;
PROBEDEFORM_FLOAT kSqrt3 = 1.73205080756888f;
PROBEDEFORM_FLOAT kLn2 = 0.693147180559945f;
PROBEDEFORM_FLOAT kInverseLn2 = 1.44269504088896f;  // 1 / ln 2 = log2 e
PROBEDEFORM_FLOAT kTwoOverPi = 0.636619772367581f;

// The smallest normal float: an on-centre threshold (1e-12 r)² below it (r < 1.1e-7) would
// flush to 0 on devices without denormals, and a point exactly on the centre (d² = 0) would
// escape the rule; flooring it keeps d² = 0 on-centre, as in double. Also the cutoff
// falloff's floor of (r - d) / r, whose power must stay finite.
PROBEDEFORM_FLOAT kFloatMinNormal = 1.17549435e-38f;

// The largest inverse-falloff weight: far above any weight of a point off a centre, far
// enough below float's 3.4e38 that sums of a few dozen of them times probe data stay finite.
PROBEDEFORM_FLOAT kMaxInverseWeight = 1e30f;

// --- sin and cos (sin_cos) ---------------------------------------------------------------

// π/2 in three parts: the first two have 12 significant bits, so q times either is exact
// for |q| < 4096 (|x| < 6400), and x - q·c1 is exact (Sterbenz). The third part leaves a
// residue of 6e-18 q.
PROBEDEFORM_FLOAT kHalfPi1 = 1.57080078125f;
PROBEDEFORM_FLOAT kHalfPi2 = -4.453584551811218e-06f;
PROBEDEFORM_FLOAT kHalfPi3 = -8.705515752716053e-10f;

// Cephes sinf and cosf on |r| <= π/4, z = r²: sin r = r + r z P(z), cos r = 1 - z/2 + z² Q(z).
PROBEDEFORM_FLOAT kSinP0 = -1.6666654611e-1f;
PROBEDEFORM_FLOAT kSinP1 = 8.3321608736e-3f;
PROBEDEFORM_FLOAT kSinP2 = -1.9515295891e-4f;
PROBEDEFORM_FLOAT kCosP0 = 4.166664568298827e-2f;
PROBEDEFORM_FLOAT kCosP1 = -1.388731625493765e-3f;
PROBEDEFORM_FLOAT kCosP2 = 2.443315711809948e-5f;

#define PROBEDEFORM_SIN_REDUCED(r, z) ((r) + (r) * (z) * (kSinP0 + (z) * (kSinP1 + (z) * kSinP2)))
#define PROBEDEFORM_COS_REDUCED(z) \
  (1.0f - 0.5f * (z) + (z) * (z) * (kCosP0 + (z) * (kCosP1 + (z) * kCosP2)))

// Taylor series of sin through x^11 and cos through x^12 (sin_cos_small, |x| <= π/3, where
// the first omitted terms are below 3e-10), z = x².
PROBEDEFORM_FLOAT kSinTaylor3 = -1.0f / 6.0f;
PROBEDEFORM_FLOAT kSinTaylor5 = 1.0f / 120.0f;
PROBEDEFORM_FLOAT kSinTaylor7 = -1.0f / 5040.0f;
PROBEDEFORM_FLOAT kSinTaylor9 = 1.0f / 362880.0f;
PROBEDEFORM_FLOAT kSinTaylor11 = -1.0f / 39916800.0f;
PROBEDEFORM_FLOAT kCosTaylor4 = 1.0f / 24.0f;
PROBEDEFORM_FLOAT kCosTaylor6 = -1.0f / 720.0f;
PROBEDEFORM_FLOAT kCosTaylor8 = 1.0f / 40320.0f;
PROBEDEFORM_FLOAT kCosTaylor10 = -1.0f / 3628800.0f;
PROBEDEFORM_FLOAT kCosTaylor12 = 1.0f / 479001600.0f;

#define PROBEDEFORM_SIN_TAYLOR(x, z)                                                          \
  ((x) + (x) * (z) * (kSinTaylor3 + (z) * (kSinTaylor5 + (z) * (kSinTaylor7 + (z) * (kSinTaylor9 + \
   (z) * kSinTaylor11)))))
#define PROBEDEFORM_COS_TAYLOR(z)                                                             \
  (1.0f - 0.5f * (z) + (z) * (z) * (kCosTaylor4 + (z) * (kCosTaylor6 + (z) * (kCosTaylor8 +      \
   (z) * (kCosTaylor10 + (z) * kCosTaylor12)))))

// --- acos (acos_accurate) ----------------------------------------------------------------

// Cephes asinf on |t| <= 1/2, z = t²: asin t = t + t z P(z).
PROBEDEFORM_FLOAT kAsinP0 = 1.6666752422e-1f;
PROBEDEFORM_FLOAT kAsinP1 = 7.4953002686e-2f;
PROBEDEFORM_FLOAT kAsinP2 = 4.5470025998e-2f;
PROBEDEFORM_FLOAT kAsinP3 = 2.4181311049e-2f;
PROBEDEFORM_FLOAT kAsinP4 = 4.2163199048e-2f;

#define PROBEDEFORM_ASIN_REDUCED(t, z) \
  ((t) + (t) * (z) * (kAsinP0 + (z) * (kAsinP1 + (z) * (kAsinP2 + (z) * (kAsinP3 + (z) * kAsinP4)))))

// --- exp and expm1 (expm1_reduced) -------------------------------------------------------

// ln 2 in two parts (Cephes): k times the first (9 bits) is exact for |k| < 2^15.
PROBEDEFORM_FLOAT kLn2Hi = 0.693359375f;
PROBEDEFORM_FLOAT kLn2Lo = -2.12194440e-4f;

// The argument's clamp, so that 2^k stays a normal float or +inf: exp(-87.3) = 1.2e-38
// stands in for anything smaller (absolute error below 1.2e-38), and x >= 88.73 overflows
// to +inf.
PROBEDEFORM_FLOAT kExpArgumentMin = -87.3f;
PROBEDEFORM_FLOAT kExpArgumentMax = 88.8f;

// Cephes expf on |r| <= ln2/2, written as expm1(r) = r + r² P(r).
PROBEDEFORM_FLOAT kExpP0 = 5.0000001201e-1f;
PROBEDEFORM_FLOAT kExpP1 = 1.6666665459e-1f;
PROBEDEFORM_FLOAT kExpP2 = 4.1665795894e-2f;
PROBEDEFORM_FLOAT kExpP3 = 8.3334519073e-3f;
PROBEDEFORM_FLOAT kExpP4 = 1.3981999507e-3f;
PROBEDEFORM_FLOAT kExpP5 = 1.9875691500e-4f;

#define PROBEDEFORM_EXPM1_REDUCED(r)                                                       \
  ((r) + (r) * (r) * (kExpP0 + (r) * (kExpP1 + (r) * (kExpP2 + (r) * (kExpP3 + (r) * (kExpP4 + \
   (r) * kExpP5))))))

// --- log and pow (log1p_reduced, pow_accurate) -------------------------------------------

// Cephes logf on |t| <= √2 - 1: ln(1 + t) = t - t²/2 + t³ P(t), z = t².
PROBEDEFORM_FLOAT kLogP0 = 3.3333331174e-1f;
PROBEDEFORM_FLOAT kLogP1 = -2.4999993993e-1f;
PROBEDEFORM_FLOAT kLogP2 = 2.0000714765e-1f;
PROBEDEFORM_FLOAT kLogP3 = -1.6668057665e-1f;
PROBEDEFORM_FLOAT kLogP4 = 1.4249322787e-1f;
PROBEDEFORM_FLOAT kLogP5 = -1.2420140846e-1f;
PROBEDEFORM_FLOAT kLogP6 = 1.1676998740e-1f;
PROBEDEFORM_FLOAT kLogP7 = -1.1514610310e-1f;
PROBEDEFORM_FLOAT kLogP8 = 7.0376836292e-2f;

#define PROBEDEFORM_LOG1P_P(t)                                                                 \
  (kLogP0 + (t) * (kLogP1 + (t) * (kLogP2 + (t) * (kLogP3 + (t) * (kLogP4 + (t) * (kLogP5 +      \
   (t) * (kLogP6 + (t) * (kLogP7 + (t) * kLogP8))))))))
#define PROBEDEFORM_LOG1P_REDUCED(t, z, p) ((t) - 0.5f * (z) + (t) * (z) * (p))

// The integer part n of p log2 x that pow_accurate moves into the result's exponent, in two
// halves of 2^n: clamped where any float result is 0 or inf already.
PROBEDEFORM_FLOAT kPowExponentMin = -252.0f;
PROBEDEFORM_FLOAT kPowExponentMax = 254.0f;

// --- thresholds of the closed forms ------------------------------------------------------

// exp([ω]x) (so3.glsl): below this θ² (θ < 1e-4) Rodrigues' a and b come from their series
// a = 1 - θ²/6, b = 1/2 - θ²/24 (next terms below θ⁴/120, 1e-18): sin_cos is
// relative-accurate down to tiny angles, so the closed form only needs keeping away from
// 0/0 and from θ² underflowing; the series takes over long before that.
PROBEDEFORM_FLOAT kSmallAngle2 = 1e-8f;
PROBEDEFORM_FLOAT kRodriguesA2 = 1.0f / 6.0f;
PROBEDEFORM_FLOAT kRodriguesB2 = 1.0f / 24.0f;

// exp(Y) (sym3.glsl): below this eigenvalue spread (absolute: exp(Y + cI) = e^c exp(Y))
// f[λ1,λ2,λ3] is taken as e^mean / 2, e^mean as e^λ2 (1 + (mean - λ2)). Both are off by
// O(spread²) relative (the first-order term vanishes about the mean), and multiply
// (Y - λ1)(Y - λ2), of norm at most spread²: 1e-12 e^λ in all. Above it the quotient
// (f[λ1,λ2] - f[λ2,λ3]) / spread loses ~6ε e^λ / spread to cancellation, times the same
// spread²: at most 6ε·spread e^λ. So the threshold only has to keep 0/0 away; 1e-3 leaves
// both sides far below float rounding.
PROBEDEFORM_FLOAT kConfluentSpread = 1e-3f;

#ifdef __cplusplus
}  // namespace probedeform::float_maths
#endif
#undef PROBEDEFORM_FLOAT

#endif  // PROBEDEFORM_FLOAT_MATHS_H
