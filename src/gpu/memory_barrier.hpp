#pragma once
// A global memory barrier, as the deformer (gpu_deformer.cpp), the one-matrix floor
// (transform_floor.cpp) and bench/gpu_device_report.cpp record it between a copy and a
// dispatch, or before the host reads: what the stages `from` wrote (`written`) made
// available and visible to the accesses `accessed` of the stages `to`.
#include <vulkan/vulkan.h>

namespace probedeform::gpu {

inline void memory_barrier(VkCommandBuffer commands, VkPipelineStageFlags from, VkAccessFlags written,
                           VkPipelineStageFlags to, VkAccessFlags accessed) {
  VkMemoryBarrier memory{};
  memory.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  memory.srcAccessMask = written;
  memory.dstAccessMask = accessed;
  vkCmdPipelineBarrier(commands, from, to, 0, 1, &memory, 0, nullptr, 0, nullptr);
}

}  // namespace probedeform::gpu
