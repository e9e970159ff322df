#pragma once
// The vertex-deformer compute pipelines (shaders/deform_points.comp): one descriptor-set
// layout and pipeline layout, and one pipeline per combination of specialisation constants
// (blend mode, falloffs, normalisations, flags), created on first use and kept: creating one
// compiles the shader (40-210 ms on lavapipe).
#include <array>
#include <cstdint>
#include <map>

#include <vulkan/vulkan.h>

#include "gpu/compute_device.hpp"

namespace probedeform::gpu {

// Values of the specialisation constants, indexed by their ids (kSpec* of deform_layout.h).
using SpecialisationKey = std::array<std::uint32_t, 16>;

class DeformPipelines {
 public:
  explicit DeformPipelines(const ComputeDevice& device);
  DeformPipelines(const DeformPipelines&) = delete;
  DeformPipelines& operator=(const DeformPipelines&) = delete;
  ~DeformPipelines();

  VkDescriptorSetLayout set_layout() const { return set_layout_; }
  VkPipelineLayout layout() const { return layout_; }
  VkPipeline pipeline(const SpecialisationKey& key);

 private:
  VkDevice device_;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  std::map<SpecialisationKey, VkPipeline> pipelines_;
};

}  // namespace probedeform::gpu
