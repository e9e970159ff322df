#pragma once
// Comparing deformed points of two paths (the lie kernel and the probe grid against the
// generic reference): point i of an interleaved array, and the relative difference.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "math/types.hpp"

namespace probedeform::testing {

inline Vec3 at(const std::vector<double>& xyz, std::size_t i) { return {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}; }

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
