#pragma once
// Point arrays moved into and out of a grid order's partition (deform/grid_order.hpp) in
// streams, so that a deformer visiting points in grid order reads and writes memory near
// where it just did instead of all over the cloud.
//
// Why: in grid order, consecutive points lie anywhere in memory, so a deformer that reads
// rest[order[p]] and writes deformed[order[p]] takes a cache miss, and for a write a line
// fetched and later written back, per point and array; with 10,000 probes at 10M points the
// simd deformer's wait on them was twice its arithmetic (perf). Staged instead: one pass in
// memory order copies each point's values to its place in the sort's partition (about 1024
// bucket streams, each written in order, which the caches combine), the deformer reads and
// writes the staged copy at partition_position[p] (within one bucket's range, which stays in
// the cache while the deformer walks it), and one more pass copies the results back in
// memory order.
//
// Layout: `width` doubles a point (3 for positions and vectors, 1 for a mask, 9 for a 3x3
// matrix), the point at partition position q in staged[width · q ..]. Preconditions: `order`
// was sorted (point_grid_order) for these points; the arrays hold width ·
// order.partition_of.size() doubles.
#include <cstddef>
#include <span>

#include "deform/grid_order.hpp"
#include "util/huge_page_allocator.hpp"

namespace probedeform {

// staged[partition position of i] = source[i], for every point i.
void stage_points(const PointGridOrder& order, std::span<const double> source, std::size_t width,
                  std::span<double> staged);
// The same into `staged`, resized to fit `source` (its memory kept from call to call); the
// staged copy.
std::span<double> stage_points(const PointGridOrder& order, std::span<const double> source, std::size_t width,
                               HugePageVector<double>& staged);
// stage_points for points begin .. end - 1 only, on the calling thread (for a pass over the
// points that already runs on every core).
void stage_point_range(const PointGridOrder& order, std::span<const double> source, std::size_t width,
                       std::span<double> staged, std::size_t begin, std::size_t end);
// target[i] = staged[partition position of i], for every point i.
void unstage_points(const PointGridOrder& order, std::span<const double> staged, std::size_t width,
                    std::span<double> target);

}  // namespace probedeform
