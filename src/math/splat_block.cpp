#include "math/splat_block.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <span>
#include <stdexcept>
#include <type_traits>

#include "math/sh_rotation.hpp"
#include "math/splat_covariance.hpp"
#include "math/splat_lanes.hpp"

// Compiled with -ffp-contract=off (no a * b + c fused where the instruction set has FMA, so
// every instruction set rounds as the scalar rules do), -fno-math-errno (sqrt vectorises) and
// -Wno-psabi (the vectors below never cross a call: everything is inlined into the three
// entry points): src/CMakeLists.txt.

namespace probedeform {

namespace {

using namespace detail::lanes;  // NOLINT(google-build-using-namespace): the lanes' operators

template <std::size_t W>
using D = Lanes<double, W, kSplatLanes>;
template <std::size_t W>
using I = Lanes<std::int64_t, W, kSplatLanes>;
template <std::size_t W>
using ShD = ShLanes<D<W>>;

template <std::size_t W>
PD_INLINE D<W> vsqrt(const D<W>& x) {
  return sqrt_lanes(x);
}
template <std::size_t W>
PD_INLINE D<W> vabs(const D<W>& x) {
  return abs_lanes(x);
}
// exp and log stay the library's own calls, the results the scalar rules get.
template <std::size_t W>
PD_INLINE D<W> vexp(const D<W>& x) {
  return map(x, [](double v) { return std::exp(v); });
}
template <std::size_t W>
PD_INLINE D<W> vlog(const D<W>& x) {
  return map(x, [](double v) { return std::log(v); });
}

template <std::size_t W>
PD_INLINE I<W> finite(const D<W>& x) {
  return vabs(x) <= std::numeric_limits<double>::max();
}

// deform_splat_shape's arithmetic on the lanes `vector` (J not the identity, every input
// finite); lanes whose factor or axes would take its rare branches join `scalar`.
template <std::size_t W>
PD_INLINE void deform_shapes(SplatBlock& block, const I<W>& vector, I<W>& scalar) {
  using V = D<W>;
  V j[3][3];
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) j[i][k] = load<D<W>>(block.linear[static_cast<std::size_t>(3 * i + k)]);
  }
  const V s0 = load<D<W>>(block.log_scale[0]), s1 = load<D<W>>(block.log_scale[1]), s2 = load<D<W>>(block.log_scale[2]);
  const V qw = load<D<W>>(block.rot[0]), qx = load<D<W>>(block.rot[1]), qy = load<D<W>>(block.rot[2]),
          qz = load<D<W>>(block.rot[3]);

  // σ relative to the largest (std::max's order: a < b ? b : a).
  const V m12 = select(s1 < s2, s2, s1);
  const V unit = select(s0 < m12, m12, s0);
  // rotation_of(q).
  const V n2 = qw * qw + qx * qx + qy * qy + qz * qz;
  const V sq = select(n2 > 0.0, 2.0 / n2, broadcast<D<W>>(0.0));
  const V xx = sq * qx * qx, yy = sq * qy * qy, zz = sq * qz * qz;
  const V xy = sq * qx * qy, xz = sq * qx * qz, yz = sq * qy * qz;
  const V wx = sq * qw * qx, wy = sq * qw * qy, wz = sq * qw * qz;
  const V r[3][3] = {
      {1.0 - (yy + zz), xy - wz, xz + wy}, {xy + wz, 1.0 - (xx + zz), yz - wx}, {xz - wy, yz + wx, 1.0 - (xx + yy)}};
  const V sigma_in[3] = {vexp(s0 - unit), vexp(s1 - unit), vexp(s2 - unit)};
  V a[3][3];  // J R diag(σ)
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) a[i][k] = (j[i][0] * r[0][k] + j[i][1] * r[1][k] + j[i][2] * r[2][k]) * sigma_in[k];
  }

  // splat_shape_from_factor: A scaled by 2^-e, e = frexp's exponent of its largest entry. A
  // lane whose 2^-e is not a normal double (or whose A is 0 or not finite) is the scalar's.
  V largest = broadcast<D<W>>(0.0);
  for (auto& row : a) {
    for (V& entry : row) {
      const V magnitude = vabs(entry);
      largest = select(largest < magnitude, magnitude, largest);
    }
  }
  I<W> bits;
  std::memcpy(&bits, &largest, sizeof bits);
  const I<W> field = (bits >> 52) & 0x7ff;  // largest = m 2^(field - 1022), m in [0.5, 1)
  scalar |= vector & ~((largest > 0.0) & (field >= 1) & (field <= 2044));
  const I<W> active = vector & ~scalar;
  const I<W> exponent = field - 1022;
  const I<W> inverse_bits = (1023 - exponent) << 52;  // 2^-exponent
  V inverse;
  std::memcpy(&inverse, &inverse_bits, sizeof inverse);
  inverse = select(active, inverse, broadcast<D<W>>(1.0));
  for (auto& row : a) {
    for (V& entry : row) entry *= inverse;
  }
  const V log_unit = unit + each<D<W>>([&](std::size_t k) {
                              return __builtin_convertvector(exponent.part[k], typename V::Native);
                            }) * std::numbers::ln2;

  // The one-sided Jacobi sweeps, each lane rotating until its columns are orthogonal.
  constexpr double eps = std::numeric_limits<double>::epsilon();
  constexpr double tolerance2 = detail::kSplatJacobiTolerance * detail::kSplatJacobiTolerance * eps * eps;
  const double large_zeta = 1.0 / std::sqrt(eps);
  const auto dot = [&](int p, int q) { return a[0][p] * a[0][q] + a[1][p] * a[1][q] + a[2][p] * a[2][q]; };
  constexpr int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  const V one = broadcast<D<W>>(1.0);
  for (int sweep = 0; sweep < detail::kSplatJacobiSweeps; ++sweep) {
    I<W> rotated = broadcast<I<W>>(0);
    for (const auto& pair : kPairs) {
      const int p = pair[0], q = pair[1];
      const V alpha = dot(p, p), beta = dot(q, q), gamma = dot(p, q);
      const I<W> turn = active & (gamma * gamma > tolerance2 * (alpha * beta));
      rotated |= turn;
      const V zeta = (beta - alpha) / (2.0 * gamma);
      const V abs_zeta = vabs(zeta);
      const V sign = select(zeta >= 0.0, one, -one);
      const V t = select(abs_zeta > large_zeta, sign / (2.0 * abs_zeta), sign / (abs_zeta + vsqrt(1.0 + zeta * zeta)));
      const V c = 1.0 / vsqrt(1.0 + t * t);
      const V s = c * t;
      for (auto& row : a) {
        const V ap = row[p], aq = row[q];
        row[p] = select(turn, c * ap - s * aq, ap);
        row[q] = select(turn, s * ap + c * aq, aq);
      }
    }
    if (!any(rotated)) break;
  }

  const V sigma[3] = {vsqrt(dot(0, 0)), vsqrt(dot(1, 1)), vsqrt(dot(2, 2))};
  // Axes by decreasing σ (the scalar's comparisons), the second re-orthogonalised against
  // the first, the third their cross product with det R' = +1.
  const I<W> zero = broadcast<I<W>>(0), one_index = broadcast<I<W>>(1), two = broadcast<I<W>>(2);
  const I<W> first_two = sigma[1] > sigma[0];
  const I<W> i0 = select(sigma[2] > select(first_two, sigma[1], sigma[0]), two, select(first_two, one_index, zero));
  const I<W> next = select(i0 == 2, zero, i0 + 1);
  const I<W> last = select(i0 == 0, two, i0 - 1);
  const V sigma0 = pick(i0, sigma[0], sigma[1], sigma[2]);
  const I<W> even = pick(next, sigma[0], sigma[1], sigma[2]) >= pick(last, sigma[0], sigma[1], sigma[2]);
  const I<W> i1 = select(even, next, last);  // the third axis is the one neither i0 nor i1 names
  V u[3], c1[3];
  for (int i = 0; i < 3; ++i) {
    u[i] = pick(i0, a[i][0], a[i][1], a[i][2]) / sigma0;
    c1[i] = pick(i1, a[i][0], a[i][1], a[i][2]);
  }
  const V along = u[0] * c1[0] + u[1] * c1[1] + u[2] * c1[2];
  V w[3];
  for (int i = 0; i < 3; ++i) w[i] = c1[i] - along * u[i];
  const V w_length = vsqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  scalar |= active & ~((sigma0 > 0.0) & (w_length > 0.0));
  for (V& x : w) x = x / w_length;
  const V handedness = select(even, one, -one);
  const V third[3] = {handedness * (u[1] * w[2] - u[2] * w[1]), handedness * (u[2] * w[0] - u[0] * w[2]),
                      handedness * (u[0] * w[1] - u[1] * w[0])};
  V rr[3][3];  // R': column k is axis k
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < 3; ++i) rr[i][k] = select(i0 == k, u[i], select(i1 == k, w[i], third[i]));
  }

  // quaternion_of(R'): Shepperd's four cases as selects, each numerator divided once.
  const V trace = rr[0][0] + rr[1][1] + rr[2][2];
  const I<W> case_w = (trace >= rr[0][0]) & (trace >= rr[1][1]) & (trace >= rr[2][2]);
  const I<W> case_x = ~case_w & (rr[0][0] >= rr[1][1]) & (rr[0][0] >= rr[2][2]);
  const I<W> case_y = ~case_w & ~case_x & (rr[1][1] >= rr[2][2]);
  const I<W> case_z = ~case_w & ~case_x & ~case_y;
  const V radicand =
      select(case_w, 1.0 + trace,
             select(case_x, 1.0 + rr[0][0] - rr[1][1] - rr[2][2],
                    select(case_y, 1.0 - rr[0][0] + rr[1][1] - rr[2][2], 1.0 - rr[0][0] - rr[1][1] + rr[2][2])));
  const V s = 2.0 * vsqrt(radicand);
  const V quarter = 0.25 * s;
  const V d21 = rr[2][1] - rr[1][2], d02 = rr[0][2] - rr[2][0], d10 = rr[1][0] - rr[0][1];
  const V s01 = rr[0][1] + rr[1][0], s02 = rr[0][2] + rr[2][0], s12 = rr[1][2] + rr[2][1];
  const V w_out = select(case_w, quarter, select(case_x, d21, select(case_y, d02, d10)) / s);
  const V x_out = select(case_x, quarter, select(case_w, d21, select(case_y, s01, s02)) / s);
  const V y_out = select(case_y, quarter, select(case_w, d02, select(case_x, s01, s12)) / s);
  const V z_out = select(case_z, quarter, select(case_w, d10, select(case_x, s02, s12)) / s);
  const V norm = select(w_out < 0.0, -one, one) / vsqrt(w_out * w_out + x_out * x_out + y_out * y_out + z_out * z_out);

  const I<W> out = active & ~scalar;
  const V log_scale[3] = {vlog(sigma[0]) + log_unit, vlog(sigma[1]) + log_unit, vlog(sigma[2]) + log_unit};
  const V quaternion[4] = {w_out * norm, x_out * norm, y_out * norm, z_out * norm};
  const V kept_scale[3] = {s0, s1, s2}, kept_rot[4] = {qw, qx, qy, qz};
  for (std::size_t k = 0; k < 3; ++k) store(block.log_scale[k], select(out, log_scale[k], kept_scale[k]));
  for (std::size_t k = 0; k < 4; ++k) store(block.rot[k], select(out, quaternion[k], kept_rot[k]));
}

// rotate_splat_sh's arithmetic on the lanes `vector` whose R_J is not the identity.
template <std::size_t W>
PD_INLINE void rotate_harmonics(SplatBlock& block, int degree, const I<W>& vector) {
  using S = ShD<W>;
  detail::Mat3Of<S> r;
  I<W> identity = broadcast<I<W>>(-1);
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      r[i][k] = S::of(load<D<W>>(block.rotation[static_cast<std::size_t>(3 * i + k)]));
      identity &= r[i][k].v == (i == k ? 1.0 : 0.0);
    }
  }
  const I<W> turned = vector & ~identity;
  if (!any(turned)) return;
  // sh_rotation's bands.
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
  for (std::size_t c = 0; c < count; ++c) coefficients[c] = S::of(load<D<W>>(block.f_rest[c]));
  rotate_sh_channels(d, coefficients.data());
  for (std::size_t c = 0; c < count; ++c) {
    store(block.f_rest[c], select(turned, coefficients[c].v, load<D<W>>(block.f_rest[c])));
  }
}

// The vector lanes' rules; returns the lanes the scalar rules take (bit l for lane l).
template <std::size_t W>
PD_INLINE std::uint64_t deform_lanes(SplatBlock& block, int degree) {
  const std::size_t count = 3 * sh_rest_count(degree);
  I<W> all_finite = broadcast<I<W>>(-1), identity = broadcast<I<W>>(-1);
  for (std::size_t k = 0; k < 9; ++k) {
    const D<W> jk = load<D<W>>(block.linear[k]);
    all_finite &= finite(jk) & finite(load<D<W>>(block.rotation[k]));
    identity &= jk == (k % 4 == 0 ? 1.0 : 0.0);
  }
  for (const auto& lanes : block.log_scale) all_finite &= finite(load<D<W>>(lanes));
  for (const auto& lanes : block.rot) all_finite &= finite(load<D<W>>(lanes));
  for (std::size_t c = 0; c < count; ++c) all_finite &= finite(load<D<W>>(block.f_rest[c]));
  I<W> scalar = ~all_finite;
  // J exactly the identity gives the shape back, bit for bit.
  deform_shapes<W>(block, all_finite & ~identity, scalar);
  if (degree >= 1) rotate_harmonics<W>(block, degree, all_finite & ~scalar);
  return lane_bits(scalar);
}

using LanesKernel = std::uint64_t (*)(SplatBlock&, int);

// One entry point per instruction set, everything inlined into it.
__attribute__((flatten)) std::uint64_t deform_lanes_baseline(SplatBlock& block, int degree) {
  return deform_lanes<2>(block, degree);
}

#if defined(__x86_64__)
__attribute__((target("avx2"), flatten)) std::uint64_t deform_lanes_avx2(SplatBlock& block, int degree) {
  return deform_lanes<4>(block, degree);
}

__attribute__((target("avx512f"), flatten)) std::uint64_t deform_lanes_avx512(SplatBlock& block, int degree) {
  return deform_lanes<8>(block, degree);
}
#endif

LanesKernel lanes_kernel(detail::SplatIsa isa) {
#if defined(__x86_64__)
  if (isa == detail::SplatIsa::Avx512) return deform_lanes_avx512;
  if (isa == detail::SplatIsa::Avx2) return deform_lanes_avx2;
#endif
  static_cast<void>(isa);
  return deform_lanes_baseline;
}

}  // namespace

namespace detail {

template <class T, std::size_t N>
void deform_lane_by_double_rules(SplatBlockOf<T, N>& block, int degree, std::size_t l) {
  Mat3 j, r;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      j(i, k) = block.linear[static_cast<std::size_t>(3 * i + k)][l];
      r(i, k) = block.rotation[static_cast<std::size_t>(3 * i + k)][l];
    }
  }
  const SplatShape shape =
      deform_splat_shape(j, SplatShape{Vec3(block.log_scale[0][l], block.log_scale[1][l], block.log_scale[2][l]),
                                       Vec4(block.rot[0][l], block.rot[1][l], block.rot[2][l], block.rot[3][l])});
  for (std::size_t k = 0; k < 3; ++k)
    block.log_scale[k][l] = static_cast<T>(shape.log_scale(static_cast<Eigen::Index>(k)));
  for (std::size_t k = 0; k < 4; ++k) block.rot[k][l] = static_cast<T>(shape.rotation(static_cast<Eigen::Index>(k)));
  // f_rest in T: rotate_splat_sh computes in double and rounds to T once.
  const std::size_t count = 3 * sh_rest_count(degree);
  std::array<T, 45> f_rest;
  for (std::size_t c = 0; c < count; ++c) f_rest[c] = block.f_rest[c][l];
  rotate_splat_sh(r, std::span(f_rest.data(), count));
  for (std::size_t c = 0; c < count; ++c) block.f_rest[c][l] = f_rest[c];
}

template void deform_lane_by_double_rules(SplatBlock&, int, std::size_t);
template void deform_lane_by_double_rules(SplatBlockFloat&, int, std::size_t);

bool splat_isa_supported(SplatIsa isa) {
#if defined(__x86_64__)
  __builtin_cpu_init();
  if (isa == SplatIsa::Avx512) return __builtin_cpu_supports("avx512f");
  if (isa == SplatIsa::Avx2) return __builtin_cpu_supports("avx2");
#endif
  return isa == SplatIsa::Baseline;
}

SplatIsa widest_splat_isa() {
  for (const SplatIsa isa : {SplatIsa::Avx512, SplatIsa::Avx2}) {
    if (splat_isa_supported(isa)) return isa;
  }
  return SplatIsa::Baseline;
}

void deform_splat_block(SplatBlock& block, int degree, SplatIsa isa) {
  if (degree < 0 || degree > 3) throw std::invalid_argument("deform_splat_block: degree outside 0..3");
  if (!splat_isa_supported(isa)) throw std::invalid_argument("deform_splat_block: instruction set not supported");
  const std::uint64_t scalar = lanes_kernel(isa)(block, degree);
  for (std::size_t l = 0; l < kSplatLanes; ++l) {
    if (scalar & (std::uint64_t{1} << l)) deform_lane_by_double_rules(block, degree, l);
  }
}

}  // namespace detail

void deform_splat_block(SplatBlock& block, int degree) {
  static const detail::SplatIsa isa = detail::widest_splat_isa();
  detail::deform_splat_block(block, degree, isa);
}

}  // namespace probedeform
