#pragma once
// The splat block tests' inputs (tests/math/splat_block_test.cpp, splat_block_float_test.cpp):
// one splat's J, R_J, shape and harmonics, seeded, and a lane of a block filled with them.
#include <array>
#include <cstddef>

#include <Eigen/Geometry>

#include "math/splat_block.hpp"
#include "math/splat_covariance.hpp"
#include "support/random_rig.hpp"

namespace probedeform::testing {

// One splat's inputs, as the scalar rules take them.
struct Splat {
  Mat3 j = Mat3::Identity(), r = Mat3::Identity();
  SplatShape shape;
  std::array<double, 45> f_rest{};
};

// Random turns, stretches, shears and mirrors, log scales in [-9, 2], unnormalised rot.
inline Splat random_splat(RandomGeometry& random) {
  Splat s;
  s.r = random.rotation();
  s.j = random.rotation() * random.stretch(0.2, 5.0) * random.rotation();
  if (random.uniform(0, 1) < 0.2) s.j(0, 1) += random.uniform(-2, 2);  // a shear
  if (random.uniform(0, 1) < 0.2) s.j.col(0) = -s.j.col(0);            // a mirror
  s.shape.log_scale = Vec3(random.uniform(-9, 2), random.uniform(-9, 2), random.uniform(-9, 2));
  const Eigen::Quaterniond q(random.rotation());
  s.shape.rotation = Vec4(q.w(), q.x(), q.y(), q.z()) * random.uniform(-20.0, 20.0);  // unnormalised
  for (double& c : s.f_rest) c = random.uniform(-0.5, 0.5);
  return s;
}

// Lane l of `block` holds s (rounded to the block's type).
template <class T, std::size_t N>
void put(SplatBlockOf<T, N>& block, std::size_t l, const Splat& s) {
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      block.linear[static_cast<std::size_t>(3 * i + k)][l] = static_cast<T>(s.j(i, k));
      block.rotation[static_cast<std::size_t>(3 * i + k)][l] = static_cast<T>(s.r(i, k));
    }
  }
  for (std::size_t k = 0; k < 3; ++k) {
    block.log_scale[k][l] = static_cast<T>(s.shape.log_scale(static_cast<Eigen::Index>(k)));
  }
  for (std::size_t k = 0; k < 4; ++k) block.rot[k][l] = static_cast<T>(s.shape.rotation(static_cast<Eigen::Index>(k)));
  for (std::size_t c = 0; c < 45; ++c) block.f_rest[c][l] = static_cast<T>(s.f_rest[c]);
}

}  // namespace probedeform::testing
