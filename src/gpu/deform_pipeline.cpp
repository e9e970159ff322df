#include "gpu/deform_pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <span>
#include <vector>

#include "gpu/deform_layout.hpp"
#include "gpu/vulkan_error.hpp"
#include "shaders/deform_points_spv.h"

namespace probedeform::gpu {

namespace {

std::span<const std::uint32_t> deform_shader() {
  return {deform_points_spv, sizeof(deform_points_spv) / sizeof(deform_points_spv[0])};
}

}  // namespace

VkDescriptorType descriptor_type(std::uint32_t binding) {
  if (binding < kBindingStorageCount) return VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  if (binding == kBindingFrameUniform) return VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
  return VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
}

bool reads_uniform_frame(FrameRead read, VkPhysicalDeviceType type, bool straight_line) {
  switch (read) {
    case FrameRead::Uniform:
      return true;
    case FrameRead::Storage:
      return false;
    case FrameRead::Auto:
      break;
  }
  return type != VK_PHYSICAL_DEVICE_TYPE_CPU || !straight_line;
}

std::uint32_t uniform_frame_bytes(const VkPhysicalDeviceLimits& limits) {
  const std::uint32_t bytes = std::min(limits.maxUniformBufferRange, kMaxUniformFrameBytes);
  return bytes / 16 * 16;
}

DeformPipelines::DeformPipelines(const ComputeDevice& device, const std::optional<std::filesystem::path>& cache_folder)
    : device_(device.handle()),
      feedback_(device.creation_feedback()),
      cache_(device.handle(), pipeline_cache_identity(device.properties(), deform_shader()), cache_folder) {
  stats_.feedback = feedback_;
  VkShaderModuleCreateInfo module{};
  module.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
  module.codeSize = sizeof(deform_points_spv);
  module.pCode = deform_points_spv;
  check(vkCreateShaderModule(device_, &module, nullptr, &module_), "vkCreateShaderModule");

  std::array<VkDescriptorSetLayoutBinding, kBindingCount> bindings{};
  for (uint i = 0; i < kBindingCount; ++i) {
    bindings[i].binding = i;
    bindings[i].descriptorType = descriptor_type(i);
    bindings[i].descriptorCount = 1;
    bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
  }
  VkDescriptorSetLayoutCreateInfo set{};
  set.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
  set.bindingCount = kBindingCount;
  set.pBindings = bindings.data();
  check(vkCreateDescriptorSetLayout(device_, &set, nullptr, &set_layout_), "vkCreateDescriptorSetLayout");

  VkPushConstantRange push{};
  push.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
  push.size = sizeof(DeformPush);
  VkPipelineLayoutCreateInfo layout{};
  layout.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  layout.setLayoutCount = 1;
  layout.pSetLayouts = &set_layout_;
  layout.pushConstantRangeCount = 1;
  layout.pPushConstantRanges = &push;
  check(vkCreatePipelineLayout(device_, &layout, nullptr, &layout_), "vkCreatePipelineLayout");
}

DeformPipelines::~DeformPipelines() {
  for (const auto& [key, pipeline] : pipelines_) vkDestroyPipeline(device_, pipeline, nullptr);
  vkDestroyPipelineLayout(device_, layout_, nullptr);
  vkDestroyDescriptorSetLayout(device_, set_layout_, nullptr);
  vkDestroyShaderModule(device_, module_, nullptr);
}

VkPipeline DeformPipelines::pipeline(const SpecialisationKey& key) {
  if (const auto found = pipelines_.find(key); found != pipelines_.end()) return found->second;
  static_assert(std::tuple_size_v<SpecialisationKey> == kSpecUniformFrameVec4s + 1, "a value for every constant id");
  std::array<VkSpecializationMapEntry, std::tuple_size_v<SpecialisationKey>> entries{};
  for (uint i = 0; i < entries.size(); ++i) {
    entries[i].constantID = i;
    entries[i].offset = i * sizeof(std::uint32_t);
    entries[i].size = sizeof(std::uint32_t);  // bool constants are 32-bit in SPIR-V
  }
  VkSpecializationInfo specialisation{};
  specialisation.mapEntryCount = static_cast<uint>(entries.size());
  specialisation.pMapEntries = entries.data();
  specialisation.dataSize = sizeof(key);
  specialisation.pData = key.data();

  VkComputePipelineCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
  info.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  info.stage.module = module_;
  info.stage.pName = "main";
  info.stage.pSpecializationInfo = &specialisation;
  info.layout = layout_;
  VkPipelineCreationFeedbackEXT whole{}, stage{};
  VkPipelineCreationFeedbackCreateInfoEXT feedback{};
  feedback.sType = VK_STRUCTURE_TYPE_PIPELINE_CREATION_FEEDBACK_CREATE_INFO_EXT;
  feedback.pPipelineCreationFeedback = &whole;
  feedback.pipelineStageCreationFeedbackCount = 1;
  feedback.pPipelineStageCreationFeedbacks = &stage;
  if (feedback_) info.pNext = &feedback;
  VkPipeline pipeline = VK_NULL_HANDLE;
  const auto start = std::chrono::steady_clock::now();
  check(vkCreateComputePipelines(device_, cache_.handle(), 1, &info, nullptr, &pipeline), "vkCreateComputePipelines");
  stats_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ++stats_.created;
  pipelines_.emplace(key, pipeline);
  const bool hit = feedback_ && (whole.flags & VK_PIPELINE_CREATION_FEEDBACK_VALID_BIT_EXT) != 0 &&
                   (whole.flags & VK_PIPELINE_CREATION_FEEDBACK_APPLICATION_PIPELINE_CACHE_HIT_BIT_EXT) != 0;
  if (hit) {
    ++stats_.cache_hits;
  } else {
    cache_.save();  // a compile the next run need not repeat
  }
  return pipeline;
}

}  // namespace probedeform::gpu
