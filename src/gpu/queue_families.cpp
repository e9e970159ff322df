#include "gpu/queue_families.hpp"

namespace probedeform::gpu {

QueueFamilies choose_queue_families(std::span<const VkQueueFamilyProperties> families) {
  QueueFamilies chosen;
  for (std::uint32_t i = 0; i < families.size(); ++i) {
    const VkQueueFlags flags = families[i].queueFlags;
    if (families[i].queueCount == 0) continue;
    if (!chosen.compute && (flags & VK_QUEUE_COMPUTE_BIT) != 0) chosen.compute = i;
    // Every graphics or compute family can copy too (without saying TRANSFER); only a family
    // that does nothing but copy is a separate engine.
    const bool copies_only =
        (flags & VK_QUEUE_TRANSFER_BIT) != 0 && (flags & (VK_QUEUE_COMPUTE_BIT | VK_QUEUE_GRAPHICS_BIT)) == 0;
    if (!chosen.transfer && copies_only) chosen.transfer = i;
  }
  return chosen;
}

}  // namespace probedeform::gpu
