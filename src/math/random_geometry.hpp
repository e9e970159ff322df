#pragma once
// Seeded random geometry for property tests and benchmarks: vectors, rotations, stretches,
// frames with det > 0 and their poses, drawn from util/seeded_random.hpp.
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

#include "math/types.hpp"
#include "util/seeded_random.hpp"

namespace probedeform {

class RandomGeometry {
 public:
  explicit RandomGeometry(std::uint64_t seed) : engine_(seed) {}

  double uniform(double lo, double hi) { return engine_.uniform(lo, hi); }

  Vec3 vector(double scale = 1.0) {
    return Vec3(uniform(-scale, scale), uniform(-scale, scale), uniform(-scale, scale));
  }

  Vec3 unit_vector() {
    Vec3 v;
    do v = vector();
    while (v.norm() < 0.1 || v.norm() > 1.0);
    return v.normalized();
  }

  // n unit vectors, interleaved (x0 y0 z0 x1 ...): a normal attribute.
  std::vector<double> unit_vectors(std::size_t n) {
    std::vector<double> xyz(3 * n);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 u = unit_vector();
      for (int k = 0; k < 3; ++k) xyz[3 * i + static_cast<std::size_t>(k)] = u[k];
    }
    return xyz;
  }

  // A rotation about a random axis by an angle in [0, max_angle].
  Mat3 rotation(double max_angle = std::numbers::pi) {
    return Eigen::AngleAxisd(uniform(0.0, max_angle), unit_vector()).toRotationMatrix();
  }

  // Symmetric positive definite with eigenvalues in [lo, hi].
  Mat3 stretch(double lo = 0.7, double hi = 1.4) {
    const Mat3 q = rotation();
    const Vec3 d(uniform(lo, hi), uniform(lo, hi), uniform(lo, hi));
    return q * d.asDiagonal() * q.transpose();
  }

  // A frame (det L > 0) near `position`: rotated, mildly stretched axes.
  Mat4 frame(double position_scale = 2.0) {
    return make_affine(rotation() * stretch(0.6, 1.6), vector(position_scale));
  }

  // A pose of `rest`: rest's axes turned by at most max_angle and mildly stretched,
  // and its centre moved.
  Mat4 pose_of(const Mat4& rest, double max_angle = 1.5) {
    const Mat3 change = rotation(max_angle) * stretch();
    return make_affine(change * linear_part(rest), translation_part(rest) + vector(0.5));
  }

  // A random rigid motion of the whole scene.
  Mat4 rigid_motion() { return make_affine(rotation(), vector(3.0)); }

  SeededRandom& engine() { return engine_; }

 private:
  SeededRandom engine_;
};

}  // namespace probedeform
