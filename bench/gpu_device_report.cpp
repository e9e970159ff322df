// What a Vulkan device offers the deformer, and the rates its memory moves at, measured in
// one run: for each device its heaps and memory types, whether the host sees all of its
// memory (resizable BAR), the limits that size a compute dispatch; then the one-matrix
// floor (shaders/transform_points.comp, as gpu::time_transform_floor) with both buffers in
// device-local memory and with both in host memory, and vkCmdCopyBuffer host -> device,
// device -> host and device -> device, all timed by the queue's timestamps. The GPU
// bundle's run.sh (scripts/gpu_bundle.sh) prints it first and reads --summary back.
//
//   build/bench/gpu_device_report                       (32M points, 256 MiB copies)
//   build/bench/gpu_device_report --points 1000000 --copy-mib 16 --summary report.txt
//
// Bytes per second count what is read plus what is written: a floor moves 24 bytes a
// point (a float3 in, a float3 out), a device -> device copy twice its size, a copy across
// the bus its size once.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <vulkan/vulkan.h>
#include <CLI/CLI.hpp>

#include "gpu/compute_device.hpp"
#include "gpu/device_selection.hpp"
#include "gpu/vulkan_error.hpp"
#include "gpu/vulkan_instance.hpp"
#include "shaders/transform_points_spv.h"

namespace probedeform {
namespace {

using gpu::check;

constexpr VkDeviceSize kMiB = 1024 * 1024;
// Without resizable BAR the host sees a window of this much device-local memory.
constexpr VkDeviceSize kBarWindow = 256 * kMiB;
constexpr std::uint32_t kPreferredWorkgroupSize = 256;  // as the deformer's
constexpr VkDeviceSize kFloorBytesPerPoint = 6 * sizeof(float);

std::string gib(VkDeviceSize bytes) {
  char text[32];
  if (bytes >= 1024 * kMiB) {
    std::snprintf(text, sizeof(text), "%.1f GiB", static_cast<double>(bytes) / (1024.0 * kMiB));
  } else {
    std::snprintf(text, sizeof(text), "%.1f MiB", static_cast<double>(bytes) / kMiB);
  }
  return text;
}

std::string memory_flags(VkMemoryPropertyFlags flags) {
  static constexpr std::array<std::pair<VkMemoryPropertyFlags, const char*>, 6> names = {{
      {VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, "DEVICE_LOCAL"},
      {VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT, "HOST_VISIBLE"},
      {VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, "HOST_COHERENT"},
      {VK_MEMORY_PROPERTY_HOST_CACHED_BIT, "HOST_CACHED"},
      {VK_MEMORY_PROPERTY_LAZILY_ALLOCATED_BIT, "LAZILY_ALLOCATED"},
      {VK_MEMORY_PROPERTY_PROTECTED_BIT, "PROTECTED"},
  }};
  std::string text;
  for (const auto& [bit, name] : names) {
    if ((flags & bit) == 0) continue;
    if (!text.empty()) text += '|';
    text += name;
  }
  return text.empty() ? "-" : text;
}

// The largest heap with a memory type both device-local and host-visible (0: none).
VkDeviceSize host_visible_device_heap(const VkPhysicalDeviceMemoryProperties& memory) {
  constexpr VkMemoryPropertyFlags both = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
  VkDeviceSize largest = 0;
  for (std::uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
    if ((memory.memoryTypes[i].propertyFlags & both) != both) continue;
    largest = std::max(largest, memory.memoryHeaps[memory.memoryTypes[i].heapIndex].size);
  }
  return largest;
}

// Where a buffer lives: the flags it must have, those it should have and those it should
// not (device-local buffers avoid HOST_VISIBLE so that a ReBAR device gives plain VRAM;
// host buffers avoid DEVICE_LOCAL so that they are system memory across the bus).
struct Placement {
  VkMemoryPropertyFlags required = 0;
  VkMemoryPropertyFlags preferred = 0;
  VkMemoryPropertyFlags avoided = 0;
};

constexpr Placement kDeviceLocal{VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT};
constexpr Placement kHostUpload{VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, 0,
                                VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT};
constexpr Placement kHostDownload{VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT,
                                  VK_MEMORY_PROPERTY_HOST_CACHED_BIT, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT};

std::optional<std::uint32_t> memory_type(const VkPhysicalDeviceMemoryProperties& memory, std::uint32_t type_bits,
                                         const Placement& placement) {
  std::optional<std::uint32_t> best;
  int best_score = -1;
  for (std::uint32_t i = 0; i < memory.memoryTypeCount; ++i) {
    const VkMemoryPropertyFlags flags = memory.memoryTypes[i].propertyFlags;
    if ((type_bits & (1u << i)) == 0 || (flags & placement.required) != placement.required) continue;
    const int score = 2 * ((flags & placement.preferred) == placement.preferred) + ((flags & placement.avoided) == 0);
    if (score > best_score) {
      best = i;
      best_score = score;
    }
  }
  return best;
}

// The devices of one instance, with what the measurements need of each.
struct Device {
  gpu::DeviceCandidate candidate;
  VkPhysicalDeviceProperties properties{};
  VkPhysicalDeviceMaintenance3Properties maintenance3{};
  VkPhysicalDeviceMemoryProperties memory{};
};

Device describe(const gpu::DeviceCandidate& candidate) {
  Device d{candidate, {}, {}, {}};
  d.maintenance3.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES;
  VkPhysicalDeviceProperties2 properties{};
  properties.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  properties.pNext = &d.maintenance3;
  vkGetPhysicalDeviceProperties2(candidate.device, &properties);
  d.properties = properties.properties;
  vkGetPhysicalDeviceMemoryProperties(candidate.device, &d.memory);
  return d;
}

void print_heaps_and_limits(const Device& d) {
  const gpu::DeviceReport& r = d.candidate.report;
  std::printf("device %u: %s (%s), Vulkan %s%s%s%s\n", r.index, r.name.c_str(), r.type.c_str(), r.api_version.c_str(),
              r.driver.empty() ? "" : ", ", r.driver.c_str(), r.usable ? "" : (", passed over: " + r.reason).c_str());
  for (std::uint32_t h = 0; h < d.memory.memoryHeapCount; ++h) {
    const VkMemoryHeap& heap = d.memory.memoryHeaps[h];
    std::printf("  heap %u: %s%s\n", h, gib(heap.size).c_str(),
                (heap.flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) ? " DEVICE_LOCAL" : "");
  }
  for (std::uint32_t t = 0; t < d.memory.memoryTypeCount; ++t) {
    const VkMemoryType& type = d.memory.memoryTypes[t];
    std::printf("  memory type %u: heap %u, %s\n", t, type.heapIndex, memory_flags(type.propertyFlags).c_str());
  }
  const VkDeviceSize window = host_visible_device_heap(d.memory);
  if (d.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU) {
    std::printf("  resizable BAR: not applicable (a CPU device: its memory is the host's)\n");
  } else if (window > kBarWindow) {
    std::printf("  resizable BAR: yes (a DEVICE_LOCAL|HOST_VISIBLE heap of %s)\n", gib(window).c_str());
  } else if (window > 0) {
    std::printf("  resizable BAR: no (the host sees %s of device-local memory)\n", gib(window).c_str());
  } else {
    std::printf("  resizable BAR: no (no device-local memory the host can map)\n");
  }
  const VkPhysicalDeviceLimits& l = d.properties.limits;
  std::printf("  maxComputeWorkGroupCount: %u x %u x %u\n", l.maxComputeWorkGroupCount[0],
              l.maxComputeWorkGroupCount[1], l.maxComputeWorkGroupCount[2]);
  std::printf("  maxComputeWorkGroupSize: %u x %u x %u, maxComputeWorkGroupInvocations: %u\n",
              l.maxComputeWorkGroupSize[0], l.maxComputeWorkGroupSize[1], l.maxComputeWorkGroupSize[2],
              l.maxComputeWorkGroupInvocations);
  std::printf("  maxStorageBufferRange: %u (%s)\n", l.maxStorageBufferRange, gib(l.maxStorageBufferRange).c_str());
  std::printf("  maxMemoryAllocationSize: %llu (%s)\n",
              static_cast<unsigned long long>(d.maintenance3.maxMemoryAllocationSize),
              gib(d.maintenance3.maxMemoryAllocationSize).c_str());
  std::printf("  maxUniformBufferRange: %u, maxPushConstantsSize: %u, maxTexelBufferElements: %u\n",
              l.maxUniformBufferRange, l.maxPushConstantsSize, l.maxTexelBufferElements);
  std::printf("  timestampPeriod: %g ns, timestampComputeAndGraphics: %s\n", static_cast<double>(l.timestampPeriod),
              l.timestampComputeAndGraphics ? "yes" : "no");
}

// A buffer bound to memory of one placement, mapped where the memory is host-visible.
class Buffer {
 public:
  Buffer(const gpu::ComputeDevice& device, const Device& d, VkDeviceSize bytes, const Placement& placement)
      : device_(device.handle()) {
    VkBufferCreateInfo info{};
    info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
    info.size = bytes;
    info.usage =
        VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    check(vkCreateBuffer(device_, &info, nullptr, &buffer_), "vkCreateBuffer");
    VkMemoryRequirements requirements;
    vkGetBufferMemoryRequirements(device_, buffer_, &requirements);
    const std::optional<std::uint32_t> type = memory_type(d.memory, requirements.memoryTypeBits, placement);
    if (!type) {
      release();
      throw gpu::VulkanError("Vulkan: no memory type with " + memory_flags(placement.required));
    }
    type_ = *type;
    VkMemoryAllocateInfo allocate{};
    allocate.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
    allocate.allocationSize = requirements.size;
    allocate.memoryTypeIndex = type_;
    try {
      check(vkAllocateMemory(device_, &allocate, nullptr, &memory_), "vkAllocateMemory " + gib(bytes));
      check(vkBindBufferMemory(device_, buffer_, memory_, 0), "vkBindBufferMemory");
      if (d.memory.memoryTypes[type_].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
        check(vkMapMemory(device_, memory_, 0, VK_WHOLE_SIZE, 0, &data_), "vkMapMemory");
      }
    } catch (...) {
      release();
      throw;
    }
  }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  ~Buffer() { release(); }

  VkBuffer handle() const { return buffer_; }
  std::uint32_t type() const { return type_; }
  void* data() const { return data_; }

 private:
  void release() {
    if (buffer_ != VK_NULL_HANDLE) vkDestroyBuffer(device_, buffer_, nullptr);
    if (memory_ != VK_NULL_HANDLE) vkFreeMemory(device_, memory_, nullptr);
    buffer_ = VK_NULL_HANDLE;
    memory_ = VK_NULL_HANDLE;
  }
  VkDevice device_;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  std::uint32_t type_ = 0;
  void* data_ = nullptr;
};

// A command buffer, two timestamps around what it records and a fence: `time` submits it
// `repeats` times after one untimed run and returns the best seconds between the stamps
// (the host's wall time of submit and wait where the queue has no timestamps).
class Timer {
 public:
  explicit Timer(const gpu::ComputeDevice& device) : device_(device) {
    const VkDevice handle = device.handle();
    VkCommandPoolCreateInfo pool{};
    pool.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
    pool.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pool.queueFamilyIndex = device.queue_family();
    check(vkCreateCommandPool(handle, &pool, nullptr, &pool_), "vkCreateCommandPool");
    VkCommandBufferAllocateInfo buffer{};
    buffer.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
    buffer.commandPool = pool_;
    buffer.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    buffer.commandBufferCount = 1;
    check(vkAllocateCommandBuffers(handle, &buffer, &commands_), "vkAllocateCommandBuffers");
    if (device.timestamp_bits() > 0) {
      VkQueryPoolCreateInfo queries{};
      queries.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
      queries.queryType = VK_QUERY_TYPE_TIMESTAMP;
      queries.queryCount = 2;
      check(vkCreateQueryPool(handle, &queries, nullptr, &queries_), "vkCreateQueryPool");
    }
    VkFenceCreateInfo fence{};
    fence.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
    check(vkCreateFence(handle, &fence, nullptr, &fence_), "vkCreateFence");
  }
  Timer(const Timer&) = delete;
  Timer& operator=(const Timer&) = delete;
  ~Timer() {
    const VkDevice handle = device_.handle();
    vkDeviceWaitIdle(handle);
    if (fence_ != VK_NULL_HANDLE) vkDestroyFence(handle, fence_, nullptr);
    if (queries_ != VK_NULL_HANDLE) vkDestroyQueryPool(handle, queries_, nullptr);
    if (pool_ != VK_NULL_HANDLE) vkDestroyCommandPool(handle, pool_, nullptr);
  }

  template <class Record>
  double time(int repeats, Record record) {
    check(vkResetCommandBuffer(commands_, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo begin{};
    begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    check(vkBeginCommandBuffer(commands_, &begin), "vkBeginCommandBuffer");
    if (queries_ != VK_NULL_HANDLE) {
      vkCmdResetQueryPool(commands_, queries_, 0, 2);
      vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, 0);
    }
    record(commands_);
    if (queries_ != VK_NULL_HANDLE) {
      vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, 1);
    }
    check(vkEndCommandBuffer(commands_), "vkEndCommandBuffer");
    const std::uint32_t bits = device_.timestamp_bits();
    const std::uint64_t mask = bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
    double best = 1e300;
    for (int r = 0; r <= std::max(1, repeats); ++r) {
      double seconds = submit_and_wait();
      if (queries_ != VK_NULL_HANDLE) {
        std::array<std::uint64_t, 2> ticks{};
        check(vkGetQueryPoolResults(device_.handle(), queries_, 0, 2, sizeof(ticks), ticks.data(),
                                    sizeof(std::uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
              "vkGetQueryPoolResults");
        seconds = static_cast<double>(((ticks[1] & mask) - (ticks[0] & mask)) & mask) *
                  device_.limits().timestampPeriod * 1e-9;
      }
      if (r > 0) best = std::min(best, seconds);
    }
    return best;
  }

  // Records `record` alone and runs it once, untimed.
  template <class Record>
  void run_once(Record record) {
    check(vkResetCommandBuffer(commands_, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo begin{};
    begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    check(vkBeginCommandBuffer(commands_, &begin), "vkBeginCommandBuffer");
    record(commands_);
    check(vkEndCommandBuffer(commands_), "vkEndCommandBuffer");
    submit_and_wait();
  }

 private:
  double submit_and_wait() {
    VkSubmitInfo submit{};
    submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &commands_;
    const auto start = std::chrono::steady_clock::now();
    check(vkQueueSubmit(device_.queue(), 1, &submit, fence_), "vkQueueSubmit");
    check(vkWaitForFences(device_.handle(), 1, &fence_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    check(vkResetFences(device_.handle(), 1, &fence_), "vkResetFences");
    return seconds;
  }

  const gpu::ComputeDevice& device_;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer commands_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
};

// transform_points.comp's pipeline and one descriptor set over (rest, deformed).
class FloorPipeline {
 public:
  FloorPipeline(const gpu::ComputeDevice& device, std::uint32_t workgroup) : device_(device.handle()) {
    VkShaderModuleCreateInfo module{};
    module.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
    module.codeSize = sizeof(transform_points_spv);
    module.pCode = transform_points_spv;
    check(vkCreateShaderModule(device_, &module, nullptr, &module_), "vkCreateShaderModule");
    std::array<VkDescriptorSetLayoutBinding, 2> bindings{};
    for (std::uint32_t b = 0; b < bindings.size(); ++b) {
      bindings[b] = {b, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    }
    VkDescriptorSetLayoutCreateInfo set_layout{};
    set_layout.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
    set_layout.bindingCount = static_cast<std::uint32_t>(bindings.size());
    set_layout.pBindings = bindings.data();
    check(vkCreateDescriptorSetLayout(device_, &set_layout, nullptr, &set_layout_), "vkCreateDescriptorSetLayout");
    const VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(Push)};
    VkPipelineLayoutCreateInfo layout{};
    layout.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
    layout.setLayoutCount = 1;
    layout.pSetLayouts = &set_layout_;
    layout.pushConstantRangeCount = 1;
    layout.pPushConstantRanges = &push;
    check(vkCreatePipelineLayout(device_, &layout, nullptr, &layout_), "vkCreatePipelineLayout");
    const VkSpecializationMapEntry entry{0, 0, sizeof(std::uint32_t)};
    const VkSpecializationInfo specialisation{1, &entry, sizeof(workgroup), &workgroup};
    VkComputePipelineCreateInfo pipeline{};
    pipeline.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
    pipeline.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    pipeline.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    pipeline.stage.module = module_;
    pipeline.stage.pName = "main";
    pipeline.stage.pSpecializationInfo = &specialisation;
    pipeline.layout = layout_;
    check(vkCreateComputePipelines(device_, VK_NULL_HANDLE, 1, &pipeline, nullptr, &pipeline_),
          "vkCreateComputePipelines");
    const VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 2};
    VkDescriptorPoolCreateInfo pool{};
    pool.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
    pool.maxSets = 1;
    pool.poolSizeCount = 1;
    pool.pPoolSizes = &size;
    check(vkCreateDescriptorPool(device_, &pool, nullptr, &pool_), "vkCreateDescriptorPool");
    VkDescriptorSetAllocateInfo allocate{};
    allocate.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    allocate.descriptorPool = pool_;
    allocate.descriptorSetCount = 1;
    allocate.pSetLayouts = &set_layout_;
    check(vkAllocateDescriptorSets(device_, &allocate, &set_), "vkAllocateDescriptorSets");
  }
  FloorPipeline(const FloorPipeline&) = delete;
  FloorPipeline& operator=(const FloorPipeline&) = delete;
  ~FloorPipeline() {
    vkDeviceWaitIdle(device_);
    if (pool_ != VK_NULL_HANDLE) vkDestroyDescriptorPool(device_, pool_, nullptr);
    if (pipeline_ != VK_NULL_HANDLE) vkDestroyPipeline(device_, pipeline_, nullptr);
    if (layout_ != VK_NULL_HANDLE) vkDestroyPipelineLayout(device_, layout_, nullptr);
    if (set_layout_ != VK_NULL_HANDLE) vkDestroyDescriptorSetLayout(device_, set_layout_, nullptr);
    if (module_ != VK_NULL_HANDLE) vkDestroyShaderModule(device_, module_, nullptr);
  }

  void bind(const Buffer& rest, const Buffer& deformed) {
    const std::array<VkDescriptorBufferInfo, 2> infos = {
        {{rest.handle(), 0, VK_WHOLE_SIZE}, {deformed.handle(), 0, VK_WHOLE_SIZE}}};
    std::array<VkWriteDescriptorSet, 2> writes{};
    for (std::uint32_t b = 0; b < writes.size(); ++b) {
      writes[b].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
      writes[b].dstSet = set_;
      writes[b].dstBinding = b;
      writes[b].descriptorCount = 1;
      writes[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      writes[b].pBufferInfo = &infos[b];
    }
    vkUpdateDescriptorSets(device_, static_cast<std::uint32_t>(writes.size()), writes.data(), 0, nullptr);
  }

  void record(VkCommandBuffer commands, std::uint32_t points, std::uint32_t groups) const {
    // A turn of about 20 degrees about z, a 10% stretch in x and a small shift, as the
    // library's floor.
    const Push push{
        {1.034f, -0.342f, 0.0f, 0.1f, 0.376f, 0.940f, 0.0f, -0.05f, 0.0f, 0.0f, 1.0f, 0.02f}, points, {0, 0, 0}};
    // The rest, where a copy put it there in an earlier submission, made visible to the shader.
    VkMemoryBarrier barrier{};
    barrier.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    barrier.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
    vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &barrier,
                         0, nullptr, 0, nullptr);
    vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
    vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set_, 0, nullptr);
    vkCmdPushConstants(commands, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
    vkCmdDispatch(commands, groups, 1, 1);
  }

 private:
  struct Push {
    std::array<float, 12> rows;
    std::uint32_t points;
    std::array<std::uint32_t, 3> padding;
  };
  VkDevice device_;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
};

void copy(VkCommandBuffer commands, const Buffer& from, const Buffer& to, VkDeviceSize bytes) {
  const VkBufferCopy region{0, 0, bytes};
  vkCmdCopyBuffer(commands, from.handle(), to.handle(), 1, &region);
}

struct Options {
  std::optional<std::string> device;
  std::size_t points = 32'000'000;
  std::size_t copy_mib = 256;
  int repeats = 5;
  std::string summary;
};

// What --summary writes: key=value lines, of the first device measured.
struct Summary {
  std::vector<std::pair<std::string, std::string>> entries;
  void add(const std::string& key, double value) {
    char text[64];
    std::snprintf(text, sizeof(text), "%.6g", value);
    entries.emplace_back(key, text);
  }
  void add(const std::string& key, const std::string& value) { entries.emplace_back(key, value); }
};

// One measurement's line; `memory`: the memory types, from -> to.
void print_rate(const char* what, double seconds, double bytes, double points, const std::string& memory) {
  std::printf("  %-36s %10.3f ms %8.2f GB/s", what, seconds * 1e3, bytes / seconds / 1e9);
  if (points > 0) std::printf(" %9.1fM points/s", points / seconds / 1e6);
  std::printf("  (memory types %s)\n", memory.c_str());
}

// The floor with both buffers in `placement` (input, output): best seconds of `repeats`.
double time_floor(const gpu::ComputeDevice& device, const Device& d, std::size_t points, const Placement& in,
                  const Placement& out, int repeats, std::string& types) {
  const VkPhysicalDeviceLimits& l = d.properties.limits;
  const std::uint32_t workgroup =
      std::min({kPreferredWorkgroupSize, l.maxComputeWorkGroupSize[0], l.maxComputeWorkGroupInvocations});
  const VkDeviceSize bytes = 3 * sizeof(float) * points;
  Buffer rest(device, d, bytes, in), deformed(device, d, bytes, out);
  types = std::to_string(rest.type()) + " -> " + std::to_string(deformed.type());
  Timer timer(device);
  // Points in [-1, 1), through a host-visible staging buffer where the rest is not mapped.
  const auto fill = [&](float* data) {
    for (std::size_t i = 0; i < 3 * points; ++i) data[i] = static_cast<float>(i % 1024) / 512.0f - 1.0f;
  };
  if (rest.data() != nullptr) {
    fill(static_cast<float*>(rest.data()));
  } else {
    Buffer staging(device, d, bytes, kHostUpload);
    fill(static_cast<float*>(staging.data()));
    timer.run_once([&](VkCommandBuffer commands) { copy(commands, staging, rest, bytes); });
  }
  FloorPipeline pipeline(device, workgroup);
  pipeline.bind(rest, deformed);
  const auto groups = static_cast<std::uint32_t>((points + workgroup - 1) / workgroup);
  return timer.time(repeats, [&](VkCommandBuffer commands) {
    pipeline.record(commands, static_cast<std::uint32_t>(points), groups);
  });
}

void measure_floors(const Device& d, const Options& options, Summary& summary, bool first) {
  const VkPhysicalDeviceLimits& l = d.properties.limits;
  const std::uint32_t workgroup =
      std::min({kPreferredWorkgroupSize, l.maxComputeWorkGroupSize[0], l.maxComputeWorkGroupInvocations});
  // One dispatch over one binding: what a binding, an allocation and the group count allow.
  const std::size_t points = std::max<std::size_t>(
      1, std::min({options.points, std::size_t{l.maxStorageBufferRange} / (3 * sizeof(float)),
                   static_cast<std::size_t>(d.maintenance3.maxMemoryAllocationSize / (3 * sizeof(float))),
                   std::size_t{l.maxComputeWorkGroupCount[0]} * workgroup}));
  std::printf("device %u: %s: the one-matrix floor, %zu points (%s per buffer), best of %d\n", d.candidate.report.index,
              d.candidate.report.name.c_str(), points, gib(3 * sizeof(float) * points).c_str(), options.repeats);
  const gpu::ComputeDevice device(d.candidate);
  const double bytes = static_cast<double>(kFloorBytesPerPoint) * static_cast<double>(points);
  const std::array<std::tuple<const char*, const char*, Placement, Placement>, 2> cases = {{
      {"floor, device-local memory", "floor_device", kDeviceLocal, kDeviceLocal},
      {"floor, host memory (across the bus)", "floor_host", kHostUpload, kHostDownload},
  }};
  for (const auto& [what, key, in, out] : cases) {
    try {
      std::string types;
      const double seconds = time_floor(device, d, points, in, out, options.repeats, types);
      print_rate(what, seconds, bytes, static_cast<double>(points), types);
      if (first) {
        summary.add(std::string(key) + "_points_per_second", static_cast<double>(points) / seconds);
        summary.add(std::string(key) + "_bytes_per_second", bytes / seconds);
      }
    } catch (const gpu::VulkanError& error) {
      std::printf("  %-36s failed: %s\n", what, error.what());
    }
  }
  if (first) summary.add("floor_points", static_cast<double>(points));
}

void measure_copies(const Device& d, const Options& options, Summary& summary, bool first) {
  const VkDeviceSize bytes = std::min<VkDeviceSize>(options.copy_mib * kMiB, d.maintenance3.maxMemoryAllocationSize);
  std::printf("device %u: %s: vkCmdCopyBuffer of %s, best of %d\n", d.candidate.report.index,
              d.candidate.report.name.c_str(), gib(bytes).c_str(), options.repeats);
  const gpu::ComputeDevice device(d.candidate);
  const auto one = [&](const char* what, const char* key, const Placement& from, const Placement& to, double counted) {
    try {
      Buffer source(device, d, bytes, from), target(device, d, bytes, to);
      if (source.data() != nullptr) std::memset(source.data(), 0x5a, bytes);
      Timer timer(device);
      const double seconds =
          timer.time(options.repeats, [&](VkCommandBuffer commands) { copy(commands, source, target, bytes); });
      print_rate(what, seconds, counted * static_cast<double>(bytes), 0,
                 std::to_string(source.type()) + " -> " + std::to_string(target.type()));
      if (first) summary.add(std::string(key) + "_bytes_per_second", counted * static_cast<double>(bytes) / seconds);
    } catch (const gpu::VulkanError& error) {
      std::printf("  %-36s failed: %s\n", what, error.what());
    }
  };
  one("host -> device", "copy_host_to_device", kHostUpload, kDeviceLocal, 1.0);
  one("device -> host", "copy_device_to_host", kDeviceLocal, kHostDownload, 1.0);
  one("device -> device (read + write)", "copy_device_to_device", kDeviceLocal, kDeviceLocal, 2.0);
}

int run(const Options& options) {
  gpu::Result<gpu::VulkanInstance> instance = gpu::VulkanInstance::create(false);
  if (!instance) {
    std::fprintf(stderr, "gpu_device_report: no Vulkan instance: %s\n", instance.reason().c_str());
    return 1;
  }
  std::vector<Device> devices;
  for (const gpu::DeviceCandidate& candidate : gpu::rank_devices(instance.value().handle())) {
    devices.push_back(describe(candidate));
  }
  std::vector<const Device*> measured;
  if (options.device) {
    std::vector<gpu::DeviceCandidate> ranked;
    for (const Device& d : devices) ranked.push_back(d.candidate);
    gpu::Result<gpu::DeviceCandidate> chosen = gpu::choose_device(ranked, options.device);
    if (!chosen) {
      std::fprintf(stderr, "gpu_device_report: %s\n", chosen.reason().c_str());
      return 1;
    }
    for (const Device& d : devices) {
      if (d.candidate.report.index == chosen.value().report.index) measured.push_back(&d);
    }
  } else {
    for (const Device& d : devices) {
      if (d.candidate.report.usable) measured.push_back(&d);
    }
  }

  Summary summary;
  std::printf("== Vulkan devices: heaps, memory types and limits\n");
  if (devices.empty()) std::printf("no Vulkan device\n");
  for (const Device& d : devices) print_heaps_and_limits(d);
  if (!measured.empty()) {
    const Device& d = *measured.front();
    summary.add("device", d.candidate.report.name);
    const VkDeviceSize window = host_visible_device_heap(d.memory);
    const bool cpu = d.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
    summary.add("resizable_bar", cpu ? "not applicable" : window > kBarWindow ? "yes" : "no");
  }
  std::printf("\n== The one-matrix floor (transform_points.comp): device-local memory and host memory\n");
  for (const Device* d : measured) measure_floors(*d, options, summary, d == measured.front());
  std::printf("\n== Copies host <-> device\n");
  for (const Device* d : measured) measure_copies(*d, options, summary, d == measured.front());
  std::fflush(stdout);

  if (!options.summary.empty()) {
    std::ofstream file(options.summary);
    for (const auto& [key, value] : summary.entries) file << key << '=' << value << '\n';
    if (!file) {
      std::fprintf(stderr, "gpu_device_report: %s: cannot write\n", options.summary.c_str());
      return 1;
    }
  }
  return measured.empty() ? 1 : 0;
}

}  // namespace
}  // namespace probedeform

int main(int argc, char** argv) {
  probedeform::Options options;
  CLI::App app{"Heaps, limits, the one-matrix floor and copy rates of each Vulkan device"};
  app.add_option("--device", options.device, "Measure only this device: index or part of the name");
  app.add_option("--points", options.points, "Points of the floor's dispatch")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--copy-mib", options.copy_mib, "MiB per copy")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--repeats", options.repeats, "Timed runs (the best is reported)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--summary", options.summary, "Write key=value lines of the first device measured here");
  CLI11_PARSE(app, argc, argv);
  try {
    return probedeform::run(options);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "gpu_device_report: %s\n", error.what());
    return 1;
  }
}
