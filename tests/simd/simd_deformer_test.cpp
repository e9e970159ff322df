// The native float backend (src/simd/simd_deformer.cpp, simd_kernel.inc) against the CPU
// double reference (deform_points, whose lie path the generic path holds to 1e-12), on
// seeded random rigs, with every instruction-set variant this machine runs forced in turn:
// so the AVX2 and baseline code paths are tested on an AVX-512 machine too.
//
// One tolerance, kTolerance, relative to the cloud's extent (its bounding-box diagonal, at
// rest or deformed, whichever is larger):
// float32 rounds at 6e-8, and the blend's chain of closed forms (sincos, acos, exp, expm1 on
// sums of 8 probes) loses a few dozen ULP at most.
#include "simd/simd_deformer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/exact_values.hpp"
#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using simd::Isa;
using testing::first_bit_difference;
using testing::RandomGeometry;

// Largest position deviation from the reference, relative to the cloud's bounding-box
// diagonal (what --check measures); vectors and normals relative to their own length.
constexpr double kTolerance = 2e-6;

DeformFrame random_lie_frame(RandomGeometry& random, int probes, const Vec3& offset = Vec3::Zero()) {
  DeformFrame frame;
  frame.blend = BlendMode::Lie;
  for (int i = 0; i < probes; ++i) {
    Mat4 rest = random.frame(1.5);
    rest.topRightCorner<3, 1>() += offset;
    // Turns up to 3 rad: blended rotations then reach past π.
    const ProbeParameters p = parametrise(rest, random.pose_of(rest, 3.0));
    frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
    frame.weight_probes.push_back({p.centre, random.uniform(0.5, 2.0), random.uniform(0.5, 1.5)});
  }
  return frame;
}

// n points in offset + [-2, 2]³.
std::vector<double> random_points(RandomGeometry& random, std::size_t n, const Vec3& offset = Vec3::Zero()) {
  std::vector<double> xyz(3 * n);
  for (std::size_t i = 0; i < xyz.size(); ++i) xyz[i] = offset[static_cast<int>(i % 3)] + random.uniform(-2.0, 2.0);
  return xyz;
}

Vec3 at(std::span<const double> xyz, std::size_t i) { return {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}; }

double diagonal(std::span<const double> xyz) {
  if (xyz.empty()) return 1.0;
  Vec3 lo = at(xyz, 0), hi = lo;
  for (std::size_t i = 0; i < xyz.size() / 3; ++i) {
    lo = lo.cwiseMin(at(xyz, i));
    hi = hi.cwiseMax(at(xyz, i));
  }
  const double d = (hi - lo).norm();
  return d > 0.0 ? d : 1.0;  // one point: absolute
}

// max_i |a_i - b_i| / scale.
double largest_deviation(std::span<const double> a, std::span<const double> b, double scale) {
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size() / 3; ++i) largest = std::max(largest, (at(a, i) - at(b, i)).norm() / scale);
  return largest;
}

// max_i |a_i - b_i| / |b_i|: vectors, each against its own length.
double largest_relative(std::span<const double> a, std::span<const double> b) {
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size() / 3; ++i) {
    largest = std::max(largest, (at(a, i) - at(b, i)).norm() / std::max(at(b, i).norm(), 1e-30));
  }
  return largest;
}

std::string name_of(Isa isa) { return std::string(simd::isa_name(isa)); }

class SimdDeformerTest : public ::testing::TestWithParam<Isa> {
 protected:
  // The simd deformation of `rest` against the reference's: largest deviation relative to
  // the extent of the rest cloud.
  double position_deviation(const DeformFrame& frame, const std::vector<double>& rest,
                            const std::vector<double>& mask = {}) {
    std::vector<double> expected(rest.size()), actual(rest.size());
    deform_points(frame, {rest, expected, mask, {}, {}});
    simd::SimdDeformer(GetParam()).deform_points(frame, {rest, actual, mask, {}, {}});
    for (double v : actual) EXPECT_TRUE(std::isfinite(v));
    // The larger of the two extents: unnormalised weights can stretch the cloud far beyond
    // its rest size, and float's rounding scales with the result.
    return largest_deviation(actual, expected, std::max(diagonal(rest), diagonal(expected)));
  }
};

// The default rig: inverse weights (p = 2), linear normalisation, 8 probes, a point count
// that is not a multiple of the block.
TEST_P(SimdDeformerTest, InverseSquareLinearMatchesTheReference) {
  RandomGeometry random(1);
  for (int rig = 0; rig < 4; ++rig) {
    const DeformFrame frame = random_lie_frame(random, 8);
    EXPECT_LT(position_deviation(frame, random_points(random, 1000 + 37)), kTolerance) << name_of(GetParam());
  }
}

// Every falloff (inverse at p = 2 and 3, cutoff at p = 2 and 1.5, a curve) with every
// normalisation. `none` on inverse weights sums to many times 1 (several turns): radii
// are kept small there so that the blend stays within float's range of sensible angles
// (the reference is exact there; float keeps about 1e-7 of the blended angle).
TEST_P(SimdDeformerTest, EveryFalloffAndNormalisation) {
  RandomGeometry random(2);
  const std::vector<std::pair<double, double>> curve = {{0.0, 1.0}, {0.3, 0.8}, {0.7, 0.2}, {1.2, 0.0}};
  for (Falloff falloff : {Falloff::Inverse, Falloff::Cutoff, Falloff::Curve}) {
    for (double power : {2.0, 3.0, 1.5}) {
      if (falloff == Falloff::Curve && power != 2.0) continue;
      for (Normalisation normalisation :
           {Normalisation::Linear, Normalisation::Cap, Normalisation::None, Normalisation::Softmax}) {
        DeformFrame frame = random_lie_frame(random, 6);
        WeightSettings settings{falloff, power, normalisation, curve};
        if (falloff != Falloff::Inverse) {
          for (WeightProbe& p : frame.weight_probes) p.radius *= 2.0;  // reach most points
        } else if (normalisation == Normalisation::None || normalisation == Normalisation::Cap) {
          // Σw of 1/d³ near a centre reaches hundreds: blended angles of 100 rad keep only
          // float's 1e-7 of the angle, 1e-5 in the points. Smaller radii keep Σw moderate.
          for (WeightProbe& p : frame.weight_probes) p.radius *= power > 2.0 ? 0.005 : 0.05;
        }
        frame.weights.rotation = frame.weights.stretch = frame.weights.translation = settings;
        EXPECT_LT(position_deviation(frame, random_points(random, 500)), kTolerance)
            << name_of(GetParam()) << " " << falloff_name(falloff) << " p=" << power << " "
            << normalisation_name(normalisation);
      }
    }
  }
}

// The reference plug-in's three ramps: rotation, stretch and translation weighted apart.
TEST_P(SimdDeformerTest, SeparateComponentRamps) {
  RandomGeometry random(3);
  DeformFrame frame = random_lie_frame(random, 8);
  frame.weights.rotation = {Falloff::Cutoff, 2.0, Normalisation::Linear, {}};
  frame.weights.stretch = {Falloff::Inverse, 2.0, Normalisation::Softmax, {}};
  frame.weights.translation = {Falloff::Curve, 2.0, Normalisation::Cap, {{0.0, 1.0}, {0.5, 0.5}, {2.0, 0.0}}};
  ASSERT_FALSE(frame.weights.components_equal());
  for (WeightProbe& p : frame.weight_probes) p.radius *= 2.0;
  EXPECT_LT(position_deviation(frame, random_points(random, 777)), kTolerance) << name_of(GetParam());
}

// The mask (clamped to [0, 1], values outside included) and the envelope scale every
// weight; a mask of 0 leaves the point where it is.
TEST_P(SimdDeformerTest, MaskAndEnvelope) {
  RandomGeometry random(4);
  DeformFrame frame = random_lie_frame(random, 8);
  frame.weights.envelope = 0.6;
  const std::vector<double> rest = random_points(random, 300);
  std::vector<double> mask(300);
  for (double& m : mask) m = random.uniform(-0.3, 1.3);
  mask[5] = 0.0;
  EXPECT_LT(position_deviation(frame, rest, mask), kTolerance) << name_of(GetParam());
  std::vector<double> moved(rest.size());
  simd::SimdDeformer(GetParam()).deform_points(frame, {rest, moved, mask, {}, {}});
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(moved[15 + k], rest[15 + k]);  // mask 0: the identity
}

// A cloud a million units from the world origin keeps its relative accuracy: positions are
// float relative to a local origin, not to the world's.
TEST_P(SimdDeformerTest, FarFromTheOrigin) {
  RandomGeometry random(5);
  const Vec3 offset(1e6, -2e6, 5e5);
  const DeformFrame frame = random_lie_frame(random, 8, offset);
  EXPECT_LT(position_deviation(frame, random_points(random, 400, offset)), kTolerance) << name_of(GetParam());
}

// A point exactly on a probe's centre takes that probe alone (the inverse falloff's
// on-centre rule), so it moves by that probe's own transform: finite, and as the reference.
TEST_P(SimdDeformerTest, OnCentrePoint) {
  RandomGeometry random(6);
  const DeformFrame frame = random_lie_frame(random, 8);
  std::vector<double> rest = random_points(random, 40);
  for (int k = 0; k < 3; ++k) {
    rest[3 * 7 + k] = frame.weight_probes[2].centre[k];
    rest[3 * 20 + k] = frame.weight_probes[5].centre[k];
  }
  rest[3 * 20] += 1e-13;  // inside the rule's 1e-12 r too
  EXPECT_LT(position_deviation(frame, rest), kTolerance) << name_of(GetParam());
}

// No point, one point, and every count around the block of 16.
TEST_P(SimdDeformerTest, AnyPointCount) {
  RandomGeometry random(7);
  const DeformFrame frame = random_lie_frame(random, 5);
  for (std::size_t n : {0, 1, 2, 15, 16, 17, 31, 33, 4097}) {
    EXPECT_LT(position_deviation(frame, random_points(random, n)), kTolerance) << name_of(GetParam()) << " n=" << n;
  }
}

// A rig without probes leaves every point where it is, to the bit: all weights are 0, the
// map is exactly the identity, and only the (zero) displacement is rounded to float.
TEST_P(SimdDeformerTest, NoProbesIsTheIdentity) {
  RandomGeometry random(11);
  const DeformFrame frame;
  const std::vector<double> rest = random_points(random, 50, Vec3(1e6, 0.0, 0.0));
  std::vector<double> moved(rest.size());
  simd::SimdDeformer(GetParam()).deform_points(frame, {rest, moved, {}, {}, {}});
  EXPECT_EQ(moved, rest);
}

// n normals in random directions, of lengths in [0.05, 20].
std::vector<double> random_normals(RandomGeometry& random, std::size_t n) {
  std::vector<double> xyz(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 v = random.unit_vector() * random.uniform(0.05, 20.0);
    for (int k = 0; k < 3; ++k) xyz[3 * i + static_cast<std::size_t>(k)] = v[k];
  }
  return xyz;
}

// Each output normal has its input's length, to float precision.
void expect_lengths_kept(std::span<const double> actual, std::span<const double> input) {
  for (std::size_t i = 0; i < input.size() / 3; ++i) {
    EXPECT_NEAR(at(actual, i).norm(), at(input, i).norm(), 1e-6 * at(input, i).norm()) << "normal " << i;
  }
}

// Vectors follow J, normals J^-T scaled back to their length, in place, as the reference's.
TEST_P(SimdDeformerTest, VectorsAndNormals) {
  RandomGeometry random(8);
  const DeformFrame frame = random_lie_frame(random, 8);
  const std::size_t n = 501;
  const std::vector<double> rest = random_points(random, n);
  std::vector<double> velocity(3 * n);
  for (double& v : velocity) v = random.uniform(-3.0, 3.0);
  const std::vector<double> normal = random_normals(random, n);
  std::vector<double> v_expected = velocity, n_expected = normal, v_actual = velocity, n_actual = normal;
  std::vector<double> expected(3 * n), actual(3 * n);
  deform_points(frame, {rest, expected, {}, {v_expected}, {n_expected}});
  simd::SimdDeformer(GetParam()).deform_points(frame, {rest, actual, {}, {v_actual}, {n_actual}});
  EXPECT_LT(largest_deviation(actual, expected, diagonal(rest)), kTolerance);
  EXPECT_LT(largest_relative(v_actual, v_expected), kTolerance);
  EXPECT_LT(largest_relative(n_actual, n_expected), kTolerance);
  expect_lengths_kept(n_actual, normal);
}

// A rig of `probes` probes of random frames, each in its rest pose, cutoff weights: a point
// within some probe's reach gets exactly the identity by the blend, one beyond all of them by
// its weights of 0.
DeformFrame still_lie_frame(RandomGeometry& random, int probes) {
  DeformFrame frame;
  frame.blend = BlendMode::Lie;
  frame.weights.rotation = frame.weights.stretch =
      frame.weights.translation = {Falloff::Cutoff, 2.0, Normalisation::Linear, {}};
  for (int i = 0; i < probes; ++i) {
    const Mat4 rest = random.frame(1.5);
    const ProbeParameters p = parametrise(rest, rest);
    frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
    frame.weight_probes.push_back({p.centre, random.uniform(0.5, 2.0), random.uniform(0.5, 1.5)});
  }
  return frame;
}

// A still rig gives every input back bit for bit, by brute force and with the grid, in whole
// blocks and a partial one: doubles that no float holds, -0.0 in positions, vectors and
// normals, normals of any length and zero. The float results equal the float-rounded inputs,
// so the doubles come back (a renormalised normal moved by an ulp, and x + 0 turned -0.0
// into +0.0).
TEST_P(SimdDeformerTest, StillRigGivesEveryValueBackBitForBit) {
  RandomGeometry random(26);
  const DeformFrame frame = still_lie_frame(random, 8);
  const std::size_t n = 5001;
  const std::vector<double> rest = testing::exact_test_points(random, n, 3.0);
  const std::vector<double> vectors = testing::exact_test_vectors(random, n);
  const std::vector<double> normals = testing::exact_test_normals(random, n);
  for (const detail::ProbeSearch search : {detail::ProbeSearch::BruteForce, detail::ProbeSearch::Grid}) {
    std::vector<double> out(3 * n), v = vectors, nn = normals;
    simd::SimdDeformer(GetParam(), search).deform_points(frame, {rest, out, {}, {v}, {nn}});
    const std::string what = name_of(GetParam()) + (search == detail::ProbeSearch::Grid ? ", grid" : ", brute force");
    EXPECT_EQ(first_bit_difference(out, rest), std::nullopt) << what << ": positions";
    EXPECT_EQ(first_bit_difference(v, vectors), std::nullopt) << what << ": vectors";
    EXPECT_EQ(first_bit_difference(nn, normals), std::nullopt) << what << ": normals";
  }
}

// One probe weighs every point alone (inverse weights, linear normalisation), so J is the
// probe's Â = L(M) L(M0)^-1, turning and stretching: each normal goes to (Â^-1)^T n scaled to
// |n|, to float precision (Eigen's inverse in double, in the test), and a zero normal stays
// zero, bit for bit.
TEST_P(SimdDeformerTest, NormalsKeepTheirLengthUnderATurnAndStretch) {
  RandomGeometry random(27);
  for (int trial = 0; trial < 4; ++trial) {
    const Mat4 rest = random.frame(1.5);
    const Mat4 pose = random.pose_of(rest, 2.5);
    const Mat3 inverse_transpose = (linear_part(pose) * linear_part(rest).inverse()).inverse().transpose();
    DeformFrame frame;
    frame.blend = BlendMode::Lie;
    const ProbeParameters p = parametrise(rest, pose);
    frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
    frame.weight_probes.push_back({p.centre, 1.0, 1.0});
    const std::size_t n = 603;
    const std::vector<double> rest_points = random_points(random, n);
    const std::vector<double> normals = testing::exact_test_normals(random, n);
    std::vector<double> out(3 * n), nn = normals;
    simd::SimdDeformer(GetParam()).deform_points(frame, {rest_points, out, {}, {}, {nn}});
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 input = at(normals, i);
      const std::string what =
          name_of(GetParam()) + ", trial " + std::to_string(trial) + ", normal " + std::to_string(i);
      if (input.norm() == 0.0) {
        EXPECT_EQ(first_bit_difference(std::span(nn).subspan(3 * i, 3), std::span(normals).subspan(3 * i, 3)),
                  std::nullopt)
            << what;
        continue;
      }
      const Vec3 direction = inverse_transpose * input;
      const Vec3 expected = direction * (input.norm() / direction.norm());
      EXPECT_LT((at(nn, i) - expected).norm(), kTolerance * input.norm()) << what;
      EXPECT_NEAR(at(nn, i).norm(), input.norm(), 1e-6 * input.norm()) << what;
    }
  }
}

// --velocity-from-motion: (x'(f + ½) - x'(f - ½)) · fps added to v. The difference of two
// float positions, so relative to the extent times fps.
TEST_P(SimdDeformerTest, MotionVelocity) {
  RandomGeometry random(9);
  const DeformFrame before = random_lie_frame(random, 8);
  RandomGeometry same(9);
  DeformFrame after = random_lie_frame(same, 8);
  for (BlendProbe& p : after.probes) p.parameters.displacement += Vec3(0.01, -0.02, 0.005);
  const std::size_t n = 250;
  const std::vector<double> rest = random_points(random, n);
  std::vector<double> mask(n, 0.75);
  std::vector<double> expected(3 * n, 1.0), actual(3 * n, 1.0);
  const double fps = 24.0;
  add_motion_velocity(before, after, fps, rest, mask, expected);
  simd::SimdDeformer(GetParam()).add_motion_velocity(before, after, fps, rest, mask, actual);
  EXPECT_LT(largest_deviation(actual, expected, fps * diagonal(rest)), kTolerance);
}

// Other blend modes run the CPU reference itself: the same bytes.
// Probes turned and stretched along their own axes, their spheres' edges crossing the
// cloud: the off-diagonal terms of each Y are rounding residues (down to 1e-35), whose
// products underflow float, and the kernel flushes those denormals
// (util/flush_denormals.hpp). The result is still the reference's, and the caller's
// thread gets its own floating-point behaviour back: a denormal product is still one.
TEST_P(SimdDeformerTest, AxisStretchesWhoseResiduesUnderflowMatchTheReference) {
  RandomGeometry random(17);
  DeformFrame frame;
  frame.blend = BlendMode::Lie;
  for (int i = 0; i < 8; ++i) {
    const Vec3 centre(random.uniform(-2.0, 2.0), random.uniform(-2.0, 2.0), random.uniform(-2.0, 2.0));
    const Mat3 turn = Eigen::AngleAxisd(random.uniform(-1.5, 1.5), random.unit_vector()).toRotationMatrix();
    const Vec3 stretch(random.uniform(0.7, 1.3), random.uniform(0.7, 1.3), random.uniform(0.7, 1.3));
    const ProbeParameters p = parametrise(make_affine(Mat3::Identity(), centre),
                                          make_affine(turn * stretch.asDiagonal(), centre + Vec3(0.1, -0.2, 0.1)));
    frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
    frame.weight_probes.push_back({p.centre, 3.0, 1.0});
  }
  frame.weights.rotation = frame.weights.stretch =
      frame.weights.translation = {Falloff::Cutoff, 2.0, Normalisation::Linear, {}};
  EXPECT_LT(position_deviation(frame, random_points(random, 4001)), kTolerance) << name_of(GetParam());

  volatile float tiny = std::numeric_limits<float>::min(), quarter = 0.25f;
  EXPECT_GT(tiny * quarter, 0.0f) << "the caller's thread was left flushing denormals";
}

TEST_P(SimdDeformerTest, OtherModesTakeTheReference) {
  RandomGeometry random(10);
  DeformFrame frame = random_lie_frame(random, 4);
  frame.blend = BlendMode::Linear;
  for (BlendProbe& p : frame.probes) p = prepare_blend_probe(BlendMode::Linear, p.parameters, "p");
  EXPECT_FALSE(simd::SimdDeformer::blends(BlendMode::Linear));
  const std::vector<double> rest = random_points(random, 100);
  std::vector<double> expected(rest.size()), actual(rest.size());
  deform_points(frame, {rest, expected, {}, {}, {}});
  simd::SimdDeformer(GetParam()).deform_points(frame, {rest, actual, {}, {}, {}});
  EXPECT_EQ(actual, expected);
}

// --- the probe grid (cutoff and curve weights, >= 32 probes) ------------------------------

// A jittered lattice of side^3 probes, spacing 1 from `offset`, with radii in [1.1, 1.4]:
// about 8 probes reach a point inside it.
DeformFrame lattice_lie_frame(RandomGeometry& random, int side, const Vec3& offset = Vec3::Zero()) {
  DeformFrame frame;
  frame.blend = BlendMode::Lie;
  for (int i = 0; i < side; ++i) {
    for (int j = 0; j < side; ++j) {
      for (int k = 0; k < side; ++k) {
        Mat4 rest = random.frame(0.3);
        rest.topRightCorner<3, 1>() += offset + Vec3(i, j, k);
        const ProbeParameters p = parametrise(rest, random.pose_of(rest, 3.0));
        frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
        frame.weight_probes.push_back({p.centre, random.uniform(1.1, 1.4), random.uniform(0.5, 1.5)});
      }
    }
  }
  return frame;
}

// n points in offset + [lo, hi]³.
std::vector<double> points_in(RandomGeometry& random, std::size_t n, double lo, double hi,
                              const Vec3& offset = Vec3::Zero()) {
  std::vector<double> xyz(3 * n);
  for (std::size_t i = 0; i < xyz.size(); ++i) xyz[i] = offset[static_cast<int>(i % 3)] + random.uniform(lo, hi);
  return xyz;
}

constexpr int kLatticeSide = 13;  // 2197 probes
const std::vector<std::pair<double, double>> kGridCurve = {{0.0, 1.0}, {0.4, 0.7}, {0.8, 0.1}, {1.0, 0.0}, {1.5, 0.0}};

// Cutoff (p = 2 and 1.5) and a curve, with linear, cap and none: the grid's blocks see only
// the probes near them, and match the reference (itself on its own grid). 5000 points: more
// than one chunk, not a multiple of the block; some outside the lattice's reach.
TEST_P(SimdDeformerTest, GridMatchesTheReference) {
  RandomGeometry random(21);
  const DeformFrame lattice = lattice_lie_frame(random, kLatticeSide);
  const std::vector<double> rest = points_in(random, 5003, -1.0, kLatticeSide);
  for (Falloff falloff : {Falloff::Cutoff, Falloff::Curve}) {
    for (double power : {2.0, 1.5}) {
      if (falloff == Falloff::Curve && power != 2.0) continue;
      for (Normalisation normalisation : {Normalisation::Linear, Normalisation::Cap, Normalisation::None}) {
        DeformFrame frame = lattice;
        const WeightSettings settings{
            falloff, power, normalisation,
            falloff == Falloff::Curve ? kGridCurve : std::vector<std::pair<double, double>>{}};
        frame.weights.rotation = frame.weights.stretch = frame.weights.translation = settings;
        EXPECT_LT(position_deviation(frame, rest), kTolerance)
            << name_of(GetParam()) << " " << falloff_name(falloff) << " p=" << power << " "
            << normalisation_name(normalisation);
      }
    }
  }
}

// Three bounded ramps weighted apart, the mask and the envelope, vectors and normals.
TEST_P(SimdDeformerTest, GridSeparateRampsMaskVectorsNormals) {
  RandomGeometry random(22);
  DeformFrame frame = lattice_lie_frame(random, kLatticeSide, Vec3(1e5, -3e4, 2e5));
  // Linear normalisation of a float cutoff amplifies rounding where every weight is near the
  // edge of its reach (the lattice's rim): about 5e-6 in J there, with or without the grid.
  // Cap keeps J's ramps well conditioned; translation takes linear (positions are held to
  // the extent, which absorbs it).
  frame.weights.rotation = {Falloff::Cutoff, 2.0, Normalisation::Cap, {}};
  frame.weights.stretch = {Falloff::Curve, 2.0, Normalisation::Cap, kGridCurve};
  frame.weights.translation = {Falloff::Cutoff, 1.5, Normalisation::Linear, {}};
  frame.weights.envelope = 0.8;
  ASSERT_FALSE(frame.weights.components_equal());
  const std::size_t n = 3001;
  const std::vector<double> rest = points_in(random, n, -1.0, kLatticeSide, Vec3(1e5, -3e4, 2e5));
  std::vector<double> mask(n), vectors(3 * n);
  for (double& m : mask) m = random.uniform(-0.3, 1.3);
  for (double& v : vectors) v = random.uniform(-3.0, 3.0);
  const std::vector<double> normals = random_normals(random, n);
  std::vector<double> v_expected = vectors, n_expected = normals, v_actual = vectors, n_actual = normals;
  std::vector<double> expected(3 * n), actual(3 * n);
  deform_points(frame, {rest, expected, mask, {v_expected}, {n_expected}});
  simd::SimdDeformer(GetParam()).deform_points(frame, {rest, actual, mask, {v_actual}, {n_actual}});
  EXPECT_LT(largest_deviation(actual, expected, std::max(diagonal(rest), diagonal(expected))), kTolerance);
  EXPECT_LT(largest_relative(v_actual, v_expected), kTolerance);
  EXPECT_LT(largest_relative(n_actual, n_expected), kTolerance);
  expect_lengths_kept(n_actual, normals);
}

// Points outside every sphere of reach (inside the grid's box and far outside it) keep their
// bytes, in between points that move.
TEST_P(SimdDeformerTest, GridPointsOutOfReachAreUnchanged) {
  RandomGeometry random(23);
  DeformFrame frame = lattice_lie_frame(random, kLatticeSide);
  frame.weights.rotation = frame.weights.stretch =
      frame.weights.translation = {Falloff::Cutoff, 2.0, Normalisation::Linear, {}};
  // Shrink the probes of the lattice's middle: a hole of no reach around (6, 6, 6).
  for (WeightProbe& p : frame.weight_probes) {
    if ((p.centre - Vec3(6.0, 6.0, 6.0)).norm() < 4.0) p.radius = 0.05;
  }
  const std::size_t n = 2000;
  std::vector<double> rest = points_in(random, n, -1.0, kLatticeSide);
  std::vector<std::size_t> unreached;
  for (std::size_t i = 0; i < n; i += 3) {
    const Vec3 x = i % 2 == 0 ? Vec3(Vec3(6.0, 6.0, 6.0) + 0.5 * random.unit_vector())
                              : Vec3(Vec3(1e3, -2e3, 500.0) + random.vector(1.0));
    for (int k = 0; k < 3; ++k) rest[3 * i + k] = x[k];
    const bool reached = std::any_of(frame.weight_probes.begin(), frame.weight_probes.end(),
                                     [&](const WeightProbe& p) { return (x - p.centre).norm() < 1.01 * p.radius; });
    if (!reached) unreached.push_back(i);
  }
  ASSERT_GT(unreached.size(), n / 4);
  EXPECT_LT(position_deviation(frame, rest), kTolerance) << name_of(GetParam());
  std::vector<double> moved(rest.size());
  simd::SimdDeformer(GetParam()).deform_points(frame, {rest, moved, {}, {}, {}});
  for (const std::size_t i : unreached) {
    for (int k = 0; k < 3; ++k) ASSERT_EQ(moved[3 * i + k], rest[3 * i + k]) << name_of(GetParam()) << " point " << i;
  }
}

// The grid forced on a small rig (8 probes, below the automatic threshold) and brute force
// forced on the lattice: both as the reference.
TEST_P(SimdDeformerTest, ForcedGridAndForcedBruteForce) {
  RandomGeometry random(25);
  DeformFrame small = random_lie_frame(random, 8);
  small.weights.rotation = small.weights.stretch =
      small.weights.translation = {Falloff::Cutoff, 2.0, Normalisation::Linear, {}};
  DeformFrame lattice = lattice_lie_frame(random, 6);
  lattice.weights = small.weights;
  for (const auto& [frame, rest] :
       {std::pair{&small, random_points(random, 1001)}, std::pair{&lattice, points_in(random, 1001, -1.0, 6.0)}}) {
    std::vector<double> expected(rest.size());
    deform_points(*frame, {rest, expected, {}, {}, {}});
    const double scale = std::max(diagonal(rest), diagonal(expected));
    for (const detail::ProbeSearch search : {detail::ProbeSearch::Grid, detail::ProbeSearch::BruteForce}) {
      std::vector<double> actual(rest.size());
      simd::SimdDeformer(GetParam(), search).deform_points(*frame, {rest, actual, {}, {}, {}});
      EXPECT_LT(largest_deviation(actual, expected, scale), kTolerance)
          << name_of(GetParam()) << " probes=" << frame->probes.size()
          << " grid=" << (search == detail::ProbeSearch::Grid);
    }
  }
}

// One deformer, frame after frame: the grid order and the probe grid it keeps from the
// last call (sorted again only where some point's key changed, deform/grid_order.hpp;
// built again only where a sphere moved, weights/kept_probe_grid.hpp) give, bit for bit,
// what a fresh deformer gives. The clouds: A, A again, A with two points swapped (their
// keys changed), that nudged by 1e-9; the rig's spheres moved for the last three calls but
// one.
TEST_P(SimdDeformerTest, GridFramesMatchAFreshDeformer) {
  RandomGeometry random(26);
  DeformFrame frame = lattice_lie_frame(random, kLatticeSide);
  frame.weights.rotation = frame.weights.stretch =
      frame.weights.translation = {Falloff::Cutoff, 2.0, Normalisation::Linear, {}};
  DeformFrame moved = frame;
  for (WeightProbe& p : moved.weight_probes) p.centre += Vec3(0.05, 0.0, -0.03);
  const std::vector<double> a = points_in(random, 6000, -1.0, kLatticeSide);
  std::vector<double> swapped = a;
  std::swap_ranges(swapped.begin(), swapped.begin() + 3, swapped.end() - 3);
  std::vector<double> nudged = swapped;
  for (double& x : nudged) x += 1e-9;
  const simd::SimdDeformer kept(GetParam());
  const std::array<std::pair<const DeformFrame*, const std::vector<double>*>, 6> calls = {
      std::pair{&frame, &a},       std::pair{&frame, &a},      std::pair{&frame, &swapped},
      std::pair{&moved, &swapped}, std::pair{&moved, &nudged}, std::pair{&frame, &a}};
  for (std::size_t f = 0; f < calls.size(); ++f) {
    const auto& [rig, rest] = calls[f];
    std::vector<double> expected(rest->size()), actual(rest->size());
    simd::SimdDeformer(GetParam()).deform_points(*rig, {*rest, expected, {}, {}, {}});
    kept.deform_points(*rig, {*rest, actual, {}, {}, {}});
    EXPECT_EQ(actual, expected) << name_of(GetParam()) << " call " << f;
  }
}

// --velocity-from-motion with a grid for each frame: the probes move between them, their
// spheres with them (two grids) or not (one grid, blocks inside one cell).
TEST_P(SimdDeformerTest, GridMotionVelocity) {
  for (const bool spheres_move : {true, false}) {
    RandomGeometry random(24);
    DeformFrame before = lattice_lie_frame(random, kLatticeSide);
    RandomGeometry same(24);
    DeformFrame after = lattice_lie_frame(same, kLatticeSide);
    for (DeformFrame* frame : {&before, &after}) {
      frame->weights.rotation = frame->weights.stretch =
          frame->weights.translation = {Falloff::Curve, 2.0, Normalisation::Linear, kGridCurve};
    }
    for (BlendProbe& p : after.probes) p.parameters.displacement += Vec3(0.01, -0.02, 0.005);
    if (spheres_move) {
      for (WeightProbe& p : after.weight_probes) p.centre += Vec3(0.05, 0.0, -0.03);
    }
    const std::size_t n = 4500;
    const std::vector<double> rest = points_in(random, n, -1.0, kLatticeSide);
    std::vector<double> mask(n);
    for (double& m : mask) m = random.uniform(0.0, 1.0);
    std::vector<double> expected(3 * n, 1.0), actual(3 * n, 1.0);
    const double fps = 24.0;
    add_motion_velocity(before, after, fps, rest, mask, expected);
    simd::SimdDeformer(GetParam()).add_motion_velocity(before, after, fps, rest, mask, actual);
    EXPECT_LT(largest_deviation(actual, expected, fps * diagonal(rest)), kTolerance)
        << name_of(GetParam()) << (spheres_move ? ", spheres moved" : ", spheres still");
  }
}

INSTANTIATE_TEST_SUITE_P(SupportedIsas, SimdDeformerTest,
                         ::testing::ValuesIn(simd::detail::supported_isas().begin(),
                                             simd::detail::supported_isas().end()),
                         [](const ::testing::TestParamInfo<Isa>& param) { return name_of(param.param); });

// Baseline runs everywhere; the best is what the description names.
TEST(SimdIsa, BaselineIsAlwaysSupportedAndTheBestIsDescribed) {
  EXPECT_TRUE(simd::isa_supported(Isa::Baseline));
  EXPECT_TRUE(simd::isa_supported(simd::best_isa()));
  const std::string description = simd::SimdDeformer().description();
  EXPECT_EQ(description.rfind("simd (" + name_of(simd::best_isa()) + ", ", 0), 0u) << description;
}

}  // namespace
}  // namespace probedeform
