#pragma once
// General (non-symmetric) matrix exponential and principal logarithm, for the `log3` and
// `log4` blend modes. Our own implementation; tests check it against Eigen's
// unsupported MatrixFunctions as an independent computation.
#include <optional>

#include "math/types.hpp"

namespace probedeform {

// exp(M) by scaling and squaring with a Taylor (or Padé) core, accurate to ~1e-15
// relative for ||M|| up to hundreds.
Mat3 exp_matrix(const Mat3& m);
Mat4 exp_matrix(const Mat4& m);

// The principal logarithm (eigenvalues of the log with imaginary part in (-π, π)), by
// inverse scaling and squaring. nullopt when M has no real principal log: an eigenvalue
// on the closed negative real axis (including 0).
std::optional<Mat3> log_matrix(const Mat3& m);
std::optional<Mat4> log_matrix(const Mat4& m);

}  // namespace probedeform
