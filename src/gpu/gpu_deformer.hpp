#pragma once
// The vertex deformer on a Vulkan device (the "GPU path"): the same work, and the same
// signature, as deform_points / add_motion_velocity of deform/vertex_deformer.hpp, done by
// the compute shader shaders/deform_points.comp in float32.
//
// Points stream through the device in chunks sized from its limits and memory (a discrete
// GPU: up to 64M points, so that a frame is one chunk, one submit and one wait; a device whose
// memory is the host's: 2M): for each chunk,
// upload_points (double -> float, relative to the rig's origin), set_probes (the frame's
// probe records, relative to the same origin, prepared in double), dispatch, download_points
// (float -> double, plus the origin). Several chunks are in flight at once, so the host
// converts one chunk while the device blends another, and device memory is bounded whatever
// the point count.
//
// Memory by role (gpu/compute_device.hpp, gpu/mapped_buffer.hpp). Where the device's memory
// is the host's (lavapipe, integrated GPUs: a memory type device-local, host-visible and
// host-cached at once) the shader reads and writes mapped buffers in place (zero-copy).
// Elsewhere (a discrete GPU; or PROBEDEFORM_GPU_FORCE_STAGING=1, docs/gpu.md) the points'
// buffers live in device-local memory, filled from and emptied into host-memory staging
// buffers (host-cached for what comes back) by vkCmdCopyBuffer in the chunk's own command
// buffer (the copies back on a dedicated transfer queue where the device has one,
// gpu/queue_families.hpp: a second submit after a semaphore, so that they overlap the next
// chunk's dispatch), and only the probe records are written by the host into mapped memory
// (the BAR window where there is one). A buffer whose memory runs short (OUT_OF_DEVICE_MEMORY) goes to
// host memory, which the shader then reads in place; the first such is said once on the log
// (GpuOptions::log). The host never reads device-local memory: download_points reads the
// staging or the mapped host-cached buffer, and compares with the rest positions rounded
// again from the caller's doubles.
//
// A sequence: with keep_input(true), a call that deforms the same arrays (the same data
// pointers and sizes) at the same origin as an earlier call finds their rest positions and
// mask on the device where no call in between overwrote them, and sends only the frame's
// records (and vectors and normals, which the shader overwrites in place);
// GpuTimings::rest_uploads and rest_kept count the chunks. A call's chunks go to the slots
// that hold them, and a new input's to slots that hold no kept input where there are such,
// so that a sequence alternating two small inputs (a file's points and its shared normals'
// hosts) finds both there.
//
// Many probes: where the weights reach a bounded distance (cutoff, curve ending at
// 0, no softmax) and the rig has more probes than the shader runs as straight-line code, a
// uniform grid over the probes' spheres (weights/probe_grid.hpp) is built once per call and
// travels with each chunk's records, and the shader visits only the candidates of each
// point's cell (gpu/probe_grid_buffer.hpp): the cost grows with the probes in reach. That
// loop reads the records and the grid through texel views of the frame buffer where the
// device's maxTexelBufferElements allows (shaders/deform_layout.h, kSpecTexelRecords): on
// lavapipe about twice the points/s of storage-buffer reads. Without a grid, where the frame
// buffer fits the device's uniform range (at most 64 KiB: about 500 probes), the shader reads
// the records and curves from a uniform block of the same buffer, which a GPU serves from its
// constant cache (on a CPU device in the loop only: gpu/frame_read.hpp;
// PROBEDEFORM_GPU_PROBE_RECORDS=uniform or =storage forces either). With a grid the points
// also go up in grid order (deform/grid_order.hpp) and come back to their own places, so that the
// lanes of a subgroup are neighbours in space: they share a cell's list, loop as often as
// one point does, and read the same records. The host's copies take them from, and give
// them back to, the arrays staged in the sort's partition (deform/grid_staging.hpp), not
// the caller's arrays in random order: lavapipe, 10M points, 10,000 probes, cutoff, 2
// threads, copy-in 0.136-0.186 -> 0.090-0.101 s, copy-out 0.077-0.085 -> 0.054-0.066 s.
//
// Accuracy: float32 relative to a local origin, the rig's (deform/float_origin.hpp), so the
// error is about 1e-7 of the rig's extent and of a point's distance from the probes,
// wherever the cloud lies; lie-origin, which blends about the world origin, is the exception
// (its error grows with the distance from the world origin). The origin is the same for
// every chunk and each invocation blends its own point, so a point's result does not
// depend on the other points, the chunks or the order of visit: the same bytes every run.
//
// Points it does not blend (deform/point_isolation.hpp): upload_points sends a point with a
// NaN or infinite coordinate, one of magnitude 2^60 or more, or a NaN mask value as the
// origin with mask 0, and download_points keeps its rest position and leaves its vectors
// and normals (and velocity) as they were; the far ones then go to the double reference
// (finish_float_deform). A non-finite result of any other point is counted on download and
// named (NonFinitePointError).
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <ostream>
#include <span>
#include <string>

#include "deform/deform_frame.hpp"
#include "deform/point_isolation.hpp"
#include "deform/vertex_deformer.hpp"
#include "gpu/pipeline_cache_status.hpp"
#include "gpu/result.hpp"

namespace probedeform::gpu {

struct GpuOptions {
  std::optional<std::string> device;  // NAME (case-insensitive substring) or INDEX; else the preferred
  std::size_t chunk_points = 0;       // points per chunk; 0 picks from the device's limits
  bool validation = false;            // VK_LAYER_KHRONOS_validation, messages counted and printed
  // The folder of the pipeline cache; none: the environment's (gpu/pipeline_cache.hpp:
  // PROBEDEFORM_CACHE_DIR, XDG_CACHE_HOME, HOME), and no cache on disk without them.
  std::optional<std::filesystem::path> cache_folder;
  // Where the one warning that device memory ran short goes; none: std::cerr.
  std::ostream* log = nullptr;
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
  std::size_t grid_chunks = 0;        // of `chunks`, those whose shader visited a probe grid's candidates
  std::size_t texel_chunks = 0;       // of `chunks`, those whose loop read records (and grid) as texels
  std::size_t uniform_chunks = 0;     // of `chunks`, those that read records and curves from the uniform block
  std::size_t submits = 0;            // vkQueueSubmit calls: one a chunk, two where its copies back go apart
  std::size_t descriptor_writes = 0;  // vkUpdateDescriptorSets calls: one a new buffer set
  std::size_t rest_uploads = 0;       // of `chunks`, those whose rest positions (and mask) went to the device
  std::size_t rest_kept = 0;          // of `chunks`, those that found them there from an earlier call (keep_input)

  // Of `chunks`, those that read records and curves from the storage buffer: neither from the
  // uniform block nor as texels (the two never meet in one chunk).
  std::size_t storage_chunks() const { return chunks - uniform_chunks - texel_chunks; }
};

// What it took to get ready, once per deformer (reset_timings leaves it): the instance,
// the device, and the pipelines, compiled or found in the pipeline cache.
struct GpuStartup {
  double instance = 0.0;        // the loader and the instance
  double device = 0.0;          // choosing the device, the logical device, its pools and buffers
  double pipeline_cache = 0.0;  // reading and checking the cache file (of `device`)
  double pipelines = 0.0;       // vkCreateComputePipelines, every pipeline so far
  std::size_t pipelines_created = 0;
  // Of pipelines_created, those the driver took from the cache; known only where the
  // device reports it (VK_EXT_pipeline_creation_feedback: `feedback`).
  std::size_t pipeline_cache_hits = 0;
  bool feedback = false;
  PipelineCacheStatus cache;

  double total() const { return instance + device + pipelines; }
};

class GpuDeformer;

namespace detail {
struct GpuTuning;
Result<GpuDeformer> create_tuned(const GpuOptions& options, const GpuTuning& tuning);
}  // namespace detail

class GpuDeformer {
 public:
  // The device of `options`, or the reason no device can be used.
  static Result<GpuDeformer> create(const GpuOptions& options = {});

  GpuDeformer(GpuDeformer&&) noexcept;
  GpuDeformer& operator=(GpuDeformer&&) noexcept;
  ~GpuDeformer();

  const std::string& device_name() const;
  std::size_t chunk_points() const;

  // As probedeform::deform_points (vertex_deformer.hpp), on the device, with the points
  // isolated as point_isolation.hpp says: what was left unchanged or computed in double.
  // Throws NonFinitePointError for a point whose result is not finite.
  IsolatedPoints deform_points(const DeformFrame& frame, const PointBuffers& points);

  // Compiles the pipeline that deform_points will take for `frame` and points with these
  // attributes, so that the compile (about a second on lavapipe) can overlap other work.
  // Not to be called while another call on this deformer runs.
  void prepare(const DeformFrame& frame, bool has_mask, std::size_t vectors, std::size_t normals);

  // As probedeform::add_motion_velocity: the difference of two deformed positions per
  // point, both taken on the device; points isolated likewise.
  IsolatedPoints add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                                     std::span<const double> rest, std::span<const double> mask,
                                     std::span<double> velocity);

  // true: a call of the same input arrays as an earlier call (same data pointers and sizes,
  // the same rig origin) takes their rest positions and mask as the device holds them from
  // that call, so the caller must not have changed their values in between (or must
  // forget_input them). false (the default): every call sends them.
  void keep_input(bool keep);
  // Forgets what the device holds from earlier calls of these arrays (by address: of
  // `rest`, or of `mask` where not empty): the next call of them sends them whatever
  // keep_input says (for a caller whose kept arrays changed in place). Other arrays kept
  // stay kept.
  void forget_input(std::span<const double> rest, std::span<const double> mask);
  // Whether the points' buffers are device-local with staging copies (a discrete GPU, or
  // forced), not mapped memory the shader reads in place.
  bool staged() const;
  // Buffers placed in host memory because device memory ran short.
  std::size_t host_fallbacks() const;

  const GpuTimings& timings() const;
  void reset_timings();
  GpuStartup startup() const;

  // Validation-layer messages seen so far (0 unless options.validation).
  std::size_t validation_messages() const;

  class Impl;

 private:
  friend Result<GpuDeformer> detail::create_tuned(const GpuOptions& options, const detail::GpuTuning& tuning);
  explicit GpuDeformer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace probedeform::gpu
