#pragma once
// A pinhole camera: eye `from`, looking `at`, `up` the world direction that points up in
// the picture, vertical field of view in degrees. Pixels: x right, y down, (0, 0) the
// top-left pixel's corner; pixel (i, j) is centred at (i + ½, j + ½).
#include <optional>

#include "math/types.hpp"

namespace probedeform::render {

struct Camera {
  Vec3 from = Vec3(0, -5, 0);
  Vec3 at = Vec3::Zero();
  Vec3 up = Vec3::UnitZ();
  double fov_degrees = 35.0;
};

// Throws InputError "--camera: <what>" for non-finite values, from == at, up parallel to
// the view direction (or zero), fov outside (0, 180).
void check_camera(const Camera& camera);

// A camera that shows the box [low, high] whole in a width x height picture, seen from the
// front (-y), a little above and to the right, z up; the box fills about 80% of the frame.
Camera frame_box(const Vec3& low, const Vec3& high, int width, int height);

// World to picture for one camera and picture size.
class Projection {
 public:
  Projection(const Camera& camera, int width, int height);  // check_camera first

  struct Pixel {
    double x, y;   // picture coordinates
    double depth;  // distance along the view direction (> 0 in front of the eye)
  };
  // Nothing for points at or behind the eye's plane (depth <= 1e-9 of the distance to `at`).
  std::optional<Pixel> project(const Vec3& world) const;
  // The unit direction from the eye to `world`, and the view direction.
  Vec3 ray_to(const Vec3& world) const;
  const Vec3& forward() const { return forward_; }
  // World length that covers one pixel at `depth`.
  double pixel_size_at(double depth) const;
  // The derivative of project()'s (x, y) with respect to the world position at `world`
  // (pixels per unit, 2x3): what maps a small world covariance Σ to the picture's, P Σ Pᵀ.
  // Zero for a point project() refuses.
  Eigen::Matrix<double, 2, 3> jacobian(const Vec3& world) const;

 private:
  Vec3 from_, forward_, right_, down_;
  double focal_;  // pixels per unit at depth 1
  double near_;
  int width_, height_;
};

}  // namespace probedeform::render
