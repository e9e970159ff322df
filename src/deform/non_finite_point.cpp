#include "deform/non_finite_point.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "deform/point_isolation.hpp"
#include "deform/point_scale.hpp"
#include "math/blend.hpp"
#include "weights/point_weights.hpp"

namespace probedeform {

namespace {

std::string message(std::size_t point, const std::string& result, const std::string& probe) {
  std::string text = "point " + std::to_string(point) + ": deformed to a non-finite " + result;
  if (!probe.empty()) text += " (probe '" + probe + "')";
  return text;
}

// Not finite, or (in float) beyond float's largest value.
bool beyond(double value, bool in_float) {
  const double limit =
      in_float ? static_cast<double>(std::numeric_limits<float>::max()) : std::numeric_limits<double>::max();
  return !(std::abs(value) <= limit);
}

template <class Vector>
bool any_beyond(const Vector& v, bool in_float) {
  return std::any_of(v.data(), v.data() + v.size(), [&](double value) { return beyond(value, in_float); });
}

}  // namespace

NonFinitePointError::NonFinitePointError(std::size_t point, std::string result, std::string probe)
    : InputError(message(point, result, probe)), point_(point), result_(std::move(result)), probe_(std::move(probe)) {}

std::optional<std::size_t> culprit_probe(const DeformFrame& frame, const Vec3& x, double scale, bool in_float) {
  const std::size_t n = frame.probes.size();
  std::vector<double> distances(n);
  std::array<std::vector<double>, 3> weights;
  const std::array<const WeightSettings*, 3> ramps = {&frame.weights.rotation, &frame.weights.stretch,
                                                      &frame.weights.translation};
  for (std::size_t r = 0; r < 3; ++r) {
    weights[r].resize(n);
    point_weights(*ramps[r], frame.weight_probes, x, scale, distances, weights[r]);
  }
  // The probes that take part (NaN is not 0).
  std::vector<std::uint32_t> involved;
  for (std::size_t i = 0; i < n; ++i) {
    if (weights[0][i] != 0.0 || weights[1][i] != 0.0 || weights[2][i] != 0.0) {
      involved.push_back(static_cast<std::uint32_t>(i));
    }
  }
  const auto only = [](const std::vector<std::uint32_t>& found) {
    return found.size() == 1 ? std::optional<std::size_t>(found.front()) : std::nullopt;
  };
  // In double: the probes without whose weight the blend at x is finite.
  std::array<std::vector<double>, 3> kept;
  const auto finite_without = [&](std::size_t skipped) {
    for (std::size_t r = 0; r < 3; ++r) {
      kept[r].resize(involved.size());
      for (std::size_t j = 0; j < involved.size(); ++j) kept[r][j] = j == skipped ? 0.0 : weights[r][involved[j]];
    }
    const Affine map = blend(frame.blend, frame.probes, involved, {kept[0], kept[1], kept[2]});
    return map.apply(x).allFinite() && map.linear.allFinite();
  };
  constexpr std::size_t kMostRemovals = 64;  // each a blend of the others: an error path, but not a slow one
  if (!finite_without(involved.size()) && involved.size() <= kMostRemovals) {
    std::vector<std::uint32_t> causes;
    for (std::size_t j = 0; j < involved.size(); ++j) {
      if (finite_without(j)) causes.push_back(involved[j]);
    }
    return only(causes);
  }
  // Finite in double (or too many to try): the probes whose data is not finite, or not within
  // float's range where the backend blends in float.
  std::vector<std::uint32_t> causes;
  for (const std::uint32_t i : involved) {
    const BlendProbe& probe = frame.probes[i];
    const WeightProbe& weight = frame.weight_probes[i];
    const ProbeParameters& p = probe.parameters;
    const bool bad = beyond(weights[0][i], false) || beyond(weights[1][i], false) || beyond(weights[2][i], false) ||
                     any_beyond(p.omega, in_float) || any_beyond(p.log_stretch, in_float) ||
                     any_beyond(p.displacement, in_float) || any_beyond(p.centre, in_float) ||
                     beyond(weight.strength, in_float) || beyond(weight.radius, in_float) ||
                     beyond(weight.strength * weight.radius, in_float) ||
                     any_beyond(Vec3(probe.linear * x + probe.offset), in_float);
    if (bad) causes.push_back(i);
  }
  return only(causes);
}

std::optional<std::size_t> first_non_finite(std::span<const double> rest, std::span<const double> mask,
                                            std::span<const double> result) {
  const std::size_t n = rest.size() / 3;
  for (std::size_t i = 0; i < n; ++i) {
    const bool finite =
        std::isfinite(result[3 * i]) && std::isfinite(result[3 * i + 1]) && std::isfinite(result[3 * i + 2]);
    if (finite) continue;
    const PointKind kind = point_kind(rest, mask, i);
    if (kind == PointKind::Ordinary || kind == PointKind::Far) return i;
  }
  return std::nullopt;
}

void throw_non_finite(std::span<const DeformFrame* const> frames, std::span<const double> rest,
                      std::span<const double> mask, std::size_t point, const std::string& result, bool in_float) {
  const Vec3 x(rest[3 * point], rest[3 * point + 1], rest[3 * point + 2]);
  // A far point was computed in double, on any backend.
  in_float = in_float && point_kind(rest, mask, point) == PointKind::Ordinary;
  for (const DeformFrame* frame : frames) {
    const std::optional<std::size_t> culprit = culprit_probe(*frame, x, point_scale(*frame, mask, point), in_float);
    if (!culprit) continue;
    const std::string name =
        *culprit < frame->probe_names.size() ? frame->probe_names[*culprit] : "probe" + std::to_string(*culprit);
    throw NonFinitePointError(point, result, name);
  }
  throw NonFinitePointError(point, result, "");
}

}  // namespace probedeform
