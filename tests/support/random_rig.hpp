#pragma once
// Property tests' helpers: the seeded random geometry (math/random_geometry.hpp) and errors.
#include <algorithm>

#include "math/random_geometry.hpp"

namespace probedeform::testing {

using RandomGeometry = probedeform::RandomGeometry;

// Relative difference of two matrices in the Frobenius norm (absolute below norm 1).
template <class A, class B>
double relative_error(const A& a, const B& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

}  // namespace probedeform::testing
