// J and R_J from the native float backend (PointBuffers' linear_maps and rotations;
// simd/simd_jacobian_kernel.inc) against the double reference (deform_isolated), which the
// attribute rules took before, on seeded random rigs, with every instruction set this
// machine runs forced in turn.
//
// Tolerance: float32 rounds at 6e-8 and the blend's closed forms (sincos, acos, exp, expm1)
// lose a few dozen ULP; the blended angle itself is a float, so a rotation vector of 4π
// (two full turns) carries an absolute error of about 1e-6 rad. Each matrix is compared in
// the Frobenius norm, relative to its own size (at least 1).
#include "simd/simd_deformer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "deform/point_isolation.hpp"
#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using simd::Isa;
using testing::RandomGeometry;

constexpr double kTolerance = 4e-6;

WeightSettings ramp(Falloff falloff, double power, Normalisation normalisation = Normalisation::Linear) {
  WeightSettings settings;
  settings.falloff = falloff;
  settings.power = power;
  settings.normalisation = normalisation;
  return settings;
}

Mat3 rows_at(const std::vector<double>& rows, std::size_t i) {
  Mat3 m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = rows[9 * i + static_cast<std::size_t>(3 * r + c)];
  }
  return m;
}

// One probe of the lie blend with parameters of our own choosing: rotation vector
// `angle` · axis (any branch, 720 degrees included), log-stretch y (symmetric), a
// displacement.
void add_probe(DeformFrame& frame, RandomGeometry& random, double angle, const Mat3& y, double radius) {
  ProbeParameters p;
  p.omega = angle * random.unit_vector();
  p.log_stretch = y;
  p.displacement = random.vector(0.5);
  p.centre = random.vector(1.5);
  frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
  frame.weight_probes.push_back({p.centre, radius, random.uniform(0.5, 1.5)});
}

// A symmetric log-stretch with eigenvalues in [-spread, spread]: scales and shears
// (a stretch along turned axes).
Mat3 random_log_stretch(RandomGeometry& random, double spread) {
  const Mat3 q = random.rotation();
  const Vec3 d(random.uniform(-spread, spread), random.uniform(-spread, spread), random.uniform(-spread, spread));
  return q * d.asDiagonal() * q.transpose();
}

// n points in [-2, 2]³, the first few on probe centres (the inverse falloff's on-centre rule).
std::vector<double> random_points(RandomGeometry& random, const DeformFrame& frame, std::size_t n) {
  std::vector<double> xyz(3 * n);
  for (double& v : xyz) v = random.uniform(-2.0, 2.0);
  for (std::size_t i = 0; i < std::min(frame.weight_probes.size(), n / 8); ++i) {
    for (int k = 0; k < 3; ++k) xyz[3 * i + static_cast<std::size_t>(k)] = frame.weight_probes[i].centre(k);
  }
  return xyz;
}

struct Maps {
  std::vector<double> positions, linear, rotations;
};

Maps reference_maps(const DeformFrame& frame, const std::vector<double>& rest, const std::vector<double>& mask) {
  const std::size_t n = rest.size() / 3;
  Maps maps{std::vector<double>(3 * n), std::vector<double>(9 * n), std::vector<double>(9 * n)};
  (void)deform_isolated(frame, {rest, maps.positions, mask, {}, {}, maps.linear, maps.rotations});
  return maps;
}

std::string name_of(Isa isa) { return std::string(simd::isa_name(isa)); }

class SimdJacobianTest : public ::testing::TestWithParam<Isa> {
 protected:
  Maps simd_maps(const DeformFrame& frame, const std::vector<double>& rest, const std::vector<double>& mask,
                 detail::ProbeSearch search = detail::ProbeSearch::Automatic) const {
    const std::size_t n = rest.size() / 3;
    // Filled with NaN: every entry must be written.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    Maps maps{std::vector<double>(3 * n), std::vector<double>(9 * n, nan), std::vector<double>(9 * n, nan)};
    (void)simd::SimdDeformer(GetParam(), search)
        .deform_points(frame, {rest, maps.positions, mask, {}, {}, maps.linear, maps.rotations});
    return maps;
  }

  // J and R_J of every point within kTolerance of the reference's, and each R_J a rotation.
  // Where weights are ill-conditioned (two spheres' edges, a point near a probe's centre: a
  // float rounding of the point moves the reference's own maps by more), a point may be
  // further off, by at most twice what the reference moves under such roundings; at most 1%
  // of the points.
  void expect_maps_match(const DeformFrame& frame, const std::vector<double>& rest, const std::vector<double>& mask,
                         const std::string& what, detail::ProbeSearch search = detail::ProbeSearch::Automatic) const {
    const Maps expected = reference_maps(frame, rest, mask);
    const Maps actual = simd_maps(frame, rest, mask, search);
    const std::size_t n = rest.size() / 3;
    std::size_t ill_conditioned = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Mat3 j = rows_at(actual.linear, i), r = rows_at(actual.rotations, i);
      const Mat3 j_ref = rows_at(expected.linear, i), r_ref = rows_at(expected.rotations, i);
      ASSERT_TRUE(j.allFinite() && r.allFinite()) << what << ", point " << i;
      const double orthogonality =
          std::max((r.transpose() * r - Mat3::Identity()).norm(), std::abs(r.determinant() - 1.0));
      EXPECT_LT(orthogonality, kTolerance) << what << " " << name_of(GetParam()) << ", point " << i;
      const double scale = std::max(1.0, j_ref.norm());
      const double error = std::max((j - j_ref).norm() / scale, (r - r_ref).norm());
      if (error < kTolerance) continue;
      ++ill_conditioned;
      EXPECT_LT(error, kTolerance + 2.0 * reference_spread(frame, rest, mask, i, j_ref, r_ref))
          << what << " " << name_of(GetParam()) << ", point " << i;
    }
    EXPECT_LE(ill_conditioned, n / 100) << what << " " << name_of(GetParam());
  }

  // How far the reference's J (relative to its size) and R_J move when point i is moved by
  // float's rounding of its coordinates (each by ±2^-23 of its size, at least 1): the corners
  // of that cube.
  static double reference_spread(const DeformFrame& frame, const std::vector<double>& rest,
                                 const std::vector<double>& mask, std::size_t i, const Mat3& j_ref, const Mat3& r_ref) {
    double spread = 0.0;
    for (int corner = 0; corner < 8; ++corner) {
      std::vector<double> x(rest.begin() + static_cast<std::ptrdiff_t>(3 * i),
                            rest.begin() + static_cast<std::ptrdiff_t>(3 * i + 3));
      for (int k = 0; k < 3; ++k) {
        double& v = x[static_cast<std::size_t>(k)];
        v += ((corner >> k & 1) != 0 ? 1.0 : -1.0) * 0x1p-23 * std::max(1.0, std::abs(v));
      }
      const Maps m = reference_maps(frame, x, mask.empty() ? mask : std::vector<double>{mask[i]});
      spread = std::max({spread, (rows_at(m.linear, 0) - j_ref).norm() / std::max(1.0, j_ref.norm()),
                         (rows_at(m.rotations, 0) - r_ref).norm()});
    }
    return spread;
  }
};

// Random rigs of the lie blend: turns up to 3 rad a probe (blends reach past π), stretches
// and shears, inverse weights of powers 2 and 3 and a cutoff, a point count that is not a
// multiple of the block.
TEST_P(SimdJacobianTest, RandomRigsMatchTheReference) {
  RandomGeometry random(31);
  for (int rig = 0; rig < 12; ++rig) {
    DeformFrame frame;
    const int probes = 1 + rig % 8;
    for (int i = 0; i < probes; ++i) {
      add_probe(frame, random, random.uniform(0.0, 3.0), random_log_stretch(random, 0.7), random.uniform(0.7, 2.5));
    }
    if (rig % 3 == 1)
      frame.weights.rotation = frame.weights.stretch = frame.weights.translation = ramp(Falloff::Inverse, 3.0);
    if (rig % 3 == 2)
      frame.weights.rotation = frame.weights.stretch = frame.weights.translation = ramp(Falloff::Cutoff, 2.0);
    expect_maps_match(frame, random_points(random, frame, 1000 + 37), {}, "rig " + std::to_string(rig));
  }
}

// A rotation vector whose length is near 0 (the series of exp_so3 below 1e-4 rad, and just
// above it), near π (either side of the principal branch's end), and 720 degrees (a rig's
// stated axis and angle: two full turns are the identity, and 710 or 730 degrees are 10
// degrees either way), a probe alone (J is its own map everywhere) and three blended.
TEST_P(SimdJacobianTest, AnglesNearZeroNearPiAndTwoTurns) {
  RandomGeometry random(32);
  const double pi = std::numbers::pi;
  const double degree = pi / 180.0;
  for (const double angle :
       {0.0, 3e-5, 9e-5, 2e-4, 1e-3, pi - 1e-4, pi, pi + 1e-4, 4.0 * pi, 710.0 * degree, 730.0 * degree}) {
    for (const int probes : {1, 3}) {
      DeformFrame frame;
      for (int i = 0; i < probes; ++i) add_probe(frame, random, angle, random_log_stretch(random, 0.3), 2.0);
      expect_maps_match(frame, random_points(random, frame, 333), {},
                        "angle " + std::to_string(angle) + ", " + std::to_string(probes) + " probes");
    }
  }
}

// Strong scales (eigenvalues e^±1.5), equal eigenvalues (a uniform scale: the confluent
// branch of exp_sym), and shears, with separate rotation, stretch and translation ramps.
TEST_P(SimdJacobianTest, ScalesShearsAndSeparateRamps) {
  RandomGeometry random(33);
  for (int rig = 0; rig < 6; ++rig) {
    DeformFrame frame;
    for (int i = 0; i < 4; ++i) {
      const Mat3 y =
          rig % 2 == 0 ? random_log_stretch(random, 1.5) : Mat3(random.uniform(-1.0, 1.0) * Mat3::Identity());
      add_probe(frame, random, random.uniform(0.0, 2.5), y, random.uniform(1.0, 3.0));
    }
    if (rig >= 3) {
      frame.weights.rotation = ramp(Falloff::Inverse, 2.0);
      frame.weights.stretch = ramp(Falloff::Cutoff, 1.5, Normalisation::Cap);
      frame.weights.translation = ramp(Falloff::Inverse, 3.0, Normalisation::None);
    }
    expect_maps_match(frame, random_points(random, frame, 517), {}, "rig " + std::to_string(rig));
  }
}

// A mask (values outside [0, 1] clamped, 0 the identity) and the envelope; a NaN mask value
// leaves its point alone: J and R_J the identity, as the reference gives.
TEST_P(SimdJacobianTest, MaskAndEnvelope) {
  RandomGeometry random(34);
  DeformFrame frame;
  for (int i = 0; i < 5; ++i) add_probe(frame, random, random.uniform(0.0, 3.0), random_log_stretch(random, 0.6), 2.0);
  frame.weights.envelope = 0.7;
  const std::vector<double> rest = random_points(random, frame, 700);
  std::vector<double> mask(rest.size() / 3);
  for (double& m : mask) m = random.uniform(-0.5, 1.5);
  mask[3] = 0.0;
  mask[40] = std::numeric_limits<double>::quiet_NaN();
  expect_maps_match(frame, rest, mask, "mask");
  const Maps actual = simd_maps(frame, rest, mask);
  for (const std::size_t i : {std::size_t{3}, std::size_t{40}}) {
    EXPECT_EQ(rows_at(actual.linear, i), Mat3::Identity()) << "point " << i;
    EXPECT_EQ(rows_at(actual.rotations, i), Mat3::Identity()) << "point " << i;
  }
}

// The probe grid (cutoff weights, a lattice of 125 probes): the maps are written at their
// points, not at the grid order's positions.
TEST_P(SimdJacobianTest, GridMatchesTheReference) {
  RandomGeometry random(35);
  DeformFrame frame;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      for (int k = 0; k < 5; ++k) {
        ProbeParameters p;
        p.omega = random.uniform(0.0, 3.0) * random.unit_vector();
        p.log_stretch = random_log_stretch(random, 0.5);
        p.displacement = random.vector(0.3);
        p.centre = Vec3(i, j, k) + random.vector(0.2);
        frame.probes.push_back(prepare_blend_probe(BlendMode::Lie, p, "p"));
        frame.weight_probes.push_back({p.centre, random.uniform(1.1, 1.4), 1.0});
      }
    }
  }
  frame.weights.rotation = frame.weights.stretch = frame.weights.translation = ramp(Falloff::Cutoff, 2.0);
  std::vector<double> rest(3 * 5003);
  for (double& v : rest) v = random.uniform(-1.0, 5.0);
  expect_maps_match(frame, rest, {}, "grid", detail::ProbeSearch::Grid);
  expect_maps_match(frame, rest, {}, "automatic");
}

// Points the kernel leaves alone: a NaN or infinite coordinate gets the identity (its values
// stay), a far one (beyond float's range of sensible coordinates) the reference's own maps,
// bit for bit; the others as ever.
TEST_P(SimdJacobianTest, PointsLeftAloneAndFarPoints) {
  RandomGeometry random(36);
  DeformFrame frame;
  for (int i = 0; i < 3; ++i) add_probe(frame, random, random.uniform(0.0, 3.0), random_log_stretch(random, 0.6), 2.0);
  std::vector<double> rest = random_points(random, frame, 100);
  rest[3 * 5] = std::numeric_limits<double>::quiet_NaN();
  rest[3 * 6 + 1] = std::numeric_limits<double>::infinity();
  rest[3 * 7 + 2] = 1e19;
  const Maps expected = reference_maps(frame, rest, {});
  const Maps actual = simd_maps(frame, rest, {});
  for (const std::size_t i : {std::size_t{5}, std::size_t{6}}) {
    EXPECT_EQ(rows_at(actual.linear, i), Mat3::Identity()) << "point " << i;
    EXPECT_EQ(rows_at(actual.rotations, i), Mat3::Identity()) << "point " << i;
  }
  EXPECT_EQ(rows_at(actual.linear, 7), rows_at(expected.linear, 7));
  EXPECT_EQ(rows_at(actual.rotations, 7), rows_at(expected.rotations, 7));
  EXPECT_LT((rows_at(actual.linear, 8) - rows_at(expected.linear, 8)).norm(), kTolerance);
}

// Asking for J and R_J changes nothing else: the same positions, vectors and normals, bit for
// bit; and either may be asked for alone.
TEST_P(SimdJacobianTest, MapsChangeNothingElseAndComeAlone) {
  RandomGeometry random(37);
  DeformFrame frame;
  for (int i = 0; i < 4; ++i) add_probe(frame, random, random.uniform(0.0, 3.0), random_log_stretch(random, 0.6), 2.0);
  const std::vector<double> rest = random_points(random, frame, 301);
  const std::vector<double> vectors = random.unit_vectors(301);
  const simd::SimdDeformer deformer(GetParam());
  std::vector<double> plain(rest.size()), plain_v = vectors, plain_n = vectors;
  (void)deformer.deform_points(frame, {rest, plain, {}, {plain_v}, {plain_n}});
  std::vector<double> with(rest.size()), with_v = vectors, with_n = vectors, linear(3 * rest.size()),
                                         rotations(3 * rest.size());
  (void)deformer.deform_points(frame, {rest, with, {}, {with_v}, {with_n}, linear, rotations});
  EXPECT_EQ(with, plain);
  EXPECT_EQ(with_v, plain_v);
  EXPECT_EQ(with_n, plain_n);
  std::vector<double> linear_alone(linear.size()), rotations_alone(rotations.size());
  (void)deformer.deform_points(frame, {rest, with, {}, {}, {}, linear_alone, {}});
  (void)deformer.deform_points(frame, {rest, with, {}, {}, {}, {}, rotations_alone});
  EXPECT_EQ(linear_alone, linear);
  EXPECT_EQ(rotations_alone, rotations);
  // J = R_J exp(Ȳ): R_Jᵀ J is symmetric positive definite.
  for (std::size_t i = 0; i < rest.size() / 3; ++i) {
    const Mat3 s = rows_at(rotations, i).transpose() * rows_at(linear, i);
    EXPECT_LT((s - s.transpose()).norm(), kTolerance * std::max(1.0, s.norm())) << "point " << i;
    EXPECT_GT(s.determinant(), 0.0) << "point " << i;
  }
}

// A rig at rest gives the identity exactly, so that every attribute keeps its bits.
TEST_P(SimdJacobianTest, StillRigGivesTheIdentityExactly) {
  RandomGeometry random(38);
  DeformFrame frame;
  for (int i = 0; i < 4; ++i) add_probe(frame, random, 0.0, Mat3::Zero(), 2.0);
  const std::vector<double> rest = random_points(random, frame, 200);
  const Maps actual = simd_maps(frame, rest, {});
  for (std::size_t i = 0; i < rest.size() / 3; ++i) {
    ASSERT_EQ(rows_at(actual.linear, i), Mat3::Identity()) << "point " << i;
    ASSERT_EQ(rows_at(actual.rotations, i), Mat3::Identity()) << "point " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(SupportedIsas, SimdJacobianTest,
                         ::testing::ValuesIn(simd::detail::supported_isas().begin(),
                                             simd::detail::supported_isas().end()),
                         [](const ::testing::TestParamInfo<Isa>& param) { return name_of(param.param); });

}  // namespace
}  // namespace probedeform
