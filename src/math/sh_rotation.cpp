#include "math/sh_rotation.hpp"

#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include "math/rotation_quaternion.hpp"

namespace probedeform {
namespace {

template <std::size_t N>
std::array<double, N * N> fit_inverse(const std::array<std::array<double, 3>, N>& directions) {
  Eigen::Matrix<double, static_cast<int>(N), static_cast<int>(N), Eigen::RowMajor> basis;
  for (std::size_t k = 0; k < N; ++k) {
    detail::sh_band_basis(static_cast<int>(N / 2), directions[k][0], directions[k][1], directions[k][2],
                          &basis(static_cast<Eigen::Index>(k), 0));
  }
  const Eigen::Matrix<double, static_cast<int>(N), static_cast<int>(N), Eigen::RowMajor> inverse =
      basis.fullPivLu().inverse();
  std::array<double, N * N> result;
  for (std::size_t i = 0; i < N * N; ++i) result[i] = inverse.data()[i];
  return result;
}

template <class S>
void rotate_splat(const Mat3& r, std::span<S> f_rest) {
  if (f_rest.size() % 3 != 0 || !sh_degree_of_rest_count(f_rest.size() / 3)) {
    throw std::invalid_argument("rotate_splat_sh: f_rest of " + std::to_string(f_rest.size()) +
                                " numbers (0, 9, 24 or 45 expected)");
  }
  const int degree = *sh_degree_of_rest_count(f_rest.size() / 3);
  if (degree == 0 || r == Mat3::Identity()) return;
  rotate_sh_channels(sh_rotation(r, degree), f_rest.data());
}

}  // namespace

std::optional<int> sh_degree_of_rest_count(std::size_t per_channel) {
  for (int degree = 0; degree <= 3; ++degree) {
    if (sh_rest_count(degree) == per_channel) return degree;
  }
  return std::nullopt;
}

ShRotation sh_rotation(const Mat3& r, int degree) { return sh_rotation<double>(detail::rows_of(r), degree); }

void rotate_splat_sh(const Mat3& r, std::span<float> f_rest) { rotate_splat(r, f_rest); }
void rotate_splat_sh(const Mat3& r, std::span<double> f_rest) { rotate_splat(r, f_rest); }

namespace detail {

const ShFitInverses<double>& sh_fit_inverses_double() {
  static const ShFitInverses<double> inverses = {fit_inverse<5>(kShBand2Directions),
                                                 fit_inverse<7>(kShBand3Directions)};
  return inverses;
}

}  // namespace detail

}  // namespace probedeform
