#pragma once
// Rigid motions SE(3) and their Lie algebra se(3): ξ = (ω, u), the screw with rotation
// vector ω and "velocity" u, exp(ξ) = [exp([ω]x), V(ω) u] with
// V(ω) = I + (1-cos θ)/θ² [ω]x + (θ - sin θ)/θ³ [ω]x².
#include <optional>

#include "math/types.hpp"

namespace probedeform {

struct Twist {
  Vec3 omega = Vec3::Zero();  // rotation vector (its branch is kept)
  Vec3 u = Vec3::Zero();      // V(ω)^-1 · translation
};

// The rigid motion x -> exp([ω]x) x + V(ω) u as a homogeneous matrix.
Mat4 exp_se3(const Twist& xi);

// The log of the rigid motion x -> R x + translation on the branch ω of log R (ω must
// satisfy exp_so3(ω) ≈ R). Where V(ω) is singular (|ω| a non-zero multiple of 2π) the
// motion has a log on that branch only if the translation is along the axis; otherwise
// nullopt. "Singular" means V's in-plane gain 2|sin(θ/2)|/θ is below 1e-8 (θ within ~1e-8·θ
// of 2πk); "along" means a sideways part below 1e-9 of the translation; the log is then
// the least-norm u = (n·t) n.
std::optional<Twist> log_se3(const Vec3& omega, const Vec3& translation);

}  // namespace probedeform
