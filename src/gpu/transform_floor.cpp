#include "gpu/transform_floor.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>

#include "gpu/compute_device.hpp"
#include "gpu/device_selection.hpp"
#include "gpu/mapped_buffer.hpp"
#include "gpu/vulkan_error.hpp"
#include "gpu/vulkan_instance.hpp"
#include "shaders/transform_points_spv.h"

namespace probedeform::gpu {

namespace {

// As the deformer's workgroups (gpu_deformer.cpp), where the device allows.
constexpr std::uint32_t kPreferredWorkgroupSize = 256;

// transform_points.comp's push constants: the rows of [A | t], the point count, padding.
struct TransformPush {
  std::array<float, 12> rows;
  std::uint32_t points;
  std::array<std::uint32_t, 3> padding;
};
static_assert(sizeof(TransformPush) == 64);

// Every handle of the one call, destroyed in reverse order (the device last, with its
// buffers destroyed by their own destructors before it).
struct FloorObjects {
  VkDevice device = VK_NULL_HANDLE;
  VkShaderModule module = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline pipeline = VK_NULL_HANDLE;
  VkDescriptorPool pool = VK_NULL_HANDLE;
  VkCommandPool commands = VK_NULL_HANDLE;
  VkQueryPool timestamps = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;

  ~FloorObjects() {
    if (device == VK_NULL_HANDLE) return;
    vkDeviceWaitIdle(device);
    if (fence != VK_NULL_HANDLE) vkDestroyFence(device, fence, nullptr);
    if (timestamps != VK_NULL_HANDLE) vkDestroyQueryPool(device, timestamps, nullptr);
    if (commands != VK_NULL_HANDLE) vkDestroyCommandPool(device, commands, nullptr);
    if (pool != VK_NULL_HANDLE) vkDestroyDescriptorPool(device, pool, nullptr);
    if (pipeline != VK_NULL_HANDLE) vkDestroyPipeline(device, pipeline, nullptr);
    if (layout != VK_NULL_HANDLE) vkDestroyPipelineLayout(device, layout, nullptr);
    if (set_layout != VK_NULL_HANDLE) vkDestroyDescriptorSetLayout(device, set_layout, nullptr);
    if (module != VK_NULL_HANDLE) vkDestroyShaderModule(device, module, nullptr);
  }
};

FloorTiming run_floor(const DeviceCandidate& candidate, std::size_t points, int repeats) {
  const ComputeDevice device(candidate);
  const VkPhysicalDeviceLimits& limits = device.limits();
  const std::uint32_t workgroup =
      std::min({kPreferredWorkgroupSize, limits.maxComputeWorkGroupSize[0], limits.maxComputeWorkGroupInvocations});
  points = std::min({points, std::size_t{limits.maxStorageBufferRange} / (3 * sizeof(float)),
                     std::size_t{limits.maxComputeWorkGroupCount[0]} * workgroup});
  points = std::max<std::size_t>(points, 1);
  MappedBuffer rest(device, 3 * points, HostAccess::Write), deformed(device, 3 * points, HostAccess::ReadWrite);
  const std::span<float> in = rest.floats();
  for (std::size_t i = 0; i < in.size(); ++i) in[i] = static_cast<float>(i % 1024) / 512.0f - 1.0f;

  FloorObjects objects;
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
      {{rest.handle(), 0, VK_WHOLE_SIZE}, {deformed.handle(), 0, VK_WHOLE_SIZE}}};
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

  VkCommandPoolCreateInfo command_pool{};
  command_pool.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  command_pool.queueFamilyIndex = device.queue_family();
  check(vkCreateCommandPool(handle, &command_pool, nullptr, &objects.commands), "vkCreateCommandPool");
  VkCommandBufferAllocateInfo buffer{};
  buffer.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  buffer.commandPool = objects.commands;
  buffer.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  buffer.commandBufferCount = 1;
  VkCommandBuffer commands = VK_NULL_HANDLE;
  check(vkAllocateCommandBuffers(handle, &buffer, &commands), "vkAllocateCommandBuffers");
  const bool timestamps = device.timestamp_bits() > 0;
  if (timestamps) {
    VkQueryPoolCreateInfo queries{};
    queries.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
    queries.queryType = VK_QUERY_TYPE_TIMESTAMP;
    queries.queryCount = 2;
    check(vkCreateQueryPool(handle, &queries, nullptr, &objects.timestamps), "vkCreateQueryPool");
  }
  VkFenceCreateInfo fence{};
  fence.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
  check(vkCreateFence(handle, &fence, nullptr, &objects.fence), "vkCreateFence");

  // A turn of about 20 degrees about z, a 10% stretch in x and a small shift.
  const TransformPush push{{1.034f, -0.342f, 0.0f, 0.1f, 0.376f, 0.940f, 0.0f, -0.05f, 0.0f, 0.0f, 1.0f, 0.02f},
                           static_cast<std::uint32_t>(points),
                           {0, 0, 0}};
  VkCommandBufferBeginInfo begin{};
  begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  check(vkBeginCommandBuffer(commands, &begin), "vkBeginCommandBuffer");
  if (timestamps) {
    vkCmdResetQueryPool(commands, objects.timestamps, 0, 2);
    vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, objects.timestamps, 0);
  }
  vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_COMPUTE, objects.pipeline);
  vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_COMPUTE, objects.layout, 0, 1, &set, 0, nullptr);
  vkCmdPushConstants(commands, objects.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
  vkCmdDispatch(commands, static_cast<std::uint32_t>((points + workgroup - 1) / workgroup), 1, 1);
  if (timestamps) vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, objects.timestamps, 1);
  check(vkEndCommandBuffer(commands), "vkEndCommandBuffer");

  const std::uint32_t bits = device.timestamp_bits();
  const std::uint64_t mask = bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
  double best = 1e300;
  for (int r = 0; r <= std::max(1, repeats); ++r) {  // r = 0: the untimed first dispatch
    VkSubmitInfo submit{};
    submit.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &commands;
    const auto start = std::chrono::steady_clock::now();
    check(vkQueueSubmit(device.queue(), 1, &submit, objects.fence), "vkQueueSubmit");
    check(vkWaitForFences(handle, 1, &objects.fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    check(vkResetFences(handle, 1, &objects.fence), "vkResetFences");
    if (timestamps) {
      std::array<std::uint64_t, 2> ticks{};
      check(vkGetQueryPoolResults(handle, objects.timestamps, 0, 2, sizeof(ticks), ticks.data(), sizeof(std::uint64_t),
                                  VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
            "vkGetQueryPoolResults");
      seconds = static_cast<double>(((ticks[1] & mask) - (ticks[0] & mask)) & mask) * limits.timestampPeriod * 1e-9;
    }
    if (r > 0) best = std::min(best, seconds);
  }
  return {points, best, static_cast<double>(points) / best};
}

}  // namespace

Result<FloorTiming> time_transform_floor(const std::optional<std::string>& device, std::size_t points, int repeats) {
  Result<VulkanInstance> instance = VulkanInstance::create(false);
  if (!instance) return Result<FloorTiming>::failure(instance.reason());
  const std::vector<DeviceCandidate> ranked = rank_devices(instance.value().handle());
  Result<DeviceCandidate> chosen = choose_device(ranked, device);
  if (!chosen) return Result<FloorTiming>::failure(chosen.reason());
  try {
    return run_floor(chosen.value(), points, repeats);
  } catch (const VulkanError& error) {
    return Result<FloorTiming>::failure(chosen.value().report.name + ": " + error.what());
  }
}

}  // namespace probedeform::gpu
