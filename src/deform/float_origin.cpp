#include "deform/float_origin.hpp"

#include <cmath>

namespace probedeform {

namespace {

struct Box {
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);

  void add(const Vec3& c) {
    if (!c.allFinite()) return;
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  void add(const DeformFrame& frame) {
    for (const WeightProbe& w : frame.weight_probes) add(w.centre);
    for (const BlendProbe& p : frame.probes) add(p.parameters.centre);
  }
  // Halves before the sum, so that no two finite centres overflow.
  Vec3 centre() const { return lo.x() <= hi.x() ? Vec3(0.5 * lo + 0.5 * hi) : Vec3::Zero(); }
};

}  // namespace

Vec3 float_origin(const DeformFrame& frame) {
  Box box;
  box.add(frame);
  return box.centre();
}

Vec3 float_origin(const DeformFrame& before, const DeformFrame& after) {
  Box box;
  box.add(before);
  box.add(after);
  return box.centre();
}

}  // namespace probedeform
