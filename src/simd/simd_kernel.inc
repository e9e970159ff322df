// The lie blend of a block of kBlock points in float32: the native twin of
// shaders/deform_points.comp (weights.glsl, blend.glsl's lie mode, so3.glsl, sym3.glsl,
// scalar.glsl, with the same algorithms and branches) and of deform/lie_kernel.cpp; their
// constants and polynomials come from one header, shaders/float_maths.h.
//
// Included by simd_kernel_{baseline,avx2,avx512}.cpp, each compiled with its own target
// flags, with PROBEDEFORM_SIMD_ISA naming the namespace. Everything here is in an anonymous
// namespace and always inlined, so that no symbol compiled for one ISA can stand in for
// another's (see simd_kernel.hpp); the only external symbol is kernel_table().
//
// With AVX-512 the kernel skips the selects no lane of a block takes (branches on the
// compare masks), and tests, converts and builds 2^k by the instructions AVX-512 has for them
// (vptestmd, vpmaxuq, vscalefps, vinsertf32x8). The branches split the code GCC contracts
// (-ffp-contract=fast fuses a product into an add only within one basic block), so that
// AVX-512's bits are not the AVX2 kernel's (each path's own, the same whichever path, block or
// thread a point takes; the backends agree within the contract's tolerance). The baseline and
// AVX2 kernels are as before, bit for bit.
//
// How it vectorises: V is GCC's generic vector (vector_size) of kW floats, the target's
// native width (16 with AVX-512, 8 with AVX2, 4 with SSE2), so that the arithmetic, the
// compares and selects (c ? a : b, lane by lane) and the bit tricks of scalar.glsl, all
// plain C++ on V, compile to one instruction each; sqrt is a loop over the lanes that GCC
// turns into sqrtps (-fno-math-errno), min and max are minps and maxps. A block of kBlock
// points is blended kW lanes at a time. Loads and stores of the interleaved double points are
// plain loops over fixed-size float arrays, auto-vectorised (cvtpd2ps and permutes for the
// stride of 3); with AVX-512, where a block is one vector, the positions' by explicit
// permutes, and with nothing but positions to write, the lanes stay in registers from the
// load to the store (deform_range).
#ifndef PROBEDEFORM_SIMD_ISA
#error "define PROBEDEFORM_SIMD_ISA (baseline, avx2 or avx512) before including simd_kernel.inc"
#endif

#if defined(__SSE2__)
#include <immintrin.h>  // movemask, test-mask, min, max: no out-of-line copies (always inline)
#endif

#include <bit>
#include <cstddef>
#include <cstdint>

#include "simd/simd_kernel.hpp"
// The constants and polynomials of the float maths, one source with the shaders' (relative
// to this file, so that the kernel needs no include path of the Vulkan build).
#include "../../shaders/float_maths.h"

namespace probedeform::simd::detail::PROBEDEFORM_SIMD_ISA {

namespace {

#define PD_INLINE inline __attribute__((always_inline))

constexpr int kB = static_cast<int>(kBlock);
// Lanes of one native vector: a block is kBlock / kW of them, blended one after the other
// (a vector wider than the target's registers would be lowered lane by lane for compares
// and selects).
#if defined(__AVX512F__)
constexpr std::size_t kW = 16;
#elif defined(__AVX2__)
constexpr std::size_t kW = 8;
#else
constexpr std::size_t kW = 4;
#endif
static_assert(kBlock % kW == 0);
using V = float __attribute__((vector_size(4 * kW), may_alias));
using VI = std::int32_t __attribute__((vector_size(4 * kW), may_alias));

using namespace ::probedeform::float_maths;

// a - 0 is a for every a (0 + a would turn -0 into +0, an add at each broadcast).
PD_INLINE V splat(float a) { return a - V{}; }
PD_INLINE VI splat_int(std::int32_t a) { return VI{} + a; }
PD_INLINE V as_float(VI a) { return __builtin_bit_cast(V, a); }
PD_INLINE VI as_int(V a) { return __builtin_bit_cast(VI, a); }
PD_INLINE V select(VI c, V a, V b) { return c ? a : b; }
#if defined(__AVX512F__)
// The same with the lanes' choice in a mask register (the test and compare builtins below
// give one in an instruction where the vector compares took two).
PD_INLINE V select(__mmask16 c, V a, V b) { return __builtin_ia32_blendmps_512_mask(b, a, c); }
constexpr __mmask16 kAllLanes = static_cast<__mmask16>(-1);
// The lanes where a & b is not 0 (vptestmd).
PD_INLINE __mmask16 test_lanes(VI a, VI b) { return __builtin_ia32_ptestmd512(a, b, kAllLanes); }
// The lanes where a > b, a < b, a == b, ordered (vcmpps), as the vector compares' lanes.
PD_INLINE __mmask16 greater_lanes(V a, V b) {
  return __builtin_ia32_cmpps512_mask(a, b, _CMP_GT_OQ, kAllLanes, _MM_FROUND_CUR_DIRECTION);
}
PD_INLINE __mmask16 less_lanes(V a, V b) {
  return __builtin_ia32_cmpps512_mask(a, b, _CMP_LT_OQ, kAllLanes, _MM_FROUND_CUR_DIRECTION);
}
PD_INLINE __mmask16 equal_lanes(V a, V b) {
  return __builtin_ia32_cmpps512_mask(a, b, _CMP_EQ_OQ, kAllLanes, _MM_FROUND_CUR_DIRECTION);
}
// c ? -a : a by lanes, the sign flipped under the mask (one masked vxorps for a vxorps and a
// blend).
PD_INLINE V negated_lanes(__mmask16 c, V a) { return __builtin_ia32_xorps512_mask(a, splat(-0.0f), a, c); }
#endif
// a < b ? a : b and a > b ? a : b, as minps and maxps define them (the second operand where
// either is NaN, or both are zeros): one instruction, where GCC made some a compare and a
// blend. (The builtins, not _mm512_min_ps, whose undefined pass-through GCC 12 warns of.)
PD_INLINE V vmin(V a, V b) {
#if defined(__AVX512F__)
  return __builtin_ia32_minps512_mask(a, b, a, kAllLanes, _MM_FROUND_CUR_DIRECTION);
#elif defined(__AVX2__)
  return __builtin_ia32_minps256(a, b);
#elif defined(__SSE2__)
  return __builtin_ia32_minps(a, b);
#else
  return a < b ? a : b;
#endif
}
PD_INLINE V vmax(V a, V b) {
#if defined(__AVX512F__)
  return __builtin_ia32_maxps512_mask(a, b, a, kAllLanes, _MM_FROUND_CUR_DIRECTION);
#elif defined(__AVX2__)
  return __builtin_ia32_maxps256(a, b);
#elif defined(__SSE2__)
  return __builtin_ia32_maxps(a, b);
#else
  return a > b ? a : b;
#endif
}
PD_INLINE V clamp(V x, float lo, float hi) { return vmin(vmax(x, splat(lo)), splat(hi)); }
#if defined(__AVX512F__)
// An integer constant in every lane, broadcast from memory: a load, where GCC built it from a
// general register at each use in the loop (a mov and a vpbroadcastd, a vector operation).
template <std::int32_t C>
PD_INLINE VI loaded_int() {
  static constexpr std::int32_t value = C;
  VI r;
  asm("vpbroadcastd %1, %0" : "=v"(r) : "m"(value));
  return r;
}
PD_INLINE V vabs(V a) { return as_float(as_int(a) & loaded_int<0x7fffffff>()); }
#else
PD_INLINE V vabs(V a) { return as_float(as_int(a) & 0x7fffffff); }
#endif
PD_INLINE V load(const float* p) { return *reinterpret_cast<const V*>(p); }
PD_INLINE void store(float* p, V v) { *reinterpret_cast<V*>(p) = v; }

PD_INLINE V vsqrt(V x) {
  V r;
  for (std::size_t l = 0; l < kW; ++l) r[l] = __builtin_sqrtf(x[l]);
  return r;
}

// Round to nearest (even) for |x| < 2^22 by the 1.5·2^23 trick; larger floats are whole.
PD_INLINE V round_nearest(V x) {
  const V magic = splat(12582912.0f);
  return select(vabs(x) < splat(4194304.0f), (x + magic) - magic, x);
}

// The same for |x| < 2^22 known (no test): exp's reduction, whose argument is clamped first.
PD_INLINE V round_nearest_small(V x) {
  const V magic = splat(12582912.0f);
  return (x + magic) - magic;
}

PD_INLINE VI to_int(V x) { return __builtin_convertvector(x, VI); }
PD_INLINE V to_float(VI x) { return __builtin_convertvector(x, V); }

// --- scalar.glsl ---------------------------------------------------------------------

// sin x and cos x from one Cody-Waite reduction, ~1 ULP for |x| below a few thousand.
PD_INLINE void sin_cos(V x, V& s, V& c) {
  const V q = round_nearest(x * kTwoOverPi);
  V r = x - q * kHalfPi1;
  r = r - q * kHalfPi2;
  r = r - q * kHalfPi3;
  const V z = r * r;
  const V sin_r = PROBEDEFORM_SIN_REDUCED(r, z);
  const V cos_r = PROBEDEFORM_COS_REDUCED(z);
  const VI quadrant = to_int(q);
#if defined(__AVX512F__)
  const __mmask16 swap = test_lanes(quadrant, splat_int(1));
  const V sin_abs = select(swap, cos_r, sin_r);
  const V cos_abs = select(swap, sin_r, cos_r);
  s = negated_lanes(test_lanes(quadrant, splat_int(2)), sin_abs);
  c = negated_lanes(test_lanes(quadrant + 1, splat_int(2)), cos_abs);
#else
  const VI swap = (quadrant & 1) != 0;
  const V sin_abs = select(swap, cos_r, sin_r);
  const V cos_abs = select(swap, sin_r, cos_r);
  s = select((quadrant & 2) != 0, -sin_abs, sin_abs);
  c = select(((quadrant + 1) & 2) != 0, -cos_abs, cos_abs);
#endif
}

// sin x and cos x for |x| <= π/3 (Smith's angle) by Taylor series through x^11 and x^12.
PD_INLINE void sin_cos_small(V x, V& s, V& c) {
  const V z = x * x;
  s = PROBEDEFORM_SIN_TAYLOR(x, z);
  c = PROBEDEFORM_COS_TAYLOR(z);
}

// acos x for x in [-1, 1], ~1 ULP up to ±1.
PD_INLINE V acos_accurate(V x) {
  const V a = vabs(x);
  const VI outer = a > 0.5f;
  const V z = select(outer, 0.5f * (1.0f - a), a * a);
  const V t = select(outer, vsqrt(z), a);
  const V asin_t = PROBEDEFORM_ASIN_REDUCED(t, z);
  const V acos_a = select(outer, 2.0f * asin_t, kHalfPi - asin_t);
  return select(x < 0.0f, kPi - acos_a, acos_a);
}

// Which ends of [kExpArgumentMin, kExpArgumentMax] an argument is clamped to: an argument of
// known sign needs one (exp_sym's h1 >= 0, -h2 <= 0).
enum ExpClamp : int { kClampBoth = 0, kClampAbove = 1, kClampBelow = 2 };

// x = k ln 2 + r, |r| <= ln2/2: returns expm1(r) and 2^k (exactly; +inf from y > 88.38).
template <int Clamp = kClampBoth>
PD_INLINE V expm1_reduced(V x, V& two_k) {
  const V y = Clamp == kClampAbove   ? vmin(x, splat(kExpArgumentMax))
              : Clamp == kClampBelow ? vmax(x, splat(kExpArgumentMin))
                                     : clamp(x, kExpArgumentMin, kExpArgumentMax);
  const V k = round_nearest_small(y * kInverseLn2);  // |y| <= 88.8: |k| <= 129
  V r = y - k * kLn2Hi;
  r = r - k * kLn2Lo;
#if defined(__AVX512F__)
  // 1 · 2^k by vscalefps, one instruction for three: the same power, k being in [-126, 128]
  // (kExpArgumentMin / ln 2 >= -126), and +inf at 128 as the exponent field's all ones.
  two_k = __builtin_ia32_scalefps512_mask(splat(1.0f), k, V{}, kAllLanes, _MM_FROUND_CUR_DIRECTION);
#else
  two_k = as_float((to_int(k) + 127) << 23);
#endif
  return PROBEDEFORM_EXPM1_REDUCED(r);
}

PD_INLINE V exp_accurate(V x) {
  V two_k;
  const V em = expm1_reduced(x, two_k);
  return two_k + two_k * em;
}

template <int Clamp = kClampBoth>
PD_INLINE V expm1(V x) {
  V two_k;
  const V em = expm1_reduced<Clamp>(x, two_k);
  return two_k * em + (two_k - 1.0f);
}

PD_INLINE V log1p_reduced(V t) {
  const V z = t * t;
  const V p = PROBEDEFORM_LOG1P_P(t);
  return PROBEDEFORM_LOG1P_REDUCED(t, z, p);
}

// x^p for normal x > 0 (scalar.glsl pow_accurate): a few ULP whatever p log x.
PD_INLINE V pow_accurate(V x, float p) {
  const VI bits = as_int(x);
  VI e = ((bits >> 23) & 0xff) - 127;
  V m = as_float((bits & 0x007fffff) | 0x3f800000);  // [1, 2)
  const VI high = m > kSqrt2;
  m = select(high, 0.5f * m, m);
  e = high ? e + 1 : e;
  const V fe = to_float(e);
  const float p_hi =
      __builtin_bit_cast(float, __builtin_bit_cast(std::int32_t, p) & static_cast<std::int32_t>(0xffffff00u));
  const float p_lo = p - p_hi;
  const V a = p_hi * fe;
  const V n = round_nearest(a);
  const V f = a - n;
  const V z = f + (p_lo * fe + (p * kInverseLn2) * log1p_reduced(m - 1.0f));
  const VI n_int = to_int(clamp(n, kPowExponentMin, kPowExponentMax));
  const VI n1 = n_int / 2, n2 = n_int - n_int / 2;
  return exp_accurate(z * kLn2) * as_float((n1 + 127) << 23) * as_float((n2 + 127) << 23);
}

// Whether any lane of a compare's result is set: one sign-bit mask (an OR-fold by halves
// took eight shuffles and ORs, in the reach filter's loop over every candidate).
PD_INLINE bool any_lane(VI m) {
#if defined(__AVX512F__)
  return _mm512_test_epi32_mask(reinterpret_cast<__m512i>(m), reinterpret_cast<__m512i>(m)) != 0;
#elif defined(__AVX2__)
  return _mm256_movemask_ps(reinterpret_cast<__m256>(m)) != 0;
#elif defined(__SSE2__)
  return _mm_movemask_ps(reinterpret_cast<__m128>(m)) != 0;
#else
  m |= __builtin_shufflevector(m, m, 2, 3, 0, 1);
  m |= __builtin_shufflevector(m, m, 1, 0, 3, 2);
  return m[0] != 0;
#endif
}

// Whether any lane of a is above b (an ordered compare): with AVX-512 into a mask alone
// (any_lane of the compare's vector took a mask to a vector and back).
PD_INLINE bool any_above(V a, float b) {
#if defined(__AVX512F__)
  return greater_lanes(a, splat(b)) != 0;
#else
  return any_lane(a > b);
#endif
}

// --- weights.glsl --------------------------------------------------------------------

// f(u) of a curve, segment by segment: the lerp of the segment whose upper end is the first
// u_j > u, f_j exactly at an interior u_j, the end values outside.
PD_INLINE V evaluate_curve(const KernelRamp& ramp, V u) {
  if (ramp.curve_count == 0) return splat(0.0f);  // a precondition failure (the parser refuses it)
  float u_lo = ramp.curve_u[0], f_lo = ramp.curve_f[0];
  V f = splat(f_lo);
  for (std::size_t j = 1; j < ramp.curve_count; ++j) {
    const float u_hi = ramp.curve_u[j], f_hi = ramp.curve_f[j];
    const V s = (u - u_lo) / (u_hi - u_lo);
    f = select(u > u_lo, select(u >= u_hi, splat(f_hi), f_lo + s * (f_hi - f_lo)), f);
    u_lo = u_hi;
    f_lo = f_hi;
  }
  return f;
}

struct Block {
  V x, y, z;  // relative to the chunk's origin
  V scale;    // clamp(mask, 0, 1) · envelope
};

PD_INLINE V squared_distance(const Block& b, const ProbeRecord& p) {
  const V dx = b.x - p.centre[0], dy = b.y - p.centre[1], dz = b.z - p.centre[2];
  return dx * dx + dy * dy + dz * dz;
}

// Probe p's falloff weight at the lanes (falloff_weights, before any normalisation); for the
// inverse falloff, `on` marks the lanes on its centre. Square: the power is 2 (no pow).
// Screened false (the folded sums of a frame whose on-centre weights all exceed
// kFoldedWeightLimit, KernelFrame::on_centre_folds): neither the on-centre test nor the cap,
// since a lane either would change weighs more than the limit and the folded sums refuse it.
template <int Falloff, bool Square, bool Signed = true, bool Screened = true>
PD_INLINE V raw_weight(const KernelRamp& ramp, const Block& b, const ProbeRecord& p, VI& on) {
  const V d2 = squared_distance(b, p);
  if constexpr (Falloff == kInverse) {
    const V floored = vmax(d2, splat(p.on_centre));
    const V raw = Square ? p.strength_radius / floored : p.strength_radius * pow_accurate(floored, -0.5f * ramp.power);
    if constexpr (!Screened) return raw;
    on = d2 < p.on_centre;
    // Signed false: s r >= 0 over a positive floor, so raw >= 0 and only the cap can apply.
    return Signed ? clamp(raw, -kMaxInverseWeight, kMaxInverseWeight) : vmin(raw, splat(kMaxInverseWeight));
  } else if constexpr (Falloff == kCutoff) {
    const V d = vsqrt(d2);
    const VI inside = d < p.radius;
    // Lanes out of reach (half of them with the grid's kept probes) square 1, not the floor:
    // the floor's square underflows, and an underflowing multiply took a quarter of the
    // kernel's time on Zen 5 (perf). The same weights, bit for bit. (weights.glsl keeps the
    // floor: the same change measured no faster on lavapipe, 1M and 10M points.)
    const V x = select(inside, vmax((p.radius - d) / p.radius, splat(kFloatMinNormal)), splat(1.0f));
    return select(inside, p.strength * (Square ? x * x : pow_accurate(x, ramp.power)), splat(0.0f));
  } else {
    return p.strength * evaluate_curve(ramp, vsqrt(d2) / p.radius);
  }
}

// What normalise_weights divides a ramp's weights by, given their sum.
PD_INLINE V weight_divisor(const KernelRamp& ramp, V total) {
  if (ramp.normalisation == kLinear) return select(total > 0.0f, total, splat(1.0f));
  if (ramp.normalisation == kCap) return select(total > 1.0f, total, splat(1.0f));
  if (ramp.normalisation == kSoftmax) return total;
  return splat(1.0f);  // none
}

// One ramp's final weights, probe i's in w[i · kW ...] (falloff_weights, then
// normalise_weights, then the scale; the inverse falloff's on-centre rule).
template <int Falloff, bool Square, class Probes>
PD_INLINE void ramp_weights_of(const KernelRamp& ramp, const Block& b, Probes probes, std::size_t n, float* w) {
  V total = splat(0.0f);
  VI hit = splat_int(-1);  // the first on-centre probe, or -1
  for (std::size_t i = 0; i < n; ++i) {
    VI on = splat_int(0);
    const V raw = raw_weight<Falloff, Square>(ramp, b, probes[i], on);
    if constexpr (Falloff == kInverse) hit = ((hit < 0) & on) ? splat_int(static_cast<std::int32_t>(i)) : hit;
    store(w + i * kW, raw);
    total += raw;
  }
  if (ramp.normalisation == kSoftmax) {  // the running max only here: exp(w - max)
    V largest = splat(-__builtin_inff());
    for (std::size_t i = 0; i < n; ++i) largest = vmax(largest, load(w + i * kW));
    total = splat(0.0f);
    for (std::size_t i = 0; i < n; ++i) {
      const V e = exp_accurate(load(w + i * kW) - largest);
      store(w + i * kW, e);
      total += e;
    }
  }
  const V factor = b.scale / weight_divisor(ramp, total);
  if constexpr (Falloff == kInverse) {
    // At a hit the probe takes the weight alone, unnormalised (total may be inf or NaN).
    const VI any_hit = hit >= 0;
    for (std::size_t i = 0; i < n; ++i) {
      const V normalised = load(w + i * kW) * factor;
      const V alone = select(hit == static_cast<std::int32_t>(i), b.scale, splat(0.0f));
      store(w + i * kW, select(any_hit, alone, normalised));
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) store(w + i * kW, load(w + i * kW) * factor);
  }
}

template <class Probes>
PD_INLINE void ramp_weights(const KernelRamp& ramp, const Block& b, Probes probes, std::size_t n, float* w) {
  switch (ramp.falloff) {
    case kInverse:
      if (ramp.square) return ramp_weights_of<kInverse, true>(ramp, b, probes, n, w);
      return ramp_weights_of<kInverse, false>(ramp, b, probes, n, w);
    case kCutoff:
      if (ramp.square) return ramp_weights_of<kCutoff, true>(ramp, b, probes, n, w);
      return ramp_weights_of<kCutoff, false>(ramp, b, probes, n, w);
    default:
      return ramp_weights_of<kCurve, false>(ramp, b, probes, n, w);
  }
}

// --- so3.glsl, sym3.glsl, blend.glsl (lie) -------------------------------------------

struct Sym3 {
  V xx, yy, zz, xy, xz, yz;
};

// exp([ω]x) by Rodrigues, a and b from one sincos of θ/2; rows r[i][j].
PD_INLINE void exp_so3(V x, V y, V z, V (&r)[3][3]) {
  const V xx = x * x, yy = y * y, zz = z * z;
  const V theta2 = xx + yy + zz;
#if !defined(__AVX512F__)
  const VI small = theta2 < kSmallAngle2;
#endif
  const V theta = vsqrt(theta2);
  V sin_half, cos_half;
  sin_cos(0.5f * theta, sin_half, cos_half);
  const V sin_half_over_theta = sin_half / theta;  // discarded (series) at θ = 0
#if defined(__AVX512F__)
  // The series only where some lane takes it (the selects' values; a branch, though, moves
  // which products GCC fuses into adds: see the note at the top).
  V a = 2.0f * cos_half * sin_half_over_theta;
  V b = 2.0f * sin_half_over_theta * sin_half_over_theta;
  const __mmask16 small_lanes = less_lanes(theta2, splat(kSmallAngle2));
  if (small_lanes != 0) {
    a = select(small_lanes, 1.0f - theta2 * kRodriguesA2, a);
    b = select(small_lanes, 0.5f - theta2 * kRodriguesB2, b);
  }
#else
  const V a = select(small, 1.0f - theta2 * kRodriguesA2, 2.0f * cos_half * sin_half_over_theta);
  const V b = select(small, 0.5f - theta2 * kRodriguesB2, 2.0f * sin_half_over_theta * sin_half_over_theta);
#endif
  const V bxy = b * (x * y), bxz = b * (x * z), byz = b * (y * z);
  const V ax = a * x, ay = a * y, az = a * z;
  r[0][0] = 1.0f - b * (yy + zz);
  r[0][1] = bxy - az;
  r[0][2] = bxz + ay;
  r[1][0] = bxy + az;
  r[1][1] = 1.0f - b * (xx + zz);
  r[1][2] = byz - ax;
  r[2][0] = bxz - ay;
  r[2][1] = byz + ax;
  r[2][2] = 1.0f - b * (xx + yy);
}

// Eigenvalues λ1 >= λ2 >= λ3 by Smith's trigonometric form.
PD_INLINE void eigenvalues_sym(const Sym3& y, V& l1, V& l2, V& l3) {
  const V q = (y.xx + y.yy + y.zz) * (1.0f / 3.0f);
  const V bxx = y.xx - q, byy = y.yy - q, bzz = y.zz - q;
  const V p2 = bxx * bxx + byy * byy + bzz * bzz + 2.0f * (y.xy * y.xy + y.xz * y.xz + y.yz * y.yz);
  const V p_raw = vsqrt(p2 * (1.0f / 6.0f));
  const V inverse_p = 1.0f / p_raw;
  const V xx = bxx * inverse_p, yy = byy * inverse_p, zz = bzz * inverse_p;
  const V xy = y.xy * inverse_p, xz = y.xz * inverse_p, yz = y.yz * inverse_p;
  const V det = xx * (yy * zz - yz * yz) - xy * (xy * zz - yz * xz) + xz * (xy * yz - yy * xz);
#if defined(__AVX512F__)
  // The selects only where some lane takes them (a scalar Y: p 0), as in exp_so3.
  V p = p_raw, r = clamp(0.5f * det, -1.0f, 1.0f);
  const __mmask16 scalar = equal_lanes(p2, V{});
  if (scalar != 0) {
    p = select(scalar, splat(0.0f), p);
    r = select(scalar, splat(0.0f), r);
  }
#else
  const VI scalar = p2 == 0.0f;
  const V p = select(scalar, splat(0.0f), p_raw);
  const V r = select(scalar, splat(0.0f), clamp(0.5f * det, -1.0f, 1.0f));
#endif
  V sin_phi, cos_phi;
  sin_cos_small(acos_accurate(r) * (1.0f / 3.0f), sin_phi, cos_phi);
  const V largest = q + 2.0f * p * cos_phi;
  const V smallest = q - p * (cos_phi + kSqrt3 * sin_phi);
  const V middle = vmin(vmax(3.0f * q - largest - smallest, smallest), largest);
#if defined(__AVX512F__)
  l1 = largest;
  l2 = middle;
  l3 = smallest;
  const __mmask16 zero_p = equal_lanes(p, V{});
  if (zero_p != 0) {
    l1 = select(zero_p, q, l1);
    l2 = select(zero_p, q, l2);
    l3 = select(zero_p, q, l3);
  }
#else
  const VI zero_p = p == 0.0f;
  l1 = select(zero_p, q, largest);
  l2 = select(zero_p, q, middle);
  l3 = select(zero_p, q, smallest);
#endif
}

// exp(Y) in Newton's divided-difference form (sym3.glsl exp_sym).
PD_INLINE Sym3 exp_sym(const Sym3& y) {
  V l1, l2, l3;
  eigenvalues_sym(y, l1, l2, l3);
  const V h1 = l1 - l2, h2 = l2 - l3, spread = l1 - l3;
  const V exp_l2 = exp_accurate(l2);
#if defined(__AVX512F__)
  const V expm1_h1 = expm1<kClampAbove>(h1);   // h1 >= 0 (or NaN)
  const V expm1_h2 = expm1<kClampBelow>(-h2);  // -h2 <= 0 (or NaN)
#else
  const V expm1_h1 = expm1(h1);
  const V expm1_h2 = expm1(-h2);
#endif
  const V f1 = exp_l2 + exp_l2 * expm1_h1;
  const V d1 = select(h1 == 0.0f, exp_l2, exp_l2 * (expm1_h1 / h1));
  const V d23 = select(h2 == 0.0f, exp_l2, exp_l2 * (-expm1_h2 / h2));
#if defined(__AVX512F__)
  // The confluent form only where some lane takes it, as in exp_so3.
  V d2 = (d1 - d23) / spread;
  const __mmask16 confluent = less_lanes(spread, splat(kConfluentSpread));
  if (confluent != 0) {
    const V mean = (l1 + l2 + l3) * (1.0f / 3.0f);
    d2 = select(confluent, 0.5f * (exp_l2 + exp_l2 * (mean - l2)), d2);
  }
#else
  const V mean = (l1 + l2 + l3) * (1.0f / 3.0f);
  const V d2 = select(spread < kConfluentSpread, 0.5f * (exp_l2 + exp_l2 * (mean - l2)), (d1 - d23) / spread);
#endif
  // f1 I + d1 A + d2 A B, A = Y - λ1 I, B = Y - λ2 I, A B symmetrised.
  const V ax = y.xx - l1, ay = y.yy - l1, az = y.zz - l1;
  const V bx = y.xx - l2, by = y.yy - l2, bz = y.zz - l2;
  const V xy2 = y.xy * y.xy, xz2 = y.xz * y.xz, yz2 = y.yz * y.yz;
  const V ab_xx = ax * bx + xy2 + xz2, ab_yy = xy2 + ay * by + yz2, ab_zz = xz2 + yz2 + az * bz;
  const V ab_xy = (ax + bx + ay + by) * y.xy + 2.0f * (y.xz * y.yz);
  const V ab_xz = (ax + bx + az + bz) * y.xz + 2.0f * (y.xy * y.yz);
  const V ab_yz = (ay + by + az + bz) * y.yz + 2.0f * (y.xy * y.xz);
  return {f1 + (d1 * ax + d2 * ab_xx),     f1 + (d1 * ay + d2 * ab_yy),     f1 + (d1 * az + d2 * ab_zz),
          d1 * y.xy + d2 * (0.5f * ab_xy), d1 * y.xz + d2 * (0.5f * ab_xz), d1 * y.yz + d2 * (0.5f * ab_yz)};
}

// One block's blended maps x -> J x + offset (relative to the origin), as float arrays.
struct Maps {
  alignas(64) float j[9][kBlock];  // row-major J
  alignas(64) float offset[3][kBlock];
  alignas(64) float r[9][kBlock];  // row-major R_J = exp([ω̄]x), for simd_jacobian_kernel.inc
  // x' - x = (J - I) x + offset, the float part of a point's new position (store_positions)
  alignas(64) float displacement[3][kBlock];
};

// What blend_slice writes of Maps: the displacements only (points with nothing else to
// carry), or J and the offset as well (vectors, normals, velocity), or R_J as well.
enum BlendOutput : int { kDisplacements = 0, kMaps = 1, kMapsAndRotations = 2 };

// The sums of blend(): Σ w ω, Σ w Y, Σ w t, and Σ |w| c with Σ |w| (c̄'s weights).
struct Sums {
  V omega[3], y[6], t[3], c[3];
  V c_weight;
  V inverse_c_weight;  // 1 / c_weight
};

// Signed: wt may be negative (the sum of |wt| is then c̄'s own); else c_weight is the
// caller's (the sum of the weights itself).
template <bool Signed = true>
PD_INLINE void add_probe(const ProbeRecord& p, V wr, V ws, V wt, Sums& s) {
  const V wa = Signed ? vabs(wt) : wt;
  for (int k = 0; k < 3; ++k) s.omega[k] += wr * p.omega[k];
  for (int k = 0; k < 6; ++k) s.y[k] += ws * p.log_stretch[k];
  for (int k = 0; k < 3; ++k) s.t[k] += wt * p.displacement[k];
  for (int k = 0; k < 3; ++k) s.c[k] += wa * p.blend_centre[k];
  if constexpr (Signed) s.c_weight += wa;
}

// The sums over the normalised weights of each component, from the weights in scratch.
template <class Probes>
PD_INLINE void weighted_sums(const KernelFrame& frame, Probes probes, const Block& b, float* scratch, Sums& s) {
  const std::size_t n = frame.probes;
  float* w_rotation = scratch;
  float* w_stretch = scratch;
  float* w_translation = scratch;
  ramp_weights(frame.ramps[0], b, probes, n, w_rotation);
  if (!frame.components_equal) {
    w_stretch = scratch + n * kW;
    w_translation = scratch + 2 * n * kW;
    ramp_weights(frame.ramps[1], b, probes, n, w_stretch);
    ramp_weights(frame.ramps[2], b, probes, n, w_translation);
  }
  for (std::size_t i = 0; i < n; ++i) {
    add_probe(probes[i], load(w_rotation + i * kW), load(w_stretch + i * kW), load(w_translation + i * kW), s);
  }
}

// Where the folded sums stay out: a sum of |w| above this (a lane within about 1e-6 r of a
// centre, by the inverse falloff) could overflow Σ |w| c, which the normalised weights never
// reach.
constexpr float kFoldedWeightLimit = 1e12f;

// One probe's falloff weight added to the folded sums (folded_sums).
template <int Falloff, bool Square, bool Signed, bool Screened, class Probes>
PD_INLINE void add_folded(const KernelRamp& ramp, const ProbeRecord& p, const Block& b, V& total, VI& on_any, Sums& s) {
  VI on = splat_int(0);
  const V raw = raw_weight<Falloff, Square, Signed, Screened>(ramp, b, p, on);
  if constexpr (Screened) on_any |= on;
  total += raw;
  add_probe<Signed>(p, raw, raw, raw, s);
}

// Probes first .. first + N - 1, unrolled.
template <std::size_t N, int Falloff, bool Square, bool Signed, bool Screened, class Probes>
PD_INLINE void add_folded_run(const KernelRamp& ramp, Probes probes, std::size_t first, const Block& b, V& total,
                              VI& on_any, Sums& s) {
#pragma GCC unroll 8
  for (std::size_t k = 0; k < N; ++k) {
    add_folded<Falloff, Square, Signed, Screened, Probes>(ramp, probes[first + k], b, total, on_any, s);
  }
}

// One ramp for every component, not softmax, a falloff of inverse or cutoff: the sums over
// the falloff weights as they come, in registers, their normalisation and scale applied once
// to the sums (Σ (w / W) ω = (Σ w ω) / W; c̄'s quotient cancels it); no weight is stored.
// False, with nothing to keep, at a lane on a centre (the on-centre rule) or past
// kFoldedWeightLimit: weighted_sums then serves the slice.
// Signed: some strength is negative; else every weight is >= 0, its own absolute value.
// Straight-line code lets the probes' divisions and sums overlap: runs of 8 probes unrolled
// (at 8 probes the whole kernel 1.06x the rate of the rolled loop, perf samples against the
// floor, Zen 5), then one at a time; with Count (1 to 8) known at compile time, as
// try_folded_sums dispatches the default falloff's counts, one run of all (1.12x). The order
// of the sums is the probes' either way. Screened: see raw_weight.
template <int Falloff, bool Square, bool Signed, std::size_t Count = 0, bool Screened = true, class Probes>
PD_INLINE bool folded_sums(const KernelRamp& ramp, Probes probes, std::size_t n, const Block& b, Sums& s) {
  V total = splat(0.0f);
  VI on_any = splat_int(0);
  if constexpr (Count > 0) {
    add_folded_run<Count, Falloff, Square, Signed, Screened>(ramp, probes, 0, b, total, on_any, s);
  } else {
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8)
      add_folded_run<8, Falloff, Square, Signed, Screened>(ramp, probes, i, b, total, on_any, s);
    for (; i < n; ++i) add_folded<Falloff, Square, Signed, Screened, Probes>(ramp, probes[i], b, total, on_any, s);
  }
  if constexpr (!Signed) s.c_weight = total;
  if constexpr (Screened) {
    if (any_lane(on_any | (s.c_weight > kFoldedWeightLimit))) return false;
  } else if (any_above(s.c_weight, kFoldedWeightLimit)) {
    return false;
  }
  // Linear with every weight >= 0: the scale times 1 / Σ w, the reciprocal that c̄ takes too
  // (one division for both: blend_slice reads it from s).
  s.inverse_c_weight = 1.0f / s.c_weight;
#if defined(__AVX512F__)
  V factor;
  if (!Signed && ramp.normalisation == kLinear) {
    const __mmask16 positive = greater_lanes(total, V{});  // mostly all: no select
    factor = positive == kAllLanes ? b.scale * s.inverse_c_weight
                                   : b.scale * select(positive, s.inverse_c_weight, splat(1.0f));
  } else {
    factor = b.scale / weight_divisor(ramp, total);
  }
#else
  const V factor = !Signed && ramp.normalisation == kLinear
                       ? b.scale * select(total > 0.0f, s.inverse_c_weight, splat(1.0f))
                       : b.scale / weight_divisor(ramp, total);
#endif
  for (V& v : s.omega) v *= factor;
  for (V& v : s.y) v *= factor;
  for (V& v : s.t) v *= factor;
  return true;
}

// The default falloff's folded sums (inverse, power 2).
template <bool Screened, class Probes>
PD_INLINE bool folded_inverse_sums(const KernelFrame& frame, Probes probes, const Block& b, Sums& s) {
  const KernelRamp& ramp = frame.ramps[0];
  const std::size_t n = frame.probes;
  if (frame.signed_weights) return folded_sums<kInverse, true, true, 0, Screened>(ramp, probes, n, b, s);
  if constexpr (__is_same(Probes, const ProbeRecord*)) {  // the inverse falloff never takes the grid
    switch (n) {
      case 1:
        return folded_sums<kInverse, true, false, 1, Screened>(ramp, probes, n, b, s);
      case 2:
        return folded_sums<kInverse, true, false, 2, Screened>(ramp, probes, n, b, s);
      case 3:
        return folded_sums<kInverse, true, false, 3, Screened>(ramp, probes, n, b, s);
      case 4:
        return folded_sums<kInverse, true, false, 4, Screened>(ramp, probes, n, b, s);
      case 5:
        return folded_sums<kInverse, true, false, 5, Screened>(ramp, probes, n, b, s);
      case 6:
        return folded_sums<kInverse, true, false, 6, Screened>(ramp, probes, n, b, s);
      case 7:
        return folded_sums<kInverse, true, false, 7, Screened>(ramp, probes, n, b, s);
      case 8:
        return folded_sums<kInverse, true, false, 8, Screened>(ramp, probes, n, b, s);
      default:
        break;
    }
  }
  return folded_sums<kInverse, true, false, 0, Screened>(ramp, probes, n, b, s);
}

template <class Probes>
PD_INLINE bool try_folded_sums(const KernelFrame& frame, Probes probes, const Block& b, Sums& s) {
  const KernelRamp& ramp = frame.ramps[0];
  if (!frame.components_equal || ramp.normalisation == kSoftmax) return false;
  const std::size_t n = frame.probes;
  if (ramp.falloff == kInverse && ramp.square) {  // the default
    if (frame.on_centre_folds) return folded_inverse_sums<false>(frame, probes, b, s);
    return folded_inverse_sums<true>(frame, probes, b, s);
  }
  if (ramp.falloff == kInverse) return folded_sums<kInverse, false, true>(ramp, probes, n, b, s);
  if (ramp.falloff == kCutoff && ramp.square) return folded_sums<kCutoff, true, true>(ramp, probes, n, b, s);
  if (ramp.falloff == kCutoff) return folded_sums<kCutoff, false, true>(ramp, probes, n, b, s);
  return false;
}

// The sums by the stored weights (weighted_sums), where the folded sums refuse the slice: out
// of line, so that in the folded path the sums stay in registers (inlined, with the two paths
// merging into one Sums, GCC kept copies of them on the stack).
template <class Probes>
__attribute__((noinline)) Sums unfolded_sums(const KernelFrame& frame, Probes probes, const Block& b, float* scratch) {
  Sums s{};
  weighted_sums(frame, probes, b, scratch, s);
  s.inverse_c_weight = 1.0f / s.c_weight;
  return s;
}

// The weights of every component, the sums of blend(), the closed forms: math.md "lie",
//   x' = exp([ω̄]x) exp(Ȳ) (x - c̄) + c̄ + t̄,
// as the displacement x' - x = (R (S v) - v) + t̄, v = x - c̄, R = exp([ω̄]x), S = exp(Ȳ): 21
// multiplies and adds, without J, and exactly 0 where R and S are exactly I and t̄ is 0 (a
// still rig, a point out of every probe's reach or masked off); with the maps, also
// J = R S and offset = c̄ + t̄ - J c̄.
template <class Probes>
PD_INLINE void blend_slice(const KernelFrame& frame, Probes probes, const Block& b, const float* origin_f,
                           float* scratch, BlendOutput output, Maps& maps, std::size_t at, V (&d)[3]) {
  Sums s{};
  if (!try_folded_sums(frame, probes, b, s)) s = unfolded_sums(frame, probes, b, scratch);
  // c̄ = Σ |w| c / Σ |w|; with no translation weight the world origin, -o here; v = x - c̄.
  V c[3], v[3];
  const V x[3] = {b.x, b.y, b.z};
#if defined(__AVX512F__)
  // v in one fused x - Σ |w| c · (1 / Σ |w|), the same in every lane's path (c̄ itself for
  // the offsets only); where every lane has a centre (any weight > 0: as a rig's points
  // mostly), no selects.
  const __mmask16 has_centre = greater_lanes(s.c_weight, V{});
  if (has_centre == kAllLanes) {
    for (int k = 0; k < 3; ++k) {
      c[k] = s.c[k] * s.inverse_c_weight;
      v[k] = __builtin_ia32_vfnmaddps512_mask(s.c[k], s.inverse_c_weight, x[k], kAllLanes, _MM_FROUND_CUR_DIRECTION);
    }
  } else {
    for (int k = 0; k < 3; ++k) {
      c[k] = select(has_centre, s.c[k] * s.inverse_c_weight, splat(-origin_f[k]));
      v[k] = select(
          has_centre,
          __builtin_ia32_vfnmaddps512_mask(s.c[k], s.inverse_c_weight, x[k], kAllLanes, _MM_FROUND_CUR_DIRECTION),
          x[k] - splat(-origin_f[k]));
    }
  }
#else
  const VI has_centre = s.c_weight > 0.0f;
  for (int k = 0; k < 3; ++k) c[k] = select(has_centre, s.c[k] * s.inverse_c_weight, splat(-origin_f[k]));
  for (int k = 0; k < 3; ++k) v[k] = x[k] - c[k];
#endif

  V r[3][3];
  exp_so3(s.omega[0], s.omega[1], s.omega[2], r);
  const Sym3 y = exp_sym({s.y[0], s.y[1], s.y[2], s.y[3], s.y[4], s.y[5]});
  // The displacement by one expression whatever else is asked for, so that a point's bits
  // do not depend on whether J, R_J, vectors or normals are wanted beside it.
  const V sv[3] = {y.xx * v[0] + y.xy * v[1] + y.xz * v[2], y.xy * v[0] + y.yy * v[1] + y.yz * v[2],
                   y.xz * v[0] + y.yz * v[1] + y.zz * v[2]};
  for (int i = 0; i < 3; ++i) d[i] = (r[i][0] * sv[0] + r[i][1] * sv[1] + r[i][2] * sv[2] - v[i]) + s.t[i];
  if (output == kDisplacements) return;
  for (int i = 0; i < 3; ++i) {
    if (output == kMapsAndRotations) {
      for (int k = 0; k < 3; ++k) store(maps.r[3 * i + k] + at, r[i][k]);
    }
    const V j[3] = {r[i][0] * y.xx + r[i][1] * y.xy + r[i][2] * y.xz, r[i][0] * y.xy + r[i][1] * y.yy + r[i][2] * y.yz,
                    r[i][0] * y.xz + r[i][1] * y.yz + r[i][2] * y.zz};
    const V offset = (c[i] + s.t[i]) - (j[0] * c[0] + j[1] * c[1] + j[2] * c[2]);
    for (int k = 0; k < 3; ++k) store(maps.j[3 * i + k] + at, j[k]);
    store(maps.offset[i] + at, offset);
  }
}

// --- loads and stores ----------------------------------------------------------------

struct BlockInput {
  alignas(64) float x[kBlock], y[kBlock], z[kBlock], scale[kBlock];
  std::uint32_t special = 0;  // bit l: lane l's point is left alone (simd_kernel.hpp)
};

// Tests of a double's exponent field that are adds and ORs, so that the loops over a block
// vectorise: the field plus a carry reaches the sign bit where it is at least
// 1023 + kFloatLimitExponent (kLimitCarry: |v| >= 2^60, NaN and infinities included), or
// all ones (kNonFiniteCarry: NaN and infinities).
constexpr std::uint64_t kExponentField = 0x7ff0000000000000u;
constexpr std::uint64_t kLimitCarry = std::uint64_t{2048 - 1023 - kFloatLimitExponent} << 52;
constexpr std::uint64_t kNonFiniteCarry = std::uint64_t{1} << 52;

PD_INLINE std::uint64_t carried(double v, std::uint64_t carry) {
  return (__builtin_bit_cast(std::uint64_t, v) & kExponentField) + carry;
}
// A float's: bit 31 set where it is NaN or infinite.
PD_INLINE std::uint32_t float_carried(float v) {
  return (__builtin_bit_cast(std::uint32_t, v) & 0x7f800000u) + 0x00800000u;
}

// Whether any of values[0 .. n - 1] passes the test of `carry`.
PD_INLINE bool any_carries(const double* values, std::size_t n, std::uint64_t carry) {
  std::uint64_t any = 0;
  for (std::size_t i = 0; i < n; ++i) any |= carried(values[i], carry);
  return (any >> 63) != 0;
}

// The lanes whose point is left alone, marked, their input replaced by the origin's with
// scale 0 (finite work whose results are never kept). A short block's repeated lanes are
// replaced too but not marked: nothing of theirs is stored.
__attribute__((noinline, cold)) void mark_special(const double* rest, const double* mask, std::size_t first,
                                                  std::size_t count, BlockInput& in) {
  for (std::size_t l = 0; l < kBlock; ++l) {
    const std::size_t i = first + (l < count ? l : count - 1);
    const bool beyond = any_carries(rest + 3 * i, 3, kLimitCarry);
    const bool nan_mask = mask != nullptr && mask[i] != mask[i];
    if (!beyond && !nan_mask) continue;
    in.x[l] = in.y[l] = in.z[l] = 0.0f;
    in.scale[l] = 0.0f;
    if (l < count) in.special |= std::uint32_t{1} << l;
  }
}

#if defined(__AVX512F__)
// A whole block's x y z, interleaved as they lie in memory, by vectors of 8 doubles and 16
// floats, and between the two layouts by two-register permutes (6 each way), where GCC's
// own loops took a scalar insert or extract a value. The same values: a double difference
// rounded once, a float widened.
using D8 = double __attribute__((vector_size(64)));
using U8 = std::uint64_t __attribute__((vector_size(64)));
using F8 = float __attribute__((vector_size(32)));
static_assert(kW == 16 && kBlock == 16);

// The six 8-double vectors of a block begin at components 0, 2, 1, 0, 2, 1 of x y z.
PD_INLINE int first_component(int j) { return (8 * j) % 3; }

// The origin as the six 8-double vectors of a block meet it (o, then o from its second and
// its third component), built once a range: the loads' stores may alias the origin, so that
// GCC built them again at every block.
struct OriginPattern {
  D8 v[3];
  PD_INLINE explicit OriginPattern(const double* o)
      : v{D8{o[0], o[1], o[2], o[0], o[1], o[2], o[0], o[1]}, D8{o[1], o[2], o[0], o[1], o[2], o[0], o[1], o[2]},
          D8{o[2], o[0], o[1], o[2], o[0], o[1], o[2], o[0]}} {}
};

// loaded_int's for 64-bit lanes.
template <std::uint64_t C>
PD_INLINE U8 loaded_u64() {
  static constexpr std::uint64_t value = C;
  U8 r;
  asm("vpbroadcastq %1, %0" : "=v"(r) : "m"(value));
  return r;
}
// A double's bits without the sign: unsigned, in the order of the magnitudes, NaN above
// infinity above every finite value.
PD_INLINE U8 magnitude_bits(D8 v) { return reinterpret_cast<U8>(v) & loaded_u64<~(std::uint64_t{1} << 63)>(); }
using I8 = long long __attribute__((vector_size(64)));  // the builtins' type
PD_INLINE U8 larger(U8 a, U8 b) {
  return reinterpret_cast<U8>(
      __builtin_ia32_pmaxuq512_mask(reinterpret_cast<I8>(a), reinterpret_cast<I8>(b), I8{}, static_cast<__mmask8>(-1)));
}

// (x - o) of the 16 points into x, y, z; whether a coordinate passes kLimitCarry's test: an
// exponent field of 1023 + kFloatLimitExponent or more is magnitude bits of at least that field's,
// which the largest shows (12 operations where the carries took 19).
PD_INLINE bool load_whole_block(const double* p, const OriginPattern& o, V& x, V& y, V& z) {
  V f[3];
  U8 largest = U8{};
  for (int k = 0; k < 3; ++k) {
    D8 a, b;
    __builtin_memcpy(&a, p + 16 * k, sizeof(a));
    __builtin_memcpy(&b, p + 16 * k + 8, sizeof(b));
    const U8 pair = larger(magnitude_bits(a), magnitude_bits(b));
    largest = k == 0 ? pair : larger(largest, pair);
    const F8 fa = __builtin_convertvector(a - o.v[first_component(2 * k)], F8);
    const F8 fb = __builtin_convertvector(b - o.v[first_component(2 * k + 1)], F8);
    // One vinsertf32x8 (a shufflevector of the halves added a move a half to clear its upper lanes).
    f[k] = __builtin_ia32_insertf32x8_mask(__builtin_ia32_ps512_256ps(fa), fb, 1, V{}, kAllLanes);
  }
  // Floats 16 k .. 16 k + 15 of the 48 in f[k]: x at 3 l, y at 3 l + 1, z at 3 l + 2.
  const V x01 = __builtin_shufflevector(f[0], f[1], 0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 0, 0, 0, 0, 0);
  x = __builtin_shufflevector(x01, f[2], 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 17, 20, 23, 26, 29);
  const V y01 = __builtin_shufflevector(f[0], f[1], 1, 4, 7, 10, 13, 16, 19, 22, 25, 28, 31, 0, 0, 0, 0, 0);
  y = __builtin_shufflevector(y01, f[2], 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 18, 21, 24, 27, 30);
  const V z01 = __builtin_shufflevector(f[0], f[1], 2, 5, 8, 11, 14, 17, 20, 23, 26, 29, 0, 0, 0, 0, 0, 0);
  z = __builtin_shufflevector(z01, f[2], 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 16, 19, 22, 25, 28, 31);
  const U8 limit = loaded_u64<std::uint64_t{1023 + kFloatLimitExponent} << 52>();
  return __builtin_ia32_ucmpq512_mask(reinterpret_cast<I8>(largest), reinterpret_cast<I8>(limit), _MM_CMPINT_NLT,
                                      static_cast<__mmask8>(-1)) != 0;
}
#endif

// Points first .. first + count - 1 relative to the origin; a short block repeats its last
// point, so every lane computes something finite.
PD_INLINE void load_block(const double* rest, const double* mask, float envelope, std::size_t first, std::size_t count,
                          const double* o, BlockInput& in) {
  bool beyond = false;
  if (count == kBlock) {
    const double* p = rest + 3 * first;
#if defined(__AVX512F__)
    V x, y, z;
    beyond = load_whole_block(p, OriginPattern(o), x, y, z);
    store(in.x, x);
    store(in.y, y);
    store(in.z, z);
#else
    for (int l = 0; l < kB; ++l) {
      in.x[l] = static_cast<float>(p[3 * l] - o[0]);
      in.y[l] = static_cast<float>(p[3 * l + 1] - o[1]);
      in.z[l] = static_cast<float>(p[3 * l + 2] - o[2]);
    }
    beyond = any_carries(p, 3 * kBlock, kLimitCarry);
#endif
  } else {
    for (std::size_t l = 0; l < kBlock; ++l) {
      const std::size_t i = first + (l < count ? l : count - 1);
      in.x[l] = static_cast<float>(rest[3 * i] - o[0]);
      in.y[l] = static_cast<float>(rest[3 * i + 1] - o[1]);
      in.z[l] = static_cast<float>(rest[3 * i + 2] - o[2]);
    }
    beyond = any_carries(rest + 3 * first, 3 * count, kLimitCarry);
  }
  bool nan_mask = false;
  if (mask == nullptr) {
    for (int l = 0; l < kB; ++l) in.scale[l] = envelope;
  } else {
    for (std::size_t l = 0; l < kBlock; ++l) {
      const double m = mask[first + (l < count ? l : count - 1)];
      const double clamped = m < 0.0 ? 0.0 : (m > 1.0 ? 1.0 : m);  // NaN stays NaN, as std::clamp
      in.scale[l] = static_cast<float>(clamped) * envelope;
      nan_mask |= m != m;
    }
  }
  in.special = 0;
  if (beyond || nan_mask) mark_special(rest, mask, first, count, in);
}

// The probes kept by the reach filter, read through their indices.
struct KeptProbes {
  const ProbeRecord* probes;
  const std::uint32_t* kept;
  PD_INLINE const ProbeRecord& operator[](std::size_t i) const { return probes[kept[i]]; }
};

// reach_filter: the indices of the probes with a lane inside their reach2, in order, into
// `kept`; a probe left out weighs exactly 0 at every lane, so the sums are the same (bit for
// bit). Indices, not copies of the 92-byte records: 1-5% faster at 10,000 probes
// (bench_simd_deform reach/, best of five runs of five).
PD_INLINE std::size_t keep_in_reach(const ProbeRecord* probes, std::size_t n, const Block& b, std::uint32_t* kept) {
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const VI inside = squared_distance(b, probes[i]) < probes[i].reach2;
    kept[count] = static_cast<std::uint32_t>(i);  // branch-free: which probes are in reach is a coin toss
    count += any_lane(inside) ? 1 : 0;
  }
  return count;
}

PD_INLINE BlendOutput blend_output(const KernelPoints& points) {
  if (points.linear_maps != nullptr || points.float_maps != nullptr) return kMapsAndRotations;
  return points.vector_count + points.normal_count > 0 ? kMaps : kDisplacements;
}

// The blended maps of a whole block, one native vector of lanes at a time.
PD_INLINE void blend_block(const KernelFrame& frame, const ProbeRecord* probes, const BlockInput& in,
                           const float* origin_f, float* scratch, BlendOutput output, Maps& maps) {
  for (std::size_t at = 0; at < kBlock; at += kW) {
    const Block b{load(in.x + at), load(in.y + at), load(in.z + at), load(in.scale + at)};
    V d[3];
    if (frame.reach_filter) {
      auto* kept = reinterpret_cast<std::uint32_t*>(scratch + 3 * frame.probes * kBlock);
      KernelFrame kept_frame = frame;
      kept_frame.probes = keep_in_reach(probes, frame.probes, b, kept);
      blend_slice(kept_frame, KeptProbes{probes, kept}, b, origin_f, scratch, output, maps, at, d);
    } else {
      blend_slice(frame, probes, b, origin_f, scratch, output, maps, at, d);
    }
    for (int k = 0; k < 3; ++k) store(maps.displacement[k] + at, d[k]);
  }
}

// The arithmetic on the points of a block (store_positions, transform_vectors,
// transform_normals, add_velocity) always runs over all kBlock lanes, in one loop of a fixed
// count: loops of other counts vectorise and contract a * b + c differently (a normal's
// last bit moved with the block it fell in), and each point's bits must not depend on which
// block, or how full a block, it falls in. A block with fewer points, or with points left
// alone, runs on a padded copy (PaddedPoints).

// A displacement negated, as it is subtracted from a coordinate: 0 - d is +0.0 for either
// zero, and x - +0.0 is x for every x, -0.0 too (x + d would turn -0.0 + +0.0 into +0.0);
// otherwise exactly -d. Arithmetic, not a select: with a select GCC left the loop scalar
// (control flow), and the deform took 30% longer.
PD_INLINE double negated(float displacement) { return static_cast<double>(0.0f - displacement); }

// x' = x + d for every lane into out (3 · kBlock doubles), d = maps.displacement (x' - x
// in float, relative to the origin): the float part is the displacement, so the rounding is
// relative to how far a point moves, and a point whose map is the identity (of a still rig,
// or beyond every probe's reach) keeps its input bits. Whether a displacement is not finite
// (the rest position of a point the kernel blends is finite, and below 2^60: the sum is
// finite exactly where the displacement is), tested on the values in registers.
#if defined(__AVX512F__)
// The three vectors of lanes interleaved into x y z order by two-register permutes, then
// widened 8 at a time (GCC's loop did it by 24 double permutes and extracts).
PD_INLINE bool store_positions(const V (&d)[3], const double* rest, double* out) {
  const V dx = 0.0f - d[0], dy = 0.0f - d[1], dz = 0.0f - d[2];  // negated, as in negated()
  // NaN in the lanes where a displacement is NaN or infinite (v · 0 is a zero for a finite v,
  // NaN else; a sum of zeros is a zero): three operations where the exponent tests took eight.
  const V zero = V{};
  const V product = __builtin_ia32_vfmaddps512_mask(
      dz, zero, __builtin_ia32_vfmaddps512_mask(dy, zero, dx * zero, kAllLanes, _MM_FROUND_CUR_DIRECTION), kAllLanes,
      _MM_FROUND_CUR_DIRECTION);
  // Floats 16 k .. 16 k + 15 of the 48 (x y z a point) in f[k].
  const V xy0 = __builtin_shufflevector(dx, dy, 0, 16, 0, 1, 17, 0, 2, 18, 0, 3, 19, 0, 4, 20, 0, 5);
  const V xy1 = __builtin_shufflevector(dx, dy, 21, 0, 6, 22, 0, 7, 23, 0, 8, 24, 0, 9, 25, 0, 10, 26);
  const V xy2 = __builtin_shufflevector(dx, dy, 0, 11, 27, 0, 12, 28, 0, 13, 29, 0, 14, 30, 0, 15, 31, 0);
  const V f[3] = {__builtin_shufflevector(xy0, dz, 0, 1, 16, 3, 4, 17, 6, 7, 18, 9, 10, 19, 12, 13, 20, 15),
                  __builtin_shufflevector(xy1, dz, 0, 21, 2, 3, 22, 5, 6, 23, 8, 9, 24, 11, 12, 25, 14, 15),
                  __builtin_shufflevector(xy2, dz, 26, 1, 2, 27, 4, 5, 28, 7, 8, 29, 10, 11, 30, 13, 14, 31)};
  for (int k = 0; k < 3; ++k) {
    const F8 lo = __builtin_shufflevector(f[k], f[k], 0, 1, 2, 3, 4, 5, 6, 7);
    const F8 hi = __builtin_shufflevector(f[k], f[k], 8, 9, 10, 11, 12, 13, 14, 15);
    D8 a, b;
    __builtin_memcpy(&a, rest + 16 * k, sizeof(a));
    __builtin_memcpy(&b, rest + 16 * k + 8, sizeof(b));
    // One vcvtps2pd each (__builtin_convertvector took two halves and an insert); the builtin
    // with a defined pass-through, as vmin's (GCC 12 warns of _mm512_cvtps_pd's undefined one).
    a -= __builtin_ia32_cvtps2pd512_mask(lo, D8{}, static_cast<__mmask8>(-1), _MM_FROUND_CUR_DIRECTION);
    b -= __builtin_ia32_cvtps2pd512_mask(hi, D8{}, static_cast<__mmask8>(-1), _MM_FROUND_CUR_DIRECTION);
    __builtin_memcpy(out + 16 * k, &a, sizeof(a));
    __builtin_memcpy(out + 16 * k + 8, &b, sizeof(b));
  }
  return __builtin_ia32_cmpps512_mask(product, product, _CMP_UNORD_Q, kAllLanes, _MM_FROUND_CUR_DIRECTION) != 0;
}
PD_INLINE bool store_positions(const Maps& m, const double* rest, double* out) {
  const V d[3] = {load(m.displacement[0]), load(m.displacement[1]), load(m.displacement[2])};
  return store_positions(d, rest, out);
}
#else
PD_INLINE bool store_positions(const Maps& m, const double* rest, double* out) {
  std::uint32_t non_finite = 0;
  for (std::size_t l = 0; l < kBlock; ++l) {
    const float dx = m.displacement[0][l], dy = m.displacement[1][l], dz = m.displacement[2][l];
    non_finite |= float_carried(dx) | float_carried(dy) | float_carried(dz);
    out[3 * l] = rest[3 * l] - negated(dx);
    out[3 * l + 1] = rest[3 * l + 1] - negated(dy);
    out[3 * l + 2] = rest[3 * l + 2] - negated(dz);
  }
  return (non_finite >> 31) != 0;
}
#endif

// `first ? a : b` by bit masks. The vectoriser keeps these loops vectorised only so: it turns
// a ?: into control flow (the loop then stays scalar) where it may move work into an arm (a
// division that may trap), or store only in one arm (a value written back where it was read).
PD_INLINE float pick(bool first, float a, float b) {
  const std::uint32_t mask = std::uint32_t{0} - static_cast<std::uint32_t>(first);
  return std::bit_cast<float>((std::bit_cast<std::uint32_t>(a) & mask) | (std::bit_cast<std::uint32_t>(b) & ~mask));
}

PD_INLINE double pick(bool first, double a, double b) {
  const std::uint64_t mask = std::uint64_t{0} - static_cast<std::uint64_t>(first);
  return std::bit_cast<double>((std::bit_cast<std::uint64_t>(a) & mask) | (std::bit_cast<std::uint64_t>(b) & ~mask));
}

// Whether any of a point's results equals its float-rounded input, as a bit: the
// arithmetic's loops OR it over the block.
PD_INLINE std::uint32_t any_equal(float rx, float ry, float rz, float x, float y, float z) {
  return static_cast<std::uint32_t>(rx == x) | static_cast<std::uint32_t>(ry == y) |
         static_cast<std::uint32_t>(rz == z);
}

// A block's float results (3 · kBlock, x y z a point) back into the doubles they came from:
// a result equal to its float-rounded input keeps the input double, so that a map that leaves
// a value alone gives its bits back (-0.0 == +0.0: a zero keeps its sign); the others are
// widened. A pass of its own over the contiguous components (in the arithmetic's loop, the
// doubles' masks kept it from 16-float vectors, and normals took 8x as long), and where no
// result equals its input (`some_equal` 0: a block that moves), the widening alone.
PD_INLINE void keep_or_take(const float* results, std::uint32_t some_equal, double* v) {
  if (some_equal == 0) {
    for (std::size_t i = 0; i < 3 * kBlock; ++i) v[i] = static_cast<double>(results[i]);
    return;
  }
  for (std::size_t i = 0; i < 3 * kBlock; ++i) {
    v[i] = pick(results[i] == static_cast<float>(v[i]), v[i], static_cast<double>(results[i]));
  }
}

// v -> J v in place.
PD_INLINE void transform_vectors(const Maps& m, double* v) {
  alignas(64) float results[3 * kBlock];
  std::uint32_t some_equal = 0;
  for (std::size_t l = 0; l < kBlock; ++l) {
    const float x = static_cast<float>(v[3 * l]), y = static_cast<float>(v[3 * l + 1]),
                z = static_cast<float>(v[3 * l + 2]);
    const float rx = m.j[0][l] * x + m.j[1][l] * y + m.j[2][l] * z;
    const float ry = m.j[3][l] * x + m.j[4][l] * y + m.j[5][l] * z;
    const float rz = m.j[6][l] * x + m.j[7][l] * y + m.j[8][l] * z;
    results[3 * l] = rx;
    results[3 * l + 1] = ry;
    results[3 * l + 2] = rz;
    some_equal |= any_equal(rx, ry, rz, x, y, z);
  }
  keep_or_take(results, some_equal, v);
}

// n -> J^-T n scaled back to |n| in place (vertex_deformer.hpp transform_normal), through the
// cofactor matrix: cof = det(J) J^-T, negated where det < 0. The scale sqrt(|n|² / |cof n|²),
// one division and one square root as a renormalisation takes; 0 where cof n is 0 (J of rank
// 1 or 0), so a zero normal comes out zero; and 1 where cof n is n (J the identity), since
// the two squared lengths, contracted into FMAs in different orders, can differ in their
// last bit. The squares are in float: lengths from about 1e-19 to 1e19.
PD_INLINE void transform_normals(const Maps& m, double* v) {
  alignas(64) float results[3 * kBlock];
  std::uint32_t some_equal = 0;
  for (std::size_t l = 0; l < kBlock; ++l) {
    const float a = m.j[0][l], b = m.j[1][l], c = m.j[2][l];
    const float d = m.j[3][l], e = m.j[4][l], f = m.j[5][l];
    const float g = m.j[6][l], h = m.j[7][l], k = m.j[8][l];
    // Columns of J: (a d g), (b e h), (c f k); cofactor column 0 = col1 × col2, etc.
    const float c00 = e * k - h * f, c10 = h * c - b * k, c20 = b * f - e * c;
    const float c01 = f * g - k * d, c11 = k * a - c * g, c21 = c * d - f * a;
    const float c02 = d * h - g * e, c12 = g * b - a * h, c22 = a * e - d * b;
    const float det = a * c00 + d * c10 + g * c20;
    const float x = static_cast<float>(v[3 * l]), y = static_cast<float>(v[3 * l + 1]),
                z = static_cast<float>(v[3 * l + 2]);
    // cofactor matrix C has columns (c00 c10 c20), (c01 c11 c21), (c02 c12 c22).
    const float rx = c00 * x + c01 * y + c02 * z;
    const float ry = c10 * x + c11 * y + c12 * z;
    const float rz = c20 * x + c21 * y + c22 * z;
    const float input2 = x * x + y * y + z * z;
    const float length2 = rx * rx + ry * ry + rz * rz;
    const bool unchanged = (rx == x) & (ry == y) & (rz == z);
    const float ratio = pick(unchanged, 1.0f, pick(length2 > 0.0f, __builtin_sqrtf(input2 / length2), 0.0f));
    const float scale = det < 0.0f ? -ratio : ratio;
    const float nx = rx * scale, ny = ry * scale, nz = rz * scale;
    results[3 * l] = nx;
    results[3 * l + 1] = ny;
    results[3 * l + 2] = nz;
    some_equal |= any_equal(nx, ny, nz, x, y, z);
  }
  keep_or_take(results, some_equal, v);
}

// A block's points 0 .. count - 1 of an array of 3 doubles a point, as the fixed-count loops
// take them: in place where the block is whole and blends every point, else a copy padded
// with the last point, whose results go back for the points blended only.
struct PaddedPoints {
  PD_INLINE PaddedPoints(const BlockInput& in, std::size_t count, double* v)
      : values(count == kBlock && in.special == 0 ? v : copy), source(v), count_(count), special_(in.special) {
    if (values == v) return;
    for (std::size_t l = 0; l < kBlock; ++l) {
      const std::size_t from = l < count ? l : count - 1;
      for (std::size_t k = 0; k < 3; ++k) copy[3 * l + k] = v[3 * from + k];
    }
  }
  // The blended points' results back into the array (a special lane's value stays).
  PD_INLINE void put_back() const {
    if (values == source) return;
    for (std::size_t l = 0; l < count_; ++l) {
      if ((special_ >> l & 1u) != 0) continue;
      for (std::size_t k = 0; k < 3; ++k) source[3 * l + k] = copy[3 * l + k];
    }
  }

  alignas(64) double copy[3 * kBlock];
  double* values;
  double* source;
  std::size_t count_;
  std::uint32_t special_;
};

// Points 0 .. count - 1 of the block stored into out (3 · count doubles): the blended
// positions (a non-finite one counted, a special lane's too: the census only says where to
// look), and the rest positions of the special lanes.
PD_INLINE void store_block_positions(const Maps& maps, const BlockInput& in, const double* rest, std::size_t count,
                                     double* out, KernelCensus& census) {
  if (count == kBlock && in.special == 0) {
    census.non_finite += store_positions(maps, rest, out) ? 1 : 0;
    return;
  }
  alignas(64) double padded[3 * kBlock], moved[3 * kBlock];
  for (std::size_t l = 0; l < kBlock; ++l) {
    const std::size_t from = l < count ? l : count - 1;
    for (std::size_t k = 0; k < 3; ++k) padded[3 * l + k] = rest[3 * from + k];
  }
  census.non_finite += store_positions(maps, padded, moved) ? 1 : 0;
  census.special += static_cast<std::size_t>(__builtin_popcount(in.special));
  for (std::size_t l = 0; l < count; ++l) {
    const double* from = (in.special >> l & 1u) != 0 ? rest : moved;
    for (std::size_t k = 0; k < 3; ++k) out[3 * l + k] = from[3 * l + k];
  }
}

// v -> J v and n -> J^-T n in place for points 0 .. count - 1, the special lanes' left as
// they were.
PD_INLINE void transform_block_vectors(const Maps& maps, const BlockInput& in, std::size_t count, double* v) {
  const PaddedPoints lanes(in, count, v);
  transform_vectors(maps, lanes.values);
  lanes.put_back();
}

PD_INLINE void transform_block_normals(const Maps& maps, const BlockInput& in, std::size_t count, double* v) {
  const PaddedPoints lanes(in, count, v);
  transform_normals(maps, lanes.values);
  lanes.put_back();
}

#include "simd/simd_jacobian_kernel.inc"  // J and R_J for the attribute rules

PD_INLINE float* aligned(float* p) {
  const auto address = reinterpret_cast<std::uintptr_t>(p);
  return reinterpret_cast<float*>((address + 63) & ~std::uintptr_t{63});
}

PD_INLINE void origin_floats(const double* origin, float (&o)[3]) {
  for (int k = 0; k < 3; ++k) o[k] = static_cast<float>(origin[k]);
}

// The frame with on_centre_folds set: whether each probe's weight on its centre (the
// division raw_weight makes there, in float) is above kFoldedWeightLimit, so that a lane on a
// centre, or one the cap would change, fails the folded sums' test of Σ |w| whatever its
// other weights (a sum of terms, each rounded upwards or not, is at least the largest).
PD_INLINE KernelFrame with_on_centre_folds(const KernelFrame& frame, const ProbeRecord* probes) {
  KernelFrame f = frame;
  bool folds = !frame.reach_filter;
  for (std::size_t i = 0; i < frame.probes; ++i) {
    const float on_centre_weight = probes[i].strength_radius / probes[i].on_centre;
    folds = folds && __builtin_fabsf(on_centre_weight) > kFoldedWeightLimit;
  }
  static_assert(kMaxInverseWeight > kFoldedWeightLimit);  // the cap changes only weights above the limit
  f.on_centre_folds = folds;
  return f;
}

void deform_range(const KernelFrame& frame_in, const ProbeRecord* probes, const KernelPoints& points, std::size_t begin,
                  std::size_t end, const double* origin, float* scratch_unaligned, KernelCensus& census) {
  const KernelFrame frame = with_on_centre_folds(frame_in, probes);
  float* scratch = aligned(scratch_unaligned);
  float origin_f[3];
  origin_floats(origin, origin_f);
  BlockInput in;
  Maps maps;
  const BlendOutput output = blend_output(points);
#if defined(__AVX512F__)
  // Whole blocks of points with nothing but positions, no mask and no filter: one vector of
  // lanes a block, kept in registers from the load to the store (through BlockInput and
  // Maps, each vector's store and reload took a tenth of the time: perf, Zen 5). The same
  // arithmetic as the path below, bit for bit.
  const bool direct = points.mask == nullptr && output == kDisplacements && !frame.reach_filter;
  const OriginPattern pattern(origin);
  const V envelope = splat(frame.envelope);
#endif
  for (std::size_t first = begin; first < end; first += kBlock) {
    const std::size_t count = end - first < kBlock ? end - first : kBlock;
#if defined(__AVX512F__)
    if (direct && count == kBlock) {
      const double* p = points.rest + 3 * first;
      V x, y, z;
      if (!load_whole_block(p, pattern, x, y, z)) {  // else a point to leave alone: below
        V d[3];
        blend_slice(frame, probes, Block{x, y, z, envelope}, origin_f, scratch, output, maps, 0, d);
        census.non_finite += store_positions(d, p, points.deformed + 3 * first) ? 1 : 0;
        continue;
      }
    }
#endif
    load_block(points.rest, points.mask, frame.envelope, first, count, origin, in);
    blend_block(frame, probes, in, origin_f, scratch, output, maps);
    store_block_positions(maps, in, points.rest + 3 * first, count, points.deformed + 3 * first, census);
    for (std::size_t a = 0; a < points.vector_count; ++a)
      transform_block_vectors(maps, in, count, points.vectors[a] + 3 * first);
    for (std::size_t a = 0; a < points.normal_count; ++a)
      transform_block_normals(maps, in, count, points.normals[a] + 3 * first);
    if (points.linear_maps != nullptr) {
      store_block_maps(maps, in, count, points.linear_maps + 9 * first, points.rotations + 9 * first);
    }
    if (points.float_maps != nullptr) {
      store_block_float_maps(maps, in, count, points.float_maps + first, points.float_map_stride);
    }
  }
}

// velocity += (x1 - x0) · fps for every lane; whether an increment is not finite.
PD_INLINE bool add_velocity(const Maps& before, const Maps& after, const BlockInput& in, double fps, double* v) {
  std::uint64_t non_finite = 0;
  for (std::size_t l = 0; l < kBlock; ++l) {
    const float x = in.x[l], y = in.y[l], z = in.z[l];
    for (int k = 0; k < 3; ++k) {
      const float x0 =
          before.j[3 * k][l] * x + before.j[3 * k + 1][l] * y + before.j[3 * k + 2][l] * z + before.offset[k][l];
      const float x1 =
          after.j[3 * k][l] * x + after.j[3 * k + 1][l] * y + after.j[3 * k + 2][l] * z + after.offset[k][l];
      const double increment = static_cast<double>(x1 - x0) * fps;
      non_finite |= carried(increment, kNonFiniteCarry);
      v[3 * l + static_cast<std::size_t>(k)] += increment;
    }
  }
  return (non_finite >> 63) != 0;
}

// add_velocity for points 0 .. count - 1, the special lanes' velocities left as they were,
// and counted.
PD_INLINE void add_block_velocity(const Maps& before, const Maps& after, const BlockInput& in, double fps,
                                  std::size_t count, double* v, KernelCensus& census) {
  const PaddedPoints lanes(in, count, v);
  census.non_finite += add_velocity(before, after, in, fps, lanes.values) ? 1 : 0;
  census.special += static_cast<std::size_t>(__builtin_popcount(in.special));
  lanes.put_back();
}

void velocity_range(const KernelFrame& before_in, const ProbeRecord* probes_before, const KernelFrame& after_in,
                    const ProbeRecord* probes_after, double fps, const double* rest, const double* mask,
                    double* velocity, std::size_t begin, std::size_t end, const double* origin,
                    float* scratch_unaligned, KernelCensus& census) {
  const KernelFrame before = with_on_centre_folds(before_in, probes_before);
  const KernelFrame after = with_on_centre_folds(after_in, probes_after);
  float* scratch = aligned(scratch_unaligned);
  float origin_f[3];
  origin_floats(origin, origin_f);
  BlockInput in_before, in_after;
  Maps maps_before, maps_after;
  for (std::size_t first = begin; first < end; first += kBlock) {
    const std::size_t count = end - first < kBlock ? end - first : kBlock;
    load_block(rest, mask, before.envelope, first, count, origin, in_before);
    load_block(rest, mask, after.envelope, first, count, origin, in_after);
    blend_block(before, probes_before, in_before, origin_f, scratch, kMaps, maps_before);
    blend_block(after, probes_after, in_after, origin_f, scratch, kMaps, maps_after);
    add_block_velocity(maps_before, maps_after, in_before, fps, count, velocity + 3 * first, census);
  }
}

// The grid path's gather: points indices[0 .. count - 1] into contiguous local arrays (the
// mask too, when there is one), so that the range path's loads and stores serve them.
struct GatheredBlock {
  alignas(64) double rest[3 * kBlock];
  alignas(64) double mask[kBlock];
  alignas(64) double out[3 * kBlock];
};

PD_INLINE void gather_xyz(const double* from, const std::uint32_t* indices, std::size_t count, double* to) {
  for (std::size_t l = 0; l < count; ++l) {
    const double* p = from + 3 * static_cast<std::size_t>(indices[l]);
    to[3 * l] = p[0];
    to[3 * l + 1] = p[1];
    to[3 * l + 2] = p[2];
  }
}

PD_INLINE void scatter_xyz(const double* from, const std::uint32_t* indices, std::size_t count, double* to) {
  for (std::size_t l = 0; l < count; ++l) {
    double* p = to + 3 * static_cast<std::size_t>(indices[l]);
    p[0] = from[3 * l];
    p[1] = from[3 * l + 1];
    p[2] = from[3 * l + 2];
  }
}

PD_INLINE const double* gather_block(const double* rest, const double* mask, const std::uint32_t* indices,
                                     std::size_t count, GatheredBlock& g) {
  gather_xyz(rest, indices, count, g.rest);
  if (mask == nullptr) return nullptr;
  for (std::size_t l = 0; l < count; ++l) g.mask[l] = mask[indices[l]];
  return g.mask;
}

void deform_block(const KernelFrame& frame, const ProbeRecord* probes, const KernelPoints& points,
                  const std::uint32_t* indices, std::size_t count, const double* origin, float* scratch_unaligned,
                  KernelCensus& census) {
  if (count == 0) return;
  float* scratch = aligned(scratch_unaligned);
  float origin_f[3];
  origin_floats(origin, origin_f);
  GatheredBlock g;
  const double* mask = gather_block(points.rest, points.mask, indices, count, g);
  BlockInput in;
  Maps maps;
  load_block(g.rest, mask, frame.envelope, 0, count, origin, in);
  blend_block(frame, probes, in, origin_f, scratch, blend_output(points), maps);
  store_block_positions(maps, in, g.rest, count, g.out, census);
  scatter_xyz(g.out, indices, count, points.deformed);
  for (std::size_t a = 0; a < points.vector_count; ++a) {
    gather_xyz(points.vectors[a], indices, count, g.out);
    transform_block_vectors(maps, in, count, g.out);
    scatter_xyz(g.out, indices, count, points.vectors[a]);
  }
  for (std::size_t a = 0; a < points.normal_count; ++a) {
    gather_xyz(points.normals[a], indices, count, g.out);
    transform_block_normals(maps, in, count, g.out);
    scatter_xyz(g.out, indices, count, points.normals[a]);
  }
  if (points.linear_maps != nullptr) scatter_block_maps(maps, in, indices, count, points.linear_maps, points.rotations);
}

void velocity_block(const KernelFrame& before, const ProbeRecord* probes_before, const KernelFrame& after,
                    const ProbeRecord* probes_after, double fps, const double* rest, const double* mask,
                    double* velocity, const std::uint32_t* indices, std::size_t count, const double* origin,
                    float* scratch_unaligned, KernelCensus& census) {
  if (count == 0) return;
  float* scratch = aligned(scratch_unaligned);
  float origin_f[3];
  origin_floats(origin, origin_f);
  GatheredBlock g;
  const double* local_mask = gather_block(rest, mask, indices, count, g);
  BlockInput in_before, in_after;
  Maps maps_before, maps_after;
  load_block(g.rest, local_mask, before.envelope, 0, count, origin, in_before);
  load_block(g.rest, local_mask, after.envelope, 0, count, origin, in_after);
  blend_block(before, probes_before, in_before, origin_f, scratch, kMaps, maps_before);
  blend_block(after, probes_after, in_after, origin_f, scratch, kMaps, maps_after);
  gather_xyz(velocity, indices, count, g.out);
  add_block_velocity(maps_before, maps_after, in_before, fps, count, g.out, census);
  scatter_xyz(g.out, indices, count, velocity);
}

#undef PD_INLINE

}  // namespace

KernelTable kernel_table() { return {&deform_range, &velocity_range, &deform_block, &velocity_block}; }

}  // namespace probedeform::simd::detail::PROBEDEFORM_SIMD_ISA
