#include "render/camera.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "util/error.hpp"

namespace probedeform::render {

namespace {

// up counts as parallel to the view direction when |forward x up| / |up| is below this
// (the sine of the angle between them, about 0.2 micro-degrees).
constexpr double kParallelSine = 1e-9;
// Points nearer the eye's plane than this fraction of the eye-to-target distance are not
// projected (their picture coordinates would overflow).
constexpr double kNearFraction = 1e-9;

constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;

bool finite(const Vec3& v) { return v.allFinite(); }

}  // namespace

void check_camera(const Camera& camera) {
  if (!finite(camera.from) || !finite(camera.at) || !finite(camera.up) || !std::isfinite(camera.fov_degrees)) {
    throw InputError("--camera: not a finite number");
  }
  const Vec3 view = camera.at - camera.from;
  if (view == Vec3::Zero()) throw InputError("--camera: from and at are the same point");
  if (camera.up == Vec3::Zero()) throw InputError("--camera: up is the zero vector");
  if (view.normalized().cross(camera.up.normalized()).norm() < kParallelSine) {
    throw InputError("--camera: up is parallel to the view direction");
  }
  if (!(camera.fov_degrees > 0.0 && camera.fov_degrees < 180.0)) {
    char got[32];
    std::snprintf(got, sizeof got, "%g", camera.fov_degrees);
    throw InputError(std::string("--camera: fov must be in (0, 180) degrees, got ") + got);
  }
}

// The box's bounding sphere (radius R) fits the narrower half field of view θ with a 10%
// margin: sin θ = 1.1 R / distance. A box that is one point gets R = 1.
Camera frame_box(const Vec3& low, const Vec3& high, int width, int height) {
  constexpr double fov = 35.0;
  constexpr double margin = 1.1;
  const Vec3 centre = 0.5 * (low + high);
  double radius = 0.5 * (high - low).norm();
  if (!(radius > 0.0) || !std::isfinite(radius)) radius = 1.0;
  const double half_vertical = 0.5 * fov * kRadiansPerDegree;
  const double aspect = static_cast<double>(std::max(width, 1)) / static_cast<double>(std::max(height, 1));
  const double half_horizontal = std::atan(std::tan(half_vertical) * aspect);
  const double half = std::min(half_vertical, half_horizontal);
  const double distance = margin * radius / std::sin(half);
  Camera camera;
  camera.at = centre;
  camera.from = centre + distance * Vec3(0.35, -1.0, 0.45).normalized();  // front, right, above
  camera.up = Vec3::UnitZ();
  camera.fov_degrees = fov;
  return camera;
}

Projection::Projection(const Camera& camera, int width, int height)
    : from_(camera.from), width_(width), height_(height) {
  check_camera(camera);
  const Vec3 view = camera.at - camera.from;
  forward_ = view.normalized();
  right_ = forward_.cross(camera.up).normalized();
  down_ = forward_.cross(right_);
  focal_ = 0.5 * height / std::tan(0.5 * camera.fov_degrees * kRadiansPerDegree);
  near_ = kNearFraction * view.norm();
}

std::optional<Projection::Pixel> Projection::project(const Vec3& world) const {
  const Vec3 d = world - from_;
  const double depth = d.dot(forward_);
  if (!(depth > near_)) return std::nullopt;
  return Pixel{0.5 * width_ + focal_ * d.dot(right_) / depth, 0.5 * height_ + focal_ * d.dot(down_) / depth, depth};
}

Vec3 Projection::ray_to(const Vec3& world) const { return (world - from_).normalized(); }

double Projection::pixel_size_at(double depth) const { return depth / focal_; }

// x = W/2 + f (d · right) / depth, depth = d · forward, d = world - from: the quotient rule
// gives ∂x/∂world = f / depth · (right - (d · right) / depth · forward), and the same for y.
Eigen::Matrix<double, 2, 3> Projection::jacobian(const Vec3& world) const {
  Eigen::Matrix<double, 2, 3> j = Eigen::Matrix<double, 2, 3>::Zero();
  const Vec3 d = world - from_;
  const double depth = d.dot(forward_);
  if (!(depth > near_)) return j;
  const double scale = focal_ / depth;
  j.row(0) = scale * (right_ - d.dot(right_) / depth * forward_).transpose();
  j.row(1) = scale * (down_ - d.dot(down_) / depth * forward_).transpose();
  return j;
}

}  // namespace probedeform::render
