// The float splat rules on a block of kSplatFloatLanes lanes (math/splat_block.hpp): the
// arithmetic of deform_splat_shape and rotate_splat_sh (math/splat_covariance.hpp,
// math/sh_rotation.hpp) in float, vectorised across the lanes, exp and log by polynomials.
//
// Included by math/splat_block_float_{baseline,avx2,avx512}.cpp, each compiled with its own
// target flags (src/CMakeLists.txt: -ffp-contract=fast, so a * b + c is fused where the
// target has FMA; -fno-math-errno, so sqrt vectorises; -Wno-psabi), with
// PROBEDEFORM_SPLAT_ISA naming the entry point and PROBEDEFORM_SPLAT_WIDTH the floats of
// one native vector. Everything but the entry point is in an anonymous namespace and always
// inlined (see math/splat_lanes.hpp).
#if !defined(PROBEDEFORM_SPLAT_ISA) || !defined(PROBEDEFORM_SPLAT_WIDTH)
#error "define PROBEDEFORM_SPLAT_ISA and PROBEDEFORM_SPLAT_WIDTH before including splat_block_float_kernel.inc"
#endif

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <utility>

#include "math/sh_rotation.hpp"
#include "math/splat_block.hpp"
#include "math/splat_block_float_kernel.hpp"
#include "math/splat_covariance.hpp"
#include "math/splat_lanes.hpp"

namespace probedeform {

namespace {

using namespace detail::lanes;  // NOLINT(google-build-using-namespace): the lanes' operators

template <std::size_t W>
using F = Lanes<float, W, kSplatFloatLanes>;
template <std::size_t W>
using M = Lanes<std::int32_t, W, kSplatFloatLanes>;

template <std::size_t W>
PD_INLINE F<W> vsqrt(const F<W>& x) {
  return sqrt_lanes(x);
}
template <std::size_t W>
PD_INLINE F<W> vabs(const F<W>& x) {
  return abs_lanes(x);
}
template <std::size_t W>
PD_INLINE F<W> vmax(const F<W>& a, const F<W>& b) {
  return select(a < b, b, a);
}
template <std::size_t W>
PD_INLINE F<W> vmin(const F<W>& a, const F<W>& b) {
  return select(b < a, b, a);
}
template <std::size_t W>
PD_INLINE M<W> bits_of(const F<W>& x) {
  M<W> m;
  std::memcpy(&m, &x, sizeof m);
  return m;
}
template <std::size_t W>
PD_INLINE F<W> float_of_bits(const M<W>& m) {
  F<W> x;
  std::memcpy(&x, &m, sizeof x);
  return x;
}
template <std::size_t W>
PD_INLINE F<W> to_float(const M<W>& m) {
  return each<F<W>>([&](std::size_t k) { return __builtin_convertvector(m.part[k], typename F<W>::Native); });
}
// Rounded towards zero.
template <std::size_t W>
PD_INLINE M<W> to_int(const F<W>& x) {
  return each<M<W>>([&](std::size_t k) { return __builtin_convertvector(x.part[k], typename M<W>::Native); });
}
template <std::size_t W>
PD_INLINE M<W> finite(const F<W>& x) {
  return vabs(x) <= std::numeric_limits<float>::max();
}

// e^x for x in [-kSplatFloatScaleRange, 0] (Cephes' expf): x = n ln2 + r, |r| <= ln2 / 2,
// e^r by its degree-6 polynomial, 2^n by the exponent's bits; within 2 ulp.
template <std::size_t W>
PD_INLINE F<W> vexp(const F<W>& x) {
  const M<W> n = to_int(x * std::numbers::log2e_v<float> - 0.5F);  // the nearest integer, as x <= 0
  const F<W> fn = to_float(n);
  const F<W> r = (x - fn * 0.693359375F) + fn * 2.12194440e-4F;  // ln 2 in two parts
  F<W> p = 1.9875691500e-4F * r + 1.3981999507e-3F;
  p = p * r + 8.3334519073e-3F;
  p = p * r + 4.1665795894e-2F;
  p = p * r + 1.6666665459e-1F;
  p = p * r + 5.0000001201e-1F;
  const F<W> er = p * (r * r) + r + 1.0F;
  return er * float_of_bits<W>((n + 127) << 23);
}

// log x for x positive and normal (Cephes' logf): x = m 2^e, m in [sqrt(1/2), sqrt 2),
// log m by its degree-9 polynomial in m - 1; within 2 ulp.
template <std::size_t W>
PD_INLINE F<W> vlog(const F<W>& x) {
  const M<W> b = bits_of(x);
  const F<W> m = float_of_bits<W>((b & 0x007fffff) | 0x3f000000);  // [0.5, 1)
  const M<W> small = m < std::numbers::sqrt2_v<float> * 0.5F;      // all ones: -1
  const F<W> fe = to_float<W>(((b >> 23) & 0xff) - 126 + small);
  const F<W> y = select(small, m + m, m) - 1.0F;
  const F<W> z = y * y;
  F<W> p = 7.0376836292e-2F * y - 1.1514610310e-1F;
  p = p * y + 1.1676998740e-1F;
  p = p * y - 1.2420140846e-1F;
  p = p * y + 1.4249322787e-1F;
  p = p * y - 1.6668057665e-1F;
  p = p * y + 2.0000714765e-1F;
  p = p * y - 2.4999993993e-1F;
  p = p * y + 3.3333331174e-1F;
  const F<W> tail = (p * y * z - fe * 2.12194440e-4F) - 0.5F * z;
  return (y + tail) + fe * 0.693359375F;
}

// deform_splat_shape's arithmetic in float on the lanes `vector` (J not the identity, every
// input finite); lanes beyond float's reach join `scalar`.
template <std::size_t W>
PD_INLINE void deform_shapes(SplatBlockFloat& block, const M<W>& vector, M<W>& scalar) {
  using V = F<W>;
  V j[3][3];
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) j[i][k] = load<V>(block.linear[static_cast<std::size_t>(3 * i + k)]);
  }
  const V s0 = load<V>(block.log_scale[0]), s1 = load<V>(block.log_scale[1]), s2 = load<V>(block.log_scale[2]);
  const V qw = load<V>(block.rot[0]), qx = load<V>(block.rot[1]), qy = load<V>(block.rot[2]),
          qz = load<V>(block.rot[3]);

  // σ relative to the largest; q's squared length well inside float's range.
  const V unit = vmax(s0, vmax(s1, s2));
  const V n2 = qw * qw + qx * qx + qy * qy + qz * qz;
  scalar |= vector & ~((vmin(s0, vmin(s1, s2)) - unit >= -kSplatFloatScaleRange) & (n2 > 1e-30F) & (n2 < 1e30F));
  // rotation_of(q).
  const V sq = 2.0F / select(n2 > 0.0F, n2, broadcast<V>(1.0F));
  const V xx = sq * qx * qx, yy = sq * qy * qy, zz = sq * qz * qz;
  const V xy = sq * qx * qy, xz = sq * qx * qz, yz = sq * qy * qz;
  const V wx = sq * qw * qx, wy = sq * qw * qy, wz = sq * qw * qz;
  const V r[3][3] = {
      {1.0F - (yy + zz), xy - wz, xz + wy}, {xy + wz, 1.0F - (xx + zz), yz - wx}, {xz - wy, yz + wx, 1.0F - (xx + yy)}};
  const V zero = broadcast<V>(0.0F);
  const V sigma_in[3] = {vexp(vmax(s0 - unit, -kSplatFloatScaleRange + zero)),
                         vexp(vmax(s1 - unit, -kSplatFloatScaleRange + zero)),
                         vexp(vmax(s2 - unit, -kSplatFloatScaleRange + zero))};
  V a[3][3];  // J R diag(σ)
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) a[i][k] = (j[i][0] * r[0][k] + j[i][1] * r[1][k] + j[i][2] * r[2][k]) * sigma_in[k];
  }

  // A scaled by 2^-e to a largest entry in [0.5, 1), as splat_shape_from_factor does.
  V largest = zero;
  for (auto& row : a) {
    for (V& entry : row) largest = vmax(largest, vabs(entry));
  }
  const M<W> field = (bits_of(largest) >> 23) & 0xff;  // largest = m 2^(field - 126), m in [0.5, 1)
  scalar |= vector & ~((largest > 0.0F) & (field >= 1) & (field <= 252));
  const M<W> active = vector & ~scalar;
  const M<W> exponent = select(active, field - 126, broadcast<M<W>>(0));
  const V inverse = float_of_bits<W>((127 - exponent) << 23);  // 2^-exponent
  for (auto& row : a) {
    for (V& entry : row) entry *= inverse;
  }
  const V log_unit = unit + to_float(exponent) * std::numbers::ln2_v<float>;

  // The one-sided Jacobi sweeps, each lane rotating until its columns are orthogonal.
  constexpr float eps = std::numeric_limits<float>::epsilon();
  constexpr float tolerance2 =
      static_cast<float>(detail::kSplatJacobiTolerance * detail::kSplatJacobiTolerance) * eps * eps;
  const float large_zeta = 1.0F / std::sqrt(eps);
  const auto dot = [&](int p, int q) { return a[0][p] * a[0][q] + a[1][p] * a[1][q] + a[2][p] * a[2][q]; };
  constexpr int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  const V one = broadcast<V>(1.0F);
  for (int sweep = 0; sweep < detail::kSplatJacobiSweeps; ++sweep) {
    M<W> rotated = broadcast<M<W>>(0);
    for (const auto& pair : kPairs) {
      const int p = pair[0], q = pair[1];
      const V alpha = dot(p, p), beta = dot(q, q), gamma = dot(p, q);
      const M<W> turn = active & (gamma * gamma > tolerance2 * (alpha * beta));
      if (!any(turn)) continue;
      rotated |= turn;
      const V zeta = (beta - alpha) / (2.0F * select(turn, gamma, one));
      const V abs_zeta = vabs(zeta);
      const V sign = select(zeta >= 0.0F, one, -one);
      const V t = sign / select(abs_zeta > large_zeta, 2.0F * abs_zeta, abs_zeta + vsqrt(1.0F + zeta * zeta));
      const V c = 1.0F / vsqrt(1.0F + t * t);
      const V s = select(turn, c * t, zero);
      const V cc = select(turn, c, one);
      for (auto& row : a) {
        const V ap = row[p], aq = row[q];
        row[p] = cc * ap - s * aq;
        row[q] = s * ap + cc * aq;
      }
    }
    if (!any(rotated)) break;
  }

  // σ'² of each axis; one too small for float's log (J singular or nearly) is the scalar's.
  const V d[3] = {dot(0, 0), dot(1, 1), dot(2, 2)};
  scalar |= active & ~(vmin(d[0], vmin(d[1], d[2])) >= 1e-30F);
  // Axes by decreasing σ, the second re-orthogonalised against the first, the third their
  // cross product with det R' = +1.
  const M<W> zero_index = broadcast<M<W>>(0), one_index = broadcast<M<W>>(1), two = broadcast<M<W>>(2);
  const M<W> first_two = d[1] > d[0];
  const M<W> i0 = select(d[2] > select(first_two, d[1], d[0]), two, select(first_two, one_index, zero_index));
  const M<W> next = select(i0 == 2, zero_index, i0 + 1);
  const M<W> last = select(i0 == 0, two, i0 - 1);
  const V inverse_sigma0 = 1.0F / vsqrt(pick(i0, d[0], d[1], d[2]));
  const M<W> even = pick(next, d[0], d[1], d[2]) >= pick(last, d[0], d[1], d[2]);
  const M<W> i1 = select(even, next, last);
  V u[3], c1[3];
  for (int i = 0; i < 3; ++i) {
    u[i] = pick(i0, a[i][0], a[i][1], a[i][2]) * inverse_sigma0;
    c1[i] = pick(i1, a[i][0], a[i][1], a[i][2]);
  }
  const V along = u[0] * c1[0] + u[1] * c1[1] + u[2] * c1[2];
  V w[3];
  for (int i = 0; i < 3; ++i) w[i] = c1[i] - along * u[i];
  const V w_length2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  scalar |= active & ~(w_length2 > 1e-30F);
  const V inverse_w = 1.0F / vsqrt(select(w_length2 > 0.0F, w_length2, one));
  for (V& x : w) x = x * inverse_w;
  const V handedness = select(even, one, -one);
  const V third[3] = {handedness * (u[1] * w[2] - u[2] * w[1]), handedness * (u[2] * w[0] - u[0] * w[2]),
                      handedness * (u[0] * w[1] - u[1] * w[0])};
  V rr[3][3];  // R': column k is axis k
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < 3; ++i) rr[i][k] = select(i0 == k, u[i], select(i1 == k, w[i], third[i]));
  }

  // quaternion_of(R'): Shepperd's four cases as selects.
  const V trace = rr[0][0] + rr[1][1] + rr[2][2];
  const M<W> case_w = (trace >= rr[0][0]) & (trace >= rr[1][1]) & (trace >= rr[2][2]);
  const M<W> case_x = ~case_w & (rr[0][0] >= rr[1][1]) & (rr[0][0] >= rr[2][2]);
  const M<W> case_y = ~case_w & ~case_x & (rr[1][1] >= rr[2][2]);
  const M<W> case_z = ~case_w & ~case_x & ~case_y;
  const V radicand =
      select(case_w, 1.0F + trace,
             select(case_x, 1.0F + rr[0][0] - rr[1][1] - rr[2][2],
                    select(case_y, 1.0F - rr[0][0] + rr[1][1] - rr[2][2], 1.0F - rr[0][0] - rr[1][1] + rr[2][2])));
  const V root = vsqrt(vmax(radicand, broadcast<V>(0.25F)));  // radicand >= 1 to rounding
  const V quarter = 0.5F * root, inverse_s = 0.5F / root;
  const V d21 = rr[2][1] - rr[1][2], d02 = rr[0][2] - rr[2][0], d10 = rr[1][0] - rr[0][1];
  const V s01 = rr[0][1] + rr[1][0], s02 = rr[0][2] + rr[2][0], s12 = rr[1][2] + rr[2][1];
  const V w_out = select(case_w, quarter, select(case_x, d21, select(case_y, d02, d10)) * inverse_s);
  const V x_out = select(case_x, quarter, select(case_w, d21, select(case_y, s01, s02)) * inverse_s);
  const V y_out = select(case_y, quarter, select(case_w, d02, select(case_x, s01, s12)) * inverse_s);
  const V z_out = select(case_z, quarter, select(case_w, d10, select(case_x, s02, s12)) * inverse_s);
  const V norm = select(w_out < 0.0F, -one, one) / vsqrt(w_out * w_out + x_out * x_out + y_out * y_out + z_out * z_out);

  const M<W> out = active & ~scalar;
  const V safe[3] = {select(out, d[0], one), select(out, d[1], one), select(out, d[2], one)};
  const V log_scale[3] = {0.5F * vlog(safe[0]) + log_unit, 0.5F * vlog(safe[1]) + log_unit,
                          0.5F * vlog(safe[2]) + log_unit};
  const V quaternion[4] = {w_out * norm, x_out * norm, y_out * norm, z_out * norm};
  const V kept_scale[3] = {s0, s1, s2}, kept_rot[4] = {qw, qx, qy, qz};
  for (std::size_t k = 0; k < 3; ++k) store(block.log_scale[k], select(out, log_scale[k], kept_scale[k]));
  for (std::size_t k = 0; k < 4; ++k) store(block.rot[k], select(out, quaternion[k], kept_rot[k]));
}

// rotate_splat_sh's arithmetic in float on the lanes `vector` whose R_J is not the identity.
template <std::size_t W>
PD_INLINE void rotate_harmonics(SplatBlockFloat& block, int degree, const M<W>& vector) {
  using V = F<W>;
  using S = ShLanes<V>;
  detail::Mat3Of<S> r;
  M<W> identity = broadcast<M<W>>(-1);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      r[i][k] = S::of(load<V>(block.rotation[static_cast<std::size_t>(3 * i + k)]));
      identity &= r[i][k].v == (i == k ? 1.0F : 0.0F);
    }
  }
  const M<W> turned = vector & ~identity;
  if (!any(turned)) return;
  ShRotationOf<S> d;
  d.degree = degree;
  d.band1 = {r[1][1],           S::of(-r[1][2].v), r[1][0],            //
             S::of(-r[2][1].v), r[2][2],           S::of(-r[2][0].v),  //
             r[0][1],           S::of(-r[0][2].v), r[0][0]};
  if (degree >= 2) {
    const detail::ShFitInverses<S>& inverses = detail::sh_fit_inverses<S>();
    detail::sh_fit_band<S, 5>(r, detail::kShBand2Directions, inverses.band2, d.band2);
    if (degree >= 3) detail::sh_fit_band<S, 7>(r, detail::kShBand3Directions, inverses.band3, d.band3);
  }
  const std::size_t count = 3 * sh_rest_count(degree);
  std::array<S, 45> coefficients;
  for (std::size_t c = 0; c < count; ++c) coefficients[c] = S::of(load<V>(block.f_rest[c]));
  rotate_sh_channels(d, coefficients.data());
  for (std::size_t c = 0; c < count; ++c) {
    store(block.f_rest[c], select(turned, coefficients[c].v, load<V>(block.f_rest[c])));
  }
}

// The vector lanes' rules; returns the lanes the double rules take (bit l for lane l).
template <std::size_t W>
PD_INLINE std::uint64_t deform_lanes(SplatBlockFloat& block, int degree) {
  using V = F<W>;
  const std::size_t count = 3 * sh_rest_count(degree);
  M<W> all_finite = broadcast<M<W>>(-1), identity = broadcast<M<W>>(-1);
  for (std::size_t k = 0; k < 9; ++k) {
    const V jk = load<V>(block.linear[k]);
    all_finite &= finite(jk) & finite(load<V>(block.rotation[k]));
    identity &= jk == (k % 4 == 0 ? 1.0F : 0.0F);
  }
  for (const auto& lanes : block.log_scale) all_finite &= finite(load<V>(lanes));
  for (const auto& lanes : block.rot) all_finite &= finite(load<V>(lanes));
  // Harmonics whose rotation could overflow float's range go to the double rules too.
  for (std::size_t c = 0; c < count; ++c) all_finite &= vabs(load<V>(block.f_rest[c])) <= 1e30F;
  M<W> scalar = ~all_finite;
  // J exactly the identity gives the shape back, bit for bit.
  deform_shapes<W>(block, all_finite & ~identity, scalar);
  if (degree >= 1) rotate_harmonics<W>(block, degree, all_finite & ~scalar);
  return lane_bits(scalar);
}

// --- a block's values between a file's rows and the block's tile (splat_rows_to_tile) ---

// The tiles' transposes take W x W floats at a time: up to 8 (a row's window is rounded up
// to kSplatRowTile floats, and a splat row of 62 floats holds 56, not 64).
constexpr std::size_t kTileWidth = PROBEDEFORM_SPLAT_WIDTH < kSplatRowTile ? PROBEDEFORM_SPLAT_WIDTH : kSplatRowTile;
static_assert(kSplatRowTile % kTileWidth == 0 && kSplatFloatLanes % kTileWidth == 0);

template <std::size_t W>
struct TileRows {
  using Vector __attribute__((vector_size(sizeof(float) * W))) = float;
};

// One level of the transpose: for each pair of rows D apart, the D x D blocks off the
// diagonal swapped (element j of the first row with bit D set takes the second's j - D, and
// so on); every level once, W / 2 down to 1, transposes the W rows.
template <std::size_t W, std::size_t D, std::size_t... J>
PD_INLINE void swap_blocks(typename TileRows<W>::Vector (&r)[W], std::index_sequence<J...> lanes) {
  for (std::size_t i = 0; i < W; ++i) {
    if ((i & D) != 0) continue;
    const typename TileRows<W>::Vector a = r[i], b = r[i + D];
    r[i] = __builtin_shufflevector(a, b, ((J & D) != 0 ? W + J - D : J)...);
    r[i + D] = __builtin_shufflevector(a, b, ((J & D) != 0 ? W + J : J + D)...);
  }
  if constexpr (D > 1) swap_blocks<W, D / 2>(r, lanes);
}

// W x W floats, row i at in + i * in_stride, to out with row i at out + i * out_stride
// holding column i.
PD_INLINE void transpose_tile(const float* in, std::size_t in_stride, float* out, std::size_t out_stride) {
  constexpr std::size_t W = kTileWidth;
  typename TileRows<W>::Vector r[W];
  for (std::size_t i = 0; i < W; ++i) std::memcpy(&r[i], in + i * in_stride, sizeof r[i]);
  if constexpr (W > 1) swap_blocks<W, W / 2>(r, std::make_index_sequence<W>{});
  for (std::size_t i = 0; i < W; ++i) std::memcpy(out + i * out_stride, &r[i], sizeof r[i]);
}

}  // namespace

namespace detail {

std::uint64_t PROBEDEFORM_SPLAT_ISA(SplatBlockFloat& block, int degree) {
  return deform_lanes<PROBEDEFORM_SPLAT_WIDTH>(block, degree);
}

void PD_SPLAT_ENTRY(PROBEDEFORM_SPLAT_ISA, _rows_to_tile)(const float* rows, std::size_t stride, std::size_t lanes,
                                                          std::size_t width, float* tile) {
  const std::size_t whole = lanes / kTileWidth * kTileWidth;
  for (std::size_t l = 0; l < whole; l += kTileWidth) {
    for (std::size_t t = 0; t < width; t += kTileWidth)
      transpose_tile(rows + l * stride + t, stride, tile + t * kSplatFloatLanes + l, kSplatFloatLanes);
  }
  for (std::size_t l = whole; l < lanes; ++l) {
    for (std::size_t t = 0; t < width; ++t) tile[t * kSplatFloatLanes + l] = rows[l * stride + t];
  }
}

void PD_SPLAT_ENTRY(PROBEDEFORM_SPLAT_ISA, _tile_to_rows)(const float* tile, std::size_t lanes, std::size_t width,
                                                          float* rows, std::size_t stride) {
  const std::size_t whole = lanes / kTileWidth * kTileWidth;
  for (std::size_t l = 0; l < whole; l += kTileWidth) {
    for (std::size_t t = 0; t < width; t += kTileWidth)
      transpose_tile(tile + t * kSplatFloatLanes + l, kSplatFloatLanes, rows + l * stride + t, stride);
  }
  for (std::size_t l = whole; l < lanes; ++l) {
    for (std::size_t t = 0; t < width; ++t) rows[l * stride + t] = tile[t * kSplatFloatLanes + l];
  }
}

}  // namespace detail

}  // namespace probedeform
