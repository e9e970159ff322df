#pragma once
// The floor of the Vulkan backend, for `probedeform bench` and bench/gpu_device_report: one
// chunk of points through shaders/transform_points.comp, x -> A x + t with one matrix in
// float32, timed by the device's timestamps around the dispatch alone, like GpuDeformer's
// dispatch. The deform's dispatch over this floor is what the weights and the blend cost on
// the device, apart from streaming the points through a shader at all.
//
// Two placements of the points' buffers, by the deformer's memory roles (HostAccess,
// gpu/compute_device.hpp):
//   DeviceLocal  both in device-local memory (HostAccess::None: a discrete GPU's VRAM, where
//                the deformer's points live), the rest positions put there by a copy before
//                the timing: what the device's own memory streams.
//   Host         both in host memory the shader reads and writes across the bus
//                (HostAccess::Stage: on a discrete GPU system memory over PCIe, not the BAR
//                window): what the deformer's buffers would stream without VRAM.
// Where the device's memory is the host's (lavapipe, integrated GPUs) both are the same memory.
//
// Self-contained: its own instance, device, buffers and pipeline, created and destroyed by
// the one call, so the deformer's code is untouched by it.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "gpu/result.hpp"

namespace probedeform::gpu {

enum class FloorPlacement { DeviceLocal, Host };

// "device-local memory" or "host memory (across the bus)".
inline const char* floor_placement_name(FloorPlacement placement) {
  return placement == FloorPlacement::DeviceLocal ? "device-local memory" : "host memory (across the bus)";
}

struct FloorTiming {
  std::size_t points = 0;  // of the chunk
  double seconds = 0.0;    // the best dispatch
  double points_per_second = 0.0;
  double bytes_per_second = 0.0;  // 24 bytes a point: a float3 read and a float3 written
  // The memory types of the rest and the result, and whether each is device-local.
  std::uint32_t rest_type = 0, result_type = 0;
  bool rest_device_local = false, result_device_local = false;
};

// `points` points (one chunk: at most what one binding, one allocation and one row of
// workgroups hold) transformed `repeats` times after one untimed dispatch, in `placement`,
// on `device` (as GpuOptions::device: NAME or INDEX; none, the preferred). The results are
// read back and checked against the same matrix on the host. Fails with the reason where no
// device can be used, or where the device's results are wrong. Where the queue has no
// timestamps, the host's wall time of submit and wait instead.
Result<FloorTiming> time_transform_floor(const std::optional<std::string>& device, std::size_t points, int repeats,
                                         FloorPlacement placement = FloorPlacement::DeviceLocal);

}  // namespace probedeform::gpu
