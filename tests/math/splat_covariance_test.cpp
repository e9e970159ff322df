#include "math/splat_covariance.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using testing::RandomGeometry;

// Σ computed in the test from its definition, with Eigen's quaternion: R(q/|q|) diag(e^2s) Rᵀ.
Mat3 covariance(const SplatShape& splat) {
  const Vec4& q = splat.rotation;
  const Mat3 r = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  const Vec3 variance(std::exp(2 * splat.log_scale[0]), std::exp(2 * splat.log_scale[1]),
                      std::exp(2 * splat.log_scale[2]));
  return r * variance.asDiagonal() * r.transpose();
}

double relative(const Mat3& a, const Mat3& b) { return (a - b).norm() / b.norm(); }

SplatShape random_splat(RandomGeometry& random, double lo = -5.0, double hi = 1.0) {
  SplatShape splat;
  splat.log_scale = Vec3(random.uniform(lo, hi), random.uniform(lo, hi), random.uniform(lo, hi));
  // Unnormalised, as 3DGS stores rot_0..3 (it normalises when it renders).
  const Eigen::Quaterniond q(random.rotation());
  splat.rotation = Vec4(q.w(), q.x(), q.y(), q.z()) * random.uniform(0.05, 20.0);
  if (random.uniform(0, 1) < 0.5) splat.rotation = -splat.rotation;
  return splat;
}

Vec3 sorted(Vec3 v) {
  std::sort(v.data(), v.data() + 3);
  return v;
}

// The output is a valid splat: unit rot' with w >= 0 (the rotation's sign fixed as math.md
// says), finite scales.
void expect_valid(const SplatShape& out) {
  EXPECT_NEAR(out.rotation.norm(), 1.0, 1e-15);
  EXPECT_GE(out.rotation[0], 0.0);
  EXPECT_TRUE(out.log_scale.allFinite());
}

// Σ' = J Σ Jᵀ, compared as matrices (scale'/rot' are ambiguous: order and signs of axes),
// for random J (turns, stretches, shears, det > 0) and unnormalised input rot.
TEST(DeformSplatShape, CovarianceIsJSigmaJt) {
  RandomGeometry random(41);
  for (int trial = 0; trial < 500; ++trial) {
    const Mat3 j = random.rotation() * random.stretch(0.2, 5.0) * random.rotation();
    const SplatShape splat = random_splat(random);
    const SplatShape out = deform_splat_shape(j, splat);
    expect_valid(out);
    const Mat3 expected = j * covariance(splat) * j.transpose();
    EXPECT_LT(relative(covariance(out), expected), 1e-14);
    // splat_covariance agrees with the test's own Σ.
    EXPECT_LT(relative(splat_covariance(splat), covariance(splat)), 4e-15);
  }
}

// J = I exactly (a rig that only translates): scale and rot come back bit for bit, even
// unnormalised and with w < 0.
TEST(DeformSplatShape, IdentityKeepsEveryBit) {
  RandomGeometry random(42);
  for (int trial = 0; trial < 20; ++trial) {
    const SplatShape splat = random_splat(random);
    const SplatShape out = deform_splat_shape(Mat3::Identity(), splat);
    EXPECT_EQ(std::memcmp(out.log_scale.data(), splat.log_scale.data(), sizeof(double) * 3), 0);
    EXPECT_EQ(std::memcmp(out.rotation.data(), splat.rotation.data(), sizeof(double) * 4), 0);
  }
}

// A turn J only turns the splat: its scales are the input's (up to order), to a relative
// accuracy of rounding even for splats a million times thinner than wide, where an
// eigen-decomposition of the formed Σ' would know the thin axis only to ε·10¹² ≈ 1e-4.
// For distinct scales the order itself is kept (no axis swap between frames).
TEST(DeformSplatShape, RotationKeepsScalesEvenForThinSplats) {
  RandomGeometry random(43);
  for (int trial = 0; trial < 200; ++trial) {
    const Mat3 j = random.rotation();
    SplatShape splat = random_splat(random);
    if (trial % 2 == 1) splat.log_scale = Vec3(-14.0, 0.3, -0.5);  // σ 8e-7, 1.35, 0.6
    const SplatShape out = deform_splat_shape(j, splat);
    expect_valid(out);
    EXPECT_LT((sorted(out.log_scale) - sorted(splat.log_scale)).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT((out.log_scale - splat.log_scale).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT(relative(covariance(out), j * covariance(splat) * j.transpose()), 1e-14);
  }
}

// Axis-aligned stretch of an axis-aligned thin splat, turned before and after: J = R2 K R1ᵀ
// with R1 the splat's own rotation gives Σ' = R2 diag(k² σ²) R2ᵀ, so the scales are known
// in closed form, log k + log σ, and must come out to rounding.
TEST(DeformSplatShape, StretchOfAThinSplatIsExactInLogScale) {
  RandomGeometry random(44);
  for (int trial = 0; trial < 200; ++trial) {
    SplatShape splat = random_splat(random);
    splat.log_scale = Vec3(random.uniform(-16.0, -10.0), random.uniform(-2, 1), random.uniform(-2, 1));
    const Vec4& q = splat.rotation;
    const Mat3 r1 = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    const Vec3 k(random.uniform(0.1, 10), random.uniform(0.1, 10), random.uniform(0.1, 10));
    const Mat3 j = random.rotation() * k.asDiagonal() * r1.transpose();
    const SplatShape out = deform_splat_shape(j, splat);
    const Vec3 expected = splat.log_scale + k.array().log().matrix();
    EXPECT_LT((sorted(out.log_scale) - sorted(expected)).cwiseAbs().maxCoeff(), 1e-13);
  }
}

// Repeated eigenvalues: a round splat, and one with two equal axes, under turns and
// stretches; any axes are right there, but Σ' must be, with no NaN.
TEST(DeformSplatShape, RepeatedScalesAreHandled) {
  RandomGeometry random(45);
  for (int trial = 0; trial < 100; ++trial) {
    SplatShape splat = random_splat(random);
    const double s = random.uniform(-3, 1);
    splat.log_scale = trial % 2 == 0 ? Vec3(s, s, s) : Vec3(s, s, s - 1.0);
    for (const Mat3& j : {random.rotation(), Mat3(random.rotation() * random.stretch(0.5, 2.0)),
                          Mat3(Vec3(2.0, 2.0, 0.5).asDiagonal())}) {
      const SplatShape out = deform_splat_shape(j, splat);
      expect_valid(out);
      EXPECT_LT(relative(covariance(out), j * covariance(splat) * j.transpose()), 1e-14);
    }
  }
}

// A singular J (a flattening) gives a flat splat: scale' -inf on the lost axis, rot' still a
// unit quaternion, Σ' still J Σ Jᵀ. The zero quaternion counts as the identity rotation.
TEST(DeformSplatShape, DegenerateInputsStayDefined) {
  RandomGeometry random(46);
  for (int trial = 0; trial < 50; ++trial) {
    const Mat3 flatten = random.rotation() * Vec3(1.5, 0.7, 0.0).asDiagonal() * random.rotation();
    const SplatShape splat = random_splat(random);
    const SplatShape out = deform_splat_shape(flatten, splat);
    EXPECT_NEAR(out.rotation.norm(), 1.0, 1e-15);
    EXPECT_EQ(std::count(out.log_scale.data(), out.log_scale.data() + 3, -std::numeric_limits<double>::infinity()) +
                  std::count_if(out.log_scale.data(), out.log_scale.data() + 3, [](double s) { return s < -30.0; }),
              1);
    const Mat3 expected = flatten * covariance(splat) * flatten.transpose();
    EXPECT_LT(relative(covariance(out), expected), 1e-14);
  }
  SplatShape zero_rotation;
  zero_rotation.log_scale = Vec3(0.1, -1.0, 0.5);
  zero_rotation.rotation = Vec4::Zero();
  const Mat3 j = random.rotation() * random.stretch();
  const Mat3 sigma = Vec3(std::exp(0.2), std::exp(-2.0), std::exp(1.0)).asDiagonal();
  EXPECT_LT(relative(splat_covariance(zero_rotation), sigma), 1e-15);
  EXPECT_LT(relative(covariance(deform_splat_shape(j, zero_rotation)), j * sigma * j.transpose()), 1e-14);
}

// The float template (for the simd/GPU paths): Σ' to float precision, and the thin axis of
// a splat 1e4 times thinner than wide to float precision in log scale (a float
// eigen-decomposition of Σ' would lose it entirely: ε_f · 1e8 > 1).
TEST(DeformSplatShape, FloatVersionKeepsThinAxes) {
  RandomGeometry random(47);
  for (int trial = 0; trial < 200; ++trial) {
    const Mat3 j = random.rotation() * random.stretch(0.3, 3.0);
    SplatShape splat = random_splat(random);
    if (trial % 2 == 1) splat.log_scale = Vec3(-9.0, 0.2, -0.3);
    detail::Mat3Of<float> jf;
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) jf[i][k] = static_cast<float>(j(i, k));
    }
    const SplatShapeOf<float> in = {{static_cast<float>(splat.log_scale[0]), static_cast<float>(splat.log_scale[1]),
                                     static_cast<float>(splat.log_scale[2])},
                                    {static_cast<float>(splat.rotation[0]), static_cast<float>(splat.rotation[1]),
                                     static_cast<float>(splat.rotation[2]), static_cast<float>(splat.rotation[3])}};
    const SplatShapeOf<float> out_f = deform_splat_shape(jf, in);
    SplatShape out;
    out.log_scale = Vec3(out_f.log_scale[0], out_f.log_scale[1], out_f.log_scale[2]);
    out.rotation = Vec4(out_f.rotation.w, out_f.rotation.x, out_f.rotation.y, out_f.rotation.z);
    // The double reference from the same (float-rounded) inputs.
    Mat3 j_rounded;
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) j_rounded(i, k) = jf[i][k];
    }
    SplatShape rounded;
    rounded.log_scale = Vec3(in.log_scale[0], in.log_scale[1], in.log_scale[2]);
    rounded.rotation = Vec4(in.rotation.w, in.rotation.x, in.rotation.y, in.rotation.z);
    const Mat3 expected = j_rounded * covariance(rounded) * j_rounded.transpose();
    EXPECT_LT(relative(covariance(out), expected), 2e-6);
    const SplatShape reference = deform_splat_shape(j_rounded, rounded);
    EXPECT_LT((sorted(out.log_scale) - sorted(reference.log_scale)).cwiseAbs().maxCoeff(), 2e-6);
  }
}

}  // namespace
}  // namespace probedeform
