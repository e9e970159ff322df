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

// Of the finite points within the float backends' range only (deform/point_isolation.hpp's
// kFloatCoordinateLimit), so that one NaN, infinity or 1e308 does not hide the rest's
// extent. No such point gives the zero box.
Bounds bounds_of(std::span<const double> xyz);

}  // namespace probedeform
