#pragma once
// How `compare` and `deform --check` treat values that are not finite: NaN equals NaN and
// an infinity the same infinity, so that a point that was NaN in the input and stays NaN
// matches; any other pairing with a NaN or an infinity is a difference that no distance
// measures, and is counted instead.
#include <cstddef>
#include <span>
#include <string>

namespace probedeform {

// What one pair of values (a from A, b from B), or one point's pairs or-ed together, holds.
enum NonFiniteFlag : unsigned {
  kNanOnlyInA = 1u << 0,
  kNanOnlyInB = 1u << 1,
  kInfinityOnlyInA = 1u << 2,  // A has an infinity that B, not NaN there, lacks
  kInfinityOnlyInB = 1u << 3,
  kNonFiniteAlike = 1u << 4,  // NaN and NaN, or the same infinity: equal
};
inline constexpr unsigned kNonFiniteDifference = kNanOnlyInA | kNanOnlyInB | kInfinityOnlyInA | kInfinityOnlyInB;

unsigned non_finite_flags(double a, double b);

// The distance between a point's values in A and in B (3 for a position, 1 for a scalar),
// the pairs alike non-finite counting as equal; `flags` gets the or of the pairs' flags.
// Meaningless when `flags` has a bit of kNonFiniteDifference.
double point_distance(std::span<const double> a, std::span<const double> b, unsigned& flags);

// Points counted by their flags. A point with several differences counts in each.
struct NonFiniteCounts {
  std::size_t nan_only_in_a = 0, nan_only_in_b = 0, infinity_only_in_a = 0, infinity_only_in_b = 0;
  std::size_t differing = 0;  // points with any difference above
  std::size_t alike = 0;      // points non-finite alike in both and otherwise compared by distance

  // Counts one point; true when it differs.
  bool add(unsigned flags);
};

// "3 points are NaN in B and not in A, 1 point has an infinity in A that B lacks", or ""
// when no point differs.
std::string describe_differences(const NonFiniteCounts& counts);

}  // namespace probedeform
