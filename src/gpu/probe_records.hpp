#pragma once
// What the shader receives for one chunk of points (shaders/deform_layout.h): the frame
// buffer (one record per probe, then the weight curves, then the probe grid where the frame
// takes one: probe_grid_buffer.hpp), the push constants and the
// specialisation constants, from a DeformFrame prepared on the CPU in double.
//
// Records are relative to the chunk's origin o. Each probe's map A is conjugated by the
// translation by o, A'(x') = A(x' + o) - o, so the shader works on x' = x - o and writes
// y' = y - o; the blends are equivariant under that conjugation (math.md), lie-origin
// excepted, which gets o itself. In double, per mode:
//   centre      c' = c - o                      (every mode, and the weights)
//   se3         u' = u + ω × o                  (the twist [[ω]x, u] conjugated)
//   log4        b' = b + L o                    (log A = [[L, b], [0, 0]] conjugated)
//   dq          G'(x') = R x' + (c' + t - R c')
//   linear      T' = Â o + T(A) - o
// and the rest (ω, Y, S, t, log Â, q) unchanged.
#include <cstddef>
#include <cstdint>
#include <span>

#include "deform/deform_frame.hpp"
#include "gpu/deform_layout.hpp"
#include "gpu/deform_pipeline.hpp"
#include "math/types.hpp"

namespace probedeform::gpu {

// Floats of the frame buffer for `frame`: its records, then its three curves.
std::size_t frame_buffer_floats(const DeformFrame& frame);

// Fills `out` (frame_buffer_floats(frame) floats) for a chunk with origin `origin`.
// Precondition: each weight probe's centre is its probe's centre, as make_deform_frame makes
// them (the record holds one centre).
void write_frame_buffer(const DeformFrame& frame, const Vec3& origin, std::span<float> out);

// The push constants of a chunk of `points` points with `vectors` vector attributes and
// `normals` normal attributes.
DeformPush make_push(const DeformFrame& frame, const Vec3& origin, std::uint32_t points, std::uint32_t vectors,
                     std::uint32_t normals);

// The attributes a chunk's points carry.
struct PointLayout {
  bool has_mask = false;
  std::uint32_t vectors = 0;  // vector attributes
  std::uint32_t normals = 0;  // normal attributes
};

// How the shader's passes visit the probes.
struct PassChoice {
  // The passes visit the candidates of the frame buffer's probe grid (probe_grid_buffer.hpp).
  bool probe_grid = false;
  // The loop reads the records (and the grid) through the frame buffer's texel views
  // (kSpecTexelRecords); the caller sets it only where the frame buffer fits
  // maxTexelBufferElements. Ignored for straight-line passes.
  bool texel_records = false;
  // A rig small enough runs as straight-line passes; false: in the loop, as a grid's
  // candidates are (detail::GpuTuning::straight_line).
  bool straight_line = true;
  // The records and curves come from the frame buffer's uniform block (kSpecUniformFrame)
  // where the passes are straight-line code (`uniform_straight_line`) or a loop over every
  // probe (`uniform_loop`); the caller sets them only where the frame buffer fits the block,
  // as the device takes it (deform_pipeline.hpp: uniform_frame_bytes, reads_uniform_frame).
  // Ignored with a grid, whose lanes read different probes, and where the loop reads texels.
  bool uniform_straight_line = false;
  bool uniform_loop = false;
  // The uniform block's length in vec4s (kSpecUniformFrameVec4s), whether or not it is read:
  // the device's uniform_frame_bytes / 16, the range of its binding.
  std::uint32_t uniform_frame_vec4s = kMinUniformFrameBytes / 16;
};

// The specialisation constants of `frame`'s blend and weights for `points`.
SpecialisationKey specialisation_key(const DeformFrame& frame, const PointLayout& points, std::uint32_t workgroup_size,
                                     const PassChoice& passes = {});

}  // namespace probedeform::gpu
