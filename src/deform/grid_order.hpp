#pragma once
// Visiting points through the probe grid (weights/probe_grid.hpp), as every backend does
// from some number of probes of bounded reach: whether a grid applies, the points in grid
// order (consecutive points are neighbours in space, so a block of them has few candidate
// probes), and the prefetch that grid order's jumps through memory need (grid_staging.hpp
// makes those jumps short).
//
// Only the speed depends on the order, never a result: each point's sums run over its own
// candidates in ascending order whichever block it falls in.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "deform/deform_frame.hpp"
#include "util/huge_page_allocator.hpp"
#include "weights/probe_grid.hpp"

namespace probedeform {

namespace detail {

// How a deformer finds the probes that reach a point (many probes). Where the
// weights reach a bounded distance (weights/probe_grid.hpp's reach_factor: cutoff, curve
// ending at 0, no softmax), a ProbeGrid built per call over the probes' spheres lists the
// probes near each point, and weights and sums run over those alone: the same result as
// over every probe (the weights left out are exactly 0, the order is kept), at a cost that
// grows with the probes in reach. Automatic: the grid where the reach is bounded and there
// are at least the backend's threshold of probes (below that, brute force is as fast);
// BruteForce: every probe at every point; Grid: the grid wherever the reach is bounded
// (tests).
enum class ProbeSearch { Automatic, BruteForce, Grid };

}  // namespace detail

// The reach factor to build `frame`'s grid with (ProbeGrid's), or nullopt where the backend
// visits every probe: brute force asked for, no points or probes, fewer than `min_probes`
// probes under Automatic, more points than a 32-bit order holds, or an unbounded reach
// (reach_factor).
std::optional<double> grid_reach_factor(const DeformFrame& frame, detail::ProbeSearch search, std::size_t points,
                                        std::size_t min_probes);

// The points in grid order, and (if asked for) the cell (ProbeGrid::cell_of, -1 outside) at
// each position. In huge pages, as the point arrays they index: with the partition and the
// scratch, 32 bytes a point (320 MB at 10M), whose 4 KiB page faults were a fifth of a simd
// call at 10,000 probes while the buffers were fresh every call.
struct PointGridOrder {
  HugePageVector<std::uint32_t> order;  // point indices
  HugePageVector<std::int64_t> cell;    // cell of point order[p], ascending (-1 last); or empty
  // The sort's first pass partitions the points by their keys' high bits into about 1024
  // buckets, each chunk of 65,536 points of memory order writing its share of each bucket in
  // index order; the second sorts each bucket in its own range of positions. Point i went
  // to position partition_of[i] of the partition, and position p of the order holds the
  // point at partition_position[p] of it. grid_staging.hpp moves point arrays through the
  // partition in streams.
  HugePageVector<std::uint32_t> partition_of;
  HugePageVector<std::uint32_t> partition_position;
  // The sort's scratch, kept so that an order filled again (KeptBuffers) allocates nothing:
  // each point's key, the counts per chunk and bucket, the partitioned (key, index) pairs.
  HugePageVector<std::uint32_t> keys;
  HugePageVector<std::uint32_t> counts;
  HugePageVector<std::uint64_t> pairs;
  std::size_t key_cells = 0;  // the grid's cell count the keys were made for (0: none yet)
};

// By cell (the points outside the grid last), within a cell by octant (a Z-order over its
// 2³ halves), so that a run of consecutive points is a compact cluster: a stable counting
// sort on cell · 8 + octant in two passes (by the key's high bits, then its low bits),
// O(N + cells), all of it on every core. Precondition: the point count fits 32 bits
// (grid_reach_factor).
PointGridOrder point_grid_order(const ProbeGrid& grid, std::span<const double> rest, bool with_cells = false);
// The same into `order`, whose vectors are reused: no allocation where they are already as
// large (the cell vector is emptied unless with_cells). Where every point's key (cell and
// octant) is what `order` last sorted, for a grid of as many cells, the sort is skipped:
// the order is a function of the keys, so it stands as it is (a cloud deformed frame after
// frame by one rig's spheres, or points that moved within their octants). Returns whether
// it sorted. The keys are computed and compared every call (one pass over the points):
// bench_simd_deform reach/grid_order/threads:1/{reused,same_points}, one thread, two runs,
// median of 3: sorted again 7.6-8.3 ms at 1M points, 89-100 ms at 10M; standing 0.84-0.98
// and 11-14 ms.
// Given `staged_rest` (3 doubles a point), the positions are staged into it as
// grid_staging.hpp's stage_points does: where the order stands, during the key pass, while
// each range of them is in the cache (one read of the points fewer); else after the sort.
bool point_grid_order(const ProbeGrid& grid, std::span<const double> rest, bool with_cells, PointGridOrder& order,
                      std::span<double> staged_rest = {});

// Grid order visits memory out of order: without help a block waits on a cache miss per
// point and array. Called while the block at positions first .. first + count - 1 computes,
// ahead(first, count, end) asks for the arrays of the points kAhead positions on (none at
// or past `end`).
class PointPrefetch {
 public:
  // bench_math many_probes/*/grid/probes:10000, one core, median of 3, against no prefetch
  // (the CPU path's earlier one, which GCC compiled away, see prefetch()): lie 116 -> 108
  // ms, linear 80 -> 65 ms. The simd path kept its own and is unchanged.
  static constexpr std::size_t kAhead = 32;

  // `xyz`: arrays of 3 doubles a point; `mask`: one a point, or null.
  PointPrefetch(std::span<const std::uint32_t> order, std::vector<const double*> xyz, const double* mask)
      : order_(order), xyz_(std::move(xyz)), mask_(mask) {}

  void ahead(std::size_t first, std::size_t count, std::size_t end) const {
    const std::size_t stop = std::min({first + kAhead + count, end, order_.size()});
    for (std::size_t p = first + kAhead; p < stop; ++p) {
      const std::size_t i = order_[p];
      for (const double* array : xyz_) {
        const double* x = array + 3 * i;
        prefetch(x);
        // The next line too when the point straddles it (a quarter of them): a prefetch
        // costs a fill buffer even when the line is the same.
        if ((reinterpret_cast<std::uintptr_t>(x) & 63) > 40) prefetch(x + 3);
      }
      if (mask_ != nullptr) prefetch(mask_ + i);
    }
  }

 private:
  // GCC 12 at -O2 deletes a loop whose only effects are __builtin_prefetch of addresses read
  // through an object (checked on small cases: this loop as written, or as a free function
  // taking the object, compiles to nothing), as if a prefetch were no effect at all. An
  // empty asm that takes the address is one it must keep.
  static void prefetch(const double* x) {
    asm volatile("" : : "r"(x));
    __builtin_prefetch(x);
  }

  std::span<const std::uint32_t> order_;
  std::vector<const double*> xyz_;
  const double* mask_;
};

}  // namespace probedeform
