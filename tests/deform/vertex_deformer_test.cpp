#include "deform/vertex_deformer.hpp"

#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "support/exact_values.hpp"
#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using testing::first_bit_difference;
using testing::RandomGeometry;

DeformFrame random_frame(RandomGeometry& random, BlendMode mode, int probes) {
  DeformFrame frame;
  frame.blend = mode;
  for (int i = 0; i < probes; ++i) {
    const Mat4 rest = random.frame();
    const ProbeParameters p = parametrise(rest, random.pose_of(rest));
    frame.probes.push_back(prepare_blend_probe(mode, p, "p"));
    frame.weight_probes.push_back({p.centre, random.uniform(0.5, 2.0), random.uniform(0.5, 1.5)});
  }
  return frame;
}

std::vector<double> random_points(RandomGeometry& random, std::size_t n) {
  std::vector<double> xyz(3 * n);
  for (double& v : xyz) v = random.uniform(-3.0, 3.0);
  return xyz;
}

// The parallel deformer agrees with a brute-force loop over points that calls the
// weights and the blend directly.
TEST(DeformPoints, MatchesBruteForce) {
  RandomGeometry random(31);
  for (BlendMode mode : all_blend_modes()) {
    const DeformFrame frame = random_frame(random, mode, 5);
    const std::size_t n = 10000;  // spans several TBB tasks
    const auto rest = random_points(random, n);
    std::vector<double> out(3 * n);
    deform_points(frame, {rest, out, {}, {}, {}});
    std::vector<double> d2(5), w(5);
    for (std::size_t i = 0; i < n; i += 97) {
      const Vec3 x(rest[3 * i], rest[3 * i + 1], rest[3 * i + 2]);
      point_weights(frame.weights.rotation, frame.weight_probes, x, 1.0, d2, w);
      const Vec3 expected = blend(mode, frame.probes, {w, w, w}).apply(x);
      EXPECT_EQ(Vec3(out[3 * i], out[3 * i + 1], out[3 * i + 2]), expected) << blend_mode_name(mode);
    }
  }
}

// Velocities follow J; normals follow J^-T and keep their length, so a normal stays
// perpendicular to every deformed tangent (J t · J^-T n = t · n = 0).
TEST(DeformPoints, VectorsByJAndNormalsByInverseTranspose) {
  RandomGeometry random(32);
  const DeformFrame frame = random_frame(random, BlendMode::Lie, 3);
  const std::size_t n = 200;
  const auto rest = random_points(random, n);
  std::vector<double> out(3 * n), tangents(3 * n), normals(3 * n), lengths(n);
  std::vector<Vec3> original_tangents;
  for (std::size_t i = 0; i < n; ++i) {
    lengths[i] = random.uniform(0.05, 20.0);
    const Vec3 normal = random.unit_vector() * lengths[i];
    Vec3 tangent = normal.cross(random.unit_vector());
    original_tangents.push_back(tangent);
    for (int k = 0; k < 3; ++k) {
      tangents[3 * i + k] = tangent[k];
      normals[3 * i + k] = normal[k];
    }
  }
  deform_points(frame, {rest, out, {}, {tangents}, {normals}});
  std::vector<double> d2(3), w(3);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x(rest[3 * i], rest[3 * i + 1], rest[3 * i + 2]);
    point_weights(frame.weights.rotation, frame.weight_probes, x, 1.0, d2, w);
    const Mat3 j = blend(BlendMode::Lie, frame.probes, {w, w, w}).linear;
    const Vec3 t(tangents[3 * i], tangents[3 * i + 1], tangents[3 * i + 2]);
    const Vec3 nn(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
    EXPECT_LT((t - j * original_tangents[i]).norm(), 1e-12);
    EXPECT_NEAR(nn.norm(), lengths[i], 1e-12 * lengths[i]);
    EXPECT_NEAR(t.dot(nn), 0.0, 1e-12 * lengths[i] * t.norm());
  }
}

// A rig of `probes` probes, each in its rest pose: every blend mode's map is then exactly
// the identity wherever a point is.
DeformFrame still_frame(RandomGeometry& random, BlendMode mode, int probes, Falloff falloff) {
  DeformFrame frame;
  frame.blend = mode;
  frame.weights.rotation.falloff = frame.weights.stretch.falloff = frame.weights.translation.falloff = falloff;
  for (int i = 0; i < probes; ++i) {
    const Mat4 rest = random.frame();
    const ProbeParameters p = parametrise(rest, rest);
    frame.probes.push_back(prepare_blend_probe(mode, p, "p"));
    frame.weight_probes.push_back({p.centre, random.uniform(0.5, 2.0), random.uniform(0.5, 1.5)});
  }
  return frame;
}

// A still rig gives every input back bit for bit, in every blend mode, by brute force and
// with the probe grid (40 probes of bounded reach, some points beyond all of them): doubles
// no float holds, -0.0 in positions, vectors and normals, normals of any length and zero.
// A renormalised normal moves by an ulp (1910 of hippo1.ply's 6104 did), and x + 0 turns
// -0.0 into +0.0.
TEST(DeformPoints, StillRigGivesEveryValueBackBitForBit) {
  RandomGeometry random(35);
  for (const BlendMode mode : all_blend_modes()) {
    for (const auto& [falloff, probes, search] : {std::tuple{Falloff::Inverse, 5, detail::ProbeSearch::BruteForce},
                                                  std::tuple{Falloff::Cutoff, 40, detail::ProbeSearch::Grid}}) {
      const DeformFrame frame = still_frame(random, mode, probes, falloff);
      const std::size_t n = 5000;
      const std::vector<double> rest = testing::exact_test_points(random, n, 3.0);
      const std::vector<double> vectors = testing::exact_test_vectors(random, n);
      const std::vector<double> normals = testing::exact_test_normals(random, n);
      std::vector<double> out(3 * n), v = vectors, nn = normals;
      detail::deform_points(frame, {rest, out, {}, {v}, {nn}}, search);
      const std::string what = std::string(blend_mode_name(mode)) + ", " + std::string(falloff_name(falloff));
      EXPECT_EQ(first_bit_difference(out, rest), std::nullopt) << what << ": positions";
      EXPECT_EQ(first_bit_difference(v, vectors), std::nullopt) << what << ": vectors";
      EXPECT_EQ(first_bit_difference(nn, normals), std::nullopt) << what << ": normals";
    }
  }
}

// One probe weighs every point alone (inverse weights, linear normalisation), so every mode's
// J is the probe's Â = L(M) L(M0)^-1, turning and stretching: each normal goes to
// (Â^-1)^T n scaled to |n|, Eigen's inverse in the test, and a zero normal stays zero.
TEST(DeformPoints, NormalsKeepTheirLengthUnderATurnAndStretch) {
  RandomGeometry random(36);
  for (const BlendMode mode : all_blend_modes()) {
    const Mat4 rest = random.frame();
    const Mat4 pose = random.pose_of(rest, 2.5);
    const Mat3 linear = linear_part(pose) * linear_part(rest).inverse();
    DeformFrame frame;
    frame.blend = mode;
    const ProbeParameters p = parametrise(rest, pose);
    frame.probes.push_back(prepare_blend_probe(mode, p, "p"));
    frame.weight_probes.push_back({p.centre, 1.0, 1.0});
    const std::size_t n = 600;
    const auto points = random_points(random, n);
    const std::vector<double> normals = testing::exact_test_normals(random, n);
    std::vector<double> out(3 * n), nn = normals;
    deform_points(frame, {points, out, {}, {}, {nn}});
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 input(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
      const Vec3 actual(nn[3 * i], nn[3 * i + 1], nn[3 * i + 2]);
      const std::string what = std::string(blend_mode_name(mode)) + ", normal " + std::to_string(i);
      if (input.norm() == 0.0) {
        EXPECT_EQ(first_bit_difference(std::span(nn).subspan(3 * i, 3), std::span(normals).subspan(3 * i, 3)),
                  std::nullopt)
            << what;
        continue;
      }
      const Vec3 direction = linear.inverse().transpose() * input;
      const Vec3 expected = direction * (input.norm() / direction.norm());
      EXPECT_LT((actual - expected).norm(), 1e-12 * input.norm()) << what;
      EXPECT_NEAR(actual.norm(), input.norm(), 1e-15 * 4 * input.norm()) << what;
    }
  }
}

// Mask 0 and envelope 0 are the identity, bit for bit; mask 1 is the full deformation.
TEST(DeformPoints, MaskAndEnvelope) {
  RandomGeometry random(33);
  DeformFrame frame = random_frame(random, BlendMode::Lie, 3);
  const std::size_t n = 100;
  const auto rest = random_points(random, n);
  std::vector<double> mask(n), out(3 * n), full(3 * n);
  for (std::size_t i = 0; i < n; ++i) mask[i] = i % 2 ? 1.0 : 0.0;
  deform_points(frame, {rest, out, mask, {}, {}});
  deform_points(frame, {rest, full, {}, {}, {}});
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(out[3 * i + k], i % 2 ? full[3 * i + k] : rest[3 * i + k]);
    }
  }
  frame.weights.envelope = 0.0;
  deform_points(frame, {rest, out, {}, {}, {}});
  EXPECT_EQ(out, rest);
}

// The motion velocity of a rig that does not change over time is zero; of a frame pair
// that differs, (x'(after) - x'(before)) · fps.
TEST(AddMotionVelocity, IsTheCentralDifference) {
  RandomGeometry random(34);
  const DeformFrame before = random_frame(random, BlendMode::Lie, 3);
  const DeformFrame after = random_frame(random, BlendMode::Lie, 3);
  const std::size_t n = 50;
  const auto rest = random_points(random, n);
  std::vector<double> v(3 * n, 1.0), x0(3 * n), x1(3 * n);
  add_motion_velocity(before, before, 24.0, rest, {}, v);
  for (double value : v) EXPECT_EQ(value, 1.0);
  add_motion_velocity(before, after, 24.0, rest, {}, v);
  deform_points(before, {rest, x0, {}, {}, {}});
  deform_points(after, {rest, x1, {}, {}, {}});
  for (std::size_t i = 0; i < 3 * n; ++i) EXPECT_NEAR(v[i], 1.0 + (x1[i] - x0[i]) * 24.0, 1e-9);
}

}  // namespace
}  // namespace probedeform
