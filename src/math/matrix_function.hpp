#pragma once
// General (non-symmetric) matrix exponential and principal logarithm, for the `log3` and
// `log4` blend modes. Our own implementation; tests check it against Eigen's
// unsupported MatrixFunctions as an independent computation.
#include <optional>

#include "math/types.hpp"

namespace probedeform {

// exp(M) by scaling and squaring with a Padé core (Higham 2005), accurate to ~1e-15
// relative for ||M|| <= 1 and to a few ε ||M|| beyond (exp's own condition number grows
// like ||M||: ~2e-12 at ||M||_F = 300). A 4x4 M with last row 0 gives last row (0 0 0 1)
// exactly.
Mat3 exp_matrix(const Mat3& m);
Mat4 exp_matrix(const Mat4& m);

// The principal logarithm (eigenvalues of the log with imaginary part in (-π, π)), by
// inverse scaling and squaring. nullopt when M has no real principal log: an eigenvalue
// on the closed negative real axis (including 0), where "on" means within 64 ε ||M||_F
// (rounding), so a computed half turn or a numerically singular M gives nullopt, and
// non-finite input. Near the axis the log is ill-conditioned (a rotation by π - δ: error
// ~ ε π/δ); near the identity it keeps full relative accuracy. A 4x4 M with last row
// (0 0 0 1) gives a log with last row 0 exactly.
std::optional<Mat3> log_matrix(const Mat3& m);
std::optional<Mat4> log_matrix(const Mat4& m);

}  // namespace probedeform
