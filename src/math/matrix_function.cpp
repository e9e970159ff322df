// General matrix exponential and principal logarithm for small fixed sizes (3x3, 4x4).
//
//   exp: scaling and squaring with a diagonal Padé approximant of degree 3..13,
//        Higham, "The scaling and squaring method for the matrix exponential revisited",
//        SIAM J. Matrix Anal. Appl. 26(4), 2005, Algorithm 2.3.
//   log: inverse scaling and squaring on the complex Schur form, Higham, "Functions of
//        Matrices" (SIAM 2008), Algorithm 11.10, with the refinements of Al-Mohy &
//        Higham, "Improved inverse scaling and squaring algorithms for the matrix
//        logarithm", SIAM J. Sci. Comput. 34(4), 2012: the last square root's diagonal
//        and the log's diagonal and superdiagonal are computed directly from the
//        eigenvalues, where cancellation would otherwise cost digits.
//
// Why square roots on the Schur form rather than Denman–Beavers: DB's first step maps an
// eigenvalue e^{iθ} to (1 + cos θ)/2, which for a rotation just below π (the case the
// log3/log4 blends meet) is ~1e-17 and lost to rounding; the triangular recurrence
// (Björck & Hammarling 1983) takes each eigenvalue's principal root directly.
#include "math/matrix_function.hpp"

#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace probedeform {

namespace {

constexpr double kEpsilon = std::numeric_limits<double>::epsilon();

// ---------------------------------------------------------------- exponential

// Padé degrees and the 1-norm below which each reaches double precision in backward error
// (Higham 2005, Table 2.3, the θ_m for unit roundoff 2^-53).
constexpr std::array<int, 4> kPadeDegrees = {3, 5, 7, 9};
constexpr std::array<double, 4> kPadeTheta = {1.495585217958292e-2, 2.539398330063230e-1, 9.504178996162932e-1,
                                              2.097847961257068e0};
constexpr double kPade13Theta = 5.371920351148152;

// Coefficients b_0..b_m of the [m/m] Padé approximant p(x)/p(-x) of e^x.
constexpr std::array<double, 4> kPade3 = {120.0, 60.0, 12.0, 1.0};
constexpr std::array<double, 6> kPade5 = {30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0};
constexpr std::array<double, 8> kPade7 = {17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0};
constexpr std::array<double, 10> kPade9 = {17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0,
                                           2162160.0,     110880.0,     3960.0,       90.0,        1.0};
constexpr std::array<double, 14> kPade13 = {64764752532480000.0,
                                            32382376266240000.0,
                                            7771770303897600.0,
                                            1187353796428800.0,
                                            129060195264000.0,
                                            10559470521600.0,
                                            670442572800.0,
                                            33522128640.0,
                                            1323241920.0,
                                            40840800.0,
                                            960960.0,
                                            16380.0,
                                            182.0,
                                            1.0};

template <int N>
using Square = Eigen::Matrix<double, N, N>;

// r_m(A) = (V - U)^-1 (V + U), U the odd and V the even part of the numerator p(A).
template <int N, std::size_t M>
Square<N> pade_low(const Square<N>& a, const Square<N>& a2, const std::array<double, M>& b) {
  const Square<N> identity = Square<N>::Identity();
  Square<N> power = identity;  // A^{2j}
  Square<N> odd = Square<N>::Zero();
  Square<N> even = Square<N>::Zero();
  for (std::size_t j = 0; 2 * j < M; ++j) {
    even += b[2 * j] * power;
    if (2 * j + 1 < M) odd += b[2 * j + 1] * power;
    power = power * a2;
  }
  const Square<N> u = a * odd;
  return (even - u).partialPivLu().solve(even + u);
}

// Degree 13 with Higham's evaluation scheme (six matrix products).
template <int N>
Square<N> pade13(const Square<N>& a) {
  const auto& b = kPade13;
  const Square<N> identity = Square<N>::Identity();
  const Square<N> a2 = a * a;
  const Square<N> a4 = a2 * a2;
  const Square<N> a6 = a4 * a2;
  const Square<N> u =
      a * (a6 * (b[13] * a6 + b[11] * a4 + b[9] * a2) + b[7] * a6 + b[5] * a4 + b[3] * a2 + b[1] * identity);
  const Square<N> v = a6 * (b[12] * a6 + b[10] * a4 + b[8] * a2) + b[6] * a6 + b[4] * a4 + b[2] * a2 + b[0] * identity;
  return (v - u).partialPivLu().solve(v + u);
}

template <int N>
Square<N> exp_matrix_impl(const Square<N>& m) {
  const double norm = m.cwiseAbs().colwise().sum().maxCoeff();  // the 1-norm
  if (!std::isfinite(norm)) return Square<N>::Constant(std::numeric_limits<double>::quiet_NaN());
  // Small norms: the lowest degree that is accurate, and no squaring.
  for (std::size_t i = 0; i < kPadeDegrees.size(); ++i) {
    if (norm <= kPadeTheta[i]) {
      const Square<N> a2 = m * m;
      switch (kPadeDegrees[i]) {
        case 3:
          return pade_low<N>(m, a2, kPade3);
        case 5:
          return pade_low<N>(m, a2, kPade5);
        case 7:
          return pade_low<N>(m, a2, kPade7);
        default:
          return pade_low<N>(m, a2, kPade9);
      }
    }
  }
  // Scale by 2^-s so that the 1-norm is at most θ13, then square s times.
  int s = 0;
  if (norm > kPade13Theta) s = static_cast<int>(std::ceil(std::log2(norm / kPade13Theta)));
  Square<N> r = pade13<N>(m * std::ldexp(1.0, -s));
  for (int i = 0; i < s; ++i) r = r * r;
  return r;
}

// ---------------------------------------------------------------- logarithm

using Complex = std::complex<double>;
template <int N>
using ComplexSquare = Eigen::Matrix<Complex, N, N>;

// Gauss–Legendre nodes and weights on [0, 1], 12 points: the [12/12] Padé approximant of
// log(1 + x) as Σ w_j x / (1 + x_j x) (Dieci, Morini & Papini 1996). Its relative error at
// ||X|| = 0.5 is 6e-19 (Kenney & Laub's bound: the scalar error at x = -||X||), so
// square roots stop at kSquareRootTarget.
constexpr std::array<double, 12> kGaussNodes = {
    0.99078031712335962535, 0.95205862818523742834, 0.88495133709715234352,  0.79365897714330872365,
    0.68391574949909009688, 0.56261670425573445774, 0.43738329574426554226,  0.31608425050090990312,
    0.20634102285669127635, 0.11504866290284765648, 0.047941371814762571661, 0.0092196828766403746547};
constexpr std::array<double, 12> kGaussWeights = {
    0.023587668193255913597, 0.05346966299765921548,  0.080039164271673113167, 0.10158371336153296087,
    0.11674626826917740438,  0.1245735229067013925,   0.1245735229067013925,   0.11674626826917740438,
    0.10158371336153296087,  0.080039164271673113167, 0.05346966299765921548,  0.023587668193255913597};
constexpr double kSquareRootTarget = 0.5;

// Each square root halves the log's eigenvalues; 2^-100 of any double is within the target.
constexpr int kMaxSquareRoots = 100;

// An eigenvalue within this much of the closed negative real axis, relative to ||M||_F,
// counts as on it. Eigenvalues of a normal matrix are computed to a few ulps of ||M||, so a
// rotation by π (eigenvalues -1, -1 with rounding) is caught; a rotation by π - 1e-8
// (imaginary parts ±1e-8) is not.
constexpr double kBranchCutTolerance = 64.0 * kEpsilon;

// The principal square root of an upper triangular matrix, column by column (Björck &
// Hammarling 1983). The denominators r_ii + r_jj have positive real parts because no
// eigenvalue lies on the negative real axis.
template <int N>
ComplexSquare<N> sqrt_upper_triangular(const ComplexSquare<N>& t) {
  ComplexSquare<N> r = ComplexSquare<N>::Zero();
  for (int j = 0; j < N; ++j) {
    r(j, j) = std::sqrt(t(j, j));
    for (int i = j - 1; i >= 0; --i) {
      Complex sum = t(i, j);
      for (int k = i + 1; k < j; ++k) sum -= r(i, k) * r(k, j);
      r(i, j) = sum / (r(i, i) + r(j, j));
    }
  }
  return r;
}

// The unwinding number U(z) = ceil((Im z - π) / 2π).
double unwinding(const Complex& z) { return std::ceil((z.imag() - std::numbers::pi) / (2.0 * std::numbers::pi)); }

// (log λ2 - log λ1) / (λ2 - λ1), the log's divided difference, without cancellation when
// λ1 ≈ λ2 (Higham 2008, eq. 11.28).
Complex log_divided_difference(const Complex& l1, const Complex& l2) {
  if (l1 == l2) return 1.0 / l1;
  if (std::abs(l2 - l1) > 0.5 * std::min(std::abs(l1), std::abs(l2))) {
    return (std::log(l2) - std::log(l1)) / (l2 - l1);
  }
  const Complex z = (l2 - l1) / (l2 + l1);
  const Complex turn(0.0, 2.0 * std::numbers::pi * unwinding(std::log(l2) - std::log(l1)));
  return (2.0 * std::atanh(z) + turn) / (l2 - l1);
}

template <int N>
double norm1(const ComplexSquare<N>& m) {
  return m.cwiseAbs().colwise().sum().maxCoeff();
}

// log(I + X) for ||X||_1 <= kSquareRootTarget, in real arithmetic on X itself. Near the
// identity this is what keeps the log's relative accuracy: X = M - I is exact in floating
// point there (Sterbenz), while a Schur form of M would carry errors of ε||M|| = ε, large
// against a log of size ||X||. No eigenvalue check is needed: ||X|| < 1 puts every
// eigenvalue in the disc |λ - 1| < 1, right of the imaginary axis.
template <int N>
Square<N> log_near_identity(const Square<N>& x) {
  const Square<N> identity = Square<N>::Identity();
  Square<N> log = Square<N>::Zero();
  for (std::size_t j = 0; j < kGaussNodes.size(); ++j) {
    log += kGaussWeights[j] * (identity + kGaussNodes[j] * x).partialPivLu().solve(x);
  }
  return log;
}

template <int N>
std::optional<Square<N>> log_matrix_impl(const Square<N>& m) {
  if (!m.allFinite()) return std::nullopt;
  const Square<N> m_minus_identity = m - Square<N>::Identity();
  if (m_minus_identity.cwiseAbs().colwise().sum().maxCoeff() <= kSquareRootTarget) {
    return log_near_identity<N>(m_minus_identity);
  }
  const Eigen::ComplexSchur<Square<N>> schur(m);
  // A 3x3 or 4x4 QR iteration that fails to converge means a NaN-like input; there is no
  // log to give.
  if (schur.info() != Eigen::Success) return std::nullopt;
  const ComplexSquare<N>& t0 = schur.matrixT();

  // No real principal log when an eigenvalue is on the closed negative real axis: the
  // diagonal of T is the eigenvalues (the same ones Eigen::EigenSolver reports).
  const double cut = kBranchCutTolerance * m.norm();
  for (int i = 0; i < N; ++i) {
    const Complex lambda = t0(i, i);
    if (std::abs(lambda.imag()) <= cut && lambda.real() <= cut) return std::nullopt;
  }

  // Inverse scaling: T <- T^{1/2} until ||T - I||_1 is small. Keep the eigenvalues' roots
  // to form the diagonal of T - I without cancellation:
  // λ^{1/2^k} - 1 = (λ - 1) / Π_{j=1..k} (1 + λ^{1/2^j}).
  const ComplexSquare<N> identity = ComplexSquare<N>::Identity();
  ComplexSquare<N> t = t0;
  Eigen::Matrix<Complex, N, 1> denominator = Eigen::Matrix<Complex, N, 1>::Ones();
  int k = 0;
  while (norm1<N>(t - identity) > kSquareRootTarget && k < kMaxSquareRoots) {
    t = sqrt_upper_triangular<N>(t);
    for (int i = 0; i < N; ++i) denominator(i) *= 1.0 + t(i, i);
    ++k;
  }
  ComplexSquare<N> x = t - identity;
  for (int i = 0; i < N; ++i) x(i, i) = (t0(i, i) - 1.0) / denominator(i);

  // Padé approximant of log(I + X) by quadrature: Σ w_j X (I + x_j X)^-1 (all factors are
  // upper triangular and commute).
  ComplexSquare<N> log_t = ComplexSquare<N>::Zero();
  for (std::size_t j = 0; j < kGaussNodes.size(); ++j) {
    const ComplexSquare<N> shifted = identity + kGaussNodes[j] * x;
    log_t += kGaussWeights[j] * shifted.template triangularView<Eigen::Upper>().solve(x);
  }
  log_t *= std::ldexp(1.0, k);

  // The diagonal and superdiagonal directly from the eigenvalues (Al-Mohy & Higham 2012,
  // Algorithm 4.1, steps 30-33): exact up to rounding, where the Padé result can lose digits
  // to the 2^k factor.
  for (int i = 0; i < N; ++i) log_t(i, i) = std::log(t0(i, i));
  for (int i = 0; i + 1 < N; ++i) {
    log_t(i, i + 1) = t0(i, i + 1) * log_divided_difference(t0(i, i), t0(i + 1, i + 1));
  }

  // Back to M's basis; the principal log of a real matrix is real, so the imaginary part
  // is rounding.
  const ComplexSquare<N>& u = schur.matrixU();
  return Square<N>((u * log_t * u.adjoint()).real());
}

// A homogeneous matrix (last row 0 0 0 1) has a log with last row 0, and a matrix with last
// row 0 an exponential with last row 0 0 0 1 (both are block triangular): set those rows
// exactly, so log4 blends stay affine bit for bit.
bool last_row_is(const Mat4& m, double corner) {
  return m(3, 0) == 0.0 && m(3, 1) == 0.0 && m(3, 2) == 0.0 && m(3, 3) == corner;
}

}  // namespace

Mat3 exp_matrix(const Mat3& m) { return exp_matrix_impl<3>(m); }

Mat4 exp_matrix(const Mat4& m) {
  Mat4 e = exp_matrix_impl<4>(m);
  if (last_row_is(m, 0.0)) e.row(3) << 0.0, 0.0, 0.0, 1.0;
  return e;
}

std::optional<Mat3> log_matrix(const Mat3& m) { return log_matrix_impl<3>(m); }

std::optional<Mat4> log_matrix(const Mat4& m) {
  std::optional<Mat4> log = log_matrix_impl<4>(m);
  if (log && last_row_is(m, 1.0)) log->row(3).setZero();
  return log;
}

}  // namespace probedeform
