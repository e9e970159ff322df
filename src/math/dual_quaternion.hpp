#pragma once
// Unit quaternions (Eigen's) and unit dual quaternions for rigid motions, as used by the
// `quat` and `dq` blend modes (Kavan et al. 2008, dual quaternion linear blending).
#include <Eigen/Geometry>

#include "math/types.hpp"

namespace probedeform {

using Quat = Eigen::Quaterniond;

// q = real + ε dual. A unit dual quaternion represents x -> R(real) x + translation with
// dual = ½ (0, translation) · real.
struct DualQuat {
  Quat real = Quat(1, 0, 0, 0);
  Quat dual = Quat(0, 0, 0, 0);
};

// The unit dual quaternion of x -> R(rotation) x + translation.
DualQuat make_dual_quat(const Quat& rotation, const Vec3& translation);

// Weighted sum Σ w_i q_i (no normalisation); callers align signs first.
DualQuat& add_scaled(DualQuat& sum, double weight, const DualQuat& q);

// Normalise by |real|, then the rigid motion as (R, translation). A zero real part
// (a blend that cancels) gives the identity.
Affine rigid_motion(const DualQuat& q);

// Quaternion helpers: q·p as 4-vectors, scaled sum, normalise-or-identity.
double dot(const Quat& a, const Quat& b);

}  // namespace probedeform
