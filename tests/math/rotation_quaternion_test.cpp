#include "math/rotation_quaternion.hpp"

#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using detail::QuatOf;
using testing::RandomGeometry;

Eigen::Quaterniond eigen(const QuatOf<double>& q) { return {q.w, q.x, q.y, q.z}; }

// q(R) against Eigen's own conversion (up to the sign, which ours fixes to w >= 0), over
// every branch of Shepperd's method: random rotations (mostly the trace branch), and half
// turns and near half turns about random and axis-aligned axes (tr R = -1: each diagonal
// branch in turn).
TEST(QuaternionOf, MatchesEigenOnEveryBranch) {
  RandomGeometry random(11);
  std::vector<Mat3> rotations;
  for (int trial = 0; trial < 200; ++trial) rotations.push_back(random.rotation());
  for (const Vec3& axis :
       {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(Vec3::UnitZ()), random.unit_vector(), random.unit_vector()}) {
    for (double angle : {std::numbers::pi, std::numbers::pi - 1e-9, std::numbers::pi - 0.3}) {
      rotations.push_back(Eigen::AngleAxisd(angle, axis).toRotationMatrix());
    }
  }
  for (const Mat3& r : rotations) {
    const QuatOf<double> q = detail::quaternion_of(detail::rows_of(r));
    Eigen::Quaterniond expected(r);
    if (expected.w() < 0.0) expected.coeffs() = -expected.coeffs();
    EXPECT_GE(q.w, 0.0);
    // At w = 0 both signs are w >= 0: compare up to sign there.
    const double difference =
        std::min((eigen(q).coeffs() - expected.coeffs()).norm(), (eigen(q).coeffs() + expected.coeffs()).norm());
    EXPECT_LT(difference, 1e-15);
    EXPECT_NEAR(detail::squared_norm(q), 1.0, 1e-15);
  }
}

// R(q) normalises: an unnormalised q gives the rotation of q/|q| (Eigen's), and the zero
// quaternion the identity (the 3DGS reference code's guarded normalisation).
TEST(RotationOf, NormalisesAndTakesZeroAsIdentity) {
  RandomGeometry random(12);
  for (int trial = 0; trial < 100; ++trial) {
    const Vec4 c(random.uniform(-3, 3), random.uniform(-3, 3), random.uniform(-3, 3), random.uniform(-3, 3));
    const Mat3 r = detail::matrix_of(detail::rotation_of(QuatOf<double>{c[0], c[1], c[2], c[3]}));
    const Mat3 expected = Eigen::Quaterniond(c[0], c[1], c[2], c[3]).normalized().toRotationMatrix();
    EXPECT_LT((r - expected).norm(), 2e-15);
  }
  const Mat3 zero = detail::matrix_of(detail::rotation_of(QuatOf<double>{0, 0, 0, 0}));
  EXPECT_EQ(zero, Mat3::Identity());
}

// Hamilton's convention: R(a ⊗ b) = R(a) R(b) (the other order would give R(b) R(a)).
TEST(HamiltonProduct, ComposesRotationsLeftToRight) {
  RandomGeometry random(13);
  for (int trial = 0; trial < 100; ++trial) {
    const Mat3 ra = random.rotation(), rb = random.rotation();
    const QuatOf<double> a = detail::quaternion_of(detail::rows_of(ra));
    const QuatOf<double> b = detail::quaternion_of(detail::rows_of(rb));
    const Mat3 product = detail::matrix_of(detail::rotation_of(detail::hamilton_product(a, b)));
    EXPECT_LT((product - ra * rb).norm(), 2e-15);
  }
}

}  // namespace
}  // namespace probedeform
