#pragma once
// How a probe's influence falls off with distance and how the raw weights are normalised
// (math.md "Weights"; Kaji & Liu 2014, section 4.1).
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace probedeform {

enum class Falloff { Inverse, Cutoff, Curve, Harmonic };
enum class Normalisation { Linear, Cap, None, Softmax };

std::optional<Falloff> parse_falloff(std::string_view name);  // inverse|cutoff|curve|harmonic
std::string_view falloff_name(Falloff falloff);
std::optional<Normalisation> parse_normalisation(std::string_view name);  // linear|cap|none|softmax
std::string_view normalisation_name(Normalisation normalisation);

// One falloff ramp: the settings of `weights` or of one of its per-component overrides.
struct WeightSettings {
  Falloff falloff = Falloff::Inverse;
  double power = 2.0;
  Normalisation normalisation = Normalisation::Linear;
  // f(d / r) for `curve`: points (u, f) with strictly increasing u; piecewise linear,
  // clamped to the end values outside them.
  std::vector<std::pair<double, double>> curve = {{0.0, 1.0}, {1.0, 0.0}};
};

// The rig's weights block: one ramp per blend component, a mask and the envelope.
struct WeightConfig {
  WeightSettings rotation;
  WeightSettings stretch;
  WeightSettings translation;
  std::optional<std::string> mask;  // per-point attribute in [0, 1] that scales all weights
  double envelope = 1.0;            // in [0, 1], scales all weights

  // True when the three components share one ramp, so one weight vector serves all.
  bool components_equal() const;
};

bool operator==(const WeightSettings& a, const WeightSettings& b);

}  // namespace probedeform
