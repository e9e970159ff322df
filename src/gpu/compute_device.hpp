#pragma once
// A logical device with one compute queue (and, where the device has a dedicated transfer
// family, one transfer queue: queue_families.hpp), and the memory types the deformer's
// buffers take by role (HostAccess).
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "gpu/device_selection.hpp"

namespace probedeform::gpu {

// How the host uses a buffer, which decides the memory type it prefers.
enum class HostAccess {
  Write,      // host writes, device reads: device-local if the host can map it (lavapipe, ReBAR)
  ReadWrite,  // host reads back what the device wrote: host-cached, so reads are not uncached
  None,       // the device's alone: DEVICE_LOCAL, reached by the host through vkCmdCopyBuffer only
  Stage,      // host writes, the device copies from it: host memory, not the BAR window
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
  // The dedicated transfer family's queue (VK_NULL_HANDLE where there is none).
  VkQueue transfer_queue() const { return transfer_queue_; }
  std::optional<std::uint32_t> transfer_family() const { return transfer_family_; }
  // The families that share every buffer (VK_SHARING_MODE_CONCURRENT where more than one, so
  // that the transfer queue copies what the compute queue wrote without ownership transfers).
  std::span<const std::uint32_t> buffer_families() const { return buffer_families_; }
  const VkPhysicalDeviceLimits& limits() const { return properties_.limits; }
  const VkPhysicalDeviceProperties& properties() const { return properties_; }
  const std::string& name() const { return name_; }
  // Valid bits of the queue's timestamps (0: no timestamps).
  std::uint32_t timestamp_bits() const { return timestamp_bits_; }
  // Whether VK_EXT_pipeline_creation_feedback is on: pipelines say if the cache held them.
  bool creation_feedback() const { return creation_feedback_; }

  // A memory type allowed by `type_bits`, the best for `access`: host-visible and
  // host-coherent but for HostAccess::None, which takes device-local memory.
  std::uint32_t memory_type(std::uint32_t type_bits, HostAccess access) const;
  // Where a buffer goes when the memory_type's heap has no room (OUT_OF_DEVICE_MEMORY):
  // host-visible, host-coherent memory, host-cached where there is such, outside the device's
  // heaps where there is such.
  std::uint32_t host_fallback_type(std::uint32_t type_bits) const;
  bool device_local(std::uint32_t type) const;
  bool host_visible(std::uint32_t type) const;
  // Whether the device's own memory is the host's: a memory type at once DEVICE_LOCAL,
  // HOST_VISIBLE, HOST_COHERENT and HOST_CACHED (lavapipe, integrated GPUs), so that the shader
  // may read and write mapped buffers in place (zero-copy). A discrete GPU has none: its buffers
  // live in VRAM and travel through host-memory staging buffers.
  bool unified_memory() const;
  // The size of the largest device-local heap (bytes).
  std::uint64_t device_local_bytes() const;

 private:
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  std::uint32_t queue_family_ = 0;
  VkQueue transfer_queue_ = VK_NULL_HANDLE;
  std::optional<std::uint32_t> transfer_family_;
  std::vector<std::uint32_t> buffer_families_;
  std::uint32_t timestamp_bits_ = 0;
  bool creation_feedback_ = false;
  VkPhysicalDeviceProperties properties_{};
  VkPhysicalDeviceMemoryProperties memory_{};
  std::string name_;
};

}  // namespace probedeform::gpu
