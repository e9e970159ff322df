#include "weights/probe_grid.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <iterator>
#include <limits>
#include <string>
#include <utility>

#include "util/error.hpp"

namespace probedeform {

namespace {

// Every sphere is grown by kGridPad cells plus kCoordinatePad times the largest coordinate
// of the grid's box before it is tested against the cells: floor((x - origin) / cell)
// rounds, and so do the cells' bounds. In double that is ~1e-16 relative; the pad is set
// for float32 (the shader's 2^-24 ≈ 6e-8, twice), so the GPU may use the same lists. A
// larger sphere only adds candidates whose weight is 0, never changes a result.
constexpr double kGridPad = 1e-5;
constexpr double kCoordinatePad = 2.5e-7;

// The cell count cap: at least kMinCellCap, kCellsPerProbe per probe, never above
// kMaxCells (4 bytes of cell_start each: 64 MiB at most).
constexpr double kMinCellCap = 4096.0;
constexpr double kCellsPerProbe = 64.0;
constexpr double kMaxCells = 16777216.0;  // 2^24

// Cells along one axis for an extent, at least 1; in double and clamped above the cap, so
// that a huge extent over a tiny cell cannot overflow before the cell grows to fit.
double cells_along(double extent, double cell) { return std::clamp(std::ceil(extent / cell), 1.0, 2.0 * kMaxCells); }

double median(std::vector<double> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

}  // namespace

std::optional<double> reach_factor(const WeightSettings& ramp) {
  if (ramp.normalisation == Normalisation::Softmax) return std::nullopt;  // exp(0) > 0
  switch (ramp.falloff) {
    case Falloff::Cutoff:
      return 1.0;  // w_i = 0 for d_i >= r_i, whatever the power
    case Falloff::Curve: {
      // f is clamped to its last value beyond the last point, so that value must be 0; then
      // f is 0 from the first point of the final run of zeros on (linear between zeros).
      const auto& curve = ramp.curve;
      if (curve.empty() || curve.back().second != 0.0) return std::nullopt;
      std::size_t first_zero = curve.size() - 1;
      while (first_zero > 0 && curve[first_zero - 1].second == 0.0) --first_zero;
      // All zeros: f = 0 everywhere (the front value holds before the first point).
      const double u = first_zero == 0 ? 0.0 : curve[first_zero].first;
      if (!std::isfinite(u)) return std::nullopt;
      return std::max(0.0, u);  // u = d / r >= 0
    }
    case Falloff::Inverse:   // s r / d^p > 0 at every distance
    case Falloff::Harmonic:  // a Laplace solve over the whole mesh
      return std::nullopt;
  }
  return std::nullopt;
}

std::optional<double> reach_factor(const WeightConfig& config) {
  if (config.components_equal()) return reach_factor(config.rotation);
  double largest = 0.0;
  for (const WeightSettings* ramp : {&config.rotation, &config.stretch, &config.translation}) {
    const std::optional<double> factor = reach_factor(*ramp);
    if (!factor) return std::nullopt;
    largest = std::max(largest, *factor);
  }
  return largest;
}

double shader_cell_per_reach(std::size_t probes) {
  constexpr double kFinestUpTo = 16384.0;
  return std::clamp(kShaderCellPerReach * std::cbrt(static_cast<double>(probes) / kFinestUpTo), kShaderCellPerReach,
                    2.0 * kShaderCellPerReach);
}

ProbeGrid::ProbeGrid(std::span<const WeightProbe> probes, double reach_factor, double cell_per_reach) {
  assert(std::isfinite(reach_factor) && reach_factor >= 0.0);
  assert(cell_per_reach > 0.0);
  assert(probes.size() < std::numeric_limits<std::uint32_t>::max());
  for (std::size_t i = 0; i < probes.size(); ++i) {
    if (!probes[i].centre.allFinite()) {
      throw InputError("probe " + std::to_string(i) + ": centre is not finite");
    }
    if (!(std::isfinite(probes[i].radius) && probes[i].radius >= 0.0)) {
      throw InputError("probe " + std::to_string(i) + ": radius must be finite and >= 0");
    }
  }
  if (probes.empty()) return;  // no cells: every point is outside

  // The spheres' radii and their bounding box.
  std::vector<double> reach(probes.size());
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (std::size_t i = 0; i < probes.size(); ++i) {
    reach[i] = reach_factor * probes[i].radius;
    lo = lo.cwiseMin(probes[i].centre - Vec3::Constant(reach[i]));
    hi = hi.cwiseMax(probes[i].centre + Vec3::Constant(reach[i]));
  }

  // Cell size: cell_per_reach times the median reach radius (the largest if that is 0; with
  // every radius 0, the box's extent, or 1 for a single point).
  double cell = cell_per_reach * median(reach);
  if (!(cell > 0.0)) cell = *std::max_element(reach.begin(), reach.end());
  if (!(cell > 0.0)) cell = (hi - lo).maxCoeff();
  if (!(cell > 0.0)) cell = 1.0;

  const double magnitude = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
  const double pad = kGridPad * cell + kCoordinatePad * magnitude;
  lo.array() -= pad;
  hi.array() += pad;

  // Grow the cell until the grid fits the cap.
  const double cap = std::min(kMaxCells, std::max(kMinCellCap, kCellsPerProbe * static_cast<double>(probes.size())));
  const Vec3 extent = hi - lo;
  auto cell_count_at = [&](double size) {
    return cells_along(extent.x(), size) * cells_along(extent.y(), size) * cells_along(extent.z(), size);
  };
  for (double count = cell_count_at(cell); count > cap; count = cell_count_at(cell)) {
    cell *= std::max(1.01, std::cbrt(count / cap));
  }
  origin_ = lo;
  cell_size_ = cell;
  inverse_cell_size_ = 1.0 / cell;
  for (int a = 0; a < 3; ++a) {
    dims_[static_cast<std::size_t>(a)] = static_cast<std::uint32_t>(cells_along(extent(a), cell));
  }
  const std::size_t cells = std::size_t{dims_[0]} * dims_[1] * dims_[2];

  // In cell units, where the grid's cell k along an axis is [k, k + 1): the cells [first,
  // last] that the interval [centre - half, centre + half] meets, clamped to the grid, and
  // the gap from a centre to cell k.
  const auto& dims = dims_;
  // (Clamped to [0, n - 1] first, the truncating cast is floor: no libm call, which is
  // most of the build's time otherwise.)
  auto cells_meeting = [](double centre, double half, std::uint32_t n) {
    const double top = static_cast<double>(n - 1);
    return std::array<std::uint32_t, 2>{static_cast<std::uint32_t>(std::clamp(centre - half, 0.0, top)),
                                        static_cast<std::uint32_t>(std::clamp(centre + half, 0.0, top))};
  };
  auto gap = [](double centre, std::uint32_t k) {
    const double low = static_cast<double>(k);
    return std::max(std::max(low - centre, centre - (low + 1.0)), 0.0);
  };
  // Every cell that probe i's grown sphere meets, row by row: a row (iy, iz) holds the
  // sphere's section there, a disc whose x extent is one run of cells.
  auto for_each_cell = [&](std::size_t i, auto&& visit) {
    const Vec3 p = (probes[i].centre - origin_) / cell;
    const double r = (reach[i] + pad) / cell;
    const auto z = cells_meeting(p.z(), r, dims[2]);
    for (std::uint32_t iz = z[0]; iz <= z[1]; ++iz) {
      const double gz = gap(p.z(), iz);
      const double rz2 = r * r - gz * gz;  // the squared radius of the slab's section
      if (rz2 < 0.0) continue;
      const auto y = cells_meeting(p.y(), std::sqrt(rz2), dims[1]);
      for (std::uint32_t iy = y[0]; iy <= y[1]; ++iy) {
        const double gy = gap(p.y(), iy);
        const double ry2 = rz2 - gy * gy;
        if (ry2 < 0.0) continue;
        const auto x = cells_meeting(p.x(), std::sqrt(ry2), dims[0]);
        const std::uint32_t row = dims[0] * (iy + dims[1] * iz);
        for (std::uint32_t ix = x[0]; ix <= x[1]; ++ix) visit(row + ix);
      }
    }
  };

  // One pass records each probe's cells (ascending probes) and counts each cell's probes;
  // then a stable counting sort by cell: each cell's list comes out ascending.
  cell_start_.assign(cells + 1, 0);
  std::vector<std::uint32_t> visited;                   // the cells of probe 0, then of probe 1, ...
  std::vector<std::uint32_t> probe_end(probes.size());  // where each probe's cells end
  visited.reserve(probes.size() * 32);
  for (std::size_t i = 0; i < probes.size(); ++i) {
    for_each_cell(i, [&](std::uint32_t c) {
      visited.push_back(c);
      ++cell_start_[c + 1];
    });
    probe_end[i] = static_cast<std::uint32_t>(visited.size());
  }
  for (std::size_t c = 0; c < cells; ++c) {
    max_cell_probes_ = std::max<std::size_t>(max_cell_probes_, cell_start_[c + 1]);
    cell_start_[c + 1] += cell_start_[c];
  }
  indices_.resize(visited.size());
  std::vector<std::uint32_t> next(cell_start_.begin(), cell_start_.end() - 1);
  for (std::uint32_t i = 0, k = 0; i < probes.size(); ++i) {
    for (; k < probe_end[i]; ++k) indices_[next[visited[k]]++] = i;
  }
}

bool ProbeGrid::operator==(const ProbeGrid& other) const {
  return origin_ == other.origin_ && cell_size_ == other.cell_size_ && dims_ == other.dims_ &&
         cell_start_ == other.cell_start_ && indices_ == other.indices_;
}

std::int64_t ProbeGrid::cell_of(const Vec3& x) const {
  std::array<std::uint32_t, 3> k{};
  for (std::size_t a = 0; a < 3; ++a) {
    const auto axis = static_cast<Eigen::Index>(a);
    const double t = (x(axis) - origin_(axis)) * inverse_cell_size_;
    if (!(t >= 0.0) || t >= static_cast<double>(dims_[a])) return -1;  // NaN is outside too
    k[a] = std::min(static_cast<std::uint32_t>(t), dims_[a] - 1);
  }
  return static_cast<std::int64_t>(k[0]) +
         static_cast<std::int64_t>(dims_[0]) * (k[1] + static_cast<std::int64_t>(dims_[1]) * k[2]);
}

std::span<const std::uint32_t> ProbeGrid::candidates(const Vec3& x) const {
  const std::int64_t cell = cell_of(x);
  if (cell < 0) return {};
  return cell_probes(static_cast<std::size_t>(cell));
}

std::span<const std::uint32_t> ProbeGrid::union_of_cells(std::span<const std::int64_t> cells,
                                                         std::vector<std::uint32_t>& merged,
                                                         std::vector<std::uint32_t>& buffer) const {
  std::span<const std::uint32_t> result;
  bool merging = false;
  std::int64_t previous = -1;
  for (const std::int64_t cell : cells) {
    if (cell < 0 || cell == previous) continue;
    previous = cell;
    const auto list = cell_probes(static_cast<std::size_t>(cell));
    if (list.empty()) continue;
    if (!merging && result.empty()) {
      result = list;
      continue;
    }
    if (!merging) {
      merged.assign(result.begin(), result.end());
      merging = true;
    }
    buffer.clear();
    std::set_union(merged.begin(), merged.end(), list.begin(), list.end(), std::back_inserter(buffer));
    std::swap(merged, buffer);
  }
  return merging ? std::span<const std::uint32_t>(merged) : result;
}

}  // namespace probedeform
