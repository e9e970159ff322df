#include "weights/point_weights.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace probedeform {

double evaluate_curve(std::span<const std::pair<double, double>> curve, double u) {
  assert(!curve.empty());
  if (u <= curve.front().first) return curve.front().second;
  if (u >= curve.back().first) return curve.back().second;
  const auto upper = std::upper_bound(curve.begin(), curve.end(), u,
                                      [](double value, const auto& point) { return value < point.first; });
  const auto lower = upper - 1;
  const double s = (u - lower->first) / (upper->first - lower->first);
  return lower->second + s * (upper->second - lower->second);
}

void normalise_weights(Normalisation normalisation, std::span<double> w) {
  switch (normalisation) {
    case Normalisation::None:
      return;
    case Normalisation::Linear:
    case Normalisation::Cap: {
      double total = 0.0;
      for (double v : w) total += v;
      const bool divide = normalisation == Normalisation::Linear ? total > 0.0 : total > 1.0;
      if (divide) {
        for (double& v : w) v /= total;
      }
      return;
    }
    case Normalisation::Softmax: {
      // exp(w_i - max) keeps inverse weights (which grow without bound near a centre)
      // from overflowing; the ratio is unchanged.
      double largest = -std::numeric_limits<double>::infinity();
      for (double v : w) largest = std::max(largest, v);
      double total = 0.0;
      for (double& v : w) {
        v = std::exp(v - largest);
        total += v;
      }
      for (double& v : w) v /= total;
      return;
    }
  }
}

void falloff_weights(const WeightSettings& settings, std::span<const WeightProbe> probes, std::span<const double> d2,
                     std::span<double> w) {
  const std::size_t n = probes.size();
  switch (settings.falloff) {
    case Falloff::Inverse: {
      const double half_power = 0.5 * settings.power;
      for (std::size_t i = 0; i < n; ++i) {
        const double r = probes[i].radius;
        if (d2[i] < kOnCentreDistance * kOnCentreDistance * r * r) {
          std::fill(w.begin(), w.end(), 0.0);
          w[i] = 1.0;
          return;
        }
        // d^-p from d² without a square root in the default p = 2.
        const double inverse = settings.power == 2.0 ? 1.0 / d2[i] : std::pow(d2[i], -half_power);
        w[i] = probes[i].strength * r * inverse;
      }
      break;
    }
    case Falloff::Cutoff:
      for (std::size_t i = 0; i < n; ++i) {
        const double r = probes[i].radius;
        const double d = std::sqrt(d2[i]);
        w[i] = d < r ? probes[i].strength * std::pow((r - d) / r, settings.power) : 0.0;
      }
      break;
    case Falloff::Curve:
      for (std::size_t i = 0; i < n; ++i) {
        w[i] = probes[i].strength * evaluate_curve(settings.curve, std::sqrt(d2[i]) / probes[i].radius);
      }
      break;
    case Falloff::Harmonic:
      assert(false && "harmonic weights are computed on meshes, not per point");
      std::fill(w.begin(), w.end(), 0.0);
      return;
  }
  normalise_weights(settings.normalisation, w);
}

void point_weights(const WeightSettings& settings, std::span<const WeightProbe> probes, const Vec3& x, double scale,
                   std::span<double> d2, std::span<double> w) {
  for (std::size_t i = 0; i < probes.size(); ++i) d2[i] = (x - probes[i].centre).squaredNorm();
  falloff_weights(settings, probes, d2, w);
  if (scale != 1.0) {
    for (double& v : w) v *= scale;
  }
}

}  // namespace probedeform
