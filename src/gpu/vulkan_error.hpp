#pragma once
// Failures of Vulkan calls once a device is in use (out of memory, device lost): a typed
// exception, since nothing a caller can branch on remains. Choosing a device, where "none"
// is a normal answer, returns Result instead (gpu/result.hpp).
#include <string_view>

#include <vulkan/vulkan.h>

#include "util/error.hpp"

namespace probedeform::gpu {

class VulkanError : public Error {
 public:
  using Error::Error;
};

// "VK_ERROR_OUT_OF_DEVICE_MEMORY" and so on; empty for a code it does not know.
std::string_view result_name(VkResult result);

// Throws VulkanError "Vulkan: <what>: <result>" unless result is VK_SUCCESS.
void check(VkResult result, std::string_view what);

}  // namespace probedeform::gpu
