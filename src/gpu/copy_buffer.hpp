#pragma once
// A copy of the first `bytes` of one buffer to the start of another, as the deformer's
// staging (gpu_deformer.cpp), the one-matrix floor (transform_floor.cpp) and
// bench/gpu_device_report.cpp's copy rates record it.
#include <vulkan/vulkan.h>

namespace probedeform::gpu {

inline void copy_buffer(VkCommandBuffer commands, VkBuffer from, VkBuffer to, VkDeviceSize bytes) {
  const VkBufferCopy region{0, 0, bytes};
  vkCmdCopyBuffer(commands, from, to, 1, &region);
}

}  // namespace probedeform::gpu
