// `render`'s probes: their frames and their axes drawn (render_probes.hpp).
#include "cli/render/probes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "math/probe.hpp"
#include "render/rasteriser.hpp"

namespace probedeform::detail {

using render::Rgb;

namespace {

// The probes' axes, as in the paper's Figure 1: x red, y green, z blue.
constexpr std::array<Rgb, 3> kAxisColours = {Rgb{225, 40, 40}, Rgb{30, 170, 60}, Rgb{40, 90, 235}};
constexpr double kRestAxisWidth = 1.5;   // pixels: thin
constexpr double kPosedAxisWidth = 3.5;  // pixels: thick
// Axis length: half the probe's radius, kept between these fractions of the scene's
// diagonal so that a huge or tiny radius still gives a visible, uncluttered gizmo.
constexpr double kShortestAxis = 0.04, kLongestAxis = 0.15;

Rgb mix(Rgb a, Rgb b, double t) {
  auto channel = [t](std::uint8_t x, std::uint8_t y) {
    return static_cast<std::uint8_t>(std::lround((1.0 - t) * x + t * y));
  };
  return Rgb{channel(a.r, b.r), channel(a.g, b.g), channel(a.b, b.b)};
}

}  // namespace

std::vector<ProbeDrawing> probe_drawings(const Rig& rig, double frame) {
  const std::vector<ProbeAtFrame> posed = evaluate_rig(rig, frame);
  std::vector<ProbeDrawing> drawings;
  for (std::size_t i = 0; i < rig.probes.size(); ++i) {
    const Mat4& rest = rig.probes[i].rest;
    drawings.push_back({rest, compose(posed[i].parameters) * rest, rig.probes[i].radius});  // M = A M0
  }
  return drawings;
}

Vec3 probe_arm(const ProbeDrawing& probe, bool posed, int axis, double diagonal) {
  const double length = std::clamp(0.5 * probe.radius, kShortestAxis * diagonal, kLongestAxis * diagonal);
  const Mat4& frame = posed ? probe.posed : probe.rest;
  return linear_part(frame).col(axis) * (length / linear_part(probe.rest).col(axis).norm());
}

void draw_probes(render::Image& picture, const std::vector<ProbeDrawing>& probes, double diagonal,
                 const render::Camera& camera, Rgb background) {
  if (probes.empty()) return;
  render::Rasteriser overlay(camera, picture.width(), picture.height(), background);
  for (const bool posed : {false, true}) {
    for (const ProbeDrawing& probe : probes) {
      const Vec3 centre = translation_part(posed ? probe.posed : probe.rest);
      for (int axis = 0; axis < 3; ++axis) {
        const Vec3 arm = probe_arm(probe, posed, axis, diagonal);
        const Rgb colour = posed ? kAxisColours[axis] : mix(kAxisColours[axis], background, 0.55);
        overlay.segment(centre, centre + arm, posed ? kPosedAxisWidth : kRestAxisWidth, colour);
      }
    }
  }
  const render::Image& drawn = overlay.image();
  for (int y = 0; y < picture.height(); ++y) {
    for (int x = 0; x < picture.width(); ++x) {
      if (!(drawn.at(x, y) == background)) picture.at(x, y) = drawn.at(x, y);
    }
  }
}

}  // namespace probedeform::detail
