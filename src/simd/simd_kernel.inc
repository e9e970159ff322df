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
// How it vectorises: V is GCC's generic vector (vector_size) of kW floats, the target's
// native width (16 with AVX-512, 8 with AVX2, 4 with SSE2), so that the arithmetic, the
// compares and selects (c ? a : b, lane by lane) and the bit tricks of scalar.glsl, all
// plain C++ on V, compile to one instruction each; sqrt is a loop over the lanes that GCC
// turns into sqrtps (-fno-math-errno). A block of kBlock points is blended kW lanes at a
// time. Loads and stores of the interleaved double points are plain loops over fixed-size
// float arrays, auto-vectorised (cvtpd2ps and permutes for the stride of 3).
#ifndef PROBEDEFORM_SIMD_ISA
#error "define PROBEDEFORM_SIMD_ISA (baseline, avx2 or avx512) before including simd_kernel.inc"
#endif

#if defined(__SSE2__)
#include <immintrin.h>  // movemask and test-mask: no out-of-line copies (always inline)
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

PD_INLINE V splat(float a) { return V{} + a; }
PD_INLINE VI splat_int(std::int32_t a) { return VI{} + a; }
PD_INLINE V as_float(VI a) { return __builtin_bit_cast(V, a); }
PD_INLINE VI as_int(V a) { return __builtin_bit_cast(VI, a); }
PD_INLINE V select(VI c, V a, V b) { return c ? a : b; }
PD_INLINE V vmin(V a, V b) { return a < b ? a : b; }
PD_INLINE V vmax(V a, V b) { return a > b ? a : b; }
PD_INLINE V clamp(V x, float lo, float hi) { return vmin(vmax(x, splat(lo)), splat(hi)); }
PD_INLINE V vabs(V a) { return as_float(as_int(a) & 0x7fffffff); }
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
  const VI swap = (quadrant & 1) != 0;
  const V sin_abs = select(swap, cos_r, sin_r);
  const V cos_abs = select(swap, sin_r, cos_r);
  s = select((quadrant & 2) != 0, -sin_abs, sin_abs);
  c = select(((quadrant + 1) & 2) != 0, -cos_abs, cos_abs);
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

// x = k ln 2 + r, |r| <= ln2/2: returns expm1(r) and 2^k (exactly; +inf from y > 88.38).
PD_INLINE V expm1_reduced(V x, V& two_k) {
  const V y = clamp(x, kExpArgumentMin, kExpArgumentMax);
  const V k = round_nearest(y * kInverseLn2);
  V r = y - k * kLn2Hi;
  r = r - k * kLn2Lo;
  two_k = as_float((to_int(k) + 127) << 23);
  return PROBEDEFORM_EXPM1_REDUCED(r);
}

PD_INLINE V exp_accurate(V x) {
  V two_k;
  const V em = expm1_reduced(x, two_k);
  return two_k + two_k * em;
}

PD_INLINE V expm1(V x) {
  V two_k;
  const V em = expm1_reduced(x, two_k);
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

// One ramp's final weights, probe i's in w[i · kW ...] (falloff_weights, then
// normalise_weights, then the scale; the inverse falloff's on-centre rule).
template <int Falloff, class Probes>
PD_INLINE void ramp_weights_of(const KernelRamp& ramp, const Block& b, Probes probes, std::size_t n, float* w) {
  V total = splat(0.0f);
  V largest = splat(-__builtin_inff());
  VI hit = splat_int(-1);  // the first on-centre probe, or -1
  for (std::size_t i = 0; i < n; ++i) {
    const ProbeRecord& p = probes[i];
    const V d2 = squared_distance(b, p);
    V raw;
    if constexpr (Falloff == kInverse) {
      const VI on = d2 < p.on_centre;
      hit = ((hit < 0) & on) ? splat_int(static_cast<std::int32_t>(i)) : hit;
      const V floored = vmax(d2, splat(p.on_centre));
      raw = ramp.square ? p.strength_radius / floored : p.strength_radius * pow_accurate(floored, -0.5f * ramp.power);
      raw = clamp(raw, -kMaxInverseWeight, kMaxInverseWeight);
    } else if constexpr (Falloff == kCutoff) {
      const V d = vsqrt(d2);
      const VI inside = d < p.radius;
      // Lanes out of reach (half of them with the grid's kept probes) square 1, not the floor:
      // the floor's square underflows, and an underflowing multiply took a quarter of the
      // kernel's time on Zen 5 (perf). The same weights, bit for bit. (weights.glsl keeps the
      // floor: the same change measured no faster on lavapipe, 1M and 10M points.)
      const V x = select(inside, vmax((p.radius - d) / p.radius, splat(kFloatMinNormal)), splat(1.0f));
      raw = select(inside, p.strength * (ramp.square ? x * x : pow_accurate(x, ramp.power)), splat(0.0f));
    } else {
      raw = p.strength * evaluate_curve(ramp, vsqrt(d2) / p.radius);
    }
    store(w + i * kW, raw);
    total += raw;
    largest = vmax(largest, raw);
  }
  if (ramp.normalisation == kSoftmax) {
    total = splat(0.0f);
    for (std::size_t i = 0; i < n; ++i) {
      const V e = exp_accurate(load(w + i * kW) - largest);
      store(w + i * kW, e);
      total += e;
    }
  }
  V divisor = splat(1.0f);  // none
  if (ramp.normalisation == kLinear) divisor = select(total > 0.0f, total, divisor);
  if (ramp.normalisation == kCap) divisor = select(total > 1.0f, total, divisor);
  if (ramp.normalisation == kSoftmax) divisor = total;
  const V factor = b.scale / divisor;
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
      ramp_weights_of<kInverse>(ramp, b, probes, n, w);
      return;
    case kCutoff:
      ramp_weights_of<kCutoff>(ramp, b, probes, n, w);
      return;
    default:
      ramp_weights_of<kCurve>(ramp, b, probes, n, w);
      return;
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
  const VI small = theta2 < kSmallAngle2;
  const V theta = vsqrt(theta2);
  V sin_half, cos_half;
  sin_cos(0.5f * theta, sin_half, cos_half);
  const V sin_half_over_theta = sin_half / theta;  // discarded (series) at θ = 0
  const V a = select(small, 1.0f - theta2 * kRodriguesA2, 2.0f * cos_half * sin_half_over_theta);
  const V b = select(small, 0.5f - theta2 * kRodriguesB2, 2.0f * sin_half_over_theta * sin_half_over_theta);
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
  const VI scalar = p2 == 0.0f;
  const V p = select(scalar, splat(0.0f), p_raw);
  const V r = select(scalar, splat(0.0f), clamp(0.5f * det, -1.0f, 1.0f));
  V sin_phi, cos_phi;
  sin_cos_small(acos_accurate(r) * (1.0f / 3.0f), sin_phi, cos_phi);
  const V largest = q + 2.0f * p * cos_phi;
  const V smallest = q - p * (cos_phi + kSqrt3 * sin_phi);
  const V middle = vmin(vmax(3.0f * q - largest - smallest, smallest), largest);
  const VI zero_p = p == 0.0f;
  l1 = select(zero_p, q, largest);
  l2 = select(zero_p, q, middle);
  l3 = select(zero_p, q, smallest);
}

// exp(Y) in Newton's divided-difference form (sym3.glsl exp_sym).
PD_INLINE Sym3 exp_sym(const Sym3& y) {
  V l1, l2, l3;
  eigenvalues_sym(y, l1, l2, l3);
  const V h1 = l1 - l2, h2 = l2 - l3, spread = l1 - l3;
  const V mean = (l1 + l2 + l3) * (1.0f / 3.0f);
  const V exp_l2 = exp_accurate(l2);
  const V expm1_h1 = expm1(h1);
  const V expm1_h2 = expm1(-h2);
  const V f1 = exp_l2 + exp_l2 * expm1_h1;
  const V d1 = select(h1 == 0.0f, exp_l2, exp_l2 * (expm1_h1 / h1));
  const V d23 = select(h2 == 0.0f, exp_l2, exp_l2 * (-expm1_h2 / h2));
  const V d2 = select(spread < kConfluentSpread, 0.5f * (exp_l2 + exp_l2 * (mean - l2)), (d1 - d23) / spread);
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
};

// The weights of every component, the sums of blend(), the closed forms: math.md "lie",
//   x' = exp([ω̄]x) exp(Ȳ) (x - c̄) + c̄ + t̄.
template <class Probes>
PD_INLINE void blend_slice(const KernelFrame& frame, Probes probes, const Block& b, const float* origin_f,
                           float* scratch, Maps& maps, std::size_t at) {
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
  V omega[3] = {splat(0.0f), splat(0.0f), splat(0.0f)};
  V y[6] = {splat(0.0f), splat(0.0f), splat(0.0f), splat(0.0f), splat(0.0f), splat(0.0f)};
  V t[3] = {splat(0.0f), splat(0.0f), splat(0.0f)};
  V c[3] = {splat(0.0f), splat(0.0f), splat(0.0f)};
  V c_weight = splat(0.0f);
  for (std::size_t i = 0; i < n; ++i) {
    const ProbeRecord& p = probes[i];
    const V wr = load(w_rotation + i * kW);
    const V ws = load(w_stretch + i * kW);
    const V wt = load(w_translation + i * kW);
    const V wa = vabs(wt);
    for (int k = 0; k < 3; ++k) omega[k] += wr * p.omega[k];
    for (int k = 0; k < 6; ++k) y[k] += ws * p.log_stretch[k];
    for (int k = 0; k < 3; ++k) t[k] += wt * p.displacement[k];
    for (int k = 0; k < 3; ++k) c[k] += wa * p.blend_centre[k];
    c_weight += wa;
  }
  // c̄ = Σ |w| c / Σ |w|; with no translation weight the world origin, -o here.
  const VI has_centre = c_weight > 0.0f;
  const V inverse_weight = 1.0f / c_weight;
  for (int k = 0; k < 3; ++k) c[k] = select(has_centre, c[k] * inverse_weight, splat(-origin_f[k]));

  V r[3][3];
  exp_so3(omega[0], omega[1], omega[2], r);
  const Sym3 s = exp_sym({y[0], y[1], y[2], y[3], y[4], y[5]});
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) store(maps.r[3 * i + k] + at, r[i][k]);
    const V j0 = r[i][0] * s.xx + r[i][1] * s.xy + r[i][2] * s.xz;
    const V j1 = r[i][0] * s.xy + r[i][1] * s.yy + r[i][2] * s.yz;
    const V j2 = r[i][0] * s.xz + r[i][1] * s.yz + r[i][2] * s.zz;
    store(maps.j[3 * i] + at, j0);
    store(maps.j[3 * i + 1] + at, j1);
    store(maps.j[3 * i + 2] + at, j2);
    store(maps.offset[i] + at, (c[i] + t[i]) - (j0 * c[0] + j1 * c[1] + j2 * c[2]));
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

// Points first .. first + count - 1 relative to the origin; a short block repeats its last
// point, so every lane computes something finite.
PD_INLINE void load_block(const double* rest, const double* mask, float envelope, std::size_t first, std::size_t count,
                          const double* o, BlockInput& in) {
  bool beyond = false;
  if (count == kBlock) {
    const double* p = rest + 3 * first;
    for (int l = 0; l < kB; ++l) {
      in.x[l] = static_cast<float>(p[3 * l] - o[0]);
      in.y[l] = static_cast<float>(p[3 * l + 1] - o[1]);
      in.z[l] = static_cast<float>(p[3 * l + 2] - o[2]);
    }
    beyond = any_carries(p, 3 * kBlock, kLimitCarry);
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

// The blended maps of a whole block, one native vector of lanes at a time.
PD_INLINE void blend_block(const KernelFrame& frame, const ProbeRecord* probes, const BlockInput& in,
                           const float* origin_f, float* scratch, Maps& maps) {
  for (std::size_t at = 0; at < kBlock; at += kW) {
    const Block b{load(in.x + at), load(in.y + at), load(in.z + at), load(in.scale + at)};
    if (frame.reach_filter) {
      auto* kept = reinterpret_cast<std::uint32_t*>(scratch + 3 * frame.probes * kBlock);
      KernelFrame kept_frame = frame;
      kept_frame.probes = keep_in_reach(probes, frame.probes, b, kept);
      blend_slice(kept_frame, KeptProbes{probes, kept}, b, origin_f, scratch, maps, at);
    } else {
      blend_slice(frame, probes, b, origin_f, scratch, maps, at);
    }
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

// x' = x + ((J - I)(x - o) + offset) for every lane into out (3 · kBlock doubles): the float
// part is the displacement, so the rounding is relative to how far a point moves, and a
// point whose map is the identity (of a still rig, or beyond every probe's reach) keeps its
// input bits. Whether a displacement is not finite (the rest position of a point the kernel
// blends is finite, and below 2^60: the sum is finite exactly where the displacement is),
// tested in the same loop, on the values in registers.
PD_INLINE bool store_positions(const Maps& m, const BlockInput& in, const double* rest, double* out) {
  std::uint32_t non_finite = 0;
  for (std::size_t l = 0; l < kBlock; ++l) {
    const float x = in.x[l], y = in.y[l], z = in.z[l];
    const float dx = (m.j[0][l] - 1.0f) * x + m.j[1][l] * y + m.j[2][l] * z + m.offset[0][l];
    const float dy = m.j[3][l] * x + (m.j[4][l] - 1.0f) * y + m.j[5][l] * z + m.offset[1][l];
    const float dz = m.j[6][l] * x + m.j[7][l] * y + (m.j[8][l] - 1.0f) * z + m.offset[2][l];
    non_finite |= float_carried(dx) | float_carried(dy) | float_carried(dz);
    out[3 * l] = rest[3 * l] - negated(dx);
    out[3 * l + 1] = rest[3 * l + 1] - negated(dy);
    out[3 * l + 2] = rest[3 * l + 2] - negated(dz);
  }
  return (non_finite >> 31) != 0;
}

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
    census.non_finite += store_positions(maps, in, rest, out) ? 1 : 0;
    return;
  }
  alignas(64) double padded[3 * kBlock], moved[3 * kBlock];
  for (std::size_t l = 0; l < kBlock; ++l) {
    const std::size_t from = l < count ? l : count - 1;
    for (std::size_t k = 0; k < 3; ++k) padded[3 * l + k] = rest[3 * from + k];
  }
  census.non_finite += store_positions(maps, in, padded, moved) ? 1 : 0;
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

void deform_range(const KernelFrame& frame, const ProbeRecord* probes, const KernelPoints& points, std::size_t begin,
                  std::size_t end, const double* origin, float* scratch_unaligned, KernelCensus& census) {
  float* scratch = aligned(scratch_unaligned);
  float origin_f[3];
  origin_floats(origin, origin_f);
  BlockInput in;
  Maps maps;
  for (std::size_t first = begin; first < end; first += kBlock) {
    const std::size_t count = end - first < kBlock ? end - first : kBlock;
    load_block(points.rest, points.mask, frame.envelope, first, count, origin, in);
    blend_block(frame, probes, in, origin_f, scratch, maps);
    store_block_positions(maps, in, points.rest + 3 * first, count, points.deformed + 3 * first, census);
    for (std::size_t a = 0; a < points.vector_count; ++a)
      transform_block_vectors(maps, in, count, points.vectors[a] + 3 * first);
    for (std::size_t a = 0; a < points.normal_count; ++a)
      transform_block_normals(maps, in, count, points.normals[a] + 3 * first);
    if (points.linear_maps != nullptr) {
      store_block_maps(maps, in, count, points.linear_maps + 9 * first, points.rotations + 9 * first);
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

void velocity_range(const KernelFrame& before, const ProbeRecord* probes_before, const KernelFrame& after,
                    const ProbeRecord* probes_after, double fps, const double* rest, const double* mask,
                    double* velocity, std::size_t begin, std::size_t end, const double* origin,
                    float* scratch_unaligned, KernelCensus& census) {
  float* scratch = aligned(scratch_unaligned);
  float origin_f[3];
  origin_floats(origin, origin_f);
  BlockInput in_before, in_after;
  Maps maps_before, maps_after;
  for (std::size_t first = begin; first < end; first += kBlock) {
    const std::size_t count = end - first < kBlock ? end - first : kBlock;
    load_block(rest, mask, before.envelope, first, count, origin, in_before);
    load_block(rest, mask, after.envelope, first, count, origin, in_after);
    blend_block(before, probes_before, in_before, origin_f, scratch, maps_before);
    blend_block(after, probes_after, in_after, origin_f, scratch, maps_after);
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
  blend_block(frame, probes, in, origin_f, scratch, maps);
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
  blend_block(before, probes_before, in_before, origin_f, scratch, maps_before);
  blend_block(after, probes_after, in_after, origin_f, scratch, maps_after);
  gather_xyz(velocity, indices, count, g.out);
  add_block_velocity(maps_before, maps_after, in_before, fps, count, g.out, census);
  scatter_xyz(g.out, indices, count, velocity);
}

#undef PD_INLINE

}  // namespace

KernelTable kernel_table() { return {&deform_range, &velocity_range, &deform_block, &velocity_block}; }

}  // namespace probedeform::simd::detail::PROBEDEFORM_SIMD_ISA
