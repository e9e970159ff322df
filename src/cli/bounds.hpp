#pragma once
// The axis-aligned bounding box of interleaved xyz positions.
#include <span>

#include "math/types.hpp"

namespace probedeform {

struct Bounds {
  Vec3 min = Vec3::Zero();
  Vec3 max = Vec3::Zero();
  double diagonal() const { return (max - min).norm(); }
};

// Empty input gives the zero box.
Bounds bounds_of(std::span<const double> xyz);

}  // namespace probedeform
