#include "gpu/gpu_deformer.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "deform/float_origin.hpp"
#include "deform/grid_order.hpp"
#include "deform/grid_staging.hpp"
#include "deform/point_isolation.hpp"
#include "gpu/compute_device.hpp"
#include "gpu/copy_buffer.hpp"
#include "gpu/deform_layout.hpp"
#include "gpu/deform_pipeline.hpp"
#include "gpu/device_selection.hpp"
#include "gpu/frame_read.hpp"
#include "gpu/gpu_tuning.hpp"
#include "gpu/mapped_buffer.hpp"
#include "gpu/memory_barrier.hpp"
#include "gpu/probe_grid_buffer.hpp"
#include "gpu/probe_records.hpp"
#include "gpu/vulkan_error.hpp"
#include "gpu/vulkan_instance.hpp"
#include "util/error.hpp"

namespace probedeform::gpu {

namespace {

// Chunks in flight: the host fills one while the device blends the next and the one after
// waits its turn, so neither side idles on the other.
constexpr std::size_t kSlots = 3;

// Invocations per workgroup, where the device allows (Vulkan guarantees 128): on lavapipe
// 256 measured about 25% faster than 64, and 1024 no faster than 256.
constexpr std::uint32_t kPreferredWorkgroupSize = 256;

// Points per chunk unless asked otherwise. A device with memory of its own: as many as a
// quarter of its device-local heap holds in kSlots slots of positions, deformed positions
// and mask (kChunkBytesPerPoint a point), at most kMaxChunkPoints and at least
// kMinChunkPoints. A frame of up to that many points is one chunk: one submit and one wait,
// and an H100's 32M points are about 0.25 ms of its work, against a submit's tens of µs. The
// buffers grow to the chunks deformed, so a small cloud takes little memory however large
// the chunk may be. A device whose memory is the host's (lavapipe, integrated GPUs):
// kMinChunkPoints, 24 MB of positions a buffer, so that a dispatch's 55-75 µs overhead on
// lavapipe is nothing, the host's memory holds three slots of ~200 MB beside the caller's
// arrays, and the host converts one chunk while the device blends another.
constexpr std::size_t kMaxChunkPoints = std::size_t{1} << 26;
constexpr std::size_t kMinChunkPoints = std::size_t{1} << 21;
constexpr std::size_t kChunkBytesPerPoint = 7 * sizeof(float);

// Points per TBB task in the host's conversions.
constexpr std::size_t kConvertGrain = std::size_t{1} << 15;

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// Positions first .. first + count - 1 of the call's order of visit: memory order, or with a
// grid the points' grid order; point(i) is the index of the chunk's i-th point.
struct Chunk {
  std::size_t first = 0;
  std::size_t count = 0;
  // The rig's (deform/float_origin.hpp), the same for every chunk: no point's result
  // depends on the chunk it falls in, nor on the order of visit.
  Vec3 origin = Vec3::Zero();
  const std::uint32_t* order = nullptr;  // or none: memory order

  std::size_t point(std::size_t i) const { return order == nullptr ? first + i : order[first + i]; }
};

// What the host's loops counted (deform/point_isolation.hpp), from any thread; they add
// only where they find something.
struct SharedCensus {
  std::atomic<std::size_t> special{0}, non_finite{0};
  FloatCensus total() const { return {special.load(), non_finite.load()}; }
};

template <class Body>
void parallel_points(std::size_t count, Body body) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, kConvertGrain),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i < range.end(); ++i) body(i);
                    });
}

// The shader reads a curve's points as straight-line code, so it takes a bounded number.
void check_curves(const DeformFrame& frame) {
  for (const WeightSettings* ramp : {&frame.weights.rotation, &frame.weights.stretch, &frame.weights.translation}) {
    if (ramp->falloff == Falloff::Curve && ramp->curve.size() > kMaxCurvePoints) {
      throw UnsupportedError("weights.curve: " + std::to_string(ramp->curve.size()) +
                             " points; the Vulkan backend takes at most " + std::to_string(kMaxCurvePoints) +
                             " (use --backend cpu)");
    }
  }
}

// What a buffer holds for the shader: read only (rest, mask), written only (deformed), or
// read and written in place (vectors, normals).
enum class Role { Input, Output, InOut };

// PROBEDEFORM_GPU_FORCE_STAGING=1: buffers in device-local memory and copies through
// host-memory staging, as on a discrete GPU, even where the device's memory is the host's
// (docs/gpu.md): for tests and measurements on lavapipe.
bool staging_forced_by_environment() {
  const char* value = std::getenv("PROBEDEFORM_GPU_FORCE_STAGING");
  return value != nullptr && std::string(value) == "1";
}

// Where the records and curves are read: the tuning's choice, else
// PROBEDEFORM_GPU_PROBE_RECORDS=uniform or =storage (gpu/frame_read.hpp), else the device's.
Result<FrameRead> frame_read_for(const detail::GpuTuning& tuning) {
  const char* value = std::getenv("PROBEDEFORM_GPU_PROBE_RECORDS");
  if (tuning.frame_read != FrameRead::Auto || value == nullptr) return tuning.frame_read;
  if (const std::optional<FrameRead> read = parse_frame_read(value)) return *read;
  return Result<FrameRead>::failure(std::string("PROBEDEFORM_GPU_PROBE_RECORDS=") + value +
                                    ": expected uniform, storage or auto");
}

}  // namespace

// A buffer the shader binds, and where the host cannot map it (device-local memory of a
// discrete GPU, or staging forced) the host-memory buffer that vkCmdCopyBuffer fills it from
// and empties it into. The host reads and writes host() only.
struct RoleBuffer {
  MappedBuffer device;
  MappedBuffer staging;  // empty where `device` is mapped

  bool staged() const { return !device.mapped(); }
  std::span<float> host() const { return staged() ? staging.floats() : device.floats(); }
};

// The input a slot's rest and mask buffers hold, from the call that uploaded them; a later
// call of the same arrays, chunk and origin takes them as they are where the caller kept
// its input (GpuDeformer::keep_input).
struct KeptInput {
  const double* rest = nullptr;
  const double* mask = nullptr;
  std::size_t rest_size = 0, mask_size = 0, first = 0, count = 0;
  std::array<double, 3> origin{};
  bool valid = false;

  bool operator==(const KeptInput&) const = default;
};

// One chunk's buffers and the commands that blend it.
struct Slot {
  RoleBuffer rest, deformed, mask, vectors, normals;
  MappedBuffer frame;                // the probe records (and grid), written by the host every chunk
  bool descriptors_written = false;  // for these buffers
  KeptInput kept;
  // `frame` as texels (kBindingRecordTexels, kBindingGridTexels), remade with it
  // (Impl::set_frame_buffer).
  VkBufferView record_view = VK_NULL_HANDLE, grid_view = VK_NULL_HANDLE;
  VkDescriptorSet set = VK_NULL_HANDLE;
  VkCommandBuffer commands = VK_NULL_HANDLE;
  // Where the copies back go apart (Impl::split_copy_out_): their command buffer, and the
  // semaphore the dispatch signals and they wait on.
  VkCommandBuffer copy_commands = VK_NULL_HANDLE;
  VkSemaphore dispatched = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;
  bool in_flight = false;
  Chunk chunk;
  // The grid whose cell starts and lists `frame` holds from float `grid_at` on (held, so
  // that no later grid can take its address): a kept grid (weights/kept_probe_grid.hpp)
  // then needs only its header written for the next chunk.
  std::shared_ptr<const ProbeGrid> written_grid;
  std::size_t grid_at = 0;
};

namespace {

// The slot of a call's first chunk (chunk i goes to slot start + i, modulo kSlots), from what
// the slots hold and `firsts`, the input of each of the call's first kSlots chunks (fewer
// where the call has fewer). Where the caller keeps its input: the start at which the most
// of them find their rest positions and mask where an earlier call left them; then the one
// that overwrites the fewest slots holding another kept input, so that a sequence that
// alternates two inputs of a chunk or two (a file's points and its shared normals' hosts,
// pipeline/file_deformer.cpp) finds both on the device; then the lowest (0 where no slot
// holds a kept input, as with no input kept at all).
std::size_t first_slot(const std::array<Slot, kSlots>& slots, std::span<const KeptInput> firsts, bool keep) {
  std::size_t best = 0, best_found = 0, best_overwritten = kSlots + 1;
  for (std::size_t start = 0; start < kSlots; ++start) {
    std::size_t found = 0, overwritten = 0;
    for (std::size_t i = 0; i < firsts.size(); ++i) {
      const KeptInput& held = slots[(start + i) % kSlots].kept;
      if (keep && firsts[i].valid && held == firsts[i]) {
        ++found;
      } else if (held.valid) {
        ++overwritten;
      }
    }
    if (found > best_found || (found == best_found && overwritten < best_overwritten)) {
      best = start;
      best_found = found;
      best_overwritten = overwritten;
    }
  }
  return best;
}

}  // namespace

class GpuDeformer::Impl {
 public:
  Impl(VulkanInstance instance, const DeviceCandidate& candidate, const GpuOptions& options,
       const detail::GpuTuning& tuning);
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl();

  // Leaves the points float_special names alone (their position the rest position, their
  // vectors and normals as they were), and counts them and the non-finite results.
  FloatCensus deform_points(const DeformFrame& frame, const PointBuffers& points);
  void prepare_pipeline(const DeformFrame& frame, bool has_mask, std::size_t vectors, std::size_t normals);

  const std::string& name() const { return device_.name(); }
  std::size_t chunk_points() const { return chunk_points_; }
  std::size_t validation_messages() const { return instance_.validation_messages(); }
  bool staged() const { return staged_; }
  std::size_t host_fallbacks() const { return memory_events_.fallbacks; }
  bool keep_input = false;
  void forget_input(std::span<const double> rest, std::span<const double> mask) {
    for (Slot& slot : slots_) {
      if (slot.kept.rest == rest.data() || (!mask.empty() && slot.kept.mask == mask.data())) slot.kept = {};
    }
  }
  GpuTimings timings;
  GpuStartup startup() const;
  double instance_seconds = 0.0;  // GpuStartup::instance
  double device_seconds = 0.0;    // GpuStartup::device

 private:
  std::size_t chunk_for(const PointBuffers& points) const;
  void prepare(Slot& slot, const DeformFrame& frame, const ProbeGrid* grid, const PointBuffers& points);
  bool grow(RoleBuffer& buffer, std::size_t floats, Role role);
  void note_fallbacks();
  void set_frame_buffer(Slot& slot, std::size_t floats);
  void destroy_frame_views(Slot& slot);
  bool texel_records_fit(std::size_t frame_floats) const;
  bool uniform_frame_fits(std::size_t frame_floats) const;
  SpecialisationKey pipeline_key(const DeformFrame& frame, const ProbeGrid* grid, bool has_mask, std::size_t vectors,
                                 std::size_t normals) const;
  std::size_t frame_floats(const DeformFrame& frame, const ProbeGrid* grid) const;
  void upload_points(Slot& slot, const PointBuffers& points, bool rest_and_mask);
  void set_probes(Slot& slot, const DeformFrame& frame, const std::shared_ptr<const ProbeGrid>& grid);
  void dispatch(std::size_t index, VkPipeline pipeline, const DeformFrame& frame, const PointBuffers& points,
                bool rest_and_mask);
  void finish(std::size_t index, const PointBuffers& points, SharedCensus& census);
  void download_points(Slot& slot, const PointBuffers& points, SharedCensus& census);
  PointBuffers stage(const PointBuffers& points);
  void unstage(const PointBuffers& visited, const PointBuffers& points);
  void abandon_in_flight();
  void make_semaphore(Slot& slot);

  VulkanInstance instance_;  // first: destroyed last
  ComputeDevice device_;
  DeformPipelines pipelines_;
  VkDescriptorPool descriptor_pool_ = VK_NULL_HANDLE;
  VkCommandPool command_pool_ = VK_NULL_HANDLE;
  // The staged path's copies back to the host in a command buffer of their own, submitted to
  // copy_queue_ after the dispatch's semaphore, with the slot's fence: on the transfer queue
  // where the device has one, so that they overlap the next chunk's dispatch; else, with
  // GpuTuning::split_copy_out, on the compute queue itself (the same structure, on lavapipe).
  bool split_copy_out_ = false;
  VkQueue copy_queue_ = VK_NULL_HANDLE;
  VkCommandPool copy_pool_ = VK_NULL_HANDLE;
  VkQueryPool timestamps_ = VK_NULL_HANDLE;  // two per slot, where the queue has timestamps
  std::array<Slot, kSlots> slots_;
  std::size_t chunk_points_;
  std::uint32_t workgroup_size_;
  detail::GpuTuning tuning_;
  // Device-local buffers and staging copies (a discrete GPU, or forced), or mapped buffers
  // the shader reads and writes in place (the device's memory is the host's).
  bool staged_ = false;
  // Where a frame that fits the uniform block (uniform_frame_bytes_) is read.
  FrameRead frame_read_ = FrameRead::Auto;
  std::uint32_t uniform_frame_bytes_ = kMinUniformFrameBytes;
  MemoryEvents memory_events_;
  bool fallback_said_ = false;
  std::ostream* log_;
  // The call's device time, from its first chunk's first timestamp to its last's last.
  std::optional<std::uint64_t> call_first_tick_;
  std::uint64_t call_last_offset_ = 0;
  PointGridOrder grid_order_buffers_;                  // filled again every call: no fresh memory a frame
  std::vector<HugePageVector<double>> staged_arrays_;  // stage()'s, kept likewise
  KeptProbeGrid kept_grid_;                            // the last call's grid, while the spheres stay
};

GpuDeformer::Impl::Impl(VulkanInstance instance, const DeviceCandidate& candidate, const GpuOptions& options,
                        const detail::GpuTuning& tuning)
    : instance_(std::move(instance)),
      device_(candidate),
      pipelines_(device_, options.cache_folder ? options.cache_folder : pipeline_cache_folder()),
      tuning_(tuning),
      log_(options.log != nullptr ? options.log : &std::cerr) {
  staged_ = !device_.unified_memory() || tuning.force_staging || staging_forced_by_environment();
  frame_read_ = tuning.frame_read;
  uniform_frame_bytes_ = uniform_frame_bytes(device_.limits());
  memory_events_.fail_device_local = tuning.fail_device_local;
  const std::size_t chunk_points = options.chunk_points;
  const VkPhysicalDeviceLimits& limits = device_.limits();
  // A chunk's positions fit one binding, and its workgroups one dispatch of rows of
  // maxComputeWorkGroupCount[0] groups (the shader numbers its points across the rows).
  const std::size_t by_range = limits.maxStorageBufferRange / (3 * sizeof(float));
  workgroup_size_ =
      std::min({kPreferredWorkgroupSize, limits.maxComputeWorkGroupSize[0], limits.maxComputeWorkGroupInvocations});
  const std::size_t by_groups =
      std::size_t{limits.maxComputeWorkGroupCount[0]} * limits.maxComputeWorkGroupCount[1] * workgroup_size_;
  const std::size_t by_memory = device_.device_local_bytes() / 4 / (kSlots * kChunkBytesPerPoint);
  const std::size_t by_device =
      device_.unified_memory() ? kMinChunkPoints : std::clamp(by_memory, kMinChunkPoints, kMaxChunkPoints);
  chunk_points_ = std::min({chunk_points == 0 ? by_device : chunk_points, by_range, by_groups,
                            std::size_t{std::numeric_limits<std::uint32_t>::max()}});
  const VkDevice device = device_.handle();

  std::array<VkDescriptorPoolSize, 3> sizes = {{{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 0},
                                                {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 0},
                                                {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 0}}};
  for (uint b = 0; b < kBindingCount; ++b) {
    for (VkDescriptorPoolSize& size : sizes) {
      if (size.type == descriptor_type(b)) size.descriptorCount += static_cast<uint>(kSlots);
    }
  }
  VkDescriptorPoolCreateInfo pool{};
  pool.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  pool.maxSets = kSlots;
  pool.poolSizeCount = static_cast<uint>(sizes.size());
  pool.pPoolSizes = sizes.data();
  check(vkCreateDescriptorPool(device, &pool, nullptr, &descriptor_pool_), "vkCreateDescriptorPool");

  VkCommandPoolCreateInfo commands{};
  commands.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  commands.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  commands.queueFamilyIndex = device_.queue_family();
  check(vkCreateCommandPool(device, &commands, nullptr, &command_pool_), "vkCreateCommandPool");
  split_copy_out_ = staged_ && (device_.transfer_family() || tuning.split_copy_out);
  if (split_copy_out_) {
    copy_queue_ = device_.transfer_family() ? device_.transfer_queue() : device_.queue();
    commands.queueFamilyIndex = device_.transfer_family().value_or(device_.queue_family());
    check(vkCreateCommandPool(device, &commands, nullptr, &copy_pool_), "vkCreateCommandPool");
  }

  if (device_.timestamp_bits() > 0) {
    VkQueryPoolCreateInfo queries{};
    queries.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
    queries.queryType = VK_QUERY_TYPE_TIMESTAMP;
    queries.queryCount = 2 * kSlots;
    check(vkCreateQueryPool(device, &queries, nullptr, &timestamps_), "vkCreateQueryPool");
  }

  for (Slot& slot : slots_) {
    // The point buffers grow to the chunks deformed (prepare).
    set_frame_buffer(slot, kProbeFloats);

    const VkDescriptorSetLayout layout = pipelines_.set_layout();
    VkDescriptorSetAllocateInfo set{};
    set.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    set.descriptorPool = descriptor_pool_;
    set.descriptorSetCount = 1;
    set.pSetLayouts = &layout;
    check(vkAllocateDescriptorSets(device, &set, &slot.set), "vkAllocateDescriptorSets");

    VkCommandBufferAllocateInfo buffer{};
    buffer.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
    buffer.commandPool = command_pool_;
    buffer.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    buffer.commandBufferCount = 1;
    check(vkAllocateCommandBuffers(device, &buffer, &slot.commands), "vkAllocateCommandBuffers");
    if (split_copy_out_) {
      buffer.commandPool = copy_pool_;
      check(vkAllocateCommandBuffers(device, &buffer, &slot.copy_commands), "vkAllocateCommandBuffers");
      make_semaphore(slot);
    }

    VkFenceCreateInfo fence{};
    fence.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
    check(vkCreateFence(device, &fence, nullptr, &slot.fence), "vkCreateFence");
  }
}

GpuDeformer::Impl::~Impl() {
  const VkDevice device = device_.handle();
  vkDeviceWaitIdle(device);
  for (Slot& slot : slots_) {
    if (slot.fence != VK_NULL_HANDLE) vkDestroyFence(device, slot.fence, nullptr);
    if (slot.dispatched != VK_NULL_HANDLE) vkDestroySemaphore(device, slot.dispatched, nullptr);
    destroy_frame_views(slot);
  }
  if (timestamps_ != VK_NULL_HANDLE) vkDestroyQueryPool(device, timestamps_, nullptr);
  if (command_pool_ != VK_NULL_HANDLE) vkDestroyCommandPool(device, command_pool_, nullptr);
  if (copy_pool_ != VK_NULL_HANDLE) vkDestroyCommandPool(device, copy_pool_, nullptr);
  if (descriptor_pool_ != VK_NULL_HANDLE) vkDestroyDescriptorPool(device, descriptor_pool_, nullptr);
  for (Slot& slot : slots_) slot = Slot{};  // buffers before the device
}

// Makes `buffer` hold at least `floats` floats for the shader, in the memory of `role`:
// where the device's memory is the host's, one mapped buffer (read-only inputs preferring
// device-local memory, outputs host-cached memory); else one in device-local memory and a
// staging buffer in host memory (host-cached for what comes back). True where the buffer the
// shader binds changed.
bool GpuDeformer::Impl::grow(RoleBuffer& buffer, std::size_t floats, Role role) {
  bool changed = false;
  if (buffer.device.size() < floats) {
    const HostAccess access = staged_               ? HostAccess::None
                              : role == Role::Input ? HostAccess::Write
                                                    : HostAccess::ReadWrite;
    buffer.device = MappedBuffer();  // first: the old and the new need not fit side by side
    changed = true;
    buffer.device = MappedBuffer(device_, floats, access, 0, &memory_events_);
  }
  if (!buffer.staged()) {
    buffer.staging = MappedBuffer();
  } else if (buffer.staging.size() < floats) {
    buffer.staging = MappedBuffer();
    buffer.staging = MappedBuffer(device_, floats, role == Role::Input ? HostAccess::Stage : HostAccess::ReadWrite, 0,
                                  &memory_events_);
  }
  note_fallbacks();
  return changed;
}

// The first buffer that had to go to host memory is said once, on the deformer's log.
void GpuDeformer::Impl::note_fallbacks() {
  if (memory_events_.fallbacks == 0 || fallback_said_) return;
  fallback_said_ = true;
  *log_ << "probedeform: warning: " << device_.name()
        << ": device memory ran short (VK_ERROR_OUT_OF_DEVICE_MEMORY); buffers go to host memory, which the device "
           "reads across the bus (slower)\n";
}

// The chunk size for these buffers: every attribute array of a chunk fits one binding.
std::size_t GpuDeformer::Impl::chunk_for(const PointBuffers& points) const {
  const std::size_t arrays = std::max({std::size_t{1}, points.vectors.size(), points.normals.size()});
  const std::size_t by_range = device_.limits().maxStorageBufferRange / (3 * sizeof(float) * arrays);
  return std::max<std::size_t>(1, std::min(chunk_points_, by_range));
}

void GpuDeformer::Impl::prepare_pipeline(const DeformFrame& frame, bool has_mask, std::size_t vectors,
                                         std::size_t normals) {
  check_curves(frame);
  // The grid itself too, as deform_points builds it: whether its frame buffer fits the texel
  // views picks the pipeline (a few ms against the compile's 40-210).
  const std::shared_ptr<const ProbeGrid> grid = tuning_.probe_grid ? make_probe_grid(frame, kept_grid_) : nullptr;
  (void)pipelines_.pipeline(pipeline_key(frame, grid.get(), has_mask, vectors, normals));
}

FloatCensus GpuDeformer::Impl::deform_points(const DeformFrame& frame, const PointBuffers& points) {
  const Clock::time_point start = Clock::now();
  SharedCensus census;
  const Vec3 origin = float_origin(frame);
  const std::size_t n = points.rest.size() / 3;
  assert(points.deformed.size() == 3 * n);
  assert(points.mask.empty() || points.mask.size() == n);
  const std::size_t chunk = chunk_for(points);
  call_first_tick_.reset();
  call_last_offset_ = 0;
  try {
    check_curves(frame);
    // The probe grid, once for every chunk of this call (each gets it relative to its origin).
    const Clock::time_point grid_start = Clock::now();
    const std::shared_ptr<const ProbeGrid> grid =
        n == 0 || !tuning_.probe_grid ? nullptr : make_probe_grid(frame, kept_grid_);
    // The points in the grid's order, so that a subgroup's lanes share a cell and its list:
    // on lavapipe (`bench --backend vulkan --points 1000000 --probes 10000 --weights cutoff`,
    // back to back on a shared machine) dispatch 1.7-4.1M -> 4.0-8.7M points/s, 2.2-2.4x,
    // the whole call 2.1x, for 7-9 ms of sorting on the host.
    const bool sorted = grid && tuning_.grid_order && n <= std::numeric_limits<std::uint32_t>::max();
    if (sorted) point_grid_order(*grid, points.rest, false, grid_order_buffers_);
    timings.weights += seconds_since(grid_start);
    // In grid order, the chunks read and write the points' arrays staged in the sort's
    // partition (deform/grid_staging.hpp), in place, rather than all over the caller's.
    const PointBuffers visited = sorted ? stage(points) : PointBuffers{};
    const PointBuffers& arrays = sorted ? visited : points;
    const std::uint32_t* order = sorted ? grid_order_buffers_.partition_position.data() : nullptr;
    const SpecialisationKey key =
        pipeline_key(frame, grid.get(), !points.mask.empty(), points.vectors.size(), points.normals.size());
    const VkPipeline pipeline = n == 0 ? VK_NULL_HANDLE : pipelines_.pipeline(key);
    const ProbeGrid* grid_or_null = grid.get();
    // The rest positions and mask of the chunk from `first`: what a slot holds from an
    // earlier call, where the caller keeps its input and the chunk is the same part of the
    // same arrays at the same origin.
    const auto input_of = [&](std::size_t first) {
      if (order != nullptr) return KeptInput{};
      return KeptInput{arrays.rest.data(),
                       arrays.mask.data(),
                       arrays.rest.size(),
                       arrays.mask.size(),
                       first,
                       std::min(chunk, n - first),
                       {origin.x(), origin.y(), origin.z()},
                       true};
    };
    std::array<KeptInput, kSlots> firsts{};
    std::size_t first_chunks = 0;
    for (; first_chunks < kSlots && first_chunks * chunk < n; ++first_chunks) {
      firsts[first_chunks] = input_of(first_chunks * chunk);
    }
    const std::size_t first_at = first_slot(slots_, std::span(firsts).first(first_chunks), keep_input);
    std::size_t index = 0;
    for (std::size_t first = 0; first < n; first += chunk, ++index) {
      const std::size_t at = (first_at + index) % kSlots;
      Slot& slot = slots_[at];
      if (slot.in_flight) finish(at, arrays, census);
      slot.chunk = {first, std::min(chunk, n - first), origin, order};
      prepare(slot, frame, grid_or_null, arrays);
      const KeptInput input = input_of(first);
      const bool rest_and_mask = !(keep_input && input.valid && slot.kept == input);
      slot.kept = keep_input ? input : KeptInput{};
      upload_points(slot, arrays, rest_and_mask);
      set_probes(slot, frame, grid);
      dispatch(at, pipeline, frame, arrays, rest_and_mask);
      if (rest_and_mask) {
        ++timings.rest_uploads;
      } else {
        ++timings.rest_kept;
      }
      ++timings.chunks;
      if (grid) ++timings.grid_chunks;
      if (key[kSpecTexelRecords] != 0) ++timings.texel_chunks;
      if (key[kSpecUniformFrame] != 0) ++timings.uniform_chunks;
    }
    // The chunks still in flight, oldest first.
    for (std::size_t k = 0; k < kSlots; ++k) {
      const std::size_t oldest = (first_at + index + k) % kSlots;
      if (slots_[oldest].in_flight) finish(oldest, arrays, census);
    }
    if (sorted) unstage(visited, points);
    timings.dispatch += static_cast<double>(call_last_offset_) * device_.limits().timestampPeriod * 1e-9;
  } catch (...) {
    abandon_in_flight();
    for (Slot& slot : slots_) slot.kept = {};  // what an abandoned chunk's upload left is unknown
    throw;
  }
  timings.points += n;
  timings.wall += seconds_since(start);
  return census.total();
}

// The arrays of `points` copied into the grid order's partition (its deformed positions
// written over the staged rest: download_points reads each value before it writes it).
PointBuffers GpuDeformer::Impl::stage(const PointBuffers& points) {
  const Clock::time_point start = Clock::now();
  const PointGridOrder& order = grid_order_buffers_;
  std::vector<HugePageVector<double>>& staged = staged_arrays_;
  staged.resize(std::max(staged.size(), 2 + points.vectors.size() + points.normals.size()));
  PointBuffers visited;
  const std::span<double> rest = stage_points(order, points.rest, 3, staged[0]);
  visited.rest = rest;
  visited.deformed = rest;
  std::size_t a = 1;
  if (!points.mask.empty()) visited.mask = stage_points(order, points.mask, 1, staged[a++]);
  for (const std::span<double> v : points.vectors) visited.vectors.push_back(stage_points(order, v, 3, staged[a++]));
  for (const std::span<double> v : points.normals) visited.normals.push_back(stage_points(order, v, 3, staged[a++]));
  timings.upload += seconds_since(start);
  return visited;
}

// The staged results back into the caller's arrays, in memory order.
void GpuDeformer::Impl::unstage(const PointBuffers& visited, const PointBuffers& points) {
  const Clock::time_point start = Clock::now();
  const PointGridOrder& order = grid_order_buffers_;
  unstage_points(order, visited.deformed, 3, points.deformed);
  for (std::size_t a = 0; a < points.vectors.size(); ++a) {
    unstage_points(order, visited.vectors[a], 3, points.vectors[a]);
  }
  for (std::size_t a = 0; a < points.normals.size(); ++a) {
    unstage_points(order, visited.normals[a], 3, points.normals[a]);
  }
  timings.download += seconds_since(start);
}

// Buffers large enough for the slot's chunk of these attributes, bound to the slot's
// descriptor set: written again only where a buffer changed.
void GpuDeformer::Impl::prepare(Slot& slot, const DeformFrame& frame, const ProbeGrid* grid,
                                const PointBuffers& points) {
  const std::size_t count = slot.chunk.count;
  bool changed = !slot.descriptors_written;
  slot.descriptors_written = false;  // until written below
  // Bitwise or: every buffer grows, whichever changed.
  if (grow(slot.rest, 3 * count, Role::Input) | grow(slot.mask, points.mask.empty() ? 1 : count, Role::Input)) {
    slot.kept = {};
    changed = true;
  }
  changed = grow(slot.deformed, 3 * count, Role::Output) || changed;
  // At least one float each, as the mask: a binding the pipeline declares takes a buffer
  // even where no attribute uses it (a null one is valid only with nullDescriptor).
  changed = grow(slot.vectors, std::max<std::size_t>(1, 3 * count * points.vectors.size()), Role::InOut) || changed;
  changed = grow(slot.normals, std::max<std::size_t>(1, 3 * count * points.normals.size()), Role::InOut) || changed;
  const std::size_t floats = frame_floats(frame, grid);
  if (slot.frame.size() < floats || slot.record_view == VK_NULL_HANDLE || slot.grid_view == VK_NULL_HANDLE) {
    set_frame_buffer(slot, std::max(floats, slot.frame.size()));
    changed = true;
  }
  if (!changed) {
    slot.descriptors_written = true;
    return;
  }

  // The frame buffer's uniform binding: its first uniform_frame_bytes_, the block the
  // shader declares (set_frame_buffer makes the buffer no shorter).
  const VkBuffer none = VK_NULL_HANDLE;
  const std::array<VkBuffer, kBindingCount> buffers = {slot.rest.device.handle(),
                                                       slot.deformed.device.handle(),
                                                       slot.mask.device.handle(),
                                                       slot.vectors.device.handle(),
                                                       slot.normals.device.handle(),
                                                       slot.frame.handle(),
                                                       none,
                                                       none,
                                                       slot.frame.handle()};
  std::array<VkDescriptorBufferInfo, kBindingCount> infos{};
  std::array<VkWriteDescriptorSet, kBindingCount> writes{};
  for (uint b = 0; b < kBindingCount; ++b) {
    writes[b].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    writes[b].dstSet = slot.set;
    writes[b].dstBinding = b;
    writes[b].descriptorCount = 1;
    writes[b].descriptorType = descriptor_type(b);
    if (writes[b].descriptorType == VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER) {
      writes[b].pTexelBufferView = b == kBindingRecordTexels ? &slot.record_view : &slot.grid_view;
    } else {
      infos[b] = {buffers[b], 0, b == kBindingFrameUniform ? VkDeviceSize{uniform_frame_bytes_} : VK_WHOLE_SIZE};
      writes[b].pBufferInfo = &infos[b];
    }
  }
  vkUpdateDescriptorSets(device_.handle(), kBindingCount, writes.data(), 0, nullptr);
  slot.descriptors_written = true;
  ++timings.descriptor_writes;
}

// A frame buffer of `floats` floats for the slot, and its two texel views (the shader's
// bindings 6 and 7, deform_layout.h): from offset 0, as many whole texels as the buffer
// holds up to maxTexelBufferElements (the pipeline reads them only where the frame fits,
// texel_records_fit). Called when no command of the slot is in flight; should it throw, the
// slot is left without views, which prepare() remakes.
void GpuDeformer::Impl::set_frame_buffer(Slot& slot, std::size_t floats) {
  MappedBuffer buffer(device_, std::max<std::size_t>(floats, uniform_frame_bytes_ / sizeof(float)), HostAccess::Write,
                      VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, &memory_events_);
  note_fallbacks();
  destroy_frame_views(slot);  // before their buffer
  slot.frame = std::move(buffer);
  slot.written_grid.reset();
  const std::size_t max_texels = device_.limits().maxTexelBufferElements;
  const auto make_view = [&](VkFormat format, std::size_t floats_per_texel) {
    VkBufferViewCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO;
    info.buffer = slot.frame.handle();
    info.format = format;
    info.offset = 0;
    // At least kProbeFloats floats (the constructor's), so never an empty view.
    const std::size_t texels = std::min(slot.frame.size() / floats_per_texel, max_texels);
    info.range = texels * floats_per_texel * sizeof(float);
    VkBufferView view = VK_NULL_HANDLE;
    check(vkCreateBufferView(device_.handle(), &info, nullptr, &view), "vkCreateBufferView");
    return view;
  };
  slot.record_view = make_view(VK_FORMAT_R32G32B32A32_SFLOAT, 4);
  slot.grid_view = make_view(VK_FORMAT_R32_UINT, 1);
}

void GpuDeformer::Impl::destroy_frame_views(Slot& slot) {
  const VkDevice device = device_.handle();
  if (slot.record_view != VK_NULL_HANDLE) vkDestroyBufferView(device, slot.record_view, nullptr);
  if (slot.grid_view != VK_NULL_HANDLE) vkDestroyBufferView(device, slot.grid_view, nullptr);
  slot.record_view = slot.grid_view = VK_NULL_HANDLE;
}

// Floats of the frame buffer of `frame` with `grid` (or none).
std::size_t GpuDeformer::Impl::frame_floats(const DeformFrame& frame, const ProbeGrid* grid) const {
  return frame_buffer_floats(frame) + (grid != nullptr ? probe_grid_floats(*grid) : 0);
}

// The pipeline of `frame` with `grid` (or none): the grid's loop (or, without
// tuning_.straight_line, any loop) reads through the texel views where the frame buffer fits them.
SpecialisationKey GpuDeformer::Impl::pipeline_key(const DeformFrame& frame, const ProbeGrid* grid, bool has_mask,
                                                  std::size_t vectors, std::size_t normals) const {
  // Which loops read texels is specialisation_key's rule; here only whether the views may.
  PassChoice passes;
  passes.probe_grid = grid != nullptr;
  passes.texel_records = tuning_.texel_records && texel_records_fit(frame_floats(frame, grid));
  passes.straight_line = tuning_.straight_line;
  const bool fits = uniform_frame_fits(frame_floats(frame, grid));
  const VkPhysicalDeviceType type = device_.properties().deviceType;
  passes.uniform_straight_line = fits && reads_uniform_frame(frame_read_, type, true);
  passes.uniform_loop = fits && reads_uniform_frame(frame_read_, type, false);
  passes.uniform_frame_vec4s = uniform_frame_bytes_ / 16;
  PointLayout layout;
  layout.has_mask = has_mask;
  layout.vectors = static_cast<std::uint32_t>(vectors);
  layout.normals = static_cast<std::uint32_t>(normals);
  return specialisation_key(frame, layout, workgroup_size_, passes);
}

// Whether the views reach every float of a frame buffer of `frame_floats` floats: its R32UI
// view has a texel per float (maxTexelBufferElements is at least 65536, 128M on lavapipe).
bool GpuDeformer::Impl::texel_records_fit(std::size_t frame_floats) const {
  return frame_floats <= device_.limits().maxTexelBufferElements;
}

// Whether a frame buffer of `frame_floats` floats lies within the uniform block.
bool GpuDeformer::Impl::uniform_frame_fits(std::size_t frame_floats) const {
  return frame_floats * sizeof(float) <= uniform_frame_bytes_;
}

// Positions relative to the chunk's origin, then rounded to float: the rounding error is
// relative to the chunk's extent, not to its distance from the world origin. Into the
// buffers' host side (mapped device memory, or the staging that dispatch copies from); the
// rest positions and mask only where `rest_and_mask` (else the device holds them already).
void GpuDeformer::Impl::upload_points(Slot& slot, const PointBuffers& points, bool rest_and_mask) {
  if (!rest_and_mask && points.vectors.empty() && points.normals.empty()) return;
  const Clock::time_point start = Clock::now();
  const Chunk& chunk = slot.chunk;
  const std::span<float> rest = slot.rest.host();
  const std::span<float> mask = slot.mask.host();
  const std::span<float> vectors = slot.vectors.host();
  const std::span<float> normals = slot.normals.host();
  parallel_points(chunk.count, [&](std::size_t i) {
    const std::size_t p = chunk.point(i);
    if (rest_and_mask) {
      const double* x = points.rest.data() + 3 * p;
      const double* m = points.mask.empty() ? nullptr : points.mask.data() + p;
      // A point left alone goes up as the origin, with mask 0: finite work in its own lane,
      // whose results download_points does not take.
      const bool special = float_special(x, m);
      for (int k = 0; k < 3; ++k) {
        rest[3 * i + k] = special ? 0.0f : static_cast<float>(x[k] - chunk.origin(k));
      }
      if (m != nullptr) mask[i] = special ? 0.0f : static_cast<float>(*m);
    }
    for (std::size_t a = 0; a < points.vectors.size(); ++a) {
      for (int k = 0; k < 3; ++k)
        vectors[3 * (a * chunk.count + i) + k] = static_cast<float>(points.vectors[a][3 * p + k]);
    }
    for (std::size_t a = 0; a < points.normals.size(); ++a) {
      for (int k = 0; k < 3; ++k)
        normals[3 * (a * chunk.count + i) + k] = static_cast<float>(points.normals[a][3 * p + k]);
    }
  });
  timings.upload += seconds_since(start);
}

// The records, then the grid (if any) after the curves, both relative to the chunk's origin;
// of a grid the slot's buffer holds already, only the header.
void GpuDeformer::Impl::set_probes(Slot& slot, const DeformFrame& frame, const std::shared_ptr<const ProbeGrid>& grid) {
  const Clock::time_point start = Clock::now();
  const std::span<float> out = slot.frame.floats();
  const std::size_t at = frame_buffer_floats(frame);
  write_frame_buffer(frame, slot.chunk.origin, out);
  if (at > slot.grid_at) slot.written_grid.reset();  // these records reach into its lists
  if (grid != nullptr) {
    if (slot.written_grid == grid && slot.grid_at == at) {
      write_probe_grid_header(*grid, slot.chunk.origin, out.subspan(at));
    } else {
      write_probe_grid(*grid, slot.chunk.origin, out.subspan(at));
      slot.written_grid = grid;
      slot.grid_at = at;
    }
  }
  timings.weights += seconds_since(start);
}

// Records and submits the slot's chunk: the copies from staging (the rest positions and
// mask only where `rest_and_mask`), the dispatch between two timestamps, the copies back to
// staging, then a barrier that makes it all visible to the host after the fence. Where the
// copies back go apart (split_copy_out_), they are a second submit, to copy_queue_, that
// waits for the first's semaphore and signals the fence.
void GpuDeformer::Impl::dispatch(std::size_t index, VkPipeline pipeline, const DeformFrame& frame,
                                 const PointBuffers& points, bool rest_and_mask) {
  Slot& slot = slots_[index];
  const std::size_t count = slot.chunk.count;
  const std::size_t vector_floats = 3 * count * points.vectors.size();
  const std::size_t normal_floats = 3 * count * points.normals.size();
  const auto query = static_cast<std::uint32_t>(2 * index);
  const DeformPush push =
      make_push(frame, slot.chunk.origin, static_cast<std::uint32_t>(count),
                static_cast<std::uint32_t>(points.vectors.size()), static_cast<std::uint32_t>(points.normals.size()));
  const VkCommandBuffer commands = slot.commands;
  const auto begin = [](VkCommandBuffer buffer) {
    check(vkResetCommandBuffer(buffer, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo info{};
    info.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    info.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    check(vkBeginCommandBuffer(buffer, &info), "vkBeginCommandBuffer");
  };
  begin(commands);
  if (timestamps_ != VK_NULL_HANDLE) vkCmdResetQueryPool(commands, timestamps_, query, 2);
  const auto barrier = [&](VkPipelineStageFlags from, VkAccessFlags written, VkPipelineStageFlags to,
                           VkAccessFlags accessed) { memory_barrier(commands, from, written, to, accessed); };
  // Where the host cannot reach the buffer the shader binds: a copy between it and staging.
  const auto copy_in = [](VkCommandBuffer into, const RoleBuffer& buffer, std::size_t floats, bool up) {
    if (!buffer.staged() || floats == 0) return false;
    const VkDeviceSize bytes = floats * sizeof(float);
    if (up) {
      copy_buffer(into, buffer.staging.handle(), buffer.device.handle(), bytes);
    } else {
      copy_buffer(into, buffer.device.handle(), buffer.staging.handle(), bytes);
    }
    return true;
  };
  const auto copy = [&](const RoleBuffer& buffer, std::size_t floats, bool up) {
    return copy_in(commands, buffer, floats, up);
  };
  bool copied_in = false;
  if (rest_and_mask) {
    copied_in = copy(slot.rest, 3 * count, true) || copied_in;
    copied_in = copy(slot.mask, points.mask.empty() ? 0 : count, true) || copied_in;
  }
  copied_in = copy(slot.vectors, vector_floats, true) || copied_in;
  copied_in = copy(slot.normals, normal_floats, true) || copied_in;
  if (copied_in) {
    barrier(VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
            VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
  }
  // The shader's time alone: from the end of the copies in to the end of the dispatch.
  if (timestamps_ != VK_NULL_HANDLE) {
    vkCmdWriteTimestamp(commands, copied_in ? VK_PIPELINE_STAGE_TRANSFER_BIT : VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT,
                        timestamps_, query);
  }
  vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline);
  vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_COMPUTE, pipelines_.layout(), 0, 1, &slot.set, 0, nullptr);
  vkCmdPushConstants(commands, pipelines_.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
  // Rows of at most maxComputeWorkGroupCount[0] groups; the shader numbers the points across
  // them (gl_GlobalInvocationID.y rows of gl_NumWorkGroups.x groups).
  const std::size_t groups = (count + workgroup_size_ - 1) / workgroup_size_;
  const std::size_t row = std::min<std::size_t>(groups, device_.limits().maxComputeWorkGroupCount[0]);
  vkCmdDispatch(commands, static_cast<std::uint32_t>(row), static_cast<std::uint32_t>((groups + row - 1) / row), 1);
  if (timestamps_ != VK_NULL_HANDLE) {
    vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, timestamps_, query + 1);
  }
  const bool copies_out = slot.deformed.staged() || (slot.vectors.staged() && vector_floats > 0) ||
                          (slot.normals.staged() && normal_floats > 0);
  const bool split = split_copy_out_ && copies_out;
  // The copies back: in this command buffer after a barrier, or in the slot's copy buffer,
  // whose submit waits for this one's semaphore (which makes the shader's writes visible to
  // the copies; the buffers are shared by both queues' families, ComputeDevice).
  const VkCommandBuffer out = split ? slot.copy_commands : commands;
  if (split) {
    begin(out);
  } else if (copies_out) {
    barrier(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
            VK_ACCESS_TRANSFER_READ_BIT);
  }
  copy_in(out, slot.deformed, 3 * count, false);
  copy_in(out, slot.vectors, vector_floats, false);
  copy_in(out, slot.normals, normal_floats, false);
  // The shader's writes and the copies', visible to the host's reads after the fence: each
  // queue's own (a transfer queue's stages hold no compute shader), the shader's for a buffer
  // that went to host memory.
  barrier(VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
          VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT,
          VK_ACCESS_HOST_READ_BIT);
  check(vkEndCommandBuffer(commands), "vkEndCommandBuffer");
  if (split) {
    memory_barrier(out, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT,
                   VK_ACCESS_HOST_READ_BIT);
    check(vkEndCommandBuffer(out), "vkEndCommandBuffer");
  }

  VkSubmitInfo submit{};
  submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &commands;
  submit.signalSemaphoreCount = split ? 1 : 0;
  submit.pSignalSemaphores = split ? &slot.dispatched : nullptr;
  check(vkQueueSubmit(device_.queue(), 1, &submit, split ? VK_NULL_HANDLE : slot.fence), "vkQueueSubmit");
  ++timings.submits;
  if (split) {
    const VkPipelineStageFlags wait_stage = VK_PIPELINE_STAGE_TRANSFER_BIT;
    VkSubmitInfo copies{};
    copies.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    copies.waitSemaphoreCount = 1;
    copies.pWaitSemaphores = &slot.dispatched;
    copies.pWaitDstStageMask = &wait_stage;
    copies.commandBufferCount = 1;
    copies.pCommandBuffers = &out;
    if (const VkResult result = vkQueueSubmit(copy_queue_, 1, &copies, slot.fence); result != VK_SUCCESS) {
      // The dispatch runs on and signals a semaphore that nothing waits for: wait for it,
      // and make the semaphore anew (a signalled binary semaphore takes no second signal).
      vkQueueWaitIdle(device_.queue());
      vkDestroySemaphore(device_.handle(), slot.dispatched, nullptr);
      slot.dispatched = VK_NULL_HANDLE;
      make_semaphore(slot);
      check(result, "vkQueueSubmit");
    }
    ++timings.submits;
  }
  slot.in_flight = true;
}

void GpuDeformer::Impl::make_semaphore(Slot& slot) {
  VkSemaphoreCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO;
  check(vkCreateSemaphore(device_.handle(), &info, nullptr, &slot.dispatched), "vkCreateSemaphore");
}

// Waits for the slot's chunk, adds its device time and downloads it.
void GpuDeformer::Impl::finish(std::size_t index, const PointBuffers& points, SharedCensus& census) {
  Slot& slot = slots_[index];
  const VkDevice device = device_.handle();
  check(vkWaitForFences(device, 1, &slot.fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
  check(vkResetFences(device, 1, &slot.fence), "vkResetFences");
  slot.in_flight = false;
  if (timestamps_ != VK_NULL_HANDLE) {
    std::array<std::uint64_t, 2> ticks{};
    check(vkGetQueryPoolResults(device, timestamps_, static_cast<std::uint32_t>(2 * index), 2, sizeof(ticks),
                                ticks.data(), sizeof(std::uint64_t), VK_QUERY_RESULT_64_BIT),
          "vkGetQueryPoolResults");
    // The call's device time runs from its first chunk's start (chunks start in the order
    // submitted, and finish in that order here) to the latest end; not a sum of the chunks,
    // which overlap.
    const std::uint32_t bits = device_.timestamp_bits();
    const std::uint64_t mask = bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
    if (!call_first_tick_) call_first_tick_ = ticks[0] & mask;
    const std::uint64_t offset = ((ticks[1] & mask) - *call_first_tick_) & mask;
    call_last_offset_ = std::max(call_last_offset_, offset);
  }
  download_points(slot, points, census);
}

void GpuDeformer::Impl::download_points(Slot& slot, const PointBuffers& points, SharedCensus& census) {
  const Clock::time_point start = Clock::now();
  const Chunk& chunk = slot.chunk;
  // The host side only (mapped host-cached memory, or the staging the copies filled): no
  // read of device-local memory. A rest position is compared as upload_points rounded it,
  // from the caller's doubles, not read back.
  const std::span<const float> deformed = slot.deformed.host();
  const std::span<const float> vectors = slot.vectors.host();
  const std::span<const float> normals = slot.normals.host();
  // A value the shader left as it was keeps its input double, so that points beyond every
  // probe's reach (and a still rig) come out bit for bit, as on the CPU.
  const auto keep_or_take = [](double& value, float uploaded, float result) {
    if (result != uploaded) value = static_cast<double>(result);
  };
  parallel_points(chunk.count, [&](std::size_t i) {
    const std::size_t p = chunk.point(i);
    const double* x = points.rest.data() + 3 * p;
    if (float_special(x, points.mask.empty() ? nullptr : points.mask.data() + p)) {
      std::copy_n(x, 3, points.deformed.data() + 3 * p);  // and its vectors and normals stay
      census.special.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    bool finite = true;
    for (int k = 0; k < 3; ++k) {
      const float moved = deformed[3 * i + k];
      finite = finite && std::isfinite(moved);
      const auto uploaded = static_cast<float>(x[k] - chunk.origin(k));
      points.deformed[3 * p + k] = moved == uploaded ? x[k] : chunk.origin(k) + static_cast<double>(moved);
    }
    if (!finite) census.non_finite.fetch_add(1, std::memory_order_relaxed);
    for (std::size_t a = 0; a < points.vectors.size(); ++a) {
      for (int k = 0; k < 3; ++k) {
        double& value = points.vectors[a][3 * p + k];
        keep_or_take(value, static_cast<float>(value), vectors[3 * (a * chunk.count + i) + k]);
      }
    }
    for (std::size_t a = 0; a < points.normals.size(); ++a) {
      for (int k = 0; k < 3; ++k) {
        double& value = points.normals[a][3 * p + k];
        keep_or_take(value, static_cast<float>(value), normals[3 * (a * chunk.count + i) + k]);
      }
    }
  });
  timings.download += seconds_since(start);
}

// After a failure: wait for what was submitted, and forget it (its output has no caller).
void GpuDeformer::Impl::abandon_in_flight() {
  for (Slot& slot : slots_) {
    if (!slot.in_flight) continue;
    vkWaitForFences(device_.handle(), 1, &slot.fence, VK_TRUE, UINT64_MAX);
    vkResetFences(device_.handle(), 1, &slot.fence);
    slot.in_flight = false;
  }
}

namespace {

// The difference of the two frames' deformed positions, both taken on the device, times fps,
// added to `velocity` but at the points left alone; what the device calls counted.
FloatCensus add_velocity_increments(GpuDeformer::Impl& impl, const DeformFrame& before, const DeformFrame& after,
                                    double fps, std::span<const double> rest, std::span<const double> mask,
                                    std::span<double> velocity) {
  const std::size_t n = rest.size() / 3;
  assert(velocity.size() == 3 * n);
  // Pieces of a few chunks: enough to keep every slot busy, scratch bounded.
  const std::size_t piece = kSlots * impl.chunk_points();
  std::vector<double> x0(3 * std::min(n, piece)), x1(x0.size());
  FloatCensus census;
  for (std::size_t first = 0; first < n; first += piece) {
    const std::size_t count = std::min(piece, n - first);
    const std::span<const double> rest_piece = rest.subspan(3 * first, 3 * count);
    const std::span<const double> mask_piece = mask.empty() ? mask : mask.subspan(first, count);
    const std::span<double> out0(x0.data(), 3 * count), out1(x1.data(), 3 * count);
    const FloatCensus census0 = impl.deform_points(before, {rest_piece, out0, mask_piece, {}, {}});
    const FloatCensus census1 = impl.deform_points(after, {rest_piece, out1, mask_piece, {}, {}});
    census.special += census0.special;
    census.non_finite += census0.non_finite + census1.non_finite;
    for (std::size_t i = 0; i < count; ++i) {
      if (float_special(&rest_piece[3 * i], mask_piece.empty() ? nullptr : &mask_piece[i])) continue;
      for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) velocity[3 * first + k] += (out1[k] - out0[k]) * fps;
    }
  }
  return census;
}

}  // namespace

GpuStartup GpuDeformer::Impl::startup() const {
  GpuStartup startup;
  startup.instance = instance_seconds;
  startup.device = device_seconds;
  startup.cache = pipelines_.cache_status();
  startup.pipeline_cache = startup.cache.load_seconds;
  const PipelineStats& stats = pipelines_.stats();
  startup.pipelines = stats.seconds;
  startup.pipelines_created = stats.created;
  startup.pipeline_cache_hits = stats.cache_hits;
  startup.feedback = stats.feedback;
  return startup;
}

Result<GpuDeformer> detail::create_tuned(const GpuOptions& options, const GpuTuning& tuning_asked) {
  Result<FrameRead> frame_read = frame_read_for(tuning_asked);
  if (!frame_read) return Result<GpuDeformer>::failure(frame_read.reason());
  GpuTuning tuning = tuning_asked;
  tuning.frame_read = frame_read.value();
  const Clock::time_point start = Clock::now();
  Result<VulkanInstance> instance = VulkanInstance::create(options.validation);
  if (!instance) return Result<GpuDeformer>::failure(instance.reason());
  const double instance_seconds = seconds_since(start);
  const Clock::time_point device_start = Clock::now();
  const std::vector<DeviceCandidate> ranked = rank_devices(instance.value().handle());
  Result<DeviceCandidate> chosen = choose_device(ranked, options.device);
  if (!chosen) return Result<GpuDeformer>::failure(chosen.reason());
  try {
    auto impl = std::make_unique<GpuDeformer::Impl>(std::move(instance.value()), chosen.value(), options, tuning);
    impl->instance_seconds = instance_seconds;
    impl->device_seconds = seconds_since(device_start);
    return GpuDeformer(std::move(impl));
  } catch (const VulkanError& error) {
    return Result<GpuDeformer>::failure(chosen.value().report.name + ": " + error.what());
  }
}

Result<GpuDeformer> GpuDeformer::create(const GpuOptions& options) { return detail::create_tuned(options, {}); }

GpuDeformer::GpuDeformer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GpuDeformer::GpuDeformer(GpuDeformer&&) noexcept = default;
GpuDeformer& GpuDeformer::operator=(GpuDeformer&&) noexcept = default;
GpuDeformer::~GpuDeformer() = default;

const std::string& GpuDeformer::device_name() const { return impl_->name(); }
std::size_t GpuDeformer::chunk_points() const { return impl_->chunk_points(); }

IsolatedPoints GpuDeformer::deform_points(const DeformFrame& frame, const PointBuffers& points) {
  return finish_float_deform(frame, points, impl_->deform_points(frame, points));
}

void GpuDeformer::prepare(const DeformFrame& frame, bool has_mask, std::size_t vectors, std::size_t normals) {
  impl_->prepare_pipeline(frame, has_mask, vectors, normals);
}

IsolatedPoints GpuDeformer::add_motion_velocity(const DeformFrame& before, const DeformFrame& after, double fps,
                                                std::span<const double> rest, std::span<const double> mask,
                                                std::span<double> velocity) {
  const FloatCensus census = add_velocity_increments(*impl_, before, after, fps, rest, mask, velocity);
  return finish_float_velocity(before, after, fps, rest, mask, velocity, census, [&](std::span<double> zeroed) {
    (void)add_velocity_increments(*impl_, before, after, fps, rest, mask, zeroed);
  });
}

void GpuDeformer::keep_input(bool keep) { impl_->keep_input = keep; }
void GpuDeformer::forget_input(std::span<const double> rest, std::span<const double> mask) {
  impl_->forget_input(rest, mask);
}
bool GpuDeformer::staged() const { return impl_->staged(); }
std::size_t GpuDeformer::host_fallbacks() const { return impl_->host_fallbacks(); }

const GpuTimings& GpuDeformer::timings() const { return impl_->timings; }
void GpuDeformer::reset_timings() { impl_->timings = {}; }
GpuStartup GpuDeformer::startup() const { return impl_->startup(); }
std::size_t GpuDeformer::validation_messages() const { return impl_->validation_messages(); }

}  // namespace probedeform::gpu
