// The probe grid as the shader reads it (src/gpu/probe_grid_buffer.hpp), on the host alone:
// when it is taken, and the floats it writes (shaders/deform_layout.h, kGrid*). No device.
#include "gpu/probe_grid_buffer.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "deform/deform_frame.hpp"
#include "weights/probe_grid.hpp"

namespace probedeform {
namespace {

// The header's offsets as deform_layout.h states them (that header is the gpu library's
// private one): origin 0, inverse cell size 3, dims 4, indices' start 7, cell starts 8.
constexpr std::size_t kOrigin = 0, kInverseCellSize = 3, kDims = 4, kIndices = 7, kCellStart = 8;

std::uint32_t bits(float value) { return std::bit_cast<std::uint32_t>(value); }

// `count` probes of radius 1 along x, 1 apart, with weights of this ramp.
DeformFrame row_of_probes(std::size_t count, const WeightSettings& ramp) {
  DeformFrame frame;
  frame.weights.rotation = frame.weights.stretch = frame.weights.translation = ramp;
  for (std::size_t i = 0; i < count; ++i) {
    frame.weight_probes.push_back({Vec3(static_cast<double>(i), 0.0, 0.0), 1.0, 1.0});
  }
  return frame;
}

WeightSettings cutoff() {
  WeightSettings s;
  s.falloff = Falloff::Cutoff;
  return s;
}

// Taken for bounded reach and at least kGridMinProbes probes (below, the shader's
// straight-line passes are faster); never for inverse weights, which reach everywhere.
TEST(ProbeGridBuffer, TakenForManyProbesOfBoundedReach) {
  EXPECT_TRUE(gpu::takes_probe_grid(row_of_probes(gpu::kGridMinProbes, cutoff())));
  EXPECT_FALSE(gpu::takes_probe_grid(row_of_probes(gpu::kGridMinProbes - 1, cutoff())));
  EXPECT_FALSE(gpu::takes_probe_grid(row_of_probes(1000, WeightSettings{})));  // inverse
  KeptProbeGrid kept;
  EXPECT_EQ(gpu::make_probe_grid(row_of_probes(1000, WeightSettings{}), kept), nullptr);
  EXPECT_NE(gpu::make_probe_grid(row_of_probes(40, cutoff()), kept), nullptr);
}

// The written floats are the ProbeGrid's flat form: its origin relative to the chunk's (in
// double, then float), 1 / cell size, dims and the lists as uint bit patterns, the indices
// right after the cell starts.
TEST(ProbeGridBuffer, WritesTheGridRelativeToTheChunkOrigin) {
  const DeformFrame frame = row_of_probes(40, cutoff());
  const ProbeGrid grid(frame.weight_probes, 1.0);
  const Vec3 chunk_origin(1e5 + 0.25, -3.0, 7.5);
  std::vector<float> out(gpu::probe_grid_floats(grid), -1.0f);
  ASSERT_EQ(out.size(), kCellStart + grid.cell_start().size() + grid.indices().size());
  gpu::write_probe_grid(grid, chunk_origin, out);

  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(out[kOrigin + k], static_cast<float>(grid.origin()(k) - chunk_origin(k))) << k;
  }
  EXPECT_EQ(out[kInverseCellSize], static_cast<float>(1.0 / grid.cell_size()));
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(bits(out[kDims + k]), grid.dims()[k]) << k;
  const std::size_t indices_at = kCellStart + grid.cell_start().size();
  EXPECT_EQ(bits(out[kIndices]), indices_at);
  for (std::size_t c = 0; c < grid.cell_start().size(); ++c) {
    ASSERT_EQ(bits(out[kCellStart + c]), grid.cell_start()[c]) << "cell start " << c;
  }
  for (std::size_t j = 0; j < grid.indices().size(); ++j) {
    ASSERT_EQ(bits(out[indices_at + j]), grid.indices()[j]) << "index " << j;
  }
  // A point near probe 7's centre finds probe 7 among its cell's candidates, through the
  // written floats as the shader reads them.
  const Vec3 x = Vec3(7.1, 0.05, 0.0) - chunk_origin;
  std::uint32_t cell = 0, stride = 1;
  for (std::size_t k = 0; k < 3; ++k) {
    const double at = std::floor((x(static_cast<Eigen::Index>(k)) - out[kOrigin + k]) * out[kInverseCellSize]);
    ASSERT_GE(at, 0.0);
    ASSERT_LT(at, bits(out[kDims + k]));
    cell += static_cast<std::uint32_t>(at) * stride;
    stride *= bits(out[kDims + k]);
  }
  bool found = false;
  for (std::uint32_t j = bits(out[kCellStart + cell]); j < bits(out[kCellStart + cell + 1]); ++j) {
    found = found || bits(out[indices_at + j]) == 7u;
  }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace probedeform
