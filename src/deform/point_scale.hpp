#pragma once
// What every probe's weight at point i is multiplied by (math.md "Weights"): its mask value
// clamped to [0, 1] (1 where `mask` is empty) times the rig's envelope. The deformer's and
// the editor's weights both take it from here.
#include <algorithm>
#include <cstddef>
#include <span>

#include "deform/deform_frame.hpp"

namespace probedeform {

inline double point_scale(const DeformFrame& frame, std::span<const double> mask, std::size_t i) {
  const double m = mask.empty() ? 1.0 : std::clamp(mask[i], 0.0, 1.0);
  return m * frame.weights.envelope;
}

}  // namespace probedeform
