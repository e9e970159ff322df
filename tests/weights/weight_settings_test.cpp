// Tests for src/weights/weight_settings.cpp: the spellings of the falloff and
// normalisation settings, and equality of ramps.
#include "weights/weight_settings.hpp"

#include <gtest/gtest.h>

namespace probedeform {
namespace {

// Every spelling of rig.md parses to its enum and names back to itself: the parser and
// any writer (CLI --print-rig, messages) cannot disagree.
TEST(WeightSettings, FalloffNamesRoundTrip) {
  for (const auto* name : {"inverse", "cutoff", "curve", "harmonic"}) {
    const auto falloff = parse_falloff(name);
    ASSERT_TRUE(falloff.has_value()) << name;
    EXPECT_EQ(falloff_name(*falloff), name);
  }
  EXPECT_EQ(parse_falloff("curve"), Falloff::Curve);
}

TEST(WeightSettings, NormalisationNamesRoundTrip) {
  for (const auto* name : {"linear", "cap", "none", "softmax"}) {
    const auto normalisation = parse_normalisation(name);
    ASSERT_TRUE(normalisation.has_value()) << name;
    EXPECT_EQ(normalisation_name(*normalisation), name);
  }
  EXPECT_EQ(parse_normalisation("softmax"), Normalisation::Softmax);
}

// Matching is exact: a rig with "Inverse" or "linear " is a mistake the user should see,
// and an empty string is no setting at all.
TEST(WeightSettings, UnknownNamesAreRejected) {
  EXPECT_FALSE(parse_falloff("Inverse").has_value());
  EXPECT_FALSE(parse_falloff("").has_value());
  EXPECT_FALSE(parse_falloff("linear").has_value());  // a normalisation, not a falloff
  EXPECT_FALSE(parse_normalisation("linear ").has_value());
  EXPECT_FALSE(parse_normalisation("inverse").has_value());
}

// The defaults are math.md's: inverse distance, power 2, linear normalisation.
TEST(WeightSettings, Defaults) {
  const WeightSettings settings;
  EXPECT_EQ(settings.falloff, Falloff::Inverse);
  EXPECT_EQ(settings.power, 2.0);
  EXPECT_EQ(settings.normalisation, Normalisation::Linear);
  const WeightConfig config;
  EXPECT_TRUE(config.components_equal());
  EXPECT_EQ(config.envelope, 1.0);
  EXPECT_FALSE(config.mask.has_value());
}

// Each field on its own makes two ramps differ: one shared weight vector would be wrong
// for any of them.
TEST(WeightSettings, EqualityComparesEveryField) {
  const WeightSettings base;
  EXPECT_TRUE(base == WeightSettings{});
  WeightSettings other = base;
  other.falloff = Falloff::Cutoff;
  EXPECT_FALSE(base == other);
  other = base;
  other.power = 3.0;
  EXPECT_FALSE(base == other);
  other = base;
  other.normalisation = Normalisation::Cap;
  EXPECT_FALSE(base == other);
  other = base;
  other.curve = {{0.0, 1.0}, {0.5, 0.5}, {1.0, 0.0}};
  EXPECT_FALSE(base == other);
}

// components_equal is false as soon as any one component has its own ramp, whichever.
TEST(WeightSettings, ComponentsEqualSeesEachComponent) {
  for (int component = 0; component < 3; ++component) {
    WeightConfig config;
    WeightSettings& changed = component == 0 ? config.rotation : component == 1 ? config.stretch : config.translation;
    changed.power = 4.0;
    EXPECT_FALSE(config.components_equal()) << component;
  }
  // The mask and envelope scale all components alike, so they do not split them.
  WeightConfig config;
  config.mask = "mask";
  config.envelope = 0.5;
  EXPECT_TRUE(config.components_equal());
}

}  // namespace
}  // namespace probedeform
