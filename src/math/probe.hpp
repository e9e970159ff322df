#pragma once
// A probe and its 12 numbers (math.md "Probe" and "Parameters"; Kaji & Liu 2014, 3.2-3.3).
//
//   paper            code
//   P, P'            rest, pose        frames M0, M (columns 0..2 of L: axes, T: centre)
//   A = M M0^-1      transform(...)    the probe's affine map
//   Â = R S          polar of linear part
//   ψ(A)             parametrise       ω = log R, Y = log S, t
//   φ(u)             compose
#include <optional>

#include "math/types.hpp"

namespace probedeform {

// ψ(A): ω (3, on the chosen branch), Y (6: symmetric), t (3); plus the centre c, which is
// the probe's rest position rather than a blended parameter.
struct ProbeParameters {
  Vec3 omega = Vec3::Zero();         // rotation vector of R
  Mat3 log_stretch = Mat3::Zero();   // Y = log S, symmetric
  Vec3 displacement = Vec3::Zero();  // t = T(M) - c
  Vec3 centre = Vec3::Zero();        // c = T(M0)
};

// A = M M0^-1.
Mat4 probe_transform(const Mat4& rest, const Mat4& pose);

// The parameters of the probe that takes frame `rest` to frame `pose`. ω is the principal
// log of R, or the log nearest to `rotation_near` when given (a rig's stated axis and
// angle, or the previous key's ω). Precondition: both frames have det L > 0.
ProbeParameters parametrise(const Mat4& rest, const Mat4& pose,
                            const std::optional<Vec3>& rotation_near = std::nullopt);

// φ: the transform A with Â = exp([ω]x) exp(Y) and A x = Â (x - c) + c + t.
Mat4 compose(const ProbeParameters& parameters);

}  // namespace probedeform
