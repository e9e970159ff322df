#pragma once
// A storage buffer in the memory its role asks for (HostAccess), mapped for its whole life
// where the host reaches it: host-visible roles always, HostAccess::None (device-local
// memory, reached through copies) only where it had to fall back to host memory. The
// deformer's shader reads and writes a mapped buffer in place: on lavapipe, integrated GPUs
// and ReBAR discrete GPUs that memory is the device's own; elsewhere the shader's reads
// stream over the bus as a copy would.
//
// Where the role's memory has no room (vkAllocateMemory: VK_ERROR_OUT_OF_DEVICE_MEMORY, as a
// 256 MiB BAR window or a full VRAM heap gives), the buffer goes to host memory instead
// (ComputeDevice::host_fallback_type) and says so in `MemoryEvents`.
#include <cstddef>
#include <span>

#include <vulkan/vulkan.h>

#include "gpu/compute_device.hpp"

namespace probedeform::gpu {

// What the allocations of one owner (a deformer) met; shared by its buffers.
struct MemoryEvents {
  // Tests only: every allocation from device-local memory fails as if that heap were full,
  // so that the fallback to host memory runs on a device that has room.
  bool fail_device_local = false;
  std::size_t fallbacks = 0;  // buffers placed in host memory because device memory ran short
};

class MappedBuffer {
 public:
  MappedBuffer() = default;
  // `floats` float32 values (at least one, so that a binding always has a buffer).
  // `usage` is added to VK_BUFFER_USAGE_STORAGE_BUFFER_BIT and the transfer bits.
  MappedBuffer(const ComputeDevice& device, std::size_t floats, HostAccess access, VkBufferUsageFlags usage = 0,
               MemoryEvents* events = nullptr);
  MappedBuffer(MappedBuffer&& other) noexcept;
  MappedBuffer& operator=(MappedBuffer&& other) noexcept;
  MappedBuffer(const MappedBuffer&) = delete;
  ~MappedBuffer();

  VkBuffer handle() const { return buffer_; }
  // The mapped floats; empty where the host does not reach the buffer (mapped() false).
  std::span<float> floats() const { return {data_, data_ != nullptr ? floats_ : 0}; }
  std::size_t size() const { return floats_; }
  bool mapped() const { return data_ != nullptr; }

 private:
  void release();
  VkDevice device_ = VK_NULL_HANDLE;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  float* data_ = nullptr;
  std::size_t floats_ = 0;
};

}  // namespace probedeform::gpu
