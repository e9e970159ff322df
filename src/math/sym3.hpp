#pragma once
// Symmetric 3x3 matrices sym(3) and symmetric positive definite ones: closed-form exp and log
// through the eigenvalues alone (Newton's divided-difference form of the spectral
// function, f(Y) = f[λ1] I + f[λ1,λ2](Y-λ1) + f[λ1,λ2,λ3](Y-λ1)(Y-λ2)). No eigenvectors are
// needed, so the result stays exact at repeated and near-repeated eigenvalues.
#include <array>

#include "math/types.hpp"

namespace probedeform {

// The closed forms themselves, on 6 numbers, are in math/sym3_closed_form.hpp.

// Eigenvalues of (Y + Yᵀ)/2 in descending order, by the trigonometric closed form.
std::array<double, 3> eigenvalues_sym(const Mat3& y);

// exp(Y) for Y in sym(3): symmetric positive definite.
Mat3 exp_sym(const Mat3& y);

// log(S) for S symmetric positive definite: symmetric. Precondition: S is SPD (callers
// reject singular and mirrored frames); eigenvalues <= 0 are clamped to the smallest
// positive double so that the result is never NaN.
Mat3 log_sym(const Mat3& s);

}  // namespace probedeform
