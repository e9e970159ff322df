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
  constexpr std::uint32_t kOctants = 8;
  constexpr std::size_t kGrain = 4096;
  const std::size_t n = rest.size() / 3;
  const std::size_t outside = grid.cell_count();  // < 2^24 (ProbeGrid's cap): keys fit 32 bits
  const std::array<std::uint32_t, 3> dims = grid.dims();
  const Vec3 origin = grid.origin();
  const double cell_size = grid.cell_size();
  HugePageVector<std::uint32_t> key(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      // ProbeGrid::cell_of's arithmetic (the same t, so the same cell), and the octant.
      std::uint32_t k[3], octant = 0;
      bool inside = true;
      for (int a = 0; a < 3; ++a) {
        const double t = (rest[3 * i + a] - origin(a)) / cell_size;
        inside = inside && t >= 0.0 && t < static_cast<double>(dims[a]);  // NaN is outside too
        const std::uint32_t whole = inside ? static_cast<std::uint32_t>(t) : 0;
        k[a] = std::min(whole, dims[a] - 1);
        octant |= (t - static_cast<double>(whole) >= 0.5 ? 1u : 0u) << a;
      }
      const std::uint32_t c = inside ? k[0] + dims[0] * (k[1] + dims[1] * k[2]) : static_cast<std::uint32_t>(outside);
      key[i] = c * kOctants + (inside ? octant : 0);
    }
  });
  const std::size_t keys = (outside + 1) * kOctants;
  std::vector<std::uint32_t> next(keys + 1, 0);
  for (const std::uint32_t k : key) ++next[k + 1];
  for (std::size_t k = 0; k < keys; ++k) next[k + 1] += next[k];
  PointGridOrder result;
  result.order.resize(n);
  if (with_cells) result.cell.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t position = next[key[i]]++;
    result.order[position] = static_cast<std::uint32_t>(i);
    if (with_cells) {
      const std::uint32_t c = key[i] / kOctants;
      result.cell[position] = c == outside ? -1 : static_cast<std::int64_t>(c);
    }
  }
  return result;
}

}  // namespace probedeform
