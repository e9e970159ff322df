// Tests for exp_se3 and log_se3. The independent reference for exp is the matrix
// exponential of the 4x4 twist [[ [ω]x, u ], [0, 0]] (Eigen's MatrixFunctions); for log,
// V(ω) read off that exponential and inverted numerically, and round trips.
#include "math/se3.hpp"
#include "util/seeded_random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <unsupported/Eigen/MatrixFunctions>

namespace probedeform {
namespace {

constexpr double kPi = std::numbers::pi;

Vec3 random_unit(SeededRandom& rng) {
  std::normal_distribution<double> gauss;
  return Vec3(gauss(rng), gauss(rng), gauss(rng)).normalized();
}

Vec3 random_vector(SeededRandom& rng, double scale) {
  std::normal_distribution<double> gauss;
  return scale * Vec3(gauss(rng), gauss(rng), gauss(rng));
}

Mat3 cross_matrix(const Vec3& w) {
  Mat3 k;
  k << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return k;
}

// The twist as a 4x4 matrix of se(3); exp_se3 must equal its matrix exponential.
Mat4 twist_matrix(const Twist& xi) {
  Mat4 m = Mat4::Zero();
  m.topLeftCorner<3, 3>() = cross_matrix(xi.omega);
  m.topRightCorner<3, 1>() = xi.u;
  return m;
}

// V(ω) by the reference exponential: the translation of exp([[ [ω]x, e_i ], [0, 0]]) is
// V(ω) e_i, column i of V.
Mat3 v_by_matrix_exp(const Vec3& omega) {
  Mat3 v;
  for (int i = 0; i < 3; ++i) {
    const Mat4 g = twist_matrix(Twist{omega, Vec3::Unit(i)}).exp();
    v.col(i) = g.topRightCorner<3, 1>();
  }
  return v;
}

TEST(ExpSe3, ZeroIsIdentity) {
  // exp(0) = I exactly: the se3 blend with all weights 0.
  EXPECT_EQ(exp_se3(Twist{}), Mat4::Identity());
}

TEST(ExpSe3, PureTranslationAndPureScrew) {
  // ω = 0: V = I, the motion is the translation u. ω ∥ u: a screw, whose translation is u
  // itself (V fixes the axis) whatever the angle.
  const Vec3 u(1.0, -2.0, 0.5);
  EXPECT_EQ(translation_part(exp_se3(Twist{Vec3::Zero(), u})), u);
  const Vec3 axis = Vec3(2.0, -1.0, 2.0) / 3.0;
  for (double angle : {1e-9, 0.05, 1.0, 2.0 * kPi, 7.0}) {
    const Mat4 g = exp_se3(Twist{angle * axis, 4.0 * axis});
    EXPECT_LT((translation_part(g) - 4.0 * axis).norm(), 1e-14) << angle;
  }
}

TEST(ExpSe3, MatchesMatrixExponentialOfTwist) {
  // exp_se3 is the matrix exponential of the twist, at every angle: below and across the
  // series threshold (0.1), at π, at 2π (V singular) and past it.
  SeededRandom rng(1);
  for (double angle : {0.0, 1e-9, 1e-4, 0.0999999, 0.1, 0.1000001, 1.0, kPi, 3 * kPi / 2, 2.0 * kPi, 9.0}) {
    for (int trial = 0; trial < 5; ++trial) {
      const Twist xi{angle * random_unit(rng), random_vector(rng, 3.0)};
      const Mat4 reference = twist_matrix(xi).exp();
      EXPECT_LT((exp_se3(xi) - reference).norm(), 1e-14 * (1.0 + xi.u.norm())) << angle;
      EXPECT_EQ(exp_se3(xi).row(3), Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0));
    }
  }
}

TEST(LogSe3, KeepsTheBranchGiven) {
  // ω is passed through untouched, so 3π/2 stays 3π/2 (not the principal -π/2).
  const Vec3 omega = 1.5 * kPi * Vec3(0.0, 0.6, 0.8);
  const auto xi = log_se3(omega, Vec3(1.0, 2.0, 3.0));
  ASSERT_TRUE(xi);
  EXPECT_EQ(xi->omega, omega);
}

TEST(LogSe3, NoRotationGivesTheTranslation) {
  // θ -> 0: V -> I, so u = t exactly at 0 and to first order (u = t - ½ ω × t) just above.
  const Vec3 t(3.0, -1.0, 2.0);
  EXPECT_EQ(log_se3(Vec3::Zero(), t)->u, t);
  const Vec3 omega(1e-9, -2e-9, 0.5e-9);
  EXPECT_LT((log_se3(omega, t)->u - (t - 0.5 * omega.cross(t))).norm(), 1e-17);
}

TEST(LogSe3, InvertsV) {
  // u = V(ω)^-1 t with V from the reference exponential and an LU solve, for angles across
  // (0, 2π) and past it. V^-1 has norm θ / (2 |sin(θ/2)|) (20 at θ = 6), which scales the
  // tolerance.
  SeededRandom rng(2);
  for (double angle : {1e-6, 0.05, 0.0999999, 0.1000001, 0.5, 2.0, kPi, 4.0, 6.0, 7.0, 11.0}) {
    const double inverse_norm = std::max(1.0, angle / (2.0 * std::abs(std::sin(0.5 * angle))));
    for (int trial = 0; trial < 5; ++trial) {
      const Vec3 omega = angle * random_unit(rng);
      const Vec3 t = random_vector(rng, 5.0);
      const auto xi = log_se3(omega, t);
      ASSERT_TRUE(xi) << angle;
      const Vec3 reference = v_by_matrix_exp(omega).partialPivLu().solve(t);
      EXPECT_LT((xi->u - reference).norm(), 2e-15 * (1.0 + angle) * inverse_norm * t.norm()) << angle;
    }
  }
}

TEST(LogSe3, RoundTripReproducesTheMotion) {
  // exp_se3(log_se3(ω, t)) = (exp_so3(ω), t) for random ω with |ω| < π (principal), and at
  // |ω| = 3π/2 (a branch rigs keep for continuity).
  SeededRandom rng(3);
  std::uniform_real_distribution<double> angle(0.0, kPi);
  for (int trial = 0; trial < 100; ++trial) {
    const double theta = trial < 90 ? angle(rng) : 1.5 * kPi;
    const Vec3 omega = theta * random_unit(rng);
    const Vec3 t = random_vector(rng, 10.0);
    const auto xi = log_se3(omega, t);
    ASSERT_TRUE(xi);
    const Mat4 g = exp_se3(*xi);
    EXPECT_LT((translation_part(g) - t).norm(), 1e-13 * (1.0 + t.norm())) << theta;
    const Mat3 rotation = Eigen::AngleAxisd(theta, omega.normalized()).toRotationMatrix();
    EXPECT_LT((linear_part(g) - rotation).norm(), 1e-14) << theta;
  }
}

TEST(LogSe3, BranchesGiveDifferentScrewsForTheSameMotion) {
  // n·3π/2 and -n·π/2 are the same rotation; their logs differ (different u), yet both
  // exponentiate to the same rigid motion. Blending them would differ: why the branch
  // matters.
  const Vec3 n = Vec3(1.0, -2.0, 2.0) / 3.0;
  const Vec3 t(0.5, 1.5, -2.0);
  const auto long_way = log_se3(1.5 * kPi * n, t);
  const auto short_way = log_se3(-0.5 * kPi * n, t);
  ASSERT_TRUE(long_way && short_way);
  EXPECT_GT((long_way->u - short_way->u).norm(), 0.1);
  EXPECT_LT((exp_se3(*long_way) - exp_se3(*short_way)).norm(), 1e-14);
}

TEST(LogSe3, FullTurnWithAxialTranslation) {
  // At θ = 2π (and 4π) V = n nᵀ: t along n has the least-norm log u = t, and the motion
  // comes back.
  SeededRandom rng(4);
  for (double turns : {1.0, 2.0}) {
    const Vec3 n = random_unit(rng);
    const Vec3 omega = 2.0 * kPi * turns * n;
    const Vec3 t = 2.5 * n;
    const auto xi = log_se3(omega, t);
    ASSERT_TRUE(xi) << turns;
    EXPECT_LT((xi->u - t).norm(), 1e-15) << turns;
    EXPECT_LT((translation_part(exp_se3(*xi)) - t).norm(), 1e-14) << turns;
    // No translation at all is axial too.
    ASSERT_TRUE(log_se3(omega, Vec3::Zero()));
    EXPECT_EQ(log_se3(omega, Vec3::Zero())->u, Vec3::Zero());
  }
}

TEST(LogSe3, FullTurnWithSidewaysTranslationHasNoLog) {
  // At θ = 2π every screw on this branch has translation V u ∥ n: a sideways t is out of
  // reach, so there is no log on the branch the rig asked for.
  const Vec3 n = Vec3::UnitZ();
  EXPECT_FALSE(log_se3(2.0 * kPi * n, Vec3(1.0, 0.0, 0.0)));
  EXPECT_FALSE(log_se3(2.0 * kPi * n, Vec3(1.0, 0.0, 5.0)));
  EXPECT_FALSE(log_se3(4.0 * kPi * Vec3(0.0, 0.6, 0.8), Vec3(0.0, 0.8, -0.6)));
}

TEST(LogSe3, NearFullTurnUsesTheClosedForm) {
  // θ = 2π ± 1e-4: V is invertible but with in-plane gain 2|sin(θ/2)|/θ ≈ 1.6e-5, so u is
  // large; the round trip still reproduces t.
  SeededRandom rng(5);
  for (double offset : {-1e-4, 1e-4}) {
    const Vec3 omega = (2.0 * kPi + offset) * random_unit(rng);
    const Vec3 t = random_vector(rng, 1.0);
    const auto xi = log_se3(omega, t);
    ASSERT_TRUE(xi) << offset;
    EXPECT_GT(xi->u.norm(), 1e3 * t.norm());
    EXPECT_LT((translation_part(exp_se3(*xi)) - t).norm(), 1e-10) << offset;
  }
}

TEST(LogSe3, ContinuousAcrossTheSeriesThreshold) {
  // The series (θ < 0.1) and the closed form must agree where they meet, or blends would
  // jump as a probe turns through 0.1 rad. Angles 1e-15 apart: the functions themselves
  // change by ~1e-16 there.
  const Vec3 n = Vec3(2.0, 3.0, 6.0) / 7.0;
  const Vec3 t(1.0, 2.0, 3.0);
  const Vec3 omega_below = 0.1 * (1.0 - 1e-15) * n;
  const Vec3 omega_above = 0.1 * (1.0 + 1e-15) * n;
  ASSERT_LT(omega_below.norm(), 0.1);
  ASSERT_GT(omega_above.norm(), 0.1);
  EXPECT_LT((log_se3(omega_below, t)->u - log_se3(omega_above, t)->u).norm(), 1e-15);
  EXPECT_LT((exp_se3(Twist{omega_below, t}) - exp_se3(Twist{omega_above, t})).norm(), 1e-15);
}

}  // namespace
}  // namespace probedeform
