// The lie kernel (src/deform/lie_kernel.cpp), deform_points' fast path for the lie blend,
// against its scalar reference, the generic path (detail::deform_points_generic:
// point_weights per component, then blend(BlendMode::Lie, ...), one point at a time). They
// share compose_lie and form the same sums in the same order, so they should agree to the
// last bit; kTolerance is the contract.
#include "deform/lie_kernel.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "deform/vertex_deformer.hpp"
#include "support/point_difference.hpp"
#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using testing::at;
using testing::RandomGeometry;
using testing::relative_difference;

// Relative to max(1, |expected|), as testing::relative_error.
constexpr double kTolerance = 1e-12;

DeformFrame random_lie_frame(RandomGeometry& random, int probes) {
  DeformFrame frame;
  frame.blend = BlendMode::Lie;
  for (int i = 0; i < probes; ++i) {
    const Mat4 rest = random.frame();
    // Turns up to 3 rad: blended rotations then reach past π.
    const ProbeParameters p = parametrise(rest, random.pose_of(rest, 3.0));
    frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
    frame.weight_probes.push_back({p.centre, random.uniform(0.5, 2.0), random.uniform(0.5, 1.5)});
  }
  return frame;
}

// Points in [-3, 3]³, some exactly on probe centres (the inverse falloff's on-centre rule)
// and one 1e-13 off a centre (inside the rule's 1e-12 r too).
std::vector<double> random_points(RandomGeometry& random, const DeformFrame& frame, std::size_t n) {
  std::vector<double> xyz(3 * n);
  for (double& v : xyz) v = random.uniform(-3.0, 3.0);
  for (std::size_t i = 0; i < frame.weight_probes.size() && 5 * i + 3 < n; ++i) {
    for (int k = 0; k < 3; ++k) xyz[3 * (5 * i + 3) + k] = frame.weight_probes[i].centre[k];
  }
  if (!frame.weight_probes.empty() && n > 1) {
    for (int k = 0; k < 3; ++k) xyz[3 + k] = frame.weight_probes[0].centre[k];
    xyz[3] += 1e-13;
  }
  return xyz;
}

// Deforms n points, with one vector and one normal attribute, by deform_points (the kernel)
// and by the generic path, and compares every point.
void expect_matches_reference(const DeformFrame& frame, RandomGeometry& random, std::size_t n, bool with_mask,
                              const std::string& what) {
  const auto rest = random_points(random, frame, n);
  std::vector<double> mask;
  if (with_mask) {
    mask.resize(n);
    // Outside [0, 1] too: the deformer clamps.
    for (double& m : mask) m = random.uniform(-0.3, 1.3);
    mask[0] = 0.0;
    if (n > 2) mask[2] = 1.0;
  }
  std::vector<double> vectors(3 * n), normals(3 * n);
  for (double& v : vectors) v = random.uniform(-1.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 normal = random.unit_vector();
    for (int k = 0; k < 3; ++k) normals[3 * i + k] = normal[k];
  }
  std::vector<double> expected_vectors = vectors, expected_normals = normals;
  std::vector<double> out(3 * n), expected(3 * n);
  deform_points(frame, {rest, out, mask, {vectors}, {normals}});
  detail::deform_points_generic(frame, {rest, expected, mask, {expected_vectors}, {expected_normals}});

  int failures = 0;
  for (std::size_t i = 0; i < n && failures < 5; ++i) {
    const double error = std::max({relative_difference(at(out, i), at(expected, i)),
                                   relative_difference(at(vectors, i), at(expected_vectors, i)),
                                   relative_difference(at(normals, i), at(expected_normals, i))});
    if (!(error <= kTolerance)) {
      ++failures;
      ADD_FAILURE() << what << ", point " << i << ": relative difference " << error << "\n  x' "
                    << at(out, i).transpose() << " vs " << at(expected, i).transpose();
    }
  }
}

const std::vector<Normalisation>& every_normalisation() {
  static const std::vector<Normalisation> all = {Normalisation::Linear, Normalisation::Cap, Normalisation::None,
                                                 Normalisation::Softmax};
  return all;
}

// Every falloff a point cloud can use (harmonic is for meshes), with powers that take the
// kernel's own p = 2 loop and point_weights' pow.
std::vector<WeightSettings> every_falloff() {
  std::vector<WeightSettings> all;
  for (const double power : {2.0, 1.5, 3.0}) {
    for (const Falloff falloff : {Falloff::Inverse, Falloff::Cutoff}) {
      WeightSettings s;
      s.falloff = falloff;
      s.power = power;
      all.push_back(s);
    }
  }
  WeightSettings curve;
  curve.falloff = Falloff::Curve;
  curve.curve = {{0.0, 1.0}, {0.3, 0.8}, {0.9, 0.1}, {1.4, 0.0}};
  all.push_back(curve);
  return all;
}

std::string describe(const WeightSettings& s) {
  return std::string(falloff_name(s.falloff)) + " p=" + std::to_string(s.power) + " " +
         std::string(normalisation_name(s.normalisation));
}

// One shared ramp, each falloff with each normalisation; 4100 points span two TBB tasks
// and end in a partial block.
TEST(LieKernel, MatchesGenericBlendForEveryFalloffAndNormalisation) {
  RandomGeometry random(41);
  for (WeightSettings settings : every_falloff()) {
    for (const Normalisation normalisation : every_normalisation()) {
      settings.normalisation = normalisation;
      DeformFrame frame = random_lie_frame(random, 6);
      frame.weights.rotation = frame.weights.stretch = frame.weights.translation = settings;
      expect_matches_reference(frame, random, 4100, false, describe(settings));
    }
  }
}

// Mask (clamped) and envelope scale every weight.
TEST(LieKernel, MatchesGenericBlendWithMaskAndEnvelope) {
  RandomGeometry random(42);
  for (WeightSettings settings : every_falloff()) {
    for (const Normalisation normalisation : every_normalisation()) {
      settings.normalisation = normalisation;
      DeformFrame frame = random_lie_frame(random, 5);
      frame.weights.rotation = frame.weights.stretch = frame.weights.translation = settings;
      frame.weights.envelope = 0.7;
      expect_matches_reference(frame, random, 1000, true, describe(settings) + " masked");
    }
  }
}

// The rig's three ramps differ: ω̄, Ȳ and t̄, c̄ each take their own weights.
TEST(LieKernel, MatchesGenericBlendWithSeparateComponentWeights) {
  RandomGeometry random(43);
  const auto falloffs = every_falloff();
  for (std::size_t trial = 0; trial < 12; ++trial) {
    DeformFrame frame = random_lie_frame(random, 7);
    WeightConfig& w = frame.weights;
    w.rotation = falloffs[trial % falloffs.size()];
    w.stretch = falloffs[(trial + 2) % falloffs.size()];
    w.translation = falloffs[(trial + 5) % falloffs.size()];
    w.rotation.normalisation = every_normalisation()[trial % 4];
    w.stretch.normalisation = every_normalisation()[(trial + 1) % 4];
    w.translation.normalisation = every_normalisation()[(trial + 3) % 4];
    w.envelope = trial % 2 ? 1.0 : 0.4;
    ASSERT_FALSE(w.components_equal());
    expect_matches_reference(frame, random, 700, trial % 3 == 0,
                             describe(w.rotation) + " / " + describe(w.stretch) + " / " + describe(w.translation));
  }
}

// Fewer points than a block, one probe, no probes at all (the identity).
TEST(LieKernel, MatchesGenericBlendOnSmallInputs) {
  RandomGeometry random(44);
  for (const int probes : {0, 1, 2}) {
    for (const std::size_t n : {std::size_t{7}, std::size_t{16}, std::size_t{17}}) {
      const DeformFrame frame = random_lie_frame(random, probes);
      expect_matches_reference(frame, random, n, true,
                               std::to_string(probes) + " probes, " + std::to_string(n) + " points");
    }
  }
}

// The motion velocity's fast path against its generic path.
TEST(LieKernel, MotionVelocityMatchesGenericBlend) {
  RandomGeometry random(45);
  const DeformFrame before = random_lie_frame(random, 4);
  const DeformFrame after = random_lie_frame(random, 5);
  const std::size_t n = 300;
  const auto rest = random_points(random, before, n);
  std::vector<double> mask(n), velocity(3 * n, 0.5);
  for (double& m : mask) m = random.uniform(0.0, 1.0);
  std::vector<double> expected = velocity;
  add_motion_velocity(before, after, 24.0, rest, mask, velocity);
  detail::add_motion_velocity_generic(before, after, 24.0, rest, mask, expected);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_LE(relative_difference(at(velocity, i), at(expected, i)), kTolerance) << "point " << i;
  }
}

}  // namespace
}  // namespace probedeform
