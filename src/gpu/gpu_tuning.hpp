#pragma once
// Switches that turn one part of the GPU deformer off, so that bench/ can measure the part
// against its alternative and tests can prove that both give the same result. Not for
// users: every default is the deformer's own choice, and GpuDeformer::create takes none.
#include "gpu/frame_read.hpp"
#include "gpu/gpu_deformer.hpp"
#include "gpu/result.hpp"

namespace probedeform::gpu::detail {

struct GpuTuning {
  // false: every probe visited, even where a probe grid would serve.
  bool probe_grid = true;
  // false: the loop reads records and grid from the storage buffer, not the texel views.
  bool texel_records = true;
  // false: with a grid, the points go up in memory order, not in grid order.
  bool grid_order = true;
  // false: a rig small enough for straight-line code is visited in the shader's loop, and
  // every loop reads the texel views (what a loop costs, grid or not).
  bool straight_line = true;
  // true: device-local buffers and staging copies even where the device's memory is the
  // host's (as PROBEDEFORM_GPU_FORCE_STAGING=1), the path a discrete GPU takes.
  bool force_staging = false;
  // true: every allocation from device-local memory fails as if the heap were full, so
  // that each buffer falls back to host memory (MemoryEvents::fail_device_local).
  bool fail_device_local = false;
  // true: with staging, the copies back to the host go in a command buffer of their own,
  // submitted after a semaphore the dispatch signals, on the compute queue where the device
  // has no transfer family (as they go on a dedicated transfer queue where it has one): that
  // path's structure, run on lavapipe.
  bool split_copy_out = false;
  // Where the records and curves are read (frame_read.hpp); Auto: the device's choice, or
  // PROBEDEFORM_GPU_PROBE_RECORDS where it is set.
  FrameRead frame_read = FrameRead::Auto;
};

// As GpuDeformer::create, with `tuning`.
Result<GpuDeformer> create_tuned(const GpuOptions& options, const GpuTuning& tuning);

}  // namespace probedeform::gpu::detail
