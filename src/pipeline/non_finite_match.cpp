#include "pipeline/non_finite_match.hpp"

#include <cmath>

namespace probedeform {

unsigned non_finite_flags(double a, double b) {
  const bool finite_a = std::isfinite(a), finite_b = std::isfinite(b);
  if (finite_a && finite_b) return 0;
  const bool nan_a = std::isnan(a), nan_b = std::isnan(b);
  if (nan_a && nan_b) return kNonFiniteAlike;
  if (nan_a) return kNanOnlyInA;
  if (nan_b) return kNanOnlyInB;
  if (a == b) return kNonFiniteAlike;  // the same infinity
  // Opposite infinities are each missing from the other file.
  return (finite_a ? 0u : kInfinityOnlyInA) | (finite_b ? 0u : kInfinityOnlyInB);
}

double point_distance(std::span<const double> a, std::span<const double> b, unsigned& flags) {
  flags = 0;
  double squares = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const unsigned pair = non_finite_flags(a[k], b[k]);
    flags |= pair;
    if (pair == 0) squares += (a[k] - b[k]) * (a[k] - b[k]);
  }
  return std::sqrt(squares);
}

bool NonFiniteCounts::add(unsigned flags) {
  nan_only_in_a += (flags & kNanOnlyInA) != 0;
  nan_only_in_b += (flags & kNanOnlyInB) != 0;
  infinity_only_in_a += (flags & kInfinityOnlyInA) != 0;
  infinity_only_in_b += (flags & kInfinityOnlyInB) != 0;
  const bool differs = (flags & kNonFiniteDifference) != 0;
  differing += differs;
  alike += !differs && (flags & kNonFiniteAlike) != 0;
  return differs;
}

std::string describe_differences(const NonFiniteCounts& counts) {
  std::string text;
  const auto add = [&](std::size_t count, const char* one, const char* many) {
    if (count == 0) return;
    if (!text.empty()) text += ", ";
    text += std::to_string(count) + (count == 1 ? one : many);
  };
  add(counts.nan_only_in_b, " point is NaN in B and not in A", " points are NaN in B and not in A");
  add(counts.nan_only_in_a, " point is NaN in A and not in B", " points are NaN in A and not in B");
  add(counts.infinity_only_in_b, " point has an infinity in B that A lacks",
      " points have an infinity in B that A lacks");
  add(counts.infinity_only_in_a, " point has an infinity in A that B lacks",
      " points have an infinity in A that B lacks");
  return text;
}

}  // namespace probedeform
