// The bench's limits (src/cli/bench/limits.cpp): the one-matrix floor computes A x + t, and
// both timings report rates that agree with their seconds.
#include <vector>

#include <gtest/gtest.h>

#include "cli/bench/limits.hpp"

namespace probedeform {
namespace {

// A quarter turn about z then a shift: (1, 2, 3) -> (-2, 1, 3) + (10, 20, 30).
TEST(AffineTransformPoints, QuarterTurnAndShift) {
  Mat3 linear;
  linear << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Mat4 affine = make_affine(linear, Vec3(10, 20, 30));
  const std::vector<double> rest = {1, 2, 3, 0, 0, 0};
  std::vector<double> out(6);
  affine_transform_points(affine, rest, out);
  EXPECT_EQ(out, (std::vector<double>{8, 21, 33, 10, 20, 30}));
}

// Points per second is points over seconds; bytes per point: 48 for the floor's doubles, 24
// for the float3 copy.
TEST(BenchLimits, RatesMatchTheirSeconds) {
  std::vector<double> rest(3 * 1000, 0.5), out(rest.size());
  const LimitTiming floor = time_affine_floor(rest, out, 2);
  EXPECT_EQ(floor.points, 1000u);
  EXPECT_GT(floor.seconds, 0.0);
  EXPECT_DOUBLE_EQ(floor.points_per_second, 1000.0 / floor.seconds);
  EXPECT_DOUBLE_EQ(floor.bytes_per_second, 48.0 * floor.points_per_second);
  const LimitTiming copy = time_float3_copy(4096, 2);
  EXPECT_EQ(copy.points, 4096u);
  EXPECT_DOUBLE_EQ(copy.bytes_per_second, 24.0 * copy.points_per_second);
}

}  // namespace
}  // namespace probedeform
