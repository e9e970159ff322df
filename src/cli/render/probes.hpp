#pragma once
// The probes as `render` draws them, as the paper's Figure 1: from each probe's centre,
// three segments along its frame's axes (x red, y green, z blue), thin and dim at the rest
// frame, thick and bright at the posed frame.
#include <vector>

#include "math/types.hpp"
#include "render/camera.hpp"
#include "render/image.hpp"
#include "rig/rig.hpp"

namespace probedeform::detail {

// A probe as drawn: its rest and posed frames.
struct ProbeDrawing {
  Mat4 rest, posed;
  double radius = 1.0;
};

// Every probe of `rig` at its rest frame and posed at `frame`.
std::vector<ProbeDrawing> probe_drawings(const Rig& rig, double frame);

// Probe axis `axis`'s arm at its rest or posed frame: half the probe's radius long (kept
// between kShortestAxis and kLongestAxis of the scene's diagonal) at rest, and the pose's
// stretch of that when posed.
Vec3 probe_arm(const ProbeDrawing& probe, bool posed, int axis, double diagonal);

// Draws the probes over `picture` (a probe is often inside the surface it deforms), seen
// by `camera`; `diagonal` is the scene's, which sets the arms' length.
void draw_probes(render::Image& picture, const std::vector<ProbeDrawing>& probes, double diagonal,
                 const render::Camera& camera, render::Rgb background);

}  // namespace probedeform::detail
