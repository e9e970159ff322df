#pragma once
// The local origin o of the float backends (--backend simd, vulkan): they compute x - o in
// double, round it to float and blend relative to o, so that float's rounding is relative
// to the scene's extent, not to its distance from the world origin.
//
// o comes from the rig alone, never from the points: the centre of the box of the probes'
// weight and blend centres (the world origin for a rig without probes; a non-finite centre
// is left out). So a point's result depends only on that point and the rig: not on which
// other points share its chunk, how a call is cut into chunks or threads, nor on a bad
// point elsewhere (math.md's "each point stands alone").
//
// Accuracy: a blend's float error is about 1e-7 of |x - o| and of |c̄ - o|, times |J - I|
// (the float part of a result is its displacement, simd_kernel.inc store_positions): for a
// point among the probes, 1e-7 of the rig's extent; for one far from them, 1e-7 of its
// distance, as it was with a point of the cloud for o, where c̄ - o is that far instead.
#include "deform/deform_frame.hpp"
#include "math/types.hpp"

namespace probedeform {

Vec3 float_origin(const DeformFrame& frame);
// One origin for both frames of --velocity-from-motion: the box over both rigs' centres.
Vec3 float_origin(const DeformFrame& before, const DeformFrame& after);

}  // namespace probedeform
