// Names of the falloff and normalisation settings as the rig file spells them
// (shared/spec/rig.md, math.md "Weights"), and equality of weight ramps.
#include "weights/weight_settings.hpp"

#include <array>

namespace probedeform {
namespace {

// One table per enum, so that parse and name cannot disagree.
constexpr std::array<std::pair<Falloff, std::string_view>, 4> falloff_names = {{
    {Falloff::Inverse, "inverse"},
    {Falloff::Cutoff, "cutoff"},
    {Falloff::Curve, "curve"},
    {Falloff::Harmonic, "harmonic"},
}};

constexpr std::array<std::pair<Normalisation, std::string_view>, 4> normalisation_names = {{
    {Normalisation::Linear, "linear"},
    {Normalisation::Cap, "cap"},
    {Normalisation::None, "none"},
    {Normalisation::Softmax, "softmax"},
}};

}  // namespace

std::optional<Falloff> parse_falloff(std::string_view name) {
  for (const auto& [falloff, spelling] : falloff_names) {
    if (spelling == name) return falloff;
  }
  return std::nullopt;
}

std::string_view falloff_name(Falloff falloff) {
  for (const auto& [value, spelling] : falloff_names) {
    if (value == falloff) return spelling;
  }
  return "unknown";  // only reachable with an out-of-range enum value
}

std::optional<Normalisation> parse_normalisation(std::string_view name) {
  for (const auto& [normalisation, spelling] : normalisation_names) {
    if (spelling == name) return normalisation;
  }
  return std::nullopt;
}

std::string_view normalisation_name(Normalisation normalisation) {
  for (const auto& [value, spelling] : normalisation_names) {
    if (value == normalisation) return spelling;
  }
  return "unknown";  // only reachable with an out-of-range enum value
}

// Member-wise and exact: two ramps are equal when a rig file would have to spell them the
// same. Fields a falloff ignores (the curve of `inverse`) still count, so "equal" never
// claims more than it knows; a false "unequal" only costs a second weight vector.
bool operator==(const WeightSettings& a, const WeightSettings& b) {
  return a.falloff == b.falloff && a.power == b.power &&
         a.normalisation == b.normalisation && a.curve == b.curve;
}

bool WeightConfig::components_equal() const {
  return rotation == stretch && stretch == translation;
}

}  // namespace probedeform
