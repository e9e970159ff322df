// The float backends' local origin (src/deform/float_origin.cpp): from the rig alone.
#include "deform/float_origin.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace probedeform {
namespace {

DeformFrame frame_at(std::initializer_list<Vec3> weight_centres, std::initializer_list<Vec3> blend_centres) {
  DeformFrame frame;
  for (const Vec3& c : weight_centres) frame.weight_probes.push_back({c, 1.0, 1.0});
  for (const Vec3& c : blend_centres) {
    BlendProbe probe;
    probe.parameters.centre = c;
    frame.probes.push_back(probe);
  }
  return frame;
}

// The middle of the box, not the mean: a cluster of probes does not pull it.
TEST(FloatOrigin, CentreOfTheBoxOfEveryCentre) {
  const DeformFrame frame = frame_at({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 0, 0), Vec3(1, 0, 0)}, {Vec3(4, -2, 6)});
  EXPECT_EQ(float_origin(frame), Vec3(2, -1, 3));
}

TEST(FloatOrigin, NoProbesIsTheWorldOrigin) { EXPECT_EQ(float_origin(DeformFrame{}), Vec3::Zero()); }

// A centre that is not finite would make every offset NaN: left out.
TEST(FloatOrigin, ANonFiniteCentreIsLeftOut) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const DeformFrame frame = frame_at({Vec3(nan, 0, 0), Vec3(2, 2, 2)}, {Vec3(0, 0, 0), Vec3(0, INFINITY, 0)});
  EXPECT_EQ(float_origin(frame), Vec3(1, 1, 1));
}

// Both frames of a velocity share one origin: the box over both rigs.
TEST(FloatOrigin, TwoFramesShareOneBox) {
  const DeformFrame before = frame_at({Vec3(0, 0, 0)}, {}), after = frame_at({Vec3(10, 20, -30)}, {});
  EXPECT_EQ(float_origin(before, after), Vec3(5, 10, -15));
  EXPECT_EQ(float_origin(before, after), float_origin(after, before));
}

// Halved before the sum: centres near the largest double do not overflow.
TEST(FloatOrigin, HugeCentresDoNotOverflow) {
  const double big = std::numeric_limits<double>::max();
  EXPECT_EQ(float_origin(frame_at({Vec3(big, big, -big), Vec3(big, big, -big)}, {})), Vec3(big, big, -big));
}

}  // namespace
}  // namespace probedeform
