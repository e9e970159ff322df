// bounds_of measures the finite points only: a NaN first once made the whole box NaN, and
// an infinity made the diagonal infinite (every relative difference then read 0).
#include "pipeline/bounds.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace probedeform {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(Bounds, IgnoresPointsThatAreNotFinite) {
  const std::vector<double> xyz{kNan, 0, 0, 1, 2, 3, 0, kInf, 0, -1, 0, 5, 0, 0, -kInf};
  const Bounds b = bounds_of(xyz);
  EXPECT_EQ(b.min, Vec3(-1, 0, 3));
  EXPECT_EQ(b.max, Vec3(1, 2, 5));
  EXPECT_DOUBLE_EQ(b.diagonal(), std::sqrt(12.0));
}

// A finite 1e308 point is computed in double apart from the rest (beyond 2^60): kept in the
// box, it would make --check's deviation relative to 1e308, so that nothing could fail.
TEST(Bounds, IgnoresPointsBeyondTheFloatRange) {
  // (0, 2^59, 0) is within the range and counts; 1e308 and -2^60 do not.
  const std::vector<double> xyz{1e308, 0, 0, 1, 2, 3, 0, -0x1p60, 0, -1, 0, 5, 0, 0x1p59, 0};
  const Bounds b = bounds_of(xyz);
  EXPECT_EQ(b.min, Vec3(-1, 0, 0));
  EXPECT_EQ(b.max, Vec3(1, 0x1p59, 5));
}

TEST(Bounds, NoFinitePointIsTheZeroBox) {
  EXPECT_EQ(bounds_of(std::vector<double>{kNan, kNan, kNan}).diagonal(), 0.0);
  EXPECT_EQ(bounds_of(std::vector<double>{}).diagonal(), 0.0);
  const Bounds single = bounds_of(std::vector<double>{4, 5, 6});
  EXPECT_EQ(single.min, Vec3(4, 5, 6));
  EXPECT_EQ(single.max, Vec3(4, 5, 6));
}

}  // namespace
}  // namespace probedeform
