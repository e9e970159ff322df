#include "math/sym3.hpp"

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

#include "support/random_rig.hpp"

namespace probedeform {
namespace {

using testing::RandomGeometry;
using testing::relative_error;

// Q diag(d) Qᵀ for a random rotation Q: symmetric with chosen eigenvalues.
Mat3 with_eigenvalues(RandomGeometry& random, const Vec3& d) {
  const Mat3 q = random.rotation();
  return q * d.asDiagonal() * q.transpose();
}

// The eigenvalue sets where the closed form could break: distinct, a repeated pair (either
// end), near-repeated, a triple, zero, large.
std::vector<Vec3> hard_spectra() {
  return {Vec3(0.3, -0.2, 0.9),
          Vec3(0.5, 0.5, -1.0),
          Vec3(2.0, -0.7, -0.7),
          Vec3(0.4, 0.4 + 1e-9, -0.3),
          Vec3(0.4, 0.4 + 1e-6, 0.4 - 1e-6),
          Vec3(0.7, 0.7, 0.7),
          Vec3::Zero(),
          Vec3(1e-10, -1e-10, 0.0),
          Vec3(6.0, -5.0, 0.1),
          Vec3(0.1, 0.1 + 1e-13, 0.1 - 1e-13)};
}

TEST(EigenvaluesSym, MatchSelfAdjointSolver) {
  RandomGeometry random(11);
  for (const Vec3& d : hard_spectra()) {
    const Mat3 y = with_eigenvalues(random, d);
    Vec3 expected = Eigen::SelfAdjointEigenSolver<Mat3>(y).eigenvalues().reverse();
    const auto l = eigenvalues_sym(y);
    EXPECT_GE(l[0], l[1]);
    EXPECT_GE(l[1], l[2]);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(l[k], expected[k], 2e-8 * std::max(1.0, d.norm()));
  }
}

// exp_sym against the independent Padé exponential, on every hard spectrum.
TEST(ExpSym, MatchesMatrixExponential) {
  RandomGeometry random(12);
  for (const Vec3& d : hard_spectra()) {
    for (int trial = 0; trial < 10; ++trial) {
      const Mat3 y = with_eigenvalues(random, d);
      EXPECT_LT(relative_error(exp_sym(y), y.exp()), 1e-13) << d.transpose();
    }
  }
}

// Random symmetric matrices, of several sizes.
TEST(ExpSym, MatchesOnRandomMatrices) {
  RandomGeometry random(13);
  for (double scale : {1e-6, 0.1, 1.0, 3.0}) {
    for (int trial = 0; trial < 50; ++trial) {
      Mat3 a = Mat3::Random() * scale;
      const Mat3 y = a + a.transpose();
      EXPECT_LT(relative_error(exp_sym(y), y.exp()), 1e-13) << scale;
    }
  }
}

TEST(ExpSym, OfZeroIsIdentityExactly) { EXPECT_EQ(exp_sym(Mat3::Zero()), Mat3::Identity()); }

// log S is ill-conditioned at a small eigenvalue: rounding S's entries (size λmax) moves
// log λmin by eps·λmax/λmin, the condition number κ(S). Both methods see that error.
double log_tolerance(const Vec3& log_spectrum) {
  const double condition = std::exp(log_spectrum.maxCoeff() - log_spectrum.minCoeff());
  return 1e-13 + 1e-14 * condition;
}

TEST(LogSym, MatchesMatrixLogarithm) {
  RandomGeometry random(14);
  for (const Vec3& d : hard_spectra()) {
    for (int trial = 0; trial < 10; ++trial) {
      const Mat3 s = with_eigenvalues(random, d.array().exp());  // SPD with that log-spectrum
      EXPECT_LT(relative_error(log_sym(s), s.log()), log_tolerance(d)) << d.transpose();
    }
  }
}

// log and exp invert each other on sym(3): the parametrisation round trip of a stretch.
TEST(LogSym, InvertsExpSym) {
  RandomGeometry random(15);
  for (const Vec3& d : hard_spectra()) {
    const Mat3 y = with_eigenvalues(random, d);
    EXPECT_LT((log_sym(exp_sym(y)) - y).norm(), log_tolerance(d)) << d.transpose();
  }
}

TEST(LogSym, NearIdentityIsAccurate) {
  // S = I + E with |E| ~ 1e-10: log S = E - E²/2 + ..., so E itself to 1e-20, up to the
  // rounding of I + E's entries (1.1e-16 each).
  RandomGeometry random(16);
  const Mat3 e = with_eigenvalues(random, Vec3(1e-10, -2e-10, 5e-11));
  EXPECT_LT((log_sym(Mat3::Identity() + e) - e).norm(), 2e-16);
}

// A large stretch beside a repeated small one: the trigonometric eigenvalues would be off
// by sqrt(eps)·1e8 here (found by fuzzing rigs); log must stay at its conditioning.
TEST(LogSym, LargeSpreadWithARepeatedEigenvalue) {
  RandomGeometry random(17);
  for (const Vec3& d : {Vec3(1e8, 1, 1), Vec3(1e12, 1e6, 1), Vec3(10, 1, 1 + 1e-9)}) {
    const Mat3 s = with_eigenvalues(random, d);
    const Mat3 log = log_sym(s);
    ASSERT_TRUE(log.allFinite());
    Vec3 expected = d.array().log();
    std::sort(expected.begin(), expected.end(), std::greater<>());
    const Vec3 got = Eigen::SelfAdjointEigenSolver<Mat3>(log).eigenvalues().reverse();
    const double condition = d.maxCoeff() / d.minCoeff();
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], expected[k], 1e-13 + 1e-15 * condition) << d.transpose();
  }
}

TEST(LogSym, NeverNaNOnSingularInput) {
  const Mat3 s = Vec3(1.0, 0.0, 2.0).asDiagonal();
  EXPECT_TRUE(log_sym(s).allFinite());
}

}  // namespace
}  // namespace probedeform
