#include "math/blend.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "math/so3.hpp"
#include "support/random_rig.hpp"
#include "util/error.hpp"

namespace probedeform {
namespace {

using testing::RandomGeometry;
using testing::relative_error;
constexpr double kPi = std::numbers::pi;

struct RandomRig {
  std::vector<Mat4> rests, poses;
  std::vector<BlendProbe> probes;
};

RandomRig random_rig(RandomGeometry& random, BlendMode mode, int count) {
  RandomRig rig;
  for (int i = 0; i < count; ++i) {
    rig.rests.push_back(random.frame());
    rig.poses.push_back(random.pose_of(rig.rests.back()));
    const ProbeParameters p = parametrise(rig.rests.back(), rig.poses.back());
    rig.probes.push_back(prepare_blend_probe(mode, p, "p" + std::to_string(i)));
  }
  return rig;
}

// Random weights summing to `total` (the identity takes the rest).
std::vector<double> random_weights(RandomGeometry& random, std::size_t count, double total = 1.0) {
  std::vector<double> w(count);
  double sum = 0.0;
  for (double& v : w) sum += v = random.uniform(0.0, 1.0);
  for (double& v : w) v *= total / sum;
  return w;
}

Affine blend_with(BlendMode mode, const std::vector<BlendProbe>& probes, const std::vector<double>& w) {
  return blend(mode, probes, {w, w, w});
}

class EveryMode : public ::testing::TestWithParam<BlendMode> {};

// w = e_k must give probe k's own transform A_k = M_k M0_k^-1, in every mode.
TEST_P(EveryMode, ReproducesEachProbeAtUnitWeight) {
  RandomGeometry random(100 + static_cast<unsigned>(GetParam()));
  for (int trial = 0; trial < 20; ++trial) {
    const RandomRig rig = random_rig(random, GetParam(), 4);
    for (std::size_t k = 0; k < rig.probes.size(); ++k) {
      std::vector<double> w(rig.probes.size(), 0.0);
      w[k] = 1.0;
      const Mat4 expected = probe_transform(rig.rests[k], rig.poses[k]);
      EXPECT_LT(relative_error(blend_with(GetParam(), rig.probes, w).matrix(), expected), 1e-12)
          << blend_mode_name(GetParam()) << " probe " << k;
    }
  }
}

TEST_P(EveryMode, IsIdentityAtZeroWeight) {
  RandomGeometry random(200 + static_cast<unsigned>(GetParam()));
  const RandomRig rig = random_rig(random, GetParam(), 5);
  const std::vector<double> w(rig.probes.size(), 0.0);
  const Affine a = blend_with(GetParam(), rig.probes, w);
  EXPECT_LT((a.linear - Mat3::Identity()).norm(), 1e-14);
  EXPECT_LT(a.offset.norm(), 1e-14);
}

// A rigid motion G of the whole scene (both frames of every probe, and the point)
// commutes with the blend: deform(G x) = G deform(x). Weights are functions of distances,
// which G keeps, so the same weights serve both scenes. lie-origin decomposes about the
// world origin, so it must NOT commute: that is the difference the spec describes.
TEST_P(EveryMode, CommutesWithRigidMotionsOfTheScene) {
  RandomGeometry random(300 + static_cast<unsigned>(GetParam()));
  double largest_deviation = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const RandomRig rig = random_rig(random, GetParam(), 4);
    const Mat4 g = random.rigid_motion();
    std::vector<BlendProbe> moved;
    for (std::size_t i = 0; i < rig.probes.size(); ++i) {
      const ProbeParameters p = parametrise(g * rig.rests[i], g * rig.poses[i]);
      moved.push_back(prepare_blend_probe(GetParam(), p, "moved"));
    }
    const std::vector<double> w = random_weights(random, rig.probes.size(), random.uniform(0.2, 1.0));
    const Vec3 x = random.vector(2.0);
    const Vec3 deformed = blend_with(GetParam(), rig.probes, w).apply(x);
    const Vec3 moved_deformed = blend_with(GetParam(), moved, w).apply(linear_part(g) * x + translation_part(g));
    const Vec3 expected = linear_part(g) * deformed + translation_part(g);
    largest_deviation = std::max(largest_deviation, (moved_deformed - expected).norm());
  }
  if (GetParam() == BlendMode::LieOrigin) {
    EXPECT_GT(largest_deviation, 1e-3);
  } else {
    EXPECT_LT(largest_deviation, 1e-10) << blend_mode_name(GetParam());
  }
}

// Continuity in the weights: a weight change of 1e-7 moves the result by O(1e-7).
TEST_P(EveryMode, IsContinuousInTheWeights) {
  RandomGeometry random(400 + static_cast<unsigned>(GetParam()));
  for (int trial = 0; trial < 20; ++trial) {
    const RandomRig rig = random_rig(random, GetParam(), 4);
    std::vector<double> w = random_weights(random, rig.probes.size());
    const Vec3 x = random.vector(2.0);
    const Vec3 before = blend_with(GetParam(), rig.probes, w).apply(x);
    for (double& v : w) v += random.uniform(-1e-7, 1e-7);
    const Vec3 after = blend_with(GetParam(), rig.probes, w).apply(x);
    EXPECT_LT((after - before).norm(), 1e-5) << blend_mode_name(GetParam());
  }
}

// The sparse blend() over an index list equals the dense one with the listed weights at
// those probes and 0 at every other, to the last bit: random subsets of random rigs, with
// separate component weights in odd trials and the first listed weights set to exactly 0
// in some (so that the first weighted probe is not the first listed, nor probe 0).
TEST_P(EveryMode, SparseEqualsDenseWithZerosElsewhere) {
  RandomGeometry random(500 + static_cast<unsigned>(GetParam()));
  for (int trial = 0; trial < 50; ++trial) {
    const RandomRig rig = random_rig(random, GetParam(), 12);
    std::vector<std::uint32_t> indices;
    for (std::uint32_t i = 0; i < rig.probes.size(); ++i) {
      if (random.uniform(0.0, 1.0) < 0.5) indices.push_back(i);
    }
    const std::size_t m = indices.size();
    std::vector<double> rotation = random_weights(random, m, random.uniform(0.2, 1.0));
    std::vector<double> stretch = rotation, translation = rotation;
    if (trial % 2 == 1) {
      stretch = random_weights(random, m, random.uniform(0.2, 1.0));
      translation = random_weights(random, m, random.uniform(0.2, 1.0));
    }
    const std::size_t zeroed = std::min<std::size_t>(m, static_cast<std::size_t>(trial % 3));
    for (std::size_t j = 0; j < zeroed; ++j) rotation[j] = stretch[j] = translation[j] = 0.0;
    std::vector<double> dense_rotation(rig.probes.size(), 0.0);
    std::vector<double> dense_stretch = dense_rotation, dense_translation = dense_rotation;
    for (std::size_t j = 0; j < m; ++j) {
      dense_rotation[indices[j]] = rotation[j];
      dense_stretch[indices[j]] = stretch[j];
      dense_translation[indices[j]] = translation[j];
    }
    const Affine sparse = blend(GetParam(), rig.probes, indices, {rotation, stretch, translation});
    const Affine dense = blend(GetParam(), rig.probes, {dense_rotation, dense_stretch, dense_translation});
    EXPECT_TRUE(sparse.linear == dense.linear && sparse.offset == dense.offset)
        << blend_mode_name(GetParam()) << " trial " << trial << "\n"
        << sparse.matrix() << "\n"
        << dense.matrix();
  }
}

// The edge cases of the list: empty (the identity, as all weights 0) and every probe.
TEST_P(EveryMode, SparseOverNoneOrEveryProbe) {
  RandomGeometry random(600 + static_cast<unsigned>(GetParam()));
  const RandomRig rig = random_rig(random, GetParam(), 6);
  const std::vector<double> zeros(rig.probes.size(), 0.0);
  const Affine none =
      blend(GetParam(), rig.probes, std::span<const std::uint32_t>{}, {std::span<const double>{}, {}, {}});
  const Affine dense_zero = blend_with(GetParam(), rig.probes, zeros);
  EXPECT_TRUE(none.linear == dense_zero.linear && none.offset == dense_zero.offset);
  EXPECT_TRUE(none.linear == Mat3::Identity() && none.offset == Vec3::Zero());
  const std::vector<std::uint32_t> every = {0, 1, 2, 3, 4, 5};
  const std::vector<double> w = random_weights(random, rig.probes.size());
  const Affine sparse = blend(GetParam(), rig.probes, every, {w, w, w});
  const Affine dense = blend_with(GetParam(), rig.probes, w);
  EXPECT_TRUE(sparse.linear == dense.linear && sparse.offset == dense.offset);
}

INSTANTIATE_TEST_SUITE_P(AllModes, EveryMode, ::testing::ValuesIn(all_blend_modes()), [](const auto& param_info) {
  std::string name(blend_mode_name(param_info.param));
  for (char& c : name)
    if (c == '-') c = '_';
  return name;
});

TEST(BlendModeNames, RoundTrip) {
  for (BlendMode mode : all_blend_modes()) EXPECT_EQ(parse_blend_mode(blend_mode_name(mode)), mode);
  EXPECT_FALSE(parse_blend_mode("slerp"));
}

// One probe turned `degrees` about z at its own centre (the origin), stated so that its
// branch is kept; blended at weight 0.5 against the identity.
Mat3 half_weight_rotation(double degrees) {
  const Vec3 omega = Vec3::UnitZ() * degrees * kPi / 180.0;
  const Mat4 pose = make_affine(exp_so3(omega), Vec3::Zero());
  const ProbeParameters p = parametrise(Mat4::Identity(), pose, omega);
  const BlendProbe probe = prepare_blend_probe(BlendMode::Lie, p, "turned");
  const std::vector<double> w = {0.5};
  return blend(BlendMode::Lie, std::span(&probe, 1), {w, w, w}).linear;
}

// The Lie blend keeps whole turns: 360 degrees at half weight is a half turn (a
// quaternion or matrix blend would see the identity and do nothing).
TEST(LieBranches, FullTurnAtHalfWeightIsAHalfTurn) {
  EXPECT_LT((half_weight_rotation(360) - exp_so3(Vec3::UnitZ() * kPi)).norm(), 1e-12);
  EXPECT_LT((half_weight_rotation(360) - Mat3(Vec3(-1, -1, 1).asDiagonal())).norm(), 1e-12);
}

TEST(LieBranches, ThreeHalfTurnsAtHalfWeightIsThreeQuarters) {
  EXPECT_LT((half_weight_rotation(540) - exp_so3(Vec3::UnitZ() * 1.5 * kPi)).norm(), 1e-12);
}

// The candy wrapper: two probes turned ±90 degrees about x, blended half and half.
// Linear blending collapses the cross-section (det J ~ 0); the Lie blend keeps it rigid.
TEST(Blend, LinearCollapsesWhereLieDoesNot) {
  std::vector<BlendProbe> lie, linear;
  for (double sign : {1.0, -1.0}) {
    const Vec3 omega = Vec3::UnitX() * sign * kPi / 2.0;
    const ProbeParameters p = parametrise(Mat4::Identity(), make_affine(exp_so3(omega), Vec3::Zero()), omega);
    lie.push_back(prepare_blend_probe(BlendMode::Lie, p, "a"));
    linear.push_back(prepare_blend_probe(BlendMode::Linear, p, "a"));
  }
  const std::vector<double> w = {0.5, 0.5};
  EXPECT_NEAR(blend_with(BlendMode::Lie, lie, w).linear.determinant(), 1.0, 1e-12);
  EXPECT_LT(blend_with(BlendMode::Linear, linear, w).linear.determinant(), 1e-5);
}

// A half turn has no real principal log: log3 and log4 must refuse, naming the probe.
TEST(PrepareBlendProbe, RejectsHalfTurnForMatrixLogModes) {
  const Vec3 omega = Vec3::UnitY() * kPi;
  const ProbeParameters p = parametrise(Mat4::Identity(), make_affine(exp_so3(omega), Vec3::Zero()));
  for (BlendMode mode : {BlendMode::Log3, BlendMode::Log4}) {
    try {
      prepare_blend_probe(mode, p, "elbow");
      ADD_FAILURE() << "expected an error for " << blend_mode_name(mode);
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find("'elbow'"), std::string::npos);
    }
  }
  EXPECT_NO_THROW(prepare_blend_probe(BlendMode::Lie, p, "elbow"));
}

// se3 on a whole-turn branch with a sideways translation has no screw motion.
TEST(PrepareBlendProbe, RejectsWholeTurnWithSidewaysTranslationForSe3) {
  const Vec3 omega = Vec3::UnitZ() * 2.0 * kPi;
  const ProbeParameters p = parametrise(Mat4::Identity(), make_affine(Mat3::Identity(), Vec3(1, 0, 0)), omega);
  EXPECT_THROW(prepare_blend_probe(BlendMode::Se3, p, "spinner"), InputError);
  const ProbeParameters along = parametrise(Mat4::Identity(), make_affine(Mat3::Identity(), Vec3(0, 0, 1)), omega);
  EXPECT_NO_THROW(prepare_blend_probe(BlendMode::Se3, along, "spinner"));
}

// lie-origin decomposes about the origin: the same as lie for probes centred there.
TEST(Blend, LieOriginEqualsLieForProbesAtTheOrigin) {
  RandomGeometry random(7);
  std::vector<BlendProbe> lie, origin;
  for (int i = 0; i < 3; ++i) {
    const Mat4 rest = make_affine(random.rotation(), Vec3::Zero());
    const ProbeParameters p = parametrise(rest, random.pose_of(rest));
    lie.push_back(prepare_blend_probe(BlendMode::Lie, p, "a"));
    origin.push_back(prepare_blend_probe(BlendMode::LieOrigin, p, "a"));
  }
  // With the probes' displacements blended linearly in both, only the centre terms differ;
  // at c = 0 they vanish.
  const std::vector<double> w = random_weights(random, 3);
  EXPECT_LT(
      relative_error(blend_with(BlendMode::Lie, lie, w).matrix(), blend_with(BlendMode::LieOrigin, origin, w).matrix()),
      1e-12);
}

// quat and dq put every q_i in the hemisphere of the first probe of nonzero weight. Here that
// is probe 3, the second listed. Probe 4's q lies in the hemisphere of probe 0's (not
// listed) and of probe 1's (listed, weight 0) but not of probe 3's, so taking probe 0 or the
// first listed as the reference would flip signs and change the result. The sparse blend
// must take probe 3, as the dense one does with zeros at probes 0, 1, 2, 5.
TEST(Blend, SparseTakesTheFirstWeightedProbeAsTheSignReference) {
  const std::vector<double> degrees = {170, 150, 20, -170, 100, 40};  // about x
  for (const BlendMode mode : {BlendMode::Quat, BlendMode::Dq}) {
    std::vector<BlendProbe> probes;
    for (std::size_t i = 0; i < degrees.size(); ++i) {
      const Vec3 omega = Vec3::UnitX() * degrees[i] * kPi / 180.0;
      const Vec3 t(0.1 * static_cast<double>(i), 0.2, -0.3);
      const ProbeParameters p = parametrise(Mat4::Identity(), make_affine(exp_so3(omega), t), omega);
      probes.push_back(prepare_blend_probe(mode, p, "p"));
    }
    ASSERT_LT(dot(probes[4].rotation, probes[3].rotation), 0.0);
    ASSERT_GT(dot(probes[4].rotation, probes[0].rotation), 0.0);
    ASSERT_GT(dot(probes[4].rotation, probes[1].rotation), 0.0);
    const std::vector<std::uint32_t> indices = {1, 3, 4};
    const std::vector<double> w = {0.0, 0.4, 0.5};
    const std::vector<double> dense_w = {0.0, 0.0, 0.0, 0.4, 0.5, 0.0};
    const Affine sparse = blend(mode, probes, indices, {w, w, w});
    const Affine dense = blend_with(mode, probes, dense_w);
    EXPECT_TRUE(sparse.linear == dense.linear && sparse.offset == dense.offset) << blend_mode_name(mode);
    // And the reference matters: with probe 1 weighted (the first, a tiny weight) the
    // result moves by far more than that weight could.
    const std::vector<double> w1 = {1e-9, 0.4, 0.5};
    const Affine other = blend(mode, probes, indices, {w1, w1, w1});
    EXPECT_GT((other.linear - sparse.linear).norm(), 1e-3) << blend_mode_name(mode);
  }
}

// Separate component weights: rotation weight 0 with full stretch and translation gives a
// pure stretch-and-shift; the rotation weight alone gives the pure rotation.
TEST(Blend, ComponentWeightsSelectComponents) {
  const Vec3 omega(0.3, -0.2, 0.5);
  const Mat3 s = Vec3(1.5, 0.8, 1.1).asDiagonal();
  const Vec3 c(1, 2, 3), t(0.5, 0, -1);
  const ProbeParameters p = parametrise(make_affine(Mat3::Identity(), c), make_affine(exp_so3(omega) * s, c + t));
  const BlendProbe probe = prepare_blend_probe(BlendMode::Lie, p, "a");
  const std::vector<double> one = {1.0}, zero = {0.0};
  const Affine rotation_only = blend(BlendMode::Lie, std::span(&probe, 1), {one, zero, zero});
  EXPECT_LT((rotation_only.linear - exp_so3(omega)).norm(), 1e-12);
  const Affine no_rotation = blend(BlendMode::Lie, std::span(&probe, 1), {zero, one, one});
  EXPECT_LT((no_rotation.linear - s).norm(), 1e-12);
  EXPECT_LT((no_rotation.apply(c) - (c + t)).norm(), 1e-12);
}

}  // namespace
}  // namespace probedeform
