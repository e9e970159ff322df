#pragma once
// Ranking the physical devices and choosing one (the engine behind list_devices and
// GpuDeformer::create; after vk-bootstrap's selector, every rejection keeps its reason).
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <vulkan/vulkan.h>

#include "gpu/device_list.hpp"
#include "gpu/result.hpp"

namespace probedeform::gpu {

struct DeviceCandidate {
  VkPhysicalDevice device = VK_NULL_HANDLE;
  std::uint32_t queue_family = 0;  // a queue family with compute (usable devices only)
  DeviceReport report;
};

// Every physical device of `instance`: usable ones first, each group ordered discrete GPU,
// integrated, virtual, CPU, other, then by enumeration index.
std::vector<DeviceCandidate> rank_devices(VkInstance instance);

// `wanted`: an enumeration index ("0") or a case-insensitive part of the device name;
// none: the first usable device. Fails with the reason, naming `wanted`.
Result<DeviceCandidate> choose_device(std::span<const DeviceCandidate> ranked,
                                      const std::optional<std::string>& wanted);

}  // namespace probedeform::gpu
