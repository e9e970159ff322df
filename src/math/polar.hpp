#pragma once
// Right polar decomposition A = R S (math.md "Parameters").
#include "math/types.hpp"

namespace probedeform {

struct PolarDecomposition {
  Mat3 rotation;  // R in SO(3) when det A > 0
  Mat3 stretch;   // S symmetric positive definite when det A > 0
};

// A = R S with R orthogonal and S symmetric positive semi-definite; for det A > 0, R is a
// rotation. Newton iteration with determinant scaling (Higham 1986), converged to rounding.
// det A < 0: R is A's orthogonal polar factor, det R = -1, S positive definite. A singular
// to working precision (|det A| <= ε ||A||_F³, zero included): from the SVD, with R chosen
// a rotation. S is symmetric bit for bit. NaN input gives NaN factors.
PolarDecomposition polar_decompose(const Mat3& a);

}  // namespace probedeform
