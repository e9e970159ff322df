#pragma once
// Blending probes' transforms with per-point weights: every blend mode of math.md
// ("Blend modes"). One function per mode, chosen once at the entry point `blend`: dense
// (every probe of a span) or sparse (the probes of an index list), the same formulas.
//
// Weights come per component (rotation, stretch, translation); where a mode blends a
// quantity that mixes components (se3's twist, dq's rigid motion, log3's log Â, log4's log
// A, linear's A) that quantity takes the rotation weights; Ȳ or S̄ take the stretch
// weights; t̄ and c̄ take the translation weights. With one common weight setting (the
// usual case) all three spans are the same.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "math/dual_quaternion.hpp"
#include "math/probe.hpp"
#include "math/se3.hpp"
#include "math/types.hpp"

namespace probedeform {

enum class BlendMode { Lie, LieOrigin, Se3, Log3, Log4, Quat, Dq, Linear };

// "lie", "lie-origin", "se3", "log3", "log4", "quat", "dq", "linear".
std::optional<BlendMode> parse_blend_mode(std::string_view name);
std::string_view blend_mode_name(BlendMode mode);
// All modes, in the order above (for tests and benchmarks).
std::span<const BlendMode> all_blend_modes();

// What the blend of one mode needs from one probe, computed once per frame.
struct BlendProbe {
  ProbeParameters parameters;                    // ω, Y, t, c
  Mat3 linear = Mat3::Identity();                // Â
  Vec3 offset = Vec3::Zero();                    // T(A) = A(0)
  Mat3 stretch = Mat3::Identity();               // S = exp(Y)
  Twist twist;                                   // se3: log of G: x -> R (x - c) + c + t
  Mat3 log_linear = Mat3::Zero();                // log3: principal log Â
  Mat4 log_transform = Mat4::Zero();             // log4: principal log A
  Quaternion rotation = Quaternion(1, 0, 0, 0);  // quat, dq: q of R with w >= 0
  DualQuaternion motion;                         // dq: G as a unit dual quaternion, real.w >= 0
};

// Precompute for `mode`. Throws InputError naming `probe_name` when the mode cannot
// represent the probe: log3/log4 with no real principal log; se3 with a whole number of
// turns and a sideways translation (no screw motion on that branch).
BlendProbe prepare_blend_probe(BlendMode mode, const ProbeParameters& parameters, std::string_view probe_name);

// Per-point weights, one entry per probe in each span (all of the same length), already
// normalised, masked and enveloped: what is left, 1 - Σw, belongs to the identity.
struct BlendWeights {
  std::span<const double> rotation;
  std::span<const double> stretch;
  std::span<const double> translation;
};

// The blended affine map at one point. All weights 0 gives the identity; w = e_k gives
// probe k's transform exactly (to rounding).
Affine blend(BlendMode mode, std::span<const BlendProbe> probes, const BlendWeights& weights);

// The same blend over the probes `indices` alone (strictly increasing, each < probes.size()),
// weights[j] belonging to probe indices[j] (each span indices.size() long): to the last bit
// what the dense blend() gives with these weights at those probes and 0 at every other,
// for finite probe data. The same formulas visit the listed probes in the same order, and
// quat's and dq's sign reference is the same first probe of nonzero weight. For callers
// that know which probes can weigh at a point (the deformer's probe grid): the cost is that
// of the listed probes, and they stay where they are (no copy into a contiguous array).
Affine blend(BlendMode mode, std::span<const BlendProbe> probes, std::span<const std::uint32_t> indices,
             const BlendWeights& weights);

}  // namespace probedeform
