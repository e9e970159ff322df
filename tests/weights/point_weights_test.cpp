#include "weights/point_weights.hpp"

#include <cmath>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

namespace probedeform {
namespace {

std::vector<WeightProbe> two_probes() { return {{Vec3(0, 0, 0), 1.0, 1.0}, {Vec3(4, 0, 0), 2.0, 1.0}}; }

std::vector<double> weights_at(const WeightSettings& settings, const Vec3& x, double scale = 1.0) {
  const auto probes = two_probes();
  std::vector<double> d2(probes.size()), w(probes.size());
  point_weights(settings, probes, x, scale, d2, w);
  return w;
}

// Inverse square, by hand at x = (1,0,0): raw 1·1/1² = 1 and 1·2/3² = 2/9; normalised
// 9/11 and 2/11.
TEST(PointWeights, InverseSquareByHand) {
  const auto w = weights_at(WeightSettings{}, Vec3(1, 0, 0));
  EXPECT_NEAR(w[0], 9.0 / 11.0, 1e-15);
  EXPECT_NEAR(w[1], 2.0 / 11.0, 1e-15);
}

TEST(PointWeights, InversePowerIsUsed) {
  WeightSettings s;
  s.power = 3.0;
  s.normalisation = Normalisation::None;
  const auto w = weights_at(s, Vec3(1, 0, 0));
  EXPECT_NEAR(w[0], 1.0, 1e-15);
  EXPECT_NEAR(w[1], 2.0 / 27.0, 1e-15);
}

// A point on a probe's centre takes that probe alone: no infinity, no NaN, whatever the
// normalisation.
TEST(PointWeights, OnCentreTakesTheProbeAlone) {
  for (Normalisation n : {Normalisation::Linear, Normalisation::Cap, Normalisation::None, Normalisation::Softmax}) {
    WeightSettings s;
    s.normalisation = n;
    const auto w = weights_at(s, Vec3(4, 0, 0));
    EXPECT_EQ(w[0], 0.0);
    EXPECT_EQ(w[1], 1.0);
    const auto near = weights_at(s, Vec3(4 + 1e-13, 0, 0));  // inside 1e-12·r = 2e-12
    EXPECT_EQ(near[1], 1.0);
  }
}

// Cutoff by hand: at d = 0.5 of radius 1 with p = 2, ((1-0.5)/1)² = 0.25; beyond r, 0.
TEST(PointWeights, CutoffByHand) {
  WeightSettings s;
  s.falloff = Falloff::Cutoff;
  s.normalisation = Normalisation::None;
  const auto w = weights_at(s, Vec3(0.5, 0, 0));
  EXPECT_NEAR(w[0], 0.25, 1e-15);
  EXPECT_EQ(w[1], 0.0);  // d = 3.5 > r = 2
}

TEST(PointWeights, CurveIsPiecewiseLinearAndClamped) {
  const std::vector<std::pair<double, double>> curve = {{0.0, 1.0}, {0.5, 0.8}, {1.0, 0.0}};
  EXPECT_DOUBLE_EQ(evaluate_curve(curve, -1.0), 1.0);
  EXPECT_DOUBLE_EQ(evaluate_curve(curve, 0.25), 0.9);
  EXPECT_DOUBLE_EQ(evaluate_curve(curve, 0.75), 0.4);
  EXPECT_DOUBLE_EQ(evaluate_curve(curve, 0.5), 0.8);
  EXPECT_DOUBLE_EQ(evaluate_curve(curve, 7.0), 0.0);
  WeightSettings s;
  s.falloff = Falloff::Curve;
  s.curve = curve;
  s.normalisation = Normalisation::None;
  const auto w = weights_at(s, Vec3(0.25, 0, 0));  // probe 0: u = 0.25; probe 1: u = 1.875
  EXPECT_DOUBLE_EQ(w[0], 0.9);
  EXPECT_DOUBLE_EQ(w[1], 0.0);
}

TEST(NormaliseWeights, EachRule) {
  std::vector<double> w = {0.2, 0.3};
  normalise_weights(Normalisation::Cap, w);  // Σ = 0.5 <= 1: unchanged
  EXPECT_DOUBLE_EQ(w[0], 0.2);
  w = {2.0, 2.0};
  normalise_weights(Normalisation::Cap, w);
  EXPECT_DOUBLE_EQ(w[0], 0.5);
  w = {0.2, 0.3};
  normalise_weights(Normalisation::Linear, w);
  EXPECT_DOUBLE_EQ(w[0], 0.4);
  w = {0.0, 0.0};
  normalise_weights(Normalisation::Linear, w);  // Σ = 0: all weight stays with the identity
  EXPECT_EQ(w[0], 0.0);
  w = {1.0, 2.0};
  normalise_weights(Normalisation::Softmax, w);
  EXPECT_NEAR(w[0], std::exp(1.0) / (std::exp(1.0) + std::exp(2.0)), 1e-15);
  w = {1e300, 1.0};  // would overflow exp without the max shift
  normalise_weights(Normalisation::Softmax, w);
  EXPECT_EQ(w[0], 1.0);
  EXPECT_EQ(w[1], 0.0);
  w = {0.7, 5.0};
  normalise_weights(Normalisation::None, w);
  EXPECT_EQ(w[1], 5.0);
}

// Mask times envelope scales every weight after normalisation: the identity keeps 1 - s.
TEST(PointWeights, ScaleMultipliesAfterNormalising) {
  const auto w = weights_at(WeightSettings{}, Vec3(1, 0, 0), 0.25);
  EXPECT_NEAR(w[0] + w[1], 0.25, 1e-15);
  const auto zero = weights_at(WeightSettings{}, Vec3(1, 0, 0), 0.0);
  EXPECT_EQ(zero[0] + zero[1], 0.0);
}

TEST(PointWeights, NoNaNAnywhereOnALine) {
  for (Falloff f : {Falloff::Inverse, Falloff::Cutoff, Falloff::Curve}) {
    for (Normalisation n : {Normalisation::Linear, Normalisation::Cap, Normalisation::None, Normalisation::Softmax}) {
      WeightSettings s;
      s.falloff = f;
      s.normalisation = n;
      for (double x = -3.0; x <= 7.0; x += 0.125) {
        for (double v : weights_at(s, Vec3(x, 0, 0))) EXPECT_TRUE(std::isfinite(v)) << x;
      }
    }
  }
}

}  // namespace
}  // namespace probedeform
