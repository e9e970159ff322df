#pragma once
// The Vulkan devices this machine has, in the order the vertex deformer prefers them:
// discrete GPUs, then integrated, then virtual, then CPU devices (lavapipe), each usable
// only with Vulkan 1.1 and a compute queue. `probedeform devices` prints this list.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace probedeform::gpu {

struct DeviceReport {
  std::uint32_t index = 0;  // the loader's enumeration index (what --device INDEX takes)
  std::string name;         // VkPhysicalDeviceProperties::deviceName
  std::string type;         // "discrete GPU", "integrated GPU", "virtual GPU", "CPU", "other"
  std::string api_version;  // "1.3.230"
  std::string driver;       // driver name and info, where the driver says
  bool usable = false;
  std::string reason;  // why it was passed over (empty when usable)
};

struct DeviceList {
  std::vector<DeviceReport> devices;  // in preference order, usable ones first
  std::string error;                  // no Vulkan loader or instance: why (devices empty)
};

// Never throws: no loader, no instance or no device are answers, not errors.
DeviceList list_devices();

}  // namespace probedeform::gpu
