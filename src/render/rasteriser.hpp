#pragma once
// A small z-buffered software rasteriser: shaded triangles, splats for points, Gaussians as
// their projected ellipses, and thick line segments (the probes' axes), in double precision
// and one fixed order, so a scene gives the same pixels on every machine. Lighting: a head
// light (Lambert, two-sided) plus ambient; colours are linear-blended per pixel.
#include <vector>

#include "render/camera.hpp"
#include "render/image.hpp"

namespace probedeform::render {

// gaussian()'s ellipse: 2σ, where a splat's own density has fallen to e^-2 of its peak.
inline constexpr double kGaussianSigmas = 2.0;
inline constexpr double kGaussianBlur = 0.25;  // px²: half a pixel's standard deviation
// Its rim: one pixel, at a little over half the brightness, enough to part two ellipses of
// the same colour and little enough to leave the fill's colour readable.
inline constexpr double kGaussianRim = 1.0;
inline constexpr double kGaussianRimShade = 0.55;

class Rasteriser {
 public:
  Rasteriser(const Camera& camera, int width, int height, Rgb background);

  // A triangle with a colour per corner, shaded by its face normal against the view.
  void triangle(const Vec3& a, const Vec3& b, const Vec3& c, Rgb colour_a, Rgb colour_b, Rgb colour_c);
  // A point: a disc of `radius_pixels` facing the eye, shaded like a small sphere.
  void splat(const Vec3& position, double radius_pixels, Rgb colour);
  // A 3D Gaussian of covariance `covariance` (world units²) at `position`: the ellipse
  // {u : uᵀ Σ₂⁻¹ u <= kGaussianSigmas²} of its projected covariance Σ₂ = P Σ Pᵀ (P the
  // projection's jacobian() at the centre, plus kGaussianBlur px² so that a splat seen
  // edge on still shows as a line), unshaded: `colour` blended at `opacity` (0..1) over
  // what is drawn, with a rim kGaussianRim px wide darkened to kGaussianRimShade, so that
  // overlapping ellipses stay apart. A uniformly filled ellipse at 2σ has second moments
  // Σ₂ itself. Blending is in drawing order: draw Gaussians far to near. Pixels behind
  // something drawn (the depth test) are left; drawn ones take the centre's depth.
  void gaussian(const Vec3& position, const Mat3& covariance, Rgb colour, double opacity);
  // A segment `width_pixels` wide, unshaded, drawn over surfaces it is in front of.
  void segment(const Vec3& a, const Vec3& b, double width_pixels, Rgb colour);

  const Image& image() const { return image_; }
  Image& image() { return image_; }
  const Projection& projection() const { return projection_; }

 private:
  void shade(int x, int y, double depth, Rgb colour);

  Projection projection_;
  Image image_;
  std::vector<double> depth_;
};

}  // namespace probedeform::render
