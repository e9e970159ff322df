// Names of the falloff and normalisation settings as the rig file spells them
// (docs/rig.md, docs/math.md "Weights"), and equality of weight ramps.
#include "weights/weight_settings.hpp"

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>
#include <utility>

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

template <class E, std::size_t N>
using NameTable = std::array<std::pair<E, std::string_view>, N>;

template <class E, std::size_t N>
std::optional<E> parse_name(const NameTable<E, N>& table, std::string_view name) {
  for (const auto& [value, spelling] : table) {
    if (spelling == name) return value;
  }
  return std::nullopt;
}

template <class E, std::size_t N>
std::string_view name_of(const NameTable<E, N>& table, E value) {
  for (const auto& [candidate, spelling] : table) {
    if (candidate == value) return spelling;
  }
  return "unknown";  // only reachable with an out-of-range enum value
}

}  // namespace

std::optional<Falloff> parse_falloff(std::string_view name) { return parse_name(falloff_names, name); }

std::string_view falloff_name(Falloff falloff) { return name_of(falloff_names, falloff); }

std::optional<Normalisation> parse_normalisation(std::string_view name) {
  return parse_name(normalisation_names, name);
}

std::string_view normalisation_name(Normalisation normalisation) { return name_of(normalisation_names, normalisation); }

// Member-wise and exact: two ramps are equal when a rig file would have to spell them the
// same. Fields a falloff ignores (the curve of `inverse`) still count, so "equal" never
// claims more than it knows; a false "unequal" only costs a second weight vector.
bool operator==(const WeightSettings& a, const WeightSettings& b) {
  return a.falloff == b.falloff && a.power == b.power && a.normalisation == b.normalisation && a.curve == b.curve;
}

bool WeightConfig::components_equal() const { return rotation == stretch && stretch == translation; }

}  // namespace probedeform
