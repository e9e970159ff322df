#pragma once
// Where the shader reads a frame's probe records and curves (shaders/deform_layout.h,
// kSpecUniformFrame), where the frame buffer fits the uniform block (deform_pipeline.hpp:
// uniform_frame_bytes) and no probe grid is visited:
//   Auto     the uniform block on a GPU: its constant cache is made for reads that every
//            lane of a subgroup makes at once, as the straight-line passes and the loop over
//            every probe make them. On a CPU device (lavapipe) the loop's only: there the loop
//            reads a storage buffer lane by lane and the uniform block once for all lanes
//            (2.6-3.4x the dispatch's speed at 64 probes), and the straight-line passes read
//            the storage buffer a little faster (docs/gpu.md gives the figures).
//   Uniform  the uniform block wherever the frame fits it;
//   Storage  the storage buffer always.
// PROBEDEFORM_GPU_PROBE_RECORDS=uniform or =storage forces one for a deformer's life
// (gpu_deformer.hpp); detail::GpuTuning::frame_read does for tests and bench/.
#include <optional>
#include <string_view>

namespace probedeform::gpu {

enum class FrameRead { Auto, Uniform, Storage };

// "auto", "uniform", "storage"; none for anything else.
inline std::optional<FrameRead> parse_frame_read(std::string_view text) {
  if (text == "auto") return FrameRead::Auto;
  if (text == "uniform") return FrameRead::Uniform;
  if (text == "storage") return FrameRead::Storage;
  return std::nullopt;
}

}  // namespace probedeform::gpu
