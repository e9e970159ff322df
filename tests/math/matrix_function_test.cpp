// Tests for exp_matrix and log_matrix. The reference is Eigen's unsupported
// MatrixFunctions module (Schur–Parlett), an independent implementation, plus closed forms
// where the answer is known exactly.
#include "math/matrix_function.hpp"
#include "util/seeded_random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <unsupported/Eigen/MatrixFunctions>

namespace probedeform {
namespace {

constexpr double kPi = std::numbers::pi;

template <int N>
using Square = Eigen::Matrix<double, N, N>;

// A Gaussian random matrix scaled to Frobenius norm `norm`.
template <int N>
Square<N> random_matrix(SeededRandom& rng, double norm) {
  std::normal_distribution<double> gauss;
  Square<N> m;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) m(i, j) = gauss(rng);
  }
  return m * (norm / m.norm());
}

Vec3 random_unit(SeededRandom& rng) {
  std::normal_distribution<double> gauss;
  return Vec3(gauss(rng), gauss(rng), gauss(rng)).normalized();
}

Mat3 cross_matrix(const Vec3& w) {
  Mat3 k;
  k << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return k;
}

template <int N>
double relative_error(const Square<N>& value, const Square<N>& expected) {
  return (value - expected).norm() / expected.norm();
}

// Whether M has an eigenvalue on the closed negative real axis, decided by the real
// EigenSolver (independent of the complex Schur form log_matrix uses), together with how
// close the nearest eigenvalue comes to that axis, so ambiguous samples can be skipped.
template <int N>
bool has_eigenvalue_on_negative_axis(const Square<N>& m, double* margin) {
  const Eigen::EigenSolver<Square<N>> solver(m, false);
  bool on_axis = false;
  *margin = std::numeric_limits<double>::infinity();
  for (int i = 0; i < N; ++i) {
    const std::complex<double> lambda = solver.eigenvalues()(i);
    if (lambda.imag() == 0.0 && lambda.real() <= 0.0) on_axis = true;
    const double distance = lambda.real() <= 0.0 ? std::abs(lambda.imag()) : std::abs(lambda);
    *margin = std::min(*margin, distance / m.norm());
  }
  return on_axis;
}

// ------------------------------------------------------------------------ exp

TEST(ExpMatrix, ZeroGivesIdentityExactly) {
  // r(0) = p(0)/p(0) = 1 with no rounding: blending with all weights 0 is the identity.
  EXPECT_EQ(exp_matrix(Mat3(Mat3::Zero())), Mat3::Identity());
  EXPECT_EQ(exp_matrix(Mat4(Mat4::Zero())), Mat4::Identity());
}

TEST(ExpMatrix, DiagonalIsExpOfEntries) {
  // exp acts on eigenvalues; entries up to 40 force scaling and squaring. e^x has relative
  // condition number |x|, so the tolerance is a small multiple of ε|x|.
  const Vec3 d(-3.5, 0.25, 40.0);
  const Mat3 e = exp_matrix(Mat3(d.asDiagonal()));
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(e(i, i) / std::exp(d(i)), 1.0, 2e-15 * (1.0 + std::abs(d(i)))) << i;
  }
  EXPECT_EQ(e(0, 1), 0.0);
}

TEST(ExpMatrix, NilpotentSeriesTerminates) {
  // N³ = 0, so exp(N) = I + N + N²/2 exactly; entries of 100 make ||N|| large enough that
  // the squaring phase runs, and errors in it would show.
  Mat3 n;
  n << 0.0, 100.0, -30.0, 0.0, 0.0, 70.0, 0.0, 0.0, 0.0;
  const Mat3 expected = Mat3::Identity() + n + 0.5 * n * n;
  EXPECT_LT(relative_error<3>(exp_matrix(n), expected), 2e-14);
}

TEST(ExpMatrix, SkewIsRodriguesRotation) {
  // exp([θn]x) is the rotation by θ about n, for angles far past 2π as well.
  SeededRandom rng(11);
  for (double angle : {1e-9, 0.3, 3.0, 7.0, 100.0}) {
    const Vec3 n = random_unit(rng);
    const Mat3 expected = Eigen::AngleAxisd(angle, n).toRotationMatrix();
    EXPECT_LT((exp_matrix(cross_matrix(angle * n)) - expected).norm(), 1e-13) << angle;
  }
}

TEST(ExpMatrix, SymmetricMatchesEigendecomposition) {
  // exp(V Λ Vᵀ) = V e^Λ Vᵀ: an independent, well-conditioned reference for large norms.
  SeededRandom rng(12);
  for (double norm : {0.01, 1.0, 10.0, 100.0, 300.0}) {
    const Mat3 g = random_matrix<3>(rng, norm);
    const Mat3 s = 0.5 * (g + g.transpose());
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(s);
    const Mat3 expected =
        eig.eigenvectors() * eig.eigenvalues().array().exp().matrix().asDiagonal() * eig.eigenvectors().transpose();
    EXPECT_LT(relative_error<3>(exp_matrix(s), expected), 1e-13 * std::max(1.0, norm / 10.0)) << norm;
  }
}

template <int N>
void expect_exp_matches_matrix_functions(unsigned seed) {
  // Random non-normal matrices over the whole range of norms: each Padé degree near the
  // top of its range (degree 3 up to 1-norm 0.015, 5 to 0.25, 7 to 0.95, 9 to 2.1, 13
  // beyond) and up to eight squarings. exp's relative condition number grows like ||M||,
  // so the tolerance does too.
  SeededRandom rng(seed);
  for (double norm : {1e-6, 1e-2, 0.05, 0.1, 0.2, 0.5, 0.9, 1.5, 2.0, 5.0, 20.0, 100.0, 300.0}) {
    for (int trial = 0; trial < 50; ++trial) {
      const Square<N> m = random_matrix<N>(rng, norm);
      const Square<N> reference = m.exp();
      EXPECT_LT(relative_error<N>(exp_matrix(m), reference), 2e-14 * std::max(1.0, norm)) << "norm " << norm << "\n"
                                                                                          << m;
    }
  }
}

TEST(ExpMatrix, MatchesMatrixFunctions3x3) { expect_exp_matches_matrix_functions<3>(1); }
TEST(ExpMatrix, MatchesMatrixFunctions4x4) { expect_exp_matches_matrix_functions<4>(2); }

TEST(ExpMatrix, GroupProperties) {
  // exp(A) exp(-A) = I and exp(2A) = exp(A)²: A commutes with itself.
  SeededRandom rng(13);
  for (int trial = 0; trial < 20; ++trial) {
    const Mat4 a = random_matrix<4>(rng, 2.0);
    const Mat4 e = exp_matrix(a);
    EXPECT_LT((e * exp_matrix(Mat4(-a)) - Mat4::Identity()).norm(), 1e-13);
    EXPECT_LT(relative_error<4>(exp_matrix(Mat4(2.0 * a)), Mat4(e * e)), 1e-14);
  }
}

TEST(ExpMatrix, HomogeneousStaysAffineExactly) {
  // A log4 blend is [[X, y], [0, 0]]; its exp must have last row exactly (0 0 0 1) so the
  // result is an affine map bit for bit.
  SeededRandom rng(14);
  for (int trial = 0; trial < 20; ++trial) {
    Mat4 m = random_matrix<4>(rng, 3.0);
    m.row(3).setZero();
    const Mat4 e = exp_matrix(m);
    EXPECT_EQ(e.row(3), Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0));
    EXPECT_LT(relative_error<4>(e, Mat4(m.exp())), 1e-14);
  }
}

// ------------------------------------------------------------------------ log

TEST(LogMatrix, IdentityGivesZeroExactly) {
  // X = I - I = 0, and every Padé term is 0 · (...): no rounding.
  EXPECT_EQ(*log_matrix(Mat3(Mat3::Identity())), Mat3::Zero());
  EXPECT_EQ(*log_matrix(Mat4(Mat4::Identity())), Mat4::Zero());
}

TEST(LogMatrix, PositiveDiagonalIsLogOfEntries) {
  // Includes entries far from 1 (many square roots) and a tiny one.
  const Vec3 d(1e-6, 0.5, 3e5);
  const auto log = log_matrix(Mat3(d.asDiagonal()));
  ASSERT_TRUE(log);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR((*log)(i, i), std::log(d(i)), 1e-14) << i;
  EXPECT_LT((*log - Mat3(log->diagonal().asDiagonal())).norm(), 1e-14);
}

TEST(LogMatrix, ShearIsItsNilpotentPart) {
  // I + N with N² = 0: log(I + N) = N - N²/2 + ... = N exactly, at any shear size (0.3
  // takes the near-identity path, 40 the Schur path).
  for (double s : {0.3, 40.0}) {
    Mat3 n = Mat3::Zero();
    n(0, 2) = s;
    const auto log = log_matrix(Mat3(Mat3::Identity() + n));
    ASSERT_TRUE(log);
    EXPECT_LT((*log - n).norm(), 1e-14 * s) << s;
  }
}

TEST(LogMatrix, JordanBlockClosedForm) {
  // J = λ (I + N/λ) with N the nilpotent shift: log J = log(λ) I + N/λ - N²/(2λ²). A
  // defective matrix: no eigenvector basis, which rules out diagonalisation methods.
  for (double lambda : {0.2, 1.0, 7.0}) {
    Mat3 n = Mat3::Zero();
    n(0, 1) = 1.0;
    n(1, 2) = 1.0;
    const Mat3 j = lambda * Mat3::Identity() + n;
    const Mat3 expected = std::log(lambda) * Mat3::Identity() + n / lambda - n * n / (2.0 * lambda * lambda);
    const auto log = log_matrix(j);
    ASSERT_TRUE(log);
    EXPECT_LT(relative_error<3>(*log, expected), 1e-14) << lambda;
  }
}

TEST(LogMatrix, SimilarJordanBlocks4x4) {
  // P J P^-1 with J two 2x2 Jordan blocks [[λ,1],[0,λ]]: log commutes with similarity, so
  // the answer is P log(J) P^-1 with log of each block known in closed form.
  SeededRandom rng(21);
  for (int trial = 0; trial < 10; ++trial) {
    const Mat4 p = Mat4::Identity() + random_matrix<4>(rng, 0.5);
    Mat4 j = Mat4::Zero();
    Mat4 log_j = Mat4::Zero();
    const double lambda[2] = {1.0, 2.5};
    for (int b = 0; b < 2; ++b) {
      j(2 * b, 2 * b) = j(2 * b + 1, 2 * b + 1) = lambda[b];
      j(2 * b, 2 * b + 1) = 1.0;
      log_j(2 * b, 2 * b) = log_j(2 * b + 1, 2 * b + 1) = std::log(lambda[b]);
      log_j(2 * b, 2 * b + 1) = 1.0 / lambda[b];
    }
    const Mat4 p_inverse = p.inverse();
    const auto log = log_matrix(Mat4(p * j * p_inverse));
    ASSERT_TRUE(log);
    EXPECT_LT(relative_error<4>(*log, Mat4(p * log_j * p_inverse)), 1e-12);
  }
}

TEST(LogMatrix, RotationIsSkewOfAngleAxis) {
  // log R = [θn]x for θ < π. The stored R carries rounding of 1e-16 absolute, which the
  // log reproduces, so the comparison is absolute; near π the log's condition number grows
  // like θ / sin θ (21 at 3, 3e8 at π - 1e-8), which sets the tolerances.
  SeededRandom rng(22);
  struct Case {
    double angle;
    double tolerance;
  };
  for (const Case c : {Case{0.0, 0.0}, Case{1e-8, 2e-15}, Case{1.0, 4e-15}, Case{3.0, 1e-13}, Case{kPi - 1e-4, 1e-10},
                       Case{kPi - 1e-8, 1e-6}}) {
    const Vec3 n = random_unit(rng);
    const Mat3 r = Eigen::AngleAxisd(c.angle, n).toRotationMatrix();
    const auto log = log_matrix(r);
    ASSERT_TRUE(log) << c.angle;
    EXPECT_LE((*log - cross_matrix(c.angle * n)).norm(), c.tolerance) << c.angle;
    // Whatever the conditioning, the result must be a log of the matrix given.
    EXPECT_LT((exp_matrix(*log) - r).norm(), 1e-14) << c.angle;
    // And the same log as the reference's, to the same conditioning.
    EXPECT_LE((*log - r.log()).norm(), c.tolerance + 1e-15) << c.angle;
  }
}

TEST(LogMatrix, NearIdentityKeepsRelativeAccuracy) {
  // M = I + E with ||E|| down to 1e-12 (a probe that barely moves): M - I is exact in
  // floating point, so the log must match the series E - E²/2 + E³/3 ... to relative
  // rounding. A Schur-based log would lose all but four digits at 1e-12.
  SeededRandom rng(23);
  for (double size : {1e-12, 1e-8, 1e-4, 0.1, 0.3}) {
    const Mat3 m = Mat3::Identity() + random_matrix<3>(rng, size);
    const Mat3 x = m - Mat3::Identity();
    Mat3 series = Mat3::Zero();
    Mat3 power = Mat3::Identity();
    for (int k = 1; k < 80; ++k) {
      power = power * x;
      series += (k % 2 == 1 ? 1.0 : -1.0) / k * power;
    }
    const auto log = log_matrix(m);
    ASSERT_TRUE(log);
    EXPECT_LT(relative_error<3>(*log, series), 1e-15) << size;
  }
}

template <int N>
void expect_log_inverts_exp(unsigned seed) {
  // For ||X||_2 < π every eigenvalue of X has |Im| < π, so X is exp(X)'s principal log:
  // log_matrix(exp(X)) must give X back (up to the rounding in the stored exp(X), ε/||X||
  // relative), and agree with the reference.
  SeededRandom rng(seed);
  for (double norm : {1e-3, 0.1, 0.5, 1.0, 2.0, 3.0}) {
    for (int trial = 0; trial < 50; ++trial) {
      const Square<N> x = random_matrix<N>(rng, norm);  // ||X||_2 <= ||X||_F
      const Square<N> m = x.exp();
      const auto log = log_matrix(m);
      ASSERT_TRUE(log) << x;
      EXPECT_LT(relative_error<N>(*log, x), 1e-15 * std::max(1.0, 10.0 / norm)) << x;
      EXPECT_LT(relative_error<N>(*log, Square<N>(m.log())), 1e-13 * std::max(1.0, 0.1 / norm)) << x;
      EXPECT_LT(relative_error<N>(exp_matrix(*log), m), 1e-14) << x;
    }
  }
}

TEST(LogMatrix, InvertsExp3x3) { expect_log_inverts_exp<3>(3); }
TEST(LogMatrix, InvertsExp4x4) { expect_log_inverts_exp<4>(4); }

template <int N>
void expect_log_matches_matrix_functions(unsigned seed) {
  // Plain Gaussian matrices: about a third have a real principal log. Whether one exists
  // must agree with the real eigenvalues; where it does, the log must agree with the
  // reference and round-trip. Samples whose log is large (an eigenvalue close to the
  // negative axis or to 0: the log is ill-conditioned there) are compared loosely.
  SeededRandom rng(seed);
  int with_log = 0;
  int without_log = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Square<N> m = random_matrix<N>(rng, 3.0);
    double margin = 0.0;
    const bool on_axis = has_eigenvalue_on_negative_axis<N>(m, &margin);
    if (!on_axis && margin < 1e-10) continue;  // too close to call either way
    const auto log = log_matrix(m);
    ASSERT_EQ(log.has_value(), !on_axis) << m;
    if (!log) {
      ++without_log;
      continue;
    }
    ++with_log;
    const double size = log->norm();
    const double loose = size > 10.0 ? size * size : 1.0;
    EXPECT_LT(relative_error<N>(*log, Square<N>(m.log())), 1e-13 * loose) << m;
    EXPECT_LT(relative_error<N>(exp_matrix(*log), m), 1e-12 * loose) << m;
  }
  // Both outcomes were exercised.
  EXPECT_GT(with_log, 300);
  EXPECT_GT(without_log, 300);
}

TEST(LogMatrix, MatchesMatrixFunctions3x3) { expect_log_matches_matrix_functions<3>(5); }
TEST(LogMatrix, MatchesMatrixFunctions4x4) { expect_log_matches_matrix_functions<4>(6); }

TEST(LogMatrix, HomogeneousAffine) {
  // log4 takes logs of probe transforms [[L, t], [0, 1]]: the log's last row is exactly 0,
  // it matches the reference, and exp brings the transform back.
  SeededRandom rng(24);
  for (int trial = 0; trial < 50; ++trial) {
    const Mat3 linear = random_matrix<3>(rng, 2.5).exp();
    const Vec3 t = 10.0 * random_matrix<3>(rng, 1.0).col(0);
    const Mat4 a = make_affine(linear, t);
    const auto log = log_matrix(a);
    ASSERT_TRUE(log);
    EXPECT_EQ(log->row(3), Eigen::RowVector4d::Zero());
    EXPECT_LT(relative_error<4>(*log, Mat4(a.log())), 1e-13);
    const Mat4 back = exp_matrix(*log);
    EXPECT_LT(relative_error<4>(back, a), 1e-13);
    EXPECT_EQ(back.row(3), Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0));
  }
}

TEST(LogMatrix, NoPrincipalLogOnTheNegativeAxis) {
  // diag(-1,-1,1) is a half turn: its real logs ([πn]x for any n ⟂ z) all have
  // eigenvalues ±iπ, on the branch cut, so there is no *principal* log.
  EXPECT_FALSE(log_matrix(Mat3(Vec3(-1.0, -1.0, 1.0).asDiagonal())));
  // A half turn about a random axis, with rounding in every entry.
  SeededRandom rng(25);
  const Mat3 half_turn = Eigen::AngleAxisd(kPi, random_unit(rng)).toRotationMatrix();
  EXPECT_FALSE(log_matrix(half_turn));
  EXPECT_FALSE(log_matrix(make_affine(half_turn, Vec3(1.0, 2.0, 3.0))));
  // det < 0: no real log at all.
  EXPECT_FALSE(log_matrix(Mat3(Vec3(-1.0, 2.0, 3.0).asDiagonal())));
  // det > 0 but two distinct negative eigenvalues: still no real log.
  EXPECT_FALSE(log_matrix(Mat3(Vec3(-1.0, -2.0, 3.0).asDiagonal())));
  // A Jordan block at -1. (Not P J P^-1: rounding splits a defective eigenvalue by
  // √ε ≈ 1e-8 into a complex pair off the axis, as far off as a rotation by π - 1e-8,
  // which has a log; such a matrix is indistinguishable from one that has a log.)
  Mat3 jordan;
  jordan << -1.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 2.0;
  EXPECT_FALSE(log_matrix(jordan));
}

TEST(LogMatrix, NoLogForSingularMatrices) {
  // Eigenvalue 0: log would be -∞.
  EXPECT_FALSE(log_matrix(Mat3(Mat3::Zero())));
  EXPECT_FALSE(log_matrix(Mat3(Vec3(1.0, 0.0, 2.0).asDiagonal())));
  // Rank 2 as a product of 3x2 and 2x3: the zero eigenvalue comes out as noise of
  // ε ||M|| κ, κ = 1/|y·x| its condition number (x, y the unit right and left null
  // vectors). The noise is caught for κ up to ~64; beyond that a numerically singular M is
  // indistinguishable from one with a tiny eigenvalue, so those samples are skipped.
  SeededRandom rng(26);
  int tested = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Matrix<double, 3, 2> left = random_matrix<3>(rng, 2.0).leftCols<2>();
    const Eigen::Matrix<double, 2, 3> right = random_matrix<3>(rng, 2.0).topRows<2>();
    const Vec3 x = Vec3(right.row(0)).cross(Vec3(right.row(1))).normalized();
    const Vec3 y = Vec3(left.col(0)).cross(Vec3(left.col(1))).normalized();
    if (std::abs(x.dot(y)) < 0.1) continue;
    ++tested;
    EXPECT_FALSE(log_matrix(Mat3(left * right)));
  }
  EXPECT_GT(tested, 20);
  // A homogeneous matrix with a singular linear part.
  EXPECT_FALSE(log_matrix(make_affine(Mat3(Vec3(1.0, 1.0, 0.0).asDiagonal()), Vec3(1, 2, 3))));
}

TEST(LogMatrix, NonFiniteInputHasNoLog) {
  // NaN from upstream must not turn into a plausible-looking matrix.
  Mat3 m = Mat3::Identity();
  m(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(log_matrix(m));
}

}  // namespace
}  // namespace probedeform
