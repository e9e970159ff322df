#include "cli/bounds.hpp"

namespace probedeform {

Bounds bounds_of(std::span<const double> xyz) {
  if (xyz.size() < 3) return {};
  Bounds b{Vec3(xyz[0], xyz[1], xyz[2]), Vec3(xyz[0], xyz[1], xyz[2])};
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const Vec3 p(xyz[i], xyz[i + 1], xyz[i + 2]);
    b.min = b.min.cwiseMin(p);
    b.max = b.max.cwiseMax(p);
  }
  return b;
}

}  // namespace probedeform
