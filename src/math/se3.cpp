// exp and log of SE(3) with the rotation's branch given (math.md blend mode `se3`).
//
// With θ = |ω|, K = [ω]x, n = ω/θ and h = θ/2:
//   V(ω)    = I + A K + B K²,    A = (1 - cos θ)/θ² = 2 sin²h/θ²,  B = (θ - sin θ)/θ³
//   V(ω)^-1 = I - ½ K + C K²,    C = (1 - h cot h)/θ²
// V fixes the axis (V n = n) and, in the plane ⟂ n, scales by 2|sin h|/θ and rotates: so
// V is singular exactly at θ = 2πk, k >= 1, where it is n nᵀ. Off those angles
//   V^-1 t = (n·t) n + h cot h · t⟂ - ½ ω × t,     t⟂ = t - (n·t) n,
// which keeps the axial part exact however close θ is to 2πk.
#include "math/se3.hpp"

#include <cmath>

#include "math/so3.hpp"

namespace probedeform {

namespace {

// Below this angle A, B and C come from their Taylor series through θ⁸: the first term
// left out is below 1e-18 relative there, while the closed form of B loses 6ε/θ² to
// cancellation (absolute error in V stays ~ε either way).
constexpr double kSmallAngle = 0.1;

// V's gain in the plane ⟂ axis, 2|sin(θ/2)|/θ, below which V counts as singular (θ within
// ~1e-8·θ of 2πk): V^-1 would amplify rounding in the translation by more than 1e8.
constexpr double kSingularGain = 1e-8;

// At a singular V, the translation counts as along the axis when its sideways part is
// below this fraction of it (rounding, or a rig stated to ~9 digits).
constexpr double kAxialTolerance = 1e-9;

}  // namespace

Mat4 exp_se3(const Twist& xi) {
  const Vec3& omega = xi.omega;
  const double theta2 = omega.squaredNorm();
  const double theta = std::sqrt(theta2);
  double a;  // (1 - cos θ)/θ²
  double b;  // (θ - sin θ)/θ³
  if (theta < kSmallAngle) {
    a = 1.0 / 2 - theta2 * (1.0 / 24 - theta2 * (1.0 / 720 - theta2 * (1.0 / 40320 - theta2 / 3628800)));
    b = 1.0 / 6 - theta2 * (1.0 / 120 - theta2 * (1.0 / 5040 - theta2 * (1.0 / 362880 - theta2 / 39916800)));
  } else {
    const double s = std::sin(0.5 * theta);
    a = 2.0 * s * s / theta2;
    b = (theta - std::sin(theta)) / (theta2 * theta);
  }
  const Vec3 w_u = omega.cross(xi.u);
  const Vec3 translation = xi.u + a * w_u + b * omega.cross(w_u);
  return make_affine(exp_so3(omega), translation);
}

std::optional<Twist> log_se3(const Vec3& omega, const Vec3& translation) {
  const double theta2 = omega.squaredNorm();
  const double theta = std::sqrt(theta2);
  Twist xi;
  xi.omega = omega;
  const Vec3 w_t = omega.cross(translation);
  if (theta < kSmallAngle) {
    // θ -> 0: V^-1 -> I.
    const double c =
        1.0 / 12 + theta2 * (1.0 / 720 + theta2 * (1.0 / 30240 + theta2 * (1.0 / 1209600 + theta2 / 47900160)));
    xi.u = translation - 0.5 * w_t + c * omega.cross(w_t);
    return xi;
  }
  const Vec3 n = omega / theta;
  const Vec3 axial = n.dot(translation) * n;
  const Vec3 sideways = translation - axial;
  const double h = 0.5 * theta;
  const double sin_h = std::sin(h);
  if (2.0 * std::abs(sin_h) < kSingularGain * theta) {
    // V = n nᵀ: V u = t is solvable only for t along n, and then its least-norm solution
    // is u = (n·t) n (any sideways u would be annihilated).
    if (sideways.norm() > kAxialTolerance * translation.norm()) return std::nullopt;
    xi.u = axial;
    return xi;
  }
  xi.u = axial + (h * std::cos(h) / sin_h) * sideways - 0.5 * w_t;
  return xi;
}

}  // namespace probedeform
