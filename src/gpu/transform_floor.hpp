#pragma once
// The floor of the Vulkan backend, for `probedeform bench`: one chunk of
// points through shaders/transform_points.comp, x -> A x + t with one matrix in float32,
// timed by the device's timestamps like GpuDeformer's dispatch. The deform's dispatch over
// this floor is what the weights and the blend cost on the device, apart from streaming the
// points through a shader at all.
//
// Self-contained: its own instance, device, buffers and pipeline, created and destroyed by
// the one call, so the deformer's code is untouched by it.
#include <cstddef>
#include <optional>
#include <string>

#include "gpu/result.hpp"

namespace probedeform::gpu {

struct FloorTiming {
  std::size_t points = 0;  // of the chunk
  double seconds = 0.0;    // the best dispatch
  double points_per_second = 0.0;
};

// `points` points (one chunk in mapped memory: at most what one binding holds) transformed
// `repeats` times after one untimed dispatch, on `device` (as GpuOptions::device: NAME or
// INDEX; none, the preferred). Fails with the reason where no device can be used. Where the
// queue has no timestamps, the host's wall time of submit and wait instead.
Result<FloorTiming> time_transform_floor(const std::optional<std::string>& device, std::size_t points, int repeats);

}  // namespace probedeform::gpu
