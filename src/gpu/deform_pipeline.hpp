#pragma once
// The vertex-deformer compute pipelines (shaders/deform_points.comp): one descriptor-set
// layout and pipeline layout, and one pipeline per combination of specialisation constants
// (blend mode, falloffs, normalisations, flags), created on first use and kept: creating one
// compiles the shader (40-210 ms on lavapipe, more for a large one), unless the pipeline
// cache on disk (gpu/pipeline_cache.hpp) holds it from an earlier run.
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>

#include <vulkan/vulkan.h>

#include "gpu/compute_device.hpp"
#include "gpu/frame_read.hpp"
#include "gpu/pipeline_cache.hpp"

namespace probedeform::gpu {

// Values of the specialisation constants, indexed by their ids (kSpec* of deform_layout.h).
using SpecialisationKey = std::array<std::uint32_t, 18>;

// The descriptor type of each binding (deform_layout.h): storage buffers, the two texel
// views of the frame buffer, and the frame buffer as a uniform buffer.
VkDescriptorType descriptor_type(std::uint32_t binding);

// Whether a frame that fits the uniform block is read from it on a device of `type`, by
// passes that run as straight-line code (`straight_line`) or as a loop over every probe.
bool reads_uniform_frame(FrameRead read, VkPhysicalDeviceType type, bool straight_line);

// The bytes of the uniform block on a device of these limits (kSpecUniformFrameVec4s · 16):
// maxUniformBufferRange, at most kMaxUniformFrameBytes, in whole vec4s.
std::uint32_t uniform_frame_bytes(const VkPhysicalDeviceLimits& limits);

// The pipelines created so far, for the start-up phase of a report.
struct PipelineStats {
  std::size_t created = 0;
  // Of `created`, those the driver found in the pipeline cache; counted only where the
  // device has VK_EXT_pipeline_creation_feedback (`feedback`).
  std::size_t cache_hits = 0;
  bool feedback = false;
  double seconds = 0.0;  // in vkCreateComputePipelines
};

class DeformPipelines {
 public:
  // `cache_folder`: where the pipeline cache lives (pipeline_cache_folder()); none: in
  // memory only.
  DeformPipelines(const ComputeDevice& device, const std::optional<std::filesystem::path>& cache_folder);
  DeformPipelines(const DeformPipelines&) = delete;
  DeformPipelines& operator=(const DeformPipelines&) = delete;
  ~DeformPipelines();

  VkDescriptorSetLayout set_layout() const { return set_layout_; }
  VkPipelineLayout layout() const { return layout_; }
  VkPipeline pipeline(const SpecialisationKey& key);

  const PipelineStats& stats() const { return stats_; }
  const PipelineCacheStatus& cache_status() const { return cache_.status(); }

 private:
  VkDevice device_;
  bool feedback_;
  PipelineCache cache_;
  PipelineStats stats_;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  std::map<SpecialisationKey, VkPipeline> pipelines_;
};

}  // namespace probedeform::gpu
