#include "deform/grid_order.hpp"

#include <algorithm>
#include <array>
#include <limits>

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

PointGridOrder point_grid_order(const ProbeGrid& grid, std::span<const double> rest, bool with_cells) {
  PointGridOrder order;
  point_grid_order(grid, rest, with_cells, order);
  return order;
}

void point_grid_order(const ProbeGrid& grid, std::span<const double> rest, bool with_cells, PointGridOrder& order) {
  constexpr std::uint32_t kOctants = 8;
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
  const std::size_t keys = (outside + 1) * kOctants;
  HugePageVector<std::uint32_t>& next = order.counts;
  next.assign(keys + 1, 0);
  for (const std::uint32_t k : key) ++next[k + 1];
  for (std::size_t k = 0; k < keys; ++k) next[k + 1] += next[k];
  order.order.resize(n);
  order.cell.resize(with_cells ? n : 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t position = next[key[i]]++;
    order.order[position] = static_cast<std::uint32_t>(i);
    if (with_cells) {
      const std::uint32_t c = key[i] / kOctants;
      order.cell[position] = c == outside ? -1 : static_cast<std::int64_t>(c);
    }
  }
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
