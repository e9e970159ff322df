// Right polar decomposition by the scaled Newton iteration
//   R_0 = A,  R_{k+1} = ½ (ζ_k R_k + ζ_k^-1 R_k^-T),  ζ_k = |det R_k|^{-1/3}
// (Higham, "Computing the polar decomposition, with applications", SIAM J. Sci. Stat.
// Comput. 7(4), 1986). R_k converges quadratically to A's orthogonal polar factor, in fewer
// than ten steps for any condition number below 1/ε; S = Rᵀ A.
//
// Cases:
//   det A > 0: R is a rotation, S symmetric positive definite.
//   det A < 0: R is A's orthogonal polar factor, with det R = -1 (a reflection), and S is
//              still symmetric positive definite. The parameters of math.md never see this
//              (frames with det <= 0 are rejected upstream).
//   A singular to working precision: from the SVD, R = U Vᵀ with the sign of the last
//              singular pair chosen so that det R = +1, and S positive semi-definite.
#include "math/polar.hpp"

#include <cmath>
#include <limits>

#include <Eigen/LU>
#include <Eigen/SVD>

namespace probedeform {

namespace {

constexpr double kEpsilon = std::numeric_limits<double>::epsilon();

// Newton steps are never needed beyond ~10 in double precision; the cap only bounds NaN
// input.
constexpr int kMaxIterations = 50;

// ||R_{k+1} - R_k||_F at which R has converged: a few ulps of ||R||_F = √3.
constexpr double kConverged = 1e-15;

// Once the step is this small the iteration is in its quadratic phase; determinant scaling
// is switched off there so that it cannot slow the last steps (Higham 1986, §3).
constexpr double kStopScaling = 1e-2;

// Below this the steps are rounding noise: stop when one fails to halve the last.
constexpr double kRoundingFloor = 1e-10;

// |det A| <= ε ||A||_F³ means a condition number of ~1/ε or more: Newton's inverses would be
// noise, so the SVD takes over.
constexpr double kSingular = kEpsilon;

Mat3 symmetric_part(const Mat3& m) { return 0.5 * (m + m.transpose()); }

PolarDecomposition polar_by_svd(const Mat3& a) {
  const Eigen::JacobiSVD<Mat3> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 u = svd.matrixU();
  const Mat3 v = svd.matrixV();
  // The smallest singular value is (numerically) zero, so flipping its pair changes U Σ Vᵀ
  // by at most 2 σ_3 and makes R a rotation.
  if ((u * v.transpose()).determinant() < 0.0) u.col(2) = -u.col(2);
  PolarDecomposition p;
  p.rotation = u * v.transpose();
  p.stretch = symmetric_part(p.rotation.transpose() * a);
  return p;
}

}  // namespace

PolarDecomposition polar_decompose(const Mat3& a) {
  if (!a.allFinite()) {
    const Mat3 nan = Mat3::Constant(std::numeric_limits<double>::quiet_NaN());
    return {nan, nan};
  }
  const double size = a.norm();
  if (!(std::abs(a.determinant()) > kSingular * size * size * size)) {
    // Also the zero matrix and a determinant that underflows.
    return polar_by_svd(a);
  }
  Mat3 r = a;
  bool scaled = true;
  double last_step = std::numeric_limits<double>::infinity();
  for (int i = 0; i < kMaxIterations; ++i) {
    const Mat3 inverse_transpose = r.inverse().transpose();
    const double zeta = scaled ? std::cbrt(1.0 / std::abs(r.determinant())) : 1.0;
    const Mat3 next = 0.5 * (zeta * r + inverse_transpose / zeta);
    const double step = (next - r).norm();
    r = next;
    if (step <= kConverged) break;
    if (step < kRoundingFloor && step > 0.5 * last_step) break;
    if (step < kStopScaling) scaled = false;
    last_step = step;
  }
  PolarDecomposition p;
  p.rotation = r;
  p.stretch = symmetric_part(r.transpose() * a);
  return p;
}

}  // namespace probedeform
