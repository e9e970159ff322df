// Tests for polar_decompose: the defining properties (R orthogonal, S symmetric positive
// definite, R S = A), exact cases, and agreement with an SVD-based computation
// (A = U Σ Vᵀ gives R = U Vᵀ, S = V Σ Vᵀ), which shares no code with Newton's iteration.
#include "math/polar.hpp"
#include "util/seeded_random.hpp"

#include <gtest/gtest.h>

#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace probedeform {
namespace {

Mat3 random_matrix(SeededRandom& rng) {
  std::normal_distribution<double> gauss;
  Mat3 m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = gauss(rng);
  }
  return m;
}

Mat3 random_rotation(SeededRandom& rng) {
  std::normal_distribution<double> gauss;
  // A normalised Gaussian 4-vector is a uniformly random unit quaternion.
  return Eigen::Quaterniond(gauss(rng), gauss(rng), gauss(rng), gauss(rng)).normalized().toRotationMatrix();
}

// Q diag(σ) Pᵀ with random rotations Q, P: a matrix of chosen singular values and det > 0.
Mat3 with_singular_values(SeededRandom& rng, const Vec3& sigma) {
  return random_rotation(rng) * sigma.asDiagonal() * random_rotation(rng).transpose();
}

PolarDecomposition polar_by_svd(const Mat3& a) {
  const Eigen::JacobiSVD<Mat3> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3& u = svd.matrixU();
  const Mat3& v = svd.matrixV();
  return {u * v.transpose(), v * svd.singularValues().asDiagonal() * v.transpose()};
}

// The properties every decomposition of a det > 0 matrix must have.
void expect_polar_properties(const Mat3& a, const PolarDecomposition& p) {
  const Mat3& r = p.rotation;
  const Mat3& s = p.stretch;
  EXPECT_LT((r.transpose() * r - Mat3::Identity()).norm(), 1e-14) << a;
  EXPECT_NEAR(r.determinant(), 1.0, 1e-14) << a;
  // Symmetric bit for bit: it was symmetrised, and log_sym relies on it.
  EXPECT_EQ(s, s.transpose()) << a;
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat3>(s).eigenvalues().minCoeff(), 0.0) << a;
  EXPECT_LT((r * s - a).norm(), 1e-13 * a.norm()) << a;
}

TEST(PolarDecompose, RotationIsItsOwnRotation) {
  // A = R: S = I, and R = A to rounding (one Newton step, R^-T = R).
  SeededRandom rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Mat3 a = random_rotation(rng);
    const PolarDecomposition p = polar_decompose(a);
    EXPECT_LT((p.rotation - a).norm(), 1e-15);
    EXPECT_LT((p.stretch - Mat3::Identity()).norm(), 1e-15);
  }
}

TEST(PolarDecompose, IdentityIsExact) {
  // The rest pose: R = I and S = I exactly, so parameters of an unmoved probe are 0.
  const PolarDecomposition p = polar_decompose(Mat3::Identity());
  EXPECT_EQ(p.rotation, Mat3::Identity());
  EXPECT_EQ(p.stretch, Mat3::Identity());
}

TEST(PolarDecompose, SymmetricPositiveDefiniteIsPureStretch) {
  // A = S (SPD): R = I, S = A, even with a condition number of 1e6.
  SeededRandom rng(2);
  for (double condition : {1.0, 10.0, 1e6}) {
    const Mat3 q = random_rotation(rng);
    const Mat3 a = q * Vec3(2.0, 2.0 / std::sqrt(condition), 2.0 / condition).asDiagonal() * q.transpose();
    const PolarDecomposition p = polar_decompose(a);
    EXPECT_LT((p.rotation - Mat3::Identity()).norm(), 1e-15 * condition) << condition;
    EXPECT_LT((p.stretch - a).norm(), 1e-15 * a.norm() * condition) << condition;
  }
}

TEST(PolarDecompose, ScaledRotation) {
  // A = c R: S = c I. Determinant scaling finds c in one step.
  SeededRandom rng(3);
  const Mat3 r = random_rotation(rng);
  const PolarDecomposition p = polar_decompose(Mat3(3.5 * r));
  EXPECT_LT((p.rotation - r).norm(), 4e-15);
  EXPECT_LT((p.stretch - 3.5 * Mat3::Identity()).norm(), 1e-14);
}

TEST(PolarDecompose, RandomMatricesMatchSvd) {
  // Gaussian matrices with det > 0 (a column flipped where needed).
  SeededRandom rng(4);
  for (int trial = 0; trial < 200; ++trial) {
    Mat3 a = random_matrix(rng);
    if (a.determinant() < 0.0) a.col(0) = -a.col(0);
    const PolarDecomposition p = polar_decompose(a);
    expect_polar_properties(a, p);
    const PolarDecomposition reference = polar_by_svd(a);
    // R's condition number is ~1/(σ2 + σ3); Gaussian samples can have small ones.
    const Eigen::Vector3d sigma = Eigen::JacobiSVD<Mat3>(a).singularValues();
    const double condition = sigma(0) / (sigma(1) + sigma(2));
    EXPECT_LT((p.rotation - reference.rotation).norm(), 1e-15 * std::max(10.0, condition)) << a;
    EXPECT_LT((p.stretch - reference.stretch).norm(), 1e-14 * a.norm()) << a;
  }
}

TEST(PolarDecompose, IllConditionedMatchesSvd) {
  // Condition number 1e6 (a probe squashed flat along one axis): scaling keeps Newton
  // quick and the factors are still right to ~κ ε.
  SeededRandom rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const Mat3 a = with_singular_values(rng, Vec3(1.0, 1e-3, 1e-6));
    const PolarDecomposition p = polar_decompose(a);
    expect_polar_properties(a, p);
    const PolarDecomposition reference = polar_by_svd(a);
    // R is determined to ε/(σ2 + σ3) ≈ 1e-13; S = Rᵀ A to ~100 ε (both methods' errors).
    EXPECT_LT((p.rotation - reference.rotation).norm(), 1e-12) << a;
    EXPECT_LT((p.stretch - reference.stretch).norm(), 5e-14) << a;
  }
}

TEST(PolarDecompose, NegativeDeterminantGivesReflection) {
  // det A < 0 (rejected upstream, but defined here): R is A's orthogonal polar factor with
  // det -1, and S is still positive definite: the SVD's U Vᵀ and V Σ Vᵀ.
  SeededRandom rng(6);
  for (int trial = 0; trial < 20; ++trial) {
    Mat3 a = random_matrix(rng);
    if (a.determinant() > 0.0) a.col(1) = -a.col(1);
    const PolarDecomposition p = polar_decompose(a);
    EXPECT_LT((p.rotation.transpose() * p.rotation - Mat3::Identity()).norm(), 1e-14);
    EXPECT_NEAR(p.rotation.determinant(), -1.0, 1e-14);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat3>(p.stretch).eigenvalues().minCoeff(), 0.0);
    EXPECT_LT((p.rotation * p.stretch - a).norm(), 1e-13 * a.norm());
    const PolarDecomposition reference = polar_by_svd(a);
    EXPECT_LT((p.stretch - reference.stretch).norm(), 1e-12 * a.norm()) << a;
  }
}

TEST(PolarDecompose, SingularGivesRotationAndSemidefiniteStretch) {
  // Rank 2 (a probe flattened to a plane) and rank 0: not unique, but R is a rotation,
  // S is positive semi-definite and R S = A still holds.
  SeededRandom rng(7);
  for (const Vec3& sigma : {Vec3(2.0, 0.5, 0.0), Vec3(1.0, 0.0, 0.0), Vec3(0.0, 0.0, 0.0)}) {
    const Mat3 a = with_singular_values(rng, sigma);
    const PolarDecomposition p = polar_decompose(a);
    EXPECT_LT((p.rotation.transpose() * p.rotation - Mat3::Identity()).norm(), 1e-14);
    EXPECT_NEAR(p.rotation.determinant(), 1.0, 1e-14);
    EXPECT_EQ(p.stretch, p.stretch.transpose());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat3>(p.stretch).eigenvalues().minCoeff(), -1e-15);
    EXPECT_LT((p.rotation * p.stretch - a).norm(), 1e-14);
  }
}

TEST(PolarDecompose, TinyAndHugeScales) {
  // Scale invariance: polar(c A) = (R, c S) for c > 0. det(1e-100 A) ~ 1e-300, which a
  // fixed threshold on det would call singular; 1e-110 A's det underflows to 0 outright.
  SeededRandom rng(8);
  Mat3 a = random_matrix(rng);
  if (a.determinant() < 0.0) a.col(0) = -a.col(0);
  const PolarDecomposition reference = polar_decompose(a);
  for (double c : {1e-110, 1e-100, 1e100}) {
    const PolarDecomposition p = polar_decompose(Mat3(c * a));
    EXPECT_LT((p.rotation - reference.rotation).norm(), 1e-13) << c;
    EXPECT_LT((p.stretch / c - reference.stretch).norm(), 1e-13 * a.norm()) << c;
  }
}

}  // namespace
}  // namespace probedeform
