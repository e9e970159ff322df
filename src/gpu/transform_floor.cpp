#include "gpu/transform_floor.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>

#include "gpu/command_timer.hpp"
#include "gpu/compute_device.hpp"
#include "gpu/copy_buffer.hpp"
#include "gpu/device_selection.hpp"
#include "gpu/mapped_buffer.hpp"
#include "gpu/memory_barrier.hpp"
#include "gpu/vulkan_error.hpp"
#include "gpu/vulkan_instance.hpp"
#include "shaders/transform_points_spv.h"

namespace probedeform::gpu {

namespace {

// As the deformer's workgroups (gpu_deformer.cpp), where the device allows.
constexpr std::uint32_t kPreferredWorkgroupSize = 256;
// Bytes a point moves: a float3 read and a float3 written.
constexpr double kBytesPerPoint = 6 * sizeof(float);
// Points of the result checked against the host's product, spread over the chunk.
constexpr std::size_t kCheckedPoints = 4096;

// A turn of about 20 degrees about z, a 10% stretch in x and a small shift: the rows of [A | t].
constexpr std::array<float, 12> kRows = {1.034f, -0.342f, 0.0f, 0.1f, 0.376f, 0.940f,
                                         0.0f,   -0.05f,  0.0f, 0.0f, 1.0f,   0.02f};

// transform_points.comp's push constants: the rows of [A | t], the point count, padding.
struct TransformPush {
  std::array<float, 12> rows;
  std::uint32_t points;
  std::array<std::uint32_t, 3> padding;
};
static_assert(sizeof(TransformPush) == 64);

// The rest positions: coordinates in [-1, 1).
float rest_value(std::size_t index) { return static_cast<float>(index % 1024) / 512.0f - 1.0f; }

// The memory roles of the rest and the result buffers.
struct Roles {
  HostAccess rest, result;
};

Roles roles_of(FloorPlacement placement) {
  return placement == FloorPlacement::DeviceLocal ? Roles{HostAccess::None, HostAccess::None}
                                                  : Roles{HostAccess::Stage, HostAccess::Stage};
}

// Every handle of the one call, destroyed in reverse order (the device last, with its
// buffers destroyed by their own destructors before it).
struct FloorObjects {
  VkDevice device = VK_NULL_HANDLE;
  VkShaderModule module = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline pipeline = VK_NULL_HANDLE;
  VkDescriptorPool pool = VK_NULL_HANDLE;

  ~FloorObjects() {
    if (device == VK_NULL_HANDLE) return;
    vkDeviceWaitIdle(device);
    if (pool != VK_NULL_HANDLE) vkDestroyDescriptorPool(device, pool, nullptr);
    if (pipeline != VK_NULL_HANDLE) vkDestroyPipeline(device, pipeline, nullptr);
    if (layout != VK_NULL_HANDLE) vkDestroyPipelineLayout(device, layout, nullptr);
    if (set_layout != VK_NULL_HANDLE) vkDestroyDescriptorSetLayout(device, set_layout, nullptr);
    if (module != VK_NULL_HANDLE) vkDestroyShaderModule(device, module, nullptr);
  }
};

// One buffer of the floor in the memory of its role, and the memory type it took (as
// MappedBuffer chose it: the role's, or host memory where the role's had no room).
struct FloorBuffer {
  MappedBuffer buffer;
  std::uint32_t type = 0;
};

FloorBuffer make_buffer(const ComputeDevice& device, std::size_t floats, HostAccess access) {
  MemoryEvents events;
  FloorBuffer made{MappedBuffer(device, floats, access, 0, &events), 0};
  VkMemoryRequirements requirements;
  vkGetBufferMemoryRequirements(device.handle(), made.buffer.handle(), &requirements);
  made.type = events.fallbacks > 0 ? device.host_fallback_type(requirements.memoryTypeBits)
                                   : device.memory_type(requirements.memoryTypeBits, access);
  return made;
}

void copy(VkCommandBuffer commands, const MappedBuffer& from, const MappedBuffer& to) {
  copy_buffer(commands, from.handle(), to.handle(), std::min(from.size(), to.size()) * sizeof(float));
}

// The pipeline and its descriptor set over `rest` and `result`, into `objects`; the set.
VkDescriptorSet make_pipeline(const ComputeDevice& device, std::uint32_t workgroup, const MappedBuffer& rest,
                              const MappedBuffer& result, FloorObjects& objects) {
  objects.device = device.handle();
  const VkDevice handle = device.handle();
  VkShaderModuleCreateInfo module{};
  module.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
  module.codeSize = sizeof(transform_points_spv);
  module.pCode = transform_points_spv;
  check(vkCreateShaderModule(handle, &module, nullptr, &objects.module), "vkCreateShaderModule");

  std::array<VkDescriptorSetLayoutBinding, 2> bindings{};
  for (std::uint32_t b = 0; b < bindings.size(); ++b) {
    bindings[b] = {b, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  }
  VkDescriptorSetLayoutCreateInfo set_layout{};
  set_layout.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
  set_layout.bindingCount = static_cast<std::uint32_t>(bindings.size());
  set_layout.pBindings = bindings.data();
  check(vkCreateDescriptorSetLayout(handle, &set_layout, nullptr, &objects.set_layout), "vkCreateDescriptorSetLayout");
  const VkPushConstantRange push_range{VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(TransformPush)};
  VkPipelineLayoutCreateInfo layout{};
  layout.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  layout.setLayoutCount = 1;
  layout.pSetLayouts = &objects.set_layout;
  layout.pushConstantRangeCount = 1;
  layout.pPushConstantRanges = &push_range;
  check(vkCreatePipelineLayout(handle, &layout, nullptr, &objects.layout), "vkCreatePipelineLayout");

  const VkSpecializationMapEntry entry{0, 0, sizeof(std::uint32_t)};
  VkSpecializationInfo specialisation{};
  specialisation.mapEntryCount = 1;
  specialisation.pMapEntries = &entry;
  specialisation.dataSize = sizeof(workgroup);
  specialisation.pData = &workgroup;
  VkComputePipelineCreateInfo pipeline{};
  pipeline.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
  pipeline.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  pipeline.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  pipeline.stage.module = objects.module;
  pipeline.stage.pName = "main";
  pipeline.stage.pSpecializationInfo = &specialisation;
  pipeline.layout = objects.layout;
  check(vkCreateComputePipelines(handle, VK_NULL_HANDLE, 1, &pipeline, nullptr, &objects.pipeline),
        "vkCreateComputePipelines");

  const VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 2};
  VkDescriptorPoolCreateInfo pool{};
  pool.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  pool.maxSets = 1;
  pool.poolSizeCount = 1;
  pool.pPoolSizes = &size;
  check(vkCreateDescriptorPool(handle, &pool, nullptr, &objects.pool), "vkCreateDescriptorPool");
  VkDescriptorSetAllocateInfo allocate{};
  allocate.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
  allocate.descriptorPool = objects.pool;
  allocate.descriptorSetCount = 1;
  allocate.pSetLayouts = &objects.set_layout;
  VkDescriptorSet set = VK_NULL_HANDLE;
  check(vkAllocateDescriptorSets(handle, &allocate, &set), "vkAllocateDescriptorSets");
  const std::array<VkDescriptorBufferInfo, 2> infos = {
      {{rest.handle(), 0, VK_WHOLE_SIZE}, {result.handle(), 0, VK_WHOLE_SIZE}}};
  std::array<VkWriteDescriptorSet, 2> writes{};
  for (std::uint32_t b = 0; b < writes.size(); ++b) {
    writes[b].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    writes[b].dstSet = set;
    writes[b].dstBinding = b;
    writes[b].descriptorCount = 1;
    writes[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[b].pBufferInfo = &infos[b];
  }
  vkUpdateDescriptorSets(handle, static_cast<std::uint32_t>(writes.size()), writes.data(), 0, nullptr);

  return set;
}

// Whether the sampled points of `result` are A x + t of the rest, within float rounding.
bool results_hold(std::span<const float> result, std::size_t points) {
  const std::size_t step = std::max<std::size_t>(1, points / kCheckedPoints);
  for (std::size_t p = 0; p < points; p += step) {
    for (std::size_t k = 0; k < 3; ++k) {
      double expected = kRows[4 * k + 3];
      for (std::size_t j = 0; j < 3; ++j) expected += double{kRows[4 * k + j]} * double{rest_value(3 * p + j)};
      if (!(std::abs(result[3 * p + k] - expected) <= 1e-5 * (1.0 + std::abs(expected)))) return false;
    }
  }
  return true;
}

FloorTiming run_floor(const DeviceCandidate& candidate, std::size_t points, int repeats, FloorPlacement placement) {
  const ComputeDevice device(candidate);
  const VkPhysicalDeviceLimits& limits = device.limits();
  VkPhysicalDeviceMaintenance3Properties maintenance3{};
  maintenance3.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES;
  VkPhysicalDeviceProperties2 properties{};
  properties.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  properties.pNext = &maintenance3;
  vkGetPhysicalDeviceProperties2(candidate.device, &properties);
  const std::uint32_t workgroup =
      std::min({kPreferredWorkgroupSize, limits.maxComputeWorkGroupSize[0], limits.maxComputeWorkGroupInvocations});
  // One dispatch over one binding: what a binding, an allocation and the group count allow.
  points = std::min({points, std::size_t{limits.maxStorageBufferRange} / (3 * sizeof(float)),
                     static_cast<std::size_t>(maintenance3.maxMemoryAllocationSize / (3 * sizeof(float))),
                     std::size_t{limits.maxComputeWorkGroupCount[0]} * workgroup});
  points = std::max<std::size_t>(points, 1);
  const Roles roles = roles_of(placement);
  FloorBuffer rest = make_buffer(device, 3 * points, roles.rest);
  FloorBuffer result = make_buffer(device, 3 * points, roles.result);

  FloorObjects objects;
  const VkDescriptorSet set = make_pipeline(device, workgroup, rest.buffer, result.buffer, objects);
  CommandTimer timer(device);

  // The rest positions: written in place where the host maps the buffer, else through a
  // staging buffer and a copy, made visible to the shader before any timing.
  {
    MappedBuffer staging;
    if (!rest.buffer.mapped()) staging = MappedBuffer(device, 3 * points, HostAccess::Stage);
    const std::span<float> in = rest.buffer.mapped() ? rest.buffer.floats() : staging.floats();
    for (std::size_t i = 0; i < 3 * points; ++i) in[i] = rest_value(i);
    if (!rest.buffer.mapped()) {
      timer.run_once([&](VkCommandBuffer commands) {
        copy(commands, staging, rest.buffer);
        memory_barrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT);
      });
    }
  }

  // The dispatch alone between the timestamps.
  const TransformPush push{kRows, static_cast<std::uint32_t>(points), {0, 0, 0}};
  const double best = timer.time(repeats, [&](VkCommandBuffer commands) {
    vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_COMPUTE, objects.pipeline);
    vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_COMPUTE, objects.layout, 0, 1, &set, 0, nullptr);
    vkCmdPushConstants(commands, objects.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
    vkCmdDispatch(commands, static_cast<std::uint32_t>((points + workgroup - 1) / workgroup), 1, 1);
  });

  // The result where the host reads it: in place, or copied into host memory.
  MappedBuffer readback;
  if (!result.buffer.mapped()) readback = MappedBuffer(device, 3 * points, HostAccess::ReadWrite);
  timer.run_once([&](VkCommandBuffer commands) {
    memory_barrier(commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                   VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_HOST_BIT,
                   VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_HOST_READ_BIT);
    if (result.buffer.mapped()) return;
    copy(commands, result.buffer, readback);
    memory_barrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT,
                   VK_ACCESS_HOST_READ_BIT);
  });
  if (!results_hold(result.buffer.mapped() ? result.buffer.floats() : readback.floats(), points)) {
    throw VulkanError(std::string("the one-matrix floor in ") + floor_placement_name(placement) +
                      ": the device's results are not A x + t");
  }

  FloorTiming timing;
  timing.points = points;
  timing.seconds = best;
  timing.points_per_second = static_cast<double>(points) / best;
  timing.bytes_per_second = kBytesPerPoint * static_cast<double>(points) / best;
  timing.rest_type = rest.type;
  timing.result_type = result.type;
  timing.rest_device_local = device.device_local(rest.type);
  timing.result_device_local = device.device_local(result.type);
  return timing;
}

}  // namespace

Result<FloorTiming> time_transform_floor(const std::optional<std::string>& device, std::size_t points, int repeats,
                                         FloorPlacement placement) {
  Result<VulkanInstance> instance = VulkanInstance::create(false);
  if (!instance) return Result<FloorTiming>::failure(instance.reason());
  const std::vector<DeviceCandidate> ranked = rank_devices(instance.value().handle());
  Result<DeviceCandidate> chosen = choose_device(ranked, device);
  if (!chosen) return Result<FloorTiming>::failure(chosen.reason());
  try {
    return run_floor(chosen.value(), points, repeats, placement);
  } catch (const VulkanError& error) {
    return Result<FloorTiming>::failure(chosen.value().report.name + ": " + error.what());
  }
}

}  // namespace probedeform::gpu
