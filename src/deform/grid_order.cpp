#include "deform/grid_order.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <limits>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace probedeform {

std::optional<double> grid_reach_factor(const DeformFrame& frame, detail::ProbeSearch search,
                                        std::size_t points, std::size_t min_probes) {
  if (search == detail::ProbeSearch::BruteForce || points == 0 || frame.probes.empty()) return {};
  if (search == detail::ProbeSearch::Automatic && frame.probes.size() < min_probes) return {};
  if (points > std::numeric_limits<std::uint32_t>::max()) return {};  // 32-bit point order
  return reach_factor(frame.weights);
}

namespace {

constexpr std::uint32_t kOctants = 8;  // the sub-cells of a cell in its points' order

// The stable counting sort of the points by key, in two passes that both stream: a
// partition of (key, index) pairs by the key's high bits into buckets, each chunk of points
// writing its share of every bucket in index order, then a counting sort of each bucket by
// the low bits, whose pairs fit the cache and whose output positions are one contiguous
// range. One pass straight into place wrote every point's index and cell at a random
// position, and ran on one core: bench_simd_deform reach/grid_order/threads:1/
// points:10000000/reused 141-166 ms, now 103-110 ms (at 1M, where the random writes stay in
// the cache, 9.5 ms either way); and both passes run on every core.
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
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    std::uint32_t* next = at.data() + c * buckets;
    for (std::size_t i = c * kChunkPoints, end = std::min(n, i + kChunkPoints); i < end; ++i) {
      pairs[next[key[i] >> shift]++] = std::uint64_t{key[i]} << 32 | i;
    }
  });

  // Pass 2: each bucket by the key's low bits, into its range of the order.
  order.order.resize(n);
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
  PointGridOrder order;
  point_grid_order(grid, rest, with_cells, order);
  return order;
}

void point_grid_order(const ProbeGrid& grid, std::span<const double> rest, bool with_cells, PointGridOrder& order) {
  constexpr std::size_t kGrain = 4096;
  const std::size_t n = rest.size() / 3;
  const std::size_t outside = grid.cell_count();  // < 2^24 (ProbeGrid's cap): keys fit 32 bits
  const std::array<std::uint32_t, 3> dims = grid.dims();
  const Vec3 origin = grid.origin();
  // In half cells, h = floor(2 t) along each axis, t = (x - origin) · inverse_cell_size as
  // ProbeGrid::cell_of computes it (doubling is exact): the cell's index is h / 2, cell_of's
  // floor(t), and the octant's bit h % 2. One truncation an axis and no branch: about 1.6x
  // faster than the quotient, floor, fraction and compare with branches it replaces (perf of
  // bench_simd_deform reach/grid_order: from 1.04 to 0.66 times the scatter's samples).
  const double half_cells = 2.0 * grid.inverse_cell_size();
  const std::array<double, 3> half_dims = {2.0 * dims[0], 2.0 * dims[1], 2.0 * dims[2]};
  HugePageVector<std::uint32_t>& key = order.keys;
  key.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      std::uint32_t cell = 0, stride = 1, octant = 0;
      bool inside = true;
      for (std::size_t a = 0; a < 3; ++a) {
        const double t2 = (rest[3 * i + a] - origin(static_cast<Eigen::Index>(a))) * half_cells;
        const bool in_axis = (t2 >= 0.0) & (t2 < half_dims[a]);  // NaN is outside too
        inside &= in_axis;
        // Truncation is floor at t2 >= 0; below 2^25, so an int32 holds it.
        const auto h = static_cast<std::uint32_t>(static_cast<std::int32_t>(in_axis ? t2 : 0.0));
        cell += stride * (h >> 1);
        stride *= dims[a];
        octant |= (h & 1u) << a;
      }
      key[i] = inside ? cell * kOctants + octant : static_cast<std::uint32_t>(outside) * kOctants;
    }
  });
  sort_by_key(outside, with_cells, order);
}

PointGridOrder PointGridOrderCache::take() {
  const std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return {};
  return std::move(cached_);
}

void PointGridOrderCache::give_back(PointGridOrder&& order) {
  const std::lock_guard lock(mutex_);
  cached_ = std::move(order);
}

}  // namespace probedeform
