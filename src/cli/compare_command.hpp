#pragma once
// `probedeform compare A B [--tolerance T] [--json]`: matches points by `id` when both
// files have one, else by order; reports max, RMS and mean position difference (absolute,
// and relative to A's bounding-box diagonal) and which attributes differ.
// Exit status 1 when the files do not match within T: different point counts or ids, a
// relative position difference above T, an attribute only one file has, an attribute
// whose largest difference exceeds T times its largest finite magnitude, or a position or
// attribute value NaN or infinite in one file and not alike in the other (NaN in both, or
// the same infinity, is equal; non_finite_match.hpp). Distances and the diagonal count
// finite values only.
#include <ostream>
#include <string>

namespace probedeform {

inline constexpr double kDefaultTolerance = 1e-5;

int run_compare(const std::string& a, const std::string& b, double tolerance, bool json, std::ostream& out);

}  // namespace probedeform
