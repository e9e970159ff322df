#pragma once
// Rotation of a Gaussian splat's view-dependent colour (math.md "Gaussian splats"): real
// spherical harmonics of degree 1..3 in the basis of the 3DGS reference code's eval_sh
// (utils/sh_utils.py), whose coefficients are what a splat PLY's f_rest stores:
//
//   band 1: -C1 y, C1 z, -C1 x
//   band 2: C2₀ xy, C2₁ yz, C2₂ (2z² - x² - y²), C2₃ xz, C2₄ (x² - y²)
//   band 3: C3₀ y(3x² - y²), C3₁ xyz, C3₂ y(4z² - x² - y²), C3₃ z(2z² - 3x² - 3y²),
//           C3₄ x(4z² - x² - y²), C3₅ z(x² - y²), C3₆ x(x² - 3y²)
//
// (the constants below; an orthonormal basis, so each band's rotation D_l is orthogonal).
// Rotated by R: c'(R d) = c(d) for every unit d, band by band; degree 0 is unchanged.
//
// Method: band l's functions are harmonic polynomials homogeneous of degree l, so
// c'(d_k) = c(Rᵀ d_k) at 2l+1 fixed directions d_k determines band l of c' exactly:
// B_l a' = B_l(Rᵀ) a, with B_l[k][m] = Y_m(d_k), B_l(Rᵀ)[k][m] = Y_m(Rᵀ d_k), so
// D_l = B_l⁻¹ B_l(Rᵀ). The directions were chosen so that B_l is well conditioned (condition
// number 1.6 for band 2, 1.7 for band 3; tests/math/sh_rotation_test.cpp checks it), so D_l is
// exact to a few units of rounding. Band 1 is R itself, its entries permuted and signed.
//
// Templates on the number type T (double for the reference, float for the simd/GPU paths).
#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <stdexcept>

#include "math/so3_closed_form.hpp"  // detail::Mat3Of
#include "math/types.hpp"

namespace probedeform {

// The 3DGS basis constants (sh_utils.py's C1, C2, C3).
inline constexpr double kShC1 = 0.4886025119029199;
inline constexpr std::array<double, 5> kShC2 = {1.0925484305920792, -1.0925484305920792, 0.31539156525252005,
                                                -1.0925484305920792, 0.5462742152960396};
inline constexpr std::array<double, 7> kShC3 = {-0.5900435899266435, 2.890611442640554,   -0.4570457994644658,
                                                0.3731763325901154,  -0.4570457994644658, 1.445305721320277,
                                                -0.5900435899266435};

// Coefficients per channel beyond degree 0: 3, 8, 15 for degree 1, 2, 3 (0 for degree 0).
inline constexpr std::size_t sh_rest_count(int degree) {
  return static_cast<std::size_t>((degree + 1) * (degree + 1) - 1);
}
// The degree whose sh_rest_count is `per_channel` (0..3), or nothing.
std::optional<int> sh_degree_of_rest_count(std::size_t per_channel);

// D_1..D_degree of one rotation, row-major: band l of a channel becomes a'_n = Σ_m D_l[n][m] a_m.
// Bands above `degree` are left uninitialised (zeroing all 83 numbers took as long as
// computing band 1).
template <class T>
struct ShRotationOf {
  int degree = 0;
  std::array<T, 9> band1;
  std::array<T, 25> band2;
  std::array<T, 49> band3;
};
using ShRotation = ShRotationOf<double>;

// The band rotations of R (a rotation matrix), up to `degree` (0..3; any other throws
// std::invalid_argument). R exactly the identity gives identity blocks exactly.
ShRotation sh_rotation(const Mat3& r, int degree = 3);
template <class T>
ShRotationOf<T> sh_rotation(const detail::Mat3Of<T>& r, int degree);

// One channel's coefficients of bands 1..d.degree (sh_rest_count(d.degree) numbers, band 1
// first), rotated in place, computed in T and stored back as S.
template <class T, class S>
void rotate_sh_channel(const ShRotationOf<T>& d, S* coefficients);

// One splat's f_rest as 3DGS stores it: `channels` channels of sh_rest_count(d.degree)
// coefficients each, channel after channel (all of red's, then green's, then blue's).
template <class T, class S>
void rotate_sh_channels(const ShRotationOf<T>& d, S* f_rest, int channels = 3);

// One splat's f_rest (3 channels, 0, 9, 24 or 45 numbers) rotated by R in place, in double.
// R exactly the identity leaves it bit for bit. Throws std::invalid_argument for any other
// size.
void rotate_splat_sh(const Mat3& r, std::span<float> f_rest);
void rotate_splat_sh(const Mat3& r, std::span<double> f_rest);

namespace detail {

// Band l (1..3) of the basis at (x, y, z), which need not be unit (the functions are
// homogeneous of degree l): 2l+1 values into `out`.
template <class T>
inline void sh_band_basis(int band, const T& x, const T& y, const T& z, T* out) {
  if (band == 1) {
    out[0] = T(-kShC1) * y;
    out[1] = T(kShC1) * z;
    out[2] = T(-kShC1) * x;
    return;
  }
  const T xx = x * x, yy = y * y, zz = z * z;
  if (band == 2) {
    out[0] = T(kShC2[0]) * (x * y);
    out[1] = T(kShC2[1]) * (y * z);
    out[2] = T(kShC2[2]) * (T(2) * zz - xx - yy);
    out[3] = T(kShC2[3]) * (x * z);
    out[4] = T(kShC2[4]) * (xx - yy);
    return;
  }
  out[0] = T(kShC3[0]) * y * (T(3) * xx - yy);
  out[1] = T(kShC3[1]) * (x * y) * z;
  out[2] = T(kShC3[2]) * y * (T(4) * zz - xx - yy);
  out[3] = T(kShC3[3]) * z * (T(2) * zz - T(3) * xx - T(3) * yy);
  out[4] = T(kShC3[4]) * x * (T(4) * zz - xx - yy);
  out[5] = T(kShC3[5]) * z * (xx - yy);
  out[6] = T(kShC3[6]) * x * (xx - T(3) * yy);
}

// The fixed directions d_k of bands 2 and 3 (not unit: see sh_band_basis) and B_l⁻¹.
inline constexpr std::array<std::array<double, 3>, 5> kShBand2Directions = {{
    {-0.20, 0.42, 0.88},
    {0.84, 0.27, 0.48},
    {-0.76, -0.16, 0.63},
    {-0.32, 0.25, -0.91},
    {0.91, -0.41, -0.02},
}};
inline constexpr std::array<std::array<double, 3>, 7> kShBand3Directions = {{
    {0.78, 0.46, -0.42},
    {-0.71, -0.58, -0.41},
    {0.28, 0.51, -0.81},
    {-0.23, -0.15, -0.96},
    {-0.44, -0.89, 0.09},
    {-0.14, -0.72, -0.68},
    {-0.40, 0.11, 0.91},
}};

template <class T>
struct ShFitInverses {
  std::array<T, 25> band2;  // B_2⁻¹, row-major
  std::array<T, 49> band3;  // B_3⁻¹
};

// Computed once in double (sh_rotation.cpp), rounded to T.
const ShFitInverses<double>& sh_fit_inverses_double();
template <class T>
const ShFitInverses<T>& sh_fit_inverses() {
  static const ShFitInverses<T> inverses = [] {
    const ShFitInverses<double>& d = sh_fit_inverses_double();
    ShFitInverses<T> t;
    for (std::size_t i = 0; i < t.band2.size(); ++i) t.band2[i] = static_cast<T>(d.band2[i]);
    for (std::size_t i = 0; i < t.band3.size(); ++i) t.band3[i] = static_cast<T>(d.band3[i]);
    return t;
  }();
  return inverses;
}

// D_l = B_l⁻¹ B_l(Rᵀ) for band l = N/2 (N = 2l+1 directions). Always inlined, so that a
// caller compiled for a wider instruction set (math/splat_block.cpp) compiles it for that.
template <class T, std::size_t N>
inline __attribute__((always_inline)) void sh_fit_band(const Mat3Of<T>& r,
                                                       const std::array<std::array<double, 3>, N>& directions,
                                                       const std::array<T, N * N>& inverse,
                                                       std::array<T, N * N>& band) {
  constexpr int l = static_cast<int>(N / 2);
  std::array<T, N * N> rotated_basis;  // [k][m] = Y_m(Rᵀ d_k)
  for (std::size_t k = 0; k < N; ++k) {
    const T dx = T(directions[k][0]), dy = T(directions[k][1]), dz = T(directions[k][2]);
    const T x = r[0][0] * dx + r[1][0] * dy + r[2][0] * dz;
    const T y = r[0][1] * dx + r[1][1] * dy + r[2][1] * dz;
    const T z = r[0][2] * dx + r[1][2] * dy + r[2][2] * dz;
    sh_band_basis(l, x, y, z, &rotated_basis[k * N]);
  }
  for (std::size_t n = 0; n < N; ++n) {
    for (std::size_t m = 0; m < N; ++m) {
      T sum = inverse[n * N] * rotated_basis[m];
      for (std::size_t k = 1; k < N; ++k) sum += inverse[n * N + k] * rotated_basis[k * N + m];
      band[n * N + m] = sum;
    }
  }
}

template <class T, std::size_t N>
inline void set_identity(std::array<T, N * N>& band) {
  band.fill(T(0));
  for (std::size_t i = 0; i < N; ++i) band[i * N + i] = T(1);
}

// a <- D a for one band of N coefficients.
template <class T, class S, std::size_t N>
inline void apply_band(const std::array<T, N * N>& d, S* a) {
  std::array<T, N> in;
  for (std::size_t m = 0; m < N; ++m) in[m] = static_cast<T>(a[m]);
  for (std::size_t n = 0; n < N; ++n) {
    T sum = d[n * N] * in[0];
    for (std::size_t m = 1; m < N; ++m) sum += d[n * N + m] * in[m];
    a[n] = static_cast<S>(sum);
  }
}

}  // namespace detail

template <class T>
ShRotationOf<T> sh_rotation(const detail::Mat3Of<T>& r, int degree) {
  if (degree < 0 || degree > 3) throw std::invalid_argument("sh_rotation: degree outside 0..3");
  ShRotationOf<T> d;
  d.degree = degree;
  bool identity = true;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) identity = identity && r[i][k] == T(i == k ? 1 : 0);
  }
  if (identity) {
    if (degree >= 1) detail::set_identity<T, 3>(d.band1);
    if (degree >= 2) detail::set_identity<T, 5>(d.band2);
    if (degree >= 3) detail::set_identity<T, 7>(d.band3);
    return d;
  }
  if (degree >= 1) {
    // Band 1 is C1 g·d with g = (-a₂, -a₀, a₁); g' = R g.
    d.band1 = {r[1][1],  -r[1][2], r[1][0],   //
               -r[2][1], r[2][2],  -r[2][0],  //
               r[0][1],  -r[0][2], r[0][0]};
  }
  if (degree >= 2) {
    const detail::ShFitInverses<T>& inverses = detail::sh_fit_inverses<T>();
    detail::sh_fit_band<T, 5>(r, detail::kShBand2Directions, inverses.band2, d.band2);
    if (degree >= 3) {
      detail::sh_fit_band<T, 7>(r, detail::kShBand3Directions, inverses.band3, d.band3);
    }
  }
  return d;
}

template <class T, class S>
void rotate_sh_channel(const ShRotationOf<T>& d, S* coefficients) {
  if (d.degree >= 1) detail::apply_band<T, S, 3>(d.band1, coefficients);
  if (d.degree >= 2) detail::apply_band<T, S, 5>(d.band2, coefficients + 3);
  if (d.degree >= 3) detail::apply_band<T, S, 7>(d.band3, coefficients + 8);
}

template <class T, class S>
void rotate_sh_channels(const ShRotationOf<T>& d, S* f_rest, int channels) {
  const std::size_t stride = sh_rest_count(d.degree);
  for (int c = 0; c < channels; ++c) {
    rotate_sh_channel(d, f_rest + static_cast<std::size_t>(c) * stride);
  }
}

}  // namespace probedeform
