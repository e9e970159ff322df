#include "gpu/probe_grid_buffer.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cstdint>

#include "gpu/deform_layout.hpp"

namespace probedeform::gpu {

static_assert(kGridMinProbes == kMaxUnrolledProbes + 1, "the grid where the straight-line passes end");

namespace {

float bits_of(std::uint32_t value) { return std::bit_cast<float>(value); }

}  // namespace

bool takes_probe_grid(const DeformFrame& frame) {
  return frame.weight_probes.size() >= kGridMinProbes && reach_factor(frame.weights).has_value();
}

std::shared_ptr<const ProbeGrid> make_probe_grid(const DeformFrame& frame, KeptProbeGrid& kept) {
  if (!takes_probe_grid(frame)) return nullptr;
  return kept.grid(frame.weight_probes, *reach_factor(frame.weights),
                   shader_cell_per_reach(frame.weight_probes.size()));
}

std::size_t probe_grid_floats(const ProbeGrid& grid) {
  return kGridCellStart + grid.cell_start().size() + grid.indices().size();
}

void write_probe_grid_header(const ProbeGrid& grid, const Vec3& origin, std::span<float> out) {
  assert(out.size() >= kGridCellStart);
  const Vec3 corner = grid.origin() - origin;  // in double, then float, as the points
  for (int k = 0; k < 3; ++k) out[kGridOrigin + k] = static_cast<float>(corner(k));
  out[kGridInverseCellSize] = static_cast<float>(1.0 / grid.cell_size());
  for (std::size_t k = 0; k < 3; ++k) out[kGridDims + k] = bits_of(grid.dims()[k]);
  out[kGridIndices] = bits_of(static_cast<std::uint32_t>(kGridCellStart + grid.cell_start().size()));
}

void write_probe_grid(const ProbeGrid& grid, const Vec3& origin, std::span<float> out) {
  assert(out.size() >= probe_grid_floats(grid));
  write_probe_grid_header(grid, origin, out);
  const std::span<const std::uint32_t> starts = grid.cell_start();
  const std::span<const std::uint32_t> indices = grid.indices();
  const std::size_t indices_at = kGridCellStart + starts.size();
  std::transform(starts.begin(), starts.end(), out.begin() + kGridCellStart, bits_of);
  std::transform(indices.begin(), indices.end(), out.begin() + static_cast<std::ptrdiff_t>(indices_at), bits_of);
}

}  // namespace probedeform::gpu
