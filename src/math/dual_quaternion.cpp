// Unit dual quaternions for rigid motions (Kavan, Collins, Žára & O'Sullivan, "Geometric
// skinning with approximate dual quaternion blending", ACM TOG 27(4), 2008).
//
//   paper          code
//   q̂ = q0 + ε qε  DualQuaternion{real, dual}
//   qε = ½ t q0    make_dual_quat: dual = ½ (0, t) · real
//   t = 2 qε q0*   rigid_motion, after dividing both parts by |q0|
#include "math/dual_quaternion.hpp"

namespace probedeform {

DualQuaternion make_dual_quat(const Quaternion& rotation, const Vec3& translation) {
  const Quaternion pure(0.0, translation.x(), translation.y(), translation.z());
  DualQuaternion q;
  q.real = rotation;
  q.dual.coeffs() = 0.5 * (pure * rotation).coeffs();
  return q;
}

DualQuaternion& add_scaled(DualQuaternion& sum, double weight, const DualQuaternion& q) {
  sum.real.coeffs() += weight * q.real.coeffs();
  sum.dual.coeffs() += weight * q.dual.coeffs();
  return sum;
}

Affine rigid_motion(const DualQuaternion& q) {
  const double norm = q.real.norm();
  // A sum of unit quaternions cancels only when the weights do; nothing is left to move.
  if (!(norm > 0.0)) return Affine{};
  const Quaternion real(q.real.coeffs() / norm);
  const Quaternion dual(q.dual.coeffs() / norm);
  // The scalar part of dual · real* is real·dual: zero for a unit dual quaternion, and for
  // a blend the part that is no translation. Taking the vector part drops it.
  Affine motion;
  motion.linear = real.toRotationMatrix();
  motion.offset = 2.0 * (dual * real.conjugate()).vec();
  return motion;
}

double dot(const Quaternion& a, const Quaternion& b) { return a.coeffs().dot(b.coeffs()); }

Quaternion& add_scaled(Quaternion& sum, double weight, const Quaternion& q) {
  sum.coeffs() += weight * q.coeffs();
  return sum;
}

Quaternion normalised_or_identity(const Quaternion& q) {
  const double norm = q.norm();
  return norm > 0.0 ? Quaternion(q.coeffs() / norm) : Quaternion::Identity();
}

}  // namespace probedeform
