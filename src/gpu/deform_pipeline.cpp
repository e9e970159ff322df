#include "gpu/deform_pipeline.hpp"

#include <vector>

#include "gpu/deform_layout.hpp"
#include "gpu/vulkan_error.hpp"
#include "shaders/deform_points_spv.h"

namespace probedeform::gpu {

DeformPipelines::DeformPipelines(const ComputeDevice& device) : device_(device.handle()) {
  VkShaderModuleCreateInfo module{};
  module.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
  module.codeSize = sizeof(deform_points_spv);
  module.pCode = deform_points_spv;
  check(vkCreateShaderModule(device_, &module, nullptr, &module_), "vkCreateShaderModule");

  std::array<VkDescriptorSetLayoutBinding, kBindingCount> bindings{};
  for (uint i = 0; i < kBindingCount; ++i) {
    bindings[i].binding = i;
    bindings[i].descriptorType =
        i < kBindingStorageCount ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER : VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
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
  static_assert(std::tuple_size_v<SpecialisationKey> == kSpecTexelRecords + 1, "a value for every constant id");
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
  VkPipeline pipeline = VK_NULL_HANDLE;
  check(vkCreateComputePipelines(device_, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline),
        "vkCreateComputePipelines");
  pipelines_.emplace(key, pipeline);
  return pipeline;
}

}  // namespace probedeform::gpu
