// PointBuffers::float_maps on the simd backend (simd/simd_deformer.cpp): J and R_J as float
// columns, straight from the lie kernel on its brute-force path, through double maps on the
// grid path and in the modes it hands to the reference. Every value must be the double map
// of the same call rounded to float, bit for bit, and the positions the same bits as a call
// without them: points left unchanged (NaN, NaN mask), far ones (the reference's maps) and
// the ordinary ones alike.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "simd/simd_deformer.hpp"
#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using testing::RandomGeometry;

DeformFrame random_frame(RandomGeometry& random, BlendMode mode, int probes, double spacing) {
  DeformFrame frame;
  frame.blend = mode;
  for (int i = 0; i < probes; ++i) {
    Mat4 rest = random.frame(1.5);
    rest.topRightCorner<3, 1>() += Vec3(spacing * (i % 10), spacing * (i / 10 % 10), spacing * (i / 100));
    const ProbeParameters p = parametrise(rest, random.pose_of(rest, 2.0));
    frame.probes.push_back(prepare_blend_probe(mode, p, "p"));
    frame.weight_probes.push_back({p.centre, random.uniform(0.8, 2.0), random.uniform(0.5, 1.5)});
  }
  return frame;
}

std::uint32_t bits(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

// The float columns of a call against its double maps; positions against a call with
// neither (whose bits must not change either).
void expect_float_maps_are_the_doubles_rounded(const simd::SimdDeformer& simd, const DeformFrame& frame,
                                               const std::string& what) {
  SCOPED_TRACE(what);
  RandomGeometry random(7);
  constexpr std::size_t n = 1003;  // not a whole number of blocks or chunks
  std::vector<double> rest(3 * n), mask(n, 1.0);
  for (double& x : rest) x = random.uniform(-2.0, 12.0);
  rest[3 * 5] = std::numeric_limits<double>::quiet_NaN();  // left unchanged
  rest[3 * 40 + 1] = 3e19;                                 // far: the reference's maps
  mask[77] = std::numeric_limits<double>::quiet_NaN();     // left unchanged
  mask[78] = 0.25;
  std::vector<double> plain(3 * n), doubled(3 * n), floated(3 * n), linear(9 * n), rotations(9 * n);
  std::vector<float> columns(18 * n, -7.0F);
  (void)simd.deform_points(frame, {rest, plain, mask, {}, {}});
  (void)simd.deform_points(frame, {rest, doubled, mask, {}, {}, linear, rotations});
  (void)simd.deform_points(frame, {rest, floated, mask, {}, {}, {}, {}, columns});
  EXPECT_EQ(std::memcmp(plain.data(), floated.data(), plain.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(doubled.data(), floated.data(), plain.size() * sizeof(double)), 0);
  std::size_t turned = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < 9; ++k) {
      ASSERT_EQ(bits(columns[k * n + i]), bits(static_cast<float>(linear[9 * i + k]))) << "J point " << i << " " << k;
      ASSERT_EQ(bits(columns[(9 + k) * n + i]), bits(static_cast<float>(rotations[9 * i + k])))
          << "R_J point " << i << " " << k;
    }
    turned += columns[1 * n + i] != 0.0F ? 1 : 0;
  }
  EXPECT_GT(turned, n / 4);              // the maps are not the identity
  for (std::size_t k = 0; k < 9; ++k) {  // the points left unchanged take the identity
    EXPECT_EQ(columns[k * n + 5], k % 4 == 0 ? 1.0F : 0.0F);
    EXPECT_EQ(columns[k * n + 77], k % 4 == 0 ? 1.0F : 0.0F);
  }
}

TEST(SimdFloatMaps, AreTheDoubleMapsRoundedOnEveryPath) {
  for (const simd::Isa isa : simd::detail::supported_isas()) {
    const std::string name(simd::isa_name(isa));
    RandomGeometry random(3);
    const DeformFrame lie = random_frame(random, BlendMode::Lie, 8, 1.0);
    expect_float_maps_are_the_doubles_rounded(simd::SimdDeformer(isa, detail::ProbeSearch::BruteForce), lie,
                                              name + " lie, brute force");
    DeformFrame lattice = random_frame(random, BlendMode::Lie, 200, 1.2);
    lattice.weights.rotation = lattice.weights.stretch =
        lattice.weights.translation = {Falloff::Cutoff, 2.0, Normalisation::Linear, {}};
    expect_float_maps_are_the_doubles_rounded(simd::SimdDeformer(isa, detail::ProbeSearch::Grid), lattice,
                                              name + " lie, grid");
    const DeformFrame se3 = random_frame(random, BlendMode::Se3, 8, 1.0);
    expect_float_maps_are_the_doubles_rounded(simd::SimdDeformer(isa), se3, name + " se3, the reference");
  }
}

}  // namespace
}  // namespace probedeform
