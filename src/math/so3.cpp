#include "math/so3.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "math/so3_closed_form.hpp"

namespace probedeform {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
using detail::kSmallAngle;

}  // namespace

Mat3 skew(const Vec3& w) {
  Mat3 m;
  m << 0.0, -w.z(), w.y(),  //
      w.z(), 0.0, -w.x(),   //
      -w.y(), w.x(), 0.0;
  return m;
}

Mat3 exp_so3(const Vec3& omega) { return detail::exp_so3_closed_form(omega); }

Vec3 log_so3(const Mat3& r) {
  // The axis times sin θ comes from the skew part; cos θ from the trace. atan2 of the two
  // is accurate at every angle, unlike acos near 0 and π.
  const Vec3 axis_sin(0.5 * (r(2, 1) - r(1, 2)), 0.5 * (r(0, 2) - r(2, 0)), 0.5 * (r(1, 0) - r(0, 1)));
  const double sin_theta = axis_sin.norm();
  const double cos_theta = std::clamp(0.5 * (r.trace() - 1.0), -1.0, 1.0);
  const double theta = std::atan2(sin_theta, cos_theta);
  if (theta < kSmallAngle) {
    // θ / sin θ by its series: the skew part already is the log to O(θ³).
    return axis_sin * (1.0 + sin_theta * sin_theta / 6.0);
  }
  if (cos_theta > -0.5) return axis_sin * (theta / sin_theta);
  // Near π the skew part vanishes and gives no axis: read it from the symmetric part,
  // R + Rᵀ = 2 cos θ I + 2 (1 - cos θ) n nᵀ, using its largest diagonal entry.
  const Mat3 outer = (0.5 * (r + r.transpose()) - cos_theta * Mat3::Identity()) / (1.0 - cos_theta);
  int k = 0;
  outer.diagonal().maxCoeff(&k);
  Vec3 axis = outer.col(k) / std::sqrt(std::max(outer(k, k), 0.0));
  // Sign from the (small but reliable) skew part, so the log is continuous in R.
  if (axis.dot(axis_sin) < 0.0) axis = -axis;
  return axis.normalized() * theta;
}

Vec3 log_so3_near(const Mat3& r, const Vec3& near) {
  const Vec3 principal = log_so3(r);
  const double theta = principal.norm();
  if (theta < 1e-12) {
    // R = I: every 2πk rotation about any axis is a log. Keep near's direction.
    const double turns = std::round(near.norm() / kTwoPi);
    return turns == 0.0 ? principal : Vec3(near.normalized() * (turns * kTwoPi));
  }
  // All logs are n (θ + 2πk) for the principal axis n (k < 0 flips the axis). Choose k by
  // projecting near onto n, then compare the neighbours (the projection alone ignores the
  // perpendicular part, which is the same for every k).
  const Vec3 n = principal / theta;
  const double along = near.dot(n);
  const double k0 = std::round((along - theta) / kTwoPi);
  Vec3 best = principal;
  double best_distance = (principal - near).squaredNorm();
  // An integer offset: past 2^53 turns, k0 + 1.0 == k0 and a floating-point loop would
  // never end (found by fuzzing the rig parser with "degrees": 1e300).
  for (int offset = -1; offset <= 1; ++offset) {
    const Vec3 candidate = n * (theta + kTwoPi * (k0 + offset));
    const double distance = (candidate - near).squaredNorm();
    if (distance < best_distance) {
      best = candidate;
      best_distance = distance;
    }
  }
  // At θ = π, -n π is also principal, with its own family -n (π + 2πk) = n (π - 2π(k+1)):
  // already covered by the k above.
  return best;
}

}  // namespace probedeform
