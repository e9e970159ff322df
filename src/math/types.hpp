#pragma once
// Matrix conventions for all of probedeform: column vectors (x' = A x), 4x4 homogeneous
// matrices whose last row is (0 0 0 1). Files store matrices row-major; in memory they are
// Eigen matrices and the storage order is Eigen's business.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()
#include <Eigen/LU>        // determinant(), inverse() of fixed-size matrices

namespace probedeform {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

// L(M): the 3x3 linear part of a homogeneous matrix.
inline Mat3 linear_part(const Mat4& m) { return m.topLeftCorner<3, 3>(); }
// T(M): its translation column.
inline Vec3 translation_part(const Mat4& m) { return m.topRightCorner<3, 1>(); }

// The homogeneous matrix with linear part `linear` and translation `translation`.
inline Mat4 make_affine(const Mat3& linear, const Vec3& translation) {
  Mat4 m = Mat4::Identity();
  m.topLeftCorner<3, 3>() = linear;
  m.topRightCorner<3, 1>() = translation;
  return m;
}

// An affine map x -> linear x + offset, the result of a blend at one point.
struct Affine {
  Mat3 linear = Mat3::Identity();
  Vec3 offset = Vec3::Zero();

  Vec3 apply(const Vec3& x) const { return linear * x + offset; }
  Mat4 matrix() const { return make_affine(linear, offset); }
};

}  // namespace probedeform
