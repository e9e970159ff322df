#pragma once
// A logical device with one compute queue, and the memory types the deformer maps.
#include <cstdint>
#include <string>

#include <vulkan/vulkan.h>

#include "gpu/device_selection.hpp"

namespace probedeform::gpu {

// How the host uses a buffer, which decides the memory type it prefers.
enum class HostAccess {
  Write,      // host writes, device reads: device-local if the host can map it (lavapipe, ReBAR)
  ReadWrite,  // host reads back what the device wrote: host-cached, so reads are not uncached
};

class ComputeDevice {
 public:
  explicit ComputeDevice(const DeviceCandidate& candidate);  // throws VulkanError
  ComputeDevice(const ComputeDevice&) = delete;
  ComputeDevice& operator=(const ComputeDevice&) = delete;
  ~ComputeDevice();

  VkDevice handle() const { return device_; }
  VkQueue queue() const { return queue_; }
  std::uint32_t queue_family() const { return queue_family_; }
  const VkPhysicalDeviceLimits& limits() const { return properties_.limits; }
  const VkPhysicalDeviceProperties& properties() const { return properties_; }
  const std::string& name() const { return name_; }
  // Valid bits of the queue's timestamps (0: no timestamps).
  std::uint32_t timestamp_bits() const { return timestamp_bits_; }
  // Whether VK_EXT_pipeline_creation_feedback is on: pipelines say if the cache held them.
  bool creation_feedback() const { return creation_feedback_; }

  // A host-visible, host-coherent memory type allowed by `type_bits`, the best for `access`.
  std::uint32_t memory_type(std::uint32_t type_bits, HostAccess access) const;

 private:
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  std::uint32_t queue_family_ = 0;
  std::uint32_t timestamp_bits_ = 0;
  bool creation_feedback_ = false;
  VkPhysicalDeviceProperties properties_{};
  VkPhysicalDeviceMemoryProperties memory_{};
  std::string name_;
};

}  // namespace probedeform::gpu
