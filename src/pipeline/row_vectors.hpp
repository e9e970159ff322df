#pragma once
// Three float properties of a PLY's vertex element (x y z, nx ny nz), in its rows as read or
// in columns, read into and written from interleaved doubles in one pass over the points on
// every core, instead of PointFile::read_vec3_range's and write_vec3_range's three passes,
// one property at a time, on one. The same values: a float widened exactly, a double
// rounded as a float column rounds it (round_to_float). Any other file, a property of
// another type, one missing or a list takes PointFile's own functions (and their errors).
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <string>

#include "io/column.hpp"
#include "io/point_file.hpp"

namespace probedeform {

// `value` rounded to float as a float column rounds it (io::convert_from_double): the
// common case inline, values beyond float's range by the column's own rule.
inline float round_to_float(double value) {
  constexpr double kLargest = std::numeric_limits<float>::max();
  if (!(std::fabs(value) > kLargest)) return static_cast<float>(value);  // NaN included
  return io::convert_from_double<float>(value);
}

// Points [begin, begin + xyz.size() / 3) of `names`, as PointFile::read_vec3_range.
void read_vec3_rows(io::PointFile& file, const std::array<std::string, 3>& names, std::size_t begin,
                    std::span<double> xyz);
// The same points written back, as PointFile::write_vec3_range.
void write_vec3_rows(io::PointFile& file, const std::array<std::string, 3>& names, std::size_t begin,
                     std::span<const double> xyz);

}  // namespace probedeform
