#pragma once
// What no deformer of points can beat on this machine, measured beside `probedeform bench`
// in the same run, with TBB's default concurrency:
//
//   the floor     every point x -> A x + t with one matrix: the cheapest deformation there
//                 is, reading and writing the same interleaved doubles as deform_points
//                 (48 bytes a point), so the blend's cost over it is what the probes cost;
//   the roofline  a copy of float3 points (12 bytes read, 12 written a point): the memory
//                 bandwidth that bounds any streaming pass, in GB/s and points per second.
//
// Each is the best (shortest) of `repeats` timed passes after one untimed pass.
#include <cstddef>
#include <span>

#include "math/types.hpp"

namespace probedeform {

struct LimitTiming {
  std::size_t points = 0;
  double seconds = 0.0;  // the best pass
  double points_per_second = 0.0;
  double bytes_per_second = 0.0;  // bytes read plus bytes written, per second
};

// out = A x + t for every point of `rest` (3N doubles, interleaved; `out` the same size, not
// aliasing it), where A is the linear part of `affine` and t its translation.
void affine_transform_points(const Mat4& affine, std::span<const double> rest, std::span<double> out);

// The floor on `rest`, written into `out` (scratch of rest's size): a fixed rotation and
// stretch of about 20 degrees and 10%, and a small translation.
LimitTiming time_affine_floor(std::span<const double> rest, std::span<double> out, int repeats);

// The roofline: `points` float3 points copied from one buffer into another, both allocated
// (and paged in) here.
LimitTiming time_float3_copy(std::size_t points, int repeats);

// Points of the roofline's copy, whatever the cloud's size: 96 MB a buffer, three times
// the 32 MB L3 of a Zen core complex (the build machine's EPYC), so that it measures memory and not a
// cache (bandwidth is per byte: the copy need not be as large as the cloud).
inline constexpr std::size_t kRooflinePoints = std::size_t{1} << 23;

}  // namespace probedeform
