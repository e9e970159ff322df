#include "deform/grid_order.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <limits>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "deform/grid_staging.hpp"
#include "util/cpu_clones.hpp"

namespace probedeform {

std::optional<double> grid_reach_factor(const DeformFrame& frame, detail::ProbeSearch search, std::size_t points,
                                        std::size_t min_probes) {
  if (search == detail::ProbeSearch::BruteForce || points == 0 || frame.probes.empty()) return {};
  if (search == detail::ProbeSearch::Automatic && frame.probes.size() < min_probes) return {};
  if (points > std::numeric_limits<std::uint32_t>::max()) return {};  // 32-bit point order
  return reach_factor(frame.weights);
}

namespace {

constexpr std::uint32_t kOctants = 8;  // the sub-cells of a cell in its points' order

// The keys of points begin .. end - 1. In half cells, h = floor(2 t) along each axis, t =
// (x - origin) · inverse_cell_size as ProbeGrid::cell_of computes it (doubling is exact):
// the cell's index is h / 2, cell_of's floor(t), and the octant's bit h % 2. One truncation
// an axis, and no branch: selects that GCC vectorises (8 points at a time with AVX-512),
// where the scalar loop took 36% of the sort. bench_simd_deform reach/grid_order/threads:1/
// reused, best of four runs of five, the whole sort: 1M points 8.53 -> 7.03 ms, 10M 101 ->
// 81.3 ms. (The grid's numbers are locals: read through `grid` in the loop, they would keep
// it from vectorising.)
// Returns whether any key changed from what `key` held (an OR of the differences, which
// vectorises as the loop does).
PROBEDEFORM_CPU_CLONES bool keys(const ProbeGrid& grid, const double* __restrict rest, std::uint32_t* __restrict key,
                                 std::size_t begin, std::size_t end) {
  const Vec3& origin = grid.origin();
  const double o0 = origin.x(), o1 = origin.y(), o2 = origin.z(), scale = 2.0 * grid.inverse_cell_size();
  const std::array<std::uint32_t, 3> dims = grid.dims();
  const double d0 = 2.0 * dims[0], d1 = 2.0 * dims[1], d2 = 2.0 * dims[2];
  const auto s1 = static_cast<std::int32_t>(dims[0]), s2 = static_cast<std::int32_t>(dims[0] * dims[1]);
  // < 2^27: ProbeGrid's cells are fewer than 2^24.
  const auto outside_key = static_cast<std::int32_t>(grid.cell_count() * kOctants);
  std::uint32_t differ = 0;
  for (std::size_t i = begin; i < end; ++i) {
    const double t0 = (rest[3 * i] - o0) * scale, t1 = (rest[3 * i + 1] - o1) * scale,
                 t2 = (rest[3 * i + 2] - o2) * scale;
    // NaN is outside too. Truncation is floor at t >= 0; below 2^25, so an int32 holds it.
    const bool in0 = (t0 >= 0.0) & (t0 < d0), in1 = (t1 >= 0.0) & (t1 < d1), in2 = (t2 >= 0.0) & (t2 < d2);
    const auto h0 = static_cast<std::int32_t>(in0 ? t0 : 0.0), h1 = static_cast<std::int32_t>(in1 ? t1 : 0.0),
               h2 = static_cast<std::int32_t>(in2 ? t2 : 0.0);
    const std::int32_t cell = (h0 >> 1) + s1 * (h1 >> 1) + s2 * (h2 >> 1);
    const std::int32_t octant = (h0 & 1) | (h1 & 1) << 1 | (h2 & 1) << 2;
    const auto k =
        static_cast<std::uint32_t>(in0 & in1 & in2 ? cell * static_cast<std::int32_t>(kOctants) + octant : outside_key);
    differ |= key[i] ^ k;
    key[i] = k;
  }
  return differ != 0;
}

// The stable counting sort of the points by key, in two passes that both stream: a
// partition of (key, index) pairs by the key's high bits into buckets, each chunk of points
// writing its share of every bucket in index order, then a counting sort of each bucket by
// the low bits, whose pairs fit the cache and whose output positions are one contiguous
// range. One pass straight into place wrote every point's index and cell at a random
// position, and ran on one core: bench_simd_deform reach/grid_order/threads:1/
// points:10000000/reused 141-166 ms, now 103-110 ms (at 1M, where the random writes stay in
// the cache, 9.5 ms either way); and both passes run on every core. Where the partition put
// each point, and where each position of the order came from in it, stay in `order`, for
// grid_staging.hpp.
void sort_by_key(std::size_t outside, bool with_cells, PointGridOrder& order) {
  // About 1024 buckets, and at most 4096 keys a bucket (so that its counts stay small
  // whatever the grid: 2^15 buckets at ProbeGrid's 2^24 cells).
  constexpr unsigned kBucketBits = 10;
  constexpr unsigned kMaxLowBits = 12;
  constexpr std::size_t kChunkPoints = std::size_t{1} << 16;
  const HugePageVector<std::uint32_t>& key = order.keys;
  const std::size_t n = key.size();
  const std::size_t key_count = (outside + 1) * kOctants;
  const unsigned key_bits = static_cast<unsigned>(std::bit_width(key_count - 1));
  const unsigned shift = std::min(key_bits > kBucketBits ? key_bits - kBucketBits : 0, kMaxLowBits);
  const std::size_t buckets = ((key_count - 1) >> shift) + 1;
  const std::size_t chunks = (n + kChunkPoints - 1) / kChunkPoints;

  // Pass 1: each chunk's count per bucket, then each chunk's first position in each bucket
  // (bucket by bucket, chunk by chunk: the stable order).
  HugePageVector<std::uint32_t>& at = order.counts;
  at.assign(chunks * buckets, 0);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    std::uint32_t* count = at.data() + c * buckets;
    for (std::size_t i = c * kChunkPoints, end = std::min(n, i + kChunkPoints); i < end; ++i) ++count[key[i] >> shift];
  });
  std::vector<std::uint32_t> bucket_start(buckets + 1, 0);
  std::uint32_t running = 0;
  for (std::size_t b = 0; b < buckets; ++b) {
    bucket_start[b] = running;
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::uint32_t count = at[c * buckets + b];
      at[c * buckets + b] = running;
      running += count;
    }
  }
  bucket_start[buckets] = running;
  HugePageVector<std::uint64_t>& pairs = order.pairs;
  pairs.resize(n);
  order.partition_of.resize(n);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    std::uint32_t* next = at.data() + c * buckets;
    for (std::size_t i = c * kChunkPoints, end = std::min(n, i + kChunkPoints); i < end; ++i) {
      const std::uint32_t q = next[key[i] >> shift]++;
      pairs[q] = std::uint64_t{key[i]} << 32 | i;
      order.partition_of[i] = q;
    }
  });

  // Pass 2: each bucket by the key's low bits, into its range of the order.
  order.order.resize(n);
  order.partition_position.resize(n);
  order.cell.resize(with_cells ? n : 0);
  const std::uint32_t low_mask = (std::uint32_t{1} << shift) - 1;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, buckets, 8), [&](const tbb::blocked_range<std::size_t>& range) {
    std::vector<std::uint32_t> next(std::size_t{low_mask} + 2);
    for (std::size_t b = range.begin(); b != range.end(); ++b) {
      const std::uint32_t first = bucket_start[b], last = bucket_start[b + 1];
      if (first == last) continue;
      std::fill(next.begin(), next.end(), 0);
      for (std::uint32_t p = first; p < last; ++p) ++next[((pairs[p] >> 32) & low_mask) + 1];
      for (std::size_t k = 1; k < next.size(); ++k) next[k] += next[k - 1];
      for (std::uint32_t p = first; p < last; ++p) {
        const auto k = static_cast<std::uint32_t>(pairs[p] >> 32);
        const std::uint32_t position = first + next[k & low_mask]++;
        order.order[position] = static_cast<std::uint32_t>(pairs[p]);
        order.partition_position[position] = p;
        if (with_cells) {
          const std::uint32_t c = k / kOctants;
          order.cell[position] = c == outside ? -1 : static_cast<std::int64_t>(c);
        }
      }
    }
  });
}

}  // namespace

PointGridOrder point_grid_order(const ProbeGrid& grid, std::span<const double> rest, bool with_cells) {
  PointGridOrder order;  // fresh: always sorted
  point_grid_order(grid, rest, with_cells, order);
  return order;
}

bool point_grid_order(const ProbeGrid& grid, std::span<const double> rest, bool with_cells, PointGridOrder& order,
                      std::span<double> staged_rest) {
  constexpr std::size_t kGrain = 4096;
  const std::size_t n = rest.size() / 3;
  const std::size_t outside = grid.cell_count();  // < 2^24 (ProbeGrid's cap): keys fit 32 bits
  // The order is a function of the keys alone (and of the outside key, and of whether it
  // has cells): where all three are as last time, it stands.
  const bool same_result = order.order.size() == n && order.key_cells == outside && order.keys.size() == n &&
                           (!with_cells || order.cell.size() == n);
  HugePageVector<std::uint32_t>& key = order.keys;
  key.resize(n);
  std::atomic<bool> changed = false;
  // Staged by the last sort's partition while the range is in the cache, until some key is
  // found changed: the sort then stages every point again, so staging more is waste (it
  // was: bench_simd_deform reach/.../grid/changing had 8% of its time in this staging).
  const bool stage = same_result && !staged_rest.empty();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const tbb::blocked_range<std::size_t>& range) {
    if (keys(grid, rest.data(), key.data(), range.begin(), range.end())) changed.store(true, std::memory_order_relaxed);
    if (stage && !changed.load(std::memory_order_relaxed)) {
      stage_point_range(order, rest, 3, staged_rest, range.begin(), range.end());
    }
  });
  order.key_cells = outside;
  if (same_result && !changed.load()) {
    if (!with_cells) order.cell.clear();
    return false;
  }
  sort_by_key(outside, with_cells, order);
  if (!staged_rest.empty()) stage_points(order, rest, 3, staged_rest);
  return true;
}

}  // namespace probedeform
