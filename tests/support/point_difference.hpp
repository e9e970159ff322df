#pragma once
// Comparing deformed points of two paths (a backend, the lie kernel or the probe grid
// against the generic reference): point i of an interleaved array, the relative difference,
// and the scales deviations are measured against.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>

#include "math/types.hpp"

namespace probedeform::testing {

inline Vec3 at(std::span<const double> xyz, std::size_t i) { return {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}; }

// The diagonal of the points' axis-aligned bounding box (0 for no points).
inline double bounding_box_diagonal(std::span<const double> xyz) {
  if (xyz.empty()) return 0.0;
  Vec3 lo = at(xyz, 0), hi = lo;
  for (std::size_t i = 1; 3 * i < xyz.size(); ++i) {
    lo = lo.cwiseMin(at(xyz, i));
    hi = hi.cwiseMax(at(xyz, i));
  }
  return (hi - lo).norm();
}

// The length of the longest of the vectors.
inline double longest(std::span<const double> xyz) {
  double length = 0.0;
  for (std::size_t i = 0; 3 * i < xyz.size(); ++i) length = std::max(length, at(xyz, i).norm());
  return length;
}

// |a - b| / max(1, |b|); 0 where both are the same non-finite value (weights of 1/d^p
// unnormalised can overflow exp(Ȳ), and then both paths must give the same inf or NaN).
inline double relative_difference(const Vec3& actual, const Vec3& expected) {
  double worst = 0.0;
  for (int k = 0; k < 3; ++k) {
    if (actual[k] == expected[k] || (std::isnan(actual[k]) && std::isnan(expected[k]))) continue;
    const double difference = std::abs(actual[k] - expected[k]) / std::max(1.0, expected.norm());
    if (std::isnan(difference)) return difference;  // NaN on one side only
    worst = std::max(worst, difference);
  }
  return worst;
}

}  // namespace probedeform::testing
