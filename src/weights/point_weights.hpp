#pragma once
// Per-point probe weights (math.md "Weights"; Kaji & Liu 2014, section 4.1): the raw
// falloff of each probe at the point's input position, then normalisation, then the mask
// and the envelope. Whatever weight is left, 1 - Σw, belongs to the identity.
#include <span>

#include "math/types.hpp"
#include "weights/weight_settings.hpp"

namespace probedeform {

// What the weights need of one probe.
struct WeightProbe {
  Vec3 centre = Vec3::Zero();  // c_i, the rest position
  double radius = 1.0;         // r_i
  double strength = 1.0;       // s_i
};

// Below this distance, relative to its radius, a point takes an inverse-weight probe alone
// (its weight would be infinite).
inline constexpr double kOnCentreDistance = 1e-12;

// Raw falloff weights from squared distances d_i² (one per probe), into `out`, then
// normalised. The inverse mode's on-centre rule gives e_i here and skips normalisation.
// Precondition: settings.falloff is not Harmonic (meshes only); every span has the
// probes' length.
void falloff_weights(const WeightSettings& settings, std::span<const WeightProbe> probes,
                     std::span<const double> squared_distances, std::span<double> out);

// w / Σw and friends, in place.
void normalise_weights(Normalisation normalisation, std::span<double> weights);

// The complete weights of one component at point x: falloff, normalisation, then every
// weight times `scale` (the point's mask times the rig's envelope). `squared_distances`
// is scratch of the probes' length.
void point_weights(const WeightSettings& settings, std::span<const WeightProbe> probes, const Vec3& x, double scale,
                   std::span<double> squared_distances, std::span<double> out);

// f(u) of a curve: piecewise linear through its points, clamped to the end values.
double evaluate_curve(std::span<const std::pair<double, double>> curve, double u);

}  // namespace probedeform
