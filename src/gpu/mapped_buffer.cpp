#include "gpu/mapped_buffer.hpp"

#include <algorithm>
#include <utility>

#include "gpu/vulkan_error.hpp"

namespace probedeform::gpu {

MappedBuffer::MappedBuffer(const ComputeDevice& device, std::size_t floats, HostAccess access, VkBufferUsageFlags usage,
                           MemoryEvents* events)
    : device_(device.handle()), floats_(std::max<std::size_t>(floats, 1)) {
  VkBufferCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  info.size = floats_ * sizeof(float);
  info.usage =
      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT | usage;
  // Shared by the compute and the transfer queue where the device has both (ComputeDevice).
  const std::span<const std::uint32_t> families = device.buffer_families();
  info.sharingMode = families.size() > 1 ? VK_SHARING_MODE_CONCURRENT : VK_SHARING_MODE_EXCLUSIVE;
  info.queueFamilyIndexCount = families.size() > 1 ? static_cast<std::uint32_t>(families.size()) : 0;
  info.pQueueFamilyIndices = families.size() > 1 ? families.data() : nullptr;
  check(vkCreateBuffer(device_, &info, nullptr, &buffer_), "vkCreateBuffer");
  VkMemoryRequirements requirements;
  vkGetBufferMemoryRequirements(device_, buffer_, &requirements);
  VkMemoryAllocateInfo allocate{};
  allocate.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  allocate.allocationSize = requirements.size;
  try {
    allocate.memoryTypeIndex = device.memory_type(requirements.memoryTypeBits, access);
    bool map = access != HostAccess::None;
    const bool local = device.device_local(allocate.memoryTypeIndex);
    VkResult result = events != nullptr && events->fail_device_local && local
                          ? VK_ERROR_OUT_OF_DEVICE_MEMORY
                          : vkAllocateMemory(device_, &allocate, nullptr, &memory_);
    if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY && local) {
      // Device memory (VRAM or the BAR window) has no room: host memory, which the shader
      // reaches across the bus, and which the host maps.
      memory_ = VK_NULL_HANDLE;
      allocate.memoryTypeIndex = device.host_fallback_type(requirements.memoryTypeBits);
      result = vkAllocateMemory(device_, &allocate, nullptr, &memory_);
      map = true;
      if (result == VK_SUCCESS && events != nullptr) ++events->fallbacks;
    }
    check(result, "vkAllocateMemory");
    check(vkBindBufferMemory(device_, buffer_, memory_, 0), "vkBindBufferMemory");
    if (map && device.host_visible(allocate.memoryTypeIndex)) {
      void* data = nullptr;
      check(vkMapMemory(device_, memory_, 0, VK_WHOLE_SIZE, 0, &data), "vkMapMemory");
      data_ = static_cast<float*>(data);
    }
  } catch (...) {
    release();
    throw;
  }
}

MappedBuffer::MappedBuffer(MappedBuffer&& other) noexcept
    : device_(std::exchange(other.device_, VK_NULL_HANDLE)),
      buffer_(std::exchange(other.buffer_, VK_NULL_HANDLE)),
      memory_(std::exchange(other.memory_, VK_NULL_HANDLE)),
      data_(std::exchange(other.data_, nullptr)),
      floats_(std::exchange(other.floats_, 0)) {}

MappedBuffer& MappedBuffer::operator=(MappedBuffer&& other) noexcept {
  if (this != &other) {
    release();
    device_ = std::exchange(other.device_, VK_NULL_HANDLE);
    buffer_ = std::exchange(other.buffer_, VK_NULL_HANDLE);
    memory_ = std::exchange(other.memory_, VK_NULL_HANDLE);
    data_ = std::exchange(other.data_, nullptr);
    floats_ = std::exchange(other.floats_, 0);
  }
  return *this;
}

MappedBuffer::~MappedBuffer() { release(); }

void MappedBuffer::release() {
  if (device_ == VK_NULL_HANDLE) return;
  if (buffer_ != VK_NULL_HANDLE) vkDestroyBuffer(device_, buffer_, nullptr);
  if (memory_ != VK_NULL_HANDLE) vkFreeMemory(device_, memory_, nullptr);  // unmaps
  buffer_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  data_ = nullptr;
}

}  // namespace probedeform::gpu
