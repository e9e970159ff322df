#pragma once
// A storage buffer in host-visible memory, mapped for its whole life. The deformer's
// shader reads and writes it in place: on lavapipe, integrated GPUs and ReBAR discrete
// GPUs that memory is the device's own; elsewhere the shader's reads stream over the bus
// as a copy would.
#include <cstddef>
#include <span>

#include <vulkan/vulkan.h>

#include "gpu/compute_device.hpp"

namespace probedeform::gpu {

class MappedBuffer {
 public:
  MappedBuffer() = default;
  // `floats` float32 values (at least one, so that a binding always has a buffer).
  // `usage` is added to VK_BUFFER_USAGE_STORAGE_BUFFER_BIT.
  MappedBuffer(const ComputeDevice& device, std::size_t floats, HostAccess access, VkBufferUsageFlags usage = 0);
  MappedBuffer(MappedBuffer&& other) noexcept;
  MappedBuffer& operator=(MappedBuffer&& other) noexcept;
  MappedBuffer(const MappedBuffer&) = delete;
  ~MappedBuffer();

  VkBuffer handle() const { return buffer_; }
  std::span<float> floats() const { return {data_, floats_}; }
  std::size_t size() const { return floats_; }

 private:
  void release();
  VkDevice device_ = VK_NULL_HANDLE;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  float* data_ = nullptr;
  std::size_t floats_ = 0;
};

}  // namespace probedeform::gpu
