#pragma once
// A Vulkan 1.1 instance, optionally with VK_LAYER_KHRONOS_validation and a messenger that
// prints each of its messages to stderr and counts them.
#include <atomic>
#include <cstddef>
#include <memory>

#include <vulkan/vulkan.h>

#include "gpu/result.hpp"

namespace probedeform::gpu {

class VulkanInstance {
 public:
  // Fails (no loader, no driver, or validation asked for and the layer missing) with the
  // reason in words.
  static Result<VulkanInstance> create(bool validation);

  VulkanInstance(VulkanInstance&& other) noexcept;
  VulkanInstance& operator=(VulkanInstance&&) = delete;
  VulkanInstance(const VulkanInstance&) = delete;
  ~VulkanInstance();

  VkInstance handle() const { return instance_; }
  std::size_t validation_messages() const { return *messages_; }

 private:
  VulkanInstance() = default;
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  // Heap-allocated so that its address, given to the messenger, survives moves.
  std::unique_ptr<std::atomic<std::size_t>> messages_ = std::make_unique<std::atomic<std::size_t>>(0);
};

}  // namespace probedeform::gpu
