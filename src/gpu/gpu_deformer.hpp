#pragma once
// The vertex deformer on a Vulkan device (the "GPU path"): the same work, and the same
// signature, as deform_points / add_motion_velocity of deform/vertex_deformer.hpp, done by
// the compute shader shaders/deform_points.comp in float32.
//
// Points stream through the device in chunks that fit its storage-buffer limits: for each
// chunk, upload_points (double -> float, relative to the chunk's first point, into mapped
// memory), set_probes (the frame's probe records, relative to the same origin, prepared in
// double), dispatch, download_points (float -> double, plus the origin). Several chunks are
// in flight at once, so the host converts one chunk while the device blends another, and
// device memory is bounded whatever the point count.
//
// Many probes (issue 6): where the weights reach a bounded distance (cutoff, curve ending at
// 0, no softmax) and the rig has more probes than the shader runs as straight-line code, a
// uniform grid over the probes' spheres (weights/probe_grid.hpp) is built once per call and
// travels with each chunk's records, and the shader visits only the candidates of each
// point's cell (gpu/probe_grid_buffer.hpp): the cost grows with the probes in reach. That
// loop reads the records and the grid through texel views of the frame buffer where the
// device's maxTexelBufferElements allows (shaders/deform_layout.h, kSpecTexelRecords): on
// lavapipe about twice the points/s of storage-buffer reads. With a grid the points also go
// up in grid order (deform/grid_order.hpp) and come back to their own places, so that the
// lanes of a subgroup are neighbours in space: they share a cell's list, loop as often as
// one point does, and read the same records. The host's copies take them from, and give
// them back to, the arrays staged in the sort's partition (deform/grid_staging.hpp), not
// the caller's arrays in random order: lavapipe, 10M points, 10,000 probes, cutoff, 2
// threads, copy-in 0.136-0.186 -> 0.090-0.101 s, copy-out 0.077-0.085 -> 0.054-0.066 s.
//
// Accuracy: float32 relative to a local origin, so the error is about 1e-7 of the chunk's
// extent wherever the cloud lies; lie-origin, which blends about the world origin, is the
// exception (its error grows with the distance from the world origin).
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "deform/deform_frame.hpp"
#include "deform/vertex_deformer.hpp"
#include "gpu/result.hpp"

namespace probedeform::gpu {

struct GpuOptions {
  std::optional<std::string> device;  // NAME (case-insensitive substring) or INDEX; else the preferred
  std::size_t chunk_points = 0;       // points per chunk; 0 picks from the device's limits
  bool validation = false;            // VK_LAYER_KHRONOS_validation, messages counted and printed
  bool probe_grid = true;             // false: every probe visited, even where a grid would serve
                                      // (for measuring the grid against the brute-force loop)
  bool texel_records = true;          // false: the grid's loop reads the storage buffer, not the
                                      // texel views (for measuring them; same result to the bit)
  bool grid_order = true;             // false: with a grid, the points go up in memory order, not
                                      // in grid order (for measuring it; same result to the bit)
  bool straight_line = true;          // false: a rig of up to 32 probes is visited in the shader's
                                      // loop, as a grid's candidates are, not as straight-line
                                      // code, and every loop reads the texel views (for
                                      // measuring what a loop costs llvmpipe; same result to
                                      // the bit)
};

// Seconds spent in each phase, summed over all calls since the last reset. With chunks
// overlapped, wall time is less than the sum.
struct GpuTimings {
  double upload = 0.0;    // host: convert and copy into mapped device memory
  double weights = 0.0;   // host: probe records, the probe grid and the points' grid order (built once
                          // a call, written per chunk)
  double dispatch = 0.0;  // device: the compute shader (timestamp queries)
  double download = 0.0;  // host: copy back and convert
  double wall = 0.0;      // the calls themselves, end to end
  std::size_t points = 0;
  std::size_t chunks = 0;
  std::size_t grid_chunks = 0;  // of `chunks`, those whose shader visited a probe grid's candidates
  std::size_t texel_chunks = 0;  // of `chunks`, those whose loop read records (and grid) as texels
};

class GpuDeformer {
 public:
  // The device of `options`, or the reason no device can be used.
  static Result<GpuDeformer> create(const GpuOptions& options = {});

  GpuDeformer(GpuDeformer&&) noexcept;
  GpuDeformer& operator=(GpuDeformer&&) noexcept;
  ~GpuDeformer();

  const std::string& device_name() const;
  std::size_t chunk_points() const;

  // As probedeform::deform_points (vertex_deformer.hpp), on the device.
  void deform_points(const DeformFrame& frame, const PointBuffers& points);

  // Compiles the pipeline that deform_points will take for `frame` and points with these
  // attributes, so that the compile (about a second on lavapipe) can overlap other work.
  // Not to be called while another call on this deformer runs.
  void prepare(const DeformFrame& frame, bool has_mask, std::size_t vectors, std::size_t normals);

  // As probedeform::add_motion_velocity: the difference of two deformed positions per
  // point, both taken on the device.
  void add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                           std::span<const double> rest, std::span<const double> mask,
                           std::span<double> velocity);

  const GpuTimings& timings() const;
  void reset_timings();

  // Validation-layer messages seen so far (0 unless options.validation).
  std::size_t validation_messages() const;

  class Impl;

 private:
  explicit GpuDeformer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace probedeform::gpu
