#include "math/so3.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using testing::RandomGeometry;
using testing::relative_error;
constexpr double kPi = std::numbers::pi;

TEST(Skew, IsTheCrossProduct) {
  const Vec3 w(1, 2, 3), v(-4, 0.5, 2);
  EXPECT_LT((skew(w) * v - w.cross(v)).norm(), 1e-15);
}

// Rodrigues against the independent matrix exponential of [ω]x, at the angles where the
// closed form is delicate: 0, 1e-8 (series branch), just below π, π, and several turns.
TEST(ExpSo3, MatchesMatrixExponential) {
  RandomGeometry random(1);
  for (double angle : {0.0, 1e-8, 1e-4, 0.5, kPi - 1e-8, kPi, 3.0 * kPi + 0.2}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Vec3 omega = random.unit_vector() * angle;
      const Mat3 expected = skew(omega).exp();
      EXPECT_LT(relative_error(exp_so3(omega), expected), 1e-14) << "angle " << angle;
    }
  }
}

TEST(ExpSo3, IsARotation) {
  RandomGeometry random(2);
  for (int trial = 0; trial < 100; ++trial) {
    const Mat3 r = exp_so3(random.vector(10.0));
    EXPECT_LT((r.transpose() * r - Mat3::Identity()).norm(), 1e-14);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-14);
  }
}

// log ∘ exp is the identity on the principal ball |ω| < π, including tiny angles.
TEST(LogSo3, InvertsExpInsideThePrincipalBall) {
  RandomGeometry random(3);
  for (double angle : {0.0, 1e-12, 1e-8, 1e-3, 1.0, 2.5, kPi - 1e-6, kPi - 1e-8}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Vec3 omega = random.unit_vector() * angle;
      const double tolerance = angle > kPi - 1e-5 ? 1e-7 : 1e-13;  // log is ill-conditioned at π
      EXPECT_LT((log_so3(exp_so3(omega)) - omega).norm(), tolerance) << "angle " << angle;
    }
  }
}

// At exactly π both ±axis are logs: the result must at least exponentiate back to R.
TEST(LogSo3, HalfTurnExponentiatesBack) {
  RandomGeometry random(4);
  for (int trial = 0; trial < 20; ++trial) {
    const Mat3 r = exp_so3(random.unit_vector() * kPi);
    const Vec3 omega = log_so3(r);
    EXPECT_NEAR(omega.norm(), kPi, 1e-7);
    EXPECT_LT((exp_so3(omega) - r).norm(), 1e-12);
  }
}

// Against the independent principal matrix log (real part: the log of a rotation is skew).
TEST(LogSo3, MatchesMatrixLogarithm) {
  RandomGeometry random(5);
  for (int trial = 0; trial < 50; ++trial) {
    const Mat3 r = random.rotation(kPi - 1e-3);
    const Mat3 log = r.log();
    const Vec3 expected(log(2, 1), log(0, 2), log(1, 0));
    EXPECT_LT((log_so3(r) - expected).norm(), 1e-11);
  }
}

// 720 degrees stays two full turns when stated: the log nearest 4π·z is 4π·z, not 0.
TEST(LogSo3Near, KeepsWholeTurns) {
  const Vec3 z = Vec3::UnitZ();
  EXPECT_LT((log_so3_near(exp_so3(4 * kPi * z), 4 * kPi * z) - 4 * kPi * z).norm(), 1e-12);
  EXPECT_LT((log_so3_near(exp_so3(2 * kPi * z), 2 * kPi * z) - 2 * kPi * z).norm(), 1e-12);
  // 540 degrees: principal angle π, the branch 3π.
  EXPECT_LT((log_so3_near(exp_so3(3 * kPi * z), 3 * kPi * z) - 3 * kPi * z).norm(), 1e-7);
  // -400 degrees: the principal log is -40 degrees, the stated one -400.
  const Vec3 minus400 = -400.0 * kPi / 180.0 * z;
  EXPECT_LT((log_so3_near(exp_so3(minus400), minus400) - minus400).norm(), 1e-12);
}

// Continuity: the log nearest the previous key's ω follows the rotation past π.
TEST(LogSo3Near, FollowsAPreviousRotationVector) {
  RandomGeometry random(6);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 axis = random.unit_vector();
    const double angle = random.uniform(-20.0, 20.0);
    const Vec3 previous = axis * (angle - 0.3);
    const Vec3 omega = log_so3_near(exp_so3(axis * angle), previous);
    EXPECT_LT((omega - axis * angle).norm(), 1e-9) << angle;
  }
}

TEST(LogSo3Near, IdentityFarFromWholeTurnsIsZero) {
  EXPECT_EQ(log_so3_near(Mat3::Identity(), Vec3(0.5, 0, 0)), Vec3::Zero());
}

}  // namespace
}  // namespace probedeform
