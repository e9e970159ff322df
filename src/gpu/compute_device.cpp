#include "gpu/compute_device.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <optional>
#include <vector>

#include "gpu/queue_families.hpp"
#include "gpu/vulkan_error.hpp"
#include "util/flush_denormals.hpp"

namespace probedeform::gpu {

ComputeDevice::ComputeDevice(const DeviceCandidate& candidate)
    : physical_(candidate.device), queue_family_(candidate.queue_family), name_(candidate.report.name) {
  vkGetPhysicalDeviceProperties(physical_, &properties_);
  vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
  std::uint32_t family_count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &family_count, nullptr);
  std::vector<VkQueueFamilyProperties> families(family_count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &family_count, families.data());
  timestamp_bits_ = families[queue_family_].timestampValidBits;
  transfer_family_ = choose_queue_families(families).transfer;
  buffer_families_ = {queue_family_};
  if (transfer_family_) buffer_families_.push_back(*transfer_family_);

  const float priority = 1.0f;
  std::array<VkDeviceQueueCreateInfo, 2> queues{};
  for (std::size_t i = 0; i < buffer_families_.size(); ++i) {
    queues[i].sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
    queues[i].queueFamilyIndex = buffer_families_[i];
    queues[i].queueCount = 1;
    queues[i].pQueuePriorities = &priority;
  }
  std::uint32_t extension_count = 0;
  vkEnumerateDeviceExtensionProperties(physical_, nullptr, &extension_count, nullptr);
  std::vector<VkExtensionProperties> extensions(extension_count);
  vkEnumerateDeviceExtensionProperties(physical_, nullptr, &extension_count, extensions.data());
  for (const VkExtensionProperties& extension : extensions) {
    if (std::strcmp(extension.extensionName, VK_EXT_PIPELINE_CREATION_FEEDBACK_EXTENSION_NAME) == 0) {
      creation_feedback_ = true;
    }
  }
  const char* const feedback = VK_EXT_PIPELINE_CREATION_FEEDBACK_EXTENSION_NAME;
  VkDeviceCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
  info.queueCreateInfoCount = static_cast<std::uint32_t>(buffer_families_.size());
  info.pQueueCreateInfos = queues.data();
  info.enabledExtensionCount = creation_feedback_ ? 1 : 0;
  info.ppEnabledExtensionNames = creation_feedback_ ? &feedback : nullptr;
  // A CPU device (lavapipe) runs the shaders on threads that vkCreateDevice starts, and a
  // thread starts with its creator's floating-point environment: created with denormals
  // flushed, they run the shaders so. lavapipe (Mesa 22.3) reports no
  // shaderDenormFlushToZeroFloat32, so a shader cannot ask for it, and its compute threads
  // do not flush of themselves (their MXCSR, read with gdb). The blend's float math
  // underflows as the simd kernel's does (util/flush_denormals.hpp): LP_NUM_THREADS=2
  // probedeform bench --backend vulkan --points 1000000 --probes 8 --weights cutoff --io
  // none --repeats 40, three alternations on a Xeon, dispatch 22.5-24.4 -> 16.7-19.6 ms (at
  // 10,000 probes no change). A GPU's own threads are left as they were.
  std::optional<FlushDenormals> flush;
  if (properties_.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU) flush.emplace();
  check(vkCreateDevice(physical_, &info, nullptr, &device_), "vkCreateDevice");
  flush.reset();
  vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
  if (transfer_family_) vkGetDeviceQueue(device_, *transfer_family_, 0, &transfer_queue_);
}

ComputeDevice::~ComputeDevice() {
  if (device_ != VK_NULL_HANDLE) {
    vkDeviceWaitIdle(device_);
    vkDestroyDevice(device_, nullptr);
  }
}

std::uint32_t ComputeDevice::memory_type(std::uint32_t type_bits, HostAccess access) const {
  if (access == HostAccess::None) {
    // Device-local memory the host cannot map first (the VRAM heap, not the BAR window).
    std::uint32_t fallback = ~0u;
    for (std::uint32_t i = 0; i < memory_.memoryTypeCount; ++i) {
      if ((type_bits & (1u << i)) == 0 || !device_local(i)) continue;
      if (!host_visible(i)) return i;
      if (fallback == ~0u) fallback = i;
    }
    return fallback != ~0u ? fallback : host_fallback_type(type_bits);
  }
  constexpr VkMemoryPropertyFlags required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  std::uint32_t fallback = ~0u;
  for (std::uint32_t i = 0; i < memory_.memoryTypeCount; ++i) {
    const VkMemoryPropertyFlags flags = memory_.memoryTypes[i].propertyFlags;
    if ((type_bits & (1u << i)) == 0 || (flags & required) != required) continue;
    const bool local = (flags & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT) != 0;
    const bool cached = (flags & VK_MEMORY_PROPERTY_HOST_CACHED_BIT) != 0;
    const bool best = access == HostAccess::Write ? local : access == HostAccess::ReadWrite ? cached : !local;
    if (best) return i;
    if (fallback == ~0u) fallback = i;
  }
  if (fallback == ~0u) {
    throw VulkanError("Vulkan: " + name_ + " has no host-visible, host-coherent memory for buffers");
  }
  return fallback;
}

std::uint32_t ComputeDevice::host_fallback_type(std::uint32_t type_bits) const {
  constexpr VkMemoryPropertyFlags required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  std::uint32_t best = ~0u;
  int best_score = -1;
  for (std::uint32_t i = 0; i < memory_.memoryTypeCount; ++i) {
    const VkMemoryPropertyFlags flags = memory_.memoryTypes[i].propertyFlags;
    if ((type_bits & (1u << i)) == 0 || (flags & required) != required) continue;
    const int score = (device_local(i) ? 0 : 2) + ((flags & VK_MEMORY_PROPERTY_HOST_CACHED_BIT) != 0 ? 1 : 0);
    if (score > best_score) best = i, best_score = score;
  }
  if (best == ~0u) {
    throw VulkanError("Vulkan: " + name_ + " has no host-visible, host-coherent memory for buffers");
  }
  return best;
}

bool ComputeDevice::device_local(std::uint32_t type) const {
  return (memory_.memoryTypes[type].propertyFlags & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT) != 0;
}

bool ComputeDevice::host_visible(std::uint32_t type) const {
  return (memory_.memoryTypes[type].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) != 0;
}

bool ComputeDevice::unified_memory() const {
  constexpr VkMemoryPropertyFlags all = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT |
                                        VK_MEMORY_PROPERTY_HOST_COHERENT_BIT | VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
  for (std::uint32_t i = 0; i < memory_.memoryTypeCount; ++i) {
    if ((memory_.memoryTypes[i].propertyFlags & all) == all) return true;
  }
  return false;
}

std::uint64_t ComputeDevice::device_local_bytes() const {
  std::uint64_t largest = 0;
  for (std::uint32_t h = 0; h < memory_.memoryHeapCount; ++h) {
    if ((memory_.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) != 0) {
      largest = std::max<std::uint64_t>(largest, memory_.memoryHeaps[h].size);
    }
  }
  return largest;
}

}  // namespace probedeform::gpu
