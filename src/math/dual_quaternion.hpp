#pragma once
// Unit quaternions (Eigen's) and unit dual quaternions for rigid motions, as used by the
// `quat` and `dq` blend modes (Kavan et al. 2008, dual quaternion linear blending).
#include <Eigen/Geometry>

#include "math/types.hpp"

namespace probedeform {

using Quaternion = Eigen::Quaterniond;

// q = real + ε dual. A unit dual quaternion represents x -> R(real) x + translation with
// dual = ½ (0, translation) · real.
struct DualQuaternion {
  Quaternion real = Quaternion(1, 0, 0, 0);
  Quaternion dual = Quaternion(0, 0, 0, 0);
};

// The unit dual quaternion of x -> R(rotation) x + translation.
DualQuaternion make_dual_quat(const Quaternion& rotation, const Vec3& translation);

// Weighted sum Σ w_i q_i (no normalisation); callers align signs first.
DualQuaternion& add_scaled(DualQuaternion& sum, double weight, const DualQuaternion& q);

// Normalise by |real|, then the rigid motion as (R, translation). A zero real part
// (a blend that cancels) gives the identity.
Affine rigid_motion(const DualQuaternion& q);

// Quaternion helpers: q·p as 4-vectors, scaled sum, normalise-or-identity.
double dot(const Quaternion& a, const Quaternion& b);
Quaternion& add_scaled(Quaternion& sum, double weight, const Quaternion& q);
// q / |q|, or the identity when |q| = 0 (a blend whose weights cancel).
Quaternion normalised_or_identity(const Quaternion& q);

}  // namespace probedeform
