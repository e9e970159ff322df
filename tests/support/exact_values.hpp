#pragma once
// Values that a deformation which leaves a point alone must give back bit for bit (math.md
// "Attributes carried by a point"): doubles that no float holds, -0.0 beside +0.0, normals
// of unit length up to rounding, of other lengths and zero; and a comparison of two arrays
// bit by bit (operator== takes -0.0 for +0.0).
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "support/random_rig.hpp"

namespace probedeform::testing {

// n points in [-scale, scale]³; every 7th point has an x of -0.0, every 11th a y of +0.0 and
// a z of -0.0.
inline std::vector<double> exact_test_points(RandomGeometry& random, std::size_t n, double scale) {
  std::vector<double> xyz(3 * n);
  for (double& v : xyz) v = random.uniform(-scale, scale);
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 7 == 3) xyz[3 * i] = -0.0;
    if (i % 11 == 5) {
      xyz[3 * i + 1] = 0.0;
      xyz[3 * i + 2] = -0.0;
    }
  }
  return xyz;
}

// n vectors of lengths in [0.1, 5], some with -0.0 and +0.0 components, every 13th zero
// as (-0, +0, -0).
inline std::vector<double> exact_test_vectors(RandomGeometry& random, std::size_t n) {
  std::vector<double> xyz(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 v = random.uniform(0.1, 5.0) * random.unit_vector();
    for (int k = 0; k < 3; ++k) xyz[3 * i + static_cast<std::size_t>(k)] = v[k];
    if (i % 5 == 1) xyz[3 * i + 2] = -0.0;
    if (i % 5 == 2) xyz[3 * i] = 0.0;
    if (i % 13 == 6) {
      xyz[3 * i] = -0.0;
      xyz[3 * i + 1] = 0.0;
      xyz[3 * i + 2] = -0.0;
    }
  }
  return xyz;
}

// n normals, by i % 6: unit up to rounding (as a file's normals are); unit with a -0.0
// component; of length in [0.01, 20]; zero as (-0, +0, -0); zero as (+0, +0, +0); unit.
inline std::vector<double> exact_test_normals(RandomGeometry& random, std::size_t n) {
  std::vector<double> xyz(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 v = random.unit_vector();
    switch (i % 6) {
      case 1:
        v = Vec3(-0.0, v.y(), v.z()).normalized();
        break;
      case 2:
        v *= random.uniform(0.01, 20.0);
        break;
      case 3:
        v = Vec3(-0.0, 0.0, -0.0);
        break;
      case 4:
        v = Vec3::Zero();
        break;
      default:
        break;
    }
    for (int k = 0; k < 3; ++k) xyz[3 * i + static_cast<std::size_t>(k)] = v[k];
  }
  return xyz;
}

// The first index at which the two arrays' bits differ (their common length where only the
// lengths differ), or none.
inline std::optional<std::size_t> first_bit_difference(std::span<const double> actual,
                                                       std::span<const double> expected) {
  for (std::size_t i = 0; i < std::min(actual.size(), expected.size()); ++i) {
    if (std::bit_cast<std::uint64_t>(actual[i]) != std::bit_cast<std::uint64_t>(expected[i])) return i;
  }
  if (actual.size() != expected.size()) return std::min(actual.size(), expected.size());
  return std::nullopt;
}

}  // namespace probedeform::testing
