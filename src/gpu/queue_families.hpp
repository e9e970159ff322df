#pragma once
// Which queue families of a device the deformer takes: one that runs compute shaders (the
// first such, as a compute-only family is as good: the deformer needs nothing else), and a
// dedicated transfer family where the device has one (TRANSFER without COMPUTE or GRAPHICS:
// a copy engine of its own, as discrete GPUs have), for the staged path's copies back to the
// host, so that they overlap the next chunk's dispatch (docs/gpu.md). A pure function of the
// properties vkGetPhysicalDeviceQueueFamilyProperties reports.
#include <cstdint>
#include <optional>
#include <span>

#include <vulkan/vulkan.h>

namespace probedeform::gpu {

struct QueueFamilies {
  std::optional<std::uint32_t> compute;   // none: the device cannot run the deformer
  std::optional<std::uint32_t> transfer;  // a dedicated transfer family, never `compute`
};

QueueFamilies choose_queue_families(std::span<const VkQueueFamilyProperties> families);

}  // namespace probedeform::gpu
