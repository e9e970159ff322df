#pragma once
// Each point stands alone: what every backend does with the points it cannot, or must not,
// blend, so that no such point changes any other point's result (nor any bit of its own
// attributes):
//  - a point with a NaN or infinite coordinate, or with a NaN mask value, comes out
//    unchanged, bit for bit: its position, its vectors and normals, its velocity (and its
//    J and R_J, PointBuffers::linear_maps and rotations, are the identity);
//  - on the float backends, a point with a coordinate of magnitude kFloatCoordinateLimit
//    (2^60, about 1.2e18) or more is computed by the double reference instead. Below it, an
//    offset between two such points (or a point and the float origin, deform/
//    float_origin.hpp, of a rig within the same bound) and its squared length stay far
//    inside float: 3 · (2^61)² = 2^123.6 < FLT_MAX = 2^128;
//  - any other point whose result is not finite stops the call with NonFinitePointError
//    (deform/non_finite_point.hpp): nothing non-finite is written that was not read.
// Backends meet it in one of two ways:
//  - the double reference, which does not isolate points itself, runs through
//    deform_isolated / add_motion_velocity_isolated: a pass classifies the points, and only
//    where it finds some are the others handed over as a compact copy (the reference is
//    per point, so they come out as they would alone); a pass checks the results;
//  - a float backend isolates them in its own loops, where each point's values are at hand
//    (two more passes would cost the simd kernel about 8% each at 8 probes): it treats every
//    point for which float_special holds as FloatCensus says, counts them and the
//    non-finite results, and calls finish_float_deform / finish_float_velocity, which do the
//    rest, and nothing where both counts are 0.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>

#include "deform/deform_frame.hpp"
#include "deform/vertex_deformer.hpp"

namespace probedeform {

inline constexpr double kFloatCoordinateLimit = 0x1p60;

enum class PointKind : std::uint8_t {
  Ordinary,   // blended by every backend
  NonFinite,  // a NaN or infinite coordinate: unchanged
  NanMask,    // finite coordinates, a NaN mask value: unchanged
  Far,        // finite, a coordinate of magnitude kFloatCoordinateLimit or more: the double
              // reference on the float backends, ordinary on the reference itself
};

// Point `i` of `rest` (3N) with `mask` (N values, or empty).
PointKind point_kind(std::span<const double> rest, std::span<const double> mask, std::size_t i);

// What a call left unchanged or took to the double reference, for the log.
struct IsolatedPoints {
  std::size_t non_finite = 0;
  std::size_t nan_mask = 0;
  std::size_t far = 0;

  IsolatedPoints& operator+=(const IsolatedPoints& other);
  bool any() const { return non_finite + nan_mask + far > 0; }
};

// "SUBJECT: 3 points with non-finite coordinates left unchanged; 1 point with a coordinate
// beyond 1.2e18, too large for float, computed in double", or empty where there are none.
std::string isolated_points_warning(std::string_view subject, const IsolatedPoints& points);

// The double reference (probedeform::deform_points / add_motion_velocity) with the points
// isolated. Throws NonFinitePointError for a point whose result is not finite.
IsolatedPoints deform_isolated(const DeformFrame& frame, const PointBuffers& points);
IsolatedPoints add_motion_velocity_isolated(const DeformFrame& before, const DeformFrame& after, double fps,
                                            std::span<const double> rest, std::span<const double> mask,
                                            std::span<double> velocity);

// What a float backend counted. A special point (float_special) is one it did not blend:
// it wrote its deformed position as its rest position, bit for bit, and left its vectors,
// normals and velocity as they were.
struct FloatCensus {
  std::size_t special = 0;
  std::size_t non_finite = 0;  // of the other points: a position (or velocity increment) not finite

  FloatCensus& operator+=(const FloatCensus& other) {
    special += other.special;
    non_finite += other.non_finite;
    return *this;
  }
};

// Whether a float backend must leave point i to finish_float_*: any kind but Ordinary.
inline bool float_special(const double* xyz, const double* mask_value) {
  for (int k = 0; k < 3; ++k) {
    if (!(xyz[k] < kFloatCoordinateLimit && xyz[k] > -kFloatCoordinateLimit)) return true;
  }
  return mask_value != nullptr && *mask_value != *mask_value;
}

// After a float backend's deform_points: the far points deformed by the reference; throws
// NonFinitePointError (in_float: the causes float cannot hold count) for the lowest point
// whose result is not finite.
IsolatedPoints finish_float_deform(const DeformFrame& frame, const PointBuffers& points, const FloatCensus& census);
// After its add_motion_velocity. `increments(zeroed)`, called only where census.non_finite
// is not 0, adds the backend's increments of every point to a zeroed array, so that the
// lowest non-finite one can be named.
IsolatedPoints finish_float_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                                     std::span<const double> rest, std::span<const double> mask,
                                     std::span<double> velocity, const FloatCensus& census,
                                     const std::function<void(std::span<double>)>& increments);

}  // namespace probedeform
