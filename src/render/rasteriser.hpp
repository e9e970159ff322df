#pragma once
// A small z-buffered software rasteriser: shaded triangles, splats for points, and thick
// line segments (the probes' axes), in double precision and one fixed order, so a scene
// gives the same pixels on every machine. Lighting: a head light (Lambert, two-sided) plus
// ambient; colours are linear-blended per pixel.
#include <vector>

#include "render/camera.hpp"
#include "render/image.hpp"

namespace probedeform::render {

class Rasteriser {
 public:
  Rasteriser(const Camera& camera, int width, int height, Rgb background);

  // A triangle with a colour per corner, shaded by its face normal against the view.
  void triangle(const Vec3& a, const Vec3& b, const Vec3& c, Rgb colour_a, Rgb colour_b, Rgb colour_c);
  // A point: a disc of `radius_pixels` facing the eye, shaded like a small sphere.
  void splat(const Vec3& position, double radius_pixels, Rgb colour);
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
