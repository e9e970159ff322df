#include "pipeline/bounds.hpp"

#include "deform/point_isolation.hpp"

namespace probedeform {

Bounds bounds_of(std::span<const double> xyz) {
  Bounds b;
  bool first = true;
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const Vec3 p(xyz[i], xyz[i + 1], xyz[i + 2]);
    // A point beyond the float backends' range (computed in double apart) would make the
    // box, and every deviation relative to it, meaningless: the box is of the others.
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() >= kFloatCoordinateLimit) continue;
    b.min = first ? p : Vec3(b.min.cwiseMin(p));
    b.max = first ? p : Vec3(b.max.cwiseMax(p));
    first = false;
  }
  return b;
}

}  // namespace probedeform
